//! Instances: a bottom-level [`Accel`] placed in the top level by an affine transform.
//!
//! The top level stores, per instance, the inverse transform rays are taken into the bottom
//! level with and the matrix that takes the bottom level's normals back. The direction is
//! transformed without normalising, so `t` measures the same point in both spaces and one
//! running `tmax` serves both levels. The bottom level sees one transformed ray for all its
//! triangles, so its watertightness holds per instance as it does for a flat mesh.

use std::sync::Arc;

use glam::{Affine3A, DVec3, Mat3A, Vec3};
use obvhs::aabb::Aabb;

use crate::{ray::PreparedRay, Accel, AccelError, GeomId, Hit, Ray};

/// One placed bottom level, as the top level's leaves hold it.
#[derive(Clone, Debug)]
pub(crate) struct Instance {
    /// World to the bottom level's (object) coordinates.
    pub to_object: Affine3A,
    /// Object-space normals to world space: the transpose of `to_object`'s linear part
    /// (the inverse transpose of the instance's own).
    pub normal_to_world: Mat3A,
    /// The shared bottom level.
    pub bottom: Arc<Accel>,
    /// The id its hits report.
    pub geom: GeomId,
    /// A group ([`crate::AccelBuilder::add_group`]): placed at the identity, so rays go in
    /// untouched and hits come out as the bottom level reports them, its own ids kept.
    pub passthrough: bool,
}

/// Checks an instance transform and returns its inverse: finite, invertible, with a finite
/// inverse (a transform whose determinant underflows f32 is refused, not approximated).
pub(crate) fn inverse_of(to_world: &Affine3A) -> Result<Affine3A, AccelError> {
    let refuse = || AccelError::InvalidTransform {
        matrix: to_world.to_cols_array(),
    };
    if !to_world.is_finite() {
        return Err(refuse());
    }
    let det = to_world.matrix3.determinant();
    if det == 0.0 || !det.is_finite() {
        return Err(refuse());
    }
    let inverse = to_world.inverse();
    if !inverse.is_finite() {
        return Err(refuse());
    }
    Ok(inverse)
}

/// The world box of `bottom`'s bounds placed by `to_world`: the eight corners transformed in
/// f64 and the result rounded outward, so the box holds the exactly transformed bounds.
pub(crate) fn world_bounds(bottom: (Vec3, Vec3), to_world: &Affine3A) -> Aabb {
    let m = to_world.matrix3;
    let t = DVec3::from(Vec3::from(to_world.translation));
    let cols = [m.x_axis, m.y_axis, m.z_axis].map(|c| DVec3::from(Vec3::from(c)));
    let (lo, hi) = (bottom.0.as_dvec3(), bottom.1.as_dvec3());
    let mut min = DVec3::splat(f64::INFINITY);
    let mut max = DVec3::splat(f64::NEG_INFINITY);
    for corner in 0..8 {
        let pick = |axis: usize, a: f64, b: f64| if corner >> axis & 1 == 0 { a } else { b };
        let p = DVec3::new(
            pick(0, lo.x, hi.x),
            pick(1, lo.y, hi.y),
            pick(2, lo.z, hi.z),
        );
        let w = cols[0] * p.x + cols[1] * p.y + cols[2] * p.z + t;
        min = min.min(w);
        max = max.max(w);
    }
    let down = |x: f64| (x as f32).next_down();
    let up = |x: f64| (x as f32).next_up();
    Aabb::new(
        Vec3::new(down(min.x), down(min.y), down(min.z)).into(),
        Vec3::new(up(max.x), up(max.y), up(max.z)).into(),
    )
}

impl Instance {
    /// The query's ray in the bottom level's coordinates, bounded by `tmax`.
    #[inline(always)]
    fn object_ray(&self, r: &PreparedRay, tmax: f32) -> Ray {
        if self.passthrough {
            return Ray {
                origin: r.origin,
                dir: r.dir,
                tmin: r.tmin,
                tmax,
                spawned: r.spawned,
            };
        }
        Ray {
            origin: self.to_object.transform_point3(r.origin),
            dir: self.to_object.transform_vector3(r.dir),
            tmin: r.tmin,
            tmax,
            spawned: r.spawned,
        }
    }

    /// The bottom level's nearest hit within `tmax`, its normal still in object space.
    #[inline(always)]
    pub fn nearest(&self, r: &PreparedRay, tmax: f32) -> Option<Hit> {
        let mut out = None;
        self.bottom
            .closest_hit_into(&self.object_ray(r, tmax), &mut out);
        out
    }

    /// Every bottom-level hit within `tmax`, reported in world space, to `visit` (see
    /// [`Accel::each_hit`]); whether `visit` stopped the walk.
    pub fn each_hit(
        &self,
        r: &PreparedRay,
        tmax: f32,
        visit: &mut dyn FnMut(&Hit) -> bool,
    ) -> bool {
        self.bottom
            .each_hit_dyn(&self.object_ray(r, tmax), &mut |hit| {
                visit(&self.to_world(*hit))
            })
    }

    /// Whether the bottom level has a hit within `tmax`.
    #[inline(always)]
    pub fn occluded(&self, r: &PreparedRay, tmax: f32) -> bool {
        self.bottom.occluded(&self.object_ray(r, tmax))
    }

    /// A bottom-level hit reported in world space: this instance's id, the unit normal
    /// taken back by the inverse transpose (so a mirroring transform keeps the outward side).
    #[inline(always)]
    pub fn to_world(&self, hit: Hit) -> Hit {
        if self.passthrough {
            return hit;
        }
        let n = self.normal_to_world * glam::Vec3A::from(hit.ng);
        Hit {
            geom: self.geom,
            ng: Vec3::from(n.normalize_or(glam::Vec3A::Z)),
            ..hit
        }
    }
}
