//! The front door: from a loaded scene and the command line's overrides to what a render needs.
//!
//! Every subcommand goes through [`prepare`], so each gets the same scene for the same flags:
//! overrides applied and checked ([`Scene::apply_overrides`]: the headlight follows the final
//! camera), then the scene recentred on the eye, so f32 keeps its precision where the camera
//! looks. [`open`] also loads the file, anchored at the final eye (see
//! [`whitted_scene::Anchor`]). The [`Prepared`] scene then makes the [`Tracer`], the camera
//! rays and the render options.

use std::path::Path;

use glam::DVec3;
use whitted_accel::BuildOptions;
use whitted_scene::{Invalid, OverrideError, Overrides, PoseError, Scene, SceneError, ValidScene};
use whitted_shade::{AccelCache, ShadeError, Tracer};

use crate::camera::CameraRays;
use crate::render::RenderOptions;

/// Why a scene file could not be made ready: the file, or an override.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    /// The scene file.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// An override.
    #[error(transparent)]
    Override(#[from] OverrideError),
    /// The scene breaks a rule of the model (a scene built by hand, say).
    #[error(transparent)]
    Invalid(#[from] Invalid),
    /// A frame of the animation cannot be posed (its camera degenerates, say).
    #[error(transparent)]
    Pose(#[from] PoseError),
}

/// Loads `path` with its positions stored relative to the final eye (`--eye` where given, else
/// the file's), so they are rounded to f32 once, where the camera looks, and prepares it.
pub fn open(path: &Path, overrides: &Overrides) -> Result<Prepared, SetupError> {
    let scene =
        whitted_scene::load_with_camera(path, overrides.anchor(), overrides.camera.as_deref())?;
    // The camera was chosen as the file was read.
    let overrides = Overrides {
        camera: None,
        ..overrides.clone()
    };
    // What the file becomes under the overrides is still about the file: name it.
    prepare(scene, &overrides).map_err(|error| match error {
        SetupError::Scene(e) => SetupError::Scene(e),
        other => SetupError::Scene(SceneError::new(path, other.to_string())),
    })
}

/// A scene ready to render: overrides applied, checked, and centred on the eye.
#[derive(Clone, Debug)]
pub struct Prepared {
    scene: ValidScene,
    corners: bool,
}

/// Applies `overrides` to `scene` and recentres it on the final eye.
pub fn prepare(mut scene: Scene, overrides: &Overrides) -> Result<Prepared, SetupError> {
    scene.apply_overrides(overrides)?;
    scene.recenter_on_eye();
    Ok(Prepared {
        scene: scene.validate()?,
        corners: overrides.spd.is_some(),
    })
}

impl Prepared {
    /// The scene as it will be rendered (eye at the origin).
    pub fn scene(&self) -> &ValidScene {
        &self.scene
    }

    /// A point given in the file's (world) coordinates, in the prepared scene's (whose origin,
    /// [`Scene::origin`], is the eye).
    pub fn from_world(&self, point: DVec3) -> glam::Vec3 {
        (point - self.scene.origin).as_vec3()
    }

    /// Builds the BVH and the tracer.
    pub fn tracer(&self, build: &BuildOptions) -> Result<Tracer<'_>, ShadeError> {
        Tracer::new(&self.scene, build)
    }

    /// The first frame of the animation and the last, both rendered (`None`: the scene has
    /// no animation).
    pub fn frame_range(&self) -> Option<(u32, u32)> {
        self.scene.animation.as_ref().map(|a| a.range)
    }

    /// Poses the animated parts of the scene (camera, lights, moving objects) at `frame`:
    /// a pure function of the prepared scene and the frame, so a frame posed after others is
    /// the frame posed alone. A scene without animation stays as it is.
    pub fn pose(&mut self, frame: u32) -> Result<(), SetupError> {
        Ok(self.scene.pose(f64::from(frame))?)
    }

    /// [`Prepared::tracer`] for one frame of a sequence: what stays still is built once, into
    /// `cache`, and reused by the frames after ([`AccelCache`]).
    pub fn tracer_reusing(
        &self,
        build: &BuildOptions,
        cache: &mut AccelCache,
    ) -> Result<Tracer<'_>, ShadeError> {
        Tracer::new_reusing(&self.scene, build, cache)
    }

    /// The eye rays of the scene's camera and image size.
    pub fn camera(&self) -> CameraRays {
        CameraRays::new(
            &self.scene.camera,
            self.scene.image.width,
            self.scene.image.height,
        )
    }

    /// The scene's sampling (its samples per pixel, or the SPD's corner rays) on `threads`
    /// threads, with Whitted's adaptive supersampling at `adaptive` where given.
    pub fn render_options(&self, threads: Option<usize>, adaptive: Option<f32>) -> RenderOptions {
        RenderOptions {
            samples: self.scene.image.samples,
            threads,
            corners: self.corners,
            adaptive,
            window: None,
        }
    }
}
