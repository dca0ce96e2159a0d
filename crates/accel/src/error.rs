//! The errors reported while building an acceleration structure.

use glam::Vec3;

/// An error found while adding geometry to an [`AccelBuilder`](crate::AccelBuilder) or
/// while parsing a [`BuildPreset`](crate::BuildPreset) name.
///
/// A failed `add_*` call adds nothing: the builder stays as it was.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum AccelError {
    /// A triangle refers to a vertex that the position buffer does not have.
    #[error(
        "triangle {triangle} has vertex index {index} but the mesh has {vertex_count} vertices"
    )]
    IndexOutOfRange {
        /// Index of the offending triangle in the mesh's index buffer.
        triangle: usize,
        /// The out-of-range vertex index.
        index: u32,
        /// Number of vertices in the position buffer.
        vertex_count: usize,
    },
    /// A vertex position has a NaN or infinite coordinate.
    #[error("vertex {vertex} is not finite: {position:?}")]
    NonFiniteVertex {
        /// Index of the vertex in the position buffer.
        vertex: usize,
        /// Its position.
        position: Vec3,
    },
    /// A sphere radius that is not a positive finite number.
    #[error("sphere radius must be positive and finite, got {radius}")]
    InvalidRadius {
        /// The rejected radius.
        radius: f32,
    },
    /// A sphere centre with a NaN or infinite coordinate.
    #[error("sphere centre is not finite: {center:?}")]
    NonFiniteCenter {
        /// The rejected centre.
        center: Vec3,
    },
    /// Cone radii that are negative, NaN or infinite, or both 0.
    #[error(
        "cone radii must be finite and >= 0, and not both 0; got base {base_radius}, apex {apex_radius}"
    )]
    InvalidConeRadii {
        /// The rejected base radius.
        base_radius: f32,
        /// The rejected apex radius.
        apex_radius: f32,
    },
    /// A cone axis that is not usable: a non-finite end point, `base == apex`, or an axis
    /// whose length is not a positive finite f32.
    #[error("cone base {base:?} and apex {apex:?} must be finite and distinct")]
    InvalidConeAxis {
        /// The rejected base centre.
        base: Vec3,
        /// The rejected apex centre.
        apex: Vec3,
    },
    /// An instance transform that is not finite or not invertible in f32 (its inverse, which
    /// rays are transformed by, would not be finite).
    #[error("instance transform must be finite and invertible, got {matrix:?}")]
    InvalidTransform {
        /// The rejected transform's 3x4 matrix, column by column (the last is the translation).
        matrix: [f32; 12],
    },
    /// An instance of a structure that has instances itself: the tree has two levels.
    #[error("an instance's bottom level must not hold instances itself")]
    NestedInstance,
    /// More primitives (or geometries) than the 32-bit indices of the BVH can address.
    #[error("too many primitives or geometries: at most {max} are supported")]
    TooManyPrimitives {
        /// The supported maximum.
        max: usize,
    },
    /// An unknown [`BuildPreset`](crate::BuildPreset) name.
    #[error(
        "unknown BVH build preset {name:?}; valid presets are: fastest, very_fast, fast, medium, slow, very_slow"
    )]
    UnknownPreset {
        /// The name that was not recognised.
        name: String,
    },
    /// A node layout name that is not `auto`, `4` or `8`.
    #[error("unknown BVH node layout {name:?}; valid layouts are: auto, 4, 8")]
    UnknownLayout {
        /// The name that was not recognised.
        name: String,
    },
}
