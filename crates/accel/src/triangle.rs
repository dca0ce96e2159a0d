//! The watertight ray/triangle test of Woop, Benthin and Wald.
//!
//! Sven Woop, Carsten Benthin, Ingo Wald, "Watertight Ray/Triangle Intersection",
//! Journal of Computer Graphics Techniques (JCGT) 2(1), 65-82, 2013.
//!
//! The vertices are translated to the ray origin, the axes permuted so that the dominant
//! direction axis becomes z, and the triangle sheared so that the ray becomes the +z axis.
//! Inside/outside is then decided by three 2-D edge functions. The operands of an edge
//! function depend only on the edge's two vertices, so two triangles sharing an edge compute
//! bitwise the same value with opposite sign: a ray cannot slip between them. An edge function
//! that is exactly 0 in f32 is recomputed in f64 (the products of two f32 values are exact in
//! f64). The test is two-sided (both signs of the determinant are accepted). No fused
//! multiply-add is used: contraction would break the sign symmetry.
//!
//! A hit also needs `t` above its own rounding error (pbrt-v4's conservative bound `deltaT`
//! on the computed `t`, Pharr, Jakob and Humphreys, PBR 4th ed., section 6.8.4): a ray
//! leaving a surface from a point offset by a single float cannot find that surface, or one
//! coplanar with it, at a `t` that is only rounding noise. The bound is relative to the
//! triangle's coordinates around the ray origin, so it does not depend on the scene's scale.

use glam::{DVec3, Vec3, Vec4};

use crate::{accel::TriangleInfo, ray::PreparedRay};

/// A triangle as the hot loop sees it: only its vertices.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Triangle {
    pub v: [Vec3; 3],
}

/// Distance and barycentrics of a triangle hit: `p = v0*(1-u-v) + v1*u + v2*v`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct TriangleHit {
    pub t: f32,
    pub u: f32,
    pub v: f32,
}

impl Triangle {
    /// The unit geometric normal `normalize((v1-v0) x (v2-v0))`, computed in f64; `None`
    /// for a degenerate (zero-area) triangle.
    pub fn unit_normal(&self) -> Option<Vec3> {
        let [a, b, c] = self.v.map(|p| p.as_dvec3());
        let n: DVec3 = (b - a).cross(c - a);
        if n == DVec3::ZERO || !n.is_finite() {
            return None;
        }
        let n = (n / n.length()).as_vec3();
        n.is_finite().then_some(n)
    }

    /// [`Triangle::unit_normal`] for a hit: in f32 where that is accurate, in f64 otherwise.
    /// Each component of the f32 cross product `e1 x e2` (rounded edges, rounded products and
    /// difference) is off by at most `2 gamma(3) |e1| |e2|` (Higham's bound), so
    /// `|err(n)| <= 2 sqrt(3) gamma(3) |e1| |e2|`. Where that is at most `2^-14 |n|` (the
    /// edges meet at more than about 1.2 degrees) the f32 direction is kept, within 6e-5 of
    /// the exact one; thinner triangles take the f64 path. A hit needs its normal once per
    /// ray, and the f64 square root and division were a measurable part of a primary ray.
    #[inline(always)]
    pub fn hit_normal(&self) -> Option<Vec3> {
        let [a, b, c] = self.v;
        let (e1, e2) = (b - a, c - a);
        let n = e1.cross(e2);
        let len2 = n.length_squared();
        // |err(n)| <= sqrt(3) * 2 gamma(3) |e1| |e2|; ask for |err| <= 2^-14 |n|.
        let bound = 2.0 * 3f32.sqrt() * gamma(3) * 16384.0;
        let scale2 = e1.length_squared() * e2.length_squared();
        if len2.is_normal() && len2 >= bound * bound * scale2 && scale2.is_finite() {
            let unit = n / len2.sqrt();
            if unit.is_finite() {
                return Some(unit);
            }
        }
        self.thin_normal()
    }

    /// [`Triangle::unit_normal`] out of line, for the rare hit that needs it: inlined, its
    /// operand would be spilled to the stack on every hit (see [`Triangle::hit_normal`]).
    #[cold]
    #[inline(never)]
    fn thin_normal(self) -> Option<Vec3> {
        self.unit_normal()
    }

    /// The triangle's axis-aligned bounds (exact: min/max of the vertices).
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let [a, b, c] = self.v;
        (a.min(b).min(c), a.max(b).max(c))
    }

    /// Intersects the ray with the triangle, accepting `t` in `[ray.tmin, tmax]`.
    #[inline(always)]
    pub fn intersect(&self, ray: &PreparedRay, tmax: f32) -> Option<TriangleHit> {
        // Translate to the ray origin, permute and shear: the operations of
        // `Triangle4::intersect`, in the same order.
        let [kx, ky, kz] = ray.k;
        let [sx, sy, sz] = ray.s;
        let o = ray.origin;
        let sheared = |p: Vec3| {
            let z = p[kz] - o[kz];
            let (x, y) = (p[kx] - o[kx], p[ky] - o[ky]);
            (x - sx * z, y - sy * z, sz * z)
        };
        let (ax, ay, az) = sheared(self.v[0]);
        let (bx, by, bz) = sheared(self.v[1]);
        let (cx, cy, cz) = sheared(self.v[2]);
        // Scaled barycentrics: 2-D edge functions.
        let u = cx * by - cy * bx;
        let v = ax * cy - ay * cx;
        let w = bx * ay - by * ax;
        if u == 0.0 || v == 0.0 || w == 0.0 {
            return edge_case_f64(
                [ax, ay, bx, by, cx, cy],
                [az, bz, cz],
                ray.tmin,
                tmax,
                ray.s[2],
                ray.spawned,
            );
        }
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return None;
        }
        let det = u + v + w;
        if det == 0.0 {
            return None;
        }
        let t_scaled = u * az + v * bz + w * cz;
        let inv_det = 1.0 / det;
        let t = t_scaled * inv_det;
        // Written so that NaN fails.
        if !(t >= ray.tmin && t <= tmax) {
            return None;
        }
        let delta = t_error_bound(
            [ax, bx, cx],
            [ay, by, cy],
            [az, bz, cz],
            [u, v, w],
            inv_det,
            ray.s[2],
        );
        if ray.spawned && t <= delta {
            return None;
        }
        Some(TriangleHit {
            t,
            u: v * inv_det,
            v: w * inv_det,
        })
    }
}

/// `gamma(n) = n eps / (1 - n eps)`, `eps = 2^-24`.
const fn gamma(n: u32) -> f32 {
    let ne = n as f32 * (f32::EPSILON * 0.5);
    ne / (1.0 - ne)
}

/// pbrt-v4's bound on the rounding error of the computed `t` (PBR 4th ed., 6.8.4), from the
/// translated and sheared vertex coordinates and the scaled barycentrics. `sz` = 1 / d[kz]:
/// the sheared z is in units of t, x and y in units of length, so the z term of the x and y
/// errors (from `x - sx z` with |sx| <= 1) is taken back to length by |d[kz]| = 1 / |sz|.
/// (pbrt adds the t-unit z directly, which assumes unit-length directions and rejects real
/// hits of rays whose direction is much shorter or longer than the geometry.)
#[inline(always)]
fn t_error_bound(x: [f32; 3], y: [f32; 3], z: [f32; 3], e: [f32; 3], inv_det: f32, sz: f32) -> f32 {
    let max3 = |a: [f32; 3]| a[0].abs().max(a[1].abs()).max(a[2].abs());
    let (max_x, max_y, max_z, max_e) = (max3(x), max3(y), max3(z), max3(e));
    let max_z_length = max_z / sz.abs();
    let delta_z = gamma(3) * max_z;
    let delta_x = gamma(5) * (max_x + max_z_length);
    let delta_y = gamma(5) * (max_y + max_z_length);
    let delta_e = 2.0 * (gamma(2) * max_x * max_y + delta_y * max_x + delta_x * max_y);
    3.0 * (gamma(3) * max_e * max_z + delta_e * max_z + delta_z * max_e) * inv_det.abs()
}

/// Four triangles in SoA order (`v[vertex][axis][lane]`), tested against one ray at once,
/// with each lane's mesh and triangle ids (read only for the final hit, but from the cache
/// lines the test just loaded). Unused lanes repeat the first lane.
#[repr(C, align(16))]
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Triangle4 {
    pub v: [[[f32; 4]; 3]; 3],
    /// [`crate::GeomId`] of each lane.
    pub geom: [u32; 4],
    /// Index of each lane's triangle within its mesh.
    pub prim: [u32; 4],
}

/// Per-lane results of [`Triangle4::intersect`].
pub(crate) struct Lanes {
    /// Lanes hit with `t` in `[tmin, tmax]` (edge functions all non-zero).
    pub hit: u32,
    /// Lanes with an edge function exactly 0 in f32: decide them with the scalar
    /// [`Triangle::intersect`] (its f64 path).
    pub edge: u32,
    pub t: [f32; 4],
    pub u: [f32; 4],
    pub v: [f32; 4],
}

impl Triangle4 {
    /// Packs one to four triangles with their ids. Missing lanes repeat the first triangle
    /// and its ids: a duplicate lane can only report the same hit, and unlike NaN padding it
    /// takes the early exit of a packet that misses.
    pub fn new(tris: [Option<(Triangle, TriangleInfo)>; 4]) -> Triangle4 {
        let mut v = [[[f32::NAN; 4]; 3]; 3];
        let (mut geom, mut prim) = ([0; 4], [0; 4]);
        let first = tris.iter().flatten().next().copied();
        for (lane, t) in tris.iter().enumerate() {
            if let Some((t, info)) = t.or(first) {
                for (j, p) in t.v.iter().enumerate() {
                    for axis in 0..3 {
                        v[j][axis][lane] = p[axis];
                    }
                }
                geom[lane] = info.geom.0;
                prim[lane] = info.prim;
            }
        }
        Triangle4 { v, geom, prim }
    }

    /// Lane `lane` as a scalar triangle.
    pub fn lane(&self, lane: usize) -> Triangle {
        // Not `[0, 1, 2].map(..)`: that stayed an out-of-line call, whose result went
        // through memory in pieces the hit normal then loaded whole.
        let vertex =
            |j: usize| Vec3::new(self.v[j][0][lane], self.v[j][1][lane], self.v[j][2][lane]);
        Triangle {
            v: [vertex(0), vertex(1), vertex(2)],
        }
    }

    /// [`Triangle::intersect`] on four triangles: the same operations in the same order per
    /// lane (`a[kx] - sx a[kz]`, `a[ky] - sy a[kz]` and `sz a[kz]` after the translation),
    /// so every non-edge lane decides and computes exactly as the scalar test does; edge
    /// lanes are left to the scalar test.
    #[inline(always)]
    pub fn intersect(&self, ray: &PreparedRay, tmax: f32) -> Lanes {
        let [kx, ky, kz] = ray.k;
        let o = ray.origin.to_array();
        let (sx, sy, sz) = (
            Vec4::splat(ray.s[0]),
            Vec4::splat(ray.s[1]),
            Vec4::splat(ray.s[2]),
        );
        let (okx, oky, okz) = (Vec4::splat(o[kx]), Vec4::splat(o[ky]), Vec4::splat(o[kz]));
        let sheared = |j: usize| {
            let az = Vec4::from(self.v[j][kz]) - okz;
            let ax = Vec4::from(self.v[j][kx]) - okx;
            let ay = Vec4::from(self.v[j][ky]) - oky;
            (ax - sx * az, ay - sy * az, sz * az)
        };
        let (ax, ay, az) = sheared(0);
        let (bx, by, bz) = sheared(1);
        let (cx, cy, cz) = sheared(2);
        let u = cx * by - cy * bx;
        let v = ax * cy - ay * cx;
        let w = bx * ay - by * ax;
        let zero = Vec4::ZERO;
        let edge = (u.cmpeq(zero) | v.cmpeq(zero) | w.cmpeq(zero)).bitmask();
        // Lanes whose three edge functions share a sign. For the non-edge lanes (all three
        // non-zero) this is the scalar test's inside rule, and their sum `det` cannot be 0.
        let inside = !mixed_signs(u, v, w) & !edge & 0xF;
        let det = u + v + w;
        // Most packets a ray reaches miss: decide that before the division and the bound.
        if inside == 0 {
            return Lanes {
                hit: 0,
                edge,
                t: [0.0; 4],
                u: [0.0; 4],
                v: [0.0; 4],
            };
        }
        let t_scaled = u * az + v * bz + w * cz;
        let inv_det = Vec4::ONE / det;
        let t = t_scaled * inv_det;
        let mut ok =
            inside & (t.cmpge(Vec4::splat(ray.tmin)) & t.cmple(Vec4::splat(tmax))).bitmask();
        if ray.spawned && ok != 0 {
            // The same bound on t's rounding error as the scalar test, per lane.
            let max3 = |a: Vec4, b: Vec4, c: Vec4| a.abs().max(b.abs()).max(c.abs());
            let (max_x, max_y, max_z) = (max3(ax, bx, cx), max3(ay, by, cy), max3(az, bz, cz));
            let max_e = max3(u, v, w);
            let max_z_length = max_z / sz.abs();
            let delta_z = gamma(3) * max_z;
            let delta_x = gamma(5) * (max_x + max_z_length);
            let delta_y = gamma(5) * (max_y + max_z_length);
            let delta_e = 2.0 * (gamma(2) * max_x * max_y + delta_y * max_x + delta_x * max_y);
            let delta_t = 3.0
                * (gamma(3) * max_e * max_z + delta_e * max_z + delta_z * max_e)
                * inv_det.abs();
            ok &= t.cmpgt(delta_t).bitmask();
        }
        Lanes {
            hit: ok,
            edge,
            t: t.to_array(),
            u: (v * inv_det).to_array(),
            v: (w * inv_det).to_array(),
        }
    }
}

/// Lanes where the signs of `u`, `v` and `w` are not all the same (sign bits, so `-0.0`
/// counts as negative; lanes with a zero are handled as edge lanes anyway). NaN lanes may
/// come out either way; their `t` is NaN and fails the range test.
#[inline(always)]
fn mixed_signs(u: Vec4, v: Vec4, w: Vec4) -> u32 {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    {
        use std::arch::x86_64::{__m128, _mm_movemask_ps, _mm_or_ps, _mm_xor_ps};
        let (u, v, w) = (__m128::from(u), __m128::from(v), __m128::from(w));
        // SAFETY: SSE2 is enabled for this target (the cfg above).
        unsafe { _mm_movemask_ps(_mm_or_ps(_mm_xor_ps(u, v), _mm_xor_ps(u, w))) as u32 }
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
    {
        let zero = Vec4::ZERO;
        let neg = u.cmplt(zero) | v.cmplt(zero) | w.cmplt(zero);
        let pos = u.cmpgt(zero) | v.cmpgt(zero) | w.cmpgt(zero);
        (neg & pos).bitmask()
    }
}

/// The rest of the test in f64, for rays that hit an edge function of exactly 0 in f32
/// (the ray passes through, or within rounding of, an edge or a vertex).
#[cold]
#[inline(never)]
fn edge_case_f64(
    xy: [f32; 6],
    z: [f32; 3],
    tmin: f32,
    tmax: f32,
    sz: f32,
    spawned: bool,
) -> Option<TriangleHit> {
    let [ax, ay, bx, by, cx, cy] = xy.map(f64::from);
    let [az, bz, cz] = z.map(f64::from);
    let u = cx * by - cy * bx;
    let v = ax * cy - ay * cx;
    let w = bx * ay - by * ax;
    if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
        return None;
    }
    let det = u + v + w;
    if det == 0.0 {
        return None;
    }
    let t = ((u * az + v * bz + w * cz) / det) as f32;
    if !(t >= tmin && t <= tmax) {
        return None;
    }
    // The inputs carry the f32 rounding of the translation and shear: the same bound applies.
    let delta = t_error_bound(
        [xy[0], xy[2], xy[4]],
        [xy[1], xy[3], xy[5]],
        z,
        [u as f32, v as f32, w as f32],
        (1.0 / det) as f32,
        sz,
    );
    if spawned && t <= delta {
        return None;
    }
    Some(TriangleHit {
        t,
        u: (v / det) as f32,
        v: (w / det) as f32,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ray::Ray;

    fn prep(o: Vec3, d: Vec3) -> PreparedRay {
        PreparedRay::new(&Ray::new(o, d, 0.0, f32::INFINITY)).unwrap()
    }

    #[test]
    fn hits_centre_with_barycentrics() {
        let tri = Triangle {
            v: [Vec3::ZERO, Vec3::X, Vec3::Y],
        };
        let r = prep(Vec3::new(0.25, 0.5, 2.0), -Vec3::Z);
        let h = tri.intersect(&r, f32::INFINITY).unwrap();
        assert_eq!(h.t, 2.0);
        assert!((h.u - 0.25).abs() < 1e-6 && (h.v - 0.5).abs() < 1e-6);
        // Two-sided.
        let r = prep(Vec3::new(0.25, 0.5, -2.0), Vec3::Z);
        assert_eq!(tri.intersect(&r, f32::INFINITY).unwrap().t, 2.0);
        // Vertex and edge hits (edge functions exactly 0).
        let r = prep(Vec3::new(0.0, 0.0, 1.0), -Vec3::Z);
        assert!(tri.intersect(&r, f32::INFINITY).is_some());
        let r = prep(Vec3::new(0.5, 0.0, 1.0), -Vec3::Z);
        assert!(tri.intersect(&r, f32::INFINITY).is_some());
        // Outside.
        let r = prep(Vec3::new(0.6, 0.6, 1.0), -Vec3::Z);
        assert!(tri.intersect(&r, f32::INFINITY).is_none());
    }

    #[test]
    fn degenerate_has_no_normal() {
        let tri = Triangle {
            v: [Vec3::ZERO, Vec3::X, Vec3::X * 2.0],
        };
        assert!(tri.unit_normal().is_none());
        let tri = Triangle {
            v: [Vec3::ZERO, Vec3::X, Vec3::Y],
        };
        assert_eq!(tri.unit_normal(), Some(Vec3::Z));
    }

    /// The f32 fast path agrees with the exact normal (an f64 cross product of the f32
    /// vertices, computed here) to its documented 6e-5, on triangles from fat to slivers
    /// (edge angles down to 1e-6 rad, where the f64 path takes over) and far from the origin;
    /// degenerate ones have none on either path.
    #[test]
    fn hit_normal_is_within_its_bound_of_the_exact_normal() {
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        let mut unit = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 40) as f32 / (1u64 << 24) as f32
        };
        let mut worst = 0.0f64;
        for i in 0..20_000 {
            let offset = [0.0, 1e3, -1e5][i % 3];
            let thin = [1.0, 1e-2, 1e-3, 1e-4, 1e-6][i % 5];
            let a = Vec3::new(unit(), unit(), unit()) + Vec3::splat(offset);
            let e1 = Vec3::new(unit() - 0.5, unit() - 0.5, unit() - 0.5);
            let side = Vec3::new(unit() - 0.5, unit() - 0.5, unit() - 0.5);
            let tri = Triangle {
                v: [a, a + e1, a + e1 * unit() + side * thin],
            };
            let [p, q, r] = tri.v.map(|p| p.as_dvec3());
            let exact = (q - p).cross(r - p);
            match tri.hit_normal() {
                None => assert!(exact.length() == 0.0 || !exact.is_finite(), "{tri:?}"),
                Some(n) => {
                    let exact = exact.normalize();
                    let n = n.as_dvec3();
                    assert!((n.length() - 1.0).abs() < 1e-6, "{tri:?}");
                    worst = worst.max((n - exact).length());
                }
            }
        }
        assert!(worst <= 6.2e-5, "worst direction error {worst}");
    }

    #[test]
    fn hit_normal_of_a_degenerate_triangle_is_none() {
        for v in [
            [Vec3::ZERO, Vec3::X, Vec3::X * 2.0],
            [Vec3::ONE; 3],
            [Vec3::ZERO, Vec3::splat(1e-30), Vec3::new(1e-30, 2e-30, 0.0)],
        ] {
            assert_eq!(Triangle { v }.hit_normal(), Triangle { v }.unit_normal());
        }
    }
}
