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
//! would turn triangles inside out, so the winding of every triangle is reversed to keep the
//! front faces in front. A sphere accepts only a uniform scale: its centre is transformed by `M`
//! and its radius multiplied by `|s|`.

use glam::{Mat3, Mat4, Vec3};

use crate::model::{Mesh, Sphere};

/// A load-time object transform, `M = T * Rz * Ry * Rx * S` (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Translation.
    pub translate: Vec3,
    /// Rotation angles about x, y and z, in degrees.
    pub rotate_deg: Vec3,
    /// Scale factors along x, y and z.
    pub scale: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Transform {
            translate: Vec3::ZERO,
            rotate_deg: Vec3::ZERO,
            scale: Vec3::ONE,
        }
    }
}

impl Transform {
    /// The matrix `T * Rz * Ry * Rx * S`.
    pub fn matrix(&self) -> Mat4 {
        let r = self.rotate_deg * (std::f32::consts::PI / 180.0);
        Mat4::from_translation(self.translate)
            * Mat4::from_rotation_z(r.z)
            * Mat4::from_rotation_y(r.y)
            * Mat4::from_rotation_x(r.x)
            * Mat4::from_scale(self.scale)
    }

    /// True when this is the identity (nothing to do).
    pub fn is_identity(&self) -> bool {
        *self == Transform::default()
    }

    /// Transforms a mesh in place: positions by `M`, normals by the inverse transpose, winding
    /// reversed when `det(M) < 0`. The scale must be non-zero on every axis.
    pub fn apply_to_mesh(&self, mesh: &mut Mesh) {
        if self.is_identity() {
            return;
        }
        let m = self.matrix();
        let linear = Mat3::from_mat4(m);
        let normal_matrix = linear.inverse().transpose();
        for p in &mut mesh.positions {
            *p = m.transform_point3(*p);
        }
        for n in &mut mesh.normals {
            let t = (normal_matrix * *n).normalize_or_zero();
            *n = if t == Vec3::ZERO || !t.is_finite() {
                Vec3::Z
            } else {
                t
            };
        }
        if linear.determinant() < 0.0 {
            for tri in &mut mesh.indices {
                tri.swap(1, 2);
            }
        }
    }

    /// Transforms a sphere: the centre by `M`, the radius by `|scale.x|`. The caller must have
    /// checked that the scale is uniform.
    pub fn apply_to_sphere(&self, sphere: &Sphere) -> Sphere {
        Sphere {
            center: self.matrix().transform_point3(sphere.center),
            radius: sphere.radius * self.scale.x.abs(),
        }
    }
}
