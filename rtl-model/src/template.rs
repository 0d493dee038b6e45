//! TEMPLATE — discrete-ray template generator for parallel views (paper §2–3).
//!
//! From the per-slice shears `dx, dy ∈ [0, 1]` (after the axis flips of
//! `cube3_core::view`) and a major-axis offset `o`, it produces one
//! 26-connected discrete ray: per slice `s` the integer steps `X[s], Y[s]`
//! and the weights `wx[s], wy[s]` of the TRILIN unit, plus the constant `wz = o`.
//! It is a fixed-point DDA (3D Bresenham with non-integer end points):
//!
//! ```text
//! pos_u(s) = dx_q · (s·2^W + o_q)              S + W fraction bits, exact
//! X[s]     = pos_u(s) >> (S + W)               integer step
//! f        = pos_u(s) mod 2^(S+W)              fraction of the sample position
//! ΔX       = X[s+1] − X[s]  ∈ {0, 1}
//! wx[s]    = (f − o_q·ΔX·2^S) >> S             W bits, towards −∞
//! ```
//!
//! so that the Z-lerp along the discrete ray (weight `o`) followed by the
//! X-lerp (weight `wx`) lands on the sample's position `dx·(s + o)`. The
//! weight is never negative because the offset satisfies Eq. 3 in fixed point,
//! `o_q·2^S ≤ (2^S − dx_q)·2^W` (and the same for `dy`): the unit halves the
//! requested offset until it does (0 when `dx` or `dy` is 1, i.e. at 45°).
//!
//! # Formats
//! - `dx_q, dy_q`: unsigned `S + 1` bits, value `raw / 2^S` in `[0, 1]`
//!   (1.0 is `2^S`, the carry bit).
//! - `o_q`, `wx`, `wy`: unsigned `W` bits, value `raw / 2^W` in `[0, 1)`.
//! - `X[s], Y[s]`: unsigned integers `0..=n`.
//!
//! # Error bound
//! Against the f64 twin (`cube3_golden::template`) with the same `o_q`: the
//! sample position `X + o·ΔX + wx` differs from `dx·(s + o)` by at most
//! `|dx_q − dx|·(s + o) + 2^-W ≤ (s + 1)·2^-(S+1) + 2^-W` voxels.

use crate::fx::ParamError;
use serde::Serialize;

/// Default shear fraction bits: 16 keeps the position error below
/// 512·2^-17 = 0.004 voxel across a 512-voxel ray.
pub const DEFAULT_SHEAR_BITS: u32 = 16;

/// TEMPLATE parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub struct Params {
    /// S: shear fraction bits, 1..=24 (default 16).
    pub shear_bits: u32,
    /// W: weight bits, 1..=24 (default 8, the TRILIN weight width).
    pub weight_bits: u32,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            shear_bits: DEFAULT_SHEAR_BITS,
            weight_bits: crate::trilin::DEFAULT_WEIGHT_BITS,
        }
    }
}

/// One slice of the template.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Step {
    /// Integer step along u.
    pub x: u32,
    /// Integer step along v.
    pub y: u32,
    /// X weight (W bits).
    pub wx: u32,
    /// Y weight (W bits).
    pub wy: u32,
}

/// The discrete ray of a parallel view.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Template {
    /// Quantized shear along u (`S + 1` bits).
    pub dx_q: u32,
    /// Quantized shear along v.
    pub dy_q: u32,
    /// The admissible offset `o_q` (W bits) = the TRILIN `wz` of every sample.
    pub offset: u32,
    /// Steps for slices `0..=n` (entry `n` gives the back plane of the last sample).
    pub steps: Vec<Step>,
}

/// The TEMPLATE unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TemplateUnit {
    params: Params,
}

impl TemplateUnit {
    /// Validate and build.
    pub fn new(params: Params) -> Result<Self, ParamError> {
        ParamError::check("shear_bits", params.shear_bits as i64, 1, 24)?;
        ParamError::check("weight_bits", params.weight_bits as i64, 1, 24)?;
        Ok(TemplateUnit { params })
    }

    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Quantize a shear in `[0, 1]` to `S` fraction bits (nearest).
    pub fn quantize_shear(&self, d: f64) -> u32 {
        let s = self.params.shear_bits;
        ((d.clamp(0.0, 1.0) * (s as f64).exp2()).round() as u64).min(1 << s) as u32
    }

    /// Quantize an offset in `[0, 1)` to `W` bits (towards −∞, so it stays admissible).
    pub fn quantize_offset(&self, o: f64) -> u32 {
        let w = self.params.weight_bits;
        ((o.clamp(0.0, 1.0) * (w as f64).exp2()).floor() as u64).min((1 << w) - 1) as u32
    }

    /// Eq. 3 in fixed point for one shear.
    fn admissible(&self, o_q: u32, d_q: u32) -> bool {
        let (s, w) = (self.params.shear_bits, self.params.weight_bits);
        ((o_q as u64) << s) <= (((1u64 << s) - d_q as u64) << w)
    }

    /// Reduce `o_q` by halving until Eq. 3 holds for both shears.
    pub fn admissible_offset(&self, o_q: u32, dx_q: u32, dy_q: u32) -> u32 {
        let mut o = o_q;
        while o > 0 && !(self.admissible(o, dx_q) && self.admissible(o, dy_q)) {
            o >>= 1;
        }
        o
    }

    fn axis(&self, d_q: u32, o_q: u32, s: u64) -> (u32, u64) {
        let (sb, w) = (self.params.shear_bits, self.params.weight_bits);
        let pos = d_q as u64 * ((s << w) + o_q as u64); // S + W fraction bits
        ((pos >> (sb + w)) as u32, pos & ((1u64 << (sb + w)) - 1))
    }

    /// The template for `n` slices (`n + 1` steps).
    pub fn eval(&self, dx_q: u32, dy_q: u32, o_req: u32, n: usize) -> Template {
        let (sb, w) = (self.params.shear_bits, self.params.weight_bits);
        let o = self.admissible_offset(o_req, dx_q, dy_q);
        let mut steps = Vec::with_capacity(n + 1);
        for s in 0..=n as u64 {
            let (x, fx) = self.axis(dx_q, o, s);
            let (y, fy) = self.axis(dy_q, o, s);
            let (x1, _) = self.axis(dx_q, o, s + 1);
            let (y1, _) = self.axis(dy_q, o, s + 1);
            let wt = |f: u64, delta: u32| {
                let v = f - ((o as u64) << sb) * delta as u64; // ≥ 0 by Eq. 3
                (v >> sb) as u32
            };
            debug_assert!(
                x1 - x <= 1 && y1 - y <= 1,
                "template: step larger than one voxel"
            );
            steps.push(Step {
                x,
                y,
                wx: wt(fx, x1 - x),
                wy: wt(fy, y1 - y),
            });
        }
        debug_assert!(steps.iter().all(|st| st.wx < (1 << w) && st.wy < (1 << w)));
        Template {
            dx_q,
            dy_q,
            offset: o,
            steps,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn template_45_degrees_has_offset_zero() {
        let t = TemplateUnit::new(Params::default()).unwrap();
        let one = t.quantize_shear(1.0);
        let tp = t.eval(one, 0, 200, 8);
        assert_eq!(tp.offset, 0);
        for (s, st) in tp.steps.iter().enumerate() {
            assert_eq!((st.x, st.wx), (s as u32, 0));
        }
    }

    proptest! {
        /// Every sample lies inside the sheared neighbourhood of its four
        /// discrete rays: weights in [0, 1) and the position reproduced.
        #[test]
        fn template_samples_inside_neighbourhood(dx in 0.0f64..=1.0, dy in 0.0f64..=1.0, o in 0.0f64..1.0, n in 1usize..300, w in 2u32..=12, sb in 8u32..=20) {
            let t = TemplateUnit::new(Params { shear_bits: sb, weight_bits: w }).unwrap();
            let (dxq, dyq) = (t.quantize_shear(dx), t.quantize_shear(dy));
            let tp = t.eval(dxq, dyq, t.quantize_offset(o), n);
            let scale = (w as f64).exp2();
            let oq = tp.offset as f64 / scale;
            prop_assert!(tp.offset as f64 / scale <= (1.0 - dxq as f64 / (sb as f64).exp2()).min(1.0 - dyq as f64 / (sb as f64).exp2()) + 1e-12);
            for s in 0..n {
                let (a, b) = (tp.steps[s], tp.steps[s + 1]);
                prop_assert!(b.x - a.x <= 1 && b.y - a.y <= 1);
                prop_assert!(a.wx < (1 << w) && a.wy < (1 << w));
                // Position of the sample: X + o·ΔX + wx, against the fixed-point shear.
                let pos = a.x as f64 + oq * (b.x - a.x) as f64 + a.wx as f64 / scale;
                let exact = dxq as f64 / (sb as f64).exp2() * (s as f64 + oq);
                prop_assert!((pos - exact).abs() < 1.0 / scale + 1e-9, "s={} pos={} exact={}", s, pos, exact);
            }
        }
    }
}
