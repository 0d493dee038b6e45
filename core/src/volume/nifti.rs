//! NIfTI-1 and NIfTI-2 (`.nii`, `.nii.gz`): reading (3D and 4D) and
//! writing.

use super::{check_dims, decode, RawType, ValueMap, Volume, Voxels, MAX_DIM};
use crate::CoreError;
use std::io::Read;
use std::path::Path;

/// Read a NIfTI-1 or NIfTI-2 volume (`.nii` or `.nii.gz`; the version from
/// `sizeof_hdr`, 348 or 540), unsigned 8- or 16-bit (or signed 16-bit with
/// no negative voxels), 3D (a 4th dimension of 1 is accepted). The spacing
/// (`|pixdim[1..=3]|`) is kept on the volume: anisotropic voxels render at
/// their true proportions. The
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
pub(super) fn nifti_head(path: &Path) -> Result<OpenNifti, CoreError> {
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
    // 8-bit data stays in bytes (`Voxels::U8`), 16-bit in words.
    let data = match (h.datatype, h.little) {
        (2, _) => Voxels::U8(body.to_vec()),
        // int8: word = stored + 128.
        (256, _) => Voxels::U8(body.iter().map(|&b| b ^ 0x80).collect()),
        (512, true) => Voxels::U16(decode(body, RawType::U16Le)),
        (512, false) => Voxels::U16(decode(body, RawType::U16Be)),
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
            Voxels::U16(v.into_iter().map(|x| x ^ 0x8000).collect())
        }
        _ => unreachable!("datatype checked in nifti_header"),
    };
    let offset = match h.datatype {
        4 => 32768,
        256 => 128,
        _ => 0,
    };
    let map = ValueMap::scaled(offset, h.slope, h.inter)
        .map_err(|e| CoreError::Volume(format!("{name}: {e}")))?;
    Ok((
        Volume {
            dims: h.dims,
            bits: if h.bytes == 1 { 8 } else { 16 },
            data,
            map,
            spacing: h.spacing,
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
    let (data, map) = super::quantize_values(name, &xs)?;
    Ok((
        Volume {
            dims: h.dims,
            bits: 16,
            data: Voxels::U16(data),
            map,
            spacing: h.spacing,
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

pub(super) struct NiftiHead {
    dims: [usize; 3],
    datatype: i16,
    bytes: u64,
    vox_offset: u64,
    pub(super) little: bool,
    /// Time steps (`dim[4]` of a 4D file; 1 for 3D).
    frames: usize,
    /// `scl_slope`, `scl_inter`.
    slope: f64,
    inter: f64,
    /// `|pixdim[1..=3]|` (1 where the header has 0).
    spacing: [f64; 3],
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
    let (bytes, vox, spacing) = nifti_checks(datatype, bitpix, pix, vox, slope, inter)?;
    Ok(NiftiHead {
        dims: [d[0] as usize, d[1] as usize, d[2] as usize],
        datatype,
        bytes,
        vox_offset: vox,
        little,
        frames: frames as usize,
        slope,
        inter,
        spacing,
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
    // Signed data (word = stored + 32768 or + 128) is written as the
    // stored int16 / int8.
    let flip = match v.map.offset {
        32768 => 0x8000,
        128 => 0x80,
        _ => 0,
    };
    for x in v.data.iter() {
        if v.bits == 8 {
            h.push((x ^ flip) as u8);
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
        (8, 128) => Ok((256, 8)),
        (16, 0) => Ok((512, 16)),
        (16, 32768) => Ok((4, 16)),
        (b, o) => Err(CoreError::Volume(format!(
            "a NIfTI file holds no {b}-bit data with a word offset of {o}"
        ))),
    }
}

/// The checks NIfTI-1 and NIfTI-2 share: a supported datatype (its bytes
/// per voxel), positive finite spacing (returned; `pixdim` 0 is 1), a valid
/// voxel offset, valid scaling.
fn nifti_checks(
    datatype: i16,
    bitpix: i16,
    pix: [f64; 3],
    vox: f64,
    slope: f64,
    inter: f64,
) -> Result<(u64, u64, [f64; 3]), String> {
    let bytes = match (datatype, bitpix) {
        (2, 8) | (256, 8) => 1,
        (512, 16) | (4, 16) => 2,
        (16, 32) => 4,
        _ => {
            return Err(format!(
                "datatype {datatype} / bitpix {bitpix} is not supported: allowed uint8 (2), int8 (256), uint16 (512), int16 (4), float32 (16)"
            ))
        }
    };
    if pix.iter().any(|p| !p.is_finite()) {
        return Err(format!("pixdim {pix:?} is not finite"));
    }
    // pixdim 0 means unknown (NIfTI): then the voxels are taken as cubes.
    let spacing = if pix.iter().all(|p| p.abs() > 0.0) {
        pix.map(f64::abs)
    } else {
        [1.0; 3]
    };
    crate::view::normalized_scale(spacing).map_err(|e| match e {
        CoreError::View(m) => format!("pixdim: {m}"),
        e => e.to_string(),
    })?;
    if !vox.is_finite() || vox < 0.0 || vox > u32::MAX as f64 {
        return Err(format!("vox_offset {vox} is invalid"));
    }
    ValueMap::scaled(0, slope, inter).map_err(|e| format!("scl_inter: {e}"))?;
    Ok((bytes, vox as u64, spacing))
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
    let (bytes, vox, spacing) = nifti_checks(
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
        spacing,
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
    // pixdim[0] (qfac) 1, then the spacing.
    let pix = [1.0, v.spacing[0], v.spacing[1], v.spacing[2]];
    for (k, p) in pix.iter().enumerate() {
        h[104 + 8 * k..112 + 8 * k].copy_from_slice(&p.to_le_bytes());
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
    if vols.iter().any(|w| w.spacing != v.spacing) {
        return Err(CoreError::Volume(
            "the volumes of a time series must share their spacing".into(),
        ));
    }
    // pixdim[0] (qfac) 1, then the spacing (f32, as NIfTI-1 stores it).
    let pix = [1.0, v.spacing[0], v.spacing[1], v.spacing[2]];
    for (k, p) in pix.iter().enumerate() {
        put32f(&mut h, 76 + 4 * k, *p as f32);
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
