#pragma once
// Fig. 3 block 4, the intersection-fact block, one bundle per clock. Per lane:
//   eq. (7) (dp::intersects) on the three vertex indices; if it holds,
//     an unsplit triangle with a zero cross product is culled as degenerate (processor.hpp looks
//     at the zero flag only here, when a write would happen);
//     otherwise eq. (8) gives the ray (dp::ray_of) and dp::fb_address its sample: off screen it is
//     counted and dropped; on screen dp::claims decides (always in bbox mode; in exact mode the
//     edge test dp::covers_exact on the remainders: rejected rays are counted as exact_rejected),
//     and a claimed ray is a hit and becomes a write of dp::fb_key(t, code).
// Bundles without a write are not passed on. The handshake is the shared stage wrapper (stage.hpp).
#include <systemc>

#include "hw/datapath/datapath.hpp"
#include "hw/modules/channels.hpp"
#include "hw/modules/stage.hpp"

namespace ptp::hw {

template <int LANES>
struct FactUnit : Stage {
  sc_core::sc_in<TBundle<LANES>> in_data;
  sc_core::sc_out<WBundle<LANES>> out_data;

  // status registers
  uint64_t culled_degenerate = 0, off_screen = 0, hits = 0, t_saturations = 0, exact_rejected = 0;
  uint64_t index_saturations = 0;  // lanes arriving with a saturated N_z/N_y (stage "index")

  explicit FactUnit(sc_core::sc_module_name n) : Stage(n) {}

  void reset_block() override { culled_degenerate = off_screen = hits = t_saturations = index_saturations = exact_rejected = 0; }
  void latch() override { hold_ = in_data.read(); }
  // Returns whether the bundle produced a write (or carries the end of the pass).
  bool accept(bool from_skid) override {
    const TBundle<LANES>& x = from_skid ? hold_ : in_data.read();
    const dp::FrameRegs& g = this->regs_;
    const bool cnt = this->count_en.read();
    o_.mask = 0;
    o_.eop = x.eop;
    for (int q = 0; q < LANES; ++q) {
      if ((x.mask >> q) & 1u) {
        const TLane& l = x.lane[q];
        if (cnt && dp::index_saturated(l.idx[0], l.idx[1], l.idx[2])) ++index_saturations;
        if (dp::intersects(l.idx[0], l.idx[1], l.idx[2])) {
          if (x.k0 && x.zero) {
            if (cnt) ++culled_degenerate;
          } else {
            const dp::VertexIndex ray = dp::ray_of(l.idx[0], l.idx[1], l.idx[2]);
            uint32_t addr = 0;
            const dp::VertexIndex* ix[3] = {&l.idx[0], &l.idx[1], &l.idx[2]};
            const dp::VertexFrac* fx[3] = {&l.f[0], &l.f[1], &l.f[2]};
            if (!dp::fb_address(g, ray, &addr)) {
              if (cnt) ++off_screen;
            } else if (!dp::claims(g, ix, fx, ray)) {
              if (cnt) ++exact_rejected;
            } else {
              if (cnt) {
                ++hits;
                if (l.sat) ++t_saturations;
              }
              o_.addr[q] = addr;
              o_.key[q] = dp::fb_key(l.t, x.code);
              o_.mask |= 1u << q;
            }
          }
        }
      }
    }
    if (o_.mask == 0 && !o_.eop) return false;
    out_data.write(o_);
    return true;
  }

 private:
  TBundle<LANES> hold_;  // the skid register
  WBundle<LANES> o_;     // the output bundle
};

}  // namespace ptp::hw
