//! Tiny distances (below obvhs's 1e-4 epsilon), tiny scenes, and the [tmin, tmax] interval.

mod common;

use glam::Vec3;
use whitted_accel::{AccelBuilder, BuildOptions, Ray};

const INF: f32 = f32::INFINITY;

#[test]
fn triangle_at_distance_1e6_is_found() {
    let mut b = AccelBuilder::new();
    b.add_triangles(
        &[
            Vec3::new(-1.0, -1.0, 1e-6),
            Vec3::new(1.0, -1.0, 1e-6),
            Vec3::new(0.0, 1.0, 1e-6),
        ],
        &[[0, 1, 2]],
    )
    .unwrap();
    let accel = b.build(&BuildOptions::default());
    let ray = Ray::new(Vec3::ZERO, Vec3::Z, 0.0, INF);
    let hit = accel.closest_hit(&ray).expect("hit at 1e-6");
    assert_eq!(hit.t, 1e-6);
    assert!(accel.occluded(&ray));
    // Sphere of radius 1e-7 at distance 1e-6.
    let mut b = AccelBuilder::new();
    b.add_sphere(Vec3::new(0.0, 0.0, 1e-6), 1e-7).unwrap();
    let accel = b.build(&BuildOptions::default());
    let hit = accel.closest_hit(&ray).expect("sphere hit at 9e-7");
    assert!(((hit.t - 9e-7) / 9e-7).abs() < 1e-5, "t={}", hit.t);
    assert!(accel.occluded(&ray));
}

#[test]
fn scene_scaled_by_1e5_matches_unit_scene() {
    let s = 1e-5f32;
    let mut rng = common::Rng::new(11);
    let mut b = AccelBuilder::new();
    let (p, i) = common::box_mesh(Vec3::splat(-s), Vec3::splat(s));
    b.add_triangles(&p, &i).unwrap();
    b.add_sphere(Vec3::new(3.0 * s, 0.0, 0.0), 0.5 * s).unwrap();
    let accel = b.build(&BuildOptions::default());
    let mut hits = 0;
    for _ in 0..2000 {
        let o = rng.vec3(-5.0 * s, 5.0 * s);
        if o.abs().max_element() <= 1.01 * s {
            continue; // origins inside the box are covered below
        }
        let target = rng.vec3(-s, s);
        let d = (target - o).normalize();
        let ray = Ray::new(o, d, 0.0, INF);
        // Aimed at a point inside the box: must hit something no later than the box entry.
        let h = accel
            .closest_hit(&ray)
            .expect("ray aimed into the box missed");
        hits += 1;
        assert!(h.t <= (target - o).length() * 1.0001);
        assert!(accel.occluded(&ray));
        // A ray from inside the box always exits at the closed-form distance.
        let inner = Ray::new(target, d, 0.0, INF);
        let h = accel.closest_hit(&inner).unwrap();
        let t_ref = (0..3)
            .map(|k| {
                let (o, d) = (target[k] as f64, d[k] as f64);
                if d > 0.0 {
                    (s as f64 - o) / d
                } else if d < 0.0 {
                    (-s as f64 - o) / d
                } else {
                    f64::INFINITY
                }
            })
            .fold(f64::INFINITY, f64::min);
        // Absolute error of a few ulps of the scene's coordinates, not of t.
        assert!(
            (h.t as f64 - t_ref).abs() < 1e-6 * s as f64 + 1e-5 * t_ref,
            "t={} ref={t_ref}",
            h.t
        );
    }
    assert!(hits > 1900);
}

#[test]
fn tmin_tmax_are_respected() {
    let mut b = AccelBuilder::new();
    // Two parallel triangles at z = -2 and z = -4, a sphere around z = -8.
    let tri = |z: f32| {
        [
            Vec3::new(-1.0, -1.0, z),
            Vec3::new(1.0, -1.0, z),
            Vec3::new(0.0, 1.0, z),
        ]
    };
    let near = b.add_triangles(&tri(-2.0), &[[0, 1, 2]]).unwrap();
    let far = b.add_triangles(&tri(-4.0), &[[0, 1, 2]]).unwrap();
    let ball = b.add_sphere(Vec3::new(0.0, 0.0, -8.0), 1.0).unwrap();
    let accel = b.build(&BuildOptions::default());
    let o = Vec3::ZERO;
    let d = -Vec3::Z;
    let q = |tmin, tmax| {
        accel
            .closest_hit(&Ray::new(o, d, tmin, tmax))
            .map(|h| (h.geom, h.t))
    };
    assert_eq!(q(0.0, INF), Some((near, 2.0)));
    assert_eq!(q(2.0, INF), Some((near, 2.0)), "tmin is inclusive");
    assert_eq!(q(2.0001, INF), Some((far, 4.0)));
    assert_eq!(q(0.0, 1.9999), None);
    assert_eq!(q(0.0, 2.0), Some((near, 2.0)), "tmax is inclusive");
    assert_eq!(q(4.5, INF), Some((ball, 7.0)));
    assert_eq!(
        q(7.5, INF),
        Some((ball, 9.0)),
        "far root when the near one is before tmin"
    );
    assert_eq!(q(9.5, INF), None);
    assert_eq!(q(4.5, 6.9), None);
    assert!(!accel.occluded(&Ray::new(o, d, 0.0, 1.9999)));
    assert!(!accel.occluded(&Ray::new(o, d, 4.0001, 6.9999)));
    assert!(!accel.occluded(&Ray::new(o, d, 9.0001, INF)));
    assert!(accel.occluded(&Ray::new(o, d, 8.5, 9.0)));
    // A scaled direction: t is in units of dir.
    let h = accel.closest_hit(&Ray::new(o, d * 4.0, 0.0, INF)).unwrap();
    assert_eq!(h.t, 0.5);
}
