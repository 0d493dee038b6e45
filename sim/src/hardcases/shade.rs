//! SHADE where its normalization is hardest: zero-gradient plateaus (no
//! normal: ambient only, in both models), the smallest non-zero gradients
//! (one ABC LSB: the bottom of the reciprocal-square-root table, where
//! direction errors are largest) and full-scale gradients (its top), each
//! against the f64 twin (`cube3_golden::shade`) within SHADE's stated
//! per-input bound (`Shade::bound_lsb`, docs/shade.md); on a plateau the
//! bound is the ambient term's: ½ LSB plus the quantized `ka`'s error times
//! the colour.

use super::{row, CaseRow};
use crate::SimError;
use cube3_core::gradient::{Method, Stencil};
use cube3_golden::shade as golden;
use cube3_rtl::shade::{Params, Phong, Shade};

/// Largest `|rtl − twin|` and largest bound over `inputs` at every
/// stencil, light and leaf of the sweep, output LSBs.
fn measure(s: &Shade, inputs: &[[i64; 3]]) -> Result<(f64, f64), SimError> {
    let p = *s.params();
    let ph = Phong {
        ambient: 0.2,
        diffuse: 0.7,
        specular: 0.3,
        shininess: 16,
    };
    let a = (p.alpha_bits as f64).exp2();
    let fd = (p.in_frac as f64).exp2();
    let (mut worst, mut bound) = (0.0f64, 0.0f64);
    for m in Method::ALL {
        for (ou, ov) in [(0.0, 0.0), (0.3, 0.7), (0.99, 0.01)] {
            let st = Stencil::new(m, ou, ov);
            let t = [0, 1, 2].map(|k| st.m.inverse().row(k).to_array());
            for (l, h) in [
                ([0.0, 0.0, 1.0], [0.0, 0.0, 1.0]),
                ([0.3, 0.4, 0.866], [0.1, 0.2, 0.97]),
                ([-0.6, 0.0, 0.8], [-0.32, 0.0, 0.95]),
            ] {
                let sv = s
                    .view(t, l, h, ph)
                    .map_err(|e| SimError::Other(e.to_string()))?;
                for leaf in [
                    [4096u32, 4096, 4096, 4096],
                    [4096, 4096, 0, 2048],
                    [1, 1, 0, 1],
                ] {
                    let leaf = leaf.map(|x| x.min(1 << p.alpha_bits));
                    for &d in inputs {
                        let out = s.eval(&sv, d, leaf).out;
                        let want = golden::shade(
                            golden::transform(&sv.t_f64, d.map(|x| x as f64 / fd)),
                            sv.l_f64,
                            sv.h_f64,
                            [ph.ambient, ph.diffuse, ph.specular],
                            ph.shininess,
                            leaf.map(|x| x as f64 / a),
                        );
                        // No gradient, no normal: both models give
                        // ambient · colour, the rtl with its quantized
                        // ambient and one rounding.
                        let b = if d == [0, 0, 0] {
                            let ka = (sv.k[0] as f64 - ph.ambient * a).abs();
                            [1, 2, 3].map(|k| 0.5 + ka * leaf[k] as f64 / a)
                        } else {
                            s.bound_lsb(&sv, d, leaf)
                        };
                        for k in 0..3 {
                            let e = (out[k + 1] as f64 - want[k + 1] * a).abs();
                            if e > b[k] {
                                // The input that breaks its own bound.
                                return Ok((e, b[k]));
                            }
                            worst = worst.max(e);
                            bound = bound.max(b[k]);
                        }
                    }
                }
            }
        }
    }
    Ok((worst, bound))
}

/// The three ends of SHADE's input range at the frame's default widths
/// (10-neighbourhood differences of 8-bit data with 4 guard bits).
pub(super) fn shade_ends() -> Result<Vec<CaseRow>, SimError> {
    let s = Shade::new(Params::new(13, 4, 12)).map_err(|e| SimError::Other(e.to_string()))?;
    let top = (1i64 << 12) - 1;
    let cases: [(&str, Vec<[i64; 3]>); 3] = [
        ("plateau: D = 0", vec![[0, 0, 0]]),
        (
            "one-LSB gradients (rsqrt table bottom)",
            vec![
                [1, 0, 0],
                [0, 1, 0],
                [0, 0, 1],
                [-1, 0, 0],
                [1, 1, 1],
                [-1, 1, -1],
            ],
        ),
        (
            "full-scale gradients (rsqrt table top)",
            vec![
                [top, 0, 0],
                [0, -top, 0],
                [0, 0, top],
                [top, top, top],
                [-top, top, -top],
                [top, -top / 3, top / 7],
            ],
        ),
    ];
    let mut out = Vec::new();
    for (name, inputs) in cases {
        let (w, b) = measure(&s, &inputs)?;
        out.push(row(name.into(), "SHADE / f64 twin", w, b, "LSB (2^-12)"));
    }
    Ok(out)
}
