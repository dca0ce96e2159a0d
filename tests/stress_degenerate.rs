//! Degenerate-input stress: degenerate and sliver triangles, near-coplanar overlapping faces, a
//! million-triangle mesh, deep mirror and glass recursion, and every numerically hostile
//! setting the loaders accept. Every framebuffer value must be finite and in [0, 1], every AOV
//! finite, and the ray counts within their closed-form maxima.

mod common;

use common::*;
use glam::{Vec3, Vec4};
use whitted_render::framebuffer::Framebuffer;
use whitted_scene::*;

/// Colour values outside [0, 1] or non-finite, and non-finite AOVs.
fn bad_values(fb: &Framebuffer) -> (usize, usize) {
    let color = fb
        .color
        .iter()
        .filter(|c| !c.is_finite() || c.min_element() < 0.0 || c.max_element() > 1.0)
        .count();
    let aov = fb
        .depth
        .iter()
        .zip(&fb.normal)
        .filter(|(d, n)| !d.is_finite() || **d < 0.0 || !n.is_finite())
        .count();
    (color, aov)
}

fn assert_clean(name: &str, fb: &Framebuffer) {
    let (color, aov) = bad_values(fb);
    assert_eq!((color, aov), (0, 0), "{name}: bad colour / AOV pixels");
    // Shading normals of hits are unit length (degenerate triangles must not leak NaN or 0).
    let off = fb
        .normal
        .iter()
        .zip(&fb.depth)
        .filter(|(n, &d)| d > 0.0 && (n.length() - 1.0).abs() > 1e-3)
        .count();
    assert_eq!(off, 0, "{name}: {off} hit pixels with a non-unit normal");
}

fn lit() -> Material {
    Material {
        specular: Vec3::splat(0.5),
        shininess: 30.0,
        ..Material::default()
    }
}

fn lights(scene: &mut Scene) {
    scene.lights.push(Light {
        position: Vec4::new(0.3, 0.6, 1.0, 0.0),
        ..Light::default()
    });
    scene.lights.push(Light {
        position: Vec4::new(-2.0, 3.0, 2.0, 1.0),
        ..Light::default()
    });
}

#[test]
fn degenerate_sliver_and_overlapping_triangles_render_finite() {
    let mut scene = empty_scene(Vec3::new(0.2, 0.3, 3.0), Vec3::ZERO, 50.0, 120, 90);
    scene.lighting.ambient = Vec3::splat(0.2);
    lights(&mut scene);
    // Degenerate: repeated vertices, collinear vertices, a zero-area fan; slivers with a
    // height of 1e-7 and 1e-30 relative to their length; normals from the scene's own
    // angle-weighted computation.
    let positions = vec![
        Vec3::new(-1.0, -1.0, 0.0),
        Vec3::new(1.0, -1.0, 0.0),
        Vec3::new(0.0, -1.0, 0.0),
        Vec3::new(-1.0, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 1e-7),
        Vec3::new(0.0, 1e-7, 0.0),
        Vec3::new(-1.0, 0.5, 0.0),
        Vec3::new(1.0, 0.5, 0.0),
        Vec3::new(0.3, 0.5 + 1e-30, 0.0),
        Vec3::new(1.0, 0.5, 1e-30),
    ];
    let indices = vec![
        [0, 0, 1],
        [0, 1, 2],
        [2, 2, 2],
        [3, 4, 5],
        [3, 5, 4],
        [6, 7, 8],
        [6, 8, 9],
        [7, 9, 8],
    ];
    let normals = compute_vertex_normals(&positions, &indices);
    let bad_normals = normals
        .iter()
        .filter(|n| !n.is_finite() || (n.length() - 1.0).abs() > 1e-5)
        .count();
    assert_eq!(bad_normals, 0, "vertex normals of slivers: {normals:?}");
    add(
        &mut scene,
        Shape::Mesh(Mesh {
            positions,
            normals,
            indices,
            colors: Vec::new(),
            uvs: Vec::new(),
        }),
        lit(),
    );
    // Near-coplanar overlapping quads: the same square 1e-6 apart and tilted by 1e-5 rad.
    for (z, tilt) in [(-0.5f32, 0.0f32), (-0.5 + 1e-6, 1e-5), (-0.5, -1e-5)] {
        add(
            &mut scene,
            Shape::Mesh(quad(
                Vec3::new(-2.0, -2.0, z),
                Vec3::new(4.0, 0.0, 4.0 * tilt),
                Vec3::new(0.0, 4.0, 0.0),
            )),
            Material {
                reflectivity: Vec3::splat(0.3),
                ..lit()
            },
        );
    }
    for shading in [
        ShadingMode::Phong,
        ShadingMode::Gouraud,
        ShadingMode::Flat,
        ShadingMode::FlatProvoking,
    ] {
        scene.lighting.shading = shading;
        let fb = render(&scene);
        assert_clean(&format!("degenerate {shading:?}"), &fb);
        let hits = fb.depth.iter().filter(|&&d| d > 0.0).count();
        assert!(hits > 5_000, "{shading:?}: {hits} hits");
    }
}

#[test]
fn a_million_triangle_mesh_builds_and_renders() {
    // A 708 x 708 grid of quads, a wavy height field: 1,002,528 triangles.
    let n = 708u32;
    let mut positions = Vec::with_capacity(((n + 1) * (n + 1)) as usize);
    for j in 0..=n {
        for i in 0..=n {
            let (x, z) = (
                i as f32 / n as f32 * 4.0 - 2.0,
                j as f32 / n as f32 * 4.0 - 2.0,
            );
            positions.push(Vec3::new(x, 0.1 * (7.0 * x).sin() * (5.0 * z).cos(), z));
        }
    }
    let mut indices = Vec::with_capacity((2 * n * n) as usize);
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            indices.push([a, a + n + 1, a + 1]);
            indices.push([a + 1, a + n + 1, a + n + 2]);
        }
    }
    assert!(indices.len() >= 1_000_000);
    let normals = compute_vertex_normals(&positions, &indices);
    let mut scene = empty_scene(Vec3::new(0.0, 2.5, 3.0), Vec3::ZERO, 50.0, 64, 48);
    lights(&mut scene);
    add(
        &mut scene,
        Shape::Mesh(Mesh {
            positions,
            normals,
            indices,
            colors: Vec::new(),
            uvs: Vec::new(),
        }),
        lit(),
    );
    let fb = render(&scene);
    assert_clean("million triangles", &fb);
    let hits = fb.depth.iter().filter(|&&d| d > 0.0).count();
    assert!(hits > 64 * 48 / 2, "{hits} hits");
}

/// A closed box of perfect mirrors around the camera at max_depth 50: every eye ray bounces
/// until the depth limit, so the reflection count is exactly pixels * 49.
#[test]
fn a_closed_mirror_box_reflects_exactly_to_max_depth() {
    let (w, h) = (64u32, 48u32);
    let mut scene = empty_scene(
        Vec3::new(0.25, -0.5, 0.75),
        Vec3::new(-1.0, 0.3, -2.0),
        70.0,
        w,
        h,
    );
    scene.lighting.max_depth = 50;
    scene.lighting.ambient = Vec3::splat(0.2);
    scene.lights.push(Light {
        position: Vec4::new(0.5, 1.0, 0.25, 1.0),
        ..Light::default()
    });
    let mirror = Material {
        diffuse: Vec3::splat(0.01),
        ambient: Vec3::splat(0.01),
        reflectivity: Vec3::ONE,
        ..Material::default()
    };
    let s = 2.0;
    add_mirror_box(&mut scene, s, &mirror);
    add(
        &mut scene,
        Shape::Sphere(Sphere {
            center: Vec3::new(-0.5, -0.8, -0.5),
            radius: 0.6,
            inside: false,
        }),
        lit(),
    );
    let (fb, stats) = render_with_stats(&scene);
    assert_clean("mirror box", &fb);
    let pixels = u64::from(w * h);
    eprintln!("mirror box depth 50: {stats:?}");
    assert_eq!(stats.eye, pixels);
    assert_eq!(stats.eye_hits, pixels, "a ray escaped the closed box");
    // Rays reaching the (opaque) sphere stop there; all others bounce to depth 50.
    assert!(stats.reflection <= pixels * 49);
    assert!(
        stats.reflection > pixels * 5,
        "reflections {}",
        stats.reflection
    );
    assert_eq!(stats.refraction, 0);
    // At most one shadow ray per light per hit, at most 50 hits per pixel.
    assert!(stats.shadow <= pixels * 50);

    // Without the sphere nothing ends a path early: exactly 49 reflections per pixel.
    scene.objects.pop();
    let (fb, stats) = render_with_stats(&scene);
    assert_clean("empty mirror box", &fb);
    assert_eq!(stats.reflection, pixels * 49, "{stats:?}");
}

/// The repository's hall of mirrors at max_depth 50, and a camera inside a glass block inside
/// a mirror box: refraction out, mirrors, refraction (or total internal reflection) back in;
/// each hit spawns exactly one ray, so reflection + refraction <= pixels * 49.
#[test]
fn a_hall_of_mirrors_and_a_camera_inside_glass_stay_bounded_at_depth_50() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut hall = whitted_scene::load(&dir.join("hall_of_mirrors.toml")).unwrap();
    hall.lighting.max_depth = 50;
    hall.image.width = 96;
    hall.image.height = 64;
    let (fb, stats) = render_with_stats(&hall);
    assert_clean("hall of mirrors", &fb);
    let pixels = u64::from(hall.image.width * hall.image.height);
    eprintln!("hall of mirrors depth 50: {stats:?}");
    assert!(stats.reflection <= pixels * 49);
    assert!(stats.refraction <= pixels * 49);
    assert!(
        stats.reflection > pixels,
        "the hall barely reflects: {stats:?}"
    );

    let (w, h) = (64u32, 48u32);
    let mut scene = empty_scene(
        Vec3::new(0.1, 0.05, 0.2),
        Vec3::new(-1.0, -0.3, -2.0),
        80.0,
        w,
        h,
    );
    scene.lighting.max_depth = 50;
    scene.lights.push(Light {
        position: Vec4::new(0.5, 1.5, 0.25, 1.0),
        ..Light::default()
    });
    let glass = Material {
        ambient: Vec3::ZERO,
        diffuse: Vec3::splat(0.02),
        transparency: Vec3::ONE,
        ior: 1.5,
        ..Material::default()
    };
    let mirror = Material {
        diffuse: Vec3::splat(0.01),
        ambient: Vec3::splat(0.01),
        reflectivity: Vec3::ONE,
        ..Material::default()
    };
    // The glass: a closed block with shared vertices, camera inside.
    let block: Vec<Vec3> = (0..8)
        .map(|i| {
            Vec3::new(
                if i & 1 == 0 { -1.0 } else { 1.0 },
                if i & 2 == 0 { -0.75 } else { 0.75 },
                if i & 4 == 0 { -1.25 } else { 1.0 },
            )
        })
        .collect();
    let faces = vec![
        [0, 2, 3],
        [0, 3, 1],
        [4, 5, 7],
        [4, 7, 6],
        [0, 1, 5],
        [0, 5, 4],
        [2, 6, 7],
        [2, 7, 3],
        [0, 4, 6],
        [0, 6, 2],
        [1, 3, 7],
        [1, 7, 5],
    ];
    add(
        &mut scene,
        Shape::Mesh(Mesh {
            normals: compute_vertex_normals(&block, &faces),
            positions: block,
            indices: faces,
            colors: Vec::new(),
            uvs: Vec::new(),
        }),
        glass,
    );
    // The mirror box around it (walls face inward).
    add_mirror_box(&mut scene, 3.0, &mirror);
    let (fb, stats) = render_with_stats(&scene);
    assert_clean("camera inside glass", &fb);
    let pixels = u64::from(w * h);
    eprintln!("camera inside glass in a mirror box, depth 50: {stats:?}");
    assert!(stats.reflection <= pixels * 49);
    assert!(stats.refraction <= pixels * 49);
    // Nothing is opaque: every path runs to the depth limit unless it leaves the box. Since
    // triangle hits need t above their own rounding error (pbrt-v4's deltaT), a ray spawned
    // within rounding distance of a corner where two walls meet can pass the second wall, as
    // in pbrt: measured 75 of the 150,528 secondary rays (0.05%) on 2026-12-14.
    let cast = stats.reflection + stats.refraction;
    assert!(
        cast * 1000 >= pixels * 49 * 999,
        "{stats:?}: {cast} of {}",
        pixels * 49
    );
}

/// A TOML scene through the loader (so every value is one the validation accepts).
fn toml_scene(body: &str) -> Scene {
    whitted_scene::parse_toml(body, std::path::Path::new("stress.toml"))
        .unwrap_or_else(|e| panic!("{e}\n{body}"))
}

#[test]
fn hostile_but_valid_settings_never_produce_nan() {
    let dir = tempfile::tempdir().unwrap();
    // Zero-length and non-finite-free but zero normals in the file, and degenerate faces.
    std::fs::write(
        dir.path().join("zero_normals.obj"),
        "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nv 0 0 0\nv 2 2 0\n\
         vn 0 0 0\nvn 0 0 1e-30\nvn 0 0 -0\n\
         f 1//1 2//2 3//3\nf 1//1 3//3 4//1\nf 1//1 5//2 3//3\nf 5//1 5//1 6//2\nf 1//3 1//3 1//3\n",
    )
    .unwrap();
    let zero = whitted_scene::load_obj(&dir.path().join("zero_normals.obj")).unwrap();
    for (mesh, _) in &zero {
        for n in &mesh.normals {
            assert!(
                n.is_finite() && (n.length() - 1.0).abs() < 1e-5,
                "fallback normal {n}"
            );
        }
    }
    let header = "[image]\nwidth = 72\nheight = 54\n";
    let objects = format!(
        "[materials.glass]\ntransparency = 0.9\nreflectivity = 0.1\nior = 1.5\nfresnel = true\n\
         [materials.shiny]\nspecular = 1\nshininess = 128\nreflectivity = 0.5\n\
         [[objects]]\nmesh = \"{}\"\nmaterial = \"shiny\"\n\
         [[objects]]\nsphere = {{ center = [0, 0, -1], radius = 0.7 }}\nmaterial = \"glass\"\n\
         [[objects]]\nsphere = {{ center = [1.5, 0, 0], radius = 0.5 }}\nmaterial = \"shiny\"\n",
        dir.path().join("zero_normals.obj").display()
    );
    let lights = [
        // Huge and tiny attenuation constants.
        "position = [0, 0, 3, 1]\nattenuation = [1e-30, 0, 0]\n",
        "position = [0, 0, 3, 1]\nattenuation = [1e30, 1e30, 1e30]\n",
        "position = [0, 0, 3, 1]\nattenuation = [0, 0, 1e30]\n",
        "position = [0, 0, 3, 1]\nattenuation = [0, 1e-30, 0]\n",
        // Spots with the largest exponent, tight and wide cutoffs.
        "position = [0, 0, 3, 1]\nspot_direction = [0, 0, -1]\nspot_exponent = 128\nspot_cutoff = 90\n",
        "position = [0.5, 0.5, 3, 1]\nspot_direction = [0, 0, -1]\nspot_exponent = 128\nspot_cutoff = 0.01\n",
        // Directional, exactly along an axis and grazing the plane z = 0.
        "position = [0, 0, 1, 0]\n",
        "position = [1, 0, 1e-7, 0]\n",
    ];
    let cameras = [
        // Rays parallel to the axes (odd size: the centre ray is exactly -z).
        "eye = [0, 0, 5]\nlook_at = [0, 0, 0]\n",
        // Grazing: the eye in the plane of the quad.
        "eye = [5, 0, 0]\nlook_at = [0, 0, 0]\nup = [0, 0, 1]\n",
        // Fields of view near their limits.
        "eye = [0.3, 0.2, 5]\nlook_at = [0, 0, 0]\nfov_y = 0.01\n",
        "eye = [0.3, 0.2, 5]\nlook_at = [0, 0, 0]\nfov_y = 179.9\n",
        // Inside the glass sphere: total internal reflection.
        "eye = [0, 0.1, -1.2]\nlook_at = [0, 0, -3]\nfov_y = 120\n",
    ];
    let mut renders = 0;
    for light in lights {
        for camera in cameras {
            for (lighting, size) in [
                (
                    "max_depth = 12\nlocal_viewer = true\nadaptive_threshold = 0\n",
                    "width = 73\nheight = 55\n",
                ),
                (
                    "shading = \"gouraud\"\ntwo_sided = true\n",
                    "width = 41\nheight = 31\n",
                ),
            ] {
                let text = format!(
                    "[camera]\n{camera}{}[lighting]\n{lighting}[[lights]]\n{light}{objects}",
                    header.replace("width = 72\nheight = 54\n", size)
                );
                let scene = toml_scene(&text);
                let fb = render(&scene);
                renders += 1;
                let (color, aov) = bad_values(&fb);
                assert_eq!((color, aov), (0, 0), "bad values for\n{text}");
                assert_clean(&text, &fb);
            }
        }
    }
    eprintln!("hostile settings: {renders} renders, every value finite and in [0, 1]");
}

/// Six inward-facing mirror walls around the origin, half-size `s`.
fn add_mirror_box(scene: &mut Scene, s: f32, mirror: &Material) {
    let walls = [
        (
            Vec3::new(-s, -s, -s),
            Vec3::new(0.0, 2.0 * s, 0.0),
            Vec3::new(2.0 * s, 0.0, 0.0),
        ),
        (
            Vec3::new(-s, -s, s),
            Vec3::new(2.0 * s, 0.0, 0.0),
            Vec3::new(0.0, 2.0 * s, 0.0),
        ),
        (
            Vec3::new(-s, -s, -s),
            Vec3::new(2.0 * s, 0.0, 0.0),
            Vec3::new(0.0, 0.0, 2.0 * s),
        ),
        (
            Vec3::new(-s, s, -s),
            Vec3::new(0.0, 0.0, 2.0 * s),
            Vec3::new(2.0 * s, 0.0, 0.0),
        ),
        (
            Vec3::new(-s, -s, -s),
            Vec3::new(0.0, 0.0, 2.0 * s),
            Vec3::new(0.0, 2.0 * s, 0.0),
        ),
        (
            Vec3::new(s, -s, -s),
            Vec3::new(0.0, 2.0 * s, 0.0),
            Vec3::new(0.0, 0.0, 2.0 * s),
        ),
    ];
    for (c, a, b) in walls {
        add(scene, Shape::Mesh(quad(c, a, b)), mirror.clone());
    }
}
