//! Property tests: single-primitive accels against f64 reference intersections.

mod common;

use common::{ref_sphere, ref_triangle};
use glam::Vec3;
use proptest::prelude::*;
use whitted_accel::{AccelBuilder, BuildOptions, Ray};

fn v3(r: f32) -> impl Strategy<Value = Vec3> {
    (-r..r, -r..r, -r..r).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    #[test]
    fn triangle_agrees_with_f64(a in v3(10.0), b in v3(10.0), c in v3(10.0), o in v3(20.0), d in v3(1.0)) {
        prop_assume!(d.length() > 1e-3);
        let n = (b - a).as_dvec3().cross((c - a).as_dvec3());
        prop_assume!(n.length() > 1e-3);
        let mut builder = AccelBuilder::new();
        builder.add_triangles(&[a, b, c], &[[0, 1, 2]]).unwrap();
        let accel = builder.build(&BuildOptions::default());
        let ray = Ray::new(o, d, 0.0, f32::INFINITY);
        let got = accel.closest_hit(&ray);
        prop_assert_eq!(got.is_some(), accel.occluded(&ray));
        if let Some((t, margin)) = ref_triangle(o, d, [a, b, c]) {
            // Grazing rays: relative conditioning of t is poor; skip near-parallel.
            let cos = (n.normalize().dot(d.as_dvec3().normalize())).abs();
            prop_assume!(cos > 1e-3);
            if margin > 1e-4 && t > 1e-3 {
                let h = got.expect("f64 says hit");
                prop_assert!(((h.t as f64 - t) / t).abs() < 1e-4 / cos, "t {} vs {}", h.t, t);
                let p = ray.at(h.t);
                let q = a * (1.0 - h.u - h.v) + b * h.u + c * h.v;
                prop_assert!((p - q).length() < 1e-3, "{} vs {}", p, q);
            } else if margin < -1e-4 || t < -1e-3 {
                prop_assert!(got.is_none(), "f64 says miss (margin {}, t {})", margin, t);
            }
        }
    }

    #[test]
    fn sphere_agrees_with_f64(c in v3(10.0), r in 0.01f32..5.0, o in v3(20.0), d in v3(1.0)) {
        prop_assume!(d.length() > 1e-3);
        let mut builder = AccelBuilder::new();
        builder.add_sphere(c, r).unwrap();
        let accel = builder.build(&BuildOptions::default());
        let ray = Ray::new(o, d, 0.0, f32::INFINITY);
        let got = accel.closest_hit(&ray);
        prop_assert_eq!(got.is_some(), accel.occluded(&ray));
        let (t0, t1, margin) = ref_sphere(o, d, c, r);
        let expected = if t0 >= 0.0 { t0 } else { t1 };
        if margin > 1e-4 && (t0.abs() > 1e-3 || t0 < 0.0) && t1.abs() > 1e-3 {
            if expected > 0.0 {
                let h = got.expect("f64 says hit");
                // Near-tangent rays are ill-conditioned by sqrt(margin).
                let tol = 1e-4 * (1.0 + (t1 - t0).abs().max(expected)) / margin.sqrt();
                prop_assert!((h.t as f64 - expected).abs() < tol, "t {} vs {}", h.t, expected);
                let nref = (ray.at(h.t) - c) / r;
                prop_assert!((h.ng - nref).length() < 1e-2);
            } else {
                prop_assert!(got.is_none());
            }
        } else if margin < -1e-4 {
            prop_assert!(got.is_none());
        }
    }
}
