//! The error types of this crate.

use std::path::PathBuf;

/// Why a render could not produce a framebuffer.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The cancel flag was raised before every row was traced.
    #[error("render cancelled")]
    Cancelled,
    /// The image has a zero width or height.
    #[error("invalid image size {width}x{height}: both sides must be at least 1")]
    EmptyImage {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
    },
    /// The framebuffer's size overflows or its memory could not be allocated.
    #[error(
        "image {width}x{height} is too large: cannot allocate {bytes} bytes for its framebuffer"
    )]
    TooLarge {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
        /// Bytes the framebuffer would need (saturated at `u64::MAX` on overflow).
        bytes: u64,
    },
    /// A framebuffer given to render into has buffers of different lengths than its size.
    #[error("framebuffer {width}x{height} has buffers of the wrong length")]
    BadFramebuffer {
        /// Its width.
        width: u32,
        /// Its height.
        height: u32,
    },
    /// Zero samples per pixel were requested.
    #[error("samples per pixel must be at least 1")]
    NoSamples,
    /// The local thread pool could not be built.
    #[error("cannot build a thread pool of {threads} threads: {source}")]
    ThreadPool {
        /// Requested thread count.
        threads: usize,
        /// rayon's error.
        #[source]
        source: rayon::ThreadPoolBuildError,
    },
}

/// Why an image file could not be written or read. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The path has no extension, so the format is unknown.
    #[error("{}: no file extension; supported image formats: {}", path.display(), crate::output::SUPPORTED)]
    NoExtension {
        /// The file.
        path: PathBuf,
    },
    /// The extension names no supported format.
    #[error("{}: unsupported image extension '.{extension}'; supported image formats: {}", path.display(), crate::output::SUPPORTED)]
    UnknownFormat {
        /// The file.
        path: PathBuf,
        /// The extension as given.
        extension: String,
    },
    /// An AOV was asked for in an 8-bit format.
    #[error("{}: the {aov} AOV can only be written as .pfm or .exr (floating point), not .{format}", path.display())]
    AovFormat {
        /// The file.
        path: PathBuf,
        /// The AOV's name.
        aov: &'static str,
        /// The format's extension.
        format: &'static str,
    },
    /// An 8-bit image was asked for in a float format, or with alpha in a format without it.
    #[error("{}: {what} cannot be written as .{format}", path.display())]
    EightBitFormat {
        /// The file.
        path: PathBuf,
        /// What was to be written ("an 8-bit image", "an image with alpha").
        what: &'static str,
        /// The format's extension.
        format: &'static str,
    },
    /// An AOV was asked of a colour-only framebuffer ([`crate::Framebuffer::color_only`]).
    #[error("{}: the {aov} AOV was not kept by this render (a colour-only framebuffer)", path.display())]
    NoAovs {
        /// The file.
        path: PathBuf,
        /// The AOV's name.
        aov: &'static str,
    },
    /// The framebuffer's buffers do not match its width and height.
    #[error("{}: framebuffer {width}x{height} has inconsistent buffer lengths", path.display())]
    BadFramebuffer {
        /// The file.
        path: PathBuf,
        /// Width.
        width: u32,
        /// Height.
        height: u32,
    },
    /// An I/O error.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The `image` crate failed to encode or decode.
    #[error("{}: {source}", path.display())]
    Image {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: image::ImageError,
    },
    /// A file read back is not a well-formed image of its format.
    #[error("{}: malformed image: {reason}", path.display())]
    Malformed {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}
