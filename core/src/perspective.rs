//! View geometry for perspective projection (paper §2–4, Figures 1, 3b,
//! 4b, 7; `docs/perspective.md`).
//!
//! **Eye.** `E = c − L·d`: `L` (`eye_distance`, voxels) from the volume
//! centre `c` against the view direction `d` of the parallel [`View`] of the
//! same rotation. The image plane is perpendicular to `d`; the pixel
//! `(px, py)` looks along `d + x·e_col + y·e_row` with
//! `(x, y) = (px + ½ − w/2, py + ½ − h/2) / F` and
//! `F = zoom · min(w, h) / 2 / tan θ`, `sin θ = R / L`, `R` the radius of the
//! bounding sphere (half the diagonal): at zoom 1 the sphere's silhouette
//! fits the smaller image side, as in the parallel view, which is the limit
//! `L → ∞`.
//!
//! **Regions.** A ray's class is the object axis along which its direction
//! has the largest component. Rays of one class form a *region* with its own
//! base plane: the volume face of that axis nearest the eye, as `w = 0` of a
//! permuted frame `(u, v, w)` in which the eye is at `(e_u, e_v, e_w)`,
//! `e_w < 0`, `D = −e_w`. The ray of base pixel `(bu, bv)` (integers) runs
//! from the eye through `(bu, bv, 0)`: its slopes
//! `a_u = (bu − e_u) / D`, `a_v = (bv − e_v) / D` depend on the column only
//! and on the row only, and its sample of slice `s` is at
//! `(bu + a_u·(s + o), bv + a_v·(s + o), s + o)`. A region holds the base
//! pixels with `|a_u|, |a_v| ≤ 1` whose ray comes within a voxel of the
//! volume, plus an apron of one column and row beyond `|a| = 1` on each
//! side, so the warp has bilinear support where two regions meet. There
//! are at most three regions. Each image pixel reads the one region of its
//! ray's class: nothing is composited across regions.
//!
//! **Errors.** An eye inside the bounding sphere, or inside the slab of an
//! axis that is the class of a ray through the volume (that base plane would
//! lie on both sides of the eye), or less than [`MIN_DEPTH`] voxels in front
//! of a base plane, cannot be cast: [`Perspective::new`] says so, naming
//! `eye_distance` and the smallest distance that would work.
//!
//! **Offset.** The region whose frame is the parallel view's takes the
//! parallel view's raw offset (the same rule, §3); every other region 0.
//! Eq. 3 then holds for the largest `|a_u|, |a_v|` of the region
//! ([`crate::view::eq3_max_offset`]), which makes it 0 whenever two regions
//! meet (their rays reach `|a| = 1`).

use crate::view::{eq3_max_offset, reduce_offset, View};
use crate::CoreError;
use glam::DVec3;

/// One base plane of a perspective view and the rays it casts.
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    /// The region's frame as a [`View`]: `axes`, `flip`, `n` are its
    /// permuted frame; `dx`, `dy` the absolute slopes of its middle ray
    /// (clamped to `[0, 1]`; what the gradient stencils use); `offset_raw`,
    /// `offset` its offset before and after Eq. 3. Its `base_origin` and
    /// `base_size` do not apply (see `origin`, `size`).
    pub view: View,
    /// The eye in the region's permuted coordinates (`z < 0`).
    pub eye: DVec3,
    /// Base column and row of ray 0 and PRP 0.
    pub origin: [i64; 2],
    /// Rays per base row and base rows: `[wb, hb]`.
    pub size: [usize; 2],
    /// Sub-pixel start of the rays, `[δu, δv]` in `[0, 1)`: ray `r` of PRP
    /// `j` leaves the base plane at `(u0 + r + δu, v0 + j + δv)` (0 but in
    /// the passes of [`Perspective::shifted`]).
    pub shift: [f64; 2],
}

impl Region {
    /// `D`: the eye's distance in front of the base plane.
    pub fn depth(&self) -> f64 {
        -self.eye.z
    }

    /// Slope `a_u` of base column `bu`.
    #[inline]
    pub fn slope_u(&self, bu: f64) -> f64 {
        (bu - self.eye.x) / self.depth()
    }

    /// Slope `a_v` of base row `bv`.
    #[inline]
    pub fn slope_v(&self, bv: f64) -> f64 {
        (bv - self.eye.y) / self.depth()
    }

    /// The slopes of rays `0 ..= wb` (the PRP buffers' columns) and of
    /// PRPs `0 ..= hb + 1` (the gradient window reads one beyond the last
    /// row).
    pub fn slopes(&self) -> (Vec<f64>, Vec<f64>) {
        let [wb, hb] = self.size;
        let [u0, v0] = self.origin;
        let [du, dv] = self.shift;
        (
            (0..=wb as i64)
                .map(|r| self.slope_u((u0 + r) as f64 + du))
                .collect(),
            (0..=hb as i64 + 1)
                .map(|j| self.slope_v((v0 + j) as f64 + dv))
                .collect(),
        )
    }

    /// The largest `|a_u|` and `|a_v|` of the region's sampled rays and
    /// their X/Y neighbours.
    pub fn max_slopes(&self) -> [f64; 2] {
        let (su, sv) = self.slopes();
        let m = |v: &[f64]| v.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
        [m(&su), m(&sv[..sv.len() - 1])]
    }

    /// The sample of slice `s` (at `w = s + o`) on the ray of base pixel
    /// `(bu, bv)`, in object space.
    #[inline]
    pub fn sample_point(&self, bu: f64, bv: f64, s: f64, o: f64) -> DVec3 {
        let w = s + o;
        self.view.to_object(DVec3::new(
            bu + self.slope_u(bu) * w,
            bv + self.slope_v(bv) * w,
            w,
        ))
    }

    /// Permuted direction of an object-space direction (flips negate).
    pub fn dir_to_perm(&self, d: DVec3) -> DVec3 {
        let d = d.to_array();
        DVec3::from_array(std::array::from_fn(|k| {
            let x = d[self.view.axes[k]];
            if self.view.flip[k] {
                -x
            } else {
                x
            }
        }))
    }
}

/// A perspective view of a volume.
#[derive(Debug, Clone, PartialEq)]
pub struct Perspective {
    /// The parallel view of the same rotation (direction, image axes).
    pub view: View,
    /// `L`: the eye's distance from the volume centre, voxels.
    pub eye_distance: f64,
    /// The eye in object space.
    pub eye: DVec3,
    /// The regions (one to three).
    pub regions: Vec<Region>,
    /// Per object axis, the region whose rays have that class.
    pub region_of_axis: [Option<usize>; 3],
}

/// The least distance of the eye in front of a base plane: the apron
/// rays' slopes, `|a| ≤ 1 + 2/D` with a sub-pixel shift, stay inside the
/// template's `(−2, 2)`.
pub const MIN_DEPTH: f64 = 3.0;

/// Why an eye distance cannot be cast (`None`: it can).
fn not_castable(view: &View, l: f64) -> Option<String> {
    let r = view.diagonal() / 2.0;
    if l.is_nan() || l <= r {
        return Some(format!(
            "puts the eye inside the volume's bounding sphere (radius {r:.2})"
        ));
    }
    let eye = view.centre() - l * view.dir;
    let e = eye.to_array();
    let top = view.dims.map(|d| d as f64 - 1.0);
    // Distance of the eye to the volume's extent along each axis.
    let dist: [f64; 3] = std::array::from_fn(|k| (-e[k]).max(e[k] - top[k]).max(0.0));
    for k in 0..3 {
        let (i, j) = ((k + 1) % 3, (k + 2) % 3);
        if dist[k] == 0.0 {
            // Inside the slab of axis k: a ray of class k reaches the
            // volume when some voxel is at least as far along k as along
            // the other two axes.
            let far = e[k].max(top[k] - e[k]);
            if far >= dist[i].max(dist[j]) {
                return Some(format!(
                    "puts the eye inside the slab of the {} axis, which rays through the volume \
                     need as their base-plane axis",
                    ["x", "y", "z"][k]
                ));
            }
        } else if dist[k] < MIN_DEPTH {
            let far = e[k].max(top[k] - e[k]);
            if far >= dist[i].max(dist[j]) {
                return Some(format!(
                    "puts the eye {:.3} voxels in front of the {} base plane (at least {MIN_DEPTH} needed)",
                    dist[k],
                    ["x", "y", "z"][k]
                ));
            }
        }
    }
    None
}

/// The smallest eye distance (to 0.01 voxel, rounded up) at which `view`
/// can be cast, searching from the bounding sphere outwards.
pub fn min_eye_distance(view: &View) -> f64 {
    let r = view.diagonal() / 2.0;
    // Coarse steps outwards, then bisection on the last failing step.
    let (mut lo, mut hi) = (r, r * 1.0001 + 1e-9);
    while not_castable(view, hi).is_some() {
        lo = hi;
        hi = hi * 1.05 + 1.0;
        if hi > 1e9 {
            return f64::INFINITY;
        }
    }
    while hi - lo > 1e-3 {
        let m = 0.5 * (lo + hi);
        if not_castable(view, m).is_some() {
            lo = m;
        } else {
            hi = m;
        }
    }
    (hi * 100.0).ceil() / 100.0
}

impl Perspective {
    /// The perspective view for rotation angles (degrees), volume `dims`
    /// and eye distance `l` (finite; the parallel view is `View`).
    pub fn new(rotate_deg: [f64; 3], dims: [usize; 3], l: f64) -> Result<Perspective, CoreError> {
        let view = View::new(rotate_deg, dims)?;
        if !l.is_finite() {
            return Err(CoreError::View(format!(
                "eye_distance = {l} is not a finite distance (leave it out, or `inf`, for a \
                 parallel view)"
            )));
        }
        if let Some(why) = not_castable(&view, l) {
            return Err(CoreError::View(format!(
                "eye_distance = {l} {why}; the smallest eye_distance that works for this view is {}",
                min_eye_distance(&view)
            )));
        }
        let eye = view.centre() - l * view.dir;
        let e = eye.to_array();
        let mut regions = Vec::new();
        let mut region_of_axis = [None; 3];
        for k in 0..3 {
            let top = dims[k] as f64 - 1.0;
            if e[k] >= 0.0 && e[k] <= top {
                continue; // no ray of class k meets the volume (checked above)
            }
            if let Some(r) = Self::region(&view, eye, k, e[k] > top) {
                region_of_axis[k] = Some(regions.len());
                regions.push(r);
            }
        }
        if regions.is_empty() {
            return Err(CoreError::View(format!(
                "eye_distance = {l}: no ray from the eye meets the volume"
            )));
        }
        Ok(Perspective {
            view,
            eye_distance: l,
            eye,
            regions,
            region_of_axis,
        })
    }

    /// The region of class `k` (the base plane of axis `k`, `far`: the eye
    /// beyond its last slice), or `None` when none of its rays comes near
    /// the volume.
    fn region(view: &View, eye: DVec3, k: usize, far: bool) -> Option<Region> {
        let others: Vec<usize> = (0..3).filter(|&a| a != k).collect();
        let axes = [others[0], others[1], k];
        let n = axes.map(|a| view.dims[a]);
        let make = |flip: [bool; 3]| {
            let mut v = view.clone();
            v.axes = axes;
            v.flip = flip;
            v.n = n;
            let e = v.to_perm(eye);
            let d = -e.z;
            // Base columns whose rays come within a voxel of the volume
            // (`[−1, n]` at some `w ∈ [0, n_w]`), with |a| ≤ 1 plus an apron.
            let span = |eu: f64, nu: usize| -> Option<(i64, usize)> {
                let at = |x: f64, w: f64| eu + (x - eu) * d / (d + w);
                let nw = n[2] as f64;
                let lo = at(-1.0, 0.0).min(at(-1.0, nw)).floor();
                let hi = at(nu as f64, 0.0).max(at(nu as f64, nw)).ceil();
                let lo = lo.max((eu - d).ceil() - 1.0);
                let hi = hi.min((eu + d).floor() + 1.0);
                (hi >= lo).then(|| (lo as i64, (hi - lo) as usize + 1))
            };
            let (u0, wb) = span(e.x, n[0])?;
            let (v0, hb) = span(e.y, n[1])?;
            Some((v, e, [u0, v0], [wb, hb]))
        };
        let same_frame = axes == view.axes;
        let flip_w = far;
        let (v, e, origin, size) = if same_frame {
            make([view.flip[0], view.flip[1], flip_w])?
        } else {
            // Flip u, v so that the middle ray's slopes are not negative.
            let (_, e0, o0, s0) = make([false, false, flip_w])?;
            let mid = |o: i64, s: usize, ec: f64| (o as f64 + (s as f64 - 1.0) / 2.0) - ec;
            make([
                mid(o0[0], s0[0], e0.x) < 0.0,
                mid(o0[1], s0[1], e0.y) < 0.0,
                flip_w,
            ])?
        };
        let mut reg = Region {
            view: v,
            eye: e,
            origin,
            size,
            shift: [0.0; 2],
        };
        let mid = [0, 1].map(|a| reg.origin[a] as f64 + (reg.size[a] as f64 - 1.0) / 2.0);
        reg.view.dx = reg.slope_u(mid[0]).abs().min(1.0);
        reg.view.dy = reg.slope_v(mid[1]).abs().min(1.0);
        let same = same_frame && reg.view.flip == view.flip;
        reg.view.offset_raw = if same { view.offset_raw } else { 0.0 };
        let [mu, mv] = reg.max_slopes();
        reg.view.offset = reduce_offset(reg.view.offset_raw, eq3_max_offset(mu, mv));
        Some(reg)
    }

    /// The view with every region's rays started `shift` (in `[0, 1)²`)
    /// of a base pixel on: one pass of `k × k` sub-pixel passes (shifts
    /// `(p/k, q/k)`), whose base images interleave into one of `k` times
    /// the resolution (`docs/perspective.md`, sampling).
    pub fn shifted(&self, shift: [f64; 2]) -> Perspective {
        let mut p = self.clone();
        for r in &mut p.regions {
            r.shift = shift;
        }
        p
    }

    /// `F`: pixels per unit of `tan` of the angle off the view direction.
    pub fn focal(&self, size: [usize; 2], zoom: f64) -> f64 {
        let r = self.view.diagonal() / 2.0;
        let l = self.eye_distance;
        let tan = r / (l * l - r * r).sqrt();
        zoom * size[0].min(size[1]) as f64 / 2.0 / tan
    }

    /// The direction (object space, not normalized) of the ray through
    /// pixel `(px, py)`.
    pub fn pixel_ray(&self, px: f64, py: f64, size: [usize; 2], zoom: f64) -> DVec3 {
        let f = self.focal(size, zoom);
        let x = (px + 0.5 - size[0] as f64 / 2.0) / f;
        let y = (py + 0.5 - size[1] as f64 / 2.0) / f;
        self.view.dir + x * self.view.e_col + y * self.view.e_row
    }

    /// Image coordinates (column, row; pixel centres at integers) of an
    /// object point in front of the eye (`None` behind it).
    pub fn project(&self, p: DVec3, size: [usize; 2], zoom: f64) -> Option<[f64; 2]> {
        let q = p - self.eye;
        let t = q.dot(self.view.dir);
        if t <= 0.0 {
            return None;
        }
        let f = self.focal(size, zoom);
        Some([
            q.dot(self.view.e_col) / t * f + size[0] as f64 / 2.0 - 0.5,
            q.dot(self.view.e_row) / t * f + size[1] as f64 / 2.0 - 0.5,
        ])
    }

    /// The class of a ray direction: the axis of its largest component
    /// (ties to the lower axis).
    pub fn class_of(d: DVec3) -> usize {
        let a = d.abs().to_array();
        if a[0] >= a[1] && a[0] >= a[2] {
            0
        } else if a[1] >= a[2] {
            1
        } else {
            2
        }
    }

    /// Where the ray of direction `d` from the eye meets its region's base
    /// plane: the region and the base-image coordinates `(i, j)` (ray and
    /// PRP index, fractional); `None` when no region has its class.
    pub fn base_coords(&self, d: DVec3) -> Option<(usize, [f64; 2])> {
        let k = Self::class_of(d);
        let ri = self.region_of_axis[k]?;
        let r = &self.regions[ri];
        let q = r.dir_to_perm(d);
        if q.z <= 0.0 {
            return None;
        }
        let t = r.depth() / q.z;
        Some((
            ri,
            [
                r.eye.x + t * q.x - r.origin[0] as f64,
                r.eye.y + t * q.y - r.origin[1] as f64,
            ],
        ))
    }

    /// `ρ`: the largest spacing of adjacent rays at the back of a region
    /// over their spacing at its base plane, `(D + n_w) / D`.
    pub fn spacing_ratio(&self) -> f64 {
        self.regions
            .iter()
            .map(|r| (r.depth() + r.view.n[2] as f64) / r.depth())
            .fold(1.0, f64::max)
    }

    /// The eye distance at which the main region (the parallel view's base
    /// plane) has back/front ray spacing `rho > 1`:
    /// `D = n_w / (ρ − 1)`, `L = D + (distance of the base plane from the
    /// centre along d)`, to within the bisection's 1e-9.
    pub fn eye_distance_for_ratio(view: &View, rho: f64) -> f64 {
        let want = view.n[2] as f64 / (rho - 1.0);
        // D grows with L; bisect on the main region's depth.
        let depth = |l: f64| {
            let eye = view.centre() - l * view.dir;
            let w = view.to_perm(eye).z;
            -w
        };
        let (mut lo, mut hi) = (0.0, 1e3 * (view.diagonal() + want));
        for _ in 0..200 {
            let m = 0.5 * (lo + hi);
            if depth(m) < want {
                lo = m;
            } else {
                hi = m;
            }
        }
        0.5 * (lo + hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::view::tilt_then_spin;

    #[test]
    fn on_axis_view_has_one_region_with_the_parallel_frame() {
        let p = Perspective::new([0.0, 0.0, 0.0], [32, 32, 32], 200.0).unwrap();
        assert_eq!(p.regions.len(), 1);
        let r = &p.regions[0];
        assert_eq!(r.view.axes, p.view.axes);
        assert_eq!(r.view.flip, p.view.flip);
        // Eye 200 from the centre (15.5 from the front face): D = 184.5.
        assert!((r.depth() - 184.5).abs() < 1e-9, "{}", r.depth());
        // Every ray of the region has slopes within the apron.
        let [mu, mv] = r.max_slopes();
        assert!(mu < 0.2 && mv < 0.2);
    }

    #[test]
    fn errors_name_eye_distance_and_the_smallest_that_works() {
        let e = Perspective::new([0.0, 0.0, 0.0], [32, 32, 32], 10.0).unwrap_err();
        let m = e.to_string();
        assert!(
            m.contains("eye_distance = 10") && m.contains("bounding sphere"),
            "{m}"
        );
        let v = View::new([0.0, 0.0, 0.0], [32, 32, 32]).unwrap();
        let l = min_eye_distance(&v);
        assert!(m.contains(&format!("{l}")), "{m}");
        assert!(Perspective::new([0.0, 0.0, 0.0], [32, 32, 32], l).is_ok());
        assert!(Perspective::new([0.0, 0.0, 0.0], [32, 32, 32], l - 0.02).is_err());
        for bad in [f64::NAN, f64::INFINITY, -5.0] {
            let e = Perspective::new([0.0, 0.0, 0.0], [32, 32, 32], bad).unwrap_err();
            assert!(e.to_string().contains("eye_distance"), "{e}");
        }
        // A slab view: the eye in the slab of x with x the class of rays.
        let v = View::new([0.0, 80.0, 0.0], [200, 8, 8]).unwrap();
        let l = min_eye_distance(&v);
        assert!(l.is_finite() && l > v.diagonal() / 2.0);
        assert!(Perspective::new([0.0, 80.0, 0.0], [200, 8, 8], l).is_ok());
    }

    #[test]
    fn points_of_a_ray_share_a_pixel_and_base_coords_invert() {
        for rotate in [
            tilt_then_spin(70.0, 30.0),
            tilt_then_spin(70.0, 45.0),
            [35.0, 45.0, 0.0],
        ] {
            let p = Perspective::new(rotate, [40, 36, 30], 90.0).unwrap();
            for (ri, r) in p.regions.iter().enumerate() {
                let o = r.view.offset;
                let (bu, bv) = (
                    r.origin[0] as f64 + r.size[0] as f64 / 2.0,
                    r.origin[1] as f64 + r.size[1] as f64 / 3.0,
                );
                let a = p.project(r.sample_point(bu, bv, 0.0, o), [64, 64], 1.0);
                let b = p.project(r.sample_point(bu, bv, 20.0, o), [64, 64], 1.0);
                let (a, b) = (a.unwrap(), b.unwrap());
                assert!((a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9);
                let d = r.sample_point(bu, bv, 5.0, o) - p.eye;
                if Perspective::class_of(d) == r.view.axes[2] {
                    let (rj, ij) = p.base_coords(d).unwrap();
                    assert_eq!(rj, ri);
                    assert!((ij[0] - (bu - r.origin[0] as f64)).abs() < 1e-9);
                    assert!((ij[1] - (bv - r.origin[1] as f64)).abs() < 1e-9);
                }
            }
        }
    }

    #[test]
    fn corner_views_have_three_regions_and_every_ray_one() {
        let p = Perspective::new(
            tilt_then_spin(54.735610317245346, 45.0),
            [32, 32, 32],
            100.0,
        )
        .unwrap();
        assert_eq!(p.regions.len(), 3, "{:?}", p.region_of_axis);
        // Every pixel ray that meets the volume has a region whose base image
        // contains its coordinates.
        let size = [48, 48];
        let mut hit = 0;
        for py in 0..48 {
            for px in 0..48 {
                let d = p.pixel_ray(px as f64, py as f64, size, 1.0);
                // Does the ray meet the volume box?
                let (lo, hi) = (DVec3::ZERO, DVec3::splat(31.0));
                let inv = d.recip();
                let t0 = (lo - p.eye) * inv;
                let t1 = (hi - p.eye) * inv;
                let tmin = t0.min(t1).max_element();
                let tmax = t0.max(t1).min_element();
                if tmax < tmin {
                    continue;
                }
                hit += 1;
                let (ri, [i, j]) = p.base_coords(d).expect("a region");
                let r = &p.regions[ri];
                assert!(i >= 0.0 && j >= 0.0, "{i} {j}");
                assert!(i <= (r.size[0] - 1) as f64 && j <= (r.size[1] - 1) as f64);
            }
        }
        assert!(hit > 500);
        // The offset is 0 when regions meet.
        assert!(p.regions.iter().all(|r| r.view.offset == 0.0));
    }

    #[test]
    fn ratio_gives_the_depth_it_asks_for() {
        let v = View::new([0.0, 0.0, 0.0], [64, 64, 64]).unwrap();
        let l = Perspective::eye_distance_for_ratio(&v, 2.0);
        let p = Perspective::new([0.0, 0.0, 0.0], [64, 64, 64], l).unwrap();
        assert!((p.regions[0].depth() - 64.0).abs() < 1e-6);
        assert!((p.spacing_ratio() - 2.0).abs() < 1e-6);
        // perspective.md: D = 256 at 256³ is an eye 383.5 from the centre.
        let v = View::new([0.0, 0.0, 0.0], [256, 256, 256]).unwrap();
        let l = Perspective::eye_distance_for_ratio(&v, 2.0);
        assert!((l - 383.5).abs() < 1e-6, "{l}");
    }
}
