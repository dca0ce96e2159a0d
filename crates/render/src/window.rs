//! Pixel windows: the part of an image one render computes (`--crop`, `--tile I/N`).
//!
//! A [`Window`] is a half-open rectangle of pixels `[x0, x1) x [y0, y1)` of a full image,
//! row 0 at the top. A windowed render ([`RenderOptions::window`](crate::RenderOptions::window))
//! fills a framebuffer of the window's size, but makes every eye ray from the pixel's
//! full-image coordinates, so each pixel gets the bits the full render gives it, in every
//! sampling mode (see `docs/tiles.md`).
//!
//! # The tile split
//!
//! [`Window::tile`] splits a `W x H` image into `N` tiles as a grid of `rows x cols = N`
//! rectangles. Of the factor pairs of `N` with `rows <= H` and `cols <= W`, the grid is the one
//! whose tiles are closest to square (the ratio `max(a, b) / min(a, b)` of `a = W rows` and
//! `b = H cols`, compared exactly in integers), more rows winning a tie. Row band `r` spans
//! `[floor(r H / rows), floor((r + 1) H / rows))`, column band `c` likewise over `W`, so the
//! remainders are spread over the bands. Tiles are numbered from 0, row-major: tile `i` is
//! row band `i / cols`, column band `i % cols`.

use std::fmt;

/// The most tiles an image is split into.
pub const MAX_TILES: u32 = 4096;

/// A half-open rectangle of pixels `[x0, x1) x [y0, y1)`, row 0 at the top, never empty.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Window {
    /// The first column.
    pub x0: u32,
    /// The first row.
    pub y0: u32,
    /// One past the last column.
    pub x1: u32,
    /// One past the last row.
    pub y1: u32,
}

/// Why a window or a tile does not fit an image.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum WindowError {
    /// The window is empty or reaches outside the image.
    #[error("{window} is not a non-empty window inside the {width}x{height} image (X0 < X1 <= {width}, Y0 < Y1 <= {height})")]
    Outside {
        /// The window asked for.
        window: Window,
        /// The image's width.
        width: u32,
        /// The image's height.
        height: u32,
    },
    /// The tile count is 0 or above [`MAX_TILES`].
    #[error("{count} tiles: the count must be 1 to {MAX_TILES}")]
    Count {
        /// The count asked for.
        count: u32,
    },
    /// The tile index is not below the count.
    #[error("tile {index} of {count}: tiles are numbered 0 to {}", count - 1)]
    Index {
        /// The index asked for.
        index: u32,
        /// The count.
        count: u32,
    },
    /// No grid of `count` tiles has a pixel in every tile.
    #[error("{count} tiles do not fit a {width}x{height} image (every tile needs a pixel)")]
    TooMany {
        /// The count asked for.
        count: u32,
        /// The image's width.
        width: u32,
        /// The image's height.
        height: u32,
    },
}

impl fmt::Display for Window {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({}..{}, {}..{})", self.x0, self.x1, self.y0, self.y1)
    }
}

impl Window {
    /// The whole of a `width` x `height` image.
    pub fn full(width: u32, height: u32) -> Window {
        Window {
            x0: 0,
            y0: 0,
            x1: width,
            y1: height,
        }
    }

    /// The window `[x0, x1) x [y0, y1)`, checked to be non-empty and inside a `width` x
    /// `height` image.
    pub fn new([x0, y0, x1, y1]: [u32; 4], width: u32, height: u32) -> Result<Window, WindowError> {
        let window = Window { x0, y0, x1, y1 };
        if x0 < x1 && x1 <= width && y0 < y1 && y1 <= height {
            Ok(window)
        } else {
            Err(WindowError::Outside {
                window,
                width,
                height,
            })
        }
    }

    /// The grid `(rows, cols)` of `count` tiles over a `width` x `height` image (module docs).
    pub fn grid(count: u32, width: u32, height: u32) -> Result<(u32, u32), WindowError> {
        if count == 0 || count > MAX_TILES {
            return Err(WindowError::Count { count });
        }
        let mut best: Option<(u32, u32, u128, u128)> = None;
        for rows in (1..=count).filter(|r| count / r * r == count) {
            let cols = count / rows;
            if rows > height || cols > width {
                continue;
            }
            // Tile aspect (W / cols) / (H / rows) = a / b; badness max / min, as a fraction.
            let a = u128::from(width) * u128::from(rows);
            let b = u128::from(height) * u128::from(cols);
            let (num, den) = (a.max(b), a.min(b));
            // Better when num / den <= best_num / best_den: more rows win a tie, as later
            // candidates have more rows.
            if best.is_none_or(|(_, _, bn, bd)| num * bd <= bn * den) {
                best = Some((rows, cols, num, den));
            }
        }
        best.map(|(rows, cols, _, _)| (rows, cols))
            .ok_or(WindowError::TooMany {
                count,
                width,
                height,
            })
    }

    /// Tile `index` (from 0) of `count` over a `width` x `height` image (module docs).
    pub fn tile(index: u32, count: u32, width: u32, height: u32) -> Result<Window, WindowError> {
        let (rows, cols) = Window::grid(count, width, height)?;
        if index >= count {
            return Err(WindowError::Index { index, count });
        }
        let band =
            |i: u32, n: u32, size: u32| (u64::from(i) * u64::from(size) / u64::from(n)) as u32;
        let (r, c) = (index / cols, index % cols);
        Ok(Window {
            x0: band(c, cols, width),
            x1: band(c + 1, cols, width),
            y0: band(r, rows, height),
            y1: band(r + 1, rows, height),
        })
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.x1 - self.x0
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.y1 - self.y0
    }

    /// Whether the window is the whole `width` x `height` image.
    pub fn is_full(&self, width: u32, height: u32) -> bool {
        *self == Window::full(width, height)
    }

    /// Whether the two windows share a pixel.
    pub fn overlaps(&self, other: &Window) -> bool {
        self.x0 < other.x1 && other.x0 < self.x1 && self.y0 < other.y1 && other.y0 < self.y1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiles_cover_the_image_exactly_once() {
        for (w, h) in [(1, 1), (7, 5), (64, 48), (100, 1), (1, 100), (513, 257)] {
            for count in [1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 64, 100] {
                let Ok((rows, cols)) = Window::grid(count, w, h) else {
                    assert!(
                        count > w * h || count > w.max(h),
                        "{count} tiles over {w}x{h}"
                    );
                    continue;
                };
                assert_eq!(rows * cols, count);
                let mut seen = vec![0u32; (w * h) as usize];
                for i in 0..count {
                    let t = Window::tile(i, count, w, h).unwrap();
                    assert!(
                        t.width() > 0 && t.height() > 0,
                        "{t} of {count} over {w}x{h}"
                    );
                    for y in t.y0..t.y1 {
                        for x in t.x0..t.x1 {
                            seen[(y * w + x) as usize] += 1;
                        }
                    }
                }
                assert!(seen.iter().all(|&n| n == 1), "{count} tiles over {w}x{h}");
            }
        }
    }

    #[test]
    fn the_grid_is_near_square() {
        assert_eq!(Window::grid(16, 512, 512), Ok((4, 4)));
        assert_eq!(Window::grid(4, 640, 480), Ok((2, 2)));
        assert_eq!(Window::grid(2, 512, 512), Ok((2, 1)));
        assert_eq!(Window::grid(2, 1000, 100), Ok((1, 2)));
        assert_eq!(Window::grid(7, 64, 48), Ok((1, 7)));
        assert_eq!(Window::grid(8, 800, 400), Ok((2, 4)));
    }

    #[test]
    fn bad_tiles_and_windows_are_errors() {
        assert_eq!(Window::grid(0, 5, 5), Err(WindowError::Count { count: 0 }));
        assert!(Window::grid(MAX_TILES + 1, 5, 5).is_err());
        assert!(Window::tile(4, 4, 5, 5).is_err());
        assert!(Window::grid(7, 5, 5).is_err());
        assert!(Window::new([0, 0, 0, 1], 5, 5).is_err());
        assert!(Window::new([0, 0, 6, 1], 5, 5).is_err());
        assert!(Window::new([0, 0, 5, 5], 5, 5).unwrap().is_full(5, 5));
        let a = Window::new([0, 0, 3, 3], 5, 5).unwrap();
        let b = Window::new([2, 2, 5, 5], 5, 5).unwrap();
        let c = Window::new([3, 0, 5, 3], 5, 5).unwrap();
        assert!(a.overlaps(&b) && !a.overlaps(&c));
    }
}
