//! What the command line may change in a loaded scene, applied in one place.
//!
//! Every subcommand that renders (`render`, `compare`, `bench traversal`, `bench replay`,
//! `bench error`) hands
//! its flags to [`Scene::apply_overrides`] through the front door (`whitted_render::setup`), so
//! an override means the same thing everywhere and the rules that follow from it (the
//! headlight follows the final camera, the camera is checked after the change) hold for all.

use std::sync::Arc;

use glam::{DVec3, Vec3};

use crate::anchor::{local, Anchor};
use crate::animation::{Orbit, MAX_FRAME};

use crate::camera::{frame_box_from, headlight, scene_bounds, View};
use crate::model::{Encoding, Scene, ShadingMode, MAX_DEPTH, MAX_SAMPLES};

/// Changes to a loaded scene; `None` (or `false`) keeps the scene's own value.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overrides {
    /// Image size, width and height in pixels.
    pub size: Option<(u32, u32)>,
    /// Camera position, in the file's coordinates.
    pub eye: Option<DVec3>,
    /// The point the camera looks at, in the file's coordinates.
    pub look_at: Option<DVec3>,
    /// The camera's up vector.
    pub up: Option<Vec3>,
    /// Vertical field of view in degrees.
    pub fov_y: Option<f32>,
    /// Shading mode.
    pub shading: Option<ShadingMode>,
    /// Samples per pixel, at least 1.
    pub samples: Option<u32>,
    /// Ray-tree depth, at least 1 (the eye ray is depth 1).
    pub max_depth: Option<u32>,
    /// Shadow rays on or off.
    pub shadows: Option<bool>,
    /// Two-sided lighting on or off.
    pub two_sided: Option<bool>,
    /// How colours are encoded in 8-bit outputs.
    pub encoding: Option<Encoding>,
    /// The automatic camera from this side of the scene's bounds, replacing the scene's
    /// camera (its field of view kept); applied before `eye`, `look_at` and `up`.
    pub view: Option<View>,
    /// The SPD testing procedure ([`Spd`]); applied after every other override.
    pub spd: Option<Spd>,
    /// The glTF camera to look through, by its camera or node name: chosen as the file is
    /// loaded ([`crate::load_with_camera`]), so a scene that has it already applied, or any
    /// other format, is [`OverrideError::Camera`] here.
    pub camera: Option<String>,
    /// A turntable of this many frames (1 to [`MAX_FRAME`]): the final camera's eye and
    /// look_at turned about the vertical (the camera's up) through the centre of the scene's
    /// bounds, a full turn over the frames, which become the animation's range `0..=N-1`
    /// ([`crate::Orbit`]); applied after every camera override.
    pub turntable: Option<u32>,
}

/// The SPD testing procedure (Haines, SPD Readme): 512 x 512 pixels from 513 x 513 eye rays at
/// the pixel corners, depth 5 with the eye ray at depth 1, and every reflection and refraction
/// ray the materials ask for (no adaptive cutoff).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Spd {
    /// The scene came from an NFF file, whose loader widened the file's view angle (which runs
    /// between the centres of the edge pixels) to an edge-to-edge field of view for
    /// pixel-centre rays; corner rays lie on the image edges, so that widening is undone.
    pub from_nff: bool,
}

impl Spd {
    /// The procedure for a scene read from `path` (an NFF file by its extension, any case).
    pub fn for_file(path: &std::path::Path) -> Spd {
        Spd {
            from_nff: path
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("nff")),
        }
    }
}

/// An override that cannot be applied: one line naming the flag.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum OverrideError {
    /// The camera after the overrides cannot form an image.
    #[error("camera: {0}")]
    Camera(String),
    /// `--spp` outside 1 to [`MAX_SAMPLES`].
    #[error("--spp must be 1 to {MAX_SAMPLES}, got {0}")]
    Samples(u32),
    /// `--max-depth` outside 1 to [`MAX_DEPTH`].
    #[error("--max-depth must be 1 to {MAX_DEPTH} (the eye ray is depth 1), got {0}")]
    Depth(u32),
    /// `--size` with a zero side.
    #[error("--size: sizes must be at least 1")]
    EmptyImage,
    /// `--turntable` outside 1 to [`MAX_FRAME`] frames.
    #[error("--turntable must be 1 to {MAX_FRAME} frames, got {0}")]
    Turntable(u32),
}

impl Overrides {
    /// Where a scene these overrides apply to is best anchored when it is loaded: at the
    /// final eye (`--eye` where given, else the file's own).
    pub fn anchor(&self) -> Anchor {
        self.eye.map_or(Anchor::Eye, Anchor::At)
    }
}

impl Scene {
    /// Applies `overrides`, then checks the camera, and makes the headlight again from the
    /// final camera when the scene's light is its headlight ([`Scene::headlight`]).
    ///
    /// A camera override holds for every frame: it drops the animation's track of what it
    /// sets (`view` drops the eye, look_at and up tracks). A turntable is set up last, from the
    /// final camera.
    pub fn apply_overrides(&mut self, overrides: &Overrides) -> Result<(), OverrideError> {
        if let Some(name) = &overrides.camera {
            return Err(OverrideError::Camera(format!(
                "--camera {:?}: only a glTF file names its cameras",
                crate::error::quote(name)
            )));
        }
        if let Some(n) = overrides.turntable {
            if !(1..=MAX_FRAME).contains(&n) {
                return Err(OverrideError::Turntable(n));
            }
        }
        if let Some((w, h)) = overrides.size {
            if w == 0 || h == 0 {
                return Err(OverrideError::EmptyImage);
            }
            self.image.width = w;
            self.image.height = h;
        }
        if let Some(view) = overrides.view {
            if let Some((min, max)) = scene_bounds(self) {
                let (dir, up) = view.direction_and_up();
                let fov_y = self.camera.fov_y;
                let (eye, look_at) = frame_box_from(min.as_dvec3(), max.as_dvec3(), fov_y, dir);
                self.camera.eye = eye.as_vec3();
                self.camera.look_at = look_at.as_vec3();
                self.camera.up = up;
            }
        }
        let origin = self.origin;
        let camera = &mut self.camera;
        camera.eye = overrides.eye.map_or(camera.eye, |p| local(p, origin));
        camera.look_at = overrides
            .look_at
            .map_or(camera.look_at, |p| local(p, origin));
        camera.up = overrides.up.unwrap_or(camera.up);
        camera.fov_y = overrides.fov_y.unwrap_or(camera.fov_y);
        camera.validate().map_err(OverrideError::Camera)?;
        self.drop_overridden_tracks(overrides);
        if let Some(mode) = overrides.shading {
            self.lighting.shading = mode;
        }
        if let Some(samples) = overrides.samples {
            if !(1..=MAX_SAMPLES).contains(&samples) {
                return Err(OverrideError::Samples(samples));
            }
            self.image.samples = samples;
        }
        if let Some(depth) = overrides.max_depth {
            if !(1..=MAX_DEPTH).contains(&depth) {
                return Err(OverrideError::Depth(depth));
            }
            self.lighting.max_depth = depth;
        }
        if let Some(shadows) = overrides.shadows {
            self.lighting.shadows = shadows;
        }
        if let Some(two_sided) = overrides.two_sided {
            self.lighting.two_sided = two_sided;
        }
        if let Some(encoding) = overrides.encoding {
            self.image.encoding = encoding;
        }
        if let Some(spd) = overrides.spd {
            self.apply_spd(spd);
        }
        if let Some(n) = overrides.turntable {
            self.set_turntable(n);
        }
        if self.headlight {
            self.lights = vec![headlight(&self.camera)];
        }
        Ok(())
    }

    /// Drops the camera tracks the overrides replace (the override holds for every frame).
    fn drop_overridden_tracks(&mut self, overrides: &Overrides) {
        let Some(animation) = &mut self.animation else {
            return;
        };
        let view = overrides.view.is_some();
        let (eye, look_at) = (
            view || overrides.eye.is_some(),
            view || overrides.look_at.is_some(),
        );
        let (up, fov_y) = (view || overrides.up.is_some(), overrides.fov_y.is_some());
        if !(eye || look_at || up || fov_y) {
            return;
        }
        let tracks = &mut Arc::make_mut(animation).camera;
        if eye {
            tracks.eye = None;
        }
        if look_at {
            tracks.look_at = None;
        }
        if eye || look_at {
            // An orbit gives both; a fixed one of them would fight it.
            tracks.orbit = None;
        }
        if up {
            tracks.up = None;
        }
        if fov_y {
            tracks.fov_y = None;
        }
    }

    /// Turns the current camera about its up axis through the centre of the scene's bounds
    /// (the look_at point for a scene without objects), over `n` frames.
    fn set_turntable(&mut self, n: u32) {
        let origin = self.origin;
        let world = |p: Vec3| origin + p.as_dvec3();
        let center = match scene_bounds(self) {
            Some((lo, hi)) => origin + (lo.as_dvec3() + hi.as_dvec3()) * 0.5,
            None => world(self.camera.look_at),
        };
        let orbit = Orbit {
            center,
            // Non-zero: the camera was validated.
            axis: self.camera.up.as_dvec3().normalize(),
            eye: world(self.camera.eye),
            look_at: world(self.camera.look_at),
            frames: n,
        };
        let animation = Arc::make_mut(self.animation.get_or_insert_with(Default::default));
        animation.camera.eye = None;
        animation.camera.look_at = None;
        animation.camera.orbit = Some(orbit);
        animation.range = (0, n - 1);
    }

    fn apply_spd(&mut self, spd: Spd) {
        if spd.from_nff {
            let rows = self.image.height.max(2) as f32;
            let half = (self.camera.fov_y.to_radians() / 2.0).tan() * (rows - 1.0) / rows;
            self.camera.fov_y = 2.0 * half.atan().to_degrees();
        }
        self.image.width = 512;
        self.image.height = 512;
        self.image.samples = 1;
        self.lighting.max_depth = 5;
        self.lighting.adaptive_threshold = 0.0;
    }
}
