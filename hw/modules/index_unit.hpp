#pragma once
// Fig. 3's position-index block for the strip vertices: N_z, N_y (eqs. 4, 6) of each vertex, one
// vertex per clock (dp::ray_index_hw: two quotients sharing the divisor 2l). A vertex nearer than
// l_near gets no index (its triangles are culled), as dp::load_vertex does.
//
// Fig. 3 draws this block beside the t and normal blocks, after the splitter. The indices are a
// function of the vertex alone, so computing them once per strip vertex before the split decision
// gives the same numbers with one divider pair per vertex instead of three per triangle; the
// splitter's lanes compute the indices of the child vertices they create (splitter.hpp).
#include <systemc>

#include "hw/datapath/hw_forms.hpp"
#include "hw/modules/channels.hpp"

namespace ptp::hw {

SC_MODULE(IndexUnit) {
  sc_core::sc_in<bool> clk;
  sc_core::sc_in<bool> rst;
  sc_core::sc_in<FrameCfg> cfg;

  sc_core::sc_in<bool> in_valid;
  sc_core::sc_in<StageVertex> in_data;
  sc_core::sc_out<bool> in_ready;

  sc_core::sc_out<bool> out_valid;
  sc_core::sc_out<StageVertex> out_data;
  sc_core::sc_in<bool> out_ready;

  StageActivity act;

 private:
  dp::FrameRegs regs_;

 public:
  SC_CTOR(IndexUnit) {
    SC_CTHREAD(run, clk.pos());
    reset_signal_is(rst, true);
  }

  void run() {
    bool rdy = true, hold_v = false, out_v = false;
    StageVertex hold;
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
        StageVertex o = hold_v ? hold : in_data.read();
        if (!o.eop) {
          const bool near_ok = o.s.l >= regs_.l_near;
          o.idx = near_ok ? dp::ray_index_hw(o.s) : dp::VertexIndex{0, 0};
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
