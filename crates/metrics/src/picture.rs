//! The side-by-side picture: A, B and their difference heatmap over a caption band (the
//! crate docs describe it).

use glam::Vec3;

use crate::text::{draw_text, text_width};
use crate::{check_pair, difference, unit, CompareError, ImageRef, Metrics};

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

/// The side-by-side picture made a row at a time, so a picture of large images can be
/// written as it is made: A, B and the heatmap of their difference, each `width` x
/// `height`, over a caption band of [`band_height`] with the labels, the metrics and the
/// colour scale (crate docs).
pub struct Composite<'a> {
    a: ImageRef<'a>,
    b: ImageRef<'a>,
    /// The heatmap's top, [`heat_scale`].
    top: f64,
    /// The caption lines: where each starts (x, y in picture pixels), its right clip, its text.
    captions: Vec<(u32, u32, u32, String)>,
    /// Text scale.
    s: u32,
    width: u32,
    height: u32,
}

impl<'a> Composite<'a> {
    /// The picture of `a` and `b`; `labels` name them, `metrics` are theirs.
    pub fn new(
        a: &ImageRef<'a>,
        b: &ImageRef<'a>,
        labels: [&str; 2],
        metrics: &Metrics,
    ) -> Result<Composite<'a>, CompareError> {
        check_pair(a, b)?;
        let (w, h) = (a.width, a.height);
        let too_large = CompareError::PictureTooLarge {
            width: w,
            height: h,
        };
        let (Some(width), Some(height)) = (w.checked_mul(3), h.checked_add(band_height(w))) else {
            return Err(too_large);
        };
        let s = text_scale(w);
        let line = |k: u32| h + 2 * s + k * 11 * s;
        let psnr = if metrics.psnr_db.is_finite() {
            format!("{:.2} dB", metrics.psnr_db)
        } else {
            "inf".to_string()
        };
        let top = heat_scale(metrics);
        let max_label = format!("{top:.4}");
        let max_left = (3 * w)
            .saturating_sub(2 * s + text_width(&max_label, s))
            .max(2 * w);
        let captions = vec![
            (0, w, line(0), format!("A: {}", labels[0])),
            (w, 2 * w, line(0), format!("B: {}", labels[1])),
            (2 * w, 3 * w, line(0), "difference max|A-B|".to_string()),
            (
                0,
                w,
                line(1),
                format!("RMSE {:.5}  PSNR {psnr}", metrics.rmse),
            ),
            (
                0,
                w,
                line(2),
                format!("SSIM {:.5}  FLIP {:.5}", metrics.ssim, metrics.flip),
            ),
            (
                w,
                2 * w,
                line(1),
                format!(">1/255: {:.2}% of pixels", 100.0 * metrics.fraction_above_1),
            ),
            (
                w,
                2 * w,
                line(2),
                format!(">8/255: {:.2}% of pixels", 100.0 * metrics.fraction_above_8),
            ),
            (2 * w, 3 * w, line(2), "0".to_string()),
            (max_left, 3 * w, line(2), max_label),
        ];
        Ok(Composite {
            a: *a,
            b: *b,
            top,
            captions,
            s,
            width,
            height,
        })
    }

    /// The picture's width: three panels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// The picture's height: the panels and the band.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Row `y` (0 at the top) into `out`, [`Composite::width`] display values.
    ///
    /// # Panics
    /// If `y >= height` or `out` has another length.
    pub fn row(&self, y: u32, out: &mut [Vec3]) {
        assert!(
            y < self.height && out.len() == self.width as usize,
            "row {y} outside"
        );
        let (w, h, s) = (self.a.width, self.a.height, self.s);
        let wu = w as usize;
        if y < h {
            let (panels, heatmap) = out.split_at_mut(2 * wu);
            let (pa, pb) = panels.split_at_mut(wu);
            self.a.row(y, 0, pa);
            self.b.row(y, 0, pb);
            for ((p, q), d) in pa.iter_mut().zip(pb.iter_mut()).zip(heatmap) {
                *d = heat(difference(*p, *q), self.top);
                *p = clamp_display(*p);
                *q = clamp_display(*q);
            }
            return;
        }
        out.fill(BAND_BACKGROUND);
        // The scale bar: 8 s high on caption line 1, from 2 s inside the heatmap panel's left
        // edge to 2 s inside its right edge.
        let bar_top = h + 2 * s + 11 * s;
        let (x0, x1) = (2 * w + 2 * s, (3 * w).saturating_sub(2 * s));
        if x1 > x0 + 1 && (bar_top..bar_top + 8 * s).contains(&y) {
            for x in x0..x1 {
                let t = f64::from(x - x0) / f64::from(x1 - 1 - x0);
                out[x as usize] = heat(t * self.top, self.top);
            }
        }
        // Each caption clipped to this one row.
        for (left, right, top, text) in &self.captions {
            draw_text(
                out,
                self.width,
                text,
                (i64::from(left + 2 * s), i64::from(*top) - i64::from(y)),
                s,
                TEXT,
                i64::from(*left)..i64::from(*right),
            );
        }
    }
}

fn clamp_display(p: Vec3) -> Vec3 {
    Vec3::new(unit(p.x) as f32, unit(p.y) as f32, unit(p.z) as f32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tests::img;

    #[test]
    fn composite_puts_a_b_and_the_heatmap_side_by_side_over_the_band() {
        let p = img(40, 30, |x, _| Vec3::splat(x as f32 / 40.0));
        let q = img(40, 30, |x, _| Vec3::splat(x as f32 / 40.0 + 0.1));
        let a = ImageRef::float(40, 30, &p);
        let b = ImageRef::float(40, 30, &q);
        let m = Metrics::compute(&a, &b).unwrap();
        let pic = Composite::new(&a, &b, ["a", "b"], &m).unwrap();
        assert_eq!((pic.width(), pic.height()), (120, 30 + band_height(40)));
        let mut pixels = vec![Vec3::ZERO; 120 * pic.height() as usize];
        for (y, row) in pixels.chunks_exact_mut(120).enumerate() {
            pic.row(y as u32, row);
        }
        let pixel = |x: usize, y: usize| pixels[y * 120 + x];
        assert_eq!(pixel(3, 4), p[4 * 40 + 3]);
        assert_eq!(pixel(43, 4), q[4 * 40 + 3]);
        assert_eq!(
            pixel(83, 4),
            heat(difference(p[163], q[163]), m.max_difference)
        );
        // The band: its background, and caption text somewhere in it.
        assert_eq!(pixel(119, pic.height() as usize - 1), BAND_BACKGROUND);
        assert!(pixels[30 * 120..].contains(&TEXT));
    }
}
