//! Ear clipping: concave polygons give n - 2 triangles that tile the polygon exactly (area equal
//! to the shoelace area, every triangle inside, the winding kept); degenerate input terminates.

use glam::{DVec2, Vec3};
use whitted_scene::{newell_normal, triangulate_polygon};

/// Shoelace area of a 2D polygon (signed, counter-clockwise positive), f64.
fn shoelace(p: &[DVec2]) -> f64 {
    (0..p.len())
        .map(|i| p[i].perp_dot(p[(i + 1) % p.len()]))
        .sum::<f64>()
        / 2.0
}

/// Crossing-number point-in-polygon test.
fn inside(p: &[DVec2], q: DVec2) -> bool {
    let mut c = false;
    for i in 0..p.len() {
        let (a, b) = (p[i], p[(i + 1) % p.len()]);
        if (a.y > q.y) != (b.y > q.y) && q.x < a.x + (q.y - a.y) / (b.y - a.y) * (b.x - a.x) {
            c = !c;
        }
    }
    c
}

/// Checks the triangulation of a simple 2D polygon (placed in 3D by `embed`).
fn check(poly2: &[DVec2], embed: impl Fn(DVec2) -> Vec3) {
    let pts: Vec<Vec3> = poly2.iter().map(|&p| embed(p)).collect();
    let tris = triangulate_polygon(&pts);
    assert_eq!(tris.len(), poly2.len() - 2);
    let total = shoelace(poly2);
    let sign = total.signum();
    let mut sum = 0.0;
    for t in &tris {
        assert!(t.iter().all(|&i| (i as usize) < poly2.len()));
        let tri = t.map(|i| poly2[i as usize]);
        let a = shoelace(&tri);
        // Wound like the polygon (zero-area triangles allowed).
        assert!(
            a * sign >= -1e-12 * total.abs(),
            "triangle {t:?} wound against the polygon"
        );
        sum += a;
        if a.abs() > 1e-9 * total.abs() {
            let centroid = (tri[0] + tri[1] + tri[2]) / 3.0;
            assert!(
                inside(poly2, centroid),
                "triangle {t:?} outside the polygon"
            );
        }
    }
    assert!(
        (sum - total).abs() <= 1e-6 * total.abs(),
        "{sum} vs {total}"
    );
    // Absolute areas sum to the same: no overlapping or flipped triangles.
    let abs: f64 = tris
        .iter()
        .map(|t| shoelace(&t.map(|i| poly2[i as usize])).abs())
        .sum();
    assert!((abs - total.abs()).abs() <= 1e-6 * total.abs());
}

fn flat(p: DVec2) -> Vec3 {
    Vec3::new(p.x as f32, p.y as f32, 0.0)
}

/// The plane through (1, 2, 3) spanned by two tilted axes (normal mostly along x).
fn tilted(p: DVec2) -> Vec3 {
    let u = Vec3::new(0.2, 1.0, 0.1).normalize();
    let v = u.cross(Vec3::new(1.0, 0.1, -0.3)).normalize();
    Vec3::new(1.0, 2.0, 3.0) + u * p.x as f32 + v * p.y as f32
}

fn pts(v: &[(f64, f64)]) -> Vec<DVec2> {
    v.iter().map(|&(x, y)| DVec2::new(x, y)).collect()
}

fn star(n: usize, r0: f64, r1: f64) -> Vec<DVec2> {
    (0..2 * n)
        .map(|i| {
            let a = i as f64 * std::f64::consts::PI / n as f64;
            let r = if i % 2 == 0 { r0 } else { r1 };
            DVec2::new(r * a.cos(), r * a.sin())
        })
        .collect()
}

fn reversed(mut v: Vec<DVec2>) -> Vec<DVec2> {
    v.reverse();
    v
}

#[test]
fn an_l_shape_is_tiled_exactly_in_both_windings_and_planes() {
    let l = pts(&[
        (0.0, 0.0),
        (2.0, 0.0),
        (2.0, 1.0),
        (1.0, 1.0),
        (1.0, 3.0),
        (0.0, 3.0),
    ]);
    check(&l, flat);
    check(&l, tilted);
    check(&reversed(l), flat);
}

#[test]
fn stars_are_tiled_exactly() {
    check(&star(5, 1.0, 0.38), flat);
    check(&star(12, 2.0, 0.3), tilted);
    check(&reversed(star(7, 1.0, 0.1)), tilted);
}

#[test]
fn a_comb_of_ten_teeth_is_tiled_exactly() {
    // A base bar with 10 teeth pointing up.
    let mut v = vec![(0.0, 0.0), (20.0, 0.0)];
    for k in (0..10).rev() {
        let x = 2.0 * k as f64;
        v.extend([
            (x + 2.0, 5.0),
            (x + 1.0, 5.0),
            (x + 1.0, 1.0),
            (x + 0.0, 1.0),
        ]);
    }
    v.pop(); // (0, 1) is followed by (0, 0): drop the duplicate corner
    let comb = pts(&v);
    check(&comb, flat);
    check(&comb, tilted);
}

#[test]
fn a_144_vertex_gear_face_is_tiled_exactly() {
    // 36 teeth, 4 vertices each, as the SPD gears' faces.
    let mut v = Vec::new();
    for k in 0..36 {
        let a = k as f64 * std::f64::consts::TAU / 36.0;
        let d = std::f64::consts::TAU / 36.0 / 4.0;
        for (j, r) in [(0, 0.8), (1, 1.0), (2, 1.0), (3, 0.8)] {
            let t = a + j as f64 * d;
            v.push(DVec2::new(r * t.cos(), r * t.sin()));
        }
    }
    assert_eq!(v.len(), 144);
    check(&v, flat);
    check(&v, tilted);
}

#[test]
fn a_spiral_band_of_reflex_vertices_is_tiled_exactly() {
    // A thin concave spiral band: many reflex vertices in a row.
    let n = 40;
    let mut outer = Vec::new();
    let mut inner = Vec::new();
    for i in 0..n {
        let t = i as f64 * 0.15;
        let r = 1.0 + t;
        outer.push(DVec2::new(r * t.cos(), r * t.sin()) * 1.0);
        inner.push(DVec2::new((r - 0.5) * t.cos(), (r - 0.5) * t.sin()));
    }
    inner.reverse();
    outer.extend(inner);
    check(&outer, flat);
}

#[test]
fn collinear_vertices_are_tiled_exactly() {
    let sq = pts(&[
        (0.0, 0.0),
        (1.0, 0.0),
        (2.0, 0.0),
        (3.0, 0.0),
        (3.0, 1.0),
        (3.0, 2.0),
        (1.5, 2.0),
        (0.0, 2.0),
        (0.0, 1.0),
    ]);
    check(&sq, flat);
    check(&sq, tilted);
}

#[test]
fn duplicate_vertices_terminate() {
    let v = pts(&[
        (0.0, 0.0),
        (0.0, 0.0),
        (2.0, 0.0),
        (2.0, 0.0),
        (2.0, 0.0),
        (2.0, 1.0),
        (1.0, 1.0),
        (1.0, 1.0),
        (1.0, 3.0),
        (0.0, 3.0),
        (0.0, 0.0),
    ]);
    check(&v, flat);
}

#[test]
fn fully_degenerate_input_terminates_with_n_minus_2() {
    let line: Vec<Vec3> = (0..10).map(|i| Vec3::new(i as f32, 0.0, 0.0)).collect();
    assert_eq!(triangulate_polygon(&line).len(), 8);
    assert_eq!(newell_normal(&line), Vec3::ZERO);
    let mut back_and_forth = line.clone();
    back_and_forth.extend(line.iter().rev());
    assert_eq!(triangulate_polygon(&back_and_forth).len(), 18);
    assert_eq!(triangulate_polygon(&[Vec3::ONE; 50]).len(), 48);
}

#[test]
fn newell_normal_is_twice_the_area_vector() {
    let l: Vec<Vec3> = pts(&[
        (0.0, 0.0),
        (2.0, 0.0),
        (2.0, 1.0),
        (1.0, 1.0),
        (1.0, 3.0),
        (0.0, 3.0),
    ])
    .into_iter()
    .map(flat)
    .collect();
    assert_eq!(newell_normal(&l), Vec3::new(0.0, 0.0, 8.0));
}
