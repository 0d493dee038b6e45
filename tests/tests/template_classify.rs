//! TEMPLATE and CLASSIFY against their f64 twins, within their stated bounds.

use cube3_core::scene::Transfer;
use cube3_rtl::classify::{Classify, Params as ClassifyParams};
use cube3_rtl::template::{Params, TemplateUnit};
use proptest::prelude::*;

proptest! {
    /// rtl template positions `X + o·ΔX + wx` against the f64 template's
    /// `dx·(s + o)` with the same (quantized) offset: within
    /// `(s + 1)·2^-(S+1) + 2^-W` voxels, as `cube3_rtl::template` states.
    #[test]
    fn template_within_bound_of_f64_twin(dx in 0.0f64..=1.0, dy in 0.0f64..=1.0, o in 0.0f64..1.0, n in 1usize..600, sb in 8u32..=20, w in 3u32..=12) {
        let t = TemplateUnit::new(Params { shear_bits: sb, weight_bits: w }).unwrap();
        let tp = t.eval(t.quantize_shear(dx), t.quantize_shear(dy), t.quantize_offset(o), n);
        let oq = tp.offset as f64 / (w as f64).exp2();
        // The f64 twin with the exact shears and the rtl's admissible offset.
        let omax = cube3_core::view::eq3_max_offset(dx, dy);
        prop_assume!(oq <= omax);
        let g = cube3_golden::template::eval(dx, dy, oq, n);
        let ws = (w as f64).exp2();
        for s in 0..n {
            let (a, b) = (tp.steps[s], tp.steps[s + 1]);
            let pos_u = a.x as f64 + oq * (b.x - a.x) as f64 + a.wx as f64 / ws;
            let pos_v = a.y as f64 + oq * (b.y - a.y) as f64 + a.wy as f64 / ws;
            let (gu, gv) = (g[s].x as f64 + oq * (g[s + 1].x - g[s].x) as f64 + g[s].wx, g[s].y as f64 + oq * (g[s + 1].y - g[s].y) as f64 + g[s].wy);
            let bound = (s as f64 + 1.0) * (-(sb as f64 + 1.0)).exp2() + 1.0 / ws + 1e-9;
            prop_assert!((pos_u - gu).abs() <= bound, "s={} u: {} vs {} (bound {})", s, pos_u, gu, bound);
            prop_assert!((pos_v - gv).abs() <= bound, "s={} v: {} vs {} (bound {})", s, pos_v, gv, bound);
        }
    }
}

/// Every table entry against the f64 transfer function at the sample's
/// exact density: within `slope·2^(S−G−L) + 2^-(A+1)`.
#[test]
fn classify_within_bound_of_transfer_function() {
    for (s_bits, g, l, a) in [
        (12u32, 4u32, 12u32, 12u32),
        (12, 4, 8, 12),
        (20, 4, 12, 10),
        (10, 2, 10, 15),
    ] {
        let max = ((1u64 << (s_bits - g)) - 1) as f64;
        let tf = Transfer::paper(max);
        // Steepest slope of the paper's ramp: 0.75 over 20/255 of the range.
        let slope = 0.75 / (20.0 * max / 255.0);
        let (t1, t2) = (tf.clone(), tf.clone());
        let c = Classify::new(
            ClassifyParams {
                sample_bits: s_bits,
                sample_frac: g,
                lut_bits: l,
                alpha_bits: a,
            },
            move |d| t1.alpha(d),
            move |d| t2.rgb(d),
        )
        .unwrap();
        let one = (a as f64).exp2();
        let step = (s_bits as f64 - g as f64 - l as f64).exp2().max(0.0);
        let bound = slope * step + 0.5 / one + 1e-12;
        let stride = 1u32 << s_bits.saturating_sub(16);
        for x in (0..1u32 << s_bits).step_by(stride as usize) {
            let d = x as f64 / (g as f64).exp2();
            let e = c.eval(x);
            assert!(
                (e[0] as f64 / one - tf.alpha(d)).abs() <= bound,
                "S={s_bits} L={l}: sample {x}: {} vs {}",
                e[0] as f64 / one,
                tf.alpha(d)
            );
            assert!(e[1] <= e[0] && e[0] <= 1 << a);
        }
    }
}

/// The 2D CLASSIFY table (density × gradient-magnitude bin, bins found from
/// `|g|²` by SHADE's comparator) against `α(d)·m(|g|)` with the continuous
/// ramp: within the 1D table's bound plus the ramp's slope times half a bin
/// (entries hold the ramp at the bin's midpoint); outside the ramp exact in
/// the magnitude.
#[test]
fn classify_2d_within_bound_of_modulated_transfer_function() {
    use cube3_core::scene::gradient_modulation;
    use cube3_rtl::shade::{Params as ShadeParams, Shade};
    let tf = Transfer::paper(255.0);
    let (lo, hi) = (2.0, 30.0);
    let m = 4;
    let edges = cube3_sim::mag_edges(lo, hi, m);
    let mids = cube3_sim::bin_values(&edges, [lo, hi]);
    let p = ClassifyParams {
        sample_bits: 12,
        sample_frac: 4,
        lut_bits: 12,
        alpha_bits: 12,
    };
    let (t1, t2) = (tf.clone(), tf.clone());
    let c = Classify::new_modulated(
        p,
        m,
        move |d| t1.alpha(d),
        move |d| t2.rgb(d),
        move |b| mids[b],
    )
    .unwrap();
    let shade = Shade::new(ShadeParams::new(13, 4, 12)).unwrap();
    let esq = shade.edges_sq(&edges);
    let gs = (shade.params().grad_frac as f64).exp2();
    let half_bin = 0.5 * (hi - lo) / ((1 << m) - 2) as f64;
    let slope = 1.0 / (hi - lo);
    let mut worst: f64 = 0.0;
    for sample in (0..4096u32).step_by(7) {
        for graw in (0..4000i64).step_by(13) {
            let q = (graw * graw) as u128;
            let e = c.eval_bin(sample, Shade::magnitude_bin(q, &esq));
            let d = sample as f64 / 16.0;
            let mag = graw as f64 / gs;
            let want = tf.alpha(d) * gradient_modulation([lo, hi], mag);
            let got = e[0] as f64 / 4096.0;
            let a_slope = 0.75 / 20.0; // the paper ramp: 0.75 over 20 density units
            let bound = a_slope * 1.0 / 16.0 + 0.5 / 4096.0 + 0.75 * slope * half_bin + 1e-12;
            let bound = if mag < lo || mag >= hi {
                a_slope / 16.0 + 0.5 / 4096.0 + 1e-12
            } else {
                bound
            };
            assert!(
                (got - want).abs() <= bound,
                "d {d} |g| {mag}: {got} vs {want}"
            );
            worst = worst.max((got - want).abs());
        }
    }
    assert!(worst > 0.0);
}
