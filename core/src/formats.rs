//! NRRD (`.nrrd`, detached `.nhdr`; Teem, 3D Slicer) and MetaImage
//! (`.mha`, detached `.mhd`; ITK) volumes: text headers, raw or compressed
//! data, attached or in a separate file (`docs/volumes.md`).
//!
//! Both readers check the header before anything is allocated or
//! decompressed: the dims against the volume limits, the voxel type,
//! positive spacing (kept on the volume: anisotropic voxels render at
//! their true proportions), one channel, a known encoding; then the data must hold
//! exactly `nx·ny·nz` voxels (a truncated file, or one with more data than
//! the header says, is an error). Unsigned 8- and 16-bit voxels load as
//! they are; signed 16-bit loads when no voxel is negative (as for NIfTI).

use crate::volume::{check_dims, ValueMap, Volume, Voxels};
use crate::CoreError;
use std::io::Read;
use std::path::{Path, PathBuf};

/// A voxel type the readers take.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Elem {
    U8,
    /// int8: words `stored + 128`.
    I8,
    U16,
    /// int16: words `stored + 32768`.
    I16,
    /// float32: quantized to 16-bit words over the data's range
    /// (`crate::volume::quantize_values`).
    F32,
}

impl Elem {
    fn bytes(self) -> usize {
        match self {
            Elem::U8 | Elem::I8 => 1,
            Elem::U16 | Elem::I16 => 2,
            Elem::F32 => 4,
        }
    }
}

/// Where and how the voxels are stored.
#[derive(Debug, Clone, PartialEq)]
struct Payload {
    /// The file holding the data.
    file: PathBuf,
    /// Byte offset of the data in `file` (raw: `None` means the data is
    /// the file's last bytes).
    offset: Option<u64>,
    /// Compression: none, gzip (NRRD), zlib (MetaImage).
    codec: Codec,
    /// Most significant byte first.
    big_endian: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Codec {
    Raw,
    Gzip,
    Zlib,
}

fn err(path: &Path, msg: impl std::fmt::Display) -> CoreError {
    CoreError::Volume(format!("{}: {msg}", path.display()))
}

/// Check spacing: positive, finite, no axis more than
/// [`crate::view::MAX_ANISOTROPY`] times another. Returns it.
pub(crate) fn check_spacing(path: &Path, sp: [f64; 3]) -> Result<[f64; 3], CoreError> {
    crate::view::normalized_scale(sp).map_err(|e| match e {
        CoreError::View(m) => err(path, m),
        e => e,
    })?;
    Ok(sp)
}

/// Read the payload: exactly `n` voxels of `e`.
fn read_payload(path: &Path, p: &Payload, dims: [usize; 3], e: Elem) -> Result<Volume, CoreError> {
    check_dims(dims)?;
    let n = dims.iter().product::<usize>();
    let want = (n * e.bytes()) as u64;
    let mut f = std::fs::File::open(&p.file).map_err(|e| CoreError::io(&p.file, e))?;
    let len = f.metadata().map_err(|e| CoreError::io(&p.file, e))?.len();
    let offset = match (p.offset, p.codec) {
        (Some(o), _) => o,
        (None, Codec::Raw) => len.checked_sub(want).ok_or_else(|| {
            err(
                &p.file,
                format!("{len} bytes, but the header's sizes need {want} (truncated file?)"),
            )
        })?,
        (None, _) => return Err(err(path, "a skip of -1 is for raw data only")),
    };
    if offset > len {
        return Err(err(
            &p.file,
            format!("data offset {offset} is past the end ({len} bytes)"),
        ));
    }
    use std::io::Seek;
    f.seek(std::io::SeekFrom::Start(offset))
        .map_err(|e| CoreError::io(&p.file, e))?;
    let reader: Box<dyn Read> = match p.codec {
        Codec::Raw => {
            if len - offset != want {
                return Err(err(
                    &p.file,
                    format!(
                        "{} bytes of data, but the header's sizes {dims:?} of {e:?} need {want} ({})",
                        len - offset,
                        if len - offset < want { "truncated file?" } else { "wrong sizes or type?" }
                    ),
                ));
            }
            Box::new(std::io::BufReader::new(f))
        }
        Codec::Gzip => Box::new(flate2::read::GzDecoder::new(std::io::BufReader::new(f))),
        Codec::Zlib => Box::new(flate2::read::ZlibDecoder::new(std::io::BufReader::new(f))),
    };
    // One byte more than needed tells an over-long stream.
    let mut bytes = Vec::with_capacity(want as usize);
    reader
        .take(want + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| err(&p.file, format!("the compressed data does not decode: {e}")))?;
    if bytes.len() as u64 != want {
        return Err(err(
            &p.file,
            format!(
                "the data holds {}{} bytes, but the header's sizes {dims:?} of {e:?} need {want}",
                if bytes.len() as u64 > want {
                    "more than "
                } else {
                    ""
                },
                bytes.len().min(want as usize)
            ),
        ));
    }
    let word = |c: &[u8]| {
        if p.big_endian {
            u16::from_be_bytes([c[0], c[1]])
        } else {
            u16::from_le_bytes([c[0], c[1]])
        }
    };
    let offset = |o: u32| ValueMap {
        offset: o,
        ..ValueMap::IDENTITY
    };
    // 8-bit data stays in bytes (`Voxels::U8`), 16-bit in words.
    let (data, bits, map) = match e {
        Elem::U8 => (Voxels::U8(bytes), 8, offset(0)),
        Elem::I8 => (
            Voxels::U8(bytes.iter().map(|&b| b ^ 0x80).collect()),
            8,
            offset(128),
        ),
        Elem::U16 => (
            Voxels::U16(bytes.chunks_exact(2).map(word).collect()),
            16,
            offset(0),
        ),
        // int16: word = stored + 32768 (ValueMap).
        Elem::I16 => (
            Voxels::U16(bytes.chunks_exact(2).map(|c| word(c) ^ 0x8000).collect()),
            16,
            offset(32768),
        ),
        Elem::F32 => {
            let xs: Vec<f64> = bytes
                .chunks_exact(4)
                .map(|c| {
                    let b = [c[0], c[1], c[2], c[3]];
                    if p.big_endian {
                        f32::from_be_bytes(b) as f64
                    } else {
                        f32::from_le_bytes(b) as f64
                    }
                })
                .collect();
            let (data, map) = crate::volume::quantize_values(&p.file.display().to_string(), &xs)?;
            (Voxels::U16(data), 16, map)
        }
    };
    Ok(Volume {
        dims,
        bits,
        data,
        map,
        spacing: [1.0; 3],
    })
}

/// A header's lines up to the end of the header: `(lines, bytes of the
/// header)`. NRRD ends at the first empty line; MetaImage at the
/// `ElementDataFile` line. At most 64 KiB of header is read.
fn header_lines(path: &Path, end: impl Fn(&str) -> bool) -> Result<(Vec<String>, u64), CoreError> {
    let f = std::fs::File::open(path).map_err(|e| CoreError::io(path, e))?;
    let mut head = Vec::new();
    f.take(65536)
        .read_to_end(&mut head)
        .map_err(|e| CoreError::io(path, e))?;
    let mut lines = Vec::new();
    let mut pos = 0usize;
    while pos < head.len() {
        let Some(k) = head[pos..].iter().position(|&b| b == b'\n') else {
            return Err(err(
                path,
                "the header does not end (no data after it, or longer than 64 KiB)",
            ));
        };
        let line = String::from_utf8_lossy(&head[pos..pos + k])
            .trim_end_matches('\r')
            .to_string();
        pos += k + 1;
        let done = end(&line);
        lines.push(line);
        if done {
            return Ok((lines, pos as u64));
        }
    }
    Err(err(path, "the header does not end (truncated file?)"))
}

fn numbers<T: std::str::FromStr>(path: &Path, key: &str, v: &str) -> Result<Vec<T>, CoreError> {
    v.split_whitespace()
        .map(|x| {
            x.parse::<T>()
                .map_err(|_| err(path, format!("{key}: {x:?} is not a number")))
        })
        .collect()
}

/// Three numbers (a fourth, for a 4D header's time axis, is ignored).
fn three(path: &Path, key: &str, v: &str) -> Result<[f64; 3], CoreError> {
    let n: Vec<f64> = numbers(path, key, v)?;
    match n.len() {
        3 | 4 => Ok([n[0], n[1], n[2]]),
        k => Err(err(
            path,
            format!("{key} has {k} values: a 3D volume is needed"),
        )),
    }
}

/// Read a NRRD volume (`.nrrd` with attached data, or a detached `.nhdr`
/// header): `type` uchar/uint8, ushort/uint16, short/int16 (no negative
/// voxels); `dimension` 3 (or 4 with a 4th size of 1); `encoding` raw or
/// gzip; `endian`; `spacings` or `space directions` (isotropic); `data
/// file` (one file, relative to the header); `byte skip` (−1: raw data at
/// the file's end) and `line skip`.
pub fn load_nrrd(path: &Path) -> Result<Volume, CoreError> {
    let (lines, hlen) = header_lines(path, |l| l.is_empty())?;
    let magic = lines.first().map(String::as_str).unwrap_or("");
    if !(magic.starts_with("NRRD000") && magic.len() == 8) {
        return Err(err(
            path,
            format!("not a NRRD file: first line {magic:?} (NRRD0001..NRRD0005 expected)"),
        ));
    }
    let mut f = std::collections::BTreeMap::new();
    for l in &lines[1..] {
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        // `key:=value` pairs are free-form annotations.
        if let Some((k, v)) = l.split_once(": ") {
            if !k.contains(":=") {
                f.insert(k.trim().to_ascii_lowercase(), v.trim().to_string());
            }
        } else if !l.contains(":=") {
            return Err(err(
                path,
                format!("header line {l:?} is not \"field: value\""),
            ));
        }
    }
    let get = |k: &str| f.get(k).map(String::as_str);
    let need = |k: &str| get(k).ok_or_else(|| err(path, format!("the header has no {k:?} field")));
    let elem = match need("type")? {
        "uchar" | "unsigned char" | "uint8" | "uint8_t" => Elem::U8,
        "signed char" | "int8" | "int8_t" => Elem::I8,
        "float" => Elem::F32,
        "ushort" | "unsigned short" | "unsigned short int" | "uint16" | "uint16_t" => Elem::U16,
        "short" | "short int" | "signed short" | "signed short int" | "int16" | "int16_t" => {
            Elem::I16
        }
        t => {
            return Err(err(
                path,
                format!(
                    "type {t:?} is not supported: allowed uchar/uint8, signed char/int8, ushort/uint16, short/int16, float"
                ),
            ))
        }
    };
    let dim: usize = need("dimension")?
        .parse()
        .map_err(|_| err(path, "dimension is not a number"))?;
    let sizes: Vec<u64> = numbers(path, "sizes", need("sizes")?)?;
    if sizes.len() != dim || !(dim == 3 || (dim == 4 && sizes[3] == 1)) {
        return Err(err(
            path,
            format!("dimension {dim}, sizes {sizes:?}: a 3D volume is needed"),
        ));
    }
    let dims = [sizes[0], sizes[1], sizes[2]].map(|s| s.min(usize::MAX as u64) as usize);
    check_dims(dims).map_err(|e| err(path, e))?;
    let codec = match need("encoding")? {
        "raw" => Codec::Raw,
        "gzip" | "gz" => Codec::Gzip,
        e => {
            return Err(err(
                path,
                format!("encoding {e:?} is not supported: allowed raw, gzip"),
            ))
        }
    };
    let big_endian = match get("endian") {
        Some("big") => true,
        Some("little") => false,
        None if elem.bytes() == 1 => false,
        None => return Err(err(path, "multi-byte data needs an \"endian\" field")),
        Some(e) => return Err(err(path, format!("endian {e:?}: allowed little, big"))),
    };
    let spacing = if let Some(v) = get("spacings") {
        Some(three(path, "spacings", v)?)
    } else if let Some(v) = get("space directions") {
        // `(x,y,z) (x,y,z) (x,y,z)`: the spacing is each vector's length.
        let vecs: Vec<f64> = v
            .split(')')
            .filter(|s| s.contains('('))
            .map(|s| {
                let inner = s.trim().trim_start_matches('(');
                let c: Result<Vec<f64>, _> =
                    inner.split(',').map(|x| x.trim().parse::<f64>()).collect();
                c.map(|c| c.iter().map(|x| x * x).sum::<f64>().sqrt())
                    .map_err(|_| err(path, format!("space directions: {s:?} is not a vector")))
            })
            .collect::<Result<_, _>>()?;
        if vecs.len() != 3 {
            return Err(err(
                path,
                format!("space directions has {} vectors: 3 needed", vecs.len()),
            ));
        }
        Some([vecs[0], vecs[1], vecs[2]])
    } else {
        None
    };
    let spacing = match spacing {
        Some(sp) => check_spacing(path, sp)?,
        None => [1.0; 3],
    };
    let skip: i64 = get("byte skip")
        .unwrap_or("0")
        .parse()
        .map_err(|_| err(path, "byte skip is not a number"))?;
    let line_skip: usize = get("line skip")
        .unwrap_or("0")
        .parse()
        .map_err(|_| err(path, "line skip is not a number"))?;
    let detached = get("data file").or(get("datafile"));
    let (file, base) = match detached {
        Some(d) if d.starts_with("LIST") || d.contains('%') => {
            return Err(err(
                path,
                format!("data file {d:?}: only a single data file is supported"),
            ))
        }
        Some(d) => {
            let p = path.parent().unwrap_or(Path::new(".")).join(d);
            (p, 0u64)
        }
        None => (path.to_path_buf(), hlen),
    };
    // Line skip: whole lines before the data (raw data of detached files).
    let mut start = base;
    if line_skip > 0 {
        let mut b = Vec::new();
        std::fs::File::open(&file)
            .map_err(|e| CoreError::io(&file, e))?
            .take(1 << 20)
            .read_to_end(&mut b)
            .map_err(|e| CoreError::io(&file, e))?;
        let mut seen = 0;
        let mut at = base as usize;
        while seen < line_skip {
            let k = b[at.min(b.len())..]
                .iter()
                .position(|&c| c == b'\n')
                .ok_or_else(|| {
                    err(
                        &file,
                        format!("line skip {line_skip}: fewer lines in the file"),
                    )
                })?;
            at += k + 1;
            seen += 1;
        }
        start = at as u64;
    }
    let offset = match skip {
        -1 => None,
        s if s >= 0 => Some(start + s as u64),
        s => {
            return Err(err(
                path,
                format!("byte skip {s}: allowed -1 or at least 0"),
            ))
        }
    };
    let mut v = read_payload(
        path,
        &Payload {
            file,
            offset,
            codec,
            big_endian,
        },
        dims,
        elem,
    )?;
    v.spacing = spacing;
    Ok(v)
}

/// Read a MetaImage volume (`.mha` with the data after the header, or a
/// `.mhd` header with `ElementDataFile` naming the raw file): `NDims` 3,
/// `DimSize`, `ElementType` MET_UCHAR / MET_USHORT / MET_SHORT (no
/// negative voxels), one channel, `ElementSpacing` (isotropic),
/// `BinaryDataByteOrderMSB`, `CompressedData` (zlib), `HeaderSize` (−1: raw
/// data at the file's end).
pub fn load_metaimage(path: &Path) -> Result<Volume, CoreError> {
    let (lines, hlen) = header_lines(path, |l| {
        l.split_once('=')
            .is_some_and(|(k, _)| k.trim().eq_ignore_ascii_case("ElementDataFile"))
    })?;
    let mut f = std::collections::BTreeMap::new();
    for l in &lines {
        if l.trim().is_empty() {
            continue;
        }
        let (k, v) = l
            .split_once('=')
            .ok_or_else(|| err(path, format!("header line {l:?} is not \"Key = Value\"")))?;
        f.insert(k.trim().to_ascii_lowercase(), v.trim().to_string());
    }
    let get = |k: &str| f.get(&k.to_ascii_lowercase()).map(String::as_str);
    let need = |k: &str| get(k).ok_or_else(|| err(path, format!("the header has no {k} key")));
    if let Some(t) = get("ObjectType") {
        if !t.eq_ignore_ascii_case("Image") {
            return Err(err(path, format!("ObjectType = {t}: an Image is needed")));
        }
    }
    let nd: usize = need("NDims")?
        .parse()
        .map_err(|_| err(path, "NDims is not a number"))?;
    let sizes: Vec<u64> = numbers(path, "DimSize", need("DimSize")?)?;
    if nd != 3 || sizes.len() != 3 {
        return Err(err(
            path,
            format!("NDims = {nd}, DimSize {sizes:?}: a 3D volume is needed"),
        ));
    }
    let dims = [sizes[0], sizes[1], sizes[2]].map(|s| s.min(usize::MAX as u64) as usize);
    check_dims(dims).map_err(|e| err(path, e))?;
    let elem = match need("ElementType")? {
        "MET_UCHAR" => Elem::U8,
        "MET_CHAR" => Elem::I8,
        "MET_FLOAT" => Elem::F32,
        "MET_USHORT" => Elem::U16,
        "MET_SHORT" => Elem::I16,
        t => {
            return Err(err(
                path,
                format!(
                    "ElementType = {t} is not supported: allowed MET_UCHAR, MET_CHAR, MET_USHORT, MET_SHORT, MET_FLOAT"
                ),
            ))
        }
    };
    if let Some(c) = get("ElementNumberOfChannels") {
        if c.trim() != "1" {
            return Err(err(
                path,
                format!("ElementNumberOfChannels = {c}: one channel is needed"),
            ));
        }
    }
    let spacing = match get("ElementSpacing").or(get("ElementSize")) {
        Some(sp) => check_spacing(path, three(path, "ElementSpacing", sp)?)?,
        None => [1.0; 3],
    };
    let yes = |k: &str| get(k).is_some_and(|v| v.eq_ignore_ascii_case("true") || v == "1");
    let big_endian = yes("BinaryDataByteOrderMSB") || yes("ElementByteOrderMSB");
    if get("BinaryData").is_some_and(|v| v.eq_ignore_ascii_case("false")) {
        return Err(err(
            path,
            "BinaryData = False (ASCII data) is not supported",
        ));
    }
    let codec = if yes("CompressedData") {
        Codec::Zlib
    } else {
        Codec::Raw
    };
    let data = need("ElementDataFile")?;
    let (file, base) = if data.eq_ignore_ascii_case("LOCAL") {
        (path.to_path_buf(), hlen)
    } else if data.starts_with("LIST") || data.contains('%') || data.contains(' ') {
        return Err(err(
            path,
            format!("ElementDataFile = {data}: only LOCAL or a single file is supported"),
        ));
    } else {
        (path.parent().unwrap_or(Path::new(".")).join(data), 0)
    };
    let hs: i64 = get("HeaderSize")
        .unwrap_or("0")
        .parse()
        .map_err(|_| err(path, "HeaderSize is not a number"))?;
    let offset = match hs {
        -1 => None,
        s if s >= 0 => Some(base + s as u64),
        s => {
            return Err(err(
                path,
                format!("HeaderSize = {s}: allowed -1 or at least 0"),
            ))
        }
    };
    let mut v = read_payload(
        path,
        &Payload {
            file,
            offset,
            codec,
            big_endian,
        },
        dims,
        elem,
    )?;
    v.spacing = spacing;
    Ok(v)
}

/// The element type a volume is written as: int16 for signed data. NRRD
/// and MetaImage carry no rescaling, so a scaled volume is refused.
fn elem_of(v: &Volume) -> Result<Elem, CoreError> {
    if v.map.slope != 1.0 || v.map.inter != 0.0 {
        return Err(CoreError::Volume(format!(
            "NRRD and MetaImage carry no rescale slope / intercept ({}, {}): write NIfTI",
            v.map.slope, v.map.inter
        )));
    }
    match (v.bits, v.map.offset) {
        (8, 0) => Ok(Elem::U8),
        (8, 128) => Ok(Elem::I8),
        (16, 0) => Ok(Elem::U16),
        (16, 32768) => Ok(Elem::I16),
        (b, o) => Err(CoreError::Volume(format!(
            "no element type holds {b}-bit data with a word offset of {o}"
        ))),
    }
}

fn voxel_bytes(v: &Volume, big: bool) -> Vec<u8> {
    let mut out = Vec::with_capacity(v.data.len() * 2);
    // Signed data (word = stored + 32768 or + 128) is written as the
    // stored int16 / int8.
    let flip = match v.map.offset {
        32768 => 0x8000,
        128 => 0x80,
        _ => 0,
    };
    for x in v.data.iter().map(|x| x ^ flip) {
        if v.bits == 8 {
            out.push(x as u8);
        } else if big {
            out.extend_from_slice(&x.to_be_bytes());
        } else {
            out.extend_from_slice(&x.to_le_bytes());
        }
    }
    out
}

fn compress(b: &[u8], gzip: bool) -> Result<Vec<u8>, CoreError> {
    use std::io::Write;
    let io = |e: std::io::Error| CoreError::Volume(format!("compressing: {e}"));
    if gzip {
        let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        e.write_all(b).map_err(io)?;
        e.finish().map_err(io)
    } else {
        let mut e = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::fast());
        e.write_all(b).map_err(io)?;
        e.finish().map_err(io)
    }
}

/// Write `v` as NRRD (its spacing, little endian): attached in `path`, or
/// with `detached`, a header at `path` (`.nhdr`) and the data beside it
/// (`path` with `.raw` or `.raw.gz`). Files are written atomically.
pub fn write_nrrd(path: &Path, v: &Volume, gzip: bool, detached: bool) -> Result<(), CoreError> {
    let t = match elem_of(v)? {
        Elem::U8 => "uchar",
        Elem::I8 => "signed char",
        Elem::U16 => "ushort",
        Elem::I16 => "short",
        Elem::F32 => unreachable!("elem_of gives no float"),
    };
    let [nx, ny, nz] = v.dims;
    let data = voxel_bytes(v, false);
    let data = if gzip { compress(&data, true)? } else { data };
    let h = format!(
        "NRRD0004\n# written by cube3\ntype: {t}\ndimension: 3\nsizes: {nx} {ny} {nz}\nspacings: {} {} {}\nencoding: {}\nendian: little\n",
        v.spacing[0],
        v.spacing[1],
        v.spacing[2],
        if gzip { "gzip" } else { "raw" }
    );
    let ext = if gzip { "raw.gz" } else { "raw" };
    write_split(path, h, &data, detached.then_some(ext), |f| match f {
        Some(name) => format!("data file: {name}\n\n"),
        None => "\n".into(),
    })
}

/// Write a text header `h` and its `data`: after the header in `path`, or
/// with `detached = Some(ext)` into `<stem>.<ext>` beside it. The header
/// ends with `last(None)` (attached) or `last(Some(data file name))`.
/// Both files are written atomically, the data first.
fn write_split(
    path: &Path,
    mut h: String,
    data: &[u8],
    detached: Option<&str>,
    last: impl Fn(Option<&str>) -> String,
) -> Result<(), CoreError> {
    match detached {
        Some(ext) => {
            let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("data");
            let name = format!("{stem}.{ext}");
            h += &last(Some(&name));
            crate::write_atomic(&path.with_file_name(&name), data)?;
            crate::write_atomic(path, h.as_bytes())
        }
        None => {
            h += &last(None);
            let mut b = h.into_bytes();
            b.extend_from_slice(data);
            crate::write_atomic(path, &b)
        }
    }
}

/// Write `v` as MetaImage (its spacing, little endian): `.mha` with the data
/// after the header, or with `detached` a `.mhd` header and a `.raw` (or
/// `.zraw` when compressed) beside it. Atomic.
pub fn write_metaimage(
    path: &Path,
    v: &Volume,
    compressed: bool,
    detached: bool,
) -> Result<(), CoreError> {
    let t = match elem_of(v)? {
        Elem::U8 => "MET_UCHAR",
        Elem::I8 => "MET_CHAR",
        Elem::U16 => "MET_USHORT",
        Elem::I16 => "MET_SHORT",
        Elem::F32 => unreachable!("elem_of gives no float"),
    };
    let [nx, ny, nz] = v.dims;
    let data = voxel_bytes(v, false);
    let data = if compressed {
        compress(&data, false)?
    } else {
        data
    };
    let h = format!(
        "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\nCompressedData = {}\n{}DimSize = {nx} {ny} {nz}\nElementSpacing = {} {} {}\nElementNumberOfChannels = 1\nElementType = {t}\n",
        if compressed { "True" } else { "False" },
        if compressed { format!("CompressedDataSize = {}\n", data.len()) } else { String::new() },
        v.spacing[0],
        v.spacing[1],
        v.spacing[2],
    );
    let ext = if compressed { "zraw" } else { "raw" };
    write_split(path, h, &data, detached.then_some(ext), |f| {
        format!("ElementDataFile = {}\n", f.unwrap_or("LOCAL"))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::builtin;

    /// The same volume through every format and encoding reads back
    /// identically, 8- and 16-bit.
    #[test]
    fn nrrd_and_metaimage_round_trip() {
        let d = tempfile::tempdir().unwrap();
        for bits in [8, 16] {
            let v = builtin::phantom([13, 11, 9], bits).unwrap();
            for gzip in [false, true] {
                for detached in [false, true] {
                    let p = d.path().join(format!(
                        "v{bits}{gzip}{detached}.{}",
                        if detached { "nhdr" } else { "nrrd" }
                    ));
                    write_nrrd(&p, &v, gzip, detached).unwrap();
                    assert_eq!(
                        load_nrrd(&p).unwrap(),
                        v,
                        "nrrd gzip {gzip} detached {detached}"
                    );
                    let p = d.path().join(format!(
                        "v{bits}{gzip}{detached}.{}",
                        if detached { "mhd" } else { "mha" }
                    ));
                    write_metaimage(&p, &v, gzip, detached).unwrap();
                    assert_eq!(
                        load_metaimage(&p).unwrap(),
                        v,
                        "mha compressed {gzip} detached {detached}"
                    );
                }
            }
        }
    }

    /// Hand-written headers in the forms other tools write: big endian,
    /// `space directions`, annotations, byte skip, signed data.
    #[test]
    fn nrrd_and_metaimage_headers_as_tools_write_them() {
        let d = tempfile::tempdir().unwrap();
        let mut v = builtin::sphere([6, 5, 4], 16).unwrap();
        // Signed files below hold these too: keep them below 2^15.
        v.data.update(|_, x| x >> 1);
        let be: Vec<u8> = v.data.iter().flat_map(|x| x.to_be_bytes()).collect();
        let p = d.path().join("a.nrrd");
        let mut b = b"NRRD0005\n# Complete NRRD file format specification at:\ntype: short\ndimension: 3\nspace: left-posterior-superior\nsizes: 6 5 4\nspace directions: (0.5,0,0) (0,0.5,0) (0,0,0.5)\nkinds: domain domain domain\nendian: big\nencoding: raw\nspace origin: (0,0,0)\nmodality:=CT\n\n".to_vec();
        b.extend_from_slice(&be);
        std::fs::write(&p, &b).unwrap();
        // Signed: words are stored + 32768, and the map says so.
        let mut signed = v.clone();
        signed.data.update(|_, x| x + 32768);
        signed.map.offset = 32768;
        signed.spacing = [0.5; 3];
        assert_eq!(load_nrrd(&p).unwrap(), signed);
        // Detached with a byte skip.
        std::fs::write(d.path().join("b.raw"), [vec![0u8; 7], be.clone()].concat()).unwrap();
        let p = d.path().join("b.nhdr");
        std::fs::write(&p, "NRRD0004\ntype: uint16\ndimension: 3\nsizes: 6 5 4\nendian: big\nencoding: raw\nbyte skip: 7\ndata file: b.raw\n\n").unwrap();
        assert_eq!(load_nrrd(&p).unwrap(), v);
        let p = d.path().join("c.mhd");
        std::fs::write(d.path().join("c.raw"), &be).unwrap();
        std::fs::write(&p, "ObjectType = Image\nNDims = 3\nDimSize = 6 5 4\nElementSpacing = 0.7 0.7 0.7\nElementType = MET_SHORT\nElementByteOrderMSB = True\nElementDataFile = c.raw\n").unwrap();
        signed.spacing = [0.7; 3];
        assert_eq!(load_metaimage(&p).unwrap(), signed);
    }

    #[test]
    fn nrrd_and_metaimage_errors_are_clear() {
        let d = tempfile::tempdir().unwrap();
        let v = builtin::sphere([6, 5, 4], 8).unwrap();
        let nrrd = |name: &str, head: &str, data: &[u8]| {
            let p = d.path().join(name);
            std::fs::write(&p, [head.as_bytes(), data].concat()).unwrap();
            load_nrrd(&p).unwrap_err().to_string()
        };
        let ok = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 6 5 4\nencoding: raw\n\n";
        let data = v.data.iter().map(|x| x as u8).collect::<Vec<u8>>();
        for (head, body, want) in [
            (ok, &data[..50], "truncated"),
            (ok, &[data.clone(), vec![1]].concat()[..], "wrong sizes or type"),
            ("NRRD0004\ntype: uchar\ndimension: 3\nsizes: 6 5 4\nencoding: bzip2\n\n", &data[..], "encoding \"bzip2\""),
            ("NRRD0004\ntype: double\ndimension: 3\nsizes: 6 5 4\nencoding: raw\n\n", &data[..], "type \"double\""),
            ("NRRD0004\ntype: uchar\ndimension: 3\nsizes: 6 5 4 2\nencoding: raw\n\n", &data[..], "a 3D volume"),
            ("NRRD0004\ntype: uchar\ndimension: 3\nsizes: 100000 100000 100000\nencoding: raw\n\n", &data[..], "out of range"),
            ("NRRD0004\ntype: uchar\ndimension: 3\nsizes: 6 5 4\nspacings: 1 1 200\nencoding: raw\n\n", &data[..], "more than 64 times"),
            ("NRRD0004\ntype: uchar\ndimension: 3\nsizes: 6 5 4\nspacings: 1 0 1\nencoding: raw\n\n", &data[..], "not three positive"),
            ("NRRD0004\ntype: ushort\ndimension: 3\nsizes: 6 5 4\nencoding: raw\n\n", &data[..], "endian"),
            ("NRRD0004\ndimension: 3\nsizes: 6 5 4\nencoding: raw\n\n", &data[..], "\"type\""),
            ("NRRD0004\ntype: uchar\ndimension: 3\nsizes: 6 5 4\nencoding: gzip\n\n", &data[..], "does not decode"),
            ("NIFTI\ntype: uchar\n\n", &data[..], "not a NRRD file"),
            ("NRRD0004\ntype: uchar\ndimension: 3\nsizes: 6 5 4\nencoding: raw\ndata file: LIST\n\n", &data[..], "single data file"),
            ("NRRD0004\ntype: uchar\ndimension: 3\nsizes: 6 5 4\nencoding: raw\ndata file: missing.raw\n\n", &data[..], "missing.raw"),
            ("NRRD0004\ntype: uchar\n", &[][..], "does not end"),
        ] {
            let e = nrrd("x.nrrd", head, body);
            assert!(e.contains(want), "{head:?}: {e}");
        }
        // A gzip stream cut short.
        let z = compress(&data, true).unwrap();
        let e = nrrd(
            "z.nrrd",
            "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 6 5 4\nencoding: gzip\n\n",
            &z[..z.len() / 2],
        );
        assert!(e.contains("decode") || e.contains("holds"), "{e}");
        let mha = |head: &str, data: &[u8]| {
            let p = d.path().join("x.mha");
            std::fs::write(&p, [head.as_bytes(), data].concat()).unwrap();
            load_metaimage(&p).unwrap_err().to_string()
        };
        let ok = "NDims = 3\nDimSize = 6 5 4\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n";
        for (head, body, want) in [
            (ok, &data[..10], "truncated"),
            ("NDims = 3\nDimSize = 6 5 4\nElementType = MET_DOUBLE\nElementDataFile = LOCAL\n", &data[..], "MET_DOUBLE"),
            ("NDims = 2\nDimSize = 6 5\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n", &data[..], "3D volume"),
            ("NDims = 3\nDimSize = 6 5 4\nElementSpacing = 1 -1 3\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n", &data[..], "not three positive"),
            ("NDims = 3\nDimSize = 6 5 4\nElementNumberOfChannels = 3\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n", &data[..], "one channel"),
            ("NDims = 3\nDimSize = 6 5 4\nCompressedData = True\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n", &data[..], "does not decode"),
            ("NDims = 3\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n", &data[..], "DimSize"),
            ("NDims = 3\nDimSize = 6 5 4\nElementType = MET_UCHAR\n", &data[..], "does not end"),
        ] {
            let e = mha(head, body);
            assert!(e.contains(want), "{head:?}: {e}");
        }
        // Signed data with a negative voxel: words are stored + 32768.
        let p = d.path().join("neg.mha");
        let mut b =
            b"NDims = 3\nDimSize = 1 1 2\nElementType = MET_SHORT\nElementDataFile = LOCAL\n"
                .to_vec();
        b.extend_from_slice(&(-5i16).to_le_bytes());
        b.extend_from_slice(&7i16.to_le_bytes());
        std::fs::write(&p, &b).unwrap();
        let v = load_metaimage(&p).unwrap();
        assert_eq!(
            (v.data.into_words(), v.map.offset),
            (vec![32763, 32775], 32768)
        );
        assert_eq!(v.map.value(32763.0), -5.0);
    }
}
