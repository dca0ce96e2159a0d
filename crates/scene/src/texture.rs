//! Image textures: decoded once per file, kept as OpenGL keeps a texture object, with their
//! mipmap chain, and the per-material map settings (OpenGL's glTexParameter plus MTL's
//! `-o`, `-s` and `-clamp`).
//!
//! Texels are stored as 16-bit unsigned normalised values, rows bottom to top (OpenGL's
//! `t = 0` row first, so an OBJ `vt` indexes them directly). 8-bit images are stored
//! exactly: `c8 * 257 / 65535` is `c8 / 255` as real numbers, so the f32 a sample reads is the
//! one GL's `c / 255` gives, to the bit. Grey images become grey RGB, and images without
//! alpha have alpha 1.

use std::collections::HashMap;
use std::io::Cursor;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Vec2, Vec4};

use crate::error::SceneError;

/// The largest texture side read, in texels (what OpenGL implementations commonly report as
/// GL_MAX_TEXTURE_SIZE); a larger image is an error naming its size, checked from the header
/// before the pixels are decoded.
pub const MAX_TEXTURE_SIDE: u32 = 16384;

/// An index into [`crate::Scene::textures`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct TextureId(pub u32);

/// A decoded texture with its mipmap chain.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// The file it was read from.
    pub file: PathBuf,
    /// Its 8- or 16-bit values were decoded from sRGB to linear when read.
    pub srgb: bool,
    /// Some texel's alpha is below 1: a cutout map reads its alpha (else its grey value).
    pub has_alpha: bool,
    /// Level 0 first, each level half the size of the one before (rounded down, at least 1),
    /// down to 1 x 1: the chain `glGenerateMipmap` makes, by the same 2 x 2 box filter.
    pub levels: Vec<TextureLevel>,
}

/// One mipmap level.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureLevel {
    /// Width in texels, at least 1.
    pub width: u32,
    /// Height in texels, at least 1.
    pub height: u32,
    /// `width * height` RGBA texels, 16-bit unsigned normalised, rows bottom to top.
    pub texels: Vec<[u16; 4]>,
}

impl TextureLevel {
    /// The texel at column `i`, row `j` (from the bottom), as floats in [0, 1].
    #[inline]
    pub fn texel(&self, i: u32, j: u32) -> Vec4 {
        let [r, g, b, a] = self.texels[(j * self.width + i) as usize];
        Vec4::new(f32::from(r), f32::from(g), f32::from(b), f32::from(a)) / 65535.0
    }
}

impl Texture {
    /// A texture made from level 0's texels, with its mipmap chain built.
    pub fn from_texels(
        file: PathBuf,
        srgb: bool,
        width: u32,
        height: u32,
        texels: Vec<[u16; 4]>,
    ) -> Texture {
        debug_assert_eq!(texels.len(), (width * height) as usize);
        let has_alpha = texels.iter().any(|t| t[3] != u16::MAX);
        let mut levels = vec![TextureLevel {
            width,
            height,
            texels,
        }];
        while let Some(last) = levels.last().filter(|l| l.width > 1 || l.height > 1) {
            let next = halve(last);
            levels.push(next);
        }
        Texture {
            file,
            srgb,
            has_alpha,
            levels,
        }
    }

    /// Bytes held by the texels of every level.
    pub fn memory_bytes(&self) -> usize {
        self.levels
            .iter()
            .map(|l| l.texels.len() * std::mem::size_of::<[u16; 4]>())
            .sum()
    }
}

/// The next mipmap level: each texel the mean of the 2 x 2 block under it (the last row or
/// column repeated where a side is odd), rounded to nearest.
fn halve(level: &TextureLevel) -> TextureLevel {
    let width = (level.width / 2).max(1);
    let height = (level.height / 2).max(1);
    let mut texels = Vec::with_capacity((width * height) as usize);
    let at = |i: u32, j: u32| {
        let i = i.min(level.width - 1);
        let j = j.min(level.height - 1);
        level.texels[(j * level.width + i) as usize]
    };
    for j in 0..height {
        for i in 0..width {
            let block = [
                at(2 * i, 2 * j),
                at(2 * i + 1, 2 * j),
                at(2 * i, 2 * j + 1),
                at(2 * i + 1, 2 * j + 1),
            ];
            texels.push(std::array::from_fn(|c| {
                let sum: u32 = block.iter().map(|t| u32::from(t[c])).sum();
                ((sum + 2) / 4) as u16
            }));
        }
    }
    TextureLevel {
        width,
        height,
        texels,
    }
}

/// sRGB's transfer curve undone (IEC 61966-2-1), for a value in [0, 1].
fn srgb_to_linear(c: f64) -> f64 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Decodes an image file (PNG or JPEG, 8 or 16 bits, grey, grey + alpha, RGB or RGBA).
pub fn load_texture(path: &Path, srgb: bool) -> Result<Texture, SceneError> {
    let bytes = crate::input::read_input(path)
        .map_err(|e| SceneError::new(path, format!("cannot read texture: {e}")))?;
    load_texture_bytes(&bytes, path, srgb)
}

/// [`load_texture`] for an image already in memory (a glTF buffer view or data URI), with the
/// same checks and limits; `name` is the texture's [`Texture::file`] and names it in errors.
pub fn load_texture_bytes(bytes: &[u8], name: &Path, srgb: bool) -> Result<Texture, SceneError> {
    let path = name;
    let fail = |m: String| SceneError::new(path, m);
    let reader = image::ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| fail(format!("cannot read texture: {e}")))?;
    if !matches!(
        reader.format(),
        Some(image::ImageFormat::Png | image::ImageFormat::Jpeg)
    ) {
        return Err(fail("not a PNG or JPEG image".into()));
    }
    let (width, height) = reader
        .into_dimensions()
        .map_err(|e| fail(format!("malformed image: {e}")))?;
    if width == 0 || height == 0 || width > MAX_TEXTURE_SIDE || height > MAX_TEXTURE_SIDE {
        return Err(fail(format!(
            "a {width} x {height} texture: each side must be 1 to {MAX_TEXTURE_SIDE}"
        )));
    }
    let mut reader = image::ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| fail(format!("cannot read texture: {e}")))?;
    let mut limits = image::Limits::default();
    // The decoded RGBA16 image and the decoder's own buffer.
    limits.max_alloc = Some(3 * 8 * u64::from(MAX_TEXTURE_SIDE).pow(2));
    reader.limits(limits);
    let decoded = reader
        .decode()
        .map_err(|e| fail(format!("malformed image: {e}")))?;
    let rgba = decoded.to_rgba16();
    // 65536 powf calls: made once per process, not per texture (a glTF may hold many).
    static SRGB_LUT: std::sync::OnceLock<Vec<u16>> = std::sync::OnceLock::new();
    let lut: Option<&Vec<u16>> = srgb.then(|| {
        SRGB_LUT.get_or_init(|| {
            (0..=65535u32)
                .map(|c| (srgb_to_linear(f64::from(c) / 65535.0) * 65535.0).round() as u16)
                .collect()
        })
    });
    let w = width as usize;
    let mut texels = Vec::with_capacity(w * height as usize);
    // Rows bottom to top: OpenGL's first row is t = 0.
    for row in rgba.as_raw().chunks_exact(4 * w).rev() {
        texels.extend(row.chunks_exact(4).map(|p| match lut {
            Some(lut) => [
                lut[usize::from(p[0])],
                lut[usize::from(p[1])],
                lut[usize::from(p[2])],
                p[3],
            ],
            None => [p[0], p[1], p[2], p[3]],
        }));
    }
    Ok(Texture::from_texels(
        path.to_path_buf(),
        srgb,
        width,
        height,
        texels,
    ))
}

/// The textures of one scene being loaded: each file decoded once per encoding, and shared by
/// every material that names it.
#[derive(Debug, Default)]
pub struct TextureSet {
    textures: Vec<Arc<Texture>>,
    by_file: HashMap<(PathBuf, bool), TextureId>,
}

impl TextureSet {
    /// The texture of `path` read with `srgb`, loaded if this is its first use.
    pub fn get_or_load(&mut self, path: &Path, srgb: bool) -> Result<TextureId, SceneError> {
        let key = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
        self.get_or_make(key, srgb, || load_texture(path, srgb))
    }

    /// The texture cached under (`key`, `srgb`), made by `make` if this is its first use: for
    /// textures that are not a file of their own, keyed by a name such as
    /// `model.glb#image 2` that no file path takes.
    pub fn get_or_make(
        &mut self,
        key: PathBuf,
        srgb: bool,
        make: impl FnOnce() -> Result<Texture, SceneError>,
    ) -> Result<TextureId, SceneError> {
        let key = (key, srgb);
        if let Some(&id) = self.by_file.get(&key) {
            return Ok(id);
        }
        let texture = make()?;
        let id = TextureId(self.textures.len() as u32);
        self.textures.push(Arc::new(texture));
        self.by_file.insert(key, id);
        Ok(id)
    }

    /// A texture loaded so far.
    pub fn get(&self, id: TextureId) -> Option<&Arc<Texture>> {
        self.textures.get(id.0 as usize)
    }

    /// The textures, in [`TextureId`] order.
    pub fn into_textures(self) -> Vec<Arc<Texture>> {
        self.textures
    }
}

/// What happens to texture coordinates outside [0, 1] (glTexParameter's GL_TEXTURE_WRAP_S/T).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Wrap {
    /// GL_REPEAT: the integer part is ignored (MTL's default).
    #[default]
    Repeat,
    /// GL_CLAMP_TO_EDGE: clamped to the centres of the edge texels (MTL's `-clamp on`).
    ClampToEdge,
}

impl Wrap {
    /// The names scene files use: `repeat`, `clamp_to_edge`.
    pub const NAMES: [&'static str; 2] = ["repeat", "clamp_to_edge"];
    /// Every mode, in the order of [`Wrap::NAMES`].
    pub const ALL: [Wrap; 2] = [Wrap::Repeat, Wrap::ClampToEdge];
}

/// How a texture is filtered (glTexParameter's GL_TEXTURE_MIN_FILTER and MAG_FILTER).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Filter {
    /// GL_NEAREST for both: the texel under the point.
    Nearest,
    /// GL_LINEAR for both: bilinear on level 0.
    Linear,
    /// GL_LINEAR_MIPMAP_LINEAR when minified, GL_LINEAR when magnified: trilinear, the level
    /// from the ray's footprint (ray differentials).
    #[default]
    Mipmap,
}

impl Filter {
    /// The names scene files and the command line use: `nearest`, `linear`, `mipmap`.
    pub const NAMES: [&'static str; 3] = ["nearest", "linear", "mipmap"];
    /// Every filter, in the order of [`Filter::NAMES`].
    pub const ALL: [Filter; 3] = [Filter::Nearest, Filter::Linear, Filter::Mipmap];

    /// The filter's name.
    pub fn name(self) -> &'static str {
        Filter::NAMES[Filter::ALL.iter().position(|&f| f == self).unwrap_or(0)]
    }
}

impl std::str::FromStr for Filter {
    type Err = String;

    /// Parses one of [`Filter::NAMES`]; anything else is an error listing them.
    fn from_str(text: &str) -> Result<Self, String> {
        Filter::ALL
            .into_iter()
            .find(|f| f.name() == text)
            .ok_or_else(|| {
                format!(
                    "unknown texture filter {text:?}: expected one of {}",
                    Filter::NAMES.join(", ")
                )
            })
    }
}

/// One texture as a material uses it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureMap {
    /// The texture.
    pub texture: TextureId,
    /// Added to the texture coordinates after `scale` (MTL's `-o u v`).
    pub offset: Vec2,
    /// Multiplies the texture coordinates (MTL's `-s u v`).
    pub scale: Vec2,
    /// Coordinates outside [0, 1].
    pub wrap: Wrap,
    /// Filtering.
    pub filter: Filter,
}

impl TextureMap {
    /// `texture` with the defaults: no offset, unit scale, repeat, mipmapped.
    pub fn new(texture: TextureId) -> TextureMap {
        TextureMap {
            texture,
            offset: Vec2::ZERO,
            scale: Vec2::ONE,
            wrap: Wrap::Repeat,
            filter: Filter::Mipmap,
        }
    }
}

/// A material's textures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Maps {
    /// MTL's `map_Kd`: the OpenGL texture, applied as GL_MODULATE (the texel multiplies the
    /// lit colour; see [`crate::ColorControl`] for the specular term).
    pub diffuse: Option<TextureMap>,
    /// MTL's `map_Ka`: multiplies the ambient reflectance.
    pub ambient: Option<TextureMap>,
    /// MTL's `map_Ks`: multiplies the specular reflectance.
    pub specular: Option<TextureMap>,
    /// MTL's `map_Ns`: its red (grey) channel multiplies the shininess.
    pub shininess: Option<TextureMap>,
    /// MTL's `map_d`: a cutout; rays pass where its alpha (its grey value in an image without
    /// alpha) is below 0.5, GL's alpha test.
    pub alpha: Option<TextureMap>,
    /// MTL's `bump` / `map_Bump`: a height field (its red, grey, channel) that tilts the
    /// shading normal (Blinn 1978), in Phong mode.
    pub bump: Option<TextureMap>,
    /// The bump height's scale (MTL's `-bm`), in units of the surface per unit of texture
    /// coordinate; default 1.
    pub bump_scale: f32,
    /// MTL's `norm`: a tangent-space normal map (RGB = (n + 1) / 2, tangent along +u), in
    /// Phong mode.
    pub normal: Option<TextureMap>,
}

impl Default for Maps {
    fn default() -> Self {
        Maps {
            diffuse: None,
            ambient: None,
            specular: None,
            shininess: None,
            alpha: None,
            bump: None,
            bump_scale: 1.0,
            normal: None,
        }
    }
}

impl Maps {
    /// Every map present, with the key scene files name it by.
    pub fn iter(&self) -> impl Iterator<Item = (&'static str, &TextureMap)> {
        [
            ("diffuse_map", &self.diffuse),
            ("ambient_map", &self.ambient),
            ("specular_map", &self.specular),
            ("shininess_map", &self.shininess),
            ("alpha_map", &self.alpha),
            ("bump_map", &self.bump),
            ("normal_map", &self.normal),
        ]
        .into_iter()
        .filter_map(|(k, m)| m.as_ref().map(|m| (k, m)))
    }

    /// Every map present, to change.
    pub fn iter_mut(&mut self) -> impl Iterator<Item = &mut TextureMap> {
        [
            &mut self.diffuse,
            &mut self.ambient,
            &mut self.specular,
            &mut self.shininess,
            &mut self.alpha,
            &mut self.bump,
            &mut self.normal,
        ]
        .into_iter()
        .flatten()
    }

    /// No map at all. Asked per hit by the per-hit path: plain tests, no iterator.
    pub fn is_empty(&self) -> bool {
        self.diffuse.is_none()
            && self.ambient.is_none()
            && self.specular.is_none()
            && self.shininess.is_none()
            && self.alpha.is_none()
            && self.bump.is_none()
            && self.normal.is_none()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eight_bit_values_read_back_as_gl_divides_them() {
        for c in 0..=255u16 {
            let stored = c * 257;
            assert_eq!(
                (f32::from(stored) / 65535.0).to_bits(),
                (f32::from(c) / 255.0).to_bits()
            );
        }
    }

    #[test]
    fn the_mip_chain_halves_to_one_texel_and_averages_blocks() {
        let texels: Vec<[u16; 4]> = (0..6 * 3).map(|i| [i as u16 * 100; 4]).collect();
        let t = Texture::from_texels(PathBuf::from("t"), false, 6, 3, texels);
        let sizes: Vec<(u32, u32)> = t.levels.iter().map(|l| (l.width, l.height)).collect();
        assert_eq!(sizes, vec![(6, 3), (3, 1), (1, 1)]);
        // Level 1's first texel: the mean of texels 0, 1, 6 and 7 of level 0 (0, 100, 600, 700).
        assert_eq!(t.levels[1].texels[0][0], (100 + 600 + 700) / 4);
    }
}
