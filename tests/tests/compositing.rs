//! The compositing error bound (`cube3_rtl::rpc::bound`, docs/compositing.md):
//! long rays (up to 1024 samples, opacities down to 2^-A and below) through
//! the RPC tree and front-to-back sequential compositing stay within the
//! per-ray bound, which stays within the closed forms; at small widths an
//! exhaustive search attains the per-ray bound.

use cube3_rtl::classify::Rgba;
use cube3_rtl::fx::Quant;
use cube3_rtl::rpc::bound as rb;
use proptest::prelude::*;

/// A sample: mostly translucent (0..=3 LSBs, "below 2^-A" is 0 after
/// quantization, kept as transparent samples), some of any opacity.
fn sample(a: u32) -> impl Strategy<Value = Rgba> {
    let one = 1u32 << a;
    prop_oneof![
        4 => 0u32..=3,
        1 => 0u32..=one,
        1 => Just(0u32),
    ]
    .prop_flat_map(|al| (Just(al), 0..=al, 0..=al, 0..=al))
    .prop_map(|(al, r, g, b)| [al, r, g, b])
}

fn ray() -> impl Strategy<Value = (u32, Quant, Vec<Rgba>)> {
    (
        prop::sample::select(vec![4u32, 8, 12, 15]),
        prop::sample::select(vec![Quant::HalfUp, Quant::HalfEven, Quant::Trunc]),
    )
        .prop_flat_map(|(a, q)| {
            (
                Just(a),
                Just(q),
                prop::collection::vec(sample(a), 1..=1024usize),
            )
        })
}

fn check(leaves: &[Rgba], a: u32, q: Quant) -> Result<(), TestCaseError> {
    let ex = rb::exact(leaves, a);
    let n = leaves.len();
    let [ca, cc] = rb::tree_bound_closed(n, 1.0, a, q);
    let [sa, sc] = rb::sequential_bound_closed(n, 1.0, a, q);
    for (name, got, bound, closed) in [
        (
            "tree",
            rb::tree(leaves, a, q),
            rb::tree_bound(leaves, a, q),
            [ca, cc, cc, cc],
        ),
        (
            "sequential",
            rb::sequential(leaves, a, q),
            rb::sequential_bound(leaves, a, q),
            [sa, sc, sc, sc],
        ),
    ] {
        let e = rb::error_lsb(got, ex, a);
        for k in 0..4 {
            prop_assert!(
                e[k] <= bound[k] + 1e-7,
                "{name} channel {k}: error {} > per-ray bound {} (A {a} {q:?} n {n})",
                e[k],
                bound[k]
            );
            prop_assert!(
                bound[k] <= closed[k] + 1e-7,
                "{name} channel {k}: per-ray bound {} > closed form {} (A {a} {q:?} n {n})",
                bound[k],
                closed[k]
            );
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(if cfg!(debug_assertions) { 64 } else { 1000 }))]

    #[test]
    fn long_rays_stay_within_the_per_ray_bound((a, q, leaves) in ray()) {
        check(&leaves, a, q)?;
    }

    /// The slab of issue 17: n equal samples, any translucent opacity.
    #[test]
    fn slabs_stay_within_the_per_ray_bound(
        a in prop::sample::select(vec![8u32, 12, 15]),
        al in 0u32..=64,
        n in prop::sample::select(vec![64usize, 256, 512, 1024]),
    ) {
        check(&vec![[al, al, al / 2, 0]; n], a, Quant::HalfUp)?;
    }
}

/// At small widths every ray is searched: errors stay within the closed
/// forms and the per-ray bound is attained (error / bound reaches 1).
#[test]
fn exhaustive_small_widths_attain_the_per_ray_bound() {
    let sets: &[(u32, usize)] = if cfg!(debug_assertions) {
        &[(2, 2), (2, 4), (3, 2)]
    } else {
        &[(2, 4), (3, 4), (4, 3), (6, 2)]
    };
    for &(a, n) in sets {
        for q in [Quant::HalfUp, Quant::Trunc] {
            let r = cube3_vectors::bounds::composite_exhaustive(a, n, q);
            assert!((r.used - 1.0).abs() < 1e-9, "{r:?}");
            for k in 0..2 {
                assert!(r.tree[k] <= r.tree_closed[k] + 1e-9, "{r:?}");
                assert!(r.seq[k] <= r.seq_closed[k] + 1e-9, "{r:?}");
            }
            // Two samples: one rounding, the closed form is attained.
            if n == 2 {
                assert!((r.tree[0] - r.tree_closed[0]).abs() < 1e-9, "{r:?}");
            }
        }
    }
}

/// The tree against sequential compositing on long translucent slabs at
/// the default width (`cube3 bounds --unit rpc`): the tree's error is a
/// few LSBs where sequential compositing's is tens to a hundred.
#[test]
fn the_tree_beats_sequential_on_long_translucent_rays() {
    for (n, al, tree_max, seq_min) in [(512usize, 2u32, 8.0, 100.0), (1024, 1, 8.0, 100.0)] {
        let r = cube3_vectors::bounds::composite_slab(12, n, al, Quant::HalfUp);
        assert!(r.tree[0] < tree_max && r.seq[0] > seq_min, "{r:?}");
    }
}
