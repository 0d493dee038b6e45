//! A real scan (nibabel's anatomical.nii, an MRI volume stored as
//! big-endian int16 with negative voxels), brought in by `make real-scans`
//! (`python/tests/real_scans.py` writes it and nibabel's decoding of it into
//! `$CUBE3_REAL_SCANS`). Ignored by a plain `cargo test`; `make test` runs
//! it with the directory set, and then a missing file is a failure.
//!
//! - cube3's NIfTI reader gives nibabel's voxels, as words `stored + 32768`.
//! - Random views (proptest) of it: rtl MIP within the per-sample bound of
//!   Sheared3D-f64 MIP (`cube3_sim::hardcases::mip`) with the scan's faces
//!   zeroed (at non-zero faces the two models' conventions differ by more:
//!   docs/hardcases.md; the unmodified scan measured 249 against a bound
//!   of 220 words at rotate [-135.76, 23.59, 0]), and every model's
//!   composite image of the unmodified scan finite and in [0, 1].

use cube3_core::scene::{Projection, Scene, VolumeSource};
use cube3_core::volume::{load_nifti, Volume};
use cube3_sim::{render, Model, RenderOptions};
use proptest::prelude::*;
use std::path::PathBuf;

fn dir() -> PathBuf {
    PathBuf::from(std::env::var("CUBE3_REAL_SCANS").expect(
        "CUBE3_REAL_SCANS is not set: run `make real-scans` (it fetches nibabel into the venv)",
    ))
}

fn scan() -> Volume {
    load_nifti(&dir().join("anatomical.nii")).expect("anatomical.nii from make real-scans")
}

#[test]
#[ignore = "needs make real-scans (nibabel's test data)"]
fn real_scan_reads_as_nibabel_does() {
    let v = scan();
    let raw = std::fs::read(dir().join("anatomical.i16")).unwrap();
    let want: Vec<u16> = raw
        .chunks_exact(2)
        .map(|c| (i16::from_le_bytes([c[0], c[1]]) as i32 + 32768) as u16)
        .collect();
    assert_eq!(v.dims, [33, 41, 25]);
    assert!(v.data == want);
    assert_eq!(v.map.offset, 32768);
    assert!(
        v.data.iter().any(|w| w < 32768),
        "the scan has negative voxels"
    );
    // Its orientation as nibabel reads it (aff2axcodes of the affine).
    let meta = std::fs::read_to_string(dir().join("anatomical.json")).unwrap();
    let axcodes = meta
        .split("\"axcodes\": \"")
        .nth(1)
        .and_then(|r| r.split('"').next())
        .expect("axcodes in anatomical.json");
    let o = cube3_core::volume::nifti_orientation(&dir().join("anatomical.nii")).unwrap();
    assert_eq!(o.codes, axcodes);
    assert_eq!(o.source, "sform");
}

/// nibabel's float32 volume: quantized to 16-bit words, every value within
/// half a step of nibabel's.
#[test]
#[ignore = "needs make real-scans (nibabel's test data)"]
fn real_float32_scan_within_half_a_step() {
    let v = load_nifti(&dir().join("reoriented_anat_moved.nii")).unwrap();
    let raw = std::fs::read(dir().join("reoriented.f32")).unwrap();
    let want: Vec<f64> = raw
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]) as f64)
        .collect();
    assert_eq!(v.dims, [21, 26, 22]);
    assert_eq!(v.data.len(), want.len());
    let step = v.map.slope;
    for (w, &x) in v.data.iter().zip(&want) {
        assert!((v.map.value(w as f64) - x).abs() <= step / 2.0 * (1.0 + 1e-9) + 1e-9);
    }
}

/// nibabel's two-slice MR series: read as DICOM (sorted along the normal,
/// spacing from ImagePositionPatient: 3 mm between slices of 1.797 mm
/// pixels) and rendered at those proportions by every model.
#[test]
#[ignore = "needs make real-scans (nibabel's test data)"]
fn real_dicom_series_is_read_with_its_spacing() {
    let path = dir().join("dicom-mr");
    let v = cube3_core::dicom::load_dicom_series(&path).unwrap();
    assert_eq!(v.dims[2], 2);
    assert_eq!(&v.spacing[..2], &[1.796875, 1.796875]);
    assert!((v.spacing[2] - 3.0).abs() < 0.01, "{:?}", v.spacing);
    let mut s = Scene::builtin_default();
    s.volume = VolumeSource::Dicom { path };
    s.size = [48, 48];
    s.rotate = [60.0, 20.0, 0.0];
    s.projection = Projection::Mip;
    for m in Model::ALL {
        let r = render(&s, &v, m, &RenderOptions::default()).unwrap();
        assert!(r.image.data.iter().any(|p| p[0] > 0.0), "{m:?}");
    }
}

/// nibabel's anisotropic 4D files (NIfTI-1 example4d.nii.gz, 2 × 2 × 2.2
/// mm, and NIfTI-2 example_nifti2.nii.gz): every time step reads as
/// nibabel decodes it, the spacing is nibabel's zooms, and the series
/// renders frame by frame as a time series.
#[test]
#[ignore = "needs make real-scans (nibabel's test data)"]
fn real_anisotropic_4d_files() {
    for (file, stem) in [
        ("example4d.nii.gz", "example4d"),
        ("example_nifti2.nii.gz", "example_nifti2"),
    ] {
        let path = dir().join(file);
        let meta = std::fs::read_to_string(dir().join(format!("{stem}.json"))).unwrap();
        let nums = |key: &str| -> Vec<f64> {
            meta.split(&format!("\"{key}\": ["))
                .nth(1)
                .and_then(|r| r.split(']').next())
                .unwrap()
                .split(',')
                .map(|x| x.trim().parse().unwrap())
                .collect()
        };
        let (shape, zooms) = (nums("shape"), nums("zooms"));
        let frames = shape[3] as usize;
        assert_eq!(cube3_core::volume::nifti_frames(&path).unwrap(), frames);
        let raw = std::fs::read(dir().join(format!("{stem}.i16"))).unwrap();
        let words: Vec<u16> = raw
            .chunks_exact(2)
            .map(|c| (i16::from_le_bytes([c[0], c[1]]) as i32 + 32768) as u16)
            .collect();
        let n = words.len() / frames;
        for t in 0..frames {
            let v = cube3_core::volume::load_nifti_frame(&path, t).unwrap();
            assert_eq!(
                v.dims.map(|d| d as f64).to_vec(),
                shape[..3].to_vec(),
                "{file}"
            );
            assert!(v.data == words[t * n..(t + 1) * n], "{file} step {t}");
            for k in 0..3 {
                assert!(
                    (v.spacing[k] - zooms[k]).abs() < 1e-5,
                    "{file}: {:?} {zooms:?}",
                    v.spacing
                );
            }
        }
        assert!(zooms[2] > zooms[0] * 1.05, "{file} is anisotropic");
        let mut s = Scene::builtin_default();
        s.volume = VolumeSource::Nifti { path: path.clone() };
        s.frames = Some(frames);
        s.size = [48, 48];
        s.projection = Projection::Mip;
        let mut images = Vec::new();
        for t in 0..frames {
            let v = s.volume_at(t).unwrap();
            images.push(
                render(&s, &v, Model::Rtl, &RenderOptions::default())
                    .unwrap()
                    .image,
            );
        }
        assert!(images[0].data.iter().any(|p| p[0] > 0.0), "{file}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    #[ignore = "needs make real-scans (nibabel's test data)"]
    fn real_scan_random_views_hold(a in -180.0f64..180.0, b in -90.0f64..90.0, c in -180.0f64..180.0) {
        let v = scan();
        let rot = [a, b, c];
        let inner = cube3_sim::hardcases::mip::zero_faces(v.clone());
        let (worst, bound, _) = cube3_sim::hardcases::mip::mip_vs_f64(&inner, rot).unwrap();
        prop_assert!(worst <= bound, "rotate {rot:?}: rtl MIP {worst} from Sheared3D-f64 > bound {bound}");
        let mut s = Scene::builtin_default();
        s.volume = VolumeSource::Nifti { path: dir().join("anatomical.nii") };
        s.rotate = rot;
        s.size = [48, 48];
        s.projection = Projection::Composite;
        // An MRI ramp in the scan's values.
        s.transfer.opacity = vec![[0.0, 0.0], [8000.0, 0.0], [12000.0, 0.5], [40000.0, 0.5]];
        for m in Model::ALL {
            let r = render(&s, &v, m, &RenderOptions::default()).unwrap();
            prop_assert!(r.image.data.iter().all(|p| p.iter().all(|x| x.is_finite() && (0.0..=1.0).contains(x))), "{m:?} {rot:?}");
        }
    }
}
