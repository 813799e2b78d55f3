#pragma once
// The host side of the frame-buffer read-back (testbench): takes every beat (always ready),
// unpacks the stored words into the host's FrameBuffer, notes the clock at which the hardware left
// reset and the one at which it raised frame_done, and pauses the simulation there (alone) or
// stops the gated clock there (co-simulated with the bus, whose host ends the segment). rows_done
// and progress_event() tell the bus's read-back how far the frame has come back.
#include <cstdint>

#include <systemc>

#include "hw/modules/channels.hpp"
#include "hw/modules/fb_ram.hpp"
#include "models/cycle/gated_clock.hpp"
#include "models/fb/framebuffer.hpp"

namespace ptp::cycle {

class ReadbackSink : public sc_core::sc_module {
 public:
  sc_core::sc_in<bool> clk;
  sc_core::sc_in<bool> rst;
  sc_core::sc_in<bool> rb_valid;
  sc_core::sc_in<hw::ReadbackBeat> rb_data;
  sc_core::sc_out<bool> rb_ready;
  sc_core::sc_in<bool> frame_done;

  FrameBuffer* fb = nullptr;
  bool released = false, done = false;
  sc_core::sc_time t_release, t_done;
  uint64_t beats = 0;
  bool stall_every_other = false;  // testbenches: withhold ready on every other clock
  bool pause_at_done = true;       // sc_pause() at frame_done
  GatedClock* stop_clock = nullptr;  // stopped at frame_done (co-simulation)
  uint64_t rows_done = 0;          // sample rows of the frame whose read-back is complete
  const sc_core::sc_event& progress_event() const { return progress_; }

  SC_HAS_PROCESS(ReadbackSink);
  explicit ReadbackSink(sc_core::sc_module_name n) : sc_core::sc_module(n) {
    // No static sensitivity: a statically sensitive process costs every edge even while it waits
    // on something else. Each call picks its next wake-up (the next rising edge, or rb_valid /
    // frame_done rising while there is nothing to take).
    SC_METHOD(tick);
  }

  void arm(FrameBuffer* target) {
    fb = target;
    released = done = false;
    beats = 0;
    rows_done = 0;
  }

 private:
  bool ready_ = true, ready_q_ = false;
  bool toggle_ = false;
  sc_core::sc_event progress_;
  void tick() {
    next_trigger(clk.posedge_event());
    if (!clk.posedge()) return;  // initialisation, or woken by rb_valid / frame_done: from the next edge on
    if (rst.read()) {
      ready_ = ready_q_ = true;
      rb_ready.write(true);
      return;
    }
    if (!released) {
      released = true;
      t_release = sc_core::sc_time_stamp();
    }
    if (ready_ && rb_valid.read() && fb) {
      const hw::ReadbackBeat& b = rb_data.read();
      ++beats;
      for (int q = 0; q < hw::FB_BANKS; ++q) {  // a 2 x 2 block: bank q at row + q/2, column + q%2
        const uint64_t a = uint64_t(b.addr) + uint64_t(q >> 1) * uint64_t(fb->ws()) + uint64_t(q & 1);
        if (a < fb->key.size()) fb->key[a] = hw::fb_unpack(b.word(q));
      }
      // beats come in row-pair order: the rows above this beat's are complete, and its own two
      // when it is the last column pair
      const uint64_t ws = uint64_t(fb->ws()), row = b.addr / ws, col = b.addr % ws;
      const uint64_t rows = row + (col + 2 >= ws ? 2 : 0);
      if (rows > rows_done) rows_done = rows;
      progress_.notify(sc_core::SC_ZERO_TIME);
    }
    if (!done && frame_done.read()) {
      done = true;
      t_done = sc_core::sc_time_stamp();
      rows_done = fb ? uint64_t(fb->hs()) : 0;
      progress_.notify(sc_core::SC_ZERO_TIME);
      if (stop_clock) stop_clock->stop();
      if (pause_at_done) sc_core::sc_pause();
    }
    toggle_ = !toggle_;
    ready_ = stall_every_other ? toggle_ : true;
    if (ready_ != ready_q_) {
      rb_ready.write(ready_);
      ready_q_ = ready_;
    }
    // nothing to take until the read-back starts or the frame ends: sleep until then
    if (!stall_every_other && !rb_valid.read() && !frame_done.read())
      next_trigger(rb_valid.posedge_event() | frame_done.posedge_event());  // (replaces the edge)
  }
};

}  // namespace ptp::cycle
