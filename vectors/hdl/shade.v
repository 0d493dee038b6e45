`timescale 1ns/1ps
// shade -- Phong shading of a classified sample from its ABC gradient
// (paper section 4; docs/shade.md; bit-exact model cube3_rtl::shade).
// Combinational. Per sample:
//   1. g = round_half_up((T . D) / 2^(IF+FT-GG))   gradient, GG fraction bits
//   2. q = g.g                                     exact
//   3. k = smallest even shift with q >> k < 2^R;  m = round_half_up(q / 2^k)
//      rsq = RSQ[m] = round(2^P / sqrt(m))         (table, 2^R + 1 entries)
//   4. diff = min(2^A, round(|g.L| * rsq / 2^(FL + P + k/2 - A)))   |n.L|
//      nh   = the same with H                                         |n.H|
//   5. spec = SPC[nh] = round((nh/2^A)^n * 2^A)    (table, 2^A + 1 entries)
//   6. I = ka + rnd(kd*diff), S = rnd(ks*spec), c' = min(a, rnd(c*I) + rnd(a*S))
//      with rnd(x) = (x + 2^(A-1)) >> A; alpha passes unchanged.
// D = (du, dv, dr): signed IN bits, IF fraction bits (the ABC outputs).
// T: signed FT+2 bits, FT fraction bits (|t| < 2). L, H: signed FL+2 bits.
// Colours, alpha, coefficients: unsigned A+1 bits, 1.0 = 2^A, premultiplied.
module shade #(
    parameter IN = 21,  // width of du, dv, dr
    parameter IF = 4,   // their fraction bits
    parameter FT = 14,  // transform coefficient fraction bits
    parameter GG = 6,   // gradient fraction bits (GG <= IF + FT)
    parameter FL = 14,  // light / half-way vector fraction bits
    parameter R = 12,   // rsqrt table index bits
    parameter P = 18,   // rsqrt table entry fraction bits
    parameter A = 12,   // colour fraction bits
    parameter RSQ_FILE = "shade.rsq.hex",
    parameter SPC_FILE = "shade.spc.hex"
) (
    input  wire signed [IN-1:0] du, dv, dr,
    input  wire        [A:0]    ia, ir, ig, ib,
    input  wire signed [FT+1:0] t00, t01, t02, t10, t11, t12, t20, t21, t22,
    input  wire signed [FL+1:0] l0, l1, l2, h0, h1, h2,
    input  wire        [A:0]    ka, kd, ks,
    output wire        [A:0]    a, r, g, b
);
    localparam SH = IF + FT - GG;   // bits the transform drops
    localparam SW = IN + FT + 4;    // sum of three products
    localparam GW = SW - SH + 1;    // gradient width (signed), with the rounding carry
    localparam QW = 2 * GW + 2;     // |g|^2
    localparam KMAX = QW + (QW % 2);
    localparam DW = GW + FL + 4;    // g.L (signed)
    localparam XW = DW + P + 1;     // |g.L| * rsq

    reg [P:0] rsq_t [0:(1<<R)];
    reg [A:0] spc_t [0:(1<<A)];
    initial begin
        $readmemh(RSQ_FILE, rsq_t);
        $readmemh(SPC_FILE, spc_t);
    end

    // 1. Transform.
    // Functions take every signal they read as an argument, so that
    // continuous assignments re-evaluate when any of them changes.
    function signed [GW-1:0] xform(input signed [FT+1:0] c0, c1, c2,
                                   input signed [IN-1:0] e0, e1, e2);
        reg signed [SW-1:0] acc;
        /* verilator lint_off UNUSEDSIGNAL */
        reg signed [SW:0] rnd;  // only GW bits are kept: the value fits
        /* verilator lint_on UNUSEDSIGNAL */
        begin
            acc = $signed({{(SW-FT-2){c0[FT+1]}}, c0}) * $signed({{(SW-IN){e0[IN-1]}}, e0})
                + $signed({{(SW-FT-2){c1[FT+1]}}, c1}) * $signed({{(SW-IN){e1[IN-1]}}, e1})
                + $signed({{(SW-FT-2){c2[FT+1]}}, c2}) * $signed({{(SW-IN){e2[IN-1]}}, e2});
            if (SH == 0)
                rnd = {acc[SW-1], acc};
            else
                rnd = ($signed({acc[SW-1], acc}) + ($signed({{SW{1'b0}}, 1'b1}) <<< (SH == 0 ? 0 : SH - 1))) >>> SH;
            xform = rnd[GW-1:0];
        end
    endfunction

    wire signed [GW-1:0] g0 = xform(t00, t01, t02, du, dv, dr);
    wire signed [GW-1:0] g1 = xform(t10, t11, t12, du, dv, dr);
    wire signed [GW-1:0] g2 = xform(t20, t21, t22, du, dv, dr);

    // 2. Magnitude.
    wire signed [2*GW-1:0] s0 = g0 * g0;
    wire signed [2*GW-1:0] s1 = g1 * g1;
    wire signed [2*GW-1:0] s2 = g2 * g2;
    wire [QW-1:0] q = {2'b00, s0} + {2'b00, s1} + {2'b00, s2};

    // 3. Normalization shift and rsqrt index.
    integer kk;
    reg [7:0] k;
    always @* begin
        k = 8'd0;
        for (kk = KMAX; kk >= 0; kk = kk - 2)
            if ((q >> kk) < (1 << R)) k = kk[7:0];
    end
    wire [QW:0] q_half = (k == 8'd0) ? {QW+1{1'b0}} : ({{QW{1'b0}}, 1'b1} << (k - 8'd1));
    /* verilator lint_off UNUSEDSIGNAL */
    wire [QW:0] q_rnd = ({1'b0, q} + q_half) >> k;  // < 2^R + 1 by the choice of k
    /* verilator lint_on UNUSEDSIGNAL */
    wire [R:0]  m = q_rnd[R:0];
    wire [P:0]  rsq = rsq_t[m];
    wire        zero = (q == {QW{1'b0}});

    // 4. |n.L| and |n.H|.
    function [A:0] normalized(input signed [FL+1:0] v0, v1, v2,
                              input signed [GW-1:0] f0, f1, f2,
                              input [P:0] rs, input [7:0] kh);
        reg signed [DW-1:0] dot;
        reg [DW-1:0] mag;
        reg [XW-1:0] x, half;
        reg [XW-1:0] y;
        integer sh;
        begin
            dot = $signed({{(DW-GW){f0[GW-1]}}, f0}) * $signed({{(DW-FL-2){v0[FL+1]}}, v0})
                + $signed({{(DW-GW){f1[GW-1]}}, f1}) * $signed({{(DW-FL-2){v1[FL+1]}}, v1})
                + $signed({{(DW-GW){f2[GW-1]}}, f2}) * $signed({{(DW-FL-2){v2[FL+1]}}, v2});
            mag = dot[DW-1] ? -dot : dot;
            x = {{(XW-DW){1'b0}}, mag} * {{(XW-P-1){1'b0}}, rs};
            sh = FL + P + {24'd0, kh} / 2 - A;
            half = {{(XW-1){1'b0}}, 1'b1} << (sh - 1);
            y = (x + half) >> sh;
            normalized = (y > (1 << A)) ? (1 << A) : y[A:0];
        end
    endfunction

    wire [A:0] diff = zero ? {A+1{1'b0}} : normalized(l0, l1, l2, g0, g1, g2, rsq, k);
    wire [A:0] nh   = zero ? {A+1{1'b0}} : normalized(h0, h1, h2, g0, g1, g2, rsq, k);

    // 5. Specular power.
    wire [A:0] spec = spc_t[nh];

    // 6. Colour.
    function [2*A+3:0] rnd(input [2*A+3:0] x);
        rnd = (x + (1 << (A - 1))) >> A;
    endfunction
    wire [2*A+3:0] kd_diff = {{(A+3){1'b0}}, kd} * {{(A+3){1'b0}}, diff};
    wire [2*A+3:0] ks_spec = {{(A+3){1'b0}}, ks} * {{(A+3){1'b0}}, spec};
    wire [2*A+3:0] i_sum = {{(A+3){1'b0}}, ka} + rnd(kd_diff);
    wire [2*A+3:0] s_sum = rnd(ks_spec);
    wire [2*A+3:0] hl = rnd({{(A+3){1'b0}}, ia} * s_sum);
    function [A:0] chan(input [A:0] c, input [A:0] al,
                        input [2*A+3:0] isum, input [2*A+3:0] hlt);
        reg [2*A+3:0] v;
        begin
            v = rnd({{(A+3){1'b0}}, c} * isum) + hlt;
            chan = (v > {{(A+3){1'b0}}, al}) ? al : v[A:0];
        end
    endfunction
    assign a = ia;
    assign r = chan(ir, ia, i_sum, hl);
    assign g = chan(ig, ia, i_sum, hl);
    assign b = chan(ib, ia, i_sum, hl);
endmodule
