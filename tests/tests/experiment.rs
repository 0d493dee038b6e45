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

/// The perspective experiment's claims: the paper's two-voxel divergence
/// at 256³ (D = 256: 2, D = 250: 3), rtl against Sheared3D-f64 flat and
/// small while Sheared3D against VolRen grows with perspective strength,
/// and the per-slice gradient correction helping on diverging rays.
#[test]
fn experiment_perspective_claims() {
    use cube3_core::scene::VolumeSource;
    use cube3_sim::experiment::persp;
    assert_eq!(persp::divergence(256, 256.0).unwrap(), 2);
    assert_eq!(persp::divergence(256, 250.0).unwrap(), 3);
    assert_eq!(persp::divergence(256, 512.0).unwrap(), 2);
    let source = VolumeSource::Phantom {
        dims: [48, 48, 42],
        bits: 8,
    };
    let vol = source.load().unwrap();
    let rows: Vec<persp::PerspRow> = [1.0, 2.0]
        .iter()
        .map(|&rho| persp::perspective_at(&vol, &source, 30.0, rho, [64, 64]).unwrap())
        .collect();
    // Flat: the fixed-point error does not grow with perspective (this
    // small lit volume's parallel figure is itself ~0.2 %).
    assert!(
        rows[1].rtl_vs_sheared_pct < 1.5 * rows[0].rtl_vs_sheared_pct,
        "{rows:?}"
    );
    assert!(
        rows[1].sheared_vs_volren_pct > rows[0].sheared_vs_volren_pct,
        "{rows:?}"
    );
    assert!(rows[1].fov_deg > 40.0 && rows[0].eye_distance.is_infinite());
    let sd = [40; 3];
    let svol = cube3_core::volume::builtin::sphere(sd, 8).unwrap();
    let (c, _) = cube3_core::volume::builtin::sphere_geometry(sd);
    let g = persp::persp_gradients_at(&svol, glam::DVec3::from_array(c), 127.5, 30.0, 2.0).unwrap();
    for m in 0..3 {
        assert!(g.corrected_deg[m] < g.constant_deg[m], "{g:?}");
    }
    // Zoom 2 on a strong perspective view undersamples more than zoom 0.5.
    let rot = cube3_core::view::tilt_then_spin(70.0, 30.0);
    let a = persp::sampling_at([48, 48, 42], rot, 120.0, [64, 64], 0.5).unwrap();
    let b = persp::sampling_at([48, 48, 42], rot, 120.0, [64, 64], 2.0).unwrap();
    assert!(b.undersampled > a.undersampled && b.spacing_px[1] > a.spacing_px[1]);
}
