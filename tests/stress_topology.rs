//! Watertightness stress: rays exactly through mesh vertices and along shared edges never slip
//! between triangles. A mesh built on the pixel-centre rays, a camera inside closed meshes, and
//! random rays through the shared edges and vertices of random closed meshes.

mod common;

use common::*;
use glam::Vec3;
use whitted_accel::{AccelBuilder, BuildOptions, Ray};
use whitted_render::camera::CameraRays;
use whitted_scene::*;

/// The 8-corner cube [-1, 1]^3 with shared vertices, outward winding.
fn cube() -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let p = (0..8)
        .map(|i| {
            Vec3::new(
                if i & 1 == 0 { -1.0 } else { 1.0 },
                if i & 2 == 0 { -1.0 } else { 1.0 },
                if i & 4 == 0 { -1.0 } else { 1.0 },
            )
        })
        .collect();
    let f = vec![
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
    (p, f)
}

fn mesh(p: Vec<Vec3>, f: Vec<[u32; 3]>) -> Mesh {
    Mesh {
        normals: compute_vertex_normals(&p, &f),
        positions: p,
        indices: f,
        colors: Vec::new(),
        uvs: Vec::new(),
    }
}

#[test]
fn a_mesh_with_vertices_on_the_pixel_centre_rays_is_hit_by_every_ray() {
    let mut rng = Rng::new(7);
    let mut total = 0;
    for (eye, look_at, depth) in [
        (Vec3::ZERO, Vec3::new(0.0, 0.0, -1.0), (4.0, 8.0)),
        (
            Vec3::new(3.25, -1.5, 7.0),
            Vec3::new(-0.4, 0.3, 0.0),
            (2.0, 30.0),
        ),
        (
            Vec3::new(-120.0, 40.0, 310.0),
            Vec3::new(1.0, 2.0, 3.0),
            (100.0, 1000.0),
        ),
    ] {
        let (w, h) = (97u32, 61u32);
        let mut scene = empty_scene(eye, look_at, 50.0, w, h);
        scene.image.background = Vec3::new(0.0, 0.0, 1.0);
        let rays = CameraRays::new(&scene.camera, w, h);
        // Vertices on the rays through the pixel centres, one ring beyond the image so every
        // pixel's ray lands on an interior vertex; depths random (a crumpled sheet).
        let (gw, gh) = (w + 2, h + 2);
        let mut positions = Vec::new();
        for j in 0..gh {
            for i in 0..gw {
                let ray = rays.ray(i as f32 - 0.5, j as f32 - 0.5);
                positions.push(ray.origin + rng.range(depth.0, depth.1) * ray.dir);
            }
        }
        let mut indices = Vec::new();
        for j in 0..gh - 1 {
            for i in 0..gw - 1 {
                let a = j * gw + i;
                // Alternate the diagonal so vertices have 4 and 8 neighbouring triangles.
                if (i + j) % 2 == 0 {
                    indices.push([a, a + gw, a + 1]);
                    indices.push([a + 1, a + gw, a + gw + 1]);
                } else {
                    indices.push([a, a + gw, a + gw + 1]);
                    indices.push([a, a + gw + 1, a + 1]);
                }
            }
        }
        add(
            &mut scene,
            Shape::Mesh(mesh(positions, indices)),
            emitter(Vec3::X),
        );
        let fb = render(&scene);
        let misses = fb.color.iter().filter(|&&c| c != Vec3::X).count();
        total += (w * h) as usize;
        assert_eq!(
            misses, 0,
            "eye {eye}: {misses} rays through vertices missed"
        );
    }
    eprintln!("vertices on pixel-centre rays: 0 misses of {total} rays");
}

/// Six 49 x 49 90-degree views (a cube map, each centre ray exactly axis-parallel) from `eye`:
/// the number of background pixels.
fn escapes(scene: &Scene, eye: Vec3) -> usize {
    let mut escaped = 0;
    for (dir, up) in [
        (Vec3::X, Vec3::Y),
        (-Vec3::X, Vec3::Y),
        (Vec3::Y, Vec3::Z),
        (-Vec3::Y, Vec3::Z),
        (Vec3::Z, Vec3::Y),
        (-Vec3::Z, Vec3::Y),
    ] {
        let mut s = scene.clone();
        s.camera = Camera {
            eye,
            look_at: eye + dir,
            up,
            fov_y: 90.0,
        };
        let fb = render(&s);
        escaped += fb.color.iter().filter(|&&c| c != Vec3::X).count();
    }
    escaped
}

/// Strictly inside every face plane of a convex mesh, in f64.
fn strictly_inside(p: Vec3, positions: &[Vec3], indices: &[[u32; 3]]) -> bool {
    indices.iter().all(|&[a, b, c]| {
        let (a, b, c) = (
            d(positions[a as usize]),
            d(positions[b as usize]),
            d(positions[c as usize]),
        );
        (b - a).cross(c - a).dot(d(p) - a) < 0.0
    })
}

#[test]
fn no_ray_escapes_a_closed_mesh_around_the_camera() {
    let mut checked = 0;
    for (name, (p, f)) in [("icosphere", icosphere(3)), ("cube", cube())] {
        let mut scene = empty_scene(Vec3::ZERO, -Vec3::Z, 90.0, 49, 49);
        scene.image.background = Vec3::new(0.0, 0.0, 1.0);
        let corner = p[0];
        // The centre, an off-centre point, a point 2^-20 in from a vertex, and a vertex's
        // nearest float neighbour toward the centre on every axis.
        let toward = |v: f32| {
            if v > 0.0 {
                v.next_down()
            } else if v < 0.0 {
                v.next_up()
            } else {
                v
            }
        };
        let eyes = [
            Vec3::ZERO,
            Vec3::new(0.3, -0.2, 0.1),
            corner * (1.0 - 2f32.powi(-20)),
            Vec3::new(toward(corner.x), toward(corner.y), toward(corner.z)),
        ];
        add(
            &mut scene,
            Shape::Mesh(mesh(p.clone(), f.clone())),
            emitter(Vec3::X),
        );
        for eye in eyes {
            if !strictly_inside(eye, &p, &f) {
                eprintln!("{name}: {eye} is not strictly inside in f64, skipped");
                continue;
            }
            let escaped = escapes(&scene, eye);
            checked += 6 * 49 * 49;
            assert_eq!(escaped, 0, "{name}, eye {eye}: {escaped} rays escaped");
        }
    }
    eprintln!("camera inside closed meshes: 0 escapes of {checked} rays");
    assert!(checked >= 6 * 6 * 49 * 49);
}

#[test]
fn random_rays_through_shared_edges_and_vertices_of_random_closed_meshes_never_leak() {
    let mut rng = Rng::new(2024);
    let (mut rays, mut leaks_out, mut leaks_in, mut wrong_t) = (0u64, 0u64, 0u64, 0u64);
    for round in 0..24 {
        // A star-shaped closed mesh: an icosphere with every vertex at a random radius, then
        // scaled by 2^k, rotated and moved.
        let (base, f) = icosphere(2);
        let k = round % 13 - 6;
        let scale = 2f32.powi(k * 2);
        let center = rng.vec3(-1.0, 1.0) * scale * 10.0;
        let rot = glam::Quat::from_axis_angle(rng.unit(), rng.range(0.0, std::f32::consts::TAU));
        let p: Vec<Vec3> = base
            .iter()
            .map(|&v| center + rot * (v * rng.range(0.5, 1.5) * scale))
            .collect();
        let mut builder = AccelBuilder::new();
        builder.add_triangles(&p, &f).unwrap();
        let accel = builder.build(&BuildOptions::default());
        let mut targets = Vec::new();
        for v in &p {
            targets.push(*v);
        }
        for &[a, b, c] in &f {
            for (x, y) in [(a, b), (b, c), (c, a)] {
                let (x, y) = (p[x as usize], p[y as usize]);
                targets.push(x.lerp(y, 0.5));
                targets.push(x.lerp(y, rng.range(0.0, 1.0)));
            }
        }
        for target in targets {
            // From the centre: the mesh is star-shaped around it (every face is a flat
            // triangle over the same spherical triangle as the icosphere's), so the ray
            // crosses the surface exactly once, at the target.
            let ray = Ray::new(center, target - center, 0.0, f32::INFINITY);
            rays += 1;
            match accel.closest_hit(&ray) {
                None => leaks_out += 1,
                Some(hit) if (f64::from(hit.t) - 1.0).abs() > 1e-4 => wrong_t += 1,
                Some(_) => {}
            }
            // From outside, inward along the same radial line: first crossing at the target.
            let from = center + (target - center) * 3.0;
            let ray = Ray::new(from, target - from, 0.0, f32::INFINITY);
            rays += 1;
            match accel.closest_hit(&ray) {
                None => leaks_in += 1,
                Some(hit) if (f64::from(hit.t) - 1.0).abs() > 1e-4 => wrong_t += 1,
                Some(_) => {}
            }
            if !accel.occluded(&Ray::new(from, target - from, 0.0, 1.0 + 1e-4)) {
                leaks_in += 1;
            }
        }
    }
    eprintln!(
        "random closed meshes: {leaks_out} leaks outward, {leaks_in} inward, {wrong_t} wrong t \
         of {rays} rays"
    );
    assert_eq!((leaks_out, leaks_in), (0, 0));
    assert_eq!(wrong_t, 0);
}

#[test]
fn axis_parallel_rays_through_grid_vertices_and_edges_of_a_box_never_leak() {
    // The box [-4, 4]^3, every face a 8 x 8 grid of unit squares sharing vertices.
    let n = 8u32;
    let mut p = Vec::new();
    let mut f = Vec::new();
    let mut index = std::collections::HashMap::new();
    let mut vertex = |v: [i32; 3], p: &mut Vec<Vec3>| {
        *index.entry(v).or_insert_with(|| {
            p.push(Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32));
            p.len() as u32 - 1
        })
    };
    for axis in 0..3 {
        for side in [-4i32, 4] {
            let (u, w) = ((axis + 1) % 3, (axis + 2) % 3);
            for a in 0..n as i32 {
                for b in 0..n as i32 {
                    let at = |da: i32, db: i32| {
                        let mut v = [0; 3];
                        v[axis] = side;
                        v[u] = a - 4 + da;
                        v[w] = b - 4 + db;
                        v
                    };
                    let q = [at(0, 0), at(1, 0), at(1, 1), at(0, 1)].map(|v| vertex(v, &mut p));
                    f.push([q[0], q[1], q[2]]);
                    f.push([q[0], q[2], q[3]]);
                }
            }
        }
    }
    let mut builder = AccelBuilder::new();
    builder.add_triangles(&p, &f).unwrap();
    let accel = builder.build(&BuildOptions::default());
    let (mut rays, mut leaks) = (0, 0);
    for x in -7..=7 {
        for y in -7..=7 {
            for z in -7..=7 {
                // Integers and halves: rays through vertices, edges and face centres.
                let o = Vec3::new(x as f32, y as f32, z as f32) * 0.5;
                for axis in 0..3 {
                    for sign in [1.0f32, -1.0] {
                        for zero in [0.0f32, -0.0] {
                            let mut dir = Vec3::splat(zero);
                            dir[axis] = sign;
                            let hit = accel.closest_hit(&Ray::new(o, dir, 0.0, f32::INFINITY));
                            rays += 1;
                            let want = 4.0 - sign * o[axis];
                            if hit.is_none_or(|h| h.t != want) {
                                leaks += 1;
                            }
                        }
                    }
                }
            }
        }
    }
    eprintln!("axis-parallel rays through a gridded box: {leaks} leaks of {rays}");
    assert_eq!(leaks, 0);
}
