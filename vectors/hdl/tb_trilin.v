`timescale 1ns/1ps
// tb_trilin -- runs a cube3 TRILIN vector set (cube3 vectors --unit trilin).
//
//   +STIM=<trilin.stim.hex> +EXPECT=<trilin.expect.hex> [+RESP=<file>] [+VCD=<file>]
//
// DEPTH must equal the manifest's count; the unit's parameters must match the
// manifest's params (the cube3 hdl-sim runner sets both). Ends with the line
// "N passed, M failed"; any mismatch is fatal (non-zero exit).
module tb_trilin;
    parameter V      = 16;
    parameter W      = 8;
    parameter G      = 4;
    parameter QZ     = 2;
    parameter QX     = 2;
    parameter QY     = 2;
    parameter DEPTH  = 1;   // vectors in the set
    parameter MAXERR = 10;  // mismatches printed in full
    parameter INTERNAL = 0; // 1: the expect word also holds z00 z10 z01 z11 x0 x1 (before sample)

    localparam SW = 8 * V + 3 * W;  // stimulus word: p000 .. p111 wz wx wy, MSB first
    localparam S  = V + G;          // one stage output / the sample
    localparam OW = (INTERNAL != 0) ? 7 * S : S;  // expect word

    reg [SW-1:0] stim [0:DEPTH-1];
    reg [OW-1:0] expv [0:DEPTH-1];
    reg [OW-1:0] resp [0:DEPTH-1];
    reg [SW-1:0] cur;
    wire [S-1:0] sample;
    wire [OW-1:0] got;
    generate
        if (INTERNAL != 0) begin : g_internal
            // The stage outputs, by hierarchical reference into the DUT.
            assign got = {dut.z00, dut.z10, dut.z01, dut.z11, dut.x0, dut.x1, sample};
        end else begin : g_sample
            assign got = sample;
        end
    endgenerate

    reg [8*1024-1:0] stim_file, exp_file, resp_file, vcd_file;
    integer i, fails;
    /* verilator lint_off UNUSEDSIGNAL */
    reg [8*S-1:0] e8, g8;
    /* verilator lint_on UNUSEDSIGNAL */

    trilin #(.V(V), .W(W), .G(G), .QZ(QZ), .QX(QX), .QY(QY)) dut (
        .p000(cur[SW-1-0*V -: V]), .p100(cur[SW-1-1*V -: V]),
        .p010(cur[SW-1-2*V -: V]), .p110(cur[SW-1-3*V -: V]),
        .p001(cur[SW-1-4*V -: V]), .p101(cur[SW-1-5*V -: V]),
        .p011(cur[SW-1-6*V -: V]), .p111(cur[SW-1-7*V -: V]),
        .wz(cur[3*W-1 -: W]), .wx(cur[2*W-1 -: W]), .wy(cur[W-1 -: W]),
        .sample(sample)
    );

    initial begin
        if (!$value$plusargs("STIM=%s", stim_file)) $fatal(1, "tb_trilin: +STIM=<file> is required");
        if (!$value$plusargs("EXPECT=%s", exp_file)) $fatal(1, "tb_trilin: +EXPECT=<file> is required");
        if ($value$plusargs("VCD=%s", vcd_file)) begin
            $dumpfile(vcd_file);
            $dumpvars(0, tb_trilin);
        end
        $readmemh(stim_file, stim, 0, DEPTH - 1);
        $readmemh(exp_file, expv, 0, DEPTH - 1);
        fails = 0;
        for (i = 0; i < DEPTH; i = i + 1) begin
            cur = stim[i];
            #1;
            resp[i] = got;
            if (got !== expv[i]) begin
                fails = fails + 1;
                if (fails <= MAXERR)
                    $display("MISMATCH trilin vector %0d: p000=%h p100=%h p010=%h p110=%h p001=%h p101=%h p011=%h p111=%h wz=%h wx=%h wy=%h | sample expected %h got %h",
                             i, cur[SW-1-0*V -: V], cur[SW-1-1*V -: V], cur[SW-1-2*V -: V], cur[SW-1-3*V -: V],
                             cur[SW-1-4*V -: V], cur[SW-1-5*V -: V], cur[SW-1-6*V -: V], cur[SW-1-7*V -: V],
                             cur[3*W-1 -: W], cur[2*W-1 -: W], cur[W-1 -: W], expv[i][S-1:0], sample);
                if ((INTERNAL != 0) && fails <= MAXERR) begin
                    // Widened copies so the stage slices are in range for any OW.
                    e8 = {{(8*S-OW){1'b0}}, expv[i]};
                    g8 = {{(8*S-OW){1'b0}}, got};
                    $display("MISMATCH trilin vector %0d stages expected/got: z00 %h/%h z10 %h/%h z01 %h/%h z11 %h/%h x0 %h/%h x1 %h/%h",
                             i, e8[7*S-1 -: S], g8[7*S-1 -: S], e8[6*S-1 -: S], g8[6*S-1 -: S],
                             e8[5*S-1 -: S], g8[5*S-1 -: S], e8[4*S-1 -: S], g8[4*S-1 -: S],
                             e8[3*S-1 -: S], g8[3*S-1 -: S], e8[2*S-1 -: S], g8[2*S-1 -: S]);
                end
            end
        end
        if ($value$plusargs("RESP=%s", resp_file)) $writememh(resp_file, resp, 0, DEPTH - 1);
        $display("%0d passed, %0d failed", DEPTH - fails, fails);
        if (fails != 0) $fatal(1, "tb_trilin: %0d of %0d vectors mismatch", fails, DEPTH);
        $finish;
    end
endmodule
