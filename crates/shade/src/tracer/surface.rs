//! A hit made a surface point: its position and error bound, its normals and side.

use super::Tracer;
use crate::offset::{gamma, interpolation_error};
use glam::{Vec3, Vec3A};
use whitted_accel::{Hit, Ray};
use whitted_scene::{Mesh, ShadingMode, Shape};

/// A point on a surface, ready to shade.
#[derive(Clone, Copy, Debug)]
pub(super) struct SurfacePoint {
    pub(super) point: Vec3,
    /// Conservative bound on the floating-point error of `point`, per axis.
    pub(super) error: Vec3,
    /// Where shadow rays leave from: `point`, or with the shadow-terminator fix the point
    /// lifted onto the smooth surface the vertex normals imply.
    pub(super) shadow_point: Vec3,
    /// Unit geometric normal, flipped toward the incoming ray.
    pub(super) geometric: Vec3,
    /// Unit shading normal (interpolated or exact), flipped for two-sided back faces: the
    /// normal the reflection model sees.
    pub(super) shading: Vec3,
    /// The shading normal turned to the incident side, for mirror and refraction directions.
    pub(super) incident: Vec3,
    /// The ray arrived from the back of the surface (against its outward normal).
    pub(super) back_face: bool,
    /// A back face under two-sided lighting: lit with the negated normal and the back material.
    pub(super) back_lit: bool,
}

impl<'s> Tracer<'s> {
    pub(super) fn surface(&self, ray: &Ray, hit: &Hit) -> SurfacePoint {
        self.surface_with::<true>(ray, hit)
    }

    /// The surface point of a hit. Without `SPAWNS` (no ray will leave it) `error` is zero,
    /// `shadow_point` is `point` and `incident` is `shading`: nothing reads them.
    #[inline(always)]
    pub(super) fn surface_with<const SPAWNS: bool>(&self, ray: &Ray, hit: &Hit) -> SurfacePoint {
        let object = self.object(hit);
        let mut outward = hit.ng;
        let smooth = self.scene.lighting.shading == ShadingMode::Phong;
        let (point, error, shading, shadow_point) = match &object.shape {
            Shape::Mesh(mesh) => {
                let [i0, i1, i2] = mesh.indices[hit.prim as usize];
                let weights = [1.0 - hit.u - hit.v, hit.u, hit.v];
                let vertices = [i0, i1, i2].map(|i| mesh.positions[i as usize]);
                let normals = [i0, i1, i2].map(|i| mesh.normals[i as usize]);
                // Recomputed from the barycentrics rather than origin + t*dir: its error is
                // bounded by the vertices alone, whatever the ray's length. (On SIMD vectors:
                // the same operations in the same order as on Vec3, in fewer instructions.)
                let [w0, w1, w2] = weights;
                let [p0, p1, p2] = vertices.map(Vec3A::from);
                let [n0, n1, n2] = normals.map(Vec3A::from);
                let point = Vec3::from(w0 * p0 + w1 * p1 + w2 * p2);
                let shading = Vec3::from((w0 * n0 + w1 * n1 + w2 * n2).normalize_or(hit.ng.into()));
                // Only shadow rays leave from the lifted point: without shadows it is not
                // worth its three projections.
                let lighting = &self.scene.lighting;
                let shadow_point =
                    if SPAWNS && smooth && lighting.shadow_terminator && lighting.shadows {
                        terminator_point(point, weights, vertices, normals)
                    } else {
                        point
                    };
                let error = if SPAWNS {
                    interpolation_error(weights, vertices)
                } else {
                    Vec3::ZERO
                };
                (point, error, shading, shadow_point)
            }
            Shape::Sphere(sphere) => {
                let along = ray.origin + hit.t * ray.dir - sphere.center;
                // Reprojected onto the sphere, the point's error no longer depends on t.
                let point = sphere.center + along * (sphere.radius / along.length());
                if sphere.inside {
                    outward = -outward;
                }
                let error = gamma(5) * (point.abs() + sphere.center.abs());
                (point, error, outward, point)
            }
            Shape::Cone(cone) => {
                if cone.inside {
                    outward = -outward;
                }
                let (point, error) = reproject_onto_cone(cone, ray.origin + hit.t * ray.dir);
                (point, error, outward, point)
            }
        };
        let back_face = ray.dir.dot(outward) > 0.0;
        let geometric = if back_face { -outward } else { outward };
        let two_sided = self.two_sided(object);
        let mut shading = if back_face && two_sided {
            -shading
        } else {
            shading
        };
        if smooth {
            // An interpolated normal can face away from the viewer near silhouettes; tilt it
            // back into the viewer's hemisphere so it never shades a visible point black.
            // The sign test needs no unit vector; only a normal that does turn away pays
            // for the normalisation.
            if shading.dot(ray.dir) > 0.0 && shading.dot(geometric) > 0.0 {
                let to_viewer = -ray.dir.normalize();
                let facing = shading.dot(to_viewer);
                if facing < 0.0 {
                    shading = (shading - (facing - 1e-2) * to_viewer).normalize_or(geometric);
                }
            }
        }
        let incident = if !SPAWNS || shading.dot(geometric) >= 0.0 {
            shading
        } else {
            -shading
        };
        SurfacePoint {
            point,
            error,
            shadow_point,
            geometric,
            shading,
            incident,
            back_face,
            back_lit: back_face && two_sided,
        }
    }
}

/// The unit facet normal of a triangle (counter-clockwise front), +z for a degenerate one.
pub(super) fn facet_normal(mesh: &Mesh, [a, b, c]: [u32; 3]) -> Vec3 {
    let p = |i: u32| mesh.positions[i as usize];
    (p(b) - p(a)).cross(p(c) - p(a)).normalize_or(Vec3::Z)
}

/// Hanika, "Hacking the Shadow Terminator", Ray Tracing Gems II ch. 4 (2021): lift a point of a
/// flat triangle onto the smooth surface its vertex normals imply, by projecting it onto each
/// vertex's tangent plane where it lies below it and blending the projections with the
/// barycentrics. Shadow rays from there no longer hit the neighbouring facets of a coarse mesh.
fn terminator_point(
    point: Vec3,
    weights: [f32; 3],
    vertices: [Vec3; 3],
    normals: [Vec3; 3],
) -> Vec3 {
    let mut lifted = Vec3::ZERO;
    for i in 0..3 {
        let below = (point - vertices[i]).dot(normals[i]).min(0.0);
        lifted += weights[i] * (point - below * normals[i]);
    }
    lifted
}

/// Moves a cone hit radially onto the cone at its height, so its error no longer depends on
/// the ray's t; returns the point and its error bound.
fn reproject_onto_cone(cone: &whitted_scene::Cone, point: Vec3) -> (Vec3, Vec3) {
    let axis = cone.apex - cone.base;
    let length = axis.length();
    let a = axis / length;
    let local = point - cone.base;
    let h = local.dot(a);
    let radial = local - h * a;
    let r = cone.base_radius + (cone.apex_radius - cone.base_radius) * (h / length).clamp(0.0, 1.0);
    let distance = radial.length();
    let projected = if distance > 0.0 {
        cone.base + h * a + radial * (r / distance)
    } else {
        point
    };
    let error = gamma(7) * (cone.base.abs() + (h * a).abs() + radial.abs() + projected.abs());
    (projected, error)
}
