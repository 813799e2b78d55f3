#pragma once
// The cycle model's clock (testbench side): a 50 % duty-cycle bool signal that toggles only while a
// frame runs. Between frames it is parked low and schedules nothing, so an idle processor costs
// the simulation nothing (other SystemC models in the same process, such as the bus model, run
// without its edges). The first rising edge comes at start().
#include <systemc>

namespace ptp::cycle {

class GatedClock : public sc_core::sc_module {
 public:
  sc_core::sc_signal<bool> sig;

  SC_HAS_PROCESS(GatedClock);
  GatedClock(sc_core::sc_module_name n, const sc_core::sc_time& period)
      : sc_core::sc_module(n), sig("sig"), period_(period), half_(period / 2) {
    SC_METHOD(tick);
    sensitive << start_;
    dont_initialize();
  }
  const sc_core::sc_time& period() const { return period_; }
  void start() {
    if (run_) return;
    run_ = true;
    if (!pending_) start_.notify(sc_core::SC_ZERO_TIME);
  }
  void stop() { run_ = false; }  // after the next falling edge, no more edges

 private:
  void tick() {
    pending_ = false;
    if (level_) {
      level_ = false;
      sig.write(false);
    } else {
      if (!run_) return;
      level_ = true;
      sig.write(true);
    }
    if (run_ || level_) {
      next_trigger(half_);
      pending_ = true;
    }
  }
  sc_core::sc_time period_, half_;
  sc_core::sc_event start_;
  bool run_ = false, level_ = false, pending_ = false;
};

}  // namespace ptp::cycle
