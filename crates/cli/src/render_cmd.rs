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
use whitted_render::{
    open, prepare, render_into, Framebuffer, Prepared, RenderError, RenderOptions, Window,
};
use whitted_scene::Scene;
use whitted_shade::{AccelCache, RayStats, Tracer};

use crate::tile_meta::{Rays, TileMeta};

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
    let mut prepared = match &args.scene {
        Some(path) => open(path, &overrides),
        None => prepare(whitted_scene::default_scene(), &overrides),
    }
    .bad_input()?;
    crate::console::show_warnings(&prepared.scene().warnings)?;
    let (width, height) = (prepared.scene().image.width, prepared.scene().image.height);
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
    if args.resume && !matches!(format, ImageFormat::Png | ImageFormat::Exr) {
        return Err(bad_input(format!(
            "{}: --resume needs a .png or .exr output (what it checks is written inside them)",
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
    // The frames: those asked for, else the animation's where the output has a place for
    // the frame number, else its first; a scene without animation is a still.
    let frames: Vec<Option<u32>> = match (args.frames, prepared.frame_range()) {
        (Some(range), _) => range.frames().map(Some).collect(),
        (None, Some((first, last))) if crate::frames::has_frame_field(&args.output) => {
            (first..=last).map(Some).collect()
        }
        (None, Some((first, last))) => {
            if last > first && !args.quiet {
                note!(
                    "whitted: the animation has {} frames; rendering frame {first} alone (name the output with a run of #, e.g. frame_####.png, for all, or pick with --frames)",
                    u64::from(last - first) + 1
                );
            }
            vec![Some(first)]
        }
        (None, None) => vec![None],
    };
    if frames.len() > 1 {
        let mut patterns: Vec<&Path> = vec![&args.output];
        patterns.extend(aovs.iter().map(|(_, p)| p.as_path()));
        patterns.extend(args.stats_json.as_deref());
        for path in patterns {
            if path == Path::new("-") {
                return Err(bad_input(format!(
                    "--stats-json -: {} frames would print {} documents; name a file with a run of # for the frame number",
                    frames.len(),
                    frames.len()
                )));
            }
            if !crate::frames::has_frame_field(path) {
                return Err(bad_input(format!(
                    "{}: {} frames need a run of # in the file name for the frame number (e.g. out_####.png)",
                    path.display(),
                    frames.len()
                )));
            }
        }
    }
    let inputs: Vec<&Path> = args.scene.iter().map(PathBuf::as_path).collect();
    for &frame in &frames {
        let paths = FramePaths::new(args, &aovs, frame);
        crate::outputs::check_outputs(&paths.all(), &inputs)?;
    }
    let mut options = prepared.render_options(args.threads, args.adaptive);
    options.window = window;
    // What makes the pixels, hashed, so merge can tell a tile from a foreign one and
    // --resume a finished output from a stale one. Posing is a function of the prepared
    // scene and the frame, so the unposed scene's hash and the frame number name a frame.
    // A still says what it is only when rendered with --resume, so a still's bytes are as
    // they always were.
    let base_hash = if window.is_some() || frames[0].is_some() || args.resume {
        let bytes = match &args.scene {
            Some(path) => Some(crate::tile_meta::scene_bytes(path).bad_input()?),
            None => None,
        };
        Some(crate::tile_meta::scene_hash(
            bytes.as_deref(),
            prepared.scene(),
            &options,
        ))
    } else {
        None
    };
    let scene_name = args
        .scene
        .as_ref()
        .map_or("the default scene".to_string(), |p| p.display().to_string());
    // Every frame posed once before any is rendered, so a frame that cannot be posed (its
    // camera degenerate) costs no render and leaves no file.
    for &frame in frames.iter().flatten() {
        prepared
            .pose(frame)
            .map_err(|e| bad_input(format!("{scene_name}: {e}")))?;
    }
    let load_s = start.elapsed().as_secs_f64();

    let cancel = crate::failure::cancel_on_ctrl_c();
    let mut cache = AccelCache::new();
    let job = Job {
        args,
        window,
        aovs: &aovs,
        tile_aovs: &tile_aovs,
        options: &options,
        count: frames.len(),
    };
    let mut framebuffer = job.framebuffer(width, height)?;
    for (k, &frame) in frames.iter().enumerate() {
        let paths = FramePaths::new(args, &aovs, frame);
        let hash = base_hash.as_ref().map(|base| match frame {
            Some(f) => crate::tile_meta::frame_hash(base, f),
            None => base.clone(),
        });
        let meta = hash.map(|hash| job.meta(prepared.scene(), hash, frame));
        if args.resume {
            if let Some(meta) = &meta {
                if crate::frames::is_complete(&paths.output, meta) {
                    if !args.quiet {
                        note!(
                            "whitted: {}: {} is complete; skipped",
                            job.what(frame, k),
                            paths.output.display()
                        );
                    }
                    continue;
                }
            }
        }
        if let Some(f) = frame {
            prepared
                .pose(f)
                .map_err(|e| bad_input(format!("{scene_name}: {e}")))?;
        }
        let build_start = Instant::now();
        let built_before = cache.builds();
        let tracer = prepared
            .tracer_reusing(&BuildOptions::default(), &mut cache)
            .bad_input()?;
        let build_s = build_start.elapsed().as_secs_f64();
        let builds = cache.builds() - built_before;
        job.render_frame(
            &prepared,
            &tracer,
            &paths,
            &mut framebuffer,
            meta,
            &cancel,
            [if k == 0 { load_s } else { 0.0 }, build_s],
            (frame, k, builds),
        )?;
    }
    Ok(())
}

/// The output files of one frame (of the still, `frame` `None`).
struct FramePaths {
    output: PathBuf,
    aovs: Vec<(Aov, PathBuf)>,
    stats_json: Option<PathBuf>,
}

impl FramePaths {
    fn new(args: &RenderArgs, aovs: &[(Aov, PathBuf)], frame: Option<u32>) -> FramePaths {
        let name = |p: &Path| match frame {
            Some(f) => crate::frames::frame_path(p, f),
            None => p.to_path_buf(),
        };
        FramePaths {
            output: name(&args.output),
            aovs: aovs.iter().map(|(a, p)| (*a, name(p))).collect(),
            stats_json: args.stats_json.as_deref().map(|p| {
                if p == Path::new("-") {
                    p.to_path_buf()
                } else {
                    name(p)
                }
            }),
        }
    }

    /// Every file this frame writes (a report on stdout is not a file).
    fn all(&self) -> Vec<&Path> {
        let mut all: Vec<&Path> = vec![&self.output];
        all.extend(self.aovs.iter().map(|(_, p)| p.as_path()));
        all.extend(self.stats_json.as_deref().filter(|p| *p != Path::new("-")));
        all
    }
}

/// What every frame of one `whitted render` shares.
struct Job<'a> {
    args: &'a RenderArgs,
    window: Option<Window>,
    aovs: &'a [(Aov, PathBuf)],
    tile_aovs: &'a [Aov],
    options: &'a RenderOptions,
    /// How many frames the run renders.
    count: usize,
}

impl Job<'_> {
    /// How the progress lines name a frame (`k`: its place in the run) or a still.
    fn what(&self, frame: Option<u32>, k: usize) -> String {
        let part = match (self.window, self.args.tile) {
            (Some(_), Some((i, n))) => format!("tile {i}/{n}"),
            (Some(_), None) => "crop".to_string(),
            (None, _) => String::new(),
        };
        match frame {
            Some(f) => {
                let frame = format!("frame {f} ({} of {})", k + 1, self.count);
                if part.is_empty() {
                    frame
                } else {
                    format!("{frame} {part}")
                }
            }
            None if part.is_empty() => "render".to_string(),
            None => part,
        }
    }

    /// The framebuffer every frame of the run renders into: the window's size, with depth
    /// and normals only where an AOV asks for them, and coverage for `--alpha`.
    fn framebuffer(&self, width: u32, height: u32) -> Result<Framebuffer, Failure> {
        let (w, h) = self
            .window
            .map_or((width, height), |w| (w.width(), w.height()));
        let mut framebuffer = if self.aovs.is_empty() && self.tile_aovs.is_empty() {
            Framebuffer::color_only(w, h)
        } else {
            Framebuffer::new(w, h)
        }
        .failed()?;
        if self.args.alpha {
            framebuffer.keep_coverage().failed()?;
        }
        Ok(framebuffer)
    }

    /// The document a tile or a frame carries (its ray counts filled in after the render).
    fn meta(&self, scene: &Scene, scene_hash: String, frame: Option<u32>) -> TileMeta {
        let (width, height) = (scene.image.width, scene.image.height);
        let window = self
            .window
            .map_or([0, 0, width, height], |w| [w.x0, w.y0, w.x1, w.y1]);
        let aovs = match self.window {
            Some(_) => self
                .tile_aovs
                .iter()
                .map(|a| a.name().to_string())
                .collect(),
            None => self
                .aovs
                .iter()
                .map(|(a, _)| a.name().to_string())
                .collect(),
        };
        TileMeta {
            format: crate::tile_meta::FORMAT.to_string(),
            version: env!("CARGO_PKG_VERSION").to_string(),
            scene_hash,
            full: [width, height],
            window,
            tile: self.args.tile.map(|(i, n)| [i, n]),
            frame,
            encoding: scene.image.encoding.name().to_string(),
            background: scene.image.background.to_array(),
            aovs,
            alpha: self.args.alpha,
            rays: Rays::default(),
            render_s: 0.0,
        }
    }

    /// Renders one frame (or the still) with `tracer` into `framebuffer` (one for the whole
    /// run, [`Job::framebuffer`]: `render_into` overwrites every pixel) and writes its
    /// files, all or none.
    #[allow(clippy::too_many_arguments)]
    fn render_frame(
        &self,
        prepared: &Prepared,
        tracer: &Tracer,
        paths: &FramePaths,
        framebuffer: &mut Framebuffer,
        meta: Option<TileMeta>,
        cancel: &std::sync::atomic::AtomicBool,
        [load_s, build_s]: [f64; 2],
        (frame, k, builds): (Option<u32>, usize, usize),
    ) -> Result<(), Failure> {
        let args = self.args;
        let scene = prepared.scene();
        let (width, height) = (scene.image.width, scene.image.height);
        let window = self.window;
        let camera = prepared.camera();
        let bar = progress_bar(args.quiet);
        let render_start = Instant::now();
        let rendered = render_into(
            tracer,
            &camera,
            framebuffer,
            self.options,
            cancel,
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
        let meta = meta.map(|mut meta| {
            meta.rays = Rays::from(&stats);
            meta.render_s = render_s;
            meta
        });

        // Every file is staged before any is committed: a write that fails (a full disk)
        // leaves all the targets as they were. The image is committed last, so an image in
        // place means its frame's other files are too (what --resume relies on).
        let mut staged = Vec::new();
        for (aov, path) in &paths.aovs {
            staged.push(output::stage_aov(path, framebuffer, *aov).failed()?);
        }
        let color = match (window, &meta) {
            (Some(window), Some(meta)) => output::stage_tile(
                &paths.output,
                framebuffer,
                window,
                (width, height),
                output::TileChannels {
                    depth: self.tile_aovs.contains(&Aov::Depth),
                    normal: self.tile_aovs.contains(&Aov::Normal),
                    coverage: args.alpha,
                },
                &serde_json::to_string(meta).failed()?,
            )
            .failed(),
            _ => crate::outputs::stage_image(
                &paths.output,
                framebuffer,
                scene.image.encoding,
                scene.image.background,
                args.alpha,
                meta.as_ref(),
            ),
        };
        staged.push(color?);
        crate::outputs::commit_with_report(staged, paths.stats_json.as_deref(), || {
            StatsReport::new(
                scene,
                tracer,
                stats,
                (frame, builds),
                [load_s, build_s, render_s],
            )
        })?;
        if !args.quiet {
            let what = self.what(frame, k);
            match window {
                // One plain line per tile or frame, what a scheduler's log keeps.
                Some(window) => note!(
                    "whitted: {what} {window} done in {render_s:.2} s: wrote {} ({}x{} of {width}x{height}, {} rays)",
                    paths.output.display(),
                    window.width(),
                    window.height(),
                    stats.total(),
                ),
                None => note!(
                    "whitted: {}wrote {} ({}x{}, {} rays, {:.3} s)",
                    if frame.is_some() {
                        format!("{what} done: ")
                    } else {
                        String::new()
                    },
                    paths.output.display(),
                    width,
                    height,
                    stats.total(),
                    render_s
                ),
            }
        }
        Ok(())
    }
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
    /// The frame, where the render is one of an animation or of `--frames`.
    #[serde(skip_serializing_if = "Option::is_none")]
    frame: Option<u32>,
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
    /// Trees built for this render (bottom levels, the still part, a top level): after the
    /// first frame of an animation, 0 where nothing moves and 1 (the top level) where
    /// something does.
    builds: usize,
}

impl StatsReport {
    fn new(
        scene: &Scene,
        tracer: &Tracer,
        stats: RayStats,
        (frame, builds): (Option<u32>, usize),
        [load_s, build_s, render_s]: [f64; 3],
    ) -> Self {
        let bvh = tracer.accel().stats();
        StatsReport {
            frame,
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
                builds,
            },
            textures: TexturesReport {
                count: scene.textures.len(),
                bytes: scene.textures.iter().map(|t| t.memory_bytes()).sum(),
            },
            warnings: scene.warnings.len(),
        }
    }
}
