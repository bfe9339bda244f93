// tex_pipe: the whole texture pipeline (docs/ARCHITECTURE.md, section 13):
//
//   fragment -> tex_addr_gen (6) -> tex_cache: tag stage -> fragment FIFO
//            -> tex_fetch: fetch register -> tex_trilinear (3) -> tex_contour (2)
//            -> tex_classify (combinational) -> RGBT
//                                   tex_cache <-> memory port (13.2, the harness)
//                                   cls_* -> tex_classify's table (15.9)
//
// Wiring (13.3 - 13.5):
//   - The fragment ports (x_i .. tag_i, coordinate fragments' coord_i, u_i, v_i, r_i,
//     lod_i of section 15.10 included) are tex_addr_gen's.
//   - tex_addr_gen's out_ready_i is the tag stage's free (tex_cache in_ready_o); its
//     outputs, with tag_o as the fragment id, are the tag stage's input.
//   - tex_fetch takes the FIFO head and the pop / bank-read handshake of tex_cache and
//     drives tex_trilinear; the ALU's out_ready is the contour unit's in_ready, the
//     contour unit's out_ready is tex_classify's in_ready (= out_ready_i).
//   - The cache's fragment id is {classify, id} (its TAG_BITS is TAG_BITS + 1; classify
//     is tex_addr_gen's classify_o, word 13 bit 29, section 15.9).
//   - The ALU's tag is {contour, lod, classify, id} (2 + LOD_INT_BITS + LOD_FRAC_BITS +
//     TAG_BITS bits, id in the low bits); the fetch and the ALU carry it unchanged. The
//     contour unit takes lod, contour and {classify, id} (its tag, TAG_BITS + 1 bits) from
//     the ALU's tag_o.
//   - tex_classify (combinational) takes the contour unit's output: classify_i is the top
//     bit of the contour unit's tag, its tag the id; its outputs are out_valid_o,
//     out_rgbt_o, out_id_o, its in_ready the contour unit's out_ready.
//   - cls_valid_i, cls_index_i, cls_data_i: the write port of tex_classify's table
//     (2^TEXEL_BITS entries of 4*TEXEL_BITS bits, no reset; table[cls_index_i] <=
//     cls_data_i at the rising edge when cls_valid_i).
// ID_BITS = 1 + SET_BITS + log2(WAYS) (the memory port's ids),
// LINE_BITS = ADDR_BITS - 2*TILE_BITS.
//
// Parameters: those of tex_addr_gen (section 10.1), the ALU's TEXEL_BITS and GUARD_BITS
// (WEIGHT_BITS and LOD_FRAC_BITS shared with the address generator), and the cache's
// SET_BITS, WAYS, POLICY (0 LRU, 1 FIFO, 2 tree pseudo-LRU), FIFO_DEPTH (13.1), and
// TILE_BITS (the address generator's tiles and the cache's lines).
// Constraints: each unit's (checked by each unit), and those of section 13.1, checked at
// elaboration below: WAYS a power of two >= 2, FIFO_DEPTH a power of two >= 2,
// POLICY in {0, 1, 2}, SET_BITS >= 1, ADDR_BITS >= SET_BITS + 2*TILE_BITS + 1.
// Each unit is its own top level (co-simulated and synthesised alone); linting every
// rtl/*.v in one run sees several tops, which is by design here.
/* verilator lint_off MULTITOP */
module tex_pipe #(
  parameter X_BITS=14, COEF_BITS=32, ACC_BITS=48, MANT_BITS=24, RECIP_TABLE_BITS=10, NR_ITERS=1, LOG_TABLE_BITS=10,
  parameter WEIGHT_BITS=9, LOD_INT_BITS=5, LOD_FRAC_BITS=10, PLANE_BITS=3, ADDR_BITS=32, TAG_BITS=15,
  parameter TEXEL_BITS=8, GUARD_BITS=4, SET_BITS=3, WAYS=4, POLICY=0, FIFO_DEPTH=128,
  parameter TILE_BITS=3, COORD_BITS=32, COORD_FRAC_BITS=16
) (
  input  wire                              clk_i,
  input  wire                              rst_ni,
  input  wire                              cfg_valid_i,
  input  wire [PLANE_BITS+5:0]             cfg_addr_i,
  input  wire [31:0]                       cfg_data_i,
  input  wire                              in_valid_i,
  output wire                              in_ready_o,
  input  wire [X_BITS-1:0]                 x_i,
  input  wire [X_BITS-1:0]                 y_i,
  input  wire [PLANE_BITS-1:0]             plane_i,
  input  wire                              coord_i,
  input  wire [COORD_BITS-1:0]             u_i,
  input  wire [COORD_BITS-1:0]             v_i,
  input  wire [COORD_BITS-1:0]             r_i,
  input  wire [LOD_INT_BITS+LOD_FRAC_BITS-1:0] lod_i,
  input  wire [TAG_BITS-1:0]               tag_i,
  output wire                              out_valid_o,
  input  wire                              out_ready_i,
  output wire [4*TEXEL_BITS-1:0]           out_rgbt_o,
  output wire [TAG_BITS-1:0]               out_id_o,
  output wire                              mem_req_valid_o,
  input  wire                              mem_req_ready_i,
  output wire [ADDR_BITS-2*TILE_BITS-1:0]  mem_req_line_o,
  output wire [SET_BITS+$clog2(WAYS):0]    mem_req_id_o,
  input  wire                              mem_rsp_valid_i,
  input  wire [SET_BITS+$clog2(WAYS):0]    mem_rsp_id_i,
  input  wire                              mem_rsp_last_i,
  input  wire                              mem_rsp_tc1_i,
  input  wire [16*TEXEL_BITS-1:0]          mem_rsp_data_i,
  output wire                              mem_rsp_ready_o,
  input  wire                              cls_valid_i,
  input  wire [TEXEL_BITS-1:0]             cls_index_i,
  input  wire [4*TEXEL_BITS-1:0]           cls_data_i
);

  localparam AW  = ADDR_BITS;
  localparam T   = TEXEL_BITS;
  localparam W   = WEIGHT_BITS;
  localparam L   = LOD_FRAC_BITS;
  localparam LW  = LOD_INT_BITS + LOD_FRAC_BITS;   // LOD width
  localparam G   = GUARD_BITS;
  localparam WB  = $clog2(WAYS);
  localparam IDB = SET_BITS + WB + 1;              // ID_BITS
  localparam OB  = 2 * TILE_BITS;                  // offset bits of a texel in its line
  localparam BAB = SET_BITS + WB + OB - 2;         // bank address bits
  localparam ATB = 2 + LW + TAG_BITS;              // ALU tag {contour, lod, classify, id}

  // Elaboration-time parameter check (section 13.1): an illegal combination instantiates
  // a module that does not exist, which every tool reports as an error naming the problem.
  generate
    if (WAYS < 2 || (WAYS & (WAYS - 1)) != 0 || FIFO_DEPTH < 2 ||
        (FIFO_DEPTH & (FIFO_DEPTH - 1)) != 0 || POLICY < 0 || POLICY > 2 ||
        SET_BITS < 1 || AW < SET_BITS + OB + 1)
    begin : g_param_error
      tex_pipe_illegal_parameters_see_header_constraints u_param_error ();
    end
  endgenerate

  // ---------------------------------------------------------------------------------
  // Address generator.
  // ---------------------------------------------------------------------------------
  wire                ag_valid;
  wire                ag_ready;
  wire [8*AW-1:0]     ag_addr;
  wire [W-1:0]        ag_alpha_f;
  wire [W-1:0]        ag_beta_f;
  wire [W-1:0]        ag_alpha_c;
  wire [W-1:0]        ag_beta_c;
  wire [L-1:0]        ag_gamma;
  wire [LW-1:0]       ag_lod;
  wire [3:0]          ag_fine;
  wire [3:0]          ag_coarse;
  wire                ag_contour;
  wire                ag_classify;
  wire [1:0]          ag_layout;
  wire [TAG_BITS-1:0] ag_id;

  tex_addr_gen #(
    .X_BITS           (X_BITS),
    .COEF_BITS        (COEF_BITS),
    .ACC_BITS         (ACC_BITS),
    .MANT_BITS        (MANT_BITS),
    .RECIP_TABLE_BITS (RECIP_TABLE_BITS),
    .NR_ITERS         (NR_ITERS),
    .LOG_TABLE_BITS   (LOG_TABLE_BITS),
    .WEIGHT_BITS      (WEIGHT_BITS),
    .LOD_INT_BITS     (LOD_INT_BITS),
    .LOD_FRAC_BITS    (LOD_FRAC_BITS),
    .PLANE_BITS       (PLANE_BITS),
    .ADDR_BITS        (ADDR_BITS),
    .TAG_BITS         (TAG_BITS),
    .TILE_BITS        (TILE_BITS),
    .COORD_BITS       (COORD_BITS),
    .COORD_FRAC_BITS  (COORD_FRAC_BITS)
  ) u_addr_gen (
    .clk_i       (clk_i),
    .rst_ni      (rst_ni),
    .cfg_valid_i (cfg_valid_i),
    .cfg_addr_i  (cfg_addr_i),
    .cfg_data_i  (cfg_data_i),
    .in_valid_i  (in_valid_i),
    .in_ready_o  (in_ready_o),
    .x_i         (x_i),
    .y_i         (y_i),
    .plane_i     (plane_i),
    .coord_i     (coord_i),
    .u_i         (u_i),
    .v_i         (v_i),
    .r_i         (r_i),
    .lod_i       (lod_i),
    .tag_i       (tag_i),
    .out_valid_o (ag_valid),
    .out_ready_i (ag_ready),
    .addr_o      (ag_addr),
    .alpha_f_o   (ag_alpha_f),
    .beta_f_o    (ag_beta_f),
    .alpha_c_o   (ag_alpha_c),
    .beta_c_o    (ag_beta_c),
    .gamma_o     (ag_gamma),
    .lod_o       (ag_lod),
    .fine_o      (ag_fine),
    .coarse_o    (ag_coarse),
    .contour_o   (ag_contour),
    .classify_o  (ag_classify),
    .layout_o    (ag_layout),
    .tag_o       (ag_id)
  );

  // ---------------------------------------------------------------------------------
  // Texel cache: tag stage, memory port, fills, FIFO, banks.
  // ---------------------------------------------------------------------------------
  wire                head_valid;      // FIFO non-empty: not needed by the fetch (head_ready
                                       // implies it), kept for observation only
  wire                head_ready;
  wire [8*IDB-1:0]    head_id;
  wire [8*OB-1:0]     head_off;
  wire [7:0]          head_active;
  wire [W-1:0]        head_alpha_f;
  wire [W-1:0]        head_beta_f;
  wire [W-1:0]        head_alpha_c;
  wire [W-1:0]        head_beta_c;
  wire [L-1:0]        head_gamma;
  wire [ATB-1:0]      head_tag;
  wire                head_morton;
  wire                pop;
  wire                rd_en;
  wire [8*BAB-1:0]    rd_addr;
  wire [32*T-1:0]     bank_data;

  wire unused_head_valid;
  assign unused_head_valid = head_valid;

  tex_cache #(
    .ADDR_BITS     (ADDR_BITS),
    .WEIGHT_BITS   (WEIGHT_BITS),
    .LOD_INT_BITS  (LOD_INT_BITS),
    .LOD_FRAC_BITS (LOD_FRAC_BITS),
    .TAG_BITS      (TAG_BITS + 1),
    .TEXEL_BITS    (TEXEL_BITS),
    .SET_BITS      (SET_BITS),
    .WAYS          (WAYS),
    .POLICY        (POLICY),
    .FIFO_DEPTH    (FIFO_DEPTH),
    .TILE_BITS     (TILE_BITS)
  ) u_cache (
    .clk_i           (clk_i),
    .rst_ni          (rst_ni),
    .in_valid_i      (ag_valid),
    .in_ready_o      (ag_ready),
    .addr_i          (ag_addr),
    .alpha_f_i       (ag_alpha_f),
    .beta_f_i        (ag_beta_f),
    .alpha_c_i       (ag_alpha_c),
    .beta_c_i        (ag_beta_c),
    .gamma_i         (ag_gamma),
    .lod_i           (ag_lod),
    .fine_i          (ag_fine),
    .coarse_i        (ag_coarse),
    .contour_i       (ag_contour),
    .layout_i        (ag_layout),
    .id_i            ({ag_classify, ag_id}),
    .mem_req_valid_o (mem_req_valid_o),
    .mem_req_ready_i (mem_req_ready_i),
    .mem_req_line_o  (mem_req_line_o),
    .mem_req_id_o    (mem_req_id_o),
    .mem_rsp_valid_i (mem_rsp_valid_i),
    .mem_rsp_id_i    (mem_rsp_id_i),
    .mem_rsp_last_i  (mem_rsp_last_i),
    .mem_rsp_tc1_i   (mem_rsp_tc1_i),
    .mem_rsp_data_i  (mem_rsp_data_i),
    .mem_rsp_ready_o (mem_rsp_ready_o),
    .head_valid_o    (head_valid),
    .head_ready_o    (head_ready),
    .head_id_o       (head_id),
    .head_off_o      (head_off),
    .head_active_o   (head_active),
    .head_alpha_f_o  (head_alpha_f),
    .head_beta_f_o   (head_beta_f),
    .head_alpha_c_o  (head_alpha_c),
    .head_beta_c_o   (head_beta_c),
    .head_gamma_o    (head_gamma),
    .head_tag_o      (head_tag),
    .head_morton_o   (head_morton),
    .pop_i           (pop),
    .rd_en_i         (rd_en),
    .rd_addr_i       (rd_addr),
    .bank_data_o     (bank_data)
  );

  // ---------------------------------------------------------------------------------
  // Fetch register.
  // ---------------------------------------------------------------------------------
  wire                alu_valid;
  wire                alu_ready;
  wire [32*T-1:0]     alu_texels;
  wire [W-1:0]        alu_alpha_f;
  wire [W-1:0]        alu_beta_f;
  wire [W-1:0]        alu_alpha_c;
  wire [W-1:0]        alu_beta_c;
  wire [L-1:0]        alu_gamma;
  wire [ATB-1:0]      alu_tag;

  tex_fetch #(
    .TEXEL_BITS    (TEXEL_BITS),
    .WEIGHT_BITS   (WEIGHT_BITS),
    .LOD_FRAC_BITS (LOD_FRAC_BITS),
    .SET_BITS      (SET_BITS),
    .WAYS          (WAYS),
    .TAG_BITS      (ATB),
    .TILE_BITS     (TILE_BITS)
  ) u_fetch (
    .clk_i          (clk_i),
    .rst_ni         (rst_ni),
    .head_ready_i   (head_ready),
    .head_id_i      (head_id),
    .head_off_i     (head_off),
    .head_active_i  (head_active),
    .head_alpha_f_i (head_alpha_f),
    .head_beta_f_i  (head_beta_f),
    .head_alpha_c_i (head_alpha_c),
    .head_beta_c_i  (head_beta_c),
    .head_gamma_i   (head_gamma),
    .head_tag_i     (head_tag),
    .head_morton_i  (head_morton),
    .pop_o          (pop),
    .rd_en_o        (rd_en),
    .rd_addr_o      (rd_addr),
    .bank_data_i    (bank_data),
    .out_valid_o    (alu_valid),
    .out_ready_i    (alu_ready),
    .texels_o       (alu_texels),
    .alpha_f_o      (alu_alpha_f),
    .beta_f_o       (alu_beta_f),
    .alpha_c_o      (alu_alpha_c),
    .beta_c_o       (alu_beta_c),
    .gamma_o        (alu_gamma),
    .tag_o          (alu_tag)
  );

  // ---------------------------------------------------------------------------------
  // Trilinear ALU, contour unit, classification table.
  // ---------------------------------------------------------------------------------
  wire                tri_valid;
  wire                con_ready;
  wire [4*T-1:0]      tri_rgbt;
  wire [T+G-1:0]      tri_t_ext;
  wire [ATB-1:0]      tri_tag;
  wire                con_valid;
  wire                cls_ready;
  wire [4*T-1:0]      con_rgbt;
  wire [TAG_BITS:0]   con_tag;       // {classify, id}

  tex_trilinear #(
    .TEXEL_BITS    (TEXEL_BITS),
    .WEIGHT_BITS   (WEIGHT_BITS),
    .LOD_FRAC_BITS (LOD_FRAC_BITS),
    .GUARD_BITS    (GUARD_BITS),
    .TAG_BITS      (ATB)
  ) u_trilinear (
    .clk_i       (clk_i),
    .rst_ni      (rst_ni),
    .in_valid_i  (alu_valid),
    .in_ready_o  (alu_ready),
    .texels_i    (alu_texels),
    .alpha_f_i   (alu_alpha_f),
    .beta_f_i    (alu_beta_f),
    .alpha_c_i   (alu_alpha_c),
    .beta_c_i    (alu_beta_c),
    .gamma_i     (alu_gamma),
    .tag_i       (alu_tag),
    .out_valid_o (tri_valid),
    .out_ready_i (con_ready),
    .rgbt_o      (tri_rgbt),
    .t_ext_o     (tri_t_ext),
    .tag_o       (tri_tag)
  );

  tex_contour #(
    .TEXEL_BITS    (TEXEL_BITS),
    .LOD_FRAC_BITS (LOD_FRAC_BITS),
    .LOD_INT_BITS  (LOD_INT_BITS),
    .GUARD_BITS    (GUARD_BITS),
    .TAG_BITS      (TAG_BITS + 1)
  ) u_contour (
    .clk_i       (clk_i),
    .rst_ni      (rst_ni),
    .in_valid_i  (tri_valid),
    .in_ready_o  (con_ready),
    .rgbt_i      (tri_rgbt),
    .t_ext_i     (tri_t_ext),
    .lod_i       (tri_tag[TAG_BITS+1 +: LW]),
    .contour_i   (tri_tag[ATB-1]),
    .tag_i       (tri_tag[TAG_BITS:0]),
    .out_valid_o (con_valid),
    .out_ready_i (cls_ready),
    .rgbt_o      (con_rgbt),
    .tag_o       (con_tag)
  );

  tex_classify #(
    .TEXEL_BITS (TEXEL_BITS),
    .TAG_BITS   (TAG_BITS)
  ) u_classify (
    .clk_i       (clk_i),
    .cls_valid_i (cls_valid_i),
    .cls_index_i (cls_index_i),
    .cls_data_i  (cls_data_i),
    .in_valid_i  (con_valid),
    .in_ready_o  (cls_ready),
    .rgbt_i      (con_rgbt),
    .classify_i  (con_tag[TAG_BITS]),
    .tag_i       (con_tag[TAG_BITS-1:0]),
    .out_valid_o (out_valid_o),
    .out_ready_i (out_ready_i),
    .rgbt_o      (out_rgbt_o),
    .tag_o       (out_id_o)
  );

endmodule
