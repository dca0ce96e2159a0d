//! `whitted bench`: BVH traversal throughput (and, behind the `embree` feature, the same rays
//! through Embree 3 side by side).
//!
//! `whitted bench traversal SCENE --light X,Y,Z` loads a scene (any file
//! [`whitted_scene::load`] accepts; a bare .obj is framed as the loader frames it), builds the
//! BVH (median build time over `--repeat` builds), generates every ray into a `Vec` first, then
//! times only the queries, in parallel on a rayon pool of `--threads` workers:
//!
//! - primary: one closest-hit ray through every pixel centre (the render camera's rays);
//! - shadow: from each primary hit point `p` toward the point light, direction
//!   `normalize(light - p)`, `tmin = 1e-4 dist`, `tmax = dist (1 - 1e-4)`, an occlusion query;
//! - incoherent (`--incoherent`): from each primary hit point a uniformly random direction
//!   (`fastrand`'s generator seeded with the pixel index), `tmin = 1e-4 t_primary`,
//!   `tmax = inf`, both a closest-hit and an occlusion query.
//!
//! Every timed pass runs `--repeat` times; the median is reported.

use crate::args::{parse_size, parse_vec3, CameraArgs};
use crate::failure::{bad_input, Classify, Failure};
use clap::{Args, Subcommand};
use glam::Vec3;
use rayon::prelude::*;
use serde::Serialize;
use std::path::PathBuf;
use std::str::FromStr;
use std::time::Instant;
use whitted_accel::{Accel, BuildOptions, BuildPreset, Layout, Ray};
use whitted_render::{camera::CameraRays, open};
use whitted_scene::{Overrides, Scene, Shape};
use whitted_shade::accel_builder;

#[cfg(feature = "embree")]
mod embree;
pub mod replay;

/// `whitted bench ...`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Which benchmark.
    #[command(subcommand)]
    pub which: Benchmark,
}

/// The benchmarks.
#[derive(Debug, Subcommand)]
pub enum Benchmark {
    /// BVH build and traversal throughput: primary, shadow and (optionally) incoherent rays.
    Traversal(TraversalArgs),
    /// A whole render of a scene against the bare traversal of the rays it casts, recorded
    /// by kind and replayed through the BVH queries alone.
    Replay(replay::ReplayArgs),
    /// Run time against error: anti-aliasing and ray-tree settings against a converged
    /// reference (CSV, JSON and an SVG/PNG plot).
    Error(crate::bench_error::ErrorArgs),
}

/// `whitted bench traversal`.
#[derive(Debug, Args)]
pub struct TraversalArgs {
    /// Mesh or scene file: .obj, .ply, .toml or .nff.
    pub scene: PathBuf,
    /// Image size, WIDTHxHEIGHT (one primary ray per pixel centre).
    #[arg(long, value_name = "WxH", value_parser = parse_size)]
    pub size: Option<(u32, u32)>,
    /// Camera position and view.
    #[command(flatten)]
    pub camera: CameraArgs,
    /// The point light shadow rays go to.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub light: [f64; 3],
    /// How many times each build and each pass runs (the median is reported).
    #[arg(long, value_name = "N", default_value_t = 5)]
    pub repeat: usize,
    /// Threads, build preset and node layout.
    #[command(flatten)]
    pub tree: TreeArgs,
    /// Also time a diffuse-only, shadowless render of the same view (every material's
    /// specular, reflection, transmission, emission and ambient set to zero, shadows off)
    /// through the full renderer, against the bare primary-ray pass.
    #[arg(long)]
    pub shade: bool,
    /// Also trace incoherent rays: random directions from the primary hits.
    #[arg(long)]
    pub incoherent: bool,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Also send the same rays through Embree 3 (rtcIntersect1 / rtcOccluded1) on the same
    /// threads and report our throughput over Embree's.
    #[cfg(feature = "embree")]
    #[arg(long)]
    pub embree: bool,
    /// With --embree: build the Embree scene with RTC_SCENE_FLAG_ROBUST (watertight mode).
    #[cfg(feature = "embree")]
    #[arg(long, requires = "embree")]
    pub embree_robust: bool,
}

/// Runs `whitted bench`.
pub fn run(args: &BenchArgs) -> Result<(), Failure> {
    match &args.which {
        Benchmark::Traversal(t) => traversal(t),
        Benchmark::Replay(r) => replay::run(r),
        Benchmark::Error(e) => crate::bench_error::run(e),
    }
}

/// The `--json` document (and the source of the text report).
#[derive(Debug, Serialize)]
struct Report {
    scene: String,
    machine: String,
    threads: usize,
    preset: &'static str,
    /// The node layout built (`4` or `8`).
    layout: &'static str,
    repeats: usize,
    width: u32,
    height: u32,
    triangles: usize,
    primitives: usize,
    /// Instances in the top level (each counted once in `primitives`), and the distinct
    /// bottom levels they place.
    instances: usize,
    bottom_levels: usize,
    /// Bytes of the whole structure: the top level and each bottom level once.
    structure_bytes: usize,
    /// Seconds to read and convert the scene file.
    load_s: f64,
    build_s: f64,
    /// Primitives built per second over `build_s`, in millions.
    build_mprims_per_s: f64,
    sah_cost: f32,
    nodes: usize,
    /// Most entries the 8-wide traversal's stack can hold for this tree (0 when 4-wide).
    stack_need: usize,
    /// Bytes of the finished structure (nodes and primitive packets) per primitive.
    bytes_per_triangle: f64,
    /// The process's peak resident memory (Linux `VmHWM`) once loaded and built: the scene,
    /// the builder's copies and obvhs's working memory included. 0 where unavailable.
    peak_rss_bytes: u64,
    /// `peak_rss_bytes` per primitive.
    peak_bytes_per_triangle: f64,
    primary_rays: usize,
    primary_hits: usize,
    primary_s: f64,
    primary_mrays: f64,
    /// Median CPU seconds of the primary pass (all threads).
    primary_cpu_s: f64,
    /// Million primary rays per CPU-second: steadier than `primary_mrays` on a loaded machine.
    primary_mrays_per_cpu_s: f64,
    shadow_rays: usize,
    shadow_blocked: usize,
    shadow_s: f64,
    shadow_mrays: f64,
    shadow_cpu_s: f64,
    shadow_mrays_per_cpu_s: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    incoherent: Option<IncoherentReport>,
    #[serde(skip_serializing_if = "Option::is_none")]
    embree: Option<EmbreeReport>,
    #[serde(skip_serializing_if = "Option::is_none")]
    shade: Option<ShadeReport>,
}

/// The diffuse-only, shadowless render of the same view against the bare primary pass.
#[derive(Debug, Serialize)]
struct ShadeReport {
    /// Median wall seconds of the render (camera rays, shading, framebuffer writes), into a
    /// framebuffer allocated once before the rounds (`render_into`).
    render_s: f64,
    /// Median over rounds of render seconds / bare primary-pass seconds, timed back to back.
    render_over_primary: f64,
    /// The same ratio of CPU seconds (0 where unavailable): steadier on a shared machine,
    /// since time the cores spend on other processes does not count.
    render_over_primary_cpu: f64,
    /// Ray counts of the render: shadow and secondary rays must be 0.
    eye_rays: u64,
    shadow_rays: u64,
    secondary_rays: u64,
}

#[derive(Debug, Serialize)]
struct IncoherentReport {
    rays: usize,
    hits: usize,
    closest_mrays: f64,
    occluded: usize,
    occluded_mrays: f64,
}

/// Embree's figures on the same rays, and ours over theirs.
#[derive(Debug, Serialize)]
#[cfg_attr(not(feature = "embree"), allow(dead_code))]
struct EmbreeReport {
    /// Whether Embree ran in its robust (watertight) mode.
    robust: bool,
    build_s: f64,
    /// Bytes Embree's memory monitor counts held once the scene is committed (the BVH and
    /// its copies of the vertex and index buffers), and the most it held while building.
    bytes: usize,
    peak_bytes: usize,
    /// Our `structure_bytes` over Embree's `bytes` (< 1: ours is smaller).
    memory_ratio: f64,
    primary_hits: usize,
    primary_mrays: f64,
    shadow_blocked: usize,
    shadow_mrays: f64,
    /// Ours over Embree's (> 1: we are faster): the median over rounds that time our pass
    /// and Embree's back to back, in wall-clock seconds.
    primary_ratio: f64,
    shadow_ratio: f64,
    /// The same in CPU seconds (steadier on a loaded machine).
    primary_ratio_cpu: f64,
    shadow_ratio_cpu: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    incoherent_closest_ratio: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    incoherent_occluded_ratio: Option<f64>,
    /// Whether every hit/blocked count equals ours.
    counts_agree: bool,
}

/// The flags every benchmark that builds a tree and traces it shares.
#[derive(Debug, Args)]
pub struct TreeArgs {
    /// Worker threads for loading, the BVH build and the passes (default: all cores).
    #[arg(long, value_name = "N", value_parser = crate::args::parse_threads)]
    pub threads: Option<usize>,
    /// BVH build preset: fastest, very_fast, fast, medium, slow or very_slow.
    #[arg(long, value_name = "PRESET", default_value = "medium")]
    pub build: String,
    /// BVH node layout: auto (8-wide with AVX2, else 4-wide), 4 or 8.
    #[arg(long, value_name = "LAYOUT", default_value = "auto")]
    pub layout: String,
}

impl TreeArgs {
    /// The build options named by `--build` and `--layout`.
    pub fn options(&self) -> Result<BuildOptions, Failure> {
        let preset = BuildPreset::from_str(&self.build).map_err(|_| {
            bad_input(format!(
                "--build {:?}: expected one of fastest, very_fast, fast, medium, slow, very_slow",
                self.build
            ))
        })?;
        let layout = Layout::from_str(&self.layout)
            .map_err(|_| bad_input(format!("--layout {:?}: expected auto, 4 or 8", self.layout)))?;
        Ok(BuildOptions { preset, layout })
    }

    /// The worker pool of `--threads`.
    pub fn pool(&self) -> Result<rayon::ThreadPool, Failure> {
        let mut pool = rayon::ThreadPoolBuilder::new();
        if let Some(n) = self.threads {
            pool = pool.num_threads(n);
        }
        pool.build().failed()
    }
}

fn traversal(args: &TraversalArgs) -> Result<(), Failure> {
    let BuildOptions { preset, layout } = args.tree.options()?;
    check_repeat(args.repeat)?;
    let load_start = Instant::now();
    let overrides = Overrides {
        size: args.size,
        ..args.camera.overrides()
    };
    let prepared = open(&args.scene, &overrides).bad_input()?;
    crate::console::show_warnings(&prepared.scene().warnings)?;
    let load_s = load_start.elapsed().as_secs_f64();
    let scene = prepared.scene();
    // The light is given in the file's coordinates; the prepared scene is centred on the eye.
    let light = prepared.from_world(glam::DVec3::from(args.light));
    let pool = args.tree.pool()?;
    let threads = pool.current_num_threads();

    // Build (median of the repeats; the last one is kept).
    let mut build_times = Vec::with_capacity(args.repeat);
    let mut accel = None;
    for _ in 0..args.repeat {
        drop(accel.take());
        let options = BuildOptions { preset, layout };
        // Instances' bottom levels are built by `accel_builder`: timed with the rest.
        let start = Instant::now();
        let builder = accel_builder(scene, &options).bad_input()?;
        let built = builder.build(&options);
        build_times.push(start.elapsed().as_secs_f64());
        accel = Some(built);
    }
    let accel = accel.expect("at least one build");
    let build_s = median(&mut build_times);
    let peak_rss = peak_rss_bytes().unwrap_or(0);
    let stats = accel.stats();
    let triangles: usize = scene
        .objects
        .iter()
        .map(|o| match &o.shape {
            Shape::Mesh(m) => m.indices.len(),
            // Every placement counts: the triangles the rays can meet.
            Shape::Instance(i) => i.mesh.indices.len(),
            _ => 0,
        })
        .sum();

    // Rays, all generated before any timing.
    let (width, height) = (scene.image.width, scene.image.height);
    let primary = primary_rays(scene, width, height);
    let mut hits = vec![f32::NAN; primary.len()];
    let (primary_s, primary_cpu_s) = timed_cpu(args.repeat, || {
        pool.install(|| closest_pass(&accel, &primary, &mut hits))
    });
    let primary_hits = hits.iter().filter(|t| !t.is_nan()).count();
    let shadow = shadow_rays(&primary, &hits, light);
    let mut blocked = vec![false; shadow.len()];
    let (shadow_s, shadow_cpu_s) = timed_cpu(args.repeat, || {
        pool.install(|| occluded_pass(&accel, &shadow, &mut blocked))
    });
    let shadow_blocked = blocked.iter().filter(|&&b| b).count();

    let incoherent_rays = args.incoherent.then(|| incoherent_rays(&primary, &hits));
    let incoherent = incoherent_rays.as_ref().map(|rays| {
        let mut t = vec![f32::NAN; rays.len()];
        let closest_s = timed(args.repeat, || {
            pool.install(|| closest_pass(&accel, rays, &mut t))
        });
        let mut b = vec![false; rays.len()];
        let occluded_s = timed(args.repeat, || {
            pool.install(|| occluded_pass(&accel, rays, &mut b))
        });
        (
            IncoherentReport {
                rays: rays.len(),
                hits: t.iter().filter(|t| !t.is_nan()).count(),
                closest_mrays: mrays(rays.len(), closest_s),
                occluded: b.iter().filter(|&&b| b).count(),
                occluded_mrays: mrays(rays.len(), occluded_s),
            },
            closest_s,
            occluded_s,
        )
    });

    let mut report = Report {
        scene: args.scene.display().to_string(),
        machine: machine(),
        threads,
        preset: preset.name(),
        layout: stats.layout.name(),
        repeats: args.repeat,
        width,
        height,
        triangles,
        primitives: stats.primitives,
        instances: stats.instances,
        bottom_levels: accel.bottom_levels().len(),
        structure_bytes: stats.bytes
            + accel
                .bottom_levels()
                .iter()
                .map(|b| b.stats().bytes)
                .sum::<usize>(),
        build_s,
        sah_cost: stats.sah_cost,
        nodes: stats.nodes,
        stack_need: stats.stack_need,
        load_s,
        build_mprims_per_s: mrays(stats.primitives, build_s),
        peak_rss_bytes: peak_rss,
        peak_bytes_per_triangle: peak_rss as f64 / stats.primitives.max(1) as f64,
        bytes_per_triangle: if stats.primitives > 0 {
            stats.bytes as f64 / stats.primitives as f64
        } else {
            0.0
        },
        primary_rays: primary.len(),
        primary_hits,
        primary_s,
        primary_mrays: mrays(primary.len(), primary_s),
        primary_cpu_s,
        primary_mrays_per_cpu_s: mrays(primary.len(), primary_cpu_s),
        shadow_rays: shadow.len(),
        shadow_blocked,
        shadow_s,
        shadow_mrays: mrays(shadow.len(), shadow_s),
        shadow_cpu_s,
        shadow_mrays_per_cpu_s: mrays(shadow.len(), shadow_cpu_s),
        incoherent: None,
        embree: None,
        shade: None,
    };
    if args.shade {
        report.shade = Some(shade_overhead(
            scene,
            BuildOptions { preset, layout },
            &pool,
            &accel,
            &primary,
            args.repeat,
        )?);
    }
    #[cfg(feature = "embree")]
    if args.embree {
        let sets = embree::RaySets {
            primary: &primary,
            shadow: &shadow,
            incoherent: incoherent_rays.as_deref(),
        };
        let ours = embree::Ours {
            accel: &accel,
            primary_hits,
            shadow_blocked,
            structure_bytes: report.structure_bytes,
            incoherent: incoherent
                .as_ref()
                .map(|(r, c, o)| (*c, *o, r.hits, r.occluded)),
        };
        report.embree = Some(embree::compare(
            scene,
            &pool,
            args.repeat,
            &sets,
            &ours,
            args.embree_robust,
        )?);
    }
    let _ = &incoherent_rays;
    report.incoherent = incoherent.map(|(r, _, _)| r);
    if args.json {
        say!("{}", serde_json::to_string_pretty(&report).failed()?);
    } else {
        print_text(&report);
    }
    Ok(())
}

/// One ray through every pixel centre, row by row from the top.
fn primary_rays(scene: &Scene, width: u32, height: u32) -> Vec<Ray> {
    let camera = CameraRays::new(&scene.camera, width, height);
    let mut rays = Vec::with_capacity(width as usize * height as usize);
    for y in 0..height {
        for x in 0..width {
            rays.push(camera.ray(x as f32 + 0.5, y as f32 + 0.5));
        }
    }
    rays
}

/// One occlusion ray from each primary hit toward the light (see the module doc).
pub(crate) fn shadow_rays(primary: &[Ray], hits: &[f32], light: Vec3) -> Vec<Ray> {
    primary
        .iter()
        .zip(hits)
        .filter(|(_, t)| !t.is_nan())
        .filter_map(|(ray, &t)| {
            let p = ray.at(t);
            let to = light - p;
            let dist = to.length();
            (dist > 0.0 && dist.is_finite())
                .then(|| Ray::new(p, to / dist, 1e-4 * dist, dist * (1.0 - 1e-4)))
        })
        .collect()
}

/// From each primary hit a random direction, uniform on the sphere (deterministic).
fn incoherent_rays(primary: &[Ray], hits: &[f32]) -> Vec<Ray> {
    primary
        .iter()
        .zip(hits)
        .enumerate()
        .filter(|(_, (_, t))| !t.is_nan())
        .map(|(i, (ray, &t))| {
            let mut rng = fastrand::Rng::with_seed(i as u64 ^ 0x5EED_0FBE_EF00);
            let z = 2.0 * rng.f32() - 1.0;
            let phi = std::f32::consts::TAU * rng.f32();
            let r = (1.0 - z * z).max(0.0).sqrt();
            let dir = Vec3::new(r * phi.cos(), r * phi.sin(), z);
            // Eye rays are not unit length: 1e-4 of the distance to the hit, not of t.
            Ray::new(ray.at(t), dir, 1e-4 * t * ray.dir.length(), f32::INFINITY)
        })
        .collect()
}

/// Rays per rayon task: small enough to balance, large enough to amortise the scheduling.
pub(crate) const CHUNK: usize = 1024;

/// Closest hit of every ray; `out[i]` is the hit distance or NaN.
pub(crate) fn closest_pass(accel: &Accel, rays: &[Ray], out: &mut [f32]) {
    rays.par_chunks(CHUNK)
        .zip(out.par_chunks_mut(CHUNK))
        .for_each(|(rays, out)| {
            for (ray, o) in rays.iter().zip(out) {
                *o = accel.closest_hit(ray).map_or(f32::NAN, |h| h.t);
            }
        });
}

pub(crate) fn occluded_pass(accel: &Accel, rays: &[Ray], out: &mut [bool]) {
    rays.par_chunks(CHUNK)
        .zip(out.par_chunks_mut(CHUNK))
        .for_each(|(rays, out)| {
            for (ray, o) in rays.iter().zip(out) {
                *o = accel.occluded(ray);
            }
        });
}

/// Median wall-clock seconds of `repeat` runs of `pass`.
pub(crate) fn timed(repeat: usize, pass: impl FnMut()) -> f64 {
    timed_cpu(repeat, pass).0
}

/// Median wall-clock seconds and median CPU seconds (all threads of the process, from
/// `/proc/self/task/*/schedstat`; 0 where that is unavailable) of `repeat` runs of `pass`.
/// CPU time does not count the time other processes hold the cores, so on a loaded machine
/// it is the steadier figure.
pub(crate) fn timed_cpu(repeat: usize, mut pass: impl FnMut()) -> (f64, f64) {
    let (mut wall, mut cpu) = (Vec::new(), Vec::new());
    for _ in 0..repeat {
        let c0 = process_cpu_ns();
        let start = Instant::now();
        pass();
        wall.push(start.elapsed().as_secs_f64());
        let c1 = process_cpu_ns();
        cpu.push(
            c0.zip(c1)
                .map_or(0.0, |(a, b)| b.saturating_sub(a) as f64 * 1e-9),
        );
    }
    (median(&mut wall), median(&mut cpu))
}

/// Nanoseconds on CPU of every thread of this process so far (Linux schedstat).
pub(crate) fn process_cpu_ns() -> Option<u64> {
    let mut total = 0u64;
    for task in std::fs::read_dir("/proc/self/task").ok()? {
        let text = std::fs::read_to_string(task.ok()?.path().join("schedstat")).ok()?;
        total += text.split_whitespace().next()?.parse::<u64>().ok()?;
    }
    Some(total)
}

/// The median of `values` (sorted in place by `f64::total_cmp`): the middle value, or the
/// mean of the two middle values of an even count. Every bench's medians are this one's.
///
/// # Panics
/// If `values` is empty.
pub(crate) fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

pub(crate) fn mrays(rays: usize, seconds: f64) -> f64 {
    if seconds > 0.0 {
        rays as f64 / seconds / 1e6
    } else {
        0.0
    }
}

/// The most runs `--repeat` may ask for: each is a whole build or pass.
const MAX_REPEAT: usize = 1000;

/// `--repeat N`: 1 to [`MAX_REPEAT`].
pub(crate) fn check_repeat(repeat: usize) -> Result<(), Failure> {
    if !(1..=MAX_REPEAT).contains(&repeat) {
        return Err(bad_input(format!(
            "--repeat must be 1 to {MAX_REPEAT}, got {repeat}"
        )));
    }
    Ok(())
}

/// The CPU model and core count, from /proc/cpuinfo where it exists.
/// Times the diffuse-only, shadowless render of `scene`'s view and the bare primary pass
/// (`primary` through `accel`) alternately, `repeat` rounds after one untimed round of each.
fn shade_overhead(
    scene: &Scene,
    options: BuildOptions,
    pool: &rayon::ThreadPool,
    accel: &Accel,
    primary: &[Ray],
    repeat: usize,
) -> Result<ShadeReport, Failure> {
    let mut diffuse = Scene::clone(scene);
    diffuse.lighting.shadows = false;
    for m in &mut diffuse.materials {
        m.ambient = Vec3::ZERO;
        m.specular = Vec3::ZERO;
        m.emission = Vec3::ZERO;
        m.reflectivity = Vec3::ZERO;
        m.transparency = Vec3::ZERO;
        m.back = None;
    }
    diffuse.lighting.ambient = Vec3::ZERO;
    let diffuse = diffuse.validate().failed()?;
    let tracer = whitted_shade::Tracer::new(&diffuse, &options).failed()?;
    let (w, h) = (diffuse.image.width, diffuse.image.height);
    let camera = CameraRays::new(&diffuse.camera, w, h);
    let render_options = whitted_render::RenderOptions::default();
    let cancel = std::sync::atomic::AtomicBool::new(false);
    let mut hits = vec![f32::NAN; primary.len()];
    let mut stats = whitted_shade::RayStats::default();
    // Allocated once, as the bare pass's `hits` are: a frame renders into the framebuffer
    // of the one before. Colour only, as `whitted render` keeps without `--aov`.
    let mut fb = whitted_render::Framebuffer::color_only(w, h).failed()?;
    let mut render = || -> Result<(), Failure> {
        stats = pool
            .install(|| {
                whitted_render::render_into(
                    &tracer,
                    &camera,
                    &mut fb,
                    &render_options,
                    &cancel,
                    |_, _| {},
                )
            })
            .failed()?;
        Ok(())
    };
    pool.install(|| closest_pass(accel, primary, &mut hits));
    render()?;
    let (mut render_s, mut ratio, mut ratio_cpu) = (Vec::new(), Vec::new(), Vec::new());
    let cpu_s = |a: Option<u64>, b: Option<u64>| {
        a.zip(b)
            .map_or(0.0, |(a, b)| b.saturating_sub(a) as f64 * 1e-9)
    };
    for _ in 0..repeat {
        let c0 = process_cpu_ns();
        let start = Instant::now();
        pool.install(|| closest_pass(accel, primary, &mut hits));
        let p = start.elapsed().as_secs_f64();
        let c1 = process_cpu_ns();
        let start = Instant::now();
        render()?;
        let r = start.elapsed().as_secs_f64();
        let c2 = process_cpu_ns();
        render_s.push(r);
        ratio.push(r / p);
        let (pc, rc) = (cpu_s(c0, c1), cpu_s(c1, c2));
        ratio_cpu.push(if pc > 0.0 { rc / pc } else { 0.0 });
    }
    Ok(ShadeReport {
        render_s: median(&mut render_s),
        render_over_primary: median(&mut ratio),
        render_over_primary_cpu: median(&mut ratio_cpu),
        eye_rays: stats.eye,
        shadow_rays: stats.shadow,
        secondary_rays: stats.reflection + stats.refraction,
    })
}

/// Peak resident set size of this process so far (`VmHWM` in `/proc/self/status`).
fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

pub(crate) fn machine() -> String {
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|text| {
            text.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_owned())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_owned());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!("{model}, {cores} cores")
}

fn print_text(r: &Report) {
    say!(
        "{} ({}x{}), {}, {} threads",
        r.scene,
        r.width,
        r.height,
        r.machine,
        r.threads
    );
    say!(
        "load: {:.3} s; peak memory {:.1} MiB ({:.0} bytes/primitive)",
        r.load_s,
        r.peak_rss_bytes as f64 / (1024.0 * 1024.0),
        r.peak_bytes_per_triangle
    );
    say!(
        "build ({}, {}-wide): {:.3} ms median of {} ({:.2} Mprims/s), SAH cost {:.2}, {} nodes, stack need {}, {:.1} bytes/primitive, {} primitives ({} triangles)",
        r.preset,
        r.layout,
        r.build_s * 1e3,
        r.repeats,
        r.build_mprims_per_s,
        r.sah_cost,
        r.nodes,
        r.stack_need,
        r.bytes_per_triangle,
        r.primitives,
        r.triangles
    );
    if r.instances > 0 {
        say!(
            "instances: {} placing {} bottom levels; structure {:.1} MiB with each bottom level once",
            r.instances,
            r.bottom_levels,
            r.structure_bytes as f64 / (1024.0 * 1024.0)
        );
    }
    say!(
        "primary:  {:>9} rays, {:>9} hits,    {:8.3} Mrays/s ({:.3} per CPU-second)",
        r.primary_rays,
        r.primary_hits,
        r.primary_mrays,
        r.primary_mrays_per_cpu_s
    );
    say!(
        "shadow:   {:>9} rays, {:>9} blocked, {:8.3} Mrays/s ({:.3} per CPU-second)",
        r.shadow_rays,
        r.shadow_blocked,
        r.shadow_mrays,
        r.shadow_mrays_per_cpu_s
    );
    if let Some(i) = &r.incoherent {
        say!(
            "incoherent closest:  {:>9} rays, {:>9} hits,    {:8.3} Mrays/s",
            i.rays,
            i.hits,
            i.closest_mrays
        );
        say!(
            "incoherent occluded: {:>9} rays, {:>9} blocked, {:8.3} Mrays/s",
            i.rays,
            i.occluded,
            i.occluded_mrays
        );
    }
    if let Some(s) = &r.shade {
        say!(
            "diffuse-only shadowless render: {:.3} ms, {:.3}x the bare primary pass (CPU time: {:.3}x) ({} eye, {} shadow, {} secondary rays)",
            s.render_s * 1e3,
            s.render_over_primary,
            s.render_over_primary_cpu,
            s.eye_rays,
            s.shadow_rays,
            s.secondary_rays
        );
    }
    if let Some(e) = &r.embree {
        say!(
            "embree{}: build {:.3} ms, {:.1} MiB held ({:.1} MiB at the peak), ours/embree {:.3}x; primary {:.3} Mrays/s ({} hits), shadow {:.3} Mrays/s ({} blocked)",
            if e.robust { " (robust)" } else { "" },
            e.build_s * 1e3,
            e.bytes as f64 / (1024.0 * 1024.0),
            e.peak_bytes as f64 / (1024.0 * 1024.0),
            e.memory_ratio,
            e.primary_mrays,
            e.primary_hits,
            e.shadow_mrays,
            e.shadow_blocked
        );
        say!(
            "ours/embree: primary {:.3}x, shadow {:.3}x (CPU time: {:.3}x, {:.3}x){}{}; counts {}",
            e.primary_ratio,
            e.shadow_ratio,
            e.primary_ratio_cpu,
            e.shadow_ratio_cpu,
            e.incoherent_closest_ratio
                .map_or(String::new(), |x| format!(", incoherent closest {x:.3}x")),
            e.incoherent_occluded_ratio
                .map_or(String::new(), |x| format!(", incoherent occluded {x:.3}x")),
            if e.counts_agree { "agree" } else { "DIFFER" }
        );
    }
}
