//! DICOM series (a directory of single-frame slices), through the
//! `dicom-object` crate family: every file is parsed, the slices must be
//! one series (one `SeriesInstanceUID`, rows, columns, pixel spacing,
//! orientation, bits, signedness and rescale), they are sorted by
//! `ImagePositionPatient` along the slice normal (row × column direction),
//! and the slice spacing comes from the positions (uniform within 1 %).
//! Native (uncompressed) transfer syntaxes only; a compressed one is an
//! error naming it. Signed pixels and `RescaleSlope` / `RescaleIntercept`
//! become the volume's [`ValueMap`] (words `stored + 32768`, values in
//! Hounsfield units for CT). Spacing must be isotropic within 1 % for now,
//! as for every reader. Sizes are checked before the voxels are assembled.

use crate::volume::{check_dims, ValueMap, Volume};
use crate::CoreError;
use dicom_object::{open_file, DefaultDicomObject, Tag};
use std::path::{Path, PathBuf};

fn err(path: &Path, msg: impl std::fmt::Display) -> CoreError {
    CoreError::Volume(format!("{}: {msg}", path.display()))
}

const ROWS: Tag = Tag(0x0028, 0x0010);
const COLUMNS: Tag = Tag(0x0028, 0x0011);
const BITS_ALLOCATED: Tag = Tag(0x0028, 0x0100);
const PIXEL_REPRESENTATION: Tag = Tag(0x0028, 0x0103);
const SAMPLES_PER_PIXEL: Tag = Tag(0x0028, 0x0002);
const NUMBER_OF_FRAMES: Tag = Tag(0x0028, 0x0008);
const PIXEL_SPACING: Tag = Tag(0x0028, 0x0030);
const RESCALE_INTERCEPT: Tag = Tag(0x0028, 0x1052);
const RESCALE_SLOPE: Tag = Tag(0x0028, 0x1053);
const IMAGE_POSITION: Tag = Tag(0x0020, 0x0032);
const IMAGE_ORIENTATION: Tag = Tag(0x0020, 0x0037);
const SERIES_UID: Tag = Tag(0x0020, 0x000E);
const PIXEL_DATA: Tag = Tag(0x7FE0, 0x0010);

/// Native transfer syntaxes: implicit VR little endian, explicit VR
/// little endian, explicit VR big endian.
const NATIVE: [&str; 3] = [
    "1.2.840.10008.1.2",
    "1.2.840.10008.1.2.1",
    "1.2.840.10008.1.2.2",
];

/// What one slice says about itself.
#[derive(Debug, Clone, PartialEq)]
struct Slice {
    path: PathBuf,
    series: String,
    rows: usize,
    cols: usize,
    bits: u16,
    signed: bool,
    spacing: [f64; 2],
    orientation: [f64; 6],
    position: [f64; 3],
    slope: f64,
    inter: f64,
    big_endian: bool,
}

fn slice(path: &Path, o: &DefaultDicomObject) -> Result<Slice, CoreError> {
    let ts = o
        .meta()
        .transfer_syntax()
        .trim_end_matches('\0')
        .to_string();
    if !NATIVE.contains(&ts.as_str()) {
        return Err(err(
            path,
            format!(
                "transfer syntax {ts} is compressed or not supported: allowed the native ones ({})",
                NATIVE.join(", ")
            ),
        ));
    }
    let int = |t: Tag, name: &str| -> Result<i64, CoreError> {
        o.element(t)
            .map_err(|_| err(path, format!("{name} is missing")))?
            .to_int::<i64>()
            .map_err(|e| err(path, format!("{name}: {e}")))
    };
    let floats = |t: Tag, name: &str, n: usize| -> Result<Vec<f64>, CoreError> {
        let v = o
            .element(t)
            .map_err(|_| err(path, format!("{name} is missing")))?
            .to_multi_float64()
            .map_err(|e| err(path, format!("{name}: {e}")))?;
        if v.len() != n || v.iter().any(|x| !x.is_finite()) {
            return Err(err(
                path,
                format!("{name} {v:?}: expected {n} finite numbers"),
            ));
        }
        Ok(v)
    };
    let opt_float = |t: Tag, name: &str, default: f64| -> Result<f64, CoreError> {
        match o.element(t) {
            Err(_) => Ok(default),
            Ok(e) => {
                let x = e
                    .to_float64()
                    .map_err(|e| err(path, format!("{name}: {e}")))?;
                if x.is_finite() {
                    Ok(x)
                } else {
                    Err(err(path, format!("{name} {x} is not finite")))
                }
            }
        }
    };
    if let Ok(e) = o.element(SAMPLES_PER_PIXEL) {
        let n = e.to_int::<i64>().unwrap_or(0);
        if n != 1 {
            return Err(err(
                path,
                format!("SamplesPerPixel {n}: only one channel (grey) is supported"),
            ));
        }
    }
    if let Ok(e) = o.element(NUMBER_OF_FRAMES) {
        let n = e.to_int::<i64>().unwrap_or(0);
        if n != 1 {
            return Err(err(
                path,
                format!("NumberOfFrames {n}: only single-frame slices are supported"),
            ));
        }
    }
    let bits = int(BITS_ALLOCATED, "BitsAllocated")?;
    if bits != 8 && bits != 16 {
        return Err(err(path, format!("BitsAllocated {bits}: allowed 8 or 16")));
    }
    let (rows, cols) = (int(ROWS, "Rows")?, int(COLUMNS, "Columns")?);
    if !(1..=4096).contains(&rows) || !(1..=4096).contains(&cols) {
        return Err(err(
            path,
            format!("Rows {rows} x Columns {cols}: allowed 1..=4096 each"),
        ));
    }
    let sp = floats(PIXEL_SPACING, "PixelSpacing", 2)?;
    let or = floats(IMAGE_ORIENTATION, "ImageOrientationPatient", 6)?;
    let pos = floats(IMAGE_POSITION, "ImagePositionPatient", 3)?;
    let slope = opt_float(RESCALE_SLOPE, "RescaleSlope", 1.0)?;
    let inter = opt_float(RESCALE_INTERCEPT, "RescaleIntercept", 0.0)?;
    let series = o
        .element(SERIES_UID)
        .map_err(|_| err(path, "SeriesInstanceUID is missing"))?
        .to_str()
        .map_err(|e| err(path, format!("SeriesInstanceUID: {e}")))?
        .trim_end_matches(['\0', ' '])
        .to_string();
    Ok(Slice {
        path: path.to_path_buf(),
        series,
        rows: rows as usize,
        cols: cols as usize,
        bits: bits as u16,
        signed: int(PIXEL_REPRESENTATION, "PixelRepresentation")? == 1,
        spacing: [sp[0], sp[1]],
        orientation: or.try_into().expect("6 numbers"),
        position: pos.try_into().expect("3 numbers"),
        slope,
        inter,
        big_endian: ts == NATIVE[2],
    })
}

/// Read every DICOM file of directory `dir` as one series (module docs).
/// Files that are not DICOM (no `DICM` preamble) are skipped; a DICOM file
/// that does not parse, or belongs to another series, is an error naming
/// it.
pub fn load_dicom_series(dir: &Path) -> Result<Volume, CoreError> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| CoreError::io(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    // Headers first (every element before PixelData), so that the series
    // is checked and sorted before any pixels are held; the pixels are then
    // read one slice at a time, in order: the peak is the volume plus one
    // slice, not twice the volume.
    let mut slices = Vec::new();
    for p in files {
        if !is_dicom(&p)? {
            continue;
        }
        let o = dicom_object::OpenFileOptions::new()
            .read_until(PIXEL_DATA)
            .open_file(&p)
            .map_err(|e| err(&p, format!("not a readable DICOM file: {e}")))?;
        slices.push(slice(&p, &o)?);
    }
    let first = slices
        .first()
        .ok_or_else(|| {
            err(
                dir,
                "no DICOM files (with the DICM preamble) in this directory",
            )
        })?
        .clone();
    for s in &slices[1..] {
        let what = if s.series != first.series {
            Some(format!(
                "SeriesInstanceUID {} (the first slice: {})",
                s.series, first.series
            ))
        } else if (s.rows, s.cols) != (first.rows, first.cols) {
            Some(format!(
                "{} x {} pixels (the first slice: {} x {})",
                s.rows, s.cols, first.rows, first.cols
            ))
        } else if (s.bits, s.signed) != (first.bits, first.signed) {
            Some("another pixel type".to_string())
        } else if s.spacing != first.spacing || s.orientation != first.orientation {
            Some("another pixel spacing or orientation".to_string())
        } else if (s.slope, s.inter) != (first.slope, first.inter) {
            Some(format!(
                "rescale {} / {} (the first slice: {} / {})",
                s.slope, s.inter, first.slope, first.inter
            ))
        } else {
            None
        };
        if let Some(w) = what {
            return Err(err(
                &s.path,
                format!("a mixed series: {w}; put one series in the directory"),
            ));
        }
    }
    // Sort along the slice normal.
    let o = first.orientation;
    let n = [
        o[1] * o[5] - o[2] * o[4],
        o[2] * o[3] - o[0] * o[5],
        o[0] * o[4] - o[1] * o[3],
    ];
    let along = |s: &Slice| s.position.iter().zip(&n).map(|(a, b)| a * b).sum::<f64>();
    let mut order: Vec<usize> = (0..slices.len()).collect();
    order.sort_by(|&a, &b| along(&slices[a]).total_cmp(&along(&slices[b])));
    let dz: Vec<f64> = order
        .windows(2)
        .map(|w| along(&slices[w[1]]) - along(&slices[w[0]]))
        .collect();
    if let Some((k, _)) = dz.iter().enumerate().find(|(_, &d)| d.abs() < 1e-6) {
        return Err(err(
            &slices[order[k + 1]].path,
            format!(
                "the same ImagePositionPatient as {}",
                slices[order[k]].path.display()
            ),
        ));
    }
    let spacing_z = if dz.is_empty() {
        first.spacing[0]
    } else {
        dz.iter().sum::<f64>() / dz.len() as f64
    };
    if dz.iter().any(|d| (d - spacing_z).abs() > 0.01 * spacing_z) {
        return Err(err(
            dir,
            format!(
                "slice spacing is not uniform: {dz:?} between sorted positions (a missing slice?)"
            ),
        ));
    }
    // Columns are x (PixelSpacing[1] is between columns), rows y.
    let spacing =
        crate::formats::check_spacing(dir, [first.spacing[1], first.spacing[0], spacing_z])?;
    let dims = [first.cols, first.rows, slices.len()];
    check_dims(dims)?;
    let per = first.cols * first.rows;
    let bytes = per * first.bits as usize / 8;
    // 8-bit series are held in bytes (`Voxels::U8`), 16-bit in words.
    let (mut data8, mut data16) = if first.bits == 8 {
        (Vec::with_capacity(per * slices.len()), Vec::new())
    } else {
        (Vec::new(), Vec::with_capacity(per * slices.len()))
    };
    let flip = if first.signed { 0x8000u16 } else { 0 };
    for &k in &order {
        let o = open_file(&slices[k].path)
            .map_err(|e| err(&slices[k].path, format!("not a readable DICOM file: {e}")))?;
        let px = o
            .element(PIXEL_DATA)
            .map_err(|_| err(&slices[k].path, "PixelData is missing"))?
            .to_bytes()
            .map_err(|e| err(&slices[k].path, format!("PixelData: {e}")))?;
        if px.len() < bytes {
            return Err(err(
                &slices[k].path,
                format!(
                    "PixelData has {} bytes, {} x {} pixels need {bytes}",
                    px.len(),
                    first.cols,
                    first.rows
                ),
            ));
        }
        if first.bits == 8 {
            data8.extend(
                px[..bytes]
                    .iter()
                    .map(|&b| if first.signed { b ^ 0x80 } else { b }),
            );
        } else {
            data16.extend(px[..bytes].chunks_exact(2).map(|c| {
                let w = if slices[k].big_endian {
                    u16::from_be_bytes([c[0], c[1]])
                } else {
                    u16::from_le_bytes([c[0], c[1]])
                };
                w ^ flip
            }));
        }
    }
    let offset = match (first.signed, first.bits) {
        (false, _) => 0,
        (true, 8) => 128,
        (true, _) => 32768,
    };
    let map = ValueMap::scaled(offset, first.slope, first.inter).map_err(|e| err(dir, e))?;
    Ok(Volume {
        dims,
        bits: first.bits as u32,
        data: if first.bits == 8 {
            crate::volume::Voxels::U8(data8)
        } else {
            crate::volume::Voxels::U16(data16)
        },
        map,
        spacing,
    })
}

/// A DICOM Part 10 file: 128 bytes of preamble, then `DICM`.
fn is_dicom(p: &Path) -> Result<bool, CoreError> {
    use std::io::Read;
    let mut f = std::fs::File::open(p).map_err(|e| CoreError::io(p, e))?;
    let mut b = [0u8; 132];
    Ok(f.read_exact(&mut b).is_ok() && &b[128..132] == b"DICM")
}

/// Write `v` as a DICOM series into `dir` (one explicit-VR little-endian
/// CT slice a file, the volume's spacing in mm, signed when its words are
/// offset, its rescale) — for tests and for handing a built-in volume to
/// other tools.
pub fn write_dicom_series(dir: &Path, v: &Volume, series_uid: &str) -> Result<(), CoreError> {
    use dicom_core::{DataElement, PrimitiveValue, VR};
    use dicom_object::mem::InMemDicomObject;
    use dicom_object::meta::FileMetaTableBuilder;
    std::fs::create_dir_all(dir).map_err(|e| CoreError::io(dir, e))?;
    let [nx, ny, nz] = v.dims;
    let signed = v.map.offset != 0;
    let flip = if signed { 0x8000u16 } else { 0 };
    for z in 0..nz {
        let uid = format!("{series_uid}.{}", z + 1);
        let mut o = InMemDicomObject::new_empty();
        let s = |x: &str| PrimitiveValue::from(x.to_string());
        o.put(DataElement::new(
            Tag(0x0008, 0x0016),
            VR::UI,
            s("1.2.840.10008.5.1.4.1.1.2"),
        ));
        o.put(DataElement::new(Tag(0x0008, 0x0018), VR::UI, s(&uid)));
        o.put(DataElement::new(Tag(0x0008, 0x0060), VR::CS, s("CT")));
        o.put(DataElement::new(SERIES_UID, VR::UI, s(series_uid)));
        o.put(DataElement::new(
            IMAGE_POSITION,
            VR::DS,
            s(&format!("0\\0\\{}", z as f64 * v.spacing[2])),
        ));
        o.put(DataElement::new(
            IMAGE_ORIENTATION,
            VR::DS,
            s("1\\0\\0\\0\\1\\0"),
        ));
        o.put(DataElement::new(
            SAMPLES_PER_PIXEL,
            VR::US,
            PrimitiveValue::from(1u16),
        ));
        o.put(DataElement::new(
            Tag(0x0028, 0x0004),
            VR::CS,
            s("MONOCHROME2"),
        ));
        o.put(DataElement::new(
            ROWS,
            VR::US,
            PrimitiveValue::from(ny as u16),
        ));
        o.put(DataElement::new(
            COLUMNS,
            VR::US,
            PrimitiveValue::from(nx as u16),
        ));
        o.put(DataElement::new(
            PIXEL_SPACING,
            VR::DS,
            // Row spacing (y) first, then column spacing (x).
            s(&format!("{}\\{}", v.spacing[1], v.spacing[0])),
        ));
        o.put(DataElement::new(
            BITS_ALLOCATED,
            VR::US,
            PrimitiveValue::from(v.bits as u16),
        ));
        o.put(DataElement::new(
            Tag(0x0028, 0x0101),
            VR::US,
            PrimitiveValue::from(v.bits as u16),
        ));
        o.put(DataElement::new(
            Tag(0x0028, 0x0102),
            VR::US,
            PrimitiveValue::from(v.bits as u16 - 1),
        ));
        o.put(DataElement::new(
            PIXEL_REPRESENTATION,
            VR::US,
            PrimitiveValue::from(signed as u16),
        ));
        o.put(DataElement::new(
            RESCALE_INTERCEPT,
            VR::DS,
            s(&format!("{}", v.map.inter)),
        ));
        o.put(DataElement::new(
            RESCALE_SLOPE,
            VR::DS,
            s(&format!("{}", v.map.slope)),
        ));
        let plane = z * nx * ny..(z + 1) * nx * ny;
        let px: Vec<u8> = if v.bits == 8 {
            // Signed 8-bit words are stored + 128: the stored byte is the
            // word with its top bit flipped, as for 16 bits.
            plane
                .map(|i| v.data.get(i) as u8 ^ (flip >> 8) as u8)
                .collect()
        } else {
            plane
                .flat_map(|i| (v.data.get(i) ^ flip).to_le_bytes())
                .collect()
        };
        o.put(DataElement::new(
            PIXEL_DATA,
            if v.bits == 8 { VR::OB } else { VR::OW },
            PrimitiveValue::from(px),
        ));
        let f = o
            .with_meta(
                FileMetaTableBuilder::new()
                    .transfer_syntax(NATIVE[1])
                    .media_storage_sop_class_uid("1.2.840.10008.5.1.4.1.1.2")
                    .media_storage_sop_instance_uid(uid.as_str()),
            )
            .map_err(|e| err(dir, format!("DICOM meta: {e}")))?;
        let path = dir.join(format!("slice{:04}.dcm", z));
        f.write_to_file(&path)
            .map_err(|e| err(&path, format!("write: {e}")))?;
    }
    Ok(())
}
