//! Anisotropic voxels (issue 18): a volume with spacing `(1, 1, 2)` against
//! the same volume resampled to `(1, 1, 1)`, every model; and a sphere
//! sampled on a `(1, 1, 2.5)` grid renders round.
//!
//! Neither comparison has a rigorous bound: the two grids sample the object
//! differently (an anisotropic ray reads half as many slices along z, and
//! its gradient stencil spans twice the distance along z), so the rows'
//! bounds are stated tolerances on the paper's error measure and on pixel
//! extents, set above what was measured with margin (docs/volumes.md gives
//! the measured values and the command).

use super::{row, CaseRow};
use crate::{render, Model, RenderOptions, SimError};
use cube3_core::image::{error_measure, Rgb};
use cube3_core::scene::{Projection, Scene, Transfer, VolumeSource};
use cube3_core::volume::Volume;

/// A volume of `dims` voxels `spacing` apart (world units), each voxel the
/// rounded `f` at its centre relative to the volume's centre.
pub fn sampled(dims: [usize; 3], spacing: [f64; 3], f: impl Fn([f64; 3]) -> f64) -> Volume {
    let c: [f64; 3] = std::array::from_fn(|k| (dims[k] as f64 - 1.0) / 2.0);
    let mut data = Vec::with_capacity(dims.iter().product());
    for z in 0..dims[2] {
        for y in 0..dims[1] {
            for x in 0..dims[0] {
                let p = [x, y, z];
                let w = std::array::from_fn(|k| (p[k] as f64 - c[k]) * spacing[k]);
                data.push(f(w).round().clamp(0.0, 255.0) as u16);
            }
        }
    }
    Volume {
        dims,
        bits: 8,
        data: cube3_core::volume::Voxels::from_words(data, 8),
        map: Default::default(),
        spacing,
    }
}

/// Three smooth blobs off the centre (so every view differs), 0..255.
pub fn blobs(p: [f64; 3]) -> f64 {
    let g = |c: [f64; 3], s: f64, a: f64| {
        let d2: f64 = (0..3).map(|k| (p[k] - c[k]).powi(2)).sum();
        a * (-d2 / (2.0 * s * s)).exp()
    };
    g([-6.0, 3.0, -8.0], 7.0, 230.0)
        + g([8.0, -5.0, 6.0], 5.0, 200.0)
        + g([0.0, 9.0, 12.0], 4.0, 180.0)
}

/// `v` (spacing `(sx, sy, 2·sx)`, z extent `m`) resampled along z to cubic
/// voxels: `2m − 1` slices, the odd ones the rounded mean of their two
/// neighbours (linear interpolation, as a resampling tool does).
pub fn resample_z2(v: &Volume) -> Volume {
    let [nx, ny, m] = v.dims;
    let slab = nx * ny;
    let mut data = Vec::with_capacity(slab * (2 * m - 1));
    for z in 0..2 * m - 1 {
        let (a, b) = (z / 2, z.div_ceil(2));
        for i in 0..slab {
            let s = v.data.get(a * slab + i) as u32 + v.data.get(b * slab + i) as u32;
            data.push(s.div_ceil(2) as u16);
        }
    }
    Volume {
        dims: [nx, ny, 2 * m - 1],
        data: cube3_core::volume::Voxels::from_words(data, v.bits),
        spacing: [v.spacing[0]; 3],
        ..v.clone()
    }
}

/// The comparisons' scene for an 8-bit volume of `dims`: 64×64, the
/// paper's transfer function, lit (the default light) or not.
pub fn scene(dims: [usize; 3], rotate: [f64; 3], projection: Projection, lit: bool) -> Scene {
    let mut s = Scene::builtin_default();
    s.volume = VolumeSource::Phantom { dims, bits: 8 };
    s.rotate = rotate;
    s.size = [64, 64];
    s.projection = projection;
    s.transfer = Transfer::paper(255.0);
    if !lit {
        s.lighting = None;
    }
    s
}

/// The views both comparisons use: along z (the stretched axis), along x,
/// the paper's view, and two oblique ones.
pub const VIEWS: [[f64; 3]; 5] = [
    [0.0, 0.0, 0.0],
    [0.0, 90.0, 0.0],
    [70.0, 45.0, 0.0],
    [30.0, 20.0, 10.0],
    [-50.0, 65.0, 120.0],
];

/// Tolerance of the resampling comparison, the paper's error measure
/// (percent of the largest pixel distance), MIP.
pub const RESAMPLED_MIP_PCT: f64 = 0.5;
/// The same, composite lit: the anisotropic rays composite half as many
/// slices along z (no opacity correction, as in the paper).
pub const RESAMPLED_LIT_PCT: f64 = 1.5;

/// Every model: the `(1, 1, 2)` blobs against their resampling to
/// `(1, 1, 1)`, MIP and composite lit, at [`VIEWS`]. The resampled volume's
/// diagonal is one world unit shorter along z; its zoom makes the world
/// unit the same number of pixels.
pub fn resampled() -> Result<Vec<CaseRow>, SimError> {
    let a = sampled([40, 40, 20], [1.0, 1.0, 2.0], blobs);
    let b = resample_z2(&a);
    let diag = |d: [f64; 3]| d.iter().map(|x| x * x).sum::<f64>().sqrt();
    let zoom_b = diag([40.0, 40.0, 39.0]) / diag([40.0, 40.0, 40.0]);
    let mut rows = Vec::new();
    for (proj, lit, tol, what) in [
        (Projection::Mip, false, RESAMPLED_MIP_PCT, "mip"),
        (Projection::Composite, true, RESAMPLED_LIT_PCT, "lit"),
    ] {
        for m in Model::ALL {
            let mut worst = (0.0f64, [0.0; 3]);
            for rot in VIEWS {
                let sa = scene(a.dims, rot, proj, lit);
                let mut sb = scene(b.dims, rot, proj, lit);
                sb.zoom = zoom_b;
                let ia = render(&sa, &a, m, &RenderOptions::default())?.image;
                let ib = render(&sb, &b, m, &RenderOptions::default())?.image;
                let e = error_measure(&ia, &ib)?.pct_of_max;
                if e >= worst.0 {
                    worst = (e, rot);
                }
            }
            rows.push(row(
                format!("{what} {} (worst of {} views)", m.name(), VIEWS.len()),
                "spacing (1,1,2) / resampled to (1,1,1)",
                worst.0,
                tol,
                "% (paper's measure)",
            ));
        }
    }
    Ok(rows)
}

/// The pixel extents `[width, height]` of the pixels above half the
/// image's brightest (the silhouette of a bright object on black).
pub fn extents(img: &Rgb) -> [f64; 2] {
    let lum = |p: [f64; 3]| p[0] + p[1] + p[2];
    let top = img.data.iter().map(|&p| lum(p)).fold(0.0, f64::max);
    let (mut lo, mut hi) = ([usize::MAX; 2], [0usize; 2]);
    for y in 0..img.height {
        for x in 0..img.width {
            if lum(img.get(x, y)) > top / 2.0 {
                lo = [lo[0].min(x), lo[1].min(y)];
                hi = [hi[0].max(x), hi[1].max(y)];
            }
        }
    }
    if lo[0] > hi[0] {
        return [0.0; 2];
    }
    [(hi[0] - lo[0] + 1) as f64, (hi[1] - lo[1] + 1) as f64]
}

/// The roundness case's sphere radius, world units.
pub const SPHERE_R: f64 = 15.0;

/// A solid sphere of radius `r` (world units) around the centre, 255
/// inside, with a soft edge 3 units wide (more than a 2.5 spacing, so
/// trilinear interpolation follows it): half height at `r`.
pub fn soft_sphere(r: f64) -> impl Fn([f64; 3]) -> f64 {
    move |p: [f64; 3]| {
        let d = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        255.0 * ((r + 1.5 - d) / 3.0).clamp(0.0, 1.0)
    }
}

/// Tolerance of the roundness rows: pixels of silhouette extent.
pub const ROUND_PX: f64 = 1.0;

/// A solid sphere of radius 15 world units sampled on a `(1, 1, 2.5)`
/// grid (40 × 40 × 16 voxels): rtl MIP at [`VIEWS`], the silhouette's
/// width and height each within [`ROUND_PX`] of the sphere's diameter in
/// pixels.
pub fn round() -> Result<Vec<CaseRow>, SimError> {
    let r = SPHERE_R;
    let v = sampled([40, 40, 16], [1.0, 1.0, 2.5], soft_sphere(r));
    let mut rows = Vec::new();
    for rot in VIEWS {
        let s = scene(v.dims, rot, Projection::Mip, false);
        let view = s.view_of(&v)?;
        let want = 2.0 * r * view.pixels_per_voxel(s.size, s.zoom);
        let img = render(&s, &v, Model::Rtl, &RenderOptions::default())?.image;
        let e = extents(&img);
        rows.push(row(
            format!("sphere r 15 on (1,1,2.5) at {rot:?}"),
            "rtl MIP silhouette / the diameter",
            (e[0] - want).abs().max((e[1] - want).abs()),
            ROUND_PX,
            "pixels",
        ));
    }
    Ok(rows)
}
