#include "tb/bench.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "host/camera.hpp"
#include "host/scene.hpp"
#include "host/uts.hpp"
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
      c.x_label = "supersampling (32x32: formula only)";
      c.y_label = "K_op";
      c.log_y = true;
      for (int S = 1; S <= 32; S *= 2) c.categories.push_back(per_axis_label(S));
      plot::Series paper{"ideal, eq. 21 (Table 3 costs)", plot::palette(0), 0, {}};
      plot::Series ours{"ideal, this processor's costs", plot::palette(1), 1, {}};
      for (const auto& row : j["ideal"]) {
        paper.y.push_back(row["paper"]["k_op"][kinds[kind]].get<double>());
        ours.y.push_back(row["ours"]["k_op"][kinds[kind]].get<double>());
      }
      c.series.push_back(paper);
      c.series.push_back(ours);
      for (std::size_t si = 0; si < labels.size(); ++si) {
        plot::Series s{labels[si] + " (measured, coarse mesh)", plot::palette(si + 2), int(si + 2) % 6, {}};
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
    }
    std::cout << md.str();
  }
  return j;
}

}  // namespace ptp
