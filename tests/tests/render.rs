//! Frames: rtl against its f64 twin, geometry, hand-computed tiny volumes,
//! determinism across thread counts, exact skipping.

use cube3_core::scene::{Projection, Scene, Transfer, VolumeSource};
use cube3_core::view::View;
use cube3_core::volume::{builtin, Volume};
use cube3_golden::render::{discrete, DiscreteModel, GoldenOptions, Shading};
use cube3_rtl::isa::Isa;
use cube3_sim::FrameOptions;
use cube3_sim::RenderOptions;
use cube3_sim::{pipeline, render, Model};

fn scene(volume: VolumeSource, rotate: [f64; 3], projection: Projection) -> Scene {
    let mut s = Scene::builtin_default();
    s.volume = volume;
    s.rotate = rotate;
    s.projection = projection;
    s.size = [64, 64];
    // Unlit (emission–absorption); shaded frames: `shaded_frames.rs`.
    s.lighting = None;
    s
}

/// Every projection mode (first opaque at a mid-grey threshold).
const EVERY_PROJECTION: [Projection; 5] = [
    Projection::Composite,
    Projection::Mip,
    Projection::MinIp,
    Projection::Xray,
    Projection::FirstOpaque { threshold: 120.0 },
];

fn rtl_raw(s: &Scene, v: &Volume, skip: bool) -> Vec<[u64; 4]> {
    let view = View::new(s.rotate, v.dims).unwrap();
    pipeline(s, v, FrameOptions::with_skip(skip))
        .unwrap()
        .render(v, &view)
        .base
        .raw
}

/// MIP: |max(a) − max(b)| ≤ max|a − b|, so the per-pixel difference from
/// Sheared3D-f64 is bounded by the per-sample bound: TRILIN's rounding
/// (`bound_lsb · 2^-G`) plus the template's weight error times the largest
/// voxel step the weight multiplies.
#[test]
fn render_rtl_vs_sheared_f64_within_unit_bounds() {
    let vol = builtin::sphere([24, 22, 20], 8).unwrap();
    let max_step = (0..3)
        .flat_map(|a| {
            let vol = &vol;
            (0..vol.data.len()).map(move |i| {
                let [nx, ny, _] = vol.dims;
                let p = [
                    (i % nx) as i64,
                    ((i / nx) % ny) as i64,
                    (i / (nx * ny)) as i64,
                ];
                let mut q = p;
                q[a] += 1;
                (vol.get(p[0], p[1], p[2]) as f64 - vol.get(q[0], q[1], q[2]) as f64).abs()
            })
        })
        .fold(0.0, f64::max);
    let mut any_error = false;
    for angle in [0.0, 20.0, 45.0, 60.0, 90.0] {
        let s = scene(
            VolumeSource::Sphere {
                dims: vol.dims,
                bits: 8,
            },
            [70.0, angle, 0.0],
            Projection::Mip,
        );
        let view = View::new(s.rotate, vol.dims).unwrap();
        let p = pipeline(&s, &vol, FrameOptions::default()).unwrap();
        let f = p.render(&vol, &view);
        let g = p.trilin.params().guard_bits;
        // Template weight error against the f64 template, in weight units.
        let gt = cube3_golden::template::eval(view.dx, view.dy, view.offset, view.n[2]);
        let wscale = (p.trilin.params().weight_bits as f64).exp2();
        let o_err = (f.template.offset as f64 / wscale - view.offset).abs();
        let mut w_err: f64 = 0.0;
        for (a, b) in f.template.steps.iter().zip(&gt) {
            assert_eq!(
                (a.x as i64, a.y as i64),
                (b.x, b.y),
                "angle {angle}: template steps differ"
            );
            w_err = w_err
                .max((a.wx as f64 / wscale - b.wx).abs())
                .max((a.wy as f64 / wscale - b.wy).abs());
        }
        let bound =
            p.trilin.bound_lsb() / (g as f64).exp2() + (o_err + 2.0 * w_err) * max_step + 1e-9;
        let sh = Shading {
            transfer: &s.transfer,
            projection: s.projection,
            max: 255.0,
            gradient: None,
        };
        let (base, _) = discrete(
            &vol,
            &view,
            &sh,
            DiscreteModel::Sheared3D,
            GoldenOptions::default(),
        );
        let mut worst: f64 = 0.0;
        for (r, gpx) in f.base.raw.iter().zip(&base) {
            let rtl = r[0] as f64 / (g as f64).exp2();
            worst = worst.max((rtl - gpx[0] * 255.0).abs());
        }
        assert!(
            worst <= bound,
            "angle {angle}: worst MIP difference {worst} > bound {bound}"
        );
        any_error |= worst > 0.0;
    }
    assert!(
        any_error,
        "no quantization error at any angle: the comparison is not looking"
    );
}

#[test]
fn render_composite_rtl_close_to_sheared_f64() {
    let s = scene(
        VolumeSource::Phantom {
            dims: [40, 40, 36],
            bits: 8,
        },
        [70.0, 30.0, 0.0],
        Projection::Composite,
    );
    let vol = s.volume.load().unwrap();
    let a = render(&s, &vol, Model::Rtl, &RenderOptions::default()).unwrap();
    let b = render(&s, &vol, Model::ShearedF64, &RenderOptions::default()).unwrap();
    let m = cube3_core::image::error_measure(&a.image, &b.image).unwrap();
    // Quantization alone: the 12-bit opacity and tree rounding keep the mean
    // error far below one 8-bit grey level (0.23 % of the largest distance).
    assert!(
        m.pct_of_max < 0.05,
        "rtl vs sheared-f64: {} %",
        m.pct_of_max
    );
    assert!(m.pct_of_max > 0.0);
}

/// Rendering a volume at 90° about y equals rendering the volume rotated
/// by the same quarter turn in memory at 0°: the same base plane bit for bit.
#[test]
fn render_90_degrees_is_a_permutation() {
    let n = 12;
    let v = builtin::phantom([n, n, n], 8).unwrap();
    // V2(x, y, s) = V(n−1−s, x, y): at 0° its slices are V's x-slices from the back.
    let mut v2 = Volume::zeros([n, n, n], 8).unwrap();
    for s in 0..n {
        for y in 0..n {
            for x in 0..n {
                v2.data.set(
                    x + n * (y + n * s),
                    v.get((n - 1 - s) as i64, x as i64, y as i64),
                );
            }
        }
    }
    let mk = |rot| {
        scene(
            VolumeSource::Phantom {
                dims: [n, n, n],
                bits: 8,
            },
            rot,
            Projection::Mip,
        )
    };
    let a = rtl_raw(&mk([0.0, 90.0, 0.0]), &v, true);
    let b = rtl_raw(&mk([0.0, 0.0, 0.0]), &v2, true);
    assert_eq!(a, b);
}

/// A constant volume with constant opacity a: an axis-aligned ray through
/// n slices composites to α = 1 − (1 − a)^n, within the tree's rounding.
#[test]
fn render_constant_volume_known_opacity() {
    let n = 8;
    let mut v = Volume::zeros([n, n, n], 8).unwrap();
    v.data.fill(120);
    let mut s = scene(
        VolumeSource::Phantom {
            dims: [n, n, n],
            bits: 8,
        },
        [0.0; 3],
        Projection::Composite,
    );
    let a = 0.3;
    s.transfer = Transfer {
        opacity: vec![[0.0, a]],
        color: vec![[0.0, 1.0, 1.0, 1.0]],
    };
    let raw = rtl_raw(&s, &v, true);
    let one = 4096.0;
    let want = 1.0 - (1.0f64 - a).powi(n as i32);
    // (n − 1) nodes, half an LSB each, plus the leaf's own quantization.
    let tol = ((n - 1) as f64 * 0.5 + n as f64 * 0.5) / one;
    for r in &raw {
        let got = r[0] as f64 / one;
        assert!(
            (got - want).abs() <= tol,
            "alpha {got} vs {want} (tol {tol})"
        );
        assert_eq!(r[1], r[0], "white: colour equals alpha");
    }
}

/// One voxel of 200, axis view: one sample per ray, between slice 0 (200)
/// and the empty slice behind it, at the view's offset.
#[test]
fn render_one_voxel_every_projection_by_hand() {
    let mut v = Volume::zeros([1, 1, 1], 8).unwrap();
    v.data.set(0, 200);
    let view = View::new([0.0; 3], [1, 1, 1]).unwrap();
    // V = 8, W = 8, G = 4, half-up. o_q = floor(o·256); the Z-lerp is
    // 200·256 − o_q·200 with 8 − 4 = 4 bits dropped; X and Y weights are 0.
    let oq = (view.offset * 256.0).floor() as i64;
    let acc = 200 * 256 - oq * 200;
    let sample = ((acc + 8) >> 4) as u64;
    let density = sample as f64 / 16.0;
    let cases = [
        (Projection::Mip, sample),
        (Projection::Xray, sample),
        (Projection::FirstOpaque { threshold: 100.0 }, sample),
        (
            Projection::FirstOpaque { threshold: 190.0 },
            if density >= 190.0 { sample } else { 0 },
        ),
        (Projection::MinIp, 0), // no sample has its neighbourhood inside a 1-voxel volume
    ];
    for (p, want) in cases {
        let s = scene(
            VolumeSource::Phantom {
                dims: [1, 1, 1],
                bits: 8,
            },
            [0.0; 3],
            p,
        );
        assert_eq!(rtl_raw(&s, &v, true), vec![[want, 0, 0, 0]], "{p:?}");
    }
    // Composite with the paper's function: above 100, α = 0.75 = 3072/4096, white.
    let s = scene(
        VolumeSource::Phantom {
            dims: [1, 1, 1],
            bits: 8,
        },
        [0.0; 3],
        Projection::Composite,
    );
    assert!(density > 100.0);
    assert_eq!(rtl_raw(&s, &v, true), vec![[3072, 3072, 3072, 3072]]);
}

/// 2×2×2, axis view: ray (x, y) has samples s = 0, 1 with values
/// `V(x,y,s) + o·(V(x,y,s+1) − V(x,y,s))` (slice 2 empty).
#[test]
fn render_two_cubed_every_projection_by_hand() {
    let vals = [10u16, 200, 40, 90, 250, 0, 130, 60];
    let v = Volume {
        dims: [2, 2, 2],
        bits: 8,
        data: cube3_core::volume::Voxels::from_words(vals.to_vec(), 8),
        map: Default::default(),
        spacing: [1.0; 3],
    };
    let view = View::new([0.0; 3], [2, 2, 2]).unwrap();
    let oq = (view.offset * 256.0).floor() as i64;
    let lerp = |a: i64, b: i64| ((a * 256 + oq * (b - a)) + 8) >> 4;
    for (p, name) in [
        (Projection::Mip, "mip"),
        (Projection::Xray, "xray"),
        (Projection::MinIp, "minip"),
    ] {
        let s = scene(
            VolumeSource::Phantom {
                dims: [2, 2, 2],
                bits: 8,
            },
            [0.0; 3],
            p,
        );
        let raw = rtl_raw(&s, &v, true);
        for y in 0..2 {
            for x in 0..2 {
                let at = |z: usize| {
                    if z < 2 {
                        vals[x + 2 * y + 4 * z] as i64
                    } else {
                        0
                    }
                };
                let s0 = lerp(at(0), at(1)) as u64;
                let s1 = lerp(at(1), at(2)) as u64;
                let want = match name {
                    "mip" => s0.max(s1),
                    "xray" => s0 + s1,
                    // MinIP counts samples whose 8 voxels are all in the grid:
                    // only ray (0, 0), sample 0; the other rays have none (0).
                    _ if (x, y) == (0, 0) => s0,
                    _ => 0,
                };
                assert_eq!(raw[x + 2 * y][0], want, "{name} ray ({x},{y})");
            }
        }
    }
}

#[test]
fn render_same_result_with_one_and_two_threads() {
    let s = scene(
        VolumeSource::Phantom {
            dims: [30, 28, 26],
            bits: 8,
        },
        [70.0, 35.0, 0.0],
        Projection::Composite,
    );
    let vol = s.volume.load().unwrap();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    for m in Model::ALL {
        let a = one.install(|| render(&s, &vol, m, &RenderOptions::default()).unwrap());
        let b = two.install(|| render(&s, &vol, m, &RenderOptions::default()).unwrap());
        assert_eq!(a.image, b.image, "{}", m.name());
        assert_eq!(a.raw, b.raw);
    }
}

#[test]
fn render_skipping_changes_nothing() {
    for p in EVERY_PROJECTION {
        // The small volume has one block of rays; the larger one several
        // blocks, dead blocks inside the base plane and several row chunks
        // (the sparse sample planes and the visible-block selection).
        for (dims, size) in [([26, 24, 22], 64), ([72, 66, 60], 96)] {
            for angle in [0.0, 45.0, 80.0] {
                let mut s = scene(
                    VolumeSource::Phantom { dims, bits: 8 },
                    [70.0, angle, 0.0],
                    p,
                );
                s.size = [size, size];
                let vol = s.volume.load().unwrap();
                assert_eq!(
                    rtl_raw(&s, &vol, true),
                    rtl_raw(&s, &vol, false),
                    "{p:?} {dims:?} at {angle}"
                );
            }
        }
    }
    // First opaque at threshold 0: a 0 sample is opaque.
    let s = scene(
        VolumeSource::Phantom {
            dims: [72, 66, 60],
            bits: 8,
        },
        [70.0, 45.0, 0.0],
        Projection::FirstOpaque { threshold: 0.0 },
    );
    let vol = s.volume.load().unwrap();
    assert_eq!(rtl_raw(&s, &vol, true), rtl_raw(&s, &vol, false));
}

/// The frame loops and kernels give the same bits at every instruction-set
/// level this CPU runs (`cube3_rtl::isa`: the AVX2 build and the plain-Rust
/// reference, TRILIN's row kernel included), for every projection, unlit
/// and lit, with and without skipping.
#[test]
fn frames_are_the_same_at_every_isa() {
    for p in EVERY_PROJECTION {
        let mut s = scene(
            VolumeSource::Phantom {
                dims: [72, 66, 60],
                bits: 8,
            },
            [70.0, 45.0, 0.0],
            p,
        );
        s.size = [96, 96];
        let vol = s.volume.load().unwrap();
        let mut lit = vec![false];
        if p == Projection::Composite {
            lit.push(true);
        }
        for l in lit {
            s.lighting = l.then(cube3_core::scene::Lighting::default);
            for skip in [true, false] {
                let at = |isa| {
                    let view = View::new(s.rotate, vol.dims).unwrap();
                    let opts = FrameOptions {
                        isa,
                        ..FrameOptions::with_skip(skip)
                    };
                    pipeline(&s, &vol, opts)
                        .unwrap()
                        .render(&vol, &view)
                        .base
                        .raw
                };
                let reference = at(Isa::Scalar);
                for isa in Isa::available() {
                    assert_eq!(at(isa), reference, "{p:?} lit {l} skip {skip} at {isa}");
                }
            }
        }
    }
}

#[test]
fn render_report_lists_only_units_that_ran() {
    let mut s = scene(
        VolumeSource::Phantom {
            dims: [16, 16, 16],
            bits: 8,
        },
        [70.0, 45.0, 0.0],
        Projection::Mip,
    );
    let vol = s.volume.load().unwrap();
    let r = render(&s, &vol, Model::Rtl, &RenderOptions::default()).unwrap();
    assert!(
        !r.report.units.contains_key("classify"),
        "MIP has no classification"
    );
    assert!(r.report.units.contains_key("trilin") && r.report.units.contains_key("rpc"));
    s.projection = Projection::Composite;
    let r = render(&s, &vol, Model::Rtl, &RenderOptions::default()).unwrap();
    assert!(r.report.units.contains_key("classify"));
    assert!(r.report.samples > 0);
}

/// Vectors captured from a frame are the frame's own TRILIN traffic: each
/// stimulus reproduces the sample the frame computed, and the picks are the
/// same for the same seed.
#[test]
fn render_captured_vectors_reproduce_frame_samples() {
    for angle in [0.0, 30.0, 45.0, 80.0] {
        let s = scene(
            VolumeSource::Phantom {
                dims: [24, 22, 20],
                bits: 8,
            },
            [70.0, angle, 0.0],
            Projection::Composite,
        );
        let vol = s.volume.load().unwrap();
        let view = View::new(s.rotate, vol.dims).unwrap();
        let p = pipeline(&s, &vol, FrameOptions::default()).unwrap();
        let tp = p.template_for(&view);
        let [wb, hb] = view.base_size();
        let picks: Vec<(usize, usize, usize)> = (0..hb)
            .step_by(3)
            .flat_map(|j| {
                (0..view.n[2])
                    .step_by(2)
                    .flat_map(move |s| (0..wb).step_by(5).map(move |r| (j, s, r)))
            })
            .filter(|&(j, s, r)| p.trilin_live(&view, &tp, j, s, r))
            .collect();
        assert!(picks.len() > 100);
        let cap = p.capture_trilin(&vol, &view, &picks);
        let mut nonzero = 0;
        for (i, smp) in &cap {
            assert_eq!(p.trilin.eval(i).sample, *smp, "angle {angle}: {i:?}");
            nonzero += (*smp > 0) as usize;
        }
        assert!(nonzero > 10, "angle {angle}: captured only empty samples");
        let a = cube3_vectors::capture::trilin_from_scene(&p, &vol, &view, 300, 8).unwrap();
        let b = cube3_vectors::capture::trilin_from_scene(&p, &vol, &view, 300, 8).unwrap();
        assert_eq!(a.stim, b.stim);
        assert_eq!(a.manifest.classes[0].name, "scene");
    }
}

/// The golden models' exact shortcuts — skipping samples whose
/// neighbourhood is below the first non-transparent density (or wholly
/// outside the volume) without interpolating them, one by one or in runs
/// by the clear cells' levels, and interpolating a value shared by a sample
/// and its neighbours' gradients once — leave the images the same to the
/// last bit and the sample counts the same, lit (every gradient method) and
/// unlit, every model; odd extents, so cells at the far faces are partial.
#[test]
fn golden_shortcuts_change_nothing() {
    use cube3_core::gradient::Method;
    let lightings = [None, Some(Method::N6), Some(Method::N26), Some(Method::N10)];
    for lit in lightings {
        for rotate in [[70.0, 45.0, 0.0], [0.0, 0.0, 0.0], [-30.0, 120.0, 10.0]] {
            let mut s = scene(
                VolumeSource::Phantom {
                    dims: [47, 44, 39],
                    bits: 8,
                },
                rotate,
                Projection::Composite,
            );
            s.lighting = lit.map(|_| cube3_core::scene::Lighting::default());
            if let Some(m) = lit {
                s.gradient_method = m;
            }
            let vol = s.volume.load().unwrap();
            // Also the phantom inverted: dense at the volume's faces, where
            // the slices a ray walks begin and end.
            let mut inv = vol.clone();
            inv.data.update(|_, v| 255 - v);
            for (vol, name) in [(&vol, "phantom"), (&inv, "inverted")] {
                for m in [Model::VolRen, Model::True3D, Model::ShearedF64] {
                    let a = render(&s, vol, m, &RenderOptions::default()).unwrap();
                    let plain = RenderOptions {
                        golden: GoldenOptions::reference(),
                        ..RenderOptions::default()
                    };
                    let b = render(&s, vol, m, &plain).unwrap();
                    let first = a
                        .image
                        .data
                        .iter()
                        .zip(&b.image.data)
                        .position(|(x, y)| x != y);
                    assert!(
                        first.is_none() && a.image.data.len() == b.image.data.len(),
                        "{name} {m:?} lit {lit:?} {rotate:?}: first differing pixel {first:?}"
                    );
                    // Skipped samples are counted as the samples they are.
                    assert_eq!(
                        a.report.samples, b.report.samples,
                        "{name} {m:?} lit {lit:?} {rotate:?}"
                    );
                }
            }
        }
    }
}

/// An 8-bit volume's transposed copy is made in 8 bits; a voxel that does
/// not fit (an "8-bit" volume holding 300) sends the frame back to the
/// 16-bit copy, so the image is that of the same voxels read as they are.
#[test]
fn eight_bit_copy_falls_back_when_a_voxel_does_not_fit() {
    let s = scene(
        VolumeSource::Phantom {
            dims: [40, 36, 30],
            bits: 8,
        },
        [70.0, 45.0, 0.0],
        Projection::Mip,
    );
    let vol = s.volume.load().unwrap();
    let view = View::new(s.rotate, vol.dims).unwrap();
    assert_eq!(view.axes[2], 0, "major axis x: the frame transposes");
    let mut wide = vol.clone();
    wide.bits = 16;
    let mut odd = vol.clone();
    odd.data.set(5 + 40 * (7 + 36 * 11), 300);
    let mut odd_wide = odd.clone();
    odd_wide.bits = 16;
    let p8 = pipeline(&s, &vol, FrameOptions::default()).unwrap();
    // The same pipeline (its widths come from the scene's 8 bits) on the
    // voxels labelled 16-bit: the 16-bit copy, the same voxels.
    assert_eq!(
        p8.render(&vol, &view).base.raw,
        p8.render(&wide, &view).base.raw
    );
    assert_eq!(
        p8.render(&odd, &view).base.raw,
        p8.render(&odd_wide, &view).base.raw
    );
}
