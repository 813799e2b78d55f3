#pragma once
// Fig. 3 block 1, the l, d_z, d_y calculation block: one strip vertex per clock in, its stage-1
// state (r = V - h, l, d_z, d_y: dp::stage1) one clock later. Counts vertices_stage1 for the
// strip vertices. The handshake is the shared stage wrapper (stage.hpp).
#include <systemc>

#include "hw/datapath/datapath.hpp"
#include "hw/modules/channels.hpp"
#include "hw/modules/stage.hpp"

namespace ptp::hw {

struct VertexUnit : Stage {
  sc_core::sc_in<SrcVertex> in_data;
  sc_core::sc_out<StageVertex> out_data;

  // status registers
  uint64_t vertices = 0;

  explicit VertexUnit(sc_core::sc_module_name n) : Stage(n) {}

  void reset_block() override { vertices = 0; }
  void latch() override { hold_ = in_data.read(); }
  bool accept(bool from_skid) override {
    SrcVertex x;
    StageVertex o;       // the output register's next value (all zero: the fields' initializers; a
                         // local: a member written only here would be a latch in ICSC's next-state function)
    dp::VertexState s;   // stage 1's result
    if (from_skid)  // (an if, not ?: — ICSC has no conditional operator on records)
      x = hold_;
    else
      x = in_data.read();
    o.first = x.first;
    o.swap = x.swap;
    o.eop = x.eop;
    if (!x.eop) {  // (the end of the pass carries no vertex: o stays all zero)
      int32_t v[3];
      dp::FrameRegs g;
      x.get_v(v);
      o.set_v(v);
      frame_regs(g);
      dp::stage1(g, v, s);
      o.set_state(s);
      if (count_en.read()) ++vertices;
    }
    out_data.write(o);
    return true;
  }

 private:
  SrcVertex hold_;  // the skid register
};

}  // namespace ptp::hw
