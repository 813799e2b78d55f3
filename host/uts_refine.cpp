// Stage 2 of the host, UTS construction by edge refinement (host/uts_refine.hpp): the default
// UTS (`--uts-method refine`) and the near-equilateral UTS's fallback and local split.
#include "host/uts_refine.hpp"

#include <cmath>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include <glm/geometric.hpp>

#include "host/parallel.hpp"
#include "models/util/error.hpp"

namespace ptp::host {
using mesh_detail::check_indices;
using mesh_detail::edge_key;
using mesh_detail::len2;
using mesh_detail::mix64;

namespace {

// ------------------------------------------------------------------------------------------
// Open-addressing hash map uint64 -> uint32 (no per-entry allocation).
// ------------------------------------------------------------------------------------------

// The slot of edge key (lo << 32 | hi) keeps neighbouring vertices' edges together: vertices
// lo >> 4 share a randomly placed run of 128 slots (8 per vertex, by the low bits of hi). The
// triangles of a pass come in refinement order and their vertices were numbered in that order, so
// consecutive lookups hit the same few cache lines instead of one random line of a table of
// hundreds of megabytes each (a plain mix64 of the key spent 3/4 of the refinement waiting on them).

class EdgeMap {
 public:
  static constexpr uint64_t kEmpty = ~uint64_t{0};
  void reset(std::size_t expected) {
    std::size_t cap = 16;
    while (cap < 2 * expected + 16) cap <<= 1;
    keys_.assign(cap, kEmpty);
    vals_.resize(cap);
    mask_ = cap - 1;
  }
  // Returns a reference to the value slot for key, inserting `fresh` if absent; sets inserted.
  std::size_t slot(uint64_t key) const {
    const uint64_t lo = key >> 32, hi = key & 0xffffffffu;
    return static_cast<std::size_t>(mix64(lo >> 4) + ((lo & 15) << 3) + (hi & 7)) & mask_;
  }
  uint32_t& find_or_insert(uint64_t key, uint32_t fresh, bool& inserted) {
    std::size_t i = slot(key);
    while (true) {
      if (keys_[i] == key) {
        inserted = false;
        return vals_[i];
      }
      if (keys_[i] == kEmpty) {
        keys_[i] = key;
        vals_[i] = fresh;
        inserted = true;
        return vals_[i];
      }
      i = (i + 1) & mask_;
    }
  }

 private:
  std::vector<uint64_t> keys_;
  std::vector<uint32_t> vals_;
  std::size_t mask_ = 0;
};

}  // namespace

// ==========================================================================================
// Refinement: passes of longest-edge-first bisection patterns.
//
// Every pass marks the edges longer than l_max (a property of the edge, so both neighbours
// agree and the result is conforming) and splits each triangle by its marked edges: first
// through the midpoint of its longest edge (which is marked whenever any edge is), then the
// two halves through the midpoints of the other marked edges (Rivara's 2T/3T/4T-LE patterns).
// Children keep the parent's winding. The longest edge in the mesh shrinks by at least
// sqrt(3)/2 per pass, so the loop terminates after O(log(longest / l_max)) passes.
// ==========================================================================================

// PN-triangle edge curve (Vlachos et al. 2001): the cubic Bezier from a to b whose inner control
// points are the end points' tangent-plane projections; its midpoint and the quadratic normal
// there.
void pn_edge_midpoint(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& na, const glm::dvec3& nb,
                      glm::dvec3& p, glm::dvec3& n) {
  const glm::dvec3 d = b - a;
  const glm::dvec3 b1 = (2.0 * a + b - glm::dot(d, na) * na) / 3.0;
  const glm::dvec3 b2 = (2.0 * b + a + glm::dot(d, nb) * nb) / 3.0;
  p = (a + 3.0 * b1 + 3.0 * b2 + b) / 8.0;
  const double dd = glm::dot(d, d);
  glm::dvec3 h = na + nb - (dd > 0 ? 2.0 * glm::dot(d, na + nb) / dd : 0.0) * d;
  const double hl = glm::length(h);
  h = hl > 0 ? h / hl : glm::dvec3(0.0);
  n = 0.25 * na + 0.25 * nb + 0.5 * h;
  const double nl = glm::length(n);
  n = nl > 0 ? n / nl : glm::dvec3(0.0);
}

namespace {
// Creases: non-manifold edges and edges whose two faces meet at more than crease_deg.
std::unordered_set<uint64_t> crease_edges(const Mesh& m, double crease_deg) {
  std::unordered_map<uint64_t, std::pair<int, glm::dvec3>> faces;  // edge -> (count, first normal)
  std::unordered_set<uint64_t> sharp;
  const double cos_lim = std::cos(crease_deg * M_PI / 180.0);
  faces.reserve(3 * m.triangles.size());
  for (const auto& t : m.triangles) {
    glm::dvec3 fn = glm::cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]);
    const double l = glm::length(fn);
    fn = l > 0 ? fn / l : glm::dvec3(0.0);
    for (int k = 0; k < 3; ++k) {
      const uint64_t e = edge_key(t[k], t[(k + 1) % 3]);
      auto it = faces.find(e);
      if (it == faces.end()) {
        faces.emplace(e, std::make_pair(1, fn));
      } else {
        if (++it->second.first > 2 || glm::dot(it->second.second, fn) < cos_lim) sharp.insert(e);
      }
    }
  }
  return sharp;
}
}  // namespace

std::vector<char> crease_vertices(const Mesh& m, double crease_deg) {
  std::vector<char> on(m.positions.size(), 0);
  for (uint64_t e : crease_edges(m, crease_deg)) on[uint32_t(e >> 32)] = on[uint32_t(e)] = 1;
  return on;
}

void refine_to_edge_length(Mesh& m, double l_max, std::size_t max_triangles, const RefineOptions& opt,
                           RefineTrace* trace) {
  if (trace) {
    *trace = RefineTrace{};
    trace->input_vertices = m.positions.size();
    trace->normal_based = opt.normal_based;
    trace->pass_begin.push_back(0);
  }
  if (!(l_max > 0.0) || !std::isfinite(l_max))
    throw ptp::Error("refine_to_edge_length: l_max must be positive and finite (got " + std::to_string(l_max) + ")");
  check_indices(m, "refine_to_edge_length");
  if (m.triangles.empty()) return;
  if (m.triangles.size() > max_triangles)
    throw ptp::Error("refine_to_edge_length: mesh already has " + std::to_string(m.triangles.size()) +
                     " triangles, more than the limit of " + std::to_string(max_triangles));

  // Early estimate: a triangle with all edges <= l has area <= sqrt(3)/4 l^2.
  const double lower_bound = surface_area(m) / (std::sqrt(3.0) / 4.0 * l_max * l_max);
  if (lower_bound > static_cast<double>(max_triangles))
    throw ptp::Error("refine_to_edge_length: edge length " + std::to_string(l_max) + " needs at least " +
                     std::to_string(static_cast<uint64_t>(lower_bound)) + " triangles, more than the limit of " +
                     std::to_string(max_triangles));

  const double l2 = l_max * l_max;
  std::vector<glm::dvec3> pos = m.positions;
  std::vector<glm::dvec3> nrm;                 // vertex normals (normal_based only)
  std::unordered_set<uint64_t> sharp;          // crease edges (normal_based only)
  // Vertices on a crease have no single trustworthy normal (each side's faces want their own):
  // edges touching them split flat, and so do the vertices those splits create, so the faces
  // beside a crease stay flat instead of bulging.
  std::vector<char> on_crease;
  if (opt.normal_based) {
    nrm = vertex_normals(m);
    sharp = crease_edges(m, opt.crease_deg);
    on_crease.assign(pos.size(), 0);
    for (uint64_t e : sharp) {
      on_crease[uint32_t(e >> 32)] = 1;
      on_crease[uint32_t(e)] = 1;
    }
  }
  // A triangle no pass marks is final: its vertices never move, so no later pass marks it either.
  // Pass p therefore looks only at levels[p], the children of pass p-1's splits (the input for
  // p = 0), in the order the whole mesh would have them; marks[p][i] says which edges of
  // levels[p][i] pass p split (0: final). The refined mesh is the depth-first walk of that forest
  // (children in place of their parent), the same triangles in the same order as rewriting the
  // whole mesh every pass, and the midpoints are made in the same order too.
  std::vector<std::vector<std::array<uint32_t, 3>>> levels;
  std::vector<std::vector<uint8_t>> level_marks;  // per triangle: bit k = edge (v_k, v_{k+1}) is long
  levels.push_back(m.triangles);
  std::size_t settled = 0;  // final triangles of the levels before the current one
  EdgeMap mid;

  while (true) {
    const std::vector<std::array<uint32_t, 3>>& tri = levels.back();
    level_marks.emplace_back(tri.size(), 0);
    std::vector<uint8_t>& marks = level_marks.back();
    // Pass 1: mark long edges, count children exactly (both cores: each slice its own counts).
    const unsigned slices = slice_count(tri.size(), 0);
    std::vector<std::size_t> slice_children(slices, 0), slice_marked(slices, 0);
    parallel_slices(tri.size(), slices, [&](unsigned sl, std::size_t lo, std::size_t hi) {
      std::size_t ch = 0, mi = 0;
      for (std::size_t i = lo; i < hi; ++i) {
        const auto& t = tri[i];
        uint8_t mk = 0;
        for (int k = 0; k < 3; ++k)
          if (len2(pos[t[k]], pos[t[(k + 1) % 3]]) > l2) mk |= static_cast<uint8_t>(1u << k);
        marks[i] = mk;
        const int n = (mk & 1) + ((mk >> 1) & 1) + ((mk >> 2) & 1);
        ch += 1 + static_cast<std::size_t>(n);
        mi += static_cast<std::size_t>(n);
      }
      slice_children[sl] = ch;
      slice_marked[sl] = mi;
    });
    std::size_t children = settled, marked_incidences = 0;
    for (unsigned sl = 0; sl < slices; ++sl) {
      children += slice_children[sl];
      marked_incidences += slice_marked[sl];
    }
    if (marked_incidences == 0) break;
    if (children > max_triangles)
      throw ptp::Error("refine_to_edge_length: refining to edge length " + std::to_string(l_max) +
                       " exceeds the limit of " + std::to_string(max_triangles) + " triangles");
    // Each marked edge adds one vertex; at most marked_incidences of them.
    if (pos.size() + marked_incidences >= static_cast<std::size_t>(UINT32_MAX))
      throw ptp::Error("refine_to_edge_length: too many vertices for 32-bit indices");

    // Pass 2: split.
    mid.reset(marked_incidences);
    pos.reserve(pos.size() + marked_incidences);
    if (opt.normal_based) nrm.reserve(pos.capacity());
    std::size_t unmarked = 0;
    for (uint8_t mk : marks) unmarked += mk == 0;
    std::vector<std::array<uint32_t, 3>> next;
    next.reserve(children - settled - unmarked);
    auto midpoint = [&](uint32_t a, uint32_t b) -> uint32_t {
      bool inserted = false;
      uint32_t& v = mid.find_or_insert(edge_key(a, b), static_cast<uint32_t>(pos.size()), inserted);
      if (inserted) {
        if (trace) trace->parents.push_back({a, b});
        if (!opt.normal_based) {
          pos.push_back(0.5 * (pos[a] + pos[b]));
          if (trace) trace->flat.push_back(1);
        } else {
          const uint64_t e = edge_key(a, b);
          // Both ends of a crease edge are on a crease: only then can (a, b) be one.
          const bool crease = on_crease[a] && on_crease[b] && sharp.count(e) != 0;
          const bool flat = crease || on_crease[a] || on_crease[b] || nrm[a] == glm::dvec3(0.0) ||
                            nrm[b] == glm::dvec3(0.0);
          glm::dvec3 p, n;
          if (flat) {
            p = 0.5 * (pos[a] + pos[b]);
            n = nrm[a] + nrm[b];
            const double l = glm::length(n);
            n = l > 0 ? n / l : glm::dvec3(0.0);
          } else {
            pn_edge_midpoint(pos[a], pos[b], nrm[a], nrm[b], p, n);
          }
          if (crease) {  // both halves of a crease stay creases
            sharp.erase(e);
            sharp.insert(edge_key(a, v));
            sharp.insert(edge_key(v, b));
          }
          pos.push_back(p);
          nrm.push_back(n);
          on_crease.push_back(flat ? 1 : 0);
          if (trace) trace->flat.push_back(flat ? 1 : 0);
        }
      }
      return v;
    };
    for (std::size_t i = 0; i < tri.size(); ++i) {
      const uint8_t mk = marks[i];
      const auto& t = tri[i];
      if (!mk) continue;
      // Rotate so that edge 0 = (a,b) is the longest (it is marked); winding unchanged.
      double e[3];
      for (int k = 0; k < 3; ++k) e[k] = len2(pos[t[k]], pos[t[(k + 1) % 3]]);
      int r = 0;
      if (e[1] > e[r]) r = 1;
      if (e[2] > e[r]) r = 2;
      const uint32_t a = t[r], b = t[(r + 1) % 3], c = t[(r + 2) % 3];
      const bool mark_bc = (mk >> ((r + 1) % 3)) & 1, mark_ca = (mk >> ((r + 2) % 3)) & 1;
      const uint32_t mab = midpoint(a, b);
      // Half (a, mab, c): edge (c, a) may be marked.
      if (mark_ca) {
        const uint32_t mca = midpoint(c, a);
        next.push_back({c, mca, mab});
        next.push_back({mca, a, mab});
      } else {
        next.push_back({a, mab, c});
      }
      // Half (mab, b, c): edge (b, c) may be marked.
      if (mark_bc) {
        const uint32_t mbc = midpoint(b, c);
        next.push_back({b, mbc, mab});
        next.push_back({mbc, c, mab});
      } else {
        next.push_back({mab, b, c});
      }
    }
    settled += unmarked;
    levels.push_back(std::move(next));
    if (trace) trace->pass_begin.push_back(trace->parents.size());
  }
  // The forest, depth first: a marked triangle of level p is replaced by its children, the next
  // 1 + (marked edges) triangles of level p + 1.
  std::vector<std::array<uint32_t, 3>> out;
  out.reserve(settled + levels.back().size());
  std::vector<std::size_t> cursor(levels.size(), 0);
  struct Walk {
    const std::vector<std::vector<std::array<uint32_t, 3>>>& levels;
    const std::vector<std::vector<uint8_t>>& marks;
    std::vector<std::size_t>& cursor;
    std::vector<std::array<uint32_t, 3>>& out;
    void emit(std::size_t p, std::size_t i) {
      const uint8_t mk = marks[p][i];
      if (!mk) {
        out.push_back(levels[p][i]);
        return;
      }
      const int n = 1 + (mk & 1) + ((mk >> 1) & 1) + ((mk >> 2) & 1);
      for (int c = 0; c < n; ++c) emit(p + 1, cursor[p + 1]++);
    }
  } walk{levels, level_marks, cursor, out};
  for (std::size_t i = 0; i < levels[0].size(); ++i) walk.emit(0, i);
  levels.clear();
  level_marks.clear();
  m.positions.swap(pos);
  m.triangles.swap(out);
}

}  // namespace ptp::host
