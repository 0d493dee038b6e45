//! View geometry for parallel projection (paper §2–3).
//!
//! Object space: voxel centres at integer `(x, y, z)`, the volume centre at
//! `c = (dims − 1) / 2`. The object is rotated by `X` degrees about the x
//! axis first, then `Y` about y, then `Z` about z (`world = Rz·Ry·Rx·(p − c)`);
//! the viewer looks along world +z, image columns run along world +x and
//! image rows along world −y.
//!
//! **Base plane.** The major axis is the object axis along which the view
//! direction `d` has the largest component; its faces are the base plane.
//! The other two axes, in increasing order, are `u` and `v`; `w` runs along
//! the major axis. Each of `u, v, w` is reversed when `d` points to
//! decreasing coordinates, so in these *permuted* coordinates the view
//! direction is `(dx, dy, 1)·|d_w|` with shears `0 ≤ dx, dy ≤ 1`, and rays
//! traverse slices `w = 0, 1, …` front to back. (Eq. 3 then needs only its
//! first case.)
//!
//! **Rays.** The ray of base pixel `(bu, bv)` (integers) is
//! `(bu + dx·w, bv + dy·w, w)`. Base pixels run over
//! `bu ∈ [−ceil(dx·n_w), n_u)` and likewise for `v`, so every ray that meets
//! the volume has one.
//!
//! **Offset.** The sample of slice `s` sits at `w = s + o`. As the paper says
//! (§3), `o` is the major-axis offset of the first uniformly spaced sample
//! (step 1 along `d`) of the ray through the image-plane centre after it
//! enters the base plane; it is then halved until Eq. 3,
//! `o ≤ min(1 − dx, 1 − dy)`, holds (0 when that minimum is 0, i.e. at 45°).
//! The paper does not say how the offset is reduced: halving is our reading.
//!
//! **Anisotropic voxels.** With voxel spacing `σ = (σx, σy, σz)` the object
//! is `world = R·S·(p − c)` with `S = diag(σ) / min(σ)` (so world units are
//! the smallest spacing, and isotropic data of any spacing has `S = I`
//! exactly: [`normalized_scale`]). The hardware still works in voxel index
//! space: the base plane, shears, offset and template come from the ray
//! direction in index space, `ray ∝ S⁻¹·Rᵀ·ẑ` ([`View::ray`]); the warp
//! ([`View::warp_matrix`], through [`View::project`]) absorbs `S`; gradients
//! are taken per index axis and scaled by `S⁻¹` before shading
//! ([`View::scale`]). `dir`, `e_col` and `e_row` stay the rotation's unit
//! vectors (`Rᵀ·ẑ`, `Rᵀ·x̂`, `−Rᵀ·ŷ`): directions in the object's
//! orientation measured in world units, where lights live.

use crate::CoreError;
use glam::{DMat3, DVec3};

/// A parallel view of a volume of given dims.
#[derive(Debug, Clone, PartialEq)]
pub struct View {
    /// Rotation angles in degrees, about x, then y, then z.
    pub rotate_deg: [f64; 3],
    /// Volume extent `[nx, ny, nz]`.
    pub dims: [usize; 3],
    /// `S`: world units per voxel step along each object axis (the voxel
    /// spacing over its smallest component; `[1, 1, 1]` for isotropic data).
    pub scale: [f64; 3],
    /// View direction, the rotation's `Rᵀ·ẑ` (unit, world units).
    pub dir: DVec3,
    /// Image column axis, `Rᵀ·x̂` (unit, world units).
    pub e_col: DVec3,
    /// Image row axis, `−Rᵀ·ŷ` (unit, world units).
    pub e_row: DVec3,
    /// The rays' direction in voxel index space, `S⁻¹·dir` normalized
    /// (`dir` itself when `S = I`): what the base plane and shears follow.
    pub ray: DVec3,
    /// Object axis of `u`, `v`, `w` (`axes[2]` is the major axis).
    pub axes: [usize; 3],
    /// Whether `u`, `v`, `w` run against the object axis.
    pub flip: [bool; 3],
    /// Extents along `u`, `v`, `w`.
    pub n: [usize; 3],
    /// Shear per slice along `u`, in `[0, 1]`.
    pub dx: f64,
    /// Shear per slice along `v`, in `[0, 1]`.
    pub dy: f64,
    /// `|ray_w|`: the index-space distance per slice along a ray is
    /// `1 / |ray_w|` (1 to √3; in world units when isotropic).
    pub dw: f64,
    /// The major-axis offset before Eq. 3 is applied (paper §3).
    pub offset_raw: f64,
    /// The admissible offset (Eq. 3 applied).
    pub offset: f64,
}

fn rot(axis: usize, deg: f64) -> DMat3 {
    let a = deg.to_radians();
    match axis {
        0 => DMat3::from_rotation_x(a),
        1 => DMat3::from_rotation_y(a),
        _ => DMat3::from_rotation_z(a),
    }
}

/// The rotation angles `[X, Y, Z]` (degrees, this module's convention
/// `R = Rz·Ry·Rx`) of an arbitrary rotation matrix.
pub fn euler_of(r: DMat3) -> [f64; 3] {
    // Rows/columns: glam is column-major; r.col(j)[i] = R[i][j].
    let m = |i: usize, j: usize| r.col(j)[i];
    let y = (-m(2, 0)).clamp(-1.0, 1.0).asin();
    let (x, z) = if y.cos().abs() > 1e-12 {
        (m(2, 1).atan2(m(2, 2)), m(1, 0).atan2(m(0, 0)))
    } else {
        // Gimbal lock: put everything in X.
        ((-m(1, 2)).atan2(m(1, 1)), 0.0)
    };
    [x.to_degrees(), y.to_degrees(), z.to_degrees()]
}

/// The paper's §6 views: the volume spun by `spin` degrees about its own
/// z axis (the slice axis; for a CT head the body axis), then tilted by
/// `tilt` degrees about the horizontal (world x) axis — `R = Rx(tilt)·Rz(spin)` —
/// as rotation angles for [`View::new`]. With `tilt = 70` the z axis stands
/// 20° off the image plane and `spin` turns the object about it; at
/// `spin = 45` the x and y components of the view direction are equal, the
/// shear is exactly 1 and Eq. 3 forces `o = 0` (the paper's zero
/// Sheared3D–True3D error at 45°).
pub fn tilt_then_spin(tilt: f64, spin: f64) -> [f64; 3] {
    euler_of(rot(0, tilt) * rot(2, spin))
}

/// Largest offset Eq. 3 admits for shears `dx, dy ≥ 0`.
pub fn eq3_max_offset(dx: f64, dy: f64) -> f64 {
    (1.0 - dx).min(1.0 - dy).max(0.0)
}

/// Reduce an offset until it satisfies Eq. 3 (halving; 0 when nothing else is admissible).
pub fn reduce_offset(o: f64, omax: f64) -> f64 {
    if omax <= 0.0 {
        return 0.0;
    }
    let mut o = o;
    while o > omax {
        o *= 0.5;
    }
    o
}

/// `S` of a voxel spacing: the spacing over its smallest component, each
/// component within `1e-6` of 1 made exactly 1 (so isotropic spacing of any
/// size, as files round it, is `[1, 1, 1]`). Spacing must be positive and
/// finite.
pub fn normalized_scale(spacing: [f64; 3]) -> Result<[f64; 3], CoreError> {
    if spacing.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
        return Err(CoreError::View(format!(
            "voxel spacing {spacing:?} is not three positive finite numbers"
        )));
    }
    let lo = spacing.iter().cloned().fold(f64::MAX, f64::min);
    let s = spacing.map(|x| {
        let r = x / lo;
        if (r - 1.0).abs() < 1e-6 {
            1.0
        } else {
            r
        }
    });
    if s.iter().any(|&r| r > MAX_ANISOTROPY) {
        return Err(CoreError::View(format!(
            "voxel spacing {spacing:?}: one axis is more than {MAX_ANISOTROPY} times another"
        )));
    }
    Ok(s)
}

/// The largest ratio of voxel spacings [`normalized_scale`] accepts.
pub const MAX_ANISOTROPY: f64 = 64.0;

impl View {
    /// The view for rotation angles (degrees) of a volume of `dims` with
    /// isotropic voxels.
    pub fn new(rotate_deg: [f64; 3], dims: [usize; 3]) -> Result<View, CoreError> {
        View::with_spacing(rotate_deg, dims, [1.0; 3])
    }

    /// The view for rotation angles (degrees) of a volume of `dims` whose
    /// voxels are `spacing` apart along x, y, z (any unit; only the ratios
    /// matter).
    pub fn with_spacing(
        rotate_deg: [f64; 3],
        dims: [usize; 3],
        spacing: [f64; 3],
    ) -> Result<View, CoreError> {
        for (k, a) in rotate_deg.iter().enumerate() {
            if !a.is_finite() {
                return Err(CoreError::View(format!(
                    "rotate[{k}] = {a} is not a finite angle"
                )));
            }
        }
        if dims.contains(&0) {
            return Err(CoreError::View(format!("dims {dims:?} has an empty axis")));
        }
        let r = rot(2, rotate_deg[2]) * rot(1, rotate_deg[1]) * rot(0, rotate_deg[0]);
        let rt = r.transpose();
        let dir = (rt * DVec3::Z).normalize();
        let e_col = rt * DVec3::X;
        let e_row = -(rt * DVec3::Y);
        let scale = normalized_scale(spacing)?;
        let ray = if scale == [1.0; 3] {
            dir
        } else {
            (dir / DVec3::from_array(scale)).normalize()
        };
        let da = ray.abs().to_array();
        let major = if da[0] >= da[1] && da[0] >= da[2] {
            0
        } else if da[1] >= da[2] {
            1
        } else {
            2
        };
        let others: Vec<usize> = (0..3).filter(|&a| a != major).collect();
        let axes = [others[0], others[1], major];
        let d = ray.to_array();
        let flip = axes.map(|a| d[a] < 0.0);
        let n = axes.map(|a| dims[a]);
        let dw = da[major];
        // Snap shears within 1e-12 of 0 or 1 (45° and axis views computed
        // through sin/cos) so that Eq. 3 and the templates see them exactly.
        let snap = |x: f64| {
            let x = x.min(1.0);
            if x > 1.0 - 1e-12 {
                1.0
            } else if x < 1e-12 {
                0.0
            } else {
                x
            }
        };
        let dx = snap(da[axes[0]] / dw);
        let dy = snap(da[axes[1]] / dw);
        let mut v = View {
            rotate_deg,
            dims,
            scale,
            dir,
            e_col,
            e_row,
            ray,
            axes,
            flip,
            n,
            dx,
            dy,
            dw,
            offset_raw: 0.0,
            offset: 0.0,
        };
        // Offset: the ray through the image-plane centre, uniform unit steps
        // from the image plane at distance D in front of the centre.
        let c = v.centre();
        let dist = v.image_plane_distance();
        let start = c - dist * ray;
        let w0 = v.to_perm(start).z;
        let t = (-w0 / dw).ceil();
        let o = (w0 + t * dw).clamp(0.0, 1.0);
        v.offset_raw = if o >= 1.0 { 0.0 } else { o };
        v.offset = reduce_offset(v.offset_raw, eq3_max_offset(dx, dy));
        Ok(v)
    }

    /// Volume centre in object space.
    pub fn centre(&self) -> DVec3 {
        DVec3::new(
            self.dims[0] as f64 - 1.0,
            self.dims[1] as f64 - 1.0,
            self.dims[2] as f64 - 1.0,
        ) * 0.5
    }

    /// Whether the voxels are isotropic (`S = I`).
    pub fn is_isotropic(&self) -> bool {
        self.scale == [1.0; 3]
    }

    /// A displacement in world units (in the object's orientation, as
    /// `dir`, `e_col`, `e_row`) as a displacement in voxel index space:
    /// `S⁻¹·v` (exactly `v` when `S = I`).
    #[inline]
    pub fn to_index(&self, v: DVec3) -> DVec3 {
        v / DVec3::from_array(self.scale)
    }

    /// Length of the volume's diagonal, in world units (voxels when
    /// isotropic).
    pub fn diagonal(&self) -> f64 {
        let [a, b, c] = std::array::from_fn(|k| self.dims[k] as f64 * self.scale[k]);
        (a * a + b * b + c * c).sqrt()
    }

    /// Distance of the image plane in front of the centre: outside the volume.
    pub fn image_plane_distance(&self) -> f64 {
        self.diagonal() / 2.0 + 1.0
    }

    /// Object point → permuted `(u, v, w)`.
    pub fn to_perm(&self, p: DVec3) -> DVec3 {
        let p = p.to_array();
        let q: [f64; 3] = std::array::from_fn(|k| {
            let x = p[self.axes[k]];
            if self.flip[k] {
                self.n[k] as f64 - 1.0 - x
            } else {
                x
            }
        });
        DVec3::from_array(q)
    }

    /// Permuted `(u, v, w)` → object point.
    #[inline]
    pub fn to_object(&self, q: DVec3) -> DVec3 {
        self.object_map().to_object(q)
    }

    /// [`View::to_object`] and [`View::sample_point`] with the axis
    /// permutation resolved once, for loops that map a point per sample.
    #[inline]
    pub fn object_map(&self) -> ObjectMap {
        let from: [usize; 3] =
            std::array::from_fn(|j| (0..3).find(|&k| self.axes[k] == j).unwrap_or(j));
        ObjectMap {
            from,
            flip: from.map(|k| self.flip[k]),
            top: from.map(|k| self.n[k] as f64 - 1.0),
            dx: self.dx,
            dy: self.dy,
        }
    }

    /// Integer permuted coordinates → object voxel coordinates.
    #[inline]
    pub fn voxel_of(&self, u: i64, v: i64, w: i64) -> [i64; 3] {
        let q = [u, v, w];
        let mut p = [0i64; 3];
        for k in 0..3 {
            p[self.axes[k]] = if self.flip[k] {
                self.n[k] as i64 - 1 - q[k]
            } else {
                q[k]
            };
        }
        p
    }

    /// First base-plane column / row (`−ceil(dx·n_w)`, `−ceil(dy·n_w)`).
    pub fn base_origin(&self) -> [i64; 2] {
        [
            -((self.dx * self.n[2] as f64).ceil() as i64),
            -((self.dy * self.n[2] as f64).ceil() as i64),
        ]
    }

    /// Base-plane image size `[width, height]`.
    pub fn base_size(&self) -> [usize; 2] {
        let o = self.base_origin();
        [self.n[0] + (-o[0]) as usize, self.n[1] + (-o[1]) as usize]
    }

    /// The sample of slice `s` on the ray of base pixel `(bu, bv)` with
    /// offset `o`, in object space.
    #[inline]
    pub fn sample_point(&self, bu: f64, bv: f64, s: f64, o: f64) -> DVec3 {
        self.object_map().sample_point(bu, bv, s, o)
    }

    /// Pixels per world unit (per voxel when isotropic) of an image of `size` with `zoom`: the diagonal fits
    /// the smaller image side at zoom 1, at every angle.
    pub fn pixels_per_voxel(&self, size: [usize; 2], zoom: f64) -> f64 {
        zoom * size[0].min(size[1]) as f64 / self.diagonal()
    }

    /// Image coordinates (column, row; pixel centres at integers) of an
    /// object point.
    pub fn project(&self, p: DVec3, size: [usize; 2], zoom: f64) -> [f64; 2] {
        let s = self.pixels_per_voxel(size, zoom);
        let q = (p - self.centre()) * DVec3::from_array(self.scale);
        [
            q.dot(self.e_col) * s + size[0] as f64 / 2.0 - 0.5,
            q.dot(self.e_row) * s + size[1] as f64 / 2.0 - 0.5,
        ]
    }

    /// Object point on the image plane for image coordinates (column, row).
    pub fn unproject(&self, px: f64, py: f64, size: [usize; 2], zoom: f64) -> DVec3 {
        let s = self.pixels_per_voxel(size, zoom);
        self.centre()
            + self.to_index(((px + 0.5 - size[0] as f64 / 2.0) / s) * self.e_col)
            + self.to_index(((py + 0.5 - size[1] as f64 / 2.0) / s) * self.e_row)
            - self.to_index(self.image_plane_distance() * self.dir)
    }

    /// The warp: base-plane index `(i, j)` (from [`View::base_origin`]) →
    /// image coordinates, as `[[a, b, t0], [c, d, t1]]`:
    /// `col = a·i + b·j + t0`, `row = c·i + d·j + t1`. Rays are parallel to
    /// the view, so every point of a ray projects to the same pixel.
    pub fn warp_matrix(&self, size: [usize; 2], zoom: f64) -> [[f64; 3]; 2] {
        let o = self.base_origin();
        let at = |i: f64, j: f64| {
            self.project(
                self.to_object(DVec3::new(i + o[0] as f64, j + o[1] as f64, 0.0)),
                size,
                zoom,
            )
        };
        let p0 = at(0.0, 0.0);
        let pi = at(1.0, 0.0);
        let pj = at(0.0, 1.0);
        [
            [pi[0] - p0[0], pj[0] - p0[0], p0[0]],
            [pi[1] - p0[1], pj[1] - p0[1], p0[1]],
        ]
    }
}

/// A view's permuted → object mapping with the axis permutation resolved
/// ([`View::object_map`]): per object axis, the permuted axis along it,
/// whether that runs against it, and `n − 1` along it. The same operations
/// as [`View::to_object`], so the same bits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectMap {
    from: [usize; 3],
    flip: [bool; 3],
    top: [f64; 3],
    dx: f64,
    dy: f64,
}

impl ObjectMap {
    /// Permuted `(u, v, w)` → object point.
    #[inline]
    pub fn to_object(&self, q: DVec3) -> DVec3 {
        // Selects, not stores to a computed index (which a loop calling
        // this per sample would wait on).
        let c = |j: usize| {
            let x = match self.from[j] {
                0 => q.x,
                1 => q.y,
                _ => q.z,
            };
            if self.flip[j] {
                self.top[j] - x
            } else {
                x
            }
        };
        DVec3::new(c(0), c(1), c(2))
    }

    /// [`View::sample_point`].
    #[inline]
    pub fn sample_point(&self, bu: f64, bv: f64, s: f64, o: f64) -> DVec3 {
        let w = s + o;
        self.to_object(DVec3::new(bu + self.dx * w, bv + self.dy * w, w))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The resolved mapping is the permutation and flips, to the bit, for
    /// views along every axis, flipped or not.
    #[test]
    fn object_map_is_the_permutation() {
        let mut seen = std::collections::BTreeSet::new();
        for rotate in [
            [0.0, 0.0, 0.0],
            [70.0, 45.0, 0.0],
            [-30.0, 120.0, 10.0],
            [90.0, 0.0, 200.0],
            [0.0, 90.0, 0.0],
            [180.0, 0.0, 0.0],
            [45.0, 135.0, 270.0],
            [0.0, -90.0, 0.0],
        ] {
            let v = View::new(rotate, [30, 20, 10]).unwrap();
            seen.insert((v.axes[2], v.flip));
            let q = [1.25, -3.5, 7.75];
            let mut p = [0.0; 3];
            for k in 0..3 {
                p[v.axes[k]] = if v.flip[k] {
                    v.n[k] as f64 - 1.0 - q[k]
                } else {
                    q[k]
                };
            }
            assert_eq!(
                v.to_object(DVec3::from_array(q)),
                DVec3::from_array(p),
                "{rotate:?}"
            );
            let w = 4.0 + 0.25;
            let direct = v.to_object(DVec3::new(2.0 + v.dx * w, 3.0 + v.dy * w, w));
            assert_eq!(v.sample_point(2.0, 3.0, 4.0, 0.25), direct, "{rotate:?}");
        }
        let axes: std::collections::BTreeSet<usize> = seen.iter().map(|s| s.0).collect();
        assert!(axes.len() == 3 && seen.len() >= 5, "{seen:?}");
    }

    #[test]
    fn euler_round_trip_and_paper_views() {
        for (tilt, spin) in [
            (70.0, 0.0),
            (70.0, 30.0),
            (70.0, 45.0),
            (70.0, 90.0),
            (90.0, 20.0),
        ] {
            let a = tilt_then_spin(tilt, spin);
            let r = rot(2, a[2]) * rot(1, a[1]) * rot(0, a[0]);
            let want = rot(0, tilt) * rot(2, spin);
            assert!(
                (r - want).abs().to_cols_array().iter().all(|&e| e < 1e-12),
                "{tilt} {spin}"
            );
        }
        let v = View::new(tilt_then_spin(70.0, 45.0), [64, 64, 56]).unwrap();
        assert!(v.dx == 1.0 || v.dy == 1.0, "{} {}", v.dx, v.dy);
        assert_eq!(v.offset, 0.0);
        let v = View::new(tilt_then_spin(70.0, 30.0), [64, 64, 56]).unwrap();
        assert!(v.dx < 1.0 && v.dy < 1.0 && v.offset > 0.0);
    }

    #[test]
    fn view_axis_aligned_has_no_shear() {
        let v = View::new([0.0, 0.0, 0.0], [8, 8, 8]).unwrap();
        assert_eq!(v.axes[2], 2);
        assert_eq!((v.dx, v.dy), (0.0, 0.0));
        assert_eq!(v.base_size(), [8, 8]);
    }

    #[test]
    fn view_45_degrees_gives_offset_zero() {
        let v = View::new([0.0, 45.0, 0.0], [16, 16, 16]).unwrap();
        assert!((v.dx - 1.0).abs() < 1e-12 || (v.dy - 1.0).abs() < 1e-12);
        assert_eq!(v.offset, 0.0);
    }

    #[test]
    fn view_rejects_nan() {
        assert!(View::new([f64::NAN, 0.0, 0.0], [4, 4, 4])
            .unwrap_err()
            .to_string()
            .contains("rotate[0]"));
        assert!(View::new([0.0, f64::INFINITY, 0.0], [4, 4, 4]).is_err());
    }

    #[test]
    fn view_offset_satisfies_eq3_at_all_angles() {
        for a in 0..=90 {
            let v = View::new([70.0, a as f64, 0.0], [32, 30, 28]).unwrap();
            assert!(
                v.offset >= 0.0 && v.offset <= eq3_max_offset(v.dx, v.dy) + 1e-15,
                "angle {a}"
            );
            assert!(v.dx <= 1.0 && v.dy <= 1.0 && v.dx >= 0.0 && v.dy >= 0.0);
        }
    }

    /// Anisotropic voxels: the base plane follows the index-space ray, the
    /// samples of one ray project to one pixel, `project` measures world
    /// distances, and `unproject` lands on the ray; isotropic spacing of
    /// any size is exactly `View::new`.
    #[test]
    fn anisotropic_view_geometry() {
        let iso = View::new([70.0, 30.0, 10.0], [20, 24, 28]).unwrap();
        let iso2 = View::with_spacing([70.0, 30.0, 10.0], [20, 24, 28], [0.7; 3]).unwrap();
        assert_eq!(iso, iso2);
        // A view 60° from z towards x is x-major; with z voxels 4 units
        // deep the index-space ray leans further towards x: its shear along
        // z is 1 / (4·tan 60°).
        let v = View::with_spacing([0.0, 60.0, 0.0], [16, 16, 16], [1.0, 1.0, 4.0]).unwrap();
        let w = View::new([0.0, 60.0, 0.0], [16, 16, 16]).unwrap();
        assert_eq!(w.axes[2], 0);
        assert_eq!(v.axes[2], 0, "{:?}", v.ray);
        // World: d = (sin 60, 0, cos 60)·sign; index: z shrinks by 4.
        let want = (60f64.to_radians().tan() * 4.0).recip();
        assert!((v.dx.max(v.dy) - want).abs() < 1e-12, "{} {}", v.dx, v.dy);
        for rotate in [[70.0, 30.0, 10.0], [10.0, 80.0, -30.0], [0.0, 0.0, 0.0]] {
            let v = View::with_spacing(rotate, [20, 24, 12], [1.0, 1.0, 2.0]).unwrap();
            let a = v.project(v.sample_point(3.0, 4.0, 0.0, 0.0), [64, 64], 1.0);
            let b = v.project(v.sample_point(3.0, 4.0, 9.0, v.offset), [64, 64], 1.0);
            assert!((a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9);
            // A voxel step along z is two world units long, one along x or
            // y one: its image length and its depth make up that length.
            let s = v.pixels_per_voxel([64, 64], 1.0);
            let c = v.centre();
            for (k, len) in [(0, 1.0), (1, 1.0), (2, 2.0)] {
                let mut e = DVec3::ZERO;
                e[k] = 1.0;
                let p0 = v.project(c, [64, 64], 1.0);
                let p1 = v.project(c + e, [64, 64], 1.0);
                let depth = (e * DVec3::from_array(v.scale)).dot(v.dir);
                let img = ((p1[0] - p0[0]).powi(2) + (p1[1] - p0[1]).powi(2)).sqrt() / s;
                assert!(
                    (img * img + depth * depth - len * len).abs() < 1e-9,
                    "{rotate:?} axis {k}"
                );
            }
            // unproject → the ray of that pixel.
            let q = v.unproject(10.0, 20.0, [64, 64], 1.0);
            let p = v.project(q + 5.0 * v.to_index(v.dir), [64, 64], 1.0);
            assert!((p[0] - 10.0).abs() < 1e-9 && (p[1] - 20.0).abs() < 1e-9);
            assert!(v.offset <= eq3_max_offset(v.dx, v.dy) + 1e-15);
        }
        assert!(View::with_spacing([0.0; 3], [4, 4, 4], [1.0, 0.0, 1.0]).is_err());
        assert!(View::with_spacing([0.0; 3], [4, 4, 4], [1.0, f64::NAN, 1.0]).is_err());
        assert!(View::with_spacing([0.0; 3], [4, 4, 4], [1.0, 1.0, 100.0]).is_err());
    }

    #[test]
    fn view_perm_roundtrip_and_ray_direction() {
        let v = View::new([70.0, 30.0, 10.0], [20, 24, 28]).unwrap();
        let p = DVec3::new(3.5, 7.25, 11.0);
        assert!((v.to_object(v.to_perm(p)) - p).length() < 1e-12);
        // Points of one ray project to the same pixel.
        let a = v.project(v.sample_point(3.0, 4.0, 0.0, 0.0), [64, 64], 1.0);
        let b = v.project(v.sample_point(3.0, 4.0, 10.0, 0.3), [64, 64], 1.0);
        assert!((a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9);
    }
}
