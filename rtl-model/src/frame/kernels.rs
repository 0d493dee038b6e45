//! The frame's optimized kernels, callable one by one at a chosen
//! instruction-set level: for the parity test that runs each at every level
//! against its plain-Rust reference (`tests/tests/isa.rs`, dav1d's checkasm)
//! and for the per-kernel benchmarks (`sim/benches/kernels.rs`). The frame
//! calls the same functions.

use super::*;

/// One z-plane of the x/y transpose: `dst[y + ny·x] = src[x + nx·y]`, and
/// with `bz` the beam maxima `bz[x] = max(bz[x], max_y src[x + nx·y])`.
///
/// # Panics
/// When `src` or `dst` is not `nx · ny` long, or `bz` not `nx`.
pub fn transpose_plane(
    isa: Isa,
    src: &[u16],
    dst: &mut [u16],
    bz: Option<&mut [u16]>,
    nx: usize,
    ny: usize,
) {
    assert!(
        src.len() == nx * ny && dst.len() == nx * ny,
        "transpose_plane: sizes"
    );
    assert!(
        bz.as_ref().is_none_or(|b| b.len() == nx),
        "transpose_plane: bz"
    );
    transpose_plane_any(isa, src, dst, bz, None, nx, ny)
}

/// [`transpose_plane`] into 8-bit cells (every voxel ≤ 255: the low byte).
///
/// # Panics
/// As [`transpose_plane`].
pub fn transpose_plane8(
    isa: Isa,
    src: &[u16],
    dst: &mut [u8],
    bz: Option<&mut [u16]>,
    nx: usize,
    ny: usize,
) {
    assert!(
        src.len() == nx * ny && dst.len() == nx * ny,
        "transpose_plane8: sizes"
    );
    assert!(
        bz.as_ref().is_none_or(|b| b.len() == nx),
        "transpose_plane8: bz"
    );
    transpose_plane_any(isa, src, dst, bz, None, nx, ny)
}

/// `bz[x] = max_y src[x + nx·y]` over the rows of `nx = bz.len()` voxels.
///
/// # Panics
/// When `src.len()` is not a multiple of `bz.len()`.
pub fn column_maxima(isa: Isa, src: &[u16], bz: &mut [u16]) {
    assert!(
        !bz.is_empty() && src.len().is_multiple_of(bz.len()),
        "column_maxima: sizes"
    );
    super::transpose::column_maxima(isa, src, bz)
}

/// Bit `k` of the result: whether `m[k] ≥ t` (`m.len() ≤ 64`).
///
/// # Panics
/// When `m` is longer than 64.
pub fn bits_at_least(isa: Isa, m: &[u16], t: u32) -> u64 {
    assert!(m.len() <= 64, "bits_at_least: at most 64 voxels");
    match (isa.avx2(), <&[u16; 64]>::try_from(m)) {
        #[cfg(target_arch = "x86_64")]
        (Some(tok), Ok(m)) => crate::isa::x86::bits_at_least(tok, m, t),
        _ => super::maxima::bits_at_least(m, t),
    }
}

/// The gradient selection's block bits of one buffer row of `wb + 1`
/// voxels: bit `b` of the result (blocks of 16 rays) is whether a voxel
/// of columns `16b − 1 ..= 16b + 17` reaches `t`.
pub fn row_block_bits(isa: Isa, row: &[u16], t: u32) -> Vec<u64> {
    let nb = wb_blocks(row.len().saturating_sub(1));
    let mut col = vec![0; row.len().div_ceil(64)];
    let mut out = vec![0u64; nb.div_ceil(64)];
    super::maxima::row_block_bits::<1, 2>(isa.avx2(), row, t, nb, &mut col, &mut out);
    out
}

/// The MIP and unlit selections' block maxima of one buffer row of `wb +
/// 1` voxels: element `b` of the result (blocks of 16 rays) is the largest
/// voxel of columns `16b ..= 16b + 16` (columns past the row count as 0).
pub fn block_maxima(isa: Isa, row: &[u16]) -> Vec<u16> {
    let nb = wb_blocks(row.len().saturating_sub(1));
    let mut out = vec![0u16; nb];
    super::maxima::block_maxima(isa.avx2(), row, (0, 1), 0..nb, &mut out);
    out
}

/// The gradient selection's slice window over rows of block bits: row `s
/// < nw` of the result (`words` words a row) is the OR of rows `s − 1 ..=
/// s + 2` of `rows` (`nw + 1` rows of `words`, the window clipped).
///
/// # Panics
/// When `rows` is not `(nw + 1) · words` long or `words` is 0.
pub fn window_or(rows: &[u64], words: usize, nw: usize) -> Vec<u64> {
    assert!(
        words > 0 && rows.len() == (nw + 1) * words,
        "window_or: (nw + 1) rows of words"
    );
    let mut out = vec![0u64; nw * words];
    super::maxima::window_or(rows, words, nw, &mut out);
    out
}

/// MIP's raising blocks of one slice: bit `b` of the result (`⌈nb / 64⌉`
/// words, `nb = floor.len()`) is whether the largest of `rows[..][b]`
/// times `2^g` (32 bits) is above `floor[b]`.
///
/// # Panics
/// When a row is not `nb` long or `g ≥ 32`.
pub fn raising_bits(isa: Isa, rows: [&[u16]; 4], floor: &[u32], g: u32) -> Vec<u64> {
    assert!(
        rows.iter().all(|r| r.len() == floor.len()),
        "raising_bits: rows of nb blocks"
    );
    assert!(g < 32, "raising_bits: g < 32");
    let mut out = vec![0u64; floor.len().div_ceil(64)];
    super::plain::raising_bits(isa.avx2(), rows, floor, g, &mut out);
    out
}

/// Sixteen Eq. 1 nodes, one per ray of two rows of a block: `l[k] ←
/// node(l[k], r[k])` (`rpc::composite_node_narrow`, `1 ≤ a_bits ≤ 15`,
/// channels below `2^(32 − a_bits)`). Returns `(skipped, opaque)`: the rays
/// whose node is an identity the scalar merge skips (`l[k]` opaque, or
/// `r[k]` or `l[k]` all zero), and those whose result is opaque (opacity
/// exactly `2^a_bits`).
///
/// # Panics
/// When `a_bits` is not in `1..=15`.
pub fn merge16(
    isa: Isa,
    l: &mut [[u32; 4]; BLOCK],
    r: &[[u32; 4]; BLOCK],
    a_bits: u32,
    quant: Quant,
) -> (u32, u32) {
    assert!((1..=15).contains(&a_bits), "merge16: 1 ≤ A ≤ 15");
    #[cfg(target_arch = "x86_64")]
    if let Some(tok) = isa.avx2() {
        return crate::isa::x86::merge16(tok, l, r, a_bits, quant);
    }
    let one = 1u32 << a_bits;
    let (mut skipped, mut opaque) = (0, 0);
    for (k, (x, y)) in l.iter_mut().zip(r).enumerate() {
        skipped |= ((x[0] == one || *y == [0; 4] || *x == [0; 4]) as u32) << k;
        *x = crate::rpc::composite_node_narrow(*x, *y, a_bits, quant);
        opaque |= ((x[0] == one) as u32) << k;
    }
    (skipped, opaque)
}
