//! Every x86-64 intrinsic of the model, in one place. SSE2 kernels (part of
//! the x86-64 baseline) are plain safe functions; AVX2 kernels take an
//! [`Avx2`] token. Each has its plain-Rust reference where it is used, and
//! `tests/tests/isa.rs` compares the two on biased inputs.

use super::Avx2;
use std::arch::x86_64::*;

/// Eight voxel words of a volume's storage loaded as eight 16-bit lanes:
/// `u16` as they are, `u8` zero-extended.
pub trait Load8: Copy {
    /// Load the eight words at `p` (unaligned).
    ///
    /// # Safety
    /// `p` is valid for reading eight elements.
    unsafe fn load8(p: *const Self) -> __m128i;
}

impl Load8 for u16 {
    #[inline(always)]
    unsafe fn load8(p: *const u16) -> __m128i {
        // SAFETY: the caller's; SSE2 is part of x86-64.
        unsafe { _mm_loadu_si128(p.cast()) }
    }
}

impl Load8 for u8 {
    #[inline(always)]
    unsafe fn load8(p: *const u8) -> __m128i {
        // SAFETY: the caller's (eight bytes); SSE2 is part of x86-64.
        unsafe { _mm_unpacklo_epi8(_mm_loadl_epi64(p.cast()), _mm_setzero_si128()) }
    }
}

/// Eight 16-bit lanes stored to memory as the element type of a transposed
/// copy: `u16` as they are, `u8` as their low bytes (lanes ≤ 255).
pub trait Lanes8: Copy {
    /// Store the eight lanes of `v` at `p` (unaligned).
    ///
    /// # Safety
    /// `p` is valid for writing eight elements.
    unsafe fn store8(p: *mut Self, v: __m128i);
}

impl Lanes8 for u16 {
    #[inline(always)]
    unsafe fn store8(p: *mut u16, v: __m128i) {
        // SAFETY: the caller's; SSE2 is part of x86-64.
        unsafe { _mm_storeu_si128(p.cast(), v) }
    }
}

impl Lanes8 for u8 {
    #[inline(always)]
    unsafe fn store8(p: *mut u8, v: __m128i) {
        // SAFETY: the caller's; SSE2 is part of x86-64. Lanes of at most
        // 255 pack to their bytes exactly.
        unsafe { _mm_storel_epi64(p.cast(), _mm_packus_epi16(v, v)) }
    }
}

/// The transpose of eight rows of eight 16-bit lanes held in registers:
/// three rounds of interleaves (16-, 32-, 64-bit; SSE2).
#[inline(always)]
pub fn transpose_regs(a: [__m128i; 8]) -> [__m128i; 8] {
    // One round: output `2k` / `2k + 1` interleaves the low / high halves
    // of inputs `pairs[k]`.
    fn round(
        x: [__m128i; 8],
        pairs: [(usize, usize); 4],
        lo: impl Fn(__m128i, __m128i) -> __m128i,
        hi: impl Fn(__m128i, __m128i) -> __m128i,
    ) -> [__m128i; 8] {
        std::array::from_fn(|k| {
            let (i, j) = pairs[k / 2];
            if k % 2 == 0 {
                lo(x[i], x[j])
            } else {
                hi(x[i], x[j])
            }
        })
    }
    // SAFETY: SSE2 is part of x86-64; register operations only.
    unsafe {
        let b = round(
            a,
            [(0, 1), (2, 3), (4, 5), (6, 7)],
            |x, y| _mm_unpacklo_epi16(x, y),
            |x, y| _mm_unpackhi_epi16(x, y),
        );
        let c = round(
            b,
            [(0, 2), (1, 3), (4, 6), (5, 7)],
            |x, y| _mm_unpacklo_epi32(x, y),
            |x, y| _mm_unpackhi_epi32(x, y),
        );
        round(
            c,
            [(0, 4), (1, 5), (2, 6), (3, 7)],
            |x, y| _mm_unpacklo_epi64(x, y),
            |x, y| _mm_unpackhi_epi64(x, y),
        )
    }
}

/// The transpose of an 8×8 tile given as its rows: `out[c][r] = rows[r][c]`
/// (SSE2).
#[inline(always)]
pub fn transpose8(rows: [&[u16; 8]; 8]) -> [[u16; 8]; 8] {
    let mut out = [[0u16; 8]; 8];
    // SAFETY: every pointer is to a whole `[u16; 8]` (16 bytes); the loads
    // and stores are unaligned.
    let a: [__m128i; 8] =
        std::array::from_fn(|k| unsafe { _mm_loadu_si128(rows[k].as_ptr().cast()) });
    for (o, v) in out.iter_mut().zip(transpose_regs(a)) {
        // SAFETY: as above.
        unsafe { _mm_storeu_si128(o.as_mut_ptr().cast(), v) };
    }
    out
}

/// The whole 8×8 tiles of a plane transpose (`dst[y + ny·x] = src[x +
/// nx·y]` for `x < nx − nx mod 8`, `y < ny − ny mod 8`), each tile loaded,
/// maximized into `bz` (`bz[x] = max(bz[x], src[x + nx·y])`) and transposed
/// in registers, tiles of column groups without `need[x / 8]` left alone.
/// The ragged edges are the caller's.
///
/// # Panics
/// When `src` or `dst` is not `nx · ny` long, `bz` not `nx`, or `need` not
/// `⌈nx / 8⌉`.
#[inline]
pub fn transpose_tiles<S: Load8, C: Lanes8>(
    tok: Avx2,
    src: &[S],
    dst: &mut [C],
    bz: Option<&mut [u16]>,
    need: Option<&[bool]>,
    nx: usize,
    ny: usize,
) {
    assert!(src.len() == nx * ny && dst.len() == nx * ny);
    assert!(bz.as_ref().is_none_or(|b| b.len() == nx));
    assert!(need.is_none_or(|n| n.len() == nx.div_ceil(8)));
    // SAFETY: the token proves the CPU has AVX2; the lengths are asserted.
    unsafe { transpose_tiles_avx2(tok, src, dst, bz, need, nx, ny) }
}

#[target_feature(enable = "avx2")]
unsafe fn transpose_tiles_avx2<S: Load8, C: Lanes8>(
    _: Avx2,
    src: &[S],
    dst: &mut [C],
    bz: Option<&mut [u16]>,
    need: Option<&[bool]>,
    nx: usize,
    ny: usize,
) {
    const T: usize = 8;
    let (fx, fy) = (nx - nx % T, ny - ny % T);
    let (sp, dp) = (src.as_ptr(), dst.as_mut_ptr());
    let bp = bz.map(|b| b.as_mut_ptr());
    for y0 in (0..fy).step_by(T) {
        for x0 in (0..fx).step_by(T) {
            if need.is_some_and(|n| !n[x0 / T]) {
                continue;
            }
            // SAFETY: `x0 + 8 ≤ nx` and `y0 + 8 ≤ ny`, so rows `y0 + k` of
            // columns `x0..x0 + 8` lie in `src` (`nx · ny`), rows `x0 + k`
            // of columns `y0..y0 + 8` in `dst`, and `x0..x0 + 8` in `bz`
            // (lengths asserted by the caller); the loads and stores are
            // unaligned.
            unsafe {
                let mut a = [_mm_setzero_si128(); T];
                for (k, r) in a.iter_mut().enumerate() {
                    *r = S::load8(sp.add(x0 + nx * (y0 + k)));
                }
                if let Some(bp) = bp {
                    let m = a.iter().fold(_mm_loadu_si128(bp.add(x0).cast()), |m, &r| {
                        _mm_max_epu16(m, r)
                    });
                    _mm_storeu_si128(bp.add(x0).cast(), m);
                }
                for (k, v) in transpose_regs(a).iter().enumerate() {
                    C::store8(dp.add(y0 + ny * (x0 + k)), *v);
                }
            }
        }
    }
}

/// Bit `k`: whether `m[k] ≥ t`, 16 lanes at a time (`t` clamped to the
/// 16-bit range: no voxel reaches a larger one), the lane masks packed to
/// bytes, one bit per byte.
#[inline(always)]
pub fn bits_at_least(tok: Avx2, m: &[u16; 64], t: u32) -> u64 {
    // SAFETY: the token proves the CPU has AVX2.
    unsafe { bits_at_least_avx2(tok, m, t) }
}

#[target_feature(enable = "avx2")]
#[inline]
unsafe fn bits_at_least_avx2(_: Avx2, m: &[u16; 64], t: u32) -> u64 {
    if t > u16::MAX as u32 {
        return 0;
    }
    let tv = _mm256_set1_epi16(t as u16 as i16);
    // `x ≥ t` ⇔ `max(x, t) = x` (unsigned).
    let ge = |k: usize| {
        // SAFETY: lanes `16k .. 16k + 16` of the 64 (k < 4); unaligned load.
        let x = unsafe { _mm256_loadu_si256(m.as_ptr().add(16 * k).cast()) };
        _mm256_cmpeq_epi16(_mm256_max_epu16(x, tv), x)
    };
    let (a, b, c, d) = (ge(0), ge(1), ge(2), ge(3));
    // Packing works within 128-bit halves: the bytes come out as lanes
    // 0–7 of a, 0–7 of b, 8–15 of a, 8–15 of b; a 64-bit permute restores
    // the order.
    let ab = _mm256_permute4x64_epi64(_mm256_packs_epi16(a, b), 0b11_01_10_00);
    let cd = _mm256_permute4x64_epi64(_mm256_packs_epi16(c, d), 0b11_01_10_00);
    let lo = _mm256_movemask_epi8(ab) as u32 as u64;
    let hi = _mm256_movemask_epi8(cd) as u32 as u64;
    lo | hi << 32
}

/// MIP's raising blocks, sixteen at a time: bit `k` of the result is
/// whether `max(r[0][k], r[1][k], r[2][k], r[3][k]) · 2^g`, in 32 bits, is
/// above `floor[k]` (unsigned; `g < 32`, the shift wrapping as `u32 << g`
/// does). The four rows' maximum is one 16-lane max; its two halves widen
/// to 32 bits, shift, and compare with the floors after both sides are
/// offset by `2^31` (AVX2 compares signed), each half's eight sign bits
/// gathered by one `movmskps`.
#[inline(always)]
pub fn raising_bits16(tok: Avx2, r: [&[u16; 16]; 4], floor: &[u32; 16], g: u32) -> u32 {
    debug_assert!(g < 32, "raising_bits16: g = {g}");
    // SAFETY: the token proves the CPU has AVX2.
    unsafe { raising_bits16_avx2(tok, r, floor, g) }
}

#[target_feature(enable = "avx2")]
#[inline]
unsafe fn raising_bits16_avx2(_: Avx2, r: [&[u16; 16]; 4], floor: &[u32; 16], g: u32) -> u32 {
    // SAFETY: 16 u16 are 256 bits; unaligned load.
    let ld = |p: &[u16; 16]| unsafe { _mm256_loadu_si256(p.as_ptr().cast()) };
    // SAFETY: 16 u32 are two loads of 256 bits; unaligned.
    let (f0, f1) = unsafe {
        let p = floor.as_ptr();
        (
            _mm256_loadu_si256(p.cast()),
            _mm256_loadu_si256(p.add(8).cast()),
        )
    };
    let m = _mm256_max_epu16(
        _mm256_max_epu16(ld(r[0]), ld(r[1])),
        _mm256_max_epu16(ld(r[2]), ld(r[3])),
    );
    let (lo, hi) = (
        _mm256_cvtepu16_epi32(_mm256_castsi256_si128(m)),
        _mm256_cvtepu16_epi32(_mm256_extracti128_si256::<1>(m)),
    );
    let (n, bias) = (_mm_cvtsi32_si128(g as i32), _mm256_set1_epi32(i32::MIN));
    let above = |v, f| {
        let v = _mm256_xor_si256(_mm256_sll_epi32(v, n), bias);
        _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpgt_epi32(
            v,
            _mm256_xor_si256(f, bias),
        )))
    };
    (above(lo, f0) as u32) | (above(hi, f1) as u32) << 8
}

/// The largest voxel of each of eight blocks' windows: `out[k] = max w[16k
/// ..= 16k + 16]` (the columns the samples of block `k` read, seventeen of
/// `w`'s 129). Each block's sixteen lanes are the larger of two loads one
/// column apart, and the eight registers reduce together, halving their
/// lanes at each of four interleave-and-max steps (16-, 32-, 64- and
/// 128-bit), instead of one horizontal reduction per block.
#[inline(always)]
pub fn block_maxima8(tok: Avx2, w: &[u16; 129]) -> [u16; 8] {
    // SAFETY: the token proves the CPU has AVX2.
    unsafe { block_maxima8_avx2(tok, w) }
}

#[target_feature(enable = "avx2")]
#[inline]
unsafe fn block_maxima8_avx2(_: Avx2, w: &[u16; 129]) -> [u16; 8] {
    let v = |k: usize| {
        // SAFETY: columns `16k ..= 16k + 16` (k < 8) of the 129; unaligned
        // loads.
        let (a, b) = unsafe {
            let p = w.as_ptr().add(16 * k);
            (
                _mm256_loadu_si256(p.cast()),
                _mm256_loadu_si256(p.add(1).cast()),
            )
        };
        _mm256_max_epu16(a, b)
    };
    // Within each 128-bit half: after the 16-bit step, 32-bit unit `i` of
    // `l1(a, b)` holds (a, b) over lanes {i, i + 4}; after the 32-bit step,
    // 64-bit unit `j` holds the four blocks over lanes {j, j + 2, j + 4, j +
    // 6}; after the 64-bit step each half holds the eight blocks in order,
    // reduced over its eight lanes; the last step joins the halves.
    let l1 = |a, b| _mm256_max_epu16(_mm256_unpacklo_epi16(a, b), _mm256_unpackhi_epi16(a, b));
    let l2 = |a, b| _mm256_max_epu16(_mm256_unpacklo_epi32(a, b), _mm256_unpackhi_epi32(a, b));
    let (a01, a23, a45, a67) = (
        l1(v(0), v(1)),
        l1(v(2), v(3)),
        l1(v(4), v(5)),
        l1(v(6), v(7)),
    );
    let (b03, b47) = (l2(a01, a23), l2(a45, a67));
    let c = _mm256_max_epu16(
        _mm256_unpacklo_epi64(b03, b47),
        _mm256_unpackhi_epi64(b03, b47),
    );
    let m = _mm_max_epu16(_mm256_castsi256_si128(c), _mm256_extracti128_si256::<1>(c));
    let mut out = [0u16; 8];
    // SAFETY: eight u16 are 128 bits; unaligned store.
    unsafe { _mm_storeu_si128(out.as_mut_ptr().cast(), m) };
    out
}

/// SHADE steps 2–4 (`Shade::normalize_64`) for four gradients in 64-bit
/// lanes: `q = |g|²`, the RSQ index `m` and half shift `k/2` of `q`, and
/// `min(round(|g·v| · RSQ[m] / 2^(base + k/2)), one)` for `v = l, h`
/// (`(0, 0)` where `q = 0`: then `g = 0`, so the dot products are 0). The caller guarantees `|g| < 2^31` per
/// component, `q < 2^52`, `|l|, |h| < 2^31`, `RSQ` entries below `2^32`
/// and `|g·v| · RSQ[m]` (plus its rounding half) below `2^63`
/// (`Shade::lanes_fit`), so every lane operation is exact: 32 × 32 → 64-bit
/// products, the bit length of `q` from the exponent of the double `q`
/// (exact below `2^52`), per-lane variable shifts, and the table read by a
/// gather. `tests/tests/isa.rs` compares it with the scalar steps.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn normalize4(
    tok: Avx2,
    g: &[[i64; 4]; 3],
    l: [i64; 3],
    h: [i64; 3],
    rsq: &[u64],
    r: u32,
    base: u32,
    one: u64,
) -> ([u32; 4], [u32; 4]) {
    assert!(
        r < 32 && rsq.len() > 1usize << r,
        "an RSQ table of 2^r + 1 entries"
    );
    // SAFETY: the token proves the CPU has AVX2; the gather reads `rsq` at
    // indices clamped to `2^r`, within the table (asserted above).
    unsafe { normalize4_avx2(tok, g, l, h, rsq, r, base, one) }
}

#[allow(clippy::too_many_arguments)]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn normalize4_avx2(
    _: Avx2,
    g: &[[i64; 4]; 3],
    l: [i64; 3],
    h: [i64; 3],
    rsq: &[u64],
    r: u32,
    base: u32,
    one: u64,
) -> ([u32; 4], [u32; 4]) {
    let ld = |x: &[i64; 4]| {
        // SAFETY: four i64, read unaligned.
        unsafe { _mm256_loadu_si256(x.as_ptr().cast()) }
    };
    // SAFETY: the caller's (the table's length was asserted).
    let (dl, dh) =
        unsafe { normalize_lanes(ld(&g[0]), ld(&g[1]), ld(&g[2]), l, h, rsq, r, base, one) };
    let out = |n: __m256i| {
        let mut out = [0i64; 4];
        // SAFETY: four i64, stored unaligned.
        unsafe { _mm256_storeu_si256(out.as_mut_ptr().cast(), n) };
        out.map(|x| x as u32)
    };
    (out(dl), out(dh))
}

/// [`normalize4`] on gradients held in registers: the low 32 bits of each
/// 64-bit lane of `g0, g1, g2` as a signed component (the high halves are
/// not read); `|n·L|` and `|n·H|` in 64-bit lanes.
///
/// # Safety
/// `rsq.len() > 2^r`, `r < 32` (the gather reads `rsq` at indices clamped
/// to `2^r`).
#[allow(clippy::too_many_arguments)]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn normalize_lanes(
    g0: __m256i,
    g1: __m256i,
    g2: __m256i,
    l: [i64; 3],
    h: [i64; 3],
    rsq: &[u64],
    r: u32,
    base: u32,
    one: u64,
) -> (__m256i, __m256i) {
    let q = _mm256_add_epi64(
        _mm256_add_epi64(_mm256_mul_epi32(g0, g0), _mm256_mul_epi32(g1, g1)),
        _mm256_mul_epi32(g2, g2),
    );
    // The bit length of q: the biased exponent of the double q, exact for
    // q < 2^52 (2^52 + q as a double, less 2^52), minus 1022.
    let magic = _mm256_set1_epi64x(0x4330_0000_0000_0000);
    let dq = _mm256_sub_pd(
        _mm256_castsi256_pd(_mm256_or_si256(q, magic)),
        _mm256_castsi256_pd(magic),
    );
    let bits = _mm256_sub_epi64(
        _mm256_srli_epi64(_mm256_castpd_si256(dq), 52),
        _mm256_set1_epi64x(1022),
    );
    // k: the smallest even k ≥ bits − r, at least 0.
    let t = _mm256_sub_epi64(bits, _mm256_set1_epi64x(r as i64));
    let t = _mm256_and_si256(t, _mm256_cmpgt_epi64(t, _mm256_setzero_si256()));
    let k = _mm256_and_si256(
        _mm256_add_epi64(t, _mm256_set1_epi64x(1)),
        _mm256_set1_epi64x(!1),
    );
    let one_l = _mm256_set1_epi64x(1);
    // m = round(q / 2^k): (q + (2^k >> 1)) >> k.
    let half_k = _mm256_srli_epi64(_mm256_sllv_epi64(one_l, k), 1);
    let m = _mm256_srlv_epi64(_mm256_add_epi64(q, half_k), k);
    // m ≤ 2^r for every q within the caller's bounds; clamped, so that no
    // input reads outside the table.
    let top = _mm256_set1_epi64x(1i64 << r);
    let out = _mm256_or_si256(
        _mm256_cmpgt_epi64(m, top),
        _mm256_cmpgt_epi64(_mm256_setzero_si256(), m),
    );
    let m = _mm256_blendv_epi8(m, top, out);
    // SAFETY: 0 ≤ m ≤ 2^r < rsq.len() (the caller's).
    let rv = unsafe { _mm256_i64gather_epi64::<8>(rsq.as_ptr().cast(), m) };
    let sh = _mm256_add_epi64(_mm256_srli_epi64(k, 1), _mm256_set1_epi64x(base as i64));
    let half_sh = _mm256_srli_epi64(_mm256_sllv_epi64(one_l, sh), 1);
    let onev = _mm256_set1_epi64x(one as i64);
    let norm = |v: [i64; 3]| {
        let dot = _mm256_add_epi64(
            _mm256_add_epi64(
                _mm256_mul_epi32(g0, _mm256_set1_epi64x(v[0])),
                _mm256_mul_epi32(g1, _mm256_set1_epi64x(v[1])),
            ),
            _mm256_mul_epi32(g2, _mm256_set1_epi64x(v[2])),
        );
        let neg = _mm256_cmpgt_epi64(_mm256_setzero_si256(), dot);
        let a = _mm256_sub_epi64(_mm256_xor_si256(dot, neg), neg);
        // |dot| · RSQ[m] from two 32 × 32 → 64-bit products.
        let lo = _mm256_mul_epu32(a, rv);
        let hi = _mm256_mul_epu32(_mm256_srli_epi64(a, 32), rv);
        let x = _mm256_add_epi64(lo, _mm256_slli_epi64(hi, 32));
        let n = _mm256_srlv_epi64(_mm256_add_epi64(x, half_sh), sh);
        _mm256_blendv_epi8(n, onev, _mm256_cmpgt_epi64(n, onev))
    };
    (norm(l), norm(h))
}

/// What [`shade16`] reads besides its samples: one view's SHADE constants
/// (`ShadeView`'s `t`, `l`, `h`, `k`, `spc`), the RSQ table and the widths.
#[derive(Clone, Copy)]
pub struct Shade16Params<'a> {
    /// The transform, each coefficient below `2^31` in magnitude.
    pub t: [[i64; 3]; 3],
    /// `L`, below `2^31` in magnitude.
    pub l: [i64; 3],
    /// `H`, below `2^31` in magnitude.
    pub h: [i64; 3],
    /// `ka, kd, ks`.
    pub k: [u32; 3],
    /// The specular table, more than `2^alpha_bits` entries.
    pub spc: &'a [u32],
    /// The RSQ table, more than `2^rsqrt_bits` entries.
    pub rsq: &'a [u64],
    /// ABC's width (the differences are sign-extended from it), 1..=32.
    pub in_bits: u32,
    /// Step 1's rounding shift `in_frac + coef_frac − grad_frac`, 0..=32.
    pub grad_shift: u32,
    /// R.
    pub rsqrt_bits: u32,
    /// Step 4's shift before the half shift, `F_L + P − A`.
    pub base: u32,
    /// A, 1..=31.
    pub alpha_bits: u32,
    /// The shift from leaves to tree nodes, below 32.
    pub widen: u32,
}

/// SHADE (steps 1–6) of sixteen classified samples from their ABC
/// differences, in AVX2 lanes: `Shade::gradient`, `Shade::normalize4` and
/// `Shade::colour_out` of each sample `k` of `d[.][k]` and `leaves[k]`,
/// shifted left by `widen` into `dst[k]` where bit `k` of `live` is set,
/// `[0; 4]` elsewhere; whether any live sample's colour is not `[0; 4]`.
/// Four samples with no live one among them are not evaluated.
///
/// The same integers as the scalar steps under [`normalize4`]'s bounds
/// (`Shade::lanes_fit`, `|t| < 2^(F_T + 1)`) and a step-1 shift of at most
/// 32: step 1's products are 32 × 32 → 64-bit, its round half up is
/// `(x + 2^(s−1)) >> s`, whose low 32 bits (all that steps 2–4 read, the
/// gradient being below `2^31`) a logical shift gives as well; steps 5–6
/// are 32 × 32 → 64-bit products of `u32` operands (the low 32 bits of
/// each lane, as the scalar `as u32` truncations), sums taken modulo
/// `2^32` where the scalar adds `u32`, and the specular table read by a
/// 32-bit gather. `tests/tests/isa.rs` compares it with the scalar steps.
pub fn shade16(
    tok: Avx2,
    c: &Shade16,
    d: &[[i32; 16]; 3],
    leaves: &[[u32; 4]; 16],
    live: u32,
    dst: &mut [[u32; 4]; 16],
) -> bool {
    // SAFETY: the token proves the CPU has AVX2; the gathers read `rsq` at
    // indices clamped to `2^r` and `spc` at `|n·H|` clamped to `2^A`, within
    // the tables (checked by `Shade16::new`).
    unsafe { shade16_avx2(tok, &c.0, d, leaves, live, dst) }
}

/// [`Shade16Params`] checked once (a view's frame calls [`shade16`] for
/// every block of rays): the tables hold every index the gathers can
/// form, and every width and coefficient fits the lanes.
#[derive(Clone, Copy)]
pub struct Shade16<'a>(Shade16Params<'a>);

impl<'a> Shade16<'a> {
    /// `None` unless `rsqrt_bits < 32` with more than `2^rsqrt_bits` RSQ
    /// entries, `alpha_bits` in `1..32` with more than `2^alpha_bits`
    /// specular entries, `in_bits` in `1..=32`, `grad_shift ≤ 32`,
    /// `widen < 32`, and `T`, `L`, `H` below `2^31` in magnitude.
    pub fn new(c: Shade16Params<'a>) -> Option<Shade16<'a>> {
        let ok = c.rsqrt_bits < 32
            && c.rsq.len() > 1usize << c.rsqrt_bits
            && (1..32).contains(&c.alpha_bits)
            && c.spc.len() > 1usize << c.alpha_bits
            && (1..=32).contains(&c.in_bits)
            && c.grad_shift <= 32
            && c.widen < 32
            && c.t
                .iter()
                .flatten()
                .chain(&c.l)
                .chain(&c.h)
                .all(|&x| x.unsigned_abs() < 1 << 31);
        ok.then_some(Shade16(c))
    }
}

#[target_feature(enable = "avx2")]
#[inline]
unsafe fn shade16_avx2(
    _: Avx2,
    c: &Shade16Params,
    d: &[[i32; 16]; 3],
    leaves: &[[u32; 4]; 16],
    live: u32,
    dst: &mut [[u32; 4]; 16],
) -> bool {
    let a = c.alpha_bits;
    let one = 1u64 << a;
    let ext = 32 - c.in_bits as i32;
    let (ext_c, gs_c, a_c, w_c) = (
        _mm_cvtsi32_si128(ext),
        _mm_cvtsi64_si128(c.grad_shift as i64),
        _mm_cvtsi64_si128(a as i64),
        _mm_cvtsi32_si128(c.widen as i32),
    );
    let g_half = _mm256_set1_epi64x(if c.grad_shift == 0 {
        0
    } else {
        1i64 << (c.grad_shift - 1)
    });
    let a_half = _mm256_set1_epi64x(1i64 << (a - 1));
    let low32 = _mm256_set1_epi64x(u32::MAX as i64);
    let t = c.t.map(|r| r.map(|x| _mm256_set1_epi64x(x)));
    let kv = c.k.map(|x| _mm256_set1_epi64x(x as i64));
    let round = |x: __m256i| _mm256_srl_epi64(_mm256_add_epi64(x, a_half), a_c);
    let mut any = _mm_setzero_si128();
    let dead = |j: usize| (live >> (4 * j)) & 0xf == 0;
    // Steps 1–4 of every four with a live sample first, then steps 5–6:
    // the fours' chains (each through two table reads) are independent.
    let mut dn = [(_mm256_setzero_si256(), _mm256_setzero_si256()); 4];
    for (j, dn) in dn.iter_mut().enumerate() {
        if dead(j) {
            continue;
        }
        // Step 1: the ABC differences sign-extended from `in_bits`, in
        // 64-bit lanes, and the gradient `round(T·D / 2^s)`.
        let dv: [__m256i; 3] = std::array::from_fn(|i| {
            // SAFETY: four i32 of `d[i]` from lane 4j on (j < 4).
            let x = unsafe { _mm_loadu_si128(d[i].as_ptr().add(4 * j).cast()) };
            _mm256_cvtepi32_epi64(_mm_sra_epi32(_mm_sll_epi32(x, ext_c), ext_c))
        });
        let g: [__m256i; 3] = std::array::from_fn(|r| {
            let x = _mm256_add_epi64(
                _mm256_add_epi64(
                    _mm256_mul_epi32(t[r][0], dv[0]),
                    _mm256_mul_epi32(t[r][1], dv[1]),
                ),
                _mm256_mul_epi32(t[r][2], dv[2]),
            );
            _mm256_srl_epi64(_mm256_add_epi64(x, g_half), gs_c)
        });
        // Steps 2–4.
        // SAFETY: the table lengths were checked by `Shade16::new`.
        *dn = unsafe {
            normalize_lanes(g[0], g[1], g[2], c.l, c.h, c.rsq, c.rsqrt_bits, c.base, one)
        };
    }
    for (j, &(diff, nh)) in dn.iter().enumerate() {
        if dead(j) {
            // No live sample among these four: `[0; 4]` each.
            dst[4 * j..4 * j + 4].fill([0; 4]);
            continue;
        }
        // Steps 5–6 (`Shade::colour`): the leaves' channels in 64-bit lanes.
        // SAFETY: four rows of four u32 (j < 4).
        let rows: [__m128i; 4] =
            std::array::from_fn(|i| unsafe { _mm_loadu_si128(leaves[4 * j + i].as_ptr().cast()) });
        let ch = transpose4x32(rows).map(|x| _mm256_cvtepu32_epi64(x));
        // SAFETY: |n·H| ≤ 2^A < spc.len() (checked by `Shade16::new`).
        let spec = _mm256_cvtepu32_epi64(unsafe {
            _mm256_i64gather_epi32::<4>(c.spc.as_ptr().cast(), nh)
        });
        let i = _mm256_add_epi64(kv[0], round(_mm256_mul_epu32(kv[1], diff)));
        let s = round(_mm256_mul_epu32(kv[2], spec));
        let alpha = ch[0];
        let hl = round(_mm256_mul_epu32(alpha, s));
        let col = |x: __m256i| {
            let v = _mm256_and_si256(_mm256_add_epi64(round(_mm256_mul_epu32(x, i)), hl), low32);
            _mm256_blendv_epi8(v, alpha, _mm256_cmpgt_epi64(v, alpha))
        };
        let out = [alpha, col(ch[1]), col(ch[2]), col(ch[3])].map(|v| {
            // The low halves of the four lanes.
            let p = _mm256_permutevar8x32_epi32(v, _mm256_setr_epi32(0, 2, 4, 6, 0, 2, 4, 6));
            _mm256_castsi256_si128(p)
        });
        let px = transpose4x32(out);
        for (i, &v) in px.iter().enumerate() {
            let k = 4 * j + i;
            let m = _mm_set1_epi32(-(((live >> k) & 1) as i32));
            let v = _mm_and_si128(v, m);
            any = _mm_or_si128(any, v);
            // SAFETY: four u32 of `dst[k]` (k < 16).
            unsafe { _mm_storeu_si128(dst[k].as_mut_ptr().cast(), _mm_sll_epi32(v, w_c)) };
        }
    }
    _mm_testz_si128(any, any) == 0
}

/// The transpose of four rows of four 32-bit lanes (SSE2).
#[inline(always)]
fn transpose4x32(r: [__m128i; 4]) -> [__m128i; 4] {
    // SAFETY: SSE2 is part of x86-64; register operations only.
    unsafe {
        let (t0, t1) = (
            _mm_unpacklo_epi32(r[0], r[1]),
            _mm_unpacklo_epi32(r[2], r[3]),
        );
        let (t2, t3) = (
            _mm_unpackhi_epi32(r[0], r[1]),
            _mm_unpackhi_epi32(r[2], r[3]),
        );
        [
            _mm_unpacklo_epi64(t0, t1),
            _mm_unpackhi_epi64(t0, t1),
            _mm_unpacklo_epi64(t2, t3),
            _mm_unpackhi_epi64(t2, t3),
        ]
    }
}

/// ABC's 10-neighbourhood (`Abc::eval10`) of sixteen adjacent samples of
/// the middle plane, `c0 .. c0 + 16` of planes of rows of `wb` samples
/// (`p0` below, `p1` current, `p2` above), in 32-bit lanes: `[du, dv, dr]`
/// of sample `c0 + k` at `[.][k]`. Every read lies in its plane: `c0 > wb`
/// and `c0 + wb + 17 ≤` every plane's length (asserted). `mask` is
/// `2^S − 1` for `S`-bit samples and `w_bits` is ABC's `W`; the answers are
/// `Abc::eval10`'s when `S + W ≤ 31` (`Abc::lanes_fit`), so that each lerp
/// `a·(2^W − w) + b·w` of masked samples fits a lane exactly.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn abc10_dense16(
    tok: Avx2,
    [p0, p1, p2]: [&[u32]; 3],
    c0: usize,
    wb: usize,
    mask: u32,
    w_bits: u32,
    [wu, wv]: [u32; 2],
    quant: crate::fx::Quant,
) -> [[i32; 16]; 3] {
    let len = p0.len().min(p1.len()).min(p2.len());
    assert!(c0 > wb && c0 + wb + 17 <= len, "sixteen inner samples");
    assert!((1..=16).contains(&w_bits), "ABC weights of 1..=16 bits");
    // SAFETY: the token proves the CPU has AVX2; every read below lies in
    // `c0 − wb ..= c0 + wb + 16` of each plane (asserted).
    unsafe { abc10_dense16_avx2(tok, [p0, p1, p2], c0, wb, mask, w_bits, [wu, wv], quant) }
}

#[allow(clippy::too_many_arguments)]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn abc10_dense16_avx2(
    _: Avx2,
    [p0, p1, p2]: [&[u32]; 3],
    c0: usize,
    wb: usize,
    mask: u32,
    w_bits: u32,
    [wu, wv]: [u32; 2],
    quant: crate::fx::Quant,
) -> [[i32; 16]; 3] {
    use crate::fx::Quant;
    let m = _mm256_set1_epi32(mask as i32);
    // SAFETY: the caller's bounds.
    let ld = |p: &[u32], o: usize| unsafe {
        _mm256_and_si256(_mm256_loadu_si256(p.as_ptr().add(o).cast()), m)
    };
    let wmask = (1u32 << w_bits) - 1;
    let k = _mm_cvtsi32_si128(w_bits as i32);
    let low = _mm256_set1_epi32(wmask as i32);
    let half = _mm256_set1_epi32(1 << (w_bits - 1));
    let one = _mm256_set1_epi32(1);
    let resample = |a: __m256i, b: __m256i, w: u32| {
        let w = w & wmask;
        let acc = _mm256_add_epi32(
            _mm256_mullo_epi32(a, _mm256_set1_epi32(((1u32 << w_bits) - w) as i32)),
            _mm256_mullo_epi32(b, _mm256_set1_epi32(w as i32)),
        );
        let t = _mm256_srl_epi32(acc, k);
        let r = _mm256_and_si256(acc, low);
        let up = match quant {
            // Non-negative: towards zero is towards −∞.
            Quant::Trunc | Quant::TowardZero => _mm256_setzero_si256(),
            Quant::HalfUp => _mm256_cmpgt_epi32(r, _mm256_sub_epi32(half, one)),
            Quant::HalfEven => _mm256_or_si256(
                _mm256_cmpgt_epi32(r, half),
                _mm256_and_si256(
                    _mm256_cmpeq_epi32(r, half),
                    _mm256_cmpeq_epi32(_mm256_and_si256(t, one), one),
                ),
            ),
        };
        _mm256_sub_epi32(t, up)
    };
    let mut out = [[0i32; 16]; 3];
    for h in 0..2 {
        let c = c0 + 8 * h;
        let du = _mm256_sub_epi32(
            resample(ld(p1, c + 1), ld(p1, c - wb + 1), wu),
            resample(ld(p1, c - 1), ld(p1, c + wb - 1), wu),
        );
        let dv = _mm256_sub_epi32(
            resample(ld(p2, c), ld(p2, c - wb), wv),
            resample(ld(p0, c), ld(p0, c + wb), wv),
        );
        let dr = _mm256_sub_epi32(ld(p1, c + wb), ld(p1, c - wb));
        for (o, x) in out.iter_mut().zip([du, dv, dr]) {
            // SAFETY: eight i32 within the row of sixteen, stored unaligned.
            unsafe { _mm256_storeu_si256(o.as_mut_ptr().add(8 * h).cast(), x) };
        }
    }
    out
}

/// Sixteen Eq. 1 nodes (`rpc::composite_node_narrow`), one per ray of a
/// block's two rows, in 32-bit lanes (two rays of four channels a
/// register), every rounding mode: `l[k] ← node(l[k], r[k])` for
/// `1 ≤ a_bits ≤ 15` (asserted) and channels below `2^(32 − a_bits)` (a
/// tree's are at most `2^a_bits`). Returns `(skipped, opaque)`: bit `k` of
/// `skipped` marks a ray whose node is one of the identities the scalar
/// merge does not evaluate (`l[k]`'s opacity exactly `2^a_bits`, or `r[k]`
/// or `l[k]` all zero: the node gives that identity's answer, so every ray
/// is computed and no branch depends on the data), bit `k` of `opaque` a
/// ray whose result has opacity exactly `2^a_bits`.
#[inline(always)]
pub fn merge16(
    tok: Avx2,
    l: &mut [[u32; 4]; 16],
    r: &[[u32; 4]; 16],
    a_bits: u32,
    quant: crate::fx::Quant,
) -> (u32, u32) {
    assert!((1..=15).contains(&a_bits), "narrow nodes: 1 ≤ A ≤ 15");
    debug_assert!(
        r.iter().flatten().all(|&c| c < 1 << (32 - a_bits)),
        "merge16: channels below 2^(32 - A)"
    );
    use crate::fx::Quant;
    // SAFETY: the token proves the CPU has AVX2 and BMI2; both rows are
    // sixteen rays of four u32. One build per rounding mode, so that the
    // loop over the eight registers has no branch and unrolls.
    unsafe {
        match quant {
            Quant::Trunc | Quant::TowardZero => merge16_avx2::<0>(tok, l, r, a_bits),
            Quant::HalfUp => merge16_avx2::<1>(tok, l, r, a_bits),
            Quant::HalfEven => merge16_avx2::<2>(tok, l, r, a_bits),
        }
    }
}

/// `Q`: 0 towards −∞ (the products are non-negative: also towards zero), 1
/// half up, 2 half to even.
#[target_feature(enable = "avx2,bmi2")]
#[inline]
unsafe fn merge16_avx2<const Q: u8>(
    _: Avx2,
    l: &mut [[u32; 4]; 16],
    r: &[[u32; 4]; 16],
    a_bits: u32,
) -> (u32, u32) {
    let one = _mm256_set1_epi32(1 << a_bits);
    let zero = _mm256_setzero_si256();
    let k = _mm_cvtsi32_si128(a_bits as i32);
    let half = _mm256_set1_epi32(1 << (a_bits - 1));
    let low = _mm256_set1_epi32((1 << a_bits) - 1);
    let bit = _mm256_set1_epi32(1);
    // Each register's four masks (a lane per channel), eight bits a
    // register, sixteen rays of four bits in all.
    let [mut xo, mut yz, mut xz, mut vo] = [0u64; 4];
    for i in 0..8 {
        // SAFETY: rays 2i and 2i + 1 of sixteen (eight u32 of each row),
        // read and written unaligned.
        let (pl, pr) = unsafe { (l.as_mut_ptr().add(2 * i), r.as_ptr().add(2 * i)) };
        // SAFETY: as above.
        let (x, y) = unsafe { (_mm256_loadu_si256(pl.cast()), _mm256_loadu_si256(pr.cast())) };
        // Each ray's opacity in its four lanes.
        let xa = _mm256_shuffle_epi32::<0>(x);
        let p = _mm256_mullo_epi32(_mm256_sub_epi32(one, xa), y);
        let q = match Q {
            0 => _mm256_srl_epi32(p, k),
            1 => _mm256_srl_epi32(_mm256_add_epi32(p, half), k),
            _ => {
                let t = _mm256_srl_epi32(p, k);
                let rem = _mm256_and_si256(p, low);
                let odd = _mm256_cmpeq_epi32(_mm256_and_si256(t, bit), bit);
                let up = _mm256_or_si256(
                    _mm256_cmpgt_epi32(rem, half),
                    _mm256_and_si256(_mm256_cmpeq_epi32(rem, half), odd),
                );
                _mm256_sub_epi32(t, up)
            }
        };
        let v = _mm256_add_epi32(x, q);
        // SAFETY: as above.
        unsafe { _mm256_storeu_si256(pl.cast(), v) };
        let m = |c: __m256i| _mm256_movemask_ps(_mm256_castsi256_ps(c)) as u64;
        let s = 8 * i;
        xo |= m(_mm256_cmpeq_epi32(xa, one)) << s;
        yz |= m(_mm256_cmpeq_epi32(y, zero)) << s;
        xz |= m(_mm256_cmpeq_epi32(x, zero)) << s;
        vo |= m(_mm256_cmpeq_epi32(v, one)) << s;
    }
    // Bit 4k: ray k's first lane; `all` keeps it when its four lanes are set.
    const FIRST: u64 = 0x1111_1111_1111_1111;
    let all = |m: u64| m & (m >> 1) & (m >> 2) & (m >> 3) & FIRST;
    let skipped = (xo & FIRST) | all(yz) | all(xz);
    (
        _pext_u64(skipped, FIRST) as u32,
        _pext_u64(vo & FIRST, FIRST) as u32,
    )
}
