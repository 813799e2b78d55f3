// A SystemC module clocked by hand beside its Verilated RTL, clock for clock: what the RTL tests that
// compare the two (rtl_decoder.cpp, rtl_fb_writer.cpp, rtl_dispatch.cpp) share. One SystemC elaboration a process.
#pragma once

#include <systemc>

namespace ptp::test {

// Lets SystemC's processes settle (1 ns of simulated time; the tests' clock has no period).
inline void sc_settle() { sc_core::sc_start(sc_core::sc_time(1, sc_core::SC_NS)); }

// One clock on `clk`: the rising edge, settle, the falling edge, settle.
inline void sc_edge(sc_core::sc_signal<bool>& clk) {
  clk.write(true);
  sc_settle();
  clk.write(false);
  sc_settle();
}

// The Verilated module's synchronous reset: one rising edge of `clk` with `rst` high, then `rst` low
// (M: a Verilated top with ports clk and rst; nothing evaluated after the release).
template <class M>
void rtl_reset(M& m) {
  m.rst = 1;
  m.clk = 0;
  m.eval();
  m.clk = 1;
  m.eval();
  m.rst = 0;
}

// The SystemC side's: `rst` high through one clock on `clk`, then low and settled.
inline void sc_reset(sc_core::sc_signal<bool>& rst, sc_core::sc_signal<bool>& clk) {
  rst.write(true);
  sc_settle();
  sc_edge(clk);
  rst.write(false);
  sc_settle();
}

// The process's one instance of a SystemC side T (built on first use, kept until the process ends:
// SystemC elaborates once).
template <class T>
T& sc_side_of() {
  static T* s = new T;
  return *s;
}

}  // namespace ptp::test
