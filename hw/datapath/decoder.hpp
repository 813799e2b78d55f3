#pragma once
// The stream decoder (Fig. 3's input side): offset-encoded generalized triangle strips (eq. 2) in,
// one new vertex per triangle out. Bit layout: docs/stream.md. Pure integer code, shared by the
// fast model, the .uts validator and the SystemC decoder module.
#include <cstdint>

#include "hw/datapath/formats.hpp"

namespace ptp::dp {

// A step's residual (the new vertex less its parallelogram prediction) is sent in one of
// RES_CLASSES widths, chosen per step by a prefix code: 0 -> res_w[0], 10 -> res_w[1],
// 110 -> res_w[2], 111 -> res_w[3] (each 1..N_RES_MAX bits, two's complement, per component).
constexpr int RES_CLASSES = 4;
constexpr int N_RES_MAX = 15;

// Per-stream constants (the .uts header).
struct StreamFormat {
  int n_v = 16;          // bits of an absolute coordinate (unsigned, relative to base)
  int n_off = 6;         // bits of an offset component of a strip start (two's complement)
  int32_t base[3] = {0, 0, 0};  // grid coordinates of the stream's bounding-box minimum
  int res_w[RES_CLASSES] = {2, 4, 6, 8};  // the residual widths of the four step classes
};
constexpr int STRIP_LEN_BITS = 12;                      // steps after the start triangle
constexpr uint32_t STRIP_MAX_STEPS = (1u << STRIP_LEN_BITS) - 1;
constexpr int N_V_MAX = 24;                              // = VERTEX_BITS
constexpr int N_OFF_MIN = 2, N_OFF_MAX = 12;

// Bits of the class code of class k (1, 2, 3, 3) and of a whole step of that class.
constexpr int class_code_bits(int k) { return k < 2 ? k + 1 : 3; }
constexpr int class_step_bits(const StreamFormat& f, int k) { return 1 + class_code_bits(k) + 3 * f.res_w[k]; }
// The longest step (class 3 holds the widest residual): what a decoder must have at hand.
constexpr int step_bits(const StreamFormat& f) { return class_step_bits(f, RES_CLASSES - 1); }
constexpr bool residual_widths_valid(const StreamFormat& f) {
  return f.res_w[0] >= 1 && f.res_w[0] <= f.res_w[1] && f.res_w[1] <= f.res_w[2] && f.res_w[2] <= f.res_w[3] &&
         f.res_w[3] <= N_RES_MAX;
}
constexpr int start_bits_compact(const StreamFormat& f) { return STRIP_LEN_BITS + 1 + 3 * f.n_v + 6 * f.n_off; }
constexpr int start_bits_long(const StreamFormat& f) { return STRIP_LEN_BITS + 1 + 9 * f.n_v; }

// Where a thread may start decoding: every chunk begins with a strip header.
struct ChunkEntry {
  uint64_t bit;        // bit offset of the chunk's first strip
  uint64_t strips;     // strips in the chunk
  uint64_t triangles;  // triangles in the chunk
};

// A whole encoded stream as the processor sees it.
struct StreamView {
  const uint64_t* words = nullptr;  // payload, LSB-first, plus one zero word of padding
  uint64_t bits = 0;                // payload length
  StreamFormat fmt;
  const ChunkEntry* chunks = nullptr;
  uint64_t n_chunks = 0;
};

// LSB-first bit reader over 64-bit words. The payload carries one padding word, so a read of up
// to 64 bits at any position below `bits` never touches memory past the buffer.
struct BitReader {
  const uint64_t* w;
  uint64_t pos;
  PTP_HOT uint64_t peek(int n) const {  // 1 <= n <= 57, without moving
    const uint64_t i = pos >> 6;
    const int s = int(pos & 63);
    uint64_t v = w[i] >> s;
    if (s + n > 64) v |= w[i + 1] << (64 - s);
    return v & ((uint64_t(1) << n) - 1);
  }
  PTP_HOT uint64_t read(int n) {  // 1 <= n <= 57
    const uint64_t v = peek(n);
    pos += uint64_t(n);
    return v;
  }
};

PTP_HOT int32_t sign_extend(uint64_t v, int n) {
  const uint64_t m = uint64_t(1) << (n - 1);
  return int32_t(int64_t((v ^ m) - m));
}

// The decoder keeps the current triangle as a winding-ordered triple x0, x1, x2 (x2 the newest
// vertex). A step crosses one of the two edges at x2 to the neighbouring triangle, whose winding
// runs the shared edge the other way:
//   swap = 0: across edge (x2 -> x0): the new triangle is (x0, x2, n)
//   swap = 1: across edge (x1 -> x2): the new triangle is (x2, x1, n)
// and n is predicted by the parallelogram over the shared edge, n = a + b - c, with (a, b) the
// vertices the new triangle keeps and c the one that leaves (swap 0: a = x0, b = x2, c = x1;
// swap 1: a = x2, b = x1, c = x0; the new triple is (a, b, n)); the step carries the residual d,
// n = a + b - c + d, exact in integers. On a regular grid the prediction is exact or one grid step
// off, so most residuals take the narrowest class. Standard strips alternate swap 0, 1, 0, 1, ...
struct Step {
  uint32_t swap;
  int32_t d[3];
};

// The triple's indices of a step's a, b (kept, in the new triple's order) and c (leaving).
PTP_HOT int step_keep0(uint32_t swap) { return swap ? 2 : 0; }
PTP_HOT int step_keep1(uint32_t swap) { return swap ? 1 : 2; }
PTP_HOT int step_leaves(uint32_t swap) { return swap ? 0 : 1; }
// One component of the new vertex: a + b - c + d.
PTP_HOT int32_t step_predict(int32_t a, int32_t b, int32_t c, int32_t d) { return a + b - c + d; }

// The class k of the prefix code 0 / 10 / 110 / 111 in the low bits of v (the first bit read is
// bit 0): k = b0 + b0 b1 + b0 b1 b2, three AND gates and an adder, no branch (as a chain of
// conditions the compiler made it two data-dependent branches, which mispredicted on streams of
// mixed classes: 3.5 ns of the fast model's 43 per triangle, docs/benchmarks.md).
PTP_HOT int step_class(uint64_t v) {
  const int b0 = int(v & 1), b1 = int((v >> 1) & 1), b2 = int((v >> 2) & 1);
  return b0 + (b0 & b1) + (b0 & b1 & b2);
}

// | swap:1 | class code:1..3 | d.x d.y d.z: res_w[class] bits each |
PTP_HOT Step read_step(BitReader& br, const StreamFormat& f) {
  const uint64_t v = br.peek(step_bits(f));
  Step s;
  s.swap = uint32_t(v & 1);
  const int k = step_class(v >> 1);
  const int code = class_code_bits(k), w = f.res_w[k];
  const uint64_t mask = (uint64_t(1) << w) - 1;
  for (int q = 0; q < 3; ++q) s.d[q] = sign_extend((v >> (1 + code + q * w)) & mask, w);
  br.pos += uint64_t(1 + code + 3 * w);
  return s;
}

// Strip header and start triangle; returns the number of steps that follow.
PTP_HOT uint32_t read_strip_start(BitReader& br, const StreamFormat& f, int32_t x[3][3]) {
  const uint32_t steps = uint32_t(br.read(STRIP_LEN_BITS));
  const bool long_start = br.read(1) != 0;
  for (int q = 0; q < 3; ++q) x[0][q] = f.base[q] + int32_t(br.read(f.n_v));
  for (int k = 1; k < 3; ++k)
    for (int q = 0; q < 3; ++q)
      x[k][q] = long_start ? f.base[q] + int32_t(br.read(f.n_v)) : x[0][q] + sign_extend(br.read(f.n_off), f.n_off);
  return steps;
}

// The swap rule on a three-slot register file: slot[0..2] name the registers holding x0, x1, x2.
// After a step the triple is (x0, x2, n) (swap 0) or (x2, x1, n) (swap 1); the new vertex n goes
// into the register of the vertex that leaves (x1, or x0). Updates slot[] and returns the register
// for n. (Read the prediction's three vertices before the call, first: c's register is the one
// n overwrites.)
PTP_HOT int step_slots(uint32_t swap, int slot[3]) {
  const int fresh = swap ? slot[0] : slot[1];
  const int n0 = swap ? slot[2] : slot[0];
  const int n1 = swap ? slot[1] : slot[2];
  slot[0] = n0;
  slot[1] = n1;
  slot[2] = fresh;
  return fresh;
}

}  // namespace ptp::dp
