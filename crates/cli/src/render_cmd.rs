//! `whitted render`: load, override, build, render, write.

use crate::args::RenderArgs;
use crate::failure::{bad_input, Classify, Failure};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::Serialize;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;
use whitted_accel::BuildOptions;
use whitted_render::output::{self, Aov, ImageFormat};
use whitted_render::{open, prepare, render_into, Framebuffer, RenderError};
use whitted_scene::Scene;
use whitted_shade::{RayStats, Tracer};

/// Runs `whitted render`.
pub fn run(args: &RenderArgs) -> Result<(), Failure> {
    let start = Instant::now();
    if let Some(t) = args.adaptive {
        if !(t.is_finite() && t >= 0.0) {
            return Err(bad_input(format!(
                "--adaptive {t}: the threshold must be a finite number >= 0"
            )));
        }
    }
    let overrides = args.overrides();
    let prepared = match &args.scene {
        Some(path) => open(path, &overrides),
        None => prepare(whitted_scene::default_scene(), &overrides),
    }
    .bad_input()?;
    let scene = prepared.scene();
    crate::console::show_warnings(&scene.warnings)?;
    // Check every output path before the (possibly long) render, so a typo costs nothing.
    let format = ImageFormat::from_path(&args.output).bad_input()?;
    if args.alpha && format != ImageFormat::Png {
        return Err(bad_input(format!(
            "{}: --alpha needs a .png output",
            args.output.display()
        )));
    }
    let aovs = parse_aovs(&args.aov)?;
    let mut outputs: Vec<&Path> = vec![&args.output];
    outputs.extend(aovs.iter().map(|(_, p)| p.as_path()));
    outputs.extend(args.stats_json.as_deref().filter(|p| *p != Path::new("-")));
    crate::outputs::check_outputs(
        &outputs,
        &args.scene.iter().map(PathBuf::as_path).collect::<Vec<_>>(),
    )?;
    let load_s = start.elapsed().as_secs_f64();

    let build_start = Instant::now();
    let tracer = prepared.tracer(&BuildOptions::default()).bad_input()?;
    let build_s = build_start.elapsed().as_secs_f64();

    let cancel = crate::failure::cancel_on_ctrl_c();
    let (width, height) = (scene.image.width, scene.image.height);
    let camera = prepared.camera();
    let options = prepared.render_options(args.threads, args.adaptive);
    let bar = progress_bar(args.quiet);
    // Depth and normals are kept only when an AOV file asks for them.
    let mut framebuffer = if aovs.is_empty() {
        Framebuffer::color_only(width, height)
    } else {
        Framebuffer::new(width, height)
    }
    .failed()?;
    if args.alpha {
        framebuffer.keep_coverage().failed()?;
    }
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
        Err(RenderError::Cancelled) => return Err(crate::failure::interrupted()),
        Err(error) => return Err(error).failed(),
    };
    let render_s = render_start.elapsed().as_secs_f64();
    stats.add(&tracer.setup_stats());

    // Every file is staged before any is committed: a write that fails (a full disk) leaves
    // all the targets as they were.
    let color = if args.alpha {
        output::stage_color_with_alpha(
            &args.output,
            &framebuffer,
            scene.image.encoding,
            scene.image.background,
        )
    } else {
        output::stage_color(&args.output, &framebuffer, scene.image.encoding)
    };
    let mut staged = vec![color.failed()?];
    for (aov, path) in &aovs {
        staged.push(output::stage_aov(path, &framebuffer, *aov).failed()?);
    }
    let mut json_to_stdout = None;
    if let Some(path) = &args.stats_json {
        let report = StatsReport::new(scene, &tracer, stats, [load_s, build_s, render_s]);
        let text = serde_json::to_string_pretty(&report).failed()?;
        if path == Path::new("-") {
            json_to_stdout = Some(text);
        } else {
            staged.push(output::stage_bytes(path, text.as_bytes()).failed()?);
        }
    }
    output::commit_all(staged).failed()?;
    if let Some(text) = json_to_stdout {
        say!("{text}");
    }
    if !args.quiet {
        note!(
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
    textures: TexturesReport,
    /// How many warnings the loaders gave (each shown on stderr).
    warnings: usize,
}

#[derive(Serialize)]
struct TexturesReport {
    /// Distinct texture files (each loaded once, shared by the materials naming it).
    count: usize,
    /// Bytes held by their texels, every mipmap level.
    bytes: usize,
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
    /// Secondary rays not cast because their eye ray's tree had spent its ray budget.
    budget_cut: u64,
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
                budget_cut: stats.budget_cut,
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
            textures: TexturesReport {
                count: scene.textures.len(),
                bytes: scene.textures.iter().map(|t| t.memory_bytes()).sum(),
            },
            warnings: scene.warnings.len(),
        }
    }
}
