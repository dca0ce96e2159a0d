//! Object transforms, applied once at load time.
//!
//! # Convention
//!
//! An object's `translate = [tx, ty, tz]`, `scale = s` or `[sx, sy, sz]` and
//! `rotate = [rx, ry, rz]` (degrees) build the matrix
//!
//! ```text
//! M = T * Rz * Ry * Rx * S
//! ```
//!
//! so a point is scaled first, then rotated about x, then about y, then about z, then translated.
//! Rotations are right-handed: a positive angle turns counter-clockwise when looking down the axis
//! from its positive end toward the origin (x -> y for a rotation about z). Positions are
//! transformed by `M`, normals by the inverse transpose of its upper 3x3, renormalised. A
//! transform with a negative determinant (a mirror: an odd number of negative scale factors)
//! would turn triangles inside out, so the winding of every triangle is reversed (its first two
//! corners swapped, so the third stays GL's provoking vertex) to keep the
//! front faces in front. A sphere accepts only a uniform scale: its centre is transformed by `M`
//! and its radius multiplied by `|s|`.
//!
//! A mesh file several objects name is not baked but instanced ([`Instance`]): its mesh stays
//! in the file's coordinates and each object keeps `M` (relative to the scene's origin) as an
//! f32 affine transform, [`to_scene`]. Its winding is never reversed: the renderer's
//! inverse-transpose normals keep the front faces in front under a mirror.
//!
//! [`Instance`]: crate::model::Instance

use glam::{Affine3A, DMat3, DMat4, DVec3, Mat3A, Vec3, Vec3A};

use crate::model::Mesh;

/// The fewest placements of one mesh that make it shared rather than baked: TOML objects
/// naming the same mesh file (the same canonicalised path), or nodes of a glTF file drawing
/// the same mesh. Below it (a file named once, a mesh one node draws) the mesh is baked into
/// scene coordinates as it always was; from it on the mesh is read once, in its own
/// coordinates, and each placement is a [`crate::model::Shape::Instance`] of it, so memory
/// grows with the placements' count, not with it times the mesh's size. Two is the least
/// count at which a copy is saved, and a mesh placed once gains nothing from a transform.
pub const INSTANCE_MIN_USES: usize = 2;

/// A load-time object transform, `M = T * Rz * Ry * Rx * S` (see the module documentation).
/// It is evaluated in f64: a translation far from the origin is applied exactly before the
/// result is rounded to f32 relative to the scene's origin ([`Transform::place`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Translation, in the file's coordinates.
    pub translate: DVec3,
    /// Rotation angles about x, y and z, in degrees.
    pub rotate_deg: Vec3,
    /// Scale factors along x, y and z.
    pub scale: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Transform {
            translate: DVec3::ZERO,
            rotate_deg: Vec3::ZERO,
            scale: Vec3::ONE,
        }
    }
}

impl Transform {
    /// The same transform with every component in f64 (exactly: f32 widens without rounding).
    pub fn to_f64(&self) -> DTransform {
        DTransform {
            translate: self.translate,
            rotate_deg: self.rotate_deg.as_dvec3(),
            scale: self.scale.as_dvec3(),
        }
    }

    /// The linear part `Rz * Ry * Rx * S`.
    pub fn linear(&self) -> DMat3 {
        self.to_f64().linear()
    }

    /// The matrix `T * Rz * Ry * Rx * S`.
    pub fn matrix(&self) -> DMat4 {
        self.to_f64().matrix()
    }

    /// `M` relative to `origin` as an instance's f32 transform ([`to_scene`]).
    pub fn to_scene(&self, origin: DVec3) -> Option<Affine3A> {
        to_scene(&self.matrix(), origin)
    }

    /// True when this is the identity (nothing to do).
    pub fn is_identity(&self) -> bool {
        *self == Transform::default()
    }

    /// `M p` relative to `origin`, computed in f64 and rounded to f32 once.
    pub fn place(&self, p: DVec3, origin: DVec3) -> Vec3 {
        self.placer(origin)(p)
    }

    /// [`Transform::place`] for many points: the matrix is made once.
    pub fn placer(&self, origin: DVec3) -> impl Fn(DVec3) -> Vec3 {
        self.to_f64().placer(origin)
    }

    /// Transforms a mesh's normals by the inverse transpose of `M`'s linear part and reverses
    /// every triangle's winding when `det(M) < 0`, so front faces stay in front; its positions
    /// are placed by [`Transform::place`] as they are read. The scale must be non-zero on
    /// every axis.
    pub fn orient_mesh(&self, mesh: &mut Mesh) {
        if self.rotate_deg == Vec3::ZERO && self.scale == Vec3::ONE {
            return;
        }
        let linear = self.linear();
        let normal_matrix = linear.inverse().transpose();
        for n in &mut mesh.normals {
            let t = (normal_matrix * n.as_dvec3()).normalize_or_zero().as_vec3();
            *n = if t == Vec3::ZERO || !t.is_finite() {
                Vec3::Z
            } else {
                t
            };
        }
        if linear.determinant() < 0.0 {
            for tri in &mut mesh.indices {
                // The first two corners, so the third stays GL's provoking vertex (the flat
                // mode's colour) as for an instance of the same mesh, which keeps its winding.
                tri.swap(0, 1);
            }
        }
    }
}

/// [`Transform`] with every component in f64: what an animation poses (interpolated angles and
/// scales are not rounded to f32 before the matrix is made). A static [`Transform`] goes
/// through the same code ([`Transform::to_f64`]), so a posed object and a static one with the
/// same numbers are placed bit for bit alike.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DTransform {
    /// Translation, in the file's coordinates.
    pub translate: DVec3,
    /// Rotation angles about x, y and z, in degrees.
    pub rotate_deg: DVec3,
    /// Scale factors along x, y and z.
    pub scale: DVec3,
}

impl DTransform {
    /// The linear part `Rz * Ry * Rx * S`.
    pub fn linear(&self) -> DMat3 {
        let r = self.rotate_deg * (std::f64::consts::PI / 180.0);
        DMat3::from_rotation_z(r.z)
            * DMat3::from_rotation_y(r.y)
            * DMat3::from_rotation_x(r.x)
            * DMat3::from_diagonal(self.scale)
    }

    /// The matrix `T * Rz * Ry * Rx * S`.
    pub fn matrix(&self) -> DMat4 {
        DMat4::from_translation(self.translate) * DMat4::from_mat3(self.linear())
    }

    /// `M p` relative to `origin`, in f64, rounded to f32 once, for many points.
    pub fn placer(&self, origin: DVec3) -> impl Fn(DVec3) -> Vec3 {
        let (linear, offset) = (self.linear(), self.translate - origin);
        move |p| (offset + linear * p).as_vec3()
    }
}

/// The f32 transform of an instance placed by the f64 affine matrix `m`, relative to `origin`:
/// the linear part rounded to f32 once, the translation `m`'s minus `origin` in f64, then
/// rounded once. `None` when the result is not what [`crate::Scene::validate`] accepts for an
/// instance (finite, invertible, with a finite inverse, all in f32): a scale so small or large
/// that f32 cannot invert it.
pub fn to_scene(m: &DMat4, origin: DVec3) -> Option<Affine3A> {
    let linear = DMat3::from_mat4(*m);
    let translation = m.w_axis.truncate() - origin;
    let affine = Affine3A {
        matrix3: Mat3A::from_cols(
            Vec3A::from(linear.x_axis.as_vec3()),
            Vec3A::from(linear.y_axis.as_vec3()),
            Vec3A::from(linear.z_axis.as_vec3()),
        ),
        translation: Vec3A::from(translation.as_vec3()),
    };
    let det = affine.matrix3.determinant();
    let ok = affine.is_finite() && det != 0.0 && det.is_finite() && affine.inverse().is_finite();
    ok.then_some(affine)
}
