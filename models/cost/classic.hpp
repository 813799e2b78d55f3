#pragma once
// The classic ray caster the paper compares with, instrumented: a bounding-volume hierarchy
// (median split on the longest centroid axis, leaves of <= 4 triangles) traversed front to back
// with early termination, and the Möller–Trumbore ray/triangle test, all in double. It counts node
// visits, box tests and triangle tests, which turn into operations with SaarCOR's per-step costs
// of Table 3 (a traversal step per node visit, a transformation and an intersection per triangle
// test) and, for comparison, with the costs of this implementation's own slab and Möller–Trumbore
// tests. docs/opcount.md.
#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include <glm/vec3.hpp>

#include "host/camera.hpp"
#include "host/mesh.hpp"
#include "models/cost/opcost.hpp"

namespace ptp::cost {

struct TraceCounts {
  uint64_t rays = 0, node_visits = 0, box_tests = 0, tri_tests = 0, hits = 0;
  void add(const TraceCounts& o) {
    rays += o.rays; node_visits += o.node_visits; box_tests += o.box_tests; tri_tests += o.tri_tests;
    hits += o.hits;
  }
};

struct Hit {
  double t = std::numeric_limits<double>::infinity();  // ray parameter (direction as given)
  uint32_t tri = UINT32_MAX;                            // UINT32_MAX: no hit
};

// Möller–Trumbore (1997): the ray o + t d (t > 0) against triangle (a, b, c), both sides.
// Returns true and t when the ray hits the closed triangle.
bool moller_trumbore(const glm::dvec3& o, const glm::dvec3& d, const glm::dvec3& a, const glm::dvec3& b,
                     const glm::dvec3& c, double* t);
// The test's own operation count (every step, as an upper bound: early exits skip the later ones),
// and the slab box test's (with the ray's reciprocal direction precomputed once per ray).
constexpr Ops MT_TEST{24, 27, 1, 8, 0};
constexpr Ops SLAB_TEST{6, 6, 0, 10, 0};
constexpr Ops RAY_SETUP{0, 0, 3, 0, 0};

class Bvh {
 public:
  // Builds over the mesh (which must outlive the BVH).
  explicit Bvh(const host::Mesh& m);
  // Nearest hit of o + t d, t > 0; counts into n.
  Hit trace(const glm::dvec3& o, const glm::dvec3& d, TraceCounts& n) const;
  std::size_t nodes() const { return nodes_.size(); }

 private:
  struct Node {
    double lo[3], hi[3];
    uint32_t first;  // leaf: first index into order_; inner: left child (right = first + 1)
    uint32_t count;  // leaf: triangles; inner: 0
  };
  const host::Mesh& m_;
  std::vector<Node> nodes_;
  std::vector<uint32_t> order_;
};

// The nearest hit by testing every triangle (for the tests).
Hit brute_force(const host::Mesh& m, const glm::dvec3& o, const glm::dvec3& d);

// Operation counts of traced rays: SaarCOR's Table 3 costs per step, and this implementation's.
Ops saarcor_ops(const TraceCounts& n);
Ops implemented_ops(const TraceCounts& n);

// Traces the frame's sample rays (host::Frame::ray_dir from the eye): all of them when there are
// at most max_rays, otherwise max_rays samples drawn uniformly (seeded), so the per-ray means
// estimate the frame. threads <= 0: one per core. Fills fb_hits (optional, all-rays case only)
// with the hit triangle per sample.
struct FrameTrace {
  TraceCounts counts;       // over the traced rays
  uint64_t frame_rays = 0;  // W*S x H*S
  bool sampled = false;
  double scale() const { return counts.rays ? double(frame_rays) / double(counts.rays) : 0.0; }
};
FrameTrace trace_frame(const Bvh& bvh, const host::Frame& fr, uint64_t max_rays, int threads,
                       uint64_t seed = 1, std::vector<uint32_t>* fb_hits = nullptr);

}  // namespace ptp::cost
