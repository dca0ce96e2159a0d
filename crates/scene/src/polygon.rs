//! Robust triangulation of planar (possibly concave) polygons by ear clipping.
//!
//! The polygon is projected onto the coordinate plane that drops the dominant axis of its
//! Newell normal, and oriented so that the input winding is counter-clockwise in 2D. Ears are
//! then clipped one at a time: an ear is a strictly convex corner whose triangle contains no
//! other remaining vertex (points on the triangle's boundary count as inside, points coincident
//! with one of its corners do not). When no proper ear exists (collinear runs, duplicate
//! vertices, slightly non-planar or self-touching input) the least-bad corner is clipped
//! instead: first a degenerate (zero-area) corner, else the convex corner of largest area, else
//! the corner of largest signed area. Every step removes one vertex, so the loop always ends,
//! after exactly `n - 2` triangles, each wound like the input. All arithmetic is in `f64`.

use glam::{DVec3, Vec3};

/// The Newell normal of a polygon (not normalised): its length is twice the polygon's area, its
/// direction the one from which the vertices run counter-clockwise. Zero for a degenerate
/// polygon.
pub fn newell_normal(points: &[Vec3]) -> Vec3 {
    newell_normal_f64(points).as_vec3()
}

fn newell_normal_f64(points: &[Vec3]) -> DVec3 {
    let n = points.len();
    let mut sum = DVec3::ZERO;
    // Relative to the first vertex, which keeps far-from-origin polygons accurate.
    let origin = points.first().map_or(DVec3::ZERO, |p| p.as_dvec3());
    for i in 0..n {
        let a = points[i].as_dvec3() - origin;
        let b = points[(i + 1) % n].as_dvec3() - origin;
        sum += a.cross(b);
    }
    sum
}

/// Triangulates a planar simple polygon (convex or concave) given counter-clockwise from its
/// front, or clockwise: the triangles keep the input's winding either way.
///
/// Returns `points.len() - 2` triangles of indices into `points` (none for fewer than three
/// points). Collinear and duplicate vertices are allowed; they give zero-area triangles. See
/// the module documentation for the method.
pub fn triangulate_polygon(points: &[Vec3]) -> Vec<[u32; 3]> {
    let n = points.len();
    if n < 3 {
        return Vec::new();
    }
    if n == 3 {
        return vec![[0, 1, 2]];
    }
    let normal = newell_normal_f64(points);
    let abs = normal.abs();
    // Drop the dominant axis; keep the other two in cyclic order so that the 2D signed area
    // has the sign of the normal's dominant component.
    let (u, v, k) = if abs.x >= abs.y && abs.x >= abs.z {
        (1, 2, 0)
    } else if abs.y >= abs.z {
        (2, 0, 1)
    } else {
        (0, 1, 2)
    };
    let sign = if normal[k] < 0.0 { -1.0 } else { 1.0 };
    let origin = points[0].as_dvec3();
    let pts: Vec<[f64; 2]> = points
        .iter()
        .map(|p| {
            let d = p.as_dvec3() - origin;
            [d[u], d[v] * sign]
        })
        .collect();
    // A scale for the degeneracy tolerance: the squared extent of the polygon.
    let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
    for p in &pts {
        for c in 0..2 {
            lo[c] = lo[c].min(p[c]);
            hi[c] = hi[c].max(p[c]);
        }
    }
    let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]);
    let eps = extent * extent * 1e-12;

    let mut remaining: Vec<usize> = (0..n).collect();
    let mut out = Vec::with_capacity(n - 2);
    while remaining.len() > 3 {
        let m = remaining.len();
        let corner = |j: usize| {
            let a = remaining[(j + m - 1) % m];
            let b = remaining[j];
            let c = remaining[(j + 1) % m];
            (a, b, c, cross(pts[a], pts[b], pts[c]))
        };
        let mut chosen = None;
        // 1. A proper ear.
        for j in 0..m {
            let (a, b, c, area) = corner(j);
            if area > eps && !remaining.iter().any(|&q| blocks(&pts, q, a, b, c)) {
                chosen = Some(j);
                break;
            }
        }
        // 2. A degenerate corner (collinear or duplicate vertices).
        if chosen.is_none() {
            chosen = (0..m).find(|&j| corner(j).3.abs() <= eps);
        }
        // 3. The corner of largest signed area (the convex one of largest area if any).
        let j = chosen.unwrap_or_else(|| {
            (0..m)
                .max_by(|&x, &y| corner(x).3.total_cmp(&corner(y).3))
                .unwrap_or(0)
        });
        let (a, b, c, _) = corner(j);
        out.push([a as u32, b as u32, c as u32]);
        remaining.remove(j);
    }
    out.push([
        remaining[0] as u32,
        remaining[1] as u32,
        remaining[2] as u32,
    ]);
    out
}

/// Twice the signed area of triangle (a, b, c): positive when counter-clockwise.
fn cross(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// True when vertex `q` lies inside or on the boundary of the counter-clockwise triangle
/// (a, b, c) without coinciding with one of its corners.
fn blocks(pts: &[[f64; 2]], q: usize, a: usize, b: usize, c: usize) -> bool {
    if q == a || q == b || q == c {
        return false;
    }
    let p = pts[q];
    if p == pts[a] || p == pts[b] || p == pts[c] {
        return false;
    }
    cross(pts[a], pts[b], p) >= 0.0
        && cross(pts[b], pts[c], p) >= 0.0
        && cross(pts[c], pts[a], p) >= 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area2(points: &[Vec3], tris: &[[u32; 3]]) -> f64 {
        tris.iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| points[i as usize].as_dvec3());
                (b - a).cross(c - a).z
            })
            .sum()
    }

    #[test]
    fn square_gives_two_triangles_of_its_area() {
        let sq = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        let t = triangulate_polygon(&sq);
        assert_eq!(t.len(), 2);
        assert!((area2(&sq, &t) - 2.0).abs() < 1e-12);
        assert_eq!(newell_normal(&sq), Vec3::new(0.0, 0.0, 2.0));
    }

    #[test]
    fn clockwise_input_keeps_its_winding() {
        let sq = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
        ];
        let t = triangulate_polygon(&sq);
        assert!((area2(&sq, &t) + 2.0).abs() < 1e-12);
    }

    #[test]
    fn fewer_than_three_vertices_give_no_triangle_and_three_give_one() {
        assert!(triangulate_polygon(&[]).is_empty());
        assert!(triangulate_polygon(&[Vec3::ZERO, Vec3::X]).is_empty());
        assert_eq!(
            triangulate_polygon(&[Vec3::ZERO, Vec3::X, Vec3::Y]),
            vec![[0, 1, 2]]
        );
    }

    #[test]
    fn all_coincident_terminates() {
        let t = triangulate_polygon(&[Vec3::ONE; 7]);
        assert_eq!(t.len(), 5);
    }
}
