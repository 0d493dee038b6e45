`timescale 1ns/1ps
// c3_round -- drop K >= 1 fraction bits of a signed IW-bit value with rounding
// mode MODE, then fit the result to OW bits (OSIGNED: two's complement) with
// saturation (SAT=1) or wrap (SAT=0). Combinational.
//
// MODE (the Rust model's cube3_rtl::fx::Quant codes):
//   0 trunc       towards -inf          y = x >>> K
//   1 toward-zero towards zero          y = x >>> K, +1 if x < 0 and r != 0
//   2 half-up     nearest, ties to +inf y = (x >>> K) + r[K-1]
//   3 half-even   nearest, ties to even y = (x >>> K) + (r > H || (r == H && t[0]))
// where r = x[K-1:0] are the dropped bits and H = 2^(K-1).
module c3_round #(
    parameter IW      = 16,  // input width (signed)
    parameter K       = 1,   // fraction bits dropped, 1 <= K < IW
    parameter MODE    = 2,   // rounding mode, see above
    parameter OW      = 8,   // output width
    parameter OSIGNED = 0,   // 1: output is two's complement
    parameter SAT     = 1    // 1: saturate, 0: wrap
) (
    input  wire signed [IW-1:0] x,
    output wire        [OW-1:0] y
);
    localparam TW = IW - K + 1;  // truncated value plus one bit for the carry
    localparam [K-1:0] H = 1 << (K - 1);

    /* verilator lint_off UNUSEDSIGNAL */
    wire signed [IW-1:0] xs = x >>> K;
    wire signed [TW-1:0] t = xs[TW-1:0];  // value fits IW-K signed bits
    /* verilator lint_on UNUSEDSIGNAL */
    wire        [K-1:0]  r = x[K-1:0];

    reg up;
    /* verilator lint_off CMPCONST */  // r > H is constant when K = 1
    always @* begin
        case (MODE)
            0: up = 1'b0;
            1: up = x[IW-1] && (r != {K{1'b0}});
            2: up = r[K-1];
            default: up = (r > H) || ((r == H) && t[0]);
        endcase
    end
    /* verilator lint_on CMPCONST */

    wire signed [TW-1:0] v = t + $signed({{(TW-1){1'b0}}, up});

    // Overflow: compare against the output range in 64-bit arithmetic.
    wire signed [63:0] vw = {{(64-TW){v[TW-1]}}, v};
    localparam signed [63:0] OMIN = OSIGNED ? -(64'sd1 <<< (OW - 1)) : 64'sd0;
    localparam signed [63:0] OMAX = OSIGNED ? (64'sd1 <<< (OW - 1)) - 64'sd1 : (64'sd1 <<< OW) - 64'sd1;
    /* verilator lint_off UNUSEDSIGNAL */
    wire signed [63:0] sat = (vw < OMIN) ? OMIN : (vw > OMAX) ? OMAX : vw;
    wire        [63:0] sel = SAT ? sat : vw;
    /* verilator lint_on UNUSEDSIGNAL */
    assign y = sel[OW-1:0];
endmodule
