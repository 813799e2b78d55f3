#pragma once
// The fast model's own decoder (models/fast/chunk_decoder.hpp) against the hardware decoder's
// functions (dp::decode_strip with its TriHistory, hw/datapath): every chunk of the stream decoded
// both ways must give the same vertices, the same triangles (as vertex numbers, in stream order)
// and end at the same bit. Called on every stream the stream tests make (test_stream.cpp's and
// test_stream_history.cpp's round trips, test_fast_passes.cpp's streams), so each stream the suite
// encodes, with its formats, history fields and chunkings, is checked.
#include <catch2/catch.hpp>

#include <cstdint>

#include "hw/datapath/processor.hpp"
#include "models/fast/chunk_decoder.hpp"

namespace ptp::test {

// Returns the triangles compared (all of the stream's).
inline uint64_t check_fast_decoder(const dp::StreamView& v) {
  fast::ChunkBuffer c, g;
  const fast::StepTable tab(v.fmt);
  dp::StripBuffer b;
  dp::TriHistory h;
  uint64_t compared = 0, bad_chunks = 0, first_bad = v.n_chunks;
  for (uint64_t k = 0; k < v.n_chunks; ++k) {
    dp::BitReader fbr{v.words, v.chunks[k].bit};
    dp::BitReader br = fbr;
    // both forms of the fast decoder: generic, and BMI2 where the CPU has it (they must agree)
    dp::BitReader gbr = fbr;
    fast::decode_chunk(v.fmt, tab, gbr, v.chunks[k].strips, g, false);
    fast::decode_chunk(v.fmt, tab, fbr, v.chunks[k].strips, c, fast::decoder_bmi2_enabled());
    h.clear();
    bool same = true;
    uint32_t v0 = 0, t0 = 0;
    for (uint64_t s = 0; s < v.chunks[k].strips; ++s) {
      const uint32_t steps = dp::decode_strip(v.fmt, br, b, h);
      if (v0 + 3 + steps > c.nv || t0 + 1 + steps > c.nt) {
        same = false;
        break;
      }
      for (uint32_t i = 0; i < 3 + steps; ++i)
        same &= c.x[v0 + i] == b.x[i] && c.y[v0 + i] == b.y[i] && c.z[v0 + i] == b.z[i];
      for (uint32_t i = 0; i < 3 * (1 + steps); ++i) same &= c.tri[3 * std::size_t(t0) + i] == v0 + b.tri[i];
      v0 += 3 + steps;
      t0 += 1 + steps;
    }
    same &= c.nv == v0 && c.nt == t0 && fbr.pos == br.pos && t0 == v.chunks[k].triangles;
    same &= g.nv == c.nv && g.nt == c.nt && gbr.pos == fbr.pos;
    for (uint32_t i = 0; same && i < c.nv; ++i) same &= g.x[i] == c.x[i] && g.y[i] == c.y[i] && g.z[i] == c.z[i];
    for (uint32_t i = 0; same && i < 3 * c.nt; ++i) same &= g.tri[i] == c.tri[i];
    compared += c.nt;
    if (!same && bad_chunks++ == 0) first_bad = k;
  }
  INFO("first differing chunk " << first_bad << " of " << v.n_chunks);
  CHECK(bad_chunks == 0);
  return compared;
}

}  // namespace ptp::test
