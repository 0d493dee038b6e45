//! PERSP_TEMPLATE — the discrete rays of a perspective region (paper §2–4,
//! Figures 3b and 4b; `docs/perspective.md`).
//!
//! Two tables of `rays × (n + 1)` entries, the paper's "two templates of
//! size n² each": the X table steps the rays of one base row (per base
//! column `r`, slope `a_u(r)`), the Y table the PRPs (per base row `j`,
//! slope `a_v(j)`); a ray's u step depends on its column only and its v step
//! on its row only. Per axis and ray, a fixed-point DDA with the ray's own
//! slope, then the *relative* weight of the frustum neighbourhood (Fig. 4b):
//!
//! ```text
//! pos_r(s)  = δ_q·2^S + a_q(r) · (s·2^W + o_q)       S + W fraction bits, signed, exact
//! ξ_r[s]    = pos_r(s) >> (S + W)                    floor: integer step (signed)
//! Δ_r[s]    = ξ_r[s+1] − ξ_r[s]
//! P_r       = ξ_r[s]·2^(S+W) + o_q·2^S·Δ_r[s]        ray r after its Z-lerp (weight o)
//! P_r+1     = (1 + ξ_r+1[s])·2^(S+W) + o_q·2^S·Δ_r+1[s]   ray r + 1, one column on
//! wx_r[s]   = ⌊(pos_r(s) − P_r)·2^W / (P_r+1 − P_r)⌋      W bits: a divider
//! ```
//!
//! (positions relative to base column `u0 + r`; `δ_q` (W bits) is the
//! table's sub-pixel start, 0 but in the sub-pixel passes of
//! `Perspective::shifted`). TRILIN is unchanged: its
//! X-lerp between the Z-lerped rays `r` and `r + 1` with `wx_r[s]` lands on
//! the sample. When every slope is the same, `P_r+1 − P_r = 2^(S+W)` and
//! the entries are the parallel [`crate::template`]'s, bit for bit (tested).
//! The offset is reduced by halving until the fixed-point Eq. 3,
//! `o_q·2^S ≤ (2^S − max|a_q|)·2^W`, holds for the largest slope of both
//! tables (0 once a slope reaches 1), which keeps `0 ≤ wx < 2^W`.
//!
//! # Formats
//! - slopes `a_q`: signed `S + 2` bits, value `raw / 2^S` in `(−2, 2)`
//!   (`|a| ≤ 1` in a region, a little more on its apron).
//! - `o_q`, weights: unsigned `W` bits, value `raw / 2^W`.
//! - steps `ξ`: signed integers, `|ξ| ≤ 2(n + 1)`.
//! - DDA accumulator: `S + W + ⌈log2(n + 2)⌉ + 2` bits signed (35 at
//!   S = 16, W = 8, n = 256).
//!
//! # Error bound
//! With `den = (P_r+1 − P_r) / 2^(S+W)` voxels (the gap between the two
//! rays after their Z-lerps, 1 in the parallel case, at most
//! `⌈k(s)⌉ + 1`, `k(s) = (D + s + o)/D`), the sample position
//! `P_r + wx·den/2^W` differs from the ray's `a·(s + o)` by at most
//!
//! ```text
//! |a_q − a|·(s + o) + den·2^-W  ≤  (s + 1)·2^-(S+1) + den·2^-W   voxels
//! ```
//!
//! (slope rounding plus the weight's floor); against the f64 twin
//! (`cube3_golden::persp_template`) at the same quantized slope the first
//! term is 0. A search at small widths attains it
//! (`persp_template_bound_is_attained`).

use crate::fx::ParamError;
use crate::template::{Params, Step, Template, TemplateUnit};
use serde::Serialize;

/// One axis of a perspective template (its rays start `start / 2^W` of a
/// base pixel on): per ray (or PRP) `r` and slice `s`
/// (`0 ..= n`), the step `ξ_r[s]` and the relative weight, laid out
/// slice-major (`[s * rays + r]`), so a slice's row is contiguous.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Axis {
    /// Quantized slope of each ray (`S` fraction bits, signed).
    pub slopes: Vec<i64>,
    /// Sub-pixel start of the rays (W bits).
    pub start: u32,
    /// `ξ_r[s]`, `(n + 1) × rays` entries.
    pub steps: Vec<i32>,
    /// Relative weights (W bits), `(n + 1) × rays` entries; the last ray's
    /// are 0 (it has no neighbour: it is only ever the `r + 1` of a lerp).
    pub weights: Vec<u32>,
}

impl Axis {
    /// Number of rays.
    pub fn rays(&self) -> usize {
        self.slopes.len()
    }

    /// `ξ_r[s]`.
    #[inline(always)]
    pub fn step(&self, s: usize, r: usize) -> i32 {
        self.steps[s * self.slopes.len() + r]
    }

    /// The weight of ray `r` at slice `s`.
    #[inline(always)]
    pub fn weight(&self, s: usize, r: usize) -> u32 {
        self.weights[s * self.slopes.len() + r]
    }
}

/// The discrete rays of one perspective region.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct PerspTemplate {
    /// The admissible offset `o_q` (W bits): the TRILIN `wz` of every sample.
    pub offset: u32,
    /// Slices `n`: each axis has `n + 1` entries per ray.
    pub n: usize,
    /// The X table: rays of a base row (columns `0 ..= wb`).
    pub x: Axis,
    /// The Y table: PRPs (rows `0 ..= hb + 1`).
    pub y: Axis,
}

/// The PERSP_TEMPLATE unit (same parameters as TEMPLATE).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PerspTemplateUnit {
    params: Params,
}

impl PerspTemplateUnit {
    /// Validate and build.
    pub fn new(params: Params) -> Result<Self, ParamError> {
        TemplateUnit::new(params)?;
        Ok(PerspTemplateUnit { params })
    }

    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Quantize a slope to `S` fraction bits (nearest), into `(−2, 2)`.
    pub fn quantize_slope(&self, a: f64) -> i64 {
        let one = (self.params.shear_bits as f64).exp2();
        let lim = 2 * (1i64 << self.params.shear_bits) - 1;
        ((a * one).round() as i64).clamp(-lim, lim)
    }

    /// Quantize an offset in `[0, 1)` to `W` bits (towards −∞).
    pub fn quantize_offset(&self, o: f64) -> u32 {
        TemplateUnit::new(self.params)
            .map(|t| t.quantize_offset(o))
            .unwrap_or(0)
    }

    /// Eq. 3 in fixed point for the largest slope magnitude `m`: halve `o_q`
    /// until `o_q·2^S ≤ (2^S − m)·2^W` (0 when `m ≥ 2^S`).
    pub fn admissible_offset(&self, o_q: u32, m: u64) -> u32 {
        let (s, w) = (self.params.shear_bits, self.params.weight_bits);
        let one = 1u64 << s;
        if m >= one {
            return 0;
        }
        let mut o = o_q;
        while o > 0 && ((o as u64) << s) > ((one - m) << w) {
            o >>= 1;
        }
        o
    }

    /// DDA position of slice `s` (S + W fraction bits) of a ray of slope
    /// `a` starting `start / 2^W` on.
    #[inline]
    fn pos(&self, a: i64, start: u32, o: u32, s: usize) -> i64 {
        ((start as i64) << self.params.shear_bits)
            + a * (((s as i64) << self.params.weight_bits) + o as i64)
    }

    /// Quantize a sub-pixel start in `[0, 1)` to `W` bits (nearest; the
    /// passes' `p/k` are exact for `k ≤ 2^W`).
    pub fn quantize_start(&self, d: f64) -> u32 {
        let w = self.params.weight_bits;
        ((d.clamp(0.0, 1.0) * (w as f64).exp2()).round() as u64).min((1 << w) - 1) as u32
    }

    /// `ξ` of a ray of slope `a` (starting `start`) at slice `s`.
    #[inline]
    pub fn step(&self, a: i64, start: u32, o: u32, s: usize) -> i32 {
        (self.pos(a, start, o, s) >> (self.params.shear_bits + self.params.weight_bits)) as i32
    }

    /// The weight of the ray of slope `a` at slice `s` between itself and
    /// its neighbour of slope `a_next ≥ a` (one entry of a table; what the
    /// Verilog computes).
    pub fn weight(&self, a: i64, a_next: i64, start: u32, o: u32, s: usize) -> u32 {
        let (sb, w) = (self.params.shear_bits, self.params.weight_bits);
        let f = sb + w;
        let corner = |a: i64, c: i64| {
            let (x0, x1) = (
                self.step(a, start, o, s) as i64,
                self.step(a, start, o, s + 1) as i64,
            );
            ((c + x0) << f) + (((o as i64) << sb) * (x1 - x0))
        };
        let p0 = corner(a, 0);
        let p1 = corner(a_next, 1);
        let num = self.pos(a, start, o, s) - p0;
        let den = p1 - p0;
        debug_assert!(
            num >= 0 && num < den,
            "persp_template: sample outside its rays"
        );
        let wt = ((num.max(0) as i128) << w) / den.max(1) as i128;
        (wt as u64).min((1u64 << w) - 1) as u32
    }

    /// One axis for `slopes` (quantized), sub-pixel start `start` (W
    /// bits), offset `o` (admissible) and `n` slices.
    pub fn axis(&self, slopes: &[i64], start: u32, o: u32, n: usize) -> Axis {
        let rays = slopes.len();
        let mut steps = vec![0i32; (n + 1) * rays];
        let mut weights = vec![0u32; (n + 1) * rays];
        for s in 0..=n {
            for (r, &a) in slopes.iter().enumerate() {
                steps[s * rays + r] = self.step(a, start, o, s);
            }
            for (r, p) in slopes.windows(2).enumerate() {
                weights[s * rays + r] = self.weight(p[0], p[1], start, o, s);
            }
        }
        Axis {
            slopes: slopes.to_vec(),
            start,
            steps,
            weights,
        }
    }

    /// The template of a region with X slopes `su` (rays), Y slopes `sv`
    /// (PRPs), requested offset `o_req` and `n` slices (rays from the
    /// base pixels: no sub-pixel start).
    pub fn eval(&self, su: &[i64], sv: &[i64], o_req: u32, n: usize) -> PerspTemplate {
        self.eval_from(su, sv, [0, 0], o_req, n)
    }

    /// [`PerspTemplateUnit::eval`] with the rays started `start` (W bits,
    /// per table) on.
    pub fn eval_from(
        &self,
        su: &[i64],
        sv: &[i64],
        start: [u32; 2],
        o_req: u32,
        n: usize,
    ) -> PerspTemplate {
        let m = su
            .iter()
            .chain(sv)
            .map(|a| a.unsigned_abs())
            .max()
            .unwrap_or(0);
        let o = self.admissible_offset(o_req, m);
        PerspTemplate {
            offset: o,
            n,
            x: self.axis(su, start[0], o, n),
            y: self.axis(sv, start[1], o, n),
        }
    }

    /// With equal slopes `dx_q, dy_q ≥ 0` on every ray, the parallel
    /// template's entries (steps and weights of ray 0 of each table).
    pub fn as_parallel(&self, t: &PerspTemplate) -> Template {
        let steps = (0..=t.n)
            .map(|s| Step {
                x: t.x.step(s, 0) as u32,
                y: t.y.step(s, 0) as u32,
                wx: t.x.weight(s, 0),
                wy: t.y.weight(s, 0),
            })
            .collect();
        Template {
            dx_q: t.x.slopes[0] as u32,
            dy_q: t.y.slopes[0] as u32,
            offset: t.offset,
            steps,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn unit(sb: u32, w: u32) -> PerspTemplateUnit {
        PerspTemplateUnit::new(Params {
            shear_bits: sb,
            weight_bits: w,
        })
        .unwrap()
    }

    /// Equal slopes are the parallel template, entry for entry.
    #[test]
    fn equal_slopes_are_the_parallel_template() {
        for (dx, dy, o, n) in [
            (0.3, 0.7, 0.2, 40),
            (0.0, 1.0, 0.5, 9),
            (0.55, 0.05, 0.9, 100),
        ] {
            let p = Params::default();
            let (pu, tu) = (
                unit(p.shear_bits, p.weight_bits),
                TemplateUnit::new(p).unwrap(),
            );
            let (dxq, dyq) = (tu.quantize_shear(dx), tu.quantize_shear(dy));
            let oq = tu.quantize_offset(o);
            let want = tu.eval(dxq, dyq, oq, n);
            let t = pu.eval(&[dxq as i64; 5], &[dyq as i64; 4], oq, n);
            assert_eq!(pu.as_parallel(&t), want);
            for r in 0..4 {
                for s in 0..=n {
                    assert_eq!(t.x.step(s, r) as u32, want.steps[s].x);
                    assert_eq!(t.x.weight(s, r), want.steps[s].wx);
                }
            }
        }
    }

    /// Position of ray `r`'s sample `s` as the template gives it (voxels,
    /// relative to its base column) and the gap `den` between its rays.
    fn position(t: &Axis, o: f64, w: u32, s: usize, r: usize) -> (f64, f64) {
        let sc = (w as f64).exp2();
        let p = |r: usize, c: f64| {
            let (a, b) = (t.step(s, r) as f64, t.step(s + 1, r) as f64);
            c + a + o * (b - a)
        };
        let (p0, p1) = (p(r, 0.0), p(r + 1, 1.0));
        (p0 + t.weight(s, r) as f64 / sc * (p1 - p0), p1 - p0)
    }

    proptest! {
        /// Steps move by at most one voxel per slice inside |a| ≤ 1, gaps
        /// between adjacent rays are 1 ..= ⌈k⌉ + 1, weights are W bits and
        /// every sample lies within the stated bound of its ray.
        #[test]
        fn persp_template_samples_on_their_rays(d in 8.0f64..400.0, e in -200.0f64..200.0, o in 0.0f64..1.0, n in 1usize..120, w in 2u32..=10, sb in 6u32..=18) {
            let u = unit(sb, w);
            let one = (sb as f64).exp2();
            // Rays of columns whose slope is within [−1, 1].
            let cols: Vec<f64> = ((e - d).ceil() as i64..=(e + d).floor() as i64).map(|b| (b as f64 - e) / d).collect();
            prop_assume!(cols.len() >= 2);
            let cols = &cols[..cols.len().min(300)];
            let su: Vec<i64> = cols.iter().map(|&a| u.quantize_slope(a)).collect();
            let t = u.eval(&su, &su[..2], u.quantize_offset(o), n);
            let sc = (w as f64).exp2();
            let oq = t.offset as f64 / sc;
            for s in 0..n {
                for (r, &a) in su.iter().enumerate().take(su.len() - 1) {
                    let dxi = t.x.step(s + 1, r) - t.x.step(s, r);
                    prop_assert!(dxi.abs() <= 1);
                    let gap = 1 + t.x.step(s, r + 1) - t.x.step(s, r);
                    // Adjacent rays spread by their (quantized) slope
                    // difference per slice: at most 1 + ⌈Δa·(s + 1)⌉ apart,
                    // ⌈k(s)⌉ + 1 with exact slopes.
                    let da = (su[r + 1] - a) as f64 / one;
                    prop_assert!(gap >= 1 && gap as f64 <= 1.0 + (da * (s as f64 + 1.0)).ceil(), "gap {}", gap);
                    prop_assert!(t.x.weight(s, r) < (1 << w));
                    let (pos, den) = position(&t.x, oq, w, s, r);
                    let exact = a as f64 / one * (s as f64 + oq);
                    prop_assert!(pos <= exact + 1e-9 && exact - pos < den / sc + 1e-9, "s={} r={} pos={} exact={} den={}", s, r, pos, exact, den);
                }
            }
        }
    }

    /// The weight's floor attains its share of the bound: some sample sits
    /// within 5 % of `den·2^-W` below its ray (W = 3).
    #[test]
    fn persp_template_bound_is_attained() {
        let u = unit(12, 3);
        let su: Vec<i64> = (-40..=40)
            .map(|b| u.quantize_slope(b as f64 / 40.0))
            .collect();
        let t = u.eval(&su, &su[..2], 0, 60);
        let mut worst: f64 = 0.0;
        for s in 0..60 {
            for (r, &a) in su.iter().enumerate().take(su.len() - 1) {
                let (pos, den) = position(&t.x, 0.0, 3, s, r);
                let exact = a as f64 / 4096.0 * s as f64;
                worst = worst.max((exact - pos) / (den / 8.0));
            }
        }
        assert!(worst > 0.95 && worst < 1.0, "{worst}");
    }

    #[test]
    fn offset_is_zero_once_a_slope_reaches_one() {
        let u = unit(16, 8);
        assert_eq!(u.admissible_offset(200, 1 << 16), 0);
        assert_eq!(u.admissible_offset(100, 0), 100);
        // 1 − 0.75 = 0.25: 200/256 halves to 50/256 ≤ 0.25.
        assert_eq!(u.admissible_offset(200, 3 << 14), 50);
    }
}
