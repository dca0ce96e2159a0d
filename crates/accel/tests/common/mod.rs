//! Shared helpers of the integration tests: meshes, the seeded RNG, f64 reference intersections.
#![allow(dead_code)]

use std::collections::HashMap;

use glam::{DVec3, Vec3};

#[path = "../../../../tests/common/rng.rs"]
mod rng;
/// The tests' one seeded generator (`tests/common/rng.rs` of the workspace).
#[allow(unused_imports)]
pub use rng::Rng;

/// The axis-aligned box [lo, hi] as 8 shared vertices and 12 outward-wound triangles.
pub fn box_mesh(lo: Vec3, hi: Vec3) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let p = |i: u32| {
        Vec3::new(
            if i & 1 != 0 { hi.x } else { lo.x },
            if i & 2 != 0 { hi.y } else { lo.y },
            if i & 4 != 0 { hi.z } else { lo.z },
        )
    };
    let positions: Vec<Vec3> = (0..8).map(p).collect();
    // Quads (counter-clockwise seen from outside), split along one diagonal.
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
    (positions, indices)
}

/// A closed icosphere of radius 1 centred at the origin, with shared vertices.
pub fn icosphere(subdivisions: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut verts: Vec<DVec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| DVec3::new(x, y, z).normalize())
    .collect();
    let mut faces: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut cache: HashMap<(u32, u32), u32> = HashMap::new();
        let mut mid = |a: u32, b: u32, verts: &mut Vec<DVec3>| {
            let key = (a.min(b), a.max(b));
            *cache.entry(key).or_insert_with(|| {
                verts.push(((verts[a as usize] + verts[b as usize]) * 0.5).normalize());
                verts.len() as u32 - 1
            })
        };
        let mut next = Vec::with_capacity(faces.len() * 4);
        for [a, b, c] in faces {
            let ab = mid(a, b, &mut verts);
            let bc = mid(b, c, &mut verts);
            let ca = mid(c, a, &mut verts);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    (verts.iter().map(|v| v.as_vec3()).collect(), faces)
}

/// Unique undirected edges of an indexed mesh.
pub fn edges(indices: &[[u32; 3]]) -> Vec<(u32, u32)> {
    let mut e: Vec<(u32, u32)> = indices
        .iter()
        .flat_map(|&[a, b, c]| [(a, b), (b, c), (c, a)])
        .map(|(a, b)| (a.min(b), a.max(b)))
        .collect();
    e.sort_unstable();
    e.dedup();
    e
}

/// f64 reference ray/triangle: plane intersection then barycentrics. Returns
/// `(t, margin)` where margin = min barycentric (negative outside), or None if parallel.
pub fn ref_triangle(o: Vec3, d: Vec3, v: [Vec3; 3]) -> Option<(f64, f64)> {
    let (o, d) = (o.as_dvec3(), d.as_dvec3());
    let [a, b, c] = v.map(|p| p.as_dvec3());
    let (e1, e2) = (b - a, c - a);
    let n = e1.cross(e2);
    let nn = n.length_squared();
    let denom = n.dot(d);
    if nn == 0.0 || denom == 0.0 {
        return None;
    }
    let t = n.dot(a - o) / denom;
    let w = o + t * d - a;
    let u = w.cross(e2).dot(n) / nn;
    let vv = e1.cross(w).dot(n) / nn;
    Some((t, u.min(vv).min(1.0 - u - vv)))
}

/// f64 reference ray/sphere: `(t_near, t_far, margin)` with margin = (r^2 - l^2)/r^2 where l
/// is the distance from the centre to the line; for a miss (margin < 0) both t are the
/// closest approach.
pub fn ref_sphere(o: Vec3, d: Vec3, c: Vec3, r: f32) -> (f64, f64, f64) {
    let (o, d, c, r) = (o.as_dvec3(), d.as_dvec3(), c.as_dvec3(), r as f64);
    let f = o - c;
    let a = d.dot(d);
    let b = f.dot(d);
    let closest = f - (b / a) * d;
    let l2 = closest.length_squared();
    let margin = (r * r - l2) / (r * r);
    if margin < 0.0 {
        return (-b / a, -b / a, margin);
    }
    let disc = a * (r * r - l2);
    let q = -(b + disc.sqrt().copysign(b));
    let cc = f.dot(f) - r * r;
    let (t0, t1) = (q / a, cc / q);
    (t0.min(t1), t0.max(t1), margin)
}

/// One root of the f64 reference ray/cone test (of the infinite double cone or cylinder).
#[derive(Clone, Copy, Debug)]
pub struct ConeRoot {
    /// Ray parameter, Newton-refined on the implicit function.
    pub t: f64,
    /// Axial fraction `z / h` of the point (inside the open cone iff in [0, 1]).
    pub z_frac: f64,
    /// `|cos|` of the angle between the ray and the surface normal (0 = grazing).
    pub cos: f64,
    /// Radius of the cone at the point, relative to the larger radius (0 at an apex).
    pub s_rel: f64,
    /// Unit outward normal: the normalised gradient of the implicit function.
    pub normal: DVec3,
    /// Angle around the axis / 2 pi in [0, 1), from the documented reference direction.
    pub v: f64,
}

/// f64 reference ray/cone on the implicit surface `F(p) = |p - B - z w|^2 - r(z)^2 = 0`,
/// `z = (p - B) . w`, `r(z) = r0 + (r1 - r0) z / h`, evaluated directly in world space.
/// Returns the real roots (for any `z`; callers keep `z_frac` in [0, 1]) and, for a
/// near-tangent miss of the infinite surface (relative discriminant in (-1e-4, 0)), the
/// point of closest approach `t = -B / 2A` as a root with `cos = 0`.
pub fn ref_cone(
    o: Vec3,
    d: Vec3,
    base: Vec3,
    r0: f32,
    apex: Vec3,
    r1: f32,
) -> (Vec<ConeRoot>, Option<ConeRoot>) {
    let (o, d, b, a) = (o.as_dvec3(), d.as_dvec3(), base.as_dvec3(), apex.as_dvec3());
    let (r0, r1) = (r0 as f64, r1 as f64);
    let h = (a - b).length();
    let w = (a - b) / h;
    let k = (r1 - r0) / h;
    let implicit = |t: f64| {
        let p = o + t * d - b;
        let z = p.dot(w);
        let radial = p - z * w;
        let r = r0 + k * z;
        let f = radial.length_squared() - r * r;
        // dF/dp = 2 radial - 2 r k w.
        let grad = 2.0 * radial - 2.0 * r * k * w;
        (f, grad, z, radial, r)
    };
    // Quadratic coefficients A t^2 + B t + C, for the initial guesses.
    let f0 = o - b;
    let (zf, zd) = (f0.dot(w), d.dot(w));
    let (rf, rd) = (f0 - zf * w, d - zd * w);
    let sf = r0 + k * zf;
    let qa = rd.length_squared() - k * k * zd * zd;
    let qb = 2.0 * (rf.dot(rd) - k * zd * sf);
    let qc = rf.length_squared() - sf * sf;
    let disc = qb * qb - 4.0 * qa * qc;
    let scale = qb * qb + (4.0 * qa * qc).abs();
    if disc < 0.0 || scale == 0.0 {
        let near = (scale > 0.0 && disc / scale > -1e-4 && qa != 0.0).then(|| {
            let t = -qb / (2.0 * qa);
            let (_, grad, z, _, r) = implicit(t);
            ConeRoot {
                t,
                z_frac: z / h,
                cos: 0.0,
                s_rel: r / r0.max(r1),
                normal: grad.normalize(),
                v: 0.0,
            }
        });
        return (Vec::new(), near);
    }
    let q = -0.5 * (qb + disc.sqrt().copysign(qb));
    let mut guesses = vec![];
    if qa != 0.0 {
        guesses.push(q / qa);
    }
    if q != 0.0 {
        guesses.push(qc / q);
    }
    // Reference direction for v, as documented on `Hit::v`.
    let aw = w.abs();
    let axis = if aw.x <= aw.y && aw.x <= aw.z {
        DVec3::X
    } else if aw.y <= aw.z {
        DVec3::Y
    } else {
        DVec3::Z
    };
    let e1 = (axis - axis.dot(w) * w).normalize();
    let e2 = w.cross(e1);
    let roots = guesses
        .into_iter()
        .filter(|t| t.is_finite() && t.abs() < 1e12)
        .map(|mut t| {
            for _ in 0..4 {
                let (f, grad, ..) = implicit(t);
                let df = grad.dot(d);
                if df != 0.0 {
                    t -= f / df;
                }
            }
            let (_, grad, z, radial, r) = implicit(t);
            let normal = grad.normalize();
            let mut v = radial.dot(e2).atan2(radial.dot(e1)) / std::f64::consts::TAU;
            if v < 0.0 {
                v += 1.0;
            }
            ConeRoot {
                t,
                z_frac: z / h,
                cos: normal.dot(d.normalize()).abs(),
                s_rel: r / r0.max(r1),
                normal,
                v,
            }
        })
        .collect();
    (roots, None)
}

/// What the f64 reference says a single open cone does to a ray over `[tmin, tmax]`:
/// `Some(Some(root))` a clear hit, `Some(None)` a clear miss, `None` too close to call in
/// f32 (a root near a rim, near tangency, near the apex or near `tmin` / `tmax`).
pub fn ref_cone_verdict(
    o: Vec3,
    d: Vec3,
    cone: (Vec3, f32, Vec3, f32),
    tmin: f32,
    tmax: f32,
    band: f64,
) -> Option<Option<ConeRoot>> {
    let (base, r0, apex, r1) = cone;
    let (roots, near_miss) = ref_cone(o, d, base, r0, apex, r1);
    if near_miss.is_some_and(|r| r.z_frac > -band && r.z_frac < 1.0 + band) {
        return None;
    }
    let (tmin, tmax) = (tmin as f64, tmax as f64);
    let scale = d.as_dvec3().length();
    let mut best: Option<ConeRoot> = None;
    for r in roots {
        let near_t = |b: f64| (r.t - b).abs() <= band * (1.0 + b.abs()) / scale.min(1.0);
        let near_rim = r.z_frac.abs() < band || (r.z_frac - 1.0).abs() < band;
        let in_z = (0.0..=1.0).contains(&r.z_frac);
        if near_rim || near_t(tmin) || (tmax.is_finite() && near_t(tmax)) {
            return None;
        }
        if in_z && r.t >= tmin && r.t <= tmax {
            if r.cos < band * 10.0 || r.s_rel < band * 10.0 {
                return None;
            }
            if best.is_none_or(|b| r.t < b.t) {
                best = Some(r);
            }
        }
    }
    Some(best)
}

/// Unit outward normal of the reference cone's implicit function (`ref_cone`'s `F`) for a
/// point `p` near the surface and off the axis: the normalised f64 gradient at the surface
/// point with the same `z` and angle (`p`'s radial offset scaled to `r(z)`), so a point a
/// little off the surface (an f32-rounded `t`) does not tilt the reference.
pub fn ref_cone_gradient(p: DVec3, base: Vec3, r0: f32, apex: Vec3, r1: f32) -> DVec3 {
    let (b, a) = (base.as_dvec3(), apex.as_dvec3());
    let h = (a - b).length();
    let w = (a - b) / h;
    let k = (r1 as f64 - r0 as f64) / h;
    let q = p - b;
    let z = q.dot(w);
    let r = r0 as f64 + k * z;
    let radial = (q - z * w).normalize() * r;
    (2.0 * radial - 2.0 * r * k * w).normalize()
}

/// Every build preset with both traversal layouts (the 8-wide one resolves to 4-wide on a CPU
/// without AVX2), so each query test covers both node tests.
#[allow(dead_code)]
pub fn presets_and_layouts() -> Vec<(whitted_accel::BuildPreset, whitted_accel::Layout)> {
    use whitted_accel::{BuildPreset, Layout};
    BuildPreset::ALL
        .into_iter()
        .flat_map(|p| [(p, Layout::Wide4), (p, Layout::Wide8)])
        .collect()
}
