// tex_cache: texel cache of the texture unit: tag stage, cache state, memory port, fills,
// fragment FIFO and the data banks (docs/ARCHITECTURE.md, sections 13.1 - 13.3).
//
// Tag stage (13.3). One fragment: the address generator's outputs, its id, and per slot k
// (0..7, the eight texel addresses in section-2 order, lvl = k / 4) a resolved bit res_q[k]
// and a way way_q[k]. Per slot: line = addr >> 6, half = (fine or coarse level) & 1,
// set = line[SET_BITS-1:0], tag = line >> SET_BITS. A slot is active when k < 4 or
// gamma != 0 (and the stage holds a fragment), a leader when it is active and no active
// j < k has the same (half, line). Every cycle, from the registers at the start of the
// cycle only:
//   hit_k  unresolved leader whose set holds its tag in a tag_valid way hw_k
//   m      the first unresolved leader (slot order) that does not hit
//   victim of m's set: the lowest invalid way, else among the ways with refs = 0 that no
//          slot hits this cycle: LRU the greatest age, FIFO the first from the set's
//          pointer upward (mod WAYS), PLRU the tree's leaf if eligible else the lowest
//          eligible way
//   mem_req_valid_o = m exists && a victim exists; alloc = mem_req_valid_o && ready.
// At the edge every hit and the allocation resolve (res, way, refs + 1), the victim takes
// m's tag (tag_valid 1, filled 0), and the replacement state is updated in slot order
// (each hit, then m at its position) on a copy of each set's state. The fragment is done
// when every leader is resolved after this cycle; it enters the FIFO when also
// count_q < FIFO_DEPTH. The stage is free when empty or the fragment enters, and then
// loads the address generator's outputs (valid included), clearing res_q and way_q.
//
// Lines (13.1): a line is one tile of 2^TILE_BITS x 2^TILE_BITS texels (OB = 2*TILE_BITS
// offset bits, 2^(OB-2) beats); below, "o[5:2]" and "beat_q[1]" are written for the
// default 8x8 tiles: in general o[OB-1:2] and beat_q[TILE_BITS-2] (o[TILE_BITS] is the
// texel row's parity).
// Fills (13.2, 13.3): beat_q counts the beats of a line (cleared by the last beat). Beat
// texel i (at [4T*i +: 4T]) is offset o = 4*beat_q + i of the line, so it goes to bank
// b(o) = {o[1]^o[3], o[0]} = {i[1]^beat_q[1], i[0]} of the id's half at entry
// {set, way, beat_q}. The last beat sets filled of the id's entry at its edge.
// TC1 fills (13.8): a beat flagged mem_rsp_tc1_i holds two 4x4 blocks (rows 0-3 of the
// line for beat 0, rows 4-7 for beat 1). The decoder takes it into dec_buf_q and writes
// one pseudo-beat of four decoded texels per cycle for 8 cycles (pseudo-beats 8*beat ..
// 8*beat + 7, each written like a plain beat), holding mem_rsp_ready_o low meanwhile;
// the line is filled at the edge that writes pseudo-beat 15.
//
// FIFO: FIFO_DEPTH entries of per-slot (half, set, way, addr[5:0]) (a non-leader carries
// its leader's way), the active and leader masks, the weights, gamma and the ALU tag
// {contour, lod, id}. head_valid_o = FIFO non-empty; head_ready_o = non-empty and every
// leader's entry filled (start of the cycle). pop_i (from tex_fetch, only when head_ready_o)
// removes the head at the edge, and the refs of its leaders' entries drop by one at that
// edge (a way may be hit and released in the same cycle).
//
// Banks: 2 halves x 4 banks, bank (h, b) at index h*4 + b of rd_addr_i / bank_data_o, each
// SETS*WAYS*2^(OB-2) entries of 4T bits, entry {set, way, o[OB-1:2]}; one write port (fills) and one
// synchronous read port: if (rd_en_i) bank_q <= mem[rd_addr] (held otherwise).
//
// Reset clears every register (valid, data and cache state: tags invalid, refs, counts,
// FIFO and PLRU state) except the LRU ages, which reset to age[w] = w. The bank and FIFO
// storage are memories without reset: nothing is read from them before it is written
// (a FIFO entry is read only when it is the head of a non-empty FIFO, a bank entry only
// reaches the ALU when an active slot's filled line holds it). The bank output registers
// bank_q reset to 0.
//
// Widths: ID_BITS = 1 + SET_BITS + log2(WAYS) (id = (half*SETS + set)*WAYS + way, i.e.
// {half, set, way}); bank address SET_BITS + log2(WAYS) + 4; REF_BITS = clog2(FIFO_DEPTH+2);
// head_tag_o = {contour, lod, id}, 1 + LOD_INT_BITS + LOD_FRAC_BITS + TAG_BITS bits.
//
// Parameter constraints (checked at elaboration below): WAYS a power of two >= 2,
// FIFO_DEPTH a power of two >= 2, POLICY in {0, 1, 2}, SET_BITS >= 1, 2 <= TILE_BITS <= 4
// (TC1 beats are decoded only with TILE_BITS = 3),
// ADDR_BITS >= SET_BITS + 2*TILE_BITS + 1 (a tag of at least one bit), TEXEL_BITS = 8 (a 16-byte beat
// is four RGBT8 texels or 16 TC1 bytes), WEIGHT_BITS, LOD_INT_BITS, LOD_FRAC_BITS,
// TAG_BITS >= 1.
module tex_cache #(
  parameter ADDR_BITS     = 32,
  parameter WEIGHT_BITS   = 9,
  parameter LOD_INT_BITS  = 5,
  parameter LOD_FRAC_BITS = 10,
  parameter TAG_BITS      = 16,
  parameter TEXEL_BITS    = 8,
  parameter SET_BITS      = 3,
  parameter WAYS          = 4,
  parameter POLICY        = 0,
  parameter FIFO_DEPTH    = 128,
  parameter TILE_BITS     = 3
) (
  input  wire                                          clk_i,
  input  wire                                          rst_ni,
  // Tag stage input: the address generator's outputs.
  input  wire                                          in_valid_i,
  output wire                                          in_ready_o,
  input  wire [8*ADDR_BITS-1:0]                        addr_i,
  input  wire [WEIGHT_BITS-1:0]                        alpha_f_i,
  input  wire [WEIGHT_BITS-1:0]                        beta_f_i,
  input  wire [WEIGHT_BITS-1:0]                        alpha_c_i,
  input  wire [WEIGHT_BITS-1:0]                        beta_c_i,
  input  wire [LOD_FRAC_BITS-1:0]                      gamma_i,
  input  wire [LOD_INT_BITS+LOD_FRAC_BITS-1:0]         lod_i,
  input  wire [3:0]                                    fine_i,
  input  wire [3:0]                                    coarse_i,
  input  wire                                          contour_i,
  input  wire [1:0]                                    layout_i,
  input  wire [TAG_BITS-1:0]                           id_i,
  // Memory port (section 13.2).
  output wire                                          mem_req_valid_o,
  input  wire                                          mem_req_ready_i,
  output wire [ADDR_BITS-2*TILE_BITS-1:0]              mem_req_line_o,
  output wire [SET_BITS+$clog2(WAYS):0]                mem_req_id_o,
  input  wire                                          mem_rsp_valid_i,
  input  wire [SET_BITS+$clog2(WAYS):0]                mem_rsp_id_i,
  input  wire                                          mem_rsp_last_i,
  input  wire                                          mem_rsp_tc1_i,
  input  wire [16*TEXEL_BITS-1:0]                      mem_rsp_data_i,
  output wire                                          mem_rsp_ready_o,
  // FIFO head (slot k's field at [k*width +: width]).
  output wire                                          head_valid_o,
  output wire                                          head_ready_o,
  output wire [8*(SET_BITS+$clog2(WAYS)+1)-1:0]        head_id_o,
  output wire [8*2*TILE_BITS-1:0]                      head_off_o,
  output wire [7:0]                                    head_active_o,
  output wire [WEIGHT_BITS-1:0]                        head_alpha_f_o,
  output wire [WEIGHT_BITS-1:0]                        head_beta_f_o,
  output wire [WEIGHT_BITS-1:0]                        head_alpha_c_o,
  output wire [WEIGHT_BITS-1:0]                        head_beta_c_o,
  output wire [LOD_FRAC_BITS-1:0]                      head_gamma_o,
  output wire [LOD_INT_BITS+LOD_FRAC_BITS+TAG_BITS:0]  head_tag_o,
  output wire                                          head_morton_o,
  input  wire                                          pop_i,
  // Bank read port (bank (h, b) at index h*4 + b).
  input  wire                                          rd_en_i,
  input  wire [8*(SET_BITS+$clog2(WAYS)+2*TILE_BITS-2)-1:0] rd_addr_i,
  output wire [32*TEXEL_BITS-1:0]                      bank_data_o
);

  localparam AW   = ADDR_BITS;
  localparam W    = WEIGHT_BITS;
  localparam L    = LOD_FRAC_BITS;
  localparam LW   = LOD_INT_BITS + LOD_FRAC_BITS;   // LOD width
  localparam T    = TEXEL_BITS;
  localparam SB   = SET_BITS;
  localparam WB   = $clog2(WAYS);                   // WAY_BITS
  localparam HSB  = 1 + SB;                         // {half, set}: index of a set in both halves
  localparam NS   = 2 << SB;                        // sets of both halves
  localparam NE   = NS * WAYS;                      // cache entries (lines)
  localparam IDB  = HSB + WB;                       // ID_BITS: {half, set, way}
  localparam TB   = TILE_BITS;                      // tiles of 2^TB x 2^TB texels
  localparam OB   = 2 * TB;                         // offset bits of a texel in its line
  localparam BTB  = OB - 2;                         // beat bits: 2^BTB beats a line
  localparam LB   = AW - OB;                        // LINE_BITS
  localparam TGW  = LB - SB;                        // tag bits
  localparam RB   = $clog2(FIFO_DEPTH + 2);         // REF_BITS
  localparam CB   = $clog2(FIFO_DEPTH + 1);         // FIFO count bits
  localparam PB   = $clog2(FIFO_DEPTH);             // FIFO pointer bits
  localparam ATB  = 1 + LW + TAG_BITS;              // ALU tag {contour, lod, id}
  localparam BAB  = SB + WB + BTB;                  // bank address {set, way, o[OB-1:2]}
  localparam [0:0] TC1_ON = (TB == 3);              // the TC1 decoder (8x8 lines only)
  localparam integer BD = 1 << BAB;                 // bank depth

  // FIFO entry layout (field offsets).
  localparam E_ID  = 0;                             // 8 x IDB
  localparam E_OFF = E_ID + 8*IDB;                  // 8 x 6
  localparam E_ACT = E_OFF + 8*OB;                  // 8
  localparam E_LDR = E_ACT + 8;                     // 8
  localparam E_AF  = E_LDR + 8;                     // W
  localparam E_BF  = E_AF + W;
  localparam E_AC  = E_BF + W;
  localparam E_BC  = E_AC + W;
  localparam E_G   = E_BC + W;                      // L
  localparam E_TAG = E_G + L;                       // ATB
  localparam E_MOR = E_TAG + ATB;                   // 1: the Morton bank function
  localparam EW    = E_MOR + 1;                     // entry width

  localparam [CB-1:0] DEPTH_C = FIFO_DEPTH[CB-1:0];
  localparam [CB-1:0] ONE_CB  = 1;
  localparam [PB-1:0] ONE_PB  = 1;
  localparam [RB-1:0] ONE_RB  = 1;
  localparam [WB-1:0] ONE_WB  = 1;
  localparam [BTB-1:0] ONE_BT = 1;

  // Elaboration-time parameter check: an illegal combination instantiates a module that
  // does not exist, which every tool reports as an error naming the problem.
  generate
    if (WAYS < 2 || (WAYS & (WAYS - 1)) != 0 || FIFO_DEPTH < 2 ||
        (FIFO_DEPTH & (FIFO_DEPTH - 1)) != 0 || POLICY < 0 || POLICY > 2 || SB < 1 ||
        TB < 2 || TB > 4 || AW < SB + OB + 1 || T != 8 || W < 1 || L < 1 || LOD_INT_BITS < 1 || TAG_BITS < 1)
    begin : g_param_error
      tex_cache_illegal_parameters_see_header_constraints u_param_error ();
    end
  endgenerate

  // LRU reset state: age[w] = w in every set (e mod WAYS = e[WB-1:0], WAYS = 2^WB).
  function [NE*WB-1:0] lru_init;
    input integer n;
    integer e;
    begin
      lru_init = {NE*WB{1'b0}};
      for (e = 0; e < n; e = e + 1) lru_init[e*WB +: WB] = e[WB-1:0];
    end
  endfunction
  localparam [NE*WB-1:0] AGE_INIT = lru_init(NE);

  // LRU touch of way w: the ways younger than w age by one, w becomes 0.
  function [WAYS*WB-1:0] lru_touch;
    input [WAYS*WB-1:0] ages;
    input [WB-1:0]      w;
    reg   [WB-1:0]      aw;
    integer             v;
    begin
      aw = ages[w*WB +: WB];
      for (v = 0; v < WAYS; v = v + 1) begin
        if (v[WB-1:0] == w)
          lru_touch[v*WB +: WB] = {WB{1'b0}};
        else if (ages[v*WB +: WB] < aw)
          lru_touch[v*WB +: WB] = ages[v*WB +: WB] + ONE_WB;
        else
          lru_touch[v*WB +: WB] = ages[v*WB +: WB];
      end
    end
  endfunction

  // PLRU touch of way w: every node on w's path points away from it (bit 1 = right).
  // Node n (heap index, 1 the root) is bit n of a set's WAYS-bit tree; bit 0 is unused.
  // Node (1 << d) + j at depth d is on w's path when j = w >> (WB - d), and w goes right
  // there when w[WB-1-d] is set.
  function [WAYS-1:0] plru_touch;
    input [WAYS-1:0] tree;
    input [WB-1:0]   w;
    integer          d;
    integer          j;
    begin
      plru_touch = tree;
      for (d = 0; d < WB; d = d + 1)
        for (j = 0; j < (1 << d); j = j + 1)
          if ((w >> (WB - d)) == j[WB-1:0])
            plru_touch[(1 << d) + j] = ~w[WB-1-d];
    end
  endfunction

  genvar k, w, bi;

  // ---------------------------------------------------------------------------------
  // Cache state (registers; entry e = {half, set, way}, set index hs = {half, set}).
  // ---------------------------------------------------------------------------------
  reg  [NE*TGW-1:0] tag_q;
  reg  [NE-1:0]     tag_valid_q;
  reg  [NE-1:0]     filled_q;
  reg  [NE*RB-1:0]  refs_q;
  reg  [NE-1:0]     morton_q;    // the line's layout is Morton (bank function, decoder)
  reg  [NE*TGW-1:0] tag_d;
  reg  [NE-1:0]     tag_valid_d;
  reg  [NE-1:0]     filled_d;
  reg  [NE*RB-1:0]  refs_d;
  reg  [NE-1:0]     morton_d;

  // ---------------------------------------------------------------------------------
  // Tag stage registers.
  // ---------------------------------------------------------------------------------
  reg                 valid_q;
  reg  [8*AW-1:0]     addr_q;
  reg  [W-1:0]        alpha_f_q;
  reg  [W-1:0]        beta_f_q;
  reg  [W-1:0]        alpha_c_q;
  reg  [W-1:0]        beta_c_q;
  reg  [L-1:0]        gamma_q;
  reg  [LW-1:0]       lod_q;
  reg                 half_f_q;    // fine level & 1 (the only level bit the cache uses)
  reg                 half_c_q;    // coarse level & 1
  reg                 contour_q;
  reg                 ts_morton_q; // the fragment's plane has the Morton layout
  reg  [TAG_BITS-1:0] id_q;
  reg  [7:0]          res_q;
  reg  [8*WB-1:0]     way_q;
  reg  [7:0]          res_d;
  reg  [8*WB-1:0]     way_d;

  wire unused_levels;          // the levels matter only through their parity (13.1), the
                               // layout only through its Morton bit
  assign unused_levels = ^{fine_i[3:1], coarse_i[3:1], layout_i[0]};

  // Per-slot decode of the tag stage's fragment.
  wire [7:0]       half_v;     // half of slot k
  wire [8*LB-1:0]  line_v;
  wire [8*HSB-1:0] hs_v;       // {half, set}
  wire [8*TGW-1:0] ctag_v;     // tag of the line
  wire [8*OB-1:0]  off_v;      // addr[OB-1:0]
  wire [7:0]       active_v;
  reg  [7:0]       leader_v;
  reg  [8*3-1:0]   ldr_v;      // slot of k's leader (k itself for a leader or inactive slot)
  wire [7:0]       hit_v;
  reg  [8*WB-1:0]  hw_v;       // the way a hit slot hits
  wire [8*WAYS-1:0] match_v;   // slot k, way w: tag_valid and tag equal

  generate
    for (k = 0; k < 8; k = k + 1) begin : g_slot
      wire [AW-1:0] a;
      wire [LB-1:0] ln;
      wire [WAYS*TGW-1:0] stags;   // the tags of the slot's set
      wire [WAYS-1:0]     stv;     // their tag_valid bits
      assign a  = addr_q[k*AW +: AW];
      assign ln = a[AW-1:OB];
      assign line_v[k*LB +: LB]    = ln;
      assign half_v[k]             = (k < 4) ? half_f_q : half_c_q;
      assign hs_v[k*HSB +: HSB]    = {half_v[k], ln[SB-1:0]};
      assign ctag_v[k*TGW +: TGW]  = ln[LB-1:SB];
      assign off_v[k*OB +: OB]     = a[OB-1:0];
      // The coarse quad is skipped when gamma = 0; an empty stage has no slots.
      assign active_v[k]           = valid_q && ((k < 4) || (gamma_q != {L{1'b0}}));
      assign stags = tag_q[hs_v[k*HSB +: HSB]*WAYS*TGW +: WAYS*TGW];
      assign stv   = tag_valid_q[hs_v[k*HSB +: HSB]*WAYS +: WAYS];
      for (w = 0; w < WAYS; w = w + 1) begin : g_way
        assign match_v[k*WAYS + w] = stv[w] && (stags[w*TGW +: TGW] == ctag_v[k*TGW +: TGW]);
      end
      assign hit_v[k] = leader_v[k] && !res_q[k] && (|match_v[k*WAYS +: WAYS]);
    end
  endgenerate

  // Leaders: active, and no earlier active slot with the same (half, line). ldr_v[k] is
  // the lowest such earlier slot (the leader whose way a non-leader uses).
  always @* begin : p_leader
    integer i;
    integer j;
    for (i = 0; i < 8; i = i + 1) begin
      leader_v[i]         = active_v[i];
      ldr_v[i*3 +: 3]     = i[2:0];
      for (j = 7; j >= 0; j = j - 1) begin
        if (j < i && active_v[j] && half_v[j] == half_v[i] &&
            line_v[j*LB +: LB] == line_v[i*LB +: LB]) begin
          leader_v[i]     = 1'b0;
          ldr_v[i*3 +: 3] = j[2:0];
        end
      end
    end
  end

  // The way each slot hits: the lowest matching way (a set never holds a tag twice).
  always @* begin : p_hit_way
    integer i;
    integer v;
    hw_v = {8*WB{1'b0}};
    for (i = 0; i < 8; i = i + 1)
      for (v = WAYS - 1; v >= 0; v = v - 1)
        if (match_v[i*WAYS + v]) hw_v[i*WB +: WB] = v[WB-1:0];
  end

  // m: the first unresolved leader that does not hit.
  reg       m_found;
  reg [2:0] m_idx;
  always @* begin : p_miss
    integer i;
    m_found = 1'b0;
    m_idx   = 3'd0;
    for (i = 7; i >= 0; i = i - 1)
      if (leader_v[i] && !res_q[i] && !hit_v[i]) begin
        m_found = 1'b1;
        m_idx   = i[2:0];
      end
  end

  wire [LB-1:0]  line_m;
  wire [HSB-1:0] hs_m;
  wire [TGW-1:0] ctag_m;
  assign line_m = line_v[m_idx*LB +: LB];
  assign hs_m   = hs_v[m_idx*HSB +: HSB];
  assign ctag_m = ctag_v[m_idx*TGW +: TGW];

  // ---------------------------------------------------------------------------------
  // Victim of m's set.
  // ---------------------------------------------------------------------------------
  wire [WAYS-1:0]    tv_m;       // tag_valid of m's set
  wire [WAYS*RB-1:0] refs_m;     // refs of m's set
  reg  [WAYS-1:0]    hit_m;      // ways of m's set some slot hits this cycle
  wire [WAYS-1:0]    elig;       // refs = 0 and not hit: may be replaced
  reg                inv_found;  // m's set has an invalid way
  reg  [WB-1:0]      inv_way;    // the lowest invalid way
  wire               pol_found;  // the policy found an eligible way
  wire [WB-1:0]      pol_way;    // the policy's victim
  wire [WB-1:0]      victim;
  wire               vic_ok;
  wire [IDB-1:0]     vic_id;
  wire               req_valid;
  wire               alloc;

  assign tv_m   = tag_valid_q[hs_m*WAYS +: WAYS];
  assign refs_m = refs_q[hs_m*WAYS*RB +: WAYS*RB];

  // Only hits in m's own (half, set) protect a way of that set.
  always @* begin : p_hit_m
    integer i;
    integer v;
    for (v = 0; v < WAYS; v = v + 1) begin
      hit_m[v] = 1'b0;
      for (i = 0; i < 8; i = i + 1)
        if (hit_v[i] && hs_v[i*HSB +: HSB] == hs_m && hw_v[i*WB +: WB] == v[WB-1:0])
          hit_m[v] = 1'b1;
    end
  end

  generate
    for (w = 0; w < WAYS; w = w + 1) begin : g_elig
      assign elig[w] = (refs_m[w*RB +: RB] == {RB{1'b0}}) && !hit_m[w];
    end
  endgenerate

  always @* begin : p_invalid
    integer v;
    inv_found = 1'b0;
    inv_way   = {WB{1'b0}};
    for (v = WAYS - 1; v >= 0; v = v - 1)
      if (!tv_m[v]) begin
        inv_found = 1'b1;
        inv_way   = v[WB-1:0];
      end
  end

  assign victim    = inv_found ? inv_way : pol_way;
  assign vic_ok    = inv_found || pol_found;
  assign vic_id    = {hs_m, victim};
  assign req_valid = m_found && vic_ok;
  assign alloc     = req_valid && mem_req_ready_i;

  assign mem_req_valid_o = req_valid;
  assign mem_req_line_o  = req_valid ? line_m : {LB{1'b0}};
  assign mem_req_id_o    = req_valid ? vic_id : {IDB{1'b0}};

  // Resolutions of this cycle, per slot: a hit, or the allocation at slot m. These are
  // also the replacement touches, in slot order.
  wire [7:0]       touch_en_v;
  wire [8*WB-1:0]  touch_way_v;
  generate
    for (k = 0; k < 8; k = k + 1) begin : g_touch
      localparam [2:0] KC = k;
      assign touch_en_v[k] = hit_v[k] || (alloc && m_idx == KC);
      assign touch_way_v[k*WB +: WB] = hit_v[k] ? hw_v[k*WB +: WB] : victim;
    end
  endgenerate

  // ---------------------------------------------------------------------------------
  // Replacement state, one policy (13.3): next state = the touches applied in slot order
  // on a copy of each set's state; victim from the state at the start of the cycle.
  // ---------------------------------------------------------------------------------
  generate
    if (POLICY == 0) begin : g_lru
      // Age per way (0 = most recent); the ages of a set are a permutation of 0..WAYS-1.
      reg  [NE*WB-1:0]   age_q;
      reg  [NE*WB-1:0]   age_d;
      wire [WAYS*WB-1:0] ages_m;
      reg                found;
      reg  [WB-1:0]      way;

      always @* begin : p_next
        integer s;
        integer i;
        reg [WAYS*WB-1:0] ages;
        age_d = age_q;
        for (s = 0; s < NS; s = s + 1) begin
          ages = age_q[s*WAYS*WB +: WAYS*WB];
          for (i = 0; i < 8; i = i + 1)
            if (touch_en_v[i] && hs_v[i*HSB +: HSB] == s[HSB-1:0])
              ages = lru_touch(ages, touch_way_v[i*WB +: WB]);
          age_d[s*WAYS*WB +: WAYS*WB] = ages;
        end
      end

      // The eligible way of greatest age.
      assign ages_m = age_q[hs_m*WAYS*WB +: WAYS*WB];
      always @* begin : p_victim
        integer v;
        reg [WB-1:0] best;
        found = 1'b0;
        way   = {WB{1'b0}};
        best  = {WB{1'b0}};
        for (v = 0; v < WAYS; v = v + 1)
          if (elig[v] && (!found || ages_m[v*WB +: WB] > best)) begin
            found = 1'b1;
            way   = v[WB-1:0];
            best  = ages_m[v*WB +: WB];
          end
      end

      always @(posedge clk_i or negedge rst_ni) begin
        if (!rst_ni) age_q <= AGE_INIT;
        else         age_q <= age_d;
      end

      assign pol_found = found;
      assign pol_way   = way;
    end else if (POLICY == 1) begin : g_fifo
      // Round-robin pointer per set; it moves to victim + 1 when a valid way is replaced.
      reg  [NS*WB-1:0] ptr_q;
      reg  [NS*WB-1:0] ptr_d;
      wire [WB-1:0]    ptr_m;
      reg              found;
      reg  [WB-1:0]    way;

      always @* begin : p_next
        integer s;
        ptr_d = ptr_q;
        for (s = 0; s < NS; s = s + 1)
          if (alloc && !inv_found && hs_m == s[HSB-1:0])
            ptr_d[s*WB +: WB] = victim + ONE_WB;
      end

      // The first eligible way from the pointer upward, mod WAYS.
      assign ptr_m = ptr_q[hs_m*WB +: WB];
      always @* begin : p_victim
        integer i;
        reg [WB-1:0] v;
        found = 1'b0;
        way   = {WB{1'b0}};
        for (i = 0; i < WAYS; i = i + 1) begin
          v = ptr_m + i[WB-1:0];
          if (!found && elig[v]) begin
            found = 1'b1;
            way   = v;
          end
        end
      end

      always @(posedge clk_i or negedge rst_ni) begin
        if (!rst_ni) ptr_q <= {NS*WB{1'b0}};
        else         ptr_q <= ptr_d;
      end

      assign pol_found = found;
      assign pol_way   = way;
    end else begin : g_plru
      // Tree bits per set: bit n = node n (heap-indexed, 1 the root, children 2n, 2n+1),
      // 1 = go right; bit 0 of each set is unused and stays 0.
      reg  [NS*WAYS-1:0] plru_q;
      reg  [NS*WAYS-1:0] plru_d;
      wire [WAYS-1:0]    tree_m;
      reg  [WB-1:0]      leaf;
      reg                found;
      reg  [WB-1:0]      way;

      always @* begin : p_next
        integer s;
        integer i;
        reg [WAYS-1:0] tree;
        plru_d = plru_q;
        for (s = 0; s < NS; s = s + 1) begin
          tree = plru_q[s*WAYS +: WAYS];
          for (i = 0; i < 8; i = i + 1)
            if (touch_en_v[i] && hs_v[i*HSB +: HSB] == s[HSB-1:0])
              tree = plru_touch(tree, touch_way_v[i*WB +: WB]);
          plru_d[s*WAYS +: WAYS] = tree;
        end
      end

      // The leaf the tree points to if eligible, else the lowest eligible way. At depth d
      // the node is (1 << d) | (the directions taken so far).
      assign tree_m = plru_q[hs_m*WAYS +: WAYS];
      always @* begin : p_victim
        integer d;
        integer v;
        reg [WB-1:0] n;
        leaf = {WB{1'b0}};
        for (d = 0; d < WB; d = d + 1) begin
          n       = (ONE_WB << d) | leaf;
          leaf    = leaf << 1;
          leaf[0] = tree_m[n];
        end
        found = 1'b0;
        way   = {WB{1'b0}};
        if (elig[leaf]) begin
          found = 1'b1;
          way   = leaf;
        end else begin
          for (v = WAYS - 1; v >= 0; v = v - 1)
            if (elig[v]) begin
              found = 1'b1;
              way   = v[WB-1:0];
            end
        end
      end

      always @(posedge clk_i or negedge rst_ni) begin
        if (!rst_ni) plru_q <= {NS*WAYS{1'b0}};
        else         plru_q <= plru_d;
      end

      assign pol_found = found;
      assign pol_way   = way;
    end
  endgenerate

  // ---------------------------------------------------------------------------------
  // Resolution, done, FIFO push, tag stage free.
  // ---------------------------------------------------------------------------------
  wire       done;
  wire       push;
  wire       pop;
  wire       free;
  reg  [CB-1:0] count_q;
  reg  [PB-1:0] wr_ptr_q;
  reg  [PB-1:0] rd_ptr_q;

  always @* begin : p_resolve
    integer i;
    for (i = 0; i < 8; i = i + 1) begin
      res_d[i]           = res_q[i] | touch_en_v[i];
      way_d[i*WB +: WB]  = touch_en_v[i] ? touch_way_v[i*WB +: WB] : way_q[i*WB +: WB];
    end
  end

  assign done = valid_q && ((leader_v & ~res_d) == 8'd0);
  assign push = done && (count_q < DEPTH_C);
  assign free = !valid_q || push;
  assign in_ready_o = free;
  assign pop  = pop_i;            // tex_fetch pops only a ready (so non-empty) head

  // The FIFO entry of the tag stage's fragment (used at a push, when every leader is
  // resolved after this cycle): a non-leader takes its leader's way.
  wire [EW-1:0] entry_d;
  generate
    for (k = 0; k < 8; k = k + 1) begin : g_entry
      wire [2:0]    ld;
      wire [WB-1:0] ew;
      assign ld = ldr_v[k*3 +: 3];
      assign ew = way_d[ld*WB +: WB];
      assign entry_d[E_ID + k*IDB +: IDB] = {hs_v[k*HSB +: HSB], ew};
      assign entry_d[E_OFF + k*OB +: OB]  = off_v[k*OB +: OB];
    end
  endgenerate
  assign entry_d[E_ACT +: 8]   = active_v;
  assign entry_d[E_LDR +: 8]   = leader_v;
  assign entry_d[E_AF +: W]    = alpha_f_q;
  assign entry_d[E_BF +: W]    = beta_f_q;
  assign entry_d[E_AC +: W]    = alpha_c_q;
  assign entry_d[E_BC +: W]    = beta_c_q;
  assign entry_d[E_G +: L]     = gamma_q;
  assign entry_d[E_TAG +: ATB] = {contour_q, lod_q, id_q};
  assign entry_d[E_MOR]        = ts_morton_q;

  always @(posedge clk_i or negedge rst_ni) begin
    if (!rst_ni) begin
      valid_q   <= 1'b0;
      addr_q    <= {8*AW{1'b0}};
      alpha_f_q <= {W{1'b0}};
      beta_f_q  <= {W{1'b0}};
      alpha_c_q <= {W{1'b0}};
      beta_c_q  <= {W{1'b0}};
      gamma_q   <= {L{1'b0}};
      lod_q     <= {LW{1'b0}};
      half_f_q  <= 1'b0;
      half_c_q  <= 1'b0;
      contour_q <= 1'b0;
      ts_morton_q <= 1'b0;
      id_q      <= {TAG_BITS{1'b0}};
      res_q     <= 8'd0;
      way_q     <= {8*WB{1'b0}};
    end else if (free) begin
      valid_q   <= in_valid_i;
      addr_q    <= addr_i;
      alpha_f_q <= alpha_f_i;
      beta_f_q  <= beta_f_i;
      alpha_c_q <= alpha_c_i;
      beta_c_q  <= beta_c_i;
      gamma_q   <= gamma_i;
      lod_q     <= lod_i;
      half_f_q  <= fine_i[0];
      half_c_q  <= coarse_i[0];
      contour_q <= contour_i;
      ts_morton_q <= layout_i[1];
      id_q      <= id_i;
      res_q     <= 8'd0;
      way_q     <= {8*WB{1'b0}};
    end else begin
      res_q     <= res_d;
      way_q     <= way_d;
    end
  end

  // ---------------------------------------------------------------------------------
  // Fragment FIFO: storage without reset, head read combinationally.
  // ---------------------------------------------------------------------------------
  reg  [EW-1:0] fifo_mem [0:FIFO_DEPTH-1];
  wire [EW-1:0] head;
  wire [7:0]    head_leader;

  always @(posedge clk_i) begin
    if (push) fifo_mem[wr_ptr_q] <= entry_d;
  end

  always @(posedge clk_i or negedge rst_ni) begin
    if (!rst_ni) begin
      count_q  <= {CB{1'b0}};
      wr_ptr_q <= {PB{1'b0}};
      rd_ptr_q <= {PB{1'b0}};
    end else begin
      if (push) wr_ptr_q <= wr_ptr_q + ONE_PB;
      if (pop)  rd_ptr_q <= rd_ptr_q + ONE_PB;
      if (push && !pop)      count_q <= count_q + ONE_CB;
      else if (pop && !push) count_q <= count_q - ONE_CB;
    end
  end

  assign head        = fifo_mem[rd_ptr_q];
  assign head_leader = head[E_LDR +: 8];

  // Ready: non-empty, every leader's entry filled (start of the cycle).
  reg head_filled;
  always @* begin : p_head_filled
    integer i;
    head_filled = 1'b1;
    for (i = 0; i < 8; i = i + 1)
      if (head_leader[i] && !filled_q[head[E_ID + i*IDB +: IDB]]) head_filled = 1'b0;
  end

  assign head_valid_o   = (count_q != {CB{1'b0}});
  assign head_ready_o   = head_valid_o && head_filled;
  assign head_id_o      = head[E_ID +: 8*IDB];
  assign head_off_o     = head[E_OFF +: 8*OB];
  assign head_active_o  = head[E_ACT +: 8];
  assign head_alpha_f_o = head[E_AF +: W];
  assign head_beta_f_o  = head[E_BF +: W];
  assign head_alpha_c_o = head[E_AC +: W];
  assign head_beta_c_o  = head[E_BC +: W];
  assign head_gamma_o   = head[E_G +: L];
  assign head_tag_o     = head[E_TAG +: ATB];
  assign head_morton_o  = head[E_MOR];

  // ---------------------------------------------------------------------------------
  // Fills: beat counter and the TC1 decoder.
  // ---------------------------------------------------------------------------------
  reg  [BTB-1:0] beat_q;
  reg  [3:0]     dec_cnt_q;     // pseudo-beats left to write from dec_buf_q (0..8)
  reg  [3:0]     dec_pb_q;      // the next pseudo-beat (0..15)
  reg  [127:0]   dec_buf_q;     // the TC1 beat: block bx at [64*bx +: 64]
  reg  [IDB-1:0] dec_id_q;
  wire           rsp_ready;
  wire           rsp_take;
  wire           dec_busy;
  wire           plain_take;
  wire           tc1_take;
  wire           fill_last;
  wire [IDB-1:0] fill_id;
  wire           fill_wr;       // a plain beat or a pseudo-beat is written this cycle
  wire [BTB-1:0] fill_beat;     // which (pseudo-)beat of the line
  wire [16*T-1:0] fill_data;    // its four texels, texel i at [4T*i +: 4T]

  assign rsp_ready       = (dec_cnt_q == 4'd0);
  assign dec_busy        = !rsp_ready;
  assign rsp_take        = mem_rsp_valid_i && rsp_ready;
  // Without the decoder (TILE_BITS != 3) a beat flagged TC1 is taken as a plain one.
  assign tc1_take        = rsp_take && mem_rsp_tc1_i && TC1_ON;
  assign plain_take      = rsp_take && !tc1_take;
  assign mem_rsp_ready_o = rsp_ready;
  assign fill_last = (plain_take && mem_rsp_last_i) || (dec_busy && dec_pb_q == 4'd15);
  assign fill_id   = dec_busy ? dec_id_q : mem_rsp_id_i;
  assign fill_wr   = plain_take || dec_busy;
  generate
    if (BTB == 4) begin : g_fill_beat_tc1
      assign fill_beat = dec_busy ? dec_pb_q : beat_q;
    end else begin : g_fill_beat
      assign fill_beat = beat_q;
    end
  endgenerate

  always @(posedge clk_i or negedge rst_ni) begin
    if (!rst_ni) begin
      beat_q    <= {BTB{1'b0}};
      dec_cnt_q <= 4'd0;
      dec_pb_q  <= 4'd0;
      dec_buf_q <= 128'd0;
      dec_id_q  <= {IDB{1'b0}};
    end else begin
      if (rsp_take) beat_q <= mem_rsp_last_i ? {BTB{1'b0}} : beat_q + ONE_BT;
      if (tc1_take) begin
        dec_buf_q <= mem_rsp_data_i;
        dec_cnt_q <= 4'd8;
        dec_pb_q  <= {beat_q[0], 3'b000};
        dec_id_q  <= mem_rsp_id_i;
      end else if (dec_busy) begin
        dec_cnt_q <= dec_cnt_q - 4'd1;
        dec_pb_q  <= dec_pb_q + 4'd1;
      end
    end
  end

  // Pseudo-beat pb = offsets 4pb .. 4pb+3 of the line. Tiled: row ty = pb >> 1 of block
  // bx = pb[0], its row y = pb[2:1] inside the block, texel i at x = i. Morton (the
  // line's morton_q): block bx = pb[2], texel i at x = {pb[0], i[0]}, y = {pb[1], i[1]}.
  // The block row by = pb[3] is the beat in both. One palette per cycle.
  wire [63:0]  dec_blk;
  wire [15:0]  dec_c0;
  wire [15:0]  dec_c1;
  wire [31:0]  dec_idx;
  wire [1:0]   dec_y;
  wire         dec_morton;
  wire [23:0]  pal_a;           // {B, G, R} of c0, expanded 565 -> 888
  wire [23:0]  pal_b;
  wire [16*T-1:0] dec_texels;

  assign dec_morton = morton_q[dec_id_q];
  assign dec_blk = (dec_morton ? dec_pb_q[2] : dec_pb_q[0]) ? dec_buf_q[127:64] : dec_buf_q[63:0];
  assign dec_c0  = dec_blk[15:0];
  assign dec_c1  = dec_blk[31:16];
  assign dec_idx = dec_blk[63:32];
  assign dec_y   = dec_pb_q[2:1];
  assign pal_a = {dec_c0[4:0], dec_c0[4:2], dec_c0[10:5], dec_c0[10:9], dec_c0[15:11], dec_c0[15:13]};
  assign pal_b = {dec_c1[4:0], dec_c1[4:2], dec_c1[10:5], dec_c1[10:9], dec_c1[15:11], dec_c1[15:13]};

  genvar di, dc;
  generate
    for (di = 0; di < 4; di = di + 1) begin : g_dec
      localparam [1:0] DI = di;
      wire [1:0]  sel;
      wire [1:0]  x;
      wire [1:0]  y;
      wire [23:0] rgb;
      assign x   = dec_morton ? {dec_pb_q[0], DI[0]} : DI;
      assign y   = dec_morton ? {dec_pb_q[1], DI[1]} : dec_y;
      assign sel = dec_idx[{y, x, 1'b0} +: 2];
      for (dc = 0; dc < 3; dc = dc + 1) begin : g_ch
        wire [10:0] a;
        wire [10:0] b;
        wire [10:0] m2;          // (5a + 3b + 4) >> 3 before the shift
        wire [10:0] m3;          // (3a + 5b + 4) >> 3 before the shift
        assign a  = {3'b000, pal_a[8*dc +: 8]};
        assign b  = {3'b000, pal_b[8*dc +: 8]};
        assign m2 = 11'd5 * a + 11'd3 * b + 11'd4;
        assign m3 = 11'd3 * a + 11'd5 * b + 11'd4;
        wire unused_round;       // the three bits the >> 3 drops
        assign unused_round = ^{m2[2:0], m3[2:0]};
        assign rgb[8*dc +: 8] = (sel == 2'd0) ? a[7:0] :
                                (sel == 2'd1) ? b[7:0] :
                                (sel == 2'd2) ? m2[10:3] : m3[10:3];
      end
      assign dec_texels[4*T*di +: 4*T] = {8'hff, rgb};
    end
  endgenerate

  assign fill_data = dec_busy ? dec_texels : mem_rsp_data_i;

  // ---------------------------------------------------------------------------------
  // Cache state next values: allocation (victim takes m's tag, valid, not filled), last
  // fill beat (filled), refs (+1 per resolution, -1 per leader of the departing head).
  // ---------------------------------------------------------------------------------
  always @* begin : p_state
    integer e;
    tag_d       = tag_q;
    tag_valid_d = tag_valid_q;
    filled_d    = filled_q;
    morton_d    = morton_q;
    for (e = 0; e < NE; e = e + 1) begin
      // A line being filled has refs != 0, so it is never the victim in the same cycle.
      if (fill_last && fill_id == e[IDB-1:0]) filled_d[e] = 1'b1;
      if (alloc && vic_id == e[IDB-1:0]) begin
        tag_d[e*TGW +: TGW] = ctag_m;
        tag_valid_d[e]      = 1'b1;
        filled_d[e]         = 1'b0;
        morton_d[e]         = ts_morton_q;
      end
    end
  end

  always @* begin : p_refs
    integer e;
    integer i;
    reg [RB-1:0] r;
    refs_d = refs_q;
    for (e = 0; e < NE; e = e + 1) begin
      r = refs_q[e*RB +: RB];
      for (i = 0; i < 8; i = i + 1) begin
        // The victim's refs are 0, so its +1 sets them to 1.
        if (touch_en_v[i] && {hs_v[i*HSB +: HSB], touch_way_v[i*WB +: WB]} == e[IDB-1:0])
          r = r + ONE_RB;
        if (pop && head_leader[i] && head[E_ID + i*IDB +: IDB] == e[IDB-1:0])
          r = r - ONE_RB;
      end
      refs_d[e*RB +: RB] = r;
    end
  end

  always @(posedge clk_i or negedge rst_ni) begin
    if (!rst_ni) begin
      tag_q       <= {NE*TGW{1'b0}};
      tag_valid_q <= {NE{1'b0}};
      filled_q    <= {NE{1'b0}};
      refs_q      <= {NE*RB{1'b0}};
      morton_q    <= {NE{1'b0}};
    end else begin
      tag_q       <= tag_d;
      tag_valid_q <= tag_valid_d;
      filled_q    <= filled_d;
      refs_q      <= refs_d;
      morton_q    <= morton_d;
    end
  end

  // ---------------------------------------------------------------------------------
  // Data banks: bank (h, b), index h*4 + b. Texel i of (pseudo-)beat j goes to bank
  // {i[1]^j[1], i[0]} of a tiled line, so bank b takes texel b (j[1] = 0) or b ^ 2
  // (j[1] = 1); of a Morton line (the filled entry's morton_q) to bank i.
  // ---------------------------------------------------------------------------------
  wire fill_morton;
  assign fill_morton = morton_q[fill_id];

  generate
    for (bi = 0; bi < 8; bi = bi + 1) begin : g_bank
      localparam H = bi / 4;
      localparam B = bi % 4;
      reg  [4*T-1:0] mem [0:BD-1];
      reg  [4*T-1:0] bank_q;
      wire           wr_en;
      wire [BAB-1:0] wr_addr;
      wire [4*T-1:0] wr_data;
      wire [BAB-1:0] rd_addr;

      assign wr_en   = fill_wr && (fill_id[IDB-1] == H[0]);
      assign wr_addr = {fill_id[IDB-2:0], fill_beat};
      assign wr_data = (fill_beat[TB-2] && !fill_morton) ? fill_data[(B ^ 2)*4*T +: 4*T]
                                                      : fill_data[B*4*T +: 4*T];
      assign rd_addr = rd_addr_i[bi*BAB +: BAB];

      always @(posedge clk_i) begin
        if (wr_en) mem[wr_addr] <= wr_data;
      end

      always @(posedge clk_i or negedge rst_ni) begin
        if (!rst_ni)      bank_q <= {4*T{1'b0}};
        else if (rd_en_i) bank_q <= mem[rd_addr];
      end

      assign bank_data_o[bi*4*T +: 4*T] = bank_q;
    end
  endgenerate

`ifdef FORMAL
  // Formal-only view of the cache state, the tag stage and the FIFO, no logic:
  // rtl/formal/tex_cache_props.sv reads these as dut.f_* (Yosys `hierconn` wires, joined
  // when the design is flattened; see tools/formal.sh). Per entry e = {half, set, way}:
  // f_tag, f_tag_valid, f_filled, f_refs; per tag-stage slot k: f_res, f_way, f_leader,
  // f_hit, f_hw, f_hs ({half, set}), f_ctag (the line's tag); the fill state f_beat,
  // f_dec_busy (the TC1 decoder writing); per FIFO position p (the
  // memory's word p, not the queue order): f_fifo_id (8 slot ids), f_fifo_ldr (leader
  // mask), f_fifo_tid (the fragment id, low TAG_BITS of the ALU tag).
  (* hierconn, keep *) wire [NE*TGW-1:0]     f_tag       = tag_q;
  (* hierconn, keep *) wire [NE-1:0]         f_tag_valid = tag_valid_q;
  (* hierconn, keep *) wire [NE-1:0]         f_filled    = filled_q;
  (* hierconn, keep *) wire [NE*RB-1:0]      f_refs      = refs_q;
  (* hierconn, keep *) wire                  f_valid     = valid_q;
  (* hierconn, keep *) wire [TAG_BITS-1:0]   f_id        = id_q;
  (* hierconn, keep *) wire [7:0]            f_res       = res_q;
  (* hierconn, keep *) wire [8*WB-1:0]       f_way       = way_q;
  (* hierconn, keep *) wire [7:0]            f_leader    = leader_v;
  (* hierconn, keep *) wire [7:0]            f_hit       = hit_v;
  (* hierconn, keep *) wire [8*WB-1:0]       f_hw        = hw_v;
  (* hierconn, keep *) wire [8*HSB-1:0]      f_hs        = hs_v;
  (* hierconn, keep *) wire [8*TGW-1:0]      f_ctag      = ctag_v;
  (* hierconn, keep *) wire [CB-1:0]         f_count     = count_q;
  (* hierconn, keep *) wire [PB-1:0]         f_wr_ptr    = wr_ptr_q;
  (* hierconn, keep *) wire [PB-1:0]         f_rd_ptr    = rd_ptr_q;
  (* hierconn, keep *) wire [BTB-1:0]        f_beat      = beat_q;
  (* hierconn, keep *) wire                  f_dec_busy  = dec_busy;
  (* hierconn, keep *) wire [FIFO_DEPTH*8*IDB-1:0]    f_fifo_id;
  (* hierconn, keep *) wire [FIFO_DEPTH*8-1:0]        f_fifo_ldr;
  (* hierconn, keep *) wire [FIFO_DEPTH*TAG_BITS-1:0] f_fifo_tid;
  genvar fp;
  generate
    for (fp = 0; fp < FIFO_DEPTH; fp = fp + 1) begin : g_formal_fifo
      wire [EW-1:0] ent = fifo_mem[fp];
      assign f_fifo_id[fp*8*IDB +: 8*IDB]      = ent[E_ID +: 8*IDB];
      assign f_fifo_ldr[fp*8 +: 8]             = ent[E_LDR +: 8];
      assign f_fifo_tid[fp*TAG_BITS +: TAG_BITS] = ent[E_TAG +: TAG_BITS];
    end
  endgenerate
`endif

endmodule
