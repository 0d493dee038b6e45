//! `shade`: SHADE with its per-view constants as ports.

use super::*;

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

pub(super) const SHADE_T: [&str; 9] = [
    "t00", "t01", "t02", "t10", "t11", "t12", "t20", "t21", "t22",
];
pub(super) const SHADE_LH: [&str; 6] = ["l0", "l1", "l2", "h0", "h1", "h2"];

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

fn shade_from_flags(f: &Flags) -> Result<Box<dyn UnitModel>, VectorError> {
    let n26 = match f.gradient.as_str() {
        "6" | "10" => false,
        "26" => true,
        g => {
            return Err(VectorError::Layout(format!(
                "gradient = {g:?}: allowed 6, 26, 10"
            )))
        }
    };
    let in_bits = f.sample_bits + if n26 { 5 } else { 1 };
    let in_frac = f.sample_frac + if n26 { 2 } else { 0 };
    let mut p = ShadeParams::new(in_bits, in_frac, f.alpha_bits);
    p.rsqrt_bits = f.rsqrt_bits;
    Ok(Box::new(ShadeUnit::new(p, f.shininess)?))
}

fn shade_from_params(p: &serde_json::Value) -> Result<Box<dyn UnitModel>, VectorError> {
    let sp = ShadeParams {
        in_bits: param_u32(p, "in_bits")?,
        in_frac: param_u32(p, "in_frac")?,
        coef_frac: param_u32(p, "coef_frac")?,
        grad_frac: param_u32(p, "grad_frac")?,
        light_frac: param_u32(p, "light_frac")?,
        rsqrt_bits: param_u32(p, "rsqrt_bits")?,
        rsqrt_frac: param_u32(p, "rsqrt_frac")?,
        alpha_bits: param_u32(p, "alpha_bits")?,
    };
    Ok(Box::new(ShadeUnit::new(sp, param_u32(p, "shininess")?)?))
}

/// The registry's entry.
pub static SHADE: UnitInfo = UnitInfo {
    name: "shade",
    description: "Phong shading from the ABC gradient, rsqrt-LUT normalization (§4)",
    flags: "--sample-bits --sample-frac --gradient 6|26|10 --alpha-bits --rsqrt-bits --shininess",
    verilog: &[("shade.v", include_str!("../../hdl/shade.v"))],
    from_flags: shade_from_flags,
    from_params: shade_from_params,
    // The tables are ROMs of combinational logic here; SHADE takes about two
    // minutes to synthesize.
    area: || vec![vec![("IN", 13), ("IF", 4), ("GG", 6), ("A", 12)]],
    area_model: Some(|v| {
        let mut p = ShadeParams::new(
            area_param(v, "IN", 13),
            area_param(v, "IF", 4),
            area_param(v, "A", 12),
        );
        p.grad_frac = area_param(v, "GG", p.grad_frac as i64);
        Ok(Box::new(ShadeUnit::new(p, 16)?))
    }),
    test_models: || {
        let mk = |p: ShadeParams, s| {
            Box::new(ShadeUnit::new(p, s).expect("valid test parameters")) as Box<dyn UnitModel>
        };
        vec![
            mk(ShadeParams::new(21, 4, 12), 16),
            mk(
                ShadeParams {
                    rsqrt_bits: 8,
                    ..ShadeParams::new(25, 6, 12)
                },
                64,
            ),
            mk(
                ShadeParams {
                    rsqrt_bits: 4,
                    coef_frac: 6,
                    light_frac: 5,
                    rsqrt_frac: 9,
                    ..ShadeParams::new(9, 2, 6)
                },
                3,
            ),
        ]
    },
    regression: &[
        Regression {
            dir: "shade",
            count: 1000,
            seed: 1,
            flags: defaults,
        },
        Regression {
            dir: "shade_g26",
            count: 1000,
            seed: 2,
            flags: |f| {
                f.gradient = "26".into();
                f.sample_bits = 12;
                f.shininess = 64;
                f.rsqrt_bits = 8;
            },
        },
    ],
    scene: true,
};
