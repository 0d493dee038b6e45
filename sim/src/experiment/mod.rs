//! The paper's §6 experiments.
//!
//! **§6.1 (Figures 12–13), [`interpolation_at`]:** the shaded scene rendered
//! by every model at one angle, and the relative Euclidean RGB errors of
//! Sheared3D (f64 and rtl) against VolRen and True3D.
//!
//! **§6.2 (Figures 14–15), [`gradients_at`]:** ABC gradients against the
//! analytic normal of a volume-sampled sphere.
//!
//! **Perspective (`docs/perspective.md`), [`persp`]:** divergence of the
//! discrete rays, the models' errors against perspective strength, the
//! base rays' density in the image, gradients on diverging rays.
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

use crate::FrameOptions;
use crate::RenderOptions;
use crate::{render, Model, SimError};
use cube3_core::gradient::{Method, Stencil};
use cube3_core::image::{error_measure, Rgb};
use cube3_core::scene::{Lighting, Scene, Transfer, VolumeSource};
use cube3_core::view::{tilt_then_spin, View};
use cube3_core::volume::Volume;
use cube3_golden::abc;
use cube3_golden::render::sheared_sample;
use cube3_golden::template;
use glam::DVec3;
use rayon::prelude::*;

mod files;
pub mod persp;
pub use files::*;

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
    /// The same errors with the rtl datapath: fixed-point TRILIN samples of
    /// the frame, the rtl ABC unit and SHADE's fixed-point transform, at the
    /// same surface points.
    pub rtl_err_deg: [f64; 3],
}

impl GradientRow {
    /// The CSV / table error columns after `angle`: geometric 6, 26, 10,
    /// slant-blind 6, 26, rtl 6, 26, 10 (degrees).
    pub fn values(&self) -> [f64; 8] {
        [
            self.err_deg[0],
            self.err_deg[1],
            self.err_deg[2],
            self.naive_deg[0],
            self.naive_deg[1],
            self.rtl_err_deg[0],
            self.rtl_err_deg[1],
            self.rtl_err_deg[2],
        ]
    }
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
                let [i, j, k] = cube3_core::gradient::n26_offset(n);
                smp(i, j, k, s)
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
    let rtl_err_deg = rtl_gradient_errors(vol, &view, centre, threshold);
    let hits: Vec<&[f64; 5]> = err.iter().filter(|e| e[0].is_finite()).collect();
    let mean = |k: usize| hits.iter().map(|e| e[k]).sum::<f64>() / hits.len().max(1) as f64;
    let row = GradientRow {
        angle,
        err_deg: [mean(0), mean(1), mean(2)],
        naive_deg: [mean(3), mean(4)],
        points: hits.len(),
        major: view.axes[2],
        rtl_err_deg,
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

/// The §6.1 scene: the volume spun by `angle` about its slice (z) axis —
/// the body axis of a CT head, the "vertical axis" once the volume is
/// tilted 70° about the horizontal axis ([`tilt_then_spin`]; our reading of
/// §6.1, the one under which the paper's zero Sheared3D–True3D error at 45°
/// holds) — the paper's opacity (0 below 80, a ramp to
/// 0.75 at 100, 0.75 above; scaled for 16-bit data), white, Phong-lit with
/// 10-neighbourhood gradients, the same for every model.
pub fn interpolation_scene(volume: VolumeSource, bits: u32, angle: f64, size: [usize; 2]) -> Scene {
    let mut s = Scene::builtin_default();
    s.volume = volume;
    s.rotate = tilt_then_spin(70.0, angle);
    s.size = size;
    s.transfer = Transfer::paper(((1u32 << bits) - 1) as f64);
    s.lighting = Some(Lighting::default());
    s.gradient_method = Method::N10;
    s.gradient_opacity = None;
    s
}

/// One angle of the §6.1 experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct InterpolationRow {
    /// Rotation about the vertical axis, degrees.
    pub angle: f64,
    /// Sheared3D-f64 against VolRen, % of the largest RGB distance.
    pub vs_volren_pct: f64,
    /// Sheared3D-f64 against True3D.
    pub vs_true3d_pct: f64,
    /// rtl against VolRen.
    pub rtl_vs_volren_pct: f64,
    /// rtl against True3D.
    pub rtl_vs_true3d_pct: f64,
    /// rtl against Sheared3D-f64 (the fixed-point error alone).
    pub rtl_vs_sheared_pct: f64,
    /// Milliseconds per frame of rtl, Sheared3D-f64, True3D, VolRen.
    pub ms: [f64; 4],
    /// The view's major-axis offset `o` (after the Eq. 3 reduction).
    pub offset: f64,
}

impl InterpolationRow {
    /// The CSV / table columns after `angle`: the five errors, the offset
    /// and the four times.
    pub fn values(&self) -> [f64; 10] {
        [
            self.vs_volren_pct,
            self.vs_true3d_pct,
            self.rtl_vs_volren_pct,
            self.rtl_vs_true3d_pct,
            self.rtl_vs_sheared_pct,
            self.offset,
            self.ms[0],
            self.ms[1],
            self.ms[2],
            self.ms[3],
        ]
    }
}

/// The images of one angle, in [`Model::ALL`] order.
pub type Images = [Rgb; 4];

/// Render `vol` at `angle` with every model and compare.
pub fn interpolation_at(
    vol: &Volume,
    volume: &VolumeSource,
    angle: f64,
    size: [usize; 2],
) -> Result<(InterpolationRow, Images), SimError> {
    let s = interpolation_scene(volume.clone(), vol.bits, angle, size);
    let mut imgs = Vec::new();
    let mut ms = [0.0; 4];
    for (k, m) in Model::ALL.into_iter().enumerate() {
        let r = render(&s, vol, m, &RenderOptions::default())?;
        ms[k] = r.report.seconds * 1e3;
        imgs.push(r.image);
    }
    let e = |a: usize, b: usize| -> Result<f64, SimError> {
        Ok(error_measure(&imgs[a], &imgs[b])?.pct_of_max)
    };
    // Model::ALL = rtl, sheared-f64, true3d, volren.
    let row = InterpolationRow {
        angle,
        vs_volren_pct: e(1, 3)?,
        vs_true3d_pct: e(1, 2)?,
        rtl_vs_volren_pct: e(0, 3)?,
        rtl_vs_true3d_pct: e(0, 2)?,
        rtl_vs_sheared_pct: e(0, 1)?,
        ms,
        offset: s.view_of(vol)?.offset,
    };
    let imgs: Images = imgs
        .try_into()
        .map_err(|_| SimError::Other("four models".into()))?;
    Ok((row, imgs))
}

/// The §6.1 headline beside the paper's statements.
pub fn interpolation_headline(rows: &[InterpolationRow]) -> String {
    let peak = rows
        .iter()
        .max_by(|a, b| a.vs_volren_pct.total_cmp(&b.vs_volren_pct));
    let max_t3d = rows.iter().map(|r| r.vs_true3d_pct).fold(0.0, f64::max);
    let at45 = rows.iter().find(|r| (r.angle - 45.0).abs() < 1e-9);
    let rtl_max = rows
        .iter()
        .map(|r| r.rtl_vs_sheared_pct)
        .fold(0.0, f64::max);
    match peak {
        None => "no angles".into(),
        Some(p) => format!(
            "Sheared3D vs VolRen: max {:.3} % at {}° (paper: below 1.3 %, peak at 45°); vs True3D: max {:.3} % (paper: below 0.3 %), at 45° {} (paper: 0); rtl vs Sheared3D-f64: max {:.4} %",
            p.vs_volren_pct,
            p.angle,
            max_t3d,
            at45.map(|r| format!("{:.2e} %", r.vs_true3d_pct)).unwrap_or_else(|| "not run".into()),
            rtl_max
        ),
    }
}

/// Mean angular error of each method with the rtl datapath: surface points
/// are the first rtl samples at or above `threshold` along each ray.
fn rtl_gradient_errors(vol: &Volume, view: &View, centre: DVec3, threshold: f64) -> [f64; 3] {
    let mut out = [0.0; 3];
    for (k, m) in Method::ALL.into_iter().enumerate() {
        let mut scene = Scene::builtin_default();
        scene.volume = VolumeSource::Sphere {
            dims: vol.dims,
            bits: vol.bits,
        };
        scene.lighting = Some(Lighting::default());
        scene.gradient_method = m;
        let p = crate::pipeline(&scene, vol, FrameOptions::default())
            .expect("default widths are valid");
        let gs = p.gradient().expect("a lit scene has a gradient stage");
        let gv = gs.setup(view);
        let g = p.trilin.params().guard_bits;
        let thr = (threshold * (g as f64).exp2()).ceil() as u32;
        let [wb, hb] = view.base_size();
        let nw = view.n[2];
        // Every sample of every ray (one frame), then the surface points.
        let picks: Vec<(usize, usize, usize)> = (0..hb)
            .flat_map(|j| (0..nw).flat_map(move |s| (0..wb).map(move |r| (j, s, r))))
            .collect();
        // In pick order: index (j·nw + s)·wb + r.
        let smp: Vec<u32> = p
            .capture_trilin(vol, view, &picks)
            .into_iter()
            .map(|x| x.1)
            .collect();
        let idx = |j: usize, s: usize, r: usize| (j * nw + s) * wb + r;
        let st = Stencil::new(m, view.dx, view.dy);
        let [u0, v0] = view.base_origin();
        let o = view.offset;
        let (mut sum, mut n) = (0.0, 0usize);
        for j in 0..hb {
            for r in 0..wb {
                let Some(s) = (1..nw - 1).find(|&s| smp[idx(j, s, r)] >= thr) else {
                    continue;
                };
                let at = |pl: usize, ss: i64, rr: i64| -> u32 {
                    let jj = j as i64 + pl as i64 - 1;
                    if jj < 0
                        || ss < 0
                        || rr < 0
                        || jj >= hb as i64
                        || ss >= nw as i64
                        || rr >= wb as i64
                    {
                        0
                    } else {
                        smp[idx(jj as usize, ss as usize, rr as usize)]
                    }
                };
                let d = gs.differences(&gv, at, s as i64, r as i64);
                let gq = gs.shade.gradient(&gv.sv, d);
                let gp = DVec3::new(gq[0] as f64, gq[1] as f64, gq[2] as f64);
                // Permuted frame to object space (the stencil's axis map).
                let go = st.gradient_object(view, (st.m * gp).to_array());
                let pos =
                    view.sample_point((u0 + r as i64) as f64, (v0 + j as i64) as f64, s as f64, o);
                let nrm = (pos - centre).normalize_or_zero();
                let e = if go.length() == 0.0 {
                    90.0
                } else {
                    (-go)
                        .normalize()
                        .dot(nrm)
                        .clamp(-1.0, 1.0)
                        .acos()
                        .to_degrees()
                };
                sum += e;
                n += 1;
            }
        }
        out[k] = sum / n.max(1) as f64;
    }
    out
}

/// The §6.2 headline beside the paper's statements.
pub fn gradients_headline(rows: &[GradientRow]) -> String {
    let n = rows.len().max(1) as f64;
    let mean = |f: &dyn Fn(&GradientRow) -> f64| rows.iter().map(f).sum::<f64>() / n;
    let m = [0, 1, 2].map(|k| mean(&|r: &GradientRow| r.err_deg[k]));
    let b = [0, 1].map(|k| mean(&|r: &GradientRow| r.naive_deg[k]));
    let rt = [0, 1, 2].map(|k| mean(&|r: &GradientRow| r.rtl_err_deg[k]));
    let best = ["6", "26", "10"][(0..3).min_by(|&a, &c| m[a].total_cmp(&m[c])).unwrap_or(0)];
    format!(
        "gradients, mean over angles (degrees): geometric 6 {:.2}, 26 {:.2}, 10 {:.2} (lowest: {best}); rtl 6 {:.2}, 26 {:.2}, 10 {:.2}; slant-blind 6 {:.2}, 26 {:.2} (paper: 10 clearly lowest; see docs/results.md for why the readings differ)",
        m[0], m[1], m[2], rt[0], rt[1], rt[2], b[0], b[1]
    )
}
