//! Shared inputs of the criterion benches: a deterministic icosphere and camera rays.
#![allow(dead_code)]

use glam::Vec3;
use whitted_accel::Ray;

/// A unit icosphere subdivided `level` times (20 * 4^level triangles), indexed.
pub fn icosphere(level: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut v: Vec<Vec3> = [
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
    .iter()
    .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
    .collect();
    let mut f: Vec<[u32; 3]> = vec![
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
    for _ in 0..level {
        let mut mid = std::collections::HashMap::new();
        let mut split = |a: u32, b: u32, v: &mut Vec<Vec3>| {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                v.push((v[a as usize] + v[b as usize]).normalize());
                v.len() as u32 - 1
            })
        };
        f = f
            .iter()
            .flat_map(|&[a, b, c]| {
                let ab = split(a, b, &mut v);
                let bc = split(b, c, &mut v);
                let ca = split(c, a, &mut v);
                [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
            })
            .collect();
    }
    (v, f)
}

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

/// SplitMix64 in [0, 1).
pub fn unit(state: &mut u64) -> f32 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
}

/// `n` rays from random points on a radius-3 sphere toward random points in the unit cube.
pub fn incoherent_rays(n: usize) -> Vec<Ray> {
    let mut s = 1u64;
    let mut r = || unit(&mut s) * 2.0 - 1.0;
    (0..n)
        .map(|_| {
            let o = Vec3::new(r(), r(), r()).normalize_or(Vec3::X) * 3.0;
            let t = Vec3::new(r(), r(), r());
            Ray::new(o, t - o, 0.0, f32::INFINITY)
        })
        .collect()
}
