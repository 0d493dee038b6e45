//! CLASSIFY — opacity and colour from a lookup table indexed by density
//! (paper §2, §4: "a user controllable transfer function").
//!
//! The sample (`V + G` bits, `G` fraction bits) indexes a table of `2^L`
//! entries by its top `L` bits: `index = sample >> (V + G − L)` (or
//! `sample << (L − V − G)` when the sample is narrower). Each entry holds
//! opacity and opacity-weighted (premultiplied) colour.
//!
//! # Formats
//! - `alpha, r, g, b`: unsigned `A + 1` bits, value `raw / 2^A`; **1.0 is
//!   `2^A`** (the carry bit), so a fully opaque sample is exactly
//!   representable and saturates compositing exactly. Colours are
//!   premultiplied: `r ≤ alpha`.
//! - The table is filled on the host from the f64 transfer function at each
//!   bin's lower edge `index · 2^(V+G−L) / 2^G` (data units), rounded to
//!   nearest.
//!
//! # Error bound
//! Against the f64 transfer function at the sample's exact density: at most
//! `slope · 2^(V+G−L) / 2^G + 2^-(A+1)` per component, `slope` the transfer
//! function's steepest slope per data unit (0 index quantization when
//! `L ≥ V + G`).

use crate::fx::ParamError;
use serde::Serialize;

/// Default opacity / colour fraction bits.
pub const DEFAULT_ALPHA_BITS: u32 = 12;
/// Default (and largest useful) LUT index bits.
pub const DEFAULT_LUT_BITS: u32 = 12;

/// CLASSIFY parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub struct Params {
    /// Sample width `V + G` (the TRILIN output).
    pub sample_bits: u32,
    /// Sample fraction bits `G`.
    pub sample_frac: u32,
    /// L: table index bits, 1..=16 (default 12).
    pub lut_bits: u32,
    /// A: opacity/colour fraction bits, 1..=15 (default 12).
    pub alpha_bits: u32,
}

/// One classified sample: `[alpha, r, g, b]`, each `A + 1` bits, 1.0 = `2^A`.
pub type Rgba = [u32; 4];

/// The CLASSIFY unit with its table.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Classify {
    params: Params,
    shift: i32,
    lut: Vec<Rgba>,
}

impl Classify {
    /// Build the table from `alpha(density)` and `rgb(density)` in data units.
    pub fn new(
        params: Params,
        alpha: impl Fn(f64) -> f64,
        rgb: impl Fn(f64) -> [f64; 3],
    ) -> Result<Self, ParamError> {
        ParamError::check("lut_bits", params.lut_bits as i64, 1, 16)?;
        ParamError::check("alpha_bits", params.alpha_bits as i64, 1, 15)?;
        ParamError::check("sample_bits", params.sample_bits as i64, 1, 32)?;
        let shift = params.sample_bits as i32 - params.lut_bits as i32;
        let one = (1u32 << params.alpha_bits) as f64;
        let lut = (0..1u32 << params.lut_bits)
            .map(|k| {
                let raw = if shift >= 0 {
                    (k as f64) * (shift as f64).exp2()
                } else {
                    k as f64 / (-shift as f64).exp2()
                };
                let d = raw / (params.sample_frac as f64).exp2();
                let a = alpha(d).clamp(0.0, 1.0);
                let c = rgb(d);
                let q = |x: f64| (x.clamp(0.0, 1.0) * one).round() as u32;
                let aq = q(a);
                [
                    aq,
                    q(a * c[0]).min(aq),
                    q(a * c[1]).min(aq),
                    q(a * c[2]).min(aq),
                ]
            })
            .collect();
        Ok(Classify { params, shift, lut })
    }

    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Table index of a sample.
    #[inline(always)]
    pub fn index(&self, sample: u32) -> usize {
        if self.shift >= 0 {
            (sample >> self.shift) as usize
        } else {
            (sample << -self.shift) as usize
        }
    }

    /// Classify one sample.
    #[inline(always)]
    pub fn eval(&self, sample: u32) -> Rgba {
        self.lut[self.index(sample)]
    }

    /// True when every sample of value 0 is fully transparent (so samples
    /// outside the volume may be skipped exactly).
    pub fn zero_is_transparent(&self) -> bool {
        self.lut[0] == [0; 4]
    }

    /// The smallest sample whose table entry is not all zero (every sample
    /// below it classifies as fully transparent); `u32::MAX` when none is.
    pub fn first_visible_sample(&self) -> u32 {
        match self.lut.iter().position(|e| *e != [0; 4]) {
            None => u32::MAX,
            Some(k) if self.shift >= 0 => (k as u32) << self.shift,
            Some(k) => (k as u32).div_ceil(1 << -self.shift),
        }
    }

    /// The table.
    pub fn table(&self) -> &[Rgba] {
        &self.lut
    }
}
