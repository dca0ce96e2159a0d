//! Lights prepared for shading: OpenGL's glLight parameters turned into a closed enum so the
//! hot loop does no arithmetic a light does not need (no spot cosine for a non-spot, no
//! attenuation division for a light with attenuation [1, 0, 0]).

use crate::lanes::{lane_of, Simd, Vector};
use glam::Vec3;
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
        let lanes = self.sample_in::<f32>(point.into());
        lanes.inside.unwrap_or(true).then(|| lanes.lane(0))
    }

    /// [`PreparedLight::sample`] of every lane of `point`: the one body the per-hit path (one
    /// lane) and the groups share.
    #[inline(always)]
    pub(crate) fn sample_in<S: Simd>(&self, point: S::V3) -> LightLanes<S> {
        let one = S::splat(1.0);
        match self.kind {
            LightKind::Directional { to_light } => LightLanes {
                to_light: S::V3::splat(to_light),
                distance: S::splat(f32::INFINITY),
                factor: one,
                inside: None,
            },
            // The common light (no attenuation, no cone) needs no factor arithmetic at all, so
            // it has an arm of its own rather than an early return from the general arm.
            LightKind::Positional {
                position,
                attenuation: None,
                spot: None,
            } => {
                let (to_light, distance) = toward::<S>(position, point);
                LightLanes {
                    to_light,
                    distance,
                    factor: one,
                    inside: None,
                }
            }
            LightKind::Positional {
                position,
                attenuation,
                spot,
            } => {
                let (to_light, distance) = toward::<S>(position, point);
                let zero = S::splat(0.0);
                let mut factor = one;
                if let Some([k0, k1, k2]) = attenuation {
                    let denom = S::splat(k0) + distance * (S::splat(k1) + distance * S::splat(k2));
                    factor = S::select(denom.gt(zero), one / denom, zero);
                }
                let mut inside = None;
                if let Some(spot) = spot {
                    let cos_angle = (-to_light).dot(S::V3::splat(spot.direction));
                    inside = Some(!cos_angle.lt(S::splat(spot.cos_cutoff)));
                    if spot.exponent != 0.0 {
                        let e = spot.exponent;
                        factor = factor * cos_angle.map(|c| c.max(0.0).powf(e));
                    }
                }
                // A huge attenuation or a vanishing spot can make the factor underflow to 0 or,
                // with denormal denominators, overflow: keep it finite.
                let factor = S::select(factor.finite(), factor, zero);
                LightLanes {
                    to_light,
                    distance,
                    factor,
                    inside,
                }
            }
        }
    }
}

/// [`LightSample`] in every lane of a group.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LightLanes<S: Simd> {
    /// Unit vectors from the points toward the light.
    pub(crate) to_light: S::V3,
    /// Distances to the light; infinite for a directional light.
    pub(crate) distance: S,
    /// `f(d) * spot`.
    pub(crate) factor: S,
    /// The lanes within a spotlight's cone; `None` for a light without one (all lanes).
    pub(crate) inside: Option<S::Mask>,
}

impl<S: Simd> LightLanes<S> {
    /// Lane `lane`, as the per-hit [`LightSample`].
    #[inline(always)]
    pub(crate) fn lane(&self, lane: usize) -> LightSample {
        LightSample {
            to_light: self.to_light.lane(lane),
            distance: lane_of(self.distance, lane),
            factor: lane_of(self.factor, lane),
        }
    }
}

/// The unit vectors from `point` toward a light at `position`, and the distances.
///
/// A point exactly on the light has no direction to it; any unit vector gives the same
/// N.L-free ambient, and diffuse is then ill-defined, so +z by convention (the caller clamps
/// N.L).
#[inline(always)]
fn toward<S: Simd>(position: Vec3, point: S::V3) -> (S::V3, S) {
    let offset = S::V3::splat(position) - point;
    let distance = offset.dot(offset).sqrt();
    let on = distance.gt(S::splat(0.0));
    (
        S::V3::select(on, offset.over(distance), S::V3::splat(Vec3::Z)),
        distance,
    )
}
