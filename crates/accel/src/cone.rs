//! Ray/open-cone intersection (NFF's `c` primitive: a cone frustum or cylinder without end
//! caps), written for this crate after the quadratic formulations of pbrt-v4 (`Cylinder`,
//! `Sphere`: `q = -(b + sign(b) sqrt(disc))`, roots `q / a` and `c / q`) and of Haines,
//! Günther, Akenine-Möller, "Precision Improvements for Ray/Sphere Intersection", Ray
//! Tracing Gems, ch. 7 (2019): the discriminant rewritten so that it does not cancel.
//!
//! # Local frame
//!
//! `w` is the unit axis from base to apex, `e1` the world axis least parallel to `w` (X, then
//! Y, then Z on ties) made perpendicular to `w` and normalised, `e2 = w x e1`. In local
//! coordinates `(x, y, z) = (p - base) . (e1, e2, w)` the surface is
//! `x^2 + y^2 = s(z)^2` with `s(z) = r0 + k z`, `k = (r1 - r0) / h`, `0 <= z <= h`.
//!
//! # The quadratic
//!
//! With the ray's local origin `(x1, y1, z1)` and direction `(x2, y2, z2)`, `s1 = s(z1)` and
//! `s2 = k z2`, the surface is `(x,y,s) . (x,y,s) = 0` in the metric `diag(1, 1, -1)`:
//! `a = x2^2 + y2^2 - s2^2`, `b = x1 x2 + y1 y2 - s1 s2` (half the linear coefficient),
//! `c = x1^2 + y1^2 - s1^2`. The Lagrange identity in that metric gives the discriminant
//! without the cancellation of `b^2 - a c` (which loses everything when the origin is far
//! from a thin cone):
//!
//! `b^2 - a c = (s1 x2 - s2 x1)^2 + (s1 y2 - s2 y1)^2 - (x1 y2 - y1 x2)^2`,
//!
//! which for a cylinder (`s2 = 0`, `s1 = r`) is pbrt-v4's `r^2 |d_xy|^2 - |o_xy x d_xy|^2`.
//! The roots are `t0 = q / a`, `t1 = c / q` with `q = -(b + sign(b) sqrt(disc))`, which
//! never subtracts nearly equal numbers. For a cone `a = 0` (a ray parallel to a generator
//! line) this form degrades gracefully into the linear root `t = -c / (2 b) = c / q` while
//! `q / a` becomes infinite and is rejected; for a cylinder `a = 0` means a ray parallel to
//! the axis, which never hits (or lies in the surface: infinitely many hits, reported as none).
//!
//! The transform into the local frame and the quadratic are evaluated in f64 from the f32
//! inputs: the products of f32 numbers are then exact, so the 2x2 determinants above are
//! correctly rounded (what Kahan's FMA difference of products achieves in f32, without
//! depending on hardware FMA), and the local coordinates of a ray far from the cone keep
//! their digits. The rounded f32 frame is orthonormal to ~1e-7; since `t` is invariant
//! under the (linear) change of frame, that only perturbs the surface by ~1e-7 (h + r).

use std::f64::consts::TAU;

use glam::{DVec3, Vec3};

use crate::ray::PreparedRay;

/// An open cone frustum as the hot loop sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Cone {
    pub base: Vec3,
    /// Local frame, see the module doc: `e1` (v = 0), `e2`, `w` (the axis).
    pub frame: [Vec3; 3],
    pub height: f32,
    pub base_radius: f32,
    /// `(apex_radius - base_radius) / height`.
    pub slope: f32,
    /// Bounds, computed once at construction.
    pub min: Vec3,
    pub max: Vec3,
}

/// The reference direction of `w`: the world axis least parallel to it (X, Y, Z on ties),
/// made perpendicular and normalised.
fn reference_dir(w: DVec3) -> DVec3 {
    let a = w.abs();
    let axis = if a.x <= a.y && a.x <= a.z {
        DVec3::X
    } else if a.y <= a.z {
        DVec3::Y
    } else {
        DVec3::Z
    };
    (axis - axis.dot(w) * w).normalize()
}

impl Cone {
    /// The cone from `base` to `apex`; `None` when the axis cannot be normalised or the
    /// slope is not finite. The radii are assumed validated (finite, >= 0, not both 0).
    pub fn new(base: Vec3, base_radius: f32, apex: Vec3, apex_radius: f32) -> Option<Cone> {
        let d = apex.as_dvec3() - base.as_dvec3();
        let len = d.length();
        if !(len > 0.0 && len.is_finite()) {
            return None;
        }
        let w = d / len;
        let e1 = reference_dir(w);
        let e2 = w.cross(e1);
        let height = len as f32;
        let slope = (apex_radius - base_radius) / height;
        if !(height > 0.0 && height.is_finite() && slope.is_finite()) {
            return None;
        }
        // The exact box of the two end discs: a disc of radius r, centre c and unit axis w
        // extends r sqrt(1 - w_i^2) = r sqrt(w_j^2 + w_k^2) along axis i.
        let across = DVec3::new(
            (w.y * w.y + w.z * w.z).sqrt(),
            (w.x * w.x + w.z * w.z).sqrt(),
            (w.x * w.x + w.y * w.y).sqrt(),
        );
        let (b, a) = (base.as_dvec3(), apex.as_dvec3());
        let (eb, ea) = (across * base_radius as f64, across * apex_radius as f64);
        let lo = (b - eb).min(a - ea);
        let hi = (b + eb).max(a + ea);
        // Padded like spheres: a few ulps of the coordinates and of the cone's size, so the
        // box holds every point the f32 rounding of the inputs can make the test report.
        let size = base_radius.max(apex_radius) as f64 + len;
        let pad = b.abs().max(a.abs()) * 1e-6 + DVec3::splat(size * 2e-6);
        Some(Cone {
            base,
            frame: [e1.as_vec3(), e2.as_vec3(), w.as_vec3()],
            height,
            base_radius,
            slope,
            min: (lo - pad).as_vec3(),
            max: (hi + pad).as_vec3(),
        })
    }

    /// Bounds `(min, max)` of the surface, padded.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        (self.min, self.max)
    }

    /// `v` in the local frame, in f64.
    #[inline(always)]
    fn local(&self, v: DVec3) -> DVec3 {
        let [e1, e2, w] = self.frame.map(|e| e.as_dvec3());
        DVec3::new(v.dot(e1), v.dot(e2), v.dot(w))
    }

    /// The nearer root with `0 <= z <= h` and `t` in `[ray.tmin, tmax]`, else the farther
    /// one (a ray entering through an open end hits the inside).
    #[inline(always)]
    pub fn intersect(&self, ray: &PreparedRay, tmax: f32) -> Option<f32> {
        let [near, far] = self.hits(ray, tmax);
        near.or(far)
    }

    /// Both roots with `0 <= z <= h` and `t` in `[ray.tmin, tmax]`, nearer first; a double
    /// root once.
    #[inline(always)]
    pub fn hits(&self, ray: &PreparedRay, tmax: f32) -> [Option<f32>; 2] {
        let o = self.local(ray.origin.as_dvec3() - self.base.as_dvec3());
        let d = self.local(ray.dir.as_dvec3());
        let k = self.slope as f64;
        let s1 = self.base_radius as f64 + k * o.z;
        let s2 = k * d.z;
        let a = d.x * d.x + d.y * d.y - s2 * s2;
        let b = o.x * d.x + o.y * d.y - s1 * s2;
        if a == 0.0 && (b == 0.0 || k == 0.0) {
            // Cylinder with the ray parallel to the axis, or a degenerate linear equation.
            return [None, None];
        }
        let c = o.x * o.x + o.y * o.y - s1 * s1;
        let da = s1 * d.x - s2 * o.x;
        let db = s1 * d.y - s2 * o.y;
        let dc = o.x * d.y - o.y * d.x;
        let disc = da * da + db * db - dc * dc;
        if disc < 0.0 {
            return [None, None];
        }
        let q = -(b + disc.sqrt().copysign(b));
        let (mut t0, mut t1) = (q / a, c / q);
        // NaN (0/0) sorts last and fails every range test below.
        if t0 > t1 || t0.is_nan() {
            std::mem::swap(&mut t0, &mut t1);
        }
        let h = self.height as f64;
        let accept = |t: f64| {
            let z = o.z + t * d.z;
            let tf = t as f32;
            ((0.0..=h).contains(&z) && tf >= ray.tmin && tf <= tmax).then_some(tf)
        };
        let near = accept(t0);
        let far = accept(t1).filter(|&t| near != Some(t));
        [near, far]
    }

    /// `(u, v, ng)` at the hit distance `t`: axial fraction, angle / 2 pi from `e1` towards
    /// `e2`, and the unit outward normal.
    pub fn surface_at(&self, origin: Vec3, dir: Vec3, t: f32) -> (f32, f32, Vec3) {
        let o = self.local(origin.as_dvec3() - self.base.as_dvec3());
        let d = self.local(dir.as_dvec3());
        let p = o + t as f64 * d;
        let rho = (p.x * p.x + p.y * p.y).sqrt();
        let (cx, cy) = if rho > 0.0 {
            (p.x / rho, p.y / rho)
        } else {
            (1.0, 0.0)
        };
        let [e1, e2, w] = self.frame.map(|e| e.as_dvec3());
        let n = (cx * e1 + cy * e2 - self.slope as f64 * w)
            .normalize()
            .as_vec3();
        let u = (p.z / self.height as f64).clamp(0.0, 1.0) as f32;
        let mut v = (p.y.atan2(p.x) / TAU) as f32;
        if v < 0.0 {
            v += 1.0;
        }
        if v >= 1.0 {
            v = 0.0;
        }
        (u, v, n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ray::Ray;

    fn prep(o: Vec3, d: Vec3) -> PreparedRay {
        PreparedRay::new(&Ray::new(o, d, 0.0, f32::INFINITY)).unwrap()
    }

    #[test]
    fn cylinder_frame_and_roots() {
        let c = Cone::new(Vec3::ZERO, 2.0, Vec3::new(0.0, 0.0, 3.0), 2.0).unwrap();
        assert_eq!(c.frame, [Vec3::X, Vec3::Y, Vec3::Z]);
        let r = prep(Vec3::new(10.0, 0.0, 1.0), -Vec3::X);
        assert_eq!(c.intersect(&r, r.tmax), Some(8.0));
        let (u, v, n) = c.surface_at(r.origin, r.dir, 8.0);
        assert_eq!((v, n), (0.0, Vec3::X));
        assert!((u - 1.0 / 3.0).abs() < 1e-7);
        let r = prep(Vec3::new(0.0, 0.0, 1.0), Vec3::Y);
        assert_eq!(c.intersect(&r, r.tmax), Some(2.0));
        let (_, v, n) = c.surface_at(r.origin, r.dir, 2.0);
        assert_eq!((v, n), (0.25, Vec3::Y));
        let r = prep(Vec3::new(0.5, 0.0, -1.0), Vec3::Z);
        assert_eq!(c.intersect(&r, r.tmax), None);
    }

    #[test]
    fn cone_box_is_the_box_of_the_discs() {
        let c = Cone::new(Vec3::ZERO, 1.0, Vec3::new(0.0, 0.0, 2.0), 0.5).unwrap();
        let (lo, hi) = c.bounds();
        assert!((lo - Vec3::new(-1.0, -1.0, 0.0)).abs().max_element() < 1e-5);
        assert!((hi - Vec3::new(1.0, 1.0, 2.0)).abs().max_element() < 1e-5);
        assert!(lo.cmple(Vec3::new(-1.0, -1.0, 0.0)).all());
        assert!(hi.cmpge(Vec3::new(1.0, 1.0, 2.0)).all());
    }
}
