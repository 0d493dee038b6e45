//! `trilin`: sheared tri-linear interpolation as a vector model, its set
//! from `crate::trilin`'s generator (corner, worst-case, exhaustive or
//! random classes, per-stage coverage).

use super::*;
use cube3_rtl::trilin::{Params as TrilinParams, Trilin, TrilinIn};

/// TRILIN, optionally with its internal stage outputs as expect fields.
#[derive(Debug, Clone, Copy)]
pub struct TrilinUnit {
    /// The unit.
    pub t: Trilin,
    /// Expect `z00 z10 z01 z11 x0 x1` before `sample`.
    pub internal: bool,
}

impl UnitModel for TrilinUnit {
    fn name(&self) -> &'static str {
        Trilin::NAME
    }
    fn tag(&self) -> String {
        self.t.params().tag()
    }
    fn params_json(&self) -> serde_json::Value {
        let mut p = crate::trilin::params_json(self.t.params());
        p["internal"] = serde_json::Value::Bool(self.internal);
        p
    }
    fn verilog_params(&self) -> Vec<(String, i64)> {
        let p = self.t.params();
        vec![
            ("V".into(), p.voxel_bits as i64),
            ("W".into(), p.weight_bits as i64),
            ("G".into(), p.guard_bits as i64),
            ("QZ".into(), quant_code(p.z_quant)),
            ("QX".into(), quant_code(p.x_quant)),
            ("QY".into(), quant_code(p.y_quant)),
        ]
    }
    fn verilog_deps(&self) -> Vec<&'static str> {
        vec!["c3_lerp.v", "c3_round.v"]
    }
    fn inputs(&self) -> Vec<PortField> {
        self.t.input_fields()
    }
    fn outputs(&self) -> Vec<PortField> {
        crate::trilin::output_fields(&self.t, self.internal)
    }
    fn eval(&self, x: &[u64]) -> Vec<u64> {
        let f: [u32; 11] = std::array::from_fn(|k| x[k] as u32);
        let tr = self.t.eval_trace(&TrilinIn::from_fields(&f));
        let mut e: Vec<u64> = if self.internal {
            tr.z.iter().chain(tr.x.iter()).map(|&v| v as u64).collect()
        } else {
            Vec::new()
        };
        e.push(tr.sample as u64);
        e
    }
    fn eval_into(&self, x: &[u64], out: &mut [u64]) {
        let f: [u32; 11] = std::array::from_fn(|k| x[k] as u32);
        let tr = self.t.eval_trace(&TrilinIn::from_fields(&f));
        if self.internal {
            for (o, &v) in out.iter_mut().zip(tr.z.iter().chain(tr.x.iter())) {
                *o = v as u64;
            }
        }
        out[out.len() - 1] = tr.sample as u64;
    }
    fn bound_lsb(&self) -> BTreeMap<String, f64> {
        crate::trilin::bound_lsb(&self.t, self.internal)
    }
    fn bound_formula(&self) -> String {
        crate::trilin::BOUND_FORMULA.to_string()
    }
    fn probes(&self) -> Vec<&'static str> {
        if self.internal {
            crate::trilin::INTERNAL_STAGES.to_vec()
        } else {
            Vec::new()
        }
    }
    fn own_set(&self, count: usize, seed: u64) -> Option<Result<VectorSet, VectorError>> {
        Some(crate::trilin::generate_with(
            &self.t,
            count,
            seed,
            self.internal,
        ))
    }
}

/// TRILIN's parameters from the flags.
pub fn trilin_params(f: &Flags) -> Result<TrilinParams, VectorError> {
    let all = f.quant()?;
    let q = |name: &'static str, o: &Option<String>| -> Result<Quant, VectorError> {
        Ok(o.as_deref().map_or(Ok(all), |s| Quant::parse(name, s))?)
    };
    Ok(TrilinParams {
        voxel_bits: f.voxel_bits,
        weight_bits: f.weight_bits,
        guard_bits: f.guard_bits,
        z_quant: q("z_quant", &f.z_quant)?,
        x_quant: q("x_quant", &f.x_quant)?,
        y_quant: q("y_quant", &f.y_quant)?,
    })
}

fn from_flags(f: &Flags) -> Result<Box<dyn UnitModel>, VectorError> {
    Ok(Box::new(TrilinUnit {
        t: Trilin::new(trilin_params(f)?)?,
        internal: f.internal,
    }))
}

fn from_params(p: &serde_json::Value) -> Result<Box<dyn UnitModel>, VectorError> {
    let t = Trilin::new(TrilinParams {
        voxel_bits: param_u32(p, "voxel_bits")?,
        weight_bits: param_u32(p, "weight_bits")?,
        guard_bits: param_u32(p, "guard_bits")?,
        z_quant: param_quant(p, "z_quant")?,
        x_quant: param_quant(p, "x_quant")?,
        y_quant: param_quant(p, "y_quant")?,
    })?;
    let internal = p.get("internal").and_then(|v| v.as_bool()).unwrap_or(false);
    Ok(Box::new(TrilinUnit { t, internal }))
}

fn area() -> Vec<super::info::AreaConfig> {
    [(8, 8, 4), (12, 8, 4), (16, 8, 4), (16, 8, 0), (16, 12, 8)]
        .into_iter()
        .map(|(v, w, g)| vec![("V", v), ("W", w), ("G", g)])
        .collect()
}

fn test_models() -> Vec<Box<dyn UnitModel>> {
    let mk = |v, w, g, q: [Quant; 3], internal| {
        Box::new(TrilinUnit {
            t: Trilin::new(TrilinParams {
                voxel_bits: v,
                weight_bits: w,
                guard_bits: g,
                z_quant: q[0],
                x_quant: q[1],
                y_quant: q[2],
            })
            .expect("valid test parameters"),
            internal,
        }) as Box<dyn UnitModel>
    };
    let hu = [Quant::HalfUp; 3];
    use Quant::*;
    vec![
        mk(16, 8, 4, hu, false),
        mk(16, 8, 4, hu, true),
        // G ≥ W: the z stage shifts left; mixed rounding modes.
        mk(8, 3, 5, [Trunc, HalfEven, TowardZero], false),
        // Narrow: 8·1 + 3·3 = 17 input bits, exhaustive.
        mk(1, 3, 0, [HalfEven; 3], false),
        // Widest voxels and weights.
        mk(32, 24, 0, [HalfUp, Trunc, HalfEven], false),
    ]
}

/// The registry's entry.
pub static TRILIN: UnitInfo = UnitInfo {
    name: "trilin",
    description: "sheared tri-linear interpolation (paper §3, Fig. 4)",
    flags: "--voxel-bits --weight-bits --guard-bits --quant --z/x/y-quant --internal",
    verilog: &[("trilin.v", include_str!("../../hdl/trilin.v"))],
    from_flags,
    from_params,
    area,
    area_model: None,
    test_models,
    regression: &[
        Regression {
            dir: "default",
            count: 2000,
            seed: 1,
            flags: defaults,
        },
        Regression {
            dir: "v12_w6_g2_mixed",
            count: 2000,
            seed: 2,
            flags: |f| {
                f.voxel_bits = 12;
                f.weight_bits = 6;
                f.guard_bits = 2;
                f.z_quant = Some("trunc".into());
                f.x_quant = Some("half-even".into());
                f.y_quant = Some("half-up".into());
            },
        },
        Regression {
            dir: "trilin_internal",
            count: 1000,
            seed: 3,
            flags: |f| f.internal = true,
        },
    ],
    scene: true,
};
