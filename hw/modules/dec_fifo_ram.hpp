#pragma once
// The stream decoder's beat FIFO as a memory macro (issue 14, item 2; decoder.hpp).
//
// DecFifoRam<ADDR_BITS> is a simple dual-port RAM of 2^ADDR_BITS beats (two 64-bit words): one
// write and one read a clock. The write (we, waddr, wdata0/1) is taken at the clock edge; the read
// data (rdata0/1) is the word at raddr, where raddr is the decoder's own head register: together
// that is a synchronous-read SRAM whose address register is that register (the address sampled at
// one edge, its data valid in the clock after it), so the decoder reads its FIFO head in the clock
// after it chose it, as from a register file. The word written at an edge is visible from the next
// clock on (a write and a read of one word in the same clock read the old word): the decoder
// forwards the two newest writes itself (decoder.hpp, the bypass). No reset, no defined power-on
// contents (the decoder reads only words it wrote).
//
// For ICSC it is a black box (as the frame-buffer bank's FbBankRam, fb_bank_ram.hpp): an empty
// __SC_TOOL_VERILOG_MOD__, so no SystemVerilog is generated and the RTL instantiates
// ptp_dec_fifo_ram, which a memory compiler or an FPGA's block RAM provides;
// scripts/synth/ptp_dec_fifo_ram.sv is its behavioural model (Verilator's lint and rtl.decoder;
// Yosys's cost reads it as a black box). Its SystemC body is the simulation model only.
#include <systemc>

#include <cstdint>
#include <string>

namespace ptp::hw {

template <int ADDR_BITS>
struct DecFifoRam : sc_core::sc_module {
  sc_core::sc_in<bool> clk{"clk"};
  sc_core::sc_in<bool> we{"we"};
  sc_core::sc_in<uint32_t> waddr{"waddr"}, raddr{"raddr"};
  sc_core::sc_in<uint64_t> wdata0{"wdata0"}, wdata1{"wdata1"};
  sc_core::sc_out<uint64_t> rdata0{"rdata0"}, rdata1{"rdata1"};

  std::string __SC_TOOL_VERILOG_MOD__ = "";  // ICSC: an external module, no SystemVerilog generated
  std::string __SC_TOOL_MODULE_NAME__;        // ... instantiated by this name

  SC_HAS_PROCESS(DecFifoRam);
  explicit DecFifoRam(sc_core::sc_module_name n) : sc_core::sc_module(n), __SC_TOOL_MODULE_NAME__("ptp_dec_fifo_ram") {
#ifndef __SC_TOOL__  // the simulation model (ICSC, which defines __SC_TOOL__, sees the ports only)
    for (uint32_t a = 0; a <= MASK; ++a) mem_[a][0] = mem_[a][1] = 0;
    SC_METHOD(eval);
    sensitive << clk.pos() << raddr;
#endif
  }
#ifndef __SC_TOOL__
 private:
  static constexpr uint32_t MASK = (uint32_t(1) << ADDR_BITS) - 1;
  uint64_t mem_[size_t(1) << ADDR_BITS][2];
  void eval() {
    if (clk.posedge() && we.read()) {  // the write at the edge
      mem_[waddr.read() & MASK][0] = wdata0.read();
      mem_[waddr.read() & MASK][1] = wdata1.read();
    }
    const uint32_t a = raddr.read() & MASK;  // the read of the registered address, after the write
    rdata0.write(mem_[a][0]);
    rdata1.write(mem_[a][1]);
  }
#endif
};

}  // namespace ptp::hw
