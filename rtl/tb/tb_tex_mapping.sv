// tb_tex_mapping: self-checking vector testbench for rtl/tex_mapping.v
// (docs/ARCHITECTURE.md, sections 6 and 16).
//
// Files: one packed hex word per line, cycle 0 first.
//   stimulus word, LSB first: in_valid_i, x_i, y_i, z_i, mode_i, tag_i, out_ready_i
//   expected word, LSB first: in_ready_o, out_valid_o, u_o, v_o, w_o, tag_o
// The DUT also needs rtl/tex_mapping_rom.v.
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
// (4-state compare: x or z on an output is a mismatch, except under a 0 bit of a mask).
// The first MAX_REPORT mismatching ports are printed as
// "cycle <i>: <port> expected <hex> got <hex>".
// At the end the line "<P> passed, <F> failed" is printed (P + F = cycles checked); then
// $finish when every cycle passed, else $fatal(1): on failures, on a file error (missing
// file, line-count mismatch) or when no cycle was run. vvp then exits with status 1;
// the binary built by Verilator prints "%Error: ... Assertion failed" and aborts
// (status 134).
module tb_tex_mapping;

  parameter IN_BITS    = 24;
  parameter IN_FRAC    = 20;
  parameter ITERS      = 20;
  parameter GUARD_BITS = 3;
  parameter OUT_FRAC   = 24;
  parameter GAIN_BITS  = 24;
  parameter TAG_BITS   = 16;
  parameter STIM_FILE  = "vectors/mapping/stimulus.hex";
  parameter EXP_FILE   = "vectors/mapping/expected.hex";
  parameter MASK_FILE  = "";   // no compare mask (+mask=<path> gives one)
  parameter MAX_REPORT = 10;

  localparam XB = IN_BITS;
  localparam OB = IN_BITS - IN_FRAC + 2 + OUT_FRAC;

  // Stimulus field offsets.
  localparam I_VALID = 0;
  localparam I_X     = I_VALID + 1;
  localparam I_Y     = I_X + XB;
  localparam I_Z     = I_Y + XB;
  localparam I_MODE  = I_Z + XB;
  localparam I_TAG   = I_MODE + 2;
  localparam I_READY = I_TAG + TAG_BITS;
  localparam IN_W    = I_READY + 1;

  // Expected field offsets.
  localparam O_READY = 0;
  localparam O_VALID = O_READY + 1;
  localparam O_U     = O_VALID + 1;
  localparam O_V     = O_U + OB;
  localparam O_W     = O_V + OB;
  localparam O_TAG   = O_W + OB;
  localparam OUT_W   = O_TAG + TAG_BITS;

  reg              clk;
  reg              rst_n;
  reg [IN_W-1:0]   stim;
  reg [OUT_W-1:0]  expv;

  wire                in_ready;
  wire                out_valid;
  wire [OB-1:0]       u;
  wire [OB-1:0]       v;
  wire [OB-1:0]       w_out;
  wire [TAG_BITS-1:0] tag;
  wire [OUT_W-1:0]    got;

  tex_mapping #(
    .IN_BITS   (IN_BITS),
    .IN_FRAC   (IN_FRAC),
    .ITERS     (ITERS),
    .GUARD_BITS(GUARD_BITS),
    .OUT_FRAC  (OUT_FRAC),
    .GAIN_BITS (GAIN_BITS),
    .TAG_BITS  (TAG_BITS)
  ) dut (
    .clk_i      (clk),
    .rst_ni     (rst_n),
    .in_valid_i (stim[I_VALID]),
    .in_ready_o (in_ready),
    .x_i        (stim[I_X +: XB]),
    .y_i        (stim[I_Y +: XB]),
    .z_i        (stim[I_Z +: XB]),
    .mode_i     (stim[I_MODE +: 2]),
    .tag_i      (stim[I_TAG +: TAG_BITS]),
    .out_valid_o(out_valid),
    .out_ready_i(stim[I_READY]),
    .u_o        (u),
    .v_o        (v),
    .w_o        (w_out),
    .tag_o      (tag)
  );

  assign got = {tag, w_out, v, u, out_valid, in_ready};

  // Optional waveform: +vcd=<path> dumps the DUT (Verilator: build with --trace).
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
      check_field(i, "u_o",         O_U, OB);
      check_field(i, "v_o",         O_V, OB);
      check_field(i, "w_o",         O_W, OB);
      check_field(i, "tag_o",       O_TAG, TAG_BITS);
      if (bad != 0) failed = failed + 1;
      else          passed = passed + 1;
    end
  endtask

  `include "tb_vectors.svh"

endmodule
