//! Rays, and the per-ray constants the traversal and the primitive tests share.

use glam::{BVec3A, Vec3, Vec3A};

/// A ray `origin + t * dir` restricted to `t` in `[tmin, tmax]`.
///
/// `dir` need not be unit length; `t` is measured in units of `dir`. Build rays with
/// [`Ray::new`], which turns `-0.0` direction components into `+0.0`. (The queries normalise
/// the sign of zero again themselves, so a ray built as a struct literal is also safe.)
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Where the ray starts (at `t = 0`).
    pub origin: Vec3,
    /// The direction; any non-zero finite vector.
    pub dir: Vec3,
    /// Smallest accepted hit distance.
    pub tmin: f32,
    /// Largest accepted hit distance (may be `f32::INFINITY`).
    pub tmax: f32,
    /// The ray leaves a surface (a shadow, reflection or refraction ray): a triangle hit then
    /// needs `t` above its own rounding error (pbrt-v4's deltaT), so the ray cannot find the
    /// surface it leaves, or a face coplanar with it, at a `t` that is only rounding noise.
    /// Eye rays leave no surface and accept every hit in `[tmin, tmax]`, however close.
    pub spawned: bool,
}

impl Ray {
    /// Creates a ray, normalising the sign of zero direction components (`-0.0 -> +0.0`).
    #[inline]
    pub fn new(origin: Vec3, dir: Vec3, tmin: f32, tmax: f32) -> Ray {
        Ray {
            origin,
            dir: positive_zero(dir),
            tmin,
            tmax,
            spawned: false,
        }
    }

    /// A ray leaving a surface (see [`Ray::spawned`](Ray#structfield.spawned)).
    #[inline]
    pub fn spawned(origin: Vec3, dir: Vec3, tmin: f32, tmax: f32) -> Ray {
        Ray {
            spawned: true,
            ..Ray::new(origin, dir, tmin, tmax)
        }
    }

    /// The point at distance `t` along the ray: `origin + t * dir`.
    #[inline]
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + t * self.dir
    }
}

/// `-0.0 + 0.0 == +0.0` in round-to-nearest, and every other value is unchanged.
/// (The compiler may not fold `x + 0.0` away, precisely because of `-0.0`.)
#[inline(always)]
pub(crate) fn positive_zero(v: Vec3) -> Vec3 {
    v + Vec3::ZERO
}

/// The constants of one query: inverse direction for the slab test and the axis
/// permutation and shear of the watertight triangle test.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PreparedRay {
    pub origin: Vec3,
    pub dir: Vec3,
    /// The origin, for the slab test.
    pub origin_a: Vec3A,
    /// `1 / dir` per axis; `+inf` for zero components (their sign is normalised to `+0`).
    pub inv_dir_a: Vec3A,
    /// Per axis: is the direction negative, so the slab is entered through its max plane?
    pub dir_neg_a: BVec3A,
    /// Reject triangle hits within their own rounding error of t = 0 (see [`Ray::spawned`]).
    pub spawned: bool,
    pub tmin: f32,
    /// `min(ray.tmax, f32::MAX)`: a finite bound makes slabs "hit at +inf" miss.
    pub tmax: f32,
    /// The axis permutation `[kx, ky, kz]` of the watertight test.
    pub k: [usize; 3],
    /// The shear `[sx, sy, sz]` of the watertight test (the non-trivial entries of `shear`).
    pub s: [f32; 3],
}

impl PreparedRay {
    /// `None` for rays that cannot hit anything: zero, NaN or infinite direction or origin,
    /// NaN bounds or an empty interval.
    #[inline(always)]
    pub fn new(ray: &Ray) -> Option<PreparedRay> {
        let dir = positive_zero(ray.dir);
        let origin = ray.origin;
        let tmax = ray.tmax.min(f32::MAX);
        // NaN tmin/tmax fail these comparisons.
        let valid = dir.is_finite()
            && dir != Vec3::ZERO
            && origin.is_finite()
            && ray.tmin <= tmax
            && !ray.tmin.is_nan()
            && !tmax.is_nan();
        if !valid {
            return None;
        }
        let d = dir.to_array();
        let inv_dir = [1.0 / d[0], 1.0 / d[1], 1.0 / d[2]];
        let dir_neg = [d[0] < 0.0, d[1] < 0.0, d[2] < 0.0];
        let abs = dir.abs();
        let kz = if abs.x >= abs.y && abs.x >= abs.z {
            0
        } else if abs.y >= abs.z {
            1
        } else {
            2
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        // Keep the winding (sign of det) independent of the direction's sign.
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        // The shear from the slab test's reciprocal instead of three more divisions: any
        // constants serve, as long as every triangle a ray meets is sheared with the same
        // ones (that is what keeps shared edges watertight), and `d[kz]`, the largest
        // component, is never 0 here.
        let sz = inv_dir[kz];
        let (sx, sy) = (d[kx] * sz, d[ky] * sz);
        Some(PreparedRay {
            origin,
            dir,
            k: [kx, ky, kz],
            s: [sx, sy, sz],
            origin_a: origin.into(),
            inv_dir_a: Vec3A::from(inv_dir),
            dir_neg_a: BVec3A::new(dir_neg[0], dir_neg[1], dir_neg[2]),
            tmin: ray.tmin,
            spawned: ray.spawned,
            tmax,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn new_turns_negative_zero_positive() {
        let r = Ray::new(Vec3::ZERO, Vec3::new(-0.0, 0.0, -1.0), 0.0, 1.0);
        assert!(r.dir.x.is_sign_positive());
        assert!(r.dir.y.is_sign_positive());
        assert_eq!(r.dir.z, -1.0);
    }

    #[test]
    fn prepared_rejects_bad_rays() {
        let o = Vec3::ZERO;
        assert!(PreparedRay::new(&Ray::new(o, Vec3::ZERO, 0.0, 1.0)).is_none());
        assert!(PreparedRay::new(&Ray::new(o, Vec3::X, 2.0, 1.0)).is_none());
        assert!(PreparedRay::new(&Ray::new(o, Vec3::X, f32::NAN, 1.0)).is_none());
        assert!(PreparedRay::new(&Ray::new(o, Vec3::splat(f32::NAN), 0.0, 1.0)).is_none());
        let p = PreparedRay::new(&Ray::new(o, Vec3::new(-0.0, 0.0, -1.0), 0.0, 1.0)).unwrap();
        assert_eq!(p.inv_dir_a.x, f32::INFINITY);
        assert_eq!((p.k[2], p.s[2]), (2, -1.0));
    }
}
