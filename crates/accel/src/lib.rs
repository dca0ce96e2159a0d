//! Geometry, the BVH and the two ray queries of the whitted ray tracer.
//!
//! Triangle meshes, spheres and open cones/cylinders (NFF's `c` primitive, no end caps:
//! [`AccelBuilder::add_cone`]) go into an [`AccelBuilder`]; [`AccelBuilder::build`] makes an
//! [`Accel`] (a BVH built with [obvhs]) that answers [`Accel::closest_hit`] and
//! [`Accel::occluded`]. The crate knows nothing of materials or lights.
//!
//! ```
//! use glam::Vec3;
//! use whitted_accel::{AccelBuilder, BuildOptions, GeomId, Ray};
//!
//! let mut builder = AccelBuilder::new();
//! let tri = builder
//!     .add_triangles(
//!         &[Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, -1.0, 0.0), Vec3::new(0.0, 1.0, 0.0)],
//!         &[[0, 1, 2]],
//!     )
//!     .unwrap();
//! let ball = builder.add_sphere(Vec3::new(0.0, 0.0, -5.0), 1.0).unwrap();
//! let accel = builder.build(&BuildOptions::default());
//!
//! let ray = Ray::new(Vec3::new(0.0, 0.0, 3.0), Vec3::new(0.0, 0.0, -1.0), 0.0, f32::INFINITY);
//! let hit = accel.closest_hit(&ray).unwrap();
//! assert_eq!((hit.geom, hit.t), (tri, 3.0));
//! assert_eq!(hit.ng, Vec3::Z); // geometric normal, not flipped toward the ray
//!
//! // Behind the triangle: only the sphere.
//! let ray = Ray::new(Vec3::new(0.0, 0.0, -1.0), Vec3::new(0.0, 0.0, -1.0), 0.0, f32::INFINITY);
//! let hit = accel.closest_hit(&ray).unwrap();
//! assert_eq!((hit.geom, hit.t, hit.ng), (ball, 3.0, Vec3::Z));
//! assert!(!accel.occluded(&Ray::new(ray.origin, ray.dir, 0.0, 2.5)));
//!
//! // An open cylinder of radius 2 around the z axis from z = 0 to z = 3: hit from outside
//! // (outward normal, u = axial fraction, v = angle / 2 pi from +x) and from inside.
//! let mut builder = AccelBuilder::new();
//! let tube = builder.add_cone(Vec3::ZERO, 2.0, Vec3::new(0.0, 0.0, 3.0), 2.0).unwrap();
//! let accel = builder.build(&BuildOptions::default());
//! let hit = accel
//!     .closest_hit(&Ray::new(Vec3::new(0.0, 10.0, 1.5), -Vec3::Y, 0.0, f32::INFINITY))
//!     .unwrap();
//! assert_eq!((hit.geom, hit.t, hit.ng, hit.u, hit.v), (tube, 8.0, Vec3::Y, 0.5, 0.25));
//! let hit = accel
//!     .closest_hit(&Ray::new(Vec3::new(0.0, 0.0, 1.5), -Vec3::Y, 0.0, f32::INFINITY))
//!     .unwrap();
//! assert_eq!((hit.t, hit.ng, hit.v), (2.0, -Vec3::Y, 0.75));
//! # let _ = GeomId(0);
//! ```
//!
//! # Robustness
//!
//! - Triangles: the watertight test of Woop, Benthin and Wald (JCGT 2(1), 2013), two-sided,
//!   with the f64 fallback for edge functions that are exactly 0.
//! - Spheres: the discriminant and roots of pbrt-v4 / Ray Tracing Gems ch. 7.
//! - Cones and cylinders: the same root formulation on the quadratic of the infinite cone
//!   in the cone's local frame, with the discriminant rewritten as sums of 2x2 determinants
//!   (a Lagrange identity) so it does not cancel, evaluated in f64 from the f32 inputs; a
//!   ray parallel to a cone's generator (the linear case) is handled by the same roots, a
//!   ray parallel to a cylinder's axis never hits.
//! - Traversal (our own, over obvhs's `Bvh2` collapsed into wide nodes): conservative slab
//!   test (exit distances widened by `1 + 2 gamma(3)` as pbrt-v4 does, or `1 + 2 gamma(4)`
//!   in the 8-wide test, which folds the widening into the inverse direction), `tmin`
//!   honoured, no scale-dependent epsilon, zero direction components (`inv = +inf`, the
//!   `0 * inf = NaN` of a ray in a slab plane treated as "inside"), `-0.0` normalised to
//!   `+0.0`.
//! - The traversal stack is a fixed array: 3 x 64 entries for the 4-wide layout (at most three
//!   siblings are pushed per level of the wide tree, which is never deeper than the binary
//!   one) and 224 for the 8-wide layout. The build measures the binary tree's depth; if obvhs
//!   produces a tree deeper than 64 (possible on degenerate inputs), it is replaced by an
//!   object-median split whose depth is at most `ceil(log2 n) + 2`. An 8-wide traversal holds
//!   at most the largest sum of `children - 1` over a path from the root; the build computes
//!   it for the 8-wide tree and collapses the tree 4-wide instead where it exceeds 224.
//! - The 4-triangle packet test does per lane exactly the operations of the scalar
//!   watertight test, in the same order (no FMA), so it rounds identically; a lane with an
//!   edge function of exactly 0 is decided by the scalar test (its f64 path).
//!
//! # The structure (measured choices)
//!
//! obvhs's `CwBvh` traversal cannot be made robust from outside: its node test ignores
//! `tmin` and rejects boxes whose exit distance is below a fixed 1e-4 (a scale-dependent
//! epsilon), a `-0.0` direction component makes it miss everything, and its 32-entry stack
//! overwrites silently on deep trees. So the BVH is obvhs's `Bvh2` (PLOC + reinsertion),
//! built over the triangles' boxes after slivers are split into several (early split
//! clipping, `presplit`: a sliver's box is mostly empty space that rays visit for nothing),
//! down to single primitives and converted to binary nodes (mixed-kind leaves of the
//! fallback split into single-kind ones), then collapsed by the SAH-optimal dynamic
//! programme of Ylitie, Karras and Laine (HPG 2017) into nodes of up to 8 (or 4) children;
//! the programme also forms the leaves, counting a triangle leaf's cost in packets of four,
//! which is what the traversal pays. The programme prices a packet test at a quarter of a
//! node test and allows leaves of up to 24 triangles, constants measured against Embree
//! rather than counted (see `collapse`). Triangles are stored in leaf order as SoA packets of
//! four with their mesh and triangle ids (padding lanes repeat the first triangle), so a hit
//! reads no other array. The figures behind these choices are in `docs/performance.md`.
//!
//! [`Layout::Auto`] picks 8-wide nodes where the CPU has AVX2 (detected at run time with
//! `is_x86_feature_detected!`; no build flag needed) and 4-wide SSE nodes elsewhere. In the
//! 8-wide layout each node's children sit in octant order, so occlusion rays visit them
//! near-first without sorting; closest-hit rays continue with the nearest hit child by entry
//! distance and push the rest in octant order.
//! Pushed nodes are prefetched, and node and packet arrays over 8 MiB are advised as
//! transparent huge pages, so a leaf's cache miss is not also a TLB miss. The 8-wide layout
//! is faster than the 4-wide one on every scene measured (`whitted bench traversal --layout
//! 4|8`).
//!
//! Throughput against Embree 3, and the 8-wide layout against the 4-wide one, are in
//! `docs/performance.md` (`whitted bench traversal --embree`, cargo feature `embree`).

mod accel;
mod builder;
mod bvh;
mod bvh8;
mod collapse;
mod cone;
mod error;
mod huge;
pub use huge::HugePageAllocator;
mod instance;
mod presplit;
mod ray;
mod reinsert;
mod sphere;
mod triangle;

#[cfg(test)]
mod bench;
/// The unit tests' random numbers: the tests' and benches' one generator.
#[cfg(test)]
#[path = "../../../tests/common/rng.rs"]
mod test_rng;

pub use accel::{Accel, BvhStats};
pub use builder::{AccelBuilder, BuildOptions, BuildPreset, Layout};
pub use error::AccelError;
pub use ray::Ray;

use glam::Vec3;

/// Identifies one `add_*` call: the index in the order of the calls (0, 1, ...).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct GeomId(pub u32);

/// A ray hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Distance along the ray, in units of `ray.dir`.
    pub t: f32,
    /// The geometry hit.
    pub geom: GeomId,
    /// Triangle index within its mesh's index buffer; 0 for a sphere or a cone.
    pub prim: u32,
    /// Triangles: barycentric weight of `v1`: `p = v0*(1-u-v) + v1*u + v2*v`. Spheres: 0.
    /// Cones: the axial fraction in `[0, 1]`, 0 at the base and 1 at the apex.
    pub u: f32,
    /// Triangles: barycentric weight of `v2`. Spheres: 0. Cones: the angle around the axis
    /// / 2 pi, in `[0, 1)`. With `w` the unit axis (base to apex), the reference direction
    /// (`v = 0`) is `e1`, the world axis least parallel to `w` (X, then Y, then Z on ties)
    /// made perpendicular to `w` and normalised; `v` grows towards `e2 = w x e1` (counter-
    /// clockwise seen from the apex looking at the base). A cylinder along z has `e1 = +x`,
    /// `e2 = +y`.
    pub v: f32,
    /// Unit geometric normal, never flipped toward the ray (the caller decides facing with
    /// `dot(dir, ng)`). Triangles: `normalize((v1-v0) x (v2-v0))`. Spheres: outward
    /// `(p - c) / r`. Cones: outward, away from the axis and tilted by the slope: the
    /// normalised gradient of `|p - axis point|^2 - r(z)^2`.
    pub ng: Vec3,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accel_is_send_sync() {
        fn check<T: Send + Sync>() {}
        check::<Accel>();
    }
}
