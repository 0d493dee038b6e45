//! Volumes: a rectilinear grid of 8- or 16-bit voxels, built-in analytic
//! data sets, and readers for raw and NIfTI-1 files.
//!
//! Voxel `(x, y, z)` is stored at `x + nx·(y + ny·z)`. Outside the grid a
//! volume reads 0 (air), which is what the hardware's buffers are padded with.

use crate::CoreError;
use rayon::prelude::*;
use std::path::Path;

/// Largest number of voxels a volume may have (2^31: 1290³, 4 GiB at 16 bits).
pub const MAX_VOXELS: u64 = 1 << 31;
/// Largest extent along one axis.
pub const MAX_DIM: usize = 4096;

/// A volume of unsigned voxels.
#[derive(Debug, Clone, PartialEq)]
pub struct Volume {
    /// Extent `[nx, ny, nz]`, each 1..=4096.
    pub dims: [usize; 3],
    /// Bits per voxel of the data: 8 or 16 (values `0..2^bits`).
    pub bits: u32,
    /// Voxels, x fastest: one byte each when `bits` ≤ 8 (half the memory
    /// and the memory traffic of a frame that reads them), two otherwise.
    pub data: Voxels,
    /// How the unsigned voxel words the hardware sees relate to the file's
    /// values (identity for unsigned data without scaling).
    pub map: ValueMap,
    /// Distance between voxel centres along x, y, z, in the file's unit
    /// (mm for scans; `[1, 1, 1]` when a format carries none). Only the
    /// ratios matter to a render (`cube3_core::view::normalized_scale`).
    pub spacing: [f64; 3],
}

/// A volume's voxel words, x fastest, in the narrowest storage that holds
/// them: [`Voxels::U8`] for 8-bit volumes, [`Voxels::U16`] otherwise. Two
/// are equal when they hold the same words, whatever their storage.
#[derive(Debug, Clone)]
pub enum Voxels {
    /// One byte a voxel.
    U8(Vec<u8>),
    /// Two bytes a voxel.
    U16(Vec<u16>),
}

impl PartialEq for Voxels {
    fn eq(&self, other: &Voxels) -> bool {
        match (self, other) {
            (Voxels::U8(a), Voxels::U8(b)) => a == b,
            (Voxels::U16(a), Voxels::U16(b)) => a == b,
            _ => self.len() == other.len() && self.iter().eq(other.iter()),
        }
    }
}

impl PartialEq<[u16]> for Voxels {
    fn eq(&self, other: &[u16]) -> bool {
        self.len() == other.len() && self.iter().eq(other.iter().copied())
    }
}

impl PartialEq<Vec<u16>> for Voxels {
    fn eq(&self, other: &Vec<u16>) -> bool {
        *self == other[..]
    }
}

impl Voxels {
    /// `n` zero words, in bytes when `bits` ≤ 8.
    pub fn zeros(n: usize, bits: u32) -> Voxels {
        if bits <= 8 {
            Voxels::U8(vec![0; n])
        } else {
            Voxels::U16(vec![0; n])
        }
    }

    /// `words`, in bytes when `bits` ≤ 8 and every word fits one.
    pub fn from_words(words: Vec<u16>, bits: u32) -> Voxels {
        if bits <= 8 && words.iter().all(|&w| w <= u8::MAX as u16) {
            Voxels::U8(words.into_iter().map(|w| w as u8).collect())
        } else {
            Voxels::U16(words)
        }
    }

    /// Number of voxels.
    pub fn len(&self) -> usize {
        match self {
            Voxels::U8(d) => d.len(),
            Voxels::U16(d) => d.len(),
        }
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Word `i`.
    ///
    /// # Panics
    /// When `i` is out of range.
    #[inline]
    pub fn get(&self, i: usize) -> u16 {
        match self {
            Voxels::U8(d) => d[i] as u16,
            Voxels::U16(d) => d[i],
        }
    }

    /// Set word `i` to `w`, widening the storage to 16 bits should `w` not
    /// fit a byte.
    ///
    /// # Panics
    /// When `i` is out of range.
    pub fn set(&mut self, i: usize, w: u16) {
        if let Voxels::U8(d) = self {
            if w <= u8::MAX as u16 {
                d[i] = w as u8;
                return;
            }
            *self = Voxels::U16(d.iter().map(|&x| x as u16).collect());
        }
        if let Voxels::U16(d) = self {
            d[i] = w;
        }
    }

    /// The words in order.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = u16> + '_ {
        let (a, b): (&[u8], &[u16]) = match self {
            Voxels::U8(d) => (d, &[]),
            Voxels::U16(d) => (&[], d),
        };
        WordIter {
            a: a.iter(),
            b: b.iter(),
        }
    }

    /// The words as 16-bit words (borrowed when stored so).
    pub fn words(&self) -> std::borrow::Cow<'_, [u16]> {
        match self {
            Voxels::U8(d) => std::borrow::Cow::Owned(d.iter().map(|&x| x as u16).collect()),
            Voxels::U16(d) => std::borrow::Cow::Borrowed(d),
        }
    }

    /// The words, by value.
    pub fn into_words(self) -> Vec<u16> {
        match self {
            Voxels::U8(d) => d.into_iter().map(|x| x as u16).collect(),
            Voxels::U16(d) => d,
        }
    }

    /// The largest word (0 when empty).
    pub fn max(&self) -> u16 {
        match self {
            Voxels::U8(d) => d.iter().copied().max().unwrap_or(0) as u16,
            Voxels::U16(d) => d.iter().copied().max().unwrap_or(0),
        }
    }

    /// Every word set to `w` (the storage becomes 16-bit should `w` not fit
    /// a byte).
    pub fn fill(&mut self, w: u16) {
        match self {
            Voxels::U8(d) if w <= u8::MAX as u16 => d.fill(w as u8),
            Voxels::U8(d) => *self = Voxels::U16(vec![w; d.len()]),
            Voxels::U16(d) => d.fill(w),
        }
    }

    /// Every word `i` set to `f(i)`, in parallel (bytes stay bytes when
    /// every result fits one; otherwise the storage becomes 16-bit).
    pub fn fill_with(&mut self, f: impl Fn(usize) -> u16 + Sync) {
        if let Voxels::U8(d) = self {
            let fits = d
                .par_iter_mut()
                .enumerate()
                .map(|(i, x)| {
                    let w = f(i);
                    *x = w as u8;
                    w <= u8::MAX as u16
                })
                .reduce(|| true, |a, b| a & b);
            if fits {
                return;
            }
            *self = Voxels::U16(vec![0; d.len()]);
        }
        if let Voxels::U16(d) = self {
            d.par_iter_mut().enumerate().for_each(|(i, x)| *x = f(i));
        }
    }

    /// Every word `i` set to `f(i, word)`, in parallel (bytes stay bytes
    /// when every result fits one; otherwise the storage becomes 16-bit).
    pub fn update(&mut self, f: impl Fn(usize, u16) -> u16 + Sync) {
        match self {
            Voxels::U16(d) => d
                .par_iter_mut()
                .enumerate()
                .for_each(|(i, x)| *x = f(i, *x)),
            Voxels::U8(d) => {
                let w: Vec<u16> = d
                    .par_iter()
                    .enumerate()
                    .map(|(i, &x)| f(i, x as u16))
                    .collect();
                *self = Voxels::from_words(w, 8);
            }
        }
    }
}

struct WordIter<'a> {
    a: std::slice::Iter<'a, u8>,
    b: std::slice::Iter<'a, u16>,
}

impl Iterator for WordIter<'_> {
    type Item = u16;

    #[inline]
    fn next(&mut self) -> Option<u16> {
        match self.a.next() {
            Some(&x) => Some(x as u16),
            None => self.b.next().copied(),
        }
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let n = self.a.len() + self.b.len();
        (n, Some(n))
    }
}

impl ExactSizeIterator for WordIter<'_> {}

/// The file's values from the voxel words: `value = slope · (word −
/// offset) + inter`. Signed 16-bit data is stored as `word = stored +
/// 32768` (lossless: every int16 has a word, 12-bit CT among them) and its
/// `value` is `slope · stored + inter` (NIfTI `scl_slope` / `scl_inter`,
/// DICOM `RescaleSlope` / `RescaleIntercept`; e.g. Hounsfield units).
/// A scene's transfer function is written in `value`s; it is mapped to
/// words once ([`ValueMap::transfer_to_words`]) before anything runs, so
/// every model classifies the same words.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValueMap {
    /// Added to the stored integer to make the word (32768 for int16).
    pub offset: u32,
    /// Scale of the stored integer (non-zero, finite).
    pub slope: f64,
    /// Added after scaling.
    pub inter: f64,
}

impl Default for ValueMap {
    fn default() -> ValueMap {
        ValueMap::IDENTITY
    }
}

impl ValueMap {
    /// Words are values.
    pub const IDENTITY: ValueMap = ValueMap {
        offset: 0,
        slope: 1.0,
        inter: 0.0,
    };

    /// Whether words are values.
    pub fn is_identity(&self) -> bool {
        *self == ValueMap::IDENTITY
    }

    /// The value of word `w`.
    pub fn value(&self, w: f64) -> f64 {
        self.slope * (w - self.offset as f64) + self.inter
    }

    /// The word (real-valued) of value `x`.
    pub fn word(&self, x: f64) -> f64 {
        (x - self.inter) / self.slope + self.offset as f64
    }

    /// A map from a file's scaling: `slope` 0 or not finite means none
    /// (the NIfTI convention); an infinite intercept is an error.
    pub fn scaled(offset: u32, slope: f64, inter: f64) -> Result<ValueMap, String> {
        if slope == 0.0 || !slope.is_finite() {
            return Ok(ValueMap {
                offset,
                ..ValueMap::IDENTITY
            });
        }
        let inter = if inter.is_nan() { 0.0 } else { inter };
        if !inter.is_finite() {
            return Err(format!("scaling intercept {inter} is not finite"));
        }
        Ok(ValueMap {
            offset,
            slope,
            inter,
        })
    }

    /// `transfer`'s points moved from values to words (in increasing word
    /// order: a negative slope reverses them).
    pub fn transfer_to_words(&self, t: &crate::scene::Transfer) -> crate::scene::Transfer {
        if self.is_identity() {
            return t.clone();
        }
        let mut opacity: Vec<[f64; 2]> =
            t.opacity.iter().map(|p| [self.word(p[0]), p[1]]).collect();
        let mut color: Vec<[f64; 4]> = t
            .color
            .iter()
            .map(|p| [self.word(p[0]), p[1], p[2], p[3]])
            .collect();
        if self.slope < 0.0 {
            opacity.reverse();
            color.reverse();
        }
        crate::scene::Transfer { opacity, color }
    }

    /// One line for a report: how words and values relate.
    pub fn describe(&self) -> String {
        if self.offset == 0 {
            format!(
                "value = {} * word + {} (the transfer function is in values)",
                self.slope, self.inter
            )
        } else {
            format!(
                "voxel words = stored + {}; value = {} * stored + {} (the transfer function is in values)",
                self.offset, self.slope, self.inter
            )
        }
    }
}

/// Check a volume's dims before anything is allocated.
pub fn check_dims(dims: [usize; 3]) -> Result<(), CoreError> {
    for (a, &d) in ["x", "y", "z"].iter().zip(&dims) {
        if d == 0 || d > MAX_DIM {
            return Err(CoreError::Volume(format!(
                "dims: {a} extent {d} is out of range: allowed 1..={MAX_DIM}"
            )));
        }
    }
    let n = dims.iter().map(|&d| d as u64).product::<u64>();
    if n > MAX_VOXELS {
        return Err(CoreError::Volume(format!(
            "dims {dims:?}: {n} voxels is more than the limit of {MAX_VOXELS}"
        )));
    }
    Ok(())
}

/// Real values (a float32 file's, after its own scaling) as 16-bit words:
/// `word = round((x − min) / step)`, `step = (max − min) / 65535`, so the
/// value map is `value = step · word + min` and every value is within
/// `step / 2` of the file's. A NaN or infinite value is an error naming
/// its index.
pub(crate) fn quantize_values(name: &str, xs: &[f64]) -> Result<(Vec<u16>, ValueMap), CoreError> {
    if let Some(bad) = xs.iter().position(|x| !x.is_finite()) {
        return Err(CoreError::Volume(format!(
            "{name}: float32 voxel {bad} is {} (after scaling): not a value",
            xs[bad]
        )));
    }
    let (lo, hi) = xs
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    let step = if hi > lo { (hi - lo) / 65535.0 } else { 1.0 };
    let data = xs
        .iter()
        .map(|&x| ((x - lo) / step).round().clamp(0.0, 65535.0) as u16)
        .collect();
    let map = ValueMap {
        offset: 0,
        slope: step,
        inter: lo,
    };
    Ok((data, map))
}

impl Volume {
    /// An all-zero volume.
    pub fn zeros(dims: [usize; 3], bits: u32) -> Result<Volume, CoreError> {
        check_dims(dims)?;
        if bits != 8 && bits != 16 {
            return Err(CoreError::Volume(format!("bits = {bits}: allowed 8 or 16")));
        }
        Ok(Volume {
            dims,
            bits,
            data: Voxels::zeros(dims[0] * dims[1] * dims[2], bits),
            map: ValueMap::IDENTITY,
            spacing: [1.0; 3],
        })
    }

    /// Largest voxel value the data type allows.
    pub fn max_value(&self) -> u16 {
        ((1u32 << self.bits) - 1) as u16
    }

    /// Voxel at integer coordinates; 0 outside the grid.
    #[inline]
    pub fn get(&self, x: i64, y: i64, z: i64) -> u16 {
        let [nx, ny, nz] = self.dims;
        if x < 0 || y < 0 || z < 0 || x >= nx as i64 || y >= ny as i64 || z >= nz as i64 {
            return 0;
        }
        self.data
            .get(x as usize + nx * (y as usize + ny * z as usize))
    }

    /// A volume of `dims` holding `words` (x fastest; byte storage when
    /// `bits` ≤ 8), identity map, unit spacing.
    pub fn from_words(dims: [usize; 3], bits: u32, words: Vec<u16>) -> Result<Volume, CoreError> {
        let mut v = Volume::zeros(dims, bits)?;
        if words.len() != v.data.len() {
            return Err(CoreError::Volume(format!(
                "dims {dims:?} need {} voxels, got {}",
                v.data.len(),
                words.len()
            )));
        }
        v.data = Voxels::from_words(words, bits);
        Ok(v)
    }

    /// Fill from a function of the voxel centre `(x, y, z)` returning a value
    /// in `[0, 1]`, scaled to the data type and rounded to nearest.
    pub fn from_fn(
        dims: [usize; 3],
        bits: u32,
        f: impl Fn(f64, f64, f64) -> f64 + Sync,
    ) -> Result<Volume, CoreError> {
        let mut v = Volume::zeros(dims, bits)?;
        let max = v.max_value() as f64;
        let [nx, ny, _] = dims;
        // In parallel: each voxel is a function of its position only.
        v.data.fill_with(|i| {
            let (x, y, z) = (i % nx, (i / nx) % ny, i / (nx * ny));
            (f(x as f64, y as f64, z as f64).clamp(0.0, 1.0) * max).round() as u16
        });
        Ok(v)
    }
}

/// Built-in analytic volumes.
pub mod builtin {
    use super::*;

    /// Centre and radius of the built-in sphere of a volume of `dims`:
    /// centred, radius 0.4 of the smallest extent.
    pub fn sphere_geometry(dims: [usize; 3]) -> ([f64; 3], f64) {
        let c = dims.map(|d| (d as f64 - 1.0) / 2.0);
        let r = 0.4 * *dims.iter().min().expect("3 dims") as f64;
        (c, r)
    }

    /// A volume-sampled sphere (Wang & Kaufman's volume sampling, paper
    /// ref. 19): density `clamp(0.5 − (|p − c| − r) / w, 0, 1)`, a linear
    /// ramp of width `w = 2` voxels across the surface, so the 0.5 iso-surface
    /// is the sphere of radius `r` and the gradient points along the normal.
    pub fn sphere(dims: [usize; 3], bits: u32) -> Result<Volume, CoreError> {
        sphere_at(dims, bits, 0.0)
    }

    /// The sphere at time `t` (periods): its radius pulses,
    /// `r(t) = r·(1 − 0.15·sin²(πt))` (`t = 0` is [`sphere`]).
    pub fn sphere_at(dims: [usize; 3], bits: u32, t: f64) -> Result<Volume, CoreError> {
        let (c, r0) = sphere_geometry(dims);
        let r = r0 * (1.0 - 0.15 * (std::f64::consts::PI * t).sin().powi(2));
        Volume::from_fn(dims, bits, |x, y, z| {
            let d = ((x - c[0]).powi(2) + (y - c[1]).powi(2) + (z - c[2]).powi(2)).sqrt();
            0.5 - (d - r) / 2.0
        })
    }

    /// The Marschner–Lobb test signal (Marschner & Lobb 1994), `f_M = 6`,
    /// `α = 0.25`, on `[-1, 1]³` mapped onto the grid.
    pub fn marschner_lobb(dims: [usize; 3], bits: u32) -> Result<Volume, CoreError> {
        marschner_lobb_at(dims, bits, 0.0)
    }

    /// The Marschner–Lobb signal at time `t` (periods): its radial wave
    /// moves, phase `2πt` (`t = 0` is [`marschner_lobb`]).
    pub fn marschner_lobb_at(dims: [usize; 3], bits: u32, t: f64) -> Result<Volume, CoreError> {
        let (fm, alpha) = (6.0f64, 0.25f64);
        let phase = 2.0 * std::f64::consts::PI * t;
        let s = dims.map(|d| 2.0 / (d.max(2) as f64 - 1.0));
        Volume::from_fn(dims, bits, |x, y, z| {
            let (x, y, z) = (x * s[0] - 1.0, y * s[1] - 1.0, z * s[2] - 1.0);
            let r = (x * x + y * y).sqrt();
            let rho = (2.0 * std::f64::consts::PI * fm * (std::f64::consts::FRAC_PI_2 * r).cos()
                + phase)
                .cos();
            (1.0 - (std::f64::consts::FRAC_PI_2 * z).sin() + alpha * (1.0 + rho))
                / (2.0 * (1.0 + alpha))
        })
    }

    /// A CT-like signed volume: the sphere's profile as Hounsfield units
    /// from −1000 (air) to +1000, stored as int16 `HU + 1024` with the
    /// scanner's intercept −1024, the words `stored + 32768`
    /// ([`ValueMap`](super::ValueMap)).
    pub fn ct_sphere(dims: [usize; 3]) -> Result<Volume, CoreError> {
        let mut v = sphere(dims, 16)?;
        v.data.update(|_, x| {
            let hu = -1000.0 + 2000.0 * (x as f64 / 65535.0);
            let stored = hu.round() as i32 + 1024;
            (stored + 32768) as u16
        });
        v.map = super::ValueMap {
            offset: 32768,
            slope: 1.0,
            inter: -1024.0,
        };
        Ok(v)
    }

    /// A CT-like head phantom of nested ellipsoids (values for 8-bit data,
    /// scaled for 16-bit): air 0, skin/soft tissue 40–70 (below 80), skull
    /// 150 (above 100), brain 60, ventricles 20, a dense "tooth" 220, and an
    /// eye socket cut through the skull at the front. Axes: x left–right,
    /// y back–front, z feet–head; fills 0.9 of each extent.
    pub fn phantom(dims: [usize; 3], bits: u32) -> Result<Volume, CoreError> {
        phantom_at(dims, bits, 0.0)
    }

    /// The phantom at time `t` (periods): the dense insert circles left and
    /// right, `x = 0.3·sin(2πt)` (`t = 0` is [`phantom`]).
    pub fn phantom_at(dims: [usize; 3], bits: u32, t: f64) -> Result<Volume, CoreError> {
        let ix = 0.3 * (2.0 * std::f64::consts::PI * t).sin();
        let c = dims.map(|d| (d as f64 - 1.0) / 2.0);
        let h = dims.map(|d| 0.45 * d as f64);
        let scale = if bits == 16 { 257.0 } else { 1.0 };
        let max = ((1u32 << bits) - 1) as f64;
        let mut v = Volume::zeros(dims, bits)?;
        let [nx, ny, _] = dims;
        // (centre, half axes) in units of the half extents; value (8-bit).
        let inside = |p: [f64; 3], cen: [f64; 3], ax: [f64; 3]| {
            ((p[0] - cen[0]) / ax[0]).powi(2)
                + ((p[1] - cen[1]) / ax[1]).powi(2)
                + ((p[2] - cen[2]) / ax[2]).powi(2)
                <= 1.0
        };
        // In parallel: each voxel is a function of its position only.
        v.data.fill_with(|i| {
            let (x, y, z) = (i % nx, (i / nx) % ny, i / (nx * ny));
            let p = [
                (x as f64 - c[0]) / h[0],
                (y as f64 - c[1]) / h[1],
                (z as f64 - c[2]) / h[2],
            ];
            let mut val: f64 = 0.0;
            if inside(p, [0.0, 0.0, 0.0], [0.72, 0.92, 0.98]) {
                val = 50.0; // skin and soft tissue
            }
            if inside(p, [0.0, 0.0, 0.05], [0.66, 0.86, 0.9]) {
                val = 150.0; // skull
            }
            if inside(p, [0.0, 0.0, 0.05], [0.6, 0.8, 0.84]) {
                val = 60.0; // brain
            }
            if inside(p, [-0.12, 0.05, 0.15], [0.08, 0.25, 0.18])
                || inside(p, [0.12, 0.05, 0.15], [0.08, 0.25, 0.18])
            {
                val = 20.0; // ventricles
            }
            if inside(p, [-0.25, 0.78, 0.0], [0.14, 0.14, 0.12])
                || inside(p, [0.25, 0.78, 0.0], [0.14, 0.14, 0.12])
            {
                val = 70.0; // eye sockets (soft tissue through the skull)
            }
            if inside(p, [ix, 0.7, -0.6], [0.08, 0.08, 0.08]) {
                val = 220.0; // a dense insert
            }
            (val * scale).min(max) as u16
        });
        Ok(v)
    }
}

/// Voxel type of a raw file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RawType {
    /// Unsigned 8-bit.
    U8,
    /// Unsigned 16-bit, little endian.
    U16Le,
    /// Unsigned 16-bit, big endian.
    U16Be,
}

impl RawType {
    /// Parse `u8`, `u16le`, `u16be`.
    pub fn parse(s: &str) -> Result<RawType, CoreError> {
        match s {
            "u8" => Ok(RawType::U8),
            "u16le" | "u16" => Ok(RawType::U16Le),
            "u16be" => Ok(RawType::U16Be),
            _ => Err(CoreError::Volume(format!(
                "voxel type {s:?} is not known: allowed u8, u16le, u16be"
            ))),
        }
    }

    fn bytes(self) -> u64 {
        match self {
            RawType::U8 => 1,
            _ => 2,
        }
    }
}

fn decode(bytes: &[u8], t: RawType) -> Vec<u16> {
    match t {
        RawType::U8 => bytes.iter().map(|&b| b as u16).collect(),
        RawType::U16Le => bytes
            .chunks_exact(2)
            .map(|c| u16::from_le_bytes([c[0], c[1]]))
            .collect(),
        RawType::U16Be => bytes
            .chunks_exact(2)
            .map(|c| u16::from_be_bytes([c[0], c[1]]))
            .collect(),
    }
}

/// Read a headerless raw volume of `dims` voxels of type `t`. The file must
/// hold exactly that many bytes.
pub fn load_raw(path: &Path, dims: [usize; 3], t: RawType) -> Result<Volume, CoreError> {
    check_dims(dims)?;
    let want = dims.iter().map(|&d| d as u64).product::<u64>() * t.bytes();
    let len = std::fs::metadata(path)
        .map_err(|e| CoreError::io(path, e))?
        .len();
    if len != want {
        return Err(CoreError::Volume(format!(
            "{}: {} bytes, but dims {:?} of {:?} need {want} bytes ({})",
            path.display(),
            len,
            dims,
            t,
            if len < want {
                "truncated file?"
            } else {
                "wrong dims or type?"
            }
        )));
    }
    let bytes = std::fs::read(path).map_err(|e| CoreError::io(path, e))?;
    Ok(Volume {
        dims,
        bits: if t == RawType::U8 { 8 } else { 16 },
        data: match t {
            RawType::U8 => Voxels::U8(bytes),
            _ => Voxels::U16(decode(&bytes, t)),
        },
        map: ValueMap::IDENTITY,
        spacing: [1.0; 3],
    })
}

mod nifti;
mod orient;
pub use nifti::{
    load_nifti, load_nifti_frame, nifti_frames, write_nifti, write_nifti2, write_nifti_series,
    MAX_FRAMES,
};
pub use orient::{nifti_orientation, Orientation};

#[cfg(test)]
mod tests;
