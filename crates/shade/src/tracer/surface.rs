//! A hit made a surface point: its position and error bound, its normals and side.

use super::Tracer;
use crate::lanes::{Simd, Vector};
use crate::offset::gamma;
use glam::Vec3;
use glam::Vec3A;
use whitted_accel::{Hit, Ray};
use whitted_scene::{ShadingMode, Shape};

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

impl SurfacePoint {
    /// Lane `lane` of a group's surface points.
    #[inline(always)]
    pub(super) fn from_lane<S: Simd>(s: &SurfaceLanes<S>, lane: usize) -> SurfacePoint {
        let set = |mask: S::Mask| S::bits(mask) >> lane & 1 != 0;
        SurfacePoint {
            point: s.point.lane(lane),
            error: s.error.lane(lane),
            shadow_point: s.shadow_point.lane(lane),
            geometric: s.geometric.lane(lane),
            shading: s.shading.lane(lane),
            incident: s.incident.lane(lane),
            back_face: set(s.back_face),
            back_lit: set(s.back_lit),
        }
    }
}

/// [`SurfacePoint`] in every lane of a group: what the one surface body computes.
#[derive(Clone, Copy, Debug)]
pub(super) struct SurfaceLanes<S: Simd> {
    pub(super) point: S::V3,
    pub(super) error: S::V3,
    pub(super) shadow_point: S::V3,
    pub(super) geometric: S::V3,
    pub(super) shading: S::V3,
    pub(super) incident: S::V3,
    pub(super) back_face: S::Mask,
    pub(super) back_lit: S::Mask,
}

/// The corners of the mesh triangles a group's rays hit, and where they hit them.
#[derive(Clone, Copy, Debug)]
pub(super) struct Corners<S: Simd> {
    /// Barycentrics of the hits (the weights of corners 1 and 2).
    pub(super) u: S,
    pub(super) v: S,
    /// Positions and vertex normals, per corner.
    pub(super) p: [S::V3; 3],
    pub(super) n: [S::V3; 3],
    /// The triangles' unit geometric normals (counter-clockwise front).
    pub(super) ng: S::V3,
}

/// The scene switches that decide what a surface point needs.
#[derive(Clone, Copy, Debug)]
pub(super) struct SurfaceSwitches {
    /// Phong shading: interpolated normals, tilted back at silhouettes.
    pub(super) smooth: bool,
    /// Shadow rays leave from the point lifted by the shadow-terminator fix.
    pub(super) terminator: bool,
}

/// The surface points of mesh hits. Without `SPAWNS` (no ray will leave them) `error` is zero,
/// `shadow_point` is `point` and `incident` is `shading`: nothing reads them.
#[inline(always)]
pub(super) fn mesh_surface<S: Simd, const SPAWNS: bool>(
    c: &Corners<S>,
    dir: S::V3,
    two_sided: S::Mask,
    switches: SurfaceSwitches,
) -> SurfaceLanes<S> {
    let w = [S::splat(1.0) - c.u - c.v, c.u, c.v];
    // Recomputed from the barycentrics rather than origin + t*dir: its error is bounded by
    // the vertices alone, whatever the ray's length.
    let point = blend::<S>(&w, &c.p);
    let shading = blend::<S>(&w, &c.n).normalize_or(c.ng);
    // Only shadow rays leave from the lifted point: without shadows it is not worth its three
    // projections.
    let shadow_point = if SPAWNS && switches.terminator {
        terminator_point::<S>(point, &w, &c.p, &c.n)
    } else {
        point
    };
    let error = if SPAWNS {
        let g = S::splat(gamma(7));
        let [p0, p1, p2] = c.p;
        p0.times(w[0]).abs().times(g)
            + p1.times(w[1]).abs().times(g)
            + p2.times(w[2]).abs().times(g)
    } else {
        S::V3::zero()
    };
    let at = Located {
        point,
        error,
        shadow_point,
        outward: c.ng,
        shading,
    };
    sided::<S, SPAWNS>(&at, dir, two_sided, switches.smooth)
}

/// `w0 q0 + w1 q1 + w2 q2`: the barycentric blend of three corners' quantity. A function,
/// not a closure: a closure with vector operations can stay out of line, compiled without the
/// AVX2 of the function it was written in.
#[inline(always)]
pub(super) fn blend<S: Simd>(w: &[S; 3], q: &[S::V3; 3]) -> S::V3 {
    q[0].times(w[0]) + q[1].times(w[1]) + q[2].times(w[2])
}

/// A point located on a surface, before the side it is seen from is known.
struct Located<S: Simd> {
    point: S::V3,
    error: S::V3,
    shadow_point: S::V3,
    /// Unit geometric normal, pointing out of the shape.
    outward: S::V3,
    /// Unit shading normal on the outward side.
    shading: S::V3,
}

impl Located<f32> {
    /// A point on an analytic shape: exact normals, shadow rays from the point itself.
    fn analytic(point: Vec3, error: Vec3, outward: Vec3) -> Located<f32> {
        Located {
            point: point.into(),
            error: error.into(),
            shadow_point: point.into(),
            outward: outward.into(),
            shading: outward.into(),
        }
    }
}

/// The surface points of `at` seen along `dir`: sides decided, normals flipped and tilted.
#[inline(always)]
fn sided<S: Simd, const SPAWNS: bool>(
    at: &Located<S>,
    dir: S::V3,
    two_sided: S::Mask,
    smooth: bool,
) -> SurfaceLanes<S> {
    let zero = S::splat(0.0);
    let outward = at.outward;
    let back_face = dir.dot(outward).gt(zero);
    let back_lit = back_face & two_sided;
    let geometric = outward.negate_where(back_face);
    let mut shading = at.shading.negate_where(back_lit);
    if smooth {
        // An interpolated normal can face away from the viewer near silhouettes; tilt it back
        // into the viewer's hemisphere so it never shades a visible point black. The sign
        // test needs no unit vector; only a normal that does turn away pays for the rest.
        let away = shading.dot(dir).gt(zero) & shading.dot(geometric).gt(zero);
        if S::any(away) {
            let to_viewer = -dir.times(S::splat(1.0) / dir.dot(dir).sqrt());
            let facing = shading.dot(to_viewer);
            let behind = away & facing.lt(zero);
            if S::any(behind) {
                let tilted = shading - to_viewer.times(facing - S::splat(1e-2));
                shading = S::V3::select(behind, tilted.normalize_or(geometric), shading);
            }
        }
    }
    let incident = if SPAWNS {
        shading.negate_where(!shading.dot(geometric).ge(zero))
    } else {
        shading
    };
    SurfaceLanes {
        point: at.point,
        error: at.error,
        shadow_point: at.shadow_point,
        geometric,
        shading,
        incident,
        back_face,
        back_lit,
    }
}

impl<'s> Tracer<'s> {
    pub(super) fn surface(&self, ray: &Ray, hit: &Hit) -> SurfacePoint {
        self.surface_with::<true>(ray, hit)
    }

    /// What decides the surface points of this scene's hits.
    #[inline(always)]
    pub(super) fn switches(&self) -> SurfaceSwitches {
        let lighting = &self.scene.lighting;
        let smooth = lighting.shading == ShadingMode::Phong;
        SurfaceSwitches {
            smooth,
            terminator: smooth && lighting.shadow_terminator && lighting.shadows,
        }
    }

    /// The surface point of a hit: one lane of the body groups of mesh hits share. Without
    /// `SPAWNS` (no ray will leave it) `error` is zero, `shadow_point` is `point` and
    /// `incident` is `shading`: nothing reads them.
    #[inline(always)]
    pub(super) fn surface_with<const SPAWNS: bool>(&self, ray: &Ray, hit: &Hit) -> SurfacePoint {
        let object = self.object(hit);
        let two_sided = self.two_sided(object);
        let switches = self.switches();
        let dir = Vec3A::from(ray.dir);
        let lanes = match &object.shape {
            Shape::Mesh(_) | Shape::Instance(_) => {
                let mesh = Self::mesh_of(object).expect("a mesh shape");
                let tri = self.corners(hit.geom.0 as usize, mesh, mesh.indices[hit.prim as usize]);
                let corners = Corners::<f32> {
                    u: hit.u,
                    v: hit.v,
                    p: tri.p.map(Vec3A::from),
                    n: tri.n.map(Vec3A::from),
                    ng: tri
                        .placed
                        .map_or(hit.ng, |(place, _)| place.outward(hit.ng))
                        .into(),
                };
                let mut lanes = mesh_surface::<f32, SPAWNS>(&corners, dir, two_sided, switches);
                // An instance's point also carries its transform's rounding.
                if let (true, Some((place, object))) = (SPAWNS, tri.placed) {
                    let w = [1.0 - hit.u - hit.v, hit.u, hit.v];
                    let point = Vec3::from(lanes.point);
                    lanes.error += Vec3A::from(place.error(&object, w, point));
                }
                lanes
            }
            Shape::Sphere(sphere) => {
                let along = ray.origin + hit.t * ray.dir - sphere.center;
                // Reprojected onto the sphere, the point's error no longer depends on t.
                let point = sphere.center + along * (sphere.radius / along.length());
                let outward = if sphere.inside { -hit.ng } else { hit.ng };
                let error = gamma(5) * (point.abs() + sphere.center.abs());
                let at = Located::analytic(point, error, outward);
                sided::<f32, SPAWNS>(&at, dir, two_sided, switches.smooth)
            }
            Shape::Cone(cone) => {
                let outward = if cone.inside { -hit.ng } else { hit.ng };
                let (point, error) = reproject_onto_cone(cone, ray.origin + hit.t * ray.dir);
                let at = Located::analytic(point, error, outward);
                sided::<f32, SPAWNS>(&at, dir, two_sided, switches.smooth)
            }
        };
        let mut point = SurfacePoint::from_lane(&lanes, 0);
        if self.any_relief && switches.smooth {
            self.relief(object, hit, &mut point);
        }
        point
    }
}

/// The unit facet normal of a triangle's scene-space corners (counter-clockwise front), +z
/// for a degenerate one.
pub(super) fn facet_normal([a, b, c]: [Vec3; 3]) -> Vec3 {
    (b - a).cross(c - a).normalize_or(Vec3::Z)
}

/// Hanika, "Hacking the Shadow Terminator", Ray Tracing Gems II ch. 4 (2021): lift a point of a
/// flat triangle onto the smooth surface its vertex normals imply, by projecting it onto each
/// vertex's tangent plane where it lies below it and blending the projections with the
/// barycentrics. Shadow rays from there no longer hit the neighbouring facets of a coarse mesh.
#[inline(always)]
fn terminator_point<S: Simd>(
    point: S::V3,
    weights: &[S; 3],
    vertices: &[S::V3; 3],
    normals: &[S::V3; 3],
) -> S::V3 {
    let mut lifted = S::V3::zero();
    for i in 0..3 {
        let below = (point - vertices[i]).dot(normals[i]).map(|x| x.min(0.0));
        lifted = lifted + (point - normals[i].times(below)).times(weights[i]);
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
