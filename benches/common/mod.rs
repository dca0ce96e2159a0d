//! Shared inputs of the criterion benches: a deterministic icosphere, camera rays and seeded
//! random rays.
#![allow(dead_code)]

use glam::Vec3;
use whitted_accel::Ray;

#[path = "../../tests/common/icosphere.rs"]
mod icosphere;
pub use icosphere::icosphere;

/// `n x n` pinhole rays from (0, 0, 3) toward the origin, 60 degrees wide.
pub fn camera_rays(n: u32) -> Vec<Ray> {
    let eye = Vec3::new(0.0, 0.0, 3.0);
    let half = (30f32).to_radians().tan();
    let mut rays = Vec::with_capacity((n * n) as usize);
    for y in 0..n {
        for x in 0..n {
            let px = ((x as f32 + 0.5) / n as f32 * 2.0 - 1.0) * half;
            let py = (1.0 - (y as f32 + 0.5) / n as f32 * 2.0) * half;
            rays.push(Ray::new(
                eye,
                Vec3::new(px, py, -1.0).normalize(),
                0.0,
                f32::INFINITY,
            ));
        }
    }
    rays
}

#[path = "../../tests/common/rng.rs"]
mod rng;

/// `n` rays from random points on a radius-3 sphere toward random points in the unit cube.
pub fn incoherent_rays(n: usize) -> Vec<Ray> {
    let mut rng = rng::Rng::new(1);
    let mut r = || rng.range(-1.0, 1.0);
    (0..n)
        .map(|_| {
            let o = Vec3::new(r(), r(), r()).normalize_or(Vec3::X) * 3.0;
            let t = Vec3::new(r(), r(), r());
            Ray::new(o, t - o, 0.0, f32::INFINITY)
        })
        .collect()
}
