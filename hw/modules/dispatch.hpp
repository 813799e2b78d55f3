#pragma once
// The processor's input port (Fig. 3's first block, before the units' stream decoders, decoder.hpp).
//
// StreamDispatch takes the host's packets (channels.hpp: a descriptor beat per chunk of the encoded
// stream, then the chunk's words; an end packet per pass) one 128-bit beat per clock and hands
// each chunk whole to the unit with the fewest chunks outstanding (lowest number after the last
// one chosen on a tie), and the end of the pass to every unit. After the end packet it takes
// nothing more until the frame buffer's pass_done: the next pass's stream waits at the port (on
// the bus, that back-pressures the host), so every unit's blocks see one pass at a time.
#include <cstdint>

#include <systemc>

#include "hw/modules/channels.hpp"

namespace ptp::hw {

struct StreamDispatch : sc_core::sc_module {
  sc_core::sc_in<bool> clk;
  sc_core::sc_in<bool> rst;
  sc_core::sc_in<bool> pass_done;  // the frame buffer's next pass: take the replayed stream

  sc_core::sc_in<bool> in_valid;  // the host's packets
  sc_core::sc_in<StreamBeat> in_data;
  sc_core::sc_out<bool> in_ready;

  sc_core::sc_vector<sc_core::sc_out<bool>> out_valid;  // one beat channel per unit's decoder
  sc_core::sc_vector<sc_core::sc_out<StreamBeat>> out_data;
  sc_core::sc_vector<sc_core::sc_in<bool>> out_ready;
  sc_core::sc_vector<sc_core::sc_in<bool>> chunk_done;

  // status registers
  StageActivity act;          // in/out: beats; idle: clocks with nothing at the port
  uint64_t chunks = 0;        // chunk packets handed out (all passes)
  uint64_t wait_pass = 0;     // clocks the port was held after an end packet, waiting for pass_done
  uint64_t chunks_to[MAX_UNITS] = {};
  // registers exposed to the trace
  int r_target = 0;

  SC_HAS_PROCESS(StreamDispatch);
  StreamDispatch(sc_core::sc_module_name n, int units)
      : sc_core::sc_module(n), out_valid("out_valid", units), out_data("out_data", units),
        out_ready("out_ready", units), chunk_done("chunk_done", units), units_(units) {
    SC_CTHREAD(run, clk.pos());
    reset_signal_is(rst, true);
  }

 private:
  const int units_;
  StreamBeat fifo0_, fifo1_;  // the input register and its skid entry (by number, not an array:
                              // ICSC remarks on a reference to fifo_[head], I7 on an array register)
  uint32_t load_[MAX_UNITS] = {};
  bool done_q_[MAX_UNITS] = {};
  bool vq_[MAX_UNITS] = {};

 public:
  void run() {
    uint32_t head = 0, count = 0, left = 0;
    int target = 0, bcast = 0, rr = 0, out_u = 0;
    bool out_v = false, rdy = true, rdy_q = true, waiting = false;
    act.clear();
    chunks = 0;
    wait_pass = 0;
    for (int u = 0; u < MAX_UNITS; ++u) {
      load_[u] = 0;
      done_q_[u] = false;
      vq_[u] = false;
      chunks_to[u] = 0;
      if (u < units_) out_valid[u].write(false);
    }
    in_ready.write(true);
    r_target = 0;
    wait();
    while (true) {
      if (out_v && out_ready[out_u].read()) {
        out_v = false;
        ++act.out;
      }
      if (out_v) ++act.stall;
      if (rdy && in_valid.read()) {
        if (((head + count) & 1u) == 0) {
          fifo0_ = in_data.read();
        } else {
          fifo1_ = in_data.read();
        }
        ++count;
        ++act.in;
      }
      for (int u = 0; u < MAX_UNITS; ++u) {  // chunks finished by the decoders
        if (u >= units_) break;
        const bool d = chunk_done[u].read();
        if (d != done_q_[u]) {
          done_q_[u] = d;
          --load_[u];
        }
      }
      if (pass_done.read()) waiting = false;
      if (waiting) ++wait_pass;
      if (!out_v && count > 0 && !waiting) {
        StreamBeat b = fifo0_;  // a copy of the head entry (no reference at a variable index)
        if (head != 0) b = fifo1_;
        bool pop = true;
        if (left > 0) {  // a word beat of the current chunk
          out_u = target;
          --left;
        } else if ((b.w0 & 3u) == PKT_END) {  // the end of the pass, to every unit in turn
          out_u = bcast;
          ++bcast;
          pop = bcast >= units_;
          if (pop) {
            bcast = 0;
            waiting = true;
          }
        } else {  // a chunk descriptor: the unit with the fewest chunks outstanding
          int best = rr;
          for (int i = 0; i < MAX_UNITS; ++i) {
            if (i >= units_) break;
            int u = rr + i;
            if (u >= units_) u -= units_;
            if (load_[u] < load_[best]) best = u;
          }
          target = best;
          rr = best + 1 >= units_ ? 0 : best + 1;
          ++load_[best];
          ++chunks;
          ++chunks_to[best];
          left = uint32_t(b.w1);
          out_u = best;
        }
        out_data[out_u].write(b);
        out_v = true;
        if (pop) {
          head ^= 1u;
          --count;
        }
      } else if (!out_v && count == 0) {
        ++act.idle;
      }
      r_target = target;
      rdy = count < 2;
      write_on_change(in_ready, rdy, rdy_q);
      for (int u = 0; u < MAX_UNITS; ++u) {
        if (u >= units_) break;
        const bool v = out_v && out_u == u;  // (write_on_change's compare, without a reference to vq_[u])
        if (v != vq_[u]) {
          out_valid[u].write(v);
          vq_[u] = v;
        }
      }
      wait();
    }
  }
};

}  // namespace ptp::hw
