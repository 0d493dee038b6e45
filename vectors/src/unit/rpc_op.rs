//! `rpc_op`: the MIP, MinIP, x-ray and first-opaque RPC nodes.

use super::*;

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

fn op_from(name: &str, what: &str) -> Result<cube3_rtl::rpc::NodeOp, VectorError> {
    cube3_rtl::rpc::NodeOp::parse(name).ok_or_else(|| {
        VectorError::Layout(format!("{what} = {name:?}: allowed max, min, sum, first"))
    })
}

/// The registry's entry.
pub static RPC_OP: UnitInfo = UnitInfo {
    name: "rpc_op",
    description: "one RPC node of MIP / MinIP / x-ray / first opaque",
    flags: "--op max|min|sum|first --sample-bits",
    verilog: &[("rpc_op.v", include_str!("../../hdl/rpc_op.v"))],
    from_flags: |f| {
        Ok(Box::new(RpcOpUnit::new(
            op_from(&f.op, "op")?,
            f.sample_bits,
        )?))
    },
    from_params: |p| {
        let name = p.get("op").and_then(|v| v.as_str()).unwrap_or("");
        Ok(Box::new(RpcOpUnit::new(
            op_from(name, "manifest params.op")?,
            param_u32(p, "sample_bits")?,
        )?))
    },
    area: || (0..4).map(|op| vec![("S", 12), ("OP", op)]).collect(),
    area_model: None,
    test_models: || {
        use cube3_rtl::rpc::NodeOp;
        // Min at S = 4: exhaustive.
        [
            (NodeOp::Max, 20),
            (NodeOp::Min, 4),
            (NodeOp::Sum, 32),
            (NodeOp::First, 12),
        ]
        .into_iter()
        .map(|(op, s)| {
            Box::new(RpcOpUnit::new(op, s).expect("valid test parameters")) as Box<dyn UnitModel>
        })
        .collect()
    },
    regression: &[
        Regression {
            dir: "rpc_op_max",
            count: 1000,
            seed: 1,
            flags: |f| f.op = "max".into(),
        },
        Regression {
            dir: "rpc_op_min",
            count: 1000,
            seed: 1,
            flags: |f| f.op = "min".into(),
        },
        Regression {
            dir: "rpc_op_sum",
            count: 1000,
            seed: 1,
            flags: |f| f.op = "sum".into(),
        },
        Regression {
            dir: "rpc_op_first",
            count: 1000,
            seed: 1,
            flags: |f| f.op = "first".into(),
        },
        Regression {
            dir: "rpc_op_sum_s4",
            count: 1000,
            seed: 1,
            flags: |f| {
                f.op = "sum".into();
                f.sample_bits = 4;
            },
        },
    ],
    scene: false,
};
