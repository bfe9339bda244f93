// tb_tex_addr_gen: self-checking vector testbench for rtl/tex_addr_gen.v
// (docs/ARCHITECTURE.md, section 6).
//
// Files: one packed hex word per line, cycle 0 first.
//   stimulus word, LSB first: cfg_valid_i, cfg_addr_i, cfg_data_i, in_valid_i, x_i, y_i,
//                             plane_i, coord_i, u_i, v_i, r_i, lod_i, tag_i, out_ready_i
//   expected word, LSB first: in_ready_o, out_valid_o, addr_o, alpha_f_o, beta_f_o,
//                             alpha_c_o, beta_c_o, gamma_o, lod_o, fine_o, coarse_o,
//                             contour_o, classify_o, layout_o, tag_o
// The DUT also needs rtl/tex_addr_gen_recip_rom.v and rtl/tex_addr_gen_log2_rom.v.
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
module tb_tex_addr_gen;

  parameter X_BITS           = 14;
  parameter COEF_BITS        = 32;
  parameter ACC_BITS         = 48;
  parameter MANT_BITS        = 24;
  parameter RECIP_TABLE_BITS = 10;
  parameter NR_ITERS         = 1;
  parameter LOG_TABLE_BITS   = 10;
  parameter WEIGHT_BITS      = 9;
  parameter LOD_INT_BITS     = 5;
  parameter LOD_FRAC_BITS    = 10;
  parameter PLANE_BITS       = 3;
  parameter ADDR_BITS        = 32;
  parameter TAG_BITS         = 15;
  parameter TILE_BITS        = 3;
  parameter COORD_BITS       = 32;
  parameter COORD_FRAC_BITS  = 16;
  parameter STIM_FILE        = "vectors/addr_gen/stimulus.hex";
  parameter EXP_FILE         = "vectors/addr_gen/expected.hex";
  parameter MASK_FILE        = "";   // no compare mask (+mask=<path> gives one)
  parameter MAX_REPORT       = 10;

  localparam X  = X_BITS;
  localparam W  = WEIGHT_BITS;
  localparam L  = LOD_FRAC_BITS;
  localparam LW = LOD_INT_BITS + LOD_FRAC_BITS;
  localparam PB = PLANE_BITS;
  localparam AW = ADDR_BITS;

  // Stimulus field offsets.
  localparam I_CFG_VALID = 0;
  localparam I_CFG_ADDR  = I_CFG_VALID + 1;
  localparam I_CFG_DATA  = I_CFG_ADDR + PB + 6;
  localparam I_VALID     = I_CFG_DATA + 32;
  localparam I_X         = I_VALID + 1;
  localparam I_Y         = I_X + X;
  localparam I_PLANE     = I_Y + X;
  localparam I_COORD     = I_PLANE + PB;
  localparam I_U         = I_COORD + 1;
  localparam I_V         = I_U + COORD_BITS;
  localparam I_R         = I_V + COORD_BITS;
  localparam I_LOD       = I_R + COORD_BITS;
  localparam I_TAG       = I_LOD + LOD_INT_BITS + LOD_FRAC_BITS;
  localparam I_READY     = I_TAG + TAG_BITS;
  localparam IN_W        = I_READY + 1;

  // Expected field offsets.
  localparam O_READY   = 0;
  localparam O_VALID   = O_READY + 1;
  localparam O_ADDR    = O_VALID + 1;
  localparam O_ALPHA_F = O_ADDR + 8*AW;
  localparam O_BETA_F  = O_ALPHA_F + W;
  localparam O_ALPHA_C = O_BETA_F + W;
  localparam O_BETA_C  = O_ALPHA_C + W;
  localparam O_GAMMA   = O_BETA_C + W;
  localparam O_LOD     = O_GAMMA + L;
  localparam O_FINE    = O_LOD + LW;
  localparam O_COARSE  = O_FINE + 4;
  localparam O_CONTOUR = O_COARSE + 4;
  localparam O_CLASSIFY = O_CONTOUR + 1;
  localparam O_LAYOUT  = O_CLASSIFY + 1;
  localparam O_TAG     = O_LAYOUT + 2;
  localparam OUT_W     = O_TAG + TAG_BITS;

  reg              clk;
  reg              rst_n;
  reg [IN_W-1:0]   stim;
  reg [OUT_W-1:0]  expv;

  wire                in_ready;
  wire                out_valid;
  wire [8*AW-1:0]     addr;
  wire [W-1:0]        alpha_f;
  wire [W-1:0]        beta_f;
  wire [W-1:0]        alpha_c;
  wire [W-1:0]        beta_c;
  wire [L-1:0]        gamma;
  wire [LW-1:0]       lod;
  wire [3:0]          fine;
  wire [3:0]          coarse;
  wire                contour;
  wire                classify;
  wire [1:0]          layout;
  wire [TAG_BITS-1:0] tag;
  wire [OUT_W-1:0]    got;

  tex_addr_gen #(
    .X_BITS          (X_BITS),
    .COEF_BITS       (COEF_BITS),
    .ACC_BITS        (ACC_BITS),
    .MANT_BITS       (MANT_BITS),
    .RECIP_TABLE_BITS(RECIP_TABLE_BITS),
    .NR_ITERS        (NR_ITERS),
    .LOG_TABLE_BITS  (LOG_TABLE_BITS),
    .WEIGHT_BITS     (WEIGHT_BITS),
    .LOD_INT_BITS    (LOD_INT_BITS),
    .LOD_FRAC_BITS   (LOD_FRAC_BITS),
    .PLANE_BITS      (PLANE_BITS),
    .ADDR_BITS       (ADDR_BITS),
    .TAG_BITS        (TAG_BITS),
    .TILE_BITS       (TILE_BITS),
    .COORD_BITS      (COORD_BITS),
    .COORD_FRAC_BITS (COORD_FRAC_BITS)
  ) dut (
    .clk_i      (clk),
    .rst_ni     (rst_n),
    .cfg_valid_i(stim[I_CFG_VALID]),
    .cfg_addr_i (stim[I_CFG_ADDR +: PB + 6]),
    .cfg_data_i (stim[I_CFG_DATA +: 32]),
    .in_valid_i (stim[I_VALID]),
    .in_ready_o (in_ready),
    .x_i        (stim[I_X +: X]),
    .y_i        (stim[I_Y +: X]),
    .plane_i    (stim[I_PLANE +: PB]),
    .coord_i    (stim[I_COORD]),
    .u_i        (stim[I_U +: COORD_BITS]),
    .v_i        (stim[I_V +: COORD_BITS]),
    .r_i        (stim[I_R +: COORD_BITS]),
    .lod_i      (stim[I_LOD +: LW]),
    .tag_i      (stim[I_TAG +: TAG_BITS]),
    .out_valid_o(out_valid),
    .out_ready_i(stim[I_READY]),
    .addr_o     (addr),
    .alpha_f_o  (alpha_f),
    .beta_f_o   (beta_f),
    .alpha_c_o  (alpha_c),
    .beta_c_o   (beta_c),
    .gamma_o    (gamma),
    .lod_o      (lod),
    .fine_o     (fine),
    .coarse_o   (coarse),
    .contour_o  (contour),
    .classify_o (classify),
    .layout_o   (layout),
    .tag_o      (tag)
  );

  assign got = {tag, layout, classify, contour, coarse, fine, lod, gamma, beta_c, alpha_c, beta_f, alpha_f,
                addr, out_valid, in_ready};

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
    integer k;
    begin
      bad = 0;
      check_field(i, "in_ready_o",  O_READY, 1);
      check_field(i, "out_valid_o", O_VALID, 1);
      for (k = 0; k < 8; k = k + 1) begin
        check_field(i, $sformatf("addr_o[%0d]", k), O_ADDR + k*AW, AW);
      end
      check_field(i, "alpha_f_o", O_ALPHA_F, W);
      check_field(i, "beta_f_o",  O_BETA_F, W);
      check_field(i, "alpha_c_o", O_ALPHA_C, W);
      check_field(i, "beta_c_o",  O_BETA_C, W);
      check_field(i, "gamma_o",   O_GAMMA, L);
      check_field(i, "lod_o",     O_LOD, LW);
      check_field(i, "fine_o",    O_FINE, 4);
      check_field(i, "coarse_o",  O_COARSE, 4);
      check_field(i, "contour_o", O_CONTOUR, 1);
      check_field(i, "classify_o", O_CLASSIFY, 1);
      check_field(i, "layout_o",  O_LAYOUT, 2);
      check_field(i, "tag_o",     O_TAG, TAG_BITS);
      if (bad != 0) failed = failed + 1;
      else          passed = passed + 1;
    end
  endtask

  `include "tb_vectors.svh"

endmodule
