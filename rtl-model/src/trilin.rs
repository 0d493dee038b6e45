//! TRILIN — sheared tri-linear interpolation unit (paper §3, Figure 4).
//!
//! Eight voxels of four neighbouring discrete rays (`p_ijk`: `i` along x, `j`
//! along y, `k = 0` front plane / `1` back plane of the possibly sheared
//! neighbourhood) and three weights give one ray sample:
//!
//! ```text
//!   z_ij   = lerp(p_ij0, p_ij1, wz)      four Z-lerps   (stage z)
//!   x_j    = lerp(z_0j,  z_1j,  wx)      two X-lerps    (stage x)
//!   sample = lerp(x_0,   x_1,   wy)      one Y-lerp     (stage y)
//!   lerp(a, b, w) = a + (w / 2^W)·(b − a)
//! ```
//!
//! # Formats (V = `voxel_bits`, W = `weight_bits`, G = `guard_bits`)
//! - `p_ijk`: unsigned V-bit integers (fraction 0). `wz wx wy`: unsigned W-bit
//!   fractions, value `raw / 2^W`, in `[0, 1)`; a weight of 1.0 is not
//!   representable (the back/right/upper value alone is not selectable, which
//!   the templates never need since a sample on the back plane belongs to the
//!   next neighbourhood).
//! - `z_ij`, `x_j`, `sample`: unsigned `V + G` bits with `G` fraction bits.
//!   Every lerp output lies between its two inputs (a convex combination, and
//!   rounding to a grid that contains both end points stays between them), so
//!   no stage can overflow and none saturates.
//!
//! # Datapath of one lerp
//! `acc = (a << W) + w·(b − a)`: the exact value times `2^W`, signed,
//! `bits(a) + W + 1` bits wide (stage z: `V + W + 1`, stages x, y:
//! `V + G + W + 1` ≤ 57 bits), `0 ≤ acc ≤ (2^V − 1)·2^(F+W)` where `F` is the
//! input's fraction bits. One explicit round step then brings `acc` from
//! `F + W` fraction bits to `G`: it drops `k = F + W − G` bits with the stage's
//! [`Quant`] mode when `k > 0`, or shifts left by `−k` (exact) when `k ≤ 0`.
//! Stage z has `F = 0` (drops `W − G` bits, none when `G ≥ W`), stages x and y
//! have `F = G` (drop `W` bits).
//!
//! # Error bound
//! Against the exact Eq. 2 value of the same inputs and weights, in output
//! LSBs (`2^-G`), with `err = sample − exact`:
//!
//! ```text
//! k_z = max(0, W − G)            f_z = min(G, W)         (bits really dropped,
//! k_x = max(0, f_z + W − G)      f_x = min(G, f_z + W)    precision kept)
//! k_y = max(0, f_x + W − G)
//! err ∈ [L_z(k_z) + L_x(k_x) + L_y(k_y),  H_z(k_z) + H_x(k_x) + H_y(k_y)]
//! |err| ≤ bound = max(ΣH, −ΣL)
//!   k = 0:                  [L, H] = [0, 0]
//!   trunc, toward-zero:     [L, H] = [−(1 − 2^-k), 0]     (equal here: values ≥ 0)
//!   half-up:                [L, H] = [−(1/2 − 2^-k), 1/2]
//!   half-even:              [L, H] = [−1/2, 1/2]
//! ```
//! Each rounding adds its interval; each later lerp is a convex combination,
//! so earlier errors do not grow (derivation in `docs/trilin.md`). With
//! `G < W` this is `3/2` LSB for the nearest modes and
//! `3 − 2^-(W−G) − 2^(1−W)` for truncation. Defaults (V = 16, W = 8, G = 4,
//! half-up): 1.5 LSB = 0.09375 of a voxel unit. The exhaustive search of
//! `cube3 bounds` shows the bound attained for trunc, toward-zero and half-up
//! at every small width tried; the gaps for half-even and mixed modes are
//! explained in `docs/trilin.md`.

use crate::fx::{lerp_raw, requantize, Format, Overflow, ParamError, Quant, QuantEvent};
#[cfg(target_arch = "x86_64")]
use crate::isa::Avx2;
use crate::isa::Isa;
pub use crate::port::PortField;
use serde::{Deserialize, Serialize};

/// Default voxel width: Cube-3 stores 16-bit voxels (paper §1, §5).
pub const DEFAULT_VOXEL_BITS: u32 = 16;
/// Default weight width: positions to 1/256 of a voxel. The template weights
/// are stored per step (§3); 8 bits keep the template RAM small while the
/// position error (≤ 2^-9 voxel) stays below the interpolation error of the
/// data itself.
pub const DEFAULT_WEIGHT_BITS: u32 = 8;
/// Default guard fraction bits: 4 makes the default bound 1.5·2^-4 < 0.1 of a
/// voxel unit, so the sample keeps sub-voxel precision for the gradient
/// differences of the ABC unit at a cost of 4 bits per buffer entry.
pub const DEFAULT_GUARD_BITS: u32 = 4;
/// Default rounding in every stage: nearest, ties towards +∞ — one adder
/// (add half an LSB, truncate), and half the truncation error.
pub const DEFAULT_QUANT: Quant = Quant::HalfUp;
/// Largest weight width (the exact-arithmetic checks need `V + G + 3W ≤ 126`).
pub const MAX_WEIGHT_BITS: u32 = 24;
/// Largest number of guard bits (also limited by `V + G ≤ 32`).
pub const MAX_GUARD_BITS: u32 = 24;

/// TRILIN parameters, like the Verilog module's parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Params {
    /// V: bits per voxel, 1..=32 (default 16).
    pub voxel_bits: u32,
    /// W: bits per weight, 1..=24 (default 8); weight value `raw / 2^W`.
    pub weight_bits: u32,
    /// G: fraction bits carried by every stage output and the sample,
    /// `0..=min(24, 32 − V)` (default 4).
    pub guard_bits: u32,
    /// Rounding of the four Z-lerps (default half-up).
    pub z_quant: Quant,
    /// Rounding of the two X-lerps (default half-up).
    pub x_quant: Quant,
    /// Rounding of the Y-lerp (default half-up).
    pub y_quant: Quant,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            voxel_bits: DEFAULT_VOXEL_BITS,
            weight_bits: DEFAULT_WEIGHT_BITS,
            guard_bits: DEFAULT_GUARD_BITS,
            z_quant: DEFAULT_QUANT,
            x_quant: DEFAULT_QUANT,
            y_quant: DEFAULT_QUANT,
        }
    }
}

impl Params {
    /// A parameter set with the same rounding mode in every stage.
    pub fn uniform(voxel_bits: u32, weight_bits: u32, guard_bits: u32, q: Quant) -> Params {
        Params {
            voxel_bits,
            weight_bits,
            guard_bits,
            z_quant: q,
            x_quant: q,
            y_quant: q,
        }
    }

    /// Check every width; the error names the parameter and its range.
    pub fn validate(&self) -> Result<(), ParamError> {
        ParamError::check("voxel_bits", self.voxel_bits as i64, 1, 32)?;
        ParamError::check(
            "weight_bits",
            self.weight_bits as i64,
            1,
            MAX_WEIGHT_BITS as i64,
        )?;
        let gmax = MAX_GUARD_BITS.min(32 - self.voxel_bits);
        if self.guard_bits > gmax {
            return Err(ParamError::OutOfRange {
                name: "guard_bits",
                value: self.guard_bits as i64,
                min: 0,
                max: gmax as i64,
                why: format!(
                    "; the sample (voxel_bits + guard_bits) must fit 32 bits and voxel_bits = {}",
                    self.voxel_bits
                ),
            });
        }
        Ok(())
    }

    /// Width of every stage output and of `sample`: `V + G`.
    pub fn sample_bits(&self) -> u32 {
        self.voxel_bits + self.guard_bits
    }

    /// A short name for vector sets and reports: `trilin_v16_w8_g4_hu`
    /// (one rounding suffix when all stages agree, else one per stage).
    pub fn tag(&self) -> String {
        let s = |q: Quant| match q {
            Quant::Trunc => "tr",
            Quant::TowardZero => "tz",
            Quant::HalfUp => "hu",
            Quant::HalfEven => "he",
        };
        let q = if self.z_quant == self.x_quant && self.x_quant == self.y_quant {
            s(self.z_quant).to_string()
        } else {
            format!("{}{}{}", s(self.z_quant), s(self.x_quant), s(self.y_quant))
        };
        format!(
            "trilin_v{}_w{}_g{}_{}",
            self.voxel_bits, self.weight_bits, self.guard_bits, q
        )
    }
}

/// Input port of TRILIN. Fields wider than their port are masked to the port
/// width, as a Verilog port connection would.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub struct TrilinIn {
    /// Voxel at x0 y0, front plane (V bits).
    pub p000: u32,
    /// Voxel at x1 y0, front plane.
    pub p100: u32,
    /// Voxel at x0 y1, front plane.
    pub p010: u32,
    /// Voxel at x1 y1, front plane.
    pub p110: u32,
    /// Voxel at x0 y0, back plane.
    pub p001: u32,
    /// Voxel at x1 y0, back plane.
    pub p101: u32,
    /// Voxel at x0 y1, back plane.
    pub p011: u32,
    /// Voxel at x1 y1, back plane.
    pub p111: u32,
    /// Major-axis (front→back) weight, W bits, value raw / 2^W.
    pub wz: u32,
    /// X weight, W bits.
    pub wx: u32,
    /// Y weight, W bits.
    pub wy: u32,
}

impl TrilinIn {
    /// Ray `r`'s inputs in a row of one PRP pair, as [`Trilin::eval_row`]
    /// feeds the unit: `rows = [f0, f1, b0, b1]` (the front plane's row
    /// and its neighbour's, then the back plane's), `p000 = f0[r], p100 =
    /// f0[r + 1], p010 = f1[r], …`, with the weights `[wz, wx, wy]`.
    pub fn of_row(rows: [&[u16]; 4], r: usize, [wz, wx, wy]: [u32; 3]) -> TrilinIn {
        let [f0, f1, b0, b1] = rows.map(|x| [x[r] as u32, x[r + 1] as u32]);
        TrilinIn {
            p000: f0[0],
            p100: f0[1],
            p010: f1[0],
            p110: f1[1],
            p001: b0[0],
            p101: b0[1],
            p011: b1[0],
            p111: b1[1],
            wz,
            wx,
            wy,
        }
    }

    /// The eight voxels in port order `p000 p100 p010 p110 p001 p101 p011 p111`
    /// (index `i + 2j + 4k`).
    pub fn voxels(&self) -> [u32; 8] {
        [
            self.p000, self.p100, self.p010, self.p110, self.p001, self.p101, self.p011, self.p111,
        ]
    }

    /// Build from voxels in port order (index `i + 2j + 4k`) and weights.
    pub fn from_voxels(p: [u32; 8], wz: u32, wx: u32, wy: u32) -> Self {
        TrilinIn {
            p000: p[0],
            p100: p[1],
            p010: p[2],
            p110: p[3],
            p001: p[4],
            p101: p[5],
            p011: p[6],
            p111: p[7],
            wz,
            wx,
            wy,
        }
    }

    /// All fields in port order (voxels, then `wz wx wy`).
    pub fn to_fields(&self) -> [u32; 11] {
        let p = self.voxels();
        [
            p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], self.wz, self.wx, self.wy,
        ]
    }

    /// Inverse of [`TrilinIn::to_fields`].
    pub fn from_fields(f: &[u32; 11]) -> Self {
        Self::from_voxels(
            [f[0], f[1], f[2], f[3], f[4], f[5], f[6], f[7]],
            f[8],
            f[9],
            f[10],
        )
    }
}

/// Output port of TRILIN.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub struct TrilinOut {
    /// The sample, `V + G` bits unsigned with `G` fraction bits.
    pub sample: u32,
}

/// Every internal signal of one evaluation, for staged expect fields and
/// coverage.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct TrilinTrace {
    /// Z-lerp outputs `z00 z10 z01 z11` (`z_ij`), `V + G` bits, G fraction bits.
    pub z: [u32; 4],
    /// X-lerp outputs `x0 x1`, same format.
    pub x: [u32; 2],
    /// The sample.
    pub sample: u32,
    /// What each of the seven roundings did, in the order `z00 z10 z01 z11 x0 x1 y`.
    pub events: [QuantEvent; 7],
}

/// The TRILIN unit with validated parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Trilin {
    params: Params,
    out: Format,
}

impl Trilin {
    /// Name of the unit, as used for vectors and HDL.
    pub const NAME: &'static str = "trilin";

    /// Validate `params` and build the unit.
    pub fn new(params: Params) -> Result<Trilin, ParamError> {
        params.validate()?;
        Ok(Trilin {
            params,
            out: Format::unsigned(params.sample_bits(), params.guard_bits),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Input port fields in port order (MSB-first packing order).
    pub fn input_fields(&self) -> Vec<PortField> {
        let v = self.params.voxel_bits;
        let w = self.params.weight_bits;
        let vox = |name| PortField {
            name,
            width: v,
            signed: false,
            frac_bits: 0,
        };
        let wt = |name| PortField {
            name,
            width: w,
            signed: false,
            frac_bits: w,
        };
        vec![
            vox("p000"),
            vox("p100"),
            vox("p010"),
            vox("p110"),
            vox("p001"),
            vox("p101"),
            vox("p011"),
            vox("p111"),
            wt("wz"),
            wt("wx"),
            wt("wy"),
        ]
    }

    /// Output port fields.
    pub fn output_fields(&self) -> Vec<PortField> {
        vec![PortField {
            name: "sample",
            width: self.params.sample_bits(),
            signed: false,
            frac_bits: self.params.guard_bits,
        }]
    }

    /// Fraction bits each stage really drops, `[k_z, k_x, k_y]`.
    ///
    /// A stage's exact result has `f_in + W` significant fraction bits, where
    /// `f_in` is the precision of its inputs (voxels: 0; a stage output:
    /// `min(G, f_in + W)` of the stage before). Rounding to `G` drops
    /// `k = max(0, f_in + W − G)` of them. With `G < W` this is
    /// `[W − G, W, W]`; larger `G` makes later stages exact.
    pub fn dropped_bits(&self) -> [u32; 3] {
        let (w, g) = (self.params.weight_bits, self.params.guard_bits);
        let kz = w.saturating_sub(g);
        let fz = g.min(w);
        let kx = (fz + w).saturating_sub(g);
        let fx = g.min(fz + w);
        let ky = (fx + w).saturating_sub(g);
        [kz, kx, ky]
    }

    /// Per-stage range of `rounded − exact` in output LSBs, `[z, x, y]`
    /// (see [`Quant::error_interval_lsb`]).
    pub fn stage_intervals_lsb(&self) -> [(f64, f64); 3] {
        let p = &self.params;
        let [kz, kx, ky] = self.dropped_bits();
        [
            p.z_quant.error_interval_lsb(kz),
            p.x_quant.error_interval_lsb(kx),
            p.y_quant.error_interval_lsb(ky),
        ]
    }

    /// The range `[lo, hi]` of `sample − exact` in output LSBs: the sums of
    /// the stage intervals.
    pub fn error_interval_lsb(&self) -> (f64, f64) {
        self.stage_intervals_lsb()
            .iter()
            .fold((0.0, 0.0), |(l, h), &(a, b)| (l + a, h + b))
    }

    /// Worst-case |sample − exact| in output LSBs: `max(hi, −lo)` of
    /// [`Trilin::error_interval_lsb`] (see the module docs).
    pub fn bound_lsb(&self) -> f64 {
        let (lo, hi) = self.error_interval_lsb();
        hi.max(-lo)
    }

    /// One lerp and its round step. `a`, `b` carry `from_frac` fraction bits.
    #[inline(always)]
    fn lerp(&self, a: i64, b: i64, w: i64, from_frac: u32, q: Quant) -> (i64, QuantEvent) {
        let wb = self.params.weight_bits;
        // 0 ≤ acc ≤ (2^V − 1)·2^(from_frac + W); acc has from_frac + W fraction bits.
        let acc = lerp_raw(a, b, w, wb);
        // Saturate is never taken (the output lies between a and b); the
        // debug assertion below proves it on every evaluation.
        let (v, ev) = requantize(acc, from_frac + wb, self.out, q, Overflow::Saturate);
        debug_assert!(!ev.overflow, "trilin: lerp overflow a={a} b={b} w={w}");
        (v, ev)
    }

    /// One Z-lerp (stage z): voxels `a` (front), `b` (back), weight `w`;
    /// returns the `V + G`-bit stage output. Inputs must be in port range.
    pub fn z_lerp(&self, a: u32, b: u32, w: u32) -> u32 {
        self.lerp(a as i64, b as i64, w as i64, 0, self.params.z_quant)
            .0 as u32
    }

    /// One X-lerp (stage x) of two stage-z outputs.
    pub fn x_lerp(&self, a: u32, b: u32, w: u32) -> u32 {
        self.lerp(
            a as i64,
            b as i64,
            w as i64,
            self.params.guard_bits,
            self.params.x_quant,
        )
        .0 as u32
    }

    /// The Y-lerp (stage y) of two stage-x outputs.
    pub fn y_lerp(&self, a: u32, b: u32, w: u32) -> u32 {
        self.lerp(
            a as i64,
            b as i64,
            w as i64,
            self.params.guard_bits,
            self.params.y_quant,
        )
        .0 as u32
    }

    /// Evaluate with every internal signal.
    pub fn eval_trace(&self, i: &TrilinIn) -> TrilinTrace {
        let p = &self.params;
        let vm = crate::fx::mask(p.voxel_bits) as u32;
        let wm = crate::fx::mask(p.weight_bits) as u32;
        let g = p.guard_bits;
        let px = i.voxels().map(|v| (v & vm) as i64);
        let (wz, wx, wy) = ((i.wz & wm) as i64, (i.wx & wm) as i64, (i.wy & wm) as i64);
        let mut ev = [QuantEvent::default(); 7];
        let mut z = [0i64; 4];
        for ij in 0..4 {
            let (v, e) = self.lerp(px[ij], px[ij + 4], wz, 0, p.z_quant);
            z[ij] = v;
            ev[ij] = e;
        }
        let (x0, e4) = self.lerp(z[0], z[1], wx, g, p.x_quant);
        let (x1, e5) = self.lerp(z[2], z[3], wx, g, p.x_quant);
        let (s, e6) = self.lerp(x0, x1, wy, g, p.y_quant);
        ev[4] = e4;
        ev[5] = e5;
        ev[6] = e6;
        TrilinTrace {
            z: z.map(|v| v as u32),
            x: [x0 as u32, x1 as u32],
            sample: s as u32,
            events: ev,
        }
    }

    /// Evaluate the unit, bit-exact.
    pub fn eval(&self, i: &TrilinIn) -> TrilinOut {
        TrilinOut {
            sample: self.eval_trace(i).sample,
        }
    }
}

/// Rounding of a non-negative accumulator by `k` bits (`k ≤ 0`: exact left
/// shift), the row kernels' copy of [`crate::fx::shift_round`] for `acc ≥ 0`.
macro_rules! round_nonneg {
    ($t:ty, $acc:expr, $k:expr, $q:expr) => {{
        let acc: $t = $acc;
        let k: i32 = $k;
        if k <= 0 {
            acc << (-k)
        } else {
            let t = acc >> k;
            let r = acc & (((1 as $t) << k) - 1);
            let h = (1 as $t) << (k - 1);
            match $q {
                Quant::Trunc | Quant::TowardZero => t,
                Quant::HalfUp => (acc + h) >> k,
                Quant::HalfEven => t + ((r > h) | ((r == h) & (t & 1 == 1))) as $t,
            }
        }
    }};
}

macro_rules! row_kernel {
    ($name:ident, $t:ty) => {
        #[allow(clippy::too_many_arguments)]
        fn $name(
            &self,
            f0: &[u16],
            f1: &[u16],
            b0: &[u16],
            b1: &[u16],
            wz: u32,
            wx: u32,
            wy: u32,
            out: &mut [u32],
        ) {
            let p = &self.params;
            let wb = p.weight_bits as i32;
            let g = p.guard_bits as i32;
            let (kz, kxy) = (wb - g, wb);
            let (wz, wx, wy) = (wz as $t, wx as $t, wy as $t);
            let (qz, qx, qy) = (p.z_quant, p.x_quant, p.y_quant);
            let n = out.len();
            let (f0, f1, b0, b1) = (&f0[..n + 1], &f1[..n + 1], &b0[..n + 1], &b1[..n + 1]);
            let lerp = |a: $t, b: $t, w: $t, k: i32, q: Quant| -> $t {
                let acc = (a << wb) + w * (b - a);
                round_nonneg!($t, acc, k, q)
            };
            for r in 0..n {
                let z00 = lerp(f0[r] as $t, b0[r] as $t, wz, kz, qz);
                let z10 = lerp(f0[r + 1] as $t, b0[r + 1] as $t, wz, kz, qz);
                let z01 = lerp(f1[r] as $t, b1[r] as $t, wz, kz, qz);
                let z11 = lerp(f1[r + 1] as $t, b1[r + 1] as $t, wz, kz, qz);
                let x0 = lerp(z00, z10, wx, kxy, qx);
                let x1 = lerp(z01, z11, wx, kxy, qx);
                out[r] = lerp(x0, x1, wy, kxy, qy) as u32;
            }
        }
    };
}

/// Branch-free round step for the i32 row kernel: `((acc << sl) + bias) >> sr`
/// with the mode fixed at compile time (`Q` = [`Quant::code`]).
#[inline(always)]
fn round_fast<const Q: u32>(acc: i32, sl: u32, sr: u32, half: i32, mask: i32) -> i32 {
    let a = acc << sl;
    match Q {
        0 | 1 => a >> sr,
        2 => (a + half) >> sr,
        _ => {
            let t = a >> sr;
            let r = a & mask;
            t + ((r > half) as i32 | ((r == half) as i32 & t & 1 & (sr > 0) as i32))
        }
    }
}

impl Trilin {
    row_kernel!(row_i32, i32);
    row_kernel!(row_i64, i64);

    /// [`Trilin::row_fast`] compiled for AVX2 (same integer operations, so
    /// the same bits).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[allow(clippy::too_many_arguments)]
    fn row_fast_avx2<const Q: u32>(
        &self,
        _: Avx2,
        f0: &[u16],
        f1: &[u16],
        b0: &[u16],
        b1: &[u16],
        wz: u32,
        wx: u32,
        wy: u32,
        out: &mut [u32],
    ) {
        self.row_fast::<Q>(f0, f1, b0, b1, wz, wx, wy, out)
    }

    #[allow(clippy::too_many_arguments)]
    fn row_dispatch<const Q: u32>(
        &self,
        isa: Isa,
        f0: &[u16],
        f1: &[u16],
        b0: &[u16],
        b1: &[u16],
        wz: u32,
        wx: u32,
        wy: u32,
        out: &mut [u32],
    ) {
        #[cfg(target_arch = "x86_64")]
        if let Some(tok) = isa.avx2() {
            // SAFETY: the token proves the CPU has AVX2.
            unsafe { self.row_fast_avx2::<Q>(tok, f0, f1, b0, b1, wz, wx, wy, out) };
            return;
        }
        let _ = isa;
        self.row_fast::<Q>(f0, f1, b0, b1, wz, wx, wy, out)
    }

    /// The i32 kernel with one rounding mode for all stages, resolved at
    /// compile time so the loop vectorizes.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn row_fast<const Q: u32>(
        &self,
        f0: &[u16],
        f1: &[u16],
        b0: &[u16],
        b1: &[u16],
        wz: u32,
        wx: u32,
        wy: u32,
        out: &mut [u32],
    ) {
        self.row_z_once::<Q, false>([f0, f1, b0, b1], wz, (wx, &[]), wy, out)
    }

    /// [`Trilin::row_fast`] and [`Trilin::row_wx`]: with `PER_RAY` ray `r`'s
    /// X weight is `wx.1[r]`, otherwise `wx.0` for every ray.
    ///
    /// Ray `r` reads columns `r` and `r + 1`, and so does ray `r + 1` with
    /// `r + 1` and `r + 2`: each column's two Z lerps (front and back face
    /// of the PRP pair) are made once, `C` rays at a time into stack
    /// arrays, then the X and Y stages read them pairwise — two Z lerps a
    /// sample instead of four, the same integer operations on the same
    /// operands.
    #[inline(always)]
    fn row_z_once<const Q: u32, const PER_RAY: bool>(
        &self,
        [f0, f1, b0, b1]: [&[u16]; 4],
        wz: u32,
        wx: (u32, &[u32]),
        wy: u32,
        out: &mut [u32],
    ) {
        let p = &self.params;
        let (wb, g) = (p.weight_bits as i32, p.guard_bits as i32);
        let stage = |k: i32| {
            let (sl, sr) = ((-k).max(0) as u32, k.max(0) as u32);
            let half = if sr > 0 { 1i32 << (sr - 1) } else { 0 };
            let mask = if sr > 0 { (1i32 << sr) - 1 } else { 0 };
            (sl, sr, half, mask)
        };
        let (zl, zr, zh, zm) = stage(wb - g);
        let (xl, xr, xh, xm) = stage(wb);
        let wbu = wb as u32;
        let (wz, wy, wxc) = (wz as i32, wy as i32, wx.0 as i32);
        let n = out.len();
        let (f0, f1, b0, b1) = (&f0[..n + 1], &f1[..n + 1], &b0[..n + 1], &b1[..n + 1]);
        let wxs = if PER_RAY { &wx.1[..n] } else { &[][..] };
        let lz = |a: u16, b: u16| {
            let (a, b) = (a as i32, b as i32);
            round_fast::<Q>((a << wbu) + wz * (b - a), zl, zr, zh, zm)
        };
        let lx = |a: i32, b: i32, w: i32| round_fast::<Q>((a << wbu) + w * (b - a), xl, xr, xh, xm);
        let xy = |p0: &[i32], p1: &[i32], w: i32| {
            let (x0, x1) = (lx(p0[0], p0[1], w), lx(p1[0], p1[1], w));
            lx(x0, x1, wy) as u32
        };
        const C: usize = 64;
        let (mut z0, mut z1) = ([0i32; C + 1], [0i32; C + 1]);
        for (k, o) in out.chunks_mut(C).enumerate() {
            let (c0, m) = (k * C, o.len());
            let cols = c0..c0 + m + 1;
            let faces = f0[cols.clone()].iter().zip(&b0[cols.clone()]);
            for (z, (&a, &b)) in z0[..=m].iter_mut().zip(faces) {
                *z = lz(a, b);
            }
            let faces = f1[cols.clone()].iter().zip(&b1[cols]);
            for (z, (&a, &b)) in z1[..=m].iter_mut().zip(faces) {
                *z = lz(a, b);
            }
            let pairs = z0.windows(2).zip(z1.windows(2));
            if PER_RAY {
                let ws = &wxs[c0..c0 + m];
                for ((o, &w), (p0, p1)) in o.iter_mut().zip(ws).zip(pairs) {
                    *o = xy(p0, p1, w as i32);
                }
            } else {
                for (o, (p0, p1)) in o.iter_mut().zip(pairs) {
                    *o = xy(p0, p1, wxc);
                }
            }
        }
    }

    /// [`Trilin::eval_row`] with an X weight per ray (`wx[r]`, a
    /// perspective region's relative weights): the same stages and
    /// roundings, so the same bits as [`Trilin::eval`] (tested). `isa`
    /// chooses the build, as for `eval_row`.
    #[allow(clippy::too_many_arguments)]
    pub fn eval_row_wx(
        &self,
        isa: Isa,
        f0: &[u16],
        f1: &[u16],
        b0: &[u16],
        b1: &[u16],
        wz: u32,
        wx: &[u32],
        wy: u32,
        out: &mut [u32],
    ) {
        let p = &self.params;
        if p.voxel_bits <= 16
            && p.sample_bits() + p.weight_bits < 31
            && p.z_quant == p.x_quant
            && p.x_quant == p.y_quant
        {
            match p.z_quant {
                Quant::Trunc | Quant::TowardZero => {
                    self.wx_dispatch::<0>(isa, f0, f1, b0, b1, wz, wx, wy, out)
                }
                Quant::HalfUp => self.wx_dispatch::<2>(isa, f0, f1, b0, b1, wz, wx, wy, out),
                Quant::HalfEven => self.wx_dispatch::<3>(isa, f0, f1, b0, b1, wz, wx, wy, out),
            }
            return;
        }
        let wb = p.weight_bits as i32;
        let g = p.guard_bits as i32;
        let (kz, kxy) = (wb - g, wb);
        let (qz, qx, qy) = (p.z_quant, p.x_quant, p.y_quant);
        let n = out.len();
        let (f0, f1, b0, b1) = (&f0[..n + 1], &f1[..n + 1], &b0[..n + 1], &b1[..n + 1]);
        let (wz, wy) = (wz as i64, wy as i64);
        let lerp = |a: i64, b: i64, w: i64, k: i32, q: Quant| -> i64 {
            let acc = (a << wb) + w * (b - a);
            round_nonneg!(i64, acc, k, q)
        };
        for r in 0..n {
            let w = wx[r] as i64;
            let z00 = lerp(f0[r] as i64, b0[r] as i64, wz, kz, qz);
            let z10 = lerp(f0[r + 1] as i64, b0[r + 1] as i64, wz, kz, qz);
            let z01 = lerp(f1[r] as i64, b1[r] as i64, wz, kz, qz);
            let z11 = lerp(f1[r + 1] as i64, b1[r + 1] as i64, wz, kz, qz);
            let x0 = lerp(z00, z10, w, kxy, qx);
            let x1 = lerp(z01, z11, w, kxy, qx);
            out[r] = lerp(x0, x1, wy, kxy, qy) as u32;
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn wx_dispatch<const Q: u32>(
        &self,
        isa: Isa,
        f0: &[u16],
        f1: &[u16],
        b0: &[u16],
        b1: &[u16],
        wz: u32,
        wx: &[u32],
        wy: u32,
        out: &mut [u32],
    ) {
        #[cfg(target_arch = "x86_64")]
        if let Some(tok) = isa.avx2() {
            // SAFETY: the token proves the CPU has AVX2.
            unsafe { self.row_wx_avx2::<Q>(tok, f0, f1, b0, b1, wz, wx, wy, out) };
            return;
        }
        let _ = isa;
        self.row_wx::<Q>(f0, f1, b0, b1, wz, wx, wy, out)
    }

    /// [`Trilin::row_wx`] compiled for AVX2 (same integer operations).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[allow(clippy::too_many_arguments)]
    fn row_wx_avx2<const Q: u32>(
        &self,
        _: Avx2,
        f0: &[u16],
        f1: &[u16],
        b0: &[u16],
        b1: &[u16],
        wz: u32,
        wx: &[u32],
        wy: u32,
        out: &mut [u32],
    ) {
        self.row_wx::<Q>(f0, f1, b0, b1, wz, wx, wy, out)
    }

    /// [`Trilin::row_fast`] with a weight per ray.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn row_wx<const Q: u32>(
        &self,
        f0: &[u16],
        f1: &[u16],
        b0: &[u16],
        b1: &[u16],
        wz: u32,
        wx: &[u32],
        wy: u32,
        out: &mut [u32],
    ) {
        self.row_z_once::<Q, true>([f0, f1, b0, b1], wz, (0, wx), wy, out)
    }

    /// Evaluate a row of samples of one projection-ray-plane pair, as the
    /// frame pipeline feeds the unit: for `r` in `0..out.len()`,
    /// `p000 = f0[r], p100 = f0[r+1], p010 = f1[r], p110 = f1[r+1]` (front
    /// plane; `f1` is the neighbouring plane's row) and `p001 = b0[r], …` (back
    /// plane), with the same weights for the whole row. Bit-identical to
    /// [`Trilin::eval`] (tested); needs `voxel_bits ≤ 16` and rows of
    /// `out.len() + 1` voxels. `isa` chooses the build of the kernel
    /// ([`crate::isa`]; same bits at every level).
    #[allow(clippy::too_many_arguments)]
    pub fn eval_row(
        &self,
        isa: Isa,
        f0: &[u16],
        f1: &[u16],
        b0: &[u16],
        b1: &[u16],
        wz: u32,
        wx: u32,
        wy: u32,
        out: &mut [u32],
    ) {
        assert!(
            self.params.voxel_bits <= 16,
            "eval_row: voxel_bits {} > 16",
            self.params.voxel_bits
        );
        // i32 holds the accumulator when V + G + W + 1 ≤ 31 bits.
        let p = &self.params;
        if p.sample_bits() + p.weight_bits < 31 {
            if p.z_quant == p.x_quant && p.x_quant == p.y_quant {
                match p.z_quant {
                    Quant::Trunc | Quant::TowardZero => {
                        self.row_dispatch::<0>(isa, f0, f1, b0, b1, wz, wx, wy, out)
                    }
                    Quant::HalfUp => self.row_dispatch::<2>(isa, f0, f1, b0, b1, wz, wx, wy, out),
                    Quant::HalfEven => self.row_dispatch::<3>(isa, f0, f1, b0, b1, wz, wx, wy, out),
                }
            } else {
                self.row_i32(f0, f1, b0, b1, wz, wx, wy, out)
            }
        } else {
            self.row_i64(f0, f1, b0, b1, wz, wx, wy, out)
        }
    }
}

#[cfg(test)]
mod tests;
