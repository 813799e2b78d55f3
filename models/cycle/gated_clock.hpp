#pragma once
// The cycle model's clock (testbench side). Every block is an SC_CTHREAD on the rising edge and
// nothing in the design looks at the clock's level, so the clock is a pulse: it rises at the start
// of each period and falls one delta cycle later, at the same simulated time (after the rising
// edge's processes have run and their writes are visible: the VCD tracer samples there). That is
// one timed event per clock instead of sc_clock's two, and, being gated, it schedules nothing
// between frames, so an idle processor costs the simulation nothing (other SystemC models in the
// same process, such as the bus model, run without its edges). The first rising edge comes at
// start().
#include "hw/modules/channels.hpp"

#include <systemc>

namespace ptp::cycle {

class GatedClock : public sc_core::sc_module {
 public:
  hw::link<bool> sig;

  SC_HAS_PROCESS(GatedClock);
  GatedClock(sc_core::sc_module_name n, const sc_core::sc_time& period)
      : sc_core::sc_module(n), sig("sig"), period_(period) {
    SC_METHOD(tick);
    sensitive << edge_;  // static sensitivity to one event: cheaper than next_trigger
    dont_initialize();
  }
  const sc_core::sc_time& period() const { return period_; }
  void start() {
    if (run_) return;
    run_ = true;
    if (!pending_) {
      edge_.notify(sc_core::SC_ZERO_TIME);
      pending_ = true;
    }
  }
  void stop() { run_ = false; }  // no rising edge after this
  // After stop(): run again from the next rising edge on the clock's period grid (after the last
  // one), so the clocks are where they would have been. Returns the clocks that were not simulated.
  uint64_t resume() {
    if (run_) return 0;
    run_ = true;
    if (pending_) return 0;  // the falling edge is still to come and schedules the next rising one
    const sc_core::sc_time now = sc_core::sc_time_stamp();
    uint64_t k = 1;
    if (now > last_rise_ + period_) k = uint64_t((now - last_rise_) / period_ - 1e-9) + 1;
    const sc_core::sc_time next = last_rise_ + period_ * double(k);
    edge_.notify(next > now ? next - now : sc_core::SC_ZERO_TIME);
    pending_ = true;
    return k - 1;
  }

 private:
  void tick() {
    pending_ = false;
    if (level_) {  // one delta after the rising edge
      level_ = false;
      sig.write(false);
      if (run_) {
        edge_.notify(period_);
        pending_ = true;
      }
    } else if (run_) {
      level_ = true;
      last_rise_ = sc_core::sc_time_stamp();
      sig.write(true);
      edge_.notify(sc_core::SC_ZERO_TIME);
      pending_ = true;
    }
  }
  sc_core::sc_time period_;
  sc_core::sc_event edge_;
  sc_core::sc_time last_rise_;
  bool run_ = false, level_ = false, pending_ = false;
};

}  // namespace ptp::cycle
