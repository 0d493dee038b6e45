//! ABC — gradient estimation from the above / current / below planes of
//! interpolated ray samples (paper §4; `docs/abc.md`). Never from raw voxels
//! or a precomputed gradient volume.
//!
//! The unit outputs three *sheared-space differences* `du, dv, dr` of
//! interpolated samples; `cube3_core::gradient::Stencil` gives the per-view
//! 3×3 map to the object-space gradient (applied on the host side or folded
//! into the light vector). Index convention: `u` = neighbouring ray in the
//! same plane buffer, `v` = neighbouring plane (above / below), `r` = along
//! the ray (previous / next sample).
//!
//! | unit | inputs | outputs |
//! |---|---|---|
//! | 6 | `um up vm vp rm rp` | `du = up − um`, `dv = vp − vm`, `dr = rp − rm` |
//! | 26 | the 3×3×3 block `p[(i+1) + 3(j+1) + 9(k+1)]`, `i` u, `j` v, `k` r | `d_a = Σ w·(p(+1) − p(−1))` over the 9 pairs across axis `a`, `w = 4, 2, 1` for Manhattan distance 1, 2, 3 (the paper's 1, ½, ¼ scaled by 4) |
//! | 10 | `rm rp`, pairs `um up vm vp`, weights `wu wv` | `du = lerp(up) − lerp(um)` etc., `dr = rp − rm` |
//!
//! The 10-neighbourhood pairs: `um = [P(r−1, s), P(r−1, s+1)]`,
//! `up = [P(r+1, s), P(r+1, s−1)]` (likewise `vm`, `vp`), each resampled as
//! `lerp(pair[0], pair[1], w)` with `w = t` the view's constant shift —
//! "an additional linear interpolation … constant along a ray".
//!
//! # Formats (S = `sample_bits`, G = `sample_frac`, W = `weight_bits`)
//! - Inputs: unsigned S bits, G fraction bits (the TRILIN sample). Weights:
//!   unsigned W bits, `raw / 2^W` in [0, 1).
//! - 6 and 10: `du dv dr` signed `S + 1` bits, G fraction bits.
//! - 26: signed `S + 5` bits, `G + 2` fraction bits (the weights 1, ½, ¼
//!   are exact shifts; `|d| ≤ 16·(2^S − 1)` raw).
//! - The 10's resampling lerp: `acc = (a << W) + w·(b − a)` (S + W + 1 bits
//!   signed), rounded to G fraction bits with `quant`. No overflow: the
//!   result lies between `a` and `b`.
//!
//! # Error bound (against the f64 twin `cube3_golden::abc`)
//! 6 and 26: exact (0 LSB). 10: `du`, `dv` within `H − L` LSB of the
//! rounding interval of `quant` for `k = W` dropped bits (half-up
//! `1 − 2^-W`, half-even 1, trunc `1 − 2^-W`); `dr` exact.
//! All-equal inputs give exactly 0; reflecting every input (`x → max − x`)
//! negates 6 and 26 exactly and 10 within that bound.

use crate::fx::{lerp_raw, requantize, Format, Overflow, ParamError, Quant};

/// ABC parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Params {
    /// S: sample width, 1..=28 (the TRILIN `V + G`).
    pub sample_bits: u32,
    /// G: sample fraction bits, `0..=S`.
    pub sample_frac: u32,
    /// W: resampling weight bits of the 10-neighbourhood, 1..=16 (default 8).
    pub weight_bits: u32,
    /// Rounding of the 10-neighbourhood's resampling lerp (default half-up).
    pub quant: Quant,
}

/// 6-neighbourhood inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Abc6In {
    /// Ray r−1, same sample.
    pub um: u32,
    /// Ray r+1.
    pub up: u32,
    /// Plane below, same ray and sample.
    pub vm: u32,
    /// Plane above.
    pub vp: u32,
    /// Previous sample of the ray.
    pub rm: u32,
    /// Next sample of the ray.
    pub rp: u32,
}

/// 26-neighbourhood inputs: `p[(i+1) + 3(j+1) + 9(k+1)]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Abc26In {
    /// The 3×3×3 block (the centre is unused).
    pub p: [u32; 27],
}

/// 10-neighbourhood inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Abc10In {
    /// Previous sample of the ray.
    pub rm: u32,
    /// Next sample of the ray.
    pub rp: u32,
    /// Ray r−1: samples s, s+1.
    pub um: [u32; 2],
    /// Ray r+1: samples s, s−1.
    pub up: [u32; 2],
    /// Plane below: samples s, s+1.
    pub vm: [u32; 2],
    /// Plane above: samples s, s−1.
    pub vp: [u32; 2],
    /// Resampling weight of the u pairs (W bits).
    pub wu: u32,
    /// Resampling weight of the v pairs.
    pub wv: u32,
}

impl Abc10In {
    /// The 10-neighbourhood of sample `c` of the middle plane of `planes`
    /// (below, current, above; rows of `wb` samples: the next sample of the
    /// ray is `c + wb`, ray `r + 1` is `c + 1`), with the weights. Every
    /// neighbour must lie in every plane (a panic otherwise).
    pub fn from_planes(planes: [&[u32]; 3], c: usize, wb: usize, wu: u32, wv: u32) -> Abc10In {
        let [p0, p1, p2] = planes;
        Abc10In {
            rm: p1[c - wb],
            rp: p1[c + wb],
            um: [p1[c - 1], p1[c + wb - 1]],
            up: [p1[c + 1], p1[c - wb + 1]],
            vm: [p0[c], p0[c + wb]],
            vp: [p2[c], p2[c - wb]],
            wu,
            wv,
        }
    }
}

/// The three differences, raw signed integers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct AbcOut {
    /// Difference across u.
    pub du: i64,
    /// Difference across v.
    pub dv: i64,
    /// Difference along the ray.
    pub dr: i64,
}

/// The ABC unit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Abc {
    params: Params,
    sample: Format,
}

impl Abc {
    /// Validate and build.
    pub fn new(params: Params) -> Result<Abc, ParamError> {
        ParamError::check("sample_bits", params.sample_bits as i64, 1, 28)?;
        ParamError::check(
            "sample_frac",
            params.sample_frac as i64,
            0,
            params.sample_bits as i64,
        )?;
        ParamError::check("weight_bits", params.weight_bits as i64, 1, 16)?;
        Ok(Abc {
            params,
            sample: Format::unsigned(params.sample_bits, params.sample_frac),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    fn mask(&self, x: u32) -> i64 {
        (x as u64 & self.sample.mask()) as i64
    }

    /// 6-neighbourhood: central differences (exact).
    #[inline(always)]
    pub fn eval6(&self, i: &Abc6In) -> AbcOut {
        let m = |x| self.mask(x);
        AbcOut {
            du: m(i.up) - m(i.um),
            dv: m(i.vp) - m(i.vm),
            dr: m(i.rp) - m(i.rm),
        }
    }

    /// 26-neighbourhood: Eq. 4 in 3D with weights 4, 2, 1 (exact; G + 2
    /// fraction bits).
    #[inline(always)]
    pub fn eval26(&self, i: &Abc26In) -> AbcOut {
        let at =
            |a: i64, b: i64, c: i64| self.mask(i.p[((a + 1) + 3 * (b + 1) + 9 * (c + 1)) as usize]);
        let w = |x: i64, y: i64| 4 >> (x.abs() + y.abs()); // 4, 2, 1 for 0, 1, 2 off-axis steps
        let (mut du, mut dv, mut dr) = (0, 0, 0);
        for x in -1..=1i64 {
            for y in -1..=1i64 {
                du += w(x, y) * (at(1, x, y) - at(-1, x, y));
                dv += w(x, y) * (at(x, 1, y) - at(x, -1, y));
                dr += w(x, y) * (at(x, y, 1) - at(x, y, -1));
            }
        }
        AbcOut { du, dv, dr }
    }

    /// The 10-neighbourhood's resampling lerp of one pair. The result lies
    /// between the pair's values, so the rounding never overflows and the
    /// saturating requantization of [`Abc::resample_event`] reduces to one
    /// rounding shift (the same function; tested).
    #[inline(always)]
    pub fn resample(&self, pair: [u32; 2], w: u32) -> i64 {
        let wb = self.params.weight_bits;
        let w = (w as u64 & crate::fx::mask(wb)) as i64;
        let acc = lerp_raw(self.mask(pair[0]), self.mask(pair[1]), w, wb);
        crate::fx::shift_round(acc, wb, self.params.quant).0
    }

    /// [`Abc::resample`] with what its rounding did (for coverage).
    pub fn resample_event(&self, pair: [u32; 2], w: u32) -> (i64, crate::fx::QuantEvent) {
        let wb = self.params.weight_bits;
        let w = (w as u64 & crate::fx::mask(wb)) as i64;
        let acc = lerp_raw(self.mask(pair[0]), self.mask(pair[1]), w, wb);
        requantize(
            acc,
            self.sample.frac_bits + wb,
            self.sample,
            self.params.quant,
            Overflow::Saturate,
        )
    }

    /// 10-neighbourhood: neighbours resampled orthogonally to the ray.
    #[inline(always)]
    pub fn eval10(&self, i: &Abc10In) -> AbcOut {
        AbcOut {
            du: self.resample(i.up, i.wu) - self.resample(i.um, i.wu),
            dv: self.resample(i.vp, i.wv) - self.resample(i.vm, i.wv),
            dr: self.mask(i.rp) - self.mask(i.rm),
        }
    }

    /// Whether [`Abc::eval10x16`] runs in 32-bit vector lanes at these
    /// widths: every lerp `a·(2^W − w) + b·w` of `S`-bit samples fits
    /// (`S + W ≤ 31`).
    pub fn lanes_fit(&self) -> bool {
        self.params.sample_bits + self.params.weight_bits <= 31
    }

    /// [`Abc::eval10`] of the sixteen adjacent samples `c0 .. c0 + 16` of
    /// the middle plane of `planes` (below, current, above; rows of `wb`
    /// samples, the 10-neighbourhood of [`Abc10In`] at offsets `±1`, `±wb`,
    /// `±wb ∓ 1`): `[du, dv, dr]` of sample `c0 + k` at `[.][k]`. Every
    /// neighbour must lie in every plane: `c0 > wb` and `c0 + wb + 17 ≤` each
    /// plane's length (a panic otherwise). AVX2 lanes with `tok` when
    /// [`Abc::lanes_fit`], else one by one; the same integers either way.
    pub fn eval10x16(
        &self,
        tok: Option<crate::isa::Avx2>,
        planes: [&[u32]; 3],
        c0: usize,
        wb: usize,
        wu: u32,
        wv: u32,
    ) -> [[i32; 16]; 3] {
        // (The AVX2 kernel checks the same bounds itself.)
        #[cfg(target_arch = "x86_64")]
        if let Some(tok) = tok.filter(|_| self.lanes_fit()) {
            let p = &self.params;
            let m = self.sample.mask() as u32;
            return crate::isa::x86::abc10_dense16(
                tok,
                planes,
                c0,
                wb,
                m,
                p.weight_bits,
                [wu, wv],
                p.quant,
            );
        }
        let _ = tok;
        let len = planes.iter().map(|p| p.len()).min().unwrap_or(0);
        assert!(
            c0 > wb && c0 + wb + 17 <= len,
            "sixteen samples inside the planes"
        );
        let each: [[i32; 3]; 16] = std::array::from_fn(|k| {
            let o = self.eval10(&Abc10In::from_planes(planes, c0 + k, wb, wu, wv));
            // Differences of samples below 2^28: they fit.
            [o.du as i32, o.dv as i32, o.dr as i32]
        });
        std::array::from_fn(|c| std::array::from_fn(|k| each[k][c]))
    }

    /// Fraction bits of the outputs of a method (`6`/`10`: G, `26`: G + 2).
    pub fn out_frac(&self, n26: bool) -> u32 {
        self.params.sample_frac + if n26 { 2 } else { 0 }
    }

    /// Bound of the 10-neighbourhood's `du`, `dv` against the f64 twin, in
    /// output LSBs.
    pub fn bound10_lsb(&self) -> f64 {
        let (l, h) = self
            .params
            .quant
            .error_interval_lsb(self.params.weight_bits);
        h - l
    }
}
