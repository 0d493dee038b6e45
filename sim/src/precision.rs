//! Warnings, not silent loss: transfer-function values that the chosen
//! CLASSIFY widths cannot hold. An opacity of 0.0001 is 0.41 LSB at the
//! default `alpha_bits = 12` and rounds to 0, so a long translucent ray
//! composites to nothing where the exact result is visible (issue 17's
//! slab). `render`, `bench`, `sweep` and `vectors --from-scene` print these;
//! the render report lists them.
//!
//! Checked, for compositing scenes, at the table's opacity/colour width
//! `A = widths.alpha_bits` (values `round(x · 2^A) / 2^A`, 1.0 = `2^A`):
//! - every opacity point `α > 0` of `transfer.opacity`, and every
//!   premultiplied colour `α(d) · c > 0` at the points of `transfer.color`:
//!   lost when it rounds to 0, or losing more than [`MAX_RELATIVE_LOSS`] of
//!   its value;
//! - the table's entries (the densities CLASSIFY's `2^L` bins start at):
//!   those whose opacity is above 0 but rounds to 0, as one range.
//!
//! Each warning names the entry and the smallest `alpha_bits` (at most 15,
//! CLASSIFY's widest) that holds it within [`MAX_RELATIVE_LOSS`], or says
//! that none does.

use cube3_core::scene::{Projection, Scene};
use cube3_rtl::frame::{Pipeline, RtlProjection};
use serde::Serialize;

/// Relative loss of a transfer-function value that is warned about.
pub const MAX_RELATIVE_LOSS: f64 = 0.10;

/// CLASSIFY's widest opacity/colour fraction.
const MAX_ALPHA_BITS: u32 = 15;

/// One value the widths lose.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PrecisionWarning {
    /// What it is, as the scene names it (`transfer.opacity[1]`, …).
    pub entry: String,
    /// The exact value.
    pub value: f64,
    /// What the table holds.
    pub quantized: f64,
    /// The width that loses it and its value (`widths.alpha_bits`).
    pub width: String,
    /// The bits it has.
    pub bits: u32,
    /// The smallest `alpha_bits` that holds it within [`MAX_RELATIVE_LOSS`].
    pub suggest: Option<u32>,
    /// The sentence printed.
    pub message: String,
}

/// `x` at `a` fraction bits, as CLASSIFY rounds it.
fn quantize(x: f64, a: u32) -> f64 {
    let one = (a as f64).exp2();
    (x.clamp(0.0, 1.0) * one).round() / one
}

/// Whether `x` at `a` bits is lost: 0, or off by more than the allowed loss.
fn lost(x: f64, a: u32) -> bool {
    let q = quantize(x, a);
    q == 0.0 || (q - x).abs() > MAX_RELATIVE_LOSS * x
}

/// The smallest width above `a` that holds `x`.
fn suggest(x: f64, a: u32) -> Option<u32> {
    (a + 1..=MAX_ALPHA_BITS).find(|&b| !lost(x, b))
}

fn warning(entry: String, x: f64, a: u32) -> PrecisionWarning {
    let q = quantize(x, a);
    let s = suggest(x, a);
    let how = if q == 0.0 {
        "rounds to 0".to_string()
    } else {
        format!(
            "is held as {q:.3e} ({:.0} % off)",
            100.0 * (q - x).abs() / x
        )
    };
    let fix = match s {
        Some(b) => format!("widths.alpha_bits = {b} holds it"),
        None => format!("no alpha_bits up to {MAX_ALPHA_BITS} holds it"),
    };
    PrecisionWarning {
        message: format!("{entry} = {x:.3e} {how} at widths.alpha_bits = {a}; {fix}"),
        entry,
        value: x,
        quantized: q,
        width: "widths.alpha_bits".into(),
        bits: a,
        suggest: s,
    }
}

/// The transfer-function values of `scene` that the CLASSIFY of `p` loses
/// (none for a projection without classification).
pub fn precision_warnings(scene: &Scene, p: &Pipeline) -> Vec<PrecisionWarning> {
    let RtlProjection::Composite { classify, .. } = &p.projection else {
        return Vec::new();
    };
    if scene.projection != Projection::Composite {
        return Vec::new();
    }
    let cp = classify.params();
    let a = cp.alpha_bits;
    let t = &scene.transfer;
    let mut out = Vec::new();
    for (i, pt) in t.opacity.iter().enumerate() {
        if pt[1] > 0.0 && lost(pt[1], a) {
            out.push(warning(
                format!("transfer.opacity[{i}] (density {})", pt[0]),
                pt[1],
                a,
            ));
        }
    }
    for (i, pt) in t.color.iter().enumerate() {
        let al = t.alpha(pt[0]);
        for (k, ch) in ["r", "g", "b"].iter().enumerate() {
            let x = al * pt[1 + k];
            if x > 0.0 && lost(x, a) {
                out.push(warning(
                    format!("transfer.color[{i}].{ch} x opacity (density {})", pt[0]),
                    x,
                    a,
                ));
            }
        }
    }
    // The table's entries: the densities its bins start at.
    let shift = cp.sample_bits as i32 - cp.lut_bits as i32;
    let density = |k: u32| {
        let raw = if shift >= 0 {
            k as f64 * (shift as f64).exp2()
        } else {
            k as f64 / (-shift as f64).exp2()
        };
        raw / (cp.sample_frac as f64).exp2()
    };
    let zeroed: Vec<(f64, f64)> = (0..1u32 << cp.lut_bits)
        .map(|k| (density(k), t.alpha(density(k))))
        .filter(|&(_, al)| al > 0.0 && quantize(al, a) == 0.0)
        .collect();
    if let (Some(first), Some(last)) = (zeroed.first(), zeroed.last()) {
        let smallest = zeroed.iter().map(|z| z.1).fold(f64::INFINITY, f64::min);
        let mut w = warning(
            format!(
                "{} CLASSIFY table entries (densities {}..={}) with opacity from {smallest:.3e}",
                zeroed.len(),
                first.0,
                last.0
            ),
            smallest,
            a,
        );
        w.message = format!(
            "{} CLASSIFY table entries (densities {}..={}) have opacity above 0 that rounds to 0 at widths.alpha_bits = {a} (smallest {smallest:.3e}); {}",
            zeroed.len(),
            first.0,
            last.0,
            match w.suggest {
                Some(b) => format!("widths.alpha_bits = {b} holds them"),
                None => format!("no alpha_bits up to {MAX_ALPHA_BITS} holds the smallest"),
            }
        );
        out.push(w);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use cube3_core::scene::VolumeSource;

    fn scene_with(opacity: Vec<[f64; 2]>, alpha_bits: Option<u32>) -> Scene {
        let mut s = Scene::builtin_default();
        s.volume = VolumeSource::Phantom {
            dims: [16, 16, 16],
            bits: 8,
        };
        s.lighting = None;
        s.transfer.opacity = opacity;
        s.widths.alpha_bits = alpha_bits;
        s
    }

    fn warnings(s: &Scene) -> Vec<PrecisionWarning> {
        let vol = s.volume.load().unwrap();
        crate::precision_warnings(s, &vol).unwrap()
    }

    /// Issue 17's slab opacity: lost at 12 bits (0.41 LSB), held within
    /// 10 % first at 15 (3 LSB, 8 % off); 13 and 14 hold it 22 % off.
    #[test]
    fn translucent_opacity_is_named_with_the_width_that_holds_it() {
        let s = scene_with(vec![[0.0, 0.0001], [255.0, 0.0001]], None);
        let w = warnings(&s);
        let first = &w[0];
        assert_eq!(first.entry, "transfer.opacity[0] (density 0)");
        assert_eq!(
            (first.bits, first.suggest, first.quantized),
            (12, Some(15), 0.0)
        );
        assert!(
            first.message.contains("rounds to 0")
                && first.message.contains("widths.alpha_bits = 15"),
            "{}",
            first.message
        );
        assert!(
            w.iter().any(|x| x.entry.contains("CLASSIFY table entries")),
            "{w:?}"
        );
        // At the width it suggests, nothing is lost.
        let s15 = scene_with(vec![[0.0, 0.0001], [255.0, 0.0001]], Some(15));
        assert!(warnings(&s15).is_empty(), "{:?}", warnings(&s15));
        // 13 bits hold it as 1 LSB, 22 % off: still a warning, not "rounds to 0".
        let w13 = warnings(&scene_with(vec![[0.0, 0.0001], [255.0, 0.0001]], Some(13)));
        assert!(w13[0].message.contains("% off"), "{}", w13[0].message);
    }

    /// The paper's ramp at the default widths loses nothing, and a MIP
    /// scene (no classification) is never warned about.
    #[test]
    fn default_transfer_and_non_compositing_scenes_have_no_warnings() {
        let s = scene_with(
            vec![[0.0, 0.0], [80.0, 0.0], [100.0, 0.75], [255.0, 0.75]],
            None,
        );
        assert!(warnings(&s).is_empty(), "{:?}", warnings(&s));
        let mut mip = scene_with(vec![[0.0, 0.0001], [255.0, 0.0001]], None);
        mip.projection = Projection::Mip;
        assert!(warnings(&mip).is_empty());
    }

    #[test]
    fn suggestion_is_the_smallest_width_within_the_loss() {
        for (x, a, want) in [
            (0.0001, 12, Some(15)),
            (0.001, 8, Some(10)),
            (0.3, 3, Some(4)),
            (1e-7, 12, None),
        ] {
            assert_eq!(suggest(x, a), want, "{x} at {a}");
            if let Some(b) = want {
                assert!(!lost(x, b) && (a + 1..b).all(|c| lost(x, c)), "{x}");
            }
        }
    }
}
