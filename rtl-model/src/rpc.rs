//! RPC — the Ray Projection Cone: a binary tree that combines the samples of
//! a ray into a pixel (paper §2, Eq. 1, §5).
//!
//! Leaves are the ray's samples in traversal order (front first), padded to
//! a power of two with identity samples (transparent for compositing). Each
//! node combines its left (front) and right (back) child. The tree's
//! association order is part of the bit-exact result: node `k` of level
//! `l + 1` combines nodes `2k` and `2k + 1` of level `l`.
//!
//! # Compositing node (Eq. 1)
//! With `A` fraction bits and 1.0 = `2^A`:
//!
//! ```text
//! t      = 2^A − α_L                           A + 1 bits, 0 ≤ t ≤ 2^A
//! C'     = C_L + round(t · C_R / 2^A)           per colour channel
//! α'     = α_L + round(t · α_R / 2^A)
//! ```
//!
//! `round` is the node's [`Quant`] mode. No overflow: `round(t·x/2^A) ≤ t`
//! for `x ≤ 2^A`, so `α' ≤ 2^A` and `C' ≤ α'`. Identities, exact bit for
//! bit: a transparent child (`α = C = 0`) returns the other child; an opaque
//! left child (`α_L = 2^A`) returns itself. The tree evaluator may skip such
//! nodes (`skip = true`); a test shows the result is unchanged.
//!
//! # Other projection nodes
//! MIP `max`, MinIP `min` (identity `u32::MAX` for samples outside the
//! volume), x-ray `+` (exact, `V + G + log2 n` bits), first opaque
//! `L if L ≥ threshold else R` — all associative, so their tree order does
//! not change the result.
//!
//! # Error bound (compositing, against f64 Eq. 1 on the same leaves)
//! Let `m` be one rounding's largest error (1/2 LSB nearest, `1 − 2^-A`
//! truncating) and write transparency `T = 1 − α`, so `T' = T_L·T_R` and
//! `C' = C_L + T_L·C_R`. With all values in `[0, 1]`, a node passes errors on
//! as `|δT'| ≤ |δT_L| + |δT_R| + m` and `|δC'| ≤ |δC_L| + |δC_R| + |δT_L| + m`.
//! By induction over a balanced tree of `n = 2^D` leaves:
//!
//! ```text
//! |α_root − α_f64| ≤ (n − 1)·m          |C_root − C_f64| ≤ D·2^(D−1)·m     (LSB of 2^-A)
//! ```
//!
//! The per-ray form of this bound (weighted by the subtrees'
//! transparencies and colours), its closed forms for leaves of bounded
//! colour, and sequential front-to-back compositing for comparison are in
//! [`bound`] (`docs/compositing.md`, `cube3 bounds --unit rpc`).

use crate::classify::Rgba;
use crate::fx::{shift_round, Quant};

pub mod bound;

/// The widest node this model evaluates: `A ≤ 24` fraction bits (products
/// `t · C_R ≤ 2^48` in 64 bits). CLASSIFY's tables stop at 15; a wider
/// tree (`widths.tree_bits`) takes leaves of fewer bits, shifted up exactly.
pub const MAX_NODE_BITS: u32 = 24;

/// One Eq. 1 node, `1 ≤ A ≤ MAX_NODE_BITS` (32-bit products up to `A = 15`,
/// 64-bit above).
#[inline(always)]
pub fn composite_node(l: Rgba, r: Rgba, a_bits: u32, q: Quant) -> Rgba {
    if a_bits <= 15 {
        composite_node_narrow(l, r, a_bits, q)
    } else {
        composite_node_wide(l, r, a_bits, q)
    }
}

/// [`composite_node`] for `A ≤ 15` (so `t · C_R ≤ 2^30` fits 32 bits).
#[inline(always)]
pub fn composite_node_narrow(l: Rgba, r: Rgba, a_bits: u32, q: Quant) -> Rgba {
    let t = (1u32 << a_bits) - l[0];
    let half = 1u32 << (a_bits - 1);
    let mask = (1u32 << a_bits) - 1;
    // round(t·c / 2^A) of a non-negative product, in the node's mode.
    let round = |p: u32| match q {
        Quant::Trunc | Quant::TowardZero => p >> a_bits,
        Quant::HalfUp => (p + half) >> a_bits,
        Quant::HalfEven => {
            let (tq, rem) = (p >> a_bits, p & mask);
            tq + (rem > half || (rem == half && tq & 1 == 1)) as u32
        }
    };
    [
        l[0] + round(t * r[0]),
        l[1] + round(t * r[1]),
        l[2] + round(t * r[2]),
        l[3] + round(t * r[3]),
    ]
}

/// [`composite_node`] in 64-bit products, for `16 ≤ A ≤ MAX_NODE_BITS`
/// (the same function at any `A`; tested against the reference).
#[inline(always)]
pub fn composite_node_wide(l: Rgba, r: Rgba, a_bits: u32, q: Quant) -> Rgba {
    let t = (1u64 << a_bits) - l[0] as u64;
    let half = 1u64 << (a_bits - 1);
    let mask = (1u64 << a_bits) - 1;
    let round = |p: u64| -> u32 {
        (match q {
            Quant::Trunc | Quant::TowardZero => p >> a_bits,
            Quant::HalfUp => (p + half) >> a_bits,
            Quant::HalfEven => {
                let (tq, rem) = (p >> a_bits, p & mask);
                tq + (rem > half || (rem == half && tq & 1 == 1)) as u64
            }
        }) as u32
    };
    [
        l[0] + round(t * r[0] as u64),
        l[1] + round(t * r[1] as u64),
        l[2] + round(t * r[2] as u64),
        l[3] + round(t * r[3] as u64),
    ]
}

/// Eq. 1 through the generic fixed-point core, for the test that the fast
/// node above is the same function.
pub fn composite_node_reference(l: Rgba, r: Rgba, a_bits: u32, q: Quant) -> Rgba {
    let t = (1u32 << a_bits) - l[0];
    let mix = |cl: u32, cr: u32| cl + shift_round(t as i64 * cr as i64, a_bits, q).0 as u32;
    [
        mix(l[0], r[0]),
        mix(l[1], r[1]),
        mix(l[2], r[2]),
        mix(l[3], r[3]),
    ]
}

/// The other projection operators as one RPC node (`rpc_op` in the
/// vectors): a value of `S` bits and a flag per child, front child `L`.
///
/// | op | value | flag |
/// |---|---|---|
/// | `Max` (MIP) | `max(L, R)` | `L.f ∨ R.f` |
/// | `Min` (MinIP; flag = "inside the volume") | min of the flagged values, the flagged one, or 0 | `L.f ∨ R.f` |
/// | `Sum` (x-ray; `S + 1` bits out, exact) | `L + R` | `L.f ∨ R.f` |
/// | `First` (first opaque; flag = "at or above the threshold") | `L.f ? L : R` | `L.f ∨ R.f` |
///
/// Each is associative, so a tree of these nodes equals the frame's
/// front-to-back fold (tested); a root with flag 0 is 0 for `Min` and
/// `First` (no inside / no opaque sample).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum NodeOp {
    /// Maximum intensity.
    Max,
    /// Minimum intensity over flagged samples.
    Min,
    /// Sum.
    Sum,
    /// The first flagged sample.
    First,
}

impl NodeOp {
    /// All operators.
    pub const ALL: [NodeOp; 4] = [NodeOp::Max, NodeOp::Min, NodeOp::Sum, NodeOp::First];

    /// Name on the command line: `max`, `min`, `sum`, `first`.
    pub fn name(self) -> &'static str {
        match self {
            NodeOp::Max => "max",
            NodeOp::Min => "min",
            NodeOp::Sum => "sum",
            NodeOp::First => "first",
        }
    }

    /// The Verilog `OP` code.
    pub fn code(self) -> u32 {
        self as u32
    }

    /// Parse a name.
    pub fn parse(s: &str) -> Option<NodeOp> {
        NodeOp::ALL.into_iter().find(|o| o.name() == s)
    }

    /// One node: `(value, flag)` of the front child `l` and back child `r`.
    #[inline]
    pub fn eval(self, l: (u64, bool), r: (u64, bool)) -> (u64, bool) {
        let f = l.1 || r.1;
        let v = match self {
            NodeOp::Max => l.0.max(r.0),
            NodeOp::Sum => l.0 + r.0,
            NodeOp::Min => match (l.1, r.1) {
                (true, true) => l.0.min(r.0),
                (true, false) => l.0,
                (false, true) => r.0,
                (false, false) => 0,
            },
            NodeOp::First => {
                if l.1 {
                    l.0
                } else {
                    r.0
                }
            }
        };
        (v, f)
    }

    /// A whole tree over `leaves` (a power of two long), level by level.
    pub fn tree(self, leaves: &[(u64, bool)]) -> (u64, bool) {
        debug_assert!(leaves.len().is_power_of_two());
        let mut level = leaves.to_vec();
        while level.len() > 1 {
            level = level
                .chunks_exact(2)
                .map(|p| self.eval(p[0], p[1]))
                .collect();
        }
        level[0]
    }
}

/// Counters of what a tree evaluation did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TreeOps {
    /// Nodes evaluated by the datapath.
    pub nodes: u64,
    /// Nodes skipped because an identity made the result known.
    pub skipped: u64,
}

/// Reduce `level` (length a power of two) to its root with Eq. 1 nodes,
/// in place. With `skip`, nodes whose result an identity gives are not
/// evaluated (bit-identical).
pub fn composite_tree(
    level: &mut [Rgba],
    a_bits: u32,
    q: Quant,
    skip: bool,
    ops: &mut TreeOps,
) -> Rgba {
    debug_assert!(level.len().is_power_of_two());
    let one = 1u32 << a_bits;
    let mut n = level.len();
    while n > 1 {
        for k in 0..n / 2 {
            let (l, r) = (level[2 * k], level[2 * k + 1]);
            level[k] = if skip && (r[0] == 0 && r[1] == 0 && r[2] == 0 && r[3] == 0 || l[0] == one)
            {
                ops.skipped += 1;
                l
            } else if skip && l == [0; 4] {
                ops.skipped += 1;
                r
            } else {
                ops.nodes += 1;
                composite_node(l, r, a_bits, q)
            };
        }
        n /= 2;
    }
    level[0]
}

/// Reduce with an associative operator (MIP, MinIP, x-ray, first opaque).
pub fn reduce_tree<T: Copy>(level: &mut [T], op: impl Fn(T, T) -> T, ops: &mut TreeOps) -> T {
    debug_assert!(level.len().is_power_of_two());
    let mut n = level.len();
    while n > 1 {
        for k in 0..n / 2 {
            level[k] = op(level[2 * k], level[2 * k + 1]);
        }
        ops.nodes += (n / 2) as u64;
        n /= 2;
    }
    level[0]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rpc_fast_node_matches_reference() {
        let mut r = 7u64;
        for a in [1u32, 8, 12, 15, 16, 20, 24] {
            let one = 1u32 << a;
            for _ in 0..20000 {
                let mut v = || {
                    r = r
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    ((r >> 33) % (one as u64 + 1)) as u32
                };
                let (la, ra) = (v(), v());
                let l = [la, v().min(la), v().min(la), v().min(la)];
                let rr = [ra, v().min(ra), v().min(ra), v().min(ra)];
                for q in Quant::ALL {
                    let want = composite_node_reference(l, rr, a, q);
                    assert_eq!(composite_node(l, rr, a, q), want, "A={a} {q}");
                    assert_eq!(composite_node_wide(l, rr, a, q), want, "wide A={a} {q}");
                }
            }
        }
    }

    #[test]
    fn rpc_identities_are_exact() {
        let a = 12;
        let x = [3000, 1000, 2000, 2500];
        assert_eq!(composite_node(x, [0; 4], a, Quant::HalfUp), x);
        assert_eq!(composite_node([0; 4], x, a, Quant::HalfUp), x);
        let opaque = [4096, 4096, 0, 10];
        assert_eq!(composite_node(opaque, x, a, Quant::HalfUp), opaque);
    }

    #[test]
    fn rpc_skipping_changes_nothing() {
        let mut r = 12345u64;
        for _ in 0..200 {
            let mut leaves: Vec<Rgba> = (0..64)
                .map(|_| {
                    r = r
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    let a = match (r >> 33) % 4 {
                        0 => 0,
                        1 => 4096,
                        _ => ((r >> 40) % 4097) as u32,
                    };
                    [a, a / 2, a / 3, a]
                })
                .collect();
            let mut b = leaves.clone();
            let mut o = TreeOps::default();
            let x = composite_tree(&mut leaves, 12, Quant::HalfUp, true, &mut o);
            let y = composite_tree(&mut b, 12, Quant::HalfUp, false, &mut o);
            assert_eq!(x, y);
        }
    }

    #[test]
    fn rpc_saturates_exactly_at_one() {
        let a = 12;
        let s = [3072u32, 3072, 3072, 3072]; // alpha 0.75
        let mut acc = [0u32; 4];
        for _ in 0..20 {
            acc = composite_node(acc, s, a, Quant::HalfUp);
        }
        assert_eq!(acc[0], 4096);
        assert!(acc[1] <= acc[0]);
    }
}
