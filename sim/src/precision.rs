//! Warnings, not silent loss: transfer-function values that the chosen
//! CLASSIFY widths cannot hold. An opacity of 0.0001 is 0.41 LSB at the
//! default `alpha_bits = 12` and rounds to 0, so a long translucent ray
//! composites to nothing where the exact result is visible (issue 17's
//! slab). `render`, `bench`, `sweep` and `vectors --from-scene` print these;
//! the render report lists them.
//!
//! Checked, for compositing scenes, at the table's opacity/colour width
//! `A = widths.alpha_bits` (values `q = round(x · 2^A) / 2^A`, 1.0 = `2^A`):
//! - every opacity point `α > 0` of `transfer.opacity`, and every
//!   premultiplied colour `α(d) · c > 0` at the points of `transfer.color`:
//!   lost when it rounds to 0, or when a ray of `n` samples of that value
//!   (`n` the volume's largest extent, the most samples a discrete ray
//!   takes) composites more than one grey level (`1/255`) away from the
//!   exact value: `|(1 − (1 − q)^n) − (1 − (1 − x)^n)| > 1/255` (the
//!   worst case of a long translucent ray; Eq. 1 applied `n − 1` times to
//!   equal samples);
//! - the table's entries (the densities CLASSIFY's `2^L` bins start at):
//!   those whose opacity is above 0 but rounds to 0, as one range.
//!
//! Each warning names the entry and the smallest `alpha_bits` (at most 15,
//! CLASSIFY's widest) that holds it by the same rule, or says that none
//! does (then only wider compositing precision helps).

use cube3_core::scene::{Projection, Scene};
use cube3_rtl::frame::{Pipeline, RtlProjection};
use serde::Serialize;

/// How far (in `[0, 1]` units) a long ray of one transfer value may
/// composite from the exact result: one grey level.
pub const TOLERANCE: f64 = 1.0 / 255.0;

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
    /// The ray length it was judged at (samples).
    pub ray: usize,
    /// The smallest `alpha_bits` that holds it within [`TOLERANCE`] over
    /// `ray` samples.
    pub suggest: Option<u32>,
    /// The sentence printed.
    pub message: String,
}

/// `x` at `a` fraction bits, as CLASSIFY rounds it.
fn quantize(x: f64, a: u32) -> f64 {
    let one = (a as f64).exp2();
    (x.clamp(0.0, 1.0) * one).round() / one
}

/// What a ray of `n` samples of opacity `x` composites to.
fn ray(x: f64, n: usize) -> f64 {
    1.0 - (1.0 - x).powi(n as i32)
}

/// Whether `x` at `a` bits is lost over `n` samples: 0, or more than
/// [`TOLERANCE`] off.
fn lost(x: f64, a: u32, n: usize) -> bool {
    let q = quantize(x, a);
    q == 0.0 || (ray(q, n) - ray(x, n)).abs() > TOLERANCE
}

/// The smallest width above `a` that holds `x` over `n` samples.
fn suggest(x: f64, a: u32, n: usize) -> Option<u32> {
    (a + 1..=MAX_ALPHA_BITS).find(|&b| !lost(x, b, n))
}

fn warning(entry: String, x: f64, a: u32, n: usize) -> PrecisionWarning {
    let q = quantize(x, a);
    let s = suggest(x, a, n);
    let how = if q == 0.0 {
        "rounds to 0".to_string()
    } else {
        format!(
            "is held as {q:.3e}, {:.1} grey levels off over a ray of {n} samples",
            255.0 * (ray(q, n) - ray(x, n)).abs()
        )
    };
    let fix = match s {
        Some(b) => format!("widths.alpha_bits = {b} holds it"),
        None => format!(
            "no alpha_bits up to {MAX_ALPHA_BITS} holds it within one grey level over {n} samples"
        ),
    };
    PrecisionWarning {
        message: format!("{entry} = {x:.3e} {how} at widths.alpha_bits = {a}; {fix}"),
        entry,
        value: x,
        quantized: q,
        width: "widths.alpha_bits".into(),
        bits: a,
        ray: n,
        suggest: s,
    }
}

/// The transfer-function values of `scene` that the CLASSIFY of `p` loses
/// on rays of up to `n` samples (none for a projection without
/// classification).
pub fn precision_warnings(scene: &Scene, p: &Pipeline, n: usize) -> Vec<PrecisionWarning> {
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
        if pt[1] > 0.0 && lost(pt[1], a, n) {
            out.push(warning(
                format!("transfer.opacity[{i}] (density {})", pt[0]),
                pt[1],
                a,
                n,
            ));
        }
    }
    for (i, pt) in t.color.iter().enumerate() {
        let al = t.alpha(pt[0]);
        for (k, ch) in ["r", "g", "b"].iter().enumerate() {
            let x = al * pt[1 + k];
            if x > 0.0 && lost(x, a, n) {
                out.push(warning(
                    format!("transfer.color[{i}].{ch} x opacity (density {})", pt[0]),
                    x,
                    a,
                    n,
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
            1,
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

    /// A scene on a phantom of `dims` (rays of up to `max(dims)` samples)
    /// with this opacity and width.
    fn scene_with(dims: [usize; 3], opacity: Vec<[f64; 2]>, alpha_bits: Option<u32>) -> Scene {
        let mut s = Scene::builtin_default();
        s.volume = VolumeSource::Phantom { dims, bits: 8 };
        s.lighting = None;
        s.transfer.opacity = opacity;
        s.widths.alpha_bits = alpha_bits;
        s
    }

    fn warnings(s: &Scene) -> Vec<PrecisionWarning> {
        let vol = s.volume.load().unwrap();
        crate::precision_warnings(s, &vol).unwrap()
    }

    fn flat(x: f64) -> Vec<[f64; 2]> {
        vec![[0.0, x], [255.0, x]]
    }

    /// Issue 17's slab opacities on 512-sample rays: 0.00015 rounds to
    /// 1 LSB at 12 bits and is held first at 15 (5 LSB: 0.3 grey levels
    /// over 512 samples); 0.0001 is held by no width up to 15 (at 15 it is
    /// 3 LSB, 8 % low: 1.1 grey levels over 512 samples); on 16-sample
    /// rays 13 bits hold it.
    #[test]
    fn translucent_opacity_is_named_with_the_width_that_holds_it() {
        let w = warnings(&scene_with([8, 8, 512], flat(0.00015), None));
        let first = &w[0];
        assert_eq!(first.entry, "transfer.opacity[0] (density 0)");
        assert_eq!((first.bits, first.ray, first.suggest), (12, 512, Some(15)));
        assert!(
            first
                .message
                .contains("grey levels off over a ray of 512 samples"),
            "{}",
            first.message
        );
        assert!(warnings(&scene_with([8, 8, 512], flat(0.00015), Some(15))).is_empty());
        let w = warnings(&scene_with([8, 8, 512], flat(0.0001), None));
        assert_eq!(
            (w[0].quantized, w[0].suggest),
            (0.0, None),
            "{}",
            w[0].message
        );
        assert!(
            w[0].message.contains("rounds to 0") && w[0].message.contains("no alpha_bits up to 15"),
            "{}",
            w[0].message
        );
        assert!(
            w.iter().any(|x| x.entry.contains("CLASSIFY table entries")),
            "{w:?}"
        );
        let w = warnings(&scene_with([16, 16, 16], flat(0.0001), None));
        assert_eq!(w[0].suggest, Some(13), "{}", w[0].message);
    }

    /// The paper's ramp at the default widths loses nothing, and a MIP
    /// scene (no classification) is never warned about.
    #[test]
    fn default_transfer_and_non_compositing_scenes_have_no_warnings() {
        let ramp = vec![[0.0, 0.0], [80.0, 0.0], [100.0, 0.75], [255.0, 0.75]];
        let s = scene_with([256, 256, 225], ramp, None);
        assert!(warnings(&s).is_empty(), "{:?}", warnings(&s));
        let mut mip = scene_with([16, 16, 16], flat(0.0001), None);
        mip.projection = Projection::Mip;
        assert!(warnings(&mip).is_empty());
    }

    /// The suggestion is the smallest width that holds the value, and every
    /// width below it loses it.
    #[test]
    fn suggestion_is_the_smallest_width_that_holds_it() {
        for (x, a, n, want) in [
            (0.0001, 12, 256, Some(15)),
            (0.0001, 12, 512, None),
            (0.00015, 12, 1024, Some(15)),
            (0.002, 12, 512, Some(14)),
            (0.3, 3, 1, Some(6)),
            (1e-7, 12, 1, None),
        ] {
            assert_eq!(suggest(x, a, n), want, "{x} at {a} over {n}");
            if let Some(b) = want {
                assert!(!lost(x, b, n) && (a + 1..b).all(|c| lost(x, c, n)), "{x}");
            }
        }
    }
}
