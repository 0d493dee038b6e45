//! Shaded frames: the ABC + SHADE pipeline against its f64 twin, exact
//! skipping with gradients, the report, and the hard cases with lighting on
//! (45° views, saturating opacity, constant and full-scale volumes).

use cube3_core::gradient::Method;
use cube3_core::image::error_measure;
use cube3_core::scene::{Lighting, Projection, Scene, Transfer, VolumeSource};
use cube3_core::view::View;
use cube3_core::volume::{builtin, Volume};
use cube3_golden::render::Shading;
use cube3_rtl::frame::FrameOptions;
use cube3_sim::RenderOptions;
use cube3_sim::{golden_gradient, pipeline, render, Model};

fn lit(dims: [usize; 3], rotate: [f64; 3], method: Method) -> Scene {
    let mut s = Scene::builtin_default();
    s.volume = VolumeSource::Phantom { dims, bits: 8 };
    s.rotate = rotate;
    s.size = [64, 64];
    s.lighting = Some(Lighting::default());
    s.gradient_method = method;
    s
}

fn raw(s: &Scene, v: &Volume, skip: bool) -> Vec<[u64; 4]> {
    let view = View::new(s.rotate, v.dims).unwrap();
    pipeline(s, v, FrameOptions::with_skip(skip))
        .unwrap()
        .render(v, &view)
        .base
        .raw
}

#[test]
fn shaded_rtl_close_to_sheared_f64_every_method() {
    for m in Method::ALL {
        for angle in [0.0, 30.0, 45.0, 70.0] {
            let s = lit([40, 40, 36], [70.0, angle, 0.0], m);
            let vol = s.volume.load().unwrap();
            let a = render(&s, &vol, Model::Rtl, &RenderOptions::default()).unwrap();
            let b = render(&s, &vol, Model::ShearedF64, &RenderOptions::default()).unwrap();
            let e = error_measure(&a.image, &b.image).unwrap();
            // Shading adds SHADE's LUT and gradient rounding to the unlit
            // quantization error; still a small fraction of one grey level
            // (1/255 = 0.23 % of the largest distance) on average.
            assert!(
                e.pct_of_max < 0.1,
                "{} at {angle}: {} %",
                m.name(),
                e.pct_of_max
            );
            assert!(e.pct_of_max > 0.0, "identical images: not looking");
        }
    }
}

#[test]
fn shaded_skipping_changes_nothing() {
    for m in Method::ALL {
        for angle in [0.0, 45.0, 80.0] {
            let mut s = lit([26, 24, 22], [70.0, angle, 0.0], m);
            let vol = s.volume.load().unwrap();
            assert_eq!(
                raw(&s, &vol, true),
                raw(&s, &vol, false),
                "lit {m:?} {angle}"
            );
            s.gradient_opacity = Some([2.0, 30.0]);
            assert_eq!(
                raw(&s, &vol, true),
                raw(&s, &vol, false),
                "lit+modulated {m:?} {angle}"
            );
            s.lighting = None;
            assert_eq!(
                raw(&s, &vol, true),
                raw(&s, &vol, false),
                "modulated {m:?} {angle}"
            );
            s.gradient_opacity = None;
            assert_eq!(
                raw(&s, &vol, true),
                raw(&s, &vol, false),
                "unlit {m:?} {angle}"
            );
        }
    }
}

/// TRILIN skips the blocks where no sample, nor any gradient neighbour of
/// one, can be visible: on a volume large enough for several blocks of rays
/// and several row chunks (the planes at chunk edges are shared), the image
/// is the same as without skipping and far fewer samples are interpolated.
#[test]
fn shaded_dilated_trilin_skip_is_exact_and_skips() {
    for m in Method::ALL {
        for rotate in [
            [70.0, 45.0, 0.0],
            [0.0, 0.0, 0.0],
            [20.0, 90.0, 0.0],
            [-35.0, 10.0, 5.0],
        ] {
            let mut s = lit([72, 66, 60], rotate, m);
            s.size = [96, 96];
            let vol = s.volume.load().unwrap();
            let view = View::new(s.rotate, vol.dims).unwrap();
            let on = pipeline(&s, &vol, FrameOptions::default())
                .unwrap()
                .render(&vol, &view);
            let off = pipeline(&s, &vol, FrameOptions::with_skip(false))
                .unwrap()
                .render(&vol, &view);
            assert_eq!(on.base.raw, off.base.raw, "{m:?} {rotate:?}");
            let (a, b) = (on.ops.units["trilin"], off.ops.units["trilin"]);
            assert!(
                a * 2 < b,
                "{m:?} {rotate:?}: {a} of {b} samples interpolated"
            );
        }
    }
}

#[test]
fn shaded_report_has_abc_only_when_a_gradient_is_read() {
    let mut s = lit([16, 16, 16], [70.0, 30.0, 0.0], Method::N10);
    let vol = s.volume.load().unwrap();
    let units = |s: &Scene| {
        render(s, &vol, Model::Rtl, &RenderOptions::default())
            .unwrap()
            .report
            .units
    };
    let u = units(&s);
    assert!(u["abc"].ops > 0 && u["shade"].ops == u["abc"].ops, "{u:?}");
    s.lighting = None;
    let u = units(&s);
    assert!(
        !u.contains_key("abc") && !u.contains_key("shade"),
        "unlit: {u:?}"
    );
    assert!(u.contains_key("classify"));
    s.projection = Projection::Mip;
    let u = units(&s);
    assert!(
        !u.contains_key("abc") && !u.contains_key("shade") && !u.contains_key("classify"),
        "MIP: {u:?}"
    );
    s.projection = Projection::Composite;
    s.gradient_opacity = Some([1.0, 20.0]);
    let u = units(&s);
    assert!(
        u.contains_key("abc"),
        "gradient-modulated opacity reads a gradient: {u:?}"
    );
}

/// The gradient of the lit pipeline changes the image: lit and unlit
/// differ, and the three methods differ from each other.
#[test]
fn shaded_methods_and_lighting_change_the_image() {
    let vol = builtin::phantom([30, 30, 28], 8).unwrap();
    let imgs: Vec<Vec<[u64; 4]>> = Method::ALL
        .iter()
        .map(|&m| raw(&lit(vol.dims, [70.0, 30.0, 0.0], m), &vol, true))
        .collect();
    assert_ne!(imgs[0], imgs[1]);
    assert_ne!(imgs[1], imgs[2]);
    let mut s = lit(vol.dims, [70.0, 30.0, 0.0], Method::N10);
    s.lighting = None;
    assert_ne!(raw(&s, &vol, true), imgs[2]);
}

/// 45°: with the same stencil on the same sample positions, shaded
/// Sheared3D equals shaded True3D (the paper's zero error at 45°, lit).
#[test]
fn shaded_hard_45_degrees_sheared_equals_true3d() {
    let vol = builtin::phantom([24, 24, 24], 8).unwrap();
    for m in Method::ALL {
        for rot in [[0.0, 45.0, 0.0], [45.0, 0.0, 0.0]] {
            let s = lit(vol.dims, rot, m);
            let view = View::new(rot, vol.dims).unwrap();
            let sh = Shading {
                transfer: &s.transfer,
                projection: s.projection,
                max: 255.0,
                gradient: golden_gradient(&s, &view),
            };
            let worst = cube3_tests::sheared_true3d_worst(&vol, &view, &sh);
            assert!(worst < 1e-9, "{m:?} {rot:?}: {worst}");
        }
    }
}

/// Opacity 1 everywhere, lit: every ray's alpha is exactly 1.0 and no
/// premultiplied channel exceeds it.
#[test]
fn shaded_hard_saturating_opacity() {
    let vol = builtin::phantom([20, 20, 20], 8).unwrap();
    let mut s = lit(vol.dims, [70.0, 30.0, 0.0], Method::N10);
    s.transfer = Transfer {
        opacity: vec![[0.0, 1.0]],
        color: vec![[0.0, 0.25, 0.5, 1.0]],
    };
    for skip in [true, false] {
        for r in raw(&s, &vol, skip) {
            assert_eq!(r[0], 4096, "skip {skip}");
            assert!(r[1..].iter().all(|&c| c <= 4096), "{r:?}");
        }
    }
}

/// A constant volume has a zero gradient inside: shading there is ambient
/// only (defined, no division by zero) and the rtl frame stays close to the
/// twin; with gradient-modulated opacity the interior (|g| = 0) is fully
/// transparent, so only the faces remain and each interior ray is fainter.
#[test]
fn shaded_hard_constant_volume() {
    let dims = [12, 12, 12];
    let mut vol = Volume::zeros(dims, 8).unwrap();
    vol.data.fill(200);
    let mut s = lit(dims, [20.0, 30.0, 0.0], Method::N6);
    s.transfer = Transfer {
        opacity: vec![[0.0, 0.1]],
        color: vec![[0.0, 1.0, 1.0, 1.0]],
    };
    let view = View::new(s.rotate, dims).unwrap();
    let full = pipeline(&s, &vol, FrameOptions::default())
        .unwrap()
        .render(&vol, &view);
    let check = |s: &Scene| {
        let a = render(s, &vol, Model::Rtl, &RenderOptions::default()).unwrap();
        let b = render(s, &vol, Model::ShearedF64, &RenderOptions::default()).unwrap();
        let e = error_measure(&a.image, &b.image).unwrap();
        assert!(e.pct_of_max < 0.1, "{} %", e.pct_of_max);
    };
    check(&s);
    s.gradient_opacity = Some([1.0, 50.0]);
    check(&s);
    let faces = pipeline(&s, &vol, FrameOptions::default())
        .unwrap()
        .render(&vol, &view);
    let [wb, hb] = full.base.size;
    let c = (hb / 2) * wb + wb / 2;
    assert!(
        faces.base.raw[c][0] > 0 && faces.base.raw[c][0] < full.base.raw[c][0],
        "modulated {:?} vs full {:?}",
        faces.base.raw[c],
        full.base.raw[c]
    );
}

/// Full-scale 16-bit step edges: the largest gradients the ABC can produce
/// go through SHADE without overflow and stay close to the twin.
#[test]
fn shaded_hard_full_scale_16_bit_edges() {
    let dims = [16, 16, 16];
    let mut vol = Volume::zeros(dims, 16).unwrap();
    vol.data
        .fill_with(|i| if (i / 256 + i % 16) % 5 < 2 { 65535 } else { 0 });
    for m in Method::ALL {
        let mut s = lit(dims, [70.0, 30.0, 0.0], m);
        s.volume = VolumeSource::Phantom { dims, bits: 16 };
        s.transfer = Transfer::paper(65535.0);
        let a = render(&s, &vol, Model::Rtl, &RenderOptions::default()).unwrap();
        let b = render(&s, &vol, Model::ShearedF64, &RenderOptions::default()).unwrap();
        let e = error_measure(&a.image, &b.image).unwrap();
        assert!(e.pct_of_max < 0.2, "{m:?}: {} %", e.pct_of_max);
        for r in a.raw.unwrap() {
            assert!(r[0] <= 4096 && r[1..].iter().all(|&c| c <= r[0]), "{r:?}");
        }
    }
}

#[test]
fn shaded_same_result_with_one_and_two_threads() {
    let mut s = lit([30, 28, 26], [70.0, 35.0, 0.0], Method::N10);
    s.gradient_opacity = Some([2.0, 40.0]);
    let vol = s.volume.load().unwrap();
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    for m in Model::ALL {
        let a = pool(1).install(|| render(&s, &vol, m, &RenderOptions::default()).unwrap());
        let b = pool(2).install(|| render(&s, &vol, m, &RenderOptions::default()).unwrap());
        assert_eq!(a.image, b.image, "{}", m.name());
        assert_eq!(a.raw, b.raw);
    }
}

/// Beams whose voxels are all below the first visible density and that no
/// picked block reads are neither fetched nor folded into block maxima
/// (`FrameOptions::beam_skip`). Same image and the same count of every unit but
/// `prp_fetch` (which counts the voxels fetched), lit and unlit, in views
/// whose major axis is x (transposed), y and z, with u along and against the
/// data's first axis. Debug builds fill the skipped beams with the largest
/// voxel value, so a block reading one would change the image.
#[test]
fn beam_skip_changes_nothing_but_the_fetch() {
    let mut skipped = 0;
    for rotate in [
        [70.0, 45.0, 0.0],
        [0.0, 0.0, 0.0],
        [20.0, 90.0, 0.0],
        [-35.0, 10.0, 5.0],
        [30.0, 200.0, 0.0],
        [100.0, 0.0, 15.0],
    ] {
        for (lighting, method) in [
            (true, Method::N10),
            (true, Method::N6),
            (true, Method::N26),
            (false, Method::N10),
        ] {
            let mut s = lit([60, 56, 52], rotate, method);
            s.size = [80, 80];
            if !lighting {
                // Unlit and no gradient read: the frame without a gradient.
                s.lighting = None;
            }
            let vol = s.volume.load().unwrap();
            let view = View::new(s.rotate, vol.dims).unwrap();
            let no_beam_skip = FrameOptions {
                beam_skip: false,
                ..FrameOptions::default()
            };
            let all = pipeline(&s, &vol, no_beam_skip)
                .unwrap()
                .render(&vol, &view);
            let some = pipeline(&s, &vol, FrameOptions::default())
                .unwrap()
                .render(&vol, &view);
            assert_eq!(some.base.raw, all.base.raw, "{rotate:?} lit {lighting}");
            let mut a = all.ops.units.clone();
            let mut b = some.ops.units.clone();
            let (fa, fb) = (a.remove("prp_fetch"), b.remove("prp_fetch"));
            assert_eq!(a, b, "{rotate:?} lit {lighting}");
            assert!(fb <= fa, "{rotate:?}: {fb:?} of {fa:?} voxels fetched");
            skipped += (fb < fa) as usize;
        }
    }
    assert!(skipped >= 20, "beams skipped in only {skipped} frames");
}

/// The lazy gradient window (`FrameOptions::lazy_window`: TRILIN for a
/// block of a plane only up to the slices its rows reach before their rays
/// are opaque) gives the eager window's image and every unit count but
/// `trilin`, which it lowers. Views along every axis, flipped or not, every
/// gradient method, a 2D (magnitude-modulated) table, a volume whose
/// surface is opaque within a few samples, and perspective regions. Debug
/// builds poison every sample of a plane before its slices are
/// interpolated, so a read ahead of the window changes the image.
#[test]
fn lazy_window_changes_nothing_but_trilin() {
    use cube3_core::perspective::Perspective;
    let eager = FrameOptions {
        lazy_window: false,
        ..FrameOptions::default()
    };
    let compare = |a: &cube3_rtl::frame::Frame, b: &cube3_rtl::frame::Frame, what: &str| -> bool {
        assert_eq!(a.base.raw, b.base.raw, "{what}");
        let (mut ua, mut ub) = (a.ops.units.clone(), b.ops.units.clone());
        let (ta, tb) = (ua.remove("trilin"), ub.remove("trilin"));
        assert_eq!(ua, ub, "{what}");
        assert!(tb <= ta, "{what}: {tb:?} of {ta:?}");
        tb < ta
    };
    let mut fewer = 0;
    let mut frames = 0;
    for rotate in [
        [70.0, 45.0, 0.0],
        [0.0, 0.0, 0.0],
        [20.0, 90.0, 0.0],
        [-35.0, 10.0, 5.0],
        [30.0, 200.0, 0.0],
        [100.0, 0.0, 15.0],
    ] {
        for method in [Method::N10, Method::N6, Method::N26] {
            for opaque in [false, true] {
                let mut s = lit([60, 56, 52], rotate, method);
                s.size = [80, 80];
                if opaque {
                    // A dense volume, opaque within a sample or two: rays
                    // end early.
                    s.volume = VolumeSource::MarschnerLobb {
                        dims: [44, 40, 36],
                        bits: 8,
                    };
                    s.transfer = opaque_ramp();
                }
                let vol = s.volume.load().unwrap();
                let view = View::new(s.rotate, vol.dims).unwrap();
                let a = pipeline(&s, &vol, eager).unwrap().render(&vol, &view);
                let b = pipeline(&s, &vol, FrameOptions::default())
                    .unwrap()
                    .render(&vol, &view);
                fewer +=
                    compare(&a, &b, &format!("{rotate:?} {method:?} opaque {opaque}")) as usize;
                frames += 1;
            }
        }
    }
    // A gradient-magnitude-modulated table.
    let mut s = lit([48, 44, 40], [70.0, 45.0, 0.0], Method::N10);
    s.volume = VolumeSource::MarschnerLobb {
        dims: [48, 44, 40],
        bits: 8,
    };
    s.transfer = opaque_ramp();
    s.gradient_opacity = Some([2.0, 30.0]);
    let vol = s.volume.load().unwrap();
    let view = View::new(s.rotate, vol.dims).unwrap();
    let a = pipeline(&s, &vol, eager).unwrap().render(&vol, &view);
    let b = pipeline(&s, &vol, FrameOptions::default())
        .unwrap()
        .render(&vol, &view);
    fewer += compare(&a, &b, "2D table") as usize;
    frames += 1;
    // Perspective regions.
    for (spin, l) in [(30.0, 80.0), (80.0, 70.0)] {
        let mut s = lit([40, 36, 32], [70.0, spin, 0.0], Method::N10);
        s.volume = VolumeSource::MarschnerLobb {
            dims: [40, 36, 32],
            bits: 8,
        };
        s.transfer = opaque_ramp();
        let vol = s.volume.load().unwrap();
        let p = Perspective::new(s.rotate, vol.dims, l).unwrap();
        let (pa, pb) = (
            pipeline(&s, &vol, eager).unwrap(),
            pipeline(&s, &vol, FrameOptions::default()).unwrap(),
        );
        for (k, reg) in p.regions.iter().enumerate() {
            let (a, b) = (pa.render_region(&vol, reg), pb.render_region(&vol, reg));
            fewer += compare(&a, &b, &format!("perspective {spin} {l} region {k}")) as usize;
            frames += 1;
        }
    }
    // The dense volume's frames interpolate less in five of the six views
    // (16 frames with the 2D table; in the sixth, and in these small
    // perspective regions, some ray of every block runs deep). The
    // phantom's thin shells are never opaque: no ray ends early there.
    assert!(
        fewer >= 16,
        "TRILIN lowered in only {fewer} of {frames} frames"
    );
}

/// Opacity 0 below 30, 1.0 from 60: rays end within a few samples.
fn opaque_ramp() -> Transfer {
    Transfer {
        opacity: vec![[0.0, 0.0], [30.0, 0.0], [60.0, 1.0], [255.0, 1.0]],
        color: vec![[0.0, 1.0, 1.0, 1.0]],
    }
}

/// A static volume's [`cube3_sim::Prepared`] structures (the x/y-transposed
/// copy and the beam maxima, made once) give every frame bit for bit and
/// every unit count, in views whose major axis is x (read from the copy),
/// y and z (the row maxima), flipped or not; lit, unlit and MIP; 8-bit
/// data, 8-bit data with a voxel that does not fit in 8 bits (the copy is
/// made in 16), 16-bit data and a volume one voxel thick along x. A
/// `Prepared` of other dimensions is ignored.
#[test]
fn prepared_volumes_render_the_same_frames() {
    use cube3_sim::Prepared;
    let mut vols = Vec::new();
    for bits in [8, 16] {
        vols.push(builtin::phantom([40, 36, 32], bits).unwrap());
    }
    let mut odd = builtin::phantom([40, 36, 32], 8).unwrap();
    odd.data.set(7, 300);
    vols.push(odd);
    vols.push(builtin::phantom([1, 36, 32], 8).unwrap());
    let mut checked = 0;
    for vol in &vols {
        let prep = Prepared::new(vol, FrameOptions::default().isa);
        for rotate in [
            [70.0, 45.0, 0.0],
            [0.0, 0.0, 0.0],
            [20.0, 90.0, 0.0],
            [30.0, 200.0, 0.0],
            [100.0, 0.0, 15.0],
        ] {
            for kind in 0..3 {
                let mut s = lit([40, 36, 32], rotate, Method::N10);
                s.size = [48, 48];
                match kind {
                    0 => {}
                    1 => s.lighting = None,
                    _ => {
                        s.lighting = None;
                        s.projection = Projection::Mip;
                    }
                }
                let view = View::new(s.rotate, vol.dims).unwrap();
                let pl = pipeline(&s, vol, FrameOptions::default()).unwrap();
                let a = pl.render(vol, &view);
                let b = pl.render_prepared(vol, &prep, &view);
                assert_eq!(
                    a.base.raw, b.base.raw,
                    "{:?} {rotate:?} kind {kind}",
                    vol.dims
                );
                assert_eq!(a.ops.units, b.ops.units, "{rotate:?} kind {kind}");
                assert!(!b.ops.stage_ns.contains_key("transpose"));
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 60);
    // Another volume's structures are not read.
    let small = builtin::phantom([20, 18, 16], 8).unwrap();
    let prep = Prepared::new(&vols[0], FrameOptions::default().isa);
    let s = lit([20, 18, 16], [70.0, 45.0, 0.0], Method::N10);
    let view = View::new(s.rotate, small.dims).unwrap();
    let pl = pipeline(&s, &small, FrameOptions::default()).unwrap();
    assert!(!prep.fits(&small));
    assert_eq!(
        pl.render_prepared(&small, &prep, &view).base.raw,
        pl.render(&small, &view).base.raw
    );
}

/// Perspective frames read a [`Prepared`] in every region (each region's
/// view its own major axis) and give the same frames, counts included.
#[test]
fn prepared_volumes_render_the_same_perspective_frames() {
    use cube3_core::perspective::Perspective;
    use cube3_sim::Prepared;
    let (mut checked, mut transposed) = (0, 0);
    for bits in [8, 16] {
        let vol = builtin::phantom([40, 36, 32], bits).unwrap();
        let prep = Prepared::new(&vol, FrameOptions::default().isa);
        for (rotate, l) in [
            ([70.0, 45.0, 0.0], 90.0),
            ([67.2, -28.0, 11.2], 70.0),
            ([20.0, 90.0, 0.0], 120.0),
        ] {
            for unlit in [false, true] {
                let mut s = lit([40, 36, 32], rotate, Method::N10);
                s.size = [48, 48];
                if unlit {
                    s.lighting = None;
                }
                let p = Perspective::new(s.rotate, vol.dims, l).unwrap();
                let pl = pipeline(&s, &vol, FrameOptions::default()).unwrap();
                let a = pl.render_perspective(&vol, &p);
                let b = pl.render_perspective_prepared(&vol, &prep, &p);
                assert_eq!(a.len(), b.len());
                for (k, (fa, fb)) in a.iter().zip(&b).enumerate() {
                    let what = format!("{bits}-bit {rotate:?} {l} unlit {unlit} region {k}");
                    assert_eq!(fa.base.raw, fb.base.raw, "{what}");
                    assert_eq!(fa.ops.units, fb.ops.units, "{what}");
                    for stage in ["transpose", "beams"] {
                        assert!(!fb.ops.stage_ns.contains_key(stage), "{what}: {stage}");
                    }
                    transposed += fa.ops.stage_ns.contains_key("transpose") as usize;
                    checked += 1;
                }
            }
        }
    }
    // Views with more than one region, along more than one axis; without
    // the prepared copy some regions transpose.
    assert!(checked >= 18, "{checked} region frames");
    assert!(transposed > 0);
}

/// The chunks of a shaded frame run heaviest first, each drawn by the next
/// free worker (`Pipeline::run_chunks` with `Geo::chunk_order`): a volume
/// whose content sits in a few chunks away from the first (a phantom in the
/// far corner of a volume, then one nearer the middle) gives the same roots
/// and unit counts at one thread (index order) as at two and three, static
/// (prepared) or not, in a parallel view whose major axis is z (base rows
/// along y) and one whose major axis is x (transposed; base rows along z),
/// each with at least four chunks of 32 base rows.
#[test]
fn shaded_chunk_schedule_changes_nothing() {
    use cube3_sim::Prepared;
    let dims = [20, 160, 120];
    let small = builtin::phantom([20, 40, 40], 8).unwrap();
    let mut checked = 0;
    for (at, zat) in [(110usize, 75usize), (60, 40)] {
        let mut vol = Volume::zeros(dims, 8).unwrap();
        let [nx, ny, _] = dims;
        vol.data.fill_with(|i| {
            let (x, y, z) = (i % nx, i / nx % ny, i / (nx * ny));
            if (at..at + 40).contains(&y) && (zat..zat + 40).contains(&z) {
                small.data.get(x + nx * ((y - at) + 40 * (z - zat)))
            } else {
                0
            }
        });
        let prep = Prepared::new(&vol, FrameOptions::default().isa);
        for (rotate, transposed) in [([10.0, 5.0, 0.0], false), ([0.0, 80.0, 0.0], true)] {
            let mut s = lit(dims, rotate, Method::N10);
            s.size = [48, 48];
            let view = View::new(s.rotate, vol.dims).unwrap();
            assert_eq!(view.axes[0] == 1, transposed, "{rotate:?}");
            assert!(view.base_size()[1] > 3 * 32, "{rotate:?}");
            let pl = pipeline(&s, &vol, FrameOptions::default()).unwrap();
            let frames = |n: usize| {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build()
                    .unwrap();
                pool.install(|| {
                    (
                        pl.render(&vol, &view),
                        pl.render_prepared(&vol, &prep, &view),
                    )
                })
            };
            let (a, ap) = frames(1);
            assert!(a.ops.units["shade"] > 0, "{rotate:?}: nothing visible");
            for n in [2, 3] {
                let (b, bp) = frames(n);
                for (x, y) in [(&a, &b), (&a, &bp), (&ap, &bp)] {
                    assert_eq!(x.base.raw, y.base.raw, "at {at} {rotate:?} {n} threads");
                    assert_eq!(x.ops.units, y.ops.units, "at {at} {rotate:?} {n} threads");
                }
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 8);
}
