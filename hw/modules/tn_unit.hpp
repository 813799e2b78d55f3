#pragma once
// Fig. 3 block 3's intersection-point and normal blocks, one bundle per clock:
//   per lane: V_vm = the vertex nearest the screen (eq. 9, dp::nearest_vertex) and
//             t = |h V_vm|^2 >> t_shift with its saturation flag (eq. 10, dp::t_param);
//   per bundle: the packed face normal of the parent (dp::normal_code, the shifter half of the
//             normal block; the cross product came from the splitter) and its zero flag.
// The position indices and their remainders ride along unchanged to the intersection-fact block. The handshake is the
// shared stage wrapper (stage.hpp).
#include <systemc>

#include "hw/datapath/datapath.hpp"
#include "hw/modules/channels.hpp"
#include "hw/modules/stage.hpp"

namespace ptp::hw {

template <int LANES>
struct TNUnit : Stage {
  sc_core::sc_in<SplitHeader> in_hdr;
  Lanes<sc_core::sc_in<TriLane>, LANES> in_lane;  // (one lane: a plain port, channels.hpp "a block's lanes")
  sc_core::sc_out<TBundle<LANES>> out_data;

  explicit TNUnit(sc_core::sc_module_name n) : Stage(n) {}

  void reset_block() override {}
  void latch() override {
    hold_hdr_ = in_hdr.read();
    for (int q = 0; q < LANES; ++q) {
      if ((hold_hdr_.mask >> q) & 1u) {
        TriLane x;
        lane_read(in_lane, q, x);
        lane_set(hold_lane_, q, x);
      }
    }
  }
  // The bundle from the skid buffer (from_skid) or straight from the input signals.
  bool accept(bool from_skid) override {
    SplitHeader h;  // the header and the lane being transformed (locals: wires)
    TriLane x;
    TBundle<LANES> o;  // the output register's next value (dead lanes stay zero: not part of its value;
                       // a local: a member written only here would be a latch in ICSC's next-state function)
    if (from_skid)  // (ifs, not ?: — ICSC has no conditional operator on records)
      h = hold_hdr_;
    else
      h = in_hdr.read();
    dp::Cross cross;
    h.get_face(cross);
    o.mask = h.mask;
    o.k0 = h.k0;
    o.eop = h.eop;
    o.zero = cross.zero();
    o.code = 0;
    if (h.mask) o.code = dp::normal_code(cross);
    for (int q = 0; q < LANES; ++q) {
      if ((h.mask >> q) & 1u) {
        if (from_skid)
          lane_get(hold_lane_, q, x);
        else
          lane_read(in_lane, q, x);
        dp::VertexState s0, s1, s2, sm;
        x.get_state(0, s0);
        x.get_state(1, s1);
        x.get_state(2, s2);
        const int m = dp::nearest_vertex(s0, s1, s2);
        x.get_state(m, sm);
        bool sat = false;
        TLane t;
        copy_lane_index(t, x);
        t.t = dp::t_param(sm, this->regs_.t_shift, sat);
        t.sat = sat;
        o.set_lane(q, t);
      }
    }
    out_data.write(o);
    return true;
  }

 private:
  SplitHeader hold_hdr_;  // the skid register
  Lanes<TriLane, LANES> hold_lane_;
};

}  // namespace ptp::hw
