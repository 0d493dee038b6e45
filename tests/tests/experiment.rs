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
