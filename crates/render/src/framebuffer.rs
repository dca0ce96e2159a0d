//! The framebuffer: the colour image and its depth and normal AOVs.

use glam::Vec3;
use rayon::iter::Either;
use rayon::prelude::*;

use crate::RenderError;

/// A rendered image with its arbitrary-output variables (AOVs).
///
/// The buffers are row-major with `width * height` entries (the AOVs none in a colour-only
/// framebuffer), row 0 at the TOP of the image: pixel `(x, y)` is at index `y * width + x`.
#[derive(Clone, Debug, PartialEq)]
pub struct Framebuffer {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Linear colour, each channel in [0, 1].
    pub color: Vec<Vec3>,
    /// Distance from the eye to the primary hit; 0 where the eye ray missed. Empty in a
    /// colour-only framebuffer ([`Framebuffer::color_only`]).
    pub depth: Vec<f32>,
    /// World-space shading normal at the primary hit; zero where the eye ray missed. Empty
    /// in a colour-only framebuffer.
    pub normal: Vec<Vec3>,
    /// Coverage: the fraction of the pixel's eye rays that hit something, in [0, 1] (what
    /// `--alpha` writes). Empty unless asked for ([`Framebuffer::keep_coverage`]).
    pub coverage: Vec<f32>,
}

/// One row of a framebuffer, as the render loops fill it.
pub(crate) struct RowMut<'a> {
    /// The row's colours.
    pub color: &'a mut [Vec3],
    /// The row's depths and normals; `None` in a colour-only framebuffer.
    pub aovs: Option<(&'a mut [f32], &'a mut [Vec3])>,
    /// The row's coverage, where the framebuffer keeps it.
    pub coverage: Option<&'a mut [f32]>,
}

impl RowMut<'_> {
    /// Stores pixel `x`'s depth and normal, where the framebuffer keeps them.
    #[inline]
    pub fn set_aovs(&mut self, x: usize, depth: f32, normal: Vec3) {
        if let Some((d, n)) = &mut self.aovs {
            (d[x], n[x]) = (depth, normal);
        }
    }
}

impl Framebuffer {
    /// A black framebuffer of `width` x `height` pixels (depth and normal zero).
    ///
    /// Allocation uses `try_reserve_exact`, so an image too large for memory is an error
    /// ([`RenderError::TooLarge`]) rather than an abort. A zero side is
    /// [`RenderError::EmptyImage`].
    pub fn new(width: u32, height: u32) -> Result<Self, RenderError> {
        Self::allocate(width, height, true)
    }

    /// A black framebuffer without the depth and normal AOVs (both buffers empty), for a
    /// render that writes only colour: the renderer then stores 12 bytes per pixel instead
    /// of 28, a visible part of a diffuse render's cost (`docs/performance.md`). Errors as
    /// [`Framebuffer::new`].
    pub fn color_only(width: u32, height: u32) -> Result<Self, RenderError> {
        Self::allocate(width, height, false)
    }

    /// Whether the framebuffer keeps the depth and normal AOVs.
    pub fn has_aovs(&self) -> bool {
        !self.depth.is_empty()
    }

    /// Makes the framebuffer keep coverage too (4 bytes a pixel, zero to start): the render
    /// then counts, per pixel, the eye rays that hit something.
    pub fn keep_coverage(&mut self) -> Result<(), RenderError> {
        let n = self.len();
        self.coverage
            .try_reserve_exact(n.saturating_sub(self.coverage.len()))
            .map_err(|_| RenderError::TooLarge {
                width: self.width,
                height: self.height,
                bytes: 4 * n as u64,
            })?;
        self.coverage.resize(n, 0.0);
        Ok(())
    }

    /// Whether the framebuffer keeps coverage.
    pub fn has_coverage(&self) -> bool {
        !self.coverage.is_empty()
    }

    fn allocate(width: u32, height: u32, aovs: bool) -> Result<Self, RenderError> {
        if width == 0 || height == 0 {
            return Err(RenderError::EmptyImage { width, height });
        }
        let aov_bytes = if aovs {
            std::mem::size_of::<Vec3>() + std::mem::size_of::<f32>()
        } else {
            0
        };
        let per_pixel = (std::mem::size_of::<Vec3>() + aov_bytes) as u64;
        let pixels = u64::from(width) * u64::from(height);
        let too_large = || RenderError::TooLarge {
            width,
            height,
            bytes: pixels.saturating_mul(per_pixel),
        };
        let n = usize::try_from(pixels).map_err(|_| too_large())?;
        let mut color = Vec::new();
        let mut depth = Vec::new();
        let mut normal = Vec::new();
        let aov_n = if aovs { n } else { 0 };
        color.try_reserve_exact(n).map_err(|_| too_large())?;
        depth.try_reserve_exact(aov_n).map_err(|_| too_large())?;
        normal.try_reserve_exact(aov_n).map_err(|_| too_large())?;
        color.resize(n, Vec3::ZERO);
        depth.resize(aov_n, 0.0);
        normal.resize(aov_n, Vec3::ZERO);
        Ok(Framebuffer {
            width,
            height,
            color,
            depth,
            normal,
            coverage: Vec::new(),
        })
    }

    /// Number of pixels, `width * height`.
    pub fn len(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// True if the framebuffer has no pixels (never the case for one made by [`Framebuffer::new`]).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Index of pixel `(x, y)` (row 0 at the top) in the buffers.
    ///
    /// # Panics
    /// If `x >= width` or `y >= height`.
    #[inline]
    pub fn index(&self, x: u32, y: u32) -> usize {
        assert!(
            x < self.width && y < self.height,
            "pixel ({x}, {y}) outside a {}x{} framebuffer",
            self.width,
            self.height
        );
        y as usize * self.width as usize + x as usize
    }

    /// The colour of pixel `(x, y)`, row 0 at the top.
    ///
    /// # Panics
    /// If `x >= width` or `y >= height`.
    #[inline]
    pub fn pixel(&self, x: u32, y: u32) -> Vec3 {
        self.color[self.index(x, y)]
    }

    /// True if the colour buffer holds exactly `width * height` entries and the depth and
    /// normal buffers either as many or, colour-only, none.
    pub fn is_consistent(&self) -> bool {
        let n = self.len();
        let aovs = (self.depth.len(), self.normal.len());
        self.color.len() == n
            && (aovs == (n, n) || aovs == (0, 0))
            && (self.coverage.len() == n || self.coverage.is_empty())
    }

    /// The image's rows in parallel, each with its AOVs and coverage where the framebuffer
    /// keeps them.
    /// Only for a consistent framebuffer ([`Framebuffer::is_consistent`]). Chunks of the
    /// buffers, not a vector of rows: rendering from a `Vec` of rows measured slower in
    /// `whitted bench` (`docs/performance.md`).
    pub(crate) fn par_rows_mut(&mut self) -> impl IndexedParallelIterator<Item = RowMut<'_>> {
        let (w, h) = (self.width as usize, self.height as usize);
        let aovs = if self.depth.is_empty() {
            Either::Left((0..h).into_par_iter().map(|_| None))
        } else {
            Either::Right(
                self.depth
                    .par_chunks_mut(w)
                    .zip(self.normal.par_chunks_mut(w))
                    .map(Some),
            )
        };
        let coverage = if self.coverage.is_empty() {
            Either::Left((0..h).into_par_iter().map(|_| None))
        } else {
            Either::Right(self.coverage.par_chunks_mut(w).map(Some))
        };
        self.color
            .par_chunks_mut(w)
            .zip(aovs)
            .zip(coverage)
            .map(|((color, aovs), coverage)| RowMut {
                color,
                aovs,
                coverage,
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn new_is_zeroed_and_sized() {
        let fb = Framebuffer::new(3, 2).unwrap();
        assert_eq!((fb.color.len(), fb.depth.len(), fb.normal.len()), (6, 6, 6));
        assert!(fb.color.iter().all(|c| *c == Vec3::ZERO));
        assert!(fb.is_consistent());
    }

    #[test]
    fn color_only_has_no_aovs_and_is_consistent() {
        let mut fb = Framebuffer::color_only(3, 2).unwrap();
        assert_eq!((fb.color.len(), fb.depth.len(), fb.normal.len()), (6, 0, 0));
        assert!(fb.is_consistent() && !fb.has_aovs());
        // Half an AOV pair is not.
        fb.depth.resize(6, 0.0);
        assert!(!fb.is_consistent());
    }

    #[test]
    fn pixel_is_row_major_top_row_first() {
        let mut fb = Framebuffer::new(3, 2).unwrap();
        fb.color[4] = Vec3::new(1.0, 2.0, 3.0); // index 4 = row 1, column 1
        assert_eq!(fb.pixel(1, 1), Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(fb.pixel(1, 0), Vec3::ZERO);
    }

    #[test]
    #[should_panic]
    fn pixel_out_of_range_panics() {
        Framebuffer::new(2, 2).unwrap().pixel(2, 0);
    }

    #[test]
    fn zero_size_is_an_error() {
        assert!(matches!(
            Framebuffer::new(0, 5),
            Err(RenderError::EmptyImage { .. })
        ));
    }

    #[test]
    fn huge_size_is_an_error_not_an_abort() {
        match Framebuffer::new(u32::MAX, u32::MAX) {
            Err(RenderError::TooLarge { bytes, .. }) => {
                assert_eq!(bytes, u64::MAX); // (2^32-1)^2 * 28 overflows u64
            }
            other => panic!("expected TooLarge, got {other:?}"),
        }
    }
}
