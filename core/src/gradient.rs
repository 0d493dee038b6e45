//! Geometry of the ABC gradient stencils (paper §4; `docs/abc.md`): which
//! object-space displacement each sheared-space difference spans, and the
//! per-view 3×3 map from the three differences to the object-space gradient.
//!
//! In the permuted frame of [`crate::view`] the interpolated samples of the
//! above / current / below planes sit on a sheared lattice: neighbouring rays
//! of the same plane differ by `e_u = (1, 0, 0)`, neighbouring planes by
//! `e_v = (0, 1, 0)`, consecutive samples of a ray by
//! `b = (dx, dy, 1)` (slanted). A difference `D = f(p + d) − f(p − d)` of
//! interpolated values measures `2·g·d` for a linear field `f`, so each
//! method's three differences are `D = M·g` with `M`'s rows the (scaled)
//! displacements; the gradient is `g = M⁻¹·D`.
//!
//! | method | `D_u` | `D_v` | `D_r` |
//! |---|---|---|---|
//! | 6 | `2·e_u` | `2·e_v` | `2·b` |
//! | 26 | `8·e_u` (weights 1, ½, ¼ add to 4) | `8·e_v` | `8·b` |
//! | 10 | `2·(e_u − t_u·b)` | `2·(e_v − t_v·b)` | `2·b` |
//!
//! with `t_u = dx / |b|²`, `t_v = dy / |b|²`: the 10-neighbourhood resamples
//! the four neighbouring rays at the points orthogonal to the ray (a shift of
//! `∓t` samples along them, the same for every sample of a view).

use crate::view::View;
use glam::{DMat3, DVec3};

/// The 26-neighbourhood's order: neighbour `n` (`0..27`, 13 the centre)
/// is at offsets `[i, j, k]` = `[n mod 3 − 1, ⌊n/3⌋ mod 3 − 1, ⌊n/9⌋ − 1]`
/// along u (rays of a plane), v (planes) and the ray (slices), the index of
/// `Abc26In::p` and of the f64 twin's array.
pub const fn n26_offset(n: usize) -> [i64; 3] {
    [
        (n % 3) as i64 - 1,
        ((n / 3) % 3) as i64 - 1,
        (n / 9) as i64 - 1,
    ]
}

/// The three gradient methods of §4.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Method {
    /// Central differences of the six face neighbours (slanted along the ray).
    N6,
    /// Eq. 4 in 3D: 26 neighbours, weights 1, 1/2, 1/4 by Manhattan distance.
    N26,
    /// Neighbouring rays resampled at positions orthogonal to the ray.
    N10,
}

impl Method {
    /// All methods.
    pub const ALL: [Method; 3] = [Method::N6, Method::N26, Method::N10];

    /// Name on the command line and in scenes: `6`, `26`, `10`.
    pub fn name(self) -> &'static str {
        match self {
            Method::N6 => "6",
            Method::N26 => "26",
            Method::N10 => "10",
        }
    }
}

/// Per-view stencil geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stencil {
    /// The method.
    pub method: Method,
    /// Rows: the displacement (permuted frame) each difference measures.
    pub m: DMat3,
    /// Shift (in samples, `0 ≤ t < 1`) of the 10-neighbourhood's u-neighbours.
    pub t_u: f64,
    /// Shift of the 10-neighbourhood's v-neighbours.
    pub t_v: f64,
}

impl Stencil {
    /// The stencil of `method` for a view with shears `dx, dy`.
    pub fn new(method: Method, dx: f64, dy: f64) -> Stencil {
        let b = DVec3::new(dx, dy, 1.0);
        let l2 = b.length_squared();
        let (t_u, t_v) = (dx / l2, dy / l2);
        let eu = DVec3::X;
        let ev = DVec3::Y;
        let rows = match method {
            Method::N6 => [2.0 * eu, 2.0 * ev, 2.0 * b],
            Method::N26 => [8.0 * eu, 8.0 * ev, 8.0 * b],
            Method::N10 => [2.0 * (eu - t_u * b), 2.0 * (ev - t_v * b), 2.0 * b],
        };
        Stencil {
            method,
            m: DMat3::from_cols(rows[0], rows[1], rows[2]).transpose(),
            t_u,
            t_v,
        }
    }

    /// The slant-blind reading of a method: the three differences taken as
    /// the gradient's u, v, w components (as if the along-ray samples were
    /// orthogonal). For comparison with the paper's curves only.
    pub fn naive(method: Method) -> Stencil {
        let k = if method == Method::N26 { 8.0 } else { 2.0 };
        Stencil {
            method,
            m: DMat3::from_diagonal(DVec3::splat(k)),
            t_u: 0.0,
            t_v: 0.0,
        }
    }

    /// The gradient in the permuted frame from the three differences.
    pub fn gradient_perm(&self, d: [f64; 3]) -> DVec3 {
        self.m.inverse() * DVec3::from_array(d)
    }

    /// Object-space gradient (undoing the view's axis permutation and
    /// flips), per world unit: the per-voxel differences scaled by the
    /// view's `S⁻¹` ([`View::scale`]; exact when the voxels are isotropic).
    pub fn gradient_object(&self, view: &View, d: [f64; 3]) -> DVec3 {
        let g = self.gradient_perm(d).to_array();
        let mut o = [0.0; 3];
        for (k, &gk) in g.iter().enumerate() {
            let a = view.axes[k];
            o[a] = (if view.flip[k] { -gk } else { gk }) / view.scale[a];
        }
        DVec3::from_array(o)
    }

    /// The rows of `S⁻¹·M⁻¹` in the permuted frame: SHADE's transform,
    /// differences to the permuted gradient per world unit. `|t| < 2`
    /// holds as for `M⁻¹` (every `S` component is at least 1).
    pub fn transform_rows(&self, view: &View) -> [[f64; 3]; 3] {
        let m = self.m.inverse();
        [0, 1, 2].map(|r| {
            let s = view.scale[view.axes[r]];
            m.row(r).to_array().map(|t| t / s)
        })
    }
}

/// A direction in object space expressed in the view's permuted frame
/// (the inverse of [`Stencil::gradient_object`]'s axis map).
pub fn object_to_perm(view: &View, v: DVec3) -> DVec3 {
    let o = v.to_array();
    let mut p = [0.0; 3];
    for k in 0..3 {
        let x = o[view.axes[k]];
        p[k] = if view.flip[k] { -x } else { x };
    }
    DVec3::from_array(p)
}

/// The light and half-way unit vectors in object space for a light given in
/// eye space (`x` right, `y` up, `z` towards the viewer): `L`, and
/// `H = normalize(L + V)` with `V` the direction towards the viewer (`−dir`).
pub fn light_dirs(view: &View, light_eye: [f64; 3]) -> (DVec3, DVec3) {
    let [lx, ly, lz] = light_eye;
    let l = (lx * view.e_col - ly * view.e_row - lz * view.dir).normalize_or_zero();
    let h = (l - view.dir).normalize_or_zero();
    (l, h)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stencil_recovers_linear_gradient() {
        let a = DVec3::new(0.3, -1.2, 2.5);
        for (dx, dy) in [(0.0, 0.0), (0.4, 0.9), (1.0, 1.0), (0.7, 0.0)] {
            for m in Method::ALL {
                let st = Stencil::new(m, dx, dy);
                let d = [st.m.row(0).dot(a), st.m.row(1).dot(a), st.m.row(2).dot(a)];
                assert!(
                    (st.gradient_perm(d) - a).length() < 1e-12,
                    "{m:?} {dx} {dy}"
                );
            }
        }
    }

    #[test]
    fn perm_frame_round_trip_and_headlight() {
        let view = View::new([70.0, 45.0, 0.0], [40, 50, 30]).unwrap();
        let st = Stencil::new(Method::N6, view.dx, view.dy);
        let v = DVec3::new(0.3, -0.7, 0.2);
        let p = object_to_perm(&view, v);
        let back = st.gradient_object(&view, (st.m * p).to_array());
        assert!((back - v).length() < 1e-12);
        let (l, h) = light_dirs(&view, [0.0, 0.0, 1.0]);
        assert!((l + view.dir).length() < 1e-12 && (h - l).length() < 1e-12);
    }

    #[test]
    fn stencil_10_is_orthogonal_to_the_ray() {
        let st = Stencil::new(Method::N10, 0.6, 0.8);
        let b = DVec3::new(0.6, 0.8, 1.0);
        assert!(st.m.row(0).dot(b).abs() < 1e-12 && st.m.row(1).dot(b).abs() < 1e-12);
    }
}
