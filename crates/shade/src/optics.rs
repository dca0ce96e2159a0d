//! Reflection, refraction and Fresnel for the Whitted recursion.
//!
//! Conventions: `d` is the unit incident direction, `n` the unit normal on the incident side
//! (`d.n < 0`), `eta` = n1 / n2 (incident over transmitted index).

use glam::Vec3;
use whitted_scene::FresnelModel;

/// The mirror direction of `d` about `n`.
#[inline]
pub fn reflect(d: Vec3, n: Vec3) -> Vec3 {
    d - 2.0 * d.dot(n) * n
}

/// Snell's law: the transmitted direction, or `None` on total internal reflection.
///
/// `t = eta d + (eta cos_i - cos_t) n` with `cos_t = sqrt(1 - eta^2 (1 - cos_i^2))`.
#[inline]
pub fn refract(d: Vec3, n: Vec3, eta: f32) -> Option<Vec3> {
    let cos_i = (-d.dot(n)).clamp(0.0, 1.0);
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    Some((eta * d + (eta * cos_i - cos_t) * n).normalize())
}

/// The unpolarised Fresnel reflectance of a dielectric boundary for incidence cosine `cos_i`
/// and index ratio `eta` = n1 / n2: the mean of the s- and p-polarised reflectances
/// (Born and Wolf, Principles of Optics, 1.5.2). 1 under total internal reflection.
pub fn fresnel_dielectric(cos_i: f32, eta: f32) -> f32 {
    let cos_i = cos_i.clamp(0.0, 1.0);
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    // With n1 = eta, n2 = 1 (only the ratio matters).
    let r_s = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let r_p = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    0.5 * (r_s * r_s + r_p * r_p)
}

/// Schlick's approximation, "An Inexpensive BRDF Model for Physically-based Rendering" (1994):
/// `F0 + (1 - F0)(1 - cos)^5` with the cosine on the optically thinner side.
pub fn fresnel_schlick(cos_i: f32, eta: f32) -> f32 {
    let cos_i = cos_i.clamp(0.0, 1.0);
    let f0 = ((eta - 1.0) / (eta + 1.0)).powi(2);
    let cos = if eta > 1.0 {
        // Leaving the denser medium: the angle that matters is the transmitted one.
        let sin2_t = eta * eta * (1.0 - cos_i * cos_i);
        if sin2_t >= 1.0 {
            return 1.0;
        }
        (1.0 - sin2_t).sqrt()
    } else {
        cos_i
    };
    f0 + (1.0 - f0) * (1.0 - cos).powi(5)
}

/// The Fresnel reflectance with the chosen model.
#[inline]
pub fn fresnel(model: FresnelModel, cos_i: f32, eta: f32) -> f32 {
    match model {
        FresnelModel::Exact => fresnel_dielectric(cos_i, eta),
        FresnelModel::Schlick => fresnel_schlick(cos_i, eta),
    }
}
