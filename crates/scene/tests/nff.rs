//! The NFF reader: every entity mapped onto the model, malformed input as located errors, our
//! own scenes, and (when ../shared/external/spd exists beside the repository) the SPD files
//! against the counts in ../shared/external/SOURCES.md and their winding.

use std::path::{Path, PathBuf};

use glam::{DVec3, Vec3, Vec4};
use whitted_scene::*;

/// A view of 7 lines.
const VIEW: &str = "v\nfrom 0 0 5\nat 0 0 0\nup 0 1 0\nangle 45\nhither 1\nresolution 64 48\n";

fn parse(text: &str) -> Scene {
    parse_nff(text, Path::new("t.nff")).unwrap_or_else(|e| panic!("{e}"))
}

fn err(text: &str) -> SceneError {
    match parse_nff(text, Path::new("t.nff")) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e,
    }
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).abs().max_element() < 1e-6
}

fn meshes(s: &Scene) -> Vec<&Mesh> {
    s.objects
        .iter()
        .filter_map(|o| match &o.shape {
            Shape::Mesh(m) => Some(m),
            _ => None,
        })
        .collect()
}

#[test]
fn view_maps_to_camera_and_image() {
    let s = parse(VIEW);
    assert_eq!(s.camera.eye, Vec3::new(0.0, 0.0, 5.0));
    assert_eq!(s.camera.look_at, Vec3::ZERO);
    assert_eq!(s.camera.up, Vec3::Y);
    assert_eq!((s.image.width, s.image.height), (64, 48));
    assert_eq!(s.image.background, Vec3::ZERO);
    assert_eq!(s.image.samples, 1);
    // Closed form, computed here in f64: the angle spans 47 pixel pitches, fov_y spans 48.
    let expected = 2.0 * ((22.5f64).to_radians().tan() * 48.0 / 47.0).atan();
    assert!((s.camera.fov_y as f64 - expected.to_degrees()).abs() < 1e-4);
    assert!(s.objects.is_empty() && s.lights.is_empty() && s.materials.is_empty());
    assert_eq!(s.lighting.specular, SpecularModel::Phong);
    assert_eq!(s.lighting.shading, ShadingMode::Phong);
    assert!(s.lighting.shadows && !s.lighting.two_sided);
    assert_eq!(s.lighting.max_depth, 5);
    assert_eq!(s.lighting.ambient, Vec3::splat(0.2)); // no lights
}

#[test]
fn fov_conversion_by_hand() {
    // angle 90 over 2 rows: the row centres sit at +-1/2 of the half-height, so the edges are at
    // tan = 2: fov = 2 atan 2 = 126.8699 degrees.
    assert!((nff_fov_y(90.0, 2) - 126.869_9).abs() < 1e-3);
    assert_eq!(nff_fov_y(30.0, 1), 30.0);
    // Large images: the correction vanishes.
    assert!((nff_fov_y(45.0, 100_000) - 45.0).abs() < 1e-3);
}

#[test]
fn view_sub_lines_in_any_order_and_hither_optional() {
    let s = parse("v\nresolution 10 20\nangle 30\nup 0 0 1\nat 1 2 3\nfrom 4 5 6\n");
    assert_eq!(s.camera.eye, Vec3::new(4.0, 5.0, 6.0));
    assert_eq!(s.camera.look_at, Vec3::new(1.0, 2.0, 3.0));
    assert_eq!((s.image.width, s.image.height), (10, 20));
}

#[test]
fn background_before_view_and_comments() {
    let s = parse(&format!(
        "# a comment line\nb 0.1 0.2 0.3 # trailing comment\n{VIEW}# s 0 0 0 1 (commented out)\n"
    ));
    assert_eq!(s.image.background, Vec3::new(0.1, 0.2, 0.3));
    assert!(s.objects.is_empty());
}

#[test]
fn lights_get_the_spd_intensity_unless_coloured() {
    let s = parse(&format!(
        "{VIEW}l 1 2 3\nl 4 5 6 0.5 0.25 1\nl -1 -2 -3\nl 0 9 0\n"
    ));
    assert_eq!(s.lights.len(), 4);
    // n = 4: sqrt(4) / 8 = 0.25.
    let grey = Vec3::splat(0.25);
    assert_eq!(s.lights[0].position, Vec4::new(1.0, 2.0, 3.0, 1.0));
    assert_eq!(s.lights[0].diffuse, grey);
    assert_eq!(s.lights[0].specular, grey);
    assert_eq!(s.lights[0].ambient, Vec3::ZERO);
    assert_eq!(s.lights[0].attenuation, [1.0, 0.0, 0.0]);
    assert_eq!(s.lights[0].spot_cutoff, 180.0);
    assert_eq!(s.lights[1].diffuse, Vec3::new(0.5, 0.25, 1.0));
    assert_eq!(s.lights[1].specular, Vec3::new(0.5, 0.25, 1.0));
    assert_eq!(s.lights[3].position, Vec4::new(0.0, 9.0, 0.0, 1.0));
    assert_eq!(s.lighting.ambient, grey);
    // n = 3: sqrt(3) / 6.
    let s = parse(&format!("{VIEW}l 1 2 3\nl 4 5 6\nl 7 8 9\n"));
    assert!(close(s.lighting.ambient, Vec3::splat(0.288_675_13)));
    assert!(close(s.lights[2].diffuse, Vec3::splat(0.288_675_13)));
}

#[test]
fn fill_colours_map_onto_materials_in_order_of_use() {
    let s = parse(&format!(
        "{VIEW}f 1 0.5 0.25 0.8 0.3 25 0 0\ns 0 0 0 1\nf 0.9 0.9 1 0.1 0.2 60 0.7 1.5\ns 1 1 1 -2\n"
    ));
    assert_eq!(s.materials.len(), 2);
    let m = &s.materials[0];
    assert_eq!(m.name, "nff0");
    assert!(close(m.diffuse, Vec3::new(0.8, 0.4, 0.2)));
    assert!(close(m.ambient, Vec3::new(0.8, 0.4, 0.2)));
    assert!(close(m.specular, Vec3::splat(0.3)));
    assert!(close(m.reflectivity, Vec3::splat(0.3)));
    assert_eq!(m.shininess, 25.0);
    assert_eq!(m.transparency, Vec3::ZERO);
    assert_eq!(m.ior, 1.0); // ior 0 with T = 0
    assert_eq!(m.emission, Vec3::ZERO);
    assert!(!m.fresnel);
    let g = &s.materials[1];
    assert_eq!(g.name, "nff1");
    assert!(close(g.transparency, Vec3::splat(0.7)));
    assert_eq!(g.ior, 1.5);
    assert_eq!(s.objects[0].material, MaterialId(0));
    assert_eq!(s.objects[1].material, MaterialId(1));
    assert_eq!(
        s.objects[1].shape,
        Shape::Sphere(Sphere {
            center: Vec3::ONE,
            radius: 2.0,
            inside: true,
        })
    );
}

#[test]
fn objects_before_any_f_get_the_default_material() {
    let s = parse(&format!("{VIEW}s 0 0 0 1\n"));
    assert_eq!(s.materials.len(), 1);
    let m = &s.materials[0];
    assert_eq!(m.name, "nff_default");
    assert_eq!((m.diffuse, m.ambient), (Vec3::ONE, Vec3::ONE));
    assert_eq!(
        (m.specular, m.reflectivity, m.transparency),
        (Vec3::ZERO, Vec3::ZERO, Vec3::ZERO)
    );
    assert_eq!(m.ior, 1.0);
}

#[test]
fn cones_on_one_line_and_inside_cones() {
    let s = parse(&format!(
        "{VIEW}f 1 1 1 1 0 0 0 0\nc 0 0 0 1 0 0 2 0.5\nc 1 1 1 -0.5\n 1 1 3 -0.5\nc 0 0 0 0 0 1 0 -1\n"
    ));
    assert_eq!(
        s.objects[0].shape,
        Shape::Cone(Cone {
            base: Vec3::ZERO,
            base_radius: 1.0,
            apex: Vec3::new(0.0, 0.0, 2.0),
            apex_radius: 0.5,
            inside: false
        })
    );
    assert_eq!(
        s.objects[1].shape,
        Shape::Cone(Cone {
            base: Vec3::ONE,
            base_radius: 0.5,
            apex: Vec3::new(1.0, 1.0, 3.0),
            apex_radius: 0.5,
            inside: true
        })
    );
    match &s.objects[2].shape {
        Shape::Cone(c) => assert!(c.inside && c.base_radius == 0.0 && c.apex_radius == 1.0),
        other => panic!("{other:?}"),
    }
}

#[test]
fn odd_numbers_are_accepted() {
    let s = parse(&format!("{VIEW}s -0 1.11022e-16 +2 1E-1\n"));
    assert_eq!(
        s.objects[0].shape,
        Shape::Sphere(Sphere {
            center: Vec3::new(0.0, 1.11022e-16, 2.0),
            radius: 0.1,
            inside: false
        })
    );
}

#[test]
fn polygons_and_patches_form_one_mesh_per_material_run() {
    let s = parse(&format!(
        "{VIEW}f 1 1 1 1 0 0 0 0\n\
         p 4\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n\
         pp 3\n0 0 1 0 0 2\n1 0 1 0 0 0\n0 1 1 0 1 1\n\
         p 3 0 0 2 1 0 2 0 1 2\n\
         s 5 5 5 1\n\
         p 3 0 0 3 1 0 3 0 1 3\n\
         f 1 0 0 1 0 0 0 0\n\
         p 3 0 0 4 1 0 4 0 1 4\n"
    ));
    let ms = meshes(&s);
    assert_eq!(s.objects.len(), 4);
    assert_eq!(ms.len(), 3);
    assert_eq!(ms[0].positions.len(), 4 + 3 + 3);
    assert_eq!(ms[0].indices.len(), 2 + 1 + 1);
    assert_eq!(ms[0].normals.len(), 10);
    // p: the facet normal at every vertex.
    assert!(ms[0].normals[..4].iter().all(|n| close(*n, Vec3::Z)));
    // pp: the file's normals, normalised; a zero one falls back to the facet normal.
    assert!(close(ms[0].normals[4], Vec3::Z));
    assert!(close(ms[0].normals[5], Vec3::Z));
    assert!(close(
        ms[0].normals[6],
        Vec3::new(0.0, 1.0, 1.0).normalize()
    ));
    // Indices are offset into the shared vertex list, counter-clockwise (+z) as in the file.
    for t in &ms[0].indices {
        let [a, b, c] = t.map(|i| ms[0].positions[i as usize]);
        assert!((b - a).cross(c - a).z > 0.0);
    }
    assert_eq!(ms[1].indices, vec![[0, 1, 2]]);
    assert_eq!(s.objects[3].material, MaterialId(1));
}

#[test]
fn patch_with_normals_against_its_winding_is_reversed() {
    // Wound +z, normals all -z: the winding is made to agree with the normals.
    let s = parse(&format!(
        "{VIEW}pp 3\n0 0 0 0 0 -1\n1 0 0 0 0 -1\n0 1 0 0 0 -1\n"
    ));
    let m = meshes(&s)[0];
    let [a, b, c] = m.indices[0].map(|i| m.positions[i as usize]);
    assert!((b - a).cross(c - a).z < 0.0);
    assert!(close(m.normals[0], -Vec3::Z));
}

#[test]
fn load_dispatches_nff_by_extension() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("a.NFF");
    std::fs::write(&p, format!("{VIEW}s 0 0 0 1\n")).unwrap();
    assert_eq!(load(&p).unwrap().objects.len(), 1);
}

/// Each malformed input and the line its error must name.
#[test]
fn malformed_input_is_located() {
    let cases: &[(&str, usize, &str)] = &[
        // The view is lines 1-7.
        ("s 0 0 0 1\ns 1 2", 9, "end of file"),
        ("s 0 1.2.3 0 1", 8, "1.2.3"),
        ("s 0 0 0 1\nq 1 2 3", 9, "unknown command 'q'"),
        ("p 2\n0 0 0\n1 0 0", 8, "at least 3"),
        ("p 1000000000\n0 0 0\n1 0 0\n0 1 0", 8, "limit"),
        ("p 100\n0 0 0\n1 0 0\n0 1 0", 8, "end of file"),
        ("p -3\n0 0 0\n1 0 0\n0 1 0", 8, "integer"),
        (
            "pp 3\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0",
            8,
            "end of file",
        ),
        ("\n\ns 0 0 nan 1", 10, "finite"),
        ("s 0 0 inf 1", 8, "finite"),
        ("s 0 0 1e39 1", 8, "finite"),
        ("s 0 0 0 0", 8, "radius"),
        ("c 0 0 0 0 0 0 1 0", 8, "both be 0"),
        ("c 0 0 0 1 0 0 0 1", 8, "same point"),
        ("c 0 0 0 1 0 0 1 -1", 8, "same sign"),
        ("f 1 1 1 1 0 0 0.5 0", 8, "index of refraction"),
        ("f 1 1 1 1 0 0 0.5", 8, "end of file"),
        ("f 1 -1 1 1 0 0 0 1", 8, "negative"),
        ("l 1 2 3 1 1", 8, "end of file"),
        ("s 1 2 3 4 5", 8, "unknown command '5'"),
    ];
    for (body, line, needle) in cases {
        let e = err(&format!("{VIEW}{body}\n"));
        assert_eq!(e.line, Some(*line), "{body}: {e}");
        assert!(e.to_string().contains(needle), "{body}: {e}");
        assert_eq!(e.file, PathBuf::from("t.nff"));
    }
}

#[test]
fn malformed_views_are_located() {
    let head = "b 0 0 0\nv\nfrom 0 0 5\nat 0 0 0\n";
    let cases: &[(&str, usize, &str)] = &[
        ("up 0 1 0\nangle 45\nresolution 0 10", 7, "at least 1"),
        ("up 0 1 0\nangle 45\nresolution 65536 1", 7, "too large"),
        ("up 0 1 0\nangle 45\nresolution 10000 10000", 7, "too large"),
        ("up 0 1 0\nangle 45\nresolution 10.5 10", 7, "integer"),
        ("up 0 0 0\nangle 45\nresolution 10 10", 5, "zero-length"),
        ("up 0 0 1\nangle 45\nresolution 10 10", 5, "parallel"),
        ("up 0 1 0\nangle 180\nresolution 10 10", 6, "(0, 180)"),
        ("up 0 1 0\nangle 0\nresolution 10 10", 6, "(0, 180)"),
        ("up 0 1 0\nresolution 10 10", 2, "angle"),
        ("up 0 1 0\nangle 45\nangle 45\nresolution 10 10", 7, "twice"),
        ("up 0 1 0\nangle 45\nresolution 10 10\nv", 8, "second view"),
    ];
    for (body, line, needle) in cases {
        let e = err(&format!("{head}{body}\n"));
        assert_eq!(e.line, Some(*line), "{body}: {e}");
        assert!(e.to_string().contains(needle), "{body}: {e}");
    }
    // from == at: reported at the v.
    let e = err("\nv\nfrom 1 1 1\nat 1 1 1\nup 0 1 0\nangle 45\nresolution 1 1\n");
    assert_eq!(e.line, Some(2));
    assert!(e.message.contains("same point"), "{e}");
    // No view at all: reported at the last line.
    let e = err("f 1 1 1 1 0 0 0 0\ns 0 0 0 1\n");
    assert_eq!(e.line, Some(2));
    assert!(e.message.contains("no view"), "{e}");
    assert_eq!(
        e.to_string(),
        "t.nff:2: no view (v): an NFF file must give one"
    );
}

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

#[test]
fn the_demo_scene_has_its_entity_counts_lights_and_areas() {
    let path = scenes_dir().join("nff_demo.nff");
    let (s, counts) = parse_nff_counted(&std::fs::read_to_string(&path).unwrap(), &path).unwrap();
    assert_eq!(
        counts,
        NffCounts {
            spheres: 2,
            cylinders: 1,
            cones: 1,
            polygons: 2,
            patches: 1,
            lights: 2,
            materials: 5
        }
    );
    assert_eq!(load(&path).unwrap(), s);
    assert_eq!(s.image.background, Vec3::new(0.1, 0.2, 0.4));
    assert_eq!((s.image.width, s.image.height), (320, 240));
    assert!(close(s.lights[0].diffuse, Vec3::splat(2f32.sqrt() / 4.0)));
    assert_eq!(s.lights[1].diffuse, Vec3::new(0.6, 0.6, 0.5));
    // L ground, sphere, sphere, cylinder, cone, star + patch.
    assert_eq!(s.objects.len(), 6);
    let ms = meshes(&s);
    assert_eq!(ms.len(), 2);
    assert_eq!(ms[0].indices.len(), 4);
    assert_eq!(ms[1].indices.len(), 8 + 1);
    // The L: 8 x 8 minus one 4 x 4 quadrant = 48, all triangles facing +z.
    let area = |m: &Mesh, range: std::ops::Range<usize>, axis: DVec3| -> f64 {
        m.indices[range]
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| m.positions[i as usize].as_dvec3());
                let n = (b - a).cross(c - a);
                assert!(n.dot(axis) >= 0.0);
                n.length() / 2.0
            })
            .sum()
    };
    assert!((area(ms[0], 0..4, DVec3::Z) - 48.0).abs() < 1e-4);
    // The star (outer radius 1, inner 0.4): 10 triangles of R r sin 36 / 2, facing the camera.
    let star = 5.0 * 0.4 * 36f64.to_radians().sin();
    assert!((area(ms[1], 0..8, -DVec3::Y) - star).abs() < 1e-4);
    let glass = &s.materials[2];
    assert!(close(glass.transparency, Vec3::splat(0.8)) && glass.ior == 1.5);
}

// ---- The SPD data (skipped when the folder is absent) ----

#[path = "../../../tests/common/external.rs"]
mod external;

/// The SPD folder, or `None` (the skip printed) when it is absent.
fn spd_dir(test: &str) -> Option<PathBuf> {
    external::external("spd", test)
}

/// SOURCES.md's table: file, spheres, cylinders, cones, polygons with their vertex-count
/// histogram, pp triangles, lights, f.
#[allow(clippy::type_complexity)]
const TABLE: &[(
    &str,
    usize,
    usize,
    usize,
    &[(usize, usize)],
    usize,
    usize,
    usize,
)] = &[
    ("balls_s1", 10, 0, 0, &[(4, 1)], 0, 3, 2),
    ("balls_s2", 91, 0, 0, &[(4, 1)], 0, 3, 2),
    ("balls_s3", 820, 0, 0, &[(4, 1)], 0, 3, 2),
    ("balls_s4", 7381, 0, 0, &[(4, 1)], 0, 3, 2),
    ("gears_s1", 0, 0, 0, &[(144, 2), (4, 145)], 0, 5, 2),
    ("gears_s2", 0, 0, 0, &[(144, 16), (4, 1153)], 0, 5, 9),
    ("gears_s4", 0, 0, 0, &[(144, 128), (4, 9217)], 0, 5, 65),
    ("mount_s3", 4, 0, 0, &[(3, 128)], 0, 1, 2),
    ("mount_s6", 4, 0, 0, &[(3, 8192)], 0, 1, 2),
    ("rings_s1", 30, 30, 0, &[(4, 1)], 0, 3, 7),
    ("rings_s3", 420, 420, 0, &[(4, 1)], 0, 3, 85),
    ("rings_s7", 4200, 4200, 0, &[(4, 1)], 0, 3, 841),
    ("teapot_s6", 0, 0, 0, &[(4, 36)], 2256, 2, 3),
    ("teapot_s12", 0, 0, 0, &[(4, 144)], 9120, 2, 3),
    ("tetra_s4", 0, 0, 0, &[(3, 256)], 0, 1, 1),
    ("tetra_s6", 0, 0, 0, &[(3, 4096)], 0, 1, 1),
    ("tree_s4", 31, 0, 31, &[(4, 1)], 0, 7, 2),
    ("tree_s8", 511, 0, 511, &[(4, 1)], 0, 7, 2),
    ("tree_s11", 4095, 0, 4095, &[(4, 1)], 0, 7, 2),
];

#[test]
fn spd_files_parse_with_the_documented_counts() {
    let Some(dir) = spd_dir("spd_files_parse_with_the_documented_counts") else {
        return;
    };
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "nff") {
            continue;
        }
        let stem = path.file_stem().unwrap().to_str().unwrap().to_string();
        let text = std::fs::read_to_string(&path).unwrap();
        let (s, c) = parse_nff_counted(&text, &path).unwrap_or_else(|e| panic!("{e}"));
        let Some(&(_, sph, cyl, con, hist, pp, lights, f)) = TABLE.iter().find(|row| row.0 == stem)
        else {
            println!("note: {stem}.nff is not in the table; only parsed");
            continue;
        };
        seen += 1;
        let polygons: usize = hist.iter().map(|h| h.1).sum();
        assert_eq!(
            c,
            NffCounts {
                spheres: sph,
                cylinders: cyl,
                cones: con,
                polygons,
                patches: pp,
                lights,
                materials: f
            },
            "{stem}"
        );
        // The same counts from the scene itself.
        let count =
            |pred: &dyn Fn(&Shape) -> bool| s.objects.iter().filter(|o| pred(&o.shape)).count();
        assert_eq!(count(&|x| matches!(x, Shape::Sphere(_))), sph, "{stem}");
        assert_eq!(
            count(&|x| matches!(x, Shape::Cone(c) if c.base_radius == c.apex_radius)),
            cyl,
            "{stem}"
        );
        assert_eq!(
            count(&|x| matches!(x, Shape::Cone(c) if c.base_radius != c.apex_radius)),
            con,
            "{stem}"
        );
        let triangles: usize = meshes(&s).iter().map(|m| m.indices.len()).sum();
        let expected: usize = hist.iter().map(|&(v, n)| (v - 2) * n).sum::<usize>() + pp;
        assert_eq!(triangles, expected, "{stem}");
        assert_eq!(s.lights.len(), lights, "{stem}");
        assert_eq!(s.materials.len(), f, "{stem}"); // every object follows an f
        assert_eq!((s.image.width, s.image.height), (512, 512), "{stem}");
        for m in meshes(&s) {
            assert_eq!(m.positions.len(), m.normals.len());
            assert!(
                m.normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-4),
                "{stem}"
            );
        }
    }
    assert_eq!(seen, TABLE.len());
}

/// The raw polygons of an NFF file, read here independently: (vertices, normals if `pp`).
fn raw_polygons(text: &str) -> Vec<(Vec<Vec3>, Vec<Vec3>)> {
    let toks: Vec<&str> = text
        .lines()
        .flat_map(|l| l.split('#').next().unwrap().split_whitespace())
        .collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < toks.len() {
        if toks[i] == "p" || toks[i] == "pp" {
            let per = if toks[i] == "p" { 3 } else { 6 };
            let n: usize = toks[i + 1].parse().unwrap();
            i += 2;
            let (mut p, mut nn) = (Vec::new(), Vec::new());
            for _ in 0..n {
                let f: Vec<f32> = toks[i..i + per]
                    .iter()
                    .map(|t| t.parse().unwrap())
                    .collect();
                i += per;
                p.push(Vec3::new(f[0], f[1], f[2]));
                if per == 6 {
                    nn.push(Vec3::new(f[3], f[4], f[5]));
                }
            }
            out.push((p, nn));
        } else {
            i += 1;
        }
    }
    out
}

/// Twice the area vector by the shoelace (Newell) sum, in f64, computed here.
fn shoelace(p: &[Vec3]) -> DVec3 {
    let o = p[0].as_dvec3();
    (0..p.len())
        .map(|i| (p[i].as_dvec3() - o).cross(p[(i + 1) % p.len()].as_dvec3() - o))
        .sum()
}

/// What the winding of the SPD data means, measured: counter-clockwise by the right-hand rule
/// gives the outward / visible side, and pp normals agree with it.
#[test]
fn spd_winding_is_counter_clockwise_right_handed() {
    let Some(dir) = spd_dir("spd_winding_is_counter_clockwise_right_handed") else {
        return;
    };
    let read = |name: &str| std::fs::read_to_string(dir.join(name)).unwrap();
    // tetra: groups of 4 triangles are closed tetrahedra; every face normal points outward.
    let polys = raw_polygons(&read("tetra_s4.nff"));
    assert_eq!(polys.len(), 256);
    let mut outward = 0;
    for g in polys.chunks(4) {
        let c: Vec3 = g.iter().flat_map(|p| p.0.iter()).copied().sum::<Vec3>() / 12.0;
        outward += g
            .iter()
            .filter(|p| shoelace(&p.0).dot((p.0[0] - c).as_dvec3()) > 0.0)
            .count();
    }
    println!("tetra_s4: {outward} of 256 faces wind outward");
    assert_eq!(outward, 256);
    // mount: a height field seen from above (up = +z): every facet winds toward +z.
    let polys = raw_polygons(&read("mount_s3.nff"));
    let up = polys.iter().filter(|p| shoelace(&p.0).z > 0.0).count();
    println!("mount_s3: {up} of {} facets wind toward +z", polys.len());
    assert_eq!(up, polys.len());
    // teapot: every pp's normals lie on its winding side; the ground quads face the camera.
    let text = read("teapot_s6.nff");
    let polys = raw_polygons(&text);
    let (mut agree, mut against) = (0, 0);
    for (p, n) in polys.iter().filter(|p| !p.1.is_empty()) {
        let w = shoelace(p);
        if n.iter().all(|m| m.as_dvec3().dot(w) > 0.0) {
            agree += 1;
        } else if n.iter().all(|m| m.as_dvec3().dot(w) < 0.0) {
            against += 1;
        }
    }
    println!("teapot_s6: {agree} patches agree with their winding, {against} against");
    assert_eq!((agree, against), (2256, 0));
    let s = parse_nff(&text, Path::new("teapot_s6.nff")).unwrap();
    let ground: Vec<_> = polys.iter().filter(|p| p.1.is_empty()).collect();
    assert!(ground
        .iter()
        .all(|p| shoelace(&p.0).dot((s.camera.eye - p.0[0]).as_dvec3()) > 0.0));
    // And the reader keeps that winding: its triangles' normals agree with the vertex normals.
    for m in meshes(&s) {
        for t in &m.indices {
            let [a, b, c] = t.map(|i| m.positions[i as usize]);
            let n = (b - a).cross(c - a);
            assert!(t.iter().all(|&i| m.normals[i as usize].dot(n) > 0.0));
        }
    }
}

#[test]
fn spd_gear_faces_triangulate_to_their_area() {
    let Some(dir) = spd_dir("spd_gear_faces_triangulate_to_their_area") else {
        return;
    };
    let text = std::fs::read_to_string(dir.join("gears_s4.nff")).unwrap();
    let faces: Vec<_> = raw_polygons(&text)
        .into_iter()
        .filter(|p| p.0.len() == 144)
        .collect();
    assert_eq!(faces.len(), 128);
    for (p, _) in &faces {
        let w = shoelace(p);
        let area = w.length() / 2.0;
        let tris = triangulate_polygon(p);
        assert_eq!(tris.len(), 142);
        let mut sum = 0.0;
        for t in &tris {
            let [a, b, c] = t.map(|i| p[i as usize].as_dvec3());
            let n = (b - a).cross(c - a);
            assert!(
                n.dot(w) >= -1e-9 * area,
                "a triangle wound against the face"
            );
            sum += n.length() / 2.0;
        }
        assert!((sum - area).abs() <= 1e-6 * area, "{sum} vs {area}");
    }
}
