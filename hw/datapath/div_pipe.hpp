#pragma once
// The eq. (4)/(6) divider as a pipeline (issue 14, item 3): ceil_div_sat_hw (hw_forms.hpp) split
// into register stages, so a divider that is 15 restoring steps deep in one clock (329 generic gate
// levels, 5.17 MHz on an iCE40: docs/hw.md) becomes a prep stage and Q / K stages of K steps,
// one quotient per clock. The same function values as ceil_div_sat_hw bit for bit
// (tests/test_div_pipe.cpp: exhaustive on small widths, random on the full one; the RTL of the
// clocked wrapper hw/modules/ray_index_pipe.hpp against it under Verilator: rtl.ray_index_pipe).
//
// One quotient in flight is a flat record (fields only: what ICSC takes in a channel or register):
//   prep      (stage 0)  neg = a < 0; n = neg ? -a : a + b - 1; sat = n >= b * SAT;  r = n, q = 0,
//                        and the shifted divisor d = b << (Q - 1)
//   steps     (stage s)  K times: bit = r >= d; if bit { r -= d }; q = 2q + bit; d = d / 2
//                        (one restoring step each, the quotient bits from the top one down)
//   result               sat ? ±SAT : ±q
// with Q quotient bits and SAT = 2^Q - 1 the saturation (Q = INDEX_BITS - 1 = 15, SAT = INDEX_SAT
// for the ray indices), K a divisor of Q (stages of equal depth: K = 1, 3, 5, 15 for Q = 15). The
// shifted divisor rides along the stages in place of b (the two quotients of a vertex share it), so
// no stage computes a bit position: ICSC's SystemVerilog of `b << (Q - 1 - (s - 1) K - j)` mixed
// constant widths that Verilator's lint rejects. Exact: n < SAT * b < b * 2^Q when not saturated,
// so Q steps leave r < b and q = floor(n / b).
#include <cstdint>

#include "hw/datapath/formats.hpp"

namespace ptp::dp {

struct DivState {
  uint64_t r = 0;     // the partial remainder
  uint32_t q = 0;     // the quotient bits so far
  bool neg = false;   // a < 0: the result is -q
  bool sat = false;   // |ceil(a / b)| >= SAT: the result is ±SAT
};

// Stages of K steps for Q quotient bits (besides the prep stage).
constexpr int div_pipe_stages(int q_bits, int k) { return q_bits / k; }

// Stage 0. precondition: b > 0, |a| < 2^62, b < 2^47 (ceil_div_sat_hw's). Returns the shifted
// divisor of the first step, b << (Q - 1).
template <int Q>
PTP_HOT uint64_t div_prep(int64_t a, uint64_t ub, DivState& x) {
  const uint64_t sat_q = (uint64_t(1) << Q) - 1;
  x.neg = a < 0;
  const uint64_t n = x.neg ? uint64_t(0) - uint64_t(a) : uint64_t(a) + ub - 1;  // < 2^62 + 2^47
  x.sat = n >= ub * sat_q;                                                       // < 2^62
  x.r = n;
  x.q = 0;
  return (ub << Q) >> 1;  // < 2^61
}

// One stage: K restoring steps from the shifted divisor d (b << i, i the stage's top quotient
// bit); the next stage's is d >> K. A loop of constant bounds: unrolled, the steps chained in one clock.
template <int K>
PTP_HOT void div_stage(uint64_t d, DivState& x) {
  for (int j = 0; j < K; ++j) {
    const bool bit = x.r >= d;
    if (bit) x.r -= d;
    x.q = (x.q << 1) | uint32_t(bit);
    d >>= 1;
  }
}

template <int Q>
PTP_HOT int32_t div_result(const DivState& x) {
  const uint32_t m = x.sat ? (uint32_t(1) << Q) - 1 : x.q;
  return x.neg ? -int32_t(m) : int32_t(m);
}

// All stages in sequence: what the pipeline computes for one operand pair (the tests' form).
template <int Q, int K>
inline int32_t ceil_div_sat_pipe(int64_t a, int64_t b) {
  static_assert(Q % K == 0, "stages of equal depth: K divides Q");
  DivState x;
  uint64_t d = div_prep<Q>(a, uint64_t(b), x);
  for (int s = 1; s <= div_pipe_stages(Q, K); ++s) {
    div_stage<K>(d, x);
    d >>= K;
  }
  return div_result<Q>(x);
}

// The index quotients use Q = INDEX_BITS - 1 (SAT = INDEX_SAT).
constexpr int DIV_Q = INDEX_BITS - 1;
static_assert((1 << DIV_Q) - 1 == INDEX_SAT, "the divider saturates at INDEX_SAT");

}  // namespace ptp::dp
