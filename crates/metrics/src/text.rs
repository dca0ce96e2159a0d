//! Text in pictures without a font file: the public-domain 8x8 bitmap font of the `font8x8`
//! crate (ASCII; any other character is drawn as `?`), each font pixel drawn as a
//! `scale` x `scale` square. Both the comparison picture's captions and the labels of
//! `whitted bench error`'s PNG plot are drawn here.

use std::ops::Range;

use font8x8::UnicodeFonts;
use glam::Vec3;

/// The side of one glyph, in font pixels.
pub const GLYPH_SIDE: u32 = 8;

/// The width in pixels of `text` drawn at `scale`: 8 `scale` per character.
pub fn text_width(text: &str, scale: u32) -> u32 {
    let chars = u32::try_from(text.chars().count()).unwrap_or(u32::MAX);
    chars.saturating_mul(GLYPH_SIDE * scale.max(1))
}

/// The glyph of `ch`: 8 rows, bit 0 the leftmost pixel; `?` for a character the font lacks.
fn glyph(ch: char) -> [u8; 8] {
    font8x8::BASIC_FONTS
        .get(ch)
        .or_else(|| font8x8::BASIC_FONTS.get('?'))
        .unwrap_or([0; 8])
}

/// Draws `text` in `color` into `pixels`, a row-major image `width` pixels wide (row 0 at
/// the top), with the top-left corner of its first glyph at `(x, y)` and each font pixel a
/// `scale` x `scale` square (a scale of 0 draws as 1). Only the font's set pixels are
/// written; everything is clipped to the image and to the columns `columns`.
pub fn draw_text(
    pixels: &mut [Vec3],
    width: u32,
    text: &str,
    (x, y): (i64, i64),
    scale: u32,
    color: Vec3,
    columns: Range<i64>,
) {
    if width == 0 {
        return;
    }
    let s = i64::from(scale.max(1));
    let w = i64::from(width);
    let h = (pixels.len() / width as usize) as i64;
    let (left, right) = (columns.start.max(0), columns.end.min(w));
    let side = i64::from(GLYPH_SIDE);
    for (k, ch) in text.chars().enumerate() {
        let x0 = x + k as i64 * side * s;
        if x0 >= right {
            break;
        }
        for (row, bits) in glyph(ch).iter().enumerate() {
            for col in 0..side {
                if bits >> col & 1 == 0 {
                    continue;
                }
                for dy in 0..s {
                    let py = y + row as i64 * s + dy;
                    if !(0..h).contains(&py) {
                        continue;
                    }
                    for dx in 0..s {
                        let px = x0 + col * s + dx;
                        if (left..right).contains(&px) {
                            pixels[(py * w + px) as usize] = color;
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pixels `draw_text` sets, as a picture of `#` and `.`.
    fn drawn(width: u32, height: u32, text: &str, at: (i64, i64), scale: u32) -> Vec<String> {
        let mut px = vec![Vec3::ZERO; (width * height) as usize];
        draw_text(
            &mut px,
            width,
            text,
            at,
            scale,
            Vec3::ONE,
            0..i64::from(width),
        );
        px.chunks(width as usize)
            .map(|row| {
                row.iter()
                    .map(|p| if p.x > 0.0 { '#' } else { '.' })
                    .collect()
            })
            .collect()
    }

    #[test]
    fn glyph_bit_zero_is_the_leftmost_pixel() {
        // font8x8's 'I': rows 0x1E, 0x0C x5, 0x1E, 0x00.
        let rows = drawn(8, 8, "I", (0, 0), 1);
        assert_eq!(rows[0], ".####...");
        assert_eq!(rows[1], "..##....");
        assert_eq!(rows[7], "........");
    }

    #[test]
    fn scale_repeats_each_font_pixel_in_a_square() {
        let one = drawn(8, 8, "I", (0, 0), 1);
        let two = drawn(16, 16, "I", (0, 0), 2);
        for (y, row) in two.iter().enumerate() {
            let expect: String = one[y / 2].chars().flat_map(|c| [c, c]).collect();
            assert_eq!(row, &expect, "row {y}");
        }
    }

    #[test]
    fn text_is_clipped_to_the_image_and_the_columns() {
        // Off every edge: nothing panics, and only pixels inside are set.
        for at in [(-5, -5), (6, 6), (-100, 0), (0, 100)] {
            drawn(8, 8, "WW", at, 3);
        }
        let mut px = vec![Vec3::ZERO; 64];
        draw_text(&mut px, 32, "HH", (0, 0), 1, Vec3::ONE, 3..10);
        for (i, p) in px.iter().enumerate() {
            let x = (i % 32) as i64;
            assert!(
                p.x == 0.0 || (3..10).contains(&x),
                "pixel {i} outside the columns"
            );
        }
        assert!(px.iter().any(|p| p.x > 0.0));
    }

    #[test]
    fn characters_outside_the_font_are_question_marks() {
        assert_eq!(
            drawn(8, 8, "\u{2603}", (0, 0), 1),
            drawn(8, 8, "?", (0, 0), 1)
        );
        assert_eq!(text_width("a\u{2603}c", 2), 48);
    }
}
