//! The Whitted recursion above the local model: reflected and refracted rays.

use super::{RayKind, SurfacePoint, Tracer};
use crate::offset::offset_origin;
use crate::optics::{fresnel, reflect, refract};
use crate::stats::RayStats;
use crate::texture::Differential;
use glam::Vec3;
use whitted_accel::{Hit, Ray};

impl<'s> Tracer<'s> {
    /// The colour a secondary ray brings back: the background where it escapes.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn trace(
        &self,
        ray: &Ray,
        kind: RayKind,
        diff: Option<&Differential>,
        depth: u32,
        weight: Vec3,
        budget: &mut u32,
        stats: &mut RayStats,
    ) -> Vec3 {
        match self.closest_visible(ray, kind) {
            None => self.scene.image.background,
            Some(hit) => {
                let surface = self.surface(ray, &hit);
                self.radiance(ray, &hit, &surface, diff, depth, weight, budget, stats)
            }
        }
    }

    /// Local shading plus the reflected and transmitted rays at one hit. `diff` is the ray's
    /// differentials where textures need them; `weight` is what this hit's colour is
    /// multiplied by on its way to the pixel (adaptive depth); `budget` the rays the eye ray's
    /// tree may still cast ([`crate::MAX_TREE_RAYS`]).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn radiance(
        &self,
        ray: &Ray,
        hit: &Hit,
        surface: &SurfacePoint,
        diff: Option<&Differential>,
        depth: u32,
        weight: Vec3,
        budget: &mut u32,
        stats: &mut RayStats,
    ) -> Vec3 {
        let primary = depth == 1;
        let mut color = self.shade(ray, hit, surface, primary, diff, stats);
        let material = self.material(self.object(hit));
        let reflects = material.reflectivity != Vec3::ZERO;
        let transmits = material.transparency != Vec3::ZERO;
        if depth >= self.scene.lighting.max_depth || !(reflects || transmits) {
            return color;
        }
        let d = ray.dir.normalize();
        let n = surface.incident;
        // Inside or outside is decided by the geometric normal; the medium outside is vacuum.
        let eta = if surface.back_face {
            material.ior
        } else {
            1.0 / material.ior
        };
        let transmitted = if transmits { refract(d, n, eta) } else { None };
        let (mut kr, mut kt) = (material.reflectivity, material.transparency);
        if material.fresnel {
            let f = fresnel(self.scene.lighting.fresnel, -d.dot(n), eta);
            kr *= f;
            kt *= 1.0 - f;
        }
        if transmits && transmitted.is_none() {
            // Total internal reflection: what would have been transmitted is reflected.
            kr = material.reflectivity + material.transparency;
            kt = Vec3::ZERO;
        }
        // Differentials go on with the spawned rays only where the scene follows them.
        let diff = diff.filter(|_| self.scene.lighting.ray_differentials);
        let change = diff.map(|d| (d, self.surface_change(ray, hit, surface, d)));
        let threshold = self.scene.lighting.adaptive_threshold;
        let below = |w: Vec3| (weight * w).max_element() < threshold;
        let geometric = surface.geometric;

        // SPD rule: a reflection ray from every hit on a reflective or transmitting surface.
        if below(kr) {
            stats.adaptive_saved += 1;
        } else if *budget == 0 {
            stats.budget_cut += 1;
        } else {
            *budget -= 1;
            let mut r = reflect(d, n);
            if r.dot(geometric) <= 0.0 {
                // An interpolated normal can send the mirror ray into the surface; mirror
                // about the true surface instead.
                r = reflect(d, geometric);
            }
            stats.reflection += 1;
            let origin = offset_origin(surface.point, surface.error, geometric);
            let child = Ray::spawned(origin, r, 0.0, f32::INFINITY);
            let child_diff = change.map(|(d, (dp, dn))| d.reflected(dp, ray.dir, n, dn));
            let seen = self.trace(
                &child,
                RayKind::Reflection,
                child_diff.as_ref(),
                depth + 1,
                weight * kr,
                budget,
                stats,
            );
            color += kr * seen;
        }
        if let Some(mut t) = transmitted {
            if below(kt) {
                stats.adaptive_saved += 1;
            } else if *budget == 0 {
                stats.budget_cut += 1;
            } else {
                *budget -= 1;
                if t.dot(geometric) >= 0.0 {
                    t = refract(d, geometric, eta).unwrap_or(d);
                }
                stats.refraction += 1;
                let origin = offset_origin(surface.point, surface.error, -geometric);
                let child = Ray::spawned(origin, t, 0.0, f32::INFINITY);
                let child_diff =
                    change.map(|(d, (dp, dn))| d.refracted(dp, ray.dir, n, dn, eta, t));
                let seen = self.trace(
                    &child,
                    RayKind::Refraction,
                    child_diff.as_ref(),
                    depth + 1,
                    weight * kt,
                    budget,
                    stats,
                );
                color += kt * seen;
            }
        }
        color
    }
}
