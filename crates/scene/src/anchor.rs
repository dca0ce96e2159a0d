//! Where a loaded scene's f32 coordinates have their origin.
//!
//! f32 has 24 bits: a million units from the origin its spacing is 0.0625, so a file whose
//! coordinates are large loses most of its detail if they are rounded as they stand. Loaders
//! read every position in f64 and round it once, relative to an anchor near the eye: the
//! rounding error of a stored position is then relative to its distance from the eye, which is
//! where precision shows. [`crate::Scene::origin`] records the anchor.

use glam::{DVec3, Vec3};

/// Where a loader puts the origin of the f32 coordinates it stores.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Anchor {
    /// The world's origin: positions as the file gives them, rounded to f32.
    #[default]
    World,
    /// The file's camera eye; for a file without a camera, the eye of the automatic camera
    /// (a bare OBJ) or the first object (a TOML file).
    Eye,
    /// This point, in the file's coordinates (the command line's `--eye`).
    At(DVec3),
}

impl Anchor {
    /// The point this anchor names, given the file's eye (if it has one, else where the scene
    /// is), or the world's origin.
    pub(crate) fn resolve(self, eye: Option<DVec3>) -> DVec3 {
        match self {
            Anchor::World => DVec3::ZERO,
            Anchor::Eye => eye.unwrap_or(DVec3::ZERO),
            Anchor::At(point) => point,
        }
    }
}

/// `p - origin`, in f64, rounded to f32 once.
#[inline]
pub(crate) fn local(p: DVec3, origin: DVec3) -> Vec3 {
    (p - origin).as_vec3()
}
