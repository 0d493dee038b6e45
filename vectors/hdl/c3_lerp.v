`timescale 1ns/1ps
// c3_lerp -- one linear interpolation with one explicit round step.
//
//   acc = (a << WB) + w * (b - a)          exact, signed, AW+WB+2 bits
//   y   = round_MODE(acc / 2^K)   if K > 0 (c3_round, never overflows here)
//   y   = acc << -K               if K <= 0 (exact)
//
// a, b: unsigned AW-bit values with F fraction bits; w: unsigned WB-bit weight
// (value w / 2^WB, in [0,1)); acc has F+WB fraction bits; y has F+WB-K.
// Because y lies between a and b, OW = AW + max(0, -K) bits always suffice
// when the caller keeps the same integer bits.
module c3_lerp #(
    parameter AW   = 16,  // width of a and b
    parameter WB   = 8,   // weight width
    parameter K    = 4,   // fraction bits dropped (may be <= 0: shift left)
    parameter MODE = 2,   // rounding mode (c3_round)
    parameter OW   = 20   // output width
) (
    input  wire [AW-1:0] a,
    input  wire [AW-1:0] b,
    input  wire [WB-1:0] w,
    output wire [OW-1:0] y
);
    localparam ACCW = AW + WB + 2;

    wire signed [ACCW-1:0] ea  = $signed({{(ACCW-AW){1'b0}}, a});
    wire signed [ACCW-1:0] eb  = $signed({{(ACCW-AW){1'b0}}, b});
    wire signed [ACCW-1:0] ew  = $signed({{(ACCW-WB){1'b0}}, w});
    // 0 <= acc <= (2^AW - 1) * 2^WB: the product w*(b-a) needs AW+WB+1 bits
    // signed, the sum the same; ACCW has one bit to spare.
    wire signed [ACCW-1:0] acc = (ea <<< WB) + (eb - ea) * ew;

    generate
        if (K > 0) begin : g_round
            c3_round #(.IW(ACCW), .K(K), .MODE(MODE), .OW(OW), .OSIGNED(0), .SAT(1)) u_round (
                .x(acc), .y(y)
            );
        end else begin : g_shift
            /* verilator lint_off UNUSEDSIGNAL */
            wire [ACCW-K:0] ext = {{(1 - K){1'b0}}, acc};
            wire [ACCW-K:0] sh  = ext << (-K);
            /* verilator lint_on UNUSEDSIGNAL */
            assign y = sh[OW-1:0];
        end
    endgenerate
endmodule
