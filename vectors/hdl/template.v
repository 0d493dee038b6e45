`timescale 1ns/1ps
// template -- one step of the discrete-ray template (paper sections 2-3;
// cube3_rtl::template): a fixed-point DDA for slice s of a parallel view.
//   o       = o_req halved until Eq. 3 holds: (o << S) <= ((2^S - d) << W) for d = dx, dy
//   pos(s)  = d * (s*2^W + o)                  S+W fraction bits
//   x       = pos(s) >> (S+W),  f = pos(s) mod 2^(S+W)
//   wx      = (f - (o << S) * (x(s+1) - x)) >> S
// dx, dy: unsigned S+1 bits, value / 2^S in [0, 1] (1.0 = 2^S); o_req, o, wx,
// wy: unsigned W bits; s: N bits; x, y: N+1 bits. Combinational.
module template #(
    parameter S = 16,  // shear fraction bits
    parameter W = 8,   // weight bits
    parameter N = 9    // slice index bits
) (
    input  wire [S:0]   dx, dy,
    input  wire [W-1:0] o_req,
    input  wire [N-1:0] s,
    output wire [N:0]   x, y,
    output wire [W-1:0] wx, wy, o
);
    // Eq. 3 for one shear, in 64-bit arithmetic.
    function ok(input [W-1:0] oo, input [S:0] d);
        reg [63:0] lhs, rhs;
        begin
            lhs = {{(64-W){1'b0}}, oo} << S;
            rhs = ((64'd1 << S) - {{(63-S){1'b0}}, d}) << W;
            ok = (lhs <= rhs);
        end
    endfunction

    reg [W-1:0] oa;
    reg found;
    integer k;
    always @* begin
        oa = {W{1'b0}};
        found = 1'b0;
        for (k = 0; k <= W; k = k + 1) begin
            if (!found && ok(o_req >> k, dx) && ok(o_req >> k, dy)) begin
                oa = o_req >> k;
                found = 1'b1;
            end
        end
    end
    assign o = oa;

    /* verilator lint_off UNUSEDSIGNAL */
    wire [63:0] base0 = ({{(64-N){1'b0}}, s} << W) + {{(64-W){1'b0}}, oa};
    wire [63:0] base1 = base0 + (64'd1 << W);
    wire [63:0] px  = {{(63-S){1'b0}}, dx} * base0;
    wire [63:0] px1 = {{(63-S){1'b0}}, dx} * base1;
    wire [63:0] py  = {{(63-S){1'b0}}, dy} * base0;
    wire [63:0] py1 = {{(63-S){1'b0}}, dy} * base1;
    wire [63:0] xi  = px >> (S + W);
    wire [63:0] xi1 = px1 >> (S + W);
    wire [63:0] yi  = py >> (S + W);
    wire [63:0] yi1 = py1 >> (S + W);
    wire [63:0] fmask = (64'd1 << (S + W)) - 64'd1;
    wire [63:0] osh = {{(64-W){1'b0}}, oa} << S;
    wire [63:0] wxf = ((px & fmask) - osh * (xi1 - xi)) >> S;
    wire [63:0] wyf = ((py & fmask) - osh * (yi1 - yi)) >> S;
    /* verilator lint_on UNUSEDSIGNAL */
    assign x  = xi[N:0];
    assign y  = yi[N:0];
    assign wx = wxf[W-1:0];
    assign wy = wyf[W-1:0];
endmodule
