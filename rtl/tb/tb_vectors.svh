// tb_vectors.svh: the vector-replay loop shared by every rtl/tb/tb_<module>.sv
// (docs/ARCHITECTURE.md section 6). Included inside the testbench module, which provides
// IN_W, OUT_W, MAX_REPORT, STIM_FILE, EXP_FILE, clk, rst_n, stim, expv, got and a
// check_cycle(i) task that compares the unit's output fields with check_field.
//
// Plusargs: +stim=<path> +exp=<path> +cycles=<N>. Timing: reset for 4 rising edges with
// all inputs 0; then each cycle applies the next stimulus line after the falling edge and
// checks just before the rising edge. Ends with "<P> passed, <F> failed", then $finish, or
// $fatal(1) on a failure, a file error or an empty run.

  string  stim_path;
  string  exp_path;
  integer stim_fd;
  integer exp_fd;
  integer ncycles;
  integer have_cycles;
  integer rs;
  integer re;
  integer cyc;
  integer passed;
  integer failed;
  integer reported;
  integer bad;
  integer file_error;
  integer done;

  task automatic check_field(input integer i, input string name,
                             input [OUT_W-1:0] e, input [OUT_W-1:0] g);
    begin
      if (e !== g) begin
        bad = 1;
        if (reported < MAX_REPORT) begin
          $display("cycle %0d: %s expected %0h got %0h", i, name, e, g);
          reported = reported + 1;
        end
      end
    end
  endtask


  initial begin
    rst_n      = 1'b0;
    stim       = {IN_W{1'b0}};
    expv       = {OUT_W{1'b0}};
    passed     = 0;
    failed     = 0;
    reported   = 0;
    file_error = 0;
    stim_path  = STIM_FILE;
    exp_path   = EXP_FILE;
    if ($value$plusargs("stim=%s", stim_path)) begin end
    if ($value$plusargs("exp=%s", exp_path)) begin end
    have_cycles = $value$plusargs("cycles=%d", ncycles);
    stim_fd = $fopen(stim_path, "r");
    exp_fd  = $fopen(exp_path, "r");
    if (stim_fd == 0) $fatal(1, "cannot open stimulus file %s", stim_path);
    if (exp_fd == 0)  $fatal(1, "cannot open expected file %s", exp_path);

    // Reset: 4 rising edges with rst_ni = 0 and all inputs 0.
    repeat (4) @(posedge clk);

    cyc  = 0;
    done = 0;
    while (done == 0 && (have_cycles == 0 || cyc < ncycles)) begin
      @(negedge clk);
      #1;
      rs = $fscanf(stim_fd, "%h\n", stim);
      if (rs != 1) begin
        done = 1;
        if (have_cycles != 0) begin
          $display("error: stimulus file %s ends after %0d lines, +cycles=%0d",
                   stim_path, cyc, ncycles);
          file_error = 1;
        end else begin
          // no +cycles: the end of the stimulus is the end of the test
          re = $fscanf(exp_fd, "%h\n", expv);
          if (re == 1) begin
            $display("error: expected file %s has more lines than stimulus file %s (%0d)",
                     exp_path, stim_path, cyc);
            file_error = 1;
          end
        end
      end else begin
        rst_n = 1'b1;
        re = $fscanf(exp_fd, "%h\n", expv);
        if (re != 1) begin
          done = 1;
          $display("error: expected file %s ends after %0d lines", exp_path, cyc);
          file_error = 1;
        end else begin
          #3;   // just before the rising edge at negedge + 5
          check_cycle(cyc);
          cyc = cyc + 1;
        end
      end
    end

    $fclose(stim_fd);
    $fclose(exp_fd);
    $display("%0d passed, %0d failed", passed, failed);
    if (failed != 0 || file_error != 0 || passed == 0) $fatal(1, "%m: FAILED");
    $finish;
  end
