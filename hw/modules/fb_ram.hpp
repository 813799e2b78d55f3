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

// Capacity: FB_BANKS banks (channels.hpp) of FB_BANK_WORDS words, sample address a in a pass
// with base B at bank (a - B) % FB_BANKS, word (a - B) / FB_BANKS. 2^20 samples: a whole
// 1024 x 768 frame at N_sub = 1 in one pass; finer frames take ceil(samples / 2^20) passes.
constexpr int FB_BANK_WORD_BITS = 18;
constexpr uint32_t FB_BANK_WORDS = uint32_t(1) << FB_BANK_WORD_BITS;
constexpr uint32_t FB_CAPACITY_SAMPLES = FB_BANK_WORDS * FB_BANKS;
constexpr uint64_t FB_RAM_BITS = uint64_t(FB_CAPACITY_SAMPLES) * FB_WORD_BITS;

inline uint64_t fb_pack(uint64_t key) {
  return (uint64_t(dp::fb_key_t(key)) << FB_CODE_BITS) | (uint64_t(dp::fb_key_normal(key)) & FB_CODE_MASK);
}
inline uint64_t fb_unpack(uint64_t word) {
  const uint32_t t = uint32_t(word >> FB_CODE_BITS);
  return t == 0xFFFFFFFFu ? dp::FB_EMPTY : dp::fb_key(t, uint32_t(word & FB_CODE_MASK));
}

}  // namespace ptp::hw
