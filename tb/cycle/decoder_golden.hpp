#pragma once
// What a stream decoder must emit, from the software decoder, and a test surface that makes a
// decoder work: shared by the decoder benches (tb/cycle/module_tb.cpp's `module decoder`, the
// SystemC modules) and rtl.decoder (tests/rtl_decoder.cpp, the generated RTL).
#include <array>
#include <cstdint>
#include <random>
#include <vector>

#include "host/encode.hpp"
#include "hw/datapath/decoder.hpp"
#include "hw/modules/channels.hpp"

namespace ptp::cycle {

// What the software decoder met on the way (the coverage a bench asserts).
struct DecodeCounts {
  uint64_t long_starts = 0, attached_starts = 0, reuses = 0;
};

// The strip vertices of chunk c as the hardware decoder hands them to the vertex unit ({v, first,
// swap}: dp::read_strip_start, dp::read_step and dp::code_vertex on the stream in memory, with the
// chunk's own history), appended to out.
inline void chunk_vertices(const dp::StreamView& sv, uint64_t c, std::vector<hw::SrcVertex>& out, DecodeCounts& n) {
  dp::BitReader br{sv.words, sv.chunks[c].bit};
  dp::TriHistory hist;
  for (uint64_t st = 0; st < sv.chunks[c].strips; ++st) {
    int32_t x[3][3];
    dp::StartFields sf;
    const uint32_t steps = dp::read_strip_start(br, sv.fmt, hist, x, &sf);
    n.long_starts += sf.mode == dp::START_LONG;
    n.attached_starts += sf.mode == dp::START_ATTACHED;
    hist.push(x[0], x[1], x[2]);
    for (int k = 0; k < 3; ++k) {
      hw::SrcVertex v;
      v.set_v(x[k]);
      v.first = k == 0;
      out.push_back(v);
    }
    for (uint32_t i = 0; i < steps; ++i) {
      const dp::Step s = dp::read_step(br, sv.fmt);
      n.reuses += s.c.k == dp::VCODE_REUSE;
      int32_t nv[3];
      for (int q = 0; q < 3; ++q)
        nv[q] = dp::code_vertex(s.c, hist, x[dp::step_keep0(s.swap)][q], x[dp::step_keep1(s.swap)][q],
                                x[dp::step_leaves(s.swap)][q], q);
      for (int q = 0; q < 3; ++q) {  // the triple as processor.hpp keeps it
        if (s.swap) x[0][q] = x[2][q];
        else x[1][q] = x[2][q];
        x[2][q] = nv[q];
      }
      hist.push(x[0], x[1], x[2]);
      hw::SrcVertex v;
      v.set_v(nv);
      v.swap = s.swap != 0;
      out.push_back(v);
    }
  }
}

// A surface of rows of jittered triangles with gaps, at least `tris` triangles: strips restart, a
// quarter of the rows have edges the offsets cannot hold (long starts and restarts).
inline host::GridMesh rows_mesh(std::mt19937_64& rng, std::size_t tris) {
  host::GridMesh gm;
  while (gm.tri.size() < tris) {
    const int len = 2 + int(rng() % 60);
    const bool wide = rng() % 4 == 0;
    const int32_t x = int32_t(rng() % 4000) - 2000, y = int32_t(rng() % 4000) - 2000, dy = wide ? 500 : 3;
    const uint32_t base = uint32_t(gm.v.size());
    for (int i = 0; i <= len; ++i)
      for (int e = 0; e < 2; ++e)
        gm.v.push_back({x + 3 * i + int32_t(rng() % 3), y + dy * e + int32_t(rng() % 2), int32_t(rng() % 5)});
    for (uint32_t t = 0; t + 2 < uint32_t(2 * (len + 1)); ++t)
      gm.tri.push_back((t & 1) ? std::array<uint32_t, 3>{base + t + 1, base + t, base + t + 2}
                               : std::array<uint32_t, 3>{base + t, base + t + 1, base + t + 2});
  }
  return gm;
}

}  // namespace ptp::cycle
