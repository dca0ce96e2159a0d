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
//! # The picture ([`composite`])
//!
//! Three panels of the image's size side by side, at the top: A, B and the heatmap of `d`
//! (colour map Inferno, black = no difference, scaled so the brightest colour is
//! `max_difference`). Below them a caption band: the labels, the metrics, and under the heatmap
//! a colour scale bar with its end values. Text is drawn with [`text::draw_text`] (the
//! public-domain 8x8 bitmap font of the `font8x8` crate), at 1x below 640 pixels of panel
//! width, 2x below 1280, and so on. The picture is a [`Picture`] of display values, to be
//! written unchanged (linear encoding).

#![warn(missing_docs)]

mod picture;
pub mod text;

pub use picture::{band_height, composite, heat, heat_scale, text_scale, Picture};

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
    /// The side-by-side picture of images this size cannot be allocated.
    #[error("a comparison picture of {width}x{height} images is too large to allocate")]
    PictureTooLarge {
        /// Width of each image.
        width: u32,
        /// Height of each image.
        height: u32,
    },
}

/// An image of display values (see the module docs), row 0 at the top.
#[derive(Clone, Copy, Debug)]
pub struct ImageRef<'a> {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height` pixels.
    pub pixels: &'a [Vec3],
}

impl ImageRef<'_> {
    fn check(&self) -> Result<(), CompareError> {
        let expected = self.width as usize * self.height as usize;
        if expected == 0 || self.pixels.len() != expected {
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

    fn compute(a: &ImageRef<'_>, b: &ImageRef<'_>) -> Stored {
        let (mut sq, mut rel, mut max_abs, mut n) = (0.0f64, 0.0f64, 0.0f64, 0u64);
        let (mut bad_a, mut bad_b) = (0u64, 0u64);
        for (p, q) in a.pixels.iter().zip(b.pixels) {
            let (fp, fq) = (p.is_finite(), q.is_finite());
            bad_a += u64::from(!fp);
            bad_b += u64::from(!fq);
            if !(fp && fq) {
                continue;
            }
            n += 1;
            for c in 0..3 {
                let (x, y) = (f64::from(p[c]), f64::from(q[c]));
                let e = x - y;
                sq += e * e;
                rel += e * e / (x * x + 0.01);
                max_abs = max_abs.max(e.abs());
            }
        }
        let mean = |v: f64| {
            if n == 0 {
                0.0
            } else {
                (v / (3.0 * n as f64)).sqrt()
            }
        };
        Stored {
            rmse: mean(sq),
            relative_rmse: mean(rel),
            max_abs,
            nonfinite_a: bad_a,
            nonfinite_b: bad_b,
        }
    }
}

impl Metrics {
    /// Every metric of `b` against `a` (`a` is FLIP's reference). The images must have the
    /// same, non-zero size.
    pub fn compute(a: &ImageRef<'_>, b: &ImageRef<'_>) -> Result<Metrics, CompareError> {
        check_pair(a, b)?;
        let n = a.pixels.len() as f64;
        let (mut sq, mut max_d, mut over1, mut over8) = (0.0f64, 0.0f64, 0u64, 0u64);
        for (p, q) in a.pixels.iter().zip(b.pixels) {
            for c in 0..3 {
                let e = unit(p[c]) - unit(q[c]);
                sq += e * e;
            }
            let d = difference(*p, *q);
            max_d = max_d.max(d);
            over1 += u64::from(d * 255.0 > 1.0 + LEVEL_TOLERANCE);
            over8 += u64::from(d * 255.0 > 8.0 + LEVEL_TOLERANCE);
        }
        let mse = sq / (3.0 * n);
        let rmse = mse.sqrt();
        let psnr_db = if mse == 0.0 {
            f64::INFINITY
        } else {
            -10.0 * mse.log10()
        };
        Ok(Metrics {
            rmse,
            psnr_db,
            ssim: ssim(a, b)?,
            flip: flip(a, b)?,
            max_difference: max_d,
            fraction_above_1: over1 as f64 / n,
            fraction_above_8: over8 as f64 / n,
            stored: Stored::compute(a, b),
        })
    }
}

/// The slack, in 8-bit levels, of the "more than k/255" counts (module docs).
const LEVEL_TOLERANCE: f64 = 1e-3;

/// Rec. 709 luminance of clamped display values.
fn luminance(p: Vec3) -> f64 {
    0.2126 * unit(p.x) + 0.7152 * unit(p.y) + 0.0722 * unit(p.z)
}

/// The 1-D factor of the separable Gaussian window: `side` taps, sigma 1.5, summing to 1.
fn gaussian_taps(side: usize) -> Vec<f64> {
    const SIGMA: f64 = 1.5;
    let centre = (side as f64 - 1.0) / 2.0;
    let taps: Vec<f64> = (0..side)
        .map(|i| {
            let x = i as f64 - centre;
            (-x * x / (2.0 * SIGMA * SIGMA)).exp()
        })
        .collect();
    let sum: f64 = taps.iter().sum();
    taps.into_iter().map(|t| t / sum).collect()
}

/// Mean SSIM on luminance (module docs: Wang et al. 2004, 11x11 Gaussian, sigma 1.5, 'valid').
pub fn ssim(a: &ImageRef<'_>, b: &ImageRef<'_>) -> Result<f64, CompareError> {
    check_pair(a, b)?;
    const C1: f64 = 0.01 * 0.01; // (K1 L)^2, L = 1
    const C2: f64 = 0.03 * 0.03; // (K2 L)^2
    let (w, h) = (a.width as usize, a.height as usize);
    let side = 11.min(w).min(h);
    let taps = gaussian_taps(side);
    let x: Vec<f64> = a.pixels.iter().map(|&p| luminance(p)).collect();
    let y: Vec<f64> = b.pixels.iter().map(|&p| luminance(p)).collect();
    // The five filtered planes: x, y, x^2, y^2, xy. The 2-D window is the outer product of
    // `taps` with itself, so filter the rows, then the columns.
    let (ow, oh) = (w - side + 1, h - side + 1);
    let mut rows = vec![[0.0f64; 5]; ow * h];
    for r in 0..h {
        for c in 0..ow {
            let mut acc = [0.0f64; 5];
            for (k, t) in taps.iter().enumerate() {
                let i = r * w + c + k;
                let (u, v) = (x[i], y[i]);
                acc[0] += t * u;
                acc[1] += t * v;
                acc[2] += t * u * u;
                acc[3] += t * v * v;
                acc[4] += t * u * v;
            }
            rows[r * ow + c] = acc;
        }
    }
    let mut total = 0.0;
    for r in 0..oh {
        for c in 0..ow {
            let mut m = [0.0f64; 5];
            for (k, t) in taps.iter().enumerate() {
                let s = &rows[(r + k) * ow + c];
                for j in 0..5 {
                    m[j] += t * s[j];
                }
            }
            let (mx, my) = (m[0], m[1]);
            let (vx, vy, cxy) = (m[2] - mx * mx, m[3] - my * my, m[4] - mx * my);
            total += ((2.0 * mx * my + C1) * (2.0 * cxy + C2))
                / ((mx * mx + my * my + C1) * (vx + vy + C2));
        }
    }
    Ok(total / (ow * oh) as f64)
}

/// Mean LDR-ꟻLIP of `b` against the reference `a` (module docs), via `nv-flip`.
pub fn flip(a: &ImageRef<'_>, b: &ImageRef<'_>) -> Result<f64, CompareError> {
    check_pair(a, b)?;
    let bytes = |img: &ImageRef<'_>| -> Vec<u8> {
        img.pixels
            .iter()
            .flat_map(|p| p.to_array().map(|v| (unit(v) * 255.0).round() as u8))
            .collect()
    };
    let reference = nv_flip::FlipImageRgb8::with_data(a.width, a.height, &bytes(a));
    let test = nv_flip::FlipImageRgb8::with_data(b.width, b.height, &bytes(b));
    let map = nv_flip::flip(reference, test, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    Ok(f64::from(nv_flip::FlipPool::from_image(&map).mean()))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    #[test]
    fn stored_values_tell_hdr_images_and_non_finite_pixels_apart() {
        let image = |v: f32| vec![Vec3::splat(v); 4];
        fn r(pixels: &[Vec3]) -> ImageRef<'_> {
            ImageRef {
                width: 2,
                height: 2,
                pixels,
            }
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
        let a = ImageRef {
            width: 20,
            height: 15,
            pixels: &p,
        };
        let m = Metrics::compute(&a, &a).unwrap();
        assert_eq!(m.rmse, 0.0);
        assert_eq!(m.psnr_db, f64::INFINITY);
        assert!((m.ssim - 1.0).abs() < 1e-12, "{}", m.ssim);
        assert_eq!(m.flip, 0.0);
        assert_eq!((m.fraction_above_1, m.max_difference), (0.0, 0.0));
    }

    #[test]
    fn ssim_window_taps_are_a_normalised_gaussian_of_sigma_1_5() {
        let t = gaussian_taps(11);
        assert!((t.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        assert!((t[5] / t[6] - (1.0f64 / 4.5).exp()).abs() < 1e-12);
    }

    #[test]
    fn mismatched_sizes_and_short_buffers_are_errors() {
        let p = vec![Vec3::ZERO; 6];
        let a = ImageRef {
            width: 3,
            height: 2,
            pixels: &p,
        };
        let b = ImageRef {
            width: 2,
            height: 3,
            pixels: &p,
        };
        assert!(matches!(
            Metrics::compute(&a, &b),
            Err(CompareError::SizeMismatch { .. })
        ));
        let c = ImageRef {
            width: 2,
            height: 2,
            pixels: &p,
        };
        assert!(matches!(ssim(&c, &c), Err(CompareError::BadBuffer { .. })));
    }
}
