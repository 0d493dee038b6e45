//! The whole-pipeline vector set of one projection ray plane (`cube3 vectors
//! --unit prp --from-scene SCENE.toml [--row J]`): voxel beams in, base-plane
//! pixels out, for checking a pipeline RTL (or an FPGA) end to end on a real
//! frame's traffic. Compositing scenes, lit or unlit.
//!
//! Files (the usual manifest contract, `docs/vectors.md`):
//! - `prp.stim.hex`: one line per ray `r` of base row `J` (field `ray`);
//! - `prp.expect.hex`: that ray's pixel `a r g b` (`A + 1` bits each, 1.0 =
//!   `2^A`), the frame's bit-exact root;
//! - tables: `prp.beams.hex` — the PRP buffers the row reads, one beam per
//!   line (`v0 … v{w_b}`, `V` bits each), PRP-major then slice (`n_w + 1`
//!   beams per PRP, the last all zero); `prp.template.hex` — per slice
//!   `x y wx wy`; `prp.lut.hex` — CLASSIFY's table (`2^(L+M)` entries); with
//!   a gradient `prp.rsq.hex`, `prp.spc.hex` — SHADE's tables.
//! - `params`: every width and rounding, `wz`, the base-plane size, the PRP
//!   rows the beams belong to, and with a gradient the ABC weights and
//!   SHADE's per-view constants (`T`, `L`, `H`, `k`, squared magnitude bin
//!   edges).
//!
//! Semantics: sample `(s, r)` of row `k` is TRILIN of beams `s`, `s + 1` of
//! PRPs `k` and `k + 1` at columns `r`, `r + 1` with `wz`, `wx[s]`, `wy[s]`;
//! rows outside `0..h_b`, rays outside `0..w_b` and slices outside `0..n_w`
//! read 0; the tree has `n_pad = next_pow2(n_w)` leaves, transparent past
//! `n_w`, nodes pair `2k, 2k + 1` level by level.
//! [`reference()`] recomputes the pixels from the files alone with the scalar
//! unit models (not the frame's blocked code) — the test that the set is
//! self-contained.

use crate::manifest::{ClassSpec, FieldSpec, FileSpec, Manifest, TableSpec, VectorSet};
use crate::word::Word;
use crate::VectorError;
use cube3_core::gradient::Method;
use cube3_core::view::View;
use cube3_core::volume::Volume;
use cube3_rtl::abc::{Abc, Abc10In, Abc26In, Abc6In, Params as AbcParams};
use cube3_rtl::classify::{Classify, Params as ClassifyParams, Rgba};
use cube3_rtl::frame::{Cast, Pipeline, RtlProjection};
use cube3_rtl::fx::Quant;
use cube3_rtl::rpc::{composite_tree, TreeOps};
use cube3_rtl::shade::{Params as ShadeParams, Shade};
use cube3_rtl::trilin::{Params as TrilinParams, Trilin, TrilinIn};
use serde_json::json;
use std::path::Path;

fn bits_for(n: usize) -> u32 {
    (usize::BITS - n.leading_zeros()).max(1)
}

fn spec(file: String, fields: &[(String, u32, bool, u32)]) -> FileSpec {
    let word_bits: u32 = fields.iter().map(|f| f.1).sum();
    let mut lsb = word_bits;
    FileSpec {
        file,
        word_bits,
        hex_digits: Word::hex_digits(word_bits),
        fields: fields
            .iter()
            .map(|(name, width, signed, frac)| {
                lsb -= width;
                FieldSpec {
                    name: name.clone(),
                    width: *width,
                    signed: *signed,
                    lsb,
                    frac_bits: *frac,
                }
            })
            .collect(),
    }
}

/// The set for base row `row` of the scene's frame (`None`: the row with
/// the most visible pixels).
pub fn prp_set(
    p: &Pipeline,
    vol: &Volume,
    view: &View,
    row: Option<usize>,
) -> Result<VectorSet, VectorError> {
    prp_set_cast(p, vol, &p.cast(view), row)
}

/// [`prp_set`] for any frame's rays: a parallel view's, or a perspective
/// region's ([`Pipeline::cast_region`]). A perspective set's beams are the
/// de-fanned PRP buffers (column `r` holds ray `r`'s voxel), and its
/// weights are per ray: tables `prp.wx.hex` (per slice, `wx0 … wx{w_b−1}`)
/// and `prp.wy.hex` (per PRP of `params.prps`, per slice, `wy`) instead of
/// `prp.template.hex`; `params.perspective` is true.
pub fn prp_set_cast(
    p: &Pipeline,
    vol: &Volume,
    cast: &Cast,
    row: Option<usize>,
) -> Result<VectorSet, VectorError> {
    let view = &cast.view;
    let RtlProjection::Composite {
        classify, quant, ..
    } = &p.projection
    else {
        return Err(VectorError::Layout(
            "the whole-pipeline set is for compositing scenes (render.projection = \"composite\")"
                .into(),
        ));
    };
    let frame = match &cast.region {
        Some(reg) => p.render_region(vol, reg),
        None => p.render(vol, view),
    };
    let [wb, hb] = frame.base.size;
    let nw = view.n[2];
    let j = match row {
        Some(j) if j < hb => j,
        Some(j) => {
            return Err(VectorError::Layout(format!(
                "row {j} is outside the base plane (rows 0..{hb})"
            )))
        }
        None => (0..hb)
            .max_by_key(|&j| {
                frame.base.raw[j * wb..(j + 1) * wb]
                    .iter()
                    .filter(|x| x[0] > 0)
                    .count()
            })
            .unwrap_or(0),
    };
    let prps: Vec<i64> = if p.gradient().is_some() {
        (j as i64 - 1..=j as i64 + 2).collect()
    } else {
        vec![j as i64, j as i64 + 1]
    };
    let tpar = *p.trilin.params();
    let v = tpar.voxel_bits;
    let mut beams = Vec::new();
    for &k in &prps {
        let buf = if k < 0 {
            vec![0u16; (nw + 1) * (wb + 1)]
        } else {
            p.cast_prp_buffer(vol, cast, k as usize)
        };
        for s in 0..=nw {
            beams.push(
                buf[s * (wb + 1)..(s + 1) * (wb + 1)]
                    .iter()
                    .map(|&x| x as u64)
                    .collect::<Vec<u64>>(),
            );
        }
    }
    let tp = &frame.template;
    let wbits = tpar.weight_bits;
    let sb = bits_for(nw + 1);
    let template_table = match &frame.persp {
        None => {
            let template: Vec<Vec<u64>> = tp
                .steps
                .iter()
                .map(|st| vec![st.x as u64, st.y as u64, st.wx as u64, st.wy as u64])
                .collect();
            vec![(
                TableSpec {
                    name: "template".into(),
                    spec: spec(
                        "prp.template.hex".into(),
                        &[
                            ("x".into(), sb, false, 0),
                            ("y".into(), sb, false, 0),
                            ("wx".into(), wbits, false, wbits),
                            ("wy".into(), wbits, false, wbits),
                        ],
                    ),
                    count: template.len(),
                },
                template,
            )]
        }
        Some(pt) => {
            let wx: Vec<Vec<u64>> = (0..=nw)
                .map(|s| (0..wb).map(|r| pt.x.weight(s, r) as u64).collect())
                .collect();
            let wy: Vec<Vec<u64>> = prps
                .iter()
                .flat_map(|&k| {
                    (0..=nw).map(move |s| {
                        let w = if k >= 0 && (k as usize) < pt.y.rays() - 1 {
                            pt.y.weight(s, k as usize)
                        } else {
                            0
                        };
                        vec![w as u64]
                    })
                })
                .collect();
            vec![
                (
                    TableSpec {
                        name: "wx".into(),
                        spec: spec(
                            "prp.wx.hex".into(),
                            &(0..wb)
                                .map(|r| (format!("wx{r}"), wbits, false, wbits))
                                .collect::<Vec<_>>(),
                        ),
                        count: wx.len(),
                    },
                    wx,
                ),
                (
                    TableSpec {
                        name: "wy".into(),
                        spec: spec("prp.wy.hex".into(), &[("wy".into(), wbits, false, wbits)]),
                        count: wy.len(),
                    },
                    wy,
                ),
            ]
        }
    };
    let cp = *classify.params();
    let a = cp.alpha_bits;
    // The roots carry the tree's width (`tree_bits`, default `alpha_bits`).
    let t = p.tree_bits();
    let lut: Vec<Vec<u64>> = classify
        .table()
        .iter()
        .map(|e| e.iter().map(|&x| x as u64).collect())
        .collect();
    let mut tables = vec![
        (
            TableSpec {
                name: "beams".into(),
                spec: spec(
                    "prp.beams.hex".into(),
                    &(0..=wb)
                        .map(|k| (format!("v{k}"), v, false, 0))
                        .collect::<Vec<_>>(),
                ),
                count: beams.len(),
            },
            beams,
        ),
        (
            TableSpec {
                name: "lut".into(),
                spec: spec(
                    "prp.lut.hex".into(),
                    &["a", "r", "g", "b"].map(|n| (n.to_string(), a + 1, false, a)),
                ),
                count: lut.len(),
            },
            lut,
        ),
    ];
    for (k, t) in template_table.into_iter().enumerate() {
        tables.insert(1 + k, t);
    }
    let mut gradient = serde_json::Value::Null;
    if let Some(gs) = p.gradient() {
        let gv = gs.setup(view);
        let sp = *gs.shade.params();
        let ap = *gs.abc.params();
        gradient = json!({
            "method": gs.method.name(),
            "abc_weight_bits": ap.weight_bits,
            "abc_quant": ap.quant.name(),
            "wu": gv.wu, "wv": gv.wv,
            "lit": gs.lighting.is_some(),
            "shininess": gs.lighting.map(|l| l.0.shininess).unwrap_or(1),
            "shade": {"in_bits": sp.in_bits, "in_frac": sp.in_frac, "coef_frac": sp.coef_frac, "grad_frac": sp.grad_frac,
                      "light_frac": sp.light_frac, "rsqrt_bits": sp.rsqrt_bits, "rsqrt_frac": sp.rsqrt_frac, "alpha_bits": sp.alpha_bits},
            "t": gv.sv.t, "l": gv.sv.l, "h": gv.sv.h, "k": gv.sv.k,
            "edges_sq": gv.edges_sq.iter().map(|e| e.to_string()).collect::<Vec<_>>(),
        });
        tables.push((
            TableSpec {
                name: "rsq".into(),
                spec: spec(
                    "prp.rsq.hex".into(),
                    &[("rsq".into(), sp.rsqrt_frac + 1, false, sp.rsqrt_frac)],
                ),
                count: gs.shade.rsqrt_table().len(),
            },
            gs.shade.rsqrt_table().iter().map(|&x| vec![x]).collect(),
        ));
        tables.push((
            TableSpec {
                name: "spc".into(),
                spec: spec("prp.spc.hex".into(), &[("spc".into(), a + 1, false, a)]),
                count: gv.sv.spc.len(),
            },
            gv.sv.spc.iter().map(|&x| vec![x as u64]).collect(),
        ));
    }
    let stim: Vec<Vec<u64>> = (0..wb).map(|r| vec![r as u64]).collect();
    let expect: Vec<Vec<u64>> = frame.base.raw[j * wb..(j + 1) * wb]
        .iter()
        .map(|px| px.to_vec())
        .collect();
    let mut params = json!({
        "row": j, "base_size": [wb, hb], "slices": nw, "npad": nw.next_power_of_two(), "prps": prps,
        "voxel_bits": v, "weight_bits": wbits, "guard_bits": tpar.guard_bits,
        "z_quant": tpar.z_quant.name(), "x_quant": tpar.x_quant.name(), "y_quant": tpar.y_quant.name(),
        "wz": tp.offset,
        "lut_bits": cp.lut_bits, "alpha_bits": a, "mag_bits": classify.mag_bits(), "node_quant": quant.name(),
        "gradient": gradient,
        "view": {"rotate_deg": view.rotate_deg, "dx": view.dx, "dy": view.dy, "offset": view.offset},
    });
    // A tree wider than the leaves says so; sets at the default width keep
    // their params as they were.
    if t != a {
        params["tree_bits"] = json!(t);
    }
    // Perspective sets say so (and which region); parallel sets keep
    // their params as they were.
    if frame.persp.is_some() {
        params["perspective"] = json!(true);
        params["view"]["frame"] = json!(cast.label);
    }
    let visible = expect.iter().filter(|e| e[0] > 0).count();
    let manifest = Manifest {
        unit: "prp".into(),
        name: format!("prp_row{j}_w{wb}_n{nw}{}", if p.gradient().is_some() { "_lit" } else { "" }),
        version: crate::tool_version(),
        params,
        seed: 0,
        count: wb,
        bound_lsb: ["a", "r", "g", "b"].into_iter().map(|k| (k.to_string(), 0.0)).collect(),
        bound_formula: format!(
            "exact: the frame's bit-exact pixels ({visible} of {wb} rays visible); against the f64 Sheared3D model see docs/render.md"
        ),
        classes: vec![ClassSpec {
            name: "scene".into(),
            first: 0,
            count: wb,
        }],
        stim: spec("prp.stim.hex".into(), &[("ray".into(), bits_for(wb), false, 0)]),
        expect: spec("prp.expect.hex".into(), &["a", "r", "g", "b"].map(|n| (n.to_string(), t + 1, false, t))),
        coverage: Default::default(),
        tables: tables.iter().map(|t| t.0.clone()).collect(),
        latency: None,
    };
    Ok(VectorSet {
        manifest,
        tables: tables.into_iter().map(|t| t.1).collect(),
        stim,
        expect,
    })
}

fn table_fields(dir: &Path, m: &Manifest, name: &str) -> Result<Vec<Vec<u64>>, VectorError> {
    let t = m
        .tables
        .iter()
        .find(|t| t.name == name)
        .ok_or_else(|| VectorError::Layout(format!("the prp manifest has no {name} table")))?;
    let words = crate::manifest::read_hex(&dir.join(&t.spec.file), &t.spec, t.count)?;
    Ok(words
        .iter()
        .map(|w| {
            t.spec
                .fields
                .iter()
                .map(|f| w.get(f.lsb, f.width))
                .collect()
        })
        .collect())
}

/// Recompute every pixel of a PRP set from its files alone with the scalar
/// unit models (TRILIN, ABC, SHADE, CLASSIFY, the Eq. 1 tree), in stimulus
/// order. `dir` holds the manifest's files.
pub fn reference(dir: &Path, m: &Manifest) -> Result<Vec<Rgba>, VectorError> {
    let p = &m.params;
    let int = |v: &serde_json::Value, k: &str| -> Result<u64, VectorError> {
        v.get(k)
            .and_then(|x| x.as_u64())
            .ok_or_else(|| VectorError::Layout(format!("prp manifest: params.{k} is missing")))
    };
    let qn = |v: &serde_json::Value, k: &'static str| -> Result<Quant, VectorError> {
        let s = v
            .get(k)
            .and_then(|x| x.as_str())
            .ok_or_else(|| VectorError::Layout(format!("prp manifest: params.{k} is missing")))?;
        Ok(Quant::parse(k, s)?)
    };
    let [wb, hb] = [0, 1].map(|k| p["base_size"][k].as_u64().unwrap_or(0) as usize);
    let (nw, npad, j) = (
        int(p, "slices")? as usize,
        int(p, "npad")? as usize,
        int(p, "row")? as i64,
    );
    let prps: Vec<i64> = p["prps"]
        .as_array()
        .ok_or_else(|| VectorError::Layout("prp manifest: params.prps is missing".into()))?
        .iter()
        .map(|x| x.as_i64().unwrap_or(i64::MIN))
        .collect();
    let trilin = Trilin::new(TrilinParams {
        voxel_bits: int(p, "voxel_bits")? as u32,
        weight_bits: int(p, "weight_bits")? as u32,
        guard_bits: int(p, "guard_bits")? as u32,
        z_quant: qn(p, "z_quant")?,
        x_quant: qn(p, "x_quant")?,
        y_quant: qn(p, "y_quant")?,
    })?;
    let g = int(p, "guard_bits")? as u32;
    let a = int(p, "alpha_bits")? as u32;
    let tree_bits = match p.get("tree_bits") {
        None => a,
        Some(_) => int(p, "tree_bits")? as u32,
    };
    if !(a..=cube3_rtl::rpc::MAX_NODE_BITS).contains(&tree_bits) {
        return Err(VectorError::Layout(format!(
            "prp manifest: tree_bits = {tree_bits} is out of range {a}..={}",
            cube3_rtl::rpc::MAX_NODE_BITS
        )));
    }
    let widen = tree_bits - a;
    let beams = table_fields(dir, m, "beams")?;
    let persp = p
        .get("perspective")
        .and_then(|x| x.as_bool())
        .unwrap_or(false);
    // Weights per slice: wx per ray, wy per PRP of `prps`.
    let (wx, wy): (Vec<Vec<u64>>, Vec<Vec<u64>>) = if persp {
        let wx = table_fields(dir, m, "wx")?;
        let wy: Vec<u64> = table_fields(dir, m, "wy")?
            .into_iter()
            .map(|e| e[0])
            .collect();
        if wx.len() != nw + 1
            || wx.iter().any(|w| w.len() != wb)
            || wy.len() != prps.len() * (nw + 1)
        {
            return Err(VectorError::Layout(
                "prp set: the wx or wy table has the wrong length".into(),
            ));
        }
        (wx, wy.chunks(nw + 1).map(|c| c.to_vec()).collect())
    } else {
        let tpl = table_fields(dir, m, "template")?;
        if tpl.len() != nw + 1 {
            return Err(VectorError::Layout(
                "prp set: the template table has the wrong length".into(),
            ));
        }
        (
            tpl.iter().map(|t| vec![t[2]; wb]).collect(),
            vec![tpl.iter().map(|t| t[3]).collect(); prps.len()],
        )
    };
    if beams.len() != prps.len() * (nw + 1) {
        return Err(VectorError::Layout(
            "prp set: beams table has the wrong length".into(),
        ));
    }
    let lut: Vec<Rgba> = table_fields(dir, m, "lut")?
        .into_iter()
        .map(|e| [e[0] as u32, e[1] as u32, e[2] as u32, e[3] as u32])
        .collect();
    let mag_bits = int(p, "mag_bits")? as u32;
    let classify = Classify::from_table(
        ClassifyParams {
            sample_bits: trilin.params().voxel_bits + g,
            sample_frac: g,
            lut_bits: int(p, "lut_bits")? as u32,
            alpha_bits: a,
        },
        mag_bits,
        lut,
    )?;
    let wz = int(p, "wz")? as u32;
    // Sample plane of base row k from PRPs k, k + 1.
    let plane = |k: i64| -> Vec<u32> {
        let mut out = vec![0u32; nw * wb];
        if k < 0 || k >= hb as i64 {
            return out;
        }
        let (Some(i0), Some(i1)) = (
            prps.iter().position(|&x| x == k),
            prps.iter().position(|&x| x == k + 1),
        ) else {
            return out;
        };
        let beam = |i: usize, s: usize| &beams[i * (nw + 1) + s];
        for s in 0..nw {
            let (f0, f1, b0, b1) = (beam(i0, s), beam(i1, s), beam(i0, s + 1), beam(i1, s + 1));
            for r in 0..wb {
                out[s * wb + r] = trilin
                    .eval(&TrilinIn {
                        p000: f0[r] as u32,
                        p100: f0[r + 1] as u32,
                        p010: f1[r] as u32,
                        p110: f1[r + 1] as u32,
                        p001: b0[r] as u32,
                        p101: b0[r + 1] as u32,
                        p011: b1[r] as u32,
                        p111: b1[r + 1] as u32,
                        wz,
                        wx: wx[s][r] as u32,
                        wy: wy[i0][s] as u32,
                    })
                    .sample;
            }
        }
        out
    };
    let planes = [plane(j - 1), plane(j), plane(j + 1)];
    let at = |pl: usize, s: i64, r: i64| -> u32 {
        if s < 0 || r < 0 || s >= nw as i64 || r >= wb as i64 {
            0
        } else {
            planes[pl][s as usize * wb + r as usize]
        }
    };
    let gp = &p["gradient"];
    let grad = if gp.is_null() {
        None
    } else {
        let sp = &gp["shade"];
        let shade = Shade::new(ShadeParams {
            in_bits: int(sp, "in_bits")? as u32,
            in_frac: int(sp, "in_frac")? as u32,
            coef_frac: int(sp, "coef_frac")? as u32,
            grad_frac: int(sp, "grad_frac")? as u32,
            light_frac: int(sp, "light_frac")? as u32,
            rsqrt_bits: int(sp, "rsqrt_bits")? as u32,
            rsqrt_frac: int(sp, "rsqrt_frac")? as u32,
            alpha_bits: int(sp, "alpha_bits")? as u32,
        })?;
        let rsq: Vec<u64> = table_fields(dir, m, "rsq")?
            .into_iter()
            .map(|e| e[0])
            .collect();
        if rsq != shade.rsqrt_table() {
            return Err(VectorError::Layout(
                "prp set: the rsq table is not the one SHADE's widths give".into(),
            ));
        }
        let arr = |v: &serde_json::Value| -> Vec<i64> {
            v.as_array()
                .map(|x| x.iter().map(|y| y.as_i64().unwrap_or(0)).collect())
                .unwrap_or_default()
        };
        let t3 = |v: &serde_json::Value| -> [i64; 3] {
            let x = arr(v);
            [
                x.first().copied().unwrap_or(0),
                x.get(1).copied().unwrap_or(0),
                x.get(2).copied().unwrap_or(0),
            ]
        };
        let t = [t3(&gp["t"][0]), t3(&gp["t"][1]), t3(&gp["t"][2])];
        let k = t3(&gp["k"]).map(|x| x as u32);
        let mut sv = shade.view_raw(
            t,
            t3(&gp["l"]),
            t3(&gp["h"]),
            k,
            int(gp, "shininess")? as u32,
        )?;
        sv.spc = table_fields(dir, m, "spc")?
            .into_iter()
            .map(|e| e[0] as u32)
            .collect();
        let method = match gp["method"].as_str() {
            Some("6") => Method::N6,
            Some("26") => Method::N26,
            _ => Method::N10,
        };
        let abc = Abc::new(AbcParams {
            sample_bits: trilin.params().voxel_bits + g,
            sample_frac: g,
            weight_bits: int(gp, "abc_weight_bits")? as u32,
            quant: qn(gp, "abc_quant")?,
        })?;
        let edges: Vec<u128> = gp["edges_sq"]
            .as_array()
            .map(|x| {
                x.iter()
                    .filter_map(|e| e.as_str().and_then(|s| s.parse().ok()))
                    .collect()
            })
            .unwrap_or_default();
        let lit = gp["lit"].as_bool().unwrap_or(false);
        Some((
            shade,
            sv,
            method,
            abc,
            edges,
            lit,
            int(gp, "wu")? as u32,
            int(gp, "wv")? as u32,
        ))
    };
    let node_quant = qn(p, "node_quant")?;
    let mut out = Vec::with_capacity(wb);
    for r in 0..wb as i64 {
        let mut level: Vec<Rgba> = (0..npad as i64)
            .map(|s| {
                if s >= nw as i64 {
                    return [0; 4];
                }
                let x = at(1, s, r);
                match &grad {
                    None => classify.eval(x),
                    Some((shade, sv, method, abc, edges, lit, wu, wv)) => {
                        let o = match method {
                            Method::N6 => abc.eval6(&Abc6In {
                                um: at(1, s, r - 1),
                                up: at(1, s, r + 1),
                                vm: at(0, s, r),
                                vp: at(2, s, r),
                                rm: at(1, s - 1, r),
                                rp: at(1, s + 1, r),
                            }),
                            Method::N26 => abc.eval26(&Abc26In {
                                p: std::array::from_fn(|n| {
                                    let [i, j, k] = cube3_core::gradient::n26_offset(n);
                                    at((j + 1) as usize, s + k, r + i)
                                }),
                            }),
                            Method::N10 => abc.eval10(&Abc10In {
                                rm: at(1, s - 1, r),
                                rp: at(1, s + 1, r),
                                um: [at(1, s, r - 1), at(1, s + 1, r - 1)],
                                up: [at(1, s, r + 1), at(1, s - 1, r + 1)],
                                vm: [at(0, s, r), at(0, s + 1, r)],
                                vp: [at(2, s, r), at(2, s - 1, r)],
                                wu: *wu,
                                wv: *wv,
                            }),
                        };
                        let gq = shade.gradient(sv, [o.du, o.dv, o.dr]);
                        let leaf = if mag_bits > 0 {
                            let q: u128 = gq.iter().map(|&c| (c as i128 * c as i128) as u128).sum();
                            classify.eval_bin(x, Shade::magnitude_bin(q, edges))
                        } else {
                            classify.eval(x)
                        };
                        if *lit {
                            shade.eval_gradient(sv, gq, leaf).out
                        } else {
                            leaf
                        }
                    }
                }
                .map(|c| c << widen)
            })
            .collect();
        out.push(composite_tree(
            &mut level,
            tree_bits,
            node_quant,
            false,
            &mut TreeOps::default(),
        ));
    }
    Ok(out)
}
