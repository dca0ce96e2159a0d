//! Keenan Crane's Spot as a GLB (written by trimesh from spot_triangulated.obj and
//! spot_texture.png, ../shared/external/SOURCES.md) renders like the OBJ with the same
//! texture: the same camera and light, and for the OBJ a TOML material holding the GL values
//! the glTF mapping gives (worked out here from the GLB's own factors, by the formulas in the
//! scene crate's `gltf` module documentation), its texture decoded from sRGB as glTF's base
//! colour textures are (an MTL map is read as linear, so the TOML map says
//! `encoding = "srgb"`).

mod common;

use std::fs;

/// The GLB's JSON chunk (glTF 4.4: a 12-byte header, then the chunk's length and type).
fn glb_json(bytes: &[u8]) -> serde_json::Value {
    let len = u32::from_le_bytes([bytes[12], bytes[13], bytes[14], bytes[15]]) as usize;
    serde_json::from_slice(&bytes[20..20 + len]).expect("the GLB's JSON")
}

#[test]
fn spot_glb_renders_like_the_obj_with_its_texture() {
    let Some(dir) = common::external(
        "models/spot",
        "spot_glb_renders_like_the_obj_with_its_texture",
    ) else {
        return;
    };
    let glb = whitted_scene::load(&dir.join("spot.glb")).expect("spot.glb loads");
    assert_eq!(glb.textures.len(), 1, "the base colour texture");

    // The material's factors as the file gives them (metallicFactor absent: glTF's 1).
    let json = glb_json(&fs::read(dir.join("spot.glb")).unwrap());
    let pbr = &json["materials"][0]["pbrMetallicRoughness"];
    let base = pbr["baseColorFactor"][0].as_f64().unwrap();
    assert!(pbr["baseColorFactor"].as_array().unwrap()[..3]
        .iter()
        .all(|c| c.as_f64() == Some(base)));
    let metallic = pbr["metallicFactor"].as_f64().unwrap_or(1.0);
    let roughness = pbr["roughnessFactor"].as_f64().unwrap_or(1.0);
    let diffuse = base * (1.0 - metallic);
    let ambient = base * (metallic + (1.0 - metallic));
    let specular = 0.04 * (1.0 - metallic) + base * metallic;
    let alpha = roughness * roughness;
    let shininess = (2.0 / (alpha * alpha) - 2.0).clamp(1.0, 128.0);

    let c = glb.camera;
    let l = glb.lights[0].position;
    let toml = format!(
        "[camera]\neye = [{}, {}, {}]\nlook_at = [{}, {}, {}]\nup = [{}, {}, {}]\nfov_y = {}\n\
         [[lights]]\nposition = [{}, {}, {}, {}]\n\
         [materials.spot]\nambient = {ambient}\ndiffuse = {diffuse}\nspecular = {specular}\n\
         shininess = {shininess}\n\
         diffuse_map = {{ file = \"spot_texture.png\", encoding = \"srgb\" }}\n\
         [[objects]]\nmesh = \"spot_triangulated.obj\"\nmaterial = \"spot\"\n",
        c.eye.x,
        c.eye.y,
        c.eye.z,
        c.look_at.x,
        c.look_at.y,
        c.look_at.z,
        c.up.x,
        c.up.y,
        c.up.z,
        c.fov_y,
        l.x,
        l.y,
        l.z,
        l.w
    );
    let obj = whitted_scene::parse_toml(&toml, &dir.join("spot-as-obj.toml")).expect("the TOML");
    assert_eq!(
        (obj.camera, obj.lights.clone()),
        (glb.camera, glb.lights.clone())
    );
    assert_eq!((obj.image, obj.lighting), (glb.image, glb.lighting));
    let (mg, mo) = (&glb.materials[0], &obj.materials[0]);
    for (what, g, o) in [
        ("ambient", mg.ambient, mo.ambient),
        ("diffuse", mg.diffuse, mo.diffuse),
        ("specular", mg.specular, mo.specular),
    ] {
        assert!((g - o).abs().max_element() < 1e-6, "{what}: {g} vs {o}");
    }
    assert!(
        (mg.shininess - mo.shininess).abs() < 1e-4,
        "{} vs {}",
        mg.shininess,
        mo.shininess
    );

    let (a, b) = (common::render(&glb), common::render(&obj));
    let (w, h) = (glb.image.width as usize, glb.image.height as usize);
    let mut worst = 0u8;
    let mut over = 0usize;
    let mut differ = 0usize;
    let mut lit = 0usize;
    for i in 0..w * h {
        let (pa, pb) = (to_u8(a.color[i]), to_u8(b.color[i]));
        let d = (0..3).map(|k| pa[k].abs_diff(pb[k])).max().unwrap();
        worst = worst.max(d);
        over += usize::from(d > BOUND);
        differ += usize::from(d > 0);
        lit += usize::from(pa.iter().any(|&c| c > 0));
    }
    eprintln!(
        "spot GLB vs OBJ: {differ} of {} pixels differ, {over} by more than {BOUND}/255, \
         worst {worst}; {lit} lit",
        w * h
    );
    // The cow covers a good part of the frame, so the comparison is about something.
    assert!(lit > w * h / 10, "{lit} lit pixels");
    assert!(
        over * 1000 <= w * h,
        "{over} pixels differ by more than {BOUND}/255"
    );
}

/// How far (of 255) nearly every pixel may differ: the two meshes are the same triangles with
/// the same f32 positions and texture coordinates up to one f32 rounding (the GLB stores
/// `1 - v`), so what differs is rounding noise. Measured: 1 pixel of 262,144 differs, by 1.
const BOUND: u8 = 1;

/// A linear colour as GL writes it to an 8-bit framebuffer: clamped, rounded to nearest.
fn to_u8(c: glam::Vec3) -> [u8; 3] {
    c.to_array()
        .map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8)
}
