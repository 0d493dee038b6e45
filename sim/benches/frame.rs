//! Criterion benchmarks: the TRILIN row kernel and whole frames of each
//! model on seeded built-in volumes. `cargo bench -p cube3-sim`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use cube3_core::scene::{Projection, Scene, VolumeSource};
use cube3_rtl::isa::Isa;
use cube3_rtl::trilin::{Params, Trilin};
use cube3_sim::RenderOptions;
use cube3_sim::{render, Model};
use std::hint::black_box;

fn trilin_row(c: &mut Criterion) {
    let t = Trilin::new(Params {
        voxel_bits: 8,
        ..Default::default()
    })
    .unwrap();
    let n = 512;
    let mut x = 1u32;
    let mut rows: Vec<Vec<u16>> = (0..4)
        .map(|_| {
            (0..=n)
                .map(|_| {
                    x = x.wrapping_mul(1664525).wrapping_add(1013904223);
                    (x >> 24) as u16
                })
                .collect()
        })
        .collect();
    let mut out = vec![0u32; n];
    let mut g = c.benchmark_group("trilin");
    g.throughput(Throughput::Elements(n as u64));
    for isa in Isa::available() {
        g.bench_function(format!("eval_row_v8_w8_g4_512/{isa}"), |b| {
            b.iter(|| {
                t.eval_row(
                    isa, &rows[0], &rows[1], &rows[2], &rows[3], 77, 130, 9, &mut out,
                );
                black_box(&out);
            })
        });
    }
    rows[0][0] ^= 1;
    g.finish();
}

fn frames(c: &mut Criterion) {
    let mut s = Scene::builtin_default();
    s.volume = VolumeSource::Phantom {
        dims: [128, 128, 128],
        bits: 8,
    };
    s.size = [128, 128];
    let vol = s.volume.load().unwrap();
    let mut g = c.benchmark_group("frame_128");
    g.sample_size(10);
    for m in Model::ALL {
        g.bench_function(m.name(), |b| {
            b.iter(|| black_box(render(&s, &vol, m, &RenderOptions::default()).unwrap()))
        });
    }
    s.projection = Projection::Mip;
    g.bench_function("rtl-mip", |b| {
        b.iter(|| black_box(render(&s, &vol, Model::Rtl, &RenderOptions::default()).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, trilin_row, frames);
criterion_main!(benches);
