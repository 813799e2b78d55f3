#pragma once
// Fig. 3 block 3's intersection-point and normal blocks, one bundle per clock:
//   per lane: V_vm = the vertex nearest the screen (eq. 9, dp::nearest_vertex) and
//             t = |h V_vm|^2 >> t_shift with its saturation flag (eq. 10, dp::t_param);
//   per bundle: the packed face normal of the parent (dp::normal_code, the shifter half of the
//             normal block; the cross product came from the splitter) and its zero flag.
// The position indices and their remainders ride along unchanged to the intersection-fact block. The handshake is the
// shared stage wrapper (stage.hpp).
// Two register stages (issue 14, item 3: the one-clock unit was 127 generic gate levels, over the
// 200 MHz budget of about 115; docs/hw.md "The t/normal unit pipelined"): the first takes the
// bundle, picks V_vm and squares its r (dp::t_squares) and packs the normal; the second sums the
// squares, shifts and saturates (dp::t_of_squares) into the output register. LATENCY = 2 clocks
// from the input to the output register, one bundle a clock; the stage register moves when the
// output register is free and holds while it is stalled (stage.hpp's drains()).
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

  static constexpr int LATENCY = 2;  // clocks from the input to the output register

  explicit TNUnit(sc_core::sc_module_name n) : Stage(n) {}

  void reset_block() override {
    held_ = false;
    p_v_ = false;
  }
  bool drains() const override { return true; }
  void latch() override {
    held_ = true;
    hold_hdr_ = in_hdr.read();
    for (int q = 0; q < LANES; ++q) {
      if ((hold_hdr_.mask >> q) & 1u) {
        TriLane x;
        lane_read(in_lane, q, x);
        lane_set(hold_lane_, q, x);
      }
    }
  }
  // The second stage from the stage register into the output register, then the first on the
  // bundle from the skid buffer (from_skid; none if it is empty: a bubble) or the input signals.
  bool accept(bool from_skid) override {
    const bool out = p_v_;
    if (out) {
      TBundle<LANES> f;  // (locals: wires)
      f = p_;
      for (int q = 0; q < LANES; ++q) {
        if ((f.mask >> q) & 1u) {
          dp::TSquares sq;
          lane_get(sq_, q, sq);
          TLane t;
          t = f.lane(q);
          bool sat = false;
          t.t = dp::t_of_squares(sq, this->regs_.t_shift, sat);
          t.sat = sat;
          f.set_lane(q, t);
        }
      }
      out_data.write(f);
    }
    SplitHeader h;  // the header and the lane being transformed (locals: wires)
    TriLane x;
    TBundle<LANES> o;  // the stage register's next value (dead lanes stay zero: not part of its value)
    bool v = true;
    if (from_skid) {  // (ifs, not ?: — ICSC has no conditional operator on records)
      h = hold_hdr_;
      v = held_;
      held_ = false;
    } else {
      h = in_hdr.read();
    }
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
        dp::TSquares sq;
        dp::t_squares(sm, sq);
        lane_set(sq_, q, sq);
        TLane t;
        copy_lane_index(t, x);
        o.set_lane(q, t);
      }
    }
    p_ = o;
    p_v_ = v;
    return out;
  }

 private:
  SplitHeader hold_hdr_;  // the skid register
  Lanes<TriLane, LANES> hold_lane_;
  bool held_ = false;  // it holds a bundle (stage.hpp's skid state, for the bubble of drains())
  // the stage register: the bundle (t and sat not yet filled in), each lane's three squares, and
  // whether it holds a bundle
  TBundle<LANES> p_;
  Lanes<dp::TSquares, LANES> sq_;
  bool p_v_ = false;
};

}  // namespace ptp::hw
