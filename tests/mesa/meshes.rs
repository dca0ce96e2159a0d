//! The meshes of the parity suite, each built once and handed unchanged to both renderers.

use glam::Vec3;
use std::f32::consts::{PI, TAU};
use whitted_scene::{compute_vertex_normals, Mesh};

/// A UV sphere, counter-clockwise seen from outside. `analytic`: the exact unit normals (as a
/// file's `vn` would give); otherwise the angle-weighted normals whitted computes for a file
/// without them.
pub fn uv_sphere(center: Vec3, radius: f32, segments: u32, rings: u32, analytic: bool) -> Mesh {
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    let mut uvs = Vec::new();
    for r in 0..=rings {
        let theta = PI * r as f32 / rings as f32;
        for s in 0..=segments {
            let phi = TAU * s as f32 / segments as f32;
            // Longitude and latitude, t = 1 at the top pole.
            uvs.push(glam::Vec2::new(
                s as f32 / segments as f32,
                1.0 - r as f32 / rings as f32,
            ));
            let n = Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                -theta.sin() * phi.sin(),
            );
            positions.push(center + radius * n);
            normals.push(n.normalize());
        }
    }
    let row = segments + 1;
    let mut indices = Vec::new();
    for r in 0..rings {
        for s in 0..segments {
            let (a, b) = (r * row + s, r * row + s + 1);
            let (c, d) = (a + row, b + row);
            if r != 0 {
                indices.push([a, c, b]);
            }
            if r != rings - 1 {
                indices.push([b, c, d]);
            }
        }
    }
    let normals = if analytic {
        normals
    } else {
        compute_vertex_normals(&positions, &indices)
    };
    // The seam and pole vertices are duplicated: keep the mesh as drawn, both sides see the
    // same vertex list.
    Mesh {
        positions,
        normals,
        indices,
        colors: Vec::new(),
        uvs,
    }
}

/// A torus around the y axis with exact normals.
pub fn torus(major: f32, minor: f32, nu: u32, nv: u32) -> Mesh {
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    for i in 0..=nu {
        let u = TAU * i as f32 / nu as f32;
        for j in 0..=nv {
            let v = TAU * j as f32 / nv as f32;
            let n = Vec3::new(v.cos() * u.cos(), v.sin(), -v.cos() * u.sin());
            let c = Vec3::new(u.cos(), 0.0, -u.sin()) * major;
            positions.push(c + minor * n);
            normals.push(n.normalize());
        }
    }
    let row = nv + 1;
    let mut indices = Vec::new();
    for i in 0..nu {
        for j in 0..nv {
            let (a, b) = (i * row + j, (i + 1) * row + j);
            let (c, d) = (a + 1, b + 1);
            indices.push([a, b, d]);
            indices.push([a, d, c]);
        }
    }
    Mesh {
        positions,
        normals,
        indices,
        colors: Vec::new(),
        uvs: Vec::new(),
    }
}

/// An open height field over [-1, 1]^2 in the xz plane, bumps up along +y, front side up;
/// normals computed by whitted's `compute_vertex_normals` (no file normals).
pub fn bumpy_grid(n: u32, amplitude: f32) -> Mesh {
    let mut positions = Vec::new();
    for i in 0..=n {
        for j in 0..=n {
            let x = -1.0 + 2.0 * j as f32 / n as f32;
            let z = -1.0 + 2.0 * i as f32 / n as f32;
            let y = amplitude
                * ((3.0 * x).sin() * (2.0 * z + 0.5).cos()
                    + 0.5 * (5.0 * (x + z)).sin() * (-(x * x + z * z)).exp());
            positions.push(Vec3::new(x, y, z));
        }
    }
    let row = n + 1;
    let mut indices = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let a = i * row + j;
            let (b, c, d) = (a + 1, a + row, a + row + 1);
            // Counter-clockwise seen from +y: a(x, z) -> c(x, z + dz) -> b(x + dx, z).
            indices.push([a, c, b]);
            indices.push([b, c, d]);
        }
    }
    let normals = compute_vertex_normals(&positions, &indices);
    Mesh {
        positions,
        normals,
        indices,
        colors: Vec::new(),
        uvs: Vec::new(),
    }
}

/// `mesh` with every triangle given its own three vertices, each carrying the facet normal:
/// the case where GL_FLAT (provoking vertex normal) and the lecture's flat shading (facet
/// normal) must agree.
pub fn faceted(mesh: &Mesh) -> Mesh {
    let mut out = Mesh::default();
    for tri in &mesh.indices {
        let p = tri.map(|i| mesh.positions[i as usize]);
        let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
        let base = out.positions.len() as u32;
        out.positions.extend_from_slice(&p);
        out.normals.extend_from_slice(&[n; 3]);
        out.indices.push([base, base + 1, base + 2]);
    }
    out
}

/// Centre and radius of a mesh's bounding sphere (box centre, farthest vertex).
pub fn bounds(mesh: &Mesh) -> (Vec3, f32) {
    let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
    for &p in &mesh.positions {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    let c = 0.5 * (lo + hi);
    let r = mesh
        .positions
        .iter()
        .map(|p| (*p - c).length())
        .fold(0.0, f32::max);
    (c, r)
}
