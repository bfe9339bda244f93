// tex_addr_gen_props: formal wrapper of tex_addr_gen (handshake of docs/ARCHITECTURE.md
// section 3; run by tools/formal.sh, k-induction). Yosys open front end only: immediate
// assert/assume in always blocks, $past; no SVA, no bind.
//
// Environment (assumptions):
//   E1  reset (rst_ni low) in the first cycle; afterwards reset may come at any cycle;
//   E2  an offered input is held, valid and every data bit, until it is taken
//       (in_valid_i && !in_ready_o => the same offer next cycle);
//   E3  tags are the sequence numbers of the transfers: an offered input carries
//       tag_i = (transfers taken since reset) mod 2^TAG_BITS.
// Properties (assertions):
//   P1  reset: out_valid_o is 0 while rst_ni is low and in the cycle after; in_ready_o is 1
//       in the cycle after;
//   P2  stall: out_valid_o && !out_ready_i => next cycle out_valid_o and every data output
//       (addr_o, the weights, gamma_o, lod_o, fine_o, coarse_o, contour_o, classify_o, layout_o, tag_o)
//       unchanged;
//   P3  order: a valid output carries the next tag expected out (no transaction dropped,
//       duplicated or reordered: tags leave in the order they came in);
//   P4  bound: transactions in flight (taken, not yet delivered) <= N = 6, and the unit
//       refuses input only when it holds N and the output is stalled
//       (in_ready_o == !(in flight == N && !out_ready_i));
//   P5  (internal, for the induction) the counters agree (tag in = tag out + in flight), the
//       stage valid bits hold exactly the transactions in flight, and the j-th valid stage
//       from the output holds tag (next expected out) + j.
// Covers (reachability, so that the assumptions are not vacuous): a transfer out of a full
// pipeline right after a stall; the tags wrapping around (2^TAG_BITS transfers out).
// The configuration port is free: the plane table may be written in any cycle (no property
// depends on its contents). tools/formal.sh cuts the datapath: every cell outside the
// input cone of the stage valid and tag registers becomes a free input, so a data register
// loads any value when its stage moves and holds otherwise; every behaviour of the unit is
// one of the cut model's. The ROM parameters (MANT_BITS, RECIP_TABLE_BITS, LOD_FRAC_BITS,
// LOG_TABLE_BITS) keep the values the ROMs in rtl/ are generated for.
module tex_addr_gen_props #(
  parameter X_BITS           = 4,
  parameter COEF_BITS        = 8,
  parameter ACC_BITS         = 14,
  parameter MANT_BITS        = 24,
  parameter RECIP_TABLE_BITS = 10,
  parameter NR_ITERS         = 1,
  parameter LOG_TABLE_BITS   = 10,
  parameter WEIGHT_BITS      = 2,
  parameter LOD_INT_BITS     = 3,
  parameter LOD_FRAC_BITS    = 8,
  parameter PLANE_BITS       = 1,
  parameter ADDR_BITS        = 16,
  parameter TAG_BITS         = 3,
  parameter TILE_BITS        = 2,
  parameter COORD_BITS       = 6,
  parameter COORD_FRAC_BITS  = 3
) (
  input wire                  clk_i,
  input wire                  rst_ni,
  input wire                  cfg_valid_i,
  input wire [PLANE_BITS+5:0] cfg_addr_i,
  input wire [31:0]           cfg_data_i,
  input wire                  in_valid_i,
  input wire [X_BITS-1:0]     x_i,
  input wire [X_BITS-1:0]     y_i,
  input wire [PLANE_BITS-1:0] plane_i,
  input wire                  coord_i,
  input wire [COORD_BITS-1:0] u_i,
  input wire [COORD_BITS-1:0] v_i,
  input wire [COORD_BITS-1:0] r_i,
  input wire [LOD_INT_BITS+LOD_FRAC_BITS-1:0] lod_i,
  input wire [TAG_BITS-1:0]   tag_i,
  input wire                  out_ready_i
);
  localparam N  = 6;                          // pipeline depth
  localparam W  = WEIGHT_BITS;
  localparam L  = LOD_FRAC_BITS;
  localparam LW = LOD_INT_BITS + LOD_FRAC_BITS;
  localparam CW = 4;                          // in-flight counter width (holds N + 1)

  wire                   in_ready_o;
  wire                   out_valid_o;
  wire [8*ADDR_BITS-1:0] addr_o;
  wire [W-1:0]           alpha_f_o;
  wire [W-1:0]           beta_f_o;
  wire [W-1:0]           alpha_c_o;
  wire [W-1:0]           beta_c_o;
  wire [L-1:0]           gamma_o;
  wire [LW-1:0]          lod_o;
  wire [3:0]             fine_o;
  wire [3:0]             coarse_o;
  wire                   contour_o;
  wire                   classify_o;
  wire [1:0]             layout_o;
  wire [TAG_BITS-1:0]    tag_o;

  tex_addr_gen #(
    .X_BITS(X_BITS), .COEF_BITS(COEF_BITS), .ACC_BITS(ACC_BITS), .MANT_BITS(MANT_BITS),
    .RECIP_TABLE_BITS(RECIP_TABLE_BITS), .NR_ITERS(NR_ITERS), .LOG_TABLE_BITS(LOG_TABLE_BITS),
    .WEIGHT_BITS(WEIGHT_BITS), .LOD_INT_BITS(LOD_INT_BITS), .LOD_FRAC_BITS(LOD_FRAC_BITS),
    .PLANE_BITS(PLANE_BITS), .ADDR_BITS(ADDR_BITS), .TAG_BITS(TAG_BITS), .TILE_BITS(TILE_BITS),
    .COORD_BITS(COORD_BITS), .COORD_FRAC_BITS(COORD_FRAC_BITS)
  ) dut (
    .clk_i(clk_i), .rst_ni(rst_ni),
    .cfg_valid_i(cfg_valid_i), .cfg_addr_i(cfg_addr_i), .cfg_data_i(cfg_data_i),
    .in_valid_i(in_valid_i), .in_ready_o(in_ready_o),
    .x_i(x_i), .y_i(y_i), .plane_i(plane_i), .coord_i(coord_i), .u_i(u_i), .v_i(v_i),
    .r_i(r_i), .lod_i(lod_i), .tag_i(tag_i),
    .out_valid_o(out_valid_o), .out_ready_i(out_ready_i),
    .addr_o(addr_o), .alpha_f_o(alpha_f_o), .beta_f_o(beta_f_o), .alpha_c_o(alpha_c_o),
    .beta_c_o(beta_c_o), .gamma_o(gamma_o), .lod_o(lod_o), .fine_o(fine_o),
    .coarse_o(coarse_o), .contour_o(contour_o), .classify_o(classify_o), .layout_o(layout_o), .tag_o(tag_o)
  );

  // Internal registers (the `ifdef FORMAL` block of rtl/tex_addr_gen.v).
  (* hierconn, keep *) wire [N-1:0]          \dut.f_valid ;
  (* hierconn, keep *) wire [N*TAG_BITS-1:0] \dut.f_tag ;
  wire [N-1:0]          st_valid = \dut.f_valid ;
  wire [N*TAG_BITS-1:0] st_tag   = \dut.f_tag ;

  // ---------------------------------------------------------------------------------
  // What must hold while stalled (the offer) and what a stalled output keeps (the result);
  // the bookkeeping, environment and properties are rtl/formal/pipeline_props.svh's.
  // ---------------------------------------------------------------------------------
  wire [2*X_BITS+PLANE_BITS+1+3*COORD_BITS+LW+TAG_BITS-1:0] offer =
    {x_i, y_i, plane_i, coord_i, u_i, v_i, r_i, lod_i, tag_i};
  wire [8*ADDR_BITS+4*W+L+LW+4+4+1+1+2+TAG_BITS-1:0] result =
    {addr_o, alpha_f_o, beta_f_o, alpha_c_o, beta_c_o, gamma_o, lod_o, fine_o, coarse_o,
     contour_o, classify_o, layout_o, tag_o};

`include "pipeline_props.svh"

endmodule
