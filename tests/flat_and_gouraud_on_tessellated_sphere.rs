//! Flat and Gouraud shading on a 224-triangle UV sphere, against colours computed
//! independently: the mesh is read by hand, every pixel's triangle and barycentrics are found
//! by a brute-force f64 intersection, and the lighting is the f64 OpenGL equation.

mod common;

use common::*;
use glam::{DVec3, Vec3, Vec4};
use whitted_scene::*;

const OBJ: &str = include_str!("../scenes/meshes/uv_sphere.obj");

struct Setup {
    scene: Scene,
    positions: Vec<DVec3>,
    normals: Vec<DVec3>,
    faces: Vec<[usize; 3]>,
    material: RefMaterial,
    lights: Vec<RefLight>,
}

fn setup(shading: ShadingMode, local_viewer: bool) -> Setup {
    let (positions, normals, faces) = read_obj(OBJ);
    let mesh = Mesh {
        positions: positions.iter().map(|p| p.as_vec3()).collect(),
        normals: normals.iter().map(|n| n.normalize().as_vec3()).collect(),
        indices: faces.iter().map(|f| f.map(|i| i as u32)).collect(),
        colors: Vec::new(),
        uvs: Vec::new(),
    };
    let light = Light {
        position: Vec4::new(2.0, 3.0, 2.0, 1.0),
        diffuse: Vec3::new(1.0, 0.9, 0.8),
        specular: Vec3::ONE,
        ambient: Vec3::splat(0.1),
        attenuation: [0.5, 0.1, 0.02],
        ..Light::default()
    };
    let material = Material {
        ambient: Vec3::new(0.2, 0.2, 0.3),
        diffuse: Vec3::new(0.2, 0.4, 0.9),
        specular: Vec3::splat(0.8),
        emission: Vec3::new(0.05, 0.0, 0.0),
        shininess: 30.0,
        ..Material::default()
    };
    let scene = Scene {
        camera: Camera {
            eye: Vec3::new(0.3, 0.6, 4.0),
            look_at: Vec3::ZERO,
            up: Vec3::Y,
            fov_y: 35.0,
        },
        image: ImageSettings {
            width: 240,
            height: 200,
            background: Vec3::ZERO,
            encoding: Encoding::Linear,
            samples: 1,
        },
        lighting: Lighting {
            shading,
            local_viewer,
            shadows: false,
            ..Lighting::default()
        },
        lights: vec![light],
        origin: glam::DVec3::ZERO,
        headlight: false,
        materials: vec![material.clone()],
        objects: vec![Object {
            shape: Shape::Mesh(mesh),
            material: MaterialId(0),
        }],
        textures: Vec::new(),
        warnings: Vec::new(),
        animation: None,
    };
    let mut ref_light = RefLight::gl0([2.0, 3.0, 2.0, 1.0]);
    ref_light.diffuse = DVec3::new(1.0, 0.9, 0.8);
    ref_light.ambient = DVec3::splat(0.1);
    ref_light.attenuation = [0.5, 0.1, 0.02];
    Setup {
        scene,
        positions,
        normals,
        faces,
        material: RefMaterial {
            ambient: DVec3::new(0.2, 0.2, 0.3),
            diffuse: DVec3::new(0.2, 0.4, 0.9),
            specular: DVec3::splat(0.8),
            emission: DVec3::new(0.05, 0.0, 0.0),
            shininess: 30.0,
        },
        lights: vec![ref_light],
    }
}

impl Setup {
    fn viewer(&self, p: DVec3) -> DVec3 {
        let cam = &self.scene.camera;
        if self.scene.lighting.local_viewer {
            (d(cam.eye) - p).normalize()
        } else {
            (d(cam.eye) - d(cam.look_at)).normalize()
        }
    }

    fn lit(&self, p: DVec3, n: DVec3) -> DVec3 {
        clamp01(gl_color(
            p,
            n,
            self.viewer(p),
            &self.material,
            &self.lights,
            DVec3::splat(0.2),
            |_| true,
        ))
    }

    /// For each pixel well inside a triangle: (pixel index, face, u, v).
    fn interior_hits(&self) -> Vec<(usize, usize, f64, f64)> {
        let cam = &self.scene.camera;
        let (w, h) = (self.scene.image.width, self.scene.image.height);
        let mut out = Vec::new();
        for j in 0..h {
            for i in 0..w {
                let o = d(cam.eye);
                let dir = glu_ray(
                    &Glu {
                        eye: o,
                        at: d(cam.look_at),
                        up: d(cam.up),
                        fov_y: cam.fov_y as f64,
                        w,
                        h,
                    },
                    i as f64 + 0.5,
                    j as f64 + 0.5,
                );
                let mut best: Option<(f64, usize, f64, f64)> = None;
                for (fi, f) in self.faces.iter().enumerate() {
                    let [a, b, c] = f.map(|k| self.positions[k]);
                    if let Some((t, u, v)) = ray_triangle(o, dir, a, b, c) {
                        if best.is_none_or(|(bt, ..)| t < bt) {
                            best = Some((t, fi, u, v));
                        }
                    }
                }
                if let Some((_, fi, u, v)) = best {
                    if u.min(v).min(1.0 - u - v) > 2e-3 {
                        out.push(((j * w + i) as usize, fi, u, v));
                    }
                }
            }
        }
        out
    }
}

#[test]
fn flat_is_constant_per_triangle_and_lit_at_the_third_vertex_with_the_facet_normal() {
    for local_viewer in [false, true] {
        let s = setup(ShadingMode::Flat, local_viewer);
        let fb = render(&s.scene);
        let hits = s.interior_hits();
        assert!(hits.len() > 5_000, "{} interior pixels", hits.len());
        let mut first: Vec<Option<Vec3>> = vec![None; s.faces.len()];
        let mut faces_seen = 0;
        for &(pixel, fi, _, _) in &hits {
            let got = fb.color[pixel];
            match first[fi] {
                None => {
                    faces_seen += 1;
                    first[fi] = Some(got);
                    let [a, b, c] = s.faces[fi].map(|k| s.positions[k]);
                    let want = s.lit(c, (b - a).cross(c - a).normalize());
                    let err = (d(got) - want).abs().max_element();
                    assert!(err < 1e-4, "face {fi}: got {got}, want {want}");
                }
                // Bit-identical within a triangle: one evaluation per face.
                Some(seen) => assert_eq!(got, seen, "face {fi} is not constant"),
            }
        }
        assert!(faces_seen > 60, "only {faces_seen} faces visible");
    }
}

#[test]
fn gouraud_is_the_barycentric_blend_of_clamped_vertex_colours() {
    for local_viewer in [false, true] {
        let s = setup(ShadingMode::Gouraud, local_viewer);
        let fb = render(&s.scene);
        let vertex: Vec<DVec3> = s
            .positions
            .iter()
            .zip(&s.normals)
            .map(|(&p, &n)| s.lit(p, n.normalize()))
            .collect();
        let hits = s.interior_hits();
        assert!(hits.len() > 5_000);
        let mut worst = 0.0f64;
        for &(pixel, fi, u, v) in &hits {
            let [a, b, c] = s.faces[fi];
            let want = (1.0 - u - v) * vertex[a] + u * vertex[b] + v * vertex[c];
            worst = worst.max((d(fb.color[pixel]) - want).abs().max_element());
        }
        assert!(worst < 1e-4, "worst {worst}");
    }
}

#[test]
fn phong_mode_differs_from_gouraud_inside_triangles() {
    // The point of the three modes: Phong evaluates per hit, so it is not the vertex blend.
    let g = setup(ShadingMode::Gouraud, false);
    let p = setup(ShadingMode::Phong, false);
    let (fg, fp) = (render(&g.scene), render(&p.scene));
    let differing = fg
        .color
        .iter()
        .zip(&fp.color)
        .filter(|(a, b)| (**a - **b).abs().max_element() > 2.0 / 255.0)
        .count();
    assert!(differing > 1_000, "only {differing} pixels differ");
}
