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
    if (from_skid)  // (an if, not ?: — ICSC has no conditional operator on records)
      x = hold_;
    else
      x = in_data.read();
    o_.first = x.first;
    o_.swap = x.swap;
    o_.eop = x.eop;
    if (!x.eop) {
      o_.v[0] = x.v[0];
      o_.v[1] = x.v[1];
      o_.v[2] = x.v[2];
      dp::stage1(regs_, o_.v, o_.s);
      if (count_en.read()) ++vertices;
    } else {  // the end of the pass carries no vertex: all zero
      for (int q = 0; q < 3; ++q) {
        o_.v[q] = 0;
        o_.s.r[q] = 0;
      }
      o_.s.l = o_.s.d_z = o_.s.d_y = 0;
    }
    out_data.write(o_);
    return true;
  }

 private:
  SrcVertex hold_;  // the skid register
  StageVertex o_;   // the output register (a member: ICSC takes no local of a record holding records)
};

}  // namespace ptp::hw
