#pragma once
// The fast model's loop over the encoded stream (issue 15, round 4): dp::process_encoded's three
// passes with a lean common path. At N_sub 1 about 89 % of the triangles neither write nor split
// nor change a counter (their box holds no ray, eq. 7 fails, k = 0); the loop finds those with a
// filter over the strip's vertices held as arrays (structure of arrays) and hands only the rest,
// in stream order, to dp::process_tri, the datapath's own form. So the writes, their order and
// every counter are those of dp::process_encoded (tests/test_fast_passes.cpp compares them write
// for write with the one-pass decoder); only the work for the skipped triangles is gone.
//
// The filter's test for triangle (a, b, c) (sufficient for "nothing happens", never necessary: a
// triangle it does not pass takes the full path):
//   no corner has l < l_near or a saturated index        (no culled_near, no index_saturations)
//   max N - min N <= 1 on both axes (span_one)            (the split measure is eq. 13's Δd_max)
//   Δd_max < l_vm, or k_max = 0                           (k = 0: no split)
//   all N_z equal or all N_y equal (not eq. 7)            (no write, no unsplit_fact_passes)
// A triangle that acts only by one plain write (no corner culled or saturated, both index spans
// exactly one, k = 0, bounding-box coverage: lean_hit) is written from the arrays without the full
// path's records (round 9).
// The vertex pass and the filter run eight at a time in AVX-512 lanes where the CPU has them
// (run-time dispatch, dp::vertex_simd_enabled; PTP_SIMD=0 takes the scalar forms).
// Since round 5 the unit is the chunk: the fast model's decoder (chunk_decoder.hpp, checked against
// hw/datapath's decoder on every stream of the stream tests) decodes it whole, and the vertex pass
// and the filter run over all its vertices and triangles.
#include <cstdint>
#include <type_traits>
#include <utility>
#include <vector>

#include "hw/datapath/processor.hpp"
#include "models/fast/chunk_decoder.hpp"
#include "models/fast/split_lanes.hpp"

namespace ptp::fast {

// A decoded chunk's vertices as arrays, one entry per vertex: what the filter reads, and what
// a triangle taking the full path is rebuilt from (dp::TripleVertex). r0, r1, r2: stage 1's r as the
// vertex pass formed it (for t and a split's child vertices; until round 9 lean_vertex recomputed it).
struct LeanStrip {
  std::vector<int64_t> l, lf, dz, dy, nz, ny;  // lf: l, or -1 when l < l_near or an index saturated
  std::vector<int64_t> r0, r1, r2;
  std::size_t cap = 0;
  void fit(std::size_t vertices) {
    if (vertices <= cap) return;
    cap = vertices;
    for (auto* a : {&l, &lf, &dz, &dy, &nz, &ny, &r0, &r1, &r2}) a->assign(vertices + 16, 0);
  }
};

struct LeanScratch {
  dp::SplitScratch split;
  GridLanes grid;                     // a split's grid in lanes (models/fast/split_lanes.hpp)
  LeanStrip lean;
  ChunkBuffer chunk;                  // the decoded chunk (models/fast/chunk_decoder.hpp)
  StepTableCache steps;               // its decoder's table, per stream
  std::vector<dp::TripleVertex> v;    // a dense chunk's vertex records
  int dense = 0;                      // chunks left to take unfiltered
};

// The frame-buffer lines a triangle whose corners' indices span [z0, z1] x [y0, y1] will write
// (eq. 8: its ray is (z0, y0); a split's children's rays lie in [z0, z1) x [y0, y1), up to four
// rows of them), asked of the sink ahead of the triangle when it has prefetch(addr) (the fast
// model's sinks: the frame buffer is far larger than the caches at N_sub 4 and 16). Only a hint:
// nothing is written or counted.
template <class S, class = void>
struct HasPrefetch : std::false_type {};
template <class S>
struct HasPrefetch<S, decltype(std::declval<S&>().prefetch(0u))> : std::true_type {};
template <class Sink>
PTP_HOT void lean_prefetch(const dp::FrameRegs& g, int64_t z0, int64_t z1, int64_t y0, int64_t y1, Sink& sink) {
  if constexpr (HasPrefetch<Sink>::value) {
    const int64_t top = y1 - 1 > y0 + 3 ? y0 + 3 : y1 - 1;
    for (int64_t y = y0; y <= (top > y0 ? top : y0); ++y) {
      uint32_t addr = 0;
      if (dp::fb_address(g, dp::VertexIndex{int32_t(z0), int32_t(y)}, addr)) sink.prefetch(addr);  // stage 5's address
    }
  } else {
    (void)g, (void)z0, (void)z1, (void)y0, (void)y1, (void)sink;
  }
}
template <class Sink>
PTP_HOT void lean_prefetch(const dp::FrameRegs& g, const dp::VertexIndex& a, const dp::VertexIndex& b,
                           const dp::VertexIndex& c, Sink& sink) {
  using dp::max64;
  using dp::min64;
  lean_prefetch(g, min64(a.n_z, min64(b.n_z, c.n_z)), max64(a.n_z, max64(b.n_z, c.n_z)),
                min64(a.n_y, min64(b.n_y, c.n_y)), max64(a.n_y, max64(b.n_y, c.n_y)), sink);
}

// Strip vertex p as dp::load_triple_vertex makes it (r as the vertex pass kept it).
PTP_HOT void lean_vertex(const ChunkBuffer& b, const LeanStrip& s, uint32_t p, dp::TripleVertex& o) {
  o.v[0] = b.x[p];
  o.v[1] = b.y[p];
  o.v[2] = b.z[p];
  o.s.r[0] = s.r0[p];
  o.s.r[1] = s.r1[p];
  o.s.r[2] = s.r2[p];
  o.s.l = s.l[p];
  o.s.d_z = s.dz[p];
  o.s.d_y = s.dy[p];
  o.idx.n_z = int32_t(s.nz[p]);
  o.idx.n_y = int32_t(s.ny[p]);
  o.saturated = dp::index_saturated(o.idx);
}

// A plain hit: an acting triangle with no corner culled or saturated, both index spans exactly one
// (span_one, and eq. 7 holds), k = 0, bounding-box coverage. dp::process_triangle_split's k = 0 path
// and emit_triangle for it, from the arrays: the same counters and the same write, without the
// three TripleVertex records (only V_vm's state is formed, for t) and without the split measure,
// depth and fact, which the filter's test already decided.
template <class Sink>
PTP_HOT void lean_hit(const dp::FrameRegs& g, const ChunkBuffer& b, const LeanStrip& s, const uint32_t* o,
                      dp::Counters& n, Sink& sink) {
  using namespace dp;
  const uint32_t p0 = o[0], p1 = o[1], p2 = o[2];
  ++n.unsplit_fact_passes;
  const int32_t va[3] = {b.x[p0], b.y[p0], b.z[p0]}, vb[3] = {b.x[p1], b.y[p1], b.z[p1]},
                vc[3] = {b.x[p2], b.y[p2], b.z[p2]};
  const Cross cross = face_cross(va, vb, vc);
  if (cross.zero()) { ++n.culled_degenerate; return; }
  const VertexIndex ia{int32_t(s.nz[p0]), int32_t(s.ny[p0])}, ib{int32_t(s.nz[p1]), int32_t(s.ny[p1])},
                    ic{int32_t(s.nz[p2]), int32_t(s.ny[p2])};
  const VertexIndex ray = ray_of(ia, ib, ic);
  uint32_t addr;
  if (!fb_address(g, ray, addr)) { ++n.off_screen; return; }
  // V_vm: nearest_vertex on the corners' l (the only field it reads; eqs. 9, 10)
  VertexState la, lb, lc;
  la.l = s.l[p0];
  lb.l = s.l[p1];
  lc.l = s.l[p2];
  const uint32_t m = o[nearest_vertex(la, lb, lc)];
  VertexState vm;
  vm.r[0] = s.r0[m];
  vm.r[1] = s.r1[m];
  vm.r[2] = s.r2[m];
  vm.l = s.l[m];
  vm.d_z = s.dz[m];
  vm.d_y = s.dy[m];
  bool sat;
  const uint32_t t = t_param(vm, g.t_shift, sat);
  if (sat) ++n.t_saturations;
  ++n.hits;
  ++n.normals_coded;
  if constexpr (HasProbe<Sink>::value) sink.probe(vm);
  sink(addr, fb_key(t, normal_code(cross)));
}

// The scalar vertex pass: dp::load_triple_vertex per vertex, into the arrays.
inline void lean_vertices_scalar(const dp::FrameRegs& g, const ChunkBuffer& b, uint32_t n, LeanStrip& s) {
  for (uint32_t i = 0; i < n; ++i) {
    dp::TripleVertex t;
    t.v[0] = b.x[i];
    t.v[1] = b.y[i];
    t.v[2] = b.z[i];
    dp::load_triple_vertex(g, t);
    s.r0[i] = t.s.r[0];
    s.r1[i] = t.s.r[1];
    s.r2[i] = t.s.r[2];
    s.l[i] = t.s.l;
    s.dz[i] = t.s.d_z;
    s.dy[i] = t.s.d_y;
    s.nz[i] = t.idx.n_z;
    s.ny[i] = t.idx.n_y;
    s.lf[i] = (t.s.l < g.l_near || t.saturated) ? -1 : t.s.l;
  }
}

// What triangle (a, b, c) takes (the filter above, scalar): 0 nothing, 1 the full path, 3 lean_hit
// (simple: bounding-box coverage).
PTP_HOT uint32_t lean_class(const LeanStrip& s, uint32_t a, uint32_t b, uint32_t c, int64_t l_near, bool k0,
                            bool simple) {
  using dp::max64;
  using dp::min64;
  const int64_t lvm = min64(s.lf[a], min64(s.lf[b], s.lf[c]));
  const int64_t z0 = min64(s.nz[a], min64(s.nz[b], s.nz[c])), z1 = max64(s.nz[a], max64(s.nz[b], s.nz[c]));
  const int64_t y0 = min64(s.ny[a], min64(s.ny[b], s.ny[c])), y1 = max64(s.ny[a], max64(s.ny[b], s.ny[c]));
  const int64_t dz = max64(s.dz[a], max64(s.dz[b], s.dz[c])) - min64(s.dz[a], min64(s.dz[b], s.dz[c]));
  const int64_t dy = max64(s.dy[a], max64(s.dy[b], s.dy[c])) - min64(s.dy[a], min64(s.dy[b], s.dy[c]));
  const bool sound = (lvm >= l_near) & (lvm >= 0) & (k0 | (max64(dz, dy) < lvm));
  const bool quiet = sound & (z1 - z0 <= 1) & (y1 - y0 <= 1) & ((z1 == z0) | (y1 == y0));
  const bool hit = simple & sound & (z1 - z0 == 1) & (y1 - y0 == 1);
  return uint32_t(!quiet) | uint32_t(hit) << 1;
}

#ifdef PTP_VERTEX_AVX512
// The vector vertex pass for vertices [0, 8) of the arrays (dp::load_vertices_x8's arithmetic).
PTP_AVX512 inline void lean_vertices_x8(const dp::FrameRegs& g, const ChunkBuffer& b, uint32_t i0, int n, LeanStrip& s) {
  using namespace dp;
  const Avx512Vertices v = avx512_vertices(g, b.x.data() + i0, b.y.data() + i0, b.z.data() + i0);
  int64_t *l_ = s.l.data() + i0, *lf_ = s.lf.data() + i0, *dz_ = s.dz.data() + i0, *dy_ = s.dy.data() + i0,
          *nz_ = s.nz.data() + i0, *ny_ = s.ny.data() + i0;
  const __m512i l = v.l, d_z = v.d_z, d_y = v.d_y;
  __m512i n_z = v.n_z, n_y = v.n_y;
  __mmask8 fix = v.fix;
  const __mmask8 near = _mm512_cmplt_epi64_mask(l, _mm512_set1_epi64(g.l_near));
  fix = __mmask8(fix & ~near & ((1u << n) - 1u));
  if (__builtin_expect(fix != 0, 0)) {  // near an integer: the scalar form decides
    alignas(64) int64_t L[8], DZ[8], DY[8], NZ[8], NY[8];
    _mm512_store_si512(L, l);
    _mm512_store_si512(DZ, d_z);
    _mm512_store_si512(DY, d_y);
    _mm512_store_si512(NZ, n_z);
    _mm512_store_si512(NY, n_y);
    for (int k = 0; k < 8; ++k)
      if ((fix >> k) & 1) {
        VertexState s{};
        s.l = L[k];
        s.d_z = DZ[k];
        s.d_y = DY[k];
        const VertexIndex i = ray_index(s);
        NZ[k] = i.n_z;
        NY[k] = i.n_y;
      }
    n_z = _mm512_load_si512(NZ);
    n_y = _mm512_load_si512(NY);
  }
  n_z = _mm512_maskz_mov_epi64(__mmask8(~near), n_z);
  n_y = _mm512_maskz_mov_epi64(__mmask8(~near), n_y);
  const __m512i sat = _mm512_set1_epi64(INDEX_SAT);
  const __mmask8 odd = near | _mm512_cmpge_epi64_mask(_mm512_abs_epi64(n_z), sat) |
                       _mm512_cmpge_epi64_mask(_mm512_abs_epi64(n_y), sat);
  _mm512_storeu_si512(s.r0.data() + i0, v.r0);
  _mm512_storeu_si512(s.r1.data() + i0, v.r1);
  _mm512_storeu_si512(s.r2.data() + i0, v.r2);
  _mm512_storeu_si512(l_, l);
  _mm512_storeu_si512(lf_, _mm512_mask_mov_epi64(l, odd, _mm512_set1_epi64(-1)));
  _mm512_storeu_si512(dz_, d_z);
  _mm512_storeu_si512(dy_, d_y);
  _mm512_storeu_si512(nz_, n_z);
  _mm512_storeu_si512(ny_, n_y);
}

// The filter for triangles [0, n) (n <= 8) of the corner list tri (3 per triangle); bit i of the
// result: triangle i takes the full path. The corners are read from a window of 16 vertices by
// permutes (gathers are slow on this CPU); a group whose corners lie outside it gathers.
PTP_AVX512 inline __m512i lean_min3(__m512i a, __m512i b, __m512i c) { return _mm512_min_epi64(a, _mm512_min_epi64(b, c)); }
PTP_AVX512 inline __m512i lean_max3(__m512i a, __m512i b, __m512i c) { return _mm512_max_epi64(a, _mm512_max_epi64(b, c)); }
// tri: 24 readable corners (a tail group is padded by its caller with a live triangle's corners).
// Bit 8 + i: triangle i is a plain hit (lean_hit; only when simple, i.e. bounding-box coverage).
PTP_AVX512 inline uint32_t lean_filter_x8(const LeanStrip& s, const uint32_t* tri, int n, int64_t l_near, bool k0,
                                          bool simple) {
  // corners e = 0..23 from two 16-corner loads, [0, 16) and [8, 24): e < 16 is lane e of the
  // first, e >= 16 lane e - 8 of the second (selector e + 8)
  const __m512i lo16 = _mm512_loadu_si512(tri);
  const __m512i hi16 = _mm512_loadu_si512(tri + 8);
  const __m512i sel_ab = _mm512_set_epi32(30, 27, 24, 13, 10, 7, 4, 1, 29, 26, 15, 12, 9, 6, 3, 0);
  const __m512i sel_c = _mm512_set_epi32(0, 0, 0, 0, 0, 0, 0, 0, 31, 28, 25, 14, 11, 8, 5, 2);
  const __m512i ab = _mm512_permutex2var_epi32(lo16, sel_ab, hi16);
  const __m512i cc = _mm512_permutex2var_epi32(lo16, sel_c, hi16);
  __m512i ia = _mm512_cvtepu32_epi64(_mm512_castsi512_si256(ab));
  __m512i ib = _mm512_cvtepu32_epi64(_mm512_extracti64x4_epi64(ab, 1));
  __m512i ic = _mm512_cvtepu32_epi64(_mm512_castsi512_si256(cc));
  const __mmask8 live = __mmask8((1u << n) - 1u);
  const __m512i lo = _mm512_min_epu64(ia, _mm512_min_epu64(ib, ic));
  const __m512i hi = _mm512_max_epu64(ia, _mm512_max_epu64(ib, ic));
  const int64_t w0 = _mm512_reduce_min_epu64(lo);
  const uint64_t w1 = _mm512_reduce_max_epu64(hi);
  __m512i la, lb, lc, za, zb, zc, ya, yb, yc, dza, dzb, dzc, dya, dyb, dyc;
  if (__builtin_expect(w1 - uint64_t(w0) < 16, 1)) {
    const __m512i w = _mm512_set1_epi64(w0);
    ia = _mm512_sub_epi64(ia, w);
    ib = _mm512_sub_epi64(ib, w);
    ic = _mm512_sub_epi64(ic, w);
#define PTP_LEAN_PERM(arr, A, B, C)                                              \
  {                                                                              \
    const __m512i v0 = _mm512_loadu_si512(s.arr.data() + w0);                    \
    const __m512i v1 = _mm512_loadu_si512(s.arr.data() + w0 + 8);                \
    A = _mm512_permutex2var_epi64(v0, ia, v1);                                   \
    B = _mm512_permutex2var_epi64(v0, ib, v1);                                   \
    C = _mm512_permutex2var_epi64(v0, ic, v1);                                   \
  }
    PTP_LEAN_PERM(lf, la, lb, lc)
    PTP_LEAN_PERM(nz, za, zb, zc)
    PTP_LEAN_PERM(ny, ya, yb, yc)
    PTP_LEAN_PERM(dz, dza, dzb, dzc)
    PTP_LEAN_PERM(dy, dya, dyb, dyc)
#undef PTP_LEAN_PERM
  } else {
#define PTP_LEAN_GATHER(arr, A, B, C)                                            \
  {                                                                              \
    A = _mm512_i64gather_epi64(ia, s.arr.data(), 8);                             \
    B = _mm512_i64gather_epi64(ib, s.arr.data(), 8);                             \
    C = _mm512_i64gather_epi64(ic, s.arr.data(), 8);                             \
  }
    PTP_LEAN_GATHER(lf, la, lb, lc)
    PTP_LEAN_GATHER(nz, za, zb, zc)
    PTP_LEAN_GATHER(ny, ya, yb, yc)
    PTP_LEAN_GATHER(dz, dza, dzb, dzc)
    PTP_LEAN_GATHER(dy, dya, dyb, dyc)
#undef PTP_LEAN_GATHER
  }
  const __m512i lvm = lean_min3(la, lb, lc);
  const __m512i z0 = lean_min3(za, zb, zc), z1 = lean_max3(za, zb, zc), y0 = lean_min3(ya, yb, yc), y1 = lean_max3(ya, yb, yc);
  const __m512i ddz = _mm512_sub_epi64(lean_max3(dza, dzb, dzc), lean_min3(dza, dzb, dzc));
  const __m512i ddy = _mm512_sub_epi64(lean_max3(dya, dyb, dyc), lean_min3(dya, dyb, dyc));
  const __m512i zr = _mm512_sub_epi64(z1, z0), yr = _mm512_sub_epi64(y1, y0);
  const __m512i one = _mm512_set1_epi64(1);
  const __mmask8 sound = _mm512_cmpge_epi64_mask(lvm, _mm512_set1_epi64(l_near < 0 ? 0 : l_near)) &
                         (k0 ? __mmask8(0xff) : _mm512_cmplt_epi64_mask(_mm512_max_epi64(ddz, ddy), lvm));
  const __mmask8 z1r = _mm512_cmpeq_epi64_mask(zr, one), y1r = _mm512_cmpeq_epi64_mask(yr, one);
  const __mmask8 quiet = sound & _mm512_cmple_epi64_mask(zr, one) & _mm512_cmple_epi64_mask(yr, one) &
                         (_mm512_cmpeq_epi64_mask(zr, _mm512_setzero_si512()) |
                          _mm512_cmpeq_epi64_mask(yr, _mm512_setzero_si512()));
  const __mmask8 hit = simple ? __mmask8(sound & z1r & y1r & live) : __mmask8(0);
  return uint32_t(__mmask8(~quiet & live)) | uint32_t(hit) << 8;
}
#endif

// dp::process_encoded with the filter: the same calls of dp::process_tri in the same order for
// every triangle that acts, nothing for the others. Since round 5 the chunk is decoded whole
// by the fast model's decoder (models/fast/chunk_decoder.hpp) and its vertices and triangles are
// one batch for the vertex pass and the filter (no per-strip tails).
template <class Sink>
inline void process_encoded_lean(const dp::FrameRegs& g, const dp::StreamFormat& f, dp::BitReader& br, uint64_t strips,
                                 LeanScratch& scratch, dp::Counters& n, Sink& sink,
                                 bool simd = dp::vertex_simd_enabled()) {
  ChunkBuffer& c = scratch.chunk;
  LeanStrip& s = scratch.lean;
  decode_chunk(f, scratch.steps.get(f), br, strips, c);
  const uint32_t nv = c.nv, nt = c.nt;
  s.fit(nv);
  n.triangles_in += nt;
  n.vertices_stage1 += nv;
  const uint32_t* tri = c.tri.data();
  const bool k0 = g.k_max <= 0;
  // the frame-buffer lines are fetched ahead only where the frame buffer is beyond the caches
  // (at 1024x768 N_sub 1, 6 MiB, the prefetches cost more than they save: docs/benchmarks.md round 7)
  const bool big_fb = uint64_t(g.half_w) * uint64_t(g.half_h) * 4 * sizeof(uint64_t) > (uint64_t(16) << 20);
  // Where most triangles act (N_sub 16: nearly all split) the filter is pure cost: after a chunk
  // in which more than half took the full path (a plain hit, lean_hit, costs about what a quiet
  // triangle does, so it is not counted), the next DENSE_RUN chunks take dp::process_encoded's
  // records and loop unfiltered, then the filter is tried again.
  constexpr int DENSE_RUN = 3;
  if (scratch.dense > 0) {
    --scratch.dense;
    if (scratch.v.size() < nv) scratch.v.resize(2 * std::size_t(nv));
    dp::TripleVertex* v = scratch.v.data();
    dp::load_strip_vertices(g, c.x.data(), c.y.data(), c.z.data(), nv, v, simd);
    constexpr uint32_t AHEAD = 4;  // triangles between a prefetch and its write
    for (uint32_t i = 0; i < nt; ++i, tri += 3) {
      if (big_fb && i + AHEAD < nt) {
        const uint32_t* o = tri + 3 * AHEAD;
        lean_prefetch(g, v[o[0]].idx, v[o[1]].idx, v[o[2]].idx, sink);
      }
      process_tri_lanes(g, v[tri[0]], v[tri[1]], v[tri[2]], scratch.grid, scratch.split, n, sink, simd);
    }
    return;
  }
  // the triangles that took the full path (a plain hit is about as cheap as a quiet triangle)
  uint32_t acted = 0;
  const bool simple = !g.coverage_exact;
  dp::TripleVertex ta, tb, tc;
  const auto act = [&](uint32_t i) {
    ++acted;
    const uint32_t* o = tri + 3 * std::size_t(i);
    lean_vertex(c, s, o[0], ta);
    lean_vertex(c, s, o[1], tb);
    lean_vertex(c, s, o[2], tc);
    process_tri_lanes(g, ta, tb, tc, scratch.grid, scratch.split, n, sink, simd);
  };
#ifdef PTP_VERTEX_AVX512
  if (simd) {
    for (uint32_t i = 0; i < nv; i += 8) lean_vertices_x8(g, c, i, int(nv - i < 8 ? nv - i : 8), s);
    // group i's triangles that act; their frame-buffer lines are fetched while group i - 8 acts
    const auto group = [&](uint32_t i) {
      const int m = int(nt - i < 8 ? nt - i : 8);
      const uint32_t* o = tri + 3 * std::size_t(i);
      uint32_t pad[24];
      if (m < 8) {  // a tail: the dead lanes repeat the group's first triangle
        for (int e = 0; e < 24; ++e) pad[e] = e < 3 * m ? o[e] : o[e % 3];
        o = pad;
      }
      const uint32_t bits = lean_filter_x8(s, o, m, g.l_near, k0, simple);
      for (uint32_t b = big_fb ? bits & 0xffu : 0; b; b &= b - 1) {
        const uint32_t* p = tri + 3 * std::size_t(i + uint32_t(__builtin_ctz(b)));
        using dp::max64;
        using dp::min64;
        lean_prefetch(g, min64(s.nz[p[0]], min64(s.nz[p[1]], s.nz[p[2]])), max64(s.nz[p[0]], max64(s.nz[p[1]], s.nz[p[2]])),
                      min64(s.ny[p[0]], min64(s.ny[p[1]], s.ny[p[2]])), max64(s.ny[p[0]], max64(s.ny[p[1]], s.ny[p[2]])), sink);
      }
      return bits;
    };
    uint32_t bits = nt ? group(0) : 0;
    for (uint32_t i = 0; i < nt; i += 8) {
      const uint32_t next = i + 8 < nt ? group(i + 8) : 0;
      const uint32_t hit = bits >> 8;
      for (uint32_t b = bits & 0xffu; b; b &= b - 1) {
        const uint32_t e = uint32_t(__builtin_ctz(b));
        if ((hit >> e) & 1) lean_hit(g, c, s, tri + 3 * std::size_t(i + e), n, sink);
        else act(i + e);
      }
      bits = next;
    }
    if (2 * acted > nt) scratch.dense = DENSE_RUN;
    return;
  }
#endif
  lean_vertices_scalar(g, c, nv, s);
  for (uint32_t i = 0; i < nt; ++i) {
    const uint32_t* o = tri + 3 * std::size_t(i);
    const uint32_t k = lean_class(s, o[0], o[1], o[2], g.l_near, k0, simple);
    if (k == 3) lean_hit(g, c, s, o, n, sink);
    else if (k) act(i);
  }
  if (2 * acted > nt) scratch.dense = DENSE_RUN;
}

}  // namespace ptp::fast
