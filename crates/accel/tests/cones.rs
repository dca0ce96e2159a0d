//! Open cones and cylinders: closed forms, the f64 implicit-surface reference of
//! `common::ref_cone`, axis-parallel and generator-parallel (linear) rays, far from the
//! origin, and input validation.

mod common;

use common::{ref_cone_gradient, ref_cone_verdict, Rng};
use glam::{DVec3, Vec3};
use whitted_accel::{Accel, AccelBuilder, AccelError, BuildOptions, GeomId, Hit, Ray};

fn one_cone(base: Vec3, r0: f32, apex: Vec3, r1: f32) -> Accel {
    let mut b = AccelBuilder::new();
    assert_eq!(b.add_cone(base, r0, apex, r1), Ok(GeomId(0)));
    b.build(&BuildOptions::default())
}

fn hit(accel: &Accel, o: Vec3, d: Vec3) -> Option<Hit> {
    let ray = Ray::new(o, d, 0.0, f32::INFINITY);
    let h = accel.closest_hit(&ray);
    assert_eq!(
        accel.occluded(&ray),
        h.is_some(),
        "occluded disagrees, {ray:?}"
    );
    h
}

fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
    (a - b).abs().max_element() <= tol
}

/// A cylinder along z of radius 2 from z = 0 to z = 3.
fn cylinder() -> Accel {
    one_cone(Vec3::ZERO, 2.0, Vec3::new(0.0, 0.0, 3.0), 2.0)
}

#[test]
fn cylinder_from_outside() {
    let c = cylinder();
    let h = hit(&c, Vec3::new(10.0, 0.0, 1.0), -Vec3::X).unwrap();
    assert_eq!(
        (h.geom, h.prim, h.t, h.ng, h.v),
        (GeomId(0), 0, 8.0, Vec3::X, 0.0)
    );
    assert!((h.u - 1.0 / 3.0).abs() < 1e-6);
    // Off-centre: x^2 + 1 = 4 at x = sqrt(3), normal (sqrt 3, 1, 0) / 2, angle 30 degrees.
    let h = hit(&c, Vec3::new(10.0, 1.0, 2.5), -Vec3::X).unwrap();
    let s3 = 3f32.sqrt();
    assert!((h.t - (10.0 - s3)).abs() < 1e-5, "{}", h.t);
    assert!(close(h.ng, Vec3::new(s3 / 2.0, 0.5, 0.0), 1e-6), "{}", h.ng);
    assert!((h.v - 1.0 / 12.0).abs() < 1e-6 && (h.u - 2.5 / 3.0).abs() < 1e-6);
    // From -x: angle pi, v = 1/2.
    let h = hit(&c, Vec3::new(-10.0, 0.0, 0.5), Vec3::X).unwrap();
    assert_eq!((h.t, h.ng, h.v), (8.0, -Vec3::X, 0.5));
    // Facing is the caller's business: dot(dir, ng) < 0 from outside.
    assert!(Vec3::X.dot(h.ng) < 0.0);
}

#[test]
fn cylinder_from_inside_normal_stays_outward() {
    let c = cylinder();
    let h = hit(&c, Vec3::new(0.0, 0.0, 1.0), Vec3::Y).unwrap();
    assert_eq!((h.t, h.ng, h.v), (2.0, Vec3::Y, 0.25));
    assert!(Vec3::Y.dot(h.ng) > 0.0);
    // -y: v = 3/4 (v stays in [0, 1)).
    let h = hit(&c, Vec3::new(0.0, 0.0, 1.0), -Vec3::Y * 4.0).unwrap();
    assert_eq!((h.t, h.ng, h.v), (0.5, -Vec3::Y, 0.75));
}

#[test]
fn cylinder_misses() {
    let c = cylinder();
    // Along the axis, from below, from inside and from above: no caps, nothing to hit.
    for o in [-5.0, 1.0, 10.0] {
        for d in [Vec3::Z, -Vec3::Z] {
            assert!(hit(&c, Vec3::new(0.0, 0.0, o), d).is_none());
            // Parallel to the axis inside, and in the surface itself (reported as no hit).
            assert!(hit(&c, Vec3::new(1.5, 0.3, o), d).is_none());
            assert!(hit(&c, Vec3::new(2.0, 0.0, o), d).is_none());
        }
    }
    // Above and below the open ends.
    assert!(hit(&c, Vec3::new(10.0, 0.0, 4.0), -Vec3::X).is_none());
    assert!(hit(&c, Vec3::new(10.0, 0.0, -0.5), -Vec3::X).is_none());
    // Beside it.
    assert!(hit(&c, Vec3::new(10.0, 2.5, 1.0), -Vec3::X).is_none());
    // Pointing away.
    assert!(hit(&c, Vec3::new(10.0, 0.0, 1.0), Vec3::X).is_none());
}

#[test]
fn cylinder_through_the_open_top_hits_the_inside() {
    let c = cylinder();
    // From (0, 0, 4) along (1, 0, -1): crosses z = 3 at x = 1 (inside the rim), then the
    // wall x = 2 at t = 2, z = 2. The normal is outward, so dot(dir, ng) > 0: a back face.
    let d = Vec3::new(1.0, 0.0, -1.0);
    let h = hit(&c, Vec3::new(0.0, 0.0, 4.0), d).unwrap();
    assert_eq!((h.t, h.ng, h.v), (2.0, Vec3::X, 0.0));
    assert!((h.u - 2.0 / 3.0).abs() < 1e-6);
    assert!(d.dot(h.ng) > 0.0);
    // Same from below through the open bottom, with tmin past the first wall crossing of
    // a ray from outside: the far (inside) root is reported.
    let ray = Ray::new(Vec3::new(-10.0, 0.0, 1.0), Vec3::X, 9.0, f32::INFINITY);
    let h = c.closest_hit(&ray).unwrap();
    assert_eq!((h.t, h.ng), (12.0, Vec3::X));
    assert!(c.occluded(&ray));
    assert!(!c.occluded(&Ray::new(ray.origin, ray.dir, 9.0, 11.9)));
}

/// Frustum radius 1 at z = 0 to radius 0.5 at z = 2: r(z) = 1 - z / 4.
#[test]
fn frustum_axis_parallel_rays_with_negative_zero() {
    let c = one_cone(Vec3::ZERO, 1.0, Vec3::new(0.0, 0.0, 2.0), 0.5);
    let n = Vec3::new(1.0, 0.0, 0.25).normalize();
    // Struct literals keep -0.0 (Ray::new would normalise it): the queries must cope.
    for d in [Vec3::new(-1.0, -0.0, -0.0), Vec3::new(-1.0, 0.0, 0.0)] {
        let ray = Ray {
            origin: Vec3::new(5.0, 0.0, 1.0),
            dir: d,
            tmin: 0.0,
            tmax: f32::INFINITY,
            spawned: false,
        };
        let h = c.closest_hit(&ray).unwrap();
        assert_eq!(h.t, 4.25);
        assert!(close(h.ng, n, 1e-6), "{}", h.ng);
        assert!(c.occluded(&ray));
    }
    // Along +-y and -z / +z with zero components of both signs.
    let ray = Ray {
        origin: Vec3::new(0.0, -5.0, 0.4),
        dir: Vec3::new(-0.0, 1.0, -0.0),
        tmin: 0.0,
        tmax: f32::INFINITY,
        spawned: false,
    };
    let h = c.closest_hit(&ray).unwrap();
    assert!((h.t - 4.1).abs() < 1e-6, "{}", h.t);
    assert!(close(h.ng, Vec3::new(0.0, -1.0, 0.25).normalize(), 1e-6));
    assert!((h.v - 0.75).abs() < 1e-6);
    // Parallel to the axis at radius 0.75: the surface is at z = 1.
    for (o, d, t) in [
        (Vec3::new(0.75, 0.0, -1.0), Vec3::new(-0.0, -0.0, 1.0), 2.0),
        (Vec3::new(0.75, 0.0, 3.0), Vec3::new(-0.0, 0.0, -1.0), 2.0),
        (Vec3::new(0.0, 0.75, -2.0), Vec3::new(0.0, -0.0, 2.0), 1.5),
    ] {
        let ray = Ray {
            origin: o,
            dir: d,
            tmin: 0.0,
            tmax: f32::INFINITY,
            spawned: false,
        };
        let h = c.closest_hit(&ray).unwrap();
        assert_eq!(h.t, t, "{ray:?}");
        assert!((h.u - 0.5).abs() < 1e-6);
        assert!(c.occluded(&ray));
    }
    // Parallel to the axis but inside the top radius, or outside the base radius: misses.
    for x in [0.3, 1.2] {
        assert!(hit(&c, Vec3::new(x, 0.0, -1.0), Vec3::Z).is_none());
        assert!(hit(&c, Vec3::new(x, 0.0, 3.0), -Vec3::Z).is_none());
    }
}

/// Cone radius 1 at z = 0 to a point at z = 2: `|x| = 1 - z / 2` in the xz plane, with
/// generator directions (-1, 0, 2) and (1, 0, 2). Rays parallel to a generator make the
/// quadratic coefficient exactly 0: a linear equation.
#[test]
fn rays_parallel_to_a_generator_linear_case() {
    let c = one_cone(Vec3::ZERO, 1.0, Vec3::new(0.0, 0.0, 2.0), 0.0);
    // From the base centre along (-1, 0, 2): |x| = t = 1 - t at t = 1/2.
    let cases = [
        (
            Vec3::ZERO,
            Vec3::new(-1.0, 0.0, 2.0),
            0.5,
            Vec3::new(-0.5, 0.0, 1.0),
        ),
        (
            Vec3::ZERO,
            Vec3::new(1.0, 0.0, 2.0),
            0.5,
            Vec3::new(0.5, 0.0, 1.0),
        ),
        // From (0.5, 0, 0) along (-1, 0, 2): t - 0.5 = 1 - t at t = 3/4.
        (
            Vec3::new(0.5, 0.0, 0.0),
            Vec3::new(-1.0, 0.0, 2.0),
            0.75,
            Vec3::new(-0.25, 0.0, 1.5),
        ),
        // Off the generator's plane: t^2 + 0.09 = (1 - t)^2 at t = 0.455.
        (
            Vec3::new(0.0, 0.3, 0.0),
            Vec3::new(-1.0, 0.0, 2.0),
            0.455,
            Vec3::new(-0.455, 0.3, 0.91),
        ),
        // From below the base, entering through the open base: z = -1 + 2t, x = 0.2 - t.
        // |x| = t - 0.2 = 1 - z / 2 = 1.5 - t at t = 0.85.
        (
            Vec3::new(0.2, 0.0, -1.0),
            Vec3::new(-1.0, 0.0, 2.0),
            0.85,
            Vec3::new(-0.65, 0.0, 0.7),
        ),
    ];
    for (o, d, t, p) in cases {
        let h = hit(&c, o, d).unwrap_or_else(|| panic!("missed from {o} along {d}"));
        assert!((h.t - t).abs() < 1e-6, "t {} vs {t}", h.t);
        let r = (p.x * p.x + p.y * p.y).sqrt();
        let n = Vec3::new(p.x / r, p.y / r, 0.5).normalize();
        assert!(close(h.ng, n, 1e-5), "{} vs {n}", h.ng);
        assert!((h.u - p.z / 2.0).abs() < 1e-6);
    }
    // Outside, parallel to the far generator: x = -2 - t, |x| = 2 + t = 1.5 - t at t < 0.
    assert!(hit(&c, Vec3::new(-2.0, 0.0, -1.0), Vec3::new(-1.0, 0.0, 2.0)).is_none());
    // In the generator line itself (the surface): no hit is a legitimate answer, but it
    // must not be NaN garbage: either none or a point on the line.
    if let Some(h) = hit(&c, Vec3::new(1.0, 0.0, 0.0), Vec3::new(-1.0, 0.0, 2.0)) {
        assert!(h.t.is_finite() && (0.0..=1.0).contains(&h.u));
    }
}

/// Runs `rays` against one cone and the f64 reference; returns (clear hits, clear misses,
/// too close to call). `world_tol`: compare t as a world-space distance (far from origin).
fn check_against_reference(
    cone: (Vec3, f32, Vec3, f32),
    rays: impl Iterator<Item = Ray>,
    band: f64,
    world_tol: Option<f64>,
) -> (usize, usize, usize) {
    let accel = one_cone(cone.0, cone.1, cone.2, cone.3);
    let (mut hits, mut misses, mut unsure) = (0, 0, 0);
    for ray in rays {
        let got = accel.closest_hit(&ray);
        assert_eq!(accel.occluded(&ray), got.is_some(), "{ray:?}");
        match ref_cone_verdict(ray.origin, ray.dir, cone, ray.tmin, ray.tmax, band) {
            None => unsure += 1,
            Some(None) => {
                assert!(got.is_none(), "f64 says miss, got {got:?} for {ray:?}");
                misses += 1;
            }
            Some(Some(r)) => {
                let h = got.unwrap_or_else(|| panic!("f64 says hit at {r:?}, {ray:?}"));
                let t = h.t as f64;
                match world_tol {
                    Some(tol) => {
                        let err = (t - r.t).abs() * ray.dir.as_dvec3().length();
                        assert!(err < tol, "t {t} vs {} (world error {err}), {ray:?}", r.t);
                    }
                    None => assert!(
                        (t - r.t).abs() <= 1e-4 * r.t.abs().max(1e-2),
                        "t {t} vs {}, {ray:?}",
                        r.t
                    ),
                }
                let ng = h.ng.as_dvec3();
                assert!((ng.length() - 1.0).abs() < 1e-6);
                // Far away the f32 t quantises the point (below), so compare with the
                // gradient at the reported point itself. So too where the point's own
                // rounding could turn the exact normal by more than 1e-5: near the apex the
                // radial direction turns by (point error) / (local radius).
                let p = ray.origin.as_dvec3() + t * ray.dir.as_dvec3();
                let point_err = (t - r.t).abs() * ray.dir.as_dvec3().length();
                let local_r = (cone.1 as f64 + (cone.3 as f64 - cone.1 as f64) * r.z_frac).abs();
                let nref = if world_tol.is_some() || point_err > 1e-5 * local_r {
                    ref_cone_gradient(p, cone.0, cone.1, cone.2, cone.3)
                } else {
                    r.normal
                };
                let ntol = if world_tol.is_some() { 1e-3 } else { 1e-4 };
                assert!(
                    (ng - nref).length() < ntol,
                    "ng {ng} vs {nref} at u {}, {ray:?}",
                    h.u
                );
                // Far away, t in f32 (spacing ~6e-8 at t ~ 1) quantises the hit point along a
                // 1e5-long direction to ~0.006 world units: u inherits that.
                let h_len = (cone.2 - cone.0).as_dvec3().length();
                let utol = world_tol.map_or(1e-4, |w| w / h_len);
                let du = (h.u as f64 - r.z_frac).abs();
                assert!(du < utol, "u {} vs {}", h.u, r.z_frac);
                assert!((0.0..1.0).contains(&h.v));
                let dv = (h.v as f64 - r.v).abs();
                let vtol = if world_tol.is_some() { 1e-2 } else { 1e-4 };
                assert!(dv.min(1.0 - dv) < vtol, "v {} vs {}", h.v, r.v);
                hits += 1;
            }
        }
    }
    (hits, misses, unsure)
}

#[test]
fn rotated_cone_agrees_with_f64_implicit_surface() {
    let mut rng = Rng::new(77);
    for _ in 0..20 {
        let axis = rng.unit();
        let base = rng.vec3(-3.0, 3.0);
        let apex = base + 2.0 * axis;
        let mid = base + axis;
        let rays: Vec<Ray> = (0..2000)
            .map(|i| {
                // Half aimed through the cone's neighbourhood, half from inside.
                let o = if i % 2 == 0 {
                    mid + rng.unit() * rng.range(2.0, 6.0)
                } else {
                    mid + rng.unit() * rng.range(0.0, 0.8)
                };
                let target = mid + rng.vec3(-1.5, 1.5);
                Ray::new(o, (target - o) * rng.range(0.5, 2.0), 0.0, f32::INFINITY)
            })
            .collect();
        let (hits, misses, unsure) =
            check_against_reference((base, 1.0, apex, 0.0), rays.into_iter(), 1e-4, None);
        assert!(hits > 800 && misses > 100, "hits {hits} misses {misses}");
        assert!(unsure < 40, "unsure {unsure}");
    }
}

#[test]
fn rotated_frustum_and_cylinder_agree_with_f64() {
    let mut rng = Rng::new(78);
    for i in 0..20 {
        let axis = rng.unit() * rng.range(0.5, 4.0);
        let base = rng.vec3(-3.0, 3.0);
        let (r0, r1) = match i % 3 {
            0 => (1.0, 0.5),
            1 => (0.7, 0.7),
            _ => (0.2, 1.3),
        };
        let mid = base + 0.5 * axis;
        let rays: Vec<Ray> = (0..2000)
            .map(|_| {
                let o = mid + rng.unit() * rng.range(0.0, 6.0);
                let target = mid + rng.vec3(-1.5, 1.5);
                Ray::new(o, target - o, 0.0, f32::INFINITY)
            })
            .collect();
        let (hits, misses, unsure) =
            check_against_reference((base, r0, base + axis, r1), rays.into_iter(), 1e-4, None);
        assert!(hits > 300 && misses > 100, "hits {hits} misses {misses}");
        assert!(unsure < 40, "unsure {unsure}");
    }
}

#[test]
fn far_from_origin_matches_f64() {
    let mut rng = Rng::new(79);
    for i in 0..200 {
        let center = rng.unit() * 1e5;
        let axis = rng.unit();
        let (r0, r1) = if i % 2 == 0 { (1.0, 0.0) } else { (1.0, 0.5) };
        let base = center - axis;
        let apex = center + axis;
        let mut far = Rng::new(i);
        // From the world origin (t ~ 1, world distance 1e5) and from nearby origins.
        let rays = (0..40).map(move |k| {
            let target = center + far.vec3(-0.8, 0.8);
            let o = if k % 2 == 0 {
                Vec3::ZERO
            } else {
                center + far.unit() * far.range(2.0, 10.0)
            };
            Ray::new(o, target - o, 0.0, f32::INFINITY)
        });
        // f32 spacing at 1e5 is 0.0078 (the inputs themselves are that coarse); the
        // textbook quadratic in f32 is off by tens of units here, or misses.
        let (hits, _, _) = check_against_reference((base, r0, apex, r1), rays, 1e-3, Some(0.05));
        assert!(hits > 5, "hits {hits}");
    }
}

#[test]
fn invalid_cones_are_rejected_and_add_nothing() {
    let mut b = AccelBuilder::new();
    let (o, z) = (Vec3::ZERO, Vec3::Z);
    let radii =
        |e: Result<GeomId, AccelError>| matches!(e, Err(AccelError::InvalidConeRadii { .. }));
    let axis = |e: Result<GeomId, AccelError>| matches!(e, Err(AccelError::InvalidConeAxis { .. }));
    assert!(radii(b.add_cone(o, 0.0, z, 0.0)));
    assert!(radii(b.add_cone(o, -0.0, z, 0.0)));
    assert!(radii(b.add_cone(o, -1.0, z, 1.0)));
    assert!(radii(b.add_cone(o, 1.0, z, -0.5)));
    assert!(radii(b.add_cone(o, f32::NAN, z, 1.0)));
    assert!(radii(b.add_cone(o, 1.0, z, f32::NAN)));
    assert!(radii(b.add_cone(o, f32::INFINITY, z, 1.0)));
    assert!(axis(b.add_cone(o, 1.0, o, 0.0)));
    assert!(axis(b.add_cone(z, 1.0, z, 1.0)));
    assert!(axis(b.add_cone(Vec3::new(f32::NAN, 0.0, 0.0), 1.0, z, 0.0)));
    assert!(axis(b.add_cone(
        o,
        1.0,
        Vec3::new(0.0, f32::INFINITY, 0.0),
        0.0
    )));
    // Too long to measure in f32, too steep for a finite slope.
    assert!(axis(b.add_cone(
        Vec3::splat(-3e38),
        1.0,
        Vec3::splat(3e38),
        0.0
    )));
    assert!(axis(b.add_cone(o, 1e30, Vec3::new(0.0, 0.0, 1e-30), 0.0)));
    let e = b.add_cone(o, 0.0, z, 0.0).unwrap_err();
    assert!(e.to_string().contains("cone radii"), "{e}");
    let e = b.add_cone(o, 1.0, o, 0.0).unwrap_err();
    assert!(e.to_string().contains("distinct"), "{e}");
    // Nothing was added: the next id is 0, and one radius 0 (a pointed cone) is fine,
    // at either end.
    assert_eq!(b.add_cone(o, 0.0, z, 1.0), Ok(GeomId(0)));
    assert_eq!(b.add_cone(o, 1.0, z, 0.0), Ok(GeomId(1)));
    let accel = b.build(&BuildOptions::default());
    assert_eq!(accel.primitive_count(), 2);
    let s = accel.stats();
    assert_eq!(s.primitives, 2);
    assert!(s.bytes > 0 && s.nodes >= 1);
    let (lo, hi) = accel.bounds().unwrap();
    assert!(
        close(lo, Vec3::new(-1.0, -1.0, 0.0), 1e-5) && close(hi, Vec3::new(1.0, 1.0, 1.0), 1e-5)
    );
}

#[test]
fn cone_box_is_tight_for_a_tilted_axis() {
    // Axis (1, 1, 0) / sqrt 2: the discs extend r sqrt(1 - 1/2) in x and y and r in z.
    let base = Vec3::ZERO;
    let apex = Vec3::new(3.0, 3.0, 0.0);
    let accel = one_cone(base, 2.0, apex, 1.0);
    let (lo, hi) = accel.bounds().unwrap();
    let e = 0.5f64.sqrt();
    let lo_ref = DVec3::new(-2.0 * e, -2.0 * e, -2.0).as_vec3();
    let hi_ref = DVec3::new(3.0 + e, 3.0 + e, 2.0).as_vec3();
    assert!(
        close(lo, lo_ref, 1e-4) && close(hi, hi_ref, 1e-4),
        "{lo} {hi}"
    );
    assert!(lo.cmple(lo_ref).all() && hi.cmpge(hi_ref).all());
}
