//! Block maxima and block bits of PRP buffer rows: the largest voxel of each
//! block of rays, and the threshold comparison as column bits dilated into
//! block bits (the gradient's block selection).

use super::*;

/// Rays per block in the projection trees.
pub(super) const BLOCK: usize = 16;

pub(super) fn wb_blocks(wb: usize) -> usize {
    wb.div_ceil(BLOCK)
}

/// For each buffer row `$s` (`$cols` voxels of `$buf`, as `$row`) and its
/// `$per` outputs `$o` of `$out`: `$body`; rows without `$hot[$s]` get
/// zeros instead. (A macro, so the body is inlined where it is written: a
/// closure handed to a helper was not.)
macro_rules! hot_rows {
    ($buf:expr, $cols:expr, $out:expr, $per:expr, $hot:expr, |$s:ident, $row:ident, $o:ident| $body:block) => {
        for ($s, ($row, $o)) in $buf.chunks_exact($cols).zip($out.chunks_exact_mut($per)).enumerate() {
            if $hot.is_some_and(|h: &[bool]| !h[$s]) {
                $o.fill(Default::default());
            } else $body
        }
    };
}

/// Largest voxel of columns `16b − left ..= 16b + 15 + right` of every
/// buffer row of PRP `j` (`out`: a row of `nb` per buffer row). With
/// `hot` ([`Geo::hot_beams`] for a threshold `t`), rows `s` without
/// `hot[s]` get 0 instead: every voxel there is below `t`, so the maxima
/// compare with `t` the same way.
#[inline(always)]
pub(super) fn row_maxima(
    tok: Option<Avx2>,
    buf: &[u16],
    geo: &Geo,
    j: usize,
    reach: (usize, usize),
    hot: Option<&[bool]>,
    out: &mut [u16],
) {
    let cols = geo.wb + 1;
    let nb = wb_blocks(cols - 1);
    hot_rows!(buf, cols, out, nb, hot, |s, row, m| {
        // Only blocks reaching the beam's in-volume columns can be non-zero.
        let (lo, hi) = geo.beam_span(j, s);
        let (b0, b1) = block_span(lo, hi, nb);
        m[..b0].fill(0);
        m[b1..].fill(0);
        block_maxima(tok, row, reach, b0..b1, m);
    });
}

/// `out[b]` for the blocks `b` of `blocks`: the largest voxel of columns
/// `16b − left ..= 16b + 15 + right` of `row` (columns outside it count as
/// 0). With AVX2 and the reach `(0, 1)` of [`beam_maxima`], eight blocks
/// at a time ([`crate::isa::x86::block_maxima8`]) where their windows lie
/// in `row`, the last eight overlapping the ones before when the blocks
/// are not a multiple of eight; the other blocks one by one.
#[inline(always)]
pub(super) fn block_maxima(
    tok: Option<Avx2>,
    row: &[u16],
    (left, right): (usize, usize),
    blocks: std::ops::Range<usize>,
    out: &mut [u16],
) {
    let mut b = blocks.start;
    #[cfg(target_arch = "x86_64")]
    if let (Some(tok), (0, 1)) = (tok, (left, right)) {
        // Blocks `..fit` have all 17 columns of their window in `row`.
        let fit = (row.len().saturating_sub(1) / BLOCK).min(blocks.end);
        // A group's 129 columns (always there below `fit`; should one not
        // be, its blocks are left to the loop below, never unwritten).
        let group = |b: usize| row.get(BLOCK * b..)?.first_chunk::<129>();
        while b + 8 <= fit {
            let Some(w) = group(b) else { break };
            out[b..b + 8].copy_from_slice(&crate::isa::x86::block_maxima8(tok, w));
            b += 8;
        }
        if b < fit && fit >= blocks.start + 8 {
            if let Some(w) = group(fit - 8) {
                out[fit - 8..fit].copy_from_slice(&crate::isa::x86::block_maxima8(tok, w));
                b = fit;
            }
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = tok;
    // Whole 16-column chunks reduce in vector registers; the columns
    // beyond a block's chunk are read one by one.
    let (chunks, tail) = row.as_chunks::<BLOCK>();
    let at = |c: usize| row.get(c).copied().unwrap_or(0);
    for (b, x) in out.iter_mut().enumerate().take(blocks.end).skip(b) {
        let mut v = match chunks.get(b) {
            Some(c) => c.iter().fold(0, |a, &v| a.max(v)),
            None => tail.iter().fold(0, |a, &v| a.max(v)),
        };
        for l in 1..=left.min(b * BLOCK) {
            v = v.max(at(b * BLOCK - l));
        }
        for r in 0..right {
            v = v.max(at((b + 1) * BLOCK + r));
        }
        *x = v;
    }
}

/// Largest voxel of columns `16b ..= 16b + 16` (the voxels the samples of
/// block `b` read) of every buffer row (`hot`: see [`row_maxima`]).
#[inline(always)]
pub(super) fn beam_maxima(
    tok: Option<Avx2>,
    buf: &[u16],
    geo: &Geo,
    j: usize,
    hot: Option<&[bool]>,
    out: &mut [u16],
) {
    row_maxima(tok, buf, geo, j, (0, 1), hot, out);
}

/// The blocks `b0..b1` (of `nb`) whose windows, columns `16b − 1 ..=
/// 16b + 17`, may reach columns `lo..hi` (a superset; empty when `lo ≥ hi`).
#[inline(always)]
pub(super) fn block_span(lo: usize, hi: usize, nb: usize) -> (usize, usize) {
    if lo >= hi {
        return (0, 0);
    }
    let b0 = (lo.saturating_sub(BLOCK + 2) / BLOCK).min(nb);
    let b1 = (hi / BLOCK + 2).min(nb);
    (b0, b1.max(b0))
}

/// For every slice `s < nw` and block `b` of a PRP buffer (`nw + 1` rows
/// of `cols`): whether a voxel of columns `16b − 1 ..= 16b + 17` of rows
/// `s − 1 ..= s + 2` (clipped to the buffer) reaches `t` — bit `b` of word
/// `s · words + b / 64` of `out` (`words = ⌈nb / 64⌉`). Those voxels bound
/// every voxel that the samples of block `b`, one ray to either side, in
/// slices `s − 1 ..= s + 1` of either plane this PRP borders read. Each
/// buffer row's voxels are compared with `t` once ([`row_block_bits`]),
/// then the rows' bits are ORed. Rows without `hot[s]` ([`Geo::hot_beams`]
/// for `t`) hold no voxel reaching `t` and are not read. `col_bits` is
/// scratch (`⌈cols / 64⌉`), `row_bits` too (`(nw + 1) × words`).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn dilated_bits(
    tok: Option<Avx2>,
    buf: &[u16],
    geo: &Geo,
    t: u32,
    hot: Option<&[bool]>,
    col_bits: &mut [u64],
    row_bits: &mut [u64],
    out: &mut [u64],
) {
    let (nw, cols) = (geo.nw, geo.wb + 1);
    let nb = wb_blocks(geo.wb);
    let words = nb.div_ceil(64);
    hot_rows!(buf, cols, row_bits, words, hot, |_s, row, w| {
        row_block_bits::<1, 2>(tok, row, t, nb, col_bits, w)
    });
    window_or(row_bits, words, nw, out);
}

/// Row `s < nw` of `out` (`words` words a row): the OR of rows `s − 1 ..=
/// s + 2` of `rows` (`nw + 1` rows, the window clipped to them).
#[inline(always)]
pub(super) fn window_or(rows: &[u64], words: usize, nw: usize, out: &mut [u64]) {
    if words == 1 {
        // At most 64 blocks (images up to 1024 rays wide): one word a
        // row, ORed four at a time without the per-word loops.
        let rb = &rows[..=nw];
        let at = |r: usize| rb.get(r).copied().unwrap_or(0);
        for (s, o) in out[..nw].iter_mut().enumerate() {
            let prev = if s == 0 { 0 } else { rb[s - 1] };
            *o = prev | rb[s] | rb[s + 1] | at(s + 2);
        }
        return;
    }
    for (s, o) in out.chunks_exact_mut(words).enumerate().take(nw) {
        let (r0, r1) = (s.saturating_sub(1), (s + 2).min(nw));
        o.fill(0);
        for r in r0..=r1 {
            for (x, &y) in o.iter_mut().zip(&rows[r * words..(r + 1) * words]) {
                *x |= y;
            }
        }
    }
}

/// Bit `b` of `out` (`nb` bits): whether a voxel of columns `16b − L ..=
/// 16b + 15 + R` of `row` reaches `t` (columns outside `row` count as 0).
/// The columns' comparisons are a bit set (`col`, `⌈len / 64⌉` words:
/// [`bits_at_least`]); ORed with itself shifted by `−L ..= R` it holds, at
/// bit `c`, whether columns `c − L ..= c + R` reach `t`, so a block's bit is
/// whether its 16-bit field of that set is not zero.
#[inline(always)]
pub(super) fn row_block_bits<const L: usize, const R: usize>(
    tok: Option<Avx2>,
    row: &[u16],
    t: u32,
    nb: usize,
    col: &mut [u64],
    out: &mut [u64],
) {
    let n = row.len();
    let cw = n.div_ceil(64);
    for (w, c) in col[..cw].iter_mut().enumerate() {
        let m = &row[64 * w..(64 * w + 64).min(n)];
        *c = match (tok, <&[u16; 64]>::try_from(m)) {
            #[cfg(target_arch = "x86_64")]
            (Some(tok), Ok(m)) => crate::isa::x86::bits_at_least(tok, m, t),
            _ => bits_at_least(m, t),
        };
    }
    out.fill(0);
    let at = |w: usize| col.get(w).copied().filter(|_| w < cw).unwrap_or(0);
    for w in 0..(nb * BLOCK).div_ceil(64) {
        let (c, next) = (at(w), at(w + 1));
        let prev = if w == 0 { 0 } else { at(w - 1) };
        let mut e = c;
        for d in 1..=R {
            e |= (c >> d) | (next << (64 - d));
        }
        for d in 1..=L {
            e |= (c << d) | (prev >> (64 - d));
        }
        // Collapse each 16-bit field onto its lowest bit (the shifts only
        // pull bits within a field into the bits that end up there), then
        // gather the four bits 0, 16, 32, 48 into one nibble: the multiply's
        // partial products land on distinct bits, bits 48..=51 holding
        // exactly fields 0..=3.
        let mut x = e;
        x |= x >> 8;
        x |= x >> 4;
        x |= x >> 2;
        x |= x >> 1;
        let f = ((x & 0x0001_0001_0001_0001)
            .wrapping_mul((1 << 48) | (1 << 33) | (1 << 18) | (1 << 3))
            >> 48)
            & 0xF;
        let b = 4 * w;
        out[b / 64] |= f << (b % 64);
    }
    // Blocks beyond the last (a whole last word's fields) are not blocks.
    if !nb.is_multiple_of(64) {
        out[nb / 64] &= (1u64 << (nb % 64)) - 1;
    }
}

/// Bit `k`: whether `m[k] ≥ t` (`m.len() ≤ 64`). The comparisons go to
/// bytes (vector compares), and each 8 bytes of 0 or 1 to a byte of bits by
/// one multiply: byte `i` is bit `8i`, the multiplier has bits `7j + 7`
/// (`j < 8`), so the pair `j = 7 − i` puts byte `i` on bit `56 + i`; every
/// other pair lands below bit 56 or above 63 on a bit no other pair uses,
/// so nothing carries (`bits_at_least_is_the_comparison`).
#[inline(always)]
pub(super) fn bits_at_least(m: &[u16], t: u32) -> u64 {
    let mut b = [0u8; 64];
    for (x, &v) in b.iter_mut().zip(m) {
        *x = (v as u32 >= t) as u8;
    }
    pack_bytes(&b)
}

/// Bit `k` of the result: byte `k` of `b` (each 0 or 1), eight bytes at a
/// time by one multiply (see [`bits_at_least`]).
#[inline(always)]
pub(super) fn pack_bytes(b: &[u8; 64]) -> u64 {
    let mut bits = 0u64;
    for (k, c) in b.chunks_exact(8).enumerate() {
        let x = u64::from_le_bytes(c.try_into().expect("8 bytes"));
        bits |= (x.wrapping_mul(0x0102_0408_1020_4080) >> 56) << (8 * k);
    }
    bits
}
