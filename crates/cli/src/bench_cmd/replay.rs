//! `whitted bench replay`: a whole Whitted render against the bare traversal of the rays it
//! casts.
//!
//! The scene is rendered once on one thread with its tracer recording every BVH query by
//! kind ([`RayLog`]), in the order the render cast them. Then each round renders the scene
//! again (not recording, into one framebuffer allocated before the rounds, as `whitted render`
//! keeps it without AOVs) and replays the recorded rays through the bare queries (closest hit
//! for eye, reflection and refraction rays; occlusion for shadow rays; for shadow rays that
//! look through glass or cut-outs, the walk over every surface on the segment, stopped where
//! the render stopped it), in their recorded order, in chunks over the same threads. The
//! figure is render time over replay time: what shading, ray generation and the pixel loop
//! cost on top of the traversal.

use super::{closest_pass, median, mrays, occluded_pass, process_cpu_ns, CHUNK};
use crate::args::{parse_size, CameraArgs};
use crate::failure::{bad_input, Classify, Failure};
use clap::Args;
use rayon::prelude::*;
use serde::Serialize;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Instant;
use whitted_accel::{Accel, Ray};
use whitted_render::{open, render_into, Framebuffer};
use whitted_scene::{Overrides, Spd};
use whitted_shade::{Query, RayKind, RayLog, RayStats};

/// Most rays a recording keeps (32 bytes each, 1 GiB in all): past it the bench stops and
/// asks for a smaller image.
const MAX_RECORDED: usize = 1 << 25;

/// `whitted bench replay`.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// Scene file: .toml, .nff, .obj, .ply, .gltf or .glb, rendered with its own settings.
    pub scene: PathBuf,
    /// Image size, WIDTHxHEIGHT.
    #[arg(long, value_name = "WxH", value_parser = parse_size)]
    pub size: Option<(u32, u32)>,
    /// Camera position and view.
    #[command(flatten)]
    pub camera: CameraArgs,
    /// The SPD testing procedure, as `whitted render --spd` (512x512 from corner rays).
    #[arg(long, conflicts_with = "size")]
    pub spd: bool,
    /// Light back faces with the negated normal, as `whitted render --two-sided`.
    #[arg(long)]
    pub two_sided: bool,
    /// Side-by-side rounds of render and replay (the median is reported).
    #[arg(long, value_name = "N", default_value_t = 5)]
    pub repeat: usize,
    /// Threads, build preset and node layout.
    #[command(flatten)]
    pub tree: super::TreeArgs,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The `--json` document.
#[derive(Debug, Serialize)]
struct ReplayReport {
    scene: String,
    machine: String,
    threads: usize,
    width: u32,
    height: u32,
    repeats: usize,
    /// The render's own ray counts (its `RayStats`), from the recording render.
    eye_rays: u64,
    shadow_rays: u64,
    reflection_rays: u64,
    refraction_rays: u64,
    /// The BVH queries recorded, by kind, and each kind's replay.
    kinds: Vec<KindReport>,
    /// Median wall seconds of a render.
    render_s: f64,
    /// Median wall seconds of replaying every recorded query.
    replay_s: f64,
    /// Median over rounds of render seconds over replay seconds, timed back to back.
    render_over_replay: f64,
    /// The same in CPU seconds (0 where unavailable).
    render_over_replay_cpu: f64,
}

#[derive(Debug, Serialize)]
struct KindReport {
    kind: &'static str,
    queries: usize,
    /// Closest-hit queries that hit, or occlusion queries that were blocked.
    hits: usize,
    /// Median seconds of this kind's replay.
    replay_s: f64,
    mrays: f64,
}

/// Runs `whitted bench replay`.
pub fn run(args: &ReplayArgs) -> Result<(), Failure> {
    let build = args.tree.options()?;
    super::check_repeat(args.repeat)?;
    let overrides = Overrides {
        size: args.size,
        spd: args.spd.then(|| Spd::for_file(&args.scene)),
        two_sided: args.two_sided.then_some(true),
        ..args.camera.overrides()
    };
    let prepared = open(&args.scene, &overrides).bad_input()?;
    crate::console::show_warnings(&prepared.scene().warnings)?;
    let mut tracer = prepared.tracer(&build).bad_input()?;
    let camera = prepared.camera();
    let (width, height) = (prepared.scene().image.width, prepared.scene().image.height);
    let options = prepared.render_options(None, None);
    let mut fb = Framebuffer::color_only(width, height).failed()?;
    let cancel = AtomicBool::new(false);
    let pool = args.tree.pool()?;
    let threads = pool.current_num_threads();

    // The recording render, on one thread: the rays in the order one worker casts them.
    let log = Arc::new(RayLog::new(MAX_RECORDED));
    tracer.record_into(Some(Arc::clone(&log)));
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .failed()?;
    let stats = one
        .install(|| render_into(&tracer, &camera, &mut fb, &options, &cancel, |_, _| {}))
        .failed()?;
    tracer.record_into(None);
    if log.overflowed() {
        return Err(bad_input(format!(
            "{}: the render casts more than {MAX_RECORDED} rays, too many to record; use a smaller --size",
            args.scene.display()
        )));
    }
    let recorded: Vec<(RayKind, Vec<Ray>)> = RayKind::ALL
        .iter()
        .map(|&k| (k, log.rays(k)))
        .filter(|(_, rays)| !rays.is_empty())
        .collect();
    let stops = log.stops();
    drop(log);

    let accel = tracer.accel();
    let mut outputs: Vec<ReplayOut> = recorded
        .iter()
        .map(|(kind, rays)| ReplayOut::new(*kind, rays.len(), &stops))
        .collect();
    let render = |fb: &mut Framebuffer| -> Result<RayStats, Failure> {
        pool.install(|| render_into(&tracer, &camera, fb, &options, &cancel, |_, _| {}))
            .failed()
    };
    // One untimed round of each, so neither pays for the first touch of the tree.
    render(&mut fb)?;
    replay(&pool, accel, &recorded, &mut outputs);

    let cpu_s = |a: Option<u64>, b: Option<u64>| {
        a.zip(b)
            .map_or(0.0, |(a, b)| b.saturating_sub(a) as f64 * 1e-9)
    };
    let (mut render_s, mut replay_s, mut ratio, mut ratio_cpu) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut kind_s: Vec<Vec<f64>> = vec![Vec::new(); recorded.len()];
    for _ in 0..args.repeat {
        let c0 = process_cpu_ns();
        let start = Instant::now();
        let per_kind = replay(&pool, accel, &recorded, &mut outputs);
        let p = start.elapsed().as_secs_f64();
        let c1 = process_cpu_ns();
        let start = Instant::now();
        render(&mut fb)?;
        let r = start.elapsed().as_secs_f64();
        let c2 = process_cpu_ns();
        for (all, s) in kind_s.iter_mut().zip(per_kind) {
            all.push(s);
        }
        render_s.push(r);
        replay_s.push(p);
        ratio.push(if p > 0.0 { r / p } else { 0.0 });
        let (pc, rc) = (cpu_s(c0, c1), cpu_s(c1, c2));
        ratio_cpu.push(if pc > 0.0 { rc / pc } else { 0.0 });
    }
    let kinds = recorded
        .iter()
        .zip(&outputs)
        .zip(&mut kind_s)
        .map(|(((kind, rays), out), times)| {
            let s = median(times);
            KindReport {
                kind: kind.name(),
                queries: rays.len(),
                hits: out.hits(),
                replay_s: s,
                mrays: mrays(rays.len(), s),
            }
        })
        .collect();
    let report = ReplayReport {
        scene: args.scene.display().to_string(),
        machine: super::machine(),
        threads,
        width,
        height,
        repeats: args.repeat,
        eye_rays: stats.eye,
        shadow_rays: stats.shadow,
        reflection_rays: stats.reflection,
        refraction_rays: stats.refraction,
        kinds,
        render_s: median(&mut render_s),
        replay_s: median(&mut replay_s),
        render_over_replay: median(&mut ratio),
        render_over_replay_cpu: median(&mut ratio_cpu),
    };
    if args.json {
        say!("{}", serde_json::to_string_pretty(&report).failed()?);
    } else {
        print_text(&report);
    }
    Ok(())
}

/// Where one kind's replay writes its answers: hit distances, or blocked flags (with, for
/// the walks, where each stops).
enum ReplayOut {
    Closest(Vec<f32>),
    Occluded(Vec<bool>),
    Walked(Vec<Option<u32>>, Vec<bool>),
}

impl ReplayOut {
    fn new(kind: RayKind, n: usize, stops: &[Option<u32>]) -> ReplayOut {
        match kind.query() {
            Query::Closest => ReplayOut::Closest(vec![f32::NAN; n]),
            Query::Occluded => ReplayOut::Occluded(vec![false; n]),
            Query::EachHit => ReplayOut::Walked(stops.to_vec(), vec![false; n]),
        }
    }

    fn hits(&self) -> usize {
        match self {
            ReplayOut::Closest(t) => t.iter().filter(|t| !t.is_nan()).count(),
            ReplayOut::Occluded(b) | ReplayOut::Walked(_, b) => b.iter().filter(|&&b| b).count(),
        }
    }
}

/// Each ray's walk over the surfaces on its segment, stopped at the visit its stop names.
fn walk_pass(accel: &Accel, rays: &[Ray], stops: &[Option<u32>], out: &mut [bool]) {
    rays.par_chunks(CHUNK)
        .zip(stops.par_chunks(CHUNK))
        .zip(out.par_chunks_mut(CHUNK))
        .for_each(|((rays, stops), out)| {
            for ((ray, &stop), o) in rays.iter().zip(stops).zip(out) {
                let mut visits = 0;
                *o = accel.each_hit(ray, |_| {
                    visits += 1;
                    Some(visits) == stop
                });
            }
        });
}

/// Replays every recorded kind in turn; the wall seconds of each.
fn replay(
    pool: &rayon::ThreadPool,
    accel: &Accel,
    recorded: &[(RayKind, Vec<Ray>)],
    outputs: &mut [ReplayOut],
) -> Vec<f64> {
    recorded
        .iter()
        .zip(outputs)
        .map(|((_, rays), out)| {
            let start = Instant::now();
            match out {
                ReplayOut::Closest(t) => pool.install(|| closest_pass(accel, rays, t)),
                ReplayOut::Occluded(b) => pool.install(|| occluded_pass(accel, rays, b)),
                ReplayOut::Walked(stops, b) => pool.install(|| walk_pass(accel, rays, stops, b)),
            }
            start.elapsed().as_secs_f64()
        })
        .collect()
}

fn print_text(r: &ReplayReport) {
    say!(
        "{} ({}x{}), {}, {} threads",
        r.scene,
        r.width,
        r.height,
        r.machine,
        r.threads
    );
    say!(
        "render: {} eye, {} shadow, {} reflection, {} refraction rays",
        r.eye_rays,
        r.shadow_rays,
        r.reflection_rays,
        r.refraction_rays
    );
    for k in &r.kinds {
        say!(
            "replay {:<16} {:>9} queries, {:>9} hits/blocked, {:8.3} Mrays/s",
            k.kind,
            k.queries,
            k.hits,
            k.mrays
        );
    }
    say!(
        "render {:.3} ms, replay {:.3} ms: render / replay {:.3}x (CPU time: {:.3}x), median of {}",
        r.render_s * 1e3,
        r.replay_s * 1e3,
        r.render_over_replay,
        r.render_over_replay_cpu,
        r.repeats
    );
}
