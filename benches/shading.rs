//! Shading eye rays, one thread. `cargo bench --bench shading`.
//!
//! * `shading_default_scene`: `Tracer::trace_primary` (Phong shading with shadow rays) on the
//!   embedded Red Book lit sphere, 128 x 128 pixel centres, ray by ray and in batches
//!   (`Tracer::trace_primaries`).
//! * `shading_icosphere_1.3m`: the same two on a 1.3M-triangle icosphere with vertex normals
//!   (Phong, no shadows: the batches' local-only, four-lane case), where the shading point's
//!   vertex data misses the caches.

mod common;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use glam::Vec3;
use whitted_accel::{BuildOptions, Ray};
use whitted_render::camera::CameraRays;
use whitted_scene::{Mesh, Object, Scene, Shape};
use whitted_shade::{RayStats, Tracer};

fn both(c: &mut Criterion, group: &str, tracer: &Tracer, rays: &[Ray]) {
    let mut group = c.benchmark_group(group);
    group.sample_size(10);
    group.throughput(Throughput::Elements(rays.len() as u64));
    group.bench_function("trace_primary", |b| {
        b.iter(|| {
            let mut stats = RayStats::default();
            let mut sum = 0.0f32;
            for r in rays {
                sum += tracer.trace_primary(r, &mut stats).color.x;
            }
            sum
        })
    });
    group.bench_function("trace_primaries", |b| {
        b.iter(|| {
            let mut stats = RayStats::default();
            let mut sum = 0.0f32;
            tracer.trace_primaries(rays, &mut stats, |_, s| sum += s.color.x);
            sum
        })
    });
    group.finish();
}

fn pixel_rays(scene: &Scene, n: u32) -> Vec<Ray> {
    let camera = CameraRays::new(&scene.camera, n, n);
    (0..n * n)
        .map(|i| camera.ray((i % n) as f32 + 0.5, (i / n) as f32 + 0.5))
        .collect()
}

fn shading(c: &mut Criterion) {
    let scene = whitted_scene::default_scene();
    let valid = scene.clone().validate().expect("a valid scene");
    let tracer = Tracer::new(&valid, &BuildOptions::default()).unwrap();
    both(
        c,
        "shading_default_scene",
        &tracer,
        &pixel_rays(&scene, 128),
    );

    // The lit sphere's camera, light and material on a unit icosphere of 1.3M triangles.
    let mut big = whitted_scene::default_scene();
    let (positions, indices) = common::icosphere(8);
    let normals = positions.iter().map(|p| p.normalize_or(Vec3::Z)).collect();
    let material = big.objects[0].material;
    big.objects = vec![Object {
        shape: Shape::Mesh(Mesh {
            positions,
            normals,
            indices,
            colors: Vec::new(),
            uvs: Vec::new(),
        }),
        material,
    }];
    big.lighting.shadows = false;
    let valid = big.clone().validate().expect("a valid scene");
    let tracer = Tracer::new(&valid, &BuildOptions::default()).unwrap();
    both(c, "shading_icosphere_1.3m", &tracer, &pixel_rays(&big, 256));
}

criterion_group!(benches, shading);
criterion_main!(benches);
