//! The render loop on a real tracer: determinism across thread counts, ray counts, AOVs,
//! progress and cancellation.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;

use glam::Vec3;
use whitted_accel::BuildOptions;
use whitted_render::{render, render_into, CameraRays, Framebuffer, RenderError, RenderOptions};
use whitted_scene::{
    Camera, Encoding, ImageSettings, Light, Lighting, Material, MaterialId, Object, Scene, Shape,
    Sphere,
};
use whitted_shade::{RayStats, Tracer};

/// A unit sphere at the origin seen from (0, 0, 5), lit, with a mirror sphere beside it.
fn scene(width: u32, height: u32) -> Scene {
    Scene {
        camera: Camera {
            eye: Vec3::new(0.0, 0.0, 5.0),
            look_at: Vec3::ZERO,
            up: Vec3::Y,
            fov_y: 40.0,
        },
        image: ImageSettings {
            width,
            height,
            background: Vec3::new(0.1, 0.2, 0.3),
            encoding: Encoding::Linear,
            samples: 1,
        },
        lighting: Lighting::default(),
        lights: vec![Light {
            position: glam::Vec4::new(2.0, 3.0, 4.0, 1.0),
            ..Light::default()
        }],
        origin: glam::DVec3::ZERO,
        headlight: false,
        materials: vec![
            Material {
                specular: Vec3::splat(0.5),
                shininess: 30.0,
                ..Material::default()
            },
            Material {
                name: "mirror".into(),
                reflectivity: Vec3::splat(0.7),
                ..Material::default()
            },
        ],
        objects: vec![
            Object {
                shape: Shape::Sphere(Sphere {
                    center: Vec3::ZERO,
                    radius: 1.0,
                    inside: false,
                }),
                material: MaterialId(0),
            },
            Object {
                shape: Shape::Sphere(Sphere {
                    center: Vec3::new(1.6, 0.3, -0.5),
                    radius: 0.6,
                    inside: false,
                }),
                material: MaterialId(1),
            },
        ],
        textures: Vec::new(),
        warnings: Vec::new(),
        animation: None,
    }
}

fn run(
    scene: &Scene,
    samples: u32,
    threads: Option<usize>,
) -> Result<(Framebuffer, RayStats), RenderError> {
    let valid = scene.clone().validate().expect("a valid scene");
    let tracer = Tracer::new(&valid, &BuildOptions::default()).unwrap();
    let (w, h) = (scene.image.width, scene.image.height);
    let camera = CameraRays::new(&scene.camera, w, h);
    let options = RenderOptions {
        samples,
        threads,
        ..RenderOptions::default()
    };
    render(
        &tracer,
        &camera,
        w,
        h,
        &options,
        &AtomicBool::new(false),
        |_, _| {},
    )
}

fn bits(fb: &Framebuffer) -> (Vec<[u32; 3]>, Vec<u32>, Vec<[u32; 3]>) {
    (
        fb.color
            .iter()
            .map(|c| c.to_array().map(f32::to_bits))
            .collect(),
        fb.depth.iter().map(|d| d.to_bits()).collect(),
        fb.normal
            .iter()
            .map(|n| n.to_array().map(f32::to_bits))
            .collect(),
    )
}

#[test]
fn bit_identical_for_any_thread_count() {
    let s = scene(61, 37);
    for samples in [1, 4, 3] {
        let (fb1, st1) = run(&s, samples, Some(1)).unwrap();
        let (fb2, st2) = run(&s, samples, Some(2)).unwrap();
        let (fb5, st5) = run(&s, samples, Some(5)).unwrap();
        let (fba, sta) = run(&s, samples, None).unwrap();
        assert_eq!(bits(&fb1), bits(&fb2), "samples {samples}");
        assert_eq!(bits(&fb1), bits(&fb5), "samples {samples}");
        assert_eq!(bits(&fb1), bits(&fba), "samples {samples}");
        assert_eq!((st1, st1), (st2, st5));
        assert_eq!(st1, sta);
        assert_eq!(st1.eye, 61 * 37 * u64::from(samples));
        assert!(st1.eye_hits > 0 && st1.eye_hits < st1.eye);
    }
}

#[test]
fn centre_pixel_aovs_match_geometry() {
    // Odd size: the centre pixel's centre ray is the view axis, hitting the unit sphere at
    // (0, 0, 1), distance 4 from the eye, normal +z.
    let s = scene(41, 41);
    let (fb, _) = run(&s, 1, Some(2)).unwrap();
    let c = fb.index(20, 20);
    assert!((fb.depth[c] - 4.0).abs() < 1e-5, "{}", fb.depth[c]);
    assert!((fb.normal[c] - Vec3::Z).length() < 1e-5, "{}", fb.normal[c]);
    // The corner sees nothing: background colour, zero AOVs.
    assert_eq!(fb.pixel(0, 0), s.image.background);
    assert_eq!((fb.depth[0], fb.normal[0]), (0.0, Vec3::ZERO));
    assert!(fb
        .color
        .iter()
        .flat_map(|c| c.to_array())
        .all(|v| (0.0..=1.0).contains(&v)));
}

#[test]
fn multisample_colour_is_the_mean_of_the_grid_samples() {
    let s = scene(9, 7);
    let (fb, _) = run(&s, 4, Some(2)).unwrap();
    let valid = s.clone().validate().expect("a valid scene");
    let tracer = Tracer::new(&valid, &BuildOptions::default()).unwrap();
    let camera = CameraRays::new(&s.camera, 9, 7);
    let mut stats = RayStats::default();
    for (x, y) in [(4u32, 3u32), (0, 0), (6, 2), (3, 5)] {
        let (xf, yf) = (x as f32, y as f32);
        let mut sum = Vec3::ZERO;
        let mut first = None;
        for (ox, oy) in [(0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75)] {
            let sample = tracer.trace_primary(&camera.ray(xf + ox, yf + oy), &mut stats);
            first.get_or_insert(sample);
            sum += sample.color;
        }
        let i = fb.index(x, y);
        assert!((fb.color[i] - sum / 4.0).abs().max_element() < 1e-6);
        let first = first.unwrap();
        assert_eq!((fb.depth[i], fb.normal[i]), (first.depth, first.normal));
    }
}

#[test]
fn progress_once_per_row() {
    let s = scene(16, 23);
    let valid = s.clone().validate().expect("a valid scene");
    let tracer = Tracer::new(&valid, &BuildOptions::default()).unwrap();
    let camera = CameraRays::new(&s.camera, 16, 23);
    let calls = Mutex::new(Vec::new());
    let options = RenderOptions {
        samples: 1,
        threads: Some(2),
        ..Default::default()
    };
    render(
        &tracer,
        &camera,
        16,
        23,
        &options,
        &AtomicBool::new(false),
        |d, t| calls.lock().unwrap().push((d, t)),
    )
    .unwrap();
    let mut calls = calls.into_inner().unwrap();
    calls.sort();
    let want: Vec<(u64, u64)> = (1..=23).map(|d| (d, 23)).collect();
    assert_eq!(calls, want);
}

#[test]
fn cancel_before_start_traces_nothing() {
    let s = scene(16, 16);
    let valid = s.clone().validate().expect("a valid scene");
    let tracer = Tracer::new(&valid, &BuildOptions::default()).unwrap();
    let camera = CameraRays::new(&s.camera, 16, 16);
    let rows = AtomicU64::new(0);
    let r = render(
        &tracer,
        &camera,
        16,
        16,
        &RenderOptions::default(),
        &AtomicBool::new(true),
        |_, _| {
            rows.fetch_add(1, Ordering::Relaxed);
        },
    );
    assert!(matches!(r, Err(RenderError::Cancelled)), "{r:?}");
    assert_eq!(rows.load(Ordering::Relaxed), 0);
}

#[test]
fn cancel_midway_stops_early() {
    let (w, h) = (32, 400);
    let s = scene(w, h);
    let valid = s.clone().validate().expect("a valid scene");
    let tracer = Tracer::new(&valid, &BuildOptions::default()).unwrap();
    let camera = CameraRays::new(&s.camera, w, h);
    let cancel = AtomicBool::new(false);
    let rows = AtomicU64::new(0);
    let options = RenderOptions {
        samples: 1,
        threads: Some(1),
        ..Default::default()
    };
    let r = render(&tracer, &camera, w, h, &options, &cancel, |done, _| {
        rows.fetch_add(1, Ordering::Relaxed);
        if done == 3 {
            cancel.store(true, Ordering::Relaxed);
        }
    });
    assert!(matches!(r, Err(RenderError::Cancelled)), "{r:?}");
    assert!(rows.load(Ordering::Relaxed) < u64::from(h));
}

#[test]
fn zero_samples_and_zero_size_are_errors() {
    let s = scene(4, 4);
    assert!(matches!(run(&s, 0, None), Err(RenderError::NoSamples)));
    let valid = s.clone().validate().expect("a valid scene");
    let tracer = Tracer::new(&valid, &BuildOptions::default()).unwrap();
    let camera = CameraRays::new(&s.camera, 4, 4);
    let r = render(
        &tracer,
        &camera,
        0,
        4,
        &RenderOptions::default(),
        &AtomicBool::new(false),
        |_, _| {},
    );
    assert!(matches!(r, Err(RenderError::EmptyImage { .. })), "{r:?}");
}

/// One of each sampling mode: one sample, several, the SPD's corners, adaptive.
fn sampling_modes() -> [RenderOptions; 4] {
    [
        RenderOptions::default(),
        RenderOptions {
            samples: 4,
            ..Default::default()
        },
        RenderOptions {
            corners: true,
            ..Default::default()
        },
        RenderOptions {
            adaptive: Some(0.05),
            ..Default::default()
        },
    ]
}

/// Every sampling mode overwrites every pixel of all three buffers: rendering into a
/// framebuffer full of a previous frame's garbage gives the fresh render's image exactly.
#[test]
fn render_into_overwrites_a_used_framebuffer() {
    let s = scene(13, 9);
    let valid = s.clone().validate().expect("a valid scene");
    let tracer = Tracer::new(&valid, &BuildOptions::default()).unwrap();
    let camera = CameraRays::new(&s.camera, 13, 9);
    let cancel = AtomicBool::new(false);
    for options in sampling_modes() {
        let (fresh, fresh_stats) =
            render(&tracer, &camera, 13, 9, &options, &cancel, |_, _| {}).unwrap();
        let mut used = Framebuffer::new(13, 9).unwrap();
        used.color.fill(Vec3::splat(f32::NAN));
        used.depth.fill(-7.0);
        used.normal.fill(Vec3::splat(3.0));
        let stats = render_into(&tracer, &camera, &mut used, &options, &cancel, |_, _| {}).unwrap();
        assert_eq!(stats, fresh_stats, "{options:?}");
        // Bit patterns, so that a NaN left behind fails too.
        let bits = |fb: &Framebuffer| {
            let mut b: Vec<u32> = fb.depth.iter().map(|d| d.to_bits()).collect();
            for v in fb.color.iter().chain(&fb.normal) {
                b.extend(v.to_array().map(f32::to_bits));
            }
            b
        };
        assert_eq!(bits(&used), bits(&fresh), "{options:?}");
    }
}

#[test]
fn render_into_rejects_an_inconsistent_framebuffer() {
    let s = scene(4, 4);
    let valid = s.clone().validate().expect("a valid scene");
    let tracer = Tracer::new(&valid, &BuildOptions::default()).unwrap();
    let camera = CameraRays::new(&s.camera, 4, 4);
    let mut fb = Framebuffer::new(4, 4).unwrap();
    fb.depth.pop();
    let r = render_into(
        &tracer,
        &camera,
        &mut fb,
        &RenderOptions::default(),
        &AtomicBool::new(false),
        |_, _| {},
    );
    assert!(
        matches!(
            r,
            Err(RenderError::BadFramebuffer {
                width: 4,
                height: 4
            })
        ),
        "{r:?}"
    );
}

/// A colour-only framebuffer gets the same colours, bit for bit, as a full one, in every
/// sampling mode (one and several samples, the SPD's corners, adaptive), and keeps no AOVs.
#[test]
fn color_only_framebuffer_gets_the_same_colours() {
    let s = scene(23, 17);
    let valid = s.clone().validate().expect("a valid scene");
    let tracer = Tracer::new(&valid, &BuildOptions::default()).unwrap();
    let camera = CameraRays::new(&s.camera, 23, 17);
    for (m, options) in sampling_modes().iter().enumerate() {
        let cancel = AtomicBool::new(false);
        let mut full = Framebuffer::new(23, 17).unwrap();
        let mut bare = Framebuffer::color_only(23, 17).unwrap();
        let a = render_into(&tracer, &camera, &mut full, options, &cancel, |_, _| {}).unwrap();
        let b = render_into(&tracer, &camera, &mut bare, options, &cancel, |_, _| {}).unwrap();
        assert_eq!(a, b, "mode {m}");
        assert_eq!(bits(&full).0, bits(&bare).0, "mode {m}");
        assert!(!bare.has_aovs() && bare.depth.is_empty() && bare.normal.is_empty());
        assert!(
            full.has_aovs() && full.depth.iter().any(|&d| d > 0.0),
            "mode {m}"
        );
    }
}

/// The render traces a row's eye rays in batches (`Tracer::trace_primaries`: a batch traced,
/// prefetching, then shaded); every pixel and every count must still be what
/// `trace_primary` gives that ray on its own. A mesh is in view so that the prefetched path
/// is taken.
#[test]
fn one_sample_pixels_equal_trace_primary_ray_by_ray() {
    let mut s = scene(23, 17);
    // A bumpy 12 x 12 grid behind the spheres, with per-vertex normals.
    let (mut positions, mut normals, mut indices) = (Vec::new(), Vec::new(), Vec::new());
    let n = 12u32;
    for j in 0..=n {
        for i in 0..=n {
            let (u, v) = (i as f32 / n as f32 - 0.5, j as f32 / n as f32 - 0.5);
            positions.push(Vec3::new(6.0 * u, 6.0 * v, -1.5 + 0.2 * (7.0 * u).sin()));
            normals.push(Vec3::new(-0.2 * (7.0 * u).cos(), 0.0, 1.0).normalize());
        }
    }
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            indices.push([a, a + 1, a + n + 2]);
            indices.push([a, a + n + 2, a + n + 1]);
        }
    }
    s.objects.push(Object {
        shape: Shape::Mesh(whitted_scene::Mesh {
            positions,
            normals,
            indices,
            colors: Vec::new(),
            uvs: Vec::new(),
        }),
        material: MaterialId(0),
    });
    let (w, h) = (s.image.width, s.image.height);
    let valid = s.clone().validate().expect("a valid scene");
    let tracer = Tracer::new(&valid, &BuildOptions::default()).unwrap();
    let camera = CameraRays::new(&s.camera, w, h);
    let cancel = AtomicBool::new(false);
    let (fb, stats) = render(
        &tracer,
        &camera,
        w,
        h,
        &RenderOptions::default(),
        &cancel,
        |_, _| {},
    )
    .unwrap();
    let mut alone = RayStats::default();
    for y in 0..h {
        for x in 0..w {
            let ray = camera.ray(x as f32 + 0.5, y as f32 + 0.5);
            let sample = tracer.trace_primary(&ray, &mut alone);
            let i = fb.index(x, y);
            let got = (fb.color[i], fb.depth[i], fb.normal[i]);
            let want = (sample.color, sample.depth, sample.normal);
            assert_eq!(got, want, "pixel ({x}, {y})");
        }
    }
    assert_eq!(stats, alone);
    assert!(stats.eye_hits > u64::from(w * h) / 2, "{stats:?}");
}
