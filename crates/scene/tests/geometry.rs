//! Transforms and vertex normals against hand-computed expectations.

use std::fs;

use glam::Vec3;
use whitted_scene::*;

const TRI: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).length() < 1e-5
}

/// Loads `tri.obj` under the given object-transform keys and returns its only mesh.
fn transformed(keys: &str) -> Mesh {
    let dir = tempfile::tempdir().unwrap();
    fs::write(dir.path().join("tri.obj"), TRI).unwrap();
    let path = dir.path().join("s.toml");
    fs::write(&path, format!("[[objects]]\nmesh = \"tri.obj\"\n{keys}\n")).unwrap();
    let s = load(&path).unwrap();
    match &s.objects[0].shape {
        Shape::Mesh(m) => m.clone(),
        other => panic!("{other:?}"),
    }
}

fn corners(m: &Mesh) -> [Vec3; 3] {
    let [a, b, c] = m.indices[0];
    [a, b, c].map(|i| m.positions[i as usize])
}

#[test]
fn translate_scale_rotate_about_z() {
    // S = 2: (0,0,0) (2,0,0) (0,2,0); Rz(90): (x, y) -> (-y, x); T = (1, 2, 3).
    let m = transformed("translate = [1, 2, 3]\nscale = 2\nrotate = [0, 0, 90]");
    let p = corners(&m);
    assert!(close(p[0], Vec3::new(1.0, 2.0, 3.0)), "{p:?}");
    assert!(close(p[1], Vec3::new(1.0, 4.0, 3.0)), "{p:?}");
    assert!(close(p[2], Vec3::new(-1.0, 2.0, 3.0)), "{p:?}");
    for n in &m.normals {
        assert!(close(*n, Vec3::Z), "{n}");
    }
}

#[test]
fn rotation_order_is_x_then_y_then_z() {
    // Rx(90) takes (0,1,0) to (0,0,1), then Ry(90) takes that to (1,0,0); (1,0,0) is fixed by
    // Rx and goes to (0,0,-1) under Ry. The other order would give (0,1,0) for the first.
    let m = transformed("rotate = [90, 90, 0]");
    let p = corners(&m);
    assert!(close(p[1], Vec3::new(0.0, 0.0, -1.0)), "{p:?}");
    assert!(close(p[2], Vec3::new(1.0, 0.0, 0.0)), "{p:?}");
    // The normal +z goes to -y under Rx(90), which Ry fixes.
    for n in &m.normals {
        assert!(close(*n, Vec3::new(0.0, -1.0, 0.0)), "{n}");
    }
}

#[test]
fn non_uniform_scale_transforms_normals_by_the_inverse_transpose() {
    // The plane x + y = 1 through (1,0,0) and (0,1,0): normal (1,1,0)/sqrt2. Scaling x by 2
    // gives the plane x/2 + y = 1, normal (1/2, 1, 0) normalised.
    let dir = tempfile::tempdir().unwrap();
    fs::write(
        dir.path().join("p.obj"),
        "v 1 0 0\nv 0 1 0\nv 1 0 1\nvn 1 1 0\nvn 1 1 0\nvn 1 1 0\nf 1//1 2//2 3//3\n",
    )
    .unwrap();
    let path = dir.path().join("s.toml");
    fs::write(&path, "[[objects]]\nmesh = \"p.obj\"\nscale = [2, 1, 1]\n").unwrap();
    let s = load(&path).unwrap();
    let Shape::Mesh(m) = &s.objects[0].shape else {
        panic!()
    };
    let expected = Vec3::new(0.5, 1.0, 0.0).normalize();
    for n in &m.normals {
        assert!(close(*n, expected), "{n}");
    }
}

#[test]
fn mirroring_flips_the_winding() {
    let m = transformed("scale = [-1, 1, 1]");
    // The first two corners swap, so the third (GL's provoking vertex) stays third.
    assert_eq!(m.indices, vec![[1, 0, 2]]);
    let p = corners(&m);
    assert!(close(p[0], Vec3::new(-1.0, 0.0, 0.0)), "{p:?}");
    assert!(close(p[2], Vec3::new(0.0, 1.0, 0.0)), "{p:?}");
    // Still front-facing toward +z: the winding's normal agrees with the vertex normals.
    let face = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
    assert!(close(face, Vec3::Z), "{face}");
    for n in &m.normals {
        assert!(close(*n, Vec3::Z), "{n}");
    }
    // Two mirrors make a rotation: no flip.
    let m = transformed("scale = [-1, -1, 1]");
    assert_eq!(m.indices, vec![[0, 1, 2]]);
}

#[test]
fn sphere_centre_by_m_radius_by_abs_scale() {
    // S = -3: (1,0,0) -> (-3,0,0); Rz(90): -> (0,-3,0); T: -> (0,-3,5).
    let s = parse_toml(
        "[[objects]]\nsphere = { center = [1, 0, 0], radius = 2 }\nscale = -3\nrotate = [0, 0, 90]\ntranslate = [0, 0, 5]\n",
        "s.toml".as_ref(),
    )
    .unwrap();
    let Shape::Sphere(sp) = s.objects[0].shape else {
        panic!()
    };
    assert!(close(sp.center, Vec3::new(0.0, -3.0, 5.0)), "{sp:?}");
    assert!((sp.radius - 6.0).abs() < 1e-6);
    let s = parse_toml(
        "[[objects]]\nsphere = { radius = 2 }\nscale = [3, 3, 3]\n",
        "s.toml".as_ref(),
    )
    .unwrap();
    let Shape::Sphere(sp) = s.objects[0].shape else {
        panic!()
    };
    assert_eq!(sp.radius, 6.0);
}

#[test]
fn transform_matrix_matches_hand_product() {
    let t = Transform {
        translate: glam::DVec3::new(1.0, 2.0, 3.0),
        rotate_deg: Vec3::new(0.0, 0.0, 90.0),
        scale: Vec3::new(2.0, 3.0, 4.0),
    };
    // (1,1,1) -> S (2,3,4) -> Rz90 (-3,2,4) -> T (-2,4,7).
    let p = t.matrix().transform_point3(glam::DVec3::ONE).as_vec3();
    assert!(close(p, Vec3::new(-2.0, 4.0, 7.0)), "{p}");
    // Placed relative to an origin, the same point in f32.
    let q = t.place(glam::DVec3::ONE, glam::DVec3::new(-2.0, 4.0, 7.0));
    assert!(close(q, Vec3::ZERO), "{q}");
}

#[test]
fn cube_corner_normals_are_the_diagonals() {
    // 8 shared corners, 12 counter-clockwise (outward) triangles. Angle weighting gives each
    // face 90 degrees at each corner however the face is split, so the corner normal is
    // exactly the diagonal (+-1, +-1, +-1)/sqrt3.
    let positions: Vec<Vec3> = (0..8)
        .map(|i| {
            Vec3::new(
                if i & 1 != 0 { 1.0 } else { -1.0 },
                if i & 2 != 0 { 1.0 } else { -1.0 },
                if i & 4 != 0 { 1.0 } else { -1.0 },
            )
        })
        .collect();
    let quads = [
        [0, 4, 6, 2], // -x
        [1, 3, 7, 5], // +x
        [0, 1, 5, 4], // -y
        [2, 6, 7, 3], // +y
        [0, 2, 3, 1], // -z
        [4, 5, 7, 6], // +z
    ];
    let mut indices = Vec::new();
    for q in quads {
        indices.push([q[0], q[1], q[2]]);
        indices.push([q[0], q[2], q[3]]);
    }
    // Sanity of the input: every triangle faces outward.
    for t in &indices {
        let [a, b, c] = t.map(|i| positions[i as usize]);
        assert!((b - a).cross(c - a).dot(a + b + c) > 0.0);
    }
    let normals = compute_vertex_normals(&positions, &indices);
    for (p, n) in positions.iter().zip(&normals) {
        assert!(close(*n, *p / 3f32.sqrt()), "{p} -> {n}");
    }
}

#[test]
fn tessellated_sphere_normals_match_the_analytic_normal() {
    let (rings, segments) = (24, 48);
    let mut positions = vec![Vec3::Y, -Vec3::Y];
    for i in 1..rings {
        let theta = std::f32::consts::PI * i as f32 / rings as f32;
        for j in 0..segments {
            let phi = std::f32::consts::TAU * j as f32 / segments as f32;
            positions.push(Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                theta.sin() * phi.sin(),
            ));
        }
    }
    let v = |i: u32, j: u32| 2 + (i - 1) * segments + j % segments;
    let mut indices = Vec::new();
    for j in 0..segments {
        indices.push([0, v(1, j + 1), v(1, j)]);
        indices.push([1, v(rings - 1, j), v(rings - 1, j + 1)]);
    }
    for i in 1..rings - 1 {
        for j in 0..segments {
            indices.push([v(i, j), v(i, j + 1), v(i + 1, j + 1)]);
            indices.push([v(i, j), v(i + 1, j + 1), v(i + 1, j)]);
        }
    }
    for t in &indices {
        let [a, b, c] = t.map(|i| positions[i as usize]);
        assert!((b - a).cross(c - a).dot(a + b + c) > 0.0, "input winding");
    }
    let normals = compute_vertex_normals(&positions, &indices);
    for (p, n) in positions.iter().zip(&normals) {
        assert!((n.length() - 1.0).abs() < 1e-5);
        assert!(n.dot(*p) > 0.999, "{p} -> {n}");
    }
}

#[test]
fn vertices_without_a_real_face_get_plus_z() {
    let positions = [
        Vec3::ZERO,
        Vec3::X,
        Vec3::X * 2.0,            // collinear: degenerate triangle
        Vec3::new(5.0, 5.0, 5.0), // unused
    ];
    let normals = compute_vertex_normals(&positions, &[[0, 1, 2], [0, 1, 9]]);
    assert_eq!(normals, vec![Vec3::Z; 4]);
}
