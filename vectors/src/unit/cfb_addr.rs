//! `cfb_addr`: the CFB's skewed memory module and address.

use super::*;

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

/// The registry's entry.
pub static CFB_ADDR: UnitInfo = UnitInfo {
    name: "cfb_addr",
    description: "skewed CFB memory: module and address of a voxel",
    flags: "--modules",
    verilog: &[("cfb_addr.v", include_str!("../../hdl/cfb_addr.v"))],
    from_flags: |f| {
        Ok(Box::new(CfbUnit {
            cfb: CfbAddr::new(CfbParams { n: f.modules })?,
        }))
    },
    from_params: |p| {
        Ok(Box::new(CfbUnit {
            cfb: CfbAddr::new(CfbParams {
                n: param_u32(p, "n")?,
            })?,
        }))
    },
    area: || vec![vec![("NMOD", 256), ("B", 8)]],
    area_model: None,
    test_models: || {
        // n = 7: 9 input bits, exhaustive.
        [256, 7]
            .into_iter()
            .map(|n| {
                Box::new(CfbUnit {
                    cfb: CfbAddr::new(CfbParams { n }).expect("valid test parameters"),
                }) as Box<dyn UnitModel>
            })
            .collect()
    },
    regression: &[Regression {
        dir: "cfb_addr",
        count: 1000,
        seed: 1,
        flags: defaults,
    }],
    scene: true,
};
