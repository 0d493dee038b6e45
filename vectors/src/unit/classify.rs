//! `classify`: the opacity/colour LUT (paper transfer function).

use super::*;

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

fn classify_model(s: u32, g: u32, l: u32, a: u32) -> Result<Box<dyn UnitModel>, VectorError> {
    Ok(Box::new(ClassifyUnit::new(ClassifyParams {
        sample_bits: s,
        sample_frac: g,
        lut_bits: l,
        alpha_bits: a,
    })?))
}

/// The registry's entry.
pub static CLASSIFY: UnitInfo = UnitInfo {
    name: "classify",
    description: "opacity and colour LUT by density",
    flags: "--sample-bits --sample-frac --lut-bits --alpha-bits",
    verilog: &[("classify.v", include_str!("../../hdl/classify.v"))],
    from_flags: |f| classify_model(f.sample_bits, f.sample_frac, f.lut_bits, f.alpha_bits),
    from_params: |p| {
        classify_model(
            param_u32(p, "sample_bits")?,
            param_u32(p, "sample_frac")?,
            param_u32(p, "lut_bits")?,
            param_u32(p, "alpha_bits")?,
        )
    },
    // The table is a ROM of combinational logic here (the reference reads it
    // asynchronously; a registered read would map it to block RAM).
    area: || vec![vec![("S", 12), ("L", 12), ("A", 12)]],
    area_model: Some(|v| {
        let s = area_param(v, "S", 12);
        classify_model(
            s,
            4.min(s - 1),
            area_param(v, "L", 12),
            area_param(v, "A", 12),
        )
    }),
    test_models: || {
        [(12, 4, 12, 12), (14, 4, 9, 8)]
            .into_iter()
            .map(|(s, g, l, a)| classify_model(s, g, l, a).expect("valid test parameters"))
            .collect()
    },
    regression: &[Regression {
        dir: "classify",
        count: 1000,
        seed: 1,
        flags: |f| {
            f.sample_bits = 12;
            f.sample_frac = 4;
        },
    }],
    scene: true,
};
