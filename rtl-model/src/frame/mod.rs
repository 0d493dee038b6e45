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
use crate::isa::{Avx2, Isa};
use crate::persp_template::{PerspTemplate, PerspTemplateUnit};
use crate::rpc::{self, TreeOps};
use crate::shade::{Lanes16, Phong, Shade, ShadeView};
use crate::template::{Template, TemplateUnit};
use crate::trilin::{Trilin, TrilinIn};
use cube3_core::gradient::{self, Method, Stencil};
use cube3_core::perspective::{Perspective, Region};
use cube3_core::view::View;
use cube3_core::volume::Volume;
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::time::Instant;

mod geo;
pub mod kernels;
mod lazy;
mod maxima;
mod ops;
mod plain;
mod prepared;
mod probe;
mod run;
mod scratch;
mod select;
mod shaded;
#[cfg(test)]
mod tests;
mod transpose;
mod tree;

use geo::*;
use maxima::*;
pub use ops::Ops;
use plain::*;
pub use prepared::Prepared;
pub use probe::Cast;
use scratch::*;
use select::*;
use shaded::{RowCounts, RowCtx};
use transpose::*;
use tree::*;

/// The projection as the RPC computes it.
#[derive(Debug, Clone, PartialEq)]
pub enum RtlProjection {
    /// Eq. 1 compositing with this classification and node rounding.
    Composite {
        /// The classification LUT.
        classify: Classify,
        /// Rounding of the Eq. 1 nodes.
        quant: Quant,
        /// ABC (and SHADE) when something reads a gradient (lighting or
        /// gradient-modulated opacity); only compositing has one, so a
        /// gradient stage for another projection cannot be built.
        gradient: Option<Box<GradientStage>>,
        /// Fraction bits of the tree's nodes (1.0 = `2^tree_bits`), from
        /// CLASSIFY's `alpha_bits` to [`rpc::MAX_NODE_BITS`]: leaves enter
        /// shifted up by `tree_bits − alpha_bits` (exact), so a wider tree
        /// rounds each node at a finer LSB while CLASSIFY's and SHADE's
        /// tables keep their width. Roots carry `tree_bits`.
        tree_bits: u32,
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
    /// How the frame runs: skipping, beam skipping, instruction set (none
    /// of it changes a bit of the result).
    pub options: FrameOptions,
}

impl Pipeline {
    /// The compositing tree's fraction bits (`tree_bits`; 0 for the other
    /// projections, whose nodes carry sample values).
    pub fn tree_bits(&self) -> u32 {
        match &self.projection {
            RtlProjection::Composite { tree_bits, .. } => *tree_bits,
            _ => 0,
        }
    }

    /// The gradient stage, when the projection composites and something
    /// reads a gradient.
    pub fn gradient(&self) -> Option<&GradientStage> {
        match &self.projection {
            RtlProjection::Composite { gradient, .. } => gradient.as_deref(),
            _ => None,
        }
    }
}

/// How a frame runs. None of these changes the image, the raw roots or
/// any unit count but `prp_fetch` (tested): they are here so that a test
/// can compare each fast path with its reference in the same process,
/// while other tests run, and a benchmark can time one against the other.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameOptions {
    /// Exact skipping (see the module docs); `false` evaluates every
    /// sample and node.
    pub skip: bool,
    /// With `skip`, compositing frames also skip the fetch and block
    /// maxima of beams whose voxels are all below the first visible density
    /// and that no picked block reads (only `prp_fetch` changes).
    pub beam_skip: bool,
    /// With `skip`, a shaded composite frame interpolates each block of a
    /// plane only up to the slices its rows reach before their rays are
    /// opaque (the lazy gradient window, `frame/lazy.rs`; only the `trilin`
    /// count changes).
    pub lazy_window: bool,
    /// The instruction-set level of the row loops and kernels.
    pub isa: Isa,
}

impl Default for FrameOptions {
    /// Every shortcut on, at [`Isa::detect`]'s level.
    fn default() -> FrameOptions {
        FrameOptions {
            skip: true,
            beam_skip: true,
            lazy_window: true,
            isa: Isa::detect(),
        }
    }
}

impl FrameOptions {
    /// The defaults with skipping on or off.
    pub fn with_skip(skip: bool) -> FrameOptions {
        FrameOptions {
            skip,
            ..FrameOptions::default()
        }
    }

    /// The reference: no skipping of any kind, the plain-Rust kernels.
    pub fn reference() -> FrameOptions {
        FrameOptions {
            skip: false,
            beam_skip: false,
            lazy_window: false,
            isa: Isa::Scalar,
        }
    }
}

/// The gradient units of a compositing pipeline: ABC, then SHADE's
/// transform and magnitude, then (when lit) SHADE's Phong datapath. Opacity
/// comes from a 2D CLASSIFY table when `mag_edges` is set.
#[derive(Debug, Clone, PartialEq)]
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
        // Anisotropic voxels: S⁻¹ folds into the transform (per world unit).
        let t = st.transform_rows(view);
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
                    let [i, j, k] = gradient::n26_offset(n);
                    at((j + 1) as usize, s + k, r + i)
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
    /// The template used (of a perspective region: only its offset).
    pub template: Template,
    /// A perspective region's template.
    pub persp: Option<PerspTemplate>,
}
