//! Whitted's adaptive supersampling (T. Whitted, "An Improved Illumination Model for Shaded
//! Display", CACM 23(6), 1980, section 4).
//!
//! # The method
//!
//! * Every pixel starts as the square between its four corners; one eye ray is traced through
//!   each of the (W + 1) x (H + 1) pixel corners, shared by the four pixels that meet there.
//! * A square whose four corner colours differ by more than the *threshold* (the contrast is
//!   the largest, over the three channels, of `max - min` over the four corners) is split into
//!   four: rays are traced through the midpoints of its edges and its centre, and each quarter
//!   is treated the same way, down to `levels` subdivisions.
//! * A square that is not split (or is at the last level) takes the mean of its four corners;
//!   a split square the mean of its four quarters. As the quarters have equal areas this is the
//!   area-weighted mean of the leaves, and the pixel is its square's value.
//!
//! [`DEFAULT_LEVELS`] is 3: a pixel is split into at most 8 x 8 leaves and traces at most
//! 9 x 9 = 81 positions, of which the four corners and the points on its edges are shared with
//! its neighbours. A threshold of `f32::INFINITY` (or NaN) never splits: the image is exactly
//! the SPD's corner average (4 corners per pixel). A threshold of 0 splits every square whose
//! corners are not all equal; a negative threshold splits every square to the last level.
//!
//! # Sharing, determinism, statistics
//!
//! * The pixel corners are traced once, in parallel over corner rows.
//! * The pixel rows are then refined in parallel, each with its own table of the sample
//!   positions of its strip at the finest spacing `2^-levels`, so that the points on the edge
//!   between two horizontally adjacent pixels, and those shared by sub-squares, are traced at
//!   most once. Points on the horizontal edge between two rows (other than the pixel corners)
//!   may be traced by both rows: sharing them would couple the rows, and the image would no
//!   longer be independent of the order the rows finish in.
//! * Every sample is a pure function of its position and every pixel row is refined in a fixed
//!   order, so the image and the ray counts are bit-identical whatever the thread count.
//! * Every traced position counts as one eye ray in [`RayStats::eye`].
//! * **Depth and normal AOVs** come from the pixel's top-left corner, as in the SPD's corner
//!   sampling (averaging them across a silhouette would invent values no surface has).
//!
//! Memory: the corner table is `(W + 1)(H + 1)` samples; each rayon task refining rows holds a
//! table of `(2^levels W + 1)(2^levels + 1)` marked colours, allocated once per task (a handful
//! per render) and reused from row to row without clearing, never per pixel.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use glam::Vec3;
use rayon::prelude::*;
use whitted_accel::Ray;
use whitted_shade::{RayStats, Sample, Tracer};

use crate::{CameraRays, Framebuffer, RenderError};

/// The number of subdivision levels [`crate::render`] uses for
/// [`RenderOptions::adaptive`](crate::RenderOptions::adaptive): up to 8 x 8 leaves, 81 sample
/// positions per pixel.
pub const DEFAULT_LEVELS: u32 = 3;

/// The largest number of levels [`render_adaptive`] accepts (larger values are treated as this):
/// up to 64 x 64 leaves per pixel.
pub const MAX_LEVELS: u32 = 6;

/// Renders a `width` x `height` image with adaptive supersampling (module docs): corner rays,
/// squares split where the contrast exceeds `threshold`, down to `levels` subdivisions
/// (at most [`MAX_LEVELS`]; 0 is the plain corner average).
///
/// `threads`, `cancel` and `progress` behave as in [`crate::render`]; `progress` counts the
/// `H + 1` corner rows and then the `H` refined rows, against a total of `2H + 1`.
#[allow(clippy::too_many_arguments)]
pub fn render_adaptive<F: Fn(u64, u64) + Sync>(
    tracer: &Tracer,
    camera: &CameraRays,
    width: u32,
    height: u32,
    threshold: f32,
    levels: u32,
    threads: Option<usize>,
    cancel: &AtomicBool,
    progress: F,
) -> Result<(Framebuffer, RayStats), RenderError> {
    let mut fb = Framebuffer::new(width, height)?;
    let stats = render_adaptive_into(
        tracer,
        camera,
        &mut fb,
        (0, 0),
        threshold,
        levels,
        threads,
        cancel,
        progress,
    )?;
    Ok((fb, stats))
}

/// [`render_adaptive`] into an existing framebuffer of consistent size (as
/// [`crate::render::render_into`] checks), which sets the size of the window rendered;
/// `origin` is the window's top-left pixel in the camera's image (`(0, 0)` for the whole).
#[allow(clippy::too_many_arguments)]
pub(crate) fn render_adaptive_into<F: Fn(u64, u64) + Sync>(
    tracer: &Tracer,
    camera: &CameraRays,
    fb: &mut Framebuffer,
    origin: (usize, usize),
    threshold: f32,
    levels: u32,
    threads: Option<usize>,
    cancel: &AtomicBool,
    progress: F,
) -> Result<RayStats, RenderError> {
    let levels = levels.min(MAX_LEVELS);
    let run = |fb: &mut Framebuffer| {
        render_into(
            tracer, camera, fb, origin, threshold, levels, cancel, &progress,
        )
    };
    match threads {
        None => run(fb),
        Some(threads) => rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|source| RenderError::ThreadPool { threads, source })?
            .install(|| run(fb)),
    }
}

/// Allocates `n` default values, or reports the image as too large.
fn table<T: Clone + Default>(n: usize, fb: &Framebuffer) -> Result<Vec<T>, RenderError> {
    let mut v: Vec<T> = Vec::new();
    v.try_reserve_exact(n).map_err(|_| RenderError::TooLarge {
        width: fb.width,
        height: fb.height,
        bytes: (n * std::mem::size_of::<T>()) as u64,
    })?;
    v.resize(n, T::default());
    Ok(v)
}

/// A window (`origin` its top-left pixel) traces its own (w + 1) x (h + 1) corners and
/// refines its own rows, every position made in full-image coordinates: a square's corners,
/// and so its subdivision, are those the full render finds, and the points on the window's
/// edges are traced again rather than shared with the neighbouring window (each sample is a
/// pure function of its position, so the bits are the full render's).
#[allow(clippy::too_many_arguments)]
fn render_into<F: Fn(u64, u64) + Sync>(
    tracer: &Tracer,
    camera: &CameraRays,
    fb: &mut Framebuffer,
    (x0, y0): (usize, usize),
    threshold: f32,
    levels: u32,
    cancel: &AtomicBool,
    progress: &F,
) -> Result<RayStats, RenderError> {
    let (w, h) = (fb.width as usize, fb.height as usize);
    let cw = w + 1;
    let total = (2 * h + 1) as u64;
    let done = AtomicU64::new(0);

    // Pass 1: the pixel corners.
    let mut corners: Vec<Sample> = table(cw * (h + 1), fb)?;
    let mut stats = corners
        .par_chunks_mut(cw)
        .enumerate()
        // Eye rays made a row ahead of tracing, as in `render_rows`.
        .map_init(Vec::new, |rays: &mut Vec<Ray>, (y, row)| {
            if cancel.load(Ordering::Relaxed) {
                return Err(RenderError::Cancelled);
            }
            let mut stats = RayStats::default();
            rays.clear();
            let y = (y0 + y) as f32;
            rays.extend((0..row.len()).map(|x| camera.ray((x0 + x) as f32, y)));
            tracer.trace_primaries(rays, &mut stats, |x, s| row[x] = s);
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
            Ok(stats)
        })
        .try_reduce(RayStats::default, |mut a, b| {
            a.add(&b);
            Ok(a)
        })?;

    // Pass 2: refine each pixel row.
    let side = 1usize << levels;
    let strip_width = side * w + 1;
    let strip_len = strip_width
        .checked_mul(side + 1)
        .ok_or(RenderError::TooLarge {
            width: fb.width,
            height: fb.height,
            bytes: u64::MAX,
        })?;
    // Check once that a strip table fits in memory, so the per-task allocations below cannot
    // fail for want of address space alone.
    drop(table::<(u32, Vec3)>(strip_len, fb)?);
    let refined = fb
        .par_rows_mut()
        .enumerate()
        .map_init(
            || vec![(0u32, Vec3::ZERO); strip_len],
            |cells, (y, mut row)| {
                if cancel.load(Ordering::Relaxed) {
                    return Err(RenderError::Cancelled);
                }
                let top = &corners[y * cw..(y + 1) * cw];
                let bottom = &corners[(y + 1) * cw..(y + 2) * cw];
                let stamp = y as u32 + 1;
                let mut strip = Strip {
                    tracer,
                    camera,
                    x0: x0 * side,
                    y: (y0 + y) as f32,
                    scale: 1.0 / side as f32,
                    width: strip_width,
                    stamp,
                    cells,
                    threshold,
                    stats: RayStats::default(),
                };
                for x in 0..cw {
                    strip.cells[x * side] = (mark(stamp, &top[x]), top[x].color);
                    strip.cells[side * strip_width + x * side] =
                        (mark(stamp, &bottom[x]), bottom[x].color);
                }
                for (x, corner) in top.iter().take(w).enumerate() {
                    let (color, coverage) = strip.square(x * side, 0, side);
                    row.color[x] = color;
                    row.set_aovs(x, corner.depth, corner.normal);
                    if let Some(c) = &mut row.coverage {
                        c[x] = coverage;
                    }
                }
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
                Ok(strip.stats)
            },
        )
        .try_reduce(RayStats::default, |mut a, b| {
            a.add(&b);
            Ok(a)
        })?;
    stats.add(&refined);
    Ok(stats)
}

/// The mark bit of a cell whose eye ray hit something.
const HIT: u32 = 1 << 31;

/// A cell's mark: the row's stamp (below 2^31, as heights are), with [`HIT`] where `sample`
/// hit something, so coverage needs no table of its own.
fn mark(stamp: u32, sample: &Sample) -> u32 {
    if crate::render::hit(sample) > 0.0 {
        stamp | HIT
    } else {
        stamp
    }
}

/// One pixel row being refined: its sample positions at the finest spacing, traced on demand.
struct Strip<'a, 's> {
    tracer: &'a Tracer<'s>,
    camera: &'a CameraRays,
    /// The strip's first position in the full image's strip (`2^levels` times the window's
    /// first column): positions are made from full-image indices, as the full render makes
    /// them.
    x0: usize,
    /// The row's top edge, in pixels.
    y: f32,
    /// The finest spacing, `2^-levels` pixels (exact in `f32`).
    scale: f32,
    /// Positions per strip row: `2^levels W + 1`.
    width: usize,
    /// This row's mark (`y + 1`): an entry of `cells` holds a colour of this row only when its
    /// mark, [`HIT`] aside, equals it, so a worker's table is reused across rows without
    /// clearing.
    stamp: u32,
    /// `(2^levels + 1)` rows of `width` (mark, colour) entries.
    cells: &'a mut Vec<(u32, Vec3)>,
    threshold: f32,
    stats: RayStats,
}

impl Strip<'_, '_> {
    /// The colour at strip position `(ix, iy)` and 1 where its ray hit something (else 0),
    /// tracing it the first time.
    fn at(&mut self, ix: usize, iy: usize) -> (Vec3, f32) {
        let slot = iy * self.width + ix;
        let (m, c) = self.cells[slot];
        let hit = |m: u32| if m & HIT != 0 { 1.0 } else { 0.0 };
        if m & !HIT == self.stamp {
            return (c, hit(m));
        }
        let ray = self.camera.ray(
            (self.x0 + ix) as f32 * self.scale,
            self.y + iy as f32 * self.scale,
        );
        let sample = self.tracer.trace_primary(&ray, &mut self.stats);
        let m = mark(self.stamp, &sample);
        self.cells[slot] = (m, sample.color);
        (sample.color, hit(m))
    }

    /// The mean colour of the square of side `size` (in strip positions) whose top-left corner
    /// is `(ix, iy)`, split while its corners' contrast exceeds the threshold.
    /// Its coverage is averaged the same way.
    fn square(&mut self, ix: usize, iy: usize, size: usize) -> (Vec3, f32) {
        let (a, ha) = self.at(ix, iy);
        let (b, hb) = self.at(ix + size, iy);
        let (c, hc) = self.at(ix, iy + size);
        let (d, hd) = self.at(ix + size, iy + size);
        if size > 1 && contrast(a, b, c, d) > self.threshold {
            let half = size / 2;
            let q0 = self.square(ix, iy, half);
            let q1 = self.square(ix + half, iy, half);
            let q2 = self.square(ix, iy + half, half);
            let q3 = self.square(ix + half, iy + half, half);
            return (
                (q0.0 + q1.0 + q2.0 + q3.0) * 0.25,
                (q0.1 + q1.1 + q2.1 + q3.1) * 0.25,
            );
        }
        ((a + b + c + d) * 0.25, (ha + hb + hc + hd) * 0.25)
    }
}

/// The largest over the channels of `max - min` over four colours.
#[inline]
pub fn contrast(a: Vec3, b: Vec3, c: Vec3, d: Vec3) -> f32 {
    let max = a.max(b).max(c).max(d);
    let min = a.min(b).min(c).min(d);
    (max - min).max_element()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contrast_is_largest_channel_range() {
        let z = Vec3::ZERO;
        assert_eq!(contrast(z, z, z, z), 0.0);
        assert_eq!(
            contrast(z, Vec3::new(0.1, 0.5, 0.0), z, Vec3::new(0.0, 0.0, 0.3)),
            0.5
        );
    }
}
