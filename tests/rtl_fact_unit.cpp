// The generated RTL of Fig. 3's intersection-fact block (hw/rtl/fact_unit.sv: FactUnit<1> of
// hw/modules/fact_unit.hpp through ICSC, scripts/synth.sh) compiled by Verilator and driven through
// its valid/ready ports with random gaps and stalls, in both coverage modes; every write it passes
// on (address and key, and the end-of-pass marks) is compared, in order, with what the C++ datapath
// says the bundles give: dp::intersects (eq. 7), the degenerate cull, dp::ray_of (eq. 8),
// dp::fb_address, dp::claims (the exact edge test on the remainders) and dp::fb_key; and its
// status registers (the `counts` outputs: hits, off screen, rejected, degenerate, saturations). The bundles
// are random triangles near and across the screen's edges (on and off screen), boxes of one ray
// (the exact test's case) with remainders at 0 and b - 1, saturated indices and ties.
#include <catch2/catch.hpp>

#include <cstdint>
#include <deque>
#include <random>
#include <vector>

#include "Vfact_unit.h"
#include "hw/datapath/datapath.hpp"
#include "rtl_stage.hpp"

using namespace ptp::dp;

namespace {

struct Lane {  // one bundle of the 1-lane block (hw::TBundle<1>)
  VertexIndex n[3];
  VertexFrac f[3];
  uint32_t t = 0, code = 0;
  bool sat = false, k0 = false, zero = false, eop = false;
  uint32_t mask = 1;
};
struct Write {
  uint32_t mask = 0, addr = 0;
  uint64_t key = 0;
  bool eop = false;
  bool operator==(const Write& o) const {
    return mask == o.mask && eop == o.eop && (mask == 0 || (addr == o.addr && key == o.key));
  }
};

FrameRegs frame(bool exact) {
  FrameRegs g;
  g.half_w = 40;  // an 80 x 60 sample grid
  g.half_h = 30;
  g.t_shift = 3;
  g.k_max = 4;
  g.coverage_exact = exact ? 1 : 0;
  return g;
}

int32_t pick(std::mt19937_64& rng, int32_t lo, int32_t hi) { return lo + int32_t(rng() % uint64_t(hi - lo + 1)); }

Lane random_lane(std::mt19937_64& rng, const FrameRegs& g) {
  Lane x;
  const int kind = int(rng() % 10);
  // a box of one ray per axis (kind < 6), larger boxes, or a saturated index
  const int32_t z = pick(rng, -g.half_w - 3, g.half_w + 3), y = pick(rng, -g.half_h - 3, g.half_h + 3);
  for (int q = 0; q < 3; ++q) {
    const int32_t span = kind < 6 ? 1 : 3;
    x.n[q].n_z = z + pick(rng, 0, span);
    x.n[q].n_y = y + pick(rng, 0, span);
    if (kind == 9 && q == 1) x.n[q].n_z = (rng() & 1) ? INDEX_SAT : -INDEX_SAT;
    const int64_t b = int64_t(1 + (rng() >> (20 + rng() % 40)));
    x.f[q].b = b;
    const int r = int(rng() % 4);  // remainders at the ends of [0, b) are ties of the edge test
    x.f[q].rho_z = r == 0 ? 0 : r == 1 ? b - 1 : int64_t(rng() % uint64_t(b));
    x.f[q].rho_y = (rng() % 4 == 0) ? 0 : int64_t(rng() % uint64_t(b));
  }
  if (kind == 8) x.n[2] = x.n[0];  // a repeated vertex (an edge of zero length)
  x.t = uint32_t(rng());
  x.sat = rng() % 8 == 0;
  x.code = uint32_t(rng() & ((1u << 30) - 1));
  x.k0 = rng() & 1;
  x.zero = x.k0 && rng() % 4 == 0;
  x.eop = rng() % 200 == 0;
  x.mask = (rng() % 16 == 0) ? 0u : 1u;  // an empty bundle now and then
  return x;
}

// What the block gives for one bundle, by the C++ datapath (fact_unit.hpp's transform).
bool golden(const FrameRegs& g, const Lane& x, Write& w) {
  w = Write{};
  w.eop = x.eop;
  if (x.mask & 1u) {
    if (intersects(x.n[0], x.n[1], x.n[2]) && !(x.k0 && x.zero)) {
      const VertexIndex ray = ray_of(x.n[0], x.n[1], x.n[2]);
      uint32_t a = 0;
      if (fb_address(g, ray, a) && claims(g, x.n[0], x.n[1], x.n[2], x.f[0], x.f[1], x.f[2], ray)) {
        w.mask = 1;
        w.addr = a;
        w.key = fb_key(x.t, x.code);
      }
    }
  }
  return w.mask != 0 || w.eop;
}

void set_cfg(Vfact_unit& m, const FrameRegs& g) {
  m.cfg_half_w = uint32_t(g.half_w);
  m.cfg_half_h = uint32_t(g.half_h);
  m.cfg_t_shift = uint32_t(g.t_shift);
  m.cfg_k_max = uint32_t(g.k_max);
  m.cfg_coverage_exact = uint32_t(g.coverage_exact);
  m.cfg_l_near = uint64_t(g.l_near);
}

void set_in(Vfact_unit& m, const Lane& x) {
  m.in_data_n_z0 = uint32_t(x.n[0].n_z);
  m.in_data_n_z1 = uint32_t(x.n[1].n_z);
  m.in_data_n_z2 = uint32_t(x.n[2].n_z);
  m.in_data_n_y0 = uint32_t(x.n[0].n_y);
  m.in_data_n_y1 = uint32_t(x.n[1].n_y);
  m.in_data_n_y2 = uint32_t(x.n[2].n_y);
  m.in_data_rho_z0 = uint64_t(x.f[0].rho_z);
  m.in_data_rho_z1 = uint64_t(x.f[1].rho_z);
  m.in_data_rho_z2 = uint64_t(x.f[2].rho_z);
  m.in_data_rho_y0 = uint64_t(x.f[0].rho_y);
  m.in_data_rho_y1 = uint64_t(x.f[1].rho_y);
  m.in_data_rho_y2 = uint64_t(x.f[2].rho_y);
  m.in_data_b0 = uint64_t(x.f[0].b);
  m.in_data_b1 = uint64_t(x.f[1].b);
  m.in_data_b2 = uint64_t(x.f[2].b);
  m.in_data_t = x.t;
  m.in_data_sat = x.sat;
  m.in_data_mask = x.mask;
  m.in_data_k0 = x.k0;
  m.in_data_zero = x.zero;
  m.in_data_eop = x.eop;
  m.in_data_code = x.code;
}

Write get_out(const Vfact_unit& m) {
  Write w;
  w.mask = m.out_data_mask;
  w.eop = m.out_data_eop;
  w.addr = m.out_data_addr0;
  w.key = m.out_data_key0;
  return w;
}

}  // namespace

TEST_CASE("rtl: hw/rtl/fact_unit.sv computes the intersection-fact block (Verilator)", "[rtl]") {
  for (const bool exact : {false, true}) {
    for (const bool stalls : {true, false}) {
      INFO((exact ? "coverage exact" : "coverage bbox") << (stalls ? ", gaps and stalls" : ", full rate"));
      Vfact_unit m;
      std::mt19937_64 rng((exact ? 1402 : 1401) + (stalls ? 0 : 10));
      const FrameRegs g = frame(exact);
      std::vector<Lane> items;
      std::vector<Write> want;
      int on_screen = 0, off_screen = 0, rejected = 0, degenerate = 0, t_sat = 0, index_sat = 0;
      for (int i = 0; i < 60000; ++i) {
        items.push_back(random_lane(rng, g));
        const Lane& x = items.back();
        Write w;
        if (golden(g, x, w)) want.push_back(w);
        if ((x.mask & 1u) && intersects(x.n[0], x.n[1], x.n[2])) {
          uint32_t a;
          const VertexIndex ray = ray_of(x.n[0], x.n[1], x.n[2]);
          if (x.k0 && x.zero) ++degenerate;
          else if (!fb_address(g, ray, a)) ++off_screen;
          else if (!claims(g, x.n[0], x.n[1], x.n[2], x.f[0], x.f[1], x.f[2], ray)) ++rejected;
          else {
            ++on_screen;
            if (x.sat) ++t_sat;
          }
        }
        if ((x.mask & 1u) && index_saturated(x.n[0], x.n[1], x.n[2])) ++index_sat;
      }
      set_cfg(m, g);
      m.count_en = 1;
      ptp::test::StageRunStats st;
      const std::vector<Write> got = ptp::test::run_stage<Write>(m, items, rng, stalls, set_in, get_out, st);
      REQUIRE(got.size() == want.size());
      std::size_t bad = 0;
      for (std::size_t i = 0; i < want.size(); ++i) {
        if (!(got[i] == want[i]) && bad++ < 5) {
          INFO("write " << i << ": got mask " << got[i].mask << " addr " << got[i].addr << " key " << got[i].key
                        << ", want mask " << want[i].mask << " addr " << want[i].addr << " key " << want[i].key);
          CHECK(got[i] == want[i]);
        }
      }
      CHECK(bad == 0);
      CHECK(st.protocol_errors == 0);
      CHECK(st.full_rate_misses == 0);  // one bundle a clock when nothing stalls
      // the status registers (the `counts` port) count every path, as fact_unit.hpp does
      CHECK(m.counts_hits == uint64_t(on_screen));
      CHECK(m.counts_off_screen == uint64_t(off_screen));
      CHECK(m.counts_exact_rejected == uint64_t(rejected));
      CHECK(m.counts_culled_degenerate == uint64_t(degenerate));
      CHECK(m.counts_t_saturations == uint64_t(t_sat));
      CHECK(m.counts_index_saturations == uint64_t(index_sat));
      CHECK(t_sat > 100);
      CHECK(index_sat > 100);
      // every path of the block is exercised
      CHECK(on_screen > 1000);
      CHECK(off_screen > 1000);
      CHECK(degenerate > 100);
      if (exact) CHECK(rejected > 1000);
      else CHECK(rejected == 0);
      m.final();
    }
  }
}
