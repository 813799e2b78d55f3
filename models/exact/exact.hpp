#pragma once
// The exact reference (issue 6): an Embree ray caster (robust mode) over the SAME camera and
// sample positions as the processor (host::Frame::ray_dir: sample (col, row) is ray
// (N_z, N_y) = (col + 1 - W_s/2, H_s/2 - row), at (N_z - 0.5, N_y - 0.5) sub-pixels from the axis),
// writing a double-precision sample buffer, plus the processor's own frame buffer converted to
// the same form. Metrics between two sample buffers: models/exact/metrics.hpp. docs/accuracy.md.
//
// Variants of the surface (Variant):
//   uts     — the triangles the processor renders (the encoded stream decoded, grid → world): the
//             algorithm's own error (bbox test of eq. 7, nearest vertex of eq. 9, quantisation);
//   classic — the coarse original mesh with Phong-interpolated vertex normals (the approach the
//             paper compares with);
//   truth   — a much finer normal-based refinement of the same surface (edges <= L_max / factor)
//             with interpolated smooth normals: the ground truth.
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "host/camera.hpp"
#include "host/encode.hpp"
#include "host/scene.hpp"
#include "hw/datapath/processor.hpp"
#include "models/fb/framebuffer.hpp"

namespace ptp::exact {

// ---- geometry -----------------------------------------------------------------------------------
struct Geometry {
  std::string name;                              // "uts", "classic", "truth"
  host::Positions positions;                     // world
  host::Triangles triangles;
  std::vector<glm::dvec3> normals;               // per vertex (unit); empty: flat (face normals)
  double refine_edge = 0.0;                      // truth: the edge length it was refined to (world)
  double refine_factor = 0.0;                    // truth: L_max / refine_edge
  double seconds = 0.0;                          // time to produce it (decode / load / refine)
};

enum class Variant { uts, classic, truth };
Variant parse_variant(const std::string& s);   // "exact-uts"|"uts", "classic", "truth"; else ptp::Error
const char* variant_name(Variant v);           // "exact-uts", "classic", "truth"

// (a) The UTS the processor renders: the stream decoded (host::decode_triangles), grid → world by
// the stream's ObjectTransform. Triangle soup (3 vertices per triangle), flat.
Geometry uts_geometry(const host::EncodedStream& stream);

// (b) The coarse original: the mesh file as loaded (or the default scene's coarse 48 x 6 knot
// grid) with area-weighted vertex normals (host::vertex_normals).
Geometry classic_geometry(const host::SceneOptions& scene);

// (c) Ground truth: the same source refined to edges <= L_max / factor (host::refine_to_edge_length
// with the scene's refinement options, PN by default; the default scene: its exact parameter-grid
// refinement), with vertex normals. factor <= 0: the largest of 4, 2 whose triangle estimate
// (UTS triangles x factor^2) stays within max_triangles; if even 2 does not fit, ptp::Error.
Geometry truth_geometry(const host::SceneOptions& scene, const host::UtsParams& uts, std::size_t uts_triangles,
                        double factor = 0.0, std::size_t max_triangles = 40000000);

// Geometry for a variant (uts from the prepared stream; classic and truth from the scene options,
// i.e. scene.mesh or, when it is empty, the default scene: a caller rendering a .uts file has no
// source mesh and must refuse classic and truth itself).
Geometry make_geometry(Variant v, const host::PreparedScene& sc, const host::SceneOptions& scene,
                       double truth_factor = 0.0);

// ---- samples ------------------------------------------------------------------------------------
struct Sample {
  bool hit = false;
  double dist = 0.0;     // world distance from the eye to the hit point along the ray
  glm::dvec3 p{0.0};     // world hit point
  glm::dvec3 ng{0.0};    // unit geometric normal (triangle winding: (b - a) x (c - a)), world
  glm::dvec3 ns{0.0};    // unit interpolated smooth normal, world (= ng for flat geometry)
};

struct SampleBuffer {
  int width = 0, height = 0, S = 1;   // pixels, sub-samples per pixel per axis
  bool smooth = false;                // the displayed normal is ns (classic, truth), else ng
  std::string source;                 // "fast", "exact-uts", "classic", "truth", "fb:<file>"
  std::vector<Sample> s;              // ws() * hs(), row-major from the top-left sample
  int ws() const { return width * S; }
  int hs() const { return height * S; }
  const Sample& at(int col, int row) const { return s[std::size_t(row) * ws() + col]; }
  const glm::dvec3& normal(const Sample& x) const { return smooth ? x.ns : x.ng; }  // displayed
  std::size_t hits() const;
};

// ---- Embree ---------------------------------------------------------------------------------------
struct Options {
  int threads = 0;          // tracing threads and Embree's build threads; 0: one per core
  bool robust = true;       // RTC_SCENE_FLAG_ROBUST
  bool low_quality = false; // RTC_BUILD_QUALITY_LOW (a dynamic surface's fast build) instead of MEDIUM
  bool refit = false;       // a dynamic scene whose geometry is refitted (RTC_BUILD_QUALITY_REFIT): Scene::refit
};

struct Timing {
  double build_seconds = 0.0;   // Embree BVH build (rtcCommitScene), geometry upload included
  double trace_seconds = 0.0;   // tracing every sample ray
  int threads = 1;
  std::size_t triangles = 0;
  std::size_t rays = 0;
};

// A built Embree scene. Vertices are stored in float relative to the eye of the frame passed to
// trace() only through the ray origin; hits are re-intersected in double on the hit triangle.
class Scene {
 public:
  Scene(const Geometry& g, const Options& opt = {});  // builds the BVH (timed)
  ~Scene();
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;
  // Traces every sample of the frame (same rays as the processor); fills the timing's trace time.
  SampleBuffer trace(const host::Frame& fr, Timing* timing = nullptr) const;
  // The lean trace a renderer would do (nearest hit distance and primitive per ray, no sample
  // buffer): what the speed comparison times. Returns the number of hits.
  std::size_t trace_only(const host::Frame& fr, double* seconds) const;
  double build_seconds() const;
  // A deforming surface of fixed topology (Options::refit): rewrites the float vertices from the
  // geometry's positions and refits the BVH; returns the seconds (conversion included).
  double refit();
  std::size_t triangles() const;

  struct Impl;  // (public only so Embree's C error callback can name it)

 private:
  std::unique_ptr<Impl> impl_;
};

// Builds and traces once.
SampleBuffer render(const Geometry& g, const host::Frame& fr, const Options& opt = {}, Timing* timing = nullptr);

// ---- frame buffers <-> samples ------------------------------------------------------------------
// The processor's frame buffer as samples: dist = sqrt(t * 2^t_shift) * Δl (t is |r_vm|^2 in grid
// units^2, eq. 10); p = eye + dist * unit ray; ng = ns = the unpacked face normal brought to world by
// rot (object → world rotation; identity for one mesh). `fr` gives the eye and the rays; without
// a frame (fr == nullptr) p is left zero (the metrics do not use it).
SampleBuffer from_fb(const FrameBuffer& fb, const host::Frame* fr, const glm::dmat3& rot = glm::dmat3(1.0),
                     const std::string& source = "fb");

// A sample buffer written in the processor's frame-buffer form (so --fb / --png / ptp compare take
// it): t = floor((dist / Δl)^2 / 2^t_shift) saturated, the displayed normal in object coordinates
// (rot^T n) block-normalised by dp::normal_code. t_shift and Δl are taken from `like`.
FrameBuffer to_fb(const SampleBuffer& sb, const FrameBuffer& like, const glm::dmat3& rot = glm::dmat3(1.0));

// ---- δ_P: the angular error of the hit point (eq. 11) ----------------------------------------
// For every sample the processor writes, the angle at the eye between the sample's ray (on which
// the true hit point K lies) and the direction to V_vm, the nearest vertex whose distance the
// processor stores (eq. 9). The writes are the datapath's own (dp::process_triangle); V_vm of the
// winning write is identified per sample, so `keys` equals the fast model's frame buffer.
struct DeltaP {
  std::size_t samples = 0;       // samples written
  double gamma_sample = 0.0;     // 2 atan(p_sub / 2): the angular size of the central sample (rad)
  double bound = 0.0;            // eq. (11): sqrt(2) * gamma_sample
  double mean = 0.0, p99 = 0.0, max = 0.0;  // radians
  std::size_t over_bound = 0;    // samples with δ_P > bound
  std::vector<uint64_t> keys;    // the frame buffer these writes make (for the consistency check)
  std::vector<float> per_sample; // δ_P per sample (radians; NaN where empty)
};
// Over grid triangles (winding order) on the frame; threads as Options::threads.
// (Per sample only the winning write counts; TriangleProbe gives every write of one triangle.)
DeltaP delta_p(const host::Frame& fr, const std::vector<std::array<std::array<int32_t, 3>, 3>>& tris,
               int threads = 0, bool keep_per_sample = false);
DeltaP delta_p(const host::Frame& fr, const host::EncodedStream& stream, int threads = 0,
               bool keep_per_sample = false);

// One triangle through the datapath (dp::process_triangle, as the fast model runs it) with the
// nearest vertex V_vm of each of its writes and that write's δ_P.
struct ProbeWrite {
  uint32_t addr = 0;     // sample address (dp::fb_address)
  uint64_t key = 0;      // t << 32 | normal code, as written
  glm::dvec3 vm{0.0};    // V_vm in world coordinates (h as loaded + r, format R)
  double delta_p = 0.0;  // angle at the eye between the sample's ray and V_vm (radians)
};
class TriangleProbe {
 public:
  explicit TriangleProbe(const host::Frame& fr);
  ~TriangleProbe();
  // Appends the writes of one triangle (grid vertices in winding order). Counters accumulate.
  void run(const std::array<std::array<int32_t, 3>, 3>& tri, std::vector<ProbeWrite>& out);
  const dp::Counters& counters() const;
  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// ---- speed against the peer (issue 6 item 5) -------------------------------------------------
struct PeerSpeed {
  std::size_t triangles = 0;
  int width = 0, height = 0, n_sub = 1, threads = 0, repeat = 1;
  double fast_seconds = 0.0;        // the fast model over the encoded stream (best of repeat)
  double decode_seconds = 0.0;      // decoding the stream into Embree's input (best)
  double build_seconds = 0.0;       // Embree BVH build, MEDIUM quality, robust (best)
  double build_low_seconds = 0.0;   // Embree BVH build, LOW quality (a dynamic surface), not robust
  double trace_seconds = 0.0;       // lean trace on the MEDIUM BVH (best)
  double trace_low_seconds = 0.0;   // lean trace on the LOW BVH (best)
  double refit_seconds = 0.0;       // a deforming surface of fixed topology: vertex update + BVH refit (best)
  double trace_refit_seconds = 0.0; // lean trace on the refitted BVH (best)
  // CPU time of the process (all its threads) over the fast model's run and over each lean trace
  // (best of repeat): on a shared machine wall times say more about the other users than the code.
  double fast_cpu_seconds = 0.0;
  double trace_cpu_seconds = 0.0;      // MEDIUM BVH
  double trace_low_cpu_seconds = 0.0;  // LOW BVH
  // and over each build and the refit (vertex update + refit) and its trace: a dynamic frame's CPU
  double build_cpu_seconds = 0.0, build_low_cpu_seconds = 0.0, refit_cpu_seconds = 0.0, trace_refit_cpu_seconds = 0.0;
  double static_cpu_seconds() const { return trace_cpu_seconds < trace_low_cpu_seconds ? trace_cpu_seconds : trace_low_cpu_seconds; }
  double dynamic_cpu_seconds() const;  // min over the two builds and the refit of it + its trace
  double dynamic_seconds() const;   // min over the two builds of build + its trace
  double refit_dynamic_seconds() const { return refit_seconds + trace_refit_seconds; }
  double static_seconds() const;    // min of the two traces
  double speedup_dynamic() const { return fast_seconds > 0 ? dynamic_seconds() / fast_seconds : 0; }
  double speedup_static() const { return fast_seconds > 0 ? static_seconds() / fast_seconds : 0; }
};
PeerSpeed peer_speed(const host::PreparedScene& sc, const host::Frame& fr, int threads = 0, int repeat = 3);

}  // namespace ptp::exact
