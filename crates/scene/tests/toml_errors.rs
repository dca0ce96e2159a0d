//! Every validation rule of the TOML format, one bad input each: the error must name the file,
//! the line and the key path.

mod common;

use std::fs;

use whitted_scene::load;

/// A valid triangle mesh the bad scenes can refer to.
const TRI_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

/// (description, scene text, expected line, expected key path, expected message fragment)
const CASES: &[(&str, &str, usize, &str, &str)] = &[
    ("unknown top-level key", "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n\n[cameras]\nx = 1\n", 5, "cameras", "unknown field"),
    ("unknown camera key", "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\nfovy = 30\n", 4, "camera.fovy", "unknown field"),
    ("unknown light key", "[[lights]]\nposition = [0, 0, 1, 0]\n\n[[lights]]\nspot_cutof = 10\n", 5, "lights[1].spot_cutof", "unknown field"),
    ("unknown key in inline sphere", "[[objects]]\nsphere = { center = [0, 0, 0], radus = 1 }\n", 2, "objects[0].sphere.radus", "unknown field"),
    ("wrong type", "[image]\nwidth = \"wide\"\n", 2, "image.width", "invalid type"),
    ("nan in a vector", "[camera]\neye = [0, nan, 5]\nlook_at = [0, 0, 0]\n", 2, "camera.eye", "finite"),
    ("inf in a scalar", "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\nfov_y = inf\n", 4, "camera.fov_y", "finite"),
    ("nan in a material colour", "[materials.m]\n\ndiffuse = nan\n", 3, "materials.m.diffuse", "finite"),
    ("-inf in light attenuation", "[[lights]]\nattenuation = [1, -inf, 0]\n", 2, "lights[0].attenuation", "finite"),
    ("zero width", "[image]\nwidth = 0\n", 2, "image.width", "at least 1"),
    ("negative height", "[image]\n\nheight = -4\n", 3, "image.height", "at least 1"),
    ("zero samples", "[image]\nsamples = 0\n", 2, "image.samples", "at least 1"),
    ("zero max_depth", "[lighting]\nmax_depth = 0\n", 2, "lighting.max_depth", "at least 1"),
    ("negative max_depth", "[lighting]\nmax_depth = -1\n", 2, "lighting.max_depth", "at least 1"),
    ("width over 65535", "[image]\nwidth = 65536\nheight = 1\n", 2, "image.width", "image too large"),
    ("more than 2^26 pixels", "[image]\nwidth = 8193\nheight = 8192\n", 3, "image.height", "image too large"),
    ("fov_y zero", "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\nfov_y = 0\n", 4, "camera.fov_y", "(0, 180)"),
    ("fov_y 180", "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\nfov_y = 180\n", 4, "camera.fov_y", "(0, 180)"),
    ("up parallel to the view", "[camera]\neye = [0, 5, 0]\nlook_at = [0, 0, 0]\nup = [0, 2, 0]\n", 4, "camera.up", "parallel"),
    ("default up parallel to the view", "[camera]\neye = [0, 5, 0]\nlook_at = [0, 0, 0]\n", 1, "camera.up", "parallel"),
    ("eye equals look_at", "[camera]\neye = [1, 2, 3]\nlook_at = [1, 2, 3]\n", 3, "camera.look_at", "differ"),
    ("negative attenuation", "[[lights]]\nposition = [0, 0, 1, 1]\nattenuation = [1, -0.5, 0]\n", 3, "lights[0].attenuation", ">= 0"),
    ("attenuation sums to zero", "[[lights]]\nattenuation = [0, 0, 0]\n", 2, "lights[0].attenuation", "not all zero"),
    ("spot_cutoff 95", "[[lights]]\nspot_cutoff = 95\n", 2, "lights[0].spot_cutoff", "must be in [0, 90] or 180, got 95"),
    ("spot_cutoff negative", "[[lights]]\nspot_cutoff = -1\n", 2, "lights[0].spot_cutoff", "[0, 90] or 180"),
    ("spot_exponent above 128", "[[lights]]\nspot_exponent = 129\n", 2, "lights[0].spot_exponent", "[0, 128]"),
    ("spot_exponent negative", "[[lights]]\nspot_exponent = -1\n", 2, "lights[0].spot_exponent", "[0, 128]"),
    ("spot_direction zero", "[[lights]]\nspot_direction = [0, 0, 0]\n", 2, "lights[0].spot_direction", "zero"),
    ("directional light without direction", "[[lights]]\nposition = [0, 0, 0, 0]\n", 2, "lights[0].position", "direction"),
    ("position with 3 numbers", "[[lights]]\nposition = [0, 0, 1]\n", 2, "lights[0].position", "4 numbers"),
    ("negative shininess", "[materials.shiny]\nshininess = -1\n", 2, "materials.shiny.shininess", ">= 0"),
    ("negative colour component", "[materials.m]\nspecular = [0.5, -0.1, 0.5]\n", 2, "materials.m.specular", "negative"),
    ("negative reflectivity", "[materials.m]\nreflectivity = -0.5\n", 2, "materials.m.reflectivity", "negative"),
    ("colour with 2 numbers", "[materials.m]\ndiffuse = [0.5, 0.5]\n", 2, "materials.m.diffuse", "colour"),
    ("ior zero", "[materials.glass]\nior = 0\n", 2, "materials.glass.ior", "> 0"),
    ("ior negative", "[materials.glass]\nior = -1.5\n", 2, "materials.glass.ior", "> 0"),
    ("zero radius", "[[objects]]\nsphere = { center = [0, 0, 0], radius = 0 }\n", 2, "objects[0].sphere.radius", "positive"),
    ("negative radius", "[[objects]]\nsphere = { radius = -1 }\n", 2, "objects[0].sphere.radius", "positive"),
    ("non-uniform sphere scale", "[[objects]]\nsphere = { radius = 1 }\nscale = [1, 2, 1]\n", 3, "objects[0].scale", "uniform"),
    ("zero scale", "[[objects]]\nmesh = \"tri.obj\"\nscale = [1, 0, 1]\n", 3, "objects[0].scale", "non-zero"),
    ("missing material", "[materials.red]\n[[objects]]\nsphere = { radius = 1 }\nmaterial = \"nope\"\n", 4, "objects[0].material", "\"nope\""),
    ("missing mesh file", "[[objects]]\n\nmesh = \"missing/teapot.obj\"\n", 3, "objects[0].mesh", "teapot.obj"),
    ("mesh and sphere", "[[objects]]\nsphere = { radius = 1 }\n\n[[objects]]\nmesh = \"tri.obj\"\nsphere = { radius = 1 }\n", 4, "objects[1]", "not both"),
    ("neither mesh nor sphere", "[[objects]]\nmaterial = \"x\"\ntranslate = [1, 0, 0]\n", 1, "objects[0]", "needs mesh"),
    ("missing required camera key", "\n[camera]\neye = [0, 0, 5]\n", 2, "camera", "look_at"),
    ("bad encoding", "[image]\nencoding = \"gamma\"\n", 2, "image.encoding", "\"srgb\""),
    ("bad shading", "[lighting]\nshading = \"smooth\"\n", 2, "lighting.shading", "\"gouraud\""),
    ("bad color_material", "[materials.m]\ncolor_material = \"albedo\"\n", 2, "materials.m.color_material", "\"ambient_and_diffuse\""),
    ("missing texture", "[materials.m]\ndiffuse = 1\ndiffuse_map = \"nowhere.png\"\n", 3, "materials.m.diffuse_map", "cannot read texture"),
    ("missing texture in a map table", "[materials.m]\ndiffuse_map = { file = \"nowhere.png\", filter = \"nearest\" }\n", 2, "materials.m.diffuse_map.file", "cannot read texture"),
    ("bad texture filter", "[materials.m]\ndiffuse_map = { file = \"x.png\", filter = \"cubic\" }\n", 2, "materials.m.diffuse_map.filter", "\"mipmap\""),
    ("bad color_control", "[lighting]\ncolor_control = \"split\"\n", 2, "lighting.color_control", "\"separate\""),
    ("rotate with 2 numbers", "[[objects]]\nsphere = { radius = 1 }\nrotate = [90, 0]\n", 3, "objects[0].rotate", "3 numbers"),
    // The same keys written every way TOML allows: inline tables, arrays of tables, dotted
    // keys, implicit tables, values running over several lines.
    ("inline table in an array, on a later line", "lights = [\n  { spot_cutoff = 10 },\n  { spot_exponent = 200 },\n]\n", 3, "lights[1].spot_exponent", "[0, 128]"),
    ("unknown key in a nested inline table", "objects = [\n  { sphere = { radius = 1 } },\n  { sphere = { radius = 1, centre = [0, 0, 0] } },\n]\n", 3, "objects[1].sphere.centre", "unknown field"),
    ("inline table as a section", "camera = { eye = [0, 0, 5] }\n", 1, "camera", "look_at"),
    ("third table of an array of tables", "[[lights]]\n[[lights]]\n\n[[lights]]\nposition = [0, 0, 0, 0]\n", 5, "lights[2].position", "direction"),
    ("array-of-tables element, its header's line", "[[objects]]\nsphere = { radius = 1 }\n\n[[objects]]\n\nmaterial = \"x\"\n", 4, "objects[1]", "needs mesh"),
    ("dotted key", "[[objects]]\nsphere.center = [0, 0, 0]\nsphere.radius = 0\n", 3, "objects[0].sphere.radius", "positive"),
    ("unknown key through a dotted key", "[[objects]]\nsphere.radius = 1\nsphere.colour = 1\n", 3, "objects[0].sphere.colour", "unknown field"),
    ("absent key of a dotted-key table: its first mention", "\ncamera.eye = [0, 5, 0]\ncamera.look_at = [0, 0, 0]\n", 2, "camera.up", "parallel"),
    ("implicit tables from a header", "[materials.a]\n[materials.b.back]\n\nshininess = -1\n", 4, "materials.b.back.shininess", ">= 0"),
    ("array value over several lines: the key's line", "[[objects]]\nsphere = { radius = 1 }\nscale = [\n  1,\n  2,\n  1,\n]\n", 3, "objects[0].scale", "uniform"),
    ("wrong type in an element on a later line: the element's line", "[[lights]]\nposition = [\n  0,\n  \"up\",\n  1,\n  0,\n]\n", 4, "lights[0].position[1]", "invalid type"),
    ("string over several lines: the key's line", "[[objects]]\nmesh = \"\"\"\nmissing/teapot.obj\"\"\"\n", 2, "objects[0].mesh", "teapot.obj"),
];

#[test]
fn every_bad_scene_names_line_and_key() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(dir.path().join("tri.obj"), TRI_OBJ).unwrap();
    common::assert_bad_scenes(dir.path(), CASES);
}

#[test]
fn syntax_error_has_a_line() {
    let err = whitted_scene::parse_toml("[image]\nwidth = = 3\n", "s.toml".as_ref()).unwrap_err();
    assert_eq!(err.line, Some(2), "{err}");
    assert!(err.to_string().starts_with("s.toml:2: "), "{err}");
}

#[test]
fn datetime_value_is_an_error_not_a_panic() {
    let err =
        whitted_scene::parse_toml("[image]\nwidth = 1979-05-27\n", "s.toml".as_ref()).unwrap_err();
    assert_eq!(err.line, Some(2), "{err}");
}

#[test]
fn display_omits_missing_parts() {
    let e = whitted_scene::SceneError {
        file: "scenes/foo.toml".into(),
        line: Some(12),
        key: Some("lights[0].spot_cutoff".into()),
        message: "must be in [0, 90] or 180, got 95".into(),
    };
    assert_eq!(
        e.to_string(),
        "scenes/foo.toml:12: lights[0].spot_cutoff: must be in [0, 90] or 180, got 95"
    );
    let e = whitted_scene::SceneError {
        line: None,
        key: None,
        ..e
    };
    assert_eq!(
        e.to_string(),
        "scenes/foo.toml: must be in [0, 90] or 180, got 95"
    );
}

#[test]
fn unknown_extension_is_named() {
    let err = load("scene.nff".as_ref()).unwrap_err();
    assert!(err.to_string().contains(".nff"), "{err}");
    let err = load("scene".as_ref()).unwrap_err();
    assert!(err.to_string().contains("extension"), "{err}");
}

#[test]
fn obj_errors_inside_a_scene_name_the_obj_line() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(dir.path().join("bad.obj"), "v 0 0 0\nv 1 0 0\nf 1 2 7\n").unwrap();
    let path = dir.path().join("s.toml");
    fs::write(&path, "[[objects]]\nmesh = \"bad.obj\"\n").unwrap();
    let err = load(&path).unwrap_err();
    assert_eq!(err.file, dir.path().join("bad.obj"));
    assert_eq!(err.line, Some(3), "{err}");
}
