`timescale 1ns/1ps
// persp_template -- one entry of a perspective region's template table
// (paper sections 2-4, Figures 3b and 4b; cube3_rtl::persp_template): the
// step of a ray of slope a0 at slice s and its relative (frustum) weight
// towards the neighbouring ray of slope a1 >= a0.
//   o      = o_req halved until (o << S) <= ((2^S - amax) << W); 0 if amax >= 2^S
//   pos(a) = (start << S) + a * (s*2^W + o)      signed, S+W fraction bits
//   xi(a)  = pos(a) >>> (S+W)                    floor
//   P0     = xi0 << (S+W) + (o << S) * (xi0(s+1) - xi0)
//   P1     = (1 + xi1) << (S+W) + (o << S) * (xi1(s+1) - xi1)
//   w      = ((pos(a0) - P0) << W) / (P1 - P0)   a W-step divider (floor)
// a0, a1: signed S+2 bits, value / 2^S in (-2, 2); amax: unsigned S+1 bits,
// the largest |a| of the region's tables; start (the table's sub-pixel
// start, 0 but in sub-pixel passes), o_req, o, w: unsigned W bits;
// s: N bits; xi: signed N+3 bits. Combinational.
module persp_template #(
    parameter S = 16,  // slope fraction bits
    parameter W = 8,   // weight bits
    parameter N = 9    // slice index bits
) (
    input  wire signed [S+1:0] a0, a1,
    input  wire        [S:0]   amax,
    input  wire        [W-1:0] start,
    input  wire        [W-1:0] o_req,
    input  wire        [N-1:0] s,
    output wire signed [N+2:0] xi,
    output wire        [W-1:0] w, o
);
    localparam F = S + W;

    // Eq. 3 for the region's largest slope m, in 64-bit arithmetic (m is an
    // argument, not read from the module: @* does not look into functions).
    function ok(input [W-1:0] oo, input [S:0] m);
        reg [63:0] lhs, rhs;
        begin
            lhs = {{(64-W){1'b0}}, oo} << S;
            rhs = ((64'd1 << S) - {{(63-S){1'b0}}, m}) << W;
            ok = ({{(63-S){1'b0}}, m} < (64'd1 << S)) && (lhs <= rhs);
        end
    endfunction

    reg [W-1:0] oa;
    reg found;
    integer k;
    always @* begin
        oa = {W{1'b0}};
        found = 1'b0;
        for (k = 0; k <= W; k = k + 1) begin
            if (!found && ok(o_req >> k, amax)) begin
                oa = o_req >> k;
                found = 1'b1;
            end
        end
    end
    assign o = oa;

    /* verilator lint_off UNUSEDSIGNAL */
    wire signed [63:0] b0 = $signed(({{(64-N){1'b0}}, s} << W) + {{(64-W){1'b0}}, oa});
    wire signed [63:0] b1 = b0 + $signed(64'd1 << W);
    wire signed [63:0] sa0 = {{(62-S){a0[S+1]}}, a0};
    wire signed [63:0] sa1 = {{(62-S){a1[S+1]}}, a1};
    wire signed [63:0] st = $signed({{(64-W){1'b0}}, start} << S);
    wire signed [63:0] p00 = st + sa0 * b0;
    wire signed [63:0] p01 = st + sa0 * b1;
    wire signed [63:0] p10 = st + sa1 * b0;
    wire signed [63:0] p11 = st + sa1 * b1;
    wire signed [63:0] x00 = p00 >>> F;
    wire signed [63:0] x01 = p01 >>> F;
    wire signed [63:0] x10 = p10 >>> F;
    wire signed [63:0] x11 = p11 >>> F;
    wire signed [63:0] osh = $signed({{(64-W){1'b0}}, oa} << S);
    wire signed [63:0] c0 = (x00 <<< F) + osh * (x01 - x00);
    wire signed [63:0] c1 = ((x10 + 64'sd1) <<< F) + osh * (x11 - x10);
    wire [63:0] num = $unsigned(p00 - c0);
    wire [63:0] den = $unsigned(c1 - c0);
    wire [63:0] q = (num << W) / den;
    /* verilator lint_on UNUSEDSIGNAL */
    assign xi = x00[N+2:0];
    assign w  = (q > {{(64-W){1'b0}}, {W{1'b1}}}) ? {W{1'b1}} : q[W-1:0];
endmodule
