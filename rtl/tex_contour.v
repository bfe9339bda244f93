// tex_contour: contour unit of the texture unit (docs/ARCHITECTURE.md, section 5).
//
// Eq. 7 on the T channel, for n = -lod_i (unsigned LI+L bits):
//   active = contour_i && lod_i < 0
//   k = n >> L, gp = n & (2^L - 1), kc = min(k, KMAX), KMAX = T + G + 2
//   s2 = 2*t_ext_i - (2^T - 1)*2^G                      signed, T+G+2 bits
//   p  = s2 * (2^L + gp)                                signed, T+G+L+3 bits
//   q  = p << kc                                        signed, 2T+2G+L+5 bits
//   y  = (q + (2^T - 1)*2^(G+L) + 2^(G+L)) >> (G+L+1)   arithmetic shift
//   T_out = clamp(y, 0, 2^T - 1)
// rgbt_o = rgbt_i with channel T replaced by T_out when active, else rgbt_i unchanged.
//
// Two register stages (N = 2), valid/ready handshake of section 3:
//   S1 registers active, rgbt, p, kc, tag; S2 computes q, y, the clamp and the merge.
//
// Arithmetic note: every signed value above is held as its two's complement in a vector
// at least as wide as the spec's width and computed modulo 2^width with unsigned
// operators; because each true value fits its width the wrapped result is the exact one.
// The sum q + 2^(T+G+L) is kept one bit wider than q, so it cannot wrap either.
//
// s1_kc_q is clog2(KMAX+1) bits wide (4 at the defaults): kc <= KMAX by construction.
//
// Parameters: those of section 1 the unit uses, the fields of the model's ContourConfig
// (WEIGHT_BITS plays no part here and is not a parameter of this module).
// Constraints: TEXEL_BITS >= 1, LOD_FRAC_BITS >= 1, LOD_INT_BITS >= 1, GUARD_BITS >= 0,
// TAG_BITS >= 1 (checked at elaboration below).
// Each unit is its own top level (co-simulated and synthesised alone); linting every
// rtl/*.v in one run sees several tops, which is by design here.
/* verilator lint_off MULTITOP */
module tex_contour #(
  parameter TEXEL_BITS    = 8,
  parameter LOD_FRAC_BITS = 10,
  parameter LOD_INT_BITS  = 5,
  parameter GUARD_BITS    = 4,
  parameter TAG_BITS      = 16
) (
  input  wire                               clk_i,
  input  wire                               rst_ni,
  input  wire                               in_valid_i,
  output wire                               in_ready_o,
  input  wire [4*TEXEL_BITS-1:0]            rgbt_i,
  input  wire [TEXEL_BITS+GUARD_BITS-1:0]   t_ext_i,
  input  wire [LOD_INT_BITS+LOD_FRAC_BITS-1:0] lod_i,
  input  wire                               contour_i,
  input  wire [TAG_BITS-1:0]                tag_i,
  output wire                               out_valid_o,
  input  wire                               out_ready_i,
  output wire [4*TEXEL_BITS-1:0]            rgbt_o,
  output wire [TAG_BITS-1:0]                tag_o
);

  localparam T    = TEXEL_BITS;
  localparam L    = LOD_FRAC_BITS;
  localparam LI   = LOD_INT_BITS;
  localparam G    = GUARD_BITS;
  localparam TG   = T + G;
  localparam LW   = LI + L;                 // LOD width
  localparam KMAX = T + G + 2;
  localparam KCW  = $clog2(KMAX + 1);       // width of kc (kc <= KMAX)
  localparam KW   = LI + KCW;               // common width for the k <-> KMAX compare
  localparam PW   = T + G + L + 3;          // width of p
  localparam QW   = 2*T + 2*G + L + 5;      // width of q
  localparam SW   = QW + 1;                 // width of q + 2^(T+G+L)
  localparam YSH  = G + L + 1;              // final arithmetic shift
  localparam YW   = SW - YSH;               // width of y

  localparam [PW-1:0] ONE_PW   = 1;
  localparam [SW-1:0] ONE_SW   = 1;
  localparam [PW-1:0] HALF2    = ((ONE_PW << T) - ONE_PW) << G;  // (2^T - 1)*2^G
  // (2^T - 1)*2^(G+L) + 2^(G+L) = 2^(T+G+L): H plus the rounding half, in q's units
  localparam [SW-1:0] Y_OFFSET = ONE_SW << (T + G + L);
  localparam [KW-1:0] KMAX_KW  = KMAX[KW-1:0];

  // Elaboration-time parameter check: an illegal combination instantiates a module that
  // does not exist, which every tool reports as an error naming the problem.
  generate
    if (T < 1 || L < 1 || LI < 1 || G < 0 || TAG_BITS < 1) begin : g_param_error
      tex_contour_illegal_parameters_need_1_le_T_L_LI_TAG_and_0_le_G u_param_error ();
    end
  endgenerate

  // ---------------------------------------------------------------------------------
  // Handshake (section 3).
  // ---------------------------------------------------------------------------------
  reg  s1_valid_q;
  reg  s2_valid_q;
  wire en_1;
  wire en_2;

  assign en_2       = !s2_valid_q || out_ready_i;
  assign en_1       = !s1_valid_q || en_2;
  assign in_ready_o = en_1;

  // ---------------------------------------------------------------------------------
  // Stage 1: active, kc, p.
  // ---------------------------------------------------------------------------------
  reg                 s1_active_q;
  reg  [4*T-1:0]      s1_rgbt_q;
  reg  [PW-1:0]       s1_p_q;     // signed value p, two's complement
  reg  [KCW-1:0]      s1_kc_q;
  reg  [TAG_BITS-1:0] s1_tag_q;
  wire                s1_valid_d;
  wire                s1_active_d;
  wire [4*T-1:0]      s1_rgbt_d;
  wire [PW-1:0]       s1_p_d;
  wire [KCW-1:0]      s1_kc_d;
  wire [TAG_BITS-1:0] s1_tag_d;

  wire [LW-1:0]  n;        // -lod_i, as an unsigned LW-bit number
  wire [LI-1:0]  k;        // n >> L
  wire [L-1:0]   gp;       // n & (2^L - 1)
  wire [KW-1:0]  k_kw;     // k zero-extended
  wire [KW-1:0]  kc_kw;    // min(k, KMAX)
  wire [PW-1:0]  dist2;    // s2 = 2*t_ext_i - (2^T - 1)*2^G, two's complement
  wire [PW-1:0]  gain;     // 2^L + gp

  assign n     = {LW{1'b0}} - lod_i;
  assign k     = n[LW-1:L];
  assign gp    = n[L-1:0];
  assign k_kw  = {{KCW{1'b0}}, k};
  assign kc_kw = (k_kw > KMAX_KW) ? KMAX_KW : k_kw;
  assign dist2 = {{(PW-TG-1){1'b0}}, t_ext_i, 1'b0} - HALF2;
  assign gain  = {{(PW-L-1){1'b0}}, 1'b1, gp};

  wire unused_kc_msbs;     // kc <= KMAX < 2^KCW: the upper bits are always zero
  assign unused_kc_msbs = ^kc_kw[KW-1:KCW];

  assign s1_valid_d  = in_valid_i;
  assign s1_active_d = contour_i && lod_i[LW-1];
  assign s1_rgbt_d   = rgbt_i;
  assign s1_p_d      = dist2 * gain;
  assign s1_kc_d     = kc_kw[KCW-1:0];
  assign s1_tag_d    = tag_i;

  always @(posedge clk_i or negedge rst_ni) begin
    if (!rst_ni) begin
      s1_valid_q  <= 1'b0;
      s1_active_q <= 1'b0;
      s1_rgbt_q   <= {4*T{1'b0}};
      s1_p_q      <= {PW{1'b0}};
      s1_kc_q     <= {KCW{1'b0}};
      s1_tag_q    <= {TAG_BITS{1'b0}};
    end else if (en_1) begin
      s1_valid_q  <= s1_valid_d;
      s1_active_q <= s1_active_d;
      s1_rgbt_q   <= s1_rgbt_d;
      s1_p_q      <= s1_p_d;
      s1_kc_q     <= s1_kc_d;
      s1_tag_q    <= s1_tag_d;
    end
  end

  // ---------------------------------------------------------------------------------
  // Stage 2: q = p << kc, y, clamp, merge into the T channel.
  // ---------------------------------------------------------------------------------
  reg  [4*T-1:0]      s2_rgbt_q;
  reg  [TAG_BITS-1:0] s2_tag_q;
  wire                s2_valid_d;
  wire [4*T-1:0]      s2_rgbt_d;
  wire [TAG_BITS-1:0] s2_tag_d;

  wire [SW-1:0] q;         // p << kc, sign-extended to SW bits
  wire [SW-1:0] ysum;      // q + 2^(T+G+L)
  wire [YW-1:0] y;         // ysum >> (G+L+1), arithmetic (two's complement)
  wire          y_neg;
  wire          y_over;    // y > 2^T - 1 (given y >= 0)
  wire [T-1:0]  t_out;

  assign q      = {{(SW-PW){s1_p_q[PW-1]}}, s1_p_q} << s1_kc_q;
  assign ysum   = q + Y_OFFSET;
  assign y      = ysum[SW-1:YSH];
  assign y_neg  = y[YW-1];
  assign y_over = |y[YW-2:T];
  assign t_out  = y_neg ? {T{1'b0}} : (y_over ? {T{1'b1}} : y[T-1:0]);

  wire unused_y_lsbs;      // bits below the rounding point are dropped by design
  assign unused_y_lsbs = ^ysum[YSH-1:0];

  assign s2_valid_d = s1_valid_q;
  assign s2_rgbt_d  = s1_active_q ? {t_out, s1_rgbt_q[3*T-1:0]} : s1_rgbt_q;
  assign s2_tag_d   = s1_tag_q;

  always @(posedge clk_i or negedge rst_ni) begin
    if (!rst_ni) begin
      s2_valid_q <= 1'b0;
      s2_rgbt_q  <= {4*T{1'b0}};
      s2_tag_q   <= {TAG_BITS{1'b0}};
    end else if (en_2) begin
      s2_valid_q <= s2_valid_d;
      s2_rgbt_q  <= s2_rgbt_d;
      s2_tag_q   <= s2_tag_d;
    end
  end

  assign out_valid_o = s2_valid_q;
  assign rgbt_o      = s2_rgbt_q;
  assign tag_o       = s2_tag_q;

`ifdef FORMAL
  // Formal-only view of the stage registers, no logic: rtl/formal/tex_contour_props.sv
  // reads these as dut.f_valid, dut.f_tag (Yosys `hierconn` wires, joined when the design
  // is flattened; see tools/formal.sh). Stage k is at bit / field k-1.
  (* hierconn, keep *) wire [1:0]            f_valid = {s2_valid_q, s1_valid_q};
  (* hierconn, keep *) wire [2*TAG_BITS-1:0] f_tag   = {s2_tag_q, s1_tag_q};
`endif

endmodule
