//! The random numbers of every test and bench: `fastrand`'s generator (wyrand) behind the few
//! draws they need. Each caller seeds it with a fixed number, so every run sees the same
//! inputs (the streams are pinned by Cargo.lock's fastrand).
//!
//! The one copy: `tests/common/mod.rs` re-exports it, and the files that do not take all of
//! `common` (`tests/fuzz_loaders.rs`, `benches/common`, `crates/accel`'s unit and integration
//! tests) include this file by `#[path]`.
#![allow(dead_code)]

use glam::Vec3;

/// A seeded generator.
pub struct Rng(fastrand::Rng);

impl Rng {
    /// The generator of stream `seed`.
    pub fn new(seed: u64) -> Rng {
        Rng(fastrand::Rng::with_seed(seed))
    }

    /// 64 random bits.
    pub fn u64(&mut self) -> u64 {
        self.0.u64(..)
    }

    /// Uniform in `0..n`; 0 when `n` is 0.
    pub fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            self.0.usize(..n)
        }
    }

    /// Uniform in `lo..=hi`.
    pub fn int(&mut self, lo: i32, hi: i32) -> i32 {
        self.0.i32(lo..=hi)
    }

    /// True with probability `p`.
    pub fn chance(&mut self, p: f32) -> bool {
        self.f32() < p
    }

    /// One of `items`, uniformly.
    ///
    /// # Panics
    /// If `items` is empty.
    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.0.usize(..items.len())]
    }

    /// Uniform in [0, 1).
    pub fn f32(&mut self) -> f32 {
        self.0.f32()
    }

    /// Uniform in [0, 1), with 53 random bits.
    pub fn f64(&mut self) -> f64 {
        self.0.f64()
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.f32()
    }

    /// Each coordinate uniform in [lo, hi).
    pub fn vec3(&mut self, lo: f32, hi: f32) -> Vec3 {
        Vec3::new(self.range(lo, hi), self.range(lo, hi), self.range(lo, hi))
    }

    /// Uniform on the unit sphere (rejection sampling in the cube).
    pub fn unit(&mut self) -> Vec3 {
        loop {
            let v = self.vec3(-1.0, 1.0);
            let l = v.length_squared();
            if l > 1e-2 && l <= 1.0 {
                return v / l.sqrt();
            }
        }
    }
}
