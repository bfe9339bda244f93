// tb_tex_contour: self-checking vector testbench for rtl/tex_contour.v
// (docs/ARCHITECTURE.md, section 6).
//
// Files: one packed hex word per line, cycle 0 first.
//   stimulus word, LSB first: in_valid_i, rgbt_i, t_ext_i, lod_i, contour_i, tag_i,
//                             out_ready_i
//   expected word, LSB first: in_ready_o, out_valid_o, rgbt_o, tag_o
// Paths: parameters STIM_FILE / EXP_FILE / MASK_FILE, overridden by plusargs +stim=<path>
// +exp=<path> +mask=<path> (a compare mask, rtl/tb/tb_vectors.svh; none by default).
//
// Number of cycles: the files are read line by line with $fscanf, so no size limit and
// no line count are needed.
//   +cycles=<N> given: run exactly N cycles; a file with fewer than N lines is an error.
//   no +cycles:        run until the stimulus file ends; the expected file must end on
//                      the same line (a different line count is an error).
// Each line must hold exactly one hex word (no comments, no @address), which is the
// format the vector writer emits. Hex words wider than the port sum are truncated from
// the top (the fixed-width hex has up to 3 spare bits).
//
// Timing (10-unit clock, rising edges at 5, 15, ...): rst_ni = 0 with all inputs 0 for
// the 4 rising edges at 5..35; at each falling edge + 1 the next stimulus line is applied
// (rst_ni is released together with line 0 at t = 41), and at rising edge - 1 every
// output is compared with the expected line. A cycle passes when all outputs match
// (4-state compare: x or z on an output is a mismatch, except under a 0 bit of a mask). The first MAX_REPORT mismatching
// ports are printed as "cycle <i>: <port> expected <hex> got <hex>".
// At the end the line "<P> passed, <F> failed" is printed (P + F = cycles checked); then
// $finish when every cycle passed, else $fatal(1): on failures, on a file error (missing
// file, line-count mismatch) or when no cycle was run. vvp then exits with status 1;
// the binary built by Verilator prints "%Error: ... Assertion failed" and aborts
// (status 134).
module tb_tex_contour;

  parameter TEXEL_BITS    = 8;
  parameter LOD_FRAC_BITS = 10;
  parameter LOD_INT_BITS  = 5;
  parameter GUARD_BITS    = 4;
  parameter TAG_BITS      = 16;
  parameter STIM_FILE     = "vectors/contour/stimulus.hex";
  parameter EXP_FILE      = "vectors/contour/expected.hex";
  parameter MASK_FILE     = "";   // no compare mask (+mask=<path> gives one)
  parameter MAX_REPORT    = 10;

  localparam T  = TEXEL_BITS;
  localparam TG = TEXEL_BITS + GUARD_BITS;
  localparam LW = LOD_INT_BITS + LOD_FRAC_BITS;

  // Stimulus field offsets.
  localparam I_VALID   = 0;
  localparam I_RGBT    = I_VALID + 1;
  localparam I_T_EXT   = I_RGBT + 4*T;
  localparam I_LOD     = I_T_EXT + TG;
  localparam I_CONTOUR = I_LOD + LW;
  localparam I_TAG     = I_CONTOUR + 1;
  localparam I_READY   = I_TAG + TAG_BITS;
  localparam IN_W      = I_READY + 1;

  // Expected field offsets.
  localparam O_READY = 0;
  localparam O_VALID = O_READY + 1;
  localparam O_RGBT  = O_VALID + 1;
  localparam O_TAG   = O_RGBT + 4*T;
  localparam OUT_W   = O_TAG + TAG_BITS;

  reg              clk;
  reg              rst_n;
  reg [IN_W-1:0]   stim;
  reg [OUT_W-1:0]  expv;

  wire             in_ready;
  wire             out_valid;
  wire [4*T-1:0]   rgbt;
  wire [TAG_BITS-1:0] tag;
  wire [OUT_W-1:0] got;

  tex_contour #(
    .TEXEL_BITS   (TEXEL_BITS),
    .LOD_FRAC_BITS(LOD_FRAC_BITS),
    .LOD_INT_BITS (LOD_INT_BITS),
    .GUARD_BITS   (GUARD_BITS),
    .TAG_BITS     (TAG_BITS)
  ) dut (
    .clk_i      (clk),
    .rst_ni     (rst_n),
    .in_valid_i (stim[I_VALID]),
    .in_ready_o (in_ready),
    .rgbt_i     (stim[I_RGBT +: 4*T]),
    .t_ext_i    (stim[I_T_EXT +: TG]),
    .lod_i      (stim[I_LOD +: LW]),
    .contour_i  (stim[I_CONTOUR]),
    .tag_i      (stim[I_TAG +: TAG_BITS]),
    .out_valid_o(out_valid),
    .out_ready_i(stim[I_READY]),
    .rgbt_o     (rgbt),
    .tag_o      (tag)
  );

  assign got = {tag, rgbt, out_valid, in_ready};

  // Optional waveform: +vcd=<path> dumps the DUT; its signal names are the model's
  // (`tmu trace --unit <unit>`), so the two open side by side in GTKWave. A
  // testbench built with Verilator needs its --trace option for this.
  string vcd_path;
  initial begin
    if ($value$plusargs("vcd=%s", vcd_path)) begin
      $dumpfile(vcd_path);
      $dumpvars(0, dut);
    end
  end

  initial begin
    clk = 1'b0;
    forever #5 clk = !clk;
  end

  task automatic check_cycle(input integer i);
    begin
      bad = 0;
      check_field(i, "in_ready_o",  O_READY, 1);
      check_field(i, "out_valid_o", O_VALID, 1);
      check_field(i, "rgbt_o",  O_RGBT, 4*T);
      check_field(i, "tag_o",   O_TAG, TAG_BITS);
      if (bad != 0) failed = failed + 1;
      else          passed = passed + 1;
    end
  endtask

  `include "tb_vectors.svh"

endmodule
