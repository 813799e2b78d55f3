#include "models/exact/exact.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <ctime>
#include <limits>
#include <thread>

#include <embree3/rtcore.h>
#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>

#include "host/default_scene.hpp"
#include "host/mesh.hpp"
#include "host/mesh_load.hpp"
#include "host/uts.hpp"
#include "host/uts_refine.hpp"
#include "hw/datapath/processor.hpp"
#include "models/exact/metrics.hpp"
#include "models/fast/fast_model.hpp"
#include "models/util/cpu_time.hpp"
#include "models/util/error.hpp"

namespace ptp::exact {

namespace {
using clock_type = std::chrono::steady_clock;
double since(clock_type::time_point t0) { return std::chrono::duration<double>(clock_type::now() - t0).count(); }

int thread_count(int threads) {
  if (threads > 0) return threads;
  const unsigned h = std::thread::hardware_concurrency();
  return h ? int(h) : 1;
}

// Runs body(thread_index, item) for items [0, n) in chunks over `threads` threads.
template <class F>
void parallel_for(std::size_t n, std::size_t chunk, int threads, F&& body) {
  std::atomic<std::size_t> next{0};
  auto work = [&](int ti) {
    for (;;) {
      const std::size_t b = next.fetch_add(chunk);
      if (b >= n) break;
      const std::size_t e = std::min(n, b + chunk);
      for (std::size_t i = b; i < e; ++i) body(ti, i);
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work, t);
  work(0);
  for (auto& t : pool) t.join();
}

double angle_between(const glm::dvec3& a, const glm::dvec3& b) {
  return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b));
}
}  // namespace

// ---- geometry -------------------------------------------------------------------------------------
Variant parse_variant(const std::string& s) {
  if (s == "exact-uts" || s == "uts") return Variant::uts;
  if (s == "classic") return Variant::classic;
  if (s == "truth") return Variant::truth;
  throw Error("unknown reference '" + s + "' (choose exact-uts, classic or truth)");
}

const char* variant_name(Variant v) {
  switch (v) {
    case Variant::uts: return "exact-uts";
    case Variant::classic: return "classic";
    default: return "truth";
  }
}

Geometry uts_geometry(const host::EncodedStream& stream) {
  const auto t0 = clock_type::now();
  const auto tris = host::decode_triangles(stream.view());
  Geometry g;
  g.name = "exact-uts";
  g.positions.resize(tris.size() * 3);
  g.triangles.resize(tris.size());
  for (std::size_t i = 0; i < tris.size(); ++i) {
    for (int k = 0; k < 3; ++k) g.positions[3 * i + k] = host::grid_to_world(stream.xf, tris[i][k].data());
    g.triangles[i] = {uint32_t(3 * i), uint32_t(3 * i + 1), uint32_t(3 * i + 2)};
  }
  g.seconds = since(t0);
  return g;
}

Geometry classic_geometry(const host::SceneOptions& scene) {
  const auto t0 = clock_type::now();
  Geometry g;
  g.name = "classic";
  host::Mesh m;
  if (scene.mesh.empty()) {
    // the default scene's coarse triangulation (host/default_scene.cpp starts from 48 x 6)
    m = host::make_knot_grid(48, 6).mesh;
  } else {
    m = host::load_mesh(scene.mesh);
  }
  g.normals = host::vertex_normals(m);
  g.positions = std::move(m.positions);
  g.triangles = std::move(m.triangles);
  g.seconds = since(t0);
  return g;
}

Geometry truth_geometry(const host::SceneOptions& scene, const host::UtsParams& uts, std::size_t uts_triangles,
                        double factor, std::size_t max_triangles) {
  const auto t0 = clock_type::now();
  if (!(uts.l_max > 0)) throw Error("truth reference: the scene has no L_max");
  if (factor <= 0) {
    factor = 0;
    for (double f : {4.0, 2.0})
      if (double(uts_triangles) * f * f <= double(max_triangles)) { factor = f; break; }
    if (factor == 0)
      throw Error("truth reference: refining " + std::to_string(uts_triangles) +
                  " UTS triangles to L_max/2 would exceed " + std::to_string(max_triangles) +
                  " triangles; use a smaller frame or a larger --dmin");
  }
  if (!(factor >= 1.0)) throw Error("truth reference: the refinement factor must be at least 1");
  Geometry g;
  g.name = "truth";
  g.refine_factor = factor;
  g.refine_edge = uts.l_max / factor;
  host::Mesh m;
  if (scene.mesh.empty()) {
    m = host::make_default_scene(g.refine_edge, std::size_t(double(max_triangles) * 1.5)).mesh;
  } else {
    m = host::load_mesh(scene.mesh);
    host::refine_to_edge_length(m, g.refine_edge, std::size_t(double(max_triangles) * 1.5), scene.refine);
  }
  g.normals = host::vertex_normals(m);
  g.positions = std::move(m.positions);
  g.triangles = std::move(m.triangles);
  g.seconds = since(t0);
  return g;
}

Geometry make_geometry(Variant v, const host::PreparedScene& sc, const host::SceneOptions& scene,
                       double truth_factor) {
  if (v == Variant::uts) return uts_geometry(sc.stream);
  if (v == Variant::classic) return classic_geometry(scene);
  return truth_geometry(scene, sc.uts, sc.stream.stats.triangles, truth_factor);
}

std::size_t SampleBuffer::hits() const {
  std::size_t n = 0;
  for (const Sample& x : s) n += x.hit;
  return n;
}

// ---- Embree ---------------------------------------------------------------------------------------
struct Scene::Impl {
  RTCDevice dev = nullptr;
  RTCScene scene = nullptr;
  const Geometry* g = nullptr;
  glm::dvec3 ref{0.0};  // float coordinates are relative to this point
  double build_s = 0.0;
  int threads = 1;
  std::string error;
  unsigned geom_id = 0;
  float* vb = nullptr;
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (dev) rtcReleaseDevice(dev);
  }
  void check(const char* what) {
    const RTCError e = rtcGetDeviceError(dev);
    if (e != RTC_ERROR_NONE)
      throw Error(std::string("Embree: ") + what + " failed (" + (error.empty() ? "error " + std::to_string(int(e)) : error) + ")");
  }
};

namespace {
void embree_error(void* user, RTCError, const char* str) {
  auto* impl = static_cast<Scene::Impl*>(user);
  if (impl && str) impl->error = str;
}
}  // namespace

Scene::Scene(const Geometry& g, const Options& opt) : impl_(new Impl) {
  Impl& m = *impl_;
  m.g = &g;
  m.threads = thread_count(opt.threads);
  if (g.triangles.empty()) throw Error("Embree reference: the surface has no triangles");
  const std::string cfg = "threads=" + std::to_string(m.threads);
  m.dev = rtcNewDevice(cfg.c_str());
  if (!m.dev) throw Error("Embree: cannot create a device (" + cfg + ")");
  rtcSetDeviceErrorFunction(m.dev, embree_error, &m);
  glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
  for (const auto& p : g.positions) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  m.ref = 0.5 * (lo + hi);

  const auto t0 = clock_type::now();
  m.scene = rtcNewScene(m.dev);
  rtcSetSceneFlags(m.scene, opt.robust ? RTC_SCENE_FLAG_ROBUST : RTC_SCENE_FLAG_NONE);
  rtcSetSceneBuildQuality(m.scene, opt.low_quality ? RTC_BUILD_QUALITY_LOW : RTC_BUILD_QUALITY_MEDIUM);
  RTCGeometry geom = rtcNewGeometry(m.dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  if (opt.low_quality) rtcSetGeometryBuildQuality(geom, RTC_BUILD_QUALITY_LOW);
  if (opt.refit) {
    rtcSetSceneFlags(m.scene, RTCSceneFlags(RTC_SCENE_FLAG_DYNAMIC | (opt.robust ? RTC_SCENE_FLAG_ROBUST : 0)));
    rtcSetGeometryBuildQuality(geom, RTC_BUILD_QUALITY_REFIT);
  }
  auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                         3 * sizeof(float), g.positions.size()));
  auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                            3 * sizeof(unsigned), g.triangles.size()));
  m.check("allocating the geometry buffers");
  for (std::size_t i = 0; i < g.positions.size(); ++i) {
    const glm::dvec3 q = g.positions[i] - m.ref;
    vb[3 * i] = float(q.x);
    vb[3 * i + 1] = float(q.y);
    vb[3 * i + 2] = float(q.z);
  }
  for (std::size_t i = 0; i < g.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) ib[3 * i + k] = g.triangles[i][k];
  rtcCommitGeometry(geom);
  m.geom_id = rtcAttachGeometry(m.scene, geom);
  m.vb = vb;
  rtcReleaseGeometry(geom);
  rtcCommitScene(m.scene);
  m.check("building the BVH");
  m.build_s = since(t0);
}

Scene::~Scene() = default;

double Scene::refit() {
  Impl& m = *impl_;
  const Geometry& g = *m.g;
  const auto t0 = clock_type::now();
  for (std::size_t i = 0; i < g.positions.size(); ++i) {
    const glm::dvec3 q = g.positions[i] - m.ref;
    m.vb[3 * i] = float(q.x);
    m.vb[3 * i + 1] = float(q.y);
    m.vb[3 * i + 2] = float(q.z);
  }
  RTCGeometry geom = rtcGetGeometry(m.scene, m.geom_id);
  rtcUpdateGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0);
  rtcCommitGeometry(geom);
  rtcCommitScene(m.scene);
  m.check("refitting the BVH");
  return since(t0);
}
double Scene::build_seconds() const { return impl_->build_s; }
std::size_t Scene::triangles() const { return impl_->g->triangles.size(); }

SampleBuffer Scene::trace(const host::Frame& fr, Timing* timing) const {
  const Impl& m = *impl_;
  const Geometry& g = *m.g;
  SampleBuffer sb;
  sb.width = fr.cam.width;
  sb.height = fr.cam.height;
  sb.S = fr.S;
  sb.smooth = !g.normals.empty();
  sb.source = g.name;
  sb.s.assign(std::size_t(fr.ws) * fr.hs, Sample{});
  const glm::dvec3 eye = fr.cam.eye;
  const glm::dvec3 org = eye - m.ref;
  const auto t0 = clock_type::now();
  parallel_for(std::size_t(fr.hs), 4, m.threads, [&](int, std::size_t row) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    for (int col = 0; col < fr.ws; ++col) {
      const glm::dvec3 d = glm::normalize(fr.ray_dir(col, int(row)));
      RTCRayHit rh;
      rh.ray.org_x = float(org.x);
      rh.ray.org_y = float(org.y);
      rh.ray.org_z = float(org.z);
      rh.ray.dir_x = float(d.x);
      rh.ray.dir_y = float(d.y);
      rh.ray.dir_z = float(d.z);
      rh.ray.tnear = 0.0f;
      rh.ray.tfar = std::numeric_limits<float>::infinity();
      rh.ray.mask = ~0u;
      rh.ray.flags = 0;
      rh.ray.time = 0.0f;
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
      rtcIntersect1(m.scene, &ctx, &rh);
      if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
      Sample& s = sb.s[row * std::size_t(fr.ws) + col];
      const auto& t = g.triangles[rh.hit.primID];
      const glm::dvec3 &a = g.positions[t[0]], &b = g.positions[t[1]], &c = g.positions[t[2]];
      // Re-intersect the hit triangle in double (Möller-Trumbore, from the exact eye).
      const glm::dvec3 e1 = b - a, e2 = c - a;
      const glm::dvec3 pv = glm::cross(d, e2);
      const double det = glm::dot(e1, pv);
      double dist = rh.ray.tfar, u = rh.hit.u, v = rh.hit.v;
      if (std::fabs(det) > 0) {
        const double inv = 1.0 / det;
        const glm::dvec3 tv = eye - a;
        const glm::dvec3 qv = glm::cross(tv, e1);
        const double td = glm::dot(e2, qv) * inv;
        if (td > 0 && std::isfinite(td)) {
          dist = td;
          u = glm::dot(tv, pv) * inv;
          v = glm::dot(d, qv) * inv;
        }
      }
      s.hit = true;
      s.dist = dist;
      s.p = eye + dist * d;
      const glm::dvec3 n = glm::cross(e1, e2);
      const double nl = glm::length(n);
      s.ng = nl > 0 ? n / nl : -d;
      s.ns = s.ng;
      if (!g.normals.empty()) {
        u = std::max(0.0, u);
        v = std::max(0.0, v);
        if (u + v > 1.0) {
          const double k = 1.0 / (u + v);
          u *= k;
          v *= k;
        }
        const glm::dvec3 ni = (1.0 - u - v) * g.normals[t[0]] + u * g.normals[t[1]] + v * g.normals[t[2]];
        const double il = glm::length(ni);
        if (il > 0) s.ns = ni / il;
      }
    }
  });
  if (timing) {
    timing->trace_seconds = since(t0);
    timing->build_seconds = m.build_s;
    timing->threads = m.threads;
    timing->triangles = g.triangles.size();
    timing->rays = sb.s.size();
  }
  return sb;
}

std::size_t Scene::trace_only(const host::Frame& fr, double* seconds) const {
  const Impl& m = *impl_;
  const glm::dvec3 org = fr.cam.eye - m.ref;
  // What a renderer keeps per sample: the nearest distance and the primitive (for its normal).
  std::vector<float> tfar(std::size_t(fr.ws) * fr.hs);
  std::vector<unsigned> prim(tfar.size());
  std::atomic<std::size_t> hits{0};
  const auto t0 = clock_type::now();
  // Coherent 4 x 4 packets of primary rays (Embree's fastest path for camera rays).
  const int tiles_x = (fr.ws + 3) / 4, tiles_y = (fr.hs + 3) / 4;
  parallel_for(std::size_t(tiles_x) * tiles_y, 16, m.threads, [&](int, std::size_t tile) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    const int tx = int(tile % tiles_x) * 4, ty = int(tile / tiles_x) * 4;
    alignas(64) RTCRayHit16 rh;
    alignas(64) int valid[16];
    for (int k = 0; k < 16; ++k) {
      const int col = tx + (k & 3), row = ty + (k >> 2);
      valid[k] = (col < fr.ws && row < fr.hs) ? -1 : 0;
      const glm::dvec3 d = valid[k] ? glm::normalize(fr.ray_dir(col, row)) : glm::dvec3(0, 0, 1);
      rh.ray.org_x[k] = float(org.x);
      rh.ray.org_y[k] = float(org.y);
      rh.ray.org_z[k] = float(org.z);
      rh.ray.dir_x[k] = float(d.x);
      rh.ray.dir_y[k] = float(d.y);
      rh.ray.dir_z[k] = float(d.z);
      rh.ray.tnear[k] = 0.0f;
      rh.ray.tfar[k] = std::numeric_limits<float>::infinity();
      rh.ray.mask[k] = ~0u;
      rh.ray.flags[k] = 0;
      rh.ray.time[k] = 0.0f;
      rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
      rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect16(valid, m.scene, &ctx, &rh);
    std::size_t h = 0;
    for (int k = 0; k < 16; ++k) {
      if (!valid[k]) continue;
      const std::size_t idx = std::size_t(ty + (k >> 2)) * fr.ws + (tx + (k & 3));
      const bool hit = rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
      tfar[idx] = hit ? rh.ray.tfar[k] : -1.0f;
      prim[idx] = hit ? rh.hit.primID[k] : ~0u;
      h += hit;
    }
    hits += h;
  });
  if (seconds) *seconds = since(t0);
  return hits;
}

SampleBuffer render(const Geometry& g, const host::Frame& fr, const Options& opt, Timing* timing) {
  const Scene sc(g, opt);
  return sc.trace(fr, timing);
}

// ---- frame buffers <-> samples ------------------------------------------------------------------
SampleBuffer from_fb(const FrameBuffer& fb, const host::Frame* fr, const glm::dmat3& rot, const std::string& source) {
  if (fr && (fr->ws != fb.ws() || fr->hs != fb.hs()))
    throw Error("frame buffer " + std::to_string(fb.ws()) + "x" + std::to_string(fb.hs()) +
                " samples does not match the frame's " + std::to_string(fr->ws) + "x" + std::to_string(fr->hs));
  SampleBuffer sb;
  sb.width = fb.width;
  sb.height = fb.height;
  sb.S = fb.S;
  sb.smooth = false;
  sb.source = source;
  sb.s.assign(fb.key.size(), Sample{});
  const double scale = std::ldexp(1.0, fb.t_shift);
  for (std::size_t i = 0; i < fb.key.size(); ++i) {
    const uint64_t k = fb.key[i];
    if (k == dp::FB_EMPTY) continue;
    Sample& s = sb.s[i];
    s.hit = true;
    s.dist = std::sqrt(double(dp::fb_key_t(k)) * scale) * fb.delta_l;
    int32_t c[3];
    dp::unpack_normal(dp::fb_key_normal(k), c);
    const glm::dvec3 n = rot * glm::dvec3(c[0], c[1], c[2]);
    const double nl = glm::length(n);
    s.ng = nl > 0 ? n / nl : glm::dvec3(0.0);
    s.ns = s.ng;
    if (fr) {
      const int col = int(i % std::size_t(fb.ws())), row = int(i / std::size_t(fb.ws()));
      s.p = fr->cam.eye + s.dist * glm::normalize(fr->ray_dir(col, row));
    }
  }
  return sb;
}

FrameBuffer to_fb(const SampleBuffer& sb, const FrameBuffer& like, const glm::dmat3& rot) {
  if (sb.width != like.width || sb.height != like.height || sb.S != like.S)
    throw Error("to_fb: the sample buffer and the frame buffer are different frames");
  FrameBuffer fb;
  fb.reset(sb.width, sb.height, sb.S);
  fb.t_shift = like.t_shift;
  fb.delta_l = like.delta_l;
  const glm::dmat3 rt = glm::transpose(rot);
  const double inv_scale = std::ldexp(1.0, -like.t_shift);
  for (std::size_t i = 0; i < sb.s.size(); ++i) {
    const Sample& s = sb.s[i];
    if (!s.hit) continue;
    const double dg = s.dist / like.delta_l;
    const double tq = std::floor(dg * dg * inv_scale);
    const uint32_t t = tq >= double(dp::T_MAX) ? dp::T_MAX : uint32_t(std::max(0.0, tq));
    const glm::dvec3 n = rt * sb.normal(s);
    dp::Cross cr{{std::llround(n.x * 1048576.0), std::llround(n.y * 1048576.0), std::llround(n.z * 1048576.0)}};
    if (cr.zero()) cr.n[2] = 1;
    fb.key[i] = dp::fb_key(t, dp::normal_code(cr));
  }
  return fb;
}

// ---- δ_P ------------------------------------------------------------------------------------------
namespace {
// The datapath's writes of one triangle with V_vm of each: dp::emit_triangle tells a sink with a
// probe() member the nearest vertex before each write, so every decision is the datapath's own.
struct ProbeSink {
  std::vector<std::pair<uint32_t, uint64_t>>& writes;
  std::vector<std::array<int64_t, 3>>& vm;
  void probe(const dp::VertexState& s) { vm.push_back({s.r[0], s.r[1], s.r[2]}); }
  void operator()(uint32_t addr, uint64_t key) { writes.emplace_back(addr, key); }
};
}  // namespace

struct TriangleProbe::Impl {
  const host::Frame& fr;
  dp::SplitScratch scratch;
  dp::Counters n;
  std::vector<std::pair<uint32_t, uint64_t>> writes;
  std::vector<std::array<int64_t, 3>> vm;
  double hq[3];
  explicit Impl(const host::Frame& f) : fr(f) {
    const double frac = std::ldexp(1.0, -dp::R.frac_bits);
    for (int q = 0; q < 3; ++q) hq[q] = double(f.regs.h[q]) * frac;
  }
};

TriangleProbe::TriangleProbe(const host::Frame& fr) : impl_(new Impl(fr)) {}
TriangleProbe::~TriangleProbe() = default;
const dp::Counters& TriangleProbe::counters() const { return impl_->n; }

void TriangleProbe::run(const std::array<std::array<int32_t, 3>, 3>& tri, std::vector<ProbeWrite>& out) {
  Impl& L = *impl_;
  const host::Frame& fr = L.fr;
  const dp::FrameRegs& g = fr.regs;
  const int32_t* v[3] = {tri[0].data(), tri[1].data(), tri[2].data()};
  dp::VertexState s[3];
  dp::VertexIndex ix[3];
  for (int k = 0; k < 3; ++k) {
    dp::stage1(g, v[k], s[k]);
    ix[k] = s[k].l >= g.l_near ? dp::ray_index(s[k]) : dp::VertexIndex{0, 0};  // as dp::load_vertex
  }
  L.writes.clear();
  L.vm.clear();
  ProbeSink sink{L.writes, L.vm};
  dp::process_triangle(g, v[0], v[1], v[2], s[0], s[1], s[2], ix[0], ix[1], ix[2], L.scratch, L.n, sink);
  const double frac = std::ldexp(1.0, -dp::R.frac_bits);
  for (std::size_t wi = 0; wi < L.writes.size(); ++wi) {
    const auto& w = L.writes[wi];
    const std::array<int64_t, 3>& r = L.vm[wi];
    ProbeWrite pw;
    pw.addr = w.first;
    pw.key = w.second;
    // V_vm on the grid = h (as loaded, format H) + r; then to world.
    const glm::dvec3 grid(L.hq[0] + double(r[0]) * frac, L.hq[1] + double(r[1]) * frac, L.hq[2] + double(r[2]) * frac);
    pw.vm = fr.xf.origin + fr.xf.delta_l * (fr.xf.rot * grid);
    const int col = int(w.first % uint32_t(fr.ws)), row = int(w.first / uint32_t(fr.ws));
    pw.delta_p = angle_between(fr.ray_dir(col, row), pw.vm - fr.cam.eye);
    out.push_back(pw);
  }
}

DeltaP delta_p(const host::Frame& fr, const std::vector<std::array<std::array<int32_t, 3>, 3>>& tris, int threads,
               bool keep_per_sample) {
  const std::size_t n_samples = std::size_t(fr.ws) * fr.hs;
  const int nt = thread_count(threads);
  struct Winner {
    uint64_t key = dp::FB_EMPTY;
    double delta_p = 0.0;
  };
  std::vector<std::vector<Winner>> win;
  win.assign(std::size_t(nt), std::vector<Winner>(n_samples));
  std::vector<std::unique_ptr<TriangleProbe>> probe;
  std::vector<std::vector<ProbeWrite>> out(static_cast<std::size_t>(nt));
  for (int t = 0; t < nt; ++t) probe.emplace_back(new TriangleProbe(fr));
  parallel_for(tris.size(), 4096, nt, [&](int ti, std::size_t i) {
    std::vector<ProbeWrite>& o = out[std::size_t(ti)];
    o.clear();
    probe[std::size_t(ti)]->run(tris[i], o);
    std::vector<Winner>& W = win[std::size_t(ti)];
    for (const ProbeWrite& w : o)
      if (w.key < W[w.addr].key) W[w.addr] = {w.key, w.delta_p};
  });
  for (int t = 1; t < nt; ++t)
    for (std::size_t i = 0; i < n_samples; ++i)
      if (win[std::size_t(t)][i].key < win[0][i].key) win[0][i] = win[std::size_t(t)][i];
  const std::vector<Winner>& W = win[0];

  DeltaP res;
  res.gamma_sample = 2.0 * std::atan(0.5 * fr.p_sub);
  res.bound = std::sqrt(2.0) * res.gamma_sample;
  res.keys.resize(n_samples);
  if (keep_per_sample) res.per_sample.assign(n_samples, std::numeric_limits<float>::quiet_NaN());
  std::vector<double> all;
  for (std::size_t i = 0; i < n_samples; ++i) {
    res.keys[i] = W[i].key;
    if (W[i].key == dp::FB_EMPTY) continue;
    all.push_back(W[i].delta_p);
    if (W[i].delta_p > res.bound) ++res.over_bound;
    if (keep_per_sample) res.per_sample[i] = float(W[i].delta_p);
  }
  res.samples = all.size();
  const Stat st = stat_of(all);
  res.mean = st.mean;
  res.p99 = st.p99;
  res.max = st.max;
  return res;
}

DeltaP delta_p(const host::Frame& fr, const host::EncodedStream& stream, int threads, bool keep_per_sample) {
  return delta_p(fr, host::decode_triangles(stream.view()), threads, keep_per_sample);
}

// ---- speed against the peer ---------------------------------------------------------------------
double PeerSpeed::dynamic_seconds() const {
  return std::min(build_seconds + trace_seconds, build_low_seconds + trace_low_seconds);
}
double PeerSpeed::dynamic_cpu_seconds() const {
  return std::min(std::min(build_cpu_seconds + trace_cpu_seconds, build_low_cpu_seconds + trace_low_cpu_seconds),
                  refit_cpu_seconds + trace_refit_cpu_seconds);
}
double PeerSpeed::static_seconds() const { return std::min(trace_seconds, trace_low_seconds); }

PeerSpeed peer_speed(const host::PreparedScene& sc, const host::Frame& fr, int threads, int repeat) {
  if (repeat < 1) throw Error("peer speed: --repeat must be at least 1");
  PeerSpeed ps;
  ps.triangles = sc.stream.stats.triangles;
  ps.width = fr.cam.width;
  ps.height = fr.cam.height;
  ps.n_sub = fr.cam.n_sub;
  ps.threads = thread_count(threads);
  ps.repeat = repeat;
  const double inf = std::numeric_limits<double>::infinity();
  ps.fast_seconds = ps.decode_seconds = ps.build_seconds = ps.build_low_seconds = inf;
  ps.trace_seconds = ps.trace_low_seconds = ps.refit_seconds = ps.trace_refit_seconds = inf;
  ps.fast_cpu_seconds = ps.trace_cpu_seconds = ps.trace_low_cpu_seconds = inf;
  ps.build_cpu_seconds = ps.build_low_cpu_seconds = ps.refit_cpu_seconds = ps.trace_refit_cpu_seconds = inf;
  FrameBuffer fb;
  for (int r = 0; r < repeat; ++r) {
    fb.reset(fr.cam.width, fr.cam.height, fr.S);
    fb.t_shift = fr.regs.t_shift;
    const double c0 = process_cpu_seconds();
    const fast::Result res = fast::run(fr.regs, sc.stream.view(), fb, ps.threads);
    ps.fast_cpu_seconds = std::min(ps.fast_cpu_seconds, process_cpu_seconds() - c0);
    ps.fast_seconds = std::min(ps.fast_seconds, res.seconds);
  }
  Geometry g;
  for (int r = 0; r < repeat; ++r) {
    g = uts_geometry(sc.stream);
    ps.decode_seconds = std::min(ps.decode_seconds, g.seconds);
  }
  for (int q = 0; q < 2; ++q) {
    Options o;
    o.threads = ps.threads;
    o.robust = q == 0;
    o.low_quality = q == 1;
    double& b = q == 0 ? ps.build_seconds : ps.build_low_seconds;
    double& t = q == 0 ? ps.trace_seconds : ps.trace_low_seconds;
    double& tc = q == 0 ? ps.trace_cpu_seconds : ps.trace_low_cpu_seconds;
    double& bc = q == 0 ? ps.build_cpu_seconds : ps.build_low_cpu_seconds;
    for (int r = 0; r < repeat; ++r) {
      const double cb = process_cpu_seconds();
      const Scene s(g, o);
      bc = std::min(bc, process_cpu_seconds() - cb);
      b = std::min(b, s.build_seconds());
      double ts = 0;
      const double c0 = process_cpu_seconds();
      s.trace_only(fr, &ts);
      tc = std::min(tc, process_cpu_seconds() - c0);
      t = std::min(t, ts);
    }
  }
  {
    Options o;
    o.threads = ps.threads;
    o.refit = true;
    o.robust = false;
    Scene s(g, o);
    for (int r = 0; r < repeat; ++r) {
      const double c0 = process_cpu_seconds();
      ps.refit_seconds = std::min(ps.refit_seconds, s.refit());
      const double c1 = process_cpu_seconds();
      double ts = 0;
      s.trace_only(fr, &ts);
      ps.refit_cpu_seconds = std::min(ps.refit_cpu_seconds, c1 - c0);
      ps.trace_refit_cpu_seconds = std::min(ps.trace_refit_cpu_seconds, process_cpu_seconds() - c1);
      ps.trace_refit_seconds = std::min(ps.trace_refit_seconds, ts);
    }
  }
  return ps;
}

}  // namespace ptp::exact
