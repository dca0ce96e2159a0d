//! The parallel pixel loop.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use glam::{DVec3, Vec3};
use rayon::prelude::*;
use whitted_accel::Ray;
use whitted_shade::{RayStats, Tracer};

use crate::sampling::pixel_offsets;
use crate::{CameraRays, Framebuffer, RenderError, Window};

/// How to run a render.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    /// Samples per pixel, at least 1 (0 is [`RenderError::NoSamples`]); the pattern is
    /// [`pixel_offsets`].
    pub samples: u32,
    /// Worker threads: `None` uses rayon's global pool (all cores); `Some(n)` builds a local
    /// pool of `n` threads for this render (`Some(0)` lets rayon choose, as for `None`).
    pub threads: Option<usize>,
    /// The SPD's sampling instead of `samples`: eye rays through the (W+1) x (H+1) pixel
    /// corners, each pixel the mean of its four corners (Haines, SPD Readme, rule 1).
    pub corners: bool,
    /// Whitted's adaptive supersampling instead of `samples` and `corners`: corner rays,
    /// squares split where their corners' contrast (largest channel difference) exceeds this
    /// threshold, down to [`DEFAULT_LEVELS`](crate::adaptive::DEFAULT_LEVELS) levels. See
    /// [`crate::adaptive`].
    pub adaptive: Option<f32>,
    /// Render only this window of the image (`None`: all of it). The framebuffer is the
    /// window's size, its pixel `(0, 0)` the window's top-left pixel; the camera is the full
    /// image's, and every eye ray is made from full-image coordinates, so each pixel has the
    /// bits the full render gives it in every sampling mode (the SPD's and adaptive
    /// sampling's corners are the window's `(w + 1) x (h + 1)`, traced as the full render
    /// traces them). The window must lie inside the camera's image ([`Window::new`] checks
    /// it against a size); a framebuffer not of its size is [`RenderError::BadFramebuffer`].
    pub window: Option<Window>,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            samples: 1,
            threads: None,
            corners: false,
            adaptive: None,
            window: None,
        }
    }
}

/// Renders a `width` x `height` image: each pixel traces its [`RenderOptions::samples`] eye
/// rays through `camera` with `tracer`.
///
/// With [`RenderOptions::adaptive`] set, the image is [`crate::adaptive::render_adaptive`]'s
/// (its colour, AOV and progress rules apply; `samples` and `corners` are ignored).
///
/// * **Colour** is the mean of the samples' colours (summed in sample order, divided by N).
/// * **Depth and normal** AOVs come from the FIRST sample of the pattern: the pixel centre for
///   N = 1 and for every non-square N; the top-left grid cell for square N > 1. (Averaging
///   depths or normals across a silhouette would invent values no surface has.)
/// * **Parallelism**: rows are traced in parallel with rayon. Every pixel depends only on its
///   own samples and the ray counts are integer sums, so the framebuffer and the stats are
///   bit-identical whatever the thread count.
/// * **Progress**: `progress(rows_done, total_rows)` is called once per finished row, from
///   the worker threads; calls from different threads may arrive slightly out of order.
/// * **Cancellation**: `cancel` is polled before every row; once it is true no new row starts
///   and the result is [`RenderError::Cancelled`].
///
/// Allocation happens once per render (framebuffer, sample pattern, a row of eye rays per
/// worker), never per pixel. To render frames into one framebuffer without allocating it
/// each time, use [`render_into`].
pub fn render<F: Fn(u64, u64) + Sync>(
    tracer: &Tracer,
    camera: &CameraRays,
    width: u32,
    height: u32,
    options: &RenderOptions,
    cancel: &AtomicBool,
    progress: F,
) -> Result<(Framebuffer, RayStats), RenderError> {
    if options.samples == 0 && options.adaptive.is_none() {
        return Err(RenderError::NoSamples);
    }
    let (width, height) = options
        .window
        .map_or((width, height), |w| (w.width(), w.height()));
    let mut fb = Framebuffer::new(width, height)?;
    let stats = render_into(tracer, camera, &mut fb, options, cancel, progress)?;
    Ok((fb, stats))
}

/// [`render`] into an existing framebuffer, which sets the image size: every pixel of every
/// buffer it keeps (colour, and depth and normal unless it is [`Framebuffer::color_only`]) is
/// overwritten (on error or cancellation some pixels may hold the previous frame). A
/// colour-only framebuffer gets the same colours, bit for bit, without the AOV stores.
///
/// Rendering frame after frame into one framebuffer saves allocating it and the kernel
/// faulting its fresh pages in each time, a sizeable part of a small render's time
/// (`docs/performance.md`).
///
/// A framebuffer whose buffers are not all `width * height` long
/// ([`Framebuffer::is_consistent`]) is [`RenderError::BadFramebuffer`].
pub fn render_into<F: Fn(u64, u64) + Sync>(
    tracer: &Tracer,
    camera: &CameraRays,
    fb: &mut Framebuffer,
    options: &RenderOptions,
    cancel: &AtomicBool,
    progress: F,
) -> Result<RayStats, RenderError> {
    if fb.width == 0 || fb.height == 0 {
        return Err(RenderError::EmptyImage {
            width: fb.width,
            height: fb.height,
        });
    }
    if !fb.is_consistent() {
        return Err(RenderError::BadFramebuffer {
            width: fb.width,
            height: fb.height,
        });
    }
    // The window's top-left pixel in the full image: what every eye ray's position adds.
    let origin = match options.window {
        None => (0, 0),
        Some(w) if (w.width(), w.height()) == (fb.width, fb.height) => {
            (w.x0 as usize, w.y0 as usize)
        }
        Some(_) => {
            return Err(RenderError::BadFramebuffer {
                width: fb.width,
                height: fb.height,
            })
        }
    };
    if let Some(threshold) = options.adaptive {
        return crate::adaptive::render_adaptive_into(
            tracer,
            camera,
            fb,
            origin,
            threshold,
            crate::adaptive::DEFAULT_LEVELS,
            options.threads,
            cancel,
            progress,
        );
    }
    if options.samples == 0 {
        return Err(RenderError::NoSamples);
    }
    let run = |fb: &mut Framebuffer| {
        if options.corners {
            render_corners(tracer, camera, fb, origin, cancel, &progress)
        } else {
            render_rows(
                tracer,
                camera,
                fb,
                origin,
                options.samples,
                cancel,
                &progress,
            )
        }
    };
    match options.threads {
        None => run(fb),
        Some(threads) => rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|source| RenderError::ThreadPool { threads, source })?
            .install(|| run(fb)),
    }
}

/// 1 where an eye ray hit something, 0 where it missed (its depth is 0 only then): what
/// coverage averages.
#[inline]
pub(crate) fn hit(sample: &whitted_shade::Sample) -> f32 {
    if sample.depth > 0.0 {
        1.0
    } else {
        0.0
    }
}

/// The planes of one framebuffer row: colour, depth, normal, coverage.
type Planes<'a> = (&'a mut [Vec3], &'a mut [f32], &'a mut [Vec3], &'a mut [f32]);

/// Traces one sample per pixel for the pixels `base..` of a row and stores them. Coverage is
/// a const parameter, so the loop without it is the one it was before coverage existed (a
/// run-time branch per sample measured 2% more instructions); `keep` (the depth and normal
/// AOVs) stays a branch fixed for the row, measured free.
#[inline(always)]
fn trace_one_sample<const COVER: bool>(
    tracer: &Tracer,
    rays: &[Ray],
    base: usize,
    keep: bool,
    (color, depth, normal, coverage): Planes<'_>,
    stats: &mut RayStats,
) {
    tracer.trace_primaries(rays, stats, |i, s| {
        let x = base + i;
        // `ZERO +`: the one-sample mean, summed from zero as below.
        color[x] = Vec3::ZERO + s.color;
        if keep {
            (depth[x], normal[x]) = (s.depth, s.normal);
        }
        if COVER {
            coverage[x] = hit(&s);
        }
    });
}

/// Eye rays a worker traces at a time: when pixels have several samples the row's rays are
/// also made this many at a time, so memory does not grow with the sample count; between two
/// chunks the worker looks at the cancel flag.
const CHUNK_RAYS: usize = 4096;

/// The most column parts (`CameraRays::column`, width x samples) made once per image; a
/// larger table would grow with the sample count.
const COLUMN_CACHE: usize = 1 << 16;

/// `origin` is the framebuffer's top-left pixel in the full image (`(0, 0)` unwindowed).
fn render_rows<F: Fn(u64, u64) + Sync>(
    tracer: &Tracer,
    camera: &CameraRays,
    fb: &mut Framebuffer,
    (x0, y0): (usize, usize),
    samples: u32,
    cancel: &AtomicBool,
    progress: &F,
) -> Result<RayStats, RenderError> {
    let offsets = pixel_offsets(samples);
    let n = samples as f32;
    let width = fb.width as usize;
    let total = u64::from(fb.height);
    let done = AtomicU64::new(0);
    let rows = fb.par_rows_mut().enumerate();
    // Each worker keeps one buffer of a row's eye rays, made before any is traced: traced as
    // they are made, the camera's arithmetic waits behind each traversal; made ahead, they
    // cost nothing measurable (`docs/performance.md`).
    // The directions' x parts (`CameraRays::column`) are the same on every row, so they are
    // made once for all workers: a row's rays then cost an f64 sum and a rounding each (the
    // same bits as `CameraRays::ray`).
    let spp = offsets.len();
    let row_rays = width * spp;
    // Column parts for every ray of a row while that is a small table; past it (many samples)
    // each ray's is made as it is needed, the same bits, so memory does not grow with spp.
    let cached = row_rays <= COLUMN_CACHE;
    let columns: Vec<DVec3> = if cached {
        (0..width)
            .flat_map(|x| {
                offsets
                    .iter()
                    .map(move |o| camera.column((x0 + x) as f32 + o.x))
            })
            .collect()
    } else {
        Vec::new()
    };
    let capacity = if spp == 1 {
        width
    } else {
        row_rays.min(CHUNK_RAYS)
    };
    rows.map_init(
        || (Vec::with_capacity(capacity), Vec::with_capacity(spp)),
        |(rays, sample_rows): &mut (Vec<Ray>, Vec<DVec3>), (y, row)| {
            if cancel.load(Ordering::Relaxed) {
                return Err(RenderError::Cancelled);
            }
            // Without AOVs the depth and normal stores are skipped by a branch that is the
            // same for the whole row, in the one loop that also stores them: a second loop
            // without those stores, and `RowMut::set_aovs` per sample as the other modes
            // store them, both measured slower (`docs/performance.md`).
            let color = row.color;
            let (depth, normal, keep): (&mut [f32], &mut [Vec3], bool) = match row.aovs {
                Some((depth, normal)) => (depth, normal, true),
                None => (&mut [], &mut [], false),
            };
            // Coverage is counted the same way: a branch fixed for the whole row.
            let (coverage, cover): (&mut [f32], bool) = match row.coverage {
                Some(c) => (c, true),
                None => (&mut [], false),
            };
            let mut stats = RayStats::default();
            let yf = (y0 + y) as f32;
            rays.clear();
            // One sample per pixel without the per-pixel inner loop, which costs the common
            // case measurably (`docs/performance.md`).
            if let [o] = offsets[..] {
                let row = camera.row(yf + o.y);
                rays.extend(columns.iter().map(|&c| camera.ray_from(c, row)));
                // Traced CHUNK_RAYS at a time, so Ctrl-C is seen within a chunk, not a row.
                for (chunk, part) in rays.chunks(CHUNK_RAYS).enumerate() {
                    if chunk > 0 && cancel.load(Ordering::Relaxed) {
                        return Err(RenderError::Cancelled);
                    }
                    let base = chunk * CHUNK_RAYS;
                    let planes = (&mut *color, &mut *depth, &mut *normal, &mut *coverage);
                    if cover {
                        trace_one_sample::<true>(tracer, part, base, keep, planes, &mut stats);
                    } else {
                        trace_one_sample::<false>(tracer, part, base, keep, planes, &mut stats);
                    }
                }
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
                return Ok(stats);
            }
            sample_rows.clear();
            sample_rows.extend(offsets.iter().map(|o| camera.row(yf + o.y)));
            // The row's rays in order (pixel by pixel, its samples in turn), made and traced
            // CHUNK_RAYS at a time; samples arrive in order, so the pixel and sample are
            // counted across chunks, not divided out.
            let (mut x, mut k) = (0, 0);
            let mut start = 0;
            while start < row_rays {
                if start > 0 && cancel.load(Ordering::Relaxed) {
                    return Err(RenderError::Cancelled);
                }
                let end = (start + CHUNK_RAYS).min(row_rays);
                rays.clear();
                rays.extend((start..end).map(|i| {
                    let c = if cached {
                        columns[i]
                    } else {
                        camera.column((x0 + i / spp) as f32 + offsets[i % spp].x)
                    };
                    camera.ray_from(c, sample_rows[i % spp])
                }));
                tracer.trace_primaries(rays, &mut stats, |_, s| {
                    if k == 0 {
                        color[x] = Vec3::ZERO;
                        if keep {
                            (depth[x], normal[x]) = (s.depth, s.normal);
                        }
                        if cover {
                            coverage[x] = 0.0;
                        }
                    }
                    // Summed in sample order from zero, then divided once: the mean.
                    color[x] += s.color;
                    if cover {
                        coverage[x] += hit(&s);
                    }
                    k += 1;
                    if k == spp {
                        color[x] /= n;
                        if cover {
                            coverage[x] /= n;
                        }
                        (x, k) = (x + 1, 0);
                    }
                });
                start = end;
            }
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
            Ok(stats)
        },
    )
    .try_reduce(RayStats::default, |mut a, b| {
        a.add(&b);
        Ok(a)
    })
}

/// SPD sampling: one eye ray per pixel corner, shared by the four pixels that meet there.
/// Depth and normal AOVs come from each pixel's top-left corner. A window (`origin` its
/// top-left pixel) traces the (w + 1) x (h + 1) corners of its own pixels.
fn render_corners<F: Fn(u64, u64) + Sync>(
    tracer: &Tracer,
    camera: &CameraRays,
    fb: &mut Framebuffer,
    (x0, y0): (usize, usize),
    cancel: &AtomicBool,
    progress: &F,
) -> Result<RayStats, RenderError> {
    let (w, h) = (fb.width as usize, fb.height as usize);
    let cw = w + 1;
    let total = (h + 1) as u64;
    let done = AtomicU64::new(0);
    let mut corners: Vec<whitted_shade::Sample> = Vec::new();
    corners
        .try_reserve_exact(cw * (h + 1))
        .map_err(|_| RenderError::TooLarge {
            width: fb.width,
            height: fb.height,
            bytes: (cw * (h + 1) * std::mem::size_of::<whitted_shade::Sample>()) as u64,
        })?;
    corners.resize(cw * (h + 1), whitted_shade::Sample::default());
    // The directions' x parts, once per image (as in `render_rows`).
    let columns: Vec<DVec3> = (0..cw).map(|x| camera.column((x0 + x) as f32)).collect();
    let stats = corners
        .par_chunks_mut(cw)
        .enumerate()
        // Eye rays made a row ahead of tracing, as in `render_rows`.
        .map_init(Vec::new, |rays: &mut Vec<Ray>, (y, row)| {
            if cancel.load(Ordering::Relaxed) {
                return Err(RenderError::Cancelled);
            }
            let mut stats = RayStats::default();
            rays.clear();
            let r = camera.row((y0 + y) as f32);
            rays.extend(columns.iter().map(|&c| camera.ray_from(c, r)));
            tracer.trace_primaries(rays, &mut stats, |x, s| row[x] = s);
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
            Ok(stats)
        })
        .try_reduce(RayStats::default, |mut a, b| {
            a.add(&b);
            Ok(a)
        })?;
    fb.par_rows_mut().enumerate().for_each(|(y, mut row)| {
        let top = &corners[y * cw..(y + 1) * cw];
        let bottom = &corners[(y + 1) * cw..(y + 2) * cw];
        for x in 0..w {
            let sum = top[x].color + top[x + 1].color + bottom[x].color + bottom[x + 1].color;
            row.color[x] = sum * 0.25;
            row.set_aovs(x, top[x].depth, top[x].normal);
            if let Some(coverage) = &mut row.coverage {
                coverage[x] =
                    (hit(&top[x]) + hit(&top[x + 1]) + hit(&bottom[x]) + hit(&bottom[x + 1]))
                        * 0.25;
            }
        }
    });
    Ok(stats)
}

#[cfg(test)]
mod tests {
    use super::*;
    use whitted_accel::BuildOptions;

    /// The bits of a pixel: colour, depth, normal.
    fn bits(color: Vec3, depth: f32, normal: Vec3) -> [u32; 7] {
        let [r, g, b] = color.to_array().map(f32::to_bits);
        let [x, y, z] = normal.to_array().map(f32::to_bits);
        [r, g, b, depth.to_bits(), x, y, z]
    }

    /// However a sampling mode assembles its eye rays (from per-column parts made once per
    /// image), each is `CameraRays::ray` of its position: every pixel equals its rays made
    /// one at a time and traced alone through `Tracer::trace_primary`, combined as the
    /// render documents, bit for bit.
    #[test]
    fn rendered_pixels_equal_their_camera_rays_traced_one_at_a_time() {
        let mut scene = whitted_scene::default_scene();
        let (w, h) = (37u32, 23u32);
        (scene.image.width, scene.image.height) = (w, h);
        // Oblique, so no direction component is exact and every rounding shows.
        scene.camera.eye = Vec3::new(1.3, 0.7, 4.1);
        scene.camera.look_at = Vec3::new(0.1, -0.2, 0.3);
        scene.camera.up = Vec3::new(0.2, 1.0, 0.1);
        let valid = scene.clone().validate().expect("a valid scene");
        let tracer = Tracer::new(&valid, &BuildOptions::default()).unwrap();
        let camera = CameraRays::new(&scene.camera, w, h);
        let cancel = AtomicBool::new(false);
        let trace =
            |x: f32, y: f32| tracer.trace_primary(&camera.ray(x, y), &mut RayStats::default());
        for (samples, corners) in [(1, false), (4, false), (3, false), (1, true)] {
            let options = RenderOptions {
                samples,
                corners,
                ..RenderOptions::default()
            };
            let (fb, _) = render(&tracer, &camera, w, h, &options, &cancel, |_, _| {}).unwrap();
            let mut hits = 0;
            for j in 0..h {
                for i in 0..w {
                    let (x, y) = (i as f32, j as f32);
                    let expected = if corners {
                        let [a, b, c, d] = [(x, y), (x + 1.0, y), (x, y + 1.0), (x + 1.0, y + 1.0)]
                            .map(|(x, y)| trace(x, y));
                        let color = (a.color + b.color + c.color + d.color) * 0.25;
                        bits(color, a.depth, a.normal)
                    } else {
                        let offsets = pixel_offsets(samples);
                        let first = trace(x + offsets[0].x, y + offsets[0].y);
                        let mut color = Vec3::ZERO;
                        for o in &offsets {
                            color += trace(x + o.x, y + o.y).color;
                        }
                        if samples > 1 {
                            color /= samples as f32;
                        }
                        bits(color, first.depth, first.normal)
                    };
                    let k = (j * w + i) as usize;
                    hits += usize::from(fb.depth[k] > 0.0);
                    assert_eq!(
                        bits(fb.color[k], fb.depth[k], fb.normal[k]),
                        expected,
                        "pixel ({i}, {j}), {samples} samples, corners {corners}"
                    );
                }
            }
            assert!(hits > 50, "only {hits} pixels hit the default scene");
        }
    }
}
