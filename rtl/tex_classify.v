// tex_classify: post-classification table after the ALU (docs/ARCHITECTURE.md,
// section 15.9).
//
// A scalar volume is filtered as one channel; on a fragment whose plane sets classify
// (word 13 bit 29, carried in the tag) the filtered value, the R channel, indexes a table
// of 2^T RGBT entries (T = TEXEL_BITS):
//   rgbt_o = (in_valid_i && classify_i) ? table[rgbt_i[T-1:0]] : rgbt_i
// Every other fragment passes unchanged.
//
// Combinational: no register stage, so every cycle count of the pipeline is unchanged.
//   out_valid_o = in_valid_i, in_ready_o = out_ready_i, tag_o = tag_i.
//
// The table: 2^T words of 4T bits, without reset (an entry never written is undefined:
// whoever sets classify on a plane writes all 2^T entries first), written at the rising
// edge when cls_valid_i: table[cls_index_i] <= cls_data_i. The read is asynchronous, so a
// fragment in the cycle of a write reads the entry as it was before the edge. The unit
// has no other state, hence no reset port.
//
// Parameters: TEXEL_BITS (section 1), TAG_BITS (the tag carried beside the fragment).
// Constraints: TEXEL_BITS >= 1, TAG_BITS >= 1 (checked at elaboration below).
// Each unit is its own top level (co-simulated and synthesised alone); linting every
// rtl/*.v in one run sees several tops, which is by design here.
/* verilator lint_off MULTITOP */
module tex_classify #(
  parameter TEXEL_BITS = 8,
  parameter TAG_BITS   = 17
) (
  input  wire                    clk_i,
  input  wire                    cls_valid_i,
  input  wire [TEXEL_BITS-1:0]   cls_index_i,
  input  wire [4*TEXEL_BITS-1:0] cls_data_i,
  input  wire                    in_valid_i,
  output wire                    in_ready_o,
  input  wire [4*TEXEL_BITS-1:0] rgbt_i,
  input  wire                    classify_i,
  input  wire [TAG_BITS-1:0]     tag_i,
  output wire                    out_valid_o,
  input  wire                    out_ready_i,
  output wire [4*TEXEL_BITS-1:0] rgbt_o,
  output wire [TAG_BITS-1:0]     tag_o
);

  localparam T = TEXEL_BITS;
  localparam N = 1 << T;          // table entries

  // Elaboration-time parameter check: an illegal combination instantiates a module that
  // does not exist, which every tool reports as an error naming the problem.
  generate
    if (T < 1 || TAG_BITS < 1) begin : g_param_error
      tex_classify_illegal_parameters_need_1_le_T_TAG u_param_error ();
    end
  endgenerate

  // ---------------------------------------------------------------------------------
  // The table: one write port (cls_*), one asynchronous read port, no reset.
  // ---------------------------------------------------------------------------------
  reg [4*T-1:0] table_q [0:N-1];

  always @(posedge clk_i) begin
    if (cls_valid_i) table_q[cls_index_i] <= cls_data_i;
  end

  // ---------------------------------------------------------------------------------
  // Datapath (combinational) and handshake.
  // ---------------------------------------------------------------------------------
  wire [4*T-1:0] entry;           // the entry the R channel indexes

  assign entry       = table_q[rgbt_i[T-1:0]];
  assign rgbt_o      = (in_valid_i && classify_i) ? entry : rgbt_i;
  assign tag_o       = tag_i;
  assign out_valid_o = in_valid_i;
  assign in_ready_o  = out_ready_i;

endmodule
