//! Camera rays, the parallel pixel loop, the framebuffer and image files for whitted.
//!
//! * [`camera`]: [`CameraRays`], eye rays of the `gluLookAt` + `gluPerspective` pinhole.
//! * [`sampling`]: where a pixel's samples fall.
//! * [`adaptive`]: Whitted's adaptive supersampling (corner rays, squares split by contrast).
//! * [`render()`]: traces every pixel in parallel (rayon) into a [`Framebuffer`], bit-identical
//!   for any thread count, with progress and cancellation; [`render_into`] reuses a
//!   framebuffer across frames.
//! * [`framebuffer`]: the colour image plus depth and normal AOVs.
//! * [`setup`]: the front door every subcommand takes, from a loaded scene and overrides to
//!   the tracer, camera rays and render options.
//! * [`output`]: atomic PNG / PPM / PFM / EXR writing, and reading images back.
//! * [`window`]: pixel windows and the tile split, for rendering part of an image.
//!
//! # Example
//!
//! Write a 2x2 framebuffer as a PFM and read it back:
//!
//! ```
//! use glam::Vec3;
//! use whitted_render::{output, Framebuffer};
//! use whitted_scene::Encoding;
//!
//! let dir = tempfile::tempdir().unwrap();
//! let path = dir.path().join("tiny.pfm");
//! let mut fb = Framebuffer::new(2, 2).unwrap();
//! fb.color[0] = Vec3::new(1.0, 0.0, 0.0); // top-left
//! fb.color[3] = Vec3::new(0.0, 0.25, 1.0); // bottom-right
//! output::write_color(&path, &fb, Encoding::Linear).unwrap();
//!
//! let (w, h, pixels) = output::read_image(&path).unwrap();
//! assert_eq!((w, h), (2, 2));
//! assert_eq!(pixels, fb.color);
//! ```

#![warn(missing_docs)]

pub mod adaptive;
pub mod camera;
mod error;
pub mod framebuffer;
pub mod output;
mod render;
pub mod sampling;
pub mod setup;
pub mod window;

pub use camera::CameraRays;
pub use error::{OutputError, RenderError};
pub use framebuffer::Framebuffer;
pub use output::{Aov, ImageFormat};
pub use render::{render, render_into, RenderOptions};
pub use setup::{open, prepare, Prepared, SetupError};
pub use window::{Window, WindowError};
