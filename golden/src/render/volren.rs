//! VolRen: image-order ray casting with uniform steps (one world unit; one voxel when isotropic), Eq. 2 trilinear, central differences of interpolated values.

use super::*;

/// Image-order ray casting (VolRen). Returns the image and the sample count.
pub fn volren(
    vol: &Volume,
    view: &View,
    sh: &Shading,
    size: [usize; 2],
    zoom: f64,
    opts: GoldenOptions,
) -> (Rgb, u64) {
    // One world unit along the view in index space: `dir` itself for
    // isotropic voxels; anisotropic ones (`S ≥ 1`) shorten it per axis, so
    // a step still moves at most one voxel per axis (what `Clear::skip_at`
    // relies on).
    let d = view.to_index(view.dir);
    let scale = DVec3::from_array(view.scale);
    let steps = (2.0 * view.image_plane_distance()).ceil() as usize + 1;
    let lo = DVec3::splat(-1.0);
    let hi = DVec3::new(vol.dims[0] as f64, vol.dims[1] as f64, vol.dims[2] as f64);
    // Exactly transparent samples are not interpolated (see [`Clear`]).
    let clear = Clear::new(vol, sh).filter(|_| opts.shortcuts);
    let rows: Vec<(Vec<[f64; 3]>, u64)> = (0..size[1])
        .into_par_iter()
        .map(|py| {
            let mut row = Vec::with_capacity(size[0]);
            let mut n = 0u64;
            for px in 0..size[0] {
                let q = view.unproject(px as f64, py as f64, size, zoom);
                let mut acc = RayAcc::new(&sh.projection);
                let outside = |p: DVec3| p.cmplt(lo).any() || p.cmpgt(hi).any();
                let mut t = 0;
                while t < steps {
                    let p = q + t as f64 * d;
                    t += 1;
                    if outside(p) {
                        continue;
                    }
                    n += 1;
                    if let Some(cl) = &clear {
                        let k = cl.skip_at([floor_i64(p.x), floor_i64(p.y), floor_i64(p.z)]);
                        if k > 0 {
                            // The next `k − 1` points are transparent too, and
                            // inside the box, so counted (`Clear::skip_at`).
                            let k = k.min(steps - t + 1);
                            debug_assert!(!outside(q + (t + k - 2) as f64 * d));
                            n += k as u64 - 1;
                            t += k - 1;
                            continue;
                        }
                    }
                    let (v, inside) = trilinear(vol, p);
                    // VolRen's gradient: central differences of trilinear
                    // values one voxel along each object axis (§6).
                    // Per world unit: `S⁻¹` (exactly 1 when isotropic).
                    let grad = || central_gradient(vol, p) / scale;
                    if !acc.add(sh, v, inside, grad) {
                        break;
                    }
                }
                row.push(acc.rgb(sh, view.n[2]));
            }
            (row, n)
        })
        .collect();
    let mut img = Rgb::new(size[0], size[1]);
    let mut n = 0;
    for (y, (row, k)) in rows.into_iter().enumerate() {
        img.data[y * size[0]..(y + 1) * size[0]].copy_from_slice(&row);
        n += k;
    }
    (img, n)
}

/// VolRen's gradient at `p`: central differences of trilinear values one
/// voxel along each object axis (§6).
#[inline]
pub(super) fn central_gradient(vol: &Volume, p: DVec3) -> DVec3 {
    let f = |q: DVec3| trilinear(vol, q).0;
    DVec3::new(
        f(p + DVec3::X) - f(p - DVec3::X),
        f(p + DVec3::Y) - f(p - DVec3::Y),
        f(p + DVec3::Z) - f(p - DVec3::Z),
    ) * 0.5
}
