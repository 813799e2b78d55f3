#pragma once
// One entry of the stream decoder's triangle history (decoder.hpp) as the synthesised RTL holds it:
// nine scalar registers (a triangle's three vertices, x, y, z each), loaded from d0..d8 when `we`
// is high. The decoder's history is HIST_TRIS of these in a row, a shift register: cell 0 takes the
// decoder's registered push (h_d0_ .. h_d8_), cell c + 1 takes cell c's words, so cell c holds
// triangle c of the history (0 = the newest) and a push moves every cell on by one.
//
// Why cells and not a member array (issue 14, docs/hw.md, finding I14): ICSC writes a register
// array's next state as one whole-array copy (`hist__t_next = hist__t;`), which Yosys 0.55 rejects
// ("Insufficient number of array indices"); the history is read at two variable indices in the
// clock its index is decoded, so a synchronous-read macro would add a decode stage. The cells are an
// ICSC modular interface (sc_interface) in an sc_vector: ICSC writes their registers inside a
// generate loop, element by element (`hcell__q0[sct_i] <= hcell__q0_next[sct_i]`), which Yosys reads.
// A cell has no index of its own (a per-element constant would be a localparam array, which Yosys
// 0.55 does not read either): hence the shift, which needs no write decoder.
#include <systemc>

#include <cstdint>

namespace ptp::hw {

struct DecHistCell : sc_core::sc_module, sc_core::sc_interface {
  sc_core::sc_in<bool> clk{"clk"};
  sc_core::sc_in<bool> rst{"rst"};
  sc_core::sc_in<bool> we{"we"};
  sc_core::sc_in<int32_t> d0{"d0"}, d1{"d1"}, d2{"d2"}, d3{"d3"}, d4{"d4"}, d5{"d5"}, d6{"d6"}, d7{"d7"}, d8{"d8"};
  sc_core::sc_signal<int32_t> q0{"q0"}, q1{"q1"}, q2{"q2"}, q3{"q3"}, q4{"q4"}, q5{"q5"}, q6{"q6"}, q7{"q7"},
      q8{"q8"};

  SC_HAS_PROCESS(DecHistCell);
  explicit DecHistCell(const sc_core::sc_module_name& n) : sc_core::sc_module(n) {
    SC_CTHREAD(run, clk.pos());
    reset_signal_is(rst, true);
  }
  void bind_after(DecHistCell& p) {  // this cell takes cell p's words
    d0(p.q0);
    d1(p.q1);
    d2(p.q2);
    d3(p.q3);
    d4(p.q4);
    d5(p.q5);
    d6(p.q6);
    d7(p.q7);
    d8(p.q8);
  }
  void run() {  // (no reset value: the history's entries are written before they are read)
    wait();
    while (true) {
      if (we.read()) {
        q0.write(d0.read());
        q1.write(d1.read());
        q2.write(d2.read());
        q3.write(d3.read());
        q4.write(d4.read());
        q5.write(d5.read());
        q6.write(d6.read());
        q7.write(d7.read());
        q8.write(d8.read());
      }
      wait();
    }
  }
};

}  // namespace ptp::hw
