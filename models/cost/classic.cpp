#include "models/cost/classic.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <random>
#include <thread>

#include <glm/geometric.hpp>

#include "models/util/error.hpp"

namespace ptp::cost {

bool moller_trumbore(const glm::dvec3& o, const glm::dvec3& d, const glm::dvec3& a, const glm::dvec3& b,
                     const glm::dvec3& c, double* t) {
  // Every operation below is in MT_TEST (24 add, 27 mul, 1 div, 8 cmp with the caller's t < best).
  const glm::dvec3 e1 = b - a, e2 = c - a;
  const glm::dvec3 p = glm::cross(d, e2);
  const double det = glm::dot(e1, p);
  if (!(det > 0.0 || det < 0.0)) return false;  // ray parallel to the plane (or a degenerate triangle)
  const double inv = 1.0 / det;
  const glm::dvec3 s = o - a;
  const double u = glm::dot(s, p) * inv;
  if (u < 0.0 || u > 1.0) return false;
  const glm::dvec3 q = glm::cross(s, e1);
  const double v = glm::dot(d, q) * inv;
  if (v < 0.0 || u + v > 1.0) return false;
  const double tt = glm::dot(e2, q) * inv;
  if (!(tt > 0.0)) return false;
  *t = tt;
  return true;
}

Bvh::Bvh(const host::Mesh& m) : m_(m) {
  const std::size_t n = m.triangles.size();
  if (n == 0) throw Error("classic ray caster: the mesh has no triangles");
  if (n >= UINT32_MAX / 2) throw Error("classic ray caster: too many triangles for 32-bit indices");
  order_.resize(n);
  std::vector<glm::dvec3> cen(n);
  for (std::size_t i = 0; i < n; ++i) {
    order_[i] = uint32_t(i);
    const auto& t = m.triangles[i];
    cen[i] = (m.positions[t[0]] + m.positions[t[1]] + m.positions[t[2]]) / 3.0;
  }
  nodes_.reserve(2 * (n / 2 + 1));
  nodes_.push_back({});
  // (node, first, count) work list: median split on the longest axis of the centroids' bounds.
  struct Item { uint32_t node, first, count; };
  std::vector<Item> work{{0, 0, uint32_t(n)}};
  while (!work.empty()) {
    const Item it = work.back();
    work.pop_back();
    Node& nd = nodes_[it.node];
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    double clo[3] = {INFINITY, INFINITY, INFINITY}, chi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (uint32_t i = it.first; i < it.first + it.count; ++i) {
      const auto& t = m.triangles[order_[i]];
      for (int k = 0; k < 3; ++k) {
        const glm::dvec3& p = m.positions[t[k]];
        for (int q = 0; q < 3; ++q) {
          lo[q] = std::min(lo[q], p[q]);
          hi[q] = std::max(hi[q], p[q]);
        }
      }
      for (int q = 0; q < 3; ++q) {
        clo[q] = std::min(clo[q], cen[order_[i]][q]);
        chi[q] = std::max(chi[q], cen[order_[i]][q]);
      }
    }
    // Pad the box so that rounding in the slab test never loses a hit on its faces.
    for (int q = 0; q < 3; ++q) {
      const double pad = 1e-9 * (std::fabs(lo[q]) + std::fabs(hi[q]) + (hi[q] - lo[q])) + 1e-300;
      nd.lo[q] = lo[q] - pad;
      nd.hi[q] = hi[q] + pad;
    }
    int axis = 0;
    for (int q = 1; q < 3; ++q)
      if (chi[q] - clo[q] > chi[axis] - clo[axis]) axis = q;
    if (it.count <= 4 || !(chi[axis] > clo[axis])) {
      nd.first = it.first;
      nd.count = it.count;
      continue;
    }
    const uint32_t half = it.count / 2;
    std::nth_element(order_.begin() + it.first, order_.begin() + it.first + half, order_.begin() + it.first + it.count,
                     [&](uint32_t a, uint32_t b) { return cen[a][axis] < cen[b][axis]; });
    const uint32_t left = uint32_t(nodes_.size());
    nd.first = left;
    nd.count = 0;
    nodes_.push_back({});
    nodes_.push_back({});
    work.push_back({left, it.first, half});
    work.push_back({left + 1, it.first + half, it.count - half});
  }
}

namespace {
// Slab test (SLAB_TEST): entry distance, or infinity when the ray misses the box within (0, t_max).
inline double slab(const double lo[3], const double hi[3], const glm::dvec3& o, const glm::dvec3& inv, double t_max) {
  double t0 = 0.0, t1 = t_max;
  for (int q = 0; q < 3; ++q) {
    double a = (lo[q] - o[q]) * inv[q], b = (hi[q] - o[q]) * inv[q];
    if (a > b) std::swap(a, b);
    // NaN (0 * inf: the origin on a slab plane of an axis-parallel ray) leaves the bound alone
    t0 = a > t0 ? a : t0;
    t1 = b < t1 ? b : t1;
  }
  return t0 <= t1 ? t0 : INFINITY;
}
}  // namespace

Hit Bvh::trace(const glm::dvec3& o, const glm::dvec3& d, TraceCounts& n) const {
  ++n.rays;
  const glm::dvec3 inv(1.0 / d.x, 1.0 / d.y, 1.0 / d.z);
  Hit best;
  struct Entry { uint32_t node; double t; };
  Entry stack[128];
  int sp = 0;
  ++n.box_tests;
  const double t_root = slab(nodes_[0].lo, nodes_[0].hi, o, inv, INFINITY);
  if (t_root < INFINITY) stack[sp++] = {0, t_root};
  while (sp > 0) {
    const Entry e = stack[--sp];
    if (e.t > best.t) continue;  // a nearer hit was found after this node was pushed
    ++n.node_visits;
    const Node& nd = nodes_[e.node];
    if (nd.count > 0) {
      for (uint32_t i = nd.first; i < nd.first + nd.count; ++i) {
        const uint32_t ti = order_[i];
        const auto& tr = m_.triangles[ti];
        ++n.tri_tests;
        double t;
        if (moller_trumbore(o, d, m_.positions[tr[0]], m_.positions[tr[1]], m_.positions[tr[2]], &t) &&
            (t < best.t || (t == best.t && ti < best.tri))) {
          best.t = t;
          best.tri = ti;
        }
      }
      continue;
    }
    if (sp > 125) throw Error("classic ray caster: traversal stack overflow");
    n.box_tests += 2;
    const Node& l = nodes_[nd.first];
    const Node& r = nodes_[nd.first + 1];
    const double tl = slab(l.lo, l.hi, o, inv, best.t), tr = slab(r.lo, r.hi, o, inv, best.t);
    // push the farther first: the nearer is visited next
    if (tl <= tr) {
      if (tr < INFINITY) stack[sp++] = {nd.first + 1, tr};
      if (tl < INFINITY) stack[sp++] = {nd.first, tl};
    } else {
      if (tl < INFINITY) stack[sp++] = {nd.first, tl};
      if (tr < INFINITY) stack[sp++] = {nd.first + 1, tr};
    }
  }
  if (best.tri != UINT32_MAX) ++n.hits;
  return best;
}

Hit brute_force(const host::Mesh& m, const glm::dvec3& o, const glm::dvec3& d) {
  Hit best;
  for (std::size_t i = 0; i < m.triangles.size(); ++i) {
    const auto& tr = m.triangles[i];
    double t;
    if (moller_trumbore(o, d, m.positions[tr[0]], m.positions[tr[1]], m.positions[tr[2]], &t) && t < best.t) {
      best.t = t;
      best.tri = uint32_t(i);
    }
  }
  return best;
}

Ops saarcor_ops(const TraceCounts& n) {
  return double(n.node_visits) * SAARCOR_TRAV + double(n.tri_tests) * (SAARCOR_TRANS + SAARCOR_INTERS);
}

Ops implemented_ops(const TraceCounts& n) {
  return double(n.rays) * RAY_SETUP + double(n.box_tests) * SLAB_TEST + double(n.tri_tests) * MT_TEST;
}

FrameTrace trace_frame(const Bvh& bvh, const host::Frame& fr, uint64_t max_rays, int threads, uint64_t seed,
                       std::vector<uint32_t>* fb_hits) {
  FrameTrace ft;
  ft.frame_rays = uint64_t(fr.ws) * uint64_t(fr.hs);
  if (max_rays == 0) throw Error("classic ray caster: the ray budget must be positive");
  ft.sampled = ft.frame_rays > max_rays;
  const uint64_t n = ft.sampled ? max_rays : ft.frame_rays;
  std::vector<uint64_t> pick;
  if (ft.sampled) {
    std::mt19937_64 rng(seed);
    std::uniform_int_distribution<uint64_t> u(0, ft.frame_rays - 1);
    pick.resize(n);
    for (auto& p : pick) p = u(rng);
  } else if (fb_hits) {
    fb_hits->assign(n, UINT32_MAX);
  }
  if (threads <= 0) threads = int(std::max(1u, std::thread::hardware_concurrency()));
  const glm::dvec3 eye = fr.cam.eye;
  std::vector<TraceCounts> per(threads);
  std::atomic<uint64_t> next{0};
  constexpr uint64_t BLOCK = 4096;
  auto worker = [&](int t) {
    TraceCounts local;
    for (uint64_t b; (b = next.fetch_add(BLOCK)) < n;)
      for (uint64_t i = b; i < std::min(n, b + BLOCK); ++i) {
        const uint64_t s = ft.sampled ? pick[i] : i;
        const int col = int(s % uint64_t(fr.ws)), row = int(s / uint64_t(fr.ws));
        const Hit h = bvh.trace(eye, fr.ray_dir(col, row), local);
        if (fb_hits && !ft.sampled) (*fb_hits)[s] = h.tri;
      }
    per[t] = local;
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker, t);
  worker(0);
  for (auto& th : pool) th.join();
  for (const auto& c : per) ft.counts.add(c);
  return ft;
}

}  // namespace ptp::cost
