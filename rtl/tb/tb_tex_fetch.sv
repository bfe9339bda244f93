// tb_tex_fetch: self-checking vector testbench for rtl/tex_fetch.v, the four-texel fetch
// (docs/ARCHITECTURE.md sections 6 and 13.4). The vectors hold the cache side: the FIFO
// head and the bank outputs recorded from the model are replayed, and the fetch's pops,
// bank reads and ALU transactions are checked.
//
// Files: one packed hex word per line, cycle 0 first.
//   stimulus word, LSB first: head_ready_i, head_id_i, head_off_i, head_active_i,
//                             head_alpha_f_i, head_beta_f_i, head_alpha_c_i,
//                             head_beta_c_i, head_gamma_i, head_tag_i, head_morton_i,
//                             bank_data_i, out_ready_i
//   expected word, LSB first: pop_o, rd_en_o, rd_addr_o, out_valid_o, texels_o,
//                             alpha_f_o, beta_f_o, alpha_c_o, beta_c_o, gamma_o, tag_o
// Paths: parameters STIM_FILE / EXP_FILE / MASK_FILE, overridden by plusargs +stim=<path>
// +exp=<path> +mask=<path> (a compare mask; none by default: every output of tex_fetch
// is defined). Plusargs, timing and the pass/fail protocol: rtl/tb/tb_vectors.svh (as
// every unit's testbench). The parameters must be those of vectors/fetch/manifest.json.
module tb_tex_fetch;

  parameter TEXEL_BITS    = 8;
  parameter WEIGHT_BITS   = 9;
  parameter LOD_FRAC_BITS = 10;
  parameter SET_BITS      = 3;
  parameter WAYS          = 4;
  parameter TAG_BITS      = 30;
  parameter TILE_BITS     = 3;
  parameter STIM_FILE     = "vectors/fetch/stimulus.hex";
  parameter EXP_FILE      = "vectors/fetch/expected.hex";
  parameter MASK_FILE     = "";   // no compare mask (+mask=<path> gives one)
  parameter MAX_REPORT    = 10;

  localparam T   = TEXEL_BITS;
  localparam W   = WEIGHT_BITS;
  localparam L   = LOD_FRAC_BITS;
  localparam IDW = 1 + SET_BITS + $clog2(WAYS);          // {half, set, way}
  localparam OFW = 2*TILE_BITS;                          // texel offset in a line
  localparam BAW = SET_BITS + $clog2(WAYS) + 2*TILE_BITS - 2;  // one bank's address

  // Stimulus field offsets.
  localparam I_H_READY   = 0;
  localparam I_H_ID      = I_H_READY + 1;
  localparam I_H_OFF     = I_H_ID + 8*IDW;
  localparam I_H_ACTIVE  = I_H_OFF + 8*OFW;
  localparam I_H_ALPHA_F = I_H_ACTIVE + 8;
  localparam I_H_BETA_F  = I_H_ALPHA_F + W;
  localparam I_H_ALPHA_C = I_H_BETA_F + W;
  localparam I_H_BETA_C  = I_H_ALPHA_C + W;
  localparam I_H_GAMMA   = I_H_BETA_C + W;
  localparam I_H_TAG     = I_H_GAMMA + L;
  localparam I_H_MORTON  = I_H_TAG + TAG_BITS;
  localparam I_BANK      = I_H_MORTON + 1;
  localparam I_READY     = I_BANK + 32*T;
  localparam IN_W        = I_READY + 1;

  // Expected field offsets.
  localparam O_POP      = 0;
  localparam O_RD_EN    = O_POP + 1;
  localparam O_RD_ADDR  = O_RD_EN + 1;
  localparam O_VALID    = O_RD_ADDR + 8*BAW;
  localparam O_TEXELS   = O_VALID + 1;
  localparam O_ALPHA_F  = O_TEXELS + 32*T;
  localparam O_BETA_F   = O_ALPHA_F + W;
  localparam O_ALPHA_C  = O_BETA_F + W;
  localparam O_BETA_C   = O_ALPHA_C + W;
  localparam O_GAMMA    = O_BETA_C + W;
  localparam O_TAG      = O_GAMMA + L;
  localparam OUT_W      = O_TAG + TAG_BITS;

  reg              clk;
  reg              rst_n;
  reg [IN_W-1:0]   stim;
  reg [OUT_W-1:0]  expv;

  wire                pop;
  wire                rd_en;
  wire [8*BAW-1:0]    rd_addr;
  wire                out_valid;
  wire [32*T-1:0]     texels;
  wire [W-1:0]        alpha_f;
  wire [W-1:0]        beta_f;
  wire [W-1:0]        alpha_c;
  wire [W-1:0]        beta_c;
  wire [L-1:0]        gamma;
  wire [TAG_BITS-1:0] tag;
  wire [OUT_W-1:0]    got;

  tex_fetch #(
    .TEXEL_BITS(TEXEL_BITS), .WEIGHT_BITS(WEIGHT_BITS), .LOD_FRAC_BITS(LOD_FRAC_BITS),
    .SET_BITS(SET_BITS), .WAYS(WAYS), .TAG_BITS(TAG_BITS), .TILE_BITS(TILE_BITS)
  ) dut (
    .clk_i         (clk),
    .rst_ni        (rst_n),
    .head_ready_i  (stim[I_H_READY]),
    .head_id_i     (stim[I_H_ID +: 8*IDW]),
    .head_off_i    (stim[I_H_OFF +: 8*OFW]),
    .head_active_i (stim[I_H_ACTIVE +: 8]),
    .head_alpha_f_i(stim[I_H_ALPHA_F +: W]),
    .head_beta_f_i (stim[I_H_BETA_F +: W]),
    .head_alpha_c_i(stim[I_H_ALPHA_C +: W]),
    .head_beta_c_i (stim[I_H_BETA_C +: W]),
    .head_gamma_i  (stim[I_H_GAMMA +: L]),
    .head_tag_i    (stim[I_H_TAG +: TAG_BITS]),
    .head_morton_i (stim[I_H_MORTON]),
    .pop_o         (pop),
    .rd_en_o       (rd_en),
    .rd_addr_o     (rd_addr),
    .bank_data_i   (stim[I_BANK +: 32*T]),
    .out_valid_o   (out_valid),
    .out_ready_i   (stim[I_READY]),
    .texels_o      (texels),
    .alpha_f_o     (alpha_f),
    .beta_f_o      (beta_f),
    .alpha_c_o     (alpha_c),
    .beta_c_o      (beta_c),
    .gamma_o       (gamma),
    .tag_o         (tag)
  );

  assign got = {tag, gamma, beta_c, alpha_c, beta_f, alpha_f, texels, out_valid, rd_addr,
                rd_en, pop};

  // Optional waveform: +vcd=<path> dumps the DUT.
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
      check_field(i, "pop_o",       O_POP, 1);
      check_field(i, "rd_en_o",     O_RD_EN, 1);
      check_field(i, "rd_addr_o",   O_RD_ADDR, 8*BAW);
      check_field(i, "out_valid_o", O_VALID, 1);
      check_field(i, "texels_o",    O_TEXELS, 32*T);
      check_field(i, "alpha_f_o",   O_ALPHA_F, W);
      check_field(i, "beta_f_o",    O_BETA_F, W);
      check_field(i, "alpha_c_o",   O_ALPHA_C, W);
      check_field(i, "beta_c_o",    O_BETA_C, W);
      check_field(i, "gamma_o",     O_GAMMA, L);
      check_field(i, "tag_o",       O_TAG, TAG_BITS);
      if (bad != 0) failed = failed + 1;
      else          passed = passed + 1;
    end
  endtask

  `include "tb_vectors.svh"

endmodule
