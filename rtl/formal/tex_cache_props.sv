// tex_cache_props: formal wrapper of tex_cache (docs/ARCHITECTURE.md sections 13.1 - 13.3;
// run by tools/formal.sh, k-induction). Yosys open front end only: immediate
// assert/assume in always blocks, $past; no SVA, no bind.
//
// Interfaces: fragments in (in_valid_i / in_ready_o, the address generator's handshake),
// the FIFO head out (head_valid_o, head_ready_o, a transfer is a pop: pop_i), the memory
// port (requests mem_req_valid_o / mem_req_ready_i, beats mem_rsp_valid_i /
// mem_rsp_ready_o). The bank read port and bank_data_o are left open: no property reads
// texel data, so Yosys removes the banks.
//
// Environment (assumptions):
//   E1  reset (rst_ni low) in the first cycle; afterwards reset may come at any cycle (the
//       memory model below restarts with it);
//   E2  an offered fragment is held, valid and every field, until it is taken;
//   E3  fragment ids are the sequence numbers of the transfers in: id_i = (fragments taken
//       since reset) mod 2^TAG_BITS;
//   E4  pop_i only when head_ready_o (tex_fetch, proven in tex_fetch_props.sv P3);
//   E5  the memory: mem_req_ready_i is free; it answers only requests it has accepted and
//       not yet completed (the wrapper's set f_pend), a line as 2^(2*TILE_BITS-2) beats with
//       mem_rsp_last_i on the last, lines never interleaved (once a line has started, every
//       beat up to its last carries its id), in any order (more general than the request
//       order of section 13.2); a presented beat is held until it is taken; no TC1 beats
//       (TILE_BITS = 2 has no TC1 decoder).
// Properties (assertions):
//   P1  reset: head_valid_o, head_ready_o and mem_req_valid_o are 0 while rst_ni is low and
//       in the cycle after, in_ready_o and mem_rsp_ready_o are 1 in the cycle after;
//   P2  head: a valid head stays, every field unchanged, until pop_i
//       (head_valid_o && !pop_i => next cycle the same head); a ready head stays ready;
//   P3  request: mem_req_valid_o && !mem_req_ready_i => next cycle mem_req_valid_o, the same
//       mem_req_line_o and the same {half, set} in mem_req_id_o. The way may change (a pop
//       can free an older way that the policy then prefers): the RTL does not hold the whole
//       id, and section 13.2 does not promise it; the line is what the memory fetches, and
//       the id the request transfers with is the one the cache allocates (P5);
//   P4  order: the head carries the next fragment id expected out (fragments leave the FIFO
//       in the order they came in: none dropped, duplicated or reordered); fragments in
//       flight (taken, not yet popped) <= FIFO_DEPTH + 1 (the FIFO and the tag stage);
//   P5  replacement: at an allocation the victim entry has refs = 0, no queued fragment
//       (FIFO entry or resolved tag-stage slot) refers to it, no slot hits it in that cycle,
//       and no fill is outstanding for it: the cache never replaces a line a queued
//       fragment still needs, and never requests a line twice;
//   P6  (internal, for the induction) FIFO pointers and count agree; the tag stage and
//       the FIFO hold consecutive ids; refs of every entry = the number of leaders of
//       queued fragments that refer to it (FIFO entries and resolved tag-stage slots);
//       every entry so referred to is valid, and a resolved tag-stage slot's entry holds
//       its line's tag; a FIFO entry's leaders refer to distinct entries; no set holds a
//       tag twice; an entry is pending (tag_valid, not filled) exactly when the memory owes
//       its fill, and then its refs are not 0; the beat counter is the memory's.
// Covers (reachability, so that the assumptions are not vacuous), in a guided environment
// (guide_i: a constant input; when set, no reset after the first cycle, a fragment is
// offered in every cycle, every field 0 but its id (so all its texels are in line 0), the
// memory accepts every request and presents a beat whenever it owes one, and
// pop_i = head_ready_o; guide_i only adds assumptions, so every proof above covers both
// values): a memory beat taken; the FIFO full with a fragment waiting in the tag stage;
// with FORMAL_DEEP_COVER defined (tools/formal.sh --deep) also a head popped after waiting
// for its fill, 8 cycles deep, which z3 needs about a minute and a half for. (Unguided,
// z3 needs minutes per cycle beyond 6.)
module tex_cache_props #(
  parameter ADDR_BITS     = 7,
  parameter WEIGHT_BITS   = 1,
  parameter LOD_INT_BITS  = 1,
  parameter LOD_FRAC_BITS = 1,
  parameter TAG_BITS      = 2,
  parameter SET_BITS      = 1,
  parameter WAYS          = 2,
  parameter POLICY        = 0,
  parameter FIFO_DEPTH    = 2,
  parameter TILE_BITS     = 2
) (
  input wire                                    clk_i,
  input wire                                    rst_ni,
  input wire                                    in_valid_i,
  input wire [8*ADDR_BITS-1:0]                  addr_i,
  input wire [WEIGHT_BITS-1:0]                  alpha_f_i,
  input wire [WEIGHT_BITS-1:0]                  beta_f_i,
  input wire [WEIGHT_BITS-1:0]                  alpha_c_i,
  input wire [WEIGHT_BITS-1:0]                  beta_c_i,
  input wire [LOD_FRAC_BITS-1:0]                gamma_i,
  input wire [LOD_INT_BITS+LOD_FRAC_BITS-1:0]   lod_i,
  input wire [3:0]                              fine_i,
  input wire [3:0]                              coarse_i,
  input wire                                    contour_i,
  input wire [1:0]                              layout_i,
  input wire [TAG_BITS-1:0]                     id_i,
  input wire                                    mem_req_ready_i,
  input wire                                    mem_rsp_valid_i,
  input wire [SET_BITS+$clog2(WAYS):0]          mem_rsp_id_i,
  input wire                                    mem_rsp_last_i,
  input wire                                    mem_rsp_tc1_i,
  input wire [127:0]                            mem_rsp_data_i,
  input wire                                    pop_i,
  input wire                                    guide_i
);
  localparam SB   = SET_BITS;
  localparam WB   = $clog2(WAYS);
  localparam HSB  = 1 + SB;
  localparam NE   = (2 << SB) * WAYS;           // entries
  localparam IDB  = HSB + WB;
  localparam OB   = 2 * TILE_BITS;
  localparam BTB  = OB - 2;
  localparam LB   = ADDR_BITS - OB;
  localparam TGW  = LB - SB;
  localparam RB   = $clog2(FIFO_DEPTH + 2);
  localparam CB   = $clog2(FIFO_DEPTH + 1);
  localparam PB   = $clog2(FIFO_DEPTH);
  localparam LW   = LOD_INT_BITS + LOD_FRAC_BITS;
  localparam ATB  = 1 + LW + TAG_BITS;
  localparam W    = WEIGHT_BITS;
  localparam L    = LOD_FRAC_BITS;
  localparam FW   = 4;                          // in-flight / reference count width
  localparam [BTB-1:0] LAST_BEAT = {BTB{1'b1}};

  wire                      in_ready_o;
  wire                      mem_req_valid_o;
  wire [LB-1:0]             mem_req_line_o;
  wire [IDB-1:0]            mem_req_id_o;
  wire                      mem_rsp_ready_o;
  wire                      head_valid_o;
  wire                      head_ready_o;
  wire [8*IDB-1:0]          head_id_o;
  wire [8*OB-1:0]           head_off_o;
  wire [7:0]                head_active_o;
  wire [W-1:0]              head_alpha_f_o;
  wire [W-1:0]              head_beta_f_o;
  wire [W-1:0]              head_alpha_c_o;
  wire [W-1:0]              head_beta_c_o;
  wire [L-1:0]              head_gamma_o;
  wire [ATB-1:0]            head_tag_o;
  wire                      head_morton_o;
  wire [255:0]              bank_data_o;

  tex_cache #(
    .ADDR_BITS(ADDR_BITS), .WEIGHT_BITS(WEIGHT_BITS), .LOD_INT_BITS(LOD_INT_BITS),
    .LOD_FRAC_BITS(LOD_FRAC_BITS), .TAG_BITS(TAG_BITS), .TEXEL_BITS(8), .SET_BITS(SET_BITS),
    .WAYS(WAYS), .POLICY(POLICY), .FIFO_DEPTH(FIFO_DEPTH), .TILE_BITS(TILE_BITS)
  ) dut (
    .clk_i(clk_i), .rst_ni(rst_ni),
    .in_valid_i(in_valid_i), .in_ready_o(in_ready_o), .addr_i(addr_i),
    .alpha_f_i(alpha_f_i), .beta_f_i(beta_f_i), .alpha_c_i(alpha_c_i), .beta_c_i(beta_c_i),
    .gamma_i(gamma_i), .lod_i(lod_i), .fine_i(fine_i), .coarse_i(coarse_i),
    .contour_i(contour_i), .layout_i(layout_i), .id_i(id_i),
    .mem_req_valid_o(mem_req_valid_o), .mem_req_ready_i(mem_req_ready_i),
    .mem_req_line_o(mem_req_line_o), .mem_req_id_o(mem_req_id_o),
    .mem_rsp_valid_i(mem_rsp_valid_i), .mem_rsp_id_i(mem_rsp_id_i),
    .mem_rsp_last_i(mem_rsp_last_i), .mem_rsp_tc1_i(mem_rsp_tc1_i),
    .mem_rsp_data_i(mem_rsp_data_i), .mem_rsp_ready_o(mem_rsp_ready_o),
    .head_valid_o(head_valid_o), .head_ready_o(head_ready_o), .head_id_o(head_id_o),
    .head_off_o(head_off_o), .head_active_o(head_active_o),
    .head_alpha_f_o(head_alpha_f_o), .head_beta_f_o(head_beta_f_o),
    .head_alpha_c_o(head_alpha_c_o), .head_beta_c_o(head_beta_c_o),
    .head_gamma_o(head_gamma_o), .head_tag_o(head_tag_o), .head_morton_o(head_morton_o),
    .pop_i(pop_i),
    .rd_en_i(1'b0), .rd_addr_i({8*(SB+WB+BTB){1'b0}}), .bank_data_o(bank_data_o)
  );

  // Internal registers and decodes (the `ifdef FORMAL` block of rtl/tex_cache.v).
  (* hierconn, keep *) wire [NE*TGW-1:0]              \dut.f_tag ;
  (* hierconn, keep *) wire [NE-1:0]                  \dut.f_tag_valid ;
  (* hierconn, keep *) wire [NE-1:0]                  \dut.f_filled ;
  (* hierconn, keep *) wire [NE*RB-1:0]               \dut.f_refs ;
  (* hierconn, keep *) wire                           \dut.f_valid ;
  (* hierconn, keep *) wire [TAG_BITS-1:0]            \dut.f_id ;
  (* hierconn, keep *) wire [7:0]                     \dut.f_res ;
  (* hierconn, keep *) wire [8*WB-1:0]                \dut.f_way ;
  (* hierconn, keep *) wire [7:0]                     \dut.f_leader ;
  (* hierconn, keep *) wire [7:0]                     \dut.f_hit ;
  (* hierconn, keep *) wire [8*WB-1:0]                \dut.f_hw ;
  (* hierconn, keep *) wire [8*HSB-1:0]               \dut.f_hs ;
  (* hierconn, keep *) wire [8*TGW-1:0]               \dut.f_ctag ;
  (* hierconn, keep *) wire [CB-1:0]                  \dut.f_count ;
  (* hierconn, keep *) wire [PB-1:0]                  \dut.f_wr_ptr ;
  (* hierconn, keep *) wire [PB-1:0]                  \dut.f_rd_ptr ;
  (* hierconn, keep *) wire [BTB-1:0]                 \dut.f_beat ;
  (* hierconn, keep *) wire                           \dut.f_dec_busy ;
  (* hierconn, keep *) wire [FIFO_DEPTH*8*IDB-1:0]    \dut.f_fifo_id ;
  (* hierconn, keep *) wire [FIFO_DEPTH*8-1:0]        \dut.f_fifo_ldr ;
  (* hierconn, keep *) wire [FIFO_DEPTH*TAG_BITS-1:0] \dut.f_fifo_tid ;
  wire [NE*TGW-1:0]              c_tag      = \dut.f_tag ;
  wire [NE-1:0]                  c_tv       = \dut.f_tag_valid ;
  wire [NE-1:0]                  c_filled   = \dut.f_filled ;
  wire [NE*RB-1:0]               c_refs     = \dut.f_refs ;
  wire                           ts_valid   = \dut.f_valid ;
  wire [TAG_BITS-1:0]            ts_id      = \dut.f_id ;
  wire [7:0]                     ts_res     = \dut.f_res ;
  wire [8*WB-1:0]                ts_way     = \dut.f_way ;
  wire [7:0]                     ts_leader  = \dut.f_leader ;
  wire [7:0]                     ts_hit     = \dut.f_hit ;
  wire [8*WB-1:0]                ts_hw      = \dut.f_hw ;
  wire [8*HSB-1:0]               ts_hs      = \dut.f_hs ;
  wire [8*TGW-1:0]               ts_ctag    = \dut.f_ctag ;
  wire [CB-1:0]                  q_count    = \dut.f_count ;
  wire [PB-1:0]                  q_wr       = \dut.f_wr_ptr ;
  wire [PB-1:0]                  q_rd       = \dut.f_rd_ptr ;
  wire [BTB-1:0]                 c_beat     = \dut.f_beat ;
  wire                           c_dec_busy = \dut.f_dec_busy ;
  wire [FIFO_DEPTH*8*IDB-1:0]    q_id       = \dut.f_fifo_id ;
  wire [FIFO_DEPTH*8-1:0]        q_ldr      = \dut.f_fifo_ldr ;
  wire [FIFO_DEPTH*TAG_BITS-1:0] q_tid      = \dut.f_fifo_tid ;

  // ---------------------------------------------------------------------------------
  // Bookkeeping: first cycle, fragments in and out, the memory's outstanding requests.
  // ---------------------------------------------------------------------------------
  reg f_init = 1'b1;               // the first cycle
  reg f_past = 1'b0;               // $past is meaningful
  always @(posedge clk_i) begin
    f_init <= 1'b0;
    f_past <= 1'b1;
  end

  wire take  = in_valid_i && in_ready_o;
  wire give  = head_valid_o && pop_i;
  wire alloc = mem_req_valid_o && mem_req_ready_i;
  wire beat  = mem_rsp_valid_i && mem_rsp_ready_o;
  reg  [TAG_BITS-1:0] f_in_tag;    // id of the next fragment in
  reg  [TAG_BITS-1:0] f_out_tag;   // id the next head popped must carry
  reg  [FW-1:0]       f_flight;    // taken, not yet popped
  (* keep *) reg [NE-1:0] f_pend;      // requests accepted, last beat not yet taken
  reg  [BTB-1:0]      f_beat;      // beats taken of the line in progress
  reg  [IDB-1:0]      f_cur;       // its id (while f_beat != 0)
  always @(posedge clk_i or negedge rst_ni) begin
    if (!rst_ni) begin
      f_in_tag  <= {TAG_BITS{1'b0}};
      f_out_tag <= {TAG_BITS{1'b0}};
      f_flight  <= {FW{1'b0}};
      f_pend    <= {NE{1'b0}};
      f_beat    <= {BTB{1'b0}};
      f_cur     <= {IDB{1'b0}};
    end else begin
      if (take) f_in_tag <= f_in_tag + 1'b1;
      if (give) f_out_tag <= f_out_tag + 1'b1;
      f_flight <= f_flight + {{(FW-1){1'b0}}, take} - {{(FW-1){1'b0}}, give};
      if (beat) begin
        f_beat <= mem_rsp_last_i ? {BTB{1'b0}} : f_beat + 1'b1;
        f_cur  <= mem_rsp_id_i;
      end
      f_pend <= (f_pend & ~((beat && mem_rsp_last_i) ? ({{(NE-1){1'b0}}, 1'b1} << mem_rsp_id_i)
                                                      : {NE{1'b0}}))
              | (alloc ? ({{(NE-1){1'b0}}, 1'b1} << mem_req_id_o) : {NE{1'b0}});
    end
  end

  // f_out_tag + f_flight and f_out_tag + count, mod 2^TAG_BITS
  wire [TAG_BITS-1:0] in_tag_want = f_out_tag + f_flight;
  wire [TAG_BITS-1:0] ts_id_want  = f_out_tag + q_count;

  // ---------------------------------------------------------------------------------
  // Environment.
  // ---------------------------------------------------------------------------------
  wire [8*ADDR_BITS+4*W+L+LW+4+4+1+2+TAG_BITS-1:0] offer =
    {addr_i, alpha_f_i, beta_f_i, alpha_c_i, beta_c_i, gamma_i, lod_i, fine_i, coarse_i,
     contour_i, layout_i, id_i};
  wire [IDB+1+1-1:0] rsp = {mem_rsp_id_i, mem_rsp_last_i, mem_rsp_tc1_i};   // the data go nowhere

  always @* begin
    if (guide_i && !f_init) assume(rst_ni);                        // the guided environment
    if (guide_i && rst_ni) begin
      assume(in_valid_i);
      assume(offer[8*ADDR_BITS+4*W+L+LW+4+4+1+2+TAG_BITS-1:TAG_BITS] == 0);
      assume(mem_req_ready_i);
      assume(mem_rsp_valid_i == (f_pend != {NE{1'b0}}));
      assume(pop_i == head_ready_o);
    end
  end
  always @* begin
    if (f_init) assume(!rst_ni);                                   // E1
    if (in_valid_i) assume(id_i == f_in_tag);                      // E3
    if (pop_i) assume(head_ready_o);                               // E4
    assume(!mem_rsp_tc1_i);                                        // E5
    if (mem_rsp_valid_i) begin                                     // E5
      assume(f_pend[mem_rsp_id_i]);
      if (f_beat != {BTB{1'b0}}) assume(mem_rsp_id_i == f_cur);
      assume(mem_rsp_last_i == (f_beat == LAST_BEAT));
    end
  end
  always @(posedge clk_i) begin
    if (f_past && $past(rst_ni) && rst_ni) begin
      if ($past(in_valid_i && !in_ready_o))
        assume(in_valid_i && offer == $past(offer));               // E2
      if ($past(mem_rsp_valid_i && !mem_rsp_ready_o))
        assume(mem_rsp_valid_i && rsp == $past(rsp));              // E5
    end
    if (f_past) assume(guide_i == $past(guide_i));                 // a constant
  end

  // ---------------------------------------------------------------------------------
  // Properties P1 - P4.
  // ---------------------------------------------------------------------------------
  wire [8*IDB+8*OB+8+4*W+L+ATB+1-1:0] head =
    {head_id_o, head_off_o, head_active_o, head_alpha_f_o, head_beta_f_o, head_alpha_c_o,
     head_beta_c_o, head_gamma_o, head_tag_o, head_morton_o};

  always @* begin
    if (!rst_ni) begin                                             // P1
      assert(!head_valid_o);
      assert(!head_ready_o);
      assert(!mem_req_valid_o);
    end
    if (rst_ni) begin
      if (head_valid_o) assert(head_tag_o[TAG_BITS-1:0] == f_out_tag);   // P4
      assert(f_flight <= FIFO_DEPTH + 1);                                // P4
    end
  end

  always @(posedge clk_i) begin
    if (f_past && rst_ni && !$past(rst_ni)) begin                  // P1
      assert(!head_valid_o);
      assert(!head_ready_o);
      assert(!mem_req_valid_o);
      assert(in_ready_o);
      assert(mem_rsp_ready_o);
    end
    if (f_past && rst_ni && $past(rst_ni)) begin
      if ($past(head_valid_o && !pop_i)) begin                     // P2
        assert(head_valid_o);
        assert(head == $past(head));
      end
      if ($past(head_ready_o && !pop_i)) assert(head_ready_o);     // P2
      if ($past(mem_req_valid_o && !mem_req_ready_i)) begin        // P3
        assert(mem_req_valid_o);
        assert(mem_req_line_o == $past(mem_req_line_o));
        assert(mem_req_id_o[IDB-1:WB] == $past(mem_req_id_o[IDB-1:WB]));
      end
    end
  end

  // ---------------------------------------------------------------------------------
  // P5 and the invariants P6.
  // ---------------------------------------------------------------------------------
  // Queue position of FIFO word p: (p - rd_ptr) mod FIFO_DEPTH; the word is queued when
  // that is below the count.
  function automatic queued;
    input integer p;
    input [PB-1:0] rd;
    input [CB-1:0] count;
    reg [PB-1:0] pos;
    begin
      pos    = p[PB-1:0] - rd;
      queued = {{(CB > PB ? CB - PB : 1){1'b0}}, pos} < count;
    end
  endfunction

  // refers_q[p*NE + e]: queued FIFO word p has a leader referring to entry e;
  // refers_ts[e]: a resolved leader of the tag stage refers to entry e.
  reg [FIFO_DEPTH*NE-1:0] refers_q;
  reg [NE-1:0]            refers_ts;
  always @* begin : p_refers
    integer e;
    integer p;
    integer i;
    refers_q  = {FIFO_DEPTH*NE{1'b0}};
    refers_ts = {NE{1'b0}};
    for (e = 0; e < NE; e = e + 1) begin
      for (p = 0; p < FIFO_DEPTH; p = p + 1)
        for (i = 0; i < 8; i = i + 1)
          if (queued(p, q_rd, q_count) && q_ldr[p*8 + i] &&
              q_id[(p*8 + i)*IDB +: IDB] == e[IDB-1:0])
            refers_q[p*NE + e] = 1'b1;
      for (i = 0; i < 8; i = i + 1)
        if (ts_leader[i] && ts_res[i] && {ts_hs[i*HSB +: HSB], ts_way[i*WB +: WB]} == e[IDB-1:0])
          refers_ts[e] = 1'b1;
    end
  end

  always @* begin : p_inv
    integer e;
    integer p;
    integer i;
    integer j;
    integer s;
    reg [FW-1:0]       n;
    reg [IDB-1:0]      ei;
    reg [PB-1:0]       pos;
    reg [TAG_BITS-1:0] want;
    reg                ok;
    if (rst_ni) begin
      // FIFO: count, pointers; ids in order, the tag stage's after them.
      assert(q_count <= FIFO_DEPTH);
      assert(q_wr == q_rd + q_count[PB-1:0]);
      assert(f_flight == {{(FW-CB){1'b0}}, q_count} + {{(FW-1){1'b0}}, ts_valid});
      assert(f_in_tag == in_tag_want);
      if (ts_valid) assert(ts_id == ts_id_want);
      for (p = 0; p < FIFO_DEPTH; p = p + 1) begin
        pos  = p[PB-1:0] - q_rd;
        want = f_out_tag + {{(TAG_BITS > PB ? TAG_BITS - PB : 1){1'b0}}, pos};
        if (queued(p, q_rd, q_count)) assert(q_tid[p*TAG_BITS +: TAG_BITS] == want);
      end
      // refs = the number of queued fragments that refer to the entry (a fragment refers
      // to an entry through one leader at most, asserted below); referenced entries valid.
      for (e = 0; e < NE; e = e + 1) begin
        n = {FW{1'b0}};
        for (p = 0; p < FIFO_DEPTH; p = p + 1)
          if (refers_q[p*NE + e]) n = n + 1'b1;
        if (refers_ts[e]) n = n + 1'b1;
        assert({{(FW-RB){1'b0}}, c_refs[e*RB +: RB]} == n);
        if (n != {FW{1'b0}}) assert(c_tv[e]);
        // pending exactly when the memory owes the fill; then referenced
        assert(f_pend[e] == (c_tv[e] && !c_filled[e]));
        if (f_pend[e]) assert(n != {FW{1'b0}});
      end
      // a resolved tag-stage leader's entry holds its line
      for (i = 0; i < 8; i = i + 1) begin
        ei = {ts_hs[i*HSB +: HSB], ts_way[i*WB +: WB]};
        if (ts_leader[i] && ts_res[i]) assert(c_tag[ei*TGW +: TGW] == ts_ctag[i*TGW +: TGW]);
      end
      // a queued fragment's leaders refer to distinct entries (one assertion per fragment)
      for (p = 0; p < FIFO_DEPTH; p = p + 1) begin
        ok = 1'b1;
        for (i = 0; i < 8; i = i + 1)
          for (j = i + 1; j < 8; j = j + 1)
            if (q_ldr[p*8 + i] && q_ldr[p*8 + j] &&
                q_id[(p*8 + i)*IDB +: IDB] == q_id[(p*8 + j)*IDB +: IDB])
              ok = 1'b0;
        if (queued(p, q_rd, q_count)) assert(ok);
      end
      ok = 1'b1;
      for (i = 0; i < 8; i = i + 1)
        for (j = i + 1; j < 8; j = j + 1)
          if (ts_leader[i] && ts_res[i] && ts_leader[j] && ts_res[j] &&
              {ts_hs[i*HSB +: HSB], ts_way[i*WB +: WB]} == {ts_hs[j*HSB +: HSB], ts_way[j*WB +: WB]})
            ok = 1'b0;
      assert(ok);
      // no set holds a tag twice
      for (s = 0; s < NE; s = s + WAYS)
        for (i = 0; i < WAYS; i = i + 1)
          for (j = i + 1; j < WAYS; j = j + 1)
            if (c_tv[s + i] && c_tv[s + j])
              assert(c_tag[(s + i)*TGW +: TGW] != c_tag[(s + j)*TGW +: TGW]);
      // the beat counter is the memory's; no TC1 beat is being decoded
      assert(c_beat == f_beat);
      assert(!c_dec_busy);
      if (f_beat != {BTB{1'b0}}) assert(f_pend[f_cur]);
      // P5: the victim of an allocation: refs 0, no fill outstanding, no queued fragment
      // refers to it, no slot hits it in this cycle
      if (alloc) begin
        assert(c_refs[mem_req_id_o*RB +: RB] == {RB{1'b0}});
        assert(!f_pend[mem_req_id_o]);
        for (p = 0; p < FIFO_DEPTH; p = p + 1)
          assert(!refers_q[p*NE + mem_req_id_o]);
        assert(!refers_ts[mem_req_id_o]);
        for (i = 0; i < 8; i = i + 1)
          if (ts_hit[i])
            assert({ts_hs[i*HSB +: HSB], ts_hw[i*WB +: WB]} != mem_req_id_o);
      end
    end
  end

  // ---------------------------------------------------------------------------------
  // Covers.
  // ---------------------------------------------------------------------------------
  always @(posedge clk_i) begin
    if (f_past && rst_ni && $past(rst_ni)) begin
      cover(guide_i && beat);
      cover(guide_i && q_count == FIFO_DEPTH && ts_valid);
`ifdef FORMAL_DEEP_COVER
      cover(guide_i && give && $past(head_valid_o && !head_ready_o));
`endif
    end
  end

  wire unused = ^{bank_data_o, mem_rsp_data_i[0]};

endmodule
