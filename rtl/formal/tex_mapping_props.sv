// tex_mapping_props: formal wrapper of tex_mapping (handshake of docs/ARCHITECTURE.md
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
//       (u_o, v_o, w_o, tag_o) unchanged;
//   P3  order: a valid output carries the next tag expected out (no transaction dropped,
//       duplicated or reordered: tags leave in the order they came in);
//   P4  bound: transactions in flight (taken, not yet delivered) <= N = 2 ITERS + 3, and
//       the unit refuses input only when it holds N and the output is stalled
//       (in_ready_o == !(in flight == N && !out_ready_i));
//   P5  (internal, for the induction) the counters agree (tag in = tag out + in flight), the
//       stage valid bits hold exactly the transactions in flight, and the j-th valid stage
//       from the output holds tag (next expected out) + j.
// Covers (reachability, so that the assumptions are not vacuous): a transfer out of a full
// pipeline right after a stall; the tags wrapping around (2^TAG_BITS transfers out).
// tools/formal.sh cuts the datapath as for tex_addr_gen: every cell outside the input cone
// of the stage valid and tag registers becomes a free input. ITERS = 2 keeps the pipeline
// at 7 stages (the proof is the same for every N: the stages are alike); F = OUT_FRAC +
// GUARD_BITS = 27 and GAIN_BITS = 24 are the ROM's.
module tex_mapping_props #(
  parameter IN_BITS    = 8,
  parameter IN_FRAC    = 4,
  parameter ITERS      = 2,
  parameter GUARD_BITS = 3,
  parameter OUT_FRAC   = 24,
  parameter GAIN_BITS  = 24,
  parameter TAG_BITS   = 3
) (
  input wire                  clk_i,
  input wire                  rst_ni,
  input wire                  in_valid_i,
  input wire [IN_BITS-1:0]    x_i,
  input wire [IN_BITS-1:0]    y_i,
  input wire [IN_BITS-1:0]    z_i,
  input wire [1:0]            mode_i,
  input wire [TAG_BITS-1:0]   tag_i,
  input wire                  out_ready_i
);
  localparam N  = 2*ITERS + 3;                // pipeline depth
  localparam OB = IN_BITS - IN_FRAC + 2 + OUT_FRAC;
  localparam CW = 4;                          // in-flight counter width (holds N + 1)

  wire                in_ready_o;
  wire                out_valid_o;
  wire [OB-1:0]       u_o;
  wire [OB-1:0]       v_o;
  wire [OB-1:0]       w_o;
  wire [TAG_BITS-1:0] tag_o;

  tex_mapping #(
    .IN_BITS(IN_BITS), .IN_FRAC(IN_FRAC), .ITERS(ITERS), .GUARD_BITS(GUARD_BITS),
    .OUT_FRAC(OUT_FRAC), .GAIN_BITS(GAIN_BITS), .TAG_BITS(TAG_BITS)
  ) dut (
    .clk_i(clk_i), .rst_ni(rst_ni),
    .in_valid_i(in_valid_i), .in_ready_o(in_ready_o),
    .x_i(x_i), .y_i(y_i), .z_i(z_i), .mode_i(mode_i), .tag_i(tag_i),
    .out_valid_o(out_valid_o), .out_ready_i(out_ready_i),
    .u_o(u_o), .v_o(v_o), .w_o(w_o), .tag_o(tag_o)
  );

  // Internal registers (the `ifdef FORMAL` block of rtl/tex_mapping.v).
  (* hierconn, keep *) wire [N-1:0]          \dut.f_valid ;
  (* hierconn, keep *) wire [N*TAG_BITS-1:0] \dut.f_tag ;
  wire [N-1:0]          st_valid = \dut.f_valid ;
  wire [N*TAG_BITS-1:0] st_tag   = \dut.f_tag ;

  // ---------------------------------------------------------------------------------
  // What must hold while stalled (the offer) and what a stalled output keeps (the result);
  // the bookkeeping, environment and properties are rtl/formal/pipeline_props.svh's.
  // ---------------------------------------------------------------------------------
  wire [3*IN_BITS+2+TAG_BITS-1:0] offer  = {x_i, y_i, z_i, mode_i, tag_i};
  wire [3*OB+TAG_BITS-1:0]        result = {u_o, v_o, w_o, tag_o};

`include "pipeline_props.svh"

endmodule
