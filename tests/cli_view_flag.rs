//! `whitted render --view SIDE`: the automatic camera frames the scene from the side asked for.
//! A box whose six faces have six vertex colours shows, at the image centre, the face whose
//! outward normal points at the eye.

#[path = "common/cli.rs"]
mod cli;

use cli::*;

/// Per face: outward normal, colour, and the four corners (counter-clockwise from outside).
const FACES: [([f32; 3], [f32; 3]); 6] = [
    ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0]),
    ([0.0, 0.0, -1.0], [0.0, 1.0, 1.0]),
    ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
    ([-1.0, 0.0, 0.0], [1.0, 1.0, 0.0]),
    ([0.0, 1.0, 0.0], [0.0, 1.0, 0.0]),
    ([0.0, -1.0, 0.0], [1.0, 0.0, 1.0]),
];

/// A 2 x 1 x 1.5 box, each face its own four vertices in its colour.
fn box_obj() -> String {
    let half = glam::Vec3::new(1.0, 0.5, 0.75);
    let mut obj = String::new();
    for (k, (n, c)) in FACES.iter().enumerate() {
        let n = glam::Vec3::from(*n);
        // Two axes spanning the face, right-handed with the normal.
        let u = if n.x != 0.0 {
            glam::Vec3::Y
        } else {
            glam::Vec3::X
        };
        let v = n.cross(u);
        for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            let p = (n + a * u + b * v) * half;
            obj += &format!("v {} {} {} {} {} {}\n", p.x, p.y, p.z, c[0], c[1], c[2]);
        }
        let i = 4 * k + 1;
        obj += &format!("f {} {} {} {}\n", i, i + 1, i + 2, i + 3);
    }
    obj
}

#[test]
fn each_view_shows_the_face_that_looks_at_it() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("box.obj"), box_obj()).unwrap();
    for (view, face) in [
        ("front", 0),
        ("back", 1),
        ("right", 2),
        ("left", 3),
        ("top", 4),
        ("bottom", 5),
    ] {
        let args = [
            "render", "box.obj", "-q", "--size", "33x33", "--view", view, "-o", "v.png",
        ];
        let out = whitted(dir.path(), &args);
        assert!(out.status.success(), "{view}: {}", stderr(&out));
        let img = image::open(dir.path().join("v.png")).unwrap().to_rgb8();
        let centre = img.get_pixel(16, 16).0;
        // Lit head-on by the headlight, the face shows its colour's channels, and only them.
        let want = FACES[face].1;
        for (k, (&got, &w)) in centre.iter().zip(&want).enumerate() {
            if w > 0.0 {
                assert!(got > 150, "{view}: channel {k} of {centre:?}");
            } else {
                assert!(got < 60, "{view}: channel {k} of {centre:?}");
            }
        }
    }
}

#[test]
fn view_conflicts_with_an_explicit_eye_and_unknown_sides_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    assert_bad_input(
        dir.path(),
        &["render", "--view", "front", "--eye", "0,0,5"],
        "--eye",
    );
    assert_bad_input(dir.path(), &["render", "--view", "side"], "front, back");
}
