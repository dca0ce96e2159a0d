//! Textures end to end, against closed forms: a head-on quad shows its texture texel for
//! texel; GL_MODULATE multiplies the lit colour, with the specular term inside (GL_SINGLE_COLOR)
//! or added after (GL_SEPARATE_SPECULAR_COLOR); a cutout passes eye and shadow rays; mipmaps
//! take the moire out of a checkerboard at a grazing angle; sRGB textures are decoded by the
//! standard's curve.

#[path = "common/cli.rs"]
mod cli;
mod common;

use cli::*;
use glam::{DVec3, Vec2, Vec3, Vec4};
use std::path::Path;
use std::sync::Arc;
use whitted_scene::*;

/// A `w` x `h` RGB image of deterministic, distinct-looking colours, written by the image crate.
fn write_png(path: &Path, w: u32, h: u32) -> image::RgbImage {
    let mut rng = common::Rng::new(0x7E57_0001);
    let img = image::RgbImage::from_fn(w, h, |_, _| {
        image::Rgb([0, 0, 0].map(|_: u8| (rng.below(256)) as u8))
    });
    img.save(path).expect("png written");
    img
}

#[test]
fn a_head_on_quad_with_nearest_filtering_shows_its_texture_texel_for_texel() {
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (24, 16);
    let texture = write_png(&dir.path().join("tex.png"), w, h);
    // A quad from (-1.5, -1, 0) to (1.5, 1, 0) with OBJ's texture coordinates (v up), seen
    // from z = 1 / tan(fov / 2) so that it fills the image exactly.
    std::fs::write(
        dir.path().join("quad.obj"),
        "mtllib quad.mtl\nusemtl t\n\
         v -1.5 -1 0\nv 1.5 -1 0\nv 1.5 1 0\nv -1.5 1 0\n\
         vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n\
         f 1/1 2/2 3/3 4/4\n",
    )
    .unwrap();
    // Emission 1 and nothing else: the lit colour is exactly 1, so GL_MODULATE shows the texel.
    std::fs::write(
        dir.path().join("quad.mtl"),
        "newmtl t\nKa 0 0 0\nKd 0 0 0\nKe 1 1 1\nmap_Kd tex.png\n",
    )
    .unwrap();
    let fov = 40.0f64;
    let z = 1.0 / (fov.to_radians() / 2.0).tan();
    std::fs::write(
        dir.path().join("scene.toml"),
        format!(
            "[camera]\neye = [0, 0, {z}]\nlook_at = [0, 0, 0]\nfov_y = {fov}\n\
             [image]\nwidth = {w}\nheight = {h}\n\
             [materials.t]\nemission = 1\nambient = 0\ndiffuse = 0\n\
             diffuse_map = {{ file = \"tex.png\", filter = \"nearest\" }}\n\
             [[objects]]\nmesh = \"quad.obj\"\nmaterial = \"t\"\n"
        ),
    )
    .unwrap();
    for scene in ["scene.toml", "quad.obj"] {
        let mut args = vec![
            "render",
            scene,
            "-q",
            "-o",
            "out.png",
            "--stats-json",
            "s.json",
        ];
        let size = format!("{w}x{h}");
        if scene == "quad.obj" {
            // The MTL map is mipmapped by default; head-on at one texel per pixel, lambda is
            // 0 and GL_LINEAR at texel centres is the texel too.
            args.extend(["--size", &size, "--eye", "0,0,2.7474774194546216"]);
            args.extend(["--look-at", "0,0,0", "--fov", "40"]);
        }
        let run = whitted(dir.path(), &args);
        assert!(run.status.success(), "{scene}: {}", stderr(&run));
        let out = image::open(dir.path().join("out.png")).unwrap().to_rgb8();
        assert_eq!(out.dimensions(), (w, h));
        let differing = out
            .pixels()
            .zip(texture.pixels())
            .filter(|(a, b)| a != b)
            .count();
        assert_eq!(differing, 0, "{scene}: pixels unlike their texel");
        // One texture (the TOML and the MTL name the same file), every level's 8 bytes a
        // texel: 24 x 16, 12 x 8, 6 x 4, 3 x 2, 1 x 1.
        let json: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.path().join("s.json")).unwrap()).unwrap();
        assert_eq!(json["textures"]["count"], 1, "{scene}");
        assert_eq!(
            json["textures"]["bytes"],
            8 * (384 + 96 + 24 + 6 + 1),
            "{scene}"
        );
    }
}

/// A unit quad in the z = 0 plane facing +z, with texture coordinates (0, 0)..(1, 1).
fn textured_quad(c: Vec3, a: Vec3, b: Vec3) -> Mesh {
    let mut mesh = common::quad(c, a, b);
    mesh.uvs = vec![
        Vec2::new(0.0, 0.0),
        Vec2::new(1.0, 0.0),
        Vec2::new(1.0, 1.0),
        Vec2::new(0.0, 1.0),
    ];
    mesh
}

/// A texture of one colour (16-bit values).
fn flat_texture(c: Vec4) -> Texture {
    let texel = c.to_array().map(|v| (v * 65535.0).round() as u16);
    Texture::from_texels("flat".into(), false, 2, 2, vec![texel; 4])
}

#[test]
fn gl_modulate_keeps_the_highlight_inside_or_adds_it_after_as_color_control_says() {
    // A quad facing the eye, a directional light from the eye: N.L = N.H = 1, so the lit
    // colour is e + a*A + d*D + s*S exactly, and GL says the pixel is
    // single: T * clamp(all); separate: T * clamp(e + a + d) + clamp(s).
    let texel = Vec4::new(0.5, 0.25, 1.0, 1.0);
    let ambient = DVec3::new(0.1, 0.2, 0.3);
    let diffuse = DVec3::new(0.5, 0.3, 0.2);
    let specular = DVec3::new(0.3, 0.6, 0.1);
    for control in [ColorControl::Single, ColorControl::Separate] {
        let mut scene = common::empty_scene(Vec3::new(0.0, 0.0, 3.0), Vec3::ZERO, 30.0, 9, 9);
        scene.lighting.color_control = control;
        // Global ambient 1: the ambient term is the ambient reflectance.
        scene.lighting.ambient = Vec3::ONE;
        scene.lights.push(Light {
            position: glam::Vec4::new(0.0, 0.0, 1.0, 0.0),
            ..Light::default()
        });
        scene.textures = vec![Arc::new(flat_texture(texel))];
        let quad = textured_quad(
            Vec3::new(-2.0, -2.0, 0.0),
            Vec3::new(4.0, 0.0, 0.0),
            Vec3::new(0.0, 4.0, 0.0),
        );
        let mut material = Material {
            ambient: ambient.as_vec3(),
            diffuse: diffuse.as_vec3(),
            specular: specular.as_vec3(),
            shininess: 10.0,
            ..Material::default()
        };
        material.maps.diffuse = Some(TextureMap::new(TextureId(0)));
        for shading in [ShadingMode::Phong, ShadingMode::Gouraud] {
            scene.lighting.shading = shading;
            scene.objects.clear();
            scene.materials.clear();
            common::add(&mut scene, Shape::Mesh(quad.clone()), material.clone());
            let fb = common::render(&scene);
            let t = texel.truncate().as_dvec3();
            // Texels are 16-bit: the reference reads them as stored.
            let t = (t * 65535.0).round() / 65535.0;
            let want = match control {
                ColorControl::Single => t * common::clamp01(ambient + diffuse + specular),
                ColorControl::Separate => {
                    t * common::clamp01(ambient + diffuse) + common::clamp01(specular)
                }
            };
            let got = fb.color[4 * 9 + 4].as_dvec3();
            assert!(
                (got - common::clamp01(want)).abs().max_element() < 1e-6,
                "{control:?} {shading:?}: got {got}, want {want}"
            );
        }
    }
}

#[test]
fn a_cutout_passes_eye_rays_and_shadow_rays() {
    // A 2 x 2 texture whose left column is transparent, on a quad in front of a white wall,
    // lit from the eye's side: the left half of the quad shows the wall, and casts no shadow
    // on it; the right half hides the wall and shadows it.
    let mut scene = common::empty_scene(Vec3::new(0.0, 0.0, 10.0), Vec3::ZERO, 20.0, 40, 40);
    scene.lighting.shading = ShadingMode::Phong;
    scene.lights.push(Light {
        position: glam::Vec4::new(0.5, 0.0, 1.0, 0.0),
        ..Light::default()
    });
    let clear = [65535, 0, 0, 0];
    let solid = [0, 65535, 0, 65535];
    scene.textures = vec![Arc::new(Texture::from_texels(
        "cut".into(),
        false,
        2,
        2,
        vec![clear, solid, clear, solid],
    ))];
    let mut card = common::emitter(Vec3::new(0.0, 0.0, 1.0));
    card.maps.alpha = Some(TextureMap {
        filter: Filter::Nearest,
        ..TextureMap::new(TextureId(0))
    });
    let wall = Material {
        ambient: Vec3::ZERO,
        diffuse: Vec3::ONE,
        ..Material::default()
    };
    common::add(
        &mut scene,
        Shape::Mesh(textured_quad(
            Vec3::new(-1.0, -1.0, 1.0),
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 2.0, 0.0),
        )),
        card,
    );
    common::add(
        &mut scene,
        Shape::Mesh(common::quad(
            Vec3::new(-10.0, -10.0, 0.0),
            Vec3::new(20.0, 0.0, 0.0),
            Vec3::new(0.0, 20.0, 0.0),
        )),
        wall,
    );
    let (fb, stats) = common::render_with_stats(&scene);
    let lit_wall = f64::from(Vec3::new(0.5, 0.0, 1.0).normalize().z);
    let at = |x: usize, y: usize| fb.color[y * 40 + x].as_dvec3();
    // Pixel columns 7..19 look through the card's left half (x in -1..0 at z = 1), 20..32
    // at its right half. Column 10 sees the wall where the light comes through the left half.
    let left = at(10, 20);
    assert!(
        (left - DVec3::splat(lit_wall)).abs().max_element() < 1e-5,
        "left half shows the lit wall: {left}"
    );
    let right = at(24, 20);
    assert!(
        (right - DVec3::Z).abs().max_element() < 1e-6,
        "right half shows the card: {right}"
    );
    // Column 16 sees the wall through the left half where the light's ray (shifted by 0.5 in
    // x per unit of height) crosses the right half: in shadow.
    let shadowed = at(16, 20);
    assert!(
        shadowed.max_element() < 1e-6,
        "shadow of the right half: {shadowed}"
    );
    assert!(stats.shadow > 0);
}

/// The mean absolute difference between two images' colours.
fn mean_error(a: &[Vec3], b: &[Vec3]) -> f64 {
    let total: f64 = a
        .iter()
        .zip(b)
        .map(|(x, y)| f64::from((*x - *y).abs().element_sum()) / 3.0)
        .sum();
    total / a.len() as f64
}

#[test]
fn mipmaps_take_the_moire_out_of_a_grazing_checkerboard() {
    // A 256 x 256 checkerboard of 2 x 2-texel squares repeated 8 times across a floor seen at
    // a grazing angle. The reference is 256 point samples per pixel with GL_NEAREST (the
    // pixel's box integral); one sample per pixel with GL_NEAREST aliases, with mipmaps it
    // does not.
    let board = checkerboard();
    let mut floor = textured_quad(
        Vec3::new(-20.0, 0.0, 20.0),
        Vec3::new(40.0, 0.0, 0.0),
        Vec3::new(0.0, 0.0, -40.0),
    );
    floor.uvs.iter_mut().for_each(|uv| *uv *= 8.0);
    let render = |filter: Filter, samples: u32| {
        let mut scene = common::empty_scene(
            Vec3::new(0.0, 1.0, 20.0),
            Vec3::new(0.0, 0.0, 0.0),
            40.0,
            96,
            64,
        );
        scene.image.samples = samples;
        scene.textures = vec![Arc::new(board.clone())];
        let mut m = common::emitter(Vec3::ONE);
        m.maps.diffuse = Some(TextureMap {
            filter,
            ..TextureMap::new(TextureId(0))
        });
        common::add(&mut scene, Shape::Mesh(floor.clone()), m);
        common::render(&scene).color
    };
    let reference = render(Filter::Nearest, 256);
    let nearest = mean_error(&render(Filter::Nearest, 1), &reference);
    let linear = mean_error(&render(Filter::Linear, 1), &reference);
    let mipmap = mean_error(&render(Filter::Mipmap, 1), &reference);
    eprintln!(
        "mean error against 256 spp: nearest {nearest:.4}, linear {linear:.4}, mipmap {mipmap:.4}"
    );
    assert!(mipmap < 0.03, "mipmapped error {mipmap}");
    assert!(
        mipmap * 5.0 < nearest,
        "mipmap {mipmap} vs nearest {nearest}"
    );
    assert!(mipmap * 3.0 < linear, "mipmap {mipmap} vs linear {linear}");
}

#[test]
fn ray_differentials_filter_a_texture_seen_in_a_mirror() {
    // The checkerboard on a ceiling, seen directly in the upper half of the image and in a
    // mirror floor in the lower half, both at grazing angles. With ray differentials the
    // mirror's half is mipmapped as the direct half is; without, reflected rays read level 0
    // and alias.
    let board = checkerboard();
    let mut ceiling = textured_quad(
        Vec3::new(-20.0, 2.0, -20.0),
        Vec3::new(40.0, 0.0, 0.0),
        Vec3::new(0.0, 0.0, 40.0),
    );
    ceiling.uvs.iter_mut().for_each(|uv| *uv *= 8.0);
    let mirror = common::quad(
        Vec3::new(-20.0, 0.0, 20.0),
        Vec3::new(40.0, 0.0, 0.0),
        Vec3::new(0.0, 0.0, -40.0),
    );
    let render = |filter: Filter, samples: u32, differentials: bool| {
        let mut scene = common::empty_scene(
            Vec3::new(0.0, 1.0, 20.0),
            Vec3::new(0.0, 1.0, 0.0),
            40.0,
            96,
            64,
        );
        scene.image.samples = samples;
        scene.lighting.ray_differentials = differentials;
        scene.textures = vec![Arc::new(board.clone())];
        let mut m = common::emitter(Vec3::ONE);
        m.maps.diffuse = Some(TextureMap {
            filter,
            ..TextureMap::new(TextureId(0))
        });
        common::add(&mut scene, Shape::Mesh(ceiling.clone()), m);
        let mirror_material = Material {
            reflectivity: Vec3::ONE,
            ..common::dark()
        };
        common::add(&mut scene, Shape::Mesh(mirror.clone()), mirror_material);
        common::render(&scene).color
    };
    let reference = render(Filter::Nearest, 256, true);
    let lower = |image: &[Vec3]| image[image.len() / 2..].to_vec();
    let with = mean_error(&lower(&render(Filter::Mipmap, 1, true)), &lower(&reference));
    let without = mean_error(
        &lower(&render(Filter::Mipmap, 1, false)),
        &lower(&reference),
    );
    eprintln!("mirror half, mean error against 256 spp: differentials {with:.4}, eye rays only {without:.4}");
    assert!(with < 0.03, "with differentials {with}");
    assert!(with * 3.0 < without, "with {with} vs without {without}");
}

/// A 256 x 256 checkerboard of 2 x 2-texel squares.
fn checkerboard() -> Texture {
    let n = 256u32;
    let texels = (0..n * n)
        .map(|i| {
            let (x, y) = (i % n / 2, i / n / 2);
            let v = if (x + y) % 2 == 0 { 65535 } else { 0 };
            [v, v, v, 65535]
        })
        .collect();
    Texture::from_texels("board".into(), false, n, n, texels)
}

#[test]
fn srgb_textures_are_decoded_by_the_standard_curve() {
    let dir = tempfile::tempdir().unwrap();
    let img = image::RgbImage::from_fn(4, 4, |x, y| {
        image::Rgb([(16 * (x + 4 * y)) as u8, 128, 255])
    });
    img.save(dir.path().join("t.png")).unwrap();
    let texture = |srgb| {
        let mut set = TextureSet::default();
        set.get_or_load(&dir.path().join("t.png"), srgb).unwrap();
        set.into_textures().remove(0)
    };
    let (linear, srgb) = (texture(false), texture(true));
    let decode = |c: f64| {
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    for (x, y) in [(0, 0), (1, 0), (3, 3)] {
        let stored = img.get_pixel(x, y).0;
        // Rows bottom to top.
        let (l, s) = (
            linear.levels[0].texel(x, 3 - y),
            srgb.levels[0].texel(x, 3 - y),
        );
        for k in 0..3 {
            let c = f64::from(stored[k]) / 255.0;
            assert_eq!(l[k], f32::from(stored[k]) / 255.0, "linear channel {k}");
            assert!(
                (f64::from(s[k]) - decode(c)).abs() < 1e-4,
                "srgb channel {k}"
            );
        }
    }
}

/// The centre pixel of a quad facing +z (texture coordinates 0..1 over x and y in -1..1),
/// diffuse 1 under a directional light from `light`, with `maps` on its material.
fn relief_pixel(maps: Maps, texture: Texture, light: Vec3) -> Vec3 {
    let mut scene = common::empty_scene(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, 30.0, 9, 9);
    scene.lights.push(Light {
        position: light.extend(0.0),
        specular: Vec3::ZERO,
        ..Light::default()
    });
    scene.textures = vec![Arc::new(texture)];
    let material = Material {
        ambient: Vec3::ZERO,
        diffuse: Vec3::ONE,
        maps,
        ..Material::default()
    };
    let quad = textured_quad(
        Vec3::new(-1.0, -1.0, 0.0),
        Vec3::new(2.0, 0.0, 0.0),
        Vec3::new(0.0, 2.0, 0.0),
    );
    common::add(&mut scene, Shape::Mesh(quad), material);
    common::render(&scene).color[4 * 9 + 4]
}

#[test]
fn a_normal_map_turns_the_shading_normal_in_tangent_space() {
    // Every texel (0.8, 0.5, 0.9): the tangent-space normal (0.6, 0, 0.8), tangent +x.
    let texture = flat_texture(Vec4::new(0.8, 0.5, 0.9, 1.0));
    let map = TextureMap {
        filter: Filter::Nearest,
        ..TextureMap::new(TextureId(0))
    };
    let maps = Maps {
        normal: Some(map),
        ..Maps::default()
    };
    let n = Vec3::new(0.6, 0.0, 0.8);
    for light in [Vec3::Z, Vec3::new(1.0, 0.0, 1.0), Vec3::new(0.0, 1.0, 1.0)] {
        let got = relief_pixel(maps, texture.clone(), light);
        let want = n.dot(light.normalize());
        assert!(
            (got - Vec3::splat(want)).abs().max_element() < 1e-4,
            "{light}: {got} vs {want}"
        );
    }
}

#[test]
fn a_bump_map_tilts_the_normal_by_the_height_gradient() {
    // Height u (a 64-texel ramp) scaled by 0.5 over a quad 2 wide: the surface moved along
    // +z by u / 2 has the normal (-1, 0, 4) / sqrt(17) (Blinn 1978).
    let texels = (0..64)
        .map(|i| [((i as f64 + 0.5) / 64.0 * 65535.0).round() as u16; 3])
        .map(|[r, g, b]| [r, g, b, 65535])
        .collect();
    let ramp = Texture::from_texels("ramp".into(), false, 64, 1, texels);
    let maps = Maps {
        bump: Some(TextureMap {
            filter: Filter::Linear,
            wrap: Wrap::ClampToEdge,
            ..TextureMap::new(TextureId(0))
        }),
        bump_scale: 0.5,
        ..Maps::default()
    };
    let n = Vec3::new(-1.0, 0.0, 4.0).normalize();
    for light in [Vec3::Z, Vec3::new(-1.0, 0.0, 1.0)] {
        let got = relief_pixel(maps, ramp.clone(), light);
        let want = n.dot(light.normalize());
        assert!(
            (got - Vec3::splat(want)).abs().max_element() < 1e-3,
            "{light}: {got} vs {want}"
        );
    }
    // Without the map, the flat quad's N.L.
    let flat = relief_pixel(Maps::default(), ramp, Vec3::new(-1.0, 0.0, 1.0));
    assert!((flat.x - 0.5f32.sqrt()).abs() < 1e-5, "{flat}");
}
