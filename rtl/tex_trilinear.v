// tex_trilinear: trilinear ALU of the texture unit (docs/ARCHITECTURE.md, section 4).
//
// Three register stages (N = 3), valid/ready handshake of section 3:
//   S1  row0/row1 = round_(W-G)(lerp(t00, t10, alpha)), round_(W-G)(lerp(t01, t11, alpha))
//       for both levels and all four channels (16 values of T+G bits, G fraction bits)
//   S2  lev = round_W(lerp(row0, row1, beta))          (8 values of T+G bits)
//   S3  x3 = lerp(lev_fine, lev_coarse, gamma) exact;  rgbt[c] = round_(G+L)(x3),
//       t_ext = round_L(x3 of channel T)
// with lerp(a, b, w) = a*2^Wt + w*(b - a), Wt the width of w, computed exactly.
//
// Arithmetic note: the exact lerp value (plus its rounding constant) is a convex
// combination in [0, 2^(width(a)+Wt)), so it is computed modulo 2^(width(a)+Wt) with
// unsigned operands zero-extended to that width: b - a wraps to its two's complement,
// the product and the sum wrap the same way, and the final value, being in range, is the
// exact one. No signed types and no wider intermediates are needed.
//
// Parameter constraints: TEXEL_BITS >= 1, WEIGHT_BITS >= 1, LOD_FRAC_BITS >= 1,
// 0 <= GUARD_BITS <= WEIGHT_BITS, TAG_BITS >= 1 (checked at elaboration below).
// Each unit is its own top level (co-simulated and synthesised alone); linting every
// rtl/*.v in one run sees several tops, which is by design here.
/* verilator lint_off MULTITOP */
module tex_trilinear #(
  parameter TEXEL_BITS    = 8,
  parameter WEIGHT_BITS   = 9,
  parameter LOD_FRAC_BITS = 10,
  parameter GUARD_BITS    = 4,
  parameter TAG_BITS      = 16
) (
  input  wire                             clk_i,
  input  wire                             rst_ni,
  input  wire                             in_valid_i,
  output wire                             in_ready_o,
  input  wire [32*TEXEL_BITS-1:0]         texels_i,
  input  wire [WEIGHT_BITS-1:0]           alpha_f_i,
  input  wire [WEIGHT_BITS-1:0]           beta_f_i,
  input  wire [WEIGHT_BITS-1:0]           alpha_c_i,
  input  wire [WEIGHT_BITS-1:0]           beta_c_i,
  input  wire [LOD_FRAC_BITS-1:0]         gamma_i,
  input  wire [TAG_BITS-1:0]              tag_i,
  output wire                             out_valid_o,
  input  wire                             out_ready_i,
  output wire [4*TEXEL_BITS-1:0]          rgbt_o,
  output wire [TEXEL_BITS+GUARD_BITS-1:0] t_ext_o,
  output wire [TAG_BITS-1:0]              tag_o
);

  localparam T  = TEXEL_BITS;
  localparam W  = WEIGHT_BITS;
  localparam L  = LOD_FRAC_BITS;
  localparam G  = GUARD_BITS;
  localparam TG = T + G;           // width of every intermediate channel value

  // Widths of the exact lerp values of each stage.
  localparam X1 = T + W;           // S1: T-bit operands, W-bit weight
  localparam X2 = TG + W;          // S2: (T+G)-bit operands, W-bit weight
  localparam X3 = TG + L;          // S3: (T+G)-bit operands, L-bit weight

  // Rounding shifts and constants 2^(s-1) (0 for s = 0), sized to the value they add to.
  localparam S1_SH = W - G;        // round_(W-G)
  localparam S2_SH = W;            // round_W
  localparam S3_SH = G + L;        // round_(G+L), rgbt
  localparam ST_SH = L;            // round_L, t_ext
  localparam [X1-1:0] ONE_X1 = 1;
  localparam [X2-1:0] ONE_X2 = 1;
  localparam [X3-1:0] ONE_X3 = 1;
  localparam [X1-1:0] S1_RND = (ONE_X1 << S1_SH) >> 1;
  localparam [X2-1:0] S2_RND = ONE_X2 << (S2_SH - 1);
  localparam [X3-1:0] S3_RND = ONE_X3 << (S3_SH - 1);
  localparam [X3-1:0] ST_RND = ONE_X3 << (ST_SH - 1);

  // Elaboration-time parameter check: an illegal combination instantiates a module that
  // does not exist, which every tool reports as an error naming the problem.
  generate
    if (T < 1 || W < 1 || L < 1 || G < 0 || G > W || TAG_BITS < 1) begin : g_param_error
      tex_trilinear_illegal_parameters_need_1_le_T_W_L_TAG_and_0_le_G_le_W u_param_error ();
    end
  endgenerate

  // ---------------------------------------------------------------------------------
  // Handshake (section 3): bubble-collapsing enables, ready runs through all stages.
  // ---------------------------------------------------------------------------------
  reg  s1_valid_q;
  reg  s2_valid_q;
  reg  s3_valid_q;
  wire en_1;
  wire en_2;
  wire en_3;

  assign en_3       = !s3_valid_q || out_ready_i;
  assign en_2       = !s2_valid_q || en_3;
  assign en_1       = !s1_valid_q || en_2;
  assign in_ready_o = en_1;

  // ---------------------------------------------------------------------------------
  // Stage 1: horizontal lerps on both levels.
  // s1_row_q value (lvl*2 + row)*4 + c at [((lvl*2 + row)*4 + c)*TG +: TG].
  // ---------------------------------------------------------------------------------
  reg  [16*TG-1:0]   s1_row_q;
  reg  [W-1:0]       s1_beta_f_q;
  reg  [W-1:0]       s1_beta_c_q;
  reg  [L-1:0]       s1_gamma_q;
  reg  [TAG_BITS-1:0] s1_tag_q;
  wire               s1_valid_d;
  wire [16*TG-1:0]   s1_row_d;
  wire [W-1:0]       s1_beta_f_d;
  wire [W-1:0]       s1_beta_c_d;
  wire [L-1:0]       s1_gamma_d;
  wire [TAG_BITS-1:0] s1_tag_d;

  assign s1_valid_d  = in_valid_i;
  assign s1_beta_f_d = beta_f_i;
  assign s1_beta_c_d = beta_c_i;
  assign s1_gamma_d  = gamma_i;
  assign s1_tag_d    = tag_i;

  genvar lvl, row, c;
  generate
    for (lvl = 0; lvl < 2; lvl = lvl + 1) begin : g_s1_lvl
      for (row = 0; row < 2; row = row + 1) begin : g_s1_row
        for (c = 0; c < 4; c = c + 1) begin : g_s1_ch
          // Texel q = 2*row + du of level lvl, channel c (section 2 quad order).
          wire [T-1:0]  a;
          wire [T-1:0]  b;
          wire [W-1:0]  w;
          wire [X1-1:0] x;   // lerp(a, b, w) + rounding constant, exact
          assign a = texels_i[((4*lvl + 2*row + 0)*4 + c)*T +: T];
          assign b = texels_i[((4*lvl + 2*row + 1)*4 + c)*T +: T];
          assign w = (lvl == 0) ? alpha_f_i : alpha_c_i;
          assign x = {a, {W{1'b0}}}
                   + {{T{1'b0}}, w} * ({{W{1'b0}}, b} - {{W{1'b0}}, a})
                   + S1_RND;
          assign s1_row_d[((lvl*2 + row)*4 + c)*TG +: TG] = x[X1-1:S1_SH];
          if (S1_SH > 0) begin : g_lsb
            wire unused_lsb;   // bits below the rounding point are dropped by design
            assign unused_lsb = ^x[S1_SH-1:0];
          end
        end
      end
    end
  endgenerate

  always @(posedge clk_i or negedge rst_ni) begin
    if (!rst_ni) begin
      s1_valid_q  <= 1'b0;
      s1_row_q    <= {16*TG{1'b0}};
      s1_beta_f_q <= {W{1'b0}};
      s1_beta_c_q <= {W{1'b0}};
      s1_gamma_q  <= {L{1'b0}};
      s1_tag_q    <= {TAG_BITS{1'b0}};
    end else if (en_1) begin
      s1_valid_q  <= s1_valid_d;
      s1_row_q    <= s1_row_d;
      s1_beta_f_q <= s1_beta_f_d;
      s1_beta_c_q <= s1_beta_c_d;
      s1_gamma_q  <= s1_gamma_d;
      s1_tag_q    <= s1_tag_d;
    end
  end

  // ---------------------------------------------------------------------------------
  // Stage 2: vertical lerps on both levels. s2_lev_q value lvl*4 + c.
  // ---------------------------------------------------------------------------------
  reg  [8*TG-1:0]     s2_lev_q;
  reg  [L-1:0]        s2_gamma_q;
  reg  [TAG_BITS-1:0] s2_tag_q;
  wire                s2_valid_d;
  wire [8*TG-1:0]     s2_lev_d;
  wire [L-1:0]        s2_gamma_d;
  wire [TAG_BITS-1:0] s2_tag_d;

  assign s2_valid_d = s1_valid_q;
  assign s2_gamma_d = s1_gamma_q;
  assign s2_tag_d   = s1_tag_q;

  generate
    for (lvl = 0; lvl < 2; lvl = lvl + 1) begin : g_s2_lvl
      for (c = 0; c < 4; c = c + 1) begin : g_s2_ch
        wire [TG-1:0] a;    // row0
        wire [TG-1:0] b;    // row1
        wire [W-1:0]  w;
        wire [X2-1:0] x;    // lerp(row0, row1, beta) + rounding constant, exact
        assign a = s1_row_q[((lvl*2 + 0)*4 + c)*TG +: TG];
        assign b = s1_row_q[((lvl*2 + 1)*4 + c)*TG +: TG];
        assign w = (lvl == 0) ? s1_beta_f_q : s1_beta_c_q;
        assign x = {a, {W{1'b0}}}
                 + {{TG{1'b0}}, w} * ({{W{1'b0}}, b} - {{W{1'b0}}, a})
                 + S2_RND;
        assign s2_lev_d[(lvl*4 + c)*TG +: TG] = x[X2-1:S2_SH];
        wire unused_lsb;    // bits below the rounding point are dropped by design
        assign unused_lsb = ^x[S2_SH-1:0];
      end
    end
  endgenerate

  always @(posedge clk_i or negedge rst_ni) begin
    if (!rst_ni) begin
      s2_valid_q <= 1'b0;
      s2_lev_q   <= {8*TG{1'b0}};
      s2_gamma_q <= {L{1'b0}};
      s2_tag_q   <= {TAG_BITS{1'b0}};
    end else if (en_2) begin
      s2_valid_q <= s2_valid_d;
      s2_lev_q   <= s2_lev_d;
      s2_gamma_q <= s2_gamma_d;
      s2_tag_q   <= s2_tag_d;
    end
  end

  // ---------------------------------------------------------------------------------
  // Stage 3: lerp between levels, exact; rgbt rounded once from x3, t_ext from x3 of T.
  // ---------------------------------------------------------------------------------
  reg  [4*T-1:0]      s3_rgbt_q;
  reg  [TG-1:0]       s3_t_ext_q;
  reg  [TAG_BITS-1:0] s3_tag_q;
  wire                s3_valid_d;
  wire [4*T-1:0]      s3_rgbt_d;
  wire [TG-1:0]       s3_t_ext_d;
  wire [TAG_BITS-1:0] s3_tag_d;
  wire [X3-1:0]       x3_t;   // exact x3 of the T channel

  assign s3_valid_d = s2_valid_q;
  assign s3_tag_d   = s2_tag_q;

  generate
    for (c = 0; c < 4; c = c + 1) begin : g_s3_ch
      wire [TG-1:0] a;      // fine level
      wire [TG-1:0] b;      // coarse level
      wire [X3-1:0] x3;     // lerp(lev_fine, lev_coarse, gamma), exact, G+L fraction bits
      wire [X3-1:0] xr;     // x3 + 2^(G+L-1)
      assign a  = s2_lev_q[(0*4 + c)*TG +: TG];
      assign b  = s2_lev_q[(1*4 + c)*TG +: TG];
      assign x3 = {a, {L{1'b0}}}
                + {{TG{1'b0}}, s2_gamma_q} * ({{L{1'b0}}, b} - {{L{1'b0}}, a});
      assign xr = x3 + S3_RND;
      assign s3_rgbt_d[c*T +: T] = xr[X3-1:S3_SH];
      wire unused_lsb;      // bits below the rounding point are dropped by design
      assign unused_lsb = ^xr[S3_SH-1:0];
      if (c == 3) begin : g_t
        assign x3_t = x3;
      end
    end
  endgenerate

  wire [X3-1:0] xt;         // x3_T + 2^(L-1)
  assign xt         = x3_t + ST_RND;
  assign s3_t_ext_d = xt[X3-1:ST_SH];
  wire unused_t_lsb;        // bits below the rounding point are dropped by design
  assign unused_t_lsb = ^xt[ST_SH-1:0];

  always @(posedge clk_i or negedge rst_ni) begin
    if (!rst_ni) begin
      s3_valid_q <= 1'b0;
      s3_rgbt_q  <= {4*T{1'b0}};
      s3_t_ext_q <= {TG{1'b0}};
      s3_tag_q   <= {TAG_BITS{1'b0}};
    end else if (en_3) begin
      s3_valid_q <= s3_valid_d;
      s3_rgbt_q  <= s3_rgbt_d;
      s3_t_ext_q <= s3_t_ext_d;
      s3_tag_q   <= s3_tag_d;
    end
  end

  assign out_valid_o = s3_valid_q;
  assign rgbt_o      = s3_rgbt_q;
  assign t_ext_o     = s3_t_ext_q;
  assign tag_o       = s3_tag_q;

`ifdef FORMAL
  // Formal-only view of the stage registers, no logic: rtl/formal/tex_trilinear_props.sv
  // reads these as dut.f_valid, dut.f_tag (Yosys `hierconn` wires, joined when the design
  // is flattened; see tools/formal.sh). Stage k is at bit / field k-1.
  (* hierconn, keep *) wire [2:0]            f_valid = {s3_valid_q, s2_valid_q, s1_valid_q};
  (* hierconn, keep *) wire [3*TAG_BITS-1:0] f_tag   = {s3_tag_q, s2_tag_q, s1_tag_q};
`endif

endmodule
