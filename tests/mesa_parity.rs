//! OpenGL parity: whitted's gouraud / flat_provoking / flat modes against Mesa's fixed-function
//! pipeline (Debian's OSMesa), pixel by pixel.
//!
//! MEASUREMENTS
//!
//! Run with `cargo test --features mesa --test mesa_parity -- --nocapture` (needs libOSMesa:
//! `apt-get install libosmesa6-dev`); without the feature this file compiles to nothing.
#![cfg(feature = "mesa")]

mod common;
#[path = "mesa/gl.rs"]
mod gl;
#[path = "mesa/meshes.rs"]
mod meshes;

use glam::Vec3;
use whitted_render::output::quantize;
use whitted_scene::*;

/// SplitMix64: a fixed seed gives the same cases on every machine.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    fn f(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.f()
    }
    fn chance(&mut self, p: f32) -> bool {
        self.f() < p
    }
    fn below(&mut self, n: u32) -> u32 {
        (self.next_u64() % u64::from(n)) as u32
    }
    fn color(&mut self, lo: f32, hi: f32) -> Vec3 {
        Vec3::new(self.range(lo, hi), self.range(lo, hi), self.range(lo, hi))
    }
    /// A uniformly distributed unit vector.
    fn unit(&mut self) -> Vec3 {
        loop {
            let v = Vec3::new(
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
            );
            let l = v.length();
            if l > 0.1 && l <= 1.0 {
                return v / l;
            }
        }
    }
}

/// Which part of the scene space a case's camera and lights live in.
#[derive(Clone, Copy, PartialEq)]
enum View {
    /// Outside the bounding sphere, looking at it.
    Outside,
    /// Inside a closed mesh, looking at its inner (back) faces.
    Inside,
}

/// A case: the scene (whitted's input, and what GL draws) and the clip planes GL needs.
struct Case {
    name: String,
    scene: Scene,
    near: f64,
    far: f64,
}

fn random_face(rng: &mut Rng) -> FaceMaterial {
    FaceMaterial {
        ambient: rng.color(0.0, 0.6),
        diffuse: rng.color(0.0, 1.0),
        specular: if rng.chance(0.8) {
            rng.color(0.0, 1.0)
        } else {
            Vec3::ZERO
        },
        emission: if rng.chance(0.4) {
            rng.color(0.0, 0.3)
        } else {
            Vec3::ZERO
        },
        shininess: if rng.chance(0.1) {
            0.0
        } else {
            rng.range(1.0, 128.0)
        },
    }
}

fn random_light(rng: &mut Rng, center: Vec3, radius: f32, n: usize, view: View) -> Light {
    let scale = 1.2 / (n as f32).sqrt();
    let mut light = Light {
        ambient: rng.color(0.0, 0.3) * scale,
        diffuse: rng.color(0.1, 1.0) * scale,
        specular: rng.color(0.0, 1.0) * scale,
        ..Light::default()
    };
    let kind = rng.below(3);
    if kind == 0 {
        light.position = rng.unit().extend(0.0);
        return light;
    }
    let at = match view {
        View::Outside => center + rng.unit() * radius * rng.range(1.6, 4.0),
        View::Inside => center + rng.unit() * radius * rng.range(0.0, 0.6),
    };
    // w other than 1 now and then: the light sits at (x, y, z) / w.
    let w = [1.0, 1.0, 1.0, 2.0, 0.5][rng.below(5) as usize];
    light.position = (at * w).extend(w);
    light.attenuation = match rng.below(5) {
        0 => [1.0, 0.0, 0.0],
        1 => [0.0, 0.0, rng.range(0.05, 0.5)],
        2 => [rng.range(0.2, 1.0), rng.range(0.0, 0.4), 0.0],
        _ => [
            rng.range(0.2, 1.0),
            rng.range(0.0, 0.3),
            rng.range(0.0, 0.2),
        ],
    };
    if kind == 2 {
        let aim = center + rng.unit() * radius * rng.range(0.0, 0.5) - at;
        light.spot_direction = aim.normalize_or(Vec3::NEG_Z);
        light.spot_cutoff = if rng.chance(0.15) {
            90.0
        } else {
            rng.range(10.0, 70.0)
        };
        light.spot_exponent = if rng.chance(0.3) {
            0.0
        } else {
            rng.range(0.0, 40.0)
        };
    }
    light
}

/// A random case around `meshes` (every mesh gets its own random material).
#[allow(clippy::too_many_arguments)]
fn random_case(
    rng: &mut Rng,
    name: &str,
    meshes: Vec<Mesh>,
    shading: ShadingMode,
    two_sided: bool,
    distinct_back: bool,
    view: View,
    size: (u32, u32),
) -> Case {
    let (center, radius) = {
        let all = Mesh {
            positions: meshes.iter().flat_map(|m| m.positions.clone()).collect(),
            ..Mesh::default()
        };
        meshes::bounds(&all)
    };
    let n_lights = 1 + rng.below(8) as usize;
    let lights = (0..n_lights)
        .map(|_| random_light(rng, center, radius, n_lights, view))
        .collect::<Vec<_>>();
    let materials = meshes
        .iter()
        .map(|_| {
            let front = random_face(rng);
            Material {
                name: String::from("m"),
                ambient: front.ambient,
                diffuse: front.diffuse,
                specular: front.specular,
                emission: front.emission,
                shininess: front.shininess,
                back: distinct_back.then(|| random_face(rng)),
                ..Material::default()
            }
        })
        .collect::<Vec<_>>();
    let fov_y = rng.range(25.0, 60.0);
    let (eye, look_at) = match view {
        View::Outside => {
            // Far enough that the bounding sphere fits the view, sometimes closer (cropped).
            let fit = radius / (fov_y.to_radians() / 2.0).sin();
            let eye = center + rng.unit() * fit * rng.range(0.8, 1.6);
            (eye, center + rng.unit() * radius * rng.range(0.0, 0.3))
        }
        View::Inside => {
            let eye = center + rng.unit() * radius * rng.range(0.0, 0.5);
            (eye, eye + rng.unit())
        }
    };
    let forward = (look_at - eye).normalize();
    let up = loop {
        let up = rng.unit();
        if up.cross(forward).length() > 0.3 {
            break up;
        }
    };
    let dist = (eye - center).length();
    let far = f64::from(dist + 2.0 * radius) * 1.5;
    let near = match view {
        View::Outside => f64::from((dist - radius).max(0.0) * 0.5).max(far * 1e-4),
        View::Inside => far * 1e-4,
    };
    let local_viewer = rng.chance(0.5);
    let scene = Scene {
        camera: Camera {
            eye,
            look_at,
            up,
            fov_y,
        },
        image: ImageSettings {
            width: size.0,
            height: size.1,
            background: rng.color(0.0, 0.2),
            encoding: Encoding::Linear,
            samples: 1,
        },
        lighting: Lighting {
            ambient: rng.color(0.0, 0.4),
            local_viewer,
            two_sided,
            shading,
            shadows: false,
            max_depth: 1,
            ..Lighting::default()
        },
        lights,
        materials,
        objects: meshes
            .into_iter()
            .enumerate()
            .map(|(i, m)| Object {
                shape: Shape::Mesh(m),
                material: MaterialId(i as u32),
            })
            .collect(),
    };
    let name = format!(
        "{name} {} {}{} {}L {}",
        match shading {
            ShadingMode::Flat => "flat",
            ShadingMode::FlatProvoking => "flat_prov",
            ShadingMode::Gouraud => "gouraud",
            ShadingMode::Phong => "phong",
        },
        if two_sided { "2side" } else { "1side" },
        if distinct_back { "+back" } else { "" },
        n_lights,
        if local_viewer { "local" } else { "infinite" },
    );
    Case {
        name,
        scene,
        near,
        far,
    }
}

/// The agreement of one case.
struct Outcome {
    name: String,
    /// Pixels covered in both images.
    both: usize,
    /// Pixels covered in one only.
    coverage_mismatch: usize,
    /// Covered-in-both pixels whose largest channel difference is <= 1 level.
    within_one: usize,
    /// Histogram of the largest channel difference: 0, 1, 2, 3..=7, >= 8.
    histogram: [usize; 5],
    max_diff: u8,
}

impl Outcome {
    fn fraction(&self) -> f64 {
        if self.both == 0 {
            1.0
        } else {
            self.within_one as f64 / self.both as f64
        }
    }
}

fn compare(case: &Case) -> Outcome {
    let fb = common::render(&case.scene);
    let glimg = gl::render(&case.scene, case.near, case.far);
    static RENDERER: std::sync::Once = std::sync::Once::new();
    RENDERER.call_once(|| eprintln!("GL_RENDERER: {}", glimg.renderer));
    let enc = case.scene.image.encoding;
    let mut out = Outcome {
        name: case.name.clone(),
        both: 0,
        coverage_mismatch: 0,
        within_one: 0,
        histogram: [0; 5],
        max_diff: 0,
    };
    let mut diff_image = Vec::new();
    for (i, c) in fb.color.iter().enumerate() {
        let ours = fb.depth[i] > 0.0;
        let theirs = glimg.depth[i] < 1.0;
        let q = [quantize(c.x, enc), quantize(c.y, enc), quantize(c.z, enc)];
        let g = glimg.rgba[i];
        if ours != theirs {
            out.coverage_mismatch += 1;
            diff_image.push([0, 0, 255]);
            continue;
        }
        if !ours {
            diff_image.push([0, 0, 0]);
            continue;
        }
        out.both += 1;
        let d = (0..3).map(|k| q[k].abs_diff(g[k])).max().unwrap();
        out.max_diff = out.max_diff.max(d);
        if d <= 1 {
            out.within_one += 1;
        }
        out.histogram[match d {
            0 => 0,
            1 => 1,
            2 => 2,
            3..=7 => 3,
            _ => 4,
        }] += 1;
        diff_image.push(if d <= 1 {
            [40, 40, 40]
        } else {
            [255, d.saturating_mul(16), 0]
        });
    }
    if let Some(dir) = std::env::var_os("MESA_PARITY_DUMP") {
        let dir = std::path::Path::new(&dir);
        std::fs::create_dir_all(dir).unwrap();
        let stem: String = case
            .name
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .collect();
        let (w, h) = (case.scene.image.width, case.scene.image.height);
        let ppm = |name: &str, px: &mut dyn Iterator<Item = [u8; 3]>| {
            let mut bytes = format!("P6\n{w} {h}\n255\n").into_bytes();
            for p in px {
                bytes.extend_from_slice(&p);
            }
            std::fs::write(dir.join(format!("{stem}.{name}.ppm")), bytes).unwrap();
        };
        ppm(
            "whitted",
            &mut fb
                .color
                .iter()
                .map(|c| [c.x, c.y, c.z].map(|v| quantize(v, enc))),
        );
        ppm("mesa", &mut glimg.rgba.iter().map(|p| [p[0], p[1], p[2]]));
        ppm("diff", &mut diff_image.into_iter());
    }
    out
}

/// Every case, from one fixed seed.
fn cases() -> Vec<Case> {
    use ShadingMode::{Flat, FlatProvoking, Gouraud};
    let mut rng = Rng(0x5EED_0F_0E4E_61);
    let mut cases = Vec::new();
    let sq = (128, 128);
    let wide = (160, 112);
    let smooth = [Gouraud, FlatProvoking];

    // A tessellated sphere with exact normals, and the same with computed normals.
    for k in 0..6 {
        let shading = smooth[k % 2];
        let two = k >= 3;
        let mesh = meshes::uv_sphere(Vec3::ZERO, 1.0, 32, 16, true);
        let size = if k == 5 { wide } else { sq };
        cases.push(random_case(
            &mut rng, "sphere", vec![mesh], shading, two, two, View::Outside, size,
        ));
    }
    for k in 0..2 {
        let mesh = meshes::uv_sphere(Vec3::new(0.5, -0.2, 0.1), 1.3, 20, 12, false);
        cases.push(random_case(
            &mut rng,
            "sphere(computed normals)",
            vec![mesh],
            smooth[k % 2],
            false,
            false,
            View::Outside,
            sq,
        ));
    }
    // Inside a sphere: every visible face is a back face.
    for k in 0..4 {
        let mesh = meshes::uv_sphere(Vec3::ZERO, 2.0, 32, 16, true);
        let two = k != 1;
        cases.push(random_case(
            &mut rng,
            "inside sphere",
            vec![mesh],
            smooth[k % 2],
            two,
            two && k != 2,
            View::Inside,
            sq,
        ));
    }
    // A torus.
    for k in 0..5 {
        let mesh = meshes::torus(1.0, 0.4, 40, 20);
        let two = k >= 3;
        cases.push(random_case(
            &mut rng,
            "torus",
            vec![mesh],
            smooth[k % 2],
            two,
            two,
            View::Outside,
            if k == 4 { wide } else { sq },
        ));
    }
    // An open bumpy grid, seen from above and below (back faces).
    for k in 0..6 {
        let mesh = meshes::bumpy_grid(24, 0.25);
        let two = k % 3 != 0;
        cases.push(random_case(
            &mut rng,
            "bumpy grid",
            vec![mesh],
            smooth[k % 2],
            two,
            two && k != 4,
            View::Outside,
            sq,
        ));
    }
    // Faceted meshes (vertex normals = facet normals): GL_FLAT against both flat modes, and
    // Gouraud.
    for (k, shading) in [Flat, FlatProvoking, Flat, Gouraud, Flat].into_iter().enumerate() {
        let base = if k % 2 == 0 {
            meshes::uv_sphere(Vec3::ZERO, 1.0, 12, 8, true)
        } else {
            meshes::torus(1.0, 0.45, 16, 8)
        };
        let two = k >= 2;
        cases.push(random_case(
            &mut rng,
            "faceted",
            vec![meshes::faceted(&base)],
            shading,
            two,
            two,
            View::Outside,
            sq,
        ));
    }
    // Two objects with different materials.
    for k in 0..2 {
        let grid = {
            let mut g = meshes::bumpy_grid(16, 0.1);
            for p in &mut g.positions {
                *p = *p * 2.0 - Vec3::new(0.0, 1.2, 0.0);
            }
            g
        };
        let ball = meshes::uv_sphere(Vec3::ZERO, 0.8, 24, 12, true);
        cases.push(random_case(
            &mut rng,
            "ball over grid",
            vec![grid, ball],
            smooth[k % 2],
            true,
            true,
            View::Outside,
            sq,
        ));
    }
    // The external models, when the shared folder is there.
    let models = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/external/models");
    for (file, count) in [("suzanne.obj", 4), ("spot.obj", 3)] {
        let path = models.join(file);
        if !path.exists() {
            eprintln!("skipping {file}: {} not found", path.display());
            continue;
        }
        let parts = load_obj(&path).expect("model loads");
        let meshes: Vec<Mesh> = parts.into_iter().map(|(m, _)| m).collect();
        for k in 0..count {
            let two = k >= 2;
            cases.push(random_case(
                &mut rng,
                file,
                meshes.clone(),
                smooth[k % 2],
                two,
                two,
                View::Outside,
                sq,
            ));
        }
    }
    cases
}

#[test]
fn whitted_matches_mesa_fixed_function() {
    let cases = cases();
    let mut outcomes = Vec::new();
    for case in &cases {
        let o = compare(case);
        eprintln!(
            "{:<48} covered {:>6}  within 1: {:>8.4}%  hist [0,1,2,3-7,8+] {:?}  max {:>3}  coverage mismatch {}",
            o.name,
            o.both,
            100.0 * o.fraction(),
            o.histogram,
            o.max_diff,
            o.coverage_mismatch
        );
        outcomes.push(o);
    }
    let mut fractions: Vec<f64> = outcomes.iter().map(Outcome::fraction).collect();
    fractions.sort_by(f64::total_cmp);
    eprintln!(
        "{} cases: within 1 level min {:.4}% median {:.4}%",
        fractions.len(),
        100.0 * fractions[0],
        100.0 * fractions[fractions.len() / 2]
    );
    let failed: Vec<&Outcome> = outcomes
        .iter()
        .filter(|o| o.fraction() < 0.999 || o.both < 500)
        .collect();
    assert!(
        failed.is_empty(),
        "cases below 99.9% within one level (or nearly empty): {:?}",
        failed
            .iter()
            .map(|o| format!("{}: {:.4}% of {}", o.name, 100.0 * o.fraction(), o.both))
            .collect::<Vec<_>>()
    );
}
