//! `whitted bench traversal` through the binary: on a generated OBJ (a tessellated ground
//! plane under a tilted card), the reported primary hits and blocked shadow rays equal counts
//! recomputed here in f64, and bad input exits with 2 and one line. No timing is asserted.

mod common;

#[path = "common/cli.rs"]
mod cli;

use cli::*;
use common::{glu_ray, ray_triangle, Glu};
use glam::DVec3;

const EYE: [f64; 3] = [0.37, 4.1, 5.3];
const AT: [f64; 3] = [0.11, 0.2, -0.13];
const LIGHT: [f64; 3] = [1.3, 6.2, 0.7];
const FOV: f64 = 50.0;
const W: u32 = 64;
const H: u32 = 48;

/// A 12 x 12 grid of quads on y = 0 over [-3.1, 2.9] x [-3.3, 2.7], split into triangles, and
/// a tilted quad floating above it that casts a shadow on the grid.
fn scene() -> (Vec<DVec3>, Vec<[usize; 3]>) {
    let mut v = Vec::new();
    let mut f = Vec::new();
    let n = 12;
    for j in 0..=n {
        for i in 0..=n {
            let x = -3.1 + 6.0 * i as f64 / n as f64;
            let z = -3.3 + 6.0 * j as f64 / n as f64;
            v.push(DVec3::new(x, 0.0, z));
        }
    }
    let at = |i: usize, j: usize| j * (n + 1) + i;
    for j in 0..n {
        for i in 0..n {
            f.push([at(i, j), at(i, j + 1), at(i + 1, j + 1)]);
            f.push([at(i, j), at(i + 1, j + 1), at(i + 1, j)]);
        }
    }
    let c = v.len();
    v.push(DVec3::new(-0.83, 1.42, -0.61));
    v.push(DVec3::new(0.71, 1.63, -0.77));
    v.push(DVec3::new(0.88, 1.51, 0.69));
    v.push(DVec3::new(-0.67, 1.33, 0.83));
    f.push([c, c + 1, c + 2]);
    f.push([c, c + 2, c + 3]);
    (v, f)
}

fn obj_text(v: &[DVec3], f: &[[usize; 3]]) -> String {
    let mut s = String::from("# ground and card\n");
    for p in v {
        s += &format!("v {} {} {}\n", p.x, p.y, p.z);
    }
    for t in f {
        s += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    s
}

/// The nearest t > tmin and < tmax over every triangle.
fn closest(v: &[DVec3], f: &[[usize; 3]], o: DVec3, d: DVec3, tmin: f64, tmax: f64) -> Option<f64> {
    f.iter()
        .filter_map(|t| ray_triangle(o, d, v[t[0]], v[t[1]], v[t[2]]).map(|h| h.0))
        .filter(|&t| t > tmin && t < tmax)
        .min_by(f64::total_cmp)
}

fn arg(v: [f64; 3]) -> String {
    format!("{},{},{}", v[0], v[1], v[2])
}

#[test]
fn hit_and_blocked_counts_match_an_f64_reference() {
    let dir = tempfile::tempdir().unwrap();
    let (v, f) = scene();
    std::fs::write(dir.path().join("scene.obj"), obj_text(&v, &f)).unwrap();
    let size = format!("{W}x{H}");
    let fov = FOV.to_string();
    let (eye, at, light) = (arg(EYE), arg(AT), arg(LIGHT));
    let args = [
        "bench",
        "traversal",
        "scene.obj",
        "--size",
        &size,
        "--eye",
        &eye,
        "--look-at",
        &at,
        "--up",
        "0,1,0",
        "--fov",
        &fov,
        "--light",
        &light,
        "--repeat",
        "2",
        "--threads",
        "2",
        "--incoherent",
        "--json",
    ];
    let out = whitted(dir.path(), &args);
    assert!(out.status.success(), "{}", stderr(&out));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");

    let cam = Glu {
        eye: DVec3::from(EYE),
        at: DVec3::from(AT),
        up: DVec3::Y,
        fov_y: FOV,
        w: W,
        h: H,
    };
    let light = DVec3::from(LIGHT);
    let (mut hits, mut blocked) = (0u64, 0u64);
    for y in 0..H {
        for x in 0..W {
            let d = glu_ray(&cam, x as f64 + 0.5, y as f64 + 0.5);
            let Some(t) = closest(&v, &f, cam.eye, d, 0.0, f64::INFINITY) else {
                continue;
            };
            hits += 1;
            let p = cam.eye + t * d;
            let dist = (light - p).length();
            let to = (light - p) / dist;
            if closest(&v, &f, p, to, 1e-4 * dist, dist * (1.0 - 1e-4)).is_some() {
                blocked += 1;
            }
        }
    }
    // The layout is meant to exercise both outcomes.
    assert!(hits > 1000 && hits < (W * H) as u64, "hits {hits}");
    assert!(blocked > 50 && blocked < hits, "blocked {blocked}");
    assert_eq!(json["triangles"], f.len() as u64);
    assert_eq!(json["primary_rays"], (W * H) as u64);
    assert_eq!(json["primary_hits"], hits);
    assert_eq!(json["shadow_rays"], hits);
    assert_eq!(json["shadow_blocked"], blocked);
    assert_eq!(json["threads"], 2);
    assert_eq!(json["preset"], "medium");
    for key in ["build_s", "primary_mrays", "shadow_mrays"] {
        assert!(
            json[key].as_f64().is_some_and(|x| x >= 0.0),
            "{key}: {}",
            json[key]
        );
    }
    assert_eq!(json["incoherent"]["rays"], hits);
}

#[test]
fn bad_input_exits_with_2_and_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let (v, f) = scene();
    std::fs::write(dir.path().join("scene.obj"), obj_text(&v, &f)).unwrap();
    let cases: [(&[&str], &str); 5] = [
        (
            &["bench", "traversal", "missing.obj", "--light", "0,1,0"],
            "missing.obj",
        ),
        (
            &["bench", "traversal", "scene.obj", "--light", "0,1"],
            "--light",
        ),
        (&["bench", "traversal", "scene.obj"], "required"),
        (
            &[
                "bench",
                "traversal",
                "scene.obj",
                "--light",
                "0,5,0",
                "--build",
                "quick",
            ],
            "quick",
        ),
        (
            &[
                "bench",
                "traversal",
                "scene.obj",
                "--light",
                "0,5,0",
                "--threads",
                "0",
            ],
            "--threads",
        ),
    ];
    for (args, needle) in cases {
        let out = whitted(dir.path(), args);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}");
    }
}

/// A card of 32 x 16 quads (1,024 triangles, enough to be entered through a bottom level)
/// over [-0.8, 0.8] x [-0.4, 0.4] in its own z = 0 plane.
fn card() -> (Vec<DVec3>, Vec<[usize; 3]>) {
    let (nx, ny) = (32, 16);
    let mut v = Vec::new();
    for j in 0..=ny {
        for i in 0..=nx {
            let x = -0.8 + 1.6 * i as f64 / nx as f64;
            let y = -0.4 + 0.8 * j as f64 / ny as f64;
            v.push(DVec3::new(x, y, 0.0));
        }
    }
    let at = |i: usize, j: usize| j * (nx + 1) + i;
    let mut f = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            f.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            f.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    (v, f)
}

#[test]
fn a_scene_of_instances_is_traced_through_its_bottom_level_like_the_placed_copies() {
    let dir = tempfile::tempdir().unwrap();
    let (ground_v, ground_f) = scene();
    // The ground alone (the scene's first 288 triangles), named once: baked.
    let ground_f: Vec<[usize; 3]> = ground_f[..288].to_vec();
    std::fs::write(
        dir.path().join("ground.obj"),
        obj_text(&ground_v, &ground_f),
    )
    .unwrap();
    let (card_v, card_f) = card();
    std::fs::write(dir.path().join("card.obj"), obj_text(&card_v, &card_f)).unwrap();
    // Three cards, each turned about y and moved: `M = T * Ry`.
    let placements = [
        (-1.2, 1.1, 0.3, 20.0),
        (0.9, 1.4, -0.8, -35.0),
        (0.2, 0.9, 1.3, 70.0),
    ];
    let mut toml = String::from("[[objects]]\nmesh = \"ground.obj\"\n");
    for (x, y, z, ry) in placements {
        toml += &format!(
            "[[objects]]\nmesh = \"card.obj\"\ntranslate = [{x}, {y}, {z}]\nrotate = [0, {ry}, 0]\n"
        );
    }
    std::fs::write(dir.path().join("scene.toml"), toml).unwrap();
    // The f64 reference: every card's vertices placed, all triangles in one list.
    let mut v = ground_v.clone();
    let mut f = ground_f.clone();
    for (x, y, z, ry) in placements {
        let m = glam::DMat3::from_rotation_y(f64::to_radians(ry));
        let base = v.len();
        v.extend(card_v.iter().map(|&p| m * p + DVec3::new(x, y, z)));
        f.extend(card_f.iter().map(|t| t.map(|i| i + base)));
    }
    let size = format!("{W}x{H}");
    let fov = FOV.to_string();
    let (eye, at, light) = (arg(EYE), arg(AT), arg(LIGHT));
    let args = [
        "bench",
        "traversal",
        "scene.toml",
        "--size",
        &size,
        "--eye",
        &eye,
        "--look-at",
        &at,
        "--up",
        "0,1,0",
        "--fov",
        &fov,
        "--light",
        &light,
        "--repeat",
        "1",
        "--json",
    ];
    let out = whitted(dir.path(), &args);
    assert!(out.status.success(), "{}", stderr(&out));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    assert_eq!(json["instances"], 3);
    assert_eq!(json["bottom_levels"], 1);
    assert_eq!(json["triangles"], f.len() as u64);
    let cam = Glu {
        eye: DVec3::from(EYE),
        at: DVec3::from(AT),
        up: DVec3::Y,
        fov_y: FOV,
        w: W,
        h: H,
    };
    let light = DVec3::from(LIGHT);
    let (mut hits, mut blocked, mut on_cards) = (0u64, 0u64, 0u64);
    for y in 0..H {
        for x in 0..W {
            let d = glu_ray(&cam, x as f64 + 0.5, y as f64 + 0.5);
            let Some(t) = closest(&v, &f, cam.eye, d, 0.0, f64::INFINITY) else {
                continue;
            };
            hits += 1;
            let p = cam.eye + t * d;
            on_cards += u64::from(p.y > 0.3);
            let dist = (light - p).length();
            let to = (light - p) / dist;
            if closest(&v, &f, p, to, 1e-4 * dist, dist * (1.0 - 1e-4)).is_some() {
                blocked += 1;
            }
        }
    }
    assert!(
        on_cards > 100 && blocked > 30,
        "{on_cards} card hits, {blocked} blocked"
    );
    assert_eq!(json["primary_hits"], hits);
    assert_eq!(json["shadow_blocked"], blocked);
}
