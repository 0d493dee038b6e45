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
    /// `2^M` gradient-magnitude bins × `2^L` density entries, bin-major.
    lut: Vec<Rgba>,
    /// M: gradient-magnitude index bits (0: a 1D table by density).
    mag_bits: u32,
    /// Bit `i`: density entry `i` is `[0; 4]` in every magnitude bin (a
    /// function of `lut`, kept for the per-sample test).
    clear: Vec<u64>,
    /// [`Classify::first_visible_sample`] (a function of `clear`).
    first_visible: u32,
    /// Whether the entries clear in every bin are exactly those below the
    /// first visible one (a function of `clear`; see
    /// [`Classify::transparent_below`]).
    clear_is_prefix: bool,
}

impl Classify {
    /// Build the table from `alpha(density)` and `rgb(density)` in data units.
    pub fn new(
        params: Params,
        alpha: impl Fn(f64) -> f64,
        rgb: impl Fn(f64) -> [f64; 3],
    ) -> Result<Self, ParamError> {
        Classify::new_modulated(params, 0, alpha, rgb, |_| 1.0)
    }

    /// A 2D table indexed by density and gradient-magnitude bin (§4:
    /// opacity modulated by gradient magnitude): entry `(bin, d)` holds
    /// `alpha(d) · modulation(bin)` and the colour premultiplied by it.
    /// `mag_bits` (M, 0..=8) gives `2^M` bins; the bin comes from the
    /// SHADE unit's magnitude comparator.
    pub fn new_modulated(
        params: Params,
        mag_bits: u32,
        alpha: impl Fn(f64) -> f64,
        rgb: impl Fn(f64) -> [f64; 3],
        modulation: impl Fn(usize) -> f64,
    ) -> Result<Self, ParamError> {
        ParamError::check("mag_bits", mag_bits as i64, 0, 8)?;
        ParamError::check("lut_bits", params.lut_bits as i64, 1, 16)?;
        ParamError::check("alpha_bits", params.alpha_bits as i64, 1, 15)?;
        ParamError::check("sample_bits", params.sample_bits as i64, 1, 32)?;
        let shift = params.sample_bits as i32 - params.lut_bits as i32;
        let one = (1u32 << params.alpha_bits) as f64;
        let entries = 1u32 << params.lut_bits;
        let lut = (0..entries << mag_bits)
            .map(|i| {
                let (bin, k) = ((i / entries) as usize, i % entries);
                let raw = if shift >= 0 {
                    (k as f64) * (shift as f64).exp2()
                } else {
                    k as f64 / (-shift as f64).exp2()
                };
                let d = raw / (params.sample_frac as f64).exp2();
                let a = alpha(d).clamp(0.0, 1.0) * modulation(bin).clamp(0.0, 1.0);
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
        Ok(Classify {
            params,
            shift,
            lut,
            mag_bits,
            clear: Vec::new(),
            first_visible: 0,
            clear_is_prefix: false,
        }
        .with_clear())
    }

    /// Fill [`Classify::clear`] from the table.
    fn with_clear(mut self) -> Self {
        let entries = 1usize << self.params.lut_bits;
        let mut clear = vec![0u64; entries.div_ceil(64)];
        for i in 0..entries {
            if (0..1usize << self.mag_bits)
                .all(|b| self.lut[(b << self.params.lut_bits) + i] == [0; 4])
            {
                clear[i / 64] |= 1 << (i % 64);
            }
        }
        let first = (0..entries).find(|&i| clear[i / 64] >> (i % 64) & 1 == 0);
        self.clear_is_prefix = match first {
            None => false,
            Some(k) => (k..entries).all(|i| clear[i / 64] >> (i % 64) & 1 == 0),
        };
        self.first_visible = match first {
            None => u32::MAX,
            Some(k) if self.shift >= 0 => (k as u32) << self.shift,
            Some(k) => (k as u32).div_ceil(1 << -self.shift),
        };
        self.clear = clear;
        self
    }

    /// A unit from a table given entry by entry (`2^(L+M)` entries,
    /// bin-major), as a testbench loads it.
    pub fn from_table(params: Params, mag_bits: u32, lut: Vec<Rgba>) -> Result<Self, ParamError> {
        ParamError::check("mag_bits", mag_bits as i64, 0, 8)?;
        ParamError::check("lut_bits", params.lut_bits as i64, 1, 16)?;
        ParamError::check("alpha_bits", params.alpha_bits as i64, 1, 15)?;
        ParamError::check("sample_bits", params.sample_bits as i64, 1, 32)?;
        let want = 1usize << (params.lut_bits + mag_bits);
        if lut.len() != want {
            return Err(ParamError::OutOfRange {
                name: "table entries",
                value: lut.len() as i64,
                min: want as i64,
                max: want as i64,
                why: "; the table needs 2^(lut_bits + mag_bits) entries".into(),
            });
        }
        Ok(Classify {
            params,
            shift: params.sample_bits as i32 - params.lut_bits as i32,
            lut,
            mag_bits,
            clear: Vec::new(),
            first_visible: 0,
            clear_is_prefix: false,
        }
        .with_clear())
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

    /// Classify one sample (magnitude bin 0 of a 2D table; use
    /// [`Classify::eval_bin`] there).
    #[inline(always)]
    pub fn eval(&self, sample: u32) -> Rgba {
        self.lut[self.index(sample)]
    }

    /// Classify one sample with gradient-magnitude bin `bin` (clamped to the
    /// last bin).
    #[inline(always)]
    pub fn eval_bin(&self, sample: u32, bin: usize) -> Rgba {
        let b = bin.min((1 << self.mag_bits) - 1);
        self.lut[(b << self.params.lut_bits) + self.index(sample)]
    }

    /// M: gradient-magnitude index bits (0 for a 1D table).
    pub fn mag_bits(&self) -> u32 {
        self.mag_bits
    }

    /// Whether `sample` is transparent in every magnitude bin: its entry is
    /// `[0; 4]` (no opacity and no colour; a table given entry by entry may
    /// hold colour at zero opacity, which still adds to a premultiplied
    /// composite, so opacity alone is not enough).
    #[inline(always)]
    pub fn transparent_in_all_bins(&self, sample: u32) -> bool {
        let i = self.index(sample);
        self.clear[i / 64] >> (i % 64) & 1 == 1
    }

    /// `Some(t)` when a sample is transparent in every bin exactly when it
    /// is below `t` = [`Classify::first_visible_sample`] (the table's clear
    /// entries are a prefix, as with any opacity ramp that stays above 0
    /// once it rises): then [`Classify::transparent_in_all_bins`]`(x)` is
    /// `x < t` for every sample `x` of `sample_bits` bits, which a row of
    /// samples tests as one vector compare. `None` for a table with a clear
    /// entry above a visible one, or with none visible.
    #[inline(always)]
    pub fn transparent_below(&self) -> Option<u32> {
        self.clear_is_prefix.then_some(self.first_visible)
    }

    /// True when every sample of value 0 is fully transparent (so samples
    /// outside the volume may be skipped exactly).
    pub fn zero_is_transparent(&self) -> bool {
        self.transparent_in_all_bins(0)
    }

    /// The smallest sample whose table entry is not all zero (every sample
    /// below it classifies as fully transparent); `u32::MAX` when none is.
    pub fn first_visible_sample(&self) -> u32 {
        self.first_visible
    }

    /// The table.
    pub fn table(&self) -> &[Rgba] {
        &self.lut
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sample is transparent in every bin only when its entry is all zero
    /// in every bin: colour at zero opacity (possible in a table loaded
    /// entry by entry) still adds to a premultiplied composite.
    #[test]
    fn transparent_means_all_zero_in_every_bin() {
        let params = Params {
            sample_bits: 4,
            sample_frac: 0,
            lut_bits: 2,
            alpha_bits: 8,
        };
        // Two bins × four entries: entry 0 zero everywhere, entry 1 colour
        // without opacity, entry 2 opaque in bin 1 only, entry 3 opaque.
        let mut lut = vec![[0; 4]; 8];
        lut[1] = [0, 9, 0, 0];
        lut[4 + 2] = [5, 5, 5, 5];
        lut[3] = [7, 1, 1, 1];
        lut[4 + 3] = [7, 1, 1, 1];
        let c = Classify::from_table(params, 1, lut).unwrap();
        // Samples of 4 bits index 2-bit entries by their top bits.
        let got: Vec<bool> = [0u32, 4, 8, 12]
            .iter()
            .map(|&s| c.transparent_in_all_bins(s))
            .collect();
        assert_eq!(got, [true, false, false, false]);
        assert!(c.zero_is_transparent());
        assert_eq!(c.first_visible_sample(), 4);
        assert_eq!(c.transparent_below(), Some(4));
    }

    /// `transparent_below` is `Some(t)` exactly when the transparent
    /// samples are those below `t`, on every small table (both signs of the
    /// sample-to-index shift), and then agrees with the per-sample test.
    #[test]
    fn transparent_below_is_the_per_sample_test() {
        for (sample_bits, lut_bits) in [(4, 2), (2, 3), (3, 3)] {
            let params = Params {
                sample_bits,
                sample_frac: 0,
                lut_bits,
                alpha_bits: 8,
            };
            let entries = 1usize << lut_bits;
            // Every pattern of clear / visible entries over two bins.
            for pattern in 0u32..1 << (2 * entries) {
                let lut: Vec<Rgba> = (0..2 * entries)
                    .map(|i| {
                        if pattern >> i & 1 == 1 {
                            [3, 1, 0, 0]
                        } else {
                            [0; 4]
                        }
                    })
                    .collect();
                let c = Classify::from_table(params, 1, lut).unwrap();
                let clear: Vec<bool> = (0..1u32 << sample_bits)
                    .map(|x| c.transparent_in_all_bins(x))
                    .collect();
                // Clear samples first, then visible ones (possibly none
                // reachable: a visible entry between coarse samples).
                let is_prefix = clear.windows(2).all(|w| w[0] || !w[1]);
                match c.transparent_below() {
                    Some(t) => {
                        assert!(is_prefix, "{pattern:b}");
                        for (x, &tr) in clear.iter().enumerate() {
                            assert_eq!(tr, (x as u32) < t, "{pattern:b} {x}");
                        }
                    }
                    None => {
                        // Not a prefix of entries (a coarse sample may
                        // still see one: then the per-sample test is used).
                        let entry: Vec<bool> = (0..entries)
                            .map(|i| pattern >> i & 1 == 0 && pattern >> (entries + i) & 1 == 0)
                            .collect();
                        let entry_prefix =
                            entry.iter().any(|&t| !t) && entry.windows(2).all(|w| w[0] || !w[1]);
                        assert!(!entry_prefix, "{pattern:b}");
                        assert!(
                            !is_prefix || sample_bits < lut_bits || entry.iter().all(|&t| t),
                            "{pattern:b}"
                        );
                    }
                }
            }
        }
    }
}
