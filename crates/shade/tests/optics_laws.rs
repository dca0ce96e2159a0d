//! Snell's law, total internal reflection and the Fresnel equations against closed forms
//! evaluated in f64.

use glam::{DVec3, Vec3};
use whitted_shade::optics::{fresnel_dielectric, fresnel_schlick, reflect, refract};

/// A deterministic spread of unit directions in the lower hemisphere (d.z < 0).
fn incident_directions() -> Vec<Vec3> {
    let mut out = Vec::new();
    for i in 0..40 {
        for j in 0..12 {
            let theta = (i as f32 + 0.5) / 40.0 * std::f32::consts::FRAC_PI_2 * 0.999;
            let phi = j as f32 / 12.0 * std::f32::consts::TAU;
            out.push(Vec3::new(
                theta.sin() * phi.cos(),
                theta.sin() * phi.sin(),
                -theta.cos(),
            ));
        }
    }
    out
}

#[test]
fn refraction_obeys_snell_and_stays_in_the_plane_of_incidence() {
    let n = Vec3::Z;
    for eta in [1.0 / 1.5, 1.0 / 1.33, 1.0, 1.2, 1.5] {
        for d in incident_directions() {
            let (dd, nn) = (d.as_dvec3(), n.as_dvec3());
            let sin_i = dd.cross(nn).length();
            let critical = eta as f64 * sin_i > 1.0;
            match refract(d, n, eta) {
                None => assert!(
                    critical || (eta as f64 * sin_i - 1.0).abs() < 1e-5,
                    "eta {eta} d {d}: TIR below critical"
                ),
                Some(t) => {
                    assert!(!critical || (eta as f64 * sin_i - 1.0).abs() < 1e-5);
                    let t = t.as_dvec3();
                    // n1 sin(i) = n2 sin(t), with eta = n1 / n2.
                    let sin_t = t.cross(nn).length();
                    assert!(
                        (eta as f64 * sin_i - sin_t).abs() < 2e-6,
                        "eta {eta}: {} vs {}",
                        eta as f64 * sin_i,
                        sin_t
                    );
                    // Through the surface, in the plane spanned by d and n.
                    assert!(t.z < 0.0);
                    assert!(t.dot(dd.cross(nn)).abs() < 1e-6);
                    assert!((t.length() - 1.0).abs() < 1e-6);
                }
            }
        }
    }
}

#[test]
fn total_internal_reflection_starts_at_the_critical_angle() {
    // Glass to air: eta = 1.5, critical angle asin(1 / 1.5) = 41.81 degrees.
    let critical = (1.0f64 / 1.5).asin();
    let below = critical - 1e-3;
    let above = critical + 1e-3;
    let dir = |a: f64| DVec3::new(a.sin(), 0.0, -a.cos()).as_vec3();
    assert!(refract(dir(below), Vec3::Z, 1.5).is_some());
    assert!(refract(dir(above), Vec3::Z, 1.5).is_none());
    assert_eq!(fresnel_dielectric(above.cos() as f32, 1.5), 1.0);
    assert_eq!(fresnel_schlick(above.cos() as f32, 1.5), 1.0);
}

/// The unpolarised Fresnel reflectance written out in f64 from the s and p amplitudes.
fn fresnel_f64(theta_i: f64, n1: f64, n2: f64) -> f64 {
    let sin_t = n1 / n2 * theta_i.sin();
    if sin_t >= 1.0 {
        return 1.0;
    }
    let (ci, ct) = (theta_i.cos(), sin_t.asin().cos());
    let rs = (n1 * ci - n2 * ct) / (n1 * ci + n2 * ct);
    let rp = (n2 * ci - n1 * ct) / (n2 * ci + n1 * ct);
    (rs * rs + rp * rp) / 2.0
}

#[test]
fn fresnel_at_normal_incidence_is_the_square_of_the_index_contrast() {
    // ((n1 - n2) / (n1 + n2))^2 = 0.04 for air to glass, the same from either side.
    assert!((fresnel_dielectric(1.0, 1.0 / 1.5) - 0.04).abs() < 1e-6);
    assert!((fresnel_dielectric(1.0, 1.5) - 0.04).abs() < 1e-6);
    assert!((fresnel_schlick(1.0, 1.0 / 1.5) - 0.04).abs() < 1e-6);
    // Water: (0.33 / 2.33)^2.
    assert!((fresnel_dielectric(1.0, 1.0 / 1.33) - (0.33f32 / 2.33).powi(2)).abs() < 1e-6);
}

#[test]
fn fresnel_at_grazing_incidence_approaches_one() {
    assert!(fresnel_dielectric(1e-4, 1.0 / 1.5) > 0.999);
    assert!(fresnel_schlick(0.0, 1.0 / 1.5) > 0.9999);
}

#[test]
fn fresnel_matches_the_f64_equations_at_every_angle_and_vanishes_for_p_at_brewster() {
    for (n1, n2) in [(1.0, 1.5), (1.5, 1.0), (1.0, 1.33), (1.0, 2.4)] {
        for k in 0..=89 {
            let theta = (k as f64).to_radians();
            let got = fresnel_dielectric(theta.cos() as f32, (n1 / n2) as f32) as f64;
            let want = fresnel_f64(theta, n1, n2);
            assert!(
                (got - want).abs() < 2e-5,
                "n {n1}->{n2} at {k} deg: {got} vs {want}"
            );
        }
        // At Brewster's angle tan(theta) = n2 / n1 the p reflectance is 0, so F = rs^2 / 2.
        let brewster = (n2 / n1).atan();
        let ct = ((n1 / n2) * brewster.sin()).asin().cos();
        let rs = (n1 * brewster.cos() - n2 * ct) / (n1 * brewster.cos() + n2 * ct);
        let got = fresnel_dielectric(brewster.cos() as f32, (n1 / n2) as f32) as f64;
        assert!((got - rs * rs / 2.0).abs() < 2e-5, "brewster {n1}->{n2}");
    }
}

#[test]
fn schlick_stays_close_to_the_exact_equations_for_glass() {
    let mut worst = 0.0f64;
    for k in 0..=89 {
        let theta = (k as f64).to_radians();
        let s = fresnel_schlick(theta.cos() as f32, 1.0 / 1.5) as f64;
        worst = worst.max((s - fresnel_f64(theta, 1.0, 1.5)).abs());
    }
    // For n = 1.5 the largest gap, computed in f64 from both formulas, is 0.0357 near 80
    // degrees: Schlick is within 4 percent everywhere.
    assert!(worst < 0.04, "worst {worst}");
}

#[test]
fn reflection_mirrors_about_the_normal() {
    for d in incident_directions() {
        let r = reflect(d, Vec3::Z);
        assert!((r - Vec3::new(d.x, d.y, -d.z)).abs().max_element() < 1e-6);
    }
}
