`timescale 1ns/1ps
// abc6 -- ABC gradient, 6-neighbourhood (paper section 4; docs/abc.md):
// central differences of interpolated samples, exact.
//   du = up - um   (neighbouring rays of the same plane)
//   dv = vp - vm   (the planes above / below)
//   dr = rp - rm   (next / previous sample of the ray)
// Samples: unsigned S bits (G fraction bits); outputs: signed S+1 bits, G fraction bits.
module abc6 #(
    parameter S = 20  // sample width
) (
    input  wire [S-1:0]      um, up, vm, vp, rm, rp,
    output wire signed [S:0] du, dv, dr
);
    assign du = $signed({1'b0, up}) - $signed({1'b0, um});
    assign dv = $signed({1'b0, vp}) - $signed({1'b0, vm});
    assign dr = $signed({1'b0, rp}) - $signed({1'b0, rm});
endmodule
