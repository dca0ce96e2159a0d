//! The reflection model at a hit, from the colour caches or evaluated with shadow rays.

use super::surface::blend;
use super::{ColorCache, SurfacePoint, Tracer};
use crate::lanes::{Simd, Stored};
use crate::light::LightSample;
use crate::offset::offset_origin;
use crate::reflection::{clamp_color, evaluate_in, Reflectances};
use crate::stats::RayStats;
use crate::texture::Differential;
use glam::Vec3;
use whitted_accel::{Hit, Ray};
use whitted_scene::ShadingMode;

impl<'s> Tracer<'s> {
    /// The local colour at a hit, unclamped, from the cache or the model; `diff` is the ray's
    /// differentials, where the scene's textures need them.
    pub(super) fn shade(
        &self,
        ray: &Ray,
        hit: &Hit,
        surface: &SurfacePoint,
        primary: bool,
        diff: Option<&Differential>,
        stats: &mut RayStats,
    ) -> Vec3 {
        let object = self.object(hit);
        match &self.caches[hit.geom.0 as usize] {
            ColorCache::Cached { front, back } => {
                let colors = match back {
                    Some(back) if surface.back_lit => back,
                    _ => front,
                };
                let Some(mesh) = Self::mesh_of(object) else {
                    unreachable!("colour caches exist only for meshes")
                };
                let at = |colors: &[Vec3]| match self.scene.lighting.shading {
                    ShadingMode::Flat | ShadingMode::FlatProvoking => colors[hit.prim as usize],
                    _ => {
                        let [i0, i1, i2] = mesh.indices[hit.prim as usize];
                        let w0 = 1.0 - hit.u - hit.v;
                        w0 * colors[i0 as usize]
                            + hit.u * colors[i1 as usize]
                            + hit.v * colors[i2 as usize]
                    }
                };
                let mut color = at(&colors.primary);
                // GL_MODULATE: the texel times the interpolated (clamped) vertex colour.
                if let Some(texel) = self
                    .texels(object, ray, hit, diff, true)
                    .and_then(|t| t.diffuse)
                {
                    color *= texel;
                }
                if !colors.secondary.is_empty() {
                    color += at(&colors.secondary);
                }
                color
            }
            ColorCache::PerHit => {
                // V of OpenGL's infinite viewer for eye rays (`to_viewer`), decided before
                // the direction is normalised, which only the other cases need.
                let to_viewer = if primary && !self.scene.lighting.local_viewer {
                    self.backward
                } else {
                    -ray.dir.normalize()
                };
                let geometric = surface.geometric;
                let face = &self.faces[object.material.0 as usize][usize::from(surface.back_lit)];
                let mut material = Reflectances::splat(face);
                if let Some((colors, terms)) = self.vertex_colors(object) {
                    let Some(mesh) = Self::mesh_of(object) else {
                        unreachable!("vertex colours exist only on meshes")
                    };
                    let corners =
                        mesh.indices[hit.prim as usize].map(|i| colors[i as usize].into());
                    let w = [1.0 - hit.u - hit.v, hit.u, hit.v];
                    material = material.with_color(blend::<f32>(&w, &corners), terms);
                }
                let texels = self.texels(object, ray, hit, diff, false);
                if let Some(texels) = &texels {
                    material = texels.scale(material);
                }
                let leave_side = |sample: &LightSample| {
                    // Leave from the side of the surface the light is on.
                    if geometric.dot(sample.to_light) >= 0.0 {
                        geometric
                    } else {
                        -geometric
                    }
                };
                let (point, from, error) = (surface.point, surface.shadow_point, surface.error);
                let normal = surface.shading;
                let texel = texels.and_then(|t| t.diffuse);
                // The separate specular light matters only under a texture.
                let separate = texel.is_some() && self.separate_specular();
                let [color, specular] = self.local(
                    separate, point, from, error, normal, to_viewer, &material, stats, leave_side,
                );
                match texel {
                    None => color,
                    // GL_MODULATE on the clamped lit colour, as GL clamps a colour before
                    // texturing; the separate specular light is added after.
                    Some(texel) if separate => texel * clamp_color(color) + clamp_color(specular),
                    Some(texel) => texel * clamp_color(color),
                }
            }
        }
    }

    /// V for a primary hit: toward the eye for a local viewer, the camera's backward axis for
    /// OpenGL's infinite viewer.
    #[inline]
    pub(super) fn to_viewer(&self, point: Vec3, toward_origin: Vec3) -> Vec3 {
        if self.scene.lighting.local_viewer {
            let _ = point;
            toward_origin
        } else {
            self.backward
        }
    }

    /// The reflection model with shadow rays, at one point. `leave_side` picks the normal the
    /// shadow ray's origin is pushed along. With `separate`, the specular light comes apart
    /// (see [`evaluate_in`]).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn local(
        &self,
        separate: bool,
        point: Vec3,
        shadow_point: Vec3,
        error: Vec3,
        normal: Vec3,
        to_viewer: Vec3,
        material: &Reflectances<f32>,
        stats: &mut RayStats,
        leave_side: impl Fn(&LightSample) -> Vec3,
    ) -> [Vec3; 2] {
        let at = Shadowed::<f32> {
            point: point.into(),
            shadow_point: shadow_point.into(),
            error: error.into(),
        };
        let (normal, to_viewer) = (normal.into(), to_viewer.into());
        let leave = |_, sample: &LightSample| leave_side(sample);
        let lit = if separate {
            self.local_in::<f32, true>(&at, normal, to_viewer, material, 1, stats, leave)
        } else {
            self.local_in::<f32, false>(&at, normal, to_viewer, material, 1, stats, leave)
        };
        lit.map(Vec3::from)
    }

    /// [`Tracer::local`] in every lane of `S`: the model, and a shadow ray per lane and light
    /// where the model asks, in the lanes whose bit is set in `active` (a partial group's
    /// other lanes hold stale inputs). `leave_side(lane, sample)` picks the lane's push
    /// direction.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(super) fn local_in<S: Simd, const SEPARATE: bool>(
        &self,
        at: &Shadowed<S>,
        normal: S::V3,
        to_viewer: S::V3,
        material: &Reflectances<S>,
        active: u32,
        stats: &mut RayStats,
        leave_side: impl Fn(usize, &LightSample) -> Vec3,
    ) -> [S::V3; 2] {
        let (shadow_point, error) = (
            Stored::<S>::new(at.shadow_point),
            Stored::<S>::new(at.error),
        );
        let visible = |_: usize, lane: usize, sample: &LightSample| {
            stats.shadow += 1;
            let from = shadow_point.lane(lane);
            let error = error.lane(lane);
            let origin = offset_origin(from, error, leave_side(lane, sample));
            self.transmittance(origin, sample)
        };
        evaluate_in::<S, SEPARATE>(
            at.point,
            normal,
            to_viewer,
            material,
            &self.lights,
            &self.params,
            self.scene.lighting.shadows.then_some(visible),
            active,
        )
    }
}

/// Where shadow rays leave a group's points from.
#[derive(Clone, Copy, Debug)]
pub(super) struct Shadowed<S: Simd> {
    /// The points shaded.
    pub(super) point: S::V3,
    /// The points shadow rays leave from (see [`super::SurfacePoint::shadow_point`]).
    pub(super) shadow_point: S::V3,
    /// The error bounds of `shadow_point`'s surface points.
    pub(super) error: S::V3,
}
