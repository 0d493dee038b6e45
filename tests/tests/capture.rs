//! Vectors captured from a frame for every unit: deterministic, the frame's
//! own traffic (cross-checked between units and against the frame's
//! pixels), and clear errors when the scene's pipeline has no such unit.

use cube3_core::gradient::Method;
use cube3_core::scene::{Lighting, Projection, Scene, VolumeSource};
use cube3_core::view::View;
use cube3_sim::pipeline;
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
    let p = pipeline(&s, &vol, true).unwrap();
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
        let p = pipeline(&s, &vol, true).unwrap();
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
    let p = pipeline(&s, &vol, true).unwrap();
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
    let p = pipeline(&s, &vol, true).unwrap();
    let e = from_scene("abc6", &p, &vol, &view, 10, 1, 8)
        .unwrap_err()
        .to_string();
    assert!(e.contains("method is 10"), "{e}");
    let mut unlit = s.clone();
    unlit.lighting = None;
    let pu = pipeline(&unlit, &vol, true).unwrap();
    let e = from_scene("shade", &pu, &vol, &view, 10, 1, 8)
        .unwrap_err()
        .to_string();
    assert!(e.contains("no gradient"), "{e}");
    let mut mip = unlit.clone();
    mip.projection = Projection::Mip;
    let pm = pipeline(&mip, &vol, true).unwrap();
    for u in ["classify", "rpc_node", "abc10"] {
        assert!(
            from_scene(u, &pm, &vol, &view, 10, 1, 8).is_err(),
            "{u} on MIP"
        );
    }
    assert!(from_scene("nope", &p, &vol, &view, 10, 1, 8).is_err());
    assert!(from_scene("rpc_tree", &p, &vol, &view, 10, 1, 3).is_err());
}
