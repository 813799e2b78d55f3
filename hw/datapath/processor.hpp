#pragma once
// One special processor (Fig. 3) as a function: a decoded triangle in, frame-buffer writes out.
// The fast model calls process_triangle in a loop; the TLM model calls it behind its bus model;
// the SystemC modules call the same stage functions of datapath.hpp one stage per module.
#include <cstdint>
#include <type_traits>
#include <utility>
#include <vector>

#include "hw/datapath/datapath.hpp"
#include "hw/datapath/decoder.hpp"
#include "hw/datapath/split_grid.hpp"
#include "hw/datapath/strip_vertex.hpp"

namespace ptp::dp {

// Every triangle entering the processor is accounted for:
//   triangles_in = culled_near + culled_degenerate + triangles_unsplit + triangles_split
// and triangles_processed (through stages 3-5) = triangles_unsplit + children of the splits.
struct Counters {
  uint64_t triangles_in = 0;
  uint64_t culled_near = 0;        // some vertex has l < l_near (behind h, in its plane, or too near)
  uint64_t culled_degenerate = 0;  // zero area on the grid (no normal): its split or write suppressed
  uint64_t triangles_split = 0;    // input triangles the splitter split (k >= 1)
  uint64_t split_limited = 0;      // ... of which k_max stopped the split before eq. (13) held
  uint64_t split_children = 0;     // children the splits produced (4^k each)
  uint64_t off_screen = 0;         // eq. (7) held but the ray is outside the screen
  uint64_t hits = 0;               // eq. (7) held on screen: one frame-buffer write each
  uint64_t exact_rejected = 0;     // --coverage exact: eq. (7) held on screen, the ray misses the triangle
  uint64_t t_saturations = 0;      // t exceeded format T (an overflow, stage "t")
  uint64_t index_saturations = 0;  // (child) triangles reaching eq. (7) with a saturated N_z/N_y
                                   // (stage "index"; exact: no decision changes)
  uint64_t vertices_stage1 = 0;    // stage-1 evaluations (strip vertices + split grid vertices)
  int max_depth = 0;               // deepest split seen
  // Event counts the operation counts need (models/cost, docs/opcount.md); the fast model fills
  // them (the cycle model's registers do not):
  uint64_t split_vertices = 0;           // split grid vertices (child_vertex + ray_index each)
  uint64_t culled_degenerate_split = 0;  // ... of culled_degenerate: asked for a split (k >= 1)
  uint64_t unsplit_fact_passes = 0;      // unsplit triangles for which eq. (7) held
  uint64_t normals_coded = 0;            // normal_code evaluations (triangles with >= 1 write)

  uint64_t triangles_unsplit() const {
    return triangles_in - culled_near - culled_degenerate - triangles_split;
  }
  uint64_t triangles_processed() const { return triangles_unsplit() + split_children; }

  void add(const Counters& o) {
    triangles_in += o.triangles_in;
    culled_near += o.culled_near;
    culled_degenerate += o.culled_degenerate;
    triangles_split += o.triangles_split;
    split_limited += o.split_limited;
    split_children += o.split_children;
    off_screen += o.off_screen;
    hits += o.hits;
    exact_rejected += o.exact_rejected;
    t_saturations += o.t_saturations;
    index_saturations += o.index_saturations;
    vertices_stage1 += o.vertices_stage1;
    split_vertices += o.split_vertices;
    culled_degenerate_split += o.culled_degenerate_split;
    unsplit_fact_passes += o.unsplit_fact_passes;
    normals_coded += o.normals_coded;
    if (o.max_depth > max_depth) max_depth = o.max_depth;
  }
};

// One decoded strip: positions one array per axis (padded for the vector form), the vertices, and
// 3 indices per triangle into them in the triangle's winding.
struct StripBuffer {
  std::vector<int32_t> x, y, z;
  std::vector<TripleVertex> v;
  std::vector<uint16_t> tri;
  void fit(std::size_t vertices) {
    if (v.size() >= vertices) return;
    x.resize(vertices + 8);
    y.resize(vertices + 8);
    z.resize(vertices + 8);
    v.resize(vertices);
    tri.resize(3 * vertices);
  }
};
static_assert(3 + STRIP_MAX_STEPS <= 65536, "strip vertex indices are 16 bits");

// Scratch for the splitter's vertex grid (sized for K_MAX_LIMIT; one per thread).
struct SplitScratch {
  std::vector<VertexState> s;
  std::vector<VertexIndex> idx;
  std::vector<VertexFrac> frac;  // the remainders of the unrounded grid points (exact coverage only)
  StripBuffer strip;             // process_encoded's strip (sized on first use)
  TriHistory hist;               // process_encoded's triangle history (attached strip starts)
  SplitScratch()
      : s(grid_vertex_count(K_MAX_LIMIT)), idx(grid_vertex_count(K_MAX_LIMIT)), frac(grid_vertex_count(K_MAX_LIMIT)) {}
};

// Stages 3-5 for one (child) triangle: fact, ray, address, the claim (dp::claims: the exact test in
// exact mode), t, write. f: the vertices' remainders (read only in exact mode).
// The normal code is formed from the cross product on the first write of a triangle (it is the
// same for all its children). A sink with a member probe(const VertexState&) is told V_vm of each
// write before it (models/exact's δ_P uses it).
// LazyNormal: the normal code, formed on a triangle's first write (dp::normal_code; its priority
// encoder, bit_length, is one count of leading zeros in the C++ build: datapath.hpp).
struct LazyNormal {
  const Cross& cross;
  uint32_t code = 0;
  uint32_t get() {
    if (!code) code = normal_code(cross);
    return code;
  }
};

template <class S, class = void>
struct HasProbe : std::false_type {};
template <class S>
struct HasProbe<S, decltype(std::declval<S&>().probe(std::declval<const VertexState&>()))> : std::true_type {};

template <class Sink>
PTP_HOT void emit_triangle(const FrameRegs& g, const VertexState* s[3], const VertexIndex& ia,
                           const VertexIndex& ib, const VertexIndex& ic, const VertexFrac* f[3],
                           LazyNormal& normal, Counters& n, Sink& sink) {
  if (!intersects(ia, ib, ic)) return;
  const VertexIndex ray = ray_of(ia, ib, ic);
  uint32_t addr;
  if (!fb_address(g, ray, &addr)) { ++n.off_screen; return; }
  const VertexIndex* ix[3] = {&ia, &ib, &ic};
  if (!claims(g, ix, f, ray)) { ++n.exact_rejected; return; }
  const int m = nearest_vertex(*s[0], *s[1], *s[2]);
  bool sat;
  const uint32_t t = t_param(*s[m], g.t_shift, &sat);
  if (sat) ++n.t_saturations;
  ++n.hits;
  n.normals_coded += normal.code == 0;
  if constexpr (HasProbe<Sink>::value) sink.probe(*s[m]);
  sink(addr, fb_key(t, normal.get()));
}

// Children of a depth-k split that meet the fact with a saturated index (stage "index"; the slow
// path, run only when some grid vertex saturated).
inline uint64_t count_saturated_children(const SplitScratch& scratch, int k) {
  const int nn = 1 << k;
  uint64_t c = 0;
  for (int j = 0; j < nn; ++j)
    for (int i = 0; i + j < nn; ++i) {
      const int p0 = grid_vertex(i, j, k), p1 = grid_vertex(i + 1, j, k), p2 = grid_vertex(i, j + 1, k);
      c += index_saturated(scratch.idx[p0], scratch.idx[p1], scratch.idx[p2]);
      if (i + j + 1 < nn) c += index_saturated(scratch.idx[p1], scratch.idx[grid_vertex(i + 1, j + 1, k)], scratch.idx[p2]);
    }
  return c;
}

// Sierpinski split to depth k (eqs. 13, 14): all grid vertices, then all 4^k children.
template <class Sink>
__attribute__((noinline)) void split_triangle(const FrameRegs& g, const VertexState& sa, const VertexState& sb,
                                              const VertexState& sc, int k, LazyNormal& code,
                                              SplitScratch& scratch, Counters& n, Sink& sink, bool simd = false) {
  ++n.triangles_split;
  if (k > n.max_depth) n.max_depth = k;
  const int nn = 1 << k;
  const bool fits = cover_fits64(sa, sb, sc, k);
  const bool exact = g.coverage_exact != 0;
  const bool grid_saturated =  // one flag for the whole grid: the child loop stays as it was
      split_grid(sa, sb, sc, k, fits, exact, scratch.s.data(), scratch.idx.data(), scratch.frac.data(), simd);
  n.vertices_stage1 += uint64_t(grid_vertex_count(k));
  n.split_vertices += uint64_t(grid_vertex_count(k));
  n.split_children += uint64_t(child_count(k));
  for (int j = 0; j < nn; ++j)
    for (int i = 0; i + j < nn; ++i) {
      const int p0 = grid_vertex(i, j, k), p1 = grid_vertex(i + 1, j, k), p2 = grid_vertex(i, j + 1, k);
      const VertexState* up[3] = {&scratch.s[p0], &scratch.s[p1], &scratch.s[p2]};
      const VertexFrac* fu[3] = {&scratch.frac[p0], &scratch.frac[p1], &scratch.frac[p2]};
      emit_triangle(g, up, scratch.idx[p0], scratch.idx[p1], scratch.idx[p2], fu, code, n, sink);
      if (i + j + 1 < nn) {
        const int p3 = grid_vertex(i + 1, j + 1, k);
        const VertexState* dn[3] = {&scratch.s[p1], &scratch.s[p3], &scratch.s[p2]};
        const VertexFrac* fd[3] = {&scratch.frac[p1], &scratch.frac[p3], &scratch.frac[p2]};
        emit_triangle(g, dn, scratch.idx[p1], scratch.idx[p3], scratch.idx[p2], fd, code, n, sink);
      }
    }
  if (__builtin_expect(grid_saturated, 0)) n.index_saturations += count_saturated_children(scratch, k);
}

// The whole processor for one decoded triangle (a, b, c) in the winding of the mesh: grid
// vertices v*, their stage-1 states s* and indices i* (computed once per strip vertex).
// (process_triangle_uncounted leaves n.triangles_in to its caller: process_strip counts a whole
// strip at once.) process_triangle_split is the same with the split as a parameter:
// split(k, code) does split_triangle's work for the depth-k split (the fast model's lane form,
// models/fast/split_lanes.hpp).
template <class Sink, class Split>
PTP_HOT void process_triangle_split(const FrameRegs& g, const int32_t* va, const int32_t* vb, const int32_t* vc,
                                    const VertexState& sa, const VertexState& sb, const VertexState& sc,
                                    const VertexIndex& ia, const VertexIndex& ib, const VertexIndex& ic,
                                    Counters& n, Sink& sink, bool maybe_saturated, Split&& split) {
  const int64_t l_vm = min64(sa.l, min64(sb.l, sc.l));
  if (l_vm < g.l_near) { ++n.culled_near; return; }
  bool limited;
  const int k = split_depth(split_measure(sa, sb, sc, ia, ib, ic), l_vm, g.k_max, &limited);
  if (k == 0) {
    // The normal unit runs beside stages 3-4; its zero flag (degenerate triangle) only matters
    // when a write would happen, so it is looked at only then.
    // (maybe_saturated: false when the caller knows no vertex index saturated; the decoder path
    // keeps one flag per strip vertex, so the check costs an OR per triangle)
    if (__builtin_expect(maybe_saturated, 0) && index_saturated(ia, ib, ic)) ++n.index_saturations;
    if (!intersects(ia, ib, ic)) return;
    ++n.unsplit_fact_passes;
    const Cross cross = face_cross(va, vb, vc);
    if (cross.zero()) { ++n.culled_degenerate; return; }
    LazyNormal code{cross};
    const VertexState* s[3] = {&sa, &sb, &sc};
    VertexFrac fr[3];
    if (g.coverage_exact) {
      fr[0] = vertex_frac(sa, ia);
      fr[1] = vertex_frac(sb, ib);
      fr[2] = vertex_frac(sc, ic);
    }
    const VertexFrac* f[3] = {&fr[0], &fr[1], &fr[2]};
    emit_triangle(g, s, ia, ib, ic, f, code, n, sink);
    return;
  }
  const Cross cross = face_cross(va, vb, vc);
  if (cross.zero()) { ++n.culled_degenerate; ++n.culled_degenerate_split; return; }  // nothing to split
  if (limited) ++n.split_limited;
  LazyNormal code{cross};
  split(k, code);
}

template <class Sink>
PTP_HOT void process_triangle_uncounted(const FrameRegs& g, const int32_t* va, const int32_t* vb,
                              const int32_t* vc, const VertexState& sa, const VertexState& sb,
                              const VertexState& sc, const VertexIndex& ia, const VertexIndex& ib,
                              const VertexIndex& ic, SplitScratch& scratch, Counters& n, Sink& sink,
                              bool maybe_saturated = true, bool simd = false) {
  process_triangle_split(g, va, vb, vc, sa, sb, sc, ia, ib, ic, n, sink, maybe_saturated,
                         [&](int k, LazyNormal& code) { split_triangle(g, sa, sb, sc, k, code, scratch, n, sink, simd); });
}

template <class Sink>
PTP_HOT void process_triangle(const FrameRegs& g, const int32_t* va, const int32_t* vb,
                              const int32_t* vc, const VertexState& sa, const VertexState& sb,
                              const VertexState& sc, const VertexIndex& ia, const VertexIndex& ib,
                              const VertexIndex& ic, SplitScratch& scratch, Counters& n, Sink& sink) {
  ++n.triangles_in;
  process_triangle_uncounted(g, va, vb, vc, sa, sb, sc, ia, ib, ic, scratch, n, sink);
}

// Stage 1 plus the index computation for a strip vertex (what the decoder hands on per vertex).
struct StripVertex {
  const int32_t* v;
  VertexState s;
  VertexIndex idx;
};
PTP_HOT void load_vertex(const FrameRegs& g, const int32_t* v, StripVertex& out) {
  out.v = v;
  stage1(g, v, out.s);
  // l <= 0 would make the division meaningless; such vertices cull their triangle anyway.
  out.idx = out.s.l >= g.l_near ? ray_index(out.s) : VertexIndex{0, 0};
}

// A standard strip of `count` grid vertices (xyz interleaved): triangle i is (v_i, v_i+1, v_i+2),
// with the winding of odd i reversed so every triangle keeps the mesh's orientation.
template <class Sink>
inline void process_strip(const FrameRegs& g, const int32_t* xyz, uint32_t count,
                          SplitScratch& scratch, Counters& n, Sink& sink) {
  if (count < 3) return;
  n.triangles_in += count - 2;
  n.vertices_stage1 += count;
  StripVertex buf[3];
  StripVertex *a = &buf[0], *b = &buf[1], *c = &buf[2];
  load_vertex(g, xyz, *a);
  load_vertex(g, xyz + 3, *b);
  for (uint32_t i = 2; i < count; ++i) {
    load_vertex(g, xyz + 3 * i, *c);
    if ((i & 1) == 0)  // triangle i-2 even: (a, b, c); odd: (b, a, c) keeps the winding
      process_triangle_uncounted(g, a->v, b->v, c->v, a->s, b->s, c->s, a->idx, b->idx, c->idx, scratch, n, sink);
    else
      process_triangle_uncounted(g, b->v, a->v, c->v, b->s, a->s, c->s, b->idx, a->idx, c->idx, scratch, n, sink);
    StripVertex* t = a;
    a = b;
    b = c;
    c = t;
  }
}

// The encoded stream (eq. 2, docs/stream.md): strips of a start triangle and steps. Strip vertices
// (TripleVertex, load_triple_vertex): strip_vertex.hpp.
template <class Sink>
PTP_HOT void process_tri(const FrameRegs& g, const TripleVertex& a, const TripleVertex& b, const TripleVertex& c,
                         SplitScratch& scratch, Counters& n, Sink& sink, bool simd = false) {
  process_triangle_uncounted(g, a.v, b.v, c.v, a.s, b.s, c.s, a.idx, b.idx, c.idx, scratch, n, sink,
                             a.saturated | b.saturated | c.saturated, simd);
}

// The decoder pass of one strip: positions of its 3 + steps vertices and its 1 + steps triangles
// (the triple of decoder.hpp, held as indices); every triangle goes into the history.
// Returns steps.
PTP_HOT void push_triangle(TriHistory& hist, const int32_t* px, const int32_t* py, const int32_t* pz, const uint16_t* o) {
  const int32_t a[3] = {px[o[0]], py[o[0]], pz[o[0]]}, b[3] = {px[o[1]], py[o[1]], pz[o[1]]},
                c[3] = {px[o[2]], py[o[2]], pz[o[2]]};
  hist.push(a, b, c);
}
PTP_HOT uint32_t decode_strip(const StreamFormat& f, BitReader& br, StripBuffer& b, TriHistory& hist) {
  int32_t s0[3][3];
  const uint32_t steps = read_strip_start(br, f, hist, s0);
  b.fit(3 + std::size_t(steps));
  int32_t* px = b.x.data();
  int32_t* py = b.y.data();
  int32_t* pz = b.z.data();
  uint16_t* tri = b.tri.data();
  for (int k = 0; k < 3; ++k) {
    px[k] = s0[k][0];
    py[k] = s0[k][1];
    pz[k] = s0[k][2];
    tri[k] = uint16_t(k);
  }
  hist.push(s0[0], s0[1], s0[2]);
  uint32_t t[3] = {0, 1, 2};  // the triple x0, x1, x2 as vertex numbers
  for (uint32_t i = 0; i < steps; ++i) {
    const Step s = read_step(br, f);
    const uint32_t fresh = 3 + i;
    const uint32_t n0 = t[step_keep0(s.swap)];  // swap 0: (x0, x2, n); swap 1: (x2, x1, n)
    const uint32_t n1 = t[step_keep1(s.swap)];
    const uint32_t c = t[step_leaves(s.swap)];
    px[fresh] = code_vertex(s.c, hist, px[n0], px[n1], px[c], 0);
    py[fresh] = code_vertex(s.c, hist, py[n0], py[n1], py[c], 1);
    pz[fresh] = code_vertex(s.c, hist, pz[n0], pz[n1], pz[c], 2);
    t[0] = n0;
    t[1] = n1;
    t[2] = fresh;
    uint16_t* o = tri + 3 * (1 + std::size_t(i));
    o[0] = uint16_t(n0);
    o[1] = uint16_t(n1);
    o[2] = uint16_t(fresh);
    push_triangle(hist, px, py, pz, o);
  }
  return steps;
}

// Decodes and renders `strips` strips starting at the reader's position, a strip at a time in three
// passes: the decoder (positions and triangles), stage 1 and the indices of all the strip's
// vertices (load_strip_vertices: eight at a time where the CPU has AVX-512), then the triangles in
// stream order. The calls per triangle, their arguments and their order are those of a one-pass
// decoder (tests/test_fast_passes.cpp compares them write for write).
template <class Sink>
inline void process_encoded(const FrameRegs& g, const StreamFormat& f, BitReader& br, uint64_t strips,
                            SplitScratch& scratch, Counters& n, Sink& sink, bool simd = vertex_simd_enabled()) {
  StripBuffer& b = scratch.strip;
  scratch.hist.clear();  // br is at a chunk's start: attached starts name only this chunk's triangles
  for (uint64_t st = 0; st < strips; ++st) {
    const uint32_t steps = decode_strip(f, br, b, scratch.hist);
    const uint32_t nv = 3 + steps;
    TripleVertex* v = b.v.data();
    load_strip_vertices(g, b.x.data(), b.y.data(), b.z.data(), nv, v, simd);
    n.triangles_in += 1 + steps;
    n.vertices_stage1 += nv;
    const uint16_t* tri = b.tri.data();
    for (uint32_t i = 0; i <= steps; ++i, tri += 3) process_tri(g, v[tri[0]], v[tri[1]], v[tri[2]], scratch, n, sink, simd);
  }
}

}  // namespace ptp::dp
