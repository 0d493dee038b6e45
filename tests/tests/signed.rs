//! Signed, rescaled data (issue 18): int16 CT stored as words `stored +
//! 32768`, values `slope · stored + inter` (Hounsfield units), and a
//! transfer function written in those values renders exactly as the same
//! words with the transfer function moved to words by hand.

use cube3_core::scene::{Projection, Scene, Transfer, VolumeSource};
use cube3_core::volume::{builtin, ValueMap, Volume};
use cube3_sim::{render, Model, RenderOptions};

/// A CT-like sphere: air −1000 HU around a 0..1000 HU body, stored with
/// the scanner's intercept −1024.
fn ct() -> Volume {
    builtin::ct_sphere([40, 36, 32]).unwrap()
}

fn scene(transfer: Transfer) -> Scene {
    let mut s = Scene::builtin_default();
    s.volume = VolumeSource::Phantom {
        dims: [40, 36, 32],
        bits: 16,
    };
    s.rotate = [70.0, 30.0, 0.0];
    s.size = [48, 48];
    s.projection = Projection::Composite;
    s.transfer = transfer;
    s
}

#[test]
fn hounsfield_transfer_renders_as_the_same_words() {
    let v = ct();
    // Soft tissue and bone: 0 below 100 HU, 0.6 from 300 HU.
    let hu = Transfer {
        opacity: vec![[-1000.0, 0.0], [100.0, 0.0], [300.0, 0.6], [3000.0, 0.6]],
        color: vec![[-1000.0, 1.0, 0.9, 0.8], [3000.0, 1.0, 1.0, 1.0]],
    };
    let words = |x: f64| x + 1024.0 + 32768.0;
    let by_hand = Transfer {
        opacity: hu.opacity.iter().map(|p| [words(p[0]), p[1]]).collect(),
        color: hu
            .color
            .iter()
            .map(|p| [words(p[0]), p[1], p[2], p[3]])
            .collect(),
    };
    assert_eq!(v.map.transfer_to_words(&hu), by_hand);
    let mut plain = v.clone();
    plain.map = ValueMap::IDENTITY;
    for lit in [false, true] {
        for m in [Model::Rtl, Model::ShearedF64] {
            let mut a = scene(hu.clone());
            let mut b = scene(by_hand.clone());
            if !lit {
                a.lighting = None;
                b.lighting = None;
            }
            let ra = render(&a, &v, m, &RenderOptions::default()).unwrap();
            let rb = render(&b, &plain, m, &RenderOptions::default()).unwrap();
            assert_eq!(ra.image.data, rb.image.data, "{m:?} lit {lit}");
            assert_eq!(ra.raw, rb.raw);
            // Something is visible: the body, not the air.
            assert!(ra.image.data.iter().any(|p| p[0] > 0.2), "{m:?}");
        }
    }
    // A negative slope reverses the points into increasing words.
    let rev = ValueMap {
        offset: 0,
        slope: -2.0,
        inter: 100.0,
    }
    .transfer_to_words(&hu);
    assert!(rev.opacity.windows(2).all(|w| w[0][0] <= w[1][0]));
}
