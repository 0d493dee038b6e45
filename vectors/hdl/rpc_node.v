`timescale 1ns/1ps
// rpc_node -- one compositing node of the Ray Projection Cone (paper Eq. 1):
//   t  = 2^A - la                       (A+1 bits, 0..2^A)
//   C' = C_L + round(t * C_R / 2^A)     per channel r, g, b and for alpha
// Values: unsigned A+1 bits, value raw / 2^A, 1.0 = 2^A (the carry bit);
// colours premultiplied (c <= alpha). No overflow: round(t*x/2^A) <= t.
// Q: rounding mode (c3_round codes).
module rpc_node #(
    parameter A = 12,  // fraction bits
    parameter Q = 2    // rounding mode
) (
    input  wire [A:0] la, lr, lg, lb,  // left (front) child
    input  wire [A:0] ra, rr, rg, rb,  // right (back) child
    output wire [A:0] a, r, g, b
);
    localparam PW = 2 * A + 3;  // product width, signed, one spare bit
    wire [A:0] t = (1 << A) - la;
    wire [A:0] ma, mr, mg, mb;
    // 2A+2-bit unsigned products (the assignment context widens t and x first).
    wire [2*A+1:0] xa = t * ra;
    wire [2*A+1:0] xr = t * rr;
    wire [2*A+1:0] xg = t * rg;
    wire [2*A+1:0] xb = t * rb;
    wire signed [PW-1:0] pa = $signed({1'b0, xa});
    wire signed [PW-1:0] pr = $signed({1'b0, xr});
    wire signed [PW-1:0] pg = $signed({1'b0, xg});
    wire signed [PW-1:0] pb = $signed({1'b0, xb});
    c3_round #(.IW(PW), .K(A), .MODE(Q), .OW(A+1), .OSIGNED(0), .SAT(1)) u_a (.x(pa), .y(ma));
    c3_round #(.IW(PW), .K(A), .MODE(Q), .OW(A+1), .OSIGNED(0), .SAT(1)) u_r (.x(pr), .y(mr));
    c3_round #(.IW(PW), .K(A), .MODE(Q), .OW(A+1), .OSIGNED(0), .SAT(1)) u_g (.x(pg), .y(mg));
    c3_round #(.IW(PW), .K(A), .MODE(Q), .OW(A+1), .OSIGNED(0), .SAT(1)) u_b (.x(pb), .y(mb));
    assign a = la + ma;
    assign r = lr + mr;
    assign g = lg + mg;
    assign b = lb + mb;
endmodule
