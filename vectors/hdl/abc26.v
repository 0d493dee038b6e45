`timescale 1ns/1ps
// abc26 -- ABC gradient, 26-neighbourhood (paper Eq. 4 in 3D; docs/abc.md), exact.
// Inputs p<i><j><k>: the 3x3x3 block of interpolated samples, digits 0..2 for
// offsets -1..1 along u (rays), v (planes), r (along the ray); the centre p111
// is not used. d_a = sum over the 9 pairs across axis a of w*(p(+1) - p(-1)),
// w = 4, 2, 1 for Manhattan distance 1, 2, 3 (the paper's 1, 1/2, 1/4 times 4).
// Samples: unsigned S bits, G fraction bits; outputs: signed S+5 bits, G+2 fraction bits.
module abc26 #(
    parameter S = 20  // sample width
) (
    input  wire [S-1:0]        p000,
    input  wire [S-1:0]        p100,
    input  wire [S-1:0]        p200,
    input  wire [S-1:0]        p010,
    input  wire [S-1:0]        p110,
    input  wire [S-1:0]        p210,
    input  wire [S-1:0]        p020,
    input  wire [S-1:0]        p120,
    input  wire [S-1:0]        p220,
    input  wire [S-1:0]        p001,
    input  wire [S-1:0]        p101,
    input  wire [S-1:0]        p201,
    input  wire [S-1:0]        p011,
    input  wire [S-1:0]        p211,
    input  wire [S-1:0]        p021,
    input  wire [S-1:0]        p121,
    input  wire [S-1:0]        p221,
    input  wire [S-1:0]        p002,
    input  wire [S-1:0]        p102,
    input  wire [S-1:0]        p202,
    input  wire [S-1:0]        p012,
    input  wire [S-1:0]        p112,
    input  wire [S-1:0]        p212,
    input  wire [S-1:0]        p022,
    input  wire [S-1:0]        p122,
    input  wire [S-1:0]        p222,
    output wire signed [S+4:0] du, dv, dr
);
    localparam E = S + 5;
    // Zero-extend a sample to E bits, signed.
    function signed [E-1:0] ext(input [S-1:0] x);
        ext = $signed({{(E-S){1'b0}}, x});
    endfunction
    assign du = (ext(p200) - ext(p000))
               + ((ext(p201) - ext(p001)) <<< 1)
               + (ext(p202) - ext(p002))
               + ((ext(p210) - ext(p010)) <<< 1)
               + ((ext(p211) - ext(p011)) <<< 2)
               + ((ext(p212) - ext(p012)) <<< 1)
               + (ext(p220) - ext(p020))
               + ((ext(p221) - ext(p021)) <<< 1)
               + (ext(p222) - ext(p022));
    assign dv = (ext(p020) - ext(p000))
               + ((ext(p021) - ext(p001)) <<< 1)
               + (ext(p022) - ext(p002))
               + ((ext(p120) - ext(p100)) <<< 1)
               + ((ext(p121) - ext(p101)) <<< 2)
               + ((ext(p122) - ext(p102)) <<< 1)
               + (ext(p220) - ext(p200))
               + ((ext(p221) - ext(p201)) <<< 1)
               + (ext(p222) - ext(p202));
    assign dr = (ext(p002) - ext(p000))
               + ((ext(p012) - ext(p010)) <<< 1)
               + (ext(p022) - ext(p020))
               + ((ext(p102) - ext(p100)) <<< 1)
               + ((ext(p112) - ext(p110)) <<< 2)
               + ((ext(p122) - ext(p120)) <<< 1)
               + (ext(p202) - ext(p200))
               + ((ext(p212) - ext(p210)) <<< 1)
               + (ext(p222) - ext(p220));
endmodule
