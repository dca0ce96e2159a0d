//! glTF 2.0 files (`.gltf` with external or data-URI buffers, and `.glb`), read through the
//! `gltf` crate's JSON model and validation; buffers and images are read here, through
//! [`crate::input`]'s checks and limits and the texture decoder ([`crate::texture`]).
//!
//! # What is read
//!
//! - **Geometry**: the node trees of the default scene (`scene`, else `scenes[0]`, else every
//!   node that is no other node's child), each node's `matrix` or `translation` / `rotation` /
//!   `scale` (T * R * S) composed in f64. Every primitive of a mesh one node draws becomes one
//!   [`Mesh`] in world space, its positions rounded to f32 once, relative to the scene's origin.
//!   Normals are transformed by the inverse transpose; a transform with a negative determinant
//!   reverses the winding (glTF 3.7.4). A mesh [`INSTANCE_MIN_USES`] (two) or more nodes draw
//!   is instanced instead: each primitive one shared [`Mesh`] in the mesh's own coordinates
//!   (its normals computed there, its winding as written), and each node drawing it a
//!   [`crate::Shape::Instance`] of it, placed by the node's world matrix (composed in f64, its
//!   translation made relative to the origin, then rounded to f32 once); a node whose
//!   transform f32 cannot invert is skipped with a warning. In a TOML scene the object's
//!   transform composes on the left of every node's; a TOML scene naming the file several
//!   times instances every mesh of it (see [`crate::toml_format`]). Modes TRIANGLES, TRIANGLE_STRIP and TRIANGLE_FAN are
//!   drawn, indexed or not; their triangles are written in OpenGL's vertex order (strip: `k, k+1,
//!   k+2` for even `k`, `k+1, k, k+2` for odd; fan: `0, k+1, k+2`), which keeps each triangle's
//!   last vertex the one GL_FLAT takes. Triangles with a repeated index (a strip's restarts) are
//!   dropped. POINTS and LINES* are skipped with a warning.
//! - **Attributes**: `POSITION`; `NORMAL` (missing, zero or not finite: the angle-weighted
//!   normal, [`crate::compute_vertex_normals`], as for OBJ); `TEXCOORD_n` of the set the base
//!   colour texture reads (`n` = its `texCoord`, 0 without one), mapped to `(u, 1 - v)`: glTF's
//!   `v` runs down the image and whitted's rows are stored bottom-up, as GL's; `COLOR_0` (VEC3 or
//!   VEC4, float or normalised 8/16-bit; alpha ignored).
//! - **Bare files** ([`load_gltf_scene`]): the first perspective camera in node order, or the one
//!   whose camera or node name is asked for ([`load_gltf_scene_with`]; the command line's
//!   `--camera NAME` is not wired to it yet), else the automatic camera of a bare OBJ; the lights
//!   of `KHR_lights_punctual`, else the headlight. In a TOML scene (`mesh = "x.glb"`) only the
//!   meshes and materials are taken: the camera and lights are the TOML file's.
//!
//! # Cameras
//!
//! The eye is the node's world origin, `look_at` = eye + its -Z axis, `up` its +Y axis.
//! `yfov` (radians) becomes `fov_y` in degrees. `aspectRatio` sets the bare scene's image width
//! (`512 * aspectRatio` by 512 pixels), so the horizontal field is glTF's; `znear` and `zfar` are
//! not read: a ray tracer has no clipping planes. Orthographic cameras are skipped with a
//! warning (whitted's camera is a pinhole).
//!
//! # Lights (`KHR_lights_punctual`)
//!
//! GL has no units, so `intensity` (candela for point and spot lights, lux for directional
//! ones) is a plain scale: diffuse = specular = `color * intensity`, ambient 0.
//!
//! | glTF | GL light |
//! |---|---|
//! | point | position (node origin, w = 1); attenuation (0, 0, 1): glTF's inverse-square falloff |
//! | spot | as point, plus spot_direction = the node's -Z axis, spot_cutoff = `outerConeAngle` in degrees, spot_exponent = ln(1/2) / ln(cos((inner + outer) / 2)), clamped to [0, 128] |
//! | directional | position = (the node's +Z axis, w = 0): toward the light, which shines down -Z |
//!
//! The spot exponent puts GL's `cos^e` falloff at half strength halfway through glTF's fade
//! from `innerConeAngle` to `outerConeAngle`; GL cuts the cone off sharply at the outer angle.
//! `range` is ignored, with a warning: GL's attenuation has no cut-off distance.
//!
//! # Materials
//!
//! With `b` = `baseColorFactor` (RGB), `a` its alpha under BLEND (else 1), `m` =
//! `metallicFactor`, `r` = `roughnessFactor`, `t` = `KHR_materials_transmission`'s factor (0
//! without it):
//!
//! | whitted (GL) | from glTF |
//! |---|---|
//! | diffuse | `a * b * (1 - m) * (1 - t)` |
//! | ambient | `a * b * (m + (1 - m) * (1 - t))`: what a uniform surround returns, the diffuse albedo of the dielectric part plus the F0 = `b` of the metallic part |
//! | specular | `a * mix(0.04, b, m)`: F0 |
//! | shininess | `2 / alpha^2 - 2` with `alpha = r^2`, clamped to [1, 128]: below 1 GL's `(N.H)^s` would be a constant that ignores the surface's orientation |
//! | emission | `a * emissiveFactor` |
//! | transparency | `(1 - a) + a * t * (1 - m) * b` (BLEND's straight pass-through plus tinted transmission) |
//! | ior | `KHR_materials_ior`'s `ior`; else 1.5 (glTF's default) where `t > 0`, else 1 |
//! | reflectivity | 0: glTF's rough reflection is a blur a Whitted tracer does not make; the highlight stands for it |
//! | `maps.diffuse` | `baseColorTexture`, decoded from sRGB (glTF says it is sRGB-encoded), GL_MODULATE |
//! | `maps.alpha` | MASK with a base colour texture that has alpha: a cutout keeping `alpha * baseColorFactor.a >= alphaCutoff` |
//! | vertex colours | `COLOR_0 * b`, with `color_material = ambient_and_diffuse` (the metallic and transmission weights are not applied to them) |
//!
//! Under GL_MODULATE the texel multiplies the whole lit colour, so a texture scales the
//! specular term too (GL_SINGLE_COLOR), which is glTF's rule for metals. MASK without a texture
//! alpha is opaque, or not drawn at all when `baseColorFactor.a < alphaCutoff`; a cutoff other
//! than 0.5 or a factor alpha below 1 is folded into a copy of the texture whose alpha is scaled
//! by `0.5 * factor / cutoff` (GL's alpha test at 0.5 then keeps exactly glTF's texels, under any
//! filter, since filtering is linear). BLEND reads the factor's alpha only. A primitive without
//! a material gets whitted's default (OpenGL's) material, as an OBJ part without one.
//!
//! Textures: `KHR_texture_transform`'s `offset` and `scale` become the map's, rewritten for the
//! flipped `v` (scale `(su, sv)`, offset `(ou, 1 - ov - sv)`); a `rotation` is not supported
//! and warned. Samplers: a `*_MIPMAP_*` minification filter is [`Filter::Mipmap`], LINEAR
//! [`Filter::Linear`], NEAREST [`Filter::Nearest`], no filter [`Filter::Mipmap`] (whitted has one
//! filter per map, so a magnification filter unlike the minification one is warned); wraps
//! REPEAT and CLAMP_TO_EDGE as GL reads them, MIRRORED_REPEAT as REPEAT with a warning.
//!
//! Not read, each with a warning: metallic-roughness, normal, occlusion, emissive and
//! transmission textures; skins (meshes drawn in their node's transform), morph targets (the
//! base shape), animations (the scene at rest), extensions other than the four above. A
//! required extension whitted does not read is an error. `doubleSided` is not read: whitted
//! draws both sides of every triangle, lit one-sided as GL's default is.
//!
//! # Errors
//!
//! Every error names the file and, where it can, the JSON path as its key
//! (`meshes[2].primitives[0].attributes.POSITION`). Every index is checked, every accessor's
//! bytes are checked to lie inside its buffer view and buffer before any is read, node graphs
//! that are not trees (a cycle, a node with two parents) are refused, and the whole file may
//! place at most [`MAX_GLTF_VERTICES`] vertices and [`MAX_GLTF_TRIANGLES`] triangles, counted
//! before each mesh is made; an accessor without a bufferView (zeros with sparse
//! substitutions) holds at most [`VIEWLESS_ELEMENTS`] elements or 16 per substitution. So no
//! file asks for an allocation that its size does not bound (a mesh several nodes draw is
//! read once, so it counts once toward those totals).

use std::collections::hash_map::{Entry, HashMap};
use std::ffi::OsString;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use ::gltf::json;
use base64::Engine;
use glam::{DMat3, DMat4, DQuat, DVec3, DVec4, Vec2, Vec3};
use json::accessor::{ComponentType, Type};
use json::mesh::{Mode, Semantic};
use json::validation::{Checked, Validate};

use crate::anchor::{local, Anchor};
use crate::error::{quote, show_number, SceneError};
use crate::loading::Loading;
use crate::model::{Camera, ColorMaterial, Light, Material, Mesh, Scene};
use crate::normals::compute_vertex_normals;
use crate::obj::{Origin, Piece, Pieces, SharedFile, SharedPart, Use};
use crate::texture::{Filter, Texture, TextureId, TextureMap, Wrap};
use crate::transform::{to_scene, Transform, INSTANCE_MIN_USES};

/// The most vertices one glTF file may place, over every mesh instance: far above any model
/// whitted is measured on, and it bounds what a small file naming a mesh many times can cost.
pub const MAX_GLTF_VERTICES: usize = 1 << 25;

/// The most triangles one glTF file may place, over every mesh instance.
pub const MAX_GLTF_TRIANGLES: usize = 1 << 25;

/// The most elements an accessor without a bufferView (zeros, with sparse substitutions)
/// may have beyond 16 per substitution: nothing in the file bounds its count otherwise, and
/// glTF uses such accessors for morph targets, which whitted does not read.
pub const VIEWLESS_ELEMENTS: usize = 1 << 10;

/// The extensions this loader reads.
const READ_EXTENSIONS: [&str; 4] = [
    "KHR_lights_punctual",
    "KHR_materials_transmission",
    "KHR_materials_ior",
    "KHR_texture_transform",
];

/// The image height of a bare glTF scene; its width follows the camera's aspect ratio.
const IMAGE_HEIGHT: u32 = 512;

/// Loads a bare glTF or GLB file as a scene: its first perspective camera and its lights, or
/// else a bare OBJ's automatic camera and headlight (see the module documentation).
pub fn load_gltf_scene(path: &Path) -> Result<Scene, SceneError> {
    load_gltf_scene_with(path, Anchor::World, None)
}

/// [`load_gltf_scene`] with positions relative to `anchor` (see [`crate::load_with`]), looking
/// through the camera whose camera or node name is `camera` (an error names the cameras there
/// are when none is).
pub fn load_gltf_scene_with(
    path: &Path,
    anchor: Anchor,
    camera: Option<&str>,
) -> Result<Scene, SceneError> {
    let mut loading = Loading::default();
    let file = Gltf::open(path, &mut loading)?;
    let walk = file.walk(&mut loading)?;
    let chosen = file.choose_camera(&walk, camera, &mut loading)?;
    let origin = match (anchor, &chosen) {
        (Anchor::Eye, Some(c)) => Origin::At(c.eye),
        (Anchor::Eye, None) => Origin::FramingEye,
        (other, _) => Origin::At(other.resolve(None)),
    };
    let (pieces, origin, framed) =
        file.parts(&walk, &Transform::default(), origin, &mut loading)?;
    let mut lights = Vec::with_capacity(walk.lights.len());
    for &(node, light, world) in &walk.lights {
        lights.push(file.light(light, node, &world, origin, &mut loading)?);
    }
    let mut scene = crate::obj::mesh_scene(pieces, origin, framed, loading);
    if let Some(c) = chosen {
        scene.camera = Camera {
            eye: local(c.eye, origin),
            look_at: local(c.eye + c.forward, origin),
            up: c.up.as_vec3(),
            fov_y: c.fov_y,
        };
        if let Some(width) = c.width {
            scene.image.width = width;
            scene.image.height = IMAGE_HEIGHT;
        }
    }
    if lights.is_empty() {
        scene.lights = vec![crate::camera::headlight(&scene.camera)];
    } else {
        scene.lights = lights;
        scene.headlight = false;
    }
    Ok(scene)
}

/// The meshes and materials of a glTF or GLB file, each position placed by `transform` (on top
/// of the file's node transforms) relative to `origin`, in f64, and rounded to f32 once: what a
/// TOML scene's `mesh = "x.glb"` reads (its cameras and lights are not). A mesh two or more
/// nodes draw is instanced: one shared mesh per primitive, placed by `transform * world`.
pub(crate) fn load_gltf_placed(
    path: &Path,
    transform: &Transform,
    origin: DVec3,
    loading: &mut Loading,
) -> Result<Pieces, SceneError> {
    let file = Gltf::open(path, loading)?;
    let walk = file.walk(loading)?;
    let (pieces, ..) = file.parts(&walk, transform, Origin::At(origin), loading)?;
    Ok(pieces)
}

/// Every mesh of a glTF or GLB file in its own coordinates, each primitive one shared mesh,
/// and every node drawing one placed by its world matrix: what a TOML scene naming the file
/// [`INSTANCE_MIN_USES`] or more times reads once, composing each object's transform with the
/// node's.
pub(crate) fn load_gltf_shared(
    path: &Path,
    loading: &mut Loading,
) -> Result<SharedFile, SceneError> {
    let file = Gltf::open(path, loading)?;
    let walk = file.walk(loading)?;
    let (shared, gathered) = file.gather(&walk, DMat4::IDENTITY, true, loading)?;
    let uses = gathered
        .into_iter()
        .filter_map(|g| match g {
            Gathered::Use { part, world, node } => Some(Use {
                part,
                matrix: world,
                node: Some(node),
            }),
            Gathered::Baked(_) => None,
        })
        .collect();
    Ok(SharedFile {
        parts: file.shared_meshes(shared)?,
        uses,
    })
}

/// The warning for a node whose instance transform f32 cannot invert.
pub(crate) fn not_invertible(node: usize) -> String {
    format!(
        "nodes[{node}]: a transform f32 cannot invert (a scale too small or too large): its mesh is not drawn"
    )
}

/// What [`Gltf::parts`] returns: the pieces, the origin used, and for [`Origin::FramingEye`]
/// the f64 bounds it framed.
type PlacedPieces = (Pieces, DVec3, Option<(DVec3, DVec3)>);

/// What [`Gltf::gather`] makes of one node's primitive.
enum Gathered {
    /// Placed by the node's world matrix, positions in f64 (boxed: it holds a material).
    Baked(Box<WorldPart>),
    /// The shared primitive of this index, drawn by `node` with its world matrix.
    Use {
        part: usize,
        world: DMat4,
        node: usize,
    },
}

/// A glTF file read: its JSON and its buffers, each cut to its `byteLength`.
struct Gltf {
    path: PathBuf,
    root: json::Root,
    buffers: Vec<Vec<u8>>,
}

/// What the scene's node trees hold, in node order (depth first, parents first): each entry
/// the node, the mesh, camera or light it names, and its world matrix.
struct Walk {
    meshes: Vec<(usize, usize, DMat4)>,
    cameras: Vec<(usize, usize, DMat4)>,
    lights: Vec<(usize, usize, DMat4)>,
}

/// A camera of the file, in world coordinates.
struct FileCamera {
    eye: DVec3,
    /// The unit view direction.
    forward: DVec3,
    up: DVec3,
    fov_y: f32,
    /// The image width its aspect ratio asks for, at [`IMAGE_HEIGHT`].
    width: Option<u32>,
}

/// A glTF material as whitted draws it.
#[derive(Clone)]
struct Converted {
    material: Material,
    /// The RGB factor that multiplies `COLOR_0`.
    base: DVec3,
    /// The `TEXCOORD_n` set its texture reads.
    uv_set: u32,
    /// MASK cuts every point away: its primitives are not drawn.
    invisible: bool,
}

/// A primitive placed in world space, its positions still in f64.
struct WorldPart {
    positions: Vec<DVec3>,
    mesh: Mesh,
    material: Option<Material>,
}

/// A JSON path as this loader writes keys: `attributes.POSITION`, not the `gltf` crate's
/// `attributes["POSITION"]`.
fn plain_path(path: &str) -> String {
    path.replace("[\"", ".").replace("\"]", "")
}

/// The name glTF gives a component type.
fn component_name(c: ComponentType) -> &'static str {
    match c {
        ComponentType::I8 => "BYTE",
        ComponentType::U8 => "UNSIGNED_BYTE",
        ComponentType::I16 => "SHORT",
        ComponentType::U16 => "UNSIGNED_SHORT",
        ComponentType::U32 => "UNSIGNED_INT",
        ComponentType::F32 => "FLOAT",
    }
}

fn component_size(c: ComponentType) -> u64 {
    match c {
        ComponentType::I8 | ComponentType::U8 => 1,
        ComponentType::I16 | ComponentType::U16 => 2,
        ComponentType::U32 | ComponentType::F32 => 4,
    }
}

/// The name glTF gives an accessor type, and its number of components.
fn type_name(t: Type) -> (&'static str, usize) {
    match t {
        Type::Scalar => ("SCALAR", 1),
        Type::Vec2 => ("VEC2", 2),
        Type::Vec3 => ("VEC3", 3),
        Type::Vec4 => ("VEC4", 4),
        Type::Mat2 => ("MAT2", 4),
        Type::Mat3 => ("MAT3", 9),
        Type::Mat4 => ("MAT4", 16),
    }
}

/// One component at the start of `bytes` (little-endian, as glTF stores them), normalised to
/// [0, 1] or [-1, 1] when `normalized` (glTF 3.11).
fn component(c: ComponentType, bytes: &[u8], normalized: bool) -> f64 {
    let b = |n: usize| bytes.get(n).copied().unwrap_or(0);
    match c {
        ComponentType::I8 => {
            let v = f64::from(b(0) as i8);
            if normalized {
                (v / 127.0).max(-1.0)
            } else {
                v
            }
        }
        ComponentType::U8 => {
            let v = f64::from(b(0));
            if normalized {
                v / 255.0
            } else {
                v
            }
        }
        ComponentType::I16 => {
            let v = f64::from(i16::from_le_bytes([b(0), b(1)]));
            if normalized {
                (v / 32767.0).max(-1.0)
            } else {
                v
            }
        }
        ComponentType::U16 => {
            let v = f64::from(u16::from_le_bytes([b(0), b(1)]));
            if normalized {
                v / 65535.0
            } else {
                v
            }
        }
        ComponentType::U32 => f64::from(u32::from_le_bytes([b(0), b(1), b(2), b(3)])),
        ComponentType::F32 => f64::from(f32::from_le_bytes([b(0), b(1), b(2), b(3)])),
    }
}

/// What a caller accepts of an accessor.
#[derive(Clone, Copy)]
enum Expect<'a> {
    /// Unsigned, unnormalised integer scalars.
    Indices,
    /// One of these types, of floats or normalised integers.
    Attribute(&'a [Type]),
}

/// `%XX` escapes decoded (glTF's URIs are RFC 3986 references), or `None` for a malformed one.
fn percent_decode(text: &str) -> Option<Vec<u8>> {
    let bytes = text.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = text.get(i + 1..i + 3)?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    Some(out)
}

/// The scheme of an absolute URI (`http` in `http://x`), or `None` for a relative reference.
fn uri_scheme(uri: &str) -> Option<&str> {
    let colon = uri.find(':')?;
    let scheme = &uri[..colon];
    let mut chars = scheme.chars();
    let first = chars.next()?;
    (first.is_ascii_alphabetic()
        && chars.all(|c| c.is_ascii_alphanumeric() || matches!(c, '+' | '-' | '.')))
    .then_some(scheme)
}

/// The JSON chunk and the BIN chunk (if any) of a GLB file (glTF 4.4), as byte ranges.
type GlbChunks = (std::ops::Range<usize>, Option<std::ops::Range<usize>>);

fn split_glb(bytes: &[u8]) -> Result<GlbChunks, String> {
    let word = |at: usize| -> Option<u32> {
        let b = bytes.get(at..at.checked_add(4)?)?;
        Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    };
    let (Some(version), Some(length)) = (word(4), word(8)) else {
        return Err(format!(
            "a GLB file of {} bytes: the header needs 12",
            bytes.len()
        ));
    };
    if version != 2 {
        return Err(format!("GLB version {version}: only version 2 is read"));
    }
    let length = length as usize;
    if length > bytes.len() || length < 12 {
        return Err(format!(
            "the GLB header gives a length of {length} bytes, the file has {}",
            bytes.len()
        ));
    }
    let mut at = 12;
    let mut json = None;
    let mut bin = None;
    while at < length {
        let (Some(chunk_length), Some(kind)) = (word(at), word(at + 4)) else {
            return Err(format!("a GLB chunk header at byte {at} runs past the end"));
        };
        let start = at + 8;
        let end = start
            .checked_add(chunk_length as usize)
            .filter(|&e| e <= length)
            .ok_or_else(|| {
                format!("the GLB chunk at byte {at} ({chunk_length} bytes) runs past the end")
            })?;
        match (kind, &json) {
            (0x4E4F_534A, None) => json = Some(start..end),
            (_, None) => return Err("the first GLB chunk is not JSON".into()),
            (0x004E_4942, Some(_)) if bin.is_none() => bin = Some(start..end),
            // glTF 4.4.3.1: chunks of unknown types are skipped.
            _ => {}
        }
        // Chunks are 4-byte aligned; a writer that left the padding out is read all the same.
        at = end.div_ceil(4) * 4;
    }
    let json = json.ok_or("the GLB file has no JSON chunk")?;
    Ok((json, bin))
}

impl Gltf {
    /// Reads the file, its JSON (validated) and its buffers.
    fn open(path: &Path, loading: &mut Loading) -> Result<Gltf, SceneError> {
        let fail = |m: String| SceneError::new(path, m);
        let mut bytes = crate::input::read_input(path)
            .map_err(|e| fail(format!("cannot read glTF file: {e}")))?;
        let glb = bytes.starts_with(b"glTF");
        let (json_range, bin_range) = if glb {
            split_glb(&bytes).map_err(fail)?
        } else {
            (0..bytes.len(), None)
        };
        let mut text = &bytes[json_range];
        if let Some(rest) = text.strip_prefix("\u{feff}".as_bytes()) {
            text = rest;
        }
        let root: json::Root = json::deserialize::from_slice(text).map_err(|e| {
            let full = e.to_string();
            let message = full.split(" at line ").next().unwrap_or(&full).to_string();
            if glb || e.line() == 0 {
                fail(format!("malformed glTF JSON: {full}"))
            } else {
                fail(format!(
                    "malformed glTF JSON: {message} (column {})",
                    e.column()
                ))
                .at_line(e.line())
            }
        })?;
        validate(&root, path)?;
        // The BIN chunk is the one buffer a GLB holds: the file's bytes are cut down to it
        // rather than copied.
        let bin = bin_range.map(|r| {
            bytes.truncate(r.end);
            bytes.drain(..r.start);
            bytes
        });
        let mut file = Gltf {
            path: path.to_path_buf(),
            root,
            buffers: Vec::new(),
        };
        file.buffers = file.read_buffers(bin)?;
        for ext in &file.root.extensions_used {
            if !READ_EXTENSIONS.contains(&ext.as_str()) {
                let message = format!("extension {} is not read: ignored", quote(ext));
                loading.warnings.push(path, None, message);
            }
        }
        if !file.root.animations.is_empty() {
            let n = file.root.animations.len();
            let message = format!("{n} animations not played: the scene is drawn at rest");
            loading.warnings.push(path, None, message);
        }
        Ok(file)
    }

    /// An error about this file at JSON path `key` (spelt by this loader, so not quoted).
    fn err(&self, key: impl Into<String>, message: impl Into<String>) -> SceneError {
        SceneError {
            file: self.path.clone(),
            line: None,
            key: Some(key.into()),
            message: message.into(),
        }
    }

    fn warn(&self, loading: &mut Loading, message: impl Into<String>) {
        loading.warnings.push(&self.path, None, message);
    }

    fn dir(&self) -> &Path {
        self.path.parent().unwrap_or(Path::new(""))
    }

    /// The bytes a URI names: a `data:` URI's payload, or a file relative to this one.
    fn read_uri(&self, uri: &str, key: &str) -> Result<Vec<u8>, SceneError> {
        if let Some(rest) = uri.strip_prefix("data:") {
            let Some((header, payload)) = rest.split_once(',') else {
                return Err(self.err(key, "a data URI without a comma"));
            };
            if header.ends_with(";base64") {
                let engine = base64::engine::GeneralPurpose::new(
                    &base64::alphabet::STANDARD,
                    base64::engine::GeneralPurposeConfig::new()
                        .with_decode_padding_mode(base64::engine::DecodePaddingMode::Indifferent),
                );
                return engine
                    .decode(payload)
                    .map_err(|e| self.err(key, format!("malformed base64 data URI: {e}")));
            }
            return percent_decode(payload)
                .ok_or_else(|| self.err(key, "a malformed %-escape in a data URI"));
        }
        if let Some(scheme) = uri_scheme(uri) {
            return Err(self.err(
                key,
                format!(
                    "a {}: URI: only data: URIs and relative file paths are read",
                    quote(scheme)
                ),
            ));
        }
        let decoded = percent_decode(uri)
            .and_then(|b| String::from_utf8(b).ok())
            .ok_or_else(|| self.err(key, format!("a malformed URI '{}'", quote(uri))))?;
        let file = self.dir().join(decoded);
        crate::input::read_input(&file)
            .map_err(|e| self.err(key, format!("cannot read {}: {e}", file.display())))
    }

    /// Every buffer, each checked to hold its `byteLength` and cut to it; together at most
    /// [`crate::input::MAX_INPUT_BYTES`], as a file read whole would be.
    fn read_buffers(&self, mut bin: Option<Vec<u8>>) -> Result<Vec<Vec<u8>>, SceneError> {
        let mut buffers = Vec::with_capacity(self.root.buffers.len());
        let mut total: u64 = 0;
        for (i, buffer) in self.root.buffers.iter().enumerate() {
            let key = format!("buffers[{i}]");
            let want = buffer.byte_length.0;
            total = total.saturating_add(want);
            if total > crate::input::MAX_INPUT_BYTES {
                return Err(self.err(
                    key,
                    format!(
                        "the buffers add up to more than the {}-byte input limit",
                        crate::input::MAX_INPUT_BYTES
                    ),
                ));
            }
            let mut data = match &buffer.uri {
                Some(uri) => self.read_uri(uri, &format!("{key}.uri"))?,
                None if i == 0 => bin.take().ok_or_else(|| {
                    self.err(&key, "no uri, and the file has no GLB binary chunk")
                })?,
                None => {
                    return Err(self.err(&key, "no uri: only buffer 0 of a GLB is its binary chunk"))
                }
            };
            if (data.len() as u64) < want {
                return Err(self.err(
                    key,
                    format!("holds {} bytes, byteLength says {want}", data.len()),
                ));
            }
            data.truncate(want as usize);
            buffers.push(data);
        }
        Ok(buffers)
    }

    /// The bytes of buffer view `index`.
    fn view(&self, index: usize, key: &str) -> Result<&[u8], SceneError> {
        let view = self
            .root
            .buffer_views
            .get(index)
            .ok_or_else(|| self.err(key, format!("buffer view {index} does not exist")))?;
        let vkey = format!("bufferViews[{index}]");
        let buffer = self.buffers.get(view.buffer.value()).ok_or_else(|| {
            self.err(
                &vkey,
                format!("buffer {} does not exist", view.buffer.value()),
            )
        })?;
        let start = view.byte_offset.map_or(0, |o| o.0);
        let end = start.checked_add(view.byte_length.0);
        match end {
            Some(end) if end <= buffer.len() as u64 => Ok(&buffer[start as usize..end as usize]),
            _ => Err(self.err(
                vkey,
                format!(
                    "bytes {start} + {} run past the end of buffer {} ({} bytes)",
                    view.byte_length.0,
                    view.buffer.value(),
                    buffer.len()
                ),
            )),
        }
    }

    /// Accessor `index` read whole (sparse substitutions applied) as f64 components, with
    /// its number of components per element; at most `max_count` elements, checked before
    /// anything is allocated, and every byte checked to lie in its view.
    fn read_accessor(
        &self,
        index: usize,
        key: &str,
        expect: Expect,
        max_count: usize,
    ) -> Result<(Vec<f64>, usize), SceneError> {
        let acc = self
            .root
            .accessors
            .get(index)
            .ok_or_else(|| self.err(key, format!("accessor {index} does not exist")))?;
        let akey = format!("accessors[{index}]");
        let (Checked::Valid(ct), Checked::Valid(ty)) = (&acc.component_type, &acc.type_) else {
            return Err(self.err(akey, "an invalid componentType or type"));
        };
        let ct = ct.0;
        let (tname, n) = type_name(*ty);
        match expect {
            Expect::Indices => {
                if *ty != Type::Scalar
                    || !matches!(
                        ct,
                        ComponentType::U8 | ComponentType::U16 | ComponentType::U32
                    )
                    || acc.normalized
                {
                    return Err(self.err(
                        key,
                        format!(
                            "indices must be unsigned integer scalars, got {tname} of {}",
                            component_name(ct)
                        ),
                    ));
                }
            }
            Expect::Attribute(types) => {
                if !types.contains(ty) {
                    let names: Vec<&str> = types.iter().map(|&t| type_name(t).0).collect();
                    return Err(
                        self.err(key, format!("expected {}, got {tname}", names.join(" or ")))
                    );
                }
                if ct != ComponentType::F32 && (!acc.normalized || ct == ComponentType::U32) {
                    return Err(self.err(
                        key,
                        format!(
                            "{} components must be normalized (or FLOAT) here",
                            component_name(ct)
                        ),
                    ));
                }
            }
        }
        let count = usize::try_from(acc.count.0).unwrap_or(usize::MAX);
        if count > max_count {
            return Err(self.err(
                key,
                format!("{count} elements: at most {max_count} are read"),
            ));
        }
        let size = component_size(ct);
        let elem = size * n as u64;
        // Every size is checked against the bytes that hold the elements before the values are
        // allocated: a small file cannot ask for a large allocation.
        let mut values = if let Some(view_index) = acc.buffer_view {
            let vi = view_index.value();
            let bytes = self.view(vi, &akey)?;
            let stride = match self.root.buffer_views.get(vi).and_then(|v| v.byte_stride) {
                Some(s) if (s.0 as u64) < elem => {
                    return Err(self.err(
                        format!("bufferViews[{vi}].byteStride"),
                        format!("{} is less than the {elem}-byte element", s.0),
                    ))
                }
                Some(s) => s.0 as u64,
                None => elem,
            };
            let offset = acc.byte_offset.map_or(0, |o| o.0);
            if count > 0 {
                let need = (count as u64 - 1)
                    .checked_mul(stride)
                    .and_then(|x| x.checked_add(offset))
                    .and_then(|x| x.checked_add(elem));
                if need.is_none_or(|need| need > bytes.len() as u64) {
                    return Err(self.err(
                        akey,
                        format!(
                            "{count} elements of {elem} bytes (stride {stride}) from byte \
                             {offset} run past the end of buffer view {vi} ({} bytes)",
                            bytes.len()
                        ),
                    ));
                }
            }
            let mut values = vec![0.0f64; count * n];
            for (e, out) in values.chunks_exact_mut(n).enumerate() {
                let at = (offset + e as u64 * stride) as usize;
                for (c, v) in out.iter_mut().enumerate() {
                    let start = at + c * size as usize;
                    *v = component(ct, &bytes[start..], acc.normalized);
                }
            }
            values
        } else {
            // Zeros with sparse substitutions: no bytes bound the count, so this does.
            let k = acc.sparse.as_ref().map_or(0, |s| s.count.0);
            let limit = (VIEWLESS_ELEMENTS as u64).max(k.saturating_mul(16));
            if count as u64 > limit {
                return Err(self.err(
                    akey,
                    format!(
                        "{count} elements without a bufferView: at most {VIEWLESS_ELEMENTS}, \
                         or 16 per sparse substitution"
                    ),
                ));
            }
            vec![0.0f64; count * n]
        };
        if let Some(sparse) = &acc.sparse {
            let skey = format!("{akey}.sparse");
            let k = usize::try_from(sparse.count.0).unwrap_or(usize::MAX);
            if k > count {
                return Err(self.err(
                    format!("{skey}.count"),
                    format!("{k} substitutions in an accessor of {count} elements"),
                ));
            }
            let Checked::Valid(ict) = &sparse.indices.component_type else {
                return Err(self.err(format!("{skey}.indices.componentType"), "invalid"));
            };
            let ict = ict.0;
            let isize = component_size(ict);
            let ibytes = self.view(sparse.indices.buffer_view.value(), &skey)?;
            let vbytes = self.view(sparse.values.buffer_view.value(), &skey)?;
            let fits = |bytes: &[u8], offset: u64, each: u64| {
                (k as u64)
                    .checked_mul(each)
                    .and_then(|x| x.checked_add(offset))
                    .is_some_and(|end| end <= bytes.len() as u64)
            };
            let (ioff, voff) = (sparse.indices.byte_offset.0, sparse.values.byte_offset.0);
            if !fits(ibytes, ioff, isize) {
                return Err(self.err(
                    format!("{skey}.indices"),
                    "runs past the end of its buffer view",
                ));
            }
            if !fits(vbytes, voff, elem) {
                return Err(self.err(
                    format!("{skey}.values"),
                    "runs past the end of its buffer view",
                ));
            }
            for s in 0..k {
                let at = (ioff + s as u64 * isize) as usize;
                let target = component(ict, &ibytes[at..], false) as usize;
                if target >= count {
                    return Err(self.err(
                        format!("{skey}.indices"),
                        format!("index {target} out of range ({count} elements)"),
                    ));
                }
                for c in 0..n {
                    let at = (voff + s as u64 * elem) as usize + c * size as usize;
                    values[target * n + c] = component(ct, &vbytes[at..], acc.normalized);
                }
            }
        } else if acc.buffer_view.is_none() {
            return Err(self.err(akey, "neither a bufferView nor sparse values"));
        }
        Ok((values, n))
    }

    /// A node's local matrix: `matrix`, or T * R * S.
    fn node_matrix(&self, n: usize) -> Result<DMat4, SceneError> {
        let node = &self.root.nodes[n];
        let key = format!("nodes[{n}]");
        if let Some(m) = node.matrix {
            let m = DMat4::from_cols_array(&m.map(f64::from));
            if !m.is_finite() {
                return Err(self.err(format!("{key}.matrix"), "not finite"));
            }
            return Ok(m);
        }
        let t = DVec3::from(node.translation.unwrap_or([0.0; 3]).map(f64::from));
        let s = DVec3::from(node.scale.unwrap_or([1.0; 3]).map(f64::from));
        let r = node
            .rotation
            .map_or(DVec4::W, |q| DVec4::from(q.0.map(f64::from)));
        if !t.is_finite() {
            return Err(self.err(format!("{key}.translation"), "not finite"));
        }
        if !s.is_finite() {
            return Err(self.err(format!("{key}.scale"), "not finite"));
        }
        let length = r.length();
        if !(length.is_finite() && length > 0.0) {
            return Err(self.err(
                format!("{key}.rotation"),
                format!("not a rotation quaternion: {r}"),
            ));
        }
        // glTF asks for unit quaternions; exporters' rounding is normalised away.
        let q = DQuat::from_vec4(r / length);
        Ok(DMat4::from_scale_rotation_translation(s, q, t))
    }

    /// The default scene's node trees, walked depth first with their world matrices.
    fn walk(&self, loading: &mut Loading) -> Result<Walk, SceneError> {
        let nodes = &self.root.nodes;
        let roots: Vec<usize> = match (&self.root.scene, self.root.scenes.first()) {
            (Some(i), _) => {
                let scene = self
                    .root
                    .scenes
                    .get(i.value())
                    .ok_or_else(|| self.err("scene", "names no scene"))?;
                scene.nodes.iter().map(|n| n.value()).collect()
            }
            (None, Some(first)) => first.nodes.iter().map(|n| n.value()).collect(),
            (None, None) => {
                let mut child = vec![false; nodes.len()];
                for node in nodes {
                    for c in node.children.iter().flatten() {
                        if let Some(flag) = child.get_mut(c.value()) {
                            *flag = true;
                        }
                    }
                }
                (0..nodes.len()).filter(|&n| !child[n]).collect()
            }
        };
        let mut walk = Walk {
            meshes: Vec::new(),
            cameras: Vec::new(),
            lights: Vec::new(),
        };
        let mut seen = vec![false; nodes.len()];
        let mut stack: Vec<(usize, DMat4)> = roots
            .into_iter()
            .rev()
            .map(|n| (n, DMat4::IDENTITY))
            .collect();
        while let Some((n, parent)) = stack.pop() {
            let Some(node) = nodes.get(n) else {
                return Err(self.err("scenes", format!("node {n} does not exist")));
            };
            if std::mem::replace(&mut seen[n], true) {
                return Err(self.err(
                    format!("nodes[{n}]"),
                    "reached twice (a cycle, or a node with two parents): glTF's nodes form trees",
                ));
            }
            let world = parent * self.node_matrix(n)?;
            if let Some(mesh) = node.mesh {
                walk.meshes.push((n, mesh.value(), world));
                if node.skin.is_some() {
                    self.warn(
                        loading,
                        "skins are not applied: skinned meshes are drawn in their node's transform",
                    );
                }
            }
            if let Some(camera) = node.camera {
                walk.cameras.push((n, camera.value(), world));
            }
            let light = node
                .extensions
                .as_ref()
                .and_then(|e| e.khr_lights_punctual.as_ref());
            if let Some(light) = light {
                walk.lights.push((n, light.light.value(), world));
            }
            for child in node.children.iter().flatten().rev() {
                if child.value() >= nodes.len() {
                    return Err(self.err(
                        format!("nodes[{n}].children"),
                        format!("node {} does not exist", child.value()),
                    ));
                }
                stack.push((child.value(), world));
            }
        }
        Ok(walk)
    }

    /// The camera to look through: the one named `name` (camera or node name), else the first
    /// perspective camera in node order, else none.
    fn choose_camera(
        &self,
        walk: &Walk,
        name: Option<&str>,
        loading: &mut Loading,
    ) -> Result<Option<FileCamera>, SceneError> {
        for &(node, index, world) in &walk.cameras {
            let key = format!("cameras[{index}]");
            let camera = self
                .root
                .cameras
                .get(index)
                .ok_or_else(|| self.err(format!("nodes[{node}].camera"), "names no camera"))?;
            if let Some(name) = name {
                let node_name = self.root.nodes[node].name.as_deref();
                if camera.name.as_deref() != Some(name) && node_name != Some(name) {
                    continue;
                }
            }
            let perspective = match (&camera.type_, &camera.perspective) {
                (Checked::Valid(json::camera::Type::Perspective), Some(p)) => p,
                (Checked::Valid(json::camera::Type::Perspective), None) => {
                    return Err(self.err(key, "a perspective camera without perspective"))
                }
                _ => {
                    self.warn(
                        loading,
                        format!("{key}: an orthographic camera is not read (whitted's camera is a pinhole)"),
                    );
                    continue;
                }
            };
            let fov_y = f64::from(perspective.yfov).to_degrees();
            if !(fov_y > 0.0 && fov_y < 180.0) {
                return Err(self.err(
                    format!("{key}.perspective.yfov"),
                    format!(
                        "must be in (0, pi) radians, got {}",
                        show_number(f64::from(perspective.yfov))
                    ),
                ));
            }
            let width = match perspective.aspect_ratio {
                Some(a) if a.is_finite() && (1.0 / 64.0..=64.0).contains(&a) => {
                    Some((f64::from(IMAGE_HEIGHT) * f64::from(a)).round().max(1.0) as u32)
                }
                Some(a) => {
                    self.warn(
                        loading,
                        format!(
                            "{key}.perspective.aspectRatio {a} is not used: the image is square"
                        ),
                    );
                    None
                }
                None => None,
            };
            let linear = DMat3::from_mat4(world);
            let eye = world.transform_point3(DVec3::ZERO);
            let forward = (linear * DVec3::NEG_Z).normalize_or_zero();
            let up = (linear * DVec3::Y).normalize_or_zero();
            let view = Camera {
                eye: Vec3::ZERO,
                look_at: forward.as_vec3(),
                up: up.as_vec3(),
                fov_y: fov_y as f32,
            };
            if let Err(e) = view.validate() {
                return Err(self.err(
                    format!("nodes[{node}]"),
                    format!("its transform makes no camera: {e}"),
                ));
            }
            if !eye.is_finite() {
                return Err(self.err(
                    format!("nodes[{node}]"),
                    "the camera's position is not finite",
                ));
            }
            return Ok(Some(FileCamera {
                eye,
                forward,
                up,
                fov_y: fov_y as f32,
                width,
            }));
        }
        match name {
            None => Ok(None),
            Some(name) => {
                let names: Vec<String> = walk
                    .cameras
                    .iter()
                    .filter_map(|&(node, i, _)| {
                        let c = self.root.cameras.get(i)?.name.as_deref();
                        c.or(self.root.nodes[node].name.as_deref())
                            .map(|n| format!("\"{}\"", quote(n)))
                    })
                    .collect();
                let known = if names.is_empty() {
                    "it has no named camera".to_string()
                } else {
                    format!("it has {}", names.join(", "))
                };
                Err(self.err(
                    "cameras",
                    format!("no perspective camera named \"{}\" ({known})", quote(name)),
                ))
            }
        }
    }

    /// Light `index` of `KHR_lights_punctual` at a node with world matrix `world`, as a GL light
    /// (see the module documentation).
    fn light(
        &self,
        index: usize,
        node: usize,
        world: &DMat4,
        origin: DVec3,
        loading: &mut Loading,
    ) -> Result<Light, SceneError> {
        use json::extensions::scene::khr_lights_punctual::Type as Kind;
        let key = format!("extensions.KHR_lights_punctual.lights[{index}]");
        let light = self
            .root
            .extensions
            .as_ref()
            .and_then(|e| e.khr_lights_punctual.as_ref())
            .and_then(|l| l.lights.get(index))
            .ok_or_else(|| {
                self.err(
                    format!("nodes[{node}].extensions.KHR_lights_punctual.light"),
                    format!("light {index} does not exist"),
                )
            })?;
        let color = DVec3::from(light.color.map(f64::from));
        if !color.is_finite() || color.min_element() < 0.0 {
            return Err(self.err(
                format!("{key}.color"),
                format!("must be finite and >= 0, got {color}"),
            ));
        }
        let intensity = f64::from(light.intensity);
        if !(intensity.is_finite() && intensity >= 0.0) {
            return Err(self.err(
                format!("{key}.intensity"),
                format!("must be finite and >= 0, got {}", show_number(intensity)),
            ));
        }
        let radiance = (color * intensity).as_vec3();
        if !radiance.is_finite() {
            return Err(self.err(
                format!("{key}.intensity"),
                "color * intensity overflows f32",
            ));
        }
        if light.range.is_some() {
            self.warn(
                loading,
                format!("{key}.range is ignored: GL's attenuation has no cut-off distance"),
            );
        }
        let linear = DMat3::from_mat4(*world);
        let position = world.transform_point3(DVec3::ZERO);
        let axis = (linear * DVec3::NEG_Z).normalize_or_zero();
        if axis == DVec3::ZERO || !axis.is_finite() || !position.is_finite() {
            return Err(self.err(
                format!("nodes[{node}]"),
                "its transform gives the light no position or direction",
            ));
        }
        let mut out = Light {
            ambient: Vec3::ZERO,
            diffuse: radiance,
            specular: radiance,
            ..Light::default()
        };
        let Checked::Valid(kind) = &light.type_ else {
            return Err(self.err(format!("{key}.type"), "invalid"));
        };
        match kind {
            Kind::Directional => {
                out.position = (-axis).as_vec3().extend(0.0);
                return Ok(out);
            }
            Kind::Point | Kind::Spot => {
                out.position = local(position, origin).extend(1.0);
                out.attenuation = [0.0, 0.0, 1.0];
                if !out.position.is_finite() {
                    return Err(self.err(
                        format!("nodes[{node}]"),
                        "the light's position is too far for f32",
                    ));
                }
            }
        }
        if *kind == Kind::Spot {
            let spot = light
                .spot
                .as_ref()
                .ok_or_else(|| self.err(format!("{key}.spot"), "missing"))?;
            let (inner, outer) = (
                f64::from(spot.inner_cone_angle),
                f64::from(spot.outer_cone_angle),
            );
            let right = std::f64::consts::FRAC_PI_2;
            if !(outer > 0.0 && outer <= right) {
                return Err(self.err(
                    format!("{key}.spot.outerConeAngle"),
                    format!("must be in (0, pi/2], got {}", show_number(outer)),
                ));
            }
            if !(inner >= 0.0 && inner < outer) {
                return Err(self.err(
                    format!("{key}.spot.innerConeAngle"),
                    format!("must be in [0, outerConeAngle), got {}", show_number(inner)),
                ));
            }
            out.spot_direction = axis.as_vec3().normalize();
            out.spot_cutoff = (outer.to_degrees() as f32).min(90.0);
            let exponent = 0.5f64.ln() / ((inner + outer) * 0.5).cos().ln();
            out.spot_exponent = if exponent.is_finite() {
                exponent.clamp(0.0, 128.0) as f32
            } else {
                128.0
            };
        }
        Ok(out)
    }

    /// Image `index` decoded (once per encoding) into the scene's textures.
    fn image(
        &self,
        index: usize,
        srgb: bool,
        loading: &mut Loading,
    ) -> Result<TextureId, SceneError> {
        let key = format!("images[{index}]");
        let image = self
            .root
            .images
            .get(index)
            .ok_or_else(|| self.err(&key, "does not exist"))?;
        let embedded_key = || {
            let mut name = OsString::from(self.path.as_os_str());
            name.push(format!("#image {index}"));
            PathBuf::from(name)
        };
        match (&image.uri, image.buffer_view) {
            (Some(uri), _) if !uri.starts_with("data:") => {
                let decoded = percent_decode(uri).and_then(|b| String::from_utf8(b).ok());
                let (Some(decoded), None) = (decoded, uri_scheme(uri)) else {
                    // read_uri says what is wrong.
                    return Err(self
                        .read_uri(uri, &format!("{key}.uri"))
                        .err()
                        .unwrap_or_else(|| self.err(&key, "unreadable uri")));
                };
                let file = self.dir().join(decoded);
                loading.textures.get_or_load(&file, srgb).map_err(|e| {
                    self.err(
                        format!("{key}.uri"),
                        format!("{}: {}", file.display(), e.message),
                    )
                })
            }
            (Some(uri), _) => {
                let name = embedded_key();
                let bytes = self.read_uri(uri, &format!("{key}.uri"))?;
                loading
                    .textures
                    .get_or_make(name.clone(), srgb, || {
                        crate::texture::load_texture_bytes(&bytes, &name, srgb)
                    })
                    .map_err(|e| self.err(&key, e.message))
            }
            (None, Some(view)) => {
                let name = embedded_key();
                let bytes = self.view(view.value(), &format!("{key}.bufferView"))?;
                loading
                    .textures
                    .get_or_make(name.clone(), srgb, || {
                        crate::texture::load_texture_bytes(bytes, &name, srgb)
                    })
                    .map_err(|e| self.err(&key, e.message))
            }
            (None, None) => Err(self.err(key, "neither a uri nor a bufferView")),
        }
    }

    /// A material's texture as a [`TextureMap`], with the `TEXCOORD` set it reads.
    fn texture_map(
        &self,
        info: &json::texture::Info,
        key: &str,
        srgb: bool,
        loading: &mut Loading,
    ) -> Result<(TextureMap, u32), SceneError> {
        let ti = info.index.value();
        let texture = self.root.textures.get(ti).ok_or_else(|| {
            self.err(
                format!("{key}.index"),
                format!("texture {ti} does not exist"),
            )
        })?;
        let id = self.image(texture.source.value(), srgb, loading)?;
        let mut map = TextureMap::new(id);
        let mut uv_set = info.tex_coord;
        if let Some(si) = texture.sampler {
            let skey = format!("samplers[{}]", si.value());
            let sampler =
                self.root.samplers.get(si.value()).ok_or_else(|| {
                    self.err(format!("textures[{ti}].sampler"), "names no sampler")
                })?;
            use json::texture::{MagFilter, MinFilter, WrappingMode};
            let min = match &sampler.min_filter {
                Some(Checked::Valid(f)) => Some(*f),
                _ => None,
            };
            let mag = match &sampler.mag_filter {
                Some(Checked::Valid(f)) => Some(*f),
                _ => None,
            };
            map.filter = match min {
                None => Filter::Mipmap,
                Some(MinFilter::Nearest) => Filter::Nearest,
                Some(MinFilter::Linear) => Filter::Linear,
                Some(_) => Filter::Mipmap,
            };
            let mag_wanted = match map.filter {
                Filter::Nearest => MagFilter::Nearest,
                _ => MagFilter::Linear,
            };
            if mag.is_some_and(|m| m != mag_wanted) {
                self.warn(loading, format!("{skey}: the magnification filter is read as the minification filter's ({})", map.filter.name()));
            }
            if matches!(
                min,
                Some(
                    MinFilter::NearestMipmapNearest
                        | MinFilter::LinearMipmapNearest
                        | MinFilter::NearestMipmapLinear
                )
            ) {
                self.warn(
                    loading,
                    format!("{skey}: the mipmap filter is read as LINEAR_MIPMAP_LINEAR"),
                );
            }
            let wrap = |w: &Checked<WrappingMode>| match w {
                Checked::Valid(WrappingMode::ClampToEdge) => (Wrap::ClampToEdge, false),
                Checked::Valid(WrappingMode::MirroredRepeat) => (Wrap::Repeat, true),
                _ => (Wrap::Repeat, false),
            };
            let (s, mirrored_s) = wrap(&sampler.wrap_s);
            let (t, mirrored_t) = wrap(&sampler.wrap_t);
            if mirrored_s || mirrored_t {
                self.warn(
                    loading,
                    format!("{skey}: MIRRORED_REPEAT is read as REPEAT"),
                );
            }
            if s != t {
                self.warn(
                    loading,
                    format!("{skey}: wrapS and wrapT differ: both read as wrapS"),
                );
            }
            map.wrap = s;
        }
        if let Some(tt) = info
            .extensions
            .as_ref()
            .and_then(|e| e.texture_transform.as_ref())
        {
            let tkey = format!("{key}.extensions.KHR_texture_transform");
            let offset = glam::DVec2::from(tt.offset.0.map(f64::from));
            let scale = glam::DVec2::from(tt.scale.0.map(f64::from));
            if !(offset.is_finite() && scale.is_finite()) {
                return Err(self.err(tkey, "offset and scale must be finite"));
            }
            if tt.rotation.0 != 0.0 {
                self.warn(
                    loading,
                    format!("{tkey}.rotation is not supported: ignored"),
                );
            }
            // glTF transforms (u, v); whitted reads (u, 1 - v): t' = 1 - (ov + sv v) with
            // v = 1 - t is sv t + (1 - ov - sv).
            map.scale = scale.as_vec2();
            map.offset = glam::DVec2::new(offset.x, 1.0 - offset.y - scale.y).as_vec2();
            if let Some(set) = tt.tex_coord {
                uv_set = set;
            }
        }
        Ok((map, uv_set))
    }

    /// Material `index` mapped onto GL's (see the module documentation).
    fn material(&self, index: usize, loading: &mut Loading) -> Result<Converted, SceneError> {
        use json::material::AlphaMode;
        let key = format!("materials[{index}]");
        let m = self
            .root
            .materials
            .get(index)
            .ok_or_else(|| self.err(&key, "does not exist"))?;
        let pbr = &m.pbr_metallic_roughness;
        let pkey = format!("{key}.pbrMetallicRoughness");
        let factor = DVec4::from(pbr.base_color_factor.0.map(f64::from));
        let unit = |x: f64| x.is_finite() && (0.0..=1.0).contains(&x);
        if !factor.to_array().iter().all(|&x| unit(x)) {
            return Err(self.err(
                format!("{pkey}.baseColorFactor"),
                format!("each must be in [0, 1], got {factor}"),
            ));
        }
        let metallic = f64::from(pbr.metallic_factor.0);
        if !unit(metallic) {
            return Err(self.err(
                format!("{pkey}.metallicFactor"),
                format!("must be in [0, 1], got {}", show_number(metallic)),
            ));
        }
        let roughness = f64::from(pbr.roughness_factor.0);
        if !unit(roughness) {
            return Err(self.err(
                format!("{pkey}.roughnessFactor"),
                format!("must be in [0, 1], got {}", show_number(roughness)),
            ));
        }
        let emissive = DVec3::from(m.emissive_factor.0.map(f64::from));
        if !emissive.is_finite() || emissive.min_element() < 0.0 {
            return Err(self.err(
                format!("{key}.emissiveFactor"),
                format!("must be finite and >= 0, got {emissive}"),
            ));
        }
        let ext = m.extensions.as_ref();
        let transmission = match ext.and_then(|e| e.transmission.as_ref()) {
            Some(t) => {
                let f = f64::from(t.transmission_factor.0);
                if !unit(f) {
                    return Err(self.err(
                        format!("{key}.extensions.KHR_materials_transmission.transmissionFactor"),
                        format!("must be in [0, 1], got {}", show_number(f)),
                    ));
                }
                if t.transmission_texture.is_some() {
                    self.warn(
                        loading,
                        format!("{key}: the transmission texture is not read"),
                    );
                }
                f
            }
            None => 0.0,
        };
        let ior = match ext.and_then(|e| e.ior.as_ref()) {
            Some(i) => {
                let ior = f64::from(i.ior.0);
                if !(ior.is_finite() && (ior >= 1.0 || ior == 0.0)) {
                    return Err(self.err(
                        format!("{key}.extensions.KHR_materials_ior.ior"),
                        format!("must be >= 1 (or 0), got {}", show_number(ior)),
                    ));
                }
                if ior == 0.0 {
                    self.warn(loading, format!("{key}: ior 0 is read as 1.5"));
                    1.5
                } else {
                    ior
                }
            }
            None if transmission > 0.0 => 1.5,
            None => 1.0,
        };
        let mode = match &m.alpha_mode {
            Checked::Valid(mode) => *mode,
            Checked::Invalid => return Err(self.err(format!("{key}.alphaMode"), "invalid")),
        };
        let a = if mode == AlphaMode::Blend {
            factor.w
        } else {
            1.0
        };
        let b = factor.truncate();
        let (mm, t) = (metallic, transmission);
        let diffuse = a * b * (1.0 - mm) * (1.0 - t);
        let ambient = a * b * (mm + (1.0 - mm) * (1.0 - t));
        let specular = a * DVec3::splat(0.04).lerp(b, mm);
        let alpha = roughness * roughness;
        let shininess = if alpha > 0.0 {
            (2.0 / (alpha * alpha) - 2.0).clamp(1.0, 128.0)
        } else {
            128.0
        };
        let transparency = DVec3::splat(1.0 - a) + a * t * (1.0 - mm) * b;
        let mut material = Material {
            name: m
                .name
                .clone()
                .unwrap_or_else(|| format!("material {index}")),
            ambient: ambient.as_vec3(),
            diffuse: diffuse.as_vec3(),
            specular: specular.as_vec3(),
            emission: (a * emissive).as_vec3(),
            shininess: shininess as f32,
            transparency: transparency.as_vec3(),
            ior: ior as f32,
            color_material: ColorMaterial::AmbientAndDiffuse,
            ..Material::default()
        };
        let mut uv_set = 0;
        let mut invisible = false;
        let cutoff = f64::from(m.alpha_cutoff.as_ref().map_or(0.5, |c| c.0));
        if mode == AlphaMode::Mask && !(cutoff.is_finite() && cutoff >= 0.0) {
            return Err(self.err(
                format!("{key}.alphaCutoff"),
                format!("must be >= 0, got {}", show_number(cutoff)),
            ));
        }
        if let Some(info) = &pbr.base_color_texture {
            let (map, set) =
                self.texture_map(info, &format!("{pkey}.baseColorTexture"), true, loading)?;
            material.maps.diffuse = Some(map);
            uv_set = set;
            if mode == AlphaMode::Mask {
                material.maps.alpha = self.cutout(map, factor.w, cutoff, loading)?;
            }
            if mode == AlphaMode::Blend
                && loading
                    .textures
                    .get(map.texture)
                    .is_some_and(|t| t.has_alpha)
            {
                self.warn(
                    loading,
                    format!("{key}: BLEND reads baseColorFactor's alpha only, not the texture's"),
                );
            }
        }
        if mode == AlphaMode::Mask && material.maps.alpha.is_none() && factor.w < cutoff {
            invisible = true;
        }
        for (what, present) in [
            (
                "metallic-roughness",
                pbr.metallic_roughness_texture.is_some(),
            ),
            ("normal", m.normal_texture.is_some()),
            ("occlusion", m.occlusion_texture.is_some()),
            ("emissive", m.emissive_texture.is_some()),
        ] {
            if present {
                self.warn(loading, format!("{key}: the {what} texture is not read"));
            }
        }
        Ok(Converted {
            material,
            base: b,
            uv_set,
            invisible,
        })
    }

    /// MASK's cutout from the base colour texture `map`: the texture itself when glTF's test
    /// is GL's (`alpha >= 0.5`), else a copy whose alpha is scaled by `0.5 * factor / cutoff`;
    /// `None` when the texture has no alpha (the factor alone decides).
    fn cutout(
        &self,
        map: TextureMap,
        factor: f64,
        cutoff: f64,
        loading: &mut Loading,
    ) -> Result<Option<TextureMap>, SceneError> {
        let Some(base) = loading.textures.get(map.texture).cloned() else {
            return Ok(None);
        };
        if !base.has_alpha {
            return Ok(None);
        }
        if factor == 1.0 && cutoff == 0.5 {
            return Ok(Some(map));
        }
        if cutoff <= 0.0 {
            // Every alpha passes a cutoff of 0.
            return Ok(None);
        }
        let scale = 0.5 * factor / cutoff;
        let mut key = base.file.clone().into_os_string();
        key.push(format!(" alpha x {scale}"));
        let level = &base.levels[0];
        let texels: Vec<[u16; 4]> = level
            .texels
            .iter()
            .map(|&[r, g, b, a]| [r, g, b, (f64::from(a) * scale).round().min(65535.0) as u16])
            .collect();
        let made = Texture::from_texels(
            PathBuf::from(&key),
            base.srgb,
            level.width,
            level.height,
            texels,
        );
        if !made.has_alpha {
            return Ok(None);
        }
        let id = loading
            .textures
            .get_or_make(PathBuf::from(key), base.srgb, || Ok(made))?;
        Ok(Some(TextureMap { texture: id, ..map }))
    }

    /// Every primitive of every node's mesh: baked by the node's world matrix (on top of
    /// `outer`), or, for a mesh [`INSTANCE_MIN_USES`] or more nodes draw (every mesh when
    /// `share_all`), read once in the mesh's own coordinates and placed per node. The shared
    /// primitives come first, then the pieces in node order; nodes with a singular transform
    /// are skipped with a warning.
    fn gather(
        &self,
        walk: &Walk,
        outer: DMat4,
        share_all: bool,
        loading: &mut Loading,
    ) -> Result<(Vec<WorldPart>, Vec<Gathered>), SceneError> {
        let drawable = |world: &DMat4| {
            let det = DMat3::from_mat4(*world).determinant();
            (det.is_finite() && det != 0.0).then_some(det)
        };
        // How many nodes draw each mesh: the line between baked and instanced.
        let mut uses = vec![0usize; self.root.meshes.len()];
        for &(_, mesh_index, world) in &walk.meshes {
            if let (Some(count), Some(_)) = (uses.get_mut(mesh_index), drawable(&(outer * world))) {
                *count += 1;
            }
        }
        let mut materials: HashMap<usize, Converted> = HashMap::new();
        let mut shared: Vec<WorldPart> = Vec::new();
        let mut shared_of: HashMap<usize, Vec<usize>> = HashMap::new();
        let mut gathered: Vec<Gathered> = Vec::new();
        let mut budget = (MAX_GLTF_VERTICES, MAX_GLTF_TRIANGLES);
        for &(node, mesh_index, world) in &walk.meshes {
            let world = outer * world;
            let mkey = format!("meshes[{mesh_index}]");
            let mesh = self.root.meshes.get(mesh_index).ok_or_else(|| {
                self.err(
                    format!("nodes[{node}].mesh"),
                    format!("mesh {mesh_index} does not exist"),
                )
            })?;
            let Some(det) = drawable(&world) else {
                self.warn(loading, format!("nodes[{node}]: a singular transform (a zero scale) flattens {mkey}: not drawn"));
                continue;
            };
            let share = share_all || uses[mesh_index] >= INSTANCE_MIN_USES;
            if share {
                if let Some(parts) = shared_of.get(&mesh_index) {
                    gathered.extend(
                        parts
                            .iter()
                            .map(|&part| Gathered::Use { part, world, node }),
                    );
                    continue;
                }
            }
            // Read once in the mesh's own coordinates when shared, else placed by `world`.
            let (placing, placing_det) = if share {
                (DMat4::IDENTITY, 1.0)
            } else {
                (world, det)
            };
            let mut parts = Vec::new();
            for (p, prim) in mesh.primitives.iter().enumerate() {
                let key = format!("{mkey}.primitives[{p}]");
                let converted = match prim.material {
                    Some(i) => {
                        let i = i.value();
                        match materials.entry(i) {
                            Entry::Occupied(e) => Some(e.get().clone()),
                            Entry::Vacant(e) => Some(e.insert(self.material(i, loading)?).clone()),
                        }
                    }
                    None => None,
                };
                if converted.as_ref().is_some_and(|c| c.invisible) {
                    continue;
                }
                let part = self.primitive(
                    prim,
                    &key,
                    &placing,
                    placing_det,
                    converted,
                    &mut budget,
                    loading,
                )?;
                let Some(part) = part else { continue };
                if share {
                    shared.push(part);
                    parts.push(shared.len() - 1);
                    gathered.push(Gathered::Use {
                        part: shared.len() - 1,
                        world,
                        node,
                    });
                } else {
                    gathered.push(Gathered::Baked(Box::new(part)));
                }
            }
            if share {
                shared_of.insert(mesh_index, parts);
            }
        }
        if gathered.is_empty() {
            return Err(SceneError::new(
                &self.path,
                "the glTF scene has no triangles",
            ));
        }
        Ok((shared, gathered))
    }

    /// The shared primitives as meshes in their own coordinates: the file's f32 numbers.
    fn shared_meshes(&self, shared: Vec<WorldPart>) -> Result<Vec<SharedPart>, SceneError> {
        shared
            .into_iter()
            .map(|part| {
                let mut mesh = part.mesh;
                mesh.positions = part.positions.iter().map(|p| p.as_vec3()).collect();
                if let Some(i) = mesh.positions.iter().position(|p| !p.is_finite()) {
                    return Err(SceneError::new(
                        &self.path,
                        format!("vertex {i} of a mesh lies too far from the origin for f32"),
                    ));
                }
                Ok((Arc::new(mesh), part.material))
            })
            .collect()
    }

    /// Every primitive of every mesh a node draws, placed by `transform` on top of the node
    /// transforms relative to `origin` (see [`load_gltf_placed`]): baked, or instanced where
    /// two or more nodes draw one mesh.
    fn parts(
        &self,
        walk: &Walk,
        transform: &Transform,
        origin: Origin,
        loading: &mut Loading,
    ) -> Result<PlacedPieces, SceneError> {
        let (shared, gathered) = self.gather(walk, transform.matrix(), false, loading)?;
        // An instance's bounds are its mesh's box, placed: its corners, so the time they take
        // grows with the nodes, not with the nodes times the vertices.
        let boxes: Vec<[DVec3; 8]> = shared
            .iter()
            .map(|p| crate::obj::box_corners(crate::obj::bounds(p.positions.iter().copied())))
            .collect();
        let points = gathered
            .iter()
            .flat_map(|g| -> Box<dyn Iterator<Item = DVec3> + '_> {
                match g {
                    Gathered::Baked(part) => Box::new(part.positions.iter().copied()),
                    Gathered::Use { part, world, .. } => {
                        Box::new(boxes[*part].iter().map(move |&p| world.transform_point3(p)))
                    }
                }
            });
        let (origin, framed) = crate::obj::resolve_origin(origin, &Transform::default(), points);
        let mut pieces = Vec::with_capacity(gathered.len());
        for g in gathered {
            match g {
                Gathered::Baked(part) => {
                    let mut mesh = part.mesh;
                    mesh.positions = part.positions.iter().map(|&p| local(p, origin)).collect();
                    if let Some(i) = mesh.positions.iter().position(|p| !p.is_finite()) {
                        return Err(SceneError::new(
                            &self.path,
                            format!("vertex {i} of a mesh lies too far from the origin for f32"),
                        ));
                    }
                    pieces.push(Piece::Baked(Box::new((mesh, part.material))));
                }
                Gathered::Use { part, world, node } => match to_scene(&world, origin) {
                    Some(to_scene) => pieces.push(Piece::Instance(part, to_scene)),
                    None => self.warn(loading, not_invertible(node)),
                },
            }
        }
        if pieces.is_empty() {
            return Err(SceneError::new(
                &self.path,
                "the glTF scene has no triangles",
            ));
        }
        let shared = self.shared_meshes(shared)?;
        Ok((Pieces { shared, pieces }, origin, framed))
    }

    /// One primitive placed by `world` (determinant `det`), or `None` when it draws no
    /// triangles (a skipped mode, only degenerate triangles).
    #[allow(clippy::too_many_arguments)]
    fn primitive(
        &self,
        prim: &json::mesh::Primitive,
        key: &str,
        world: &DMat4,
        det: f64,
        converted: Option<Converted>,
        budget: &mut (usize, usize),
        loading: &mut Loading,
    ) -> Result<Option<WorldPart>, SceneError> {
        let mode = match &prim.mode {
            Checked::Valid(mode) => *mode,
            Checked::Invalid => return Err(self.err(format!("{key}.mode"), "invalid")),
        };
        let skipped = match mode {
            Mode::Points => Some("POINTS"),
            Mode::Lines => Some("LINES"),
            Mode::LineLoop => Some("LINE_LOOP"),
            Mode::LineStrip => Some("LINE_STRIP"),
            Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan => None,
        };
        if let Some(name) = skipped {
            self.warn(
                loading,
                format!("{key}: mode {name} skipped: whitted draws triangles"),
            );
            return Ok(None);
        }
        if prim.targets.as_ref().is_some_and(|t| !t.is_empty()) {
            self.warn(
                loading,
                format!("{key}: morph targets are not applied: the base shape is drawn"),
            );
        }
        let attribute = |s: Semantic| prim.attributes.get(&Checked::Valid(s)).map(|i| i.value());
        let pkey = format!("{key}.attributes.POSITION");
        let position = attribute(Semantic::Positions).ok_or_else(|| self.err(&pkey, "missing"))?;
        let (flat, _) =
            self.read_accessor(position, &pkey, Expect::Attribute(&[Type::Vec3]), budget.0)?;
        let count = flat.len() / 3;
        let object: Vec<DVec3> = flat.chunks_exact(3).map(DVec3::from_slice).collect();
        drop(flat);
        if let Some(i) = object.iter().position(|p| !p.is_finite()) {
            return Err(self.err(pkey, format!("vertex {i} is not finite ({})", object[i])));
        }
        let corners: Vec<u32> = match prim.indices {
            Some(acc) => {
                let ikey = format!("{key}.indices");
                let (values, _) = self.read_accessor(
                    acc.value(),
                    &ikey,
                    Expect::Indices,
                    budget.1.saturating_mul(3).saturating_add(2),
                )?;
                let mut corners = Vec::with_capacity(values.len());
                for v in values {
                    if v as usize >= count {
                        return Err(
                            self.err(ikey, format!("index {v} out of range ({count} vertices)"))
                        );
                    }
                    corners.push(v as u32);
                }
                corners
            }
            None => (0..count as u32).collect(),
        };
        let mut indices: Vec<[u32; 3]> = Vec::new();
        match mode {
            Mode::TriangleStrip => {
                for k in 0..corners.len().saturating_sub(2) {
                    let c = &corners[k..k + 3];
                    indices.push(if k % 2 == 0 {
                        [c[0], c[1], c[2]]
                    } else {
                        [c[1], c[0], c[2]]
                    });
                }
            }
            Mode::TriangleFan => {
                for k in 1..corners.len().saturating_sub(1) {
                    indices.push([corners[0], corners[k], corners[k + 1]]);
                }
            }
            _ => {
                let left = corners.chunks_exact(3).remainder().len();
                if left > 0 {
                    self.warn(
                        loading,
                        format!(
                            "{key}: {} indices is not a multiple of 3: the last {left} ignored",
                            corners.len()
                        ),
                    );
                }
                indices.extend(corners.chunks_exact(3).map(|c| [c[0], c[1], c[2]]));
            }
        }
        drop(corners);
        indices.retain(|&[a, b, c]| a != b && b != c && a != c);
        if indices.is_empty() {
            return Ok(None);
        }
        if count > budget.0 || indices.len() > budget.1 {
            return Err(self.err(key, format!("the file places more than {MAX_GLTF_VERTICES} vertices or {MAX_GLTF_TRIANGLES} triangles")));
        }
        budget.0 -= count;
        budget.1 -= indices.len();
        let positions: Vec<DVec3> = object.iter().map(|&p| world.transform_point3(p)).collect();
        drop(object);
        if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
            return Err(self.err(
                format!("{key}.attributes.POSITION"),
                format!("vertex {i} is not finite after its node transforms"),
            ));
        }
        if det < 0.0 {
            // Keeping the third corner, GL's provoking vertex (see `Transform::orient_mesh`).
            for t in &mut indices {
                t.swap(0, 1);
            }
        }
        // Computed from the placed f64 positions relative to the first vertex, so as precise
        // as the mesh is small wherever it lies; and with the final winding.
        let first = positions[0];
        let relative: Vec<Vec3> = positions.iter().map(|&p| (p - first).as_vec3()).collect();
        let mut normals = compute_vertex_normals(&relative, &indices);
        drop(relative);
        if let Some(acc) = attribute(Semantic::Normals) {
            let nkey = format!("{key}.attributes.NORMAL");
            let (flat, _) =
                self.read_accessor(acc, &nkey, Expect::Attribute(&[Type::Vec3]), count)?;
            if flat.len() != 3 * count {
                return Err(self.err(
                    nkey,
                    format!("{} normals for {count} vertices", flat.len() / 3),
                ));
            }
            let inverse_transpose = DMat3::from_mat4(*world).inverse().transpose();
            for (out, n) in normals.iter_mut().zip(flat.chunks_exact(3)) {
                let n = (inverse_transpose * DVec3::from_slice(n))
                    .normalize_or_zero()
                    .as_vec3();
                // Zero or unusable normals keep the computed one.
                if n != Vec3::ZERO && n.is_finite() {
                    *out = n.normalize();
                }
            }
        }
        let uv_set = converted.as_ref().map_or(0, |c| c.uv_set);
        let uvs = match attribute(Semantic::TexCoords(uv_set)) {
            Some(acc) => {
                let ukey = format!("{key}.attributes.TEXCOORD_{uv_set}");
                let (flat, _) =
                    self.read_accessor(acc, &ukey, Expect::Attribute(&[Type::Vec2]), count)?;
                if flat.len() != 2 * count {
                    return Err(self.err(
                        ukey,
                        format!("{} coordinates for {count} vertices", flat.len() / 2),
                    ));
                }
                let uvs: Vec<Vec2> = flat
                    .chunks_exact(2)
                    .map(|c| Vec2::new(c[0] as f32, (1.0 - c[1]) as f32))
                    .collect();
                if let Some(i) = uvs.iter().position(|uv| !uv.is_finite()) {
                    return Err(self.err(ukey, format!("coordinate {i} is not finite")));
                }
                uvs
            }
            None => {
                if converted
                    .as_ref()
                    .is_some_and(|c| c.material.maps.diffuse.is_some())
                {
                    self.warn(
                        loading,
                        format!("{key}: no TEXCOORD_{uv_set} for its texture: it reads (0, 0)"),
                    );
                }
                Vec::new()
            }
        };
        let colors = match attribute(Semantic::Colors(0)) {
            Some(acc) => {
                let ckey = format!("{key}.attributes.COLOR_0");
                let (flat, n) = self.read_accessor(
                    acc,
                    &ckey,
                    Expect::Attribute(&[Type::Vec3, Type::Vec4]),
                    count,
                )?;
                if flat.len() != n * count {
                    return Err(self.err(
                        ckey,
                        format!("{} colours for {count} vertices", flat.len() / n),
                    ));
                }
                let base = converted.as_ref().map_or(DVec3::ONE, |c| c.base);
                let mut clamped = false;
                let colors: Vec<Vec3> = flat
                    .chunks_exact(n)
                    .map(|c| {
                        let raw = DVec3::new(c[0], c[1], c[2]);
                        let kept = raw.clamp(DVec3::ZERO, DVec3::ONE);
                        clamped |= kept != raw;
                        (kept * base).as_vec3()
                    })
                    .collect();
                if let Some(i) = colors.iter().position(|c| !c.is_finite()) {
                    return Err(self.err(ckey, format!("colour {i} is not finite")));
                }
                if clamped {
                    self.warn(loading, format!("{ckey}: colours outside [0, 1] clamped"));
                }
                colors
            }
            None => Vec::new(),
        };
        Ok(Some(WorldPart {
            positions,
            mesh: Mesh {
                positions: Vec::new(),
                normals,
                indices,
                colors,
                uvs,
            },
            material: converted.map(|c| c.material),
        }))
    }
}

/// The `gltf` crate's validation (indices in range, enumerations known, required extensions
/// supported), its first problem as an error at its JSON path.
fn validate(root: &json::Root, path: &Path) -> Result<(), SceneError> {
    // The crate's POSITION check indexes `accessors` without a bounds check: checked first.
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            if let Some(i) = prim.attributes.get(&Checked::Valid(Semantic::Positions)) {
                if i.value() >= root.accessors.len() {
                    return Err(SceneError {
                        file: path.to_path_buf(),
                        line: None,
                        key: Some(format!("meshes[{m}].primitives[{p}].attributes.POSITION")),
                        message: format!("accessor {} does not exist", i.value()),
                    });
                }
            }
        }
    }
    let mut problems: Vec<(String, json::validation::Error)> = Vec::new();
    let ran = catch_unwind(AssertUnwindSafe(|| {
        root.validate(
            root,
            json::Path::new,
            &mut |p: &dyn Fn() -> json::Path, e| {
                problems.push((plain_path(p().as_str()), e));
            },
        )
    }));
    if ran.is_err() {
        return Err(SceneError::new(
            path,
            "the glTF validator failed on this file (malformed glTF)",
        ));
    }
    // whitted computes the bounds itself: POSITION's min and max (which glTF requires) may be
    // missing.
    problems.retain(|(p, _)| {
        !(p.contains(".attributes.POSITION.min") || p.contains(".attributes.POSITION.max"))
    });
    let Some((key, error)) = problems.first() else {
        return Ok(());
    };
    use json::validation::Error as E;
    let what = match error {
        E::IndexOutOfBounds => "index out of range",
        E::Invalid => "invalid value",
        E::Missing => "missing",
        E::Oversize => "too large for this machine",
        E::Unsupported => "a required extension whitted does not read",
    };
    let more = match problems.len() - 1 {
        0 => String::new(),
        n => format!(" (and {n} more problems)"),
    };
    let (key, value) = match key.split_once(" = ") {
        Some((k, v)) => (k.to_string(), format!(" {}", quote(v))),
        None => (key.clone(), String::new()),
    };
    Err(SceneError {
        file: path.to_path_buf(),
        line: None,
        key: Some(if key.is_empty() { "(root)".into() } else { key }),
        message: format!("{what}{value}{more}"),
    })
}
