//! Mean SSIM a row at a time: the 'valid' window positions of an image are finished as soon as
//! the window's last row arrives, so only `side` rows of the five filtered planes are kept.
//! The sums are taken in the order of the whole-image separable filter (rows, then columns,
//! positions in row-major order), so the result does not depend on streaming.

use glam::Vec3;

use crate::unit;

const C1: f64 = 0.01 * 0.01; // (K1 L)^2, L = 1
const C2: f64 = 0.03 * 0.03; // (K2 L)^2

/// Rec. 709 luminance of clamped display values.
fn luminance(p: Vec3) -> f64 {
    0.2126 * unit(p.x) + 0.7152 * unit(p.y) + 0.0722 * unit(p.z)
}

/// The 1-D factor of the separable Gaussian window: `side` taps, sigma 1.5, summing to 1.
pub(crate) fn gaussian_taps(side: usize) -> Vec<f64> {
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

/// The running mean SSIM of two images fed row by row, top to bottom.
pub(crate) struct Stream {
    taps: Vec<f64>,
    /// Window positions per row, `width - side + 1`.
    ow: usize,
    /// The last `side` rows filtered along x: x, y, x^2, y^2, xy; row r in slot r % side.
    ring: Vec<[f64; 5]>,
    lx: Vec<f64>,
    ly: Vec<f64>,
    rows: usize,
    total: f64,
    positions: usize,
}

impl Stream {
    /// A stream for `width` x `height` images (both at least 1); narrower or lower than 11
    /// pixels, the window is square of side `min(width, height)` (crate docs).
    pub(crate) fn new(width: usize, height: usize) -> Stream {
        let side = 11.min(width).min(height).max(1);
        let ow = width + 1 - side;
        Stream {
            taps: gaussian_taps(side),
            ow,
            ring: vec![[0.0; 5]; side * ow],
            lx: vec![0.0; width],
            ly: vec![0.0; width],
            rows: 0,
            total: 0.0,
            positions: 0,
        }
    }

    /// Takes the next row of each image.
    pub(crate) fn push(&mut self, a: &[Vec3], b: &[Vec3]) {
        let side = self.taps.len();
        for (l, &p) in self.lx.iter_mut().zip(a) {
            *l = luminance(p);
        }
        for (l, &p) in self.ly.iter_mut().zip(b) {
            *l = luminance(p);
        }
        let slot = self.rows % side;
        let filtered = &mut self.ring[slot * self.ow..(slot + 1) * self.ow];
        for (c, out) in filtered.iter_mut().enumerate() {
            let mut acc = [0.0f64; 5];
            for (k, t) in self.taps.iter().enumerate() {
                let (u, v) = (self.lx[c + k], self.ly[c + k]);
                acc[0] += t * u;
                acc[1] += t * v;
                acc[2] += t * u * u;
                acc[3] += t * v * v;
                acc[4] += t * u * v;
            }
            *out = acc;
        }
        self.rows += 1;
        if self.rows < side {
            return;
        }
        // The window whose top row is `first` is complete.
        let first = self.rows - side;
        for c in 0..self.ow {
            let mut m = [0.0f64; 5];
            for (k, t) in self.taps.iter().enumerate() {
                let s = &self.ring[((first + k) % side) * self.ow + c];
                for j in 0..5 {
                    m[j] += t * s[j];
                }
            }
            let (mx, my) = (m[0], m[1]);
            let (vx, vy, cxy) = (m[2] - mx * mx, m[3] - my * my, m[4] - mx * my);
            self.total += ((2.0 * mx * my + C1) * (2.0 * cxy + C2))
                / ((mx * mx + my * my + C1) * (vx + vy + C2));
        }
        self.positions += self.ow;
    }

    /// The mean over every complete window position.
    pub(crate) fn mean(&self) -> f64 {
        self.total / self.positions.max(1) as f64
    }
}
