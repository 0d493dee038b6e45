//! Packing port fields into one wide vector word, and `$readmemh` hex text.
//!
//! A word is a `bitvec` bit vector, bit 0 the least significant
//! (`Lsb0` over `u64` elements). Fields are packed MSB-first in port order:
//! the first field occupies the top bits. Values are range-checked before
//! they are stored (a field value wider than its field is an error, never
//! silently truncated: `bitvec`'s `store_le` does not check).

use crate::VectorError;
use bitvec::prelude::*;

/// A `bits`-wide unsigned word.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Word {
    bits: BitVec<u64, Lsb0>,
}

impl Word {
    /// An all-zero word of `bits` bits.
    pub fn zero(bits: u32) -> Word {
        Word {
            bits: bitvec![u64, Lsb0; 0; bits as usize],
        }
    }

    /// Width in bits.
    pub fn bits(&self) -> u32 {
        self.bits.len() as u32
    }

    /// Store `value` into bits `lsb .. lsb + width`. Errors when `value`
    /// does not fit `width` bits or the field leaves the word.
    pub fn set(&mut self, lsb: u32, width: u32, value: u64) -> Result<(), VectorError> {
        if width == 0 || width > 64 || lsb + width > self.bits() {
            return Err(VectorError::Layout(format!(
                "field [{}:{}] does not fit a {}-bit word",
                (lsb + width).saturating_sub(1),
                lsb,
                self.bits()
            )));
        }
        if width < 64 && value >> width != 0 {
            return Err(VectorError::Layout(format!(
                "value {value:#x} does not fit {width} bits"
            )));
        }
        self.bits[lsb as usize..(lsb + width) as usize].store_le(value);
        Ok(())
    }

    /// Read bits `lsb .. lsb + width` (`1 ≤ width ≤ 64`).
    ///
    /// # Panics
    /// When the field leaves the word or `width` is 0 or above 64.
    pub fn get(&self, lsb: u32, width: u32) -> u64 {
        self.bits[lsb as usize..(lsb + width) as usize].load_le()
    }

    /// Number of hex digits a word of `bits` bits takes.
    pub fn hex_digits(bits: u32) -> usize {
        (bits as usize).div_ceil(4)
    }

    /// Fixed-width upper-case-free hex text, most significant digit first.
    pub fn to_hex(&self) -> String {
        let n = Self::hex_digits(self.bits());
        let mut s = String::with_capacity(n);
        for d in (0..n).rev() {
            let pos = (d * 4) as u32;
            let nib = self.get(pos, 4.min(self.bits() - pos));
            s.push(char::from_digit(nib as u32, 16).expect("nibble < 16"));
        }
        s
    }

    /// Parse fixed-width hex text. Errors on a wrong digit count, a non-hex
    /// character, or bits set above `bits`.
    pub fn from_hex(text: &str, bits: u32) -> Result<Word, String> {
        let n = Self::hex_digits(bits);
        if text.len() != n {
            return Err(format!(
                "expected {n} hex digits, found {} characters",
                text.len()
            ));
        }
        let mut w = Word::zero(bits);
        for (i, c) in text.chars().rev().enumerate() {
            let nib = c
                .to_digit(16)
                .ok_or_else(|| format!("{c:?} is not a hex digit"))? as u64;
            let pos = (i * 4) as u32;
            let width = 4.min(bits - pos);
            if nib >> width != 0 {
                return Err(format!(
                    "bits above bit {} are set (the word is {bits} bits)",
                    bits - 1
                ));
            }
            w.set(pos, width, nib).map_err(|e| e.to_string())?;
        }
        Ok(w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn word_rejects_wide_values() {
        let mut w = Word::zero(12);
        assert!(w.set(0, 4, 16).is_err());
        assert!(w.set(10, 4, 1).is_err());
        assert!(w.set(8, 4, 15).is_ok());
        assert_eq!(w.to_hex(), "f00");
        assert!(Word::from_hex("1f00", 12).is_err());
        assert!(Word::from_hex("g00", 12).is_err());
        assert!(
            Word::from_hex("f00", 11).is_err(),
            "bit 11 of an 11-bit word"
        );
    }

    /// `bitvec`'s `store_le`/`load_le` against the bit-by-bit definition,
    /// at every offset and width across element boundaries (its unaligned
    /// accessors have had bugs, so the layout is pinned here).
    #[test]
    fn word_fields_match_the_bitwise_definition() {
        let mut r = crate::rng::SplitMix64::new(5);
        for total in [1u32, 63, 64, 65, 127, 128, 129, 200] {
            for lsb in 0..total {
                for width in 1..=64.min(total - lsb) {
                    let v = r.bits(width);
                    let mut w = Word::zero(total);
                    let noise: Vec<bool> = (0..total).map(|_| r.chance(1, 2)).collect();
                    for (k, &b) in noise.iter().enumerate() {
                        w.set(k as u32, 1, b as u64).unwrap();
                    }
                    w.set(lsb, width, v).unwrap();
                    for k in 0..total {
                        let want = if (lsb..lsb + width).contains(&k) {
                            (v >> (k - lsb)) & 1 == 1
                        } else {
                            noise[k as usize]
                        };
                        assert_eq!(
                            w.get(k, 1) == 1,
                            want,
                            "total {total} lsb {lsb} width {width} bit {k}"
                        );
                    }
                    assert_eq!(
                        w.get(lsb, width),
                        v,
                        "total {total} lsb {lsb} width {width}"
                    );
                }
            }
        }
    }

    proptest! {
        #[test]
        fn word_fields_roundtrip(widths in proptest::collection::vec(1u32..=40, 1..12), seed in any::<u64>()) {
            let total: u32 = widths.iter().sum();
            let mut r = crate::rng::SplitMix64::new(seed);
            let vals: Vec<u64> = widths.iter().map(|&w| r.bits(w)).collect();
            let mut word = Word::zero(total);
            let mut lsb = total;
            for (&w, &v) in widths.iter().zip(&vals) {
                lsb -= w;
                word.set(lsb, w, v).unwrap();
            }
            let back = Word::from_hex(&word.to_hex(), total).unwrap();
            let mut lsb = total;
            for (&w, &v) in widths.iter().zip(&vals) {
                lsb -= w;
                prop_assert_eq!(back.get(lsb, w), v);
            }
        }
    }
}
