//! Every output format, written by the binary and read back by an independent reader.

mod common;

#[path = "common/cli.rs"]
mod cli;

use cli::*;
use common::*;
use glam::DVec3;

fn render_to(dir: &std::path::Path, name: &str, extra: &[&str]) -> std::path::PathBuf {
    let path = dir.join(name);
    let mut args = vec![
        "render",
        "-o",
        path.to_str().unwrap(),
        "--size",
        "40x30",
        "--quiet",
    ];
    args.extend_from_slice(extra);
    let out = whitted(dir, &args);
    assert!(out.status.success(), "{name}: {}", stderr(&out));
    path
}

#[test]
fn png_ppm_pfm_and_exr_hold_the_same_image() {
    let dir = tempfile::tempdir().unwrap();
    let pfm = render_to(dir.path(), "a.pfm", &[]);
    let (w, h, ch, reference) = read_pfm(&std::fs::read(&pfm).unwrap());
    assert_eq!((w, h, ch), (40, 30, 3));
    assert!(reference
        .iter()
        .all(|v| v.is_finite() && (0.0..=1.0).contains(v)));
    // The lit sphere is brightest at the top right (light at (1, 1, 1)): with PFM's bottom-up
    // rows read correctly, the top half is brighter than the bottom half.
    let half = |rows: std::ops::Range<usize>| -> f32 {
        rows.map(|r| reference[r * w * 3..(r + 1) * w * 3].iter().sum::<f32>())
            .sum()
    };
    assert!(
        half(0..h / 2) > half(h / 2..h) * 1.2,
        "top {} bottom {}",
        half(0..h / 2),
        half(h / 2..h)
    );

    for name in ["a.png", "a.ppm"] {
        let img = image::open(render_to(dir.path(), name, &[]))
            .unwrap()
            .to_rgb8();
        assert_eq!(img.dimensions(), (40, 30));
        for (k, px) in img.pixels().enumerate() {
            for c in 0..3 {
                let want = (reference[k * 3 + c] * 255.0).round();
                assert_eq!(px.0[c] as f32, want, "{name} pixel {k}");
            }
        }
    }
    let exr = image::open(render_to(dir.path(), "a.exr", &[]))
        .unwrap()
        .to_rgb32f();
    assert_eq!(exr.dimensions(), (40, 30));
    for (k, px) in exr.pixels().enumerate() {
        for c in 0..3 {
            assert_eq!(px.0[c], reference[k * 3 + c], "exr pixel {k}");
        }
    }
}

#[test]
fn depth_and_normal_aovs_hold_distances_and_normals() {
    let dir = tempfile::tempdir().unwrap();
    let depth = dir.path().join("depth.pfm");
    let normal = dir.path().join("normal.pfm");
    let depth_arg = format!("depth={}", depth.display());
    let normal_arg = format!("normal={}", normal.display());
    // Odd size so one pixel centre lies on the axis through the sphere's centre.
    let out = whitted(
        dir.path(),
        &[
            "render",
            "-o",
            dir.path().join("c.png").to_str().unwrap(),
            "--size",
            "41x41",
            "--quiet",
            "--aov",
            &depth_arg,
            "--aov",
            &normal_arg,
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let (w, _, ch, z) = read_pfm(&std::fs::read(&depth).unwrap());
    let centre = 20 * w + 20;
    // Eye at z = 5, unit sphere: the axial ray travels exactly 4; a corner ray misses (0).
    let z_centre = if ch == 1 { z[centre] } else { z[centre * 3] };
    assert!((z_centre - 4.0).abs() < 1e-5, "depth {z_centre}");
    assert_eq!(z[0], 0.0);
    let (_, _, _, n) = read_pfm(&std::fs::read(&normal).unwrap());
    let nc = &n[centre * 3..centre * 3 + 3];
    assert!(
        nc[0].abs() < 1e-6 && nc[1].abs() < 1e-6 && (nc[2] - 1.0).abs() < 1e-6,
        "normal {nc:?}"
    );
}

#[test]
fn stats_json_counts_rays() {
    let dir = tempfile::tempdir().unwrap();
    let stats = dir.path().join("s.json");
    let out = whitted(
        dir.path(),
        &[
            "render",
            "-o",
            dir.path().join("c.png").to_str().unwrap(),
            "--size",
            "50x50",
            "--quiet",
            "--stats-json",
            stats.to_str().unwrap(),
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&stats).unwrap()).unwrap();
    assert_eq!(v["rays"]["eye"], 2500);
    // Count, in f64, the pixel-centre rays that hit the sphere and those whose hit faces the
    // light (one shadow ray each); pixels within a hair of the silhouette or terminator may go
    // either way.
    let eye = DVec3::new(0.0, 0.0, 5.0);
    let l = DVec3::ONE.normalize();
    let (mut hits, mut facing, mut slack) = (0i64, 0i64, 0i64);
    for j in 0..50 {
        for i in 0..50 {
            let dir = glu_ray(
                &Glu {
                    eye,
                    at: DVec3::ZERO,
                    up: DVec3::Y,
                    fov_y: 30.0,
                    w: 50,
                    h: 50,
                },
                i as f64 + 0.5,
                j as f64 + 0.5,
            );
            if let Some((t, disc)) = ray_sphere(eye, dir, DVec3::ZERO, 1.0) {
                let n = (eye + t * dir).normalize();
                if disc < 1e-4 || n.dot(l).abs() < 1e-4 {
                    slack += 1;
                }
                hits += 1;
                facing += (n.dot(l) > 0.0) as i64;
            }
        }
    }
    let got_hits = v["rays"]["eye_hits"].as_i64().unwrap();
    let got_shadow = v["rays"]["shadow"].as_i64().unwrap();
    assert!(
        (got_hits - hits).abs() <= slack,
        "eye hits {got_hits}, expected {hits}"
    );
    assert!(
        (got_shadow - facing).abs() <= slack,
        "shadow rays {got_shadow}, expected {facing}"
    );
    for key in ["load_s", "build_s", "render_s"] {
        assert!(v["time"][key].as_f64().unwrap() >= 0.0);
    }
    assert_eq!(v["rays"]["reflection"], 0);
    assert_eq!(v["rays"]["refraction"], 0);
}
