#pragma once
// Hardware forms of the three datapath functions whose software form is outside the SystemC
// synthesizable subset. Each computes the SAME function as its software twin in datapath.hpp
// (tests/test_cycle_forms.cpp checks them on >10^6 inputs each, plus the edge cases):
//
//   ceil_div_sat_hw  = ceil_div_sat     the software form estimates the quotient in double and
//                                       fixes it up with data-dependent loops (exact_ceil_near)
//   ray_index_hw     = ray_index        (eqs. 4, 6) the same two quotients, through ceil_div_sat_hw
//   split_depth_hw   = split_depth      (eq. 13) the software form loops `while (k < k_max ...)`,
//                                       a bound held in a register; here the bound is K_MAX_LIMIT
//
// Everything else the SystemC modules need is called from datapath.hpp as it is.
#include <cstdint>

#include "hw/datapath/datapath.hpp"

namespace ptp::dp {

// Eqs. (4), (6): the saturated integer ceiling of a / b. precondition: b > 0, |a| < 2^62, b < 2^47
// (what ceil_div_sat_inv requires). The quotient saturates at ±INDEX_SAT, so one compare against
// INDEX_SAT * b bounds it to 15 bits: a 15-bit-quotient divider behind a saturation compare.
// Sign handling: ceil(a/b) = floor((a + b - 1)/b) for a >= 0 and -floor(-a/b) for a < 0.
// The divider is written as what it is in hardware, INDEX_BITS - 1 = 15 restoring steps (compare
// the remainder with b << i, subtract, set quotient bit i), each a register stage when pipelined:
// `n / ub` on uint64_t made a generic synthesizer build all 64 quotient bits (docs/hw.md: 68,129
// cells and 1,137 gates deep for the pair; 22,512 and 329 in this form). Exact: n < INDEX_SAT * b
// < b * 2^15 when not saturated.
constexpr int INDEX_Q_TOP = INDEX_BITS - 2;  // the top bit of an unsaturated quotient (14)
PTP_HOT int32_t ceil_div_sat_hw(int64_t a, int64_t b) {
  const bool neg = a < 0;
  const uint64_t ub = uint64_t(b);
  const uint64_t n = neg ? uint64_t(-a) : uint64_t(a) + ub - 1;  // < 2^62 + 2^47
  const uint64_t lim = ub * uint64_t(INDEX_SAT);                  // < 2^62
  uint64_t r = n;
  uint32_t q = 0;
  for (int i = INDEX_Q_TOP; i >= 0; --i) {  // quotient bits 14 .. 0
    const uint64_t d = ub << i;                 // < 2^61
    if (r >= d) {
      r -= d;
      q |= uint32_t(1) << i;
    }
  }
  if (n >= lim) q = uint32_t(INDEX_SAT);
  return neg ? -int32_t(q) : int32_t(q);
}

PTP_HOT VertexIndex ray_index_hw(const VertexState& s) {
  const int64_t b = 2 * s.l;  // both axes share the divisor
  VertexIndex x;  // (a named record, not `return {..}`: ICSC takes no list-initialised record)
  x.n_z = ceil_div_sat_hw(2 * s.d_z + s.l, b);
  x.n_y = ceil_div_sat_hw(2 * s.d_y + s.l, b);
  return x;
}

// Indices and remainders of a split grid vertex from the unrounded grid point: dp::child_index_with
// with the hardware divider (the remainder is the divider's), written out without the divider as a
// lambda, the remainders by reference and one return (what the synthesizer takes). Always computes
// the remainders: they cost nothing beyond the divider.
PTP_HOT VertexIndex child_index_hw(const VertexState& a, const VertexState& b, const VertexState& c, int i, int j,
                                   int k, bool fits64, VertexFrac& frac) {
  VertexIndex n;
  if (fits64) {
    VertexState u;
    child_point64(a, b, c, i, j, k, u);
    n = ray_index_hw(u);
    frac = vertex_frac(u, n);
  } else {
    n = child_index_wide(a, b, c, i, j, k, frac);
  }
  return n;
}

// Eq. (13): the smallest k with (delta_d >> k) < l_vm, capped at k_max. precondition:
// 0 <= k_max <= K_MAX_LIMIT (the frame set-up's bound on the register). In RTL: K_MAX_LIMIT
// shifted compares side by side and a priority encoder.
// (limited by reference: the synthesizer takes no `&x`, docs/hw.md finding I5.)
PTP_HOT int split_depth_hw(int64_t delta_d, int64_t l_vm, int k_max, bool& limited) {
  int k = 0;
  bool go = true;
  for (int q = 0; q < K_MAX_LIMIT; ++q) {
    go = go && q < k_max && (delta_d >> q) >= l_vm;
    k += go ? 1 : 0;
  }
  limited = (k == k_max) && k_max > 0 && (delta_d >> k) >= l_vm;
  return k;
}

}  // namespace ptp::dp
