//! The built acceleration structure and its two ray queries.

use glam::Vec3;

use crate::{bvh::Bvh, ray::PreparedRay, sphere::Sphere, triangle::Triangle, GeomId, Hit, Ray};

/// Cold per-triangle data, only read for the final hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct TriangleInfo {
    pub geom: GeomId,
    pub prim: u32,
    pub ng: Vec3,
}

/// Statistics of a built [`Accel`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BvhStats {
    /// BVH nodes (inner and leaves).
    pub nodes: usize,
    /// Primitives stored (triangles without the skipped degenerate ones, plus spheres).
    pub primitives: usize,
    /// SAH cost with traversal and intersection costs of 1, relative to the root's area:
    /// `sum_inner A(n)/A(root) + sum_leaf prims(n) * A(n)/A(root)`.
    pub sah_cost: f32,
    /// Heap bytes of the nodes and primitive arrays.
    pub bytes: usize,
}

/// A BVH over triangles and spheres, answering closest-hit and occlusion queries.
///
/// Immutable once built; `Send + Sync`, share `&Accel` across threads.
#[derive(Clone, Debug)]
pub struct Accel {
    bvh: Bvh,
    triangles: Vec<Triangle>,
    triangle_info: Vec<TriangleInfo>,
    spheres: Vec<Sphere>,
    sphere_geom: Vec<GeomId>,
}

#[derive(Clone, Copy)]
enum Best {
    None,
    Triangle(usize, f32, f32),
    Sphere(usize),
}

impl Accel {
    pub(crate) fn new(
        bvh: Bvh,
        triangles: Vec<Triangle>,
        triangle_info: Vec<TriangleInfo>,
        spheres: Vec<Sphere>,
        sphere_geom: Vec<GeomId>,
    ) -> Accel {
        Accel {
            bvh,
            triangles,
            triangle_info,
            spheres,
            sphere_geom,
        }
    }

    /// The nearest hit with `t` in `[ray.tmin, ray.tmax]`, or `None`.
    pub fn closest_hit(&self, ray: &Ray) -> Option<Hit> {
        let r = PreparedRay::new(ray)?;
        let mut best = Best::None;
        let mut best_t = r.tmax;
        self.bvh.traverse(&r, |node, tmax| {
            let first = node.index as usize;
            let range = first..first + node.prim_count();
            if node.is_sphere_leaf() {
                for (i, s) in self.spheres[range.clone()].iter().enumerate() {
                    if let Some(t) = s.intersect(&r, *tmax) {
                        *tmax = t;
                        best = Best::Sphere(first + i);
                    }
                }
            } else {
                for (i, tri) in self.triangles[range.clone()].iter().enumerate() {
                    if let Some(h) = tri.intersect(&r, *tmax) {
                        *tmax = h.t;
                        best = Best::Triangle(first + i, h.u, h.v);
                    }
                }
            }
            best_t = *tmax;
            false
        });
        match best {
            Best::None => None,
            Best::Triangle(i, u, v) => {
                let info = &self.triangle_info[i];
                Some(Hit {
                    t: best_t,
                    geom: info.geom,
                    prim: info.prim,
                    u,
                    v,
                    ng: info.ng,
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
        }
    }

    /// Whether anything is hit with `t` in `[ray.tmin, ray.tmax]`; stops at the first hit.
    pub fn occluded(&self, ray: &Ray) -> bool {
        let Some(r) = PreparedRay::new(ray) else {
            return false;
        };
        let mut hit = false;
        self.bvh.traverse(&r, |node, tmax| {
            let first = node.index as usize;
            let range = first..first + node.prim_count();
            hit = if node.is_sphere_leaf() {
                self.spheres[range]
                    .iter()
                    .any(|s| s.intersect(&r, *tmax).is_some())
            } else {
                self.triangles[range]
                    .iter()
                    .any(|t| t.intersect(&r, *tmax).is_some())
            };
            hit
        });
        hit
    }

    /// Node count, primitive count, SAH cost and memory of the structure.
    pub fn stats(&self) -> BvhStats {
        use std::mem::size_of;
        BvhStats {
            nodes: self.bvh.nodes.len(),
            primitives: self.primitive_count(),
            sah_cost: self.bvh.sah_cost,
            bytes: self.bvh.nodes.len() * size_of::<crate::bvh::Node>()
                + self.triangles.len() * (size_of::<Triangle>() + size_of::<TriangleInfo>())
                + self.spheres.len() * (size_of::<Sphere>() + size_of::<GeomId>()),
        }
    }

    /// World-space bounds `(min, max)` of all primitives, `None` if there are none.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        self.bvh
            .nodes
            .first()
            .map(|n| (Vec3::from(n.min), Vec3::from(n.max)))
    }

    /// Number of primitives stored (degenerate triangles are not counted).
    pub fn primitive_count(&self) -> usize {
        self.triangles.len() + self.spheres.len()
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
