//! ABC units as vector models: `abc6`, `abc26`, `abc10`.

use super::*;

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

fn abc_params(f: &Flags) -> Result<AbcParams, VectorError> {
    Ok(AbcParams {
        sample_bits: f.sample_bits,
        sample_frac: f.sample_frac,
        weight_bits: f.weight_bits,
        quant: f.quant()?,
    })
}

fn abc_from_params(n: u32, p: &serde_json::Value) -> Result<Box<dyn UnitModel>, VectorError> {
    let ap = AbcParams {
        sample_bits: param_u32(p, "sample_bits")?,
        sample_frac: param_u32(p, "sample_frac")?,
        weight_bits: param_u32(p, "weight_bits")?,
        quant: param_quant(p, "quant")?,
    };
    Ok(Box::new(AbcUnit::new(n, ap)?))
}

fn abc_test(n: u32, sets: &[(u32, u32, u32, Quant)]) -> Vec<Box<dyn UnitModel>> {
    sets.iter()
        .map(|&(s, g, w, quant)| {
            let p = AbcParams {
                sample_bits: s,
                sample_frac: g,
                weight_bits: w,
                quant,
            };
            Box::new(AbcUnit::new(n, p).expect("valid test parameters")) as Box<dyn UnitModel>
        })
        .collect()
}

const ABC_FLAGS: &str = "--sample-bits --sample-frac";

/// The registry's entry of `abc6`.
pub static ABC6: UnitInfo = UnitInfo {
    name: "abc6",
    description: "ABC gradient, 6-neighbourhood (§4)",
    flags: ABC_FLAGS,
    verilog: &[("abc6.v", include_str!("../../hdl/abc6.v"))],
    from_flags: |f| Ok(Box::new(AbcUnit::new(6, abc_params(f)?)?)),
    from_params: |p| abc_from_params(6, p),
    area: || vec![vec![("S", 12)], vec![("S", 20)]],
    area_model: None,
    // 18 input bits at S = 3: exhaustive.
    test_models: || abc_test(6, &[(20, 4, 8, Quant::HalfUp), (3, 1, 8, Quant::HalfUp)]),
    regression: &[Regression {
        dir: "abc6",
        count: 1000,
        seed: 1,
        flags: defaults,
    }],
    scene: false,
};

/// The registry's entry of `abc26`.
pub static ABC26: UnitInfo = UnitInfo {
    name: "abc26",
    description: "ABC gradient, 26-neighbourhood (§4, Eq. 4)",
    flags: ABC_FLAGS,
    verilog: &[("abc26.v", include_str!("../../hdl/abc26.v"))],
    from_flags: |f| Ok(Box::new(AbcUnit::new(26, abc_params(f)?)?)),
    from_params: |p| abc_from_params(26, p),
    area: || vec![vec![("S", 12)], vec![("S", 20)]],
    area_model: None,
    test_models: || abc_test(26, &[(20, 4, 8, Quant::HalfUp), (9, 3, 8, Quant::HalfUp)]),
    regression: &[Regression {
        dir: "abc26",
        count: 1000,
        seed: 1,
        flags: defaults,
    }],
    scene: false,
};

/// The registry's entry of `abc10`.
pub static ABC10: UnitInfo = UnitInfo {
    name: "abc10",
    description: "ABC gradient, 10-neighbourhood (§4, Fig. 10)",
    flags: "--sample-bits --sample-frac --weight-bits --quant",
    verilog: &[("abc10.v", include_str!("../../hdl/abc10.v"))],
    from_flags: |f| Ok(Box::new(AbcUnit::new(10, abc_params(f)?)?)),
    from_params: |p| abc_from_params(10, p),
    area: || vec![vec![("S", 12), ("W", 8)], vec![("S", 20), ("W", 8)]],
    area_model: None,
    test_models: || {
        abc_test(
            10,
            &[
                (20, 4, 8, Quant::HalfUp),
                (12, 4, 5, Quant::HalfEven),
                (7, 0, 3, Quant::Trunc),
            ],
        )
    },
    regression: &[Regression {
        dir: "abc10",
        count: 1000,
        seed: 1,
        flags: defaults,
    }],
    scene: true,
};
