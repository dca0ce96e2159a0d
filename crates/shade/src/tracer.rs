//! The tracer: the scene's BVH, its prepared lights and shading caches, and the per-ray work.

use crate::light::PreparedLight;
use crate::reflection::{clamp_color, ModelParams};
use crate::stats::RayStats;
use crate::texture::Differential;
use crate::ShadeError;
use glam::Vec3;
use std::sync::Arc;
use whitted_accel::{Accel, BuildOptions, Hit, Ray};
use whitted_scene::{FaceMaterial, Material, Object, Scene, Shape, ValidScene};

mod batch;
mod caches;
mod lanes;
mod local;
mod placement;
mod record;
mod recursion;
mod reuse;
mod surface;
mod texturing;
mod visibility;

use batch::LARGE_MESH_BYTES;
use caches::ColorCache;
use surface::SurfacePoint;

pub use record::{Query, RayKind, RayLog};
pub use reuse::{accel_builder, AccelCache};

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

/// Traces rays through one scene.
///
/// Built once per render; `Sync`, so every worker thread shares one.
pub struct Tracer<'s> {
    scene: &'s Scene,
    /// Shared with an [`AccelCache`] where frames reuse it.
    accel: Arc<Accel>,
    lights: Vec<PreparedLight>,
    params: ModelParams,
    caches: Vec<ColorCache>,
    /// Per object, its instance transform; empty when the scene has no instances.
    placements: Vec<Option<placement::Placement>>,
    /// Per material, the reflectances of a front face and of a two-sided back face, made
    /// once: read in place, not copied out of the material at every hit (where the copy's
    /// piecewise stores stalled the model's vector loads).
    faces: Vec<[FaceMaterial; 2]>,
    /// The infinite viewer's V: the camera's backward axis.
    backward: Vec3,
    /// What an eye ray that misses shows: the background, clamped once instead of per pixel.
    background: Vec3,
    setup_stats: RayStats,
    build_options: BuildOptions,
    /// Some material transmits: shadow rays must look for transparent occluders.
    any_transparent: bool,
    /// Some hit may be passed through (a shape showing only its inside, NFF's negative radii,
    /// or a material with a cutout map): hits need a visibility check.
    any_pass_through: bool,
    /// See [`Tracer::is_local_only`]: eye rays take [`Tracer::shade_local`].
    local_only: bool,
    /// Some material has a bump or normal map: Phong-mode mesh hits tilt their normal.
    any_relief: bool,
    /// The meshes' vertex data exceeds [`LARGE_MESH_BYTES`]: worth prefetching per hit.
    large_meshes: bool,
    /// What [`lanes`] shades with, where the scene is that module's case.
    lane_setup: Option<lanes::LaneSetup<'s>>,
    /// The eye rays' differentials (one pixel's step in x and y), where some texture is
    /// mipmapped; `None` skips the footprint work.
    eye_differential: Option<Differential>,
    /// Where the rays cast are recorded ([`Tracer::record_into`]); `None` when rendering.
    log: Option<Arc<RayLog>>,
}

/// Shadow rays cross at most this many transparent surfaces before the light counts as
/// blocked, so a pathological stack of glass cannot stall a pixel.
const MAX_SHADOW_CROSSINGS: usize = 64;

/// Instances of a mesh with fewer triangles than this are not entered through a bottom-level
/// BVH: each copy's triangles go into the top level, placed corner by corner. Entering an
/// instance (transforming the ray, starting a traversal at the bottom level's root) costs
/// more than a few levels of a flat tree, which a small mesh's copies alone would take;
/// the scene model still holds one copy of the mesh, and the top level holds the copies of
/// small meshes only (the measurement is in `docs/performance.md`).
pub const INSTANCE_MIN_TRIANGLES: usize = 1024;

/// Whether `instance`'s triangles go into the top level (see [`INSTANCE_MIN_TRIANGLES`]).
fn flattened(instance: &whitted_scene::Instance) -> bool {
    instance.mesh.indices.len() < INSTANCE_MIN_TRIANGLES
}

/// The bytes of vertex data the scene's meshes hold, each shared mesh counted once.
fn mesh_bytes(scene: &Scene) -> usize {
    let bytes =
        |m: &whitted_scene::Mesh| 12 * (m.positions.len() + m.normals.len() + m.indices.len());
    let mut shared = std::collections::HashSet::new();
    let mut total = 0;
    for object in &scene.objects {
        match &object.shape {
            Shape::Mesh(m) => total += bytes(m),
            Shape::Instance(i) if shared.insert(Arc::as_ptr(&i.mesh)) => total += bytes(&i.mesh),
            _ => {}
        }
    }
    total
}

/// How an eye ray of `scene`'s camera changes from one pixel to the next: its direction by
/// one pixel's width along the image's x axis and one pixel's height down its y axis, as the
/// camera forms directions (`forward + ndc_x right + ndc_y up`, not normalised).
fn eye_differential(scene: &Scene) -> Differential {
    let c = &scene.camera;
    let forward = (c.look_at - c.eye).normalize_or(Vec3::NEG_Z);
    let right = forward.cross(c.up).normalize_or(Vec3::X);
    let up = right.cross(forward);
    let tan_half = (c.fov_y.to_radians() * 0.5).tan();
    let (w, h) = (scene.image.width as f32, scene.image.height as f32);
    Differential {
        origin: [Vec3::ZERO; 2],
        dir: [
            right * (tan_half * (w / h) * 2.0 / w),
            -up * (tan_half * 2.0 / h),
        ],
    }
}

impl<'s> Tracer<'s> {
    /// Builds the BVH over the scene's objects and precomputes the Gouraud or flat colours.
    pub fn new(
        scene: &'s ValidScene,
        build_options: &BuildOptions,
    ) -> Result<Tracer<'s>, ShadeError> {
        Tracer::new_reusing(scene, build_options, &mut AccelCache::new())
    }

    /// [`Tracer::new`] for one frame of a sequence: the BVH of what stays still comes from
    /// `cache` (filled on the first frame), and only what moves is built again
    /// ([`AccelCache`]). The samples are those of a tracer made with the same cache for this
    /// frame alone.
    pub fn new_reusing(
        scene: &'s ValidScene,
        build_options: &BuildOptions,
        cache: &mut AccelCache,
    ) -> Result<Tracer<'s>, ShadeError> {
        let scene: &'s Scene = scene;
        let accel = reuse::frame_accel(scene, build_options, cache)?;
        let any_instance = scene
            .objects
            .iter()
            .any(|o| matches!(o.shape, Shape::Instance(_)));
        let placements = if any_instance {
            let place = |o: &Object| match &o.shape {
                Shape::Instance(i) => Some(placement::Placement::new(i.to_scene, flattened(i))),
                _ => None,
            };
            scene.objects.iter().map(place).collect()
        } else {
            Vec::new()
        };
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
            placements,
            faces: scene
                .materials
                .iter()
                .map(|m| [m.face(false), m.face(true)])
                .collect(),
            backward: (camera.eye - camera.look_at).normalize_or(Vec3::Z),
            background: clamp_color(scene.image.background),
            setup_stats: RayStats::default(),
            build_options: *build_options,
            any_transparent: scene.materials.iter().any(|m| m.transparency != Vec3::ZERO),
            any_pass_through: scene.objects.iter().any(|o| match &o.shape {
                Shape::Sphere(sphere) => sphere.inside,
                Shape::Cone(cone) => cone.inside,
                Shape::Mesh(_) | Shape::Instance(_) => false,
            }) || scene.materials.iter().any(|m| m.maps.alpha.is_some()),
            local_only: false,
            any_relief: scene
                .materials
                .iter()
                .any(|m| m.maps.bump.is_some() || m.maps.normal.is_some()),
            lane_setup: None,
            eye_differential: scene
                .materials
                .iter()
                .any(texturing::needs_differentials)
                .then(|| eye_differential(scene)),
            large_meshes: mesh_bytes(scene) > LARGE_MESH_BYTES,
            log: None,
        };
        tracer.local_only = !scene.lighting.shadows
            && !tracer.any_pass_through
            && (scene.lighting.max_depth <= 1
                || scene
                    .materials
                    .iter()
                    .all(|m| m.reflectivity == Vec3::ZERO && m.transparency == Vec3::ZERO));
        let mut stats = RayStats::default();
        tracer.caches = scene
            .objects
            .iter()
            .enumerate()
            .map(|(geom, object)| tracer.build_cache(geom, object, &mut stats))
            .collect();
        tracer.setup_stats = stats;
        // After the caches: which objects the lanes take depends on them.
        tracer.lane_setup = lanes::lane_setup(&tracer);
        Ok(tracer)
    }

    /// The acceleration structure.
    pub fn accel(&self) -> &Accel {
        &self.accel
    }

    /// True when no hit can spawn a ray: shadows are off, nothing reflects or transmits
    /// within `max_depth`, and no shape shows only its inside. Eye rays then skip the work
    /// only spawned rays need; the samples are bit-identical either way.
    pub fn is_local_only(&self) -> bool {
        self.local_only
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

    /// Traces one eye ray: `I = I_local + kr I_reflected + kt I_transmitted`, recursively, to
    /// `max_depth` (the eye ray is depth 1).
    ///
    /// For many eye rays, [`Tracer::trace_primaries`] gives the same samples faster.
    // Inlined into the pixel loop, the sample stays in registers: returned through memory,
    // its colour was stored a float at a time and loaded back in pairs, a store-forwarding
    // stall per pixel (half the pixel loop's own samples in a profile of the tetrahedra).
    #[inline(always)]
    pub fn trace_primary(&self, ray: &Ray, stats: &mut RayStats) -> Sample {
        let hit = self.primary_hit(ray, stats);
        self.shade_primary(ray, hit, stats)
    }

    /// The first half of [`Tracer::trace_primary`]: the eye ray's nearest visible hit.
    #[inline(always)]
    fn primary_hit(&self, ray: &Ray, stats: &mut RayStats) -> Option<Hit> {
        stats.eye += 1;
        self.closest_visible(ray, RayKind::Eye)
    }

    /// The second half of [`Tracer::trace_primary`]: the sample of the eye ray `ray` whose
    /// [`Tracer::primary_hit`] is `hit`.
    #[inline(always)]
    fn shade_primary(&self, ray: &Ray, hit: Option<Hit>, stats: &mut RayStats) -> Sample {
        let Some(hit) = hit else {
            return self.missed();
        };
        stats.eye_hits += 1;
        let surface = self.surface(ray, &hit);
        let mut budget = crate::MAX_TREE_RAYS;
        let diff = self.eye_differential.as_ref();
        let color = self.radiance(ray, &hit, &surface, diff, 1, Vec3::ONE, &mut budget, stats);
        debug_assert!(!color.is_nan(), "NaN colour for ray {ray:?}");
        Sample {
            color: clamp_color(color),
            depth: hit.t * ray.dir.length(),
            normal: surface.shading,
        }
    }

    /// What an eye ray that hits nothing shows: the background, depth and normal 0.
    #[inline(always)]
    fn missed(&self) -> Sample {
        Sample {
            color: self.background,
            depth: 0.0,
            normal: Vec3::ZERO,
        }
    }

    fn object(&self, hit: &Hit) -> &'s Object {
        &self.scene.objects[hit.geom.0 as usize]
    }

    fn material(&self, object: &Object) -> &'s Material {
        &self.scene.materials[object.material.0 as usize]
    }

    /// The object's vertex colours and the terms they replace, where it has both.
    fn vertex_colors(&self, object: &'s Object) -> Option<(&'s [Vec3], [bool; 4])> {
        // Asked per hit by the per-hit path: the common answer (no colours) reads one length.
        let mesh = Self::mesh_of(object)?;
        if mesh.colors.is_empty() {
            return None;
        }
        let terms = self.material(object).color_material.terms();
        terms.contains(&true).then_some((&mesh.colors[..], terms))
    }

    /// Transmitters are always two-sided: their inside is seen through them.
    fn two_sided(&self, object: &Object) -> bool {
        self.scene.lighting.two_sided || self.material(object).transparency != Vec3::ZERO
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;
    use whitted_scene::{ShadingMode, SpecularModel};

    /// Eye rays from the scene's camera over a `n` x `n` grid spanning its field of view (and
    /// somewhat beyond, so silhouettes and misses are included).
    fn eye_rays(scene: &Scene, n: usize) -> Vec<Ray> {
        let c = &scene.camera;
        let forward = (c.look_at - c.eye).normalize();
        let right = forward.cross(c.up).normalize();
        let up = right.cross(forward);
        let half = (c.fov_y.to_radians() * 0.6).tan();
        let mut rays = Vec::new();
        for y in 0..n {
            for x in 0..n {
                let sx = (2.0 * (x as f32 + 0.5) / n as f32 - 1.0) * half;
                let sy = (1.0 - 2.0 * (y as f32 + 0.5) / n as f32) * half;
                rays.push(Ray::new(
                    c.eye,
                    forward + sx * right + sy * up,
                    0.0,
                    f32::INFINITY,
                ));
            }
        }
        rays
    }

    /// How the samples of a test run are taken: the per-hit or the local-only path, and the
    /// lanes off, four wide or eight wide.
    #[derive(Clone, Copy, Debug)]
    struct Route {
        local: bool,
        lanes: Option<bool>,
    }

    /// The samples and counts of `rays` through `tracer` along `path`.
    fn samples(tracer: &mut Tracer, route: Route, rays: &[Ray]) -> (Vec<Sample>, RayStats) {
        let setup = tracer.lane_setup.clone();
        let local_only = tracer.local_only;
        tracer.local_only = route.local;
        match route.lanes {
            None => tracer.lane_setup = None,
            Some(wide) => {
                if let Some(setup) = &mut tracer.lane_setup {
                    setup.wide = wide;
                }
            }
        }
        let mut stats = RayStats::default();
        let mut out = vec![Sample::default(); rays.len()];
        tracer.trace_primaries(rays, &mut stats, |i, s| out[i] = s);
        tracer.lane_setup = setup;
        tracer.local_only = local_only;
        (out, stats)
    }

    /// Every bit of every sample, so a difference in the last place fails.
    fn bits(samples: &[Sample]) -> Vec<[u32; 7]> {
        samples
            .iter()
            .map(|s| {
                let (c, n) = (s.color, s.normal);
                [c.x, c.y, c.z, s.depth, n.x, n.y, n.z].map(f32::to_bits)
            })
            .collect()
    }

    /// The scene's lights made attenuated spots aimed at the scene's centre, wide enough
    /// that the cone's edge crosses the image.
    fn spots(scene: &mut Scene) {
        let centre = scene.camera.look_at;
        for (i, light) in scene.lights.iter_mut().enumerate() {
            if light.is_directional() {
                let toward = light.position.truncate().normalize_or(Vec3::Z);
                light.position = (centre + 10.0 * toward).extend(1.0);
            }
            light.spot_direction = (centre - light.position.truncate()).normalize();
            light.spot_cutoff = 8.0 + 4.0 * i as f32;
            light.spot_exponent = if i % 2 == 0 { 2.0 } else { 0.0 };
            light.attenuation = [1.0, 0.02, 0.001];
        }
    }

    /// The reference is the per-hit path without lanes (error bounds, shadow origins, the
    /// recursion test), which the Mesa parity suite and the reflection-rule tests pin; the
    /// local-only path and the lanes at either width must agree with it to the bit on every
    /// scene they serve, in every lighting variant: specular or not, shadows or not, plain
    /// lights or attenuated spots, one-sided or two, infinite or local viewer.
    #[test]
    fn every_shading_path_and_lane_width_gives_the_same_bits() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
        let mut files: Vec<_> = std::fs::read_dir(&dir)
            .expect("scenes/")
            .map(|e| e.expect("entry").path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml" || e == "nff"))
            .collect();
        files.sort();
        let wide = cfg!(target_arch = "x86_64") && std::arch::is_x86_feature_detected!("avx2");
        let (mut compared, mut hits, mut in_lanes, mut shadow_rays) = (0, 0, 0, 0);
        let mut textured_in_lanes = 0;
        let mut local_compared = 0;
        for file in &files {
            let mut base = whitted_scene::load(file).expect("scene loads");
            for m in &mut base.materials {
                m.reflectivity = Vec3::ZERO;
                m.transparency = Vec3::ZERO;
            }
            for variant in 0..32 {
                let mut scene = base.clone();
                scene.lighting.two_sided = variant & 1 != 0;
                scene.lighting.local_viewer = variant & 2 != 0;
                scene.lighting.shading = ShadingMode::Phong;
                if variant & 4 != 0 {
                    for m in &mut scene.materials {
                        m.specular = Vec3::ZERO;
                        if let Some(back) = &mut m.back {
                            back.specular = Vec3::ZERO;
                        }
                    }
                }
                if variant & 3 == 3 {
                    scene.lighting.specular = match scene.lighting.specular {
                        SpecularModel::Blinn => SpecularModel::Phong,
                        SpecularModel::Phong => SpecularModel::Blinn,
                    };
                }
                scene.lighting.shadows = variant & 8 != 0;
                // Textured meshes take the lanes under GL_SINGLE_COLOR only: half the
                // variants make sure they do.
                if variant & 4 == 0 {
                    scene.lighting.color_control = whitted_scene::ColorControl::Single;
                }
                if variant & 16 != 0 {
                    spots(&mut scene);
                }
                let valid = scene.clone().validate().expect("a valid scene");
                let mut tracer = Tracer::new(&valid, &BuildOptions::default()).expect("builds");
                let rays = eye_rays(&scene, 48);
                let local_only = tracer.is_local_only();
                let general = Route {
                    local: false,
                    lanes: None,
                };
                let (reference, reference_stats) = samples(&mut tracer, general, &rays);
                let reference = bits(&reference);
                let mut paths = vec![Route {
                    local: false,
                    lanes: Some(false),
                }];
                if local_only {
                    paths.push(Route {
                        local: true,
                        lanes: None,
                    });
                    paths.push(Route {
                        local: true,
                        lanes: Some(false),
                    });
                    local_compared += 1;
                }
                if wide {
                    let more: Vec<_> = paths
                        .iter()
                        .filter(|p| p.lanes.is_some())
                        .map(|p| Route {
                            lanes: Some(true),
                            ..*p
                        })
                        .collect();
                    paths.extend(more);
                }
                for path in paths {
                    let (got, got_stats) = samples(&mut tracer, path, &rays);
                    let what = format!("{} variant {variant} ({path:?})", file.display());
                    assert_eq!(got_stats, reference_stats, "{what}");
                    for (i, (g, r)) in bits(&got).iter().zip(&reference).enumerate() {
                        assert_eq!(g, r, "{what}, ray {i}");
                    }
                }
                compared += 1;
                hits += reference_stats.eye_hits;
                shadow_rays += reference_stats.shadow;
                in_lanes += tracer.lane_setup.as_ref().map_or(0, |s| s.meshes());
                textured_in_lanes += tracer.lane_setup.as_ref().map_or(0, |s| s.textured());
            }
        }
        // Every scene in scenes/ qualifies once its mirrors and glass are cleared.
        assert!(
            compared >= 32 * 10,
            "only {compared} scene variants compared"
        );
        assert!(
            local_compared >= 16 * 10,
            "only {local_compared} local-only"
        );
        assert!(in_lanes >= 30, "only {in_lanes} meshes shaded in lanes");
        assert!(
            textured_in_lanes >= 16,
            "only {textured_in_lanes} textured meshes shaded in lanes"
        );
        assert!(hits > 100_000, "only {hits} hits compared");
        assert!(
            shadow_rays > 100_000,
            "only {shadow_rays} shadow rays compared"
        );
    }
}
