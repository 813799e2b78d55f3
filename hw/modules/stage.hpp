#pragma once
// One pipeline register stage with the valid/ready handshake of docs/hw.md, written once: every
// block of Fig. 3 between the stream decoder and the frame-buffer writer (vertex unit, index unit,
// splitter, t/normal unit, intersection-fact unit) is this clocked wrapper around its own per-block
// transform. The wrapper owns the handshake; the block owns the datapath between the registers.
//
// A clock of the wrapper (one SC_CTHREAD on the rising edge, synchronous reset):
//   1. the output register was taken if out_valid && out_ready (then it is free);
//   2. an input arrived if in_ready && in_valid;
//   3. if the output register is free: a block still working on an earlier item (the splitter
//      issuing children) continues it; else the skid buffer's item, else the arriving item, goes
//      through the block's transform (one call site, on the item chosen; it may or may not fill
//      the output register), and if that left the block busy (a split started) the continuation
//      gives its first output in the same clock (again one call site); a pipelined block
//      (drains(): the index unit) gets the transform call in a clock with no item too, as a
//      bubble (from_skid with its skid empty), so what is in flight moves on;
//      an arrival not used in this clock goes to the one-entry skid buffer;
//   4. in_ready for the next edge = the skid buffer is empty (a registered ready: nothing
//      combinational crosses a block boundary, and back-pressure stalls instead of dropping).
// Output signals are written only when they change.
//
// The block (struct D : Stage) overrides
//   void reset_block()           its reset section (status registers, state); regs_ is loaded
//   void latch()                 copy the input signals into its skid register
//   bool accept(bool from_skid)  the transform of the skid's item or the input signals' item:
//                                writes the output signals and returns true if it filled the
//                                output register
//   bool drains()                (optional, a constant) the transform is a pipeline: it is called
//                                in every clock the output register is free, an empty one as
//                                accept(true) with the skid empty (the block keeps its skid's
//                                valid bit: latch() sets it, accept(true) clears it); the
//                                pipeline holds while the output register is stalled
//   bool busy()                  (optional) an item still needs outputs; then
//   bool resume(bool first)      gives the next (returns true if it filled the output register;
//                                first: in the clock accept() started the item)
// and has its own data ports (a block's payload may be one signal or a header and lane signals).
//
// The hooks are virtual functions of the module class. (They were a CRTP base,
// static_cast<D&>(*this), until the synthesizer rejected the downcast: ICSC has no base-to-derived
// cast, "Unsupported cast kind in ExplicitCastExpr"; it resolves a module's virtual calls at
// elaboration, so the RTL has no dispatch, docs/hw.md "Through a real synthesizer".)
#include <systemc>

#include "hw/modules/channels.hpp"

namespace ptp::hw {

struct Stage : sc_core::sc_module {
  sc_core::sc_in<bool> clk;
  sc_core::sc_in<bool> rst;
  sc_core::sc_in<FrameCfg> cfg;
  sc_core::sc_in<bool> count_en;  // counters count only during the frame's first pass

  sc_core::sc_in<bool> in_valid;
  sc_core::sc_out<bool> in_ready;
  sc_core::sc_out<bool> out_valid;
  sc_core::sc_in<bool> out_ready;

  StageActivity act;  // status registers: transfers, stalls, idle clocks

  SC_HAS_PROCESS(Stage);
  explicit Stage(sc_core::sc_module_name n) : sc_core::sc_module(n) {
    SC_CTHREAD(run, clk.pos());
    reset_signal_is(rst, true);
  }

  virtual void reset_block() = 0;
  virtual void latch() = 0;
  virtual bool accept(bool from_skid) = 0;
  // Defaults for blocks that finish every item in the clock that accepts it.
  virtual bool busy() const { return false; }
  virtual bool drains() const { return false; }  // a pipelined transform (above)
  virtual bool resume(bool first) { return first && false; }  // (first read: ICSC takes no unnamed parameter, I10)

 protected:
  CfgRegs regs_;  // the frame registers, stable from reset to frame_done (flat: a register
                  // array is copied as a whole by ICSC, which Yosys rejects, finding I7)
  // The frame registers as the datapath's record, for a transform's calls (a local: wires).
  void frame_regs(dp::FrameRegs& g) const { regs_.get_regs(g); }

 public:
  void run() {
    bool rdy = true, hold_v = false, out_v = false;
    act.clear();
    in_ready.write(true);
    out_valid.write(false);
    bool ov_q = false, rdy_q = true;  // what the output signals hold (written only on a change)
    load_regs(cfg.read(), regs_);
    reset_block();
    wait();
    while (true) {
      if (out_v && out_ready.read()) {
        out_v = false;
        ++act.out;
      }
      const bool arrived = rdy && in_valid.read();
      if (arrived) ++act.in;
      if (out_v) ++act.stall;
      bool used = false;
      if (!out_v) {
        bool first = false;  // (not a const local from a call: ICSC's finding I11, docs/hw.md)
        if (!busy()) {
          first = true;
          if (!hold_v && !arrived) ++act.idle;
          if (hold_v || arrived || drains()) {
            // One call of the transform on the item chosen (the skid's first): ICSC inlines each
            // call site and joins the thread state at every branch, so two calls cost two copies
            // of the datapath in the RTL (docs/hw.md, the splitter's diagnosis). A pipelined
            // block's clock without an item is a call from the (empty) skid: a bubble.
            const bool from_skid = hold_v || !arrived;
            out_v = accept(from_skid);
            if (from_skid) {
              hold_v = false;
            } else {
              used = true;
            }
          }
        }
        // The continuation, one call site too: an item the transform left busy (a split it
        // started) gives its first output in the same clock, then one a clock.
        if (busy()) out_v = resume(first);
      }
      if (arrived && !used) {
        latch();
        hold_v = true;
      }
      rdy = !hold_v;
      write_on_change(out_valid, out_v, ov_q);
      write_on_change(in_ready, rdy, rdy_q);
      wait();
    }
  }
};

}  // namespace ptp::hw
