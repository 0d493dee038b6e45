//! The three golden renderers of the paper's §6, in f64:
//!
//! - **VolRen**: image-order rays from the image plane, uniform steps of one
//!   world unit along the view direction (one voxel when the voxels are
//!   isotropic; `View::scale`), exact 8-neighbour trilinear (Eq. 2),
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
//! Gradients are per world unit (`S⁻¹` times the per-voxel differences)
//! in every model.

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

mod clear;
mod discrete;
mod persp;
#[cfg(test)]
mod tests;
mod volren;

use clear::*;
pub use discrete::*;
pub use persp::*;
pub use volren::*;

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

/// How the golden models run. Neither choice changes a bit of an image or
/// a sample count (tested: `golden_shortcuts_change_nothing`); the plain
/// path is the reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GoldenOptions {
    /// The exact shortcuts: skipping samples that are exactly transparent
    /// (the clear-cell table), and interpolating a value shared by a sample and the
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
        let r = |j: usize| vol.data.get(j) as f64;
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
