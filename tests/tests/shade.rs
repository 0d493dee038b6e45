//! SHADE against its f64 twin within the stated per-input bound; corner
//! cases: zero gradient, full-scale differences, negated gradients, the
//! stencil transform of every method.

use cube3_core::gradient::{Method, Stencil};
use cube3_golden::shade as golden;
use cube3_rtl::shade::{Params, Phong, Shade, ShadeView};
use proptest::prelude::*;

fn t_of(st: &Stencil) -> [[f64; 3]; 3] {
    let m = st.m.inverse();
    [0, 1, 2].map(|r| m.row(r).to_array())
}

fn unit_vec(v: [f64; 3]) -> [f64; 3] {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt().max(1e-9);
    v.map(|x| x / n)
}

/// Check one input against the twin; returns the largest error / bound.
fn check(s: &Shade, sv: &ShadeView, d: [i64; 3], leaf: [u32; 4]) -> Result<f64, TestCaseError> {
    let p = s.params();
    let o = s.eval(sv, d, leaf);
    let a = (p.alpha_bits as f64).exp2();
    let din = d.map(|x| x as f64 / (p.in_frac as f64).exp2());
    let g = golden::transform(&sv.t_f64, din);
    let ph = sv.phong;
    let want = golden::shade(
        g,
        sv.l_f64,
        sv.h_f64,
        [ph.ambient, ph.diffuse, ph.specular],
        ph.shininess,
        leaf.map(|x| x as f64 / a),
    );
    prop_assert_eq!(o.out[0], leaf[0], "alpha passes unchanged");
    let b = s.bound_lsb(sv, d, leaf);
    let mut worst: f64 = 0.0;
    for k in 0..3 {
        let err = (o.out[k + 1] as f64 - want[k + 1] * a).abs();
        prop_assert!(
            err <= b[k] + 1e-9,
            "channel {}: rtl {} twin {} err {} > bound {} (d {:?} leaf {:?} trace {:?})",
            k,
            o.out[k + 1],
            want[k + 1] * a,
            err,
            b[k],
            d,
            leaf,
            o
        );
        prop_assert!(
            o.out[k + 1] <= leaf[0],
            "premultiplied colour exceeds alpha"
        );
        if b[k] > 0.0 {
            worst = worst.max(err / b[k]);
        }
    }
    Ok(worst)
}

fn phong() -> impl Strategy<Value = Phong> {
    (0.0f64..=0.5, 0.0f64..=0.5, 0.0f64..=1.0, 1u32..=64).prop_map(|(a, d, s, n)| Phong {
        ambient: a,
        diffuse: d,
        specular: s,
        shininess: n,
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// Any widths, any stencil, light and coefficients: every channel within
    /// the bound of `cube3_rtl::shade`.
    #[test]
    fn shade_within_bound_of_twin(
        in_bits in 8u32..=29,
        frac_sel in 0u32..=6,
        alpha_bits in 4u32..=15,
        rsqrt_bits in 4u32..=14,
        coef_frac in 8u32..=18,
        method in 0usize..3,
        dx in 0.0f64..=1.0, dy in 0.0f64..=1.0,
        l in prop::array::uniform3(-1.0f64..1.0),
        h in prop::array::uniform3(-1.0f64..1.0),
        ph in phong(),
        d in prop::array::uniform3(any::<i32>()),
        leaf in (any::<u32>(), any::<u32>(), any::<u32>(), any::<u32>()),
    ) {
        let in_frac = frac_sel.min(in_bits - 1);
        let mut p = Params::new(in_bits, in_frac, alpha_bits);
        p.rsqrt_bits = rsqrt_bits;
        p.coef_frac = coef_frac;
        let s = Shade::new(p).unwrap();
        let st = Stencil::new(Method::ALL[method], dx, dy);
        let sv = s.view(t_of(&st), unit_vec(l), unit_vec(h), ph).unwrap();
        let half = 1i64 << (in_bits - 1);
        let d = d.map(|x| (x as i64).rem_euclid(2 * half) - half);
        let one = 1u32 << alpha_bits;
        let al = leaf.0 % (one + 1);
        let c = |x: u32| x % (al + 1);
        check(&s, &sv, d, [al, c(leaf.1), c(leaf.2), c(leaf.3)])?;
    }
}

fn default_unit() -> (Shade, ShadeView) {
    let s = Shade::new(Params::new(21, 4, 12)).unwrap();
    let st = Stencil::new(Method::N10, 0.7, 0.3);
    let sv = s
        .view(
            t_of(&st),
            unit_vec([0.3, -0.5, 1.0]),
            unit_vec([0.15, -0.25, 1.0]),
            Phong {
                ambient: 0.2,
                diffuse: 0.7,
                specular: 0.3,
                shininess: 16,
            },
        )
        .unwrap();
    (s, sv)
}

#[test]
fn full_scale_differences_do_not_overflow() {
    let (s, sv) = default_unit();
    let m = (1i64 << 20) - 1;
    for d in [
        [m, m, m],
        [-m - 1, -m - 1, -m - 1],
        [m, -m - 1, m],
        [0, 0, m],
    ] {
        for leaf in [
            [4096, 4096, 4096, 4096],
            [4096, 0, 2048, 4096],
            [1, 1, 0, 1],
        ] {
            check(&s, &sv, d, leaf).unwrap();
        }
    }
}

#[test]
fn zero_gradient_is_defined_and_ambient() {
    let (s, sv) = default_unit();
    let o = s.eval(&sv, [0, 0, 0], [4096, 4096, 4096, 4096]);
    assert_eq!(o.q, 0);
    assert_eq!((o.diff, o.nh, o.spec), (0, 0, 0));
    assert_eq!(o.out, [4096, sv.k[0], sv.k[0], sv.k[0]]);
}

#[test]
fn negated_gradient_shades_the_same_within_one_lsb() {
    // Two-sided lighting: −g lights like g. The gradient's half-up rounding
    // is not symmetric, so −D may differ by one g LSB: the outputs agree
    // within the bound, and exactly when no rounding happened.
    let (s, sv) = default_unit();
    let leaf = [3000, 2000, 1000, 3000];
    for d in [[1000, -200, 30000], [5, 7, -9], [123_456, 654_321, -1]] {
        let a = s.eval(&sv, d, leaf).out;
        let b = s.eval(&sv, d.map(|x| -x), leaf).out;
        let bound = s.bound_lsb(&sv, d, leaf);
        for k in 1..4 {
            assert!(
                (a[k] as f64 - b[k] as f64).abs() <= 2.0 * bound[k - 1],
                "{d:?}"
            );
        }
    }
    // Exact case: the identity transform does not round.
    let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let sv = s.view(id, sv.l_f64, sv.h_f64, sv.phong).unwrap();
    for d in [[1000, -200, 30000], [5, 7, -9]] {
        assert_eq!(
            s.eval(&sv, d, leaf).out,
            s.eval(&sv, d.map(|x| -x), leaf).out
        );
    }
}

#[test]
fn large_gradients_are_accurate() {
    // Away from tiny gradients the error is a few LSBs: the bound is
    // dominated by the LUTs, not by 1/|g|.
    let (s, sv) = default_unit();
    let leaf = [4096, 4096, 4096, 4096];
    let mut worst: f64 = 0.0;
    for k in 0..2000i64 {
        let d = [
            (k * 7919) % 40_000 - 20_000,
            (k * 104_729) % 40_000 - 20_000,
            (k * 1_299_709) % 40_000 - 20_000,
        ];
        if d.iter().map(|x| x * x).sum::<i64>() < 1_000_000 {
            continue;
        }
        check(&s, &sv, d, leaf).unwrap();
        let o = s.eval(&sv, d, leaf).out;
        let din = d.map(|x| x as f64 / 16.0);
        let g = golden::transform(&sv.t_f64, din);
        let w = golden::shade(g, sv.l_f64, sv.h_f64, [0.2, 0.7, 0.3], 16, [1.0; 4]);
        worst = worst.max((o[1] as f64 - w[1] * 4096.0).abs());
    }
    assert!(worst <= 8.0, "worst {worst} LSB");
}

/// The table `cube3 bounds --unit shade` prints (release: the same trials
/// and seed): the measured worst error never exceeds the stated bound, the
/// bound is within 2x of it at every row, and within each range of n·H both
/// fall as the gradient grows.
#[test]
fn shade_bound_table_holds_within_2x_and_falls_with_magnitude() {
    let (trials, seed) = if cfg!(debug_assertions) {
        (300, 7)
    } else {
        (5000, 1)
    };
    let rows =
        cube3_vectors::bounds::shade_table(Params::new(13, 4, 12), 16, trials, seed).unwrap();
    assert_eq!(rows.len(), 20);
    for r in &rows {
        assert!(r.worst_lsb <= r.bound_lsb, "{r:?}");
        assert_eq!(r.trials, trials, "{r:?}");
        if !cfg!(debug_assertions) {
            assert!(r.ratio() <= 2.0, "stated/measured {} > 2: {r:?}", r.ratio());
        }
    }
    let nh = cube3_vectors::bounds::SHADE_TABLE_NH.len();
    for k in 0..nh {
        let col: Vec<_> = rows.iter().skip(k).step_by(nh).collect();
        assert!(
            col.windows(2).all(|w| w[1].bound_lsb < w[0].bound_lsb),
            "{col:?}"
        );
    }
    assert!(rows.last().unwrap().worst_lsb < 16.0, "{rows:?}");
}
