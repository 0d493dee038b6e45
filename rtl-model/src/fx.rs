//! Fixed-point core shared by every hardware unit.
//!
//! Values are plain integers (`i64` raw bits) interpreted with a [`Format`]:
//! `width` bits (1..=32), signed (two's complement) or unsigned, and
//! `frac_bits` fraction bits, so a raw integer `r` stands for `r / 2^frac_bits`.
//! Intermediates are carried in `i64` (every unit documents the widest
//! intermediate it forms; none exceeds 63 bits).
//!
//! Changing the number of fraction bits is the one place where precision is
//! lost. It is done by [`requantize`], with an explicit [`Quant`] (rounding)
//! and [`Overflow`] mode: there are no implicit defaults anywhere in cube3.
//! The words used for rounding follow the `fixed` crate:
//!
//! | mode | meaning | hardware |
//! |---|---|---|
//! | [`Quant::Trunc`] | towards −∞ (drop the low bits) | `x >>> k` |
//! | [`Quant::TowardZero`] | towards zero | `(x + (x<0 ? 2^k-1 : 0)) >>> k` |
//! | [`Quant::HalfUp`] | nearest, ties towards +∞ | `(x + 2^(k-1)) >>> k` |
//! | [`Quant::HalfEven`] | nearest, ties to even | `q + (r > h \|\| (r == h && q[0]))` |
//!
//! Overflow after rounding: [`Overflow::Wrap`] keeps the low `width` bits
//! (two's complement wrap for signed formats), [`Overflow::Saturate`] clamps to
//! the format's range.

use serde::{Deserialize, Serialize};
use std::fmt;

/// Widest value a port or stage may have, in bits.
pub const MAX_WIDTH: u32 = 32;

/// Errors for a format or mode that cannot work. Messages name the parameter
/// and the allowed range.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ParamError {
    /// A width or fraction-bit count outside its allowed range.
    #[error("{name} = {value} is out of range: allowed {min}..={max}{why}")]
    OutOfRange {
        /// The parameter's name, as in `Params`.
        name: &'static str,
        /// The value given.
        value: i64,
        /// Smallest allowed value.
        min: i64,
        /// Largest allowed value.
        max: i64,
        /// Extra explanation (starts with "; " when present).
        why: String,
    },
    /// A mode name that is not known.
    #[error("{name} = {value:?} is not a known mode: allowed {allowed}")]
    UnknownMode {
        /// The parameter's name.
        name: &'static str,
        /// The value given.
        value: String,
        /// The allowed values, comma separated.
        allowed: &'static str,
    },
}

impl ParamError {
    /// Shorthand for [`ParamError::OutOfRange`] without extra explanation.
    pub fn range(name: &'static str, value: i64, min: i64, max: i64) -> Self {
        ParamError::OutOfRange {
            name,
            value,
            min,
            max,
            why: String::new(),
        }
    }

    /// Check `min <= value <= max`, naming the parameter on failure.
    pub fn check(name: &'static str, value: i64, min: i64, max: i64) -> Result<(), Self> {
        if value < min || value > max {
            Err(Self::range(name, value, min, max))
        } else {
            Ok(())
        }
    }
}

/// Rounding (quantization) mode used when fraction bits are dropped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Quant {
    /// Towards −∞: the dropped bits are discarded.
    Trunc,
    /// Towards zero: like `Trunc` for non-negative values, rounds negatives up.
    TowardZero,
    /// Nearest, ties towards +∞ ("round half up"): add half an LSB, truncate.
    HalfUp,
    /// Nearest, ties to even ("convergent rounding").
    HalfEven,
}

impl Quant {
    /// All modes, in the order of their Verilog parameter code.
    pub const ALL: [Quant; 4] = [
        Quant::Trunc,
        Quant::TowardZero,
        Quant::HalfUp,
        Quant::HalfEven,
    ];
    /// The allowed names, for error messages and `--help`.
    pub const NAMES: &'static str = "trunc, toward-zero, half-up, half-even";

    /// The integer code of this mode in the reference Verilog
    /// (`0` trunc, `1` toward-zero, `2` half-up, `3` half-even).
    pub fn code(self) -> u32 {
        match self {
            Quant::Trunc => 0,
            Quant::TowardZero => 1,
            Quant::HalfUp => 2,
            Quant::HalfEven => 3,
        }
    }

    /// The name used on the command line and in manifests.
    pub fn name(self) -> &'static str {
        match self {
            Quant::Trunc => "trunc",
            Quant::TowardZero => "toward-zero",
            Quant::HalfUp => "half-up",
            Quant::HalfEven => "half-even",
        }
    }

    /// Parse a mode name; `param` names the parameter in the error.
    pub fn parse(param: &'static str, s: &str) -> Result<Quant, ParamError> {
        Quant::ALL
            .into_iter()
            .find(|q| q.name() == s)
            .ok_or_else(|| ParamError::UnknownMode {
                name: param,
                value: s.to_string(),
                allowed: Quant::NAMES,
            })
    }

    /// True for the round-to-nearest modes.
    pub fn is_nearest(self) -> bool {
        matches!(self, Quant::HalfUp | Quant::HalfEven)
    }

    /// The range of `rounded − exact`, in LSBs of the result, when `k`
    /// fraction bits are dropped from a **non-negative** value whose dropped
    /// bits can take any pattern:
    ///
    /// | mode | interval |
    /// |---|---|
    /// | trunc, toward-zero | `[−(1 − 2^-k), 0]` |
    /// | half-up | `[−(1/2 − 2^-k), +1/2]` |
    /// | half-even | `[−1/2, +1/2]` |
    ///
    /// `[0, 0]` when `k == 0`. Both ends are attained.
    pub fn error_interval_lsb(self, k: u32) -> (f64, f64) {
        if k == 0 {
            return (0.0, 0.0);
        }
        let lsb = (-(k as f64)).exp2();
        match self {
            Quant::Trunc | Quant::TowardZero => (-(1.0 - lsb), 0.0),
            Quant::HalfUp => (-(0.5 - lsb), 0.5),
            Quant::HalfEven => (-0.5, 0.5),
        }
    }
}

impl fmt::Display for Quant {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// What happens when a rounded value does not fit its format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Overflow {
    /// Keep the low `width` bits (two's complement wrap).
    Wrap,
    /// Clamp to the smallest / largest representable value.
    Saturate,
}

impl Overflow {
    /// The allowed names, for error messages.
    pub const NAMES: &'static str = "wrap, saturate";

    /// The name used on the command line and in manifests.
    pub fn name(self) -> &'static str {
        match self {
            Overflow::Wrap => "wrap",
            Overflow::Saturate => "saturate",
        }
    }

    /// Parse a mode name; `param` names the parameter in the error.
    pub fn parse(param: &'static str, s: &str) -> Result<Overflow, ParamError> {
        match s {
            "wrap" => Ok(Overflow::Wrap),
            "saturate" => Ok(Overflow::Saturate),
            _ => Err(ParamError::UnknownMode {
                name: param,
                value: s.into(),
                allowed: Self::NAMES,
            }),
        }
    }
}

/// A fixed-point format: `width` bits, signedness and fraction bits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Format {
    /// Total bits, 1..=32.
    pub width: u32,
    /// Two's complement when true.
    pub signed: bool,
    /// Fraction bits: the raw integer `r` stands for `r / 2^frac_bits`.
    pub frac_bits: u32,
}

impl Format {
    /// A validated format; `name` is the parameter named in errors.
    pub fn new(
        name: &'static str,
        width: u32,
        signed: bool,
        frac_bits: u32,
    ) -> Result<Format, ParamError> {
        ParamError::check(name, width as i64, 1, MAX_WIDTH as i64)?;
        Ok(Format {
            width,
            signed,
            frac_bits,
        })
    }

    /// Unsigned format without validation, for widths already checked.
    pub(crate) const fn unsigned(width: u32, frac_bits: u32) -> Format {
        Format {
            width,
            signed: false,
            frac_bits,
        }
    }

    /// Smallest raw value.
    pub fn min_raw(self) -> i64 {
        if self.signed {
            -(1i64 << (self.width - 1))
        } else {
            0
        }
    }

    /// Largest raw value.
    pub fn max_raw(self) -> i64 {
        if self.signed {
            (1i64 << (self.width - 1)) - 1
        } else {
            (1i64 << self.width) - 1
        }
    }

    /// Bit mask of the low `width` bits.
    pub fn mask(self) -> u64 {
        mask(self.width)
    }

    /// True when `raw` is representable.
    pub fn contains(self, raw: i64) -> bool {
        raw >= self.min_raw() && raw <= self.max_raw()
    }

    /// The raw value as the `width`-bit pattern a port carries.
    pub fn to_bits(self, raw: i64) -> u64 {
        (raw as u64) & self.mask()
    }

    /// The raw value of a `width`-bit pattern (sign-extended when signed).
    pub fn from_bits(self, bits: u64) -> i64 {
        let b = bits & self.mask();
        if self.signed && self.width < 64 && (b >> (self.width - 1)) & 1 == 1 {
            (b as i64) - (1i64 << self.width)
        } else {
            b as i64
        }
    }

    /// The real value of a raw integer.
    pub fn to_f64(self, raw: i64) -> f64 {
        raw as f64 / (self.frac_bits as f64).exp2()
    }
}

/// Low `w` bits set (`w` in 0..=64).
pub const fn mask(w: u32) -> u64 {
    if w >= 64 {
        u64::MAX
    } else {
        (1u64 << w) - 1
    }
}

/// What one requantization did: for coverage reports and tie tests.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct QuantEvent {
    /// Some dropped bit was non-zero (the result is not exact).
    pub inexact: bool,
    /// The dropped bits were exactly one half LSB.
    pub tie: bool,
    /// The result was rounded up (towards +∞) from the truncated value.
    pub rounded_up: bool,
    /// The rounded value did not fit and was saturated or wrapped.
    pub overflow: bool,
}

/// Shift `x` right by `k` bits with rounding mode `q` (no overflow handling).
///
/// The result is the integer `round_q(x / 2^k)`. `k` may be 0 (exact). Needs
/// `k <= 62`.
pub fn shift_round(x: i64, k: u32, q: Quant) -> (i64, QuantEvent) {
    if k == 0 {
        return (x, QuantEvent::default());
    }
    debug_assert!(k <= 62, "shift_round: k = {k} > 62");
    let t = x >> k; // towards −∞
    let r = x & ((1i64 << k) - 1); // dropped bits, 0 <= r < 2^k
    let half = 1i64 << (k - 1);
    let up = match q {
        Quant::Trunc => false,
        Quant::TowardZero => x < 0 && r != 0,
        Quant::HalfUp => r >= half,
        Quant::HalfEven => r > half || (r == half && (t & 1) == 1),
    };
    let ev = QuantEvent {
        inexact: r != 0,
        tie: r == half,
        rounded_up: up,
        overflow: false,
    };
    (t + up as i64, ev)
}

/// Bring `x` (with `from_frac` fraction bits) to format `to`: round when
/// fraction bits are dropped (mode `q`), shift left (exact) when fraction bits
/// are added, then handle overflow with `o`.
///
/// Intermediates must stay within `i64`: callers guarantee
/// `|x| < 2^62` and `to.frac_bits - from_frac <= 62 - bits(x)`.
pub fn requantize(x: i64, from_frac: u32, to: Format, q: Quant, o: Overflow) -> (i64, QuantEvent) {
    let (v, mut ev) = if from_frac >= to.frac_bits {
        shift_round(x, from_frac - to.frac_bits, q)
    } else {
        (x << (to.frac_bits - from_frac), QuantEvent::default())
    };
    if to.contains(v) {
        return (v, ev);
    }
    ev.overflow = true;
    let out = match o {
        Overflow::Saturate => v.clamp(to.min_raw(), to.max_raw()),
        Overflow::Wrap => to.from_bits(v as u64),
    };
    (out, ev)
}

/// Linear interpolation datapath shared by the interpolating units:
/// `a·2^wb + w·(b − a)`, the exact value of `a + (w / 2^wb)(b − a)` scaled by
/// `2^wb`. No rounding happens here.
///
/// Ranges: for `a, b` in `[lo, hi]` and `0 <= w < 2^wb`, the result lies in
/// `[lo·2^wb, hi·2^wb]`; the product `w·(b − a)` needs `bits(b − a) + wb`
/// signed bits.
#[inline(always)]
pub fn lerp_raw(a: i64, b: i64, w: i64, wb: u32) -> i64 {
    (a << wb) + w * (b - a)
}

#[cfg(test)]
mod tests {
    use super::*;
    use fixed::types::extra::{U0, U12, U16, U4, U8};
    use fixed::{FixedI16, FixedI32, FixedI8, FixedU16, FixedU8};
    use proptest::prelude::*;

    /// Reference rounding by exact rational arithmetic in i128.
    fn ref_round(x: i64, k: u32, q: Quant) -> i64 {
        let d = 1i128 << k;
        let x = x as i128;
        let fl = x.div_euclid(d);
        let r = x - fl * d;
        let v = match q {
            Quant::Trunc => fl,
            Quant::TowardZero => {
                if x < 0 && r != 0 {
                    fl + 1
                } else {
                    fl
                }
            }
            Quant::HalfUp => (x + d / 2).div_euclid(d),
            Quant::HalfEven => {
                if 2 * r > d || (2 * r == d && fl % 2 != 0) {
                    fl + 1
                } else {
                    fl
                }
            }
        };
        v as i64
    }

    #[test]
    fn fx_shift_round_ties() {
        // 2.5, 3.5, -2.5, -3.5 with one fraction bit.
        let cases = [
            (5, [2, 2, 3, 2]),
            (7, [3, 3, 4, 4]),
            (-5, [-3, -2, -2, -2]),
            (-7, [-4, -3, -3, -4]),
        ];
        for (x, want) in cases {
            for (q, w) in Quant::ALL.into_iter().zip(want) {
                assert_eq!(shift_round(x, 1, q).0, w, "x = {x}/2, mode {q}");
                assert!(shift_round(x, 1, q).1.tie);
            }
        }
    }

    #[test]
    fn fx_requantize_overflow_modes() {
        let u4 = Format::unsigned(4, 0);
        assert_eq!(
            requantize(17, 0, u4, Quant::Trunc, Overflow::Saturate).0,
            15
        );
        assert_eq!(requantize(17, 0, u4, Quant::Trunc, Overflow::Wrap).0, 1);
        assert_eq!(requantize(-1, 0, u4, Quant::Trunc, Overflow::Saturate).0, 0);
        let s4 = Format {
            width: 4,
            signed: true,
            frac_bits: 0,
        };
        assert_eq!(requantize(8, 0, s4, Quant::Trunc, Overflow::Wrap).0, -8);
        assert_eq!(
            requantize(-9, 0, s4, Quant::Trunc, Overflow::Saturate).0,
            -8
        );
        assert!(
            requantize(-9, 0, s4, Quant::Trunc, Overflow::Saturate)
                .1
                .overflow
        );
    }

    #[test]
    fn fx_format_rejects_widths() {
        assert!(Format::new("w", 0, false, 0).is_err());
        let e = Format::new("voxel_bits", 40, false, 0)
            .unwrap_err()
            .to_string();
        assert_eq!(e, "voxel_bits = 40 is out of range: allowed 1..=32");
        assert!(Format::new("w", 32, true, 0).is_ok());
    }

    #[test]
    fn fx_bits_roundtrip_signed() {
        let f = Format {
            width: 5,
            signed: true,
            frac_bits: 2,
        };
        for raw in f.min_raw()..=f.max_raw() {
            assert_eq!(f.from_bits(f.to_bits(raw)), raw);
        }
    }

    #[test]
    fn fx_quant_parse_names() {
        for q in Quant::ALL {
            assert_eq!(Quant::parse("q", q.name()).unwrap(), q);
        }
        let e = Quant::parse("z_quant", "nearest").unwrap_err().to_string();
        assert!(e.contains("z_quant") && e.contains("half-even"), "{e}");
    }

    proptest! {
        #[test]
        fn fx_shift_round_matches_rational(x in -(1i64 << 40)..(1i64 << 40), k in 0u32..20, qi in 0usize..4) {
            let q = Quant::ALL[qi];
            prop_assert_eq!(shift_round(x, k, q).0, ref_round(x, k, q));
        }

        // Cross-checks against the `fixed` crate, at the widths it can express.

        #[test]
        fn fx_trunc_saturate_matches_fixed_i32_to_i8(bits in any::<i32>()) {
            let src = FixedI32::<U16>::from_bits(bits);
            let want = FixedI8::<U4>::saturating_from_num(src).to_bits() as i64;
            let to = Format { width: 8, signed: true, frac_bits: 4 };
            prop_assert_eq!(requantize(bits as i64, 16, to, Quant::Trunc, Overflow::Saturate).0, want);
        }

        #[test]
        fn fx_trunc_wrap_matches_fixed_i32_to_i16(bits in any::<i32>()) {
            let src = FixedI32::<U16>::from_bits(bits);
            let want = FixedI16::<U12>::wrapping_from_num(src).to_bits() as i64;
            let to = Format { width: 16, signed: true, frac_bits: 12 };
            prop_assert_eq!(requantize(bits as i64, 16, to, Quant::Trunc, Overflow::Wrap).0, want);
        }

        #[test]
        fn fx_trunc_saturate_matches_fixed_unsigned(bits in any::<i32>()) {
            let src = FixedI32::<U8>::from_bits(bits);
            let want = FixedU8::<U4>::saturating_from_num(src).to_bits() as i64;
            let to = Format { width: 8, signed: false, frac_bits: 4 };
            prop_assert_eq!(requantize(bits as i64, 8, to, Quant::Trunc, Overflow::Saturate).0, want);
        }

        #[test]
        fn fx_nearest_and_zero_match_fixed(bits in (i32::MIN / 4)..(i32::MAX / 4)) {
            // fixed rounds to an integer (U0) with round_ties_even / round_to_zero;
            // half-up is floor(x + 1/2), which fixed spells (x + 0.5).floor().
            let x = FixedI32::<U8>::from_bits(bits);
            let to = Format { width: 32, signed: true, frac_bits: 0 };
            let half = FixedI32::<U8>::from_bits(128);
            let cases = [
                (Quant::HalfEven, x.round_ties_even()),
                (Quant::TowardZero, x.round_to_zero()),
                (Quant::HalfUp, (x + half).floor()),
                (Quant::Trunc, x.floor()),
            ];
            for (q, f) in cases {
                let want = FixedI32::<U0>::from_num(f).to_bits() as i64;
                prop_assert_eq!(requantize(bits as i64, 8, to, q, Overflow::Wrap).0, want, "mode {}", q);
            }
        }

        #[test]
        fn fx_lerp_matches_fixed_lerp_trunc(a in any::<u8>(), b in any::<u8>(), w in any::<u8>()) {
            // fixed's lerp on U16 storage with 8 fraction bits: a + w(b−a),
            // rounded towards −∞ like every fixed multiply. Our datapath gives
            // the exact value times 2^8; truncating it must match bit for bit.
            let fa = FixedU16::<U8>::from_num(a);
            let fb = FixedU16::<U8>::from_num(b);
            let fw = FixedU16::<U8>::from_bits(w as u16);
            let want = fw.lerp(fa, fb).to_bits() as i64;
            let raw = lerp_raw(a as i64, b as i64, w as i64, 8);
            prop_assert_eq!(raw, want);
        }
    }
}
