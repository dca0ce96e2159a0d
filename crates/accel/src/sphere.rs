//! Ray/sphere intersection with the numerically careful quadratic of pbrt-v4 and of
//! Haines, Günther, Akenine-Möller, "Precision Improvements for Ray/Sphere Intersection",
//! Ray Tracing Gems, ch. 7 (2019).
//!
//! With `f = o - c`, `a = d.d`, `b' = f.d`, `c' = f.f - r^2`: the discriminant
//! `b'^2 - a c'` is computed as `a (r + l)(r - l)` where `l = |f - (b'/a) d|` is the distance
//! from the centre to the ray's point of closest approach, avoiding the cancellation of
//! `b'^2 - a c'` when the origin is far from a small sphere. The roots are
//! `q = -(b' + sign(b') sqrt(disc))`, `t0 = q / a`, `t1 = c' / q`, which avoids the
//! cancellation of `-b' + sqrt(disc)`.

use glam::Vec3;

use crate::ray::PreparedRay;

/// A sphere as the hot loop sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Sphere {
    pub center: Vec3,
    pub radius: f32,
}

impl Sphere {
    /// Slightly padded bounds: `c +- r` rounded, widened by a few ulps of the larger of
    /// `|c|` and `r` so the box holds every point the f32 test can report.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let pad = Vec3::splat(self.radius) * (1.0 + 1e-6) + self.center.abs() * 1e-6;
        (self.center - pad, self.center + pad)
    }

    /// Nearest root in `[ray.tmin, tmax]` (the far root when the near one is before tmin,
    /// e.g. when the origin is inside).
    #[inline(always)]
    pub fn intersect(&self, ray: &PreparedRay, tmax: f32) -> Option<f32> {
        let [near, far] = self.hits(ray, tmax);
        near.or(far)
    }

    /// Both roots in `[ray.tmin, tmax]`, nearer first; a tangent ray's double root once.
    #[inline(always)]
    pub fn hits(&self, ray: &PreparedRay, tmax: f32) -> [Option<f32>; 2] {
        let d = ray.dir;
        let f = ray.origin - self.center;
        let a = d.dot(d);
        let b = f.dot(d);
        let c = f.dot(f) - self.radius * self.radius;
        let closest = f - (b / a) * d;
        let l = closest.length();
        let disc = a * (self.radius + l) * (self.radius - l);
        if disc < 0.0 {
            return [None, None];
        }
        let root = disc.sqrt();
        let q = -(b + root.copysign(b));
        let (mut t0, mut t1) = (q / a, c / q);
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
        }
        let within = |t: f32| t >= ray.tmin && t <= tmax;
        [
            within(t0).then_some(t0),
            (within(t1) && t1 != t0).then_some(t1),
        ]
    }

    /// Outward unit normal at the hit distance `t`.
    pub fn normal_at(&self, origin: Vec3, dir: Vec3, t: f32) -> Vec3 {
        let p = (origin - self.center) + t * dir;
        let n = p / self.radius;
        n.try_normalize().unwrap_or(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ray::Ray;

    #[test]
    fn near_and_far_roots() {
        let s = Sphere {
            center: Vec3::new(0.0, 0.0, -5.0),
            radius: 1.0,
        };
        let r = PreparedRay::new(&Ray::new(Vec3::ZERO, -Vec3::Z, 0.0, f32::INFINITY)).unwrap();
        assert_eq!(s.intersect(&r, r.tmax), Some(4.0));
        let r = PreparedRay::new(&Ray::new(s.center, -Vec3::Z, 0.0, f32::INFINITY)).unwrap();
        assert_eq!(s.intersect(&r, r.tmax), Some(1.0));
        let r = PreparedRay::new(&Ray::new(Vec3::ZERO, Vec3::Z, 0.0, f32::INFINITY)).unwrap();
        assert_eq!(s.intersect(&r, r.tmax), None);
    }

    #[test]
    fn hits_are_both_roots_in_range_and_a_tangent_once() {
        let s = Sphere {
            center: Vec3::new(0.0, 0.0, -5.0),
            radius: 1.0,
        };
        let through = |o: Vec3, tmax: f32| {
            let r = PreparedRay::new(&Ray::new(o, -Vec3::Z, 0.0, tmax)).unwrap();
            s.hits(&r, r.tmax)
        };
        // Closed forms: the line x = y = 0 meets the sphere at z = -4 and z = -6.
        assert_eq!(through(Vec3::ZERO, f32::INFINITY), [Some(4.0), Some(6.0)]);
        assert_eq!(through(Vec3::ZERO, 5.0), [Some(4.0), None]);
        assert_eq!(through(s.center, f32::INFINITY), [None, Some(1.0)]);
        // x = 1 touches it at z = -5 only.
        assert_eq!(through(Vec3::X, f32::INFINITY), [Some(5.0), None]);
    }
}
