//! Instancing: a mesh file several TOML objects name, or a glTF mesh several nodes draw, is
//! read once and placed by one f32 transform per placement ([`Shape::Instance`]); a file named
//! once stays baked. Every placement is checked against an independent f64 computation from
//! the file's own numbers (the bound is stated at [`assert_placed`]), sharing by pointer, and
//! the materials by count.

mod common;
use common::glb;

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{DMat3, DMat4, DVec3, Vec3};
use whitted_scene::toml_format::parse_toml_with;
use whitted_scene::*;

fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let path = dir.join(name);
    fs::write(&path, bytes).unwrap();
    path
}

/// An OBJ's `v` lines read in f64, as the test's reference reads them.
fn obj_vertices(text: &str) -> Vec<DVec3> {
    text.lines()
        .filter_map(|l| l.strip_prefix("v "))
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|w| w.parse().unwrap()).collect();
            DVec3::new(v[0], v[1], v[2])
        })
        .collect()
}

/// The file's point of each vertex of `mesh`, read from a triangle-only OBJ `text`: the
/// reader renumbers vertices in the order faces first use them, but keeps the faces and
/// their corners in order, so face k's corner c is the file's.
fn obj_points_of(mesh: &Mesh, text: &str) -> Vec<DVec3> {
    let file = obj_vertices(text);
    let faces: Vec<[usize; 3]> = text
        .lines()
        .filter_map(|l| l.strip_prefix("f "))
        .map(|l| {
            let v: Vec<usize> = l.split_whitespace().map(|w| w.parse().unwrap()).collect();
            [v[0] - 1, v[1] - 1, v[2] - 1]
        })
        .collect();
    assert_eq!(faces.len(), mesh.indices.len());
    let mut points = vec![None; mesh.positions.len()];
    for (tri, face) in mesh.indices.iter().zip(&faces) {
        for c in 0..3 {
            let p = file[face[c]];
            let slot = points[tri[c] as usize].get_or_insert(p);
            assert_eq!(*slot, p, "one mesh vertex, two file vertices");
        }
    }
    points
        .into_iter()
        .map(|p| p.expect("every vertex used"))
        .collect()
}

/// `T * Rz * Ry * Rx * S` written out from the TOML keys, in f64, independently of
/// [`Transform`]: rotations by their textbook matrices.
fn toml_matrix(translate: [f64; 3], rotate_deg: [f64; 3], scale: [f64; 3]) -> DMat4 {
    let [rx, ry, rz] = rotate_deg.map(f64::to_radians);
    let rot_x = DMat3::from_cols_array(&[
        1.0,
        0.0,
        0.0,
        0.0,
        rx.cos(),
        rx.sin(),
        0.0,
        -rx.sin(),
        rx.cos(),
    ]);
    let rot_y = DMat3::from_cols_array(&[
        ry.cos(),
        0.0,
        -ry.sin(),
        0.0,
        1.0,
        0.0,
        ry.sin(),
        0.0,
        ry.cos(),
    ]);
    let rot_z = DMat3::from_cols_array(&[
        rz.cos(),
        rz.sin(),
        0.0,
        -rz.sin(),
        rz.cos(),
        0.0,
        0.0,
        0.0,
        1.0,
    ]);
    let linear = rot_z * rot_y * rot_x * DMat3::from_diagonal(DVec3::from(scale));
    let mut m = DMat4::from_mat3(linear);
    m.w_axis = DVec3::from(translate).extend(1.0);
    m
}

/// Asserts that `instance` places each vertex, whose file point (f64, as written) is
/// `file[i]`, where `m * p - origin`, computed in f64 and rounded to f32 once, lies.
///
/// Bound, per component `i`: the f32 transform rounds `m`'s entries and the translation
/// (relative error 2^-24 each), the mesh holds `p` rounded to f32 (2^-24), and the f32
/// evaluation `A p + t` takes three products and three sums (at most about 3 * 2^-23 of the
/// magnitudes summed), and the reference itself is rounded once (2^-24): at most
/// `6 * f32::EPSILON * S_i`, with `S_i = sum_j |m_ij| |p_j| + |t_i - origin_i|` the sum of the
/// magnitudes the component is made of. Plus `slack * sum_j |p_j|` where the loader's matrix
/// itself is known only to `slack` per entry (a glTF quaternion's f32 components: 1e-7; a
/// TOML rotation's f64 sines and cosines: 1e-15).
fn assert_placed(instance: &Instance, file: &[DVec3], m: &DMat4, origin: DVec3, slack: f64) {
    assert_eq!(instance.mesh.positions.len(), file.len());
    let linear = DMat3::from_mat4(*m);
    let t = m.w_axis.truncate() - origin;
    let rows = linear.transpose();
    for (&stored, &p) in instance.mesh.positions.iter().zip(file) {
        // The mesh keeps the file's numbers.
        assert_eq!(stored, p.as_vec3());
        let got = instance.to_scene.transform_point3(stored).as_dvec3();
        let want = (linear * p + t).as_vec3().as_dvec3();
        for i in 0..3 {
            let magnitude = rows.col(i).abs().dot(p.abs()) + t[i].abs();
            let bound = 6.0 * f64::from(f32::EPSILON) * magnitude + slack * p.abs().element_sum();
            assert!(
                (got[i] - want[i]).abs() <= bound,
                "component {i} of {p}: {} vs {} (bound {bound})",
                got[i],
                want[i]
            );
        }
    }
}

/// [`assert_placed`]'s slack for TOML transforms and for glTF nodes.
const TOML_SLACK: f64 = 1e-15;
const GLTF_SLACK: f64 = 1e-7;

fn instance(object: &Object) -> &Instance {
    match &object.shape {
        Shape::Instance(i) => i,
        other => panic!("not an instance: {other:?}"),
    }
}

/// Distinct shared meshes among the scene's instances, by pointer.
fn distinct_meshes(scene: &Scene) -> usize {
    let mut seen: Vec<*const Mesh> = Vec::new();
    for o in &scene.objects {
        if let Shape::Instance(i) = &o.shape {
            let p = Arc::as_ptr(&i.mesh);
            if !seen.contains(&p) {
                seen.push(p);
            }
        }
    }
    seen.len()
}

/// A tetrahedron with coordinates no f32 holds exactly, wound outward.
const TET: &str = "v 0.1 0.2 0.3\nv 1.7 0.2 0.3\nv 0.1 1.3 0.3\nv 0.1 0.2 2.9\n\
                   f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";

#[test]
fn an_obj_named_three_times_is_one_mesh_placed_by_each_objects_transform() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "tet.obj", TET);
    // Three spellings of one file (the canonical path decides), one mirrored by a negative
    // scale, far from the world's origin so the origin matters.
    let toml = r#"
        [[objects]]
        mesh = "tet.obj"
        translate = [1000.5, -20, 3]
        [[objects]]
        mesh = "./tet.obj"
        rotate = [10, 20, 30]
        scale = [2, 0.5, 3]
        translate = [1001, -21, 4]
        [[objects]]
        mesh = "sub/../tet.obj"
        scale = [-1, 1, 1]
        rotate = [0, 0, 90]
        translate = [999, -19, 2]
    "#;
    fs::create_dir(dir.path().join("sub")).unwrap();
    let origin = DVec3::new(1000.0, -20.0, 3.0);
    let scene = parse_toml_with(toml, &dir.path().join("s.toml"), Anchor::At(origin)).unwrap();
    assert_eq!(scene.origin, origin);
    assert_eq!(scene.objects.len(), 3);
    let file = obj_points_of(&instance(&scene.objects[0]).mesh, TET);
    let alone = load_obj(&dir.path().join("tet.obj")).unwrap().remove(0).0;
    let matrices = [
        toml_matrix([1000.5, -20.0, 3.0], [0.0; 3], [1.0; 3]),
        toml_matrix([1001.0, -21.0, 4.0], [10.0, 20.0, 30.0], [2.0, 0.5, 3.0]),
        toml_matrix([999.0, -19.0, 2.0], [0.0, 0.0, 90.0], [-1.0, 1.0, 1.0]),
    ];
    for (object, m) in scene.objects.iter().zip(&matrices) {
        assert_placed(instance(object), &file, m, origin, TOML_SLACK);
        // The file's mesh as read alone, untransformed: the file's winding even under the
        // mirror (the renderer's inverse-transpose normals keep the front in front) and the
        // normals of its own frame.
        assert_eq!(*instance(object).mesh, alone);
    }
    let first = &instance(&scene.objects[0]).mesh;
    for o in &scene.objects[1..] {
        assert!(Arc::ptr_eq(first, &instance(o).mesh));
    }
    // One default material for all three (no MTL), and the scene is valid.
    assert_eq!(scene.materials, vec![Material::default()]);
    assert!(scene.objects.iter().all(|o| o.material == MaterialId(0)));
    scene.validate().unwrap();
}

#[test]
fn a_file_named_once_is_baked_exactly_as_when_it_is_alone() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "tet.obj", TET);
    write(dir.path(), "other.obj", TET);
    let once = "[[objects]]\nmesh = \"tet.obj\"\nrotate = [10, 20, 30]\nscale = [2, 0.5, 3]\n\
                translate = [1001, -21, 4]\n";
    let shared_too = format!(
        "{once}[[objects]]\nmesh = \"other.obj\"\n[[objects]]\nmesh = \"other.obj\"\n\
         translate = [1, 0, 0]\n"
    );
    let origin = Anchor::At(DVec3::new(1000.0, -20.0, 3.0));
    let alone = parse_toml_with(once, &dir.path().join("a.toml"), origin).unwrap();
    let mixed = parse_toml_with(&shared_too, &dir.path().join("b.toml"), origin).unwrap();
    let Shape::Mesh(baked) = &alone.objects[0].shape else {
        panic!("a file named once is baked")
    };
    assert_eq!(mixed.objects[0], alone.objects[0]);
    assert!(matches!(mixed.objects[1].shape, Shape::Instance(_)));
    assert!(matches!(mixed.objects[2].shape, Shape::Instance(_)));
    // Baked: each vertex the f64 placement rounded once, within the reference's own f64
    // rounding (1 ulp of f32 at most, there being two roundings of f64 between them).
    let m = toml_matrix([1001.0, -21.0, 4.0], [10.0, 20.0, 30.0], [2.0, 0.5, 3.0]);
    for (got, p) in baked.positions.iter().zip(obj_points_of(baked, TET)) {
        let want = (m.transform_point3(p) - DVec3::new(1000.0, -20.0, 3.0)).as_vec3();
        let ulp = want.abs().max_element().max(f32::MIN_POSITIVE) * f32::EPSILON;
        assert!((*got - want).abs().max_element() <= ulp, "{got} vs {want}");
    }
}

/// Two parts (two `usemtl` runs) with their MTL materials.
const TWO_PARTS: &str = "mtllib two.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n\
                         usemtl a\nf 1 2 3\nusemtl b\nf 2 4 3\n";

#[test]
fn a_shared_files_materials_are_pushed_once_and_an_objects_own_material_overrides() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "two.obj", TWO_PARTS);
    write(
        dir.path(),
        "two.mtl",
        "newmtl a\nKd 1 0 0\nnewmtl b\nKd 0 1 0\n",
    );
    write(
        dir.path(),
        "lost.obj",
        "mtllib missing.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    );
    let mut toml = String::from("[materials.red]\ndiffuse = [1, 0, 0]\n");
    for i in 0..4 {
        toml += &format!("[[objects]]\nmesh = \"two.obj\"\ntranslate = [{i}, 0, 0]\n");
        if i == 2 {
            toml += "material = \"red\"\n";
        }
    }
    toml += "[[objects]]\nmesh = \"lost.obj\"\n[[objects]]\nmesh = \"lost.obj\"\nscale = 2\n";
    let scene = parse_toml(&toml, &dir.path().join("s.toml")).unwrap();
    // red, then a and b once for all four placements, then the default once for lost.obj.
    let names: Vec<&str> = scene.materials.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["red", "a", "b", "default"]);
    assert_eq!(scene.materials[3], Material::default());
    assert_eq!(scene.objects.len(), 4 * 2 + 2);
    let ids: Vec<u32> = scene.objects.iter().map(|o| o.material.0).collect();
    assert_eq!(ids, [1, 2, 1, 2, 0, 0, 1, 2, 3, 3]);
    assert_eq!(distinct_meshes(&scene), 3);
    // The missing MTL is said once, as the file was read once.
    let lost: Vec<&Warning> = scene
        .warnings
        .iter()
        .filter(|w| w.file.ends_with("lost.obj"))
        .collect();
    assert_eq!(lost.len(), 1);
    assert_eq!(lost[0].more, 0);
    assert!(lost[0].message.contains("missing.mtl"), "{}", lost[0]);
}

#[test]
fn three_hundred_objects_naming_one_file_hold_one_mesh() {
    let dir = tempfile::tempdir().unwrap();
    // A 100 x 100 grid: 20 000 triangles.
    let n = 100;
    let mut obj = String::new();
    for j in 0..=n {
        for i in 0..=n {
            obj += &format!("v {} {} {}\n", i, j, (i * j) % 7);
        }
    }
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i + 1;
            obj += &format!(
                "f {a} {} {}\nf {} {} {}\n",
                a + 1,
                a + n + 2,
                a,
                a + n + 2,
                a + n + 1
            );
        }
    }
    write(dir.path(), "grid.obj", &obj);
    let mut toml = String::new();
    for k in 0..300 {
        toml += &format!(
            "[[objects]]\nmesh = \"grid.obj\"\ntranslate = [{}, 0, {}]\nrotate = [0, {k}, 0]\n",
            k % 20 * 120,
            k / 20 * 120
        );
    }
    let scene = parse_toml(&toml, &dir.path().join("s.toml")).unwrap();
    assert_eq!(scene.objects.len(), 300);
    assert_eq!(distinct_meshes(&scene), 1);
    let mesh = &instance(&scene.objects[0]).mesh;
    assert_eq!(mesh.indices.len(), 2 * n * n);
    // Held by the 300 instances and nothing else (the loader kept no copy).
    assert_eq!(Arc::strong_count(mesh), 300);
    let last = toml_matrix(
        [19.0 * 120.0, 0.0, 14.0 * 120.0],
        [0.0, 299.0, 0.0],
        [1.0; 3],
    );
    assert_placed(
        instance(&scene.objects[299]),
        &obj_points_of(mesh, &obj),
        &last,
        DVec3::ZERO,
        TOML_SLACK,
    );
    scene.validate().unwrap();
}

// ----- glTF -----

/// The unit right triangle, counter-clockwise from +z, as little-endian f32s.
fn triangle_bin() -> Vec<u8> {
    [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect()
}

const TRIANGLE: [DVec3; 3] = [DVec3::ZERO, DVec3::X, DVec3::Y];

/// Two meshes over one triangle accessor (mesh 1 with a material), and `nodes` as given; the
/// buffer is `uri` (absent for a GLB's binary chunk).
fn gltf_json(uri: Option<&str>, nodes: &str) -> String {
    let uri = uri.map_or(String::new(), |u| format!(r#", "uri": "{u}""#));
    format!(
        r#"{{"asset": {{"version": "2.0"}},
            "buffers": [{{"byteLength": 36{uri}}}],
            "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 36}}],
            "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                            "min": [0, 0, 0], "max": [1, 1, 0]}}],
            "materials": [{{"name": "paint", "pbrMetallicRoughness": {{"metallicFactor": 0}}}}],
            "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}}}]}},
                       {{"primitives": [{{"attributes": {{"POSITION": 0}}, "material": 0}}]}}],
            "nodes": {nodes}}}"#
    )
}

/// Node 0: T(5, 0, 0) * Rz(90 degrees), mesh 1. Node 1: T(0, 2, 0) * S(-1, 1, 1) (a mirror),
/// mesh 1. Node 2: mesh 0 alone, at T(0, 0, -3).
const NODES: &str = r#"[
    {"mesh": 1, "translation": [5, 0, 0], "rotation": [0, 0, 0.7071067811865476, 0.7071067811865476]},
    {"mesh": 1, "translation": [0, 2, 0], "scale": [-1, 1, 1]},
    {"mesh": 0, "translation": [0, 0, -3]}]"#;

/// The world matrices of [`NODES`] 0 and 1, written out by hand.
fn node_worlds() -> [DMat4; 2] {
    [
        DMat4::from_cols_array(&[
            0.0, 1.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 5.0, 0.0, 0.0, 1.0,
        ]),
        DMat4::from_cols_array(&[
            -1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 2.0, 0.0, 1.0,
        ]),
    ]
}

#[test]
fn a_gltf_mesh_two_nodes_draw_is_two_instances_of_one_mesh_one_mirrored() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "tri.bin", triangle_bin());
    let path = write(dir.path(), "two.gltf", gltf_json(Some("tri.bin"), NODES));
    let scene = load_gltf_scene(&path).unwrap();
    assert_eq!(scene.objects.len(), 3);
    let (a, b) = (instance(&scene.objects[0]), instance(&scene.objects[1]));
    assert!(Arc::ptr_eq(&a.mesh, &b.mesh));
    for (i, world) in [a, b].into_iter().zip(node_worlds()) {
        assert_placed(i, &TRIANGLE, &world, DVec3::ZERO, GLTF_SLACK);
    }
    // The mesh in its own coordinates, the file's winding (not reversed for the mirror),
    // normals of its own frame.
    assert_eq!(a.mesh.indices, vec![[0, 1, 2]]);
    assert_eq!(a.mesh.normals, vec![Vec3::Z; 3]);
    assert!(b.to_scene.matrix3.determinant() < 0.0);
    // Mesh 0, one node: baked as ever.
    let Shape::Mesh(baked) = &scene.objects[2].shape else {
        panic!("a mesh one node draws is baked")
    };
    assert_eq!(baked.positions[1], Vec3::new(1.0, 0.0, -3.0));
    // The two instances share one material; the baked part has the default.
    assert_eq!(scene.objects[0].material, scene.objects[1].material);
    assert_eq!(scene.materials.len(), 2);
    assert_eq!(scene.materials[0].name, "paint");
    scene.validate().unwrap();

    // Anchored at the automatic camera's eye, which frames the instances too: the same
    // placements relative to that origin.
    let eyed = load_gltf_scene_with(&path, Anchor::Eye, None).unwrap();
    assert_ne!(eyed.origin, DVec3::ZERO);
    assert_eq!(eyed.camera.eye, Vec3::ZERO);
    for (o, world) in eyed.objects.iter().zip(node_worlds()) {
        assert_placed(instance(o), &TRIANGLE, &world, eyed.origin, GLTF_SLACK);
    }
    eyed.validate().unwrap();
}

#[test]
fn a_toml_naming_a_glb_composes_its_transform_with_the_nodes_and_shares_across_objects() {
    let dir = tempfile::tempdir().unwrap();
    let bytes = glb(&gltf_json(None, NODES), &triangle_bin());
    write(dir.path(), "two.glb", &bytes);
    write(dir.path(), "once.glb", &bytes);
    let toml = r#"
        [[objects]]
        mesh = "two.glb"
        translate = [10, 0, 0]
        rotate = [0, 30, 0]
        [[objects]]
        mesh = "two.glb"
        scale = [1, 2, 3]
        translate = [0, 0, 7]
        [[objects]]
        mesh = "once.glb"
        translate = [-4, 0, 0]
    "#;
    let origin = DVec3::new(1.0, 2.0, 3.0);
    let scene = parse_toml_with(toml, &dir.path().join("s.toml"), Anchor::At(origin)).unwrap();
    // two.glb: every primitive of every node shared, three pieces per object; once.glb: mesh
    // 1 (two nodes) instanced, mesh 0 (one node) baked.
    assert_eq!(scene.objects.len(), 3 + 3 + 3);
    let tomls = [
        toml_matrix([10.0, 0.0, 0.0], [0.0, 30.0, 0.0], [1.0; 3]),
        toml_matrix([0.0, 0.0, 7.0], [0.0; 3], [1.0, 2.0, 3.0]),
    ];
    let [n0, n1] = node_worlds();
    let n2 = DMat4::from_translation(DVec3::new(0.0, 0.0, -3.0));
    for (k, outer) in tomls.iter().enumerate() {
        let objects = &scene.objects[3 * k..3 * k + 3];
        for (o, node) in objects.iter().zip([n0, n1, n2]) {
            assert_placed(instance(o), &TRIANGLE, &(*outer * node), origin, GLTF_SLACK);
        }
    }
    // Mesh 1's primitive is one Arc for all four placements of two.glb; mesh 0 another.
    let m1 = &instance(&scene.objects[0]).mesh;
    for k in [1, 3, 4] {
        assert!(Arc::ptr_eq(m1, &instance(&scene.objects[k]).mesh));
    }
    assert!(Arc::ptr_eq(
        &instance(&scene.objects[2]).mesh,
        &instance(&scene.objects[5]).mesh
    ));
    assert!(!Arc::ptr_eq(m1, &instance(&scene.objects[2]).mesh));
    // once.glb: its own shared mesh for its two nodes, composed with its object's transform.
    let outer = toml_matrix([-4.0, 0.0, 0.0], [0.0; 3], [1.0; 3]);
    let (a, b) = (instance(&scene.objects[6]), instance(&scene.objects[7]));
    assert!(Arc::ptr_eq(&a.mesh, &b.mesh) && !Arc::ptr_eq(&a.mesh, m1));
    assert_placed(a, &TRIANGLE, &(outer * n0), origin, GLTF_SLACK);
    assert_placed(b, &TRIANGLE, &(outer * n1), origin, GLTF_SLACK);
    let Shape::Mesh(baked) = &scene.objects[8].shape else {
        panic!("once.glb's mesh 0 is baked")
    };
    assert_eq!(
        baked.positions[1],
        Vec3::new(-4.0, 0.0, -3.0) - origin.as_vec3() + Vec3::X
    );
    // "paint" once for two.glb's four placements of mesh 1, once for once.glb's; the default
    // once.
    let names: Vec<&str> = scene.materials.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names.iter().filter(|n| **n == "paint").count(), 2);
    assert_eq!(scene.materials.len(), 3);
    scene.validate().unwrap();
}

// ----- hostile input -----

#[test]
fn a_shared_file_that_fails_to_parse_is_one_error_naming_it_as_when_named_once() {
    let dir = tempfile::tempdir().unwrap();
    write(
        dir.path(),
        "bad.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n",
    );
    write(dir.path(), "bad.glb", b"glTF\x02\0\0\0\x0c\0\0\0");
    for name in ["bad.obj", "bad.glb"] {
        let object = format!("[[objects]]\nmesh = \"{name}\"\n");
        let once = parse_toml(&object, &dir.path().join("s.toml")).unwrap_err();
        let twice = parse_toml(&object.repeat(3), &dir.path().join("s.toml")).unwrap_err();
        assert_eq!(twice.file, dir.path().join(name), "{twice}");
        assert_eq!(twice.to_string(), once.to_string());
        assert_eq!(twice.to_string().matches(name).count(), 1, "{twice}");
    }
}

#[test]
fn a_zero_scale_is_refused_on_a_shared_mesh_and_an_uninvertible_one_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "tet.obj", TET);
    let two = |scale: &str| {
        format!(
            "[[objects]]\nmesh = \"tet.obj\"\n[[objects]]\nmesh = \"tet.obj\"\nscale = {scale}\n"
        )
    };
    let zero = parse_toml(&two("[1, 0, 1]"), &dir.path().join("s.toml")).unwrap_err();
    assert_eq!(zero.key.as_deref(), Some("objects[1].scale"));
    assert_eq!(zero.line, Some(5));
    assert!(zero.message.contains("non-zero"), "{zero}");
    // A scale f32 cannot invert as one transform (det 1e-60 is 0 in f32): the shared mesh
    // cannot place it, so it is an error at the key, naming the file.
    let tiny = parse_toml(&two("1e-20"), &dir.path().join("s.toml")).unwrap_err();
    assert_eq!(tiny.key.as_deref(), Some("objects[1].scale"));
    assert!(tiny.message.contains("tet.obj"), "{tiny}");
}

#[test]
fn a_gltf_node_whose_composed_transform_f32_cannot_invert_is_skipped_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "tri.bin", triangle_bin());
    let nodes = r#"[{"mesh": 1}, {"mesh": 1, "scale": [1e-20, 1e-20, 1e-20]}]"#;
    let path = write(dir.path(), "t.gltf", gltf_json(Some("tri.bin"), nodes));
    let scene = load_gltf_scene(&path).unwrap();
    assert_eq!(scene.objects.len(), 1);
    assert!(scene
        .warnings
        .iter()
        .any(|w| w.message.contains("nodes[1]") && w.message.contains("not drawn")));
    scene.validate().unwrap();
}
