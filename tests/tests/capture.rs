//! Vectors captured from a frame for every unit: deterministic, the frame's
//! own traffic (cross-checked between units and against the frame's
//! pixels), and clear errors when the scene's pipeline has no such unit.

use cube3_core::gradient::Method;
use cube3_core::scene::{Lighting, Projection, Scene, VolumeSource};
use cube3_core::view::View;
use cube3_sim::pipeline;
use cube3_sim::FrameOptions;
use cube3_vectors::capture::from_scene;
use std::collections::HashSet;

fn lit(method: Method) -> Scene {
    let mut s = Scene::builtin_default();
    s.volume = VolumeSource::Phantom {
        dims: [28, 26, 24],
        bits: 8,
    };
    s.rotate = [70.0, 30.0, 0.0];
    s.size = [48, 48];
    s.lighting = Some(Lighting::default());
    s.gradient_method = method;
    s
}

#[test]
fn capture_every_unit_deterministic_and_in_the_scene_class() {
    let s = lit(Method::N10);
    let vol = s.volume.load().unwrap();
    let view = View::new(s.rotate, vol.dims).unwrap();
    let p = pipeline(&s, &vol, FrameOptions::default()).unwrap();
    for u in [
        "trilin", "classify", "abc10", "shade", "rpc_node", "rpc_tree", "template", "cfb_addr",
    ] {
        let a = from_scene(u, &p, &vol, &view, 120, 5, 8).unwrap();
        let b = from_scene(u, &p, &vol, &view, 120, 5, 8).unwrap();
        assert_eq!(a.stim, b.stim, "{u}");
        assert_eq!(a.expect, b.expect, "{u}");
        assert_eq!(a.manifest.classes.len(), 1, "{u}");
        assert_eq!(a.manifest.classes[0].name, "scene", "{u}");
        let want = if u == "template" { view.n[2] + 1 } else { 120 };
        assert_eq!(a.stim.len(), want, "{u}");
        let c = from_scene(u, &p, &vol, &view, 120, 6, 8).unwrap();
        if u != "template" {
            assert_ne!(a.stim, c.stim, "{u}: the seed changes the picks");
        }
        assert!(
            a.stim.iter().any(|v| v.iter().any(|&x| x != 0)),
            "{u}: only empty stimuli"
        );
    }
}

/// The same seed picks the same samples for ABC and SHADE: the differences
/// SHADE is fed are exactly what the ABC unit computes from its captured
/// neighbours (two capture paths, one frame).
#[test]
fn capture_shade_inputs_are_the_abc_outputs() {
    for m in Method::ALL {
        let s = lit(m);
        let vol = s.volume.load().unwrap();
        let view = View::new(s.rotate, vol.dims).unwrap();
        let p = pipeline(&s, &vol, FrameOptions::default()).unwrap();
        let abc = from_scene(&format!("abc{}", m.name()), &p, &vol, &view, 200, 9, 8).unwrap();
        let sh = from_scene("shade", &p, &vol, &view, 200, 9, 8).unwrap();
        let w = sh.manifest.stim.fields[0].width;
        let mask = (1u64 << w) - 1;
        let mut nonzero = 0;
        for (a, b) in abc.expect.iter().zip(&sh.stim) {
            // ABC outputs are two's complement in their width; SHADE's ports the same width.
            assert_eq!(
                [a[0] & mask, a[1] & mask, a[2] & mask],
                [b[0], b[1], b[2]],
                "{m:?}"
            );
            nonzero += (b[0] | b[1] | b[2] != 0) as usize;
        }
        assert!(nonzero > 20, "{m:?}: gradients all zero");
    }
}

/// Whole-ray trees: the root of every captured tree of `npad` leaves (the
/// frame's classified and shaded samples of one ray) is one of the frame's
/// own pixels.
#[test]
fn capture_rpc_tree_roots_are_frame_pixels() {
    let mut s = lit(Method::N10);
    s.volume = VolumeSource::Phantom {
        dims: [24, 24, 20],
        bits: 8,
    };
    let vol = s.volume.load().unwrap();
    let view = View::new(s.rotate, vol.dims).unwrap();
    let p = pipeline(&s, &vol, FrameOptions::default()).unwrap();
    let npad = view.n[2].next_power_of_two() as u32;
    assert!(npad <= 32);
    let frame = p.render(&vol, &view);
    let pixels: HashSet<Vec<u64>> = frame.base.raw.iter().map(|r| r.to_vec()).collect();
    let set = from_scene("rpc_tree", &p, &vol, &view, 150, 2, npad).unwrap();
    let mut visible = 0;
    for e in &set.expect {
        assert!(pixels.contains(e), "root {e:?} is not a pixel of the frame");
        visible += (e[0] > 0) as usize;
    }
    assert!(visible > 20, "only transparent rays");
}

#[test]
fn capture_errors_name_the_missing_unit() {
    let s = lit(Method::N10);
    let vol = s.volume.load().unwrap();
    let view = View::new(s.rotate, vol.dims).unwrap();
    let p = pipeline(&s, &vol, FrameOptions::default()).unwrap();
    let e = from_scene("abc6", &p, &vol, &view, 10, 1, 8)
        .unwrap_err()
        .to_string();
    assert!(e.contains("method is 10"), "{e}");
    let mut unlit = s.clone();
    unlit.lighting = None;
    let pu = pipeline(&unlit, &vol, FrameOptions::default()).unwrap();
    let e = from_scene("shade", &pu, &vol, &view, 10, 1, 8)
        .unwrap_err()
        .to_string();
    assert!(e.contains("no gradient"), "{e}");
    let mut mip = unlit.clone();
    mip.projection = Projection::Mip;
    let pm = pipeline(&mip, &vol, FrameOptions::default()).unwrap();
    for u in ["classify", "rpc_node", "abc10"] {
        assert!(
            from_scene(u, &pm, &vol, &view, 10, 1, 8).is_err(),
            "{u} on MIP"
        );
    }
    assert!(from_scene("nope", &p, &vol, &view, 10, 1, 8).is_err());
    assert!(from_scene("rpc_tree", &p, &vol, &view, 10, 1, 3).is_err());
}

/// The whole-pipeline set of one PRP is self-contained: the scalar unit
/// models, fed only its files, recompute every expected pixel — unlit, lit
/// with each neighbourhood, and with gradient-modulated opacity; and the
/// checker accepts the expected file as a response and rejects a changed
/// pixel.
#[test]
fn prp_set_reference_from_files_reproduces_the_frame() {
    use cube3_vectors::manifest::Manifest;
    let mut cases = Vec::new();
    let mut unlit = lit(Method::N10);
    unlit.lighting = None;
    cases.push(unlit);
    for m in Method::ALL {
        cases.push(lit(m));
    }
    let mut modulated = lit(Method::N6);
    modulated.gradient_opacity = Some([2.0, 30.0]);
    cases.push(modulated);
    // A tree wider than its leaves (widths.tree_bits), unlit and lit.
    for (t, lighting) in [(16, false), (20, true)] {
        let mut w = lit(Method::N10);
        w.widths.tree_bits = Some(t);
        if !lighting {
            w.lighting = None;
        }
        cases.push(w);
    }
    for (k, s) in cases.iter().enumerate() {
        let vol = s.volume.load().unwrap();
        let view = View::new(s.rotate, vol.dims).unwrap();
        let p = pipeline(s, &vol, FrameOptions::default()).unwrap();
        for row in [None, Some(0)] {
            let set = cube3_vectors::prp::prp_set(&p, &vol, &view, row).unwrap();
            let d = tempfile::tempdir().unwrap();
            let mpath = set.write(d.path()).unwrap();
            let m = Manifest::read(&mpath).unwrap();
            let got = cube3_vectors::prp::reference(d.path(), &m).unwrap();
            let want: Vec<[u32; 4]> = set
                .expect
                .iter()
                .map(|e| [e[0] as u32, e[1] as u32, e[2] as u32, e[3] as u32])
                .collect();
            assert_eq!(got, want, "case {k} row {row:?}");
            if k == 1 && row.is_none() {
                // The expected file as a response passes; one changed pixel fails.
                let exp = d.path().join("prp.expect.hex");
                let ok = cube3_vectors::check::check(&mpath, &exp, 10).unwrap();
                assert_eq!(ok.failed, 0);
                let text = std::fs::read_to_string(&exp).unwrap();
                let mut lines: Vec<String> = text.lines().map(String::from).collect();
                let i = lines.iter().position(|l| !l.starts_with("//")).unwrap() + 3;
                let c = lines[i].pop().unwrap();
                lines[i].push(if c == '0' { '1' } else { '0' });
                let bad = d.path().join("resp.hex");
                std::fs::write(&bad, lines.join("\n") + "\n").unwrap();
                let r = cube3_vectors::check::check(&mpath, &bad, 10).unwrap();
                assert_eq!(r.failed, 1);
            }
            if row.is_none() {
                assert!(
                    want.iter().filter(|p| p[0] > 0).count() > 5,
                    "case {k}: empty row"
                );
            }
        }
    }
    assert!(cube3_vectors::prp::prp_set(
        &pipeline(
            &{
                let mut m = lit(Method::N10);
                m.lighting = None;
                m.projection = Projection::Mip;
                m
            },
            &lit(Method::N10).volume.load().unwrap(),
            FrameOptions::default()
        )
        .unwrap(),
        &lit(Method::N10).volume.load().unwrap(),
        &View::new([70.0, 30.0, 0.0], [28, 26, 24]).unwrap(),
        None
    )
    .is_err());
}

/// The MIP, MinIP, x-ray and first-opaque roots of the frame are trees of
/// `NodeOp` nodes over each ray's samples (the RPC's association, with the
/// leaf flags the captured `rpc_op` vectors use), and those captures run.
#[test]
fn rpc_op_trees_over_the_frame_samples_are_the_frame_pixels() {
    use cube3_rtl::rpc::NodeOp;
    for (proj, op) in [
        (Projection::Mip, NodeOp::Max),
        (Projection::MinIp, NodeOp::Min),
        (Projection::Xray, NodeOp::Sum),
        (Projection::FirstOpaque { threshold: 120.0 }, NodeOp::First),
    ] {
        let mut s = lit(Method::N10);
        s.lighting = None;
        s.projection = proj;
        let vol = s.volume.load().unwrap();
        let view = View::new(s.rotate, vol.dims).unwrap();
        let p = pipeline(&s, &vol, FrameOptions::default()).unwrap();
        let frame = p.render(&vol, &view);
        let tp = p.template_for(&view);
        let [wb, hb] = frame.base.size;
        let nw = view.n[2];
        let npad = nw.next_power_of_two();
        let thr = match p.projection {
            cube3_rtl::frame::RtlProjection::FirstOpaque { threshold } => threshold as u64,
            _ => 0,
        };
        let mut nonzero = 0;
        for j in (0..hb).step_by(5) {
            let picks: Vec<(usize, usize, usize)> = (0..nw)
                .flat_map(|s| (0..wb).map(move |r| (j, s, r)))
                .collect();
            let smp: Vec<u32> = p
                .capture_trilin(&vol, &view, &picks)
                .into_iter()
                .map(|x| x.1)
                .collect();
            for r in 0..wb {
                let leaves: Vec<(u64, bool)> = (0..npad)
                    .map(|s| {
                        if s >= nw {
                            return (0, false);
                        }
                        let x = smp[s * wb + r] as u64;
                        let f = match op {
                            NodeOp::Min => p.sample_inside(&view, &tp, j, s, r),
                            NodeOp::First => x >= thr,
                            _ => true,
                        };
                        (x, f)
                    })
                    .collect();
                let (v, f) = op.tree(&leaves);
                let v = if !f && matches!(op, NodeOp::Min | NodeOp::First) {
                    0
                } else {
                    v
                };
                assert_eq!(frame.base.raw[j * wb + r][0], v, "{op:?} ray ({j}, {r})");
                // MinIP of a volume with air inside is mostly 0: count rays
                // that have inside samples instead.
                nonzero += if op == NodeOp::Min {
                    f as usize
                } else {
                    (v > 0) as usize
                };
            }
        }
        assert!(nonzero > 10, "{op:?}: empty rays");
        let set = from_scene("rpc_op", &p, &vol, &view, 100, 3, 8).unwrap();
        assert_eq!(set.stim.len(), 100);
        assert!(from_scene("rpc_node", &p, &vol, &view, 10, 3, 8).is_err());
    }
}
