//! SHADE's unit tests: narrow and wide normalization, the rsqrt LUT term of
//! the bound, corner cases.

use super::*;

fn unit() -> Shade {
    Shade::new(Params::new(21, 4, 12)).unwrap()
}

/// `rsqrt_eps(q, q)` bounds the LUT's actual relative error at every
/// `q` (all of them up to 2^18, then a stride to 2^40), exceeds the
/// docs' first-order `ε` by at most a factor `1 + 2^-(R-3)`, and is attained within 5 % somewhere (the two terms'
/// maxima at one `m` need not meet at one `q`).
#[test]
fn rsqrt_eps_bounds_the_lut_error() {
    for (r, pf) in [(12, 18), (8, 10), (6, 12)] {
        let mut p = Params::new(21, 4, 12);
        (p.rsqrt_bits, p.rsqrt_frac) = (r, pf);
        let s = Shade::new(p).unwrap();
        let docs = (-(r as f64)).exp2() + (-(pf as f64 - r as f64 / 2.0 + 1.0)).exp2();
        let (mut ratio, mut q) = (0.0f64, 1u128);
        while q < 1 << 40 {
            let (m, hs) = s.rsqrt_index(q);
            let approx = s.rsqrt_table()[m as usize] as f64 / ((pf + hs) as f64).exp2();
            let actual = (approx * (q as f64).sqrt() - 1.0).abs();
            let eps = s.rsqrt_eps(q as f64, q as f64);
            assert!(actual <= eps, "R {r} P {pf} q {q}: {actual} > {eps}");
            // The docs' ε is first order: within 2^-(R-3) of it.
            let first = docs * (1.0 + (3.0 - r as f64).exp2());
            assert!(eps <= first, "q {q}: {eps} > {docs}");
            ratio = ratio.max(actual / eps);
            q += if q < 1 << 18 { 1 } else { 1 + (q >> 14) };
        }
        assert!(ratio > 0.95, "R {r} P {pf}: attained only {ratio}");
    }
}

/// Where the widths allow it, steps 2–4 run in 64-bit integers; they
/// give exactly the 128-bit results for every gradient the transform can
/// produce (`|g| ≤ 2^G`, extremes included), and the bound holds for the
/// largest differences through the largest coefficients.
#[test]
fn narrow_normalization_equals_the_wide_one() {
    let mut x = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    };
    let (mut narrow_sets, mut wide_sets) = (0, 0);
    for in_bits in [6, 13, 17, 21, 26, 32] {
        for coef_frac in [8, 14, 20] {
            for (light_frac, rsqrt_frac) in [(14, 18), (20, 30), (8, 10)] {
                let mut p = Params::new(in_bits, 4.min(in_bits - 1), 12);
                p.coef_frac = coef_frac;
                p.light_frac = light_frac;
                p.rsqrt_frac = rsqrt_frac;
                let Ok(sh) = Shade::new(p) else { continue };
                if !sh.narrow {
                    wide_sets += 1;
                    continue;
                }
                narrow_sets += 1;
                let sv = view(&sh);
                let gexp = (p.coef_frac + p.in_bits + 2) as i64
                    - (p.in_frac + p.coef_frac - p.grad_frac) as i64;
                let gmax = 1i64 << gexp;
                // The bound: largest |D| through |t| just below 2.
                let t = [[1.999, -1.999, 1.999], [-1.999, 1.999, 1.999], [1.999; 3]];
                let big = view_of(&sh, t);
                let dmax = 1i64 << (p.in_bits - 1);
                for d in [[dmax - 1, -dmax, dmax - 1], [-dmax, -dmax, -dmax]] {
                    let g = sh.gradient(&big, d);
                    assert!(g.iter().all(|c| c.abs() <= gmax), "{p:?}: {g:?} > 2^{gexp}");
                    assert_eq!(sh.normalize_64(&big, g), sh.normalize_128(&big, g));
                }
                for n in 0..2000 {
                    let g: [i64; 3] = std::array::from_fn(|_| {
                        let r = next();
                        match (n + (r as usize % 4)) % 4 {
                            0 => gmax,
                            1 => -gmax,
                            _ => (r >> 8) as i64 % (gmax + 1) * if r & 1 == 1 { -1 } else { 1 },
                        }
                    });
                    let g = if n % 97 == 0 { [0; 3] } else { g };
                    for v in [&sv, &big] {
                        assert_eq!(sh.normalize_64(v, g), sh.normalize_128(v, g), "{p:?} {g:?}");
                    }
                }
            }
        }
    }
    assert!(
        narrow_sets > 0 && wide_sets > 0,
        "{narrow_sets} narrow, {wide_sets} wide"
    );
    // The default widths of the built-in pipeline take the narrow path.
    assert!(Shade::new(Params::new(13, 4, 12)).unwrap().narrow);
}

fn view(s: &Shade) -> ShadeView {
    view_of(s, [[0.5, 0.0, 0.0], [0.0, 0.5, 0.0], [-0.25, -0.125, 0.5]])
}

/// The test view with transform `t`.
fn view_of(s: &Shade, t: [[f64; 3]; 3]) -> ShadeView {
    s.view(
        t,
        [0.3, 0.4, 0.866],
        [0.1, 0.2, 0.97],
        Phong {
            ambient: 0.2,
            diffuse: 0.7,
            specular: 0.3,
            shininess: 16,
        },
    )
    .unwrap()
}

#[test]
fn zero_gradient_is_ambient_only() {
    let s = unit();
    let sv = view(&s);
    let o = s.eval(&sv, [0, 0, 0], [4096, 4096, 2048, 0]);
    assert_eq!((o.diff, o.spec), (0, 0));
    // c · ka = 4096 · 819 / 4096.
    assert_eq!(o.out, [4096, sv.k[0], (2048 * sv.k[0] + 2048) >> 12, 0]);
}

#[test]
fn transparent_stays_transparent() {
    let s = unit();
    let sv = view(&s);
    assert_eq!(s.eval(&sv, [100, -50, 7], [0; 4]).out, [0; 4]);
}

#[test]
fn gradient_along_the_light_gives_full_diffuse() {
    let s = unit();
    let l = [0.0, 0.0, 1.0];
    let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let ph = Phong {
        ambient: 0.0,
        diffuse: 1.0,
        specular: 0.0,
        shininess: 1,
    };
    let sv = s.view(id, l, l, ph).unwrap();
    for mag in [1i64, 3, 1000, 1 << 19] {
        let o = s.eval(&sv, [0, 0, -mag], [4096; 4]);
        assert!(o.diff >= 4094, "{mag}: {}", o.diff);
    }
    let o = s.eval(&sv, [5000, 0, 0], [4096; 4]);
    assert_eq!(o.diff, 0);
}

#[test]
fn bad_view_constants_are_errors() {
    let s = unit();
    let ph = Phong {
        ambient: 0.2,
        diffuse: 0.7,
        specular: 0.3,
        shininess: 16,
    };
    let id = [[2.5, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    assert!(s.view(id, [0.0, 0.0, 1.0], [0.0, 0.0, 1.0], ph).is_err());
    let bad = Phong { ambient: 1.5, ..ph };
    let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let e = s
        .view(id, [0.0, 0.0, 1.0], [0.0, 0.0, 1.0], bad)
        .unwrap_err();
    assert!(e.to_string().contains("ambient"), "{e}");
    assert!(Shade::new(Params {
        rsqrt_bits: 40,
        ..Params::new(21, 4, 12)
    })
    .is_err());
}

#[test]
fn magnitude_bins() {
    let s = unit();
    let e = s.edges_sq(&[1.0, 2.0, 4.0]);
    // grad_frac 6: 1.0 = 64 raw, q = 4096.
    assert_eq!(e, vec![4096, 16384, 65536]);
    assert_eq!(Shade::magnitude_bin(0, &e), 0);
    assert_eq!(Shade::magnitude_bin(4096, &e), 1);
    assert_eq!(Shade::magnitude_bin(70000, &e), 3);
}

/// `sign_extend` is the definition SHADE's gradient step used before: the
/// low `bits` bits, minus 2^bits when the top one of them is set; at every
/// width SHADE takes (2..=32) and 1 and 64, on values at the width's edges,
/// above it (the bits above are dropped) and negative.
#[test]
fn sign_extend_is_the_definition() {
    let mut x = 0x9e37_79b9_7f4a_7c15u64;
    for bits in 1..=64u32 {
        let m = if bits == 64 {
            u64::MAX
        } else {
            (1u64 << bits) - 1
        };
        let want = |v: i64| {
            let v = (v as u64 & m) as i128;
            let top = v >> (bits - 1) & 1 == 1;
            (if top { v - (1i128 << bits) } else { v }) as i64
        };
        let edges = [
            0i64,
            1,
            -1,
            (m >> 1) as i64,
            ((m >> 1) as i64).wrapping_add(1),
            m as i64,
            i64::MIN,
            i64::MAX,
        ];
        for v in edges.into_iter().chain((0..200).map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x as i64
        })) {
            assert_eq!(sign_extend(v, bits), want(v), "bits {bits}, x {v:#x}");
        }
    }
}
