//! The TOML scene format: serde's raw view of the file, then conversion and validation into the
//! [`Scene`] model, with every error located by line and key path.
//!
//! Errors are located in `toml_edit`'s parse of the same text, which gives every key and value
//! its byte range: a syntax error's span gives its line; a serde error (unknown key, wrong type,
//! missing key) gives a span, located as the deepest key or value covering it; a validation
//! error names its key path, located on that key's line (an array element's first line, or the
//! line of the deepest prefix written in the file when the key itself is absent).
//!
//! Keys follow OpenGL's names so code ports by name. Defaults are OpenGL's where OpenGL has one.
//! Relative paths are resolved against the scene file's directory.
//!
//! ```toml
//! [camera]      # eye, look_at (both required), up = [0, 1, 0], fov_y = 45 (vertical, degrees)
//! [image]       # width = 512, height = 512, background = [0, 0, 0],
//!               # encoding = "linear" | "srgb", samples = 1
//! [lighting]    # ambient = 0.2 grey, local_viewer = false, two_sided = false,
//!               # shading = "phong" | "gouraud" | "flat" | "flat_provoking",
//!               # specular = "blinn" | "phong", shadows = true, max_depth = 5,
//!               # transparent_shadows = true, adaptive_threshold = 1/512,
//!               # fresnel = "exact" | "schlick", shadow_terminator = true,
//!               # color_control = "single" | "separate", ray_differentials = true
//! [[lights]]    # position = [0, 0, 1, 0], ambient = [0, 0, 0], diffuse = [1, 1, 1],
//!               # specular = [1, 1, 1], spot_direction = [0, 0, -1], spot_exponent = 0,
//!               # spot_cutoff = 180, attenuation = [1, 0, 0]
//! [materials.NAME]  # ambient = 0.2, diffuse = 0.8, specular = 0, emission = 0, shininess = 0,
//!                   # reflectivity = 0, transparency = 0, ior = 1,
//!                   # color_material = "ambient_and_diffuse", diffuse_map, ambient_map,
//!                   # specular_map, shininess_map, alpha_map, bump_map, normal_map =
//!                   # "file.png" or
//!                   # { file, filter = "mipmap" | "linear" | "nearest",
//!                   #   wrap = "repeat" | "clamp_to_edge", offset = [0, 0], scale = [1, 1],
//!                   #   encoding = "linear" | "srgb" }, bump_scale = 1
//! [[objects]]   # mesh = "file.obj" (or .ply, .gltf, .glb: its meshes and materials) or
//!               # sphere = { center = [0, 0, 0], radius = 1 },
//!               # material = "NAME", translate = [x, y, z], scale = s or [sx, sy, sz],
//!               # rotate = [rx, ry, rz] (degrees; see the `transform` module)
//! [animation]   # frames = [first, last] (inclusive), fps = 24
//! [[camera.keys]]   # frame = N or time = seconds; any of eye, look_at, up, fov_y
//! [[objects.keys]]  # frame = N or time = seconds; any of translate, rotate, scale
//! [[lights.keys]]   # frame = N or time = seconds; position = [x, y, z]
//!                   # (the camera, an object and a light also take
//!                   # interpolation = "linear" | "catmull_rom" for all their keys)
//! ```
//!
//! - A colour is 3 numbers, or 4 (the alpha is ignored), or 1 number meaning grey; this holds
//!   for every colour key (material, light, lighting ambient, background) and for
//!   `reflectivity` / `transparency`.
//! - Without a `[camera]` section the camera frames the bounds of all objects (as
//!   [`crate::frame_bounds`] with `fov_y` 45). Without any `[[lights]]` one headlight is added:
//!   a directional light from the camera's side, position `(normalize(eye - look_at), 0)`, with
//!   the default light colours.
//! - Without `material`, a mesh uses its MTL materials and a sphere (or a mesh part without an
//!   MTL material) uses [`Material::default`] (OpenGL's default material, pushed once).
//!   Materials are listed TOML materials first (in file order), then MTL materials, in the order
//!   met, then the default material if used.
//! - Shininess may be any value >= 0 (OpenGL itself stops at 128).
//! - Objects naming one mesh file (the same canonicalised path) [`INSTANCE_MIN_USES`] (two) or
//!   more times share it: the file is read once, in its own coordinates, and each object adds,
//!   per part, a [`Shape::Instance`] of the shared mesh placed by its transform (relative to
//!   the origin, rounded to f32 once). The file's materials are pushed once for all of them;
//!   an object's `material` still overrides. A file named once is baked, as before. A glTF
//!   named so places every node's mesh by the object's transform times the node's. A
//!   transform f32 cannot invert (a uniform scale below about 1.4e-13 or above about 7e12:
//!   its f32 determinant underflows or overflows) is an error at its key.
//!
//! # Animation
//!
//! ```toml
//! [animation]
//! frames = [0, 47]             # the frames rendered by default, both included
//! fps = 24                     # what a key's `time` (seconds) is multiplied by
//!
//! [camera]
//! eye = [0, 1, 5]              # static values, used where no key names the component
//! look_at = [0, 0, 0]
//! interpolation = "catmull_rom"
//! [[camera.keys]]
//! frame = 0
//! eye = [0, 1, 5]
//! [[camera.keys]]
//! time = 2.0                   # frame 48 at 24 fps
//! eye = [5, 1, 0]
//!
//! [[objects]]
//! mesh = "bunny.obj"
//! [[objects.keys]]
//! frame = 24
//! rotate = [0, 180, 0]
//!
//! [[lights]]
//! position = [0, 5, 0, 1]
//! [[lights.keys]]
//! frame = 10
//! position = [1, 5, 0]
//! ```
//!
//! - A key gives `frame` (fractional frames are allowed) or `time`, not both, in
//!   0..=[`MAX_FRAME`](crate::animation::MAX_FRAME) frames, and names at least one
//!   component. The keys of one owner (the camera, an object, a light) have strictly
//!   increasing frames.
//! - Each component is its own track ([`Track`]), made of the keys that name it, held at its
//!   first key before it and at its last after it; a component no key names keeps the
//!   owner's static value. `interpolation` (per owner, default `"linear"`) is one of
//!   [`crate::Interpolation`]'s, the spline's formula in [`crate::animation`].
//! - The camera's `eye` and `look_at` may be left out when keys name them (the first key's
//!   value is then the static one). An object's `rotate` keys are degrees per axis,
//!   interpolated per angle; its transform at a frame is `T * Rz * Ry * Rx * S` of the
//!   posed components in f64, composed with what its file puts under it (a glTF node's
//!   matrix) as for a static object. A `scale` key is non-zero on every axis, and uniform
//!   for a sphere. A light's keys are points: only a positional light (w != 0) moves.
//! - Every mesh part of an animated object is a [`Shape::Instance`] (even of a file named
//!   once), so a pose changes only its transform; the other objects load as without
//!   animation.
//! - Without `frames`, the range runs from the first key's frame (rounded down) to the last
//!   key's (rounded up). The loaded scene is posed at the range's first frame; every other
//!   frame is [`Scene::pose`]'s.

use std::collections::hash_map::{Entry, HashMap};
use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{DVec3, Vec2, Vec3, Vec4};
use serde::de::{self, Deserialize, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize as DeriveDeserialize;

use crate::anchor::{local, Anchor};
use crate::animation::{Animation, CameraTracks, ObjectParts, ObjectTracks, PoseError, Track};
use crate::camera::{frame_bounds, headlight, scene_bounds};
use crate::error::{line_of, show_number, SceneError};
use crate::loading::Loading;
use crate::model::{
    Camera, ColorControl, ColorMaterial, Encoding, FaceMaterial, FresnelModel, ImageSettings,
    Instance, Light, Lighting, Material, MaterialId, Object, Scene, ShadingMode, Shape,
    SpecularModel, Sphere,
};
use crate::model::{MAX_DEPTH, MAX_SAMPLES};
use crate::obj::{Piece, Pieces, SharedFile};
use crate::texture::{Filter, TextureId, TextureMap, TextureSet, Wrap};
use crate::transform::{to_scene, Transform, INSTANCE_MIN_USES};

mod keys;
use keys::{ObjectKeys, RawAnimation, RawCameraKey, RawLightKey, RawObjectKey};

/// The largest width or height accepted.
pub const MAX_IMAGE_SIDE: i64 = 65535;
/// The largest pixel count accepted, 2^26.
pub const MAX_IMAGE_PIXELS: i64 = 1 << 26;

/// The default image settings: 512x512, black background, linear encoding, 1 sample.
pub(crate) fn default_image() -> ImageSettings {
    ImageSettings {
        width: 512,
        height: 512,
        background: Vec3::ZERO,
        encoding: Encoding::Linear,
        samples: 1,
    }
}

/// Parses a TOML scene. `file` names the scene in error messages, and relative mesh paths are
/// resolved against its parent directory.
pub fn parse_toml(text: &str, file: &Path) -> Result<Scene, SceneError> {
    parse_toml_with(text, file, Anchor::World)
}

/// [`parse_toml`] with positions relative to `anchor` (see [`crate::load_with`]).
pub fn parse_toml_with(text: &str, file: &Path, anchor: Anchor) -> Result<Scene, SceneError> {
    // Parsed twice by the same parser (toml 0.8 parses with toml_edit 0.22): here for the
    // spans, then inside `toml::from_str` for serde.
    let parsed = toml_edit::ImDocument::parse(text).map_err(|e| {
        let mut err = SceneError::new(file, one_line(e.message()));
        err.line = e.span().map(|s| line_of(text, s.start));
        err
    })?;
    let doc = Doc { text, file, parsed };
    let raw: RawScene = toml::from_str(text).map_err(|e| {
        let mut err = SceneError::new(file, one_line(e.message()));
        if let Some(span) = e.span() {
            err.line = Some(line_of(text, span.start));
            err.key = doc.path_at(span.start).map(|p| p.to_string());
        }
        err
    })?;
    doc.convert(raw, anchor)
}

/// toml's messages span several lines ("invalid table header\nexpected `.`, `]`"); whitted's
/// errors are one line each.
fn one_line(message: &str) -> String {
    let joined = message
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ");
    // toml has no words for some lexical errors (a bare CR or a NUL in a comment).
    if joined.is_empty() {
        String::from("invalid TOML: a control character where none is allowed")
    } else {
        joined
    }
}

// ----- locating errors: toml_edit's parse of the file, every key and value with its span -----

/// One step of a key path.
#[derive(Clone, Debug, PartialEq)]
enum Seg {
    Key(String),
    Index(usize),
}

/// A key path such as `lights[0].spot_cutoff`.
#[derive(Clone, Debug, Default)]
struct KeyPath(Vec<Seg>);

impl KeyPath {
    fn push(&self, seg: Seg) -> KeyPath {
        let mut p = self.clone();
        p.0.push(seg);
        p
    }
    fn key(&self, k: &str) -> KeyPath {
        self.push(Seg::Key(k.to_string()))
    }
    fn index(&self, i: usize) -> KeyPath {
        self.push(Seg::Index(i))
    }
}

impl fmt::Display for KeyPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, seg) in self.0.iter().enumerate() {
            match seg {
                Seg::Key(k) if i == 0 => write!(f, "{k}")?,
                Seg::Key(k) => write!(f, ".{k}")?,
                Seg::Index(n) => write!(f, "[{n}]")?,
            }
        }
        Ok(())
    }
}

/// A node of toml_edit's document, the ways TOML writes a table or an array seen alike: a
/// `[table]`, a dotted key's table (`sphere.radius = 1`) or an implicit one (`materials` in
/// `[materials.red]`); an inline table; an `[[array of tables]]`; any other value (an array,
/// or a leaf: string, number, boolean, datetime).
#[derive(Clone, Copy)]
enum Node<'a> {
    Table(&'a toml_edit::Table),
    Inline(&'a toml_edit::InlineTable),
    Tables(&'a toml_edit::ArrayOfTables),
    Value(&'a toml_edit::Value),
}

/// A key or array element of a [`Node`]: its step in the key path, its key's span (none for an
/// element) and its value.
struct Child<'a> {
    seg: Seg,
    key: Option<Range<usize>>,
    node: Node<'a>,
}

impl<'a> Node<'a> {
    fn item(item: &'a toml_edit::Item) -> Option<Node<'a>> {
        match item {
            toml_edit::Item::None => None,
            toml_edit::Item::Table(t) => Some(Node::Table(t)),
            toml_edit::Item::ArrayOfTables(a) => Some(Node::Tables(a)),
            toml_edit::Item::Value(v) => Some(Node::value(v)),
        }
    }

    fn value(value: &'a toml_edit::Value) -> Node<'a> {
        match value {
            toml_edit::Value::InlineTable(t) => Node::Inline(t),
            v => Node::Value(v),
        }
    }

    /// The value's byte range; toml_edit has none for a dotted key's or an implicit table. A
    /// `[table]`'s runs from its header to its last value, an array of tables' from the first
    /// header to the last table's end.
    fn span(self) -> Option<Range<usize>> {
        match self {
            Node::Table(t) => t.span(),
            Node::Inline(t) => t.span(),
            Node::Tables(a) => a.span(),
            Node::Value(v) => v.span(),
        }
    }

    /// The keys of a table, or the elements of an array, in file order.
    fn children(self) -> Vec<Child<'a>> {
        let entry = |name: &str, key: Option<&toml_edit::Key>, node| Child {
            seg: Seg::Key(name.to_string()),
            key: key.and_then(toml_edit::Key::span),
            node,
        };
        let element = |i, node| Child {
            seg: Seg::Index(i),
            key: None,
            node,
        };
        match self {
            Node::Table(t) => t
                .iter()
                .filter_map(|(name, item)| Some(entry(name, t.key(name), Node::item(item)?)))
                .collect(),
            Node::Inline(t) => t
                .iter()
                .map(|(name, v)| entry(name, t.key(name), Node::value(v)))
                .collect(),
            Node::Tables(a) => a
                .iter()
                .enumerate()
                .map(|(i, t)| element(i, Node::Table(t)))
                .collect(),
            Node::Value(toml_edit::Value::Array(a)) => a
                .iter()
                .enumerate()
                .map(|(i, v)| element(i, Node::value(v)))
                .collect(),
            Node::Value(_) => Vec::new(),
        }
    }
}

fn contains(span: Option<&Range<usize>>, offset: usize) -> bool {
    span.is_some_and(|s| s.contains(&offset) || (s.is_empty() && s.start == offset))
}

struct Doc<'a> {
    text: &'a str,
    file: &'a Path,
    /// toml_edit's parse of `text`, kept for its spans.
    parsed: toml_edit::ImDocument<&'a str>,
}

impl Doc<'_> {
    fn root(&self) -> Node<'_> {
        Node::Table(self.parsed.as_table())
    }

    /// The deepest key path whose key or value covers byte `offset`.
    fn path_at(&self, offset: usize) -> Option<KeyPath> {
        fn search(node: Node, offset: usize, path: &KeyPath) -> Option<KeyPath> {
            for child in node.children() {
                let here = path.push(child.seg);
                if contains(child.key.as_ref(), offset) {
                    return Some(here);
                }
                if let Some(found) = search(child.node, offset, &here) {
                    return Some(found);
                }
                if contains(child.node.span().as_ref(), offset) {
                    return Some(here);
                }
            }
            None
        }
        search(self.root(), offset, &KeyPath::default())
    }

    /// The line of the deepest existing prefix of `path` (the key's line, or for an array
    /// element the line it starts on).
    fn line_of_path(&self, path: &KeyPath) -> Option<usize> {
        let mut node = self.root();
        let mut span = None;
        for seg in &path.0 {
            let Some(child) = node.children().into_iter().find(|c| &c.seg == seg) else {
                break;
            };
            let named = match seg {
                Seg::Key(_) => child.key,
                Seg::Index(_) => child.node.span(),
            };
            span = named.or(span);
            node = child.node;
        }
        span.map(|s| line_of(self.text, s.start))
    }

    fn err(&self, path: &KeyPath, message: impl Into<String>) -> SceneError {
        SceneError {
            file: self.file.to_path_buf(),
            line: self.line_of_path(path),
            key: Some(path.to_string()).filter(|k| !k.is_empty()),
            message: message.into(),
        }
    }
}

// ----- serde's raw view -----

/// A number or an array of numbers, as written.
#[derive(Clone, Debug)]
struct Nums {
    scalar: bool,
    values: Vec<f64>,
}

impl<'de> Deserialize<'de> for Nums {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Nums;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or an array of numbers")
            }
            fn visit_i64<E: de::Error>(self, x: i64) -> Result<Nums, E> {
                self.visit_f64(x as f64)
            }
            fn visit_u64<E: de::Error>(self, x: u64) -> Result<Nums, E> {
                self.visit_f64(x as f64)
            }
            fn visit_f64<E>(self, x: f64) -> Result<Nums, E> {
                Ok(Nums {
                    scalar: true,
                    values: vec![x],
                })
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut a: A) -> Result<Nums, A::Error> {
                let mut values = Vec::new();
                while let Some(x) = a.next_element::<f64>()? {
                    values.push(x);
                }
                Ok(Nums {
                    scalar: false,
                    values,
                })
            }
        }
        d.deserialize_any(V)
    }
}

/// A table whose entries keep their file order.
struct Ordered<T>(Vec<(String, T)>);

impl<T> Default for Ordered<T> {
    fn default() -> Self {
        Ordered(Vec::new())
    }
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for Ordered<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(std::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de>> Visitor<'de> for V<T> {
            type Value = Ordered<T>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a table")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut a: A) -> Result<Ordered<T>, A::Error> {
                let mut v = Vec::new();
                while let Some((k, x)) = a.next_entry::<String, T>()? {
                    v.push((k, x));
                }
                Ok(Ordered(v))
            }
        }
        d.deserialize_map(V(std::marker::PhantomData))
    }
}

#[derive(DeriveDeserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    animation: Option<RawAnimation>,
    camera: Option<RawCamera>,
    image: Option<RawImage>,
    lighting: Option<RawLighting>,
    #[serde(default)]
    lights: Vec<RawLight>,
    #[serde(default)]
    materials: Ordered<RawMaterial>,
    #[serde(default)]
    objects: Vec<RawObject>,
}

#[derive(DeriveDeserialize)]
#[serde(deny_unknown_fields)]
struct RawCamera {
    eye: Option<Nums>,
    look_at: Option<Nums>,
    up: Option<Nums>,
    fov_y: Option<f64>,
    interpolation: Option<String>,
    #[serde(default)]
    keys: Vec<RawCameraKey>,
}

#[derive(DeriveDeserialize)]
#[serde(deny_unknown_fields)]
struct RawImage {
    width: Option<i64>,
    height: Option<i64>,
    background: Option<Nums>,
    encoding: Option<String>,
    samples: Option<i64>,
}

#[derive(DeriveDeserialize)]
#[serde(deny_unknown_fields)]
struct RawLighting {
    ambient: Option<Nums>,
    local_viewer: Option<bool>,
    two_sided: Option<bool>,
    shading: Option<String>,
    specular: Option<String>,
    shadows: Option<bool>,
    max_depth: Option<i64>,
    transparent_shadows: Option<bool>,
    adaptive_threshold: Option<f64>,
    fresnel: Option<String>,
    shadow_terminator: Option<bool>,
    color_control: Option<String>,
    ray_differentials: Option<bool>,
}

#[derive(DeriveDeserialize)]
#[serde(deny_unknown_fields)]
struct RawLight {
    position: Option<Nums>,
    ambient: Option<Nums>,
    diffuse: Option<Nums>,
    specular: Option<Nums>,
    spot_direction: Option<Nums>,
    spot_exponent: Option<f64>,
    spot_cutoff: Option<f64>,
    attenuation: Option<Nums>,
    interpolation: Option<String>,
    #[serde(default)]
    keys: Vec<RawLightKey>,
}

#[derive(DeriveDeserialize)]
#[serde(deny_unknown_fields)]
struct RawMaterial {
    ambient: Option<Nums>,
    diffuse: Option<Nums>,
    specular: Option<Nums>,
    emission: Option<Nums>,
    shininess: Option<f64>,
    reflectivity: Option<Nums>,
    transparency: Option<Nums>,
    ior: Option<f64>,
    fresnel: Option<bool>,
    back: Option<RawFace>,
    color_material: Option<String>,
    diffuse_map: Option<RawMap>,
    ambient_map: Option<RawMap>,
    specular_map: Option<RawMap>,
    shininess_map: Option<RawMap>,
    alpha_map: Option<RawMap>,
    bump_map: Option<RawMap>,
    bump_scale: Option<f64>,
    normal_map: Option<RawMap>,
}

/// A texture map: a file name, or a table with the file and its settings.
#[derive(DeriveDeserialize)]
#[serde(untagged)]
enum RawMap {
    File(String),
    Table(RawMapTable),
}

#[derive(DeriveDeserialize)]
#[serde(deny_unknown_fields)]
struct RawMapTable {
    file: String,
    filter: Option<String>,
    wrap: Option<String>,
    offset: Option<Nums>,
    scale: Option<Nums>,
    encoding: Option<String>,
}

/// `[materials.NAME.back]`: OpenGL's GL_BACK material.
#[derive(DeriveDeserialize)]
#[serde(deny_unknown_fields)]
struct RawFace {
    ambient: Option<Nums>,
    diffuse: Option<Nums>,
    specular: Option<Nums>,
    emission: Option<Nums>,
    shininess: Option<f64>,
}

#[derive(DeriveDeserialize)]
#[serde(deny_unknown_fields)]
struct RawObject {
    mesh: Option<String>,
    sphere: Option<RawSphere>,
    material: Option<String>,
    translate: Option<Nums>,
    scale: Option<Nums>,
    rotate: Option<Nums>,
    interpolation: Option<String>,
    #[serde(default)]
    keys: Vec<RawObjectKey>,
}

#[derive(DeriveDeserialize)]
#[serde(deny_unknown_fields)]
struct RawSphere {
    center: Option<Nums>,
    radius: Option<f64>,
}

// ----- conversion and validation -----

/// A list of numbers as an error shows it: the first few, then how many there were.
fn fmt_list(v: &[f64]) -> String {
    const SHOWN: usize = 6;
    let items: Vec<String> = v.iter().take(SHOWN).map(|&x| show_number(x)).collect();
    if v.len() > SHOWN {
        format!("[{}, ... ({} numbers)]", items.join(", "), v.len())
    } else {
        format!("[{}]", items.join(", "))
    }
}

impl Doc<'_> {
    fn number(&self, x: f64, path: &KeyPath) -> Result<f32, SceneError> {
        if !x.is_finite() {
            return Err(self.err(
                path,
                format!("must be a finite number, got {}", show_number(x)),
            ));
        }
        let y = x as f32;
        if !y.is_finite() {
            return Err(self.err(path, format!("out of range, got {}", show_number(x))));
        }
        Ok(y)
    }

    fn numbers(&self, n: &Nums, path: &KeyPath) -> Result<Vec<f32>, SceneError> {
        n.values.iter().map(|&x| self.number(x, path)).collect()
    }

    /// Exactly `N` numbers in an array.
    fn array<const N: usize>(&self, n: &Nums, path: &KeyPath) -> Result<[f32; N], SceneError> {
        if n.scalar || n.values.len() != N {
            let got = if n.scalar {
                String::from("a single number")
            } else {
                fmt_list(&n.values)
            };
            return Err(self.err(path, format!("expected an array of {N} numbers, got {got}")));
        }
        let v = self.numbers(n, path)?;
        let mut out = [0.0; N];
        out.copy_from_slice(&v);
        Ok(out)
    }

    /// Three numbers of a position, kept in f64 until they are made relative to the origin.
    fn point(&self, n: Option<&Nums>, path: &KeyPath, default: DVec3) -> Result<DVec3, SceneError> {
        let Some(n) = n else { return Ok(default) };
        // Checked as f32 (finite, in range); the values kept are the file's own.
        self.array::<3>(n, path)?;
        Ok(DVec3::new(n.values[0], n.values[1], n.values[2]))
    }

    fn vec3(&self, n: Option<&Nums>, path: &KeyPath, default: Vec3) -> Result<Vec3, SceneError> {
        n.map_or(Ok(default), |n| self.array::<3>(n, path).map(Vec3::from))
    }

    /// 1 number (grey), 3, or 4 (alpha ignored).
    fn color(&self, n: Option<&Nums>, path: &KeyPath, default: Vec3) -> Result<Vec3, SceneError> {
        let Some(n) = n else { return Ok(default) };
        let v = self.numbers(n, path)?;
        match v.len() {
            1 => Ok(Vec3::splat(v[0])),
            3 | 4 => Ok(Vec3::new(v[0], v[1], v[2])),
            _ => Err(self.err(
                path,
                format!(
                    "a colour is 1 number (grey), 3 or 4 numbers, got {}",
                    fmt_list(&n.values)
                ),
            )),
        }
    }

    /// A colour that must not be negative (every colour of the model: reflectances, light
    /// colours, the background, the ambient light).
    fn material_color(
        &self,
        n: Option<&Nums>,
        path: &KeyPath,
        default: Vec3,
    ) -> Result<Vec3, SceneError> {
        let c = self.color(n, path, default)?;
        if c.min_element() < 0.0 {
            return Err(self.err(path, format!("must not be negative, got {c}")));
        }
        Ok(c)
    }

    fn scalar(&self, x: Option<f64>, path: &KeyPath, default: f32) -> Result<f32, SceneError> {
        x.map_or(Ok(default), |x| self.number(x, path))
    }

    fn count(
        &self,
        x: Option<i64>,
        path: &KeyPath,
        default: u32,
        max: i64,
    ) -> Result<u32, SceneError> {
        let Some(x) = x else { return Ok(default) };
        if x < 1 {
            return Err(self.err(path, format!("must be at least 1, got {x}")));
        }
        if x > max {
            return Err(self.err(path, format!("must be at most {max}, got {x}")));
        }
        Ok(x as u32)
    }

    fn choice<T: Copy>(
        &self,
        x: Option<&String>,
        path: &KeyPath,
        default: T,
        options: &[(&str, T)],
    ) -> Result<T, SceneError> {
        let Some(x) = x else { return Ok(default) };
        options
            .iter()
            .find(|(name, _)| name == x)
            .map(|&(_, v)| v)
            .ok_or_else(|| {
                let names: Vec<String> = options.iter().map(|(n, _)| format!("\"{n}\"")).collect();
                self.err(
                    path,
                    format!("must be one of {}, got \"{x}\"", names.join(", ")),
                )
            })
    }

    /// The file's eye, or where its first object is: what [`Anchor::Eye`] anchors at.
    fn eye_hint(&self, raw: &RawScene) -> Option<DVec3> {
        let first = |n: &Nums| {
            (n.values.len() == 3).then(|| DVec3::new(n.values[0], n.values[1], n.values[2]))
        };
        match &raw.camera {
            // Without a static eye, the first keyed one.
            Some(c) => c
                .eye
                .as_ref()
                .or_else(|| c.keys.iter().find_map(|k| k.eye.as_ref()))
                .and_then(first),
            None => raw.objects.first().and_then(|o| {
                o.translate
                    .as_ref()
                    .or(o.sphere.as_ref().and_then(|s| s.center.as_ref()))
                    .and_then(first)
            }),
        }
        .filter(|p| p.is_finite())
    }

    fn convert(&self, raw: RawScene, anchor: Anchor) -> Result<Scene, SceneError> {
        let root = KeyPath::default();
        let origin = anchor.resolve(self.eye_hint(&raw));
        let timing = self.timing(raw.animation.as_ref(), &root.key("animation"))?;
        let fps = timing.fps;
        let camera_tracks = match &raw.camera {
            Some(c) => self.camera_tracks(c, &root.key("camera"), fps)?,
            None => CameraTracks::default(),
        };
        let camera = raw
            .camera
            .as_ref()
            .map(|c| self.camera(c, &root.key("camera"), origin, &camera_tracks))
            .transpose()?;
        let image = match &raw.image {
            Some(i) => self.image(i, &root.key("image"))?,
            None => default_image(),
        };
        let lighting = match &raw.lighting {
            Some(l) => self.lighting(l, &root.key("lighting"))?,
            None => Lighting::default(),
        };
        let mut lights = Vec::with_capacity(raw.lights.len());
        let mut light_tracks = Vec::new();
        for (i, l) in raw.lights.iter().enumerate() {
            let path = root.key("lights").index(i);
            let light = self.light(l, &path, origin)?;
            light_tracks.extend(self.light_track(l, &path, fps, i, light.is_directional())?);
            lights.push(light);
        }
        // Every object's keys before any object is loaded: the default range spans them all,
        // and an animated object is placed at the range's first frame.
        let object_keys = raw
            .objects
            .iter()
            .enumerate()
            .map(|(i, o)| self.object_keys(o, &root.key("objects").index(i), fps))
            .collect::<Result<Vec<_>, _>>()?;
        let c = &camera_tracks;
        let spans = [
            c.eye.as_ref().and_then(Track::span),
            c.look_at.as_ref().and_then(Track::span),
            c.up.as_ref().and_then(Track::span),
            c.fov_y.as_ref().and_then(Track::span),
        ]
        .into_iter()
        .chain(light_tracks.iter().map(|l| l.position.span()))
        .chain(object_keys.iter().flatten().flat_map(|k| {
            [&k.translate, &k.rotate, &k.scale].map(|t| t.as_ref().and_then(Track::span))
        }))
        .flatten()
        .collect::<Vec<_>>();
        let animated = !spans.is_empty();
        let range = timing
            .frames
            .unwrap_or_else(|| keys::default_range(spans.into_iter()));
        let first = f64::from(range.0);
        let mut loading = Loading::default();
        let materials = raw
            .materials
            .0
            .iter()
            .map(|(name, m)| {
                self.material(
                    name,
                    m,
                    &root.key("materials").key(name),
                    &mut loading.textures,
                )
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mut scene = Scene {
            camera: camera.unwrap_or_else(|| frame_bounds(Vec3::splat(-1.0), Vec3::ONE, 45.0)),
            image,
            lighting,
            lights,
            origin,
            headlight: false,
            materials,
            objects: Vec::new(),
            textures: Vec::new(),
            warnings: Vec::new(),
            animation: None,
        };
        let toml_materials = scene.materials.len();
        let mut default_id = None;
        let dir = self.file.parent().unwrap_or(Path::new(""));
        let mut shares = Shares::count(&raw.objects, dir);
        let mut object_tracks = Vec::new();
        for (i, (o, keys)) in raw.objects.iter().zip(object_keys).enumerate() {
            let animated = keys.map(|keys| Keyed {
                entry: i,
                keys,
                first,
            });
            object_tracks.extend(self.object(
                o,
                &root.key("objects").index(i),
                toml_materials,
                &mut default_id,
                &mut scene,
                origin,
                &mut loading,
                &mut shares,
                animated,
            )?);
        }
        scene.textures = loading.textures.into_textures();
        scene.warnings = loading.warnings.into_vec();
        if camera.is_none() {
            if let Some((min, max)) = scene_bounds(&scene) {
                scene.camera = frame_bounds(min, max, 45.0);
            }
        }
        if scene.lights.is_empty() {
            scene.lights.push(headlight(&scene.camera));
            scene.headlight = true;
        }
        if animated {
            scene.animation = Some(Arc::new(Animation {
                range,
                fps,
                camera: camera_tracks,
                objects: object_tracks,
                lights: light_tracks,
            }));
            // The loaded scene is the range's first frame, checked as every frame is.
            scene.pose(first).map_err(|e| self.pose_error(&e))?;
        }
        Ok(scene)
    }

    /// A [`PoseError`] of the first frame as a load error, at the keys of the part it names.
    fn pose_error(&self, e: &PoseError) -> SceneError {
        let root = KeyPath::default();
        // The key path names the part, so the message does not again.
        let (path, message) = match e {
            PoseError::Frame(_) => (root, e.to_string()),
            PoseError::Camera { frame, message } => {
                (root.key("camera").key("keys"), format!("frame {frame}: {message}"))
            }
            PoseError::Transform {
                frame,
                entry,
                scale,
            } => (
                root.key("objects").index(*entry).key("keys"),
                format!("frame {frame}: f32 cannot invert this object's transform there (scale {scale})"),
            ),
            PoseError::Object {
                frame,
                entry,
                message,
            } => (
                root.key("objects").index(*entry).key("keys"),
                format!("frame {frame}: {message}"),
            ),
            PoseError::Light {
                frame,
                light,
                message,
            } => (
                root.key("lights").index(*light).key("keys"),
                format!("frame {frame}: {message}"),
            ),
        };
        self.err(&path, message)
    }

    /// The static camera. Without a static `eye` or `look_at` the first key naming it gives
    /// it; with tracks, the camera is checked when it is posed (at the range's first frame).
    fn camera(
        &self,
        c: &RawCamera,
        path: &KeyPath,
        origin: DVec3,
        tracks: &CameraTracks,
    ) -> Result<Camera, SceneError> {
        let required = |n: &Option<Nums>, key: &str, track: &Option<Track<DVec3>>| {
            let keyed = track.as_ref().and_then(|t| t.keys.first()).map(|k| k.value);
            match (n, keyed) {
                (Some(n), _) => self.point(Some(n), &path.key(key), DVec3::ZERO),
                (None, Some(value)) => Ok(value),
                (None, None) => Err(self.err(
                    path,
                    format!("missing field `{key}` (give it here or in [[camera.keys]])"),
                )),
            }
        };
        let eye = required(&c.eye, "eye", &tracks.eye)?;
        let look_at = required(&c.look_at, "look_at", &tracks.look_at)?;
        let keyed = tracks.eye.is_some()
            || tracks.look_at.is_some()
            || tracks.up.is_some()
            || tracks.fov_y.is_some();
        let up = self.vec3(c.up.as_ref(), &path.key("up"), Vec3::Y)?;
        let fov_y = self.scalar(c.fov_y, &path.key("fov_y"), 45.0)?;
        if !(fov_y > 0.0 && fov_y < 180.0) {
            return Err(self.err(
                &path.key("fov_y"),
                format!("must be in (0, 180) degrees, got {fov_y}"),
            ));
        }
        let camera = Camera {
            eye: local(eye, origin),
            look_at: local(look_at, origin),
            up,
            fov_y,
        };
        if keyed {
            return Ok(camera);
        }
        if eye == look_at {
            return Err(self.err(
                &path.key("look_at"),
                format!("must differ from eye, both are {eye}"),
            ));
        }
        camera
            .validate()
            .map_err(|m| self.err(&path.key("up"), m))?;
        Ok(camera)
    }

    fn image(&self, i: &RawImage, path: &KeyPath) -> Result<ImageSettings, SceneError> {
        let side = |x: Option<i64>, key: &str| -> Result<u32, SceneError> {
            let p = path.key(key);
            match x {
                Some(x) if x > MAX_IMAGE_SIDE => Err(self.err(
                    &p,
                    format!("image too large: {key} {x} exceeds {MAX_IMAGE_SIDE}"),
                )),
                _ => self.count(x, &p, 512, MAX_IMAGE_SIDE),
            }
        };
        let width = side(i.width, "width")?;
        let height = side(i.height, "height")?;
        let pixels = i64::from(width) * i64::from(height);
        if pixels > MAX_IMAGE_PIXELS {
            let p = if i.height.is_some() {
                path.key("height")
            } else {
                path.key("width")
            };
            return Err(self.err(
                &p,
                format!(
                    "image too large: {width} x {height} = {pixels} pixels exceeds 2^26 = {MAX_IMAGE_PIXELS}"
                ),
            ));
        }
        Ok(ImageSettings {
            width,
            height,
            background: self.material_color(
                i.background.as_ref(),
                &path.key("background"),
                Vec3::ZERO,
            )?,
            encoding: self.choice(
                i.encoding.as_ref(),
                &path.key("encoding"),
                Encoding::Linear,
                &[("linear", Encoding::Linear), ("srgb", Encoding::Srgb)],
            )?,
            samples: self.count(i.samples, &path.key("samples"), 1, MAX_SAMPLES.into())?,
        })
    }

    fn lighting(&self, l: &RawLighting, path: &KeyPath) -> Result<Lighting, SceneError> {
        let d = Lighting::default();
        Ok(Lighting {
            ambient: self.material_color(l.ambient.as_ref(), &path.key("ambient"), d.ambient)?,
            local_viewer: l.local_viewer.unwrap_or(d.local_viewer),
            two_sided: l.two_sided.unwrap_or(d.two_sided),
            shading: self.choice(
                l.shading.as_ref(),
                &path.key("shading"),
                d.shading,
                &[
                    ("phong", ShadingMode::Phong),
                    ("gouraud", ShadingMode::Gouraud),
                    ("flat", ShadingMode::Flat),
                    ("flat_provoking", ShadingMode::FlatProvoking),
                ],
            )?,
            specular: self.choice(
                l.specular.as_ref(),
                &path.key("specular"),
                d.specular,
                &[
                    ("blinn", SpecularModel::Blinn),
                    ("phong", SpecularModel::Phong),
                ],
            )?,
            shadows: l.shadows.unwrap_or(d.shadows),
            max_depth: self.count(
                l.max_depth,
                &path.key("max_depth"),
                d.max_depth,
                MAX_DEPTH.into(),
            )?,
            transparent_shadows: l.transparent_shadows.unwrap_or(d.transparent_shadows),
            shadow_terminator: l.shadow_terminator.unwrap_or(d.shadow_terminator),
            adaptive_threshold: {
                let key = path.key("adaptive_threshold");
                let t = self.scalar(l.adaptive_threshold, &key, d.adaptive_threshold)?;
                if !(0.0..=1.0).contains(&t) {
                    return Err(self.err(&key, format!("must be in [0, 1], got {t}")));
                }
                t
            },
            fresnel: self.choice(
                l.fresnel.as_ref(),
                &path.key("fresnel"),
                d.fresnel,
                &[
                    ("exact", FresnelModel::Exact),
                    ("schlick", FresnelModel::Schlick),
                ],
            )?,
            color_control: self.choice(
                l.color_control.as_ref(),
                &path.key("color_control"),
                d.color_control,
                &[0, 1].map(|i| (ColorControl::NAMES[i], ColorControl::ALL[i])),
            )?,
            ray_differentials: l.ray_differentials.unwrap_or(d.ray_differentials),
        })
    }

    fn light(&self, l: &RawLight, path: &KeyPath, origin: DVec3) -> Result<Light, SceneError> {
        let d = Light::default();
        let position = match &l.position {
            Some(n) => {
                let v = Vec4::from(self.array::<4>(n, &path.key("position"))?);
                if v.w == 0.0 {
                    v
                } else {
                    // A positional light at (x, y, z) / w, in f64 until made relative.
                    let w = n.values[3];
                    let p = DVec3::new(n.values[0], n.values[1], n.values[2]) / w;
                    local(p, origin).extend(1.0)
                }
            }
            None => d.position,
        };
        if position.w == 0.0 && position.truncate() == Vec3::ZERO {
            return Err(self.err(
                &path.key("position"),
                "a directional light (w = 0) needs a non-zero direction",
            ));
        }
        let spot_direction = self.vec3(
            l.spot_direction.as_ref(),
            &path.key("spot_direction"),
            d.spot_direction,
        )?;
        if spot_direction.length() == 0.0 {
            return Err(self.err(&path.key("spot_direction"), "must not be zero length"));
        }
        let spot_exponent =
            self.scalar(l.spot_exponent, &path.key("spot_exponent"), d.spot_exponent)?;
        if !(0.0..=128.0).contains(&spot_exponent) {
            return Err(self.err(
                &path.key("spot_exponent"),
                format!("must be in [0, 128], got {spot_exponent}"),
            ));
        }
        let spot_cutoff = self.scalar(l.spot_cutoff, &path.key("spot_cutoff"), d.spot_cutoff)?;
        if !((0.0..=90.0).contains(&spot_cutoff) || spot_cutoff == 180.0) {
            return Err(self.err(
                &path.key("spot_cutoff"),
                format!("must be in [0, 90] or 180, got {spot_cutoff}"),
            ));
        }
        let attenuation = match &l.attenuation {
            Some(n) => self.array::<3>(n, &path.key("attenuation"))?,
            None => d.attenuation,
        };
        if attenuation.iter().any(|&k| k < 0.0) || attenuation.iter().sum::<f32>() <= 0.0 {
            return Err(self.err(
                &path.key("attenuation"),
                format!(
                    "[constant, linear, quadratic] must be >= 0 and not all zero, got {attenuation:?}"
                ),
            ));
        }
        Ok(Light {
            position,
            ambient: self.material_color(l.ambient.as_ref(), &path.key("ambient"), d.ambient)?,
            diffuse: self.material_color(l.diffuse.as_ref(), &path.key("diffuse"), d.diffuse)?,
            specular: self.material_color(
                l.specular.as_ref(),
                &path.key("specular"),
                d.specular,
            )?,
            spot_direction: spot_direction.normalize(),
            spot_exponent,
            spot_cutoff,
            attenuation,
        })
    }

    fn material(
        &self,
        name: &str,
        m: &RawMaterial,
        path: &KeyPath,
        textures: &mut TextureSet,
    ) -> Result<Material, SceneError> {
        let d = Material::default();
        let shininess = self.scalar(m.shininess, &path.key("shininess"), d.shininess)?;
        if shininess < 0.0 {
            return Err(self.err(
                &path.key("shininess"),
                format!("must be >= 0, got {shininess}"),
            ));
        }
        let ior = self.scalar(m.ior, &path.key("ior"), d.ior)?;
        if ior <= 0.0 {
            return Err(self.err(&path.key("ior"), format!("must be > 0, got {ior}")));
        }
        let mut material = Material {
            fresnel: m.fresnel.unwrap_or(d.fresnel),
            name: name.to_string(),
            ambient: self.material_color(m.ambient.as_ref(), &path.key("ambient"), d.ambient)?,
            diffuse: self.material_color(m.diffuse.as_ref(), &path.key("diffuse"), d.diffuse)?,
            specular: self.material_color(
                m.specular.as_ref(),
                &path.key("specular"),
                d.specular,
            )?,
            emission: self.material_color(
                m.emission.as_ref(),
                &path.key("emission"),
                d.emission,
            )?,
            shininess,
            reflectivity: self.material_color(
                m.reflectivity.as_ref(),
                &path.key("reflectivity"),
                d.reflectivity,
            )?,
            transparency: self.material_color(
                m.transparency.as_ref(),
                &path.key("transparency"),
                d.transparency,
            )?,
            ior,
            illum: None,
            back: None,
            color_material: self.choice(
                m.color_material.as_ref(),
                &path.key("color_material"),
                d.color_material,
                &ColorMaterial::ALL.map(|c| (c.name(), c)),
            )?,
            maps: crate::texture::Maps::default(),
        };
        if let Some(b) = &m.back {
            material.back = Some(self.back_face(b, &path.key("back"), &material.front_face())?);
        }
        let maps = &mut material.maps;
        for (key, raw, slot) in [
            ("diffuse_map", &m.diffuse_map, &mut maps.diffuse),
            ("ambient_map", &m.ambient_map, &mut maps.ambient),
            ("specular_map", &m.specular_map, &mut maps.specular),
            ("shininess_map", &m.shininess_map, &mut maps.shininess),
            ("alpha_map", &m.alpha_map, &mut maps.alpha),
            ("bump_map", &m.bump_map, &mut maps.bump),
            ("normal_map", &m.normal_map, &mut maps.normal),
        ] {
            if let Some(raw) = raw {
                *slot = Some(self.map(raw, &path.key(key), textures)?);
            }
        }
        let bump_scale = self.scalar(m.bump_scale, &path.key("bump_scale"), 1.0)?;
        material.maps.bump_scale = bump_scale;
        Ok(material)
    }

    /// One texture map, its file read (relative to the scene file) through `textures`.
    fn map(
        &self,
        raw: &RawMap,
        path: &KeyPath,
        textures: &mut TextureSet,
    ) -> Result<TextureMap, SceneError> {
        let (file, table) = match raw {
            RawMap::File(file) => (file, None),
            RawMap::Table(t) => (&t.file, Some(t)),
        };
        let dir = self.file.parent().unwrap_or(Path::new(""));
        let mut map = TextureMap::new(TextureId(0));
        let mut srgb = false;
        if let Some(t) = table {
            map.filter = self.choice(
                t.filter.as_ref(),
                &path.key("filter"),
                map.filter,
                &Filter::ALL.map(|f| (f.name(), f)),
            )?;
            map.wrap = self.choice(
                t.wrap.as_ref(),
                &path.key("wrap"),
                map.wrap,
                &[0, 1].map(|i| (Wrap::NAMES[i], Wrap::ALL[i])),
            )?;
            if let Some(o) = &t.offset {
                map.offset = Vec2::from(self.array::<2>(o, &path.key("offset"))?);
            }
            if let Some(sc) = &t.scale {
                map.scale = Vec2::from(self.array::<2>(sc, &path.key("scale"))?);
            }
            srgb = self.choice(
                t.encoding.as_ref(),
                &path.key("encoding"),
                Encoding::Linear,
                &[("linear", Encoding::Linear), ("srgb", Encoding::Srgb)],
            )? == Encoding::Srgb;
        }
        let file_key = match table {
            Some(_) => path.key("file"),
            None => path.clone(),
        };
        map.texture = textures
            .get_or_load(&dir.join(file), srgb)
            .map_err(|e| self.err(&file_key, e.message))?;
        Ok(map)
    }

    /// The back material: each key defaults to the front material's value.
    fn back_face(
        &self,
        b: &RawFace,
        path: &KeyPath,
        front: &FaceMaterial,
    ) -> Result<FaceMaterial, SceneError> {
        let shininess = self.scalar(b.shininess, &path.key("shininess"), front.shininess)?;
        if shininess < 0.0 {
            return Err(self.err(
                &path.key("shininess"),
                format!("must be >= 0, got {shininess}"),
            ));
        }
        Ok(FaceMaterial {
            ambient: self.material_color(
                b.ambient.as_ref(),
                &path.key("ambient"),
                front.ambient,
            )?,
            diffuse: self.material_color(
                b.diffuse.as_ref(),
                &path.key("diffuse"),
                front.diffuse,
            )?,
            specular: self.material_color(
                b.specular.as_ref(),
                &path.key("specular"),
                front.specular,
            )?,
            emission: self.material_color(
                b.emission.as_ref(),
                &path.key("emission"),
                front.emission,
            )?,
            shininess,
        })
    }

    fn transform(&self, o: &RawObject, path: &KeyPath) -> Result<Transform, SceneError> {
        let d = Transform::default();
        let scale = match &o.scale {
            None => d.scale,
            Some(n) if n.scalar => Vec3::splat(self.numbers(n, &path.key("scale"))?[0]),
            Some(n) => Vec3::from(self.array::<3>(n, &path.key("scale"))?),
        };
        if scale.x == 0.0 || scale.y == 0.0 || scale.z == 0.0 {
            return Err(self.err(
                &path.key("scale"),
                format!("must be non-zero on every axis, got {scale}"),
            ));
        }
        Ok(Transform {
            translate: self.point(o.translate.as_ref(), &path.key("translate"), d.translate)?,
            rotate_deg: self.vec3(o.rotate.as_ref(), &path.key("rotate"), d.rotate_deg)?,
            scale,
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn object(
        &self,
        o: &RawObject,
        path: &KeyPath,
        toml_materials: usize,
        default_id: &mut Option<MaterialId>,
        scene: &mut Scene,
        origin: DVec3,
        loading: &mut Loading,
        shares: &mut Shares,
        animated: Option<Keyed>,
    ) -> Result<Option<ObjectTracks>, SceneError> {
        match (&o.mesh, &o.sphere) {
            (Some(_), Some(_)) => {
                return Err(self.err(path, "an object takes either mesh or sphere, not both"))
            }
            (None, None) => {
                return Err(self.err(
                    path,
                    "an object needs mesh = \"file.obj\" or sphere = { center = [x, y, z], radius = r }",
                ))
            }
            _ => {}
        }
        let transform = self.transform(o, path)?;
        // An animated object: its tracks (the scene objects it makes are filled in below) and
        // its transform at the first frame, where it is placed.
        let start = scene.objects.len();
        let mut tracks = animated.map(|a| {
            let tracks = ObjectTracks {
                entry: a.entry,
                objects: start..start,
                base: transform,
                translate: a.keys.translate,
                rotate: a.keys.rotate,
                scale: a.keys.scale,
                parts: ObjectParts::Meshes(Vec::new()),
            };
            let posed = tracks.transform_at(a.first);
            (tracks, posed, a.first)
        });
        let material = match &o.material {
            None => None,
            Some(name) => {
                let found = scene.materials[..toml_materials]
                    .iter()
                    .position(|m| &m.name == name);
                match found {
                    Some(i) => Some(MaterialId(i as u32)),
                    None => {
                        let known: Vec<String> = scene.materials[..toml_materials]
                            .iter()
                            .map(|m| format!("\"{}\"", m.name))
                            .collect();
                        let known = if known.is_empty() {
                            String::from("none are defined")
                        } else {
                            format!("defined: {}", known.join(", "))
                        };
                        return Err(self.err(
                            &path.key("material"),
                            format!("no material named \"{name}\" ({known})"),
                        ));
                    }
                }
            }
        };
        let mut default_material = |scene: &mut Scene| {
            *default_id.get_or_insert_with(|| {
                scene.materials.push(Material::default());
                MaterialId((scene.materials.len() - 1) as u32)
            })
        };
        match (&o.mesh, &o.sphere) {
            (Some(_), Some(_)) | (None, None) => unreachable!("checked above"),
            (None, Some(s)) => {
                let sp = path.key("sphere");
                let center = self.point(s.center.as_ref(), &sp.key("center"), DVec3::ZERO)?;
                let radius = self.scalar(s.radius, &sp.key("radius"), 1.0)?;
                if radius <= 0.0 {
                    return Err(
                        self.err(&sp.key("radius"), format!("must be positive, got {radius}"))
                    );
                }
                let t = transform.scale;
                if t.x != t.y || t.y != t.z {
                    return Err(self.err(
                        &path.key("scale"),
                        format!("a sphere takes only a uniform scale, got {t}"),
                    ));
                }
                let sphere = match &mut tracks {
                    None => Sphere {
                        center: transform.place(center, origin),
                        radius: radius * t.x.abs(),
                        inside: false,
                    },
                    Some((tracks, posed, _)) => {
                        tracks.objects = start..start + 1;
                        tracks.parts = ObjectParts::Sphere {
                            center,
                            radius: f64::from(radius),
                        };
                        // As the static sphere; the pose at the first frame checks it.
                        Sphere {
                            center: posed.placer(origin)(center),
                            radius: (f64::from(radius) * posed.scale.x.abs()) as f32,
                            inside: false,
                        }
                    }
                };
                let material = material.unwrap_or_else(|| default_material(scene));
                scene.objects.push(Object {
                    shape: Shape::Sphere(sphere),
                    material,
                });
                Ok(tracks.map(|t| t.0))
            }
            (Some(mesh), None) => {
                let mp = path.key("mesh");
                let dir = self.file.parent().unwrap_or(Path::new(""));
                let file = dir.join(mesh);
                if !file.is_file() {
                    return Err(self.err(&mp, format!("mesh file not found: {}", file.display())));
                }
                let ext = file.extension().and_then(|e| e.to_str());
                let ext = ext.map(str::to_ascii_lowercase);
                let gltf = matches!(ext.as_deref(), Some("gltf" | "glb"));
                let load: crate::obj::PlacedLoader = match ext.as_deref() {
                    Some("ply") => crate::ply::load_ply_placed,
                    _ => crate::obj::load_obj_placed,
                };
                // The part's own material (pushed when first used), unless the object names one.
                let mut material_of =
                    |mtl: Option<Material>, scene: &mut Scene| match (material, mtl) {
                        (Some(id), _) => id,
                        (None, Some(m)) => {
                            scene.materials.push(m);
                            MaterialId((scene.materials.len() - 1) as u32)
                        }
                        (None, None) => default_material(scene),
                    };
                let canonical = file.canonicalize().ok();
                // An animated object's meshes are always instances, so a pose moves only
                // their transforms.
                let shared = match &tracks {
                    Some(_) => Some(canonical.unwrap_or_else(|| file.clone())),
                    None => canonical.filter(|c| shares.named(c) >= INSTANCE_MIN_USES),
                };
                let Some(key) = shared else {
                    // Named once: baked into scene coordinates.
                    let pieces = if gltf {
                        crate::gltf::load_gltf_placed(&file, &transform, origin, loading)?
                    } else {
                        let (parts, ..) =
                            load(&file, &transform, crate::obj::Origin::At(origin), loading)?;
                        Pieces::baked(parts)
                    };
                    let mut ids: Vec<Option<MaterialId>> = vec![None; pieces.shared.len()];
                    for piece in pieces.pieces {
                        let (shape, id) = match piece {
                            Piece::Baked(part) => {
                                let (part, mtl) = *part;
                                (Shape::Mesh(part), material_of(mtl, scene))
                            }
                            Piece::Instance(i, to_scene) => {
                                let (mesh, mtl) = &pieces.shared[i];
                                let id = match ids[i] {
                                    Some(id) => id,
                                    None => *ids[i].insert(material_of(mtl.clone(), scene)),
                                };
                                let mesh = Arc::clone(mesh);
                                (Shape::Instance(Instance { mesh, to_scene }), id)
                            }
                        };
                        scene.objects.push(Object {
                            shape,
                            material: id,
                        });
                    }
                    return Ok(None);
                };
                // Named by several objects (or animated): read once, in the file's
                // coordinates, and placed by each object's transform.
                let outer = match &tracks {
                    Some((_, posed, first)) => {
                        let outer = posed.matrix();
                        if to_scene(&outer, origin).is_none() {
                            return Err(self.err(
                                &path.key("keys"),
                                format!(
                                    "frame {first}: f32 cannot invert this object's transform there (scale {})",
                                    posed.scale
                                ),
                            ));
                        }
                        outer
                    }
                    None => transform.matrix(),
                };
                if tracks.is_none() && to_scene(&outer, origin).is_none() {
                    let key = if o.scale.is_some() {
                        "scale"
                    } else {
                        "translate"
                    };
                    return Err(self.err(
                        &path.key(key),
                        format!(
                            "{} is named by several objects, so each places it by an f32 transform, and f32 cannot invert this one (scale {})",
                            file.display(),
                            transform.scale
                        ),
                    ));
                }
                let (read, ids) = match shares.files.entry(key) {
                    Entry::Occupied(e) => e.into_mut(),
                    Entry::Vacant(e) => {
                        let read = if gltf {
                            crate::gltf::load_gltf_shared(&file, loading)?
                        } else {
                            crate::obj::load_shared(&file, load, loading)?
                        };
                        let ids = vec![None; read.parts.len()];
                        e.insert((read, ids))
                    }
                };
                // Per instance made, the file's own matrix under the object's, to re-pose it.
                let mut placements = Vec::new();
                for u in &read.uses {
                    let Some(to_scene) = to_scene(&(outer * u.matrix), origin) else {
                        // A glTF node's scale on top of the object's (an OBJ's or PLY's
                        // placement is the object's own, checked above).
                        let message = match u.node {
                            Some(node) => crate::gltf::not_invertible(node),
                            None => String::from("a placement f32 cannot invert: not drawn"),
                        };
                        loading.warnings.push(&file, None, message);
                        continue;
                    };
                    let (mesh, mtl) = &read.parts[u.part];
                    // The object's own material, else the part's, pushed once for the file.
                    let id = match (material, ids[u.part]) {
                        (Some(id), _) | (None, Some(id)) => id,
                        (None, None) => *ids[u.part].insert(material_of(mtl.clone(), scene)),
                    };
                    let mesh = Arc::clone(mesh);
                    scene.objects.push(Object {
                        shape: Shape::Instance(Instance { mesh, to_scene }),
                        material: id,
                    });
                    placements.push(u.matrix);
                }
                Ok(tracks.map(|(mut tracks, ..)| {
                    tracks.objects = start..scene.objects.len();
                    tracks.parts = ObjectParts::Meshes(placements);
                    tracks
                }))
            }
        }
    }
}

/// An animated object as [`Doc::object`] takes it: its `[[objects]]` index, its tracks and
/// the frame it is placed at (the range's first).
struct Keyed {
    entry: usize,
    keys: ObjectKeys,
    first: f64,
}

/// The mesh files the objects name, and those named [`INSTANCE_MIN_USES`] or more times, each
/// read once with the material each of its parts took.
#[derive(Default)]
struct Shares {
    /// How many objects name each file (by canonical path).
    counts: HashMap<PathBuf, usize>,
    /// The shared files read so far, and each part's own material once an object used it.
    files: HashMap<PathBuf, (SharedFile, Vec<Option<MaterialId>>)>,
}

impl Shares {
    /// Counts the mesh files the objects name, relative to `dir`.
    fn count(objects: &[RawObject], dir: &Path) -> Shares {
        let mut shares = Shares::default();
        for o in objects {
            if let (Some(mesh), None) = (&o.mesh, &o.sphere) {
                if let Ok(file) = dir.join(mesh).canonicalize() {
                    *shares.counts.entry(file).or_default() += 1;
                }
            }
        }
        shares
    }

    /// How many objects name the file at canonical path `file`.
    fn named(&self, file: &Path) -> usize {
        self.counts.get(file).copied().unwrap_or(0)
    }
}
