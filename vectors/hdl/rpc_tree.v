`timescale 1ns/1ps
// rpc_tree -- a Ray Projection Cone of N leaves (paper sections 2, 5): a binary
// tree of rpc_node (Eq. 1) with the leaves in traversal order (leaf 0 in front).
// Level 0 holds the leaves; node i of level l combines nodes 2i (left, front)
// and 2i+1 (right) of level l-1. That association order is part of the result.
// leaves: N x {alpha, r, g, b}, each A+1 bits, leaf 0 in the top bits.
// levels: the internal nodes (levels 1 .. log2(N) - 1, N - 2 nodes), level 1
// in the top bits, node 0 of a level first, each {alpha, r, g, b}; one
// unused bit when N = 2 (no internal level). For seeing inside: a mismatch
// names the level that went wrong.
module rpc_tree #(
    parameter A = 12,  // fraction bits (1.0 = 2^A)
    parameter Q = 2,   // rounding mode of every node
    parameter N = 8    // leaves, a power of two
) (
    input  wire [N*4*(A+1)-1:0] leaves,
    output wire [A:0]           a, r, g, b,
    output wire [((N > 2) ? (N - 2) * 4 * (A + 1) : 1)-1:0] levels
);
    localparam IW = (N > 2) ? (N - 2) * 4 * (A + 1) : 1;
    localparam E = A + 1;
    localparam L = $clog2(N);
    genvar l, i;
    generate
        for (l = 0; l <= L; l = l + 1) begin : g_lvl
            // Element k of a level sits at bits [(count-1-k)*4E +: 4E].
            wire [(N >> l)*4*E-1:0] v;
            if (l == 0) begin : g_leaves
                assign v = leaves;
            end else begin : g_nodes
                for (i = 0; i < (N >> l); i = i + 1) begin : g_node
                    localparam C = N >> (l - 1);  // elements of the level below
                    localparam O = ((N >> l) - 1 - i) * 4 * E;
                    wire [4*E-1:0] lc = g_lvl[l-1].v[(C-1-2*i)*4*E +: 4*E];
                    wire [4*E-1:0] rc = g_lvl[l-1].v[(C-2-2*i)*4*E +: 4*E];
                    rpc_node #(.A(A), .Q(Q)) u_node (
                        .la(lc[4*E-1 -: E]), .lr(lc[3*E-1 -: E]), .lg(lc[2*E-1 -: E]), .lb(lc[E-1 -: E]),
                        .ra(rc[4*E-1 -: E]), .rr(rc[3*E-1 -: E]), .rg(rc[2*E-1 -: E]), .rb(rc[E-1 -: E]),
                        .a(v[O+4*E-1 -: E]), .r(v[O+3*E-1 -: E]), .g(v[O+2*E-1 -: E]), .b(v[O+E-1 -: E])
                    );
                end
            end
        end
    endgenerate
    assign {a, r, g, b} = g_lvl[L].v;
    generate
        if (N > 2) begin : g_internal
            for (l = 1; l < L; l = l + 1) begin : g_out
                // Level l starts after levels 1 .. l-1: N - (N >> (l-1)) nodes.
                localparam TOP = IW - (N - (N >> (l - 1))) * 4 * E;
                assign levels[TOP-1 -: (N >> l) * 4 * E] = g_lvl[l].v;
            end
        end else begin : g_none
            assign levels = 1'b0;
        end
    endgenerate
endmodule
