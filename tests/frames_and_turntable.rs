//! `whitted render --frames`, `--turntable` and `--resume` end to end: a frame of a sequence is
//! the bytes of the frame rendered alone; a posed frame is the still scene posed by hand
//! (values interpolated in f64 here); a turntable frame is the still with the eye turned by
//! Rodrigues' formula; only the top level is rebuilt where something moves and nothing where
//! only the camera does; `--resume` redoes exactly the missing, truncated and foreign frames;
//! and every misuse is one line and exit 2.

#[path = "common/cli.rs"]
mod cli;

use cli::*;
use glam::DVec3;
use std::path::Path;

/// A unit cube centred at the origin, twelve triangles.
const CUBE: &str = "v -0.5 -0.5 -0.5\nv 0.5 -0.5 -0.5\nv 0.5 0.5 -0.5\nv -0.5 0.5 -0.5\n\
v -0.5 -0.5 0.5\nv 0.5 -0.5 0.5\nv 0.5 0.5 0.5\nv -0.5 0.5 0.5\n\
f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 4 8 7 3\nf 1 5 8 4\nf 2 3 7 6\n";

/// A ground quad, 8 units wide at y = -1.
const GROUND: &str = "v -4 -1 -4\nv 4 -1 -4\nv 4 -1 4\nv -4 -1 4\nf 1 4 3 2\n";

/// The animated scene: `{cube}` and `{light}` and `{eye}` are the parts a still fills in.
fn scene_text(camera: &str, cube: &str, light: &str) -> String {
    format!(
        r#"
[image]
width = 80
height = 60
[camera]
look_at = [0, 0, 0]
{camera}
[[lights]]
diffuse = [0.9, 0.9, 0.9]
specular = [1, 1, 1]
{light}
[materials.red]
diffuse = [0.8, 0.2, 0.2]
specular = [0.5, 0.5, 0.5]
shininess = 30
[materials.mirror]
diffuse = [0.1, 0.1, 0.1]
reflectivity = 0.6
[[objects]]
mesh = "ground.obj"
[[objects]]
sphere = {{ center = [1.2, -0.2, -1.5], radius = 0.8 }}
material = "mirror"
[[objects]]
mesh = "cube.obj"
material = "red"
{cube}
"#
    )
}

const ANIMATED_CAMERA: &str = "eye = [0, 1.5, 6]\n[[camera.keys]]\nframe = 0\neye = [0, 1.5, 6]\n\
[[camera.keys]]\nframe = 4\neye = [2, 2, 5]\n[[camera.keys]]\nframe = 8\neye = [4, 2.5, 3]\n";
const ANIMATED_LIGHT: &str = "position = [3, 4, 5, 1]\n[[lights.keys]]\nframe = 0\n\
position = [3, 4, 5]\n[[lights.keys]]\nframe = 8\nposition = [-3, 5, 4]\n";
const ANIMATED_CUBE: &str = "[[objects.keys]]\nframe = 0\ntranslate = [-1.5, 0, 0]\n\
rotate = [0, 0, 0]\n[[objects.keys]]\nframe = 8\ntranslate = [0.5, 0.25, 1]\nrotate = [0, 90, 30]\n";

fn write_scene(dir: &Path) {
    std::fs::write(dir.join("cube.obj"), CUBE).unwrap();
    std::fs::write(dir.join("ground.obj"), GROUND).unwrap();
    let text = scene_text(ANIMATED_CAMERA, ANIMATED_CUBE, ANIMATED_LIGHT);
    std::fs::write(dir.join("anim.toml"), text).unwrap();
}

fn ok(dir: &Path, args: &[&str]) -> String {
    let out = whitted(dir, args);
    assert!(out.status.success(), "{args:?}: {}", stderr(&out));
    stderr(&out)
}

fn bytes(dir: &Path, name: &str) -> Vec<u8> {
    std::fs::read(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The pixels of two images that differ by more than `levels` 8-bit steps in some channel,
/// and the largest difference in steps.
fn differing(dir: &Path, a: &str, b: &str, levels: f32) -> (usize, f32) {
    let read = |n: &str| whitted_render::output::read_image(&dir.join(n)).unwrap();
    let ((wa, ha, pa), (wb, hb, pb)) = (read(a), read(b));
    assert_eq!((wa, ha), (wb, hb));
    let mut worst = 0f32;
    let count = pa
        .iter()
        .zip(&pb)
        .filter(|(x, y)| {
            let d = (**x - **y).abs().max_element() * 255.0;
            worst = worst.max(d);
            d > levels
        })
        .count();
    (count, worst)
}

/// The `bvh.builds` of a `--stats-json` document.
fn builds(dir: &Path, name: &str) -> u64 {
    let text = String::from_utf8(bytes(dir, name)).unwrap();
    let doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    doc["bvh"]["builds"].as_u64().expect("bvh.builds")
}

#[test]
fn a_frame_of_a_sequence_is_the_frame_rendered_alone() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_scene(d);
    let log = ok(
        d,
        &[
            "render",
            "anim.toml",
            "--frames",
            "0..8:2",
            "-o",
            "seq_##.png",
            "--stats-json",
            "seq_##.json",
            "--aov",
            "depth=seq_##.pfm",
        ],
    );
    // One plain line per frame.
    assert_eq!(log.lines().count(), 5, "{log}");
    assert!(log.contains("frame 8 (5 of 5)"), "{log}");
    for frame in [0u32, 2, 4, 6, 8] {
        let (one, depth) = (format!("one_{frame}.png"), format!("depth=one_{frame}.pfm"));
        let f = frame.to_string();
        let args = [
            "render",
            "anim.toml",
            "--frames",
            &f,
            "-o",
            &one,
            "--aov",
            &depth,
        ];
        ok(d, &args);
        // One framebuffer serves the whole sequence: nothing of a frame shows in the next.
        for (seq, alone) in [
            (format!("seq_{frame:02}.png"), one.clone()),
            (format!("seq_{frame:02}.pfm"), format!("one_{frame}.pfm")),
        ] {
            assert!(
                bytes(d, &seq) == bytes(d, &alone),
                "frame {frame}: {seq} differs from {alone}, the frame alone"
            );
        }
    }
    // The cube moves: the first frame builds the still part and the top level, each later
    // frame the top level alone.
    assert!(builds(d, "seq_00.json") >= 2);
    for frame in [2, 4, 6, 8] {
        assert_eq!(
            builds(d, &format!("seq_{frame:02}.json")),
            1,
            "frame {frame}"
        );
    }
    // Frames differ (the animation does something).
    assert!(bytes(d, "seq_00.png") != bytes(d, "seq_08.png"));
}

/// Linear interpolation in f64, as the test's own reference.
fn lerp(a: [f64; 3], b: [f64; 3], s: f64) -> [f64; 3] {
    [0, 1, 2].map(|i| a[i] + (b[i] - a[i]) * s)
}

fn list(v: [f64; 3]) -> String {
    format!("[{}, {}, {}]", v[0], v[1], v[2])
}

#[test]
fn a_posed_frame_is_the_still_posed_by_hand() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_scene(d);
    // Frame 4 is a camera key; the cube and the light are halfway between their keys.
    let s = 0.5;
    let translate = lerp([-1.5, 0.0, 0.0], [0.5, 0.25, 1.0], s);
    let rotate = lerp([0.0; 3], [0.0, 90.0, 30.0], s);
    let light = lerp([3.0, 4.0, 5.0], [-3.0, 5.0, 4.0], s);
    let still = scene_text(
        "eye = [2, 2, 5]",
        &format!("translate = {}\nrotate = {}", list(translate), list(rotate)),
        &format!("position = [{}, {}, {}, 1]", light[0], light[1], light[2]),
    );
    std::fs::write(d.join("still.toml"), still).unwrap();
    ok(
        d,
        &["render", "anim.toml", "--frames", "4", "-o", "posed.png"],
    );
    ok(d, &["render", "still.toml", "-o", "still.png"]);
    // The two differ only by rounding: the still is anchored at its own eye and bakes the
    // cube; the frame is anchored at the file's eye and places it by an f32 transform.
    let (off, worst) = differing(d, "posed.png", "still.png", 2.0);
    assert!(
        off <= 24,
        "{off} of 4800 pixels differ by more than 2/255 (worst {worst})"
    );
}

/// `v` turned by `angle` radians about the unit `axis` through `centre` (Rodrigues).
fn rodrigues(v: DVec3, centre: DVec3, axis: DVec3, angle: f64) -> DVec3 {
    let p = v - centre;
    let (sin, cos) = angle.sin_cos();
    centre + p * cos + axis.cross(p) * sin + axis * axis.dot(p) * (1.0 - cos)
}

#[test]
fn a_turntable_frame_is_the_still_seen_from_the_turned_eye() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // The cube, off the origin so the bounds' centre is not the look-at point.
    let moved: String = CUBE
        .lines()
        .map(|l| match l.strip_prefix("v ") {
            Some(v) => {
                let p: Vec<f64> = v.split(' ').map(|x| x.parse().unwrap()).collect();
                format!("v {} {} {}\n", p[0] + 1.0, p[1] * 2.0, p[2] - 0.5)
            }
            None => format!("{l}\n"),
        })
        .collect();
    std::fs::write(d.join("cube.obj"), moved).unwrap();
    let (eye, look_at) = (DVec3::new(3.0, 2.0, 4.0), DVec3::new(0.5, 0.0, 0.0));
    let common = ["--size", "64x48", "--look-at", "0.5,0,0", "--eye", "3,2,4"];
    let mut args = vec!["render", "cube.obj", "--turntable", "6", "-o", "turn_#.png"];
    args.extend(common);
    let log = ok(d, &args);
    assert_eq!(log.lines().count(), 6, "{log}");
    // The centre of the cube's bounds: x in [0.5, 1.5], y in [-1, 1], z in [-1, 0].
    let centre = DVec3::new(1.0, 0.0, -0.5);
    for frame in [1u32, 2, 4] {
        let angle = std::f64::consts::TAU * f64::from(frame) / 6.0;
        let e = rodrigues(eye, centre, DVec3::Y, angle);
        let l = rodrigues(look_at, centre, DVec3::Y, angle);
        let (e, l) = (
            format!("{},{},{}", e.x, e.y, e.z),
            format!("{},{},{}", l.x, l.y, l.z),
        );
        let still = format!("still_{frame}.png");
        ok(
            d,
            &[
                "render",
                "cube.obj",
                "--size",
                "64x48",
                "--eye",
                &e,
                "--look-at",
                &l,
                "-o",
                &still,
            ],
        );
        let (off, worst) = differing(d, &format!("turn_{frame}.png"), &still, 2.0);
        assert!(
            off <= 8,
            "frame {frame}: {off} pixels off by > 2/255 (worst {worst})"
        );
    }
    // Frame 0 is the camera as given.
    let mut args = vec!["render", "cube.obj", "-o", "still_0.png"];
    args.extend(common);
    ok(d, &args);
    assert_eq!(differing(d, "turn_0.png", "still_0.png", 2.0).0, 0);
    // Only the camera moves: every frame after the first traces the first one's tree.
    let mut args = vec!["render", "cube.obj", "--turntable", "6", "--frames", "1..3"];
    args.extend(["-o", "t_#.png", "--stats-json", "t_#.json"]);
    args.extend(common);
    ok(d, &args);
    assert!(builds(d, "t_1.json") >= 1);
    assert_eq!(builds(d, "t_2.json"), 0);
    assert_eq!(builds(d, "t_3.json"), 0);
}

#[test]
fn resume_redoes_exactly_the_missing_truncated_and_foreign_frames() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_scene(d);
    let render = ["render", "anim.toml", "--frames", "0..4", "-o", "f_#.png"];
    ok(d, &render);
    let originals: Vec<Vec<u8>> = (0..5).map(|f| bytes(d, &format!("f_{f}.png"))).collect();
    // Frame 1 gone, frame 2 cut short, frame 3 another frame's file, frame 4 a PNG that
    // says nothing of itself (a still of another scene).
    std::fs::remove_file(d.join("f_1.png")).unwrap();
    std::fs::write(d.join("f_2.png"), &originals[2][..originals[2].len() / 2]).unwrap();
    std::fs::write(d.join("f_3.png"), &originals[0]).unwrap();
    ok(d, &["render", "--size", "80x60", "-o", "f_4.png"]);
    let log = ok(d, &[&render[..], &["--resume"]].concat());
    let skipped: Vec<&str> = log.lines().filter(|l| l.contains("skipped")).collect();
    assert_eq!(skipped.len(), 1, "{log}");
    assert!(skipped[0].contains("frame 0"), "{log}");
    assert_eq!(log.lines().count(), 5, "{log}");
    for (f, original) in originals.iter().enumerate() {
        assert!(&bytes(d, &format!("f_{f}.png")) == original, "frame {f}");
    }
    // A still rendered with --resume says what it is, so it is skipped the second time.
    let still = ["render", "--size", "40x30", "-o", "still.png", "--resume"];
    assert!(!ok(d, &still).contains("skipped"));
    assert!(ok(d, &still).contains("skipped"));
    // A tile is checked the same way: done once, skipped after.
    let tile = [
        "render",
        "anim.toml",
        "--frames",
        "3",
        "--tile",
        "1/4",
        "-o",
        "t_#.exr",
    ];
    ok(d, &tile);
    let first = bytes(d, "t_3.exr");
    let log = ok(d, &[&tile[..], &["--resume"]].concat());
    assert!(log.contains("skipped"), "{log}");
    assert!(bytes(d, "t_3.exr") == first);
}

#[test]
fn frame_misuse_is_one_line_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_scene(d);
    assert_bad_input(
        d,
        &["render", "anim.toml", "--frames", "0..2", "-o", "plain.png"],
        "run of #",
    );
    // Without --frames and without a place for the number: the first frame, and a note.
    let log = ok(d, &["render", "anim.toml", "-o", "first.png"]);
    assert!(log.contains("rendering frame 0 alone"), "{log}");
    ok(
        d,
        &["render", "anim.toml", "--frames", "0", "-o", "zero.png"],
    );
    assert!(bytes(d, "first.png") == bytes(d, "zero.png"));
    std::fs::remove_file(d.join("first.png")).unwrap();
    std::fs::remove_file(d.join("zero.png")).unwrap();
    assert_bad_input(
        d,
        &[
            "render",
            "anim.toml",
            "--frames",
            "0..2",
            "-o",
            "a_#.png",
            "--stats-json",
            "-",
        ],
        "--stats-json -",
    );
    assert_bad_input(
        d,
        &["render", "anim.toml", "--frames", "3..1", "-o", "a_#.png"],
        "--frames",
    );
    assert_bad_input(
        d,
        &[
            "render",
            "anim.toml",
            "--frames",
            "1",
            "--resume",
            "-o",
            "a.pfm",
        ],
        "--resume",
    );
    assert_bad_input(
        d,
        &["render", "--turntable", "0", "-o", "a_#.png"],
        "--turntable",
    );
    // A camera key that puts the eye on the point it looks at, at frame 2 only.
    let bad = scene_text(
        "eye = [0, 1, 6]\n[[camera.keys]]\nframe = 0\neye = [0, 0, -2]\n[[camera.keys]]\nframe = 4\neye = [0, 0, 2]\n",
        "",
        "position = [3, 4, 5, 1]",
    );
    std::fs::write(d.join("bad.toml"), bad).unwrap();
    assert_bad_input(
        d,
        &["render", "bad.toml", "--frames", "0..4", "-o", "b_#.png"],
        "frame 2",
    );
    // Every frame is posed before any is rendered: nothing was written.
    assert!((0..5).all(|f| !d.join(format!("b_{f}.png")).exists()));
    assert!(!d.join("plain.png").exists() && !d.join("a_0.png").exists());
}
