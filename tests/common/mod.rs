//! Independent references for the integration tests: the OpenGL 2.1 lighting equation and the
//! gluLookAt/gluPerspective pinhole, written again here in f64 from the specification, sharing no
//! code with the crates under test.
#![allow(dead_code)]

use glam::DVec3;

mod icosphere;
#[allow(unused_imports)]
pub use icosphere::icosphere;
mod rng;
#[allow(unused_imports)]
pub use rng::Rng;
mod external;
#[allow(unused_imports)]
pub use external::external;

/// A glLight, in f64.
#[derive(Clone, Copy, Debug)]
pub struct RefLight {
    pub position: [f64; 4],
    pub ambient: DVec3,
    pub diffuse: DVec3,
    pub specular: DVec3,
    pub spot_direction: DVec3,
    pub spot_exponent: f64,
    pub spot_cutoff: f64,
    pub attenuation: [f64; 3],
}

impl RefLight {
    /// OpenGL's GL_LIGHT0 defaults, at `position`.
    pub fn gl0(position: [f64; 4]) -> RefLight {
        RefLight {
            position,
            ambient: DVec3::ZERO,
            diffuse: DVec3::ONE,
            specular: DVec3::ONE,
            spot_direction: DVec3::new(0.0, 0.0, -1.0),
            spot_exponent: 0.0,
            spot_cutoff: 180.0,
            attenuation: [1.0, 0.0, 0.0],
        }
    }
}

/// A glMaterial, in f64.
#[derive(Clone, Copy, Debug)]
pub struct RefMaterial {
    pub ambient: DVec3,
    pub diffuse: DVec3,
    pub specular: DVec3,
    pub emission: DVec3,
    pub shininess: f64,
}

/// The OpenGL 2.1 vertex colour (section 2.14.1), unclamped. `to_viewer` is the unit V.
/// `visible(light_index)` says whether the light reaches the point (shadows).
pub fn gl_color(
    p: DVec3,
    n: DVec3,
    to_viewer: DVec3,
    m: &RefMaterial,
    lights: &[RefLight],
    global_ambient: DVec3,
    visible: impl Fn(usize) -> bool,
) -> DVec3 {
    let mut c = m.emission + m.ambient * global_ambient;
    for (i, l) in lights.iter().enumerate() {
        let (dir, att) = if l.position[3] == 0.0 {
            (
                DVec3::new(l.position[0], l.position[1], l.position[2]).normalize(),
                1.0,
            )
        } else {
            let lp = DVec3::new(l.position[0], l.position[1], l.position[2]) / l.position[3];
            let d = (lp - p).length();
            let [k0, k1, k2] = l.attenuation;
            ((lp - p) / d, 1.0 / (k0 + k1 * d + k2 * d * d))
        };
        let spot = if l.spot_cutoff == 180.0 {
            1.0
        } else {
            let cos = (-dir).dot(l.spot_direction.normalize());
            if cos < l.spot_cutoff.to_radians().cos() {
                0.0
            } else {
                cos.max(0.0).powf(l.spot_exponent)
            }
        };
        let ndl = n.dot(dir);
        let mut term = m.ambient * l.ambient;
        if ndl > 0.0 && visible(i) {
            term += m.diffuse * l.diffuse * ndl;
            let h = (dir + to_viewer).normalize();
            let nh = n.dot(h).max(0.0);
            let f = if m.shininess == 0.0 {
                1.0
            } else {
                nh.powf(m.shininess)
            };
            term += m.specular * l.specular * f;
        }
        c += att * spot * term;
    }
    c
}

/// Clamps each channel to [0, 1].
pub fn clamp01(c: DVec3) -> DVec3 {
    c.clamp(DVec3::ZERO, DVec3::ONE)
}

/// A camera as gluLookAt(eye, at, up) * gluPerspective(fov_y, w/h), in f64.
pub struct Glu {
    pub eye: DVec3,
    pub at: DVec3,
    pub up: DVec3,
    pub fov_y: f64,
    pub w: u32,
    pub h: u32,
}

/// The world-space direction through image point (x, y) (pixels from the top-left corner): the
/// inverse of the projection the rasterizer applies, evaluated in f64.
pub fn glu_ray(c: &Glu, x: f64, y: f64) -> DVec3 {
    let f = (c.at - c.eye).normalize();
    let s = f.cross(c.up).normalize();
    let u = s.cross(f);
    let t = (c.fov_y.to_radians() / 2.0).tan();
    let aspect = c.w as f64 / c.h as f64;
    let ndc_x = 2.0 * x / c.w as f64 - 1.0;
    let ndc_y = 1.0 - 2.0 * y / c.h as f64;
    (f + s * (ndc_x * t * aspect) + u * (ndc_y * t)).normalize()
}

/// Ray/sphere in f64: the nearest t > 0, and the discriminant's size relative to r^2 (small
/// near the silhouette).
pub fn ray_sphere(o: DVec3, d: DVec3, c: DVec3, r: f64) -> Option<(f64, f64)> {
    let oc = o - c;
    let b = oc.dot(d);
    let disc = b * b - (oc.dot(oc) - r * r);
    if disc < 0.0 {
        return None;
    }
    let sq = disc.sqrt();
    let t0 = -b - sq;
    let t1 = -b + sq;
    let t = if t0 > 0.0 { t0 } else { t1 };
    (t > 0.0).then_some((t, disc / (r * r)))
}

/// Ray/triangle in f64 (Möller-Trumbore, two-sided): t, u, v.
pub fn ray_triangle(o: DVec3, d: DVec3, a: DVec3, b: DVec3, c: DVec3) -> Option<(f64, f64, f64)> {
    let e1 = b - a;
    let e2 = c - a;
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-300 {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - a;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    (t > 0.0).then_some((t, u, v))
}

/// Reads a Wavefront OBJ's `v`, `vn` and triangular `f a//a b//b c//c` or `f a b c` lines by
/// hand (not through the loader under test).
pub fn read_obj(text: &str) -> (Vec<DVec3>, Vec<DVec3>, Vec<[usize; 3]>) {
    let mut v = Vec::new();
    let mut vn = Vec::new();
    let mut f = Vec::new();
    for line in text.lines() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => v.push(parse3(&mut it)),
            Some("vn") => vn.push(parse3(&mut it)),
            Some("f") => {
                let idx: Vec<usize> = it
                    .map(|t| t.split('/').next().unwrap().parse::<usize>().unwrap() - 1)
                    .collect();
                f.push([idx[0], idx[1], idx[2]]);
            }
            _ => {}
        }
    }
    (v, vn, f)
}

fn parse3<'a>(it: &mut impl Iterator<Item = &'a str>) -> DVec3 {
    let mut c = [0.0; 3];
    for slot in &mut c {
        *slot = it.next().unwrap().parse().unwrap();
    }
    DVec3::from(c)
}

/// Renders a scene through the library crates with default options, on all threads.
pub fn render(scene: &whitted_scene::Scene) -> whitted_render::framebuffer::Framebuffer {
    use std::sync::atomic::AtomicBool;
    let valid = scene.clone().validate().expect("a valid scene");
    let tracer = whitted_shade::Tracer::new(&valid, &whitted_accel::BuildOptions::default())
        .expect("scene traces");
    let camera = whitted_render::camera::CameraRays::new(
        &scene.camera,
        scene.image.width,
        scene.image.height,
    );
    let options = whitted_render::RenderOptions {
        samples: scene.image.samples,
        threads: None,
        ..Default::default()
    };
    let (fb, _stats) = whitted_render::render(
        &tracer,
        &camera,
        scene.image.width,
        scene.image.height,
        &options,
        &AtomicBool::new(false),
        |_, _| {},
    )
    .expect("render succeeds");
    fb
}

/// glam f32 to f64.
pub fn d(v: glam::Vec3) -> DVec3 {
    v.as_dvec3()
}

/// A rectangle mesh with corners `c`, `c + a`, `c + a + b`, `c + b`, front side along `a x b`.
pub fn quad(c: glam::Vec3, a: glam::Vec3, b: glam::Vec3) -> whitted_scene::Mesh {
    let n = a.cross(b).normalize();
    whitted_scene::Mesh {
        positions: vec![c, c + a, c + a + b, c + b],
        normals: vec![n; 4],
        indices: vec![[0, 1, 2], [0, 2, 3]],
        colors: Vec::new(),
        uvs: Vec::new(),
    }
}

/// A scene with no lights, black background, the camera given, and no objects yet.
pub fn empty_scene(
    eye: glam::Vec3,
    look_at: glam::Vec3,
    fov_y: f32,
    w: u32,
    h: u32,
) -> whitted_scene::Scene {
    use whitted_scene::*;
    Scene {
        camera: Camera {
            eye,
            look_at,
            up: glam::Vec3::Y,
            fov_y,
        },
        image: ImageSettings {
            width: w,
            height: h,
            background: glam::Vec3::ZERO,
            encoding: Encoding::Linear,
            samples: 1,
        },
        lighting: Lighting {
            ambient: glam::Vec3::ZERO,
            ..Lighting::default()
        },
        lights: Vec::new(),
        origin: glam::DVec3::ZERO,
        headlight: false,
        materials: Vec::new(),
        objects: Vec::new(),
        textures: Vec::new(),
        warnings: Vec::new(),
        animation: None,
    }
}

/// Adds a material and an object using it.
pub fn add(
    scene: &mut whitted_scene::Scene,
    shape: whitted_scene::Shape,
    material: whitted_scene::Material,
) {
    let id = whitted_scene::MaterialId(scene.materials.len() as u32);
    scene.materials.push(material);
    scene.objects.push(whitted_scene::Object {
        shape,
        material: id,
    });
}

/// A material that only emits `color`: its pixels show exactly `color`.
pub fn emitter(color: glam::Vec3) -> whitted_scene::Material {
    whitted_scene::Material {
        ambient: glam::Vec3::ZERO,
        diffuse: glam::Vec3::ZERO,
        emission: color,
        ..whitted_scene::Material::default()
    }
}

/// A material with no local shading at all (black unless it reflects or transmits).
pub fn dark() -> whitted_scene::Material {
    emitter(glam::Vec3::ZERO)
}

/// Renders through the library and returns the ray counts as well.
pub fn render_with_stats(
    scene: &whitted_scene::Scene,
) -> (
    whitted_render::framebuffer::Framebuffer,
    whitted_shade::RayStats,
) {
    use std::sync::atomic::AtomicBool;
    let valid = scene.clone().validate().expect("a valid scene");
    let tracer = whitted_shade::Tracer::new(&valid, &whitted_accel::BuildOptions::default())
        .expect("scene traces");
    let camera = whitted_render::camera::CameraRays::new(
        &scene.camera,
        scene.image.width,
        scene.image.height,
    );
    let options = whitted_render::RenderOptions {
        samples: scene.image.samples,
        ..Default::default()
    };
    whitted_render::render(
        &tracer,
        &camera,
        scene.image.width,
        scene.image.height,
        &options,
        &AtomicBool::new(false),
        |_, _| {},
    )
    .expect("render succeeds")
}

/// A closed box with shared vertices between `min` and `max`, wound outward, with the
/// angle-weighted vertex normals the loaders compute.
pub fn box_mesh(min: glam::Vec3, max: glam::Vec3) -> whitted_scene::Mesh {
    let positions: Vec<glam::Vec3> = (0..8)
        .map(|i| {
            glam::Vec3::new(
                if i & 1 == 0 { min.x } else { max.x },
                if i & 2 == 0 { min.y } else { max.y },
                if i & 4 == 0 { min.z } else { max.z },
            )
        })
        .collect();
    let indices = vec![
        [0, 2, 3],
        [0, 3, 1],
        [4, 5, 7],
        [4, 7, 6],
        [0, 1, 5],
        [0, 5, 4],
        [2, 6, 7],
        [2, 7, 3],
        [0, 4, 6],
        [0, 6, 2],
        [1, 3, 7],
        [1, 7, 5],
    ];
    let normals = whitted_scene::compute_vertex_normals(&positions, &indices);
    whitted_scene::Mesh {
        positions,
        normals,
        indices,
        colors: Vec::new(),
        uvs: Vec::new(),
    }
}

/// Pixels that differ by more than `levels` 8-bit levels in some channel.
pub fn differing_by(a: &[glam::Vec3], b: &[glam::Vec3], levels: f32) -> usize {
    a.iter()
        .zip(b)
        .filter(|(x, y)| (**x - **y).abs().max_element() * 255.0 > levels)
        .count()
}
