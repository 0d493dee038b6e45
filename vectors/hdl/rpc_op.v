`timescale 1ns/1ps
// rpc_op -- one node of the Ray Projection Cone for the projections other
// than compositing (paper section 2; model cube3_rtl::rpc::NodeOp). Each
// child is a value of S bits and a flag; L is the front child.
//   OP 0 max   (MIP):           y = max(l, r)
//   OP 1 min   (MinIP):         y = min of the flagged values, the flagged one, or 0
//                               (flag = sample inside the volume)
//   OP 2 sum   (x-ray):         y = l + r, exact (S + 1 bits)
//   OP 3 first (first opaque):  y = lf ? l : r (flag = at or above the threshold)
// yf = lf | rf for every op. y has S + 1 bits (the top bit is 0 unless OP = 2).
module rpc_op #(
    parameter S = 20,  // value width
    parameter OP = 0   // operator, see above
) (
    input  wire [S-1:0] l, r,
    input  wire         lf, rf,
    output wire [S:0]   y,
    output wire         yf
);
    wire [S:0] le = {1'b0, l};
    wire [S:0] re = {1'b0, r};
    reg  [S:0] v;
    always @* begin
        case (OP)
            0: v = (le > re) ? le : re;
            1: v = (lf && rf) ? ((le < re) ? le : re) : lf ? le : rf ? re : {(S+1){1'b0}};
            2: v = le + re;
            default: v = lf ? le : re;
        endcase
    end
    assign y = v;
    assign yf = lf | rf;
endmodule
