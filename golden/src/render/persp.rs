//! The golden models in perspective: VolRen's image-order rays from the
//! eye through each pixel (uniform unit steps along each ray), and True3D
//! and Sheared3D-f64 on a region's discrete rays (the f64 twin of
//! PERSP_TEMPLATE: `ξ_r[s] = ⌊a_r·(s + o)⌋`, relative weights). No
//! shortcuts: these are the plain reference paths.

use super::*;
use crate::persp_template;
use cube3_core::perspective::{Perspective, Region};

/// Voxel `(u, v, w)` of a region's permuted frame (0 outside).
fn voxel(vol: &Volume, view: &View, u: i64, v: i64, w: i64) -> f64 {
    let n = view.n;
    if u < 0 || v < 0 || w < 0 || u >= n[0] as i64 || v >= n[1] as i64 || w >= n[2] as i64 {
        return 0.0;
    }
    let p = view.voxel_of(u, v, w);
    let [nx, ny, _] = vol.dims;
    vol.data[p[0] as usize + nx * (p[1] as usize + ny * p[2] as usize)] as f64
}

/// A discrete-ray golden model of perspective region `reg`: its base
/// image (`reg.size`) and the sample count.
pub fn discrete_persp(
    vol: &Volume,
    reg: &Region,
    sh: &Shading,
    model: DiscreteModel,
) -> (Vec<[f64; 3]>, u64) {
    let view = &reg.view;
    let (o, nw, n) = (view.offset, view.n[2], view.n);
    let [wb, hb] = reg.size;
    let [u0, v0] = reg.origin;
    let (su, sv) = reg.slopes();
    let tx = persp_template::axis(&su, o, nw);
    let ty = persp_template::axis(&sv, o, nw);
    let col = |s: usize, i: usize| u0 + i as i64 + tx[s][i].0;
    let row = |s: usize, j: usize| v0 + j as i64 + ty[s][j].0;
    // Sample `s` of ray `i` of PRP `j` (0 outside the base image and the
    // slices).
    let value = |i: i64, j: i64, s: i64| -> f64 {
        if i < 0 || j < 0 || s < 0 || i >= wb as i64 || j >= hb as i64 || s >= nw as i64 {
            return 0.0;
        }
        let (i, j, s) = (i as usize, j as usize, s as usize);
        match model {
            DiscreteModel::True3D => {
                let (bu, bv) = ((u0 + i as i64) as f64, (v0 + j as i64) as f64);
                trilinear(vol, reg.sample_point(bu, bv, s as f64, o)).0
            }
            DiscreteModel::Sheared3D => {
                let z = |ii: usize, jj: usize| {
                    let f = voxel(vol, view, col(s, ii), row(s, jj), s as i64);
                    let b = voxel(vol, view, col(s + 1, ii), row(s + 1, jj), s as i64 + 1);
                    f + o * (b - f)
                };
                let (wx, wy) = (tx[s][i].1, ty[s][j].1);
                let x0 = z(i, j) + wx * (z(i + 1, j) - z(i, j));
                let x1 = z(i, j + 1) + wx * (z(i + 1, j + 1) - z(i, j + 1));
                x0 + wy * (x1 - x0)
            }
        }
    };
    let inside = |i: usize, j: usize, s: usize| {
        s + 1 < nw && {
            let ulo = col(s, i).min(col(s + 1, i));
            let uhi = col(s, i + 1).max(col(s + 1, i + 1));
            let vlo = row(s, j).min(row(s + 1, j));
            let vhi = row(s, j + 1).max(row(s + 1, j + 1));
            ulo >= 0 && vlo >= 0 && uhi < n[0] as i64 && vhi < n[1] as i64
        }
    };
    let stencil = sh
        .gradient
        .as_ref()
        .map(|gg| (gg.method, Stencil::new(gg.method, view.dx, view.dy)));
    let rows: Vec<(Vec<[f64; 3]>, u64)> = (0..hb)
        .into_par_iter()
        .map(|j| {
            let mut out = Vec::with_capacity(wb);
            let mut count = 0u64;
            for i in 0..wb {
                let mut acc = RayAcc::new(&sh.projection);
                for s in 0..nw {
                    count += 1;
                    let (ii, jj, ss) = (i as i64, j as i64, s as i64);
                    let val = value(ii, jj, ss);
                    let grad = || {
                        let (method, st) = stencil.as_ref().expect("asked only with a gradient");
                        let d = stencil_differences(*method, st, |di, dj, ds| {
                            value(ii + di, jj + dj, ss + ds)
                        });
                        st.gradient_object(view, d)
                    };
                    if !acc.add(sh, val, inside(i, j, s), grad) {
                        break;
                    }
                }
                out.push(acc.rgb(sh, nw));
            }
            (out, count)
        })
        .collect();
    let mut base = Vec::with_capacity(wb * hb);
    let mut count = 0;
    for (r, c) in rows {
        base.extend(r);
        count += c;
    }
    (base, count)
}

/// VolRen in perspective: the ray of each pixel from the eye, samples at
/// unit distances from the eye inside the volume's box (with its one-voxel
/// margin), exact trilinear, central differences. Returns the image and
/// the sample count.
pub fn volren_persp(
    vol: &Volume,
    p: &Perspective,
    sh: &Shading,
    size: [usize; 2],
    zoom: f64,
) -> (Rgb, u64) {
    let lo = DVec3::splat(-1.0);
    let hi = DVec3::new(vol.dims[0] as f64, vol.dims[1] as f64, vol.dims[2] as f64);
    let r = p.view.diagonal() / 2.0 + 2.0;
    let (t0, t1) = ((p.eye_distance - r).max(0.0).floor(), p.eye_distance + r);
    let nw = p.view.n[2];
    let rows: Vec<(Vec<[f64; 3]>, u64)> = (0..size[1])
        .into_par_iter()
        .map(|py| {
            let mut row = Vec::with_capacity(size[0]);
            let mut n = 0u64;
            for px in 0..size[0] {
                let d = p.pixel_ray(px as f64, py as f64, size, zoom).normalize();
                let mut acc = RayAcc::new(&sh.projection);
                let mut t = t0;
                while t <= t1 {
                    let q = p.eye + t * d;
                    t += 1.0;
                    if q.cmplt(lo).any() || q.cmpgt(hi).any() {
                        continue;
                    }
                    n += 1;
                    let (v, inside) = trilinear(vol, q);
                    let grad = || {
                        let f = |x: DVec3| trilinear(vol, x).0;
                        DVec3::new(
                            f(q + DVec3::X) - f(q - DVec3::X),
                            f(q + DVec3::Y) - f(q - DVec3::Y),
                            f(q + DVec3::Z) - f(q - DVec3::Z),
                        ) * 0.5
                    };
                    if !acc.add(sh, v, inside, grad) {
                        break;
                    }
                }
                row.push(acc.rgb(sh, nw));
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
