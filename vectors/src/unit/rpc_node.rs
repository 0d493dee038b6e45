//! `rpc_node`: one Eq. 1 compositing node.

use super::*;

/// One Eq. 1 compositing node of the RPC.
#[derive(Debug, Clone, Copy)]
pub struct RpcNodeUnit {
    /// A: fraction bits (1.0 = 2^A), 1..=[`cube3_rtl::rpc::MAX_NODE_BITS`] (24).
    pub alpha_bits: u32,
    /// Rounding of the node.
    pub quant: Quant,
}

impl RpcNodeUnit {
    /// Build the unit.
    pub fn new(alpha_bits: u32, quant: Quant) -> Result<RpcNodeUnit, ParamError> {
        ParamError::check(
            "alpha_bits",
            alpha_bits as i64,
            1,
            cube3_rtl::rpc::MAX_NODE_BITS as i64,
        )?;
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

/// The registry's entry.
pub static RPC_NODE: UnitInfo = UnitInfo {
    name: "rpc_node",
    description: "one RPC compositing node (Eq. 1)",
    flags: "--alpha-bits --quant",
    verilog: &[("rpc_node.v", include_str!("../../hdl/rpc_node.v"))],
    from_flags: |f| Ok(Box::new(RpcNodeUnit::new(f.alpha_bits, f.quant()?)?)),
    from_params: |p| {
        Ok(Box::new(RpcNodeUnit::new(
            param_u32(p, "alpha_bits")?,
            param_quant(p, "quant")?,
        )?))
    },
    // 12: CLASSIFY's default; 16 and 20: a tree wider than its leaves.
    area: || {
        vec![
            vec![("A", 8)],
            vec![("A", 12)],
            vec![("A", 16)],
            vec![("A", 20)],
        ]
    },
    area_model: None,
    test_models: || {
        // A = 1: 16 input bits, exhaustive.
        [
            (12, Quant::HalfUp),
            (1, Quant::HalfEven),
            (15, Quant::Trunc),
            (24, Quant::HalfEven),
        ]
        .into_iter()
        .map(|(a, q)| {
            Box::new(RpcNodeUnit::new(a, q).expect("valid test parameters")) as Box<dyn UnitModel>
        })
        .collect()
    },
    regression: &[Regression {
        dir: "rpc_node",
        count: 1000,
        seed: 1,
        flags: defaults,
    }],
    scene: true,
};
