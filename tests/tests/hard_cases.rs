//! Hard cases stay numerically stable: 45° views, saturating opacity,
//! extreme voxel values, degenerate volumes.

use cube3_core::scene::{Projection, Scene, Transfer, VolumeSource};
use cube3_core::view::View;
use cube3_core::volume::{builtin, Volume};
use cube3_golden::render::Shading;
use cube3_sim::FrameOptions;
use cube3_sim::RenderOptions;
use cube3_sim::{pipeline, render, Model};

fn scene(rotate: [f64; 3], projection: Projection) -> Scene {
    let mut s = Scene::builtin_default();
    s.volume = VolumeSource::Phantom {
        dims: [1, 1, 1],
        bits: 8,
    };
    s.rotate = rotate;
    s.projection = projection;
    s.size = [48, 48];
    // Unlit: these cases test interpolation and compositing; the shaded
    // hard cases are in `shaded_frames.rs`.
    s.lighting = None;
    s
}

/// At exactly 45° the shear is 1, Eq. 3 forces o = 0, and sheared
/// interpolation reduces to the same bilinear interpolation True3D does:
/// the two agree to rounding (the paper's zero error at 45°).
#[test]
fn hard_45_degrees_sheared_equals_true3d() {
    let vol = builtin::phantom([24, 24, 24], 8).unwrap();
    for rot in [
        [0.0, 45.0, 0.0],
        [45.0, 0.0, 0.0],
        [0.0, -45.0, 0.0],
        [0.0, 135.0, 0.0],
    ] {
        let s = scene(rot, Projection::Composite);
        let view = View::new(rot, vol.dims).unwrap();
        assert_eq!(view.offset, 0.0, "{rot:?}");
        assert!(
            view.dx == 1.0 || view.dy == 1.0,
            "{rot:?}: shear {} {}",
            view.dx,
            view.dy
        );
        let sh = Shading {
            transfer: &s.transfer,
            projection: s.projection,
            max: 255.0,
            gradient: None,
        };
        let worst = cube3_tests::sheared_true3d_worst(&vol, &view, &sh);
        assert!(
            worst < 1e-9,
            "{rot:?}: Sheared3D and True3D differ by {worst}"
        );
    }
}

/// Opacity 1 everywhere: every ray saturates at exactly 1.0 (2^A) on its
/// first sample, no channel exceeds it, and the colour is the first
/// sample's colour exactly.
#[test]
fn hard_saturating_opacity_is_exact() {
    let vol = builtin::phantom([20, 20, 20], 8).unwrap();
    let mut s = scene([70.0, 30.0, 0.0], Projection::Composite);
    s.transfer = Transfer {
        opacity: vec![[0.0, 1.0]],
        color: vec![[0.0, 0.25, 0.5, 1.0]],
    };
    let view = View::new(s.rotate, vol.dims).unwrap();
    for skip in [true, false] {
        let f = pipeline(&s, &vol, FrameOptions::with_skip(skip))
            .unwrap()
            .render(&vol, &view);
        for r in &f.base.raw {
            assert_eq!(*r, [4096, 1024, 2048, 4096], "skip {skip}");
        }
    }
}

/// Largest voxel values at 8 and 16 bits: no stage overflows, MIP returns
/// exactly the maximum, and compositing stays within [0, 1].
#[test]
fn hard_extreme_values() {
    for bits in [8u32, 16] {
        let mut v = Volume::zeros([10, 9, 8], bits).unwrap();
        let max = v.max_value();
        v.data.fill(max);
        for rot in [[0.0, 0.0, 0.0], [70.0, 45.0, 0.0], [33.0, 61.0, 17.0]] {
            let mut s = scene(rot, Projection::Mip);
            s.volume = VolumeSource::Phantom { dims: v.dims, bits };
            let view = View::new(rot, v.dims).unwrap();
            let p = pipeline(&s, &v, FrameOptions::default()).unwrap();
            let g = p.trilin.params().guard_bits;
            let f = p.render(&v, &view);
            let top = f.base.raw.iter().map(|r| r[0]).max().unwrap();
            assert_eq!(top, (max as u64) << g, "{bits}-bit {rot:?}");
            s.projection = Projection::Composite;
            s.transfer = Transfer::paper(max as f64);
            let r = render(&s, &v, Model::Rtl, &RenderOptions::default()).unwrap();
            assert!(r
                .image
                .data
                .iter()
                .all(|p| p.iter().all(|c| (0.0..=1.0).contains(c))));
            let raw = r.raw.unwrap();
            assert!(raw.iter().all(|p| p[0] <= 4096 && p[1] <= p[0]));
        }
    }
}

/// Degenerate volumes render without panics: an empty volume is black in
/// every model; slabs one voxel thick along any axis at oblique angles.
#[test]
fn hard_degenerate_volumes() {
    let empty = Volume::zeros([12, 12, 12], 8).unwrap();
    for m in Model::ALL {
        let mut s = scene([70.0, 45.0, 0.0], Projection::Composite);
        s.volume = VolumeSource::Phantom {
            dims: empty.dims,
            bits: 8,
        };
        let r = render(&s, &empty, m, &RenderOptions::default()).unwrap();
        assert!(
            r.image.data.iter().all(|p| *p == [0.0; 3]),
            "{}: empty volume not black",
            m.name()
        );
    }
    for dims in [[16, 16, 1], [1, 16, 16], [16, 1, 16], [1, 1, 20], [2, 1, 1]] {
        let mut v = Volume::zeros(dims, 8).unwrap();
        v.data.fill(200);
        for rot in [
            [0.0, 0.0, 0.0],
            [70.0, 45.0, 0.0],
            [0.0, 90.0, 0.0],
            [89.0, 1.0, 45.0],
        ] {
            for p in [
                Projection::Composite,
                Projection::Mip,
                Projection::MinIp,
                Projection::Xray,
            ] {
                let mut s = scene(rot, p);
                s.volume = VolumeSource::Phantom { dims, bits: 8 };
                for m in Model::ALL {
                    let r = render(&s, &v, m, &RenderOptions::default()).unwrap();
                    assert!(
                        r.image
                            .data
                            .iter()
                            .all(|px| px.iter().all(|c| c.is_finite() && (0.0..=1.0).contains(c))),
                        "{dims:?} {rot:?} {p:?} {}",
                        m.name()
                    );
                }
            }
        }
    }
}

/// Issue 17's translucent slab: 64×64×512 voxels of one density, opacity
/// `x` per sample, viewed along the long axis. Where the default widths
/// lose `x` (`cube3_sim::precision`), the warning names the width that
/// holds it, and at that width the rtl slab is within one grey level of
/// Sheared3D-f64 (plus the compositing tree's own roundings, at most
/// 511 · 2^-(A+1)); where it says no width holds it, 15 bits are indeed
/// more than a grey level off. The centre pixel is the slab seen through.
#[test]
fn slab_warning_and_the_width_it_suggests() {
    let vol = Volume {
        dims: [64, 64, 512],
        bits: 8,
        data: cube3_core::volume::Voxels::U8(vec![100; 64 * 64 * 512]),
        map: Default::default(),
        spacing: [1.0; 3],
    };
    let centre = |s: &Scene, m: Model| {
        let r = render(s, &vol, m, &RenderOptions::default()).unwrap();
        let [w, h] = s.size;
        r.image.data[w / 2 + w * (h / 2)][0]
    };
    for (x, want) in [(0.00015, Some(15)), (0.0001, None), (0.00005, None)] {
        let mut s = scene([0.0, 0.0, 0.0], Projection::Composite);
        s.size = [64, 64];
        s.zoom = 4.0;
        s.transfer = Transfer {
            opacity: vec![[0.0, x], [255.0, x]],
            color: vec![[0.0, 1.0, 1.0, 1.0]],
        };
        let exact = 1.0 - (1.0 - x).powi(512);
        let f64_px = centre(&s, Model::ShearedF64);
        assert!(
            (f64_px - exact).abs() < 1e-6,
            "{x}: f64 {f64_px} exact {exact}"
        );
        let w = cube3_sim::precision_warnings(&s, &vol).unwrap();
        assert!(!w.is_empty(), "{x}: no warning at the default widths");
        assert_eq!((w[0].ray, w[0].suggest), (512, want), "{}", w[0].message);
        let at12 = centre(&s, Model::Rtl);
        assert!(
            (at12 - exact).abs() > 1.0 / 255.0,
            "{x}: the default widths were not off: {at12} vs {exact}"
        );
        let a = want.unwrap_or(15);
        s.widths.alpha_bits = Some(a);
        let wide = centre(&s, Model::Rtl);
        let tree = 511.0 * (-(a as f64 + 1.0)).exp2();
        if want.is_some() {
            assert!(cube3_sim::precision_warnings(&s, &vol).unwrap().is_empty());
            assert!(
                (wide - exact).abs() <= 1.0 / 255.0 + tree,
                "{x} at {a} bits: {wide} vs {exact}"
            );
        } else {
            assert!(
                (wide - exact).abs() > 1.0 / 255.0,
                "{x} at 15 bits: {wide} vs {exact}"
            );
        }
    }
}

/// The whole suite `cube3 hardcases` prints: every row within its bound.
#[test]
fn hardcases_suite_holds() {
    let rows = cube3_sim::hardcases::run(&[], false, &mut |_| {}).unwrap();
    assert!(rows.len() >= 31, "{}", rows.len());
    for r in &rows {
        assert!(r.holds(), "{r:?}");
    }
    // The slab of issue 17 is warned of at the default widths and within
    // one grey level at the width the warning suggests.
    let slab = rows
        .iter()
        .find(|r| r.case.contains("x=0.00015") && r.case.contains("as warned"))
        .unwrap();
    assert!(
        slab.case.contains("A=15") && slab.measured <= 1.0,
        "{slab:?}"
    );
    assert!(cube3_sim::hardcases::run(&["nope".into()], false, &mut |_| {}).is_err());
}
