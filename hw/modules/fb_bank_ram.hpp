#pragma once
// One bank of the frame-buffer RAM as a memory macro (issue 14, item 3), and the bank's
// read-modify-write port around it.
//
// FbBankRam<ADDR_BITS> is a simple dual-port synchronous RAM of 2^ADDR_BITS words of FB_WORD_BITS
// (62) bits: one read and one write per clock, the read data registered (on rdata after the edge
// that sampled raddr), read-first (a read and a write of the same word at one edge read the old
// word), power-on contents all ones (FB_WORD_EMPTY, an FPGA block RAM's initial value; an ASIC
// macro needs the frame's clear_first sweep). For ICSC it is a black box: its
// __SC_TOOL_VERILOG_MOD__ is empty, so no SystemVerilog is generated for it and the RTL instantiates
// the module named by __SC_TOOL_MODULE_NAME__ (ptp_fb_bank_ram), which a memory compiler or an
// FPGA's block RAM provides (scripts/synth/ptp_fb_bank_ram.sv is its behavioural model, for
// Verilator; Yosys's cost reads it as a black box). Its SystemC body is the simulation model only.
//
// FbBank<ADDR_BITS> is the bank's port as the frame-buffer writer uses it (fb_writer.hpp): per
// clock one operation on one word, either a depth write (keep the smaller of the stored word and
// the key: the min-key rule) or a read-and-clear (give the stored word, store FB_WORD_EMPTY: the
// read-back). The macro's read is a clock ahead of its write, so an operation reads the word while
// the two before it may still be writing theirs: a two-entry bypass (the newer first) forwards them.
// Timing: an operation on the ports at edge e (op_v) has its result after edge e + 1: rd_v, rd_data
// (the old word, for a read-and-clear) and repl (a depth write that stored its key); its write
// reaches the macro at edge e + 2. One operation per clock, no stall.
#include <systemc>

#include <cstdint>
#include <string>

#include "hw/modules/fb_ram.hpp"

namespace ptp::hw {

template <int ADDR_BITS>
struct FbBankRam : sc_core::sc_module {
  sc_core::sc_in<bool> clk{"clk"};
  sc_core::sc_in<bool> re{"re"}, we{"we"};
  sc_core::sc_in<uint32_t> raddr{"raddr"}, waddr{"waddr"};
  sc_core::sc_in<uint64_t> wdata{"wdata"};
  sc_core::sc_out<uint64_t> rdata{"rdata"};

  std::string __SC_TOOL_VERILOG_MOD__ = "";  // ICSC: an external module, no SystemVerilog generated
  std::string __SC_TOOL_MODULE_NAME__;        // ... instantiated by this name

  SC_HAS_PROCESS(FbBankRam);
  explicit FbBankRam(sc_core::sc_module_name n) : sc_core::sc_module(n), __SC_TOOL_MODULE_NAME__("ptp_fb_bank_ram") {
#ifndef __SC_TOOL__  // the simulation model (ICSC, which defines __SC_TOOL__, sees the ports only)
    for (uint32_t w = 0; w <= MASK; ++w) mem_[w] = FB_WORD_EMPTY;
    SC_METHOD(edge);
    sensitive << clk.pos();
    dont_initialize();
#endif
  }
#ifndef __SC_TOOL__
  uint64_t peek(uint32_t word) const { return mem_[word & MASK]; }  // testbench back door

 private:
  static constexpr uint32_t MASK = (uint32_t(1) << ADDR_BITS) - 1;
  uint64_t mem_[size_t(1) << ADDR_BITS];
  void edge() {
    if (re.read()) rdata.write(mem_[raddr.read() & MASK]);  // read first: the old word
    if (we.read()) mem_[waddr.read() & MASK] = wdata.read() & FB_WORD_EMPTY;
  }
#endif
};

static_assert(FB_WORD_EMPTY == ~uint64_t(0) >> 2, "FbBank writes the empty word as ~0 >> 2");

template <int ADDR_BITS>
struct FbBank : sc_core::sc_module {
  sc_core::sc_in<bool> clk{"clk"}, rst{"rst"};
  sc_core::sc_in<bool> op_v{"op_v"}, op_clear{"op_clear"};  // an operation; read-and-clear (else a depth write)
  sc_core::sc_in<uint32_t> op_word{"op_word"};
  sc_core::sc_in<uint64_t> op_key{"op_key"};                // the packed key (fb_pack) of a depth write
  sc_core::sc_out<bool> rd_v{"rd_v"}, repl{"repl"};
  sc_core::sc_out<uint64_t> rd_data{"rd_data"};

  FbBankRam<ADDR_BITS> ram{"ram"};

  SC_HAS_PROCESS(FbBank);
  explicit FbBank(sc_core::sc_module_name n) : sc_core::sc_module(n) {
    ram.clk(clk);
    ram.re(op_v);  // the macro reads the operation's word at the edge that samples the operation
    ram.raddr(op_word);
    ram.we(we_);
    ram.waddr(waddr_);
    ram.wdata(wdata_);
    ram.rdata(rdata_);
    SC_CTHREAD(run, clk.pos());
    reset_signal_is(rst, true);
  }

  void run() {
    rd_v.write(false);
    repl.write(false);
    rd_data.write(0);
    we_.write(false);
    waddr_.write(0);
    wdata_.write(0);
    bool p_v = false, p_clear = false, w1_v = false, w2_v = false;
    uint32_t p_word = 0, w1_word = 0, w2_word = 0;
    uint64_t p_key = 0, w1_data = 0, w2_data = 0;
    wait();
    while (true) {
      // the operation sampled at the last edge: its word as the macro read it, then the bypass
      // (w1: the write the macro takes at the next edge, w2: the one it took at this edge)
      bool r = false, wr = false;
      uint64_t old = rdata_.read(), nw = 0;
      if (p_v) {
        if (w1_v && w1_word == p_word) {
          old = w1_data;
        } else if (w2_v && w2_word == p_word) {
          old = w2_data;
        }
        if (p_clear) {
          nw = ~uint64_t(0) >> 2;  // FB_WORD_EMPTY (ICSC prints that constant 62 bits wide, which lint rejects)
          wr = true;
        } else if (p_key < old) {
          nw = p_key;
          wr = true;
          r = true;
        }
      }
      rd_v.write(p_v && p_clear);
      rd_data.write(old);
      repl.write(r);
      we_.write(wr);
      waddr_.write(p_word);
      wdata_.write(nw);
      w2_v = w1_v;
      w2_word = w1_word;
      w2_data = w1_data;
      w1_v = wr;
      w1_word = p_word;
      w1_data = nw;
      p_v = op_v.read();
      p_clear = op_clear.read();
      p_word = op_word.read();
      p_key = op_key.read();
      wait();
    }
  }

 private:
  sc_core::sc_signal<bool> we_{"we_"};
  sc_core::sc_signal<uint32_t> waddr_{"waddr_"};
  sc_core::sc_signal<uint64_t> wdata_{"wdata_"};
  sc_core::sc_signal<uint64_t> rdata_{"rdata_"};
};

}  // namespace ptp::hw
