//! TRILIN's unit tests: parameter errors, the bound, rounding ties, the
//! row kernels against `eval` at every instruction-set level.
use super::*;

#[test]
fn trilin_params_errors_name_the_parameter() {
    let e = Trilin::new(Params {
        voxel_bits: 0,
        ..Default::default()
    })
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "voxel_bits = 0 is out of range: allowed 1..=32"
    );
    let e = Trilin::new(Params {
        voxel_bits: 40,
        ..Default::default()
    })
    .unwrap_err();
    assert_eq!(
        e.to_string(),
        "voxel_bits = 40 is out of range: allowed 1..=32"
    );
    let e = Trilin::new(Params {
        weight_bits: 25,
        ..Default::default()
    })
    .unwrap_err();
    assert!(e.to_string().starts_with("weight_bits = 25"), "{e}");
    let e = Trilin::new(Params {
        voxel_bits: 30,
        guard_bits: 4,
        ..Default::default()
    })
    .unwrap_err();
    assert!(e.to_string().contains("allowed 0..=2"), "{e}");
}

#[test]
fn trilin_default_bound_is_one_and_a_half_lsb() {
    let t = Trilin::new(Params::default()).unwrap();
    assert_eq!(t.bound_lsb(), 1.5);
    assert_eq!(t.params().tag(), "trilin_v16_w8_g4_hu");
}

#[test]
fn trilin_equal_corners_give_the_voxel() {
    let t = Trilin::new(Params::default()).unwrap();
    for v in [0u32, 1, 0x7fff, 0xffff] {
        for w in [0u32, 1, 128, 255] {
            let s = t
                .eval(&TrilinIn::from_voxels([v; 8], w, 255 - w, w ^ 0x55))
                .sample;
            assert_eq!(s, v << 4, "v={v:#x} w={w}");
        }
    }
}

#[test]
fn trilin_zero_weights_select_p000() {
    let t = Trilin::new(Params::default()).unwrap();
    let i = TrilinIn::from_voxels([0x1234, 0xffff, 0, 7, 9, 10, 11, 12], 0, 0, 0);
    assert_eq!(t.eval(&i).sample, 0x1234 << 4);
}

#[test]
fn trilin_stage1_tie_rounds_per_mode() {
    // V=4 W=2 G=0: z = 0 + 2/4·(1 − 0) = 0.5, a tie in stage z.
    for (q, want) in [
        (Quant::Trunc, 0),
        (Quant::TowardZero, 0),
        (Quant::HalfUp, 1),
        (Quant::HalfEven, 0),
    ] {
        let t = Trilin::new(Params {
            voxel_bits: 4,
            weight_bits: 2,
            guard_bits: 0,
            z_quant: q,
            x_quant: q,
            y_quant: q,
        })
        .unwrap();
        let tr = t.eval_trace(&TrilinIn::from_voxels([0, 0, 0, 0, 1, 1, 1, 1], 2, 0, 0));
        assert_eq!(tr.sample, want, "mode {q}");
        assert!(tr.events[0].tie);
    }
}

/// The per-ray-weight row kernel (perspective) is [`Trilin::eval`] at
/// every instruction-set level, for uniform and mixed rounding modes
/// (the fast i32 build and the i64 fallback).
#[test]
fn trilin_eval_row_wx_matches_eval() {
    let mut r = 7u64;
    let mut next = |m: u32| {
        r = r
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((r >> 33) as u32) & m
    };
    for (v, w, g) in [(8, 8, 4), (16, 8, 4), (16, 12, 8), (12, 3, 6), (16, 16, 16)] {
        for q in Quant::ALL {
            for yq in [q, Quant::HalfEven] {
                let t = Trilin::new(Params {
                    voxel_bits: v,
                    weight_bits: w,
                    guard_bits: g,
                    z_quant: q,
                    x_quant: q,
                    y_quant: yq,
                })
                .unwrap();
                let (vm, wm) = ((1u32 << v) - 1, (1u32 << w) - 1);
                // 140 rays: across the kernel's 64-ray chunks.
                let rows: Vec<Vec<u16>> = (0..4)
                    .map(|_| (0..141).map(|_| next(vm) as u16).collect())
                    .collect();
                let wx: Vec<u32> = (0..140).map(|_| next(wm)).collect();
                let (wz, wy) = (next(wm), next(wm));
                for isa in Isa::available() {
                    let mut o = vec![0u32; 140];
                    t.eval_row_wx(
                        isa, &rows[0], &rows[1], &rows[2], &rows[3], wz, &wx, wy, &mut o,
                    );
                    for k in 0..140 {
                        let rs = [&rows[0][..], &rows[1][..], &rows[2][..], &rows[3][..]];
                        let i = TrilinIn::of_row(rs, k, [wz, wx[k], wy]);
                        assert_eq!(
                            o[k],
                            t.eval(&i).sample,
                            "{isa} {} ray {k}",
                            t.params().tag()
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn trilin_eval_row_matches_eval() {
    let mut r = 99u64;
    let mut next = |m: u32| {
        r = r
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((r >> 33) as u32) & m
    };
    for (v, w, g) in [
        (8, 8, 4),
        (16, 8, 4),
        (16, 12, 8),
        (12, 3, 6),
        (1, 1, 0),
        (16, 16, 16),
    ] {
        for q in Quant::ALL {
            let t = Trilin::new(Params {
                voxel_bits: v,
                weight_bits: w,
                guard_bits: g,
                z_quant: q,
                x_quant: q,
                y_quant: Quant::HalfEven,
            })
            .unwrap();
            let vm = (1u32 << v) - 1;
            let wm = (1u32 << w) - 1;
            let rows: Vec<Vec<u16>> = (0..4)
                .map(|_| (0..33).map(|_| next(vm) as u16).collect())
                .collect();
            let (wz, wx, wy) = (next(wm), next(wm), next(wm));
            let mut out = vec![0u32; 32];
            t.eval_row(
                Isa::Scalar,
                &rows[0],
                &rows[1],
                &rows[2],
                &rows[3],
                wz,
                wx,
                wy,
                &mut out,
            );
            for isa in Isa::available() {
                let mut o = vec![0u32; 32];
                t.eval_row(
                    isa, &rows[0], &rows[1], &rows[2], &rows[3], wz, wx, wy, &mut o,
                );
                assert_eq!(o, out, "eval_row at {isa} v{v} w{w} g{g} {q:?}");
            }
            // The portable (non-AVX2) builds of the kernels give the same bits.
            let mut out2 = out.clone();
            let fits = t.params().sample_bits() + w < 31;
            if fits {
                match q {
                    Quant::Trunc | Quant::TowardZero => t.row_fast::<0>(
                        &rows[0], &rows[1], &rows[2], &rows[3], wz, wx, wy, &mut out2,
                    ),
                    Quant::HalfUp => t.row_fast::<2>(
                        &rows[0], &rows[1], &rows[2], &rows[3], wz, wx, wy, &mut out2,
                    ),
                    Quant::HalfEven => t.row_fast::<3>(
                        &rows[0], &rows[1], &rows[2], &rows[3], wz, wx, wy, &mut out2,
                    ),
                }
            }
            if q == Quant::HalfEven {
                // y stage is half-even too only for this q; compare when the modes agree.
                assert_eq!(out, out2, "{}", t.params().tag());
            }
            let rs = [&rows[0][..], &rows[1][..], &rows[2][..], &rows[3][..]];
            for (k, &o) in out.iter().enumerate() {
                let i = TrilinIn::of_row(rs, k, [wz, wx, wy]);
                assert_eq!(o, t.eval(&i).sample, "{} k={k}", t.params().tag());
            }
        }
    }
}

#[test]
fn trilin_inputs_are_masked_to_port_width() {
    let t = Trilin::new(Params {
        voxel_bits: 4,
        weight_bits: 2,
        guard_bits: 0,
        ..Default::default()
    })
    .unwrap();
    let a = t.eval(&TrilinIn::from_voxels([0x13; 8], 0x5, 0, 0));
    let b = t.eval(&TrilinIn::from_voxels([0x3; 8], 0x1, 0, 0));
    assert_eq!(a, b);
}
