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
    vol.data
        .get(p[0] as usize + nx * (p[1] as usize + ny * p[2] as usize)) as f64
}

/// The rays of a perspective region as the golden models take them: the
/// slopes of rays `0 ..= wb` and PRPs `0 ..= hb + 1` and the offset that
/// place the samples (the region's own, exact), and those that step the
/// discrete rays (`step_*`). [`Rays::exact`] steps by the exact ones; the
/// simulator passes the rtl template's (slopes rounded to `S` bits, its
/// admissible `o_q`) so that Sheared3D-f64 reads the voxels the rtl model
/// reads, and rtl − Sheared3D-f64 is the arithmetic and the weights alone
/// (a ray near a voxel boundary would otherwise step differently).
#[derive(Debug, Clone, PartialEq)]
pub struct Rays {
    /// Slopes along u, per ray.
    pub su: Vec<f64>,
    /// Slopes along v, per PRP.
    pub sv: Vec<f64>,
    /// The offset `o`.
    pub o: f64,
    /// Slopes that step the discrete rays along u.
    pub step_su: Vec<f64>,
    /// Slopes that step the discrete rays along v.
    pub step_sv: Vec<f64>,
    /// Offset that steps the discrete rays.
    pub step_o: f64,
}

impl Rays {
    /// The region's exact slopes and offset, for both.
    pub fn exact(reg: &Region) -> Rays {
        let (su, sv) = reg.slopes();
        Rays {
            step_su: su.clone(),
            step_sv: sv.clone(),
            step_o: reg.view.offset,
            su,
            sv,
            o: reg.view.offset,
        }
    }
}

/// The discrete rays of a perspective region in f64: the f64 template
/// tables and the samples of the two discrete models, indexed by ray `i`,
/// PRP `j` and slice `s` (0 outside the base image and the slices).
pub struct PerspSampler<'a> {
    vol: &'a Volume,
    reg: &'a Region,
    tx: Vec<Vec<(i64, f64)>>,
    ty: Vec<Vec<(i64, f64)>>,
    su: &'a [f64],
    sv: &'a [f64],
    o: f64,
}

impl<'a> PerspSampler<'a> {
    /// The tables of `reg` on `rays`.
    pub fn new(vol: &'a Volume, reg: &'a Region, rays: &'a Rays) -> PerspSampler<'a> {
        let nw = reg.view.n[2];
        PerspSampler {
            vol,
            reg,
            tx: persp_template::axis_on(
                &rays.step_su,
                rays.step_o,
                &rays.su,
                rays.o,
                reg.shift[0],
                nw,
            ),
            ty: persp_template::axis_on(
                &rays.step_sv,
                rays.step_o,
                &rays.sv,
                rays.o,
                reg.shift[1],
                nw,
            ),
            su: &rays.su,
            sv: &rays.sv,
            o: rays.o,
        }
    }

    fn col(&self, s: usize, i: usize) -> i64 {
        self.reg.origin[0] + i as i64 + self.tx[s][i].0
    }

    fn row(&self, s: usize, j: usize) -> i64 {
        self.reg.origin[1] + j as i64 + self.ty[s][j].0
    }

    fn outside(&self, i: i64, j: i64, s: i64) -> bool {
        let [wb, hb] = self.reg.size;
        i < 0
            || j < 0
            || s < 0
            || i >= wb as i64
            || j >= hb as i64
            || s >= self.reg.view.n[2] as i64
    }

    /// The sample position of `(i, j, s)` (object space).
    pub fn point(&self, i: usize, j: usize, s: usize) -> DVec3 {
        let [u0, v0] = self.reg.origin;
        let [du, dv] = self.reg.shift;
        let w = s as f64 + self.o;
        let q = DVec3::new(
            (u0 + i as i64) as f64 + du + self.su[i] * w,
            (v0 + j as i64) as f64 + dv + self.sv[j] * w,
            w,
        );
        self.reg.view.to_object(q)
    }

    /// True3D: exact trilinear at the sample position.
    pub fn true3d(&self, i: i64, j: i64, s: i64) -> f64 {
        if self.outside(i, j, s) {
            return 0.0;
        }
        trilinear(self.vol, self.point(i as usize, j as usize, s as usize)).0
    }

    /// Sheared3D-f64: Z-lerps with `o` along the four discrete rays, then X
    /// and Y with the relative weights.
    pub fn sheared(&self, i: i64, j: i64, s: i64) -> f64 {
        if self.outside(i, j, s) {
            return 0.0;
        }
        let (i, j, s) = (i as usize, j as usize, s as usize);
        let (view, o) = (&self.reg.view, self.o);
        let z = |ii: usize, jj: usize| {
            let f = voxel(self.vol, view, self.col(s, ii), self.row(s, jj), s as i64);
            let b = voxel(
                self.vol,
                view,
                self.col(s + 1, ii),
                self.row(s + 1, jj),
                s as i64 + 1,
            );
            f + o * (b - f)
        };
        let (wx, wy) = (self.tx[s][i].1, self.ty[s][j].1);
        let x0 = z(i, j) + wx * (z(i + 1, j) - z(i, j));
        let x1 = z(i, j + 1) + wx * (z(i + 1, j + 1) - z(i, j + 1));
        x0 + wy * (x1 - x0)
    }

    /// Whether the neighbourhood of `(i, j, s)` is inside the volume.
    pub fn inside(&self, i: usize, j: usize, s: usize) -> bool {
        let n = self.reg.view.n;
        s + 1 < n[2] && {
            let ulo = self.col(s, i).min(self.col(s + 1, i));
            let uhi = self.col(s, i + 1).max(self.col(s + 1, i + 1));
            let vlo = self.row(s, j).min(self.row(s + 1, j));
            let vhi = self.row(s, j + 1).max(self.row(s + 1, j + 1));
            ulo >= 0 && vlo >= 0 && uhi < n[0] as i64 && vhi < n[1] as i64
        }
    }

    /// The model's value.
    pub fn value(&self, model: DiscreteModel, i: i64, j: i64, s: i64) -> f64 {
        match model {
            DiscreteModel::True3D => self.true3d(i, j, s),
            DiscreteModel::Sheared3D => self.sheared(i, j, s),
        }
    }
}

/// A discrete-ray golden model of perspective region `reg` on `rays`: its
/// base image (`reg.size`) and the sample count.
pub fn discrete_persp(
    vol: &Volume,
    reg: &Region,
    rays: &Rays,
    sh: &Shading,
    model: DiscreteModel,
) -> (Vec<[f64; 3]>, u64) {
    let view = &reg.view;
    let nw = view.n[2];
    let [wb, hb] = reg.size;
    let ps = PerspSampler::new(vol, reg, rays);
    let value = |i: i64, j: i64, s: i64| ps.value(model, i, j, s);
    let inside = |i: usize, j: usize, s: usize| ps.inside(i, j, s);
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
/// unit steps along it inside the volume's box (with its one-voxel margin),
/// exact trilinear, central differences. The steps are at distances
/// `L − P + k` from the eye, `P` the parallel VolRen's image-plane distance
/// from the centre, so a distant eye samples where the parallel VolRen
/// does. Returns the image and the sample count.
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
    let phase = p.eye_distance - p.view.image_plane_distance();
    let first = (p.eye_distance - r - phase).floor().max(-phase.floor());
    let (t0, t1) = (phase + first, p.eye_distance + r);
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
                    let grad = || super::volren::central_gradient(vol, q);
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
