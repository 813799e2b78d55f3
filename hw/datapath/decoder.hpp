#pragma once
// The stream decoder (Fig. 3's input side): offset-encoded generalized triangle strips (eq. 2) in,
// one new vertex per triangle out. Bit layout: docs/stream.md. Pure integer code, shared by the
// fast model, the .uts validator and the SystemC decoder module.
#include <cstdint>

#include "hw/datapath/formats.hpp"

namespace ptp::dp {

// Per-stream constants (the .uts header).
struct StreamFormat {
  int n_v = 16;          // bits of an absolute coordinate (unsigned, relative to base)
  int n_off = 6;         // bits of an offset component (two's complement)
  int32_t base[3] = {0, 0, 0};  // grid coordinates of the stream's bounding-box minimum
};
constexpr int STRIP_LEN_BITS = 12;                      // steps after the start triangle
constexpr uint32_t STRIP_MAX_STEPS = (1u << STRIP_LEN_BITS) - 1;
constexpr int N_V_MAX = 24;                              // = VERTEX_BITS
constexpr int N_OFF_MIN = 2, N_OFF_MAX = 12;

constexpr int step_bits(const StreamFormat& f) { return 2 + 3 * f.n_off; }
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
  PTP_HOT uint64_t read(int n) {  // 1 <= n <= 57
    const uint64_t i = pos >> 6;
    const int s = int(pos & 63);
    uint64_t v = w[i] >> s;
    if (s + n > 64) v |= w[i + 1] << (64 - s);
    pos += uint64_t(n);
    return v & ((uint64_t(1) << n) - 1);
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
// and n = reference + offset, the reference being x2 (ref = 0) or the other shared vertex
// (ref = 1: x0 for swap 0, x1 for swap 1). Standard strips alternate swap 0, 1, 0, 1, ...
struct Step {
  uint32_t swap;
  uint32_t ref;
  int32_t d[3];
};

PTP_HOT Step read_step(BitReader& br, const StreamFormat& f) {
  const uint64_t v = br.read(step_bits(f));
  Step s;
  s.swap = uint32_t(v & 1);
  s.ref = uint32_t((v >> 1) & 1);
  const uint64_t mask = (uint64_t(1) << f.n_off) - 1;
  for (int q = 0; q < 3; ++q) s.d[q] = sign_extend((v >> (2 + q * f.n_off)) & mask, f.n_off);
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

// The vertex a step references, as an index into the current triple.
PTP_HOT int step_reference(const Step& s) { return s.ref == 0 ? 2 : (s.swap == 0 ? 0 : 1); }

// The swap rule on a three-slot register file: slot[0..2] name the registers holding x0, x1, x2.
// After a step the triple is (x0, x2, n) (swap 0) or (x2, x1, n) (swap 1); the new vertex n goes
// into the register of the vertex that leaves (x1, or x0). Updates slot[] and returns the register
// for n. (Read the reference vertex, slot[step_reference(s)] before the call, first: it never
// leaves.)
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
