//! Random soup of triangles and spheres: closest_hit against a brute-force f64 loop over all
//! primitives, and occluded() against closest_hit().is_some().

mod common;

use common::{ref_sphere, ref_triangle, Rng};
use glam::Vec3;
use whitted_accel::{AccelBuilder, BuildOptions, BuildPreset, Layout, Ray};

/// Hits within this barycentric/grazing margin may legitimately go either way in f32.
const BAND: f64 = 1e-4;
const REL_TOL: f64 = 1e-4;

struct Soup {
    tris: Vec<[Vec3; 3]>,
    spheres: Vec<(Vec3, f32)>,
}

fn soup(rng: &mut Rng) -> Soup {
    let mut tris = Vec::new();
    for _ in 0..3000 {
        let c = rng.vec3(-10.0, 10.0);
        let s = rng.range(0.05, 1.5);
        tris.push([
            c + rng.vec3(-s, s),
            c + rng.vec3(-s, s),
            c + rng.vec3(-s, s),
        ]);
    }
    let spheres = (0..200)
        .map(|_| (rng.vec3(-10.0, 10.0), rng.range(0.05, 1.0)))
        .collect();
    Soup { tris, spheres }
}

/// `(strict, loose)`: the nearest t among clear hits (margin > BAND) and among everything
/// that might be hit (margin > -BAND), over t in [tmin, tmax].
fn brute_force(s: &Soup, o: Vec3, d: Vec3, tmin: f32, tmax: f32) -> (Option<f64>, Option<f64>) {
    let (tmin, tmax) = (tmin as f64, tmax as f64);
    let mut strict: Option<f64> = None;
    let mut loose: Option<f64> = None;
    let mut consider = |t: f64, margin: f64| {
        let in_range = t >= tmin * (1.0 + REL_TOL) && t <= tmax * (1.0 - REL_TOL);
        let maybe_in_range = t >= tmin * (1.0 - REL_TOL) && t <= tmax * (1.0 + REL_TOL);
        if margin > BAND && in_range {
            strict = Some(strict.map_or(t, |s| s.min(t)));
        }
        if margin > -BAND && maybe_in_range {
            loose = Some(loose.map_or(t, |s| s.min(t)));
        }
    };
    for &t in &s.tris {
        if let Some((t, m)) = ref_triangle(o, d, t) {
            consider(t, m);
        }
    }
    for &(c, r) in &s.spheres {
        let (t0, t1, m) = ref_sphere(o, d, c, r);
        consider(t0, m);
        consider(t1, m);
    }
    (strict, loose)
}

#[test]
fn closest_hit_matches_f64_brute_force_and_occluded_agrees() {
    let mut rng = Rng::new(1234);
    let s = soup(&mut rng);
    let presets = [
        BuildPreset::FastestBuild,
        BuildPreset::MediumBuild,
        BuildPreset::VerySlowBuild,
    ];
    let layouts = [Layout::Wide4, Layout::Wide8];
    for (preset, layout) in presets.into_iter().flat_map(|p| layouts.map(|l| (p, l))) {
        let mut b = AccelBuilder::new();
        for t in &s.tris {
            b.add_triangles(t, &[[0, 1, 2]]).unwrap();
        }
        for &(c, r) in &s.spheres {
            b.add_sphere(c, r).unwrap();
        }
        let accel = b.build(&BuildOptions { preset, layout });
        assert_eq!(accel.primitive_count(), 3200);
        let (mut hits, mut misses, mut banded) = (0, 0, 0);
        for i in 0..3000 {
            let o = rng.vec3(-15.0, 15.0);
            let d = rng.unit() * rng.range(0.5, 2.0);
            let (tmin, tmax) = if i % 3 == 0 {
                (rng.range(0.0, 5.0), rng.range(5.0, 20.0))
            } else {
                (0.0, f32::INFINITY)
            };
            let ray = Ray::new(o, d, tmin, tmax);
            let got = accel.closest_hit(&ray);
            assert_eq!(
                accel.occluded(&ray),
                got.is_some(),
                "occluded disagrees, ray {ray:?}"
            );
            let (strict, loose) = brute_force(&s, o, d, tmin, tmax);
            match (got, strict, loose) {
                (Some(h), Some(st), Some(lo)) => {
                    let t = h.t as f64;
                    assert!(
                        t <= st * (1.0 + REL_TOL) + 1e-6 && t >= lo * (1.0 - REL_TOL) - 1e-6,
                        "t={t} strict={st} loose={lo} ray {ray:?}"
                    );
                    hits += 1;
                }
                (None, None, None) => misses += 1,
                (_, None, Some(_)) => banded += 1,
                (got, st, lo) => {
                    panic!("accel {got:?} vs f64 strict {st:?} loose {lo:?}, ray {ray:?}")
                }
            }
        }
        assert!(
            hits > 500 && misses > 200,
            "hits {hits} misses {misses} banded {banded}"
        );
        assert!(banded < 30, "banded {banded}");
    }
}
