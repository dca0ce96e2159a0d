//! glTF 2.0 loading against hand-written files: node transforms, strips and fans, mirrored
//! winding, cameras, lights, the material mapping, textures from data URIs and GLB buffer
//! views, malformed files as errors (never panics, never an allocation out of proportion to
//! the file), and Keenan Crane's Spot as written by trimesh against its OBJ (when
//! ../shared/external is there).

mod common;
use common::{glb, placed};

use std::f64::consts::FRAC_1_SQRT_2;
use std::fs;
use std::path::PathBuf;

use glam::{DVec3, Vec2, Vec3, Vec4};
use whitted_scene::*;

#[path = "../../../tests/common/external.rs"]
mod external;

/// Counts the bytes allocated on each thread: the measure of a load's work in the fuzz test.
struct Counting;

thread_local! {
    static ALLOCATED: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
}

// SAFETY: System's allocator, with a thread-local counter beside it.
unsafe impl std::alloc::GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
        let _ = ALLOCATED.try_with(|a| a.set(a.get() + layout.size() as u64));
        unsafe { std::alloc::System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: std::alloc::Layout) {
        unsafe { std::alloc::System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: std::alloc::Layout, size: usize) -> *mut u8 {
        let _ = ALLOCATED.try_with(|a| a.set(a.get() + size as u64));
        unsafe { std::alloc::System.realloc(ptr, layout, size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Standard base64 with padding (RFC 4648), written here so the test does not share the
/// loader's decoder.
fn base64(bytes: &[u8]) -> String {
    const ABC: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(ABC[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// A binary buffer assembled by hand: each push returns its (byteOffset, byteLength), 4-byte
/// aligned.
#[derive(Default)]
struct Bin(Vec<u8>);

impl Bin {
    fn push(&mut self, bytes: &[u8]) -> (usize, usize) {
        self.0.resize(self.0.len().div_ceil(4) * 4, 0);
        let at = self.0.len();
        self.0.extend_from_slice(bytes);
        (at, bytes.len())
    }
    fn f32s(&mut self, values: &[f32]) -> (usize, usize) {
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.push(&bytes)
    }
    fn u16s(&mut self, values: &[u16]) -> (usize, usize) {
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.push(&bytes)
    }
    fn data_uri(&self) -> String {
        format!("data:application/octet-stream;base64,{}", base64(&self.0))
    }
}

/// The unit right triangle (0,0,0), (1,0,0), (0,1,0), counter-clockwise seen from +z.
const TRIANGLE: [f32; 9] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];

/// A one-buffer glTF whose buffer holds `bin` as a data URI; `body` is the rest of the JSON
/// object (without the braces, `asset` and `buffers`).
fn gltf_json(bin: &Bin, body: &str) -> String {
    format!(
        r#"{{"asset": {{"version": "2.0"}},
            "buffers": [{{"byteLength": {}, "uri": "{}"}}],
            {body}}}"#,
        bin.0.len(),
        bin.data_uri()
    )
}

fn write(name: &str, bytes: &[u8]) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    fs::write(&path, bytes).unwrap();
    (dir, path)
}

fn meshes(scene: &Scene) -> Vec<&Mesh> {
    scene
        .objects
        .iter()
        .map(|o| match &o.shape {
            Shape::Mesh(m) => m,
            other => panic!("not a mesh: {other:?}"),
        })
        .collect()
}

fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
    (a - b).abs().max_element() <= tol
}

/// One mesh of the triangle (positions accessor 0), and `nodes` / `scenes` as given.
fn triangle_file(extra_accessors: &str, primitive_extra: &str, nodes: &str) -> String {
    let mut bin = Bin::default();
    let (off, len) = bin.f32s(&TRIANGLE);
    let normals = bin.f32s(&[
        FRAC_1_SQRT_2 as f32,
        FRAC_1_SQRT_2 as f32,
        0.0,
        FRAC_1_SQRT_2 as f32,
        FRAC_1_SQRT_2 as f32,
        0.0,
        FRAC_1_SQRT_2 as f32,
        FRAC_1_SQRT_2 as f32,
        0.0,
    ]);
    gltf_json(
        &bin,
        &format!(
            r#""bufferViews": [{{"buffer": 0, "byteOffset": {off}, "byteLength": {len}}},
                               {{"buffer": 0, "byteOffset": {}, "byteLength": {}}}],
               "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                               "min": [0, 0, 0], "max": [1, 1, 0]}},
                             {{"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC3"}}
                             {extra_accessors}],
               "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0 {primitive_extra}}}}}]}}],
               {nodes}"#,
            normals.0, normals.1
        ),
    )
}

#[test]
fn a_node_hierarchy_of_trs_and_matrix_places_vertices_where_composed_by_hand() {
    // Node 0: T(10, 0, 0) * Rz(90 degrees) * S(2); its child node 1: the column-major matrix of
    // T(0, 0, 5), holding the mesh. Node 2 (a second root) holds it untransformed.
    // By hand: p -> p + (0, 0, 5) -> 2 (x, y, z + 5) -> (-2y, 2x, 2z + 10) -> + (10, 0, 0).
    let s = FRAC_1_SQRT_2;
    let text = triangle_file(
        "",
        "",
        &format!(
            r#""nodes": [{{"translation": [10, 0, 0], "rotation": [0, 0, {s}, {s}],
                          "scale": [2, 2, 2], "children": [1]}},
                         {{"matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,5,1], "mesh": 0}},
                         {{"mesh": 0}}],
               "scenes": [{{"nodes": [0, 2]}}], "scene": 0"#
        ),
    );
    let (_d, path) = write("h.gltf", text.as_bytes());
    let scene = load_gltf_scene(&path).unwrap();
    // Two nodes draw mesh 0, so each is an instance of it: compared here as placed geometry.
    let m: Vec<Mesh> = scene.objects.iter().map(|o| placed(&o.shape)).collect();
    assert_eq!(m.len(), 2);
    let expected = [
        Vec3::new(10.0, 0.0, 10.0),
        Vec3::new(10.0, 2.0, 10.0),
        Vec3::new(8.0, 0.0, 10.0),
    ];
    for (got, want) in m[0].positions.iter().zip(expected) {
        // The quaternion's f32 components carry a rounding of 3e-8.
        assert!(close(*got, want, 1e-5), "{got} vs {want}");
    }
    assert_eq!(
        m[1].positions,
        TRIANGLE.chunks(3).map(Vec3::from_slice).collect::<Vec<_>>()
    );
    // The normals (no NORMAL attribute): computed, +z rotated about z stays +z.
    assert!(m[0].normals.iter().all(|n| close(*n, Vec3::Z, 1e-6)));
    assert_eq!(m[0].indices, vec![[0, 1, 2]]);

    // Composed in f64 and rounded once relative to the anchor: 2^24 + 0.25 is no f32, but
    // relative to an anchor at 2^24 it is exactly 0.25.
    let big = 16_777_216.0;
    let text = triangle_file(
        "",
        "",
        &format!(
            r#""nodes": [{{"translation": [{big}, 0, 0], "children": [1]}},
                         {{"scale": [0.25, 0.25, 0.25], "mesh": 0}}]"#
        ),
    );
    let (_d, path) = write("far.gltf", text.as_bytes());
    let anchor = Anchor::At(DVec3::new(big, 0.0, 0.0));
    let scene = load_gltf_scene_with(&path, anchor, None).unwrap();
    assert_eq!(meshes(&scene)[0].positions[1], Vec3::new(0.25, 0.0, 0.0));
    assert_eq!(scene.origin, DVec3::new(big, 0.0, 0.0));
}

#[test]
fn given_normals_follow_the_inverse_transpose() {
    // NORMAL (1, 1, 0) / sqrt 2 under S(2, 1, 1): the inverse transpose diag(1/2, 1, 1) gives
    // (1/2, 1, 0), normalised (1, 2, 0) / sqrt 5.
    let text = triangle_file(
        "",
        r#", "NORMAL": 1"#,
        r#""nodes": [{"scale": [2, 1, 1], "mesh": 0}]"#,
    );
    let (_d, path) = write("n.gltf", text.as_bytes());
    let scene = load_gltf_scene(&path).unwrap();
    let want = Vec3::new(1.0, 2.0, 0.0) / 5f32.sqrt();
    for n in &meshes(&scene)[0].normals {
        assert!(close(*n, want, 1e-6), "{n}");
    }
}

#[test]
fn a_negative_scale_reverses_the_winding_so_the_front_stays_in_front() {
    let text = triangle_file(
        "",
        r#", "NORMAL": 1"#,
        r#""nodes": [{"scale": [-1, 1, 1], "mesh": 0}]"#,
    );
    let (_d, path) = write("m.gltf", text.as_bytes());
    let scene = load_gltf_scene(&path).unwrap();
    let mesh = meshes(&scene)[0];
    assert_eq!(
        mesh.positions,
        vec![
            Vec3::ZERO,
            Vec3::new(-1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0)
        ]
    );
    // The first two corners swap: the third, GL's provoking vertex, stays third.
    assert_eq!(mesh.indices, vec![[1, 0, 2]]);
    // The mirrored triangle's face normal (b - a) x (c - a) in its new order is still +z.
    let [a, b, c] = mesh.indices[0].map(|i| mesh.positions[i as usize]);
    assert_eq!((b - a).cross(c - a), Vec3::Z);
    // NORMAL (1, 1, 0) / sqrt 2 mirrored in x: (-1, 1, 0) / sqrt 2.
    let want = Vec3::new(-1.0, 1.0, 0.0).normalize();
    assert!(mesh.normals.iter().all(|n| close(*n, want, 1e-6)));
}

#[test]
fn strips_and_fans_give_the_triangles_written_out_and_points_are_skipped() {
    // Five vertices, used unindexed as a strip and a fan, indexed (u16, with a repeated index)
    // as a strip, and as POINTS.
    let mut bin = Bin::default();
    let positions: Vec<f32> = (0..5)
        .flat_map(|i| [i as f32, (i % 2) as f32, 0.0])
        .collect();
    let p = bin.f32s(&positions);
    let idx = bin.u16s(&[0, 1, 2, 3, 3, 4]);
    let text = gltf_json(
        &bin,
        &format!(
            r#""bufferViews": [{{"buffer": 0, "byteOffset": {}, "byteLength": {}}},
                               {{"buffer": 0, "byteOffset": {}, "byteLength": {}}}],
               "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 5, "type": "VEC3",
                               "min": [0, 0, 0], "max": [4, 1, 0]}},
                             {{"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"}}],
               "meshes": [{{"primitives": [
                   {{"attributes": {{"POSITION": 0}}, "mode": 5}},
                   {{"attributes": {{"POSITION": 0}}, "mode": 6}},
                   {{"attributes": {{"POSITION": 0}}, "mode": 5, "indices": 1}},
                   {{"attributes": {{"POSITION": 0}}, "mode": 0}}]}}],
               "nodes": [{{"mesh": 0}}]"#,
            p.0, p.1, idx.0, idx.1
        ),
    );
    let (_d, path) = write("s.gltf", text.as_bytes());
    let scene = load_gltf_scene(&path).unwrap();
    let m = meshes(&scene);
    assert_eq!(m.len(), 3, "POINTS draws nothing");
    // Strip, in OpenGL's order (odd triangles swap their first two vertices).
    assert_eq!(m[0].indices, vec![[0, 1, 2], [2, 1, 3], [2, 3, 4]]);
    // Fan around vertex 0.
    assert_eq!(m[1].indices, vec![[0, 1, 2], [0, 2, 3], [0, 3, 4]]);
    // Indexed strip 0 1 2 3 3 4: triangles (0 1 2), (2 1 3), and two with a repeated index.
    assert_eq!(m[2].indices, vec![[0, 1, 2], [2, 1, 3]]);
    let warnings: Vec<String> = scene.warnings.iter().map(|w| w.to_string()).collect();
    assert!(
        warnings
            .iter()
            .any(|w| w.contains("meshes[0].primitives[3]: mode POINTS skipped")),
        "{warnings:?}"
    );
}

#[test]
fn a_camera_gives_eye_look_at_up_and_fov_and_a_name_chooses_one() {
    // Camera 0 at (1, 2, 3) turned 90 degrees about +y: its -z axis becomes -x. Camera 1
    // ("side"), under a parent translated by (0, 0, 10), looks down -z from (0, 0, 10).
    // Camera 2 is orthographic.
    let s = FRAC_1_SQRT_2;
    let text = triangle_file(
        "",
        "",
        &format!(
            r#""cameras": [{{"type": "perspective",
                            "perspective": {{"yfov": 0.5, "aspectRatio": 2, "znear": 0.1}}}},
                          {{"type": "perspective", "name": "side",
                            "perspective": {{"yfov": 1.0, "znear": 0.1}}}},
                          {{"type": "orthographic",
                            "orthographic": {{"xmag": 1, "ymag": 1, "znear": 0, "zfar": 1}}}}],
               "nodes": [{{"mesh": 0}},
                         {{"camera": 2}},
                         {{"camera": 0, "translation": [1, 2, 3], "rotation": [0, {s}, 0, {s}]}},
                         {{"translation": [0, 0, 10], "children": [4]}},
                         {{"camera": 1}}],
               "scenes": [{{"nodes": [0, 1, 2, 3]}}]"#
        ),
    );
    let (_d, path) = write("c.gltf", text.as_bytes());
    let scene = load_gltf_scene(&path).unwrap();
    let c = scene.camera;
    assert!(close(c.eye, Vec3::new(1.0, 2.0, 3.0), 1e-6));
    assert!(
        close(c.look_at, Vec3::new(0.0, 2.0, 3.0), 1e-6),
        "{}",
        c.look_at
    );
    assert!(close(c.up, Vec3::Y, 1e-6));
    assert_eq!(c.fov_y, 0.5f32.to_degrees());
    assert_eq!((scene.image.width, scene.image.height), (1024, 512));
    assert!(scene.warnings.iter().any(|w| w
        .message
        .contains("cameras[2]: an orthographic camera is not read")));
    // No lights: the headlight of the file's camera.
    assert!(scene.headlight);
    assert_eq!(scene.lights, vec![headlight(&c)]);

    let scene = load_gltf_scene_with(&path, Anchor::World, Some("side")).unwrap();
    let c = scene.camera;
    assert_eq!(
        (c.eye, c.look_at, c.up),
        (Vec3::new(0.0, 0.0, 10.0), Vec3::new(0.0, 0.0, 9.0), Vec3::Y)
    );
    assert_eq!(c.fov_y, 1.0f32.to_degrees());
    let err = load_gltf_scene_with(&path, Anchor::World, Some("nope")).unwrap_err();
    assert!(
        err.to_string()
            .contains("no perspective camera named \"nope\" (it has \"side\")"),
        "{err}"
    );

    // No camera: the automatic camera of a bare OBJ of the same triangle.
    let text = triangle_file("", "", r#""nodes": [{"mesh": 0}]"#);
    let (dir, path) = write("plain.gltf", text.as_bytes());
    let obj = dir.path().join("plain.obj");
    fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let (a, b) = (
        load_gltf_scene(&path).unwrap(),
        load_obj_scene(&obj).unwrap(),
    );
    assert_eq!(
        (a.camera, a.image, a.lights.clone()),
        (b.camera, b.image, b.lights.clone())
    );
}

#[test]
fn each_light_kind_maps_onto_gl_light_parameters() {
    // A point light at (0, 5, 0); a spot at (1, 2, 3) turned -90 degrees about x (its -z
    // axis becomes -y); a directional light unturned (shining down -z).
    let s = FRAC_1_SQRT_2;
    let text = triangle_file(
        "",
        "",
        &format!(
            r#""extensionsUsed": ["KHR_lights_punctual"],
               "extensions": {{"KHR_lights_punctual": {{"lights": [
                   {{"type": "point", "color": [1, 0.5, 0.25], "intensity": 2, "range": 10}},
                   {{"type": "spot", "intensity": 3,
                     "spot": {{"innerConeAngle": 0.2, "outerConeAngle": 0.6}}}},
                   {{"type": "directional", "color": [0.5, 0.5, 0.5]}}]}}}},
               "nodes": [{{"mesh": 0}},
                         {{"translation": [0, 5, 0],
                           "extensions": {{"KHR_lights_punctual": {{"light": 0}}}}}},
                         {{"translation": [1, 2, 3], "rotation": [-{s}, 0, 0, {s}],
                           "extensions": {{"KHR_lights_punctual": {{"light": 1}}}}}},
                         {{"extensions": {{"KHR_lights_punctual": {{"light": 2}}}}}}]"#
        ),
    );
    let (_d, path) = write("l.gltf", text.as_bytes());
    let scene = load_gltf_scene(&path).unwrap();
    assert!(!scene.headlight);
    let [point, spot, sun] = scene.lights[..] else {
        panic!("{:?}", scene.lights)
    };
    assert_eq!(point.position, Vec4::new(0.0, 5.0, 0.0, 1.0));
    assert_eq!(point.diffuse, Vec3::new(2.0, 1.0, 0.5));
    assert_eq!(point.specular, point.diffuse);
    assert_eq!(point.ambient, Vec3::ZERO);
    assert_eq!(point.attenuation, [0.0, 0.0, 1.0]);
    assert_eq!(point.spot_cutoff, 180.0);

    assert!(close(
        spot.position.truncate(),
        Vec3::new(1.0, 2.0, 3.0),
        1e-6
    ));
    assert_eq!(spot.position.w, 1.0);
    assert_eq!(spot.diffuse, Vec3::splat(3.0));
    assert!(
        close(spot.spot_direction, Vec3::NEG_Y, 1e-6),
        "{}",
        spot.spot_direction
    );
    assert!(
        (spot.spot_cutoff - 34.377_47).abs() < 1e-4,
        "{}",
        spot.spot_cutoff
    );
    // ln(1/2) / ln(cos 0.4) = -0.693147 / -0.082229 = 8.4294.
    assert!(
        (spot.spot_exponent - 8.4294).abs() < 1e-3,
        "{}",
        spot.spot_exponent
    );
    assert_eq!(spot.attenuation, [0.0, 0.0, 1.0]);

    assert_eq!(sun.position, Vec4::new(0.0, 0.0, 1.0, 0.0));
    assert_eq!(sun.diffuse, Vec3::splat(0.5));
    assert_eq!(sun.attenuation, [1.0, 0.0, 0.0]);
    assert!(scene
        .warnings
        .iter()
        .any(|w| w.message.contains("lights[0].range is ignored")));
}

/// A 2 x 2 PNG written by the image crate: top row red (alpha 0.2 * 255 = 51), green (alpha
/// 255); bottom row blue (alpha 77 = 0.302), white (alpha 255).
fn png_2x2() -> Vec<u8> {
    let img = image::RgbaImage::from_raw(
        2,
        2,
        vec![
            255, 0, 0, 51, 0, 255, 0, 255, 0, 0, 255, 77, 255, 255, 255, 255,
        ],
    )
    .unwrap();
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).unwrap();
    out.into_inner()
}

/// sRGB to linear (IEC 61966-2-1), as 16-bit, written here independently of the loader.
fn srgb16(c8: u8) -> u16 {
    let c = f64::from(c8) / 255.0;
    let l = if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    };
    (l * 65535.0).round() as u16
}

/// The primitive [`textured`] files draw: the triangle with its texture coordinates and
/// material 0.
const TEXTURED: &str = r#"{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "material": 0}"#;

/// The triangle with texture coordinates (0, 0), (1, 0), (0, 1) (glTF's, v down), the 2 x 2
/// PNG as image 0, `materials` (the JSON array's contents) and the mesh's `primitives`.
fn textured(materials: &str, extra: &str) -> String {
    textured_with(materials, extra, TEXTURED)
}

fn textured_with(materials: &str, extra: &str, primitives: &str) -> String {
    let mut bin = Bin::default();
    let p = bin.f32s(&TRIANGLE);
    let uv = bin.f32s(&[0.0, 0.0, 1.0, 0.0, 0.0, 1.0]);
    gltf_json(
        &bin,
        &format!(
            r#""bufferViews": [{{"buffer": 0, "byteOffset": {}, "byteLength": {}}},
                               {{"buffer": 0, "byteOffset": {}, "byteLength": {}}}],
               "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                               "min": [0, 0, 0], "max": [1, 1, 0]}},
                             {{"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"}}],
               "images": [{{"uri": "data:image/png;base64,{}"}}],
               "meshes": [{{"primitives": [{primitives}]}}],
               "materials": [{materials}],
               "nodes": [{{"mesh": 0}}]
               {extra}"#,
            p.0,
            p.1,
            uv.0,
            uv.1,
            base64(&png_2x2())
        ),
    )
}

#[test]
fn a_material_maps_onto_gl_by_the_stated_formulas() {
    let text = textured_with(
        r#"{"name": "m", "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.4, 0.2, 1],
              "metallicFactor": 0.25, "roughnessFactor": 0.5},
            "emissiveFactor": [0.1, 0.2, 0.3]},
           {"alphaMode": "BLEND", "pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 0.5],
              "metallicFactor": 0, "roughnessFactor": 0}},
           {"pbrMetallicRoughness": {"baseColorFactor": [1, 0.5, 1, 1], "metallicFactor": 0,
              "roughnessFactor": 1},
            "extensions": {"KHR_materials_transmission": {"transmissionFactor": 0.5},
                           "KHR_materials_ior": {"ior": 1.33}}}"#,
        r#", "extensionsUsed": ["KHR_materials_transmission", "KHR_materials_ior"]"#,
        r#"{"attributes": {"POSITION": 0}, "material": 0},
           {"attributes": {"POSITION": 0}, "material": 1},
           {"attributes": {"POSITION": 0}, "material": 2}"#,
    );
    let (_d, path) = write("mat.gltf", text.as_bytes());
    let scene = load_gltf_scene(&path).unwrap();
    let m = &scene.materials;
    assert_eq!(m.len(), 3);
    let b = Vec3::new(0.8, 0.4, 0.2);
    // m = 0.25, r = 0.5: diffuse b (1 - m), ambient b (m + (1 - m)), specular 0.04 (1 - m) +
    // b m, shininess 2 / (r^2)^2 - 2 = 30.
    assert_eq!(m[0].name, "m");
    assert!(close(m[0].diffuse, b * 0.75, 1e-6));
    assert!(close(m[0].ambient, b, 1e-6));
    assert!(close(m[0].specular, Vec3::splat(0.03) + b * 0.25, 1e-6));
    assert!((m[0].shininess - 30.0).abs() < 1e-4);
    assert!(close(m[0].emission, Vec3::new(0.1, 0.2, 0.3), 1e-6));
    assert_eq!((m[0].transparency, m[0].ior), (Vec3::ZERO, 1.0));
    // BLEND, alpha 0.5, white dielectric, roughness 0 (shininess 128): everything lit scaled
    // by the alpha, half passes straight through, no bending.
    assert!(close(m[1].diffuse, Vec3::splat(0.5), 1e-6));
    assert!(close(m[1].ambient, Vec3::splat(0.5), 1e-6));
    assert!(close(m[1].specular, Vec3::splat(0.02), 1e-6));
    assert_eq!(m[1].shininess, 128.0);
    assert!(close(m[1].transparency, Vec3::splat(0.5), 1e-6));
    assert_eq!(m[1].ior, 1.0);
    // Transmission 0.5 of b = (1, 0.5, 1), roughness 1 (shininess 0, clamped to 1).
    let b = Vec3::new(1.0, 0.5, 1.0);
    assert!(close(m[2].diffuse, b * 0.5, 1e-6));
    assert!(close(m[2].ambient, b * 0.5, 1e-6));
    assert!(close(m[2].transparency, b * 0.5, 1e-6));
    assert_eq!(m[2].shininess, 1.0);
    assert_eq!(m[2].ior, 1.33);
}

#[test]
fn a_data_uri_base_colour_texture_decodes_to_its_texels_from_srgb_bottom_row_first() {
    let text = textured(
        r#"{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}"#,
        r#", "textures": [{"source": 0}]"#,
    );
    let (_d, path) = write("t.gltf", text.as_bytes());
    let scene = load_gltf_scene(&path).unwrap();
    let map = scene.materials[0].maps.diffuse.expect("a diffuse map");
    assert_eq!((map.offset, map.scale), (Vec2::ZERO, Vec2::ONE));
    assert_eq!((map.filter, map.wrap), (Filter::Mipmap, Wrap::Repeat));
    let texture = &scene.textures[map.texture.0 as usize];
    assert!(texture.srgb);
    let level = &texture.levels[0];
    assert_eq!((level.width, level.height), (2, 2));
    // Row 0 is the image's bottom row (blue, white); RGB through sRGB's curve, alpha linear.
    let (o, f) = (srgb16(0), srgb16(255));
    let a = |c8: u16| c8 * 257;
    assert_eq!(
        level.texels,
        vec![
            [o, o, f, a(77)],
            [f, f, f, a(255)],
            [f, o, o, a(51)],
            [o, f, o, a(255)],
        ]
    );
    // glTF's (u, v) = (0, 1) is the image's bottom-left: whitted's (0, 0) after v -> 1 - v.
    let mesh = meshes(&scene)[0];
    assert_eq!(
        mesh.uvs,
        vec![
            Vec2::new(0.0, 1.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(0.0, 0.0)
        ]
    );
    // OPAQUE: no cutout even though the texture has alpha.
    assert!(scene.materials[0].maps.alpha.is_none());
}

#[test]
fn sampler_transform_and_mask_map_as_gl_reads_them() {
    let text = textured(
        r#"{"alphaMode": "MASK", "alphaCutoff": 0.25,
            "pbrMetallicRoughness": {"baseColorTexture": {"index": 0,
              "extensions": {"KHR_texture_transform": {"offset": [0.5, 0.25],
                                                       "scale": [2, 3], "rotation": 0.1}}}}}"#,
        r#", "textures": [{"source": 0, "sampler": 0}],
            "samplers": [{"magFilter": 9728, "minFilter": 9728, "wrapS": 33071, "wrapT": 33648}],
            "extensionsUsed": ["KHR_texture_transform"]"#,
    );
    let (_d, path) = write("mask.gltf", text.as_bytes());
    let scene = load_gltf_scene(&path).unwrap();
    let maps = scene.materials[0].maps;
    let map = maps.diffuse.unwrap();
    assert_eq!((map.filter, map.wrap), (Filter::Nearest, Wrap::ClampToEdge));
    // glTF: u' = 0.5 + 2u, v' = 0.25 + 3v; whitted's t = 1 - v: t' = 1 - v' = 3t - 2.25.
    assert_eq!(
        (map.scale, map.offset),
        (Vec2::new(2.0, 3.0), Vec2::new(0.5, -2.25))
    );
    let warnings: Vec<&str> = scene.warnings.iter().map(|w| w.message.as_str()).collect();
    for expected in [
        "KHR_texture_transform.rotation is not supported",
        "samplers[0]: MIRRORED_REPEAT is read as REPEAT",
        "samplers[0]: wrapS and wrapT differ",
    ] {
        assert!(
            warnings.iter().any(|w| w.contains(expected)),
            "{expected}: {warnings:?}"
        );
    }
    // MASK at 0.25: the cutout's alpha is the texture's times 0.5 / 0.25, so GL's test at 0.5
    // keeps glTF's alpha >= 0.25: 51 (0.2) is cut, 77 (0.302) kept.
    let cut = maps.alpha.expect("a cutout");
    assert_eq!(
        (cut.scale, cut.offset, cut.filter),
        (map.scale, map.offset, map.filter)
    );
    let alpha: Vec<u16> = scene.textures[cut.texture.0 as usize].levels[0]
        .texels
        .iter()
        .map(|t| t[3])
        .collect();
    assert_eq!(alpha, vec![77 * 257 * 2, 65535, 51 * 257 * 2, 65535]);
    assert!(alpha[2] < 32768 && alpha[0] >= 32768);
}

#[test]
fn a_glb_reads_its_binary_chunk_and_an_image_from_a_buffer_view() {
    let mut bin = Bin::default();
    let p = bin.f32s(&TRIANGLE);
    let png = png_2x2();
    let img = bin.push(&png);
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "buffers": [{{"byteLength": {}}}],
            "bufferViews": [{{"buffer": 0, "byteOffset": {}, "byteLength": {}}},
                            {{"buffer": 0, "byteOffset": {}, "byteLength": {}}}],
            "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                            "min": [0, 0, 0], "max": [1, 1, 0]}}],
            "images": [{{"bufferView": 1, "mimeType": "image/png"}}],
            "textures": [{{"source": 0}}],
            "materials": [{{"pbrMetallicRoughness": {{"baseColorTexture": {{"index": 0}}}}}}],
            "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}, "material": 0}}]}}],
            "nodes": [{{"mesh": 0, "translation": [0, 0, -2]}}]}}"#,
        bin.0.len(),
        p.0,
        p.1,
        img.0,
        img.1
    );
    let (_d, path) = write("b.glb", &glb(&json, &bin.0));
    let scene = load_gltf_scene(&path).unwrap();
    let mesh = meshes(&scene)[0];
    assert_eq!(mesh.positions[1], Vec3::new(1.0, 0.0, -2.0));
    let map = scene.materials[0].maps.diffuse.unwrap();
    let texture = &scene.textures[map.texture.0 as usize];
    assert_eq!(texture.levels[0].texels[2], [65535, 0, 0, 51 * 257]);
    assert!(texture.file.to_string_lossy().ends_with("b.glb#image 0"));
    // No TEXCOORD_0: reads (0, 0), said once.
    assert!(mesh.uvs.is_empty());
    assert!(scene
        .warnings
        .iter()
        .any(|w| w.message.contains("no TEXCOORD_0")));
}

#[test]
fn vertex_colours_and_external_files_are_read() {
    // COLOR_0 as normalised u8 VEC4 in an external .bin beside the file, times the base
    // colour factor; the PNG an external file too.
    let dir = tempfile::tempdir().unwrap();
    let mut bin = Bin::default();
    let p = bin.f32s(&TRIANGLE);
    let c = bin.push(&[255, 0, 0, 9, 0, 255, 0, 9, 51, 102, 255, 9]);
    fs::write(dir.path().join("my data.bin"), &bin.0).unwrap();
    fs::write(dir.path().join("tex.png"), png_2x2()).unwrap();
    let text = format!(
        r#"{{"asset": {{"version": "2.0"}},
            "buffers": [{{"byteLength": {}, "uri": "my%20data.bin"}}],
            "bufferViews": [{{"buffer": 0, "byteOffset": {}, "byteLength": {}}},
                            {{"buffer": 0, "byteOffset": {}, "byteLength": {}}}],
            "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                            "min": [0, 0, 0], "max": [1, 1, 0]}},
                          {{"bufferView": 1, "componentType": 5121, "normalized": true,
                            "count": 3, "type": "VEC4"}}],
            "images": [{{"uri": "tex.png"}}], "textures": [{{"source": 0}}],
            "materials": [{{"pbrMetallicRoughness": {{"baseColorFactor": [0.5, 1, 1, 1],
                            "metallicFactor": 0, "baseColorTexture": {{"index": 0}}}}}}],
            "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0, "COLOR_0": 1}},
                                          "material": 0}}]}}],
            "nodes": [{{"mesh": 0}}]}}"#,
        bin.0.len(),
        p.0,
        p.1,
        c.0,
        c.1
    );
    let path = dir.path().join("v.gltf");
    fs::write(&path, text).unwrap();
    let scene = load_gltf_scene(&path).unwrap();
    let mesh = meshes(&scene)[0];
    assert_eq!(
        mesh.colors,
        vec![
            Vec3::new(0.5, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.1, 0.4, 1.0)
        ]
    );
    assert_eq!(
        scene.materials[0].color_material,
        ColorMaterial::AmbientAndDiffuse
    );
    let map = scene.materials[0].maps.diffuse.unwrap();
    assert_eq!(
        scene.textures[map.texture.0 as usize].file,
        dir.path().join("tex.png")
    );
}

#[test]
fn a_toml_scene_takes_the_meshes_and_materials_of_a_gltf_and_its_own_camera_and_lights() {
    let dir = tempfile::tempdir().unwrap();
    let text = textured(
        r#"{"name": "shiny", "pbrMetallicRoughness": {"metallicFactor": 0}}"#,
        r#", "cameras": [{"type": "perspective", "perspective": {"yfov": 1, "znear": 0.1}}],
            "nodes": [{"mesh": 0}, {"camera": 0, "translation": [0, 0, 50]}]"#,
    )
    .replace(r#""nodes": [{"mesh": 0}]"#, r#""unused": 0"#);
    fs::write(dir.path().join("m.gltf"), text).unwrap();
    let toml = "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n\
                [[lights]]\nposition = [1, 2, 3, 0]\n\
                [[objects]]\nmesh = \"m.gltf\"\ntranslate = [1, 0, 0]\n";
    let scene = parse_toml(toml, &dir.path().join("s.toml")).unwrap();
    assert_eq!(scene.camera.eye, Vec3::new(0.0, 0.0, 5.0));
    assert_eq!(scene.lights.len(), 1);
    assert_eq!(scene.materials[0].name, "shiny");
    assert_eq!(meshes(&scene)[0].positions[1], Vec3::new(2.0, 0.0, 0.0));
}

/// A valid file to break: the triangle, indexed, with a u16 index buffer.
fn breakable() -> (String, Bin) {
    let mut bin = Bin::default();
    bin.f32s(&TRIANGLE);
    bin.u16s(&[0, 1, 2, 0]);
    let json = r#"{"asset": {"version": "2.0"},
        "buffers": [{"byteLength": 44, "uri": "URI"}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36},
                        {"buffer": 0, "byteOffset": 36, "byteLength": 8}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                       "min": [0, 0, 0], "max": [1, 1, 0]},
                      {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "nodes": [{"mesh": 0}]}"#;
    (json.to_string(), bin)
}

#[test]
fn malformed_files_are_errors_naming_the_file_and_the_json_path() {
    let (good, bin) = breakable();
    let uri = bin.data_uri();
    let mut nan = bin.0.clone();
    nan[12..16].copy_from_slice(&f32::NAN.to_le_bytes());
    let mut high = bin.0.clone();
    high[38..40].copy_from_slice(&7u16.to_le_bytes());
    let with = |from: &str, to: &str| {
        assert!(good.contains(from), "{from}");
        good.replace(from, to).replace("URI", &uri)
    };
    let data = |bytes: &[u8]| {
        good.replace(
            "URI",
            &format!("data:application/octet-stream;base64,{}", base64(bytes)),
        )
    };
    // (what, file text, key, a piece of the message)
    let cases: Vec<(&str, String, &str, &str)> = vec![
        ("POSITION names no accessor", with(r#""POSITION": 0"#, r#""POSITION": 9"#),
         "meshes[0].primitives[0].attributes.POSITION", "accessor 9 does not exist"),
        ("an index out of range", data(&high),
         "meshes[0].primitives[0].indices", "index 7 out of range (3 vertices)"),
        ("a NaN position", data(&nan),
         "meshes[0].primitives[0].attributes.POSITION", "vertex 1 is not finite"),
        ("an accessor past its view", with(r#""count": 3, "type": "VEC3""#, r#""count": 4, "type": "VEC3""#),
         "accessors[0]", "run past the end of buffer view 0"),
        ("a view past its buffer", with(r#""byteOffset": 36, "byteLength": 8"#, r#""byteOffset": 40, "byteLength": 8"#),
         "bufferViews[1]", "run past the end of buffer 0"),
        ("a buffer shorter than its byteLength", with(r#""byteLength": 44,"#, r#""byteLength": 48,"#),
         "buffers[0]", "holds 44 bytes, byteLength says 48"),
        ("a huge count without a view", with(r#"{"bufferView": 1, "componentType": 5123, "count": 3"#,
             r#"{"componentType": 5123, "count": 1000000000000, "sparse": {"count": 0,
                 "indices": {"bufferView": 1, "componentType": 5123}, "values": {"bufferView": 1}}"#),
         "meshes[0].primitives[0].indices", "elements: at most"),
        ("a large count without a view", with(r#"{"bufferView": 1, "componentType": 5123, "count": 3"#,
             r#"{"componentType": 5123, "count": 5000, "sparse": {"count": 1,
                 "indices": {"bufferView": 1, "componentType": 5123}, "values": {"bufferView": 1}}"#),
         "accessors[1]", "5000 elements without a bufferView: at most 1024"),
        ("a cycle", with(r#""nodes": [{"mesh": 0}]"#, r#""nodes": [{"mesh": 0, "children": [1]}, {"children": [0]}], "scenes": [{"nodes": [0]}]"#),
         "nodes[0]", "reached twice"),
        ("a node with two parents", with(r#""nodes": [{"mesh": 0}]"#,
             r#""nodes": [{"children": [2]}, {"children": [2]}, {"mesh": 0}], "scenes": [{"nodes": [0, 1]}]"#),
         "nodes[2]", "reached twice"),
        ("a missing child", with(r#""nodes": [{"mesh": 0}]"#, r#""nodes": [{"mesh": 0, "children": [5]}]"#),
         "nodes[0].children[0]", "index out of range"),
        ("a required extension", with(r#""asset""#, r#""extensionsRequired": ["KHR_draco_mesh_compression"], "asset""#),
         "extensionsRequired[0]", "a required extension whitted does not read \"KHR_draco_mesh_compression\""),
        ("an unknown mode", with(r#""indices": 1"#, r#""indices": 1, "mode": 9"#),
         "meshes[0].primitives[0].mode", "invalid value"),
        ("bad base64", good.replace("URI", "data:application/octet-stream;base64,@@@@"),
         "buffers[0].uri", "malformed base64"),
        ("a missing external buffer", good.replace("URI", "nope.bin"),
         "buffers[0].uri", "cannot read"),
        ("an http buffer", good.replace("URI", "http://example.com/a.bin"),
         "buffers[0].uri", "a http: URI: only data: URIs and relative file paths are read"),
        ("a float index buffer", with(r#""componentType": 5123, "count": 3, "type": "SCALAR""#,
             r#""componentType": 5126, "count": 1, "type": "SCALAR""#),
         "meshes[0].primitives[0].indices", "indices must be unsigned integer scalars"),
        ("a non-unit quaternion of zero length", with(r#""nodes": [{"mesh": 0}]"#, r#""nodes": [{"mesh": 0, "rotation": [0, 0, 0, 0]}]"#),
         "nodes[0].rotation", "not a rotation quaternion"),
        ("a camera's yfov", with(r#""nodes": [{"mesh": 0}]"#,
             r#""nodes": [{"mesh": 0}, {"camera": 0}], "cameras": [{"type": "perspective", "perspective": {"yfov": 4, "znear": 1}}]"#),
         "cameras[0].perspective.yfov", "must be in (0, pi) radians, got 4"),
        ("a spot's outer angle", with(r#""nodes": [{"mesh": 0}]"#,
             r#""nodes": [{"mesh": 0}, {"extensions": {"KHR_lights_punctual": {"light": 0}}}],
                "extensions": {"KHR_lights_punctual": {"lights": [{"type": "spot", "spot": {"outerConeAngle": 2}}]}}"#),
         "extensions.KHR_lights_punctual.lights[0].spot.outerConeAngle", "must be in (0, pi/2], got 2"),
        ("a base colour factor", with(r#""indices": 1"#, r#""indices": 1, "material": 0"#).replace(
             r#""asset""#, r#""materials": [{"pbrMetallicRoughness": {"baseColorFactor": [2, 0, 0, 1]}}], "asset""#),
         "materials[0].pbrMetallicRoughness.baseColorFactor", "each must be in [0, 1]"),
        ("only points", with(r#""indices": 1"#, r#""indices": 1, "mode": 0"#),
         "", "the glTF scene has no triangles"),
    ];
    for (what, text, key, message) in cases {
        let (_d, path) = write("bad.gltf", text.as_bytes());
        let err = load_gltf_scene(&path).expect_err(what);
        let shown = err.to_string();
        assert_eq!(err.file, path, "{what}");
        assert_eq!(err.key.as_deref().unwrap_or(""), key, "{what}: {shown}");
        assert!(err.message.contains(message), "{what}: {shown}");
        assert_eq!(shown.lines().count(), 1, "{what}");
    }
    // Malformed JSON names its line.
    let (_d, path) = write(
        "bad.gltf",
        b"{\"asset\": {\"version\": \"2.0\"},\n\"nodes\": [}\n",
    );
    let err = load_gltf_scene(&path).unwrap_err();
    assert_eq!(err.line, Some(2), "{err}");
    assert!(err.message.starts_with("malformed glTF JSON"), "{err}");
}

#[test]
fn malformed_glb_containers_are_errors() {
    let (json, bin) = breakable();
    let json = json.replace(r#", "uri": "URI""#, "");
    let good = glb(&json, &bin.0);
    assert!(load_gltf_scene(&write("ok.glb", &good).1).is_ok());
    let mut version = good.clone();
    version[4] = 1;
    let mut long = good.clone();
    long[8..12].copy_from_slice(&u32::MAX.to_le_bytes());
    let mut tiny = good.clone();
    tiny[8..12].copy_from_slice(&4u32.to_le_bytes());
    let mut chunk = good.clone();
    chunk[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
    let no_bin = glb(&json, &[]);
    let no_bin = no_bin[..no_bin.len() - 8].to_vec();
    let mut no_bin = no_bin;
    let n = no_bin.len() as u32;
    no_bin[8..12].copy_from_slice(&n.to_le_bytes());
    for (what, bytes, message) in [
        ("version 1", version, "GLB version 1"),
        (
            "a length past the end",
            long,
            "the GLB header gives a length of",
        ),
        (
            "a length below the header",
            tiny,
            "the GLB header gives a length of 4",
        ),
        ("a chunk past the end", chunk, "runs past the end"),
        (
            "the header only",
            good[..10].to_vec(),
            "the header needs 12",
        ),
        (
            "no BIN chunk",
            no_bin,
            "no uri, and the file has no GLB binary chunk",
        ),
    ] {
        let (_d, path) = write("bad.glb", &bytes);
        let err = load_gltf_scene(&path).expect_err(what);
        assert!(err.to_string().contains(message), "{what}: {err}");
    }
}

/// An OBJ's positions, texture coordinates and faces of (position, coordinate) corners.
type ObjUv = (Vec<DVec3>, Vec<[f64; 2]>, Vec<[(usize, usize); 3]>);

/// The `v`, `vt` and `f v/vt` lines of an OBJ, read by hand.
fn read_obj_uv(text: &str) -> ObjUv {
    let (mut v, mut vt, mut f) = (Vec::new(), Vec::new(), Vec::new());
    for line in text.lines() {
        let w: Vec<&str> = line.split_whitespace().collect();
        match w.first() {
            Some(&"v") => v.push(DVec3::new(
                w[1].parse().unwrap(),
                w[2].parse().unwrap(),
                w[3].parse().unwrap(),
            )),
            Some(&"vt") => vt.push([w[1].parse().unwrap(), w[2].parse().unwrap()]),
            Some(&"f") => {
                let c = |s: &str| {
                    let mut it = s.split('/').map(|x| x.parse::<usize>().unwrap() - 1);
                    (it.next().unwrap(), it.next().unwrap())
                };
                f.push([c(w[1]), c(w[2]), c(w[3])]);
            }
            _ => {}
        }
    }
    (v, vt, f)
}

fn spot_dir(test: &str) -> Option<PathBuf> {
    external::external("models/spot", test)
}

#[test]
fn spot_glb_has_the_obj_geometry_its_texture_coordinates_and_the_png() {
    let Some(dir) = spot_dir("spot_glb_has_the_obj_geometry_its_texture_coordinates_and_the_png")
    else {
        return;
    };
    let scene = load_gltf_scene(&dir.join("spot.glb")).unwrap();
    let m = meshes(&scene);
    assert_eq!(m.len(), 1);
    let mesh = m[0];
    assert_eq!(mesh.indices.len(), 5856);
    assert_eq!(mesh.positions.len(), 3225);
    // Each GLB triangle is the OBJ face of the same number: same corner positions, and
    // whitted's (u, 1 - v) of the GLB equal to the OBJ's vt (whose v points up the image).
    let text = fs::read_to_string(dir.join("spot_triangulated.obj")).unwrap();
    let (v, vt, faces) = read_obj_uv(&text);
    assert_eq!(faces.len(), 5856);
    let mut worst = (0.0f64, 0.0f64);
    for (tri, face) in mesh.indices.iter().zip(&faces) {
        for (&i, &(pv, pt)) in tri.iter().zip(face) {
            let p = mesh.positions[i as usize].as_dvec3();
            let uv = mesh.uvs[i as usize].as_dvec2();
            worst.0 = worst.0.max((p - v[pv]).abs().max_element());
            worst.1 = worst
                .1
                .max((uv - glam::DVec2::from(vt[pt])).abs().max_element());
        }
    }
    assert!(
        worst.0 < 1e-6 && worst.1 < 1e-6,
        "positions {} uvs {}",
        worst.0,
        worst.1
    );
    // The embedded image is spot_texture.png, texel for texel, decoded from sRGB.
    let map = scene.materials[0]
        .maps
        .diffuse
        .expect("the base colour texture");
    let embedded = &scene.textures[map.texture.0 as usize];
    let file = texture::load_texture(&dir.join("spot_texture.png"), true).unwrap();
    assert_eq!(
        (embedded.levels[0].width, embedded.levels[0].height),
        (1024, 1024)
    );
    assert!(
        embedded.levels[0].texels == file.levels[0].texels,
        "the texels differ"
    );
}

#[test]
fn a_path_with_no_gltf_is_an_error_and_load_picks_gltf_by_extension() {
    let text = triangle_file("", "", r#""nodes": [{"mesh": 0}]"#);
    let (dir, path) = write("a.GLTF", text.as_bytes());
    assert_eq!(meshes(&load(&path).unwrap()).len(), 1);
    let missing = dir.path().join("none.glb");
    let err = load(&missing).unwrap_err();
    assert!(err.to_string().contains("cannot read glTF file"), "{err}");
}

/// xorshift64*, for the mutations below: the same inputs on every run.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// `seed` with a few mutations: bytes changed, runs deleted or repeated, a number made huge,
/// negative, fractional or not a number, the end cut off.
fn mutate(seed: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut out = seed.to_vec();
    for _ in 0..1 + rng.below(3) {
        if out.is_empty() {
            break;
        }
        let at = rng.below(out.len());
        match rng.below(5) {
            0 => out[at] = rng.next() as u8,
            1 => {
                let end = (at + 1 + rng.below(16)).min(out.len());
                out.drain(at..end);
            }
            2 => {
                let end = (at + 1 + rng.below(16)).min(out.len());
                let run = out[at..end].to_vec();
                out.splice(at..at, run);
            }
            3 => {
                // A number token replaced.
                if let Some(start) = (at..out.len()).find(|&i| out[i].is_ascii_digit()) {
                    let end = (start..out.len())
                        .find(|&i| !out[i].is_ascii_digit())
                        .unwrap_or(out.len());
                    let with = ["4294967295", "-1", "0", "1e39", "99999999999", "0.5", "3"];
                    let w = with[rng.below(with.len())].as_bytes().to_vec();
                    out.splice(start..end, w);
                }
            }
            _ => out.truncate(at),
        }
    }
    out
}

#[test]
fn mutated_files_are_loaded_or_refused_in_one_line_and_never_panic() {
    let (json, bin) = breakable();
    let seeds: Vec<(&str, Vec<u8>)> = vec![
        ("f.gltf", json.replace("URI", &bin.data_uri()).into_bytes()),
        ("f.glb", glb(&json.replace(r#", "uri": "URI""#, ""), &bin.0)),
        (
            "f.gltf",
            textured(
                r#"{"alphaMode": "MASK", "alphaCutoff": 0.3,
                    "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}"#,
                r#", "textures": [{"source": 0, "sampler": 0}],
                    "samplers": [{"minFilter": 9987, "wrapS": 33648}]"#,
            )
            .into_bytes(),
        ),
    ];
    let dir = tempfile::tempdir().unwrap();
    let mut rng = Rng(0x6C7F_0001_2345_6789);
    let (mut loaded, mut refused) = (0, 0);
    // Writing each input to a file is most of the time this takes: 900 inputs.
    for n in 0..900 {
        let (name, seed) = &seeds[n % seeds.len()];
        let bytes = mutate(seed, &mut rng);
        let path = dir.path().join(name);
        fs::write(&path, &bytes).unwrap();
        let before = ALLOCATED.with(|a| a.get());
        let result = std::panic::catch_unwind(|| load_gltf_scene(&path));
        let bytes_allocated = ALLOCATED.with(|a| a.get()) - before;
        // A load allocates at most a fixed amount plus a fixed amount per byte of input (the
        // PNG decoder's buffers are most of the fixed part).
        let bound = (1 << 20) + 256 * bytes.len() as u64;
        assert!(
            bytes_allocated <= bound,
            "input {n}: {bytes_allocated} bytes allocated for {} bytes: {}",
            bytes.len(),
            String::from_utf8_lossy(&bytes)
        );
        match result {
            Err(_) => panic!("panicked on input {n}: {}", String::from_utf8_lossy(&bytes)),
            Ok(Ok(scene)) => {
                loaded += 1;
                scene
                    .validate()
                    .unwrap_or_else(|e| panic!("input {n}: an invalid scene: {e}"));
            }
            Ok(Err(e)) => {
                refused += 1;
                let text = e.to_string();
                assert_eq!(text.lines().count(), 1, "input {n}: {text}");
                assert!(
                    text.starts_with(&path.display().to_string()),
                    "input {n}: {text}"
                );
            }
        }
    }
    // Both outcomes happen: the mutations neither all break the files nor leave them all whole.
    assert!(
        loaded > 30 && refused > 30,
        "{loaded} loaded, {refused} refused"
    );
}
