//! Volume files: the same volume written in every format the readers
//! take renders to identical pixels; signed CT as a DICOM series; a
//! malformed or mixed series is a clear error.

use cube3_core::scene::{Scene, VolumeSource};
use cube3_core::volume::builtin;
use cube3_sim::{render, Model, RenderOptions};

/// NIfTI-1, NIfTI-2, NRRD (raw and gzip, attached and detached),
/// MetaImage (.mha and .mhd, raw and compressed) and a DICOM series of one
/// phantom load to the same voxels and spacing and render to the same rtl
/// roots and image as the built-in — with cubic voxels and with
/// anisotropic ones (0.75 × 0.75 × 2.5 mm, exact in every format's
/// number syntax, NIfTI-1's f32 among them).
#[test]
fn every_format_renders_identical_pixels() {
    for spacing in [[1.0; 3], [0.75, 0.75, 2.5]] {
        every_format_at(spacing);
    }
}

fn every_format_at(spacing: [f64; 3]) {
    let d = tempfile::tempdir().unwrap();
    let mut v = builtin::phantom([30, 28, 26], 8).unwrap();
    v.spacing = spacing;
    let mut files = Vec::new();
    let p = d.path().join("v1.nii");
    cube3_core::volume::write_nifti(&p, &v).unwrap();
    files.push(p);
    let p = d.path().join("v2.nii");
    cube3_core::volume::write_nifti2(&p, &v).unwrap();
    files.push(p);
    for gzip in [false, true] {
        for detached in [false, true] {
            let p = d.path().join(format!(
                "n{gzip}{detached}.{}",
                if detached { "nhdr" } else { "nrrd" }
            ));
            cube3_core::formats::write_nrrd(&p, &v, gzip, detached).unwrap();
            files.push(p);
            let p = d.path().join(format!(
                "m{gzip}{detached}.{}",
                if detached { "mhd" } else { "mha" }
            ));
            cube3_core::formats::write_metaimage(&p, &v, gzip, detached).unwrap();
            files.push(p);
        }
    }
    // A DICOM series: one file a slice, written in reverse order of
    // position so the reader must sort them.
    let series = d.path().join("dicom");
    cube3_core::dicom::write_dicom_series(&series, &v, "1.2.826.0.1.3680043.9.7777.1").unwrap();
    let n = v.dims[2];
    for z in 0..n {
        let a = series.join(format!("slice{z:04}.dcm"));
        std::fs::rename(&a, series.join(format!("img{:04}.dcm", n - 1 - z))).unwrap();
    }
    files.push(series);
    let mut s = Scene::builtin_default();
    s.size = [48, 48];
    s.rotate = [70.0, 30.0, 0.0];
    let want = render(&s, &v, Model::Rtl, &RenderOptions::default()).unwrap();
    for f in &files {
        s.volume = VolumeSource::from_path(f).unwrap();
        let got = s.volume.load().unwrap();
        assert_eq!(got, v, "{}", f.display());
        let r = render(&s, &got, Model::Rtl, &RenderOptions::default()).unwrap();
        assert!(r.raw == want.raw, "{}", f.display());
        assert_eq!(r.image.data, want.image.data, "{}", f.display());
    }
    assert_eq!(files.len(), 11);
}

/// A signed CT-like volume with a rescale as a DICOM series reads back to
/// the same words and map; mixed, truncated and duplicated series are
/// errors naming the file and the problem.
#[test]
fn dicom_series_signed_and_malformed() {
    let d = tempfile::tempdir().unwrap();
    let v = builtin::ct_sphere([20, 18, 12]).unwrap();
    let dir = d.path().join("ct");
    cube3_core::dicom::write_dicom_series(&dir, &v, "1.2.826.0.1.3680043.9.7777.2").unwrap();
    // A file that is not DICOM is skipped.
    std::fs::write(dir.join("README.txt"), "not a slice").unwrap();
    let got = cube3_core::dicom::load_dicom_series(&dir).unwrap();
    assert_eq!(got, v);
    let load = |p: &std::path::Path| {
        cube3_core::dicom::load_dicom_series(p)
            .unwrap_err()
            .to_string()
    };
    // Another series' slice in the directory.
    let other = d.path().join("other");
    cube3_core::dicom::write_dicom_series(&other, &v, "1.2.826.0.1.3680043.9.7777.3").unwrap();
    std::fs::copy(other.join("slice0003.dcm"), dir.join("zz.dcm")).unwrap();
    let e = load(&dir);
    assert!(e.contains("mixed series") && e.contains("zz.dcm"), "{e}");
    std::fs::remove_file(dir.join("zz.dcm")).unwrap();
    // Two slices at one position.
    std::fs::copy(dir.join("slice0003.dcm"), dir.join("dup.dcm")).unwrap();
    let e = load(&dir);
    assert!(e.contains("same ImagePositionPatient"), "{e}");
    std::fs::remove_file(dir.join("dup.dcm")).unwrap();
    // A missing slice: the spacing is not uniform.
    let kept = std::fs::read(dir.join("slice0005.dcm")).unwrap();
    std::fs::remove_file(dir.join("slice0005.dcm")).unwrap();
    let e = load(&dir);
    assert!(e.contains("not uniform"), "{e}");
    std::fs::write(dir.join("slice0005.dcm"), kept).unwrap();
    assert_eq!(cube3_core::dicom::load_dicom_series(&dir).unwrap(), v);
    // A truncated slice (the series is whole again).
    let b = std::fs::read(dir.join("slice0004.dcm")).unwrap();
    std::fs::write(dir.join("slice0004.dcm"), &b[..b.len() - 100]).unwrap();
    let e = load(&dir);
    assert!(e.contains("slice0004.dcm"), "{e}");
    // An empty directory.
    let empty = d.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    assert!(load(&empty).contains("no DICOM files"));
}

/// int8 voxels (words `stored + 128`) through NIfTI-1, NIfTI-2, NRRD and
/// MetaImage read back to the same words and map; float32 NRRD and
/// MetaImage quantize to 16-bit words within half a step of every value,
/// as NIfTI float32 does; a NaN voxel is an error naming it.
#[test]
fn int8_and_float32_formats() {
    use cube3_core::volume::ValueMap;
    let d = tempfile::tempdir().unwrap();
    let mut v = builtin::phantom([10, 9, 8], 8).unwrap();
    v.map = ValueMap {
        offset: 128,
        ..ValueMap::IDENTITY
    };
    v.spacing = [0.5, 0.5, 1.25];
    let p1 = d.path().join("i8.nii");
    cube3_core::volume::write_nifti(&p1, &v).unwrap();
    let p2 = d.path().join("i8-2.nii");
    cube3_core::volume::write_nifti2(&p2, &v).unwrap();
    let p3 = d.path().join("i8.nrrd");
    cube3_core::formats::write_nrrd(&p3, &v, true, false).unwrap();
    let p4 = d.path().join("i8.mhd");
    cube3_core::formats::write_metaimage(&p4, &v, false, true).unwrap();
    for p in [&p1, &p2, &p3, &p4] {
        let got = VolumeSource::from_path(p).unwrap().load().unwrap();
        assert_eq!(got, v, "{}", p.display());
        assert_eq!(got.map.value(0.0), -128.0);
    }
    let head = String::from_utf8_lossy(&std::fs::read(&p3).unwrap()[..80]).to_string();
    assert!(head.contains("type: signed char"), "{head}");
    // float32, little and big endian.
    let n = 6 * 5 * 4;
    let xs: Vec<f32> = (0..n)
        .map(|i| -3.5 + 0.37 * i as f32 - (i as f32).sin())
        .collect();
    let (lo, hi) = xs
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    let step = (hi as f64 - lo as f64) / 65535.0;
    for big in [false, true] {
        let bytes: Vec<u8> = xs
            .iter()
            .flat_map(|x| {
                if big {
                    x.to_be_bytes()
                } else {
                    x.to_le_bytes()
                }
            })
            .collect();
        let p = d.path().join(format!("f{big}.nrrd"));
        let e = if big { "big" } else { "little" };
        let h = format!(
            "NRRD0004\ntype: float\ndimension: 3\nsizes: 6 5 4\nendian: {e}\nencoding: raw\n\n"
        );
        std::fs::write(&p, [h.as_bytes(), &bytes].concat()).unwrap();
        let q = d.path().join(format!("f{big}.mha"));
        let h = format!("ObjectType = Image\nNDims = 3\nDimSize = 6 5 4\nElementType = MET_FLOAT\nElementByteOrderMSB = {}\nElementDataFile = LOCAL\n", if big { "True" } else { "False" });
        std::fs::write(&q, [h.as_bytes(), &bytes].concat()).unwrap();
        for f in [&p, &q] {
            let got = VolumeSource::from_path(f).unwrap().load().unwrap();
            assert_eq!((got.bits, got.dims), (16, [6, 5, 4]), "{}", f.display());
            assert!((got.map.slope - step).abs() < 1e-12 * step.abs().max(1.0));
            for (w, &x) in got.data.iter().zip(&xs) {
                let e = (got.map.value(w as f64) - x as f64).abs();
                assert!(
                    e <= step / 2.0 * (1.0 + 1e-9) + 1e-12,
                    "{}: {e}",
                    f.display()
                );
            }
        }
    }
    let mut bad = xs.clone();
    bad[7] = f32::NAN;
    let bytes: Vec<u8> = bad.iter().flat_map(|x| x.to_le_bytes()).collect();
    let p = d.path().join("nan.nrrd");
    let h = "NRRD0004\ntype: float\ndimension: 3\nsizes: 6 5 4\nendian: little\nencoding: raw\n\n";
    std::fs::write(&p, [h.as_bytes(), &bytes].concat()).unwrap();
    let e = cube3_core::formats::load_nrrd(&p).unwrap_err().to_string();
    assert!(e.contains("voxel 7") && e.contains("NaN"), "{e}");
    // A float without an endianness is refused naming the field.
    let h = "NRRD0004\ntype: float\ndimension: 3\nsizes: 6 5 4\nencoding: raw\n\n";
    std::fs::write(&p, [h.as_bytes(), &bytes].concat()).unwrap();
    let e = cube3_core::formats::load_nrrd(&p).unwrap_err().to_string();
    assert!(e.contains("endian"), "{e}");
}
