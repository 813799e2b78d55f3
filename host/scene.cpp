#include "host/scene.hpp"

#include <chrono>
#include <cmath>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>

#include "host/default_scene.hpp"
#include "host/parallel.hpp"
#include "host/uts_reeval.hpp"
#include "models/util/error.hpp"

namespace ptp::host {

namespace {
glm::dmat3 rotation(const glm::dvec3& deg) {
  const glm::dvec3 r = deg * (M_PI / 180.0);
  const double cx = std::cos(r.x), sx = std::sin(r.x), cy = std::cos(r.y), sy = std::sin(r.y), cz = std::cos(r.z),
               sz = std::sin(r.z);
  const glm::dmat3 rx(1, 0, 0, 0, cx, sx, 0, -sx, cx);  // column-major
  const glm::dmat3 ry(cy, 0, -sy, 0, 1, 0, sy, 0, cy);
  const glm::dmat3 rz(cz, sz, 0, -sz, cz, 0, 0, 0, 1);
  return rz * ry * rx;
}

void check_placement(const Placement& p, const Deformation& d) {
  for (int q = 0; q < 3; ++q)
    if (!std::isfinite(p.translate[q]) || !std::isfinite(p.rotate_deg[q]))
      throw Error("object placement must be finite");
  if (!(p.scale > 0.0) || !std::isfinite(p.scale)) throw Error("object scale must be positive (got " + std::to_string(p.scale) + ")");
  if (!(d.amplitude >= 0.0 && d.amplitude <= 0.2)) throw Error("deformation amplitude must lie in 0..0.2 of the object size");
  if (!std::isfinite(d.phase)) throw Error("deformation phase must be finite");
}

// The travelling wave of Deformation on points of an object whose undeformed bounds are b:
// displacement along the shortest axis, varying along the longest.
struct Wave {
  int along = 0, across = 2;
  double lo = 0, len = 1, amp = 0, phase = 0;
  Wave(const Bounds& b, const Deformation& d) {
    const glm::dvec3 e = b.extent();
    for (int q = 0; q < 3; ++q) {
      if (e[q] > e[along]) along = q;
      if (e[q] < e[across]) across = q;
    }
    if (across == along) across = (along + 1) % 3;
    lo = b.lo[along];
    len = std::max(e[along], 1e-12);
    amp = d.amplitude * len;
    phase = d.phase;
  }
  void apply(glm::dvec3& p) const { p[across] += amp * std::sin(2.0 * M_PI * ((p[along] - lo) / len - phase)); }
  // Largest stretch of a short edge: 1 + |d(displacement)/d(along)|.
  double stretch() const { return 1.0 + amp * 2.0 * M_PI / len; }
};

void place(Mesh& m, const Placement& p) {
  if (p.identity()) return;
  const glm::dmat3 r = rotation(p.rotate_deg);
  for (auto& x : m.positions) x = r * (p.scale * x) + p.translate;
}
}  // namespace

PreparedScene prepare_scene(const SceneOptions& opt, const CameraSpec& cam) {
  const auto t0 = std::chrono::steady_clock::now();
  check_placement(opt.place, opt.deform);
  // 0 means "the default"; anything else must be a usable value (never a silent fallback).
  if (!(opt.d_min >= 0.0) || !std::isfinite(opt.d_min)) throw Error("D_min must be positive (got " + std::to_string(opt.d_min) + ")");
  if (!(opt.gamma >= 0.0) || !(opt.gamma < M_PI)) throw Error("gamma must lie in (0, pi) radians (got " + std::to_string(opt.gamma) + ")");
  PreparedScene sc;
  Mesh mesh;
  Adjacency neighbours;  // the edge refinement's adjacency of the UTS, for the encoder
  if (opt.mesh.empty()) {
    sc.name = "default (trefoil-knot tube)";
    // Size and area of the analytic surface from a fine sampling (no refinement needed for that).
    DefaultScene probe = make_default_scene(0.01);
    place(probe.mesh, opt.place);
    if (opt.deform.amplitude > 0) {
      const Wave w(bounds(probe.mesh), opt.deform);
      for (auto& x : probe.mesh.positions) w.apply(x);
    }
    sc.bounds = bounds(probe.mesh);
    sc.area = surface_area(probe.mesh);
    sc.input_triangles = 2 * 48 * 6;
  } else {
    sc.name = opt.mesh;
    sc.from_file = true;
    if (opt.on_stage) opt.on_stage("load");
    mesh = load_mesh(opt.mesh, &sc.load);
    place(mesh, opt.place);
    if (opt.record) {
      opt.record->input = mesh;
      opt.record->wave_bounds = bounds(mesh);
    }
    if (opt.deform.amplitude > 0) {  // before refinement: the refined surface meets eq. (1) as deformed
      const Wave w(bounds(mesh), opt.deform);
      for (auto& x : mesh.positions) w.apply(x);
    }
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
    // Generated on its parameter grid, then placed and deformed: refine for L_max shrunk by the
    // deformation's largest stretch so the deformed edges still meet eq. (1).
    Wave w(Bounds{}, opt.deform);
    Bounds wave_bounds;
    if (opt.deform.amplitude > 0) {
      DefaultScene probe = make_default_scene(0.01);
      place(probe.mesh, opt.place);
      wave_bounds = bounds(probe.mesh);
      w = Wave(wave_bounds, opt.deform);
    }
    DefaultScene ds = make_default_scene(sc.uts.l_max / (opt.deform.amplitude > 0 ? w.stretch() : 1.0), opt.max_triangles);
    mesh = std::move(ds.mesh);
    place(mesh, opt.place);
    if (opt.record) {  // the generated surface is its own UTS: its vertices move with the wave
      opt.record->input = mesh;
      DefaultScene probe = make_default_scene(0.01);
      place(probe.mesh, opt.place);
      opt.record->probe = std::move(probe.mesh.positions);
      opt.record->wave_bounds = opt.deform.amplitude > 0 ? wave_bounds : bounds(mesh);
    }
    if (opt.deform.amplitude > 0)
      for (auto& x : mesh.positions) w.apply(x);
    sc.longest_edge = opt.place.identity() && opt.deform.amplitude == 0 ? ds.longest_edge : longest_edge(mesh);
  } else {
    UtsBuildOptions bo = opt.build;
    bo.on_stage = opt.on_stage;
    bo.refine = opt.refine;
    bo.max_triangles = opt.max_triangles;
    if (opt.record) bo.trace = &opt.record->trace;
    bo.neighbours = &neighbours;
    build_uts(mesh, sc.uts.l_max, bo, &sc.build);
    if (opt.record) opt.record->refined = sc.build.method == "refine";
    // (the refinement measured it: one walk over the refined mesh less)
    sc.longest_edge = sc.build.method == "refine" && !mesh.triangles.empty() ? sc.build.refined_longest_edge : longest_edge(mesh);
  }
  sc.uts_triangles = mesh.triangles.size();
  if (opt.record) {
    opt.record->uts_triangles = mesh.triangles;
    opt.record->generated = opt.mesh.empty();
  }
  if (opt.on_stage) opt.on_stage("quantise");
  // The triangles move into the grid mesh unless the mesh is kept (quantize_mesh copies them: 12 B
  // per UTS triangle of fresh memory, written on one core).
  Triangles tris;
  if (!opt.keep_mesh) tris.swap(mesh.triangles);
  GridMesh gm = quantize_mesh(mesh, sc.uts.delta_l);
  if (!opt.keep_mesh) gm.tri = std::move(tris);
  if (opt.keep_mesh) sc.uts_mesh = std::move(mesh);
  mesh = Mesh{};
  sc.quant_max_error = gm.quant_max_error;
  sc.quant_rms_error = gm.quant_rms_error;
  const int n_off = opt.offset_bits > 0 ? opt.offset_bits : int(std::lround(std::log2(double(opt.m)))) + 1;
  EncodeOptions eo;
  eo.n_off = n_off;
  eo.chunk_triangles = opt.chunk_triangles;
  eo.cone_deg = opt.chunk_cone_deg;
  if (opt.record) {
    eo.plan = &opt.record->plan;
    eo.starts = &opt.record->starts;
  }
  if (!neighbours.empty()) eo.neighbours = &neighbours;
  if (opt.on_stage) opt.on_stage("encode");
  sc.stream = encode(gm, eo);
  sc.prep_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return sc;
}

void deform_points(Positions& points, const Bounds& b, const Deformation& d) {
  if (!(d.amplitude > 0)) return;
  const Wave w(b, d);
  parallel_for(points.size(), 0, [&](std::size_t lo, std::size_t hi) {  // every frame of a moving surface
    for (std::size_t i = lo; i < hi; ++i) w.apply(points[i]);
  });
}

ObjectExtent object_extent(const SceneOptions& opt) {
  check_placement(opt.place, opt.deform);
  Mesh m = opt.mesh.empty() ? make_default_scene(0.01).mesh : load_mesh(opt.mesh);
  place(m, opt.place);
  if (opt.deform.amplitude > 0) {
    const Wave w(bounds(m), opt.deform);
    for (auto& x : m.positions) w.apply(x);
  }
  return {bounds(m), surface_area(m)};
}

MultiScene prepare_objects(const std::vector<SceneOptions>& objects, const CameraSpec& cam, int levels,
                           double d_min) {
  const auto t0 = std::chrono::steady_clock::now();
  if (objects.empty()) throw Error("a scene needs at least one object");
  if (levels < 1 || levels > 6) throw Error("levels of detail must lie in 1..6 (got " + std::to_string(levels) + ")");
  MultiScene ms;
  if (d_min <= 0.0 && objects.size() == 1) {  // eq. (15) for the object: prepare_scene computes it
    PreparedScene first = prepare_scene(objects[0], cam);
    d_min = first.uts.d_min;
    SceneObject ob;
    ob.levels.push_back(std::move(first));
    for (int k = 1; k < levels; ++k) {
      SceneOptions o = objects[0];
      o.d_min = std::ldexp(d_min, k);
      ob.levels.push_back(prepare_scene(o, cam));
    }
    ob.name = ob.levels[0].name;
    ob.bounds = ms.bounds = ob.levels[0].bounds;
    ms.d_min = d_min;
    ms.objects.push_back(std::move(ob));
    ms.prep_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return ms;
  }
  if (d_min <= 0.0) {  // eq. (15) for the whole scene
    Bounds u;
    for (std::size_t i = 0; i < objects.size(); ++i) {
      const Bounds b = object_extent(objects[i]).bounds;
      u.lo = i ? glm::min(u.lo, b.lo) : b.lo;
      u.hi = i ? glm::max(u.hi, b.hi) : b.hi;
    }
    const glm::dvec3 e = u.extent();
    d_min = dmin_eq15(std::max(e.x, std::max(e.y, e.z)), cam);
  }
  ms.d_min = d_min;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    SceneObject ob;
    for (int k = 0; k < levels; ++k) {
      SceneOptions o = objects[i];
      o.d_min = std::ldexp(d_min, k);
      try {
        ob.levels.push_back(prepare_scene(o, cam));
      } catch (const Error& e) {
        throw Error("object " + std::to_string(i) + " (" + (o.mesh.empty() ? std::string("default") : o.mesh) +
                    "): " + e.what());
      }
    }
    ob.name = ob.levels[0].name;
    ob.bounds = ob.levels[0].bounds;
    ms.bounds.lo = i ? glm::min(ms.bounds.lo, ob.bounds.lo) : ob.bounds.lo;
    ms.bounds.hi = i ? glm::max(ms.bounds.hi, ob.bounds.hi) : ob.bounds.hi;
    ms.objects.push_back(std::move(ob));
  }
  ms.prep_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return ms;
}

int choose_level(double distance, double d_min, int S, int levels) {
  int k = 0;
  while (k + 1 < levels && std::ldexp(d_min, k + 1) * S <= distance) ++k;
  return k;
}

double distance_to_box(const glm::dvec3& p, const Bounds& b) {
  const glm::dvec3 d = glm::max(glm::max(b.lo - p, p - b.hi), glm::dvec3(0.0));
  return glm::length(d);
}

void place_default_camera(const PreparedScene& sc, CameraSpec& cam) { place_default_camera(sc.bounds, sc.uts.d_min, cam); }

void place_default_camera(const Bounds& b, double d_min, CameraSpec& cam) {
  const glm::dvec3 c = b.centre();
  const glm::dvec3 ext = b.extent();
  cam.eye = c + glm::dvec3(0.0, 0.0, d_min + 0.5 * ext.z);
  cam.view = glm::dvec3(0.0, 0.0, -1.0);
  cam.up = glm::dvec3(0.0, 1.0, 0.0);
}

}  // namespace ptp::host
