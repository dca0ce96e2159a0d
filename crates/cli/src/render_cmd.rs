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
use whitted_render::{open, prepare, render_into, Framebuffer, RenderError, Window};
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
    let (width, height) = (scene.image.width, scene.image.height);
    // The window of a tile or crop render, checked against the final image size.
    let window = match (args.tile, args.crop) {
        (Some((index, count)), _) => Some(
            Window::tile(index, count, width, height)
                .map_err(|e| bad_input(format!("--tile {index}/{count}: {e}")))?,
        ),
        (None, Some(crop)) => Some(Window::new(crop, width, height).map_err(|e| {
            let [x0, y0, x1, y1] = crop;
            bad_input(format!("--crop {x0},{y0},{x1},{y1}: {e}"))
        })?),
        (None, None) => None,
    };
    let flag = if args.tile.is_some() {
        "--tile"
    } else {
        "--crop"
    };
    // Check every output path before the (possibly long) render, so a typo costs nothing.
    let format = ImageFormat::from_path(&args.output).bad_input()?;
    if window.is_some() && format != ImageFormat::Exr {
        return Err(bad_input(format!(
            "{}: {flag} writes an .exr (its data window places the pixels in the image)",
            args.output.display()
        )));
    }
    if args.alpha && format != ImageFormat::Png && window.is_none() {
        return Err(bad_input(format!(
            "{}: --alpha needs a .png output",
            args.output.display()
        )));
    }
    let aovs = match window {
        None => parse_aovs(&args.aov)?,
        Some(_) => Vec::new(),
    };
    let tile_aovs = match window {
        None => Vec::new(),
        Some(_) => parse_tile_aovs(&args.aov, flag)?,
    };
    let mut outputs: Vec<&Path> = vec![&args.output];
    outputs.extend(aovs.iter().map(|(_, p)| p.as_path()));
    outputs.extend(args.stats_json.as_deref().filter(|p| *p != Path::new("-")));
    crate::outputs::check_outputs(
        &outputs,
        &args.scene.iter().map(PathBuf::as_path).collect::<Vec<_>>(),
    )?;
    let mut options = prepared.render_options(args.threads, args.adaptive);
    options.window = window;
    // What makes a tile's pixels, hashed, so merge can tell its tiles from a foreign one.
    let hash = match window {
        None => None,
        Some(_) => {
            let bytes = match &args.scene {
                Some(path) => Some(crate::tile_meta::scene_bytes(path).bad_input()?),
                None => None,
            };
            Some(crate::tile_meta::scene_hash(
                bytes.as_deref(),
                scene,
                &options,
            ))
        }
    };
    let load_s = start.elapsed().as_secs_f64();

    let build_start = Instant::now();
    let tracer = prepared.tracer(&BuildOptions::default()).bad_input()?;
    let build_s = build_start.elapsed().as_secs_f64();

    let cancel = crate::failure::cancel_on_ctrl_c();
    let camera = prepared.camera();
    let bar = progress_bar(args.quiet);
    let (fb_width, fb_height) = window.map_or((width, height), |w| (w.width(), w.height()));
    // Depth and normals are kept only when an AOV file asks for them.
    let mut framebuffer = if aovs.is_empty() && tile_aovs.is_empty() {
        Framebuffer::color_only(fb_width, fb_height)
    } else {
        Framebuffer::new(fb_width, fb_height)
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
    let color = match (window, &hash) {
        (Some(window), Some(hash)) => {
            let meta = crate::tile_meta::TileMeta {
                format: crate::tile_meta::FORMAT.to_string(),
                version: env!("CARGO_PKG_VERSION").to_string(),
                scene_hash: hash.clone(),
                full: [width, height],
                window: [window.x0, window.y0, window.x1, window.y1],
                tile: args.tile.map(|(i, n)| [i, n]),
                encoding: scene.image.encoding.name().to_string(),
                background: scene.image.background.to_array(),
                aovs: tile_aovs.iter().map(|a| a.name().to_string()).collect(),
                alpha: args.alpha,
                rays: crate::tile_meta::Rays::from(&stats),
                render_s,
            };
            let text = serde_json::to_string(&meta).failed()?;
            let channels = output::TileChannels {
                depth: tile_aovs.contains(&Aov::Depth),
                normal: tile_aovs.contains(&Aov::Normal),
                coverage: args.alpha,
            };
            output::stage_tile(
                &args.output,
                &framebuffer,
                window,
                (width, height),
                channels,
                &text,
            )
        }
        _ if args.alpha => output::stage_color_with_alpha(
            &args.output,
            &framebuffer,
            scene.image.encoding,
            scene.image.background,
        ),
        _ => output::stage_color(&args.output, &framebuffer, scene.image.encoding),
    };
    let mut staged = vec![color.failed()?];
    for (aov, path) in &aovs {
        staged.push(output::stage_aov(path, &framebuffer, *aov).failed()?);
    }
    crate::outputs::commit_with_report(staged, args.stats_json.as_deref(), || {
        StatsReport::new(scene, &tracer, stats, [load_s, build_s, render_s])
    })?;
    if !args.quiet {
        match (window, args.tile) {
            // One plain line per tile, what a scheduler's log keeps.
            (Some(window), tile) => {
                let what = match tile {
                    Some((i, n)) => format!("tile {i}/{n}"),
                    None => "crop".to_string(),
                };
                note!(
                    "whitted: {what} {window} done in {render_s:.2} s: wrote {} ({}x{} of {width}x{height}, {} rays)",
                    args.output.display(),
                    window.width(),
                    window.height(),
                    stats.total(),
                );
            }
            (None, _) => note!(
                "whitted: wrote {} ({}x{}, {} rays, {:.3} s)",
                args.output.display(),
                width,
                height,
                stats.total(),
                render_s
            ),
        }
    }
    Ok(())
}

/// A tile's `--aov` flags: bare names (`depth`, `normal`), carried as channels of its EXR.
fn parse_tile_aovs(specs: &[String], flag: &str) -> Result<Vec<Aov>, Failure> {
    let mut aovs: Vec<Aov> = Vec::new();
    for spec in specs {
        if spec.contains('=') {
            return Err(bad_input(format!(
                "--aov {spec:?}: with {flag} an AOV travels in the tile's .exr; give its name alone (--aov depth), and FILE to whitted merge"
            )));
        }
        let aov: Aov = spec
            .parse()
            .map_err(|e| bad_input(format!("--aov {spec:?}: {e}")))?;
        if !aovs.contains(&aov) {
            aovs.push(aov);
        }
    }
    Ok(aovs)
}

pub(crate) fn parse_aovs(specs: &[String]) -> Result<Vec<(Aov, PathBuf)>, Failure> {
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
