#pragma once
// Fig. 3 block 4, the intersection-fact block, one bundle per clock. Per lane:
//   eq. (7) (dp::intersects) on the three vertex indices; if it holds,
//     an unsplit triangle with a zero cross product is culled as degenerate (processor.hpp looks
//     at the zero flag only here, when a write would happen);
//     otherwise eq. (8) gives the ray (dp::ray_of) and dp::fb_address its sample: off screen it is
//     counted and dropped; on screen dp::claims decides (always in bbox mode; in exact mode the
//     edge test dp::covers_exact on the remainders: rejected rays are counted as exact_rejected),
//     and a claimed ray is a hit and becomes a write of dp::fb_key(t, code).
// Bundles without a write are not passed on. The handshake is the shared stage wrapper (stage.hpp).
// The status registers are also an output port (`counts`, written when they change): a synthesizer
// keeps a register only when a port reads it, and the host reads them (the RTL in --model rtl).
#include <ostream>
#include <string>

#include <systemc>

#include "hw/datapath/datapath.hpp"
#include "hw/modules/channels.hpp"
#include "hw/modules/stage.hpp"

namespace ptp::hw {

// The fact unit's status registers as one flat record (the `counts` port).
struct FactCounts {
  uint64_t culled_degenerate = 0, off_screen = 0, hits = 0, t_saturations = 0, exact_rejected = 0;
  uint64_t index_saturations = 0;
};
inline bool operator==(const FactCounts& a, const FactCounts& b) {
  return a.culled_degenerate == b.culled_degenerate && a.off_screen == b.off_screen && a.hits == b.hits &&
         a.t_saturations == b.t_saturations && a.exact_rejected == b.exact_rejected &&
         a.index_saturations == b.index_saturations;
}
inline std::ostream& operator<<(std::ostream& o, const FactCounts& x) { return o << "FactCounts{" << x.hits << "}"; }
inline void sc_trace(sc_core::sc_trace_file* tf, const FactCounts& x, const std::string& n) {
  sc_core::sc_trace(tf, x.hits, n + ".hits");
}

template <int LANES>
struct FactUnit : Stage {
  sc_core::sc_in<TBundle<LANES>> in_data;
  sc_core::sc_out<WBundle<LANES>> out_data;
  sc_core::sc_out<FactCounts> counts;  // the status registers below, as the host reads them

  // status registers
  uint64_t culled_degenerate = 0, off_screen = 0, hits = 0, t_saturations = 0, exact_rejected = 0;
  uint64_t index_saturations = 0;  // lanes arriving with a saturated N_z/N_y (stage "index")

  explicit FactUnit(sc_core::sc_module_name n) : Stage(n) {}

  void reset_block() override {
    culled_degenerate = 0;
    off_screen = 0;
    hits = 0;
    t_saturations = 0;
    index_saturations = 0;
    exact_rejected = 0;
    FactCounts k;  // (all zero)
    counts.write(k);
  }
  void latch() override { hold_ = in_data.read(); }
  // Returns whether the bundle produced a write (or carries the end of the pass).
  bool accept(bool from_skid) override {
    TBundle<LANES> x;  // the bundle being compared (a local: wires)
    WBundle<LANES> o;  // the output register's next value (a local, as in the other blocks)
    if (from_skid)  // (an if, not ?: — ICSC has no conditional operator on records)
      x = hold_;
    else
      x = in_data.read();
    dp::FrameRegs g;
    this->frame_regs(g);
    const bool cnt = this->count_en.read();
    o.mask = 0;
    o.eop = x.eop;
    for (int q = 0; q < LANES; ++q) {
      if ((x.mask >> q) & 1u) {
        const TLane l = x.lane(q);
        const dp::VertexIndex i0 = l.index(0), i1 = l.index(1), i2 = l.index(2);
        if (cnt && dp::index_saturated(i0, i1, i2)) ++index_saturations;
        if (dp::intersects(i0, i1, i2)) {
          if (x.k0 && x.zero) {
            if (cnt) ++culled_degenerate;
          } else {
            const dp::VertexIndex ray = dp::ray_of(i0, i1, i2);
            uint32_t addr = 0;
            const dp::VertexFrac f0 = l.frac(0), f1 = l.frac(1), f2 = l.frac(2);
            if (!dp::fb_address(g, ray, addr)) {
              if (cnt) ++off_screen;
            } else if (!dp::claims(g, i0, i1, i2, f0, f1, f2, ray)) {
              if (cnt) ++exact_rejected;
            } else {
              if (cnt) {
                ++hits;
                if (l.sat) ++t_saturations;
              }
              o.set_write(q, addr, dp::fb_key(l.t, x.code));
              o.mask |= 1u << q;
            }
          }
        }
      }
    }
    if (cnt) {  // (the counters move only while count_en is high)
      FactCounts k;
      k.culled_degenerate = culled_degenerate;
      k.off_screen = off_screen;
      k.hits = hits;
      k.t_saturations = t_saturations;
      k.exact_rejected = exact_rejected;
      k.index_saturations = index_saturations;
      counts.write(k);
    }
    const bool filled = o.mask != 0 || o.eop;  // (one return at the end, for the synthesizer)
    if (filled) out_data.write(o);
    return filled;
  }

 private:
  TBundle<LANES> hold_;  // the skid register
};

}  // namespace ptp::hw
