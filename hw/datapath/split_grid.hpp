#pragma once
// The grid vertices of a depth-k Sierpinski split (split_triangle in processor.hpp): for every
// grid vertex (i, j), child_vertex's r and l (eq. 14) and child_index_with's ray indices and
// remainders (eqs. 4, 6 on the unrounded grid point). The scalar form calls those functions of
// datapath.hpp vertex by vertex; the vector form, eight grid vertices at a time in AVX-512 lanes
// (the grid flattened in grid_vertex order), performs the same integer operations (64-bit
// two's-complement products and sums, the same arithmetic shift) and, for the indices, the strip
// vertices' lane form of ceil_div_sat_inv (strip_vertex.hpp: the same IEEE double operations, a
// lane within EPS of an integer recomputed by the scalar ray_index). It covers child_index_with's
// 64-bit path (cover_fits64) and bary's small-difference path; a split outside them takes the
// scalar form whole. tests/test_fast_passes.cpp compares both forms field for field.
#include <cstdint>
#include <vector>

#include "hw/datapath/datapath.hpp"
#include "hw/datapath/strip_vertex.hpp"

namespace ptp::dp {

// The scalar form; returns whether some index saturated. frac is filled only when exact.
PTP_HOT bool split_grid_scalar(const VertexState& a, const VertexState& b, const VertexState& c, int k, bool fits,
                               bool exact, VertexState* s, VertexIndex* idx, VertexFrac* frac) {
  const int nn = 1 << k;
  bool saturated = false;
  auto divider = [](const VertexState& u) { return ray_index(u); };
  for (int j = 0; j <= nn; ++j)
    for (int i = 0; i + j <= nn; ++i) {
      const int q = grid_vertex(i, j, k);
      s[q] = child_vertex(a, b, c, i, j, k);
      idx[q] = child_index_with(a, b, c, i, j, k, fits, exact ? &frac[q] : nullptr, divider);
      saturated |= index_saturated(idx[q]);
    }
  return saturated;
}

#ifdef PTP_VERTEX_AVX512
// (i, j) of grid vertex q of a depth-k split, q in grid_vertex order, padded to a multiple of 8.
struct GridCoordinates {
  std::vector<int32_t> i[K_MAX_LIMIT + 1], j[K_MAX_LIMIT + 1];
  GridCoordinates() {
    for (int k = 0; k <= K_MAX_LIMIT; ++k) {
      const int nn = 1 << k, count = grid_vertex_count(k);
      i[k].assign(std::size_t(count + 8), 0);
      j[k].assign(std::size_t(count + 8), 0);
      for (int jj = 0; jj <= nn; ++jj)
        for (int ii = 0; ii + jj <= nn; ++ii) {
          i[k][std::size_t(grid_vertex(ii, jj, k))] = ii;
          j[k][std::size_t(grid_vertex(ii, jj, k))] = jj;
        }
    }
  }
};
inline const GridCoordinates& grid_coordinates() {
  static const GridCoordinates t;
  return t;
}

// a n + (b - a) i + (c - a) j per lane (bary_exact64), n = 2^k
PTP_AVX512 inline __m512i avx512_bary_exact(int64_t a, int64_t b, int64_t c, int k, __m512i i, __m512i j) {
  const __m512i an = _mm512_set1_epi64(int64_t(uint64_t(a) << k));
  return _mm512_add_epi64(_mm512_add_epi64(an, _mm512_mullo_epi64(_mm512_set1_epi64(b - a), i)),
                          _mm512_mullo_epi64(_mm512_set1_epi64(c - a), j));
}
// a + ((b - a) i + (c - a) j) >> k per lane (bary's small-difference path)
PTP_AVX512 inline __m512i avx512_bary(int64_t a, int64_t b, int64_t c, __m128i k, __m512i i, __m512i j) {
  const __m512i sum = _mm512_add_epi64(_mm512_mullo_epi64(_mm512_set1_epi64(b - a), i),
                                       _mm512_mullo_epi64(_mm512_set1_epi64(c - a), j));
  return _mm512_add_epi64(_mm512_set1_epi64(a), _mm512_sra_epi64(sum, k));
}

// Grid vertices q0 .. q0 + 7 of a depth-k split (ti, tj: their (i, j), GridCoordinates): the
// unrounded point (bary_exact64 of l, d_z, d_y) and the indices' estimate (avx512_ceil_index; a set
// bit of fix: near an integer, the scalar ray_index decides). Also the fast model's grid
// (models/fast/split_lanes.hpp).
struct Avx512GridPoints {
  __m512i i, j, l, d_z, d_y, n_z, n_y;
  __mmask8 fix;
};
PTP_AVX512 inline Avx512GridPoints avx512_grid_points(const VertexState& a, const VertexState& b, const VertexState& c,
                                                      int k, const int32_t* ti, const int32_t* tj) {
  Avx512GridPoints p;
  p.i = _mm512_cvtepi32_epi64(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(ti)));
  p.j = _mm512_cvtepi32_epi64(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(tj)));
  p.l = avx512_bary_exact(a.l, b.l, c.l, k, p.i, p.j);
  p.d_z = avx512_bary_exact(a.d_z, b.d_z, c.d_z, k, p.i, p.j);
  p.d_y = avx512_bary_exact(a.d_y, b.d_y, c.d_y, k, p.i, p.j);
  const __m512d inv_b = _mm512_div_pd(_mm512_set1_pd(1.0), _mm512_cvtepi64_pd(_mm512_add_epi64(p.l, p.l)));
  p.fix = 0;
  p.n_z = avx512_ceil_index(p.d_z, p.l, inv_b, &p.fix);
  p.n_y = avx512_ceil_index(p.d_y, p.l, inv_b, &p.fix);
  return p;
}

PTP_AVX512 inline bool split_grid_x8(const VertexState& a, const VertexState& b, const VertexState& c, int k,
                                     bool exact, VertexState* s, VertexIndex* idx, VertexFrac* frac) {
  const GridCoordinates& gc = grid_coordinates();
  const int32_t* ti = gc.i[k].data();
  const int32_t* tj = gc.j[k].data();
  const int count = grid_vertex_count(k);
  // bary's test, once per split: all four interpolated values on the small path
  constexpr int64_t SMALL = int64_t(1) << (62 - K_MAX_LIMIT - 1);
  const auto small = [](int64_t a, int64_t b, int64_t c) {
    const int64_t db = b - a, dc = c - a;
    return db < SMALL && db > -SMALL && dc < SMALL && dc > -SMALL;
  };
  const bool r_small = small(a.r[0], b.r[0], c.r[0]) && small(a.r[1], b.r[1], c.r[1]) &&
                       small(a.r[2], b.r[2], c.r[2]) && small(a.l, b.l, c.l);
  const __m128i kk = _mm_cvtsi32_si128(k);
  bool saturated = false;
  alignas(64) int64_t R0[8], R1[8], R2[8], LR[8], L[8], DZ[8], DY[8], NZ[8], NY[8];
  for (int q0 = 0; q0 < count; q0 += 8) {
    const Avx512GridPoints p = avx512_grid_points(a, b, c, k, ti + q0, tj + q0);
    const __m512i i = p.i, j = p.j;
    const __mmask8 fix = p.fix;
    _mm512_store_si512(NZ, p.n_z);
    _mm512_store_si512(NY, p.n_y);
    _mm512_store_si512(L, p.l);
    _mm512_store_si512(DZ, p.d_z);
    _mm512_store_si512(DY, p.d_y);
    if (r_small) {
      _mm512_store_si512(R0, avx512_bary(a.r[0], b.r[0], c.r[0], kk, i, j));
      _mm512_store_si512(R1, avx512_bary(a.r[1], b.r[1], c.r[1], kk, i, j));
      _mm512_store_si512(R2, avx512_bary(a.r[2], b.r[2], c.r[2], kk, i, j));
      _mm512_store_si512(LR, avx512_bary(a.l, b.l, c.l, kk, i, j));
    }
    const int m = count - q0 < 8 ? count - q0 : 8;
    for (int e = 0; e < m; ++e) {
      const int q = q0 + e;
      if (r_small) {
        VertexState& o = s[q];
        o.r[0] = R0[e];
        o.r[1] = R1[e];
        o.r[2] = R2[e];
        o.l = LR[e];
        o.d_z = 0;
        o.d_y = 0;
      } else {
        s[q] = child_vertex(a, b, c, ti[q], tj[q], k);
      }
      VertexState u;  // the unrounded grid point (child_index_with's u)
      u.l = L[e];
      u.d_z = DZ[e];
      u.d_y = DY[e];
      const VertexIndex x = ((fix >> e) & 1) ? ray_index(u) : VertexIndex{int32_t(NZ[e]), int32_t(NY[e])};
      idx[q] = x;
      if (exact) frac[q] = vertex_frac(u, x);
      saturated |= index_saturated(x);
    }
  }
  return saturated;
}
#endif

// All grid vertices of the depth-k split of (a, b, c) into s, idx (and frac when exact), in
// grid_vertex order; returns whether some index saturated. fits: cover_fits64(a, b, c, k).
inline bool split_grid(const VertexState& a, const VertexState& b, const VertexState& c, int k, bool fits, bool exact,
                       VertexState* s, VertexIndex* idx, VertexFrac* frac, bool simd) {
#ifdef PTP_VERTEX_AVX512
  if (simd && fits) return split_grid_x8(a, b, c, k, exact, s, idx, frac);
#endif
  (void)simd;
  return split_grid_scalar(a, b, c, k, fits, exact, s, idx, frac);
}

}  // namespace ptp::dp
