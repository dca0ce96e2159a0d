//! Property test: a single random open cone / frustum / cylinder against the f64
//! implicit-surface reference of `common::ref_cone`.

mod common;

use common::ref_cone_verdict;
use glam::Vec3;
use proptest::prelude::*;
use whitted_accel::{AccelBuilder, BuildOptions, Ray};

fn v3(r: f32) -> impl Strategy<Value = Vec3> {
    (-r..r, -r..r, -r..r).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    #[test]
    fn cone_agrees_with_f64(
        base in v3(10.0),
        axis in v3(5.0),
        r0 in 0.0f32..3.0,
        r1 in 0.0f32..3.0,
        equal in any::<bool>(),
        o in v3(20.0),
        target in v3(1.0),
        tmin in prop_oneof![Just(0.0f32), 0.0f32..2.0],
    ) {
        let r1 = if equal { r0 } else { r1 };
        prop_assume!(axis.length() > 0.1 && r0.max(r1) > 0.05);
        let apex = base + axis;
        let mut builder = AccelBuilder::new();
        builder.add_cone(base, r0, apex, r1).unwrap();
        let accel = builder.build(&BuildOptions::default());
        // Aim near the cone so that a good share of the rays hit.
        let d = base + 0.5 * axis + target * r0.max(r1) * 1.5 - o;
        prop_assume!(d.length() > 1e-3);
        let ray = Ray::new(o, d, tmin, f32::INFINITY);
        let got = accel.closest_hit(&ray);
        prop_assert_eq!(got.is_some(), accel.occluded(&ray));
        match ref_cone_verdict(o, d, (base, r0, apex, r1), tmin, f32::INFINITY, 1e-4) {
            None => {}
            Some(None) => prop_assert!(got.is_none(), "f64 says miss, got {:?}", got),
            Some(Some(r)) => {
                let h = got.expect("f64 says hit");
                prop_assert!(
                    (h.t as f64 - r.t).abs() <= 1e-4 * r.t.abs().max(1e-2),
                    "t {} vs {}", h.t, r.t
                );
                prop_assert!((h.ng.as_dvec3() - r.normal).length() < 1e-3, "{} vs {}", h.ng, r.normal);
                prop_assert!((h.u as f64 - r.z_frac).abs() < 1e-3);
                prop_assert!((0.0..1.0).contains(&h.v));
            }
        }
    }
}
