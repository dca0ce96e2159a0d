//! `whitted render` with no scene: the Red Book lit sphere, end to end through the binary.

mod common;

#[path = "common/cli.rs"]
mod cli;

use cli::*;
use common::*;
use glam::DVec3;

#[test]
fn no_arguments_write_whitted_png_with_the_lit_sphere() {
    let dir = tempfile::tempdir().unwrap();
    let out = whitted(dir.path(), &["render", "--quiet"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let img = image::open(dir.path().join("whitted.png"))
        .unwrap()
        .to_rgb8();
    assert_eq!(img.dimensions(), (512, 512));
    // Closed form at three pixels: the centre (N = V = +z), a point on the light's side and the
    // background corner. Camera: eye (0, 0, 5), fov 30, as the README documents.
    let eye = DVec3::new(0.0, 0.0, 5.0);
    let m = RefMaterial {
        ambient: DVec3::splat(0.2),
        diffuse: DVec3::splat(0.8),
        specular: DVec3::ONE,
        emission: DVec3::ZERO,
        shininess: 50.0,
    };
    let lights = [RefLight::gl0([1.0, 1.0, 1.0, 0.0])];
    for (i, j) in [(256u32, 256u32), (300, 200), (200, 330), (0, 0)] {
        let dir = glu_ray(
            &Glu {
                eye,
                at: DVec3::ZERO,
                up: DVec3::Y,
                fov_y: 30.0,
                w: 512,
                h: 512,
            },
            i as f64 + 0.5,
            j as f64 + 0.5,
        );
        let want = match ray_sphere(eye, dir, DVec3::ZERO, 1.0) {
            Some((t, _)) => {
                let p = eye + t * dir;
                clamp01(gl_color(
                    p,
                    p.normalize(),
                    DVec3::Z,
                    &m,
                    &lights,
                    DVec3::splat(0.2),
                    |_| true,
                ))
            }
            None => DVec3::ZERO,
        };
        let px = img.get_pixel(i, j).0;
        for c in 0..3 {
            let level = (want[c] * 255.0).round();
            assert!(
                (px[c] as f64 - level).abs() <= 1.0,
                "pixel ({i},{j}) channel {c}: {} vs {level}",
                px[c]
            );
        }
    }
}

#[test]
fn every_shipped_scene_renders() {
    let scenes = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let dir = tempfile::tempdir().unwrap();
    let mut rendered = 0;
    for entry in std::fs::read_dir(&scenes).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let png = dir.path().join(format!(
            "{}.png",
            path.file_stem().unwrap().to_string_lossy()
        ));
        let out = whitted(
            dir.path(),
            &[
                "render",
                path.to_str().unwrap(),
                "-o",
                png.to_str().unwrap(),
                "--size",
                "96x64",
                "--quiet",
            ],
        );
        assert!(out.status.success(), "{}: {}", path.display(), stderr(&out));
        let img = image::open(&png).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (96, 64));
        // Something is lit: not a blank frame.
        let distinct: std::collections::HashSet<_> = img.pixels().map(|p| p.0).collect();
        assert!(
            distinct.len() > 10,
            "{}: only {} colours",
            path.display(),
            distinct.len()
        );
        rendered += 1;
    }
    assert!(rendered >= 6, "only {rendered} scenes found");
}
