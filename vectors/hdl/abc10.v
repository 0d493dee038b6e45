`timescale 1ns/1ps
// abc10 -- ABC gradient, 10-neighbourhood (paper section 4, Fig. 10; docs/abc.md):
// the four neighbouring rays are resampled at the points orthogonal to the ray
// with one linear interpolation each (weights constant per view), then
// central differences:
//   du = lerp(up0, up1, wu) - lerp(um0, um1, wu)
//   dv = lerp(vp0, vp1, wv) - lerp(vm0, vm1, wv)
//   dr = rp - rm
// um = [ray r-1 at s, s+1], up = [ray r+1 at s, s-1] (likewise v).
// Samples: unsigned S bits (G fraction bits); weights: unsigned W bits;
// lerps rounded back to G fraction bits with mode Q (c3_round codes);
// outputs: signed S+1 bits, G fraction bits.
module abc10 #(
    parameter S = 20,  // sample width
    parameter W = 8,   // weight width
    parameter Q = 2    // rounding of the resampling lerps
) (
    input  wire [S-1:0]      rm, rp, um0, um1, up0, up1, vm0, vm1, vp0, vp1,
    input  wire [W-1:0]      wu, wv,
    output wire signed [S:0] du, dv, dr
);
    wire [S-1:0] um, up, vm, vp;
    c3_lerp #(.AW(S), .WB(W), .K(W), .MODE(Q), .OW(S)) u_um (.a(um0), .b(um1), .w(wu), .y(um));
    c3_lerp #(.AW(S), .WB(W), .K(W), .MODE(Q), .OW(S)) u_up (.a(up0), .b(up1), .w(wu), .y(up));
    c3_lerp #(.AW(S), .WB(W), .K(W), .MODE(Q), .OW(S)) u_vm (.a(vm0), .b(vm1), .w(wv), .y(vm));
    c3_lerp #(.AW(S), .WB(W), .K(W), .MODE(Q), .OW(S)) u_vp (.a(vp0), .b(vp1), .w(wv), .y(vp));
    assign du = $signed({1'b0, up}) - $signed({1'b0, um});
    assign dv = $signed({1'b0, vp}) - $signed({1'b0, vm});
    assign dr = $signed({1'b0, rp}) - $signed({1'b0, rm});
endmodule
