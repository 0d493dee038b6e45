//! Unit tests of the golden renderer's internals.

use super::*;
use cube3_core::volume::builtin;

/// Compositing 8-bit data with `transfer`, unlit.
fn unlit(transfer: &Transfer) -> Shading<'_> {
    Shading {
        transfer,
        projection: Projection::Composite,
        max: 255.0,
        gradient: None,
    }
}

/// The transparent-skip table is sound — wherever it says "clear", every
/// voxel of the 3-voxel box at that corner is below the first density
/// of non-zero opacity — and it does fire on the phantom (air and soft
/// tissue), but not everywhere (bone).
#[test]
fn clear_table_is_sound_and_fires() {
    let vol = builtin::phantom([37, 30, 26], 8).unwrap();
    let transfer = Transfer::paper(255.0);
    let sh = unlit(&transfer);
    let cl = Clear::new(&vol, &sh).expect("the paper's function is transparent below 80");
    let [nx, ny, nz] = vol.dims.map(|d| d as i64);
    let (mut clear, mut not) = (0, 0);
    for z in -2..nz + 1 {
        for y in -2..ny + 1 {
            for x in -2..nx + 1 {
                if !cl.clear([x, y, z]) {
                    not += 1;
                    continue;
                }
                clear += 1;
                for d in 0..27 {
                    let v = vol.get(x + d % 3, y + d / 3 % 3, z + d / 9);
                    assert!((v as f64) + 1.0 <= 80.0, "({x}, {y}, {z}) + {d}: {v}");
                }
            }
        }
    }
    assert!(clear > 0 && not > 0, "clear {clear}, not {not}");
    // The permuted lookup is the object one at the box's lowest corner,
    // for views along every axis, flipped or not.
    for rotate in [
        [0.0, 0.0, 0.0],
        [70.0, 45.0, 0.0],
        [-30.0, 120.0, 10.0],
        [90.0, 0.0, 200.0],
    ] {
        let view = View::new(rotate, vol.dims).unwrap();
        let pc = cl.perm(&view);
        let mut seed = 0x9e37_79b9u64;
        for _ in 0..5000 {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let lo: [i64; 3] =
                std::array::from_fn(|k| (seed >> (8 + 16 * k)) as i64 % (view.n[k] as i64 + 4) - 2);
            let hi = [
                lo[0] + 1 + (seed & 1) as i64,
                lo[1] + 1 + (seed >> 1 & 1) as i64,
                lo[2] + 1,
            ];
            let (c0, c1) = (
                view.voxel_of(lo[0], lo[1], lo[2]),
                view.voxel_of(hi[0], hi[1], hi[2]),
            );
            let corner = [0, 1, 2].map(|k| c0[k].min(c1[k]));
            assert_eq!(
                cl.clear_box(&pc, lo, hi),
                cl.clear(corner),
                "{rotate:?} {lo:?} {hi:?}"
            );
        }
    }
    // MIP reads every value: no table.
    let mip = Shading {
        projection: Projection::Mip,
        ..sh
    };
    assert!(Clear::new(&vol, &mip).is_none());
}

/// The skip levels are exact nested erosions: a cell of level `L` has
/// every cell within Chebyshev distance `2^(L−1) − 1` clear (and inside
/// the grid), level 1 is exactly "clear", and each level is the largest
/// that holds (up to `LEVELS`). On air with a few dense voxels (one at
/// a face, one at a corner), so deep levels and the grid's edges occur.
#[test]
fn clear_levels_are_exact_erosions() {
    let mut vol = Volume::zeros([40, 36, 30], 8).unwrap();
    for (x, y, z) in [(20, 18, 15), (0, 10, 3), (39, 35, 29), (7, 30, 22)] {
        vol.data.set(x + 40 * (y + 36 * z), 200);
    }
    let transfer = Transfer::paper(255.0);
    let sh = unlit(&transfer);
    let cl = Clear::new(&vol, &sh).unwrap();
    let nc = cl.nc.map(|n| n as i64);
    let cell_clear = |c: [i64; 3]| {
        (0..3).all(|k| (0..nc[k]).contains(&c[k])) && cl.clear([2 * c[0], 2 * c[1], 2 * c[2]])
    };
    let ball = |c: [i64; 3], k: i64| {
        (-k..=k)
            .all(|a| (-k..=k).all(|b| (-k..=k).all(|d| cell_clear([c[0] + a, c[1] + b, c[2] + d]))))
    };
    let mut deepest = 0;
    for z in 0..nc[2] {
        for y in 0..nc[1] {
            for x in 0..nc[0] {
                let c = [x, y, z];
                let l = cl.level[(x + nc[0] * (y + nc[1] * z)) as usize];
                assert_eq!(l > 0, cell_clear(c), "{c:?}");
                if l > 0 {
                    assert!(ball(c, (1 << (l - 1)) - 1), "{c:?} level {l}");
                    if l < LEVELS {
                        assert!(!ball(c, (1 << l) - 1), "{c:?} level {l} could be higher");
                    }
                }
                deepest = deepest.max(l);
            }
        }
    }
    assert!(deepest >= 3, "deepest level {deepest}");
}
