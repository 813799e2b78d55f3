#include "tb/compare.hpp"

#include <algorithm>
#include <cmath>

#include "models/exact/exact.hpp"
#include "models/util/atomic_file.hpp"
#include "models/util/error.hpp"
#include "tb/image.hpp"
#include "tb/render.hpp"

namespace ptp {

namespace {
// black → red → yellow → white as x goes 0 → 1
void heat(double x, uint8_t* p) {
  x = std::min(1.0, std::max(0.0, x));
  const double r = std::min(1.0, 3.0 * x), g = std::min(1.0, std::max(0.0, 3.0 * x - 1.0)),
               b = std::max(0.0, 3.0 * x - 2.0);
  p[0] = uint8_t(std::lround(255 * r));
  p[1] = uint8_t(std::lround(255 * g));
  p[2] = uint8_t(std::lround(255 * b));
}

nlohmann::json timing_json(const exact::Geometry& g, const exact::Timing& t) {
  nlohmann::json j = {{"triangles", t.triangles},     {"geometry_seconds", g.seconds},
                      {"build_seconds", t.build_seconds}, {"trace_seconds", t.trace_seconds},
                      {"threads", t.threads},         {"rays", t.rays}};
  if (g.refine_factor > 0) {
    j["refine_factor"] = g.refine_factor;
    j["refine_edge"] = g.refine_edge;
  }
  return j;
}

nlohmann::json delta_p_json(const exact::DeltaP& d) {
  return {{"samples", d.samples},
          {"gamma_sample_rad", d.gamma_sample},
          {"bound_eq11_rad", d.bound},
          {"mean_rad", d.mean},
          {"p99_rad", d.p99},
          {"max_rad", d.max},
          {"max_over_gamma", d.gamma_sample > 0 ? d.max / d.gamma_sample : 0.0},
          {"over_bound", d.over_bound}};
}
}  // namespace

nlohmann::json write_diff_pngs(const exact::DiffFields& d, const std::string& prefix) {
  const int S = d.S, W = d.ws / S, H = d.hs / S;
  Image cov, dep, nrm;
  for (Image* im : {&cov, &dep, &nrm}) {
    im->width = W;
    im->height = H;
    im->rgb.assign(std::size_t(3) * W * H, 0);
  }
  const double colours[4][3] = {{0, 0, 0}, {150, 150, 150}, {235, 40, 40}, {40, 110, 255}};
  for (int py = 0; py < H; ++py)
    for (int px = 0; px < W; ++px) {
      double acc[3] = {0, 0, 0};
      double worst_d = -1, worst_n = -1;
      for (int sy = 0; sy < S; ++sy)
        for (int sx = 0; sx < S; ++sx) {
          const std::size_t i = std::size_t(py * S + sy) * d.ws + (px * S + sx);
          for (int q = 0; q < 3; ++q) acc[q] += colours[d.coverage[i]][q];
          if (d.depth_rel[i] == d.depth_rel[i]) worst_d = std::max(worst_d, double(d.depth_rel[i]));
          if (d.normal_deg[i] == d.normal_deg[i]) worst_n = std::max(worst_n, double(d.normal_deg[i]));
        }
      const std::size_t o = 3 * (std::size_t(py) * W + px);
      for (int q = 0; q < 3; ++q) cov.rgb[o + q] = uint8_t(std::lround(acc[q] / (S * S)));
      if (worst_d < 0) {
        dep.rgb[o + 2] = 60;  // not both hit: dark blue
      } else {
        const double x = worst_d > 0 ? (std::log10(worst_d) + 6.0) / 5.0 : 0.0;
        heat(x, &dep.rgb[o]);
      }
      if (worst_n < 0) nrm.rgb[o + 2] = 60;
      else heat(worst_n / 10.0, &nrm.rgb[o]);
    }
  const std::string pc = prefix + "_coverage.png", pd = prefix + "_depth.png", pn = prefix + "_normal.png";
  write_png(cov, pc);
  write_png(dep, pd);
  write_png(nrm, pn);
  return {{"coverage", pc}, {"depth", pd}, {"normal", pn}};
}

nlohmann::json compare_files(const CompareOptions& opt) {
  if (opt.a.empty() || opt.b.empty()) throw Error("compare needs two .fb files A and B");
  const FrameBuffer fa = read_fb_file(opt.a), fb = read_fb_file(opt.b);
  if (fa.width != fb.width || fa.height != fb.height || fa.S != fb.S)
    throw Error("compare: " + opt.a + " is " + std::to_string(fa.width) + "x" + std::to_string(fa.height) +
                " with S " + std::to_string(fa.S) + " but " + opt.b + " is " + std::to_string(fb.width) + "x" +
                std::to_string(fb.height) + " with S " + std::to_string(fb.S) + ": not the same frame");
  // Both files hold object-coordinate normals of the same object: angles need no rotation.
  const exact::SampleBuffer a = exact::from_fb(fa, nullptr, glm::dmat3(1.0), "fb:" + opt.a);
  const exact::SampleBuffer b = exact::from_fb(fb, nullptr, glm::dmat3(1.0), "fb:" + opt.b);
  nlohmann::json j;
  j["a"] = opt.a;
  j["b"] = opt.b;
  j["width"] = fa.width;
  j["height"] = fa.height;
  j["supersample_per_axis"] = fa.S;
  j["metrics"] = exact::to_json(exact::compare(a, b));
  if (!opt.diff_png.empty()) j["diff_png"] = write_diff_pngs(exact::diff_fields(a, b), opt.diff_png);
  if (!opt.json.empty()) write_file_atomic(opt.json, [&](std::ostream& out) { out << j.dump(2) << "\n"; });
  return j;
}

void validate_exact_options(const RenderOptions& opt) {
  for (const std::string* v : {&opt.reference, &opt.compare_to}) {
    if (v->empty()) continue;
    const exact::Variant x = exact::parse_variant(*v);
    if (x != exact::Variant::uts && !opt.uts.empty())
      throw Error(std::string(exact::variant_name(x)) +
                  " needs the source surface (--mesh or the default scene); a .uts file has only the UTS");
  }
  if (opt.truth_factor < 0 || !std::isfinite(opt.truth_factor) || (opt.truth_factor > 0 && opt.truth_factor < 1))
    throw Error("--truth-factor must be 0 (auto) or at least 1");
  if (opt.peer_speed < 0) throw Error("--peer-speed must be a positive repeat count");
  if (!opt.diff_png.empty() && opt.reference.empty() && opt.compare_to.empty())
    throw Error("--diff-png needs --reference or --compare");
}

nlohmann::json exact_hook(const RenderOptions& opt, const host::PreparedScene& sent, const host::Frame& fr,
                          FrameBuffer& fb) {
  nlohmann::json j;
  if (opt.reference.empty() && opt.compare_to.empty() && opt.peer_speed <= 0) return j;
  // Every triangle of the surface, also of a moving frame whose culled chunks were never encoded
  host::PreparedScene whole_sc;
  if (sent.whole) {
    whole_sc = sent;
    whole_sc.stream = *sent.whole;
  }
  const host::PreparedScene& sc = sent.whole ? whole_sc : sent;
  const glm::dmat3& rot = sc.stream.xf.rot;
  exact::Options eo;
  eo.threads = opt.threads;
  exact::SampleBuffer written = exact::from_fb(fb, &fr, rot, opt.model);
  exact::DiffFields diff;
  bool have_diff = false;
  auto delta_p = [&]() { return delta_p_json(exact::delta_p(fr, sc.stream, opt.threads)); };
  if (!opt.reference.empty()) {
    const exact::Variant v = exact::parse_variant(opt.reference);
    const exact::Geometry g = exact::make_geometry(v, sc, opt.scene, opt.truth_factor);
    exact::Timing tm;
    exact::SampleBuffer ref = exact::render(g, fr, eo, &tm);
    nlohmann::json r = {{"variant", exact::variant_name(v)}, {"samples_hit", ref.hits()}};
    r.update(timing_json(g, tm));
    const exact::Metrics m = exact::compare(written, ref, sc.uts.l_max);
    r["metrics_model_vs_reference"] = exact::to_json(m);
    if (v == exact::Variant::uts) r["delta_p"] = delta_p();
    diff = exact::diff_fields(written, ref);
    have_diff = true;
    FrameBuffer rf = exact::to_fb(ref, fb, rot);
    r["fb_sha256"] = fb_sha256(rf);
    fb = std::move(rf);  // --png and --fb write the reference
    written = std::move(ref);
    j["reference"] = std::move(r);
  }
  if (!opt.compare_to.empty()) {
    const exact::Variant v = exact::parse_variant(opt.compare_to);
    const exact::Geometry g = exact::make_geometry(v, sc, opt.scene, opt.truth_factor);
    exact::Timing tm;
    const exact::SampleBuffer other = exact::render(g, fr, eo, &tm);
    nlohmann::json c = {{"variant", exact::variant_name(v)}, {"written", written.source}};
    c.update(timing_json(g, tm));
    c["metrics"] = exact::to_json(exact::compare(written, other, sc.uts.l_max));
    if (opt.reference.empty() && v == exact::Variant::uts) c["delta_p"] = delta_p();
    diff = exact::diff_fields(written, other);
    have_diff = true;
    j["compare"] = std::move(c);
  }
  if (!opt.diff_png.empty() && have_diff) j["diff_png"] = write_diff_pngs(diff, opt.diff_png);
  if (opt.peer_speed > 0) {
    const exact::PeerSpeed ps = exact::peer_speed(sc, fr, opt.threads, opt.peer_speed);
    j["peer_speed"] = {{"triangles", ps.triangles},
                       {"threads", ps.threads},
                       {"repeat", ps.repeat},
                       {"fast_seconds", ps.fast_seconds},
                       {"embree_decode_seconds", ps.decode_seconds},
                       {"embree_build_seconds", ps.build_seconds},
                       {"embree_trace_seconds", ps.trace_seconds},
                       {"embree_build_low_seconds", ps.build_low_seconds},
                       {"embree_trace_low_seconds", ps.trace_low_seconds},
                       {"embree_dynamic_seconds", ps.dynamic_seconds()},
                       {"embree_refit_seconds", ps.refit_seconds},
                       {"embree_trace_refit_seconds", ps.trace_refit_seconds},
                       {"embree_refit_dynamic_seconds", ps.refit_dynamic_seconds()},
                       {"fast_speedup_refit", ps.fast_seconds > 0 ? ps.refit_dynamic_seconds() / ps.fast_seconds : 0.0},
                       {"embree_static_seconds", ps.static_seconds()},
                       {"fast_speedup_dynamic", ps.speedup_dynamic()},
                       {"fast_speedup_static", ps.speedup_static()},
                       {"fast_cpu_seconds", ps.fast_cpu_seconds},
                       {"embree_trace_cpu_seconds", ps.trace_cpu_seconds},
                       {"embree_trace_low_cpu_seconds", ps.trace_low_cpu_seconds},
                       {"embree_static_cpu_seconds", ps.static_cpu_seconds()},
                       {"embree_dynamic_cpu_seconds", ps.dynamic_cpu_seconds()},
                       {"fast_cpu_speedup_static",
                        ps.fast_cpu_seconds > 0 ? ps.static_cpu_seconds() / ps.fast_cpu_seconds : 0.0}};
  }
  return j;
}

}  // namespace ptp
