//! ABC gradient unit against its f64 twin; corner cases; the stencil
//! geometry recovers the gradient of a linear field through the rtl unit.

use cube3_core::gradient::{Method, Stencil};
use cube3_golden::abc as golden;
use cube3_rtl::abc::{Abc, Abc10In, Abc26In, Abc6In, Params};
use cube3_rtl::fx::Quant;
use glam::DVec3;
use proptest::prelude::*;

fn unit(s: u32, g: u32, w: u32, q: Quant) -> Abc {
    Abc::new(Params {
        sample_bits: s,
        sample_frac: g,
        weight_bits: w,
        quant: q,
    })
    .unwrap()
}

fn params() -> impl Strategy<Value = (u32, u32, u32, Quant)> {
    (
        1u32..=28,
        1u32..=16,
        prop_oneof![
            Just(Quant::Trunc),
            Just(Quant::HalfUp),
            Just(Quant::HalfEven)
        ],
    )
        .prop_flat_map(|(s, w, q)| (Just(s), 0..=s, Just(w), Just(q)))
}

/// The shared tester: one stimulus, all three units, against the twin.
fn abc_tester(a: &Abc, raw: &[u32; 27], w: (u32, u32)) -> Result<(), TestCaseError> {
    let p = a.params();
    let m = (1u64 << p.sample_bits) - 1;
    let v: Vec<u32> = raw.iter().map(|&x| (x as u64 & m) as u32).collect();
    let f = |x: u32| x as f64 / (p.sample_frac as f64).exp2();
    let lsb = (p.sample_frac as f64).exp2();
    // 6
    let i6 = Abc6In {
        um: v[0],
        up: v[1],
        vm: v[2],
        vp: v[3],
        rm: v[4],
        rp: v[5],
    };
    let o = a.eval6(&i6);
    let gd = golden::eval6(f(v[0]), f(v[1]), f(v[2]), f(v[3]), f(v[4]), f(v[5]));
    prop_assert_eq!(
        [o.du as f64 / lsb, o.dv as f64 / lsb, o.dr as f64 / lsb],
        gd
    );
    // 26
    let mut p27 = [0u32; 27];
    p27.copy_from_slice(&v[..27]);
    let o = a.eval26(&Abc26In { p: p27 });
    let gd = golden::eval26(&p27.map(f));
    let s4 = lsb * 4.0;
    prop_assert_eq!([o.du as f64 / s4, o.dv as f64 / s4, o.dr as f64 / s4], gd);
    let lim = 16 * m as i64;
    prop_assert!(o.du.abs() <= lim && o.dv.abs() <= lim && o.dr.abs() <= lim);
    // 10
    let wm = (1u32 << p.weight_bits) - 1;
    let (wu, wv) = (w.0 & wm, w.1 & wm);
    let i10 = Abc10In {
        rm: v[6],
        rp: v[7],
        um: [v[8], v[9]],
        up: [v[10], v[11]],
        vm: [v[12], v[13]],
        vp: [v[14], v[15]],
        wu,
        wv,
    };
    let o = a.eval10(&i10);
    let ws = (p.weight_bits as f64).exp2();
    let pr = |k: usize| [f(v[k]), f(v[k + 1])];
    let gd = golden::eval10(
        f(v[6]),
        f(v[7]),
        pr(8),
        pr(10),
        pr(12),
        pr(14),
        wu as f64 / ws,
        wv as f64 / ws,
    );
    let b = a.bound10_lsb();
    prop_assert!(
        (o.du as f64 / lsb - gd[0]).abs() * lsb <= b + 1e-9,
        "du {} vs {} (bound {} LSB)",
        o.du,
        gd[0],
        b
    );
    prop_assert!((o.dv as f64 / lsb - gd[1]).abs() * lsb <= b + 1e-9);
    prop_assert_eq!(o.dr as f64 / lsb, gd[2]);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(if cfg!(debug_assertions) { 1000 } else { 10000 }))]

    #[test]
    fn abc_matches_twin_any_params((s, g, w, q) in params(), raw in any::<[u32; 27]>(), wt in any::<(u32, u32)>()) {
        abc_tester(&unit(s, g, w, q), &raw, wt)?;
    }

    #[test]
    fn abc_matches_twin_extreme_inputs(sel in proptest::collection::vec(0u8..4, 27), wt in any::<(u32, u32)>()) {
        let a = unit(12, 4, 8, Quant::HalfUp);
        let m = (1u32 << 12) - 1;
        let raw: Vec<u32> = sel.iter().map(|&k| [0, 1, m - 1, m][k as usize]).collect();
        abc_tester(&a, &raw.try_into().unwrap(), wt)?;
    }
}

#[test]
fn abc_all_equal_samples_give_zero() {
    for q in [Quant::Trunc, Quant::HalfUp, Quant::HalfEven] {
        let a = unit(20, 4, 8, q);
        for x in [0u32, 1, 12345, (1 << 20) - 1] {
            assert_eq!(
                a.eval6(&Abc6In {
                    um: x,
                    up: x,
                    vm: x,
                    vp: x,
                    rm: x,
                    rp: x
                }),
                Default::default()
            );
            assert_eq!(a.eval26(&Abc26In { p: [x; 27] }), Default::default());
            for w in [0, 1, 128, 255] {
                let i = Abc10In {
                    rm: x,
                    rp: x,
                    um: [x; 2],
                    up: [x; 2],
                    vm: [x; 2],
                    vp: [x; 2],
                    wu: w,
                    wv: 255 - w,
                };
                assert_eq!(a.eval10(&i), Default::default(), "{q} x={x} w={w}");
            }
        }
    }
}

#[test]
fn abc_reflected_inputs_negate() {
    let a = unit(12, 4, 8, Quant::HalfUp);
    let m = (1u32 << 12) - 1;
    let mut r = 3u64;
    for _ in 0..2000 {
        let mut next = || {
            r = r
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((r >> 33) as u32) & m
        };
        let p: [u32; 27] = std::array::from_fn(|_| next());
        let q = p.map(|x| m - x);
        let (o, n) = (a.eval26(&Abc26In { p }), a.eval26(&Abc26In { p: q }));
        assert_eq!((o.du, o.dv, o.dr), (-n.du, -n.dv, -n.dr));
        let i6 = |p: &[u32; 27]| Abc6In {
            um: p[0],
            up: p[1],
            vm: p[2],
            vp: p[3],
            rm: p[4],
            rp: p[5],
        };
        let (o, n) = (a.eval6(&i6(&p)), a.eval6(&i6(&q)));
        assert_eq!((o.du, o.dv, o.dr), (-n.du, -n.dv, -n.dr));
        let w = next() & 255;
        let i10 = |p: &[u32; 27]| Abc10In {
            rm: p[0],
            rp: p[1],
            um: [p[2], p[3]],
            up: [p[4], p[5]],
            vm: [p[6], p[7]],
            vp: [p[8], p[9]],
            wu: w,
            wv: 255 - w,
        };
        let (o, n) = (a.eval10(&i10(&p)), a.eval10(&i10(&q)));
        // Half-up rounds ties up on both sides: the asymmetry is within the bound.
        assert!(
            (o.du + n.du).abs() as f64 <= 2.0 * a.bound10_lsb()
                && (o.dv + n.dv).abs() as f64 <= 2.0 * a.bound10_lsb()
        );
        assert_eq!(o.dr, -n.dr);
    }
}

/// Samples of a linear field f(p) = a·p + c placed on each method's stencil
/// (quantized to the sample format), through the rtl unit and the view's
/// 3×3 map, give back `a` within the quantization.
#[test]
fn abc_stencils_recover_linear_gradient_through_rtl() {
    let (s_bits, g) = (20u32, 8u32);
    let unit = unit(s_bits, g, 12, Quant::HalfEven);
    let lsb = (g as f64).exp2();
    let grad = DVec3::new(3.0, -2.0, 5.0);
    let c = 2000.0;
    let q = |x: f64| (x * lsb).round() as u32;
    for (dx, dy) in [(0.0, 0.0), (0.3, 0.7), (1.0, 0.4), (1.0, 1.0)] {
        let b = DVec3::new(dx, dy, 1.0);
        let f = |d: DVec3| q(c + grad.dot(d));
        let eu = DVec3::X;
        let ev = DVec3::Y;
        for m in Method::ALL {
            let st = Stencil::new(m, dx, dy);
            let d = match m {
                Method::N6 => {
                    let o = unit.eval6(&Abc6In {
                        um: f(-eu),
                        up: f(eu),
                        vm: f(-ev),
                        vp: f(ev),
                        rm: f(-b),
                        rp: f(b),
                    });
                    [o.du as f64 / lsb, o.dv as f64 / lsb, o.dr as f64 / lsb]
                }
                Method::N26 => {
                    let p: [u32; 27] = std::array::from_fn(|n| {
                        let (i, j, k) = (
                            (n % 3) as f64 - 1.0,
                            ((n / 3) % 3) as f64 - 1.0,
                            (n / 9) as f64 - 1.0,
                        );
                        f(i * eu + j * ev + k * b)
                    });
                    let o = unit.eval26(&Abc26In { p });
                    let s = lsb * 4.0;
                    [o.du as f64 / s, o.dv as f64 / s, o.dr as f64 / s]
                }
                Method::N10 => {
                    let w = |t: f64| (t * 4096.0).round() as u32;
                    let i = Abc10In {
                        rm: f(-b),
                        rp: f(b),
                        um: [f(-eu), f(-eu + b)],
                        up: [f(eu), f(eu - b)],
                        vm: [f(-ev), f(-ev + b)],
                        vp: [f(ev), f(ev - b)],
                        wu: w(st.t_u),
                        wv: w(st.t_v),
                    };
                    let o = unit.eval10(&i);
                    [o.du as f64 / lsb, o.dv as f64 / lsb, o.dr as f64 / lsb]
                }
            };
            let got = st.gradient_perm(d);
            assert!(
                (got - grad).length() < 0.05,
                "{m:?} dx={dx} dy={dy}: {got} vs {grad}"
            );
        }
    }
}

proptest! {
    /// The 10-neighbourhood's fast resampling equals the saturating
    /// requantization it replaces (no overflow is possible).
    #[test]
    fn abc_resample_fast_path_equals_requantize((s, g, w, q) in params(), a in any::<u32>(), b in any::<u32>(), wt in any::<u32>()) {
        let u = unit(s, g, w, q);
        prop_assert_eq!(u.resample([a, b], wt), u.resample_event([a, b], wt).0);
    }
}
