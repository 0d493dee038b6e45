//! The paper's §6.2 experiment (Figures 14–15): ABC gradients against the
//! analytic normal of a volume-sampled sphere.
//!
//! For each angle (rotation about the vertical axis, 0..90 step 5), every
//! ray of the base plane is marched with Sheared3D-f64 samples until the
//! first sample at or above the threshold (the surface point). There the
//! 6-, 26- and 10-neighbourhood differences are formed from the
//! neighbouring interpolated samples (`cube3_golden::abc`), mapped to an
//! object-space gradient (`cube3_core::gradient::Stencil`), and compared with
//! the sphere's normal at that sample's position: the angle between `−g`
//! (density grows inwards) and `p − c`. Errors are averaged over all surface
//! points.

use cube3_core::gradient::{Method, Stencil};
use cube3_core::view::View;
use cube3_core::volume::Volume;
use cube3_golden::abc;
use cube3_golden::render::sheared_sample;
use cube3_golden::template;
use glam::DVec3;
use rayon::prelude::*;

/// One angle's result.
#[derive(Debug, Clone, PartialEq)]
pub struct GradientRow {
    /// Rotation about the vertical axis, degrees.
    pub angle: f64,
    /// Mean angular error in degrees of the 6-, 26- and 10-neighbourhood.
    pub err_deg: [f64; 3],
    /// The same for the slant-blind readings of 6 and 26 (differences taken
    /// as axis components, [`Stencil::naive`]).
    pub naive_deg: [f64; 2],
    /// Surface points found.
    pub points: usize,
    /// The major (base-plane) axis: 0 x, 1 y, 2 z.
    pub major: usize,
}

/// Per-ray errors of one angle on the base plane (NaN where a ray has no
/// surface point), for Figure 14's maps.
#[derive(Debug, Clone)]
pub struct ErrorMap {
    /// Base-plane size.
    pub size: [usize; 2],
    /// Errors `[6, 26, 10, 6 naive, 26 naive]` per ray, row-major.
    pub err: Vec<[f64; 5]>,
}

/// Run the experiment at one angle.
pub fn gradients_at(
    vol: &Volume,
    centre: DVec3,
    threshold: f64,
    angle: f64,
) -> (GradientRow, ErrorMap) {
    let view = View::new([0.0, angle, 0.0], vol.dims).expect("finite angle");
    let o = view.offset;
    let nw = view.n[2] as i64;
    let tp = template::eval(view.dx, view.dy, o, view.n[2]);
    let stencils = Method::ALL.map(|m| Stencil::new(m, view.dx, view.dy));
    let [wb, hb] = view.base_size();
    let [u0, v0] = view.base_origin();
    let naive = [Stencil::naive(Method::N6), Stencil::naive(Method::N26)];
    let err: Vec<[f64; 5]> = (0..wb * hb)
        .into_par_iter()
        .map(|k| {
            let (bu, bv) = (u0 + (k % wb) as i64, v0 + (k / wb) as i64);
            let smp = |di: i64, dj: i64, ds: i64, s: i64| {
                sheared_sample(vol, &view, &tp, o, bu + di, bv + dj, s + ds)
            };
            let hit = (1..nw - 1).find(|&s| smp(0, 0, 0, s) >= threshold);
            let Some(s) = hit else { return [f64::NAN; 5] };
            let p: [f64; 27] = std::array::from_fn(|n| {
                smp(
                    (n % 3) as i64 - 1,
                    ((n / 3) % 3) as i64 - 1,
                    (n / 9) as i64 - 1,
                    s,
                )
            });
            let at = |i: i64, j: i64, kk: i64| p[((i + 1) + 3 * (j + 1) + 9 * (kk + 1)) as usize];
            let d6 = abc::eval6(
                at(-1, 0, 0),
                at(1, 0, 0),
                at(0, -1, 0),
                at(0, 1, 0),
                at(0, 0, -1),
                at(0, 0, 1),
            );
            let d26 = abc::eval26(&p);
            let st10 = &stencils[2];
            let d10 = abc::eval10(
                at(0, 0, -1),
                at(0, 0, 1),
                [at(-1, 0, 0), at(-1, 0, 1)],
                [at(1, 0, 0), at(1, 0, -1)],
                [at(0, -1, 0), at(0, -1, 1)],
                [at(0, 1, 0), at(0, 1, -1)],
                st10.t_u,
                st10.t_v,
            );
            let pos = view.sample_point(bu as f64, bv as f64, s as f64, o);
            let n = (pos - centre).normalize_or_zero();
            let e = |st: &Stencil, d: [f64; 3]| {
                let g = -st.gradient_object(&view, d);
                if g.length() == 0.0 || n.length() == 0.0 {
                    90.0
                } else {
                    g.normalize().dot(n).clamp(-1.0, 1.0).acos().to_degrees()
                }
            };
            [
                e(&stencils[0], d6),
                e(&stencils[1], d26),
                e(&stencils[2], d10),
                e(&naive[0], d6),
                e(&naive[1], d26),
            ]
        })
        .collect();
    let hits: Vec<&[f64; 5]> = err.iter().filter(|e| e[0].is_finite()).collect();
    let mean = |k: usize| hits.iter().map(|e| e[k]).sum::<f64>() / hits.len().max(1) as f64;
    let row = GradientRow {
        angle,
        err_deg: [mean(0), mean(1), mean(2)],
        naive_deg: [mean(3), mean(4)],
        points: hits.len(),
        major: view.axes[2],
    };
    (
        row,
        ErrorMap {
            size: [wb, hb],
            err,
        },
    )
}

/// Figure 14's four bands: `< 8.5°`, `< 20°`, `< 31.5°`, above.
pub fn band(e: f64) -> usize {
    if e < 8.5 {
        0
    } else if e < 20.0 {
        1
    } else if e < 31.5 {
        2
    } else {
        3
    }
}
