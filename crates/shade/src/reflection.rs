//! The local reflection model of the lecture, in OpenGL's form (OpenGL 2.1 spec, section 2.14.1):
//!
//! ```text
//! I = e + ka*Ia_global
//!     + sum over lights  f(d) * spot * ( ka*Ia_light + kd*Id*max(N.L, 0) + ks*Is*spec )
//! spec = max(N.H, 0)^n  (Blinn, OpenGL)   or   max(R.V, 0)^n  (Phong),   0 where N.L <= 0
//! ```
//!
//! This module is pure arithmetic: visibility is asked of a callback, so the same code serves
//! the ray tracer (shadow rays), the Gouraud vertex cache and the tests.

use crate::lanes::{Simd, Vector};
use crate::light::{LightLanes, LightSample, PreparedLight};
use glam::Vec3;
use whitted_scene::{FaceMaterial, SpecularModel};

/// The lighting-model switches the reflection model reads.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelParams {
    /// Global ambient light.
    pub global_ambient: Vec3,
    /// Blinn or Phong specular.
    pub specular: SpecularModel,
}

/// A face's reflectances in every lane of a group.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Reflectances<S: Simd> {
    /// Ambient reflectance.
    pub(crate) ambient: S::V3,
    /// Diffuse reflectance.
    pub(crate) diffuse: S::V3,
    /// Specular reflectance.
    pub(crate) specular: S::V3,
    /// Emission.
    pub(crate) emission: S::V3,
    /// Specular exponent.
    pub(crate) shininess: S,
}

impl<S: Simd> Reflectances<S> {
    /// `face` in every lane.
    #[inline(always)]
    pub(crate) fn splat(face: &FaceMaterial) -> Reflectances<S> {
        Reflectances {
            ambient: S::V3::splat(face.ambient),
            diffuse: S::V3::splat(face.diffuse),
            specular: S::V3::splat(face.specular),
            emission: S::V3::splat(face.emission),
            shininess: S::splat(face.shininess),
        }
    }
}

impl<S: Simd> Reflectances<S> {
    /// The reflectances with `color` in place of the ambient, diffuse, specular and emission
    /// terms where `terms` (in that order) is set: glColorMaterial with a vertex colour.
    #[inline(always)]
    pub(crate) fn with_color(self, color: S::V3, terms: [S::Mask; 4]) -> Reflectances<S> {
        Reflectances {
            ambient: S::V3::select(terms[0], color, self.ambient),
            diffuse: S::V3::select(terms[1], color, self.diffuse),
            specular: S::V3::select(terms[2], color, self.specular),
            emission: S::V3::select(terms[3], color, self.emission),
            shininess: self.shininess,
        }
    }
}

/// Evaluates the reflection model at one point, unclamped.
///
/// `normal` and `to_viewer` must be unit vectors, the reflectances finite (as
/// `Scene::validate` makes every scene's). `visible(i, sample)` is asked only for lights
/// with N.L > 0 that can add diffuse or specular light, and returns the light's transmittance
/// to the point: 1 where nothing is in the way, 0 where an opaque object blocks it (leaving
/// only the light's ambient term), a filter colour through transparent occluders.
///
/// One lane of [`evaluate_in`], the body every shading path runs.
#[inline]
pub fn evaluate(
    point: Vec3,
    normal: Vec3,
    to_viewer: Vec3,
    material: &FaceMaterial,
    lights: &[PreparedLight],
    params: &ModelParams,
    mut visible: impl FnMut(usize, &LightSample) -> Vec3,
) -> Vec3 {
    let [color, _] = evaluate_in::<f32, false>(
        point.into(),
        normal.into(),
        to_viewer.into(),
        &Reflectances::splat(material),
        lights,
        params,
        Some(|index, _, sample: &LightSample| visible(index, sample)),
        1,
    );
    color.into()
}

/// [`evaluate`] in every lane of `S`: the reflection model's one light loop.
///
/// `visible(light, lane, sample)` is asked per lane, as [`evaluate`] asks it, in the lanes whose
/// bit is set in `active` (a partial group's others hold stale inputs); without it every light
/// is unobstructed. It works on one lane's scalars: a closure with vector operations can stay
/// out of line, compiled without the AVX2 of the function it was written in. Every lane's result is bit-identical
/// to the one-lane evaluation of its inputs: each step is the same IEEE operation in the same
/// order, and where one lane's evaluation would skip a step (a light outside a spot cone, a
/// material no light can reach), a select keeps that lane's value as it was.
///
/// Returns the colour and, with `SEPARATE` (GL_SEPARATE_SPECULAR_COLOR), the specular
/// light apart from it; without, the specular light is in the colour and the second is 0.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn evaluate_in<S: Simd, const SEPARATE: bool>(
    point: S::V3,
    normal: S::V3,
    to_viewer: S::V3,
    material: &Reflectances<S>,
    lights: &[PreparedLight],
    params: &ModelParams,
    mut visible: Option<impl FnMut(usize, usize, &LightSample) -> Vec3>,
    active: u32,
) -> [S::V3; 2] {
    let zero = S::splat(0.0);
    let &Reflectances {
        ambient,
        diffuse,
        specular,
        emission,
        shininess,
    } = material;
    let unlit_color = emission + ambient * S::V3::splat(params.global_ambient);
    // Nothing any light could add where every reflectance is zero: no light loop, no shadow
    // rays (and adding the loop's zeros could turn a -0 emission into +0).
    let lit = ambient.nonzero() | diffuse.nonzero() | specular.nonzero();
    if !S::any(lit) {
        return [unlit_color, S::V3::zero()];
    }
    let has_specular = specular.nonzero();
    let any_specular = S::any(has_specular);
    let mut color = unlit_color;
    let mut secondary = S::V3::zero();
    for (index, light) in lights.iter().enumerate() {
        let sample = light.sample_in::<S>(point);
        let light_diffuse = S::V3::splat(light.diffuse);
        let light_specular = S::V3::splat(light.specular);
        let mut term = ambient * S::V3::splat(light.ambient);
        let to_light = sample.to_light;
        let n_dot_l = normal.dot(to_light);
        // A shadow ray only where the light could add diffuse or specular light to this
        // material: never for an ambient-only light or a purely ambient/emissive material.
        // (A light without specular, or lanes without, add no specular product: reflectances
        // are finite.)
        let diffuse_product = diffuse * light_diffuse;
        let light_has_specular = light.specular != Vec3::ZERO && any_specular;
        let mut possible = diffuse_product.nonzero();
        if light_has_specular {
            possible = possible | (specular * light_specular).nonzero();
        }
        let mut asked = n_dot_l.gt(zero) & possible;
        if let Some(inside) = sample.inside {
            asked = asked & inside;
        }
        let mut specular_term = S::V3::zero();
        if S::any(asked) {
            // Unobstructed, the transmittance is 1 wherever asked, and `1 * direct` is
            // `direct`, bit for bit.
            let through = match &mut visible {
                None => None,
                Some(visible) => Some(transmittances::<S>(index, &sample, asked, active, visible)),
            };
            let reaches = through.map_or(asked, Vector::nonzero);
            let mut direct = diffuse_product.times(n_dot_l);
            let speculars = has_specular & reaches;
            if light_has_specular && S::any(speculars) {
                let cosine = match params.specular {
                    SpecularModel::Blinn => {
                        normal.dot((to_light + to_viewer).normalize_or(S::V3::zero()))
                    }
                    SpecularModel::Phong => {
                        let reflected = normal.times(S::splat(2.0) * n_dot_l) - to_light;
                        reflected.dot(to_viewer)
                    }
                };
                let power = cosine.map2(shininess, specular_power);
                let highlight = (specular * light_specular).times(power);
                if SEPARATE {
                    let highlight = match through {
                        None => highlight,
                        Some(through) => through * highlight,
                    };
                    specular_term = S::V3::select(speculars, highlight, specular_term);
                } else {
                    direct = S::V3::select(speculars, direct + highlight, direct);
                }
            }
            let lit_term = match through {
                None => term + direct,
                Some(through) => term + through * direct,
            };
            term = S::V3::select(reaches, lit_term, term);
        }
        let with = color + term.times(sample.factor);
        color = match sample.inside {
            Some(inside) => S::V3::select(inside, with, color),
            None => with,
        };
        if SEPARATE {
            let with = secondary + specular_term.times(sample.factor);
            secondary = match sample.inside {
                Some(inside) => S::V3::select(inside, with, secondary),
                None => with,
            };
        }
    }
    if S::bits(lit) == (1 << S::W) - 1 {
        return [color, secondary];
    }
    [
        S::V3::select(lit, color, unlit_color),
        S::V3::select(lit, secondary, S::V3::zero()),
    ]
}

/// The transmittance toward light `index` in the lanes of `asked` that are `active`, one
/// `visible` call each; zero in the other lanes.
#[inline(always)]
fn transmittances<S: Simd>(
    index: usize,
    sample: &LightLanes<S>,
    asked: S::Mask,
    active: u32,
    visible: &mut impl FnMut(usize, usize, &LightSample) -> Vec3,
) -> S::V3 {
    let bits = S::bits(asked) & active;
    if S::W == 1 {
        let seen = if bits != 0 {
            visible(index, 0, &sample.lane(0))
        } else {
            Vec3::ZERO
        };
        return S::V3::splat(seen);
    }
    let mut through = [S::Array::default(); 3];
    for lane in 0..S::W {
        if bits >> lane & 1 != 0 {
            let t = visible(index, lane, &sample.lane(lane));
            for (axis, lanes) in through.iter_mut().enumerate() {
                lanes.as_mut()[lane] = t[axis];
            }
        }
    }
    let [x, y, z] = &through;
    S::V3::from_axes([S::load(x), S::load(y), S::load(z)])
}

/// `max(cosine, 0)^shininess` with OpenGL's convention 0^0 = 1.
#[inline]
pub fn specular_power(cosine: f32, shininess: f32) -> f32 {
    if shininess == 0.0 {
        1.0
    } else {
        cosine.max(0.0).powf(shininess)
    }
}

/// Clamps a colour to [0, 1] and maps NaN to 0, so nothing non-finite leaves the shader.
#[inline]
pub fn clamp_color(color: Vec3) -> Vec3 {
    clamp_in::<f32>(color.into()).into()
}

/// [`clamp_color`] in every lane: NaN to 0, then `f32::clamp(0, 1)` (below 0 is 0, above 1
/// is 1, -0 stays).
#[inline(always)]
pub(crate) fn clamp_in<S: Simd>(color: S::V3) -> S::V3 {
    let (zero, one) = (S::splat(0.0), S::splat(1.0));
    let [x, y, z] = color.axes();
    S::V3::from_axes([
        clamp1(x, zero, one),
        clamp1(y, zero, one),
        clamp1(z, zero, one),
    ])
}

/// One axis of [`clamp_in`]. A function, not a closure: a closure with vector operations can
/// stay out of line, compiled without the AVX2 of the function it was written in.
#[inline(always)]
fn clamp1<S: Simd>(c: S, zero: S, one: S) -> S {
    let c = S::select(c.lt(zero), zero, c);
    let c = S::select(c.gt(one), one, c);
    S::select(c.nan(), zero, c)
}
