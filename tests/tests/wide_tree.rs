//! A compositing tree wider than its leaves (`widths.tree_bits`): CLASSIFY's
//! and SHADE's words enter shifted up exactly, every node rounds at
//! `2^-tree_bits`. The default width is the plain tree; a wider one is
//! closer to f64 Eq. 1 on long translucent rays; captured vectors carry the
//! two widths; a width out of range is an error naming it.

use cube3_core::scene::{Lighting, Projection, Scene, Transfer, VolumeSource};
use cube3_core::view::View;
use cube3_core::volume::Volume;
use cube3_sim::{pipeline, render, FrameOptions, Model, RenderOptions};
use cube3_vectors::capture::from_scene;

fn phantom() -> Scene {
    let mut s = Scene::builtin_default();
    s.volume = VolumeSource::Phantom {
        dims: [30, 28, 26],
        bits: 8,
    };
    s.rotate = [70.0, 30.0, 0.0];
    s.size = [48, 48];
    s
}

/// `tree_bits = alpha_bits` is the default frame bit for bit; wider trees
/// give roots of the wider width whose pixels stay within the per-ray
/// bound's reach of the default (a few grey levels on these short rays).
#[test]
fn wide_tree_default_is_the_plain_tree_and_wider_roots_scale() {
    for lit in [false, true] {
        let mut s = phantom();
        s.lighting = lit.then(Lighting::default);
        let vol = s.volume.load().unwrap();
        let base = render(&s, &vol, Model::Rtl, &RenderOptions::default()).unwrap();
        s.widths.tree_bits = Some(12);
        let same = render(&s, &vol, Model::Rtl, &RenderOptions::default()).unwrap();
        assert_eq!(base.raw, same.raw, "lit {lit}: tree_bits 12 is the default");
        for t in [13u32, 16, 24] {
            s.widths.tree_bits = Some(t);
            let w = render(&s, &vol, Model::Rtl, &RenderOptions::default()).unwrap();
            let (rb, rw) = (base.raw.as_ref().unwrap(), w.raw.as_ref().unwrap());
            assert!(rw
                .iter()
                .all(|p| p[0] <= 1 << t && p[1..].iter().all(|&c| c <= p[0])));
            // A root is the same composite at a finer LSB: within a few
            // 12-bit LSBs of the default's.
            let worst = rb
                .iter()
                .zip(rw)
                .flat_map(|(a, b)| {
                    (0..4)
                        .map(move |k| (a[k] as f64 * ((t - 12) as f64).exp2() - b[k] as f64).abs())
                })
                .fold(0.0, f64::max)
                / ((t - 12) as f64).exp2();
            assert!(
                worst <= 8.0,
                "lit {lit} tree_bits {t}: {worst} LSB from the default"
            );
            assert!(
                rb.iter().zip(rw).any(|(a, b)| a[1] << (t - 12) != b[1]),
                "lit {lit} tree_bits {t}: a wider tree rounds differently somewhere"
            );
        }
    }
}

/// A long translucent ray: the wider tree is within its bound at its width
/// and closer to f64 Eq. 1 on the same 12-bit leaves than the plain tree.
#[test]
fn wide_tree_is_closer_to_exact_on_a_translucent_slab() {
    let n = 512;
    let vol = Volume {
        dims: [32, 32, n],
        bits: 8,
        data: cube3_core::volume::Voxels::U8(vec![100; 32 * 32 * n]),
        map: Default::default(),
        spacing: [1.0; 3],
    };
    let mut s = phantom();
    s.volume = VolumeSource::Phantom {
        dims: vol.dims,
        bits: 8,
    };
    s.rotate = [0.0, 0.0, 0.0];
    s.size = [32, 32];
    s.zoom = 4.0;
    s.lighting = None;
    s.transfer = Transfer {
        opacity: vec![[0.0, 0.002], [255.0, 0.002]],
        color: vec![[0.0, 1.0, 1.0, 1.0]],
    };
    let q = (0.002f64 * 4096.0).round();
    let exact = 1.0 - (1.0 - q / 4096.0).powi(n as i32);
    let err = |t: u32| {
        let mut s = s.clone();
        s.widths.tree_bits = Some(t);
        let r = render(&s, &vol, Model::Rtl, &RenderOptions::default()).unwrap();
        (r.image.data[16 + 32 * 16][0] - exact).abs() * 4096.0
    };
    let (e12, e16) = (err(12), err(16));
    let b = |t: u32| {
        cube3_rtl::rpc::bound::tree_bound(
            &vec![[(q as u32) << (t - 12); 4]; n],
            t,
            cube3_rtl::fx::Quant::HalfUp,
        )[1] / ((t - 12) as f64).exp2()
    };
    assert!(
        e12 <= b(12) && e16 <= b(16),
        "{e12} {e16} vs {} {}",
        b(12),
        b(16)
    );
    assert!(e16 < e12 / 2.0, "16-bit nodes {e16} LSB, 12-bit {e12} LSB");
}

/// Captured RPC vectors of a wide-tree scene: `rpc_tree` takes the 12-bit
/// leaves and its nodes are 16 bits; `rpc_node`'s inputs are tree words.
#[test]
fn wide_tree_capture_carries_both_widths() {
    let mut s = phantom();
    s.widths.tree_bits = Some(16);
    let vol = s.volume.load().unwrap();
    let view = View::new(s.rotate, vol.dims).unwrap();
    let p = pipeline(&s, &vol, FrameOptions::default()).unwrap();
    let t = from_scene("rpc_tree", &p, &vol, &view, 60, 3, 8).unwrap();
    assert_eq!(t.manifest.params["alpha_bits"], 16);
    assert_eq!(t.manifest.params["leaf_bits"], 12);
    assert!(t.stim.iter().flatten().all(|&x| x <= 4096));
    assert!(t.stim.iter().flatten().any(|&x| x > 0));
    let unit = cube3_vectors::registry::from_manifest("rpc_tree", &t.manifest.params).unwrap();
    for (x, e) in t.stim.iter().zip(&t.expect) {
        assert_eq!(&unit.eval(x), e);
    }
    let n = from_scene("rpc_node", &p, &vol, &view, 60, 3, 8).unwrap();
    assert_eq!(n.manifest.params["alpha_bits"], 16);
    // Leaves shifted up by 4: a node of two leaves has inputs ≡ 0 mod 16.
    assert!(n.stim.iter().flatten().all(|&x| x <= 1 << 16));
    // The default width keeps the manifests as they were.
    s.widths.tree_bits = None;
    let p = pipeline(&s, &vol, FrameOptions::default()).unwrap();
    let t = from_scene("rpc_tree", &p, &vol, &view, 10, 3, 8).unwrap();
    assert!(t.manifest.params.get("leaf_bits").is_none());
}

#[test]
fn wide_tree_out_of_range_is_an_error_naming_the_width() {
    let mut s = phantom();
    let vol = s.volume.load().unwrap();
    for t in [11u32, 25, 0] {
        s.widths.tree_bits = Some(t);
        let e = pipeline(&s, &vol, FrameOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("widths.tree_bits"), "{e}");
    }
    // Other projections ignore it (no compositing tree).
    s.widths.tree_bits = Some(16);
    s.projection = Projection::Mip;
    assert!(pipeline(&s, &vol, FrameOptions::default()).is_ok());
}
