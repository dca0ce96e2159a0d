//! OBJ/MTL loading: normals, malformed input as errors (never panics), MTL mapping.

use std::fs;
use std::path::PathBuf;

use glam::Vec3;
use whitted_scene::*;

fn write(files: &[(&str, &str)]) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    for (name, text) in files {
        fs::write(dir.path().join(name), text).unwrap();
    }
    let first = dir.path().join(files[0].0);
    (dir, first)
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).length() < 1e-5
}

#[test]
fn normals_from_vn_are_used_and_normalised() {
    let (_d, p) = write(&[(
        "a.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 2 2\nf 1//1 2//1 3//1\n",
    )]);
    let parts = load_obj(&p).unwrap();
    assert_eq!(parts.len(), 1);
    let expected = Vec3::new(0.0, 1.0, 1.0).normalize();
    assert!(parts[0].0.normals.iter().all(|n| close(*n, expected)));
}

#[test]
fn normals_are_computed_without_vn() {
    // Counter-clockwise in the xy plane: +z. The quad is fanned into two triangles.
    let (_d, p) = write(&[("a.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n")]);
    let (mesh, mat) = &load_obj(&p).unwrap()[0];
    assert!(mat.is_none());
    assert_eq!(mesh.indices.len(), 2);
    assert_eq!(mesh.normals.len(), mesh.positions.len());
    assert!(mesh.normals.iter().all(|n| close(*n, Vec3::Z)));
    // Clockwise: -z.
    let (_d, p) = write(&[("a.obj", "v 0 0 0\nv 0 1 0\nv 1 0 0\nf 1 2 3\n")]);
    assert!(load_obj(&p).unwrap()[0]
        .0
        .normals
        .iter()
        .all(|n| close(*n, -Vec3::Z)));
}

#[test]
fn zero_length_vn_falls_back_to_the_computed_normal() {
    let (_d, p) = write(&[(
        "a.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 0\nvn 1 0 0\nf 1//1 2//2 3//2\n",
    )]);
    let (mesh, _) = &load_obj(&p).unwrap()[0];
    for (pos, n) in mesh.positions.iter().zip(&mesh.normals) {
        let expected = if *pos == Vec3::ZERO { Vec3::Z } else { Vec3::X };
        assert!(close(*n, expected), "{pos} -> {n}");
    }
}

#[test]
fn degenerate_triangles_are_kept() {
    let (_d, p) = write(&[(
        "a.obj",
        "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n",
    )]);
    assert_eq!(load_obj(&p).unwrap()[0].0.indices.len(), 2);
}

#[test]
fn malformed_obj_is_an_error_with_a_line_not_a_panic() {
    let cases: &[(&str, usize, &str)] = &[
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", 4, "out of range"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", 4, "out of range"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n", 4, "out of range"),
        ("v 0 0 0\nv 1 0 0\nf -1 -2 -3\nv 0 1 0\n", 3, "out of range"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/5 2/5 3/5\n", 4, "vt index"),
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//2 2//1 3//1\n",
            5,
            "vn index",
        ),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n", 4, "malformed"),
        ("v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", 2, "finite"),
        ("v 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", 1, "got 2 numbers"),
        (
            "v 0 0 0 1 1\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
            1,
            "got 5 numbers",
        ),
    ];
    for &(text, line, fragment) in cases {
        let (_d, p) = write(&[("a.obj", text)]);
        let err = load_obj(&p).unwrap_err();
        assert_eq!(err.file, p, "{text}");
        assert_eq!(err.line, Some(line), "{text}: {err}");
        assert!(err.to_string().contains(fragment), "{text}: {err}");
    }
}

#[test]
fn no_faces_is_an_error() {
    for text in [
        "",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\n",
        "v 0 0 0\nv 1 0 0\nl 1 2\n",
    ] {
        let (_d, p) = write(&[("a.obj", text)]);
        let err = load_obj(&p).unwrap_err();
        assert!(err.to_string().contains("no faces"), "{err}");
    }
}

const TRI_WITH_MTL: &str = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl grey\nf 1 2 3\n";

fn mtl(text: &str) -> Result<Material, SceneError> {
    let (_d, p) = write(&[("a.obj", TRI_WITH_MTL), ("m.mtl", text)]);
    let parts = load_obj(&p)?;
    Ok(parts[0].1.clone().expect("material"))
}

#[test]
fn mtl_one_number_colour_is_grey() {
    let m = mtl("newmtl grey\nKd 0.8\nKs 0.25\n").unwrap();
    assert_eq!(m.name, "grey");
    assert_eq!(m.diffuse, Vec3::splat(0.8));
    assert_eq!(m.specular, Vec3::splat(0.25));
    // Absent fields keep OpenGL's defaults.
    assert_eq!(m.ambient, Vec3::splat(0.2));
    assert_eq!(m.emission, Vec3::ZERO);
    assert_eq!(m.transparency, Vec3::ZERO);
    assert_eq!(m.ior, 1.0);
    assert_eq!(m.illum, None);
}

#[test]
fn mtl_fields_map_to_the_material() {
    let m = mtl(
        "# comment\nnewmtl grey\nKa 0.1 0.2 0.3\nKd 0.4 0.5 0.6\nKs 0.7 0.8 0.9\nKe 0.01 0.02 0.03\nNs 96\nNi 1.45\nd 0.6\nillum 7\n",
    )
    .unwrap();
    assert_eq!(m.ambient, Vec3::new(0.1, 0.2, 0.3));
    assert_eq!(m.diffuse, Vec3::new(0.4, 0.5, 0.6));
    assert_eq!(m.specular, Vec3::new(0.7, 0.8, 0.9));
    assert_eq!(m.emission, Vec3::new(0.01, 0.02, 0.03));
    assert_eq!(m.shininess, 96.0);
    assert_eq!(m.ior, 1.45);
    assert!(close(m.transparency, Vec3::splat(0.4)));
    assert_eq!(m.illum, Some(7));
}

#[test]
fn mtl_tr_is_transparency_when_d_is_absent() {
    let m = mtl("newmtl grey\nTr 0.25\n").unwrap();
    assert_eq!(m.transparency, Vec3::splat(0.25));
    // d wins over Tr.
    let m = mtl("newmtl grey\nTr 0.25\nd 1\n").unwrap();
    assert_eq!(m.transparency, Vec3::ZERO);
}

#[test]
fn a_tab_separated_mtl_reads_like_a_space_separated_one() {
    let tabs = mtl("newmtl\tgrey\nKd\t0.25\t0.5\t0.75\nNs\t12\n").unwrap();
    let spaces = mtl("newmtl grey\nKd 0.25 0.5 0.75\nNs 12\n").unwrap();
    assert_eq!(tabs, spaces);
    assert_eq!(tabs.diffuse, Vec3::new(0.25, 0.5, 0.75));
}

#[test]
fn mtl_ni_zero_means_one() {
    assert_eq!(mtl("newmtl grey\nNi 0.0\n").unwrap().ior, 1.0);
}

#[test]
fn malformed_mtl_is_an_error_naming_the_mtl() {
    for (text, line) in [
        ("newmtl grey\nKd 0.5 0.5\n", Some(2)),
        ("newmtl grey\n\nKa\n", Some(3)),
        ("newmtl grey\nKd spectral x.rfl\n", Some(2)),
        // A value error names the key's own line, not its material's `newmtl`.
        ("newmtl grey\nKd -0.5 0.5 0.5\n", Some(2)),
        ("newmtl grey\nKd 0.5 nan 0.5\n", Some(2)),
        ("newmtl grey\nd 1.5\n", Some(2)),
        ("newmtl grey\nNs 10\n\nNi 1\nNs -3\n", Some(5)),
        ("newmtl a\nKd 1 1 1\nnewmtl b\nKd 0.5 0.5\n", Some(4)),
        // tobj's own "material parse error" had no line.
        ("newmtl grey\nKd 0.8 x 0.1\n", Some(2)),
        ("newmtl grey\nNs ten\n", Some(2)),
        (
            "newmtl grey\nKd 0.5 0.5 0.5 # a comment\nKd -1 0 0 # and another\n",
            Some(3),
        ),
    ] {
        let err = mtl(text).unwrap_err();
        assert!(err.file.ends_with("m.mtl"), "{text}: {err}");
        assert_eq!(err.line, line, "{text}: {err}");
    }
}

#[test]
fn a_missing_mtl_is_a_warning_and_the_default_material() {
    let (_d, p) = write(&[("a.obj", TRI_WITH_MTL)]);
    let scene = load_obj_scene(&p).unwrap();
    assert_eq!(scene.materials, vec![Material::default()]);
    let shown: Vec<String> = scene.warnings.iter().map(|w| w.to_string()).collect();
    assert_eq!(shown.len(), 2, "{shown:?}");
    assert!(
        shown[0].contains("a.obj: MTL file")
            && shown[0].ends_with("m.mtl not found: its materials are default"),
        "{shown:?}"
    );
    // Its material is then unknown too, at the usemtl's line.
    assert!(
        shown[1].contains("a.obj:5: no material named 'grey'"),
        "{shown:?}"
    );
}

#[test]
fn skipped_elements_and_missing_textures_are_warnings_counted_once() {
    let obj = format!("{TEXTURED_QUAD}l 1 2\nl 2 3\np 4\n");
    let (_d, p) = write(&[
        ("q.obj", &obj),
        (
            "m.mtl",
            "newmtl a\nmap_Kd gone.png\nnewmtl b\nmap_Kd gone.png\n",
        ),
    ]);
    let scene = load_obj_scene(&p).unwrap();
    let shown: Vec<String> = scene.warnings.iter().map(|w| w.to_string()).collect();
    assert_eq!(shown.len(), 3, "{shown:?}");
    assert!(
        shown[1].contains("m.mtl:2: texture ") && shown[1].contains("a has no map_Kd"),
        "{shown:?}"
    );
    assert!(
        shown[2].contains("m.mtl:4: texture ") && shown[2].contains("b has no map_Kd"),
        "{shown:?}"
    );
    assert!(
        shown[0].contains("q.obj:14: 3 line and point elements (l, p) skipped"),
        "{shown:?}"
    );
    assert!(scene.materials.iter().all(|m| m.maps.is_empty()));
}

#[test]
fn unknown_usemtl_is_tolerated() {
    let (_d, p) = write(&[
        (
            "a.obj",
            TRI_WITH_MTL.replace("usemtl grey", "usemtl other").as_str(),
        ),
        ("m.mtl", "newmtl grey\nKd 1 0 0\n"),
    ]);
    let parts = load_obj(&p).unwrap();
    assert!(parts[0].1.is_none());
    let scene = load_obj_scene(&p).unwrap();
    let shown: Vec<String> = scene.warnings.iter().map(|w| w.to_string()).collect();
    assert_eq!(shown.len(), 1);
    assert!(
        shown[0].ends_with("a.obj:5: no material named 'other': the default material"),
        "{shown:?}"
    );
}

#[test]
fn one_entry_per_material_run() {
    let (_d, p) = write(&[
        (
            "a.obj",
            "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nusemtl red\nf 1 2 3\nusemtl blue\nf 2 4 3\n",
        ),
        ("m.mtl", "newmtl red\nKd 1 0 0\nnewmtl blue\nKd 0 0 1\n"),
    ]);
    let parts = load_obj(&p).unwrap();
    assert_eq!(parts.len(), 2);
    assert_eq!(parts[0].1.as_ref().unwrap().name, "red");
    assert_eq!(parts[1].1.as_ref().unwrap().name, "blue");
    // As a scene: the camera frames the bounds, one headlight, the MTL materials.
    let s = load(&p).unwrap();
    assert_eq!(s.materials.len(), 2);
    assert_eq!(s.objects[1].material, MaterialId(1));
    assert_eq!(s.camera.look_at, Vec3::new(0.5, 0.5, 0.0));
    assert_eq!(s.camera.fov_y, 45.0);
    assert_eq!((s.image.width, s.image.height), (512, 512));
    assert_eq!(s.lights.len(), 1);
    assert!(s.lights[0].is_directional());
    assert_eq!(s.lighting, Lighting::default());
    assert!(s.camera.validate().is_ok());
}

#[test]
fn bare_obj_without_mtl_uses_the_default_material() {
    let (_d, p) = write(&[(
        "a.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\no b\nf 1 3 2\n",
    )]);
    let s = load_obj_scene(&p).unwrap();
    assert_eq!(s.materials, vec![Material::default()]);
    assert!(s.objects.iter().all(|o| o.material == MaterialId(0)));
}

#[test]
fn a_toml_material_overrides_the_mtl() {
    let (d, _) = write(&[
        ("a.obj", TRI_WITH_MTL),
        ("m.mtl", "newmtl grey\nKd 0.8\n"),
        (
            "s.toml",
            "[materials.red]\ndiffuse = [1, 0, 0]\n[[objects]]\nmesh = \"a.obj\"\nmaterial = \"red\"\n[[objects]]\nmesh = \"a.obj\"\n",
        ),
    ]);
    let s = load(&d.path().join("s.toml")).unwrap();
    assert_eq!(s.materials.len(), 2);
    assert_eq!(s.objects[0].material, MaterialId(0));
    assert_eq!(s.objects[1].material, MaterialId(1));
    assert_eq!(s.materials[1].name, "grey");
    assert_eq!(s.materials[1].diffuse, Vec3::splat(0.8));
}

// ---- illum models 0..=10: each against the table in the obj module's documentation ----

/// Ka, Kd, Ks, Ke, Ns, Ni and d (0.25) all distinct, plus `illum` when given.
fn illum(n: Option<&str>) -> Result<Material, SceneError> {
    let line = n.map_or(String::new(), |n| format!("illum {n}\n"));
    mtl(&format!(
        "newmtl grey\nKa 0.1 0.2 0.3\nKd 0.4 0.5 0.6\nKs 0.7 0.8 0.9\nKe 0.01 0.02 0.03\nNs 50\nNi 1.4\nd 0.25\n{line}"
    ))
}

const KA: Vec3 = Vec3::new(0.1, 0.2, 0.3);
const KD: Vec3 = Vec3::new(0.4, 0.5, 0.6);
const KS: Vec3 = Vec3::new(0.7, 0.8, 0.9);
const KE: Vec3 = Vec3::new(0.01, 0.02, 0.03);

/// The material as read, opaque, no mirror, no Fresnel: "as 2".
fn as_read(illum: Option<u8>) -> Material {
    Material {
        name: "grey".into(),
        ambient: KA,
        diffuse: KD,
        specular: KS,
        emission: KE,
        shininess: 50.0,
        reflectivity: Vec3::ZERO,
        transparency: Vec3::ZERO,
        ior: 1.4,
        fresnel: false,
        illum,
        back: None,
        color_material: Default::default(),
        maps: whitted_scene::Maps::default(),
    }
}

fn illum_n(n: u8) -> Material {
    illum(Some(&n.to_string())).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn illum_0_is_constant_kd() {
    let expected = Material {
        ambient: Vec3::ZERO,
        diffuse: Vec3::ZERO,
        specular: Vec3::ZERO,
        emission: KD,
        ..as_read(Some(0))
    };
    assert_eq!(illum_n(0), expected);
}

#[test]
fn illum_1_has_no_highlight() {
    let expected = Material {
        specular: Vec3::ZERO,
        ..as_read(Some(1))
    };
    assert_eq!(illum_n(1), expected);
}

#[test]
fn illum_2_is_as_read_and_opaque() {
    assert_eq!(illum_n(2), as_read(Some(2)));
}

#[test]
fn illum_3_reflects_ks() {
    let expected = Material {
        reflectivity: KS,
        ..as_read(Some(3))
    };
    assert_eq!(illum_n(3), expected);
}

#[test]
fn illum_4_is_glass_with_highlights_and_reflection() {
    let m = illum_n(4);
    assert_eq!(m.reflectivity, KS);
    assert_eq!(m.specular, KS);
    assert!(close(m.transparency, Vec3::splat(0.75)));
    assert_eq!(m.ior, 1.4);
    assert!(!m.fresnel);
    assert_eq!((m.ambient, m.diffuse, m.emission), (KA, KD, KE));
}

#[test]
fn illum_5_reflects_with_fresnel() {
    let expected = Material {
        reflectivity: KS,
        fresnel: true,
        ..as_read(Some(5))
    };
    assert_eq!(illum_n(5), expected);
}

#[test]
fn illum_6_refracts_and_reflects_without_fresnel() {
    let m = illum_n(6);
    assert_eq!(m.reflectivity, KS);
    assert!(close(m.transparency, Vec3::splat(0.75)));
    assert_eq!(m.ior, 1.4);
    assert!(!m.fresnel);
    assert_eq!(
        (m.ambient, m.diffuse, m.specular, m.emission),
        (KA, KD, KS, KE)
    );
}

#[test]
fn illum_7_refracts_and_reflects_with_fresnel() {
    let m = illum_n(7);
    assert_eq!(m.reflectivity, KS);
    assert!(close(m.transparency, Vec3::splat(0.75)));
    assert_eq!(m.ior, 1.4);
    assert!(m.fresnel);
    assert_eq!(
        (m.ambient, m.diffuse, m.specular, m.emission),
        (KA, KD, KS, KE)
    );
}

#[test]
fn illum_8_is_as_2() {
    assert_eq!(illum_n(8), as_read(Some(8)));
}

#[test]
fn illum_9_is_glass_without_bending_or_mirror() {
    let m = illum_n(9);
    assert!(close(m.transparency, Vec3::splat(0.75)));
    assert_eq!(m.ior, 1.0);
    assert_eq!(m.reflectivity, Vec3::ZERO);
    assert!(!m.fresnel);
    assert_eq!(
        (m.ambient, m.diffuse, m.specular, m.emission),
        (KA, KD, KS, KE)
    );
}

#[test]
fn illum_10_is_as_2() {
    assert_eq!(illum_n(10), as_read(Some(10)));
}

#[test]
fn illum_absent_keeps_one_minus_d() {
    let m = illum(None).unwrap();
    let expected = Material {
        transparency: m.transparency,
        ..as_read(None)
    };
    assert_eq!(m, expected);
    assert!(close(m.transparency, Vec3::splat(0.75)));
}

#[test]
fn illum_above_10_is_an_error_naming_the_mtl_line() {
    for bad in ["11", "255", "300", "-1", "2.5", ""] {
        let err = illum(Some(bad)).unwrap_err();
        assert!(err.file.ends_with("m.mtl"), "{bad}: {err}");
        assert_eq!(err.line, Some(9), "{bad}: {err}");
        assert_eq!(err.key.as_deref(), Some("illum"));
        assert!(err.message.contains("0..=10"), "{err}");
    }
}

#[test]
fn vertex_colours_are_read_per_vertex() {
    let text =
        "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nv 1 1 0 0.25 0.5 0.75\nf 1 2 3\nf 2 4 3\n";
    let (_d, p) = write(&[("c.obj", text)]);
    let parts = load_obj(&p).unwrap();
    let mesh = &parts[0].0;
    assert_eq!(mesh.colors.len(), mesh.positions.len());
    // Each vertex keeps its own colour, whatever order the reader emits vertices in.
    let expected = [
        (Vec3::new(0.0, 0.0, 0.0), Vec3::X),
        (Vec3::new(1.0, 0.0, 0.0), Vec3::Y),
        (Vec3::new(0.0, 1.0, 0.0), Vec3::Z),
        (Vec3::new(1.0, 1.0, 0.0), Vec3::new(0.25, 0.5, 0.75)),
    ];
    let origin = mesh.positions[0] - expected[0].0;
    for (p, c) in mesh.positions.iter().zip(&mesh.colors) {
        let (_, want) = expected
            .iter()
            .find(|(q, _)| close(*q, *p - origin))
            .expect("a vertex of the file");
        assert_eq!(c, want, "vertex at {p}");
    }
    // Without colours, a mesh has none.
    let (_d, p) = write(&[("p.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")]);
    assert!(load_obj(&p).unwrap()[0].0.colors.is_empty());
}

#[test]
fn vertex_colours_on_some_vertices_or_out_of_range_are_errors_with_a_line() {
    let cases: &[(&str, usize, &str)] = &[
        (
            "v 0 0 0 1 0 0\nv 1 0 0\nv 0 1 0 0 0 1\nf 1 2 3\n",
            2,
            "has no colour",
        ),
        (
            "v 0 0 0\nv 1 0 0 1 1 1\nv 0 1 0\nf 1 2 3\n",
            2,
            "has a colour",
        ),
        (
            "v 0 0 0 255 0 0\nv 1 0 0 0 0 0\nv 0 1 0 0 0 0\nf 1 2 3\n",
            1,
            "outside [0, 1]",
        ),
        (
            "v 0 0 0 0 0 0\nv 1 0 0 0 -0.5 0\nv 0 1 0 0 0 0\nf 1 2 3\n",
            2,
            "outside [0, 1]",
        ),
    ];
    for &(text, line, fragment) in cases {
        let (_d, p) = write(&[("a.obj", text)]);
        let err = load_obj(&p).unwrap_err();
        assert_eq!(err.line, Some(line), "{text}: {err}");
        assert!(err.to_string().contains(fragment), "{text}: {err}");
    }
}

/// A 2 x 1 PNG written by the image crate into `dir`.
fn png(dir: &std::path::Path, name: &str) {
    image::RgbaImage::from_fn(2, 1, |x, _| image::Rgba([x as u8 * 200, 10, 20, 255]))
        .save(dir.join(name))
        .unwrap();
}

const TEXTURED_QUAD: &str = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n\
     vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl a\nf 1/1 2/2 3/3\nusemtl b\nf 1/1 3/3 4/4\n";

#[test]
fn mtl_maps_and_their_options_are_read_and_shared() {
    let (dir, obj) = write(&[
        ("q.obj", TEXTURED_QUAD),
        (
            "m.mtl",
            "newmtl a\nmap_Kd -o 0.5 0.25 -s 2 3 1 -clamp on tex.png\nmap_Ks tex.png\n\
             bump -bm 0.3 tex.png\n\
             newmtl b\nmap_Kd  tex.png  # trailing comment\nmap_d -imfchan m tex.png\n\
             norm tex.png\n",
        ),
    ]);
    png(dir.path(), "tex.png");
    let scene = load_obj_scene(&obj).unwrap();
    assert_eq!(scene.textures.len(), 1, "one file, one texture");
    let (a, b) = (&scene.materials[0], &scene.materials[1]);
    let kd = a.maps.diffuse.unwrap();
    assert_eq!(kd.offset, glam::Vec2::new(0.5, 0.25));
    assert_eq!(kd.scale, glam::Vec2::new(2.0, 3.0));
    assert_eq!(kd.wrap, Wrap::ClampToEdge);
    assert_eq!(a.maps.specular.unwrap().texture, kd.texture);
    assert_eq!(b.maps.diffuse.unwrap().wrap, Wrap::Repeat);
    assert!(b.maps.alpha.is_some());
    assert_eq!((a.maps.bump.is_some(), a.maps.bump_scale), (true, 0.3));
    assert!(b.maps.normal.is_some() && b.maps.bump.is_none());
    // Texture coordinates per vertex, and the image bottom row first (GL's t = 0).
    let Shape::Mesh(mesh) = &scene.objects[0].shape else {
        panic!("a mesh")
    };
    assert_eq!(mesh.uvs.len(), mesh.positions.len());
    let level = &scene.textures[0].levels[0];
    assert_eq!((level.width, level.height), (2, 1));
    assert_eq!(level.texel(1, 0).x, 200.0 / 255.0);
    // The level chain ends at one texel.
    assert_eq!(scene.textures[0].levels.len(), 2);
}

#[test]
fn bad_maps_are_errors_naming_the_mtl_line() {
    for (mtl, line, wanted) in [
        (
            "newmtl a\nmap_Kd -clamp maybe tex.png\n",
            2,
            "-clamp takes on or off",
        ),
        (
            "newmtl a\nmap_Kd -zz tex.png\n",
            2,
            "unknown texture option",
        ),
        ("newmtl a\nmap_Kd -o 1 2\n", 2, "no texture file named"),
        ("newmtl a\nmap_Kd notes.txt\n", 2, "not a PNG or JPEG"),
    ] {
        let (dir, obj) = write(&[("q.obj", TEXTURED_QUAD), ("m.mtl", mtl)]);
        png(dir.path(), "tex.png");
        fs::write(dir.path().join("notes.txt"), "not an image").unwrap();
        let err = load_obj_scene(&obj).unwrap_err();
        let text = err.to_string();
        assert_eq!(err.line, Some(line), "{text}");
        assert!(err.file.ends_with("m.mtl"), "{text}");
        assert!(text.contains(wanted), "{text}");
    }
}

#[test]
fn a_truncated_or_oversized_image_is_an_error_not_a_panic() {
    let (dir, obj) = write(&[
        ("q.obj", TEXTURED_QUAD),
        ("m.mtl", "newmtl a\nmap_Kd t.png\n"),
    ]);
    png(dir.path(), "t.png");
    let bytes = fs::read(dir.path().join("t.png")).unwrap();
    fs::write(dir.path().join("t.png"), &bytes[..bytes.len() / 2]).unwrap();
    let err = load_obj_scene(&obj).unwrap_err().to_string();
    assert!(err.contains("malformed image"), "{err}");
    // 20000 x 1: refused from the header, before decoding.
    image::GrayImage::new(20000, 1)
        .save(dir.path().join("t.png"))
        .unwrap();
    let err = load_obj_scene(&obj).unwrap_err().to_string();
    assert!(err.contains("each side must be 1 to 16384"), "{err}");
}

#[test]
fn concave_faces_are_ear_clipped_not_fanned() {
    // An L-shaped hexagon (area 3) starting at a corner that cannot see the whole polygon:
    // the fan from it would wind one triangle backwards over the others.
    let (_d, p) = write(&[(
        "l.obj",
        "v 2 1 0\nv 1 1 0\nv 1 2 0\nv 0 2 0\nv 0 0 0\nv 2 0 0\nvt 0 0\nf 1/1 2/1 3/1 4/1 5/1 6/1\n\
         v 5 0 0\nv 6 0 0\nv 6 1 0\nv 5 1 0\nf 7 8 9 10\n",
    )]);
    let parts = load_obj(&p).unwrap();
    let mut total = 0.0;
    let mut triangles = 0;
    for (mesh, _) in &parts {
        for t in &mesh.indices {
            let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
            let n = (b - a).cross(c - a);
            assert!(n.z >= 0.0, "a triangle wound against its face: {t:?}");
            total += n.z / 2.0;
            triangles += 1;
        }
    }
    // 4 triangles for the hexagon, 2 for the convex quad (fanned as before).
    assert_eq!(triangles, 6);
    assert!((total - 4.0).abs() < 1e-6, "area {total}");
}

/// A unit cube's 8 vertices and 6 outward quads, the smoothing statement `groups[k]` before
/// face k (empty for none).
fn cube(groups: [&str; 6]) -> String {
    let mut text =
        String::from("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n");
    let faces = [
        "1 4 3 2", "5 6 7 8", "1 2 6 5", "4 8 7 3", "1 5 8 4", "2 3 7 6",
    ];
    for (face, group) in faces.iter().zip(groups) {
        if !group.is_empty() {
            text.push_str(&format!("s {group}\n"));
        }
        text.push_str(&format!("f {face}\n"));
    }
    text
}

/// Every (position, normal) pair of a mesh loaded from `text`.
fn corner_normals(text: &str) -> Vec<(Vec3, Vec3)> {
    let (_d, p) = write(&[("c.obj", text)]);
    let parts = load_obj(&p).unwrap();
    let mesh = &parts[0].0;
    mesh.positions
        .iter()
        .copied()
        .zip(mesh.normals.iter().copied())
        .collect()
}

#[test]
fn smoothing_groups_decide_which_faces_share_normals() {
    // No `s` and no `vn`: smooth over every face, as before (8 vertices, diagonal normals).
    let smooth = corner_normals(&cube([""; 6]));
    assert_eq!(smooth.len(), 8);
    let diagonal = 1.0 / 3f32.sqrt();
    assert!(smooth
        .iter()
        .all(|(_, n)| n.abs().abs_diff_eq(Vec3::splat(diagonal), 1e-6)));
    // `s 1` everywhere: the same.
    let one = corner_normals(&cube(["1"; 6]));
    assert_eq!(one.len(), 8);
    assert!(one
        .iter()
        .all(|(_, n)| n.abs().abs_diff_eq(Vec3::splat(diagonal), 1e-6)));
    // `s off`: every corner its face's normal, so every vertex splits in three.
    let flat = corner_normals(&cube(["off", "", "", "", "", ""]));
    assert_eq!(flat.len(), 24);
    for (_, n) in &flat {
        assert_eq!(n.abs().max_element(), 1.0, "not a facet normal: {n}");
        assert_eq!(n.abs().element_sum(), 1.0, "not a facet normal: {n}");
    }
    // The faces at z = 0 and z = 1 in group 2, the others in group 1: those two keep their
    // facet normals, the others are smooth around the cube (no z, diagonal in x and y).
    let split = corner_normals(&cube(["2", "2", "1", "1", "1", "1"]));
    assert_eq!(split.len(), 16);
    let side = 1.0 / 2f32.sqrt();
    let (caps, sides): (Vec<_>, Vec<_>) = split.iter().partition(|(_, n)| n.z != 0.0);
    assert_eq!((caps.len(), sides.len()), (8, 8));
    for (p, n) in caps {
        assert_eq!(
            n.z,
            if p.z == 0.0 { -1.0 } else { 1.0 },
            "cap normal {n} at {p}"
        );
    }
    for (_, n) in sides {
        assert!(
            n.abs().abs_diff_eq(Vec3::new(side, side, 0.0), 1e-6),
            "side normal {n}"
        );
    }
}

#[test]
fn a_bad_smoothing_group_is_an_error_naming_its_line() {
    let (_d, p) = write(&[("c.obj", &cube(["", "", "smooth", "", "", ""]))]);
    let err = load_obj(&p).unwrap_err();
    assert_eq!(err.line, Some(11), "{err}");
    assert!(
        err.to_string().contains("expected off or a group number"),
        "{err}"
    );
}

#[test]
fn continuations_trailing_comments_and_tabs_are_read() {
    let (_d, p) = write(&[(
        "t.obj",
        "v 0 0 0 # origin\nv\t1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 \\\n 3\nf 2 4 3 # second\nf 1 2\n",
    )]);
    // The last face is malformed: its error names line 8, as the file numbers it.
    let err = load_obj(&p).unwrap_err();
    assert_eq!(err.line, Some(8), "{err}");
    let (_d, p) = write(&[(
        "t.obj",
        "v 0 0 0 # origin\nv\t1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 \\\n 3\nf 2 4 3 # second\n",
    )]);
    let parts = load_obj(&p).unwrap();
    assert_eq!(parts[0].0.indices.len(), 2);
}
