//! Eye-ray hits on meshes shaded a group at a time, one hit per SIMD lane: eight lanes with
//! AVX2 where the CPU has it (detected once per tracer), else four (glam's `Vec4`, SSE).
//!
//! A group runs the same generic bodies the per-hit path runs in one lane
//! ([`super::surface::mesh_surface`], [`Tracer::local_in`] and through it
//! [`crate::reflection::evaluate_in`]): the lanes only gather the hits and scatter the
//! samples, so each lane's sample is bit-identical to the per-hit path's at either width (a
//! unit test compares every bit). Where one hit would skip a step (no specular, a light's
//! cone, a normal that needs no tilt), a select keeps the lane as it was, and a step no lane
//! needs is skipped for the whole group.
//!
//! The groups take mesh hits shaded per hit (Phong mode) whose material spawns no secondary
//! ray from an eye ray; misses, analytic shapes and mirrors or glass take the per-hit path.

use super::batch::BATCH;
use super::local::Shadowed;
use super::surface::{blend, mesh_surface, Corners};
use super::{ColorCache, Sample, Tracer};
use crate::lanes::{self, Simd, Stored, Vector};
use crate::reflection::{clamp_in, Reflectances};
use crate::stats::RayStats;
use glam::{Vec3, Vec4};
use whitted_accel::{Hit, Ray};
use whitted_scene::{FaceMaterial, Mesh, ShadingMode, Shape};

/// What the lanes need of a scene they can shade.
#[derive(Clone, Debug)]
pub(super) struct LaneSetup<'s> {
    /// Per object, what shading one of its hits in a lane takes; `None` for the objects
    /// whose hits take the per-hit path.
    objects: Vec<Option<LaneMesh<'s>>>,
    /// Eight lanes with AVX2 (the CPU has it), else four. Tests clear it to check the
    /// four-lane path on CPUs with AVX2 too.
    pub(super) wide: bool,
    /// Some object the lanes take has vertex colours.
    any_colors: bool,
    /// Some object the lanes take has a diffuse map (GL_MODULATE, single colour).
    any_textured: bool,
}

impl LaneSetup<'_> {
    /// How many objects' hits the lanes shade.
    #[cfg(test)]
    pub(super) fn meshes(&self) -> usize {
        self.objects.iter().flatten().count()
    }

    /// How many of them are textured.
    #[cfg(test)]
    pub(super) fn textured(&self) -> usize {
        self.objects.iter().flatten().filter(|o| o.textured).count()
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
    /// Its vertex colours and the terms they replace, if it has both.
    colors: Option<(&'s [Vec3], [bool; 4])>,
    /// Its material's one map is the diffuse map: each hit's texel modulates its colour.
    textured: bool,
}

/// Which of `tracer`'s eye-ray hits can be shaded in lanes, if any.
pub(super) fn lane_setup<'s>(tracer: &Tracer<'s>) -> Option<LaneSetup<'s>> {
    let lighting = &tracer.scene.lighting;
    if lighting.shading != ShadingMode::Phong {
        return None;
    }
    let objects: Vec<_> = tracer
        .scene
        .objects
        .iter()
        .zip(&tracer.caches)
        .map(|(object, cache)| {
            let material = tracer.material(object);
            let spawns = lighting.max_depth > 1
                && (material.reflectivity != Vec3::ZERO || material.transparency != Vec3::ZERO);
            // A diffuse map modulates the lanes' colours, texel by texel; the other maps
            // (which change the reflectances) and the separate specular colour take the
            // per-hit path.
            let maps = &material.maps;
            let textured = maps.diffuse.is_some();
            let lanes_can = maps.ambient.is_none()
                && maps.specular.is_none()
                && maps.shininess.is_none()
                && maps.alpha.is_none()
                && maps.bump.is_none()
                && maps.normal.is_none()
                && !(textured && tracer.separate_specular());
            match (&object.shape, cache) {
                (Shape::Mesh(mesh), ColorCache::PerHit) if !spawns && lanes_can => Some(LaneMesh {
                    mesh,
                    front: 2 * object.material.0 as usize,
                    two_sided: tracer.two_sided(object),
                    colors: tracer.vertex_colors(object),
                    textured,
                }),
                _ => None,
            }
        })
        .collect();
    if objects.iter().all(Option::is_none) {
        return None;
    }
    #[cfg(target_arch = "x86_64")]
    let wide = std::arch::is_x86_feature_detected!("avx2");
    #[cfg(not(target_arch = "x86_64"))]
    let wide = false;
    let any_colors = objects.iter().flatten().any(|o| o.colors.is_some());
    let any_textured = objects.iter().flatten().any(|o| o.textured);
    Some(LaneSetup {
        objects,
        wide,
        any_colors,
        any_textured,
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
    /// -1 where the mesh is lit on both sides, else 1.
    two_sided: S::Array,
    /// The lit face, as an index into the flattened [`Tracer::faces`].
    face: S::Indices,
    /// The three vertices' colours, `[vertex][axis]`, where `colored`.
    c: [[S::Array; 3]; 3],
    /// -1 where the vertex colour replaces the ambient, diffuse, specular, emission term.
    terms: [S::Array; 4],
    /// Some lane since the group was last started holds a mesh with vertex colours.
    colored: bool,
    /// Each lane's diffuse-map texel (1 where its mesh has none), where the scene's lanes
    /// take a textured mesh (`textured`).
    texel: [S::Array; 3],
    textured: bool,
}

impl<S: Simd> Group<S> {
    /// A group with every input zero (the lanes a partial group leaves unused keep an
    /// earlier hit's inputs; their results are not read).
    fn new() -> Group<S> {
        let zero = S::Array::default();
        Group {
            u: zero,
            v: zero,
            t: zero,
            p: [[zero; 3]; 3],
            n: [[zero; 3]; 3],
            ng: [zero; 3],
            dir: [zero; 3],
            two_sided: zero,
            face: S::Indices::default(),
            c: [[zero; 3]; 3],
            terms: [zero; 4],
            colored: false,
            texel: [zero; 3],
            textured: false,
        }
    }
}

impl Tracer<'_> {
    /// The samples of one traced batch (at most [`BATCH`] rays), through the lanes where they
    /// apply: `out(k, sample)` for every `k`, in order, exactly as the per-hit path of each
    /// would give (`SPAWNS`: [`Tracer::shade_primary`], else [`Tracer::shade_local`]).
    ///
    /// The hits the lanes can take are packed a group at a time whatever lies between them
    /// (misses, other shapes), so no lane is wasted on background pixels.
    #[inline(never)]
    pub(super) fn shade_lanes<const SPAWNS: bool>(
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
            unsafe { self.shade_lanes_avx2::<SPAWNS>(setup, rays, hits, stats, out) };
            return;
        }
        self.shade_lanes_in::<Vec4, SPAWNS>(setup, rays, hits, stats, out);
    }

    /// [`Tracer::shade_lanes`] in eight lanes, compiled for AVX2.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn shade_lanes_avx2<const SPAWNS: bool>(
        &self,
        setup: &LaneSetup,
        rays: &[Ray],
        hits: &[Option<Hit>],
        stats: &mut RayStats,
        out: impl FnMut(usize, Sample),
    ) {
        self.shade_lanes_in::<lanes::F8, SPAWNS>(setup, rays, hits, stats, out);
    }

    /// [`Tracer::shade_lanes`] in the lanes of `S`.
    #[inline(always)]
    fn shade_lanes_in<S: Simd, const SPAWNS: bool>(
        &self,
        setup: &LaneSetup,
        rays: &[Ray],
        hits: &[Option<Hit>],
        stats: &mut RayStats,
        mut out: impl FnMut(usize, Sample),
    ) {
        debug_assert!(rays.len() <= BATCH && hits.len() == rays.len());
        let mut samples = [Sample::default(); BATCH];
        let mut done = [false; BATCH];
        // Made once per batch: a group's unused lanes keep an earlier hit's inputs, whose
        // results are not read. Two groups, filled in turn: a full group is shaded once the
        // next one is full too. Its lanes were stored a float at a time, and loading them
        // as vectors straight away waited for those stores to reach the cache (a
        // store-forwarding stall, the lanes' hottest instruction in a profile).
        let mut groups = [Group::<S>::new(), Group::<S>::new()];
        for group in &mut groups {
            group.textured = setup.any_textured;
        }
        let mut members = [S::Indices::default(); 2];
        let (mut current, mut filled, mut pending) = (0, 0, false);
        for (k, (ray, hit)) in rays.iter().zip(hits).enumerate() {
            if let Some(hit) = hit {
                if Self::gather(setup, ray, hit, filled, &mut groups[current]) {
                    if setup.any_textured {
                        self.gather_texel(setup, ray, hit, filled, &mut groups[current]);
                    }
                    members[current].as_mut()[filled] = k;
                    filled += 1;
                    if filled == S::W {
                        let previous = current ^ 1;
                        if pending {
                            let group = (&groups[previous], members[previous].as_ref());
                            self.finish::<S, SPAWNS>(group, &mut samples, &mut done, stats);
                        }
                        (current, filled, pending) = (previous, 0, true);
                    }
                }
            }
        }
        if pending {
            let previous = current ^ 1;
            let group = (&groups[previous], members[previous].as_ref());
            self.finish::<S, SPAWNS>(group, &mut samples, &mut done, stats);
        }
        let partial = (&groups[current], &members[current].as_ref()[..filled]);
        self.finish::<S, SPAWNS>(partial, &mut samples, &mut done, stats);
        for (k, (ray, hit)) in rays.iter().zip(hits).enumerate() {
            let sample = if done[k] {
                stats.eye_hits += 1;
                samples[k]
            } else if SPAWNS {
                self.shade_primary(ray, *hit, stats)
            } else {
                self.shade_local(ray, *hit, stats)
            };
            out(k, sample);
        }
    }

    /// Gathers one hit into `lane` of `group`; false where the hit is not on a mesh the
    /// lanes shade (the per-hit path takes it).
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
        // The same test the surface body makes, for the face's reflectances.
        let back_lit = ray.dir.dot(hit.ng) > 0.0 && object.two_sided;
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
        group.face.as_mut()[lane] = object.front + usize::from(back_lit);
        group.two_sided.as_mut()[lane] = if object.two_sided { -1.0 } else { 1.0 };
        if !setup.any_colors {
            return true;
        }
        if lane == 0 {
            group.colored = false;
        }
        // Colours and terms are written only once a lane of the group has colours (the
        // lanes before it then get "no term"): a scene without them pays one test per hit.
        let terms = match object.colors {
            Some((colors, terms)) => {
                for (slot, &i) in [i0, i1, i2].iter().enumerate() {
                    let Some(c) = colors.get(i as usize) else {
                        return false;
                    };
                    for axis in 0..3 {
                        group.c[slot][axis].as_mut()[lane] = c[axis];
                    }
                }
                if !group.colored {
                    for lanes in &mut group.terms {
                        lanes.as_mut()[..lane].fill(1.0);
                    }
                    group.colored = true;
                }
                terms
            }
            None if group.colored => [false; 4],
            None => return true,
        };
        for (lanes, replaced) in group.terms.iter_mut().zip(terms) {
            lanes.as_mut()[lane] = if replaced { -1.0 } else { 1.0 };
        }
        true
    }

    /// Writes the texel the hit's diffuse map reads (1 without one) into `lane` of `group`:
    /// the per-hit path's lookup, with the eye rays' differentials.
    #[inline(never)]
    fn gather_texel<S: Simd>(
        &self,
        setup: &LaneSetup,
        ray: &Ray,
        hit: &Hit,
        lane: usize,
        group: &mut Group<S>,
    ) {
        let textured =
            matches!(setup.objects.get(hit.geom.0 as usize), Some(Some(o)) if o.textured);
        let texel = if textured {
            let object = self.object(hit);
            let diff = self.eye_differential.as_ref();
            self.texels(object, ray, hit, diff, false)
                .and_then(|t| t.diffuse)
                .unwrap_or(Vec3::ONE)
        } else {
            Vec3::ONE
        };
        for axis in 0..3 {
            group.texel[axis].as_mut()[lane] = texel[axis];
        }
    }

    /// Shades the group whose lanes hold the hits `members` (the rays' indices in the batch)
    /// and stores their samples.
    #[inline(always)]
    fn finish<S: Simd, const SPAWNS: bool>(
        &self,
        (group, members): (&Group<S>, &[usize]),
        samples: &mut [Sample; BATCH],
        done: &mut [bool; BATCH],
        stats: &mut RayStats,
    ) {
        if members.is_empty() {
            return;
        }
        let active = (1 << members.len()) - 1;
        let (color, normal, depth) = self.shade_group::<S, SPAWNS>(group, active, stats);
        // Stored once, not per lane (and not through `array::map`, whose closure can stay out
        // of line, compiled without AVX2).
        let ([r, g, b], [x, y, z]) = (color.axes(), normal.axes());
        let [r, g, b, x, y, z] = [
            r.store(),
            g.store(),
            b.store(),
            x.store(),
            y.store(),
            z.store(),
        ];
        let depth = depth.store();
        for (lane, &k) in members.iter().enumerate() {
            let at = |a: &S::Array| a.as_ref()[lane];
            samples[k] = Sample {
                color: Vec3::new(at(&r), at(&g), at(&b)),
                depth: at(&depth),
                normal: Vec3::new(at(&x), at(&y), at(&z)),
            };
            done[k] = true;
        }
    }

    /// The clamped colours, shading normals and depths of one group's lanes (those whose bit
    /// is set in `active`): the per-hit path's surface and model bodies, run over the group.
    #[inline(always)]
    fn shade_group<S: Simd, const SPAWNS: bool>(
        &self,
        g: &Group<S>,
        active: u32,
        stats: &mut RayStats,
    ) -> (S::V3, S::V3, S) {
        let zero = S::splat(0.0);
        let load = load3::<S>;
        let corners = Corners {
            u: S::load(&g.u),
            v: S::load(&g.v),
            p: [load(&g.p[0]), load(&g.p[1]), load(&g.p[2])],
            n: [load(&g.n[0]), load(&g.n[1]), load(&g.n[2])],
            ng: load(&g.ng),
        };
        let dir = load(&g.dir);
        let two_sided = S::load(&g.two_sided).lt(zero);
        let surface = mesh_surface::<S, SPAWNS>(&corners, dir, two_sided, self.switches());
        // `t * |dir|`, the per-hit path's `hit.t * ray.dir.length()`.
        let depth = S::load(&g.t) * dir.dot(dir).sqrt();
        // V: the infinite viewer's, or `-ray.dir.normalize()` (glam: times 1 / length).
        let to_viewer = if self.scene.lighting.local_viewer {
            -dir.times(S::splat(1.0) / dir.dot(dir).sqrt())
        } else {
            S::V3::splat(self.backward)
        };
        let mut material = reflectances::<S>(self.faces.as_flattened(), g.face.as_ref());
        if g.colored {
            let w = [S::splat(1.0) - corners.u - corners.v, corners.u, corners.v];
            let c = [load(&g.c[0]), load(&g.c[1]), load(&g.c[2])];
            let [a, d, s, e] = &g.terms;
            let terms = [
                S::load(a).lt(zero),
                S::load(d).lt(zero),
                S::load(s).lt(zero),
                S::load(e).lt(zero),
            ];
            material = material.with_color(blend::<S>(&w, &c), terms);
        }
        let at = Shadowed {
            point: surface.point,
            shadow_point: surface.shadow_point,
            error: surface.error,
        };
        let geometric = Stored::<S>::new(surface.geometric);
        let [color, _] = self.local_in::<S, false>(
            &at,
            surface.shading,
            to_viewer,
            &material,
            active,
            stats,
            |lane, sample| {
                // Leave from the side of the surface the light is on.
                let geometric = geometric.lane(lane);
                if geometric.dot(sample.to_light) >= 0.0 {
                    geometric
                } else {
                    -geometric
                }
            },
        );
        let mut color = clamp_in::<S>(color);
        if g.textured {
            // GL_MODULATE on the clamped colour, clamped again as the per-hit path's sample.
            color = clamp_in::<S>(load(&g.texel) * color);
        }
        (color, surface.shading, depth)
    }
}

/// The lanes of one gathered quantity.
#[inline(always)]
fn load3<S: Simd>(q: &[S::Array; 3]) -> S::V3 {
    S::V3::from_axes([S::load(&q[0]), S::load(&q[1]), S::load(&q[2])])
}

/// The reflectances of the lanes' faces: splats where the lanes share a face, as they mostly
/// do. A function, not a closure over a `fn` accessor: left out of line, that closure called
/// its accessor through a pointer.
#[inline(always)]
fn reflectances<S: Simd>(faces: &[FaceMaterial], face: &[usize]) -> Reflectances<S> {
    if face.iter().all(|&f| f == face[0]) {
        return Reflectances::splat(&faces[face[0]]);
    }
    let mut lanes = [[S::Array::default(); 3]; 4];
    let mut shininess = S::Array::default();
    for (l, &f) in face.iter().enumerate() {
        let f = &faces[f];
        let of = [f.ambient, f.diffuse, f.specular, f.emission];
        for (r, of) in lanes.iter_mut().zip(of) {
            for a in 0..3 {
                r[a].as_mut()[l] = of[a];
            }
        }
        shininess.as_mut()[l] = f.shininess;
    }
    let load = load3::<S>;
    Reflectances {
        ambient: load(&lanes[0]),
        diffuse: load(&lanes[1]),
        specular: load(&lanes[2]),
        emission: load(&lanes[3]),
        shininess: S::load(&shininess),
    }
}
