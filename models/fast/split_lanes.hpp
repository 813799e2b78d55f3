#pragma once
// The fast model's split (issue 15, round 7): dp::split_triangle's work for a split on the 64-bit
// path (cover_fits64), with the grid kept as arrays straight from the lanes and the intersection
// fact (eq. 7) of the children tested in lanes. The writes, their order and every counter are
// split_triangle's (tests/test_fast_passes.cpp compares them write for write on random parents and
// through the lean loop against the one-pass decoder).
//
// What differs from split_triangle with dp::split_grid_x8 (docs/benchmarks.md, round 6: at N_sub 16
// the split was three quarters of the time, 36 % of split_grid_x8 in its per-vertex scalar tail):
//   - the grid: the unrounded point (L, D_z, D_y of child_point64) and the indices (N_z, N_y of
//     child_index_with) per grid vertex as arrays, stored from the lanes as they are; no
//     VertexState record per grid vertex, and the saturation test in lanes. A lane within EPS of
//     an integer is recomputed by the scalar ray_index, as in split_grid_x8;
//   - the children: eq. (7) for sixteen children at a time from the index arrays (at depth 1 and
//     2 the whole grid is one register and the corners are permutes of it by a per-depth table;
//     deeper, a row's children from four unaligned loads of the rows j and j + 1); only the
//     children that pass it (about a quarter) go on, one at a time in split_triangle's order;
//   - a passing child's vertex states: l of its corners is L >> k (the same number as bary's l on
//     the 64-bit path: a n + X with the small differences of cover_fits64, floor(X / n) added to a),
//     which picks V_vm (eq. 9), and child_vertex is formed for that one corner alone (r for t).
// Everything else (address, claim, t, key) is emit_triangle's arithmetic from datapath.hpp.
#include <cstdint>
#include <vector>

#include "hw/datapath/processor.hpp"

namespace ptp::fast {

// A split's grid as arrays, one entry per grid vertex in grid_vertex order, padded for the lanes
// (eight-lane stores past the last vertex, sixteen-lane loads one past a row's end).
struct GridLanes {
  std::vector<int64_t> L, DZ, DY;  // the unrounded grid point (child_point64)
  std::vector<int32_t> NZ, NY;     // its ray indices (child_index_with)
#ifdef PTP_VERTEX_AVX512
  const dp::GridCoordinates* gc = &dp::grid_coordinates();  // (i, j) of each grid vertex, per depth
#endif
  GridLanes() {
    const std::size_t n = std::size_t(dp::grid_vertex_count(dp::K_MAX_LIMIT)) + 48;
    for (auto* a : {&L, &DZ, &DY}) a->assign(n, 0);
    for (auto* a : {&NZ, &NY}) a->assign(n, 0);
  }
};

#ifdef PTP_VERTEX_AVX512
// Depths 1 and 2 (4 and 16 children on 6 and 15 grid vertices): the grid numbers of each child's
// three corners in split_triangle's order (dp::next_child, dp::child_corners), sixteen lanes.
struct ChildCorners {
  alignas(64) int32_t c[3][3][16] = {};  // [k][corner][child]
  ChildCorners() {
    for (int k = 1; k <= 2; ++k) {
      int i = 0, j = 0, m = 0;
      bool down = false;
      do {
        int ci[3], cj[3];
        dp::child_corners(i, j, down, ci, cj);
        for (int q = 0; q < 3; ++q) c[k][q][m] = dp::grid_vertex(ci[q], cj[q], k);
        ++m;
      } while (dp::next_child(i, j, down, 1 << k));
    }
  }
};
inline const ChildCorners& child_corners_small() {
  static const ChildCorners t;
  return t;
}

// The grid of the depth-k split of (a, b, c) into G (cover_fits64 holds); returns whether some
// index saturated. The lanes' arithmetic is split_grid_x8's.
// z16, y16 (when not null; used for k <= 2, at most 16 grid vertices): the indices of grid vertices
// 0..15 as sixteen int32 lanes, handed over in registers. Read back from G.NZ, G.NY by one 64-byte
// load, they came from two 32-byte stores just made, which the store buffer cannot forward to a
// wider load: perf put 15 % of split_triangle_lanes's samples on that stall (round 10).
PTP_AVX512 inline bool grid_lanes_x8(const dp::VertexState& a, const dp::VertexState& b, const dp::VertexState& c,
                                     int k, GridLanes& G, __m512i* z16 = nullptr, __m512i* y16 = nullptr) {
  using namespace dp;
  const int32_t* ti = G.gc->i[k].data();
  const int32_t* tj = G.gc->j[k].data();
  const int count = grid_vertex_count(k);
  const __m512i sat = _mm512_set1_epi64(INDEX_SAT);
  __mmask8 saturated = 0;
  for (int q0 = 0; q0 < count; q0 += 8) {
    const Avx512GridPoints p = avx512_grid_points(a, b, c, k, ti + q0, tj + q0);
    __m512i n_z = p.n_z, n_y = p.n_y;
    __mmask8 fix = p.fix;
    _mm512_storeu_si512(G.L.data() + q0, p.l);
    _mm512_storeu_si512(G.DZ.data() + q0, p.d_z);
    _mm512_storeu_si512(G.DY.data() + q0, p.d_y);
    const __mmask8 live = count - q0 < 8 ? __mmask8((1u << (count - q0)) - 1u) : __mmask8(0xff);
    fix &= live;
    if (__builtin_expect(fix != 0, 0)) {  // near an integer: the scalar form decides
      alignas(64) int64_t NZ[8], NY[8];
      _mm512_store_si512(NZ, n_z);
      _mm512_store_si512(NY, n_y);
      for (int e = 0; e < 8; ++e)
        if ((fix >> e) & 1) {
          VertexState u{};
          u.l = G.L[std::size_t(q0 + e)];
          u.d_z = G.DZ[std::size_t(q0 + e)];
          u.d_y = G.DY[std::size_t(q0 + e)];
          const VertexIndex x = ray_index(u);
          NZ[e] = x.n_z;
          NY[e] = x.n_y;
        }
      n_z = _mm512_load_si512(NZ);
      n_y = _mm512_load_si512(NY);
    }
    const __m256i z32 = _mm512_cvtepi64_epi32(n_z), y32 = _mm512_cvtepi64_epi32(n_y);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(G.NZ.data() + q0), z32);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(G.NY.data() + q0), y32);
    if (z16 && q0 < 16) {
      if (q0 == 0) {
        *z16 = _mm512_zextsi256_si512(z32);
        *y16 = _mm512_zextsi256_si512(y32);
      } else {
        *z16 = _mm512_inserti64x4(*z16, z32, 1);
        *y16 = _mm512_inserti64x4(*y16, y32, 1);
      }
    }
    saturated |= live & (_mm512_cmpge_epi64_mask(_mm512_abs_epi64(n_z), sat) |
                         _mm512_cmpge_epi64_mask(_mm512_abs_epi64(n_y), sat));
  }
  return saturated != 0;
}

// Eq. (7) for sixteen children with corners (a, b, c): its z half and y half from the index lanes.
PTP_AVX512 inline __mmask16 fact_x16(__m512i za, __m512i zb, __m512i zc, __m512i ya, __m512i yb, __m512i yc) {
  return __mmask16((_mm512_cmpneq_epi32_mask(za, zb) | _mm512_cmpneq_epi32_mask(za, zc)) &
                   (_mm512_cmpneq_epi32_mask(ya, yb) | _mm512_cmpneq_epi32_mask(ya, yc)));
}

// Stages 3-5 of a child that meets eq. (7), corners p0, p1, p2 of the grid: emit_triangle from
// the fact on.
template <class Sink>
PTP_HOT void emit_child_lanes(const dp::FrameRegs& g, const dp::VertexState& a, const dp::VertexState& b,
                              const dp::VertexState& c, int k, const GridLanes& G, int p0, int p1, int p2,
                              dp::LazyNormal& normal, dp::Counters& n, Sink& sink) {
  using namespace dp;
  const std::size_t q0 = std::size_t(p0), q1 = std::size_t(p1), q2 = std::size_t(p2);
  const VertexIndex i0{G.NZ[q0], G.NY[q0]}, i1{G.NZ[q1], G.NY[q1]}, i2{G.NZ[q2], G.NY[q2]};
  const VertexIndex ray = ray_of(i0, i1, i2);
  uint32_t addr;
  if (!fb_address(g, ray, &addr)) { ++n.off_screen; return; }
  if (g.coverage_exact) {
    const auto frac = [&](std::size_t q, const VertexIndex& x) {
      VertexState u{};
      u.l = G.L[q];
      u.d_z = G.DZ[q];
      u.d_y = G.DY[q];
      return vertex_frac(u, x);
    };
    if (!claims(g, i0, i1, i2, frac(q0, i0), frac(q1, i1), frac(q2, i2), ray)) { ++n.exact_rejected; return; }
  }
  // nearest_vertex on the children's l (L >> k, see the top), ties to the earlier corner
  const int64_t l0 = G.L[q0] >> k, l1 = G.L[q1] >> k, l2 = G.L[q2] >> k;
  std::size_t qm = q0;
  int64_t lm = l0;
  if (l1 < lm) { qm = q1; lm = l1; }
  if (l2 < lm) qm = q2;
  VertexState s;
  child_vertex(a, b, c, G.gc->i[k][qm], G.gc->j[k][qm], k, s);
  bool tsat;
  const uint32_t t = t_param(s, g.t_shift, &tsat);
  if (tsat) ++n.t_saturations;
  ++n.hits;
  n.normals_coded += normal.code == 0;
  if constexpr (HasProbe<Sink>::value) sink.probe(s);
  sink(addr, fb_key(t, normal.get()));
}

// split_triangle for a split on the 64-bit path, in lanes (the caller has checked cover_fits64
// and the CPU). scratch.idx is used only to count the saturated children (count_saturated_children).
template <class Sink>
PTP_AVX512 __attribute__((noinline)) void split_triangle_lanes(const dp::FrameRegs& g, const dp::VertexState& sa,
                                                               const dp::VertexState& sb, const dp::VertexState& sc,
                                                               int k, dp::LazyNormal& code, GridLanes& G,
                                                               dp::SplitScratch& scratch, dp::Counters& n,
                                                               Sink& sink) {
  using namespace dp;
  ++n.triangles_split;
  if (k > n.max_depth) n.max_depth = k;
  const int nn = 1 << k;
  __m512i z16 = _mm512_setzero_si512(), y16 = _mm512_setzero_si512();
  const bool grid_saturated = grid_lanes_x8(sa, sb, sc, k, G, k <= 2 ? &z16 : nullptr, k <= 2 ? &y16 : nullptr);
  const int count = grid_vertex_count(k);
  n.vertices_stage1 += uint64_t(count);
  n.split_vertices += uint64_t(count);
  n.split_children += uint64_t(child_count(k));
  const int32_t* NZ = G.NZ.data();
  const int32_t* NY = G.NY.data();
  if (k <= 2) {
    const ChildCorners& t = child_corners_small();
    const __m512i z = z16, y = y16;  // (lanes past the grid's count are not read by a live child)
    const __m512i s0 = _mm512_load_si512(t.c[k][0]), s1 = _mm512_load_si512(t.c[k][1]),
                  s2 = _mm512_load_si512(t.c[k][2]);
    const uint32_t live = k == 1 ? 0xfu : 0xffffu;
    uint32_t hit = live & fact_x16(_mm512_permutexvar_epi32(s0, z), _mm512_permutexvar_epi32(s1, z),
                                   _mm512_permutexvar_epi32(s2, z), _mm512_permutexvar_epi32(s0, y),
                                   _mm512_permutexvar_epi32(s1, y), _mm512_permutexvar_epi32(s2, y));
    for (; hit; hit &= hit - 1) {
      const int m = __builtin_ctz(hit);
      emit_child_lanes(g, sa, sb, sc, k, G, t.c[k][0][m], t.c[k][1][m], t.c[k][2][m], code, n, sink);
    }
  } else {
    // row j: up children (i, j) on (s + i, s + i + 1, r + i), i < nn - j; down children on
    // (s + i + 1, r + i + 1, r + i), i < nn - j - 1; s, r the first grid numbers of rows j, j + 1
    for (int j = 0; j < nn; ++j) {
      const int s = grid_vertex(0, j, k), r = grid_vertex(0, j + 1, k), ups = nn - j;
      for (int i0 = 0; i0 < ups; i0 += 16) {
        const int32_t *zs = NZ + s + i0, *zr = NZ + r + i0, *ys = NY + s + i0, *yr = NY + r + i0;
        const __m512i za = _mm512_loadu_si512(zs), zb = _mm512_loadu_si512(zs + 1), zc = _mm512_loadu_si512(zr),
                      zd = _mm512_loadu_si512(zr + 1);
        const __m512i ya = _mm512_loadu_si512(ys), yb = _mm512_loadu_si512(ys + 1), yc = _mm512_loadu_si512(yr),
                      yd = _mm512_loadu_si512(yr + 1);
        const int left = ups - i0;
        const uint32_t live_up = left >= 16 ? 0xffffu : (1u << left) - 1u;
        const uint32_t live_dn = left > 16 ? 0xffffu : (1u << (left - 1)) - 1u;
        const uint32_t up = live_up & fact_x16(za, zb, zc, ya, yb, yc);
        const uint32_t dn = live_dn & fact_x16(zb, zd, zc, yb, yd, yc);
        for (uint32_t m = up | dn; m; m &= m - 1) {
          const int e = __builtin_ctz(m), i = s + i0 + e, ir = r + i0 + e;
          if ((up >> e) & 1) emit_child_lanes(g, sa, sb, sc, k, G, i, i + 1, ir, code, n, sink);
          if ((dn >> e) & 1) emit_child_lanes(g, sa, sb, sc, k, G, i + 1, ir + 1, ir, code, n, sink);
        }
      }
    }
  }
  if (__builtin_expect(grid_saturated, 0)) {  // rare: the records count_saturated_children reads
    for (int q = 0; q < count; ++q) scratch.idx[std::size_t(q)] = VertexIndex{NZ[q], NY[q]};
    n.index_saturations += count_saturated_children(scratch, k);
  }
}
#endif

// dp::process_tri with the split above where it applies (simd: the CPU has AVX-512, PTP_SIMD not
// 0; the 64-bit path); every other split is dp::split_triangle.
template <class Sink>
PTP_HOT void process_tri_lanes(const dp::FrameRegs& g, const dp::TripleVertex& a, const dp::TripleVertex& b,
                               const dp::TripleVertex& c, GridLanes& G, dp::SplitScratch& scratch, dp::Counters& n,
                               Sink& sink, bool simd) {
  dp::process_triangle_split(g, a.v, b.v, c.v, a.s, b.s, c.s, a.idx, b.idx, c.idx, n, sink,
                             a.saturated | b.saturated | c.saturated, [&](int k, dp::LazyNormal& code) {
#ifdef PTP_VERTEX_AVX512
                               if (simd && dp::cover_fits64(a.s, b.s, c.s, k)) {
                                 split_triangle_lanes(g, a.s, b.s, c.s, k, code, G, scratch, n, sink);
                                 return;
                               }
#endif
                               dp::split_triangle(g, a.s, b.s, c.s, k, code, scratch, n, sink, simd);
                             });
}

}  // namespace ptp::fast
