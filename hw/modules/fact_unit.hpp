#pragma once
// Fig. 3 block 4, the intersection-fact block, one bundle per clock. Per lane:
//   eq. (7) (dp::intersects) on the three vertex indices; if it holds,
//     an unsplit triangle with a zero cross product is culled as degenerate (processor.hpp looks
//     at the zero flag only here, when a write would happen);
//     otherwise eq. (8) gives the ray (dp::ray_of) and dp::fb_address its sample: off screen it is
//     counted and dropped, on screen it is a hit and becomes a write of dp::fb_key(t, code).
// Bundles without a write are not passed on.
#include <systemc>

#include "hw/datapath/datapath.hpp"
#include "hw/modules/channels.hpp"

namespace ptp::hw {

template <int LANES>
struct FactUnit : sc_core::sc_module {
  sc_core::sc_in<bool> clk;
  sc_core::sc_in<bool> rst;
  sc_core::sc_in<FrameCfg> cfg;
  sc_core::sc_in<bool> count_en;

  sc_core::sc_in<bool> in_valid;
  sc_core::sc_in<TBundle<LANES>> in_data;
  sc_core::sc_out<bool> in_ready;

  sc_core::sc_out<bool> out_valid;
  sc_core::sc_out<WBundle<LANES>> out_data;
  sc_core::sc_in<bool> out_ready;

  // status registers
  uint64_t culled_degenerate = 0, off_screen = 0, hits = 0, t_saturations = 0;
  StageActivity act;

  SC_HAS_PROCESS(FactUnit);
  explicit FactUnit(sc_core::sc_module_name n) : sc_core::sc_module(n) {
    SC_CTHREAD(run, clk.pos());
    reset_signal_is(rst, true);
  }

 private:
  dp::FrameRegs regs_;
  // Returns whether the bundle produced a write (or carries the end of the pass).
  bool compute(const TBundle<LANES>& x, const dp::FrameRegs& g, bool cnt, WBundle<LANES>& o) {
    o.mask = 0;
    o.eop = x.eop;
    for (int q = 0; q < LANES; ++q) {
      if ((x.mask >> q) & 1u) {
        const TLane& l = x.lane[q];
        if (dp::intersects(l.idx[0], l.idx[1], l.idx[2])) {
          if (x.k0 && x.zero) {
            if (cnt) ++culled_degenerate;
          } else {
            const dp::VertexIndex ray = dp::ray_of(l.idx[0], l.idx[1], l.idx[2]);
            uint32_t addr = 0;
            if (dp::fb_address(g, ray, &addr)) {
              if (cnt) {
                ++hits;
                if (l.sat) ++t_saturations;
              }
              o.addr[q] = addr;
              o.key[q] = dp::fb_key(l.t, x.code);
              o.mask |= 1u << q;
            } else if (cnt) {
              ++off_screen;
            }
          }
        }
      }
    }
    return o.mask != 0 || o.eop;
  }

 public:
  void run() {
    bool rdy = true, hold_v = false, out_v = false;
    TBundle<LANES> hold;
    WBundle<LANES> o;
    culled_degenerate = off_screen = hits = t_saturations = 0;
    act.clear();
    in_ready.write(true);
    out_valid.write(false);
    bool ov_q = false, rdy_q = true;  // what the output signals hold (written only on a change)
    regs_ = cfg.read().regs;  // the frame registers are stable from reset to frame_done
    wait();
    while (true) {
      const bool taken = out_v && out_ready.read();
      if (taken) { out_v = false; ++act.out; }
      const bool arrived = rdy && in_valid.read();
      if (arrived) ++act.in;
      if (out_v) ++act.stall;
      if (!out_v && (arrived || hold_v)) {
        if (compute(hold_v ? hold : in_data.read(), regs_, count_en.read(), o)) {
          out_data.write(o);
          out_v = true;
        }
        hold_v = false;
      } else if (arrived) {
        hold = in_data.read();
        hold_v = true;
      } else if (!out_v && !hold_v) {
        ++act.idle;
      }
      rdy = !hold_v;
      if (out_v != ov_q) {
        out_valid.write(out_v);
        ov_q = out_v;
      }
      if (rdy != rdy_q) {
        in_ready.write(rdy);
        rdy_q = rdy;
      }
      wait();
    }
  }
};

}  // namespace ptp::hw
