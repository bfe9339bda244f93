// tex_fetch: four-texel fetch of the texture unit, both levels in one clock
// (docs/ARCHITECTURE.md, section 13.4).
//
// The FIFO head is read in rounds; a round goes when the head is ready (every leader's
// line filled, from tex_cache) and the fetch register is free (empty or the ALU accepts):
//   free = !fetch_valid_q || out_ready_i,   go = head_ready_i && free,   rd_en_o = go.
// A round's pending slots are the head's active slots not served by an earlier round of
// the same head (srv_q while busy_q, none otherwise). Each of the eight banks (half h,
// bank b; index h*4 + b) reads, into its output register in tex_cache, entry
// {set, way, o[2T-1:2]} of the first pending slot k with half_k = h and b(o_k) = b, entry 0
// if there is none; the bank function is b(o) = {o[1]^o[T], o[0]} (T = TILE_BITS: o[T]
// is the parity of the texel's row in a tiled line) for a tiled or linear plane,
// {o[1], o[0]} for a Morton one (head_morton_i). A pending slot is served by the
// round when its bank reads its entry. The round is the head's last (done) when it serves
// every pending slot: the tiled and Morton layouts never need a second round; a linear
// footprint whose rows share a bank needs two (bank conflicts).
// At a round's edge: hold_q[k] <= the bank output of slot k for every slot served by the
// previous round (fresh_q, while busy_q), srv_q <= pending-served | srv_q, and
//   done:     pop_o (the head leaves the FIFO), busy_q <= 0, the fetch register loads
//             fetch_valid_q = 1, per slot the half, the bank, the active bit and
//             fresh_q[k] = served by this round; the weights and the tag;
//   not done: busy_q <= 1, the fetch register loads zeros (fetch_valid_q = 0).
// When free without a round the fetch register loads zeros; it holds when not free.
// The ALU transaction: texel k = !active_q[k] ? 0 : fresh_q[k] ? bank_data_i of
// (half_q[k], bank_q[k]) : hold_q[k], at texels_o[k*4T +: 4T] (slot k = 4*lvl + q, the
// order tex_trilinear's texels_i takes), the weights and the tag from the fetch register,
// out_valid_o = fetch_valid_q.
//
// Head fields, slot k at [k*width +: width]: head_id_i = {half, set, way}
// (SET_BITS + log2(WAYS) + 1 bits), head_off_i = addr[2T-1:0]. TAG_BITS is the width of the
// tag carried unchanged (the ALU tag {contour, lod, id} in tex_pipe).
//
// Reset clears the fetch register and the round state.
//
// Parameter constraints (checked at elaboration below): WAYS a power of two >= 2,
// SET_BITS >= 1, TEXEL_BITS, WEIGHT_BITS, LOD_FRAC_BITS, TAG_BITS >= 1, 2 <= TILE_BITS <= 4.
module tex_fetch #(
  parameter TEXEL_BITS    = 8,
  parameter WEIGHT_BITS   = 9,
  parameter LOD_FRAC_BITS = 10,
  parameter SET_BITS      = 3,
  parameter WAYS          = 4,
  parameter TAG_BITS      = 30,
  parameter TILE_BITS     = 3
) (
  input  wire                                   clk_i,
  input  wire                                   rst_ni,
  // FIFO head (tex_cache).
  input  wire                                   head_ready_i,
  input  wire [8*(SET_BITS+$clog2(WAYS)+1)-1:0] head_id_i,
  input  wire [8*2*TILE_BITS-1:0]               head_off_i,
  input  wire [7:0]                             head_active_i,
  input  wire [WEIGHT_BITS-1:0]                 head_alpha_f_i,
  input  wire [WEIGHT_BITS-1:0]                 head_beta_f_i,
  input  wire [WEIGHT_BITS-1:0]                 head_alpha_c_i,
  input  wire [WEIGHT_BITS-1:0]                 head_beta_c_i,
  input  wire [LOD_FRAC_BITS-1:0]               head_gamma_i,
  input  wire [TAG_BITS-1:0]                    head_tag_i,
  input  wire                                   head_morton_i,
  output wire                                   pop_o,
  // Bank read port (tex_cache), bank (h, b) at index h*4 + b.
  output wire                                   rd_en_o,
  output wire [8*(SET_BITS+$clog2(WAYS)+2*TILE_BITS-2)-1:0] rd_addr_o,
  input  wire [32*TEXEL_BITS-1:0]               bank_data_i,
  // ALU transaction (tex_trilinear).
  output wire                                   out_valid_o,
  input  wire                                   out_ready_i,
  output wire [32*TEXEL_BITS-1:0]               texels_o,
  output wire [WEIGHT_BITS-1:0]                 alpha_f_o,
  output wire [WEIGHT_BITS-1:0]                 beta_f_o,
  output wire [WEIGHT_BITS-1:0]                 alpha_c_o,
  output wire [WEIGHT_BITS-1:0]                 beta_c_o,
  output wire [LOD_FRAC_BITS-1:0]               gamma_o,
  output wire [TAG_BITS-1:0]                    tag_o
);

  localparam T   = TEXEL_BITS;
  localparam W   = WEIGHT_BITS;
  localparam L   = LOD_FRAC_BITS;
  localparam SB  = SET_BITS;
  localparam WB  = $clog2(WAYS);
  localparam IDB = SB + WB + 1;          // {half, set, way}
  localparam TB  = TILE_BITS;            // lines of 2^TB x 2^TB texels
  localparam OB  = 2 * TB;               // offset bits of a texel in its line
  localparam BAB = SB + WB + OB - 2;     // bank address {set, way, o[OB-1:2]}

  // Elaboration-time parameter check: an illegal combination instantiates a module that
  // does not exist, which every tool reports as an error naming the problem.
  generate
    if (WAYS < 2 || (WAYS & (WAYS - 1)) != 0 || SB < 1 || T < 1 || W < 1 || L < 1 ||
        TAG_BITS < 1 || TB < 2 || TB > 4)
    begin : g_param_error
      tex_fetch_illegal_parameters_see_header_constraints u_param_error ();
    end
  endgenerate

  // ---------------------------------------------------------------------------------
  // Handshake: the fetch register is one stage between the FIFO head and the ALU.
  // ---------------------------------------------------------------------------------
  reg            fetch_valid_q;
  reg            busy_q;       // a head with bank conflicts is between its rounds
  reg  [7:0]     srv_q;        // its slots served by the rounds so far
  wire           free;
  wire           go;
  wire           done;
  wire [7:0]     pending;
  wire [7:0]     served;       // pending slots this round's reads serve

  assign free    = !fetch_valid_q || out_ready_i;
  assign go      = head_ready_i && free;
  assign pending = head_active_i & ~(busy_q ? srv_q : 8'd0);
  assign done    = (pending & ~served) == 8'd0;
  assign pop_o   = go && done;
  assign rd_en_o = go;

  // Per-slot decode of the head: half, bank b(o), bank address {set, way, o[2T-1:2]}.
  wire [7:0]      head_half;
  wire [8*2-1:0]  head_bank;
  wire [8*BAB-1:0] head_baddr;

  genvar k, bi;
  generate
    for (k = 0; k < 8; k = k + 1) begin : g_slot
      wire [IDB-1:0] id;
      wire [OB-1:0]  o;
      assign id = head_id_i[k*IDB +: IDB];
      assign o  = head_off_i[k*OB +: OB];
      assign head_half[k]            = id[IDB-1];
      assign head_bank[k*2 +: 2]     = {o[1] ^ (o[TB] && !head_morton_i), o[0]};
      assign head_baddr[k*BAB +: BAB] = {id[IDB-2:0], o[OB-1:2]};
    end
  endgenerate

  // Bank (h, b) reads the entry of the first pending slot with that half and bank.
  wire [8*BAB-1:0] raddr;
  generate
    for (bi = 0; bi < 8; bi = bi + 1) begin : g_bank
      localparam [2:0] HB = bi;       // {h, b}
      reg [BAB-1:0] addr;
      always @* begin : p_addr
        integer i;
        addr = {BAB{1'b0}};
        for (i = 7; i >= 0; i = i - 1)
          if (pending[i] && {head_half[i], head_bank[i*2 +: 2]} == HB)
            addr = head_baddr[i*BAB +: BAB];
      end
      assign raddr[bi*BAB +: BAB] = addr;
    end
    for (k = 0; k < 8; k = k + 1) begin : g_served
      wire [2:0] hb;
      assign hb = {head_half[k], head_bank[k*2 +: 2]};
      assign served[k] = pending[k] && (raddr[hb*BAB +: BAB] == head_baddr[k*BAB +: BAB]);
    end
  endgenerate
  assign rd_addr_o = raddr;

  // ---------------------------------------------------------------------------------
  // Fetch register: the head's values after its last round, zero otherwise when free;
  // hold_q keeps the texels of the earlier rounds.
  // ---------------------------------------------------------------------------------
  reg  [7:0]          half_q;
  reg  [8*2-1:0]      bank_q;
  reg  [7:0]          active_q;
  reg  [7:0]          fresh_q;      // slot k's texel is in the bank output registers
  reg  [32*T-1:0]     hold_q;       // slot k's texel from an earlier round
  reg  [W-1:0]        alpha_f_q;
  reg  [W-1:0]        beta_f_q;
  reg  [W-1:0]        alpha_c_q;
  reg  [W-1:0]        beta_c_q;
  reg  [L-1:0]        gamma_q;
  reg  [TAG_BITS-1:0] tag_q;
  wire                last;         // the head's last round goes this cycle

  assign last = go && done;

  always @(posedge clk_i or negedge rst_ni) begin
    if (!rst_ni) begin
      fetch_valid_q <= 1'b0;
      busy_q        <= 1'b0;
      srv_q         <= 8'd0;
      half_q        <= 8'd0;
      bank_q        <= 16'd0;
      active_q      <= 8'd0;
      fresh_q       <= 8'd0;
      alpha_f_q     <= {W{1'b0}};
      beta_f_q      <= {W{1'b0}};
      alpha_c_q     <= {W{1'b0}};
      beta_c_q      <= {W{1'b0}};
      gamma_q       <= {L{1'b0}};
      tag_q         <= {TAG_BITS{1'b0}};
    end else if (free) begin
      fetch_valid_q <= last;
      busy_q        <= go && !done;
      srv_q         <= go ? ((busy_q ? srv_q : 8'd0) | served) : srv_q;
      half_q        <= go ? head_half      : 8'd0;
      bank_q        <= go ? head_bank      : 16'd0;
      active_q      <= last ? head_active_i  : 8'd0;
      fresh_q       <= go ? served         : 8'd0;
      alpha_f_q     <= last ? head_alpha_f_i : {W{1'b0}};
      beta_f_q      <= last ? head_beta_f_i  : {W{1'b0}};
      alpha_c_q     <= last ? head_alpha_c_i : {W{1'b0}};
      beta_c_q      <= last ? head_beta_c_i  : {W{1'b0}};
      gamma_q       <= last ? head_gamma_i   : {L{1'b0}};
      tag_q         <= last ? head_tag_i     : {TAG_BITS{1'b0}};
    end
  end

  // The bank output of each slot (half_q, bank_q); hold_q captures it for the slots the
  // previous round served when the next round of the same head goes.
  wire [32*T-1:0] slot_bank;
  generate
    for (k = 0; k < 8; k = k + 1) begin : g_texel
      wire [2:0] sel;
      assign sel = {half_q[k], bank_q[k*2 +: 2]};
      assign slot_bank[k*4*T +: 4*T] = bank_data_i[sel*4*T +: 4*T];
      always @(posedge clk_i or negedge rst_ni) begin
        if (!rst_ni)                         hold_q[k*4*T +: 4*T] <= {4*T{1'b0}};
        else if (go && busy_q && fresh_q[k]) hold_q[k*4*T +: 4*T] <= slot_bank[k*4*T +: 4*T];
      end
      assign texels_o[k*4*T +: 4*T] = !active_q[k] ? {4*T{1'b0}}
                                    : fresh_q[k]   ? slot_bank[k*4*T +: 4*T] : hold_q[k*4*T +: 4*T];
    end
  endgenerate

  assign out_valid_o = fetch_valid_q;
  assign alpha_f_o   = alpha_f_q;
  assign beta_f_o    = beta_f_q;
  assign alpha_c_o   = alpha_c_q;
  assign beta_c_o    = beta_c_q;
  assign gamma_o     = gamma_q;
  assign tag_o       = tag_q;

`ifdef FORMAL
  // Formal-only view of the round state, no logic: rtl/formal/tex_fetch_props.sv reads
  // these as dut.f_busy, dut.f_srv (Yosys `hierconn` wires, joined when the design is
  // flattened; see tools/formal.sh).
  (* hierconn, keep *) wire       f_busy = busy_q;
  (* hierconn, keep *) wire [7:0] f_srv  = srv_q;
`endif

endmodule
