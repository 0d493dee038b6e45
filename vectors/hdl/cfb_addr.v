`timescale 1ns/1ps
// cfb_addr -- skewed memory of the Cubic Frame Buffer (paper section 5, ref. 7):
// voxel (x, y, z) of an NMOD^3 volume is in module k = (x + y + z) mod NMOD ("bank") at
// address x + NMOD*y, so any beam of NMOD voxels along x, y or z meets every
// module once. Coordinates: unsigned B = ceil(log2 NMOD) bits, < NMOD.
module cfb_addr #(
    parameter NMOD = 256,  // modules = volume extent
    parameter B    = 8     // coordinate bits
) (
    input  wire [B-1:0]   x, y, z,
    output wire [B-1:0]   bank,
    output wire [2*B-1:0] address
);
    wire [B+1:0] sum = {2'b00, x} + {2'b00, y} + {2'b00, z};  // < 3*NMOD
    localparam [B+1:0] N1 = NMOD;
    localparam [B+1:0] N2 = 2 * NMOD;
    wire [B+1:0] k = (sum >= N2) ? sum - N2 : (sum >= N1) ? sum - N1 : sum;
    /* verilator lint_off UNUSEDSIGNAL */
    wire [B+1:0] kk = k;
    /* verilator lint_on UNUSEDSIGNAL */
    assign bank = kk[B-1:0];
    localparam [2*B-1:0] NW = NMOD;
    assign address = {{B{1'b0}}, x} + NW * {{B{1'b0}}, y};
endmodule
