// Stage 2 of the host, UTS construction by edge refinement (host/uts_refine.hpp): the default
// UTS (`--uts-method refine`) and the near-equilateral UTS's fallback and local split.
#include "host/uts_refine.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <unordered_map>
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
  void release() {
    std::vector<uint64_t>().swap(keys_);
    std::vector<uint32_t>().swap(vals_);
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
glm::dvec3 pn_edge_point(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& na, const glm::dvec3& nb) {
  const glm::dvec3 d = b - a;
  const glm::dvec3 b1 = (2.0 * a + b - glm::dot(d, na) * na) / 3.0;
  const glm::dvec3 b2 = (2.0 * b + a + glm::dot(d, nb) * nb) / 3.0;
  return (a + 3.0 * b1 + 3.0 * b2 + b) / 8.0;
}

void pn_edge_midpoint(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& na, const glm::dvec3& nb,
                      glm::dvec3& p, glm::dvec3& n) {
  const glm::dvec3 d = b - a;
  p = pn_edge_point(a, b, na, nb);
  const double dd = glm::dot(d, d);
  glm::dvec3 h = na + nb - (dd > 0 ? 2.0 * glm::dot(d, na + nb) / dd : 0.0) * d;
  const double hl = glm::length(h);
  h = hl > 0 ? h / hl : glm::dvec3(0.0);
  n = 0.25 * na + 0.25 * nb + 0.5 * h;
  const double nl = glm::length(n);
  n = nl > 0 ? n / nl : glm::dvec3(0.0);
}

// Creases: an edge of three or more faces, or of two whose unit normals (the first two in
// triangle order) meet at more than crease_deg; its two ends are crease vertices. The (edge,
// triangle) incidences are bucketed by the edge's lower vertex, in triangle order (a counting
// pass, no sort of all 3 n pairs: that sort was 3.7 % of a moving bunny frame's instructions, its
// local split), and each bucket (a few incidences: the vertex's edges to higher vertices) is put
// in (upper vertex, triangle) order by insertion: the runs of one edge, and their order, are the
// ones a sort of every (edge, triangle) pair gives.
std::vector<char> crease_vertices(const Mesh& m, double crease_deg) {
  const double cos_lim = std::cos(crease_deg * M_PI / 180.0);
  const std::size_t nt = m.triangles.size(), nv = m.positions.size();
  std::vector<char> on(nv, 0);
  std::vector<uint32_t> begin(nv + 1, 0);
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) ++begin[std::size_t(std::min(t[k], t[(k + 1) % 3])) + 1];
  for (std::size_t v = 0; v < nv; ++v) begin[v + 1] += begin[v];
  std::vector<std::array<uint32_t, 2>> inc(begin[nv]);  // (upper vertex, triangle)
  {
    std::vector<uint32_t> fill(begin.begin(), begin.end() - 1);
    for (std::size_t i = 0; i < nt; ++i) {
      const auto& t = m.triangles[i];
      for (int k = 0; k < 3; ++k) {
        const uint32_t a = t[k], b = t[(k + 1) % 3];
        inc[fill[std::min(a, b)]++] = {std::max(a, b), uint32_t(i)};
      }
    }
  }
  auto unit_normal = [&](uint32_t i) {
    const auto& t = m.triangles[i];
    const glm::dvec3 f = glm::cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]);
    const double l = glm::length(f);
    return l > 0 ? f / l : glm::dvec3(0.0);
  };
  for (std::size_t v = 0; v < nv; ++v) {
    std::array<uint32_t, 2>* const e0 = inc.data() + begin[v];
    std::array<uint32_t, 2>* const e1 = inc.data() + begin[v + 1];
    for (std::array<uint32_t, 2>* p = e0 + 1; p < e1; ++p)  // stable by upper vertex: triangles stay in order
      for (std::array<uint32_t, 2>* q = p; q > e0 && (*q)[0] < (*(q - 1))[0]; --q) std::swap(*q, *(q - 1));
    for (std::array<uint32_t, 2>*a = e0, *b; a < e1; a = b) {
      for (b = a + 1; b < e1 && (*b)[0] == (*a)[0];) ++b;
      if (b - a > 2 || (b - a == 2 && glm::dot(unit_normal((*a)[1]), unit_normal((*(a + 1))[1])) < cos_lim))
        on[v] = on[(*a)[0]] = 1;
    }
  }
  return on;
}

namespace {
// ------------------------------------------------------------------------------------------
// The refined mesh's adjacency, carried through the forest (refine_to_edge_length's
// `neighbours`), so the encoder needs no rebuild of it over the whole UTS (triangle_neighbours on
// 10^7 triangles: every vertex's fan, a cache miss per triangle). A reference names a triangle of
// the forest (its node: the levels numbered one after another) and the slot of the shared edge in
// it: node << 2 | slot.
// ------------------------------------------------------------------------------------------
constexpr uint32_t kNoRef = UINT32_MAX;
constexpr uint32_t kMaxNodes = 1u << 30;

// The child of a triangle split with mark mk (bits 0-2: its long edges, bits 3-4: the rotation r
// of the split, as refine_to_edge_length writes them) that holds its edge k (t[k] -> t[k+1]):
// for a split edge half h (0: the half from t[k], 1: the half to t[k+1]), else the whole edge;
// off is the child's place among the parent's children, slot the edge's slot in it.
inline void child_on_edge(uint8_t mk, int k, int h, uint32_t& off, uint32_t& slot) {
  const int r = mk >> 3;
  const bool mark_bc = (mk >> ((r + 1) % 3)) & 1, mark_ca = (mk >> ((r + 2) % 3)) & 1;
  const uint32_t na = mark_ca ? 2 : 1;  // children of the half (a, mab, c)
  switch ((k - r + 3) % 3) {
    case 0:  // (a, b): always split
      if (h == 0) { off = mark_ca ? 1 : 0; slot = mark_ca ? 1 : 0; }
      else { off = na; slot = mark_bc ? 2 : 0; }
      return;
    case 1:  // (b, c)
      if (!mark_bc) { off = na; slot = 1; }
      else { off = na + uint32_t(h); slot = 0; }
      return;
    default:  // (c, a)
      if (!mark_ca) { off = 0; slot = 2; }
      else { off = uint32_t(h); slot = 0; }
      return;
  }
}
// child_on_edge for every mark (5 bits) and edge half (2 k + h), as off << 2 | slot: one load in
// the split's inner loop.
struct ChildEdgeTable {
  uint8_t v[32][6] = {};
  ChildEdgeTable() {
    for (int mk = 0; mk < 32; ++mk)
      for (int k = 0; k < 3; ++k)
        for (int h = 0; h < 2; ++h) {
          uint32_t off = 0, slot = 0;
          if ((mk >> 3) < 3) child_on_edge(uint8_t(mk), k, h, off, slot);
          v[mk][2 * k + h] = uint8_t(off << 2 | slot);
        }
  }
};

// Whether the adjacency can be carried through the refinement and equal triangle_neighbours of
// the result: no input triangle repeats a vertex, and no two have the same three vertices (two
// such triangles would both get the same inner edges when split, which triangle_neighbours sees
// as non-manifold). Everything else (boundaries, non-manifold or inconsistently wound edges)
// keeps its kind in the halves of a split edge.
bool adjacency_carries(const Triangles& T) {
  std::vector<std::array<uint32_t, 3>> s(T.size());
  for (std::size_t i = 0; i < T.size(); ++i) {
    std::array<uint32_t, 3> t = T[i];
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) return false;
    std::sort(t.begin(), t.end());
    s[i] = t;
  }
  std::sort(s.begin(), s.end());
  return std::adjacent_find(s.begin(), s.end()) == s.end();
}
}  // namespace

void refine_to_edge_length(Mesh& m, double l_max, std::size_t max_triangles, const RefineOptions& opt,
                           RefineTrace* trace, Adjacency* neighbours, std::vector<uint32_t>* root_end,
                           double* longest) {
  if (trace) {
    *trace = RefineTrace{};
    trace->input_vertices = m.positions.size();
    trace->normal_based = opt.normal_based;
    trace->pass_begin.push_back(0);
  }
  if (!(l_max > 0.0) || !std::isfinite(l_max))
    throw ptp::Error("refine_to_edge_length: l_max must be positive and finite (got " + std::to_string(l_max) + ")");
  check_indices(m, "refine_to_edge_length");
  if (neighbours) neighbours->clear();
  if (root_end) root_end->assign(m.triangles.size(), 0);
  if (longest) *longest = 0.0;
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
  Positions pos = m.positions;
  UninitVector<glm::dvec3> nrm;                // vertex normals (normal_based only)
  // Vertices on a crease have no single trustworthy normal (each side's faces want their own):
  // edges touching them split flat, and so do the vertices those splits create, so the faces
  // beside a crease stay flat instead of bulging. (A crease edge has both ends on a crease, so
  // it splits flat too: the crease edges themselves are needed only here. Until this round a
  // set of them was kept through the passes and looked up per split, with no effect.)
  UninitVector<char> on_crease;
  if (opt.normal_based) {
    const std::vector<glm::dvec3> n0 = vertex_normals(m);
    const std::vector<char> c0 = crease_vertices(m, opt.crease_deg);
    nrm.assign(n0.begin(), n0.end());
    on_crease.assign(c0.begin(), c0.end());
  }
  {  // Room for the vertices the passes add, reserved once (pages never touched cost nothing):
     // grown pass by pass, every earlier vertex was copied again into freshly mapped memory. A
     // closed mesh has about half as many vertices as triangles, and the refinement makes 3-5x
     // the area bound's triangles (stream.md).
    const std::size_t room = pos.size() + std::size_t(std::min(3.0 * lower_bound, double(max_triangles)));
    pos.reserve(room);
    if (opt.normal_based) {
      nrm.reserve(room);
      on_crease.reserve(room);
    }
    if (trace) {
      trace->parents.reserve(room - pos.size());
      trace->flat.reserve(room - pos.size());
    }
  }
  // A triangle no pass marks is final: its vertices never move, so no later pass marks it either.
  // Pass p therefore looks only at levels[p], the children of pass p-1's splits (the input for
  // p = 0), in the order the whole mesh would have them; marks[p][i] says which edges of
  // levels[p][i] pass p split (0: final; bits 3-4: the rotation the split used). The refined mesh is the depth-first walk of that forest
  // (children in place of their parent), the same triangles in the same order as rewriting the
  // whole mesh every pass, and the midpoints are made in the same order too.
  // (The per-level buffers below are written in full by the loops that fill them, on both cores:
  // UninitVector, no zeros written first on one core.)
  std::vector<UninitVector<std::array<uint32_t, 3>>> levels;
  std::vector<UninitVector<uint8_t>> level_marks;  // per triangle: bit k = edge (v_k, v_{k+1}) is long
  levels.emplace_back(m.triangles.begin(), m.triangles.end());
  std::size_t settled = 0;  // final triangles of the levels before the current one
  double final_len2 = 0.0;  // the longest squared edge of a triangle a pass left unsplit (final)
  // The adjacency through the forest (`neighbours`): level_nbr[q][3i + k] refers to the triangle
  // across edge k of levels[q][i] (kNoRef: none, as triangle_neighbours says) — for a triangle
  // not yet split, the current one, since a split writes its children into the references of its
  // final neighbours. Nodes: level q's triangle i is level_base[q] + i.
  bool track = neighbours && m.triangles.size() < kMaxNodes && adjacency_carries(m.triangles);
  std::vector<UninitVector<uint32_t>> level_nbr;
  std::vector<uint32_t> level_base{0};
  if (track) {
    const std::vector<uint32_t> n0 = triangle_neighbours(m);
    const auto& T = m.triangles;
    level_nbr.emplace_back(n0.size(), kNoRef);
    UninitVector<uint32_t>& L = level_nbr.back();
    for (std::size_t t = 0; t < T.size(); ++t)
      for (int k = 0; k < 3; ++k) {
        const uint32_t u = n0[3 * t + k];
        if (u == UINT32_MAX) continue;
        for (uint32_t ku = 0; ku < 3; ++ku)
          if (T[u][ku] == T[t][(k + 1) % 3] && T[u][(ku + 1) % 3] == T[t][k]) L[3 * t + std::size_t(k)] = u << 2 | ku;
      }
  }
  auto level_of = [&](uint32_t node) {  // (most references name one of the last levels)
    std::size_t q = level_base.size() - 1;
    while (node < level_base[q]) --q;
    return q;
  };
  static const ChildEdgeTable child_edge;
  // The passes' scratch (each pass's midpoints by edge and the split triangles' child starts), kept
  // across the passes: one buffer grown to the largest level, its pages mapped once, instead of
  // fresh memory every pass.
  UninitVector<uint32_t> mid, child_begin;
  auto scratch = [](UninitVector<uint32_t>& v, std::size_t n) {
    if (n > v.capacity()) UninitVector<uint32_t>().swap(v);  // (no copy of the old contents)
    v.resize(n);
  };

  while (true) {
    const UninitVector<std::array<uint32_t, 3>>& tri = levels.back();
    level_marks.emplace_back(tri.size());  // (pass 1 writes every mark)
    UninitVector<uint8_t>& marks = level_marks.back();
    // Pass 1: mark long edges, count children exactly (both cores: each slice its own counts).
    const unsigned slices = slice_count(tri.size(), 0);
    const std::size_t p = levels.size() - 1;
    const uint32_t base_p = level_base.back();
    const uint32_t* nbr_p = track ? level_nbr[p].data() : nullptr;
    // A marked edge with a neighbour reference (`track`) is split by the first of its two
    // triangles in the level; only the others (boundaries, non-manifold or inconsistently wound
    // edges, everything without `track`) go through the slices' edge tables (slice_hashed).
    std::vector<std::size_t> slice_children(slices, 0), slice_marked(slices, 0), slice_hashed(slices, 0);
    std::vector<double> slice_final_len2(slices, 0.0);
    parallel_slices(tri.size(), slices, [&](unsigned sl, std::size_t lo, std::size_t hi) {
      std::size_t ch = 0, mi = 0, hs = 0;
      double fl = 0.0;
      for (std::size_t i = lo; i < hi; ++i) {
        const auto& t = tri[i];
        uint8_t mk = 0;
        double e[3];
        for (int k = 0; k < 3; ++k) {
          e[k] = len2(pos[t[k]], pos[t[(k + 1) % 3]]);
          if (e[k] > l2) {
            mk |= static_cast<uint8_t>(1u << k);
            hs += !nbr_p || nbr_p[3 * i + std::size_t(k)] == kNoRef;
          }
        }
        if (!mk) fl = std::max(fl, std::max(e[0], std::max(e[1], e[2])));
        marks[i] = mk;
        const int n = (mk & 1) + ((mk >> 1) & 1) + ((mk >> 2) & 1);
        ch += 1 + static_cast<std::size_t>(n);
        mi += static_cast<std::size_t>(n);
      }
      slice_children[sl] = ch;
      slice_marked[sl] = mi;
      slice_hashed[sl] = hs;
      slice_final_len2[sl] = fl;
    });
    for (double fl : slice_final_len2) final_len2 = std::max(final_len2, fl);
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
    // triangle that meets it first (the PN curve's rounding depends on the edge's direction). A
    // triangle meets its marked edges in the order (a, b), (c, a), (b, c) of its split's rotation.
    // mid[3i + k]: the vertex that splits edge k of tri[i] (once numbered).
    // An edge with a neighbour reference is first met by the first of its two triangles: that one
    // numbers it and the other reads its number; no table. The rest (slice_hashed) go through
    // the slices' edge tables, an edge an earlier slice met being that slice's.
    struct SliceSplit {
      EdgeMap map;
      std::vector<uint32_t> inc;                    // per table incidence met: its edge
      std::vector<std::array<uint32_t, 2>> edges;   // per table edge: (a, b) as first met
      std::vector<uint32_t> gid;                    // per table edge: its vertex
      std::vector<std::array<uint32_t, 2>> from;    // per table edge: (slice, edge) of an earlier slice, or none
      std::size_t unmarked = 0, out_begin = 0, fresh = 0, first = 0;
    };
    std::vector<SliceSplit> sp(slices);
    scratch(mid, 3 * tri.size());  // (read only where written: the marked edges)
    // touched[s][v]: slice s tables an edge at v (an edge two slices share has both ends in both)
    std::vector<std::vector<uint8_t>> touched;
    for (unsigned sl = 0; sl + 1 < slices; ++sl)
      if (slice_hashed[sl]) touched.resize(slices - 1);
    for (auto& tv : touched) tv.assign(pos.size(), 0);
    // The edge k of tri[i] an edge reference names; whether tri[i] meets it first.
    auto first_of_two = [&](std::size_t i, uint32_t R) { return std::size_t(R >> 2) - base_p > i; };
    // f(i, k, a, b) for the marked edges k = (a, b) of tri[i] in the order its split meets them
    // (marks[i] with its rotation): (a, b), (c, a), (b, c).
    auto each_split_edge = [&](std::size_t i, auto&& f) {
      const auto& t = tri[i];
      const uint8_t mk = marks[i];
      const int r = mk >> 3, r1 = (r + 1) % 3, r2 = (r + 2) % 3;
      f(i, r, t[r], t[r1]);
      if ((mk >> r2) & 1) f(i, r2, t[r2], t[r]);
      if ((mk >> r1) & 1) f(i, r1, t[r1], t[r2]);
    };
    // A: each slice's rotations, its table of the edges without a reference in the order it
    // meets them, and how many of its edges are new.
    parallel_slices(tri.size(), slices, [&](unsigned sl, std::size_t lo, std::size_t hi) {
      SliceSplit& S = sp[sl];
      if (slice_hashed[sl]) {
        S.map.reset(slice_hashed[sl]);
        S.inc.reserve(slice_hashed[sl]);
      }
      uint8_t* tch = sl < touched.size() ? touched[sl].data() : nullptr;
      std::size_t fresh = 0;
      auto meet = [&](std::size_t i, int k, uint32_t a, uint32_t b) {
        if (nbr_p && nbr_p[3 * i + std::size_t(k)] != kNoRef) {
          fresh += first_of_two(i, nbr_p[3 * i + std::size_t(k)]);
          return;
        }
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
        each_split_edge(i, meet);
      }
      S.fresh = fresh;
    });
    // B: which table edges an earlier slice has (one walk's order: slice by slice), and where each
    // slice's new vertices start.
    uint32_t next_id = static_cast<uint32_t>(pos.size());
    const uint32_t first_new = next_id;
    std::size_t unmarked = 0;
    for (unsigned sl = 0; sl < slices; ++sl) {
      SliceSplit& S = sp[sl];
      S.from.assign(S.edges.size(), {UINT32_MAX, 0});
      S.gid.assign(S.edges.size(), UINT32_MAX);
      for (std::size_t j = 0; j < S.edges.size(); ++j) {
        const uint32_t a = S.edges[j][0], b = S.edges[j][1];
        for (unsigned s2 = 0; s2 < sl && s2 < touched.size(); ++s2)
          if (touched[s2][a] && touched[s2][b]) {
            const uint32_t* f = sp[s2].map.find(edge_key(a, b));
            if (f) {
              S.from[j] = {s2, *f};
              break;
            }
          }
        if (S.from[j][0] == UINT32_MAX) ++S.fresh;
      }
      S.first = next_id;
      next_id = static_cast<uint32_t>(next_id + S.fresh);
      unmarked += S.unmarked;
    }
    touched.clear();
    for (SliceSplit& S : sp) S.map.release();  // the numbering was its last use: memory for the children
    {
      std::size_t o = 0;
      for (unsigned sl = 0; sl < slices; ++sl) {
        sp[sl].out_begin = o;
        o += slice_children[sl] - sp[sl].unmarked;
      }
    }
    // The numbering (both cores): each slice walks its triangles again and numbers the edges it
    // meets first, in meeting order; parent[v - first_new] is the edge (a, b) of vertex v as met.
    UninitVector<std::array<uint32_t, 2>> parent(next_id - first_new);
    parallel_slices(tri.size(), slices, [&](unsigned sl, std::size_t lo, std::size_t hi) {
      SliceSplit& S = sp[sl];
      uint32_t v = S.first;
      std::size_t q = 0, seen = 0;  // table incidences, table edges met so far
      auto meet = [&](std::size_t i, int k, uint32_t a, uint32_t b) {
        if (nbr_p && nbr_p[3 * i + std::size_t(k)] != kNoRef) {
          if (first_of_two(i, nbr_p[3 * i + std::size_t(k)])) {
            parent[v - first_new] = {a, b};
            mid[3 * i + std::size_t(k)] = v++;
          }
          return;
        }
        const uint32_t j = S.inc[q++];
        if (j == seen) {  // its first meeting in this slice
          ++seen;
          if (S.from[j][0] == UINT32_MAX) {
            parent[v - first_new] = {a, b};
            S.gid[j] = v++;
          }
        }
      };
      for (std::size_t i = lo; i < hi; ++i)
        if (marks[i]) each_split_edge(i, meet);
    });
    // Then every incidence its vertex: the second of two triangles reads the first's, a table
    // edge of an earlier slice reads that slice's.
    parallel_slices(tri.size(), slices, [&](unsigned sl, std::size_t lo, std::size_t hi) {
      SliceSplit& S = sp[sl];
      std::size_t q = 0;
      auto meet = [&](std::size_t i, int k, uint32_t, uint32_t) {
        const std::size_t ik = 3 * i + std::size_t(k);
        if (nbr_p && nbr_p[ik] != kNoRef) {
          const uint32_t R = nbr_p[ik];
          if (!first_of_two(i, R)) mid[ik] = mid[3 * (std::size_t(R >> 2) - base_p) + (R & 3)];
          return;
        }
        const uint32_t j = S.inc[q++];
        mid[ik] = S.from[j][0] == UINT32_MAX ? S.gid[j] : sp[S.from[j][0]].gid[S.from[j][1]];
      };
      for (std::size_t i = lo; i < hi; ++i)
        if (marks[i]) each_split_edge(i, meet);
    });
    for (SliceSplit& S : sp) {
      std::vector<uint32_t>().swap(S.inc);
      std::vector<std::array<uint32_t, 2>>().swap(S.from);
    }
    // C: the new vertices (both cores).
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
    parallel_slices(parent.size(), slices, [&](unsigned, std::size_t lo, std::size_t hi) {
      for (std::size_t w = lo; w < hi; ++w) {
        const uint32_t a = parent[w][0], b = parent[w][1], v = first_new + uint32_t(w);
        if (trace) trace->parents[v - m_in] = {a, b};
        if (!opt.normal_based) {
          pos[v] = 0.5 * (pos[a] + pos[b]);
          if (trace) trace->flat[v - m_in] = 1;
          continue;
        }
        const bool flat = on_crease[a] || on_crease[b] || nrm[a] == glm::dvec3(0.0) || nrm[b] == glm::dvec3(0.0);
        glm::dvec3 pv, n;
        if (flat) {
          pv = 0.5 * (pos[a] + pos[b]);
          n = nrm[a] + nrm[b];
          const double l = glm::length(n);
          n = l > 0 ? n / l : glm::dvec3(0.0);
        } else {
          pn_edge_midpoint(pos[a], pos[b], nrm[a], nrm[b], pv, n);
        }
        pos[v] = pv;
        nrm[v] = n;
        on_crease[v] = flat ? 1 : 0;
        if (trace) trace->flat[v - m_in] = flat ? 1 : 0;
      }
    });
    UninitVector<std::array<uint32_t, 2>>().swap(parent);
    // D: the children, each slice at its place in the level (both cores).
    UninitVector<std::array<uint32_t, 3>> next(children - settled - unmarked);
    if (track && std::size_t(base_p) + tri.size() + next.size() >= kMaxNodes) {
      track = false;  // too many nodes for a reference: the caller builds the adjacency
      level_nbr.clear();
    }
    const uint32_t base_n = base_p + uint32_t(tri.size());
    UninitVector<uint32_t> nbr_next;
    if (track) {  // where each split triangle's children start in the next level
      scratch(child_begin, tri.size());
      nbr_next.resize(3 * next.size());  // (link writes every child's three references)
      parallel_slices(tri.size(), slices, [&](unsigned sl, std::size_t lo, std::size_t hi) {
        uint32_t o = uint32_t(sp[sl].out_begin);
        for (std::size_t i = lo; i < hi; ++i) {
          child_begin[i] = o;
          const uint8_t mk = marks[i] & 7;
          if (mk) o += 1 + uint32_t((mk & 1) + ((mk >> 1) & 1) + ((mk >> 2) & 1));
        }
      });
    }
    // The references of triangle i's children (at o0 in the next level): among themselves, and
    // across the parent's edges to the children of a split neighbour or to a final one (whose
    // reference then names the child). Each reference written is one edge's: no two slices write
    // the same one, and only references of final triangles are written.
    auto link = [&](std::size_t i, std::size_t o0) {
      const uint8_t mk = marks[i];
      const int r = mk >> 3;
      const bool mark_bc = (mk >> ((r + 1) % 3)) & 1, mark_ca = (mk >> ((r + 2) % 3)) & 1;
      const uint32_t na = mark_ca ? 2 : 1;
      uint32_t* cn = &nbr_next[3 * o0];
      const uint32_t cnode = base_n + uint32_t(o0);
      auto pair = [&](uint32_t o1, uint32_t s1, uint32_t o2, uint32_t s2) {
        cn[3 * o1 + s1] = (cnode + o2) << 2 | s2;
        cn[3 * o2 + s2] = (cnode + o1) << 2 | s1;
      };
      if (mark_ca) pair(0, 1, 1, 2);
      pair(0, mark_ca ? 2 : 1, mark_bc ? na + 1 : na, mark_bc ? 1 : 2);
      if (mark_bc) pair(na, 1, na + 1, 2);
      for (int k = 0; k < 3; ++k) {
        const bool split = (mk >> k) & 1;
        const uint32_t R = level_nbr[p][3 * i + std::size_t(k)];
        for (int h = 0; h <= int(split); ++h) {
          const uint32_t os = child_edge.v[mk][2 * k + h], off = os >> 2, slot = os & 3;
          uint32_t& e = cn[3 * off + slot];
          if (R == kNoRef) {
            e = kNoRef;
            continue;
          }
          const uint32_t u = R >> 2, ku = R & 3;
          if (u >= base_p && u < base_n && (marks[u - base_p] & 7)) {  // split too: its child
            const uint32_t us = child_edge.v[marks[u - base_p]][2 * ku + (split ? 1 - h : 0)];
            e = (base_n + child_begin[u - base_p] + (us >> 2)) << 2 | (us & 3);
          } else {  // final (its edge is short, so ours is whole)
            e = R;
            const std::size_t q = u >= base_p ? p : level_of(u);
            level_nbr[q][3 * std::size_t(u - level_base[q]) + ku] = (cnode + off) << 2 | slot;
          }
        }
      }
    };
    parallel_slices(tri.size(), slices, [&](unsigned sl, std::size_t lo, std::size_t hi) {
      std::size_t o = sp[sl].out_begin;
      for (std::size_t i = lo; i < hi; ++i) {
        const uint8_t mk = marks[i];
        if (!mk) continue;
        if (track) link(i, o);
        const auto& t = tri[i];
        const int r = mk >> 3;
        const uint32_t a = t[r], b = t[(r + 1) % 3], c = t[(r + 2) % 3];
        const bool mark_bc = (mk >> ((r + 1) % 3)) & 1, mark_ca = (mk >> ((r + 2) % 3)) & 1;
        const uint32_t mab = mid[3 * i + std::size_t(r)];
        // Half (a, mab, c): edge (c, a) may be marked.
        if (mark_ca) {
          const uint32_t mca = mid[3 * i + std::size_t((r + 2) % 3)];
          next[o++] = {c, mca, mab};
          next[o++] = {mca, a, mab};
        } else {
          next[o++] = {a, mab, c};
        }
        // Half (mab, b, c): edge (b, c) may be marked.
        if (mark_bc) {
          const uint32_t mbc = mid[3 * i + std::size_t((r + 1) % 3)];
          next[o++] = {b, mbc, mab};
          next[o++] = {mbc, c, mab};
        } else {
          next[o++] = {mab, b, c};
        }
      }
    });
    sp.clear();
    settled += unmarked;
    if (track) {
      level_nbr.push_back(std::move(nbr_next));
      level_base.push_back(base_n);
    }
    levels.push_back(std::move(next));
    if (trace) trace->pass_begin.push_back(trace->parents.size());
  }
  // The normals, creases and the passes' scratch served the splits only: their memory goes before
  // the walk's.
  UninitVector<uint32_t>().swap(mid);
  UninitVector<uint32_t>().swap(child_begin);
  UninitVector<glm::dvec3>().swap(nrm);
  UninitVector<char>().swap(on_crease);
  // The forest, depth first: a marked triangle of level p is replaced by its children, the next
  // 1 + (marked edges) triangles of level p + 1. The walk runs on both cores, each slice from its
  // own roots: where a slice starts in every level and in `out` is counted first, by one scan of
  // the marks (a node's children are those of the nodes before it, in order), at candidate cuts
  // every roots/cuts roots, and the slices cut at the candidates that share `out` most evenly.
  const std::size_t n_levels = levels.size(), roots = levels[0].size();
  const std::size_t n_out = settled + levels.back().size();
  Triangles out(n_out);  // (the walk writes every one)
  UninitVector<uint32_t> out_index;  // per node: its place in out (final ones; kNoRef: split)
  if (track) out_index.resize(std::size_t(level_base.back()) + levels.back().size());  // (the walk visits every node)
  const std::size_t cuts = std::min<std::size_t>(roots, 1024);
  std::vector<std::size_t> cut_cursor((cuts + 1) * n_levels), cut_out(cuts + 1);
  {
    std::vector<std::size_t> scan(n_levels, 0), kids(n_levels, 0);
    std::size_t finals = 0;
    for (std::size_t k = 0; k <= cuts; ++k) {
      std::size_t target = roots * k / cuts;
      for (std::size_t p = 0; p < n_levels; ++p) {
        const uint8_t* mk = level_marks[p].data();
        std::size_t i = scan[p], ch = kids[p];
        for (; i < target; ++i) {
          const unsigned m3 = mk[i] & 7u;
          finals += m3 == 0;
          ch += m3 ? 1 + (m3 & 1) + ((m3 >> 1) & 1) + (m3 >> 2) : 0;
        }
        scan[p] = i;
        kids[p] = ch;
        cut_cursor[k * n_levels + p] = target;
        target = ch;
      }
      cut_out[k] = finals;
    }
  }
  if (cut_out[cuts] != n_out) throw ptp::Error("refine_to_edge_length: the forest's final triangles do not add up");
  const unsigned walkers = slice_count(n_out, 0, 1 << 16);
  std::vector<std::size_t> cut_of(walkers + 1, cuts);
  for (unsigned s = 0; s < walkers; ++s) {  // the first candidate with at least s/walkers of out before it
    const std::size_t want = n_out * s / walkers;
    cut_of[s] = std::size_t(std::lower_bound(cut_out.begin(), cut_out.end(), want) - cut_out.begin());
  }
  struct Walk {
    const std::vector<UninitVector<std::array<uint32_t, 3>>>& levels;
    const std::vector<UninitVector<uint8_t>>& marks;
    std::vector<std::size_t> cursor;
    std::array<uint32_t, 3>* out;
    std::size_t o;
    const std::vector<uint32_t>& level_base;
    uint32_t* out_index;  // null: not tracked
    void emit(std::size_t p, std::size_t i) {
      const uint8_t mk = marks[p][i];
      if (out_index) out_index[level_base[p] + i] = mk ? kNoRef : uint32_t(o);
      if (!mk) {
        out[o++] = levels[p][i];
        return;
      }
      const int n = 1 + (mk & 1) + ((mk >> 1) & 1) + ((mk >> 2) & 1);
      for (int c = 0; c < n; ++c) emit(p + 1, cursor[p + 1]++);
    }
  };
  parallel_slices(walkers, walkers, [&](unsigned s, std::size_t, std::size_t) {
    const std::size_t k0 = cut_of[s], k1 = cut_of[s + 1];
    Walk walk{levels, level_marks,
              std::vector<std::size_t>(cut_cursor.begin() + std::ptrdiff_t(k0 * n_levels),
                                       cut_cursor.begin() + std::ptrdiff_t((k0 + 1) * n_levels)),
              out.data(), cut_out[k0], level_base, track ? out_index.data() : nullptr};
    for (std::size_t i = roots * k0 / cuts, e = roots * k1 / cuts; i < e; ++i) {
      walk.emit(0, i);
      if (root_end) (*root_end)[i] = uint32_t(walk.o);
    }
  });
  levels.clear();
  level_marks.clear();
  if (track) {  // the references of the final triangles, as places in out
    // (every final triangle is one node of one level, so the loops below write each of its three
    // entries once, UINT32_MAX where it has no neighbour: no fill on one core first)
    neighbours->resize(3 * out.size());
    uint32_t* N = neighbours->data();
    for (std::size_t q = 0; q < level_nbr.size(); ++q) {
      const UninitVector<uint32_t>& L = level_nbr[q];
      const uint32_t* idx = out_index.data() + level_base[q];
      parallel_for(L.size() / 3, 0, [&](std::size_t lo, std::size_t hi) {
        for (std::size_t i = lo; i < hi; ++i) {
          const uint32_t o = idx[i];
          if (o == kNoRef) continue;
          for (std::size_t k = 0; k < 3; ++k) {
            const uint32_t R = L[3 * i + k];
            N[3 * std::size_t(o) + k] = R == kNoRef ? UINT32_MAX : out_index[R >> 2];
          }
        }
      });
      level_nbr[q] = UninitVector<uint32_t>();
    }
  }
  m.positions.swap(pos);
  m.triangles.swap(out);
  if (longest) *longest = std::sqrt(final_len2);
}

}  // namespace ptp::host
