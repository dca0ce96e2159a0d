//! The shading half of whitted: the OpenGL fixed-function reflection model, the flat, Gouraud
//! and Phong shading modes, shadow rays, and Whitted's recursion (reflection, refraction,
//! Fresnel, adaptive depth).
//!
//! [`Tracer`] owns the scene's BVH (from `whitted-accel`) and answers one question: what colour
//! does this eye ray see? [`reflection::evaluate`] is the model itself, pure arithmetic, usable
//! on its own.
//!
//! ```
//! use whitted_shade::{RayStats, Tracer};
//! use whitted_accel::{BuildOptions, Ray};
//!
//! let scene = whitted_scene::default_scene();
//! let valid = scene.clone().validate().unwrap();
//! let tracer = Tracer::new(&valid, &BuildOptions::default()).unwrap();
//! let mut stats = RayStats::default();
//! let eye = scene.camera.eye;
//! let sample = tracer.trace_primary(&Ray::new(eye, -eye.normalize(), 0.0, f32::INFINITY), &mut stats);
//! assert!(sample.depth > 0.0 && sample.color.max_element() <= 1.0);
//! assert_eq!(stats.eye_hits, 1);
//! ```

mod lanes;
pub mod light;
pub mod offset;
pub mod optics;
pub mod reflection;
mod stats;
pub mod texture;
mod tracer;

pub use stats::RayStats;

/// The most reflection and refraction rays one eye ray's tree may cast (its per-sample ray
/// budget): depth alone bounds a tree that branches (glass reflects and refracts) only at
/// 2^depth rays. Trees within it are traced whole; past it the rays not cast are counted in
/// [`RayStats::budget_cut`].
pub const MAX_TREE_RAYS: u32 = 1024;
pub use tracer::{
    accel_builder, AccelCache, Query, RayKind, RayLog, Sample, Tracer, INSTANCE_MIN_TRIANGLES,
};

/// Why a scene cannot be traced.
#[derive(Debug, thiserror::Error)]
pub enum ShadeError {
    /// An object's geometry was rejected by the BVH builder.
    #[error("object {object}: {source}")]
    Geometry {
        /// Index of the object in the scene.
        object: usize,
        /// What was wrong.
        #[source]
        source: whitted_accel::AccelError,
    },
}
