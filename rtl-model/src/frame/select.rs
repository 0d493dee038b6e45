//! Which blocks of rays of a plane TRILIN interpolates (every live ray,
//! visible blocks, MIP blocks above the running maxima, gradient neighbours),
//! as bit masks and their runs.

use super::*;

/// Which blocks of rays of a plane TRILIN interpolates.
#[derive(Clone, Copy)]
pub(super) enum Select<'a> {
    /// Every live ray.
    All,
    /// Blocks whose voxels (`cmax`, `umax`: [`beam_maxima`] of the two PRPs)
    /// reach `t` (data units): the only ones that may hold a visible
    /// sample.
    Visible {
        t: u32,
        cmax: &'a [u16],
        umax: &'a [u16],
    },
    /// Blocks where a sample, or a gradient neighbour of one, may be
    /// visible: `wv` are the [`dilated_bits`] (for `t`) of PRPs `j − 1 ..=
    /// j + 2` (none set for PRPs outside the base plane's neighbours);
    /// blocks outside the live rays are picked too (their samples are
    /// written as 0, which a neighbour reads).
    Needed { wv: [&'a [u64]; 4] },
    /// MIP: blocks where some sample may exceed its ray's running maximum
    /// (`PlaneOut::mip`, folded slice by slice here): a sample never exceeds
    /// the largest of its eight voxels times `2^g`, so a block whose voxels
    /// times `2^g` do not exceed the smallest running maximum of its rays
    /// changes no maximum and is not interpolated.
    /// (`tok`: AVX2 for the comparison, see [`raising_bits`].)
    Mip {
        tok: Option<Avx2>,
        g: u32,
        cmax: &'a [u16],
        umax: &'a [u16],
    },
}

impl Select<'_> {
    /// Whether it picks each block `b < nb` of slice `s`, as bit `b` of
    /// `out` (`nb` bits; no branch per block).
    #[inline(always)]
    pub(super) fn mask(&self, s: usize, nb: usize, out: &mut [u64]) {
        /// Bit `b` of `out`: whether the largest of `rows[..][b]` is at
        /// least `t` (64 blocks at a time: a vector maximum, then a compare
        /// gathered into a word).
        #[inline(always)]
        fn fill(out: &mut [u64], rows: [&[u16]; 4], t: u32) {
            let nb = rows[0].len();
            for (w, o) in out.iter_mut().enumerate() {
                let (lo, hi) = (64 * w, (64 * w + 64).min(nb));
                let mut m = [0u16; 64];
                for r in rows {
                    for (x, &y) in m.iter_mut().zip(&r[lo..hi]) {
                        *x = (*x).max(y);
                    }
                }
                *o = bits_at_least(&m[..hi - lo], t);
            }
        }
        match *self {
            Select::All | Select::Mip { .. } => out.fill(u64::MAX),
            Select::Visible { t, cmax, umax } => {
                let (a, b) = (s * nb..(s + 1) * nb, (s + 1) * nb..(s + 2) * nb);
                let rows = [&cmax[a.clone()], &cmax[b.clone()], &umax[a], &umax[b]];
                fill(out, rows, t);
            }
            Select::Needed { wv } => {
                let words = out.len();
                out.fill(0);
                for w in wv {
                    for (o, &x) in out.iter_mut().zip(&w[s * words..(s + 1) * words]) {
                        *o |= x;
                    }
                }
            }
        }
    }
}

/// The maximal runs `(start, end, bit)` of equal bits of a bit set over
/// `from..to`, in order.
pub(super) struct Runs<'a> {
    pub(super) words: &'a [u64],
    pub(super) at: usize,
    pub(super) to: usize,
}

impl<'a> Runs<'a> {
    pub(super) fn new(words: &'a [u64], from: usize, to: usize) -> Runs<'a> {
        Runs {
            words,
            at: from,
            to,
        }
    }
}

impl Iterator for Runs<'_> {
    type Item = (usize, usize, bool);

    #[inline(always)]
    fn next(&mut self) -> Option<(usize, usize, bool)> {
        let start = self.at;
        if start >= self.to {
            return None;
        }
        let bit = self.words[start / 64] >> (start % 64) & 1 == 1;
        // The first position from `start` on whose bit differs.
        let mut e = start;
        while e < self.to {
            let w = self.words[e / 64];
            let differs = if bit { !w } else { w } >> (e % 64);
            if differs != 0 {
                e += differs.trailing_zeros() as usize;
                break;
            }
            e = (e / 64 + 1) * 64;
        }
        self.at = e.min(self.to);
        Some((start, self.at, bit))
    }
}

/// The slices a block's tree visits: with `bits` (compositing with
/// skipping) those whose bit is set, in increasing order; otherwise `range`.
pub(super) struct Slices<'a> {
    pub(super) bits: Option<&'a [u64]>,
    pub(super) next_word: usize,
    pub(super) word: usize,
    pub(super) cur: u64,
    pub(super) range: std::ops::Range<usize>,
}

impl<'a> Slices<'a> {
    pub(super) fn new(bits: Option<&'a [u64]>, range: std::ops::Range<usize>) -> Slices<'a> {
        Slices {
            bits,
            next_word: 0,
            word: 0,
            cur: 0,
            range,
        }
    }
}

impl Iterator for Slices<'_> {
    type Item = usize;

    #[inline(always)]
    fn next(&mut self) -> Option<usize> {
        let Some(bits) = self.bits else {
            return self.range.next();
        };
        while self.cur == 0 {
            if self.next_word >= bits.len() {
                return None;
            }
            self.cur = bits[self.next_word];
            self.word = self.next_word;
            self.next_word += 1;
        }
        let t = self.cur.trailing_zeros() as usize;
        self.cur &= self.cur - 1;
        Some(self.word * 64 + t)
    }
}

/// Largest sample of blocks `b0..b1` of a row (in `m[b]`).
#[inline(always)]
pub(super) fn block_max(row: &[u32], m: &mut [u32], b0: usize, b1: usize) {
    let wb = row.len();
    for b in b0..b1 {
        let e = ((b + 1) * BLOCK).min(wb);
        m[b] = match <&[u32; BLOCK]>::try_from(&row[b * BLOCK..e]) {
            Ok(c) => c.iter().fold(0, |a, &v| a.max(v)),
            Err(_) => row[b * BLOCK..e].iter().fold(0, |a, &v| a.max(v)),
        };
    }
}
