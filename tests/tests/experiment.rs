//! The gradient experiment's structural facts on a small sphere.

use cube3_core::volume::builtin;
use cube3_sim::experiment::gradients_at;
use glam::DVec3;

#[test]
fn experiment_gradients_structure() {
    let dims = [48, 48, 48];
    let vol = builtin::sphere(dims, 8).unwrap();
    let (c, _) = builtin::sphere_geometry(dims);
    let c = DVec3::from_array(c);
    let t = 127.5;
    // Axis view: no shear, so the 6- and 10-neighbourhoods are the same stencil.
    let (r0, _) = gradients_at(&vol, c, t, 0.0);
    assert!(r0.points > 500);
    assert!(
        (r0.err_deg[0] - r0.err_deg[2]).abs() < 1e-9,
        "{:?}",
        r0.err_deg
    );
    assert_eq!(r0.naive_deg[0], r0.err_deg[0]);
    // Every method is a usable normal on a smooth sphere.
    for a in [0.0, 20.0, 45.0, 70.0] {
        let (r, _) = gradients_at(&vol, c, t, a);
        for e in r.err_deg {
            assert!(e > 0.0 && e < 10.0, "angle {a}: {:?}", r.err_deg);
        }
    }
    // At 45° the slant-blind reading is far worse than the geometric one.
    let (r45, _) = gradients_at(&vol, c, t, 45.0);
    assert!(r45.naive_deg[0] > 3.0 * r45.err_deg[0], "{r45:?}");
    // Mirror symmetry about 45°: the base plane switches, the error curve mirrors.
    let (a, _) = gradients_at(&vol, c, t, 30.0);
    let (b, _) = gradients_at(&vol, c, t, 60.0);
    assert_ne!(a.major, b.major);
    for k in 0..3 {
        assert!((a.err_deg[k] - b.err_deg[k]).abs() < 0.05, "{a:?} {b:?}");
    }
}

/// §6.1 on a small phantom: Sheared3D equals True3D at 45° (shear 1,
/// o = 0), differs elsewhere, differs from VolRen everywhere, and the rtl
/// model tracks Sheared3D-f64 closer than either golden comparison.
#[test]
fn experiment_interpolation_structure() {
    use cube3_core::scene::VolumeSource;
    use cube3_sim::experiment::interpolation_at;
    let src = VolumeSource::Phantom {
        dims: [40, 40, 36],
        bits: 8,
    };
    let vol = src.load().unwrap();
    let (r45, imgs) = interpolation_at(&vol, &src, 45.0, [64, 64]).unwrap();
    assert!(r45.vs_true3d_pct < 1e-9, "{r45:?}");
    assert!(r45.vs_volren_pct > 0.1, "{r45:?}");
    assert!(
        r45.rtl_vs_true3d_pct > 0.0 && r45.rtl_vs_true3d_pct < 0.1,
        "{r45:?}"
    );
    assert!(
        imgs.iter().all(|i| i.data.iter().any(|p| p[0] > 0.1)),
        "empty image"
    );
    for a in [20.0, 70.0] {
        let (r, _) = interpolation_at(&vol, &src, a, [64, 64]).unwrap();
        assert!(r.vs_true3d_pct > 0.05, "{r:?}");
        // The rtl error includes the template's shear quantization, which
        // can move a discrete-ray step (a different, equally valid sheared
        // neighbourhood); on this 40³ phantom that stays well below the
        // interpolation error itself.
        assert!(r.rtl_vs_sheared_pct < 0.5 * r.vs_true3d_pct, "{r:?}");
    }
}
