//! Perspective views: the frame on a region's rays against the parallel
//! frame, a distant eye against the parallel view, rtl against its f64
//! twin, geometry against the analytic projection, regions without seams
//! or holes, and exact skipping and determinism.

use cube3_core::image::{error_measure, Rgb};
use cube3_core::perspective::{Perspective, Region};
use cube3_core::scene::{Projection, Scene, VolumeSource};
use cube3_core::view::{tilt_then_spin, View};
use cube3_core::volume::{builtin, Volume};
use cube3_rtl::persp_template::PerspTemplateUnit;
use cube3_sim::{pipeline, render, FrameOptions, Model, RenderOptions};
use glam::DVec3;

const EVERY_PROJECTION: [Projection; 5] = [
    Projection::Composite,
    Projection::Mip,
    Projection::MinIp,
    Projection::Xray,
    Projection::FirstOpaque { threshold: 120.0 },
];

/// The tilt that puts the view direction on a cube diagonal (with spin
/// 45°): `acos(1/√3)`.
const CORNER: f64 = 54.735610317245346;

fn phantom_scene(dims: [usize; 3], rotate: [f64; 3], projection: Projection) -> Scene {
    let mut s = Scene::builtin_default();
    s.volume = VolumeSource::Phantom { dims, bits: 8 };
    s.rotate = rotate;
    s.projection = projection;
    s.size = [64, 64];
    s.lighting = None;
    s
}

fn render_image(s: &Scene, v: &Volume, m: Model) -> Rgb {
    render(s, v, m, &RenderOptions::default()).unwrap().image
}

/// With every slope equal, the frame on a region's rays (de-fanning
/// gather, per-ray weights, the region's live ranges) is the parallel
/// frame, bit for bit: every projection, lit and unlit, skipping on and
/// off, at views along every axis.
#[test]
fn equal_slopes_frame_is_the_parallel_frame() {
    let dims = [30, 26, 22];
    for rotate in [
        [70.0, 30.0, 0.0],
        [70.0, 45.0, 0.0],
        [10.0, 80.0, 5.0],
        [-30.0, 120.0, 10.0],
    ] {
        for (k, projection) in EVERY_PROJECTION.iter().enumerate() {
            let mut s = phantom_scene(dims, rotate, *projection);
            if k == 0 {
                s.lighting = Some(Default::default());
            }
            let vol = s.volume.load().unwrap();
            let view = View::new(rotate, dims).unwrap();
            for skip in [true, false] {
                let p = pipeline(&s, &vol, FrameOptions::with_skip(skip)).unwrap();
                let want = p.render(&vol, &view);
                let [wb, hb] = view.base_size();
                let reg = Region {
                    view: view.clone(),
                    eye: DVec3::new(0.0, 0.0, -1.0),
                    origin: view.base_origin(),
                    size: [wb, hb],
                    shift: [0.0; 2],
                };
                let pu = PerspTemplateUnit::new(*p.template.params()).unwrap();
                let tp = &want.template;
                let pt = pu.eval(
                    &vec![tp.dx_q as i64; wb + 1],
                    &vec![tp.dy_q as i64; hb + 2],
                    tp.offset,
                    view.n[2],
                );
                let got = p.render_region_with(&vol, &reg, pt);
                assert!(
                    got.base.raw == want.base.raw,
                    "{rotate:?} {projection:?} skip {skip}: roots differ"
                );
                assert_eq!(got.base.pixels, want.base.pixels);
                for unit in ["trilin", "rpc", "classify", "abc", "shade"] {
                    assert_eq!(
                        got.ops.units.get(unit),
                        want.ops.units.get(unit),
                        "{rotate:?} {projection:?} skip {skip}: {unit}"
                    );
                }
            }
        }
    }
}

/// A very distant eye (10⁷ voxels) is within 0.001 % of the parallel view
/// for every model, at the paper's 70° tilt.
#[test]
fn distant_eye_is_the_parallel_view() {
    for spin in [30.0, 60.0] {
        let s = phantom_scene(
            [40, 40, 36],
            tilt_then_spin(70.0, spin),
            Projection::Composite,
        );
        let vol = s.volume.load().unwrap();
        let mut far = phantom_scene(
            [40, 40, 36],
            tilt_then_spin(70.0, spin),
            Projection::Composite,
        );
        far.eye_distance = Some(1e7);
        for m in [Model::Rtl, Model::ShearedF64, Model::True3D, Model::VolRen] {
            let a = render_image(&far, &vol, m);
            let b = render_image(&s, &vol, m);
            let e = error_measure(&a, &b).unwrap();
            assert!(
                e.pct_of_max < 0.001,
                "spin {spin} {m:?}: {} % from parallel",
                e.pct_of_max
            );
        }
    }
}

fn scene_for(vol: &Volume, rotate: [f64; 3], l: f64, projection: Projection, size: usize) -> Scene {
    let mut s = phantom_scene(vol.dims, rotate, projection);
    s.eye_distance = Some(l);
    s.size = [size, size];
    s
}

/// Skipping on or off, the instruction-set level and one or two threads
/// give the same roots, for every projection and lit compositing, with
/// one, two and three regions.
#[test]
fn perspective_skipping_and_threads_change_nothing() {
    let dims = [34, 30, 28];
    for (rotate, l) in [
        (tilt_then_spin(70.0, 30.0), 60.0),
        (tilt_then_spin(70.0, 45.0), 60.0),
        (tilt_then_spin(CORNER, 45.0), 60.0),
    ] {
        let p = Perspective::new(rotate, dims, l).unwrap();
        for (k, projection) in EVERY_PROJECTION.iter().enumerate() {
            let mut s = phantom_scene(dims, rotate, *projection);
            s.eye_distance = Some(l);
            if k == 0 {
                s.lighting = Some(Default::default());
            }
            let vol = s.volume.load().unwrap();
            // `skip = false`: the reference (no skipping, plain-Rust
            // kernels); `true`: every shortcut at the machine's level.
            let raw = |skip: bool, threads: usize| {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                pool.install(|| {
                    let o = if skip {
                        RenderOptions::with_skip(true)
                    } else {
                        RenderOptions {
                            frame: FrameOptions::reference(),
                            ..Default::default()
                        }
                    };
                    render(&s, &vol, Model::Rtl, &o).unwrap().raw.unwrap()
                })
            };
            let want = raw(false, 1);
            // (MinIP of the phantom is 0: it has air inside the box.)
            let minip = matches!(projection, Projection::MinIp);
            assert!(
                minip || want.iter().any(|r| r[0] > 0),
                "{rotate:?} {projection:?}: empty"
            );
            assert!(raw(true, 2) == want, "{rotate:?} {projection:?}: skipping");
            assert!(raw(true, 1) == want, "{rotate:?} {projection:?}: threads");
            let _ = &p;
        }
    }
}

/// rtl against Sheared3D-f64 on the same discrete rays: MIP within the
/// per-sample bound (TRILIN's rounding plus the weights' difference from
/// the f64 twin times the largest voxel step), compositing below 0.05 %,
/// at several angles and eye distances.
#[test]
fn perspective_rtl_vs_sheared_f64_within_bounds() {
    let vol = builtin::sphere([26, 24, 22], 8).unwrap();
    let mut max_step: f64 = 0.0;
    for z in 0..22 {
        for y in 0..24 {
            for x in 0..26 {
                let c = vol.get(x, y, z) as f64;
                for (dx, dy, dz) in [(1, 0, 0), (0, 1, 0), (0, 0, 1)] {
                    max_step = max_step.max((c - vol.get(x + dx, y + dy, z + dz) as f64).abs());
                }
            }
        }
    }
    let mut any = false;
    for (spin, l) in [(30.0, 40.0), (45.0, 60.0), (10.0, 200.0), (80.0, 42.0)] {
        let rotate = tilt_then_spin(70.0, spin);
        let s = scene_for(&vol, rotate, l, Projection::Mip, 64);
        let p = Perspective::new(rotate, vol.dims, l).unwrap();
        let pl = pipeline(&s, &vol, FrameOptions::default()).unwrap();
        let g = pl.trilin.params().guard_bits as f64;
        let wscale = (pl.trilin.params().weight_bits as f64).exp2();
        let sh = cube3_golden::render::Shading {
            transfer: &s.transfer,
            projection: s.projection,
            max: 255.0,
            gradient: None,
        };
        for reg in &p.regions {
            let f = pl.render_region(&vol, reg);
            let pt = f.persp.as_ref().unwrap();
            let rays = cube3_sim::template_rays(&pl, reg);
            let (o, n) = (rays.o, reg.view.n[2]);
            let ax = |st: &[f64], sl: &[f64]| {
                cube3_golden::persp_template::axis_on(st, rays.step_o, sl, o, 0.0, n)
            };
            let (tx, ty) = (ax(&rays.step_su, &rays.su), ax(&rays.step_sv, &rays.sv));
            let mut w_err: f64 = 0.0;
            for s_ in 0..reg.view.n[2] {
                for (axis, twin) in [(&pt.x, &tx), (&pt.y, &ty)] {
                    for (r, &(xi, w)) in twin[s_].iter().enumerate().take(axis.rays() - 1) {
                        assert_eq!(axis.step(s_, r) as i64, xi, "steps differ");
                        w_err = w_err.max((axis.weight(s_, r) as f64 / wscale - w).abs());
                    }
                }
            }
            let o_err = (pt.offset as f64 / wscale - o).abs();
            let bound = pl.trilin.bound_lsb() / g.exp2() + (o_err + 2.0 * w_err) * max_step + 1e-9;
            let (base, _) = cube3_golden::render::discrete_persp(
                &vol,
                reg,
                &rays,
                &sh,
                cube3_golden::render::DiscreteModel::Sheared3D,
            );
            let mut worst: f64 = 0.0;
            for (r, gpx) in f.base.raw.iter().zip(&base) {
                worst = worst.max((r[0] as f64 / g.exp2() - gpx[0] * 255.0).abs());
            }
            assert!(worst <= bound, "spin {spin} L {l}: MIP {worst} > {bound}");
            any |= worst > 0.0;
        }
        let mut c = phantom_scene([40, 40, 36], rotate, Projection::Composite);
        c.eye_distance = Some(l + 20.0);
        let cv = c.volume.load().unwrap();
        let e = error_measure(
            &render_image(&c, &cv, Model::Rtl),
            &render_image(&c, &cv, Model::ShearedF64),
        )
        .unwrap();
        c.eye_distance = None;
        let e0 = error_measure(
            &render_image(&c, &cv, Model::Rtl),
            &render_image(&c, &cv, Model::ShearedF64),
        )
        .unwrap();
        eprintln!(
            "spin {spin} L {}: {} % (parallel {} %) {:?}",
            l + 20.0,
            e.pct_of_max,
            e0.pct_of_max,
            rotate
        );
        assert!(
            e.pct_of_max < 0.05,
            "spin {spin} L {l}: composite {} %",
            e.pct_of_max
        );
    }
    assert!(
        any,
        "no quantization error anywhere: the comparison is not looking"
    );
}

/// A small ball lands within half a pixel of its analytic perspective
/// image (intensity centroid of the MIP image against
/// `Perspective::project` of its centre), for rtl and VolRen.
#[test]
fn small_ball_lands_on_its_perspective_image() {
    let dims = [48, 48, 48];
    let c = DVec3::new(9.0, 38.0, 12.0);
    let vol = Volume::from_fn(dims, 8, |x, y, z| {
        let d = (DVec3::new(x, y, z) - c).length();
        (2.0 - d).clamp(0.0, 1.0)
    })
    .unwrap();
    for (rotate, l) in [
        ([20.0, 30.0, 0.0], 90.0),
        (tilt_then_spin(70.0, 45.0), 100.0),
    ] {
        let s = scene_for(&vol, rotate, l, Projection::Mip, 128);
        let p = Perspective::new(rotate, dims, l).unwrap();
        let want = p.project(c, s.size, s.zoom).unwrap();
        // The parallel projection would put it elsewhere: the test sees
        // perspective.
        let par = View::new(rotate, dims).unwrap().project(c, s.size, s.zoom);
        let shift = (par[0] - want[0]).hypot(par[1] - want[1]);
        assert!(
            shift > 1.5,
            "{rotate:?}: perspective moves the ball {shift} px"
        );
        for m in [Model::Rtl, Model::VolRen] {
            let img = render_image(&s, &vol, m);
            let (mut sx, mut sy, mut sw) = (0.0, 0.0, 0.0);
            for y in 0..img.height {
                for x in 0..img.width {
                    let v = img.get(x, y)[0];
                    sx += v * x as f64;
                    sy += v * y as f64;
                    sw += v;
                }
            }
            let got = [sx / sw, sy / sw];
            let e = (got[0] - want[0]).hypot(got[1] - want[1]);
            assert!(
                e < 0.5,
                "{rotate:?} {m:?}: ball at {got:?}, analytic {want:?} ({e} px)"
            );
        }
    }
}

/// A cube's front face looks `(D + n − 1)/D` times the size of its back
/// face: the widths of a front-slice-only and a back-slice-only volume's
/// silhouettes, on an axis view.
#[test]
fn cube_front_back_ratio() {
    let dims = [40, 40, 40];
    let l = 70.0;
    let p = Perspective::new([0.0, 0.0, 0.0], dims, l).unwrap();
    let r = &p.regions[0];
    let d = r.depth();
    let slab = |w: i64| {
        let mut v = Volume::zeros(dims, 8).unwrap();
        for y in 0..40 {
            for x in 0..40 {
                let q = r.view.voxel_of(x, y, w);
                v.data.set((q[0] + 40 * (q[1] + 40 * q[2])) as usize, 255);
            }
        }
        v
    };
    let width = |v: &Volume| {
        let s = scene_for(v, [0.0, 0.0, 0.0], l, Projection::Mip, 256);
        let img = render_image(&s, v, Model::VolRen);
        let mid = img.height / 2;
        let row: Vec<f64> = (0..img.width).map(|x| img.get(x, mid)[0]).collect();
        let top = row.iter().cloned().fold(0.0, f64::max);
        // Sub-pixel edges: linear interpolation across the half-maximum.
        let cross = |a: usize, b: usize| a as f64 + (top / 2.0 - row[a]) / (row[b] - row[a]);
        let first = row.iter().position(|&x| x >= top / 2.0).unwrap();
        let last = row.iter().rposition(|&x| x >= top / 2.0).unwrap();
        cross(last, last + 1) - cross(first - 1, first)
    };
    let (front, back) = (width(&slab(0)), width(&slab(39)));
    let want = (d + 39.0) / d;
    assert!(
        ((front / back) - want).abs() < 0.02 * want,
        "front {front} back {back}: ratio {} want {want}",
        front / back
    );
}

/// Every pixel whose ray crosses a constant volume well inside its
/// silhouette gets the constant (MIP): no holes and no seams where two or
/// three regions meet.
#[test]
fn regions_meet_without_holes() {
    let dims = [32, 32, 32];
    let vol = Volume::from_fn(dims, 8, |_, _, _| 200.0 / 255.0).unwrap();
    for (rotate, l, regions) in [
        (tilt_then_spin(70.0, 45.0), 120.0, 2),
        (tilt_then_spin(CORNER, 45.0), 150.0, 3),
    ] {
        let p = Perspective::new(rotate, dims, l).unwrap();
        assert_eq!(p.regions.len(), regions, "{rotate:?}");
        // The paper's regime: back rays at most about two voxels apart.
        assert!(p.spacing_ratio() < 2.5, "{}", p.spacing_ratio());
        let s = scene_for(&vol, rotate, l, Projection::Mip, 96);
        for m in [Model::Rtl, Model::ShearedF64, Model::True3D] {
            let img = render_image(&s, &vol, m);
            let mut checked = 0;
            for y in 0..96 {
                for x in 0..96 {
                    // Rays through this pixel and its 8 neighbours (±0.75 px)
                    // all cross at least 3 voxels of the box.
                    let deep = (-1..=1).all(|dy| {
                        (-1..=1).all(|dx| {
                            let d = p.pixel_ray(
                                x as f64 + 0.75 * dx as f64,
                                y as f64 + 0.75 * dy as f64,
                                s.size,
                                1.0,
                            );
                            let inv = d.recip();
                            let t0 = (DVec3::splat(1.0) - p.eye) * inv;
                            let t1 = (DVec3::splat(30.0) - p.eye) * inv;
                            let (a, b) = (t0.min(t1).max_element(), t0.max(t1).min_element());
                            (b - a) * d.length() > 3.0
                        })
                    });
                    if deep {
                        checked += 1;
                        let v = img.get(x, y)[0];
                        assert!(
                            (v - 200.0 / 255.0).abs() < 0.01,
                            "{rotate:?} {m:?}: pixel ({x}, {y}) = {v}"
                        );
                    }
                }
            }
            assert!(checked > 1000, "{checked}");
        }
    }
}

/// Sweeping the spin through 45° (where the two base planes trade places)
/// changes the image smoothly: no step between neighbouring angles is more
/// than twice the median step.
#[test]
fn spin_through_45_degrees_is_smooth() {
    let vol = builtin::phantom([40, 40, 36], 8).unwrap();
    let mut prev: Option<Rgb> = None;
    let mut steps = Vec::new();
    for k in 0..=10 {
        let spin = 40.0 + k as f64;
        let mut s = scene_for(
            &vol,
            tilt_then_spin(70.0, spin),
            80.0,
            Projection::Composite,
            64,
        );
        s.lighting = Some(Default::default());
        let img = render_image(&s, &vol, Model::Rtl);
        if let Some(p) = &prev {
            steps.push(error_measure(&img, p).unwrap().pct_of_max);
        }
        prev = Some(img);
    }
    let mut sorted = steps.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    assert!(
        steps.iter().all(|&x| x <= 2.0 * median),
        "steps {steps:?} (median {median})"
    );
}

/// A perspective region's whole-PRP set recomputes from its files alone
/// (de-fanned beams, per-ray weights), lit and unlit, and the captured
/// PERSP_TEMPLATE stimuli give the frame's own table entries.
#[test]
fn perspective_prp_set_and_template_capture() {
    use cube3_vectors::manifest::Manifest;
    let dims = [34, 30, 28];
    for lit in [false, true] {
        let mut s = phantom_scene(dims, tilt_then_spin(70.0, 45.0), Projection::Composite);
        s.eye_distance = Some(70.0);
        if lit {
            s.lighting = Some(Default::default());
        }
        let vol = s.volume.load().unwrap();
        let p = Perspective::new(s.rotate, dims, 70.0).unwrap();
        let pl = pipeline(&s, &vol, FrameOptions::default()).unwrap();
        assert!(p.regions.len() >= 2);
        for (k, reg) in p.regions.iter().enumerate() {
            let cast = pl.cast_region(reg, format!("region {k}"));
            let set = match cube3_vectors::prp::prp_set_cast(&pl, &vol, &cast, None) {
                Ok(set) => set,
                Err(e) => panic!("region {k}: {e}"),
            };
            let d = tempfile::tempdir().unwrap();
            let mpath = set.write(d.path()).unwrap();
            let m = Manifest::read(&mpath).unwrap();
            assert_eq!(m.params["perspective"], true);
            let got = cube3_vectors::prp::reference(d.path(), &m).unwrap();
            let want: Vec<[u32; 4]> = set
                .expect
                .iter()
                .map(|e| [e[0] as u32, e[1] as u32, e[2] as u32, e[3] as u32])
                .collect();
            assert_eq!(got, want, "lit {lit} region {k}");
        }
        let reg = &p.regions[0];
        let cast = pl.cast_region(reg, "r0".into());
        let set = cube3_vectors::capture::from_cast("persp_template", &pl, &vol, &cast, 200, 3, 8)
            .unwrap();
        let pt = cast.persp.as_ref().unwrap();
        let sb = pl.template.params().shear_bits + 2;
        let sext = |v: u64| ((v << (64 - sb)) as i64) >> (64 - sb);
        for (x, e) in set.stim.iter().zip(&set.expect) {
            let (a0, a1, s_) = (sext(x[0]), sext(x[1]), x[5] as usize);
            // The entry of the table whose rays have slopes a0, a1.
            let (axis, r) = [&pt.x, &pt.y]
                .into_iter()
                .find_map(|a| {
                    a.slopes
                        .windows(2)
                        .position(|w| w == [a0, a1])
                        .map(|r| (a, r))
                })
                .unwrap();
            assert_eq!(e[1] as u32, axis.weight(s_, r), "weight");
            assert_eq!(e[2] as u32, pt.offset, "offset");
        }
        // A parallel scene has no PERSP_TEMPLATE traffic, and a perspective
        // scene no parallel TEMPLATE's.
        let e =
            cube3_vectors::capture::from_cast("template", &pl, &vol, &cast, 10, 1, 8).unwrap_err();
        assert!(e.to_string().contains("persp_template"), "{e}");
    }
}

/// Sub-pixel passes: `k × k` passes interleave into a base image `k` times
/// finer, which brings an undersampled perspective view of a smooth volume
/// closer to VolRen (which samples every pixel); pass 0 of a multi-pass
/// frame is the one-pass frame, and the passes change nothing else.
#[test]
fn subpixel_passes_resolve_undersampling() {
    let dims = [40, 40, 40];
    let vol = builtin::sphere(dims, 8).unwrap();
    let rotate = tilt_then_spin(70.0, 30.0);
    let mut s = scene_for(&vol, rotate, 90.0, Projection::Mip, 96);
    s.zoom = 2.0;
    let volren = render_image(&s, &vol, Model::VolRen);
    let mut errs = Vec::new();
    let mut raws = Vec::new();
    for k in [1, 2] {
        s.passes = k;
        let r = render(&s, &vol, Model::Rtl, &RenderOptions::default()).unwrap();
        errs.push(error_measure(&r.image, &volren).unwrap().pct_of_max);
        raws.push(r.raw.unwrap());
        let f = render_image(&s, &vol, Model::ShearedF64);
        assert!(error_measure(&r.image, &f).unwrap().pct_of_max < 0.05);
    }
    assert!(errs[1] < 0.8 * errs[0], "{errs:?}");
    // The first pass (shift 0) of the 2x2 frame is the 1x1 frame.
    assert_eq!(&raws[1][..raws[0].len()], &raws[0][..]);
    assert_eq!(raws[1].len(), 4 * raws[0].len());
}
