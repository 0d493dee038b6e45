//! Vector sets of every unit, through one interface; each unit's file also
//! holds its entry of the registry (`crate::registry`).
//!
//! A [`UnitModel`] says what a unit's ports are, evaluates the bit-exact
//! model on raw port values, and lists its corner cases and a biased random
//! stimulus; [`generate`] turns that into a [`VectorSet`] with the same file
//! and manifest contract as TRILIN's (`docs/vectors.md`). Units:
//!
//! | unit | model | Verilog |
//! |---|---|---|
//! | `abc6` | `cube3_rtl::abc::Abc::eval6` | `vectors/hdl/abc6.v` |
//! | `abc26` | `Abc::eval26` | `vectors/hdl/abc26.v` |
//! | `abc10` | `Abc::eval10` | `vectors/hdl/abc10.v` (uses `c3_lerp`) |
//! | `rpc_node` | `cube3_rtl::rpc::composite_node` (one Eq. 1 node) | `vectors/hdl/rpc_node.v` (uses `c3_round`) |
//! | `rpc_op` | `cube3_rtl::rpc::NodeOp` (MIP, MinIP, x-ray, first-opaque nodes) | `vectors/hdl/rpc_op.v` |
//! | `rpc_tree` | `cube3_rtl::rpc::composite_tree` (n leaves) | `vectors/hdl/rpc_tree.v` (a heap of `rpc_node`s) |
//! | `template` | one step of `cube3_rtl::template::TemplateUnit` | `vectors/hdl/template.v` |
//! | `persp_template` | one entry of `cube3_rtl::persp_template::PerspTemplateUnit` | `vectors/hdl/persp_template.v` |
//! | `cfb_addr` | `cube3_rtl::cfb::CfbAddr` | `vectors/hdl/cfb_addr.v` |
//! | `classify` | `cube3_rtl::classify::Classify` (paper transfer function) | `vectors/hdl/classify.v` (LUT from `classify.lut.hex`) |
//! | `shade` | `cube3_rtl::shade::Shade::eval` (per-view constants as ports) | `vectors/hdl/shade.v` (rsqrt and specular tables from `shade.rsq.hex`, `shade.spc.hex`) |

use crate::manifest::{ClassSpec, FileSpec, Manifest, TableSpec, VectorSet};
use crate::rng::SplitMix64;
use crate::VectorError;
use cube3_rtl::abc::{Abc, Abc10In, Abc26In, Abc6In, Params as AbcParams};
use cube3_rtl::cfb::{CfbAddr, Params as CfbParams};
use cube3_rtl::classify::{Classify, Params as ClassifyParams};
use cube3_rtl::fx::{mask, shift_round, ParamError, Quant, QuantEvent};
use cube3_rtl::port::PortField;
use cube3_rtl::rpc::composite_node;
use cube3_rtl::shade::{Params as ShadeParams, Shade};
use cube3_rtl::template::{Params as TemplateParams, TemplateUnit};
use info::{defaults, Flags, Regression, UnitInfo};
use std::collections::BTreeMap;

mod abc;
mod cfb_addr;
mod classify;
pub mod info;
mod persp_template;
mod rpc_node;
mod rpc_op;
mod rpc_tree;
mod shade;
mod template;
mod trilin;

pub use abc::*;
pub use cfb_addr::*;
pub use classify::*;
pub use persp_template::*;
pub use rpc_node::*;
pub use rpc_op::*;
pub use rpc_tree::*;
pub use shade::*;
pub use template::*;
pub use trilin::*;

pub use crate::EXHAUSTIVE_MAX_BITS;

/// An unsigned integer parameter of a manifest's `params`.
pub fn param_u32(p: &serde_json::Value, k: &str) -> Result<u32, VectorError> {
    p.get(k)
        .and_then(|v| v.as_u64())
        .and_then(|v| u32::try_from(v).ok())
        .ok_or_else(|| VectorError::Layout(format!("manifest params.{k} is missing")))
}

/// A rounding-mode parameter of a manifest's `params`.
pub fn param_quant(p: &serde_json::Value, k: &'static str) -> Result<Quant, VectorError> {
    let s = p
        .get(k)
        .and_then(|v| v.as_str())
        .ok_or_else(|| VectorError::Layout(format!("manifest params.{k} is missing")))?;
    Ok(Quant::parse(k, s)?)
}

/// A Verilog parameter of an area configuration, or its default.
pub fn area_param(params: &[(&str, i64)], k: &str, default: i64) -> u32 {
    params.iter().find(|p| p.0 == k).map_or(default, |p| p.1) as u32
}

/// A table a unit's Verilog loads: name, entry fields, entries (field values).
pub type Table = (&'static str, Vec<PortField>, Vec<Vec<u64>>);

/// A unit as the vector tools see it.
pub trait UnitModel: Send + Sync {
    /// Unit name (`abc6`, …), also the Verilog module and file stem.
    fn name(&self) -> &'static str;
    /// Set name with the parameters, e.g. `abc6_s20_g4`.
    fn tag(&self) -> String;
    /// Parameters for the manifest.
    fn params_json(&self) -> serde_json::Value;
    /// Manifest parameters that [`UnitModel::params_json`] writes only away
    /// from their default (so sets at the defaults keep their manifests);
    /// the live model accepts them too.
    fn optional_params(&self) -> &'static [&'static str] {
        &[]
    }
    /// Verilog parameter overrides (name, value).
    fn verilog_params(&self) -> Vec<(String, i64)>;
    /// Extra Verilog files the module instantiates.
    fn verilog_deps(&self) -> Vec<&'static str>;
    /// Input ports in packing order.
    fn inputs(&self) -> Vec<PortField>;
    /// Output ports in packing order.
    fn outputs(&self) -> Vec<PortField>;
    /// Evaluate on raw input bit patterns; raw output bit patterns (two's
    /// complement in the port width for signed ports).
    fn eval(&self, x: &[u64]) -> Vec<u64>;
    /// [`UnitModel::eval`] into a buffer of the outputs' length (the live
    /// model's batch path; a unit may override it to skip the allocation).
    fn eval_into(&self, x: &[u64], out: &mut [u64]) {
        out.copy_from_slice(&self.eval(x));
    }
    /// Worst-case |output − f64 twin| per output, in LSBs.
    fn bound_lsb(&self) -> BTreeMap<String, f64>;
    /// The bound as a formula.
    fn bound_formula(&self) -> String;
    /// Whether an input vector is in the unit's domain.
    fn valid(&self, _x: &[u64]) -> bool {
        true
    }
    /// Corner-case stimuli.
    fn corner(&self) -> Vec<Vec<u64>> {
        generic_corners(&self.inputs())
    }
    /// One random stimulus biased toward extremes.
    fn random(&self, r: &mut SplitMix64) -> Vec<u64> {
        self.inputs().iter().map(|f| biased(r, f.width)).collect()
    }
    /// Module ports that take a concatenation of input fields (MSB first)
    /// instead of one field each: `(port, field names)`. Empty: one port per field.
    fn bus_ports(&self) -> Vec<(&'static str, Vec<String>)> {
        Vec::new()
    }
    /// Module output ports that carry a concatenation of expect fields (MSB
    /// first): `(port, width, field names)`; an empty list connects the port
    /// to an unused wire (the set does not check it).
    fn out_bus_ports(&self) -> Vec<(&'static str, u32, Vec<String>)> {
        Vec::new()
    }
    /// Tables the Verilog loads (`$readmemh`): name, entry fields, entries.
    fn tables(&self) -> Vec<Table> {
        Vec::new()
    }
    /// Expect fields the generated testbench reads from inside the module
    /// by hierarchical reference (`dut.<name>`) instead of from a port
    /// (TRILIN's internal stages).
    fn probes(&self) -> Vec<&'static str> {
        Vec::new()
    }
    /// The unit's own standard set, for a unit whose generator does more
    /// than [`generate`]'s corner / exhaustive / random classes (TRILIN: a
    /// worst-case class and per-stage coverage); `None`: the generic one.
    fn own_set(&self, _count: usize, _seed: u64) -> Option<Result<VectorSet, VectorError>> {
        None
    }
    /// What the unit's roundings did for one input: (stage, event) pairs.
    /// Empty for exact units.
    fn rounding_events(&self, _x: &[u64]) -> Vec<(&'static str, QuantEvent)> {
        Vec::new()
    }
}

/// The four outputs `a r g b` of a unit producing a premultiplied sample
/// (`A + 1` bits each, 1.0 = `2^A`).
pub fn rgba_fields(a: u32) -> Vec<PortField> {
    ["a", "r", "g", "b"]
        .into_iter()
        .map(|name| PortField {
            name,
            width: a + 1,
            signed: false,
            frac_bits: a,
        })
        .collect()
}

/// A field value: a quarter of the time 0, 1, max − 1, max or half.
pub fn biased(r: &mut SplitMix64, width: u32) -> u64 {
    let max = mask(width);
    if r.chance(1, 4) {
        r.pick(&[0, 1.min(max), max.saturating_sub(1), max, 1 << (width - 1)])
    } else {
        r.bits(width)
    }
}

/// All zero, all max, alternating patterns, each field at max alone, and
/// every field at half and half ± 1.
pub fn generic_corners(fields: &[PortField]) -> Vec<Vec<u64>> {
    let m: Vec<u64> = fields.iter().map(|f| mask(f.width)).collect();
    let mut out = vec![vec![0; fields.len()], m.clone()];
    out.push(
        m.iter()
            .enumerate()
            .map(|(k, &x)| {
                if k % 2 == 0 {
                    x & 0xaaaa_aaaa
                } else {
                    x & 0x5555_5555
                }
            })
            .collect(),
    );
    out.push(
        m.iter()
            .enumerate()
            .map(|(k, &x)| {
                if k % 2 == 0 {
                    x & 0x5555_5555
                } else {
                    x & 0xaaaa_aaaa
                }
            })
            .collect(),
    );
    for k in 0..fields.len() {
        let mut v = vec![0; fields.len()];
        v[k] = m[k];
        out.push(v.clone());
        let mut w = m.clone();
        w[k] = 0;
        out.push(w);
    }
    for d in [-1i64, 0, 1] {
        out.push(
            fields
                .iter()
                .map(|f| ((1i64 << (f.width - 1)) + d).clamp(0, mask(f.width) as i64) as u64)
                .collect(),
        );
    }
    out
}

pub(super) fn two(width: u32, v: i64) -> u64 {
    (v as u64) & mask(width)
}

pub(super) fn quant_code(q: Quant) -> i64 {
    q.code() as i64
}

/// Every input vector of `u` in counting order (last field fastest), valid ones only.
fn exhaustive(u: &dyn UnitModel) -> Option<Vec<Vec<u64>>> {
    let f = u.inputs();
    let bits: u32 = f.iter().map(|p| p.width).sum();
    if bits > EXHAUSTIVE_MAX_BITS {
        return None;
    }
    let mut out = Vec::new();
    for n in 0u64..(1 << bits) {
        let mut v = vec![0u64; f.len()];
        let mut rest = n;
        for k in (0..f.len()).rev() {
            v[k] = rest & mask(f[k].width);
            rest >>= f[k].width;
        }
        if u.valid(&v) {
            out.push(v);
        }
    }
    Some(out)
}

/// The standard set of a unit: corner, then exhaustive (small input spaces)
/// or `count` random vectors from `seed`.
pub fn generate(u: &dyn UnitModel, count: usize, seed: u64) -> Result<VectorSet, VectorError> {
    let (i, o) = (u.inputs(), u.outputs());
    let bits = |f: &[PortField]| f.iter().map(|p| p.width).sum::<u32>();
    crate::check_count(u.name(), count, i.len() + o.len(), bits(&i), bits(&o))?;
    if let Some(set) = u.own_set(count, seed) {
        return set;
    }
    let mut classes = vec![("corner".to_string(), u.corner())];
    match exhaustive(u) {
        Some(all) => classes.push(("exhaustive".into(), all)),
        None => {
            let mut r = SplitMix64::new(seed);
            classes.push((
                "random".into(),
                (0..count).map(|_| u.random(&mut r)).collect(),
            ));
        }
    }
    build_classes(u, classes, seed)
}

/// A set of `u` from given classes (name, stimuli), in this order: expected
/// values from the model, coverage, tables, manifest. Corner duplicates are
/// dropped.
pub fn build_classes(
    u: &dyn UnitModel,
    classes: Vec<(String, Vec<Vec<u64>>)>,
    seed: u64,
) -> Result<VectorSet, VectorError> {
    let name = u.name();
    let stim_spec = FileSpec::layout(format!("{name}.stim.hex"), &u.inputs());
    let expect_spec = FileSpec::layout(format!("{name}.expect.hex"), &u.outputs());
    let (mut stim, mut expect, mut specs) = (Vec::new(), Vec::new(), Vec::new());
    let mut seen = std::collections::HashSet::new();
    let mut coverage: BTreeMap<String, BTreeMap<String, crate::manifest::StageCoverage>> =
        BTreeMap::new();
    for (cname, vecs) in classes {
        let first = stim.len();
        let cov = coverage.entry(cname.clone()).or_default();
        for v in vecs {
            if cname == "corner" && !seen.insert(v.clone()) {
                continue;
            }
            for (stage, ev) in u.rounding_events(&v) {
                crate::manifest::count_event(cov, stage, &ev);
            }
            expect.push(u.eval(&v));
            stim.push(v);
        }
        if stim.len() > first {
            specs.push(ClassSpec {
                name: cname,
                first,
                count: stim.len() - first,
            });
        }
    }
    let tables: Vec<(TableSpec, Vec<Vec<u64>>)> = u
        .tables()
        .into_iter()
        .map(|(tname, fields, rows)| {
            let spec = FileSpec::layout(format!("{name}.{tname}.hex"), &fields);
            (
                TableSpec {
                    name: tname.to_string(),
                    spec,
                    count: rows.len(),
                },
                rows,
            )
        })
        .collect();
    let manifest = Manifest {
        unit: name.to_string(),
        name: u.tag(),
        version: crate::tool_version(),
        params: u.params_json(),
        seed,
        count: stim.len(),
        bound_lsb: u.bound_lsb(),
        bound_formula: u.bound_formula(),
        classes: specs,
        stim: stim_spec,
        expect: expect_spec,
        coverage: coverage
            .into_iter()
            .filter(|(_, c)| !c.is_empty())
            .collect(),
        tables: tables.iter().map(|t| t.0.clone()).collect(),
        latency: None,
    };
    Ok(VectorSet {
        manifest,
        stim,
        expect,
        tables: tables.into_iter().map(|t| t.1).collect(),
    })
}

/// Check the TEMPLATE's slice index width (1..=12).
pub fn checked_slice_bits(n: u32) -> Result<u32, ParamError> {
    ParamError::check("slice_bits", n as i64, 1, 12)?;
    Ok(n)
}
