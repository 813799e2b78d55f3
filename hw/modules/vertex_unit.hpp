#pragma once
// Fig. 3 block 1, the l, d_z, d_y calculation block: one strip vertex per clock in, its stage-1
// state (r = V - h, l, d_z, d_y: dp::stage1) one clock later. Counts vertices_stage1 for the
// strip vertices. The handshake is the shared stage wrapper (stage.hpp).
#include <systemc>

#include "hw/datapath/datapath.hpp"
#include "hw/modules/channels.hpp"
#include "hw/modules/stage.hpp"

namespace ptp::hw {

struct VertexUnit : Stage<VertexUnit> {
  sc_core::sc_in<SrcVertex> in_data;
  sc_core::sc_out<StageVertex> out_data;

  // status registers
  uint64_t vertices = 0;

  explicit VertexUnit(sc_core::sc_module_name n) : Stage<VertexUnit>(n) {}

  void reset_block() { vertices = 0; }
  void latch() { hold_ = in_data.read(); }
  bool accept(bool from_skid) {
    const SrcVertex& x = from_skid ? hold_ : in_data.read();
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
    return true;
  }

 private:
  SrcVertex hold_;  // the skid register
};

}  // namespace ptp::hw
