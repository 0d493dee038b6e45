//! Every optimized kernel against its plain-Rust reference at every
//! instruction-set level this CPU runs (dav1d's checkasm): biased inputs
//! (all zero, all ones, ±1 around the threshold, single hot voxels, random
//! full-range and 8-bit data) at ragged sizes. A mismatch names the kernel,
//! the level, the sizes and the first differing element in hex.

use cube3_rtl::frame::kernels;
use cube3_rtl::isa::Isa;
use cube3_rtl::trilin::{Params, Trilin};
use cube3_vectors::rng::SplitMix64;

/// Fill modes, checkasm's `init_tmp` spirit: each biased toward an extreme.
fn fill(r: &mut SplitMix64, mode: usize, n: usize, t: u16) -> Vec<u16> {
    (0..n)
        .map(|k| match mode % 7 {
            0 => 0,
            1 => u16::MAX,
            2 => r.bits(16) as u16,
            3 => r.bits(8) as u16,
            4 => t.wrapping_add(r.pick(&[0, 1, u16::MAX as u64]) as u16),
            5 => {
                if k % 37 == 5 {
                    u16::MAX
                } else {
                    0
                }
            }
            _ => r.pick(&[0, 1, 254, 255, 256, 32767, 32768, 65534, 65535]) as u16,
        })
        .collect()
}

fn first_diff<T: PartialEq + std::fmt::LowerHex>(a: &[T], b: &[T]) -> String {
    match a.iter().zip(b).position(|(x, y)| x != y) {
        Some(k) => format!("element {k}: reference {:#x}, got {:#x}", a[k], b[k]),
        None => format!("lengths {} and {}", a.len(), b.len()),
    }
}

#[test]
fn isa_levels_include_the_reference() {
    let a = Isa::available();
    assert_eq!(a.first(), Some(&Isa::Scalar));
    assert!(a.contains(&Isa::detect()), "{a:?}");
    assert!(Isa::parse("SCALAR").is_ok() && Isa::parse("mmx").is_err());
}

#[test]
fn isa_transpose_plane_matches_reference() {
    let mut r = SplitMix64::new(11);
    for case in 0..300 {
        let (nx, ny) = (1 + r.bits(6) as usize, 1 + r.bits(5) as usize);
        let src = fill(&mut r, case, nx * ny, 0);
        let mut want = vec![0u16; nx * ny];
        let mut want_bz = fill(&mut r, case + 3, nx, 0);
        let bz0 = want_bz.clone();
        kernels::transpose_plane(Isa::Scalar, &src, &mut want, Some(&mut want_bz), nx, ny);
        for y in 0..ny {
            for x in 0..nx {
                assert_eq!(want[y + ny * x], src[x + nx * y], "reference {nx}x{ny}");
            }
        }
        for isa in Isa::available() {
            let (mut got, mut bz) = (vec![0u16; nx * ny], bz0.clone());
            kernels::transpose_plane(isa, &src, &mut got, Some(&mut bz), nx, ny);
            assert!(
                got == want,
                "transpose_plane {isa} {nx}x{ny}: {}",
                first_diff(&want, &got)
            );
            assert!(
                bz == want_bz,
                "transpose_plane maxima {isa} {nx}x{ny}: {}",
                first_diff(&want_bz, &bz)
            );
            let src8: Vec<u16> = src.iter().map(|v| v & 0xff).collect();
            let mut w8 = vec![0u16; nx * ny];
            kernels::transpose_plane(Isa::Scalar, &src8, &mut w8, None, nx, ny);
            let mut g8 = vec![0u8; nx * ny];
            kernels::transpose_plane8(isa, &src8, &mut g8, None, nx, ny);
            let g8: Vec<u16> = g8.into_iter().map(u16::from).collect();
            assert!(
                g8 == w8,
                "transpose_plane8 {isa} {nx}x{ny}: {}",
                first_diff(&w8, &g8)
            );
        }
    }
}

#[test]
fn isa_column_maxima_matches_reference() {
    let mut r = SplitMix64::new(12);
    for case in 0..300 {
        let (nx, ny) = (1 + r.bits(7) as usize, 1 + r.bits(4) as usize);
        let src = fill(&mut r, case, nx * ny, 0);
        let want: Vec<u16> = (0..nx)
            .map(|x| (0..ny).map(|y| src[x + nx * y]).max().unwrap())
            .collect();
        for isa in Isa::available() {
            let mut got = vec![7u16; nx];
            kernels::column_maxima(isa, &src, &mut got);
            assert!(
                got == want,
                "column_maxima {isa} {nx}x{ny}: {}",
                first_diff(&want, &got)
            );
        }
    }
}

#[test]
fn isa_bits_and_block_bits_match_reference() {
    let mut r = SplitMix64::new(13);
    for case in 0..2000 {
        let n = if case % 2 == 0 {
            64
        } else {
            r.bits(6) as usize + 1
        };
        let t = match case % 5 {
            0 => 0,
            1 => r.bits(16) as u32,
            2 => 65535,
            3 => 65536,
            _ => r.bits(8) as u32,
        };
        let m = fill(&mut r, case, n, t as u16);
        let want = m
            .iter()
            .enumerate()
            .fold(0u64, |b, (k, &v)| b | ((v as u32 >= t) as u64) << k);
        for isa in Isa::available() {
            let got = kernels::bits_at_least(isa, &m, t);
            assert_eq!(got, want, "bits_at_least {isa} n {n} t {t:#x}: {m:04x?}");
        }
    }
    for case in 0..400 {
        let n = 2 + r.bits(10) as usize;
        let t = r.pick(&[0, 1, 255, 256, 4000, 65535]) as u32;
        let row = fill(&mut r, case, n, t as u16);
        let want = kernels::row_block_bits(Isa::Scalar, &row, t);
        for isa in Isa::available() {
            let got = kernels::row_block_bits(isa, &row, t);
            assert!(
                got == want,
                "row_block_bits {isa} n {n} t {t}: {}",
                first_diff(&want, &got)
            );
        }
    }
}

#[test]
fn isa_block_maxima_match_the_windows() {
    let mut r = SplitMix64::new(29);
    for case in 0..600 {
        // Ragged lengths around the eight-block groups (129 columns) and
        // whole rows of the frames' widths.
        let n = match case % 4 {
            0 => 1 + r.bits(8) as usize,
            1 => 120 + r.bits(5) as usize,
            2 => 16 * (1 + r.bits(5) as usize) + r.pick(&[0, 1, 2, 15]) as usize,
            _ => 2 + r.bits(10) as usize,
        };
        let t = r.bits(16) as u16;
        let row = fill(&mut r, case, n, t);
        let nb = (n - 1).div_ceil(16);
        let want: Vec<u16> = (0..nb)
            .map(|b| {
                row[16 * b..(16 * b + 17).min(n)]
                    .iter()
                    .copied()
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        for isa in Isa::available() {
            let got = kernels::block_maxima(isa, &row);
            assert!(
                got == want,
                "block_maxima {isa} n {n}: {}",
                first_diff(&want, &got)
            );
        }
    }
}

#[test]
fn window_or_is_the_clipped_or_of_four_rows() {
    let mut r = SplitMix64::new(31);
    for case in 0..300 {
        let words = 1 + (case % 3);
        let nw = r.bits(6) as usize;
        let rows: Vec<u64> = (0..(nw + 1) * words)
            .map(|_| {
                if r.bits(2) == 0 {
                    r.bits(64)
                } else {
                    1u64 << r.bits(6)
                }
            })
            .collect();
        let mut want = vec![0u64; nw * words];
        for s in 0..nw {
            for q in s.saturating_sub(1)..=(s + 2).min(nw) {
                for w in 0..words {
                    want[s * words + w] |= rows[q * words + w];
                }
            }
        }
        let got = kernels::window_or(&rows, words, nw);
        assert!(
            got == want,
            "window_or words {words} nw {nw}: {}",
            first_diff(&want, &got)
        );
    }
}

#[test]
fn isa_raising_bits_match_the_comparison() {
    let mut r = SplitMix64::new(30);
    for case in 0..600 {
        // Block counts around the 16-block groups and the 64-bit words.
        let nb = match case % 3 {
            0 => 1 + r.bits(5) as usize,
            1 => 16 * (1 + r.bits(2) as usize) + r.pick(&[0, 1, 15]) as usize,
            _ => 1 + r.bits(8) as usize,
        };
        let g = r.pick(&[0, 1, 4, 8, 16, 17, 31]) as u32;
        let top = r.bits(16) as u16;
        let rows: Vec<Vec<u16>> = (0..4)
            .map(|k| fill(&mut r, 4 * case + k, nb, top))
            .collect();
        // Floors near the shifted maxima, so that both sides of each
        // compare (and the unsigned range above 2^31) are hit.
        let floor: Vec<u32> = (0..nb)
            .map(|b| {
                let v = (rows.iter().map(|x| x[b]).max().unwrap() as u32) << g;
                match r.bits(3) {
                    0 => v,
                    1 => v.wrapping_sub(1),
                    2 => v.wrapping_add(1),
                    3 => u32::MAX - r.bits(4) as u32,
                    _ => r.bits(32) as u32,
                }
            })
            .collect();
        let mut want = vec![0u64; nb.div_ceil(64)];
        for b in 0..nb {
            let v = (rows.iter().map(|x| x[b]).max().unwrap() as u32) << g;
            want[b / 64] |= u64::from(v > floor[b]) << (b % 64);
        }
        let rs = [&rows[0][..], &rows[1][..], &rows[2][..], &rows[3][..]];
        for isa in Isa::available() {
            let got = kernels::raising_bits(isa, rs, &floor, g);
            assert!(
                got == want,
                "raising_bits {isa} nb {nb} g {g}: {got:x?} != {want:x?}"
            );
        }
    }
}

#[test]
fn isa_trilin_row_matches_reference() {
    let mut r = SplitMix64::new(14);
    for case in 0..400 {
        let v = 1 + r.bits(4) as u32;
        let w = 1 + r.bits(3) as u32;
        let q = cube3_rtl::fx::Quant::ALL[case % 4];
        let t = Trilin::new(Params {
            voxel_bits: v,
            weight_bits: w,
            guard_bits: (r.bits(3) as u32).min(32 - v),
            z_quant: q,
            x_quant: q,
            y_quant: q,
        })
        .unwrap();
        // Rows across the kernel's 64-ray chunks, too.
        let n = 1 + r.bits(if case % 2 == 0 { 6 } else { 8 }) as usize;
        let vm = (1u32 << v) - 1;
        let rows: Vec<Vec<u16>> = (0..4)
            .map(|k| {
                fill(&mut r, case + k, n + 1, 0)
                    .iter()
                    .map(|&x| (x as u32 & vm) as u16)
                    .collect()
            })
            .collect();
        let wm = (1u64 << w) - 1;
        let ws = [r.bits(w) & wm, r.pick(&[0, wm]), r.bits(w) & wm].map(|x| x as u32);
        let mut want = vec![0u32; n];
        t.eval_row(
            Isa::Scalar,
            &rows[0],
            &rows[1],
            &rows[2],
            &rows[3],
            ws[0],
            ws[1],
            ws[2],
            &mut want,
        );
        // Every sample as the unit computes it on its own.
        for (k, &w) in want.iter().enumerate() {
            let rs = [&rows[0][..], &rows[1][..], &rows[2][..], &rows[3][..]];
            let i = cube3_rtl::trilin::TrilinIn::of_row(rs, k, ws);
            assert_eq!(
                w,
                t.eval(&i).sample,
                "trilin eval_row {:?} ray {k} of {n}",
                t.params()
            );
        }
        for isa in Isa::available() {
            let mut got = vec![0u32; n];
            t.eval_row(
                isa, &rows[0], &rows[1], &rows[2], &rows[3], ws[0], ws[1], ws[2], &mut got,
            );
            assert!(
                got == want,
                "trilin eval_row {isa} {:?}: {}",
                t.params(),
                first_diff(&want, &got)
            );
        }
    }
}

/// A random SHADE view: a transform of coefficients in `[−1.9, 1.9)` and
/// two unit vectors (the light and the half vector).
type RandomView = ([[f64; 3]; 3], [f64; 3], [f64; 3]);
fn random_view(r: &mut SplitMix64) -> RandomView {
    let unit = |r: &mut SplitMix64| {
        let v: [f64; 3] = std::array::from_fn(|_| r.bits(20) as f64 / 524288.0 - 1.0);
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt().max(1e-9);
        v.map(|x| x / n)
    };
    let t: [[f64; 3]; 3] =
        std::array::from_fn(|_| std::array::from_fn(|_| r.bits(20) as f64 / 524288.0 * 1.9 - 1.9));
    (t, unit(r), unit(r))
}

/// SHADE's steps 2–4 four samples at a time (`Shade::normalize4`) against
/// the one-sample evaluation, at every level: the default widths of 8- and
/// 16-bit data (10- and 26-neighbour gradients), the narrowest and widest
/// RSQ tables, views of random transforms and light directions, and
/// gradients biased to zero, single LSBs, the largest magnitude `2^G` of
/// the widths and every bit length between. Steps 5–6 (`colour_out`)
/// follow the same evaluation.
#[test]
fn isa_shade_normalize4_matches_eval_gradient() {
    use cube3_rtl::shade::{Params as SParams, Phong, Shade};
    let mut r = SplitMix64::new(29);
    let mut fast = 0;
    // (in_bits, in_frac, rsqrt_bits, rsqrt_frac, whether vector lanes fit):
    // 8-bit data N10 and N26, 16-bit N10, the extreme tables, and 16-bit
    // N26 (|g| up to 2^29: one sample at a time, the same answers).
    for (in_bits, in_frac, rb, rf, fits) in [
        (13, 4, 12, 18, true),
        (17, 4, 12, 18, true),
        (21, 4, 12, 18, true),
        (13, 4, 2, 2, true),
        (13, 4, 16, 30, true),
        (21, 4, 16, 18, true),
        (25, 4, 12, 18, false),
    ] {
        let mut p = SParams::new(in_bits, in_frac, 12);
        p.rsqrt_bits = rb;
        p.rsqrt_frac = rf;
        let sh = Shade::new(p).unwrap();
        assert_eq!(sh.lanes_fit(), fits, "{p:?}");
        let gmax =
            (p.coef_frac + p.in_bits + 2) as i64 - (p.in_frac + p.coef_frac - p.grad_frac) as i64;
        for _ in 0..40 {
            let (t, light, half) = random_view(&mut r);
            let phong = Phong {
                ambient: 0.2,
                diffuse: 0.7,
                specular: 0.3,
                shininess: 1 + r.bits(5) as u32,
            };
            let Ok(sv) = sh.view(t, light, half, phong) else {
                continue;
            };
            for _ in 0..50 {
                let g: [[i64; 4]; 3] = std::array::from_fn(|_| {
                    std::array::from_fn(|_| {
                        let any = r.bits(5) as u32 % gmax as u32;
                        let b = r.pick(&[0u32, 1, 2, 8, 15, gmax as u32, any]);
                        let m = if b == 0 { 0 } else { (1i64 << b) - 1 };
                        let x = if r.bits(1) == 0 {
                            m
                        } else {
                            r.bits(63) as i64 & m
                        };
                        if r.bits(1) == 0 {
                            x
                        } else {
                            -x
                        }
                    })
                });
                let leaf = [4096u32, 3000, 2000, 1000];
                let want: Vec<_> = (0..4)
                    .map(|k| sh.eval_gradient(&sv, [g[0][k], g[1][k], g[2][k]], leaf))
                    .collect();
                for isa in Isa::available() {
                    let (diff, nh) = sh.normalize4(isa.avx2(), &sv, &g);
                    fast += (isa.avx2().is_some() && fits) as usize;
                    for k in 0..4 {
                        let w = &want[k];
                        assert_eq!((diff[k], nh[k]), (w.diff, w.nh), "{isa} {p:?} g {:?}", w.g);
                        assert_eq!(sh.colour_out(&sv, leaf, diff[k], nh[k]), w.out, "{isa}");
                    }
                }
            }
        }
    }
    if Isa::available().contains(&Isa::Avx2) {
        assert!(fast > 1000, "the AVX2 kernel ran {fast} times");
        // Outside the bounds the answers are not SHADE's, but the kernel
        // stays within its table whatever it is given.
        let sh = Shade::new(SParams::new(13, 4, 12)).unwrap();
        let sv = sh
            .view(
                [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                [0.0, 0.0, 1.0],
                [0.0, 0.0, 1.0],
                Phong {
                    ambient: 0.2,
                    diffuse: 0.7,
                    specular: 0.3,
                    shininess: 16,
                },
            )
            .unwrap();
        let tok = Isa::Avx2.avx2();
        for x in [i64::MAX, i64::MIN, 1 << 40, -(1 << 40), u32::MAX as i64] {
            let _ = sh.normalize4(tok, &sv, &[[x; 4]; 3]);
        }
    }
}

/// SHADE's six steps sixteen samples at a time (`Shade::lanes16`) against
/// `Shade::eval` one sample at a time: the default widths of 8- and 16-bit
/// data, the narrowest and widest RSQ tables, colours of 1 to 15 bits, a
/// step-1 shift of 0 and of 14, views of random transforms, lights and
/// Phong coefficients, ABC differences biased to 0, ±1, the extremes of
/// their width and bits above it (the unit sign-extends from its width),
/// leaves up to 1.0, every live mask from none to all and widening shifts.
/// Widths outside the lanes (16-bit data with 26-neighbour gradients) get
/// no lanes; the frame shades those one by one.
#[test]
fn isa_shade_lanes16_matches_eval() {
    use cube3_rtl::shade::{Params as SParams, Phong, Shade};
    let mut r = SplitMix64::new(37);
    let mut fast = 0;
    // (in_bits, in_frac, grad_frac, rsqrt_bits, rsqrt_frac, alpha_bits, lanes)
    for (in_bits, in_frac, grad_frac, rb, rf, a, fits) in [
        (13, 4, 6, 12, 18, 12, true),
        (17, 4, 6, 12, 18, 12, true),
        (21, 4, 6, 12, 18, 12, true),
        (13, 4, 6, 2, 2, 12, true),
        (13, 4, 6, 16, 30, 15, true),
        (13, 4, 6, 12, 18, 1, true),
        (21, 4, 6, 16, 18, 8, true),
        (8, 0, 14, 12, 18, 12, true),
        (25, 4, 6, 12, 18, 12, false),
    ] {
        let mut p = SParams::new(in_bits, in_frac, a);
        p.grad_frac = grad_frac;
        p.rsqrt_bits = rb;
        p.rsqrt_frac = rf;
        let sh = Shade::new(p).unwrap();
        for _ in 0..30 {
            let (t, light, half) = random_view(&mut r);
            let coef = |r: &mut SplitMix64| {
                let x = r.bits(16) as f64 / 65535.0;
                r.pick(&[0.0, 1.0, x])
            };
            let phong = Phong {
                ambient: coef(&mut r),
                diffuse: coef(&mut r),
                specular: coef(&mut r),
                shininess: 1 + r.bits(7) as u32,
            };
            let Ok(sv) = sh.view(t, light, half, phong) else {
                continue;
            };
            let widen = r.below(17 - a as u64) as u32;
            for isa in Isa::available() {
                let l16 = sh.lanes16(isa.avx2(), &sv, widen);
                assert_eq!(
                    l16.is_some(),
                    fits && isa.avx2().is_some(),
                    "{isa} {p:?}: lanes"
                );
            }
            let Some(l16) = sh.lanes16(Isa::Avx2.avx2(), &sv, widen) else {
                continue;
            };
            for _ in 0..40 {
                let top = 1i64 << (in_bits - 1);
                let d: [[i32; 16]; 3] = std::array::from_fn(|_| {
                    std::array::from_fn(|_| {
                        let any = r.bits(in_bits) as i64 - top;
                        let x = r.pick(&[0, 1, -1, top - 1, -top, any]);
                        // Bits above the width, which the unit drops.
                        let high = r.bits(32) as i64;
                        let junk = r.pick(&[0, high]) << in_bits;
                        (x ^ junk) as i32
                    })
                });
                let one = 1u32 << a;
                let leaves: [[u32; 4]; 16] = std::array::from_fn(|_| {
                    let x = r.below(one as u64 + 1) as u32;
                    let al = r.pick(&[0, one, x]);
                    let mut c = [al, 0, 0, 0];
                    for x in &mut c[1..] {
                        let y = r.below(one as u64 + 1) as u32;
                        *x = r.pick(&[0, al, one, y]);
                    }
                    c
                });
                let x = r.bits(16) as u32;
                let live = r.pick(&[0, 0xffff, 1, 0x8000, x]);
                let mut want = [[0u32; 4]; 16];
                let mut want_any = false;
                for k in (0..16).filter(|&k| live >> k & 1 == 1) {
                    let dd = [0, 1, 2].map(|c| d[c][k] as i64);
                    let v = sh.eval(&sv, dd, leaves[k]).out;
                    want_any |= v != [0; 4];
                    want[k] = v.map(|c| c << widen);
                }
                let mut got = [[u32::MAX; 4]; 16];
                let any = l16.shade(&d, &leaves, live, &mut got);
                fast += 1;
                assert_eq!(got, want, "{p:?} live {live:#x} d {d:?} leaves {leaves:?}");
                assert_eq!(any, want_any, "{p:?} live {live:#x}");
            }
        }
    }
    if Isa::available().contains(&Isa::Avx2) {
        assert!(fast > 1000, "the AVX2 kernel ran {fast} times");
    }
}

/// ABC's 10-neighbourhood sixteen samples at a time (`Abc::eval10x16`)
/// against `Abc::eval10` one sample at a time, at every level: every
/// rounding mode, the default widths of 8- and 16-bit data, the widest that
/// fit 32-bit lanes (`S + W = 31`), one that does not (one by one, the same
/// answers), weights 0, 1, the largest and random, and samples biased to
/// 0, the width's largest value, values above it (ABC masks them) and
/// random ones.
#[test]
fn isa_abc_eval10x16_matches_eval10() {
    use cube3_rtl::abc::{Abc, Abc10In, Params as AParams};
    use cube3_rtl::fx::Quant;
    let mut r = SplitMix64::new(31);
    let mut fast = 0;
    for (sb, wbits, fits) in [
        (12, 8, true),
        (20, 8, true),
        (15, 16, true),
        (28, 3, true),
        (24, 8, false),
        (28, 16, false),
    ] {
        for quant in [
            Quant::Trunc,
            Quant::TowardZero,
            Quant::HalfUp,
            Quant::HalfEven,
        ] {
            let abc = Abc::new(AParams {
                sample_bits: sb,
                sample_frac: 4.min(sb),
                weight_bits: wbits,
                quant,
            })
            .unwrap();
            assert_eq!(abc.lanes_fit(), fits, "S {sb} W {wbits}");
            let top = (1u64 << sb) - 1;
            for trial in 0..30 {
                let wb = 17 + r.bits(6) as usize;
                let n = 3 * wb + 40;
                let mode = trial % 5;
                let plane = |r: &mut SplitMix64| -> Vec<u32> {
                    (0..n)
                        .map(|_| match mode {
                            0 => 0,
                            1 => top as u32,
                            2 => r.bits(32) as u32,
                            3 => r.pick(&[0, 1, top - 1, top, top + 1]) as u32,
                            _ => r.bits(sb) as u32,
                        })
                        .collect()
                };
                let planes = [plane(&mut r), plane(&mut r), plane(&mut r)];
                let pr = [&planes[0][..], &planes[1][..], &planes[2][..]];
                let wmax = (1u64 << wbits) - 1;
                let w = |r: &mut SplitMix64| {
                    let any = r.bits(wbits);
                    r.pick(&[0, 1, wmax, any]) as u32
                };
                let (wu, wv) = (w(&mut r), w(&mut r));
                let c0 = wb + 1 + r.bits(4) as usize % (n - 2 * wb - 18);
                let want: Vec<[i64; 3]> = (0..16)
                    .map(|k| {
                        let o = abc.eval10(&Abc10In::from_planes(pr, c0 + k, wb, wu, wv));
                        [o.du, o.dv, o.dr]
                    })
                    .collect();
                for isa in Isa::available() {
                    let got = abc.eval10x16(isa.avx2(), pr, c0, wb, wu, wv);
                    fast += (isa.avx2().is_some() && fits) as usize;
                    for (k, w) in want.iter().enumerate() {
                        let g = [got[0][k] as i64, got[1][k] as i64, got[2][k] as i64];
                        assert_eq!(
                            g, *w,
                            "{isa} S {sb} W {wbits} {quant:?} sample {k} of c0 {c0}, wb {wb}"
                        );
                    }
                }
            }
        }
    }
    if Isa::available().contains(&Isa::Avx2) {
        assert!(fast > 100, "the AVX2 kernel ran {fast} times");
    }
}

/// `Abc::eval10x16` refuses, at every level, sixteen samples whose
/// neighbours leave a plane (the first row, the last one), instead of
/// reading outside it.
#[test]
fn isa_abc_eval10x16_refuses_samples_at_the_edges() {
    use cube3_rtl::abc::{Abc, Params as AParams};
    use cube3_rtl::fx::Quant;
    let abc = Abc::new(AParams {
        sample_bits: 12,
        sample_frac: 4,
        weight_bits: 8,
        quant: Quant::HalfUp,
    })
    .unwrap();
    let (wb, n) = (20usize, 80usize);
    let plane = vec![7u32; n];
    let pr = [&plane[..], &plane[..], &plane[..]];
    for isa in Isa::available() {
        assert!(
            std::panic::catch_unwind(|| abc.eval10x16(isa.avx2(), pr, wb + 1, wb, 3, 5)).is_ok()
        );
        assert!(
            std::panic::catch_unwind(|| abc.eval10x16(isa.avx2(), pr, n - wb - 17, wb, 3, 5))
                .is_ok()
        );
        for c0 in [0, wb, n - wb - 16] {
            let r = std::panic::catch_unwind(|| abc.eval10x16(isa.avx2(), pr, c0, wb, 3, 5));
            assert!(r.is_err(), "{isa}: c0 {c0} was accepted");
        }
    }
}

/// Sixteen Eq. 1 nodes (`kernels::merge16`: AVX2 lanes, or the scalar
/// loop) at every level against the scalar node
/// (`rpc::composite_node_narrow`) ray by ray, and its masks against their
/// definitions: every rounding mode, every narrow width (A = 1..=15), rays
/// biased to the identities the scalar merge skips (left opaque, either
/// side all zero), to opacities 2^A − 1 and 1, to full channels and to
/// random ones.
#[test]
fn isa_merge16_matches_composite_node_narrow() {
    use cube3_rtl::fx::Quant;
    use cube3_rtl::rpc::composite_node_narrow;
    let mut r = SplitMix64::new(47);
    let ray = |r: &mut SplitMix64, one: u32| -> [u32; 4] {
        let al = match r.bits(3) {
            0 => 0,
            1 => one,
            2 => one - 1,
            3 => 1,
            _ => r.bits(16) as u32 % (one + 1),
        };
        let mut c = || match r.bits(2) {
            0 => 0,
            1 => al,
            _ => r.bits(16) as u32 % (al + 1),
        };
        let v = [al, c(), c(), c()];
        if r.bits(4) == 0 {
            [0; 4]
        } else {
            v
        }
    };
    let mut cases = 0;
    for isa in Isa::available() {
        for a in 1..=15u32 {
            let one = 1u32 << a;
            for quant in [
                Quant::Trunc,
                Quant::TowardZero,
                Quant::HalfUp,
                Quant::HalfEven,
            ] {
                for _ in 0..100 {
                    let l: [[u32; 4]; 16] = std::array::from_fn(|_| ray(&mut r, one));
                    let rr: [[u32; 4]; 16] = std::array::from_fn(|_| ray(&mut r, one));
                    let mut got = l;
                    let (skipped, opaque) = kernels::merge16(isa, &mut got, &rr, a, quant);
                    for k in 0..16 {
                        let at =
                            format!("{isa} A={a} {quant:?} ray {k}: {:?} over {:?}", l[k], rr[k]);
                        let want = composite_node_narrow(l[k], rr[k], a, quant);
                        assert_eq!(got[k], want, "{at}");
                        let skip = l[k][0] == one || rr[k] == [0; 4] || l[k] == [0; 4];
                        assert_eq!(skipped >> k & 1 == 1, skip, "{at}: skipped");
                        assert_eq!(opaque >> k & 1 == 1, want[0] == one, "{at}: opaque");
                    }
                    cases += 1;
                }
            }
        }
    }
    assert_eq!(cases, Isa::available().len() * 15 * 4 * 100);
}
