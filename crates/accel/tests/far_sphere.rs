//! Ray/sphere accuracy far from the origin: centre at 1e5, radius 1, against the f64
//! closed form evaluated on the same f32 inputs.

mod common;

use common::{ref_sphere, Rng};
use glam::Vec3;
use whitted_accel::{AccelBuilder, BuildOptions, Ray};

#[test]
fn far_sphere_matches_f64() {
    let mut rng = Rng::new(3);
    let mut worst = 0.0f64;
    let mut hits = 0;
    for _ in 0..2000 {
        let c = rng.unit() * 1e5;
        let mut b = AccelBuilder::new();
        b.add_sphere(c, 1.0).unwrap();
        let accel = b.build(&BuildOptions::default());
        // From the world origin, aimed at a random point within 0.9 of the centre.
        let target = c + rng.unit() * rng.range(0.0, 0.9);
        let ray = Ray::new(Vec3::ZERO, target, 0.0, f32::INFINITY);
        let (t0, _, margin) = ref_sphere(ray.origin, ray.dir, c, 1.0);
        assert!(margin > 0.0);
        let h = accel.closest_hit(&ray).expect("far sphere missed");
        hits += 1;
        // |target| ~ 1e5, so t ~ 1; the hit point error in world units is |t - t0| * 1e5.
        let err = (h.t as f64 - t0).abs() * ray.dir.length() as f64;
        worst = worst.max(err);
        // The normal points from the centre to the hit point, outward (towards the origin).
        assert!((h.ng.length() - 1.0).abs() < 1e-5);
        assert!(h.ng.dot(-c.normalize()) > 0.0);
    }
    assert_eq!(hits, 2000);
    // f32 spacing at 1e5 is 0.0078: allow a few of those, far below the sphere size. The
    // textbook quadratic in f32 is off by tens of units here, or misses.
    assert!(worst < 0.05, "worst world-space error {worst}");
}
