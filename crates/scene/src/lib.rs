//! The whitted scene model and its loaders.
//!
//! A [`Scene`] is everything a render needs, baked (positions relative to [`Scene::origin`])
//! and already validated: a camera,
//! image settings, OpenGL's lighting-model switches, lights, materials and objects (triangle
//! meshes, analytic spheres and cones). Scenes come from TOML scene files ([`parse_toml`],
//! documented in [`toml_format`]), bare Wavefront OBJ files ([`load_obj_scene`]) or PLY files
//! ([`load_ply_scene`], documented in [`ply`]), glTF 2.0 files ([`load_gltf_scene`], documented
//! in [`gltf`]), NFF files of the Standard Procedural Databases
//! ([`load_nff`], documented in [`nff`]) or the built-in Red Book
//! sphere ([`default_scene`]); [`load`] picks the loader by file extension.
//!
//! Every loader reports problems as a [`SceneError`] naming the file, the line and the key.
//!
//! ```
//! use std::path::Path;
//!
//! let scene = whitted_scene::parse_toml(
//!     r#"
//!     [camera]
//!     eye = [0, 0, 5]
//!     look_at = [0, 0, 0]
//!
//!     [materials.red]
//!     diffuse = [0.8, 0.1, 0.1]
//!
//!     [[objects]]
//!     sphere = { center = [0, 0, 0], radius = 1 }
//!     material = "red"
//!     "#,
//!     Path::new("example.toml"),
//! )
//! .unwrap();
//! assert_eq!(scene.camera.fov_y, 45.0);
//! assert_eq!(scene.lights.len(), 1); // no [[lights]]: a headlight is added
//! assert_eq!(scene.materials[0].name, "red");
//!
//! let err = whitted_scene::parse_toml("[image]\nwidth = 0\n", Path::new("bad.toml")).unwrap_err();
//! assert_eq!(err.to_string(), "bad.toml:2: image.width: must be at least 1, got 0");
//! ```

#![warn(missing_docs)]

use std::path::Path;

mod anchor;
pub mod animation;
mod camera;
mod default_scene;
mod error;
pub mod gltf;
pub mod input;
mod loading;
pub mod model;
pub mod nff;
mod normals;
mod obj;
mod obj_check;
mod obj_read;
mod overrides;
pub mod ply;
pub mod polygon;
mod smoothing;
pub mod texture;
pub mod toml_format;
pub mod transform;
mod valid;
mod warning;

pub use anchor::Anchor;
pub use animation::{
    Animation, CameraTracks, Interpolation, Key, LightTrack, ObjectParts, ObjectTracks, Orbit,
    PoseError, Track,
};
pub use camera::{frame_bounds, headlight, scene_bounds, View};
pub use default_scene::default_scene;
pub use error::SceneError;
pub use gltf::{load_gltf_scene, load_gltf_scene_with};
pub use model::*;
pub use nff::{load_nff, nff_fov_y, parse_nff, parse_nff_counted, NffCounts};
pub use normals::compute_vertex_normals;
pub use obj::{load_obj, load_obj_scene};
pub use overrides::{OverrideError, Overrides, Spd};
pub use ply::{load_ply, load_ply_scene, parse_ply};
pub use polygon::{newell_normal, triangulate_polygon};
pub use texture::{Filter, Maps, Texture, TextureId, TextureLevel, TextureMap, TextureSet, Wrap};
pub use toml_format::parse_toml;
pub use transform::{DTransform, Transform};
pub use valid::{Invalid, ValidScene};
pub use warning::{Warning, Warnings};

/// Loads a scene, choosing the format by the file's extension (case-insensitive):
/// `.toml` is a TOML scene ([`parse_toml`]), `.obj` a bare OBJ ([`load_obj_scene`]), `.ply` a
/// bare PLY ([`load_ply_scene`]), `.gltf` and `.glb` a glTF 2.0 scene ([`load_gltf_scene`]),
/// `.nff` an NFF scene ([`load_nff`]). Any other extension is
/// an error naming it. Positions are stored in the world's coordinates ([`Anchor::World`]);
/// see [`load_with`] for scenes far from the origin.
pub fn load(path: &Path) -> Result<Scene, SceneError> {
    load_with(path, Anchor::World)
}

/// [`load`], storing positions relative to `anchor` ([`Scene::origin`]): read in f64 and
/// rounded to f32 once, relative to it.
pub fn load_with(path: &Path, anchor: Anchor) -> Result<Scene, SceneError> {
    load_with_camera(path, anchor, None)
}

/// [`load_with`], looking through the glTF camera whose camera or node name is `camera`
/// (`--camera`); naming a camera is an error for every other format.
pub fn load_with_camera(
    path: &Path,
    anchor: Anchor,
    camera: Option<&str>,
) -> Result<Scene, SceneError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    if camera.is_some() && !matches!(ext.as_str(), "gltf" | "glb") {
        return Err(SceneError::new(
            path,
            "--camera names a glTF camera: this is not a .gltf or .glb file",
        ));
    }
    match ext.as_str() {
        "toml" => {
            let text = input::read_input_text(path)
                .map_err(|e| SceneError::new(path, format!("cannot read scene file: {e}")))?;
            toml_format::parse_toml_with(&text, path, anchor)
        }
        "obj" => obj::load_obj_scene_with(path, anchor),
        "ply" => ply::load_ply_scene_with(path, anchor),
        "gltf" | "glb" => gltf::load_gltf_scene_with(path, anchor, camera),
        "nff" => nff::load_nff_with(path, anchor),
        "" => Err(SceneError::new(
            path,
            "no file extension: expected .toml, .obj, .ply, .gltf, .glb or .nff",
        )),
        other => Err(SceneError::new(
            path,
            format!("unsupported scene format '.{other}': expected .toml, .obj, .ply, .gltf, .glb or .nff"),
        )),
    }
}
