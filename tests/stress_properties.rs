//! Property tests of ray/triangle, ray/sphere and ray/cylinder through the public
//! `whitted_accel` API, complementing crates/accel/tests (which compare single primitives
//! with f64 at unit scale):
//!
//! - scale invariance: scaling the geometry and the ray origins by 2^k (exact in floating
//!   point) scales every t by exactly 2^k and leaves u, v, the normal and the primitive
//!   bit-identical, so no absolute epsilon hides anywhere;
//! - the f64 reference at scales 2^-20 .. 2^20, for triangles, spheres and cylinders;
//! - two triangles sharing an edge, seen from a side where they cover both sides of it: a
//!   ray through a point of the shared edge hits one of them (no crack).
//!
//! Deterministic (a fixed seed per property); a failure prints the case.

use glam::{DVec3, Vec3};
use whitted_accel::{Accel, AccelBuilder, BuildOptions, Hit, Ray};

#[path = "common/rng.rs"]
mod rng;
use rng::Rng;

#[derive(Clone, Copy, Debug)]
enum Prim {
    Tri([Vec3; 3]),
    Sphere(Vec3, f32),
    Cylinder(Vec3, Vec3, f32),
}

impl Prim {
    fn scaled(self, s: f32) -> Prim {
        match self {
            Prim::Tri(v) => Prim::Tri(v.map(|p| p * s)),
            Prim::Sphere(c, r) => Prim::Sphere(c * s, r * s),
            Prim::Cylinder(a, b, r) => Prim::Cylinder(a * s, b * s, r * s),
        }
    }
}

fn accel(prims: &[Prim]) -> Accel {
    let mut b = AccelBuilder::new();
    for p in prims {
        match *p {
            Prim::Tri(v) => b.add_triangles(&v, &[[0, 1, 2]]).map(drop),
            Prim::Sphere(c, r) => b.add_sphere(c, r).map(drop),
            Prim::Cylinder(a, c, r) => b.add_cone(a, r, c, r).map(drop),
        }
        .unwrap();
    }
    b.build(&BuildOptions::default())
}

fn random_prim(rng: &mut Rng) -> Prim {
    match rng.below(3) {
        0 => Prim::Tri([
            rng.vec3(-4.0, 4.0),
            rng.vec3(-4.0, 4.0),
            rng.vec3(-4.0, 4.0),
        ]),
        1 => Prim::Sphere(rng.vec3(-4.0, 4.0), rng.range(0.1, 2.0)),
        _ => loop {
            let (a, b) = (rng.vec3(-4.0, 4.0), rng.vec3(-4.0, 4.0));
            if (a - b).length() > 0.5 {
                break Prim::Cylinder(a, b, rng.range(0.1, 1.5));
            }
        },
    }
}

#[test]
fn scaling_the_scene_and_rays_by_a_power_of_two_scales_t_exactly() {
    let mut rng = Rng::new(11);
    let (mut cases, mut hits) = (0, 0);
    for _ in 0..300 {
        let prims: Vec<Prim> = (0..1 + rng.below(6))
            .map(|_| random_prim(&mut rng))
            .collect();
        let unit = accel(&prims);
        // The unit-scale rays, aimed at the primitives so that many hit.
        let rays: Vec<Ray> = (0..64)
            .map(|_| {
                let o = rng.vec3(-10.0, 10.0);
                let target = rng.vec3(-4.0, 4.0);
                Ray::new(o, target - o, 0.0, f32::INFINITY)
            })
            .collect();
        let reference: Vec<Option<Hit>> = rays.iter().map(|r| unit.closest_hit(r)).collect();
        for k in [-24, -13, -7, -1, 1, 5, 12, 24] {
            let s = 2f32.powi(k);
            let scaled: Vec<Prim> = prims.iter().map(|p| p.scaled(s)).collect();
            let big = accel(&scaled);
            for (ray, want) in rays.iter().zip(&reference) {
                cases += 1;
                let r = Ray::new(ray.origin * s, ray.dir, 0.0, f32::INFINITY);
                let got = big.closest_hit(&r);
                let same = match (got, want) {
                    (None, None) => true,
                    (Some(g), Some(w)) => {
                        hits += 1;
                        g.t == w.t * s
                            && (g.geom, g.prim, g.u, g.v, g.ng) == (w.geom, w.prim, w.u, w.v, w.ng)
                    }
                    _ => false,
                };
                assert!(
                    same,
                    "scale 2^{k}: {got:?} vs unit {want:?}\nray {ray:?}\nprims {prims:?}"
                );
                assert_eq!(big.occluded(&r), want.is_some(), "occluded at 2^{k}");
            }
        }
    }
    eprintln!("power-of-two scale invariance: {cases} rays ({hits} hits) bit-exact");
}

/// f64 references: (t, margin), margin > 0 well inside, < 0 well outside (relative).
fn ref_hit(p: &Prim, o: DVec3, d: DVec3) -> Option<(f64, f64)> {
    match *p {
        Prim::Tri(v) => {
            let [a, b, c] = v.map(|x| x.as_dvec3());
            let n = (b - a).cross(c - a);
            let den = n.dot(d);
            if den.abs() < 1e-3 * n.length() * d.length() {
                return None; // grazing: conditioning too poor to call
            }
            let t = n.dot(a - o) / den;
            let q = o + t * d;
            let area = n.length_squared();
            let w = [
                (c - b).cross(q - b).dot(n) / area,
                (a - c).cross(q - c).dot(n) / area,
                (b - a).cross(q - a).dot(n) / area,
            ];
            let margin = w.iter().copied().fold(f64::INFINITY, f64::min);
            Some((t, margin))
        }
        Prim::Sphere(c, r) => {
            let (c, r) = (c.as_dvec3(), f64::from(r));
            let dn = d.normalize();
            let oc = o - c;
            let b = oc.dot(dn);
            let disc = b * b - (oc.length_squared() - r * r);
            let margin = disc / (r * r);
            if disc < 0.0 {
                return Some((f64::NAN, margin));
            }
            let t0 = (-b - disc.sqrt()) / d.length();
            let t1 = (-b + disc.sqrt()) / d.length();
            Some((if t0 > 0.0 { t0 } else { t1 }, margin))
        }
        Prim::Cylinder(a, b, r) => {
            let (a, b, r) = (a.as_dvec3(), b.as_dvec3(), f64::from(r));
            let len = (b - a).length();
            let w = (b - a) / len;
            let (oc, dp) = (o - a, d - w * d.dot(w));
            let ocp = oc - w * oc.dot(w);
            let qa = dp.length_squared();
            let qb = 2.0 * ocp.dot(dp);
            let qc = ocp.length_squared() - r * r;
            let disc = qb * qb - 4.0 * qa * qc;
            if qa < 1e-6 * d.length_squared() {
                return None;
            }
            let margin = disc / (qb * qb + 4.0 * qa * r * r);
            if disc < 0.0 {
                return Some((f64::NAN, margin));
            }
            // The nearest root within the axial range; near a rim it is too close to call.
            for t in [
                (-qb - disc.sqrt()) / (2.0 * qa),
                (-qb + disc.sqrt()) / (2.0 * qa),
            ] {
                if t <= 0.0 {
                    continue;
                }
                let h = (o + t * d - a).dot(w) / len;
                let rim = h.min(1.0 - h);
                if rim > 1e-4 {
                    return Some((t, margin));
                }
                if rim > -1e-4 {
                    return None;
                }
            }
            Some((f64::NAN, -1.0))
        }
    }
}

#[test]
fn single_primitives_agree_with_f64_at_scales_from_2_pow_minus_20_to_2_pow_20() {
    let mut rng = Rng::new(99);
    let (mut agree, mut undecided) = (0, 0);
    for case in 0..30_000 {
        let k = rng.int(-20, 20);
        let s = 2f32.powi(k);
        let prim = random_prim(&mut rng).scaled(s);
        let o = rng.vec3(-10.0, 10.0) * s;
        let target = rng.vec3(-4.0, 4.0) * s;
        let dir = target - o;
        let a = accel(&[prim]);
        let ray = Ray::new(o, dir, 0.0, f32::INFINITY);
        let got = a.closest_hit(&ray);
        let Some((t, margin)) = ref_hit(&prim, o.as_dvec3(), dir.as_dvec3()) else {
            undecided += 1;
            continue;
        };
        let hit_expected = !t.is_nan() && margin > 1e-4 && t > 1e-4;
        let miss_expected = margin < -1e-4 || (!t.is_nan() && t < -1e-4);
        if hit_expected {
            let h = got.unwrap_or_else(|| {
                panic!("case {case}: f64 hits at {t}, got a miss: {prim:?} {ray:?}")
            });
            let rel = (f64::from(h.t) - t).abs() / t;
            assert!(
                rel < 1e-3,
                "case {case}: t {} vs f64 {t} ({prim:?}, {ray:?})",
                h.t
            );
            agree += 1;
        } else if miss_expected {
            assert!(
                got.is_none(),
                "case {case}: f64 misses (margin {margin}, t {t}), got {got:?}: {prim:?} {ray:?}"
            );
            agree += 1;
        } else {
            undecided += 1;
        }
    }
    eprintln!(
        "f64 agreement across scales: {agree} decided cases agree, {undecided} too close to call"
    );
    assert!(agree > 20_000);
}

#[test]
fn rays_through_a_shared_edge_never_pass_between_the_two_triangles() {
    let mut rng = Rng::new(5);
    let (mut rays, mut cracks) = (0, 0);
    for _ in 0..2_000 {
        let k = rng.int(-16, 16);
        let s = 2f32.powi(k);
        let (a, b) = (rng.vec3(-2.0, 2.0) * s, rng.vec3(-2.0, 2.0) * s);
        let (c, d) = (rng.vec3(-2.0, 2.0) * s, rng.vec3(-2.0, 2.0) * s);
        let mut builder = AccelBuilder::new();
        builder
            .add_triangles(&[a, b, c, d], &[[0, 1, 2], [1, 0, 3]])
            .unwrap();
        let accel = builder.build(&BuildOptions::default());
        for _ in 0..32 {
            let o = rng.vec3(-8.0, 8.0) * s;
            // Seen from o, c and d must lie on opposite sides of the plane through o, a, b
            // (with a clear margin), so the pair covers both sides of the edge.
            let (od, ad, bd) = (o.as_dvec3(), a.as_dvec3(), b.as_dvec3());
            let n = (ad - od).cross(bd - od);
            let side =
                |p: Vec3| n.dot(p.as_dvec3() - od) / (n.length() * (p.as_dvec3() - od).length());
            if side(c) * side(d) > -1e-6 || side(c).abs() < 1e-3 || side(d).abs() < 1e-3 {
                continue;
            }
            let target = a.lerp(b, rng.range(0.0, 1.0));
            rays += 1;
            if accel
                .closest_hit(&Ray::new(o, target - o, 0.0, f32::INFINITY))
                .is_none()
            {
                cracks += 1;
            }
        }
    }
    eprintln!("shared edges: {cracks} cracks in {rays} rays");
    assert!(rays > 10_000);
    assert_eq!(cracks, 0);
}
