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
//! TRILIN (its output for zero inputs is exactly 0), and RPC nodes with a
//! transparent child or an opaque left child are not evaluated; the result
//! is bit-identical with `skip = false` (tested).

use crate::classify::{Classify, Rgba};
use crate::fx::Quant;
use crate::rpc::{self, TreeOps};
use crate::template::{Template, TemplateUnit};
use crate::trilin::Trilin;
use cube3_core::view::View;
use cube3_core::volume::Volume;
use rayon::prelude::*;
use std::collections::BTreeMap;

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
}

impl Ops {
    fn add(&mut self, o: &Ops) {
        for (k, v) in &o.units {
            *self.units.entry(k).or_insert(0) += v;
        }
        self.samples_skipped += o.samples_skipped;
        self.nodes_skipped += o.nodes_skipped;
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

/// Geometry shared by the PRPs of one frame.
struct Geo<'a> {
    vol: &'a Volume,
    view: &'a View,
    tp: &'a Template,
    u0: i64,
    v0: i64,
    wb: usize,
    nw: usize,
}

impl Geo<'_> {
    /// Fetch the PRP of base row `j` into `buf` (`(nw + 1) × (wb + 1)`).
    fn fetch(&self, j: usize, buf: &mut [u16], ops: &mut Ops) {
        let cols = self.wb + 1;
        buf.fill(0);
        let bv = self.v0 + j as i64;
        let n = self.view.n;
        let mut fetched = 0u64;
        for s in 0..self.nw {
            let st = self.tp.steps[s];
            let v = bv + st.y as i64;
            if v < 0 || v >= n[1] as i64 {
                continue;
            }
            // Columns r with 0 ≤ u0 + r + X[s] < n_u.
            let off = self.u0 + st.x as i64;
            let lo = (-off).max(0) as usize;
            let hi = ((n[0] as i64 - off).min(cols as i64)).max(0) as usize;
            if lo >= hi {
                continue;
            }
            let row = &mut buf[s * cols..(s + 1) * cols];
            let first = self.view.voxel_of(off + lo as i64, v, s as i64);
            let next = self.view.voxel_of(off + lo as i64 + 1, v, s as i64);
            let idx = |p: [i64; 3]| {
                p[0] + self.vol.dims[0] as i64 * (p[1] + self.vol.dims[1] as i64 * p[2])
            };
            let (i0, stride) = (idx(first), idx(next) - idx(first));
            for (k, out) in row[lo..hi].iter_mut().enumerate() {
                *out = self.vol.data[(i0 + stride * k as i64) as usize];
            }
            fetched += (hi - lo) as u64;
        }
        ops.count("prp_fetch", fetched);
    }

    /// Rays `r` of slice `s` whose neighbourhood may touch the volume.
    fn live_range(&self, s: usize) -> (usize, usize) {
        let n = self.view.n;
        let (a, b) = (self.tp.steps[s].x as i64, self.tp.steps[s + 1].x as i64);
        let lo = (-(self.u0 + b) - 1).max(0) as usize;
        let hi = (n[0] as i64 - (self.u0 + a)).clamp(0, self.wb as i64) as usize;
        (lo.min(hi), hi)
    }

    /// Whether any voxel of slices `s, s+1` of PRPs `j, j+1` is in the volume along v.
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
        let [u0, v0] = view.base_origin();
        let nw = view.n[2];
        let geo = Geo {
            vol,
            view,
            tp: &tp,
            u0,
            v0,
            wb,
            nw,
        };
        let npad = nw.next_power_of_two();
        // PRPs in chunks; each chunk slides a pair of buffers down its rows.
        let chunk = 8usize;
        let results: Vec<(Vec<[u64; 4]>, Ops)> = (0..hb.div_ceil(chunk))
            .into_par_iter()
            .map(|c| {
                let mut ops = Ops::default();
                let rows = (c * chunk)..((c + 1) * chunk).min(hb);
                let cols = wb + 1;
                let mut cur = vec![0u16; (nw + 1) * cols];
                let mut up = vec![0u16; (nw + 1) * cols];
                geo.fetch(rows.start, &mut cur, &mut ops);
                let mut out = Vec::with_capacity(rows.len() * wb);
                let mut samples = vec![0u32; npad * wb];
                for j in rows {
                    geo.fetch(j + 1, &mut up, &mut ops);
                    self.interpolate_plane(&geo, j, &cur, &up, &mut samples, &mut ops);
                    self.project_plane(&geo, j, &samples, npad, &mut out, &mut ops);
                    std::mem::swap(&mut cur, &mut up);
                }
                (out, ops)
            })
            .collect();
        let mut raw = Vec::with_capacity(wb * hb);
        let mut ops = Ops::default();
        ops.count("template", tp.steps.len() as u64);
        for (r, o) in results {
            raw.extend(r);
            ops.add(&o);
        }
        let pixels = raw.iter().map(|p| self.to_rgb(p, vol, nw)).collect();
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

    /// TRILIN over one PRP pair: `samples[s * wb + r]`.
    fn interpolate_plane(
        &self,
        geo: &Geo,
        j: usize,
        cur: &[u16],
        up: &[u16],
        samples: &mut [u32],
        ops: &mut Ops,
    ) {
        let (wb, nw) = (geo.wb, geo.nw);
        let cols = wb + 1;
        let mut evaluated = 0u64;
        for s in 0..nw {
            let row = &mut samples[s * wb..(s + 1) * wb];
            let (lo, hi) = if !self.skip {
                (0, wb)
            } else if geo.rows_live(j, s) {
                geo.live_range(s)
            } else {
                (0, 0)
            };
            row[..lo].fill(0);
            row[hi..].fill(0);
            if lo < hi {
                let st = geo.tp.steps[s];
                let f0 = &cur[s * cols + lo..(s + 1) * cols];
                let f1 = &up[s * cols + lo..(s + 1) * cols];
                let b0 = &cur[(s + 1) * cols + lo..(s + 2) * cols];
                let b1 = &up[(s + 1) * cols + lo..(s + 2) * cols];
                self.trilin.eval_row(
                    f0,
                    f1,
                    b0,
                    b1,
                    geo.tp.offset,
                    st.wx,
                    st.wy,
                    &mut row[lo..hi],
                );
                evaluated += (hi - lo) as u64;
            }
        }
        ops.count("trilin", evaluated);
        ops.samples_skipped += (nw * wb) as u64 - evaluated;
    }

    /// The projection tree of every ray of one PRP; appends `wb` roots.
    fn project_plane(
        &self,
        geo: &Geo,
        j: usize,
        samples: &[u32],
        npad: usize,
        out: &mut Vec<[u64; 4]>,
        ops: &mut Ops,
    ) {
        let (wb, nw) = (geo.wb, geo.nw);
        let mut tree = TreeOps::default();
        match &self.projection {
            RtlProjection::Composite { classify, quant } => {
                let a = classify.params().alpha_bits;
                let mut leaves = vec![[0u32; 4]; npad];
                let skip_zero = self.skip && classify.zero_is_transparent();
                let mut lookups = 0u64;
                for r in 0..wb {
                    for s in 0..nw {
                        let x = samples[s * wb + r];
                        leaves[s] = if skip_zero && x == 0 {
                            [0; 4]
                        } else {
                            lookups += 1;
                            classify.eval(x)
                        };
                    }
                    leaves[nw..].fill([0; 4]);
                    let root: Rgba =
                        rpc::composite_tree(&mut leaves, a, *quant, self.skip, &mut tree);
                    out.push(root.map(|v| v as u64));
                }
                ops.count("classify", lookups);
            }
            RtlProjection::Mip
            | RtlProjection::MinIp
            | RtlProjection::Xray
            | RtlProjection::FirstOpaque { .. } => {
                let mut leaves = vec![0u64; npad];
                for r in 0..wb {
                    let root = match &self.projection {
                        RtlProjection::Mip => {
                            (0..npad).for_each(|s| {
                                leaves[s] = if s < nw {
                                    samples[s * wb + r] as u64
                                } else {
                                    0
                                }
                            });
                            rpc::reduce_tree(&mut leaves, |a, b| a.max(b), &mut tree)
                        }
                        RtlProjection::MinIp => {
                            (0..npad).for_each(|s| {
                                leaves[s] = if s < nw && geo.inside(j, s, r) {
                                    samples[s * wb + r] as u64
                                } else {
                                    u64::MAX
                                }
                            });
                            let m = rpc::reduce_tree(&mut leaves, |a, b| a.min(b), &mut tree);
                            if m == u64::MAX {
                                0
                            } else {
                                m
                            }
                        }
                        RtlProjection::Xray => {
                            (0..npad).for_each(|s| {
                                leaves[s] = if s < nw {
                                    samples[s * wb + r] as u64
                                } else {
                                    0
                                }
                            });
                            rpc::reduce_tree(&mut leaves, |a, b| a + b, &mut tree)
                        }
                        RtlProjection::FirstOpaque { threshold } => {
                            let t = *threshold as u64;
                            (0..npad).for_each(|s| {
                                leaves[s] = if s < nw {
                                    samples[s * wb + r] as u64
                                } else {
                                    0
                                }
                            });
                            let v = rpc::reduce_tree(
                                &mut leaves,
                                |a, b| if a >= t { a } else { b },
                                &mut tree,
                            );
                            if v >= t {
                                v
                            } else {
                                0
                            }
                        }
                        RtlProjection::Composite { .. } => unreachable!(),
                    };
                    out.push([root, 0, 0, 0]);
                }
            }
        }
        ops.count("rpc", tree.nodes);
        ops.nodes_skipped += tree.skipped;
    }

    /// A ray's root as an RGB pixel in `[0, 1]`.
    fn to_rgb(&self, p: &[u64; 4], vol: &Volume, nw: usize) -> [f64; 3] {
        let g = self.trilin.params().guard_bits;
        let full = vol.max_value() as f64 * (g as f64).exp2();
        match &self.projection {
            RtlProjection::Composite { classify, .. } => {
                let one = (classify.params().alpha_bits as f64).exp2();
                [p[1] as f64 / one, p[2] as f64 / one, p[3] as f64 / one]
            }
            RtlProjection::Xray => [(p[0] as f64 / (nw as f64 * full)).min(1.0); 3],
            _ => [(p[0] as f64 / full).min(1.0); 3],
        }
    }
}
