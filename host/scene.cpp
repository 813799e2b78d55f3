#include "host/scene.hpp"

#include <chrono>
#include <cmath>

#include "host/default_scene.hpp"
#include "models/util/error.hpp"

namespace ptp::host {

PreparedScene prepare_scene(const SceneOptions& opt, const CameraSpec& cam) {
  const auto t0 = std::chrono::steady_clock::now();
  // 0 means "the default"; anything else must be a usable value (never a silent fallback).
  if (!(opt.d_min >= 0.0) || !std::isfinite(opt.d_min)) throw Error("D_min must be positive (got " + std::to_string(opt.d_min) + ")");
  if (!(opt.gamma >= 0.0) || !(opt.gamma < M_PI)) throw Error("gamma must lie in (0, pi) radians (got " + std::to_string(opt.gamma) + ")");
  PreparedScene sc;
  Mesh mesh;
  if (opt.mesh.empty()) {
    sc.name = "default (trefoil-knot tube)";
    // Size and area of the analytic surface from a fine sampling (no refinement needed for that).
    const DefaultScene probe = make_default_scene(0.01);
    sc.bounds = bounds(probe.mesh);
    sc.area = surface_area(probe.mesh);
    sc.input_triangles = 2 * 48 * 6;
  } else {
    sc.name = opt.mesh;
    sc.from_file = true;
    mesh = load_mesh(opt.mesh, &sc.load);
    sc.bounds = bounds(mesh);
    sc.area = surface_area(mesh);
    sc.input_triangles = mesh.triangles.size();
  }
  const glm::dvec3 ext = sc.bounds.extent();
  const double size = std::max(ext.x, std::max(ext.y, ext.z));
  if (!(size > 0.0)) throw Error(sc.name + ": the surface has no extent");
  const double d_min = opt.d_min > 0 ? opt.d_min : dmin_eq15(size, cam);
  const double gamma = opt.gamma > 0 ? opt.gamma : pixel_gamma(cam);
  sc.uts = make_uts_params(d_min, gamma, opt.m, size, sc.area);
  if (sc.uts.n_t_estimate > 4.0 * double(opt.max_triangles))
    throw Error(sc.name + ": the UTS for D_min = " + std::to_string(d_min) + " would need about " +
                std::to_string(uint64_t(sc.uts.n_t_estimate)) + " triangles (limit " +
                std::to_string(opt.max_triangles) + "); raise --dmin");
  if (opt.mesh.empty()) {
    DefaultScene ds = make_default_scene(sc.uts.l_max, opt.max_triangles);
    sc.longest_edge = ds.longest_edge;
    mesh = std::move(ds.mesh);
  } else {
    refine_to_edge_length(mesh, sc.uts.l_max, opt.max_triangles, opt.refine);
    sc.longest_edge = longest_edge(mesh);
  }
  sc.uts_triangles = mesh.triangles.size();
  const GridMesh gm = quantize_mesh(mesh, sc.uts.delta_l);
  mesh = Mesh{};
  sc.quant_max_error = gm.quant_max_error;
  sc.quant_rms_error = gm.quant_rms_error;
  const int n_off = opt.offset_bits > 0 ? opt.offset_bits : int(std::lround(std::log2(double(opt.m)))) + 1;
  EncodeOptions eo;
  eo.n_off = n_off;
  eo.chunk_triangles = opt.chunk_triangles;
  eo.cone_deg = opt.chunk_cone_deg;
  sc.stream = encode(gm, eo);
  sc.prep_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return sc;
}

void place_default_camera(const PreparedScene& sc, CameraSpec& cam) {
  const glm::dvec3 c = sc.bounds.centre();
  const glm::dvec3 ext = sc.bounds.extent();
  cam.eye = c + glm::dvec3(0.0, 0.0, sc.uts.d_min + 0.5 * ext.z);
  cam.view = glm::dvec3(0.0, 0.0, -1.0);
  cam.up = glm::dvec3(0.0, 1.0, 0.0);
}

}  // namespace ptp::host
