//! A render cut into windows and put back together is the full render, bit for bit: every
//! sampling mode (uniform 1, 3 and 4 spp, the SPD's corners, Whitted's adaptive
//! supersampling at two thresholds), every plane (colour, depth, normal, coverage), for
//! tile counts 1, 2, 3, 4, 7 and 16 over an image whose sides split unevenly; through a
//! tile EXR and back; and as the PNG bytes a one-machine render writes.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use whitted_render::output::{self, TileChannels};
use whitted_render::{open, render_into, Framebuffer, RenderOptions, Window};
use whitted_scene::{Encoding, Overrides};

const COUNTS: [u32; 6] = [1, 2, 3, 4, 7, 16];

/// Every bit of every plane the framebuffer keeps.
fn bits(fb: &Framebuffer) -> Vec<u32> {
    let mut v = Vec::new();
    v.extend(fb.color.iter().flat_map(|c| c.to_array()).map(f32::to_bits));
    v.extend(fb.depth.iter().map(|d| d.to_bits()));
    v.extend(
        fb.normal
            .iter()
            .flat_map(|n| n.to_array())
            .map(f32::to_bits),
    );
    v.extend(fb.coverage.iter().map(|d| d.to_bits()));
    v
}

/// The bits of pixel `i`: colour, depth, normal, coverage.
fn pixel_bits(fb: &Framebuffer, i: usize) -> [u32; 8] {
    let [r, g, b] = fb.color[i].to_array().map(f32::to_bits);
    let [x, y, z] = fb.normal[i].to_array().map(f32::to_bits);
    [
        r,
        g,
        b,
        fb.depth[i].to_bits(),
        x,
        y,
        z,
        fb.coverage[i].to_bits(),
    ]
}

fn framebuffer(w: u32, h: u32) -> Framebuffer {
    let mut fb = Framebuffer::new(w, h).unwrap();
    fb.keep_coverage().unwrap();
    fb
}

/// Copies `tile` into `full` at `window`.
fn paste(full: &mut Framebuffer, tile: &Framebuffer, window: Window) {
    let (fw, tw) = (full.width as usize, tile.width as usize);
    for y in 0..tile.height as usize {
        let (src, dst) = (y * tw, (window.y0 as usize + y) * fw + window.x0 as usize);
        full.color[dst..dst + tw].copy_from_slice(&tile.color[src..src + tw]);
        full.depth[dst..dst + tw].copy_from_slice(&tile.depth[src..src + tw]);
        full.normal[dst..dst + tw].copy_from_slice(&tile.normal[src..src + tw]);
        full.coverage[dst..dst + tw].copy_from_slice(&tile.coverage[src..src + tw]);
    }
}

/// The sampling modes, by name.
fn modes() -> Vec<(&'static str, RenderOptions)> {
    let base = RenderOptions {
        threads: Some(2),
        ..RenderOptions::default()
    };
    vec![
        ("1 spp", base),
        ("4 spp", RenderOptions { samples: 4, ..base }),
        ("3 spp", RenderOptions { samples: 3, ..base }),
        (
            "spd corners",
            RenderOptions {
                corners: true,
                ..base
            },
        ),
        (
            "adaptive 0.05",
            RenderOptions {
                adaptive: Some(0.05),
                ..base
            },
        ),
        (
            "adaptive 0",
            RenderOptions {
                adaptive: Some(0.0),
                ..base
            },
        ),
    ]
}

fn scene(name: &str, size: (u32, u32)) -> whitted_render::Prepared {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name);
    let overrides = Overrides {
        size: Some(size),
        ..Overrides::default()
    };
    open(&path, &overrides).unwrap()
}

#[test]
fn every_sampling_mode_merges_to_the_full_render_for_every_tile_count() {
    // Glass and mirrors (secondary rays), a checkerboard (edges adaptive sampling splits),
    // and the background (coverage below 1); 61 x 43 splits unevenly every way.
    let (w, h) = (61, 43);
    let prepared = scene("glass_sphere.toml", (w, h));
    let tracer = prepared.tracer(&Default::default()).unwrap();
    let camera = prepared.camera();
    let cancel = AtomicBool::new(false);
    for (name, options) in modes() {
        let mut full = framebuffer(w, h);
        let full_stats =
            render_into(&tracer, &camera, &mut full, &options, &cancel, |_, _| {}).unwrap();
        for count in COUNTS {
            let mut merged = framebuffer(w, h);
            // Poison: a pixel no tile writes shows.
            merged.color.fill(glam::Vec3::splat(f32::NAN));
            let mut eye = 0;
            for index in 0..count {
                let window = Window::tile(index, count, w, h).unwrap();
                let mut tile = framebuffer(window.width(), window.height());
                let options = RenderOptions {
                    window: Some(window),
                    ..options
                };
                let stats =
                    render_into(&tracer, &camera, &mut tile, &options, &cancel, |_, _| {}).unwrap();
                eye += stats.eye;
                paste(&mut merged, &tile, window);
            }
            assert!(
                bits(&merged) == bits(&full),
                "{name}, {count} tiles: the merged image differs from the full render"
            );
            // Tiles trace at least the full render's eye rays (corner and edge rays on the
            // borders twice), and exactly them when there is one tile.
            assert!(eye >= full_stats.eye, "{name}, {count} tiles");
            if count == 1 {
                assert_eq!(eye, full_stats.eye, "{name}, 1 tile");
            }
        }
    }
}

#[test]
fn any_crop_is_the_full_render_there() {
    let (w, h) = (50, 37);
    let prepared = scene("aa_edges.toml", (w, h));
    let tracer = prepared.tracer(&Default::default()).unwrap();
    let camera = prepared.camera();
    let cancel = AtomicBool::new(false);
    for (name, options) in modes() {
        let mut full = framebuffer(w, h);
        render_into(&tracer, &camera, &mut full, &options, &cancel, |_, _| {}).unwrap();
        for crop in [
            [0, 0, 1, 1],
            [49, 36, 50, 37],
            [3, 5, 29, 6],
            [17, 0, 18, 37],
            [11, 9, 40, 30],
        ] {
            let window = Window::new(crop, w, h).unwrap();
            let mut tile = framebuffer(window.width(), window.height());
            let options = RenderOptions {
                window: Some(window),
                ..options
            };
            render_into(&tracer, &camera, &mut tile, &options, &cancel, |_, _| {}).unwrap();
            for y in 0..tile.height {
                for x in 0..tile.width {
                    let (i, j) = (tile.index(x, y), full.index(window.x0 + x, window.y0 + y));
                    assert_eq!(
                        pixel_bits(&tile, i),
                        pixel_bits(&full, j),
                        "{name}, crop {window}, pixel ({x}, {y})"
                    );
                }
            }
        }
    }
}

#[test]
fn a_window_needs_a_framebuffer_of_its_size() {
    let prepared = scene("lit_sphere.toml", (20, 10));
    let tracer = prepared.tracer(&Default::default()).unwrap();
    let camera = prepared.camera();
    let options = RenderOptions {
        window: Some(Window::new([0, 0, 5, 5], 20, 10).unwrap()),
        ..RenderOptions::default()
    };
    let mut fb = Framebuffer::new(20, 10).unwrap();
    let result = render_into(
        &tracer,
        &camera,
        &mut fb,
        &options,
        &AtomicBool::new(false),
        |_, _| {},
    );
    assert!(matches!(
        result,
        Err(whitted_render::RenderError::BadFramebuffer { .. })
    ));
}

/// Through the files: each tile staged as an EXR (data window, display window, channels,
/// attribute) and read back, the merged PNG and EXR are the full render's bytes and bits.
#[test]
fn tiles_through_exr_files_merge_to_the_same_png_bytes_and_exr_bits() {
    let (w, h) = (45, 31);
    let prepared = scene("glass_sphere.toml", (w, h));
    let tracer = prepared.tracer(&Default::default()).unwrap();
    let camera = prepared.camera();
    let cancel = AtomicBool::new(false);
    let dir = tempfile::tempdir().unwrap();
    let channels = TileChannels {
        depth: true,
        normal: true,
        coverage: true,
    };
    for (name, options) in modes().into_iter().step_by(2) {
        let mut full = framebuffer(w, h);
        render_into(&tracer, &camera, &mut full, &options, &cancel, |_, _| {}).unwrap();
        for count in [3, 7] {
            let mut merged = framebuffer(w, h);
            for index in 0..count {
                let window = Window::tile(index, count, w, h).unwrap();
                let mut tile = framebuffer(window.width(), window.height());
                let options = RenderOptions {
                    window: Some(window),
                    ..options
                };
                render_into(&tracer, &camera, &mut tile, &options, &cancel, |_, _| {}).unwrap();
                let path = dir.path().join(format!("tile_{index}.exr"));
                let meta = format!("{{\"index\": {index}}}");
                output::stage_tile(&path, &tile, window, (w, h), channels, &meta)
                    .unwrap()
                    .commit()
                    .unwrap();
                let back = output::read_tile(&path).unwrap();
                assert_eq!(
                    (back.full, back.window, back.channels),
                    ((w, h), window, channels)
                );
                assert_eq!(back.meta, meta);
                assert!(
                    bits(&back.fb) == bits(&tile),
                    "{name}: tile {index} of {count}"
                );
                paste(&mut merged, &back.fb, window);
            }
            assert!(bits(&merged) == bits(&full), "{name}, {count} tiles");
            for encoding in [Encoding::Linear, Encoding::Srgb] {
                let (a, b) = (dir.path().join("full.png"), dir.path().join("merged.png"));
                output::write_color(&a, &full, encoding).unwrap();
                output::write_color(&b, &merged, encoding).unwrap();
                assert_eq!(
                    std::fs::read(&a).unwrap(),
                    std::fs::read(&b).unwrap(),
                    "{name}"
                );
            }
        }
    }
}
