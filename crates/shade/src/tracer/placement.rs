//! Meshes as the shading code reads them: a baked mesh in scene coordinates, or an
//! instance's shared mesh taken into scene coordinates corner by corner.
//!
//! Everything downstream of a hit (surface points, colour caches, texture footprints, relief)
//! reads a triangle's corners through [`Tracer::corners`], so an instance is shaded by the
//! same code as the baked mesh it stands for; what it adds is its transform's share of the
//! point's error bound ([`Placement::error`]).

use super::Tracer;
use crate::offset::gamma;
use glam::{Affine3A, Mat3A, Vec3, Vec3A};
use whitted_scene::{Mesh, Object, Shape};

/// An instance's transform, with what its points and normals need made once.
#[derive(Clone, Copy, Debug)]
pub(super) struct Placement {
    to_scene: Affine3A,
    /// The inverse transpose of the linear part: object normals to scene normals.
    normal: Mat3A,
    /// `|M|` and `|t|` of the transform, `|M^-1|` and `|t'|` of its inverse, entry by entry.
    abs: Mat3A,
    abs_t: Vec3A,
    abs_inverse: Mat3A,
    abs_inverse_t: Vec3A,
    /// The copy's triangles sit in the top level, placed (so rays meet them in scene
    /// space), and the transform mirrors: the BVH's normal of a placed triangle,
    /// `(p1 - p0) x (p2 - p0)`, then points out of the back, and the hit's normal is negated.
    flip_hit_normal: bool,
}

fn abs(m: Mat3A) -> Mat3A {
    Mat3A::from_cols(m.x_axis.abs(), m.y_axis.abs(), m.z_axis.abs())
}

impl Placement {
    /// The placement of `to_scene` (finite and invertible: the scene was validated);
    /// `flattened`: its copy's triangles were placed into the top level.
    pub(super) fn new(to_scene: Affine3A, flattened: bool) -> Placement {
        let inverse = to_scene.inverse();
        Placement {
            to_scene,
            normal: inverse.matrix3.transpose(),
            abs: abs(to_scene.matrix3),
            abs_t: to_scene.translation.abs(),
            abs_inverse: abs(inverse.matrix3),
            abs_inverse_t: inverse.translation.abs(),
            flip_hit_normal: flattened && to_scene.matrix3.determinant() < 0.0,
        }
    }

    /// The outward geometric normal of a hit on this copy, from the hit's normal.
    #[inline]
    pub(super) fn outward(&self, ng: Vec3) -> Vec3 {
        if self.flip_hit_normal {
            -ng
        } else {
            ng
        }
    }

    /// An object-space position in scene coordinates.
    #[inline]
    pub(super) fn point(&self, p: Vec3) -> Vec3 {
        self.to_scene.transform_point3(p)
    }

    /// An object-space normal in scene coordinates, unit length (`+z` if it degenerates).
    #[inline]
    pub(super) fn normal(&self, n: Vec3) -> Vec3 {
        Vec3::from((self.normal * Vec3A::from(n)).normalize_or(Vec3A::Z))
    }

    /// What the transform adds to the error bound of a point interpolated from corners
    /// `object` (object space, weights `w`) at scene point `point` (pbrt-v4's bound for a
    /// transformed point, `gamma(3) (|M| |p| + |t|)`, applied twice):
    /// - each corner, placed in f32, is off by at most that bound, and the point by their
    ///   blend;
    /// - a ray spawned from the point is taken back into object space, its origin off by
    ///   the inverse's bound there, which the forward transform stretches by `|M|`.
    #[inline]
    pub(super) fn error(&self, object: &[Vec3; 3], w: [f32; 3], point: Vec3) -> Vec3 {
        let g = gamma(3);
        let corner = |p: Vec3| g * (self.abs * Vec3A::from(p.abs()) + self.abs_t);
        let placed = corner(object[0]) * w[0] + corner(object[1]) * w[1] + corner(object[2]) * w[2];
        let back = g * (self.abs_inverse * Vec3A::from(point.abs()) + self.abs_inverse_t);
        Vec3::from(placed + self.abs * back)
    }

    /// [`Placement::error`] for any point of a mesh whose object-space coordinates are at
    /// most `extent` in magnitude (per axis) and whose scene points are at most `reach`.
    pub(super) fn error_within(&self, extent: Vec3, reach: Vec3) -> Vec3 {
        let g = gamma(3);
        let placed = g * (self.abs * Vec3A::from(extent) + self.abs_t);
        let back = g * (self.abs_inverse * Vec3A::from(reach) + self.abs_inverse_t);
        Vec3::from(placed + self.abs * back)
    }
}

/// A mesh triangle in scene coordinates: its corners' positions and unit normals, and for an
/// instance its object-space corners and placement.
#[derive(Clone, Copy, Debug)]
pub(super) struct SceneTriangle<'a> {
    pub(super) p: [Vec3; 3],
    pub(super) n: [Vec3; 3],
    pub(super) placed: Option<(&'a Placement, [Vec3; 3])>,
}

impl<'s> Tracer<'s> {
    /// The mesh of an object, baked or shared by an instance; `None` for analytic shapes.
    #[inline]
    pub(super) fn mesh_of(object: &Object) -> Option<&Mesh> {
        match &object.shape {
            Shape::Mesh(mesh) => Some(mesh),
            Shape::Instance(instance) => Some(&instance.mesh),
            Shape::Sphere(_) | Shape::Cone(_) => None,
        }
    }

    /// The placement of object `geom` if it is an instance.
    #[inline]
    pub(super) fn placement(&self, geom: usize) -> Option<&Placement> {
        self.placements.get(geom).and_then(Option::as_ref)
    }

    /// Triangle `tri` of object `geom`'s mesh `mesh`, in scene coordinates.
    #[inline]
    pub(super) fn corners(&self, geom: usize, mesh: &Mesh, tri: [u32; 3]) -> SceneTriangle<'_> {
        let p = tri.map(|i| mesh.positions[i as usize]);
        let n = tri.map(|i| mesh.normals[i as usize]);
        match self.placement(geom) {
            None => SceneTriangle { p, n, placed: None },
            Some(place) => SceneTriangle {
                p: p.map(|q| place.point(q)),
                n: n.map(|q| place.normal(q)),
                placed: Some((place, p)),
            },
        }
    }
}
