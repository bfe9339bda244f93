// tex_addr_gen: address generator of the texture unit (docs/ARCHITECTURE.md, section 10).
//
// From a fragment (pixel x, y and plane id) to the eight texel addresses of the fine and
// coarse 2x2 footprints, the bilinear weights of both levels, gamma and the LOD.
// Bit-exact reference: crates/tex_addr_gen/src/lib.rs (s1 .. s6) and unit.rs. Volume planes
// (word 13 bit 24, section 15.6) sample a bricked 3-D texture: see "Volume mode" below.
//
// Six register stages (N = 6), valid/ready handshake of section 3:
//   S1  acc_t = at*x + bt*y + ct (t = u, v, w, r) mod 2^ACC;
//       s = (dx2^2 + dy2^2) 2^F4_FRAC_BITS + f4 mod 2^S_BITS
//   S2  w = max(acc_w, 1) normalised: m (M bits from the leading one), p = msb(w) - (M-1),
//       r0 = RECIP[m below its leading one, RT bits], lod_raw = lod_k - 2 LOG2(w)
//       [+ LOG2(max(s, 1))]
//   S3  r = NR_ITERS ? (r0 * (2^(2M) - m*r0)) >> (2M-1) : r0; fine, coarse, gamma, lod
//   S4  pu = acc_u * r, pv = acc_v * r, pr = acc_r * r (P_BITS two's complement)
//   S5  level coordinates of both levels and both axes, weights, wrapped indices
//   S6  the eight texel addresses (eq. 8 grid offsets; tiled, linear or Morton); contour
//       (word 13 bit 20) and classify (word 13 bit 29, section 15.9) from the descriptor
//
// Plane table: 2^PLANE_BITS planes of 38 words, plain registers written at the rising edge
// by the configuration port (every stage reads the old contents at that edge); reset
// clears it. Only the bits a stage can use are stored (the model's decode_plane: A, B low
// COEF_BITS (words 0..5, ar and br words 33, 34), C low ACC_BITS of the word pair (words
// 6..11, cr words 35-36), lod_k low LODK_BITS, word 13 bits 29..0, f4 low S_BITS of words
// 14-15, word 16, level bases low ADDR_BITS, word 37 bits 5..0 (log2_d, wrap_r)). Words
// 38..63 are ignored. Each stage reads the table combinationally with the plane id of its
// own registers:
//   S1 plane_i (A, B, C, f4, cx2, cy2), S2 s1_plane_q (lod_k, lod_exact),
//   S3 s2_plane_q (log2_w, log2_h, volume), S5 s4_plane_q (uv_shift, log2_w/h, wrap
//   modes, volume, log2_d, wrap_r),
//   S6 s5_plane_q (level_base, layout, log2_w, log2_h, d_u, d_v, contour, classify, volume,
//   log2_d).
//
// Volume mode (section 15.6): a plane with volume = 1 has a fourth linear form acc_r
// (s1_acc_r_q .. s3_acc_r_q) and pr = acc_r * r (s4_pr_q); S3 sets fine = coarse = gamma =
// lod = 0 (u, v on level 0); S5 forms r's level-0 coordinate, the slices k0 = wrap(i_r),
// k1 = wrap(i_r + 1) (s5_ir_q), gamma from r's fraction (0 when k0 == k1), fine = k0 mod
// 16, coarse = k1 mod 16; S6 addresses the voxels (iu, iv, k0) of the fine quad and
// (iu, iv, k1) of the coarse quad, each quad with its own wrapped u, v indices from S5
// (both level 0's on a volume plane), in the bricked layout of section 15.2 from
// level_base[0]. On a 2-D plane the acc_r, pr registers carry the plane's (unused) r form,
// s5_ir_q is 0, and everything else is computed as before.
//
// Coordinate fragments (section 15.10): with coord_i = 1 the fragment brings its own u_i,
// v_i, r_i (COORD_BITS two's complement, COORD_FRAC_BITS fraction bits, level-0 texels)
// and lod_i (lod_o's format); the plane entry names the texture. S1 loads them, sign-
// extended, into s1_acc_u_q, s1_acc_v_q, s1_acc_r_q and s1_acc_w_q (the LOD) in place of the
// linear forms; S2 takes lod_raw from s1_acc_w_q (its normaliser runs on it and goes
// unused); S4 passes acc as P (no product); S5 shifts by level + COORD_FRAC_BITS - W in
// place of level + uv_shift + p - W. The flag rides in s1_coord_q .. s4_coord_q; the
// latency is the same 6 cycles, so both kinds of fragment mix freely in one stream.
//
// Arithmetic note: as in the other units every signed value is held as its two's
// complement in a vector of stated width and computed modulo 2^width with unsigned
// operators; each width below is chosen so that the true value fits, so the wrapped
// result is the exact one. Signed-by-unsigned products are formed as an unsigned product
// minus the sign correction (a = a_u - a_sign * 2^width(a)).
//
// Widths that differ from section 10.5: the wrapped indices (s5_iu_q, s5_iv_q) are 15
// bits each, not 14. The plane word's log2 fields are 4 bits, so a (garbage) plane can
// carry log2 = 15, and the model then wraps to, and addresses with, 15-bit indices.
//
// The ROMs rtl/tex_addr_gen_recip_rom.v and rtl/tex_addr_gen_log2_rom.v are generated for
// the default M, RT, L, LT (`tmu rtl-tables`); other values need regenerated ROMs.
//
// Parameter constraints (those of AddrConfig::validate, checked at elaboration below):
// 4 <= X_BITS <= 15, 8 <= COEF_BITS <= 32, COEF_BITS + X_BITS + 2 <= ACC_BITS <= 62,
// 8 <= MANT_BITS <= 30, 2 <= RECIP_TABLE_BITS <= 14 and < MANT_BITS, NR_ITERS in {0, 1},
// 2 <= LOG_TABLE_BITS <= 12, 1 <= WEIGHT_BITS, LOD_FRAC_BITS <= 12, 3 <= LOD_INT_BITS <= 8,
// 1 <= PLANE_BITS <= 6, 16 <= ADDR_BITS <= 32, 1 <= TAG_BITS <= 32, 2 <= TILE_BITS <= 4,
// WEIGHT_BITS < COORD_FRAC_BITS <= 24, COORD_FRAC_BITS + 2 <= COORD_BITS <= ACC_BITS.
// Each unit is its own top level (co-simulated and synthesised alone); linting every
// rtl/*.v in one run sees several tops, which is by design here.
/* verilator lint_off MULTITOP */
module tex_addr_gen #(
  parameter X_BITS           = 14,
  parameter COEF_BITS        = 32,
  parameter ACC_BITS         = 48,
  parameter MANT_BITS        = 24,
  parameter RECIP_TABLE_BITS = 10,
  parameter NR_ITERS         = 1,
  parameter LOG_TABLE_BITS   = 10,
  parameter WEIGHT_BITS      = 9,
  parameter LOD_INT_BITS     = 5,
  parameter LOD_FRAC_BITS    = 10,
  parameter PLANE_BITS       = 3,
  parameter ADDR_BITS        = 32,
  parameter TAG_BITS         = 15,
  parameter TILE_BITS        = 3,
  parameter COORD_BITS       = 32,
  parameter COORD_FRAC_BITS  = 16
) (
  input  wire                                  clk_i,
  input  wire                                  rst_ni,
  input  wire                                  cfg_valid_i,
  input  wire [PLANE_BITS+5:0]                 cfg_addr_i,
  input  wire [31:0]                           cfg_data_i,
  input  wire                                  in_valid_i,
  output wire                                  in_ready_o,
  input  wire [X_BITS-1:0]                     x_i,
  input  wire [X_BITS-1:0]                     y_i,
  input  wire [PLANE_BITS-1:0]                 plane_i,
  input  wire                                  coord_i,
  input  wire [COORD_BITS-1:0]                 u_i,
  input  wire [COORD_BITS-1:0]                 v_i,
  input  wire [COORD_BITS-1:0]                 r_i,
  input  wire [LOD_INT_BITS+LOD_FRAC_BITS-1:0] lod_i,
  input  wire [TAG_BITS-1:0]                   tag_i,
  output wire                                  out_valid_o,
  input  wire                                  out_ready_i,
  output wire [8*ADDR_BITS-1:0]                addr_o,
  output wire [WEIGHT_BITS-1:0]                alpha_f_o,
  output wire [WEIGHT_BITS-1:0]                beta_f_o,
  output wire [WEIGHT_BITS-1:0]                alpha_c_o,
  output wire [WEIGHT_BITS-1:0]                beta_c_o,
  output wire [LOD_FRAC_BITS-1:0]              gamma_o,
  output wire [LOD_INT_BITS+LOD_FRAC_BITS-1:0] lod_o,
  output wire [3:0]                            fine_o,
  output wire [3:0]                            coarse_o,
  output wire                                  contour_o,
  output wire                                  classify_o,
  output wire [1:0]                            layout_o,
  output wire [TAG_BITS-1:0]                   tag_o
);

  localparam X   = X_BITS;
  localparam CB  = COEF_BITS;
  localparam AB  = ACC_BITS;
  localparam M   = MANT_BITS;
  localparam RT  = RECIP_TABLE_BITS;
  localparam LT  = LOG_TABLE_BITS;
  localparam W   = WEIGHT_BITS;
  localparam L   = LOD_FRAC_BITS;
  localparam LI  = LOD_INT_BITS;
  localparam PB  = PLANE_BITS;
  localparam AW  = ADDR_BITS;
  localparam NPL = 1 << PB;        // planes

  // Derived widths (section 10.1).
  localparam PW  = AB + M + 1;     // P_BITS: products acc * r
  localparam VB  = 32 + W;         // VAL_BITS: level coordinate, 2^-W texels
  localparam F4F = 8;              // F4_FRAC_BITS: fraction bits of f4 (section 10.3)
  localparam SB  = 2*(X + 2) + 8 + F4F;  // S_BITS: exact-LOD sum
  localparam LKB = 12 + L;         // LODK_BITS
  localparam LRB = LKB + 2;        // LODR_BITS
  localparam LW  = LI + L;         // LOD width
  localparam IB  = 15;             // wrapped index (4-bit log2 fields: up to 2^15 texels)
  localparam NLV = 16;             // levels, level bases per plane
  localparam DSW = 30;             // descriptor: word 13 bits 29..0
  localparam TB  = TILE_BITS;      // tiles of 2^TB x 2^TB texels
  localparam integer TB2I = 2*TB;  // log2 of the texels of a tile
  localparam [4:0] TB2 = TB2I[4:0];
  localparam CO  = COORD_BITS;
  localparam CF  = COORD_FRAC_BITS;

  // S1: |2x - cx2| < 2^DXW (2x < 2^(X+1), cx2 < 2^16).
  localparam DXW  = (X + 1 > 16) ? X + 1 : 16;
  localparam S1SW = SB + 2*DXW + 1; // width the s sum is formed in (then cut to SB)

  // S2: w = max(acc_w, 1) < 2^(AB-1); s = max(s, 1) < 2^SB. Normalisers work on the value
  // padded with zeros at the bottom to a power of two.
  localparam WZW = AB - 1;
  localparam WEW = $clog2(WZW);    // bits of msb(w)
  localparam WPW = 1 << WEW;
  localparam SZW = SB;
  localparam SEW = $clog2(SZW);    // bits of msb(s)
  localparam SPW = 1 << SEW;
  localparam LGW = WEW + L + 1;    // LOG2(w) = (e << L) + LOG[idx] (LOG[idx] <= 2^L)
  localparam LGS = SEW + L + 1;    // LOG2(s)
  localparam WZW1 = WZW - 1;       // msb(w) = WZW1 - lz
  localparam SZW1 = SZW - 1;
  localparam [WEW-1:0] WZW_M1 = WZW1[WEW-1:0];
  localparam [SEW-1:0] SZW_M1 = SZW1[SEW-1:0];

  // S5: sh = level + uv_shift + p - W with level <= 15, uv_shift in [-128, 127],
  // p in [-(M-1), AB-1-M] within [-29, 60], W >= 1: sh in [-169, 201], 10 bits signed.
  localparam SHW = 10;
  localparam SAW = $clog2(PW);     // sh' - 1 in [0, PW-1]
  localparam XW  = ((PW > VB) ? PW : VB) + 1;  // width of q - 2^(W-1) before saturation

  localparam [SHW-1:0] W_SH    = W[SHW-1:0];
  localparam [SHW-1:0] CF_SH   = CF[SHW-1:0];
  localparam [SHW-1:0] PW_SH   = PW[SHW-1:0];
  localparam [SHW-1:0] ONE_SH  = 1;
  localparam [SAW-1:0] PW_SA   = PW[SAW-1:0];
  localparam [SAW-1:0] ONE_SA  = 1;
  localparam [XW-1:0]  ONE_XW  = 1;
  localparam [XW-1:0]  HALF_W  = ONE_XW << (W - 1);       // 2^(W-1)
  localparam [VB-1:0]  VAL_MAX = {1'b0, {(VB-1){1'b1}}};
  localparam [VB-1:0]  VAL_MIN = {1'b1, {(VB-1){1'b0}}};
  localparam           M1      = M - 1;
  localparam [7:0]     MM1     = M1[7:0];
  localparam [LW-1:0]  LOD_MAX = {1'b0, {(LW-1){1'b1}}};
  localparam [LW-1:0]  LOD_MIN = {1'b1, {(LW-1){1'b0}}};

  // Elaboration-time parameter check: an illegal combination instantiates a module that
  // does not exist, which every tool reports as an error naming the problem.
  generate
    if (X < 4 || X > 15 || CB < 8 || CB > 32 || AB < CB + X + 2 || AB > 62 ||
        M < 8 || M > 30 || RT < 2 || RT > 14 || RT >= M || NR_ITERS < 0 || NR_ITERS > 1 ||
        LT < 2 || LT > 12 || W < 1 || W > 12 || L < 1 || L > 12 || LI < 3 || LI > 8 ||
        PB < 1 || PB > 6 || AW < 16 || AW > 32 || TAG_BITS < 1 || TAG_BITS > 32 ||
        TB < 2 || TB > 4 || CF <= W || CF > 24 || CO < CF + 2 || CO > AB)
    begin : g_param_error
      tex_addr_gen_illegal_parameters_see_header_constraints u_param_error ();
    end
  endgenerate

  // Wraps a signed index v (33 bits) on an axis of 2^lw texels (WrapMode of the model):
  // mode 0 repeat, 1 mirror, 2-3 clamp.
  function [IB-1:0] wrap_idx;
    input [32:0] v;
    input [3:0]  lw;
    input [1:0]  mode;
    reg   [IB-1:0] msk;
    reg            big;
    begin
      msk = ~({IB{1'b1}} << lw);                      // 2^lw - 1
      big = (|v[31:IB]) || (v[IB-1:0] > msk);         // v > 2^lw - 1, given v >= 0
      if (mode == 2'd1)
        wrap_idx = (v[{2'b00, lw}] ? ~v[IB-1:0] : v[IB-1:0]) & msk;
      else if (mode[1])
        wrap_idx = v[32] ? {IB{1'b0}} : (big ? msk : v[IB-1:0]);
      else
        wrap_idx = v[IB-1:0] & msk;
    end
  endfunction

  // Leading-zero count and normalisation of a nonzero value, 2^j bits at a time from
  // the top: returns {lz, z << lz}. One function per width (w, s).
  function [WEW+WPW-1:0] norm_w;
    input [WPW-1:0] z;
    reg   [WPW-1:0] a;
    integer         j;
    integer         n;
    begin
      a = z;
      n = 0;
      for (j = WEW - 1; j >= 0; j = j - 1) begin
        if ((a >> (WPW - (1 << j))) == {WPW{1'b0}}) begin
          a = a << (1 << j);
          n = n + (1 << j);
        end
      end
      norm_w = {n[WEW-1:0], a};
    end
  endfunction

  function [SEW+SPW-1:0] norm_s;
    input [SPW-1:0] z;
    reg   [SPW-1:0] a;
    integer         j;
    integer         n;
    begin
      a = z;
      n = 0;
      for (j = SEW - 1; j >= 0; j = j - 1) begin
        if ((a >> (SPW - (1 << j))) == {SPW{1'b0}}) begin
          a = a << (1 << j);
          n = n + (1 << j);
        end
      end
      norm_s = {n[SEW-1:0], a};
    end
  endfunction

  // ---------------------------------------------------------------------------------
  // Handshake (section 3): bubble-collapsing enables, ready runs through all stages.
  // ---------------------------------------------------------------------------------
  reg  s1_valid_q;
  reg  s2_valid_q;
  reg  s3_valid_q;
  reg  s4_valid_q;
  reg  s5_valid_q;
  reg  s6_valid_q;
  wire en_1;
  wire en_2;
  wire en_3;
  wire en_4;
  wire en_5;
  wire en_6;

  assign en_6       = !s6_valid_q || out_ready_i;
  assign en_5       = !s5_valid_q || en_6;
  assign en_4       = !s4_valid_q || en_5;
  assign en_3       = !s3_valid_q || en_4;
  assign en_2       = !s2_valid_q || en_3;
  assign en_1       = !s1_valid_q || en_2;
  assign in_ready_o = en_1;

  // ---------------------------------------------------------------------------------
  // Plane table (section 10.2). Flat read vectors, plane pl's field at [pl*width +: width].
  // ---------------------------------------------------------------------------------
  wire [NPL*8*CB-1:0]  tab_ab;      // au, bu, av, bv, aw, bw, ar, br (field k at k*CB)
  wire [NPL*4*AB-1:0]  tab_c;       // cu, cv, cw, cr
  wire [NPL*LKB-1:0]   tab_lodk;
  wire [NPL*DSW-1:0]   tab_desc;    // word 13 bits 29..0
  wire [NPL*6-1:0]     tab_vdesc;   // word 37 bits 5..0: log2_d[3:0], wrap_r[5:4]
  wire [NPL*SB-1:0]    tab_f4;
  wire [NPL*32-1:0]    tab_cxy;     // word 16: cx2 low, cy2 high
  wire [NPL*NLV*AW-1:0] tab_base;   // level bases, low ADDR_BITS
  wire [PB-1:0]        cfg_plane;
  wire [5:0]           cfg_word;

  assign cfg_plane = cfg_addr_i[PB+5:6];
  assign cfg_word  = cfg_addr_i[5:0];

  localparam CLO = (AB > 32) ? 32 : AB;   // C bits in the low word
  localparam FLO = (SB > 32) ? 32 : SB;   // f4 bits in the low word

  genvar pl, k, lv;
  generate
    for (pl = 0; pl < NPL; pl = pl + 1) begin : g_plane
      localparam [PB-1:0] PL = pl;
      wire              wr;
      reg  [LKB-1:0]    lodk_q;
      reg  [DSW-1:0]    desc_q;
      reg  [5:0]        vdesc_q;
      reg  [31:0]       cxy_q;
      reg  [FLO-1:0]    f4_lo_q;

      assign wr = cfg_valid_i && (cfg_plane == PL);

      // Coefficients A, B: words 0..5 (k = 0..5), ar, br: words 33, 34 (k = 6, 7).
      for (k = 0; k < 8; k = k + 1) begin : g_ab
        localparam [5:0] WD = (k < 6) ? k : 27 + k;
        reg [CB-1:0] q;
        always @(posedge clk_i or negedge rst_ni) begin
          if (!rst_ni)                  q <= {CB{1'b0}};
          else if (wr && cfg_word == WD) q <= cfg_data_i[CB-1:0];
        end
        assign tab_ab[(pl*8 + k)*CB +: CB] = q;
      end

      // C: words 6 + 2k (low word) and 7 + 2k (high word), k = 0..2; cr (k = 3): 35, 36.
      for (k = 0; k < 4; k = k + 1) begin : g_c
        localparam [5:0] WLO = (k < 3) ? 6 + 2*k : 35;
        localparam [5:0] WHI = (k < 3) ? 7 + 2*k : 36;
        reg [CLO-1:0] lo_q;
        always @(posedge clk_i or negedge rst_ni) begin
          if (!rst_ni)                   lo_q <= {CLO{1'b0}};
          else if (wr && cfg_word == WLO) lo_q <= cfg_data_i[CLO-1:0];
        end
        if (AB > 32) begin : g_hi
          reg [AB-33:0] hi_q;
          always @(posedge clk_i or negedge rst_ni) begin
            if (!rst_ni)                   hi_q <= {(AB-32){1'b0}};
            else if (wr && cfg_word == WHI) hi_q <= cfg_data_i[AB-33:0];
          end
          assign tab_c[(pl*4 + k)*AB +: AB] = {hi_q, lo_q};
        end else begin : g_lo
          assign tab_c[(pl*4 + k)*AB +: AB] = lo_q;
        end
      end

      // lod_k (word 12), descriptor (13), f4 (14-15), cx2/cy2 (16), volume descriptor (37).
      always @(posedge clk_i or negedge rst_ni) begin
        if (!rst_ni) begin
          lodk_q  <= {LKB{1'b0}};
          desc_q  <= {DSW{1'b0}};
          vdesc_q <= 6'd0;
          f4_lo_q <= {FLO{1'b0}};
          cxy_q   <= 32'd0;
        end else if (wr) begin
          if (cfg_word == 6'd12) lodk_q  <= cfg_data_i[LKB-1:0];
          if (cfg_word == 6'd13) desc_q  <= cfg_data_i[DSW-1:0];
          if (cfg_word == 6'd37) vdesc_q <= cfg_data_i[5:0];
          if (cfg_word == 6'd14) f4_lo_q <= cfg_data_i[FLO-1:0];
          if (cfg_word == 6'd16) cxy_q   <= cfg_data_i;
        end
      end
      if (SB > 32) begin : g_f4_hi
        reg [SB-33:0] hi_q;
        always @(posedge clk_i or negedge rst_ni) begin
          if (!rst_ni)                      hi_q <= {(SB-32){1'b0}};
          else if (wr && cfg_word == 6'd15) hi_q <= cfg_data_i[SB-33:0];
        end
        assign tab_f4[pl*SB +: SB] = {hi_q, f4_lo_q};
      end else begin : g_f4_lo
        assign tab_f4[pl*SB +: SB] = f4_lo_q;
      end

      // Level bases: words 17..32.
      for (lv = 0; lv < NLV; lv = lv + 1) begin : g_base
        localparam [5:0] WD = 17 + lv;
        reg [AW-1:0] q;
        always @(posedge clk_i or negedge rst_ni) begin
          if (!rst_ni)                   q <= {AW{1'b0}};
          else if (wr && cfg_word == WD) q <= cfg_data_i[AW-1:0];
        end
        assign tab_base[(pl*NLV + lv)*AW +: AW] = q;
      end

      assign tab_lodk[pl*LKB +: LKB] = lodk_q;
      assign tab_desc[pl*DSW +: DSW] = desc_q;
      assign tab_vdesc[pl*6 +: 6]    = vdesc_q;
      assign tab_cxy[pl*32 +: 32]    = cxy_q;
    end
  endgenerate

  // ---------------------------------------------------------------------------------
  // Stage 1: linear forms and the exact-LOD sum (plane_i).
  // ---------------------------------------------------------------------------------
  reg  [PB-1:0]       s1_plane_q;
  reg  [TAG_BITS-1:0] s1_tag_q;
  reg  [AB-1:0]       s1_acc_u_q;
  reg  [AB-1:0]       s1_acc_v_q;
  reg  [AB-1:0]       s1_acc_w_q;
  reg  [AB-1:0]       s1_acc_r_q;
  reg  [SB-1:0]       s1_s_q;
  reg                 s1_coord_q;
  wire [4*AB-1:0]     s1_acc_d;     // u, v, w, r: the linear forms
  wire [4*AB-1:0]     s1_cin_d;     // u, v, lod, r of a coordinate fragment, sign-extended
  wire [SB-1:0]       s1_s_d;

  wire [8*CB-1:0]     s1_ab;
  wire [4*AB-1:0]     s1_c;
  wire [SB-1:0]       s1_f4;
  wire [31:0]         s1_cxy;

  assign s1_ab  = tab_ab[plane_i*8*CB +: 8*CB];
  assign s1_c   = tab_c[plane_i*4*AB +: 4*AB];
  assign s1_f4  = tab_f4[plane_i*SB +: SB];
  assign s1_cxy = tab_cxy[plane_i*32 +: 32];

  generate
    for (k = 0; k < 4; k = k + 1) begin : g_s1_lin
      wire [CB-1:0]   a;
      wire [CB-1:0]   b;
      wire [CB+X-1:0] pa;     // unsigned a * x
      wire [CB+X-1:0] pb;     // unsigned b * y
      wire [AB-1:0]   corr;   // a_sign * x * 2^CB + b_sign * y * 2^CB
      assign a    = s1_ab[(2*k)*CB +: CB];
      assign b    = s1_ab[(2*k+1)*CB +: CB];
      assign pa   = {{X{1'b0}}, a} * {{CB{1'b0}}, x_i};
      assign pb   = {{X{1'b0}}, b} * {{CB{1'b0}}, y_i};
      assign corr = (a[CB-1] ? {{(AB-CB-X){1'b0}}, x_i, {CB{1'b0}}} : {AB{1'b0}})
                  + (b[CB-1] ? {{(AB-CB-X){1'b0}}, y_i, {CB{1'b0}}} : {AB{1'b0}});
      assign s1_acc_d[k*AB +: AB] = {{(AB-CB-X){1'b0}}, pa} + {{(AB-CB-X){1'b0}}, pb}
                                  + s1_c[k*AB +: AB] - corr;
    end
  endgenerate

  wire [DXW:0]     s1_dx;      // 2x - cx2, two's complement
  wire [DXW:0]     s1_dy;      // 2y - cy2
  wire [DXW:0]     s1_adx;     // |dx| (top bit always 0)
  wire [DXW:0]     s1_ady;
  wire [2*DXW-1:0] s1_sqx;
  wire [2*DXW-1:0] s1_sqy;
  wire [2*DXW:0]   s1_d2;      // dx2^2 + dy2^2
  wire [S1SW-1:0]  s1_sum;

  assign s1_dx  = {{(DXW-X){1'b0}}, x_i, 1'b0} - {{(DXW-15){1'b0}}, s1_cxy[15:0]};
  assign s1_dy  = {{(DXW-X){1'b0}}, y_i, 1'b0} - {{(DXW-15){1'b0}}, s1_cxy[31:16]};
  assign s1_adx = s1_dx[DXW] ? {(DXW+1){1'b0}} - s1_dx : s1_dx;
  assign s1_ady = s1_dy[DXW] ? {(DXW+1){1'b0}} - s1_dy : s1_dy;
  assign s1_sqx = {{DXW{1'b0}}, s1_adx[DXW-1:0]} * {{DXW{1'b0}}, s1_adx[DXW-1:0]};
  assign s1_sqy = {{DXW{1'b0}}, s1_ady[DXW-1:0]} * {{DXW{1'b0}}, s1_ady[DXW-1:0]};
  assign s1_d2  = {1'b0, s1_sqx} + {1'b0, s1_sqy};
  assign s1_sum = {{(SB-F4F){1'b0}}, s1_d2, {F4F{1'b0}}} + {{(2*DXW+1){1'b0}}, s1_f4};
  assign s1_s_d = s1_sum[SB-1:0];

  assign s1_cin_d = {{{(AB-CO){r_i[CO-1]}}, r_i}, {{(AB-LW){lod_i[LW-1]}}, lod_i},
                     {{(AB-CO){v_i[CO-1]}}, v_i}, {{(AB-CO){u_i[CO-1]}}, u_i}};

  wire unused_s1;   // |dx| < 2^DXW; the sum is taken modulo 2^S_BITS
  assign unused_s1 = ^{s1_adx[DXW], s1_ady[DXW], s1_sum[S1SW-1:SB]};

  always @(posedge clk_i or negedge rst_ni) begin
    if (!rst_ni) begin
      s1_valid_q <= 1'b0;
      s1_plane_q <= {PB{1'b0}};
      s1_tag_q   <= {TAG_BITS{1'b0}};
      s1_acc_u_q <= {AB{1'b0}};
      s1_acc_v_q <= {AB{1'b0}};
      s1_acc_w_q <= {AB{1'b0}};
      s1_acc_r_q <= {AB{1'b0}};
      s1_s_q     <= {SB{1'b0}};
      s1_coord_q <= 1'b0;
    end else if (en_1) begin
      s1_valid_q <= in_valid_i;
      s1_plane_q <= plane_i;
      s1_tag_q   <= tag_i;
      s1_acc_u_q <= coord_i ? s1_cin_d[0*AB +: AB] : s1_acc_d[0*AB +: AB];
      s1_acc_v_q <= coord_i ? s1_cin_d[1*AB +: AB] : s1_acc_d[1*AB +: AB];
      s1_acc_w_q <= coord_i ? s1_cin_d[2*AB +: AB] : s1_acc_d[2*AB +: AB];
      s1_acc_r_q <= coord_i ? s1_cin_d[3*AB +: AB] : s1_acc_d[3*AB +: AB];
      s1_s_q     <= s1_s_d;
      s1_coord_q <= coord_i;
    end
  end

  // ---------------------------------------------------------------------------------
  // Stage 2: normalise w, reciprocal seed, LOD sum (s1_plane_q).
  // ---------------------------------------------------------------------------------
  reg  [PB-1:0]       s2_plane_q;
  reg  [TAG_BITS-1:0] s2_tag_q;
  reg  [AB-1:0]       s2_acc_u_q;
  reg  [AB-1:0]       s2_acc_v_q;
  reg  [AB-1:0]       s2_acc_r_q;
  reg  [M-1:0]        s2_m_q;
  reg  [M-1:0]        s2_r0_q;
  reg  [7:0]          s2_p_q;
  reg  [LRB-1:0]      s2_lod_raw_q;
  reg                 s2_coord_q;

  wire [WZW-1:0]      s2_w;         // max(acc_w, 1)
  wire [SZW-1:0]      s2_s;         // max(s, 1)
  wire [WPW-1:0]      s2_wpad;      // w padded with zeros below to a power of two
  wire [SPW-1:0]      s2_spad;
  wire [WEW-1:0]      s2_wlz;       // leading zeros of w in WZW bits
  wire [SEW-1:0]      s2_slz;
  wire [WPW-1:0]      s2_wnorm;     // w << lz, padded: leading one at the top
  wire [SPW-1:0]      s2_snorm;
  wire [WEW-1:0]      s2_we;        // msb(w)
  wire [SEW-1:0]      s2_se;        // msb(s)
  wire [M-1:0]        s2_m;
  wire [RT-1:0]       s2_ridx;
  wire [M-1:0]        s2_r0;
  wire [LT-1:0]       s2_wlidx;
  wire [LT-1:0]       s2_slidx;
  wire [L:0]          s2_wlog;      // LOG[idx] of w
  wire [L:0]          s2_slog;
  wire [LGW-1:0]      s2_log2w;     // LOG2(w)
  wire [LGS-1:0]      s2_log2s;     // LOG2(s)
  wire [LKB-1:0]      s2_lodk;
  wire                s2_exact;
  wire [LRB-1:0]      s2_lod_raw_d;
  wire [7:0]          s2_p_d;

  assign s2_w = (!s1_acc_w_q[AB-1] && (|s1_acc_w_q[AB-2:0])) ? s1_acc_w_q[AB-2:0]
                                                              : {{(WZW-1){1'b0}}, 1'b1};
  assign s2_s = (|s1_s_q) ? s1_s_q : {{(SZW-1){1'b0}}, 1'b1};

  generate
    if (WPW > WZW) begin : g_wpad
      assign s2_wpad = {s2_w, {(WPW-WZW){1'b0}}};
    end else begin : g_wnopad
      assign s2_wpad = s2_w;
    end
    if (SPW > SZW) begin : g_spad
      assign s2_spad = {s2_s, {(SPW-SZW){1'b0}}};
    end else begin : g_snopad
      assign s2_spad = s2_s;
    end
  endgenerate

  assign {s2_wlz, s2_wnorm} = norm_w(s2_wpad);
  assign {s2_slz, s2_snorm} = norm_s(s2_spad);
  assign s2_we = WZW_M1 - s2_wlz;
  assign s2_se = SZW_M1 - s2_slz;

  // m: the M bits of w from its leading one down (zeros shifted in below w's LSB).
  generate
    if (WPW >= M) begin : g_m
      assign s2_m = s2_wnorm[WPW-1 -: M];
    end else begin : g_m_pad
      assign s2_m = {s2_wnorm, {(M-WPW){1'b0}}};
    end
  endgenerate

  assign s2_ridx  = s2_m[M-2 -: RT];
  assign s2_wlidx = s2_wnorm[WPW-2 -: LT];
  assign s2_slidx = s2_snorm[SPW-2 -: LT];

  tex_addr_gen_recip_rom u_recip_rom (
    .idx_i(s2_ridx),
    .val_o(s2_r0)
  );

  tex_addr_gen_log2_rom u_log2_w_rom (
    .idx_i(s2_wlidx),
    .val_o(s2_wlog)
  );

  tex_addr_gen_log2_rom u_log2_s_rom (
    .idx_i(s2_slidx),
    .val_o(s2_slog)
  );

  assign s2_log2w = {1'b0, s2_we, {L{1'b0}}} + {{WEW{1'b0}}, s2_wlog};
  assign s2_log2s = {1'b0, s2_se, {L{1'b0}}} + {{SEW{1'b0}}, s2_slog};
  assign s2_lodk  = tab_lodk[s1_plane_q*LKB +: LKB];
  assign s2_exact = tab_desc[s1_plane_q*DSW + 21];

  // |lod_k| <= 2^(11+L), 2 LOG2(w) < 2^(7+L), LOG2(s) < 2^(6+L): the sum fits LODK_BITS + 1
  // bits, so the saturation to LODR_BITS never acts and the modular sum is exact.
  assign s2_lod_raw_d = {{(LRB-LKB){s2_lodk[LKB-1]}}, s2_lodk}
                      - {{(LRB-LGW-1){1'b0}}, s2_log2w, 1'b0}
                      + (s2_exact ? {{(LRB-LGS){1'b0}}, s2_log2s} : {LRB{1'b0}});
  assign s2_p_d = {{(8-WEW){1'b0}}, s2_we} - MM1;

  // Bits of the normalised w below m and its log index; the leading one of s.
  localparam WUSE = (M > LT + 1) ? M : LT + 1;
  generate
    if (WPW > WUSE) begin : g_wunused
      wire unused_wnorm;
      assign unused_wnorm = ^s2_wnorm[WPW-WUSE-1:0];
    end
  endgenerate
  wire unused_snorm;
  assign unused_snorm = ^{s2_snorm[SPW-1], s2_snorm[SPW-LT-2:0]};

  always @(posedge clk_i or negedge rst_ni) begin
    if (!rst_ni) begin
      s2_valid_q   <= 1'b0;
      s2_plane_q   <= {PB{1'b0}};
      s2_tag_q     <= {TAG_BITS{1'b0}};
      s2_acc_u_q   <= {AB{1'b0}};
      s2_acc_v_q   <= {AB{1'b0}};
      s2_acc_r_q   <= {AB{1'b0}};
      s2_m_q       <= {M{1'b0}};
      s2_r0_q      <= {M{1'b0}};
      s2_p_q       <= 8'd0;
      s2_lod_raw_q <= {LRB{1'b0}};
      s2_coord_q   <= 1'b0;
    end else if (en_2) begin
      s2_valid_q   <= s1_valid_q;
      s2_plane_q   <= s1_plane_q;
      s2_tag_q     <= s1_tag_q;
      s2_acc_u_q   <= s1_acc_u_q;
      s2_acc_v_q   <= s1_acc_v_q;
      s2_acc_r_q   <= s1_acc_r_q;
      s2_m_q       <= s2_m;
      s2_r0_q      <= s2_r0;
      s2_p_q       <= s2_p_d;
      s2_lod_raw_q <= s1_coord_q ? s1_acc_w_q[LRB-1:0] : s2_lod_raw_d;
      s2_coord_q   <= s1_coord_q;
    end
  end

  // ---------------------------------------------------------------------------------
  // Stage 3: Newton-Raphson step, level selection (s2_plane_q).
  // ---------------------------------------------------------------------------------
  reg  [PB-1:0]       s3_plane_q;
  reg  [TAG_BITS-1:0] s3_tag_q;
  reg  [AB-1:0]       s3_acc_u_q;
  reg  [AB-1:0]       s3_acc_v_q;
  reg  [AB-1:0]       s3_acc_r_q;
  reg  [M:0]          s3_r_q;
  reg  [7:0]          s3_p_q;
  reg  [3:0]          s3_fine_q;
  reg  [3:0]          s3_coarse_q;
  reg  [L-1:0]        s3_gamma_q;
  reg  [LW-1:0]       s3_lod_q;
  reg                 s3_coord_q;
  wire [M:0]          s3_r_d;
  wire [3:0]          s3_fine_d;
  wire [3:0]          s3_coarse_d;
  wire [L-1:0]        s3_gamma_d;
  wire [LW-1:0]       s3_lod_d;

  generate
    if (NR_ITERS == 1) begin : g_nr
      // m, r0 in [2^(M-1), 2^M): 0 < m*r0 < 2^(2M), so 2^(2M) - m*r0 fits 2M bits and
      // r = r0 * e >> (2M-1) <= 2^M fits M + 1 bits.
      wire [2*M-1:0] t;
      wire [2*M-1:0] e;
      wire [3*M-1:0] pr;
      assign t      = {{M{1'b0}}, s2_m_q} * {{M{1'b0}}, s2_r0_q};
      assign e      = {2*M{1'b0}} - t;
      assign pr     = {{2*M{1'b0}}, s2_r0_q} * {{M{1'b0}}, e};
      assign s3_r_d = pr[3*M-1:2*M-1];
      wire unused_pr;  // truncated by the shift
      assign unused_pr = ^pr[2*M-2:0];
    end else begin : g_no_nr
      assign s3_r_d = {1'b0, s2_r0_q};
      wire unused_m;   // m only feeds the Newton step
      assign unused_m = ^s2_m_q;
    end
  endgenerate

  wire [DSW-1:0]   s3_desc;
  wire [3:0]       s3_last;      // max(log2_w, log2_h)
  wire             s3_mag;       // lod_raw < 0
  wire [LRB-L-1:0] s3_int;       // lod_raw >> L
  wire             s3_int_gt;    // int > last (given int >= 0)
  wire             s3_top;       // fine == last
  wire             s3_lod_ok;    // lod_raw fits LI + L bits
  wire             s3_vol;       // volume plane: level 0, no gamma, lod 0 (15.6)

  assign s3_desc     = tab_desc[s2_plane_q*DSW +: DSW];
  assign s3_last     = (s3_desc[11:8] > s3_desc[15:12]) ? s3_desc[11:8] : s3_desc[15:12];
  assign s3_mag      = s2_lod_raw_q[LRB-1];
  assign s3_int      = s2_lod_raw_q[LRB-1:L];
  assign s3_int_gt   = (|s3_int[LRB-L-1:4]) || (s3_int[3:0] > s3_last);
  assign s3_fine_d   = s3_mag ? 4'd0 : (s3_int_gt ? s3_last : s3_int[3:0]);
  assign s3_top      = (s3_fine_d == s3_last);
  assign s3_coarse_d = s3_top ? s3_fine_d : s3_fine_d + 4'd1;
  assign s3_gamma_d  = (s3_mag || s3_top) ? {L{1'b0}} : s2_lod_raw_q[L-1:0];
  assign s3_lod_ok   = (&s2_lod_raw_q[LRB-1:LW-1]) || !(|s2_lod_raw_q[LRB-1:LW-1]);
  assign s3_lod_d    = s3_lod_ok ? s2_lod_raw_q[LW-1:0] : (s3_mag ? LOD_MIN : LOD_MAX);
  assign s3_vol      = s3_desc[24];

  wire unused_s3;   // descriptor fields read by later stages from their own plane
  assign unused_s3 = ^{s3_desc[DSW-1:25], s3_desc[23:16], s3_desc[7:0]};

  always @(posedge clk_i or negedge rst_ni) begin
    if (!rst_ni) begin
      s3_valid_q  <= 1'b0;
      s3_plane_q  <= {PB{1'b0}};
      s3_tag_q    <= {TAG_BITS{1'b0}};
      s3_acc_u_q  <= {AB{1'b0}};
      s3_acc_v_q  <= {AB{1'b0}};
      s3_acc_r_q  <= {AB{1'b0}};
      s3_r_q      <= {(M+1){1'b0}};
      s3_p_q      <= 8'd0;
      s3_fine_q   <= 4'd0;
      s3_coarse_q <= 4'd0;
      s3_gamma_q  <= {L{1'b0}};
      s3_lod_q    <= {LW{1'b0}};
      s3_coord_q  <= 1'b0;
    end else if (en_3) begin
      s3_valid_q  <= s2_valid_q;
      s3_plane_q  <= s2_plane_q;
      s3_tag_q    <= s2_tag_q;
      s3_acc_u_q  <= s2_acc_u_q;
      s3_acc_v_q  <= s2_acc_v_q;
      s3_acc_r_q  <= s2_acc_r_q;
      s3_r_q      <= s3_r_d;
      s3_p_q      <= s2_p_q;
      s3_fine_q   <= s3_vol ? 4'd0 : s3_fine_d;
      s3_coarse_q <= s3_vol ? 4'd0 : s3_coarse_d;
      s3_gamma_q  <= s3_vol ? {L{1'b0}} : s3_gamma_d;
      s3_lod_q    <= s3_vol ? {LW{1'b0}} : s3_lod_d;
      s3_coord_q  <= s2_coord_q;
    end
  end

  // ---------------------------------------------------------------------------------
  // Stage 4: pu = acc_u * r, pv = acc_v * r, pr = acc_r * r (signed ACC x unsigned M+1,
  // exact in P_BITS); a coordinate fragment's P is its acc, sign-extended (no product).
  // ---------------------------------------------------------------------------------
  reg  [PB-1:0]       s4_plane_q;
  reg  [TAG_BITS-1:0] s4_tag_q;
  reg  [PW-1:0]       s4_pu_q;
  reg  [PW-1:0]       s4_pv_q;
  reg  [PW-1:0]       s4_pr_q;
  reg  [7:0]          s4_p_q;
  reg  [3:0]          s4_fine_q;
  reg  [3:0]          s4_coarse_q;
  reg  [L-1:0]        s4_gamma_q;
  reg  [LW-1:0]       s4_lod_q;
  reg                 s4_coord_q;
  wire [PW-1:0]       s4_pu_d;
  wire [PW-1:0]       s4_pv_d;
  wire [PW-1:0]       s4_pr_d;

  assign s4_pu_d = {{(M+1){1'b0}}, s3_acc_u_q} * {{AB{1'b0}}, s3_r_q}
                 - (s3_acc_u_q[AB-1] ? {s3_r_q, {AB{1'b0}}} : {PW{1'b0}});
  assign s4_pv_d = {{(M+1){1'b0}}, s3_acc_v_q} * {{AB{1'b0}}, s3_r_q}
                 - (s3_acc_v_q[AB-1] ? {s3_r_q, {AB{1'b0}}} : {PW{1'b0}});
  assign s4_pr_d = {{(M+1){1'b0}}, s3_acc_r_q} * {{AB{1'b0}}, s3_r_q}
                 - (s3_acc_r_q[AB-1] ? {s3_r_q, {AB{1'b0}}} : {PW{1'b0}});

  always @(posedge clk_i or negedge rst_ni) begin
    if (!rst_ni) begin
      s4_valid_q  <= 1'b0;
      s4_plane_q  <= {PB{1'b0}};
      s4_tag_q    <= {TAG_BITS{1'b0}};
      s4_pu_q     <= {PW{1'b0}};
      s4_pv_q     <= {PW{1'b0}};
      s4_pr_q     <= {PW{1'b0}};
      s4_p_q      <= 8'd0;
      s4_fine_q   <= 4'd0;
      s4_coarse_q <= 4'd0;
      s4_gamma_q  <= {L{1'b0}};
      s4_lod_q    <= {LW{1'b0}};
      s4_coord_q  <= 1'b0;
    end else if (en_4) begin
      s4_valid_q  <= s3_valid_q;
      s4_plane_q  <= s3_plane_q;
      s4_tag_q    <= s3_tag_q;
      s4_pu_q     <= s3_coord_q ? {{(M+1){s3_acc_u_q[AB-1]}}, s3_acc_u_q} : s4_pu_d;
      s4_pv_q     <= s3_coord_q ? {{(M+1){s3_acc_v_q[AB-1]}}, s3_acc_v_q} : s4_pv_d;
      s4_pr_q     <= s3_coord_q ? {{(M+1){s3_acc_r_q[AB-1]}}, s3_acc_r_q} : s4_pr_d;
      s4_p_q      <= s3_p_q;
      s4_fine_q   <= s3_fine_q;
      s4_coarse_q <= s3_coarse_q;
      s4_gamma_q  <= s3_gamma_q;
      s4_lod_q    <= s3_lod_q;
      s4_coord_q  <= s3_coord_q;
    end
  end

  // ---------------------------------------------------------------------------------
  // Stage 5: level coordinates, weights, wrap (s4_plane_q).
  // val = sh < 1 ? (P >= 0 ? VAL_MAX : VAL_MIN)
  //             : sat_VAL((P + 2^(sh'-1) - 2^(sh'+W-1)) >> sh'),  sh' = min(sh, P_BITS),
  // formed as ((asr(P, sh'-1) + 1) >> 1) - 2^(W-1), the same value:
  // floor((P + 2^(s-1)) / 2^s) = floor((floor(P / 2^(s-1)) + 1) / 2).
  // A volume plane (15.6) also forms r's coordinate in 2^-W slices with the level-0 shift
  // sh = uv_shift + p - W, the slices k0 = wrap(i_r), k1 = wrap(i_r + 1) on 2^log2_d slices
  // with wrap_r (s5_ir_q: k0 low, k1 high), gamma = k0 == k1 ? 0 : (f_r << L) >> W,
  // fine = k0 mod 16, coarse = k1 mod 16; on a 2-D plane s5_ir_q loads 0.
  // ---------------------------------------------------------------------------------

  // The level coordinate val of a product P at shift sh (both two's complement), the
  // formula above, for r (level 0): the same steps as g_s5_lvl's sh_sat, shm1, amt and
  // g_ax's t1, t2, v, v_ok, val for u and v (keep the two in step).
  function [VB-1:0] level_coord;
    input [PW-1:0]  pw;
    input [SHW-1:0] sh;
    reg             sh_sat;   // sh < 1
    reg   [SAW-1:0] amt;      // min(sh, P_BITS) - 1, < P_BITS <= 2^SAW when used: its
                              // low SAW bits are those of the operands' difference
    reg             neg;
    reg   [PW-1:0]  t1;       // asr(P, sh' - 1)
    reg   [PW-1:0]  t2;       // t1 + 1
    reg   [XW-1:0]  v;        // (t2 >> 1) - 2^(W-1), sign-extended
    reg             v_ok;     // v fits VAL_BITS
    begin
      sh_sat = sh[SHW-1] || (sh == {SHW{1'b0}});
      amt    = ((sh > PW_SH) ? PW_SA : sh[SAW-1:0]) - ONE_SA;
      neg    = pw[PW-1];
      t1     = ((pw ^ {PW{neg}}) >> amt) ^ {PW{neg}};
      t2     = t1 + {{(PW-1){1'b0}}, 1'b1};
      v      = {{(XW-PW+1){t2[PW-1]}}, t2[PW-1:1]} - HALF_W;
      v_ok   = (&v[XW-1:VB-1]) || !(|v[XW-1:VB-1]);
      level_coord = sh_sat ? (neg ? VAL_MIN : VAL_MAX)
                           : (v_ok ? v[VB-1:0] : (v[XW-1] ? VAL_MIN : VAL_MAX));
    end
  endfunction

  reg  [PB-1:0]       s5_plane_q;
  reg  [TAG_BITS-1:0] s5_tag_q;
  reg  [3:0]          s5_fine_q;
  reg  [3:0]          s5_coarse_q;
  reg  [L-1:0]        s5_gamma_q;
  reg  [LW-1:0]       s5_lod_q;
  reg  [4*IB-1:0]     s5_iu_q;      // fine i, fine i+1, coarse i, coarse i+1
  reg  [4*IB-1:0]     s5_iv_q;
  reg  [2*IB-1:0]     s5_ir_q;      // volume slices: k0, k1
  reg  [W-1:0]        s5_alpha_f_q;
  reg  [W-1:0]        s5_beta_f_q;
  reg  [W-1:0]        s5_alpha_c_q;
  reg  [W-1:0]        s5_beta_c_q;
  wire [4*IB-1:0]     s5_iu_d;
  wire [4*IB-1:0]     s5_iv_d;
  wire [4*W-1:0]      s5_frac_d;    // (level*2 + axis)*W: alpha_f, beta_f, alpha_c, beta_c

  wire [DSW-1:0]      s5_desc;
  wire [5:0]          s5_vdesc;
  wire                s5_vol;
  wire [SHW-1:0]      s5_exp;       // uv_shift + p, or COORD_FRAC_BITS (coordinate fragment)
  assign s5_exp   = s4_coord_q ? CF_SH
                  : {{(SHW-8){s5_desc[7]}}, s5_desc[7:0]} + {{(SHW-8){s4_p_q[7]}}, s4_p_q};
  assign s5_desc  = tab_desc[s4_plane_q*DSW +: DSW];
  assign s5_vdesc = tab_vdesc[s4_plane_q*6 +: 6];
  assign s5_vol   = s5_desc[24];

  wire unused_s5;   // descriptor fields of other stages
  assign unused_s5 = ^{s5_desc[DSW-1:25], s5_desc[23:20]};

  genvar lvl, ax;
  generate
    for (lvl = 0; lvl < 2; lvl = lvl + 1) begin : g_s5_lvl
      wire [3:0]     level;
      wire [SHW-1:0] sh;        // level + uv_shift + p - W (coordinate: level + CF - W)
      wire           sh_sat;    // sh < 1
      wire [SHW-1:0] shm1;      // min(sh, P_BITS) - 1
      wire [SAW-1:0] amt;
      assign level  = (lvl == 0) ? s4_fine_q : s4_coarse_q;
      assign sh     = {{(SHW-4){1'b0}}, level} + s5_exp - W_SH;
      assign sh_sat = sh[SHW-1] || (sh == {SHW{1'b0}});
      assign shm1   = ((sh > PW_SH) ? PW_SH : sh) - ONE_SH;
      assign amt    = shm1[SAW-1:0];
      wire unused_shm1;   // shm1 < P_BITS <= 2^SAW when used
      assign unused_shm1 = ^shm1[SHW-1:SAW];

      for (ax = 0; ax < 2; ax = ax + 1) begin : g_ax
        wire [PW-1:0]  pw;
        wire           neg;
        wire [PW-1:0]  t1;      // asr(P, sh' - 1)
        wire [PW-1:0]  t2;      // t1 + 1
        wire [XW-1:0]  v;       // (t2 >> 1) - 2^(W-1), sign-extended
        wire           v_ok;    // v fits VAL_BITS
        wire [VB-1:0]  val;
        wire [3:0]     log2;
        wire [3:0]     lw;      // max(log2 - level, 0)
        wire [1:0]     mode;
        wire [32:0]    i0;      // val >> W, sign-extended
        wire [32:0]    i1;      // i0 + 1
        assign pw   = (ax == 0) ? s4_pu_q : s4_pv_q;
        assign neg  = pw[PW-1];
        assign t1   = ((pw ^ {PW{neg}}) >> amt) ^ {PW{neg}};
        assign t2   = t1 + {{(PW-1){1'b0}}, 1'b1};
        assign v    = {{(XW-PW+1){t2[PW-1]}}, t2[PW-1:1]} - HALF_W;
        assign v_ok = (&v[XW-1:VB-1]) || !(|v[XW-1:VB-1]);
        assign val  = sh_sat ? (neg ? VAL_MIN : VAL_MAX)
                             : (v_ok ? v[VB-1:0] : (v[XW-1] ? VAL_MIN : VAL_MAX));
        assign log2 = (ax == 0) ? s5_desc[11:8] : s5_desc[15:12];
        assign mode = (ax == 0) ? s5_desc[17:16] : s5_desc[19:18];
        assign lw   = (log2 > level) ? log2 - level : 4'd0;
        assign i0   = {val[VB-1], val[VB-1:W]};
        assign i1   = i0 + 33'd1;
        assign s5_frac_d[(lvl*2 + ax)*W +: W] = val[W-1:0];
        if (ax == 0) begin : g_u
          assign s5_iu_d[(2*lvl)*IB +: IB]   = wrap_idx(i0, lw, mode);
          assign s5_iu_d[(2*lvl+1)*IB +: IB] = wrap_idx(i1, lw, mode);
        end else begin : g_v
          assign s5_iv_d[(2*lvl)*IB +: IB]   = wrap_idx(i0, lw, mode);
          assign s5_iv_d[(2*lvl+1)*IB +: IB] = wrap_idx(i1, lw, mode);
        end
        wire unused_t2;     // the rounding bit
        assign unused_t2 = t2[0];
      end
    end
  endgenerate

  // r on a volume plane: level 0, axis of 2^log2_d slices.
  wire [SHW-1:0]   s5_sh0;      // uv_shift + p - W (coordinate: CF - W)
  wire [VB-1:0]    s5_val_r;
  wire [32:0]      s5_i0_r;     // val_r >> W, sign-extended
  wire [32:0]      s5_i1_r;
  wire [W-1:0]     s5_f_r;
  wire [IB-1:0]    s5_k0;
  wire [IB-1:0]    s5_k1;
  wire [W+L-1:0]   s5_fsh;      // (f_r << L) >> W (< 2^L)
  wire [L-1:0]     s5_gamma_r;
  wire [2*IB-1:0]  s5_ir_d;
  assign s5_sh0     = s5_exp - W_SH;
  assign s5_val_r   = level_coord(s4_pr_q, s5_sh0);
  assign s5_i0_r    = {s5_val_r[VB-1], s5_val_r[VB-1:W]};
  assign s5_i1_r    = s5_i0_r + 33'd1;
  assign s5_f_r     = s5_val_r[W-1:0];
  assign s5_k0      = wrap_idx(s5_i0_r, s5_vdesc[3:0], s5_vdesc[5:4]);
  assign s5_k1      = wrap_idx(s5_i1_r, s5_vdesc[3:0], s5_vdesc[5:4]);
  assign s5_fsh     = {s5_f_r, {L{1'b0}}} >> W;
  assign s5_gamma_r = (s5_k0 == s5_k1) ? {L{1'b0}} : s5_fsh[L-1:0];
  assign s5_ir_d    = s5_vol ? {s5_k1, s5_k0} : {2*IB{1'b0}};

  wire unused_s5_r;   // (f_r << L) >> W < 2^L
  assign unused_s5_r = ^s5_fsh[W+L-1:L];

  always @(posedge clk_i or negedge rst_ni) begin
    if (!rst_ni) begin
      s5_valid_q   <= 1'b0;
      s5_plane_q   <= {PB{1'b0}};
      s5_tag_q     <= {TAG_BITS{1'b0}};
      s5_fine_q    <= 4'd0;
      s5_coarse_q  <= 4'd0;
      s5_gamma_q   <= {L{1'b0}};
      s5_lod_q     <= {LW{1'b0}};
      s5_iu_q      <= {4*IB{1'b0}};
      s5_iv_q      <= {4*IB{1'b0}};
      s5_ir_q      <= {2*IB{1'b0}};
      s5_alpha_f_q <= {W{1'b0}};
      s5_beta_f_q  <= {W{1'b0}};
      s5_alpha_c_q <= {W{1'b0}};
      s5_beta_c_q  <= {W{1'b0}};
    end else if (en_5) begin
      s5_valid_q   <= s4_valid_q;
      s5_plane_q   <= s4_plane_q;
      s5_tag_q     <= s4_tag_q;
      s5_fine_q    <= s5_vol ? s5_k0[3:0] : s4_fine_q;
      s5_coarse_q  <= s5_vol ? s5_k1[3:0] : s4_coarse_q;
      s5_gamma_q   <= s5_vol ? s5_gamma_r : s4_gamma_q;
      s5_lod_q     <= s4_lod_q;
      s5_iu_q      <= s5_iu_d;
      s5_iv_q      <= s5_iv_d;
      s5_ir_q      <= s5_ir_d;
      s5_alpha_f_q <= s5_frac_d[0*W +: W];
      s5_beta_f_q  <= s5_frac_d[1*W +: W];
      s5_alpha_c_q <= s5_frac_d[2*W +: W];
      s5_beta_c_q  <= s5_frac_d[3*W +: W];
    end
  end

  // ---------------------------------------------------------------------------------
  // Stage 6: texel addresses (s5_plane_q), modulo 2^ADDR_BITS. Eq. 8's grid offsets first
  // move each index to its storage position, su = (iu - (d_u >> level)) mod 2^lw (the same
  // for v with lh), then
  //   tiled  off = ((((sv >> T) << max(lw-T, 0)) + (su >> T)) << 2T) + ((sv mod 2^T) << T)
  //                + (su mod 2^T), T = TILE_BITS
  //   linear off = (sv << lw) + su
  //   Morton off = (ilv(su, sv) mod 2^(2n)) | (((su | sv) >> n) << 2n), n = min(lw, lh)
  // tiled and linear split as row(sv) + col(su). The indices come from stage 5, which may
  // have seen other plane contents (a plane rewritten in flight): the mod 2^lw keeps
  // every index inside its level.
  // A volume plane (15.6) instead addresses texel k of quad q (0 fine, 1 coarse) at voxel
  // (x, y, z) = (iu[k & 1], iv[k >> 1], q ? k1 : k0) of the quad's indices (level 0 on a
  // volume plane) in the bricked layout of 15.2: level_base[0] + brick_off(x, y, z), no
  // grid offsets (brick_off below).
  // ---------------------------------------------------------------------------------
  localparam OW = (AW > 2*IB) ? AW : 2*IB;   // Morton offset width

  // Bricked layout (15.2, 15.6): the half-brick's bits per axis, HB = [(2T+2)/3,
  // (2T+1)/3, 2T/3] for (x, y, zp).
  localparam integer HBXI = (2*TB + 2) / 3;
  localparam integer HBYI = (2*TB + 1) / 3;
  localparam integer HBZI = (2*TB) / 3;
  localparam integer HBZ1I = HBZI + 1;
  localparam [3:0] HBX  = HBXI[3:0];
  localparam [3:0] HBY  = HBYI[3:0];
  localparam [3:0] HBZ1 = HBZ1I[3:0];   // hb_z + 1: z bits below the brick coordinate

  // Bit interleave: u in the even bits, v in the odd bits.
  function [2*IB-1:0] ilv;
    input [IB-1:0] u;
    input [IB-1:0] v;
    integer b;
    begin
      for (b = 0; b < IB; b = b + 1) begin
        ilv[2*b]     = u[b];
        ilv[2*b + 1] = v[b];
      end
    end
  endfunction

  // Variable-width 3-D Morton interleave of the brick coordinates (bx, by, bz) with
  // (nx, ny, nz) bits: bit i of each axis in turn, i = 0, 1, ..., axes x, y, z, an axis
  // only while i < n_axis. Built in three phases (the 2-D Morton's idea, section 10.3):
  // below the smallest n all three axes interleave (3 bits a level), up to the middle n
  // the two others (2 bits a level, in x, y, z order), above it the largest alone. Each
  // coordinate is first cut to its n bits, so an axis that has run out adds zeros.
  function [63:0] morton3;
    input [IB-1:0] bx;
    input [IB-1:0] by;
    input [IB-1:0] bz;
    input [3:0]    nx;
    input [3:0]    ny;
    input [3:0]    nz;
    reg   [IB-1:0] mx;
    reg   [IB-1:0] my;
    reg   [IB-1:0] mz;
    reg   [IB-1:0] pa;      // the two axes other than a smallest one, in x, y, z order
    reg   [IB-1:0] pb;
    reg   [3:0]    nmin;
    reg   [3:0]    nmid;
    reg   [5:0]    n3;      // 3 nmin
    reg   [5:0]    n2lo;    // 2 nmin
    reg   [5:0]    n2hi;    // 2 nmid
    reg   [5:0]    nsh;     // nmin + nmid
    reg   [63:0]   full3;   // ilv of all three
    reg   [63:0]   full2;   // ilv of pa, pb
    reg   [63:0]   one;     // mx | my | mz
    integer        b;
    begin
      mx = bx & ~({IB{1'b1}} << nx);
      my = by & ~({IB{1'b1}} << ny);
      mz = bz & ~({IB{1'b1}} << nz);
      if (nx <= ny && nx <= nz) begin
        nmin = nx;
        nmid = (ny < nz) ? ny : nz;
        pa   = my;
        pb   = mz;
      end else if (ny <= nz) begin
        nmin = ny;
        nmid = (nx < nz) ? nx : nz;
        pa   = mx;
        pb   = mz;
      end else begin
        nmin = nz;
        nmid = (nx < ny) ? nx : ny;
        pa   = mx;
        pb   = my;
      end
      n3    = {2'b00, nmin} + {1'b0, nmin, 1'b0};
      n2lo  = {1'b0, nmin, 1'b0};
      n2hi  = {1'b0, nmid, 1'b0};
      nsh   = {2'b00, nmin} + {2'b00, nmid};
      full3 = 64'd0;
      full2 = 64'd0;
      for (b = 0; b < IB; b = b + 1) begin
        full3[3*b]     = mx[b];
        full3[3*b + 1] = my[b];
        full3[3*b + 2] = mz[b];
        full2[2*b]     = pa[b];
        full2[2*b + 1] = pb[b];
      end
      one     = {{(64-IB){1'b0}}, mx | my | mz};
      morton3 = (full3 & ~({64{1'b1}} << n3))
              | ((full2 & ({64{1'b1}} << n2lo) & ~({64{1'b1}} << n2hi)) << nmin)
              | ((one & ({64{1'b1}} << nmid)) << nsh);
    end
  endfunction

  // Offset of voxel (x, y, z) from the volume's base in the bricked layout (15.2) of a
  // 2^lw x 2^lh x 2^ld volume, in 64 bits: p = z & 1, zp = z >> 1; o = the first 2T bits
  // of the 3-D interleave of (x, y, zp) (bit j = bit j / 3 of (x, y, zp)[j mod 3]); the
  // brick (x >> hb_x, y >> hb_y, zp >> hb_z) with n = (max(lw - hb_x, 0), max(lh - hb_y,
  // 0), max(ld - 1 - hb_z, 0)) bits; line = (p << (nx + ny + nz)) | morton3;
  // offset = (line << 2T) + o (o < 2^2T: an OR).
  function [63:0] brick_off;
    input [IB-1:0] x;
    input [IB-1:0] y;
    input [IB-1:0] z;
    input [3:0]    lw;
    input [3:0]    lh;
    input [3:0]    ld;
    reg   [IB-1:0] zp;
    reg   [3:0]    nx;
    reg   [3:0]    ny;
    reg   [3:0]    nz;
    reg   [5:0]    nsum;
    reg   [63:0]   o;
    reg   [63:0]   line;
    integer        j;
    begin
      zp = {1'b0, z[IB-1:1]};
      o  = 64'd0;
      for (j = 0; j < 2*TB; j = j + 1) begin
        if (j % 3 == 0)      o[j] = x[j / 3];
        else if (j % 3 == 1) o[j] = y[j / 3];
        else                 o[j] = zp[j / 3];
      end
      nx   = (lw > HBX)  ? lw - HBX  : 4'd0;
      ny   = (lh > HBY)  ? lh - HBY  : 4'd0;
      nz   = (ld > HBZ1) ? ld - HBZ1 : 4'd0;
      nsum = {2'b00, nx} + {2'b00, ny} + {2'b00, nz};
      line = ({63'd0, z[0]} << nsum)
           | morton3(x >> HBXI, y >> HBYI, zp >> HBZI, nx, ny, nz);
      brick_off = (line << TB2I) | o;
    end
  endfunction

  reg  [TAG_BITS-1:0] s6_tag_q;
  reg  [8*AW-1:0]     s6_addr_q;
  reg  [W-1:0]        s6_alpha_f_q;
  reg  [W-1:0]        s6_beta_f_q;
  reg  [W-1:0]        s6_alpha_c_q;
  reg  [W-1:0]        s6_beta_c_q;
  reg  [L-1:0]        s6_gamma_q;
  reg  [LW-1:0]       s6_lod_q;
  reg  [3:0]          s6_fine_q;
  reg  [3:0]          s6_coarse_q;
  reg                 s6_contour_q;
  reg                 s6_classify_q;
  reg  [1:0]          s6_layout_q;
  wire [8*AW-1:0]     s6_addr_d;

  wire [DSW-1:0]      s6_desc;
  wire [3:0]          s6_log2_w;
  wire [3:0]          s6_log2_h;
  wire                s6_linear;
  wire                s6_morton;
  wire [1:0]          s6_layout;  // 0 tiled, 1 linear, 2 Morton (field codes 2 and 3)
  wire [1:0]          s6_du;
  wire [1:0]          s6_dv;
  wire                s6_vol;     // volume plane (15.6)
  wire [5:0]          s6_vdesc;
  wire [3:0]          s6_log2_d;
  wire [AW-1:0]       s6_base0;   // level_base[0]: a volume's base
  assign s6_desc   = tab_desc[s5_plane_q*DSW +: DSW];
  assign s6_log2_w = s6_desc[11:8];
  assign s6_log2_h = s6_desc[15:12];
  assign s6_morton = s6_desc[23];
  assign s6_linear = !s6_morton && s6_desc[22];
  assign s6_layout = {s6_morton, s6_linear};
  assign s6_du     = s6_desc[26:25];
  assign s6_dv     = s6_desc[28:27];
  assign s6_vol    = s6_desc[24];
  assign s6_vdesc  = tab_vdesc[s5_plane_q*6 +: 6];
  assign s6_log2_d = s6_vdesc[3:0];
  assign s6_base0  = tab_base[{s5_plane_q, 4'd0}*AW +: AW];

  wire unused_s6;   // descriptor fields of other stages
  assign unused_s6 = ^{s6_desc[21], s6_desc[19:16], s6_desc[7:0], s6_vdesc[5:4]};

  genvar du, dv;
  generate
    for (lvl = 0; lvl < 2; lvl = lvl + 1) begin : g_s6_lvl
      wire [3:0]    level;
      wire [3:0]    lw;       // max(log2_w - level, 0)
      wire [3:0]    lh;       // max(log2_h - level, 0)
      wire [3:0]    n;        // min(lw, lh)
      wire [4:0]    n2;       // 2n
      wire [3:0]    ltu;      // max(lw - T, 0)
      wire [4:0]    rsh;      // ltu + 2T
      wire [IB-1:0] mask_u;   // 2^lw - 1
      wire [IB-1:0] mask_v;   // 2^lh - 1
      wire [IB-1:0] dl_u;     // d_u >> level
      wire [IB-1:0] dl_v;
      wire [AW-1:0] base;
      assign level  = (lvl == 0) ? s5_fine_q : s5_coarse_q;
      assign lw     = (s6_log2_w > level) ? s6_log2_w - level : 4'd0;
      assign lh     = (s6_log2_h > level) ? s6_log2_h - level : 4'd0;
      assign n      = (lw < lh) ? lw : lh;
      assign n2     = {n, 1'b0};
      assign ltu    = (lw > TB[3:0]) ? lw - TB[3:0] : 4'd0;
      assign rsh    = {1'b0, ltu} + TB2;
      assign mask_u = ~({IB{1'b1}} << lw);
      assign mask_v = ~({IB{1'b1}} << lh);
      assign dl_u   = (level == 4'd0) ? {{(IB-2){1'b0}}, s6_du}
                    : (level == 4'd1) ? {{(IB-1){1'b0}}, s6_du[1]} : {IB{1'b0}};
      assign dl_v   = (level == 4'd0) ? {{(IB-2){1'b0}}, s6_dv}
                    : (level == 4'd1) ? {{(IB-1){1'b0}}, s6_dv[1]} : {IB{1'b0}};
      assign base   = tab_base[{s5_plane_q, level}*AW +: AW];
      for (dv = 0; dv < 2; dv = dv + 1) begin : g_dv
        wire [IB-1:0] sv;
        wire [AW-1:0] row;    // row part of sv
        assign sv  = (s5_iv_q[(2*lvl + dv)*IB +: IB] - dl_v) & mask_v;
        assign row = s6_linear
                     ? ({{(AW-IB){1'b0}}, sv} << lw)
                     : (({{(AW-IB+TB){1'b0}}, sv[IB-1:TB]} << rsh)
                        | {{(AW-2*TB){1'b0}}, sv[TB-1:0], {TB{1'b0}}});
        for (du = 0; du < 2; du = du + 1) begin : g_du
          wire [IB-1:0] su;
          wire [AW-1:0] col;  // column part of su
          wire [OW-1:0] moff; // Morton offset
          wire [63:0]   voff; // volume: brick offset of voxel (iu[du], iv[dv], k_lvl)
          assign voff = brick_off(s5_iu_q[(2*lvl + du)*IB +: IB], s5_iv_q[(2*lvl + dv)*IB +: IB],
                                  s5_ir_q[lvl*IB +: IB], s6_log2_w, s6_log2_h, s6_log2_d);
          wire unused_voff;   // the address is taken modulo 2^ADDR_BITS
          assign unused_voff = ^voff[63:AW];
          assign su   = (s5_iu_q[(2*lvl + du)*IB +: IB] - dl_u) & mask_u;
          assign col  = s6_linear
                      ? {{(AW-IB){1'b0}}, su}
                      : (({{(AW-IB+TB){1'b0}}, su[IB-1:TB]} << (2*TB)) | {{(AW-TB){1'b0}}, su[TB-1:0]});
          assign moff = ({{(OW-2*IB){1'b0}}, ilv(su, sv) & ~({(2*IB){1'b1}} << n2)})
                      | ({{(OW-IB){1'b0}}, (su | sv) >> n} << n2);
          // (base + off) mod 2^AW for both: the volume's 64-bit sum truncated to AW bits is
          // base0 + (voff mod 2^AW) mod 2^AW.
          assign s6_addr_d[(4*lvl + 2*dv + du)*AW +: AW] =
            s6_vol ? s6_base0 + voff[AW-1:0]
                   : base + (s6_morton ? moff[AW-1:0] : row + col);
        end
      end
    end
  endgenerate

  always @(posedge clk_i or negedge rst_ni) begin
    if (!rst_ni) begin
      s6_valid_q    <= 1'b0;
      s6_tag_q      <= {TAG_BITS{1'b0}};
      s6_addr_q     <= {8*AW{1'b0}};
      s6_alpha_f_q  <= {W{1'b0}};
      s6_beta_f_q   <= {W{1'b0}};
      s6_alpha_c_q  <= {W{1'b0}};
      s6_beta_c_q   <= {W{1'b0}};
      s6_gamma_q    <= {L{1'b0}};
      s6_lod_q      <= {LW{1'b0}};
      s6_fine_q     <= 4'd0;
      s6_coarse_q   <= 4'd0;
      s6_contour_q  <= 1'b0;
      s6_classify_q <= 1'b0;
      s6_layout_q   <= 2'd0;
    end else if (en_6) begin
      s6_valid_q    <= s5_valid_q;
      s6_tag_q      <= s5_tag_q;
      s6_addr_q     <= s6_addr_d;
      s6_alpha_f_q  <= s5_alpha_f_q;
      s6_beta_f_q   <= s5_beta_f_q;
      s6_alpha_c_q  <= s5_alpha_c_q;
      s6_beta_c_q   <= s5_beta_c_q;
      s6_gamma_q    <= s5_gamma_q;
      s6_lod_q      <= s5_lod_q;
      s6_fine_q     <= s5_fine_q;
      s6_coarse_q   <= s5_coarse_q;
      s6_contour_q  <= s6_desc[20];
      s6_classify_q <= s6_desc[29];
      s6_layout_q   <= s6_layout;
    end
  end

  assign out_valid_o = s6_valid_q;
  assign addr_o      = s6_addr_q;
  assign alpha_f_o   = s6_alpha_f_q;
  assign beta_f_o    = s6_beta_f_q;
  assign alpha_c_o   = s6_alpha_c_q;
  assign beta_c_o    = s6_beta_c_q;
  assign gamma_o     = s6_gamma_q;
  assign lod_o       = s6_lod_q;
  assign fine_o      = s6_fine_q;
  assign coarse_o    = s6_coarse_q;
  assign contour_o   = s6_contour_q;
  assign classify_o  = s6_classify_q;
  assign layout_o    = s6_layout_q;
  assign tag_o       = s6_tag_q;

`ifdef FORMAL
  // Formal-only view of the stage registers, no logic: rtl/formal/tex_addr_gen_props.sv
  // reads these as dut.f_valid, dut.f_tag (Yosys `hierconn` wires, joined when the design
  // is flattened; see tools/formal.sh). Stage k is at bit / field k-1.
  (* hierconn, keep *) wire [5:0]            f_valid =
    {s6_valid_q, s5_valid_q, s4_valid_q, s3_valid_q, s2_valid_q, s1_valid_q};
  (* hierconn, keep *) wire [6*TAG_BITS-1:0] f_tag   =
    {s6_tag_q, s5_tag_q, s4_tag_q, s3_tag_q, s2_tag_q, s1_tag_q};
`endif

endmodule
