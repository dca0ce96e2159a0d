//! `--alpha`: coverage from the eye rays, in every sampling mode. A sphere's coverage sums to
//! its projected disc's area (closed form); the straight colour of every partly covered pixel
//! is the sphere's own; keeping coverage changes no colour bit.

#[path = "common/cli.rs"]
mod cli;

use std::path::Path;
use std::sync::atomic::AtomicBool;
use whitted_accel::BuildOptions;
use whitted_render::{prepare, render_into, Framebuffer, RenderOptions};
use whitted_scene::{Overrides, Scene};

/// A sphere of radius 1 at distance 4 from the eye, lit by its emission alone (so every hit
/// is exactly that colour), on a coloured background.
const SCENE: &str = "[image]\nwidth = 96\nheight = 96\nbackground = [0.2, 0.4, 0.6]\n\
    [camera]\neye = [0, 0, 4]\nlook_at = [0, 0, 0]\nfov_y = 40\n\
    [lighting]\nambient = [0, 0, 0]\n\
    [materials.glow]\nambient = [0, 0, 0]\ndiffuse = [0, 0, 0]\nemission = [0.6, 0.2, 0.8]\n\
    [[objects]]\nsphere = { center = [0, 0, 0], radius = 1 }\nmaterial = \"glow\"\n";

fn scene() -> Scene {
    whitted_scene::parse_toml(SCENE, Path::new("alpha.toml")).unwrap()
}

/// The projected disc's area in pixels, in f64: the sphere subtends asin(R / D) and the
/// image's half height is tan(fov / 2).
fn disc_area(pixels: f64) -> f64 {
    let theta = (1.0f64 / 4.0).asin();
    let radius = theta.tan() / (20.0f64.to_radians().tan()) * pixels / 2.0;
    std::f64::consts::PI * radius * radius
}

/// Renders with the given options, keeping coverage or not.
fn render(options: &RenderOptions, coverage: bool) -> Framebuffer {
    let prepared = prepare(scene(), &Overrides::default()).unwrap();
    let tracer = prepared.tracer(&BuildOptions::default()).unwrap();
    let image = &prepared.scene().image;
    let mut fb = Framebuffer::color_only(image.width, image.height).unwrap();
    if coverage {
        fb.keep_coverage().unwrap();
    }
    render_into(
        &tracer,
        &prepared.camera(),
        &mut fb,
        options,
        &AtomicBool::new(false),
        |_, _| {},
    )
    .unwrap();
    fb
}

fn modes() -> Vec<(&'static str, RenderOptions, f64)> {
    let base = RenderOptions::default();
    // The tolerance on the summed coverage: the edge's sampling error, a fraction of the
    // perimeter (about 200 pixels here) for each pattern.
    vec![
        ("1 spp", RenderOptions { samples: 1, ..base }, 0.02),
        (
            "16 spp",
            RenderOptions {
                samples: 16,
                ..base
            },
            0.005,
        ),
        (
            "corners (SPD)",
            RenderOptions {
                corners: true,
                ..base
            },
            0.02,
        ),
        (
            "adaptive",
            RenderOptions {
                adaptive: Some(0.05),
                ..base
            },
            0.005,
        ),
    ]
}

#[test]
fn coverage_sums_to_the_projected_disc_in_every_sampling_mode() {
    let area = disc_area(96.0);
    for (name, options, tolerance) in modes() {
        let fb = render(&options, true);
        let sum: f64 = fb.coverage.iter().map(|&a| f64::from(a)).sum();
        let error = (sum - area).abs() / area;
        eprintln!("{name}: coverage {sum:.2} pixels, disc {area:.2}, relative error {error:.5}");
        assert!(error < tolerance, "{name}: {sum} against {area}");
        // Inside and far outside the disc the coverage is exact.
        let centre = fb.coverage[48 * 96 + 48];
        let corner = fb.coverage[0];
        assert_eq!((centre, corner), (1.0, 0.0), "{name}");
        assert!(
            fb.coverage.iter().all(|a| (0.0..=1.0).contains(a)),
            "{name}"
        );
    }
}

#[test]
fn keeping_coverage_changes_no_colour_bit() {
    for (name, options, _) in modes() {
        let (with, without) = (render(&options, true), render(&options, false));
        let same = with
            .color
            .iter()
            .zip(&without.color)
            .all(|(a, b)| a.to_array().map(f32::to_bits) == b.to_array().map(f32::to_bits));
        assert!(same, "{name}");
    }
}

#[test]
fn the_alpha_png_holds_coverage_and_the_straight_colour_of_what_was_hit() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.toml"), SCENE).unwrap();
    let out = cli::whitted(
        dir.path(),
        &[
            "render", "s.toml", "--spp", "16", "--alpha", "-o", "a.png", "-q",
        ],
    );
    assert!(out.status.success(), "{}", cli::stderr(&out));
    let png = image::open(dir.path().join("a.png")).unwrap();
    assert_eq!(png.color(), image::ColorType::Rgba8);
    let png = png.to_rgba8();
    let reference = render(
        &RenderOptions {
            samples: 16,
            ..RenderOptions::default()
        },
        true,
    );
    let (mut partial, mut sum) = (0, 0.0f64);
    for (p, &a) in png.pixels().zip(&reference.coverage) {
        assert_eq!(p[3], (a * 255.0).round() as u8);
        sum += f64::from(p[3]) / 255.0;
        if p[3] == 0 {
            assert_eq!(&p.0[..3], &[0, 0, 0]);
        } else {
            // The emission 0.6, 0.2, 0.8 is 153, 51, 204; un-premultiplying an edge pixel's
            // mean in f32 may round one level off.
            partial += usize::from(p[3] < 255);
            for (got, want) in p.0[..3].iter().zip([153u8, 51, 204]) {
                assert!(got.abs_diff(want) <= 1, "{p:?} at alpha {a}");
            }
        }
    }
    assert!(partial > 50, "{partial} edge pixels");
    assert!(
        (sum - disc_area(96.0)).abs() / disc_area(96.0) < 0.01,
        "{sum}"
    );
}

#[test]
fn alpha_needs_a_png() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("s.toml"), SCENE).unwrap();
    cli::assert_bad_input(
        dir.path(),
        &["render", "s.toml", "--alpha", "-o", "a.jpg", "-q"],
        "a.jpg: --alpha needs a .png output",
    );
}
