//! The reader against tobj itself, the reference it replaces: the same models, numbers and
//! errors, on any chunking.

use std::fmt::Write as _;
use std::io::Cursor;
use std::path::Path;

use super::*;

const MTL: &str = "newmtl red\nKd 1 0 0\nnewmtl green\nKd 0 1 0\nnewmtl blue\nKd 0 0 1\n";

/// Chunk sizes from one line per chunk up to the whole text in one.
const CHUNKINGS: [usize; 5] = [1, 7, 64, 1000, usize::MAX];

/// The options whitted's reader stands for: single_index and triangulate, points and lines
/// ignored. Set field by field: tobj's optional features (merging, reordering) add fields to
/// `LoadOptions`.
#[allow(clippy::field_reassign_with_default)]
fn load_options() -> tobj::LoadOptions {
    let mut options = tobj::LoadOptions::default();
    options.single_index = true;
    options.triangulate = true;
    options.ignore_points = true;
    options.ignore_lines = true;
    options
}

fn mtl(_: &Path) -> MTLLoadResult {
    tobj::load_mtl_buf(&mut Cursor::new(MTL.as_bytes()))
}

fn tobj_read(text: &str) -> LoadResult {
    tobj::load_obj_buf(&mut Cursor::new(text.as_bytes()), &load_options(), mtl)
}

/// Everything the loader reads of a result, exactly (Debug prints floats to round trip).
fn summary(result: &LoadResult) -> String {
    match result {
        Err(e) => format!("error {e:?}"),
        Ok((models, materials)) => {
            let mut s = String::new();
            for m in models {
                let mesh = &m.mesh;
                writeln!(
                    s,
                    "model {:?} material {:?}\n p {:?}\n c {:?}\n n {:?}\n t {:?}\n i {:?}\n a {:?}",
                    m.name,
                    mesh.material_id,
                    mesh.positions,
                    mesh.vertex_color,
                    mesh.normals,
                    mesh.texcoords,
                    mesh.indices,
                    mesh.face_arities
                )
                .unwrap();
            }
            match materials {
                Ok(list) => {
                    let names: Vec<&str> = list.iter().map(|m| m.name.as_str()).collect();
                    writeln!(s, "materials {names:?}").unwrap();
                }
                Err(e) => writeln!(s, "materials error {e:?}").unwrap(),
            }
            s
        }
    }
}

fn assert_reads_as_tobj(text: &str) {
    let expected = summary(&tobj_read(text));
    for bytes in CHUNKINGS {
        let ours = summary(&read_obj_chunked(text, bytes, None, mtl));
        assert!(
            ours == expected,
            "chunks of {bytes} bytes: differs from tobj on\n{text}\nours:\n{ours}\ntobj:\n{expected}"
        );
    }
}

/// A random OBJ text whose faces name elements defined before them (what the check admits,
/// and what tobj reads without error), in every corner form, with relative indices,
/// polygons, points and lines, objects, groups and materials.
fn random_obj(rng: &mut fastrand::Rng) -> String {
    let mut s = String::new();
    let colored = rng.bool();
    let (mut v, mut vt, mut vn) = (0usize, 0usize, 0usize);
    if rng.bool() {
        s.push_str("mtllib scene.mtl\n");
    }
    let number = |rng: &mut fastrand::Rng| format!("{}", (rng.f64() - 0.5) * 10.0);
    for _ in 0..rng.usize(1..60) {
        match rng.u8(0..16) {
            0..=3 => {
                let mut line = format!("v {} {} {}", number(rng), number(rng), number(rng));
                if colored {
                    write!(line, " {} {} {}", rng.f64(), rng.f64(), rng.f64()).unwrap();
                } else if rng.u8(0..8) == 0 {
                    write!(line, " {}", 0.5 + rng.f64()).unwrap();
                }
                s.push_str(&line);
                v += 1;
            }
            4 => {
                write!(s, "vt {} {}", rng.f64(), rng.f64()).unwrap();
                if rng.bool() {
                    s.push_str(" 0");
                }
                vt += 1;
            }
            5 => {
                write!(s, "vn {} {} {}", number(rng), number(rng), number(rng)).unwrap();
                vn += 1;
            }
            6..=10 if v > 0 => {
                let corners = match rng.u8(0..10) {
                    0 => 1,
                    1 => 2,
                    2..=5 => 3,
                    6 | 7 => 4,
                    _ => rng.usize(5..9),
                };
                s.push_str(if corners == 2 && rng.bool() { "l" } else { "f" });
                // One form per face, as files have them.
                let form = rng.u8(0..4);
                for _ in 0..corners {
                    let index = |rng: &mut fastrand::Rng, n: usize| -> String {
                        let i = rng.usize(0..n);
                        if rng.u8(0..4) == 0 {
                            format!("-{}", n - i)
                        } else {
                            format!("{}", i + 1)
                        }
                    };
                    let p = index(rng, v);
                    let corner = match form {
                        1 if vt > 0 => format!("{p}/{}", index(rng, vt)),
                        2 if vn > 0 => format!("{p}//{}", index(rng, vn)),
                        3 if vt > 0 && vn > 0 => {
                            format!("{p}/{}/{}", index(rng, vt), index(rng, vn))
                        }
                        _ => p,
                    };
                    write!(s, " {corner}").unwrap();
                }
            }
            11 => write!(s, "o part{}", rng.u8(0..3)).unwrap(),
            12 => s.push_str(if rng.bool() { "g" } else { "g  group one " }),
            13 => {
                let names = ["red", "green", "blue", "nowhere"];
                write!(s, "usemtl {}", names[rng.usize(0..4)]).unwrap();
            }
            14 => s.push_str(if rng.bool() { "# a comment" } else { "" }),
            _ => s.push_str("s 1"),
        }
        s.push('\n');
    }
    s
}

#[test]
fn generated_files_read_as_tobj_reads_them() {
    let mut rng = fastrand::Rng::with_seed(21);
    for _ in 0..400 {
        assert_reads_as_tobj(&random_obj(&mut rng));
    }
}

#[test]
fn a_model_without_faces_and_a_file_without_newline_read_as_tobj() {
    assert_reads_as_tobj("");
    assert_reads_as_tobj("v 0 0 0");
    assert_reads_as_tobj("o a\no b\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3");
    assert_reads_as_tobj("v 0 0 0\nv 1 0 0\nv 0 1 0\np 1\nf 1\nl 1 2\nusemtl red\nf 1 2 3\r\n");
}

#[test]
fn the_same_position_with_other_normals_is_a_new_vertex_as_in_tobj() {
    let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvn 0 0 -1\n\
                f 1//1 2//1 3//1\nf 1//2 3//2 2//2\nf 1//1 3//2 2//1\n";
    assert_reads_as_tobj(text);
    let (models, _) = read_obj(text, None, mtl).unwrap();
    // Three positions, each with two normals.
    assert_eq!(models[0].mesh.positions.len(), 6 * 3);
}

#[test]
fn a_face_naming_a_vertex_defined_after_its_object_fails_as_in_tobj() {
    // tobj exports an object with the elements read by its end.
    let text = "o a\nf 1 2 3\no b\nv 0 0 0\nv 1 0 0\nv 0 1 0\n";
    assert_reads_as_tobj(text);
    assert!(read_obj(text, None, mtl).is_err());
    // Within the object, a later definition is fine.
    assert_reads_as_tobj("o a\nf 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n");
}

#[test]
fn malformed_lines_fail_with_tobjs_errors() {
    for text in [
        "v 0 0\n",
        "v 0 0 zero\n",
        "v 0 0 0 0\n",
        "v 0 0 0 1 1\n",
        "v 0 0 0 1 1 1 1\n",
        "vt 0\n",
        "vn 0 0\n",
        "v 0 0 0\nf 1 2/x 3\n",
        "v 0 0 0\nf 1/1/1/1 1 1\n",
        "usemtl\n",
        "v 0 0 0\nv 0 0 0\nf 1 2 3\nf 1 2 3\nv 0 0 0 x\n",
    ] {
        let expected = tobj_read(text);
        assert!(expected.is_err(), "tobj accepts {text:?}");
        assert_reads_as_tobj(text);
    }
}

#[test]
fn the_external_meshes_read_as_tobj_reads_them() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/external/models");
    if !dir.is_dir() {
        eprintln!("skipped: {} not found", dir.display());
        return;
    }
    let mut read = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "obj") {
            let text = std::fs::read_to_string(&path).unwrap();
            let expected = summary(&tobj_read(&text));
            for bytes in [4096, CHUNK_BYTES] {
                let ours = summary(&read_obj_chunked(&text, bytes, None, mtl));
                assert!(ours == expected, "{} differs from tobj", path.display());
            }
            read += 1;
        }
    }
    assert!(read >= 5, "only {read} OBJ files in {}", dir.display());
}

#[test]
fn unicode_spaces_and_vertical_tabs_split_words_as_in_tobj() {
    // tobj splits on Unicode whitespace; the ASCII split must not be taken for these chunks.
    assert_reads_as_tobj("v 0\u{a0}0 0\nv 1 0 0\nv 0\u{b}1 0\nf 1 2 3\n");
    let (models, _) = read_obj("v 0\u{a0}0 0\nv 1 0 0\nv 0\u{b}1 0\nf 1 2 3\n", None, mtl).unwrap();
    assert_eq!(
        models[0].mesh.positions,
        [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]
    );
}

#[test]
fn the_checks_counts_are_the_readers_own() {
    let mut rng = fastrand::Rng::with_seed(5);
    let mut checked = 0;
    for _ in 0..400 {
        let text = random_obj(&mut rng);
        let Ok(scanned) = crate::obj_check::check_chunked(&text, Path::new("t.obj"), 64) else {
            continue;
        };
        let chunks = line_chunks(&text, 64);
        assert_eq!(scanned.element_starts, element_starts(&chunks), "{text}");
        let given = read_obj_chunked(&text, 64, Some(scanned.element_starts), mtl);
        assert_eq!(summary(&given), summary(&tobj_read(&text)), "{text}");
        checked += 1;
    }
    assert!(
        checked > 50,
        "only {checked} generated files passed the check"
    );
}
