//! Cross-crate tests for cube3 (rtl vs golden, error bounds, vectors, HDL
//! simulation). The tests live in `tests/tests/`; this library holds the
//! shared testers they use.
#![deny(missing_docs)]

use cube3_rtl::fx::Quant;
use cube3_rtl::trilin::{Params, Trilin, TrilinIn};
use cube3_vectors::hdlsim::Sim;

/// Every TRILIN parameter set with `V ≤ vmax`, `W ≤ wmax`, `G ≤ gmax` and all
/// rounding modes (the same mode in every stage, plus two mixed sets).
pub fn small_trilin_params(vmax: u32, wmax: u32, gmax: u32) -> Vec<Params> {
    let mut out = Vec::new();
    for v in 1..=vmax {
        for w in 1..=wmax {
            for g in 0..=gmax {
                let mut qs: Vec<[Quant; 3]> = Quant::ALL.iter().map(|&q| [q; 3]).collect();
                qs.push([Quant::Trunc, Quant::HalfEven, Quant::HalfUp]);
                qs.push([Quant::HalfUp, Quant::Trunc, Quant::TowardZero]);
                for [z, x, y] in qs {
                    out.push(Params {
                        voxel_bits: v,
                        weight_bits: w,
                        guard_bits: g,
                        z_quant: z,
                        x_quant: x,
                        y_quant: y,
                    });
                }
            }
        }
    }
    out
}

/// Exact `rtl − exact` of every input by brute-force enumeration, in units
/// of `2^-(G+3W)`: returns (min, max). Only for `8V + 3W ≤ 24`.
pub fn trilin_brute_force_extremes(t: &Trilin) -> (i128, i128) {
    let p = t.params();
    let (v, w) = (p.voxel_bits, p.weight_bits);
    let bits = 8 * v + 3 * w;
    assert!(bits <= 24, "brute force over 2^{bits} inputs is too slow");
    let (mut lo, mut hi) = (i128::MAX, i128::MIN);
    for n in 0u64..(1 << bits) {
        let mut f = [0u32; 11];
        let mut rest = n;
        for k in (0..11).rev() {
            let width = if k >= 8 { w } else { v };
            f[k] = (rest & ((1 << width) - 1)) as u32;
            rest >>= width;
        }
        let e = cube3_vectors::bounds::trilin_error_scaled(t, &TrilinIn::from_fields(&f));
        lo = lo.min(e);
        hi = hi.max(e);
    }
    (lo, hi)
}

/// The simulators installed on this machine. Under `CI=true` a missing one
/// is a test failure (HDL tests must run in CI); elsewhere it is skipped with
/// a message.
pub fn available_sims() -> Vec<Sim> {
    let ci = std::env::var("CI").is_ok_and(|v| v == "true");
    Sim::ALL
        .into_iter()
        .filter(|s| {
            let ok = s.available();
            assert!(
                ok || !ci,
                "{} is not installed and CI=true: HDL tests must run in CI",
                s.name()
            );
            if !ok {
                eprintln!("SKIP {}: not installed", s.name());
            }
            ok
        })
        .collect()
}

/// The largest per-channel difference between the Sheared3D-f64 and True3D
/// base-plane images of `vol` seen in `view` with shading `sh` (the 45° tests:
/// with shear 1 and offset 0 they must agree to rounding).
pub fn sheared_true3d_worst(
    vol: &cube3_core::volume::Volume,
    view: &cube3_core::view::View,
    sh: &cube3_golden::render::Shading,
) -> f64 {
    use cube3_golden::render::{discrete, DiscreteModel, GoldenOptions};
    let (a, _) = discrete(
        vol,
        view,
        sh,
        DiscreteModel::Sheared3D,
        GoldenOptions::default(),
    );
    let (b, _) = discrete(
        vol,
        view,
        sh,
        DiscreteModel::True3D,
        GoldenOptions::default(),
    );
    a.iter()
        .zip(&b)
        .flat_map(|(p, q)| (0..3).map(move |k| (p[k] - q[k]).abs()))
        .fold(0.0, f64::max)
}
