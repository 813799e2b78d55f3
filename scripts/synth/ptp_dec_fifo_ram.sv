// The stream decoder's FIFO macro that hw/rtl/decoder.sv instantiates (hw/modules/dec_fifo_ram.hpp,
// DecFifoRam: an ICSC black box), as a behavioural model: 2^ADDR_BITS beats of two 64-bit words, one
// write a clock (taken at the edge) and one read of raddr, the decoder's head register (the address
// register of a synchronous-read SRAM: the data in the clock after the address was registered). The
// lint and rtl.decoder simulate it; Yosys's cost (scripts/synth/cost.sh) reads it with -lib as a
// black box, so the decoder's cost is its logic and the FIFO a macro, not flip-flops.
module ptp_dec_fifo_ram #(parameter int ADDR_BITS = 12) (
    input logic clk,
    input logic we,
    input logic [31:0] waddr,
    input logic [31:0] raddr,
    input logic [63:0] wdata0,
    input logic [63:0] wdata1,
    output logic [63:0] rdata0,
    output logic [63:0] rdata1
);
  logic [127:0] mem[2**ADDR_BITS];
  always_ff @(posedge clk) begin
    if (we) mem[waddr[ADDR_BITS-1:0]] <= {wdata1, wdata0};
  end
  assign rdata0 = mem[raddr[ADDR_BITS-1:0]][63:0];
  assign rdata1 = mem[raddr[ADDR_BITS-1:0]][127:64];
endmodule
