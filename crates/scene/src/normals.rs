//! Vertex normals for meshes that do not bring their own.

use glam::Vec3;
use rayon::prelude::*;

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
    // Each worker owns a range of vertices and adds, in triangle order, what the triangles
    // touching it give them: the sums are the sequential ones, bit for bit, on any number of
    // threads (a triangle across two ranges is weighed twice).
    let pieces = rayon::current_num_threads().max(1);
    let size = positions.len().div_ceil(pieces).max(1);
    let mut sums = vec![Vec3::ZERO; positions.len()];
    sums.par_chunks_mut(size)
        .enumerate()
        .for_each(|(piece, sums)| {
            let range = (piece * size) as u64..(piece * size + sums.len()) as u64;
            let start = range.start as usize;
            for tri in indices {
                if !tri.iter().any(|&i| range.contains(&u64::from(i))) {
                    continue;
                }
                for (&i, w) in tri.iter().zip(corner_weights(positions, tri)) {
                    if let (Some(w), true) = (w, range.contains(&u64::from(i))) {
                        sums[i as usize - start] += w;
                    }
                }
            }
        });
    sums.into_par_iter()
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

/// A triangle's unit normal weighted by its angle at each corner; `None` where it adds
/// nothing (a degenerate triangle, an index out of range, a non-finite angle).
fn corner_weights(positions: &[Vec3], tri: &[u32; 3]) -> [Option<Vec3>; 3] {
    let [Some(&a), Some(&b), Some(&c)] = tri.map(|i| positions.get(i as usize)) else {
        return [None; 3];
    };
    let p = [a, b, c];
    let face = (p[1] - p[0]).cross(p[2] - p[0]);
    let len = face.length();
    if !(len.is_finite() && len > 0.0) {
        return [None; 3];
    }
    let face = face / len;
    std::array::from_fn(|k| {
        let e1 = p[(k + 1) % 3] - p[k];
        let e2 = p[(k + 2) % 3] - p[k];
        let angle = e1.angle_between(e2);
        angle.is_finite().then_some(face * angle)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    /// A height field of `n` x `n` quads with random heights (fixed seed): many vertices
    /// shared by six triangles, some of them across the workers' vertex ranges.
    fn bumpy_grid(n: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let mut rng = fastrand::Rng::with_seed(7);
        let side = n + 1;
        let positions = (0..side * side)
            .map(|i| Vec3::new((i % side) as f32, (i / side) as f32, rng.f32()))
            .collect();
        let mut indices = Vec::new();
        for y in 0..n {
            for x in 0..n {
                let a = y * side + x;
                indices.push([a, a + 1, a + side + 1]);
                indices.push([a, a + side + 1, a + side]);
            }
        }
        (positions, indices)
    }

    #[test]
    fn vertex_normals_are_the_same_on_any_number_of_threads_and_match_f64() {
        let (positions, indices) = bumpy_grid(160);
        assert!(indices.len() > 1 << 15);
        let on = |threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| compute_vertex_normals(&positions, &indices))
        };
        let one = on(1);
        assert_eq!(one, on(3), "the normals depend on the thread count");
        // The same weighting in f64, sequentially.
        let mut sums = vec![DVec3::ZERO; positions.len()];
        for tri in &indices {
            let p = tri.map(|i| positions[i as usize].as_dvec3());
            let face = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
            for k in 0..3 {
                let angle = (p[(k + 1) % 3] - p[k]).angle_between(p[(k + 2) % 3] - p[k]);
                sums[tri[k] as usize] += face * angle;
            }
        }
        for (n, s) in one.iter().zip(&sums) {
            let exact = s.normalize();
            assert!(
                (n.as_dvec3() - exact).length() < 1e-5,
                "{n} against {exact}"
            );
        }
    }
}
