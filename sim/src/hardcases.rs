//! The hard-case suite (`cube3 hardcases`, docs/hardcases.md): scenes and
//! rays where fixed point is most likely to lose, each measured against its
//! f64 golden model and a stated bound.
//!
//! | case | models | bound |
//! |---|---|---|
//! | translucent slab (64×64×n, one opacity) at the default widths | a loss beyond the bound / a precision warning | no silent loss |
//! | the same slab at the width the precision warning asks for | rtl / exact `1 − (1 − x)^n` | one grey level for the leaf (the warning's rule) + the tree's per-ray bound |
//! | long translucent rays (1024 equal samples of 1–3 LSB) | RPC tree / f64 Eq. 1 | the tree's per-ray bound (`cube3_rtl::rpc::bound`) |
//! | the same rays and a 512-slice slab through a tree wider than its leaves (`tree_bits` 12–20 over `alpha_bits` 12) | RPC tree, rtl frame / f64 Eq. 1 on the same leaves | the tree's per-ray bound at `tree_bits` |
//! | exactly 45° | Sheared3D-f64 / True3D | 10⁻⁹ (the paper's zero error) |
//! | unlit views 45° ∓ 1e-4° (the base plane switches) | rtl and Sheared3D-f64 / themselves | the change over 40°..40.0002° + 2 grey levels |
//! | saturating opacity | rtl roots / the first sample | exact |
//! | largest voxel values, 8 and 16 bits | rtl MIP / the maximum | exact |
//! | a full-range 16-bit step | rtl MIP / the maximum; rtl composite in `[0, 1]` | exact |
//! | one-voxel-thin volumes, every model and projection | finite, in `[0, 1]` | — |
//! | shears within 1e-9 of 0 and 1 (kept, not snapped) | View / `tan θ`; rtl MIP / Sheared3D-f64 MIP | 1e-15; the per-sample bound ([`mip`]) |
//! | a Nyquist checkerboard 32³ at axis, oblique and ±0.01° from 45° views | rtl MIP / Sheared3D-f64 MIP | the per-sample bound |
//! | Marschner–Lobb 256³ | rtl MIP / Sheared3D-f64 MIP | the per-sample bound |
//! | (slow) the phantom at 512³, 16 bits | rtl MIP / Sheared3D-f64 MIP | the per-sample bound |
//! | SHADE at zero, one-LSB and full-scale gradients (the rsqrt table's ends), every stencil | SHADE / f64 twin | SHADE's per-input bound |
//! | voxels 1 × 1 × 2 against the same volume resampled to cubes, every model, MIP and lit ([`anisotropic`]) | each model / itself on the resampled volume | a stated tolerance on the paper's measure |
//! | a sphere on a 1 × 1 × 2.5 grid | rtl MIP silhouette / the sphere's diameter | 1 pixel |
//!
//! Each case returns rows of [`CaseRow`]; a row holds when its measured
//! value is within its bound.

use crate::{pipeline, precision, render, FrameOptions, Model, RenderOptions, SimError};
use cube3_core::scene::{Projection, Scene, Transfer, VolumeSource};
use cube3_core::view::View;
use cube3_core::volume::{builtin, Volume};
use cube3_golden::render::{discrete, DiscreteModel, GoldenOptions, Shading};
use cube3_rtl::fx::Quant;
use cube3_rtl::rpc::bound as rb;
use serde::Serialize;

/// One measured row of the suite.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseRow {
    /// The case and its instance.
    pub case: String,
    /// What is compared with what.
    pub pair: String,
    /// The measured error (or count), in `unit`.
    pub measured: f64,
    /// The stated bound, in `unit`.
    pub bound: f64,
    /// The unit of both.
    pub unit: String,
}

impl CaseRow {
    /// Whether the measured value is within the bound.
    pub fn holds(&self) -> bool {
        self.measured <= self.bound
    }
}

/// A case of the suite: its name and the function that measures it.
pub type Case = (&'static str, fn() -> Result<Vec<CaseRow>, SimError>);

pub mod anisotropic;
pub mod mip;
mod shade;

/// Every case, fast ones (a few seconds in release together).
pub const CASES: [Case; 15] = [
    ("slab", slab),
    ("long-rays", long_rays),
    ("wide-tree", wide_tree),
    ("shear-ends", mip::shear_ends),
    ("checkerboard", mip::checkerboard),
    ("marschner-lobb-256", mip::marschner_lobb_256),
    ("shade-ends", shade::shade_ends),
    ("45-degrees", forty_five),
    ("45-continuity", forty_five_continuity),
    ("saturating", saturating),
    ("extreme-values", extreme_values),
    ("step-16bit", step_16bit),
    ("thin", thin),
    ("anisotropic-resampled", anisotropic::resampled),
    ("anisotropic-round", anisotropic::round),
];

/// Slow cases (a minute or more): `cube3 hardcases --slow`, not `make test`.
pub const SLOW_CASES: [Case; 1] = [("big-16bit", mip::big_16bit)];

fn row(case: String, pair: &str, measured: f64, bound: f64, unit: &str) -> CaseRow {
    CaseRow {
        case,
        pair: pair.into(),
        measured,
        bound,
        unit: unit.into(),
    }
}

fn small_scene(vol: &Volume, rotate: [f64; 3], projection: Projection) -> Scene {
    let mut s = Scene::builtin_default();
    s.volume = VolumeSource::Phantom {
        dims: vol.dims,
        bits: vol.bits,
    };
    s.rotate = rotate;
    s.projection = projection;
    s.size = [48, 48];
    s.lighting = None;
    s
}

/// A 64×64×`n` slab of one density, opacity `x` a sample, white, seen
/// along its length, its centre pixel magnified.
fn slab_scene(x: f64, n: usize) -> (Volume, Scene) {
    let vol = Volume {
        dims: [64, 64, n],
        bits: 8,
        data: cube3_core::volume::Voxels::U8(vec![100; 64 * 64 * n]),
        map: Default::default(),
        spacing: [1.0; 3],
    };
    let mut s = small_scene(&vol, [0.0, 0.0, 0.0], Projection::Composite);
    s.size = [64, 64];
    s.zoom = 4.0;
    s.transfer = Transfer {
        opacity: vec![[0.0, x], [255.0, x]],
        color: vec![[0.0, 1.0, 1.0, 1.0]],
    };
    (vol, s)
}

/// Issue 17's slab: 64×64×n of one density, opacity `x` a sample, seen
/// along its length; rtl at the width the precision warning suggests (the
/// default when there is no warning) against the exact `1 − (1 − x)^n`.
/// Bound: one grey level (what the warning's rule allows the leaf) plus
/// the tree's per-ray bound at that width.
fn slab() -> Result<Vec<CaseRow>, SimError> {
    let mut out = Vec::new();
    for (x, n) in [
        (0.00015, 512usize),
        (0.0005, 256),
        (0.002, 512),
        (0.01, 128),
    ] {
        let (vol, mut s) = slab_scene(x, n);
        let warnings = crate::precision_warnings(&s, &vol)?;
        let exact = 1.0 - (1.0 - x).powi(n as i32);
        let [w, h] = s.size;
        let centre = |s: &Scene| -> Result<f64, SimError> {
            let r = render(s, &vol, Model::Rtl, &RenderOptions::default())?;
            Ok(r.image.data[w / 2 + w * (h / 2)][0])
        };
        // At the default widths: a loss beyond the bound must be warned of.
        let a0 = cube3_rtl::classify::DEFAULT_ALPHA_BITS;
        let off0 = (centre(&s)? - exact).abs();
        let q0 = (x * (a0 as f64).exp2()).round() as u32;
        let tree0 =
            rb::tree_bound(&vec![[q0, q0, q0, q0]; n], a0, Quant::HalfUp)[1] / (a0 as f64).exp2();
        let silent = off0 > precision::TOLERANCE + tree0 && warnings.is_empty();
        out.push(row(
            format!(
                "slab x={x} n={n} A={a0}: {:.1} grey off, {} warnings",
                off0 * 255.0,
                warnings.len()
            ),
            "rtl loss / a warning",
            f64::from(u8::from(silent)),
            0.0,
            "silent losses",
        ));
        let a = warnings
            .first()
            .and_then(|w| w.suggest)
            .unwrap_or(cube3_rtl::classify::DEFAULT_ALPHA_BITS);
        if !warnings.is_empty() {
            s.widths.alpha_bits = Some(a);
        }
        let px = centre(&s)?;
        let one = (a as f64).exp2();
        let q = (x * one).round() as u32;
        let tree = rb::tree_bound(&vec![[q, q, q, q]; n], a, Quant::HalfUp)[1] / one;
        out.push(row(
            format!("slab x={x} n={n} A={a} (as warned)"),
            "rtl / exact",
            (px - exact).abs() * 255.0,
            (precision::TOLERANCE + tree) * 255.0,
            "grey levels",
        ));
    }
    Ok(out)
}

/// 1024 equal samples of 1, 2 and 3 LSB at A = 12 through the RPC tree.
fn long_rays() -> Result<Vec<CaseRow>, SimError> {
    Ok([1u32, 2, 3]
        .into_iter()
        .map(|al| {
            let ray = vec![[al, al, al, al]; 1024];
            let e = rb::error_lsb(rb::tree(&ray, 12, Quant::HalfUp), rb::exact(&ray, 12), 12);
            let b = rb::tree_bound(&ray, 12, Quant::HalfUp);
            row(
                format!("ray 1024 x {al} LSB"),
                "RPC tree / f64 Eq. 1",
                e[0].max(e[1]),
                b[0].max(b[1]),
                "LSB (2^-12)",
            )
        })
        .collect())
}

/// A tree wider than its leaves (`tree_bits = T` over CLASSIFY's 12
/// bits): the long rays above through the RPC tree at `T`, and a slab
/// frame (64×64×512, opacity 0.002) rendered at `widths.tree_bits = T`,
/// each against f64 Eq. 1 on the same (12-bit) leaves, within the tree's
/// per-ray bound at `T`. Errors and bounds are in LSBs of `2^-12` (the
/// leaves'), so the rows show what the wider nodes buy.
fn wide_tree() -> Result<Vec<CaseRow>, SimError> {
    let a = cube3_rtl::classify::DEFAULT_ALPHA_BITS;
    let mut out = Vec::new();
    for t in [12u32, 14, 16, 20] {
        let up = (t - a) as f64;
        for al in [1u32, 3] {
            let ray = vec![[al << (t - a); 4]; 1024];
            let e = rb::error_lsb(rb::tree(&ray, t, Quant::HalfUp), rb::exact(&ray, t), t);
            let b = rb::tree_bound(&ray, t, Quant::HalfUp);
            out.push(row(
                format!("ray 1024 x {al} LSB, tree_bits {t}"),
                "RPC tree / f64 Eq. 1",
                e[0].max(e[1]) / up.exp2(),
                b[0].max(b[1]) / up.exp2(),
                "LSB (2^-12)",
            ));
        }
    }
    let (x, n) = (0.002, 512usize);
    let (vol, mut s) = slab_scene(x, n);
    let q = (x * (a as f64).exp2()).round() as u32;
    let exact = 1.0 - (1.0 - q as f64 / (a as f64).exp2()).powi(n as i32);
    for t in [12u32, 16] {
        s.widths.tree_bits = Some(t);
        let r = render(&s, &vol, Model::Rtl, &RenderOptions::default())?;
        let [w, h] = s.size;
        let px = r.image.data[w / 2 + w * (h / 2)][0];
        let b =
            rb::tree_bound(&vec![[q << (t - a); 4]; n], t, Quant::HalfUp)[1] / (t as f64).exp2();
        out.push(row(
            format!("slab x={x} n={n} tree_bits {t}"),
            "rtl frame / f64 Eq. 1 on the 12-bit leaves",
            (px - exact).abs() * (a as f64).exp2(),
            b * (a as f64).exp2(),
            "LSB (2^-12)",
        ));
    }
    // A whole translucent frame (scenes/translucent.toml's transfer on a
    // 128³ phantom): each width against the 24-bit tree on the same
    // leaves, within the two trees' closed-form bounds for the longest ray.
    let vol = builtin::phantom([128, 128, 112], 8)?;
    let mut s = small_scene(&vol, [70.0, 45.0, 0.0], Projection::Composite);
    s.size = [128, 128];
    s.transfer = Transfer {
        opacity: vec![
            [0.0, 0.0],
            [20.0, 0.0],
            [40.0, 0.0005],
            [100.0, 0.008],
            [255.0, 0.02],
        ],
        color: vec![[0.0, 1.0, 1.0, 1.0]],
    };
    let frame = |t: u32| -> Result<Vec<[f64; 3]>, SimError> {
        let mut s = s.clone();
        s.widths.tree_bits = Some(t);
        Ok(render(&s, &vol, Model::Rtl, &RenderOptions::default())?
            .image
            .data)
    };
    let top = cube3_rtl::rpc::MAX_NODE_BITS;
    let reference = frame(top)?;
    let n = vol.dims.iter().sum::<usize>();
    let closed =
        |t: u32| rb::tree_bound_closed(n, 1.0, t, Quant::HalfUp)[1] / ((t - a) as f64).exp2();
    for t in [12u32, 16, 20] {
        let img = frame(t)?;
        let worst = img
            .iter()
            .zip(&reference)
            .flat_map(|(p, q)| (0..3).map(move |k| (p[k] - q[k]).abs()))
            .fold(0.0, f64::max);
        out.push(row(
            format!("translucent phantom 128^3, tree_bits {t}"),
            "rtl frame / the 24-bit tree",
            worst * (a as f64).exp2(),
            closed(t) + closed(top),
            "LSB (2^-12)",
        ));
    }
    Ok(out)
}

/// Unlit images change continuously across 45°, where the base plane
/// switches: the largest pixel distance (RGB, of √3) between views at
/// 45° ∓ 1e-4°, for rtl and Sheared3D-f64, within that between 40° and
/// 40.0002° (a rotation as small, away from the switch) plus two grey
/// levels a channel. (Lit images are not continuous there — the gradient
/// is estimated along the base plane's axes: docs/hardcases.md.)
fn forty_five_continuity() -> Result<Vec<CaseRow>, SimError> {
    let vol = builtin::phantom([64, 64, 60], 8)?;
    let mut out = Vec::new();
    let dist = |a: &[[f64; 3]], b: &[[f64; 3]]| {
        a.iter()
            .zip(b)
            .map(|(p, q)| (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>().sqrt())
            .fold(0.0, f64::max)
    };
    for m in [Model::Rtl, Model::ShearedF64] {
        let img = |y: f64| -> Result<Vec<[f64; 3]>, SimError> {
            let mut s = small_scene(&vol, [0.0, y, 10.0], Projection::Composite);
            s.size = [64, 64];
            Ok(render(&s, &vol, m, &RenderOptions::default())?.image.data)
        };
        let across = dist(&img(45.0 - 1e-4)?, &img(45.0 + 1e-4)?);
        let away = dist(&img(40.0)?, &img(40.0002)?);
        out.push(row(
            format!("unlit phantom 64^3, 45 -/+ 1e-4 deg, {}", m.name()),
            "the image / the image across 45 deg",
            across,
            away + 2.0 * 3f64.sqrt() / 255.0,
            "pixel distance",
        ));
    }
    Ok(out)
}

/// At exactly 45° the shear is 1, Eq. 3 forces `o = 0` and sheared
/// interpolation is True3D's bilinear one.
fn forty_five() -> Result<Vec<CaseRow>, SimError> {
    let vol = builtin::phantom([24, 24, 24], 8)?;
    let mut out = Vec::new();
    for rot in [
        [0.0, 45.0, 0.0],
        [45.0, 0.0, 0.0],
        [0.0, -45.0, 0.0],
        [0.0, 135.0, 0.0],
    ] {
        let s = small_scene(&vol, rot, Projection::Composite);
        let view = View::new(rot, vol.dims)?;
        let sh = Shading {
            transfer: &s.transfer,
            projection: s.projection,
            max: 255.0,
            gradient: None,
        };
        let (a, _) = discrete(
            &vol,
            &view,
            &sh,
            DiscreteModel::Sheared3D,
            GoldenOptions::default(),
        );
        let (b, _) = discrete(
            &vol,
            &view,
            &sh,
            DiscreteModel::True3D,
            GoldenOptions::default(),
        );
        let worst = a
            .iter()
            .zip(&b)
            .flat_map(|(p, q)| (0..3).map(move |k| (p[k] - q[k]).abs()))
            .fold(0.0, f64::max);
        out.push(row(
            format!("rotate {rot:?}"),
            "Sheared3D-f64 / True3D",
            worst,
            1e-9,
            "base-plane value",
        ));
    }
    Ok(out)
}

/// Opacity 1 everywhere: every root is the first sample, exactly.
fn saturating() -> Result<Vec<CaseRow>, SimError> {
    let vol = builtin::phantom([20, 20, 20], 8)?;
    let mut s = small_scene(&vol, [70.0, 30.0, 0.0], Projection::Composite);
    s.transfer = Transfer {
        opacity: vec![[0.0, 1.0]],
        color: vec![[0.0, 0.25, 0.5, 1.0]],
    };
    let view = View::new(s.rotate, vol.dims)?;
    let mut out = Vec::new();
    for skip in [true, false] {
        let f = pipeline(&s, &vol, FrameOptions::with_skip(skip))?.render(&vol, &view);
        let off = f
            .base
            .raw
            .iter()
            .filter(|r| **r != [4096, 1024, 2048, 4096])
            .count();
        out.push(row(
            format!("opacity 1, skip {skip}"),
            "rtl roots / [1, 0.25, 0.5, 1]",
            off as f64,
            0.0,
            "roots off",
        ));
    }
    Ok(out)
}

/// The largest voxel value everywhere, 8 and 16 bits: MIP is exactly the
/// maximum (no stage overflows).
fn extreme_values() -> Result<Vec<CaseRow>, SimError> {
    let mut out = Vec::new();
    for bits in [8u32, 16] {
        let mut v = Volume::zeros([10, 9, 8], bits)?;
        let max = v.max_value();
        v.data.fill(max);
        for rot in [[0.0, 0.0, 0.0], [70.0, 45.0, 0.0], [33.0, 61.0, 17.0]] {
            out.push(mip_max_row(
                &v,
                rot,
                format!("{bits}-bit all {max}, rotate {rot:?}"),
            )?);
        }
    }
    Ok(out)
}

fn mip_max_row(v: &Volume, rot: [f64; 3], case: String) -> Result<CaseRow, SimError> {
    let s = small_scene(v, rot, Projection::Mip);
    let view = View::new(rot, v.dims)?;
    let p = pipeline(&s, v, FrameOptions::default())?;
    let g = p.trilin.params().guard_bits;
    let f = p.render(v, &view);
    let top = f.base.raw.iter().map(|r| r[0]).max().unwrap_or(0);
    let want = (v.data.max() as u64) << g;
    Ok(row(
        case,
        "rtl MIP / the maximum",
        (top as f64 - want as f64).abs(),
        0.0,
        "LSB",
    ))
}

/// A step from 0 to 65535 halfway along x: MIP reaches the maximum
/// exactly, and the composite stays within `[0, 1]` with `C ≤ α`.
fn step_16bit() -> Result<Vec<CaseRow>, SimError> {
    let dims = [32, 24, 20];
    let mut v = Volume::zeros(dims, 16)?;
    v.data
        .fill_with(|i| if i % dims[0] >= dims[0] / 2 { 65535 } else { 0 });
    let mut out = Vec::new();
    for rot in [[0.0, 30.0, 0.0], [70.0, 45.0, 0.0]] {
        out.push(mip_max_row(&v, rot, format!("0 | 65535, rotate {rot:?}"))?);
        let mut s = small_scene(&v, rot, Projection::Composite);
        s.transfer = Transfer::paper(65535.0);
        let r = render(&s, &v, Model::Rtl, &RenderOptions::default())?;
        let raw = r.raw.unwrap_or_default();
        let bad = raw.iter().filter(|p| p[0] > 4096 || p[1] > p[0]).count()
            + r.image
                .data
                .iter()
                .filter(|p| p.iter().any(|c| !(0.0..=1.0).contains(c)))
                .count();
        out.push(row(
            format!("0 | 65535 composite, rotate {rot:?}"),
            "rtl / [0, 1], C <= alpha",
            bad as f64,
            0.0,
            "pixels out",
        ));
    }
    Ok(out)
}

/// Volumes one voxel thin along each axis, at oblique and axis views, in
/// every model and projection: every pixel finite and in `[0, 1]`.
fn thin() -> Result<Vec<CaseRow>, SimError> {
    let mut out = Vec::new();
    for dims in [[16, 16, 1], [1, 16, 16], [16, 1, 16], [1, 1, 20]] {
        let mut v = Volume::zeros(dims, 8)?;
        v.data.fill(200);
        let mut bad = 0usize;
        let mut frames = 0usize;
        for rot in [[0.0, 0.0, 0.0], [70.0, 45.0, 0.0], [89.0, 1.0, 45.0]] {
            for p in [
                Projection::Composite,
                Projection::Mip,
                Projection::MinIp,
                Projection::Xray,
            ] {
                let s = small_scene(&v, rot, p);
                for m in Model::ALL {
                    let r = render(&s, &v, m, &RenderOptions::default())?;
                    frames += 1;
                    bad += r
                        .image
                        .data
                        .iter()
                        .filter(|px| {
                            px.iter()
                                .any(|c| !(c.is_finite() && (0.0..=1.0).contains(c)))
                        })
                        .count();
                }
            }
        }
        out.push(row(
            format!("{dims:?}, {frames} frames"),
            "every model / finite, [0, 1]",
            bad as f64,
            0.0,
            "pixels out",
        ));
    }
    Ok(out)
}

/// Run every case whose name is in `only` (all fast cases when empty, and
/// the slow ones too with `slow`), in order.
pub fn run(
    only: &[String],
    slow: bool,
    progress: &mut dyn FnMut(&str),
) -> Result<Vec<CaseRow>, SimError> {
    let all = || CASES.iter().chain(&SLOW_CASES);
    for o in only {
        if !all().any(|(n, _)| n == o) {
            return Err(SimError::Other(format!(
                "hard case {o:?}: known cases are {}",
                all().map(|c| c.0).collect::<Vec<_>>().join(", ")
            )));
        }
    }
    let mut rows = Vec::new();
    for (k, &(name, f)) in all().enumerate() {
        let chosen = if only.is_empty() {
            k < CASES.len() || slow
        } else {
            only.iter().any(|o| o == name)
        };
        if chosen {
            progress(name);
            rows.extend(f()?.into_iter().map(|mut r| {
                r.case = format!("{name}: {}", r.case);
                r
            }));
        }
    }
    Ok(rows)
}
