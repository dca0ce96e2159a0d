//! The tracer: the scene's BVH, its prepared lights and shading caches, and the per-ray work.

use crate::light::{LightSample, PreparedLight};
use crate::offset::{gamma, interpolation_error, offset_origin, SHADOW_TMAX_FRACTION};
use crate::optics::{fresnel, reflect, refract};
use crate::reflection::{clamp_color, evaluate, ModelParams};
use crate::stats::RayStats;
use crate::ShadeError;
use glam::{Vec3, Vec3A};
use whitted_accel::{Accel, AccelBuilder, BuildOptions, Hit, Ray};
use whitted_scene::{FaceMaterial, Material, Mesh, Object, Scene, ShadingMode, Shape};

mod lanes;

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
    /// Conservative bound on the floating-point error of `point`, per axis.
    error: Vec3,
    /// Where shadow rays leave from: `point`, or with the shadow-terminator fix the point
    /// lifted onto the smooth surface the vertex normals imply.
    shadow_point: Vec3,
    /// Unit geometric normal, flipped toward the incoming ray.
    geometric: Vec3,
    /// Unit shading normal (interpolated or exact), flipped for two-sided back faces: the
    /// normal the reflection model sees.
    shading: Vec3,
    /// The shading normal turned to the incident side, for mirror and refraction directions.
    incident: Vec3,
    /// The ray arrived from the back of the surface (against its outward normal).
    back_face: bool,
    /// A back face under two-sided lighting: lit with the negated normal and the back material.
    back_lit: bool,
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
    /// Some shape shows only its inside (NFF's negative radii): hits need a visibility check.
    any_inside_only: bool,
    /// See [`Tracer::is_local_only`]: eye rays take [`Tracer::shade_local`].
    local_only: bool,
    /// The meshes' vertex data exceeds [`LARGE_MESH_BYTES`]: worth prefetching per hit.
    large_meshes: bool,
    /// What [`lanes`] shades with, where the scene is that module's case.
    lane_setup: Option<lanes::LaneSetup<'s>>,
}

/// Shadow rays cross at most this many transparent surfaces before the light counts as
/// blocked, so a pathological stack of glass cannot stall a pixel.
const MAX_SHADOW_CROSSINGS: u32 = 64;

/// Eye rays traced before any of them is shaded, in [`Tracer::trace_primaries`]: enough for
/// the hits' memory loads to overlap and for the traversal loop to run long between shading
/// runs, few enough that the hits and the lanes' samples stay in L1 (256 x 36 + 256 x 28
/// bytes). Against 64 and 1024 on the bench's five scenes (diffuse-only render over bare
/// traversal, 2-core Xeon VM, 2026-12-16), 256 was at least as fast as either nearly
/// everywhere, by up to 0.1 of a traversal against 64.
const BATCH: usize = 256;

/// Vertex data beyond which [`Tracer::trace_primaries`] prefetches each hit's vertices while
/// tracing: about a last-level cache share. Below it the data stays cached and the
/// prefetches are only instructions (on the bench's 70k-triangle bunny and SPD scenes they
/// measured no gain; on the 1.3M-triangle sphere the diffuse-only render went from 1.27 to
/// 1.17 of the bare traversal, medians of 4 runs side by side, 2-core Xeon VM, 2026-12-16).
const LARGE_MESH_BYTES: usize = 8 << 20;

/// How many hits apart [`Tracer::trace_primaries`] prefetches a hit's indices and its
/// vertices (the batch's last few get theirs once it is traced): a few traversals cover a
/// load from memory.
const PREFETCH_AHEAD: usize = 8;

/// The BVH builder loaded with every object of `scene`, one `add_*` per object so that a
/// [`whitted_accel::GeomId`] is the object's index: what [`Tracer::new`] builds over, and what
/// a benchmark times the build of.
pub fn accel_builder(scene: &Scene) -> Result<AccelBuilder, ShadeError> {
    let mut builder = AccelBuilder::new();
    for (index, object) in scene.objects.iter().enumerate() {
        let added = match &object.shape {
            Shape::Mesh(mesh) => builder.add_triangles(&mesh.positions, &mesh.indices),
            Shape::Sphere(sphere) => builder.add_sphere(sphere.center, sphere.radius.abs()),
            Shape::Cone(cone) => {
                builder.add_cone(cone.base, cone.base_radius, cone.apex, cone.apex_radius)
            }
        };
        let id = added.map_err(|source| ShadeError::Geometry {
            object: index,
            source,
        })?;
        debug_assert_eq!(id.0 as usize, index);
    }
    Ok(builder)
}

impl<'s> Tracer<'s> {
    /// Builds the BVH over the scene's objects and precomputes the Gouraud or flat colours.
    pub fn new(scene: &'s Scene, build_options: &BuildOptions) -> Result<Tracer<'s>, ShadeError> {
        let accel = accel_builder(scene)?.build(build_options);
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
            any_inside_only: scene.objects.iter().any(|o| match &o.shape {
                Shape::Sphere(sphere) => sphere.radius < 0.0,
                Shape::Cone(cone) => cone.inside,
                Shape::Mesh(_) => false,
            }),
            local_only: false,
            lane_setup: None,
            large_meshes: scene
                .objects
                .iter()
                .map(|o| match &o.shape {
                    Shape::Mesh(m) => 12 * (m.positions.len() + m.normals.len() + m.indices.len()),
                    _ => 0,
                })
                .sum::<usize>()
                > LARGE_MESH_BYTES,
        };
        tracer.local_only = !scene.lighting.shadows
            && !tracer.any_inside_only
            && (scene.lighting.max_depth <= 1
                || scene
                    .materials
                    .iter()
                    .all(|m| m.reflectivity == Vec3::ZERO && m.transparency == Vec3::ZERO));
        let mut stats = RayStats::default();
        tracer.caches = scene
            .objects
            .iter()
            .map(|object| tracer.build_cache(object, &mut stats))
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

    /// [`Tracer::trace_primary`] of every ray in `rays`, in order, handing each sample to
    /// `out(index, sample)`: the same samples and counts, in batches.
    ///
    /// [`BATCH`] rays are traced, each hit's vertex indices prefetched (and, on meshes
    /// larger than [`LARGE_MESH_BYTES`], the vertices of the hit [`PREFETCH_AHEAD`] rays
    /// back, whose indices have had time to arrive), then the batch is shaded. Shading a mesh
    /// hit reads its indices, then the vertices they name: on meshes larger than the caches,
    /// misses the traversal never had. Batched, they overlap one another and the shading of
    /// other hits instead of waiting behind a traversal each, and the traversal and shading
    /// loops each keep their own code and branch history warm.
    ///
    /// In a [`Tracer::is_local_only`] scene the batch is shaded without the work only
    /// spawned rays need (error bounds, shadow-ray origins, the recursion), its diffuse
    /// hits a group at a time in SIMD lanes where the scene allows (see `tracer/lanes.rs`).
    pub fn trace_primaries(
        &self,
        rays: &[Ray],
        stats: &mut RayStats,
        out: impl FnMut(usize, Sample),
    ) {
        // Decided once per call, so no loop tests it per ray.
        if self.local_only {
            self.batches::<true>(rays, stats, out);
        } else {
            self.batches::<false>(rays, stats, out);
        }
    }

    /// [`Tracer::trace_primaries`]' loop; `LOCAL` is [`Tracer::local_only`]'s value.
    #[inline(always)]
    fn batches<const LOCAL: bool>(
        &self,
        rays: &[Ray],
        stats: &mut RayStats,
        mut out: impl FnMut(usize, Sample),
    ) {
        let mut hits: [Option<Hit>; BATCH] = [None; BATCH];
        for (b, batch) in rays.chunks(BATCH).enumerate() {
            for k in 0..batch.len() {
                stats.eye += 1;
                self.closest_visible_into(&batch[k], &mut hits[k]);
                if let Some(hit) = &hits[k] {
                    self.prefetch_indices(hit);
                }
                // The vertices of a hit whose indices had a few traversals to arrive, where
                // they are likely to be out of the caches.
                if self.large_meshes {
                    if let Some(Some(earlier)) = k.checked_sub(PREFETCH_AHEAD).map(|j| &hits[j]) {
                        self.prefetch_vertices(earlier);
                    }
                }
            }
            let hits = &hits[..batch.len()];
            if self.large_meshes {
                let tail = hits.len().saturating_sub(PREFETCH_AHEAD);
                for hit in hits[tail..].iter().flatten() {
                    self.prefetch_vertices(hit);
                }
            }
            if let (true, Some(setup)) = (LOCAL, &self.lane_setup) {
                let base = b * BATCH;
                self.shade_lanes(setup, batch, hits, stats, |k, s| out(base + k, s));
                continue;
            }
            for (k, (ray, hit)) in batch.iter().zip(hits).enumerate() {
                let sample = if LOCAL {
                    self.shade_local(ray, *hit, stats)
                } else {
                    self.shade_primary(ray, *hit, stats)
                };
                out(b * BATCH + k, sample);
            }
        }
    }

    /// The first half of [`Tracer::trace_primary`]: the eye ray's nearest visible hit.
    #[inline(always)]
    fn primary_hit(&self, ray: &Ray, stats: &mut RayStats) -> Option<Hit> {
        stats.eye += 1;
        self.closest_visible(ray)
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
        let color = self.radiance(ray, &hit, &surface, 1, Vec3::ONE, stats);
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

    /// [`Tracer::shade_primary`] for a [`Tracer::is_local_only`] scene: the same sample (a
    /// unit test pins every bit), without the work only spawned rays need.
    #[inline(always)]
    fn shade_local(&self, ray: &Ray, hit: Option<Hit>, stats: &mut RayStats) -> Sample {
        let Some(hit) = hit else {
            return self.missed();
        };
        stats.eye_hits += 1;
        let surface = self.surface_with::<false>(ray, &hit);
        // `shade` with shadows off asks no visibility and spawns nothing.
        let color = self.shade(ray, &hit, &surface, true, stats);
        Sample {
            color: clamp_color(color),
            depth: hit.t * ray.dir.length(),
            normal: surface.shading,
        }
    }

    /// Starts loading the vertex indices of a mesh hit, the first thing shading it reads (a
    /// hint only: it changes no result; see [`Tracer::trace_primaries`]).
    #[inline]
    fn prefetch_indices(&self, hit: &Hit) {
        // Two fields read alone: a hit just stored is not copied whole (see
        // `Accel::closest_hit_into`).
        if let Some((_, tri)) = self.mesh_triangle(hit.geom.0, hit.prim) {
            prefetch(tri);
        }
    }

    /// The mesh and vertex indices of triangle `prim` of object `geom`; `None` for analytic
    /// shapes (and, for the prefetches' sake, never a panic).
    #[inline]
    fn mesh_triangle(&self, geom: u32, prim: u32) -> Option<(&'s Mesh, &'s [u32; 3])> {
        match &self.scene.objects.get(geom as usize)?.shape {
            Shape::Mesh(mesh) => Some((mesh, mesh.indices.get(prim as usize)?)),
            _ => None,
        }
    }

    /// Starts loading the positions and normals of a mesh hit's vertices (a hint, like
    /// [`Tracer::prefetch_indices`], whose loads this one waits for).
    #[inline]
    fn prefetch_vertices(&self, hit: &Hit) {
        if let Some((mesh, tri)) = self.mesh_triangle(hit.geom.0, hit.prim) {
            for &i in tri {
                if let (Some(p), Some(n)) =
                    (mesh.positions.get(i as usize), mesh.normals.get(i as usize))
                {
                    prefetch(p);
                    prefetch(n);
                }
            }
        }
    }

    /// The colour a secondary ray brings back: the background where it escapes.
    fn trace(&self, ray: &Ray, depth: u32, weight: Vec3, stats: &mut RayStats) -> Vec3 {
        match self.closest_visible(ray) {
            None => self.scene.image.background,
            Some(hit) => {
                let surface = self.surface(ray, &hit);
                self.radiance(ray, &hit, &surface, depth, weight, stats)
            }
        }
    }

    /// Local shading plus the reflected and transmitted rays at one hit. `weight` is what this
    /// hit's colour is multiplied by on its way to the pixel (adaptive depth).
    fn radiance(
        &self,
        ray: &Ray,
        hit: &Hit,
        surface: &SurfacePoint,
        depth: u32,
        weight: Vec3,
        stats: &mut RayStats,
    ) -> Vec3 {
        let primary = depth == 1;
        let mut color = self.shade(ray, hit, surface, primary, stats);
        let material = self.material(self.object(hit));
        let reflects = material.reflectivity != Vec3::ZERO;
        let transmits = material.transparency != Vec3::ZERO;
        if depth >= self.scene.lighting.max_depth || !(reflects || transmits) {
            return color;
        }
        let d = ray.dir.normalize();
        let n = surface.incident;
        // Inside or outside is decided by the geometric normal; the medium outside is vacuum.
        let eta = if surface.back_face {
            material.ior
        } else {
            1.0 / material.ior
        };
        let transmitted = if transmits { refract(d, n, eta) } else { None };
        let (mut kr, mut kt) = (material.reflectivity, material.transparency);
        if material.fresnel {
            let f = fresnel(self.scene.lighting.fresnel, -d.dot(n), eta);
            kr *= f;
            kt *= 1.0 - f;
        }
        if transmits && transmitted.is_none() {
            // Total internal reflection: what would have been transmitted is reflected.
            kr = material.reflectivity + material.transparency;
            kt = Vec3::ZERO;
        }
        let threshold = self.scene.lighting.adaptive_threshold;
        let below = |w: Vec3| (weight * w).max_element() < threshold;
        let geometric = surface.geometric;

        // SPD rule: a reflection ray from every hit on a reflective or transmitting surface.
        if below(kr) {
            stats.adaptive_saved += 1;
        } else {
            let mut r = reflect(d, n);
            if r.dot(geometric) <= 0.0 {
                // An interpolated normal can send the mirror ray into the surface; mirror
                // about the true surface instead.
                r = reflect(d, geometric);
            }
            stats.reflection += 1;
            let origin = offset_origin(surface.point, surface.error, geometric);
            let child = Ray::spawned(origin, r, 0.0, f32::INFINITY);
            color += kr * self.trace(&child, depth + 1, weight * kr, stats);
        }
        if let Some(mut t) = transmitted {
            if below(kt) {
                stats.adaptive_saved += 1;
            } else {
                if t.dot(geometric) >= 0.0 {
                    t = refract(d, geometric, eta).unwrap_or(d);
                }
                stats.refraction += 1;
                let origin = offset_origin(surface.point, surface.error, -geometric);
                let child = Ray::spawned(origin, t, 0.0, f32::INFINITY);
                color += kt * self.trace(&child, depth + 1, weight * kt, stats);
            }
        }
        color
    }

    /// The nearest hit the ray can see. Shapes with NFF's negative radii show only their
    /// inside: a ray arriving from outside passes through them (at most
    /// [`MAX_SHADOW_CROSSINGS`] such surfaces per ray, so no ray can loop).
    #[inline(always)]
    fn closest_visible(&self, ray: &Ray) -> Option<Hit> {
        let hit = self.accel.closest_hit(ray)?;
        if !self.any_inside_only || !self.inside_only(&hit) || ray.dir.dot(hit.ng) > 0.0 {
            return Some(hit);
        }
        self.beyond_inside_only(ray, hit)
    }

    /// [`Tracer::closest_visible`], written into `out` (see [`Accel::closest_hit_into`]).
    #[inline(always)]
    fn closest_visible_into(&self, ray: &Ray, out: &mut Option<Hit>) {
        self.accel.closest_hit_into(ray, out);
        if self.any_inside_only {
            self.visible_into(ray, out);
        }
    }

    /// The rest of [`Tracer::closest_visible_into`] for scenes with inside-only shapes, out of
    /// line so the common loop never copies the hit it has just stored.
    #[cold]
    #[inline(never)]
    fn visible_into(&self, ray: &Ray, out: &mut Option<Hit>) {
        if let Some(hit) = *out {
            let visible = !self.inside_only(&hit) || ray.dir.dot(hit.ng) > 0.0;
            if !visible {
                *out = self.beyond_inside_only(ray, hit);
            }
        }
    }

    /// [`Tracer::closest_visible`] once the first hit is the outside of an inside-only shape,
    /// kept out of line: most scenes have none.
    #[cold]
    #[inline(never)]
    fn beyond_inside_only(&self, ray: &Ray, hit: Hit) -> Option<Hit> {
        let mut ray = *ray;
        let mut hit = hit;
        for _ in 0..MAX_SHADOW_CROSSINGS {
            // From outside (against the outward normal): continue just beyond the surface.
            let surface = self.surface(&ray, &hit);
            let from = offset_origin(surface.point, surface.error, -surface.geometric);
            let travelled = (from - ray.origin).length();
            let tmax = if ray.tmax.is_finite() {
                (ray.tmax - travelled / ray.dir.length()).max(0.0)
            } else {
                f32::INFINITY
            };
            ray = Ray::spawned(from, ray.dir, 0.0, tmax);
            hit = self.accel.closest_hit(&ray)?;
            if !self.inside_only(&hit) || ray.dir.dot(hit.ng) > 0.0 {
                return Some(hit);
            }
        }
        None
    }

    /// Whether the hit shape shows only its inside (NFF's negative radii).
    #[inline]
    fn inside_only(&self, hit: &Hit) -> bool {
        match &self.object(hit).shape {
            Shape::Sphere(sphere) => sphere.radius < 0.0,
            Shape::Cone(cone) => cone.inside,
            Shape::Mesh(_) => false,
        }
    }

    fn object(&self, hit: &Hit) -> &'s Object {
        &self.scene.objects[hit.geom.0 as usize]
    }

    fn material(&self, object: &Object) -> &'s Material {
        &self.scene.materials[object.material.0 as usize]
    }

    fn surface(&self, ray: &Ray, hit: &Hit) -> SurfacePoint {
        self.surface_with::<true>(ray, hit)
    }

    /// The surface point of a hit. Without `SPAWNS` (no ray will leave it) `error` is zero,
    /// `shadow_point` is `point` and `incident` is `shading`: nothing reads them.
    #[inline(always)]
    fn surface_with<const SPAWNS: bool>(&self, ray: &Ray, hit: &Hit) -> SurfacePoint {
        let object = self.object(hit);
        let mut outward = hit.ng;
        let smooth = self.scene.lighting.shading == ShadingMode::Phong;
        let (point, error, shading, shadow_point) = match &object.shape {
            Shape::Mesh(mesh) => {
                let [i0, i1, i2] = mesh.indices[hit.prim as usize];
                let weights = [1.0 - hit.u - hit.v, hit.u, hit.v];
                let vertices = [i0, i1, i2].map(|i| mesh.positions[i as usize]);
                let normals = [i0, i1, i2].map(|i| mesh.normals[i as usize]);
                // Recomputed from the barycentrics rather than origin + t*dir: its error is
                // bounded by the vertices alone, whatever the ray's length. (On SIMD vectors:
                // the same operations in the same order as on Vec3, in fewer instructions.)
                let [w0, w1, w2] = weights;
                let [p0, p1, p2] = vertices.map(Vec3A::from);
                let [n0, n1, n2] = normals.map(Vec3A::from);
                let point = Vec3::from(w0 * p0 + w1 * p1 + w2 * p2);
                let shading = Vec3::from((w0 * n0 + w1 * n1 + w2 * n2).normalize_or(hit.ng.into()));
                // Only shadow rays leave from the lifted point: without shadows it is not
                // worth its three projections.
                let lighting = &self.scene.lighting;
                let shadow_point =
                    if SPAWNS && smooth && lighting.shadow_terminator && lighting.shadows {
                        terminator_point(point, weights, vertices, normals)
                    } else {
                        point
                    };
                let error = if SPAWNS {
                    interpolation_error(weights, vertices)
                } else {
                    Vec3::ZERO
                };
                (point, error, shading, shadow_point)
            }
            Shape::Sphere(sphere) => {
                let along = ray.origin + hit.t * ray.dir - sphere.center;
                // Reprojected onto the sphere, the point's error no longer depends on t.
                let point = sphere.center + along * (sphere.radius.abs() / along.length());
                if sphere.radius < 0.0 {
                    outward = -outward;
                }
                let error = gamma(5) * (point.abs() + sphere.center.abs());
                (point, error, outward, point)
            }
            Shape::Cone(cone) => {
                if cone.inside {
                    outward = -outward;
                }
                let (point, error) = reproject_onto_cone(cone, ray.origin + hit.t * ray.dir);
                (point, error, outward, point)
            }
        };
        let back_face = ray.dir.dot(outward) > 0.0;
        let geometric = if back_face { -outward } else { outward };
        let two_sided = self.two_sided(object);
        let mut shading = if back_face && two_sided {
            -shading
        } else {
            shading
        };
        if smooth {
            // An interpolated normal can face away from the viewer near silhouettes; tilt it
            // back into the viewer's hemisphere so it never shades a visible point black.
            // The sign test needs no unit vector; only a normal that does turn away pays
            // for the normalisation.
            if shading.dot(ray.dir) > 0.0 && shading.dot(geometric) > 0.0 {
                let to_viewer = -ray.dir.normalize();
                let facing = shading.dot(to_viewer);
                if facing < 0.0 {
                    shading = (shading - (facing - 1e-2) * to_viewer).normalize_or(geometric);
                }
            }
        }
        let incident = if !SPAWNS || shading.dot(geometric) >= 0.0 {
            shading
        } else {
            -shading
        };
        SurfacePoint {
            point,
            error,
            shadow_point,
            geometric,
            shading,
            incident,
            back_face,
            back_lit: back_face && two_sided,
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
                    Some(back) if surface.back_lit => back,
                    _ => front,
                };
                match self.scene.lighting.shading {
                    ShadingMode::Flat | ShadingMode::FlatProvoking => colors[hit.prim as usize],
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
                // V of OpenGL's infinite viewer for eye rays (`to_viewer`), decided before
                // the direction is normalised, which only the other cases need.
                let to_viewer = if primary && !self.scene.lighting.local_viewer {
                    self.backward
                } else {
                    -ray.dir.normalize()
                };
                let geometric = surface.geometric;
                self.local(
                    surface.point,
                    surface.shadow_point,
                    surface.error,
                    surface.shading,
                    to_viewer,
                    &self.faces[object.material.0 as usize][usize::from(surface.back_lit)],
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
    #[allow(clippy::too_many_arguments)]
    fn local(
        &self,
        point: Vec3,
        shadow_point: Vec3,
        error: Vec3,
        normal: Vec3,
        to_viewer: Vec3,
        material: &FaceMaterial,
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
                    return Vec3::ONE;
                }
                stats.shadow += 1;
                let origin = offset_origin(shadow_point, error, leave_side(sample));
                self.transmittance(origin, sample)
            },
        )
    }

    /// How much of a light reaches `origin`: 1 unobstructed, 0 behind an opaque object, and
    /// the product of the `transparency` of every transparent surface crossed otherwise (with
    /// `transparent_shadows`; without it any occluder blocks).
    fn transmittance(&self, origin: Vec3, sample: &LightSample) -> Vec3 {
        let finite = sample.distance.is_finite();
        let tmax = |from: Vec3| {
            if finite {
                let target = origin + sample.to_light * sample.distance;
                ((target - from).length() * SHADOW_TMAX_FRACTION).max(0.0)
            } else {
                f32::INFINITY
            }
        };
        let ray = Ray::spawned(origin, sample.to_light, 0.0, tmax(origin));
        let filtered = self.any_transparent && self.scene.lighting.transparent_shadows;
        if !filtered && !self.any_inside_only {
            return if self.accel.occluded(&ray) {
                Vec3::ZERO
            } else {
                Vec3::ONE
            };
        }
        let mut filter = Vec3::ONE;
        let mut ray = ray;
        for _ in 0..MAX_SHADOW_CROSSINGS {
            let Some(hit) = self.closest_visible(&ray) else {
                return filter;
            };
            let kt = if filtered {
                self.material(self.object(&hit)).transparency
            } else {
                Vec3::ZERO
            };
            filter *= kt;
            if filter.max_element() <= 0.0 {
                return Vec3::ZERO;
            }
            let surface = self.surface(&ray, &hit);
            // Continue from just beyond the surface.
            let from = offset_origin(surface.point, surface.error, -surface.geometric);
            ray = Ray::spawned(from, sample.to_light, 0.0, tmax(from));
        }
        Vec3::ZERO
    }

    /// Transmitters are always two-sided: their inside is seen through them.
    fn two_sided(&self, object: &Object) -> bool {
        self.scene.lighting.two_sided || self.material(object).transparency != Vec3::ZERO
    }

    fn build_cache(&self, object: &Object, stats: &mut RayStats) -> ColorCache {
        let Shape::Mesh(mesh) = &object.shape else {
            return ColorCache::PerHit;
        };
        let material = self.material(object);
        let two_sided = self.two_sided(object);
        // A vertex is exact, but the triangles around it pass through it: shadow rays from it
        // leave by the error bound of a point interpolated anywhere on this mesh.
        let extent = mesh
            .positions
            .iter()
            .fold(Vec3::ZERO, |m, p| m.max(p.abs()));
        let error = gamma(7) * extent;
        // One colour per vertex (Gouraud) or per face (flat), for the front and, with two-sided
        // lighting, for the back (the back material, the negated normal).
        let colors = |back: bool, stats: &mut RayStats| -> Vec<Vec3> {
            let face = material.face(back);
            let sign = if back { -1.0 } else { 1.0 };
            match self.scene.lighting.shading {
                ShadingMode::Gouraud | ShadingMode::Phong => mesh
                    .positions
                    .iter()
                    .zip(&mesh.normals)
                    .map(|(&p, &n)| self.lit_vertex(p, error, sign * n, &face, stats))
                    .collect(),
                ShadingMode::Flat => mesh
                    .indices
                    .iter()
                    .map(|&tri| {
                        let third = mesh.positions[tri[2] as usize];
                        self.lit_vertex(third, error, sign * facet_normal(mesh, tri), &face, stats)
                    })
                    .collect(),
                ShadingMode::FlatProvoking => mesh
                    .indices
                    .iter()
                    .map(|&[_, _, third]| {
                        let (p, n) = (mesh.positions[third as usize], mesh.normals[third as usize]);
                        self.lit_vertex(p, error, sign * n, &face, stats)
                    })
                    .collect(),
            }
        };
        if self.scene.lighting.shading == ShadingMode::Phong {
            return ColorCache::PerHit;
        }
        ColorCache::Cached {
            front: colors(false, stats),
            back: two_sided.then(|| colors(true, stats)),
        }
    }

    /// The clamped colour of one vertex, as OpenGL's per-vertex lighting computes it.
    fn lit_vertex(
        &self,
        point: Vec3,
        error: Vec3,
        normal: Vec3,
        material: &FaceMaterial,
        stats: &mut RayStats,
    ) -> Vec3 {
        let to_eye = (self.scene.camera.eye - point).normalize_or(self.backward);
        let to_viewer = self.to_viewer(point, to_eye);
        clamp_color(self.local(
            point,
            point,
            error,
            normal,
            to_viewer,
            material,
            stats,
            |_| normal,
        ))
    }
}

/// The unit facet normal of a triangle (counter-clockwise front), +z for a degenerate one.
fn facet_normal(mesh: &Mesh, [a, b, c]: [u32; 3]) -> Vec3 {
    let p = |i: u32| mesh.positions[i as usize];
    (p(b) - p(a)).cross(p(c) - p(a)).normalize_or(Vec3::Z)
}

/// Hanika, "Hacking the Shadow Terminator", Ray Tracing Gems II ch. 4 (2021): lift a point of a
/// flat triangle onto the smooth surface its vertex normals imply, by projecting it onto each
/// vertex's tangent plane where it lies below it and blending the projections with the
/// barycentrics. Shadow rays from there no longer hit the neighbouring facets of a coarse mesh.
fn terminator_point(
    point: Vec3,
    weights: [f32; 3],
    vertices: [Vec3; 3],
    normals: [Vec3; 3],
) -> Vec3 {
    let mut lifted = Vec3::ZERO;
    for i in 0..3 {
        let below = (point - vertices[i]).dot(normals[i]).min(0.0);
        lifted += weights[i] * (point - below * normals[i]);
    }
    lifted
}

/// Moves a cone hit radially onto the cone at its height, so its error no longer depends on
/// the ray's t; returns the point and its error bound.
fn reproject_onto_cone(cone: &whitted_scene::Cone, point: Vec3) -> (Vec3, Vec3) {
    let axis = cone.apex - cone.base;
    let length = axis.length();
    let a = axis / length;
    let local = point - cone.base;
    let h = local.dot(a);
    let radial = local - h * a;
    let r = cone.base_radius + (cone.apex_radius - cone.base_radius) * (h / length).clamp(0.0, 1.0);
    let distance = radial.length();
    let projected = if distance > 0.0 {
        cone.base + h * a + radial * (r / distance)
    } else {
        point
    };
    let error = gamma(7) * (cone.base.abs() + (h * a).abs() + radial.abs() + projected.abs());
    (projected, error)
}

/// Asks the CPU to start loading the cache line holding `value` (no effect on results; a no-op
/// off x86-64).
#[inline(always)]
fn prefetch<T>(value: &T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch only hints the cache; the pointer comes from a live reference.
    unsafe {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        _mm_prefetch::<_MM_HINT_T0>(value as *const T as *const i8);
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = value;
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;
    use whitted_scene::SpecularModel;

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

    /// The samples and counts of `rays` through `tracer`, with its local-only path on or off.
    fn samples(tracer: &mut Tracer, local: bool, rays: &[Ray]) -> (Vec<Sample>, RayStats) {
        tracer.local_only = local;
        let mut stats = RayStats::default();
        let mut out = vec![Sample::default(); rays.len()];
        tracer.trace_primaries(rays, &mut stats, |i, s| out[i] = s);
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

    /// The reference is the general path (error bounds, shadow origins, the recursion test),
    /// which the Mesa parity suite and the reflection-rule tests pin; the local-only path
    /// must agree with it to the bit on every scene it serves, in every lighting variant.
    #[test]
    fn local_only_samples_equal_the_general_path_bit_for_bit() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
        let mut files: Vec<_> = std::fs::read_dir(&dir)
            .expect("scenes/")
            .map(|e| e.expect("entry").path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml" || e == "nff"))
            .collect();
        files.sort();
        let mut compared = 0;
        let mut hits = 0;
        let mut in_lanes = 0;
        for file in &files {
            let mut base = whitted_scene::load(file).expect("scene loads");
            base.lighting.shadows = false;
            for m in &mut base.materials {
                m.reflectivity = Vec3::ZERO;
                m.transparency = Vec3::ZERO;
            }
            for variant in 0..8 {
                let mut scene = base.clone();
                scene.lighting.two_sided = variant & 1 != 0;
                scene.lighting.local_viewer = variant & 2 != 0;
                if variant & 4 != 0 {
                    // Diffuse only, in Phong mode: the case `lanes` shades a group at a time.
                    scene.lighting.shading = ShadingMode::Phong;
                    for m in &mut scene.materials {
                        m.specular = Vec3::ZERO;
                        if let Some(back) = &mut m.back {
                            back.specular = Vec3::ZERO;
                        }
                    }
                }
                if variant == 3 {
                    scene.lighting.specular = match scene.lighting.specular {
                        SpecularModel::Blinn => SpecularModel::Phong,
                        SpecularModel::Phong => SpecularModel::Blinn,
                    };
                }
                let mut tracer = Tracer::new(&scene, &BuildOptions::default()).expect("builds");
                if !tracer.is_local_only() {
                    continue;
                }
                let rays = eye_rays(&scene, 48);
                let (general, general_stats) = samples(&mut tracer, false, &rays);
                let general = bits(&general);
                // Both lane widths where the CPU has eight: the lanes' SSE and AVX2 paths.
                let widths = match &tracer.lane_setup {
                    Some(setup) if setup.wide => vec![true, false],
                    _ => vec![false],
                };
                for wide in widths {
                    if let Some(setup) = &mut tracer.lane_setup {
                        setup.wide = wide;
                    }
                    let (fast, fast_stats) = samples(&mut tracer, true, &rays);
                    let what = format!("{} variant {variant} (wide {wide})", file.display());
                    assert_eq!(fast_stats, general_stats, "{what}");
                    for (i, (f, g)) in bits(&fast).iter().zip(&general).enumerate() {
                        assert_eq!(f, g, "{what}, ray {i}");
                    }
                }
                compared += 1;
                hits += general_stats.eye_hits;
                in_lanes += tracer.lane_setup.as_ref().map_or(0, |s| s.meshes());
            }
        }
        // Every scene in scenes/ qualifies once its mirrors and glass are cleared.
        assert!(
            compared >= 8 * 10,
            "only {compared} scene variants compared"
        );
        assert!(in_lanes >= 10, "only {in_lanes} meshes shaded in lanes");
        assert!(hits > 10_000, "only {hits} hits compared");
    }
}
