//! The OBJ geometry reader: what `tobj::load_obj_buf` returns with `single_index`,
//! `triangulate`, `ignore_points` and `ignore_lines`, model for model and number for number,
//! read over line-aligned chunks of the text on rayon's workers.
//!
//! tobj reads one line at a time into a fresh `String` and keeps every face as an enum before
//! it numbers the vertices through a SipHash map, all on one thread, which made it most of a
//! large mesh's load time; no crate reads OBJ in parallel with tobj's semantics (which the
//! rest of [`crate::obj`] and every test is written against), so this one does, in three
//! steps:
//!
//! 1. each chunk counts its `v`, `vt` and `vn` statements (relative indices need the counts
//!    before a face's line), unless the check has just counted them;
//! 2. each chunk parses its numbers and faces (indices resolved, polygons fanned from their
//!    first corner) and lists its `o`, `g`, `mtllib` and `usemtl` statements with the counts
//!    in force there;
//! 3. one walk over those statements, in file order, cuts the faces into models as tobj does
//!    (a new model at `o` / `g` or a change of material after faces; the MTL files loaded
//!    where their `mtllib` stands) and numbers each model's vertices in order of first use.
//!
//! The first error in file order is the one returned, as tobj's single pass would meet it,
//! whatever the chunking. The module is tested against tobj itself on generated and real
//! files.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use tobj::{LoadError, LoadResult, MTLLoadResult, Material, Mesh, Model};

use crate::obj_check::{ascii_words, line_chunks, SlashParts, Words, CHUNK_BYTES};

/// tobj's marker for a corner without a texture coordinate or normal (its `usize::MAX`, which
/// an index of 0 also becomes: `0 - 1` as unsigned).
const MISSING: u32 = u32::MAX;
/// An index that is out of range for any count: a relative index before the first element, or
/// one too large for 32 bits.
const OUT: u32 = u32::MAX - 1;

/// One face corner: position, texture coordinate and normal indices (0-based, resolved).
type Corner = [u32; 3];

/// Reads `text` as `tobj::load_obj_buf` does with [`crate::obj`]'s options, calling
/// `load_mtl` for each `mtllib` in file order. `starts`: the `v`, `vt` and `vn` statements
/// before each chunk of [`CHUNK_BYTES`] where the check has counted them on this very text
/// (step 1 is then skipped), else `None`.
pub(crate) fn read_obj<L>(text: &str, starts: Option<Vec<[usize; 3]>>, load_mtl: L) -> LoadResult
where
    L: FnMut(&Path) -> MTLLoadResult,
{
    read_obj_chunked(text, CHUNK_BYTES, starts, load_mtl)
}

/// [`read_obj`] over chunks of about `bytes`.
fn read_obj_chunked<L>(
    text: &str,
    bytes: usize,
    starts: Option<Vec<[usize; 3]>>,
    mut load_mtl: L,
) -> LoadResult
where
    L: FnMut(&Path) -> MTLLoadResult,
{
    let chunks = line_chunks(text, bytes);
    let starts = match starts {
        Some(starts) if starts.len() == chunks.len() => starts,
        _ => element_starts(&chunks),
    };
    let mut read: Vec<ChunkRead> = chunks
        .par_iter()
        .zip(&starts)
        .map(|(c, start)| read_chunk(c, *start))
        .collect();

    // Each chunk's start in the colours (a vertex has a colour or not, so those are only
    // known now), then the chunks' elements in one array each, each chunk's copy freed as
    // it is moved.
    let mut color_starts = Vec::with_capacity(read.len());
    let mut colors = 0;
    for r in &read {
        color_starts.push(colors);
        colors += r.colors.len();
    }
    let mut gather = |part: fn(&mut ChunkRead) -> &mut Vec<f64>| {
        let mut all = Vec::with_capacity(read.iter_mut().map(|r| part(r).len()).sum());
        for r in &mut read {
            all.extend_from_slice(&std::mem::take(part(r)));
        }
        all
    };
    let elements = Elements {
        positions: gather(|r| &mut r.positions),
        colors: gather(|r| &mut r.colors),
        texcoords: gather(|r| &mut r.texcoords),
        normals: gather(|r| &mut r.normals),
    };

    let mut models = Vec::new();
    let mut materials = Materials::default();
    let mut current = Current {
        name: "unnamed_object".to_owned(),
        material: None,
        spans: Vec::new(),
        faces: 0,
    };
    let mut numbering = Numbering::default();
    for (i, r) in read.iter().enumerate() {
        let mut cursor = Cursor::default();
        for event in &r.events {
            current.take_faces(i, &mut cursor, event.at.corners, event.at.faces);
            let base = Limits::at(&starts[i], color_starts[i], &event.at);
            match &event.kind {
                EventKind::Error(e) => return Err(*e),
                EventKind::Object(name) => {
                    if current.faces > 0 {
                        models.push(current.pop(&read, &elements, &base, &mut numbering)?);
                    }
                    current.name = name.clone();
                }
                EventKind::Mtllib(path) => materials.merge(load_mtl(path)),
                EventKind::Usemtl(name) => {
                    let material = materials.map.get(name).copied();
                    if current.material != material && current.faces > 0 {
                        models.push(current.pop(&read, &elements, &base, &mut numbering)?);
                    }
                    current.material = material;
                }
            }
        }
        current.take_faces(i, &mut cursor, r.corners.len(), r.faces);
    }
    let all = Limits {
        positions: elements.positions.len() / 3,
        texcoords: elements.texcoords.len() / 2,
        normals: elements.normals.len() / 3,
        colors: elements.colors.len(),
    };
    models.push(current.pop(&read, &elements, &all, &mut numbering)?);
    Ok((models, materials.finish()))
}

/// The `v`, `vt` and `vn` statements before each chunk.
fn element_starts(chunks: &[&str]) -> Vec<[usize; 3]> {
    let counts: Vec<[usize; 3]> = chunks.par_iter().map(|c| count_elements(c)).collect();
    let mut starts = Vec::with_capacity(chunks.len());
    let mut seen = [0usize; 3];
    for c in &counts {
        starts.push(seen);
        for k in 0..3 {
            seen[k] += c[k];
        }
    }
    starts
}

/// The counts of `v`, `vt` and `vn` statements in a chunk.
fn count_elements(chunk: &str) -> [usize; 3] {
    let mut n = [0; 3];
    let ascii = ascii_words(chunk);
    for line in chunk.lines() {
        match Words::new(line, ascii).next() {
            Some("v") => n[0] += 1,
            Some("vt") => n[1] += 1,
            Some("vn") => n[2] += 1,
            _ => {}
        }
    }
    n
}

/// What a chunk holds, read.
#[derive(Default)]
struct ChunkRead {
    positions: Vec<f64>,
    colors: Vec<f64>,
    texcoords: Vec<f64>,
    normals: Vec<f64>,
    /// The triangles' corners, three per triangle, in order.
    corners: Vec<Corner>,
    /// Face statements (`f`, `l`), points and lines included: tobj starts a model after any.
    faces: usize,
    /// The statements that shape models, and the chunk's first error, in order.
    events: Vec<Event>,
}

/// A chunk's counts so far, where an event stands.
#[derive(Clone, Copy, Default)]
struct At {
    positions: usize,
    texcoords: usize,
    normals: usize,
    colors: usize,
    corners: usize,
    faces: usize,
}

struct Event {
    at: At,
    kind: EventKind,
}

enum EventKind {
    /// `o` or `g`, with the name tobj gives the model.
    Object(String),
    Mtllib(PathBuf),
    Usemtl(String),
    /// The chunk's first error; nothing after it was read.
    Error(LoadError),
}

fn read_chunk(chunk: &str, start: [usize; 3]) -> ChunkRead {
    let mut r = ChunkRead::default();
    let ascii = ascii_words(chunk);
    for line in chunk.lines() {
        if let Err(e) = read_line(line, Words::new(line, ascii), &start, &mut r) {
            let at = r.at();
            r.events.push(Event {
                at,
                kind: EventKind::Error(e),
            });
            break;
        }
    }
    r
}

impl ChunkRead {
    fn at(&self) -> At {
        At {
            positions: self.positions.len() / 3,
            texcoords: self.texcoords.len() / 2,
            normals: self.normals.len() / 3,
            colors: self.colors.len(),
            corners: self.corners.len(),
            faces: self.faces,
        }
    }

    fn event(&mut self, kind: EventKind) {
        let at = self.at();
        self.events.push(Event { at, kind });
    }
}

/// One line, as tobj's `parse_obj_line` reads it; `words` are its words.
fn read_line<'a>(
    line: &'a str,
    mut words: Words<'a>,
    start: &[usize; 3],
    r: &mut ChunkRead,
) -> Result<(), LoadError> {
    match words.next() {
        Some("v") => {
            if !push_floats(&mut words, &mut r.positions, 3) {
                return Err(LoadError::PositionParseError);
            }
            let Some(first) = words.next() else {
                return Ok(());
            };
            match (words.next(), words.next()) {
                (None, _) => {
                    let w: f64 = first.parse().map_err(|_| LoadError::PositionParseError)?;
                    if w == 0.0 {
                        return Err(LoadError::ScalingByZeroError);
                    }
                    for c in r.positions.iter_mut().rev().take(3) {
                        *c /= w;
                    }
                }
                (Some(_), None) => return Err(LoadError::ColorParseError),
                (Some(second), Some(third)) => {
                    if words.next().is_some() {
                        return Err(LoadError::ColorParseError);
                    }
                    // tobj keeps the components up to the first that is not a number.
                    for c in [first, second, third] {
                        match c.parse::<f64>() {
                            Ok(x) => r.colors.push(x),
                            Err(_) => break,
                        }
                    }
                }
            }
        }
        Some("vt") if !push_floats(&mut words, &mut r.texcoords, 2) => {
            return Err(LoadError::TexcoordParseError);
        }
        Some("vn") if !push_floats(&mut words, &mut r.normals, 3) => {
            return Err(LoadError::NormalParseError);
        }
        Some("f") | Some("l") => {
            let sizes = [
                start[0] + r.positions.len() / 3,
                start[1] + r.texcoords.len() / 2,
                start[2] + r.normals.len() / 3,
            ];
            read_face(words, sizes, &mut r.corners)?;
            r.faces += 1;
        }
        Some("o") | Some("g") => {
            let first = line.chars().next().map_or(0, char::len_utf8);
            let name = line[first..].trim();
            let name = if name.is_empty() {
                "unnamed_object"
            } else {
                name
            };
            r.event(EventKind::Object(name.to_owned()));
        }
        Some("mtllib") => {
            // The file name may hold spaces: the rest of the line after the first one.
            let name = line.split_once(' ').unwrap_or_default().1.trim();
            r.event(EventKind::Mtllib(PathBuf::from(name)));
        }
        Some("usemtl") => {
            let name = line.split_once(' ').unwrap_or_default().1.trim();
            if name.is_empty() {
                return Err(LoadError::MaterialParseError);
            }
            r.event(EventKind::Usemtl(name.to_owned()));
        }
        _ => {}
    }
    Ok(())
}

/// Appends the next `n` words as numbers; false unless there were `n` and all parsed.
fn push_floats<'a>(
    words: &mut impl Iterator<Item = &'a str>,
    out: &mut Vec<f64>,
    n: usize,
) -> bool {
    let before = out.len();
    for w in words.take(n) {
        match w.parse::<f64>() {
            Ok(x) => out.push(x),
            Err(_) => return false,
        }
    }
    out.len() == before + n
}

/// A face's corners, fanned into triangles from the first; points and lines (one or two
/// corners) are read and dropped.
fn read_face<'a>(
    words: impl Iterator<Item = &'a str>,
    sizes: [usize; 3],
    corners: &mut Vec<Corner>,
) -> Result<(), LoadError> {
    let mut n = 0;
    let mut first = [MISSING; 3];
    let mut last = [MISSING; 3];
    for w in words {
        let corner = read_corner(w, sizes).ok_or(LoadError::FaceParseError)?;
        n += 1;
        match n {
            1 => first = corner,
            2 => {}
            _ => corners.extend_from_slice(&[first, last, corner]),
        }
        last = corner;
    }
    if n == 0 {
        // tobj fails on an empty polygon only where it exports the model; the file is
        // malformed either way.
        return Err(LoadError::InvalidPolygon);
    }
    Ok(())
}

/// One corner `v`, `v/vt`, `v//vn` or `v/vt/vn`; `None` where tobj's `VertexIndices::parse`
/// fails.
fn read_corner(word: &str, sizes: [usize; 3]) -> Option<Corner> {
    let mut corner = [MISSING; 3];
    for (k, part) in SlashParts::new(word).enumerate() {
        if part.is_empty() {
            continue;
        }
        let x: isize = part.parse().ok()?;
        let slot = corner.get_mut(k)?;
        let index = if x < 0 { sizes[k] as isize + x } else { x - 1 };
        *slot = match index {
            -1 => MISSING,
            i if i < 0 || i >= OUT as isize => OUT,
            i => i as u32,
        };
    }
    Some(corner)
}

/// Every chunk's elements, in file order.
struct Elements {
    positions: Vec<f64>,
    colors: Vec<f64>,
    texcoords: Vec<f64>,
    normals: Vec<f64>,
}

/// The counts of elements defined before a line of the file: what a model ending there may
/// index (tobj exports a model with the arrays as they are when it ends).
struct Limits {
    positions: usize,
    texcoords: usize,
    normals: usize,
    /// Colour components.
    colors: usize,
}

impl Limits {
    fn at(start: &[usize; 3], color_start: usize, at: &At) -> Self {
        Self {
            positions: start[0] + at.positions,
            texcoords: start[1] + at.texcoords,
            normals: start[2] + at.normals,
            colors: color_start + at.colors,
        }
    }
}

/// How far into a chunk's corners and faces the walk has taken.
#[derive(Default)]
struct Cursor {
    corners: usize,
    faces: usize,
}

/// The model being gathered in the walk.
struct Current {
    name: String,
    material: Option<usize>,
    /// Its corners: (chunk, first corner, end).
    spans: Vec<(usize, usize, usize)>,
    faces: usize,
}

impl Current {
    /// Adds the chunk's corners and faces up to the given counts.
    fn take_faces(&mut self, chunk: usize, cursor: &mut Cursor, corners: usize, faces: usize) {
        if corners > cursor.corners {
            self.spans.push((chunk, cursor.corners, corners));
        }
        self.faces += faces - cursor.faces;
        cursor.corners = corners;
        cursor.faces = faces;
    }

    /// The model gathered so far, ending where `limits` were counted; the next starts empty.
    fn pop(
        &mut self,
        read: &[ChunkRead],
        elements: &Elements,
        limits: &Limits,
        numbering: &mut Numbering,
    ) -> Result<Model, LoadError> {
        let corners = self.spans.iter().map(|&(c, a, b)| &read[c].corners[a..b]);
        let count = self.spans.iter().map(|&(_, a, b)| b - a).sum();
        let mesh = numbering.export(corners, count, elements, limits, self.material)?;
        self.spans.clear();
        self.faces = 0;
        Ok(Model::new(mesh, self.name.clone()))
    }
}

/// Numbers a model's vertices in order of first use, as tobj's `export_faces` does with its
/// map from corner to vertex. Most positions are used with one texture coordinate and normal,
/// so a corner is looked up first by its position in a table the size of the file's
/// positions, and only a position's second and later combinations go to a hash map.
#[derive(Default)]
struct Numbering {
    /// Per file position: the model's first vertex made from it, or [`MISSING`].
    first: Vec<u32>,
    /// The model's vertices' corners, by vertex number.
    keys: Vec<Corner>,
    more: HashMap<Corner, u32>,
}

impl Numbering {
    /// The mesh of the `corners` (`count` of them) in `spans`.
    fn export<'a>(
        &mut self,
        spans: impl Iterator<Item = &'a [Corner]>,
        count: usize,
        elements: &Elements,
        limits: &Limits,
        material_id: Option<usize>,
    ) -> Result<Mesh, LoadError> {
        if self.first.len() < limits.positions {
            self.first.resize(limits.positions, MISSING);
        }
        // A model has at most as many vertices as corners or positions, and mostly about
        // that many: reserved once rather than grown by copies.
        let vertices = count.min(limits.positions);
        let mut mesh = Mesh {
            material_id,
            indices: Vec::with_capacity(count),
            positions: Vec::with_capacity(vertices * 3),
            ..Mesh::default()
        };
        let result = self.number(spans, elements, limits, &mut mesh);
        // Ready for the next model: only the positions this one used are reset.
        for key in self.keys.drain(..) {
            if let Some(slot) = self.first.get_mut(key[0] as usize) {
                *slot = MISSING;
            }
        }
        self.more.clear();
        result.map(|()| mesh)
    }

    fn number<'a>(
        &mut self,
        spans: impl Iterator<Item = &'a [Corner]>,
        elements: &Elements,
        limits: &Limits,
        mesh: &mut Mesh,
    ) -> Result<(), LoadError> {
        let texcoords = &elements.texcoords[..limits.texcoords * 2];
        let normals = &elements.normals[..limits.normals * 3];
        let colors = &elements.colors[..limits.colors];
        for span in spans {
            for &corner in span {
                let v = corner[0] as usize;
                if v >= limits.positions {
                    return Err(LoadError::FaceVertexOutOfBounds);
                }
                let first = self.first[v];
                let found = if first == MISSING {
                    None
                } else if self.keys[first as usize] == corner {
                    Some(first)
                } else {
                    self.more.get(&corner).copied()
                };
                if let Some(index) = found {
                    mesh.indices.push(index);
                    continue;
                }
                let next = self.keys.len() as u32;
                mesh.positions
                    .extend_from_slice(&elements.positions[v * 3..v * 3 + 3]);
                // As tobj: an element is copied where the file has any of its kind and the
                // corner names one.
                let copies = [
                    (texcoords, 2, corner[1], LoadError::FaceTexCoordOutOfBounds),
                    (normals, 3, corner[2], LoadError::FaceNormalOutOfBounds),
                    (colors, 3, corner[0], LoadError::FaceColorOutOfBounds),
                ];
                let outs = [
                    &mut mesh.texcoords,
                    &mut mesh.normals,
                    &mut mesh.vertex_color,
                ];
                for ((from, width, index, error), out) in copies.into_iter().zip(outs) {
                    if !from.is_empty() && index != MISSING {
                        let at = index as usize * width;
                        out.extend_from_slice(from.get(at..at + width).ok_or(error)?);
                    }
                }
                if first == MISSING {
                    self.first[v] = next;
                } else {
                    self.more.insert(corner, next);
                }
                self.keys.push(corner);
                mesh.indices.push(next);
            }
        }
        Ok(())
    }
}

/// The materials the `mtllib` statements loaded so far, merged as tobj merges them.
#[derive(Default)]
struct Materials {
    list: Vec<Material>,
    map: HashMap<String, usize>,
    error: Option<LoadError>,
}

impl Materials {
    fn merge(&mut self, loaded: MTLLoadResult) {
        match loaded {
            Ok((mut list, map)) => {
                let offset = self.list.len();
                self.list.append(&mut list);
                for (name, i) in map {
                    self.map.insert(name, i + offset);
                }
            }
            Err(e) => self.error = Some(e),
        }
    }

    fn finish(self) -> Result<Vec<Material>, LoadError> {
        match self.error {
            Some(e) if self.list.is_empty() => Err(e),
            _ => Ok(self.list),
        }
    }
}

#[cfg(test)]
mod tests;
