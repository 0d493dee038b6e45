//! Unit tests of the frame's internals (runs, the streaming tree, block bits,
//! the transpose).

use super::*;

/// `Runs` gives the maximal runs of equal bits, in order, covering
/// `from..to` exactly, also across word boundaries.
#[test]
fn runs_are_the_maximal_runs_of_equal_bits() {
    let mut x = 0x9e37_79b9_7f4a_7c15u64;
    for case in 0..300usize {
        let n = 1 + case % 200;
        let words: Vec<u64> = (0..n.div_ceil(64))
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                // Long runs too: whole words of ones or zeros.
                match x % 4 {
                    0 => 0,
                    1 => u64::MAX,
                    _ => x,
                }
            })
            .collect();
        let bit = |b: usize| words[b / 64] >> (b % 64) & 1 == 1;
        let (from, to) = ((x as usize >> 8) % n, n - (x as usize >> 20) % 3.min(n));
        let mut want = Vec::new();
        let mut b = from;
        while b < to {
            let start = b;
            while b < to && bit(b) == bit(start) {
                b += 1;
            }
            want.push((start, b, bit(start)));
        }
        let got: Vec<_> = Runs::new(&words, from, to).collect();
        assert_eq!(got, want, "case {case}: {from}..{to}");
    }
}

/// The streaming tree (rows pushed as they arrive, absent rows left
/// out, rays that became opaque fed transparent samples) gives the
/// root of the full level-by-level tree evaluating every node.
#[test]
fn stream_tree_equals_the_full_tree() {
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    for case in 0..400 {
        let a = [12u32, 15, 1, 8][case / 4 % 4];
        let one = 1u32 << a;
        let nw = 1 + (next() % 70) as usize;
        let npad = nw.next_power_of_two();
        // Whole blocks (the vector merges') half the time.
        let bw = match case % 2 {
            0 => BLOCK,
            _ => 1 + (next() % BLOCK as u64) as usize,
        };
        let quant = [
            Quant::Trunc,
            Quant::HalfUp,
            Quant::HalfEven,
            Quant::TowardZero,
        ][case % 4];
        // Rows: mostly transparent, some opaque samples, some heavy.
        let rows: Vec<Vec<[u32; 4]>> = (0..nw)
            .map(|_| {
                let kind = next() % 4;
                (0..bw)
                    .map(|_| {
                        let al = match (kind, next() % 5) {
                            (0, _) => 0,
                            (_, 0) => one,
                            (_, 1) => 0,
                            _ => (next() % one as u64) as u32,
                        };
                        let mut c = || (next() % (al as u64 + 1)) as u32;
                        [al, c(), c(), c()]
                    })
                    .collect()
            })
            .collect();
        let mut store = vec![[0u32; 4]; npad * BLOCK];
        let mut leaves = Vec::new();
        for s in 0..npad {
            if s < nw {
                store[s * BLOCK..s * BLOCK + bw].copy_from_slice(&rows[s]);
            }
            leaves.push((s, s));
        }
        let n = NodeArgs {
            bw,
            one,
            a,
            quant,
            tok: None,
        };
        let mut t = TreeOps::default();
        let h = reduce_block(&mut store, &mut leaves, npad, n, false, &mut t);
        let h = h.expect("every row stored");
        let want = store[h * BLOCK..h * BLOCK + bw].to_vec();

        // The streaming tree with scalar merges, then with vector merges
        // (`merge_rows_opaque`): the same root and the same counts.
        let mut counts = Vec::new();
        for tok in [None, Avx2::new()] {
            let n = NodeArgs { tok, ..n };
            let mut store = vec![[0u32; 4]; npad * BLOCK];
            let mut st = StreamTree::new(npad);
            let mut t = TreeOps::default();
            for (s, row) in rows.iter().enumerate() {
                let done = st.done;
                let mut any = false;
                for (k, v) in row.iter().enumerate() {
                    let v = if done >> k & 1 == 1 { [0; 4] } else { *v };
                    any |= v != [0; 4];
                    store[s * BLOCK + k] = v;
                }
                if any {
                    st.push(s, s, &mut store, n, &mut t);
                }
            }
            let got = match st.finish(npad, &mut store, n, &mut t) {
                Some(h) => store[h * BLOCK..h * BLOCK + bw].to_vec(),
                None => vec![[0; 4]; bw],
            };
            assert_eq!(got, want, "case {case}: nw {nw}, bw {bw}, {tok:?}");
            assert_eq!(t.nodes + t.skipped, ((npad - 1) * bw) as u64, "case {case}");
            counts.push((t.nodes, t.skipped));
        }
        assert!(
            counts.windows(2).all(|w| w[0] == w[1]),
            "case {case}: {counts:?}"
        );
    }
}

#[test]
fn bits_at_least_is_the_comparison() {
    let mut x = 0x2545_f491_4f6c_dd1du64;
    for case in 0..2000usize {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        let n = if case % 3 == 0 { 64 } else { case % 65 };
        let m: Vec<u16> = (0..n)
            .map(|k| (x.rotate_left(k as u32 * 7) as u16) >> (case % 16))
            .collect();
        let t = match case % 5 {
            0 => 0,
            1 => u32::from(m.first().copied().unwrap_or(1)),
            2 => 1 << (case % 17),
            3 => 65535,
            _ => u32::MAX,
        };
        let want = m
            .iter()
            .enumerate()
            .fold(0u64, |b, (k, &v)| b | ((v as u32 >= t) as u64) << k);
        assert_eq!(bits_at_least(&m, t), want, "{m:?} {t}");
        #[cfg(target_arch = "x86_64")]
        if let (Ok(m), Some(tok)) = (<&[u16; 64]>::try_from(&m[..]), Avx2::new()) {
            assert_eq!(crate::isa::x86::bits_at_least(tok, m, t), want, "{m:?} {t}");
        }
    }
}

/// A block's bit is whether any voxel of its window reaches `t`, for
/// rows of every length around word and block edges.
#[test]
fn row_block_bits_match_the_windows() {
    fn check<const L: usize, const R: usize>(row: &[u16], t: u32) {
        let nb = wb_blocks(row.len() - 1);
        let mut col = vec![0; row.len().div_ceil(64)];
        let mut got = vec![0u64; nb.div_ceil(64)];
        row_block_bits::<L, R>(None, row, t, nb, &mut col, &mut got);
        if let Some(tok) = Avx2::new() {
            let mut wide = vec![0u64; nb.div_ceil(64)];
            row_block_bits::<L, R>(Some(tok), row, t, nb, &mut col, &mut wide);
            assert_eq!(wide, got, "AVX2 build");
        }
        let mut want = vec![0u64; nb.div_ceil(64)];
        for b in 0..nb {
            let lo = (b * BLOCK).saturating_sub(L);
            let hi = (b * BLOCK + BLOCK + R).min(row.len());
            if row[lo..hi].iter().any(|&v| v as u32 >= t) {
                want[b / 64] |= 1 << (b % 64);
            }
        }
        assert_eq!(got, want, "L {L} R {R} len {} t {t}", row.len());
    }
    let mut x = 0x9e37_79b9_7f4a_7c15u64;
    for case in 0..600usize {
        let len = 2 + case % 1100;
        let row: Vec<u16> = (0..len)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                // Mostly below the threshold, so single voxels decide.
                if x.is_multiple_of(23) {
                    200
                } else {
                    (x % 100) as u16
                }
            })
            .collect();
        check::<1, 2>(&row, 150);
        check::<0, 1>(&row, 150);
        check::<1, 2>(&row, 0);
        check::<1, 2>(&row, 99);
    }
}

#[test]
fn transpose_xy_matches_the_definition_at_ragged_sizes() {
    for dims in [
        [1, 1, 1],
        [8, 8, 1],
        [16, 16, 2],
        [17, 33, 3],
        [40, 7, 2],
        [5, 48, 1],
        [24, 9, 2],
        // Several runs of planes (and their edges), sparse hot beams.
        [20, 9, 70],
        [41, 12, 80],
    ] {
        let mut vol = Volume::zeros(dims, 16).unwrap();
        let sparse = dims[2] > 32;
        vol.data.fill_with(|i| {
            let v = (i * 7919 % 65521) as u16;
            if sparse && i % 997 != 0 {
                v % 1000
            } else {
                v
            }
        });
        let (mut t, mut beams, mut rows) = (Vec::<u16>::new(), vec![7; 3], Vec::new());
        transpose_xy(Isa::Scalar, &vol, &mut t, &mut beams, None, 0);
        // 8-bit voxels in 8-bit cells, in both builds, from 16-bit storage
        // and from byte storage.
        let mut vol8 = vol.clone();
        vol8.data.update(|_, v| v & 0xff);
        assert!(matches!(vol8.data, cube3_core::volume::Voxels::U16(_)));
        let bytes = Volume::from_words(dims, 8, vol8.data.words().into_owned()).unwrap();
        assert!(matches!(bytes.data, cube3_core::volume::Voxels::U8(_)));
        let (mut t16, mut b16) = (Vec::<u16>::new(), Vec::new());
        transpose_xy(Isa::Scalar, &vol8, &mut t16, &mut b16, None, 0);
        for isa in Isa::available() {
            for src in [&vol8, &bytes] {
                let (mut t8, mut b8) = (Vec::<u8>::new(), Vec::new());
                transpose_xy(isa, src, &mut t8, &mut b8, None, 0);
                assert!(
                    t8.iter().map(|&v| v as u16).eq(t16.iter().copied()),
                    "{dims:?}"
                );
                assert_eq!(b8, b16, "{dims:?}");
                let (mut tw, mut bw) = (Vec::<u16>::new(), Vec::new());
                transpose_xy(isa, src, &mut tw, &mut bw, None, 0);
                assert!(tw == t16 && bw == b16, "{dims:?}");
                // Skipping: the same maxima and needed rows from either.
                let (mut s8, mut sb8) = (vec![3u8; t16.len()], Vec::new());
                let (mut s16, mut sb16) = (vec![3u8; t16.len()], Vec::new());
                transpose_xy(isa, src, &mut s8, &mut sb8, Some((100, 1, 2)), 7);
                transpose_xy(isa, &vol8, &mut s16, &mut sb16, Some((100, 1, 2)), 7);
                assert!(s8 == s16 && sb8 == sb16, "{dims:?}");
            }
            let (mut rb, mut rw) = (Vec::new(), Vec::new());
            row_beams(Voxels::of(&bytes), dims[0], &mut rb);
            row_beams(Voxels::of(&vol8), dims[0], &mut rw);
            assert_eq!(rb, rw, "{dims:?}");
        }
        let [nx, ny, nz] = dims;
        for z in 0..nz {
            for y in 0..ny {
                for x in 0..nx {
                    assert_eq!(
                        t[y + ny * (x + nx * z)],
                        vol.data.get(x + nx * (y + ny * z)),
                        "{dims:?}"
                    );
                }
            }
        }
        // Every instruction-set level gives the same.
        for isa in Isa::available() {
            let (mut t0, mut beams0) = (Vec::<u16>::new(), Vec::new());
            transpose_xy(isa, &vol, &mut t0, &mut beams0, None, 0);
            assert!(t0 == t && beams0 == beams, "{dims:?} {isa}");
        }
        // Skipping beams: the same maxima, and the same rows wherever a
        // beam within ±d columns and ±2d planes reaches the threshold
        // (the rest poisoned in debug builds, left alone otherwise).
        for (th, d) in [
            (60_000u32, 1usize),
            (64_000, 2),
            (2_000, 1),
            (2_000, 2),
            (0, 1),
        ] {
            for isa in Isa::available() {
                let (mut ts, mut bs) = (vec![1u16; vol.data.len()], Vec::new());
                transpose_xy(isa, &vol, &mut ts, &mut bs, Some((th, d, 2 * d)), 9);
                assert_eq!(bs, beams, "{dims:?} {th} {d}");
                let hot = |x: i64, z: i64| {
                    (0..nx as i64).contains(&x)
                        && (0..nz as i64).contains(&z)
                        && beams[x as usize + nx * z as usize] as u32 >= th
                };
                let mut needed = 0;
                for z in 0..nz {
                    for x in 0..nx {
                        let g = (x / TILE * TILE) as i64;
                        let (d, z) = (d as i64, z as i64);
                        let need = (g - d..g + TILE as i64 + d)
                            .any(|x| (z - 2 * d..=z + 2 * d).any(|z| hot(x, z)));
                        needed += need as usize;
                        let (x, z) = (x, z as usize);
                        let row = &ts[ny * (x + nx * z)..ny * (x + 1 + nx * z)];
                        let want = if need {
                            t[ny * (x + nx * z)..ny * (x + 1 + nx * z)].to_vec()
                        } else {
                            vec![if cfg!(debug_assertions) { 9 } else { 1 }; ny]
                        };
                        assert_eq!(row, &want[..], "{dims:?} {th} {d}: x {x} z {z}");
                    }
                }
                if sparse && th == 2_000 {
                    assert!(needed > 0 && needed < nx * nz, "{dims:?} {d}: {needed}");
                }
            }
        }
        // The beam maxima are the maxima of the transposed rows, and
        // those of the untransposed volume's rows are the other axis's.
        row_beams(Voxels::Wide(&t), ny, &mut rows);
        assert_eq!(beams, rows, "{dims:?}");
        row_beams(Voxels::of(&vol), nx, &mut rows);
        for z in 0..nz {
            for y in 0..ny {
                let m = (0..nx).map(|x| vol.data.get(x + nx * (y + ny * z))).max();
                assert_eq!(Some(rows[y + ny * z]), m, "{dims:?}");
            }
        }
    }
}

/// `at_least_bits` is the per-ray comparison, at every
/// threshold around each lane's value (and the extremes).
#[test]
fn at_least_bits_is_the_comparison() {
    let mut rng = 0x9e37_79b9_7f4a_7c15u64;
    for _ in 0..2000 {
        let xs: [u32; BLOCK] = std::array::from_fn(|_| {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            match rng % 4 {
                0 => 0,
                1 => u32::MAX - (rng >> 40) as u32 % 3,
                _ => (rng >> 20) as u32 % 300,
            }
        });
        for t in xs
            .iter()
            .flat_map(|&x| [x, x.wrapping_add(1), x.wrapping_sub(1)])
            .chain([0, u32::MAX])
        {
            let want = (0..BLOCK).fold(0u32, |m, k| m | ((xs[k] >= t) as u32) << k);
            assert_eq!(super::shaded::at_least_bits(&xs, t), want, "{xs:?} {t}");
        }
    }
}

/// `transpose64` is the bit-matrix transpose.
#[test]
fn transpose64_is_the_transpose() {
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    for _ in 0..50 {
        let a: [u64; 64] = std::array::from_fn(|_| {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            rng & (rng >> 3)
        });
        let mut b = a;
        super::lazy::transpose64(&mut b);
        for (i, &row) in b.iter().enumerate() {
            for (c, &col) in a.iter().enumerate() {
                assert_eq!(row >> c & 1, col >> i & 1, "{i} {c}");
            }
        }
    }
}

/// A frame's chunks of base rows are scheduled heaviest first by the hot
/// beams of every fourth PRP and second slice (`Geo::chunk_order`): content
/// in rows 100..128 (chunk 3 of 32-row chunks) outweighs that in rows 40..50
/// (chunk 1); the empty chunks follow in index order; without beam maxima,
/// or with a threshold no voxel reaches, the order is the index order. Every
/// order is a permutation of the chunks.
#[test]
fn chunk_order_puts_the_heaviest_chunks_first() {
    let dims = [16, 160, 8];
    let mut vol = Volume::zeros(dims, 8).unwrap();
    let [nx, ny, _] = dims;
    vol.data.fill_with(|i| {
        let y = i / nx % ny;
        if (100..128).contains(&y) || (40..50).contains(&y) {
            200
        } else {
            0
        }
    });
    let mut rows = Vec::new();
    row_beams(Voxels::of(&vol), nx, &mut rows);
    let view = View::new([0.0, 0.0, 0.0], dims).unwrap();
    assert_eq!(view.axes, [0, 1, 2]);
    let [_, hb] = view.base_size();
    assert_eq!(hb, 160);
    let tp = Template {
        dx_q: 0,
        dy_q: 0,
        offset: 0,
        steps: vec![Default::default(); dims[2] + 1],
    };
    let strides = [1, nx as i64, (nx * ny) as i64];
    let mut geo = Geo::new(Voxels::of(&vol), strides, &view, &tp);
    assert_eq!(geo.chunk_order(hb, 32, 100), vec![0, 1, 2, 3, 4]);
    geo.beams = Some(&rows);
    assert_eq!(geo.chunk_order(hb, 32, 100), vec![3, 1, 0, 2, 4]);
    assert_eq!(geo.chunk_order(hb, 32, 201), vec![0, 1, 2, 3, 4]);
    // A last chunk of fewer rows, and chunks of one row.
    let mut o = geo.chunk_order(150, 32, 100);
    assert_eq!(o[..2], [3, 1]);
    o.sort_unstable();
    assert_eq!(o, (0..5).collect::<Vec<_>>());
    let o = geo.chunk_order(hb, 1, 100);
    assert_eq!(o.len(), hb);
    let content: Vec<usize> = (40..50).chain(100..128).collect();
    assert_eq!(o[..content.len()], content[..]);
}
