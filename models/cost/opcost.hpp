#pragma once
// Operation counts of the proposed pipeline (paper Table 3, eq. 21, Fig. 2) without a second copy
// of its math: every datapath function of hw/datapath has a per-call cost below (adds, multiplies,
// divides, compares, shifts — read off its source, rules in docs/opcount.md), and a frame's count
// is those costs times the event counters the processor keeps (dp::Counters).
//
// Counting rules (docs/opcount.md has the line-by-line derivation):
//   add   + and - (negations, increments and the subtract of a difference included)
//   mul   * of two non-constant operands, or by a constant that is not a power of two
//   div   / (the ceiling divisions of eqs. 4, 6)
//   cmp   <, >, <=, >=, ==, != and min / max (abs = one compare and one negation)
//   shift >> and << by any amount, and multiplies by powers of two
// Both arms of a select are counted (hardware evaluates both). Expressions of the per-frame
// registers alone (2*half_w, k_max decodes, ...) are per-frame set-up and not counted; bitwise
// logic (and, or, xor, masks, packing) is not an arithmetic operation and not counted. Where a
// function has a hardware form (hw/datapath/hw_forms.hpp) the hardware form is costed: the
// software form's double-precision estimate is a speed device computing the same integers.
#include <array>
#include <cstdint>
#include <string>

#include "hw/datapath/processor.hpp"

namespace ptp::cost {

struct Ops {
  double add = 0, mul = 0, div = 0, cmp = 0, shift = 0;
  double total() const { return add + mul + div + cmp + shift; }
  double alu() const { return add + cmp + shift; }       // Fig. 2's arithmetic-logic operations
  double mult() const { return mul + div; }              // Fig. 2's multiplicative operations
  Ops& operator+=(const Ops& o) {
    add += o.add; mul += o.mul; div += o.div; cmp += o.cmp; shift += o.shift;
    return *this;
  }
  friend Ops operator+(Ops a, const Ops& b) { return a += b; }
  friend Ops operator*(double n, const Ops& o) { return {n * o.add, n * o.mul, n * o.div, n * o.cmp, n * o.shift}; }
  bool operator==(const Ops& o) const {
    return add == o.add && mul == o.mul && div == o.div && cmp == o.cmp && shift == o.shift;
  }
};

// ---- per-call costs of the datapath functions (hw/datapath/datapath.hpp, hw_forms.hpp) --------
//                       add mul div cmp shift
// dp::stage1: r = V*2^4 - h (3 shifts, 3 subtracts); d_z, d_y, r.f: 3 mul + 2 add each; l >> 13
constexpr Ops STAGE1{9, 9, 0, 0, 4};
// dp::ray_index_hw: b = 2l (shift); 2d_z + l, 2d_y + l (shift + add each); two ceil_div_sat_hw,
// each: a < 0 (cmp), -a | a + b - 1 (3 add), lim = b*INDEX_SAT (mul), n >= lim (cmp), n / b
// (div), -q (add)
constexpr Ops RAY_INDEX{10, 2, 2, 4, 3};
// process_triangle's entry: l_vm = min of three l (2 cmp), l_vm < l_near (cmp)
constexpr Ops TRIANGLE_ENTRY{0, 0, 0, 3, 0};
// dp::delta_d_max: per axis max of 3, min of 3 (4 cmp) and their difference (add); max of axes
constexpr Ops DELTA_D_MAX{2, 0, 0, 9, 0};
// dp::span_one: per axis min and max of three N (3 cmp: the first pair's compare serves both),
// the spread (add), spread <= 1 (cmp)
constexpr Ops SPAN_ONE{2, 0, 0, 8, 0};
// dp::split_measure (eq. 13 with the issue-13 margin), both arms of its select: span_one;
// delta_d_max; Δl = max - min of three l (4 cmp, add); per axis dp::axis_measure: Δd (4 cmp, add),
// N max, N min (4 cmp), 2 - N_min (add), X = max (cmp), X·Δl (mul), Δd + X·Δl (add); the larger
// axis (cmp). As written; a splitter shares the per-axis Δd with delta_d_max and the N extremes
// with span_one (2 add and 16 cmp fewer: {9, 2, 0, 24, 0}).
constexpr Ops SPLIT_MEASURE{2 + 2 + 1 + 2 * 3, 2, 0, 8 + 9 + 4 + 2 * 9 + 1, 0};
// dp::cover_fits64 (per split): six |d| (cmp, negation each), max of six |d| and of three l
// (7 cmp), two shifts by 60 - k, 45 - k, two zero tests
constexpr Ops COVER_FITS64{6, 0, 0, 15, 2};
// dp::split_depth_hw at k_max levels: per level (Δ >> q) >= l_vm (shift, cmp) and k += go (add);
// the limited flag: (Δ >> k) >= l_vm (shift, cmp), k == k_max, k_max > 0 (2 cmp)
inline Ops split_depth_cost(int k_max) { return {double(k_max), 0, 0, double(k_max) + 3, double(k_max) + 1}; }
// dp::intersects (eq. 7): four inequalities
constexpr Ops FACT{0, 0, 0, 4, 0};
// dp::face_cross: two edges (6 sub), three 2x2 determinants (6 mul, 3 sub); Cross::zero (cmp)
constexpr Ops FACE_CROSS{9, 6, 0, 1, 0};
// dp::child_vertex: four dp::bary (r's three components for t, and l for V_vm), each: b - a,
// c - a (2 add), (b-a) i, (c-a) j (2 mul), their sum and + a (2 add), >> k (shift). (bary's range
// test picks 64- or 128-bit C++ arithmetic; a hardware splitter has one 70-bit path: not counted.)
constexpr Ops CHILD_VERTEX{16, 8, 0, 0, 4};
// dp::child_index_with's unrounded grid point (issue 13; the coverage values l, d_z, d_y, k bits
// wider): three dp::bary_exact64, each a << k (shift), b - a, c - a (2 add), ·i, ·j (2 mul), two
// sums (2 add). (Its __int128 branch, cover_fits64 false, is the same arithmetic on wider words.)
// The indices of the grid point are one ray_index_hw (RAY_INDEX).
constexpr Ops CHILD_COVER{12, 6, 0, 0, 3};
// dp::vertex_frac (exact mode; per unsplit vertex and per split grid vertex): b = 2l (shift); per
// axis N·b (mul), 2d (shift), 2d + l (add), the difference (add). (As written; the index divider's
// remainder gives the same word for a subtract.)
constexpr Ops VERTEX_FRAC{4, 2, 0, 0, 3};
// dp::claims in exact mode (per on-screen eq. 8 ray): span_one of the child's indices, then
// dp::covers_exact: per vertex and axis N_q - N_p (add), b·(that) (mul), ρ - (add): 12 add 6 mul;
// per edge A_q B_r - A_r B_q (2 mul, add), its sign (2 cmp and a subtract), the sign logic (e != 0,
// s != 0, e != s, s == 0: 4 cmp): 6 add 6 mul 18 cmp; outside or s == 0 (cmp); the tie rule, per
// edge (both arms count: in hardware the second cycle of the same multipliers, used only on a
// tie): e == 0 (cmp), e_y and e_x (2 mul, add, sign: 2 cmp and a subtract, each), s·(-e_y) > 0
// (negation, mul, cmp), e_y == 0 (cmp), s·e_x > 0 (mul, cmp): 15 add 18 mul 24 cmp.
// (bbox mode: the claim is the mode register alone, nothing counted.)
constexpr Ops COVERS_EXACT{12 + 6 + 15, 6 + 6 + 18, 0, 18 + 1 + 24, 0};
constexpr Ops CLAIM_EXACT = Ops{SPAN_ONE.add + COVERS_EXACT.add, COVERS_EXACT.mul, 0, SPAN_ONE.cmp + COVERS_EXACT.cmp, 0};
// dp::ray_of (eq. 8): minimum of three per axis
constexpr Ops RAY_OF{0, 0, 0, 4, 0};
// dp::fb_address: col = N_z - 1 + half_w (2 add), row = half_h - N_y (add), four bounds (cmp),
// row * W_s + col (mul, add)
constexpr Ops FB_ADDRESS{4, 1, 0, 4, 0};
// dp::nearest_vertex (eq. 9): two compares
constexpr Ops NEAREST_VERTEX{0, 0, 0, 2, 0};
// dp::t_param (eq. 10): three squares (mul), their sum (2 add), >> (shift), saturation (cmp)
constexpr Ops T_PARAM{2, 3, 0, 1, 1};
// the frame-buffer write (the depth rule, the sink's key < stored key): one compare
constexpr Ops FB_WRITE{0, 0, 0, 1, 0};
// dp::normal_code: |n| of 3 (3 cmp + 3 add), max of 3 (2 cmp), m == 0 (cmp), bit_length (a
// zero test and a leading-zero count: 2 cmp, 64 - clz: add), - (B-1) (add); per component: |n|
// (cmp, add), shift >= 0 (cmp), >> and << (2 shifts, the negated amount: add), sign (cmp, add
// for -mag), code << B (shift)
constexpr Ops NORMAL_CODE{14, 0, 0, 17, 9};

// ---- a frame -------------------------------------------------------------------------------------
// Counts per stage of Fig. 3. Stage 1: l, d_z, d_y of the strip vertices; stage 2: the splitter
// (per-triangle decision and the child vertices); stage 3: position indices, t and the normal;
// stage 4: the intersection fact and the ray; stage 5: the address and the depth compare.
enum Stage { ST_VERTEX, ST_SPLIT, ST_INDEX, ST_T, ST_NORMAL, ST_FACT, ST_WRITE, N_STAGES };
const char* stage_name(int s);

struct FrameOps {
  std::array<Ops, N_STAGES> stage{};
  Ops total() const;
  // The events the counts were formed from (for the report).
  uint64_t strip_vertices = 0, triangles = 0, decided = 0, fact_tests = 0, cross_products = 0,
           split_vertices = 0, fact_passes = 0, hits = 0, normals = 0;
  // splits (cover_fits64 each); exact mode: vertex_frac calls and exact claims (on-screen rays)
  uint64_t splits = 0, fracs = 0, exact_claims = 0;
};

// The counts of a frame from the processor's counters, the frame's k_max (the split-depth block
// has k_max levels) and its coverage mode (FrameRegs::coverage_exact: the remainders and the edge
// test of `--coverage exact`). Uses the counters the fast model fills (processor.hpp); throws
// ptp::Error on counters that cannot come from one frame (e.g. the cycle model's, which lack the
// extra events).
FrameOps frame_ops(const dp::Counters& c, int k_max, bool coverage_exact = false);

// ---- the paper's model (Table 3, eq. 21) -----------------------------------------------------------
// Table 3 per original vertex (l, N_z, N_y rows summed), per child vertex, the fact, t, and the
// SaarCOR steps.
constexpr Ops PAPER_VERTEX{11, 9, 2, 0, 2};
constexpr Ops PAPER_CHILD_VERTEX{5, 0, 2, 0, 5};
constexpr Ops PAPER_CMP{0, 0, 0, 4, 0};
constexpr Ops PAPER_T{2, 3, 0, 0, 0};
constexpr Ops SAARCOR_TRAV{4, 4, 0, 13, 0};
constexpr Ops SAARCOR_TRANS{9, 9, 0, 0, 0};
constexpr Ops SAARCOR_INTERS{3, 2, 1, 0, 0};

// Eq. (21a): T_scene (3 N_vertex + N_child (V - 3) + N_cmp K) + N_t T_ray R S_sub, with k the
// split depth (V, K of eq. 14) and S_sub = N_sub samples per pixel.
Ops eq21a(double t_scene, int k, double t_ray, double rays, double s_sub);
// Eq. (21b): R S_sub T_ray (2 N_trav + N_trans + 4 N_inters).
Ops eq21b(double rays, double s_sub, double t_ray);

}  // namespace ptp::cost
