//! Lights prepared for shading: OpenGL's glLight parameters turned into a closed enum so the
//! hot loop does no arithmetic a light does not need (no spot cosine for a non-spot, no
//! attenuation division for a light with attenuation [1, 0, 0]).

use glam::{Vec3, Vec3A};
use whitted_scene::Light;

/// Where a light is, decided once per light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    /// w = 0: a light at infinity; `to_light` is the unit vector toward it.
    Directional {
        /// Unit vector from any point toward the light.
        to_light: Vec3,
    },
    /// w != 0: a light at `position` = (x, y, z) / w.
    Positional {
        /// World position.
        position: Vec3,
        /// `[k0, k1, k2]`, or `None` when it is [1, 0, 0] and the factor is exactly 1.
        attenuation: Option<[f32; 3]>,
        /// The spot cone, or `None` for cutoff 180.
        spot: Option<Spot>,
    },
}

/// A spotlight's cone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spot {
    /// Unit spot axis.
    pub direction: Vec3,
    /// cos(cutoff): points whose angle cosine is below it get nothing from this light.
    pub cos_cutoff: f32,
    /// Spot exponent.
    pub exponent: f32,
}

/// A light ready for the shading loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PreparedLight {
    /// Geometry of the light.
    pub kind: LightKind,
    /// Ambient colour.
    pub ambient: Vec3,
    /// Diffuse colour.
    pub diffuse: Vec3,
    /// Specular colour.
    pub specular: Vec3,
}

/// What one light gives one point: direction, distance and the combined attenuation and spot
/// factor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSample {
    /// Unit vector from the point toward the light.
    pub to_light: Vec3,
    /// Distance to the light; infinite for a directional light.
    pub distance: f32,
    /// `f(d) * spot`, in (0, 1] for lights within their cone.
    pub factor: f32,
}

impl PreparedLight {
    /// Prepares a validated scene light.
    pub fn new(light: &Light) -> PreparedLight {
        let kind = if light.is_directional() {
            LightKind::Directional {
                to_light: light.position.truncate().normalize_or(Vec3::Z),
            }
        } else {
            let position = light.position.truncate() / light.position.w;
            let attenuation = (light.attenuation != [1.0, 0.0, 0.0]).then_some(light.attenuation);
            let spot = (light.spot_cutoff != 180.0).then(|| Spot {
                direction: light.spot_direction.normalize_or(Vec3::NEG_Z),
                cos_cutoff: light.spot_cutoff.to_radians().cos(),
                exponent: light.spot_exponent,
            });
            LightKind::Positional {
                position,
                attenuation,
                spot,
            }
        };
        PreparedLight {
            kind,
            ambient: light.ambient,
            diffuse: light.diffuse,
            specular: light.specular,
        }
    }

    /// True when the light can never add diffuse or specular light, so shadow rays toward it
    /// would be wasted.
    #[inline]
    pub fn is_ambient_only(&self) -> bool {
        self.diffuse == Vec3::ZERO && self.specular == Vec3::ZERO
    }

    /// The light as seen from `point`, or `None` where a spotlight's cone excludes the point
    /// (OpenGL: then the light contributes nothing, not even its ambient term).
    #[inline]
    pub fn sample(&self, point: Vec3) -> Option<LightSample> {
        self.sample_a(point.into())
    }

    /// [`PreparedLight::sample`] on a SIMD vector: the same operations in the same order.
    #[inline]
    pub(crate) fn sample_a(&self, point: Vec3A) -> Option<LightSample> {
        match self.kind {
            LightKind::Directional { to_light } => Some(LightSample {
                to_light,
                distance: f32::INFINITY,
                factor: 1.0,
            }),
            // The common light (no attenuation, no cone) needs no factor arithmetic at all, so
            // it has an arm of its own rather than an early return from the general arm.
            LightKind::Positional {
                position,
                attenuation: None,
                spot: None,
            } => {
                let (to_light, distance) = toward(position, point);
                Some(LightSample {
                    to_light,
                    distance,
                    factor: 1.0,
                })
            }
            LightKind::Positional {
                position,
                attenuation,
                spot,
            } => {
                let (to_light, distance) = toward(position, point);
                let mut factor = 1.0;
                if let Some([k0, k1, k2]) = attenuation {
                    let denom = k0 + distance * (k1 + distance * k2);
                    factor = if denom > 0.0 { 1.0 / denom } else { 0.0 };
                }
                if let Some(spot) = spot {
                    let cos_angle = (-to_light).dot(spot.direction);
                    if cos_angle < spot.cos_cutoff {
                        return None;
                    }
                    if spot.exponent != 0.0 {
                        factor *= cos_angle.max(0.0).powf(spot.exponent);
                    }
                }
                // A huge attenuation or a vanishing spot can make the factor underflow to 0 or,
                // with denormal denominators, overflow: keep it finite.
                let factor = if factor.is_finite() { factor } else { 0.0 };
                Some(LightSample {
                    to_light,
                    distance,
                    factor,
                })
            }
        }
    }
}

/// The unit vector from `point` toward a light at `position`, and the distance.
///
/// A point exactly on the light has no direction to it; any unit vector gives the same
/// N.L-free ambient, and diffuse is then ill-defined, so +z by convention (the caller clamps
/// N.L).
#[inline(always)]
fn toward(position: Vec3, point: Vec3A) -> (Vec3, f32) {
    let offset = Vec3A::from(position) - point;
    let distance = offset.length();
    let to_light = if distance > 0.0 {
        Vec3::from(offset / distance)
    } else {
        Vec3::Z
    };
    (to_light, distance)
}
