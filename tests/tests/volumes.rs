//! Volume files: the same volume written in every format the readers
//! take renders to identical pixels.

use cube3_core::scene::{Scene, VolumeSource};
use cube3_core::volume::builtin;
use cube3_sim::{render, Model, RenderOptions};

/// NIfTI-1, NIfTI-2, NRRD (raw and gzip, attached and detached) and
/// MetaImage (.mha and .mhd, raw and compressed) of one phantom load to the
/// same voxels and render to the same rtl roots and image as the built-in.
#[test]
fn every_format_renders_identical_pixels() {
    let d = tempfile::tempdir().unwrap();
    let v = builtin::phantom([30, 28, 26], 8).unwrap();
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
    assert_eq!(files.len(), 10);
}
