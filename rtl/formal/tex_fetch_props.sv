// tex_fetch_props: formal wrapper of tex_fetch (docs/ARCHITECTURE.md section 13.4; run by
// tools/formal.sh, k-induction). Yosys open front end only: immediate assert/assume in
// always blocks, $past; no SVA, no bind.
//
// The input side is the fragment FIFO's head (a transfer is a pop: head_ready_i && pop_o),
// the output side the ALU handshake (out_valid_o, out_ready_i).
// Environment (assumptions): what tex_cache guarantees (rtl/formal/tex_cache_props.sv
// proves it) and what the ALU may do:
//   E1  reset (rst_ni low) in the first cycle; afterwards reset may come at any cycle; no
//       head is ready while rst_ni is low (the cache is in reset too);
//   E2  a ready head stays ready, every field unchanged, until it is popped
//       (head_ready_i && !pop_o => the same head, ready, next cycle);
//   E3  heads carry the sequence numbers of the pops: a ready head has
//       head_tag_i = (pops since reset) mod 2^TAG_BITS;
//   E4  the bank outputs are registers read when rd_en_o is high: bank_data_i changes only
//       in the cycle after a cycle with rd_en_o; out_ready_i is free.
// Properties (assertions):
//   P1  reset: out_valid_o is 0 while rst_ni is low and in the cycle after;
//   P2  stall: out_valid_o && !out_ready_i => next cycle out_valid_o and every data output
//       (texels_o, the weights, gamma_o, tag_o) unchanged; during the stall no round goes
//       (rd_en_o = pop_o = 0);
//   P3  pop_o and rd_en_o only when head_ready_i (a head is read and removed only when it
//       is ready);
//   P4  order: a valid output carries the next tag expected out: every popped head gives
//       exactly one ALU transaction, in pop order (none dropped, duplicated, reordered);
//   P5  bound: popped heads not yet delivered <= 1 (the fetch register), and
//       out_valid_o == (one is in flight);
//   P6  bounded rounds: a head takes at most max(1, its active slots) rounds (each round
//       but the last serves at least one more slot), so at most 8 whatever the head;
//   P7  (internal, for the induction) between the rounds of a head (busy_q) the head is
//       ready, the served slots srv_q are a proper subset of its active slots and at least
//       as many as the rounds so far; busy_q exactly when a round of the head has gone.
// Covers: a head read in two rounds (a bank conflict) and delivered after a stall; the tags
// wrapping around.
module tex_fetch_props #(
  parameter TEXEL_BITS    = 1,
  parameter WEIGHT_BITS   = 1,
  parameter LOD_FRAC_BITS = 1,
  parameter SET_BITS      = 1,
  parameter WAYS          = 2,
  parameter TAG_BITS      = 2,
  parameter TILE_BITS     = 2
) (
  input wire                                   clk_i,
  input wire                                   rst_ni,
  input wire                                   head_ready_i,
  input wire [8*(SET_BITS+$clog2(WAYS)+1)-1:0] head_id_i,
  input wire [8*2*TILE_BITS-1:0]               head_off_i,
  input wire [7:0]                             head_active_i,
  input wire [WEIGHT_BITS-1:0]                 head_alpha_f_i,
  input wire [WEIGHT_BITS-1:0]                 head_beta_f_i,
  input wire [WEIGHT_BITS-1:0]                 head_alpha_c_i,
  input wire [WEIGHT_BITS-1:0]                 head_beta_c_i,
  input wire [LOD_FRAC_BITS-1:0]               head_gamma_i,
  input wire [TAG_BITS-1:0]                    head_tag_i,
  input wire                                   head_morton_i,
  input wire [32*TEXEL_BITS-1:0]               bank_data_i,
  input wire                                   out_ready_i
);
  localparam T   = TEXEL_BITS;
  localparam W   = WEIGHT_BITS;
  localparam L   = LOD_FRAC_BITS;
  localparam IDB = SET_BITS + $clog2(WAYS) + 1;
  localparam BAB = SET_BITS + $clog2(WAYS) + 2*TILE_BITS - 2;
  localparam RW  = 4;                          // round counter width (holds 8)

  wire                pop_o;
  wire                rd_en_o;
  wire [8*BAB-1:0]    rd_addr_o;
  wire                out_valid_o;
  wire [32*T-1:0]     texels_o;
  wire [W-1:0]        alpha_f_o;
  wire [W-1:0]        beta_f_o;
  wire [W-1:0]        alpha_c_o;
  wire [W-1:0]        beta_c_o;
  wire [L-1:0]        gamma_o;
  wire [TAG_BITS-1:0] tag_o;

  tex_fetch #(
    .TEXEL_BITS(TEXEL_BITS), .WEIGHT_BITS(WEIGHT_BITS), .LOD_FRAC_BITS(LOD_FRAC_BITS),
    .SET_BITS(SET_BITS), .WAYS(WAYS), .TAG_BITS(TAG_BITS), .TILE_BITS(TILE_BITS)
  ) dut (
    .clk_i(clk_i), .rst_ni(rst_ni),
    .head_ready_i(head_ready_i), .head_id_i(head_id_i), .head_off_i(head_off_i),
    .head_active_i(head_active_i), .head_alpha_f_i(head_alpha_f_i),
    .head_beta_f_i(head_beta_f_i), .head_alpha_c_i(head_alpha_c_i),
    .head_beta_c_i(head_beta_c_i), .head_gamma_i(head_gamma_i), .head_tag_i(head_tag_i),
    .head_morton_i(head_morton_i), .pop_o(pop_o),
    .rd_en_o(rd_en_o), .rd_addr_o(rd_addr_o), .bank_data_i(bank_data_i),
    .out_valid_o(out_valid_o), .out_ready_i(out_ready_i), .texels_o(texels_o),
    .alpha_f_o(alpha_f_o), .beta_f_o(beta_f_o), .alpha_c_o(alpha_c_o), .beta_c_o(beta_c_o),
    .gamma_o(gamma_o), .tag_o(tag_o)
  );

  // Internal registers (the `ifdef FORMAL` block of rtl/tex_fetch.v).
  (* hierconn, keep *) wire       \dut.f_busy ;
  (* hierconn, keep *) wire [7:0] \dut.f_srv ;
  wire       busy = \dut.f_busy ;
  wire [7:0] srv  = \dut.f_srv ;

  // ---------------------------------------------------------------------------------
  // Bookkeeping.
  // ---------------------------------------------------------------------------------
  reg f_init = 1'b1;               // the first cycle
  reg f_past = 1'b0;               // $past is meaningful
  always @(posedge clk_i) begin
    f_init <= 1'b0;
    f_past <= 1'b1;
  end

  wire take = head_ready_i && pop_o;
  wire give = out_valid_o && out_ready_i;
  reg  [TAG_BITS-1:0] f_pop_tag;   // the tag of the next head popped
  reg  [TAG_BITS-1:0] f_out_tag;   // the tag the next ALU transaction must carry
  reg  [1:0]          f_flight;    // popped, not yet given
  reg  [RW-1:0]       f_rounds;    // rounds of the current head so far
  always @(posedge clk_i or negedge rst_ni) begin
    if (!rst_ni) begin
      f_pop_tag <= {TAG_BITS{1'b0}};
      f_out_tag <= {TAG_BITS{1'b0}};
      f_flight  <= 2'd0;
      f_rounds  <= {RW{1'b0}};
    end else begin
      if (take) f_pop_tag <= f_pop_tag + 1'b1;
      if (give) f_out_tag <= f_out_tag + 1'b1;
      f_flight <= f_flight + {1'b0, take} - {1'b0, give};
      if (rd_en_o) f_rounds <= pop_o ? {RW{1'b0}} : f_rounds + 1'b1;
    end
  end

  // popcount of the head's active slots, at least 1
  reg [RW-1:0] n_active;
  reg [RW-1:0] n_srv;
  always @* begin : p_count
    integer i;
    n_active = {RW{1'b0}};
    n_srv    = {RW{1'b0}};
    for (i = 0; i < 8; i = i + 1) begin
      n_active = n_active + {{(RW-1){1'b0}}, head_active_i[i]};
      n_srv    = n_srv + {{(RW-1){1'b0}}, srv[i]};
    end
  end
  wire [RW-1:0] max_rounds = (n_active == {RW{1'b0}}) ? {{(RW-1){1'b0}}, 1'b1} : n_active;

  // ---------------------------------------------------------------------------------
  // Environment.
  // ---------------------------------------------------------------------------------
  wire [8*IDB+8*2*TILE_BITS+8+4*W+L+TAG_BITS+1-1:0] head =
    {head_id_i, head_off_i, head_active_i, head_alpha_f_i, head_beta_f_i, head_alpha_c_i,
     head_beta_c_i, head_gamma_i, head_tag_i, head_morton_i};

  always @* begin
    if (f_init) assume(!rst_ni);                                   // E1
    if (!rst_ni) assume(!head_ready_i);                            // E1
    if (head_ready_i) assume(head_tag_i == f_pop_tag);             // E3
  end
  always @(posedge clk_i) begin
    if (f_past && $past(rst_ni) && rst_ni) begin
      if ($past(head_ready_i && !pop_o))
        assume(head_ready_i && head == $past(head));               // E2
      if (!$past(rd_en_o))
        assume(bank_data_i == $past(bank_data_i));                 // E4
    end
  end

  // ---------------------------------------------------------------------------------
  // Properties.
  // ---------------------------------------------------------------------------------
  wire [32*T+4*W+L+TAG_BITS-1:0] result =
    {texels_o, alpha_f_o, beta_f_o, alpha_c_o, beta_c_o, gamma_o, tag_o};

  always @* begin
    if (!rst_ni) assert(!out_valid_o);                             // P1
    if (rst_ni) begin
      if (pop_o) assert(head_ready_i);                             // P3
      if (rd_en_o) assert(head_ready_i);                           // P3
      if (out_valid_o && !out_ready_i) assert(!rd_en_o && !pop_o); // P2
      if (out_valid_o) assert(tag_o == f_out_tag);                 // P4
      assert(f_flight <= 2'd1);                                    // P5
      assert(out_valid_o == (f_flight == 2'd1));                   // P5
      assert(f_pop_tag == f_out_tag + {{(TAG_BITS-1){1'b0}}, f_flight[0]});
      if (rd_en_o) assert(f_rounds < max_rounds);                  // P6
      assert(busy == (f_rounds != {RW{1'b0}}));                    // P7
      if (busy) begin
        assert(head_ready_i);                                      // P7
        assert((srv & ~head_active_i) == 8'd0 && srv != head_active_i);
        assert(n_srv >= f_rounds);
      end
    end
  end

  always @(posedge clk_i) begin
    if (f_past && rst_ni && !$past(rst_ni))
      assert(!out_valid_o);                                        // P1
    if (f_past && rst_ni && $past(rst_ni) && $past(out_valid_o && !out_ready_i)) begin
      assert(out_valid_o);                                         // P2
      assert(result == $past(result));
    end
  end

  always @(posedge clk_i) begin
    if (f_past && rst_ni && $past(rst_ni)) begin
      cover($past(out_valid_o && !out_ready_i) && give && $past(f_rounds == 1, 2));
      cover(give && f_out_tag == {TAG_BITS{1'b1}});
    end
  end

endmodule
