#pragma once
// The strip vertices of the encoded stream: stage 1 (l, d_z, d_y) and the ray indices (eqs. 4, 6)
// of each decoded vertex. The scalar form is load_triple_vertex (stage1 and ray_index of
// datapath.hpp); the vector form, eight vertices at a time in AVX-512 lanes, performs the same
// integer operations and the same IEEE double operations in the same order per lane, so it gives
// the same numbers; a lane whose quotient estimate lies within EPS of an integer (where the scalar
// form's exact_ceil_near decides) is recomputed by the scalar form itself. Chosen at run time
// (CPUs without AVX-512 and PTP_SIMD=0 take the scalar form); tests/test_fast_passes.cpp compares
// both forms field for field on random and edge-case vertices.
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "hw/datapath/datapath.hpp"

#if defined(__x86_64__) && defined(__GNUC__)
// GCC 12's AVX-512 headers start intrinsics from a self-initialised __Y (_mm512_undefined_epi32),
// which -W(maybe-)uninitialized reports at every inlined use (-Wmaybe- in the sanitizer build); the
// warning is located in the header, so it
// is silenced for the header alone.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>
#pragma GCC diagnostic pop
#define PTP_VERTEX_AVX512 1
#endif

namespace ptp::dp {

// One strip vertex as the triangles read it.
struct TripleVertex {
  int32_t v[3];
  VertexState s;
  VertexIndex idx;
  bool saturated;  // idx saturated (the "index" overflow counter's per-vertex flag)
};

// The scalar form: stage 1, then the indices (a vertex with l < l_near culls its triangles and gets
// none).
PTP_HOT void load_triple_vertex(const FrameRegs& g, TripleVertex& out) {
  stage1(g, out.v, out.s);
  out.idx = out.s.l >= g.l_near ? ray_index(out.s) : VertexIndex{0, 0};
  out.saturated = index_saturated(out.idx);
}

#ifdef PTP_VERTEX_AVX512
#define PTP_AVX512 __attribute__((target("avx512f,avx512dq")))
// (helpers, not lambdas: a lambda does not inherit its enclosing function's target)
PTP_AVX512 inline __m512i avx512_r(const int32_t* p, int64_t h) {  // r = V * 2^4 - h
  const __m512i v = _mm512_cvtepi32_epi64(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(p)));
  return _mm512_sub_epi64(_mm512_slli_epi64(v, R.frac_bits), _mm512_set1_epi64(h));
}
PTP_AVX512 inline __m512i avx512_dot(__m512i r0, __m512i r1, __m512i r2, const int64_t* c) {
  return _mm512_add_epi64(_mm512_add_epi64(_mm512_mullo_epi64(r0, _mm512_set1_epi64(c[0])),
                                           _mm512_mullo_epi64(r1, _mm512_set1_epi64(c[1]))),
                          _mm512_mullo_epi64(r2, _mm512_set1_epi64(c[2])));
}
// ceil_div_sat_inv(2d + l, 2l, inv_b) per lane; sets the lanes whose estimate is within EPS of an
// integer (inside the clamp) in *fix.
PTP_AVX512 inline __m512i avx512_ceil_index(__m512i d, __m512i l, __m512d inv_b, __mmask8* fix) {
  constexpr double LIM = double(INDEX_SAT) + 2.0, OFFSET = 65536.0, EPS = 1e-9;
  const __m512i a = _mm512_add_epi64(_mm512_add_epi64(d, d), l);
  __m512d e = _mm512_mul_pd(_mm512_cvtepi64_pd(a), inv_b);
  const __mmask8 lo = _mm512_cmp_pd_mask(e, _mm512_set1_pd(-LIM), _CMP_LT_OQ);
  const __mmask8 hi = _mm512_cmp_pd_mask(e, _mm512_set1_pd(LIM), _CMP_GT_OQ);
  e = _mm512_mask_blend_pd(hi, e, _mm512_set1_pd(LIM));
  e = _mm512_mask_blend_pd(lo, e, _mm512_set1_pd(-LIM));
  const __m512d eo = _mm512_add_pd(e, _mm512_set1_pd(OFFSET));
  const __m512i fl = _mm512_cvttpd_epi64(eo);
  const __m512d fr = _mm512_sub_pd(eo, _mm512_cvtepi64_pd(fl));
  __m512i q = _mm512_sub_epi64(fl, _mm512_set1_epi64(int64_t(OFFSET)));
  q = _mm512_mask_add_epi64(q, _mm512_cmp_pd_mask(fr, _mm512_setzero_pd(), _CMP_GT_OQ), q, _mm512_set1_epi64(1));
  const __mmask8 sure = _mm512_cmp_pd_mask(fr, _mm512_set1_pd(EPS), _CMP_GT_OQ) &
                        _mm512_cmp_pd_mask(fr, _mm512_set1_pd(1.0 - EPS), _CMP_LT_OQ);
  const __mmask8 inside = _mm512_cmp_pd_mask(e, _mm512_set1_pd(-LIM), _CMP_GT_OQ) &
                          _mm512_cmp_pd_mask(e, _mm512_set1_pd(LIM), _CMP_LT_OQ);
  *fix = __mmask8(*fix | (~sure & inside));
  q = _mm512_min_epi64(q, _mm512_set1_epi64(INDEX_SAT));
  return _mm512_max_epi64(q, _mm512_set1_epi64(-INDEX_SAT));
}

// Stage 1 and the indices' estimate for vertices [0, 8) of x, y, z (eight readable entries each):
// r, d_z, d_y, l, and N_z, N_y where fix is clear (a set bit: near an integer, the scalar
// ray_index decides; l < l_near is not looked at here).
struct Avx512Vertices {
  __m512i r0, r1, r2, d_z, d_y, l, n_z, n_y;
  __mmask8 fix;
};
PTP_AVX512 inline Avx512Vertices avx512_vertices(const FrameRegs& g, const int32_t* x, const int32_t* y,
                                                 const int32_t* z) {
  Avx512Vertices v;
  v.r0 = avx512_r(x, g.h[0]);
  v.r1 = avx512_r(y, g.h[1]);
  v.r2 = avx512_r(z, g.h[2]);
  v.d_z = avx512_dot(v.r0, v.r1, v.r2, g.n_z);
  v.d_y = avx512_dot(v.r0, v.r1, v.r2, g.n_y);
  v.l = _mm512_srai_epi64(avx512_dot(v.r0, v.r1, v.r2, g.f), L_SHIFT);
  // ray_index: one reciprocal of b = 2l shared by both axes
  const __m512d inv_b = _mm512_div_pd(_mm512_set1_pd(1.0), _mm512_cvtepi64_pd(_mm512_add_epi64(v.l, v.l)));
  v.fix = 0;
  v.n_z = avx512_ceil_index(v.d_z, v.l, inv_b, &v.fix);
  v.n_y = avx512_ceil_index(v.d_y, v.l, inv_b, &v.fix);
  return v;
}

// The vector form for vertices [0, 8) of x, y, z (eight readable entries each); fills out[k], k < n.
PTP_AVX512 inline void load_vertices_x8(const FrameRegs& g, const int32_t* x, const int32_t* y, const int32_t* z,
                                        int n, TripleVertex* out) {
  const Avx512Vertices v = avx512_vertices(g, x, y, z);
  const __m512i r0 = v.r0, r1 = v.r1, r2 = v.r2, d_z = v.d_z, d_y = v.d_y, l = v.l, n_z = v.n_z, n_y = v.n_y;
  const __mmask8 fix = v.fix;
  alignas(64) int64_t R0[8], R1[8], R2[8], L[8], DZ[8], DY[8], NZ[8], NY[8];
  _mm512_store_si512(R0, r0);
  _mm512_store_si512(R1, r1);
  _mm512_store_si512(R2, r2);
  _mm512_store_si512(L, l);
  _mm512_store_si512(DZ, d_z);
  _mm512_store_si512(DY, d_y);
  _mm512_store_si512(NZ, n_z);
  _mm512_store_si512(NY, n_y);
  for (int k = 0; k < n; ++k) {
    TripleVertex& o = out[k];
    o.v[0] = x[k];
    o.v[1] = y[k];
    o.v[2] = z[k];
    o.s.r[0] = R0[k];
    o.s.r[1] = R1[k];
    o.s.r[2] = R2[k];
    o.s.l = L[k];
    o.s.d_z = DZ[k];
    o.s.d_y = DY[k];
    if (L[k] < g.l_near) o.idx = VertexIndex{0, 0};
    else if ((fix >> k) & 1) o.idx = ray_index(o.s);  // near an integer: the scalar form decides
    else o.idx = VertexIndex{int32_t(NZ[k]), int32_t(NY[k])};
    o.saturated = index_saturated(o.idx);
  }
}
#endif

// Whether load_strip_vertices uses the vector form: AVX-512 F and DQ on this CPU, and PTP_SIMD
// not set to 0 (the switch exists for benchmarks and tests).
inline bool vertex_simd_enabled() {
#ifdef PTP_VERTEX_AVX512
  static const bool on = [] {
    const char* e = std::getenv("PTP_SIMD");
    if (e && std::strcmp(e, "0") == 0) return false;
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq");
  }();
  return on;
#else
  return false;
#endif
}

// Vertices [0, n) of a decoded strip, positions in x, y, z, into out[0, n). The position arrays
// must hold 8 readable entries past n - 1 rounded down to a multiple of 8 (StripBuffer pads them).
inline void load_strip_vertices(const FrameRegs& g, const int32_t* x, const int32_t* y, const int32_t* z, uint32_t n,
                                TripleVertex* out, bool simd) {
#ifdef PTP_VERTEX_AVX512
  if (simd) {
    for (uint32_t i = 0; i < n; i += 8)
      load_vertices_x8(g, x + i, y + i, z + i, int(n - i < 8 ? n - i : 8), out + i);
    return;
  }
#endif
  (void)simd;
  for (uint32_t i = 0; i < n; ++i) {
    out[i].v[0] = x[i];
    out[i].v[1] = y[i];
    out[i].v[2] = z[i];
    load_triple_vertex(g, out[i]);
  }
}

}  // namespace ptp::dp
