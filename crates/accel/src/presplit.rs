//! Early split clipping: long, thin triangles enter the build as several boxes.
//!
//! A sliver's bounding box is mostly empty space, so every ray through that space visits
//! its leaf for nothing. Ernst and Greiner ("Early Split Clipping for Bounding Volume
//! Hierarchies", IEEE Symposium on Interactive Ray Tracing 2007) split such a triangle's
//! box before the build: the triangle is clipped against a plane through the middle of its
//! box's longest axis, each side gets the bounds of its part, and the halves are split again
//! while they are still large. The BVH is then built over these references; a triangle may
//! sit in several leaves, and a ray that meets it in any of them reports the same hit.
//!
//! Conservative by construction: the clipping runs in f64 on the f32 vertices, each part's
//! bounds are widened by a bound on the f64 rounding of the crossing points and then rounded
//! outward to f32, so the boxes of a triangle's parts always cover the whole triangle (a ray
//! that hits it is always sent to one of its leaves). Only the boxes are split: the
//! intersection test always runs on the original triangle.

use glam::{DVec3, Vec3, Vec3A};
use obvhs::aabb::Aabb;
use rayon::prelude::*;

use crate::triangle::Triangle;

/// A triangle is split when its box's half area is more than this many times its own
/// area, and above the mesh's mean box. A well-shaped triangle's box has a half area of one
/// to about five times the triangle's area (an equilateral triangle facing (1, 1, 1) has
/// 4.6), a sliver's far more. A threshold near that range also splits well-shaped tilted
/// triangles, which made the bunny and the bumpy sphere slower; at 16 only slivers are
/// split: 4 of the bunny's 69,451 triangles, none of the sphere's, tetra's or teapot's, and
/// the SPD gears' fan-triangulated faces (`docs/performance.md` has the figures).
const SLIVER_RATIO: f64 = 16.0;
/// The same test for the parts of a triangle already found to be a sliver, which keep
/// splitting until they are nearer to well-shaped: on the gears a lower bar for the parts
/// than for whole triangles gained on both ray kinds (`docs/performance.md`).
const PART_RATIO: f64 = 8.0;
/// Deepest recursion: a triangle enters the build as at most `2^MAX_DEPTH` boxes.
const MAX_DEPTH: u32 = 3;
/// At most this many extra references per triangle of the mesh, so memory stays bounded.
const BUDGET: f64 = 0.5;

/// Triangles per block of the parallel passes. Fixed, so the mean's sum (blocks added in
/// order) does not depend on the number of threads.
const BLOCK: usize = 1 << 14;

/// The boxes the build sees for `triangles`, and for each the index of its triangle.
/// Triangles that are not slivers keep their single box. The box vector has room for
/// `extra` more (the spheres' and cones' boxes, appended by the builder without a copy):
/// the parts are counted first, so the vectors are allocated once at their final size,
/// which keeps the build's peak memory that of one box per reference.
///
/// Each triangle's parts are found on rayon's workers as if the budget were endless; one
/// pass in triangle order then spends the budget as a single pass from the top would, and
/// the boxes are written block by block in parallel: the same references on any number of
/// threads.
pub(crate) fn references(triangles: &[Triangle], extra: usize) -> (Vec<Aabb>, Vec<u32>) {
    if triangles.is_empty() {
        return (Vec::with_capacity(extra), Vec::new());
    }
    // Only boxes above the mean are worth splitting: a small sliver is rarely visited.
    let sums: Vec<f64> = triangles
        .par_chunks(BLOCK)
        .map(|block| block.iter().map(box_half_area).sum())
        .collect();
    let mean = sums.iter().sum::<f64>() / triangles.len() as f64;
    let mut parts: Vec<u8> = triangles
        .par_iter()
        .map(|t| sliver_parts(t, mean))
        .collect();
    let mut budget = (BUDGET * triangles.len() as f64) as usize;
    for p in &mut parts {
        if *p > 1 {
            if budget > 0 {
                budget = budget.saturating_sub(usize::from(*p) - 1);
            } else {
                *p = 1;
            }
        }
    }
    let counts: Vec<usize> = parts
        .par_chunks(BLOCK)
        .map(|block| block.iter().map(|&p| usize::from(p)).sum())
        .collect();
    let count = counts.iter().sum();
    let mut boxes: Vec<Aabb> = Vec::with_capacity(count + extra);
    let mut owner: Vec<u32> = Vec::with_capacity(count);
    // Written straight into the spare room, each block its own slice: the pages are first
    // touched on the workers, not by a fill beforehand on one thread.
    let mut slots = Vec::with_capacity(counts.len());
    let (mut box_rest, mut owner_rest) = (
        &mut boxes.spare_capacity_mut()[..count],
        &mut owner.spare_capacity_mut()[..count],
    );
    for &n in &counts {
        let (b, rest) = box_rest.split_at_mut(n);
        let (o, orest) = owner_rest.split_at_mut(n);
        slots.push((b, o));
        (box_rest, owner_rest) = (rest, orest);
    }
    triangles
        .par_chunks(BLOCK)
        .zip(parts.par_chunks(BLOCK))
        .zip(slots)
        .enumerate()
        .for_each(|(block, ((tris, parts), (boxes, owner)))| {
            let mut at = 0;
            for (k, (t, &p)) in tris.iter().zip(parts).enumerate() {
                let i = (block * BLOCK + k) as u32;
                each_part(t, p, mean, &mut |lo, hi| {
                    boxes[at].write(Aabb::new(lo, hi));
                    owner[at].write(i);
                    at += 1;
                });
            }
            // Checked, not assumed: the lengths below rest on it.
            assert_eq!(
                at,
                boxes.len(),
                "a block's parts changed between the passes"
            );
        });
    // SAFETY: the slices cover the first `count` slots of each vector's spare room, and
    // every block wrote each slot of its slice (its parts' count, checked above; a panic
    // there unwinds before this point), so those slots are initialised.
    unsafe {
        boxes.set_len(count);
        owner.set_len(count);
    }
    (boxes, owner)
}

/// The number of boxes triangle `t` enters the build as, budget aside: 1 unless it is a
/// sliver (`mean`: the mean half area of the triangles' boxes).
fn sliver_parts(t: &Triangle, mean: f64) -> u8 {
    let hb = box_half_area(t);
    let large = hb > mean && hb.is_finite();
    if !large {
        return 1;
    }
    let [a, b, c] = t.v.map(|p| p.as_dvec3());
    let area = 0.5 * (b - a).cross(c - a).length();
    let mut n = 1u8;
    if hb > SLIVER_RATIO * area {
        n = 0;
        split_triangle(t, mean, area, &mut |_, _| n += 1);
    }
    n
}

/// Emits the boxes of triangle `t` entering the build as `parts` boxes (from
/// [`sliver_parts`], or 1 where the budget ran out).
fn each_part(t: &Triangle, parts: u8, mean: f64, emit: &mut impl FnMut(Vec3A, Vec3A)) {
    let (lo, hi) = t.bounds();
    if parts == 1 {
        emit(Vec3A::from(lo), Vec3A::from(hi));
        return;
    }
    let [a, b, c] = t.v.map(|p| p.as_dvec3());
    let area = 0.5 * (b - a).cross(c - a).length();
    split_triangle(t, mean, area, emit);
}

/// Emits the boxes of a sliver's parts, each clamped to the triangle's own box.
fn split_triangle(t: &Triangle, mean: f64, area: f64, emit: &mut impl FnMut(Vec3A, Vec3A)) {
    let (lo, hi) = t.bounds();
    let (lo, hi) = (Vec3A::from(lo), Vec3A::from(hi));
    let [a, b, c] = t.v.map(|p| p.as_dvec3());
    let polygon = Polygon::from_triangle([a, b, c]);
    let magnitude = a.abs().max(b.abs()).max(c.abs()).max_element();
    split_part(
        &polygon,
        0,
        mean,
        area,
        magnitude,
        &mut |part_lo, part_hi| {
            // The triangle's own box is exact and holds every part: clamping to it keeps the
            // parts tight and finite (rounding outward near f32::MAX could reach inf).
            emit(part_lo.max(lo).min(hi), part_hi.min(hi).max(lo));
        },
    );
}

/// Half the surface area of a triangle's box, in f64 (no overflow near f32::MAX).
fn box_half_area(t: &Triangle) -> f64 {
    let (lo, hi) = t.bounds();
    half_area(lo.as_dvec3(), hi.as_dvec3())
}

/// Half the surface area of the box `[lo, hi]`.
fn half_area(lo: DVec3, hi: DVec3) -> f64 {
    let e = hi - lo;
    e.x * e.y + e.y * e.z + e.z * e.x
}

/// A convex polygon, the part of a triangle inside the cells split so far: at most the
/// triangle's three vertices plus one per clipping plane.
#[derive(Clone, Copy)]
struct Polygon {
    v: [DVec3; 3 + MAX_DEPTH as usize],
    n: usize,
}

impl Polygon {
    fn from_triangle(v: [DVec3; 3]) -> Polygon {
        let mut p = Polygon {
            v: [DVec3::ZERO; 3 + MAX_DEPTH as usize],
            n: 3,
        };
        p.v[..3].copy_from_slice(&v);
        p
    }

    fn vertices(&self) -> &[DVec3] {
        &self.v[..self.n.min(self.v.len())]
    }

    fn bounds(&self) -> (DVec3, DVec3) {
        let vs = self.vertices();
        vs.iter()
            .fold((vs[0], vs[0]), |(lo, hi), &p| (lo.min(p), hi.max(p)))
    }

    /// The parts on the `<= s` and `>= s` sides of the plane `x[axis] = s` (Sutherland and
    /// Hodgman; a vertex on the plane belongs to both). Crossing points get exactly `s` on
    /// the split axis.
    fn clip(&self, axis: usize, s: f64) -> (Polygon, Polygon) {
        let empty = Polygon {
            v: [DVec3::ZERO; 3 + MAX_DEPTH as usize],
            n: 0,
        };
        let (mut below, mut above) = (empty, empty);
        let vs = self.vertices();
        for (k, &p) in vs.iter().enumerate() {
            let q = vs[(k + 1) % vs.len()];
            if p[axis] <= s {
                below.push(p);
            }
            if p[axis] >= s {
                above.push(p);
            }
            if (p[axis] < s && q[axis] > s) || (p[axis] > s && q[axis] < s) {
                let t = (s - p[axis]) / (q[axis] - p[axis]);
                let mut x = p + (q - p) * t;
                x[axis] = s;
                below.push(x);
                above.push(x);
            }
        }
        (below, above)
    }

    fn push(&mut self, p: DVec3) {
        // A convex polygon cut by one more plane gains at most one vertex, so the capacity
        // covers the recursion depth; rounding could in principle leave a part a hair
        // non-convex and cut more often, and then `n` passes the capacity and the caller
        // keeps the unsplit part (a dropped vertex would shrink the box below the part).
        if self.n < self.v.len() {
            self.v[self.n] = p;
        }
        self.n += 1;
    }

    /// Whether every vertex the clip produced was kept.
    fn complete(&self) -> bool {
        self.n <= self.v.len()
    }
}

/// Emits the boxes of `part` (split further while it is large and the depth allows).
fn split_part(
    part: &Polygon,
    depth: u32,
    mean: f64,
    area: f64,
    magnitude: f64,
    emit: &mut impl FnMut(Vec3A, Vec3A),
) {
    let (lo, hi) = part.bounds();
    let e = hi - lo;
    let box_area = half_area(lo, hi);
    // The part's own area halves per split on average (the plane halves its box).
    let part_area = area / f64::from(1u32 << depth);
    let large = box_area > mean && box_area > PART_RATIO * part_area;
    if depth < MAX_DEPTH && large {
        let axis = if e.x >= e.y && e.x >= e.z {
            0
        } else if e.y >= e.z {
            1
        } else {
            2
        };
        let s = 0.5 * (lo[axis] + hi[axis]);
        let (below, above) = part.clip(axis, s);
        if below.n >= 3 && above.n >= 3 && below.complete() && above.complete() {
            split_part(&below, depth + 1, mean, area, magnitude, emit);
            split_part(&above, depth + 1, mean, area, magnitude, emit);
            return;
        }
    }
    let (lo, hi) = outward(lo, hi, magnitude);
    emit(lo, hi);
}

/// Bounds `(lo, hi)` computed in f64 from clipped vertices, as f32 bounds that contain the
/// exact ones. Every clipped vertex is a convex combination of the triangle's vertices, so
/// its coordinates are at most `magnitude` (the triangle's largest); each clip computes a
/// crossing point with a subtraction, a division, a product and a sum, each within 2^-53
/// of its result, so after `MAX_DEPTH` clips the error is far below the `2^-44 magnitude`
/// the bounds are widened by before they are rounded outward to f32 (whose own ulp at
/// `magnitude` is 2^-23 of it: the widening costs nothing visible).
fn outward(lo: DVec3, hi: DVec3, magnitude: f64) -> (Vec3A, Vec3A) {
    let slack = DVec3::splat(magnitude * f64::powi(2.0, -44));
    let down = |x: f64| {
        let f = x as f32;
        if f64::from(f) > x {
            f.next_down()
        } else {
            f
        }
    };
    let up = |x: f64| {
        let f = x as f32;
        if f64::from(f) < x {
            f.next_up()
        } else {
            f
        }
    };
    let lo = lo - slack;
    let hi = hi + slack;
    (
        Vec3::new(down(lo.x), down(lo.y), down(lo.z)).into(),
        Vec3::new(up(hi.x), up(hi.y), up(hi.z)).into(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Ernst and Greiner's pre-split as one pass from the top, the budget spent as it goes:
    /// the reference for the parallel passes of [`references`].
    fn one_pass(triangles: &[Triangle]) -> (Vec<Aabb>, Vec<u32>) {
        let mean = triangles
            .chunks(BLOCK)
            .map(|c| c.iter().map(box_half_area).sum::<f64>())
            .sum::<f64>()
            / triangles.len() as f64;
        let mut budget = (BUDGET * triangles.len() as f64) as usize;
        let (mut boxes, mut owner) = (Vec::new(), Vec::new());
        for (i, t) in triangles.iter().enumerate() {
            let hb = box_half_area(t);
            let [a, b, c] = t.v.map(|p| p.as_dvec3());
            let area = 0.5 * (b - a).cross(c - a).length();
            let before = owner.len();
            let mut emit = |lo, hi| {
                boxes.push(Aabb::new(lo, hi));
                owner.push(i as u32);
            };
            if budget > 0 && hb > mean && hb.is_finite() && hb > SLIVER_RATIO * area {
                split_triangle(t, mean, area, &mut emit);
                budget = budget.saturating_sub(owner.len() - before - 1);
            } else {
                let (lo, hi) = t.bounds();
                emit(lo.into(), hi.into());
            }
        }
        (boxes, owner)
    }

    #[test]
    fn the_parallel_passes_give_the_one_pass_references_on_any_number_of_threads() {
        // Three diagonal slivers to one small triangle over several blocks: each sliver wants
        // at least one extra box, the budget gives half a box per triangle, so it runs out
        // part way.
        let tris: Vec<Triangle> = (0..4 * BLOCK)
            .map(|k| {
                let p = Vec3::new(20.0 * (k / 4) as f32, 0.0, 0.0);
                let v = if k % 4 == 3 {
                    [p, p + 0.01 * Vec3::X, p + 0.01 * Vec3::Y]
                } else {
                    [p, p + Vec3::splat(10.0), p + Vec3::new(10.0, 10.01, 10.0)]
                };
                Triangle { v }
            })
            .collect();
        let (boxes, owner) = one_pass(&tris);
        let split = |i: u32| owner.iter().filter(|&&o| o == i).count() > 1;
        assert!(split(0), "the first sliver was not split");
        assert!(!split(4 * BLOCK as u32 - 2), "the budget did not run out");
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let (b, o) = pool.install(|| references(&tris, 0));
            assert_eq!(o, owner, "{threads} threads");
            let same = b
                .iter()
                .zip(&boxes)
                .all(|(x, y)| x.min == y.min && x.max == y.max);
            assert!(same && b.len() == boxes.len(), "{threads} threads");
        }
    }

    /// The boxes of triangle `i` among `references`' output.
    fn parts_of<'a>(boxes: &'a [Aabb], owner: &[u32], i: usize) -> Vec<&'a Aabb> {
        boxes
            .iter()
            .zip(owner)
            .filter(|(_, &o)| o as usize == i)
            .map(|(b, _)| b)
            .collect()
    }

    /// A fan over a regular polygon of `n` vertices in a tilted plane around `centre`,
    /// triangulated from vertex 0 as polygon files are: long slivers. Plus a few small
    /// well-shaped triangles, so the slivers' boxes are above the mean.
    fn fan(n: usize, centre: Vec3, radius: f32) -> Vec<Triangle> {
        let (u, v) = (Vec3::new(1.0, 0.3, 0.2), Vec3::new(-0.2, 1.0, 0.5));
        let at = |k: usize| {
            let a = std::f32::consts::TAU * k as f32 / n as f32;
            centre + (u * a.cos() + v * a.sin()) * radius
        };
        let mut tris: Vec<Triangle> = (1..n - 1)
            .map(|k| Triangle {
                v: [at(0), at(k), at(k + 1)],
            })
            .collect();
        let small = 0.01 * radius;
        for k in 0..3 * n {
            let p = centre + Vec3::splat(small * k as f32);
            tris.push(Triangle {
                v: [p, p + Vec3::X * small, p + Vec3::Y * small],
            });
        }
        tris
    }

    fn contains(b: &Aabb, p: DVec3) -> bool {
        let (lo, hi) = (b.min.as_dvec3(), b.max.as_dvec3());
        (0..3).all(|a| lo[a] <= p[a] && p[a] <= hi[a])
    }

    #[test]
    fn the_parts_of_a_split_triangle_cover_all_of_it() {
        let mut rng = crate::test_rng::Rng::new(7);
        for (centre, radius) in [
            (Vec3::ZERO, 1.0),
            (Vec3::new(1e4, -3e3, 7e3), 0.5),
            (Vec3::new(-2e-3, 5e-4, 1e-3), 1e-3),
        ] {
            let tris = fan(128, centre, radius);
            let (boxes, owner) = references(&tris, 0);
            assert!(boxes.len() > tris.len() + 40, "{} boxes", boxes.len());
            for (i, t) in tris.iter().enumerate() {
                let mine = parts_of(&boxes, &owner, i);
                let [a, b, c] = t.v.map(|p| p.as_dvec3());
                // Points of the exact triangle, from f64 barycentrics: the vertices, points
                // on each edge and inside.
                let mut points = vec![a, b, c];
                for _ in 0..400 {
                    let (x, y) = (rng.f64(), rng.f64());
                    let (x, y) = if x + y > 1.0 {
                        (1.0 - x, 1.0 - y)
                    } else {
                        (x, y)
                    };
                    points.push(a + (b - a) * x + (c - a) * y);
                    let e = rng.f64();
                    points.extend([a + (b - a) * e, b + (c - b) * e, c + (a - c) * e]);
                }
                for p in points {
                    assert!(
                        mine.iter().any(|b| contains(b, p)),
                        "triangle {i} at {centre}: {p} outside its {} boxes",
                        mine.len()
                    );
                }
            }
        }
    }

    #[test]
    fn slivers_are_split_into_tighter_boxes_and_others_are_not() {
        let tris = fan(128, Vec3::ZERO, 1.0);
        let (boxes, owner) = references(&tris, 0);
        let (mut before, mut after) = (0.0, 0.0);
        for (i, t) in tris.iter().enumerate() {
            let (lo, hi) = t.bounds();
            let parts = parts_of(&boxes, &owner, i);
            if i >= 126 {
                // The small, well-shaped triangles: their own exact box, once.
                assert_eq!(parts.len(), 1);
                assert_eq!((parts[0].min, parts[0].max), (lo.into(), hi.into()));
            }
            before += half_area(lo.as_dvec3(), hi.as_dvec3());
            after += parts
                .iter()
                .map(|b| half_area(b.min.as_dvec3(), b.max.as_dvec3()))
                .sum::<f64>();
        }
        // The summed box surface is what the SAH charges a ray for visiting: the parts'
        // boxes must be much tighter than the slivers' own.
        assert!(after < 0.6 * before, "{after} vs {before}");
        assert!(owner.len() <= tris.len() + (BUDGET * tris.len() as f64) as usize + 7);
    }

    #[test]
    fn a_clip_that_overflows_the_polygon_is_not_used() {
        // A zigzag (not convex) crosses the plane x = 0 at every edge: more crossings than a
        // convex part can have, and more vertices than the capacity.
        let mut zigzag = Polygon::from_triangle([DVec3::ZERO; 3]);
        zigzag.n = 0;
        for k in 0..zigzag.v.len() {
            let x = if k % 2 == 0 { -1.0 } else { 1.0 };
            zigzag.push(DVec3::new(x, k as f64, 0.0));
        }
        assert!(zigzag.complete());
        let (below, above) = zigzag.clip(0, 0.0);
        assert!(!below.complete() || !above.complete());
        // A triangle's clips always fit.
        let tri = Polygon::from_triangle([DVec3::ZERO, DVec3::X, DVec3::Y]);
        let (below, above) = tri.clip(0, 0.25);
        assert!(below.complete() && above.complete());
        assert_eq!((below.n, above.n), (4, 3));
    }

    #[test]
    fn boxes_near_the_largest_float_stay_finite() {
        let m = f32::MAX;
        let mut tris = vec![Triangle {
            v: [
                Vec3::new(-m, -m, 0.0),
                Vec3::new(m, m, 1.0),
                Vec3::new(m, m * 0.999, 0.0),
            ],
        }];
        tris.extend((0..8).map(|k| Triangle {
            v: [
                Vec3::splat(k as f32),
                Vec3::new(k as f32 + 1.0, 0.0, 0.0),
                Vec3::Y,
            ],
        }));
        let (boxes, owner) = references(&tris, 0);
        assert!(owner.iter().filter(|&&o| o == 0).count() > 1, "not split");
        for b in &boxes {
            assert!(b.min.is_finite() && b.max.is_finite(), "{b:?}");
        }
    }
}
