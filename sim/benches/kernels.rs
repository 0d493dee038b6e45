//! Criterion benchmarks of each optimized kernel at each instruction-set
//! level this CPU runs, on seeded inputs (`cargo bench -p cube3-sim --bench
//! kernels`). Compare the levels of one kernel side by side in one run;
//! `tests/tests/isa.rs` checks that they give the same bits.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use cube3_rtl::frame::kernels;
use cube3_rtl::fx::Quant;
use cube3_rtl::isa::Isa;
use cube3_rtl::trilin::{Params, Trilin};
use std::hint::black_box;

fn data(n: usize, seed: u32) -> Vec<u16> {
    let mut x = seed;
    (0..n)
        .map(|_| {
            x = x.wrapping_mul(1664525).wrapping_add(1013904223);
            (x >> 24) as u16
        })
        .collect()
}

fn kernels(c: &mut Criterion) {
    let (nx, ny) = (256, 256);
    let src = data(nx * ny, 1);
    let mut g = c.benchmark_group("kernels");
    g.throughput(Throughput::Elements((nx * ny) as u64));
    for isa in Isa::available() {
        let (mut dst, mut dst8, mut bz) = (vec![0u16; nx * ny], vec![0u8; nx * ny], vec![0u16; nx]);
        g.bench_function(format!("transpose_plane_256x256/{isa}"), |b| {
            b.iter(|| kernels::transpose_plane(isa, &src, &mut dst, Some(&mut bz), nx, ny))
        });
        g.bench_function(format!("transpose_plane8_256x256/{isa}"), |b| {
            b.iter(|| kernels::transpose_plane8(isa, &src, &mut dst8, Some(&mut bz), nx, ny))
        });
        g.bench_function(format!("column_maxima_256x256/{isa}"), |b| {
            b.iter(|| kernels::column_maxima(isa, &src, &mut bz))
        });
        g.bench_function(format!("row_block_bits_256x256/{isa}"), |b| {
            b.iter(|| {
                for row in src.chunks_exact(nx) {
                    black_box(kernels::row_block_bits(isa, row, 200));
                }
            })
        });
        g.bench_function(format!("bits_at_least_256x256/{isa}"), |b| {
            b.iter(|| {
                let mut acc = 0u64;
                for m in src.chunks_exact(64) {
                    acc ^= kernels::bits_at_least(isa, m, 200);
                }
                black_box(acc)
            })
        });
        let t = Trilin::new(Params {
            voxel_bits: 8,
            ..Default::default()
        })
        .unwrap();
        let rows: Vec<Vec<u16>> = (0..4).map(|k| data(nx + 1, 7 + k)).collect();
        let mut out = vec![0u32; nx];
        g.bench_function(format!("trilin_eval_row_x256/{isa}"), |b| {
            b.iter(|| {
                for _ in 0..ny {
                    t.eval_row(
                        isa, &rows[0], &rows[1], &rows[2], &rows[3], 77, 130, 9, &mut out,
                    );
                }
                black_box(&out);
            })
        });
        // Sixteen Eq. 1 nodes per call, 12-bit nodes, every ray evaluated.
        let row = |seed: u32| -> [[u32; 4]; 16] {
            let d = data(64, seed);
            std::array::from_fn(|k| {
                let a = u32::from(d[4 * k]) << 4;
                std::array::from_fn(|c| {
                    if c == 0 {
                        a
                    } else {
                        u32::from(d[4 * k + c]) % (a + 1)
                    }
                })
            })
        };
        let (l0, r0) = (row(11), row(12));
        g.bench_function(format!("merge16_x4096/{isa}"), |b| {
            b.iter(|| {
                let mut acc = 0u32;
                for _ in 0..4096 {
                    let mut l = black_box(l0);
                    let (s, o) = kernels::merge16(isa, &mut l, &r0, 12, Quant::HalfUp);
                    acc ^= s ^ o ^ l[5][1];
                }
                black_box(acc)
            })
        });
    }
    g.finish();
}

criterion_group!(benches, kernels);
criterion_main!(benches);
