//! `cube3 experiment perspective`: the paper's perspective claims measured
//! (§2–4, Fig. 7; `docs/perspective.md`) — ray divergence against the eye
//! distance, the models' errors against perspective strength, how densely
//! base-plane rays sample the image, and gradients on diverging rays.

use super::*;
use cube3_core::perspective::{Perspective, Region};
use cube3_golden::render::{PerspSampler, Rays};
use cube3_rtl::persp_template::PerspTemplateUnit;

/// The eye's distance from the centre of an `n`³ volume on an axis view for
/// which the base plane is `d` in front of the eye.
pub fn axis_eye_distance(n: usize, d: f64) -> f64 {
    d + (n as f64 - 1.0) / 2.0
}

/// The largest distance (voxels) between adjacent discrete rays of the
/// rtl template (default widths) at the back slice of an `n`³ volume
/// viewed along an axis with the eye `d` in front of the base plane, over
/// the rays inside the volume there.
pub fn divergence(n: usize, d: f64) -> Result<i64, SimError> {
    let p = Perspective::new([0.0; 3], [n; 3], axis_eye_distance(n, d))?;
    let reg = &p.regions[0];
    let pu = PerspTemplateUnit::new(Default::default())?;
    let (su, _) = reg.slopes();
    let su: Vec<i64> = su.iter().map(|&a| pu.quantize_slope(a)).collect();
    let o = pu.admissible_offset(
        pu.quantize_offset(reg.view.offset),
        su.iter().map(|a| a.unsigned_abs()).max().unwrap_or(0),
    );
    let s = n - 1;
    let col = |r: usize| reg.origin[0] + r as i64 + pu.step(su[r], 0, o, s) as i64;
    Ok((0..su.len() - 1)
        .filter(|&r| col(r) >= 0 && col(r + 1) < n as i64)
        .map(|r| col(r + 1) - col(r))
        .max()
        .unwrap_or(0))
}

/// One perspective strength of the error experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct PerspRow {
    /// Back/front ray spacing of the main region (1: parallel).
    pub rho: f64,
    /// The eye distance (∞ for `rho` = 1).
    pub eye_distance: f64,
    /// Full angle the bounding sphere subtends at the eye, degrees.
    pub fov_deg: f64,
    /// rtl against Sheared3D-f64, % of the largest RGB distance.
    pub rtl_vs_sheared_pct: f64,
    /// Sheared3D-f64 against True3D.
    pub sheared_vs_true3d_pct: f64,
    /// Sheared3D-f64 against VolRen.
    pub sheared_vs_volren_pct: f64,
    /// True3D against VolRen.
    pub true3d_vs_volren_pct: f64,
}

/// The §6.1 scene (phantom, 70° tilt, spun by `spin`) at back/front
/// spacing `rho` ( 1: parallel), rendered by all four models.
pub fn perspective_at(
    vol: &Volume,
    volume: &VolumeSource,
    spin: f64,
    rho: f64,
    size: [usize; 2],
) -> Result<PerspRow, SimError> {
    let mut s = interpolation_scene(volume.clone(), vol.bits, spin, size);
    let view = View::new(s.rotate, vol.dims)?;
    let (l, fov) = if rho <= 1.0 {
        (f64::INFINITY, 0.0)
    } else {
        let l = Perspective::eye_distance_for_ratio(&view, rho);
        let r = view.diagonal() / 2.0;
        (l, 2.0 * (r / l).asin().to_degrees())
    };
    s.eye_distance = l.is_finite().then_some(l);
    let mut imgs = Vec::new();
    for m in Model::ALL {
        imgs.push(render(&s, vol, m, &RenderOptions::default())?.image);
    }
    let e = |a: usize, b: usize| -> Result<f64, SimError> {
        Ok(error_measure(&imgs[a], &imgs[b])?.pct_of_max)
    };
    Ok(PerspRow {
        rho,
        eye_distance: l,
        fov_deg: fov,
        rtl_vs_sheared_pct: e(0, 1)?,
        sheared_vs_true3d_pct: e(1, 2)?,
        sheared_vs_volren_pct: e(1, 3)?,
        true3d_vs_volren_pct: e(2, 3)?,
    })
}

/// How densely a perspective view's base-plane rays sample its image.
#[derive(Debug, Clone, PartialEq)]
pub struct SamplingRow {
    /// Zoom.
    pub zoom: f64,
    /// Full angle of the image's smaller side at the eye, degrees.
    pub fov_deg: f64,
    /// Image distance (pixels) between adjacent base-plane rays over the
    /// pixels the volume covers: smallest, median, largest.
    pub spacing_px: [f64; 3],
    /// Share of those pixels farther than one pixel from their nearest
    /// rays (undersampled: Fig. 7b).
    pub undersampled: f64,
}

/// Ray spacing in the image for the scene's view at eye distance `l`
/// and `zoom`: for every pixel whose ray meets the volume, the image
/// distance between its region's adjacent base rays there (the warp's
/// local scale).
pub fn sampling_at(
    dims: [usize; 3],
    rotate: [f64; 3],
    l: f64,
    size: [usize; 2],
    zoom: f64,
) -> Result<SamplingRow, SimError> {
    let p = Perspective::new(rotate, dims, l)?;
    let mut sp = Vec::new();
    let hi = DVec3::new(
        dims[0] as f64 - 1.0,
        dims[1] as f64 - 1.0,
        dims[2] as f64 - 1.0,
    );
    for y in 0..size[1] {
        for x in 0..size[0] {
            let d = p.pixel_ray(x as f64, y as f64, size, zoom);
            let inv = d.recip();
            let (t0, t1) = ((DVec3::ZERO - p.eye) * inv, (hi - p.eye) * inv);
            if t0.min(t1).max_element() >= t0.max(t1).min_element() {
                continue;
            }
            let Some((ri, [i, j])) = p.base_coords(d) else {
                continue;
            };
            let r: &Region = &p.regions[ri];
            let at = |di: f64, dj: f64| {
                let b = [r.origin[0] as f64 + i + di, r.origin[1] as f64 + j + dj];
                p.project(r.view.to_object(DVec3::new(b[0], b[1], 0.0)), size, zoom)
            };
            if let (Some(a), Some(bu), Some(bv)) = (at(0.0, 0.0), at(1.0, 0.0), at(0.0, 1.0)) {
                let du = (bu[0] - a[0]).hypot(bu[1] - a[1]);
                let dv = (bv[0] - a[0]).hypot(bv[1] - a[1]);
                sp.push(du.max(dv));
            }
        }
    }
    sp.sort_by(f64::total_cmp);
    let q = |f: f64| {
        sp.get(((sp.len() as f64 - 1.0) * f).round() as usize)
            .copied()
            .unwrap_or(f64::NAN)
    };
    let under = sp.iter().filter(|&&x| x > 1.0).count() as f64 / sp.len().max(1) as f64;
    let f = p.focal(size, zoom);
    Ok(SamplingRow {
        zoom,
        fov_deg: 2.0
            * ((size[0].min(size[1]) as f64 / 2.0) / f)
                .atan()
                .to_degrees(),
        spacing_px: [q(0.0), q(0.5), q(1.0)],
        undersampled: under,
    })
}

/// Gradients on diverging rays: the mean angular error (degrees) of the
/// 6-, 26- and 10-neighbourhoods on a sphere, with the paper's constant
/// stencil and with a per-slice correction (`du, dv` divided by the
/// spacing `k(s) = (D + s + o)/D` of adjacent rays at the sample).
#[derive(Debug, Clone, PartialEq)]
pub struct PerspGradientRow {
    /// Back/front spacing of the main region.
    pub rho: f64,
    /// Constant stencil: `[6, 26, 10]`.
    pub constant_deg: [f64; 3],
    /// Per-slice corrected: `[6, 26, 10]`.
    pub corrected_deg: [f64; 3],
    /// Surface points.
    pub points: usize,
}

/// The sphere experiment (§6.2) at back/front spacing `rho`, view
/// `[0, angle, 0]`: surface points are the first Sheared3D-f64 samples at
/// or above `threshold` along each region's rays (within `|a| ≤ 1`).
pub fn persp_gradients_at(
    vol: &Volume,
    centre: DVec3,
    threshold: f64,
    angle: f64,
    rho: f64,
) -> Result<PerspGradientRow, SimError> {
    let view = View::new([0.0, angle, 0.0], vol.dims)?;
    let l = if rho <= 1.0 {
        1e7
    } else {
        Perspective::eye_distance_for_ratio(&view, rho)
    };
    let p = Perspective::new([0.0, angle, 0.0], vol.dims, l)?;
    let mut errs: Vec<[f64; 6]> = Vec::new();
    for reg in &p.regions {
        let rays = Rays::exact(reg);
        let ps = PerspSampler::new(vol, reg, &rays);
        let stencils = Method::ALL.map(|m| Stencil::new(m, reg.view.dx, reg.view.dy));
        let (su, sv) = reg.slopes();
        let [wb, hb] = reg.size;
        let nw = reg.view.n[2] as i64;
        let d = reg.depth();
        let e: Vec<[f64; 6]> = (0..wb * hb)
            .into_par_iter()
            .filter_map(|k| {
                let (i, j) = ((k % wb) as i64, (k / wb) as i64);
                if su[i as usize].abs() > 1.0 || sv[j as usize].abs() > 1.0 {
                    return None;
                }
                let s = (1..nw - 1).find(|&s| ps.sheared(i, j, s) >= threshold)?;
                let smp = |di: i64, dj: i64, ds: i64| ps.sheared(i + di, j + dj, s + ds);
                let n = (ps.point(i as usize, j as usize, s as usize) - centre).normalize_or_zero();
                let k_s = (d + s as f64 + rays.o) / d;
                let mut out = [0.0; 6];
                for (m, st) in stencils.iter().enumerate() {
                    let dd = cube3_golden::render::stencil_differences(st.method, st, smp);
                    for (c, scale) in [(0usize, 1.0), (1, 1.0 / k_s)] {
                        let g =
                            -st.gradient_object(&reg.view, [dd[0] * scale, dd[1] * scale, dd[2]]);
                        out[3 * c + m] = if g.length() == 0.0 || n.length() == 0.0 {
                            90.0
                        } else {
                            g.normalize().dot(n).clamp(-1.0, 1.0).acos().to_degrees()
                        };
                    }
                }
                Some(out)
            })
            .collect();
        errs.extend(e);
    }
    let mean = |k: usize| errs.iter().map(|e| e[k]).sum::<f64>() / errs.len().max(1) as f64;
    Ok(PerspGradientRow {
        rho,
        constant_deg: [mean(0), mean(1), mean(2)],
        corrected_deg: [mean(3), mean(4), mean(5)],
        points: errs.len(),
    })
}

/// One row of the sub-pixel experiment: `k × k` passes at a zoom.
#[derive(Debug, Clone, PartialEq)]
pub struct PassRow {
    /// Zoom.
    pub zoom: f64,
    /// `k` (`k²` passes).
    pub passes: usize,
    /// Median image spacing of the (interleaved) base rays, pixels.
    pub spacing_px: f64,
    /// rtl against VolRen (which samples every pixel), %.
    pub rtl_vs_volren_pct: f64,
    /// rtl milliseconds per frame.
    pub ms: f64,
}

/// The remedy for undersampling measured: a smooth volume (the built-in
/// sphere, MIP, so shading texture does not mask sampling) in perspective
/// at `rotate`, eye distance `l`, rendered by rtl with `k × k` sub-pixel
/// passes and compared with VolRen.
pub fn passes_at(
    dims: [usize; 3],
    rotate: [f64; 3],
    l: f64,
    size: [usize; 2],
    zoom: f64,
    k: usize,
) -> Result<PassRow, SimError> {
    let source = VolumeSource::Sphere { dims, bits: 8 };
    let vol = source.load()?;
    let mut s = Scene::builtin_default();
    s.volume = source;
    s.rotate = rotate;
    s.eye_distance = Some(l);
    s.passes = k;
    s.size = size;
    s.zoom = zoom;
    s.projection = cube3_core::scene::Projection::Mip;
    s.lighting = None;
    let rtl = render(&s, &vol, Model::Rtl, &RenderOptions::default())?;
    let volren = render(&s, &vol, Model::VolRen, &RenderOptions::default())?;
    let sp = sampling_at(dims, rotate, l, size, zoom)?;
    Ok(PassRow {
        zoom,
        passes: k,
        spacing_px: sp.spacing_px[1] / k as f64,
        rtl_vs_volren_pct: error_measure(&rtl.image, &volren.image)?.pct_of_max,
        ms: rtl.report.seconds * 1e3,
    })
}
