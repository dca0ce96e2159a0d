//! Mean LDR-ꟻLIP over tiles, so no image-sized float planes are ever allocated (the reference
//! implementation keeps about a dozen of them per call).
//!
//! Every stage of FLIP is either per pixel or one separable convolution with clamp-to-edge
//! borders: the spatial (contrast sensitivity) filter, whose widest Gaussian (b = 0.04) reaches
//! `ceil(3 sqrt(0.04 / (2 pi^2)) ppd)` pixels, and the feature detectors, of standard
//! deviation `0.5 * 0.082 * ppd`, which reach `ceil(3 sigma)` (Andersson et al. 2020, section
//! 4; both are 10 or fewer pixels at 67 pixels per degree). A tile computed with a border of
//! [`HALO`] real pixels around it therefore gives its inner pixels exactly the values of the
//! whole-image computation (a unit test checks this pixel for pixel).

use glam::Vec3;
use rayon::prelude::*;

use crate::{check_pair, unit, CompareError, ImageRef};

/// The side of the square tiles FLIP is computed on.
const TILE: u32 = 256;

/// Pixels of real image around each tile: more than the 10 that FLIP's filters reach at
/// [`nv_flip::DEFAULT_PIXELS_PER_DEGREE`].
const HALO: u32 = 16;

/// Mean LDR-ꟻLIP of `b` against the reference `a` (crate docs), via `nv-flip`, tile by tile
/// in parallel; the per-pixel errors are summed in f64 in a fixed order.
pub fn flip(a: &ImageRef<'_>, b: &ImageRef<'_>) -> Result<f64, CompareError> {
    check_pair(a, b)?;
    let sums: Vec<f64> = tiles(a.width, a.height, TILE)
        .collect::<Vec<_>>()
        .into_par_iter()
        .map(|tile| tile_errors(a, b, tile).iter().map(|&e| f64::from(e)).sum())
        .collect();
    Ok(sums.iter().sum::<f64>() / (f64::from(a.width) * f64::from(a.height)))
}

/// A tile: its pixels `x0..x1` x `y0..y1`.
#[derive(Clone, Copy, Debug)]
struct Tile {
    x0: u32,
    y0: u32,
    x1: u32,
    y1: u32,
}

/// The tiles of side `side` covering a `w` x `h` image, row by row.
fn tiles(w: u32, h: u32, side: u32) -> impl Iterator<Item = Tile> {
    (0..h.div_ceil(side)).flat_map(move |ty| {
        (0..w.div_ceil(side)).map(move |tx| Tile {
            x0: tx * side,
            y0: ty * side,
            x1: ((tx + 1) * side).min(w),
            y1: ((ty + 1) * side).min(h),
        })
    })
}

/// FLIP's per-pixel error over `tile`, row by row, computed on the tile and its halo.
fn tile_errors(a: &ImageRef<'_>, b: &ImageRef<'_>, tile: Tile) -> Vec<f32> {
    let (rx0, ry0) = (tile.x0.saturating_sub(HALO), tile.y0.saturating_sub(HALO));
    let (rx1, ry1) = (
        (tile.x1 + HALO).min(a.width),
        (tile.y1 + HALO).min(a.height),
    );
    let (rw, rh) = (rx1 - rx0, ry1 - ry0);
    let bytes = |img: &ImageRef<'_>| -> Vec<u8> {
        let mut row = vec![Vec3::ZERO; rw as usize];
        let mut out = Vec::with_capacity(3 * (rw * rh) as usize);
        for y in ry0..ry1 {
            img.row(y, rx0, &mut row);
            out.extend(
                row.iter()
                    .flat_map(|p| p.to_array().map(|v| (unit(v) * 255.0).round() as u8)),
            );
        }
        out
    };
    let reference = nv_flip::FlipImageRgb8::with_data(rw, rh, &bytes(a));
    let test = nv_flip::FlipImageRgb8::with_data(rw, rh, &bytes(b));
    let map = nv_flip::flip(reference, test, nv_flip::DEFAULT_PIXELS_PER_DEGREE).to_vec();
    let mut inner = Vec::with_capacity(((tile.x1 - tile.x0) * (tile.y1 - tile.y0)) as usize);
    for y in tile.y0..tile.y1 {
        let row = ((y - ry0) * rw) as usize;
        inner.extend_from_slice(
            &map[row + (tile.x0 - rx0) as usize..row + (tile.x1 - rx0) as usize],
        );
    }
    inner
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tests::img;

    /// A busy image: edges, fine texture and smooth gradients, so every filter matters.
    fn busy(w: u32, h: u32, seed: u32) -> Vec<Vec3> {
        img(w, h, |x, y| {
            let n = (x.wrapping_mul(73_856_093) ^ y.wrapping_mul(19_349_663) ^ seed)
                .wrapping_mul(2_654_435_761)
                >> 24;
            let stripe = if (x / 7 + y / 5) % 2 == 0 { 0.8 } else { 0.2 };
            Vec3::new(
                stripe,
                n as f32 / 255.0,
                (x as f32 / w as f32 + y as f32 / h as f32) / 2.0,
            )
        })
    }

    #[test]
    fn tiles_with_their_halo_give_every_pixel_the_whole_image_error() {
        let (w, h) = (300, 217);
        let (p, q) = (busy(w, h, 1), busy(w, h, 99));
        let (a, b) = (ImageRef::float(w, h, &p), ImageRef::float(w, h, &q));
        let byte = |v: &[Vec3]| -> Vec<u8> {
            v.iter()
                .flat_map(|p| p.to_array().map(|c| (unit(c) * 255.0).round() as u8))
                .collect()
        };
        // The reference implementation on the whole image, as one call.
        let whole = nv_flip::flip(
            nv_flip::FlipImageRgb8::with_data(w, h, &byte(&p)),
            nv_flip::FlipImageRgb8::with_data(w, h, &byte(&q)),
            nv_flip::DEFAULT_PIXELS_PER_DEGREE,
        )
        .to_vec();
        // Tiles of 64: many inner borders, and partial tiles on the right and at the bottom.
        let mut tiled = vec![f32::NAN; (w * h) as usize];
        for tile in tiles(w, h, 64) {
            let errors = tile_errors(&a, &b, tile);
            let tw = (tile.x1 - tile.x0) as usize;
            for (i, e) in errors.into_iter().enumerate() {
                let (x, y) = (tile.x0 as usize + i % tw, tile.y0 as usize + i / tw);
                tiled[y * w as usize + x] = e;
            }
        }
        let differing = whole
            .iter()
            .zip(&tiled)
            .filter(|(u, v)| u.to_bits() != v.to_bits())
            .count();
        assert_eq!(differing, 0, "pixels whose tiled error differs");
        let mean = whole.iter().map(|&e| f64::from(e)).sum::<f64>() / f64::from(w * h);
        assert!(mean > 0.05, "the images differ visibly: {mean}");
        assert!((flip(&a, &b).unwrap() - mean).abs() < 1e-12);
    }
}
