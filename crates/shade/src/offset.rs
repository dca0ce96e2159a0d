//! Spawning secondary rays without self-intersection, at any scale.
//!
//! Every hit point carries a conservative bound on its floating-point error (pbrt-v4,
//! Pharr, Jakob and Humphreys, "Physically Based Rendering", 4th ed., section 6.8): for a point
//! interpolated from a triangle's vertices with barycentrics b, `gamma(7) * sum |b_i p_i|`;
//! for a point reprojected onto a sphere, `gamma(5) * |p|`. A spawned ray starts from the
//! point pushed along the geometric normal, on the side it leaves from, by the bound projected
//! onto the normal, then rounded one more float away. The bound is relative to the point's own
//! coordinates, so there is no epsilon tied to the scene's scale: the same scene scaled by 1e-4
//! or 1e5 offsets by the same number of ULPs.

use glam::{Vec3, Vec3A};

/// `gamma(n) = n eps / (1 - n eps)` with `eps = 2^-24`, the bound on the relative error of `n`
/// successive f32 operations (Higham, "Accuracy and Stability of Numerical Algorithms", 3.1).
#[inline]
pub const fn gamma(n: u32) -> f32 {
    let ne = n as f32 * (f32::EPSILON * 0.5);
    ne / (1.0 - ne)
}

/// The error bound of a point interpolated from three vertices.
#[inline]
pub fn interpolation_error(weights: [f32; 3], vertices: [Vec3; 3]) -> Vec3 {
    let [a, b, c] = vertices.map(Vec3A::from);
    let g = gamma(7);
    Vec3::from(g * (weights[0] * a).abs() + g * (weights[1] * b).abs() + g * (weights[2] * c).abs())
}

/// Moves `point` (with error bound `error`) off its surface along `normal`, a unit vector
/// pointing to the side the new ray leaves from. The result lies strictly on that side of the
/// true surface.
#[inline]
pub fn offset_origin(point: Vec3, error: Vec3, normal: Vec3) -> Vec3 {
    let distance = normal.abs().dot(error);
    let moved = point + distance * normal;
    // One more float away along every axis the normal leaves by: this rounds the addition
    // outward and, where the bound is 0 (a point computed exactly, such as a vertex or a
    // point on an axis-aligned plane), still puts the origin strictly off the surface.
    let away = |p: f32, n: f32| {
        if n > 0.0 {
            p.next_up()
        } else if n < 0.0 {
            p.next_down()
        } else {
            p
        }
    };
    Vec3::new(
        away(moved.x, normal.x),
        away(moved.y, normal.y),
        away(moved.z, normal.z),
    )
}

/// The fraction of the distance to a positional light that a shadow ray covers: it stops just
/// short of the light, by an amount relative to the distance, so a light placed on a surface
/// does not shadow itself.
pub const SHADOW_TMAX_FRACTION: f32 = 1.0 - 1e-4;
