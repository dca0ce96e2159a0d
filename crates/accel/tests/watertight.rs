//! Watertightness: rays aimed exactly at vertices and edges of closed meshes never slip
//! through. Every ray below must hit; the misses are counted and must be 0.

mod common;

use common::{box_mesh, edges, icosphere, Rng};
use glam::Vec3;
use whitted_accel::{Accel, AccelBuilder, BuildOptions, BuildPreset, Layout, Ray};

fn build(p: &[Vec3], i: &[[u32; 3]], preset: BuildPreset, layout: Layout) -> Accel {
    let mut b = AccelBuilder::new();
    b.add_triangles(p, i).unwrap();
    b.build(&BuildOptions { preset, layout })
}

/// Two presets, each with both traversal layouts.
fn configs() -> Vec<(BuildPreset, Layout)> {
    [BuildPreset::FastestBuild, BuildPreset::MediumBuild]
        .into_iter()
        .flat_map(|p| [(p, Layout::Wide4), (p, Layout::Wide8)])
        .collect()
}

/// Target points: every vertex, every edge midpoint and 8 random points per edge, each with
/// its outward direction (for a mesh centred at the origin).
fn targets(p: &[Vec3], i: &[[u32; 3]], rng: &mut Rng) -> Vec<Vec3> {
    let mut t: Vec<Vec3> = p.to_vec();
    for (a, b) in edges(i) {
        let (a, b) = (p[a as usize], p[b as usize]);
        t.push((a + b) * 0.5);
        for _ in 0..8 {
            t.push(a + (b - a) * rng.f32());
        }
    }
    t
}

fn count_misses(
    accel: &Accel,
    targets: &[Vec3],
    origin_of: impl Fn(Vec3) -> Vec3,
) -> (usize, usize) {
    let mut misses = 0;
    for &t in targets {
        let o = origin_of(t);
        let ray = Ray::new(o, t - o, 0.0, f32::INFINITY);
        if accel.closest_hit(&ray).is_none() {
            misses += 1;
        }
        if !accel.occluded(&ray) {
            misses += 1;
        }
    }
    (misses, 2 * targets.len())
}

#[test]
fn icosphere_has_no_leaks() {
    let (p, i) = icosphere(3);
    let mut rng = Rng::new(99);
    let targets = targets(&p, &i, &mut rng);
    for (preset, layout) in configs() {
        let accel = build(&p, &i, preset, layout);
        let (m_in, n_in) = count_misses(&accel, &targets, |_| Vec3::ZERO);
        let (m_off, n_off) = count_misses(&accel, &targets, |t| t * -0.37);
        // From outside, along the outward direction (the origin sees all adjacent faces).
        let (m_out, n_out) = count_misses(&accel, &targets, |t| t.normalize() * 3.0);
        assert_eq!(
            (m_in, m_off, m_out),
            (0, 0, 0),
            "misses of {n_in}+{n_off}+{n_out} rays"
        );
    }
}

#[test]
fn cube_has_no_leaks() {
    let (p, i) = box_mesh(Vec3::splat(-1.0), Vec3::splat(1.0));
    let mut rng = Rng::new(5);
    let targets = targets(&p, &i, &mut rng);
    for (preset, layout) in configs() {
        let accel = build(&p, &i, preset, layout);
        let (m_in, _) = count_misses(&accel, &targets, |_| Vec3::ZERO);
        let (m_off, _) = count_misses(&accel, &targets, |t| Vec3::new(0.3, -0.2, 0.1) - t * 0.1);
        // From outside: along the outward direction of the point (the cube is convex and
        // centred, so the origin is in front of every face adjacent to the point).
        let (m_out, _) = count_misses(&accel, &targets, |t| t * 3.0);
        // Axis-parallel from outside towards edge points: the ray runs in the plane of a
        // face and hits the neighbouring face exactly on the shared edge.
        let mut m_axis = 0;
        for &t in &targets {
            for k in 0..3 {
                if t[k].abs() != 1.0 {
                    continue;
                }
                let mut d = [-0.0f32; 3];
                d[k] = -t[k];
                let d = Vec3::from(d);
                let ray = Ray {
                    origin: t - d * 4.0,
                    dir: d,
                    tmin: 0.0,
                    tmax: f32::INFINITY,
                    spawned: false,
                };
                match accel.closest_hit(&ray) {
                    Some(h) if h.t == 4.0 => {}
                    _ => m_axis += 1,
                }
                if !accel.occluded(&ray) {
                    m_axis += 1;
                }
            }
        }
        assert_eq!((m_in, m_off, m_out, m_axis), (0, 0, 0, 0));
    }
}

/// The in-plane axes of [`fan_prism`]'s caps (unit, 80 degrees apart).
fn cap_axes() -> (Vec3, Vec3) {
    (
        Vec3::new(1.0, 0.3, 0.2).normalize(),
        Vec3::new(-0.2, 1.0, 0.5).normalize(),
    )
}

/// The unit normal of [`fan_prism`]'s caps.
fn w_axis() -> Vec3 {
    let (u, v) = cap_axes();
    u.cross(v).normalize()
}

/// A closed, flat prism whose caps are fan-triangulated polygons, as NFF and OBJ files
/// triangulate polygons: long slivers, which the build splits into several boxes each (the
/// SPD gears are made of such fans). The caps lie in planes tilted against every axis, so
/// the slivers' boxes are mostly empty.
fn fan_prism(n: usize) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let (u, v) = cap_axes();
    let w = w_axis() * 0.1;
    let mut p = Vec::new();
    for side in [-1.0f32, 1.0] {
        for k in 0..n {
            let a = std::f32::consts::TAU * k as f32 / n as f32;
            p.push(u * a.cos() + v * a.sin() + w * side);
        }
    }
    let n32 = n as u32;
    let mut i = Vec::new();
    for k in 1..n32 - 1 {
        i.push([0, k + 1, k]);
        i.push([n32, n32 + k, n32 + k + 1]);
    }
    for k in 0..n32 {
        let k1 = (k + 1) % n32;
        i.push([k, k1, n32 + k1]);
        i.push([k, n32 + k1, n32 + k]);
    }
    (p, i)
}

#[test]
fn fan_triangulated_slivers_have_no_leaks() {
    let (p, i) = fan_prism(200);
    let mut rng = Rng::new(31);
    let targets = targets(&p, &i, &mut rng);
    // Points inside the slivers too, not only on their edges.
    let mut targets = targets;
    for tri in &i {
        let [a, b, c] = tri.map(|k| p[k as usize]);
        let (x, y) = (rng.f32(), rng.f32());
        let (x, y) = if x + y > 1.0 {
            (1.0 - x, 1.0 - y)
        } else {
            (x, y)
        };
        targets.push(a + (b - a) * x + (c - a) * y);
    }
    for (preset, layout) in configs() {
        let accel = build(&p, &i, preset, layout);
        let (m_in, n_in) = count_misses(&accel, &targets, |_| Vec3::ZERO);
        let (m_off, n_off) = count_misses(&accel, &targets, |t| t * -0.37);
        // From outside, above one cap, toward the cap's points away from the rim (a ray
        // toward a rim point that rounded outward could pass beside the thin prism).
        let normal = w_axis();
        let inner: Vec<Vec3> = targets
            .iter()
            .copied()
            .filter(|t| (*t - normal * t.dot(normal)).length() < 0.85)
            .collect();
        let (m_out, n_out) = count_misses(&accel, &inner, |t| t * 1.5 + Vec3::new(0.1, -0.3, 2.0));
        assert_eq!(
            (m_in, m_off, m_out),
            (0, 0, 0),
            "misses of {n_in}+{n_off}+{n_out} rays"
        );
    }
}
