//! The tracer: the scene's BVH, its prepared lights and shading caches, and the per-ray work.

use crate::light::{LightSample, PreparedLight};
use crate::offset::{offset_origin, SHADOW_TMAX_FRACTION};
use crate::reflection::{clamp_color, evaluate, ModelParams};
use crate::stats::RayStats;
use crate::ShadeError;
use glam::Vec3;
use whitted_accel::{Accel, AccelBuilder, BuildOptions, Hit, Ray};
use whitted_scene::{Material, Mesh, Object, Scene, ShadingMode, Shape};

/// What one eye ray yields: the colour and the AOVs of its primary hit.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sample {
    /// Colour, clamped to [0, 1] and finite.
    pub color: Vec3,
    /// Distance from the ray origin (the eye) to the primary hit; 0 where the ray misses.
    pub depth: f32,
    /// World-space shading normal at the primary hit (after two-sided flipping); 0 on a miss.
    pub normal: Vec3,
}

/// Colours cached per vertex (Gouraud) or per face (flat), so those modes evaluate the model once
/// per vertex or face, not per pixel.
#[derive(Clone, Debug, Default)]
enum ColorCache {
    /// The model is evaluated at each hit (Phong mode, and analytic shapes in every mode).
    #[default]
    PerHit,
    /// Clamped colours per vertex (Gouraud) or per face (flat); `back` exists with two-sided
    /// lighting, lit with the negated normal.
    Cached {
        front: Vec<Vec3>,
        back: Option<Vec<Vec3>>,
    },
}

/// A point on a surface, ready to shade.
#[derive(Clone, Copy, Debug)]
struct SurfacePoint {
    point: Vec3,
    /// Unit geometric normal, flipped toward the incoming ray.
    geometric: Vec3,
    /// Unit shading normal (interpolated or exact), flipped for two-sided back faces.
    shading: Vec3,
    back_face: bool,
}

/// Traces rays through one scene.
///
/// Built once per render; `Sync`, so every worker thread shares one.
pub struct Tracer<'s> {
    scene: &'s Scene,
    accel: Accel,
    lights: Vec<PreparedLight>,
    params: ModelParams,
    caches: Vec<ColorCache>,
    /// The infinite viewer's V: the camera's backward axis.
    backward: Vec3,
    setup_stats: RayStats,
    build_options: BuildOptions,
}

impl<'s> Tracer<'s> {
    /// Builds the BVH over the scene's objects and precomputes the Gouraud or flat colours.
    pub fn new(scene: &'s Scene, build_options: &BuildOptions) -> Result<Tracer<'s>, ShadeError> {
        let mut builder = AccelBuilder::new();
        for (index, object) in scene.objects.iter().enumerate() {
            let added = match &object.shape {
                Shape::Mesh(mesh) => builder.add_triangles(&mesh.positions, &mesh.indices),
                Shape::Sphere(sphere) => builder.add_sphere(sphere.center, sphere.radius),
            };
            let id = added.map_err(|source| ShadeError::Geometry {
                object: index,
                source,
            })?;
            debug_assert_eq!(id.0 as usize, index);
        }
        let accel = builder.build(build_options);
        let camera = &scene.camera;
        let mut tracer = Tracer {
            scene,
            accel,
            lights: scene.lights.iter().map(PreparedLight::new).collect(),
            params: ModelParams {
                global_ambient: scene.lighting.ambient,
                specular: scene.lighting.specular,
            },
            caches: Vec::new(),
            backward: (camera.eye - camera.look_at).normalize_or(Vec3::Z),
            setup_stats: RayStats::default(),
            build_options: *build_options,
        };
        let mut stats = RayStats::default();
        tracer.caches = scene
            .objects
            .iter()
            .map(|object| tracer.build_cache(object, &mut stats))
            .collect();
        tracer.setup_stats = stats;
        Ok(tracer)
    }

    /// The acceleration structure.
    pub fn accel(&self) -> &Accel {
        &self.accel
    }

    /// The options the BVH was built with.
    pub fn build_options(&self) -> &BuildOptions {
        &self.build_options
    }

    /// The scene being traced.
    pub fn scene(&self) -> &'s Scene {
        self.scene
    }

    /// Rays cast while building the Gouraud or flat caches (shadow rays from vertices).
    pub fn setup_stats(&self) -> RayStats {
        self.setup_stats
    }

    /// Traces one eye ray.
    pub fn trace_primary(&self, ray: &Ray, stats: &mut RayStats) -> Sample {
        stats.eye += 1;
        let Some(hit) = self.accel.closest_hit(ray) else {
            return Sample {
                color: clamp_color(self.scene.image.background),
                depth: 0.0,
                normal: Vec3::ZERO,
            };
        };
        stats.eye_hits += 1;
        let surface = self.surface(ray, &hit);
        let color = self.shade(ray, &hit, &surface, true, stats);
        Sample {
            color: clamp_color(color),
            depth: hit.t * ray.dir.length(),
            normal: surface.shading,
        }
    }

    fn object(&self, hit: &Hit) -> &'s Object {
        &self.scene.objects[hit.geom.0 as usize]
    }

    fn material(&self, object: &Object) -> &'s Material {
        &self.scene.materials[object.material.0 as usize]
    }

    fn surface(&self, ray: &Ray, hit: &Hit) -> SurfacePoint {
        let (point, shading) = match &self.object(hit).shape {
            Shape::Mesh(mesh) => {
                let [i0, i1, i2] = mesh.indices[hit.prim as usize];
                let (w1, w2) = (hit.u, hit.v);
                let w0 = 1.0 - w1 - w2;
                let p = |i: u32| mesh.positions[i as usize];
                let n = |i: u32| mesh.normals[i as usize];
                // Recomputed from the barycentrics rather than origin + t*dir: it lies on the
                // triangle to within a few ULPs whatever the ray's length.
                let point = w0 * p(i0) + w1 * p(i1) + w2 * p(i2);
                let shading = (w0 * n(i0) + w1 * n(i1) + w2 * n(i2)).normalize_or(hit.ng);
                (point, shading)
            }
            Shape::Sphere(sphere) => {
                let along = ray.origin + hit.t * ray.dir - sphere.center;
                // Reproject onto the sphere to remove the error of the t computation.
                let point = sphere.center + along * (sphere.radius / along.length());
                (point, hit.ng)
            }
        };
        let back_face = ray.dir.dot(hit.ng) > 0.0;
        let geometric = if back_face { -hit.ng } else { hit.ng };
        let shading = if back_face && self.scene.lighting.two_sided {
            -shading
        } else {
            shading
        };
        SurfacePoint {
            point,
            geometric,
            shading,
            back_face,
        }
    }

    /// The local colour at a hit, unclamped, from the cache or the model.
    fn shade(
        &self,
        ray: &Ray,
        hit: &Hit,
        surface: &SurfacePoint,
        primary: bool,
        stats: &mut RayStats,
    ) -> Vec3 {
        let object = self.object(hit);
        match &self.caches[hit.geom.0 as usize] {
            ColorCache::Cached { front, back } => {
                let colors = match back {
                    Some(back) if surface.back_face => back,
                    _ => front,
                };
                match self.scene.lighting.shading {
                    ShadingMode::Flat => colors[hit.prim as usize],
                    _ => {
                        let Shape::Mesh(mesh) = &object.shape else {
                            unreachable!("colour caches exist only for meshes")
                        };
                        let [i0, i1, i2] = mesh.indices[hit.prim as usize];
                        let w0 = 1.0 - hit.u - hit.v;
                        w0 * colors[i0 as usize]
                            + hit.u * colors[i1 as usize]
                            + hit.v * colors[i2 as usize]
                    }
                }
            }
            ColorCache::PerHit => {
                let to_viewer = if primary {
                    self.to_viewer(surface.point, -ray.dir.normalize())
                } else {
                    -ray.dir.normalize()
                };
                let geometric = surface.geometric;
                self.local(
                    surface.point,
                    surface.shading,
                    to_viewer,
                    self.material(object),
                    stats,
                    |sample| {
                        // Leave from the side of the surface the light is on.
                        if geometric.dot(sample.to_light) >= 0.0 {
                            geometric
                        } else {
                            -geometric
                        }
                    },
                )
            }
        }
    }

    /// V for a primary hit: toward the eye for a local viewer, the camera's backward axis for
    /// OpenGL's infinite viewer.
    #[inline]
    fn to_viewer(&self, point: Vec3, toward_origin: Vec3) -> Vec3 {
        if self.scene.lighting.local_viewer {
            let _ = point;
            toward_origin
        } else {
            self.backward
        }
    }

    /// The reflection model with shadow rays. `leave_side` picks the normal the shadow ray's
    /// origin is pushed along.
    fn local(
        &self,
        point: Vec3,
        normal: Vec3,
        to_viewer: Vec3,
        material: &Material,
        stats: &mut RayStats,
        leave_side: impl Fn(&LightSample) -> Vec3,
    ) -> Vec3 {
        let shadows = self.scene.lighting.shadows;
        evaluate(
            point,
            normal,
            to_viewer,
            material,
            &self.lights,
            &self.params,
            |_, sample| {
                if !shadows {
                    return true;
                }
                stats.shadow += 1;
                let origin = offset_origin(point, leave_side(sample));
                let tmax = if sample.distance.is_finite() {
                    (sample.distance * SHADOW_TMAX_FRACTION).max(0.0)
                } else {
                    f32::INFINITY
                };
                !self
                    .accel
                    .occluded(&Ray::new(origin, sample.to_light, 0.0, tmax))
            },
        )
    }

    fn build_cache(&self, object: &Object, stats: &mut RayStats) -> ColorCache {
        let Shape::Mesh(mesh) = &object.shape else {
            return ColorCache::PerHit;
        };
        let material = self.material(object);
        let two_sided = self.scene.lighting.two_sided;
        match self.scene.lighting.shading {
            ShadingMode::Phong => ColorCache::PerHit,
            ShadingMode::Gouraud => {
                let side = |sign: f32, stats: &mut RayStats| -> Vec<Vec3> {
                    mesh.positions
                        .iter()
                        .zip(&mesh.normals)
                        .map(|(&p, &n)| self.lit_vertex(p, sign * n, material, stats))
                        .collect()
                };
                ColorCache::Cached {
                    front: side(1.0, stats),
                    back: two_sided.then(|| side(-1.0, stats)),
                }
            }
            ShadingMode::Flat => {
                let side = |sign: f32, stats: &mut RayStats| -> Vec<Vec3> {
                    mesh.indices
                        .iter()
                        .map(|&tri| {
                            let normal = facet_normal(mesh, tri);
                            let third = mesh.positions[tri[2] as usize];
                            self.lit_vertex(third, sign * normal, material, stats)
                        })
                        .collect()
                };
                ColorCache::Cached {
                    front: side(1.0, stats),
                    back: two_sided.then(|| side(-1.0, stats)),
                }
            }
        }
    }

    /// The clamped colour of one vertex, as OpenGL's per-vertex lighting computes it.
    fn lit_vertex(
        &self,
        point: Vec3,
        normal: Vec3,
        material: &Material,
        stats: &mut RayStats,
    ) -> Vec3 {
        let to_eye = (self.scene.camera.eye - point).normalize_or(self.backward);
        let to_viewer = self.to_viewer(point, to_eye);
        clamp_color(self.local(point, normal, to_viewer, material, stats, |_| normal))
    }
}

/// The unit facet normal of a triangle (counter-clockwise front), +z for a degenerate one.
fn facet_normal(mesh: &Mesh, [a, b, c]: [u32; 3]) -> Vec3 {
    let p = |i: u32| mesh.positions[i as usize];
    (p(b) - p(a)).cross(p(c) - p(a)).normalize_or(Vec3::Z)
}
