#pragma once
// The special processor's arithmetic (paper eqs. 4, 6, 7, 8, 9, 10, 13, 14), bit-accurate, as pure
// functions on integers. No SystemC, no floating point in any value that reaches the frame
// buffer: the fast model, the TLM model and the SystemC modules call exactly these functions.
// Formats: formats.hpp. Conventions (axes, ray numbering, addressing, depth rule): docs/.
#include <cstdint>

#include "hw/datapath/formats.hpp"

namespace ptp::dp {

// ----------------------------------------------------------------------------------------------
// Per-frame registers, written by the host once per frame (the paper's "one set of transforms per
// frame": only h and the normals of α, β and ε are brought into object coordinates).
struct FrameRegs {
  int64_t h[3] = {0, 0, 0};     // eye point, format H
  int64_t n_z[3] = {0, 0, 0};   // normal of β / p_sub, format PLANE
  int64_t n_y[3] = {0, 0, 0};   // normal of α / p_sub, format PLANE
  int64_t f[3] = {0, 0, 0};     // normal of ε (viewing direction), format SCREEN
  int64_t l_near = 1;           // vertices with l < l_near cull their triangle (format D, > 0)
  int32_t half_w = 0;           // W*S/2: sub-sample columns either side of the axis
  int32_t half_h = 0;           // H*S/2
  int32_t t_shift = 0;          // t register shift (format T)
  int32_t k_max = 0;            // deepest split (<= K_MAX_LIMIT)
  int32_t coverage_exact = 0;   // coverage mode: 0 = the paper's bounding-box test (eq. 7, `--coverage
                                // bbox`), 1 = the exact edge test on the eq. (8) ray (`--coverage exact`)
};

// Stage 1 result for one vertex: r = V - h and the scaled distances.
struct VertexState {
  int64_t r[3];  // format R
  int64_t l;     // l / p_sub = e, the distance to the plane through h parallel to ε (format D)
  int64_t d_z;   // signed distance to β, / p_sub (format D)
  int64_t d_y;   // signed distance to α, / p_sub (format D)
};

// Ray indices of a vertex (eqs. 4, 6), saturated to ±INDEX_SAT.
struct VertexIndex {
  int32_t n_z;
  int32_t n_y;
};

// ---- Stage 1: l, d_z, d_y (Fig. 3 block 1) ----------------------------------------------------
// (Fills s in place: building a temporary and copying it costs the fast model a store-forwarding
// stall per vertex.)
PTP_HOT void stage1(const FrameRegs& g, const int32_t v[3], VertexState& s) {
  // (a multiply, not a shift: a left shift of a negative value is undefined before C++20; the
  // compiler emits the same shift)
  constexpr int64_t ONE = int64_t(1) << R_FRAC;
  const int64_t r0 = int64_t(v[0]) * ONE - g.h[0];
  const int64_t r1 = int64_t(v[1]) * ONE - g.h[1];
  const int64_t r2 = int64_t(v[2]) * ONE - g.h[2];
  s.r[0] = r0;
  s.r[1] = r1;
  s.r[2] = r2;
  s.d_z = r0 * g.n_z[0] + r1 * g.n_z[1] + r2 * g.n_z[2];
  s.d_y = r0 * g.n_y[0] + r1 * g.n_y[1] + r2 * g.n_y[2];
  s.l = (r0 * g.f[0] + r1 * g.f[1] + r2 * g.f[2]) >> L_SHIFT;
}
inline VertexState stage1(const FrameRegs& g, const int32_t v[3]) {
  VertexState s;
  stage1(g, v, s);
  return s;
}

// ---- Eqs. (4), (6): N = ceil((d + 0.5 l) / l) = ceil((2d + l) / 2l), l > 0 ---------------------
// Exact integer ceiling division with saturation to ±INDEX_SAT (both axes share the divisor 2l).
// In hardware: a divider with a 16-bit quotient and a saturate flag. Here the quotient is
// estimated in double (one reciprocal per vertex, one multiply per axis); the estimate's error is
// below 2e-11, so whenever its fraction is farther than 1e-9 from an integer the ceiling is
// certain, and otherwise exact integer products decide. The result is the exact integer ceiling
// (tests/test_datapath.cpp checks 10^6 cases against plain integer division).
PTP_HOT int64_t exact_ceil_near(int64_t q, int64_t a, int64_t b) {
  while (q * b < a) ++q;         // q >= a/b
  while ((q - 1) * b >= a) --q;  // q - 1 < a/b
  return q;
}

// One quotient, given the reciprocal of b. precondition: b > 0, |a| < 2^62, b < 2^47
PTP_HOT int32_t ceil_div_sat_inv(int64_t a, int64_t b, double inv_b) {
  constexpr double LIM = double(INDEX_SAT) + 2.0;
  constexpr double OFFSET = 65536.0;  // > LIM: makes the estimate positive, so trunc = floor
  constexpr double EPS = 1e-9;        // far above the estimate's error
  double x = double(a) * inv_b;       // relative error < 4 * 2^-53: absolute < 2e-11 here
  x = x < -LIM ? -LIM : (x > LIM ? LIM : x);
  const double xo = x + OFFSET;       // exact to < 2e-11 + 2^-37
  const int64_t fl = int64_t(xo);
  const double fr = xo - double(fl);  // in [0, 1)
  int64_t q = fl - int64_t(OFFSET) + (fr > 0.0);
  if (__builtin_expect(!(fr > EPS && fr < 1.0 - EPS) && x > -LIM && x < LIM, 0))
    q = exact_ceil_near(q, a, b);  // x is within EPS of an integer: exact products decide
  q = q > INDEX_SAT ? INDEX_SAT : q;
  q = q < -INDEX_SAT ? -INDEX_SAT : q;
  return int32_t(q);
}

inline int32_t ceil_div_sat(int64_t a, int64_t b) { return ceil_div_sat_inv(a, b, 1.0 / double(b)); }

PTP_HOT VertexIndex ray_index(const VertexState& s) {
  const int64_t b = 2 * s.l;
  const double inv_b = 1.0 / double(b);  // shared by both axes
  return {ceil_div_sat_inv(2 * s.d_z + s.l, b, inv_b), ceil_div_sat_inv(2 * s.d_y + s.l, b, inv_b)};
}

// A ray index saturated at +-INDEX_SAT (an add per component, a max, an unsigned compare). The
// screen lies inside (-INDEX_SAT, INDEX_SAT) with an index to spare, so a saturation never
// changes eq. (7), eq. (8) or the address (docs/robustness.md); it is counted, as stage "index",
// for every (child) triangle that meets the intersection fact with one.
PTP_HOT bool index_saturated(const VertexIndex& x) {
  constexpr uint32_t SPAN = 2 * uint32_t(INDEX_SAT) - 1;
  const uint32_t z = uint32_t(x.n_z + INDEX_SAT - 1), y = uint32_t(x.n_y + INDEX_SAT - 1);
  return (z > y ? z : y) >= SPAN;  // branch-free: a max and a compare
}
PTP_HOT bool index_saturated(const VertexIndex& a, const VertexIndex& b, const VertexIndex& c) {
  return index_saturated(a) || index_saturated(b) || index_saturated(c);
}

// ---- Eq. (13): the Sierpinski split depth -----------------------------------------------------
// Δd_max = max |d_i - d_j| over both axes; the triangle is split while Δd_max ≥ l_vm, and each
// level halves Δd_max, so the depth is the smallest k with (Δd_max >> k) < l_vm, capped at k_max.
// l_vm is the l of the vertex nearest the screen (the smallest l). Returns k; *limited is set when
// k_max stopped the split early.
PTP_HOT int64_t abs64(int64_t x) { return x < 0 ? -x : x; }
PTP_HOT int64_t max64(int64_t a, int64_t b) { return a > b ? a : b; }
PTP_HOT int64_t min64(int64_t a, int64_t b) { return a < b ? a : b; }

PTP_HOT int64_t delta_d_max(const VertexState& a, const VertexState& b, const VertexState& c) {
  // max over pairs of |d_i - d_j| is max(d) - min(d), per axis
  const int64_t z = max64(a.d_z, max64(b.d_z, c.d_z)) - min64(a.d_z, min64(b.d_z, c.d_z));
  const int64_t y = max64(a.d_y, max64(b.d_y, c.d_y)) - min64(a.d_y, min64(b.d_y, c.d_y));
  return max64(z, y);
}

// The split measure (issue 13; docs/accuracy.md "No lost sample" proves it). A (child) triangle
// claims every ray it should by eqs. (7), (8) exactly when its half-open box [min N, max N) holds
// at most one ray per axis, i.e. max N - min N <= 1 on both axes (span_one). Eq. (13)'s Δd_max
// bounds lateral distances, not projections, so a child may still span two rays. Therefore:
//   - the parent spans at most one ray per axis: eq. (13) as the paper has it (the children lie
//     inside the parent's box, so they cannot span two rays either);
//   - otherwise the measure M = max over axes of (Δd + X·Δl), X = max(max N, 2 - min N) >= |d/l|
//     of every vertex and Δl = max l - min l: a child of a depth-k split then projects to less
//     than M / (2^k l_vm) samples, so M < 2^k l_vm makes every child span at most one ray.
// The depth is the smallest k with (measure >> k) < l_vm (split_depth). One multiplier X·Δl
// (17 x 45 bits) and two index compares beside eq. (13)'s subtractors.
PTP_HOT bool span_one(const VertexIndex& a, const VertexIndex& b, const VertexIndex& c) {
  const int32_t z0 = a.n_z < b.n_z ? a.n_z : b.n_z, z1 = a.n_z < b.n_z ? b.n_z : a.n_z;
  const int32_t y0 = a.n_y < b.n_y ? a.n_y : b.n_y, y1 = a.n_y < b.n_y ? b.n_y : a.n_y;
  const int32_t zmin = z0 < c.n_z ? z0 : c.n_z, zmax = z1 > c.n_z ? z1 : c.n_z;
  const int32_t ymin = y0 < c.n_y ? y0 : c.n_y, ymax = y1 > c.n_y ? y1 : c.n_y;
  return zmax - zmin <= 1 && ymax - ymin <= 1;
}

PTP_HOT int64_t axis_measure(int64_t da, int64_t db, int64_t dc, int32_t na, int32_t nb, int32_t nc,
                             int64_t dl) {
  const int64_t dd = max64(da, max64(db, dc)) - min64(da, min64(db, dc));
  const int64_t nmax = max64(na, max64(nb, nc)), nmin = min64(na, min64(nb, nc));
  const int64_t x = max64(nmax, 2 - nmin);  // >= |d/l| of each vertex: x_i lies in (N_i - 1.5, N_i - 0.5]
  return dd + x * dl;                       // < 2^60 + 2^15 * 2^45 < 2^61
}

PTP_HOT int64_t split_measure(const VertexState& a, const VertexState& b, const VertexState& c,
                              const VertexIndex& ia, const VertexIndex& ib, const VertexIndex& ic) {
  int64_t m;  // (one return at the end: the synthesizer takes no code after a return)
  if (span_one(ia, ib, ic)) {
    m = delta_d_max(a, b, c);
  } else {
    const int64_t dl = max64(a.l, max64(b.l, c.l)) - min64(a.l, min64(b.l, c.l));
    m = max64(axis_measure(a.d_z, b.d_z, c.d_z, ia.n_z, ib.n_z, ic.n_z, dl),
              axis_measure(a.d_y, b.d_y, c.d_y, ia.n_y, ib.n_y, ic.n_y, dl));
  }
  return m;
}

PTP_HOT int split_depth(int64_t delta_d, int64_t l_vm, int k_max, bool* limited) {
  int k = 0;
  while (k < k_max && (delta_d >> k) >= l_vm) ++k;
  *limited = (k == k_max) && k_max > 0 && (delta_d >> k) >= l_vm;
  return k;
}

// ---- Eq. (14): a child vertex of the depth-k split --------------------------------------------
// The split to depth k places child vertices on the barycentric grid (i, j), i + j <= 2^k, of the
// parent (a, b, c): value = floor((a (n - i - j) + b i + c j) / n), n = 2^k. For k = 1 this is
// eq. (14)'s midpoint mean; deeper levels are the same means composed, rounded once (floor).
// r and l are interpolated here (d_z, d_y unrounded by child_index_with): adds and shifts with constant weights.
// Written as a + floor(((b - a) i + (c - a) j) / n), which is the same number (a n / n = a) and
// keeps the products small: the differences across one triangle are what the splitter scales.
PTP_HOT int64_t bary(int64_t a, int64_t b, int64_t c, int i, int j, int k) {
  const int64_t db = b - a, dc = c - a;  // |a|, |b|, |c| < 2^61: no overflow
  constexpr int64_t SMALL = int64_t(1) << (62 - K_MAX_LIMIT - 1);
  int64_t v;  // (one return at the end, for the synthesizer)
  if (db < SMALL && db > -SMALL && dc < SMALL && dc > -SMALL)
    v = a + ((db * i + dc * j) >> k);
  else
    v = a + int64_t((__int128(db) * i + __int128(dc) * j) >> k);
  return v;
}

// (Since issue 13 only r, for t, and l, for V_vm, come from here; d_z and d_y, whose rounding
// moved the children's edges, are left 0: the coverage values are child_index_with's.)
// (The hardware form fills s through a reference: ICSC copies a returned record with an array
// field as a whole array, which Yosys rejects, docs/hw.md finding I7.)
PTP_HOT void child_vertex(const VertexState& a, const VertexState& b, const VertexState& c, int i, int j, int k,
                          VertexState& s) {
  for (int q = 0; q < 3; ++q) s.r[q] = bary(a.r[q], b.r[q], c.r[q], i, j, k);
  s.l = bary(a.l, b.l, c.l, i, j, k);
  s.d_z = 0;
  s.d_y = 0;
}
PTP_HOT VertexState child_vertex(const VertexState& a, const VertexState& b, const VertexState& c,
                                int i, int j, int k) {
  VertexState s;
  child_vertex(a, b, c, i, j, k, s);
  return s;
}

// ---- The children's coverage: exact grid points of the parent (issue 13) -----------------------
// child_vertex rounds l, d_z, d_y once (floor), which moves the children's outer edges off the
// parent's: slivers between a split triangle and its neighbour could hold a ray. For the
// coverage decisions (eqs. 4, 6, 7, 8 and the exact test) the splitter instead keeps the k extra
// bits: D = d_a n + (d_b - d_a) i + (d_c - d_a) j and L likewise, n = 2^k, unrounded. D / L is the
// projection of the exact point of the parent's plane, so the children tile the parent exactly
// and share its edges with the neighbours (docs/accuracy.md). r, and the l that picks V_vm
// (eq. 9), stay as child_vertex makes them. Only adds and shifts; the words are k bits wider.
//
// The per-vertex position between rays, for the exact test: the remainders of eqs. (4), (6),
// rho = N b - (2d + l) in [0, b), b = 2l, when N does not saturate (a divider's by-product).
struct VertexFrac {
  int64_t rho_z, rho_y, b;
};
// For a strip vertex (l < 2^45 and |2d + l| < 2^61 by the formats: no overflow).
PTP_HOT VertexFrac vertex_frac(const VertexState& s, const VertexIndex& n) {
  const int64_t b = 2 * s.l;
  VertexFrac f;  // (a named record, finding I2)
  f.rho_z = int64_t(n.n_z) * b - (2 * s.d_z + s.l);
  f.rho_y = int64_t(n.n_y) * b - (2 * s.d_y + s.l);
  f.b = b;
  return f;
}

// ceil(a / b) saturated to ±INDEX_SAT for wide words (b > 0): the same function as ceil_div_sat.
// ceil(a/b) > SAT exactly when a > SAT b, and <= -SAT exactly when a <= -SAT b.
PTP_HOT int32_t ceil_div_sat_wide(__int128 a, __int128 b) {
  const __int128 lim = __int128(INDEX_SAT) * b;
  int32_t r;  // (one return at the end, for the synthesizer)
  if (a > lim) {
    r = INDEX_SAT;
  } else if (a <= -lim) {
    r = -INDEX_SAT;
  } else {
    __int128 q = a / b;  // truncates toward zero; |q| <= INDEX_SAT
    q += (q * b < a) ? 1 : 0;
    r = int32_t(q);
  }
  return r;
}

// The 64-bit path applies when every unrounded value keeps ceil_div_sat's preconditions
// (|2D + L| < 2^62, 2L < 2^47): max |d| << k < 2^60 and max l << k < 2^45. One compare per split.
PTP_HOT bool cover_fits64(const VertexState& a, const VertexState& b, const VertexState& c, int k) {
  const int64_t d = max64(max64(abs64(a.d_z), abs64(b.d_z)), max64(abs64(c.d_z), max64(abs64(a.d_y),
                          max64(abs64(b.d_y), abs64(c.d_y)))));
  const int64_t l = max64(a.l, max64(b.l, c.l));
  return (d >> (60 - k)) == 0 && (l >> (45 - k)) == 0;
}

PTP_HOT int64_t bary_exact64(int64_t a, int64_t b, int64_t c, int i, int j, int k) {
  return a * (int64_t(1) << k) + (b - a) * i + (c - a) * j;  // |.| < 2^60 when cover_fits64
}
PTP_HOT __int128 bary_exact(int64_t a, int64_t b, int64_t c, int i, int j, int k) {
  return __int128(a) * (int64_t(1) << k) + __int128(b - a) * i + __int128(c - a) * j;
}

// The unrounded grid point (i, j) of a depth-k split on the 64-bit path (cover_fits64): l, d_z,
// d_y scaled by 2^k (r is not needed: the divider reads l, d_z, d_y).
// (u through a reference, as child_vertex's hardware form.)
PTP_HOT void child_point64(const VertexState& a, const VertexState& b, const VertexState& c, int i, int j, int k,
                           VertexState& u) {
  u.r[0] = 0;
  u.r[1] = 0;
  u.r[2] = 0;
  u.l = bary_exact64(a.l, b.l, c.l, i, j, k);
  u.d_z = bary_exact64(a.d_z, b.d_z, c.d_z, i, j, k);
  u.d_y = bary_exact64(a.d_y, b.d_y, c.d_y, i, j, k);
}
PTP_HOT VertexState child_point64(const VertexState& a, const VertexState& b, const VertexState& c, int i, int j,
                                  int k) {
  VertexState u;
  child_point64(a, b, c, i, j, k, u);
  return u;
}
// Indices and remainders of grid point (i, j) on the wide path (!cover_fits64: 128-bit words).
PTP_HOT VertexIndex child_index_wide(const VertexState& a, const VertexState& b, const VertexState& c, int i, int j,
                                     int k, VertexFrac& f) {
  const __int128 l = bary_exact(a.l, b.l, c.l, i, j, k);  // < 2^53
  const __int128 az = 2 * bary_exact(a.d_z, b.d_z, c.d_z, i, j, k) + l;
  const __int128 ay = 2 * bary_exact(a.d_y, b.d_y, c.d_y, i, j, k) + l;
  VertexIndex n;  // (named records: the synthesizer takes no list initialiser)
  n.n_z = ceil_div_sat_wide(az, 2 * l);
  n.n_y = ceil_div_sat_wide(ay, 2 * l);
  f.rho_z = int64_t(__int128(n.n_z) * (2 * l) - az);
  f.rho_y = int64_t(__int128(n.n_y) * (2 * l) - ay);
  f.b = int64_t(2 * l);
  return n;
}

// Ray indices (and, when frac is given, the remainders) of grid vertex (i, j) of a depth-k split.
// `ceil_index` is the index divider (ray_index: the software form); the hardware form is
// child_index_hw (hw_forms.hpp), the same composition with ray_index_hw.
template <class Divider>
PTP_HOT VertexIndex child_index_with(const VertexState& a, const VertexState& b, const VertexState& c, int i, int j,
                                     int k, bool fits64, VertexFrac* frac, Divider ceil_index) {
  if (fits64) {
    const VertexState u = child_point64(a, b, c, i, j, k);
    const VertexIndex n = ceil_index(u);
    if (frac) *frac = vertex_frac(u, n);
    return n;
  }
  VertexFrac f;
  const VertexIndex n = child_index_wide(a, b, c, i, j, k, f);
  if (frac) *frac = f;
  return n;
}

// ---- Exact coverage (`--coverage exact`, issue 13) ---------------------------------------------
// A (child) triangle whose box spans at most one ray per axis has one candidate, the eq. (8) ray
// p. It passes through the triangle T under the tie rule "p belongs to T when p + ε(1, δ) lies in
// T for all small ε > 0, δ infinitesimally smaller" (ties go to the triangle on the +Z side, on a
// horizontal edge to the one on the +Y side): a ray on an edge shared by two triangles is then
// claimed exactly once, a ray on a shared vertex by exactly one triangle of the fan.
// With a_q = (p - V_q) = (A_q, B_q) / b_q, A_q = rho_z - b_q (N_z,q - N_z(p)) (the remainder, or
// the remainder less b: |A_q| <= b_q < 2^54), the edge function of edge q -> q' at p has the sign
// of A_q B_q' - A_q' B_q (two 54 x 54 products). Inside: all nonzero edge signs equal (that sign
// is the projected winding); an edge through p (sign 0) admits p only if (1, δ) points into T:
// with e = V_q' - V_q, s (-e_y) > 0, or e_y = 0 and s e_x > 0 (two more products, only on a tie).
// precondition: span_one of the three indices, p = ray_of, no index saturated.
PTP_HOT int sign128(__int128 x) { return (x > 0) - (x < 0); }

// (The three vertices by reference and one return at the end: what the synthesizer takes, docs/hw.md;
// the pointer forms below are the software callers'.)
PTP_HOT bool covers_exact(const VertexIndex& n0, const VertexIndex& n1, const VertexIndex& n2, const VertexFrac& f0,
                          const VertexFrac& f1, const VertexFrac& f2, const VertexIndex& p) {
  __int128 A[3], B[3], W[3];
  A[0] = __int128(f0.rho_z) - __int128(f0.b) * (n0.n_z - p.n_z);
  B[0] = __int128(f0.rho_y) - __int128(f0.b) * (n0.n_y - p.n_y);
  W[0] = f0.b;
  A[1] = __int128(f1.rho_z) - __int128(f1.b) * (n1.n_z - p.n_z);
  B[1] = __int128(f1.rho_y) - __int128(f1.b) * (n1.n_y - p.n_y);
  W[1] = f1.b;
  A[2] = __int128(f2.rho_z) - __int128(f2.b) * (n2.n_z - p.n_z);
  B[2] = __int128(f2.rho_y) - __int128(f2.b) * (n2.n_y - p.n_y);
  W[2] = f2.b;
  int e[3];
  int s = 0;
  bool outside = false;
  for (int q = 0; q < 3; ++q) {
    const int r = q == 2 ? 0 : q + 1;
    e[q] = sign128(A[q] * B[r] - A[r] * B[q]);
    outside = outside || (e[q] != 0 && s != 0 && e[q] != s);
    s = s == 0 ? e[q] : s;
  }
  bool ok = !outside && s != 0;  // outside, or p on all three edge lines (zero area): not claimed
  for (int q = 0; q < 3; ++q) {
    const int r = q == 2 ? 0 : q + 1;
    if (e[q] == 0) {  // p on the line of edge q -> r: e = V_r - V_q = a_q - a_r
      const int ey = sign128(B[q] * W[r] - B[r] * W[q]);
      const int ex = sign128(A[q] * W[r] - A[r] * W[q]);
      ok = ok && (s * -ey > 0 || (ey == 0 && s * ex > 0));
    }
  }
  return ok;
}
PTP_HOT bool covers_exact(const VertexIndex* n[3], const VertexFrac* f[3], const VertexIndex& p) {
  return covers_exact(*n[0], *n[1], *n[2], *f[0], *f[1], *f[2], p);
}

// The claim of one (child) triangle once eq. (7) holds and its eq. (8) ray p is on screen: the
// bounding-box test claims p; the exact mode claims it only if p passes through the triangle.
// A box spanning more than one ray per axis (a split stopped by k_max, or a saturated index) has
// no single candidate: there the exact mode keeps the box's claim (counted as split_limited).
PTP_HOT bool claims(const FrameRegs& g, const VertexIndex& n0, const VertexIndex& n1, const VertexIndex& n2,
                    const VertexFrac& f0, const VertexFrac& f1, const VertexFrac& f2, const VertexIndex& p) {
  bool c = true;
  if (g.coverage_exact && span_one(n0, n1, n2)) c = covers_exact(n0, n1, n2, f0, f1, f2, p);
  return c;
}
PTP_HOT bool claims(const FrameRegs& g, const VertexIndex* n[3], const VertexFrac* f[3], const VertexIndex& p) {
  return claims(g, *n[0], *n[1], *n[2], *f[0], *f[1], *f[2], p);
}

// Child triangles of a depth-k split, as corner indices into the barycentric vertex grid.
// Vertex (i, j) has grid number grid_vertex(i, j, k). Child m < 4^k: the "up" children
// (i,j)(i+1,j)(i,j+1) first, then the "down" children (i+1,j)(i+1,j+1)(i,j+1); all keep the
// parent's winding. There are K = 4^k children on V = (2^k+1)(2^k+2)/2 vertices.
inline int grid_vertex(int i, int j, int k) {
  const int n = 1 << k;
  // rows of constant j hold n + 1 - j vertices
  return j * (n + 1) - (j * (j - 1)) / 2 + i;
}
inline int grid_vertex_count(int k) { return ((1 << k) + 1) * ((1 << k) + 2) / 2; }

// Child (i, j, down) of a depth-k split as its three grid corners (ci[q], cj[q]), in the parent's
// winding: up (i,j)(i+1,j)(i,j+1), down (i+1,j)(i+1,j+1)(i,j+1). The SystemC splitter walks the
// children with next_child in the order split_triangle emits them (rows j = 0.., in a row up
// then down).
PTP_HOT void child_corners(int i, int j, bool down, int ci[3], int cj[3]) {
  ci[0] = down ? i + 1 : i;
  cj[0] = j;
  ci[1] = i + 1;
  cj[1] = down ? j + 1 : j;
  ci[2] = i;
  cj[2] = j + 1;
}
// The child after (i, j, down) on a grid of n = 2^k rows; false after the last child.
PTP_HOT bool next_child(int& i, int& j, bool& down, int n) {
  bool more = true;  // (one return at the end, for the synthesizer)
  if (!down && i + j + 1 < n) {
    down = true;
  } else {
    down = false;
    ++i;
    if (i + j >= n) {
      i = 0;
      ++j;
    }
    more = j < n;
  }
  return more;
}
inline int64_t child_count(int k) { return int64_t(1) << (2 * k); }

// ---- Eqs. (7), (8): the intersection fact and the ray ------------------------------------------
PTP_HOT bool intersects(const VertexIndex& a, const VertexIndex& b, const VertexIndex& c) {
  return (a.n_z != b.n_z || a.n_z != c.n_z) && (a.n_y != b.n_y || a.n_y != c.n_y);
}
PTP_HOT VertexIndex ray_of(const VertexIndex& a, const VertexIndex& b, const VertexIndex& c) {
  int32_t z = a.n_z < b.n_z ? a.n_z : b.n_z;
  z = z < c.n_z ? z : c.n_z;
  int32_t y = a.n_y < b.n_y ? a.n_y : b.n_y;
  y = y < c.n_y ? y : c.n_y;
  VertexIndex p;  // (a named record: the synthesizer takes no list-initialised record, finding I2)
  p.n_z = z;
  p.n_y = y;
  return p;
}

// ---- Eqs. (9), (10): t of the vertex nearest the screen ----------------------------------------
// V_vm is the vertex with the smallest l (= smallest e); ties go to the earlier vertex (a, b, c).
PTP_HOT int nearest_vertex(const VertexState& a, const VertexState& b, const VertexState& c) {
  int m = 0;
  int64_t lm = a.l;
  if (b.l < lm) { m = 1; lm = b.l; }
  if (c.l < lm) { m = 2; }
  return m;
}

// t = |r|^2 in grid units^2 from the full-precision r (Q28.4: a 66-bit sum of squares, the
// fraction truncated), >> t_shift, saturated to T_MAX.
// In two halves, a register between them in the t/normal unit (issue 14, item 3: its logic depth,
// docs/hw.md "The t/normal unit pipelined"): the three squares (full products), then their sum,
// the shift and the saturation. t_param is the two in a row.
// (The flag by reference: the synthesizer takes no `&x`, docs/hw.md finding I5; the pointer form
// is the software callers'.)
struct TSquares {
  unsigned __int128 q0 = 0, q1 = 0, q2 = 0;  // r[0]^2, r[1]^2, r[2]^2
};
PTP_HOT void t_squares(const VertexState& s, TSquares& x) {
  x.q0 = (unsigned __int128)(__int128(s.r[0]) * __int128(s.r[0]));
  x.q1 = (unsigned __int128)(__int128(s.r[1]) * __int128(s.r[1]));
  x.q2 = (unsigned __int128)(__int128(s.r[2]) * __int128(s.r[2]));
}
PTP_HOT uint32_t t_of_squares(const TSquares& x, int t_shift, bool& saturated) {
  const unsigned __int128 t = (x.q0 + x.q1 + x.q2) >> (2 * R_FRAC + t_shift);
  saturated = t > T_MAX;
  return saturated ? T_MAX : uint32_t(t);
}
inline uint32_t t_param(const VertexState& s, int t_shift, bool& saturated) {
  TSquares x;
  t_squares(s, x);
  return t_of_squares(x, t_shift, saturated);
}
inline uint32_t t_param(const VertexState& s, int t_shift, bool* saturated) { return t_param(s, t_shift, *saturated); }

// ---- The face normal (Fig. 3 "normal block") ---------------------------------------------------
// N = (b - a) x (c - a) on the grid vertices; block-normalised by a shift; packed. Returns 0 for a
// degenerate (zero-area) triangle, which is culled. (face_cross is the multiplier half, computed
// for every triangle; normal_code the shifter half, needed only for a write.)
// The number of significant bits of x (0 for 0): a priority encoder. bit_length_steps writes it as
// its six compare-and-shift steps, the form ICSC translates (it has no __builtin_clzll: it crashed on
// it, docs/hw.md); bit_length is that form under ICSC (__SC_TOOL__, which its svc_target defines) and
// one count of leading zeros for the C++ compilers (bsr, or lzcnt with -march=native; the six steps
// compile to a six-branch loop). test_datapath.cpp's "bit_length" case checks both forms equal.
inline int bit_length_steps(uint64_t x) {
  int n = 0;
  for (int i = 5; i >= 0; --i) {
    const int s = 1 << i;  // 32, 16, 8, 4, 2, 1
    if ((x >> s) != 0) {
      x >>= s;
      n += s;
    }
  }
  return n + (x != 0 ? 1 : 0);
}
inline int bit_length(uint64_t x) {
#ifdef __SC_TOOL__
  return bit_length_steps(x);
#else
  return x == 0 ? 0 : 64 - __builtin_clzll(x);
#endif
}

inline uint32_t pack_normal_component(int64_t c) { return uint32_t(c) & ((1u << NORMAL_BITS) - 1); }

struct Cross {
  int64_t n[3];
  bool zero() const { return (n[0] | n[1] | n[2]) == 0; }
};
// (x through a reference in the hardware form, as child_vertex.)
PTP_HOT void face_cross(const int32_t a[3], const int32_t b[3], const int32_t c[3], Cross& x) {
  const int64_t u0 = int64_t(b[0]) - a[0], u1 = int64_t(b[1]) - a[1], u2 = int64_t(b[2]) - a[2];
  const int64_t v0 = int64_t(c[0]) - a[0], v1 = int64_t(c[1]) - a[1], v2 = int64_t(c[2]) - a[2];
  x.n[0] = u1 * v2 - u2 * v1;
  x.n[1] = u2 * v0 - u0 * v2;
  x.n[2] = u0 * v1 - u1 * v0;
}
PTP_HOT Cross face_cross(const int32_t a[3], const int32_t b[3], const int32_t c[3]) {
  Cross x;  // (a named record: the synthesizer takes no list-initialised record, finding I2)
  face_cross(a, b, c, x);
  return x;
}
inline uint32_t normal_code(const Cross& cr) {
  // (one return at the end and no pointer: what the synthesizer takes, docs/hw.md)
  const int64_t a0 = abs64(cr.n[0]), a1 = abs64(cr.n[1]), a2 = abs64(cr.n[2]);
  const int64_t a12 = max64(a1, a2);
  const int64_t m = max64(a0, a12);
  uint32_t code = 0;  // 0 for a zero cross product; otherwise never 0: the largest component is >= 2^(B-2)
  if (m != 0) {
    const uint64_t um = uint64_t(m);
    const int shift = bit_length(um) - (NORMAL_BITS - 1);  // largest lands in [2^(B-2), 2^(B-1))
    for (int q = 0; q < 3; ++q) {
      int64_t mag = abs64(cr.n[q]);
      mag = shift >= 0 ? (mag >> shift) : (mag << -shift);
      const int64_t comp = cr.n[q] < 0 ? -mag : mag;
      code = (code << NORMAL_BITS) | pack_normal_component(comp);
    }
  }
  return code;
}
inline uint32_t face_normal_code(const int32_t a[3], const int32_t b[3], const int32_t c[3]) {
  return normal_code(face_cross(a, b, c));
}

inline void unpack_normal(uint32_t code, int32_t out[3]) {
  for (int q = 0; q < 3; ++q) {
    int32_t c = int32_t((code >> (NORMAL_BITS * (2 - q))) & ((1u << NORMAL_BITS) - 1));
    if (c & (1 << (NORMAL_BITS - 1))) c -= (1 << NORMAL_BITS);
    out[q] = c;
  }
}

// ---- Stage 5: frame-buffer addressing and the depth rule ---------------------------------------
// Ray (N_z, N_y) sits at (N_z - 0.5, N_y - 0.5) sub-pixels from the viewing axis (Z right, Y up).
// Column = N_z - 1 + W_s/2 (left to right), row = H_s/2 - N_y (top to bottom).
// A sample holds key = t << 32 | normal code; the smallest key wins (nearest t; equal t: smaller
// normal code). The rule is a minimum, so the frame buffer does not depend on arrival order.
constexpr uint64_t FB_EMPTY = ~uint64_t(0);

// (addr by reference for the synthesizer, finding I5; the pointer form for the software callers)
PTP_HOT bool fb_address(const FrameRegs& g, const VertexIndex& ray, uint32_t& addr) {
  const int64_t col = int64_t(ray.n_z) - 1 + g.half_w;
  const int64_t row = int64_t(g.half_h) - ray.n_y;
  const bool on = !(col < 0 || row < 0 || col >= 2 * int64_t(g.half_w) || row >= 2 * int64_t(g.half_h));
  if (on) addr = uint32_t(row * (2 * int64_t(g.half_w)) + col);  // (one return at the end, for the synthesizer)
  return on;
}
PTP_HOT bool fb_address(const FrameRegs& g, const VertexIndex& ray, uint32_t* addr) { return fb_address(g, ray, *addr); }
inline uint64_t fb_key(uint32_t t, uint32_t normal_code) { return (uint64_t(t) << 32) | normal_code; }
inline uint32_t fb_key_t(uint64_t key) { return uint32_t(key >> 32); }
inline uint32_t fb_key_normal(uint64_t key) { return uint32_t(key); }

}  // namespace ptp::dp
