//! `Tracer::trace_primary` (Phong shading with shadow rays) on the embedded Red Book lit sphere
//! scene, 128 x 128 pixel centres, one thread. `cargo bench --bench shading`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use whitted_accel::BuildOptions;
use whitted_render::camera::CameraRays;
use whitted_shade::{RayStats, Tracer};

fn shading(c: &mut Criterion) {
    let scene = whitted_scene::default_scene();
    let tracer = Tracer::new(&scene, &BuildOptions::default()).unwrap();
    let n = 128u32;
    let camera = CameraRays::new(&scene.camera, n, n);
    let rays: Vec<_> = (0..n * n)
        .map(|i| camera.ray((i % n) as f32 + 0.5, (i / n) as f32 + 0.5))
        .collect();
    let mut group = c.benchmark_group("shading_default_scene");
    group.sample_size(10);
    group.throughput(Throughput::Elements(rays.len() as u64));
    group.bench_function("trace_primary_128x128", |b| {
        b.iter(|| {
            let mut stats = RayStats::default();
            let mut sum = 0.0f32;
            for r in &rays {
                sum += tracer.trace_primary(r, &mut stats).color.x;
            }
            sum
        })
    });
    group.finish();
}

criterion_group!(benches, shading);
criterion_main!(benches);
