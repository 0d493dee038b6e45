//! Tests of the volume readers and writers (NIfTI-1/2, raw, builtins).
use super::*;

/// A 4D NIfTI file is a time series: each step reads back as written,
/// `load_nifti` says to render it as one, a step past `dim[4]` and a
/// file cut inside a step are errors (also gzipped).
#[test]
fn nifti_4d_time_series() {
    let d = tempfile::tempdir().unwrap();
    let vols: Vec<Volume> = (0..3)
        .map(|t| builtin::sphere_at([9, 8, 7], 8, t as f64 / 3.0).unwrap())
        .collect();
    let p = d.path().join("s.nii");
    write_nifti_series(&p, &vols).unwrap();
    assert_eq!(nifti_frames(&p).unwrap(), 3);
    for (t, v) in vols.iter().enumerate() {
        assert_eq!(&load_nifti_frame(&p, t).unwrap(), v, "step {t}");
    }
    let e = load_nifti(&p).unwrap_err().to_string();
    assert!(
        e.contains("4D time series of 3") && e.contains("frames = 3"),
        "{e}"
    );
    let e = load_nifti_frame(&p, 3).unwrap_err().to_string();
    assert!(e.contains("time step 3 is past"), "{e}");
    let bytes = std::fs::read(&p).unwrap();
    let cut = d.path().join("cut.nii");
    std::fs::write(&cut, &bytes[..bytes.len() - 10]).unwrap();
    assert!(load_nifti_frame(&cut, 1).is_ok());
    assert!(load_nifti_frame(&cut, 2)
        .unwrap_err()
        .to_string()
        .contains("truncated"));
    let gz = d.path().join("s.nii.gz");
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    std::io::Write::write_all(&mut e, &bytes).unwrap();
    std::fs::write(&gz, e.finish().unwrap()).unwrap();
    assert_eq!(load_nifti_frame(&gz, 2).unwrap(), vols[2]);
    // One volume is a 3D file, as before.
    write_nifti_series(&p, &vols[..1]).unwrap();
    assert_eq!(load_nifti(&p).unwrap(), vols[0]);
}

#[test]
fn volume_rejects_absurd_dims() {
    assert!(Volume::zeros([0, 4, 4], 8).is_err());
    assert!(Volume::zeros([5000, 4, 4], 8).is_err());
    assert!(Volume::zeros([4096, 4096, 4096], 8)
        .unwrap_err()
        .to_string()
        .contains("limit"));
    assert!(Volume::zeros([4, 4, 4], 12).is_err());
}

#[test]
fn phantom_has_bone_and_air() {
    let v = builtin::phantom([64, 64, 56], 8).unwrap();
    assert_eq!(v.get(0, 0, 0), 0);
    assert!(v.data.iter().any(|x| x > 100));
    assert!(v.data.iter().any(|x| x > 0 && x < 80));
}

#[test]
fn raw_truncated_is_an_error() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("v.raw");
    std::fs::write(&p, vec![7u8; 63]).unwrap();
    let e = load_raw(&p, [4, 4, 4], RawType::U8)
        .unwrap_err()
        .to_string();
    assert!(e.contains("truncated"), "{e}");
    std::fs::write(&p, vec![7u8; 64]).unwrap();
    assert_eq!(
        load_raw(&p, [4, 4, 4], RawType::U8).unwrap().get(3, 3, 3),
        7
    );
}

/// NIfTI-2 (540-byte header, 64-bit dims): the same voxels as
/// NIfTI-1, gzip too, and the same header-first errors.
#[test]
fn nifti2_roundtrip_and_errors() {
    let d = tempfile::tempdir().unwrap();
    let (p1, p2) = (d.path().join("v1.nii"), d.path().join("v2.nii"));
    for v in [
        builtin::sphere([9, 8, 7], 16).unwrap(),
        builtin::phantom([6, 5, 4], 8).unwrap(),
    ] {
        write_nifti(&p1, &v).unwrap();
        write_nifti2(&p2, &v).unwrap();
        assert_eq!(load_nifti(&p2).unwrap(), v);
        assert_eq!(load_nifti(&p2).unwrap(), load_nifti(&p1).unwrap());
    }
    let gz = d.path().join("v2.nii.gz");
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    std::io::Write::write_all(&mut enc, &std::fs::read(&p2).unwrap()).unwrap();
    std::fs::write(&gz, enc.finish().unwrap()).unwrap();
    assert_eq!(load_nifti(&gz).unwrap(), load_nifti(&p2).unwrap());
    let bytes = std::fs::read(&p2).unwrap();
    let err = |b: &[u8]| {
        std::fs::write(&p2, b).unwrap();
        load_nifti(&p2).unwrap_err().to_string()
    };
    assert!(err(&bytes[..bytes.len() - 3]).contains("truncated"));
    assert!(err(&bytes[..500]).contains("too short for a NIfTI-2 header"));
    let mut b = bytes.clone();
    b[24..32].copy_from_slice(&(1i64 << 40).to_le_bytes());
    assert!(err(&b).contains("out of range"), "{}", err(&b));
    let mut b = bytes.clone();
    b[4] = b'x';
    assert!(err(&b).contains("not \"n+2\""));
    // Anisotropic spacing is kept; a 100:1 ratio or a NaN is refused.
    let mut b = bytes.clone();
    b[112..120].copy_from_slice(&2.0f64.to_le_bytes());
    std::fs::write(&p2, &b).unwrap();
    assert_eq!(load_nifti(&p2).unwrap().spacing, [2.0, 1.0, 1.0]);
    b[112..120].copy_from_slice(&100.0f64.to_le_bytes());
    assert!(err(&b).contains("more than 64 times"), "{}", err(&b));
    b[112..120].copy_from_slice(&f64::NAN.to_le_bytes());
    assert!(err(&b).contains("not finite"), "{}", err(&b));
    let mut b = bytes.clone();
    b[12..14].copy_from_slice(&16i16.to_le_bytes());
    assert!(err(&b).contains("not supported"));
    // Scaling is kept in the value map; an infinite intercept is refused.
    let mut b = bytes.clone();
    b[176..184].copy_from_slice(&2.0f64.to_le_bytes());
    b[184..192].copy_from_slice(&(-1024.0f64).to_le_bytes());
    std::fs::write(&p2, &b).unwrap();
    let m = load_nifti(&p2).unwrap().map;
    assert_eq!((m.offset, m.slope, m.inter), (0, 2.0, -1024.0));
    let mut b = bytes;
    b[176..184].copy_from_slice(&2.0f64.to_le_bytes());
    b[184..192].copy_from_slice(&f64::INFINITY.to_le_bytes());
    assert!(err(&b).contains("not finite"), "{}", err(&b));
}

/// Signed CT-like data: int16 with negative voxels and a rescale, written
/// as NIfTI-1, NIfTI-2, NRRD and MetaImage (no rescale there) and read
/// back to the same words and map; values are `slope · stored + inter`.
#[test]
fn signed_rescaled_data_round_trips() {
    let d = tempfile::tempdir().unwrap();
    let v = builtin::ct_sphere([9, 8, 7]).unwrap();
    for (name, f) in [
        (
            "a.nii",
            write_nifti as fn(&Path, &Volume) -> Result<(), CoreError>,
        ),
        ("b.nii", write_nifti2),
    ] {
        let p = d.path().join(name);
        f(&p, &v).unwrap();
        assert_eq!(load_nifti(&p).unwrap(), v, "{name}");
    }
    assert_eq!(v.map.value(32768.0 - 1024.0), -2048.0);
    assert_eq!(v.map.word(-2048.0), 32768.0 - 1024.0);
    // NRRD and MetaImage carry no rescale: refused with the map, and
    // exact without it.
    let p = d.path().join("c.nrrd");
    assert!(crate::formats::write_nrrd(&p, &v, false, false)
        .unwrap_err()
        .to_string()
        .contains("write NIfTI"));
    let mut plain = v.clone();
    plain.map.inter = 0.0;
    crate::formats::write_nrrd(&p, &plain, true, false).unwrap();
    assert_eq!(crate::formats::load_nrrd(&p).unwrap(), plain);
    let p = d.path().join("c.mha");
    crate::formats::write_metaimage(&p, &plain, true, false).unwrap();
    assert_eq!(crate::formats::load_metaimage(&p).unwrap(), plain);
    assert!(!p.with_extension("tmp").exists());
}

#[test]
fn nifti_roundtrip_and_errors() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("v.nii");
    let v = builtin::sphere([9, 8, 7], 16).unwrap();
    write_nifti(&p, &v).unwrap();
    assert_eq!(load_nifti(&p).unwrap(), v);
    // gzip
    let gz = d.path().join("v.nii.gz");
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    std::io::Write::write_all(&mut enc, &std::fs::read(&p).unwrap()).unwrap();
    std::fs::write(&gz, enc.finish().unwrap()).unwrap();
    assert_eq!(load_nifti(&gz).unwrap(), v);
    // truncated
    let bytes = std::fs::read(&p).unwrap();
    std::fs::write(&p, &bytes[..bytes.len() - 10]).unwrap();
    assert!(load_nifti(&p)
        .unwrap_err()
        .to_string()
        .contains("truncated"));
    // absurd dims: rejected before allocating
    let mut b = bytes.clone();
    b[42..44].copy_from_slice(&30000i16.to_le_bytes());
    std::fs::write(&p, &b).unwrap();
    assert!(load_nifti(&p)
        .unwrap_err()
        .to_string()
        .contains("out of range"));
    // wrong header
    std::fs::write(&p, vec![0u8; 400]).unwrap();
    assert!(load_nifti(&p)
        .unwrap_err()
        .to_string()
        .contains("not a NIfTI-1"));
    // Anisotropic spacing is kept (pixdim[1..=3]); a zero pixdim means
    // unknown: cubes.
    let mut b = bytes.clone();
    b[80..84].copy_from_slice(&2.0f32.to_le_bytes());
    b[84..88].copy_from_slice(&0.5f32.to_le_bytes());
    std::fs::write(&p, &b).unwrap();
    assert_eq!(load_nifti(&p).unwrap().spacing, [2.0, 0.5, 1.0]);
    b[84..88].copy_from_slice(&0.0f32.to_le_bytes());
    std::fs::write(&p, &b).unwrap();
    assert_eq!(load_nifti(&p).unwrap().spacing, [1.0; 3]);
}

/// Orientation: none in the files cube3 writes (RAS, voxel order); an
/// sform with a flipped x axis reads as L, a qform with a 180° turn about
/// z as LPS.
#[test]
fn nifti_orientation_reported() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("o.nii");
    let v = builtin::sphere([6, 5, 4], 8).unwrap();
    write_nifti(&p, &v).unwrap();
    let o = nifti_orientation(&p).unwrap();
    assert_eq!((o.source, o.codes.as_str()), ("none", "RAS"));
    let mut b = std::fs::read(&p).unwrap();
    // sform_code 1, srow_x = (-2, 0, 0), srow_y = (0, 2, 0), srow_z = (0, 0, 2).
    b[254..256].copy_from_slice(&1i16.to_le_bytes());
    for (o, x) in [(280, -2.0f32), (296 + 4, 2.0), (312 + 8, 2.0)] {
        b[o..o + 4].copy_from_slice(&x.to_le_bytes());
    }
    std::fs::write(&p, &b).unwrap();
    let o = nifti_orientation(&p).unwrap();
    assert_eq!((o.source, o.codes.as_str()), ("sform", "LAS"));
    // qform only: quaternion (b, c, d) = (0, 0, 1), a 180° turn about z.
    b[254..256].copy_from_slice(&0i16.to_le_bytes());
    b[252..254].copy_from_slice(&1i16.to_le_bytes());
    b[264..268].copy_from_slice(&1.0f32.to_le_bytes());
    std::fs::write(&p, &b).unwrap();
    let o = nifti_orientation(&p).unwrap();
    assert_eq!((o.source, o.codes.as_str()), ("qform", "LPS"));
}

/// float32 NIfTI: quantized to 16-bit words over the data's range, every
/// value within half a step; a NaN voxel and a float32 time series are
/// errors.
#[test]
fn nifti_float32_quantized_to_words() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("f.nii");
    let v = builtin::sphere([6, 5, 4], 16).unwrap();
    write_nifti(&p, &v).unwrap();
    let b = std::fs::read(&p).unwrap();
    let xs: Vec<f32> = (0..v.data.len()).map(|i| -3.5 + 0.37 * i as f32).collect();
    let mut h = b[..352].to_vec();
    h[70..72].copy_from_slice(&16i16.to_le_bytes());
    h[72..74].copy_from_slice(&32i16.to_le_bytes());
    let with = |xs: &[f32]| {
        let mut f = h.clone();
        f.extend(xs.iter().flat_map(|x| x.to_le_bytes()));
        std::fs::write(&p, &f).unwrap();
    };
    with(&xs);
    let got = load_nifti(&p).unwrap();
    let step = got.map.slope;
    assert!((step - (xs[xs.len() - 1] - xs[0]) as f64 / 65535.0).abs() < 1e-12);
    for (w, &x) in got.data.iter().zip(&xs) {
        assert!((got.map.value(w as f64) - x as f64).abs() <= step / 2.0 + 1e-9);
    }
    assert_eq!(
        (got.data.get(0), got.data.get(got.data.len() - 1)),
        (0, 65535)
    );
    let mut bad = xs.clone();
    bad[7] = f32::NAN;
    with(&bad);
    assert!(load_nifti(&p)
        .unwrap_err()
        .to_string()
        .contains("float32 voxel 7"));
}

/// 8-bit volumes are stored in bytes, 16-bit ones in words; the storage
/// never changes a word: equality, `get`, `iter`, `words` and the loaders
/// agree whatever it is, and a word above 255 widens byte storage instead
/// of losing its high byte.
#[test]
fn voxel_storage_is_the_narrowest_that_holds_the_words() {
    let v8 = builtin::phantom([12, 10, 8], 8).unwrap();
    let v16 = builtin::phantom([12, 10, 8], 16).unwrap();
    assert!(matches!(v8.data, Voxels::U8(_)));
    assert!(matches!(v16.data, Voxels::U16(_)));
    let words: Vec<u16> = v8.data.iter().collect();
    assert_eq!(words.len(), v8.data.len());
    assert!(words.iter().any(|&w| w > 100));
    // The same words in the other storage are equal.
    let wide = Voxels::U16(words.clone());
    assert_eq!(v8.data, wide);
    assert!(v8.data == words);
    assert_eq!(&*v8.data.words(), &words[..]);
    assert_eq!(v8.data.max(), *words.iter().max().unwrap());
    let mut other = wide.clone();
    other.set(3, other.get(3) ^ 1);
    assert_ne!(v8.data, other);
    // from_words narrows only what fits.
    assert!(matches!(
        Voxels::from_words(words.clone(), 8),
        Voxels::U8(_)
    ));
    assert!(matches!(
        Voxels::from_words(words.clone(), 16),
        Voxels::U16(_)
    ));
    let mut over = words.clone();
    over[5] = 256;
    assert!(matches!(
        Voxels::from_words(over.clone(), 8),
        Voxels::U16(_)
    ));
    assert!(Voxels::from_words(over.clone(), 8) == over);
    // Writes above 255 widen byte storage, keeping every other word.
    for k in 0..3 {
        let mut d = v8.data.clone();
        match k {
            0 => d.set(7, 300),
            1 => d.update(|i, w| if i == 7 { 300 } else { w }),
            _ => d.fill_with(|i| if i == 7 { 300 } else { words[i] }),
        }
        assert!(matches!(d, Voxels::U16(_)), "{k}");
        let mut want = words.clone();
        want[7] = 300;
        assert!(d == want, "{k}");
    }
    let mut d = v8.data.clone();
    d.fill(9);
    assert!(matches!(d, Voxels::U8(_)) && d.iter().all(|w| w == 9));
    d.fill(999);
    assert!(matches!(d, Voxels::U16(_)) && d.iter().all(|w| w == 999));
    // A raw u8 file is read into bytes, a u16 one into words.
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("v.raw");
    let bytes: Vec<u8> = words.iter().map(|&w| w as u8).collect();
    std::fs::write(&p, &bytes).unwrap();
    let got = load_raw(&p, [12, 10, 8], RawType::U8).unwrap();
    assert!(matches!(got.data, Voxels::U8(_)));
    assert_eq!(got, v8);
    let le: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
    std::fs::write(&p, &le).unwrap();
    let got = load_raw(&p, [12, 10, 8], RawType::U16Le).unwrap();
    assert!(matches!(got.data, Voxels::U16(_)));
    assert!(got.data == words && got.bits == 16);
    // Every file reader keeps 8-bit data in bytes and 16-bit in words,
    // signed 8-bit (words stored + 128) too.
    let mut signed8 = v8.clone();
    signed8.map = ValueMap::scaled(128, 1.0, 0.0).unwrap();
    for (v, narrow) in [(&v8, true), (&signed8, true), (&v16, false)] {
        let sub = dir.path().join(format!("s{}-{}", v.bits, v.map.offset));
        std::fs::create_dir_all(&sub).unwrap();
        let mut got = Vec::new();
        write_nifti(&sub.join("v.nii"), v).unwrap();
        got.push(load_nifti(&sub.join("v.nii")).unwrap());
        crate::formats::write_nrrd(&sub.join("v.nrrd"), v, false, false).unwrap();
        got.push(crate::formats::load_nrrd(&sub.join("v.nrrd")).unwrap());
        crate::formats::write_metaimage(&sub.join("v.mha"), v, false, false).unwrap();
        got.push(crate::formats::load_metaimage(&sub.join("v.mha")).unwrap());
        crate::dicom::write_dicom_series(&sub.join("dcm"), v, "1.2.3.4").unwrap();
        got.push(crate::dicom::load_dicom_series(&sub.join("dcm")).unwrap());
        for (k, g) in got.iter().enumerate() {
            assert_eq!(
                matches!(g.data, Voxels::U8(_)),
                narrow,
                "{} reader {k}",
                v.bits
            );
            assert!(
                g.data == v.data && g.map.offset == v.map.offset,
                "{} reader {k}: {:?} {:?} {:?}",
                v.bits,
                g.map,
                g.bits,
                g.data.iter().take(40).collect::<Vec<_>>()
            );
        }
    }
    // from_words checks the count.
    let err = Volume::from_words([12, 10, 8], 8, vec![0; 5]).unwrap_err();
    assert!(err.to_string().contains("need 960 voxels, got 5"), "{err}");
}
