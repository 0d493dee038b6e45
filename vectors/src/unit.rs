//! Vector sets for the units other than TRILIN, through one interface.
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
use std::collections::BTreeMap;

/// Largest input space (bits) enumerated as the `exhaustive` class.
pub const EXHAUSTIVE_MAX_BITS: u32 = 20;

/// A table a unit's Verilog loads: name, entry fields, entries (field values).
pub type Table = (&'static str, Vec<PortField>, Vec<Vec<u64>>);

/// A unit as the vector tools see it.
pub trait UnitModel {
    /// Unit name (`abc6`, …), also the Verilog module and file stem.
    fn name(&self) -> &'static str;
    /// Set name with the parameters, e.g. `abc6_s20_g4`.
    fn tag(&self) -> String;
    /// Parameters for the manifest.
    fn params_json(&self) -> serde_json::Value;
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

fn two(width: u32, v: i64) -> u64 {
    (v as u64) & mask(width)
}

fn quant_code(q: Quant) -> i64 {
    q.code() as i64
}

/// ABC units: `abc6`, `abc26`, `abc10`.
#[derive(Debug, Clone, Copy)]
pub struct AbcUnit {
    /// Which neighbourhood: 6, 26 or 10.
    pub n: u32,
    /// The unit.
    pub abc: Abc,
}

impl AbcUnit {
    /// Build one of the three ABC units.
    pub fn new(n: u32, p: AbcParams) -> Result<AbcUnit, ParamError> {
        if ![6, 10, 26].contains(&n) {
            return Err(ParamError::range("neighbourhood", n as i64, 6, 26));
        }
        Ok(AbcUnit {
            n,
            abc: Abc::new(p)?,
        })
    }

    fn out_bits(&self) -> u32 {
        self.abc.params().sample_bits + if self.n == 26 { 5 } else { 1 }
    }
}

/// Names of the 26 neighbours: `p<i><j><k>` with digits 0..2 for offsets −1..1.
pub fn abc26_names() -> Vec<&'static str> {
    const ALL: [&str; 27] = [
        "p000", "p100", "p200", "p010", "p110", "p210", "p020", "p120", "p220", "p001", "p101",
        "p201", "p011", "p111", "p211", "p021", "p121", "p221", "p002", "p102", "p202", "p012",
        "p112", "p212", "p022", "p122", "p222",
    ];
    ALL.iter()
        .enumerate()
        .filter(|(k, _)| *k != 13)
        .map(|(_, n)| *n)
        .collect()
}

impl UnitModel for AbcUnit {
    fn name(&self) -> &'static str {
        match self.n {
            6 => "abc6",
            26 => "abc26",
            _ => "abc10",
        }
    }
    fn tag(&self) -> String {
        let p = self.abc.params();
        let q = match p.quant {
            Quant::Trunc => "tr",
            Quant::TowardZero => "tz",
            Quant::HalfUp => "hu",
            Quant::HalfEven => "he",
        };
        if self.n == 10 {
            format!(
                "abc10_s{}_g{}_w{}_{q}",
                p.sample_bits, p.sample_frac, p.weight_bits
            )
        } else {
            format!("{}_s{}_g{}", self.name(), p.sample_bits, p.sample_frac)
        }
    }
    fn params_json(&self) -> serde_json::Value {
        let p = self.abc.params();
        serde_json::json!({"sample_bits": p.sample_bits, "sample_frac": p.sample_frac, "weight_bits": p.weight_bits, "quant": p.quant.name()})
    }
    fn verilog_params(&self) -> Vec<(String, i64)> {
        let p = self.abc.params();
        let mut v = vec![("S".to_string(), p.sample_bits as i64)];
        if self.n == 10 {
            v.push(("W".to_string(), p.weight_bits as i64));
            v.push(("Q".to_string(), quant_code(p.quant)));
        }
        v
    }
    fn verilog_deps(&self) -> Vec<&'static str> {
        if self.n == 10 {
            vec!["c3_lerp.v", "c3_round.v"]
        } else {
            vec![]
        }
    }
    fn inputs(&self) -> Vec<PortField> {
        let p = self.abc.params();
        let s = |name| PortField {
            name,
            width: p.sample_bits,
            signed: false,
            frac_bits: p.sample_frac,
        };
        let w = |name| PortField {
            name,
            width: p.weight_bits,
            signed: false,
            frac_bits: p.weight_bits,
        };
        match self.n {
            6 => ["um", "up", "vm", "vp", "rm", "rp"]
                .into_iter()
                .map(s)
                .collect(),
            26 => abc26_names().into_iter().map(s).collect(),
            _ => {
                let mut v: Vec<PortField> = [
                    "rm", "rp", "um0", "um1", "up0", "up1", "vm0", "vm1", "vp0", "vp1",
                ]
                .into_iter()
                .map(s)
                .collect();
                v.push(w("wu"));
                v.push(w("wv"));
                v
            }
        }
    }
    fn outputs(&self) -> Vec<PortField> {
        let frac = self.abc.out_frac(self.n == 26);
        let width = self.out_bits();
        ["du", "dv", "dr"]
            .into_iter()
            .map(|name| PortField {
                name,
                width,
                signed: true,
                frac_bits: frac,
            })
            .collect()
    }
    fn eval(&self, x: &[u64]) -> Vec<u64> {
        let v: Vec<u32> = x.iter().map(|&a| a as u32).collect();
        let o = match self.n {
            6 => self.abc.eval6(&Abc6In {
                um: v[0],
                up: v[1],
                vm: v[2],
                vp: v[3],
                rm: v[4],
                rp: v[5],
            }),
            26 => {
                let mut p = [0u32; 27];
                let mut k = 0;
                for (n, slot) in p.iter_mut().enumerate() {
                    if n != 13 {
                        *slot = v[k];
                        k += 1;
                    }
                }
                self.abc.eval26(&Abc26In { p })
            }
            _ => self.abc.eval10(&Abc10In {
                rm: v[0],
                rp: v[1],
                um: [v[2], v[3]],
                up: [v[4], v[5]],
                vm: [v[6], v[7]],
                vp: [v[8], v[9]],
                wu: v[10],
                wv: v[11],
            }),
        };
        let w = self.out_bits();
        vec![two(w, o.du), two(w, o.dv), two(w, o.dr)]
    }
    fn bound_lsb(&self) -> BTreeMap<String, f64> {
        let b = if self.n == 10 {
            self.abc.bound10_lsb()
        } else {
            0.0
        };
        BTreeMap::from([("du".into(), b), ("dv".into(), b), ("dr".into(), 0.0)])
    }
    fn rounding_events(&self, x: &[u64]) -> Vec<(&'static str, QuantEvent)> {
        if self.n != 10 {
            return Vec::new();
        }
        let v: Vec<u32> = x.iter().map(|&a| a as u32).collect();
        let ev = |a: usize, w: u32| self.abc.resample_event([v[a], v[a + 1]], w).1;
        vec![
            ("lerp_u", ev(2, v[10])),
            ("lerp_u", ev(4, v[10])),
            ("lerp_v", ev(6, v[11])),
            ("lerp_v", ev(8, v[11])),
        ]
    }
    fn bound_formula(&self) -> String {
        if self.n == 10 {
            "du, dv: H - L of the rounding interval of quant with W dropped bits; dr: 0 (exact)"
                .into()
        } else {
            "0 (exact)".into()
        }
    }
}

/// One Eq. 1 compositing node of the RPC.
#[derive(Debug, Clone, Copy)]
pub struct RpcNodeUnit {
    /// A: fraction bits (1.0 = 2^A), 1..=15.
    pub alpha_bits: u32,
    /// Rounding of the node.
    pub quant: Quant,
}

impl RpcNodeUnit {
    /// Build the unit.
    pub fn new(alpha_bits: u32, quant: Quant) -> Result<RpcNodeUnit, ParamError> {
        ParamError::check("alpha_bits", alpha_bits as i64, 1, 15)?;
        Ok(RpcNodeUnit { alpha_bits, quant })
    }
    fn sample(&self, r: &mut SplitMix64) -> [u64; 4] {
        let one = 1u64 << self.alpha_bits;
        let a = if r.chance(1, 4) {
            r.pick(&[0, 1, one - 1, one])
        } else {
            r.below(one + 1)
        };
        let c = |r: &mut SplitMix64| {
            if r.chance(1, 4) {
                r.pick(&[0, a])
            } else {
                r.below(a + 1)
            }
        };
        [a, c(r), c(r), c(r)]
    }
}

impl UnitModel for RpcNodeUnit {
    fn name(&self) -> &'static str {
        "rpc_node"
    }
    fn tag(&self) -> String {
        format!(
            "rpc_node_a{}_{}",
            self.alpha_bits,
            self.quant.name().replace('-', "")
        )
    }
    fn params_json(&self) -> serde_json::Value {
        serde_json::json!({"alpha_bits": self.alpha_bits, "quant": self.quant.name()})
    }
    fn verilog_params(&self) -> Vec<(String, i64)> {
        vec![
            ("A".into(), self.alpha_bits as i64),
            ("Q".into(), quant_code(self.quant)),
        ]
    }
    fn verilog_deps(&self) -> Vec<&'static str> {
        vec!["c3_round.v"]
    }
    fn inputs(&self) -> Vec<PortField> {
        let f = |name| PortField {
            name,
            width: self.alpha_bits + 1,
            signed: false,
            frac_bits: self.alpha_bits,
        };
        ["la", "lr", "lg", "lb", "ra", "rr", "rg", "rb"]
            .into_iter()
            .map(f)
            .collect()
    }
    fn outputs(&self) -> Vec<PortField> {
        rgba_fields(self.alpha_bits)
    }
    fn eval(&self, x: &[u64]) -> Vec<u64> {
        let l = [x[0] as u32, x[1] as u32, x[2] as u32, x[3] as u32];
        let r = [x[4] as u32, x[5] as u32, x[6] as u32, x[7] as u32];
        composite_node(l, r, self.alpha_bits, self.quant)
            .iter()
            .map(|&v| v as u64)
            .collect()
    }
    fn bound_lsb(&self) -> BTreeMap<String, f64> {
        let (l, h) = self.quant.error_interval_lsb(self.alpha_bits);
        let b = h.max(-l);
        ["a", "r", "g", "b"]
            .into_iter()
            .map(|k| (k.to_string(), b))
            .collect()
    }
    fn bound_formula(&self) -> String {
        "max(H, -L) of the rounding interval of quant with A dropped bits (one rounding of t*C_R/2^A)".into()
    }
    fn rounding_events(&self, x: &[u64]) -> Vec<(&'static str, QuantEvent)> {
        let t = (1i64 << self.alpha_bits) - x[0] as i64;
        (0..4)
            .map(|k| {
                (
                    "node",
                    shift_round(t * x[4 + k] as i64, self.alpha_bits, self.quant).1,
                )
            })
            .collect()
    }
    fn valid(&self, x: &[u64]) -> bool {
        let one = 1u64 << self.alpha_bits;
        x[0] <= one
            && x[4] <= one
            && x[1..4].iter().all(|&c| c <= x[0])
            && x[5..8].iter().all(|&c| c <= x[4])
    }
    fn corner(&self) -> Vec<Vec<u64>> {
        let one = 1u64 << self.alpha_bits;
        let h = one / 2;
        let picks = [
            [0, 0, 0, 0],
            [one, one, one, one],
            [one, 0, h, one],
            [h, h, 0, 1],
            [1, 1, 0, 0],
            [one - 1, one - 1, h, 0],
        ];
        let mut v = Vec::new();
        for l in picks {
            for r in picks {
                v.push([l, r].concat());
            }
        }
        // Ties: t·c ≡ 2^(A−1) (mod 2^A), e.g. t = 2^A − α_L = 1, c odd… t = half, c = 1.
        if self.alpha_bits >= 1 {
            v.push(vec![one - h, 0, 0, 0, 1, 1, 1, 1]);
            v.push(vec![one - h, one - h, 0, 1, 3, 3, 1, 2]);
        }
        v.retain(|x| self.valid(x));
        v
    }
    fn random(&self, r: &mut SplitMix64) -> Vec<u64> {
        let (a, b) = (self.sample(r), self.sample(r));
        [a, b].concat()
    }
}

/// CFB_ADDR: skewed memory module and address.
#[derive(Debug, Clone, Copy)]
pub struct CfbUnit {
    /// The unit.
    pub cfb: CfbAddr,
}

impl UnitModel for CfbUnit {
    fn name(&self) -> &'static str {
        "cfb_addr"
    }
    fn tag(&self) -> String {
        format!("cfb_addr_n{}", self.cfb.n())
    }
    fn params_json(&self) -> serde_json::Value {
        serde_json::json!({"n": self.cfb.n()})
    }
    fn verilog_params(&self) -> Vec<(String, i64)> {
        vec![
            ("NMOD".into(), self.cfb.n() as i64),
            ("B".into(), self.cfb.coord_bits() as i64),
        ]
    }
    fn verilog_deps(&self) -> Vec<&'static str> {
        vec![]
    }
    fn inputs(&self) -> Vec<PortField> {
        let b = self.cfb.coord_bits();
        ["x", "y", "z"]
            .into_iter()
            .map(|name| PortField {
                name,
                width: b,
                signed: false,
                frac_bits: 0,
            })
            .collect()
    }
    fn outputs(&self) -> Vec<PortField> {
        let b = self.cfb.coord_bits();
        vec![
            PortField {
                name: "bank",
                width: b,
                signed: false,
                frac_bits: 0,
            },
            PortField {
                name: "address",
                width: 2 * b,
                signed: false,
                frac_bits: 0,
            },
        ]
    }
    fn eval(&self, x: &[u64]) -> Vec<u64> {
        let (k, a) = self.cfb.eval(x[0] as u32, x[1] as u32, x[2] as u32);
        vec![k as u64, a as u64]
    }
    fn bound_lsb(&self) -> BTreeMap<String, f64> {
        BTreeMap::from([("bank".into(), 0.0), ("address".into(), 0.0)])
    }
    fn bound_formula(&self) -> String {
        "0 (exact integer unit)".into()
    }
    fn valid(&self, x: &[u64]) -> bool {
        x.iter().all(|&c| c < self.cfb.n() as u64)
    }
    fn corner(&self) -> Vec<Vec<u64>> {
        let n = self.cfb.n() as u64;
        let vals = [0, 1, n / 2, n - 2, n - 1];
        let mut v = Vec::new();
        for &a in &vals {
            for &b in &vals {
                for &c in &vals {
                    v.push(vec![a, b, c]);
                }
            }
        }
        v.retain(|x| self.valid(x));
        v
    }
    fn random(&self, r: &mut SplitMix64) -> Vec<u64> {
        let n = self.cfb.n() as u64;
        (0..3)
            .map(|_| {
                if r.chance(1, 4) {
                    r.pick(&[0, n - 1])
                } else {
                    r.below(n)
                }
            })
            .collect()
    }
}

/// RPC_TREE: a whole compositing tree of `leaves` Eq. 1 nodes' inputs.
#[derive(Debug, Clone, Copy)]
pub struct RpcTreeUnit {
    /// The node.
    pub node: RpcNodeUnit,
    /// Leaves, a power of two 2..=32.
    pub leaves: u32,
    /// Add every internal node (tree levels 1 .. log2(n) − 1) as expect
    /// fields `v{level}_{node}{a,r,g,b}`, driven by the module's `levels`
    /// port: a mismatch names the level that went wrong.
    pub internal: bool,
}

/// Names of the internal-node fields of trees up to 32 leaves:
/// `v{level}_{node}{a,r,g,b}`, level 1 (just above the leaves) first.
fn internal_names() -> &'static [Vec<[String; 4]>] {
    static NAMES: std::sync::OnceLock<Vec<Vec<[String; 4]>>> = std::sync::OnceLock::new();
    NAMES.get_or_init(|| {
        (0..=5)
            .map(|l| {
                (0..(32usize >> l))
                    .map(|k| ["a", "r", "g", "b"].map(|c| format!("v{l}_{k}{c}")))
                    .collect()
            })
            .collect()
    })
}

const LEAF_FIELDS: [[&str; 4]; 32] = {
    const fn leaf(i: usize) -> [&'static str; 4] {
        const A: [&str; 32] = [
            "l0a", "l1a", "l2a", "l3a", "l4a", "l5a", "l6a", "l7a", "l8a", "l9a", "l10a", "l11a",
            "l12a", "l13a", "l14a", "l15a", "l16a", "l17a", "l18a", "l19a", "l20a", "l21a", "l22a",
            "l23a", "l24a", "l25a", "l26a", "l27a", "l28a", "l29a", "l30a", "l31a",
        ];
        const R: [&str; 32] = [
            "l0r", "l1r", "l2r", "l3r", "l4r", "l5r", "l6r", "l7r", "l8r", "l9r", "l10r", "l11r",
            "l12r", "l13r", "l14r", "l15r", "l16r", "l17r", "l18r", "l19r", "l20r", "l21r", "l22r",
            "l23r", "l24r", "l25r", "l26r", "l27r", "l28r", "l29r", "l30r", "l31r",
        ];
        const G: [&str; 32] = [
            "l0g", "l1g", "l2g", "l3g", "l4g", "l5g", "l6g", "l7g", "l8g", "l9g", "l10g", "l11g",
            "l12g", "l13g", "l14g", "l15g", "l16g", "l17g", "l18g", "l19g", "l20g", "l21g", "l22g",
            "l23g", "l24g", "l25g", "l26g", "l27g", "l28g", "l29g", "l30g", "l31g",
        ];
        const B: [&str; 32] = [
            "l0b", "l1b", "l2b", "l3b", "l4b", "l5b", "l6b", "l7b", "l8b", "l9b", "l10b", "l11b",
            "l12b", "l13b", "l14b", "l15b", "l16b", "l17b", "l18b", "l19b", "l20b", "l21b", "l22b",
            "l23b", "l24b", "l25b", "l26b", "l27b", "l28b", "l29b", "l30b", "l31b",
        ];
        [A[i], R[i], G[i], B[i]]
    }
    let mut t = [[""; 4]; 32];
    let mut i = 0;
    while i < 32 {
        t[i] = leaf(i);
        i += 1;
    }
    t
};

impl RpcTreeUnit {
    /// Build the unit.
    pub fn new(alpha_bits: u32, quant: Quant, leaves: u32) -> Result<RpcTreeUnit, ParamError> {
        if !(2..=32).contains(&leaves) || !leaves.is_power_of_two() {
            return Err(ParamError::OutOfRange {
                name: "leaves",
                value: leaves as i64,
                min: 2,
                max: 32,
                why: "; a power of two".into(),
            });
        }
        Ok(RpcTreeUnit {
            node: RpcNodeUnit::new(alpha_bits, quant)?,
            leaves,
            internal: false,
        })
    }

    /// The same unit with its internal nodes as expect fields.
    pub fn with_internal(mut self, internal: bool) -> RpcTreeUnit {
        self.internal = internal;
        self
    }

    /// Tree levels with internal nodes: `1 .. log2(n)`.
    fn internal_levels(&self) -> std::ops::Range<usize> {
        1..self.leaves.trailing_zeros() as usize
    }

    /// Every level of the tree, leaves first, root last.
    fn levels(&self, x: &[u64]) -> Vec<Vec<[u32; 4]>> {
        let mut lv = vec![x
            .chunks_exact(4)
            .map(|c| [c[0] as u32, c[1] as u32, c[2] as u32, c[3] as u32])
            .collect::<Vec<_>>()];
        while lv.last().map(|l| l.len()).unwrap_or(0) > 1 {
            let prev = lv.last().expect("non-empty");
            let next = prev
                .chunks_exact(2)
                .map(|p| composite_node(p[0], p[1], self.node.alpha_bits, self.node.quant))
                .collect();
            lv.push(next);
        }
        lv
    }
}

impl UnitModel for RpcTreeUnit {
    fn name(&self) -> &'static str {
        "rpc_tree"
    }
    fn tag(&self) -> String {
        format!(
            "rpc_tree_n{}_a{}_{}{}",
            self.leaves,
            self.node.alpha_bits,
            self.node.quant.name().replace('-', ""),
            if self.internal { "_int" } else { "" }
        )
    }
    fn params_json(&self) -> serde_json::Value {
        serde_json::json!({"alpha_bits": self.node.alpha_bits, "quant": self.node.quant.name(), "leaves": self.leaves, "internal": self.internal})
    }
    fn out_bus_ports(&self) -> Vec<(&'static str, u32, Vec<String>)> {
        let e = self.node.alpha_bits + 1;
        let n = self.leaves;
        let width = if n > 2 { (n - 2) * 4 * e } else { 1 };
        let fields = if self.internal {
            self.internal_levels()
                .flat_map(|l| {
                    internal_names()[l][..(n as usize >> l)]
                        .iter()
                        .flatten()
                        .cloned()
                })
                .collect()
        } else {
            Vec::new()
        };
        vec![("levels", width, fields)]
    }
    fn verilog_params(&self) -> Vec<(String, i64)> {
        let mut v = self.node.verilog_params();
        v.push(("N".into(), self.leaves as i64));
        v
    }
    fn verilog_deps(&self) -> Vec<&'static str> {
        vec!["rpc_node.v", "c3_round.v"]
    }
    fn inputs(&self) -> Vec<PortField> {
        let w = self.node.alpha_bits + 1;
        (0..self.leaves as usize)
            .flat_map(|i| {
                LEAF_FIELDS[i].map(|name| PortField {
                    name,
                    width: w,
                    signed: false,
                    frac_bits: w - 1,
                })
            })
            .collect()
    }
    fn outputs(&self) -> Vec<PortField> {
        let mut v = self.node.outputs();
        if self.internal {
            let w = self.node.alpha_bits + 1;
            for l in self.internal_levels() {
                for k in 0..(self.leaves as usize >> l) {
                    for name in &internal_names()[l][k] {
                        v.push(PortField {
                            name: name.as_str(),
                            width: w,
                            signed: false,
                            frac_bits: w - 1,
                        });
                    }
                }
            }
        }
        v
    }
    fn eval(&self, x: &[u64]) -> Vec<u64> {
        if self.internal {
            let lv = self.levels(x);
            let mut out: Vec<u64> = lv.last().expect("root")[0]
                .iter()
                .map(|&v| v as u64)
                .collect();
            for l in self.internal_levels() {
                out.extend(lv[l].iter().flatten().map(|&v| v as u64));
            }
            return out;
        }
        let mut leaves: Vec<[u32; 4]> = x
            .chunks_exact(4)
            .map(|c| [c[0] as u32, c[1] as u32, c[2] as u32, c[3] as u32])
            .collect();
        let mut ops = cube3_rtl::rpc::TreeOps::default();
        let root = cube3_rtl::rpc::composite_tree(
            &mut leaves,
            self.node.alpha_bits,
            self.node.quant,
            false,
            &mut ops,
        );
        root.iter().map(|&v| v as u64).collect()
    }
    fn bound_lsb(&self) -> BTreeMap<String, f64> {
        // docs: |α| ≤ (n − 1)·m, |C| ≤ D·2^(D−1)·m for n = 2^D leaves.
        let m = self.node.bound_lsb()["a"];
        let n = self.leaves as f64;
        let d = n.log2();
        let mut b = BTreeMap::from([("a".to_string(), (n - 1.0) * m)]);
        for k in ["r", "g", "b"] {
            b.insert(k.into(), d * (d - 1.0).exp2() * m);
        }
        if self.internal {
            // A level-l node is the root of a 2^l-leaf subtree.
            for l in self.internal_levels() {
                let lf = l as f64;
                for k in 0..(self.leaves as usize >> l) {
                    let f = &internal_names()[l][k];
                    b.insert(f[0].clone(), (lf.exp2() - 1.0) * m);
                    for name in &f[1..] {
                        b.insert(name.clone(), lf * (lf - 1.0).exp2() * m);
                    }
                }
            }
        }
        b
    }
    fn bound_formula(&self) -> String {
        "a: (n-1)*m, r/g/b: D*2^(D-1)*m for n = 2^D leaves, m = one node's rounding (cube3_rtl::rpc)".into()
    }
    fn rounding_events(&self, x: &[u64]) -> Vec<(&'static str, QuantEvent)> {
        // Every node's four roundings, staged by tree level (level 1 combines leaves).
        const LEVELS: [&str; 5] = ["level1", "level2", "level3", "level4", "level5"];
        let mut level: Vec<[u32; 4]> = x
            .chunks_exact(4)
            .map(|c| [c[0] as u32, c[1] as u32, c[2] as u32, c[3] as u32])
            .collect();
        let mut out = Vec::new();
        let mut d = 0;
        while level.len() > 1 {
            let mut next = Vec::with_capacity(level.len() / 2);
            for pair in level.chunks_exact(2) {
                let ops: Vec<u64> = pair[0].iter().chain(&pair[1]).map(|&v| v as u64).collect();
                out.extend(
                    self.node
                        .rounding_events(&ops)
                        .into_iter()
                        .map(|(_, e)| (LEVELS[d.min(4)], e)),
                );
                next.push(composite_node(
                    pair[0],
                    pair[1],
                    self.node.alpha_bits,
                    self.node.quant,
                ));
            }
            level = next;
            d += 1;
        }
        out
    }
    fn valid(&self, x: &[u64]) -> bool {
        x.len().is_multiple_of(8) && x.chunks_exact(8).all(|c| self.node.valid(c))
    }
    fn corner(&self) -> Vec<Vec<u64>> {
        let one = 1u64 << self.node.alpha_bits;
        let n = self.leaves as usize;
        let transparent = [0, 0, 0, 0];
        let opaque = [one, one, 0, one / 2];
        let half = [one / 2, one / 4, one / 2, 0];
        let mut v = vec![
            transparent.repeat(n),
            opaque.repeat(n),
            half.repeat(n),
            [opaque, transparent].concat().repeat(n / 2),
            [transparent, half].concat().repeat(n / 2),
        ];
        // One visible leaf at each position.
        for i in 0..n {
            let mut x = transparent.repeat(n);
            x[4 * i..4 * i + 4].copy_from_slice(&half);
            v.push(x);
        }
        v
    }
    fn random(&self, r: &mut SplitMix64) -> Vec<u64> {
        (0..self.leaves)
            .flat_map(|_| {
                if r.chance(1, 3) {
                    vec![0, 0, 0, 0]
                } else {
                    self.node.random(r)[..4].to_vec()
                }
            })
            .collect()
    }
    fn bus_ports(&self) -> Vec<(&'static str, Vec<String>)> {
        vec![(
            "leaves",
            self.inputs().iter().map(|f| f.name.to_string()).collect(),
        )]
    }
}

/// TEMPLATE: one step of the discrete-ray template.
#[derive(Debug, Clone, Copy)]
pub struct TemplateUnitModel {
    /// The unit.
    pub unit: TemplateUnit,
    /// N: slice index bits (slices `0..2^N`).
    pub slice_bits: u32,
}

impl UnitModel for TemplateUnitModel {
    fn name(&self) -> &'static str {
        "template"
    }
    fn tag(&self) -> String {
        let p = self.unit.params();
        format!(
            "template_s{}_w{}_n{}",
            p.shear_bits, p.weight_bits, self.slice_bits
        )
    }
    fn params_json(&self) -> serde_json::Value {
        let p = self.unit.params();
        serde_json::json!({"shear_bits": p.shear_bits, "weight_bits": p.weight_bits, "slice_bits": self.slice_bits})
    }
    fn verilog_params(&self) -> Vec<(String, i64)> {
        let p = self.unit.params();
        vec![
            ("S".into(), p.shear_bits as i64),
            ("W".into(), p.weight_bits as i64),
            ("N".into(), self.slice_bits as i64),
        ]
    }
    fn verilog_deps(&self) -> Vec<&'static str> {
        vec![]
    }
    fn inputs(&self) -> Vec<PortField> {
        let p = self.unit.params();
        vec![
            PortField {
                name: "dx",
                width: p.shear_bits + 1,
                signed: false,
                frac_bits: p.shear_bits,
            },
            PortField {
                name: "dy",
                width: p.shear_bits + 1,
                signed: false,
                frac_bits: p.shear_bits,
            },
            PortField {
                name: "o_req",
                width: p.weight_bits,
                signed: false,
                frac_bits: p.weight_bits,
            },
            PortField {
                name: "s",
                width: self.slice_bits,
                signed: false,
                frac_bits: 0,
            },
        ]
    }
    fn outputs(&self) -> Vec<PortField> {
        let p = self.unit.params();
        let n = self.slice_bits + 1;
        vec![
            PortField {
                name: "x",
                width: n,
                signed: false,
                frac_bits: 0,
            },
            PortField {
                name: "y",
                width: n,
                signed: false,
                frac_bits: 0,
            },
            PortField {
                name: "wx",
                width: p.weight_bits,
                signed: false,
                frac_bits: p.weight_bits,
            },
            PortField {
                name: "wy",
                width: p.weight_bits,
                signed: false,
                frac_bits: p.weight_bits,
            },
            PortField {
                name: "o",
                width: p.weight_bits,
                signed: false,
                frac_bits: p.weight_bits,
            },
        ]
    }
    fn eval(&self, x: &[u64]) -> Vec<u64> {
        let s = x[3] as usize;
        let t = self.unit.eval(x[0] as u32, x[1] as u32, x[2] as u32, s);
        let st = t.steps[s];
        vec![
            st.x as u64,
            st.y as u64,
            st.wx as u64,
            st.wy as u64,
            t.offset as u64,
        ]
    }
    fn bound_lsb(&self) -> BTreeMap<String, f64> {
        ["x", "y", "wx", "wy", "o"]
            .into_iter()
            .map(|k| (k.to_string(), 0.0))
            .collect()
    }
    fn bound_formula(&self) -> String {
        "0 against the fixed-point DDA; against the f64 template the position error is (s+1)*2^-(S+1) + 2^-W voxels (cube3_rtl::template)".into()
    }
    fn valid(&self, x: &[u64]) -> bool {
        let one = 1u64 << self.unit.params().shear_bits;
        x[0] <= one && x[1] <= one
    }
    fn corner(&self) -> Vec<Vec<u64>> {
        let p = self.unit.params();
        let one = 1u64 << p.shear_bits;
        let wmax = mask(p.weight_bits);
        let smax = mask(self.slice_bits);
        let mut v = Vec::new();
        for &dx in &[0, 1, one / 2, one - 1, one] {
            for &dy in &[0, one / 3, one] {
                for &o in &[0, 1, wmax / 2, wmax] {
                    for &s in &[0, 1, smax / 2, smax] {
                        v.push(vec![dx, dy, o, s]);
                    }
                }
            }
        }
        v
    }
    fn random(&self, r: &mut SplitMix64) -> Vec<u64> {
        let p = self.unit.params();
        let one = 1u64 << p.shear_bits;
        let d = |r: &mut SplitMix64| {
            if r.chance(1, 4) {
                r.pick(&[0, one, one - 1])
            } else {
                r.below(one + 1)
            }
        };
        vec![
            d(r),
            d(r),
            biased(r, p.weight_bits),
            biased(r, self.slice_bits),
        ]
    }
}

/// CLASSIFY: the opacity / colour LUT, filled from the paper's §6.1
/// transfer function for data of `2^(S−G)` levels (white).
#[derive(Debug, Clone)]
pub struct ClassifyUnit {
    /// The unit with its table.
    pub classify: Classify,
    /// Where the table came from (`paper`, or the scene it was captured from).
    pub transfer: String,
}

impl ClassifyUnit {
    /// Build with the paper's transfer function.
    pub fn new(p: ClassifyParams) -> Result<ClassifyUnit, ParamError> {
        ParamError::check(
            "sample_frac",
            p.sample_frac as i64,
            0,
            p.sample_bits as i64 - 1,
        )?;
        let max = ((1u64 << (p.sample_bits - p.sample_frac)) - 1) as f64;
        let tf = cube3_core::scene::Transfer::paper(max);
        let tf2 = tf.clone();
        Ok(ClassifyUnit {
            classify: Classify::new(p, move |d| tf.alpha(d), move |d| tf2.rgb(d))?,
            transfer: "paper".into(),
        })
    }

    /// A unit with a given table (a scene's), labelled `transfer`.
    pub fn with_table(classify: Classify, transfer: String) -> ClassifyUnit {
        ClassifyUnit { classify, transfer }
    }
}

impl UnitModel for ClassifyUnit {
    fn name(&self) -> &'static str {
        "classify"
    }
    fn tag(&self) -> String {
        let p = self.classify.params();
        format!(
            "classify_s{}_g{}_l{}_a{}",
            p.sample_bits, p.sample_frac, p.lut_bits, p.alpha_bits
        )
    }
    fn params_json(&self) -> serde_json::Value {
        let p = self.classify.params();
        serde_json::json!({"sample_bits": p.sample_bits, "sample_frac": p.sample_frac, "lut_bits": p.lut_bits, "alpha_bits": p.alpha_bits, "transfer": self.transfer})
    }
    fn verilog_params(&self) -> Vec<(String, i64)> {
        let p = self.classify.params();
        vec![
            ("S".into(), p.sample_bits as i64),
            ("L".into(), p.lut_bits as i64),
            ("A".into(), p.alpha_bits as i64),
        ]
    }
    fn verilog_deps(&self) -> Vec<&'static str> {
        vec![]
    }
    fn inputs(&self) -> Vec<PortField> {
        let p = self.classify.params();
        vec![PortField {
            name: "sample",
            width: p.sample_bits,
            signed: false,
            frac_bits: p.sample_frac,
        }]
    }
    fn outputs(&self) -> Vec<PortField> {
        rgba_fields(self.classify.params().alpha_bits)
    }
    fn eval(&self, x: &[u64]) -> Vec<u64> {
        self.classify
            .eval(x[0] as u32)
            .iter()
            .map(|&v| v as u64)
            .collect()
    }
    fn bound_lsb(&self) -> BTreeMap<String, f64> {
        ["a", "r", "g", "b"]
            .into_iter()
            .map(|k| (k.to_string(), 0.0))
            .collect()
    }
    fn bound_formula(&self) -> String {
        "0 against the table; the table against the f64 transfer function: slope * 2^(S-G-L) + 2^-(A+1) (cube3_rtl::classify)".into()
    }
    fn tables(&self) -> Vec<Table> {
        let rows = self
            .classify
            .table()
            .iter()
            .map(|e| e.iter().map(|&v| v as u64).collect())
            .collect();
        vec![("lut", self.outputs(), rows)]
    }
}

/// SHADE with its per-view constants (transform, light, half-way vector,
/// coefficients) as input ports, so that vectors cover any view; the
/// specular exponent is a parameter of the set (its table is loaded).
pub struct ShadeUnit {
    /// The unit.
    pub shade: Shade,
    /// Specular exponent of the set's table.
    pub shininess: u32,
}

/// A SHADE stimulus split into `d`, leaf, `T`, `L`, `H`, `k`.
type ShadeFields = (
    [i64; 3],
    [u32; 4],
    [[i64; 3]; 3],
    [i64; 3],
    [i64; 3],
    [u32; 3],
);

const SHADE_T: [&str; 9] = [
    "t00", "t01", "t02", "t10", "t11", "t12", "t20", "t21", "t22",
];
const SHADE_LH: [&str; 6] = ["l0", "l1", "l2", "h0", "h1", "h2"];

impl ShadeUnit {
    /// Build; `shininess` 1..=128.
    pub fn new(p: ShadeParams, shininess: u32) -> Result<ShadeUnit, ParamError> {
        ParamError::check("shininess", shininess as i64, 1, 128)?;
        Ok(ShadeUnit {
            shade: Shade::new(p)?,
            shininess,
        })
    }

    fn sext(v: u64, w: u32) -> i64 {
        let v = v & mask(w);
        if w < 64 && v >> (w - 1) & 1 == 1 {
            v as i64 - (1i64 << w)
        } else {
            v as i64
        }
    }

    /// Field layout: `du dv dr ia ir ig ib t00..t22 l0 l1 l2 h0 h1 h2 ka kd ks`.
    fn split(&self, x: &[u64]) -> ShadeFields {
        let p = self.shade.params();
        let d = [0, 1, 2].map(|k| Self::sext(x[k], p.in_bits));
        let leaf = [3, 4, 5, 6].map(|k| x[k] as u32);
        let tw = p.coef_frac + 2;
        let t = [0, 1, 2].map(|r| [0, 1, 2].map(|c| Self::sext(x[7 + 3 * r + c], tw)));
        let lw = p.light_frac + 2;
        let l = [0, 1, 2].map(|k| Self::sext(x[16 + k], lw));
        let h = [0, 1, 2].map(|k| Self::sext(x[19 + k], lw));
        let k = [22, 23, 24].map(|i| x[i] as u32);
        (d, leaf, t, l, h, k)
    }

    fn view(&self, x: &[u64]) -> (cube3_rtl::shade::ShadeView, [i64; 3], [u32; 4]) {
        let (d, leaf, t, l, h, k) = self.split(x);
        let sv = self
            .shade
            .view_raw(t, l, h, k, self.shininess)
            .expect("shininess checked at construction");
        (sv, d, leaf)
    }

    /// The stimulus fields of one evaluation, in port order.
    pub fn pack(&self, d: [i64; 3], leaf: [u32; 4], sv: &cube3_rtl::shade::ShadeView) -> Vec<u64> {
        let p = self.shade.params();
        let mut v: Vec<u64> = d.iter().map(|&x| x as u64 & mask(p.in_bits)).collect();
        v.extend(leaf.iter().map(|&x| x as u64));
        let tw = p.coef_frac + 2;
        v.extend(sv.t.iter().flatten().map(|&c| c as u64 & mask(tw)));
        let lw = p.light_frac + 2;
        v.extend(sv.l.iter().chain(&sv.h).map(|&c| c as u64 & mask(lw)));
        v.extend(sv.k.iter().map(|&c| c as u64));
        v
    }
}

impl UnitModel for ShadeUnit {
    fn name(&self) -> &'static str {
        "shade"
    }
    fn tag(&self) -> String {
        let p = self.shade.params();
        format!(
            "shade_i{}_f{}_a{}_r{}_n{}",
            p.in_bits, p.in_frac, p.alpha_bits, p.rsqrt_bits, self.shininess
        )
    }
    fn params_json(&self) -> serde_json::Value {
        let p = self.shade.params();
        serde_json::json!({"in_bits": p.in_bits, "in_frac": p.in_frac, "coef_frac": p.coef_frac, "grad_frac": p.grad_frac, "light_frac": p.light_frac, "rsqrt_bits": p.rsqrt_bits, "rsqrt_frac": p.rsqrt_frac, "alpha_bits": p.alpha_bits, "shininess": self.shininess})
    }
    fn verilog_params(&self) -> Vec<(String, i64)> {
        let p = self.shade.params();
        [
            ("IN", p.in_bits),
            ("IF", p.in_frac),
            ("FT", p.coef_frac),
            ("GG", p.grad_frac),
            ("FL", p.light_frac),
            ("R", p.rsqrt_bits),
            ("P", p.rsqrt_frac),
            ("A", p.alpha_bits),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v as i64))
        .collect()
    }
    fn verilog_deps(&self) -> Vec<&'static str> {
        vec![]
    }
    fn inputs(&self) -> Vec<PortField> {
        let p = self.shade.params();
        let f = |name, width, signed, frac_bits| PortField {
            name,
            width,
            signed,
            frac_bits,
        };
        let mut v: Vec<PortField> = ["du", "dv", "dr"]
            .into_iter()
            .map(|n| f(n, p.in_bits, true, p.in_frac))
            .collect();
        v.extend(
            ["ia", "ir", "ig", "ib"]
                .into_iter()
                .map(|n| f(n, p.alpha_bits + 1, false, p.alpha_bits)),
        );
        v.extend(
            SHADE_T
                .into_iter()
                .map(|n| f(n, p.coef_frac + 2, true, p.coef_frac)),
        );
        v.extend(
            SHADE_LH
                .into_iter()
                .map(|n| f(n, p.light_frac + 2, true, p.light_frac)),
        );
        v.extend(
            ["ka", "kd", "ks"]
                .into_iter()
                .map(|n| f(n, p.alpha_bits + 1, false, p.alpha_bits)),
        );
        v
    }
    fn outputs(&self) -> Vec<PortField> {
        rgba_fields(self.shade.params().alpha_bits)
    }
    fn eval(&self, x: &[u64]) -> Vec<u64> {
        let (sv, d, leaf) = self.view(x);
        self.shade
            .eval(&sv, d, leaf)
            .out
            .iter()
            .map(|&v| v as u64)
            .collect()
    }
    fn rounding_events(&self, x: &[u64]) -> Vec<(&'static str, QuantEvent)> {
        let (sv, d, leaf) = self.view(x);
        self.shade.rounding_events(&sv, d, leaf)
    }
    fn valid(&self, x: &[u64]) -> bool {
        let one = 1u64 << self.shade.params().alpha_bits;
        x[3] <= one && x[4..7].iter().all(|&c| c <= x[3]) && x[22..25].iter().all(|&k| k <= one)
    }
    fn bound_lsb(&self) -> BTreeMap<String, f64> {
        // For gradients of at least one data unit per voxel (|g_raw| ≥ 2^G_g),
        // a full leaf and full coefficients; raw per-view constants are exact
        // (no coefficient or light quantization).
        let p = self.shade.params();
        let ph = cube3_rtl::shade::Phong {
            ambient: 1.0,
            diffuse: 1.0,
            specular: 1.0,
            shininess: self.shininess,
        };
        let b = self
            .shade
            .bound_lsb_for(&ph, (p.grad_frac as f64).exp2(), 0.5, 0.0, 1.0, 1.0);
        let mut m: BTreeMap<String, f64> = ["r", "g", "b"]
            .into_iter()
            .map(|k| (k.to_string(), b))
            .collect();
        m.insert("a".into(), 0.0);
        m
    }
    fn bound_formula(&self) -> String {
        "a: exact. r,g,b: c*(kd*Ddiff + 3h) + alpha*(ks*Dspec + 2h) + 2h (values, h = 2^-(A+1)), Ddiff = min(1, dn + eps*(1+dn) + h), dn = 2*sqrt(3)*0.5/|g_raw|, eps = 2^-R + 2^-(P-R/2+1), Dspec = min(1, n*Ddiff + h); bound_lsb is its value at |g| = 1 data unit per voxel (|g_raw| = 2^GG), c = alpha = kd = ks = 1; it grows as 1/|g| below that (cube3_rtl::shade)".into()
    }
    fn corner(&self) -> Vec<Vec<u64>> {
        let p = *self.shade.params();
        let one = 1u32 << p.alpha_bits;
        let ft = 1i64 << p.coef_frac;
        let fl = 1i64 << p.light_frac;
        let id = [[ft, 0, 0], [0, ft, 0], [0, 0, ft]];
        let full = [one, one, one, one];
        let dmax = (1i64 << (p.in_bits - 1)) - 1;
        let dmin = -(1i64 << (p.in_bits - 1));
        let tmax = (1i64 << (p.coef_frac + 1)) - 1;
        let tmin = -(1i64 << (p.coef_frac + 1));
        let mut out = Vec::new();
        let views = [
            (id, [0, 0, fl], [0, 0, fl], [one, one, one]),
            (id, [fl, 0, 0], [0, fl, 0], [0, one, 0]),
            (
                id,
                [0, 0, -fl],
                [0, 0, fl],
                [one / 5, one * 7 / 10, one * 3 / 10],
            ),
            ([[tmax; 3]; 3], [fl - 1; 3], [-fl; 3], [one; 3]),
            ([[tmin; 3]; 3], [-fl; 3], [fl - 1; 3], [one; 3]),
        ];
        let ds = [
            [0, 0, 0],
            [0, 0, 1],
            [0, 0, -1],
            [dmax, dmax, dmax],
            [dmin, dmin, dmin],
            [dmax, dmin, 0],
            [0, 0, 1 << (p.in_bits / 2)],
            [63, 0, 0],
            [64, 0, 0],
            [127, 10, 3],
        ];
        let leaves = [
            full,
            [0; 4],
            [one, 0, one / 2, one],
            [1, 1, 0, 1],
            [one / 2, one / 4, one / 8, 0],
        ];
        for (t, l, h, k) in views {
            let sv = self
                .shade
                .view_raw(t, l, h, k, self.shininess)
                .expect("valid shininess");
            for d in ds {
                for leaf in leaves {
                    let d = d.map(|x: i64| x.clamp(dmin, dmax));
                    out.push(self.pack(d, leaf, &sv));
                }
            }
        }
        out
    }
    fn random(&self, r: &mut SplitMix64) -> Vec<u64> {
        // A real view: a random stencil's M⁻¹, random unit L and H, random
        // Phong coefficients; differences biased to the extremes.
        let p = *self.shade.params();
        let u = |r: &mut SplitMix64| r.bits(30) as f64 / (1u64 << 30) as f64;
        let m = cube3_core::gradient::Method::ALL[r.below(3) as usize];
        let st = cube3_core::gradient::Stencil::new(m, u(r), u(r));
        let mi = st.m.inverse();
        let t = [0, 1, 2].map(|k| mi.row(k).to_array());
        let dir = |r: &mut SplitMix64| [u(r) * 2.0 - 1.0, u(r) * 2.0 - 1.0, u(r) * 2.0 - 1.0];
        let (mut l, mut h) = (dir(r), dir(r));
        if l == [0.0; 3] {
            l = [0.0, 0.0, 1.0];
        }
        if h == [0.0; 3] {
            h = [0.0, 0.0, 1.0];
        }
        let ph = cube3_rtl::shade::Phong {
            ambient: u(r) * 0.5,
            diffuse: u(r) * 0.5,
            specular: u(r),
            shininess: self.shininess,
        };
        let sv = self
            .shade
            .view(t, l, h, ph)
            .expect("stencil coefficients are below 2");
        let d = [0, 1, 2].map(|_| Self::sext(biased(r, p.in_bits), p.in_bits));
        let one = 1u64 << p.alpha_bits;
        let a = if r.chance(1, 4) {
            r.pick(&[0, 1, one])
        } else {
            r.below(one + 1)
        };
        let c = |r: &mut SplitMix64| r.below(a + 1) as u32;
        let leaf = [a as u32, c(r), c(r), c(r)];
        self.pack(d, leaf, &sv)
    }
    fn tables(&self) -> Vec<Table> {
        let p = self.shade.params();
        let rsq = self.shade.rsqrt_table().iter().map(|&v| vec![v]).collect();
        let spc = self
            .shade
            .specular_table(self.shininess)
            .iter()
            .map(|&v| vec![v as u64])
            .collect();
        vec![
            (
                "rsq",
                vec![PortField {
                    name: "rsq",
                    width: p.rsqrt_frac + 1,
                    signed: false,
                    frac_bits: p.rsqrt_frac,
                }],
                rsq,
            ),
            (
                "spc",
                vec![PortField {
                    name: "spc",
                    width: p.alpha_bits + 1,
                    signed: false,
                    frac_bits: p.alpha_bits,
                }],
                spc,
            ),
        ]
    }
}

/// One RPC node of the other projections (MIP, MinIP, x-ray, first opaque):
/// `cube3_rtl::rpc::NodeOp` on `S`-bit values with a flag per child.
#[derive(Debug, Clone, Copy)]
pub struct RpcOpUnit {
    /// The operator.
    pub op: cube3_rtl::rpc::NodeOp,
    /// S: value width, 1..=32 (the TRILIN sample, or a partial x-ray sum).
    pub sample_bits: u32,
}

impl RpcOpUnit {
    /// Build; `sample_bits` 1..=32.
    pub fn new(op: cube3_rtl::rpc::NodeOp, sample_bits: u32) -> Result<RpcOpUnit, ParamError> {
        ParamError::check("sample_bits", sample_bits as i64, 1, 32)?;
        Ok(RpcOpUnit { op, sample_bits })
    }
}

impl UnitModel for RpcOpUnit {
    fn name(&self) -> &'static str {
        "rpc_op"
    }
    fn tag(&self) -> String {
        format!("rpc_op_{}_s{}", self.op.name(), self.sample_bits)
    }
    fn params_json(&self) -> serde_json::Value {
        serde_json::json!({"op": self.op.name(), "sample_bits": self.sample_bits})
    }
    fn verilog_params(&self) -> Vec<(String, i64)> {
        vec![
            ("S".into(), self.sample_bits as i64),
            ("OP".into(), self.op.code() as i64),
        ]
    }
    fn verilog_deps(&self) -> Vec<&'static str> {
        vec![]
    }
    fn inputs(&self) -> Vec<PortField> {
        let v = |name| PortField {
            name,
            width: self.sample_bits,
            signed: false,
            frac_bits: 0,
        };
        let f = |name| PortField {
            name,
            width: 1,
            signed: false,
            frac_bits: 0,
        };
        vec![v("l"), f("lf"), v("r"), f("rf")]
    }
    fn outputs(&self) -> Vec<PortField> {
        vec![
            PortField {
                name: "y",
                width: self.sample_bits + 1,
                signed: false,
                frac_bits: 0,
            },
            PortField {
                name: "yf",
                width: 1,
                signed: false,
                frac_bits: 0,
            },
        ]
    }
    fn eval(&self, x: &[u64]) -> Vec<u64> {
        let (v, f) = self.op.eval((x[0], x[1] != 0), (x[2], x[3] != 0));
        vec![v, f as u64]
    }
    fn bound_lsb(&self) -> BTreeMap<String, f64> {
        BTreeMap::from([("y".into(), 0.0), ("yf".into(), 0.0)])
    }
    fn bound_formula(&self) -> String {
        "0 (exact: comparisons and an exact sum)".into()
    }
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
                crate::trilin::count_event(cov, stage, &ev);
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
    };
    Ok(VectorSet {
        manifest,
        stim,
        expect,
        tables: tables.into_iter().map(|t| t.1).collect(),
    })
}

/// Rebuild a unit from a manifest's `unit` and `params`.
pub fn from_manifest(unit: &str, p: &serde_json::Value) -> Result<Box<dyn UnitModel>, VectorError> {
    let int = |k: &str| {
        p.get(k)
            .and_then(|v| v.as_u64())
            .map(|v| v as u32)
            .ok_or_else(|| VectorError::Layout(format!("manifest params.{k} is missing")))
    };
    let quant = |k: &'static str| -> Result<Quant, VectorError> {
        let s = p
            .get(k)
            .and_then(|v| v.as_str())
            .ok_or_else(|| VectorError::Layout(format!("manifest params.{k} is missing")))?;
        Ok(Quant::parse(k, s)?)
    };
    match unit {
        "abc6" | "abc26" | "abc10" => {
            let n = unit[3..].parse().expect("known unit names");
            let ap = AbcParams {
                sample_bits: int("sample_bits")?,
                sample_frac: int("sample_frac")?,
                weight_bits: int("weight_bits")?,
                quant: quant("quant")?,
            };
            Ok(Box::new(AbcUnit::new(n, ap)?))
        }
        "rpc_node" => Ok(Box::new(RpcNodeUnit::new(
            int("alpha_bits")?,
            quant("quant")?,
        )?)),
        "rpc_tree" => Ok(Box::new(
            RpcTreeUnit::new(int("alpha_bits")?, quant("quant")?, int("leaves")?)?
                .with_internal(p.get("internal").and_then(|v| v.as_bool()).unwrap_or(false)),
        )),
        "shade" => {
            let sp = ShadeParams {
                in_bits: int("in_bits")?,
                in_frac: int("in_frac")?,
                coef_frac: int("coef_frac")?,
                grad_frac: int("grad_frac")?,
                light_frac: int("light_frac")?,
                rsqrt_bits: int("rsqrt_bits")?,
                rsqrt_frac: int("rsqrt_frac")?,
                alpha_bits: int("alpha_bits")?,
            };
            Ok(Box::new(ShadeUnit::new(sp, int("shininess")?)?))
        }
        "rpc_op" => {
            let name = p.get("op").and_then(|v| v.as_str()).unwrap_or("");
            let op = cube3_rtl::rpc::NodeOp::parse(name).ok_or_else(|| {
                VectorError::Layout(format!(
                    "manifest params.op = {name:?}: allowed max, min, sum, first"
                ))
            })?;
            Ok(Box::new(RpcOpUnit::new(op, int("sample_bits")?)?))
        }
        "classify" => {
            let cp = ClassifyParams {
                sample_bits: int("sample_bits")?,
                sample_frac: int("sample_frac")?,
                lut_bits: int("lut_bits")?,
                alpha_bits: int("alpha_bits")?,
            };
            Ok(Box::new(ClassifyUnit::new(cp)?))
        }
        "cfb_addr" => Ok(Box::new(CfbUnit {
            cfb: CfbAddr::new(CfbParams { n: int("n")? })?,
        })),
        "template" => {
            let tp = TemplateParams {
                shear_bits: int("shear_bits")?,
                weight_bits: int("weight_bits")?,
            };
            Ok(Box::new(TemplateUnitModel {
                unit: TemplateUnit::new(tp)?,
                slice_bits: checked_slice_bits(int("slice_bits")?)?,
            }))
        }
        u => Err(VectorError::UnknownUnit(u.to_string(), UNITS.join(", "))),
    }
}

/// Units with a generic vector set (TRILIN has its own generator).
pub const UNITS: [&str; 10] = [
    "abc6", "abc26", "abc10", "shade", "classify", "rpc_node", "rpc_op", "rpc_tree", "template",
    "cfb_addr",
];

/// Check the TEMPLATE's slice index width (1..=12).
pub fn checked_slice_bits(n: u32) -> Result<u32, ParamError> {
    ParamError::check("slice_bits", n as i64, 1, 12)?;
    Ok(n)
}
