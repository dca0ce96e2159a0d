//! Translation stress: a scene moved 1e3, 1e5 and 1e6 units from the origin (every coordinate
//! an integer or a half, so the moved scene is exactly the same scene) renders like the scene
//! at the origin when it goes through the CLI's path (`Scene::recenter_on_eye` before
//! building), and visibly worse without it.

mod common;

use common::*;
use glam::Vec3;
use whitted_scene::*;

const W: u32 = 128;
const H: u32 = 96;

/// A floor, a sphere and a shared-vertex cube under a point light, moved by `t`.
fn scene(t: Vec3) -> Scene {
    let mut scene = empty_scene(
        Vec3::new(1.0, 2.5, 6.0) + t,
        Vec3::new(0.0, 0.5, 0.0) + t,
        45.0,
        W,
        H,
    );
    scene.lighting.ambient = Vec3::splat(0.15);
    scene.lights.push(Light {
        position: (Vec3::new(2.5, 5.0, 3.0) + t).extend(1.0),
        ..Light::default()
    });
    let shiny = Material {
        diffuse: Vec3::new(0.8, 0.3, 0.2),
        specular: Vec3::splat(0.7),
        shininess: 40.0,
        ..Material::default()
    };
    add(
        &mut scene,
        Shape::Mesh(quad(
            Vec3::new(-4.0, 0.0, 4.0) + t,
            Vec3::new(8.0, 0.0, 0.0),
            Vec3::new(0.0, 0.0, -8.0),
        )),
        Material::default(),
    );
    add(
        &mut scene,
        Shape::Sphere(Sphere {
            center: Vec3::new(0.5, 1.0, -0.5) + t,
            radius: 1.0,
            inside: false,
        }),
        shiny.clone(),
    );
    add(
        &mut scene,
        Shape::Mesh(box_mesh(
            Vec3::new(-2.5, 0.0, 0.5) + t,
            Vec3::new(-1.5, 1.0, 1.5) + t,
        )),
        shiny,
    );
    scene
}

/// Pixels whose 8-bit value differs in any channel.
fn differing(a: &[Vec3], b: &[Vec3]) -> usize {
    let q = |c: Vec3| (c * 255.0).round().as_uvec3();
    a.iter().zip(b).filter(|(x, y)| q(**x) != q(**y)).count()
}

#[test]
fn far_scenes_render_like_the_scene_at_the_origin_when_recentred() {
    let reference = render(&scene(Vec3::ZERO));
    let covered = reference.depth.iter().filter(|&&d| d > 0.0).count();
    assert!(
        covered > (W * H / 2) as usize,
        "scene covers {covered} pixels"
    );
    let mut recentred_origin = scene(Vec3::ZERO);
    recentred_origin.recenter_on_eye();
    let recentred_reference = render(&recentred_origin);
    let mut without = Vec::new();
    for t in [1e3f32, 1e5, 1e6] {
        let offset = Vec3::new(t, t, -t);
        let mut far = scene(offset);
        // The coordinates were chosen exactly representable: the far scene is the same scene.
        assert_eq!(
            far.camera.eye - offset,
            Vec3::new(1.0, 2.5, 6.0),
            "translation by {t} is not exact"
        );
        let raw = render(&far);
        far.recenter_on_eye();
        assert_eq!(
            far.origin,
            offset.as_dvec3() + Vec3::new(1.0, 2.5, 6.0).as_dvec3()
        );
        far.origin = recentred_origin.origin;
        assert_eq!(far, recentred_origin, "recentred scene at {t} differs");
        let fb = render(&far);
        let with = differing(&fb.color, &reference.color);
        let exact = differing(&fb.color, &recentred_reference.color);
        let bad = differing(&raw.color, &reference.color);
        let with_big = differing_by(&fb.color, &reference.color, 2.0);
        let bad_big = differing_by(&raw.color, &reference.color, 2.0);
        eprintln!("  by more than 2 levels: {with_big} with recentring, {bad_big} without");
        let nonfinite = raw.color.iter().filter(|c| !c.is_finite()).count();
        eprintln!(
            "translated by {t:e}: {with} pixels differ from the origin render with \
             recentring ({exact} from the recentred origin render), {bad} without"
        );
        assert_eq!(nonfinite, 0);
        assert_eq!(exact, 0, "translation {t}");
        // The far scene, recentred, renders exactly like the scene at the origin (before the
        // triangle test bounded t's rounding error, 254 floor pixels differed here: see
        // stress_scale::a_floor_through_the_origin_has_no_shadow_acne).
        assert_eq!(with, 0, "translation {t}: {with} pixels differ");
        without.push(bad);
    }
    // Without recentring, f32 spacing at 1e6 is 0.0625: the image falls apart.
    assert!(
        without[2] > 500,
        "only {} pixels differ without recentring at 1e6",
        without[2]
    );
    assert!(without[2] > without[0]);
}

/// The same through the binary: TOML files with `translate`, rendered by `whitted render`.
#[test]
fn the_cli_recentres_a_scene_a_million_units_away() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("floor.obj"),
        "v -4 0 4\nv 4 0 4\nv 4 0 -4\nv -4 0 -4\nf 1 2 3\nf 1 3 4\n",
    )
    .unwrap();
    let toml = |t: f64| {
        format!(
            "[camera]\neye = [{}, {}, {}]\nlook_at = [{}, {}, {}]\nfov_y = 45\n\
             [image]\nwidth = {W}\nheight = {H}\n\
             [lighting]\nambient = 0.15\n\
             [[lights]]\nposition = [{}, {}, {}, 1]\n\
             [materials.ball]\ndiffuse = [0.8, 0.3, 0.2]\nspecular = 0.7\nshininess = 40\n\
             [[objects]]\nmesh = \"floor.obj\"\ntranslate = [{t}, {t}, {}]\n\
             [[objects]]\nsphere = {{ center = [0.5, 1, -0.5], radius = 1 }}\n\
             material = \"ball\"\ntranslate = [{t}, {t}, {}]\n",
            1.0 + t,
            2.5 + t,
            6.0 - t,
            t,
            0.5 + t,
            -t,
            2.5 + t,
            5.0 + t,
            3.0 - t,
            -t,
            -t,
        )
    };
    let run = |name: &str, t: f64| {
        let scene = dir.path().join(format!("{name}.toml"));
        std::fs::write(&scene, toml(t)).unwrap();
        let out = whitted(
            dir.path(),
            &[
                "render",
                &format!("{name}.toml"),
                "-o",
                &format!("{name}.pfm"),
            ],
        );
        assert!(out.status.success(), "{}", stderr(&out));
        let (_, _, pixels) =
            whitted_render::output::read_image(&dir.path().join(format!("{name}.pfm"))).unwrap();
        pixels
    };
    let near = run("near", 0.0);
    let far = run("far", 1e6);
    let differ = differing(&near, &far);
    eprintln!("CLI, translated by 1e6: {differ} pixels differ");
    assert!(near.iter().filter(|c| c.max_element() > 0.2).count() > 3_000);
    assert_eq!(differ, 0);
}

/// A scene with no f32-exact coordinate: three spheres, a floor and a small mesh under a
/// point light, every position offset by `t` in the file (mesh files through `translate`).
fn arbitrary_toml(t: [f64; 3]) -> String {
    let p = |x: f64, y: f64, z: f64| format!("[{:?}, {:?}, {:?}]", x + t[0], y + t[1], z + t[2]);
    format!(
        "[camera]\neye = {}\nlook_at = {}\nfov_y = 45\n\
         [image]\nwidth = 96\nheight = 72\nbackground = [0.2, 0.25, 0.35]\n\
         [lighting]\nambient = 0.15\n\
         [[lights]]\nposition = [{:?}, {:?}, {:?}, 1]\n\
         [materials.ball]\ndiffuse = [0.8, 0.3, 0.2]\nspecular = 0.7\nshininess = 40\n\
         [materials.mirror]\ndiffuse = 0.2\nreflectivity = 0.6\n\
         [[objects]]\nmesh = \"floor.obj\"\ntranslate = {}\n\
         [[objects]]\nmesh = \"tet.obj\"\nmaterial = \"ball\"\ntranslate = {}\n\
         [[objects]]\nsphere = {{ center = {}, radius = 0.83 }}\nmaterial = \"ball\"\n\
         [[objects]]\nsphere = {{ center = {}, radius = 0.61 }}\nmaterial = \"mirror\"\n\
         [[objects]]\nsphere = {{ center = {}, radius = 0.37 }}\n",
        p(1.07, 2.53, 6.11),
        p(0.03, 0.51, -0.02),
        2.47 + t[0],
        5.13 + t[1],
        3.03 + t[2],
        p(0.0, 0.0, 0.0),
        p(-0.61, 0.21, 2.03),
        p(0.513, 1.137, -0.471),
        p(-1.77, 0.61, 0.93),
        p(1.93, 0.41, 1.07),
    )
}

/// Writes the arbitrary scene's meshes and its TOML moved by `t` into `dir` as `NAME.toml`.
fn write_arbitrary(dir: &std::path::Path, name: &str, t: [f64; 3]) -> String {
    std::fs::write(
        dir.join("floor.obj"),
        "v -4.37 0.013 4.21\nv 4.13 0.013 4.21\nv 4.13 -0.011 -4.33\nv -4.37 -0.011 -4.33\n\
         f 1 2 3\nf 1 3 4\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("tet.obj"),
        "v 0.593 0.011 0.013\nv -0.297 0.017 0.517\nv -0.301 0.019 -0.511\nv 0.003 0.613 0.007\n\
         f 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 4\n",
    )
    .unwrap();
    let file = format!("{name}.toml");
    std::fs::write(dir.join(&file), arbitrary_toml(t)).unwrap();
    file
}

/// The 8-bit pixels of a PNG.
fn png(path: &std::path::Path) -> Vec<[u8; 3]> {
    let image = image::open(path).unwrap().to_rgb8();
    image.pixels().map(|p| p.0).collect()
}

/// The two rendered panels of a `whitted compare` picture (A | B | heatmap over a caption
/// band), each `height` rows: the heatmap and the captions show differences of differences.
fn panels(path: &std::path::Path, height: u32) -> Vec<[u8; 3]> {
    let image = image::open(path).unwrap().to_rgb8();
    let w = image.width() / 3;
    (0..height)
        .flat_map(|y| (0..2 * w).map(move |x| (x, y)))
        .map(|(x, y)| image.get_pixel(x, y).0)
        .collect()
}

/// The share of pixels within 2 levels in every channel.
fn share_within_2(a: &[[u8; 3]], b: &[[u8; 3]]) -> f64 {
    assert_eq!(a.len(), b.len());
    let close = a
        .iter()
        .zip(b)
        .filter(|(x, y)| x.iter().zip(y.iter()).all(|(p, q)| p.abs_diff(*q) <= 2))
        .count();
    close as f64 / a.len() as f64
}

fn json(out: &std::process::Output) -> serde_json::Value {
    assert!(out.status.success(), "{}", stderr(out));
    serde_json::from_slice(&out.stdout).expect("one JSON object on stdout")
}

/// `render`, `compare`, `bench traversal` and `bench error` all go through the front door: a
/// scene of arbitrary coordinates moved 1e4, 1e6 and 1e7 units away gives each of them what
/// the scene at the origin gives (pixels within 2 levels on 99.9% of the image, the same hit
/// counts, the same errors).
#[test]
fn every_subcommand_sees_a_far_scene_as_the_scene_at_the_origin() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let run = |name: &str, t: [f64; 3]| {
        let scene = write_arbitrary(d, name, t);
        let render = whitted(d, &["render", &scene, "-q", "-o", &format!("{name}.png")]);
        assert!(render.status.success(), "{}", stderr(&render));
        let compare = whitted(
            d,
            &[
                "compare",
                &scene,
                "-q",
                "--json",
                "-o",
                &format!("{name}_cmp.png"),
            ],
        );
        assert!(compare.status.success(), "{}", stderr(&compare));
        let light = format!("{:?},{:?},{:?}", 2.47 + t[0], 5.13 + t[1], 3.03 + t[2]);
        let bench = json(&whitted(
            d,
            &[
                "bench",
                "traversal",
                &scene,
                "--light",
                &light,
                "--repeat",
                "1",
                "--json",
            ],
        ));
        let out = format!("{name}_err");
        let error = whitted(
            d,
            &[
                "bench",
                "error",
                &scene,
                "--size",
                "24x18",
                "--reference-spp",
                "16",
                "--repeat",
                "1",
                "--threads",
                "2",
                "--out",
                &out,
                "-q",
            ],
        );
        assert!(error.status.success(), "{}", stderr(&error));
        let error: serde_json::Value =
            serde_json::from_slice(&std::fs::read(d.join(&out).join("bench_error.json")).unwrap())
                .unwrap();
        let rmse: Vec<f64> = error["rows"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r["rmse"].as_f64().unwrap())
            .collect();
        (
            png(&d.join(format!("{name}.png"))),
            panels(&d.join(format!("{name}_cmp.png")), 72),
            [&bench["primary_hits"], &bench["shadow_blocked"]].map(|v| v.as_f64().unwrap()),
            rmse,
        )
    };
    let origin = run("origin", [0.0; 3]);
    let lit = origin
        .0
        .iter()
        .filter(|p| p.iter().any(|&c| c > 60))
        .count();
    assert!(lit > origin.0.len() / 2, "only {lit} pixels lit");
    for s in [1e4, 1e6, 1e7] {
        let far = run("far", [s, 0.5 * s, -s]);
        let render = share_within_2(&origin.0, &far.0);
        let compare = share_within_2(&origin.1, &far.1);
        eprintln!(
            "moved by {s:e}: render {render}, compare {compare}, bench {:?} vs {:?}",
            far.2, origin.2
        );
        assert!(render >= 0.999, "render, moved by {s:e}: {render}");
        assert!(compare >= 0.999, "compare, moved by {s:e}: {compare}");
        for (a, b) in far.2.iter().zip(&origin.2) {
            assert!(
                (a - b).abs() <= 0.001 * b.max(1.0),
                "bench traversal, moved by {s:e}: {a} vs {b}"
            );
        }
        for (a, b) in far.3.iter().zip(&origin.3) {
            assert!(
                (a - b).abs() <= 1e-3,
                "bench error, moved by {s:e}: RMSE {a} vs {b}"
            );
        }
    }
}

/// `whitted compare` renders the scene recentred on the eye, as `whitted render` does: the
/// shadow scene moved a million units (every coordinate f32-exact) compares like the original.
#[test]
fn compare_recentres_a_scene_a_million_units_away() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let shadow = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/shadow.toml"),
    )
    .unwrap();
    std::fs::write(
        d.join("plane.obj"),
        std::fs::read(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/meshes/plane.obj"),
        )
        .unwrap(),
    )
    .unwrap();
    let near = shadow.replace("meshes/plane.obj", "plane.obj");
    let far = near
        .replace("eye = [0, 3, 6]", "eye = [1000000, 3, 6]")
        .replace("look_at = [0, 0.5, 0]", "look_at = [1000000, 0.5, 0]")
        .replace(
            "position = [1.5, 5, 1, 1]",
            "position = [1000001.5, 5, 1, 1]",
        )
        .replace("scale = 12", "scale = 12\ntranslate = [1000000, 0, 0]")
        .replace("center = [0, 1.2, 0]", "center = [1000000, 1.2, 0]");
    assert_eq!(far.matches("1000000").count(), 4, "{far}");
    std::fs::write(d.join("near.toml"), near).unwrap();
    std::fs::write(d.join("far.toml"), far).unwrap();
    for name in ["near", "far"] {
        let out = whitted(
            d,
            &[
                "compare",
                &format!("{name}.toml"),
                "-q",
                "--size",
                "120x90",
                "-o",
                &format!("{name}.png"),
            ],
        );
        assert!(out.status.success(), "{}", stderr(&out));
    }
    let (near, far) = (png(&d.join("near.png")), png(&d.join("far.png")));
    let same = near.iter().zip(&far).filter(|(a, b)| a == b).count();
    assert_eq!(
        same,
        near.len(),
        "{} of {} pixels differ",
        near.len() - same,
        near.len()
    );
}

#[path = "common/cli.rs"]
mod cli;
use cli::{stderr, whitted};
