//! What a ray can see: inside-only shapes and cut-out texels passed through, and shadow rays
//! filtered by transparent occluders.

use super::{RayKind, Tracer, MAX_SHADOW_CROSSINGS};
use crate::light::LightSample;
use crate::offset::{offset_origin, SHADOW_TMAX_FRACTION};
use glam::Vec3;
use whitted_accel::{Hit, Ray};
use whitted_scene::Shape;

impl<'s> Tracer<'s> {
    /// The nearest hit the ray can see. Shapes with NFF's negative radii show only their
    /// inside: a ray arriving from outside passes through them, as through the texels a
    /// `map_d` cuts out (at most [`MAX_SHADOW_CROSSINGS`] such surfaces per ray, so no ray can
    /// loop).
    #[inline(always)]
    pub(super) fn closest_visible(&self, ray: &Ray, kind: RayKind) -> Option<Hit> {
        self.record(kind, ray);
        let hit = self.accel.closest_hit(ray)?;
        if !self.any_pass_through || !self.passes(ray, &hit) {
            return Some(hit);
        }
        self.beyond_passed(ray, hit, kind)
    }

    /// [`Tracer::closest_visible`], written into `out` (see [`Accel::closest_hit_into`]).
    #[inline(always)]
    pub(super) fn closest_visible_into(&self, ray: &Ray, out: &mut Option<Hit>) {
        self.record(RayKind::Eye, ray);
        self.accel.closest_hit_into(ray, out);
        if self.any_pass_through {
            self.visible_into(ray, out);
        }
    }

    /// The rest of [`Tracer::closest_visible_into`] for scenes with inside-only shapes, out of
    /// line so the common loop never copies the hit it has just stored.
    #[cold]
    #[inline(never)]
    pub(super) fn visible_into(&self, ray: &Ray, out: &mut Option<Hit>) {
        if let Some(hit) = *out {
            if self.passes(ray, &hit) {
                *out = self.beyond_passed(ray, hit, RayKind::Eye);
            }
        }
    }

    /// [`Tracer::closest_visible`] once the first hit is one rays pass (the outside of an
    /// inside-only shape, a cut-out texel), kept out of line: most scenes have none.
    #[cold]
    #[inline(never)]
    pub(super) fn beyond_passed(&self, ray: &Ray, hit: Hit, kind: RayKind) -> Option<Hit> {
        let mut ray = *ray;
        let mut hit = hit;
        for _ in 0..MAX_SHADOW_CROSSINGS {
            // From outside (against the outward normal): continue just beyond the surface.
            let surface = self.surface(&ray, &hit);
            let from = offset_origin(surface.point, surface.error, -surface.geometric);
            let travelled = (from - ray.origin).length();
            let tmax = if ray.tmax.is_finite() {
                (ray.tmax - travelled / ray.dir.length()).max(0.0)
            } else {
                f32::INFINITY
            };
            ray = Ray::spawned(from, ray.dir, 0.0, tmax);
            self.record(kind, &ray);
            hit = self.accel.closest_hit(&ray)?;
            if !self.passes(&ray, &hit) {
                return Some(hit);
            }
        }
        None
    }

    /// Whether the ray passes through the hit: the outside of a shape that shows only its
    /// inside (NFF's negative radii), or a texel its material's `map_d` cuts out.
    #[inline]
    pub(super) fn passes(&self, ray: &Ray, hit: &Hit) -> bool {
        let inside_only = match &self.object(hit).shape {
            Shape::Sphere(sphere) => sphere.inside,
            Shape::Cone(cone) => cone.inside,
            Shape::Mesh(_) | Shape::Instance(_) => false,
        };
        (inside_only && ray.dir.dot(hit.ng) <= 0.0) || self.cut_out(ray, hit)
    }

    /// How much of a light reaches `origin`: 1 unobstructed, 0 behind an opaque object, and
    /// the product of the `transparency` of every transparent surface crossed otherwise (with
    /// `transparent_shadows`; without it any occluder blocks).
    pub(super) fn transmittance(&self, origin: Vec3, sample: &LightSample) -> Vec3 {
        let tmax = if sample.distance.is_finite() {
            let target = origin + sample.to_light * sample.distance;
            ((target - origin).length() * SHADOW_TMAX_FRACTION).max(0.0)
        } else {
            f32::INFINITY
        };
        let ray = Ray::spawned(origin, sample.to_light, 0.0, tmax);
        let filtered = self.any_transparent && self.scene.lighting.transparent_shadows;
        if !filtered && !self.any_pass_through {
            self.record(RayKind::Shadow, &ray);
            return if self.accel.occluded(&ray) {
                Vec3::ZERO
            } else {
                Vec3::ONE
            };
        }
        // One walk over every surface on the segment, in no order: the product of the
        // transparencies does not depend on it. A point reported twice (both triangles of
        // an edge, of one mesh or of two that meet there; a triangle the build split) is
        // one crossing.
        let mut filter = Vec3::ONE;
        let mut crossed = [0.0f32; MAX_SHADOW_CROSSINGS];
        let mut crossings = 0;
        let mut visits = 0;
        let blocked = self.accel.each_hit(&ray, |hit| {
            visits += 1;
            if self.passes(&ray, hit) {
                return false;
            }
            if !filtered {
                return true;
            }
            let seen = crossed[..crossings].iter().any(|&t| same_point(t, hit.t));
            if seen {
                return false;
            }
            if crossings == crossed.len() {
                return true;
            }
            crossed[crossings] = hit.t;
            crossings += 1;
            filter *= self.material(self.object(hit)).transparency;
            filter.max_element() <= 0.0
        });
        self.record_walk(&ray, blocked.then_some(visits));
        if blocked {
            Vec3::ZERO
        } else {
            filter
        }
    }
}

/// Whether two distances along one ray are the same point within the rounding of the
/// triangle test: a few ulps of the larger, whatever the scene's scale.
#[inline]
fn same_point(a: f32, b: f32) -> bool {
    (a - b).abs() <= 16.0 * f32::EPSILON * a.max(b)
}
