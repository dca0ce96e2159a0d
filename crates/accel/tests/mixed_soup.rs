//! A random soup of triangles, spheres and open cones: closest_hit against a brute-force
//! f64 loop over every primitive, occluded() against closest_hit().is_some(), for several
//! build presets and the fallback-free default.

mod common;

use common::{ref_cone, ref_sphere, ref_triangle, Rng};
use glam::Vec3;
use whitted_accel::{AccelBuilder, BuildOptions, BuildPreset, GeomId, Layout, Ray};

const BAND: f64 = 1e-4;
const REL_TOL: f64 = 1e-4;

type ConeParams = (Vec3, f32, Vec3, f32);

struct Soup {
    tris: Vec<[Vec3; 3]>,
    spheres: Vec<(Vec3, f32)>,
    cones: Vec<ConeParams>,
}

fn soup(rng: &mut Rng) -> Soup {
    let tris = (0..1500)
        .map(|_| {
            let c = rng.vec3(-10.0, 10.0);
            let s = rng.range(0.05, 1.5);
            [
                c + rng.vec3(-s, s),
                c + rng.vec3(-s, s),
                c + rng.vec3(-s, s),
            ]
        })
        .collect();
    let spheres = (0..150)
        .map(|_| (rng.vec3(-10.0, 10.0), rng.range(0.05, 1.0)))
        .collect();
    let cones = (0..300)
        .map(|i| {
            let base = rng.vec3(-10.0, 10.0);
            let apex = base + rng.unit() * rng.range(0.2, 3.0);
            let r0 = rng.range(0.05, 1.0);
            let r1 = match i % 3 {
                0 => r0,
                1 => 0.0,
                _ => rng.range(0.0, 1.0),
            };
            (base, r0, apex, r1)
        })
        .collect();
    Soup {
        tris,
        spheres,
        cones,
    }
}

/// `(strict, loose)`: the nearest t among clear hits and among everything that might be
/// hit, over t in [tmin, tmax], with the primitive's geometry id for the strict one.
fn brute_force(
    s: &Soup,
    o: Vec3,
    d: Vec3,
    tmin: f32,
    tmax: f32,
) -> (Option<(f64, u32)>, Option<f64>) {
    let (tmin, tmax) = (tmin as f64, tmax as f64);
    let mut strict: Option<(f64, u32)> = None;
    let mut loose: Option<f64> = None;
    let mut consider = |t: f64, margin: f64, geom: u32| {
        let in_range = t >= tmin * (1.0 + REL_TOL) && t <= tmax * (1.0 - REL_TOL);
        let maybe_in_range = t >= tmin * (1.0 - REL_TOL) && t <= tmax * (1.0 + REL_TOL);
        if margin > BAND && in_range && strict.is_none_or(|(st, _)| t < st) {
            strict = Some((t, geom));
        }
        if margin > -BAND && maybe_in_range {
            loose = Some(loose.map_or(t, |l| l.min(t)));
        }
    };
    let mut geom = 0;
    for &t in &s.tris {
        if let Some((t, m)) = ref_triangle(o, d, t) {
            consider(t, m, geom);
        }
        geom += 1;
    }
    for &(c, r) in &s.spheres {
        let (t0, t1, m) = ref_sphere(o, d, c, r);
        consider(t0, m, geom);
        consider(t1, m, geom);
        geom += 1;
    }
    for &(b, r0, a, r1) in &s.cones {
        let (roots, near_miss) = ref_cone(o, d, b, r0, a, r1);
        if let Some(r) = near_miss {
            // A possible grazing hit: only "maybe", if within the rims.
            consider(r.t, r.z_frac.min(1.0 - r.z_frac).min(0.0), geom);
        }
        for r in roots {
            // Margin: distance to the rims in axial fraction, and the grazing cosine.
            let m = r.z_frac.min(1.0 - r.z_frac).min(r.cos - 10.0 * BAND);
            consider(r.t, m, geom);
        }
        geom += 1;
    }
    (strict, loose)
}

#[test]
fn mixed_soup_closest_hit_matches_f64_brute_force_and_occluded_agrees() {
    let mut rng = Rng::new(4321);
    let s = soup(&mut rng);
    let presets = [
        BuildPreset::FastestBuild,
        BuildPreset::MediumBuild,
        BuildPreset::VerySlowBuild,
    ];
    let layouts = [Layout::Wide4, Layout::Wide8];
    for (preset, layout) in presets.into_iter().flat_map(|p| layouts.map(|l| (p, l))) {
        let mut b = AccelBuilder::new();
        // Interleave the kinds so the geometry ids are not grouped by kind in the builder.
        for t in &s.tris {
            b.add_triangles(t, &[[0, 1, 2]]).unwrap();
        }
        for &(c, r) in &s.spheres {
            b.add_sphere(c, r).unwrap();
        }
        for &(base, r0, apex, r1) in &s.cones {
            b.add_cone(base, r0, apex, r1).unwrap();
        }
        let accel = b.build(&BuildOptions { preset, layout });
        assert_eq!(accel.primitive_count(), 1950);
        assert_eq!(accel.stats().primitives, 1950);
        let (mut hits, mut cone_hits, mut misses, mut banded) = (0, 0, 0, 0);
        for i in 0..4000 {
            let o = rng.vec3(-15.0, 15.0);
            let d = rng.unit() * rng.range(0.5, 2.0);
            let (tmin, tmax) = if i % 3 == 0 {
                (rng.range(0.0, 5.0), rng.range(5.0, 20.0))
            } else {
                (0.0, f32::INFINITY)
            };
            let ray = Ray::new(o, d, tmin, tmax);
            let got = accel.closest_hit(&ray);
            assert_eq!(accel.occluded(&ray), got.is_some(), "occluded, ray {ray:?}");
            match (got, brute_force(&s, o, d, tmin, tmax)) {
                (Some(h), (Some((st, g)), Some(lo))) => {
                    let t = h.t as f64;
                    assert!(
                        t <= st * (1.0 + REL_TOL) + 1e-6 && t >= lo * (1.0 - REL_TOL) - 1e-6,
                        "t={t} strict={st} loose={lo} ray {ray:?}"
                    );
                    if lo >= st * (1.0 - REL_TOL) {
                        // No other candidate anywhere near: the same primitive.
                        assert_eq!(h.geom, GeomId(g), "ray {ray:?}");
                    }
                    if g >= 1650 {
                        cone_hits += 1;
                    }
                    hits += 1;
                }
                (None, (None, None)) => misses += 1,
                (_, (None, Some(_))) => banded += 1,
                (got, bf) => panic!("accel {got:?} vs f64 {bf:?}, ray {ray:?}"),
            }
        }
        assert!(
            hits > 800 && cone_hits > 100 && misses > 200,
            "hits {hits} cones {cone_hits} misses {misses} banded {banded}"
        );
        assert!(banded < 60, "banded {banded}");
    }
}
