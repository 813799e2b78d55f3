#pragma once
// The on-chip frame-buffer RAM's geometry and word format.
//
// A sample's key is dp::fb_key(t, normal code) = t << 32 | code, and the code uses only its low
// 3 * NORMAL_BITS = 30 bits, so the RAM stores 62 bits: t << 30 | code. The packing keeps the order
// of keys (the depth compare is an unsigned compare of stored words), and the empty key
// dp::FB_EMPTY packs to all ones, above every real key because t <= T_MAX < 2^32 - 1.
#include <cstdint>

#include "hw/datapath/datapath.hpp"
#include "hw/modules/channels.hpp"

namespace ptp::hw {

constexpr int FB_CODE_BITS = 3 * dp::NORMAL_BITS;           // 30
constexpr int FB_WORD_BITS = dp::T_BITS + FB_CODE_BITS;     // 62
constexpr uint64_t FB_CODE_MASK = (uint64_t(1) << FB_CODE_BITS) - 1;
constexpr uint64_t FB_WORD_EMPTY = (uint64_t(1) << FB_WORD_BITS) - 1;
static_assert(FB_WORD_BITS <= 64, "a frame-buffer word fits 64 bits");

// Capacity: FB_BANKS = 4 banks (channels.hpp) of FB_BANK_WORDS words, 2^20 samples: a whole
// 1024 x 768 frame at N_sub = 1 in one pass; finer frames take several passes, each a band of an
// even number of whole rows (docs/hw.md).
//
// Banking is 2 x 2 in screen space: sample (row, col) of a pass (rows counted from the pass's
// first row) lives in bank (row & 1) * 2 + (col & 1) at word (row / 2) * (ws / 2) + col / 2, ws
// the row pitch W*S. Any 2 x 2 block of samples, aligned or not, falls in four different banks,
// so the four children of a depth-1 split (N_sub = 4) can write in one clock.
constexpr int FB_BANK_WORD_BITS = 18;
constexpr uint32_t FB_BANK_WORDS = uint32_t(1) << FB_BANK_WORD_BITS;
constexpr uint32_t FB_CAPACITY_SAMPLES = FB_BANK_WORDS * FB_BANKS;
constexpr uint64_t FB_RAM_BITS = uint64_t(FB_CAPACITY_SAMPLES) * FB_WORD_BITS;

// The row of a sample address comes from a multiply by a per-frame reciprocal register instead of
// a divider: row = (rel * magic) >> FB_DIV_SHIFT with magic = ceil(2^36 / ws) is exactly rel / ws
// for every rel < 2^20 and ws <= 2^16 (magic = 2^36/ws + e, 0 <= e < 1, adds less than
// rel / 2^36 < 2^-16 <= 1/ws to a quotient whose fraction is at most 1 - 1/ws). The frame set-up
// guarantees ws = W*S < 2^15; tests/test_cycle_forms.cpp checks the mapping exhaustively.
constexpr int FB_DIV_SHIFT = 36;
inline uint64_t fb_row_magic(uint32_t ws) {  // host side: the frame set-up loads it
  return ((uint64_t(1) << FB_DIV_SHIFT) + ws - 1) / ws;
}
inline void fb_place(uint32_t rel, uint32_t ws, uint64_t magic, uint32_t& bank, uint32_t& word) {
  const uint32_t row = uint32_t((uint64_t(rel) * magic) >> FB_DIV_SHIFT);
  const uint32_t col = rel - row * ws;
  bank = ((row & 1u) << 1) | (col & 1u);
  word = (row >> 1) * (ws >> 1) + (col >> 1);
}
// (by reference for the hardware, ICSC takes no &x; the pointer form for the software callers)
inline void fb_place(uint32_t rel, uint32_t ws, uint64_t magic, uint32_t* bank, uint32_t* word) {
  fb_place(rel, ws, magic, *bank, *word);
}
static_assert(FB_BANKS == 4, "the 2 x 2 interleave needs four banks");

// Dirty tiles: the read-back reads (and clears) only the runs of FB_DIRTY_WORDS consecutive bank
// words that a write touched since the last read-back; the others are still empty. One flag per
// run: FB_DIRTY_TILES register bits (a run is 64 column pairs of a row pair, wrapping to the next
// row pair on narrow frames).
constexpr int FB_DIRTY_SHIFT = 6;
constexpr uint32_t FB_DIRTY_WORDS = uint32_t(1) << FB_DIRTY_SHIFT;
constexpr uint32_t FB_DIRTY_TILES = FB_BANK_WORDS >> FB_DIRTY_SHIFT;

inline uint64_t fb_pack(uint64_t key) {
  return (uint64_t(dp::fb_key_t(key)) << FB_CODE_BITS) | (uint64_t(dp::fb_key_normal(key)) & FB_CODE_MASK);
}
inline uint64_t fb_unpack(uint64_t word) {
  const uint32_t t = uint32_t(word >> FB_CODE_BITS);
  return t == 0xFFFFFFFFu ? dp::FB_EMPTY : dp::fb_key(t, uint32_t(word & FB_CODE_MASK));
}

}  // namespace ptp::hw
