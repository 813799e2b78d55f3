#pragma once
// Fig. 3 block 3's intersection-point and normal blocks, one bundle per clock:
//   per lane: V_vm = the vertex nearest the screen (eq. 9, dp::nearest_vertex) and
//             t = |h V_vm|^2 >> t_shift with its saturation flag (eq. 10, dp::t_param);
//   per bundle: the packed face normal of the parent (dp::normal_code, the shifter half of the
//             normal block; the cross product came from the splitter) and its zero flag.
// The position indices ride along unchanged to the intersection-fact block.
#include <systemc>

#include "hw/datapath/datapath.hpp"
#include "hw/modules/channels.hpp"

namespace ptp::hw {

template <int LANES>
struct TNUnit : sc_core::sc_module {
  sc_core::sc_in<bool> clk;
  sc_core::sc_in<bool> rst;
  sc_core::sc_in<FrameCfg> cfg;

  sc_core::sc_in<bool> in_valid;
  sc_core::sc_in<SplitHeader> in_hdr;
  sc_core::sc_in<TriLane> in_lane[LANES];
  sc_core::sc_out<bool> in_ready;

  sc_core::sc_out<bool> out_valid;
  sc_core::sc_out<TBundle<LANES>> out_data;
  sc_core::sc_in<bool> out_ready;

  StageActivity act;

  SC_HAS_PROCESS(TNUnit);
  explicit TNUnit(sc_core::sc_module_name n) : sc_core::sc_module(n) {
    SC_CTHREAD(run, clk.pos());
    reset_signal_is(rst, true);
  }

 private:
  dp::FrameRegs regs_;
  SplitHeader hold_hdr_;
  TriLane hold_lane_[LANES];

  // The bundle from the skid buffer (from_hold) or straight from the input signals.
  void compute(bool from_hold, int t_shift, TBundle<LANES>& o) {
    const SplitHeader& h = from_hold ? hold_hdr_ : in_hdr.read();
    o.mask = h.mask;
    o.k0 = h.k0;
    o.eop = h.eop;
    o.zero = h.cross.zero();
    o.code = h.mask ? dp::normal_code(h.cross) : 0;
    for (int q = 0; q < LANES; ++q) {
      if ((h.mask >> q) & 1u) {
        const TriLane& x = from_hold ? hold_lane_[q] : in_lane[q].read();
        const int m = dp::nearest_vertex(x.s[0], x.s[1], x.s[2]);
        bool sat = false;
        o.lane[q].t = dp::t_param(x.s[m], t_shift, &sat);
        o.lane[q].sat = sat;
        o.lane[q].idx[0] = x.idx[0];
        o.lane[q].idx[1] = x.idx[1];
        o.lane[q].idx[2] = x.idx[2];
      }
    }
  }

 public:
  void run() {
    bool rdy = true, hold_v = false, out_v = false;
    TBundle<LANES> o;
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
        compute(hold_v, regs_.t_shift, o);
        out_data.write(o);
        out_v = true;
        hold_v = false;
      } else if (arrived) {
        hold_hdr_ = in_hdr.read();
        for (int q = 0; q < LANES; ++q)
          if ((hold_hdr_.mask >> q) & 1u) hold_lane_[q] = in_lane[q].read();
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
