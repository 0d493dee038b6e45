//! One frame through the bit-exact pipeline, as Cube-3 computes it for a
//! parallel view (paper §2, §5; `docs/render.md`).
//!
//! 1. TEMPLATE: one discrete ray for the view (steps, weights, offset).
//! 2. PRP fetch: for each base-plane scanline `bv`, the voxels of its
//!    projection ray plane, one beam per slice, sheared into a 2D buffer
//!    `B[s][r] = vol(u0 + r + X[s], bv + Y[s], s)` so every discrete ray is a
//!    column. Outside the volume the buffer holds 0.
//! 3. TRILIN: sample `s` of ray `r` from the buffers of PRP `bv` (x
//!    neighbours `r, r+1`) and PRP `bv + 1` (y neighbours), rows `s` (front)
//!    and `s + 1` (back), weights `wz = o`, `wx[s]`, `wy[s]`.
//! 4. CLASSIFY (compositing only): opacity/colour LUT.
//! 5. RPC: the projection tree over the ray's samples.
//!
//! The pipeline is assembled from the projection: no CLASSIFY for MIP,
//! MinIP, x-ray and first opaque. Exact skipping (`skip = true`): samples
//! whose eight voxels all lie outside the volume are 0 without evaluating
//! TRILIN (its output for zero inputs is exactly 0); RPC nodes with a
//! transparent child or an opaque left child are not evaluated; blocks of
//! rays that cannot hold a visible sample (or, with a gradient, a gradient
//! neighbour of one; or, for MIP, a sample above their rays' running
//! maxima) are not interpolated (`Select`); and a ray's samples behind an
//! exactly opaque subtree of its tree are taken as transparent
//! (`StreamTree`). The result is bit-identical with `skip = false`
//! (tested); `docs/performance.md` has the measurements.

use crate::abc::{Abc, Abc10In, Abc26In, Abc6In};
use crate::classify::Classify;
use crate::fx::Quant;
use crate::rpc::{self, TreeOps};
use crate::shade::{Phong, Shade, ShadeView};
use crate::template::{Template, TemplateUnit};
use crate::trilin::{Trilin, TrilinIn};
use cube3_core::gradient::{self, Method, Stencil};
use cube3_core::view::View;
use cube3_core::volume::Volume;
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::time::Instant;

/// The projection as the RPC computes it.
#[derive(Debug, Clone, PartialEq)]
pub enum RtlProjection {
    /// Eq. 1 compositing with this classification and node rounding.
    Composite {
        /// The classification LUT.
        classify: Classify,
        /// Rounding of the Eq. 1 nodes.
        quant: Quant,
    },
    /// Maximum sample.
    Mip,
    /// Minimum sample over samples whose neighbourhood is inside the volume.
    MinIp,
    /// Sum of samples / number of slices.
    Xray,
    /// First sample `≥ threshold` (raw sample units).
    FirstOpaque {
        /// Threshold in raw sample units (`G` fraction bits).
        threshold: u32,
    },
}

/// The assembled pipeline.
#[derive(Debug, Clone)]
pub struct Pipeline {
    /// Template generator.
    pub template: TemplateUnit,
    /// Interpolation unit.
    pub trilin: Trilin,
    /// Projection (and classification when compositing).
    pub projection: RtlProjection,
    /// Exact skipping on (see the module docs).
    pub skip: bool,
    /// ABC (and SHADE) when something reads a gradient; `None` otherwise
    /// (compositing only).
    pub gradient: Option<GradientStage>,
}

/// The gradient units of a compositing pipeline: ABC, then SHADE's
/// transform and magnitude, then (when lit) SHADE's Phong datapath. Opacity
/// comes from a 2D CLASSIFY table when `mag_edges` is set.
#[derive(Debug, Clone)]
pub struct GradientStage {
    /// The ABC unit.
    pub abc: Abc,
    /// Its neighbourhood.
    pub method: Method,
    /// The SHADE unit (transform, magnitude, Phong).
    pub shade: Shade,
    /// Phong coefficients and the eye-space light; `None`: unlit (the
    /// gradient only modulates opacity).
    pub lighting: Option<(Phong, [f64; 3])>,
    /// Gradient-magnitude bin edges (data units per voxel, increasing) of
    /// the 2D opacity table; `None`: opacity by density only.
    pub mag_edges: Option<Vec<f64>>,
}

/// Per-frame constants of the gradient units (host side).
#[derive(Debug, Clone)]
pub struct GradView {
    /// SHADE's per-view constants.
    pub sv: ShadeView,
    /// Squared magnitude bin edges (raw `q` units).
    pub edges_sq: Vec<u128>,
    /// The 10-neighbourhood's resampling weights (W bits).
    pub wu: u32,
    /// See `wu`.
    pub wv: u32,
}

impl GradientStage {
    /// The per-view constants for `view`.
    pub fn setup(&self, view: &View) -> GradView {
        let st = Stencil::new(self.method, view.dx, view.dy);
        let m = st.m.inverse();
        let t = [0, 1, 2].map(|r| m.row(r).to_array());
        let (phong, light) = self.lighting.unwrap_or((
            Phong {
                ambient: 0.0,
                diffuse: 0.0,
                specular: 0.0,
                shininess: 1,
            },
            [0.0, 0.0, 1.0],
        ));
        let (l, h) = gradient::light_dirs(view, light);
        let l = gradient::object_to_perm(view, l).to_array();
        let h = gradient::object_to_perm(view, h).to_array();
        let sv = self
            .shade
            .view(t, l, h, phong)
            .expect("stencil coefficients are below 2 and the lighting was validated");
        let w = self.abc.params().weight_bits;
        let q = |x: f64| ((x * (w as f64).exp2()).round() as u32).min((1 << w) - 1);
        GradView {
            sv,
            edges_sq: self
                .mag_edges
                .as_ref()
                .map(|e| self.shade.edges_sq(e))
                .unwrap_or_default(),
            wu: q(st.t_u),
            wv: q(st.t_v),
        }
    }

    /// The ABC differences of sample `(s, r)` of the middle plane; `at(p, s,
    /// r)` reads plane `p ∈ {0: below, 1: current, 2: above}` (0 outside).
    #[inline(always)]
    pub fn differences(
        &self,
        gv: &GradView,
        at: impl Fn(usize, i64, i64) -> u32,
        s: i64,
        r: i64,
    ) -> [i64; 3] {
        let o = match self.method {
            Method::N6 => self.abc.eval6(&Abc6In {
                um: at(1, s, r - 1),
                up: at(1, s, r + 1),
                vm: at(0, s, r),
                vp: at(2, s, r),
                rm: at(1, s - 1, r),
                rp: at(1, s + 1, r),
            }),
            Method::N26 => self.abc.eval26(&Abc26In {
                p: std::array::from_fn(|n| {
                    let (i, j, k) = ((n % 3) as i64 - 1, (n / 3) % 3, (n / 9) as i64 - 1);
                    at(j, s + k, r + i)
                }),
            }),
            Method::N10 => self.abc.eval10(&Abc10In {
                rm: at(1, s - 1, r),
                rp: at(1, s + 1, r),
                um: [at(1, s, r - 1), at(1, s + 1, r - 1)],
                up: [at(1, s, r + 1), at(1, s - 1, r + 1)],
                vm: [at(0, s, r), at(0, s + 1, r)],
                vp: [at(2, s, r), at(2, s - 1, r)],
                wu: gv.wu,
                wv: gv.wv,
            }),
        };
        [o.du, o.dv, o.dr]
    }
}

/// Per-unit operation counts of one frame.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Ops {
    /// Unit name → operations.
    pub units: BTreeMap<&'static str, u64>,
    /// Samples skipped exactly (outside the volume).
    pub samples_skipped: u64,
    /// RPC nodes skipped exactly.
    pub nodes_skipped: u64,
    /// Where the frame's time went, nanoseconds by stage (see
    /// [`Frame::ops`]): `transpose` (or `beams`, the beam maxima of data
    /// that needs no transpose), `rows` (with the roots' conversion to
    /// pixels), `finish` are wall-clock; `fetch`, `maxima`, `trilin`,
    /// `project` are summed over the worker threads running the rows.
    pub stage_ns: BTreeMap<&'static str, u64>,
}

impl Ops {
    fn add(&mut self, o: &Ops) {
        for (k, v) in &o.units {
            *self.units.entry(k).or_insert(0) += v;
        }
        self.samples_skipped += o.samples_skipped;
        self.nodes_skipped += o.nodes_skipped;
        for (k, v) in &o.stage_ns {
            *self.stage_ns.entry(k).or_insert(0) += v;
        }
    }
    /// Add the time since `t0` to `stage`.
    #[inline(always)]
    fn lap(&mut self, stage: &'static str, t0: Instant) {
        self.lap_to(stage, t0);
    }
    /// [`Ops::lap`], returning now.
    #[inline(always)]
    fn lap_to(&mut self, stage: &'static str, t0: Instant) -> Instant {
        let now = Instant::now();
        *self.stage_ns.entry(stage).or_insert(0) += (now - t0).as_nanos() as u64;
        now
    }
    fn count(&mut self, unit: &'static str, n: u64) {
        *self.units.entry(unit).or_insert(0) += n;
    }
}

/// A base-plane image: pixels in `[0, 1]` RGB, row-major, `size` from
/// [`View::base_size`].
#[derive(Debug, Clone, PartialEq)]
pub struct BaseImage {
    /// `[width, height]`.
    pub size: [usize; 2],
    /// Pixels.
    pub pixels: Vec<[f64; 3]>,
    /// The raw root value of every ray (compositing: `[α, r, g, b]`; others:
    /// `[value, 0, 0, 0]`), for bit-exact comparisons.
    pub raw: Vec<[u64; 4]>,
}

/// Result of one frame.
#[derive(Debug, Clone)]
pub struct Frame {
    /// The base-plane image.
    pub base: BaseImage,
    /// What each unit did.
    pub ops: Ops,
    /// The template used.
    pub template: Template,
}

/// An element of the transposed copy: the voxels in 16 bits, or in 8 bits
/// when the volume's are 8-bit (half the copy's memory traffic).
trait Cell: Copy + Default + Send + Sync {
    /// The voxel `v` (which fits).
    fn from_voxel(v: u16) -> Self;
    /// Store the eight 16-bit lanes of `v` at `p` (unaligned).
    ///
    /// # Safety
    /// `p` is valid for eight elements.
    #[cfg(target_arch = "x86_64")]
    unsafe fn store8(p: *mut Self, v: std::arch::x86_64::__m128i);
}

impl Cell for u16 {
    fn from_voxel(v: u16) -> Self {
        v
    }
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn store8(p: *mut Self, v: std::arch::x86_64::__m128i) {
        // SAFETY: the caller's; SSE2 is part of x86-64.
        unsafe { std::arch::x86_64::_mm_storeu_si128(p.cast(), v) }
    }
}

impl Cell for u8 {
    fn from_voxel(v: u16) -> Self {
        v as u8
    }
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn store8(p: *mut Self, v: std::arch::x86_64::__m128i) {
        use std::arch::x86_64::*;
        // SAFETY: the caller's; SSE2 is part of x86-64. Lanes of at most
        // 255 pack to their bytes exactly.
        unsafe { _mm_storel_epi64(p.cast(), _mm_packus_epi16(v, v)) }
    }
}

/// The voxels a frame fetches beams from: 16-bit, or an 8-bit copy.
#[derive(Clone, Copy)]
enum Voxels<'a> {
    Wide(&'a [u16]),
    Narrow(&'a [u8]),
}

/// A frame's transposed copy, handed back to its pool when the frame ends.
enum Transposed {
    Wide(Vec<u16>),
    Narrow(Vec<u8>),
}

/// The volume with x and y exchanged: `t[y + ny·(x + nx·z)] = v[x + nx·(y + ny·z)]`,
/// written into `t` (resized as needed; 8-bit cells take the low byte),
/// and the largest voxel of each of `t`'s rows (the beams along y):
/// `beams[x + nx·z] = max_y v[x + nx·(y + ny·z)]`.
///
/// With `skip = (t, d)` (a frame skipping beams, [`Scratch::plan_beams`]
/// with threshold `t` and reach `d`), only the columns a PRP may fetch are
/// copied: the 8-column groups ([`near_groups`]) within ±`d` columns and
/// ±`2d` planes of a beam reaching `t` (a beam within ±`d` PRPs and ±`d`
/// slices of a fetched one: major axis x, slices are planes of x and PRPs
/// run along z, and the template's Y steps by at most one per slice). The
/// other rows of `t` keep what they held; debug builds fill them with
/// `poison`, so that a frame reading one would change its image. A run
/// takes each plane's maxima `2d` planes before it copies the plane (the
/// copy of plane `z` needs the maxima up to `z + 2d`), so the copy reads
/// voxels the maxima have just brought into cache.
fn transpose_xy<C: Cell>(
    vol: &Volume,
    t: &mut Vec<C>,
    beams: &mut Vec<u16>,
    skip: Option<(u32, usize)>,
    poison: C,
) {
    let [nx, ny, nz] = vol.dims;
    let plane = nx * ny;
    t.resize(vol.data.len(), C::default());
    beams.clear();
    beams.resize(nx * nz, 0);
    let Some((th, d)) = skip else {
        let planes = t.par_chunks_mut(plane).zip(beams.par_chunks_mut(nx));
        planes.enumerate().for_each(|(z, (dst, bz))| {
            let src = &vol.data[z * plane..(z + 1) * plane];
            transpose_plane_any(src, dst, Some(bz), None, nx, ny);
        });
        return;
    };
    // Runs of planes, each swept in order with its own maxima of the `2d`
    // planes either side.
    const RUN: usize = 32;
    let ng = nx.div_ceil(TILE);
    let runs = t
        .par_chunks_mut(RUN * plane)
        .zip(beams.par_chunks_mut(RUN * nx));
    runs.enumerate().for_each(|(c, (dst, bz))| {
        let (z0, z1) = (c * RUN, (c * RUN + RUN).min(nz));
        let (h0, h1) = (z0.saturating_sub(2 * d), (z1 + 2 * d).min(nz));
        // Maxima and near groups of planes `h0..h1`.
        let mut maxima = vec![0u16; (h1 - h0) * nx];
        let mut near = vec![false; (h1 - h0) * ng];
        let mut need = vec![false; ng];
        let mut next = z0;
        let mut copy = |z: usize, near: &[bool], need: &mut [bool]| {
            need.fill(false);
            for q in z.saturating_sub(2 * d).max(h0)..(z + 2 * d + 1).min(h1) {
                for (o, &h) in need.iter_mut().zip(&near[(q - h0) * ng..(q - h0 + 1) * ng]) {
                    *o |= h;
                }
            }
            let src = &vol.data[z * plane..(z + 1) * plane];
            let dst = &mut dst[(z - z0) * plane..(z - z0 + 1) * plane];
            transpose_plane_any(src, dst, None, Some(need), nx, ny);
            if cfg!(debug_assertions) {
                for (x, row) in dst.chunks_mut(ny).enumerate() {
                    if !need[x / TILE] {
                        row.fill(poison);
                    }
                }
            }
        };
        for z in h0..h1 {
            let m = &mut maxima[(z - h0) * nx..(z - h0 + 1) * nx];
            column_maxima(&vol.data[z * plane..(z + 1) * plane], m);
            near_groups(m, th, d, &mut near[(z - h0) * ng..(z - h0 + 1) * ng]);
            while next < z1 && next + 2 * d <= z {
                copy(next, &near, &mut need);
                next += 1;
            }
        }
        while next < z1 {
            copy(next, &near, &mut need);
            next += 1;
        }
        bz.copy_from_slice(&maxima[(z0 - h0) * nx..(z1 - h0) * nx]);
    });
}

/// [`transpose_plane`], in AVX2 where the CPU has it.
#[inline(always)]
fn transpose_plane_any<C: Cell>(
    src: &[u16],
    dst: &mut [C],
    bz: Option<&mut [u16]>,
    need: Option<&[bool]>,
    nx: usize,
    ny: usize,
) {
    #[cfg(target_arch = "x86_64")]
    if wide_lanes() {
        // SAFETY: the CPU has the features (checked by `wide_lanes`).
        unsafe { transpose_plane_avx2(src, dst, bz, need, nx, ny) };
        return;
    }
    transpose_plane(src, dst, bz, need, nx, ny)
}

/// `bz[x] = max_y src[x + nx·y]` for a plane `src` of rows of `nx = bz.len()`
/// (rows maxed lane by lane; AVX2 where the CPU has it).
fn column_maxima(src: &[u16], bz: &mut [u16]) {
    #[inline(always)]
    fn plain(src: &[u16], bz: &mut [u16]) {
        bz.fill(0);
        for row in src.chunks_exact(bz.len()) {
            for (m, &v) in bz.iter_mut().zip(row) {
                *m = (*m).max(v);
            }
        }
    }
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn wide(src: &[u16], bz: &mut [u16]) {
        plain(src, bz)
    }
    #[cfg(target_arch = "x86_64")]
    if wide_lanes() {
        // SAFETY: the CPU has the features (checked by `wide_lanes`).
        unsafe { wide(src, bz) };
        return;
    }
    plain(src, bz)
}

/// `out[g]`: whether a column of group `g` (columns `8g .. 8g + 8`) lies
/// within ±`d` columns of a beam whose maximum (`bz`) reaches `t`.
fn near_groups(bz: &[u16], t: u32, d: usize, out: &mut [bool]) {
    out.fill(false);
    let n = bz.len();
    for (x, &m) in bz.iter().enumerate() {
        if m as u32 >= t {
            let (g0, g1) = (x.saturating_sub(d) / TILE, (x + d).min(n - 1) / TILE);
            out[g0..=g1].fill(true);
        }
    }
}

/// Tile side of the transpose, and the width of a column group of
/// [`needed_groups`].
const TILE: usize = 8;

/// One z-plane of [`transpose_xy`]: `src` (`nx × ny`, x fastest) into
/// `dst` (y fastest) — with `need`, the columns of the groups it sets —
/// and, with `bz`, `bz[x]` = the largest voxel of column `x`.
#[inline(always)]
fn transpose_plane<C: Cell>(
    src: &[u16],
    dst: &mut [C],
    mut bz: Option<&mut [u16]>,
    need: Option<&[bool]>,
    nx: usize,
    ny: usize,
) {
    // 8×8 tiles (in-register on x86-64); the ragged edges go element by
    // element. A tile's rows are eight y of the same x: their lane-wise
    // maximum is what the tile adds to its eight beams.
    const T: usize = TILE;
    let (fx, fy) = (nx - nx % T, ny - ny % T);
    for y0 in (0..fy).step_by(T) {
        for x0 in (0..fx).step_by(T) {
            if need.is_some_and(|n| !n[x0 / T]) {
                continue;
            }
            let rows: [&[u16; T]; T] = std::array::from_fn(|dy| {
                let o = x0 + nx * (y0 + dy);
                src[o..o + T].try_into().expect("tile row")
            });
            if let Some(bz) = bz.as_deref_mut() {
                let b: &mut [u16; T] = (&mut bz[x0..x0 + T]).try_into().expect("tile beams");
                for r in rows {
                    for (m, &v) in b.iter_mut().zip(r) {
                        *m = (*m).max(v);
                    }
                }
            }
            let cols = transpose8(rows);
            for (dx, c) in cols.iter().enumerate() {
                let o = y0 + ny * (x0 + dx);
                for (d, &v) in dst[o..o + T].iter_mut().zip(c) {
                    *d = C::from_voxel(v);
                }
            }
        }
    }
    transpose_edges(src, dst, bz, need, [nx, ny], [fx, fy]);
}

/// The ragged edges of a plane's transpose (outside the whole 8×8 tiles,
/// which end at `fx`, `fy`), element by element.
#[inline(always)]
fn transpose_edges<C: Cell>(
    src: &[u16],
    dst: &mut [C],
    mut bz: Option<&mut [u16]>,
    need: Option<&[bool]>,
    [nx, ny]: [usize; 2],
    [fx, fy]: [usize; 2],
) {
    for y in 0..ny {
        let xs = if y < fy { fx..nx } else { 0..nx };
        for x in xs {
            if need.is_some_and(|n| !n[x / TILE]) {
                continue;
            }
            let v = src[x + nx * y];
            dst[y + ny * x] = C::from_voxel(v);
            if let Some(bz) = bz.as_deref_mut() {
                bz[x] = bz[x].max(v);
            }
        }
    }
}

/// [`transpose_plane`] for AVX2 CPUs: each 8×8 tile is loaded, maximized
/// into its beams and transposed in registers, with the bounds checked
/// once per plane instead of once per tile row.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn transpose_plane_avx2<C: Cell>(
    src: &[u16],
    dst: &mut [C],
    bz: Option<&mut [u16]>,
    need: Option<&[bool]>,
    nx: usize,
    ny: usize,
) {
    use std::arch::x86_64::*;
    const T: usize = TILE;
    assert!(src.len() == nx * ny && dst.len() == nx * ny);
    assert!(bz.as_ref().is_none_or(|b| b.len() == nx));
    assert!(need.is_none_or(|n| n.len() == nx.div_ceil(T)));
    let (fx, fy) = (nx - nx % T, ny - ny % T);
    let mut bz = bz;
    let (sp, dp) = (src.as_ptr(), dst.as_mut_ptr());
    let bp = bz.as_deref_mut().map(|b| b.as_mut_ptr());
    for y0 in (0..fy).step_by(T) {
        for x0 in (0..fx).step_by(T) {
            if need.is_some_and(|n| !n[x0 / T]) {
                continue;
            }
            // SAFETY: `x0 + 8 ≤ nx` and `y0 + 8 ≤ ny`, so rows `y0 + k` of
            // columns `x0..x0 + 8` lie in `src` (`nx · ny`), rows `x0 + k`
            // of columns `y0..y0 + 8` in `dst`, and `x0..x0 + 8` in `bz`
            // (lengths asserted above; `bp` is `bz`'s, not used once `bz`
            // is passed on); the loads and stores are unaligned.
            unsafe {
                let mut a = [_mm_setzero_si128(); T];
                for (k, r) in a.iter_mut().enumerate() {
                    *r = _mm_loadu_si128(sp.add(x0 + nx * (y0 + k)).cast());
                }
                if let Some(bp) = bp {
                    let m = a.iter().fold(_mm_loadu_si128(bp.add(x0).cast()), |m, &r| {
                        _mm_max_epu16(m, r)
                    });
                    _mm_storeu_si128(bp.add(x0).cast(), m);
                }
                for (k, v) in transpose_regs(a).iter().enumerate() {
                    C::store8(dp.add(y0 + ny * (x0 + k)), *v);
                }
            }
        }
    }
    transpose_edges(src, dst, bz, need, [nx, ny], [fx, fy]);
}

/// The largest voxel of each contiguous row of `n0` voxels of `data` (the
/// beams when they run along the data's first axis), into `out`.
fn row_beams(data: &[u16], n0: usize, out: &mut Vec<u16>) {
    const ROWS: usize = 256;
    out.clear();
    out.resize(data.len() / n0, 0);
    out.par_chunks_mut(ROWS)
        .zip(data.par_chunks(ROWS * n0))
        .for_each(|(o, d)| {
            for (m, row) in o.iter_mut().zip(d.chunks_exact(n0)) {
                *m = row.iter().fold(0, |a, &v| a.max(v));
            }
        });
}

/// The transpose of an 8×8 tile given as its rows: `out[c][r] = rows[r][c]`.
#[inline(always)]
fn transpose8(rows: [&[u16; 8]; 8]) -> [[u16; 8]; 8] {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::*;
        let mut out = [[0u16; 8]; 8];
        // SAFETY: every pointer is to a whole `[u16; 8]` (16 bytes); the
        // loads and stores are unaligned; SSE2 is always present on x86-64.
        unsafe {
            let a: [__m128i; 8] = std::array::from_fn(|k| _mm_loadu_si128(rows[k].as_ptr().cast()));
            for (o, v) in out.iter_mut().zip(transpose_regs(a)) {
                _mm_storeu_si128(o.as_mut_ptr().cast(), v);
            }
        }
        out
    }
    #[cfg(not(target_arch = "x86_64"))]
    std::array::from_fn(|c| std::array::from_fn(|r| rows[r][c]))
}

/// The transpose of eight rows of eight 16-bit lanes held in registers:
/// three rounds of interleaves (16-, 32-, 64-bit; SSE2, part of x86-64).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn transpose_regs(a: [std::arch::x86_64::__m128i; 8]) -> [std::arch::x86_64::__m128i; 8] {
    use std::arch::x86_64::*;
    // One round: output `2k` / `2k + 1` interleaves the low / high halves
    // of inputs `pairs[k]`.
    fn round(
        x: [__m128i; 8],
        pairs: [(usize, usize); 4],
        lo: impl Fn(__m128i, __m128i) -> __m128i,
        hi: impl Fn(__m128i, __m128i) -> __m128i,
    ) -> [__m128i; 8] {
        std::array::from_fn(|k| {
            let (i, j) = pairs[k / 2];
            if k % 2 == 0 {
                lo(x[i], x[j])
            } else {
                hi(x[i], x[j])
            }
        })
    }
    // SAFETY: SSE2 is always present on x86-64; register operations only.
    unsafe {
        let b = round(
            a,
            [(0, 1), (2, 3), (4, 5), (6, 7)],
            |x, y| _mm_unpacklo_epi16(x, y),
            |x, y| _mm_unpackhi_epi16(x, y),
        );
        let c = round(
            b,
            [(0, 2), (1, 3), (4, 6), (5, 7)],
            |x, y| _mm_unpacklo_epi32(x, y),
            |x, y| _mm_unpackhi_epi32(x, y),
        );
        round(
            c,
            [(0, 4), (1, 5), (2, 6), (3, 7)],
            |x, y| _mm_unpacklo_epi64(x, y),
            |x, y| _mm_unpackhi_epi64(x, y),
        )
    }
}

/// The transpose buffer, kept between frames so its pages are not faulted
/// in again every frame (its contents are rewritten every frame: nothing
/// computed from a volume carries over).
static TRANSPOSE_BUF: std::sync::Mutex<Vec<u16>> = std::sync::Mutex::new(Vec::new());

/// The same for 8-bit volumes' 8-bit copies.
static TRANSPOSE_BUF8: std::sync::Mutex<Vec<u8>> = std::sync::Mutex::new(Vec::new());

/// Whether this CPU runs the frame loops compiled for AVX2 (the frame's
/// integer loops — maxima, folds, compositing nodes, ABC, SHADE — then use
/// 256-bit lanes and unsigned 16/32-bit min/max, which the x86-64 baseline
/// lacks). The operations are the same integer operations either way, so the
/// bits are the same; the test `frames_are_the_same_without_wide_lanes`
/// (`tests/tests/render.rs`) renders on both paths and compares.
fn wide_lanes() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        WIDE_LANES.load(std::sync::atomic::Ordering::Relaxed)
            && std::is_x86_feature_detected!("avx2")
            && std::is_x86_feature_detected!("bmi1")
            && std::is_x86_feature_detected!("bmi2")
            && std::is_x86_feature_detected!("lzcnt")
            && std::is_x86_feature_detected!("popcnt")
    }
    #[cfg(not(target_arch = "x86_64"))]
    false
}

/// Whether [`wide_lanes`] may use AVX2 (a test switches it off to
/// compare the baseline path).
static WIDE_LANES: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(true);

/// Allow (default) or forbid the AVX2 build of the frame loops; with
/// `false` every frame runs the x86-64 baseline build. For the test that
/// both give the same bits, and for timing one against the other.
pub fn set_wide_lanes(allowed: bool) {
    WIDE_LANES.store(allowed, std::sync::atomic::Ordering::Relaxed);
}

/// Whether compositing frames skip the beams no picked block reads (a
/// test switches it off to compare).
static BEAM_SKIP: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(true);

/// Allow (default) or forbid skipping, in compositing frames with
/// skipping, the fetch and block maxima of beams whose voxels are all below
/// the first visible density and that no picked block reads. The image,
/// and every unit count but `prp_fetch` (voxels fetched), are the same
/// either way; for the test that shows it, and for timing.
pub fn set_beam_skip(allowed: bool) {
    BEAM_SKIP.store(allowed, std::sync::atomic::Ordering::Relaxed);
}

/// Rays per block in the projection trees.
const BLOCK: usize = 16;

fn wb_blocks(wb: usize) -> usize {
    wb.div_ceil(BLOCK)
}

/// For each buffer row `$s` (`$cols` voxels of `$buf`, as `$row`) and its
/// `$per` outputs `$o` of `$out`: `$body`; rows without `$hot[$s]` get
/// zeros instead. (A macro, so the body is inlined where it is written: a
/// closure handed to a helper was not.)
macro_rules! hot_rows {
    ($buf:expr, $cols:expr, $out:expr, $per:expr, $hot:expr, |$s:ident, $row:ident, $o:ident| $body:block) => {
        for ($s, ($row, $o)) in $buf.chunks_exact($cols).zip($out.chunks_exact_mut($per)).enumerate() {
            if $hot.is_some_and(|h: &[bool]| !h[$s]) {
                $o.fill(Default::default());
            } else $body
        }
    };
}

/// Largest voxel of columns `16b − left ..= 16b + 15 + right` of every
/// buffer row of PRP `j` (`out`: a row of `nb` per buffer row). With
/// `hot` ([`Geo::hot_beams`] for a threshold `t`), rows `s` without
/// `hot[s]` get 0 instead: every voxel there is below `t`, so the maxima
/// compare with `t` the same way.
#[inline(always)]
fn row_maxima(
    buf: &[u16],
    geo: &Geo,
    j: usize,
    (left, right): (usize, usize),
    hot: Option<&[bool]>,
    out: &mut [u16],
) {
    let cols = geo.wb + 1;
    let nb = wb_blocks(cols - 1);
    hot_rows!(buf, cols, out, nb, hot, |s, row, m| {
        // Only blocks reaching the beam's in-volume columns can be non-zero.
        let (lo, hi) = geo.beam_span(j, s);
        let (b0, b1) = block_span(lo, hi, nb);
        m[..b0].fill(0);
        m[b1..].fill(0);
        // Whole 16-column chunks reduce in vector registers; the columns
        // beyond a block's chunk are read one by one.
        let (chunks, tail) = row.as_chunks::<BLOCK>();
        let at = |c: usize| row.get(c).copied().unwrap_or(0);
        for (b, x) in m.iter_mut().enumerate().take(b1).skip(b0) {
            let mut v = match chunks.get(b) {
                Some(c) => c.iter().fold(0, |a, &v| a.max(v)),
                None => tail.iter().fold(0, |a, &v| a.max(v)),
            };
            for l in 1..=left.min(b * BLOCK) {
                v = v.max(at(b * BLOCK - l));
            }
            for r in 0..right {
                v = v.max(at((b + 1) * BLOCK + r));
            }
            *x = v;
        }
    });
}

/// Largest voxel of columns `16b ..= 16b + 16` (the voxels the samples of
/// block `b` read) of every buffer row (`hot`: see [`row_maxima`]).
#[inline(always)]
fn beam_maxima(buf: &[u16], geo: &Geo, j: usize, hot: Option<&[bool]>, out: &mut [u16]) {
    row_maxima(buf, geo, j, (0, 1), hot, out);
}

/// The blocks `b0..b1` (of `nb`) whose windows, columns `16b − 1 ..=
/// 16b + 17`, may reach columns `lo..hi` (a superset; empty when `lo ≥ hi`).
#[inline(always)]
fn block_span(lo: usize, hi: usize, nb: usize) -> (usize, usize) {
    if lo >= hi {
        return (0, 0);
    }
    let b0 = (lo.saturating_sub(BLOCK + 2) / BLOCK).min(nb);
    let b1 = (hi / BLOCK + 2).min(nb);
    (b0, b1.max(b0))
}

/// For every slice `s < nw` and block `b` of a PRP buffer (`nw + 1` rows
/// of `cols`): whether a voxel of columns `16b − 1 ..= 16b + 17` of rows
/// `s − 1 ..= s + 2` (clipped to the buffer) reaches `t` — bit `b` of word
/// `s · words + b / 64` of `out` (`words = ⌈nb / 64⌉`). Those voxels bound
/// every voxel that the samples of block `b`, one ray to either side, in
/// slices `s − 1 ..= s + 1` of either plane this PRP borders read. Each
/// buffer row's voxels are compared with `t` once ([`row_block_bits`]),
/// then the rows' bits are ORed. Rows without `hot[s]` ([`Geo::hot_beams`]
/// for `t`) hold no voxel reaching `t` and are not read. `col_bits` is
/// scratch (`⌈cols / 64⌉`), `row_bits` too (`(nw + 1) × words`).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn dilated_bits<const WIDE: bool>(
    buf: &[u16],
    geo: &Geo,
    t: u32,
    hot: Option<&[bool]>,
    col_bits: &mut [u64],
    row_bits: &mut [u64],
    out: &mut [u64],
) {
    let (nw, cols) = (geo.nw, geo.wb + 1);
    let nb = wb_blocks(geo.wb);
    let words = nb.div_ceil(64);
    hot_rows!(buf, cols, row_bits, words, hot, |_s, row, w| {
        row_block_bits::<1, 2, WIDE>(row, t, nb, col_bits, w)
    });
    for (s, o) in out.chunks_exact_mut(words).enumerate().take(nw) {
        let (r0, r1) = (s.saturating_sub(1), (s + 2).min(nw));
        o.fill(0);
        for r in r0..=r1 {
            for (x, &y) in o.iter_mut().zip(&row_bits[r * words..(r + 1) * words]) {
                *x |= y;
            }
        }
    }
}

/// Bit `b` of `out` (`nb` bits): whether a voxel of columns `16b − L ..=
/// 16b + 15 + R` of `row` reaches `t` (columns outside `row` count as 0).
/// The columns' comparisons are a bit set (`col`, `⌈len / 64⌉` words:
/// [`bits_at_least`]); ORed with itself shifted by `−L ..= R` it holds, at
/// bit `c`, whether columns `c − L ..= c + R` reach `t`, so a block's bit is
/// whether its 16-bit field of that set is not zero.
#[inline(always)]
fn row_block_bits<const L: usize, const R: usize, const WIDE: bool>(
    row: &[u16],
    t: u32,
    nb: usize,
    col: &mut [u64],
    out: &mut [u64],
) {
    let n = row.len();
    let cw = n.div_ceil(64);
    for (w, c) in col[..cw].iter_mut().enumerate() {
        let m = &row[64 * w..(64 * w + 64).min(n)];
        *c = match <&[u16; 64]>::try_from(m) {
            // SAFETY: `WIDE` is true only in code compiled for AVX2 and run
            // on a CPU that has it (`wide_lanes`).
            #[cfg(target_arch = "x86_64")]
            Ok(m) if WIDE => unsafe { bits_at_least_avx2(m, t) },
            _ => bits_at_least(m, t),
        };
    }
    out.fill(0);
    let at = |w: usize| col.get(w).copied().filter(|_| w < cw).unwrap_or(0);
    for w in 0..(nb * BLOCK).div_ceil(64) {
        let (c, next) = (at(w), at(w + 1));
        let prev = if w == 0 { 0 } else { at(w - 1) };
        let mut e = c;
        for d in 1..=R {
            e |= (c >> d) | (next << (64 - d));
        }
        for d in 1..=L {
            e |= (c << d) | (prev >> (64 - d));
        }
        // Collapse each 16-bit field onto its lowest bit (the shifts only
        // pull bits within a field into the bits that end up there), then
        // gather the four bits 0, 16, 32, 48 into one nibble: the multiply's
        // partial products land on distinct bits, bits 48..=51 holding
        // exactly fields 0..=3.
        let mut x = e;
        x |= x >> 8;
        x |= x >> 4;
        x |= x >> 2;
        x |= x >> 1;
        let f = ((x & 0x0001_0001_0001_0001)
            .wrapping_mul((1 << 48) | (1 << 33) | (1 << 18) | (1 << 3))
            >> 48)
            & 0xF;
        let b = 4 * w;
        out[b / 64] |= f << (b % 64);
    }
    // Blocks beyond the last (a whole last word's fields) are not blocks.
    if !nb.is_multiple_of(64) {
        out[nb / 64] &= (1u64 << (nb % 64)) - 1;
    }
}

/// [`bits_at_least`] of 64 voxels with AVX2: compare 16 lanes at a time
/// (`t` clamped to the 16-bit range: no voxel reaches a larger one), pack
/// the lane masks to bytes, one bit per byte.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn bits_at_least_avx2(m: &[u16; 64], t: u32) -> u64 {
    use std::arch::x86_64::*;
    if t > u16::MAX as u32 {
        return 0;
    }
    let tv = _mm256_set1_epi16(t as u16 as i16);
    // `x ≥ t` ⇔ `max(x, t) = x` (unsigned).
    let ge = |k: usize| {
        // SAFETY: lanes `16k .. 16k + 16` of the 64 (k < 4); unaligned load.
        let x = unsafe { _mm256_loadu_si256(m.as_ptr().add(16 * k).cast()) };
        _mm256_cmpeq_epi16(_mm256_max_epu16(x, tv), x)
    };
    let (a, b, c, d) = (ge(0), ge(1), ge(2), ge(3));
    // Packing works within 128-bit halves: the bytes come out as lanes
    // 0–7 of a, 0–7 of b, 8–15 of a, 8–15 of b; a 64-bit permute restores
    // the order.
    let ab = _mm256_permute4x64_epi64(_mm256_packs_epi16(a, b), 0b11_01_10_00);
    let cd = _mm256_permute4x64_epi64(_mm256_packs_epi16(c, d), 0b11_01_10_00);
    let lo = _mm256_movemask_epi8(ab) as u32 as u64;
    let hi = _mm256_movemask_epi8(cd) as u32 as u64;
    lo | hi << 32
}

/// Bit `k`: whether `m[k] ≥ t` (`m.len() ≤ 64`). The comparisons go to
/// bytes (vector compares), and each 8 bytes of 0 or 1 to a byte of bits by
/// one multiply: byte `i` is bit `8i`, the multiplier has bits `7j + 7`
/// (`j < 8`), so the pair `j = 7 − i` puts byte `i` on bit `56 + i`; every
/// other pair lands below bit 56 or above 63 on a bit no other pair uses,
/// so nothing carries (`bits_at_least_is_the_comparison`).
#[inline(always)]
fn bits_at_least(m: &[u16], t: u32) -> u64 {
    let mut b = [0u8; 64];
    for (x, &v) in b.iter_mut().zip(m) {
        *x = (v as u32 >= t) as u8;
    }
    let mut bits = 0u64;
    for (k, c) in b.chunks_exact(8).enumerate() {
        let x = u64::from_le_bytes(c.try_into().expect("8 bytes"));
        bits |= (x.wrapping_mul(0x0102_0408_1020_4080) >> 56) << (8 * k);
    }
    bits
}

/// Reduce one block's tree level by level (node `k` of a level combines
/// positions `2k` and `2k + 1`); returns the root row handle (`None`: the
/// block's rays are all transparent). `leaves` lists the stored rows as
/// `(position, row handle)` in increasing position; an absent position is a
/// row transparent in every ray of the block, an identity child (the other
/// child passes through unchanged, exactly), so only present pairs cost
/// anything. With `skip`, identity nodes within a row are not evaluated
/// either (bit-identical). Every one of the `npad − 1` node positions
/// counts as evaluated or skipped per ray.
#[inline(always)]
fn reduce_block(
    store: &mut [[u32; 4]],
    leaves: &mut Vec<(usize, usize)>,
    npad: usize,
    n: NodeArgs,
    skip: bool,
    tree: &mut TreeOps,
) -> Option<usize> {
    let mut width = npad;
    let (mut positions, mut pairs) = (0u64, 0u64);
    while width > 1 {
        let (mut w, mut i) = (0, 0);
        while i < leaves.len() {
            let (p, l) = leaves[i];
            match leaves.get(i + 1) {
                Some(&(q, r)) if p % 2 == 0 && q == p + 1 => {
                    merge_rows(store, l, r, n, skip, tree);
                    pairs += 1;
                    i += 2;
                }
                _ => i += 1,
            }
            leaves[w] = (p / 2, l);
            w += 1;
        }
        leaves.truncate(w);
        positions += (width / 2) as u64;
        width /= 2;
    }
    tree.skipped += (positions - pairs) * n.bw as u64;
    leaves.first().map(|&(_, l)| l)
}

/// One tree node per ray of a block: row `l` (front) ← node(row `l`, row
/// `r`), `l < r`. With `skip`, a node whose left child is opaque or whose
/// right child is transparent keeps the left child, and a transparent left
/// child takes the right one, without evaluating Eq. 1 (bit-identical).
#[inline(always)]
fn merge_rows(
    store: &mut [[u32; 4]],
    l: usize,
    r: usize,
    n: NodeArgs,
    skip: bool,
    tree: &mut TreeOps,
) {
    let NodeArgs { bw, one, a, quant } = n;
    let (lo, hi) = store.split_at_mut(r * BLOCK);
    let (lrow, rrow) = (&mut lo[l * BLOCK..l * BLOCK + bw], &hi[..bw]);
    for (x, &y) in lrow.iter_mut().zip(rrow) {
        if skip && (x[0] == one || y == [0; 4]) {
            tree.skipped += 1;
        } else if skip && *x == [0; 4] {
            tree.skipped += 1;
            *x = y;
        } else {
            tree.nodes += 1;
            *x = rpc::composite_node(*x, y, a, quant);
        }
    }
}

/// The rays (bit `k` for ray `k`) of row `h` of a block whose opacity is
/// exactly the fixed-point 1.0.
#[inline(always)]
fn opaque_rays(store: &[[u32; 4]], h: usize, bw: usize, one: u32) -> u32 {
    store[h * BLOCK..h * BLOCK + bw]
        .iter()
        .enumerate()
        .fold(0, |m, (k, v)| m | (((v[0] == one) as u32) << k))
}

/// A block's compositing tree built as its stored rows arrive front to
/// back. Rows absent from the stream are transparent in every ray of the
/// block (identity children). The stack holds completed subtrees
/// `(first leaf, level, row)`; a subtree whose parent's range ends before
/// the next row's position is merged with its left sibling (when that is on
/// the stack) or passes up unchanged (its sibling is absent): the same
/// association as [`reduce_block`], the same nodes evaluated.
///
/// Once a completed subtree of a ray is opaque (opacity exactly the
/// fixed-point 1.0), nothing behind it changes the ray's root: every node
/// containing it is opaque (a node with an opaque right child has opacity
/// `αL + (1 − αL)·1`, exact) and a node with an opaque left child is that
/// child. `done` marks those rays; their later samples may be taken as
/// transparent.
struct StreamTree {
    stack: Vec<(usize, u32, usize)>,
    top: u32,
    pairs: u64,
    done: u32,
}

impl StreamTree {
    fn new(npad: usize) -> StreamTree {
        StreamTree {
            stack: Vec::with_capacity(64),
            top: npad.trailing_zeros(),
            pairs: 0,
            done: 0,
        }
    }

    fn reset(&mut self) {
        self.stack.clear();
        self.pairs = 0;
        self.done = 0;
    }

    /// Close every subtree whose parent ends at or before leaf `p`.
    #[inline(always)]
    fn collapse(&mut self, p: usize, store: &mut [[u32; 4]], n: NodeArgs, tree: &mut TreeOps) {
        while let Some(&(lo, l, h)) = self.stack.last() {
            if l == self.top {
                break;
            }
            let plo = lo & !((2usize << l) - 1);
            if plo + (2usize << l) > p {
                break;
            }
            self.stack.pop();
            let merged = match self.stack.last() {
                Some(&(llo, ll, lh)) if lo != plo && llo == plo && ll == l => {
                    self.stack.pop();
                    merge_rows(store, lh, h, n, true, tree);
                    self.pairs += 1;
                    self.done |= opaque_rays(store, lh, n.bw, n.one);
                    lh
                }
                _ => h,
            };
            self.stack.push((plo, l + 1, merged));
        }
    }

    /// Row `h` (stored) is leaf `p`.
    #[inline(always)]
    fn push(
        &mut self,
        p: usize,
        h: usize,
        store: &mut [[u32; 4]],
        n: NodeArgs,
        tree: &mut TreeOps,
    ) {
        self.collapse(p, store, n, tree);
        self.done |= opaque_rays(store, h, n.bw, n.one);
        self.stack.push((p, 0, h));
        // The subtrees leaf `p` completes, now (so opacity is seen early).
        self.collapse(p + 1, store, n, tree);
    }

    /// The root row (`None`: transparent in every ray); counts the node
    /// positions not evaluated.
    #[inline(always)]
    fn finish(
        &mut self,
        npad: usize,
        store: &mut [[u32; 4]],
        n: NodeArgs,
        tree: &mut TreeOps,
    ) -> Option<usize> {
        self.collapse(npad, store, n, tree);
        tree.skipped += ((npad - 1) as u64 - self.pairs) * n.bw as u64;
        self.stack.first().map(|&(_, _, h)| h)
    }
}

/// A block's width and the Eq. 1 node's parameters.
#[derive(Clone, Copy)]
struct NodeArgs {
    bw: usize,
    one: u32,
    a: u32,
    quant: Quant,
}

/// Row `s` of a block has been stored (`any`: not transparent in every
/// ray): with `skip` it streams into `stream` (when `any`), otherwise it
/// joins the level-by-level leaves.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn add_row(
    skip: bool,
    any: bool,
    s: usize,
    level: &mut Vec<(usize, usize)>,
    stream: &mut StreamTree,
    store: &mut [[u32; 4]],
    n: NodeArgs,
    tree: &mut TreeOps,
) {
    if !skip {
        level.push((s, s));
    } else if any {
        stream.push(s, s, store, n, tree);
    }
}

/// The root row of a block's tree (see [`add_row`]).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn block_root(
    skip: bool,
    level: &mut Vec<(usize, usize)>,
    stream: &mut StreamTree,
    npad: usize,
    store: &mut [[u32; 4]],
    n: NodeArgs,
    tree: &mut TreeOps,
) -> Option<usize> {
    if skip {
        stream.finish(npad, store, n, tree)
    } else {
        reduce_block(store, level, npad, n, skip, tree)
    }
}

/// Append a block's `bw` roots (row `root` of `store`; transparent when `None`).
#[inline(always)]
fn emit_roots(out: &mut Vec<[u64; 4]>, store: &[[u32; 4]], root: Option<usize>, bw: usize) {
    match root {
        Some(l) => out.extend(
            store[l * BLOCK..l * BLOCK + bw]
                .iter()
                .map(|v| v.map(|x| x as u64)),
        ),
        None => out.extend(std::iter::repeat_n([0u64; 4], bw)),
    }
}

/// Per-worker buffers of a frame.
struct Scratch {
    /// PRP buffer of the current base row, `(nw + 1) × (wb + 1)`.
    cur: Vec<u16>,
    /// PRP buffer of the next base row.
    up: Vec<u16>,
    /// Interpolated plane, `nw × wb` (`npad` rows allocated).
    samples: Vec<u32>,
    /// Largest sample per (slice, block of rays).
    bmax: Vec<u32>,
    /// The rays `lo..hi` of each slice whose samples the last
    /// interpolated plane holds (with `sparse`, only those are written).
    live: Vec<(usize, usize)>,
    /// MIP with skipping: each ray's running maximum.
    mip: Vec<u32>,
    /// Tree rows of one block of rays.
    store: Vec<[u32; 4]>,
    /// The stored rows of a block's tree, `(position, row handle)` (rows
    /// transparent in every ray of the block are left out).
    leaves: Vec<(usize, usize)>,
    /// Largest voxel of each (buffer row, block of 17 columns) of `cur`.
    cur_max: Vec<u16>,
    /// The same for `up`.
    up_max: Vec<u16>,
    /// Gradient window: the sample planes below and above the current one
    /// (empty when no gradient is read), and the block maxima of the
    /// current and next planes.
    prev: Vec<u32>,
    next: Vec<u32>,
    mid: Vec<u32>,
    mid_bmax: Vec<u32>,
    next_bmax: Vec<u32>,
    /// Visible-slice masks of the planes (see `PlaneOut::vmask`).
    vmask: Vec<u64>,
    mid_vmask: Vec<u64>,
    next_vmask: Vec<u64>,
    /// The gradient frame's ring of PRP buffers (`ring_tag`: which PRP each
    /// holds), their [`dilated_bits`], all-clear bits, and scratch.
    ring_tag: [Option<usize>; 4],
    ring_buf: [Vec<u16>; 4],
    ring_wv: [Vec<u64>; 4],
    zero_wv: Vec<u64>,
    col_bits: Vec<u64>,
    row_bits: Vec<u64>,
    /// Per beam of a PRP (`nw + 1`): see [`Scratch::plan_beams`].
    beam_need: Vec<bool>,
    beam_hot: Vec<bool>,
    beam_tmp: Vec<bool>,
    /// [`Geo::hot_beams`] of recent PRPs (`hot_tag`: which PRP a slot
    /// holds, slot `q mod HOT_SLOTS`).
    hot_tag: [Option<i64>; HOT_SLOTS],
    hot_ring: [Vec<bool>; HOT_SLOTS],
}

/// PRPs whose hot beams a worker keeps (at least the `2d + 1 = 5` one
/// fetch reads).
const HOT_SLOTS: usize = 8;

/// The `d` of [`Scratch::plan_beams`] for frames without a gradient: a
/// block of plane `p` is picked from beams `s, s + 1` of PRPs `p, p + 1`.
const REACH_PLAIN: usize = 1;

/// The same with a gradient: beams `s − 1 ..= s + 2` of PRPs `p − 1 ..= p + 2`.
const REACH_SHADED: usize = 2;

impl Scratch {
    fn new(nw: usize, wb: usize, npad: usize, nb: usize) -> Scratch {
        let cols = wb + 1;
        Scratch {
            cur: vec![0; (nw + 1) * cols],
            up: vec![0; (nw + 1) * cols],
            samples: vec![0; npad * wb],
            bmax: vec![0; nw * nb],
            live: vec![(0, 0); nw],
            mip: vec![0; wb],
            store: vec![[0; 4]; npad * BLOCK],
            leaves: Vec::with_capacity(npad),
            cur_max: vec![0; (nw + 1) * nb],
            up_max: vec![0; (nw + 1) * nb],
            prev: Vec::new(),
            next: Vec::new(),
            mid: Vec::new(),
            mid_bmax: Vec::new(),
            next_bmax: Vec::new(),
            vmask: vec![0; nb * nw.div_ceil(64)],
            mid_vmask: Vec::new(),
            next_vmask: Vec::new(),
            ring_tag: [None; 4],
            ring_buf: Default::default(),
            ring_wv: Default::default(),
            zero_wv: Vec::new(),
            col_bits: Vec::new(),
            row_bits: Vec::new(),
            beam_need: vec![false; nw + 1],
            beam_hot: vec![false; nw + 1],
            beam_tmp: vec![false; nw + 1],
            hot_tag: [None; HOT_SLOTS],
            hot_ring: std::array::from_fn(|_| vec![false; nw + 1]),
        }
    }

    /// Before fetching PRP `j`: with the frame's beam maxima and a
    /// threshold `t`, set `beam_hot` ([`Geo::hot_beams`] of PRP `j`) and
    /// `beam_need`, and return true; otherwise false (fetch every beam).
    ///
    /// `beam_need[s]`: whether a block picked from voxels of at least `t`
    /// in beams `s − d ..= s + d` of PRPs `j − d ..= j + d` may read beam
    /// `s` of PRP `j` — false only where all those beams are below `t`.
    /// `d` = 1 for [`Select::Visible`] (a block of slice `s'` in plane `p`
    /// reads beams `s', s' + 1` of PRPs `p, p + 1` and is picked from
    /// those), 2 for [`Select::Needed`] (picked from beams `s' − 1 ..=
    /// s' + 2` of PRPs `p − 1 ..= p + 2`). The hot beams of the last PRPs
    /// are kept (`hot_tag`, cleared at the start of every chunk).
    fn plan_beams(&mut self, geo: &Geo, j: usize, t: Option<u32>, d: usize) -> bool {
        let Some(t) = t.filter(|_| geo.beams.is_some()) else {
            return false;
        };
        let slot = |q: i64| q.rem_euclid(HOT_SLOTS as i64) as usize;
        self.beam_need.fill(false);
        for q in j as i64 - d as i64..=j as i64 + d as i64 {
            let k = slot(q);
            if self.hot_tag[k] != Some(q) {
                geo.hot_beams(q, t, &mut self.hot_ring[k]);
                self.hot_tag[k] = Some(q);
            }
            for (o, &h) in self.beam_need.iter_mut().zip(&self.hot_ring[k]) {
                *o |= h;
            }
        }
        // Dilate along the slices.
        self.beam_tmp.copy_from_slice(&self.beam_need);
        let n = self.beam_tmp.len();
        for (s, o) in self.beam_need.iter_mut().enumerate() {
            *o = self.beam_tmp[s.saturating_sub(d)..(s + d + 1).min(n)]
                .iter()
                .any(|&h| h);
        }
        self.beam_hot
            .copy_from_slice(&self.hot_ring[slot(j as i64)]);
        true
    }

    fn with_window(mut self) -> Scratch {
        let n = self.samples.len();
        self.prev = vec![0; n];
        self.next = vec![0; n];
        self.mid = vec![0; n];
        self.mid_bmax = vec![0; self.bmax.len()];
        self.next_bmax = vec![0; self.bmax.len()];
        self.mid_vmask = vec![0; self.vmask.len()];
        self.next_vmask = vec![0; self.vmask.len()];
        self.ring_buf = std::array::from_fn(|_| vec![0; self.cur.len()]);
        // Block bits per slice (`nw` slices of `nb` blocks).
        let nw = self.live.len();
        let words = (self.bmax.len() / nw.max(1)).div_ceil(64);
        self.ring_wv = std::array::from_fn(|_| vec![0; nw * words]);
        self.zero_wv = vec![0; nw * words];
        self.col_bits = vec![0; (self.cur.len() / (nw + 1)).div_ceil(64)];
        self.row_bits = vec![0; (nw + 1) * words];
        self
    }
}

thread_local! {
    /// Each worker thread's frame buffers, kept between chunks and frames
    /// of the same sizes (so their pages are not faulted in again; every
    /// chunk rewrites what it reads: nothing computed carries over).
    static SCRATCH: std::cell::RefCell<Option<([usize; 4], bool, Scratch)>> =
        const { std::cell::RefCell::new(None) };
}

/// Run `f` with this thread's [`Scratch`] for sizes `[nw, wb, npad, nb]`
/// (with the gradient window when `window`), reallocated when they change.
fn with_scratch<R>(key: [usize; 4], window: bool, f: impl FnOnce(&mut Scratch) -> R) -> R {
    SCRATCH.with(|cell| {
        let mut slot = cell.borrow_mut();
        let fits = matches!(&*slot, Some((k, w, _)) if *k == key && *w == window);
        if !fits {
            let [nw, wb, npad, nb] = key;
            let sc = Scratch::new(nw, wb, npad, nb);
            *slot = Some((key, window, if window { sc.with_window() } else { sc }));
        }
        let (_, _, sc) = slot.as_mut().expect("scratch just set");
        f(sc)
    })
}

/// Geometry shared by the PRPs of one frame.
struct Geo<'a> {
    /// Voxels, laid out with `strides` (object x, y, z).
    data: Voxels<'a>,
    strides: [i64; 3],
    view: &'a View,
    tp: &'a Template,
    u0: i64,
    v0: i64,
    wb: usize,
    nw: usize,
    /// Compositing: the smallest sample that is not transparent (the
    /// visible-slice masks mark blocks reaching it); `u32::MAX` otherwise.
    first_visible: u32,
    /// The largest voxel of each contiguous row of `n_u` voxels of `data`
    /// (every beam is such a row, or part of one), when the frame skips the
    /// beams no picked block reads; `None`: every beam is fetched.
    beams: Option<&'a [u16]>,
    /// Debug builds fill skipped beams with this (the largest voxel value),
    /// so that a block reading one would change the image.
    poison: u16,
    /// Rows of `data` per step of v and of w (u, the beams' axis, is its
    /// contiguous axis: stride ±1, rows of `n_u` voxels).
    row_strides: [i64; 2],
}

impl<'a> Geo<'a> {
    /// The frame geometry of `view` over voxels `data` laid out with `strides`.
    fn new(data: Voxels<'a>, strides: [i64; 3], view: &'a View, tp: &'a Template) -> Geo<'a> {
        let [wb, _] = view.base_size();
        let [u0, v0] = view.base_origin();
        Geo {
            data,
            strides,
            view,
            tp,
            u0,
            v0,
            wb,
            nw: view.n[2],
            first_visible: u32::MAX,
            beams: None,
            poison: 0,
            row_strides: [1, 2].map(|k| strides[view.axes[k]] / view.n[0].max(1) as i64),
        }
    }

    /// `out[s]` (`nw + 1` entries): whether beam `s` of PRP `j` (which may
    /// lie beyond the base plane's rows) may hold a voxel of at least `t`.
    /// False outside the volume and for the all-zero row behind the last
    /// slice; from the row maxima `beams` (an upper bound of the beam's
    /// voxels), true for every beam without them.
    fn hot_beams(&self, j: i64, t: u32, out: &mut [bool]) {
        let n = self.view.n;
        for (s, h) in out.iter_mut().enumerate() {
            *h = s < self.nw && {
                let v = self.v0 + j + self.tp.steps[s].y as i64;
                v >= 0
                    && v < n[1] as i64
                    && self
                        .beams
                        .is_none_or(|bm| bm[self.beam_row(v, s)] as u32 >= t)
            };
        }
    }

    /// The row of `beams` (the contiguous row of `data`) that holds beam
    /// `s` at `v` (inside the volume).
    #[inline(always)]
    fn beam_row(&self, v: i64, s: usize) -> usize {
        let (n, flip) = (self.view.n, self.view.flip);
        let vf = if flip[1] { n[1] as i64 - 1 - v } else { v };
        let wf = if flip[2] {
            n[2] as i64 - 1 - s as i64
        } else {
            s as i64
        };
        let row = vf * self.row_strides[0] + wf * self.row_strides[1];
        debug_assert_eq!(row, {
            let p = self.view.voxel_of(0, v, s as i64);
            let i: i64 = (0..3).map(|k| p[k] * self.strides[k]).sum();
            i / n[0] as i64
        });
        row as usize
    }

    /// Fetch the PRP of base row `j` into `buf` (`(nw + 1) × (wb + 1)`):
    /// beam `s` is row `v = bv + Y[s]` of slice `s`, read from
    /// `u = u0 + r + X[s]` on; 0 outside the volume. With `need`, only the
    /// beams `s` with `need[s]` are fetched (the other rows keep whatever
    /// they held; debug builds fill them with `poison`).
    #[inline(always)]
    fn fetch(&self, j: usize, buf: &mut [u16], need: Option<&[bool]>, ops: &mut Ops) {
        let cols = self.wb + 1;
        let bv = self.v0 + j as i64;
        let idx =
            |p: [i64; 3]| p[0] * self.strides[0] + p[1] * self.strides[1] + p[2] * self.strides[2];
        let mut fetched = 0u64;
        for s in 0..self.nw {
            let st = self.tp.steps[s];
            let v = bv + st.y as i64;
            let row = &mut buf[s * cols..(s + 1) * cols];
            if need.is_some_and(|n| !n[s]) {
                if cfg!(debug_assertions) {
                    row.fill(self.poison);
                }
                continue;
            }
            let (lo, hi) = self.beam_span(j, s);
            if lo >= hi {
                row.fill(0);
                continue;
            }
            let off = self.u0 + st.x as i64;
            // Only the columns outside the volume are cleared.
            row[..lo].fill(0);
            row[hi..].fill(0);
            let p0 = idx(self.view.voxel_of(off, v, s as i64));
            let stride = idx(self.view.voxel_of(off + 1, v, s as i64)) - p0;
            let dst = &mut row[lo..hi];
            if stride == 1 || stride == -1 {
                // A contiguous run; when u runs against the data's first
                // axis, a copy, reversed.
                let a = if stride == 1 {
                    (p0 + lo as i64) as usize
                } else {
                    (p0 - (hi as i64 - 1)) as usize
                };
                match self.data {
                    Voxels::Wide(d) => dst.copy_from_slice(&d[a..a + dst.len()]),
                    Voxels::Narrow(d) => {
                        for (o, &v) in dst.iter_mut().zip(&d[a..a + hi - lo]) {
                            *o = v as u16;
                        }
                    }
                }
                if stride == -1 {
                    dst.reverse();
                }
            } else {
                for (r, out) in dst.iter_mut().enumerate() {
                    let i = (p0 + stride * (lo + r) as i64) as usize;
                    *out = match self.data {
                        Voxels::Wide(d) => d[i],
                        Voxels::Narrow(d) => d[i] as u16,
                    };
                }
            }
            fetched += (hi - lo) as u64;
        }
        // The row behind the last slice (the back plane of the last sample).
        buf[self.nw * cols..(self.nw + 1) * cols].fill(0);
        ops.count("prp_fetch", fetched);
    }

    /// The columns `lo..hi` of beam `s` of PRP `j`'s buffer that lie in
    /// the volume (empty when the beam's row is outside it; the rest of the
    /// buffer row is 0).
    #[inline(always)]
    fn beam_span(&self, j: usize, s: usize) -> (usize, usize) {
        let n = self.view.n;
        if s >= self.nw {
            return (0, 0);
        }
        let st = self.tp.steps[s];
        let v = self.v0 + j as i64 + st.y as i64;
        if v < 0 || v >= n[1] as i64 {
            return (0, 0);
        }
        let off = self.u0 + st.x as i64;
        let lo = (-off).max(0) as usize;
        let hi = ((n[0] as i64 - off).min((self.wb + 1) as i64)).max(0) as usize;
        (lo.min(hi), hi)
    }

    /// Rays `r` of slice `s` whose neighbourhood may touch the volume.
    #[inline(always)]
    fn live_range(&self, s: usize) -> (usize, usize) {
        let n = self.view.n;
        let (a, b) = (self.tp.steps[s].x as i64, self.tp.steps[s + 1].x as i64);
        let lo = (-(self.u0 + b) - 1).max(0) as usize;
        let hi = (n[0] as i64 - (self.u0 + a)).clamp(0, self.wb as i64) as usize;
        (lo.min(hi), hi)
    }

    /// Whether any voxel of slices `s, s+1` of PRPs `j, j+1` is in the volume along v.
    #[inline(always)]
    fn rows_live(&self, j: usize, s: usize) -> bool {
        let n = self.view.n[1] as i64;
        let bv = self.v0 + j as i64;
        let (a, b) = (self.tp.steps[s].y as i64, self.tp.steps[s + 1].y as i64);
        [bv + a, bv + 1 + a, bv + b, bv + 1 + b]
            .iter()
            .any(|&v| v >= 0 && v < n)
            && s < self.nw
    }

    /// Whether the full neighbourhood of sample `(r, s)` in PRP `j` is inside.
    #[inline(always)]
    fn inside(&self, j: usize, s: usize, r: usize) -> bool {
        let n = self.view.n;
        if s + 1 >= self.nw {
            return false;
        }
        let bv = self.v0 + j as i64;
        let (a, b) = (self.tp.steps[s], self.tp.steps[s + 1]);
        let u_lo = self.u0 + r as i64 + a.x as i64;
        let u_hi = self.u0 + r as i64 + 1 + b.x as i64;
        let v_lo = bv + a.y as i64;
        let v_hi = bv + 1 + b.y as i64;
        u_lo >= 0 && u_hi < n[0] as i64 && v_lo >= 0 && v_hi < n[1] as i64
    }
}

/// Which blocks of rays of a plane TRILIN interpolates.
#[derive(Clone, Copy)]
enum Select<'a> {
    /// Every live ray.
    All,
    /// Blocks whose voxels (`cmax`, `umax`: [`beam_maxima`] of the two PRPs)
    /// reach `t` (data units): the only ones that may hold a visible
    /// sample.
    Visible {
        t: u32,
        cmax: &'a [u16],
        umax: &'a [u16],
    },
    /// Blocks where a sample, or a gradient neighbour of one, may be
    /// visible: `wv` are the [`dilated_bits`] (for `t`) of PRPs `j − 1 ..=
    /// j + 2` (none set for PRPs outside the base plane's neighbours);
    /// blocks outside the live rays are picked too (their samples are
    /// written as 0, which a neighbour reads).
    Needed { wv: [&'a [u64]; 4] },
    /// MIP: blocks where some sample may exceed its ray's running maximum
    /// (`PlaneOut::mip`, folded slice by slice here): a sample never exceeds
    /// the largest of its eight voxels times `2^g`, so a block whose voxels
    /// times `2^g` do not exceed the smallest running maximum of its rays
    /// changes no maximum and is not interpolated.
    Mip {
        g: u32,
        cmax: &'a [u16],
        umax: &'a [u16],
    },
}

impl Select<'_> {
    /// Whether it picks each block `b < nb` of slice `s`, as bit `b` of
    /// `out` (`nb` bits; no branch per block).
    #[inline(always)]
    fn mask(&self, s: usize, nb: usize, out: &mut [u64]) {
        /// Bit `b` of `out`: whether the largest of `rows[..][b]` is at
        /// least `t` (64 blocks at a time: a vector maximum, then a compare
        /// gathered into a word).
        #[inline(always)]
        fn fill(out: &mut [u64], rows: [&[u16]; 4], t: u32) {
            let nb = rows[0].len();
            for (w, o) in out.iter_mut().enumerate() {
                let (lo, hi) = (64 * w, (64 * w + 64).min(nb));
                let mut m = [0u16; 64];
                for r in rows {
                    for (x, &y) in m.iter_mut().zip(&r[lo..hi]) {
                        *x = (*x).max(y);
                    }
                }
                *o = bits_at_least(&m[..hi - lo], t);
            }
        }
        match *self {
            Select::All | Select::Mip { .. } => out.fill(u64::MAX),
            Select::Visible { t, cmax, umax } => {
                let (a, b) = (s * nb..(s + 1) * nb, (s + 1) * nb..(s + 2) * nb);
                let rows = [&cmax[a.clone()], &cmax[b.clone()], &umax[a], &umax[b]];
                fill(out, rows, t);
            }
            Select::Needed { wv } => {
                let words = out.len();
                out.fill(0);
                for w in wv {
                    for (o, &x) in out.iter_mut().zip(&w[s * words..(s + 1) * words]) {
                        *o |= x;
                    }
                }
            }
        }
    }
}

/// The maximal runs `(start, end, bit)` of equal bits of a bit set over
/// `from..to`, in order.
struct Runs<'a> {
    words: &'a [u64],
    at: usize,
    to: usize,
}

impl<'a> Runs<'a> {
    fn new(words: &'a [u64], from: usize, to: usize) -> Runs<'a> {
        Runs {
            words,
            at: from,
            to,
        }
    }
}

impl Iterator for Runs<'_> {
    type Item = (usize, usize, bool);

    #[inline(always)]
    fn next(&mut self) -> Option<(usize, usize, bool)> {
        let start = self.at;
        if start >= self.to {
            return None;
        }
        let bit = self.words[start / 64] >> (start % 64) & 1 == 1;
        // The first position from `start` on whose bit differs.
        let mut e = start;
        while e < self.to {
            let w = self.words[e / 64];
            let differs = if bit { !w } else { w } >> (e % 64);
            if differs != 0 {
                e += differs.trailing_zeros() as usize;
                break;
            }
            e = (e / 64 + 1) * 64;
        }
        self.at = e.min(self.to);
        Some((start, self.at, bit))
    }
}

/// The slices a block's tree visits: with `bits` (compositing with
/// skipping) those whose bit is set, in increasing order; otherwise `range`.
struct Slices<'a> {
    bits: Option<&'a [u64]>,
    next_word: usize,
    word: usize,
    cur: u64,
    range: std::ops::Range<usize>,
}

impl<'a> Slices<'a> {
    fn new(bits: Option<&'a [u64]>, range: std::ops::Range<usize>) -> Slices<'a> {
        Slices {
            bits,
            next_word: 0,
            word: 0,
            cur: 0,
            range,
        }
    }
}

impl Iterator for Slices<'_> {
    type Item = usize;

    #[inline(always)]
    fn next(&mut self) -> Option<usize> {
        let Some(bits) = self.bits else {
            return self.range.next();
        };
        while self.cur == 0 {
            if self.next_word >= bits.len() {
                return None;
            }
            self.cur = bits[self.next_word];
            self.word = self.next_word;
            self.next_word += 1;
        }
        let t = self.cur.trailing_zeros() as usize;
        self.cur &= self.cur - 1;
        Some(self.word * 64 + t)
    }
}

/// Largest sample of blocks `b0..b1` of a row (in `m[b]`).
#[inline(always)]
fn block_max(row: &[u32], m: &mut [u32], b0: usize, b1: usize) {
    let wb = row.len();
    for b in b0..b1 {
        let e = ((b + 1) * BLOCK).min(wb);
        m[b] = match <&[u32; BLOCK]>::try_from(&row[b * BLOCK..e]) {
            Ok(c) => c.iter().fold(0, |a, &v| a.max(v)),
            Err(_) => row[b * BLOCK..e].iter().fold(0, |a, &v| a.max(v)),
        };
    }
}

/// Where [`Pipeline::interpolate_plane`] writes.
struct PlaneOut<'a> {
    samples: &'a mut [u32],
    bmax: &'a mut [u32],
    /// Compositing with skipping: per block of rays, a bit per slice whose
    /// block maximum reaches the first visible sample (`nb × words`).
    vmask: &'a mut [u64],
    live: &'a mut [(usize, usize)],
    /// With [`Select::Mip`]: every ray's running maximum (reset here).
    mip: &'a mut [u32],
}

impl Pipeline {
    /// Render the base-plane image of `vol` for `view`.
    pub fn render(&self, vol: &Volume, view: &View) -> Frame {
        let tu = &self.template;
        let tp = tu.eval(
            tu.quantize_shear(view.dx),
            tu.quantize_shear(view.dy),
            tu.quantize_offset(view.offset),
            view.n[2],
        );
        let [wb, hb] = view.base_size();
        let nw = view.n[2];
        // The beams of a PRP run along u. When u is not the volume's
        // contiguous axis (major axis x, u = y), the frame first copies the
        // voxels with x and y exchanged (a blocked transpose, counted in the
        // frame's time), so that every beam is a contiguous run, as the CFB's
        // skewed memory delivers a beam in one access.
        let [nx, ny, _] = vol.dims;
        let mut timing = Ops::default();
        let t = Instant::now();
        let mut guard: Option<Transposed> = None;
        // Compositing with skipping picks blocks by their voxels: a beam
        // whose largest voxel (one maximum per beam, found while the voxels
        // are transposed, or in a pass of its own) is below the first
        // visible density is never worth fetching unless a picked block
        // reads it (`Scratch::plan_beams`).
        let vis = self.visible_from();
        let skip_beams = vis.is_some() && BEAM_SKIP.load(std::sync::atomic::Ordering::Relaxed);
        let mut beams = Vec::new();
        let (data, strides): (Voxels, [i64; 3]) = if view.axes[0] == 1 && nx > 1 {
            let take = |pool: &'static std::sync::Mutex<Vec<u8>>| {
                pool.lock()
                    .map(|mut g| std::mem::take(&mut *g))
                    .unwrap_or_default()
            };
            // Skipping beams, only the columns a PRP may fetch are copied.
            let skip = vis.filter(|_| skip_beams).map(|th| {
                let d = if self.gradient.is_some() {
                    REACH_SHADED
                } else {
                    REACH_PLAIN
                };
                (th, d)
            });
            let poison = crate::fx::mask(vol.bits) as u16;
            // 8-bit voxels are copied in 8 bits; should a voxel not fit (its
            // beam maximum tells), the copy is made again in 16.
            let mut copy = None;
            if vol.bits <= 8 {
                let mut buf = take(&TRANSPOSE_BUF8);
                transpose_xy(vol, &mut buf, &mut beams, skip, poison as u8);
                if beams.iter().all(|&m| m <= u8::MAX as u16) {
                    copy = Some(Transposed::Narrow(buf));
                } else if let Ok(mut pool) = TRANSPOSE_BUF8.lock() {
                    *pool = buf;
                }
            }
            let copy = copy.unwrap_or_else(|| {
                let mut buf = TRANSPOSE_BUF
                    .lock()
                    .map(|mut g| std::mem::take(&mut *g))
                    .unwrap_or_default();
                transpose_xy(vol, &mut buf, &mut beams, skip, poison);
                Transposed::Wide(buf)
            });
            timing.lap("transpose", t);
            let data = match guard.insert(copy) {
                Transposed::Wide(b) => Voxels::Wide(b),
                Transposed::Narrow(b) => Voxels::Narrow(b),
            };
            (data, [ny as i64, 1, (nx * ny) as i64])
        } else {
            if skip_beams {
                row_beams(&vol.data, nx, &mut beams);
                timing.lap("beams", t);
            }
            (Voxels::Wide(&vol.data), [1, nx as i64, (nx * ny) as i64])
        };
        let mut geo = Geo::new(data, strides, view, &tp);
        if let RtlProjection::Composite { classify, .. } = &self.projection {
            geo.first_visible = classify.first_visible_sample();
        }
        if skip_beams {
            geo.beams = Some(&beams);
            geo.poison = crate::fx::mask(vol.bits) as u16;
        }
        let geo = geo;
        let npad = nw.next_power_of_two();
        // PRPs in chunks; each chunk slides a pair of buffers down its rows.
        // Scratch buffers are per worker thread, kept between frames.
        let chunk = 16usize;
        let nb = wb.div_ceil(BLOCK);
        // Compositing with skipping: a sample never exceeds the largest of
        // its eight voxels (times 2^G), so where every voxel a block of rays
        // reads is below the first visible density, the block's samples
        // classify as transparent whatever their value: TRILIN is not run
        // there and the samples are 0 (also transparent). Exact.
        if let Some(gs) = &self.gradient {
            // A gradient reads the neighbouring samples: TRILIN skips only
            // blocks none of whose samples is a visible sample or the
            // gradient neighbour of one (`Select::Needed`).
            let gv = gs.setup(view);
            let t = Instant::now();
            let (raw, pixels, results) =
                self.run_chunks(vol, [wb, hb], 32, ([nw, wb, npad, nb], true), |rows, sc| {
                    if wide_lanes() {
                        // SAFETY: the CPU has the features (checked by `wide_lanes`).
                        unsafe { self.shaded_rows_avx2(&geo, gs, &gv, rows, hb, sc, npad) }
                    } else {
                        self.shaded_rows::<false>(&geo, gs, &gv, rows, hb, sc, npad)
                    }
                });
            timing.lap("rows", t);
            return self.finish(raw, pixels, results, timing, [wb, hb], tp, guard);
        }
        let t = Instant::now();
        let (raw, pixels, results) = self.run_chunks(
            vol,
            [wb, hb],
            chunk,
            ([nw, wb, npad, nb], false),
            |rows, sc| {
                if wide_lanes() {
                    // SAFETY: the CPU has the features (checked by `wide_lanes`).
                    unsafe { self.plain_rows_avx2(&geo, rows, sc, vis, npad) }
                } else {
                    self.plain_rows(&geo, rows, sc, vis, npad)
                }
            },
        );
        timing.lap("rows", t);
        self.finish(raw, pixels, results, timing, [wb, hb], tp, guard)
    }

    /// Run `rows` for every chunk of `chunk` base rows in parallel (each
    /// with its worker's [`Scratch`] for `key`), and write each chunk's
    /// roots, and their pixels, into its part of the frame's roots and base
    /// image: the workers do it while the roots are in their cache.
    fn run_chunks(
        &self,
        vol: &Volume,
        [wb, hb]: [usize; 2],
        chunk: usize,
        (key, window): ([usize; 4], bool),
        rows: impl Fn(std::ops::Range<usize>, &mut Scratch) -> (Vec<[u64; 4]>, Ops) + Sync,
    ) -> (Vec<[u64; 4]>, Vec<[f64; 3]>, Vec<Ops>) {
        let n = wb * hb;
        let (mut raw, mut pixels) = (Vec::with_capacity(n), Vec::with_capacity(n));
        raw.par_extend(rayon::iter::repeat_n([0u64; 4], n));
        pixels.par_extend(rayon::iter::repeat_n([0.0f64; 3], n));
        let to_rgb = self.to_rgb(vol, key[0]);
        let step = (chunk * wb).max(1);
        let ops = raw
            .par_chunks_mut(step)
            .zip(pixels.par_chunks_mut(step))
            .enumerate()
            .map(|(c, (r, p))| {
                with_scratch(key, window, |sc| {
                    let (roots, ops) = rows(c * chunk..((c + 1) * chunk).min(hb), sc);
                    r.copy_from_slice(&roots);
                    for (x, v) in p.iter_mut().zip(&roots) {
                        *x = to_rgb(v);
                    }
                    ops
                })
            })
            .collect();
        (raw, pixels, ops)
    }

    /// Rows `rows` of a frame without a gradient: a pair of PRP buffers
    /// slides down the rows; each row is interpolated, then projected.
    #[inline(always)]
    fn plain_rows(
        &self,
        geo: &Geo,
        rows: std::ops::Range<usize>,
        sc: &mut Scratch,
        vis: Option<u32>,
        npad: usize,
    ) -> (Vec<[u64; 4]>, Ops) {
        let mut ops = Ops::default();
        let mip = self.skip && matches!(self.projection, RtlProjection::Mip);
        sc.hot_tag = [None; HOT_SLOTS];
        let t = Instant::now();
        // A block of plane `p` is picked from beams `s, s + 1` of PRPs `p,
        // p + 1` (`Select::Visible`): `d` = 1.
        let planned = sc.plan_beams(geo, rows.start, vis, REACH_PLAIN);
        let (need, hot) = (&sc.beam_need[..], &sc.beam_hot[..]);
        geo.fetch(rows.start, &mut sc.cur, planned.then_some(need), &mut ops);
        let t = ops.lap_to("fetch", t);
        if vis.is_some() || mip {
            beam_maxima(
                &sc.cur,
                geo,
                rows.start,
                planned.then_some(hot),
                &mut sc.cur_max,
            );
            ops.lap("maxima", t);
        }
        let mut out = Vec::with_capacity(rows.len() * geo.wb);
        for j in rows {
            let t = Instant::now();
            let planned = sc.plan_beams(geo, j + 1, vis, REACH_PLAIN);
            let (need, hot) = (&sc.beam_need[..], &sc.beam_hot[..]);
            geo.fetch(j + 1, &mut sc.up, planned.then_some(need), &mut ops);
            let t = ops.lap_to("fetch", t);
            if vis.is_some() || mip {
                beam_maxima(&sc.up, geo, j + 1, planned.then_some(hot), &mut sc.up_max);
                ops.lap("maxima", t);
            }
            let sel = match vis {
                Some(t) => Select::Visible {
                    t,
                    cmax: &sc.cur_max,
                    umax: &sc.up_max,
                },
                None if mip => Select::Mip {
                    g: self.trilin.params().guard_bits,
                    cmax: &sc.cur_max,
                    umax: &sc.up_max,
                },
                None => Select::All,
            };
            let out_plane = PlaneOut {
                samples: &mut sc.samples,
                bmax: &mut sc.bmax,
                vmask: &mut sc.vmask,
                live: &mut sc.live,
                mip: &mut sc.mip,
            };
            let t = Instant::now();
            self.interpolate_plane(
                geo,
                j,
                &sc.cur,
                &sc.up,
                sel,
                self.sparse(),
                out_plane,
                &mut ops,
            );
            let t = ops.lap_to("trilin", t);
            self.project_plane(geo, j, sc, npad, &mut out, &mut ops);
            ops.lap("project", t);
            std::mem::swap(&mut sc.cur, &mut sc.up);
            std::mem::swap(&mut sc.cur_max, &mut sc.up_max);
        }
        (out, ops)
    }

    /// The smallest voxel value (data units) a visible sample's
    /// neighbourhood must reach, when compositing with skipping: a sample
    /// never exceeds the largest of its eight voxels times `2^G`, so a block
    /// whose voxels are all below this holds only transparent samples.
    fn visible_from(&self) -> Option<u32> {
        let g = self.trilin.params().guard_bits;
        match &self.projection {
            RtlProjection::Composite { classify, .. } if self.skip => {
                Some(classify.first_visible_sample())
                    .filter(|&t| t > 0 && t != u32::MAX)
                    .map(|t| t.div_ceil(1 << g))
            }
            _ => None,
        }
    }

    /// Whether a frame without a gradient may leave the samples outside
    /// each slice's live rays (and, compositing, of blocks that cannot be
    /// visible) unwritten: its projection reads only those (exact: a dead
    /// sample is 0, which MIP, x-ray and MinIP ignore and compositing
    /// skips). First opaque keeps the zeros (a 0 sample meets a 0 threshold).
    fn sparse(&self) -> bool {
        self.skip && !matches!(self.projection, RtlProjection::FirstOpaque { .. })
    }

    /// [`Pipeline::plain_rows`] compiled for AVX2.
    #[cfg_attr(
        target_arch = "x86_64",
        target_feature(enable = "avx2,bmi1,bmi2,lzcnt,popcnt")
    )]
    fn plain_rows_avx2(
        &self,
        geo: &Geo,
        rows: std::ops::Range<usize>,
        sc: &mut Scratch,
        vis: Option<u32>,
        npad: usize,
    ) -> (Vec<[u64; 4]>, Ops) {
        self.plain_rows(geo, rows, sc, vis, npad)
    }

    /// [`Pipeline::shaded_rows`] compiled for AVX2.
    #[cfg_attr(
        target_arch = "x86_64",
        target_feature(enable = "avx2,bmi1,bmi2,lzcnt,popcnt")
    )]
    #[allow(clippy::too_many_arguments)]
    fn shaded_rows_avx2(
        &self,
        geo: &Geo,
        gs: &GradientStage,
        gv: &GradView,
        rows: std::ops::Range<usize>,
        hb: usize,
        sc: &mut Scratch,
        npad: usize,
    ) -> (Vec<[u64; 4]>, Ops) {
        self.shaded_rows::<true>(geo, gs, gv, rows, hb, sc, npad)
    }

    #[allow(clippy::too_many_arguments)]
    fn finish(
        &self,
        raw: Vec<[u64; 4]>,
        pixels: Vec<[f64; 3]>,
        results: Vec<Ops>,
        timing: Ops,
        [wb, hb]: [usize; 2],
        tp: Template,
        guard: Option<Transposed>,
    ) -> Frame {
        let t = Instant::now();
        let mut ops = timing;
        ops.count("template", tp.steps.len() as u64);
        for o in &results {
            ops.add(o);
        }
        match guard {
            Some(Transposed::Wide(buf)) => {
                if let Ok(mut pool) = TRANSPOSE_BUF.lock() {
                    *pool = buf;
                }
            }
            Some(Transposed::Narrow(buf)) => {
                if let Ok(mut pool) = TRANSPOSE_BUF8.lock() {
                    *pool = buf;
                }
            }
            None => {}
        }
        ops.lap("finish", t);
        Frame {
            base: BaseImage {
                size: [wb, hb],
                pixels,
                raw,
            },
            ops,
            template: tp,
        }
    }

    /// The PRP buffer of base row `j` exactly as the frame fetches it:
    /// `(n_w + 1) × (w_b + 1)` voxels, one beam per slice (the last all
    /// zero), beam `s` = row `v0 + j + Y[s]` of slice `s` from
    /// `u0 + X[s]` on, 0 outside the volume.
    pub fn prp_buffer(&self, vol: &Volume, view: &View, j: usize) -> Vec<u16> {
        let tp = self.template_for(view);
        let [wb, _] = view.base_size();
        let [nx, ny, _] = vol.dims;
        let geo = Geo::new(
            Voxels::Wide(&vol.data),
            [1, nx as i64, (nx * ny) as i64],
            view,
            &tp,
        );
        let mut buf = vec![0u16; (view.n[2] + 1) * (wb + 1)];
        geo.fetch(j, &mut buf, None, &mut Ops::default());
        buf
    }

    /// The template `render` uses for `view`.
    pub fn template_for(&self, view: &View) -> Template {
        let tu = &self.template;
        tu.eval(
            tu.quantize_shear(view.dx),
            tu.quantize_shear(view.dy),
            tu.quantize_offset(view.offset),
            view.n[2],
        )
    }

    /// Whether the frame runs TRILIN for sample `s` of ray `r` in PRP row `j`
    /// (with skipping on and no visible-density skipping: its neighbourhood
    /// touches the volume).
    pub fn trilin_live(&self, view: &View, tp: &Template, j: usize, s: usize, r: usize) -> bool {
        let [wb, hb] = view.base_size();
        // The live tests read no voxels.
        let geo = Geo::new(Voxels::Wide(&[]), [0; 3], view, tp);
        if j >= hb || s >= view.n[2] || r >= wb || !geo.rows_live(j, s) {
            return false;
        }
        let (lo, hi) = geo.live_range(s);
        (lo..hi).contains(&r)
    }

    /// Whether the whole eight-voxel neighbourhood of sample `(r, s)` of
    /// base row `j` is inside the volume (MinIP's "inside" flag).
    pub fn sample_inside(&self, view: &View, tp: &Template, j: usize, s: usize, r: usize) -> bool {
        Geo::new(Voxels::Wide(&[]), [0; 3], view, tp).inside(j, s, r)
    }

    /// Capture the TRILIN stimulus of the samples `picks` (PRP row `j`,
    /// slice `s`, ray `r`) from the frame's own PRP buffers — the words the
    /// unit is fed while rendering — together with the sample the frame's
    /// plane computation produces for them.
    pub fn capture_trilin(
        &self,
        vol: &Volume,
        view: &View,
        picks: &[(usize, usize, usize)],
    ) -> Vec<(TrilinIn, u32)> {
        let tp = self.template_for(view);
        let [wb, _] = view.base_size();
        let nw = view.n[2];
        let [nx, ny, _] = vol.dims;
        let geo = Geo::new(
            Voxels::Wide(&vol.data),
            [1, nx as i64, (nx * ny) as i64],
            view,
            &tp,
        );
        let npad = nw.next_power_of_two();
        let mut sc = Scratch::new(nw, wb, npad, wb_blocks(wb));
        let mut ops = Ops::default();
        let cols = wb + 1;
        let mut order: Vec<usize> = (0..picks.len()).collect();
        order.sort_by_key(|&k| picks[k]);
        let mut out = vec![(TrilinIn::default(), 0u32); picks.len()];
        let mut loaded = None;
        for k in order {
            let (j, s, r) = picks[k];
            if loaded != Some(j) {
                geo.fetch(j, &mut sc.cur, None, &mut ops);
                geo.fetch(j + 1, &mut sc.up, None, &mut ops);
                let out_plane = PlaneOut {
                    samples: &mut sc.samples,
                    bmax: &mut sc.bmax,
                    vmask: &mut sc.vmask,
                    live: &mut sc.live,
                    mip: &mut sc.mip,
                };
                self.interpolate_plane(
                    &geo,
                    j,
                    &sc.cur,
                    &sc.up,
                    Select::All,
                    false,
                    out_plane,
                    &mut ops,
                );
                loaded = Some(j);
            }
            let (f, b) = (s * cols + r, (s + 1) * cols + r);
            let st = tp.steps[s];
            let input = TrilinIn {
                p000: sc.cur[f] as u32,
                p100: sc.cur[f + 1] as u32,
                p010: sc.up[f] as u32,
                p110: sc.up[f + 1] as u32,
                p001: sc.cur[b] as u32,
                p101: sc.cur[b + 1] as u32,
                p011: sc.up[b] as u32,
                p111: sc.up[b + 1] as u32,
                wz: tp.offset,
                wx: st.wx,
                wy: st.wy,
            };
            out[k] = (input, sc.samples[s * wb + r]);
        }
        out
    }

    /// TRILIN for rays `a .. a + out.len()` of slice `s` from the PRP pair
    /// `(cur, up, cols)`; returns the number of samples.
    #[inline(always)]
    fn trilin_run(
        &self,
        geo: &Geo,
        st: crate::template::Step,
        (cur, up, cols): (&[u16], &[u16], usize),
        s: usize,
        a: usize,
        out: &mut [u32],
    ) -> u64 {
        let f0 = &cur[s * cols + a..(s + 1) * cols];
        let f1 = &up[s * cols + a..(s + 1) * cols];
        let b0 = &cur[(s + 1) * cols + a..(s + 2) * cols];
        let b1 = &up[(s + 1) * cols + a..(s + 2) * cols];
        self.trilin
            .eval_row(f0, f1, b0, b1, geo.tp.offset, st.wx, st.wy, out);
        out.len() as u64
    }

    /// TRILIN over one PRP pair (`cur`: PRP `j`, `up`: PRP `j + 1`):
    /// `out.samples[s * wb + r]`, the block maxima `out.bmax` (compositing
    /// with skipping) and the live rays of each slice `out.live`.
    ///
    /// `sel` chooses the blocks of rays interpolated (see [`Select`]); the
    /// others hold 0, or with `sparse` are left unwritten (their maxima are
    /// 0 and nothing reads them).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn interpolate_plane(
        &self,
        geo: &Geo,
        j: usize,
        cur: &[u16],
        up: &[u16],
        sel: Select,
        sparse: bool,
        out: PlaneOut,
        ops: &mut Ops,
    ) {
        let PlaneOut {
            samples,
            bmax,
            vmask,
            live,
            mip,
        } = out;
        // MIP: each block's smallest running maximum (over all its rays, at
        // most the smallest over those a slice reaches).
        let mut floor = Vec::new();
        if matches!(sel, Select::Mip { .. }) {
            mip.fill(0);
            floor = vec![0u32; wb_blocks(geo.wb)];
        }
        let nb = wb_blocks(geo.wb);
        let (wb, nw) = (geo.wb, geo.nw);
        let cols = wb + 1;
        let mut evaluated = 0u64;
        let need_bmax = self.skip && matches!(self.projection, RtlProjection::Composite { .. });
        let words = nw.div_ceil(64);
        if need_bmax {
            vmask.fill(0);
        }
        // The blocks a selection picks in a slice, one bit each.
        let mut pick = vec![0u64; nb.div_ceil(64)];
        for s in 0..nw {
            let row = &mut samples[s * wb..(s + 1) * wb];
            let (lo, hi) = if !self.skip {
                (0, wb)
            } else if geo.rows_live(j, s) {
                geo.live_range(s)
            } else {
                (0, 0)
            };
            live[s] = (lo, hi);
            if !sparse {
                row[..lo].fill(0);
                row[hi..].fill(0);
            }
            let st = geo.tp.steps[s];
            let m = &mut bmax[s * nb..(s + 1) * nb];
            if need_bmax {
                m.fill(0);
            }
            // The blocks a selection may pick, and whether it picks `b`.
            let (blo, bhi) = (lo / BLOCK, hi.div_ceil(BLOCK));
            let (from, to) = match sel {
                _ if lo >= hi && !matches!(sel, Select::Needed { .. }) => continue,
                Select::Needed { .. } => (0, nb),
                _ => (blo, bhi),
            };
            if let Select::Mip { g, cmax, umax } = sel {
                // Runs of blocks that may raise a running maximum: a sample
                // is at most its largest voxel × 2^G, so a block whose
                // voxels stay at or below the smallest running maximum of
                // its rays (`floor`, kept per block) cannot raise any.
                let raises = |b: usize, floor: &[u32]| {
                    let v = cmax[s * nb + b]
                        .max(cmax[(s + 1) * nb + b])
                        .max(umax[s * nb + b])
                        .max(umax[(s + 1) * nb + b]);
                    ((v as u32) << g) > floor[b]
                };
                let mut b = blo;
                while b < bhi {
                    if !raises(b, &floor) {
                        b += 1;
                        continue;
                    }
                    let start = b;
                    while b < bhi && raises(b, &floor) {
                        b += 1;
                    }
                    let (a, e) = ((start * BLOCK).max(lo), (b * BLOCK).min(hi));
                    let cb = (cur, up, cols);
                    evaluated += self.trilin_run(geo, st, cb, s, a, &mut row[a..e]);
                    for (m, &x) in mip[a..e].iter_mut().zip(&row[a..e]) {
                        *m = (*m).max(x);
                    }
                    for (bb, f) in floor.iter_mut().enumerate().take(b).skip(start) {
                        let rays = &mip[bb * BLOCK..((bb + 1) * BLOCK).min(wb)];
                        *f = rays.iter().fold(u32::MAX, |x, &y| x.min(y));
                    }
                }
                continue;
            }
            sel.mask(s, nb, &mut pick);
            for (start, b, picked) in Runs::new(&pick, from, to) {
                let (x0, x1) = (start * BLOCK, (b * BLOCK).min(wb));
                let (a, e) = (x0.max(lo), x1.min(hi));
                if picked {
                    if a < e {
                        row[x0..a].fill(0);
                        row[e..x1].fill(0);
                        let cb = (cur, up, cols);
                        evaluated += self.trilin_run(geo, st, cb, s, a, &mut row[a..e]);
                        if need_bmax {
                            block_max(row, m, start, b);
                            for (bb, &x) in m.iter().enumerate().take(b).skip(start) {
                                if x >= geo.first_visible {
                                    vmask[bb * words + s / 64] |= 1 << (s % 64);
                                }
                            }
                        }
                    } else {
                        row[x0..x1].fill(0);
                    }
                } else if !sparse && a < e {
                    row[a..e].fill(0);
                }
            }
        }
        ops.count("trilin", evaluated);
        ops.samples_skipped += (nw * wb) as u64 - evaluated;
    }

    /// The projection tree of every ray of one PRP; appends `wb` roots.
    ///
    /// Rays are processed in blocks of [`BLOCK`]: the tree is reduced level by
    /// level over rows of a block (node `k` of a level combines rows `2k` and
    /// `2k + 1`, the same association as a per-ray tree), which keeps the
    /// working set in cache and the inner loops over adjacent rays.
    #[inline(always)]
    fn project_plane(
        &self,
        geo: &Geo,
        j: usize,
        sc: &mut Scratch,
        npad: usize,
        out: &mut Vec<[u64; 4]>,
        ops: &mut Ops,
    ) {
        let (samples, bmax, store, level) = (&sc.samples, &sc.bmax, &mut sc.store, &mut sc.leaves);
        let (vmask, words) = (&sc.vmask, geo.nw.div_ceil(64));
        let (live, mip) = (&sc.live, &sc.mip);
        let nb = wb_blocks(geo.wb);
        let (wb, nw) = (geo.wb, geo.nw);
        let mut tree = TreeOps::default();
        match &self.projection {
            RtlProjection::Composite { classify, quant } => {
                let a = classify.params().alpha_bits;
                let one = 1u32 << a;
                let skip = self.skip;
                let skip_zero = skip && classify.zero_is_transparent();
                let mut lookups = 0u64;
                // Rows of a block live in `store`; a level is a list of row
                // handles, `None` for a row that is transparent in every ray of
                // the block (an identity node: the other child passes through
                // unchanged, exactly). Without `skip` every row is stored and
                // every node evaluated.
                let first_visible = classify.first_visible_sample();
                // With `skip` the tree is built as the rows stream in, and the
                // rays already opaque take transparent samples ([`StreamTree`]).
                let mut stream = StreamTree::new(npad);
                for r0 in (0..wb).step_by(BLOCK) {
                    let bw = BLOCK.min(wb - r0);
                    let na = NodeArgs {
                        bw,
                        one,
                        a,
                        quant: *quant,
                    };
                    let all = (1u32 << bw) - 1;
                    level.clear();
                    stream.reset();
                    let b = r0 / BLOCK;
                    // Masks mark the slices reaching the first visible
                    // sample; when 0 is visible every slice is visited.
                    let bits =
                        (skip && first_visible > 0).then(|| &vmask[b * words..(b + 1) * words]);
                    for s in Slices::new(bits, 0..npad) {
                        if skip && (s >= nw || stream.done == all) {
                            break;
                        }
                        let dst = &mut store[s * BLOCK..s * BLOCK + bw];
                        let mut any = false;
                        let row = if s < nw {
                            &samples[s * wb + r0..s * wb + r0 + bw]
                        } else {
                            &samples[..0]
                        };
                        // Rows whose samples all lie below the first non-transparent
                        // LUT entry are transparent: no lookups, no writes.
                        if skip && bmax[s * nb + r0 / BLOCK] < first_visible {
                            continue;
                        }
                        let done = stream.done;
                        if s < nw {
                            for (k, (d, &x)) in dst.iter_mut().zip(row).enumerate() {
                                let v = if skip && (done >> k & 1 == 1 || skip_zero && x == 0) {
                                    [0; 4]
                                } else {
                                    lookups += 1;
                                    classify.eval(x)
                                };
                                any |= (v[0] | v[1] | v[2] | v[3]) != 0;
                                *d = v;
                            }
                        } else {
                            dst.fill([0; 4]);
                        }
                        add_row(skip, any, s, level, &mut stream, store, na, &mut tree);
                    }
                    let root = block_root(skip, level, &mut stream, npad, store, na, &mut tree);
                    emit_roots(out, store, root, bw);
                }
                ops.count("classify", lookups);
            }
            proj => {
                // MIP, MinIP, x-ray and first opaque are associative: a
                // front-to-back fold over the rows gives the tree's root bit
                // for bit, with the rows read contiguously. The RPC still
                // performs npad − 1 node operations per ray.
                let thr = if let RtlProjection::FirstOpaque { threshold } = proj {
                    *threshold as u64
                } else {
                    0
                };
                let mut acc = vec![0u64; wb];
                let fold = |acc: &mut [u64], op: &dyn Fn(u64, u64) -> u64| {
                    for s in 0..nw {
                        for (a, &x) in acc.iter_mut().zip(&samples[s * wb..(s + 1) * wb]) {
                            *a = op(*a, x as u64);
                        }
                    }
                };
                // The rays of slice `s` whose samples may be non-zero (with
                // sparse planes, the only ones written; a 0 sample changes
                // neither a maximum, a sum, nor MinIP, which reads only
                // samples inside the volume).
                let span = |s: usize| if self.sparse() { live[s] } else { (0, wb) };
                match proj {
                    RtlProjection::Mip if self.skip => {
                        // Folded during interpolation (`Select::Mip`).
                        acc.iter_mut().zip(mip).for_each(|(a, &x)| *a = x as u64);
                    }
                    RtlProjection::Mip => {
                        // Samples are u32: the maximum is taken in u32 lanes.
                        let mut m = vec![0u32; wb];
                        for s in 0..nw {
                            let (lo, hi) = span(s);
                            for (a, &x) in
                                m[lo..hi].iter_mut().zip(&samples[s * wb + lo..s * wb + hi])
                            {
                                *a = (*a).max(x);
                            }
                        }
                        acc.iter_mut().zip(&m).for_each(|(a, &x)| *a = x as u64);
                    }
                    RtlProjection::Xray => {
                        for s in 0..nw {
                            let (lo, hi) = span(s);
                            for (a, &x) in acc[lo..hi]
                                .iter_mut()
                                .zip(&samples[s * wb + lo..s * wb + hi])
                            {
                                *a += x as u64;
                            }
                        }
                    }
                    RtlProjection::MinIp => {
                        acc.fill(u64::MAX);
                        for s in 0..nw {
                            let (lo, hi) = span(s);
                            for (r, a) in acc.iter_mut().enumerate().take(hi).skip(lo) {
                                if geo.inside(j, s, r) {
                                    *a = (*a).min(samples[s * wb + r] as u64);
                                }
                            }
                        }
                        acc.iter_mut()
                            .filter(|a| **a == u64::MAX)
                            .for_each(|a| *a = 0);
                    }
                    _ => {
                        acc.fill(u64::MAX);
                        fold(&mut acc, &|a, x| {
                            if a != u64::MAX {
                                a
                            } else if x >= thr {
                                x
                            } else {
                                u64::MAX
                            }
                        });
                        acc.iter_mut()
                            .filter(|a| **a == u64::MAX)
                            .for_each(|a| *a = 0);
                    }
                }
                tree.nodes += ((npad - 1) * wb) as u64;
                out.extend(acc.iter().map(|&v| [v, 0, 0, 0]));
            }
        }
        ops.count("rpc", tree.nodes);
        ops.nodes_skipped += tree.skipped;
    }

    /// Rows `rows` of a frame with a gradient: a window of three sample
    /// planes (below, current, above) slides down the rows; plane `j + 1`
    /// is interpolated before row `j` is shaded and projected. Planes
    /// outside the base plane (`−1`, `hb`) and samples outside it read 0.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn shaded_rows<const WIDE: bool>(
        &self,
        geo: &Geo,
        gs: &GradientStage,
        gv: &GradView,
        rows: std::ops::Range<usize>,
        hb: usize,
        sc: &mut Scratch,
        npad: usize,
    ) -> (Vec<[u64; 4]>, Ops) {
        let mut ops = Ops::default();
        let mut out = Vec::with_capacity(rows.len() * geo.wb);
        let start = rows.start;
        // PRPs in a ring of four (plane `p` is interpolated from PRPs `p`
        // and `p + 1`; choosing its blocks reads the maxima of PRPs
        // `p − 1 ..= p + 2`).
        sc.ring_tag = [None; 4];
        sc.hot_tag = [None; HOT_SLOTS];
        let vis = self.visible_from();
        if start > 0 {
            self.ring_plane::<WIDE>(geo, vis, sc, start - 1, &mut ops);
            std::mem::swap(&mut sc.samples, &mut sc.prev);
        } else {
            sc.prev.fill(0);
        }
        self.ring_plane::<WIDE>(geo, vis, sc, start, &mut ops);
        std::mem::swap(&mut sc.samples, &mut sc.mid);
        std::mem::swap(&mut sc.bmax, &mut sc.mid_bmax);
        std::mem::swap(&mut sc.vmask, &mut sc.mid_vmask);
        for j in rows {
            if j + 1 < hb {
                self.ring_plane::<WIDE>(geo, vis, sc, j + 1, &mut ops);
                std::mem::swap(&mut sc.samples, &mut sc.next);
                std::mem::swap(&mut sc.bmax, &mut sc.next_bmax);
                std::mem::swap(&mut sc.vmask, &mut sc.next_vmask);
            } else {
                sc.next.fill(0);
                sc.next_bmax.fill(0);
                sc.next_vmask.fill(0);
            }
            let t = Instant::now();
            self.project_shaded(geo, gs, gv, sc, npad, &mut out, &mut ops);
            ops.lap("project", t);
            std::mem::swap(&mut sc.prev, &mut sc.mid);
            std::mem::swap(&mut sc.mid, &mut sc.next);
            std::mem::swap(&mut sc.mid_bmax, &mut sc.next_bmax);
            std::mem::swap(&mut sc.mid_vmask, &mut sc.next_vmask);
        }
        (out, ops)
    }

    /// Interpolate plane `p` of a gradient frame into `sc.samples` /
    /// `sc.bmax` from the ring of PRPs (fetching those missing). With
    /// `vis` (see [`Pipeline::visible_from`]) only the blocks
    /// [`Select::Needed`] picks are interpolated, from the
    /// [`dilated_bits`] of PRPs `p − 1 ..= p + 2`.
    #[inline(always)]
    fn ring_plane<const WIDE: bool>(
        &self,
        geo: &Geo,
        vis: Option<u32>,
        sc: &mut Scratch,
        p: usize,
        ops: &mut Ops,
    ) {
        for q in p.saturating_sub(1)..=p + 2 {
            let k = q % 4;
            if sc.ring_tag[k] != Some(q) {
                let t = Instant::now();
                // Blocks are picked from beams `s − 1 ..= s + 2` of PRPs
                // `p − 1 ..= p + 2` (`Select::Needed`): `d` = 2.
                let planned = sc.plan_beams(geo, q, vis, REACH_SHADED);
                let (need, hot) = (&sc.beam_need[..], &sc.beam_hot[..]);
                geo.fetch(q, &mut sc.ring_buf[k], planned.then_some(need), ops);
                let t = ops.lap_to("fetch", t);
                if let Some(th) = vis {
                    let (buf, wv) = (&sc.ring_buf[k], &mut sc.ring_wv[k]);
                    let (cb, rb) = (&mut sc.col_bits, &mut sc.row_bits);
                    dilated_bits::<WIDE>(buf, geo, th, planned.then_some(hot), cb, rb, wv);
                    ops.lap("maxima", t);
                }
                sc.ring_tag[k] = Some(q);
            }
        }
        let sel = match vis {
            Some(_) => {
                // PRP −1 borders no plane that is shaded: no bit is set.
                let wv = [p.wrapping_sub(1), p, p + 1, p + 2].map(|q| {
                    if q == usize::MAX {
                        &sc.zero_wv[..]
                    } else {
                        &sc.ring_wv[q % 4][..]
                    }
                });
                Select::Needed { wv }
            }
            None => Select::All,
        };
        let out_plane = PlaneOut {
            samples: &mut sc.samples,
            bmax: &mut sc.bmax,
            vmask: &mut sc.vmask,
            live: &mut sc.live,
            mip: &mut sc.mip,
        };
        let (cur, up) = (&sc.ring_buf[p % 4], &sc.ring_buf[(p + 1) % 4]);
        let t = Instant::now();
        self.interpolate_plane(geo, p, cur, up, sel, vis.is_some(), out_plane, ops);
        ops.lap("trilin", t);
    }

    /// The compositing tree of every ray of the middle plane of the window,
    /// with each visible sample's opacity (2D table) and colour (SHADE) from
    /// its ABC gradient. Transparent samples (in every magnitude bin) are
    /// `[0; 4]` whatever their gradient, so with `skip` no ABC or SHADE runs
    /// for them.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn project_shaded(
        &self,
        geo: &Geo,
        gs: &GradientStage,
        gv: &GradView,
        sc: &mut Scratch,
        npad: usize,
        out: &mut Vec<[u64; 4]>,
        ops: &mut Ops,
    ) {
        let RtlProjection::Composite { classify, quant } = &self.projection else {
            unreachable!("a gradient stage is only built for compositing")
        };
        let (wb, nw) = (geo.wb, geo.nw);
        let nb = wb_blocks(wb);
        let planes = [&sc.prev, &sc.mid, &sc.next];
        let at = |p: usize, s: i64, r: i64| -> u32 {
            if s < 0 || r < 0 || s >= nw as i64 || r >= wb as i64 {
                0
            } else {
                planes[p][s as usize * wb + r as usize]
            }
        };
        // Samples away from the plane's edges read every neighbour inside it.
        let at_inner =
            |p: usize, s: i64, r: i64| -> u32 { planes[p][s as usize * wb + r as usize] };
        let (store, level, bmax) = (&mut sc.store, &mut sc.leaves, &sc.mid_bmax);
        let (vmask, words) = (&sc.mid_vmask, nw.div_ceil(64));
        let a = classify.params().alpha_bits;
        let one = 1u32 << a;
        let skip = self.skip;
        let first_visible = classify.first_visible_sample();
        let modulated = gs.mag_edges.is_some();
        let (mut lookups, mut grads, mut shaded) = (0u64, 0u64, 0u64);
        let mut tree = TreeOps::default();
        let mut stream = StreamTree::new(npad);
        for r0 in (0..wb).step_by(BLOCK) {
            let bw = BLOCK.min(wb - r0);
            let na = NodeArgs {
                bw,
                one,
                a,
                quant: *quant,
            };
            level.clear();
            // With `skip`, the tree is built as the samples stream in, front
            // to back (a binary counter of completed subtrees: the same
            // association as level by level). Once a completed subtree of a
            // ray is opaque — opacity exactly the fixed-point 1.0 — nothing
            // behind it changes the root: every node containing it is
            // opaque (a node with an opaque right child has opacity
            // αL + (1 − αL)·1, exact) and a node with an opaque left child is
            // that child. Such a ray's later samples are taken as
            // transparent without ABC or SHADE; when all the block's rays
            // are opaque the rest of the block is not visited.
            let all = (1u32 << bw) - 1;
            stream.reset();
            let b = r0 / BLOCK;
            // Masks mark the slices reaching the first visible sample; when
            // 0 is visible every slice is visited.
            let bits = (skip && first_visible > 0).then(|| &vmask[b * words..(b + 1) * words]);
            for s in Slices::new(bits, 0..npad) {
                if skip && (s >= nw || stream.done == all) {
                    break;
                }
                if skip && bmax[s * nb + r0 / BLOCK] < first_visible {
                    continue;
                }
                let done = stream.done;
                let dst = &mut store[s * BLOCK..s * BLOCK + bw];
                if s >= nw {
                    dst.fill([0; 4]);
                    level.push((s, s));
                    continue;
                }
                // The rays to shade: with `skip`, those not yet opaque whose
                // sample is not transparent in every bin (a bit mask, so the
                // loop below has no data-dependent branch per ray); the
                // others are `[0; 4]`.
                let xs = &planes[1][s * wb + r0..s * wb + r0 + bw];
                let mut live = all;
                if skip {
                    live &= !done;
                    for (k, &x) in xs.iter().enumerate() {
                        live &= !((classify.transparent_in_all_bins(x) as u32) << k);
                    }
                    if live == 0 {
                        // Transparent in every ray: the row is not streamed
                        // into the tree, so it need not be stored.
                        continue;
                    }
                }
                dst.fill([0; 4]);
                let mut any = false;
                let mut m = live;
                while m != 0 {
                    let k = m.trailing_zeros() as usize;
                    m &= m - 1;
                    let (r, x) = (r0 + k, xs[k]);
                    grads += 1;
                    let dd = if s >= 1 && s + 1 < nw && r >= 1 && r + 1 < wb {
                        gs.differences(gv, at_inner, s as i64, r as i64)
                    } else {
                        gs.differences(gv, at, s as i64, r as i64)
                    };
                    let g = gs.shade.gradient(&gv.sv, dd);
                    lookups += 1;
                    let leaf = if modulated {
                        let q: u128 = g.iter().map(|&c| (c as i128 * c as i128) as u128).sum();
                        classify.eval_bin(x, Shade::magnitude_bin(q, &gv.edges_sq))
                    } else {
                        classify.eval(x)
                    };
                    let v = if gs.lighting.is_some() {
                        shaded += 1;
                        gs.shade.eval_gradient(&gv.sv, g, leaf).out
                    } else {
                        leaf
                    };
                    any |= (v[0] | v[1] | v[2] | v[3]) != 0;
                    dst[k] = v;
                }
                add_row(skip, any, s, level, &mut stream, store, na, &mut tree);
            }
            let root = block_root(skip, level, &mut stream, npad, store, na, &mut tree);
            emit_roots(out, store, root, bw);
        }
        ops.count("classify", lookups);
        ops.count("abc", grads);
        ops.count("shade", if gs.lighting.is_some() { shaded } else { grads });
        ops.count("rpc", tree.nodes);
        ops.nodes_skipped += tree.skipped;
    }

    /// A ray's root as an RGB pixel in `[0, 1]`.
    fn to_rgb(&self, vol: &Volume, nw: usize) -> impl Fn(&[u64; 4]) -> [f64; 3] + Sync {
        let g = self.trilin.params().guard_bits;
        let full = vol.max_value() as f64 * (g as f64).exp2();
        // `None`: compositing, colour channels over the fixed-point 1.0;
        // otherwise the value over its full scale.
        let (one, scale) = match &self.projection {
            RtlProjection::Composite { classify, .. } => {
                (Some((classify.params().alpha_bits as f64).exp2()), 0.0)
            }
            RtlProjection::Xray => (None, nw as f64 * full),
            _ => (None, full),
        };
        move |p| match one {
            Some(one) => [p[1] as f64 / one, p[2] as f64 / one, p[3] as f64 / one],
            None => [(p[0] as f64 / scale).min(1.0); 3],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `Runs` gives the maximal runs of equal bits, in order, covering
    /// `from..to` exactly, also across word boundaries.
    #[test]
    fn runs_are_the_maximal_runs_of_equal_bits() {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        for case in 0..300usize {
            let n = 1 + case % 200;
            let words: Vec<u64> = (0..n.div_ceil(64))
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    // Long runs too: whole words of ones or zeros.
                    match x % 4 {
                        0 => 0,
                        1 => u64::MAX,
                        _ => x,
                    }
                })
                .collect();
            let bit = |b: usize| words[b / 64] >> (b % 64) & 1 == 1;
            let (from, to) = ((x as usize >> 8) % n, n - (x as usize >> 20) % 3.min(n));
            let mut want = Vec::new();
            let mut b = from;
            while b < to {
                let start = b;
                while b < to && bit(b) == bit(start) {
                    b += 1;
                }
                want.push((start, b, bit(start)));
            }
            let got: Vec<_> = Runs::new(&words, from, to).collect();
            assert_eq!(got, want, "case {case}: {from}..{to}");
        }
    }

    /// The streaming tree (rows pushed as they arrive, absent rows left
    /// out, rays that became opaque fed transparent samples) gives the
    /// root of the full level-by-level tree evaluating every node.
    #[test]
    fn stream_tree_equals_the_full_tree() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        let (a, one) = (12u32, 1u32 << 12);
        for case in 0..400 {
            let nw = 1 + (next() % 70) as usize;
            let npad = nw.next_power_of_two();
            let bw = 1 + (next() % BLOCK as u64) as usize;
            let quant = [Quant::Trunc, Quant::HalfUp, Quant::HalfEven][case % 3];
            // Rows: mostly transparent, some opaque samples, some heavy.
            let rows: Vec<Vec<[u32; 4]>> = (0..nw)
                .map(|_| {
                    let kind = next() % 4;
                    (0..bw)
                        .map(|_| {
                            let al = match (kind, next() % 5) {
                                (0, _) => 0,
                                (_, 0) => one,
                                (_, 1) => 0,
                                _ => (next() % one as u64) as u32,
                            };
                            let mut c = || (next() % (al as u64 + 1)) as u32;
                            [al, c(), c(), c()]
                        })
                        .collect()
                })
                .collect();
            let mut store = vec![[0u32; 4]; npad * BLOCK];
            let mut leaves = Vec::new();
            for s in 0..npad {
                if s < nw {
                    store[s * BLOCK..s * BLOCK + bw].copy_from_slice(&rows[s]);
                }
                leaves.push((s, s));
            }
            let n = NodeArgs { bw, one, a, quant };
            let mut t = TreeOps::default();
            let h = reduce_block(&mut store, &mut leaves, npad, n, false, &mut t);
            let h = h.expect("every row stored");
            let want = store[h * BLOCK..h * BLOCK + bw].to_vec();

            let mut store = vec![[0u32; 4]; npad * BLOCK];
            let mut st = StreamTree::new(npad);
            let mut t = TreeOps::default();
            for (s, row) in rows.iter().enumerate() {
                let done = st.done;
                let mut any = false;
                for (k, v) in row.iter().enumerate() {
                    let v = if done >> k & 1 == 1 { [0; 4] } else { *v };
                    any |= v != [0; 4];
                    store[s * BLOCK + k] = v;
                }
                if any {
                    st.push(s, s, &mut store, n, &mut t);
                }
            }
            let got = match st.finish(npad, &mut store, n, &mut t) {
                Some(h) => store[h * BLOCK..h * BLOCK + bw].to_vec(),
                None => vec![[0; 4]; bw],
            };
            assert_eq!(got, want, "case {case}: nw {nw}, bw {bw}");
            assert_eq!(t.nodes + t.skipped, ((npad - 1) * bw) as u64, "case {case}");
        }
    }

    #[test]
    fn bits_at_least_is_the_comparison() {
        let mut x = 0x2545_f491_4f6c_dd1du64;
        for case in 0..2000usize {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let n = if case % 3 == 0 { 64 } else { case % 65 };
            let m: Vec<u16> = (0..n)
                .map(|k| (x.rotate_left(k as u32 * 7) as u16) >> (case % 16))
                .collect();
            let t = match case % 5 {
                0 => 0,
                1 => u32::from(m.first().copied().unwrap_or(1)),
                2 => 1 << (case % 17),
                3 => 65535,
                _ => u32::MAX,
            };
            let want = m
                .iter()
                .enumerate()
                .fold(0u64, |b, (k, &v)| b | ((v as u32 >= t) as u64) << k);
            assert_eq!(bits_at_least(&m, t), want, "{m:?} {t}");
            #[cfg(target_arch = "x86_64")]
            if let (Ok(m), true) = (<&[u16; 64]>::try_from(&m[..]), wide_lanes()) {
                // SAFETY: the CPU has AVX2 (`wide_lanes`).
                assert_eq!(unsafe { bits_at_least_avx2(m, t) }, want, "{m:?} {t}");
            }
        }
    }

    /// A block's bit is whether any voxel of its window reaches `t`, for
    /// rows of every length around word and block edges.
    #[test]
    fn row_block_bits_match_the_windows() {
        fn check<const L: usize, const R: usize>(row: &[u16], t: u32) {
            let nb = wb_blocks(row.len() - 1);
            let mut col = vec![0; row.len().div_ceil(64)];
            let mut got = vec![0u64; nb.div_ceil(64)];
            row_block_bits::<L, R, false>(row, t, nb, &mut col, &mut got);
            if wide_lanes() {
                let mut wide = vec![0u64; nb.div_ceil(64)];
                row_block_bits::<L, R, true>(row, t, nb, &mut col, &mut wide);
                assert_eq!(wide, got, "AVX2 build");
            }
            let mut want = vec![0u64; nb.div_ceil(64)];
            for b in 0..nb {
                let lo = (b * BLOCK).saturating_sub(L);
                let hi = (b * BLOCK + BLOCK + R).min(row.len());
                if row[lo..hi].iter().any(|&v| v as u32 >= t) {
                    want[b / 64] |= 1 << (b % 64);
                }
            }
            assert_eq!(got, want, "L {L} R {R} len {} t {t}", row.len());
        }
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        for case in 0..600usize {
            let len = 2 + case % 1100;
            let row: Vec<u16> = (0..len)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    // Mostly below the threshold, so single voxels decide.
                    if x.is_multiple_of(23) {
                        200
                    } else {
                        (x % 100) as u16
                    }
                })
                .collect();
            check::<1, 2>(&row, 150);
            check::<0, 1>(&row, 150);
            check::<1, 2>(&row, 0);
            check::<1, 2>(&row, 99);
        }
    }

    #[test]
    fn transpose_xy_matches_the_definition_at_ragged_sizes() {
        for dims in [
            [1, 1, 1],
            [8, 8, 1],
            [16, 16, 2],
            [17, 33, 3],
            [40, 7, 2],
            [5, 48, 1],
            [24, 9, 2],
            // Several runs of planes (and their edges), sparse hot beams.
            [20, 9, 70],
            [41, 12, 80],
        ] {
            let mut vol = Volume::zeros(dims, 16).unwrap();
            let sparse = dims[2] > 32;
            for (i, v) in vol.data.iter_mut().enumerate() {
                *v = (i * 7919 % 65521) as u16;
                if sparse && i % 997 != 0 {
                    *v %= 1000;
                }
            }
            let (mut t, mut beams, mut rows) = (Vec::<u16>::new(), vec![7; 3], Vec::new());
            transpose_xy(&vol, &mut t, &mut beams, None, 0);
            // 8-bit voxels in 8-bit cells, in both builds.
            let mut vol8 = vol.clone();
            vol8.data.iter_mut().for_each(|v| *v &= 0xff);
            let (mut t16, mut b16) = (Vec::<u16>::new(), Vec::new());
            transpose_xy(&vol8, &mut t16, &mut b16, None, 0);
            for wide in [true, false] {
                set_wide_lanes(wide);
                let (mut t8, mut b8) = (Vec::<u8>::new(), Vec::new());
                transpose_xy(&vol8, &mut t8, &mut b8, None, 0);
                assert!(
                    t8.iter().map(|&v| v as u16).eq(t16.iter().copied()),
                    "{dims:?}"
                );
                assert_eq!(b8, b16, "{dims:?}");
            }
            set_wide_lanes(true);
            let [nx, ny, nz] = dims;
            for z in 0..nz {
                for y in 0..ny {
                    for x in 0..nx {
                        assert_eq!(
                            t[y + ny * (x + nx * z)],
                            vol.data[x + nx * (y + ny * z)],
                            "{dims:?}"
                        );
                    }
                }
            }
            // The x86-64 baseline build gives the same.
            set_wide_lanes(false);
            let (mut t0, mut beams0) = (Vec::<u16>::new(), Vec::new());
            transpose_xy(&vol, &mut t0, &mut beams0, None, 0);
            set_wide_lanes(true);
            assert!(t0 == t && beams0 == beams, "{dims:?}");
            // Skipping beams: the same maxima, and the same rows wherever a
            // beam within ±d columns and ±2d planes reaches the threshold
            // (the rest poisoned in debug builds, left alone otherwise).
            for (th, d) in [
                (60_000u32, 1usize),
                (64_000, 2),
                (2_000, 1),
                (2_000, 2),
                (0, 1),
            ] {
                for wide in [true, false] {
                    set_wide_lanes(wide);
                    let (mut ts, mut bs) = (vec![1u16; vol.data.len()], Vec::new());
                    transpose_xy(&vol, &mut ts, &mut bs, Some((th, d)), 9);
                    assert_eq!(bs, beams, "{dims:?} {th} {d}");
                    let hot = |x: i64, z: i64| {
                        (0..nx as i64).contains(&x)
                            && (0..nz as i64).contains(&z)
                            && beams[x as usize + nx * z as usize] as u32 >= th
                    };
                    let mut needed = 0;
                    for z in 0..nz {
                        for x in 0..nx {
                            let g = (x / TILE * TILE) as i64;
                            let (d, z) = (d as i64, z as i64);
                            let need = (g - d..g + TILE as i64 + d)
                                .any(|x| (z - 2 * d..=z + 2 * d).any(|z| hot(x, z)));
                            needed += need as usize;
                            let (x, z) = (x, z as usize);
                            let row = &ts[ny * (x + nx * z)..ny * (x + 1 + nx * z)];
                            let want = if need {
                                t[ny * (x + nx * z)..ny * (x + 1 + nx * z)].to_vec()
                            } else {
                                vec![if cfg!(debug_assertions) { 9 } else { 1 }; ny]
                            };
                            assert_eq!(row, &want[..], "{dims:?} {th} {d}: x {x} z {z}");
                        }
                    }
                    if sparse && th == 2_000 {
                        assert!(needed > 0 && needed < nx * nz, "{dims:?} {d}: {needed}");
                    }
                }
                set_wide_lanes(true);
            }
            // The beam maxima are the maxima of the transposed rows, and
            // those of the untransposed volume's rows are the other axis's.
            row_beams(&t, ny, &mut rows);
            assert_eq!(beams, rows, "{dims:?}");
            row_beams(&vol.data, nx, &mut rows);
            for z in 0..nz {
                for y in 0..ny {
                    let m = (0..nx).map(|x| vol.data[x + nx * (y + ny * z)]).max();
                    assert_eq!(Some(rows[y + ny * z]), m, "{dims:?}");
                }
            }
        }
    }
}
