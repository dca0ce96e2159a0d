//! Stanford PLY meshes: ASCII, binary little-endian and binary big-endian.
//!
//! The reader is written here rather than taken from a crate: the ply-rs forks read every
//! element into hash maps and give no byte offsets, and the readers seen reserve memory for
//! the header's counts unchecked (a 200-byte file declaring 4e9 vertices).
//!
//! What is read:
//!
//! - `vertex`: `x y z` (required, any scalar type), `nx ny nz`, colours `red green blue`
//!   (`uchar` as c/255, `ushort` as c/65535, `float` / `double` as they are; `alpha` is
//!   ignored, whitted has no per-vertex opacity), texture coordinates `u v`, `s t` or
//!   `texture_u texture_v`. A normal, colour or coordinate set with a member missing is
//!   ignored, with a warning.
//! - `face`: a `vertex_indices` (or `vertex_index`) list of any integer count and index type:
//!   polygons of any size, convex ones fanned from their first corner, concave ones
//!   ear-clipped in their best-fit plane ([`crate::polygon`], as OBJ and NFF faces are; at
//!   most 10,000 corners, the OBJ reader's bound).
//! - `tristrips`: `vertex_indices` lists, -1 restarting the strip; the winding alternates
//!   (triangle k of a strip is `v[k] v[k+1] v[k+2]` for even k, `v[k+1] v[k] v[k+2]` for odd),
//!   and the zero-area triangles strips use to stitch (two equal indices) are left out. The
//!   mesh's triangles are the faces' first, then the strips'.
//! - Everything else (other elements, other properties, lists anywhere) is skipped by its
//!   declared type; an unknown element is named in a warning.
//!
//! A value is read as its declared type: an ASCII `float` is rounded to f32 as the binary
//! encodings store it, so one mesh written in any encoding loads the same. Positions are then
//! placed in f64 and rounded to f32 once, as OBJ's are ([`crate::load_obj`]).
//!
//! Errors (a [`SceneError`], never a panic) name the header line, or in the body the item
//! (numbered from 0, as face indices count vertices) and for an ASCII body its line, for a
//! binary one the byte offset, with `element.property` as the key: a file that ends early;
//! header counts needing more bytes than the file holds (checked before anything is reserved:
//! a binary item takes at least its fixed size, an ASCII one 2 bytes a property); malformed
//! numbers or integers out of their type's range; coordinates not finite in f32; colours
//! outside [0, 1] after the mapping; a face of fewer than 3 indices, an index out of range
//! (a strip's below -1); data after the last ASCII element; a file without triangles.
//! Normals that are zero or not finite are replaced by the computed ones, as in OBJ; bytes
//! after the last binary element are ignored with a warning.

use std::path::Path;

use glam::{DVec3, Vec2, Vec3};

use crate::anchor::Anchor;
use crate::error::{quote, show_number, SceneError};
use crate::loading::Loading;
use crate::model::{Mesh, Scene};
use crate::normals::compute_vertex_normals;
use crate::obj::{is_convex, Origin, Placed, MAX_CONCAVE_CORNERS};
use crate::polygon::triangulate_polygon;
use crate::transform::Transform;

/// Loads a PLY file as one mesh, positions in the file's coordinates.
pub fn load_ply(path: &Path) -> Result<Mesh, SceneError> {
    let mut loading = Loading::default();
    let (mut parts, ..) = load_ply_placed(
        path,
        &Transform::default(),
        Origin::At(DVec3::ZERO),
        &mut loading,
    )?;
    Ok(parts.remove(0).0)
}

/// Reads PLY data already in memory; `path` names it in errors.
pub fn parse_ply(bytes: &[u8], path: &Path) -> Result<Mesh, SceneError> {
    let mut loading = Loading::default();
    let read = read_ply(bytes, path, &mut loading)?;
    let (mut parts, ..) = place(read, &Transform::default(), Origin::At(DVec3::ZERO));
    Ok(parts.remove(0).0)
}

/// Loads a bare PLY file as a scene, as [`crate::load_obj_scene`] loads an OBJ: the automatic
/// camera framing its bounds, a headlight, [`crate::Material::default`].
pub fn load_ply_scene(path: &Path) -> Result<Scene, SceneError> {
    load_ply_scene_with(path, Anchor::World)
}

/// [`load_ply_scene`] with positions relative to `anchor` (see [`crate::load_with`]).
pub(crate) fn load_ply_scene_with(path: &Path, anchor: Anchor) -> Result<Scene, SceneError> {
    crate::obj::load_mesh_scene(path, anchor, load_ply_placed)
}

/// [`load_ply`], each position placed by `transform` relative to `origin` in f64 and rounded
/// to f32 once: one part, without a material.
pub(crate) fn load_ply_placed(
    path: &Path,
    transform: &Transform,
    origin: Origin,
    loading: &mut Loading,
) -> Result<Placed, SceneError> {
    let bytes = crate::input::read_input(path)
        .map_err(|e| SceneError::new(path, format!("cannot read PLY file: {e}")))?;
    let read = read_ply(&bytes, path, loading)?;
    drop(bytes);
    Ok(place(read, transform, origin))
}

/// The body's encoding.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Encoding {
    Ascii,
    Little,
    Big,
}

/// A PLY scalar type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Type {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Type {
    fn parse(word: &str) -> Option<Type> {
        Some(match word {
            "char" | "int8" => Type::I8,
            "uchar" | "uint8" => Type::U8,
            "short" | "int16" => Type::I16,
            "ushort" | "uint16" => Type::U16,
            "int" | "int32" => Type::I32,
            "uint" | "uint32" => Type::U32,
            "float" | "float32" => Type::F32,
            "double" | "float64" => Type::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Type::I8 | Type::U8 => 1,
            Type::I16 | Type::U16 => 2,
            Type::I32 | Type::U32 | Type::F32 => 4,
            Type::F64 => 8,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Type::F32 | Type::F64)
    }

    fn name(self) -> &'static str {
        match self {
            Type::I8 => "char",
            Type::U8 => "uchar",
            Type::I16 => "short",
            Type::U16 => "ushort",
            Type::I32 => "int",
            Type::U32 => "uint",
            Type::F32 => "float",
            Type::F64 => "double",
        }
    }

    /// The range of an integer type.
    fn range(self) -> (i64, i64) {
        match self {
            Type::I8 => (i8::MIN.into(), i8::MAX.into()),
            Type::U8 => (0, u8::MAX.into()),
            Type::I16 => (i16::MIN.into(), i16::MAX.into()),
            Type::U16 => (0, u16::MAX.into()),
            Type::I32 => (i32::MIN.into(), i32::MAX.into()),
            _ => (0, u32::MAX.into()),
        }
    }
}

/// A property's shape.
#[derive(Clone, Copy, Debug)]
enum Kind {
    Scalar(Type),
    List { count: Type, item: Type },
}

#[derive(Debug)]
struct Property {
    name: String,
    kind: Kind,
    line: usize,
}

#[derive(Debug)]
struct Element {
    name: String,
    count: u64,
    line: usize,
    properties: Vec<Property>,
}

impl Element {
    fn find(&self, name: &str) -> Option<(usize, &Property)> {
        self.properties
            .iter()
            .enumerate()
            .find(|(_, p)| p.name == name)
    }

    /// The fewest bytes one item takes in `encoding`.
    fn min_size(&self, encoding: Encoding) -> u64 {
        self.properties
            .iter()
            .map(|p| match (encoding, p.kind) {
                (Encoding::Ascii, _) => 2,
                (_, Kind::Scalar(t)) => t.size() as u64,
                (_, Kind::List { count, .. }) => count.size() as u64,
            })
            .sum()
    }
}

#[derive(Debug)]
struct Header {
    encoding: Encoding,
    elements: Vec<Element>,
    /// The byte where the body starts.
    body: usize,
    /// The line of `end_header`.
    end_line: usize,
}

/// Reads the header, checking its counts against the bytes that follow it.
fn parse_header(bytes: &[u8], path: &Path) -> Result<Header, SceneError> {
    let mut pos = 0;
    let mut line_no = 0;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        if pos >= bytes.len() {
            let message = if line_no == 0 {
                "empty file: expected a PLY header".to_string()
            } else {
                "the file ends before end_header".to_string()
            };
            return Err(SceneError::new(path, message).at_line(line_no.max(1)));
        }
        let end = bytes[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |i| pos + i);
        let raw = &bytes[pos..end];
        let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
        pos = (end + 1).min(bytes.len());
        line_no += 1;
        let err = |m: String| SceneError::new(path, m).at_line(line_no);
        let Ok(line) = std::str::from_utf8(raw) else {
            return Err(err("the header is not text".into()));
        };
        let mut words = line.split_ascii_whitespace();
        let first = words.next();
        if line_no == 1 {
            if first != Some("ply") || words.next().is_some() {
                return Err(err(format!(
                    "not a PLY file: the first line is '{}', expected 'ply'",
                    quote(line)
                )));
            }
            continue;
        }
        match first {
            None | Some("comment" | "obj_info") => {}
            Some("format") => {
                let err = |m: String| err(m).with_key("format");
                if encoding.is_some() {
                    return Err(err("a second format line".into()));
                }
                if !elements.is_empty() {
                    return Err(err("format must come before the elements".into()));
                }
                let kind = words.next().unwrap_or("");
                encoding = Some(match kind {
                    "ascii" => Encoding::Ascii,
                    "binary_little_endian" => Encoding::Little,
                    "binary_big_endian" => Encoding::Big,
                    other => {
                        return Err(err(format!(
                            "unknown format '{}': expected ascii, binary_little_endian or \
                             binary_big_endian",
                            quote(other)
                        )))
                    }
                });
                let version = words.next().unwrap_or("");
                if version.parse::<f64>() != Ok(1.0) || words.next().is_some() {
                    return Err(err(format!(
                        "expected version 1.0, got '{}'",
                        quote(version)
                    )));
                }
            }
            Some("element") => {
                let err = |m: String| err(m).with_key("element");
                let (Some(name), Some(count), None) = (words.next(), words.next(), words.next())
                else {
                    return Err(err("expected element NAME COUNT".into()));
                };
                let count: u64 = count.parse().map_err(|_| {
                    err(format!(
                        "element {}: the count '{}' is not a non-negative integer",
                        quote(name),
                        quote(count)
                    ))
                })?;
                if elements.iter().any(|e| e.name == name) {
                    return Err(err(format!("a second element '{}'", quote(name))));
                }
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    line: line_no,
                    properties: Vec::new(),
                });
            }
            Some("property") => {
                let err = |m: String| err(m).with_key("property");
                let Some(element) = elements.last_mut() else {
                    return Err(err("a property before any element".into()));
                };
                let words: Vec<&str> = words.collect();
                let type_of = |w: &str| {
                    Type::parse(w).ok_or_else(|| err(format!("unknown type '{}'", quote(w))))
                };
                let (kind, name) = match words.as_slice() {
                    ["list", count, item, name] => {
                        let count = type_of(count)?;
                        if !count.is_integer() {
                            return Err(err(format!(
                                "a list's count type must be an integer type, got {}",
                                count.name()
                            )));
                        }
                        let item = type_of(item)?;
                        (Kind::List { count, item }, *name)
                    }
                    [ty, name] if *ty != "list" => (Kind::Scalar(type_of(ty)?), *name),
                    _ => {
                        return Err(err(
                            "expected property TYPE NAME or property list COUNT_TYPE TYPE NAME"
                                .into(),
                        ))
                    }
                };
                if element.find(name).is_some() {
                    return Err(err(format!(
                        "a second property '{}' in element {}",
                        quote(name),
                        quote(&element.name)
                    )));
                }
                element.properties.push(Property {
                    name: name.to_string(),
                    kind,
                    line: line_no,
                });
            }
            Some("end_header") => {
                let Some(encoding) = encoding else {
                    return Err(err("no format line before end_header".into()));
                };
                let header = Header {
                    encoding,
                    elements,
                    body: pos,
                    end_line: line_no,
                };
                check_counts(&header, bytes.len() - pos, path)?;
                return Ok(header);
            }
            Some(other) => {
                return Err(err(format!("unknown header keyword '{}'", quote(other))));
            }
        }
    }
}

/// Errors when the elements' counts need more bytes than the body has, so nothing is ever
/// reserved or looped over for a count the file cannot hold.
fn check_counts(header: &Header, remaining: usize, path: &Path) -> Result<(), SceneError> {
    // One byte of slack in ASCII: the last number needs no separator after it.
    let slack = u128::from(header.encoding == Encoding::Ascii);
    let mut needed: u128 = 0;
    for e in &header.elements {
        let size = e.min_size(header.encoding);
        needed += u128::from(e.count) * u128::from(size);
        if needed > remaining as u128 + slack {
            return Err(SceneError::new(
                path,
                format!(
                    "element {} declares {} items of at least {size} bytes each, more than \
                     the {remaining} bytes after the header",
                    quote(&e.name),
                    e.count
                ),
            )
            .at_line(e.line)
            .with_key(e.name.clone()));
        }
    }
    Ok(())
}

/// What a vertex property fills.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Slot {
    Position(usize),
    Normal(usize),
    /// A colour channel and what it is divided by (255 for uchar).
    Color(usize, f32),
    Uv(usize),
    Skip,
}

/// The slots of the vertex element's properties, and which optional sets are complete.
struct VertexLayout {
    slots: Vec<Slot>,
    normals: bool,
    colors: bool,
    uvs: bool,
}

fn vertex_layout(
    e: &Element,
    path: &Path,
    loading: &mut Loading,
) -> Result<VertexLayout, SceneError> {
    let mut slots = vec![Slot::Skip; e.properties.len()];
    let scalar = |name: &str| -> Result<Option<(usize, Type, usize)>, SceneError> {
        match e.find(name) {
            None => Ok(None),
            Some((i, p)) => match p.kind {
                Kind::Scalar(t) => Ok(Some((i, t, p.line))),
                Kind::List { .. } => Err(SceneError::new(path, "must be a scalar, not a list")
                    .at_line(p.line)
                    .with_key(format!("vertex.{name}"))),
            },
        }
    };
    for (k, name) in ["x", "y", "z"].into_iter().enumerate() {
        let Some((i, ..)) = scalar(name)? else {
            return Err(SceneError::new(
                path,
                format!("the vertex element has no {name} property"),
            )
            .at_line(e.line)
            .with_key("vertex"));
        };
        slots[i] = Slot::Position(k);
    }
    // An optional set counts when all its members are scalars; a partial one is warned about.
    let mut set = |names: &[&str], what: &str| {
        let found: Vec<Option<(usize, Type, usize)>> =
            names.iter().map(|m| scalar(m)).collect::<Result<_, _>>()?;
        match found.iter().filter(|f| f.is_some()).count() {
            0 => return Ok(None),
            c if c < names.len() => {
                let message = format!(
                    "the vertex element has only some of {}: its {what} are ignored",
                    names.join(" ")
                );
                loading.warnings.push(path, Some(e.line), message);
                return Ok(None);
            }
            _ => {}
        }
        Ok::<_, SceneError>(Some(found.into_iter().flatten().collect::<Vec<_>>()))
    };
    let normals = set(&["nx", "ny", "nz"], "normals")?;
    if let Some(found) = &normals {
        for (k, &(i, ..)) in found.iter().enumerate() {
            slots[i] = Slot::Normal(k);
        }
    }
    let colors = set(&["red", "green", "blue"], "colours")?;
    if let Some(found) = &colors {
        for (k, &(i, t, line)) in found.iter().enumerate() {
            let scale = match t {
                Type::U8 => 255.0,
                Type::U16 => 65535.0,
                Type::F32 | Type::F64 => 1.0,
                other => {
                    let key = format!("vertex.{}", e.properties[i].name);
                    return Err(SceneError::new(
                        path,
                        format!(
                            "colour type {} not supported (uchar, ushort, float or double)",
                            other.name()
                        ),
                    )
                    .at_line(line)
                    .with_key(key));
                }
            };
            slots[i] = Slot::Color(k, scale);
        }
    }
    let mut uvs = None;
    for pair in [["u", "v"], ["s", "t"], ["texture_u", "texture_v"]] {
        if let Some(found) = set(&pair, "texture coordinates")? {
            uvs = Some(found);
            break;
        }
    }
    if let Some(found) = &uvs {
        for (k, &(i, ..)) in found.iter().enumerate() {
            slots[i] = Slot::Uv(k);
        }
    }
    Ok(VertexLayout {
        slots,
        normals: normals.is_some(),
        colors: colors.is_some(),
        uvs: uvs.is_some(),
    })
}

/// The index list of a `face` or `tristrips` element: its position among the properties.
fn index_list(e: &Element, names: &[&str], path: &Path) -> Result<Option<usize>, SceneError> {
    let Some((i, p)) = names.iter().find_map(|n| e.find(n)) else {
        return Ok(None);
    };
    let key = format!("{}.{}", e.name, p.name);
    let err = |m: String| {
        SceneError::new(path, m)
            .at_line(p.line)
            .with_key(key.clone())
    };
    match p.kind {
        Kind::List { item, .. } if item.is_integer() => Ok(Some(i)),
        Kind::List { item, .. } => Err(err(format!(
            "indices must have an integer type, got {}",
            item.name()
        ))),
        Kind::Scalar(_) => Err(err("must be a list".into())),
    }
}

/// Why reading a value failed.
enum Fail {
    /// The file ended.
    End,
    /// The value is wrong, and why.
    Bad(String),
}

/// The body, read value by value.
struct Body<'a> {
    bytes: &'a [u8],
    pos: usize,
    encoding: Encoding,
    /// ASCII: the line of the last token read.
    line: usize,
    /// ASCII: the line the cursor is on (past the last token's trailing newlines).
    next_line: usize,
}

impl<'a> Body<'a> {
    fn token(&mut self) -> Result<&'a str, Fail> {
        while let Some(&b) = self.bytes.get(self.pos) {
            if b == b'\n' {
                self.next_line += 1;
            } else if !b.is_ascii_whitespace() {
                break;
            }
            self.pos += 1;
        }
        let start = self.pos;
        while self
            .bytes
            .get(self.pos)
            .is_some_and(|b| !b.is_ascii_whitespace())
        {
            self.pos += 1;
        }
        if start == self.pos {
            return Err(Fail::End);
        }
        self.line = self.next_line;
        let raw = &self.bytes[start..self.pos];
        std::str::from_utf8(raw).map_err(|_| {
            Fail::Bad(format!(
                "not a number: '{}'",
                quote(&String::from_utf8_lossy(raw))
            ))
        })
    }

    /// The next value of type `ty`, as f64 (exact for every PLY type).
    fn scalar(&mut self, ty: Type) -> Result<f64, Fail> {
        let big = match self.encoding {
            Encoding::Ascii => return parse_ascii(self.token()?, ty),
            Encoding::Little => false,
            Encoding::Big => true,
        };
        let n = ty.size();
        let Some(b) = self.bytes.get(self.pos..self.pos + n) else {
            return Err(Fail::End);
        };
        self.pos += n;
        Ok(decode(b, ty, big))
    }

    /// A list's length.
    fn count(&mut self, ty: Type) -> Result<u64, Fail> {
        let n = self.scalar(ty)?;
        if n < 0.0 {
            return Err(Fail::Bad(format!("negative list length {n}")));
        }
        Ok(n as u64)
    }

    /// Skips one property.
    fn skip(&mut self, kind: Kind) -> Result<(), Fail> {
        match kind {
            Kind::Scalar(t) => self.scalar(t).map(drop),
            Kind::List { count, item } => {
                let n = self.count(count)?;
                if self.encoding == Encoding::Ascii {
                    for _ in 0..n {
                        self.scalar(item)?;
                    }
                    return Ok(());
                }
                let bytes = n.checked_mul(item.size() as u64);
                match bytes.and_then(|b| usize::try_from(b).ok()) {
                    Some(b) if b <= self.bytes.len() - self.pos => {
                        self.pos += b;
                        Ok(())
                    }
                    _ => Err(Fail::End),
                }
            }
        }
    }

    /// The error for `fail` while reading `what` (an item), the value starting at byte `start`.
    fn error(&self, start: usize, fail: Fail, what: &str, key: &str, path: &Path) -> SceneError {
        let ascii = self.encoding == Encoding::Ascii;
        let e = match (fail, ascii) {
            (Fail::End, false) => SceneError::new(
                path,
                format!("{what}: the file ends at byte {}", self.bytes.len()),
            ),
            (Fail::Bad(m), false) => SceneError::new(path, format!("{what} (byte {start}): {m}")),
            (Fail::End, true) => {
                SceneError::new(path, format!("{what}: the file ends")).at_line(self.line)
            }
            (Fail::Bad(m), true) => {
                SceneError::new(path, format!("{what}: {m}")).at_line(self.line)
            }
        };
        e.with_key(key)
    }
}

/// An ASCII number of type `ty`: floats rounded to their type, integers checked in its range.
fn parse_ascii(token: &str, ty: Type) -> Result<f64, Fail> {
    let bad = || Fail::Bad(format!("not a {} number: '{}'", ty.name(), quote(token)));
    match ty {
        Type::F32 => match token.parse::<f32>() {
            // Beyond f32's range: the number as written, for the checks to show.
            Ok(x) if x.is_infinite() => token.parse::<f64>().map_err(|_| bad()),
            Ok(x) => Ok(f64::from(x)),
            Err(_) => Err(bad()),
        },
        Type::F64 => token.parse::<f64>().map_err(|_| bad()),
        _ => {
            let v: i64 = token.parse().map_err(|_| bad())?;
            let (lo, hi) = ty.range();
            if v < lo || v > hi {
                return Err(Fail::Bad(format!("{v} is out of range for {}", ty.name())));
            }
            Ok(v as f64)
        }
    }
}

/// A binary value (`b` holds exactly its bytes).
fn decode(b: &[u8], ty: Type, big: bool) -> f64 {
    fn bytes<const N: usize>(b: &[u8]) -> [u8; N] {
        b.try_into().unwrap_or([0; N])
    }
    macro_rules! read {
        ($t:ty) => {{
            let a = bytes(b);
            f64::from(if big {
                <$t>::from_be_bytes(a)
            } else {
                <$t>::from_le_bytes(a)
            })
        }};
    }
    match ty {
        Type::I8 => read!(i8),
        Type::U8 => read!(u8),
        Type::I16 => read!(i16),
        Type::U16 => read!(u16),
        Type::I32 => read!(i32),
        Type::U32 => read!(u32),
        Type::F32 => read!(f32),
        Type::F64 => read!(f64),
    }
}

/// What the file holds, positions in f64 in the file's coordinates.
struct Read {
    positions: Vec<DVec3>,
    /// Per vertex, its usable normal; `None` without normals in the file.
    normals: Option<Vec<Option<Vec3>>>,
    colors: Vec<Vec3>,
    uvs: Vec<Vec2>,
    triangles: Vec<[u32; 3]>,
}

/// What an element is to this reader.
enum Role {
    Vertex(VertexLayout),
    /// Polygons: the index list's position among the properties.
    Face(usize),
    /// Triangle strips: the index list's position.
    Strips(usize),
    Skip,
}

fn read_ply(bytes: &[u8], path: &Path, loading: &mut Loading) -> Result<Read, SceneError> {
    let header = parse_header(bytes, path)?;
    let Some(vertex) = header.elements.iter().find(|e| e.name == "vertex") else {
        return Err(SceneError::new(path, "no vertex element").at_line(header.end_line));
    };
    let Ok(vertices) = u32::try_from(vertex.count) else {
        return Err(SceneError::new(
            path,
            format!("{} vertices: at most {}", vertex.count, u32::MAX),
        )
        .at_line(vertex.line)
        .with_key("vertex"));
    };
    let mut roles = Vec::with_capacity(header.elements.len());
    for e in &header.elements {
        let role = match e.name.as_str() {
            // First: a vertex element without x y z is an error, not an element to skip.
            "vertex" => Role::Vertex(vertex_layout(e, path, loading)?),
            _ if e.properties.is_empty() => Role::Skip,
            "face" => match index_list(e, &["vertex_indices", "vertex_index"], path)? {
                Some(i) => Role::Face(i),
                None => {
                    return Err(SceneError::new(
                        path,
                        "the face element has no vertex_indices list",
                    )
                    .at_line(e.line)
                    .with_key("face"))
                }
            },
            "tristrips" => match index_list(e, &["vertex_indices"], path)? {
                Some(i) => Role::Strips(i),
                None => {
                    return Err(SceneError::new(
                        path,
                        "the tristrips element has no vertex_indices list",
                    )
                    .at_line(e.line)
                    .with_key("tristrips"))
                }
            },
            other => {
                if e.count > 0 {
                    let message = format!("element {} ({} items) skipped", quote(other), e.count);
                    loading.warnings.push(path, Some(e.line), message);
                }
                Role::Skip
            }
        };
        roles.push(role);
    }

    let mut body = Body {
        bytes,
        pos: header.body,
        encoding: header.encoding,
        line: header.end_line,
        next_line: header.end_line + 1,
    };
    // The counts are checked against the file's size (check_counts): reserving is safe.
    let n = vertex.count as usize;
    let mut read = Read {
        positions: Vec::new(),
        normals: None,
        colors: Vec::new(),
        uvs: Vec::new(),
        triangles: Vec::new(),
    };
    // Polygons, flat, with where each starts; triangulated once the positions are known.
    let mut corners: Vec<u32> = Vec::new();
    let mut starts: Vec<usize> = Vec::new();
    // Where the polygons too large to ear-clip start, in case they are concave.
    let mut large: Vec<(usize, usize, usize)> = Vec::new();
    let mut list: Vec<f64> = Vec::new();
    for (e, role) in header.elements.iter().zip(&roles) {
        if e.properties.is_empty() {
            continue;
        }
        let count = e.count;
        let what = |i: u64| format!("{} {i} of {count}", e.name);
        let key = |p: &Property| format!("{}.{}", e.name, p.name);
        match role {
            Role::Vertex(layout) => {
                read.positions.reserve_exact(n);
                let mut normals = layout.normals.then(|| Vec::with_capacity(n));
                if layout.colors {
                    read.colors.reserve_exact(n);
                }
                if layout.uvs {
                    read.uvs.reserve_exact(n);
                }
                for i in 0..count {
                    let (mut p, mut nv, mut c, mut uv) =
                        ([0.0; 3], [0.0f32; 3], [0.0; 3], [0.0; 2]);
                    for (prop, &slot) in e.properties.iter().zip(&layout.slots) {
                        let start = body.pos;
                        let fail =
                            |body: &Body, f: Fail| body.error(start, f, &what(i), &key(prop), path);
                        let Kind::Scalar(ty) = prop.kind else {
                            body.skip(prop.kind).map_err(|f| fail(&body, f))?;
                            continue;
                        };
                        let v = body.scalar(ty).map_err(|f| fail(&body, f))?;
                        match slot {
                            Slot::Position(k) => {
                                if !(v as f32).is_finite() {
                                    let m = format!(
                                        "coordinate {} is not finite in f32",
                                        show_number(v)
                                    );
                                    return Err(fail(&body, Fail::Bad(m)));
                                }
                                p[k] = v;
                            }
                            Slot::Normal(k) => nv[k] = v as f32,
                            Slot::Color(k, scale) => {
                                let value = v as f32 / scale;
                                if !(0.0..=1.0).contains(&value) {
                                    let m = format!(
                                        "colour {} outside [0, 1]{}",
                                        show_number(v),
                                        if scale == 1.0 {
                                            " (0-255 colours should be uchar)"
                                        } else {
                                            ""
                                        }
                                    );
                                    return Err(fail(&body, Fail::Bad(m)));
                                }
                                c[k] = value;
                            }
                            Slot::Uv(k) => {
                                if !(v as f32).is_finite() {
                                    let m = format!(
                                        "texture coordinate {} is not finite in f32",
                                        show_number(v)
                                    );
                                    return Err(fail(&body, Fail::Bad(m)));
                                }
                                uv[k] = v as f32;
                            }
                            Slot::Skip => {}
                        }
                    }
                    read.positions.push(DVec3::from(p));
                    if let Some(normals) = &mut normals {
                        let v = Vec3::from(nv);
                        let len = v.length();
                        normals.push((len.is_finite() && len > 0.0).then(|| v / len));
                    }
                    if layout.colors {
                        read.colors.push(Vec3::from(c));
                    }
                    if layout.uvs {
                        read.uvs.push(Vec2::from(uv));
                    }
                }
                read.normals = normals;
            }
            Role::Face(at) | Role::Strips(at) => {
                let strips = matches!(role, Role::Strips(_));
                if !strips {
                    starts.reserve_exact(count as usize);
                }
                for i in 0..count {
                    for (j, prop) in e.properties.iter().enumerate() {
                        let start = body.pos;
                        let fail =
                            |body: &Body, f: Fail| body.error(start, f, &what(i), &key(prop), path);
                        let (Kind::List { count: ct, item }, true) = (prop.kind, j == *at) else {
                            body.skip(prop.kind).map_err(|f| fail(&body, f))?;
                            continue;
                        };
                        let len = body.count(ct).map_err(|f| fail(&body, f))?;
                        if !strips && len < 3 {
                            let m = format!("a face needs at least 3 vertices, got {len}");
                            return Err(fail(&body, Fail::Bad(m)));
                        }
                        let fits = len
                            .checked_mul(item.size() as u64)
                            .is_some_and(|b| b <= (bytes.len() - body.pos) as u64);
                        if header.encoding != Encoding::Ascii && !fits {
                            return Err(fail(&body, Fail::End));
                        }
                        list.clear();
                        for _ in 0..len {
                            let start = body.pos;
                            let v = body.scalar(item).map_err(|f| fail(&body, f))?;
                            let ok = if strips { v >= -1.0 } else { v >= 0.0 };
                            if !ok || v >= f64::from(vertices) {
                                let m =
                                    format!("vertex index {v} out of range ({vertices} vertices)");
                                return Err(body.error(
                                    start,
                                    Fail::Bad(m),
                                    &what(i),
                                    &key(prop),
                                    path,
                                ));
                            }
                            list.push(v);
                        }
                        if strips {
                            strip_triangles(&list, &mut read.triangles);
                        } else {
                            if list.len() > MAX_CONCAVE_CORNERS {
                                large.push((starts.len(), start, body.line));
                            }
                            starts.push(corners.len());
                            corners.extend(list.iter().map(|&v| v as u32));
                        }
                    }
                }
            }
            Role::Skip => {
                for i in 0..count {
                    for prop in &e.properties {
                        let start = body.pos;
                        body.skip(prop.kind)
                            .map_err(|f| body.error(start, f, &what(i), &key(prop), path))?;
                    }
                }
            }
        }
    }
    let rest = &bytes[body.pos..];
    if header.encoding == Encoding::Ascii {
        if !matches!(body.token(), Err(Fail::End)) {
            return Err(SceneError::new(path, "data after the last element").at_line(body.line));
        }
    } else if !rest.is_empty() {
        let message = format!("{} bytes after the last element ignored", rest.len());
        loading.warnings.push(path, None, message);
    }

    let strips = std::mem::take(&mut read.triangles);
    read.triangles
        .reserve(corners.len().saturating_sub(2 * starts.len()) + strips.len());
    starts.push(corners.len());
    let mut large = large.into_iter().peekable();
    for (f, w) in starts.windows(2).enumerate() {
        let face = &corners[w[0]..w[1]];
        let big = large.next_if(|&(g, ..)| g == f);
        triangulate(face, &read.positions, &mut read.triangles).map_err(|m| {
            let (_, start, line) = big.unwrap_or((f, 0, 0));
            let e = SceneError::new(path, format!("face {f} of {}: {m}", starts.len() - 1));
            let e = match header.encoding {
                Encoding::Ascii => e.at_line(line),
                _ => SceneError {
                    message: format!("face {f} of {} (byte {start}): {m}", starts.len() - 1),
                    ..e
                },
            };
            e.with_key("face.vertex_indices")
        })?;
    }
    read.triangles.extend(strips);
    if read.triangles.is_empty() {
        return Err(SceneError::new(path, "the PLY file has no faces"));
    }
    Ok(read)
}

/// The triangles of one strip list, -1 restarting: alternate triangles reversed so all keep
/// the first one's winding; zero-area stitching triangles left out.
fn strip_triangles(list: &[f64], out: &mut Vec<[u32; 3]>) {
    for strip in list.split(|&v| v < 0.0) {
        for (k, w) in strip.windows(3).enumerate() {
            let [a, b, c] = [w[0], w[1], w[2]].map(|v| v as u32);
            if a == b || b == c || a == c {
                continue;
            }
            out.push(if k % 2 == 0 { [a, b, c] } else { [b, a, c] });
        }
    }
}

/// One polygon's triangles: fanned when convex, else ear-clipped in its best-fit plane.
fn triangulate(face: &[u32], positions: &[DVec3], out: &mut Vec<[u32; 3]>) -> Result<(), String> {
    if let [a, b, c] = *face {
        out.push([a, b, c]);
        return Ok(());
    }
    let first = positions[face[0] as usize];
    // Relative to the first corner, so a polygon far from the origin keeps its shape in f32.
    let points: Vec<Vec3> = face
        .iter()
        .map(|&i| (positions[i as usize] - first).as_vec3())
        .collect();
    if is_convex(&points) {
        out.extend((1..face.len() - 1).map(|k| [face[0], face[k], face[k + 1]]));
        return Ok(());
    }
    if face.len() > MAX_CONCAVE_CORNERS {
        return Err(format!(
            "a concave face of {} corners: at most {MAX_CONCAVE_CORNERS}",
            face.len()
        ));
    }
    out.extend(
        triangulate_polygon(&points)
            .into_iter()
            .map(|t| t.map(|k| face[k as usize])),
    );
    Ok(())
}

/// The mesh, placed as [`crate::obj`] places its meshes: normals from the file where every
/// vertex has a usable one, else computed (the file's kept where given).
fn place(read: Read, transform: &Transform, origin: Origin) -> Placed {
    let Read {
        positions,
        normals,
        colors,
        uvs,
        triangles,
    } = read;
    let (origin, framed) = crate::obj::resolve_origin(origin, transform, positions.iter().copied());
    let normals = match normals {
        Some(given) if given.iter().all(Option::is_some) => given.into_iter().flatten().collect(),
        given => {
            let first = positions.first().copied().unwrap_or(DVec3::ZERO);
            let object: Vec<Vec3> = positions.iter().map(|&p| (p - first).as_vec3()).collect();
            let mut normals = compute_vertex_normals(&object, &triangles);
            for (out, g) in normals.iter_mut().zip(given.into_iter().flatten()) {
                if let Some(g) = g {
                    *out = g;
                }
            }
            normals
        }
    };
    let placer = transform.placer(origin);
    let mut mesh = Mesh {
        positions: positions.into_iter().map(placer).collect(),
        normals,
        indices: triangles,
        colors,
        uvs,
    };
    transform.orient_mesh(&mut mesh);
    (vec![(mesh, None)], origin, framed)
}
