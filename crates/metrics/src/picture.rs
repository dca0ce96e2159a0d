//! The side-by-side picture: A, B and their difference heatmap over a caption band (the
//! crate docs describe it).

use glam::Vec3;

use crate::text::{draw_text, text_width};
use crate::{check_pair, difference, unit, CompareError, ImageRef, Metrics};

const BAND_BACKGROUND: Vec3 = Vec3::splat(0.1);
const TEXT: Vec3 = Vec3::splat(0.95);

/// A picture of display values, row 0 at the top: to be written unchanged (linear
/// encoding), since the values are already what an 8-bit file holds over 255.
#[derive(Clone, Debug, PartialEq)]
pub struct Picture {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height` pixels, row-major.
    pub pixels: Vec<Vec3>,
}

impl Picture {
    /// The colour of pixel `(x, y)`, row 0 at the top.
    ///
    /// # Panics
    /// If `x >= width` or `y >= height`.
    pub fn pixel(&self, x: u32, y: u32) -> Vec3 {
        assert!(
            x < self.width && y < self.height,
            "pixel ({x}, {y}) outside"
        );
        self.pixels[y as usize * self.width as usize + x as usize]
    }
}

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
/// colour scale (crate docs). `labels` name A and B.
pub fn composite(
    a: &ImageRef<'_>,
    b: &ImageRef<'_>,
    labels: [&str; 2],
    metrics: &Metrics,
) -> Result<Picture, CompareError> {
    check_pair(a, b)?;
    let (w, h) = (a.width, a.height);
    let band = band_height(w);
    let too_large = CompareError::PictureTooLarge {
        width: w,
        height: h,
    };
    let (Some(total_w), Some(total_h)) = (w.checked_mul(3), h.checked_add(band)) else {
        return Err(too_large);
    };
    let n = usize::try_from(u64::from(total_w) * u64::from(total_h)).map_err(|_| too_large)?;
    let mut pixels = Vec::new();
    pixels
        .try_reserve_exact(n)
        .map_err(|_| CompareError::PictureTooLarge {
            width: w,
            height: h,
        })?;
    pixels.resize(n, BAND_BACKGROUND);
    let mut pic = Picture {
        width: total_w,
        height: total_h,
        pixels,
    };
    let (wu, tw) = (w as usize, total_w as usize);
    let top = heat_scale(metrics);
    for y in 0..h as usize {
        for x in 0..wu {
            let i = y * wu + x;
            let (p, q) = (a.pixels[i], b.pixels[i]);
            let row = y * tw;
            pic.pixels[row + x] = clamp_display(p);
            pic.pixels[row + wu + x] = clamp_display(q);
            pic.pixels[row + 2 * wu + x] = heat(difference(p, q), top);
        }
    }
    let s = text_scale(w);
    let line = |k: u32| h + 2 * s + k * 11 * s;
    let mut pen = Pen { pic: &mut pic, s };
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
                pen.pic.pixels[y as usize * tw + x as usize] = heat(t * top, top);
            }
        }
    }
    pen.text(2 * w, 3 * w, line(2), "0");
    let max_label = format!("{top:.4}");
    let width_px = text_width(&max_label, s);
    pen.text(
        (3 * w).saturating_sub(2 * s + width_px).max(2 * w),
        3 * w,
        line(2),
        &max_label,
    );
    Ok(pic)
}

fn clamp_display(p: Vec3) -> Vec3 {
    Vec3::new(unit(p.x) as f32, unit(p.y) as f32, unit(p.z) as f32)
}

/// Caption text at scale `s` in the picture.
struct Pen<'a> {
    pic: &'a mut Picture,
    s: u32,
}

impl Pen<'_> {
    /// Draws `text` starting 2 s right of `left`, clipped to `[left, right)` and the picture.
    fn text(&mut self, left: u32, right: u32, top: u32, text: &str) {
        let s = self.s;
        draw_text(
            &mut self.pic.pixels,
            self.pic.width,
            text,
            (i64::from(left + 2 * s), i64::from(top)),
            s,
            TEXT,
            i64::from(left)..i64::from(right),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tests::img;

    #[test]
    fn composite_puts_a_b_and_the_heatmap_side_by_side_over_the_band() {
        let p = img(40, 30, |x, _| Vec3::splat(x as f32 / 40.0));
        let q = img(40, 30, |x, _| Vec3::splat(x as f32 / 40.0 + 0.1));
        let a = ImageRef {
            width: 40,
            height: 30,
            pixels: &p,
        };
        let b = ImageRef { pixels: &q, ..a };
        let m = Metrics::compute(&a, &b).unwrap();
        let pic = composite(&a, &b, ["a", "b"], &m).unwrap();
        assert_eq!((pic.width, pic.height), (120, 30 + band_height(40)));
        assert_eq!(pic.pixels.len(), 120 * (30 + band_height(40)) as usize);
        assert_eq!(pic.pixel(3, 4), p[4 * 40 + 3]);
        assert_eq!(pic.pixel(43, 4), q[4 * 40 + 3]);
        assert_eq!(
            pic.pixel(83, 4),
            heat(difference(p[163], q[163]), m.max_difference)
        );
        // The band: its background, and caption text somewhere in it.
        assert_eq!(pic.pixel(119, pic.height - 1), BAND_BACKGROUND);
        assert!(pic.pixels[30 * 120..].contains(&TEXT));
    }
}
