#include "host/uts_grid.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <thread>
#include <unordered_map>

#include <glm/geometric.hpp>

#include "host/parallel.hpp"
#include "models/util/error.hpp"

namespace ptp::host {
namespace {

uint64_t key(uint32_t a, uint32_t b) { return a < b ? (uint64_t(a) << 32) | b : (uint64_t(b) << 32) | a; }

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The inner control point of a PN edge curve next to x, towards y (Vlachos et al. 2001); the
// straight line's when the edge is flat.
glm::dvec3 ctrl(const glm::dvec3& x, const glm::dvec3& y, const glm::dvec3& nx, bool flat) {
  if (flat) return (2.0 * x + y) / 3.0;
  return (2.0 * x + y - glm::dot(y - x, nx) * nx) / 3.0;
}

// The PN triangle (Vlachos et al. 2001) over corners P with normals N; edge k (P[k], P[k+1]) flat
// when flat[k]. Its boundary curves are the edge curves of ctrl(), so neighbours agree.
struct PnPatch {
  glm::dvec3 p[3], e[6], b111;  // e: b210, b120, b021, b012, b102, b201
  PnPatch(const glm::dvec3* P, const glm::dvec3* N, const bool* flat) {
    for (int k = 0; k < 3; ++k) p[k] = P[k];
    e[0] = ctrl(P[0], P[1], N[0], flat[0]);
    e[1] = ctrl(P[1], P[0], N[1], flat[0]);
    e[2] = ctrl(P[1], P[2], N[1], flat[1]);
    e[3] = ctrl(P[2], P[1], N[2], flat[1]);
    e[4] = ctrl(P[2], P[0], N[2], flat[2]);
    e[5] = ctrl(P[0], P[2], N[0], flat[2]);
    const glm::dvec3 E6 = (e[0] + e[1] + e[2] + e[3] + e[4] + e[5]) / 6.0;
    b111 = E6 + 0.5 * (E6 - (P[0] + P[1] + P[2]) / 3.0);
  }
  // At barycentric weights (u, v, w) of P[0], P[1], P[2].
  glm::dvec3 at(double u, double v, double w) const {
    return u * u * u * p[0] + v * v * v * p[1] + w * w * w * p[2] + 3.0 * u * u * v * e[0] + 3.0 * u * v * v * e[1] +
           3.0 * u * u * w * e[5] + 3.0 * v * v * w * e[2] + 3.0 * u * w * w * e[4] + 3.0 * v * w * w * e[3] +
           6.0 * u * v * w * b111;
  }
};

// Which coarse edges are split flat: crease edges, and every edge at a crease vertex (an end of a
// crease edge, or a vertex without a normal), as refine_to_edge_length does; and the PN patch of
// a coarse face under that rule. Points on an edge depend on that edge alone.
struct CoarseSurface {
  const CoarseMesh& c;
  std::vector<char> crease_v;
  explicit CoarseSurface(const CoarseMesh& cm) : c(cm), crease_v(cm.mesh.positions.size(), 0) {
    for (uint64_t e : c.crease_edges) crease_v[uint32_t(e >> 32)] = crease_v[uint32_t(e)] = 1;
    for (std::size_t v = 0; v < crease_v.size(); ++v)
      if (c.normals[v] == glm::dvec3(0.0)) crease_v[v] = 1;
  }
  bool flat(uint32_t a, uint32_t b) const {
    return crease_v[a] || crease_v[b] || std::binary_search(c.crease_edges.begin(), c.crease_edges.end(), key(a, b));
  }
  PnPatch patch(std::size_t f) const {
    const auto& T = c.mesh.triangles[f];
    const glm::dvec3 P[3] = {c.mesh.positions[T[0]], c.mesh.positions[T[1]], c.mesh.positions[T[2]]};
    const glm::dvec3 N[3] = {c.normals[T[0]], c.normals[T[1]], c.normals[T[2]]};
    const bool fl[3] = {flat(T[0], T[1]), flat(T[1], T[2]), flat(T[2], T[0])};
    return PnPatch(P, N, fl);
  }
};

// The input's smooth surface, as the edge refinement sees it: the PN triangle of every input
// triangle over its area-weighted vertex normals, flat at crease vertices (crease_vertices();
// boundaries curve, as the refinement's; the input itself with --refine flat), and the closest
// point on it of any point near it.
struct InputSurface {
  const Mesh& in;
  std::vector<char> crease_v;
  std::vector<glm::dvec3> n;
  bool pn;
  ClosestPoints cp;
  InputSurface(const Mesh& m, const std::vector<char>& crease_vertex, bool normal_based)
      : in(m), crease_v(crease_vertex), n(vertex_normals(m)), pn(normal_based), cp(m) {}
  glm::dvec3 at(uint32_t tri, const std::array<double, 3>& w) const {
    const auto& t = in.triangles[tri];
    const glm::dvec3 P[3] = {in.positions[t[0]], in.positions[t[1]], in.positions[t[2]]};
    if (!pn) return w[0] * P[0] + w[1] * P[1] + w[2] * P[2];
    const glm::dvec3 N[3] = {n[t[0]], n[t[1]], n[t[2]]};
    bool fl[3];
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = t[k], b = t[(k + 1) % 3];
      fl[k] = crease_v[a] || crease_v[b] || n[a] == glm::dvec3(0.0) || n[b] == glm::dvec3(0.0);
    }
    return PnPatch(P, N, fl).at(w[0], w[1], w[2]);
  }
  // q moved onto the smooth surface: the point of the PN triangle above q's closest input point.
  glm::dvec3 onto(const glm::dvec3& q) const {
    const auto hit = cp.closest(q);
    return at(hit.first, hit.second);
  }
};

// Moves every coarse vertex onto the input's smooth surface at its closest input point (CGAL
// leaves it on the input's flat facets; on a crease the smooth surface is those facets).
void lift_to_input_pn(CoarseMesh& c, const InputSurface& s) {
  for (std::size_t v = 0; v < c.mesh.positions.size(); ++v) c.mesh.positions[v] = s.at(c.foot_triangle[v], c.foot_bary[v]);
}

// The cubic of coarse edge (u, v), u < v, as the grid places its points (flat on creases).
struct EdgeCubic {
  glm::dvec3 p0, c1, c2, p1;
  EdgeCubic(const CoarseMesh& c, const CoarseSurface& surf, uint32_t u, uint32_t v) {
    const bool fl = surf.flat(u, v);
    p0 = c.mesh.positions[u], p1 = c.mesh.positions[v];
    c1 = ctrl(p0, p1, c.normals[u], fl), c2 = ctrl(p1, p0, c.normals[v], fl);
  }
  glm::dvec3 at(int t, int n) const {
    const double s = double(t) / n, r = 1.0 - s;
    return r * r * r * p0 + 3.0 * r * r * s * c1 + 3.0 * r * s * s * c2 + s * s * s * p1;
  }
};

// The median edge length of a mesh (a sample of its triangles for large meshes).
double median_edge(const Mesh& m) {
  std::vector<double> e;
  const std::size_t step = std::max<std::size_t>(1, m.triangles.size() / 20000);
  for (std::size_t i = 0; i < m.triangles.size(); i += step) {
    const auto& t = m.triangles[i];
    for (int k = 0; k < 3; ++k) e.push_back(glm::length(m.positions[t[k]] - m.positions[t[(k + 1) % 3]]));
  }
  if (e.empty()) return 0.0;
  std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
  return e[e.size() / 2];
}

}  // namespace

std::size_t flip_long_edges(Mesh& m, double l_max) {
  const double l2 = l_max * l_max;
  auto len2 = [&](uint32_t a, uint32_t b) {
    const glm::dvec3 d = m.positions[a] - m.positions[b];
    return glm::dot(d, d);
  };
  // The triangles with a long edge, and per long edge its two triangles (directed a -> b in one).
  std::unordered_map<uint64_t, std::array<uint32_t, 2>> side;
  for (std::size_t i = 0; i < m.triangles.size(); ++i) {
    const auto& t = m.triangles[i];
    for (int k = 0; k < 3; ++k)
      if (len2(t[k], t[(k + 1) % 3]) > l2) {
        auto it = side.emplace(key(t[k], t[(k + 1) % 3]), std::array<uint32_t, 2>{UINT32_MAX, UINT32_MAX}).first;
        (it->second[0] == UINT32_MAX ? it->second[0] : it->second[1]) = uint32_t(i);
      }
  }
  if (side.empty()) return 0;
  // The triangles around every vertex of those triangles (to refuse a flip onto an existing edge).
  std::unordered_map<uint32_t, std::vector<uint32_t>> around;
  std::vector<char> wanted(m.positions.size(), 0);
  for (const auto& kv : side)
    for (uint32_t t : kv.second)
      if (t != UINT32_MAX)
        for (uint32_t v : m.triangles[t]) wanted[v] = 1;
  for (std::size_t i = 0; i < m.triangles.size(); ++i)
    for (uint32_t v : m.triangles[i])
      if (wanted[v]) around[v].push_back(uint32_t(i));
  auto has_edge = [&](uint32_t c, uint32_t d) {
    for (uint32_t t : around[c])
      for (uint32_t v : m.triangles[t])
        if (v == d) return true;
    return false;
  };
  auto normal = [&](uint32_t a, uint32_t b, uint32_t c) {
    return glm::cross(m.positions[b] - m.positions[a], m.positions[c] - m.positions[a]);
  };
  std::vector<uint64_t> order;
  for (const auto& kv : side) order.push_back(kv.first);
  std::sort(order.begin(), order.end());  // a fixed order: the same UTS on every run
  std::size_t flipped = 0;
  for (uint64_t e : order) {
    const auto tt = side[e];
    if (tt[1] == UINT32_MAX) continue;  // a border or an edge already flipped away
    const uint32_t a0 = uint32_t(e >> 32), b0 = uint32_t(e);
    auto& t1 = m.triangles[tt[0]];
    auto& t2 = m.triangles[tt[1]];
    // t1 = (a, b, c) and t2 = (b, a, d), rotated so.
    int k1 = -1, k2 = -1;
    for (int k = 0; k < 3; ++k) {
      if ((t1[k] == a0 && t1[(k + 1) % 3] == b0) || (t1[k] == b0 && t1[(k + 1) % 3] == a0)) k1 = k;
      if ((t2[k] == a0 && t2[(k + 1) % 3] == b0) || (t2[k] == b0 && t2[(k + 1) % 3] == a0)) k2 = k;
    }
    if (k1 < 0 || k2 < 0) continue;  // one of them changed by an earlier flip
    const uint32_t a = t1[k1], b = t1[(k1 + 1) % 3], c = t1[(k1 + 2) % 3], d = t2[(k2 + 2) % 3];
    if (t2[k2] != b || t2[(k2 + 1) % 3] != a || c == d) continue;  // not consistently wound
    if (len2(c, d) > l2 || has_edge(c, d)) continue;
    const glm::dvec3 n0 = normal(a, b, c) + normal(b, a, d);
    if (glm::dot(normal(a, d, c), n0) <= 0 || glm::dot(normal(d, b, c), n0) <= 0) continue;
    t1 = {a, d, c};
    t2 = {d, b, c};
    around[a].erase(std::remove(around[a].begin(), around[a].end(), tt[1]), around[a].end());
    around[b].erase(std::remove(around[b].begin(), around[b].end(), tt[0]), around[b].end());
    around[c].push_back(tt[1]);
    around[d].push_back(tt[0]);
    ++flipped;
  }
  return flipped;
}

std::vector<char> split_long_edges_locally(Mesh& m, double l_max, const UtsBuildOptions& opt,
                                           std::vector<uint32_t>* root_end) {
  const double l2 = l_max * l_max;
  std::vector<char> bad(m.triangles.size(), 0);
  parallel_for(m.triangles.size(), opt.threads, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      const auto& t = m.triangles[i];
      for (int k = 0; k < 3; ++k) {
        const glm::dvec3 d = m.positions[t[k]] - m.positions[t[(k + 1) % 3]];
        if (glm::dot(d, d) > l2) bad[i] = 1;
      }
    }
  });
  Mesh sub;
  std::vector<uint32_t> local(m.positions.size(), UINT32_MAX);
  std::size_t kept = 0;
  for (std::size_t i = 0; i < m.triangles.size(); ++i) {
    if (!bad[i]) {
      m.triangles[kept++] = m.triangles[i];
      continue;
    }
    std::array<uint32_t, 3> t;
    for (int k = 0; k < 3; ++k) {
      uint32_t& l = local[m.triangles[i][k]];
      if (l == UINT32_MAX) {
        l = uint32_t(sub.positions.size());
        sub.positions.push_back(m.positions[m.triangles[i][k]]);
      }
      t[k] = l;
    }
    sub.triangles.push_back(t);
  }
  if (root_end) root_end->clear();
  if (sub.triangles.empty()) return bad;
  m.triangles.resize(kept);
  std::vector<uint32_t> global(sub.positions.size());
  for (std::size_t v = 0; v < local.size(); ++v)
    if (local[v] != UINT32_MAX) global[local[v]] = uint32_t(v);
  local = {};
  refine_to_edge_length(sub, l_max, opt.max_triangles, opt.refine, nullptr, nullptr, root_end);
  // refine_to_edge_length keeps the submesh's vertices first and appends the new ones. Grown to
  // the exact size once (push_back's doubling would leave up to a whole mesh of slack alive
  // through the encoding: peak memory, docs/stream.md).
  m.positions.reserve(m.positions.size() + (sub.positions.size() - global.size()));
  m.triangles.reserve(m.triangles.size() + sub.triangles.size());
  for (std::size_t v = global.size(); v < sub.positions.size(); ++v) {
    global.push_back(uint32_t(m.positions.size()));
    m.positions.push_back(sub.positions[v]);
  }
  for (const auto& t : sub.triangles) m.triangles.push_back({global[t[0]], global[t[1]], global[t[2]]});
  return bad;
}

namespace {

// Segments per coarse edge for the per-edge grid: the fewest n_e for which the edge's points, at
// t / n_e on its cubic and moved onto the input's surface as the grid's are, lie at most L_max
// apart (starting from edge_stretch x the cubic's length / L_max). Edges in key order.
struct EdgeSegments {
  std::vector<uint64_t> edges;
  std::vector<int> n;
  int max_n = 0;
  double mean_n = 0;
  double triangles = 0;  // sum over faces of n_f^2 (an upper bound of the grid's count)
};

EdgeSegments edge_segments(const CoarseMesh& c, const InputSurface& input, double l_max, const UtsBuildOptions& opt) {
  EdgeSegments s;
  const Mesh& cm = c.mesh;
  for (const auto& t : cm.triangles)
    for (int k = 0; k < 3; ++k) s.edges.push_back(key(t[k], t[(k + 1) % 3]));
  std::sort(s.edges.begin(), s.edges.end());
  s.edges.erase(std::unique(s.edges.begin(), s.edges.end()), s.edges.end());
  s.n.assign(s.edges.size(), 1);
  const CoarseSurface surf(c);
  parallel_for(s.edges.size(), opt.threads, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      const uint32_t u = uint32_t(s.edges[i] >> 32), v = uint32_t(s.edges[i]);
      const EdgeCubic cubic(c, surf, u, v);
      double len = 0;
      glm::dvec3 prev = cubic.p0;
      for (int t = 1; t <= 16; ++t) {
        const glm::dvec3 q = cubic.at(t, 16);
        len += glm::length(q - prev);
        prev = q;
      }
      int n = std::max(1, int(std::ceil(opt.edge_stretch * len / l_max - 1e-9)));
      // A few more at most: where the move jumps (a closest point on another sheet) no n fits,
      // and the local splitting after the grid takes what is left.
      const int n_cap = std::min(1024, n + 2 + n / 4);
      for (; n < n_cap; ++n) {
        bool fits = true;
        prev = cubic.p0;
        for (int t = 1; t <= n && fits; ++t) {
          const glm::dvec3 q = t < n ? input.onto(cubic.at(t, n)) : cubic.p1;
          fits = glm::length(q - prev) <= l_max;
          prev = q;
        }
        if (fits) break;
      }
      s.n[i] = n;
    }
  });
  double sum = 0;
  for (int n : s.n) {
    s.max_n = std::max(s.max_n, n);
    sum += n;
  }
  s.mean_n = s.n.empty() ? 0.0 : sum / double(s.n.size());
  for (const auto& t : cm.triangles) {
    int nf = 0;
    for (int k = 0; k < 3; ++k)
      nf = std::max(nf, s.n[std::size_t(std::lower_bound(s.edges.begin(), s.edges.end(), key(t[k], t[(k + 1) % 3])) - s.edges.begin())]);
    s.triangles += double(nf) * nf;
  }
  return s;
}

// Squared distance from p to triangle (a, b, c) (Ericson, Real-Time Collision Detection, 5.1.5).
double dist2_point_triangle(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
  auto d2 = [&p](const glm::dvec3& q) { return glm::dot(p - q, p - q); };
  const glm::dvec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = glm::dot(ab, ap), d2_ = glm::dot(ac, ap);
  if (d1 <= 0 && d2_ <= 0) return d2(a);
  const glm::dvec3 bp = p - b;
  const double d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return d2(b);
  const double vc = d1 * d4 - d3 * d2_;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return d2(a + d1 / (d1 - d3) * ab);
  const glm::dvec3 cp = p - c;
  const double d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return d2(c);
  const double vb = d5 * d2_ - d1 * d6;
  if (vb <= 0 && d2_ >= 0 && d6 <= 0) return d2(a + d2_ / (d2_ - d6) * ac);
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) return d2(b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b));
  const double den = va + vb + vc;
  if (!(den > 0)) return std::min(d2(a), std::min(d2(b), d2(c)));  // degenerate: its corners
  return d2(a + ab * (vb / den) + ac * (vc / den));
}

}  // namespace

std::vector<uint32_t> far_input_vertices(const Mesh& input, const CoarseMesh& c, const Mesh& g,
                                         const std::vector<std::size_t>& face_triangles, double tol, unsigned threads) {
  const Mesh& cm = c.mesh;
  if (face_triangles.size() != cm.triangles.size() + 1) throw Error("far_input_vertices: one grid range per coarse face needed");
  // The coarse faces around each coarse vertex.
  std::vector<uint32_t> start(cm.positions.size() + 1, 0), around(3 * cm.triangles.size());
  for (const auto& t : cm.triangles)
    for (uint32_t v : t) ++start[v + 1];
  for (std::size_t v = 0; v < cm.positions.size(); ++v) start[v + 1] += start[v];
  {
    std::vector<uint32_t> at(start.begin(), start.end() - 1);
    for (std::size_t f = 0; f < cm.triangles.size(); ++f)
      for (uint32_t v : cm.triangles[f]) around[at[v]++] = uint32_t(f);
  }
  std::vector<char> used(input.positions.size(), 0);
  for (const auto& t : input.triangles)
    for (uint32_t v : t) used[v] = 1;
  const ClosestPoints coarse(cm);
  const double tol2 = tol * tol;
  auto near_face = [&](const glm::dvec3& p, std::size_t f) {
    for (std::size_t t = face_triangles[f]; t < face_triangles[f + 1]; ++t) {
      const auto& T = g.triangles[t];
      if (dist2_point_triangle(p, g.positions[T[0]], g.positions[T[1]], g.positions[T[2]]) <= tol2) return true;
    }
    return false;
  };
  std::vector<char> far(input.positions.size(), 0);
  parallel_for(input.positions.size(), threads, [&](std::size_t b, std::size_t e) {
    for (std::size_t v = b; v < e; ++v) {
      if (!used[v]) continue;
      const glm::dvec3& p = input.positions[v];
      const uint32_t f = coarse.closest(p).first;
      if (near_face(p, f)) continue;
      bool near = false;
      for (uint32_t cv : cm.triangles[f])
        for (uint32_t k = start[cv]; k < start[cv + 1] && !near; ++k) near = around[k] != f && near_face(p, around[k]);
      far[v] = !near;
    }
  });
  std::vector<uint32_t> out;
  for (std::size_t v = 0; v < far.size(); ++v)
    if (far[v]) out.push_back(uint32_t(v));
  return out;
}

Mesh grid_split(const CoarseMesh& c, int n, unsigned threads, std::vector<std::size_t>* face_triangles) {
  if (n < 1 || n > 1024) throw Error("grid_split: n must lie in 1..1024 (got " + std::to_string(n) + ")");
  return grid_split_edges(c, [n](uint32_t, uint32_t) { return n; }, threads, face_triangles);
}

Mesh grid_split_edges(const CoarseMesh& c, const std::function<int(uint32_t, uint32_t)>& edge_n, unsigned threads,
                      std::vector<std::size_t>* face_triangles, double zigzag_l_max, std::size_t* zigzag_faces) {
  const Mesh& cm = c.mesh;
  const std::size_t V = cm.positions.size(), F = cm.triangles.size();
  // Edges: one id per undirected edge, in key order.
  std::vector<uint64_t> keys(3 * F);
  for (std::size_t f = 0; f < F; ++f)
    for (int k = 0; k < 3; ++k) keys[3 * f + k] = key(cm.triangles[f][k], cm.triangles[f][(k + 1) % 3]);
  std::vector<uint64_t> edges = keys;
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  const std::size_t E = edges.size();
  std::vector<uint32_t> face_edge(3 * F);
  for (std::size_t i = 0; i < 3 * F; ++i)
    face_edge[i] = uint32_t(std::lower_bound(edges.begin(), edges.end(), keys[i]) - edges.begin());
  keys = {};
  // Segments per edge, and where each edge's inner points start (prefix sums of n_e - 1).
  std::vector<int> en(E);
  std::vector<std::size_t> edge_off(E + 1, 0);
  for (std::size_t i = 0; i < E; ++i) {
    en[i] = edge_n(uint32_t(edges[i] >> 32), uint32_t(edges[i]));
    if (en[i] < 1 || en[i] > 1024)
      throw Error("grid_split: segments per edge must lie in 1..1024 (got " + std::to_string(en[i]) + ")");
    edge_off[i + 1] = edge_off[i] + std::size_t(en[i] - 1);
  }
  // A face's grid has n_f = the most segments of its three edges; an edge with fewer has the
  // face's boundary points merged onto its own (the triangles that collapse are dropped).
  std::vector<int> fn(F);
  std::size_t inner_bound = 0;
  for (std::size_t f = 0; f < F; ++f) {
    fn[f] = std::max(en[face_edge[3 * f]], std::max(en[face_edge[3 * f + 1]], en[face_edge[3 * f + 2]]));
    inner_bound += std::size_t(fn[f] - 1) * std::size_t(std::max(0, fn[f] - 2)) / 2;
  }
  const CoarseSurface surf(c);
  const std::size_t face_base = V + edge_off[E];
  if (face_base + inner_bound >= UINT32_MAX) throw Error("grid_split: the grid needs more than 32-bit indices");
  Mesh out;
  out.positions.reserve(face_base + inner_bound);  // the grid's count (a zigzag's rays may differ)
  out.positions.resize(face_base);
  std::copy(cm.positions.begin(), cm.positions.end(), out.positions.begin());
  // Edge points, from the lower vertex id to the higher: the edge's cubic alone.
  parallel_for(E, threads, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      const EdgeCubic cubic(c, surf, uint32_t(edges[i] >> 32), uint32_t(edges[i]));
      for (int t = 1; t < en[i]; ++t) out.positions[V + edge_off[i] + std::size_t(t - 1)] = cubic.at(t, en[i]);
    }
  });
  // Thin faces (kept input slivers: a grid is n_f^2 triangles however narrow the face) are
  // zigzagged instead when that has fewer triangles: from the corner B opposite the edge CA of
  // fewest segments (m), one ray to each of CA's points (the outer two are the edges BA and BC),
  // the inner rays on the face's PN patch with points at most L_max / 2 apart, and each band
  // between two neighbouring rays one zigzag (its diagonals, the shorter first, <= L_max: a
  // sparse edge beside a dense ray keeps them near the band's width). m = 1 is the face's
  // boundary polygon alone. A face where some diagonal would be longer keeps its grid. Inner ray
  // points are numbered face_base + their index here until the face's offset is known.
  std::vector<std::vector<std::array<uint32_t, 3>>> zig(zigzag_l_max > 0 ? F : 0);
  std::vector<std::vector<glm::dvec3>> zig_points(zig.size());
  if (zigzag_l_max > 0) {
    const double z2 = zigzag_l_max * zigzag_l_max;
    parallel_for(F, threads, [&](std::size_t fb, std::size_t fe) {
      std::vector<std::vector<uint32_t>> rays;
      std::vector<uint32_t> P, ca;
      std::vector<glm::dvec3> pts;
      std::vector<std::array<uint32_t, 3>> tris;
      for (std::size_t f = fb; f < fe; ++f) {
        const auto& T = cm.triangles[f];
        int r = 0;  // corners A = T[r], B, C with C -> A the edge of the fewest segments (B opposite it)
        for (int k = 1; k < 3; ++k)
          if (en[face_edge[3 * f + std::size_t((k + 2) % 3)]] < en[face_edge[3 * f + std::size_t((r + 2) % 3)]]) r = k;
        const int ka = r, kb = (r + 1) % 3, kc = (r + 2) % 3;
        const int m = en[face_edge[3 * f + std::size_t(kc)]];
        if (fn[f] < 3 || 2 * m > fn[f]) continue;  // not thin: its grid is as good
        // the points of face edge k from corner T[k] to T[k + 1] (reversed: from T[k + 1]), both excluded
        auto edge_points = [&](int k, bool reversed, std::vector<uint32_t>& out_ids) {
          const std::size_t e = face_edge[3 * f + std::size_t(k)];
          const int ne = en[e];
          const bool up = T[k] < T[(k + 1) % 3];
          for (int s = 1; s < ne; ++s) {
            const int t = reversed ? ne - s : s;  // steps from T[k]
            out_ids.push_back(uint32_t(V + edge_off[e] + std::size_t((up ? t : ne - t) - 1)));
          }
        };
        auto pos = [&](uint32_t id) -> const glm::dvec3& { return id >= face_base ? pts[id - face_base] : out.positions[id]; };
        auto d2 = [&](uint32_t x, uint32_t y) {
          const glm::dvec3 d = pos(x) - pos(y);
          return glm::dot(d, d);
        };
        ca.assign(1, T[ka]);  // CA's points from A to C: ray i ends at ca[i]
        edge_points(kc, true, ca);
        ca.push_back(T[kc]);
        rays.assign(std::size_t(m) + 1, std::vector<uint32_t>(1, T[kb]));
        edge_points(ka, true, rays[0]);  // B -> A
        rays[0].push_back(T[ka]);
        edge_points(kb, false, rays[std::size_t(m)]);  // B -> C
        rays[std::size_t(m)].push_back(T[kc]);
        pts.clear();
        bool fits = true;
        if (m > 1) {
          const PnPatch patch = surf.patch(f);
          auto at = [&](double sb, double t) {  // s along the ray from B, t along CA from A
            double w[3];
            w[ka] = sb * (1.0 - t), w[kb] = 1.0 - sb, w[kc] = sb * t;
            return patch.at(w[0], w[1], w[2]);
          };
          for (int i = 1; i < m && fits; ++i) {
            const double t = double(i) / m;
            double len = 0;
            for (int q = 1; q <= 8; ++q) len += glm::length(at(q / 8.0, t) - at((q - 1) / 8.0, t));
            const int n = std::max(1, int(std::ceil(2.0 * len / zigzag_l_max)));
            auto& ray = rays[std::size_t(i)];
            for (int j = 1; j < n; ++j) {
              ray.push_back(uint32_t(face_base + pts.size()));
              pts.push_back(at(double(j) / n, t));
            }
            ray.push_back(ca[std::size_t(i)]);
            for (std::size_t j = 1; j < ray.size() && fits; ++j) fits = d2(ray[j - 1], ray[j]) <= z2;
          }
        }
        tris.clear();
        for (int i = 0; i < m && fits; ++i) {  // band i: from B between ray i and ray i + 1 to ca[i]
          const std::vector<uint32_t>& Q = rays[std::size_t(i)];
          P = rays[std::size_t(i) + 1];
          P.push_back(ca[std::size_t(i)]);
          const std::size_t a = P.size() - 1, b = Q.size() - 1;
          tris.push_back({Q[1], P[0], P[1]});
          std::size_t x = 1, y = 1;
          auto done = [&] { return (x == a && y == b - 1) || (x == a - 1 && y == b); };
          fits = done() || d2(P[1], Q[1]) <= z2;
          while (fits && !done()) {
            // P steps onto the shared end P[a] = Q[b] last only: a fan from it over Q's rest would be
            // flat (Q's last points lie on Q's ray or edge towards it); Q may step onto it earlier
            const bool can_p = x < a && (x + 1 < a || y == b - 1), can_q = y < b;
            if (can_p && (!can_q || d2(P[x + 1], Q[y]) <= d2(P[x], Q[y + 1]))) {
              tris.push_back({Q[y], P[x], P[x + 1]});
              ++x;
            } else {
              tris.push_back({Q[y + 1], Q[y], P[x]});
              ++y;
            }
            fits = done() || d2(P[x], Q[y]) <= z2;
          }
        }
        if (fits && tris.size() < std::size_t(fn[f]) * std::size_t(fn[f])) {  // against the grid's count below
          zig[f] = tris;
          zig_points[f] = pts;
        }
      }
    });
  }
  // Where each face's inner points start (set below, once it is known which faces zigzag; the
  // counting before it compares ids only, which the offsets do not change).
  std::vector<std::size_t> face_off(F + 1, 0);
  // Grid point (i, j, k) of face f, i + j + k = n_f: barycentric weights of its corners a, b, c.
  auto vid = [&](std::size_t f, int i, int j, int k) -> uint32_t {
    const auto& T = cm.triangles[f];
    const int n = fn[f];
    if (j == 0 && k == 0) return T[0];
    if (i == 0 && k == 0) return T[1];
    if (i == 0 && j == 0) return T[2];
    // steps of 1/n_f from `from` towards `to`, onto the edge's own n_e points (every one of them
    // is hit: consecutive steps move by 0 or 1 point, as n_e <= n_f).
    auto on_edge = [&](int kk, uint32_t from, uint32_t to, int steps) -> uint32_t {
      const std::size_t e = face_edge[3 * f + std::size_t(kk)];
      const int ne = en[e];
      const int t = from < to ? steps : n - steps;  // in the edge's direction (lower id first)
      const int m = ne == n ? t : int((2 * int64_t(t) * ne + n) / (2 * int64_t(n)));  // round(t n_e / n_f)
      if (m == 0) return std::min(from, to);
      if (m == ne) return std::max(from, to);
      return uint32_t(V + edge_off[e] + std::size_t(m - 1));
    };
    if (k == 0) return on_edge(0, T[0], T[1], j);
    if (i == 0) return on_edge(1, T[1], T[2], k);
    if (j == 0) return on_edge(2, T[2], T[0], i);
    const std::size_t row = std::size_t(k - 1) * std::size_t(n - 1) - std::size_t(k - 1) * std::size_t(k) / 2;
    return uint32_t(face_base + face_off[f] + row + std::size_t(j - 1));
  };
  // Rows of constant k: up triangles (i+1, j, k)(i, j+1, k)(i, j, k+1), down triangles
  // (i, j+1, k+1)(i+1, j, k+1)(i+1, j+1, k); both keep the winding of (a, b, c). Those that an
  // edge with fewer points collapsed are skipped.
  auto each_triangle = [&](std::size_t f, auto&& emit) {
    const int n = fn[f];
    for (int k = 0; k < n; ++k)
      for (int j = 0; j <= n - 1 - k; ++j) {
        const int i = n - 1 - j - k;
        const std::array<uint32_t, 3> up = {vid(f, i + 1, j, k), vid(f, i, j + 1, k), vid(f, i, j, k + 1)};
        if (up[0] != up[1] && up[1] != up[2] && up[2] != up[0]) emit(up);
        if (i >= 1) {
          const std::array<uint32_t, 3> dn = {vid(f, i - 1, j + 1, k + 1), vid(f, i, j, k + 1), vid(f, i, j + 1, k)};
          if (dn[0] != dn[1] && dn[1] != dn[2] && dn[2] != dn[0]) emit(dn);
        }
      }
  };
  std::vector<std::size_t> tri_off(F + 1, 0);
  parallel_for(F, threads, [&](std::size_t fb, std::size_t fe) {
    for (std::size_t f = fb; f < fe; ++f) {
      if (fn[f] == en[face_edge[3 * f]] && fn[f] == en[face_edge[3 * f + 1]] && fn[f] == en[face_edge[3 * f + 2]]) {
        tri_off[f + 1] = std::size_t(fn[f]) * std::size_t(fn[f]);
        continue;
      }
      std::size_t cnt = 0;
      each_triangle(f, [&](const std::array<uint32_t, 3>&) { ++cnt; });
      tri_off[f + 1] = cnt;
      if (!zig.empty() && !zig[f].empty()) {  // the zigzag only when it has fewer triangles
        if (zig[f].size() < cnt) {
          tri_off[f + 1] = zig[f].size();
        } else {
          zig[f] = {};
          zig_points[f] = {};
        }
      }
    }
  });
  std::size_t zigzagged = 0;
  for (std::size_t f = 0; f < F; ++f) {
    const bool z = !zig.empty() && !zig[f].empty();
    zigzagged += z;
    face_off[f + 1] = face_off[f] + (z ? zig_points[f].size() : std::size_t(fn[f] - 1) * std::size_t(std::max(0, fn[f] - 2)) / 2);
    tri_off[f + 1] += tri_off[f];
  }
  if (zigzag_faces) *zigzag_faces = zigzagged;
  if (face_base + face_off[F] >= UINT32_MAX) throw Error("grid_split: the grid needs more than 32-bit indices");
  out.positions.resize(face_base + face_off[F]);
  if (face_triangles) *face_triangles = tri_off;
  if (tri_off[F] >= UINT32_MAX) throw Error("grid_split: the grid needs more than 32-bit indices");
  out.triangles.resize(tri_off[F]);
  parallel_for(F, threads, [&](std::size_t fb, std::size_t fe) {
    for (std::size_t f = fb; f < fe; ++f) {
      if (!zig.empty() && !zig[f].empty()) {  // its inner ray points at the face's offset now
        std::copy(zig_points[f].begin(), zig_points[f].end(), out.positions.begin() + std::ptrdiff_t(face_base + face_off[f]));
        std::size_t o = tri_off[f];
        for (auto t : zig[f]) {
          for (uint32_t& v : t)
            if (v >= face_base) v = uint32_t(v + face_off[f]);
          out.triangles[o++] = t;
        }
        continue;
      }
      const PnPatch patch = surf.patch(f);  // edges flat as the edge points above
      const int n = fn[f];
      for (int k = 1; k <= n - 2; ++k)
        for (int j = 1; j <= n - 1 - k; ++j) {
          const int i = n - j - k;
          out.positions[vid(f, i, j, k)] = patch.at(double(i) / n, double(j) / n, double(k) / n);
        }
      std::size_t o = tri_off[f];
      each_triangle(f, [&](const std::array<uint32_t, 3>& t) { out.triangles[o++] = t; });
    }
  });
  return out;
}

void build_uts(Mesh& m, double l_max, const UtsBuildOptions& opt, UtsBuildReport* report) {
  UtsBuildReport rep;
  if (!(l_max > 0.0) || !std::isfinite(l_max))
    throw Error("build_uts: L_max must be positive and finite (got " + std::to_string(l_max) + ")");
  if (opt.near_equilateral && !m.triangles.empty()) {
    int n = opt.grid_n;
    if (n <= 0) n = std::max(1, int(std::floor(median_edge(m) / (opt.alpha * l_max))));
    // CGAL's time and memory grow with the coarse mesh: keep it within max(4 x input, 200k)
    // triangles (it is about eq. 19 / (alpha n)^2 x 1.3), else thin inputs (conference: n = 1)
    // would be remeshed at the UTS's own size (killed at 22 GB).
    const double eq19 = surface_area(m) / (std::sqrt(3.0) / 4.0 * l_max * l_max);
    const double cap = std::max(4.0 * double(m.triangles.size()), 200000.0);
    while (n < 256 && 1.3 * eq19 / ((opt.alpha * n) * (opt.alpha * n)) > cap) ++n;
    n = std::min(n, 256);
    rep.grid_n = n;
    rep.coarse_target = opt.alpha * n * l_max;
    CoarseMesh cm;
    RemeshOptions ro;
    ro.target = rep.coarse_target;
    ro.crease_deg = opt.refine.crease_deg;
    ro.iterations = opt.iterations;
    ro.relax_iterations = opt.relax_iterations;
    // The faces whose PN surface strays from the input: the flagging asks the surface the grid
    // will have (corners lifted onto the input's PN surface, flat where it will be flat).
    ro.max_levels = opt.max_levels;
    // Sizing from the input's own edge lengths (where its modeller put dense triangles: a rim, a
    // spout's tip): a coarse face whose target length (L_c / 2^level) exceeds size_factor times
    // the mean edge of the input triangles under its corners goes one level finer.
    const Mesh input = m;
    std::unique_ptr<InputSurface> surface;
    std::vector<double> input_edge(input.triangles.size());
    for (std::size_t t = 0; t < input.triangles.size(); ++t) {
      const auto& T = input.triangles[t];
      input_edge[t] = (glm::length(input.positions[T[1]] - input.positions[T[0]]) +
                       glm::length(input.positions[T[2]] - input.positions[T[1]]) +
                       glm::length(input.positions[T[0]] - input.positions[T[2]])) / 3.0;
    }
    const double size_factor = opt.size_factor;
    if (opt.max_levels > 0) ro.refine_where = [&](const CoarseMesh& c) {
      std::vector<char> flag(c.mesh.triangles.size(), 0);
      for (std::size_t f = 0; f < flag.size(); ++f) {
        double local = HUGE_VAL;
        for (uint32_t v : c.mesh.triangles[f]) local = std::min(local, input_edge[c.foot_triangle[v]]);
        flag[f] = ro.target / double(1 << c.face_level[f]) > size_factor * local;
      }
      return flag;
    };
    std::string why;
    EdgeSegments seg;
    // The coarse mesh (the input triangles flagged in ro.keep_faces kept as they are), its
    // vertices lifted onto the input's smooth surface, and its segments per edge.
    auto coarse = [&] {
      const auto tc = std::chrono::steady_clock::now();
      if (opt.on_stage) opt.on_stage("remesh");
      cm = CoarseMesh{};
      if (!remesh_isotropic(input, ro, cm, why)) return false;
      for (uint8_t l : cm.face_level) {
        rep.refined_coarse_triangles += l > 0;
        rep.levels = std::max(rep.levels, int(l));
      }
      if (!surface) surface.reset(new InputSurface(input, crease_vertices(input, opt.refine.crease_deg), opt.refine.normal_based));
      if (opt.refine.normal_based) lift_to_input_pn(cm, *surface);
      if (!opt.refine.normal_based) std::fill(cm.normals.begin(), cm.normals.end(), glm::dvec3(0.0));
      rep.remesh_seconds += seconds_since(tc);
      // (also for the uniform grid: the kept input triangles take their own n per edge there)
      seg = edge_segments(cm, *surface, l_max, opt);
      if (opt.grid_n <= 0) {
        rep.grid_n = seg.max_n;
        rep.grid_n_mean = seg.mean_n;
      }
      return true;
    };
    auto seg_n = [&seg](uint32_t a, uint32_t b) {
      return seg.n[std::size_t(std::lower_bound(seg.edges.begin(), seg.edges.end(), key(a, b)) - seg.edges.begin())];
    };
    // The uniform grid: n on every edge but those of kept input triangles (their own n_e; a kept
    // triangle is far smaller than a coarse one), and its grid's size before any splitting.
    std::vector<uint64_t> kept_edges;
    auto uniform_setup = [&] {
      kept_edges.clear();
      double count = 0;
      for (std::size_t f = 0; f < cm.mesh.triangles.size(); ++f) {
        const auto& t = cm.mesh.triangles[f];
        if (f < cm.face_kept.size() && cm.face_kept[f]) {
          int nf = 0;
          for (int k = 0; k < 3; ++k) {
            kept_edges.push_back(key(t[k], t[(k + 1) % 3]));
            nf = std::max(nf, seg_n(t[k], t[(k + 1) % 3]));
          }
          count += double(nf) * nf;
        } else {
          count += double(n) * n;
        }
      }
      std::sort(kept_edges.begin(), kept_edges.end());
      return count;
    };
    auto uniform_n = [&](uint32_t a, uint32_t b) {
      return std::binary_search(kept_edges.begin(), kept_edges.end(), key(a, b)) ? seg_n(a, b) : n;
    };
    // The grid, moved onto the input's smooth surface; `far` (when asked) the input vertices it
    // misses; then eq. (1) for every edge (flips, then the local splitting). The grid stage's and
    // the split stage's seconds are added to the report.
    auto make_grid = [&](bool uniform, std::size_t& flipped, std::size_t& split, std::vector<uint32_t>* far) {
      if (opt.on_stage) opt.on_stage("grid");
      const auto t1 = std::chrono::steady_clock::now();
      std::vector<std::size_t> face_tris;
      const double zz = opt.zigzag ? l_max : 0.0;
      Mesh g = uniform ? grid_split_edges(cm, uniform_n, opt.threads, &face_tris, zz, &rep.zigzag_faces)
                       : grid_split_edges(cm, seg_n, opt.threads, &face_tris, zz, &rep.zigzag_faces);
      // The grid's points onto the input's smooth surface (the coarse vertices are there already).
      const std::size_t v0 = cm.mesh.positions.size();
      parallel_for(g.positions.size() - v0, opt.threads, [&](std::size_t b, std::size_t e) {
        for (std::size_t v = v0 + b; v < v0 + e; ++v) g.positions[v] = surface->onto(g.positions[v]);
      });
      if (far) *far = far_input_vertices(input, cm, g, face_tris, opt.far_tol * l_max, opt.threads);
      rep.grid_seconds += seconds_since(t1);
      const auto t2 = std::chrono::steady_clock::now();
      if (opt.on_stage) opt.on_stage("split");
      const std::size_t before = g.triangles.size();
      flipped = flip_long_edges(g, l_max);
      split_long_edges_locally(g, l_max, opt);
      split = g.triangles.size() - before;
      rep.split_seconds += seconds_since(t2);
      return g;
    };
    // The per-edge grid, or the uniform one (--grid-n); per-edge n rounds every edge up to whole
    // segments (ceil(length / L_max)), which costs most where n is small (the xyzrgb dragon,
    // happy buddha: n_e mean about 4), so the uniform n of the coarse target is built too
    // whenever its grid alone has fewer triangles than the per-edge result, and the smaller
    // kept. Only one grid is alive at a time (peak memory): the per-edge result is counted and
    // freed before the uniform one is built, and built again if the uniform one is not smaller.
    // `probe` true: no candidate when the grid misses input vertices (a rebuild follows, and the
    // choice is made there). False when the grid would exceed the triangle limit.
    auto grids = [&](std::vector<uint32_t>* far, bool probe) {
      const double uniform_grid = uniform_setup();
      if ((opt.grid_n > 0 ? uniform_grid : seg.triangles) > double(opt.max_triangles)) return false;
      rep.coarse_triangles = cm.mesh.triangles.size();
      rep.kept_input_triangles = cm.kept_faces;
      m = make_grid(opt.grid_n > 0, rep.flipped_edges, rep.split_triangles, far);
      rep.grid_triangles = m.triangles.size() - rep.split_triangles;
      rep.grid_choice = opt.grid_n > 0 ? "uniform" : "per-edge";
      const bool try_uniform = !probe || !far || far->empty();
      if (try_uniform && opt.grid_n <= 0 && opt.choose_uniform && uniform_grid < double(m.triangles.size())) {
        rep.uniform_n = n;
        const std::size_t per_edge = m.triangles.size(), per_edge_far = far ? far->size() : 0;
        m = Mesh{};
        std::size_t fl = 0, sp = 0;
        std::vector<uint32_t> far_u;
        Mesh u = make_grid(true, fl, sp, far ? &far_u : nullptr);
        rep.uniform_triangles = u.triangles.size();
        // the smaller, unless it misses more of the input
        if (u.triangles.size() < per_edge && (!far || far_u.size() <= per_edge_far)) {
          m = std::move(u);
          if (far) *far = std::move(far_u);
          rep.flipped_edges = fl, rep.split_triangles = sp;
          rep.grid_triangles = m.triangles.size() - sp;
          rep.grid_choice = "uniform";
          rep.grid_n = n, rep.grid_n_mean = 0;
        } else {  // the per-edge grid again (deterministic: the same mesh)
          u = Mesh{};
          far_u = {};
          m = make_grid(false, rep.flipped_edges, rep.split_triangles, far);
        }
      }
      return true;
    };
    bool ok = coarse();
    std::vector<uint32_t> far;
    const bool check = opt.keep_rings > 0 && opt.far_tol > 0;
    // With the check, the first grid is only a probe when it misses input vertices: its uniform
    // candidate is left for the rebuild, and the grid is freed before the rebuild.
    bool built = ok && grids(check ? &far : nullptr, true);
    rep.far_input_vertices = rep.far_input_vertices_after = far.size();
    if (built && !far.empty()) {
      // Thin features the coarse remeshing lost: the input triangles at the far vertices, and
      // keep_rings rings of triangles around them, stay unremeshed, and all is made again.
      std::vector<char> mark(input.positions.size(), 0), keep(input.triangles.size(), 0);
      for (uint32_t v : far) mark[v] = 1;
      for (int r = 0; r < opt.keep_rings; ++r) {
        for (std::size_t t = 0; t < input.triangles.size(); ++t)
          for (uint32_t v : input.triangles[t]) keep[t] = keep[t] || mark[v];
        for (std::size_t t = 0; t < input.triangles.size(); ++t)
          if (keep[t])
            for (uint32_t v : input.triangles[t]) mark[v] = 1;
      }
      ro.keep_faces = std::move(keep);
      rep.refined_coarse_triangles = 0;
      m = Mesh{};
      const UtsBuildReport first_rep = rep;
      ok = coarse();
      std::vector<uint32_t> far2;
      if (ok) built = grids(&far2, false);
      rep.far_input_vertices_after = far2.size();
      if (!ok || !built) {  // CGAL refused the patch: the first coarse mesh again, and its grids
        rep = first_rep;
        ro.keep_faces.clear();
        ok = coarse();
        built = ok && grids(&far2, false);
        rep.far_input_vertices_after = far2.size();
      }
    }
    if (built) {
      rep.method = "remesh+grid";
    } else {
      rep.fallback_reason = ok ? "the grid would exceed the triangle limit" : why;
      rep.grid_n = 0;
    }
  }
  const auto t2 = std::chrono::steady_clock::now();
  if (rep.method != "remesh+grid") {
    if (opt.on_stage) opt.on_stage("refine");
    refine_to_edge_length(m, l_max, opt.max_triangles, opt.refine, opt.trace, opt.neighbours, nullptr,
                          &rep.refined_longest_edge);
    rep.split_seconds = seconds_since(t2);
  }
  if (report) *report = rep;
}

}  // namespace ptp::host
