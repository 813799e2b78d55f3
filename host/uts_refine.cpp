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
  // The value for key, or nullptr.
  const uint32_t* find(uint64_t key) const {
    for (std::size_t i = slot(key);; i = (i + 1) & mask_) {
      if (keys_[i] == key) return &vals_[i];
      if (keys_[i] == kEmpty) return nullptr;
    }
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
  // levels[p][i] pass p split (0: final; bits 3-4: the rotation the split used). The refined mesh is the depth-first walk of that forest
  // (children in place of their parent), the same triangles in the same order as rewriting the
  // whole mesh every pass, and the midpoints are made in the same order too.
  std::vector<std::vector<std::array<uint32_t, 3>>> levels;
  std::vector<std::vector<uint8_t>> level_marks;  // per triangle: bit k = edge (v_k, v_{k+1}) is long
  levels.push_back(m.triangles);
  std::size_t settled = 0;  // final triangles of the levels before the current one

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

    // Pass 2: split, on the mark pass's slices (both cores), numbering the new vertices as one walk
    // over the whole level would: in the order their edges are first met, each made from the
    // triangle that meets it first (the PN curve's rounding depends on the edge's direction).
    // A: each slice a table of the edges it splits, in the order it meets them.
    struct SliceSplit {
      EdgeMap map;
      std::vector<uint32_t> inc;                    // per marked edge incidence met: its edge
      std::vector<std::array<uint32_t, 2>> edges;   // per edge: (a, b) as first met
      std::vector<uint32_t> gid, owned;             // per edge: its vertex; edges no earlier slice has
      std::vector<std::array<uint32_t, 3>> creases; // (a, b, vertex) of crease edges split
      std::size_t unmarked = 0, out_begin = 0;
    };
    std::vector<SliceSplit> sp(slices);
    // touched[s][v]: slice s splits an edge at v (an edge two slices share has both ends in both)
    std::vector<std::vector<uint8_t>> touched(slices - 1, std::vector<uint8_t>(pos.size(), 0));
    parallel_slices(tri.size(), slices, [&](unsigned sl, std::size_t lo, std::size_t hi) {
      SliceSplit& S = sp[sl];
      S.map.reset(slice_marked[sl]);
      S.inc.reserve(slice_marked[sl]);
      uint8_t* tch = sl + 1 < slices ? touched[sl].data() : nullptr;
      auto meet = [&](uint32_t a, uint32_t b) {
        bool inserted = false;
        const uint32_t id = S.map.find_or_insert(edge_key(a, b), static_cast<uint32_t>(S.edges.size()), inserted);
        if (inserted) {
          S.edges.push_back({a, b});
          if (tch) tch[a] = tch[b] = 1;
        }
        S.inc.push_back(id);
      };
      for (std::size_t i = lo; i < hi; ++i) {
        const uint8_t mk = marks[i];
        if (!mk) {
          ++S.unmarked;
          continue;
        }
        const auto& t = tri[i];
        // Rotate so that edge 0 = (a,b) is the longest (it is marked); winding unchanged. The
        // rotation is kept in bits 3-4 of the mark for the writing below.
        double e[3];
        for (int k = 0; k < 3; ++k) e[k] = len2(pos[t[k]], pos[t[(k + 1) % 3]]);
        int r = 0;
        if (e[1] > e[r]) r = 1;
        if (e[2] > e[r]) r = 2;
        marks[i] = static_cast<uint8_t>(mk | (r << 3));
        const uint32_t a = t[r], b = t[(r + 1) % 3], c = t[(r + 2) % 3];
        meet(a, b);
        if ((mk >> ((r + 2) % 3)) & 1) meet(c, a);
        if ((mk >> ((r + 1) % 3)) & 1) meet(b, c);
      }
    });
    // B: the numbering (one walk's order: slice by slice, an edge an earlier slice met is its).
    uint32_t next_id = static_cast<uint32_t>(pos.size());
    std::size_t unmarked = 0;
    for (unsigned sl = 0; sl < slices; ++sl) {
      SliceSplit& S = sp[sl];
      S.gid.resize(S.edges.size());
      for (std::size_t j = 0; j < S.edges.size(); ++j) {
        const uint32_t a = S.edges[j][0], b = S.edges[j][1];
        uint32_t g = UINT32_MAX;
        for (unsigned s2 = 0; s2 < sl && g == UINT32_MAX; ++s2)
          if (touched[s2][a] && touched[s2][b]) {
            const uint32_t* f = sp[s2].map.find(edge_key(a, b));
            if (f) g = sp[s2].gid[*f];
          }
        if (g == UINT32_MAX) {
          g = next_id++;
          S.owned.push_back(static_cast<uint32_t>(j));
        }
        S.gid[j] = g;
      }
      unmarked += S.unmarked;
    }
    touched.clear();
    {
      std::size_t o = 0;
      for (unsigned sl = 0; sl < slices; ++sl) {
        sp[sl].out_begin = o;
        o += slice_children[sl] - sp[sl].unmarked;
      }
    }
    // C: the new vertices (both cores; each slice those it owns).
    const std::size_t m_in = trace ? trace->input_vertices : 0;
    pos.resize(next_id);
    if (opt.normal_based) {
      nrm.resize(next_id);
      on_crease.resize(next_id);
    }
    if (trace) {
      trace->parents.resize(next_id - m_in);
      trace->flat.resize(next_id - m_in);
    }
    parallel_slices(slices, slices, [&](unsigned sl, std::size_t, std::size_t) {
      SliceSplit& S = sp[sl];
      for (uint32_t j : S.owned) {
        const uint32_t a = S.edges[j][0], b = S.edges[j][1], v = S.gid[j];
        if (trace) trace->parents[v - m_in] = {a, b};
        if (!opt.normal_based) {
          pos[v] = 0.5 * (pos[a] + pos[b]);
          if (trace) trace->flat[v - m_in] = 1;
          continue;
        }
        // Both ends of a crease edge are on a crease: only then can (a, b) be one.
        const bool crease = on_crease[a] && on_crease[b] && sharp.count(edge_key(a, b)) != 0;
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
        if (crease) S.creases.push_back({a, b, v});
        pos[v] = p;
        nrm[v] = n;
        on_crease[v] = flat ? 1 : 0;
        if (trace) trace->flat[v - m_in] = flat ? 1 : 0;
      }
    });
    for (const SliceSplit& S : sp)  // both halves of a crease stay creases
      for (const auto& c : S.creases) {
        sharp.erase(edge_key(c[0], c[1]));
        sharp.insert(edge_key(c[0], c[2]));
        sharp.insert(edge_key(c[2], c[1]));
      }
    // D: the children, each slice at its place in the level (both cores).
    std::vector<std::array<uint32_t, 3>> next(children - settled - unmarked);
    parallel_slices(tri.size(), slices, [&](unsigned sl, std::size_t lo, std::size_t hi) {
      const SliceSplit& S = sp[sl];
      std::size_t o = S.out_begin, q = 0;
      for (std::size_t i = lo; i < hi; ++i) {
        const uint8_t mk = marks[i];
        if (!mk) continue;
        const auto& t = tri[i];
        const int r = mk >> 3;
        const uint32_t a = t[r], b = t[(r + 1) % 3], c = t[(r + 2) % 3];
        const bool mark_bc = (mk >> ((r + 1) % 3)) & 1, mark_ca = (mk >> ((r + 2) % 3)) & 1;
        const uint32_t mab = S.gid[S.inc[q++]];
        // Half (a, mab, c): edge (c, a) may be marked.
        if (mark_ca) {
          const uint32_t mca = S.gid[S.inc[q++]];
          next[o++] = {c, mca, mab};
          next[o++] = {mca, a, mab};
        } else {
          next[o++] = {a, mab, c};
        }
        // Half (mab, b, c): edge (b, c) may be marked.
        if (mark_bc) {
          const uint32_t mbc = S.gid[S.inc[q++]];
          next[o++] = {b, mbc, mab};
          next[o++] = {mbc, c, mab};
        } else {
          next[o++] = {mab, b, c};
        }
      }
    });
    sp.clear();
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
