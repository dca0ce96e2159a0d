//! What the frames of one scene share: the BVH of everything that stays still.
//!
//! A frame changes the camera, the lights and the transforms of the objects that move
//! ([`whitted_scene::Animation`]); the geometry of the rest is the same in every frame. Where
//! nothing moves the whole tree is built once and every frame traces it. Where something
//! moves, the still objects (meshes, spheres, cones) are built once into one group
//! ([`AccelBuilder::add_group`]) and each frame builds only a top level over that group, the
//! moving objects and the still instances; the bottom level of every instanced mesh, moving or
//! not, is built once too. Every object keeps its index as its [`GeomId`] on both levels
//! ([`AccelBuilder::skip_geom`]), so shading reads hits as it does in one level.
//!
//! Which layout a scene gets depends on the scene alone (whether anything moves), never on
//! which or how many frames a process renders: a frame rendered alone is bit-identical to the
//! same frame rendered in a sequence.
//!
//! [`GeomId`]: whitted_accel::GeomId

use std::collections::HashMap;
use std::sync::Arc;

use whitted_accel::{Accel, AccelBuilder, BuildOptions, GeomId};
use whitted_scene::{Mesh, Object, Scene, Shape};

use crate::ShadeError;

/// The structures a sequence of frames of one scene shares (see the module documentation).
/// Made empty; [`crate::Tracer::new_reusing`] fills it on the first frame and reads it after.
///
/// One cache serves the poses of one scene: the frames of one animation. It is emptied when
/// the build options or the number of objects change, but it cannot tell one scene from
/// another of the same size, so give each scene its own.
#[derive(Debug, Default)]
pub struct AccelCache {
    options: Option<BuildOptions>,
    objects: usize,
    /// The bottom level of each instanced mesh, by the address of its shared copy (which the
    /// cache keeps alive, so the address cannot be reused).
    bottoms: HashMap<usize, (Arc<Mesh>, Arc<Accel>)>,
    /// The whole tree when nothing moves, else the group of the still objects.
    still: Option<Arc<Accel>>,
    /// How many trees were built through this cache (bottom levels, groups, top levels).
    builds: usize,
}

impl AccelCache {
    /// An empty cache.
    pub fn new() -> AccelCache {
        AccelCache::default()
    }

    /// How many trees have been built through this cache: bottom levels, the still part, and
    /// one top level per frame where something moves.
    pub fn builds(&self) -> usize {
        self.builds
    }

    /// The cache emptied unless it was filled with these `options` for `objects` objects.
    fn for_scene(&mut self, options: &BuildOptions, objects: usize) {
        if self.options != Some(*options) || self.objects != objects {
            *self = AccelCache {
                options: Some(*options),
                objects,
                ..AccelCache::default()
            };
        }
    }

    /// The bottom level of `mesh`, built with `options` the first time it is asked for.
    fn bottom(
        &mut self,
        mesh: &Arc<Mesh>,
        options: &BuildOptions,
    ) -> Result<Arc<Accel>, whitted_accel::AccelError> {
        let key = Arc::as_ptr(mesh) as usize;
        if let Some((_, bottom)) = self.bottoms.get(&key) {
            return Ok(Arc::clone(bottom));
        }
        let mut one = AccelBuilder::new();
        one.add_triangles(&mesh.positions, &mesh.indices)?;
        let bottom = Arc::new(one.build(options));
        self.builds += 1;
        self.bottoms
            .insert(key, (Arc::clone(mesh), Arc::clone(&bottom)));
        Ok(bottom)
    }
}

/// Which objects a builder takes; the others get a skipped id.
#[derive(Clone, Copy, PartialEq)]
enum Part {
    /// Every object (one level, with instances).
    All,
    /// The still objects a group can hold: everything but instances entered through a bottom
    /// level, and but what moves.
    Still,
    /// What the group does not hold: the moving objects and the still bottom-level instances.
    Top,
}

/// Whether object `index` of `scene` moves between frames.
fn moving(scene: &Scene, index: usize) -> bool {
    scene.animation.as_ref().is_some_and(|a| a.is_moving(index))
}

/// The builder loaded with `part` of the objects of `scene`, each at its index.
fn builder(
    scene: &Scene,
    options: &BuildOptions,
    cache: &mut AccelCache,
    part: Part,
) -> Result<AccelBuilder, ShadeError> {
    let mut builder = AccelBuilder::new();
    for (index, object) in scene.objects.iter().enumerate() {
        let in_group = !moving(scene, index) && !enters_bottom(object);
        let take = match part {
            Part::All => true,
            Part::Still => in_group,
            Part::Top => !in_group,
        };
        let id = if take {
            add_object(&mut builder, object, options, cache)
        } else {
            builder.skip_geom()
        }
        .map_err(|source| ShadeError::Geometry {
            object: index,
            source,
        })?;
        debug_assert_eq!(id.0 as usize, index);
    }
    Ok(builder)
}

/// Whether `object` is an instance entered through a bottom level (not flattened).
fn enters_bottom(object: &Object) -> bool {
    matches!(&object.shape, Shape::Instance(i) if !super::flattened(i))
}

/// Adds one object: a mesh, a sphere, a cone, or an instance (placed corner by corner into
/// this level when its mesh is small, [`super::INSTANCE_MIN_TRIANGLES`]).
fn add_object(
    builder: &mut AccelBuilder,
    object: &Object,
    options: &BuildOptions,
    cache: &mut AccelCache,
) -> Result<GeomId, whitted_accel::AccelError> {
    match &object.shape {
        Shape::Mesh(mesh) => builder.add_triangles(&mesh.positions, &mesh.indices),
        Shape::Instance(instance) if super::flattened(instance) => {
            // Each corner placed exactly as `Placement::point` places it for shading.
            let mesh = &instance.mesh;
            let placed: Vec<_> = mesh
                .positions
                .iter()
                .map(|&p| instance.to_scene.transform_point3(p))
                .collect();
            builder.add_triangles(&placed, &mesh.indices)
        }
        Shape::Instance(instance) => {
            let bottom = cache.bottom(&instance.mesh, options)?;
            builder.add_instance(&bottom, instance.to_scene)
        }
        Shape::Sphere(sphere) => builder.add_sphere(sphere.center, sphere.radius),
        Shape::Cone(cone) => {
            builder.add_cone(cone.base, cone.base_radius, cone.apex, cone.apex_radius)
        }
    }
}

/// The BVH builder loaded with every object of `scene`, one `add_*` per object so that a
/// [`GeomId`] is the object's index: what a benchmark times the build of (one level, the
/// instances' bottom levels built here, so the time of this call holds theirs).
pub fn accel_builder(scene: &Scene, options: &BuildOptions) -> Result<AccelBuilder, ShadeError> {
    builder(scene, options, &mut AccelCache::new(), Part::All)
}

/// The tree of `scene` as posed now, built from what `cache` holds of it and filling it.
pub(super) fn frame_accel(
    scene: &Scene,
    options: &BuildOptions,
    cache: &mut AccelCache,
) -> Result<Arc<Accel>, ShadeError> {
    cache.for_scene(options, scene.objects.len());
    let any_moving = (0..scene.objects.len()).any(|i| moving(scene, i));
    if let (false, Some(whole)) = (any_moving, &cache.still) {
        return Ok(Arc::clone(whole));
    }
    let still = match &cache.still {
        Some(still) => Arc::clone(still),
        None => {
            let part = if any_moving { Part::Still } else { Part::All };
            let built = Arc::new(builder(scene, options, cache, part)?.build(options));
            cache.builds += 1;
            cache.still = Some(Arc::clone(&built));
            if !any_moving {
                return Ok(built);
            }
            built
        }
    };
    let mut top = builder(scene, options, cache, Part::Top)?;
    top.add_group(&still)
        .map_err(|source| ShadeError::Geometry { object: 0, source })?;
    cache.builds += 1;
    Ok(Arc::new(top.build(options)))
}
