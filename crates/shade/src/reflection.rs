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

use crate::light::{LightSample, PreparedLight};
use glam::{Vec3, Vec3A};
use whitted_scene::{FaceMaterial, SpecularModel};

/// The lighting-model switches the reflection model reads.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelParams {
    /// Global ambient light.
    pub global_ambient: Vec3,
    /// Blinn or Phong specular.
    pub specular: SpecularModel,
}

/// Evaluates the reflection model at one point, unclamped.
///
/// `normal` and `to_viewer` must be unit vectors. `visible(i, sample)` is asked only for lights
/// with N.L > 0 that can add diffuse or specular light, and returns the light's transmittance
/// to the point: 1 where nothing is in the way, 0 where an opaque object blocks it (leaving
/// only the light's ambient term), a filter colour through transparent occluders.
///
/// The arithmetic runs on glam's 16-byte SIMD vectors (`Vec3A`): the same IEEE operations in
/// the same order as on `Vec3`, so the result is bit-identical, in a third of the instructions
/// (one `mulps` instead of three `mulss` and the shuffles between them).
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
    let ambient = Vec3A::from(material.ambient);
    let diffuse = Vec3A::from(material.diffuse);
    let specular = Vec3A::from(material.specular);
    let mut color = Vec3A::from(material.emission) + ambient * Vec3A::from(params.global_ambient);
    if ambient == Vec3A::ZERO && diffuse == Vec3A::ZERO && specular == Vec3A::ZERO {
        // Nothing any light could add: no light loop, no shadow rays.
        return color.into();
    }
    let point = Vec3A::from(point);
    let normal = Vec3A::from(normal);
    let to_viewer = Vec3A::from(to_viewer);
    let has_specular = specular != Vec3A::ZERO;
    for (index, light) in lights.iter().enumerate() {
        let Some(sample) = light.sample_a(point) else {
            continue;
        };
        let light_diffuse = Vec3A::from(light.diffuse);
        let light_specular = Vec3A::from(light.specular);
        let mut term = ambient * Vec3A::from(light.ambient);
        let to_light = Vec3A::from(sample.to_light);
        let n_dot_l = normal.dot(to_light);
        // A shadow ray only where the light could add diffuse or specular light to this
        // material: never for an ambient-only light or a purely ambient/emissive material.
        let direct_possible =
            (diffuse * light_diffuse) != Vec3A::ZERO || (specular * light_specular) != Vec3A::ZERO;
        let through = if n_dot_l > 0.0 && direct_possible {
            Vec3A::from(visible(index, &sample))
        } else {
            Vec3A::ZERO
        };
        if through != Vec3A::ZERO {
            let mut direct = diffuse * light_diffuse * n_dot_l;
            if has_specular && light_specular != Vec3A::ZERO {
                let cosine = match params.specular {
                    SpecularModel::Blinn => {
                        let half = (to_light + to_viewer).normalize_or_zero();
                        normal.dot(half)
                    }
                    SpecularModel::Phong => {
                        let reflected = 2.0 * n_dot_l * normal - to_light;
                        reflected.dot(to_viewer)
                    }
                };
                let power = specular_power(cosine, material.shininess);
                direct += specular * light_specular * power;
            }
            term += through * direct;
        }
        color += sample.factor * term;
    }
    color.into()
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
    // f32::clamp propagates NaN, so NaN is replaced first.
    let finite = |c: f32| if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
    Vec3::new(finite(color.x), finite(color.y), finite(color.z))
}
