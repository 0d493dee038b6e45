//! `rpc_tree`: a compositing tree of n leaves, optionally every internal node.

use super::*;

/// RPC_TREE: a whole compositing tree of `leaves` Eq. 1 nodes' inputs.
#[derive(Debug, Clone, Copy)]
pub struct RpcTreeUnit {
    /// The node.
    pub node: RpcNodeUnit,
    /// Leaves, a power of two 2..=32.
    pub leaves: u32,
    /// The leaves' fraction bits `L ≤ A` (the node's `alpha_bits`): each
    /// leaf port is `L + 1` bits and enters the tree shifted up by `A − L`
    /// (exact), the tree of a frame whose `tree_bits` exceed CLASSIFY's
    /// `alpha_bits`. `L = A` is the plain tree.
    pub leaf_bits: u32,
    /// Add every internal node (tree levels 1 .. log2(n) − 1) as expect
    /// fields `v{level}_{node}{a,r,g,b}`, driven by the module's `levels`
    /// port: a mismatch names the level that went wrong.
    pub internal: bool,
}

/// Names of the internal-node fields of trees up to 32 leaves:
/// `v{level}_{node}{a,r,g,b}`, level 1 (just above the leaves) first.
pub(super) fn internal_names() -> &'static [Vec<[String; 4]>] {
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

pub(super) const LEAF_FIELDS: [[&str; 4]; 32] = {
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
            leaf_bits: alpha_bits,
            internal: false,
        })
    }

    /// The same unit with leaves of `leaf_bits` fraction bits, `1..=A`.
    pub fn with_leaf_bits(mut self, leaf_bits: u32) -> Result<RpcTreeUnit, ParamError> {
        ParamError::check(
            "leaf_bits",
            leaf_bits as i64,
            1,
            self.node.alpha_bits as i64,
        )?;
        self.leaf_bits = leaf_bits;
        Ok(self)
    }

    /// The leaves of stimulus `x` as the nodes see them (shifted up by
    /// `A − L`).
    fn leaf_words(&self, x: &[u64]) -> Vec<[u32; 4]> {
        let k = self.node.alpha_bits - self.leaf_bits;
        x.chunks_exact(4)
            .map(|c| [c[0], c[1], c[2], c[3]].map(|v| (v as u32) << k))
            .collect()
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
        let mut lv = vec![self.leaf_words(x)];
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
            "rpc_tree_n{}_a{}{}_{}{}",
            self.leaves,
            self.node.alpha_bits,
            if self.leaf_bits == self.node.alpha_bits {
                String::new()
            } else {
                format!("_l{}", self.leaf_bits)
            },
            self.node.quant.name().replace('-', ""),
            if self.internal { "_int" } else { "" }
        )
    }
    fn params_json(&self) -> serde_json::Value {
        let mut p = serde_json::json!({"alpha_bits": self.node.alpha_bits, "quant": self.node.quant.name(), "leaves": self.leaves, "internal": self.internal});
        // Plain trees keep their params as they were.
        if self.leaf_bits != self.node.alpha_bits {
            p["leaf_bits"] = self.leaf_bits.into();
        }
        p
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
    fn optional_params(&self) -> &'static [&'static str] {
        &["leaf_bits"]
    }
    fn verilog_params(&self) -> Vec<(String, i64)> {
        let mut v = self.node.verilog_params();
        v.push(("N".into(), self.leaves as i64));
        if self.leaf_bits != self.node.alpha_bits {
            v.push(("L".into(), self.leaf_bits as i64));
        }
        v
    }
    fn verilog_deps(&self) -> Vec<&'static str> {
        vec!["rpc_node.v", "c3_round.v"]
    }
    fn inputs(&self) -> Vec<PortField> {
        let w = self.leaf_bits + 1;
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
        let mut leaves = self.leaf_words(x);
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
        let mut level = self.leaf_words(x);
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
        let k = self.node.alpha_bits - self.leaf_bits;
        let up: Vec<u64> = x.iter().map(|&v| v << k).collect();
        x.len().is_multiple_of(8)
            && x.iter().all(|&v| v <= 1 << self.leaf_bits)
            && up.chunks_exact(8).all(|c| self.node.valid(c))
    }
    fn corner(&self) -> Vec<Vec<u64>> {
        let one = 1u64 << self.leaf_bits;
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
                } else if self.leaf_bits == self.node.alpha_bits {
                    self.node.random(r)[..4].to_vec()
                } else {
                    // A leaf of L bits: alpha, then colours up to it.
                    let one = 1u64 << self.leaf_bits;
                    let a = if r.chance(1, 4) {
                        r.pick(&[0, 1, one - 1, one])
                    } else {
                        r.below(one + 1)
                    };
                    let mut c = || {
                        if r.chance(1, 4) {
                            r.pick(&[0, a])
                        } else {
                            r.below(a + 1)
                        }
                    };
                    vec![a, c(), c(), c()]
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

/// The registry's entry.
pub static RPC_TREE: UnitInfo = UnitInfo {
    name: "rpc_tree",
    description: "an RPC compositing tree of n leaves",
    flags: "--alpha-bits --leaf-bits --quant --leaves --internal",
    verilog: &[("rpc_tree.v", include_str!("../../hdl/rpc_tree.v"))],
    from_flags: |f| {
        Ok(Box::new(
            RpcTreeUnit::new(f.alpha_bits, f.quant()?, f.leaves)?
                .with_leaf_bits(f.leaf_bits.unwrap_or(f.alpha_bits))?
                .with_internal(f.internal),
        ))
    },
    from_params: |p| {
        let a = param_u32(p, "alpha_bits")?;
        let l = match p.get("leaf_bits") {
            None => a,
            Some(_) => param_u32(p, "leaf_bits")?,
        };
        Ok(Box::new(
            RpcTreeUnit::new(a, param_quant(p, "quant")?, param_u32(p, "leaves")?)?
                .with_leaf_bits(l)?
                .with_internal(p.get("internal").and_then(|v| v.as_bool()).unwrap_or(false)),
        ))
    },
    // Synthesized as part of rpc_node's area; no configuration of its own.
    area: Vec::new,
    area_model: None,
    test_models: || {
        [
            (12, 12, Quant::HalfUp, 8, false),
            (4, 4, Quant::HalfEven, 2, false),
            (10, 10, Quant::Trunc, 32, false),
            (12, 12, Quant::HalfUp, 8, true),
            (6, 6, Quant::HalfEven, 32, true),
            // A tree wider than its leaves.
            (16, 12, Quant::HalfUp, 16, true),
            (20, 8, Quant::Trunc, 32, false),
        ]
        .into_iter()
        .map(|(a, l, q, n, i)| {
            Box::new(
                RpcTreeUnit::new(a, q, n)
                    .and_then(|u| u.with_leaf_bits(l))
                    .expect("valid test parameters")
                    .with_internal(i),
            ) as Box<dyn UnitModel>
        })
        .collect()
    },
    regression: &[
        Regression {
            dir: "rpc_tree",
            count: 1000,
            seed: 1,
            flags: defaults,
        },
        Regression {
            dir: "rpc_tree_internal",
            count: 500,
            seed: 4,
            flags: |f| {
                f.internal = true;
                f.leaves = 16;
            },
        },
        // The tree of a frame with widths.tree_bits = 16 over CLASSIFY's 12.
        Regression {
            dir: "rpc_tree_wide",
            count: 500,
            seed: 5,
            flags: |f| {
                f.alpha_bits = 16;
                f.leaf_bits = Some(12);
                f.leaves = 16;
            },
        },
    ],
    scene: true,
};
