// For an iCE40 Fmax of hw/rtl/fb_bank.sv only (scripts/synth/fmax_ice40.sh fb_bank): the bank macro's
// interface (ptp_fb_bank_ram.sv: one read and one write a clock, the read data registered,
// read-first, power-on contents all ones) on 2^10 words instead of 2^18. A bank of 2^18 x 62 bits
// (16 Mbit) is 128 times an HX8K's block RAM (32 x 4 Kbit), so no iCE40 holds it; 2^10 words take
// 16 of its 32 SB_RAM40_4K, so the timed paths are the bank's port logic around a real block RAM
// (its clock-to-out included), not the frame buffer's capacity.
module ptp_fb_bank_ram #(parameter int ADDR_BITS = 10) (
    input logic clk,
    input logic re,
    input logic we,
    input logic [31:0] raddr,
    input logic [31:0] waddr,
    input logic [63:0] wdata,
    output logic [63:0] rdata
);
  logic [61:0] mem[2**ADDR_BITS];
  initial for (int i = 0; i < 2**ADDR_BITS; ++i) mem[i] = '1;
  always_ff @(posedge clk) begin
    if (re) rdata <= {2'b0, mem[raddr[ADDR_BITS-1:0]]};
    if (we) mem[waddr[ADDR_BITS-1:0]] <= wdata[61:0];
  end
endmodule
