//! TRILIN against its twins: the exact Eq. 2 (integer) and the f64 golden
//! model; the error bound, its attainment, and the exhaustive search.

use cube3_golden::trilin as golden;
use cube3_rtl::fx::Quant;
use cube3_rtl::trilin::{Params, Trilin, TrilinIn};
use cube3_tests::{small_trilin_params, trilin_brute_force_extremes};
use cube3_vectors::bounds::{trilin_error_scaled, trilin_search_cost, trilin_worst_case};
use proptest::prelude::*;

/// Largest search cost the exhaustive tests take (smaller in debug builds).
const SEARCH_LIMIT: u128 = if cfg!(debug_assertions) {
    1 << 22
} else {
    1 << 27
};
/// Largest brute-force input space, in bits.
const BRUTE_BITS: u32 = if cfg!(debug_assertions) { 19 } else { 22 };

fn quant() -> impl Strategy<Value = Quant> {
    prop_oneof![
        Just(Quant::Trunc),
        Just(Quant::TowardZero),
        Just(Quant::HalfUp),
        Just(Quant::HalfEven)
    ]
}

/// Any valid parameter set.
fn params() -> impl Strategy<Value = Params> {
    (1u32..=32, 1u32..=24, quant(), quant(), quant()).prop_flat_map(|(v, w, z, x, y)| {
        (0u32..=24.min(32 - v)).prop_map(move |g| Params {
            voxel_bits: v,
            weight_bits: w,
            guard_bits: g,
            z_quant: z,
            x_quant: x,
            y_quant: y,
        })
    })
}

/// A field value biased toward the extremes of a `bits`-wide port.
fn field(bits: u32, r: u64, sel: u8) -> u32 {
    let max = ((1u64 << bits) - 1) as u32;
    match sel % 8 {
        0 => 0,
        1 => max,
        2 => 1.min(max),
        3 => max.saturating_sub(1),
        4 => 1 << (bits - 1),
        _ => (r & max as u64) as u32,
    }
}

fn input(p: &Params, raw: &[(u64, u8); 11]) -> TrilinIn {
    let mut f = [0u32; 11];
    for (k, &(r, s)) in raw.iter().enumerate() {
        f[k] = field(if k < 8 { p.voxel_bits } else { p.weight_bits }, r, s);
    }
    TrilinIn::from_fields(&f)
}

/// The shared tester: one input at one parameter set, against both twins.
fn trilin_tester(p: Params, i: TrilinIn) -> Result<(), TestCaseError> {
    let t = Trilin::new(p).expect("valid params");
    let s = t.eval(&i).sample;
    // Exact error, in LSB.
    let e = trilin_error_scaled(&t, &i) as f64 / ((3 * p.weight_bits) as f64).exp2();
    let (lo, hi) = t.error_interval_lsb();
    prop_assert!(
        e >= lo - 1e-12 && e <= hi + 1e-12,
        "trilin {}: inputs {:x?}: rtl sample {:#x}, rtl - exact = {} LSB outside [{}, {}]",
        p.tag(),
        i.to_fields(),
        s,
        e,
        lo,
        hi
    );
    // The f64 golden twin agrees within the bound (plus f64 rounding).
    let scale = (p.weight_bits as f64).exp2();
    let g = golden::eval(
        &i.voxels().map(|v| v as f64),
        i.wz as f64 / scale,
        i.wx as f64 / scale,
        i.wy as f64 / scale,
    );
    let rtl = s as f64 / (p.guard_bits as f64).exp2();
    let tol = t.bound_lsb() / (p.guard_bits as f64).exp2() + 1e-9 * g.abs().max(1.0);
    prop_assert!(
        (rtl - g).abs() <= tol,
        "trilin {}: inputs {:x?}: rtl {} golden {} diff {} > {}",
        p.tag(),
        i.to_fields(),
        rtl,
        g,
        rtl - g,
        tol
    );
    // The sample lies between the smallest and largest voxel (no overflow).
    let vs = i.voxels();
    let (mn, mx) = (
        *vs.iter().min().unwrap() as u64,
        *vs.iter().max().unwrap() as u64,
    );
    prop_assert!((s as u64) >= mn << p.guard_bits && (s as u64) <= mx << p.guard_bits);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(if cfg!(debug_assertions) { 2000 } else { 20000 }))]

    #[test]
    fn trilin_bound_holds_any_params_biased_inputs(p in params(), raw in any::<[(u64, u8); 11]>()) {
        trilin_tester(p, input(&p, &raw))?;
    }

    #[test]
    fn trilin_bound_holds_default_params_uniform_inputs(raw in any::<[u64; 11]>()) {
        let p = Params::default();
        let raw = raw.map(|r| (r, 7u8));
        trilin_tester(p, input(&p, &raw))?;
    }
}

#[test]
fn trilin_search_matches_brute_force() {
    let mut checked = 0;
    for p in small_trilin_params(2, 4, 3) {
        if 8 * p.voxel_bits + 3 * p.weight_bits > BRUTE_BITS {
            continue;
        }
        let t = Trilin::new(p).unwrap();
        let wc = trilin_worst_case(&t);
        let (lo, hi) = trilin_brute_force_extremes(&t);
        let unit = ((3 * p.weight_bits) as f64).exp2();
        assert_eq!(wc.max_err_lsb, hi as f64 / unit, "{}: max", p.tag());
        assert_eq!(wc.min_err_lsb, lo as f64 / unit, "{}: min", p.tag());
        checked += 1;
    }
    assert!(checked >= 60, "only {checked} parameter sets brute-forced");
}

/// Exhaustive worst case never exceeds the bound, and is attained wherever
/// docs/trilin.md says it is: V ≥ 2 with trunc, toward-zero or half-up in
/// every stage; half-even from V ≥ 3 and W ≥ 2.
#[test]
fn trilin_bound_sound_and_attained_small_widths() {
    let mut attained = 0;
    let mut searched = 0;
    for p in small_trilin_params(4, 3, 4) {
        if trilin_search_cost(&p) > SEARCH_LIMIT {
            continue;
        }
        let t = Trilin::new(p).unwrap();
        let wc = trilin_worst_case(&t);
        let (lo, hi) = t.error_interval_lsb();
        searched += 1;
        assert!(
            wc.max_err_lsb <= hi && wc.min_err_lsb >= lo,
            "{}: worst [{}, {}] outside bound [{lo}, {hi}]",
            p.tag(),
            wc.min_err_lsb,
            wc.max_err_lsb
        );
        let uniform = p.z_quant == p.x_quant && p.x_quant == p.y_quant;
        let must_attain = uniform
            && p.voxel_bits >= 2
            && match p.z_quant {
                Quant::HalfEven => p.voxel_bits >= 3 && p.weight_bits >= 2,
                _ => true,
            };
        if must_attain {
            assert_eq!(
                wc.max_abs_lsb(),
                t.bound_lsb(),
                "{}: bound {} not attained (worst {})",
                p.tag(),
                t.bound_lsb(),
                wc.max_abs_lsb()
            );
            attained += 1;
        }
    }
    println!(
        "{searched} parameter sets searched exhaustively, {attained} attain the bound exactly"
    );
    assert!(
        attained >= 100,
        "only {attained} parameter sets checked for attainment"
    );
}

#[test]
fn trilin_default_bound_attained_by_corner_vector() {
    // At the defaults the search is too large, but the three-ties input of
    // the corner class attains the +1.5 LSB bound: every stage rounds a tie up.
    let t = Trilin::new(Params::default()).unwrap();
    let corners = cube3_vectors::trilin::corner_cases(&t);
    let worst = corners
        .iter()
        .map(|i| trilin_error_scaled(&t, i))
        .max()
        .unwrap();
    assert_eq!(worst as f64 / 2f64.powi(24), 1.5);
}
