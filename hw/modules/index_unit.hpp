#pragma once
// Fig. 3's position-index block for the strip vertices: N_z, N_y (eqs. 4, 6) of each vertex, one
// vertex per clock (two quotients sharing the divisor 2l). A vertex nearer than l_near gets no
// index (its triangles are culled), as dp::load_vertex does.
//
// Fig. 3 draws this block beside the t and normal blocks, after the splitter. The indices are a
// function of the vertex alone, so computing them once per strip vertex before the split decision
// gives the same numbers with one divider pair per vertex instead of three per triangle; the
// splitter's lanes compute the indices of the child vertices they create (splitter.hpp).
// The handshake is the shared stage wrapper (stage.hpp).
//
// The divider pair is pipelined (issue 14, item 3; docs/hw.md "A pipelined divider"): the prep
// stage (dp::div_prep: signs, rounding offset, saturation compare, the shifted divisor) and
// STAGES = 15 / K stages of K restoring steps (dp::div_stage), K = 5: LATENCY = 4 registers from
// the input to the output register (the vertex record rides along), one vertex a clock. The
// measured depths (ray_index_pipe4: 90 generic gate levels against 329 in one clock) put it under
// the 200 MHz budget of about 115 levels (docs/hw.md "The target clock"); it is the form with the
// fewest flip-flops that does. The same function as dp::ray_index_hw (tests/test_div_pipe.cpp).
// The pipeline registers are scalar records, one set a stage boundary (no arrays: ICSC copies a
// register array whole, which Yosys rejects, finding I7); they move together when the output
// register is free and hold while it is stalled (stage.hpp's drains()).
#include <systemc>

#include "hw/datapath/div_pipe.hpp"
#include "hw/datapath/hw_forms.hpp"
#include "hw/modules/channels.hpp"
#include "hw/modules/stage.hpp"

namespace ptp::hw {

struct IndexUnit : Stage {
  static constexpr int K = 5;  // restoring steps a stage
  static constexpr int STAGES = dp::div_pipe_stages(dp::DIV_Q, K);
  static_assert(STAGES == 3, "the prep, two stages between, the last into the output register");
  static constexpr int LATENCY = STAGES + 1;  // clocks from the input to the output register

  sc_core::sc_in<StageVertex> in_data;
  sc_core::sc_out<StageVertex> out_data;

  explicit IndexUnit(sc_core::sc_module_name n) : Stage(n) {}

  void reset_block() override {
    held_ = false;
    v0_ = false;
    v1_ = false;
    v2_ = false;
  }
  void latch() override {
    hold_ = in_data.read();
    held_ = true;
  }
  bool drains() const override { return true; }
  bool accept(bool from_skid) override {
    dp::DivState z, y;  // (locals: wires; the registers are copied into them before a call by
                        // reference, as in the splitter)
    // the last stage's steps into the output register
    const bool out = v2_;
    if (out) {
      StageVertex o;
      o = x2_;
      z = z2_;
      y = y2_;
      steps(d2_, z, y);
      if (ix2_) {
        o.n_z = dp::div_result<dp::DIV_Q>(z);
        o.n_y = dp::div_result<dp::DIV_Q>(y);
      } else if (!o.eop) {
        o.n_z = 0;
        o.n_y = 0;
      }
      out_data.write(o);
    }
    // the stages between, the later first (each takes its predecessor's value of the last clock)
    z = z1_;
    y = y1_;
    steps(d1_, z, y);
    z2_ = z;
    y2_ = y;
    d2_ = d1_ >> K;
    x2_ = x1_;
    v2_ = v1_;
    ix2_ = ix1_;
    z = z0_;
    y = y0_;
    steps(d0_, z, y);
    z1_ = z;
    y1_ = y;
    d1_ = d0_ >> K;
    x1_ = x0_;
    v1_ = v0_;
    ix1_ = ix0_;
    // the prep of the item taken (none: a bubble)
    StageVertex i;
    bool v = true;
    if (from_skid) {  // (an if, not ?: — ICSC has no conditional operator on records)
      i = hold_;
      v = held_;
      held_ = false;
    } else {
      i = in_data.read();
    }
    const uint64_t b = uint64_t(2 * i.l);  // both quotients share the divisor 2l
    d0_ = dp::div_prep<dp::DIV_Q>(2 * i.d_z + i.l, b, z);
    dp::div_prep<dp::DIV_Q>(2 * i.d_y + i.l, b, y);
    z0_ = z;
    y0_ = y;
    x0_ = i;
    v0_ = v;
    ix0_ = !i.eop && i.l >= regs_.l_near;
    return out;
  }

 private:
  StageVertex hold_;   // the skid register
  bool held_ = false;  // it holds an item (stage.hpp's skid state, for the bubble of drains())
  // the pipeline registers, a set a stage boundary (after the prep, after 5 steps, after 10; flat
  // scalars and records: ICSC takes no record inside a record): the vertex, whether it is one
  // (v), whether it gets an index (ix: not an end-of-pass mark, l >= l_near), both quotients in
  // flight and their shared shifted divisor
  StageVertex x0_, x1_, x2_;
  dp::DivState z0_, y0_, z1_, y1_, z2_, y2_;
  uint64_t d0_ = 0, d1_ = 0, d2_ = 0;
  bool v0_ = false, v1_ = false, v2_ = false, ix0_ = false, ix1_ = false, ix2_ = false;

  static void steps(uint64_t d, dp::DivState& z, dp::DivState& y) {
    dp::div_stage<K>(d, z);
    dp::div_stage<K>(d, y);
  }
};

}  // namespace ptp::hw
