//! `persp_template`: one entry of a perspective region's PERSP_TEMPLATE
//! table.

use super::*;
use cube3_rtl::persp_template::PerspTemplateUnit;

/// PERSP_TEMPLATE: the step of a ray at a slice and its relative weight
/// towards the next ray of the table.
#[derive(Debug, Clone, Copy)]
pub struct PerspTemplateUnitModel {
    /// The unit.
    pub unit: PerspTemplateUnit,
    /// N: slice index bits (slices `0..2^N`).
    pub slice_bits: u32,
}

/// Sign-extend a `width`-bit two's-complement word.
fn signed(width: u32, v: u64) -> i64 {
    ((v << (64 - width)) as i64) >> (64 - width)
}

impl PerspTemplateUnitModel {
    fn slope_bits(&self) -> u32 {
        self.unit.params().shear_bits + 2
    }
}

impl UnitModel for PerspTemplateUnitModel {
    fn name(&self) -> &'static str {
        "persp_template"
    }
    fn tag(&self) -> String {
        let p = self.unit.params();
        format!(
            "persp_template_s{}_w{}_n{}",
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
        let sl = |name| PortField {
            name,
            width: self.slope_bits(),
            signed: true,
            frac_bits: p.shear_bits,
        };
        vec![
            sl("a0"),
            sl("a1"),
            PortField {
                name: "amax",
                width: p.shear_bits + 1,
                signed: false,
                frac_bits: p.shear_bits,
            },
            PortField {
                name: "start",
                width: p.weight_bits,
                signed: false,
                frac_bits: p.weight_bits,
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
        vec![
            PortField {
                name: "xi",
                width: self.slice_bits + 3,
                signed: true,
                frac_bits: 0,
            },
            PortField {
                name: "w",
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
        let b = self.slope_bits();
        let (a0, a1) = (signed(b, x[0]), signed(b, x[1]));
        let start = x[3] as u32;
        let o = self.unit.admissible_offset(x[4] as u32, x[2]);
        let s = x[5] as usize;
        vec![
            two(self.slice_bits + 3, self.unit.step(a0, start, o, s) as i64),
            self.unit.weight(a0, a1, start, o, s) as u64,
            o as u64,
        ]
    }
    fn bound_lsb(&self) -> BTreeMap<String, f64> {
        ["xi", "w", "o"]
            .into_iter()
            .map(|k| (k.to_string(), 0.0))
            .collect()
    }
    fn bound_formula(&self) -> String {
        "0 against the fixed-point DDA and divider; against the f64 ray the position error is (s+1)*2^-(S+1) + den*2^-W voxels (cube3_rtl::persp_template)".into()
    }
    /// Rays in order (`a0 ≤ a1`), both within `amax`, `amax < 2` (the
    /// unit's contract: a region's rays and the largest of its slopes).
    fn valid(&self, x: &[u64]) -> bool {
        let b = self.slope_bits();
        let (a0, a1) = (signed(b, x[0]), signed(b, x[1]));
        let m = x[2] as i64;
        let two_ = 2i64 << self.unit.params().shear_bits;
        a0 <= a1 && a0.abs() <= m && a1.abs() <= m && m < two_
    }
    fn corner(&self) -> Vec<Vec<u64>> {
        let p = self.unit.params();
        let one = 1i64 << p.shear_bits;
        let b = self.slope_bits();
        let wmax = mask(p.weight_bits);
        let smax = mask(self.slice_bits);
        let mut v = Vec::new();
        // Pairs of adjacent rays: a region's centre, its edges at |a| = 1,
        // the apron beyond, a pair straddling 0.
        let pairs = [
            (0, 0),
            (-1, 0),
            (0, 1),
            (-one, -one + 7),
            (one - 7, one),
            (one, one + one / 16),
            (-one - one / 16, -one),
            (one / 3, one / 3 + 97),
            (-one / 5, one / 7),
        ];
        for &(a0, a1) in &pairs {
            for &amax in &[a0.abs().max(a1.abs()), one - 1, one, one + one / 8] {
                let amax = amax.max(a0.abs()).max(a1.abs()) as u64;
                if amax >= 2 * one as u64 {
                    continue;
                }
                for &o in &[0, 1, wmax / 2, wmax] {
                    for &s in &[0, 1, smax / 2, smax] {
                        for &st in &[0, wmax / 2 + 1] {
                            v.push(vec![two(b, a0), two(b, a1), amax, st, o, s]);
                        }
                    }
                }
            }
        }
        v
    }
    fn random(&self, r: &mut SplitMix64) -> Vec<u64> {
        let p = self.unit.params();
        let one = 1i64 << p.shear_bits;
        let b = self.slope_bits();
        // A region: eye depth D, a ray column and its neighbour.
        let d = 1 + r.below(4 * (1 << self.slice_bits)) as i64;
        let lim = (one + one / d).min(2 * one - 1); // the apron's slope
        let a0 = r.below((2 * lim + 1) as u64) as i64 - lim;
        let a1 = (a0 + (one / d).max(1)).min(lim);
        let (a0, a1) = (a0.min(a1), a1);
        let amax = if r.chance(1, 3) {
            a0.abs().max(a1.abs())
        } else {
            lim.max(a0.abs()).max(a1.abs())
        };
        // Sub-pixel starts: 0 mostly, the passes' p/k, any W-bit value.
        let start = if r.chance(1, 2) {
            0
        } else {
            biased(r, p.weight_bits)
        };
        vec![
            two(b, a0),
            two(b, a1),
            amax as u64,
            start,
            biased(r, p.weight_bits),
            biased(r, self.slice_bits),
        ]
    }
}

/// The registry's entry.
pub static PERSP_TEMPLATE: UnitInfo = UnitInfo {
    name: "persp_template",
    description: "one entry of a perspective region's template (signed DDA, relative weight)",
    flags: "--shear-bits --weight-bits --slice-bits",
    verilog: &[(
        "persp_template.v",
        include_str!("../../hdl/persp_template.v"),
    )],
    from_flags: |f| {
        let unit = PerspTemplateUnit::new(TemplateParams {
            shear_bits: f.shear_bits,
            weight_bits: f.weight_bits,
        })?;
        Ok(Box::new(PerspTemplateUnitModel {
            unit,
            slice_bits: checked_slice_bits(f.slice_bits)?,
        }))
    },
    from_params: |p| {
        let unit = PerspTemplateUnit::new(TemplateParams {
            shear_bits: param_u32(p, "shear_bits")?,
            weight_bits: param_u32(p, "weight_bits")?,
        })?;
        Ok(Box::new(PerspTemplateUnitModel {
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
            Box::new(PerspTemplateUnitModel {
                unit: PerspTemplateUnit::new(p).expect("valid test parameters"),
                slice_bits: n,
            }) as Box<dyn UnitModel>
        })
        .collect()
    },
    regression: &[Regression {
        dir: "persp_template",
        count: 1000,
        seed: 1,
        flags: defaults,
    }],
    scene: false,
};
