//! Dynamic (4D) volumes: time series of built-ins and files, every step a
//! new volume rendered from raw voxels with nothing carried over.

use cube3_core::scene::Scene;
use cube3_core::volume::write_nifti;
use cube3_sim::RenderOptions;
use cube3_sim::{render, Model};
use std::path::Path;

fn series(text: &str, dir: &Path) -> Scene {
    Scene::parse(text, &dir.join("s.toml")).unwrap()
}

#[test]
fn dynamic_builtin_steps_differ_and_step_zero_is_the_static_volume() {
    for src in ["sphere", "marschner-lobb", "phantom"] {
        let d = tempfile::tempdir().unwrap();
        let s = series(
            &format!("[volume]\nsource = \"{src}\"\ndims = [24, 24, 20]\nframes = 4\n"),
            d.path(),
        );
        assert_eq!(s.frames, Some(4));
        let v0 = s.volume_at(0).unwrap();
        assert_eq!(
            v0,
            s.volume.load().unwrap(),
            "{src}: step 0 is the static volume"
        );
        let v1 = s.volume_at(1).unwrap();
        assert_ne!(v0.data, v1.data, "{src}: step 1 must differ");
    }
}

/// Rendering a step after other steps gives the same image as rendering it
/// alone: no state carries between frames.
#[test]
fn dynamic_no_state_carries_between_frames() {
    let d = tempfile::tempdir().unwrap();
    let mut s = series(
        "[volume]\nsource = \"phantom\"\ndims = [30, 28, 26]\nframes = 3\n[view]\nrotate = [70, 60, 0]\n[image]\nsize = [48, 48]\n[lighting]\nenabled = true\n",
        d.path(),
    );
    s.size = [48, 48];
    let alone = render(
        &s,
        &s.volume_at(2).unwrap(),
        Model::Rtl,
        &RenderOptions::default(),
    )
    .unwrap();
    for t in 0..3 {
        let r = render(
            &s,
            &s.volume_at(t).unwrap(),
            Model::Rtl,
            &RenderOptions::default(),
        )
        .unwrap();
        if t == 2 {
            assert_eq!(r.raw, alone.raw);
            assert_eq!(r.image, alone.image);
        }
    }
}

#[test]
fn dynamic_file_series_and_errors() {
    let d = tempfile::tempdir().unwrap();
    for t in 0..3 {
        let v = cube3_core::volume::builtin::sphere_at([12, 12, 10], 8, t as f64 / 3.0).unwrap();
        write_nifti(&d.path().join(format!("scan_{:03}.nii", t + 5)), &v).unwrap();
    }
    let s = series(
        "[volume]\nsource = \"nifti\"\npath = \"scan_###.nii\"\nframes = 3\nfirst = 5\n",
        d.path(),
    );
    for t in 0..3 {
        let v = s.volume_at(t).unwrap();
        let want = cube3_core::volume::builtin::sphere_at([12, 12, 10], 8, t as f64 / 3.0).unwrap();
        assert_eq!(v.data, want.data, "step {t}");
    }
    let bad = Scene::parse(
        "[volume]\nsource = \"raw\"\npath = \"scan.raw\"\ndims = [2, 2, 2]\nvoxel_type = \"u8\"\nframes = 3\n",
        &d.path().join("s.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(bad.contains("run of #"), "{bad}");
    // A NIfTI path without # is one 4D file: the same three steps from it,
    // and a step past its dim[4] is an error naming the file.
    let vols: Vec<_> = (0..3)
        .map(|t| cube3_core::volume::builtin::sphere_at([12, 12, 10], 8, t as f64 / 3.0).unwrap())
        .collect();
    cube3_core::volume::write_nifti_series(&d.path().join("scan4d.nii"), &vols).unwrap();
    let s4 = series(
        "[volume]\nsource = \"nifti\"\npath = \"scan4d.nii\"\nframes = 3\n",
        d.path(),
    );
    for (t, want) in vols.iter().enumerate() {
        assert_eq!(&s4.volume_at(t).unwrap(), want, "4D step {t}");
        assert_eq!(s4.volume_at(t).unwrap().data, s.volume_at(t).unwrap().data);
    }
    let s5 = series(
        "[volume]\nsource = \"nifti\"\npath = \"scan4d.nii\"\nframes = 4\n",
        d.path(),
    );
    let e = s5.volume_at(3).unwrap_err().to_string();
    assert!(e.contains("scan4d.nii") && e.contains("past"), "{e}");
    let bad = Scene::parse(
        "[volume]\nsource = \"sphere\"\nframes = 0\n",
        &d.path().join("s.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(bad.contains("volume.frames = 0"), "{bad}");
    // A missing step is a clear error naming the file.
    let s = series(
        "[volume]\nsource = \"nifti\"\npath = \"scan_###.nii\"\nframes = 5\nfirst = 5\n",
        d.path(),
    );
    let e = s.volume_at(4).unwrap_err().to_string();
    assert!(e.contains("scan_009.nii"), "{e}");
}
