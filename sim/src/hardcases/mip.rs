//! Hard cases measured through MIP, where the rtl model's distance from
//! Sheared3D-f64 has a rigorous per-pixel bound: `|max a − max b| ≤ max
//! |a − b|`, so every pixel is within the per-sample bound — TRILIN's
//! rounding (`bound_lsb · 2^-G`) plus the template's offset and weight
//! errors times the largest voxel step they multiply
//! (`tests/tests/render.rs` checks the same on a sphere).

use super::{row, small_scene, CaseRow};
use crate::{pipeline, FrameOptions, SimError};
use cube3_core::scene::Projection;
use cube3_core::view::View;
use cube3_core::volume::{builtin, Volume};
use cube3_golden::render::{discrete, DiscreteModel, GoldenOptions, Shading};

/// The largest difference between neighbouring voxels along any axis.
fn max_step(v: &Volume) -> f64 {
    let [nx, ny, nz] = v.dims;
    let mut m = 0u32;
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                let a = v.data.get(x + nx * (y + ny * z)) as u32;
                if x + 1 < nx {
                    m = m.max(a.abs_diff(v.data.get(x + 1 + nx * (y + ny * z)) as u32));
                }
                if y + 1 < ny {
                    m = m.max(a.abs_diff(v.data.get(x + nx * (y + 1 + ny * z)) as u32));
                }
                if z + 1 < nz {
                    m = m.max(a.abs_diff(v.data.get(x + nx * (y + ny * (z + 1))) as u32));
                }
            }
        }
    }
    m as f64
}

/// rtl MIP against Sheared3D-f64 MIP at `rot`: `(worst, bound)` in voxel
/// value units, and the templates' largest position difference (voxels).
pub fn mip_vs_f64(v: &Volume, rot: [f64; 3]) -> Result<(f64, f64, f64), SimError> {
    let s = small_scene(v, rot, Projection::Mip);
    let view = View::new(rot, v.dims)?;
    let p = pipeline(&s, v, FrameOptions::default())?;
    let f = p.render(v, &view);
    let g = p.trilin.params().guard_bits;
    let gt = cube3_golden::template::eval(view.dx, view.dy, view.offset, view.n[2]);
    let wscale = (p.trilin.params().weight_bits as f64).exp2();
    let mut err = (f.template.offset as f64 / wscale - view.offset).abs();
    // Sample positions (step plus weight) of the two templates: a position
    // off by `δ` moves a linear interpolation by at most `δ` times the
    // step it crosses, also where one template has `(x, w ≈ 1)` and the
    // other `(x + 1, 0)`.
    let mut w_err: f64 = 0.0;
    for (a, b) in f.template.steps.iter().zip(&gt) {
        w_err = w_err
            .max((a.x as f64 + a.wx as f64 / wscale - (b.x as f64 + b.wx)).abs())
            .max((a.y as f64 + a.wy as f64 / wscale - (b.y as f64 + b.wy)).abs());
    }
    err += 2.0 * w_err;
    let bound =
        p.trilin.bound_lsb() / (g as f64).exp2() + err * max_step(v) + 1e-9 * v.max_value() as f64;
    let sh = Shading {
        transfer: &s.transfer,
        projection: s.projection,
        max: v.max_value() as f64,
        gradient: None,
    };
    let (base, _) = discrete(
        v,
        &view,
        &sh,
        DiscreteModel::Sheared3D,
        GoldenOptions::default(),
    );
    let worst = f
        .base
        .raw
        .iter()
        .zip(&base)
        .map(|(r, q)| (r[0] as f64 / (g as f64).exp2() - q[0] * v.max_value() as f64).abs())
        .fold(0.0, f64::max);
    Ok((worst, bound, w_err))
}

fn mip_row(v: &Volume, rot: [f64; 3], case: String) -> Result<CaseRow, SimError> {
    let (w, b, p) = mip_vs_f64(v, rot)?;
    Ok(row(
        format!("{case} (positions {p:.4})"),
        "rtl MIP / Sheared3D-f64 MIP",
        w,
        b,
        "voxel units",
    ))
}

/// Shears within 1e-9 of 0 and of 1 are kept, not snapped: the view's
/// shear is `tan θ` to 1e-15, and rtl MIP is within the per-sample bound
/// of Sheared3D-f64 there (the template rounds such shears to 0 or 1 at
/// 16 bits; the bound's weight term covers it).
pub(super) fn shear_ends() -> Result<Vec<CaseRow>, SimError> {
    let v = builtin::marschner_lobb([24, 24, 24], 8)?;
    let mut out = Vec::new();
    for (name, theta) in [
        ("1e-9", (1e-9f64).atan()),
        ("-1e-9", (-1e-9f64).atan()),
        ("1 - 1e-9", (1.0 - 1e-9f64).atan()),
        ("1 - 1e-12", (1.0 - 1e-12f64).atan()),
    ] {
        let rot = [0.0, theta.to_degrees(), 0.0];
        let view = View::new(rot, v.dims)?;
        let want = theta.tan();
        let shear = view.dx.abs().max(view.dy.abs());
        out.push(row(
            format!("shear {name}: the view's shear"),
            "View / tan(angle)",
            (shear - want.abs()).abs(),
            1e-15,
            "shear",
        ));
        out.push(mip_row(
            &v,
            rot,
            format!("shear {name}, Marschner-Lobb 24^3"),
        )?);
    }
    Ok(out)
}

/// A Nyquist checkerboard (voxels alternate 0 / 255 along every axis):
/// the largest step the weights multiply, at axis, oblique and near-45°
/// views.
pub(super) fn checkerboard() -> Result<Vec<CaseRow>, SimError> {
    let dims = [32, 32, 32];
    let mut v = Volume::zeros(dims, 8)?;
    v.data.fill_with(|i| {
        let (x, y, z) = (i % 32, (i / 32) % 32, i / 1024);
        if (x + y + z) % 2 == 0 {
            255
        } else {
            0
        }
    });
    let mut out = Vec::new();
    for rot in [
        [0.0, 0.0, 0.0],
        [0.0, 30.0, 0.0],
        [0.0, 44.99, 0.0],
        [0.0, 45.01, 0.0],
        [70.0, 45.0, 0.0],
        [33.0, 61.0, 17.0],
    ] {
        out.push(mip_row(
            &v,
            rot,
            format!("checkerboard 32^3, rotate {rot:?}"),
        )?);
    }
    Ok(out)
}

/// `v` with its six faces set to 0: rays that reach the volume's edge see
/// the same zeros in both models. (Where the faces are not zero the two
/// models differ at the last voxel of a row by up to about one voxel unit
/// — their conventions for a sample between the last voxel and the
/// outside differ; docs/hardcases.md.)
pub fn zero_faces(mut v: Volume) -> Volume {
    let [nx, ny, nz] = v.dims;
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                if x == 0 || y == 0 || z == 0 || x + 1 == nx || y + 1 == ny || z + 1 == nz {
                    v.data.set(x + nx * (y + ny * z), 0);
                }
            }
        }
    }
    v
}

/// Marschner–Lobb at 64³ and 256³ (8 bits, faces zeroed), the paper's
/// test signal at full size.
pub(super) fn marschner_lobb_256() -> Result<Vec<CaseRow>, SimError> {
    let mut out = Vec::new();
    for n in [64usize, 256] {
        let v = zero_faces(builtin::marschner_lobb([n, n, n], 8)?);
        for rot in [[70.0, 45.0, 0.0], [0.0, 44.99, 0.0]] {
            out.push(mip_row(
                &v,
                rot,
                format!("Marschner-Lobb {n}^3, rotate {rot:?}"),
            )?);
        }
    }
    Ok(out)
}

/// 512³ 16-bit (the phantom; 256 MiB of voxels): the widest data at the
/// largest size the suite runs (slow: `cube3 hardcases --slow`).
pub(super) fn big_16bit() -> Result<Vec<CaseRow>, SimError> {
    let v = builtin::phantom([512, 512, 512], 16)?;
    Ok(vec![mip_row(
        &v,
        [70.0, 45.0, 0.0],
        "phantom 512^3 16-bit, rotate [70, 45, 0]".into(),
    )?])
}
