//! Spawning secondary rays without self-intersection.
//!
//! Wächter and Binder, "A Fast and Robust Method for Avoiding Self-Intersection", Ray Tracing
//! Gems ch. 6 (2019): move the (recomputed) hit point along the geometric normal by a fixed
//! number of ULPs of each coordinate, which scales with the point's magnitude instead of with a
//! scene-dependent epsilon. Near the origin, where ULPs vanish, a tiny absolute step is used.

use glam::Vec3;

const ORIGIN: f32 = 1.0 / 32.0;
const FLOAT_SCALE: f32 = 1.0 / 65536.0;
const INT_SCALE: f32 = 256.0;

/// Moves `point` off the surface along `normal` (unit, pointing to the side the new ray leaves
/// from).
#[inline]
pub fn offset_origin(point: Vec3, normal: Vec3) -> Vec3 {
    let step = |p: f32, n: f32| -> f32 {
        let ulps = (INT_SCALE * n) as i32;
        let moved =
            f32::from_bits(
                (p.to_bits() as i32).wrapping_add(if p < 0.0 { -ulps } else { ulps }) as u32,
            );
        if p.abs() < ORIGIN {
            p + FLOAT_SCALE * n
        } else {
            moved
        }
    };
    Vec3::new(
        step(point.x, normal.x),
        step(point.y, normal.y),
        step(point.z, normal.z),
    )
}

/// The fraction of the distance to a positional light that a shadow ray covers: it stops just
/// short of the light, by an amount relative to the distance, so a light placed on a surface
/// does not shadow itself.
pub const SHADOW_TMAX_FRACTION: f32 = 1.0 - 1e-4;
