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
  sc_core::sc_in<TriLane> in_lane[LANES];
  sc_core::sc_out<TBundle<LANES>> out_data;

  explicit TNUnit(sc_core::sc_module_name n) : Stage(n) {}

  void reset_block() override {}
  void latch() override {
    hold_hdr_ = in_hdr.read();
    for (int q = 0; q < LANES; ++q)
      if ((hold_hdr_.mask >> q) & 1u) hold_lane_[q] = in_lane[q].read();
  }
  // The bundle from the skid buffer (from_skid) or straight from the input signals.
  bool accept(bool from_skid) override {
    const SplitHeader& h = from_skid ? hold_hdr_ : in_hdr.read();
    o_.mask = h.mask;
    o_.k0 = h.k0;
    o_.eop = h.eop;
    o_.zero = h.cross.zero();
    o_.code = h.mask ? dp::normal_code(h.cross) : 0;
    for (int q = 0; q < LANES; ++q) {
      if ((h.mask >> q) & 1u) {
        const TriLane& x = from_skid ? hold_lane_[q] : in_lane[q].read();
        const int m = dp::nearest_vertex(x.s[0], x.s[1], x.s[2]);
        bool sat = false;
        o_.lane[q].t = dp::t_param(x.s[m], this->regs_.t_shift, &sat);
        o_.lane[q].sat = sat;
        o_.lane[q].idx[0] = x.idx[0];
        o_.lane[q].idx[1] = x.idx[1];
        o_.lane[q].idx[2] = x.idx[2];
        for (int c = 0; c < 3; ++c) o_.lane[q].f[c] = x.f[c];
      }
    }
    out_data.write(o_);
    return true;
  }

 private:
  SplitHeader hold_hdr_;  // the skid register
  TriLane hold_lane_[LANES];
  TBundle<LANES> o_;      // the output bundle (dead lanes keep old bits: not part of its value)
};

}  // namespace ptp::hw
