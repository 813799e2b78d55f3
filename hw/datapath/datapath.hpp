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
  constexpr int64_t ONE = int64_t(1) << R.frac_bits;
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
// Everything (r, l, d_z, d_y) is interpolated: only adds and shifts with constant weights.
// Written as a + floor(((b - a) i + (c - a) j) / n), which is the same number (a n / n = a) and
// keeps the products small: the differences across one triangle are what the splitter scales.
PTP_HOT int64_t bary(int64_t a, int64_t b, int64_t c, int i, int j, int k) {
  const int64_t db = b - a, dc = c - a;  // |a|, |b|, |c| < 2^61: no overflow
  constexpr int64_t SMALL = int64_t(1) << (62 - K_MAX_LIMIT - 1);
  if (db < SMALL && db > -SMALL && dc < SMALL && dc > -SMALL) return a + ((db * i + dc * j) >> k);
  return a + int64_t((__int128(db) * i + __int128(dc) * j) >> k);
}

PTP_HOT VertexState child_vertex(const VertexState& a, const VertexState& b, const VertexState& c,
                                int i, int j, int k) {
  VertexState s;
  for (int q = 0; q < 3; ++q) s.r[q] = bary(a.r[q], b.r[q], c.r[q], i, j, k);
  s.l = bary(a.l, b.l, c.l, i, j, k);
  s.d_z = bary(a.d_z, b.d_z, c.d_z, i, j, k);
  s.d_y = bary(a.d_y, b.d_y, c.d_y, i, j, k);
  return s;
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
  if (!down && i + j + 1 < n) {
    down = true;
    return true;
  }
  down = false;
  ++i;
  if (i + j >= n) {
    i = 0;
    ++j;
  }
  return j < n;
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
  return {z, y};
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
inline uint32_t t_param(const VertexState& s, int t_shift, bool* saturated) {
  unsigned __int128 sum = 0;
  for (int q = 0; q < 3; ++q) sum += (unsigned __int128)(__int128(s.r[q]) * __int128(s.r[q]));
  const unsigned __int128 t = sum >> (2 * R.frac_bits + t_shift);
  *saturated = t > T_MAX;
  return *saturated ? T_MAX : uint32_t(t);
}

// ---- The face normal (Fig. 3 "normal block") ---------------------------------------------------
// N = (b - a) x (c - a) on the grid vertices; block-normalised by a shift; packed. Returns 0 for a
// degenerate (zero-area) triangle, which is culled. (face_cross is the multiplier half, computed
// for every triangle; normal_code the shifter half, needed only for a write.)
inline int bit_length(uint64_t x) { return x ? 64 - __builtin_clzll(x) : 0; }

inline uint32_t pack_normal_component(int64_t c) { return uint32_t(c) & ((1u << NORMAL_BITS) - 1); }

struct Cross {
  int64_t n[3];
  bool zero() const { return (n[0] | n[1] | n[2]) == 0; }
};
PTP_HOT Cross face_cross(const int32_t a[3], const int32_t b[3], const int32_t c[3]) {
  const int64_t u0 = int64_t(b[0]) - a[0], u1 = int64_t(b[1]) - a[1], u2 = int64_t(b[2]) - a[2];
  const int64_t v0 = int64_t(c[0]) - a[0], v1 = int64_t(c[1]) - a[1], v2 = int64_t(c[2]) - a[2];
  return {{u1 * v2 - u2 * v1, u2 * v0 - u0 * v2, u0 * v1 - u1 * v0}};
}
inline uint32_t normal_code(const Cross& cr) {
  const int64_t* n = cr.n;
  const int64_t m = max64(abs64(n[0]), max64(abs64(n[1]), abs64(n[2])));
  if (m == 0) return 0;
  const int shift = bit_length(uint64_t(m)) - (NORMAL_BITS - 1);  // largest lands in [2^(B-2), 2^(B-1))
  uint32_t code = 0;
  for (int q = 0; q < 3; ++q) {
    int64_t mag = abs64(n[q]);
    mag = shift >= 0 ? (mag >> shift) : (mag << -shift);
    const int64_t comp = n[q] < 0 ? -mag : mag;
    code = (code << NORMAL_BITS) | pack_normal_component(comp);
  }
  return code;  // never 0: the largest component is >= 2^(B-2)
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

PTP_HOT bool fb_address(const FrameRegs& g, const VertexIndex& ray, uint32_t* addr) {
  const int64_t col = int64_t(ray.n_z) - 1 + g.half_w;
  const int64_t row = int64_t(g.half_h) - ray.n_y;
  if (col < 0 || row < 0 || col >= 2 * int64_t(g.half_w) || row >= 2 * int64_t(g.half_h))
    return false;
  *addr = uint32_t(row * (2 * int64_t(g.half_w)) + col);
  return true;
}
inline uint64_t fb_key(uint32_t t, uint32_t normal_code) { return (uint64_t(t) << 32) | normal_code; }
inline uint32_t fb_key_t(uint64_t key) { return uint32_t(key >> 32); }
inline uint32_t fb_key_normal(uint64_t key) { return uint32_t(key); }

}  // namespace ptp::dp
