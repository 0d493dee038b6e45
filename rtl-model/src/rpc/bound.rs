//! The compositing error bound of one ray: the RPC tree (the paper's order)
//! and front-to-back sequential compositing with the same Eq. 1 node,
//! against f64 Eq. 1 on the same leaves (`docs/compositing.md`).
//!
//! Write transparency `T = 1 − α` and values in `[0, 1]`; `m` is one
//! rounding's largest error (`½·2^-A` nearest, `(1 − 2^-A)·2^-A`
//! truncating). A node combines a front `L` and a back `R`:
//! `T' = T_L·T_R`, `C' = C_L + T_L·C_R`. Its fixed-point form
//! `α' = α_L + round(t·α_R)`, `t = 2^A − α_L`, is `T̃' = T̃_L·T̃_R − ρ`,
//! `C̃' = C̃_L + T̃_L·C̃_R + ρ_c`, `|ρ|, |ρ_c| ≤ m`, so the errors pass on as
//!
//! ```text
//! |δT'| ≤ (T_L + |δT_L|)·|δT_R| + T_R·|δT_L| + m
//! |δC'| ≤ |δC_L| + (T_L + |δT_L|)·|δC_R| + C_R·|δT_L| + m
//! ```
//!
//! with `m = 0` where the product is exact (a child known transparent, a
//! front known opaque or clear). Rounding to nearest is finer still:
//! `t·x = x − α_L·x` with `x` an integer, so `|ρ| ≤ min(m, α_L·α_R)` and
//! `|ρ_c| ≤ min(m, α_L·C_R)` — a node of two translucent children rounds
//! by far less than half an LSB. [`tree_bound`] and [`sequential_bound`]
//! evaluate this recursion on a ray's leaves (exact values from the twin):
//! the per-ray bound. Over any leaves with colours at most `c` (one
//! channel), a balanced tree of `n = 2^D` leaves gives the closed forms of
//! [`tree_bound_closed`]:
//!
//! ```text
//! |δα| ≤ (n − 1)·m      |δC| ≤ Σ_{l<D} 2^(D−1−l)·(min(1, 2^l·c)·(2^l − 1) + 1)·m
//! ```
//!
//! (`c = 1`: at most `D·2^(D−1)·m`), and sequential compositing of `n`
//! samples ([`sequential_bound_closed`]) `|δα| ≤ (n − 1)·m`,
//! `|δC| ≤ Σ_{k=1}^{n−1} (c·(k − 1) + 1)·m`. Both make `n − 1` roundings of
//! transparency; the tree multiplies a subtree's accumulated transparency
//! error by the back subtree's accumulated colour, the sequential form by
//! one sample's colour.

use super::{composite_node, composite_tree, TreeOps};
use crate::classify::Rgba;
use crate::fx::Quant;

/// A ray's error bound (or error) per channel `[α, r, g, b]`, output LSBs.
pub type Lsb4 = [f64; 4];

/// One rounding's largest error, in `[0, 1]` units.
pub fn rounding(a_bits: u32, q: Quant) -> f64 {
    let (lo, hi) = q.error_interval_lsb(a_bits);
    lo.abs().max(hi.abs()) * (-(a_bits as f64)).exp2()
}

fn nearest(q: Quant) -> bool {
    matches!(q, Quant::HalfUp | Quant::HalfEven)
}

/// A subtree: exact transparency and colours, and their error bounds.
#[derive(Debug, Clone, Copy)]
struct Node {
    t: f64,
    c: [f64; 3],
    et: f64,
    ec: [f64; 3],
}

impl Node {
    fn leaf(x: Rgba, one: f64) -> Node {
        Node {
            t: 1.0 - x[0] as f64 / one,
            c: [1, 2, 3].map(|k| x[k] as f64 / one),
            et: 0.0,
            ec: [0.0; 3],
        }
    }

    fn over(l: Node, r: Node, m: f64, nearest: bool) -> Node {
        // The product t·x is exact when x is known 0 or t known 0 or 1.
        let exact_t = l.et == 0.0 && (l.t == 0.0 || l.t == 1.0);
        // t·x = x − α_L·x with x an integer: rounding to nearest moves it
        // by at most α_L·x (values), less than m for translucent children.
        let al = (1.0 - l.t + l.et).min(1.0);
        let near = |x: f64| if nearest { m.min(al * x) } else { m };
        let mt = if exact_t || (r.et == 0.0 && r.t == 1.0) {
            0.0
        } else {
            near((1.0 - r.t + r.et).min(1.0))
        };
        let mc = |k: usize| {
            if exact_t || (r.ec[k] == 0.0 && r.c[k] == 0.0) {
                0.0
            } else {
                near((r.c[k] + r.ec[k]).min(1.0))
            }
        };
        let tl = (l.t + l.et).min(1.0);
        Node {
            t: l.t * r.t,
            c: [0, 1, 2].map(|k| l.c[k] + l.t * r.c[k]),
            et: (tl * r.et + r.t * l.et + mt).min(1.0),
            ec: [0, 1, 2].map(|k| (l.ec[k] + tl * r.ec[k] + r.c[k] * l.et + mc(k)).min(1.0)),
        }
    }

    fn lsb(&self, one: f64) -> Lsb4 {
        [self.et, self.ec[0], self.ec[1], self.ec[2]].map(|e| e * one)
    }

    fn value(&self) -> [f64; 4] {
        [1.0 - self.t, self.c[0], self.c[1], self.c[2]]
    }
}

fn pad(leaves: &[Rgba]) -> Vec<Rgba> {
    let mut v = leaves.to_vec();
    v.resize(leaves.len().max(1).next_power_of_two(), [0; 4]);
    v
}

/// The RPC tree over `leaves` (front first; padded to a power of two with
/// transparent samples, as the frame pads a ray), fixed point.
pub fn tree(leaves: &[Rgba], a_bits: u32, q: Quant) -> Rgba {
    composite_tree(&mut pad(leaves), a_bits, q, false, &mut TreeOps::default())
}

/// Front-to-back sequential compositing with the same node: the
/// accumulator is the front child, each next sample the back child.
pub fn sequential(leaves: &[Rgba], a_bits: u32, q: Quant) -> Rgba {
    let mut acc = leaves.first().copied().unwrap_or([0; 4]);
    for &x in leaves.iter().skip(1) {
        acc = composite_node(acc, x, a_bits, q);
    }
    acc
}

fn tree_nodes(leaves: &[Rgba], a_bits: u32, q: Quant) -> Node {
    let one = (a_bits as f64).exp2();
    let m = rounding(a_bits, q);
    let mut level: Vec<Node> = pad(leaves).iter().map(|&x| Node::leaf(x, one)).collect();
    while level.len() > 1 {
        level = level
            .chunks_exact(2)
            .map(|p| Node::over(p[0], p[1], m, nearest(q)))
            .collect();
    }
    level[0]
}

fn sequential_nodes(leaves: &[Rgba], a_bits: u32, q: Quant) -> Node {
    let one = (a_bits as f64).exp2();
    let m = rounding(a_bits, q);
    let mut acc = Node::leaf(leaves.first().copied().unwrap_or([0; 4]), one);
    for &x in leaves.iter().skip(1) {
        acc = Node::over(acc, Node::leaf(x, one), m, nearest(q));
    }
    acc
}

/// f64 Eq. 1 over the same leaves, `[α, r, g, b]` in `[0, 1]` (the
/// association order does not matter in exact arithmetic).
pub fn exact(leaves: &[Rgba], a_bits: u32) -> [f64; 4] {
    sequential_nodes(leaves, a_bits, Quant::HalfUp).value()
}

/// The per-ray bound of the tree (module docs), output LSBs.
pub fn tree_bound(leaves: &[Rgba], a_bits: u32, q: Quant) -> Lsb4 {
    tree_nodes(leaves, a_bits, q).lsb((a_bits as f64).exp2())
}

/// The per-ray bound of sequential compositing, output LSBs.
pub fn sequential_bound(leaves: &[Rgba], a_bits: u32, q: Quant) -> Lsb4 {
    sequential_nodes(leaves, a_bits, q).lsb((a_bits as f64).exp2())
}

/// `|fixed − exact|` per channel, output LSBs.
pub fn error_lsb(fixed: Rgba, exact: [f64; 4], a_bits: u32) -> Lsb4 {
    let one = (a_bits as f64).exp2();
    [0, 1, 2, 3].map(|k| (fixed[k] as f64 - exact[k] * one).abs())
}

/// The tree's closed-form bound `[α, colour]` in output LSBs for `n`
/// leaves (rounded up to a power of two) whose colours are at most `c`
/// (in `[0, 1]`; 1 for any leaves), at most full scale.
pub fn tree_bound_closed(n: usize, c: f64, a_bits: u32, q: Quant) -> [f64; 2] {
    let m = rounding(a_bits, q) * (a_bits as f64).exp2();
    let d = n.max(1).next_power_of_two().trailing_zeros() as i32;
    let nf = (d as f64).exp2();
    let colour: f64 = (0..d)
        .map(|l| {
            let sub = (l as f64).exp2();
            ((d - 1 - l) as f64).exp2() * ((sub * c).min(1.0) * (sub - 1.0) + 1.0) * m
        })
        .sum();
    let full = (a_bits as f64).exp2();
    [((nf - 1.0) * m).min(full), colour.min(full)]
}

/// Sequential compositing's closed-form bound `[α, colour]` in output
/// LSBs for `n` samples with colours at most `c`.
pub fn sequential_bound_closed(n: usize, c: f64, a_bits: u32, q: Quant) -> [f64; 2] {
    let m = rounding(a_bits, q) * (a_bits as f64).exp2();
    let k = n.max(1) as f64 - 1.0;
    let full = (a_bits as f64).exp2();
    [
        (k * m).min(full),
        ((c * k * (k - 1.0) / 2.0 + k) * m).min(full),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hand-checked two-leaf case: one rounding of the half-up node.
    #[test]
    fn two_leaves_one_rounding() {
        // A = 4: α_L = 3/16, α_R = 5/16: t·α_R = 13·5/16 = 4.0625 -> 4.
        let l = [3, 1, 0, 3];
        let r = [5, 5, 2, 0];
        let got = tree(&[l, r], 4, Quant::HalfUp);
        assert_eq!(got, sequential(&[l, r], 4, Quant::HalfUp));
        assert_eq!(got, [7, 5, 2, 3]);
        let e = exact(&[l, r], 4);
        assert!((e[0] * 16.0 - (3.0 + 13.0 * 5.0 / 16.0)).abs() < 1e-12);
        let b = tree_bound(&[l, r], 4, Quant::HalfUp);
        // α and r round by up to ½ LSB; g by at most α_L·C_R = 3·2/16 =
        // 0.375 LSB (t·2 = 2 − 0.375); b's back colour is 0: exact.
        assert_eq!(b, [0.5, 0.5, 0.375, 0.0]);
        let err = error_lsb(got, e, 4);
        assert!((err[0] - 0.0625).abs() < 1e-12 && err[3] == 0.0, "{err:?}");
    }

    /// Transparent padding and an opaque front make no rounding.
    #[test]
    fn identities_cost_nothing() {
        let one = 1 << 12;
        let x = [1000, 700, 500, 300];
        assert_eq!(tree_bound(&[x], 12, Quant::HalfUp), [0.0; 4]);
        assert_eq!(
            tree_bound(&[x, [0; 4], [0; 4]], 12, Quant::HalfUp),
            [0.0; 4]
        );
        assert_eq!(
            tree_bound(&[[one, 5, 6, 7], x, x], 12, Quant::HalfUp),
            [0.0; 4]
        );
    }

    #[test]
    fn closed_forms_match_the_old_statement_at_full_colour() {
        for d in 1..=10u32 {
            let n = 1usize << d;
            let [a, c] = tree_bound_closed(n, 1.0, 12, Quant::HalfUp);
            assert_eq!(a, (n as f64 - 1.0) * 0.5);
            let old = d as f64 * ((d - 1) as f64).exp2() * 0.5;
            assert!(c <= old + 1e-9, "n {n}: {c} > {old}");
        }
    }
}
