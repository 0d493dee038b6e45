//! `template`: one step of the TEMPLATE unit.

use super::*;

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

/// The registry's entry.
pub static TEMPLATE: UnitInfo = UnitInfo {
    name: "template",
    description: "one step of the discrete-ray template (DDA)",
    flags: "--shear-bits --weight-bits --slice-bits",
    verilog: &[("template.v", include_str!("../../hdl/template.v"))],
    from_flags: |f| {
        let unit = TemplateUnit::new(TemplateParams {
            shear_bits: f.shear_bits,
            weight_bits: f.weight_bits,
        })?;
        Ok(Box::new(TemplateUnitModel {
            unit,
            slice_bits: checked_slice_bits(f.slice_bits)?,
        }))
    },
    from_params: |p| {
        let unit = TemplateUnit::new(TemplateParams {
            shear_bits: param_u32(p, "shear_bits")?,
            weight_bits: param_u32(p, "weight_bits")?,
        })?;
        Ok(Box::new(TemplateUnitModel {
            unit,
            slice_bits: checked_slice_bits(param_u32(p, "slice_bits")?)?,
        }))
    },
    area: || vec![vec![("S", 16), ("W", 8), ("N", 9)]],
    area_model: None,
    test_models: || {
        [
            (TemplateParams::default(), 9),
            (
                TemplateParams {
                    shear_bits: 6,
                    weight_bits: 3,
                },
                4,
            ),
        ]
        .into_iter()
        .map(|(p, n)| {
            Box::new(TemplateUnitModel {
                unit: TemplateUnit::new(p).expect("valid test parameters"),
                slice_bits: n,
            }) as Box<dyn UnitModel>
        })
        .collect()
    },
    regression: &[Regression {
        dir: "template",
        count: 1000,
        seed: 1,
        flags: defaults,
    }],
    scene: true,
};
