//! The check every OBJ text passes before tobj reads it (the rules are in [`crate::obj`]),
//! run over line-aligned chunks of the text on rayon's workers.
//!
//! A face may name a vertex defined anywhere in the file, so the check takes two passes, each
//! parallel over the chunks. The first counts the statements and reads the `v` lines; the
//! second, with each chunk's starting line, counts and smoothing group then known, checks
//! everything else. A chunk stops at its first error and the second pass stops at the first
//! pass's earliest one, so the error reported is the one on the earliest line, the one a single
//! scan from the top would meet first, whatever the number of chunks or threads.

use std::path::Path;

use glam::Vec3;
use rayon::prelude::*;

use crate::error::{quote, show_number, SceneError};
use crate::obj::{is_convex, MAX_CONCAVE_CORNERS};
use crate::polygon::triangulate_polygon;
use crate::smoothing::{group_normals, GroupNormals, GroupedFace};

/// Bytes of text per chunk: enough that a chunk's overhead is nothing next to its lines, few
/// enough that a large file keeps every worker busy.
pub(crate) const CHUNK_BYTES: usize = 1 << 22;

/// What [`check_obj`] noted on the way for the warnings and for the rewrite before tobj.
#[derive(Debug, Default)]
pub(crate) struct Scanned {
    /// Each `usemtl` name and its 1-based line.
    pub usemtl: Vec<(String, usize)>,
    /// The `l` and `p` elements tobj skips: the first one's 1-based line and the count.
    pub skipped: Option<(usize, usize)>,
    /// Concave faces: their 0-based line and the ear-clipped triangles of their corners.
    pub concave: Vec<(usize, Vec<[u32; 3]>)>,
    /// With smoothing groups and no `vn`: the normals each face corner takes.
    pub smoothing: Option<GroupNormals>,
    /// The `v`, `vt` and `vn` statements before each chunk of [`CHUNK_BYTES`] (what
    /// [`crate::obj_read`] counts first), valid for the text as checked.
    pub element_starts: Vec<[usize; 3]>,
}

/// `text` cut into pieces of about `bytes` (at least one line each), each ending just after a
/// newline (the last at the end of the text), so the pieces' `lines()` are the text's, in
/// order.
pub(crate) fn line_chunks(text: &str, bytes: usize) -> Vec<&str> {
    let bytes = bytes.max(1);
    let mut chunks = Vec::with_capacity(text.len() / bytes + 1);
    let mut rest = text;
    while rest.len() > bytes {
        let cut = rest.as_bytes()[bytes - 1..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(rest.len(), |at| bytes + at);
        let (chunk, tail) = rest.split_at(cut);
        chunks.push(chunk);
        rest = tail;
    }
    if !rest.is_empty() {
        chunks.push(rest);
    }
    chunks
}

/// Whether `split_ascii_whitespace` splits every line of `chunk` as `split_whitespace` does:
/// the chunk is ASCII without vertical tabs (the one ASCII space Unicode counts and
/// `is_ascii_whitespace` does not). The ASCII split is the cheaper.
pub(crate) fn ascii_words(chunk: &str) -> bool {
    chunk.as_bytes().chunks(64).all(|block| {
        block
            .iter()
            .fold(true, |plain, &b| plain & (b < 0x80) & (b != 0x0b))
    })
}

/// A line's words as `split_whitespace` gives them, by the ASCII split where
/// [`ascii_words`] said the line's chunk allows it.
#[derive(Clone)]
pub(crate) enum Words<'a> {
    /// The chunk is ASCII without vertical tabs.
    Ascii(std::str::SplitAsciiWhitespace<'a>),
    /// Any other chunk.
    Unicode(std::str::SplitWhitespace<'a>),
}

impl<'a> Words<'a> {
    /// The words of `line`; `ascii`: [`ascii_words`] of its chunk.
    pub(crate) fn new(line: &'a str, ascii: bool) -> Self {
        if ascii {
            Words::Ascii(line.split_ascii_whitespace())
        } else {
            Words::Unicode(line.split_whitespace())
        }
    }
}

impl<'a> Iterator for Words<'a> {
    type Item = &'a str;

    fn next(&mut self) -> Option<&'a str> {
        match self {
            Words::Ascii(w) => w.next(),
            Words::Unicode(w) => w.next(),
        }
    }
}

/// The parts of a face corner between its slashes, as `split('/')` gives them: corners are a
/// few bytes, where a byte loop beats the general string searcher.
#[derive(Clone)]
pub(crate) struct SlashParts<'a> {
    rest: Option<&'a str>,
}

impl<'a> SlashParts<'a> {
    /// The parts of `corner`.
    pub(crate) fn new(corner: &'a str) -> Self {
        Self { rest: Some(corner) }
    }
}

impl<'a> Iterator for SlashParts<'a> {
    type Item = &'a str;

    fn next(&mut self) -> Option<&'a str> {
        let rest = self.rest?;
        match rest.bytes().position(|b| b == b'/') {
            Some(at) => {
                self.rest = Some(&rest[at + 1..]);
                Some(&rest[..at])
            }
            None => {
                self.rest = None;
                Some(rest)
            }
        }
    }
}

/// The first pass over one chunk.
#[derive(Default)]
struct Counted<'a> {
    lines: usize,
    /// `v`, `vt` and `vn` statements.
    total: [usize; 3],
    has_groups: bool,
    /// The value of the chunk's last `s` statement.
    last_group: Option<&'a str>,
    /// The chunk's vertices, up to its first bad `v` line.
    positions: Vec<Vec3>,
    /// The 0-based line of the chunk's first good `v` line and whether it has a colour.
    first_colored: Option<(usize, bool)>,
    /// The 0-based line of the chunk's first bad `v` line.
    error: Option<usize>,
}

fn count_chunk(chunk: &str) -> Counted<'_> {
    let mut c = Counted::default();
    let ascii = ascii_words(chunk);
    for (i, line) in chunk.lines().enumerate() {
        count_line(i, Words::new(line, ascii), &mut c);
    }
    c
}

/// The first pass over the chunk's 0-based line `i`, whose words are `words`.
fn count_line<'a>(i: usize, mut words: Words<'a>, c: &mut Counted<'a>) {
    c.lines += 1;
    match words.next() {
        Some("v") => {
            c.total[0] += 1;
            if c.error.is_some() {
                return;
            }
            // The vertex number only shows in a message, made again for the error found.
            let colored = c.first_colored.map(|(_, has)| has);
            match read_vertex(words, 0, colored) {
                Ok((p, has)) => {
                    c.first_colored.get_or_insert((i, has));
                    c.positions.push(p);
                }
                Err(_) => c.error = Some(i),
            }
        }
        Some("vt") => c.total[1] += 1,
        Some("vn") => c.total[2] += 1,
        Some("s") => {
            c.has_groups = true;
            c.last_group = Some(words.next().unwrap_or(""));
        }
        _ => {}
    }
}

/// Reads a `v` line's words after `v`: the position and whether it has a colour. `number` is
/// the vertex's 1-based number; `colored`, whether the file's first vertex has a colour
/// (`None` for the first): tobj lines colours up with vertices by count, so a file where only
/// some do would colour the wrong vertices.
fn read_vertex<'a>(
    words: impl Iterator<Item = &'a str>,
    number: usize,
    colored: Option<bool>,
) -> Result<(Vec3, bool), String> {
    // The first six words; `n` counts them all, for the message.
    let mut nums = [""; 6];
    let mut n = 0;
    for w in words {
        if let Some(slot) = nums.get_mut(n) {
            *slot = w;
        }
        n += 1;
    }
    if !matches!(n, 3 | 4 | 6) {
        return Err(format!(
            "expected x y z [w] or x y z r g b, got {n} numbers"
        ));
    }
    let mut values = [0.0f32; 6];
    for (word, value) in nums[..n].iter().zip(&mut values) {
        match word.parse::<f32>() {
            Ok(x) if x.is_finite() => *value = x,
            _ => return Err(format!("not a finite number: {}", quote(word))),
        }
    }
    let has_color = n == 6;
    if colored.is_some_and(|first| first != has_color) {
        let (this, first) = if has_color {
            ("has a colour", "none")
        } else {
            ("has no colour", "one")
        };
        return Err(format!(
            "vertex {number} {this} and the first has {first}: give every vertex one or none"
        ));
    }
    if let Some(c) = values[3..].iter().find(|c| !(0.0..=1.0).contains(*c)) {
        if has_color {
            return Err(format!(
                "vertex colour {} outside [0, 1] (0-255 colours need dividing by 255)",
                show_number(f64::from(*c))
            ));
        }
    }
    Ok((Vec3::new(values[0], values[1], values[2]), has_color))
}

/// Where the second pass over a chunk starts.
struct Start<'p> {
    /// The chunk's first line, 0-based in the file.
    line: usize,
    /// `v`, `vt` and `vn` statements before the chunk.
    seen: [usize; 3],
    /// The smoothing group in force (0: off).
    group: u32,
    /// The file's counts of `v`, `vt` and `vn`.
    total: [usize; 3],
    /// Whether faces are grouped for smoothing (`s` statements and no `vn`).
    grouping: bool,
    /// Every vertex of the file (those before `stop` are all there).
    positions: &'p [Vec3],
    /// The file line (0-based) the pass stops at: the first pass's earliest error.
    stop: usize,
}

/// The second pass over one chunk.
#[derive(Default)]
struct ChunkScan {
    usemtl: Vec<(String, usize)>,
    skipped: Option<(usize, usize)>,
    concave: Vec<(usize, Vec<[u32; 3]>)>,
    grouped: Vec<GroupedFace>,
    error: Option<SceneError>,
}

fn scan_chunk(chunk: &str, start: &Start<'_>, path: &Path) -> ChunkScan {
    let mut out = ChunkScan::default();
    if let Err(e) = scan_lines(chunk, start, path, &mut out) {
        out.error = Some(e);
    }
    out
}

fn scan_lines(
    chunk: &str,
    start: &Start<'_>,
    path: &Path,
    out: &mut ChunkScan,
) -> Result<(), SceneError> {
    let mut at = Position {
        seen: start.seen,
        group: start.group,
    };
    let ascii = ascii_words(chunk);
    for (i, line) in (start.line..).zip(chunk.lines()) {
        if i >= start.stop {
            break;
        }
        scan_line(i, line, Words::new(line, ascii), start, path, &mut at, out)?;
    }
    Ok(())
}

/// The counts and smoothing group where the second pass stands.
struct Position {
    seen: [usize; 3],
    group: u32,
}

/// The second pass over the file's 0-based line `i`, whose words are `words`.
fn scan_line<'a>(
    i: usize,
    line: &'a str,
    mut words: Words<'a>,
    start: &Start<'_>,
    path: &Path,
    at: &mut Position,
    out: &mut ChunkScan,
) -> Result<(), SceneError> {
    let err = |msg: String| SceneError::new(path, msg).at_line(i + 1);
    match words.next() {
        Some("s") => {
            let value = words.next().unwrap_or("");
            at.group = parse_group(value).map_err(|_| {
                err(format!(
                    "expected off or a group number, got '{}'",
                    quote(value)
                ))
                .with_key("s")
            })?;
        }
        Some("usemtl") => {
            // As tobj reads the name: the rest of the line after the first space.
            let name = line.split_once(' ').unwrap_or_default().1.trim();
            out.usemtl.push((name.to_string(), i + 1));
        }
        Some("l" | "p") => out.skipped.get_or_insert((i + 1, 0)).1 += 1,
        // Checked in the first pass.
        Some("v") => at.seen[0] += 1,
        Some(k @ ("vt" | "vn")) => {
            at.seen[if k == "vt" { 1 } else { 2 }] += 1;
            // tobj reads `vt u v`; a lone `u` would fail inside it with no line.
            let need = if k == "vt" { 2 } else { 3 };
            let count = words.clone().count();
            if count < need {
                return Err(err(format!("expected {need} numbers, got {count}")).with_key(k));
            }
            for n in words {
                if !n.parse::<f32>().is_ok_and(f32::is_finite) {
                    return Err(err(format!("not a finite number: {}", quote(n))).with_key(k));
                }
            }
        }
        Some("f") => check_face(words, i, start, &at.seen, at.group, out)
            .map_err(|m| err(m).with_key("f"))?,
        _ => {}
    }
    Ok(())
}

/// An `s` statement's group: `off` is 0.
fn parse_group(value: &str) -> Result<u32, std::num::ParseIntError> {
    match value {
        "off" => Ok(0),
        _ => value.parse(),
    }
}

/// Checks one `f` line's corners (the words after `f`) and notes it for the smoothing groups
/// and, when concave, for ear clipping. `seen`: the statements before this line.
fn check_face<'a>(
    words: impl Iterator<Item = &'a str> + Clone,
    i: usize,
    start: &Start<'_>,
    seen: &[usize; 3],
    group: u32,
    out: &mut ChunkScan,
) -> Result<(), String> {
    let count = words.clone().count();
    if count < 3 {
        return Err(format!("a face needs at least 3 vertices, got {count}"));
    }
    let total = start.total;
    // Only polygons (for convexity) and smoothing groups need the corners' vertices: a
    // triangle allocates nothing.
    let located = count > 3 || start.grouping;
    let mut at = Vec::with_capacity(if located { count } else { 0 });
    let mut vertices = Vec::with_capacity(if start.grouping { count } else { 0 });
    for corner in words {
        let mut parts = SlashParts::new(corner);
        let first = parts.next().unwrap_or("");
        if first.is_empty() || parts.clone().count() > 2 {
            return Err(format!("malformed vertex '{}'", quote(corner)));
        }
        for (k, part) in std::iter::once(first).chain(parts).enumerate() {
            if part.is_empty() {
                continue;
            }
            let what = ["v", "vt", "vn"][k];
            let idx: i64 = part
                .parse()
                .map_err(|_| format!("malformed index '{}' in '{}'", quote(part), quote(corner)))?;
            let ok = if idx > 0 {
                idx as usize <= total[k]
            } else {
                idx != 0 && idx.unsigned_abs() as usize <= seen[k]
            };
            if !ok {
                return Err(format!(
                    "{what} index {idx} out of range ({} {what} defined)",
                    if idx > 0 { total[k] } else { seen[k] }
                ));
            }
            if k == 0 {
                let v = if idx > 0 {
                    idx as usize - 1
                } else {
                    seen[0] - idx.unsigned_abs() as usize
                };
                // A vertex defined after the face (legal, rare): the face is fanned as tobj
                // does.
                if located {
                    at.push(
                        (v < seen[0])
                            .then(|| start.positions.get(v).copied())
                            .flatten(),
                    );
                }
                if start.grouping {
                    vertices.push(v);
                }
            }
        }
    }
    if start.grouping && at.iter().all(Option::is_some) {
        out.grouped.push(GroupedFace {
            line: i,
            group,
            vertices,
        });
    }
    if count > 3 {
        if let Some(points) = at.into_iter().collect::<Option<Vec<Vec3>>>() {
            if !is_convex(&points) {
                if points.len() > MAX_CONCAVE_CORNERS {
                    return Err(format!(
                        "a concave face of {} corners: at most {MAX_CONCAVE_CORNERS}",
                        points.len()
                    ));
                }
                out.concave.push((i, triangulate_polygon(&points)));
            }
        }
    }
    Ok(())
}

/// Checks `v` and `f` statements (and `vt`, `vn`, `s`) before tobj sees them; the first error
/// in the file names its line.
pub(crate) fn check_obj(text: &str, path: &Path) -> Result<Scanned, SceneError> {
    check_chunked(text, path, CHUNK_BYTES)
}

/// [`check_obj`] over chunks of about `bytes`.
pub(crate) fn check_chunked(text: &str, path: &Path, bytes: usize) -> Result<Scanned, SceneError> {
    let chunks = line_chunks(text, bytes);
    let counted: Vec<Counted<'_>> = chunks.par_iter().map(|c| count_chunk(c)).collect();

    let mut total = [0usize; 3];
    let mut has_groups = false;
    let mut positions = Vec::with_capacity(counted.iter().map(|c| c.positions.len()).sum());
    // The file's first good vertex decides whether every vertex has a colour.
    let colored = counted
        .iter()
        .find_map(|c| c.first_colored.map(|(_, has)| has));
    let mut starts = Vec::with_capacity(chunks.len());
    let (mut line, mut seen, mut group) = (0usize, [0usize; 3], 0u32);
    // The first pass's earliest error: its chunk, its line in the chunk.
    let mut first_error: Option<(usize, usize)> = None;
    for (k, c) in counted.iter().enumerate() {
        starts.push((line, seen, group));
        let mixed = c
            .first_colored
            .filter(|&(_, has)| Some(has) != colored)
            .map(|(at, _)| at);
        if first_error.is_none() {
            first_error = match (c.error, mixed) {
                (Some(a), Some(b)) => Some((k, a.min(b))),
                (a, b) => a.or(b).map(|at| (k, at)),
            };
        }
        line += c.lines;
        for (s, t) in seen.iter_mut().zip(c.total) {
            *s += t;
        }
        for (s, t) in total.iter_mut().zip(c.total) {
            *s += t;
        }
        has_groups |= c.has_groups;
        // A bad group value fails the second pass before any later chunk's error matters.
        if let Some(value) = c.last_group {
            group = parse_group(value).unwrap_or(0);
        }
        positions.extend_from_slice(&c.positions);
    }
    let stop = first_error.map_or(usize::MAX, |(k, at)| starts[k].0 + at);
    // The file's own normals win over its smoothing groups.
    let grouping = has_groups && total[2] == 0;
    let scans: Vec<ChunkScan> = chunks
        .par_iter()
        .zip(&starts)
        .map(|(chunk, &(line, seen, group))| {
            let start = Start {
                line,
                seen,
                group,
                total,
                grouping,
                positions: &positions,
                stop,
            };
            scan_chunk(chunk, &start, path)
        })
        .collect();

    let mut scanned = Scanned {
        element_starts: starts.iter().map(|&(_, seen, _)| seen).collect(),
        ..Scanned::default()
    };
    let mut grouped = Vec::new();
    for s in scans {
        if let Some(e) = s.error {
            return Err(e);
        }
        scanned.usemtl.extend(s.usemtl);
        if let Some((first, count)) = s.skipped {
            scanned.skipped.get_or_insert((first, 0)).1 += count;
        }
        scanned.concave.extend(s.concave);
        grouped.extend(s.grouped);
    }
    if let Some((k, at)) = first_error {
        return Err(vertex_error(chunks[k], at, starts[k], colored, path));
    }
    if grouping && !grouped.is_empty() {
        scanned.smoothing = Some(group_normals(&positions, &grouped));
    }
    Ok(scanned)
}

/// The error of the bad `v` line `at` (0-based in `chunk`), read again with its vertex number
/// and the colour rule as they stand at that line.
fn vertex_error(
    chunk: &str,
    at: usize,
    (line, seen, _): (usize, [usize; 3], u32),
    colored: Option<bool>,
    path: &Path,
) -> SceneError {
    let mut number = seen[0];
    let mut text = "";
    for (i, l) in chunk.lines().enumerate().take(at + 1) {
        if l.split_whitespace().next() == Some("v") {
            number += 1;
        }
        text = if i == at { l } else { text };
    }
    // The colour rule applies from the second vertex on; every one before the file's first
    // error is good.
    let message = read_vertex(
        text.split_whitespace().skip(1),
        number,
        colored.filter(|_| number > 1),
    )
    .err()
    .unwrap_or_else(|| "malformed vertex".to_string());
    SceneError::new(path, message)
        .at_line(line + at + 1)
        .with_key("v")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slash_parts_are_what_split_gives() {
        for corner in [
            "", "/", "1", "1/2", "1//3", "1/2/3", "/2/", "1/2/3/", "-1//", "é/ü//",
        ] {
            let ours: Vec<&str> = SlashParts::new(corner).collect();
            let split: Vec<&str> = corner.split('/').collect();
            assert_eq!(ours, split, "{corner:?}");
        }
    }

    const VALID: &str = "# header\nmtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 0.2 0\n\
        vt 0 0\nvt 1 0\nvt 1 1\ns 1\nusemtl a\nf 1/1 2/2 3/3\nf -5 -4 -3 -2\nl 1 2\n\
        f 1 2 5 3 4\ns off\nf 1 3 4\np 2\nv 2 2 2\nf 4 5 6\ns 2\nf 6 -1 3\nusemtl b c\nf 1 2 7\nv 3 3 3\n";

    /// Files whose first error (1-based line) a reader can count by hand.
    const BAD: &[(&str, usize)] = &[
        ("v 0 0 0\nv 1 0\nv 2 0 0\n", 2),
        ("v 0 0 0\nf 1 1 1\nv 1 0 nan\nf 1 2 3 4\n", 3),
        ("v 0 0 0 1 0 0\nv 1 1 1\nv 1 0 0 2 0 0\n", 2),
        ("v 0 0 0\nv 0 0 0\nv 0 0 0 0.5 0.5 0.5\n", 3),
        ("v 0 0 0 1 0 0\nv 1 1 1 0 9 0\n", 2),
        ("v 0 0 0\nvt 1\nv 0 0 x\n", 2),
        ("v 0 0 0\ns one\nf 1 1 1\nv 1\n", 2),
        ("v 0 0 0\nf 1 2 99\n", 2),
        ("v 0 0 0\nv 1 0 0\nf 1 2 -99\n", 3),
        ("v 0 0 0\nf 1 1//1/1 1\n", 2),
        ("v 0 0 0\nf 1 1\nv 1 2\n", 2),
        ("v 0 0 0\nv 1 0\nf 1 1\n", 2),
    ];

    /// What the check finds, but for the per-chunk counts (which depend on the chunking).
    fn run(text: &str, bytes: usize) -> String {
        let result = check_chunked(text, Path::new("t.obj"), bytes).map(|mut s| {
            s.element_starts.clear();
            s
        });
        format!("{result:?}")
    }

    #[test]
    fn chunks_are_the_texts_lines_in_order() {
        for bytes in [1, 2, 3, 7, 50, 10_000] {
            let chunks = line_chunks(VALID, bytes);
            assert_eq!(chunks.concat(), VALID);
            assert!(chunks[..chunks.len() - 1].iter().all(|c| c.ends_with('\n')));
            let lines: Vec<&str> = chunks.iter().flat_map(|c| c.lines()).collect();
            assert_eq!(lines, VALID.lines().collect::<Vec<_>>());
        }
    }

    #[test]
    fn every_chunking_finds_what_one_scan_finds() {
        let mut texts: Vec<String> = vec![VALID.into(), VALID.replace("vt", "vn 0 0")];
        texts.extend(BAD.iter().map(|(t, _)| t.to_string()));
        // Errors put after a valid prefix, so they fall in later chunks.
        texts.extend(BAD.iter().map(|(t, _)| format!("{VALID}{t}")));
        for text in &texts {
            let whole = run(text, usize::MAX);
            for bytes in [1, 2, 5, 13, 40, 97] {
                assert_eq!(run(text, bytes), whole, "{bytes}-byte chunks of\n{text}");
            }
        }
    }

    #[test]
    fn the_first_error_names_its_line() {
        let prefix = VALID.lines().count();
        for &(text, line) in BAD {
            // After VALID's uncoloured vertices a coloured one is the error: those are
            // counted alone.
            let coloured = text.lines().any(|l| l.split_whitespace().count() == 7);
            for (pre, offset) in [("", 0), (VALID, prefix)] {
                if coloured && !pre.is_empty() {
                    continue;
                }
                let text = format!("{pre}{text}");
                for bytes in [3, usize::MAX] {
                    let e = check_chunked(&text, Path::new("t.obj"), bytes).unwrap_err();
                    assert_eq!(e.line, Some(line + offset), "{text}: {e}");
                }
            }
        }
    }

    #[test]
    fn a_valid_file_is_noted_in_file_order() {
        let s = check_chunked(VALID, Path::new("t.obj"), 4).unwrap();
        let names: Vec<_> = s.usemtl.iter().map(|(n, l)| (n.as_str(), *l)).collect();
        assert_eq!(names, [("a", 12), ("b c", 24)]);
        assert_eq!(s.skipped, Some((15, 2)));
        // The pentagon 1 2 5 3 4 dents in at vertex 5 (0.5, 0.2): three triangles.
        assert_eq!(s.concave.len(), 1);
        assert_eq!(s.concave[0].0, 15);
        assert_eq!(s.concave[0].1.len(), 3);
    }
}
