//! `whitted render`: load, override, build, render, write.

use crate::args::RenderArgs;
use crate::failure::{bad_input, Classify, Failure};
use glam::Vec3;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::Serialize;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;
use whitted_accel::BuildOptions;
use whitted_render::output::{self, Aov, ImageFormat};
use whitted_render::{camera::CameraRays, render_into, Framebuffer, RenderError, RenderOptions};
use whitted_scene::{Scene, ShadingMode};
use whitted_shade::{RayStats, Tracer};

/// Runs `whitted render`.
pub fn run(args: &RenderArgs) -> Result<(), Failure> {
    let start = Instant::now();
    let mut scene = match &args.scene {
        Some(path) => whitted_scene::load(path).bad_input()?,
        None => whitted_scene::default_scene(),
    };
    apply_overrides(&mut scene, args)?;
    scene.recenter_on_eye();
    // Check every output path before the (possibly long) render, so a typo costs nothing.
    let format = ImageFormat::from_path(&args.output).bad_input()?;
    let aovs = parse_aovs(&args.aov)?;
    if args.threads == Some(0) {
        return Err(bad_input("--threads must be at least 1"));
    }
    let load_s = start.elapsed().as_secs_f64();

    let build_start = Instant::now();
    let tracer = Tracer::new(&scene, &BuildOptions::default()).bad_input()?;
    let build_s = build_start.elapsed().as_secs_f64();

    let cancel = Arc::new(AtomicBool::new(false));
    {
        let cancel = Arc::clone(&cancel);
        // Best effort: without a handler Ctrl-C still kills us, and the atomic writes still
        // guarantee no truncated image.
        let _ = ctrlc::set_handler(move || cancel.store(true, Ordering::SeqCst));
    }
    let (width, height) = (scene.image.width, scene.image.height);
    let camera = CameraRays::new(&scene.camera, width, height);
    let options = RenderOptions {
        samples: scene.image.samples,
        threads: args.threads,
        corners: args.spd,
        adaptive: args.adaptive,
    };
    let bar = progress_bar(args.quiet);
    // Depth and normals are kept only when an AOV file asks for them.
    let mut framebuffer = if aovs.is_empty() {
        Framebuffer::color_only(width, height)
    } else {
        Framebuffer::new(width, height)
    }
    .failed()?;
    let render_start = Instant::now();
    let rendered = render_into(
        &tracer,
        &camera,
        &mut framebuffer,
        &options,
        &cancel,
        |done, total| {
            bar.set_length(total);
            bar.set_position(done.max(bar.position()));
        },
    );
    bar.finish_and_clear();
    let mut stats = match rendered {
        Ok(result) => result,
        Err(RenderError::Cancelled) => {
            return Err(anyhow::anyhow!("interrupted; no image written")).failed()
        }
        Err(error) => return Err(error).failed(),
    };
    let render_s = render_start.elapsed().as_secs_f64();
    stats.add(&tracer.setup_stats());

    output::write_color(&args.output, &framebuffer, scene.image.encoding).failed()?;
    let _ = format;
    for (aov, path) in &aovs {
        output::write_aov(path, &framebuffer, *aov).failed()?;
    }
    if let Some(path) = &args.stats_json {
        let report = StatsReport::new(&scene, &tracer, stats, [load_s, build_s, render_s]);
        write_json(path, &report).failed()?;
    }
    if !args.quiet {
        eprintln!(
            "whitted: wrote {} ({}x{}, {} rays, {:.3} s)",
            args.output.display(),
            width,
            height,
            stats.total(),
            render_s
        );
    }
    Ok(())
}

fn apply_overrides(scene: &mut Scene, args: &RenderArgs) -> Result<(), Failure> {
    if let Some((w, h)) = args.size {
        scene.image.width = w;
        scene.image.height = h;
    }
    let camera = &mut scene.camera;
    if let Some(v) = args.eye {
        camera.eye = Vec3::from(v);
    }
    if let Some(v) = args.look_at {
        camera.look_at = Vec3::from(v);
    }
    if let Some(v) = args.up {
        camera.up = Vec3::from(v);
    }
    if let Some(fov) = args.fov {
        camera.fov_y = fov;
    }
    camera
        .validate()
        .map_err(|message| bad_input(format!("camera: {message}")))?;
    if let Some(mode) = &args.shading {
        scene.lighting.shading = match mode.as_str() {
            "flat" => ShadingMode::Flat,
            "flat_provoking" => ShadingMode::FlatProvoking,
            "gouraud" => ShadingMode::Gouraud,
            _ => ShadingMode::Phong,
        };
    }
    if let Some(spp) = args.spp {
        if spp == 0 {
            return Err(bad_input("--spp must be at least 1"));
        }
        scene.image.samples = spp;
    }
    if let Some(t) = args.adaptive {
        if !(t.is_finite() && t >= 0.0) {
            return Err(bad_input(format!(
                "--adaptive {t}: the threshold must be a finite number >= 0"
            )));
        }
    }
    if args.no_shadows {
        scene.lighting.shadows = false;
    }
    if let Some(depth) = args.max_depth {
        if depth == 0 {
            return Err(bad_input(
                "--max-depth must be at least 1 (the eye ray is depth 1)",
            ));
        }
        scene.lighting.max_depth = depth;
    }
    if args.two_sided {
        scene.lighting.two_sided = true;
    }
    if args.spd {
        let from_nff = args
            .scene
            .as_ref()
            .and_then(|p| p.extension())
            .is_some_and(|e| e.eq_ignore_ascii_case("nff"));
        apply_spd_rules(scene, from_nff);
    }
    Ok(())
}

/// The SPD testing procedure (Haines, SPD Readme): 512 x 512 pixels from 513 x 513 eye rays at
/// the pixel corners, each pixel the mean of its four corners; depth 5 with the eye ray at
/// depth 1; every reflection and refraction ray the materials ask for (no adaptive cutoff).
fn apply_spd_rules(scene: &mut Scene, from_nff: bool) {
    if from_nff {
        // The NFF loader widened the file's view angle (which runs between the centres of the
        // edge pixels) to an edge-to-edge fov for pixel-centre rays. Under corner sampling the
        // outermost rays lie on the image edges, so the edge-to-edge fov is the angle itself.
        let rows = scene.image.height.max(2) as f32;
        let half = (scene.camera.fov_y.to_radians() / 2.0).tan() * (rows - 1.0) / rows;
        scene.camera.fov_y = 2.0 * half.atan().to_degrees();
    }
    scene.image.width = 512;
    scene.image.height = 512;
    scene.image.samples = 1;
    scene.lighting.max_depth = 5;
    scene.lighting.adaptive_threshold = 0.0;
}
fn parse_aovs(specs: &[String]) -> Result<Vec<(Aov, PathBuf)>, Failure> {
    specs
        .iter()
        .map(|spec| {
            let (name, file) = spec.split_once('=').ok_or_else(|| {
                bad_input(format!(
                    "--aov {spec:?}: expected NAME=FILE, e.g. depth=depth.pfm"
                ))
            })?;
            let aov: Aov = name
                .parse()
                .map_err(|e| bad_input(format!("--aov {spec:?}: {e}")))?;
            let path = PathBuf::from(file);
            match ImageFormat::from_path(&path).bad_input()? {
                ImageFormat::Pfm | ImageFormat::Exr => Ok((aov, path)),
                _ => Err(bad_input(format!(
                    "--aov {spec:?}: AOVs are written as .pfm or .exr, not {}",
                    path.display()
                ))),
            }
        })
        .collect()
}

fn progress_bar(quiet: bool) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(0), ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template(
        "{spinner} rendering [{bar:40}] {percent}% {elapsed} (eta {eta})",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

/// The `--stats-json` document.
#[derive(Serialize)]
struct StatsReport {
    rays: RaysReport,
    time: TimeReport,
    image: ImageReport,
    bvh: BvhReport,
}

#[derive(Serialize)]
struct RaysReport {
    eye: u64,
    eye_hits: u64,
    shadow: u64,
    reflection: u64,
    refraction: u64,
    /// Secondary rays not cast because of the adaptive depth threshold.
    adaptive_saved: u64,
    total: u64,
}

#[derive(Serialize)]
struct TimeReport {
    load_s: f64,
    build_s: f64,
    render_s: f64,
}

#[derive(Serialize)]
struct ImageReport {
    width: u32,
    height: u32,
    samples: u32,
}

#[derive(Serialize)]
struct BvhReport {
    primitives: usize,
    nodes: usize,
    sah_cost: f32,
    bytes: usize,
}

impl StatsReport {
    fn new(
        scene: &Scene,
        tracer: &Tracer,
        stats: RayStats,
        [load_s, build_s, render_s]: [f64; 3],
    ) -> Self {
        let bvh = tracer.accel().stats();
        StatsReport {
            rays: RaysReport {
                eye: stats.eye,
                eye_hits: stats.eye_hits,
                shadow: stats.shadow,
                reflection: stats.reflection,
                refraction: stats.refraction,
                adaptive_saved: stats.adaptive_saved,
                total: stats.total(),
            },
            time: TimeReport {
                load_s,
                build_s,
                render_s,
            },
            image: ImageReport {
                width: scene.image.width,
                height: scene.image.height,
                samples: scene.image.samples,
            },
            bvh: BvhReport {
                primitives: bvh.primitives,
                nodes: bvh.nodes,
                sah_cost: bvh.sah_cost,
                bytes: bvh.bytes,
            },
        }
    }
}

/// Writes JSON atomically (temporary file, then rename), like the images.
fn write_json(path: &Path, report: &StatsReport) -> anyhow::Result<()> {
    let text = serde_json::to_string_pretty(report)?;
    output::write_bytes_atomic(path, text.as_bytes())?;
    Ok(())
}
