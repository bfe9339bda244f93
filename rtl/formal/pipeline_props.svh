// pipeline_props.svh: the handshake properties of a plain pipeline (docs/ARCHITECTURE.md
// section 14), included inside the formal wrappers of tex_trilinear, tex_contour,
// tex_addr_gen and tex_mapping, whose header comments state E1-E3 and P1-P5. The
// including module declares, before the `include: the parameters N (pipeline depth),
// CW (in-flight counter width, holds N + 1) and TAG_BITS; the unit's ports clk_i, rst_ni,
// in_valid_i, in_ready_o, tag_i, out_valid_o, out_ready_i, tag_o; `offer` (every input
// bit that must hold while stalled, tag_i included), `result` (every data output,
// tag_o included); st_valid (N bits) and st_tag (N x TAG_BITS), the unit's stage
// registers, stage N-1 next to the output.
  // ---------------------------------------------------------------------------------
  // Bookkeeping: first cycle, transfers, tags in and out, transactions in flight.
  // ---------------------------------------------------------------------------------
  reg f_init = 1'b1;               // the first cycle
  reg f_past = 1'b0;               // $past is meaningful
  always @(posedge clk_i) begin
    f_init <= 1'b0;
    f_past <= 1'b1;
  end

  wire take = in_valid_i && in_ready_o;
  wire give = out_valid_o && out_ready_i;
  reg  [TAG_BITS-1:0] f_in_tag;    // the tag the next transfer in carries
  reg  [TAG_BITS-1:0] f_out_tag;   // the tag the next transfer out must carry
  reg  [CW-1:0]       f_flight;    // taken, not yet given
  always @(posedge clk_i or negedge rst_ni) begin
    if (!rst_ni) begin
      f_in_tag  <= {TAG_BITS{1'b0}};
      f_out_tag <= {TAG_BITS{1'b0}};
      f_flight  <= {CW{1'b0}};
    end else begin
      if (take) f_in_tag <= f_in_tag + 1'b1;
      if (give) f_out_tag <= f_out_tag + 1'b1;
      f_flight <= f_flight + {{(CW-1){1'b0}}, take} - {{(CW-1){1'b0}}, give};
    end
  end

  // f_out_tag + f_flight mod 2^TAG_BITS (the tag of the next transfer in, by the counts)
  wire [TAG_BITS-1:0] in_tag_want = f_out_tag + f_flight;

  // ---------------------------------------------------------------------------------
  // Environment.
  // ---------------------------------------------------------------------------------

  always @* begin
    if (f_init) assume(!rst_ni);                                   // E1
    if (in_valid_i) assume(tag_i == f_in_tag);                     // E3
  end
  always @(posedge clk_i) begin
    if (f_past && $past(rst_ni) && rst_ni && $past(in_valid_i && !in_ready_o))
      assume(in_valid_i && offer == $past(offer));                 // E2
  end

  // ---------------------------------------------------------------------------------
  // Properties.
  // ---------------------------------------------------------------------------------
  always @* begin
    if (!rst_ni) assert(!out_valid_o);                             // P1
    if (rst_ni) begin
      if (out_valid_o) assert(tag_o == f_out_tag);                 // P3
      assert(f_flight <= N);                                       // P4
      assert(in_ready_o == !(f_flight == N && !out_ready_i));      // P4
      assert(f_in_tag == in_tag_want);                            // P5
    end
  end

  always @(posedge clk_i) begin
    if (f_past && rst_ni && !$past(rst_ni)) begin                  // P1
      assert(!out_valid_o);
      assert(in_ready_o);
    end
    if (f_past && rst_ni && $past(rst_ni) && $past(out_valid_o && !out_ready_i)) begin
      assert(out_valid_o);                                         // P2
      assert(result == $past(result));
    end
  end

  always @(posedge clk_i) begin
    if (f_past && rst_ni && $past(rst_ni)) begin
      cover($past(out_valid_o && !out_ready_i) && give && f_flight == N);
      cover(give && f_out_tag == {TAG_BITS{1'b1}});
    end
  end

  // P5: the j-th valid stage from the output (stage N is the output) holds f_out_tag + j.
  always @* begin : p_stages
    integer k;
    reg [CW-1:0]       j;
    reg [TAG_BITS-1:0] want;
    j    = {CW{1'b0}};
    want = f_out_tag;
    for (k = N - 1; k >= 0; k = k - 1) begin
      if (st_valid[k]) begin
        if (rst_ni) assert(st_tag[k*TAG_BITS +: TAG_BITS] == want);
        want = want + 1'b1;
        j    = j + 1'b1;
      end
    end
    if (rst_ni) assert(j == f_flight);
  end
