//! Volumes: a rectilinear grid of 8- or 16-bit voxels, built-in analytic
//! data sets, and readers for raw and NIfTI-1 files.
//!
//! Voxel `(x, y, z)` is stored at `x + nx·(y + ny·z)`. Outside the grid a
//! volume reads 0 (air), which is what the hardware's buffers are padded with.

use crate::CoreError;
use rayon::prelude::*;
use std::io::Read;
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
    /// Voxels, x fastest.
    pub data: Vec<u16>,
    /// How the unsigned voxel words the hardware sees relate to the file's
    /// values (identity for unsigned data without scaling).
    pub map: ValueMap,
}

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
            data: vec![0; dims[0] * dims[1] * dims[2]],
            map: ValueMap::IDENTITY,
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
        self.data[x as usize + nx * (y as usize + ny * z as usize)]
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
        v.data.par_iter_mut().enumerate().for_each(|(i, out)| {
            let (x, y, z) = (i % nx, (i / nx) % ny, i / (nx * ny));
            *out = (f(x as f64, y as f64, z as f64).clamp(0.0, 1.0) * max).round() as u16;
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
        for x in v.data.iter_mut() {
            let hu = -1000.0 + 2000.0 * (*x as f64 / 65535.0);
            let stored = hu.round() as i32 + 1024;
            *x = (stored + 32768) as u16;
        }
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
        v.data.par_iter_mut().enumerate().for_each(|(i, out)| {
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
            *out = (val * scale).min(max) as u16;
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
        data: decode(&bytes, t),
        map: ValueMap::IDENTITY,
    })
}

/// Read a NIfTI-1 or NIfTI-2 volume (`.nii` or `.nii.gz`; the version from
/// `sizeof_hdr`, 348 or 540), unsigned 8- or 16-bit (or signed 16-bit with
/// no negative voxels), 3D (a 4th dimension of 1 is accepted). Spacing
/// (`pixdim`) must be isotropic within 1 %: the renderer's rays step in
/// voxels, so anisotropic data is rejected rather than shown distorted. The
/// header is checked before the data is read, so absurd dims are never
/// allocated and a truncated file is an error.
pub fn load_nifti(path: &Path) -> Result<Volume, CoreError> {
    let (v, frames) = nifti_frame(path, 0)?;
    if frames > 1 {
        return Err(CoreError::Volume(format!(
            "{}: a 4D time series of {frames} volumes: render it as one ([volume] frames = {frames}, or --volume, which does so)",
            path.display()
        )));
    }
    Ok(v)
}

/// The number of time steps of a NIfTI file (1 for a 3D file), from its
/// header alone.
pub fn nifti_frames(path: &Path) -> Result<usize, CoreError> {
    Ok(nifti_head(path)?.0.frames)
}

/// Time step `t` of a (4D) NIfTI file: the `t`-th volume after
/// `vox_offset`. A step past the file's `dim[4]` is an error.
pub fn load_nifti_frame(path: &Path, t: usize) -> Result<Volume, CoreError> {
    Ok(nifti_frame(path, t)?.0)
}

/// A NIfTI file opened: its parsed header, the bytes read so far, the
/// reader positioned after them and the header's size.
type OpenNifti = (NiftiHead, Vec<u8>, Box<dyn Read>, usize);

/// Open a NIfTI file and parse its header.
fn nifti_head(path: &Path) -> Result<OpenNifti, CoreError> {
    let name = path.display().to_string();
    let gz = name.ends_with(".gz");
    let file = std::fs::File::open(path).map_err(|e| CoreError::io(path, e))?;
    // Read at most the larger (NIfTI-2) header and its extension flags first.
    let mut head = vec![0u8; 544];
    let mut reader: Box<dyn Read> = if gz {
        Box::new(flate2::read::GzDecoder::new(std::io::BufReader::new(file)))
    } else {
        Box::new(std::io::BufReader::new(file))
    };
    let got = read_up_to(&mut reader, &mut head)
        .map_err(|e| CoreError::Volume(format!("{name}: {e}")))?;
    let size = if got >= 4 {
        let (le, be) = (
            i32::from_le_bytes([head[0], head[1], head[2], head[3]]),
            i32::from_be_bytes([head[0], head[1], head[2], head[3]]),
        );
        if le == 540 || be == 540 {
            540
        } else {
            348
        }
    } else {
        348
    };
    if got < size {
        return Err(CoreError::Volume(format!(
            "{name}: {got} bytes: too short for a NIfTI-{} header ({size} bytes)",
            if size == 540 { 2 } else { 1 }
        )));
    }
    let h = if size == 540 {
        nifti2_header(&head[..540])
    } else {
        nifti_header(&head[..348])
    }
    .map_err(|m| CoreError::Volume(format!("{name}: {m}")))?;
    check_dims(h.dims)?;
    if h.vox_offset < size as u64 {
        return Err(CoreError::Volume(format!(
            "{name}: vox_offset {} is inside the header",
            h.vox_offset
        )));
    }
    head.truncate(got);
    Ok((h, head, reader, size))
}

/// Time step `t` of a NIfTI file and the file's number of steps.
fn nifti_frame(path: &Path, t: usize) -> Result<(Volume, usize), CoreError> {
    let name = path.display().to_string();
    let (h, head, mut reader, _) = nifti_head(path)?;
    if t >= h.frames {
        return Err(CoreError::Volume(format!(
            "{name}: time step {t} is past the file's {} (dim[4])",
            h.frames
        )));
    }
    let n = h.dims.iter().map(|&d| d as u64).product::<u64>();
    let nbytes = n * h.bytes;
    // Step t's voxels start here; part of them may be in the bytes read
    // with the header.
    let start = h.vox_offset + t as u64 * nbytes;
    let got = head.len() as u64;
    let mut raw: Vec<u8> = Vec::new();
    if start < got {
        let end = (start + nbytes).min(got);
        raw.extend_from_slice(&head[start as usize..end as usize]);
    } else {
        let skip = start - got;
        let skipped = std::io::copy(&mut (&mut reader).take(skip), &mut std::io::sink())
            .map_err(|e| CoreError::Volume(format!("{name}: {e}")))?;
        if skipped < skip {
            return Err(CoreError::Volume(format!(
                "{name}: truncated: the file ends before time step {t}"
            )));
        }
    }
    let mut rest = Vec::new();
    reader
        .take(nbytes - raw.len() as u64)
        .read_to_end(&mut rest)
        .map_err(|e| CoreError::Volume(format!("{name}: {e}")))?;
    raw.extend_from_slice(&rest);
    if (raw.len() as u64) < nbytes {
        return Err(CoreError::Volume(format!(
            "{name}: truncated: the file ends {} bytes into time step {t}; the header's dims {:?} need {nbytes}",
            raw.len(),
            h.dims
        )));
    }
    let body = &raw[..];
    if h.datatype == 16 {
        return float_volume(&name, &h, body);
    }
    let data: Vec<u16> = match (h.datatype, h.little) {
        (2, _) => body.iter().map(|&b| b as u16).collect(),
        (512, true) => decode(body, RawType::U16Le),
        (512, false) => decode(body, RawType::U16Be),
        (4, little) => {
            // int16: word = stored + 32768 (flip the sign bit).
            let v = decode(
                body,
                if little {
                    RawType::U16Le
                } else {
                    RawType::U16Be
                },
            );
            v.into_iter().map(|x| x ^ 0x8000).collect()
        }
        _ => unreachable!("datatype checked in nifti_header"),
    };
    let offset = if h.datatype == 4 { 32768 } else { 0 };
    let map = ValueMap::scaled(offset, h.slope, h.inter)
        .map_err(|e| CoreError::Volume(format!("{name}: {e}")))?;
    Ok((
        Volume {
            dims: h.dims,
            bits: if h.bytes == 1 { 8 } else { 16 },
            data,
            map,
        },
        h.frames,
    ))
}

/// float32 voxels quantized to 16-bit words: `word = round((x − min) /
/// step)`, `step = (max − min) / 65535`, so the value map is `value = step
/// · word + min` (after the file's own scaling) and a voxel's value is
/// within `step / 2` of the file's. One 3D volume only: the steps of a
/// time series would each quantize differently. A NaN or infinite voxel
/// is an error.
fn float_volume(name: &str, h: &NiftiHead, body: &[u8]) -> Result<(Volume, usize), CoreError> {
    if h.frames != 1 {
        return Err(CoreError::Volume(format!(
            "{name}: a float32 time series ({} steps) is not supported: each step would quantize to words differently",
            h.frames
        )));
    }
    let file = ValueMap::scaled(0, h.slope, h.inter)
        .map_err(|e| CoreError::Volume(format!("{name}: {e}")))?;
    let xs: Vec<f64> = body
        .chunks_exact(4)
        .map(|c| {
            let b = [c[0], c[1], c[2], c[3]];
            let x = if h.little {
                f32::from_le_bytes(b)
            } else {
                f32::from_be_bytes(b)
            } as f64;
            file.value(x)
        })
        .collect();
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
    Ok((
        Volume {
            dims: h.dims,
            bits: 16,
            data,
            map,
        },
        1,
    ))
}

fn read_up_to(r: &mut dyn Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..])? {
            0 => break,
            k => n += k,
        }
    }
    Ok(n)
}

struct NiftiHead {
    dims: [usize; 3],
    datatype: i16,
    bytes: u64,
    vox_offset: u64,
    little: bool,
    /// Time steps (`dim[4]` of a 4D file; 1 for 3D).
    frames: usize,
    /// `scl_slope`, `scl_inter`.
    slope: f64,
    inter: f64,
}

/// Parse the fields of a NIfTI-1 header this reader needs, validating them.
fn nifti_header(h: &[u8]) -> Result<NiftiHead, String> {
    let le = i32::from_le_bytes([h[0], h[1], h[2], h[3]]);
    let be = i32::from_be_bytes([h[0], h[1], h[2], h[3]]);
    let little = match (le, be) {
        (348, _) => true,
        (_, 348) => false,
        _ => {
            return Err(format!(
                "sizeof_hdr is {le}, not 348 or 540: not a NIfTI-1 or NIfTI-2 file"
            ))
        }
    };
    let i16at = |o: usize| {
        if little {
            i16::from_le_bytes([h[o], h[o + 1]])
        } else {
            i16::from_be_bytes([h[o], h[o + 1]])
        }
    };
    let f32at = |o: usize| {
        let b = [h[o], h[o + 1], h[o + 2], h[o + 3]];
        if little {
            f32::from_le_bytes(b)
        } else {
            f32::from_be_bytes(b)
        }
    };
    let magic = &h[344..348];
    if magic != b"n+1\0" {
        return Err(format!(
            "magic {magic:?} is not \"n+1\": only single-file NIfTI-1 (.nii) is read"
        ));
    }
    let (d, frames) = nifti_dims(
        i16at(40) as i64,
        std::array::from_fn(|k| i16at(42 + 2 * k) as i64),
    )?;
    let datatype = i16at(70);
    let bitpix = i16at(72);
    let pix = [f32at(80), f32at(84), f32at(88)].map(f64::from);
    let vox = f32at(108) as f64;
    let (slope, inter) = (f32at(112) as f64, f32at(116) as f64);
    let (bytes, vox) = nifti_checks(datatype, bitpix, pix, vox, slope, inter)?;
    Ok(NiftiHead {
        dims: [d[0] as usize, d[1] as usize, d[2] as usize],
        datatype,
        bytes,
        vox_offset: vox,
        little,
        frames: frames as usize,
        slope,
        inter,
    })
}

/// `dim[0]` and `dim[1..=4]` of a NIfTI header: a 3D volume, or a 4D one
/// (a time series of `dim[4]` volumes), positive extents. Returns the three
/// extents and the number of time steps.
fn nifti_dims(ndim: i64, d: [i64; 4]) -> Result<([i64; 3], i64), String> {
    if !(3..=4).contains(&ndim) {
        return Err(format!(
            "dim[0] = {ndim}: a 3D volume or a 4D time series is needed"
        ));
    }
    let t = if ndim == 4 { d[3] } else { 1 };
    if !(1..=MAX_FRAMES).contains(&t) {
        return Err(format!(
            "dim[4] = {t}: time steps are out of range: allowed 1..={MAX_FRAMES}"
        ));
    }
    if d[..3].iter().any(|&x| x < 1) {
        return Err(format!("dims {:?} must be positive", &d[..3]));
    }
    Ok(([d[0], d[1], d[2]], t))
}

/// The most time steps a 4D NIfTI file may hold.
pub const MAX_FRAMES: i64 = 100_000;

/// Append the voxels of `v`, little endian (8 or 16 bits).
fn push_voxels(h: &mut Vec<u8>, v: &Volume) {
    // Signed data (word = stored + 32768) is written as the stored int16.
    let flip = if v.map.offset == 32768 { 0x8000 } else { 0 };
    for &x in &v.data {
        if v.bits == 8 {
            h.push(x as u8);
        } else {
            h.extend_from_slice(&(x ^ flip).to_le_bytes());
        }
    }
}

/// The NIfTI datatype and bitpix of a volume: int16 when its words are
/// offset by 32768 (signed data), else uint8 or uint16.
fn nifti_type(v: &Volume) -> Result<(i16, i16), CoreError> {
    match (v.bits, v.map.offset) {
        (8, 0) => Ok((2, 8)),
        (16, 0) => Ok((512, 16)),
        (16, 32768) => Ok((4, 16)),
        (b, o) => Err(CoreError::Volume(format!(
            "a NIfTI file holds no {b}-bit data with a word offset of {o}"
        ))),
    }
}

/// The checks NIfTI-1 and NIfTI-2 share: a supported datatype (its bytes
/// per voxel), isotropic finite spacing, a valid voxel offset, no scaling.
fn nifti_checks(
    datatype: i16,
    bitpix: i16,
    pix: [f64; 3],
    vox: f64,
    slope: f64,
    inter: f64,
) -> Result<(u64, u64), String> {
    let bytes = match (datatype, bitpix) {
        (2, 8) => 1,
        (512, 16) | (4, 16) => 2,
        (16, 32) => 4,
        _ => {
            return Err(format!(
                "datatype {datatype} / bitpix {bitpix} is not supported: allowed uint8 (2), uint16 (512), int16 (4), float32 (16)"
            ))
        }
    };
    if pix.iter().any(|p| !p.is_finite()) {
        return Err(format!("pixdim {pix:?} is not finite"));
    }
    let pos: Vec<f64> = pix.iter().map(|p| p.abs()).filter(|&p| p > 0.0).collect();
    if pos.len() == 3 {
        let (mn, mx) = pos
            .iter()
            .fold((f64::MAX, 0f64), |(a, b), &p| (a.min(p), b.max(p)));
        if mx > mn * 1.01 {
            return Err(format!(
                "spacing (pixdim) {pix:?} is anisotropic: resample to isotropic voxels first"
            ));
        }
    }
    if !vox.is_finite() || vox < 0.0 || vox > u32::MAX as f64 {
        return Err(format!("vox_offset {vox} is invalid"));
    }
    ValueMap::scaled(0, slope, inter).map_err(|e| format!("scl_inter: {e}"))?;
    Ok((bytes, vox as u64))
}

/// Parse the fields of a NIfTI-2 header (540 bytes: 64-bit dims and
/// offset, f64 spacing and scaling) this reader needs, validating them.
fn nifti2_header(h: &[u8]) -> Result<NiftiHead, String> {
    let little = i32::from_le_bytes([h[0], h[1], h[2], h[3]]) == 540;
    let b8 = |o: usize| -> [u8; 8] { h[o..o + 8].try_into().expect("8 bytes") };
    let i16at = |o: usize| {
        let b = [h[o], h[o + 1]];
        if little {
            i16::from_le_bytes(b)
        } else {
            i16::from_be_bytes(b)
        }
    };
    let i64at = |o: usize| {
        if little {
            i64::from_le_bytes(b8(o))
        } else {
            i64::from_be_bytes(b8(o))
        }
    };
    let f64at = |o: usize| {
        if little {
            f64::from_le_bytes(b8(o))
        } else {
            f64::from_be_bytes(b8(o))
        }
    };
    let magic = &h[4..12];
    if magic != b"n+2\0\r\n\x1a\n" {
        return Err(format!(
            "magic {magic:?} is not \"n+2\": only single-file NIfTI-2 (.nii) is read"
        ));
    }
    let (d, frames) = nifti_dims(i64at(16), std::array::from_fn(|k| i64at(24 + 8 * k)))?;
    if d.iter().any(|&x| x > MAX_DIM as i64) {
        return Err(format!(
            "dims {:?}: each extent is out of range: allowed 1..={MAX_DIM}",
            d
        ));
    }
    let pix = [f64at(112), f64at(120), f64at(128)];
    let vox = i64at(168);
    if vox < 0 {
        return Err(format!("vox_offset {vox} is invalid"));
    }
    let (bytes, vox) = nifti_checks(
        i16at(12),
        i16at(14),
        pix,
        vox as f64,
        f64at(176),
        f64at(184),
    )?;
    Ok(NiftiHead {
        dims: [d[0] as usize, d[1] as usize, d[2] as usize],
        datatype: i16at(12),
        bytes,
        vox_offset: vox,
        little,
        frames: frames as usize,
        slope: f64at(176),
        inter: f64at(184),
    })
}

/// Write a NIfTI-2 `.nii` file (uncompressed, little endian) — for tests.
pub fn write_nifti2(path: &Path, v: &Volume) -> Result<(), CoreError> {
    let mut h = vec![0u8; 544];
    h[0..4].copy_from_slice(&540i32.to_le_bytes());
    h[4..12].copy_from_slice(b"n+2\0\r\n\x1a\n");
    let (dt, bp) = nifti_type(v)?;
    h[12..14].copy_from_slice(&dt.to_le_bytes());
    h[14..16].copy_from_slice(&bp.to_le_bytes());
    let dims = [
        3i64,
        v.dims[0] as i64,
        v.dims[1] as i64,
        v.dims[2] as i64,
        1,
        1,
        1,
        1,
    ];
    for (k, x) in dims.iter().enumerate() {
        h[16 + 8 * k..24 + 8 * k].copy_from_slice(&x.to_le_bytes());
    }
    for k in 0..4 {
        h[104 + 8 * k..112 + 8 * k].copy_from_slice(&1.0f64.to_le_bytes());
    }
    h[168..176].copy_from_slice(&544i64.to_le_bytes());
    h[176..184].copy_from_slice(&v.map.slope.to_le_bytes());
    h[184..192].copy_from_slice(&v.map.inter.to_le_bytes());
    push_voxels(&mut h, v);
    crate::write_atomic(path, &h)
}

/// Write a NIfTI-1 `.nii` file (uncompressed, little endian) — for tests and
/// for exporting the built-in volumes.
pub fn write_nifti(path: &Path, v: &Volume) -> Result<(), CoreError> {
    write_nifti_series(path, std::slice::from_ref(v))
}

/// Write volumes of one size and type as a NIfTI-1 `.nii` file: 3D for one
/// volume, a 4D time series (`dim[4]` = their number) for more. Atomic.
pub fn write_nifti_series(path: &Path, vols: &[Volume]) -> Result<(), CoreError> {
    let v = vols
        .first()
        .ok_or_else(|| CoreError::Volume("a NIfTI file needs at least one volume".into()))?;
    if vols
        .iter()
        .any(|w| w.dims != v.dims || w.bits != v.bits || w.map != v.map)
    {
        return Err(CoreError::Volume(
            "the volumes of a time series must share dims, bits and value map".into(),
        ));
    }
    let mut h = vec![0u8; 352];
    h[0..4].copy_from_slice(&348i32.to_le_bytes());
    let put16 = |h: &mut Vec<u8>, o: usize, x: i16| h[o..o + 2].copy_from_slice(&x.to_le_bytes());
    let put32f = |h: &mut Vec<u8>, o: usize, x: f32| h[o..o + 4].copy_from_slice(&x.to_le_bytes());
    put16(&mut h, 40, if vols.len() > 1 { 4 } else { 3 });
    for k in 0..3 {
        put16(&mut h, 42 + 2 * k, v.dims[k] as i16);
    }
    put16(&mut h, 48, vols.len() as i16);
    let (dt, bp) = nifti_type(v)?;
    put16(&mut h, 70, dt);
    put16(&mut h, 72, bp);
    for k in 0..4 {
        put32f(&mut h, 76 + 4 * k, 1.0);
    }
    put32f(&mut h, 108, 352.0);
    put32f(&mut h, 112, v.map.slope as f32);
    put32f(&mut h, 116, v.map.inter as f32);
    h[344..348].copy_from_slice(b"n+1\0");
    for w in vols {
        push_voxels(&mut h, w);
    }
    crate::write_atomic(path, &h)
}

mod orient;
pub use orient::{nifti_orientation, Orientation};

#[cfg(test)]
mod tests;
