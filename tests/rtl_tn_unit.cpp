// The generated RTL of Fig. 3's intersection-point and normal blocks (hw/rtl/tn_unit.sv: TNUnit<1>
// of hw/modules/tn_unit.hpp through ICSC, scripts/synth.sh) compiled by Verilator and driven
// through its valid/ready ports (rtl_stage.hpp: random gaps and stalls, and at full rate), against
// the C++ datapath: per bundle the header's flags, the zero flag and dp::normal_code of the parent's
// cross product, and for a valid lane dp::nearest_vertex (eq. 9) and dp::t_param (eq. 10, with its
// saturation flag) of its vertex nearest the screen, the indices and remainders passed on.
#include <catch2/catch.hpp>

#include <cstdint>
#include <random>
#include <vector>

#include "Vtn_unit.h"
#include "hw/datapath/datapath.hpp"
#include "rtl_stage.hpp"

using namespace ptp::dp;

namespace {

struct In {  // a SplitHeader and one TriLane
  uint32_t mask = 1;
  bool k0 = false, eop = false;
  Cross cross{{0, 0, 0}};
  VertexState s[3]{};
  VertexIndex n[3]{};
  VertexFrac f[3]{};
};
struct Out {  // hw::TBundle<1>
  uint32_t mask = 0, code = 0, t = 0;
  bool k0 = false, zero = false, eop = false, sat = false;
  VertexIndex n[3]{};
  VertexFrac f[3]{};
  bool operator==(const Out& o) const {
    bool same = mask == o.mask && code == o.code && k0 == o.k0 && zero == o.zero && eop == o.eop;
    if (mask & 1u) {  // an invalid lane is not part of the value (channels.hpp)
      same = same && t == o.t && sat == o.sat;
      for (int q = 0; q < 3; ++q)
        same = same && n[q].n_z == o.n[q].n_z && n[q].n_y == o.n[q].n_y && f[q].rho_z == o.f[q].rho_z &&
               f[q].rho_y == o.f[q].rho_y && f[q].b == o.f[q].b;
    }
    return same;
  }
};

int64_t pick(std::mt19937_64& rng, int bits) {  // a random magnitude of up to `bits` bits, either sign
  const int b = 1 + int(rng() % uint64_t(bits));
  const int64_t v = int64_t(rng() >> (64 - b));
  return (rng() & 1) ? v : -v;
}

In random_in(std::mt19937_64& rng) {
  In x;
  x.mask = rng() % 12 == 0 ? 0u : 1u;
  x.k0 = rng() & 1;
  x.eop = rng() % 300 == 0;
  const bool zero = rng() % 10 == 0;
  for (int q = 0; q < 3; ++q) x.cross.n[q] = zero ? 0 : (rng() % 4 == 0 ? 0 : pick(rng, 51));
  const bool tie = rng() % 4 == 0;  // equal l: the earlier vertex is V_vm
  for (int q = 0; q < 3; ++q) {
    for (int a = 0; a < 3; ++a) x.s[q].r[a] = pick(rng, 33);
    x.s[q].l = int64_t(1 + (rng() >> (20 + rng() % 40)));
    x.s[q].d_z = pick(rng, 60);
    x.s[q].d_y = pick(rng, 60);
    x.n[q].n_z = int32_t(pick(rng, 15));
    x.n[q].n_y = int32_t(pick(rng, 15));
    x.f[q].rho_z = pick(rng, 54);
    x.f[q].rho_y = pick(rng, 54);
    x.f[q].b = pick(rng, 54);
  }
  if (tie) x.s[2].l = x.s[1].l = x.s[0].l;
  return x;
}

// What TNUnit<1> gives for one bundle, by the C++ datapath (tn_unit.hpp's transform).
Out golden(const In& x, int t_shift, int& saturated) {
  Out o;
  o.mask = x.mask;
  o.k0 = x.k0;
  o.eop = x.eop;
  o.zero = x.cross.zero();
  o.code = x.mask ? normal_code(x.cross) : 0;
  if (x.mask & 1u) {
    const int m = nearest_vertex(x.s[0], x.s[1], x.s[2]);
    bool sat = false;
    o.t = t_param(x.s[m], t_shift, sat);
    o.sat = sat;
    saturated += sat;
    for (int q = 0; q < 3; ++q) {
      o.n[q] = x.n[q];
      o.f[q] = x.f[q];
    }
  }
  return o;
}

void set_in(Vtn_unit& m, const In& x) {
  m.in_hdr_mask = x.mask;
  m.in_hdr_k0 = x.k0;
  m.in_hdr_eop = x.eop;
  m.in_hdr_cross0 = uint64_t(x.cross.n[0]);
  m.in_hdr_cross1 = uint64_t(x.cross.n[1]);
  m.in_hdr_cross2 = uint64_t(x.cross.n[2]);
  m.in_lane_n_z0 = uint32_t(x.n[0].n_z);
  m.in_lane_n_z1 = uint32_t(x.n[1].n_z);
  m.in_lane_n_z2 = uint32_t(x.n[2].n_z);
  m.in_lane_n_y0 = uint32_t(x.n[0].n_y);
  m.in_lane_n_y1 = uint32_t(x.n[1].n_y);
  m.in_lane_n_y2 = uint32_t(x.n[2].n_y);
  m.in_lane_rho_z0 = uint64_t(x.f[0].rho_z);
  m.in_lane_rho_z1 = uint64_t(x.f[1].rho_z);
  m.in_lane_rho_z2 = uint64_t(x.f[2].rho_z);
  m.in_lane_rho_y0 = uint64_t(x.f[0].rho_y);
  m.in_lane_rho_y1 = uint64_t(x.f[1].rho_y);
  m.in_lane_rho_y2 = uint64_t(x.f[2].rho_y);
  m.in_lane_b0 = uint64_t(x.f[0].b);
  m.in_lane_b1 = uint64_t(x.f[1].b);
  m.in_lane_b2 = uint64_t(x.f[2].b);
  m.in_lane_r0_0 = uint64_t(x.s[0].r[0]);
  m.in_lane_r0_1 = uint64_t(x.s[0].r[1]);
  m.in_lane_r0_2 = uint64_t(x.s[0].r[2]);
  m.in_lane_r1_0 = uint64_t(x.s[1].r[0]);
  m.in_lane_r1_1 = uint64_t(x.s[1].r[1]);
  m.in_lane_r1_2 = uint64_t(x.s[1].r[2]);
  m.in_lane_r2_0 = uint64_t(x.s[2].r[0]);
  m.in_lane_r2_1 = uint64_t(x.s[2].r[1]);
  m.in_lane_r2_2 = uint64_t(x.s[2].r[2]);
  m.in_lane_l0 = uint64_t(x.s[0].l);
  m.in_lane_l1 = uint64_t(x.s[1].l);
  m.in_lane_l2 = uint64_t(x.s[2].l);
  m.in_lane_d_z0 = uint64_t(x.s[0].d_z);
  m.in_lane_d_z1 = uint64_t(x.s[1].d_z);
  m.in_lane_d_z2 = uint64_t(x.s[2].d_z);
  m.in_lane_d_y0 = uint64_t(x.s[0].d_y);
  m.in_lane_d_y1 = uint64_t(x.s[1].d_y);
  m.in_lane_d_y2 = uint64_t(x.s[2].d_y);
}

Out get_out(const Vtn_unit& m) {
  Out o;
  o.mask = m.out_data_mask;
  o.k0 = m.out_data_k0;
  o.zero = m.out_data_zero;
  o.eop = m.out_data_eop;
  o.code = m.out_data_code;
  o.t = m.out_data_t;
  o.sat = m.out_data_sat;
  o.n[0] = VertexIndex{int32_t(m.out_data_n_z0), int32_t(m.out_data_n_y0)};
  o.n[1] = VertexIndex{int32_t(m.out_data_n_z1), int32_t(m.out_data_n_y1)};
  o.n[2] = VertexIndex{int32_t(m.out_data_n_z2), int32_t(m.out_data_n_y2)};
  o.f[0] = VertexFrac{int64_t(m.out_data_rho_z0), int64_t(m.out_data_rho_y0), int64_t(m.out_data_b0)};
  o.f[1] = VertexFrac{int64_t(m.out_data_rho_z1), int64_t(m.out_data_rho_y1), int64_t(m.out_data_b1)};
  o.f[2] = VertexFrac{int64_t(m.out_data_rho_z2), int64_t(m.out_data_rho_y2), int64_t(m.out_data_b2)};
  return o;
}

}  // namespace

TEST_CASE("rtl: hw/rtl/tn_unit.sv computes t (eqs. 9, 10) and the normal code (Verilator)", "[rtl]") {
  for (const bool stalls : {true, false}) {
    for (const int t_shift : {0, 14, 30}) {
      INFO((stalls ? "gaps and stalls" : "full rate") << ", t_shift " << t_shift);
      std::mt19937_64 rng(1430 + t_shift + (stalls ? 0 : 100));
      Vtn_unit m;
      m.cfg_t_shift = uint32_t(t_shift);
      m.cfg_l_near = 1;
      m.count_en = 1;
      std::vector<In> items;
      std::vector<Out> want;
      int saturated = 0, coded = 0;
      for (int i = 0; i < 30000; ++i) {
        items.push_back(random_in(rng));
        want.push_back(golden(items.back(), t_shift, saturated));
        coded += want.back().code != 0;
      }
      ptp::test::StageRunStats st;
      const std::vector<Out> got = ptp::test::run_stage<Out>(m, items, rng, stalls, set_in, get_out, st);
      REQUIRE(got.size() == want.size());
      std::size_t bad = 0, first_bad = 0;
      for (std::size_t i = 0; i < want.size(); ++i)
        if (!(got[i] == want[i]) && bad++ == 0) first_bad = i;
      INFO("first mismatch at bundle " << first_bad << ": t " << got[first_bad].t << " want " << want[first_bad].t
                                       << ", code " << got[first_bad].code << " want " << want[first_bad].code);
      CHECK(bad == 0);
      CHECK(st.protocol_errors == 0);
      if (!stalls) CHECK(st.full_rate_misses == 0);
      // at full rate one bundle a clock through the two register stages (hw/modules/tn_unit.hpp):
      // the last of N bundles, taken in clock N - 1, is in the output register 2 edges later and
      // transferred in clock N + 1: N + 2 clocks (the one-clock unit's: N + 1)
      if (!stalls) CHECK(st.clocks == items.size() + 2);
      CHECK(coded > 20000);  // the normal block's shifter on most bundles
      if (t_shift == 0) CHECK(saturated > 10000);  // t's saturation
      if (t_shift == 30) CHECK(saturated < 5000);
      m.final();
    }
  }
}
