//! Image files: writing the framebuffer's colour and AOVs, and reading images back.
//!
//! | format | extension | colour                          | AOVs | written by      |
//! |--------|-----------|---------------------------------|------|-----------------|
//! | PNG    | `.png`    | 8-bit RGB, linear or sRGB       | no   | `png` crate     |
//! | PPM    | `.ppm`    | 8-bit RGB (binary `P6`)         | no   | by hand         |
//! | PFM    | `.pfm`    | 32-bit float RGB (`PF`), linear | yes  | by hand         |
//! | EXR    | `.exr`    | 32-bit float RGB, linear        | yes  | `exr` crate     |
//! | JPEG   | `.jpg`    | 8-bit RGB, quality 95           | no   | `image` crate   |
//!
//! PNG and PPM are encoded a row at a time ([`write_8bit_rows`]) and EXR a block at a time,
//! so writing adds no image-sized buffer; JPEG's encoder takes the whole 8-bit image.
//!
//! **8-bit encoding.** Each channel is clamped to [0, 1]; with [`Encoding::Srgb`] the sRGB
//! OETF of IEC 61966-2-1 is applied (`12.92 v` up to 0.0031308, `1.055 v^(1/2.4) - 0.055`
//! above); the result is `round(v * 255)`, halves rounding up. The arithmetic is done in
//! `f64`. NaN is written as 0 (defence in depth: a debug build asserts every value is finite).
//!
//! **Float formats** are always linear: the encoding only concerns 8-bit files. Non-finite
//! values are written as 0 (again with a debug assertion).
//!
//! **PFM** is written by hand since the `image` crate has no PFM encoder: the header
//! `PF\n<width> <height>\n-1.0\n` (`Pf` for the one-channel depth AOV), then little-endian
//! `f32` samples with rows from the BOTTOM of the image to the top, as the format defines.
//!
//! **AOVs.** Depth is the eye-to-hit distance, 0 on a miss: in PFM it is one channel (`Pf`);
//! in EXR it is grey RGB (the same value in R, G and B). The normal is written raw (signed
//! x, y, z in R, G, B, zero on a miss), not remapped to [0, 1]. AOVs need a float format:
//! asking for one in PNG or PPM is [`OutputError::AovFormat`].
//!
//! **Atomicity.** Every image is written to a temporary file (`.whitted-*.tmp`) in the target's
//! directory, flushed and synced, then renamed over the target. A failed write therefore never
//! leaves a truncated image, never alters an existing file and leaves no temporary file behind.
//! Format checks happen before any file is created. On Unix the new file gets mode 0644.
//! [`write_bytes_atomic`] writes any other file (JSON, CSV, SVG) the same way.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::Path;
use std::str::FromStr;

use glam::Vec3;
use image::{ImageEncoder, ImageReader};
use whitted_scene::Encoding;

use crate::{Framebuffer, OutputError, Window};

/// The supported extensions, for error messages.
pub const SUPPORTED: &str = ".png, .jpg, .ppm, .pfm, .exr";

/// The JPEG quality whitted writes (of 100): visually lossless for renders, still lossy.
pub const JPEG_QUALITY: u8 = 95;

/// An image file format, chosen by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ImageFormat {
    /// PNG, 8-bit RGB.
    Png,
    /// Binary PPM (`P6`), 8-bit RGB.
    Ppm,
    /// JPEG (`.jpg`, `.jpeg`), 8-bit RGB at quality [`JPEG_QUALITY`]: lossy, for previews.
    Jpeg,
    /// Portable float map, 32-bit float.
    Pfm,
    /// OpenEXR, 32-bit float.
    Exr,
}

impl ImageFormat {
    /// The format named by `path`'s extension, case-insensitively (`.png`, `.ppm`, `.pfm`,
    /// `.exr`). Anything else is an error naming the extension and the supported list.
    pub fn from_path(path: &Path) -> Result<Self, OutputError> {
        let Some(ext) = path.extension() else {
            return Err(OutputError::NoExtension {
                path: path.to_path_buf(),
            });
        };
        let ext = ext.to_string_lossy();
        match ext.to_ascii_lowercase().as_str() {
            "png" => Ok(ImageFormat::Png),
            "ppm" => Ok(ImageFormat::Ppm),
            "jpg" | "jpeg" => Ok(ImageFormat::Jpeg),
            "pfm" => Ok(ImageFormat::Pfm),
            "exr" => Ok(ImageFormat::Exr),
            _ => Err(OutputError::UnknownFormat {
                path: path.to_path_buf(),
                extension: ext.into_owned(),
            }),
        }
    }

    /// The canonical lower-case extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            ImageFormat::Png => "png",
            ImageFormat::Ppm => "ppm",
            ImageFormat::Jpeg => "jpg",
            ImageFormat::Pfm => "pfm",
            ImageFormat::Exr => "exr",
        }
    }

    /// True for the floating-point formats (PFM, EXR), the only ones that take AOVs.
    pub fn is_float(self) -> bool {
        matches!(self, ImageFormat::Pfm | ImageFormat::Exr)
    }
}

/// An arbitrary-output variable of the framebuffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Aov {
    /// Eye-to-primary-hit distance ([`Framebuffer::depth`]).
    Depth,
    /// World-space shading normal ([`Framebuffer::normal`]).
    Normal,
}

impl Aov {
    /// The AOV's name as parsed by [`FromStr`]: `"depth"` or `"normal"`.
    pub fn name(self) -> &'static str {
        match self {
            Aov::Depth => "depth",
            Aov::Normal => "normal",
        }
    }
}

impl std::fmt::Display for Aov {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The error of parsing an [`Aov`] from a string.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown AOV '{0}'; expected 'depth' or 'normal'")]
pub struct ParseAovError(pub String);

impl FromStr for Aov {
    type Err = ParseAovError;

    /// `"depth"` or `"normal"`, case-insensitively.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "depth" => Ok(Aov::Depth),
            "normal" => Ok(Aov::Normal),
            _ => Err(ParseAovError(s.to_string())),
        }
    }
}

/// The sRGB OETF (IEC 61966-2-1), linear [0, 1] to encoded [0, 1].
pub fn srgb_oetf(v: f64) -> f64 {
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// One channel to 8 bits: clamp to [0, 1], apply `encoding`, `round(v * 255)`. NaN gives 0.
pub fn quantize(v: f32, encoding: Encoding) -> u8 {
    if v.is_nan() {
        return 0;
    }
    let v = f64::from(v.clamp(0.0, 1.0));
    let e = match encoding {
        Encoding::Linear => v,
        Encoding::Srgb => srgb_oetf(v),
    };
    (e * 255.0).round().clamp(0.0, 255.0) as u8
}

/// A row of colours as 8-bit RGB bytes ([`quantize`] per channel) into `out`, 3 bytes a pixel.
pub fn quantize_row(row: &[Vec3], encoding: Encoding, out: &mut [u8]) {
    for (o, c) in out.chunks_exact_mut(3).zip(row) {
        for (b, v) in o.iter_mut().zip(c.to_array()) {
            debug_assert!(v.is_finite(), "non-finite colour {v} written to an image");
            *b = quantize(v, encoding);
        }
    }
}

/// Writes the colour buffer to `path`, in the format of its extension (see the module docs).
/// `encoding` applies to PNG and PPM only; PFM and EXR hold linear values.
pub fn write_color(path: &Path, fb: &Framebuffer, encoding: Encoding) -> Result<(), OutputError> {
    stage_color(path, fb, encoding, None)?.commit()
}

/// The PNG text chunk (`tEXt`) that holds what a frame says of itself ([`stage_color`]'s
/// `tag`, read back by [`read_png_tag`]).
pub const PNG_TAG: &str = "whitted";

/// [`write_color`], staged: the file is complete but not yet in place ([`Staged`]). A PNG
/// carries `tag`, where given, as its [`PNG_TAG`] text chunk (other formats ignore it).
pub fn stage_color(
    path: &Path,
    fb: &Framebuffer,
    encoding: Encoding,
    tag: Option<&str>,
) -> Result<Staged, OutputError> {
    let format = ImageFormat::from_path(path)?;
    check_framebuffer(path, fb)?;
    let (w, h) = (fb.width, fb.height);
    match format {
        ImageFormat::Png | ImageFormat::Ppm | ImageFormat::Jpeg => {
            stage_8bit(path, w, h, Channels::Rgb, tag, |y, out| {
                quantize_row(
                    &fb.color[y as usize * w as usize..][..w as usize],
                    encoding,
                    out,
                );
            })
        }
        ImageFormat::Pfm => stage(path, |out| {
            write_pfm(out, w, h, 3, |i, dst| {
                let c = fb.color[i];
                dst[..3].copy_from_slice(&[c.x, c.y, c.z]);
            })
        }),
        ImageFormat::Exr => stage(path, |out| write_exr(out, w, h, |i| fb.color[i])),
    }
}

/// [`stage_color`] as an RGBA PNG whose alpha is the framebuffer's coverage (which it must
/// keep, [`Framebuffer::keep_coverage`]). PNG's alpha is straight, so each colour is
/// un-premultiplied: the eye rays that missed brought the background, so the colour of what
/// was hit is `(c - (1 - a) background) / a`, clamped to [0, 1] (black where `a = 0`), then
/// encoded; alpha is `round(255 a)`, linear as PNG defines it.
/// `tag` as in [`stage_color`].
pub fn stage_color_with_alpha(
    path: &Path,
    fb: &Framebuffer,
    encoding: Encoding,
    background: Vec3,
    tag: Option<&str>,
) -> Result<Staged, OutputError> {
    check_framebuffer(path, fb)?;
    if !fb.has_coverage() {
        return Err(OutputError::BadFramebuffer {
            path: path.to_path_buf(),
            width: fb.width,
            height: fb.height,
        });
    }
    let w = fb.width as usize;
    stage_8bit(path, fb.width, fb.height, Channels::Rgba, tag, |y, out| {
        let start = y as usize * w;
        let row = fb.color[start..start + w].iter().zip(&fb.coverage[start..]);
        for (o, (c, &a)) in out.chunks_exact_mut(4).zip(row) {
            let a = if a.is_nan() { 0.0 } else { a.clamp(0.0, 1.0) };
            let straight = if a > 0.0 {
                (*c - (1.0 - a) * background) / a
            } else {
                Vec3::ZERO
            };
            for (b, v) in o.iter_mut().zip(straight.to_array()) {
                *b = quantize(v, encoding);
            }
            o[3] = quantize(a, Encoding::Linear);
        }
    })
}

/// Writes one AOV to `path`, which must be `.pfm` or `.exr` (see the module docs for layout).
pub fn write_aov(path: &Path, fb: &Framebuffer, aov: Aov) -> Result<(), OutputError> {
    stage_aov(path, fb, aov)?.commit()
}

/// [`write_aov`], staged ([`Staged`]).
pub fn stage_aov(path: &Path, fb: &Framebuffer, aov: Aov) -> Result<Staged, OutputError> {
    let format = ImageFormat::from_path(path)?;
    if !format.is_float() {
        return Err(OutputError::AovFormat {
            path: path.to_path_buf(),
            aov: aov.name(),
            format: format.extension(),
        });
    }
    check_framebuffer(path, fb)?;
    if !fb.has_aovs() {
        return Err(OutputError::NoAovs {
            path: path.to_path_buf(),
            aov: aov.name(),
        });
    }
    let (w, h) = (fb.width, fb.height);
    match (format, aov) {
        (ImageFormat::Pfm, Aov::Depth) => stage(path, |out| {
            write_pfm(out, w, h, 1, |i, dst| dst[0] = fb.depth[i])
        }),
        (ImageFormat::Pfm, Aov::Normal) => stage(path, |out| {
            write_pfm(out, w, h, 3, |i, dst| {
                let n = fb.normal[i];
                dst[..3].copy_from_slice(&[n.x, n.y, n.z]);
            })
        }),
        (_, Aov::Depth) => stage(path, |out| {
            write_exr(out, w, h, |i| Vec3::splat(fb.depth[i]))
        }),
        (_, Aov::Normal) => stage(path, |out| write_exr(out, w, h, |i| fb.normal[i])),
    }
}

/// Writes `bytes` to `path` atomically, as every image is written (module docs): a temporary
/// file in `path`'s directory, flushed, synced and renamed over `path`. On any error the
/// temporary file is removed and an existing `path` is left as it was.
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    stage_bytes(path, bytes)?.commit()
}

/// [`write_bytes_atomic`], staged ([`Staged`]).
pub fn stage_bytes(path: &Path, bytes: &[u8]) -> Result<Staged, OutputError> {
    stage(path, |out| Ok(out.write_all(bytes)?))
}

/// The channels of an 8-bit image written by [`write_8bit_rows`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Channels {
    /// R, G, B.
    Rgb,
    /// R, G, B and alpha (PNG only).
    Rgba,
}

impl Channels {
    /// Bytes per pixel.
    pub fn count(self) -> usize {
        match self {
            Channels::Rgb => 3,
            Channels::Rgba => 4,
        }
    }
}

/// Writes an 8-bit image (PNG, PPM or JPEG by `path`'s extension) atomically, asking `row`
/// for each row's bytes (`width * channels`, row 0 at the top) as it goes: PNG and PPM are
/// encoded a row at a time, so no image-sized buffer exists; JPEG's encoder takes the whole
/// image, which is gathered first. [`Channels::Rgba`] needs a PNG.
pub fn write_8bit_rows(
    path: &Path,
    width: u32,
    height: u32,
    channels: Channels,
    row: impl FnMut(u32, &mut [u8]),
) -> Result<(), OutputError> {
    stage_8bit_rows(path, width, height, channels, row)?.commit()
}

/// [`write_8bit_rows`], staged ([`Staged`]).
pub fn stage_8bit_rows(
    path: &Path,
    width: u32,
    height: u32,
    channels: Channels,
    row: impl FnMut(u32, &mut [u8]),
) -> Result<Staged, OutputError> {
    stage_8bit(path, width, height, channels, None, row)
}

/// [`stage_8bit_rows`], a PNG tagged with `tag` ([`PNG_TAG`]) where given.
fn stage_8bit(
    path: &Path,
    width: u32,
    height: u32,
    channels: Channels,
    tag: Option<&str>,
    mut row: impl FnMut(u32, &mut [u8]),
) -> Result<Staged, OutputError> {
    let format = ImageFormat::from_path(path)?;
    if width == 0 || height == 0 {
        return Err(OutputError::BadFramebuffer {
            path: path.to_path_buf(),
            width,
            height,
        });
    }
    let bad_format = || OutputError::EightBitFormat {
        path: path.to_path_buf(),
        what: match (format.is_float(), channels) {
            (false, Channels::Rgba) => "an image with alpha (PNG only)",
            _ => "an 8-bit image",
        },
        format: format.extension(),
    };
    let line = width as usize * channels.count();
    let mut buffer = vec![0u8; line];
    match format {
        ImageFormat::Png => stage(path, |out| {
            let mut encoder = png::Encoder::new(out, width, height);
            encoder.set_color(match channels {
                Channels::Rgb => png::ColorType::Rgb,
                Channels::Rgba => png::ColorType::Rgba,
            });
            encoder.set_depth(png::BitDepth::Eight);
            encoder.set_compression(png::Compression::Balanced);
            if let Some(text) = tag {
                encoder
                    .add_text_chunk(PNG_TAG.to_string(), text.to_string())
                    .map_err(png_error)?;
            }
            let mut writer = encoder.write_header().map_err(png_error)?;
            let mut stream = writer.stream_writer().map_err(png_error)?;
            for y in 0..height {
                row(y, &mut buffer);
                stream.write_all(&buffer)?;
            }
            stream.finish().map_err(png_error)?;
            Ok(())
        }),
        ImageFormat::Ppm if channels == Channels::Rgb => stage(path, |out| {
            write!(out, "P6\n{width} {height}\n255\n")?;
            for y in 0..height {
                row(y, &mut buffer);
                out.write_all(&buffer)?;
            }
            Ok(())
        }),
        ImageFormat::Jpeg if channels == Channels::Rgb => {
            let mut bytes = Vec::new();
            bytes
                .try_reserve_exact(line * height as usize)
                .map_err(|_| OutputError::BadFramebuffer {
                    path: path.to_path_buf(),
                    width,
                    height,
                })?;
            for y in 0..height {
                row(y, &mut buffer);
                bytes.extend_from_slice(&buffer);
            }
            stage(path, |out| {
                image::codecs::jpeg::JpegEncoder::new_with_quality(out, JPEG_QUALITY).write_image(
                    &bytes,
                    width,
                    height,
                    image::ExtendedColorType::Rgb8,
                )?;
                Ok(())
            })
        }
        _ => Err(bad_format()),
    }
}

/// The [`PNG_TAG`] text of the PNG at `path`, after decoding every row (so a truncated or
/// corrupt file is an error, not a tag): `None` where the PNG has no such chunk.
pub fn read_png_tag(path: &Path) -> Result<Option<String>, OutputError> {
    let io_error = |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    };
    let bad = |e: png::DecodingError| OutputError::Malformed {
        path: path.to_path_buf(),
        reason: e.to_string(),
    };
    let file = io::BufReader::new(File::open(path).map_err(io_error)?);
    let mut decoder = png::Decoder::new(file);
    decoder.set_ignore_text_chunk(false);
    let mut reader = decoder.read_info().map_err(bad)?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| OutputError::Malformed {
            path: path.to_path_buf(),
            reason: "image too large".to_string(),
        })?;
    let mut buffer = Vec::new();
    buffer
        .try_reserve_exact(size)
        .map_err(|_| OutputError::Malformed {
            path: path.to_path_buf(),
            reason: "image too large".to_string(),
        })?;
    buffer.resize(size, 0);
    reader.next_frame(&mut buffer).map_err(bad)?;
    reader.finish().map_err(bad)?;
    Ok(reader
        .info()
        .uncompressed_latin1_text
        .iter()
        .find(|t| t.keyword == PNG_TAG)
        .map(|t| t.text.clone()))
}

/// The png crate's error as an I/O error, so a full disk reads as the system's own message.
fn png_error(e: png::EncodingError) -> Fail {
    match e {
        png::EncodingError::IoError(e) => Fail::Io(e),
        other => Fail::Io(io::Error::other(other)),
    }
}

/// Reads an image back as linear-as-stored floats: `(width, height, pixels)`, row-major with
/// row 0 at the TOP. PNG and PPM come back as `byte / 255` (16-bit files as `v / 65535`),
/// without undoing any sRGB curve; PFM (parsed by hand, either endianness, `Pf` expanded to
/// grey) and EXR (via the `image` crate) come back as stored.
pub fn read_image(path: &Path) -> Result<(u32, u32, Vec<Vec3>), OutputError> {
    let image = read_stored_image(path)?;
    let pixels = match image.pixels {
        StoredPixels::Float(p) => p,
        StoredPixels::Rgb8(p) => p
            .chunks_exact(3)
            .map(|c| Vec3::new(c[0].into(), c[1].into(), c[2].into()) / 255.0)
            .collect(),
        StoredPixels::Rgb16(p) => p
            .chunks_exact(3)
            .map(|c| Vec3::new(c[0].into(), c[1].into(), c[2].into()) / 65535.0)
            .collect(),
    };
    Ok((image.width, image.height, pixels))
}

/// An image as its file stores it: what [`read_stored_image`] returns.
#[derive(Clone, Debug, PartialEq)]
pub struct StoredImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The pixels, row-major, row 0 at the top.
    pub pixels: StoredPixels,
}

/// The pixels of a [`StoredImage`], kept at the file's precision: an 8-bit image takes 3
/// bytes a pixel, not the 12 of floats.
#[derive(Clone, Debug, PartialEq)]
pub enum StoredPixels {
    /// Float files (PFM, EXR): the values as stored.
    Float(Vec<Vec3>),
    /// 8-bit files: R, G, B bytes (grey expanded, alpha dropped).
    Rgb8(Vec<u8>),
    /// 16-bit files: R, G, B words.
    Rgb16(Vec<u16>),
}

/// Reads an image at its file's precision ([`read_image`] widens it to floats).
pub fn read_stored_image(path: &Path) -> Result<StoredImage, OutputError> {
    let format = ImageFormat::from_path(path)?;
    // A FIFO, a device or a huge file is refused before it is opened.
    let unreadable = |e: whitted_scene::input::InputError| OutputError::Malformed {
        path: path.to_path_buf(),
        reason: e.to_string(),
    };
    if format == ImageFormat::Pfm {
        let bytes = whitted_scene::input::read_input(path).map_err(unreadable)?;
        let (width, height, pixels) =
            parse_pfm(&bytes).map_err(|reason| OutputError::Malformed {
                path: path.to_path_buf(),
                reason,
            })?;
        return Ok(StoredImage {
            width,
            height,
            pixels: StoredPixels::Float(pixels),
        });
    }
    let image_err = |source| OutputError::Image {
        path: path.to_path_buf(),
        source,
    };
    whitted_scene::input::check_input(path).map_err(unreadable)?;
    let img = ImageReader::open(path)
        .map_err(|source| OutputError::Io {
            path: path.to_path_buf(),
            source,
        })?
        .decode()
        .map_err(image_err)?;
    let (width, height) = (img.width(), img.height());
    let pixels = match format {
        ImageFormat::Exr => StoredPixels::Float(
            img.into_rgb32f()
                .into_raw()
                .chunks_exact(3)
                .map(Vec3::from_slice)
                .collect(),
        ),
        _ if img.color().bytes_per_pixel() / img.color().channel_count() > 1 => {
            StoredPixels::Rgb16(img.into_rgb16().into_raw())
        }
        _ => StoredPixels::Rgb8(img.into_rgb8().into_raw()),
    };
    Ok(StoredImage {
        width,
        height,
        pixels,
    })
}

// ---------------------------------------------------------------------------------------------

/// A failure inside the body of an atomic write, before the path is attached.
enum Fail {
    Io(io::Error),
    Image(image::ImageError),
}

impl From<io::Error> for Fail {
    fn from(e: io::Error) -> Self {
        Fail::Io(e)
    }
}

impl From<image::ImageError> for Fail {
    fn from(e: image::ImageError) -> Self {
        Fail::Image(e)
    }
}

type Out<'a> = BufWriter<&'a mut File>;

fn check_framebuffer(path: &Path, fb: &Framebuffer) -> Result<(), OutputError> {
    if fb.width == 0 || fb.height == 0 || !fb.is_consistent() {
        return Err(OutputError::BadFramebuffer {
            path: path.to_path_buf(),
            width: fb.width,
            height: fb.height,
        });
    }
    Ok(())
}

/// A complete output without its name yet: written, flushed and synced beside its target.
/// [`Staged::commit`] renames it over the target; dropping it discards it, leaving nothing
/// behind. Staging every output of a run before committing any makes the run all or
/// nothing: a write that fails (a full disk) leaves every target as it was.
///
/// On Linux the file is unnamed (`O_TMPFILE`) until the commit links it, so a process killed
/// mid-write (SIGKILL, power loss) leaves nothing behind. Elsewhere, or where the file
/// system has no `O_TMPFILE`, it is a named temporary file (`.whitted-*.tmp`) that every
/// handled path removes.
#[derive(Debug)]
pub struct Staged {
    target: std::path::PathBuf,
    file: Pending,
}

#[derive(Debug)]
enum Pending {
    #[cfg(target_os = "linux")]
    Unnamed {
        file: File,
        dir: std::path::PathBuf,
    },
    Named(tempfile::NamedTempFile),
}

impl Staged {
    /// Gives the file its name: renames it over the target.
    pub fn commit(self) -> Result<(), OutputError> {
        let io_err = |source| OutputError::Io {
            path: self.target.clone(),
            source,
        };
        match self.file {
            #[cfg(target_os = "linux")]
            Pending::Unnamed { ref file, ref dir } => {
                unnamed::persist(file, dir, &self.target).map_err(io_err)
            }
            Pending::Named(tmp) => tmp
                .persist(&self.target)
                .map(drop)
                .map_err(|e| io_err(e.error)),
        }
    }
}

/// Commits every staged output, in order (see [`Staged`]).
pub fn commit_all(staged: Vec<Staged>) -> Result<(), OutputError> {
    staged.into_iter().try_for_each(Staged::commit)
}

/// Runs `body` on a temporary file next to `path` and returns it staged ([`Staged`]).
fn stage<F>(path: &Path, body: F) -> Result<Staged, OutputError>
where
    F: FnOnce(&mut Out<'_>) -> Result<(), Fail>,
{
    let io_err = |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    };
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let fill = |file: &mut File| -> Result<(), OutputError> {
        let mut out = BufWriter::new(file);
        body(&mut out).map_err(|fail| match fail {
            Fail::Io(source) => io_err(source),
            Fail::Image(source) => OutputError::Image {
                path: path.to_path_buf(),
                source,
            },
        })?;
        out.flush().map_err(io_err)?;
        let file = out.into_inner().map_err(|e| io_err(e.into_error()))?;
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            file.set_permissions(std::fs::Permissions::from_mode(0o644))
                .map_err(io_err)?;
        }
        file.sync_all().map_err(io_err)
    };
    #[cfg(target_os = "linux")]
    if let Ok(mut file) = unnamed::create_in(dir) {
        fill(&mut file)?;
        return Ok(Staged {
            target: path.to_path_buf(),
            file: Pending::Unnamed {
                file,
                dir: dir.to_path_buf(),
            },
        });
    }
    // Dropping `tmp` on any early return deletes the temporary file.
    let mut tmp = tempfile::Builder::new()
        .prefix(".whitted-")
        .suffix(".tmp")
        .tempfile_in(dir)
        .map_err(io_err)?;
    fill(tmp.as_file_mut())?;
    Ok(Staged {
        target: path.to_path_buf(),
        file: Pending::Named(tmp),
    })
}

/// Unnamed temporary files (Linux `O_TMPFILE`), linked into the directory only when complete.
#[cfg(target_os = "linux")]
mod unnamed {
    use std::ffi::CString;
    use std::fs::{File, OpenOptions};
    use std::io;
    use std::os::unix::ffi::OsStrExt;
    use std::os::unix::fs::OpenOptionsExt;
    use std::os::unix::io::AsRawFd;
    use std::path::Path;

    /// A file in `dir` with no name.
    pub(super) fn create_in(dir: &Path) -> io::Result<File> {
        OpenOptions::new()
            .write(true)
            .custom_flags(libc::O_TMPFILE)
            .mode(0o644)
            .open(dir)
    }

    /// Gives `file` a fresh name in `dir`, then renames it over `target`. Between the two only
    /// a complete file has a name; a failed rename removes the name again.
    pub(super) fn persist(file: &File, dir: &Path, target: &Path) -> io::Result<()> {
        let from = CString::new(format!("/proc/self/fd/{}", file.as_raw_fd()))?;
        for attempt in 0..64u32 {
            let name = dir.join(format!(
                ".whitted-{}-{}-{attempt}.tmp",
                std::process::id(),
                std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map_or(0, |d| d.subsec_nanos())
            ));
            let to = CString::new(name.as_os_str().as_bytes())?;
            // SAFETY: both paths are NUL-terminated C strings that outlive the call.
            let linked = unsafe {
                libc::linkat(
                    libc::AT_FDCWD,
                    from.as_ptr(),
                    libc::AT_FDCWD,
                    to.as_ptr(),
                    libc::AT_SYMLINK_FOLLOW,
                )
            };
            if linked != 0 {
                let error = io::Error::last_os_error();
                if error.kind() == io::ErrorKind::AlreadyExists {
                    continue;
                }
                return Err(error);
            }
            return std::fs::rename(&name, target).inspect_err(|_| {
                let _ = std::fs::remove_file(&name);
            });
        }
        Err(io::Error::new(
            io::ErrorKind::AlreadyExists,
            "no free temporary name",
        ))
    }
}

/// A value for a float file: non-finite becomes 0.
fn finite(v: f32) -> f32 {
    debug_assert!(v.is_finite(), "non-finite value {v} written to an image");
    if v.is_finite() {
        v
    } else {
        0.0
    }
}

/// Writes a PFM with `channels` (1 or 3) per pixel; `fill(index, dst)` fills one pixel.
fn write_pfm(
    out: &mut Out<'_>,
    w: u32,
    h: u32,
    channels: usize,
    fill: impl Fn(usize, &mut [f32; 3]),
) -> Result<(), Fail> {
    let magic = if channels == 1 { "Pf" } else { "PF" };
    write!(out, "{magic}\n{w} {h}\n-1.0\n")?;
    let (w, h) = (w as usize, h as usize);
    let mut px = [0.0f32; 3];
    for y in (0..h).rev() {
        for x in 0..w {
            fill(y * w + x, &mut px);
            for v in &px[..channels] {
                out.write_all(&finite(*v).to_le_bytes())?;
            }
        }
    }
    Ok(())
}

/// Writes a 32-bit float RGB OpenEXR through the `image` crate.
fn write_exr(
    out: &mut Out<'_>,
    w: u32,
    h: u32,
    get: impl Fn(usize) -> Vec3 + Sync,
) -> Result<(), Fail> {
    use exr::prelude::{Image, SpecificChannels, Vec2, WritableImage};
    // Through the exr crate itself: its channels are read pixel by pixel from `get` (no
    // image-sized copy), and its I/O errors stay I/O errors (a full disk says so).
    let width = w as usize;
    Image::from_channels(
        (width, h as usize),
        SpecificChannels::rgb(|p: Vec2<usize>| {
            let c = get(p.y() * width + p.x()).to_array().map(finite);
            (c[0], c[1], c[2])
        }),
    )
    .write()
    .to_buffered(out)
    .map_err(|e| match e {
        exr::error::Error::Io(e) => Fail::Io(e),
        other => Fail::Io(io::Error::other(other)),
    })
}

/// The EXR header attribute that holds a tile's metadata ([`stage_tile`]).
pub const TILE_ATTRIBUTE: &str = "whitted.tile";

/// A window of an image read back by [`read_tile`].
#[derive(Clone, Debug, PartialEq)]
pub struct Tile {
    /// The full image's size (the EXR's display window).
    pub full: (u32, u32),
    /// Where the pixels belong (the EXR's data window).
    pub window: Window,
    /// The window's pixels: colour, and the depth and normal AOVs and coverage where the
    /// file holds them (`Z`; `N.X`, `N.Y`, `N.Z`; `A`). A file with one AOV of the pair has
    /// the other zero ([`Tile::channels`] says which it holds).
    pub fb: Framebuffer,
    /// Which optional channels the file holds.
    pub channels: TileChannels,
    /// The [`TILE_ATTRIBUTE`] text.
    pub meta: String,
}

/// The optional channels of a tile's EXR.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TileChannels {
    /// Depth, channel `Z`.
    pub depth: bool,
    /// The normal, channels `N.X`, `N.Y`, `N.Z`.
    pub normal: bool,
    /// Coverage, channel `A`.
    pub coverage: bool,
}

/// Stages a window of an image as an EXR (`path` must be `.exr`): 32-bit float channels
/// `R`, `G`, `B`, plus `Z` (depth), `N.X`, `N.Y`, `N.Z` (normal) and `A` (coverage) as
/// `channels` asks (the framebuffer must keep them), the data window `window` inside the
/// display window `full` (`0..width, 0..height`), and `meta` as the text attribute
/// [`TILE_ATTRIBUTE`] (Latin-1 characters only). The window's channels are copied once
/// (the exr crate takes whole channels).
pub fn stage_tile(
    path: &Path,
    fb: &Framebuffer,
    window: Window,
    full: (u32, u32),
    channels: TileChannels,
    meta: &str,
) -> Result<Staged, OutputError> {
    use exr::prelude::{
        AnyChannel, AnyChannels, AttributeValue, Encoding as ExrEncoding, FlatSamples, Image,
        ImageAttributes, IntegerBounds, Layer, LayerAttributes, SmallVec, Text, Vec2,
        WritableImage,
    };
    let format = ImageFormat::from_path(path)?;
    check_framebuffer(path, fb)?;
    let bad = || OutputError::BadFramebuffer {
        path: path.to_path_buf(),
        width: fb.width,
        height: fb.height,
    };
    if format != ImageFormat::Exr
        || (fb.width, fb.height) != (window.width(), window.height())
        || window.x1 > full.0
        || window.y1 > full.1
        || ((channels.depth || channels.normal) && !fb.has_aovs())
        || (channels.coverage && !fb.has_coverage())
    {
        return Err(bad());
    }
    let text = Text::new_or_none(meta).ok_or_else(bad)?;
    let plane = |name: &str, get: &dyn Fn(usize) -> f32| {
        AnyChannel::new(
            name,
            FlatSamples::F32((0..fb.len()).map(|i| finite(get(i))).collect()),
        )
    };
    let mut list: SmallVec<[AnyChannel<FlatSamples>; 4]> = SmallVec::new();
    list.push(plane("R", &|i| fb.color[i].x));
    list.push(plane("G", &|i| fb.color[i].y));
    list.push(plane("B", &|i| fb.color[i].z));
    if channels.depth {
        list.push(plane("Z", &|i| fb.depth[i]));
    }
    if channels.normal {
        list.push(plane("N.X", &|i| fb.normal[i].x));
        list.push(plane("N.Y", &|i| fb.normal[i].y));
        list.push(plane("N.Z", &|i| fb.normal[i].z));
    }
    if channels.coverage {
        list.push(plane("A", &|i| fb.coverage[i]));
    }
    let mut attributes =
        LayerAttributes::default().with_position(Vec2(window.x0 as i32, window.y0 as i32));
    attributes
        .other
        .insert(Text::from(TILE_ATTRIBUTE), AttributeValue::Text(text));
    let layer = Layer::new(
        (fb.width as usize, fb.height as usize),
        attributes,
        ExrEncoding::SMALL_LOSSLESS,
        AnyChannels::sort(list),
    );
    let display = IntegerBounds::from_dimensions((full.0 as usize, full.1 as usize));
    let image = Image::new(ImageAttributes::new(display), layer);
    stage(path, |out| {
        image.write().to_buffered(out).map_err(|e| match e {
            exr::error::Error::Io(e) => Fail::Io(e),
            other => Fail::Io(io::Error::other(other)),
        })
    })
}

/// Reads a tile written by [`stage_tile`]. A file that is not an EXR, is cut short, has no
/// [`TILE_ATTRIBUTE`], or whose windows or channels are not a tile's, is
/// [`OutputError::Malformed`] naming what is wrong.
pub fn read_tile(path: &Path) -> Result<Tile, OutputError> {
    use exr::prelude::{AttributeValue, FlatSamples, ReadChannels, ReadLayers};
    let malformed = |reason: String| OutputError::Malformed {
        path: path.to_path_buf(),
        reason,
    };
    whitted_scene::input::check_input(path).map_err(|e| malformed(e.to_string()))?;
    let image = exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|e| malformed(format!("not a readable EXR: {e}")))?;
    let layer = &image.layer_data;
    let meta = match layer
        .attributes
        .other
        .get(&exr::prelude::Text::from(TILE_ATTRIBUTE))
    {
        Some(AttributeValue::Text(t)) => t.to_string(),
        _ => {
            return Err(malformed(format!(
            "not a whitted tile (no '{TILE_ATTRIBUTE}' attribute; render it with --tile or --crop)"
        )))
        }
    };
    let display = image.attributes.display_window;
    let position = layer.attributes.layer_position;
    let (w, h) = (layer.size.x(), layer.size.y());
    let side = |v: i64| u32::try_from(v).ok();
    let window = (|| {
        let (x0, y0) = (side(position.x().into())?, side(position.y().into())?);
        let x1 = x0.checked_add(u32::try_from(w).ok()?)?;
        let y1 = y0.checked_add(u32::try_from(h).ok()?)?;
        let full = (
            u32::try_from(display.size.x()).ok()?,
            u32::try_from(display.size.y()).ok()?,
        );
        if display.position.x() != 0 || display.position.y() != 0 {
            return None;
        }
        Window::new([x0, y0, x1, y1], full.0, full.1)
            .ok()
            .map(|win| (win, full))
    })();
    let Some((window, full)) = window else {
        return Err(malformed(format!(
            "its data window ({}, {}) + {w}x{h} is not inside its display window {}x{} at (0, 0)",
            position.x(),
            position.y(),
            display.size.x(),
            display.size.y()
        )));
    };
    let find = |name: &str| -> Result<Option<&Vec<f32>>, OutputError> {
        match layer.channel_data.list.iter().find(|c| c.name == *name) {
            None => Ok(None),
            Some(c) => match &c.sample_data {
                FlatSamples::F32(v) if v.len() == w * h => Ok(Some(v)),
                _ => Err(malformed(format!(
                    "channel {name} is not {w}x{h} 32-bit floats"
                ))),
            },
        }
    };
    let (r, g, b) = match (find("R")?, find("G")?, find("B")?) {
        (Some(r), Some(g), Some(b)) => (r, g, b),
        _ => return Err(malformed("no R, G and B channels".into())),
    };
    let z = find("Z")?;
    let n = match (find("N.X")?, find("N.Y")?, find("N.Z")?) {
        (Some(x), Some(y), Some(z)) => Some((x, y, z)),
        (None, None, None) => None,
        _ => return Err(malformed("a normal needs all of N.X, N.Y and N.Z".into())),
    };
    let a = find("A")?;
    let channels = TileChannels {
        depth: z.is_some(),
        normal: n.is_some(),
        coverage: a.is_some(),
    };
    let mut fb = if z.is_some() || n.is_some() {
        Framebuffer::new(window.width(), window.height())
    } else {
        Framebuffer::color_only(window.width(), window.height())
    }
    .map_err(|e| malformed(e.to_string()))?;
    for (i, c) in fb.color.iter_mut().enumerate() {
        *c = Vec3::new(r[i], g[i], b[i]);
    }
    if let Some(z) = z {
        fb.depth.copy_from_slice(z);
    }
    if let Some((x, y, z)) = n {
        for (i, v) in fb.normal.iter_mut().enumerate() {
            *v = Vec3::new(x[i], y[i], z[i]);
        }
    }
    if let Some(a) = a {
        fb.keep_coverage().map_err(|e| malformed(e.to_string()))?;
        fb.coverage.copy_from_slice(a);
    }
    Ok(Tile {
        full,
        window,
        fb,
        channels,
        meta,
    })
}

/// Parses a PFM (`PF` or `Pf`, either endianness) into top-row-first RGB.
fn parse_pfm(bytes: &[u8]) -> Result<(u32, u32, Vec<Vec3>), String> {
    let mut pos = 0;
    let mut token = || -> Result<&str, String> {
        while pos < bytes.len() && bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        let start = pos;
        while pos < bytes.len() && !bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        if start == pos {
            return Err("truncated header".into());
        }
        std::str::from_utf8(&bytes[start..pos]).map_err(|_| "header is not ASCII".to_string())
    };
    let channels = match token()? {
        "PF" => 3,
        "Pf" => 1,
        m => return Err(format!("bad magic '{m}', expected PF or Pf")),
    };
    let w: u32 = token()?.parse().map_err(|e| format!("bad width: {e}"))?;
    let h: u32 = token()?.parse().map_err(|e| format!("bad height: {e}"))?;
    let scale: f32 = token()?.parse().map_err(|e| format!("bad scale: {e}"))?;
    if scale == 0.0 || !scale.is_finite() {
        return Err(format!("bad scale {scale}"));
    }
    // Exactly one whitespace byte separates the header from the data.
    if pos >= bytes.len() || !bytes[pos].is_ascii_whitespace() {
        return Err("no whitespace after the header".into());
    }
    let data = &bytes[pos + 1..];
    if w == 0 || h == 0 {
        return Err(format!("{w}x{h}: an image needs at least one pixel"));
    }
    // Checked: a header may claim any size (2^31 x 2^31 would wrap to 0 bytes needed).
    let n = (w as usize)
        .checked_mul(h as usize)
        .filter(|n| n.checked_mul(channels * 4).is_some())
        .ok_or_else(|| format!("{w}x{h} is too large"))?;
    let need = n * channels * 4;
    if data.len() != need {
        return Err(format!(
            "{w}x{h} with {channels} channel(s) needs {need} data bytes, found {}",
            data.len()
        ));
    }
    let little = scale < 0.0;
    let mut floats = data.chunks_exact(4).map(|b| {
        let b = [b[0], b[1], b[2], b[3]];
        if little {
            f32::from_le_bytes(b)
        } else {
            f32::from_be_bytes(b)
        }
    });
    let (wu, hu) = (w as usize, h as usize);
    let mut pixels = vec![Vec3::ZERO; n];
    for y in (0..hu).rev() {
        for x in 0..wu {
            let p = &mut pixels[y * wu + x];
            *p = if channels == 1 {
                Vec3::splat(floats.next().unwrap_or(0.0))
            } else {
                let r = floats.next().unwrap_or(0.0);
                let g = floats.next().unwrap_or(0.0);
                let b = floats.next().unwrap_or(0.0);
                Vec3::new(r, g, b)
            };
        }
    }
    Ok((w, h, pixels))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    /// While an output is being written nothing new has a name in its directory, so a kill
    /// at any moment of the write leaves no file behind; the finished file replaces the old.
    #[cfg(target_os = "linux")]
    #[test]
    fn a_file_being_written_has_no_name_until_it_is_complete() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.bin");
        std::fs::write(&target, b"old").unwrap();
        let before = names(dir.path());
        let staged = stage(&target, |out| {
            out.write_all(b"new contents")?;
            out.flush()?;
            assert_eq!(names(dir.path()), before, "a name appeared mid-write");
            Ok(())
        })
        .unwrap();
        // Staged, complete, and still without a name: the old file is untouched.
        assert_eq!(names(dir.path()), before);
        assert_eq!(std::fs::read(&target).unwrap(), b"old");
        staged.commit().unwrap();
        assert_eq!(names(dir.path()), before);
        assert_eq!(std::fs::read(&target).unwrap(), b"new contents");
        // A failing body leaves the old file and nothing else.
        let failed = stage(&target, |out| {
            out.write_all(b"partial")?;
            Err(Fail::Io(io::Error::other("disk full")))
        });
        assert!(failed.is_err());
        assert_eq!(names(dir.path()), before);
        assert_eq!(std::fs::read(&target).unwrap(), b"new contents");
        // A staged file dropped uncommitted leaves nothing either.
        drop(stage(&target, |out| Ok(out.write_all(b"dropped")?)).unwrap());
        assert_eq!(names(dir.path()), before);
        assert_eq!(std::fs::read(&target).unwrap(), b"new contents");
    }

    #[test]
    fn quantize_known_values() {
        use Encoding::*;
        assert_eq!(quantize(0.0, Linear), 0);
        assert_eq!(quantize(1.0, Linear), 255);
        assert_eq!(quantize(0.5, Linear), 128); // 127.5 rounds up
        assert_eq!(quantize(1.0 / 255.0, Linear), 1);
        assert_eq!(quantize(0.499 / 255.0, Linear), 0);
        assert_eq!(quantize(-3.0, Linear), 0);
        assert_eq!(quantize(7.0, Linear), 255);
        assert_eq!(quantize(f32::NAN, Linear), 0);
        assert_eq!(quantize(f32::NAN, Srgb), 0);
        // sRGB: 1.055 * 0.5^(1/2.4) - 0.055 = 0.735357 -> 187.52 -> 188.
        assert_eq!(quantize(0.5, Srgb), 188);
        assert_eq!(quantize(1.0, Srgb), 255);
        // Linear segment: 12.92 * 0.002 * 255 = 6.59 -> 7.
        assert_eq!(quantize(0.002, Srgb), 7);
    }

    #[test]
    fn formats_by_extension() {
        assert_eq!(
            ImageFormat::from_path(Path::new("a/b.PNG")).unwrap(),
            ImageFormat::Png
        );
        assert_eq!(
            ImageFormat::from_path(Path::new("x.Exr")).unwrap(),
            ImageFormat::Exr
        );
        assert_eq!(
            ImageFormat::from_path(Path::new("x.JPEG")).unwrap(),
            ImageFormat::Jpeg
        );
        let e = ImageFormat::from_path(Path::new("x.tif"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("'.tif'") && e.contains(".pfm") && e.contains("x.tif"),
            "{e}"
        );
        assert!(ImageFormat::from_path(Path::new("noext")).is_err());
    }

    #[test]
    fn aov_from_str() {
        assert_eq!("depth".parse::<Aov>().unwrap(), Aov::Depth);
        assert_eq!("Normal".parse::<Aov>().unwrap(), Aov::Normal);
        assert!("albedo".parse::<Aov>().is_err());
    }

    #[test]
    fn pfm_parser_rejects_truncation() {
        assert!(parse_pfm(b"PF\n2 2\n-1.0\n\0\0\0\0").is_err());
        assert!(parse_pfm(b"P6\n1 1\n255\n").is_err());
        // Big-endian, one channel.
        let mut b = b"Pf\n1 1\n1.0\n".to_vec();
        b.extend(2.5f32.to_be_bytes());
        assert_eq!(parse_pfm(&b).unwrap().2, vec![Vec3::splat(2.5)]);
    }
}
