//! Textures at a hit: its texture coordinate and footprint, the texels its material's maps
//! read there, and how the ray differentials leave it.

use super::surface::SurfacePoint;
use super::Tracer;
use crate::reflection::Reflectances;
use crate::texture::{barycentric_change, sample, Differential, UvFootprint};
use glam::{Vec2, Vec3};
use whitted_accel::{Hit, Ray};
use whitted_scene::{ColorControl, Material, Object, ShadingMode, Shape, TextureMap};

/// What a material's maps read at one hit.
#[derive(Clone, Copy, Debug)]
pub(super) struct Texels {
    /// `map_Kd`'s colour: GL_MODULATE's texel.
    pub(super) diffuse: Option<Vec3>,
    /// `map_Ka`, `map_Ks` and `map_Ns`: factors of their terms.
    ambient: Option<Vec3>,
    specular: Option<Vec3>,
    shininess: Option<f32>,
}

impl Texels {
    /// The reflectances with the `map_Ka`, `map_Ks` and `map_Ns` factors applied.
    pub(super) fn scale(&self, mut m: Reflectances<f32>) -> Reflectances<f32> {
        if let Some(a) = self.ambient {
            m.ambient *= glam::Vec3A::from(a);
        }
        if let Some(s) = self.specular {
            m.specular *= glam::Vec3A::from(s);
        }
        if let Some(n) = self.shininess {
            m.shininess *= n;
        }
        m
    }
}

impl<'s> Tracer<'s> {
    /// Under GL_SEPARATE_SPECULAR_COLOR, the specular light is kept apart from what a texture
    /// modulates.
    pub(super) fn separate_specular(&self) -> bool {
        self.scene.lighting.color_control == ColorControl::Separate
    }

    /// The texels the hit's material reads, where it has maps. `diff` is the ray's
    /// differentials, which choose the mipmap level; `cached` says the colour comes from the
    /// flat or Gouraud cache, where only the GL texture (`map_Kd`) applies.
    pub(super) fn texels(
        &self,
        object: &'s Object,
        ray: &Ray,
        hit: &Hit,
        diff: Option<&Differential>,
        cached: bool,
    ) -> Option<Texels> {
        let material = self.material(object);
        let maps = &material.maps;
        if maps.is_empty() {
            return None;
        }
        let (uv, footprint) = self.hit_uv(object, ray, hit, diff);
        let read = |map: &Option<TextureMap>| {
            map.as_ref().map(|m| {
                let texture = &self.scene.textures[m.texture.0 as usize];
                sample(texture, m, uv, footprint)
            })
        };
        let rgb = |map: &Option<TextureMap>| read(map).map(|t| t.truncate());
        if cached {
            return Some(Texels {
                diffuse: rgb(&maps.diffuse),
                ambient: None,
                specular: None,
                shininess: None,
            });
        }
        Some(Texels {
            diffuse: rgb(&maps.diffuse),
            ambient: rgb(&maps.ambient),
            specular: rgb(&maps.specular),
            shininess: read(&maps.shininess).map(|t| t.x),
        })
    }

    /// Whether `map_d` cuts the hit out (alpha below 0.5, GL's alpha test with
    /// glAlphaFunc(GL_GEQUAL, 0.5)): rays of every kind pass through it.
    pub(super) fn cut_out(&self, ray: &Ray, hit: &Hit) -> bool {
        let object = self.object(hit);
        let Some(map) = &self.material(object).maps.alpha else {
            return false;
        };
        let (uv, _) = self.hit_uv(object, ray, hit, None);
        let texture = &self.scene.textures[map.texture.0 as usize];
        let texel = sample(texture, map, uv, None);
        let alpha = if texture.has_alpha { texel.w } else { texel.x };
        alpha < 0.5
    }

    /// The texture coordinate of a hit, and with `diff` how it changes per pixel. Points
    /// without texture coordinates (analytic shapes, meshes without `vt`) read (0, 0).
    fn hit_uv(
        &self,
        object: &Object,
        ray: &Ray,
        hit: &Hit,
        diff: Option<&Differential>,
    ) -> (Vec2, Option<UvFootprint>) {
        let Some(mesh) = Self::mesh_of(object) else {
            return (Vec2::ZERO, None);
        };
        if mesh.uvs.is_empty() {
            return (Vec2::ZERO, None);
        }
        let tri = mesh.indices[hit.prim as usize];
        let uv = tri.map(|i| mesh.uvs[i as usize]);
        let (u, v) = (hit.u, hit.v);
        let at = uv[0] * (1.0 - u - v) + uv[1] * u + uv[2] * v;
        let footprint = diff.map(|d| {
            let p = self.corners(hit.geom.0 as usize, mesh, tri).p;
            let dp = d.transfer(ray.dir, hit.t, hit.ng);
            dp.map(|dp| {
                let [b1, b2] = barycentric_change(p, dp);
                (uv[1] - uv[0]) * b1 + (uv[2] - uv[0]) * b2
            })
        });
        (at, footprint)
    }

    /// How the hit point and the normal the mirror and refraction directions take (the
    /// surface's `incident` normal) change per pixel, for a ray with differentials `diff`.
    pub(super) fn surface_change(
        &self,
        ray: &Ray,
        hit: &Hit,
        surface: &SurfacePoint,
        diff: &Differential,
    ) -> ([Vec3; 2], [Vec3; 2]) {
        let object = self.object(hit);
        let dp = diff.transfer(ray.dir, hit.t, hit.ng);
        let n = surface.incident;
        let dn = match &object.shape {
            Shape::Mesh(_) | Shape::Instance(_)
                if self.scene.lighting.shading == ShadingMode::Phong =>
            {
                let mesh = Self::mesh_of(object).expect("a mesh shape");
                let tri = self.corners(hit.geom.0 as usize, mesh, mesh.indices[hit.prim as usize]);
                let (p, normals) = (tri.p, tri.n);
                let w = [1.0 - hit.u - hit.v, hit.u, hit.v];
                let blended = normals[0] * w[0] + normals[1] * w[1] + normals[2] * w[2];
                let length = blended.length();
                // The incident normal is the blend's direction or its opposite.
                let sign = if blended.dot(n) >= 0.0 { 1.0 } else { -1.0 };
                dp.map(|dp| {
                    let [b1, b2] = barycentric_change(p, dp);
                    let change = (normals[1] - normals[0]) * b1 + (normals[2] - normals[0]) * b2;
                    let unit = blended / length;
                    let d = (change - unit * unit.dot(change)) / length;
                    if d.is_finite() {
                        sign * d
                    } else {
                        Vec3::ZERO
                    }
                })
            }
            Shape::Sphere(sphere) => {
                // The normal is (p - c) / r: it turns with the point, outward or inward.
                let outward = (surface.point - sphere.center) / sphere.radius;
                let sign = if outward.dot(n) >= 0.0 { 1.0 } else { -1.0 };
                dp.map(|dp| {
                    let d = dp / sphere.radius;
                    sign * (d - outward * outward.dot(d))
                })
            }
            // Flat facets and cones: the normal's change is not followed (zero).
            _ => [Vec3::ZERO; 2],
        };
        (dp, dn)
    }
}

impl<'s> Tracer<'s> {
    /// Tilts the shading normal of a mesh hit by its material's bump map (Blinn 1978: the
    /// surface moved along its normal by the height, the normal of the moved surface) or
    /// normal map (tangent space from the texture coordinates: tangent along +u, bitangent
    /// along +v), Phong mode only. The geometric normal, which decides sides and offsets, is
    /// left alone.
    pub(super) fn relief(&self, object: &Object, hit: &Hit, surface: &mut SurfacePoint) {
        let maps = &self.material(object).maps;
        if maps.bump.is_none() && maps.normal.is_none() {
            return;
        }
        let Some(mesh) = Self::mesh_of(object) else {
            return;
        };
        if mesh.uvs.is_empty() {
            return;
        }
        let tri = mesh.indices[hit.prim as usize];
        let p = self.corners(hit.geom.0 as usize, mesh, tri).p;
        let uv = tri.map(|i| mesh.uvs[i as usize]);
        let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
        let (d1, d2) = (uv[1] - uv[0], uv[2] - uv[0]);
        let det = d1.x * d2.y - d1.y * d2.x;
        let dpdu = (e1 * d2.y - e2 * d1.y) / det;
        let dpdv = (e2 * d1.x - e1 * d2.x) / det;
        if !(dpdu.is_finite() && dpdv.is_finite()) {
            return;
        }
        let n = surface.shading;
        let at = uv[0] * (1.0 - hit.u - hit.v) + uv[1] * hit.u + uv[2] * hit.v;
        let tilted = if let Some(map) = &maps.normal {
            let texture = &self.scene.textures[map.texture.0 as usize];
            let c = sample(texture, map, at, None).truncate() * 2.0 - Vec3::ONE;
            let t = (dpdu - n * n.dot(dpdu)).normalize_or_zero();
            let mut b = n.cross(t);
            if dpdu.cross(dpdv).dot(n) < 0.0 {
                b = -b;
            }
            t * c.x + b * c.y + n * c.z
        } else if let Some(map) = &maps.bump {
            let texture = &self.scene.textures[map.texture.0 as usize];
            let size = texture.levels[0].width.max(texture.levels[0].height) as f32;
            // Central differences half a texel apart, in the hit's texture coordinates.
            let step = 0.5 / (size * map.scale.abs().max_element().max(f32::MIN_POSITIVE));
            let height = |d: Vec2| sample(texture, map, at + d, None).x;
            let du = (height(Vec2::new(step, 0.0)) - height(Vec2::new(-step, 0.0))) / (2.0 * step);
            let dv = (height(Vec2::new(0.0, step)) - height(Vec2::new(0.0, -step))) / (2.0 * step);
            let k = maps.bump_scale;
            let moved = (dpdu + n * (k * du)).cross(dpdv + n * (k * dv));
            if moved.dot(n) < 0.0 {
                -moved
            } else {
                moved
            }
        } else {
            return;
        };
        let Some(shading) = tilted.try_normalize() else {
            return;
        };
        surface.shading = shading;
        surface.incident = if shading.dot(surface.geometric) >= 0.0 {
            shading
        } else {
            -shading
        };
    }
}

/// Some map of `material` is mipmapped, so rays need their differentials.
pub(super) fn needs_differentials(material: &Material) -> bool {
    material
        .maps
        .iter()
        .any(|(_, m)| m.filter == whitted_scene::Filter::Mipmap)
}
