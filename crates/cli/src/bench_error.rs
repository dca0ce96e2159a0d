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
//!    * `texture` (scenes with texture maps): every map `nearest`, `bilinear`, `mipmap` with a
//!      footprint on eye rays only, and `mipmap` with ray differentials through mirrors and
//!      glass, at 1 spp (the reference point-samples its textures: their integral over the
//!      pixel);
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
use crate::bench_cmd::{machine, median};

mod plot;
use crate::failure::{bad_input, Classify, Failure};
use clap::Args;
use glam::Vec3;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::Instant;
use whitted_accel::BuildOptions;
use whitted_metrics::{ImageRef, Metrics};
use whitted_render::adaptive::render_adaptive;
use whitted_render::output;
use whitted_render::{camera::CameraRays, open, render, Framebuffer, RenderOptions};
use whitted_scene::{Encoding, Filter, Overrides, Scene, ValidScene};
use whitted_shade::Tracer;

/// `whitted bench error`.
#[derive(Debug, Args)]
pub struct ErrorArgs {
    /// Scene file: .toml, .obj, .nff, .ply, .gltf or .glb.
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
    #[arg(long, value_name = "N", value_parser = crate::args::parse_threads)]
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
    /// Every texture map's filter, and whether secondary rays carry differentials; `None`
    /// keeps the scene's.
    texture: Option<(Filter, bool)>,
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
    crate::bench_cmd::check_repeat(args.repeat)?;
    if !(1..=whitted_scene::MAX_SAMPLES).contains(&args.reference_spp) {
        return Err(bad_input(format!(
            "--reference-spp must be 1 to {}, got {}",
            whitted_scene::MAX_SAMPLES,
            args.reference_spp
        )));
    }
    let overrides = Overrides {
        size: args.size,
        ..Overrides::default()
    };
    let prepared = open(&args.scene, &overrides).bad_input()?;
    crate::console::show_warnings(&prepared.scene().warnings)?;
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
            note!("whitted bench error: {text}");
        }
    };

    // The reference.
    // Textures point-sampled: the reference is the texture's own integral over the pixel.
    let reference_scene = with_lighting(base, REFERENCE_DEPTH, 0.0, Some((Filter::Nearest, true)))?;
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
    let reference_img = ImageRef::float(width, height, &reference);

    // The settings, each scene variant with its own tracer.
    let settings = settings(base);
    let scenes: Vec<ValidScene> = settings
        .iter()
        .map(|s| with_lighting(base, s.max_depth, s.depth_threshold, s.texture))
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
                let img = ImageRef::float(width, height, &pixels);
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
    plot::write_plots(&args.out, &report).failed()?;
    out!("{}", text(&report));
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
            texture: None,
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
                texture: None,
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
            texture: None,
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
            texture: None,
        });
    }
    if scene.materials.iter().any(|m| !m.maps.is_empty()) {
        for (label, filter, differentials) in [
            ("nearest", Filter::Nearest, false),
            ("bilinear", Filter::Linear, false),
            ("mipmap, eye rays only", Filter::Mipmap, false),
            ("mipmap, ray differentials", Filter::Mipmap, true),
        ] {
            out.push(Setting {
                group: "texture",
                label: format!("{label}, 1 spp"),
                spp: Some(1),
                adaptive: None,
                levels: None,
                max_depth: depth,
                depth_threshold: threshold,
                texture: Some((filter, differentials)),
            });
        }
    }
    out
}

fn with_lighting(
    base: &Scene,
    max_depth: u32,
    threshold: f32,
    texture: Option<(Filter, bool)>,
) -> Result<ValidScene, Failure> {
    let mut scene = base.clone();
    scene.lighting.max_depth = max_depth;
    scene.lighting.adaptive_threshold = threshold;
    if let Some((filter, differentials)) = texture {
        for m in &mut scene.materials {
            m.maps.iter_mut().for_each(|map| map.filter = filter);
        }
        scene.lighting.ray_differentials = differentials;
    }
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
// The date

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
