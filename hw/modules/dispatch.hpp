#pragma once
// The processor's input port (Fig. 3's first block, before the units' stream decoders, decoder.hpp).
//
// StreamDispatch takes the host's packets (channels.hpp: a descriptor beat per chunk of the encoded
// stream, then the chunk's words; an end packet per pass) one 128-bit beat per clock and hands
// each chunk whole to the unit with the fewest chunks outstanding (lowest number after the last
// one chosen on a tie), and the end of the pass to every unit. After the end packet it takes
// nothing more until the frame buffer's pass_done: the next pass's stream waits at the port (on
// the bus, that back-pressures the host), so every unit's blocks see one pass at a time.
//
// What synthesis gets (issue 14, docs/hw.md findings I7, I14): KMAX, the most units the dispatcher
// serves, is a template parameter (as the writer's, fb_writer.hpp): with KMAX = 1 (scripts/synth/
// blocks.cpp, Top<L, B, 1>) the unit ports and the unit's load register are plain members
// (UnitPorts, unit_get: channels.hpp), with KMAX = 2 (dispatch_k2, top_k2) two of each, named
// (unit 1's with a 1: out_valid1, load1_; DispatchPorts<2>), with KMAX > 2 (the cycle model's Top)
// sc_vectors and an array as before; the
// chunk_done levels and the out_valid levels are bit masks (bit u), not arrays ICSC copies whole;
// no break or continue in the unit loops (Yosys 0.55 reads neither).
#include <cstdint>
#include <ostream>
#include <string>

#include <systemc>

#include "hw/modules/channels.hpp"

namespace ptp::hw {

// The dispatcher's status registers as one flat record (the `counts` port, written every clock: a
// synthesizer keeps a register only when a port reads it; the host reads these, --model rtl).
struct DispatchCounts {
  uint64_t in = 0, out = 0, stall = 0, idle = 0;  // act
  uint64_t chunks = 0, wait_pass = 0;
};
inline bool operator==(const DispatchCounts& a, const DispatchCounts& b) {
  return a.in == b.in && a.out == b.out && a.stall == b.stall && a.idle == b.idle && a.chunks == b.chunks &&
         a.wait_pass == b.wait_pass;
}
inline std::ostream& operator<<(std::ostream& o, const DispatchCounts& x) {
  return o << "DispatchCounts{" << x.out << " " << x.chunks << "}";
}
inline void sc_trace(sc_core::sc_trace_file* tf, const DispatchCounts& x, const std::string& n) {
  sc_core::sc_trace(tf, x.chunks, n + ".chunks");
}

// The dispatcher's unit ports: KMAX = 1 plain ports, KMAX > 2 sc_vectors (UnitPorts), KMAX = 2 two
// named ports each (unit 0's the plain name, unit 1's with a 1): an sc_vector port is an unpacked
// array port to ICSC, which Yosys 0.55 does not read (I7). The process reaches unit u's through
// these functions (u a constant or a register: an if on it at KMAX = 2).
template <int KMAX>
struct DispatchPorts : sc_core::sc_module {
  UnitPorts<sc_core::sc_out<bool>, KMAX> out_valid;
  UnitPorts<sc_core::sc_out<StreamBeat>, KMAX> out_data;
  UnitPorts<sc_core::sc_in<bool>, KMAX> out_ready;
  UnitPorts<sc_core::sc_in<bool>, KMAX> chunk_done;
  DispatchPorts(sc_core::sc_module_name n, int units)
      : sc_core::sc_module(n), out_valid("out_valid"), out_data("out_data"), out_ready("out_ready"),
        chunk_done("chunk_done") {
    if constexpr (KMAX > 1) {
      out_valid.init(units);
      out_data.init(units);
      out_ready.init(units);
      chunk_done.init(units);
    }
  }
  sc_core::sc_out<bool>& out_valid_at(int u) { return lane_port(out_valid, u); }
  sc_core::sc_out<StreamBeat>& out_data_at(int u) { return lane_port(out_data, u); }
  sc_core::sc_in<bool>& out_ready_at(int u) { return lane_port(out_ready, u); }
  sc_core::sc_in<bool>& chunk_done_at(int u) { return lane_port(chunk_done, u); }
  void read_ready(int u, bool& x) { lane_read(out_ready, u, x); }
  void read_done(int u, bool& x) { lane_read(chunk_done, u, x); }
  void write_valid(int u, bool x) { lane_write(out_valid, u, x); }
  void write_data(int u, const StreamBeat& x) { lane_write(out_data, u, x); }
};
template <>
struct DispatchPorts<2> : sc_core::sc_module {
  sc_core::sc_out<bool> out_valid, out_valid1;
  sc_core::sc_out<StreamBeat> out_data, out_data1;
  sc_core::sc_in<bool> out_ready, out_ready1;
  sc_core::sc_in<bool> chunk_done, chunk_done1;
  DispatchPorts(sc_core::sc_module_name n, int units)
      : sc_core::sc_module(n), out_valid("out_valid"), out_valid1("out_valid1"), out_data("out_data"),
        out_data1("out_data1"), out_ready("out_ready"), out_ready1("out_ready1"), chunk_done("chunk_done"),
        chunk_done1("chunk_done1") {}
  sc_core::sc_out<bool>& out_valid_at(int u) { return u == 0 ? out_valid : out_valid1; }
  sc_core::sc_out<StreamBeat>& out_data_at(int u) { return u == 0 ? out_data : out_data1; }
  sc_core::sc_in<bool>& out_ready_at(int u) { return u == 0 ? out_ready : out_ready1; }
  sc_core::sc_in<bool>& chunk_done_at(int u) { return u == 0 ? chunk_done : chunk_done1; }
  void read_ready(int u, bool& x) {
    if (u == 0) {
      x = out_ready.read();
    } else {
      x = out_ready1.read();
    }
  }
  void read_done(int u, bool& x) {
    if (u == 0) {
      x = chunk_done.read();
    } else {
      x = chunk_done1.read();
    }
  }
  void write_valid(int u, bool x) {
    if (u == 0) {
      out_valid.write(x);
    } else {
      out_valid1.write(x);
    }
  }
  void write_data(int u, const StreamBeat& x) {
    if (u == 0) {
      out_data.write(x);
    } else {
      out_data1.write(x);
    }
  }
};

template <int KMAX = MAX_UNITS>
struct StreamDispatch : DispatchPorts<KMAX> {
  static_assert(KMAX >= 1 && KMAX <= MAX_UNITS, "1 to MAX_UNITS units");
  sc_core::sc_in<bool> clk;
  sc_core::sc_in<bool> rst;
  sc_core::sc_in<bool> pass_done;  // the frame buffer's next pass: take the replayed stream

  sc_core::sc_in<bool> in_valid;  // the host's packets
  sc_core::sc_in<StreamBeat> in_data;
  sc_core::sc_out<bool> in_ready;

  sc_core::sc_out<DispatchCounts> counts;  // the status registers below, as the host reads them

  // status registers
  StageActivity act;          // in/out: beats; idle: clocks with nothing at the port
  uint64_t chunks = 0;        // chunk packets handed out (all passes)
  uint64_t wait_pass = 0;     // clocks the port was held after an end packet, waiting for pass_done
#ifndef __SC_TOOL__
  uint64_t chunks_to[MAX_UNITS] = {};  // chunks per unit (the simulation's: ICSC drops a counter no port reads)
#endif
  // registers exposed to the trace
  int r_target = 0;

  SC_HAS_PROCESS(StreamDispatch);
  StreamDispatch(sc_core::sc_module_name n, int units) : DispatchPorts<KMAX>(n, units), units_(units) {
    check_units("StreamDispatch", "dispatcher", units, KMAX);
    SC_CTHREAD(run, clk.pos());
    this->reset_signal_is(rst, true);
  }

 private:
  const int units_;
  StreamBeat fifo0_, fifo1_;  // the input register and its skid entry (by number, not an array:
                              // ICSC remarks on a reference to fifo_[head], I7 on an array register)
  // chunks handed to unit u and not yet done (KMAX = 1: the scalar, 2: two scalars, else the array:
  // unit_get, channels.hpp)
  uint32_t load_ = 0, load1_ = 0;
  uint32_t loadk_[KMAX] = {};
  uint32_t done_q_ = 0;          // the chunk_done levels last seen, bit u
  uint32_t vq_ = 0;              // what out_valid holds, bit u (written only on a change)

  // The reset section's per-unit registers and ports, by name at KMAX = 1 and 2 (as the writer's
  // reset_units: no assignment through a reference parameter in a reset section, no if constexpr)
  template <int N = KMAX>
  std::enable_if_t<N == 1> reset_units() {
    load_ = 0;
    this->out_valid.write(false);
  }
  template <int N = KMAX>
  std::enable_if_t<N == 2> reset_units() {
    load_ = 0;
    load1_ = 0;
    this->out_valid.write(false);
    this->out_valid1.write(false);
  }
  template <int N = KMAX>
  std::enable_if_t<(N > 2)> reset_units() {
    for (int u = 0; u < KMAX; ++u) {  // (a static bound: Verilator unrolls it)
      loadk_[u] = 0;
      if (u < units_) this->out_valid[u].write(false);
    }
  }

 public:
  void run() {
    uint32_t head = 0, count = 0, left = 0;
    int target = 0, bcast = 0, rr = 0, out_u = 0;
    bool out_v = false, rdy = true, rdy_q = true, waiting = false;
    act.clear();
    chunks = 0;
    wait_pass = 0;
#ifndef __SC_TOOL__
    for (int u = 0; u < MAX_UNITS; ++u) chunks_to[u] = 0;
#endif
    done_q_ = 0;
    vq_ = 0;
    reset_units();
    in_ready.write(true);
    r_target = 0;
    DispatchCounts k0;  // (all zero; not from the registers just reset: ICSC's I12)
    counts.write(k0);
    this->wait();
    while (true) {
      bool ordy = false;
      this->read_ready(out_u, ordy);
      if (out_v && ordy) {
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
      for (int u = 0; u < KMAX; ++u) {  // chunks finished by the decoders (a toggle of chunk_done)
        bool d = false;
        if (u < units_) this->read_done(u, d);
        if (d != (((done_q_ >> u) & 1u) != 0)) {
          done_q_ ^= 1u << u;
          uint32_t l = 0;
          unit_get(load_, load1_, loadk_, u, l);
          unit_set(load_, load1_, loadk_, u, l - 1);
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
          for (int i = 0; i < KMAX; ++i) {
            if (i < units_) {
              int u = rr + i;
              if (u >= units_) u -= units_;
              uint32_t lu = 0, lb = 0;
              unit_get(load_, load1_, loadk_, u, lu);
              unit_get(load_, load1_, loadk_, best, lb);
              if (lu < lb) best = u;
            }
          }
          target = best;
          rr = best + 1 >= units_ ? 0 : best + 1;
          uint32_t lb = 0;
          unit_get(load_, load1_, loadk_, best, lb);
          unit_set(load_, load1_, loadk_, best, lb + 1);
          ++chunks;
#ifndef __SC_TOOL__
          ++chunks_to[best];
#endif
          left = uint32_t(b.w1);
          out_u = best;
        }
        this->write_data(out_u, b);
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
      for (int u = 0; u < KMAX; ++u) {
        const bool v = out_v && out_u == u;  // (write_on_change's compare, on bit u of vq_)
        if (u < units_ && v != (((vq_ >> u) & 1u) != 0)) {
          this->write_valid(u, v);
          vq_ ^= 1u << u;
        }
      }
      DispatchCounts k;
      k.in = act.in;
      k.out = act.out;
      k.stall = act.stall;
      k.idle = act.idle;
      k.chunks = chunks;
      k.wait_pass = wait_pass;
      counts.write(k);
      this->wait();
    }
  }
};

}  // namespace ptp::hw
