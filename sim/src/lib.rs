//! cube3-sim: renders a scene with any of the four models and reports what
//! each unit did.
//!
//! | model | what |
//! |---|---|
//! | `rtl` | the bit-exact pipeline of `cube3_rtl::frame`, assembled from the scene |
//! | `sheared-f64` | the same algorithm in f64 (`cube3_golden::render`, Sheared3D) |
//! | `true3d` | discrete rays, exact 8-neighbour trilinear |
//! | `volren` | image-order ray casting, uniform steps |
//!
//! The discrete-ray models produce base-plane images that the host warp
//! (`cube3_core::image::warp`) maps onto the image grid; VolRen renders the
//! image grid directly. [`hwtime`] models the hardware's cycles per frame.
#![deny(missing_docs)]

pub mod bench;
pub mod experiment;
pub mod hardcases;
pub mod hwtime;
pub mod plot;
pub mod precision;
pub mod sweep;

use cube3_core::gradient::{light_dirs, Method};
use cube3_core::image::{warp, warp_perspective, Rgb};
use cube3_core::perspective::Perspective;
use cube3_core::scene::gradient_modulation;
use cube3_core::scene::{Projection, Scene};
use cube3_core::view::View;
use cube3_core::volume::Volume;
pub use cube3_golden::render::GoldenOptions;
use cube3_golden::render::{self as golden, DiscreteModel, GoldenGradient, Shading};
use cube3_rtl::abc::{self, Abc};
use cube3_rtl::classify::{self, Classify};
pub use cube3_rtl::frame::{FrameOptions, Prepared};
use cube3_rtl::frame::{GradientStage, Ops, Pipeline, RtlProjection};
use cube3_rtl::fx::{ParamError, Quant};
use cube3_rtl::shade::{self, Phong, Shade};
use cube3_rtl::template::{self, TemplateUnit};
use cube3_rtl::trilin::{self, Trilin};
use serde::Serialize;
use std::collections::BTreeMap;
use std::time::Instant;

/// Errors of the frame driver.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A unit parameter is out of range.
    #[error("widths: {0}")]
    Param(#[from] ParamError),
    /// A scene / volume / view problem.
    #[error(transparent)]
    Core(#[from] cube3_core::CoreError),
    /// Anything else, said plainly.
    #[error("{0}")]
    Other(String),
}

/// The four models.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Model {
    /// Bit-exact fixed point.
    Rtl,
    /// Sheared3D in f64.
    ShearedF64,
    /// True3D (f64).
    True3D,
    /// VolRen (f64).
    VolRen,
}

impl Model {
    /// All models, rtl first.
    pub const ALL: [Model; 4] = [Model::Rtl, Model::ShearedF64, Model::True3D, Model::VolRen];

    /// Name on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Model::Rtl => "rtl",
            Model::ShearedF64 => "sheared-f64",
            Model::True3D => "true3d",
            Model::VolRen => "volren",
        }
    }

    /// Parse a model name.
    pub fn parse(s: &str) -> Result<Model, SimError> {
        Model::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                SimError::Other(format!(
                    "unknown model {s:?}: allowed rtl, sheared-f64, true3d, volren"
                ))
            })
    }
}

/// The rtl pipeline a scene calls for.
pub fn pipeline(scene: &Scene, vol: &Volume, options: FrameOptions) -> Result<Pipeline, SimError> {
    let w = &scene.widths;
    let voxel_bits = w.voxel_bits.unwrap_or(vol.bits);
    if voxel_bits < vol.bits || voxel_bits > 16 {
        return Err(SimError::Other(format!(
            "widths.voxel_bits = {voxel_bits} is out of range for {}-bit data: allowed {}..=16",
            vol.bits, vol.bits
        )));
    }
    let quant = match &w.quant {
        Some(q) => Quant::parse("widths.quant", q)?,
        None => trilin::DEFAULT_QUANT,
    };
    let tp = trilin::Params {
        voxel_bits,
        weight_bits: w.weight_bits.unwrap_or(trilin::DEFAULT_WEIGHT_BITS),
        guard_bits: w.guard_bits.unwrap_or(trilin::DEFAULT_GUARD_BITS),
        z_quant: quant,
        x_quant: quant,
        y_quant: quant,
    };
    let trilin = Trilin::new(tp)?;
    let template = TemplateUnit::new(template::Params {
        shear_bits: w.shear_bits.unwrap_or(template::DEFAULT_SHEAR_BITS),
        weight_bits: tp.weight_bits,
    })?;
    let g = tp.guard_bits;
    let sample_bits = tp.voxel_bits + g;
    let alpha_bits = w.alpha_bits.unwrap_or(classify::DEFAULT_ALPHA_BITS);
    // The gradient units, when something reads a gradient.
    let mut gradient = if scene.needs_gradient() {
        let abc = Abc::new(abc::Params {
            sample_bits,
            sample_frac: g,
            weight_bits: w.abc_weight_bits.unwrap_or(8),
            quant,
        })?;
        let n26 = scene.gradient_method == Method::N26;
        let in_bits = sample_bits + if n26 { 5 } else { 1 };
        let mut sp = shade::Params::new(in_bits, abc.out_frac(n26), alpha_bits);
        if let Some(r) = w.rsqrt_bits {
            sp.rsqrt_bits = r;
        }
        if let Some(c) = w.coef_frac {
            sp.coef_frac = c;
        }
        let mag_edges = match scene.gradient_opacity {
            None => None,
            Some([lo, hi]) => {
                let m = w.mag_bits.unwrap_or(DEFAULT_MAG_BITS);
                if !(2..=8).contains(&m) {
                    return Err(SimError::Other(format!(
                        "widths.mag_bits = {m} is out of range: allowed 2..=8"
                    )));
                }
                Some(mag_edges(lo, hi, m))
            }
        };
        Some(GradientStage {
            abc,
            method: scene.gradient_method,
            shade: Shade::new(sp)?,
            lighting: scene.lighting.as_ref().map(|l| {
                (
                    Phong {
                        ambient: l.ambient,
                        diffuse: l.diffuse,
                        specular: l.specular,
                        shininess: l.shininess,
                    },
                    l.light,
                )
            }),
            mag_edges,
        })
    } else {
        None
    };
    let projection = match scene.projection {
        Projection::Composite => {
            let params = classify::Params {
                sample_bits,
                sample_frac: g,
                lut_bits: w
                    .lut_bits
                    .unwrap_or(classify::DEFAULT_LUT_BITS.min(sample_bits)),
                alpha_bits,
            };
            // In voxel words (the scene writes it in the file's values).
            let t = vol.map.transfer_to_words(&scene.transfer);
            let t2 = t.clone();
            let classify = match (&gradient, scene.gradient_opacity) {
                (
                    Some(GradientStage {
                        mag_edges: Some(e), ..
                    }),
                    Some(ramp),
                ) => {
                    let m = (e.len() + 1).trailing_zeros();
                    let mids = bin_values(e, ramp);
                    Classify::new_modulated(
                        params,
                        m,
                        move |d| t.alpha(d),
                        move |d| t2.rgb(d),
                        move |b| mids[b],
                    )?
                }
                _ => Classify::new(params, move |d| t.alpha(d), move |d| t2.rgb(d))?,
            };
            let tree_bits = w.tree_bits.unwrap_or(alpha_bits);
            if !(alpha_bits..=cube3_rtl::rpc::MAX_NODE_BITS).contains(&tree_bits) {
                return Err(SimError::Other(format!(
                    "widths.tree_bits = {tree_bits} is out of range: allowed {alpha_bits}..={} (from widths.alpha_bits, the leaves' width, to the widest node the model evaluates)",
                    cube3_rtl::rpc::MAX_NODE_BITS
                )));
            }
            RtlProjection::Composite {
                classify,
                quant,
                gradient: gradient.take().map(Box::new),
                tree_bits,
            }
        }
        Projection::Mip => RtlProjection::Mip,
        Projection::MinIp => RtlProjection::MinIp,
        Projection::Xray => RtlProjection::Xray,
        Projection::FirstOpaque { threshold } => RtlProjection::FirstOpaque {
            threshold: (threshold * (g as f64).exp2()).ceil().min(u32::MAX as f64) as u32,
        },
    };
    if gradient.is_some() {
        // The scene's validation already refuses this; the pipeline cannot
        // hold it.
        return Err(SimError::Other(format!(
            "a gradient is read (lighting or gradient opacity) but render.projection = {:?} does not composite",
            scene.projection.name()
        )));
    }
    Ok(Pipeline {
        template,
        trilin,
        projection,
        options,
    })
}

/// Default gradient-magnitude index bits of the 2D opacity table.
pub const DEFAULT_MAG_BITS: u32 = 4;

/// The `2^M − 1` bin edges of a gradient-opacity ramp `[lo, hi]`: bin 0 is
/// `|g| < lo`, bins `1..2^M − 1` split `[lo, hi)` evenly, the last bin is
/// `|g| ≥ hi`.
pub fn mag_edges(lo: f64, hi: f64, m: u32) -> Vec<f64> {
    let inner = (1usize << m) - 2;
    (0..=inner)
        .map(|b| lo + (hi - lo) * b as f64 / inner as f64)
        .collect()
}

/// The modulation each bin's table entries use: the ramp at the bin's
/// midpoint (0 below `lo`, 1 from `hi`).
pub fn bin_values(edges: &[f64], ramp: [f64; 2]) -> Vec<f64> {
    let n = edges.len() + 1;
    (0..n)
        .map(|b| {
            if b == 0 {
                0.0
            } else if b == n - 1 {
                1.0
            } else {
                gradient_modulation(ramp, 0.5 * (edges[b - 1] + edges[b]))
            }
        })
        .collect()
}

/// The golden models' gradient use for `scene` seen in `view` (the same
/// choices the rtl pipeline makes).
pub fn golden_gradient(scene: &Scene, view: &View) -> Option<GoldenGradient> {
    if !scene.needs_gradient() {
        return None;
    }
    Some(GoldenGradient {
        method: scene.gradient_method,
        lighting: scene.lighting.as_ref().map(|l| {
            let (ld, hd) = light_dirs(view, l.light);
            (ld, hd, [l.ambient, l.diffuse, l.specular], l.shininess)
        }),
        opacity: scene.gradient_opacity,
    })
}

/// One unit's entry in the report.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct UnitOps {
    /// Operations the unit performed.
    pub ops: u64,
}

/// The render report (`--report`).
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// Model name.
    pub model: String,
    /// Output image `[width, height]`.
    pub image: [usize; 2],
    /// Ray samples of the frame (rtl: evaluated by TRILIN plus skipped
    /// exactly; golden models: interpolations computed).
    pub samples: u64,
    /// Wall-clock seconds of the frame (volume arrival excluded).
    pub seconds: f64,
    /// Units that ran, with their operation counts.
    pub units: BTreeMap<String, UnitOps>,
    /// The view: major axis, shears, offset.
    pub view: serde_json::Value,
    /// rtl: where the frame's time went, milliseconds by stage —
    /// `transpose` (the x/y copy when the major axis is x, with the beam
    /// maxima), `beams` (the beam maxima otherwise, when compositing skips
    /// beams), `rows` (all the PRP work, and the roots to pixels),
    /// `finish` (counts merged), `warp`: wall-clock;
    /// `fetch`, `maxima` (block bits or maxima of the PRP buffers), `trilin`
    /// (selection and TRILIN), `project` (classification, ABC, SHADE and
    /// the compositing tree): summed over worker threads, within `rows`.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub stages_ms: BTreeMap<String, f64>,
    /// rtl: transfer-function values the scene's widths lose
    /// ([`precision::precision_warnings`]).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<precision::PrecisionWarning>,
}

/// How a render runs (none of it changes an image): the rtl frame's
/// options and the golden models'.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RenderOptions {
    /// The rtl frame: skipping, beam skipping, instruction set.
    pub frame: FrameOptions,
    /// The golden models: exact shortcuts.
    pub golden: GoldenOptions,
}

impl RenderOptions {
    /// The defaults with the rtl frame's exact skipping on or off.
    pub fn with_skip(skip: bool) -> RenderOptions {
        RenderOptions {
            frame: FrameOptions::with_skip(skip),
            golden: GoldenOptions::default(),
        }
    }
}

/// A rendered frame.
#[derive(Debug, Clone)]
pub struct Rendered {
    /// The image on the view grid.
    pub image: Rgb,
    /// What ran and what it cost.
    pub report: Report,
    /// Raw rtl roots (rtl model only), for bit-exact comparisons.
    pub raw: Option<Vec<[u64; 4]>>,
}

/// Render `scene` (with its volume already loaded) with `model`.
pub fn render(
    scene: &Scene,
    vol: &Volume,
    model: Model,
    opts: &RenderOptions,
) -> Result<Rendered, SimError> {
    render_with(scene, vol, model, opts, None)
}

/// [`render`] with the rtl frame reading `prep` (made from `vol`: see
/// [`Prepared`]) instead of making its transposed copy and beam maxima: the
/// same result, for the frames of a static volume, parallel or
/// perspective. The other models ignore it.
pub fn render_with(
    scene: &Scene,
    vol: &Volume,
    model: Model,
    opts: &RenderOptions,
    prep: Option<&Prepared>,
) -> Result<Rendered, SimError> {
    if let Some(l) = scene.eye_distance {
        return render_perspective(scene, vol, model, opts, l, prep);
    }
    let view = scene.view_of(vol)?;
    let t0 = Instant::now();
    // The transfer function is in the file's values; the models classify
    // voxel words.
    let transfer = vol.map.transfer_to_words(&scene.transfer);
    let sh = Shading {
        transfer: &transfer,
        projection: scene.projection,
        max: vol.max_value() as f64,
        gradient: golden_gradient(scene, &view),
    };
    let base_size = view.base_size();
    let mut units = BTreeMap::new();
    let mut stages_ms = BTreeMap::new();
    let mut warnings = Vec::new();
    let (image, samples, raw) = match model {
        Model::Rtl => {
            let p = pipeline(scene, vol, opts.frame)?;
            warnings =
                precision::precision_warnings(scene, &p, vol.dims.into_iter().max().unwrap_or(1));
            let f = match prep {
                Some(pr) => p.render_prepared(vol, pr, &view),
                None => p.render(vol, &view),
            };
            let tw = Instant::now();
            let img = warp(&view, &f.base.pixels, f.base.size, scene.size, scene.zoom);
            stages_ms.insert("warp".to_string(), tw.elapsed().as_secs_f64() * 1e3);
            for (k, ns) in &f.ops.stage_ns {
                stages_ms.insert(k.to_string(), *ns as f64 / 1e6);
            }
            let Ops { units: u, .. } = &f.ops;
            for (k, v) in u {
                units.insert(k.to_string(), UnitOps { ops: *v });
            }
            // Every ray sample of the frame: those TRILIN evaluated and those
            // it skipped exactly (outside the volume or provably transparent).
            let samples = *u.get("trilin").unwrap_or(&0) + f.ops.samples_skipped;
            (img, samples, Some(f.base.raw))
        }
        Model::ShearedF64 | Model::True3D => {
            let m = if model == Model::True3D {
                DiscreteModel::True3D
            } else {
                DiscreteModel::Sheared3D
            };
            let (base, n) = golden::discrete(vol, &view, &sh, m, opts.golden);
            (
                warp(&view, &base, base_size, scene.size, scene.zoom),
                n,
                None,
            )
        }
        Model::VolRen => {
            let (img, n) = golden::volren(vol, &view, &sh, scene.size, scene.zoom, opts.golden);
            (img, n, None)
        }
    };
    let seconds = t0.elapsed().as_secs_f64();
    let axes = ["x", "y", "z"];
    let report = Report {
        model: model.name().to_string(),
        image: scene.size,
        samples,
        seconds,
        units,
        view: serde_json::json!({
            "rotate_deg": scene.rotate,
            "major_axis": axes[view.axes[2]],
            "dx": view.dx,
            "dy": view.dy,
            "offset": view.offset,
            "base_plane": base_size,
        }),
        stages_ms,
        warnings,
    };
    Ok(Rendered { image, report, raw })
}

/// The rays of region `reg` for the discrete golden models: samples at
/// the region's exact positions, discrete rays stepped by the rtl
/// template's slopes `a_q / 2^S` and offset `o_q / 2^W` (both exact in
/// f64), so both models read the same voxels.
pub fn template_rays(pl: &Pipeline, reg: &cube3_core::perspective::Region) -> golden::Rays {
    let pt = pl.persp_template_for(reg);
    let tp = pl.template.params();
    let (s, w) = (
        (tp.shear_bits as f64).exp2(),
        (tp.weight_bits as f64).exp2(),
    );
    golden::Rays {
        step_su: pt.x.slopes.iter().map(|&a| a as f64 / s).collect(),
        step_sv: pt.y.slopes.iter().map(|&a| a as f64 / s).collect(),
        step_o: pt.offset as f64 / w,
        ..golden::Rays::exact(reg)
    }
}

/// The base image of each region of `p` from `k × k` passes: pass
/// `(a, b)`'s ray `(i, j)` (`base(pass, region)`, row-major) lands at
/// `(k·i + a, k·j + b)` of a `k·w_b × k·h_b` image.
fn interleave(
    p: &Perspective,
    k: usize,
    base: impl Fn(usize, usize) -> Vec<[f64; 3]>,
) -> Vec<Vec<[f64; 3]>> {
    p.regions
        .iter()
        .enumerate()
        .map(|(ri, r)| {
            let [wb, hb] = r.size;
            if k == 1 {
                return base(0, ri);
            }
            let mut out = vec![[0.0; 3]; k * wb * k * hb];
            for pass in 0..k * k {
                let (a, b) = (pass % k, pass / k);
                let img = base(pass, ri);
                for j in 0..hb {
                    for i in 0..wb {
                        out[(k * j + b) * k * wb + k * i + a] = img[j * wb + i];
                    }
                }
            }
            out
        })
        .collect()
}

/// [`render`] for a perspective scene (eye distance `l`): every region's
/// base image by the model (rtl: [`Pipeline::render_perspective`]; True3D
/// and Sheared3D-f64 on the same discrete rays), warped by
/// [`warp_perspective`]; VolRen casts from the eye directly. The raw rtl
/// roots are the regions' in order.
fn render_perspective(
    scene: &Scene,
    vol: &Volume,
    model: Model,
    opts: &RenderOptions,
    l: f64,
    prep: Option<&Prepared>,
) -> Result<Rendered, SimError> {
    let p = scene.perspective_of(vol, l)?;
    let t0 = Instant::now();
    let transfer = vol.map.transfer_to_words(&scene.transfer);
    let sh = Shading {
        transfer: &transfer,
        projection: scene.projection,
        max: vol.max_value() as f64,
        gradient: golden_gradient(scene, &p.view),
    };
    let mut units = BTreeMap::new();
    let mut stages_ms = BTreeMap::new();
    let mut warnings = Vec::new();
    // The sub-pixel passes, `(p, q)` row-major, each the view with its rays
    // started `(p/k, q/k)` on.
    let k = scene.passes.max(1);
    let passes: Vec<Perspective> = (0..k * k)
        .map(|i| p.shifted([(i % k) as f64 / k as f64, (i / k) as f64 / k as f64]))
        .collect();
    let (image, samples, raw) = match model {
        Model::Rtl => {
            let pl = pipeline(scene, vol, opts.frame)?;
            warnings =
                precision::precision_warnings(scene, &pl, vol.dims.into_iter().max().unwrap_or(1));
            let frames: Vec<Vec<_>> = passes
                .iter()
                .map(|pp| match prep {
                    Some(pr) => pl.render_perspective_prepared(vol, pr, pp),
                    None => pl.render_perspective(vol, pp),
                })
                .collect();
            let tw = Instant::now();
            let bases = interleave(&p, k, |pass, ri| frames[pass][ri].base.pixels.clone());
            let refs: Vec<&[[f64; 3]]> = bases.iter().map(|b| &b[..]).collect();
            let img = warp_perspective(&p, &refs, k, scene.size, scene.zoom);
            stages_ms.insert("warp".to_string(), tw.elapsed().as_secs_f64() * 1e3);
            let mut samples = 0;
            let mut raw = Vec::new();
            for f in frames.iter().flatten() {
                for (k, ns) in &f.ops.stage_ns {
                    *stages_ms.entry(k.to_string()).or_insert(0.0) += *ns as f64 / 1e6;
                }
                for (k, v) in &f.ops.units {
                    units.entry(k.to_string()).or_insert(UnitOps { ops: 0 }).ops += *v;
                }
                samples += f.ops.units.get("trilin").unwrap_or(&0) + f.ops.samples_skipped;
                raw.extend_from_slice(&f.base.raw);
            }
            (img, samples, Some(raw))
        }
        Model::ShearedF64 | Model::True3D => {
            let m = if model == Model::True3D {
                DiscreteModel::True3D
            } else {
                DiscreteModel::Sheared3D
            };
            let pl = pipeline(scene, vol, opts.frame)?;
            let mut n = 0;
            let mut images = Vec::new();
            for pp in &passes {
                let mut per = Vec::new();
                for r in &pp.regions {
                    let rays = template_rays(&pl, r);
                    let (b, c) = golden::discrete_persp(vol, r, &rays, &sh, m);
                    n += c;
                    per.push(b);
                }
                images.push(per);
            }
            let bases = interleave(&p, k, |pass, ri| images[pass][ri].clone());
            let refs: Vec<&[[f64; 3]]> = bases.iter().map(|b| &b[..]).collect();
            (
                warp_perspective(&p, &refs, k, scene.size, scene.zoom),
                n,
                None,
            )
        }
        Model::VolRen => {
            let (img, n) = golden::volren_persp(vol, &p, &sh, scene.size, scene.zoom);
            (img, n, None)
        }
    };
    let seconds = t0.elapsed().as_secs_f64();
    let axes = ["x", "y", "z"];
    let regions: Vec<serde_json::Value> = p
        .regions
        .iter()
        .map(|r| {
            serde_json::json!({
                "major_axis": axes[r.view.axes[2]],
                "depth": r.depth(),
                "base_plane": r.size,
                "offset": r.view.offset,
            })
        })
        .collect();
    let report = Report {
        model: model.name().to_string(),
        image: scene.size,
        samples,
        seconds,
        units,
        view: serde_json::json!({
            "rotate_deg": scene.rotate,
            "eye_distance": l,
            "passes": k,
            "spacing_ratio": p.spacing_ratio(),
            "regions": regions,
        }),
        stages_ms,
        warnings,
    };
    let _ = opts.golden;
    Ok(Rendered { image, report, raw })
}

/// The transfer-function values `scene`'s rtl widths lose (building its
/// pipeline for `vol`), for the commands that print them before they run.
pub fn precision_warnings(
    scene: &Scene,
    vol: &Volume,
) -> Result<Vec<precision::PrecisionWarning>, SimError> {
    Ok(precision::precision_warnings(
        scene,
        &pipeline(scene, vol, FrameOptions::default())?,
        vol.dims.into_iter().max().unwrap_or(1),
    ))
}
