//! Speed measurement (ignored test): our Bvh2 traversal vs obvhs's CwBvh traversal with the
//! same watertight triangle test in its closure. Run with
//! `cargo test --release -p whitted-accel --lib bench -- --ignored --nocapture`.

use std::time::{Duration, Instant};

use glam::{Vec3, Vec3A};
use obvhs::{aabb::Aabb, cwbvh::builder::build_cwbvh, ray::RayHit, BvhBuildParams};

use crate::{ray::PreparedRay, triangle::Triangle, AccelBuilder, BuildOptions, Ray};

fn icosphere(level: u32) -> Vec<[Vec3; 3]> {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let v = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .map(|(x, y, z)| Vec3::new(x, y, z).normalize());
    let f = [
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    let mut tris: Vec<[Vec3; 3]> = f.iter().map(|t| t.map(|i: usize| v[i])).collect();
    for _ in 0..level {
        tris = tris
            .iter()
            .flat_map(|&[a, b, c]| {
                let (ab, bc, ca) = (
                    (a + b).normalize(),
                    (b + c).normalize(),
                    (c + a).normalize(),
                );
                [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
            })
            .collect();
    }
    tris
}

fn rate(n: usize, d: Duration) -> f64 {
    n as f64 / d.as_secs_f64() / 1e6
}

#[test]
#[ignore]
fn bench_traversal() {
    let tris = icosphere(6); // 81,920 triangles
    let mut b = AccelBuilder::new();
    let positions: Vec<Vec3> = tris.iter().flatten().copied().collect();
    let indices: Vec<[u32; 3]> = (0..tris.len() as u32)
        .map(|i| [3 * i, 3 * i + 1, 3 * i + 2])
        .collect();
    b.add_triangles(&positions, &indices).unwrap();
    let t0 = Instant::now();
    let accel = b.build(&BuildOptions::default());
    let build = t0.elapsed();

    // Camera rays: 512x512 pinhole at z = 3 looking at the sphere; random rays: from random
    // points on a radius-3 sphere towards random points in the unit cube.
    let mut camera = Vec::new();
    for y in 0..512 {
        for x in 0..512 {
            let d = Vec3::new(
                (x as f32 + 0.5) / 256.0 - 1.0,
                (y as f32 + 0.5) / 256.0 - 1.0,
                -2.0,
            );
            camera.push(Ray::new(Vec3::new(0.0, 0.0, 3.0), d, 0.0, f32::INFINITY));
        }
    }
    let mut rng = crate::test_rng::Rng::new(1);
    let mut r = || rng.range(-1.0, 1.0);
    let random: Vec<Ray> = (0..262_144)
        .map(|_| {
            let o = Vec3::new(r(), r(), r()).normalize_or(Vec3::X) * 3.0;
            let t = Vec3::new(r(), r(), r());
            Ray::new(o, t - o, 0.0, f32::INFINITY)
        })
        .collect();

    // CwBvh over the same (un-reordered) triangles, our watertight test in the closure.
    let prims: Vec<Triangle> = tris.iter().map(|&v| Triangle { v }).collect();
    let aabbs: Vec<Aabb> = prims
        .iter()
        .map(|t| {
            let (lo, hi) = t.bounds();
            Aabb::new(lo.into(), hi.into())
        })
        .collect();
    let cw = build_cwbvh(
        &aabbs,
        BvhBuildParams::medium_build(),
        &mut Duration::default(),
    );
    let cw_prims: Vec<Triangle> = cw
        .primitive_indices
        .iter()
        .map(|&i| prims[i as usize])
        .collect();
    let cw_closest = |ray: &Ray| -> Option<f32> {
        let p = PreparedRay::new(ray)?;
        let o = obvhs::ray::Ray::new(Vec3A::from(p.origin), Vec3A::from(p.dir), p.tmin, p.tmax);
        let mut hit = RayHit::none();
        cw.ray_traverse(o, &mut hit, |r, id| {
            cw_prims[id]
                .intersect(&p, r.tmax)
                .map_or(f32::INFINITY, |h| h.t)
        })
        .then_some(hit.t)
    };
    let cw_occluded = |ray: &Ray| -> bool {
        let Some(p) = PreparedRay::new(ray) else {
            return false;
        };
        let o = obvhs::ray::Ray::new(Vec3A::from(p.origin), Vec3A::from(p.dir), p.tmin, p.tmax);
        !cw.ray_traverse_miss(o, |r, id| {
            cw_prims[id]
                .intersect(&p, r.tmax)
                .map_or(f32::INFINITY, |h| h.t)
        })
    };

    println!(
        "81,920-triangle icosphere, medium_build; build {build:?}; {:?}",
        accel.stats()
    );
    for (name, rays) in [("camera", &camera), ("random", &random)] {
        for round in 0..2 {
            let t = Instant::now();
            let ours = rays
                .iter()
                .filter(|r| accel.closest_hit(r).is_some())
                .count();
            let ours_t = t.elapsed();
            let t = Instant::now();
            let theirs = rays.iter().filter(|r| cw_closest(r).is_some()).count();
            let cw_t = t.elapsed();
            let t = Instant::now();
            let ours_occ = rays.iter().filter(|r| accel.occluded(r)).count();
            let ours_occ_t = t.elapsed();
            let t = Instant::now();
            let cw_occ = rays.iter().filter(|r| cw_occluded(r)).count();
            let cw_occ_t = t.elapsed();
            if round == 1 {
                println!(
                    "{name}: closest ours {:.2} Mrays/s ({ours} hits), cwbvh {:.2} ({theirs}); occluded ours {:.2} ({ours_occ}), cwbvh {:.2} ({cw_occ})",
                    rate(rays.len(), ours_t),
                    rate(rays.len(), cw_t),
                    rate(rays.len(), ours_occ_t),
                    rate(rays.len(), cw_occ_t)
                );
            }
        }
    }
}
