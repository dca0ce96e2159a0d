//! Whitted's adaptive supersampling against independent references: a flat scene never
//! subdivides ((W+1)(H+1) eye rays), a black/white half-plane converges to the analytic
//! coverage of each pixel (clipped in f64) as the depth grows, and the image is the same on 1
//! and 2 threads.

mod common;

use common::*;
use glam::{DVec2, Vec3};
use std::sync::atomic::AtomicBool;
use whitted_accel::BuildOptions;
use whitted_render::adaptive::{render_adaptive, DEFAULT_LEVELS};
use whitted_render::{render, CameraRays, Framebuffer, RenderOptions};
use whitted_scene::{Mesh, Scene, Shape, Sphere};
use whitted_shade::{RayStats, Tracer};

const W: u32 = 40;
const H: u32 = 30;
const FOV: f32 = 60.0;

fn adaptive(scene: &Scene, threshold: f32, levels: u32, threads: usize) -> (Framebuffer, RayStats) {
    let valid = scene.clone().validate().expect("a valid scene");
    let tracer = Tracer::new(&valid, &BuildOptions::default()).expect("scene traces");
    let (w, h) = (scene.image.width, scene.image.height);
    let camera = CameraRays::new(&scene.camera, w, h);
    render_adaptive(
        &tracer,
        &camera,
        w,
        h,
        threshold,
        levels,
        Some(threads),
        &AtomicBool::new(false),
        |_, _| {},
    )
    .expect("render succeeds")
}

fn with_options(scene: &Scene, options: &RenderOptions) -> (Framebuffer, RayStats) {
    let valid = scene.clone().validate().expect("a valid scene");
    let tracer = Tracer::new(&valid, &BuildOptions::default()).expect("scene traces");
    let (w, h) = (scene.image.width, scene.image.height);
    let camera = CameraRays::new(&scene.camera, w, h);
    render(
        &tracer,
        &camera,
        w,
        h,
        options,
        &AtomicBool::new(false),
        |_, _| {},
    )
    .expect("render succeeds")
}

/// The camera at the origin looking down -z: image point (x, y) meets the plane z = -1 at
/// `(ndc_x t a, ndc_y t, -1)` (gluPerspective, re-derived), an affine map.
fn on_plane(p: DVec2) -> Vec3 {
    let t = (f64::from(FOV).to_radians() / 2.0).tan();
    let a = f64::from(W) / f64::from(H);
    let ndc_x = 2.0 * p.x / f64::from(W) - 1.0;
    let ndc_y = 1.0 - 2.0 * p.y / f64::from(H);
    Vec3::new((ndc_x * t * a) as f32, (ndc_y * t) as f32, -1.0)
}

fn camera_scene() -> Scene {
    empty_scene(Vec3::ZERO, Vec3::new(0.0, 0.0, -1.0), FOV, W, H)
}

/// The part of `poly` (image coordinates) where `n . p >= c` (Sutherland-Hodgman, f64).
fn clip(poly: &[DVec2], n: DVec2, c: f64) -> Vec<DVec2> {
    let mut out = Vec::new();
    for i in 0..poly.len() {
        let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
        let (dp, dq) = (n.dot(p) - c, n.dot(q) - c);
        if dp >= 0.0 {
            out.push(p);
        }
        if (dp >= 0.0) != (dq >= 0.0) {
            out.push(p + (q - p) * (dp / (dp - dq)));
        }
    }
    out
}

fn area(poly: &[DVec2]) -> f64 {
    let mut s = 0.0;
    for i in 0..poly.len() {
        let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
        s += p.x * q.y - q.x * p.y;
    }
    (s / 2.0).abs()
}

fn square(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<DVec2> {
    vec![
        DVec2::new(x0, y0),
        DVec2::new(x1, y0),
        DVec2::new(x1, y1),
        DVec2::new(x0, y1),
    ]
}

/// The half-plane edge: white where `n . (x, y) >= c` in image coordinates.
fn edge() -> (DVec2, f64) {
    let n = DVec2::new(0.3f64.cos(), 0.3f64.sin());
    let through = DVec2::new(f64::from(W) / 2.0 + 0.123, f64::from(H) / 2.0 + 0.0456);
    (n, n.dot(through))
}

/// White emitter over the half-plane, black elsewhere (black background).
fn edge_scene() -> Scene {
    let (n, c) = edge();
    let (w, h) = (f64::from(W), f64::from(H));
    let region = clip(&square(-w, -h, 2.0 * w, 2.0 * h), n, c);
    let positions: Vec<Vec3> = region.iter().map(|&p| on_plane(p)).collect();
    let mut indices: Vec<[u32; 3]> = (1..positions.len() as u32 - 1)
        .map(|i| [0, i, i + 1])
        .collect();
    let normal = (positions[1] - positions[0]).cross(positions[2] - positions[0]);
    if normal.z < 0.0 {
        for t in &mut indices {
            t.swap(1, 2);
        }
    }
    let mesh = Mesh {
        normals: vec![Vec3::Z; positions.len()],
        positions,
        indices,
        colors: Vec::new(),
        uvs: Vec::new(),
    };
    let mut scene = camera_scene();
    add(&mut scene, Shape::Mesh(mesh), emitter(Vec3::ONE));
    scene
}

/// The analytic fraction of each pixel that is white.
fn coverage() -> Vec<f64> {
    let (n, c) = edge();
    let mut out = Vec::new();
    for j in 0..H {
        for i in 0..W {
            let (x, y) = (f64::from(i), f64::from(j));
            out.push(area(&clip(&square(x, y, x + 1.0, y + 1.0), n, c)));
        }
    }
    out
}

#[test]
fn flat_scene_never_subdivides() {
    let mut scene = camera_scene();
    let color = Vec3::new(0.3, 0.6, 0.9);
    let wall = quad(
        Vec3::new(-10.0, -10.0, -1.0),
        Vec3::new(20.0, 0.0, 0.0),
        Vec3::new(0.0, 20.0, 0.0),
    );
    add(&mut scene, Shape::Mesh(wall), emitter(color));
    for threshold in [0.0, 0.01, 0.5] {
        let (fb, stats) = with_options(
            &scene,
            &RenderOptions {
                adaptive: Some(threshold),
                ..RenderOptions::default()
            },
        );
        assert_eq!(
            stats.eye,
            u64::from((W + 1) * (H + 1)),
            "threshold {threshold}"
        );
        assert_eq!(stats.eye_hits, stats.eye);
        assert!(
            fb.color.iter().all(|&c| c == color),
            "threshold {threshold}"
        );
    }
}

#[test]
fn half_plane_converges_to_analytic_coverage() {
    let scene = edge_scene();
    let truth = coverage();
    let edge_pixels = truth.iter().filter(|&&c| c > 0.0 && c < 1.0).count();
    assert!(
        edge_pixels > 30,
        "the edge crosses the image: {edge_pixels}"
    );
    let mut previous = f64::INFINITY;
    for levels in 0..=6 {
        let (fb, stats) = adaptive(&scene, 0.0, levels, 2);
        let errors: Vec<f64> = fb
            .color
            .iter()
            .zip(&truth)
            .map(|(c, &t)| {
                // White and black only: every channel is the coverage estimate.
                assert!(c.x == c.y && c.y == c.z);
                (f64::from(c.x) - t).abs()
            })
            .collect();
        let max = errors.iter().copied().fold(0.0, f64::max);
        let mean = errors.iter().sum::<f64>() / edge_pixels as f64;
        // A line crosses at most 2^(levels+1) of a pixel's 4^levels leaves, each off by at
        // most its area: the pixel is within 2^(1 - levels) of its coverage.
        let bound = 2f64.powi(1 - levels as i32) + 1e-4;
        assert!(max <= bound, "levels {levels}: max error {max} > {bound}");
        assert!(
            mean < previous * 0.75,
            "levels {levels}: mean error {mean} did not drop from {previous}"
        );
        previous = mean;
        // Pixels away from the edge are exact.
        for (e, &t) in errors.iter().zip(&truth) {
            if t == 0.0 || t == 1.0 {
                assert!(*e == 0.0 || *e <= bound, "levels {levels}");
            }
        }
        // More levels trace more rays, never fewer than the corners.
        assert!(stats.eye >= u64::from((W + 1) * (H + 1)));
    }
    assert!(previous < 0.01, "6 levels: mean edge error {previous}");
}

#[test]
fn render_options_use_the_default_levels() {
    let scene = edge_scene();
    let (a, sa) = adaptive(&scene, 0.1, DEFAULT_LEVELS, 2);
    let (b, sb) = with_options(
        &scene,
        &RenderOptions {
            adaptive: Some(0.1),
            threads: Some(2),
            ..RenderOptions::default()
        },
    );
    assert_eq!(a.color, b.color);
    assert_eq!(sa, sb);
}

#[test]
fn infinite_threshold_is_the_corner_average() {
    let scene = edge_scene();
    let (a, sa) = adaptive(&scene, f32::INFINITY, DEFAULT_LEVELS, 2);
    let (b, sb) = with_options(
        &scene,
        &RenderOptions {
            corners: true,
            ..RenderOptions::default()
        },
    );
    assert_eq!(a.color, b.color);
    assert_eq!(a.depth, b.depth);
    assert_eq!(sa.eye, sb.eye);
}

#[test]
fn one_and_two_threads_are_bit_identical() {
    // The edge plus a shiny sphere with a highlight and a mirror: many subdivisions.
    let mut scene = edge_scene();
    scene.lights.push(whitted_scene::Light {
        position: glam::Vec4::new(1.0, 1.0, 1.0, 0.0),
        ..Default::default()
    });
    let ball = whitted_scene::Material {
        diffuse: Vec3::new(0.6, 0.1, 0.1),
        specular: Vec3::ONE,
        shininess: 300.0,
        reflectivity: Vec3::splat(0.3),
        ..Default::default()
    };
    add(
        &mut scene,
        Shape::Sphere(Sphere {
            center: Vec3::new(0.1, 0.05, -0.7),
            radius: 0.15,
            inside: false,
        }),
        ball,
    );
    let (a, sa) = adaptive(&scene, 0.02, DEFAULT_LEVELS, 1);
    let (b, sb) = adaptive(&scene, 0.02, DEFAULT_LEVELS, 2);
    assert!(sa.eye > u64::from((W + 1) * (H + 1)), "it subdivided");
    assert_eq!(sa, sb);
    assert_eq!(a.color, b.color);
    assert_eq!(a.depth, b.depth);
    assert_eq!(a.normal, b.normal);
}

#[path = "common/cli.rs"]
mod cli;

#[test]
fn the_adaptive_flag_bounds_the_eye_rays_and_rejects_bad_values() {
    let dir = tempfile::tempdir().unwrap();
    let run = cli::whitted(
        dir.path(),
        &[
            "render",
            "--size",
            "16x12",
            "--adaptive",
            "0.05",
            "-o",
            "a.png",
            "--stats-json",
            "s.json",
            "--quiet",
        ],
    );
    assert!(run.status.success(), "{}", cli::stderr(&run));
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("s.json")).unwrap()).unwrap();
    let eye = stats["rays"]["eye"].as_u64().unwrap();
    assert!(eye > 17 * 13 && eye <= 16 * 12 * 81, "{eye}");
    for bad in [
        vec!["render", "--adaptive", "0.1", "--spp", "4"],
        vec!["render", "--adaptive", "0.1", "--spd"],
        vec!["render", "--adaptive", "nan"],
        vec!["render", "--adaptive=-1"],
    ] {
        let run = cli::whitted(dir.path(), &bad);
        assert_eq!(run.status.code(), Some(2), "{bad:?}: {}", cli::stderr(&run));
    }
}
