//! Single-thread traversal: closest hit and occlusion, coherent (camera) and incoherent
//! (random) rays, on an 81,920-triangle icosphere. `cargo bench --bench traversal`.

mod common;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use whitted_accel::{AccelBuilder, BuildOptions};

fn traversal(c: &mut Criterion) {
    let (positions, indices) = common::icosphere(6);
    let mut builder = AccelBuilder::new();
    builder.add_triangles(&positions, &indices).unwrap();
    let accel = builder.build(&BuildOptions::default());
    let sets = [
        ("coherent", common::camera_rays(128)),
        ("incoherent", common::incoherent_rays(16_384)),
    ];
    let mut group = c.benchmark_group("traversal_icosphere_81920");
    group.sample_size(10);
    for (name, rays) in &sets {
        group.throughput(Throughput::Elements(rays.len() as u64));
        group.bench_function(format!("closest_{name}"), |b| {
            b.iter(|| {
                rays.iter()
                    .filter(|r| accel.closest_hit(r).is_some())
                    .count()
            })
        });
        group.bench_function(format!("occluded_{name}"), |b| {
            b.iter(|| rays.iter().filter(|r| accel.occluded(r)).count())
        });
    }
    group.finish();
}

criterion_group!(benches, traversal);
criterion_main!(benches);
