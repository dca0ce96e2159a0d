//! The Gouraud and flat modes' colours, evaluated once per vertex or face.

use super::surface::facet_normal;
use super::Tracer;
use crate::offset::gamma;
use crate::reflection::{clamp_color, Reflectances};
use crate::stats::RayStats;
use glam::Vec3;
use whitted_scene::{Object, ShadingMode};

/// Colours cached per vertex (Gouraud) or per face (flat), so those modes evaluate the model once
/// per vertex or face, not per pixel.
#[derive(Clone, Debug, Default)]
pub(super) enum ColorCache {
    /// The model is evaluated at each hit (Phong mode, and analytic shapes in every mode).
    #[default]
    PerHit,
    /// Clamped colours per vertex (Gouraud) or per face (flat); `back` exists with two-sided
    /// lighting, lit with the negated normal.
    Cached {
        front: CachedColors,
        back: Option<CachedColors>,
    },
}

/// One side's cached colours.
#[derive(Clone, Debug, Default)]
pub(super) struct CachedColors {
    /// The clamped lit colours, the specular light included unless `secondary` holds it.
    pub(super) primary: Vec<Vec3>,
    /// Under GL_SEPARATE_SPECULAR_COLOR, the clamped specular light apart, which a texture
    /// does not modulate; otherwise empty.
    pub(super) secondary: Vec<Vec3>,
}

impl CachedColors {
    /// The colours of one vertex or face each.
    fn collect(lit: impl Iterator<Item = [Vec3; 2]>, separate: bool) -> CachedColors {
        let mut out = CachedColors::default();
        for [primary, secondary] in lit {
            out.primary.push(primary);
            if separate {
                out.secondary.push(secondary);
            }
        }
        out
    }
}

impl<'s> Tracer<'s> {
    pub(super) fn build_cache(
        &self,
        geom: usize,
        object: &'s Object,
        stats: &mut RayStats,
    ) -> ColorCache {
        if self.scene.lighting.shading == ShadingMode::Phong {
            return ColorCache::PerHit;
        }
        let Some(mesh) = Self::mesh_of(object) else {
            return ColorCache::PerHit;
        };
        let place = self.placement(geom);
        // Scene-space positions and normals, an instance's placed once per vertex here.
        let position = |i: u32| {
            let p = mesh.positions[i as usize];
            place.map_or(p, |t| t.point(p))
        };
        let normal = |i: u32| {
            let n = mesh.normals[i as usize];
            place.map_or(n, |t| t.normal(n))
        };
        // The facet normal from the object-space corners, taken over like any normal (so a
        // mirroring instance keeps its fronts).
        let facet = |tri: [u32; 3]| {
            let n = facet_normal(tri.map(|i| mesh.positions[i as usize]));
            place.map_or(n, |t| t.normal(n))
        };
        let material = self.material(object);
        let two_sided = self.two_sided(object);
        // A vertex is exact, but the triangles around it pass through it: shadow rays from it
        // leave by the error bound of a point interpolated anywhere on this mesh (and, for an
        // instance, by its transform's share at any of them).
        let extent = mesh
            .positions
            .iter()
            .fold(Vec3::ZERO, |m, p| m.max(p.abs()));
        let error = match place {
            None => gamma(7) * extent,
            Some(t) => {
                let reach = (0..mesh.positions.len() as u32)
                    .fold(Vec3::ZERO, |m, i| m.max(position(i).abs()));
                gamma(7) * reach + t.error_within(extent, reach)
            }
        };
        // One colour per vertex (Gouraud) or per face (flat), for the front and, with two-sided
        // lighting, for the back (the back material, the negated normal).
        let vertex_colors = self.vertex_colors(object);
        let separate = self.separate_specular();
        let colors = |back: bool, stats: &mut RayStats| -> CachedColors {
            let face = Reflectances::splat(&material.face(back));
            // The material at vertex `i`: with its colour where the mesh has colours.
            let at = |i: u32| match vertex_colors {
                Some((colors, terms)) => face.with_color(colors[i as usize].into(), terms),
                None => face,
            };
            let sign = if back { -1.0 } else { 1.0 };
            let lit = |p, n, m: &Reflectances<f32>, stats: &mut RayStats| {
                self.lit_vertex(p, error, n, m, separate, stats)
            };
            let colors: Vec<[Vec3; 2]> = match self.scene.lighting.shading {
                ShadingMode::Gouraud | ShadingMode::Phong => (0..mesh.positions.len() as u32)
                    .map(|i| lit(position(i), sign * normal(i), &at(i), stats))
                    .collect(),
                // GL's provoking vertex (the third) gives a flat face its colour.
                ShadingMode::Flat => mesh
                    .indices
                    .iter()
                    .map(|&tri| lit(position(tri[2]), sign * facet(tri), &at(tri[2]), stats))
                    .collect(),
                ShadingMode::FlatProvoking => mesh
                    .indices
                    .iter()
                    .map(|&[_, _, third]| {
                        lit(position(third), sign * normal(third), &at(third), stats)
                    })
                    .collect(),
            };
            CachedColors::collect(colors.into_iter(), separate)
        };
        ColorCache::Cached {
            front: colors(false, stats),
            back: two_sided.then(|| colors(true, stats)),
        }
    }

    /// The clamped colour of one vertex, as OpenGL's per-vertex lighting computes it, and with
    /// `separate` its clamped specular light apart (else 0).
    pub(super) fn lit_vertex(
        &self,
        point: Vec3,
        error: Vec3,
        normal: Vec3,
        material: &Reflectances<f32>,
        separate: bool,
        stats: &mut RayStats,
    ) -> [Vec3; 2] {
        let to_eye = (self.scene.camera.eye - point).normalize_or(self.backward);
        let to_viewer = self.to_viewer(point, to_eye);
        let lit = self.local(
            separate,
            point,
            point,
            error,
            normal,
            to_viewer,
            material,
            stats,
            |_| normal,
        );
        lit.map(clamp_color)
    }
}
