// The generated RTL of Fig. 3's first two blocks (hw/rtl/vertex_unit.sv: VertexUnit, and
// hw/rtl/index_unit.sv: IndexUnit, of hw/modules through ICSC, scripts/synth.sh) compiled by
// Verilator and driven through their valid/ready ports (rtl_stage.hpp: random gaps and stalls, and
// at full rate), against the C++ datapath they call: dp::stage1 for the vertex unit (r = V - h, l,
// d_z, d_y), dp::ray_index_hw for the index unit (N_z, N_y; no index below l_near), every output
// in order, the end-of-pass marks passed on.
#include <catch2/catch.hpp>

#include <cstdint>
#include <random>
#include <vector>

#include "Vindex_unit.h"
#include "Vvertex_unit.h"
#include "hw/datapath/hw_forms.hpp"
#include "rtl_stage.hpp"
#include "rtl_stage_vertex.hpp"
#include "rtl_vertex_gen.hpp"

using namespace ptp::dp;

namespace {

using SV = ptp::test::StageVertexPorts;

template <class M>
SV get_sv(const M& m) {
  return ptp::test::read_stage_vertex_out(m);
}

int64_t pick(std::mt19937_64& rng, int bits) {  // uniform magnitude of up to `bits` bits, either sign
  const int b = 1 + int(rng() % uint64_t(bits));
  const int64_t v = int64_t(rng() >> (64 - b));
  return (rng() & 1) ? v : -v;
}

// Frame registers with every field at a random magnitude inside its format (formats.hpp: h in H,
// the plane normals in PLANE, f in SCREEN), so stage 1's products use their full widths.
template <class M>
void set_frame(M& m, std::mt19937_64& rng, int64_t l_near) {
  m.cfg_h0 = uint64_t(pick(rng, H.int_bits + H.frac_bits));
  m.cfg_h1 = uint64_t(pick(rng, H.int_bits + H.frac_bits));
  m.cfg_h2 = uint64_t(pick(rng, H.int_bits + H.frac_bits));
  m.cfg_n_z0 = uint64_t(pick(rng, PLANE.int_bits + PLANE.frac_bits));
  m.cfg_n_z1 = uint64_t(pick(rng, PLANE.int_bits + PLANE.frac_bits));
  m.cfg_n_z2 = uint64_t(pick(rng, PLANE.int_bits + PLANE.frac_bits));
  m.cfg_n_y0 = uint64_t(pick(rng, PLANE.int_bits + PLANE.frac_bits));
  m.cfg_n_y1 = uint64_t(pick(rng, PLANE.int_bits + PLANE.frac_bits));
  m.cfg_n_y2 = uint64_t(pick(rng, PLANE.int_bits + PLANE.frac_bits));
  m.cfg_f0 = uint64_t(pick(rng, SCREEN.int_bits + SCREEN.frac_bits));
  m.cfg_f1 = uint64_t(pick(rng, SCREEN.int_bits + SCREEN.frac_bits));
  m.cfg_f2 = uint64_t(pick(rng, SCREEN.int_bits + SCREEN.frac_bits));
  m.cfg_l_near = uint64_t(l_near);
  m.cfg_half_w = 32;
  m.cfg_half_h = 24;
  m.count_en = 1;
}

template <class M>
FrameRegs regs_of(const M& m) {
  FrameRegs g;
  g.h[0] = int64_t(m.cfg_h0);
  g.h[1] = int64_t(m.cfg_h1);
  g.h[2] = int64_t(m.cfg_h2);
  g.n_z[0] = int64_t(m.cfg_n_z0);
  g.n_z[1] = int64_t(m.cfg_n_z1);
  g.n_z[2] = int64_t(m.cfg_n_z2);
  g.n_y[0] = int64_t(m.cfg_n_y0);
  g.n_y[1] = int64_t(m.cfg_n_y1);
  g.n_y[2] = int64_t(m.cfg_n_y2);
  g.f[0] = int64_t(m.cfg_f0);
  g.f[1] = int64_t(m.cfg_f1);
  g.f[2] = int64_t(m.cfg_f2);
  g.l_near = int64_t(m.cfg_l_near);
  return g;
}

template <class Out>
void check_same(const std::vector<Out>& got, const std::vector<Out>& want, const ptp::test::StageRunStats& st,
                bool stalls) {
  REQUIRE(got.size() == want.size());
  std::size_t bad = 0, first_bad = 0;
  for (std::size_t i = 0; i < want.size(); ++i)
    if (!(got[i] == want[i]) && bad++ == 0) first_bad = i;
  INFO("first mismatch at output " << first_bad);
  CHECK(bad == 0);
  CHECK(st.protocol_errors == 0);
  if (!stalls) CHECK(st.full_rate_misses == 0);  // one item a clock when nothing stalls
}

}  // namespace

TEST_CASE("rtl: hw/rtl/vertex_unit.sv computes dp::stage1 (Verilator)", "[rtl]") {
  for (const bool stalls : {true, false}) {
    INFO((stalls ? "gaps and stalls" : "full rate"));
    std::mt19937_64 rng(stalls ? 1420 : 1421);
    for (int frame = 0; frame < 4; ++frame) {
      Vvertex_unit m;
      set_frame(m, rng, 1);
      const FrameRegs g = regs_of(m);
      struct In {
        int32_t v[3];
        bool first, swap, eop;
      };
      std::vector<In> items;
      std::vector<SV> want;
      for (int i = 0; i < 20000; ++i) {
        In x{};
        for (int q = 0; q < 3; ++q) x.v[q] = int32_t(pick(rng, VERTEX_BITS - 1));
        x.first = rng() % 8 == 0;
        x.swap = rng() & 1;
        x.eop = rng() % 300 == 0;
        items.push_back(x);
        SV w;  // the end of a pass carries no vertex: all zero but the flags
        w.first = x.first;
        w.swap = x.swap;
        w.eop = x.eop;
        if (!x.eop) {
          for (int q = 0; q < 3; ++q) w.v[q] = x.v[q];
          stage1(g, x.v, w.s);
        }
        want.push_back(w);
      }
      auto set_in = [](Vvertex_unit& mm, const In& x) {
        mm.in_data_v0 = uint32_t(x.v[0]);
        mm.in_data_v1 = uint32_t(x.v[1]);
        mm.in_data_v2 = uint32_t(x.v[2]);
        mm.in_data_first = x.first;
        mm.in_data_swap = x.swap;
        mm.in_data_eop = x.eop;
      };
      ptp::test::StageRunStats st;
      const std::vector<SV> got =
          ptp::test::run_stage<SV>(m, items, rng, stalls, set_in, get_sv<Vvertex_unit>, st);
      check_same(got, want, st, stalls);
      m.final();
    }
  }
}

TEST_CASE("rtl: hw/rtl/index_unit.sv computes dp::ray_index_hw (Verilator)", "[rtl]") {
  for (const bool stalls : {true, false}) {
    INFO((stalls ? "gaps and stalls" : "full rate"));
    std::mt19937_64 rng(stalls ? 1422 : 1423);
    Vindex_unit m;
    const int64_t l_near = int64_t(1) << 10;  // about a fifth of the random l fall below it
    set_frame(m, rng, l_near);
    std::vector<SV> items, want;
    int saturated = 0, below = 0;
    for (int i = 0; i < 100000; ++i) {
      SV x;
      x.s = ptp::test::random_vertex(rng, i & 1);
      for (int q = 0; q < 3; ++q) {
        x.v[q] = int32_t(pick(rng, 23));
        x.s.r[q] = pick(rng, 32);
      }
      x.n.n_z = int32_t(rng());  // what arrives in the index fields is overwritten (or kept on an eop)
      x.n.n_y = int32_t(rng());
      x.first = rng() % 8 == 0;
      x.swap = rng() & 1;
      x.eop = rng() % 300 == 0;
      items.push_back(x);
      SV w = x;
      if (!x.eop) {
        if (x.s.l >= l_near) {
          w.n = ray_index_hw(x.s);
          saturated += w.n.n_z == INDEX_SAT || w.n.n_z == -INDEX_SAT;
        } else {
          w.n = VertexIndex{0, 0};
          ++below;
        }
      }
      want.push_back(w);
    }
    auto set_in = [](Vindex_unit& mm, const SV& x) { ptp::test::write_stage_vertex_in(mm, x); };
    ptp::test::StageRunStats st;
    const std::vector<SV> got = ptp::test::run_stage<SV>(m, items, rng, stalls, set_in, get_sv<Vindex_unit>, st);
    check_same(got, want, st, stalls);
    // at full rate one vertex a clock through the pipelined divider (hw/modules/index_unit.hpp:
    // the prep and three stages of five restoring steps, 4 registers to the output): the last of
    // N vertices, taken in clock N - 1, is in the output register 4 edges later and transferred in
    // clock N + 3: N + 4 clocks (the one-clock unit's: N + 1)
    if (!stalls) CHECK(st.clocks == items.size() + 4);
    CHECK(saturated > 500);  // the saturation compare and the restoring steps both
    CHECK(below > 1000);     // the l_near cull
    m.final();
  }
}
