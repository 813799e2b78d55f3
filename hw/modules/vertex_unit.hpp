#pragma once
// Fig. 3 block 1, the l, d_z, d_y calculation block: one strip vertex per clock in, its stage-1
// state (r = V - h, l, d_z, d_y: dp::stage1) one clock later. Counts vertices_stage1 for the
// strip vertices.
#include <systemc>

#include "hw/datapath/datapath.hpp"
#include "hw/modules/channels.hpp"

namespace ptp::hw {

SC_MODULE(VertexUnit) {
  sc_core::sc_in<bool> clk;
  sc_core::sc_in<bool> rst;
  sc_core::sc_in<FrameCfg> cfg;
  sc_core::sc_in<bool> count_en;  // counters count only during the frame's first pass

  sc_core::sc_in<bool> in_valid;
  sc_core::sc_in<SrcVertex> in_data;
  sc_core::sc_out<bool> in_ready;

  sc_core::sc_out<bool> out_valid;
  sc_core::sc_out<StageVertex> out_data;
  sc_core::sc_in<bool> out_ready;

  // status registers
  uint64_t vertices = 0;
  StageActivity act;

 private:
  dp::FrameRegs regs_;

 public:
  SC_CTOR(VertexUnit) {
    SC_CTHREAD(run, clk.pos());
    reset_signal_is(rst, true);
  }

  void run() {
    bool rdy = true, hold_v = false, out_v = false;
    SrcVertex hold;
    vertices = 0;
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
        const SrcVertex& x = hold_v ? hold : in_data.read();
        StageVertex o;
        o.first = x.first;
        o.swap = x.swap;
        o.eop = x.eop;
        if (!x.eop) {
          o.v[0] = x.v[0];
          o.v[1] = x.v[1];
          o.v[2] = x.v[2];
          dp::stage1(regs_, o.v, o.s);
          if (count_en.read()) ++vertices;
        }
        out_data.write(o);
        out_v = true;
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
