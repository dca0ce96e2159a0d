//! Diffuse shading of eye-ray hits four at a time, one hit per SIMD lane.
//!
//! In a [`Tracer::is_local_only`] scene in Phong mode whose lights are plain (directional, or
//! positional without attenuation or cone) and where no material's specular meets a light's,
//! a mesh hit's sample is a short, branch-free sequence of IEEE operations: interpolate, normalise,
//! flip, then per light a direction, a cosine and a product. Written over vectors of four
//! lanes (glam's `Vec4`), each step is one SIMD instruction for four hits, where the
//! per-hit path spends most of its instructions moving three-vector pieces around.
//!
//! Every operation is the one the per-hit path ([`Tracer::shade_local`], through
//! `surface_with` and [`crate::reflection::evaluate`]) performs, in the same order and without
//! fused multiply-adds, so each lane's sample is bit-identical to it (a unit test compares
//! every bit). A hit outside the fast case (a miss, an analytic shape, a colour cache, a
//! normal tilted at a silhouette, an unlit material) is handed to the per-hit path instead.

use super::{ColorCache, Sample, Tracer, BATCH};
use crate::light::LightKind;
use crate::stats::RayStats;
use glam::{BVec4A, Vec3, Vec4};
use whitted_accel::{Hit, Ray};
use whitted_scene::{FaceMaterial, Mesh, ShadingMode, Shape};

/// Hits per group: the four lanes of a glam `Vec4` (one SSE register on x86-64).
const W: usize = 4;

/// One quantity for the four hits of a group.
type Lanes = [f32; W];

/// Three components (x, y, z), each over the lanes.
type Lanes3 = [Lanes; 3];

/// A plain light as the lanes see it.
#[derive(Clone, Copy, Debug)]
pub(super) enum PlainLight {
    /// Toward a light at infinity: the unit direction.
    Directional { to_light: [f32; 3] },
    /// A positional light without attenuation or cone.
    Point { position: [f32; 3] },
}

/// A light's colours and geometry, ready for the lanes.
#[derive(Clone, Copy, Debug)]
pub(super) struct LaneLight {
    kind: PlainLight,
    ambient: [f32; 3],
    diffuse: [f32; 3],
}

/// What the lanes need of a scene they can shade.
#[derive(Clone, Debug)]
pub(super) struct LaneSetup<'s> {
    /// The lights, in the scene's order.
    lights: Vec<LaneLight>,
    /// Per object, what shading one of its hits in a lane takes; `None` for the objects
    /// whose hits take the per-hit path (analytic shapes, colour caches).
    objects: Vec<Option<LaneMesh<'s>>>,
}

impl LaneSetup<'_> {
    /// How many objects' hits the lanes shade.
    #[cfg(test)]
    pub(super) fn meshes(&self) -> usize {
        self.objects.iter().flatten().count()
    }
}

/// A mesh whose hits the lanes shade.
#[derive(Clone, Copy, Debug)]
struct LaneMesh<'s> {
    mesh: &'s Mesh,
    /// Its front face's index in the flattened [`Tracer::faces`]; the back face is next.
    front: usize,
    /// Back faces are lit with the back face's reflectances and the normal negated.
    two_sided: bool,
    /// Per side (front, lit back): whether any reflectance is non-zero. An unlit face's
    /// `evaluate` returns before the light loop, where adding the loop's zeros could still
    /// turn a -0 emission into +0, so its hits take the per-hit path.
    lit: [bool; 2],
}

/// Whether `tracer`'s eye-ray hits can be shaded in lanes, and what they need if so.
pub(super) fn lane_setup<'s>(tracer: &Tracer<'s>) -> Option<LaneSetup<'s>> {
    let lighting = &tracer.scene.lighting;
    if !tracer.local_only || lighting.shading != ShadingMode::Phong {
        return None;
    }
    let any_specular_light = tracer.lights.iter().any(|l| l.specular != Vec3::ZERO);
    let any_specular_face = tracer
        .faces
        .iter()
        .flatten()
        .any(|f| f.specular != Vec3::ZERO);
    if any_specular_light && any_specular_face {
        return None;
    }
    let lights = tracer
        .lights
        .iter()
        .map(|l| {
            let kind = match l.kind {
                LightKind::Directional { to_light } => PlainLight::Directional {
                    to_light: to_light.to_array(),
                },
                LightKind::Positional {
                    position,
                    attenuation: None,
                    spot: None,
                } => PlainLight::Point {
                    position: position.to_array(),
                },
                LightKind::Positional { .. } => return None,
            };
            Some(LaneLight {
                kind,
                ambient: l.ambient.to_array(),
                diffuse: l.diffuse.to_array(),
            })
        })
        .collect::<Option<Vec<_>>>()?;
    let lit = |f: &FaceMaterial| {
        f.ambient != Vec3::ZERO || f.diffuse != Vec3::ZERO || f.specular != Vec3::ZERO
    };
    let objects = tracer
        .scene
        .objects
        .iter()
        .zip(&tracer.caches)
        .map(|(object, cache)| match (&object.shape, cache) {
            (Shape::Mesh(mesh), ColorCache::PerHit) => {
                let m = object.material.0 as usize;
                Some(LaneMesh {
                    mesh,
                    front: 2 * m,
                    two_sided: tracer.two_sided(object),
                    lit: tracer.faces[m].each_ref().map(lit),
                })
            }
            _ => None,
        })
        .collect();
    Some(LaneSetup { lights, objects })
}

/// The inputs of one group, gathered hit by hit.
#[derive(Default)]
struct Group {
    /// Barycentrics and distance.
    u: Lanes,
    v: Lanes,
    t: Lanes,
    /// The three vertices' positions and normals, `[vertex][axis]`.
    p: [Lanes3; 3],
    n: [Lanes3; 3],
    /// Geometric normal and ray direction.
    ng: Lanes3,
    dir: Lanes3,
    /// -1 where the ray meets the back face (geometric normal flipped), else 1.
    back: Lanes,
    /// -1 where a two-sided back face is lit (shading normal flipped), else 1.
    back_lit: Lanes,
    /// The lit face, as an index into the flattened [`Tracer::faces`].
    face: [usize; W],
    /// The global ambient light the material's ambient reflects.
    global: [f32; 3],
}

impl Tracer<'_> {
    /// The samples of one traced batch (at most [`BATCH`] rays), through the lanes where they
    /// apply: `out(k, sample)` for every `k`, in order, exactly as [`Tracer::shade_local`] of
    /// each would give.
    ///
    /// The hits the lanes can take are packed four to a group whatever lies between them
    /// (misses, other shapes), so no lane is wasted on background pixels.
    #[inline(never)]
    pub(super) fn shade_lanes(
        &self,
        setup: &LaneSetup,
        rays: &[Ray],
        hits: &[Option<Hit>],
        stats: &mut RayStats,
        mut out: impl FnMut(usize, Sample),
    ) {
        debug_assert!(rays.len() <= BATCH && hits.len() == rays.len());
        let faces = self.faces.as_flattened();
        let mut samples = [Sample::default(); BATCH];
        let mut done = [false; BATCH];
        // Made once per batch: a group's unused lanes keep an earlier hit's inputs, whose
        // results are not read. Two groups, filled in turn: a full group is shaded once the
        // next one is full too. Its lanes were stored a float at a time, and loading them
        // as vectors straight away waited for those stores to reach the cache (a
        // store-forwarding stall, the lanes' hottest instruction in a profile).
        let fresh = || Group {
            global: self.params.global_ambient.to_array(),
            ..Group::default()
        };
        let mut groups = [fresh(), fresh()];
        let mut members = [[0usize; W]; 2];
        let flush = |group: &Group, members: &[usize], samples: &mut _, done: &mut _| {
            finish(group, faces, &setup.lights, members, rays, samples, done)
        };
        let (mut current, mut filled, mut pending) = (0, 0, false);
        for (k, (ray, hit)) in rays.iter().zip(hits).enumerate() {
            if let Some(hit) = hit {
                if Self::gather(setup, ray, hit, filled, &mut groups[current]) {
                    members[current][filled] = k;
                    filled += 1;
                    if filled == W {
                        let previous = current ^ 1;
                        if pending {
                            flush(
                                &groups[previous],
                                &members[previous],
                                &mut samples,
                                &mut done,
                            );
                        }
                        (current, filled, pending) = (previous, 0, true);
                    }
                }
            }
        }
        if pending {
            let previous = current ^ 1;
            flush(
                &groups[previous],
                &members[previous],
                &mut samples,
                &mut done,
            );
        }
        let partial = &members[current][..filled];
        flush(&groups[current], partial, &mut samples, &mut done);
        for (k, (ray, hit)) in rays.iter().zip(hits).enumerate() {
            let sample = if done[k] {
                stats.eye_hits += 1;
                samples[k]
            } else {
                self.shade_local(ray, *hit, stats)
            };
            out(k, sample);
        }
    }

    /// Gathers one hit into `lane` of `group`; false where the hit is not a mesh hit shaded
    /// per hit with a lit material (the per-hit path takes it).
    #[inline(always)]
    fn gather(setup: &LaneSetup, ray: &Ray, hit: &Hit, lane: usize, group: &mut Group) -> bool {
        let Some(Some(object)) = setup.objects.get(hit.geom.0 as usize) else {
            return false;
        };
        let mesh = object.mesh;
        let Some(&[i0, i1, i2]) = mesh.indices.get(hit.prim as usize) else {
            return false;
        };
        let back_face = ray.dir.dot(hit.ng) > 0.0;
        let back_lit = back_face && object.two_sided;
        if !object.lit[usize::from(back_lit)] {
            return false;
        }
        let face = object.front + usize::from(back_lit);
        for (slot, &i) in [i0, i1, i2].iter().enumerate() {
            let (Some(p), Some(n)) = (mesh.positions.get(i as usize), mesh.normals.get(i as usize))
            else {
                return false;
            };
            for axis in 0..3 {
                group.p[slot][axis][lane] = p[axis];
                group.n[slot][axis][lane] = n[axis];
            }
        }
        for axis in 0..3 {
            group.ng[axis][lane] = hit.ng[axis];
            group.dir[axis][lane] = ray.dir[axis];
        }
        group.u[lane] = hit.u;
        group.v[lane] = hit.v;
        group.t[lane] = hit.t;
        group.face[lane] = face;
        group.back[lane] = if back_face { -1.0 } else { 1.0 };
        group.back_lit[lane] = if back_lit { -1.0 } else { 1.0 };
        true
    }
}

/// Shades the group whose lanes hold the hits `members` (the rays' indices in the batch) and
/// stores their samples, except where a normal needs the silhouette tilt (left undone, for
/// the per-hit path).
#[inline(always)]
fn finish(
    group: &Group,
    faces: &[FaceMaterial],
    lights: &[LaneLight],
    members: &[usize],
    rays: &[Ray],
    samples: &mut [Sample; BATCH],
    done: &mut [bool; BATCH],
) {
    if members.is_empty() {
        return;
    }
    let (color, normal, tilted) = shade_group(group, faces, lights);
    for (lane, &k) in members.iter().enumerate() {
        if tilted & (1 << lane) != 0 {
            continue;
        }
        samples[k] = Sample {
            color: Vec3::new(color[0][lane], color[1][lane], color[2][lane]),
            depth: group.t[lane] * rays[k].dir.length(),
            normal: Vec3::new(normal[0][lane], normal[1][lane], normal[2][lane]),
        };
        done[k] = true;
    }
}

/// Three components (x, y, z), each a vector over the lanes.
type V3 = [Vec4; 3];

/// `(a.x * b.x + a.y * b.y) + a.z * b.z` per lane: glam's dot product, in its order.
#[inline(always)]
fn dot(a: &V3, b: &V3) -> Vec4 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `[f(0), f(1), f(2)]`, written out: `array::map` stayed an out-of-line call in the
/// shading loop, its result passed back through memory.
#[inline(always)]
fn per_axis<T>(mut f: impl FnMut(usize) -> T) -> [T; 3] {
    [f(0), f(1), f(2)]
}

/// Square root per lane (correctly rounded, as `f32::sqrt`).
#[inline(always)]
fn sqrt(v: Vec4) -> Vec4 {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: SSE is part of x86-64. `sqrtps` rounds correctly, as `f32::sqrt` does.
        Vec4::from(unsafe { std::arch::x86_64::_mm_sqrt_ps(v.into()) })
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let [x, y, z, w] = v.to_array();
        Vec4::new(x.sqrt(), y.sqrt(), z.sqrt(), w.sqrt())
    }
}

/// `-v` where `flip`, else `v`, per lane: a sign flip, exact.
#[inline(always)]
fn negate_where(flip: BVec4A, v: &V3) -> V3 {
    per_axis(|a| Vec4::select(flip, -v[a], v[a]))
}

/// The lanes of one gathered quantity.
#[inline(always)]
fn load(lanes: &Lanes3) -> V3 {
    per_axis(|a| Vec4::from_array(lanes[a]))
}

/// The clamped colours, the shading normals, and a bit per lane (lane 0 lowest) whose normal
/// faces away from the viewer at a silhouette (those need the per-hit path's tilt).
#[inline(always)]
fn shade_group(g: &Group, faces: &[FaceMaterial], lights: &[LaneLight]) -> (Lanes3, Lanes3, u32) {
    let (u, v) = (Vec4::from_array(g.u), Vec4::from_array(g.v));
    let w0 = Vec4::ONE - u - v;
    let blend = |q: &[Lanes3; 3]| -> V3 {
        let [q0, q1, q2] = [load(&q[0]), load(&q[1]), load(&q[2])];
        per_axis(|a| w0 * q0[a] + u * q1[a] + v * q2[a])
    };
    let point = blend(&g.p);
    let summed = blend(&g.n);
    // Vec3A::normalize_or: times 1 / sqrt(dot), unless that is not finite and positive.
    let rcp = Vec4::ONE / sqrt(dot(&summed, &summed));
    let usable = rcp.is_finite_mask() & rcp.cmpgt(Vec4::ZERO);
    let ng = load(&g.ng);
    let unit = per_axis(|a| Vec4::select(usable, summed[a] * rcp, ng[a]));
    let back = Vec4::from_array(g.back).cmplt(Vec4::ZERO);
    let back_lit = Vec4::from_array(g.back_lit).cmplt(Vec4::ZERO);
    let normal = negate_where(back_lit, &unit);
    let geometric = negate_where(back, &ng);
    let dir = load(&g.dir);
    let tilted = dot(&normal, &dir).cmpgt(Vec4::ZERO) & dot(&normal, &geometric).cmpgt(Vec4::ZERO);

    // The faces' reflectances: one splat where the lanes share a face, as they mostly do.
    let reflectance = |of: fn(&FaceMaterial) -> Vec3| -> V3 {
        let first = of(&faces[g.face[0]]);
        if g.face.iter().all(|&f| f == g.face[0]) {
            per_axis(|a| Vec4::splat(first[a]))
        } else {
            let lane = |l: usize| of(&faces[g.face[l]]);
            let [l0, l1, l2, l3] = [lane(0), lane(1), lane(2), lane(3)];
            per_axis(|a| Vec4::new(l0[a], l1[a], l2[a], l3[a]))
        }
    };
    let ambient = reflectance(|f| f.ambient);
    let diffuse = reflectance(|f| f.diffuse);
    let emission = reflectance(|f| f.emission);
    // emission + ambient * global ambient, then each light's term.
    let mut color = per_axis(|a| emission[a] + ambient[a] * Vec4::splat(g.global[a]));
    for light in lights {
        let to_light: V3 = match light.kind {
            PlainLight::Directional { to_light } => per_axis(|a| Vec4::splat(to_light[a])),
            PlainLight::Point { position } => {
                let offset = per_axis(|a| Vec4::splat(position[a]) - point[a]);
                let distance = sqrt(dot(&offset, &offset));
                // `toward`: offset / distance, or +z for a point on the light.
                let on = distance.cmpgt(Vec4::ZERO);
                let fallback = [Vec4::ZERO, Vec4::ZERO, Vec4::ONE];
                per_axis(|a| Vec4::select(on, offset[a] / distance, fallback[a]))
            }
        };
        let n_dot_l = dot(&normal, &to_light);
        // kd * Id, and whether it can add anything (`direct_possible`; no specular here).
        let product = per_axis(|a| diffuse[a] * Vec4::splat(light.diffuse[a]));
        let possible = product[0].cmpne(Vec4::ZERO)
            | product[1].cmpne(Vec4::ZERO)
            | product[2].cmpne(Vec4::ZERO);
        let lit = n_dot_l.cmpgt(Vec4::ZERO) & possible;
        for a in 0..3 {
            let term = ambient[a] * Vec4::splat(light.ambient[a]);
            // `term += through * direct` with the unit transmittance and `direct` =
            // `kd * Id * (N.L)`, then `color += factor * term` with factor 1.
            let term = Vec4::select(lit, term + Vec4::ONE * (product[a] * n_dot_l), term);
            color[a] += Vec4::ONE * term;
        }
    }
    // clamp_color: NaN to 0, then f32::clamp(0, 1) (below 0 is 0, above 1 is 1).
    let clamped = per_axis(|a| {
        let c = color[a];
        let c = Vec4::select(c.cmplt(Vec4::ZERO), Vec4::ZERO, c);
        let c = Vec4::select(c.cmpgt(Vec4::ONE), Vec4::ONE, c);
        Vec4::select(c.is_nan_mask(), Vec4::ZERO, c).to_array()
    });
    (
        clamped,
        per_axis(|a| normal[a].to_array()),
        tilted.bitmask(),
    )
}
