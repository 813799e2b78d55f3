// For an iCE40 Fmax of hw/rtl/ray_index.sv only (scripts/synth/fmax_ice40.sh): the 192 input and 64
// output bits do not fit any iCE40 package's pins, so a shift register loads the inputs from one
// pin and the outputs fold into one pin. The timed paths are the design's own (input register ->
// divider pair -> its output register); the wrapper adds 256 flip-flops and no logic on them.
module ice40_wrap(input logic clk, input logic rst, input logic sin, output logic sout);
  logic [191:0] sh;
  always_ff @(posedge clk) sh <= {sh[190:0], sin};
  logic signed [31:0] n_z, n_y;
  RayIndex core(.clk(clk), .rst(rst), .l(sh[63:0]), .d_z(sh[127:64]), .d_y(sh[191:128]), .n_z(n_z), .n_y(n_y));
  logic [63:0] o;
  always_ff @(posedge clk) o <= {n_z, n_y} ^ {o[62:0], o[63]};
  assign sout = o[63];
endmodule
