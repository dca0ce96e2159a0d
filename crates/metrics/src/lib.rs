//! Comparing two images: error metrics and the side-by-side picture with a difference
//! heatmap. This crate knows nothing of whitted's other crates: an image is a slice of
//! display values ([`ImageRef`]), so the renderer builds without it (and without the C++
//! compiler that `nv-flip` needs).
//!
//! # Values
//!
//! Every function here takes *display values*: what an 8-bit file of the image would hold
//! before rounding (the scene's encoding applied), one [`Vec3`] per pixel, row 0 at the top.
//! Each channel is clamped to [0, 1] before the display metrics are computed (NaN counts as
//! 0), so the dynamic range `L` of PSNR and SSIM is 1; [`Stored`] compares the values as
//! stored, unclamped, for HDR images, and counts non-finite pixels instead of reading them.
//!
//! # Metrics ([`Metrics::compute`])
//!
//! * **RMSE**: `sqrt(sum (a - b)^2 / (3 N))` over the N pixels and the three channels, in f64.
//! * **PSNR**: `10 log10(L^2 / MSE) = -20 log10(RMSE)` dB with `L = 1`; infinite for identical
//!   images.
//! * **SSIM**: the mean SSIM of Wang, Bovik, Sheikh and Simoncelli, "Image quality assessment:
//!   from error visibility to structural similarity", IEEE TIP 13(4), 2004, computed as their
//!   reference implementation `ssim_index.m` does: on luminance
//!   `Y = 0.2126 R + 0.7152 G + 0.0722 B` (the Rec. 709 weights, applied to the display
//!   values), with an 11x11 circular-symmetric Gaussian window of standard deviation 1.5
//!   (normalised to sum 1), `K1 = 0.01`, `K2 = 0.03`, `L = 1`, and only the window positions that
//!   lie wholly inside the image ('valid' filtering); `sigma^2 = E[x^2] - mu^2` and
//!   `sigma_xy = E[xy] - mu_x mu_y` under the window's weights. An image narrower or lower than
//!   11 pixels uses a square window of side `min(width, height)` with the same standard
//!   deviation, renormalised.
//! * **FLIP**: the mean of NVIDIA's LDR-ꟻLIP error map (Andersson et al., "ꟻLIP: A Difference
//!   Evaluator for Alternating Images", HPG 2020) from the reference implementation, through
//!   the `nv-flip` crate, on the display values rounded to 8 bits, with the first image as the
//!   reference and `nv_flip::DEFAULT_PIXELS_PER_DEGREE` (67, a 0.7 m view of a 24" 4K monitor).
//! * **Per-pixel difference** `d = max over channels |a - b|`; [`Metrics::max_difference`] is
//!   its largest value, and the fractions of pixels with `d` above 1/255 and 8/255 say how
//!   widely the images differ. A pixel counts only when `255 d > k + 1e-3`, so values read back
//!   from 8-bit files (`byte / 255` in f32) that differ by exactly k levels are not counted.
//!
//! # The picture ([`Composite`])
//!
//! Three panels of the image's size side by side, at the top: A, B and the heatmap of `d`
//! (colour map Inferno, black = no difference, scaled so the brightest colour is
//! `max_difference`). Below them a caption band: the labels, the metrics, and under the heatmap
//! a colour scale bar with its end values. Text is drawn with [`text::draw_text`] (the
//! public-domain 8x8 bitmap font of the `font8x8` crate), at 1x below 640 pixels of panel
//! width, 2x below 1280, and so on. The picture is made a row at a time, as display values
//! to be written unchanged (linear encoding), so it never exists whole.

#![warn(missing_docs)]

mod flip;
mod picture;
mod ssim;
pub mod text;

pub use flip::flip;
pub use picture::{band_height, heat, heat_scale, text_scale, Composite};

use glam::Vec3;

/// Why two images cannot be compared.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CompareError {
    /// The images have different sizes.
    #[error("the images differ in size: {a_width}x{a_height} and {b_width}x{b_height}")]
    SizeMismatch {
        /// Width of the first image.
        a_width: u32,
        /// Height of the first image.
        a_height: u32,
        /// Width of the second image.
        b_width: u32,
        /// Height of the second image.
        b_height: u32,
    },
    /// A pixel buffer does not hold `width * height` pixels, or an image is empty.
    #[error("a {width}x{height} image needs {expected} pixels, got {got}")]
    BadBuffer {
        /// Width.
        width: u32,
        /// Height.
        height: u32,
        /// `width * height`.
        expected: usize,
        /// The buffer's length.
        got: usize,
    },
    /// The side-by-side picture of images this size exceeds an image's 2^32 - 1 pixels a side.
    #[error("a comparison picture of {width}x{height} images would be wider or taller than an image can be")]
    PictureTooLarge {
        /// Width of each image.
        width: u32,
        /// Height of each image.
        height: u32,
    },
}

/// The pixels of an image, in the form they were read or rendered in: an 8-bit file is held
/// as its bytes (3 per pixel), not widened to floats, so two large images fit in memory and
/// every metric reads them a row at a time ([`ImageRef::row`]).
#[derive(Clone, Copy, Debug)]
pub enum Pixels<'a> {
    /// One display value per pixel.
    Float(&'a [Vec3]),
    /// Three bytes per pixel, R, G, B: display value `byte / 255`.
    Rgb8(&'a [u8]),
    /// Three 16-bit words per pixel: display value `word / 65535`.
    Rgb16(&'a [u16]),
}

impl Pixels<'_> {
    /// How many pixels the buffer holds.
    fn len(&self) -> usize {
        match self {
            Pixels::Float(p) => p.len(),
            Pixels::Rgb8(p) => p.len() / 3,
            Pixels::Rgb16(p) => p.len() / 3,
        }
    }

    /// Whole pixels only: a byte buffer of 3n + 1 bytes is malformed, not n pixels.
    fn whole(&self) -> bool {
        match self {
            Pixels::Float(_) => true,
            Pixels::Rgb8(p) => p.len() % 3 == 0,
            Pixels::Rgb16(p) => p.len() % 3 == 0,
        }
    }
}

/// An image of display values (see the module docs), row 0 at the top.
#[derive(Clone, Copy, Debug)]
pub struct ImageRef<'a> {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height` pixels, row by row.
    pub pixels: Pixels<'a>,
}

impl<'a> ImageRef<'a> {
    /// An image of float display values.
    pub fn float(width: u32, height: u32, pixels: &'a [Vec3]) -> ImageRef<'a> {
        ImageRef {
            width,
            height,
            pixels: Pixels::Float(pixels),
        }
    }

    /// Pixels `x0..x0 + out.len()` of row `y` as display values (8-bit ones exactly as
    /// `byte as f32 / 255.0`), as stored: unclamped.
    ///
    /// # Panics
    /// If the span lies outside the image (the caller checked the image with [`check`]).
    ///
    /// [`check`]: ImageRef::check
    pub fn row(&self, y: u32, x0: u32, out: &mut [Vec3]) {
        let start = y as usize * self.width as usize + x0 as usize;
        let range = start..start + out.len();
        match self.pixels {
            Pixels::Float(p) => out.copy_from_slice(&p[range]),
            Pixels::Rgb8(p) => {
                let bytes = &p[3 * range.start..3 * range.end];
                for (o, c) in out.iter_mut().zip(bytes.chunks_exact(3)) {
                    *o = Vec3::from_array([c[0], c[1], c[2]].map(|v| f32::from(v) / 255.0));
                }
            }
            Pixels::Rgb16(p) => {
                let words = &p[3 * range.start..3 * range.end];
                for (o, c) in out.iter_mut().zip(words.chunks_exact(3)) {
                    *o = Vec3::from_array([c[0], c[1], c[2]].map(|v| f32::from(v) / 65535.0));
                }
            }
        }
    }

    /// Checks that the buffer holds exactly `width * height` pixels and the image is not
    /// empty.
    pub fn check(&self) -> Result<(), CompareError> {
        let expected = self.width as usize * self.height as usize;
        if expected == 0 || !self.pixels.whole() || self.pixels.len() != expected {
            return Err(CompareError::BadBuffer {
                width: self.width,
                height: self.height,
                expected,
                got: self.pixels.len(),
            });
        }
        Ok(())
    }
}

/// Both images' rows, one at a time, into two reused buffers: what every streaming metric
/// reads, so none holds more than a window of rows.
pub(crate) fn for_each_row(
    a: &ImageRef<'_>,
    b: &ImageRef<'_>,
    mut f: impl FnMut(&[Vec3], &[Vec3]),
) {
    let w = a.width as usize;
    let (mut ra, mut rb) = (vec![Vec3::ZERO; w], vec![Vec3::ZERO; w]);
    for y in 0..a.height {
        a.row(y, 0, &mut ra);
        b.row(y, 0, &mut rb);
        f(&ra, &rb);
    }
}

pub(crate) fn check_pair(a: &ImageRef<'_>, b: &ImageRef<'_>) -> Result<(), CompareError> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(CompareError::SizeMismatch {
            a_width: a.width,
            a_height: a.height,
            b_width: b.width,
            b_height: b.height,
        });
    }
    a.check()?;
    b.check()
}

/// A channel as used by every metric: clamped to [0, 1], NaN as 0, in f64.
#[inline]
pub(crate) fn unit(v: f32) -> f64 {
    if v.is_nan() {
        0.0
    } else {
        f64::from(v.clamp(0.0, 1.0))
    }
}

/// The per-pixel difference `max over channels |a - b|` of clamped values (module docs).
pub fn difference(a: Vec3, b: Vec3) -> f64 {
    (0..3).fold(0.0, |m: f64, c| m.max((unit(a[c]) - unit(b[c])).abs()))
}

/// The metrics of one comparison (definitions in the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Metrics {
    /// Root-mean-square error over all pixels and channels.
    pub rmse: f64,
    /// Peak signal-to-noise ratio in dB for peak 1; `f64::INFINITY` for identical images.
    pub psnr_db: f64,
    /// Mean SSIM on luminance, 11x11 Gaussian window (sigma 1.5).
    pub ssim: f64,
    /// Mean LDR-ꟻLIP error, in [0, 1].
    pub flip: f64,
    /// The largest per-pixel difference.
    pub max_difference: f64,
    /// Fraction of pixels whose difference exceeds 1/255.
    pub fraction_above_1: f64,
    /// Fraction of pixels whose difference exceeds 8/255.
    pub fraction_above_8: f64,
    /// The same comparison on the values as stored, unclamped: what tells two HDR images
    /// apart (2.0 against 1.0 is 0 above, 1 here).
    pub stored: Stored,
}

/// Metrics of the stored values (no clamp to [0, 1]), over the pixels finite in both images;
/// the others are counted, never read as 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stored {
    /// Root-mean-square difference over the channels of pixels finite in both.
    pub rmse: f64,
    /// Root of the mean relative squared error `(a - b)^2 / (a^2 + 0.01)`, A the reference
    /// (the relMSE of Rousselle et al. 2011, which does not let bright pixels dominate).
    pub relative_rmse: f64,
    /// The largest absolute difference of one channel.
    pub max_abs: f64,
    /// Pixels of A with a NaN or infinite channel.
    pub nonfinite_a: u64,
    /// Pixels of B with a NaN or infinite channel.
    pub nonfinite_b: u64,
}

impl Stored {
    /// True when both images hold the same finite values everywhere.
    pub fn identical(&self) -> bool {
        self.rmse == 0.0 && self.nonfinite_a == 0 && self.nonfinite_b == 0
    }
}

/// The per-pixel sums of one pass over both images, a row at a time.
#[derive(Default)]
struct Tally {
    /// Display values: squared error, largest difference, pixels above 1 and 8 levels.
    sq: f64,
    max_d: f64,
    over1: u64,
    over8: u64,
    /// Stored values, over pixels finite in both: squared and relative squared error, the
    /// largest absolute difference, their count; and the non-finite pixels of each.
    stored_sq: f64,
    stored_rel: f64,
    stored_max: f64,
    stored_n: u64,
    bad_a: u64,
    bad_b: u64,
}

impl Tally {
    fn add_row(&mut self, ra: &[Vec3], rb: &[Vec3]) {
        for (p, q) in ra.iter().zip(rb) {
            for c in 0..3 {
                let e = unit(p[c]) - unit(q[c]);
                self.sq += e * e;
            }
            let d = difference(*p, *q);
            self.max_d = self.max_d.max(d);
            self.over1 += u64::from(d * 255.0 > 1.0 + LEVEL_TOLERANCE);
            self.over8 += u64::from(d * 255.0 > 8.0 + LEVEL_TOLERANCE);
            let (fp, fq) = (p.is_finite(), q.is_finite());
            self.bad_a += u64::from(!fp);
            self.bad_b += u64::from(!fq);
            if !(fp && fq) {
                continue;
            }
            self.stored_n += 1;
            for c in 0..3 {
                let (x, y) = (f64::from(p[c]), f64::from(q[c]));
                let e = x - y;
                self.stored_sq += e * e;
                self.stored_rel += e * e / (x * x + 0.01);
                self.stored_max = self.stored_max.max(e.abs());
            }
        }
    }

    fn stored(&self) -> Stored {
        let mean = |v: f64| {
            if self.stored_n == 0 {
                0.0
            } else {
                (v / (3.0 * self.stored_n as f64)).sqrt()
            }
        };
        Stored {
            rmse: mean(self.stored_sq),
            relative_rmse: mean(self.stored_rel),
            max_abs: self.stored_max,
            nonfinite_a: self.bad_a,
            nonfinite_b: self.bad_b,
        }
    }
}

impl Metrics {
    /// Every metric of `b` against `a` (`a` is FLIP's reference). The images must have the
    /// same, non-zero size.
    ///
    /// Memory: besides the two images, a few rows (RMSE, SSIM) and one FLIP tile per thread
    /// ([`flip`]), whatever the images' size.
    pub fn compute(a: &ImageRef<'_>, b: &ImageRef<'_>) -> Result<Metrics, CompareError> {
        check_pair(a, b)?;
        let n = a.width as f64 * a.height as f64;
        let mut tally = Tally::default();
        let mut ssim = ssim::Stream::new(a.width as usize, a.height as usize);
        for_each_row(a, b, |ra, rb| {
            tally.add_row(ra, rb);
            ssim.push(ra, rb);
        });
        let mse = tally.sq / (3.0 * n);
        let rmse = mse.sqrt();
        let psnr_db = if mse == 0.0 {
            f64::INFINITY
        } else {
            -10.0 * mse.log10()
        };
        Ok(Metrics {
            rmse,
            psnr_db,
            ssim: ssim.mean(),
            flip: flip(a, b)?,
            max_difference: tally.max_d,
            fraction_above_1: tally.over1 as f64 / n,
            fraction_above_8: tally.over8 as f64 / n,
            stored: tally.stored(),
        })
    }
}

/// The slack, in 8-bit levels, of the "more than k/255" counts (module docs).
const LEVEL_TOLERANCE: f64 = 1e-3;

/// Mean SSIM on luminance (module docs: Wang et al. 2004, 11x11 Gaussian, sigma 1.5, 'valid').
pub fn ssim(a: &ImageRef<'_>, b: &ImageRef<'_>) -> Result<f64, CompareError> {
    check_pair(a, b)?;
    let mut stream = ssim::Stream::new(a.width as usize, a.height as usize);
    for_each_row(a, b, |ra, rb| stream.push(ra, rb));
    Ok(stream.mean())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    #[test]
    fn stored_values_tell_hdr_images_and_non_finite_pixels_apart() {
        let image = |v: f32| vec![Vec3::splat(v); 4];
        fn r(pixels: &[Vec3]) -> ImageRef<'_> {
            ImageRef::float(2, 2, pixels)
        }
        let (two, one) = (image(2.0), image(1.0));
        let m = Metrics::compute(&r(&two), &r(&one)).unwrap();
        // Clamped, 2 and 1 are both white; stored, they differ by exactly 1.
        assert_eq!(m.rmse, 0.0);
        assert_eq!((m.stored.rmse, m.stored.max_abs), (1.0, 1.0));
        assert!((m.stored.relative_rmse - (1.0f64 / 4.01).sqrt()).abs() < 1e-12);
        assert!(!m.stored.identical());
        let (inf, nan) = (image(f32::INFINITY), image(f32::NAN));
        let m = Metrics::compute(&r(&inf), &r(&one)).unwrap();
        assert_eq!((m.stored.nonfinite_a, m.stored.nonfinite_b), (4, 0));
        let m = Metrics::compute(&r(&nan), &r(&nan)).unwrap();
        assert_eq!((m.stored.nonfinite_a, m.stored.nonfinite_b), (4, 4));
        assert!(!m.stored.identical());
        let (neg, zero) = (image(-5.0), image(0.0));
        let m = Metrics::compute(&r(&neg), &r(&zero)).unwrap();
        assert_eq!(m.stored.rmse, 5.0);
        assert!(Metrics::compute(&r(&one), &r(&one))
            .unwrap()
            .stored
            .identical());
    }

    /// A `w` x `h` image of `f(x, y)`, row by row (also used by `picture.rs`'s tests).
    pub(crate) fn img(w: u32, h: u32, f: impl Fn(u32, u32) -> Vec3) -> Vec<Vec3> {
        (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .map(|(x, y)| f(x, y))
            .collect()
    }

    #[test]
    fn identical_images_score_perfectly() {
        let p = img(20, 15, |x, y| {
            Vec3::new(x as f32 / 20.0, y as f32 / 15.0, 0.3)
        });
        let a = ImageRef::float(20, 15, &p);
        let m = Metrics::compute(&a, &a).unwrap();
        assert_eq!(m.rmse, 0.0);
        assert_eq!(m.psnr_db, f64::INFINITY);
        assert!((m.ssim - 1.0).abs() < 1e-12, "{}", m.ssim);
        assert_eq!(m.flip, 0.0);
        assert_eq!((m.fraction_above_1, m.max_difference), (0.0, 0.0));
    }

    #[test]
    fn ssim_window_taps_are_a_normalised_gaussian_of_sigma_1_5() {
        let t = crate::ssim::gaussian_taps(11);
        assert!((t.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        assert!((t[5] / t[6] - (1.0f64 / 4.5).exp()).abs() < 1e-12);
    }

    #[test]
    fn mismatched_sizes_and_short_buffers_are_errors() {
        let p = vec![Vec3::ZERO; 6];
        let a = ImageRef::float(3, 2, &p);
        let b = ImageRef::float(2, 3, &p);
        assert!(matches!(
            Metrics::compute(&a, &b),
            Err(CompareError::SizeMismatch { .. })
        ));
        let c = ImageRef::float(2, 2, &p);
        assert!(matches!(ssim(&c, &c), Err(CompareError::BadBuffer { .. })));
    }
}
