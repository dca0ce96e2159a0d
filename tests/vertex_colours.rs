//! Vertex colours (OBJ's `v x y z r g b`) through glColorMaterial, against closed forms: an
//! unlit triangle whose vertex colours are its emission shows, at every pixel, the colours
//! blended with the pixel's barycentrics (computed here in f64 from the camera's own
//! definition); the flat modes show the provoking (third) vertex's colour. The lit cases are
//! compared with Mesa in `mesa_parity.rs`.

mod common;

use glam::{DVec2, DVec3, Vec3};
use whitted_scene::ShadingMode;

const SIZE: u32 = 64;
const CORNERS: [DVec2; 3] = [
    DVec2::new(-1.0, -1.0),
    DVec2::new(1.0, -1.0),
    DVec2::new(0.0, 1.0),
];
const COLORS: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 0.75, 0.0], [0.125, 0.25, 1.0]];

/// The triangle in z = 0 seen head-on from (0, 0, 2), its colours as `color_material` says.
fn scene(shading: ShadingMode, color_material: &str) -> (tempfile::TempDir, whitted_scene::Scene) {
    let dir = tempfile::tempdir().unwrap();
    let mut obj = String::new();
    for (p, c) in CORNERS.iter().zip(COLORS) {
        obj += &format!("v {} {} 0 {} {} {}\n", p.x, p.y, c[0], c[1], c[2]);
    }
    obj += "f 1 2 3\n";
    std::fs::write(dir.path().join("tri.obj"), obj).unwrap();
    let toml = format!(
        r#"
[camera]
eye = [0, 0, 2]
look_at = [0, 0, 0]
fov_y = 60
[image]
width = {SIZE}
height = {SIZE}
[lighting]
shading = "{shading}"
[materials.paint]
ambient = [0, 0, 0]
diffuse = [0, 0, 0]
emission = [0.5, 0.5, 0.5]
color_material = "{color_material}"
[[objects]]
mesh = "tri.obj"
material = "paint"
"#
    );
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, toml).unwrap();
    let scene = whitted_scene::load(&path).expect("scene loads");
    (dir, scene)
}

/// The barycentric weights of pixel `(x, y)`'s centre on the triangle, where the centre is
/// well inside it (not within 1e-3 of an edge): the camera's ray through the centre,
/// `forward + ndc.x tan(fov/2) aspect right + ndc.y tan(fov/2) up`, meets z = 0 at twice its
/// image-plane point.
fn weights(x: u32, y: u32) -> Option<[f64; 3]> {
    let half = (30.0f64).to_radians().tan();
    let ndc = DVec2::new(
        2.0 * (f64::from(x) + 0.5) / f64::from(SIZE) - 1.0,
        1.0 - 2.0 * (f64::from(y) + 0.5) / f64::from(SIZE),
    );
    let p = 2.0 * half * ndc;
    let [a, b, c] = CORNERS;
    let area = (b - a).perp_dot(c - a);
    let w1 = (p - a).perp_dot(c - a) / area;
    let w2 = (b - a).perp_dot(p - a) / area;
    let w = [1.0 - w1 - w2, w1, w2];
    w.iter().all(|&w| w > 1e-3).then_some(w)
}

fn blended(w: [f64; 3]) -> DVec3 {
    (0..3).fold(DVec3::ZERO, |sum, i| sum + w[i] * DVec3::from(COLORS[i]))
}

/// The largest difference from `expected` over the pixels well inside the triangle, and how
/// many were compared.
fn worst(shading: ShadingMode, expected: impl Fn([f64; 3]) -> DVec3) -> (f64, usize) {
    let (_dir, scene) = scene(shading, "emission");
    let fb = common::render(&scene);
    let (mut worst, mut compared) = (0.0f64, 0);
    for y in 0..SIZE {
        for x in 0..SIZE {
            if let Some(w) = weights(x, y) {
                let got = fb.color[(y * SIZE + x) as usize].as_dvec3();
                worst = worst.max((got - expected(w)).abs().max_element());
                compared += 1;
            }
        }
    }
    (worst, compared)
}

#[test]
fn an_unlit_triangle_shows_its_vertex_colours_blended_by_barycentrics() {
    for shading in [ShadingMode::Phong, ShadingMode::Gouraud] {
        let (worst, compared) = worst(shading, blended);
        assert!(compared > 800, "{shading}: only {compared} pixels inside");
        assert!(worst < 2e-6, "{shading}: off by {worst}");
    }
}

#[test]
fn flat_modes_show_the_provoking_vertex_colour() {
    for shading in [ShadingMode::Flat, ShadingMode::FlatProvoking] {
        let (worst, compared) = worst(shading, |_| DVec3::from(COLORS[2]));
        assert!(compared > 800, "{shading}: only {compared} pixels inside");
        assert_eq!(worst, 0.0, "{shading}");
    }
}

#[test]
fn color_material_none_keeps_the_material() {
    let (_dir, scene) = scene(ShadingMode::Phong, "none");
    let fb = common::render(&scene);
    assert!(
        weights(SIZE / 2, SIZE / 2).is_some(),
        "the centre is inside"
    );
    assert_eq!(
        fb.color[(SIZE / 2 * SIZE + SIZE / 2) as usize],
        Vec3::splat(0.5)
    );
}
