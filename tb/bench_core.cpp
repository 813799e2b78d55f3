#include "tb/bench_core.hpp"

#include <cmath>

#include <glm/geometric.hpp>

#include "host/default_scene.hpp"
#include "host/encode.hpp"
#include "host/uts.hpp"
#include "models/fast/fast_model.hpp"
#include "models/util/atomic_file.hpp"
#include "models/util/error.hpp"

namespace ptp {

nlohmann::json bench_core(const BenchCoreOptions& opt) {
  if (opt.triangles < 1000) throw Error("--triangles must be at least 1000");
  if (opt.repeat < 1) throw Error("--repeat must be at least 1");
  host::CameraSpec cam;
  cam.width = opt.width;
  cam.height = opt.height;
  cam.n_sub = opt.n_sub;
  host::make_frame(cam, host::ObjectTransform{}, host::FrameOptions{});  // validates
  // Grid aspect about that of the knot's tube (length : circumference ~ 12 : 1).
  const double nt = double(opt.triangles);
  int nv = int(std::ceil(std::sqrt(nt / 2.0 / 12.0)));
  int nu = int(std::ceil(nt / 2.0 / nv));
  host::DefaultScene ds = host::make_knot_grid(nu, nv);
  const host::Bounds b = host::bounds(ds.mesh);
  const glm::dvec3 ext = b.extent();
  const double size = std::max(ext.x, std::max(ext.y, ext.z));
  const host::UtsParams uts = host::make_uts_params(host::dmin_eq15(size, cam), host::pixel_gamma(cam), 32, size,
                                                    host::surface_area(ds.mesh));
  const host::GridMesh gm = host::quantize_mesh(ds.mesh, uts.delta_l);
  ds = host::DefaultScene{};
  const host::EncodedStream es = host::encode(gm, 6);
  cam.eye = b.centre() + glm::dvec3(0, 0, uts.d_min + 0.5 * ext.z);
  cam.view = glm::dvec3(0, 0, -1);
  host::FrameOptions fo;
  fo.near = uts.d_min / 8;
  fo.object_radius = es.radius;
  const host::Frame fr = host::make_frame(cam, es.xf, fo);
  FrameBuffer fb;
  const dp::StreamView view = es.view();
  double best = 1e300, best_cpu = 1e300;
  fast::Result last;
  for (int r = 0; r < opt.repeat; ++r) {
    fb.reset(cam.width, cam.height, fr.S);
    last = fast::run(fr.regs, view, fb, opt.threads);
    best = std::min(best, last.seconds);
    best_cpu = std::min(best_cpu, last.cpu_seconds);
  }
  const dp::Counters& c = last.counters;
  nlohmann::json j;
  j["benchmark"] = "bench-core";
  j["model"] = "fast";
  j["triangles"] = c.triangles_in;
  j["strips"] = es.stats.strips;
  j["mean_strip_triangles"] = es.stats.mean_strip_triangles();
  j["bits_per_triangle"] = es.stats.bits_per_triangle();
  j["stream_bytes"] = es.bytes();
  j["width"] = cam.width;
  j["height"] = cam.height;
  j["supersample"] = cam.n_sub;
  j["threads"] = last.threads;
  j["repeat"] = opt.repeat;
  j["seconds_best"] = best;
  j["triangles_per_second"] = double(c.triangles_in) / best;
  // CPU time of the workers (best run): the cost of the work whatever else the machine runs
  j["cpu_seconds_best"] = best_cpu;
  j["cpu_ns_per_triangle"] = 1e9 * best_cpu / double(c.triangles_in);
  j["triangles_processed"] = c.triangles_processed();
  j["triangles_split"] = c.triangles_split;
  j["hits"] = c.hits;
  j["hit_fraction"] = double(c.hits) / double(c.triangles_processed());
  j["samples_written"] = fb.samples_written();
  j["fb_sha256"] = fb_sha256(fb);
  // Edge length of the bench surface relative to the UTS bound (sub-pixel check).
  {
    double longest = 0;
    for (const auto& t : gm.tri)
      for (int k = 0; k < 3; ++k) {
        const glm::dvec3 a = host::grid_to_world(gm.xf, gm.v[t[k]].data());
        const glm::dvec3 bb = host::grid_to_world(gm.xf, gm.v[t[(k + 1) % 3]].data());
        longest = std::max(longest, glm::length(bb - a));
      }
    j["longest_edge_over_l_max"] = longest / uts.l_max;
  }
  if (!opt.json.empty()) write_file_atomic(opt.json, [&](std::ostream& o) { o << j.dump(2) << "\n"; });
  return j;
}

}  // namespace ptp
