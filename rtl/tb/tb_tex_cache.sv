// tb_tex_cache: self-checking vector testbench for rtl/tex_cache.v, the texel cache's tag
// stage, memory port, fills, fragment FIFO and data banks (docs/ARCHITECTURE.md sections
// 6 and 13.3). The vectors hold the memory port and the fetch side too: the memory
// responses, pop_i and the bank reads recorded from the model are replayed, and every
// output is checked.
//
// Files: one packed hex word per line, cycle 0 first.
//   stimulus word, LSB first: in_valid_i, addr_i, alpha_f_i, beta_f_i, alpha_c_i,
//                             beta_c_i, gamma_i, lod_i, fine_i, coarse_i, contour_i,
//                             layout_i, id_i, mem_req_ready_i, mem_rsp_valid_i,
//                             mem_rsp_id_i, mem_rsp_last_i, mem_rsp_tc1_i, mem_rsp_data_i,
//                             pop_i, rd_en_i, rd_addr_i
//   expected word, LSB first: in_ready_o, mem_req_valid_o, mem_req_line_o, mem_req_id_o,
//                             mem_rsp_ready_o, head_valid_o, head_ready_o, head_id_o,
//                             head_off_o, head_active_o, head_alpha_f_o, head_beta_f_o,
//                             head_alpha_c_o, head_beta_c_o, head_gamma_o, head_tag_o,
//                             head_morton_o, bank_data_o
//   mask word (mask.hex), packed like the expected word: 1 = compare.
// Some outputs are X in the RTL at times: the head_* fields are read from the FIFO
// memory, which has no reset, while the FIFO is empty, and a bank_data_o lane read from
// a bank entry never written. The vectors' mask has those bits 0, so this testbench
// reads it by default (MASK_FILE; +mask=<path> names another).
// Paths: parameters STIM_FILE / EXP_FILE / MASK_FILE, overridden by plusargs +stim=<path>
// +exp=<path> +mask=<path>. Plusargs, timing and the pass/fail protocol:
// rtl/tb/tb_vectors.svh (as every unit's testbench). The parameters must be those of
// vectors/cache/manifest.json.
module tb_tex_cache;

  parameter ADDR_BITS     = 32;
  parameter WEIGHT_BITS   = 9;
  parameter LOD_INT_BITS  = 5;
  parameter LOD_FRAC_BITS = 10;
  parameter TAG_BITS      = 16;
  parameter TEXEL_BITS    = 8;
  parameter SET_BITS      = 3;
  parameter WAYS          = 4;
  parameter POLICY        = 0;
  parameter FIFO_DEPTH    = 16;
  parameter TILE_BITS     = 3;
  parameter STIM_FILE     = "vectors/cache/stimulus.hex";
  parameter EXP_FILE      = "vectors/cache/expected.hex";
  parameter MASK_FILE     = "vectors/cache/mask.hex";
  parameter MAX_REPORT    = 10;

  localparam T   = TEXEL_BITS;
  localparam W   = WEIGHT_BITS;
  localparam L   = LOD_FRAC_BITS;
  localparam LW  = LOD_INT_BITS + LOD_FRAC_BITS;
  localparam AW  = ADDR_BITS;
  localparam IDW = 1 + SET_BITS + $clog2(WAYS);          // {half, set, way}
  localparam LNW = ADDR_BITS - 2*TILE_BITS;              // line address
  localparam OFW = 2*TILE_BITS;                          // texel offset in a line
  localparam BAW = SET_BITS + $clog2(WAYS) + 2*TILE_BITS - 2;  // one bank's address
  localparam HTW = 1 + LW + TAG_BITS;                    // {contour, lod, id}

  // Stimulus field offsets.
  localparam I_VALID     = 0;
  localparam I_ADDR      = I_VALID + 1;
  localparam I_ALPHA_F   = I_ADDR + 8*AW;
  localparam I_BETA_F    = I_ALPHA_F + W;
  localparam I_ALPHA_C   = I_BETA_F + W;
  localparam I_BETA_C    = I_ALPHA_C + W;
  localparam I_GAMMA     = I_BETA_C + W;
  localparam I_LOD       = I_GAMMA + L;
  localparam I_FINE      = I_LOD + LW;
  localparam I_COARSE    = I_FINE + 4;
  localparam I_CONTOUR   = I_COARSE + 4;
  localparam I_LAYOUT    = I_CONTOUR + 1;
  localparam I_ID        = I_LAYOUT + 2;
  localparam I_MREQ_RDY  = I_ID + TAG_BITS;
  localparam I_MRSP_VAL  = I_MREQ_RDY + 1;
  localparam I_MRSP_ID   = I_MRSP_VAL + 1;
  localparam I_MRSP_LAST = I_MRSP_ID + IDW;
  localparam I_MRSP_TC1  = I_MRSP_LAST + 1;
  localparam I_MRSP_DATA = I_MRSP_TC1 + 1;
  localparam I_POP       = I_MRSP_DATA + 16*T;
  localparam I_RD_EN     = I_POP + 1;
  localparam I_RD_ADDR   = I_RD_EN + 1;
  localparam IN_W        = I_RD_ADDR + 8*BAW;

  // Expected field offsets.
  localparam O_READY     = 0;
  localparam O_MREQ_VAL  = O_READY + 1;
  localparam O_MREQ_LN   = O_MREQ_VAL + 1;
  localparam O_MREQ_ID   = O_MREQ_LN + LNW;
  localparam O_MRSP_RDY  = O_MREQ_ID + IDW;
  localparam O_H_VALID   = O_MRSP_RDY + 1;
  localparam O_H_READY   = O_H_VALID + 1;
  localparam O_H_ID      = O_H_READY + 1;
  localparam O_H_OFF     = O_H_ID + 8*IDW;
  localparam O_H_ACTIVE  = O_H_OFF + 8*OFW;
  localparam O_H_ALPHA_F = O_H_ACTIVE + 8;
  localparam O_H_BETA_F  = O_H_ALPHA_F + W;
  localparam O_H_ALPHA_C = O_H_BETA_F + W;
  localparam O_H_BETA_C  = O_H_ALPHA_C + W;
  localparam O_H_GAMMA   = O_H_BETA_C + W;
  localparam O_H_TAG     = O_H_GAMMA + L;
  localparam O_H_MORTON  = O_H_TAG + HTW;
  localparam O_BANK      = O_H_MORTON + 1;
  localparam OUT_W       = O_BANK + 32*T;

  reg              clk;
  reg              rst_n;
  reg [IN_W-1:0]   stim;
  reg [OUT_W-1:0]  expv;

  wire             in_ready;
  wire             mreq_valid;
  wire [LNW-1:0]   mreq_line;
  wire [IDW-1:0]   mreq_id;
  wire             mrsp_ready;
  wire             h_valid;
  wire             h_ready;
  wire [8*IDW-1:0] h_id;
  wire [8*OFW-1:0] h_off;
  wire [7:0]       h_active;
  wire [W-1:0]     h_alpha_f;
  wire [W-1:0]     h_beta_f;
  wire [W-1:0]     h_alpha_c;
  wire [W-1:0]     h_beta_c;
  wire [L-1:0]     h_gamma;
  wire [HTW-1:0]   h_tag;
  wire             h_morton;
  wire [32*T-1:0]  bank_data;
  wire [OUT_W-1:0] got;

  tex_cache #(
    .ADDR_BITS(ADDR_BITS), .WEIGHT_BITS(WEIGHT_BITS), .LOD_INT_BITS(LOD_INT_BITS),
    .LOD_FRAC_BITS(LOD_FRAC_BITS), .TAG_BITS(TAG_BITS), .TEXEL_BITS(TEXEL_BITS),
    .SET_BITS(SET_BITS), .WAYS(WAYS), .POLICY(POLICY), .FIFO_DEPTH(FIFO_DEPTH),
    .TILE_BITS(TILE_BITS)
  ) dut (
    .clk_i          (clk),
    .rst_ni         (rst_n),
    .in_valid_i     (stim[I_VALID]),
    .in_ready_o     (in_ready),
    .addr_i         (stim[I_ADDR +: 8*AW]),
    .alpha_f_i      (stim[I_ALPHA_F +: W]),
    .beta_f_i       (stim[I_BETA_F +: W]),
    .alpha_c_i      (stim[I_ALPHA_C +: W]),
    .beta_c_i       (stim[I_BETA_C +: W]),
    .gamma_i        (stim[I_GAMMA +: L]),
    .lod_i          (stim[I_LOD +: LW]),
    .fine_i         (stim[I_FINE +: 4]),
    .coarse_i       (stim[I_COARSE +: 4]),
    .contour_i      (stim[I_CONTOUR]),
    .layout_i       (stim[I_LAYOUT +: 2]),
    .id_i           (stim[I_ID +: TAG_BITS]),
    .mem_req_valid_o(mreq_valid),
    .mem_req_ready_i(stim[I_MREQ_RDY]),
    .mem_req_line_o (mreq_line),
    .mem_req_id_o   (mreq_id),
    .mem_rsp_valid_i(stim[I_MRSP_VAL]),
    .mem_rsp_id_i   (stim[I_MRSP_ID +: IDW]),
    .mem_rsp_last_i (stim[I_MRSP_LAST]),
    .mem_rsp_tc1_i  (stim[I_MRSP_TC1]),
    .mem_rsp_data_i (stim[I_MRSP_DATA +: 16*T]),
    .mem_rsp_ready_o(mrsp_ready),
    .head_valid_o   (h_valid),
    .head_ready_o   (h_ready),
    .head_id_o      (h_id),
    .head_off_o     (h_off),
    .head_active_o  (h_active),
    .head_alpha_f_o (h_alpha_f),
    .head_beta_f_o  (h_beta_f),
    .head_alpha_c_o (h_alpha_c),
    .head_beta_c_o  (h_beta_c),
    .head_gamma_o   (h_gamma),
    .head_tag_o     (h_tag),
    .head_morton_o  (h_morton),
    .pop_i          (stim[I_POP]),
    .rd_en_i        (stim[I_RD_EN]),
    .rd_addr_i      (stim[I_RD_ADDR +: 8*BAW]),
    .bank_data_o    (bank_data)
  );

  assign got = {bank_data, h_morton, h_tag, h_gamma, h_beta_c, h_alpha_c, h_beta_f, h_alpha_f,
                h_active, h_off, h_id, h_ready, h_valid, mrsp_ready, mreq_id, mreq_line,
                mreq_valid, in_ready};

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
      check_field(i, "in_ready_o",      O_READY, 1);
      check_field(i, "mem_req_valid_o", O_MREQ_VAL, 1);
      check_field(i, "mem_req_line_o",  O_MREQ_LN, LNW);
      check_field(i, "mem_req_id_o",    O_MREQ_ID, IDW);
      check_field(i, "mem_rsp_ready_o", O_MRSP_RDY, 1);
      check_field(i, "head_valid_o",    O_H_VALID, 1);
      check_field(i, "head_ready_o",    O_H_READY, 1);
      check_field(i, "head_id_o",       O_H_ID, 8*IDW);
      check_field(i, "head_off_o",      O_H_OFF, 8*OFW);
      check_field(i, "head_active_o",   O_H_ACTIVE, 8);
      check_field(i, "head_alpha_f_o",  O_H_ALPHA_F, W);
      check_field(i, "head_beta_f_o",   O_H_BETA_F, W);
      check_field(i, "head_alpha_c_o",  O_H_ALPHA_C, W);
      check_field(i, "head_beta_c_o",   O_H_BETA_C, W);
      check_field(i, "head_gamma_o",    O_H_GAMMA, L);
      check_field(i, "head_tag_o",      O_H_TAG, HTW);
      check_field(i, "head_morton_o",   O_H_MORTON, 1);
      check_field(i, "bank_data_o",     O_BANK, 32*T);
      if (bad != 0) failed = failed + 1;
      else          passed = passed + 1;
    end
  endtask

  `include "tb_vectors.svh"

endmodule
