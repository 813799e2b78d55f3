#pragma once
// Fig. 3's position-index block for the strip vertices: N_z, N_y (eqs. 4, 6) of each vertex, one
// vertex per clock (dp::ray_index_hw: two quotients sharing the divisor 2l). A vertex nearer than
// l_near gets no index (its triangles are culled), as dp::load_vertex does.
//
// Fig. 3 draws this block beside the t and normal blocks, after the splitter. The indices are a
// function of the vertex alone, so computing them once per strip vertex before the split decision
// gives the same numbers with one divider pair per vertex instead of three per triangle; the
// splitter's lanes compute the indices of the child vertices they create (splitter.hpp).
// The handshake is the shared stage wrapper (stage.hpp).
#include <systemc>

#include "hw/datapath/hw_forms.hpp"
#include "hw/modules/channels.hpp"
#include "hw/modules/stage.hpp"

namespace ptp::hw {

struct IndexUnit : Stage {
  sc_core::sc_in<StageVertex> in_data;
  sc_core::sc_out<StageVertex> out_data;

  explicit IndexUnit(sc_core::sc_module_name n) : Stage(n) {}

  void reset_block() override {}
  void latch() override { hold_ = in_data.read(); }
  bool accept(bool from_skid) override {
    StageVertex o;  // the output register's next value (a local: a member written only here
                    // would be a latch in ICSC's combinational next-state function)
    if (from_skid)  // (an if, not ?: — ICSC has no conditional operator on records)
      o = hold_;
    else
      o = in_data.read();
    if (!o.eop) {
      if (o.l >= regs_.l_near) {
        dp::VertexState s;
        o.get_state(s);
        o.set_index(dp::ray_index_hw(s));
      } else {
        o.n_z = 0;
        o.n_y = 0;
      }
    }
    out_data.write(o);
    return true;
  }

 private:
  StageVertex hold_;  // the skid register
};

}  // namespace ptp::hw
