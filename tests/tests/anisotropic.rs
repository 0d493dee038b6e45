//! Anisotropic voxels (issue 18): spacing enters the object-to-world
//! transform; the hardware still works in index space.
//!
//! - The suite's rows (`cube3 hardcases --cases anisotropic-resampled,
//!   anisotropic-round`) hold, and fail when the spacing is ignored (so
//!   they can fail).
//! - rtl and Sheared3D-f64 agree on a lit anisotropic volume as closely as
//!   on its resampling to cubes: SHADE's transform and the golden gradient
//!   scale the same way.
//! - `[volume] spacing` overrides the file's; a bad one is a scene error;
//!   a perspective view of anisotropic voxels is refused naming the spacing.

use cube3_core::image::error_measure;
use cube3_core::scene::{Projection, Scene};
use cube3_sim::hardcases::anisotropic::{
    blobs, extents, resample_z2, sampled, scene, soft_sphere, RESAMPLED_MIP_PCT, ROUND_PX,
    SPHERE_R, VIEWS,
};
use cube3_sim::{render, Model, RenderOptions};

#[test]
fn anisotropic_rows_hold_and_fail_without_the_spacing() {
    for case in ["anisotropic-resampled", "anisotropic-round"] {
        let rows = cube3_sim::hardcases::run(&[case.into()], false, &mut |_| {}).unwrap();
        assert!(rows.len() >= 5, "{case}");
        for r in &rows {
            assert!(r.holds(), "{r:?}");
        }
    }
    // The sphere with its spacing forgotten is squashed along z: seen
    // along x (y across, z up) its height is 16 voxels, not 30 units.
    let mut v = sampled([40, 40, 16], [1.0, 1.0, 2.5], soft_sphere(SPHERE_R));
    let s = scene(v.dims, VIEWS[1], Projection::Mip, false);
    let e = extents(
        &render(&s, &v, Model::Rtl, &RenderOptions::default())
            .unwrap()
            .image,
    );
    assert!((e[0] - e[1]).abs() <= ROUND_PX, "{e:?}");
    v.spacing = [1.0; 3];
    let e = extents(
        &render(&s, &v, Model::Rtl, &RenderOptions::default())
            .unwrap()
            .image,
    );
    assert!((e[0] - e[1]).abs() > 5.0, "{e:?}");
    // The resampled blobs against the (1, 1, 2) volume taken as cubes.
    let mut a = sampled([40, 40, 20], [1.0, 1.0, 2.0], blobs);
    let b = resample_z2(&a);
    a.spacing = [1.0; 3];
    let sa = scene(a.dims, VIEWS[2], Projection::Mip, false);
    let sb = scene(b.dims, VIEWS[2], Projection::Mip, false);
    let ia = render(&sa, &a, Model::Rtl, &RenderOptions::default()).unwrap();
    let ib = render(&sb, &b, Model::Rtl, &RenderOptions::default()).unwrap();
    let e = error_measure(&ia.image, &ib.image).unwrap().pct_of_max;
    assert!(e > 4.0 * RESAMPLED_MIP_PCT, "{e}");
}

/// rtl against Sheared3D-f64, lit (N10): on the (1, 1, 2) blobs as close
/// as on their resampling (each within 1 %, the anisotropic within 1.5×
/// of the resampled), so SHADE's transform (`S⁻¹·M⁻¹`) and the golden
/// gradient (per world unit) scale alike. And `[volume] spacing` on a
/// volume whose file says cubes renders bit for bit as the file's spacing.
#[test]
fn rtl_and_f64_scale_gradients_alike() {
    let a = sampled([40, 40, 20], [1.0, 1.0, 2.0], blobs);
    let b = resample_z2(&a);
    let err = |v: &cube3_core::volume::Volume, rot: [f64; 3]| {
        let s = scene(v.dims, rot, Projection::Composite, true);
        let r = render(&s, v, Model::Rtl, &RenderOptions::default()).unwrap();
        let f = render(&s, v, Model::ShearedF64, &RenderOptions::default()).unwrap();
        error_measure(&r.image, &f.image).unwrap().pct_of_max
    };
    for rot in VIEWS {
        let (ea, eb) = (err(&a, rot), err(&b, rot));
        assert!(ea < 1.0 && eb < 1.0, "{rot:?}: {ea} {eb}");
        assert!(
            ea < 1.5 * eb + 0.05,
            "{rot:?}: anisotropic {ea}, resampled {eb}"
        );
    }
    let mut cubes = a.clone();
    cubes.spacing = [1.0; 3];
    let mut s = scene(a.dims, VIEWS[3], Projection::Composite, true);
    let r = render(&s, &a, Model::Rtl, &RenderOptions::default()).unwrap();
    s.spacing = Some([1.0, 1.0, 2.0]);
    let o = render(&s, &cubes, Model::Rtl, &RenderOptions::default()).unwrap();
    assert!(r.raw == o.raw && r.image.data == o.image.data);
    s.spacing = None;
    let c = render(&s, &cubes, Model::Rtl, &RenderOptions::default()).unwrap();
    assert!(c.raw != r.raw);
}

#[test]
fn scene_spacing_overrides_and_errors() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("s.toml");
    let text = |sp: &str| {
        format!("[volume]\nsource = \"sphere\"\ndims = [16, 16, 8]\n{sp}\n[render]\nprojection = \"mip\"\n")
    };
    std::fs::write(&p, text("spacing = [0.5, 0.5, 1.0]")).unwrap();
    let s = Scene::load(&p).unwrap();
    assert_eq!(s.spacing, Some([0.5, 0.5, 1.0]));
    let v = s.volume.load().unwrap();
    assert_eq!(s.spacing_of(&v), [0.5, 0.5, 1.0]);
    let view = s.view_of(&v).unwrap();
    assert_eq!(view.scale, [1.0, 1.0, 2.0]);
    for (bad, want) in [
        ("spacing = [1.0, 0.0, 1.0]", "not three positive"),
        ("spacing = [1.0, 1.0, 100.0]", "more than 64 times"),
        // The TOML parser's error shows the line.
        ("spacing = [1.0, 1.0]", "spacing = [1.0, 1.0]"),
    ] {
        std::fs::write(&p, text(bad)).unwrap();
        let e = Scene::load(&p).unwrap_err().to_string();
        assert!(e.contains(want) && e.contains("s.toml"), "{bad}: {e}");
    }
    // Perspective takes cubes only.
    let mut s = s;
    s.eye_distance = Some(100.0);
    let e = render(&s, &v, Model::Rtl, &RenderOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("anisotropic") && e.contains("perspective"),
        "{e}"
    );
}
