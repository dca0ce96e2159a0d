//! `whitted bench error SCENE`: run time against error, over the anti-aliasing and ray-tree
//! settings.
//!
//! 1. **Reference**: SCENE rendered with `--reference-spp` (default 256) stratified samples per
//!    pixel, `max_depth` 16 and the adaptive-depth threshold 0 (every ray the materials ask
//!    for). It is rendered and timed once.
//! 2. **Settings**, every one rendered `--repeat` times (default 3), in rounds (each round
//!    renders every setting once, so a slow spell of the machine falls on all of them alike);
//!    the time is the median wall-clock time of the `render` call (the BVH is built once per
//!    setting, outside the timing):
//!    * `uniform`: stratified k x k sampling, 1, 4, 16 and 64 spp;
//!    * `adaptive`: Whitted's adaptive supersampling ([`whitted_render::adaptive`]) at
//!      thresholds 0.3, 0.1, 0.03, 0.01 and 0.003, with 3 subdivision levels (what
//!      `whitted render --adaptive` uses: at most 81 rays per pixel) and with 4 (289);
//!    * `max_depth`: ray-tree depth 1 to 8, at 16 spp and the scene's adaptive-depth threshold;
//!    * `depth_threshold`: the adaptive-depth threshold ([`whitted_scene::Lighting`]'s
//!      `adaptive_threshold`) 0, 1/512, 1/64 and 1/8, at 16 spp and the scene's depth;
//!    * `reference`: the reference against itself (RMSE 0), a check of the pipeline.
//!
//!    The `uniform` and `adaptive` rows use the scene's own depth and threshold.
//! 3. **Error** of each setting against the reference: RMSE, PSNR, SSIM and FLIP from
//!    [`whitted_metrics`], on display values (the scene's encoding applied).
//! 4. **Outputs** in `--out` (default `bench-error/`): `bench_error.csv`, `bench_error.json`
//!    (with the machine, from /proc/cpuinfo, and the UTC date), and `bench_error.svg` /
//!    `bench_error.png`: RMSE against time, both on log scales, one marker shape per group,
//!    with the Pareto front (no other setting is both faster and more accurate) drawn as a line
//!    and ringed. plotters draws both; its bitmap backend needs a TrueType font for text and no
//!    crate ships one, so the PNG's text is drawn afterwards with the public-domain 8x8 bitmap
//!    font of the `font8x8` crate, by [`whitted_metrics::text`] as the comparison picture's
//!    captions are (the SVG uses SVG text).
//! 5. **The target**: the fastest adaptive setting whose RMSE is at most 16-spp uniform
//!    sampling's, and its time over 16 spp's (the issue asks for at most 0.40). Printed and
//!    stored in the JSON as `target`.

use crate::args::parse_size;
use crate::bench_cmd::median;
use crate::failure::{bad_input, Classify, Failure};
use clap::Args;
use glam::Vec3;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;
use whitted_accel::BuildOptions;
use whitted_metrics::{text, ImageRef, Metrics};
use whitted_render::adaptive::render_adaptive;
use whitted_render::output;
use whitted_render::{camera::CameraRays, open, render, Framebuffer, RenderOptions};
use whitted_scene::{Encoding, Overrides, Scene, ValidScene};
use whitted_shade::Tracer;

/// `whitted bench error`.
#[derive(Debug, Args)]
pub struct ErrorArgs {
    /// Scene file: .toml, .obj or .nff.
    pub scene: PathBuf,
    /// Image size, WIDTHxHEIGHT (default: the scene's).
    #[arg(long, value_name = "WxH", value_parser = parse_size)]
    pub size: Option<(u32, u32)>,
    /// Samples per pixel of the reference (a stratified grid when square).
    #[arg(long, value_name = "N", default_value_t = 256)]
    pub reference_spp: u32,
    /// Timed runs of each setting (the median is reported).
    #[arg(long, value_name = "N", default_value_t = 3)]
    pub repeat: usize,
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Output directory for the CSV, JSON, SVG and PNG files (created if missing).
    #[arg(long, value_name = "DIR", default_value = "bench-error")]
    pub out: PathBuf,
    /// No per-setting progress lines on stderr.
    #[arg(short, long)]
    pub quiet: bool,
}

/// The reference's ray-tree depth.
const REFERENCE_DEPTH: u32 = 16;

/// The adaptive supersampling thresholds swept.
const ADAPTIVE_THRESHOLDS: [f32; 5] = [0.3, 0.1, 0.03, 0.01, 0.003];

/// The subdivision levels swept: `whitted render --adaptive`'s 3, and one more.
const ADAPTIVE_LEVELS: [u32; 2] = [3, 4];

/// One setting to measure.
#[derive(Clone, Debug)]
struct Setting {
    group: &'static str,
    label: String,
    /// Uniform samples per pixel, or `None` for adaptive supersampling.
    spp: Option<u32>,
    adaptive: Option<f32>,
    /// Subdivision levels of adaptive supersampling.
    levels: Option<u32>,
    max_depth: u32,
    depth_threshold: f32,
}

/// One row of the outputs.
#[derive(Debug, Serialize)]
struct Row {
    group: &'static str,
    label: String,
    spp: Option<u32>,
    adaptive_threshold: Option<f32>,
    adaptive_levels: Option<u32>,
    max_depth: u32,
    depth_threshold: f32,
    /// Median wall-clock seconds of the render.
    time_s: f64,
    /// Every run's seconds, in order.
    times_s: Vec<f64>,
    eye_rays: u64,
    total_rays: u64,
    rmse: f64,
    /// `None` (JSON null) where infinite: identical images.
    psnr_db: Option<f64>,
    ssim: f64,
    flip: f64,
    /// On the Pareto front of (time, RMSE) among the non-reference rows.
    pareto: bool,
}

/// The target figure.
#[derive(Debug, Serialize)]
struct Target {
    uniform16_rmse: f64,
    uniform16_time_s: f64,
    /// The fastest adaptive setting with RMSE <= 16 spp's, if any.
    best_adaptive: Option<String>,
    best_adaptive_rmse: Option<f64>,
    best_adaptive_time_s: Option<f64>,
    /// `best_adaptive_time_s / uniform16_time_s`.
    time_ratio: Option<f64>,
    /// The ratio the issue asks for at most.
    goal: f64,
    met: bool,
}

/// The JSON document.
#[derive(Debug, Serialize)]
struct Report {
    scene: String,
    machine: String,
    date_utc: String,
    threads: usize,
    repeat: usize,
    width: u32,
    height: u32,
    reference_spp: u32,
    reference_max_depth: u32,
    reference_depth_threshold: f32,
    reference_time_s: f64,
    rows: Vec<Row>,
    target: Option<Target>,
}

/// Runs `whitted bench error`.
pub fn run(args: &ErrorArgs) -> Result<(), Failure> {
    if args.repeat == 0 {
        return Err(bad_input("--repeat must be at least 1"));
    }
    if args.reference_spp == 0 {
        return Err(bad_input("--reference-spp must be at least 1"));
    }
    if args.threads == Some(0) {
        return Err(bad_input("--threads must be at least 1"));
    }
    let overrides = Overrides {
        size: args.size,
        ..Overrides::default()
    };
    let prepared = open(&args.scene, &overrides).bad_input()?;
    let base = prepared.scene();
    std::fs::create_dir_all(&args.out)
        .map_err(|e| bad_input(format!("{}: cannot create: {e}", args.out.display())))?;
    let pool = {
        let mut b = rayon::ThreadPoolBuilder::new();
        if let Some(n) = args.threads {
            b = b.num_threads(n);
        }
        b.build().failed()?
    };
    let threads = pool.current_num_threads();
    let (width, height) = (base.image.width, base.image.height);
    let encoding = base.image.encoding;
    let camera = prepared.camera();
    let log = |text: String| {
        if !args.quiet {
            eprintln!("whitted bench error: {text}");
        }
    };

    // The reference.
    let reference_scene = with_lighting(base, REFERENCE_DEPTH, 0.0)?;
    let tracer = Tracer::new(&reference_scene, &BuildOptions::default()).bad_input()?;
    let reference_options = RenderOptions {
        samples: args.reference_spp,
        threads: None,
        ..RenderOptions::default()
    };
    log(format!(
        "reference: {} spp, depth {REFERENCE_DEPTH}, threshold 0, {width}x{height}",
        args.reference_spp
    ));
    let (reference, reference_time_s, reference_stats) =
        pool.install(|| timed_render(&tracer, &camera, width, height, &reference_options))?;
    drop(tracer);
    let reference = display(&reference, encoding);
    let reference_img = ImageRef {
        width,
        height,
        pixels: &reference,
    };

    // The settings, each scene variant with its own tracer.
    let settings = settings(base);
    let scenes: Vec<ValidScene> = settings
        .iter()
        .map(|s| with_lighting(base, s.max_depth, s.depth_threshold))
        .collect::<Result<_, _>>()?;
    let tracers = scenes
        .iter()
        .map(|scene| Tracer::new(scene, &BuildOptions::default()).bad_input())
        .collect::<Result<Vec<_>, _>>()?;
    let mut times = vec![Vec::with_capacity(args.repeat); settings.len()];
    let mut measured: Vec<Option<(Metrics, u64, u64)>> = vec![None; settings.len()];
    for round in 0..args.repeat {
        for (i, (setting, tracer)) in settings.iter().zip(&tracers).enumerate() {
            let options = RenderOptions {
                samples: setting.spp.unwrap_or(1),
                ..RenderOptions::default()
            };
            let (fb, seconds, stats) =
                pool.install(|| match (setting.adaptive, setting.levels) {
                    (Some(threshold), Some(levels)) => {
                        timed_adaptive(tracer, &camera, width, height, threshold, levels)
                    }
                    _ => timed_render(tracer, &camera, width, height, &options),
                })?;
            times[i].push(seconds);
            if round == 0 {
                let pixels = display(&fb, encoding);
                let img = ImageRef {
                    width,
                    height,
                    pixels: &pixels,
                };
                let m = Metrics::compute(&reference_img, &img).failed()?;
                log(format!(
                    "{} {}: {:.4} s, RMSE {:.5}",
                    setting.group, setting.label, seconds, m.rmse
                ));
                measured[i] = Some((m, stats.eye, stats.total()));
            }
        }
    }

    let mut rows: Vec<Row> = settings
        .iter()
        .zip(times)
        .zip(measured)
        .map(|((s, mut t), m)| {
            let (m, eye_rays, total_rays) = m.expect("measured in round 0");
            let times_s = t.clone();
            Row {
                group: s.group,
                label: s.label.clone(),
                spp: s.spp,
                adaptive_threshold: s.adaptive,
                adaptive_levels: s.levels,
                max_depth: s.max_depth,
                depth_threshold: s.depth_threshold,
                time_s: median(&mut t),
                times_s,
                eye_rays,
                total_rays,
                rmse: m.rmse,
                psnr_db: m.psnr_db.is_finite().then_some(m.psnr_db),
                ssim: m.ssim,
                flip: m.flip,
                pareto: false,
            }
        })
        .collect();
    let self_metrics = Metrics::compute(&reference_img, &reference_img).failed()?;
    rows.push(Row {
        group: "reference",
        label: format!(
            "{} spp, depth {REFERENCE_DEPTH}, threshold 0",
            args.reference_spp
        ),
        spp: Some(args.reference_spp),
        adaptive_threshold: None,
        adaptive_levels: None,
        max_depth: REFERENCE_DEPTH,
        depth_threshold: 0.0,
        time_s: reference_time_s,
        times_s: vec![reference_time_s],
        eye_rays: reference_stats.eye,
        total_rays: reference_stats.total(),
        rmse: self_metrics.rmse,
        psnr_db: self_metrics
            .psnr_db
            .is_finite()
            .then_some(self_metrics.psnr_db),
        ssim: self_metrics.ssim,
        flip: self_metrics.flip,
        pareto: false,
    });
    mark_pareto(&mut rows);
    let target = target(&rows);

    let report = Report {
        scene: args.scene.display().to_string(),
        machine: machine(),
        date_utc: date_utc(),
        threads,
        repeat: args.repeat,
        width,
        height,
        reference_spp: args.reference_spp,
        reference_max_depth: REFERENCE_DEPTH,
        reference_depth_threshold: 0.0,
        reference_time_s,
        rows,
        target,
    };
    output::write_bytes_atomic(&args.out.join("bench_error.csv"), csv(&report).as_bytes())
        .failed()?;
    let json = serde_json::to_string_pretty(&report).failed()?;
    output::write_bytes_atomic(&args.out.join("bench_error.json"), json.as_bytes()).failed()?;
    write_plots(&args.out, &report).failed()?;
    print!("{}", text(&report));
    Ok(())
}

/// The settings swept (module docs).
fn settings(scene: &Scene) -> Vec<Setting> {
    let depth = scene.lighting.max_depth;
    let threshold = scene.lighting.adaptive_threshold;
    let mut out = Vec::new();
    for spp in [1u32, 4, 16, 64] {
        out.push(Setting {
            group: "uniform",
            label: format!("{spp} spp"),
            spp: Some(spp),
            adaptive: None,
            levels: None,
            max_depth: depth,
            depth_threshold: threshold,
        });
    }
    for levels in ADAPTIVE_LEVELS {
        for t in ADAPTIVE_THRESHOLDS {
            out.push(Setting {
                group: "adaptive",
                label: format!("threshold {t}, {levels} levels"),
                spp: None,
                adaptive: Some(t),
                levels: Some(levels),
                max_depth: depth,
                depth_threshold: threshold,
            });
        }
    }
    for d in 1..=8u32 {
        out.push(Setting {
            group: "max_depth",
            label: format!("depth {d}, 16 spp"),
            spp: Some(16),
            adaptive: None,
            levels: None,
            max_depth: d,
            depth_threshold: threshold,
        });
    }
    for (name, t) in [
        ("0", 0.0f32),
        ("1/512", 1.0 / 512.0),
        ("1/64", 1.0 / 64.0),
        ("1/8", 1.0 / 8.0),
    ] {
        out.push(Setting {
            group: "depth_threshold",
            label: format!("depth threshold {name}, 16 spp"),
            spp: Some(16),
            adaptive: None,
            levels: None,
            max_depth: depth,
            depth_threshold: t,
        });
    }
    out
}

fn with_lighting(base: &Scene, max_depth: u32, threshold: f32) -> Result<ValidScene, Failure> {
    let mut scene = base.clone();
    scene.lighting.max_depth = max_depth;
    scene.lighting.adaptive_threshold = threshold;
    scene.validate().bad_input()
}

/// One render and its wall-clock seconds.
fn timed_render(
    tracer: &Tracer,
    camera: &CameraRays,
    width: u32,
    height: u32,
    options: &RenderOptions,
) -> Result<(Framebuffer, f64, whitted_shade::RayStats), Failure> {
    let cancel = AtomicBool::new(false);
    let start = Instant::now();
    let (fb, stats) =
        render(tracer, camera, width, height, options, &cancel, |_, _| {}).failed()?;
    Ok((fb, start.elapsed().as_secs_f64(), stats))
}

/// One adaptive render (`levels` subdivisions) and its wall-clock seconds.
fn timed_adaptive(
    tracer: &Tracer,
    camera: &CameraRays,
    width: u32,
    height: u32,
    threshold: f32,
    levels: u32,
) -> Result<(Framebuffer, f64, whitted_shade::RayStats), Failure> {
    let cancel = AtomicBool::new(false);
    let start = Instant::now();
    let (fb, stats) = render_adaptive(
        tracer,
        camera,
        width,
        height,
        threshold,
        levels,
        None,
        &cancel,
        |_, _| {},
    )
    .failed()?;
    Ok((fb, start.elapsed().as_secs_f64(), stats))
}

/// Display values: what an 8-bit file holds before rounding (compare's convention).
fn display(fb: &Framebuffer, encoding: Encoding) -> Vec<Vec3> {
    fb.color
        .iter()
        .map(|c| match encoding {
            Encoding::Linear => c.clamp(Vec3::ZERO, Vec3::ONE),
            Encoding::Srgb => {
                let f = |v: f32| output::srgb_oetf(f64::from(v.clamp(0.0, 1.0))) as f32;
                Vec3::new(f(c.x), f(c.y), f(c.z))
            }
        })
        .collect()
}

/// Marks the rows (other than the reference) that no other row beats on both time and RMSE.
fn mark_pareto(rows: &mut [Row]) {
    let points: Vec<(f64, f64, bool)> = rows
        .iter()
        .map(|r| (r.time_s, r.rmse, r.group != "reference"))
        .collect();
    for (i, row) in rows.iter_mut().enumerate() {
        let (t, e, counted) = points[i];
        row.pareto = counted
            && !points
                .iter()
                .enumerate()
                .any(|(j, &(t2, e2, c2))| j != i && c2 && t2 <= t && e2 <= e && (t2 < t || e2 < e));
    }
}

/// The target: adaptive at 16-spp error in at most 40% of its time.
fn target(rows: &[Row]) -> Option<Target> {
    const GOAL: f64 = 0.4;
    let u16 = rows
        .iter()
        .find(|r| r.group == "uniform" && r.spp == Some(16))?;
    let best = rows
        .iter()
        .filter(|r| r.group == "adaptive" && r.rmse <= u16.rmse)
        .min_by(|a, b| a.time_s.total_cmp(&b.time_s));
    let ratio = best.map(|b| b.time_s / u16.time_s);
    Some(Target {
        uniform16_rmse: u16.rmse,
        uniform16_time_s: u16.time_s,
        best_adaptive: best.map(|b| b.label.clone()),
        best_adaptive_rmse: best.map(|b| b.rmse),
        best_adaptive_time_s: best.map(|b| b.time_s),
        time_ratio: ratio,
        goal: GOAL,
        met: ratio.is_some_and(|r| r <= GOAL),
    })
}

fn csv(report: &Report) -> String {
    let mut s = format!(
        "# whitted bench error: scene {}, {}x{}, reference {} spp depth {} threshold 0, {} threads, \
         median of {}; machine: {}; date: {}\n",
        report.scene.replace(['\n', ','], " "),
        report.width,
        report.height,
        report.reference_spp,
        report.reference_max_depth,
        report.threads,
        report.repeat,
        report.machine.replace(['\n', ','], " "),
        report.date_utc
    );
    s.push_str(
        "group,label,spp,adaptive_threshold,adaptive_levels,max_depth,depth_threshold,time_s,eye_rays,\
         total_rays,rmse,psnr_db,ssim,flip,pareto\n",
    );
    let opt = |v: Option<String>| v.unwrap_or_default();
    for r in &report.rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{:.6},{},{},{:.6e},{},{:.6},{:.6},{}",
            r.group,
            r.label.replace(',', ";"),
            opt(r.spp.map(|v| v.to_string())),
            opt(r.adaptive_threshold.map(|v| v.to_string())),
            opt(r.adaptive_levels.map(|v| v.to_string())),
            r.max_depth,
            r.depth_threshold,
            r.time_s,
            r.eye_rays,
            r.total_rays,
            r.rmse,
            r.psnr_db.map_or("inf".to_string(), |v| format!("{v:.3}")),
            r.ssim,
            r.flip,
            r.pareto
        );
    }
    s
}

fn text(report: &Report) -> String {
    let mut s = format!(
        "scene {} at {}x{}, {} threads, median of {} runs\nmachine: {}\ndate: {}\n\
         reference: {} spp, depth {}, threshold 0: {:.3} s\n\n",
        report.scene,
        report.width,
        report.height,
        report.threads,
        report.repeat,
        report.machine,
        report.date_utc,
        report.reference_spp,
        report.reference_max_depth,
        report.reference_time_s
    );
    let _ = writeln!(
        s,
        "{:<16} {:<32} {:>10} {:>11} {:>11} {:>9} {:>8}  pareto",
        "group", "setting", "time (s)", "eye rays", "RMSE", "PSNR dB", "FLIP"
    );
    for r in &report.rows {
        let _ = writeln!(
            s,
            "{:<16} {:<32} {:>10.4} {:>11} {:>11.3e} {:>9} {:>8.4}  {}",
            r.group,
            r.label,
            r.time_s,
            r.eye_rays,
            r.rmse,
            r.psnr_db.map_or("inf".into(), |v| format!("{v:.2}")),
            r.flip,
            if r.pareto { "*" } else { "" }
        );
    }
    if let Some(t) = &report.target {
        let _ = writeln!(s);
        match (&t.best_adaptive, t.time_ratio) {
            (Some(best), Some(ratio)) => {
                let _ = writeln!(
                    s,
                    "adaptive vs 16 spp: {best} reaches RMSE {:.3e} <= {:.3e} in {:.4} s vs {:.4} s: \
                     time ratio {ratio:.3} (goal <= {:.2}: {})",
                    t.best_adaptive_rmse.unwrap_or(f64::NAN),
                    t.uniform16_rmse,
                    t.best_adaptive_time_s.unwrap_or(f64::NAN),
                    t.uniform16_time_s,
                    t.goal,
                    if t.met { "met" } else { "NOT met" }
                );
            }
            _ => {
                let _ = writeln!(
                    s,
                    "adaptive vs 16 spp: no adaptive threshold reaches 16 spp's RMSE {:.3e} \
                     (goal not met)",
                    t.uniform16_rmse
                );
            }
        }
    }
    s
}

// ---------------------------------------------------------------------------------------------
// The plot

const PLOT_W: u32 = 960;
const PLOT_H: u32 = 640;

/// A text label to draw: the SVG draws it as SVG text, the PNG with the 8x8 bitmap font
/// ([`whitted_metrics::text`]), centred vertically on `y`.
struct Label {
    text: String,
    x: i32,
    y: i32,
    /// -1 left-aligned at x, 0 centred, 1 right-aligned.
    align: i32,
    /// Pixel scale of the bitmap font (the SVG's font size is 11 x scale).
    scale: i32,
}

/// The groups, in legend order, with their colours.
const GROUPS: [(&str, RGBColor); 4] = [
    ("uniform", RGBColor(31, 119, 180)),
    ("adaptive", RGBColor(214, 39, 40)),
    ("max_depth", RGBColor(44, 160, 44)),
    ("depth_threshold", RGBColor(255, 127, 14)),
];

fn write_plots(dir: &Path, report: &Report) -> anyhow::Result<()> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (PLOT_W, PLOT_H)).into_drawing_area();
        let labels = plot(&root, report).map_err(|e| anyhow::anyhow!("plot: {e}"))?;
        for l in labels {
            let pos = match l.align {
                -1 => Pos::new(HPos::Left, VPos::Center),
                0 => Pos::new(HPos::Center, VPos::Center),
                _ => Pos::new(HPos::Right, VPos::Center),
            };
            let style =
                TextStyle::from(("sans-serif", 11.0 * f64::from(l.scale)).into_font()).pos(pos);
            root.draw_text(&l.text, &style, (l.x, l.y))
                .map_err(|e| anyhow::anyhow!("plot: {e}"))?;
        }
        root.present().map_err(|e| anyhow::anyhow!("plot: {e}"))?;
    }
    output::write_bytes_atomic(&dir.join("bench_error.svg"), svg.as_bytes())?;

    let mut rgb = vec![0u8; (PLOT_W * PLOT_H * 3) as usize];
    let labels = {
        let root = BitMapBackend::with_buffer(&mut rgb, (PLOT_W, PLOT_H)).into_drawing_area();
        let labels = plot(&root, report).map_err(|e| anyhow::anyhow!("plot: {e}"))?;
        root.present().map_err(|e| anyhow::anyhow!("plot: {e}"))?;
        labels
    };
    let mut fb = Framebuffer::new(PLOT_W, PLOT_H)?;
    for (c, p) in fb.color.iter_mut().zip(rgb.chunks_exact(3)) {
        *c = Vec3::new(f32::from(p[0]), f32::from(p[1]), f32::from(p[2])) / 255.0;
    }
    for l in &labels {
        let s = l.scale.max(1) as u32;
        let width = i64::from(text::text_width(&l.text, s));
        let x = match l.align {
            -1 => i64::from(l.x),
            0 => i64::from(l.x) - width / 2,
            _ => i64::from(l.x) - width,
        };
        let y = i64::from(l.y) - 4 * i64::from(s);
        text::draw_text(
            &mut fb.color,
            PLOT_W,
            &l.text,
            (x, y),
            s,
            Vec3::ZERO,
            0..i64::from(PLOT_W),
        );
    }
    output::write_color(&dir.join("bench_error.png"), &fb, Encoding::Linear)?;
    Ok(())
}

/// Draws the chart without text (plotters' text would need a font on the bitmap backend) and
/// returns the labels to draw on it.
fn plot<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    report: &Report,
) -> Result<Vec<Label>, String>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let pts: Vec<&Row> = report
        .rows
        .iter()
        .filter(|r| r.group != "reference" && r.rmse > 0.0 && r.time_s > 0.0)
        .collect();
    let (mut t0, mut t1, mut e0, mut e1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for r in &pts {
        t0 = t0.min(r.time_s);
        t1 = t1.max(r.time_s);
        e0 = e0.min(r.rmse);
        e1 = e1.max(r.rmse);
    }
    if pts.is_empty() {
        (t0, t1, e0, e1) = (1e-3, 1.0, 1e-3, 1.0);
    }
    // Whole decades around the data.
    let (t0, t1) = (
        10f64.powf((t0 * 0.8).log10().floor()),
        10f64.powf((t1 * 1.25).log10().ceil()),
    );
    let (e0, e1) = (
        10f64.powf((e0 * 0.8).log10().floor()),
        10f64.powf((e1 * 1.25).log10().ceil()),
    );
    let mut chart = ChartBuilder::on(root)
        .margin_top(50)
        .margin_right(200)
        .margin_left(80)
        .margin_bottom(60)
        .build_cartesian_2d((t0..t1).log_scale(), (e0..e1).log_scale())
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(0)
        .y_labels(0)
        .draw()
        .map_err(err)?;
    let mut labels = Vec::new();
    // Decade grid lines with 2 and 5 between, and labels at the decades.
    let grid = RGBColor(225, 225, 225);
    let decades = |lo: f64, hi: f64| {
        let mut v = Vec::new();
        let mut d = lo;
        while d <= hi * 1.0001 {
            for m in [1.0, 2.0, 5.0] {
                if d * m <= hi * 1.0001 {
                    v.push((d * m, m == 1.0));
                }
            }
            d *= 10.0;
        }
        v
    };
    for (x, major) in decades(t0, t1) {
        let c = if major { RGBColor(190, 190, 190) } else { grid };
        chart
            .draw_series(LineSeries::new([(x, e0), (x, e1)], c))
            .map_err(err)?;
        if major {
            let (px, py) = chart.backend_coord(&(x, e0));
            labels.push(Label {
                text: format!("{x}"),
                x: px,
                y: py + 14,
                align: 0,
                scale: 1,
            });
        }
    }
    for (y, major) in decades(e0, e1) {
        let c = if major { RGBColor(190, 190, 190) } else { grid };
        chart
            .draw_series(LineSeries::new([(t0, y), (t1, y)], c))
            .map_err(err)?;
        if major {
            let (px, py) = chart.backend_coord(&(t0, y));
            labels.push(Label {
                text: format!("{y:e}"),
                x: px - 6,
                y: py,
                align: 1,
                scale: 1,
            });
        }
    }
    // The Pareto front, then the points.
    let mut front: Vec<(f64, f64)> = pts
        .iter()
        .filter(|r| r.pareto)
        .map(|r| (r.time_s, r.rmse))
        .collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    chart
        .draw_series(LineSeries::new(front.clone(), BLACK.stroke_width(1)))
        .map_err(err)?;
    chart
        .draw_series(
            front
                .iter()
                .map(|&p| Circle::new(p, 8, BLACK.stroke_width(1))),
        )
        .map_err(err)?;
    for (i, (group, color)) in GROUPS.iter().enumerate() {
        let style = color.filled();
        for r in pts.iter().filter(|r| r.group == *group) {
            let p = (r.time_s, r.rmse);
            match i {
                0 => chart.draw_series([Circle::new(p, 4, style)]),
                1 => chart.draw_series([TriangleMarker::new(p, 6, style)]),
                2 => chart.draw_series([Cross::new(p, 4, color.stroke_width(2))]),
                _ => chart.draw_series([Circle::new(p, 4, color.stroke_width(2))]),
            }
            .map_err(err)?;
        }
        // Legend, right of the chart.
        let (lx, ly) = (PLOT_W as i32 - 185, 70 + 22 * i as i32);
        let pen = match i {
            0 => root.draw(&Circle::new((lx, ly), 4, style)),
            1 => root.draw(&TriangleMarker::new((lx, ly), 6, style)),
            2 => root.draw(&Cross::new((lx, ly), 4, color.stroke_width(2))),
            _ => root.draw(&Circle::new((lx, ly), 4, color.stroke_width(2))),
        };
        pen.map_err(err)?;
        labels.push(Label {
            text: (*group).to_string(),
            x: lx + 12,
            y: ly,
            align: -1,
            scale: 1,
        });
    }
    let ly = 70 + 22 * GROUPS.len() as i32;
    let lx = PLOT_W as i32 - 185;
    root.draw(&Circle::new((lx, ly), 8, BLACK.stroke_width(1)))
        .map_err(err)?;
    labels.push(Label {
        text: "Pareto front".into(),
        x: lx + 12,
        y: ly,
        align: -1,
        scale: 1,
    });
    // Point labels for uniform sampling (the adaptive points are too close to label).
    for r in pts.iter().filter(|r| r.group == "uniform") {
        let (px, py) = chart.backend_coord(&(r.time_s, r.rmse));
        labels.push(Label {
            text: format!("{} spp", r.spp.unwrap_or(0)),
            x: px + 8,
            y: py - 8,
            align: -1,
            scale: 1,
        });
    }
    let (cx, _) = chart.backend_coord(&((t0 * t1).sqrt(), e0));
    labels.push(Label {
        text: format!(
            "RMSE vs time: {} {}x{}, reference {} spp",
            report.scene, report.width, report.height, report.reference_spp
        ),
        x: cx,
        y: 18,
        align: 0,
        scale: 1,
    });
    labels.push(Label {
        text: format!("{}, {}", report.machine, report.date_utc),
        x: cx,
        y: 38,
        align: 0,
        scale: 1,
    });
    labels.push(Label {
        text: format!("render time, s (median of {}, log scale)", report.repeat),
        x: cx,
        y: PLOT_H as i32 - 22,
        align: 0,
        scale: 1,
    });
    labels.push(Label {
        text: "RMSE (log)".into(),
        x: 8,
        y: 38,
        align: -1,
        scale: 1,
    });
    Ok(labels)
}

// ---------------------------------------------------------------------------------------------
// Machine and date

/// The CPU model and core count, from /proc/cpuinfo where it exists.
fn machine() -> String {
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

/// Now in UTC, `YYYY-MM-DD HH:MM UTC`.
fn date_utc() -> String {
    let format = time::macros::format_description!("[year]-[month]-[day] [hour]:[minute] UTC");
    time::OffsetDateTime::now_utc()
        .format(&format)
        .unwrap_or_else(|_| "unknown date UTC".to_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn date_utc_is_year_month_day_hours_minutes_utc() {
        let date = date_utc();
        let shape: String = date
            .chars()
            .map(|c| if c.is_ascii_digit() { '9' } else { c })
            .collect();
        assert_eq!(shape, "9999-99-99 99:99 UTC", "{date}");
    }
}
