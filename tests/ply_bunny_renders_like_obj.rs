//! The Stanford bunny as PLY renders as it does as OBJ, through the command line's front door
//! (`whitted_render::open`): its binary and ASCII PLY files give the same image, pixel for
//! pixel, and the PLY and the OBJ under one material (vertex colours off, as the OBJ has none)
//! give the same image to within 1/255 at every pixel. The models are in `../shared/external` (skipped, and
//! said so, without it).

mod common;

use std::path::Path;
use std::sync::atomic::AtomicBool;

use glam::Vec3;
use whitted_scene::Overrides;

const SIZE: u32 = 96;

/// The colour and depth buffers of `path` rendered at SIZE x SIZE.
fn render(path: &Path) -> (Vec<Vec3>, Vec<f32>) {
    let overrides = Overrides {
        size: Some((SIZE, SIZE)),
        ..Default::default()
    };
    let prepared = whitted_render::open(path, &overrides).expect("the scene loads");
    let tracer = prepared
        .tracer(&whitted_accel::BuildOptions::default())
        .expect("the scene traces");
    let (fb, _) = whitted_render::render(
        &tracer,
        &prepared.camera(),
        SIZE,
        SIZE,
        &prepared.render_options(None, None),
        &AtomicBool::new(false),
        |_, _| {},
    )
    .expect("the render succeeds");
    (fb.color, fb.depth)
}

/// How many pixels of the bunny itself (hit in both) there are.
fn covered(a: &[f32], b: &[f32]) -> usize {
    a.iter()
        .zip(b)
        .filter(|(x, y)| **x > 0.0 && **y > 0.0)
        .count()
}

#[test]
fn binary_and_ascii_ply_render_identically_and_like_the_obj() {
    let Some(models) = common::external("models", "the bunny PLY and OBJ files") else {
        return;
    };
    let binary = models.join("bunny_colors_binary.ply");
    let ascii = models.join("bunny_colors_ascii.ply");
    let (color_b, depth_b) = render(&binary);
    let (color_a, depth_a) = render(&ascii);
    assert_eq!(color_a, color_b, "ASCII and binary PLY differ");
    assert_eq!(depth_a, depth_b);
    let hit = covered(&depth_a, &depth_b);
    // The automatic camera frames the bunny: it covers a good part of the image.
    assert!(hit > (SIZE * SIZE / 5) as usize, "only {hit} pixels hit");
    // The vertex colours show: the bunny is not one grey.
    let lit: Vec<Vec3> = color_b
        .iter()
        .zip(&depth_b)
        .filter(|(_, d)| **d > 0.0)
        .map(|(c, _)| *c)
        .collect();
    let unequal = lit.iter().filter(|c| c.x != c.y || c.y != c.z).count();
    assert!(unequal > hit / 2, "{unequal} of {hit} pixels coloured");

    // The PLY and the OBJ, each in a TOML scene with the same material, colours off.
    let dir = tempfile::tempdir().unwrap();
    let scene = |mesh: &Path, name: &str| {
        let path = dir.path().join(name);
        let toml = format!(
            "[materials.clay]\ndiffuse = [0.7, 0.6, 0.5]\ncolor_material = \"none\"\n\
             [[objects]]\nmesh = {:?}\nmaterial = \"clay\"\n",
            mesh.display().to_string()
        );
        std::fs::write(&path, toml).unwrap();
        path
    };
    let (color_p, depth_p) = render(&scene(&binary, "ply.toml"));
    let (color_o, depth_o) = render(&scene(&models.join("stanford-bunny.obj"), "obj.toml"));
    let pixels = color_p.len();
    let within = color_p
        .iter()
        .zip(&color_o)
        .filter(|(p, o)| (**p - **o).abs().max_element() <= 1.0 / 255.0)
        .count();
    let identical = color_p.iter().zip(&color_o).filter(|(p, o)| p == o).count();
    eprintln!(
        "PLY vs OBJ: {identical} of {pixels} pixels identical, {within} within 1/255, \
         {} bunny pixels",
        covered(&depth_p, &depth_o)
    );
    // The two files hold the same points and triangles (crates/scene/tests/ply.rs), but in
    // another vertex order, so the computed normals round differently: measured, 7276 of 9216
    // pixels identical, none off by more than 3.1e-6. The surface is the same: equal depths.
    assert_eq!(within, pixels, "{within} of {pixels} within 1/255");
    assert!(identical > pixels / 2, "only {identical} identical");
    let worst = color_p
        .iter()
        .zip(&color_o)
        .map(|(p, o)| (*p - *o).abs().max_element())
        .fold(0.0f32, f32::max);
    eprintln!("PLY vs OBJ: largest channel difference {worst:e}");
    assert_eq!(depth_p, depth_o);
}
