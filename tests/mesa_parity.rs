//! OpenGL parity: whitted's gouraud / flat_provoking / flat modes against Mesa's fixed-function
//! pipeline (Debian 12's OSMesa 22.3, renderer "llvmpipe (LLVM 15.0.6, 256 bits)"), pixel by
//! pixel.
//!
//! Run: `cargo test --features mesa --test mesa_parity -- --nocapture` (needs libOSMesa:
//! `apt-get install libosmesa6-dev`; `.ci/run` installs it and always runs this). Without the
//! feature this file compiles to nothing. `MESA_PARITY_DUMP=dir` writes each case's whitted,
//! Mesa and difference images as PPM.
//!
//! Both sides get the same triangles (positions, per-vertex normals, winding), lights
//! (positions and spot directions set with the view matrix current, so world space),
//! materials (GL_FRONT_AND_BACK, then GL_BACK when the material has a back), light model and
//! a gluLookAt + gluPerspective camera whose matrices are computed here in f64. whitted renders
//! with shadows off, depth 1, one sample, linear encoding; its colours are quantised with
//! `whitted_render::output::quantize` and compared with GL's bytes over the pixels both cover.
//! 80 cases from four seeds: a UV sphere (exact and computed normals, seen from outside and from
//! inside with every visible face a back face), a torus, an open bumpy grid seen from above and
//! below, faceted meshes (vertex normals = facet normals: GL_FLAT against both `flat` and
//! `flat_provoking`), a ball over a grid (two materials), suzanne.obj and spot.obj from
//! ../shared/external/models when present, a random mix; 1..=8 directional, point and spot
//! lights with constant / linear / quadratic attenuation and w other than 1, emission, local
//! and infinite viewers, one- and two-sided lighting with distinct back materials, random up
//! vectors, square and 160x112 images, plus bright lights whose attenuation is 2e-4..3e-3;
//! and, from a seed of their own, six spheres with random vertex colours drawn through
//! glColorMaterial(GL_FRONT_AND_BACK, mode), each mode at least once, Gouraud and flat; and
//! from another, twelve textured spheres (a random 32 x 16 texture uploaded with its whole
//! mipmap chain by glTexImage2D as GL_RGBA16, glTexEnv GL_MODULATE) for each filter
//! (GL_NEAREST, GL_LINEAR, GL_LINEAR_MIPMAP_LINEAR), GL_REPEAT and GL_CLAMP_TO_EDGE, and
//! GL_SINGLE_COLOR and GL_SEPARATE_SPECULAR_COLOR, Gouraud and flat.
//!
//! MEASURED (llvmpipe; fractions of the pixels covered by both within one 8-bit level):
//! - Textures (2026-12-21): GL_NEAREST and GL_LINEAR cases 99.937 % to 100 %, every larger
//!   difference an edge tie; mipmapped cases 99.11 % to 99.93 % (held to 99 %): whitted's
//!   level comes from the exact derivatives of the texture coordinates at the pixel centre
//!   (eye-ray differentials), llvmpipe's from differences across its 2 x 2 pixel quads, which
//!   differ where the mapping bends (near the poles and across triangle edges, up to 113
//!   levels at the pole of one case).
//! - All 68 cases: min 99.906 %, median 100 % (2026-12-21); the six vertex-colour cases
//!   99.979 % to 100 %, every larger difference an edge tie. Before the grids were made
//!   coarser (24 and 20 cells a side, now 16 and 14): gouraud (32 cases) min 99.960 %;
//!   flat_provoking (24) min 99.869 %; flat vs GL_FLAT on faceted meshes (6) min 99.972 %.
//!   Coverage differs on at most 2 pixels per case.
//! - Every pixel more than one level apart has its centre within 0.0017 px of a projected
//!   triangle edge: llvmpipe snaps vertices to 1/256 pixel, so pixels that close to an edge
//!   are owned by one triangle in GL and its neighbour in whitted (or the other way). With
//!   flat shading that is a whole face-to-face colour step (up to 122 levels measured); with
//!   Gouraud it shows only at silhouettes over other surfaces and at seams where vertices are
//!   duplicated. On dense flat-shaded meshes these ties reach 0.13 % of a 128x128 image, so
//!   the grids are coarse enough for the bar, asserted per case: every difference
//!   > 1 level is such a tie, and >= 99.9 % of the pixels are within one level.
//! - One-level differences: rounding ties (e.g. 0.3 * 255 = 76.5: whitted's f32 0.3 rounds up,
//!   Mesa gives 76) and f32 arithmetic order; a few pixels per case.
//! - No light skipping: lights with attenuation down to 2e-4 and colour 60 agree (llvmpipe's
//!   generated fixed-function shader has no old-TNL 1e-3 cutoff).
//! - Mesa quirk, shininess 0: with material shininess 0 and a positional light that has
//!   attenuation other than (1, 0, 0) or a spot cone, Mesa's specular factor is
//!   (N.L)^(N.L) instead of the specification's (N.H)^0 = 1 (directional lights and plain
//!   point lights give 1). Measured up to 15 levels in `mesa_shininess_zero_quirk` (and whole
//!   cases at 20 % agreement before the workaround). whitted keeps the specification; the
//!   random cases give a shininess-0 specular material only unattenuated non-spot positional
//!   lights, and `mesa_shininess_zero_quirk` pins both behaviours.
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
///
/// The one generator not yet on tests/common/rng.rs: the cases that stream makes fail 5 of
/// 62 (4 only the 99.9 % bar, through edge-ownership ties on small or dense flat-shaded
/// images; 1, "mix torus flat_prov 2side+back 4L local", through a new face of the
/// shininess-0 quirk: a front shininess of 0 with a back material of another shininess makes
/// Mesa's front colour depend on the back shininess). The generator must avoid that before
/// the stream can change.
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
    /// Outside, above or below an open sheet in the xz plane, never edge-on to it.
    Sheet,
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
        View::Outside | View::Sheet => center + rng.unit() * radius * rng.range(1.6, 4.0),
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
    // Mesa quirk (see the module docs and `mesa_shininess_zero_quirk`): a shininess-0 face
    // with specular gets (N.L)^(N.L) instead of 1 from attenuated or spot lights. Such faces
    // keep their lights, made unattenuated non-spots, so the rest of the case stays compared.
    let quirky = |f: &FaceMaterial| f.shininess == 0.0 && f.specular != Vec3::ZERO;
    let mut lights = lights;
    if materials
        .iter()
        .any(|m| quirky(&m.front_face()) || m.back.as_ref().is_some_and(quirky))
    {
        for l in lights.iter_mut().filter(|l| !l.is_directional()) {
            l.attenuation = [1.0, 0.0, 0.0];
            l.spot_cutoff = 180.0;
        }
    }
    let fov_y = rng.range(25.0, 60.0);
    let (eye, look_at) = match view {
        View::Outside | View::Sheet => {
            // Far enough that the bounding sphere fits the view, sometimes closer (cropped).
            let fit = radius / (fov_y.to_radians() / 2.0).sin();
            let dir = loop {
                let d = rng.unit();
                if view == View::Outside || d.y.abs() > 0.4 {
                    break d;
                }
            };
            let eye = center + dir * fit * rng.range(0.8, 1.6);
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
        View::Outside | View::Sheet => f64::from((dist - radius).max(0.0) * 0.5).max(far * 1e-4),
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
        origin: glam::DVec3::ZERO,
        headlight: false,
        materials,
        objects: meshes
            .into_iter()
            .enumerate()
            .map(|(i, m)| Object {
                shape: Shape::Mesh(m),
                material: MaterialId(i as u32),
            })
            .collect(),
        textures: Vec::new(),
        warnings: Vec::new(),
        animation: None,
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
    /// Over the pixels more than one level apart: the largest distance, in pixels, from the
    /// pixel centre to the nearest projected triangle edge (an edge-ownership tie explains a
    /// difference only where this is tiny).
    worst_edge_px: f64,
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
        worst_edge_px: 0.0,
    };
    let edges = ScreenEdges::new(case);
    let w = case.scene.image.width as usize;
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
        } else {
            let p = [(i % w) as f64 + 0.5, (i / w) as f64 + 0.5];
            out.worst_edge_px = out.worst_edge_px.max(edges.nearest(p));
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

/// Every triangle edge of a case projected to the window (pixels from the top-left corner) by
/// the same f64 gluLookAt and gluPerspective matrices GL is given.
struct ScreenEdges(Vec<([f64; 2], [f64; 2])>);

impl ScreenEdges {
    fn new(case: &Case) -> ScreenEdges {
        let scene = &case.scene;
        let (w, h) = (f64::from(scene.image.width), f64::from(scene.image.height));
        let cam = &scene.camera;
        let p = gl::perspective(f64::from(cam.fov_y), w / h, case.near, case.far);
        let v = gl::look_at(
            cam.eye.as_dvec3().to_array(),
            cam.look_at.as_dvec3().to_array(),
            cam.up.as_dvec3().to_array(),
        );
        let (p, v) = (
            glam::DMat4::from_cols_array(&p),
            glam::DMat4::from_cols_array(&v),
        );
        let m = p * v;
        let project = |q: Vec3| {
            let c = m * q.as_dvec3().extend(1.0);
            (c.w > 0.0).then(|| [(c.x / c.w + 1.0) * 0.5 * w, (1.0 - c.y / c.w) * 0.5 * h])
        };
        let mut edges = Vec::new();
        for object in &scene.objects {
            let Shape::Mesh(mesh) = &object.shape else {
                continue;
            };
            for tri in &mesh.indices {
                let q = tri.map(|i| project(mesh.positions[i as usize]));
                if let [Some(a), Some(b), Some(c)] = q {
                    edges.extend([(a, b), (b, c), (c, a)]);
                }
            }
        }
        ScreenEdges(edges)
    }

    /// Distance from `p` to the nearest edge segment.
    fn nearest(&self, p: [f64; 2]) -> f64 {
        self.0
            .iter()
            .map(|&(a, b)| {
                let (ab, ap) = ([b[0] - a[0], b[1] - a[1]], [p[0] - a[0], p[1] - a[1]]);
                let len2 = ab[0] * ab[0] + ab[1] * ab[1];
                let t = if len2 > 0.0 {
                    ((ap[0] * ab[0] + ap[1] * ab[1]) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let (dx, dy) = (ap[0] - t * ab[0], ap[1] - t * ab[1]);
                (dx * dx + dy * dy).sqrt()
            })
            .fold(f64::INFINITY, f64::min)
    }
}

/// Every case, from one fixed seed.
fn cases() -> Vec<Case> {
    use ShadingMode::{Flat, FlatProvoking, Gouraud};
    let mut rng = Rng(0x5EED_0F0E_4E61);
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
            &mut rng,
            "sphere",
            vec![mesh],
            shading,
            two,
            two,
            View::Outside,
            size,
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
        let mesh = meshes::bumpy_grid(16, 0.25);
        let two = k % 3 != 0;
        cases.push(random_case(
            &mut rng,
            "bumpy grid",
            vec![mesh],
            smooth[k % 2],
            two,
            two && k != 4,
            View::Sheet,
            sq,
        ));
    }
    // Faceted meshes (vertex normals = facet normals): GL_FLAT against both flat modes, and
    // Gouraud.
    for (k, shading) in [Flat, FlatProvoking, Flat, Gouraud, Flat]
        .into_iter()
        .enumerate()
    {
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
    // Old Mesa TNL skipped a light whose attenuation factor fell below 1e-3. Bright lights
    // (colour 60) far enough away that the factor is 2e-4 .. 3e-3 make that visible: skipped,
    // they would take up to ~0.1 (25 levels) off the image.
    {
        let mesh = meshes::uv_sphere(Vec3::ZERO, 1.0, 32, 16, true);
        let mut case = random_case(
            &mut rng,
            "dim bright lights",
            vec![mesh],
            Gouraud,
            false,
            false,
            View::Outside,
            sq,
        );
        let count = case.scene.lights.len().max(3);
        case.scene.lights = (0..count)
            .map(|i| {
                let dir = rng.unit();
                let distance = 2.0 + i as f32;
                Light {
                    position: (dir * distance).extend(1.0),
                    ambient: Vec3::splat(rng.range(0.0, 20.0)),
                    diffuse: rng.color(20.0, 60.0),
                    specular: rng.color(0.0, 60.0),
                    // 1 / (k2 d^2) from about 3e-3 down to 2e-4 across the sphere.
                    attenuation: [0.0, 0.0, rng.range(40.0, 120.0) / (distance * distance)],
                    ..Light::default()
                }
            })
            .collect();
        case.name = format!("dim bright lights gouraud 1side {count}L");
        cases.push(case);
    }
    // A random mix: any mesh, any of the three modes, either sidedness.
    for _ in 0..24 {
        let pick = rng.below(5);
        let mesh = match pick {
            0 => meshes::uv_sphere(Vec3::ZERO, 1.0, 24, 12, rng.chance(0.5)),
            1 => meshes::torus(1.0, rng.range(0.2, 0.6), 32, 16),
            2 => meshes::bumpy_grid(14, rng.range(0.05, 0.4)),
            3 => meshes::faceted(&meshes::uv_sphere(Vec3::ZERO, 1.0, 10, 6, true)),
            _ => meshes::faceted(&meshes::torus(1.0, 0.4, 14, 7)),
        };
        let shading = match (pick >= 3, rng.below(3)) {
            (true, 0) => Flat,
            (_, 1) => FlatProvoking,
            _ => Gouraud,
        };
        let two = rng.chance(0.5);
        let back = two && rng.chance(0.7);
        let size = if rng.chance(0.25) { wide } else { sq };
        let view = if pick == 2 {
            View::Sheet
        } else {
            View::Outside
        };
        let name = [
            "mix sphere",
            "mix torus",
            "mix grid",
            "mix faceted sphere",
            "mix faceted torus",
        ][pick as usize];
        cases.push(random_case(
            &mut rng,
            name,
            vec![mesh],
            shading,
            two,
            back,
            view,
            size,
        ));
    }
    // Vertex colours through glColorMaterial, every mode, from a stream of their own so the
    // cases above keep theirs.
    let mut colors = Rng(0xC010_4ED0_7E55);
    for (k, mode) in [
        ColorMaterial::AmbientAndDiffuse,
        ColorMaterial::Diffuse,
        ColorMaterial::Ambient,
        ColorMaterial::Specular,
        ColorMaterial::Emission,
        ColorMaterial::AmbientAndDiffuse,
    ]
    .into_iter()
    .enumerate()
    {
        let mut mesh = meshes::uv_sphere(Vec3::ZERO, 1.0, 24, 12, k % 2 == 0);
        mesh.colors = (0..mesh.positions.len())
            .map(|_| colors.color(0.0, 1.0))
            .collect();
        let two = k >= 3;
        let mut case = random_case(
            &mut colors,
            &format!("vertex colours {}", mode.name()),
            vec![mesh],
            smooth[k % 2],
            two,
            two,
            View::Outside,
            sq,
        );
        for m in &mut case.scene.materials {
            m.color_material = mode;
            // A vertex colour can make a specular term where the material had none: keep
            // shininess off 0, away from Mesa's quirk (module docs).
            for shininess in [&mut m.shininess]
                .into_iter()
                .chain(m.back.as_mut().map(|b| &mut b.shininess))
            {
                if *shininess == 0.0 {
                    *shininess = 16.0;
                }
            }
        }
        cases.push(case);
    }
    // Textures through glTexImage2D and GL_MODULATE, every filter, both colour controls, from
    // a stream of their own.
    let mut texturing = Rng(0x7E87_0BE5_0A11);
    let filters = [Filter::Nearest, Filter::Linear, Filter::Mipmap];
    for k in 0..12 {
        let filter = filters[k % 3];
        let control = if k / 3 % 2 == 0 {
            ColorControl::Single
        } else {
            ColorControl::Separate
        };
        let shading = smooth[k / 6];
        let mesh = meshes::uv_sphere(Vec3::ZERO, 1.0, 24, 12, true);
        let mut case = random_case(
            &mut texturing,
            &format!(
                "texture {} {}",
                filter.name(),
                if control == ColorControl::Single {
                    "single"
                } else {
                    "separate"
                }
            ),
            vec![mesh],
            shading,
            false,
            false,
            View::Outside,
            sq,
        );
        let (w, h) = (32u32, 16u32);
        let texels = (0..w * h)
            .map(|_| {
                let c = texturing.color(0.0, 1.0);
                [c.x, c.y, c.z, 1.0].map(|v| (v * 65535.0).round() as u16)
            })
            .collect();
        let texture = Texture::from_texels("random".into(), false, w, h, texels);
        case.scene.textures = vec![std::sync::Arc::new(texture)];
        case.scene.lighting.color_control = control;
        for m in &mut case.scene.materials {
            m.maps.diffuse = Some(TextureMap {
                filter,
                wrap: if k % 2 == 0 {
                    Wrap::Repeat
                } else {
                    Wrap::ClampToEdge
                },
                ..TextureMap::new(TextureId(0))
            });
        }
        cases.push(case);
    }
    // The external models, when the shared folder is there.
    for (file, count) in [("suzanne.obj", 4), ("spot.obj", 3)] {
        let Some(path) = common::external(
            &format!("models/{file}"),
            "its cases of whitted_matches_mesa_fixed_function",
        ) else {
            continue;
        };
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

/// A pixel more than one level apart must have its centre this close to a projected triangle
/// edge: llvmpipe snaps vertices to 1/256 pixel, moving edges by at most ~0.003 px, so which
/// triangle owns such a pixel is a tie the two rasterizers may break differently.
const MAX_EDGE_PX: f64 = 0.01;

#[test]
fn whitted_matches_mesa_fixed_function() {
    let cases = cases();
    let mut outcomes = Vec::new();
    for case in &cases {
        let o = compare(case);
        eprintln!(
            "{:<48} covered {:>6}  within 1: {:>8.4}%  hist [0,1,2,3-7,8+] {:?}  max {:>3}  coverage mismatch {}  worst edge dist {:.4} px",
            o.name,
            o.both,
            100.0 * o.fraction(),
            o.histogram,
            o.max_diff,
            o.coverage_mismatch,
            o.worst_edge_px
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
    // Every case: every pixel more than one level apart is an edge-ownership tie (centre
    // within MAX_EDGE_PX of a projected triangle edge), and >= 99.9% of the pixels covered in
    // both are within one level (see the module docs).
    // Mipmapped cases: the level differs where llvmpipe's per-quad differences differ from
    // the exact derivatives (module docs); they are held to 99 % within one level.
    let mipmapped = |o: &&Outcome| o.name.contains("mipmap");
    let failed: Vec<&Outcome> = outcomes
        .iter()
        .filter(|o| !mipmapped(o))
        .filter(|o| o.both < 500 || o.worst_edge_px > MAX_EDGE_PX || o.fraction() < 0.999)
        .chain(
            outcomes
                .iter()
                .filter(mipmapped)
                .filter(|o| o.both < 500 || o.fraction() < 0.99),
        )
        .collect();
    assert!(
        failed.is_empty(),
        "cases below 99.9% within one level, nearly empty, or with a difference away from \
         every triangle edge: {:?}",
        failed
            .iter()
            .map(|o| format!(
                "{}: {:.4}% of {}, worst edge distance {:.4} px",
                o.name,
                100.0 * o.fraction(),
                o.both,
                o.worst_edge_px
            ))
            .collect::<Vec<_>>()
    );
}

/// The one lighting difference found: with material shininess 0 and a positional light that
/// has attenuation or a spot cone, Mesa 22.3's fixed-function program gives the specular
/// factor (N.L)^(N.L) instead of GL's (N.H)^0 = 1 (directional and unattenuated non-spot
/// lights give 1). whitted follows the specification; this pins both so a change on either
/// side shows.
#[test]
fn mesa_shininess_zero_quirk() {
    let mut worst = 0.0f32;
    for (local, attenuated, c) in [
        (false, false, 0.3679f32),
        (true, false, 0.6),
        (false, true, 0.3679),
        (true, true, 0.6),
        (false, true, 0.9),
    ] {
        let s = (1.0 - c * c).sqrt();
        let mesh = Mesh {
            positions: vec![
                Vec3::new(-1.0, -1.0, 0.0),
                Vec3::new(1.0, -1.0, 0.0),
                Vec3::new(1.0, 1.0, 0.0),
                Vec3::new(-1.0, 1.0, 0.0),
            ],
            normals: vec![Vec3::Z; 4],
            indices: vec![[0, 1, 2], [0, 2, 3]],
            colors: Vec::new(),
            uvs: Vec::new(),
        };
        let light_at = Vec3::new(3.0 * s, 0.0, 3.0 * c);
        let light = Light {
            position: light_at.extend(1.0),
            diffuse: Vec3::ZERO,
            specular: Vec3::splat(0.3),
            attenuation: if attenuated {
                [1.0, 0.2, 0.0]
            } else {
                [1.0, 0.0, 0.0]
            },
            ..Light::default()
        };
        let scene = Scene {
            camera: Camera {
                eye: Vec3::new(0.0, 0.0, 3.0),
                look_at: Vec3::ZERO,
                up: Vec3::Y,
                fov_y: 30.0,
            },
            image: ImageSettings {
                width: 16,
                height: 16,
                background: Vec3::ZERO,
                encoding: Encoding::Linear,
                samples: 1,
            },
            lighting: Lighting {
                ambient: Vec3::ZERO,
                local_viewer: local,
                shading: ShadingMode::FlatProvoking,
                shadows: false,
                max_depth: 1,
                ..Lighting::default()
            },
            lights: vec![light],
            origin: glam::DVec3::ZERO,
            headlight: false,
            materials: vec![Material {
                ambient: Vec3::ZERO,
                diffuse: Vec3::ZERO,
                specular: Vec3::ONE,
                shininess: 0.0,
                ..Material::default()
            }],
            objects: vec![Object {
                shape: Shape::Mesh(mesh),
                material: MaterialId(0),
            }],
            textures: Vec::new(),
            warnings: Vec::new(),
            animation: None,
        };
        let fb = common::render(&scene);
        let g = gl::render(&scene, 0.1, 10.0);
        // Pixel (8, 8) lies in triangle [0, 1, 2]: flat colour lit at vertex 2 = (1, 1, 0).
        let i = 8 * 16 + 8;
        let vertex = Vec3::new(1.0, 1.0, 0.0);
        let d = (light_at - vertex).length();
        let n_dot_l = (light_at - vertex).z / d;
        let att = light.attenuation;
        let factor = 1.0 / (att[0] + att[1] * d + att[2] * d * d);
        let spec = 0.3 * factor;
        let mesa_model = if attenuated {
            spec * n_dot_l.powf(n_dot_l)
        } else {
            spec
        };
        let ours = f32::from(quantize(fb.color[i].x, Encoding::Linear));
        let theirs = f32::from(g.rgba[i][0]);
        eprintln!(
            "local {local} attenuated {attenuated} N.L {n_dot_l:.3}: whitted {ours} (spec {:.2}), \
             mesa {theirs} ((N.L)^(N.L) model {:.2})",
            255.0 * spec,
            255.0 * mesa_model
        );
        assert!(
            (ours - 255.0 * spec).abs() <= 0.51,
            "whitted follows GL's 0^0 = 1"
        );
        assert!(
            (theirs - 255.0 * mesa_model).abs() <= 1.0,
            "Mesa's shininess-0 specular no longer matches (N.L)^(N.L): update the docs"
        );
        if attenuated {
            worst = worst.max(ours - theirs);
        }
    }
    eprintln!("largest measured shininess-0 difference: {worst} levels");
}
