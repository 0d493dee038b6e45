//! The three golden renderers of the paper's §6, in f64:
//!
//! - **VolRen**: image-order rays from the image plane, uniform steps of one
//!   voxel along the view direction, exact 8-neighbour trilinear (Eq. 2),
//!   front-to-back compositing.
//! - **True3D**: the discrete rays and sample positions of the sheared model
//!   (`(bu + dx(s+o), bv + dy(s+o), s + o)`), exact 8-neighbour trilinear.
//! - **Sheared3D-f64**: the rtl algorithm in f64 — sheared tri-linear
//!   interpolation between the four discrete rays (Z-lerps with `o`, then X,
//!   then Y) with the f64 template.
//!
//! All share the classification (the f64 transfer function at the exact
//! sample density, no opacity correction for the sampling distance, as in
//! the paper) and the projection modes. Compositing is front to back.
//! The discrete-ray models return base-plane images for the host warp.

use crate::template;
use crate::{abc, shade};
use cube3_core::gradient::{Method, Stencil};
use cube3_core::image::Rgb;
use cube3_core::scene::gradient_modulation;
use cube3_core::scene::{Projection, Transfer};
use cube3_core::view::View;
use cube3_core::volume::Volume;
use glam::DVec3;
use rayon::prelude::*;

/// Classification and projection shared by the golden models.
#[derive(Debug, Clone)]
pub struct Shading<'a> {
    /// Transfer function (data units).
    pub transfer: &'a Transfer,
    /// Projection mode.
    pub projection: Projection,
    /// Largest data value (255 or 65535).
    pub max: f64,
    /// Gradient use (compositing only): `None` for emission–absorption.
    pub gradient: Option<GoldenGradient>,
}

/// What the golden models do with a gradient: the same choices as the rtl
/// pipeline's ABC / SHADE / 2D CLASSIFY, in f64.
#[derive(Debug, Clone)]
pub struct GoldenGradient {
    /// Stencil of the discrete-ray models (VolRen always uses central
    /// differences of trilinear values, §6).
    pub method: Method,
    /// Phong lighting: object-space unit `L`, `H`, `[ka, kd, ks]`, exponent.
    pub lighting: Option<(DVec3, DVec3, [f64; 3], u32)>,
    /// Gradient-modulated opacity ramp (data units per voxel).
    pub opacity: Option<[f64; 2]>,
}

/// Where a compositing sample is exactly transparent, known without
/// interpolating it: the transfer function's opacity is 0 up to `d0`, and a
/// trilinear or sheared sample is a convex combination of its voxels, so
/// when every voxel of its neighbourhood is at most `d0 − 1` (integers) its
/// opacity is exactly 0 and it changes nothing (front-to-back compositing
/// adds `(1 − A)·0`). Cell `c` is clear when the largest voxel of
/// `[2c, 2c + 4)` along each axis (a 2-voxel cell and the next), computed per
/// frame from the voxels, is below `d0`, so one lookup bounds any
/// neighbourhood whose lower corner lies in cell `c` and that spans at most
/// 3 voxels per axis (the discrete models' neighbourhoods do; trilinear's
/// spans 2).
///
/// Each clear cell also has a **level** `L ≥ 1`: every cell within
/// Chebyshev distance `k = 2^(L−1) − 1` of it (in cells) is clear too. A
/// ray of a discrete model moves at most one voxel per slice along every
/// permuted axis, so its neighbourhood's lowest corner moves at most `j`
/// voxels in `j` slices and its cell at most `⌈j/2⌉` cells: from a cell of
/// level `L`, the next `2k + 1 = 2^L − 1` samples are all exactly
/// transparent ([`Clear::skip_box`]; VolRen's points, whose positions are
/// rounded, keep a margin: [`Clear::skip_at`]). Levels come from nested erosions of
/// the clear cells by cubes (half-width `2k + 1` from three taps at
/// `−(k + 1), 0, k + 1` of half-width `k`, per axis), cells outside the
/// grid counting as not clear.
pub(crate) struct Clear {
    /// Level of each cell (0: not clear, `1..=LEVELS`: clear).
    level: Vec<u8>,
    nc: [usize; 3],
}

/// Largest [`Clear`] level: a skip of at most `2^LEVELS − 1` samples.
const LEVELS: u8 = 6;

/// `dst[c] = min` over the taps `t` of `src[c + t]` along `axis` (cells
/// `nc`), a tap outside the grid reading `outside`; in parallel by slabs,
/// each tap a contiguous run the compiler vectorizes.
fn min_taps(src: &[u8], dst: &mut [u8], nc: [usize; 3], axis: usize, taps: &[i64], outside: u8) {
    let slab = nc[0] * nc[1];
    dst.par_chunks_mut(slab).enumerate().for_each(|(z, d)| {
        d.fill(u8::MAX);
        if axis == 2 {
            for &t in taps {
                match usize::try_from(z as i64 + t) {
                    Ok(zt) if zt < nc[2] => min_into(d, &src[zt * slab..(zt + 1) * slab]),
                    _ => d.iter_mut().for_each(|x| *x = (*x).min(outside)),
                }
            }
            return;
        }
        // Along x, a block is a row; along y, the slab.
        let (stride, n) = if axis == 0 {
            (1, nc[0])
        } else {
            (nc[0], nc[1])
        };
        let src = &src[z * slab..(z + 1) * slab];
        for (d, s) in d.chunks_mut(stride * n).zip(src.chunks(stride * n)) {
            for &t in taps {
                // Lines `p` with `p + t` inside `0..n`.
                let lo = (-t).clamp(0, n as i64) as usize;
                let hi = (n as i64 - t).clamp(lo as i64, n as i64) as usize;
                d[..lo * stride]
                    .iter_mut()
                    .for_each(|x| *x = (*x).min(outside));
                d[hi * stride..]
                    .iter_mut()
                    .for_each(|x| *x = (*x).min(outside));
                let from = (lo as i64 + t) as usize * stride;
                min_into(
                    &mut d[lo * stride..hi * stride],
                    &s[from..from + (hi - lo) * stride],
                );
            }
        }
    });
}

/// `d[i] = min(d[i], s[i])`.
fn min_into(d: &mut [u8], s: &[u8]) {
    for (x, &y) in d.iter_mut().zip(s) {
        *x = (*x).min(y);
    }
}

impl Clear {
    /// `None` unless compositing with a transfer function that is
    /// transparent over some densities from 0 up.
    pub(crate) fn new(vol: &Volume, sh: &Shading) -> Option<Clear> {
        if !matches!(sh.projection, Projection::Composite) {
            return None;
        }
        let pts = &sh.transfer.opacity;
        let d0 = pts.iter().take_while(|p| p[1] == 0.0).last()?[0];
        if d0 < 1.0 {
            return None;
        }
        let [nx, ny, nz] = vol.dims;
        let nc = [nx.div_ceil(2), ny.div_ceil(2), nz.div_ceil(2)];
        let slab = nc[0] * nc[1];
        // An integer density is below `d0` when it is at most `lim`.
        let lim = (d0 - 1.0).floor().min(u16::MAX as f64) as u16;
        // Whether each 2-cube's maximum is at most `lim`, by cell slab: the
        // slab's rows maxed voxel by voxel, then in pairs.
        let mut f = vec![0u8; slab * nc[2]];
        f.par_chunks_mut(slab).enumerate().for_each(|(cz, f)| {
            let mut m = vec![0u16; nx];
            for (cy, f) in f.chunks_mut(nc[0]).enumerate() {
                m.fill(0);
                for z in 2 * cz..(2 * cz + 2).min(nz) {
                    for y in 2 * cy..(2 * cy + 2).min(ny) {
                        let row = &vol.data[nx * (y + ny * z)..nx * (y + ny * z + 1)];
                        for (a, &v) in m.iter_mut().zip(row) {
                            *a = (*a).max(v);
                        }
                    }
                }
                for (x, c) in f.iter_mut().zip(m.chunks(2)) {
                    *x = (c.iter().max().copied().unwrap_or(0) <= lim) as u8;
                }
            }
        });
        // A cell is clear when its 2-cube and its upper neighbours' are (a
        // 2-cube outside the grid holds only the 0 the models read there).
        let mut level = vec![0u8; f.len()];
        min_taps(&f, &mut level, nc, 0, &[0, 1], 1);
        min_taps(&level, &mut f, nc, 1, &[0, 1], 1);
        min_taps(&f, &mut level, nc, 2, &[0, 1], 1);
        // Levels by nested erosion: a cell whose neighbours at
        // `{−2^m, 0, 2^m}³` all reach level `m + 1` goes up to `m + 2`.
        let mut g = vec![0u8; level.len()];
        for m in 0..LEVELS - 1 {
            let t = 1i64 << m;
            min_taps(&level, &mut f, nc, 0, &[-t, 0, t], 0);
            min_taps(&f, &mut g, nc, 1, &[-t, 0, t], 0);
            min_taps(&g, &mut f, nc, 2, &[-t, 0, t], 0);
            let grew = level
                .par_chunks_mut(slab)
                .zip(f.par_chunks(slab))
                .map(|(l, e)| {
                    let mut grew = false;
                    for (l, &e) in l.iter_mut().zip(e) {
                        let up = e > m;
                        *l = if up { m + 2 } else { *l };
                        grew |= up;
                    }
                    grew
                })
                .reduce(|| false, |a, b| a || b);
            if !grew {
                break;
            }
        }
        Some(Clear { level, nc })
    }

    /// The view's axis mapping for [`Clear::skip_box`].
    pub(crate) fn perm(&self, view: &View) -> PermCells {
        let stride = [1, self.nc[0] as i64, (self.nc[0] * self.nc[1]) as i64];
        PermCells {
            stride: view.axes.map(|a| stride[a]),
            nc: view.axes.map(|a| self.nc[a] as i64),
            flip: view.flip,
            n: view.n.map(|x| x as i64),
        }
    }

    /// The cell of the permuted box `lo ..= hi` (`(u, v, w)`): its lowest
    /// object corner is `lo` along axes that run with the object axis and
    /// `n − 1 − hi` along flipped ones. `None` outside the grid.
    #[inline(always)]
    fn cell_of_box(pc: &PermCells, lo: [i64; 3], hi: [i64; 3]) -> Option<usize> {
        let mut i = 0i64;
        for k in 0..3 {
            let o = if pc.flip[k] {
                pc.n[k] - 1 - hi[k]
            } else {
                lo[k]
            };
            let c = o >> 1;
            if c < 0 || c >= pc.nc[k] {
                return None;
            }
            i += c * pc.stride[k];
        }
        Some(i as usize)
    }

    /// [`Clear::clear`] of the permuted box `lo ..= hi` (see
    /// [`Clear::cell_of_box`]).
    #[cfg(test)]
    pub(crate) fn clear_box(&self, pc: &PermCells, lo: [i64; 3], hi: [i64; 3]) -> bool {
        Self::cell_of_box(pc, lo, hi).is_some_and(|i| self.level[i] > 0)
    }

    /// How many samples of a discrete ray, from the one whose neighbourhood
    /// is the permuted box `lo ..= hi` on, are exactly transparent by the
    /// box's cell level: `2^L − 1` (0 when the cell is not clear).
    #[inline(always)]
    pub(crate) fn skip_box(&self, pc: &PermCells, lo: [i64; 3], hi: [i64; 3]) -> usize {
        Self::cell_of_box(pc, lo, hi).map_or(0, |i| (1usize << self.level[i]) - 1)
    }

    /// The cell of the neighbourhood with lower corner `p` (object voxel
    /// coordinates); `None` outside the grid.
    #[inline(always)]
    fn cell_at(&self, p: [i64; 3]) -> Option<usize> {
        let c = [0, 1, 2].map(|k| p[k].div_euclid(2));
        if (0..3).any(|k| c[k] < 0 || c[k] as usize >= self.nc[k]) {
            return None;
        }
        Some(c[0] as usize + self.nc[0] * (c[1] as usize + self.nc[1] * c[2] as usize))
    }

    /// Whether every voxel of the neighbourhood with lower corner `p`
    /// (object voxel coordinates, at most 3 voxels per axis) is below the
    /// first non-transparent density. Corners outside the volume: `false`.
    #[cfg(test)]
    pub(crate) fn clear(&self, p: [i64; 3]) -> bool {
        self.cell_at(p).is_some_and(|i| self.level[i] > 0)
    }

    /// How many points of a VolRen ray, from the one whose trilinear
    /// neighbourhood has lower corner `p` on, are exactly transparent: 0
    /// when its cell is not clear; otherwise at least this one, and at a
    /// cell of level `L`, `2^L − 3`. A step moves a point at most one
    /// voxel per axis (the direction is a unit vector), so `j` steps move
    /// its corner at most `j` voxels — `j + 1` allowing for the rounding of
    /// `q + t·d` — and its cell at most `⌈(j + 1)/2⌉ ≤ r = 2^(L−1) − 1`
    /// cells for `j ≤ 2^L − 4`: into cells of the clear ball, all in the
    /// grid. The run's points also stay inside VolRen's sampled box: from a
    /// cell at least `r` cells from the far face, `2r − 2` steps end below
    /// `2·nc − 2 + ε < n` (and no point of a clear cell is below 0).
    #[inline(always)]
    pub(crate) fn skip_at(&self, p: [i64; 3]) -> usize {
        self.cell_at(p).map_or(0, |i| match self.level[i] {
            0 => 0,
            l => ((1usize << l).saturating_sub(3)).max(1),
        })
    }
}

/// A view's permuted axes over [`Clear`]'s cells: per `u, v, w`, the cell
/// stride and count of its object axis, whether it is flipped, its extent.
pub(crate) struct PermCells {
    stride: [i64; 3],
    nc: [i64; 3],
    flip: [bool; 3],
    n: [i64; 3],
}

/// How the golden models run. Neither choice changes a bit of an image or
/// a sample count (tested: `golden_shortcuts_change_nothing`); the plain
/// path is the reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GoldenOptions {
    /// The exact shortcuts: skipping samples that are exactly transparent
    /// ([`Clear`]), and interpolating a value shared by a sample and the
    /// gradients of its neighbours once per chunk of rows.
    pub shortcuts: bool,
}

impl Default for GoldenOptions {
    /// Shortcuts on.
    fn default() -> GoldenOptions {
        GoldenOptions { shortcuts: true }
    }
}

impl GoldenOptions {
    /// The reference: no shortcuts.
    pub fn reference() -> GoldenOptions {
        GoldenOptions { shortcuts: false }
    }
}

/// Accumulates one ray's samples (front to back).
struct RayAcc {
    a: f64,
    c: [f64; 3],
    v: f64,
    hit: bool,
    n: usize,
}

impl RayAcc {
    fn new(p: &Projection) -> RayAcc {
        let v = if matches!(p, Projection::MinIp) {
            f64::INFINITY
        } else {
            0.0
        };
        RayAcc {
            a: 0.0,
            c: [0.0; 3],
            v,
            hit: false,
            n: 0,
        }
    }

    /// Add a sample; `inside` tells whether its neighbourhood is inside the
    /// volume; `grad` gives its object-space gradient (data units per voxel),
    /// asked for only when a visible sample needs it.
    /// Returns false once further samples cannot change the result.
    fn add(&mut self, sh: &Shading, d: f64, inside: bool, grad: impl FnOnce() -> DVec3) -> bool {
        self.n += 1;
        match sh.projection {
            Projection::Composite => {
                let mut a = sh.transfer.alpha(d);
                if a > 0.0 {
                    let rgb = sh.transfer.rgb(d);
                    let mut leaf = [a, a * rgb[0], a * rgb[1], a * rgb[2]];
                    if let Some(gg) = &sh.gradient {
                        let g = grad();
                        if let Some(ramp) = gg.opacity {
                            let m = gradient_modulation(ramp, g.length());
                            leaf = leaf.map(|x| x * m);
                            a = leaf[0];
                        }
                        if let Some((l, h, k, n)) = gg.lighting {
                            leaf =
                                shade::shade(g.to_array(), l.to_array(), h.to_array(), k, n, leaf);
                        }
                    }
                    let t = 1.0 - self.a;
                    for (c, x) in self.c.iter_mut().zip(&leaf[1..]) {
                        *c += t * x;
                    }
                    self.a += t * a;
                }
                self.a < 1.0
            }
            Projection::Mip => {
                self.v = self.v.max(d);
                true
            }
            Projection::MinIp => {
                if inside {
                    self.v = self.v.min(d);
                }
                true
            }
            Projection::Xray => {
                self.v += d;
                true
            }
            Projection::FirstOpaque { threshold } => {
                if !self.hit && d >= threshold {
                    self.hit = true;
                    self.v = d;
                }
                !self.hit
            }
        }
    }

    fn rgb(&self, sh: &Shading, slices: usize) -> [f64; 3] {
        match sh.projection {
            Projection::Composite => self.c,
            Projection::MinIp if self.v.is_infinite() => [0.0; 3],
            Projection::Xray => [(self.v / (slices as f64 * sh.max)).min(1.0); 3],
            _ => [(self.v / sh.max).min(1.0); 3],
        }
    }
}

/// `⌊x⌋` for `|x| < 2^53` (exactly `x.floor()` there; object points are
/// far smaller), without the library call `f64::floor` is on the x86-64
/// baseline (no SSE4.1): truncate, then step down where that rounded up.
#[inline(always)]
fn floor_i64(x: f64) -> i64 {
    let t = x as i64;
    t - ((t as f64) > x) as i64
}

/// Exact trilinear (Eq. 2) at an object-space point; 0 outside. Also
/// whether the whole neighbourhood is inside the grid.
pub fn trilinear(vol: &Volume, p: DVec3) -> (f64, bool) {
    let (x, y, z) = (floor_i64(p.x), floor_i64(p.y), floor_i64(p.z));
    let (a, b, c) = (p.x - x as f64, p.y - y as f64, p.z - z as f64);
    let [nx, ny, nz] = vol.dims.map(|d| d as i64);
    let inside = x >= 0 && y >= 0 && z >= 0 && x + 1 < nx && y + 1 < ny && z + 1 < nz;
    // The 8 voxels, x fastest: straight-line reads from the corner's index
    // inside, reads that give 0 outside the grid otherwise.
    let g: [f64; 8] = if inside {
        let i = (x + nx * (y + ny * z)) as usize;
        let (sy, sz) = (nx as usize, (nx * ny) as usize);
        let r = |j: usize| vol.data[j] as f64;
        let (y1, z1, yz) = (i + sy, i + sz, i + sz + sy);
        [
            r(i),
            r(i + 1),
            r(y1),
            r(y1 + 1),
            r(z1),
            r(z1 + 1),
            r(yz),
            r(yz + 1),
        ]
    } else {
        std::array::from_fn(|d| {
            let d = d as i64;
            vol.get(x + (d & 1), y + (d >> 1 & 1), z + (d >> 2)) as f64
        })
    };
    let l = |p0: f64, p1: f64, t: f64| p0 + t * (p1 - p0);
    let v = l(
        l(l(g[0], g[1], a), l(g[2], g[3], a), b),
        l(l(g[4], g[5], a), l(g[6], g[7], a), b),
        c,
    );
    (v, inside)
}

/// Image-order ray casting (VolRen). Returns the image and the sample count.
pub fn volren(
    vol: &Volume,
    view: &View,
    sh: &Shading,
    size: [usize; 2],
    zoom: f64,
    opts: GoldenOptions,
) -> (Rgb, u64) {
    let d = view.dir;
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
                    let grad = || {
                        let f = |q: DVec3| trilinear(vol, q).0;
                        DVec3::new(
                            f(p + DVec3::X) - f(p - DVec3::X),
                            f(p + DVec3::Y) - f(p - DVec3::Y),
                            f(p + DVec3::Z) - f(p - DVec3::Z),
                        ) * 0.5
                    };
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

/// Voxel addressing in the view's permuted frame: the index of `(u, v, w)`
/// is `c0 + s·(u, v, w)` (the axis permutation and flips folded into signed
/// strides, the same voxel as `View::voxel_of`); 0 outside.
struct Perm<'a> {
    data: &'a [u16],
    c0: i64,
    s: [i64; 3],
    n: [i64; 3],
}

impl<'a> Perm<'a> {
    fn new(vol: &'a Volume, view: &View) -> Perm<'a> {
        let [nx, ny, _] = vol.dims;
        let stride = [1i64, nx as i64, (nx * ny) as i64];
        let (mut c0, mut s) = (0i64, [0i64; 3]);
        for (k, sk) in s.iter_mut().enumerate() {
            let a = view.axes[k];
            if view.flip[k] {
                c0 += stride[a] * (view.n[k] as i64 - 1);
                *sk = -stride[a];
            } else {
                *sk = stride[a];
            }
        }
        Perm {
            data: &vol.data,
            c0,
            s,
            n: view.n.map(|x| x as i64),
        }
    }

    /// The data index of `(u, v, w)` (meaningful inside).
    #[inline(always)]
    fn index(&self, u: i64, v: i64, w: i64) -> i64 {
        self.c0 + self.s[0] * u + self.s[1] * v + self.s[2] * w
    }

    #[inline]
    fn at(&self, u: i64, v: i64, w: i64) -> f64 {
        if u < 0 || v < 0 || w < 0 || u >= self.n[0] || v >= self.n[1] || w >= self.n[2] {
            0.0
        } else {
            self.data[self.index(u, v, w) as usize] as f64
        }
    }
}

/// Sheared3D-f64 sample `s` of the ray of base pixel `(bu, bv)`: Z-lerps
/// with `o` along the four discrete rays, then X with `wx[s]`, then Y with
/// `wy[s]` (the f64 template `tp` from [`crate::template::eval`]). Slices
/// outside `0..n_w` read 0.
pub fn sheared_sample(
    vol: &Volume,
    view: &View,
    tp: &[template::Step],
    o: f64,
    bu: i64,
    bv: i64,
    s: i64,
) -> f64 {
    sheared_at(&Perm::new(vol, view), view, tp, o, bu, bv, s)
}

#[allow(clippy::too_many_arguments)]
#[inline]
fn sheared_at(
    pv: &Perm,
    view: &View,
    tp: &[template::Step],
    o: f64,
    bu: i64,
    bv: i64,
    s: i64,
) -> f64 {
    if s < 0 || s as usize >= view.n[2] {
        return 0.0;
    }
    let (a, b) = (tp[s as usize], tp[s as usize + 1]);
    // The neighbourhood `[bu + X, bu + 1 + X'] × [bv + Y, bv + 1 + Y'] ×
    // [s, s + 1]` (steps nondecreasing): inside the volume, its voxels are
    // read without per-voxel bounds.
    let inside = bu + a.x.min(b.x) >= 0
        && bu + 1 + a.x.max(b.x) < pv.n[0]
        && bv + a.y.min(b.y) >= 0
        && bv + 1 + a.y.max(b.y) < pv.n[1]
        && s + 1 < pv.n[2];
    // The voxels of the two slices, `(u, v)`, `(u + 1, v)`, `(u, v + 1)`,
    // `(u + 1, v + 1)` from each discrete ray's corner.
    let (f, k) = if inside {
        // Straight-line reads from the two corners' indices.
        let i = pv.index(bu + a.x, bv + a.y, s) as usize;
        let j = pv.index(bu + b.x, bv + b.y, s + 1) as usize;
        let (su, sv) = (pv.s[0] as isize, pv.s[1] as isize);
        let q = |c: usize| {
            let r = |d: isize| pv.data[c.wrapping_add_signed(d)] as f64;
            [r(0), r(su), r(sv), r(su + sv)]
        };
        (q(i), q(j))
    } else {
        let q = |u: i64, v: i64, w: i64| {
            [(0, 0), (1, 0), (0, 1), (1, 1)].map(|(du, dv)| pv.at(u + du, v + dv, w))
        };
        (q(bu + a.x, bv + a.y, s), q(bu + b.x, bv + b.y, s + 1))
    };
    let [z00, z10, z01, z11] = std::array::from_fn(|n| f[n] + o * (k[n] - f[n]));
    let x0 = z00 + a.wx * (z10 - z00);
    let x1 = z01 + a.wx * (z11 - z01);
    x0 + a.wy * (x1 - x0)
}

/// The ABC differences (f64 twin) of a sample from its neighbours
/// `smp(du, dv, ds)` (ray, plane, slice offsets), as the rtl pipeline forms
/// them.
pub fn stencil_differences(
    method: Method,
    st: &Stencil,
    smp: impl Fn(i64, i64, i64) -> f64,
) -> [f64; 3] {
    match method {
        Method::N6 => abc::eval6(
            smp(-1, 0, 0),
            smp(1, 0, 0),
            smp(0, -1, 0),
            smp(0, 1, 0),
            smp(0, 0, -1),
            smp(0, 0, 1),
        ),
        Method::N26 => {
            let p: [f64; 27] = std::array::from_fn(|n| {
                smp(
                    (n % 3) as i64 - 1,
                    ((n / 3) % 3) as i64 - 1,
                    (n / 9) as i64 - 1,
                )
            });
            abc::eval26(&p)
        }
        Method::N10 => abc::eval10(
            smp(0, 0, -1),
            smp(0, 0, 1),
            [smp(-1, 0, 0), smp(-1, 0, 1)],
            [smp(1, 0, 0), smp(1, 0, -1)],
            [smp(0, -1, 0), smp(0, -1, 1)],
            [smp(0, 1, 0), smp(0, 1, -1)],
            st.t_u,
            st.t_v,
        ),
    }
}

thread_local! {
    /// Each worker thread's remembered values of the discrete models and
    /// their "holds a value" bits (see [`discrete`]), kept between chunks.
    static MEMO: std::cell::RefCell<(Vec<f64>, Vec<u64>)> =
        const { std::cell::RefCell::new((Vec::new(), Vec::new())) };
}

/// Which discrete-ray golden model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DiscreteModel {
    /// Exact 8-neighbourhood at the discrete model's sample positions.
    True3D,
    /// Sheared tri-linear interpolation between the discrete rays, in f64.
    Sheared3D,
}

/// A discrete-ray golden model: base-plane image (size from
/// [`View::base_size`]) and the sample count.
pub fn discrete(
    vol: &Volume,
    view: &View,
    sh: &Shading,
    model: DiscreteModel,
    opts: GoldenOptions,
) -> (Vec<[f64; 3]>, u64) {
    let o = view.offset;
    let nw = view.n[2];
    let tp = template::eval(view.dx, view.dy, o, nw);
    let [wb, hb] = view.base_size();
    let [u0, v0] = view.base_origin();
    let n = view.n;
    let pv = Perm::new(vol, view);
    // Exactly transparent samples are not interpolated (see [`Clear`]).
    let clear = Clear::new(vol, sh).filter(|_| opts.shortcuts);
    let pc = clear.as_ref().map(|c| c.perm(view));
    let om = view.object_map();
    // The model's value at base pixel `(u, v)`, slice `w` (0 outside the
    // base plane and the slices), interpolated from the voxels.
    let value = |u: i64, v: i64, w: i64| -> f64 {
        if u < u0 || u >= u0 + wb as i64 || v < v0 || v >= v0 + hb as i64 || w < 0 || w >= nw as i64
        {
            return 0.0;
        }
        match model {
            DiscreteModel::Sheared3D => sheared_at(&pv, view, &tp, o, u, v, w),
            DiscreteModel::True3D => {
                trilinear(vol, om.sample_point(u as f64, v as f64, w as f64, o)).0
            }
        }
    };
    let stencil = sh
        .gradient
        .as_ref()
        .map(|gg| (gg.method, Stencil::new(gg.method, view.dx, view.dy)));
    // Rows of rays go in chunks of `ROWS`; each chunk remembers every value
    // it interpolates (its rows and one row either side), so a value that
    // is a sample of one ray and a gradient neighbour of up to 26 others is
    // interpolated once per chunk. Values are a pure function of
    // `(u, v, w)`: remembering them changes no bit of the image.
    const ROWS: usize = 8;
    // Only gradients read a value twice.
    let remember = opts.shortcuts && sh.gradient.is_some();
    let chunks: Vec<(Vec<[f64; 3]>, u64)> = (0..hb.div_ceil(ROWS))
        .into_par_iter()
        .map(|c| {
            MEMO.with(|m| {
                let (j0, j1) = (c * ROWS, ((c + 1) * ROWS).min(hb));
                let vlo = v0 + j0 as i64 - 1;
                // The thread's buffers: values (contents from earlier chunks are
                // never read) and one "holds a value" bit each, cleared per chunk.
                // They span the chunk's rays with one more on each side, its
                // rows with one more above and below, and the slices with one
                // more at each end: every sample of the chunk and every
                // neighbour of its gradients.
                let (pu, pw) = (wb + 2, nw + 2);
                let len = if remember { (j1 - j0 + 2) * pu * pw } else { 0 };
                let (store, held) = &mut *m.borrow_mut();
                if store.len() < len {
                    store.resize(len, 0.0);
                }
                held.clear();
                held.resize(len.div_ceil(64), 0);
                let memo = std::cell::Cell::from_mut(&mut store[..]).as_slice_of_cells();
                let held = std::cell::Cell::from_mut(&mut held[..]).as_slice_of_cells();
                // The memo slot of `(u, v, w)`, for the chunk's samples and
                // their neighbours (a neighbour `(du, dv, dw)` away is
                // `(dv·pu + du)·pw + dw` slots away).
                let slot = |u: i64, v: i64, w: i64| -> i64 {
                    let (i, r) = (u - u0 + 1, v - vlo);
                    debug_assert!(
                        (0..pu as i64).contains(&i)
                            && (0..(j1 - j0 + 2) as i64).contains(&r)
                            && (-1..=nw as i64).contains(&w)
                    );
                    (r * pu as i64 + i) * pw as i64 + w + 1
                };
                // `value(u, v, w)` through its slot `k`.
                let fetch = |k: i64, u: i64, v: i64, w: i64| -> f64 {
                    let k = k as usize;
                    let (word, bit) = (&held[k / 64], 1u64 << (k % 64));
                    if word.get() & bit != 0 {
                        return memo[k].get();
                    }
                    let x = value(u, v, w);
                    memo[k].set(x);
                    word.set(word.get() | bit);
                    x
                };
                let mut rows = Vec::with_capacity((j1 - j0) * wb);
                let mut count = 0u64;
                for j in j0..j1 {
                    let bv = v0 + j as i64;
                    for i in 0..wb {
                        let bu = u0 + i as i64;
                        let mut acc = RayAcc::new(&sh.projection);
                        // With a transparent-skip table, opacity is 0 at density 0,
                        // so samples whose neighbourhood lies wholly outside the
                        // volume change nothing either: walk only the slices where
                        // it meets the volume (an interval, the template's steps
                        // being nondecreasing).
                        let slices = if clear.is_some() {
                            let lo =
                                tp[1..].partition_point(|t| bu + 1 + t.x < 0 || bv + 1 + t.y < 0);
                            let hi = tp[..nw].partition_point(|t| {
                                bu + t.x < n[0] as i64 && bv + t.y < n[1] as i64
                            });
                            lo..hi.max(lo)
                        } else {
                            0..nw
                        };
                        let mut s = slices.start;
                        while s < slices.end {
                            let (a, b) = (tp[s], tp[s + 1]);
                            // Skip samples whose neighbourhood is entirely outside (value 0).
                            let (ulo, uhi) = (bu + a.x, bu + 1 + b.x);
                            let (vlo, vhi) = (bv + a.y, bv + 1 + b.y);
                            let inside = ulo >= 0
                                && uhi < n[0] as i64
                                && vlo >= 0
                                && vhi < n[1] as i64
                                && s + 1 < nw;
                            let outside =
                                uhi < 0 || ulo >= n[0] as i64 || vhi < 0 || vlo >= n[1] as i64;
                            if !outside {
                                if let (Some(cl), Some(pc)) = (&clear, &pc) {
                                    // The neighbourhood's lowest object corner: the
                                    // permuted box `[ulo, uhi] × [vlo, vhi] × [s, s + 1]`
                                    // (True3D's point lies inside it too). This
                                    // and the next samples by its level are
                                    // transparent, and all inside the slices that
                                    // meet the volume.
                                    let k = cl.skip_box(
                                        pc,
                                        [ulo, vlo, s as i64],
                                        [uhi, vhi, s as i64 + 1],
                                    );
                                    if k > 0 {
                                        let k = k.min(slices.end - s);
                                        count += k as u64;
                                        s += k;
                                        continue;
                                    }
                                }
                            }
                            let val = if outside {
                                0.0
                            } else {
                                count += 1;
                                let s = s as i64;
                                if remember {
                                    fetch(slot(bu, bv, s), bu, bv, s)
                                } else {
                                    value(bu, bv, s)
                                }
                            };
                            // The gradient from the neighbouring samples of the
                            // same model (0 outside the base plane), with the ABC
                            // stencil of the rtl pipeline.
                            let grad = || {
                                let (method, st) =
                                    stencil.as_ref().expect("asked only with a gradient");
                                let s = s as i64;
                                let d = if remember {
                                    let k = slot(bu, bv, s);
                                    let (pw, ppw) = (pw as i64, (pu * pw) as i64);
                                    stencil_differences(*method, st, |di, dj, ds| {
                                        fetch(k + dj * ppw + di * pw + ds, bu + di, bv + dj, s + ds)
                                    })
                                } else {
                                    stencil_differences(*method, st, |di, dj, ds| {
                                        value(bu + di, bv + dj, s + ds)
                                    })
                                };
                                st.gradient_object(view, d)
                            };
                            if !acc.add(sh, val, inside, grad) {
                                break;
                            }
                            s += 1;
                        }
                        rows.push(acc.rgb(sh, nw));
                    }
                }
                (rows, count)
            })
        })
        .collect();
    let mut base = Vec::with_capacity(wb * hb);
    let mut count = 0;
    for (r, c) in chunks {
        base.extend(r);
        count += c;
    }
    (base, count)
}

#[cfg(test)]
mod tests {
    use super::*;
    use cube3_core::volume::builtin;

    /// Compositing 8-bit data with `transfer`, unlit.
    fn unlit(transfer: &Transfer) -> Shading<'_> {
        Shading {
            transfer,
            projection: Projection::Composite,
            max: 255.0,
            gradient: None,
        }
    }

    /// The transparent-skip table is sound — wherever it says "clear", every
    /// voxel of the 3-voxel box at that corner is below the first density
    /// of non-zero opacity — and it does fire on the phantom (air and soft
    /// tissue), but not everywhere (bone).
    #[test]
    fn clear_table_is_sound_and_fires() {
        let vol = builtin::phantom([37, 30, 26], 8).unwrap();
        let transfer = Transfer::paper(255.0);
        let sh = unlit(&transfer);
        let cl = Clear::new(&vol, &sh).expect("the paper's function is transparent below 80");
        let [nx, ny, nz] = vol.dims.map(|d| d as i64);
        let (mut clear, mut not) = (0, 0);
        for z in -2..nz + 1 {
            for y in -2..ny + 1 {
                for x in -2..nx + 1 {
                    if !cl.clear([x, y, z]) {
                        not += 1;
                        continue;
                    }
                    clear += 1;
                    for d in 0..27 {
                        let v = vol.get(x + d % 3, y + d / 3 % 3, z + d / 9);
                        assert!((v as f64) + 1.0 <= 80.0, "({x}, {y}, {z}) + {d}: {v}");
                    }
                }
            }
        }
        assert!(clear > 0 && not > 0, "clear {clear}, not {not}");
        // The permuted lookup is the object one at the box's lowest corner,
        // for views along every axis, flipped or not.
        for rotate in [
            [0.0, 0.0, 0.0],
            [70.0, 45.0, 0.0],
            [-30.0, 120.0, 10.0],
            [90.0, 0.0, 200.0],
        ] {
            let view = View::new(rotate, vol.dims).unwrap();
            let pc = cl.perm(&view);
            let mut seed = 0x9e37_79b9u64;
            for _ in 0..5000 {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let lo: [i64; 3] = std::array::from_fn(|k| {
                    (seed >> (8 + 16 * k)) as i64 % (view.n[k] as i64 + 4) - 2
                });
                let hi = [
                    lo[0] + 1 + (seed & 1) as i64,
                    lo[1] + 1 + (seed >> 1 & 1) as i64,
                    lo[2] + 1,
                ];
                let (c0, c1) = (
                    view.voxel_of(lo[0], lo[1], lo[2]),
                    view.voxel_of(hi[0], hi[1], hi[2]),
                );
                let corner = [0, 1, 2].map(|k| c0[k].min(c1[k]));
                assert_eq!(
                    cl.clear_box(&pc, lo, hi),
                    cl.clear(corner),
                    "{rotate:?} {lo:?} {hi:?}"
                );
            }
        }
        // MIP reads every value: no table.
        let mip = Shading {
            projection: Projection::Mip,
            ..sh
        };
        assert!(Clear::new(&vol, &mip).is_none());
    }

    /// The skip levels are exact nested erosions: a cell of level `L` has
    /// every cell within Chebyshev distance `2^(L−1) − 1` clear (and inside
    /// the grid), level 1 is exactly "clear", and each level is the largest
    /// that holds (up to `LEVELS`). On air with a few dense voxels (one at
    /// a face, one at a corner), so deep levels and the grid's edges occur.
    #[test]
    fn clear_levels_are_exact_erosions() {
        let mut vol = Volume::zeros([40, 36, 30], 8).unwrap();
        for (x, y, z) in [(20, 18, 15), (0, 10, 3), (39, 35, 29), (7, 30, 22)] {
            vol.data[x + 40 * (y + 36 * z)] = 200;
        }
        let transfer = Transfer::paper(255.0);
        let sh = unlit(&transfer);
        let cl = Clear::new(&vol, &sh).unwrap();
        let nc = cl.nc.map(|n| n as i64);
        let cell_clear = |c: [i64; 3]| {
            (0..3).all(|k| (0..nc[k]).contains(&c[k])) && cl.clear([2 * c[0], 2 * c[1], 2 * c[2]])
        };
        let ball = |c: [i64; 3], k: i64| {
            (-k..=k).all(|a| {
                (-k..=k).all(|b| (-k..=k).all(|d| cell_clear([c[0] + a, c[1] + b, c[2] + d])))
            })
        };
        let mut deepest = 0;
        for z in 0..nc[2] {
            for y in 0..nc[1] {
                for x in 0..nc[0] {
                    let c = [x, y, z];
                    let l = cl.level[(x + nc[0] * (y + nc[1] * z)) as usize];
                    assert_eq!(l > 0, cell_clear(c), "{c:?}");
                    if l > 0 {
                        assert!(ball(c, (1 << (l - 1)) - 1), "{c:?} level {l}");
                        if l < LEVELS {
                            assert!(!ball(c, (1 << l) - 1), "{c:?} level {l} could be higher");
                        }
                    }
                    deepest = deepest.max(l);
                }
            }
        }
        assert!(deepest >= 3, "deepest level {deepest}");
    }
}
