`timescale 1ns/1ps
// trilin -- sheared tri-linear interpolation unit of Cube-3 (paper section 3,
// Figure 4): four Z-lerps with wz, two X-lerps with wx, one Y-lerp with wy.
// Bit-exact twin of cube3_rtl::trilin (docs/trilin.md specifies it).
//
//   z_ij   = lerp(p_ij0, p_ij1, wz)   V -> V+G bits, drops W-G bits (or shifts left)
//   x_j    = lerp(z_0j,  z_1j,  wx)   V+G bits, drops W bits
//   sample = lerp(x_0,   x_1,   wy)   V+G bits, drops W bits
//
// Voxels: unsigned V bits. Weights: unsigned W bits, value w / 2^W in [0,1).
// sample: unsigned V+G bits with G fraction bits. No stage can overflow.
// Combinational (a pipelined version registers z, x and sample).
module trilin #(
    parameter V  = 16,  // voxel bits, 1..32
    parameter W  = 8,   // weight bits, 1..24
    parameter G  = 4,   // guard fraction bits, 0..min(24, 32-V)
    parameter QZ = 2,   // rounding of the Z-lerps (0 trunc, 1 toward-zero, 2 half-up, 3 half-even)
    parameter QX = 2,   // rounding of the X-lerps
    parameter QY = 2    // rounding of the Y-lerp
) (
    input  wire [V-1:0]   p000, p100, p010, p110,  // front plane
    input  wire [V-1:0]   p001, p101, p011, p111,  // back plane
    input  wire [W-1:0]   wz, wx, wy,
    output wire [V+G-1:0] sample
);
    localparam S = V + G;

    wire [S-1:0] z00, z10, z01, z11, x0, x1;

    c3_lerp #(.AW(V), .WB(W), .K(W - G), .MODE(QZ), .OW(S)) u_z00 (.a(p000), .b(p001), .w(wz), .y(z00));
    c3_lerp #(.AW(V), .WB(W), .K(W - G), .MODE(QZ), .OW(S)) u_z10 (.a(p100), .b(p101), .w(wz), .y(z10));
    c3_lerp #(.AW(V), .WB(W), .K(W - G), .MODE(QZ), .OW(S)) u_z01 (.a(p010), .b(p011), .w(wz), .y(z01));
    c3_lerp #(.AW(V), .WB(W), .K(W - G), .MODE(QZ), .OW(S)) u_z11 (.a(p110), .b(p111), .w(wz), .y(z11));

    c3_lerp #(.AW(S), .WB(W), .K(W), .MODE(QX), .OW(S)) u_x0 (.a(z00), .b(z10), .w(wx), .y(x0));
    c3_lerp #(.AW(S), .WB(W), .K(W), .MODE(QX), .OW(S)) u_x1 (.a(z01), .b(z11), .w(wx), .y(x1));

    c3_lerp #(.AW(S), .WB(W), .K(W), .MODE(QY), .OW(S)) u_y (.a(x0), .b(x1), .w(wy), .y(sample));
endmodule
