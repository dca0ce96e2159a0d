//! BVH build time per obvhs preset, on an 81,920-triangle icosphere.
//! `cargo bench --bench build`.

mod common;

use criterion::{criterion_group, criterion_main, Criterion};
use whitted_accel::{AccelBuilder, BuildOptions, BuildPreset};

fn build(c: &mut Criterion) {
    let (positions, indices) = common::icosphere(6);
    let mut group = c.benchmark_group("build_icosphere_81920");
    group.sample_size(10);
    for preset in BuildPreset::ALL {
        group.bench_function(preset.name(), |b| {
            b.iter_batched(
                || {
                    let mut builder = AccelBuilder::new();
                    builder.add_triangles(&positions, &indices).unwrap();
                    builder
                },
                |builder| {
                    builder.build(&BuildOptions {
                        preset,
                        ..Default::default()
                    })
                },
                criterion::BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, build);
criterion_main!(benches);
