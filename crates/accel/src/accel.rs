//! The built acceleration structure and its two ray queries.

use glam::Vec3;

use crate::{
    bvh::{Bvh, CONE, INSTANCE, SPHERE},
    cone::Cone,
    instance::Instance,
    ray::PreparedRay,
    sphere::Sphere,
    triangle::{Triangle4, TriangleHit},
    GeomId, Hit, Layout, Ray,
};

/// Which mesh and which of its triangles a stored triangle is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct TriangleInfo {
    pub geom: GeomId,
    pub prim: u32,
}

/// Statistics of a built [`Accel`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BvhStats {
    /// Nodes (inner and leaves) of the binary tree obvhs built, on which `sah_cost` is
    /// measured; the traversal uses it collapsed into 4- or 8-wide nodes (`layout`).
    pub nodes: usize,
    /// Primitives stored (triangles without the skipped degenerate ones, plus spheres,
    /// cones and instances).
    pub primitives: usize,
    /// SAH cost with traversal and intersection costs of 1, relative to the root's area:
    /// `sum_inner A(n)/A(root) + sum_leaf prims(n) * A(n)/A(root)`.
    pub sah_cost: f32,
    /// Heap bytes of the wide nodes and primitive arrays.
    pub bytes: usize,
    /// The node layout the traversal uses (never [`Layout::Auto`]).
    pub layout: Layout,
    /// Instances in this level (their bottom levels' bytes are not in `bytes`: they are
    /// shared, see [`Accel::bottom_levels`]).
    pub instances: usize,
    /// 8-wide layout: the most entries its traversal stack can ever hold for this tree, the
    /// largest sum of `children - 1` over a path from the root (the layout is used only
    /// where that fits the stack's 224). 0 for the 4-wide layout.
    pub stack_need: usize,
}

/// The primitive arrays of an [`Accel`], each in leaf order.
#[derive(Clone, Debug, Default)]
pub(crate) struct Primitives {
    /// Triangles stored (without padding lanes).
    pub triangle_count: usize,
    /// Packets of four (with their mesh and triangle ids), each triangle leaf in packets
    /// of its own.
    pub triangles: Vec<Triangle4>,
    pub spheres: Vec<Sphere>,
    pub sphere_geom: Vec<GeomId>,
    pub cones: Vec<Cone>,
    pub cone_geom: Vec<GeomId>,
    pub instances: Vec<Instance>,
}

/// A BVH over triangles, spheres and open cones, answering closest-hit and occlusion queries.
///
/// Immutable once built; `Send + Sync`, share `&Accel` across threads.
#[derive(Clone, Debug)]
pub struct Accel {
    bvh: Bvh,
    layout: Layout,
    triangle_count: usize,
    triangles: Vec<Triangle4>,
    spheres: Vec<Sphere>,
    sphere_geom: Vec<GeomId>,
    cones: Vec<Cone>,
    cone_geom: Vec<GeomId>,
    instances: Vec<Instance>,
}

#[derive(Clone, Copy)]
enum Best {
    None,
    Triangle(usize, f32, f32),
    Sphere(usize),
    Cone(usize),
    /// The instance and its bottom level's hit (normal in object space).
    Instance(usize, Hit),
}

impl Accel {
    pub(crate) fn new(bvh: Bvh, layout: Layout, p: Primitives) -> Accel {
        Accel {
            bvh,
            layout,
            triangle_count: p.triangle_count,
            triangles: p.triangles,
            spheres: p.spheres,
            sphere_geom: p.sphere_geom,
            cones: p.cones,
            cone_geom: p.cone_geom,
            instances: p.instances,
        }
    }

    /// The nearest hit with `t` in `[ray.tmin, ray.tmax]`, or `None`.
    #[inline]
    pub fn closest_hit(&self, ray: &Ray) -> Option<Hit> {
        let mut out = None;
        self.closest_hit_into(ray, &mut out);
        out
    }

    /// [`Accel::closest_hit`], written into `out`.
    ///
    /// For a caller that keeps hits in memory (a batch of them, say): the hit is stored
    /// field by field where it is kept. Returned, it is stored the same way into a temporary
    /// that the caller then copies in 16-byte pieces, each load waiting for the stores it
    /// spans to reach the cache (a store-forwarding stall; see `docs/performance.md`).
    ///
    /// Never inlined: every caller, the renderer's batches and a bare traversal pass alike,
    /// runs this one copy of the traversal loop. Inlined, each caller got its own copy, whose
    /// speed depended on where the linker put it, which made any comparison between two
    /// callers a comparison of code layouts (`docs/performance.md`). A call per ray costs
    /// nothing next to the traversal.
    #[inline(never)]
    pub fn closest_hit_into(&self, ray: &Ray, out: &mut Option<Hit>) {
        *out = self.nearest(ray);
    }

    /// The body of [`Accel::closest_hit`] and [`Accel::closest_hit_into`].
    #[inline(always)]
    fn nearest(&self, ray: &Ray) -> Option<Hit> {
        let r = PreparedRay::new(ray)?;
        let mut best = Best::None;
        let mut best_t = r.tmax;
        self.bvh.traverse::<true, _>(&r, |node, tmax| {
            let first = node.index as usize;
            let range = first..first + node.prim_count();
            let kind = node.kind();
            if kind == SPHERE {
                for (i, s) in self.spheres[range.clone()].iter().enumerate() {
                    if let Some(t) = s.intersect(&r, *tmax) {
                        *tmax = t;
                        best = Best::Sphere(first + i);
                    }
                }
            } else if kind == CONE {
                for (i, c) in self.cones[range.clone()].iter().enumerate() {
                    if let Some(t) = c.intersect(&r, *tmax) {
                        *tmax = t;
                        best = Best::Cone(first + i);
                    }
                }
            } else if kind == INSTANCE {
                self.nearest_instances(range, &r, tmax, &mut best);
            } else {
                let packets = first..first + node.prim_count().div_ceil(4);
                for (k, packet) in self.triangles[packets].iter().enumerate() {
                    let lanes = packet.intersect(&r, *tmax);
                    // In lane order, `t <= tmax` against the running bound: the same hit
                    // (and the same tie-break, last wins) as testing one triangle at a time.
                    let mut m = lanes.hit | lanes.edge;
                    while m != 0 {
                        let i = m.trailing_zeros() as usize;
                        m &= m - 1;
                        let h = if lanes.edge & (1 << i) != 0 {
                            match packet.lane(i).intersect(&r, *tmax) {
                                Some(h) => h,
                                None => continue,
                            }
                        } else if lanes.t[i] <= *tmax {
                            TriangleHit {
                                t: lanes.t[i],
                                u: lanes.u[i],
                                v: lanes.v[i],
                            }
                        } else {
                            continue;
                        };
                        *tmax = h.t;
                        best = Best::Triangle(4 * (first + k) + i, h.u, h.v);
                    }
                }
            }
            best_t = *tmax;
            false
        });
        match best {
            Best::None => None,
            Best::Triangle(i, u, v) => {
                // The ids sit in the packet just tested (no extra cache miss), and the
                // normal is recomputed from its vertices exactly as the build checked it.
                let packet = &self.triangles[i / 4];
                let lane = i % 4;
                Some(Hit {
                    t: best_t,
                    geom: GeomId(packet.geom[lane]),
                    prim: packet.prim[lane],
                    u,
                    v,
                    ng: packet.lane(lane).hit_normal().unwrap_or(Vec3::Z),
                })
            }
            Best::Sphere(i) => Some(Hit {
                t: best_t,
                geom: self.sphere_geom[i],
                prim: 0,
                u: 0.0,
                v: 0.0,
                ng: self.spheres[i].normal_at(r.origin, r.dir, best_t),
            }),
            Best::Instance(i, hit) => Some(self.instances[i].to_world(hit)),
            Best::Cone(i) => {
                let (u, v, ng) = self.cones[i].surface_at(r.origin, r.dir, best_t);
                Some(Hit {
                    t: best_t,
                    geom: self.cone_geom[i],
                    prim: 0,
                    u,
                    v,
                    ng,
                })
            }
        }
    }

    /// The instances of one leaf, nearest hit first come: out of line, so the triangle
    /// loop of a scene without instances keeps its code as it was.
    #[inline(never)]
    fn nearest_instances(
        &self,
        range: std::ops::Range<usize>,
        r: &PreparedRay,
        tmax: &mut f32,
        best: &mut Best,
    ) {
        let first = range.start;
        for (i, instance) in self.instances[range].iter().enumerate() {
            if let Some(h) = instance.nearest(r, *tmax) {
                *tmax = h.t;
                *best = Best::Instance(first + i, h);
            }
        }
    }

    /// Whether anything is hit with `t` in `[ray.tmin, ray.tmax]`; stops at the first hit.
    pub fn occluded(&self, ray: &Ray) -> bool {
        let Some(r) = PreparedRay::new(ray) else {
            return false;
        };
        let mut hit = false;
        self.bvh.traverse::<false, _>(&r, |node, tmax| {
            let first = node.index as usize;
            let range = first..first + node.prim_count();
            let kind = node.kind();
            hit = if kind == SPHERE {
                self.spheres[range]
                    .iter()
                    .any(|s| s.intersect(&r, *tmax).is_some())
            } else if kind == CONE {
                self.cones[range]
                    .iter()
                    .any(|c| c.intersect(&r, *tmax).is_some())
            } else if kind == INSTANCE {
                self.instances[range].iter().any(|i| i.occluded(&r, *tmax))
            } else {
                let packets = first..first + node.prim_count().div_ceil(4);
                self.triangles[packets].iter().any(|packet| {
                    let lanes = packet.intersect(&r, *tmax);
                    lanes.hit != 0 || edge_lanes_hit(packet, lanes.edge, &r, *tmax)
                })
            };
            hit
        });
        hit
    }

    /// Every surface the segment `[ray.tmin, ray.tmax]` meets, each passed to `visit` once,
    /// in traversal order (not by distance), until `visit` returns `true`; whether it did.
    /// A sphere or cone met twice is two hits. For rays that look through what they meet
    /// (a shadow ray filtered by glass): one walk of the tree where restarting a closest-hit
    /// query beyond each surface walks it once per surface.
    ///
    /// One surface point may be reported more than once: by both triangles of an edge the
    /// ray passes through, and by each leaf that holds a reference to a triangle the build
    /// split (`crate::presplit`), with the same `t`. The caller, who knows what a surface
    /// is, decides what counts as one crossing.
    #[inline]
    pub fn each_hit(&self, ray: &Ray, mut visit: impl FnMut(&Hit) -> bool) -> bool {
        let Some(r) = PreparedRay::new(ray) else {
            return false;
        };
        let mut stopped = false;
        self.bvh.traverse::<false, _>(&r, |node, tmax| {
            let first = node.index as usize;
            let range = first..first + node.prim_count();
            let kind = node.kind();
            let o = r.origin;
            let d = r.dir;
            stopped = if kind == SPHERE {
                self.spheres[range.clone()]
                    .iter()
                    .zip(&self.sphere_geom[range])
                    .any(|(s, &geom)| {
                        s.hits(&r, *tmax).into_iter().flatten().any(|t| {
                            visit(&Hit {
                                t,
                                geom,
                                prim: 0,
                                u: 0.0,
                                v: 0.0,
                                ng: s.normal_at(o, d, t),
                            })
                        })
                    })
            } else if kind == CONE {
                self.cones[range.clone()]
                    .iter()
                    .zip(&self.cone_geom[range])
                    .any(|(c, &geom)| {
                        c.hits(&r, *tmax).into_iter().flatten().any(|t| {
                            let (u, v, ng) = c.surface_at(o, d, t);
                            visit(&Hit {
                                t,
                                geom,
                                prim: 0,
                                u,
                                v,
                                ng,
                            })
                        })
                    })
            } else if kind == INSTANCE {
                self.instances[range]
                    .iter()
                    .any(|i| i.each_hit(&r, *tmax, &mut visit))
            } else {
                let count = node.prim_count();
                let packets = first..first + count.div_ceil(4);
                self.triangles[packets]
                    .iter()
                    .enumerate()
                    .any(|(k, packet)| {
                        let lanes = packet.intersect(&r, *tmax);
                        // A leaf's last packet repeats its first triangle in the unused lanes.
                        let valid = (1u32 << (count - 4 * k).min(4)) - 1;
                        let mut m = (lanes.hit | lanes.edge) & valid;
                        while m != 0 {
                            let i = m.trailing_zeros() as usize;
                            m &= m - 1;
                            let h = if lanes.edge & (1 << i) != 0 {
                                match packet.lane(i).intersect(&r, *tmax) {
                                    Some(h) => h,
                                    None => continue,
                                }
                            } else {
                                TriangleHit {
                                    t: lanes.t[i],
                                    u: lanes.u[i],
                                    v: lanes.v[i],
                                }
                            };
                            let hit = Hit {
                                t: h.t,
                                geom: GeomId(packet.geom[i]),
                                prim: packet.prim[i],
                                u: h.u,
                                v: h.v,
                                ng: packet.lane(i).hit_normal().unwrap_or(Vec3::Z),
                            };
                            if visit(&hit) {
                                return true;
                            }
                        }
                        false
                    })
            };
            stopped
        });
        stopped
    }

    /// [`Accel::each_hit`] through a trait object: an instance's bottom level is walked
    /// with its caller's visitor wrapped, and a generic walk would instantiate itself
    /// without end.
    pub(crate) fn each_hit_dyn(&self, ray: &Ray, visit: &mut dyn FnMut(&Hit) -> bool) -> bool {
        self.each_hit(ray, visit)
    }

    /// Node count, primitive count, SAH cost and memory of the structure.
    pub fn stats(&self) -> BvhStats {
        use std::mem::size_of;
        BvhStats {
            nodes: self.bvh.binary_nodes,
            primitives: self.primitive_count(),
            sah_cost: self.bvh.sah_cost,
            layout: self.layout,
            stack_need: self.bvh.stack_need8,
            bytes: self.bvh.wide.len() * size_of::<crate::bvh::Node4>()
                + self.bvh.wide8.len() * size_of::<crate::bvh8::Node8>()
                + self.triangles.len() * size_of::<Triangle4>()
                + self.spheres.len() * (size_of::<Sphere>() + size_of::<GeomId>())
                + self.cones.len() * (size_of::<Cone>() + size_of::<GeomId>())
                + self.instances.len() * size_of::<Instance>(),
            instances: self.instances.len(),
        }
    }

    /// Number of instances in this (top) level.
    pub fn instance_count(&self) -> usize {
        self.instances.len()
    }

    /// The distinct bottom levels this level's instances place, each once, in the order of
    /// their first instance in the leaves.
    pub fn bottom_levels(&self) -> Vec<&Accel> {
        let mut seen: Vec<*const Accel> = Vec::new();
        let mut out = Vec::new();
        for instance in &self.instances {
            let p = std::sync::Arc::as_ptr(&instance.bottom);
            if !seen.contains(&p) {
                seen.push(p);
                out.push(&*instance.bottom);
            }
        }
        out
    }

    /// World-space bounds `(min, max)` of all primitives, `None` if there are none.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        self.bvh
            .root
            .map(|n| (Vec3::from(n.min), Vec3::from(n.max)))
    }

    /// Number of primitives stored in this level (degenerate triangles are not counted; an
    /// instance counts as one).
    pub fn primitive_count(&self) -> usize {
        self.triangle_count + self.spheres.len() + self.cones.len() + self.instances.len()
    }

    /// Depth of the BVH (root = 1); never more than the traversal stack allows.
    pub fn depth(&self) -> usize {
        self.bvh.depth
    }

    #[cfg(test)]
    pub(crate) fn used_fallback(&self) -> bool {
        self.bvh.used_fallback
    }
}

/// Whether any of the `edge` lanes of `packet` is hit (the scalar test's f64 path).
#[cold]
#[inline(never)]
fn edge_lanes_hit(packet: &Triangle4, mut edge: u32, r: &PreparedRay, tmax: f32) -> bool {
    while edge != 0 {
        let i = edge.trailing_zeros() as usize;
        edge &= edge - 1;
        if packet.lane(i).intersect(r, tmax).is_some() {
            return true;
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_rng::Rng;
    use crate::{AccelBuilder, BuildOptions, BuildPreset};

    /// Reference without any BVH: the nearest t over every primitive.
    fn linear_closest(a: &Accel, ray: &Ray) -> Option<f32> {
        let r = PreparedRay::new(ray)?;
        let mut best = None;
        let mut tmax = r.tmax;
        let lanes = a.triangles.iter().flat_map(|p| (0..4).map(|i| p.lane(i)));
        for t in lanes {
            if let Some(h) = t.intersect(&r, tmax) {
                tmax = h.t;
                best = Some(h.t);
            }
        }
        for s in &a.spheres {
            if let Some(t) = s.intersect(&r, tmax) {
                tmax = t;
                best = Some(t);
            }
        }
        for c in &a.cones {
            if let Some(t) = c.intersect(&r, tmax) {
                tmax = t;
                best = Some(t);
            }
        }
        best
    }

    fn soup_builder(seed: u64, n: usize) -> AccelBuilder {
        let mut rng = Rng::new(seed);
        let mut b = AccelBuilder::new();
        for i in 0..n {
            let c = rng.vec3(-1.0, 1.0) * 10.0;
            if i % 10 == 0 {
                b.add_sphere(c, 0.3 + rng.f32()).unwrap();
            } else if i % 10 == 5 {
                let apex = c + rng.vec3(-1.0, 1.0);
                let (r0, r1) = (rng.f32(), rng.f32() * 0.5);
                b.add_cone(c, r0 + 0.1, apex, r1).unwrap();
            } else {
                let p: Vec<Vec3> = (0..3).map(|_| c + rng.vec3(-1.0, 1.0)).collect();
                b.add_triangles(&p, &[[0, 1, 2]]).unwrap();
            }
        }
        b
    }

    fn check_against_linear(a: &Accel, seed: u64) {
        let mut rng = Rng::new(seed);
        for _ in 0..2000 {
            let o = rng.vec3(-1.0, 1.0) * 15.0;
            let d = rng.vec3(-1.0, 1.0);
            let ray = Ray::new(o, d, 0.0, f32::INFINITY);
            let got = a.closest_hit(&ray).map(|h| h.t);
            assert_eq!(got, linear_closest(a, &ray), "ray {ray:?}");
            assert_eq!(a.occluded(&ray), got.is_some());
        }
    }

    /// Every hit of every primitive in range, without the BVH: `(geom, prim, t bits)`.
    fn linear_all(a: &Accel, ray: &Ray) -> std::collections::BTreeSet<(u32, u32, u32)> {
        let mut all = std::collections::BTreeSet::new();
        let Some(r) = PreparedRay::new(ray) else {
            return all;
        };
        for p in &a.triangles {
            for i in 0..4 {
                if let Some(h) = p.lane(i).intersect(&r, r.tmax) {
                    all.insert((p.geom[i], p.prim[i], h.t.to_bits()));
                }
            }
        }
        for (s, g) in a.spheres.iter().zip(&a.sphere_geom) {
            for t in s.hits(&r, r.tmax).into_iter().flatten() {
                all.insert((g.0, 0, t.to_bits()));
            }
        }
        for (c, g) in a.cones.iter().zip(&a.cone_geom) {
            for t in c.hits(&r, r.tmax).into_iter().flatten() {
                all.insert((g.0, 0, t.to_bits()));
            }
        }
        all
    }

    #[test]
    fn each_hit_visits_every_primitive_the_segment_meets_and_stops_when_told() {
        for layout in [Layout::Wide4, Layout::Wide8] {
            let a = soup_builder(11, 2000).build(&BuildOptions {
                preset: BuildPreset::MediumBuild,
                layout,
            });
            let mut rng = Rng::new(5);
            let mut multi = 0;
            for k in 0..2000 {
                let o = rng.vec3(-1.0, 1.0) * 15.0;
                let d = rng.vec3(-1.0, 1.0);
                // Half the rays end inside the soup, so tmax clips some hits.
                let tmax = if k % 2 == 0 { f32::INFINITY } else { 1.0 };
                let ray = Ray::new(o, d, 0.0, tmax);
                let mut got = std::collections::BTreeSet::new();
                let mut count = 0;
                assert!(!a.each_hit(&ray, |h| {
                    assert!(h.t >= 0.0 && h.t <= tmax);
                    got.insert((h.geom.0, h.prim, h.t.to_bits()));
                    count += 1;
                    false
                }));
                assert_eq!(got, linear_all(&a, &ray), "ray {ray:?}");
                multi += usize::from(count >= 2);
                // Stopping at the first hit is an occlusion query.
                assert_eq!(a.each_hit(&ray, |_| true), a.occluded(&ray));
                // The nearest reported hit is the closest hit.
                let nearest = got
                    .iter()
                    .map(|&(_, _, t)| f32::from_bits(t))
                    .reduce(f32::min);
                assert_eq!(nearest, a.closest_hit(&ray).map(|h| h.t));
            }
            // The check means something only where rays cross several surfaces.
            assert!(multi > 100, "{multi} rays met two surfaces or more");
        }
    }

    #[test]
    fn bvh_traversal_equals_linear_scan_for_every_builder() {
        let layouts = [Layout::Wide4, Layout::Wide8];
        for (preset, layout) in BuildPreset::ALL
            .into_iter()
            .flat_map(|p| layouts.map(|l| (p, l)))
        {
            let a = soup_builder(42, 2000).build(&BuildOptions { preset, layout });
            assert_eq!(a.stats().layout, layout.resolve());
            assert!(!a.used_fallback());
            assert!(a.depth() <= crate::bvh::MAX_DEPTH);
            check_against_linear(&a, 7);
        }
        let a = soup_builder(42, 2000)
            .force_fallback()
            .build(&BuildOptions::default());
        assert!(a.used_fallback());
        // ceil(log2(2000 / 4)) + 1 levels, + 2 for a mixed leaf split into three kinds.
        assert!(a.depth() <= 12, "depth {}", a.depth());
        check_against_linear(&a, 7);
    }

    /// The largest sum of `children - 1` over root-to-node paths, walked top-down (the
    /// reference for [`crate::bvh8::stack_need`]'s bottom-up pass).
    fn worst_path(wide: &[crate::bvh8::Node8], i: usize) -> usize {
        let n = &wide[i];
        let slots: Vec<usize> = (0..8)
            .filter(|&s| n.planes[0][s] <= n.planes[3][s])
            .collect();
        let below = slots
            .iter()
            .filter(|&&s| n.meta[s] == 0)
            .map(|&s| worst_path(wide, n.index[s] as usize))
            .max()
            .unwrap_or(0);
        slots.len() - 1 + below
    }

    #[test]
    fn stack_need_is_the_worst_path_and_a_tree_over_it_is_traversed_four_wide() {
        if Layout::Wide8.resolve() != Layout::Wide8 {
            return; // no AVX2: the 8-wide layout is never built
        }
        for seed in [1, 2, 3] {
            let a = soup_builder(seed, 3000).build(&BuildOptions::default());
            let need = crate::bvh8::stack_need(&a.bvh.wide8);
            assert_eq!(need, worst_path(&a.bvh.wide8, 0));
            assert_eq!(a.stats().stack_need, need);
            // A root with eight children alone needs seven entries.
            assert!(
                (7..=crate::bvh8::STACK8_SIZE).contains(&need),
                "need {need}"
            );
            assert_eq!(a.stats().layout, Layout::Wide8);
            // The same tree against a stack one entry short: the 4-wide layout, same hits.
            let short = soup_builder(seed, 3000)
                .stack8_capacity(need - 1)
                .build(&BuildOptions::default());
            assert_eq!(short.stats().layout, Layout::Wide4);
            assert!(short.bvh.wide8.is_empty() && !short.bvh.wide.is_empty());
            check_against_linear(&short, seed);
            let exact = soup_builder(seed, 3000)
                .stack8_capacity(need)
                .build(&BuildOptions::default());
            assert_eq!(exact.stats().layout, Layout::Wide8);
        }
    }

    #[test]
    fn degenerate_distributions_stay_within_the_stack() {
        // Exponentially spaced triangles: a classic recipe for deep agglomerative trees.
        let mut b = AccelBuilder::new();
        for k in 0..3000 {
            let x = 1.01f32.powi(k);
            let p = [
                Vec3::new(x, 0.0, 0.0),
                Vec3::new(x, 1.0, 0.0),
                Vec3::new(x, 0.0, 1.0),
            ];
            b.add_triangles(&p, &[[0, 1, 2]]).unwrap();
        }
        // Many copies of one triangle.
        let p = [Vec3::ZERO, Vec3::X, Vec3::Y];
        for _ in 0..3000 {
            b.add_triangles(&p, &[[0, 1, 2]]).unwrap();
        }
        for preset in BuildPreset::ALL {
            let a = b.clone().build(&BuildOptions {
                preset,
                ..Default::default()
            });
            eprintln!(
                "{preset:?}: depth {} fallback {} layout {:?} stack need {}",
                a.depth(),
                a.used_fallback(),
                a.stats().layout,
                crate::bvh8::stack_need(&a.bvh.wide8)
            );
            assert!(a.depth() <= crate::bvh::MAX_DEPTH);
            // 8-wide only where its stack holds the worst path.
            if !a.bvh.wide8.is_empty() {
                let need = crate::bvh8::stack_need(&a.bvh.wide8);
                assert!(need <= crate::bvh8::STACK8_SIZE, "need {need}");
            }
            let ray = Ray::new(Vec3::new(-1.0, 0.25, 0.25), Vec3::X, 0.0, f32::INFINITY);
            assert_eq!(a.closest_hit(&ray).map(|h| h.t), linear_closest(&a, &ray));
            assert_eq!(a.closest_hit(&ray).unwrap().t, 2.0);
        }
    }
}
