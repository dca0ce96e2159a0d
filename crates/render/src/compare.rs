//! Comparing two renders: error metrics, the render configurations ("modes") being compared,
//! and the side-by-side picture with a difference heatmap.
//!
//! # Values
//!
//! Every function here takes *display values*: what an 8-bit file of the image would hold
//! before rounding (the scene's encoding applied), one [`Vec3`] per pixel, row 0 at the top.
//! Each channel is clamped to [0, 1] before any metric is computed (NaN counts as 0), so the
//! dynamic range `L` of PSNR and SSIM is 1.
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
//! a colour scale bar with its end values. Text is drawn with the public-domain 8x8 bitmap font
//! of the `font8x8` crate, at 1x below 640 pixels of panel width, 2x below 1280, and so on.
//! The picture is returned as a [`Framebuffer`] holding display values, to be written with
//! [`Encoding::Linear`](whitted_scene::Encoding::Linear) (which stores them unchanged).

use glam::Vec3;
use whitted_scene::{Lighting, ShadingMode};

use crate::{Framebuffer, RenderError};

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

fn check_pair(a: &ImageRef<'_>, b: &ImageRef<'_>) -> Result<(), CompareError> {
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
fn unit(v: f32) -> f64 {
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

// ---------------------------------------------------------------------------------------------
// Modes

/// One render configuration: which lighting settings to override in the scene.
///
/// # Syntax ([`Mode::parse`])
///
/// A mode is a `+`-joined list of tokens, applied to the scene's own settings:
///
/// | token                  | sets                                                        |
/// |------------------------|-------------------------------------------------------------|
/// | `gl`                   | `gouraud+noshadows+depth=1`: what OpenGL's pipeline computes |
/// | `rt`                   | `phong+shadows` and the scene's depth: a Whitted ray tracer |
/// | `scene`                | nothing: the scene file's own settings                      |
/// | `flat`, `flat_provoking`, `gouraud`, `phong` | the shading mode (as in the scene file) |
/// | `shadows`, `noshadows` | shadow rays on or off                                       |
/// | `depth=N`              | the ray-tree depth, 1 to 100 (the eye ray is depth 1)       |
///
/// A preset (`gl`, `rt`, `scene`) may only come first; the tokens after it override its
/// settings (`rt+depth=2`, `gl+phong`). Apart from that, each setting may be given once.
/// Tokens are case-insensitive and may be surrounded by spaces.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Mode {
    /// The mode as written (trimmed, lower case), used as its label.
    pub name: String,
    /// The shading mode, or `None` for the scene's.
    pub shading: Option<ShadingMode>,
    /// Shadows on or off, or `None` for the scene's.
    pub shadows: Option<bool>,
    /// The ray-tree depth, or `None` for the scene's.
    pub max_depth: Option<u32>,
}

/// The largest `depth=N` a mode accepts.
pub const MAX_MODE_DEPTH: u32 = 100;

/// Why a mode does not parse; the message names the offending token.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("mode {mode:?}: {reason}")]
pub struct ParseModeError {
    /// The whole mode.
    pub mode: String,
    /// What is wrong with it.
    pub reason: String,
}

impl Mode {
    /// The `gl` preset: Gouraud shading, no shadows, depth 1.
    pub fn gl() -> Mode {
        Mode {
            name: "gl".into(),
            shading: Some(ShadingMode::Gouraud),
            shadows: Some(false),
            max_depth: Some(1),
        }
    }

    /// The `rt` preset: Phong shading, shadows, the scene's depth.
    pub fn rt() -> Mode {
        Mode {
            name: "rt".into(),
            shading: Some(ShadingMode::Phong),
            shadows: Some(true),
            max_depth: None,
        }
    }

    /// Parses one mode (syntax in the type's docs).
    pub fn parse(text: &str) -> Result<Mode, ParseModeError> {
        let name = text.trim().to_ascii_lowercase();
        let fail = |reason: String| ParseModeError {
            mode: text.trim().to_string(),
            reason,
        };
        if name.is_empty() {
            return Err(fail(
                "empty; expected gl, rt, scene or a +-joined list such as phong+shadows+depth=5"
                    .into(),
            ));
        }
        let mut mode = Mode {
            name: name.clone(),
            shading: None,
            shadows: None,
            max_depth: None,
        };
        // Which settings a token after the preset has set, to reject repeats.
        let mut set = [false; 3];
        for (i, token) in name.split('+').map(str::trim).enumerate() {
            let preset = match token {
                "gl" => Some(Mode::gl()),
                "rt" => Some(Mode::rt()),
                "scene" => Some(Mode {
                    name: String::new(),
                    shading: None,
                    shadows: None,
                    max_depth: None,
                }),
                _ => None,
            };
            if let Some(p) = preset {
                if i > 0 {
                    return Err(fail(format!("the preset {token:?} may only come first")));
                }
                (mode.shading, mode.shadows, mode.max_depth) = (p.shading, p.shadows, p.max_depth);
                continue;
            }
            let slot = match token {
                "flat" | "flat_provoking" | "gouraud" | "phong" => {
                    mode.shading = Some(match token {
                        "flat" => ShadingMode::Flat,
                        "flat_provoking" => ShadingMode::FlatProvoking,
                        "gouraud" => ShadingMode::Gouraud,
                        _ => ShadingMode::Phong,
                    });
                    0
                }
                "shadows" | "noshadows" => {
                    mode.shadows = Some(token == "shadows");
                    1
                }
                _ if token.starts_with("depth=") => {
                    let value = token["depth=".len()..].trim();
                    let depth: u32 = value
                        .parse()
                        .ok()
                        .filter(|d| (1..=MAX_MODE_DEPTH).contains(d))
                        .ok_or_else(|| {
                            fail(format!(
                                "depth={value}: expected a whole number from 1 to \
                                 {MAX_MODE_DEPTH} (the eye ray is depth 1)"
                            ))
                        })?;
                    mode.max_depth = Some(depth);
                    2
                }
                "" => return Err(fail("empty token between '+' signs".into())),
                _ => {
                    return Err(fail(format!(
                        "unknown token {token:?}; expected gl, rt, scene, flat, flat_provoking, \
                         gouraud, phong, shadows, noshadows or depth=N"
                    )))
                }
            };
            if std::mem::replace(&mut set[slot], true) {
                let what = ["the shading", "shadows", "the depth"][slot];
                return Err(fail(format!("{what} is set twice")));
            }
        }
        Ok(mode)
    }

    /// Parses `A,B`: two modes separated by one comma.
    pub fn parse_pair(text: &str) -> Result<(Mode, Mode), ParseModeError> {
        let parts: Vec<&str> = text.split(',').collect();
        if parts.len() != 2 {
            return Err(ParseModeError {
                mode: text.to_string(),
                reason: format!(
                    "expected two modes separated by one comma, e.g. gl,rt (found {})",
                    parts.len()
                ),
            });
        }
        Ok((Mode::parse(parts[0])?, Mode::parse(parts[1])?))
    }

    /// Applies the mode's overrides to a scene's lighting settings.
    pub fn apply(&self, lighting: &mut Lighting) {
        if let Some(s) = self.shading {
            lighting.shading = s;
        }
        if let Some(s) = self.shadows {
            lighting.shadows = s;
        }
        if let Some(d) = self.max_depth {
            lighting.max_depth = d;
        }
    }
}

/// The lower-case name of a shading mode, as the scene file spells it.
pub fn shading_name(mode: ShadingMode) -> &'static str {
    match mode {
        ShadingMode::Flat => "flat",
        ShadingMode::FlatProvoking => "flat_provoking",
        ShadingMode::Gouraud => "gouraud",
        ShadingMode::Phong => "phong",
    }
}

/// A one-line description of resolved settings, e.g. `gouraud, no shadows, depth 1`.
pub fn describe(lighting: &Lighting) -> String {
    format!(
        "{}, {}, depth {}",
        shading_name(lighting.shading),
        if lighting.shadows {
            "shadows"
        } else {
            "no shadows"
        },
        lighting.max_depth
    )
}

// ---------------------------------------------------------------------------------------------
// The picture

const BAND_BACKGROUND: Vec3 = Vec3::splat(0.1);
const TEXT: Vec3 = Vec3::splat(0.95);

/// The text scale of the caption band for panels `width` pixels wide: 1 below 640, 2 below
/// 1280, and so on, at most 4.
pub fn text_scale(width: u32) -> u32 {
    (width / 640 + 1).min(4)
}

/// The height of the caption band below the panels, for panels `width` pixels wide: three
/// lines of text of pitch `11 s` plus a `2 s` margin, `s` = [`text_scale`].
pub fn band_height(width: u32) -> u32 {
    35 * text_scale(width)
}

/// The heatmap colour of a difference `d` on a scale whose top is `max`: Inferno at
/// `d / max` (clamped), as 8-bit display values over 255.
pub fn heat(d: f64, max: f64) -> Vec3 {
    let t = if max > 0.0 {
        (d / max).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let c = colorous::INFERNO.eval_continuous(t);
    Vec3::new(c.r as f32, c.g as f32, c.b as f32) / 255.0
}

/// The top of the heatmap's scale: the largest difference, or 1 when the images are equal.
pub fn heat_scale(metrics: &Metrics) -> f64 {
    if metrics.max_difference > 0.0 {
        metrics.max_difference
    } else {
        1.0
    }
}

/// The side-by-side picture: A, B and the heatmap of their difference, each `width` x
/// `height`, over a caption band of [`band_height`] with the labels, the metrics and the
/// colour scale (module docs). `labels` name A and B.
pub fn composite(
    a: &ImageRef<'_>,
    b: &ImageRef<'_>,
    labels: [&str; 2],
    metrics: &Metrics,
) -> Result<Framebuffer, CompareComposeError> {
    check_pair(a, b)?;
    let (w, h) = (a.width, a.height);
    let band = band_height(w);
    let total_w = w.saturating_mul(3);
    let mut fb = Framebuffer::new(total_w, h.saturating_add(band))?;
    let (wu, tw) = (w as usize, total_w as usize);
    let top = heat_scale(metrics);
    for y in 0..h as usize {
        for x in 0..wu {
            let i = y * wu + x;
            let (p, q) = (a.pixels[i], b.pixels[i]);
            let row = y * tw;
            fb.color[row + x] = clamp_display(p);
            fb.color[row + wu + x] = clamp_display(q);
            fb.color[row + 2 * wu + x] = heat(difference(p, q), top);
        }
    }
    for px in &mut fb.color[h as usize * tw..] {
        *px = BAND_BACKGROUND;
    }
    let s = text_scale(w);
    let line = |k: u32| h + 2 * s + k * 11 * s;
    let mut pen = Pen { fb: &mut fb, s };
    pen.text(0, w, line(0), &format!("A: {}", labels[0]));
    pen.text(w, 2 * w, line(0), &format!("B: {}", labels[1]));
    pen.text(2 * w, 3 * w, line(0), "difference max|A-B|");
    let psnr = if metrics.psnr_db.is_finite() {
        format!("{:.2} dB", metrics.psnr_db)
    } else {
        "inf".to_string()
    };
    pen.text(
        0,
        w,
        line(1),
        &format!("RMSE {:.5}  PSNR {psnr}", metrics.rmse),
    );
    pen.text(
        0,
        w,
        line(2),
        &format!("SSIM {:.5}  FLIP {:.5}", metrics.ssim, metrics.flip),
    );
    pen.text(
        w,
        2 * w,
        line(1),
        &format!(">1/255: {:.2}% of pixels", 100.0 * metrics.fraction_above_1),
    );
    pen.text(
        w,
        2 * w,
        line(2),
        &format!(">8/255: {:.2}% of pixels", 100.0 * metrics.fraction_above_8),
    );
    // The scale bar: 8 s high on line 1, from 2 s inside the panel's left edge to 2 s inside
    // its right edge; its end values on line 2.
    let (x0, x1) = (2 * w + 2 * s, (3 * w).saturating_sub(2 * s));
    if x1 > x0 + 1 {
        for y in line(1)..(line(1) + 8 * s).min(h + band) {
            for x in x0..x1 {
                let t = f64::from(x - x0) / f64::from(x1 - 1 - x0);
                pen.fb.color[y as usize * tw + x as usize] = heat(t * top, top);
            }
        }
    }
    pen.text(2 * w, 3 * w, line(2), "0");
    let max_label = format!("{top:.4}");
    let width_px = max_label.len() as u32 * 8 * s;
    pen.text(
        (3 * w).saturating_sub(2 * s + width_px).max(2 * w),
        3 * w,
        line(2),
        &max_label,
    );
    Ok(fb)
}

/// Why the picture cannot be made.
#[derive(Debug, thiserror::Error)]
pub enum CompareComposeError {
    /// The images do not fit together.
    #[error(transparent)]
    Compare(#[from] CompareError),
    /// The picture's framebuffer cannot be allocated.
    #[error(transparent)]
    Render(#[from] RenderError),
}

fn clamp_display(p: Vec3) -> Vec3 {
    Vec3::new(unit(p.x) as f32, unit(p.y) as f32, unit(p.z) as f32)
}

/// Draws 8x8 glyphs scaled by `s` into the framebuffer.
struct Pen<'a> {
    fb: &'a mut Framebuffer,
    s: u32,
}

impl Pen<'_> {
    /// Draws `text` starting 2 s right of `left`, clipped to `[left, right)` and the image.
    fn text(&mut self, left: u32, right: u32, top: u32, text: &str) {
        let s = self.s;
        let (w, h) = (self.fb.width, self.fb.height);
        let right = right.min(w);
        let mut x = left + 2 * s;
        for ch in text.chars() {
            let code = ch as usize;
            let glyph = font8x8::legacy::BASIC_LEGACY
                .get(code)
                .copied()
                .unwrap_or(font8x8::legacy::BASIC_LEGACY[b'?' as usize]);
            for (row, bits) in glyph.iter().enumerate() {
                for col in 0..8u32 {
                    // Bit 0 is the leftmost pixel of the row.
                    if bits >> col & 1 == 0 {
                        continue;
                    }
                    for dy in 0..s {
                        for dx in 0..s {
                            let (px, py) = (x + col * s + dx, top + row as u32 * s + dy);
                            if px < right && py < h {
                                let i = self.fb.index(px, py);
                                self.fb.color[i] = TEXT;
                            }
                        }
                    }
                }
            }
            x += 8 * s;
            if x >= right {
                break;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn img(w: u32, h: u32, f: impl Fn(u32, u32) -> Vec3) -> Vec<Vec3> {
        (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .map(|(x, y)| f(x, y))
            .collect()
    }

    #[test]
    fn identical_images() {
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
    fn taps_are_gaussian() {
        let t = gaussian_taps(11);
        assert!((t.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        assert!((t[5] / t[6] - (1.0f64 / 4.5).exp()).abs() < 1e-12);
    }

    #[test]
    fn sizes_must_match() {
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

    #[test]
    fn modes_parse() {
        assert_eq!(Mode::parse("gl").unwrap(), Mode::gl());
        assert_eq!(Mode::parse(" RT ").unwrap(), Mode::rt());
        let m = Mode::parse("phong+noshadows+depth=5").unwrap();
        assert_eq!(
            (m.shading, m.shadows, m.max_depth),
            (Some(ShadingMode::Phong), Some(false), Some(5))
        );
        let m = Mode::parse("rt+depth=2").unwrap();
        assert_eq!((m.shadows, m.max_depth), (Some(true), Some(2)));
        let m = Mode::parse("gl+phong").unwrap();
        assert_eq!(m.shading, Some(ShadingMode::Phong));
        let m = Mode::parse("scene+flat").unwrap();
        assert_eq!((m.shading, m.shadows), (Some(ShadingMode::Flat), None));
        for bad in [
            "",
            "glx",
            "phong+flat",
            "depth=0",
            "depth=x",
            "depth=101",
            "flat+gl",
            "phong++shadows",
            "shadows+noshadows",
        ] {
            assert!(Mode::parse(bad).is_err(), "{bad:?} parsed");
        }
        assert!(Mode::parse_pair("gl,rt").is_ok());
        assert!(Mode::parse_pair("gl").is_err());
        assert!(Mode::parse_pair("gl,rt,flat").is_err());
    }

    #[test]
    fn composite_layout() {
        let p = img(40, 30, |x, _| Vec3::splat(x as f32 / 40.0));
        let q = img(40, 30, |x, _| Vec3::splat(x as f32 / 40.0 + 0.1));
        let a = ImageRef {
            width: 40,
            height: 30,
            pixels: &p,
        };
        let b = ImageRef { pixels: &q, ..a };
        let m = Metrics::compute(&a, &b).unwrap();
        let fb = composite(&a, &b, ["a", "b"], &m).unwrap();
        assert_eq!((fb.width, fb.height), (120, 30 + band_height(40)));
        assert_eq!(fb.pixel(3, 4), p[4 * 40 + 3]);
        assert_eq!(fb.pixel(43, 4), q[4 * 40 + 3]);
        assert_eq!(
            fb.pixel(83, 4),
            heat(difference(p[163], q[163]), m.max_difference)
        );
    }
}
