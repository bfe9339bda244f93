// tb_tex_pipe: self-checking vector testbench for rtl/tex_pipe.v, the whole pipeline
// (docs/ARCHITECTURE.md sections 6 and 13). The vectors hold the memory port too: the
// memory responses recorded from the harness's memory model are replayed, and the
// pipeline's memory requests are checked like every other output, so the replay is
// valid exactly as long as the RTL asks for the same lines in the same cycles.
//
// Files: one packed hex word per line, cycle 0 first.
//   stimulus word, LSB first: cfg_valid_i, cfg_addr_i, cfg_data_i, in_valid_i, x_i, y_i,
//                             plane_i, coord_i, u_i, v_i, r_i, lod_i, tag_i, out_ready_i, mem_req_ready_i,
//                             mem_rsp_valid_i, mem_rsp_id_i, mem_rsp_last_i, mem_rsp_tc1_i,
//                             mem_rsp_data_i, cls_valid_i, cls_index_i, cls_data_i
//   expected word, LSB first: in_ready_o, out_valid_o, out_rgbt_o, out_id_o,
//                             mem_req_valid_o, mem_req_line_o, mem_req_id_o, mem_rsp_ready_o
// Plusargs, timing and the pass/fail protocol: rtl/tb/tb_vectors.svh (as every unit's
// testbench). The parameters must be those of vectors/pipe/manifest.json.
module tb_tex_pipe;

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
  parameter TEXEL_BITS       = 8;
  parameter GUARD_BITS       = 4;
  parameter SET_BITS         = 3;
  parameter WAYS             = 4;
  parameter POLICY           = 0;
  parameter FIFO_DEPTH       = 128;
  parameter TILE_BITS        = 3;
  parameter COORD_BITS       = 32;
  parameter COORD_FRAC_BITS  = 16;
  parameter STIM_FILE        = "vectors/pipe/stimulus.hex";
  parameter EXP_FILE         = "vectors/pipe/expected.hex";
  parameter MASK_FILE        = "";   // no compare mask (+mask=<path> gives one)
  parameter MAX_REPORT       = 10;

  localparam T    = TEXEL_BITS;
  localparam IDW  = 1 + SET_BITS + $clog2(WAYS);
  localparam LNW  = ADDR_BITS - 2*TILE_BITS;

  // Stimulus field offsets.
  localparam I_CFG_VALID = 0;
  localparam I_CFG_ADDR  = I_CFG_VALID + 1;
  localparam I_CFG_DATA  = I_CFG_ADDR + PLANE_BITS + 6;
  localparam I_VALID     = I_CFG_DATA + 32;
  localparam I_X         = I_VALID + 1;
  localparam I_Y         = I_X + X_BITS;
  localparam I_PLANE     = I_Y + X_BITS;
  localparam I_COORD     = I_PLANE + PLANE_BITS;
  localparam I_U         = I_COORD + 1;
  localparam I_V         = I_U + COORD_BITS;
  localparam I_R         = I_V + COORD_BITS;
  localparam I_LOD       = I_R + COORD_BITS;
  localparam I_TAG       = I_LOD + LOD_INT_BITS + LOD_FRAC_BITS;
  localparam I_READY     = I_TAG + TAG_BITS;
  localparam I_MREQ_RDY  = I_READY + 1;
  localparam I_MRSP_VAL  = I_MREQ_RDY + 1;
  localparam I_MRSP_ID   = I_MRSP_VAL + 1;
  localparam I_MRSP_LAST = I_MRSP_ID + IDW;
  localparam I_MRSP_TC1  = I_MRSP_LAST + 1;
  localparam I_MRSP_DATA = I_MRSP_TC1 + 1;
  localparam I_CLS_VALID = I_MRSP_DATA + 16*T;
  localparam I_CLS_INDEX = I_CLS_VALID + 1;
  localparam I_CLS_DATA  = I_CLS_INDEX + T;
  localparam IN_W        = I_CLS_DATA + 4*T;

  // Expected field offsets.
  localparam O_READY    = 0;
  localparam O_VALID    = O_READY + 1;
  localparam O_RGBT     = O_VALID + 1;
  localparam O_ID       = O_RGBT + 4*T;
  localparam O_MREQ_VAL = O_ID + TAG_BITS;
  localparam O_MREQ_LN  = O_MREQ_VAL + 1;
  localparam O_MREQ_ID  = O_MREQ_LN + LNW;
  localparam O_MRSP_RDY = O_MREQ_ID + IDW;
  localparam OUT_W      = O_MRSP_RDY + 1;

  reg              clk;
  reg              rst_n;
  reg [IN_W-1:0]   stim;
  reg [OUT_W-1:0]  expv;

  wire                in_ready;
  wire                out_valid;
  wire [4*T-1:0]      rgbt;
  wire [TAG_BITS-1:0] id;
  wire                mreq_valid;
  wire [LNW-1:0]      mreq_line;
  wire [IDW-1:0]      mreq_id;
  wire                mrsp_ready;
  wire [OUT_W-1:0]    got;

  tex_pipe #(
    .X_BITS(X_BITS), .COEF_BITS(COEF_BITS), .ACC_BITS(ACC_BITS), .MANT_BITS(MANT_BITS),
    .RECIP_TABLE_BITS(RECIP_TABLE_BITS), .NR_ITERS(NR_ITERS), .LOG_TABLE_BITS(LOG_TABLE_BITS),
    .WEIGHT_BITS(WEIGHT_BITS), .LOD_INT_BITS(LOD_INT_BITS), .LOD_FRAC_BITS(LOD_FRAC_BITS),
    .PLANE_BITS(PLANE_BITS), .ADDR_BITS(ADDR_BITS), .TAG_BITS(TAG_BITS), .TEXEL_BITS(TEXEL_BITS),
    .GUARD_BITS(GUARD_BITS), .SET_BITS(SET_BITS), .WAYS(WAYS), .POLICY(POLICY),
    .FIFO_DEPTH(FIFO_DEPTH), .TILE_BITS(TILE_BITS),
    .COORD_BITS(COORD_BITS), .COORD_FRAC_BITS(COORD_FRAC_BITS)
  ) dut (
    .clk_i          (clk),
    .rst_ni         (rst_n),
    .cfg_valid_i    (stim[I_CFG_VALID]),
    .cfg_addr_i     (stim[I_CFG_ADDR +: PLANE_BITS + 6]),
    .cfg_data_i     (stim[I_CFG_DATA +: 32]),
    .in_valid_i     (stim[I_VALID]),
    .in_ready_o     (in_ready),
    .x_i            (stim[I_X +: X_BITS]),
    .y_i            (stim[I_Y +: X_BITS]),
    .plane_i        (stim[I_PLANE +: PLANE_BITS]),
    .coord_i        (stim[I_COORD]),
    .u_i            (stim[I_U +: COORD_BITS]),
    .v_i            (stim[I_V +: COORD_BITS]),
    .r_i            (stim[I_R +: COORD_BITS]),
    .lod_i          (stim[I_LOD +: LOD_INT_BITS + LOD_FRAC_BITS]),
    .tag_i          (stim[I_TAG +: TAG_BITS]),
    .out_valid_o    (out_valid),
    .out_ready_i    (stim[I_READY]),
    .out_rgbt_o     (rgbt),
    .out_id_o       (id),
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
    .cls_valid_i    (stim[I_CLS_VALID]),
    .cls_index_i    (stim[I_CLS_INDEX +: T]),
    .cls_data_i     (stim[I_CLS_DATA +: 4*T])
  );

  assign got = {mrsp_ready, mreq_id, mreq_line, mreq_valid, id, rgbt, out_valid, in_ready};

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
      check_field(i, "out_valid_o",     O_VALID, 1);
      check_field(i, "out_rgbt_o",      O_RGBT, 4*T);
      check_field(i, "out_id_o",        O_ID, TAG_BITS);
      check_field(i, "mem_req_valid_o", O_MREQ_VAL, 1);
      check_field(i, "mem_req_line_o",  O_MREQ_LN, LNW);
      check_field(i, "mem_req_id_o",    O_MREQ_ID, IDW);
      check_field(i, "mem_rsp_ready_o", O_MRSP_RDY, 1);
      if (bad != 0) failed = failed + 1;
      else          passed = passed + 1;
    end
  endtask

  `include "tb_vectors.svh"

endmodule
