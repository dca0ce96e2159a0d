//! The rays a recording tracer logs (what `whitted bench replay` replays) are the rays the
//! render casts: checked against the camera, the light and the mirror law evaluated here in
//! f64, and, through the binary, against the render's own counts.

mod common;

#[path = "common/cli.rs"]
mod cli;

use common::*;
use glam::{DVec3, Vec3, Vec4};
use std::collections::HashSet;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use whitted_scene::*;
use whitted_shade::{RayKind, RayLog, Tracer};

const W: u32 = 48;
const H: u32 = 36;

/// A mirror sphere of radius 1 at the origin, lit by a point light at the eye: every visible
/// point faces the light, and no reflected ray meets anything.
fn mirror_sphere() -> Scene {
    let eye = Vec3::new(0.3, 0.2, 4.0);
    let mut scene = empty_scene(eye, Vec3::ZERO, 40.0, W, H);
    scene.lights.push(Light {
        position: Vec4::new(eye.x, eye.y, eye.z, 1.0),
        ..Light::default()
    });
    add(
        &mut scene,
        Shape::Sphere(Sphere {
            center: Vec3::ZERO,
            radius: 1.0,
            inside: false,
        }),
        Material {
            diffuse: Vec3::splat(0.5),
            reflectivity: Vec3::splat(0.8),
            ..Material::default()
        },
    );
    scene
}

#[test]
fn a_recording_logs_each_eye_shadow_and_mirror_ray_the_render_casts() {
    let scene = mirror_sphere();
    let valid = scene.clone().validate().expect("valid");
    let mut tracer = Tracer::new(&valid, &whitted_accel::BuildOptions::default()).unwrap();
    let log = Arc::new(RayLog::new(1 << 20));
    tracer.record_into(Some(Arc::clone(&log)));
    let camera = whitted_render::camera::CameraRays::new(&scene.camera, W, H);
    let options = whitted_render::RenderOptions {
        threads: Some(1),
        ..Default::default()
    };
    let (_, stats) = whitted_render::render(
        &tracer,
        &camera,
        W,
        H,
        &options,
        &AtomicBool::new(false),
        |_, _| {},
    )
    .unwrap();
    assert!(!log.overflowed());

    let glu = Glu {
        eye: d(scene.camera.eye),
        at: d(scene.camera.look_at),
        up: d(scene.camera.up),
        fov_y: scene.camera.fov_y as f64,
        w: W,
        h: H,
    };
    // Each eye ray goes through one pixel centre, every centre once.
    let eye_rays = log.rays(RayKind::Eye);
    assert_eq!(eye_rays.len(), (W * H) as usize);
    let mut pixels = HashSet::new();
    let mut hits = 0;
    for ray in &eye_rays {
        assert!((d(ray.origin) - glu.eye).length() < 1e-6);
        let dir = d(ray.dir).normalize();
        let pixel = (0..H)
            .flat_map(|y| (0..W).map(move |x| (x, y)))
            .find(|&(x, y)| glu_ray(&glu, x as f64 + 0.5, y as f64 + 0.5).dot(dir) > 1.0 - 1e-10)
            .expect("an eye ray through a pixel centre");
        assert!(pixels.insert(pixel), "pixel {pixel:?} traced twice");
        if let Some((_, disc)) = ray_sphere(glu.eye, dir, DVec3::ZERO, 1.0) {
            // Far enough from the silhouette that f32 and f64 agree on the hit.
            assert!(disc > 1e-3, "eye ray grazes the sphere: {disc}");
            hits += 1;
        }
    }
    assert!(hits > 200, "the sphere fills part of the view: {hits} hits");

    // One shadow ray per hit, from the sphere toward the light, ending short of it.
    let shadow = log.rays(RayKind::Shadow);
    assert_eq!(shadow.len(), hits);
    for ray in &shadow {
        let o = d(ray.origin);
        assert!(
            (o.length() - 1.0).abs() < 1e-4,
            "origin off the sphere: {o}"
        );
        let to_light = glu.eye - o;
        assert!(d(ray.dir).normalize().dot(to_light.normalize()) > 1.0 - 1e-9);
        let reach = ray.tmax as f64 * d(ray.dir).length();
        assert!(reach < to_light.length() && reach > to_light.length() * (1.0 - 1e-3));
    }

    // One mirror ray per hit, the eye's direction reflected about the sphere's normal.
    let mirror = log.rays(RayKind::Reflection);
    assert_eq!(mirror.len(), hits);
    for ray in &mirror {
        let o = d(ray.origin);
        assert!((o.length() - 1.0).abs() < 1e-4);
        let n = o.normalize();
        let incident = (o - glu.eye).normalize();
        let want = incident - 2.0 * incident.dot(n) * n;
        assert!(d(ray.dir).normalize().dot(want) > 1.0 - 1e-7);
    }
    assert!(log.rays(RayKind::ShadowFiltered).is_empty());
    assert!(log.rays(RayKind::Refraction).is_empty());
    assert_eq!(log.len(), eye_rays.len() + 2 * hits);
    // The render's own counters agree.
    assert_eq!(stats.eye_hits as usize, hits);
    assert_eq!(stats.shadow as usize, hits);
    assert_eq!(stats.reflection as usize, hits);
}

#[test]
fn a_full_log_drops_rays_and_says_so_without_changing_the_image() {
    let scene = mirror_sphere();
    let valid = scene.clone().validate().expect("valid");
    let plain = render(&scene);
    let mut tracer = Tracer::new(&valid, &whitted_accel::BuildOptions::default()).unwrap();
    let log = Arc::new(RayLog::new(100));
    tracer.record_into(Some(Arc::clone(&log)));
    let camera = whitted_render::camera::CameraRays::new(&scene.camera, W, H);
    let (recorded, _) = whitted_render::render(
        &tracer,
        &camera,
        W,
        H,
        &whitted_render::RenderOptions::default(),
        &AtomicBool::new(false),
        |_, _| {},
    )
    .unwrap();
    assert!(log.overflowed());
    assert_eq!(log.len(), 100);
    assert_eq!(recorded.color, plain.color);
}

/// `whitted bench replay` on a scene with glass: the queries it replays, by kind, against the
/// counts `whitted render --stats-json` reports for the same scene.
#[test]
fn bench_replay_replays_as_many_queries_as_the_render_counts() {
    let dir = tempfile::tempdir().unwrap();
    let scene = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/glass_sphere.toml");
    let stats_path = dir.path().join("stats.json");
    let out = cli::whitted(
        dir.path(),
        &[
            "render",
            scene.to_str().unwrap(),
            "--size",
            "64x48",
            "-o",
            dir.path().join("g.png").to_str().unwrap(),
            "--stats-json",
            stats_path.to_str().unwrap(),
        ],
    );
    assert!(out.status.success(), "{}", cli::stderr(&out));
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats_path).unwrap()).unwrap();
    let out = cli::whitted(
        dir.path(),
        &[
            "bench",
            "replay",
            scene.to_str().unwrap(),
            "--size",
            "64x48",
            "--repeat",
            "1",
            "--json",
        ],
    );
    assert!(out.status.success(), "{}", cli::stderr(&out));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let queries = |kind: &str| {
        report["kinds"]
            .as_array()
            .unwrap()
            .iter()
            .find(|k| k["kind"] == kind)
            .map_or(0, |k| k["queries"].as_u64().unwrap())
    };
    let hits = |kind: &str| {
        report["kinds"]
            .as_array()
            .unwrap()
            .iter()
            .find(|k| k["kind"] == kind)
            .map_or(0, |k| k["hits"].as_u64().unwrap())
    };
    let rays = &stats["rays"];
    assert_eq!(queries("eye"), rays["eye"].as_u64().unwrap());
    assert_eq!(hits("eye"), rays["eye_hits"].as_u64().unwrap());
    assert_eq!(queries("reflection"), rays["reflection"].as_u64().unwrap());
    assert_eq!(queries("refraction"), rays["refraction"].as_u64().unwrap());
    // With glass in the scene every shadow ray is one walk through what it meets.
    let shadow = rays["shadow"].as_u64().unwrap();
    assert!(shadow > 0);
    assert_eq!(queries("shadow"), 0);
    assert_eq!(queries("shadow_filtered"), shadow);
    // Blocked walks: those that met an opaque surface, or glass past the crossing limit.
    assert!(hits("shadow_filtered") < shadow);
    assert!(report["render_over_replay"].as_f64().unwrap() > 0.0);
}
