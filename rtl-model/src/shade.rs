//! SHADE — Phong shading of a classified sample from its ABC gradient
//! (paper §4; `docs/shade.md`).
//!
//! Datapath, per sample:
//! 1. **Transform.** `g = T·D`: the ABC unit's three sheared-space
//!    differences `D = (du, dv, dr)` times the per-view 3×3 matrix
//!    `T = S⁻¹·M⁻¹` of `cube3_core::gradient::Stencil::transform_rows`
//!    (signed coefficients, `F_T` fraction bits, `|t| < 2`), rounded
//!    half-up to `G_g` fraction bits: the gradient in the permuted object
//!    frame, data units per world unit. `S` is the view's voxel scale
//!    (`cube3_core::view::View::scale`, every component ≥ 1): for
//!    anisotropic voxels it divides row `k` by the spacing along permuted
//!    axis `k`, so no width changes and the bound below (which uses this
//!    view's actual coefficient errors `|t̃ − t|`) holds as stated; for
//!    isotropic voxels `S = I` and `T = M⁻¹`.
//! 2. **Magnitude.** `q = g·g`, exact (the square of `|g|`, `2·G_g` fraction
//!    bits). Gradient-modulated opacity reads its magnitude bin from `q` by
//!    comparing with host-computed squared bin edges (exact, no root).
//! 3. **Normalization: reciprocal square root LUT.** The smallest even shift
//!    `k ≥ 0` with `q >> k < 2^R`; the mantissa `m = round(q / 2^k)` (half-up,
//!    `m ≤ 2^R`) indexes a table of `2^R + 1` entries
//!    `RSQ[m] = round(2^P / √m)` (`RSQ[0] = 0`), so
//!    `1/|g_raw| ≈ RSQ[m] · 2^-(P + k/2)`. A zero gradient (`q = 0`) gives
//!    diffuse and specular exactly 0: only the ambient term remains.
//! 4. **Dot products.** `diff = |g·L| / |g|`, `nh = |g·H| / |g|` (two-sided:
//!    the sign of a density gradient says nothing about which side is lit),
//!    with `L`, `H` the light and half-way unit vectors in the permuted frame
//!    (`F_L` fraction bits): `round(|g·L| · RSQ[m] / 2^(F_L + P + k/2 − A))`,
//!    clamped to `2^A` (1.0). `A` = the CLASSIFY opacity fraction bits.
//! 5. **Specular power.** `spec = SPC[nh]`, a table of `2^A + 1` entries
//!    `round((i/2^A)^n · 2^A)`.
//! 6. **Colour.** `I = ka + round(kd·diff / 2^A)`,
//!    `S = round(ks·spec / 2^A)`, and per premultiplied channel
//!    `c' = min(α, round(c·I / 2^A) + round(α·S / 2^A))`; `α` passes
//!    unchanged. `ka, kd, ks` are `A`-fraction-bit coefficients.
//!
//! # Error bound (against the f64 twin `cube3_golden::shade`, per input)
//! Values in `[0, 1]`, `h = 2^-(A+1)`; [`Shade::bound_lsb`] gives it in
//! output LSBs for one input, from the input's exact gradient and dot
//! products and the view's quantized constants.
//! - **Gradient.** Component `j` of the rounded gradient is off by at most
//!   `e_j = ½ + Σ_i |t̃_ji − t_ji|·|D_i| · 2^G_g` g LSBs (rounding, and this
//!   view's coefficient errors); `E = √(Σ e_j²)`. Its direction turns by an
//!   angle `θ` with `sin θ ≤ s = E / |g_raw|`.
//! - **Dot products.** For `x = |ĝ·L|` exact (`φ` its angle),
//!   `|cos(φ ± θ) − cos φ| ≤ s·sin φ + s²·cos φ`, so
//!   `Δdiff ≤ min(1, s·√(1 − x²) + s²·x + δl + ε·min(1 + δl, x + …) + h)`
//!   with `δl = |L̃ − L|` (this view's quantized light) and `ε` the rsqrt
//!   LUT's relative error over the `q = |g̃|²` this input can give
//!   ([`Shade::rsqrt_eps`]; at most `2^-R + 2^-(P − R/2 + 1)` to first
//!   order). `Δnh` likewise with `H` and `y = |ĝ·H|`. Near the highlight
//!   (`y → 1`) the direction error enters only as `s²`.
//! - **Specular.** `|a^n − b^n| ≤ n·max(a, b)^(n−1)·|a − b|`:
//!   `Δspec ≤ min(1, n·min(1, y + Δnh)^(n−1)·Δnh + h)`.
//! - **Colour.** With `δk` the coefficients' quantization errors:
//!   `ΔI ≤ δka + δkd·x + h + (kd + δkd)·Δdiff`,
//!   `ΔS ≤ δks·y^n + h + (ks + δks)·Δspec`, and
//!   `Δc' ≤ c·ΔI + α·ΔS + 2h` (`min(α, ·)` only shrinks it).
//!
//! `cube3 bounds --unit shade` prints the largest of this bound and the
//! largest measured error per gradient magnitude and range of `n·H`
//! (random inputs, then a climb from the worst ones): stated/measured is
//! between 1.2 and 2 at every row. The unit's manifest bound
//! ([`Shade::bound_lsb_for`]) is the coarser range-wide form: `s` at its
//! largest (`2·√3·½/|g_raw|`), `ε`, and `n·Δnh` for the specular term.
//!
//! The bound grows as `1/|g|`: a gradient of a few LSBs has no reliable
//! direction, in hardware as in any fixed-point design.

use crate::classify::Rgba;
use crate::fx::{shift_round, ParamError, Quant, QuantEvent};

/// Default fraction bits of the transform coefficients.
pub const DEFAULT_COEF_FRAC: u32 = 14;
/// Default fraction bits of the light and half-way vectors.
pub const DEFAULT_LIGHT_FRAC: u32 = 14;
/// Default rsqrt LUT index bits.
pub const DEFAULT_RSQRT_BITS: u32 = 12;
/// Default rsqrt LUT entry fraction bits.
pub const DEFAULT_RSQRT_FRAC: u32 = 18;

/// SHADE parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Params {
    /// Signed width of the ABC differences `du, dv, dr`, 2..=32.
    pub in_bits: u32,
    /// Their fraction bits (the ABC `out_frac`), `0..in_bits`.
    pub in_frac: u32,
    /// F_T: fraction bits of the transform coefficients, 1..=20 (default 14).
    pub coef_frac: u32,
    /// G_g: fraction bits of the gradient `g`, `0..=in_frac + coef_frac`
    /// (default `in_frac + 2`).
    pub grad_frac: u32,
    /// F_L: fraction bits of `L` and `H`, 1..=20 (default 14).
    pub light_frac: u32,
    /// R: rsqrt LUT index bits, 2..=16 (default 12).
    pub rsqrt_bits: u32,
    /// P: rsqrt LUT entry fraction bits, `R/2 + 1..=30` (default 18).
    pub rsqrt_frac: u32,
    /// A: opacity/colour fraction bits (CLASSIFY's), 1..=15.
    pub alpha_bits: u32,
}

impl Params {
    /// The defaults for ABC differences of `in_bits` / `in_frac` and colours
    /// of `alpha_bits`.
    pub fn new(in_bits: u32, in_frac: u32, alpha_bits: u32) -> Params {
        Params {
            in_bits,
            in_frac,
            coef_frac: DEFAULT_COEF_FRAC,
            grad_frac: in_frac + 2,
            light_frac: DEFAULT_LIGHT_FRAC,
            rsqrt_bits: DEFAULT_RSQRT_BITS,
            rsqrt_frac: DEFAULT_RSQRT_FRAC,
            alpha_bits,
        }
    }
}

/// The Phong coefficients, `[0, 1]` each (`ambient + diffuse ≤ 1` keeps an
/// unlit colour's scale), and the specular exponent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Phong {
    /// Ambient coefficient.
    pub ambient: f64,
    /// Diffuse coefficient.
    pub diffuse: f64,
    /// Specular coefficient.
    pub specular: f64,
    /// Specular exponent, 1..=128.
    pub shininess: u32,
}

/// What the per-input bound ([`Shade::bound_lsb_at`]) depends on, besides
/// the leaf: the exact gradient, the errors its rounding and the view's
/// quantization leave, and the exact dot products.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundInput {
    /// `|g_raw|`, the exact gradient's length in g LSBs.
    pub g_norm: f64,
    /// The length of the rounded gradient's error vector, g LSBs.
    pub e_g: f64,
    /// `|L_q − L|`, `|H_q − H|`: the quantized light and half-way vectors' errors.
    pub dl: f64,
    /// See `dl`.
    pub dh: f64,
    /// `|k_q − k|` of ambient, diffuse, specular.
    pub dk: [f64; 3],
    /// `|ĝ·L|`, exact.
    pub diff: f64,
    /// `|ĝ·H|`, exact.
    pub nh: f64,
}

/// Per-view constants, computed on the host once per frame: the quantized
/// transform, light and half-way vectors, coefficients and the specular
/// table, with the exact values they came from (for the twin and the bound).
#[derive(Debug, Clone, PartialEq)]
pub struct ShadeView {
    /// `T` raw, `F_T` fraction bits, row-major.
    pub t: [[i64; 3]; 3],
    /// `L` raw, `F_L` fraction bits.
    pub l: [i64; 3],
    /// `H` raw.
    pub h: [i64; 3],
    /// `ka, kd, ks` raw, `A` fraction bits.
    pub k: [u32; 3],
    /// The specular table, `2^A + 1` entries.
    pub spc: Vec<u32>,
    /// Exact `T`.
    pub t_f64: [[f64; 3]; 3],
    /// Exact unit `L`.
    pub l_f64: [f64; 3],
    /// Exact unit `H`.
    pub h_f64: [f64; 3],
    /// Exact coefficients.
    pub phong: Phong,
}

/// What one evaluation computed (the unit's internal signals).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ShadeTrace {
    /// The gradient, `G_g` fraction bits.
    pub g: [i64; 3],
    /// `|g|²` raw.
    pub q: u128,
    /// RSQ index and the half shift `k/2`.
    pub m: u32,
    /// `k / 2`.
    pub half_shift: u32,
    /// `|n·L|`, `A` fraction bits.
    pub diff: u32,
    /// `|n·H|`.
    pub nh: u32,
    /// `SPC[nh]`.
    pub spec: u32,
    /// The shaded sample.
    pub out: Rgba,
}

/// SHADE of sixteen samples at a time in vector lanes, for one view
/// ([`Shade::lanes16`]).
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
pub struct Lanes16<'a> {
    tok: crate::isa::Avx2,
    c: crate::isa::x86::Shade16<'a>,
}

/// (Off x86-64 there are no lanes: [`Shade::lanes16`] is `None`, and
/// nothing else makes one.)
#[cfg(not(target_arch = "x86_64"))]
#[derive(Clone, Copy)]
pub struct Lanes16<'a>(std::marker::PhantomData<&'a ()>);

impl Lanes16<'_> {
    /// For each `k` with bit `k` of `live`, `dst[k]` is
    /// [`Shade::eval`]`(sv, d[.][k], leaves[k]).out` (with `d[.][k]` as
    /// `i64`) shifted left by `widen`; the others are `[0; 4]`. Whether any
    /// live sample's colour is not `[0; 4]`.
    #[inline(always)]
    pub fn shade(
        &self,
        d: &[[i32; 16]; 3],
        leaves: &[Rgba; 16],
        live: u32,
        dst: &mut [[u32; 4]; 16],
    ) -> bool {
        #[cfg(target_arch = "x86_64")]
        return crate::isa::x86::shade16(self.tok, &self.c, d, leaves, live, dst);
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = (d, leaves, live, dst);
            unreachable!("Shade::lanes16 makes no Lanes16 off x86-64")
        }
    }
}

/// The SHADE unit with its rsqrt table.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Shade {
    params: Params,
    rsq: Vec<u64>,
    /// Whether every intermediate of steps 2–4 fits 64-bit integers at
    /// these widths (see [`Shade::fits_64`]): the same arithmetic is then
    /// done in `u64`/`i64` instead of 128-bit.
    narrow: bool,
    /// [`Shade::lanes_fit`], decided once.
    lanes: bool,
}

impl Shade {
    /// Validate and build (fills the rsqrt table).
    pub fn new(params: Params) -> Result<Shade, ParamError> {
        let p = &params;
        ParamError::check("in_bits", p.in_bits as i64, 2, 32)?;
        ParamError::check("in_frac", p.in_frac as i64, 0, p.in_bits as i64 - 1)?;
        ParamError::check("coef_frac", p.coef_frac as i64, 1, 20)?;
        ParamError::check(
            "grad_frac",
            p.grad_frac as i64,
            0,
            (p.in_frac + p.coef_frac) as i64,
        )?;
        ParamError::check("light_frac", p.light_frac as i64, 1, 20)?;
        ParamError::check("rsqrt_bits", p.rsqrt_bits as i64, 2, 16)?;
        ParamError::check(
            "rsqrt_frac",
            p.rsqrt_frac as i64,
            (p.rsqrt_bits / 2 + 1) as i64,
            30,
        )?;
        ParamError::check("alpha_bits", p.alpha_bits as i64, 1, 15)?;
        if p.light_frac + p.rsqrt_frac <= p.alpha_bits {
            return Err(ParamError::OutOfRange {
                name: "rsqrt_frac",
                value: p.rsqrt_frac as i64,
                min: (p.alpha_bits + 1 - p.light_frac.min(p.alpha_bits)) as i64,
                max: 30,
                why: "; light_frac + rsqrt_frac must exceed alpha_bits".into(),
            });
        }
        let pf = (p.rsqrt_frac as f64).exp2();
        let rsq = (0..=(1u64 << p.rsqrt_bits))
            .map(|m| {
                if m == 0 {
                    0
                } else {
                    (pf / (m as f64).sqrt()).round() as u64
                }
            })
            .collect();
        let narrow = Shade::fits_64(p);
        let lanes =
            narrow && Shade::grad_bound_bits(p) <= 25 && p.light_frac <= 20 && p.rsqrt_frac <= 30;
        Ok(Shade {
            params,
            rsq,
            narrow,
            lanes,
        })
    }

    /// Whether steps 2–4 fit 64-bit integers. With
    /// `s = in_frac + coef_frac − grad_frac`, `|g| ≤ 2^G` for
    /// `G = coef_frac + in_bits + 2 − s` (`|t| < 2^(F_T+1)`, `|D| ≤ 2^(in_bits−1)`,
    /// three terms); so `q < 3·2^(2G)` needs `2G + 2 ≤ 63`, and the dot
    /// product times an RSQ entry (`≤ 2^P`), `< 3·2^(G + F_L + P)` with its
    /// rounding half, needs `G + F_L + P + 2 ≤ 63`.
    fn fits_64(p: &Params) -> bool {
        let g = Shade::grad_bound_bits(p);
        2 * g + 2 <= 63 && g + (p.light_frac + p.rsqrt_frac) as i64 + 2 <= 63
    }

    /// `G` of [`Shade::fits_64`]: `|g| ≤ 2^G`.
    fn grad_bound_bits(p: &Params) -> i64 {
        (p.coef_frac + p.in_bits + 2) as i64 - (p.in_frac + p.coef_frac - p.grad_frac) as i64
    }

    /// Whether steps 2–4 may run four samples at a time in 64-bit vector
    /// lanes ([`Shade::normalize4`]): the 64-bit path applies, `|g| ≤ 2^G`
    /// ([`Shade::fits_64`]'s `G`) with `G ≤ 25` (so each component is below
    /// `2^31` and `q < 3·2^(2G) < 2^52`), `F_L ≤ 20` (`|L|, |H| ≤ 2^F_L`) and
    /// RSQ entries below `2^32` (`P ≤ 30`: `RSQ[1] = 2^P`). The default
    /// widths fit for 8-bit data with every gradient method and for 16-bit
    /// data with the 6- and 10-neighbour ones.
    pub fn lanes_fit(&self) -> bool {
        self.lanes
    }

    /// Steps 2–4 of four gradients (`|n·L|`, `|n·H|` each, `A` fraction
    /// bits): the same integers as [`Shade::eval_gradient`]'s, in AVX2 lanes
    /// with `tok` (when [`Shade::lanes_fit`]), else one by one.
    #[inline(always)]
    pub fn normalize4(
        &self,
        tok: Option<crate::isa::Avx2>,
        sv: &ShadeView,
        g: &[[i64; 4]; 3],
    ) -> ([u32; 4], [u32; 4]) {
        #[cfg(target_arch = "x86_64")]
        if let Some(tok) = tok.filter(|_| self.lanes_fit()) {
            let p = &self.params;
            let base = p.light_frac + p.rsqrt_frac - p.alpha_bits;
            let one = 1u64 << p.alpha_bits;
            return crate::isa::x86::normalize4(
                tok,
                g,
                sv.l,
                sv.h,
                &self.rsq,
                p.rsqrt_bits,
                base,
                one,
            );
        }
        let _ = tok;
        let (mut diff, mut nh) = ([0; 4], [0; 4]);
        for k in 0..4 {
            let gk = [g[0][k], g[1][k], g[2][k]];
            let (_, _, _, d, n) = if self.narrow {
                self.normalize_64(sv, gk)
            } else {
                self.normalize_128(sv, gk)
            };
            (diff[k], nh[k]) = (d, n);
        }
        (diff, nh)
    }

    /// Whether [`Shade::shade16`] runs in vector lanes for view `sv`:
    /// [`Shade::lanes_fit`], every coefficient of `T` below `2^(F_T + 1)` in
    /// magnitude (as [`Shade::view`] makes them; the bound of
    /// [`Shade::lanes_fit`] assumes it), a step-1 shift of at most 32 and
    /// the specular table of `2^A + 1` entries.
    pub fn lanes16_fit(&self, sv: &ShadeView) -> bool {
        let p = &self.params;
        self.lanes
            && p.in_frac + p.coef_frac - p.grad_frac <= 32
            && sv
                .t
                .iter()
                .flatten()
                .all(|&c| c.unsigned_abs() < 1 << (p.coef_frac + 1))
            && sv.spc.len() > 1 << p.alpha_bits
    }

    /// SHADE, steps 1–6, sixteen samples at a time in AVX2 lanes for view
    /// `sv` with tree nodes `widen` bits wider than leaves: `None` without
    /// `tok`, unless [`Shade::lanes16_fit`], or off x86-64 (the caller shades
    /// one by one); see [`Lanes16::shade`].
    #[inline]
    pub fn lanes16<'a>(
        &'a self,
        tok: Option<crate::isa::Avx2>,
        sv: &'a ShadeView,
        widen: u32,
    ) -> Option<Lanes16<'a>> {
        #[cfg(target_arch = "x86_64")]
        if let Some(tok) = tok.filter(|_| self.lanes16_fit(sv)) {
            let p = &self.params;
            let c = crate::isa::x86::Shade16::new(crate::isa::x86::Shade16Params {
                t: sv.t,
                l: sv.l,
                h: sv.h,
                k: sv.k,
                spc: &sv.spc,
                rsq: &self.rsq,
                in_bits: p.in_bits,
                grad_shift: p.in_frac + p.coef_frac - p.grad_frac,
                rsqrt_bits: p.rsqrt_bits,
                base: p.light_frac + p.rsqrt_frac - p.alpha_bits,
                alpha_bits: p.alpha_bits,
                widen,
            })?;
            return Some(Lanes16 { tok, c });
        }
        let _ = (tok, sv, widen);
        None
    }

    /// Steps 5–6 alone: the shaded sample of `leaf` from `|n·L|` and `|n·H|`
    /// (as [`Shade::eval_gradient`]'s `out`).
    #[inline(always)]
    pub fn colour_out(&self, sv: &ShadeView, leaf: Rgba, diff: u32, nh: u32) -> Rgba {
        self.colour(sv, [0; 3], leaf, (0, 0, 0, diff, nh)).out
    }

    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The rsqrt table (`2^R + 1` entries, `P` fraction bits).
    pub fn rsqrt_table(&self) -> &[u64] {
        &self.rsq
    }

    /// Width of an RSQ entry in bits (`RSQ[1] = 2^P`).
    pub fn rsqrt_entry_bits(&self) -> u32 {
        self.params.rsqrt_frac + 1
    }

    /// Quantize the per-view constants. `t`: the stencil's `M⁻¹` (rows);
    /// `light`, `half`: unit vectors in the permuted frame.
    pub fn view(
        &self,
        t: [[f64; 3]; 3],
        light: [f64; 3],
        half: [f64; 3],
        phong: Phong,
    ) -> Result<ShadeView, ParamError> {
        let p = &self.params;
        let ft = (p.coef_frac as f64).exp2();
        for row in &t {
            for &c in row {
                if !c.is_finite() || c.abs() >= 2.0 {
                    return Err(ParamError::OutOfRange {
                        name: "transform coefficient",
                        value: c as i64,
                        min: -1,
                        max: 1,
                        why: format!("; {c} needs |t| < 2"),
                    });
                }
            }
        }
        for (name, v) in [
            ("ambient", phong.ambient),
            ("diffuse", phong.diffuse),
            ("specular", phong.specular),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(ParamError::OutOfRange {
                    name,
                    value: v as i64,
                    min: 0,
                    max: 1,
                    why: format!("; {v} is not in [0, 1]"),
                });
            }
        }
        ParamError::check("shininess", phong.shininess as i64, 1, 128)?;
        let unit = |v: [f64; 3]| {
            let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            v.map(|x| if n > 0.0 { x / n } else { 0.0 })
        };
        let (l_f64, h_f64) = (unit(light), unit(half));
        let fl = (p.light_frac as f64).exp2();
        let q = |v: [f64; 3]| v.map(|x| (x * fl).round() as i64);
        let a = (p.alpha_bits as f64).exp2();
        let spc = self.specular_table(phong.shininess);
        Ok(ShadeView {
            t: t.map(|r| r.map(|c| (c * ft).round() as i64)),
            l: q(l_f64),
            h: q(h_f64),
            k: [phong.ambient, phong.diffuse, phong.specular].map(|c| (c * a).round() as u32),
            spc,
            t_f64: t,
            l_f64,
            h_f64,
            phong,
        })
    }

    /// Per-view constants given raw, as a testbench drives them (vectors):
    /// the exact values are the raw ones scaled (no quantization), `L` and
    /// `H` taken as given (not renormalized).
    pub fn view_raw(
        &self,
        t: [[i64; 3]; 3],
        l: [i64; 3],
        h: [i64; 3],
        k: [u32; 3],
        shininess: u32,
    ) -> Result<ShadeView, ParamError> {
        let p = &self.params;
        ParamError::check("shininess", shininess as i64, 1, 128)?;
        let a = (p.alpha_bits as f64).exp2();
        let ft = (p.coef_frac as f64).exp2();
        let fl = (p.light_frac as f64).exp2();
        Ok(ShadeView {
            t,
            l,
            h,
            k,
            spc: self.specular_table(shininess),
            t_f64: t.map(|r| r.map(|c| c as f64 / ft)),
            l_f64: l.map(|c| c as f64 / fl),
            h_f64: h.map(|c| c as f64 / fl),
            phong: Phong {
                ambient: k[0] as f64 / a,
                diffuse: k[1] as f64 / a,
                specular: k[2] as f64 / a,
                shininess,
            },
        })
    }

    /// The specular table `SPC[i] = round((i/2^A)^n · 2^A)`, `2^A + 1` entries.
    pub fn specular_table(&self, shininess: u32) -> Vec<u32> {
        let one = 1u32 << self.params.alpha_bits;
        let a = one as f64;
        (0..=one)
            .map(|i| ((i as f64 / a).powi(shininess as i32) * a).round() as u32)
            .collect()
    }

    /// The range-wide colour bound in output LSBs (the manifest's): the
    /// per-input bound's worst case over directions, with
    /// `Δdiff ≤ min(1, δn + dl + ε·(1 + δn + dl) + h)`, `δn = 2·√3·e_g/|g_raw|`,
    /// `Δspec ≤ min(1, n·Δdiff + h)` and
    /// `c·(kd·Δdiff + 3h) + α·(ks·Δspec + 2h) + 2h`, from `g_norm = |g_raw|`,
    /// `e_g` the per-component gradient error (g LSBs), `dl` the
    /// light-vector error, `c`, `alpha` in `[0, 1]`.
    pub fn bound_lsb_for(
        &self,
        phong: &Phong,
        g_norm: f64,
        e_g: f64,
        dl: f64,
        c: f64,
        alpha: f64,
    ) -> f64 {
        let p = &self.params;
        let a = (p.alpha_bits as f64).exp2();
        let hlsb = 0.5 / a;
        let dn = if g_norm > 0.0 {
            2.0 * 3f64.sqrt() * e_g / g_norm
        } else {
            f64::INFINITY
        };
        let r = p.rsqrt_bits as f64;
        let eps = (-r).exp2() + (-(p.rsqrt_frac as f64 - r / 2.0 + 1.0)).exp2();
        let ddiff = (dn + dl + eps * (1.0 + dn + dl) + hlsb).min(1.0);
        let dspec = (phong.shininess as f64 * ddiff + hlsb).min(1.0);
        (c * (phong.diffuse * ddiff + 3.0 * hlsb)
            + alpha * (phong.specular * dspec + 2.0 * hlsb)
            + 2.0 * hlsb)
            * a
    }

    /// Step 1: the gradient from the ABC differences.
    #[inline(always)]
    pub fn gradient(&self, sv: &ShadeView, d: [i64; 3]) -> [i64; 3] {
        let p = &self.params;
        let sh = p.in_frac + p.coef_frac - p.grad_frac;
        let d = d.map(|x| sign_extend(x, p.in_bits));
        let row = |r: &[i64; 3]| {
            shift_round(r[0] * d[0] + r[1] * d[1] + r[2] * d[2], sh, Quant::HalfUp).0
        };
        [row(&sv.t[0]), row(&sv.t[1]), row(&sv.t[2])]
    }

    /// Step 3: RSQ index and half shift of `q`.
    #[inline(always)]
    pub fn rsqrt_index(&self, q: u128) -> (u32, u32) {
        let r = self.params.rsqrt_bits;
        // The smallest even k with q >> k < 2^R: q needs `bits` bits.
        let bits = 128 - q.leading_zeros();
        let k = if bits <= r {
            0
        } else {
            (bits - r).next_multiple_of(2)
        };
        debug_assert!(q >> k < 1u128 << r && (k == 0 || q >> (k - 2) >= 1u128 << r));
        let m = if k == 0 {
            q
        } else {
            (q + (1u128 << (k - 1))) >> k
        };
        (m as u32, k / 2)
    }

    /// `|dot| / |g|` in `A` fraction bits, clamped to 1.0.
    #[inline(always)]
    fn normalized(&self, dot: i128, m: u32, half_shift: u32) -> u32 {
        let p = &self.params;
        let one = 1u128 << p.alpha_bits;
        let sh = p.light_frac + p.rsqrt_frac + half_shift - p.alpha_bits;
        let x = dot.unsigned_abs() * self.rsq[m as usize] as u128;
        (((x + (1u128 << (sh - 1))) >> sh).min(one)) as u32
    }

    /// Shade one classified sample `leaf` with the ABC differences `d`.
    pub fn eval(&self, sv: &ShadeView, d: [i64; 3], leaf: Rgba) -> ShadeTrace {
        let g = self.gradient(sv, d);
        self.eval_gradient(sv, g, leaf)
    }

    /// Steps 2–6 from a gradient computed by [`Shade::gradient`].
    #[inline(always)]
    pub fn eval_gradient(&self, sv: &ShadeView, g: [i64; 3], leaf: Rgba) -> ShadeTrace {
        let (q, m, hs, diff, nh) = if self.narrow {
            self.normalize_64(sv, g)
        } else {
            self.normalize_128(sv, g)
        };
        self.colour(sv, g, leaf, (q, m, hs, diff, nh))
    }

    /// Steps 2–4 in 128-bit arithmetic: `(q, m, k/2, diff, nh)`.
    #[inline(always)]
    fn normalize_128(&self, sv: &ShadeView, g: [i64; 3]) -> (u128, u32, u32, u32, u32) {
        let q: u128 = g.iter().map(|&x| (x as i128 * x as i128) as u128).sum();
        let (m, hs) = self.rsqrt_index(q);
        let dot = |v: &[i64; 3]| {
            g[0] as i128 * v[0] as i128 + g[1] as i128 * v[1] as i128 + g[2] as i128 * v[2] as i128
        };
        let (diff, nh) = if q == 0 {
            (0, 0)
        } else {
            (
                self.normalized(dot(&sv.l), m, hs),
                self.normalized(dot(&sv.h), m, hs),
            )
        };
        (q, m, hs, diff, nh)
    }

    /// [`Shade::normalize_128`] in 64-bit arithmetic, for widths where every
    /// intermediate fits ([`Shade::fits_64`]): the same integers.
    #[inline(always)]
    fn normalize_64(&self, sv: &ShadeView, g: [i64; 3]) -> (u128, u32, u32, u32, u32) {
        let p = &self.params;
        let q = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]) as u64;
        if q == 0 {
            return (0, 0, 0, 0, 0);
        }
        // Step 3 as in `rsqrt_index`.
        let r = p.rsqrt_bits;
        let bits = 64 - q.leading_zeros();
        let k = if bits <= r {
            0
        } else {
            (bits - r).next_multiple_of(2)
        };
        let m = if k == 0 {
            q
        } else {
            (q + (1u64 << (k - 1))) >> k
        } as u32;
        let hs = k / 2;
        // Step 4 as in `normalized`.
        let one = 1u64 << p.alpha_bits;
        let sh = p.light_frac + p.rsqrt_frac + hs - p.alpha_bits;
        let rsq = self.rsq[m as usize];
        let norm = |v: &[i64; 3]| {
            let dot = g[0] * v[0] + g[1] * v[1] + g[2] * v[2];
            let x = dot.unsigned_abs() * rsq;
            ((x + (1u64 << (sh - 1))) >> sh).min(one) as u32
        };
        (q as u128, m, hs, norm(&sv.l), norm(&sv.h))
    }

    /// Steps 5–6.
    #[inline(always)]
    fn colour(
        &self,
        sv: &ShadeView,
        g: [i64; 3],
        leaf: Rgba,
        (q, m, hs, diff, nh): (u128, u32, u32, u32, u32),
    ) -> ShadeTrace {
        let a = self.params.alpha_bits;
        let spec = sv.spc[nh as usize];
        let round = |x: u64| ((x + (1u64 << (a - 1))) >> a) as u32;
        let i = sv.k[0] + round(sv.k[1] as u64 * diff as u64);
        let s = round(sv.k[2] as u64 * spec as u64);
        let alpha = leaf[0];
        let hl = round(alpha as u64 * s as u64);
        let c = |x: u32| (round(x as u64 * i as u64) + hl).min(alpha);
        ShadeTrace {
            g,
            q,
            m,
            half_shift: hs,
            diff,
            nh,
            spec,
            out: [alpha, c(leaf[1]), c(leaf[2]), c(leaf[3])],
        }
    }

    /// What every rounding of one evaluation did (for vector coverage):
    /// stages `gradient` (three), `rsqrt` (the mantissa, when `k > 0`),
    /// `dot` (two, `overflow` = clamped to 1.0) and `colour` (`I`, `S`, the
    /// highlight and three channels). All round half-up.
    pub fn rounding_events(
        &self,
        sv: &ShadeView,
        d: [i64; 3],
        leaf: Rgba,
    ) -> Vec<(&'static str, QuantEvent)> {
        let p = &self.params;
        let ev = |x: u128, k: u32| -> QuantEvent {
            if k == 0 {
                return QuantEvent::default();
            }
            let r = x & ((1u128 << k) - 1);
            let half = 1u128 << (k - 1);
            QuantEvent {
                inexact: r != 0,
                tie: r == half,
                rounded_up: r >= half,
                overflow: false,
            }
        };
        let mut out = Vec::with_capacity(12);
        let sh = p.in_frac + p.coef_frac - p.grad_frac;
        let dd = d.map(|x| sign_extend(x, p.in_bits));
        for r in &sv.t {
            let acc = r[0] * dd[0] + r[1] * dd[1] + r[2] * dd[2];
            out.push(("gradient", shift_round(acc, sh, Quant::HalfUp).1));
        }
        let tr = self.eval(sv, d, leaf);
        let (k, a) = (2 * tr.half_shift, p.alpha_bits);
        if k > 0 {
            out.push(("rsqrt", ev(tr.q, k)));
        }
        if tr.q > 0 {
            let dsh = p.light_frac + p.rsqrt_frac + tr.half_shift - a;
            for v in [&sv.l, &sv.h] {
                let dot = tr.g[0] as i128 * v[0] as i128
                    + tr.g[1] as i128 * v[1] as i128
                    + tr.g[2] as i128 * v[2] as i128;
                let x = dot.unsigned_abs() * self.rsq[tr.m as usize] as u128;
                let mut e = ev(x, dsh);
                e.overflow = (x + (1u128 << (dsh - 1))) >> dsh > 1u128 << a;
                out.push(("dot", e));
            }
        }
        let kd = sv.k[1] as u128 * tr.diff as u128;
        let i = sv.k[0] as u128 + ((kd + (1 << (a - 1))) >> a);
        let ks = sv.k[2] as u128 * tr.spec as u128;
        let sp = (ks + (1 << (a - 1))) >> a;
        let hl = leaf[0] as u128 * sp;
        out.push(("colour", ev(kd, a)));
        out.push(("colour", ev(ks, a)));
        out.push(("colour", ev(hl, a)));
        for c in &leaf[1..] {
            out.push(("colour", ev(*c as u128 * i, a)));
        }
        out
    }

    /// Gradient magnitude bin for gradient-modulated opacity: the number of
    /// `edges_sq` (squared bin edges in `q`'s raw units, increasing) that are
    /// `≤ q`.
    #[inline(always)]
    pub fn magnitude_bin(q: u128, edges_sq: &[u128]) -> usize {
        edges_sq.partition_point(|&e| e <= q)
    }

    /// Squared raw bin edges of `edges` (data units per voxel).
    pub fn edges_sq(&self, edges: &[f64]) -> Vec<u128> {
        let s = (self.params.grad_frac as f64).exp2();
        edges
            .iter()
            .map(|e| ((e * s) * (e * s)).ceil() as u128)
            .collect()
    }

    /// The stated error bound of each output colour channel against the f64
    /// twin, in output LSBs, for differences `d` (raw) and leaf `leaf`: the
    /// per-input formula of the module docs ([`Shade::bound_lsb_at`]), at the
    /// exact `diff` and `nh` of this input. Alpha is exact.
    pub fn bound_lsb(&self, sv: &ShadeView, d: [i64; 3], leaf: Rgba) -> [f64; 3] {
        let p = &self.params;
        let a = (p.alpha_bits as f64).exp2();
        let din = d.map(|x| x as f64 / (p.in_frac as f64).exp2());
        let gs = (p.grad_frac as f64).exp2();
        // Each gradient component: ½ LSB of rounding plus what this view's
        // quantized coefficients are off, times |D|.
        let ft = (p.coef_frac as f64).exp2();
        let e_g = (0..3)
            .map(|j| {
                let c: f64 = (0..3)
                    .map(|i| (sv.t[j][i] as f64 / ft - sv.t_f64[j][i]).abs() * din[i].abs())
                    .sum();
                (0.5 + c * gs).powi(2)
            })
            .sum::<f64>()
            .sqrt();
        let g = sv
            .t_f64
            .map(|r| r[0] * din[0] + r[1] * din[1] + r[2] * din[2]);
        let n = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
        let gn = n * gs;
        let cos = |v: [f64; 3]| {
            if n > 0.0 {
                ((g[0] * v[0] + g[1] * v[1] + g[2] * v[2]) / n)
                    .abs()
                    .min(1.0)
            } else {
                0.0
            }
        };
        // This view's quantization errors: of L and H (vector lengths), and
        // of the three coefficients (values).
        let fl = (p.light_frac as f64).exp2();
        let verr = |q: &[i64; 3], x: &[f64; 3]| {
            (0..3)
                .map(|k| (q[k] as f64 / fl - x[k]).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        let dl = verr(&sv.l, &sv.l_f64);
        let dh = verr(&sv.h, &sv.h_f64);
        let ph = &sv.phong;
        let dk = [ph.ambient, ph.diffuse, ph.specular]
            .iter()
            .zip(&sv.k)
            .map(|(x, &q)| (q as f64 / a - x).abs())
            .collect::<Vec<_>>();
        let al = leaf[0] as f64 / a;
        let (diff, nh) = (cos(sv.l_f64), cos(sv.h_f64));
        let e = BoundInput {
            g_norm: gn,
            e_g,
            dl,
            dh,
            dk: [dk[0], dk[1], dk[2]],
            diff,
            nh,
        };
        [1, 2, 3].map(|k| self.bound_lsb_at(ph, &e, leaf[k] as f64 / a, al))
    }

    /// The rsqrt LUT's relative error `|RSQ[m]·2^-(P+k/2)·√q − 1|` for any
    /// `q` in `[q_lo, q_hi]` (`q_lo ≥ 1`): over the even shifts `k` the range
    /// takes, the mantissa's rounding `m·2^k = q·(1 + δ)`, `|δ| ≤ 2^(k−1)/q`,
    /// gives `(1 − |δ|)^-½ − 1`; the entry's `RSQ[m] = round(2^P/√m)` gives
    /// `η ≤ ½√m / (2^P − ½√m)`; together `μ + η + μη`. To first order that
    /// is the module docs' `ε = 2^-R + 2^-(P − R/2 + 1)` at its worst, and
    /// well below it where `m` sits neither at the bottom of its range
    /// (mantissa error) nor at the top (entry error).
    pub fn rsqrt_eps(&self, q_lo: f64, q_hi: f64) -> f64 {
        let p = &self.params;
        let r = p.rsqrt_bits as i32;
        let q_lo = q_lo.max(1.0);
        let shift = |q: f64| {
            let bits = q.log2().floor() as i32 + 1;
            if bits <= r {
                0
            } else {
                (bits - r + 1) & !1
            }
        };
        let mut eps: f64 = 0.0;
        let mut k = shift(q_lo);
        while k <= shift(q_hi) {
            let lo = if k > 0 {
                q_lo.max(((r - 2 + k) as f64).exp2())
            } else {
                q_lo
            };
            let hi = q_hi.min(((r + k) as f64).exp2());
            if lo <= hi {
                // m·2^k = q·(1 + δ), |δ| ≤ d; RSQ[m] = 2^P/√m · (1 + η).
                let d = if k > 0 {
                    ((k - 1) as f64).exp2() / lo
                } else {
                    0.0
                };
                let mant = (1.0 - d).powf(-0.5) - 1.0;
                let m = (hi / (k as f64).exp2() + 0.5).min((r as f64).exp2());
                let half = 0.5 * m.sqrt();
                let entry = half / ((p.rsqrt_frac as f64).exp2() - half);
                eps = eps.max(mant + entry + mant * entry);
            }
            k += 2;
        }
        eps
    }

    /// The per-input colour bound of the module docs in output LSBs for
    /// a leaf colour `c` and opacity `alpha` (in `[0, 1]`).
    pub fn bound_lsb_at(&self, phong: &Phong, e: &BoundInput, c: f64, alpha: f64) -> f64 {
        let p = &self.params;
        let a = (p.alpha_bits as f64).exp2();
        let h = 0.5 / a;
        // sin of the largest angle between the rounded and the exact gradient.
        let s = if e.g_norm > 0.0 {
            e.e_g / e.g_norm
        } else {
            1.0
        };
        let eps = if s < 1.0 {
            self.rsqrt_eps((e.g_norm - e.e_g).powi(2), (e.g_norm + e.e_g).powi(2))
        } else {
            let r = p.rsqrt_bits as f64;
            (-r).exp2() + (-(p.rsqrt_frac as f64 - r / 2.0 + 1.0)).exp2()
        };
        let dot = |x: f64, dv: f64| {
            // |cos(φ ± θ) − cos φ| ≤ sin θ · sin φ + (1 − cos θ) · cos φ.
            let d1 = if s < 1.0 {
                s * (1.0 - x * x).max(0.0).sqrt() + s * s * x
            } else {
                2.0
            };
            (d1 + dv + eps * (x + d1 + dv).min(1.0 + dv) + h).min(1.0)
        };
        let (ddiff, dnh) = (dot(e.diff, e.dl), dot(e.nh, e.dh));
        let n = phong.shininess as f64;
        let slope = n * (e.nh + dnh).min(1.0).powi(phong.shininess as i32 - 1);
        let dspec = (slope * dnh + h).min(1.0);
        let spec = e.nh.powi(phong.shininess as i32);
        let [dka, dkd, dks] = e.dk;
        // I = ka + round(kd·diff), S = round(ks·spec); c' = round(c·I) + round(α·S).
        let di = dka + dkd * e.diff + h + (phong.diffuse + dkd) * ddiff;
        let ds = dks * spec + h + (phong.specular + dks) * dspec;
        (c * di + alpha * ds + 2.0 * h) * a
    }
}

/// The low `bits` bits of `x` (`1 ≤ bits ≤ 64`) as a two's-complement
/// number: how SHADE reads an ABC difference of `in_bits` bits. Shifted up
/// to the top of the word and arithmetically back, no branch
/// (`sign_extend_is_the_definition`).
#[inline(always)]
pub fn sign_extend(x: i64, bits: u32) -> i64 {
    let up = 64 - bits;
    x.wrapping_shl(up).wrapping_shr(up)
}

#[cfg(test)]
mod tests;
