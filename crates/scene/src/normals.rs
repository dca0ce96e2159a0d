//! Vertex normals for meshes that do not bring their own.

use glam::Vec3;

/// Per-vertex unit normals: for each vertex, the average of the unit normals of the triangles
/// around it, each weighted by the triangle's interior angle at that vertex (Thürmer and Wüthrich,
/// "Computing vertex normals from polygonal facets", 1998), so the result does not depend on how
/// the surface happens to be split into triangles.
///
/// Face normals follow the counter-clockwise winding (`(b - a) x (c - a)`). Degenerate triangles
/// (zero area or non-finite) and triangles with an index out of range contribute nothing; a
/// vertex with no contributing triangle, or whose contributions cancel out, gets `(0, 0, 1)`.
/// The result has one entry per position.
pub fn compute_vertex_normals(positions: &[Vec3], indices: &[[u32; 3]]) -> Vec<Vec3> {
    let mut sums = vec![Vec3::ZERO; positions.len()];
    for tri in indices {
        let [Some(&a), Some(&b), Some(&c)] = tri.map(|i| positions.get(i as usize)) else {
            continue;
        };
        let p = [a, b, c];
        let face = (p[1] - p[0]).cross(p[2] - p[0]);
        let len = face.length();
        if !(len.is_finite() && len > 0.0) {
            continue;
        }
        let face = face / len;
        for k in 0..3 {
            let e1 = p[(k + 1) % 3] - p[k];
            let e2 = p[(k + 2) % 3] - p[k];
            let angle = e1.angle_between(e2);
            if angle.is_finite() {
                sums[tri[k] as usize] += face * angle;
            }
        }
    }
    sums.into_iter()
        .map(|s| {
            let n = s.normalize_or_zero();
            if n == Vec3::ZERO || !n.is_finite() {
                Vec3::Z
            } else {
                n
            }
        })
        .collect()
}
