//! Collecting geometry and building an [`Accel`].

use std::str::FromStr;

use std::sync::Arc;

use glam::{Affine3A, Vec3};
use obvhs::{aabb::Aabb, BvhBuildParams};
use rayon::prelude::*;

use crate::{
    accel::{Accel, Primitives, TriangleInfo},
    bvh,
    cone::Cone,
    error::AccelError,
    instance::{self, Instance},
    sphere::Sphere,
    triangle::{Triangle, Triangle4},
    GeomId,
};

/// How much effort the BVH build spends; maps to the obvhs `BvhBuildParams` preset of the
/// same name. obvhs's spatial pre-splits (part of its slow presets) are not used: obvhs
/// builds over primitive boxes of mixed triangles, spheres and cones here, and every preset
/// gets our own pre-split of slivers first (`crate::presplit`), which bounds its boxes
/// conservatively.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum BuildPreset {
    /// `BvhBuildParams::fastest_build` (one primitive per leaf, no reinsertion).
    FastestBuild,
    /// `BvhBuildParams::very_fast_build`.
    VeryFastBuild,
    /// `BvhBuildParams::fast_build`.
    FastBuild,
    /// `BvhBuildParams::medium_build` with PLOC's full search distance used one level
    /// higher up the tree (`search_depth_threshold` 2, as in `fast_build` and `slow_build`,
    /// instead of 3); the default. Of the parameters in which `slow_build` differs, this one
    /// alone carried its gain on the bunny's shadow rays, for a fraction of its extra build
    /// time (measured against obvhs's `medium_build` in `docs/performance.md`).
    #[default]
    MediumBuild,
    /// `BvhBuildParams::slow_build` (without pre-splits).
    SlowBuild,
    /// `BvhBuildParams::very_slow_build` (without pre-splits).
    VerySlowBuild,
}

impl BuildPreset {
    /// Every preset, fastest build first.
    pub const ALL: [BuildPreset; 6] = [
        BuildPreset::FastestBuild,
        BuildPreset::VeryFastBuild,
        BuildPreset::FastBuild,
        BuildPreset::MediumBuild,
        BuildPreset::SlowBuild,
        BuildPreset::VerySlowBuild,
    ];

    /// The name [`FromStr`] accepts: `fastest`, `very_fast`, `fast`, `medium`, `slow`, `very_slow`.
    pub const fn name(self) -> &'static str {
        match self {
            BuildPreset::FastestBuild => "fastest",
            BuildPreset::VeryFastBuild => "very_fast",
            BuildPreset::FastBuild => "fast",
            BuildPreset::MediumBuild => "medium",
            BuildPreset::SlowBuild => "slow",
            BuildPreset::VerySlowBuild => "very_slow",
        }
    }

    pub(crate) fn params(self) -> BvhBuildParams {
        let mut p = match self {
            BuildPreset::FastestBuild => BvhBuildParams::fastest_build(),
            BuildPreset::VeryFastBuild => BvhBuildParams::very_fast_build(),
            BuildPreset::FastBuild => BvhBuildParams::fast_build(),
            BuildPreset::MediumBuild => BvhBuildParams {
                search_depth_threshold: 2,
                ..BvhBuildParams::medium_build()
            },
            BuildPreset::SlowBuild => BvhBuildParams::slow_build(),
            BuildPreset::VerySlowBuild => BvhBuildParams::very_slow_build(),
        };
        p.pre_split = false;
        // Leaves are chosen by our collapse (`crate::collapse`), which counts triangles in
        // packets of four: obvhs builds down to single primitives.
        p.max_prims_per_leaf = 1;
        p
    }
}

impl std::fmt::Display for BuildPreset {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for BuildPreset {
    type Err = AccelError;

    /// Parses `fastest`, `very_fast`, `fast`, `medium`, `slow` or `very_slow`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        BuildPreset::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| AccelError::UnknownPreset { name: s.to_owned() })
    }
}

/// The wide node layout the binary BVH is collapsed into for the traversal.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Layout {
    /// 8-wide where the CPU has AVX2 (detected at run time), else 4-wide.
    #[default]
    Auto,
    /// Four children per node, tested with one SSE slab test, nearest first.
    Wide4,
    /// Eight children per node in octant order, tested with one AVX2 slab test; falls back
    /// to [`Layout::Wide4`] on CPUs without AVX2, and for a tree whose traversal could need
    /// more than the 8-wide stack's 224 entries (none of the scenes we measure comes near:
    /// see [`crate::BvhStats::stack_need`]). [`crate::BvhStats::layout`] says which was built.
    Wide8,
}

impl Layout {
    /// Every layout, for benchmarks and command lines.
    pub const ALL: [Layout; 3] = [Layout::Auto, Layout::Wide4, Layout::Wide8];

    /// The name used on command lines: `auto`, `4` or `8`.
    pub fn name(self) -> &'static str {
        match self {
            Layout::Auto => "auto",
            Layout::Wide4 => "4",
            Layout::Wide8 => "8",
        }
    }

    /// The layout this CPU builds: never [`Layout::Auto`], and [`Layout::Wide4`] where AVX2
    /// is missing. (A tree too deep for the 8-wide stack is still built 4-wide; see
    /// [`Layout::Wide8`].)
    pub fn resolve(self) -> Layout {
        match self {
            Layout::Wide4 => Layout::Wide4,
            Layout::Auto | Layout::Wide8 if has_avx2() => Layout::Wide8,
            Layout::Auto | Layout::Wide8 => Layout::Wide4,
        }
    }
}

impl std::str::FromStr for Layout {
    type Err = AccelError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Layout::ALL
            .into_iter()
            .find(|l| l.name() == s)
            .ok_or_else(|| AccelError::UnknownLayout { name: s.to_owned() })
    }
}

fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Options of [`AccelBuilder::build`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BuildOptions {
    /// The BVH build preset.
    pub preset: BuildPreset,
    /// The node layout of the traversal.
    pub layout: Layout,
}

/// Collects triangle meshes, spheres, open cones and instances of built structures, then
/// builds an [`Accel`].
///
/// Each `add_*` call returns the next [`GeomId`] (0, 1, 2, ... in call order).
#[derive(Clone, Debug, Default)]
pub struct AccelBuilder {
    triangles: Vec<Triangle>,
    triangle_info: Vec<TriangleInfo>,
    spheres: Vec<Sphere>,
    sphere_geom: Vec<GeomId>,
    cones: Vec<Cone>,
    cone_geom: Vec<GeomId>,
    instances: Vec<Instance>,
    /// Each instance's world box, in the order of `instances`.
    instance_bounds: Vec<Aabb>,
    geom_count: u32,
    force_fallback: bool,
    /// Entries of the 8-wide traversal stack the tree must fit, where a test hook lowers
    /// it below [`crate::bvh8::STACK8_SIZE`].
    stack8_capacity: Option<usize>,
}

/// Primitive counts must fit the 30-bit leaf counts and 32-bit indices of the BVH.
const MAX_PRIMITIVES: usize = bvh::MAX_PRIMITIVES;

impl AccelBuilder {
    /// An empty builder.
    pub fn new() -> Self {
        Self::default()
    }

    fn next_geom(&mut self) -> Result<GeomId, AccelError> {
        if self.geom_count == u32::MAX {
            return Err(AccelError::TooManyPrimitives {
                max: u32::MAX as usize,
            });
        }
        let id = GeomId(self.geom_count);
        self.geom_count += 1;
        Ok(id)
    }

    fn check_room(&self, more: usize) -> Result<(), AccelError> {
        let stored =
            self.triangles.len() + self.spheres.len() + self.cones.len() + self.instances.len();
        if stored + more > MAX_PRIMITIVES {
            return Err(AccelError::TooManyPrimitives {
                max: MAX_PRIMITIVES,
            });
        }
        Ok(())
    }

    /// Adds a triangle mesh. `indices[i]` is triangle `i` (reported as [`Hit::prim`](crate::Hit)).
    ///
    /// Errors (nothing is added): a vertex index out of range, a non-finite position.
    /// Degenerate (zero-area) triangles are skipped silently and are never hit.
    pub fn add_triangles(
        &mut self,
        positions: &[Vec3],
        indices: &[[u32; 3]],
    ) -> Result<GeomId, AccelError> {
        // The first offending vertex and triangle, whatever the thread count.
        if let Some(vertex) = positions.par_iter().position_first(|p| !p.is_finite()) {
            return Err(AccelError::NonFiniteVertex {
                vertex,
                position: positions[vertex],
            });
        }
        let outside = |&i: &u32| i as usize >= positions.len();
        if let Some(triangle) = indices
            .par_iter()
            .position_first(|tri| tri.iter().any(outside))
        {
            let index = *indices[triangle].iter().find(|&i| outside(i)).unwrap();
            return Err(AccelError::IndexOutOfRange {
                triangle,
                index,
                vertex_count: positions.len(),
            });
        }
        if indices.len() > u32::MAX as usize {
            return Err(AccelError::TooManyPrimitives {
                max: u32::MAX as usize,
            });
        }
        self.check_room(indices.len())?;
        let geom = self.next_geom()?;
        // Degenerate triangles can never be hit (and have no normal): not stored. The kept
        // ones stay in index order (rayon's collect keeps it).
        let (triangles, info): (Vec<Triangle>, Vec<TriangleInfo>) = indices
            .par_iter()
            .enumerate()
            .filter_map(|(prim, tri)| {
                let t = Triangle {
                    v: tri.map(|i| positions[i as usize]),
                };
                t.unit_normal().is_some().then_some((
                    t,
                    TriangleInfo {
                        geom,
                        prim: prim as u32,
                    },
                ))
            })
            .unzip();
        if self.triangles.is_empty() {
            (self.triangles, self.triangle_info) = (triangles, info);
        } else {
            self.triangles.extend(triangles);
            self.triangle_info.extend(info);
        }
        Ok(geom)
    }

    /// Adds a sphere. Errors: a radius that is not positive and finite, a non-finite centre.
    pub fn add_sphere(&mut self, center: Vec3, radius: f32) -> Result<GeomId, AccelError> {
        if !(radius > 0.0 && radius.is_finite()) {
            return Err(AccelError::InvalidRadius { radius });
        }
        if !center.is_finite() {
            return Err(AccelError::NonFiniteCenter { center });
        }
        self.check_room(1)?;
        let geom = self.next_geom()?;
        self.spheres.push(Sphere { center, radius });
        self.sphere_geom.push(geom);
        Ok(geom)
    }

    /// Adds an open cone frustum (NFF's `c`: a cylinder when the radii are equal) from
    /// `base` to `apex`, with no end caps. A radius may be 0 (a pointed cone).
    ///
    /// Hits report `prim = 0`, `u` = the axial fraction in `[0, 1]` (0 at `base`, 1 at
    /// `apex`), `v` = the angle around the axis / 2 pi in `[0, 1)`, and the unit outward
    /// normal (away from the axis, tilted by the slope), never flipped toward the ray; see
    /// [`Hit`](crate::Hit) for the reference direction of `v`.
    ///
    /// Errors (nothing is added): [`AccelError::InvalidConeRadii`] for a negative, NaN or
    /// infinite radius or both radii 0; [`AccelError::InvalidConeAxis`] for a non-finite
    /// `base` or `apex`, `base == apex`, or an axis too short or long to normalise in f32.
    pub fn add_cone(
        &mut self,
        base: Vec3,
        base_radius: f32,
        apex: Vec3,
        apex_radius: f32,
    ) -> Result<GeomId, AccelError> {
        let ok = |r: f32| r >= 0.0 && r.is_finite();
        if !(ok(base_radius) && ok(apex_radius) && (base_radius > 0.0 || apex_radius > 0.0)) {
            return Err(AccelError::InvalidConeRadii {
                base_radius,
                apex_radius,
            });
        }
        let axis_error = AccelError::InvalidConeAxis { base, apex };
        if !(base.is_finite() && apex.is_finite()) || base == apex {
            return Err(axis_error);
        }
        let cone = Cone::new(base, base_radius, apex, apex_radius).ok_or(axis_error)?;
        self.check_room(1)?;
        let geom = self.next_geom()?;
        self.cones.push(cone);
        self.cone_geom.push(geom);
        Ok(geom)
    }

    /// Adds an instance: `bottom` (a built structure without instances of its own) placed
    /// by `to_world`. Every instance of one bottom level shares it; rays are taken into its
    /// coordinates by the inverse transform, and its hits come back with this call's
    /// [`GeomId`], the bottom level's triangle index as [`Hit::prim`](crate::Hit), its
    /// barycentrics, and the unit normal taken to world space by the inverse transpose.
    ///
    /// Errors (nothing is added): [`AccelError::InvalidTransform`] for a transform that is
    /// not finite or not invertible with a finite inverse; [`AccelError::NestedInstance`]
    /// for a bottom level that holds instances. An empty bottom level adds an instance that
    /// is never hit.
    pub fn add_instance(
        &mut self,
        bottom: &Arc<Accel>,
        to_world: Affine3A,
    ) -> Result<GeomId, AccelError> {
        if bottom.instance_count() > 0 {
            return Err(AccelError::NestedInstance);
        }
        let to_object = instance::inverse_of(&to_world)?;
        self.check_room(1)?;
        let geom = self.next_geom()?;
        if let Some(bounds) = bottom.bounds() {
            self.instance_bounds
                .push(instance::world_bounds(bounds, &to_world));
            self.instances.push(Instance {
                to_object,
                normal_to_world: to_object.matrix3.transpose(),
                bottom: Arc::clone(bottom),
                geom,
                passthrough: false,
            });
        }
        Ok(geom)
    }

    /// Adds `bottom` (a built structure without instances) as a group: placed at the
    /// identity, entered by the rays as they are, its hits reported with the [`GeomId`]s
    /// it was built with. With [`AccelBuilder::skip_geom`] on both sides, the geometry that
    /// stays still across an animation's frames is built once into one bottom level and its
    /// ids stay those of the scene's objects, while only the top level is rebuilt per frame.
    ///
    /// Errors: [`AccelError::NestedInstance`] for a bottom level that holds instances. An
    /// empty bottom level adds nothing.
    pub fn add_group(&mut self, bottom: &Arc<Accel>) -> Result<(), AccelError> {
        if bottom.instance_count() > 0 {
            return Err(AccelError::NestedInstance);
        }
        self.check_room(1)?;
        if let Some(bounds) = bottom.bounds() {
            self.instance_bounds
                .push(crate::instance::world_bounds(bounds, &Affine3A::IDENTITY));
            self.instances.push(Instance {
                to_object: Affine3A::IDENTITY,
                normal_to_world: glam::Mat3A::IDENTITY,
                bottom: Arc::clone(bottom),
                geom: GeomId(u32::MAX),
                passthrough: true,
            });
        }
        Ok(())
    }

    /// Reserves the next [`GeomId`] without adding anything: the id of an object that
    /// another level holds (see [`AccelBuilder::add_group`]).
    pub fn skip_geom(&mut self) -> Result<GeomId, AccelError> {
        self.next_geom()
    }

    /// Test hook: always use the median-split fallback builder.
    #[cfg(test)]
    pub(crate) fn force_fallback(mut self) -> Self {
        self.force_fallback = true;
        self
    }

    /// Test hook: the 8-wide traversal stack the tree must fit, in entries.
    #[cfg(test)]
    pub(crate) fn stack8_capacity(mut self, entries: usize) -> Self {
        self.stack8_capacity = Some(entries.min(crate::bvh8::STACK8_SIZE));
        self
    }

    /// Builds the BVH. Zero primitives are fine: every ray misses.
    pub fn build(self, options: &BuildOptions) -> Accel {
        let layout = options.layout.resolve();
        let to_aabb = |(min, max): (Vec3, Vec3)| Aabb::new(min.into(), max.into());
        let others = self.spheres.len() + self.cones.len() + self.instances.len();
        let (mut aabbs, owner) = crate::presplit::references(&self.triangles, others);
        aabbs.extend(self.spheres.iter().map(|s| to_aabb(s.bounds())));
        aabbs.extend(self.cones.iter().map(|c| to_aabb(c.bounds())));
        aabbs.extend(self.instance_bounds.iter().copied());
        let mut built = bvh::build(
            aabbs,
            [owner.len(), self.spheres.len(), self.cones.len()],
            options.preset.params(),
            self.force_fallback,
            (layout == Layout::Wide8)
                .then(|| self.stack8_capacity.unwrap_or(crate::bvh8::STACK8_SIZE)),
        );
        // The layout built: a tree whose 8-wide traversal could overflow its stack was
        // collapsed 4-wide (a single-leaf tree has neither and keeps the one asked for).
        let layout = if built.bvh.wide.is_empty() {
            layout
        } else {
            Layout::Wide4
        };
        fn pick<T: Clone>(order: &[u32], items: &[T]) -> Vec<T> {
            order.iter().map(|&i| items[i as usize].clone()).collect()
        }
        let lanes = built.bvh.pack_triangle_leaves();
        let [tri, sph, cone, inst] = &built.order;
        let source = |lane: &Option<u32>| lane.map(|k| owner[tri[k as usize] as usize] as usize);
        let triangles =
            crate::huge::par_collect(lanes.par_chunks_exact(4).map(|packet| {
                Triangle4::new([0, 1, 2, 3].map(|i| {
                    source(&packet[i]).map(|k| (self.triangles[k], self.triangle_info[k]))
                }))
            }));
        Accel::new(
            built.bvh,
            layout,
            Primitives {
                triangle_count: self.triangles.len(),
                triangles,
                spheres: pick(sph, &self.spheres),
                sphere_geom: pick(sph, &self.sphere_geom),
                cones: pick(cone, &self.cones),
                cone_geom: pick(cone, &self.cone_geom),
                instances: pick(inst, &self.instances),
            },
        )
    }
}
