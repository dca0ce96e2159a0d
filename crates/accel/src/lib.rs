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
//! - Traversal (our own, over obvhs's `Bvh2` converted to 32-byte nodes): conservative slab
//!   test (exit distances widened by `1 + 2 gamma(3)`, as pbrt-v4), `tmin` honoured, no
//!   scale-dependent epsilon, zero direction components (`inv = +inf`, the `0 * inf = NaN`
//!   of a ray in a slab plane treated as "inside"), `-0.0` normalised to `+0.0`.
//! - The traversal stack is a fixed array of 3 x 64 entries (at most three siblings pushed
//!   per level of the 4-wide tree, which is never deeper than the binary one). The build
//!   measures the binary tree's depth; if obvhs produces a tree deeper than 64 (possible on
//!   degenerate inputs), it is replaced by an object-median split whose depth is at most
//!   `ceil(log2 n) + 2`.
//! - The 4-wide node test and the 4-triangle test do per lane exactly the operations of the
//!   scalar slab and watertight tests, in the same order (no FMA), so they round identically;
//!   a triangle lane with an edge function of exactly 0 is decided by the scalar test (its
//!   f64 path).
//!
//! # Why our own traversal over obvhs's `Bvh2` (measured)
//!
//! obvhs's `CwBvh` traversal cannot be made robust from outside: its node test ignores
//! `tmin` and rejects boxes whose exit distance is below a fixed 1e-4 (a scale-dependent
//! epsilon: geometry closer than t = 1e-4 is never found), a `-0.0` direction component
//! makes it miss everything, and its 32-entry stack overwrites silently on deep trees. So
//! the BVH is obvhs's `Bvh2` (PLOC + reinsertion + leaf collapse), converted to binary
//! nodes with primitives stored in leaf order (one array per kind, mixed leaves split into
//! single-kind leaves; no dynamic dispatch), then collapsed into 4-wide SoA nodes (the inner
//! child of largest area opened until four children) and traversed by our own loop: four
//! boxes per SSE slab test, hit children visited nearest first, entry distances on the stack
//! so popped subtrees beyond the current hit are skipped. Triangles are stored as packets of
//! four (SoA, each leaf in packets of its own, NaN padding lanes that never hit) and tested
//! four at a time.
//!
//! Speed of the earlier binary traversal (before the 4-wide nodes and triangle packets;
//! figures against Embree are in the next section), 1 thread, `cargo test --release -p
//! whitted-accel --lib bench -- --ignored
//! --nocapture` (the `bench` module), 81,920-triangle icosphere, `medium` preset, both
//! sides using the same watertight triangle test; 2-core AMD EPYC (`nproc` = 2), 2026-12-14,
//! measured while other builds were running on the machine (load average ~6), so the
//! figures vary by +-30% between runs; three runs:
//!
//! | rays (262,144)        | ours closest | CwBvh closest | ours occluded | CwBvh occluded |
//! |-----------------------|--------------|---------------|---------------|----------------|
//! | camera (512x512)      | 1.24-1.78    | 1.28-2.05     | 1.53-2.25     | 1.72-2.81      |
//! | random (through mesh) | 0.50-0.73    | 0.59-0.84     | 0.67-0.94     | 0.73-1.17      |
//!
//! (Mrays/s.) obvhs's 8-wide CwBvh traversal is 5-20% faster on the same runs, but is not
//! correct for this project (above); ours is within that margin and robust.
//!
//! # Against Embree 3 (measured)
//!
//! `whitted bench traversal SCENE --light X,Y,Z --threads 1 --repeat 5 --embree --json`
//! (cargo feature `embree`, Debian's libembree 3.13.5, default scene flags, medium quality),
//! 2-core AMD EPYC (`nproc` = 2), 2026-12-14, machine loaded by other builds (load 4-6), so
//! the figures are per CPU-second of the timed passes (`*_mrays_per_cpu_s`, from
//! `/proc/self/task/*/schedstat`; they varied < 2% between runs, wall clock up to 2x);
//! medians of 3 runs of 5 passes, the same rays through both. Ours/Embree:
//!
//! | scene (triangles)               | binary BVH, scalar | 4-wide + 4-triangle packets |
//! |---------------------------------|--------------------|-----------------------------|
//! | Stanford bunny (69,451)         | 0.41 / 0.29        | 0.68 / 0.56                 |
//! | bumpy icosphere (1,310,720)     | 0.37 / 0.26        | 0.59 / 0.50                 |
//! | SPD tetra_s6 (4,096)            | 0.50 / 0.40        | 0.86 / 0.81                 |
//! | SPD gears_s4 (36,610)           | 0.29 / 0.35        | 0.54 / 0.62                 |
//! | SPD teapot_s12 (9,408)          | 0.44 / 0.35        | 0.74 / 0.65                 |
//!
//! (primary / shadow rays; hit and blocked counts equal Embree's on every scene.) The
//! remaining gap is Embree's 8-wide AVX2 nodes and leaves; an 8-wide node test with AVX2
//! detected at run time is the next step.

mod accel;
mod builder;
mod bvh;
mod bvh8;
mod collapse;
mod cone;
mod error;
mod ray;
mod sphere;
mod triangle;

#[cfg(test)]
mod bench;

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
