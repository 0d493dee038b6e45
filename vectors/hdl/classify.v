`timescale 1ns/1ps
// classify -- opacity and colour lookup by density (paper sections 2, 4):
// the sample's top L bits index a table of {alpha, r, g, b}, each A+1 bits,
// value raw / 2^A (1.0 = 2^A), colour premultiplied. The table is loaded
// from LUT_FILE ($readmemh, one entry a line, written by cube3 vectors).
module classify #(
    parameter S = 12,                      // sample width (TRILIN V + G)
    parameter L = 12,                      // index bits
    parameter A = 12,                      // fraction bits
    parameter LUT_FILE = "classify.lut.hex"
) (
    input  wire [S-1:0] sample,
    output wire [A:0]   a, r, g, b
);
    localparam E = A + 1;
    reg [4*E-1:0] lut [0:(1<<L)-1];
    initial $readmemh(LUT_FILE, lut);
    wire [L-1:0] idx;
    generate
        if (S >= L) begin : g_shift
            /* verilator lint_off UNUSEDSIGNAL */
            wire [S-1:0] s_all = sample;
            /* verilator lint_on UNUSEDSIGNAL */
            assign idx = s_all[S-1 -: L];
        end else begin : g_widen
            assign idx = {sample, {(L-S){1'b0}}};
        end
    endgenerate
    assign {a, r, g, b} = lut[idx];
endmodule
