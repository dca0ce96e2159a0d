//! PLY loading: the three encodings of one file read the same, polygons and strips become the
//! triangles written out here by hand, every malformed file is an error naming its line or
//! byte (never a panic, never an allocation the file cannot back), and the Stanford bunny's
//! PLY files agree with each other and with its OBJ.
//!
//! The files are written here value by value ([`file`]: ASCII text, or each value's
//! `to_le_bytes` / `to_be_bytes`), so offsets and lines in the expected errors are counted
//! from what was written, not from the reader.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3};
use whitted_scene::*;

// ---- Counting the bytes a load allocates (the measure of "bounded work") ----

struct Counting;

thread_local! {
    static ALLOCATED: Cell<u64> = const { Cell::new(0) };
}

fn track(bytes: usize) {
    let _ = ALLOCATED.try_with(|a| a.set(a.get() + bytes as u64));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        track(layout.size());
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        track(new_size);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// `f()`, and the bytes it allocated on this thread.
fn allocated<T>(f: impl FnOnce() -> T) -> (T, u64) {
    let before = ALLOCATED.with(Cell::get);
    let out = f();
    (out, ALLOCATED.with(Cell::get) - before)
}

// ---- Writing PLY files ----

#[derive(Clone, Copy, Debug, PartialEq)]
enum Enc {
    Ascii,
    Le,
    Be,
}

const ENCODINGS: [Enc; 3] = [Enc::Ascii, Enc::Le, Enc::Be];

impl Enc {
    fn format(self) -> &'static str {
        match self {
            Enc::Ascii => "ascii",
            Enc::Le => "binary_little_endian",
            Enc::Be => "binary_big_endian",
        }
    }
}

/// One value as its declared type.
#[derive(Clone, Copy, Debug)]
enum V {
    I8(i8),
    U8(u8),
    U16(u16),
    I32(i32),
    U32(u32),
    F32(f32),
    F64(f64),
}

impl V {
    fn write(self, enc: Enc, out: &mut Vec<u8>) {
        macro_rules! bytes {
            ($x:expr) => {
                match enc {
                    Enc::Le => out.extend_from_slice(&$x.to_le_bytes()),
                    Enc::Be => out.extend_from_slice(&$x.to_be_bytes()),
                    Enc::Ascii => out.extend_from_slice($x.to_string().as_bytes()),
                }
            };
        }
        match self {
            V::I8(x) => bytes!(x),
            V::U8(x) => bytes!(x),
            V::U16(x) => bytes!(x),
            V::I32(x) => bytes!(x),
            V::U32(x) => bytes!(x),
            V::F32(x) => bytes!(x),
            V::F64(x) => bytes!(x),
        }
    }
}

/// The header: `ply`, the format line, `rest` (element and property lines), `end_header`.
fn header(enc: Enc, rest: &str) -> String {
    format!("ply\nformat {} 1.0\n{rest}end_header\n", enc.format())
}

/// A whole file: the header, then the rows (one item each; a line each in ASCII).
fn file(enc: Enc, rest: &str, rows: &[Vec<V>]) -> Vec<u8> {
    let mut out = header(enc, rest).into_bytes();
    for row in rows {
        for (i, v) in row.iter().enumerate() {
            if enc == Enc::Ascii && i > 0 {
                out.push(b' ');
            }
            v.write(enc, &mut out);
        }
        if enc == Enc::Ascii {
            out.push(b'\n');
        }
    }
    out
}

/// Where value `col` of row `row` starts in the binary `file(enc, rest, rows)`.
fn offset(enc: Enc, rest: &str, rows: &[Vec<V>], row: usize, col: usize) -> usize {
    let mut before = rows[..row].to_vec();
    before.push(rows[row][..col].to_vec());
    file(enc, rest, &before).len()
}

/// The 1-based line of row `row` in the ASCII file.
fn line_of_row(rest: &str, row: usize) -> usize {
    header(Enc::Ascii, rest).lines().count() + row + 1
}

fn f(x: f32) -> V {
    V::F32(x)
}

fn write(name: &str, bytes: &[u8]) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, bytes).unwrap();
    (dir, path)
}

fn parse(enc: Enc, rest: &str, rows: &[Vec<V>]) -> Result<Mesh, SceneError> {
    parse_ply(&file(enc, rest, rows), Path::new("t.ply"))
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).length() < 1e-6
}

// ---- Reading ----

const FULL: &str = "comment every vertex property whitted reads
element vertex 3
property float x
property float y
property float z
property float nx
property float ny
property float nz
property uchar red
property uchar green
property uchar blue
property uchar alpha
property float u
property float v
element face 1
property list uchar int vertex_indices
";

fn full_rows() -> Vec<Vec<V>> {
    let vertex = |p: [f32; 3], n: [f32; 3], c: [u8; 4], uv: [f32; 2]| {
        let mut row: Vec<V> = p.iter().chain(&n).map(|&x| f(x)).collect();
        row.extend(c.map(V::U8));
        row.extend(uv.map(f));
        row
    };
    vec![
        vertex(
            [0.1, -2.5, 3.0],
            [0.0, 3.0, 4.0],
            [0, 51, 102, 7],
            [0.25, 0.5],
        ),
        vertex(
            [1.1, -2.5, 3.0],
            [0.0, 0.0, 2.0],
            [153, 204, 255, 0],
            [1.0, 0.0],
        ),
        vertex(
            [0.1, -1.5, 3.0],
            [-1.0, 0.0, 0.0],
            [255, 0, 51, 255],
            [0.0, 1.0],
        ),
        vec![V::U8(3), V::I32(0), V::I32(1), V::I32(2)],
    ]
}

#[test]
fn every_encoding_gives_the_positions_normals_colours_and_uvs_written() {
    for enc in ENCODINGS {
        let mesh = parse(enc, FULL, &full_rows()).unwrap();
        // Positions as the f32 values written (an ASCII float read as f32, as binary stores it).
        assert_eq!(
            mesh.positions,
            [
                Vec3::new(0.1, -2.5, 3.0),
                Vec3::new(1.1, -2.5, 3.0),
                Vec3::new(0.1, -1.5, 3.0)
            ],
            "{enc:?}"
        );
        assert!(close(mesh.normals[0], Vec3::new(0.0, 0.6, 0.8)), "{enc:?}");
        assert_eq!(mesh.normals[1], Vec3::Z, "{enc:?}");
        assert_eq!(mesh.normals[2], -Vec3::X, "{enc:?}");
        // uchar c means c/255: 51 is 0.2, 102 is 0.4, ... (alpha ignored).
        assert_eq!(
            mesh.colors,
            [
                Vec3::new(0.0, 0.2, 0.4),
                Vec3::new(0.6, 0.8, 1.0),
                Vec3::new(1.0, 0.0, 0.2)
            ],
            "{enc:?}"
        );
        assert_eq!(
            mesh.uvs,
            [Vec2::new(0.25, 0.5), Vec2::X, Vec2::Y],
            "{enc:?}"
        );
        assert_eq!(mesh.indices, [[0, 1, 2]], "{enc:?}");
    }
}

#[test]
fn doubles_float_colours_other_uv_names_and_no_normals() {
    let rest = "element vertex 3
property double x
property double y
property double z
property float red
property float green
property float blue
property double s
property double t
element face 1
property list ushort uint vertex_indices
";
    let v = |x: f64, y: f64, c: f32| {
        vec![
            V::F64(x),
            V::F64(y),
            V::F64(0.0),
            f(c),
            f(c),
            f(c),
            V::F64(x),
            V::F64(y),
        ]
    };
    let rows = vec![
        v(0.0, 0.0, 0.0),
        v(0.0, 1.0, 0.5),
        v(1.0, 0.0, 1.0),
        vec![V::U16(3), V::U32(0), V::U32(1), V::U32(2)],
    ];
    for enc in ENCODINGS {
        let mesh = parse(enc, rest, &rows).unwrap();
        assert_eq!(mesh.positions, [Vec3::ZERO, Vec3::Y, Vec3::X], "{enc:?}");
        assert_eq!(mesh.colors, [Vec3::ZERO, Vec3::splat(0.5), Vec3::ONE]);
        assert_eq!(mesh.uvs, [Vec2::ZERO, Vec2::Y, Vec2::X]);
        // (0,0) -> (0,1) -> (1,0) turns clockwise seen from +z: the computed normals face -z.
        assert!(mesh.normals.iter().all(|&n| n == -Vec3::Z), "{enc:?}");
    }
}

#[test]
fn a_zero_normal_is_replaced_by_the_computed_one() {
    let rest = "element vertex 3
property float x
property float y
property float z
property float nx
property float ny
property float nz
element face 1
property list uchar uchar vertex_indices
";
    let rows = vec![
        vec![f(0.0), f(0.0), f(0.0), f(0.0), f(0.0), f(0.0)],
        vec![f(1.0), f(0.0), f(0.0), f(1.0), f(0.0), f(0.0)],
        vec![f(0.0), f(1.0), f(0.0), f(1.0), f(0.0), f(0.0)],
        vec![V::U8(3), V::U8(0), V::U8(1), V::U8(2)],
    ];
    for enc in ENCODINGS {
        let mesh = parse(enc, rest, &rows).unwrap();
        // Counter-clockwise in the xy plane: +z for the vertex without a usable normal.
        assert_eq!(mesh.normals, [Vec3::Z, Vec3::X, Vec3::X], "{enc:?}");
    }
}

const XY: &str = "element vertex 5
property float x
property float y
property float z
element face 1
property list uchar int vertex_indices
";

fn xy_rows(points: &[[f32; 2]], face: &[i32]) -> Vec<Vec<V>> {
    let mut rows: Vec<Vec<V>> = points
        .iter()
        .map(|p| vec![f(p[0]), f(p[1]), f(0.0)])
        .collect();
    let mut list = vec![V::U8(face.len() as u8)];
    list.extend(face.iter().map(|&i| V::I32(i)));
    rows.push(list);
    rows
}

#[test]
fn a_convex_polygon_is_fanned_from_its_first_corner() {
    let rest = XY.replace("vertex 5", "vertex 4");
    let rows = xy_rows(
        &[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
        &[0, 1, 2, 3],
    );
    for enc in ENCODINGS {
        let mesh = parse(enc, &rest, &rows).unwrap();
        assert_eq!(mesh.indices, [[0, 1, 2], [0, 2, 3]], "{enc:?}");
    }
}

/// `t` rotated so that its smallest index comes first (the winding kept).
fn canonical(t: [u32; 3]) -> [u32; 3] {
    let k = (0..3).min_by_key(|&k| t[k]).unwrap();
    [t[k], t[(k + 1) % 3], t[(k + 2) % 3]]
}

#[test]
fn a_concave_polygon_is_ear_clipped() {
    // Counter-clockwise with a notch at corner 3 (1, 0.5): the fan from corner 0 would take
    // (0, 2, 3), which winds backwards. The only diagonals inside the polygon are 3-0 and 3-1,
    // so its one triangulation is (3 4 0), (0 1 3), (1 2 3).
    let points = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [1.0, 0.5], [0.0, 2.0]];
    let rows = xy_rows(&points, &[0, 1, 2, 3, 4]);
    for enc in ENCODINGS {
        let mesh = parse(enc, XY, &rows).unwrap();
        let mut got: Vec<[u32; 3]> = mesh.indices.iter().map(|&t| canonical(t)).collect();
        got.sort();
        assert_eq!(got, [[0, 1, 3], [0, 3, 4], [1, 2, 3]], "{enc:?}");
    }
}

#[test]
fn triangle_strips_restart_at_minus_one_and_alternate_their_winding() {
    // A zigzag row: even vertices on y = 1, odd ones on y = 0, so every strip triangle winds
    // counter-clockwise seen from +z once the odd ones are turned around.
    let rest = "element vertex 6
property float x
property float y
property float z
element tristrips 2
property list int int vertex_indices
";
    let mut rows: Vec<Vec<V>> = (0..6)
        .map(|i| {
            vec![
                f((i / 2) as f32),
                f(if i % 2 == 0 { 1.0 } else { 0.0 }),
                f(0.0),
            ]
        })
        .collect();
    let strip = |s: &[i32]| {
        let mut row = vec![V::I32(s.len() as i32)];
        row.extend(s.iter().map(|&i| V::I32(i)));
        row
    };
    rows.push(strip(&[0, 1, 2, 3, -1, 2, 3, 4, 5]));
    // Stitching triangles (two equal indices) have no area and are left out, but count for
    // the alternation: (3 4 5) is the strip's second triangle, so it is turned to (4 3 5).
    rows.push(strip(&[3, 3, 4, 5]));
    for enc in ENCODINGS {
        let mesh = parse(enc, rest, &rows).unwrap();
        assert_eq!(
            mesh.indices,
            [[0, 1, 2], [2, 1, 3], [2, 3, 4], [4, 3, 5], [4, 3, 5]],
            "{enc:?}"
        );
        for t in &mesh.indices {
            let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
            assert!((b - a).cross(c - a).z > 0.0, "{enc:?} {t:?}");
        }
    }
}

#[test]
fn unknown_elements_and_properties_are_skipped_by_their_types() {
    let rest = "comment a face element before the vertices, lists and doubles to skip
obj_info made by hand
element material 2
property uchar ambient_red
property list uchar double weights
element face 2
property uchar flags
property list ushort uint vertex_index
property list int float texcoord
element vertex 4
property double confidence
property float x
property list uchar short junk
property float y
property float z
property char tag
element edge 1
property int vertex1
property int vertex2
";
    let vertex = |x: f32, y: f32| {
        vec![
            V::F64(0.5),
            f(x),
            V::U8(2),
            V::U16(7),
            V::U16(9),
            f(y),
            f(0.0),
            V::I8(-3),
        ]
    };
    let rows = vec![
        vec![V::U8(1), V::U8(2), V::F64(0.5), V::F64(-1.0)],
        vec![V::U8(0), V::U8(0)],
        vec![
            V::U8(9),
            V::U16(3),
            V::U32(0),
            V::U32(1),
            V::U32(2),
            V::I32(0),
        ],
        vec![
            V::U8(9),
            V::U16(3),
            V::U32(0),
            V::U32(2),
            V::U32(3),
            V::I32(2),
            f(0.5),
            f(0.5),
        ],
        vertex(0.0, 0.0),
        vertex(1.0, 0.0),
        vertex(1.0, 1.0),
        vertex(0.0, 1.0),
        vec![V::I32(0), V::I32(1)],
    ];
    // `junk`'s two shorts are written as U16: 7 and 9 are the same bits as shorts.
    for enc in ENCODINGS {
        let bytes = file(enc, rest, &rows);
        let (_dir, path) = write("skip.ply", &bytes);
        let scene = load_ply_scene(&path).unwrap();
        let Shape::Mesh(mesh) = &scene.objects[0].shape else {
            panic!("a mesh")
        };
        assert_eq!(
            mesh.positions,
            [Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y]
        );
        assert_eq!(mesh.indices, [[0, 1, 2], [0, 2, 3]], "{enc:?}");
        assert!(mesh.colors.is_empty() && mesh.uvs.is_empty());
        let warnings: Vec<String> = scene.warnings.iter().map(|w| w.to_string()).collect();
        let line = |name: &str| rest.lines().position(|l| l == name).unwrap() + 3;
        assert!(
            warnings.contains(&format!(
                "{}:{}: element material (2 items) skipped",
                path.display(),
                line("element material 2")
            )),
            "{enc:?}: {warnings:?}"
        );
        assert!(warnings
            .iter()
            .any(|w| w.contains("element edge (1 items) skipped")));
    }
}

#[test]
fn a_bare_ply_is_a_scene_and_a_toml_mesh() {
    let bytes = file(Enc::Le, FULL, &full_rows());
    let (dir, path) = write("tri.ply", &bytes);
    // `load` picks PLY by extension, upper case too.
    let upper = dir.path().join("TRI.PLY");
    std::fs::copy(&path, &upper).unwrap();
    let scene = whitted_scene::load(&upper).unwrap();
    assert!(scene.headlight && scene.lights.len() == 1);
    assert_eq!(scene.materials, [Material::default()]);
    assert_eq!(scene.camera.fov_y, 45.0);
    // In a TOML scene, translated: x + 10 in f64, rounded once.
    let toml = dir.path().join("s.toml");
    std::fs::write(
        &toml,
        "[[objects]]\nmesh = \"tri.ply\"\ntranslate = [10, 0, 0]\n",
    )
    .unwrap();
    let scene = whitted_scene::load(&toml).unwrap();
    let Shape::Mesh(mesh) = &scene.objects[0].shape else {
        panic!("a mesh")
    };
    assert_eq!(
        mesh.positions[0],
        Vec3::new((0.1f32 as f64 + 10.0) as f32, -2.5, 3.0)
    );
    assert_eq!(mesh.colors[1], Vec3::new(0.6, 0.8, 1.0));
    // An unknown extension names .ply among the accepted ones.
    let err = whitted_scene::load(&dir.path().join("x.stl")).unwrap_err();
    assert!(err.message.contains(".ply"), "{err}");
}

// ---- Errors ----

/// Where an error should point: a header or ASCII line, or a binary byte offset.
#[derive(Debug)]
enum At {
    Line(usize),
    Byte(usize),
    File,
}

/// An error case: its name, the file, where the error points, the key, a part of the message.
type Case = (String, Vec<u8>, At, Option<&'static str>, String);

#[test]
fn malformed_files_are_errors_naming_the_line_or_byte_and_the_key() {
    let tri = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n";
    let face = "element face 1\nproperty list uchar int vertex_indices\n";
    let tri_face = format!("{tri}{face}");
    // For the header-only files: no vertex data to need bytes.
    let tri0 = tri.replace("vertex 3", "vertex 0");
    let tri0 = tri0.as_str();
    let verts = || {
        vec![
            vec![f(0.0), f(0.0), f(0.0)],
            vec![f(1.0), f(0.0), f(0.0)],
            vec![f(0.0), f(1.0), f(0.0)],
        ]
    };
    let with = |mut rows: Vec<Vec<V>>, extra: Vec<V>| {
        rows.push(extra);
        rows
    };
    let good_face = || vec![V::U8(3), V::I32(0), V::I32(1), V::I32(2)];
    let raw = |text: &str| text.as_bytes().to_vec();
    let ascii = |rest: &str| header(Enc::Ascii, rest).into_bytes();
    let face0 = |property: &str| ascii(&format!("{tri0}element face 0\n{property}\n"));
    let colour = |ty: &str| {
        let [r, g, b] = ["red", "green", "blue"].map(|c| format!("property {ty} {c}\n"));
        format!("{r}{g}{b}")
    };
    // Each case: the file, where the error points, the key, a part of the message.
    let mut cases: Vec<Case> = vec![
        (
            "not ply".into(),
            raw("plx\nformat ascii 1.0\n"),
            At::Line(1),
            None,
            "not a PLY file".into(),
        ),
        (
            "empty".into(),
            raw(""),
            At::Line(1),
            None,
            "empty file".into(),
        ),
        (
            "no format".into(),
            raw(&format!("ply\n{tri}end_header\n")),
            At::Line(6),
            None,
            "no format line".into(),
        ),
        (
            "unknown format".into(),
            raw("ply\nformat binary 1.0\nend_header\n"),
            At::Line(2),
            Some("format"),
            "unknown format 'binary'".into(),
        ),
        (
            "version".into(),
            raw("ply\nformat ascii 2.0\nend_header\n"),
            At::Line(2),
            Some("format"),
            "expected version 1.0".into(),
        ),
        (
            "negative count".into(),
            raw("ply\nformat ascii 1.0\nelement vertex -3\nend_header\n"),
            At::Line(3),
            Some("element"),
            "not a non-negative integer".into(),
        ),
        (
            "property first".into(),
            raw("ply\nformat ascii 1.0\nproperty float x\nend_header\n"),
            At::Line(3),
            Some("property"),
            "before any element".into(),
        ),
        (
            "unknown type".into(),
            raw("ply\nformat ascii 1.0\nelement vertex 0\nproperty flt x\nend_header\n"),
            At::Line(4),
            Some("property"),
            "unknown type 'flt'".into(),
        ),
        (
            "float list count".into(),
            ascii(&format!(
                "{tri}element face 0\nproperty list float int vertex_indices\n"
            )),
            At::Line(8),
            Some("property"),
            "count type must be an integer type, got float".into(),
        ),
        (
            "duplicate property".into(),
            ascii("element vertex 0\nproperty float x\nproperty float x\n"),
            At::Line(5),
            Some("property"),
            "a second property 'x'".into(),
        ),
        (
            "duplicate element".into(),
            raw(&header(Enc::Ascii, &format!("{tri}{tri}"))),
            At::Line(7),
            Some("element"),
            "a second element 'vertex'".into(),
        ),
        (
            "no end_header".into(),
            raw("ply\nformat ascii 1.0\nelement vertex 1\n"),
            At::Line(3),
            None,
            "ends before end_header".into(),
        ),
        (
            "unknown keyword".into(),
            raw("ply\nformat ascii 1.0\nelemnt vertex 1\nend_header\n"),
            At::Line(3),
            None,
            "unknown header keyword 'elemnt'".into(),
        ),
        (
            "no z".into(),
            raw(&header(
                Enc::Ascii,
                "element vertex 0\nproperty float x\nproperty float y\n",
            )),
            At::Line(3),
            Some("vertex"),
            "no z property".into(),
        ),
        (
            "no vertex".into(),
            raw(&header(Enc::Ascii, &face.replace("face 1", "face 0"))),
            At::Line(5),
            None,
            "no vertex element".into(),
        ),
        (
            "x a list".into(),
            ascii(&tri0.replace("property float x", "property list uchar float x")),
            At::Line(4),
            Some("vertex.x"),
            "must be a scalar".into(),
        ),
        (
            "scalar indices".into(),
            face0("property int vertex_indices"),
            At::Line(8),
            Some("face.vertex_indices"),
            "must be a list".into(),
        ),
        (
            "float indices".into(),
            face0("property list uchar float vertex_indices"),
            At::Line(8),
            Some("face.vertex_indices"),
            "integer type, got float".into(),
        ),
        (
            "no index list".into(),
            face0("property uchar flags"),
            At::Line(7),
            Some("face"),
            "no vertex_indices list".into(),
        ),
        (
            "int colour".into(),
            ascii(&format!("{tri0}{}", colour("int"))),
            At::Line(7),
            Some("vertex.red"),
            "colour type int not supported".into(),
        ),
        (
            "hostile vertex count".into(),
            {
                let mut b = raw(&header(
                    Enc::Le,
                    &tri.replace("vertex 3", "vertex 4000000000"),
                ));
                b.extend([0u8; 200]);
                b
            },
            At::Line(3),
            Some("vertex"),
            "4000000000 items of at least 12 bytes each, more than the 200 bytes".into(),
        ),
        (
            "hostile face count".into(),
            {
                let rest = tri_face.replace("face 1", "face 99");
                let mut b = file(Enc::Ascii, &rest, &with(verts(), good_face()));
                b.extend(b"3 0 1 2\n");
                b
            },
            At::Line(7),
            Some("face"),
            "declares 99 items of at least 2 bytes each".into(),
        ),
    ];
    // ASCII bodies: (name, rows, the row and value that fail, key, message part).
    let ascii_body: Vec<(&str, String, usize, &str, &str)> = vec![
        (
            "not a number",
            tri_face.clone(),
            1,
            "vertex.y",
            "vertex 1 of 3: not a float number: 'abc'",
        ),
        (
            "too large for f32",
            tri_face.clone(),
            2,
            "vertex.x",
            "vertex 2 of 3: coordinate 1e39 is not finite in f32",
        ),
        (
            "short face",
            tri_face.clone(),
            3,
            "face.vertex_indices",
            "face 0 of 1: a face needs at least 3 vertices, got 2",
        ),
        (
            "index out of range",
            tri_face.clone(),
            3,
            "face.vertex_indices",
            "face 0 of 1: vertex index 3 out of range (3 vertices)",
        ),
        (
            "uchar out of range",
            format!("{tri}{}{face}", colour("uchar")),
            0,
            "vertex.green",
            "vertex 0 of 3: 300 is out of range for uchar",
        ),
        (
            "float colour above 1",
            format!("{tri}{}{face}", colour("float")),
            0,
            "vertex.blue",
            "vertex 0 of 3: colour 1.5 outside [0, 1]",
        ),
        (
            "strip index",
            format!("{tri}element tristrips 1\nproperty list int int vertex_indices\n"),
            3,
            "tristrips.vertex_indices",
            "tristrips 0 of 1: vertex index -2 out of range",
        ),
    ];
    for (name, rest, row, key, message) in ascii_body {
        let mut text = String::from_utf8(header(Enc::Ascii, &rest).into_bytes()).unwrap();
        let colored = rest.contains("red");
        let body: [&str; 4] = match name {
            "not a number" => ["0 0 0", "1 abc 0", "0 1 0", "3 0 1 2"],
            "too large for f32" => ["0 0 0", "1 0 0", "1e39 1 0", "3 0 1 2"],
            "short face" => ["0 0 0", "1 0 0", "0 1 0", "2 0 1"],
            "index out of range" => ["0 0 0", "1 0 0", "0 1 0", "3 0 1 3"],
            "strip index" => ["0 0 0", "1 0 0", "0 1 0", "4 0 1 -2 2"],
            _ if name.starts_with("uchar") => {
                ["0 0 0 1 300 2", "1 0 0 0 0 0", "0 1 0 0 0 0", "3 0 1 2"]
            }
            _ => ["0 0 0 0 0.5 1.5", "1 0 0 0 0 0", "0 1 0 0 0 0", "3 0 1 2"],
        };
        assert_eq!(colored, body[0].split(' ').count() == 6);
        for l in body {
            text += l;
            text += "\n";
        }
        cases.push((
            name.into(),
            text.into_bytes(),
            At::Line(line_of_row(&rest, row)),
            Some(key),
            message.into(),
        ));
    }
    // A truncated ASCII face: the file ends (its last line named); data after the last element.
    let mut text = file(Enc::Ascii, &tri_face, &verts());
    text.extend(b"4 0 1 2\n");
    let face_line = line_of_row(&tri_face, 3);
    cases.push((
        "ascii ends".into(),
        text,
        At::Line(face_line),
        Some("face.vertex_indices"),
        "face 0 of 1: the file ends".into(),
    ));
    let mut text = file(Enc::Ascii, &tri_face, &with(verts(), good_face()));
    text.extend(b"\n\n7\n");
    cases.push((
        "trailing".into(),
        text,
        At::Line(face_line + 3),
        None,
        "data after the last element".into(),
    ));
    cases.push((
        "no faces".into(),
        file(Enc::Ascii, tri, &verts()),
        At::File,
        None,
        "the PLY file has no faces".into(),
    ));

    // Binary bodies, both byte orders: the offset of the failing value, counted here.
    for enc in [Enc::Le, Enc::Be] {
        let e = enc.format();
        let rows = with(verts(), vec![V::U8(3), V::I32(0), V::I32(1), V::I32(3)]);
        cases.push((
            format!("{e} index"),
            file(enc, &tri_face, &rows),
            At::Byte(offset(enc, &tri_face, &rows, 3, 3)),
            Some("face.vertex_indices"),
            "face 0 of 1 (byte N): vertex index 3 out of range (3 vertices)".into(),
        ));
        let rest = tri_face.replace("uchar int", "char int");
        let rows = with(verts(), vec![V::I8(-3), V::I32(0), V::I32(1), V::I32(2)]);
        cases.push((
            format!("{e} negative length"),
            file(enc, &rest, &rows),
            At::Byte(offset(enc, &rest, &rows, 3, 0)),
            Some("face.vertex_indices"),
            "face 0 of 1 (byte N): negative list length -3".into(),
        ));
        let mut rows = with(verts(), good_face());
        rows[1][1] = f(f32::NAN);
        cases.push((
            format!("{e} nan"),
            file(enc, &tri_face, &rows),
            At::Byte(offset(enc, &tri_face, &rows, 1, 1)),
            Some("vertex.y"),
            "vertex 1 of 3 (byte N): coordinate NaN is not finite in f32".into(),
        ));
        // A list of 200 shorts in a vertex: the file ends inside it.
        let rest = format!("{tri}property list uchar short extra\n{face}");
        let mut rows: Vec<Vec<V>> = verts()
            .into_iter()
            .map(|mut r| {
                r.push(V::U8(0));
                r
            })
            .collect();
        rows[1][3] = V::U8(200);
        rows.push(good_face());
        let bytes = file(enc, &rest, &rows);
        let len = bytes.len();
        cases.push((
            format!("{e} vertex list ends"),
            bytes,
            At::Byte(len),
            Some("vertex.extra"),
            format!("vertex 1 of 3: the file ends at byte {len}"),
        ));
        // A face list longer than the file.
        let rows = with(verts(), vec![V::U8(200), V::I32(0), V::I32(1), V::I32(2)]);
        let bytes = file(enc, &tri_face, &rows);
        let len = bytes.len();
        cases.push((
            format!("{e} face ends"),
            bytes,
            At::Byte(len),
            Some("face.vertex_indices"),
            format!("face 0 of 1: the file ends at byte {len}"),
        ));
        let rest = format!("{tri}{}{face}", colour("float"));
        let mut rows: Vec<Vec<V>> = verts()
            .into_iter()
            .map(|mut r| {
                r.extend([f(0.0), f(0.0), f(0.0)]);
                r
            })
            .collect();
        rows[2][3] = f(-0.25);
        rows.push(good_face());
        cases.push((
            format!("{e} negative colour"),
            file(enc, &rest, &rows),
            At::Byte(offset(enc, &rest, &rows, 2, 3)),
            Some("vertex.red"),
            "vertex 2 of 3 (byte N): colour -0.25 outside [0, 1]".into(),
        ));
    }

    for (name, bytes, at, key, message) in cases {
        let (_dir, path) = write("bad.ply", &bytes);
        let err = load_ply(&path).expect_err(&name);
        assert_eq!(err.file, path, "{name}");
        assert_eq!(err.key.as_deref(), key, "{name}: {err}");
        match at {
            At::Line(line) => assert_eq!(err.line, Some(line), "{name}: {err}"),
            At::File => assert_eq!(err.line, None, "{name}: {err}"),
            At::Byte(byte) => {
                assert_eq!(err.line, None, "{name}: {err}");
                let message = message.replace("byte N", &format!("byte {byte}"));
                assert!(
                    err.message.contains(&format!("byte {byte}")),
                    "{name}: {err}"
                );
                assert!(
                    err.message.contains(&message),
                    "{name}: {err} (expected {message})"
                );
                continue;
            }
        }
        assert!(
            err.message.contains(&message),
            "{name}: {err} (expected {message})"
        );
        let shown = err.to_string();
        assert!(shown.starts_with(&path.display().to_string()) && shown.lines().count() == 1);
    }
}

#[test]
fn a_directory_is_not_read() {
    let dir = tempfile::tempdir().unwrap();
    let sub = dir.path().join("d.ply");
    std::fs::create_dir(&sub).unwrap();
    let err = load_ply(&sub).unwrap_err();
    assert!(err.message.contains("not a regular file"), "{err}");
}

#[test]
fn huge_counts_in_a_tiny_file_fail_before_anything_is_reserved() {
    let rest = "element vertex 4000000000
property float x
property float y
property float z
element face 4000000000
property list uint uint vertex_indices
";
    for enc in ENCODINGS {
        let mut bytes = header(enc, rest).into_bytes();
        bytes.extend([b'1'; 200]);
        let (result, bytes_allocated) = allocated(|| parse_ply(&bytes, Path::new("h.ply")));
        let err = result.unwrap_err();
        assert_eq!(
            (err.line, err.key.as_deref()),
            (Some(3), Some("vertex")),
            "{err}"
        );
        assert!(
            bytes_allocated < 64 * 1024,
            "{enc:?}: {bytes_allocated} bytes"
        );
    }
    // A list claiming 4e9 indices in a binary file with a few bytes left.
    let rest = "element vertex 3
property uchar x
property uchar y
property uchar z
element face 1
property list uint uint vertex_indices
";
    let rows = vec![
        vec![V::U8(0), V::U8(0), V::U8(0)],
        vec![V::U8(1), V::U8(0), V::U8(0)],
        vec![V::U8(0), V::U8(1), V::U8(0)],
        vec![V::U32(4_000_000_000), V::U32(0), V::U32(1), V::U32(2)],
    ];
    for enc in ENCODINGS {
        let bytes = file(enc, rest, &rows);
        let (result, bytes_allocated) = allocated(|| parse_ply(&bytes, Path::new("h.ply")));
        let err = result.unwrap_err();
        assert!(err.message.contains("the file ends"), "{enc:?}: {err}");
        assert!(
            bytes_allocated < 64 * 1024,
            "{enc:?}: {bytes_allocated} bytes"
        );
    }
}

// ---- Fuzzing ----

/// Mutates `seed`: byte flips, insertions, deletions, truncation, repeated ranges, and header
/// numbers replaced by huge, negative or odd ones.
fn mutate(rng: &mut fastrand::Rng, seed: &[u8]) -> Vec<u8> {
    let mut b = seed.to_vec();
    for _ in 0..rng.usize(1..=2) {
        let len = b.len().max(1);
        match rng.u8(0..7) {
            0 => {
                let i = rng.usize(..len);
                if let Some(x) = b.get_mut(i) {
                    *x ^= 1 << rng.u8(0..8);
                }
            }
            1 => {
                let i = rng.usize(..=b.len());
                b.insert(i, rng.u8(..));
            }
            2 => {
                let i = rng.usize(..len);
                let j = (i + rng.usize(0..16)).min(b.len());
                b.drain(i.min(b.len())..j);
            }
            3 => b.truncate(rng.usize(..=b.len())),
            4 => {
                let i = rng.usize(..len).min(b.len());
                let j = (i + rng.usize(0..32)).min(b.len());
                let copy = b[i..j].to_vec();
                b.splice(i..i, copy);
            }
            _ => {
                // A number in the header (a count, a version) replaced.
                let end = b.windows(10).position(|w| w == b"end_header").unwrap_or(0);
                let digits: Vec<usize> = (0..end).filter(|&i| b[i].is_ascii_digit()).collect();
                if let Some(&at) = digits.get(rng.usize(..digits.len().max(1))) {
                    let choices = [
                        "4294967295",
                        "4000000000",
                        "0",
                        "-1",
                        "99999999999999999999",
                        "2",
                    ];
                    let with = choices[rng.usize(..choices.len())];
                    b.splice(at..at + 1, with.bytes());
                }
            }
        }
    }
    b
}

#[test]
fn mutated_files_never_panic_and_allocate_in_proportion_to_their_size() {
    let mut seeds: Vec<Vec<u8>> = Vec::new();
    for enc in ENCODINGS {
        seeds.push(file(enc, FULL, &full_rows()));
        let rows = xy_rows(
            &[[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [1.0, 0.5], [0.0, 2.0]],
            &[0, 1, 2, 3, 4],
        );
        seeds.push(file(enc, XY, &rows));
        let strips = "element vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
                      element tristrips 1\nproperty list uchar int vertex_indices\n";
        let mut rows: Vec<Vec<V>> = (0..4)
            .map(|i| vec![f(i as f32), f((i % 2) as f32), f(0.0)])
            .collect();
        rows.push(vec![
            V::U8(5),
            V::I32(0),
            V::I32(1),
            V::I32(-1),
            V::I32(2),
            V::I32(3),
        ]);
        seeds.push(file(enc, strips, &rows));
    }
    let mut rng = fastrand::Rng::with_seed(0x9e3779b97f4a7c15);
    let (mut loaded, mut rejected) = (0, 0);
    for n in 0..6000 {
        let seed = &seeds[n % seeds.len()];
        let input = mutate(&mut rng, seed);
        let path = Path::new("fuzz.ply");
        let run = catch_unwind(AssertUnwindSafe(|| allocated(|| parse_ply(&input, path))));
        let Ok((result, bytes)) = run else {
            panic!(
                "panicked on input {n}: {:?}",
                String::from_utf8_lossy(&input)
            );
        };
        // A load never allocates more than a fixed amount per byte of input.
        let bound = 64 * 1024 + 200 * input.len() as u64;
        assert!(
            bytes <= bound,
            "input {n}: {bytes} bytes allocated for {} bytes",
            input.len()
        );
        match result {
            Ok(mesh) => {
                loaded += 1;
                let v = mesh.positions.len() as u32;
                assert!(mesh.indices.iter().flatten().all(|&i| i < v), "input {n}");
                assert_eq!(mesh.normals.len(), mesh.positions.len());
            }
            Err(err) => {
                rejected += 1;
                let shown = err.to_string();
                assert!(
                    shown.starts_with("fuzz.ply") && shown.lines().count() == 1,
                    "{shown}"
                );
                assert!(!err.message.is_empty());
            }
        }
    }
    // Both outcomes are exercised, not only the header check.
    assert!(
        loaded > 100 && rejected > 3000,
        "{loaded} loaded, {rejected} rejected"
    );
}

// ---- The Stanford bunny (skipped when the data folder is absent) ----

#[path = "../../../tests/common/external.rs"]
mod external;

#[test]
fn the_bunny_reads_the_same_from_binary_ascii_and_obj() {
    let Some(dir) = external::external("models", "the bunny PLY and OBJ files") else {
        return;
    };
    let binary = load_ply(&dir.join("bunny_colors_binary.ply")).unwrap();
    let ascii = load_ply(&dir.join("bunny_colors_ascii.ply")).unwrap();
    // The header says 34834 vertices and 69451 faces (written by trimesh).
    assert_eq!(
        (binary.positions.len(), binary.indices.len()),
        (34834, 69451)
    );
    // The ASCII file prints each float with 8 decimals, enough to give back the same f32.
    assert_eq!(ascii.positions, binary.positions);
    assert_eq!(ascii.colors, binary.colors);
    assert_eq!(ascii.indices, binary.indices);
    assert_eq!(binary.colors.len(), binary.positions.len());
    // The first vertex as its ASCII line writes it: -0.03783000 0.12794000 0.00447500 93 156 140.
    assert_eq!(binary.positions[0], Vec3::new(-0.03783, 0.12794, 0.004475));
    assert_eq!(
        binary.colors[0],
        Vec3::new(93.0 / 255.0, 156.0 / 255.0, 140.0 / 255.0)
    );
    // The OBJ has 35947 `v` lines, 1113 of them used by no face (dropped by the OBJ loader
    // and by the PLY's writer), and the same 69451 faces in the same order: every triangle's
    // corners are the same points.
    let obj = load_obj(&dir.join("stanford-bunny.obj")).unwrap();
    assert_eq!(obj.len(), 1);
    let obj = &obj[0].0;
    assert_eq!((obj.positions.len(), obj.indices.len()), (34834, 69451));
    let corners = |m: &Mesh, t: [u32; 3]| t.map(|i| m.positions[i as usize]);
    let differing = binary
        .indices
        .iter()
        .zip(&obj.indices)
        .filter(|(a, b)| corners(&binary, **a) != corners(obj, **b))
        .count();
    assert_eq!(differing, 0);
}
