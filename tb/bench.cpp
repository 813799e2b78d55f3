#include "tb/bench.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <iostream>
#include <sstream>

#include <glm/geometric.hpp>

#include "host/camera.hpp"
#include "host/scene.hpp"
#include "host/uts.hpp"
#include "host/uts_file.hpp"
#include "models/fb/framebuffer.hpp"
#include "models/cost/measure.hpp"
#include "models/cost/opcost.hpp"
#include "models/exact/exact.hpp"
#include "models/exact/metrics.hpp"
#include "models/fast/fast_model.hpp"
#include "models/reference/reference.hpp"
#include "models/util/atomic_file.hpp"
#include "models/util/error.hpp"
#include "tb/plot.hpp"
#include "tb/render.hpp"
#include "tb/sweep.hpp"

namespace fs = std::filesystem;

namespace ptp {

namespace {

std::string scene_label(const std::string& s) { return s == "default" ? s : fs::path(s).stem().string(); }

nlohmann::json ops_json(const cost::Ops& o) {
  return {{"add", o.add}, {"mul", o.mul}, {"div", o.div}, {"cmp", o.cmp}, {"shift", o.shift}, {"total", o.total()},
          {"alu", o.alu()}, {"mult", o.mult()}};
}
double ratio(double a, double b) { return b > 0 ? a / b : std::nan(""); }
nlohmann::json k_op(const cost::Ops& classic, const cost::Ops& proposed) {
  return {{"all", ratio(classic.total(), proposed.total())},
          {"alu", ratio(classic.alu(), proposed.alu())},
          {"mult", ratio(classic.mult(), proposed.mult())}};
}
nlohmann::json trace_json(const cost::FrameTrace& f) {
  const cost::TraceCounts& c = f.counts;
  const double r = c.rays ? double(c.rays) : 1.0;
  return {{"frame_rays", f.frame_rays},
          {"traced_rays", c.rays},
          {"sampled", f.sampled},
          {"node_visits_per_ray", double(c.node_visits) / r},
          {"box_tests_per_ray", double(c.box_tests) / r},
          {"tri_tests_per_ray", double(c.tri_tests) / r},
          {"hit_fraction", double(c.hits) / r},
          {"saarcor_ops", ops_json(f.scale() * cost::saarcor_ops(c))},
          {"implemented_ops", ops_json(f.scale() * cost::implemented_ops(c))}};
}
std::string fmt(double v, int prec = 3) {
  if (!std::isfinite(v)) return "—";
  char b[64];
  std::snprintf(b, sizeof b, "%.*g", prec, v);
  return b;
}
std::string per_axis_label(int S) { return std::to_string(S) + "x" + std::to_string(S); }
int log2i(int S) { return int(std::lround(std::log2(double(S)))); }

// The ideal frame with this processor's accounting: R triangles in endless strips (one new vertex
// each), every one split to depth k = log2 S, one sample of each hit by exactly one (child)
// triangle: R S^2 writes, one normal code per triangle.
cost::FrameOps ideal_ours(double R, int S, int k_max) {
  const int k = log2i(S);
  dp::Counters c;
  const uint64_t r = uint64_t(R);
  c.triangles_in = r;
  c.split_vertices = k > 0 ? r * uint64_t(dp::grid_vertex_count(k)) : 0;
  c.vertices_stage1 = r + c.split_vertices;
  c.triangles_split = k > 0 ? r : 0;
  c.split_children = k > 0 ? r * uint64_t(dp::child_count(k)) : 0;
  c.unsplit_fact_passes = k > 0 ? 0 : r;
  c.hits = r * uint64_t(S) * uint64_t(S);
  c.normals_coded = r;
  return cost::frame_ops(c, std::max(k_max, k));
}

}  // namespace

nlohmann::json ideal_opcount(int width, int height, int k_max) {
  const double R = double(width) * double(height);
  nlohmann::json rows = nlohmann::json::array();
  for (int S = 1; S <= 32; S *= 2) {
    const double s_sub = double(S) * S;
    const cost::Ops prop = cost::eq21a(R, log2i(S), 1.0, R, s_sub);
    const cost::Ops saar = cost::eq21b(R, s_sub, 1.0);
    const cost::Ops ours = ideal_ours(R, S, k_max).total();
    rows.push_back({{"S", S},
                    {"n_sub", S * S},
                    {"paper", {{"proposed", ops_json(prop)}, {"saarcor", ops_json(saar)}, {"k_op", k_op(saar, prop)}}},
                    {"ours", {{"proposed", ops_json(ours)}, {"k_op", k_op(saar, ours)}}},
                    {"note", S > 16 ? "formula only: the datapath splits at most S = 16 per axis"
                                    : "formula (eq. 21) and the accounting of models/cost"}});
  }
  return rows;
}

nlohmann::json run_opcount(const OpcountOptions& opt) {
  if (opt.scenes.empty()) throw Error("opcount: --scenes needs at least one scene");
  if (opt.n_sub.empty()) throw Error("opcount: --supersample needs at least one N_sub");
  std::vector<int> per_axis;
  for (int n : opt.n_sub) per_axis.push_back(host::supersample_per_axis(n));
  if (opt.max_rays == 0) throw Error("opcount: --max-rays must be positive");
  if (!opt.png.empty()) plot::require_gnuplot();
  for (const auto& s : opt.scenes)
    if (s != "default" && !fs::exists(s)) throw Error("opcount: cannot open scene '" + s + "'");
  host::CameraSpec cam;
  cam.width = opt.width;
  cam.height = opt.height;
  cam.fov_deg = opt.fov_deg;
  host::make_frame(cam, host::ObjectTransform{}, host::FrameOptions{0.0, opt.k_max, 0.0});  // validates
  const double R = double(opt.width) * double(opt.height);

  nlohmann::json j;
  j["width"] = opt.width;
  j["height"] = opt.height;
  j["k_max"] = opt.k_max;
  j["max_rays"] = opt.max_rays;
  j["ideal"] = ideal_opcount(opt.width, opt.height, opt.k_max);
  j["scenes"] = nlohmann::json::array();
  std::vector<std::vector<std::string>> csv;
  csv.push_back({"scene", "S", "n_sub", "source", "rays", "proposed_add", "proposed_mul", "proposed_div",
                 "proposed_cmp", "proposed_shift", "proposed_total", "classic_coarse_total", "classic_uts_total",
                 "k_op_all", "k_op_alu", "k_op_mult", "k_op_uts_all", "eq21a_total", "measured_over_eq21a",
                 "coarse_node_visits_per_ray", "coarse_tri_tests_per_ray", "uts_tri_tests_per_ray"});
  for (const auto& row : j["ideal"]) {
    for (const char* which : {"paper", "ours"}) {
      const auto& p = row[which]["proposed"];
      const auto& s = row["paper"]["saarcor"];
      csv.push_back({std::string("ideal-") + which, std::to_string(row["S"].get<int>()),
                     std::to_string(row["n_sub"].get<int>()), "formula", fmt(R * row["n_sub"].get<int>(), 12),
                     fmt(p["add"], 12), fmt(p["mul"], 12), fmt(p["div"], 12), fmt(p["cmp"], 12), fmt(p["shift"], 12),
                     fmt(p["total"], 12), fmt(s["total"], 12), "", fmt(row[which]["k_op"]["all"], 6),
                     fmt(row[which]["k_op"]["alu"], 6), fmt(row[which]["k_op"]["mult"], 6), "",
                     fmt(row["paper"]["proposed"]["total"], 12), "", "", "", ""});
    }
  }
  std::vector<std::string> labels;
  std::vector<std::vector<double>> k_all, k_alu, k_mult;
  for (const auto& scene : opt.scenes) {
    cost::MeasureOptions mo;
    mo.scene.mesh = scene == "default" ? "" : scene;
    mo.cam = cam;
    mo.per_axis = per_axis;
    mo.max_rays = opt.max_rays;
    mo.threads = opt.threads;
    mo.k_max = opt.k_max;
    mo.classic_uts = opt.classic_uts;
    if (!opt.quiet) std::cerr << "opcount: " << scene_label(scene) << " ...\n";
    const cost::SceneCounts sc = cost::measure_scene(mo);
    nlohmann::json js;
    js["scene"] = scene_label(scene);
    js["path"] = sc.name;
    js["uts_triangles"] = sc.uts_triangles;
    js["coarse_triangles"] = sc.coarse_triangles;
    js["points"] = nlohmann::json::array();
    labels.push_back(scene_label(scene));
    std::vector<double> ya(6, std::nan("")), yl(6, std::nan("")), ym(6, std::nan(""));
    for (const cost::ScenePoint& p : sc.points) {
      const cost::Ops prop = p.proposed.total();
      const cost::Ops cc = p.saarcor_coarse(), cu = p.saarcor_uts();
      nlohmann::json stages;
      for (int s = 0; s < cost::N_STAGES; ++s) stages[cost::stage_name(s)] = ops_json(p.proposed.stage[s]);
      const cost::FrameOps& f = p.proposed;
      nlohmann::json pj = {
          {"S", p.S},
          {"n_sub", p.S * p.S},
          {"rays", p.rays},
          {"events", {{"strip_vertices", f.strip_vertices}, {"triangles", f.triangles}, {"decided", f.decided},
                      {"fact_tests", f.fact_tests}, {"cross_products", f.cross_products},
                      {"split_vertices", f.split_vertices}, {"fact_passes", f.fact_passes}, {"hits", f.hits},
                      {"normals_coded", f.normals}, {"triangles_split", p.counters.triangles_split},
                      {"split_children", p.counters.split_children}, {"max_split_depth", p.counters.max_depth}}},
          {"proposed", {{"stages", stages}, {"total", ops_json(prop)}, {"per_ray", prop.total() / double(p.rays)}}},
          {"classic_coarse", trace_json(p.classic_coarse)},
          {"k_op_coarse", k_op(cc, prop)},
          {"eq21a", ops_json(p.eq21a_pred)},
          {"eq21b_coarse", ops_json(p.eq21b_coarse)},
          {"measured_over_eq21a", ratio(prop.total(), p.eq21a_pred.total())},
          {"seconds_proposed", p.seconds_proposed},
          {"seconds_classic", p.seconds_classic}};
      if (opt.classic_uts) {
        pj["classic_uts"] = trace_json(p.classic_uts);
        pj["k_op_uts"] = k_op(cu, prop);
      }
      js["points"].push_back(pj);
      const int xi = log2i(p.S);
      ya[xi] = ratio(cc.total(), prop.total());
      yl[xi] = ratio(cc.alu(), prop.alu());
      ym[xi] = ratio(cc.mult(), prop.mult());
      const auto& ct = p.classic_coarse.counts;
      const double cr = ct.rays ? double(ct.rays) : 1.0;
      const double ur = p.classic_uts.counts.rays ? double(p.classic_uts.counts.rays) : 1.0;
      csv.push_back({scene_label(scene), std::to_string(p.S), std::to_string(p.S * p.S), "measured",
                     std::to_string(p.rays), fmt(prop.add, 12), fmt(prop.mul, 12), fmt(prop.div, 12),
                     fmt(prop.cmp, 12), fmt(prop.shift, 12), fmt(prop.total(), 12), fmt(cc.total(), 12),
                     opt.classic_uts ? fmt(cu.total(), 12) : "", fmt(ratio(cc.total(), prop.total()), 6),
                     fmt(ratio(cc.alu(), prop.alu()), 6), fmt(ratio(cc.mult(), prop.mult()), 6),
                     opt.classic_uts ? fmt(ratio(cu.total(), prop.total()), 6) : "", fmt(p.eq21a_pred.total(), 12),
                     fmt(ratio(prop.total(), p.eq21a_pred.total()), 6), fmt(double(ct.node_visits) / cr, 6),
                     fmt(double(ct.tri_tests) / cr, 6),
                     opt.classic_uts ? fmt(double(p.classic_uts.counts.tri_tests) / ur, 6) : ""});
    }
    // 32x32: the datapath cannot split that deep; eq. (21) with this scene's T_scene and the
    // triangles per ray measured at the finest measured point.
    const cost::ScenePoint& last = sc.points.back();
    const double s32 = 32.0 * 32.0;
    const double t_ray_p = double(last.counters.hits) / double(last.rays);
    const auto& lc = last.classic_coarse.counts;
    const double t_ray_c = lc.rays ? double(lc.tri_tests) / double(lc.rays) : 0.0;
    const cost::Ops p32 = cost::eq21a(double(last.counters.triangles_in), 5, t_ray_p, R, s32);
    const cost::Ops c32 = cost::eq21b(R, s32, t_ray_c);
    js["formula_32x32"] = {{"eq21a", ops_json(p32)}, {"eq21b", ops_json(c32)}, {"k_op", k_op(c32, p32)},
                           {"t_ray_proposed", t_ray_p}, {"t_ray_classic", t_ray_c},
                           {"note", "formula only (eq. 21 with Table 3's costs): the datapath splits at most S = 16"}};
    // The same formula scaled to this scene's measured counts: the proposed count grows from the
    // finest measured point as eq. (21a) does, the classic count in proportion to the rays (its
    // cost per ray is fixed by the geometry).
    if (last.S == 16) {
      const cost::Ops p16 = cost::eq21a(double(last.counters.triangles_in), 4, t_ray_p, R, 256.0);
      const cost::Ops ps = (p32.total() / p16.total()) * last.proposed.total();
      const cost::Ops cs = (R * s32 / double(last.rays)) * last.saarcor_coarse();
      js["scaled_32x32"] = {{"proposed", ops_json(ps)}, {"classic_coarse", ops_json(cs)}, {"k_op", k_op(cs, ps)},
                            {"note", "formula-scaled: measured 16x16 x eq. (21a) growth 16x16 -> 32x32; classic x 4"}};
      ya[5] = ratio(cs.total(), ps.total());
      yl[5] = ratio(cs.alu(), ps.alu());
      ym[5] = ratio(cs.mult(), ps.mult());
      csv.push_back({scene_label(scene), "32", "1024", "formula-scaled", fmt(R * s32, 12), fmt(ps.add, 12),
                     fmt(ps.mul, 12), fmt(ps.div, 12), fmt(ps.cmp, 12), fmt(ps.shift, 12), fmt(ps.total(), 12),
                     fmt(cs.total(), 12), "", fmt(ratio(cs.total(), ps.total()), 6), fmt(ratio(cs.alu(), ps.alu()), 6),
                     fmt(ratio(cs.mult(), ps.mult()), 6), "", "", "", "", "", ""});
    }
    csv.push_back({scene_label(scene), "32", "1024", "formula", fmt(R * s32, 12), fmt(p32.add, 12), fmt(p32.mul, 12),
                   fmt(p32.div, 12), fmt(p32.cmp, 12), fmt(p32.shift, 12), fmt(p32.total(), 12),
                   fmt(c32.total(), 12), "", fmt(ratio(c32.total(), p32.total()), 6),
                   fmt(ratio(c32.alu(), p32.alu()), 6), fmt(ratio(c32.mult(), p32.mult()), 6), "",
                   fmt(p32.total(), 12), "", "", fmt(t_ray_c, 6), ""});
    j["scenes"].push_back(js);
    k_all.push_back(ya);
    k_alu.push_back(yl);
    k_mult.push_back(ym);
  }

  if (!opt.csv.empty())
    write_file_atomic(opt.csv, [&](std::ostream& o) {
      for (const auto& r : csv) o << sweep::csv_line(r) << "\n";
    });
  if (!opt.png.empty()) {
    const fs::path p(opt.png);
    const std::string stem = (p.parent_path() / p.stem()).string();
    const char* kinds[3] = {"all", "alu", "mult"};
    const char* titles[3] = {"all operations", "arithmetic-logic (add, cmp, shift)", "multiplicative (mul, div)"};
    for (int kind = 0; kind < 3; ++kind) {
      plot::Chart c;
      c.title = std::string("K_op = classic / proposed, ") + titles[kind] + " (" + std::to_string(opt.width) + "x" +
                std::to_string(opt.height) + ")";
      c.x_label = "supersampling (32x32: formula only; real scenes formula-scaled from 16x16)";
      c.y_label = "K_op";
      c.log_y = true;
      for (int S = 1; S <= 32; S *= 2) c.categories.push_back(per_axis_label(S));
      plot::Series paper{"ideal, eq. 21 (Table 3 costs)", plot::palette(0), 0, {}, {}, {}};
      plot::Series ours{"ideal, this processor's costs", plot::palette(1), 1, {}, {}, {}};
      for (const auto& row : j["ideal"]) {
        paper.y.push_back(row["paper"]["k_op"][kinds[kind]].get<double>());
        ours.y.push_back(row["ours"]["k_op"][kinds[kind]].get<double>());
      }
      c.series.push_back(paper);
      c.series.push_back(ours);
      for (std::size_t si = 0; si < labels.size(); ++si) {
        plot::Series s{labels[si] + " (measured, coarse mesh)", plot::palette(si + 2), int(si + 2) % 6, {}, {}, {}};
        s.y = kind == 0 ? k_all[si] : kind == 1 ? k_alu[si] : k_mult[si];
        c.series.push_back(s);
      }
      c.lines.push_back({1.0, "K_op = 1", {120, 120, 120}});
      plot::write(c, kind == 0 ? opt.png : stem + "_" + kinds[kind] + ".png");
    }
  }
  if (!opt.json.empty()) write_file_atomic(opt.json, [&](std::ostream& o) { o << j.dump(2) << "\n"; });
  if (!opt.quiet) {
    std::ostringstream md;
    md << "| scene | S×S | proposed ops | per ray | classic (coarse) ops | K_op all | K_op ALU | K_op mult | "
          "classic on UTS ops | K_op (UTS) | eq. 21a | measured / 21a |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& row : j["ideal"])
      md << "| ideal (eq. 21) | " << per_axis_label(row["S"]) << " | " << fmt(row["paper"]["proposed"]["total"])
         << " | " << fmt(row["paper"]["proposed"]["total"].get<double>() / (R * row["n_sub"].get<int>())) << " | "
         << fmt(row["paper"]["saarcor"]["total"]) << " | " << fmt(row["paper"]["k_op"]["all"]) << " | "
         << fmt(row["paper"]["k_op"]["alu"]) << " | " << fmt(row["paper"]["k_op"]["mult"]) << " | | | | |\n";
    for (const auto& s : j["scenes"]) {
      for (const auto& p : s["points"])
        md << "| " << s["scene"].get<std::string>() << " | " << per_axis_label(p["S"]) << " | "
           << fmt(p["proposed"]["total"]["total"]) << " | " << fmt(p["proposed"]["per_ray"]) << " | "
           << fmt(p["classic_coarse"]["saarcor_ops"]["total"]) << " | " << fmt(p["k_op_coarse"]["all"]) << " | "
           << fmt(p["k_op_coarse"]["alu"]) << " | " << fmt(p["k_op_coarse"]["mult"]) << " | "
           << (p.contains("classic_uts") ? fmt(p["classic_uts"]["saarcor_ops"]["total"]) : "—") << " | "
           << (p.contains("k_op_uts") ? fmt(p["k_op_uts"]["all"]) : "—") << " | " << fmt(p["eq21a"]["total"])
           << " | " << fmt(p["measured_over_eq21a"]) << " |\n";
      const auto& f = s["formula_32x32"];
      md << "| " << s["scene"].get<std::string>() << " | 32x32 (formula) | " << fmt(f["eq21a"]["total"]) << " | | "
         << fmt(f["eq21b"]["total"]) << " | " << fmt(f["k_op"]["all"]) << " | " << fmt(f["k_op"]["alu"]) << " | "
         << fmt(f["k_op"]["mult"]) << " | | | | |\n";
      if (s.contains("scaled_32x32")) {
        const auto& g = s["scaled_32x32"];
        md << "| " << s["scene"].get<std::string>() << " | 32x32 (formula-scaled) | " << fmt(g["proposed"]["total"])
           << " | | " << fmt(g["classic_coarse"]["total"]) << " | " << fmt(g["k_op"]["all"]) << " | "
           << fmt(g["k_op"]["alu"]) << " | " << fmt(g["k_op"]["mult"]) << " | | | | |\n";
      }
    }
    std::cout << md.str();
  }
  return j;
}

// ---- ptp bench ------------------------------------------------------------------------------------

namespace {

struct BenchRow {
  std::string scene, model, precision, coverage;
  int width = 0, height = 0, n_sub = 1, m = 0;
  double seconds = std::nan(""), build_seconds = std::nan(""), prep_seconds = std::nan("");
  double cycles_per_triangle = std::nan(""), ops = std::nan(""), ops_per_ray = std::nan("");
  double l_max = 0.0;  // the UTS's L_max (world units) for depth_beyond_lmax; 0: not judged
  uint64_t triangles = 0;
  exact::Metrics e;
  bool has_error = false;
  std::string sha, note;
};

// coverage: the processor's coverage mode (bbox | exact; empty for Embree). extra_coverage: samples
// the row hits and the truth misses, as a fraction of the truth's hits; holes_inside: truth hits
// missed whose 8 neighbours the truth hits; depth_beyond_lmax: |Δdepth| > L_max, fraction of the
// samples both hit. cycles_per_triangle: the cycle model's (tlm: its modelled pipeline cycles).
// ops: the frame's operation count (models/cost, the fast model's counters) and per sample ray.
const std::vector<std::string> BENCH_COLUMNS = {
    "scene", "width", "height", "n_sub", "model", "precision", "coverage", "m", "seconds", "build_seconds",
    "prep_seconds", "triangles", "samples", "coverage_mismatch", "extra_coverage", "holes_inside",
    "depth_rel_mean", "depth_rel_p99", "depth_beyond_lmax", "normal_deg_mean", "normal_deg_p99",
    "silhouette_px_mean", "silhouette_px_p99", "cycles_per_triangle", "ops", "ops_per_ray", "fb_sha256", "note"};

std::vector<std::string> row_fields(const BenchRow& r) {
  auto f = [](double v) { return fmt(v, 6); };
  auto opt = [&](double v) { return std::isfinite(v) ? fmt(v, 12) : std::string(); };
  const bool e = r.has_error;
  return {r.scene, std::to_string(r.width), std::to_string(r.height), std::to_string(r.n_sub), r.model,
          r.precision, r.coverage, r.m ? std::to_string(r.m) : "", f(r.seconds), f(r.build_seconds),
          f(r.prep_seconds), std::to_string(r.triangles), e ? std::to_string(r.e.samples) : "",
          e ? f(r.e.mismatch_fraction()) : "", e ? f(r.e.hit_b ? double(r.e.only_a) / double(r.e.hit_b) : 0.0) : "",
          e ? std::to_string(r.e.holes_inside) : "", e ? f(r.e.depth_rel.mean) : "", e ? f(r.e.depth_rel.p99) : "",
          e && r.l_max > 0 ? f(r.e.depth_beyond_lmax_fraction()) : "", e ? f(r.e.normal_two_sided_deg.mean) : "",
          e ? f(r.e.normal_two_sided_deg.p99) : "", e ? f(r.e.silhouette_a_to_b.mean) : "",
          e ? f(r.e.silhouette_a_to_b.p99) : "", opt(r.cycles_per_triangle), opt(r.ops),
          std::isfinite(r.ops_per_ray) ? f(r.ops_per_ray) : "", r.sha, r.note};
}

double secs_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The frame ptp render makes for a prepared scene (default camera at D_min, near D_min / 8).
host::Frame render_frame(const host::PreparedScene& sc, host::CameraSpec cam, int k_max, bool coverage_exact = false) {
  host::place_default_camera(sc, cam);
  host::FrameOptions fo;
  fo.near = sc.uts.d_min / 8.0;
  fo.k_max = k_max;
  fo.coverage_exact = coverage_exact;
  fo.object_radius = sc.stream.radius;
  return host::make_frame(cam, sc.stream.xf, fo);
}

// The double-precision reference (models/reference) on the decoded UTS, as a sample buffer.
exact::SampleBuffer reference_samples(const host::PreparedScene& sc, const host::Frame& fr, double* seconds) {
  const ref::Config rc{fr.cam.eye, fr.f_w, fr.z_w, fr.y_w, fr.p_sub, fr.ws, fr.hs, sc.uts.d_min / 8.0, fr.regs.k_max};
  std::vector<glm::dvec3> pos;
  std::vector<std::array<uint32_t, 3>> tris;
  for (const auto& t : host::decode_triangles(sc.stream.view())) {
    const uint32_t b = uint32_t(pos.size());
    for (int q = 0; q < 3; ++q) pos.push_back(host::grid_to_world(sc.stream.xf, t[q].data()));
    tris.push_back({b, b + 1, b + 2});
  }
  ref::FrameBuffer rfb;
  const auto t0 = std::chrono::steady_clock::now();
  ref::render(rc, pos, tris, rfb);
  *seconds = secs_since(t0);
  exact::SampleBuffer sb;
  sb.width = fr.cam.width;
  sb.height = fr.cam.height;
  sb.S = fr.S;
  sb.source = "double";
  sb.s.resize(rfb.t.size());
  for (std::size_t i = 0; i < rfb.t.size(); ++i) {
    if (!std::isfinite(rfb.t[i])) continue;
    exact::Sample& x = sb.s[i];
    x.hit = true;
    x.dist = std::sqrt(rfb.t[i]);  // t = |h V_vm|^2 in world units^2
    const int col = int(i % std::size_t(fr.ws)), row = int(i / std::size_t(fr.ws));
    x.p = fr.cam.eye + x.dist * glm::normalize(fr.ray_dir(col, row));
    x.ng = x.ns = glm::dvec3(rfb.n[i]);
  }
  return sb;
}

// A model run in a child process (`ptp render --uts`): SystemC elaborates once per process, and
// a child keeps the bench's memory apart. Returns false (with the reason in note) on failure.
bool child_render(const std::string& bin, const std::string& uts, const std::string& model, const host::CameraSpec& cam,
                  const std::string& coverage, int threads, const std::string& work, FrameBuffer* fb,
                  nlohmann::json* summary, std::string* note) {
  const std::string fbf = work + "/child.fb", js = work + "/child.json", log = work + "/child.log";
  std::ostringstream cmd;
  cmd << sweep::shell_quote(bin) << " render --uts " << sweep::shell_quote(uts) << " --model " << model << " --width "
      << cam.width << " --height " << cam.height << " --fov " << fmt(cam.fov_deg, 17) << " --supersample " << cam.n_sub
      << " --coverage " << coverage << " --threads " << threads << " --png '' --fb " << sweep::shell_quote(fbf) << " --json " << sweep::shell_quote(js)
      << " --no-cull --quiet > " << sweep::shell_quote(log) << " 2>&1";  // the processor's own frame, as fast
  const int rc = std::system(cmd.str().c_str());
  if (rc != 0) {
    std::ifstream in(log);
    std::string line, all;
    while (std::getline(in, line)) all += line + " ";
    *note = "ptp render --model " + model + " failed: " + all.substr(0, 200);
    for (const std::string& f : {fbf, js, log}) std::remove(f.c_str());
    return false;
  }
  *fb = read_fb_file(fbf);
  std::ifstream in(js);
  *summary = nlohmann::json::parse(in);
  std::remove(fbf.c_str());
  std::remove(js.c_str());
  std::remove(log.c_str());
  return true;
}

}  // namespace

const std::vector<std::string>& bench_columns() { return BENCH_COLUMNS; }

nlohmann::json run_bench(const BenchOptions& in) {
  BenchOptions opt = in;
  if (opt.quick) {
    opt.scenes = {"default"};
    opt.width = 64;
    opt.height = 48;
    opt.n_sub = {1, 4};
    opt.m = {32};
    opt.cycle_max_nsub = 4;
    opt.coverage = {"bbox", "exact"};
  }
  if (opt.scenes.empty()) throw Error("bench: --scenes needs at least one scene");
  if (opt.n_sub.empty()) throw Error("bench: --supersample needs at least one N_sub");
  if (opt.m.empty()) throw Error("bench: --m needs at least one M");
  if (opt.coverage.empty()) throw Error("bench: --coverage needs at least one mode (bbox, exact)");
  for (const auto& c : opt.coverage)
    if (c != "bbox" && c != "exact") throw Error("bench: unknown coverage mode '" + c + "' (bbox, exact)");
  plot::require_gnuplot();  // its plots (before any run)
  for (int n : opt.n_sub) host::supersample_per_axis(n);
  for (int m : opt.m)
    if (m < 2 || m > 1024) throw Error("bench: M must lie in 2..1024 (got " + std::to_string(m) + ")");
  for (const auto& mo : opt.models)
    if (mo != "fast" && mo != "tlm" && mo != "cycle") throw Error("bench: unknown model '" + mo + "' (fast, tlm, cycle)");
  for (const auto& s : opt.scenes)
    if (s != "default" && !fs::exists(s)) throw Error("bench: cannot open scene '" + s + "'");
  if (opt.threads < 0) throw Error("bench: --threads must be >= 0 (0 = one per core)");
  if (opt.out.empty()) throw Error("bench: --out needs a directory");
  host::CameraSpec cam0;
  cam0.width = opt.width;
  cam0.height = opt.height;
  cam0.fov_deg = opt.fov_deg;
  host::make_frame(cam0, host::ObjectTransform{}, host::FrameOptions{});  // validates the frame
  // The truth's, a model's and a variant's sample buffers are held at once: refuse a frame that
  // cannot fit before any work (1024x768 at N_sub 64 would need about 13 GB).
  const int n_max = *std::max_element(opt.n_sub.begin(), opt.n_sub.end());
  const double gb = 3.0 * double(opt.width) * double(opt.height) * double(n_max) * double(sizeof(exact::Sample)) / 1e9;
  if (gb > opt.max_memory_gb)
    throw Error("bench: " + std::to_string(opt.width) + "x" + std::to_string(opt.height) + " at N_sub " +
                std::to_string(n_max) + " needs about " + fmt(gb, 3) + " GB of sample buffers (limit --max-memory-gb " +
                fmt(opt.max_memory_gb, 3) + "): lower the resolution or N_sub");
  fs::create_directories(opt.out);
  const std::string work = (fs::path(opt.out) / "work").string();
  fs::create_directories(work);
  const std::string bin = fs::read_symlink("/proc/self/exe").string();
  const int m_ref = std::find(opt.m.begin(), opt.m.end(), 32) != opt.m.end() ? 32 : opt.m.front();
  const int k_max = 6;
  auto say = [&](const std::string& s) {
    if (!opt.quiet) std::cerr << "bench: " << s << "\n";
  };

  std::vector<BenchRow> rows;
  for (const auto& scene : opt.scenes) {
    const std::string label = scene_label(scene);
    host::SceneOptions so;
    so.mesh = scene == "default" ? "" : scene;
    // the prepared scene per M (the refinement does not depend on M, the quantisation does)
    std::vector<host::PreparedScene> prepared;
    for (int m : opt.m) {
      so.m = m;
      say(label + ": prepare M = " + std::to_string(m));
      prepared.push_back(host::prepare_scene(so, cam0));
    }
    const host::PreparedScene& ref_sc = prepared[std::size_t(std::find(opt.m.begin(), opt.m.end(), m_ref) - opt.m.begin())];
    so.m = m_ref;
    exact::Options eo;
    eo.threads = opt.threads;
    say(label + ": ground truth (finer refinement) and Embree scenes");
    auto t0 = std::chrono::steady_clock::now();
    const exact::Geometry g_truth = exact::truth_geometry(so, ref_sc.uts, ref_sc.uts_triangles, opt.truth_factor);
    const double truth_prep = secs_since(t0);
    const exact::Scene truth(g_truth, eo);
    std::unique_ptr<exact::Geometry> g_uts, g_classic;
    std::unique_ptr<exact::Scene> s_uts, s_classic;
    if (opt.embree) {
      g_uts = std::make_unique<exact::Geometry>(exact::uts_geometry(ref_sc.stream));
      g_classic = std::make_unique<exact::Geometry>(exact::classic_geometry(so));
      s_uts = std::make_unique<exact::Scene>(*g_uts, eo);
      s_classic = std::make_unique<exact::Scene>(*g_classic, eo);
    }
    // .uts files for the child processes (tlm, cycle)
    std::vector<std::string> uts_files;
    const bool children = std::any_of(opt.models.begin(), opt.models.end(), [](const std::string& m) { return m != "fast"; });
    for (std::size_t mi = 0; mi < opt.m.size(); ++mi) {
      uts_files.push_back(work + "/" + label + "_m" + std::to_string(opt.m[mi]) + ".uts");
      if (children) host::write_uts(prepared[mi], uts_files.back());
    }
    for (int n_sub : opt.n_sub) {
      host::CameraSpec cam = cam0;
      cam.n_sub = n_sub;
      const host::Frame fr_ref = render_frame(ref_sc, cam, k_max);
      say(label + ": N_sub = " + std::to_string(n_sub) + ": truth");
      exact::Timing tt;
      const exact::SampleBuffer truth_sb = truth.trace(fr_ref, &tt);
      auto base = [&](const std::string& model, const std::string& prec, int m) {
        BenchRow r;
        r.scene = label;
        r.model = model;
        r.precision = prec;
        r.width = cam.width;
        r.height = cam.height;
        r.n_sub = n_sub;
        r.m = m;
        return r;
      };
      {
        BenchRow r = base("embree-truth", "float+double", 0);
        r.build_seconds = truth.build_seconds();
        r.seconds = truth.build_seconds() + tt.trace_seconds;
        r.prep_seconds = truth_prep;
        r.triangles = truth.triangles();
        r.l_max = ref_sc.uts.l_max;
        r.e = exact::compare(truth_sb, truth_sb, r.l_max);
        r.has_error = true;
        r.note = "the ground truth itself (refined to L_max / " + fmt(g_truth.refine_factor) + ")";
        rows.push_back(r);
      }
      if (opt.embree) {
        for (const exact::Scene* s : {s_uts.get(), s_classic.get()}) {
          exact::Timing t;
          const exact::SampleBuffer sb = s->trace(fr_ref, &t);
          BenchRow r = base(s == s_uts.get() ? "embree-exact-uts" : "embree-classic", "float+double",
                            s == s_uts.get() ? m_ref : 0);
          r.build_seconds = s->build_seconds();
          r.seconds = s->build_seconds() + t.trace_seconds;
          r.prep_seconds = s == s_uts.get() ? g_uts->seconds : g_classic->seconds;
          r.triangles = s->triangles();
          r.l_max = ref_sc.uts.l_max;
          r.e = exact::compare(sb, truth_sb, r.l_max);
          r.has_error = true;
          r.note = s == s_uts.get() ? "(a) the same UTS, exact intersections" : "(b) coarse mesh, Phong normals";
          rows.push_back(r);
        }
      }
      for (std::size_t mi = 0; mi < opt.m.size(); ++mi) {
        const host::PreparedScene& sc = prepared[mi];
        const int m = opt.m[mi];
        for (const auto& cov : opt.coverage) {
          const host::Frame fr = render_frame(sc, cam, k_max, cov == "exact");
          FrameBuffer fb;
          fb.reset(cam.width, cam.height, fr.S);
          fb.t_shift = fr.regs.t_shift;
          fb.delta_l = sc.stream.xf.delta_l;
          std::string fast_sha;
          double fast_ops = std::nan("");
          const double rays = double(fr.ws) * double(fr.hs);
          for (const auto& model : opt.models) {
            if (model == "cycle" && (n_sub > opt.cycle_max_nsub || m != m_ref)) continue;
            say(label + ": N_sub = " + std::to_string(n_sub) + ", M = " + std::to_string(m) + ", " + cov + ": " + model);
            BenchRow r = base(model, "fixed", m);
            r.coverage = cov;
            r.l_max = sc.uts.l_max;
            r.prep_seconds = sc.prep_seconds;
            r.triangles = sc.stream.stats.triangles;
            FrameBuffer mfb;
            if (model == "fast") {
              fb.reset(cam.width, cam.height, fr.S);
              const fast::Result res = fast::run(fr.regs, sc.stream.view(), fb, opt.threads);
              r.seconds = res.seconds;
              fast_ops = cost::frame_ops(res.counters, k_max, fr.regs.coverage_exact != 0).total().total();
              mfb = fb;
            } else {
              nlohmann::json js;
              if (!child_render(bin, uts_files[mi], model, cam, cov, opt.threads, work, &mfb, &js, &r.note)) {
                rows.push_back(r);
                continue;
              }
              r.seconds = js.value("model_seconds", std::nan(""));
              if (js.contains("bus_detail") && js["bus_detail"].contains("sim_wall_seconds"))
                r.seconds += js["bus_detail"]["sim_wall_seconds"].get<double>();
              if (js.contains("frame_seconds")) r.note = "simulated frame " + fmt(js["frame_seconds"].get<double>() * 1e3, 4) + " ms";
              if (js.contains("cycle")) r.cycles_per_triangle = js["cycle"].value("cycles_per_triangle", std::nan(""));
              else if (js.contains("pipeline_cycles") && r.triangles)
                r.cycles_per_triangle = js["pipeline_cycles"].get<double>() / double(r.triangles);
            }
            // the operation count is the datapath's (every model runs it bit for bit): fast's counters
            r.ops = fast_ops;
            r.ops_per_ray = fast_ops / rays;
            r.sha = fb_sha256(mfb);
            if (model == "fast") fast_sha = r.sha;
            else if (!fast_sha.empty() && r.sha != fast_sha) r.note += (r.note.empty() ? "" : "; ") + std::string("frame buffer differs from fast");
            r.e = exact::compare(exact::from_fb(mfb, &fr, sc.stream.xf.rot, model), truth_sb, r.l_max);
            r.has_error = true;
            rows.push_back(r);
          }
        }
        const host::Frame fr = render_frame(sc, cam, k_max);
        if (opt.reference && m == m_ref) {
          say(label + ": N_sub = " + std::to_string(n_sub) + ", M = " + std::to_string(m) + ": double reference");
          BenchRow r = base("reference", "double", m);
          r.prep_seconds = sc.prep_seconds;
          r.triangles = sc.stream.stats.triangles;
          r.coverage = "bbox";
          r.l_max = sc.uts.l_max;
          const exact::SampleBuffer sb = reference_samples(sc, fr, &r.seconds);
          r.e = exact::compare(sb, truth_sb, r.l_max);
          r.has_error = true;
          r.note = "the same algorithm in double (one thread)";
          rows.push_back(r);
        }
      }
    }
    for (const auto& f : uts_files) std::remove(f.c_str());
  }
  std::error_code ec;
  fs::remove(work, ec);

  // outputs: CSV, Markdown, JSON, one run-time-against-error chart per scene
  nlohmann::json j;
  j["width"] = opt.width;
  j["height"] = opt.height;
  j["rows"] = nlohmann::json::array();
  for (const auto& r : rows) {
    nlohmann::json o;
    const auto f = row_fields(r);
    for (std::size_t i = 0; i < BENCH_COLUMNS.size(); ++i) o[BENCH_COLUMNS[i]] = f[i];
    j["rows"].push_back(o);
  }
  const std::string dir = opt.out;
  write_file_atomic(dir + "/bench.csv", [&](std::ostream& o) {
    o << sweep::csv_line(BENCH_COLUMNS) << "\n";
    for (const auto& r : rows) o << sweep::csv_line(row_fields(r)) << "\n";
  });
  std::ostringstream md;
  md << "| scene | frame | N_sub | model | precision | coverage | M | seconds | triangles | coverage mismatch | "
        "extra coverage | depth > L_max | depth rel. mean | normal ° mean | normal ° p99 | silhouette px mean | "
        "silhouette px p99 | cycles / triangle | ops / ray | note |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : rows) {
    const bool e = r.has_error;
    const double extra = r.e.hit_b ? double(r.e.only_a) / double(r.e.hit_b) : 0.0;
    md << "| " << r.scene << " | " << r.width << "x" << r.height << " | " << r.n_sub << " | " << r.model << " | " << r.precision << " | "
       << r.coverage << " | " << (r.m ? std::to_string(r.m) : "") << " | " << fmt(r.seconds) << " | " << r.triangles << " | "
       << (e ? fmt(r.e.mismatch_fraction()) : "—") << " | " << (e ? fmt(extra) : "—") << " | "
       << (e && r.l_max > 0 ? fmt(r.e.depth_beyond_lmax_fraction()) : "—") << " | " << (e ? fmt(r.e.depth_rel.mean) : "—") << " | "
       << (e ? fmt(r.e.normal_two_sided_deg.mean) : "—") << " | " << (e ? fmt(r.e.normal_two_sided_deg.p99) : "—")
       << " | " << (e ? fmt(r.e.silhouette_a_to_b.mean) : "—") << " | " << (e ? fmt(r.e.silhouette_a_to_b.p99) : "—")
       << " | " << fmt(r.cycles_per_triangle) << " | " << fmt(r.ops_per_ray) << " | " << r.note << " |\n";
  }
  write_file_atomic(dir + "/bench.md", [&](std::ostream& o) { o << md.str(); });
  write_file_atomic(dir + "/bench.json", [&](std::ostream& o) { o << j.dump(2) << "\n"; });
  for (const auto& scene : opt.scenes) {
    const std::string label = scene_label(scene);
    std::vector<const BenchRow*> rs;
    for (const auto& r : rows)
      if (r.scene == label && r.has_error && std::isfinite(r.seconds) && r.model != "embree-truth") rs.push_back(&r);
    if (rs.empty()) continue;
    std::sort(rs.begin(), rs.end(), [](const BenchRow* a, const BenchRow* b) { return a->seconds < b->seconds; });
    // one series per renderer and coverage mode ("fast exact": the fast model with --coverage exact)
    auto family = [](const BenchRow& r) { return r.model + (r.coverage == "exact" ? " exact" : ""); };
    std::vector<std::string> families;
    for (const char* f : {"fast", "fast exact", "tlm", "tlm exact", "cycle", "cycle exact", "reference",
                          "embree-exact-uts", "embree-classic"})
      families.push_back(f);
    for (int metric = 0; metric < 2; ++metric) {
      plot::Chart c;
      c.title = label + ": " + (metric == 0 ? "normal error (two-sided, mean)" : "coverage mismatch") +
                " against run time (x: configurations by run time)";
      c.x_label = "configuration (N_sub, M) and seconds, fastest left";
      c.y_label = metric == 0 ? "degrees" : "fraction of samples";
      c.log_y = true;
      for (const BenchRow* r : rs)
        c.categories.push_back(std::to_string(r->n_sub) + "/" + (r->m ? std::to_string(r->m) : "-") + " " +
                               fmt(r->seconds, 2) + "s");
      for (std::size_t fi = 0; fi < families.size(); ++fi) {
        plot::Series s{families[fi], plot::palette(fi), int(fi) % 6, {}, {}, {}};
        bool any = false;
        for (const BenchRow* r : rs) {
          const double v = metric == 0 ? r->e.normal_two_sided_deg.mean : r->e.mismatch_fraction();
          s.y.push_back(family(*r) == families[fi] && v > 0 ? v : std::nan(""));
          any = any || family(*r) == families[fi];
        }
        if (any) c.series.push_back(s);
      }
      c.width = std::max(960, 70 * int(rs.size()) + 300);
      plot::write(c, dir + "/bench_" + label + (metric == 0 ? "_normal.png" : "_coverage.png"));
    }
  }
  if (!opt.quiet) std::cout << md.str();
  return j;
}

}  // namespace ptp
