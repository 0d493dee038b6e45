`timescale 1ns/1ps
// rpc_tree -- a Ray Projection Cone of N leaves (paper sections 2, 5): a binary
// tree of rpc_node (Eq. 1) with the leaves in traversal order (leaf 0 in front).
// Level 0 holds the leaves; node i of level l combines nodes 2i (left, front)
// and 2i+1 (right) of level l-1. That association order is part of the result.
// leaves: N x {alpha, r, g, b}, each L+1 bits (L <= A fraction bits), leaf 0
// in the top bits; each value enters the tree shifted up by A-L (exact), so a
// tree wider than its leaves (widths.tree_bits > alpha_bits) rounds every
// node at 2^-A. L = A (the default) is the plain tree.
// levels: the internal nodes (levels 1 .. log2(N) - 1, N - 2 nodes), level 1
// in the top bits, node 0 of a level first, each {alpha, r, g, b}; one
// unused bit when N = 2 (no internal level). For seeing inside: a mismatch
// names the level that went wrong.
module rpc_tree #(
    parameter A = 12,  // fraction bits (1.0 = 2^A)
    parameter Q = 2,   // rounding mode of every node
    parameter N = 8,   // leaves, a power of two
    parameter L = A    // the leaves' fraction bits, L <= A
) (
    input  wire [N*4*(L+1)-1:0] leaves,
    output wire [A:0]           a, r, g, b,
    output wire [((N > 2) ? (N - 2) * 4 * (A + 1) : 1)-1:0] levels
);
    localparam IW = (N > 2) ? (N - 2) * 4 * (A + 1) : 1;
    localparam E = A + 1;
    localparam EL = L + 1;
    localparam D = $clog2(N);
    genvar l, i, c;
    generate
        for (l = 0; l <= D; l = l + 1) begin : g_lvl
            // Element k of a level sits at bits [(count-1-k)*4E +: 4E].
            wire [(N >> l)*4*E-1:0] v;
            if (l == 0) begin : g_leaves
                // Channel c of leaf i (alpha first) widened to A+1 bits.
                for (i = 0; i < N; i = i + 1) begin : g_leaf
                    for (c = 0; c < 4; c = c + 1) begin : g_ch
                        wire [L:0] x = leaves[(N-1-i)*4*EL + (3-c)*EL +: EL];
                        if (A == L) begin : g_same
                            assign v[(N-1-i)*4*E + (3-c)*E +: E] = x;
                        end else begin : g_up
                            // x * 2^(A-L): the value unchanged, A fraction bits.
                            assign v[(N-1-i)*4*E + (3-c)*E +: E] = {x, {(A - L){1'b0}}};
                        end
                    end
                end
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
    assign {a, r, g, b} = g_lvl[D].v;
    generate
        if (N > 2) begin : g_internal
            for (l = 1; l < D; l = l + 1) begin : g_out
                // Level l starts after levels 1 .. l-1: N - (N >> (l-1)) nodes.
                localparam TOP = IW - (N - (N >> (l - 1))) * 4 * E;
                assign levels[TOP-1 -: (N >> l) * 4 * E] = g_lvl[l].v;
            end
        end else begin : g_none
            assign levels = 1'b0;
        end
    endgenerate
endmodule
