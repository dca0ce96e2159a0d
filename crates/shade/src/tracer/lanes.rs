//! Diffuse shading of eye-ray hits a group at a time, one hit per SIMD lane: eight lanes
//! with AVX2 where the CPU has it (detected once per tracer), else four (glam's `Vec4`, SSE).
//!
//! In a [`Tracer::is_local_only`] scene in Phong mode whose lights are plain (directional, or
//! positional without attenuation or cone) and where no material's specular meets a light's,
//! a mesh hit's sample is a short, branch-free sequence of IEEE operations: interpolate, normalise,
//! flip, then per light a direction, a cosine and a product. Written over vectors of lanes
//! ([`simd::Simd`]), each step is one SIMD instruction for a whole group, where the
//! per-hit path spends most of its instructions moving three-vector pieces around.
//!
//! Every operation is the one the per-hit path ([`Tracer::shade_local`], through
//! `surface_with` and [`crate::reflection::evaluate`]) performs, in the same order and without
//! fused multiply-adds, so each lane's sample is bit-identical to it at either width (a unit
//! test compares every bit of both). A hit outside the fast case (a miss, an analytic shape, a
//! colour cache, a normal tilted at a silhouette, an unlit material) is handed to the per-hit
//! path instead.

mod simd;

use super::batch::BATCH;
use super::{ColorCache, Sample, Tracer};
use crate::light::LightKind;
use crate::stats::RayStats;
use glam::{Vec3, Vec4};
use simd::Simd;
use whitted_accel::{Hit, Ray};
use whitted_scene::{FaceMaterial, Mesh, ShadingMode, Shape};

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
    /// Eight lanes with AVX2 (the CPU has it), else four. Tests clear it to check the
    /// four-lane path on CPUs with AVX2 too.
    pub(super) wide: bool,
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
    #[cfg(target_arch = "x86_64")]
    let wide = std::arch::is_x86_feature_detected!("avx2");
    #[cfg(not(target_arch = "x86_64"))]
    let wide = false;
    Some(LaneSetup {
        lights,
        objects,
        wide,
    })
}

/// The inputs of one group, gathered hit by hit, one array entry per lane of `S`.
struct Group<S: Simd> {
    /// Barycentrics and distance.
    u: S::Array,
    v: S::Array,
    t: S::Array,
    /// The three vertices' positions and normals, `[vertex][axis]`.
    p: [[S::Array; 3]; 3],
    n: [[S::Array; 3]; 3],
    /// Geometric normal and ray direction.
    ng: [S::Array; 3],
    dir: [S::Array; 3],
    /// -1 where the ray meets the back face (geometric normal flipped), else 1.
    back: S::Array,
    /// -1 where a two-sided back face is lit (shading normal flipped), else 1.
    back_lit: S::Array,
    /// The lit face, as an index into the flattened [`Tracer::faces`].
    face: S::Indices,
    /// The global ambient light the material's ambient reflects.
    global: [f32; 3],
}

impl<S: Simd> Group<S> {
    /// A group with every input zero (the lanes a partial group leaves unused keep an
    /// earlier hit's inputs; their results are not read).
    fn new(global: [f32; 3]) -> Group<S> {
        let zero = S::Array::default();
        Group {
            u: zero,
            v: zero,
            t: zero,
            p: [[zero; 3]; 3],
            n: [[zero; 3]; 3],
            ng: [zero; 3],
            dir: [zero; 3],
            back: zero,
            back_lit: zero,
            face: S::Indices::default(),
            global,
        }
    }
}

impl Tracer<'_> {
    /// The samples of one traced batch (at most [`BATCH`] rays), through the lanes where they
    /// apply: `out(k, sample)` for every `k`, in order, exactly as [`Tracer::shade_local`] of
    /// each would give.
    ///
    /// The hits the lanes can take are packed a group at a time whatever lies between them
    /// (misses, other shapes), so no lane is wasted on background pixels.
    #[inline(never)]
    pub(super) fn shade_lanes(
        &self,
        setup: &LaneSetup,
        rays: &[Ray],
        hits: &[Option<Hit>],
        stats: &mut RayStats,
        out: impl FnMut(usize, Sample),
    ) {
        #[cfg(target_arch = "x86_64")]
        if setup.wide {
            // SAFETY: `wide` is only set where the CPU has AVX2 (`lane_setup`).
            unsafe { self.shade_lanes_avx2(setup, rays, hits, stats, out) };
            return;
        }
        self.shade_lanes_in::<Vec4>(setup, rays, hits, stats, out);
    }

    /// [`Tracer::shade_lanes`] in eight lanes, compiled for AVX2.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn shade_lanes_avx2(
        &self,
        setup: &LaneSetup,
        rays: &[Ray],
        hits: &[Option<Hit>],
        stats: &mut RayStats,
        out: impl FnMut(usize, Sample),
    ) {
        self.shade_lanes_in::<simd::F8>(setup, rays, hits, stats, out);
    }

    /// [`Tracer::shade_lanes`] in the lanes of `S`.
    #[inline(always)]
    fn shade_lanes_in<S: Simd>(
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
        let global = self.params.global_ambient.to_array();
        let mut groups = [Group::<S>::new(global), Group::<S>::new(global)];
        let mut members = [S::Indices::default(); 2];
        let flush = |group: &Group<S>, members: &[usize], samples: &mut _, done: &mut _| {
            finish(group, faces, &setup.lights, members, samples, done)
        };
        let (mut current, mut filled, mut pending) = (0, 0, false);
        for (k, (ray, hit)) in rays.iter().zip(hits).enumerate() {
            if let Some(hit) = hit {
                if Self::gather(setup, ray, hit, filled, &mut groups[current]) {
                    members[current].as_mut()[filled] = k;
                    filled += 1;
                    if filled == S::W {
                        let previous = current ^ 1;
                        if pending {
                            flush(
                                &groups[previous],
                                members[previous].as_ref(),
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
                members[previous].as_ref(),
                &mut samples,
                &mut done,
            );
        }
        let partial = &members[current].as_ref()[..filled];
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
    fn gather<S: Simd>(
        setup: &LaneSetup,
        ray: &Ray,
        hit: &Hit,
        lane: usize,
        group: &mut Group<S>,
    ) -> bool {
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
                group.p[slot][axis].as_mut()[lane] = p[axis];
                group.n[slot][axis].as_mut()[lane] = n[axis];
            }
        }
        for axis in 0..3 {
            group.ng[axis].as_mut()[lane] = hit.ng[axis];
            group.dir[axis].as_mut()[lane] = ray.dir[axis];
        }
        group.u.as_mut()[lane] = hit.u;
        group.v.as_mut()[lane] = hit.v;
        group.t.as_mut()[lane] = hit.t;
        group.face.as_mut()[lane] = face;
        group.back.as_mut()[lane] = if back_face { -1.0 } else { 1.0 };
        group.back_lit.as_mut()[lane] = if back_lit { -1.0 } else { 1.0 };
        true
    }
}

/// Shades the group whose lanes hold the hits `members` (the rays' indices in the batch) and
/// stores their samples, except where a normal needs the silhouette tilt (left undone, for
/// the per-hit path).
#[inline(always)]
fn finish<S: Simd>(
    group: &Group<S>,
    faces: &[FaceMaterial],
    lights: &[LaneLight],
    members: &[usize],
    samples: &mut [Sample; BATCH],
    done: &mut [bool; BATCH],
) {
    if members.is_empty() {
        return;
    }
    let shaded = shade_group(group, faces, lights);
    let ([r, g, b], [nx, ny, nz]) = (&shaded.color, &shaded.normal);
    for (lane, &k) in members.iter().enumerate() {
        if shaded.tilted & (1 << lane) != 0 {
            continue;
        }
        let at = |a: &S::Array| a.as_ref()[lane];
        samples[k] = Sample {
            color: Vec3::new(at(r), at(g), at(b)),
            depth: at(&shaded.depth),
            normal: Vec3::new(at(nx), at(ny), at(nz)),
        };
        done[k] = true;
    }
}

/// Three components (x, y, z), each a vector over the lanes.
type V3<S> = [S; 3];

/// `(a.x * b.x + a.y * b.y) + a.z * b.z` per lane: glam's dot product, in its order.
#[inline(always)]
fn dot<S: Simd>(a: &V3<S>, b: &V3<S>) -> S {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `[f(0), f(1), f(2)]`, written out: `array::map` stayed an out-of-line call in the
/// shading loop, its result passed back through memory.
#[inline(always)]
fn per_axis<T>(mut f: impl FnMut(usize) -> T) -> [T; 3] {
    [f(0), f(1), f(2)]
}

/// `-v` where `flip`, else `v`, per lane: a sign flip, exact.
#[inline(always)]
fn negate_where<S: Simd>(flip: S::Mask, v: &V3<S>) -> V3<S> {
    per_axis(|a| S::select(flip, -v[a], v[a]))
}

/// The lanes of one gathered quantity.
#[inline(always)]
fn load<S: Simd>(lanes: &[S::Array; 3]) -> V3<S> {
    per_axis(|a| S::load(&lanes[a]))
}

/// The ambient, diffuse and emission reflectances of the lanes' faces: splats where the
/// lanes share a face, as they mostly do. A function, not a closure over a `fn` accessor:
/// left out of line, that closure called its accessor through a pointer.
#[inline(always)]
fn reflectances<S: Simd>(faces: &[FaceMaterial], face: &[usize]) -> [V3<S>; 3] {
    if face.iter().all(|&f| f == face[0]) {
        let f = &faces[face[0]];
        let splat = |r: Vec3| per_axis(|a| S::splat(r[a]));
        [splat(f.ambient), splat(f.diffuse), splat(f.emission)]
    } else {
        let mut lanes = [[S::Array::default(); 3]; 3];
        for (l, &f) in face.iter().enumerate() {
            let f = &faces[f];
            for (r, of) in lanes.iter_mut().zip([f.ambient, f.diffuse, f.emission]) {
                for a in 0..3 {
                    r[a].as_mut()[l] = of[a];
                }
            }
        }
        [
            load::<S>(&lanes[0]),
            load::<S>(&lanes[1]),
            load::<S>(&lanes[2]),
        ]
    }
}

/// `w0 q0 + u q1 + v q2` per axis and lane: the barycentric blend of three vertices'
/// quantity `q` (`[vertex][axis]`), in the per-hit path's order.
#[inline(always)]
fn blend<S: Simd>((w0, u, v): (S, S, S), q: &[[S::Array; 3]; 3]) -> V3<S> {
    let [q0, q1, q2] = [load::<S>(&q[0]), load::<S>(&q[1]), load::<S>(&q[2])];
    per_axis(|a| w0 * q0[a] + u * q1[a] + v * q2[a])
}

/// What [`shade_group`] gives per lane.
struct Shaded<S: Simd> {
    /// The clamped colour.
    color: [S::Array; 3],
    /// The shading normal.
    normal: [S::Array; 3],
    /// The hit's distance along the ray times the ray direction's length.
    depth: S::Array,
    /// A bit per lane (lane 0 lowest) whose normal faces away from the viewer at a
    /// silhouette (those need the per-hit path's tilt).
    tilted: u32,
}

/// The samples of one group's lanes (see [`Shaded`]).
#[inline(always)]
fn shade_group<S: Simd>(g: &Group<S>, faces: &[FaceMaterial], lights: &[LaneLight]) -> Shaded<S> {
    let (u, v) = (S::load(&g.u), S::load(&g.v));
    let one = S::splat(1.0);
    let zero = S::splat(0.0);
    let w0 = one - u - v;
    let point = blend((w0, u, v), &g.p);
    let summed = blend((w0, u, v), &g.n);
    // Vec3A::normalize_or: times 1 / sqrt(dot), unless that is not finite and positive.
    let rcp = one / dot(&summed, &summed).sqrt();
    let usable = rcp.finite() & rcp.gt(zero);
    let ng = load::<S>(&g.ng);
    let unit = per_axis(|a| S::select(usable, summed[a] * rcp, ng[a]));
    let back = S::load(&g.back).lt(zero);
    let back_lit = S::load(&g.back_lit).lt(zero);
    let normal = negate_where(back_lit, &unit);
    let geometric = negate_where(back, &ng);
    let dir = load::<S>(&g.dir);
    let tilted = dot(&normal, &dir).gt(zero) & dot(&normal, &geometric).gt(zero);
    // `t * |dir|`, the per-hit path's `hit.t * ray.dir.length()`.
    let depth = S::load(&g.t) * dot(&dir, &dir).sqrt();

    let [ambient, diffuse, emission] = reflectances::<S>(faces, g.face.as_ref());
    // emission + ambient * global ambient, then each light's term.
    let mut color = per_axis(|a| emission[a] + ambient[a] * S::splat(g.global[a]));
    for light in lights {
        let to_light: V3<S> = match light.kind {
            PlainLight::Directional { to_light } => per_axis(|a| S::splat(to_light[a])),
            PlainLight::Point { position } => {
                let offset = per_axis(|a| S::splat(position[a]) - point[a]);
                let distance = dot(&offset, &offset).sqrt();
                // `toward`: offset / distance, or +z for a point on the light.
                let on = distance.gt(zero);
                let fallback = [zero, zero, one];
                per_axis(|a| S::select(on, offset[a] / distance, fallback[a]))
            }
        };
        let n_dot_l = dot(&normal, &to_light);
        // kd * Id, and whether it can add anything (`direct_possible`; no specular here).
        let product = per_axis(|a| diffuse[a] * S::splat(light.diffuse[a]));
        let possible = product[0].ne(zero) | product[1].ne(zero) | product[2].ne(zero);
        let lit = n_dot_l.gt(zero) & possible;
        for a in 0..3 {
            let term = ambient[a] * S::splat(light.ambient[a]);
            // `term += through * direct` with the unit transmittance and `direct` =
            // `kd * Id * (N.L)`, then `color += factor * term` with factor 1.
            let term = S::select(lit, term + one * (product[a] * n_dot_l), term);
            color[a] = color[a] + one * term;
        }
    }
    // clamp_color: NaN to 0, then f32::clamp(0, 1) (below 0 is 0, above 1 is 1).
    let clamped = per_axis(|a| {
        let c = color[a];
        let c = S::select(c.lt(zero), zero, c);
        let c = S::select(c.gt(one), one, c);
        S::select(c.nan(), zero, c).store()
    });
    Shaded {
        color: clamped,
        normal: per_axis(|a| normal[a].store()),
        depth: depth.store(),
        tilted: S::bits(tilted),
    }
}
