//! What one scene load gathers across its files: the textures, shared by every material that
//! names them, and the warnings.

use crate::texture::TextureSet;
use crate::warning::Warnings;

/// The state of one scene load, handed to every loader it calls.
#[derive(Debug, Default)]
pub(crate) struct Loading {
    /// Every texture read so far.
    pub(crate) textures: TextureSet,
    /// Every warning so far.
    pub(crate) warnings: Warnings,
}
