//! `whitted compare scenes/shadow.toml` (gl vs rt): the difference concentrates where the floor
//! is in the sphere's shadow, decided here analytically in f64 from the scene's numbers.
//!
//! The two renders are read back from the picture's first two panels (8-bit, exactly the bytes
//! an 8-bit file of each render would hold) and differenced by the test itself.

use glam::DVec3;
use std::path::Path;
use std::process::Command;

// scenes/shadow.toml
const EYE: DVec3 = DVec3::new(0.0, 3.0, 6.0);
const AT: DVec3 = DVec3::new(0.0, 0.5, 0.0);
const FOV_Y: f64 = 45.0;
const LIGHT: DVec3 = DVec3::new(1.5, 5.0, 1.0);
const CENTER: DVec3 = DVec3::new(0.0, 1.2, 0.0);
const RADIUS: f64 = 0.8;
const FLOOR_HALF: f64 = 6.0; // plane.obj (a unit square) scaled by 12

/// The gluLookAt + gluPerspective eye ray through image point (x, y), row 0 at the top.
fn eye_ray(w: u32, h: u32, x: f64, y: f64) -> DVec3 {
    let f = (AT - EYE).normalize();
    let s = f.cross(DVec3::Y).normalize();
    let u = s.cross(f);
    let t = (FOV_Y.to_radians() / 2.0).tan();
    let aspect = f64::from(w) / f64::from(h);
    let nx = 2.0 * x / f64::from(w) - 1.0;
    let ny = 1.0 - 2.0 * y / f64::from(h);
    (f + s * (nx * t * aspect) + u * (ny * t)).normalize()
}

/// The discriminant (over r^2) and nearest positive t of a ray against the sphere.
fn sphere(o: DVec3, d: DVec3) -> (f64, Option<f64>) {
    let oc = o - CENTER;
    let b = oc.dot(d);
    let disc = b * b - (oc.dot(oc) - RADIUS * RADIUS);
    if disc < 0.0 {
        return (disc / (RADIUS * RADIUS), None);
    }
    let t0 = -b - disc.sqrt();
    (disc / (RADIUS * RADIUS), (t0 > 0.0).then_some(t0))
}

#[derive(Clone, Copy, PartialEq, Debug)]
enum Class {
    Sphere,
    Lit,
    Shadow,
    Background,
    /// Within a whisker of a silhouette or the shadow's edge: either answer is right.
    Edge,
}

fn classify(w: u32, h: u32, i: u32, j: u32) -> Class {
    let d = eye_ray(w, h, f64::from(i) + 0.5, f64::from(j) + 0.5);
    let (disc, hit) = sphere(EYE, d);
    if disc.abs() < 0.02 {
        return Class::Edge;
    }
    if hit.is_some() {
        return Class::Sphere;
    }
    if d.y >= 0.0 {
        return Class::Background;
    }
    let p = EYE + d * (-EYE.y / d.y);
    let margin = FLOOR_HALF - p.x.abs().max(p.z.abs());
    if margin.abs() < 0.05 {
        return Class::Edge;
    }
    if margin < 0.0 {
        return Class::Background;
    }
    let to_light = LIGHT - p;
    let dist = to_light.length();
    let (disc, t) = sphere(p, to_light / dist);
    if disc.abs() < 0.02 {
        return Class::Edge;
    }
    match t {
        Some(t) if t < dist => Class::Shadow,
        _ => Class::Lit,
    }
}

#[test]
fn gl_versus_rt_differs_most_in_the_shadow() {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/shadow.toml");
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (240u32, 180u32);
    let out = Command::new(env!("CARGO_BIN_EXE_whitted"))
        .arg("compare")
        .arg(&scene)
        .args(["--size", "240x180", "--json", "-q", "-o", "cmp.png"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let picture = image::open(dir.path().join("cmp.png")).unwrap().to_rgb8();
    assert_eq!(picture.width(), 3 * w);

    // The test's own per-pixel difference from the two panels.
    let mut diffs = Vec::new();
    for j in 0..h {
        for i in 0..w {
            let (a, b) = (picture.get_pixel(i, j).0, picture.get_pixel(w + i, j).0);
            let d = (0..3)
                .map(|c| (f64::from(a[c]) - f64::from(b[c])).abs() / 255.0)
                .fold(0.0, f64::max);
            diffs.push((classify(w, h, i, j), d));
        }
    }
    let max = diffs.iter().map(|p| p.1).fold(0.0, f64::max);
    let reported = json["max_difference"].as_f64().unwrap();
    assert!(
        (reported - max).abs() <= 0.5 / 255.0 + 1e-9,
        "{reported} vs {max}"
    );
    let over1 = diffs.iter().filter(|p| p.1 * 255.0 > 1.5).count() as f64 / diffs.len() as f64;
    let reported = json["fraction_above_1_255"].as_f64().unwrap();
    assert!(reported > 0.0);
    assert!((reported - over1).abs() < 0.01, "{reported} vs {over1}");

    let of = |c: Class| diffs.iter().filter(move |p| p.0 == c).map(|p| p.1);
    let count = |c: Class| of(c).count();
    assert!(
        count(Class::Shadow) > 500,
        "{} shadow pixels",
        count(Class::Shadow)
    );

    // Off the floor the two modes agree exactly: spheres are shaded per hit in every mode and
    // this one casts no shadow on itself; the background is the background.
    for c in [Class::Sphere, Class::Background] {
        let exact = of(c).filter(|&d| d == 0.0).count();
        assert!(
            exact * 1000 >= count(c) * 998,
            "{c:?}: {exact} of {} equal",
            count(c)
        );
    }

    // The largest differences are shadow pixels: ray-traced shadows OpenGL does not have.
    let top: Vec<Class> = diffs
        .iter()
        .filter(|p| p.1 >= 0.9 * max)
        .map(|p| p.0)
        .collect();
    let in_shadow = top
        .iter()
        .filter(|&&c| c == Class::Shadow || c == Class::Edge)
        .count();
    assert!(
        in_shadow * 100 >= top.len() * 95,
        "{in_shadow} of the {} largest differences in the shadow",
        top.len()
    );
    // And nearly every shadow pixel is among the large differences.
    let shadow_large = of(Class::Shadow).filter(|&d| d >= 0.5 * max).count();
    assert!(shadow_large * 100 >= count(Class::Shadow) * 98);
    let mean = |c: Class| of(c).sum::<f64>() / count(c) as f64;
    assert!(
        mean(Class::Shadow) > 1.4 * mean(Class::Lit),
        "shadow {} vs lit floor {}",
        mean(Class::Shadow),
        mean(Class::Lit)
    );
}
