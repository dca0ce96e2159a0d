//! Keyframe animation: tracks of keys for the camera, objects and lights, and
//! [`Scene::pose`], which moves every animated part of a scene to a frame.
//!
//! A scene file keys components (the camera's `eye`, `look_at`, `up` and `fov_y`, an object's
//! `translate`, `rotate` and `scale`, a positional light's `position`; the syntax is in
//! [`crate::toml_format`]). Each keyed component is a [`Track`] made of the keys that name it;
//! a component no key names keeps its static value. Tracks are kept in the file's (world)
//! coordinates in f64, so posing is exact whatever [`Scene::origin`] is, and the posed values
//! are rounded to the scene's f32 coordinates exactly as the loader rounds static ones. A
//! track holds its first key's value before it and its last key's after it.
//!
//! # Interpolation
//!
//! `Linear` is `p_i + (p_{i+1} - p_i) s` on the segment `[t_i, t_{i+1}]`, with
//! `s = (t - t_i) / h` and `h = t_{i+1} - t_i`.
//!
//! `CatmullRom` is the Catmull-Rom spline (E. Catmull and R. Rom, "A class of local
//! interpolating splines", in *Computer Aided Geometric Design*, Academic Press, 1974) in its
//! cubic Hermite form with finite-difference tangents, which handles unevenly spaced keys: the
//! tangent (per frame) at an interior key is `m_k = (p_{k+1} - p_{k-1}) / (t_{k+1} - t_{k-1})`,
//! at the end keys the one-sided difference to the neighbour, and
//!
//! ```text
//! p(t) = h00(s) p_i + h10(s) h m_i + h01(s) p_{i+1} + h11(s) h m_{i+1}
//! h00 = (1 + 2s)(1 - s)^2   h10 = s (1 - s)^2   h01 = s^2 (3 - 2s)   h11 = s^2 (s - 1)
//! ```
//!
//! It passes through every key, is C1 (the tangent at a key is shared by both segments),
//! reproduces a quadratic sampled at evenly spaced keys exactly on every segment between two
//! interior keys, equals linear interpolation with two keys and is constant with one.
//! Rotations are interpolated per angle (degrees), as the file writes them.

use std::ops::{Add, Div, Mul, Range, Sub};

use glam::{Affine3A, DMat4, DVec3};

use crate::anchor::local;
use crate::camera::headlight;
use crate::model::{Camera, Scene, Shape, Sphere};
use crate::transform::{to_scene, DTransform, Transform};

/// The last frame a key, a frame range or a turntable may name.
pub const MAX_FRAME: u32 = 1_000_000;

/// The frame rate when the file gives none (`[animation] fps`), in frames per second.
pub const DEFAULT_FPS: f64 = 24.0;

/// How a track runs between its keys (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Interpolation {
    /// Straight lines between keys.
    #[default]
    Linear,
    /// The Catmull-Rom spline through the keys.
    CatmullRom,
}

impl Interpolation {
    /// Every interpolation, in the order of [`Interpolation::NAMES`].
    pub const ALL: [Interpolation; 2] = [Interpolation::Linear, Interpolation::CatmullRom];
    /// The names scene files use, in the order of [`Interpolation::ALL`].
    pub const NAMES: [&'static str; 2] = ["linear", "catmull_rom"];

    /// The interpolation's name, as scene files spell it.
    pub fn name(self) -> &'static str {
        match self {
            Interpolation::Linear => "linear",
            Interpolation::CatmullRom => "catmull_rom",
        }
    }
}

/// One key: a value at a frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Key<T> {
    /// The frame (fractional frames are allowed), finite and in `0..=MAX_FRAME`.
    pub frame: f64,
    /// The value there.
    pub value: T,
}

/// What a track can hold: values that add, subtract and scale in f64.
pub trait Animatable:
    Copy
    + Default
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
}

impl Animatable for f64 {}
impl Animatable for DVec3 {}

/// One animated component: at least one key, frames finite and strictly increasing (the
/// loader guarantees it; a track built otherwise gives some value, never a panic).
#[derive(Clone, Debug, PartialEq)]
pub struct Track<T> {
    /// The keys, in increasing frame order.
    pub keys: Vec<Key<T>>,
    /// How values run between them.
    pub interpolation: Interpolation,
}

impl<T: Animatable> Track<T> {
    /// The value at `frame`: the first key's before it, the last key's after it, interpolated
    /// between (a track without keys gives `T::default()`).
    pub fn at(&self, frame: f64) -> T {
        let keys = &self.keys;
        let (Some(first), Some(last)) = (keys.first(), keys.last()) else {
            return T::default();
        };
        // A NaN frame is held at the first key too.
        if frame <= first.frame || frame.is_nan() {
            return first.value;
        }
        if frame >= last.frame {
            return last.value;
        }
        // keys[i].frame <= frame < keys[i + 1].frame; the clamp only matters for unsorted keys.
        let i = keys
            .partition_point(|k| k.frame <= frame)
            .clamp(1, keys.len() - 1)
            - 1;
        let (a, b) = (keys[i], keys[i + 1]);
        let h = b.frame - a.frame;
        let s = (frame - a.frame) / h;
        if s == 0.0 {
            return a.value;
        }
        match self.interpolation {
            Interpolation::Linear => a.value + (b.value - a.value) * s,
            Interpolation::CatmullRom => {
                let m0 = self.tangent(i);
                let m1 = self.tangent(i + 1);
                let r = 1.0 - s;
                let h00 = (1.0 + 2.0 * s) * r * r;
                let h10 = s * r * r;
                let h01 = s * s * (3.0 - 2.0 * s);
                let h11 = s * s * (s - 1.0);
                a.value * h00 + m0 * (h * h10) + b.value * h01 + m1 * (h * h11)
            }
        }
    }

    /// The finite-difference tangent (per frame) at key `k`: central inside, one-sided at the
    /// ends. Called only with two keys or more.
    fn tangent(&self, k: usize) -> T {
        let keys = &self.keys;
        let (lo, hi) = (k.saturating_sub(1), (k + 1).min(keys.len() - 1));
        (keys[hi].value - keys[lo].value) / (keys[hi].frame - keys[lo].frame)
    }

    /// The first and the last key's frames, `None` without keys.
    pub fn span(&self) -> Option<(f64, f64)> {
        Some((self.keys.first()?.frame, self.keys.last()?.frame))
    }
}

/// A scene's animation: every track, and the frames it is rendered over by default.
#[derive(Clone, Debug, PartialEq)]
pub struct Animation {
    /// The default frames, first and last inclusive: the file's `[animation] frames`, else
    /// the first key's frame (rounded down) to the last key's (rounded up), else `(0, 0)`.
    pub range: (u32, u32),
    /// Frames per second: what a key's `time` (in seconds) is multiplied by.
    pub fps: f64,
    /// The camera's tracks.
    pub camera: CameraTracks,
    /// One entry per animated object of the file, in file order (so their scene object
    /// ranges increase, which [`Animation::is_moving`] relies on).
    pub objects: Vec<ObjectTracks>,
    /// One entry per animated light.
    pub lights: Vec<LightTrack>,
}

impl Default for Animation {
    /// No tracks, frame 0 only, [`DEFAULT_FPS`].
    fn default() -> Self {
        Animation {
            range: (0, 0),
            fps: DEFAULT_FPS,
            camera: CameraTracks::default(),
            objects: Vec::new(),
            lights: Vec::new(),
        }
    }
}

impl Animation {
    /// Whether scene object `object` (an index into [`Scene::objects`]) moves: a binary search
    /// over the animated objects' index ranges.
    pub fn is_moving(&self, object: usize) -> bool {
        let i = self.objects.partition_point(|o| o.objects.end <= object);
        self.objects
            .get(i)
            .is_some_and(|o| o.objects.contains(&object))
    }

    /// The number of frames in [`Animation::range`] (0 if it is reversed).
    pub fn frame_count(&self) -> u32 {
        let (a, b) = self.range;
        b.checked_sub(a).map_or(0, |d| d.saturating_add(1))
    }
}

/// The camera's tracks, each in the file's coordinates; `None` keeps the camera's value.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct CameraTracks {
    /// The eye, a point.
    pub eye: Option<Track<DVec3>>,
    /// The point looked at.
    pub look_at: Option<Track<DVec3>>,
    /// The up vector (a direction).
    pub up: Option<Track<DVec3>>,
    /// The vertical field of view, degrees.
    pub fov_y: Option<Track<f64>>,
    /// A turntable (`--turntable`): when set it gives the eye and look_at, whatever their
    /// tracks say.
    pub orbit: Option<Orbit>,
}

/// The camera turned about an axis, a full turn every `frames` frames (`--turntable N`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orbit {
    /// A point of the axis (the centre of the scene's bounds), world coordinates.
    pub center: DVec3,
    /// The axis's direction, unit length (the camera's up).
    pub axis: DVec3,
    /// The eye at frame 0, world coordinates.
    pub eye: DVec3,
    /// The point looked at at frame 0, world coordinates.
    pub look_at: DVec3,
    /// Frames per turn, at least 1.
    pub frames: u32,
}

impl Orbit {
    /// The eye and look_at at `frame`: frame 0's turned by `360 * frame / frames` degrees
    /// about the axis (right-handed), by Rodrigues' formula in f64.
    pub fn at(&self, frame: f64) -> (DVec3, DVec3) {
        let n = f64::from(self.frames.max(1));
        // Whole turns dropped first, so frame 0 (and every multiple of n) is frame 0's camera exactly.
        let f = frame.rem_euclid(n);
        if f == 0.0 || !f.is_finite() {
            return (self.eye, self.look_at);
        }
        let (sin, cos) = (std::f64::consts::TAU * f / n).sin_cos();
        let k = self.axis;
        let turn = |p: DVec3| {
            let v = p - self.center;
            self.center + v * cos + k.cross(v) * sin + k * (k.dot(v) * (1.0 - cos))
        };
        (turn(self.eye), turn(self.look_at))
    }
}

/// The parts of an animated object, as its re-posing needs them.
#[derive(Clone, Debug, PartialEq)]
pub enum ObjectParts {
    /// A sphere: its centre (file coordinates) and radius before the object's transform.
    Sphere {
        /// The centre the file gives.
        center: DVec3,
        /// The radius the file gives.
        radius: f64,
    },
    /// Mesh parts, each a [`Shape::Instance`]: per scene object of the range, the matrix its
    /// file puts under the object's transform (a glTF node's world matrix; the identity for
    /// OBJ and PLY).
    Meshes(Vec<DMat4>),
}

/// The tracks of one animated `[[objects]]` entry.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectTracks {
    /// Its index among the file's `[[objects]]`, for messages.
    pub entry: usize,
    /// The scene objects it made ([`Scene::objects`] indices), in order.
    pub objects: Range<usize>,
    /// Its static transform: every component no track names.
    pub base: Transform,
    /// The translation, file coordinates.
    pub translate: Option<Track<DVec3>>,
    /// The rotation angles about x, y and z, degrees.
    pub rotate: Option<Track<DVec3>>,
    /// The scale factors.
    pub scale: Option<Track<DVec3>>,
    /// What it is made of.
    pub parts: ObjectParts,
}

impl ObjectTracks {
    /// The object's transform at `frame`: each component its track's value there, or the
    /// static one.
    pub fn transform_at(&self, frame: f64) -> DTransform {
        let base = self.base.to_f64();
        let at = |t: &Option<Track<DVec3>>, d: DVec3| t.as_ref().map_or(d, |t| t.at(frame));
        DTransform {
            translate: at(&self.translate, base.translate),
            rotate_deg: at(&self.rotate, base.rotate_deg),
            scale: at(&self.scale, base.scale),
        }
    }
}

/// A positional light's animated position.
#[derive(Clone, Debug, PartialEq)]
pub struct LightTrack {
    /// The light, an index into [`Scene::lights`].
    pub light: usize,
    /// Its position, a point in file coordinates.
    pub position: Track<DVec3>,
}

/// Why a scene cannot be posed at a frame: one line naming the frame and the part.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PoseError {
    /// The frame is NaN or infinite.
    #[error("frame {0}: not a finite frame number")]
    Frame(f64),
    /// The posed camera cannot form an image.
    #[error("frame {frame}: camera: {message}")]
    Camera {
        /// The frame.
        frame: f64,
        /// What is wrong ([`Camera::validate`]'s words).
        message: String,
    },
    /// An object's posed transform is one f32 cannot invert (a scale through 0, say).
    #[error(
        "frame {frame}: objects[{entry}]: f32 cannot invert its transform there (scale {scale})"
    )]
    Transform {
        /// The frame.
        frame: f64,
        /// The object's `[[objects]]` index.
        entry: usize,
        /// Its posed scale.
        scale: DVec3,
    },
    /// Another problem with a posed object.
    #[error("frame {frame}: objects[{entry}]: {message}")]
    Object {
        /// The frame.
        frame: f64,
        /// The object's `[[objects]]` index.
        entry: usize,
        /// What is wrong.
        message: String,
    },
    /// A problem with a posed light.
    #[error("frame {frame}: lights[{light}]: {message}")]
    Light {
        /// The frame.
        frame: f64,
        /// The light's index.
        light: usize,
        /// What is wrong.
        message: String,
    },
}

/// One object's new geometry, computed before any is written so a failed pose changes nothing.
enum Posed {
    Instance(usize, Affine3A),
    Sphere(usize, Sphere),
}

impl Scene {
    /// Poses every animated part at `frame`: a pure function of the loaded/overridden scene and the frame
    /// (posing frame 7 then frame 3 gives bit-for-bit the scene posed at 3 directly).
    ///
    /// Tracks are evaluated in f64 in the file's coordinates and rounded relative to
    /// [`Scene::origin`] as the loader rounds (so it stays right after
    /// [`Scene::recenter_on_eye`]); the headlight is made again from the posed camera. On an
    /// error nothing is changed. A scene without animation is left as it is.
    pub fn pose(&mut self, frame: f64) -> Result<(), PoseError> {
        let Some(animation) = self.animation.clone() else {
            return Ok(());
        };
        if !frame.is_finite() {
            return Err(PoseError::Frame(frame));
        }
        let origin = self.origin;
        let camera = pose_camera(&animation.camera, self.camera, frame, origin)?;
        let mut lights = Vec::with_capacity(animation.lights.len());
        for track in &animation.lights {
            let fail = |message: &str| PoseError::Light {
                frame,
                light: track.light,
                message: message.to_string(),
            };
            match self.lights.get(track.light) {
                Some(l) if !l.is_directional() => {}
                Some(_) => return Err(fail("a directional light has no position to move")),
                None => return Err(fail("no such light")),
            }
            let p = local(track.position.at(frame), origin);
            if !p.is_finite() {
                return Err(fail("its position is out of f32's range"));
            }
            lights.push((track.light, p.extend(1.0)));
        }
        let mut posed = Vec::new();
        for tracks in &animation.objects {
            pose_object(tracks, &self.objects, frame, origin, &mut posed)?;
        }
        self.camera = camera;
        for (i, position) in lights {
            self.lights[i].position = position;
        }
        for p in posed {
            match p {
                Posed::Instance(i, to_scene) => {
                    if let Shape::Instance(instance) = &mut self.objects[i].shape {
                        instance.to_scene = to_scene;
                    }
                }
                Posed::Sphere(i, sphere) => self.objects[i].shape = Shape::Sphere(sphere),
            }
        }
        if self.headlight {
            self.lights = vec![headlight(&self.camera)];
        }
        Ok(())
    }
}

/// `camera` with its tracks' values at `frame`, checked.
fn pose_camera(
    tracks: &CameraTracks,
    mut camera: Camera,
    frame: f64,
    origin: DVec3,
) -> Result<Camera, PoseError> {
    let point = |t: &Option<Track<DVec3>>| t.as_ref().map(|t| local(t.at(frame), origin));
    if let Some(orbit) = &tracks.orbit {
        let (eye, look_at) = orbit.at(frame);
        camera.eye = local(eye, origin);
        camera.look_at = local(look_at, origin);
    } else {
        camera.eye = point(&tracks.eye).unwrap_or(camera.eye);
        camera.look_at = point(&tracks.look_at).unwrap_or(camera.look_at);
    }
    if let Some(up) = &tracks.up {
        camera.up = up.at(frame).as_vec3();
    }
    if let Some(fov_y) = &tracks.fov_y {
        camera.fov_y = fov_y.at(frame) as f32;
    }
    camera
        .validate()
        .map_err(|message| PoseError::Camera { frame, message })?;
    Ok(camera)
}

/// The new geometry of one animated object at `frame`, appended to `posed`.
fn pose_object(
    tracks: &ObjectTracks,
    objects: &[crate::model::Object],
    frame: f64,
    origin: DVec3,
    posed: &mut Vec<Posed>,
) -> Result<(), PoseError> {
    let entry = tracks.entry;
    let fail = |message: String| PoseError::Object {
        frame,
        entry,
        message,
    };
    let t = tracks.transform_at(frame);
    let shape = |i: usize| objects.get(i).map(|o| &o.shape);
    match &tracks.parts {
        ObjectParts::Sphere { center, radius } => {
            let i = tracks.objects.start;
            let Some(Shape::Sphere(old)) = shape(i) else {
                return Err(fail(format!("scene object {i} is not a sphere")));
            };
            if tracks.objects.len() != 1 {
                return Err(fail(String::from("a sphere is one scene object")));
            }
            if !(t.scale.x == t.scale.y && t.scale.y == t.scale.z) {
                return Err(fail(format!(
                    "a sphere takes only a uniform scale, got {}",
                    t.scale
                )));
            }
            let sphere = Sphere {
                center: t.placer(origin)(*center),
                // In f64, then rounded: the f32 product the static load makes, for f32 factors.
                radius: (radius * t.scale.x.abs()) as f32,
                inside: old.inside,
            };
            if !(sphere.center.is_finite() && sphere.radius.is_finite() && sphere.radius > 0.0) {
                return Err(fail(format!(
                    "the posed sphere is degenerate (centre {}, radius {})",
                    sphere.center, sphere.radius
                )));
            }
            posed.push(Posed::Sphere(i, sphere));
        }
        ObjectParts::Meshes(placements) => {
            if placements.len() != tracks.objects.len() {
                return Err(fail(String::from(
                    "one placement per scene object is needed",
                )));
            }
            let m = t.matrix();
            for (i, placement) in tracks.objects.clone().zip(placements) {
                if !matches!(shape(i), Some(Shape::Instance(_))) {
                    return Err(fail(format!("scene object {i} is not an instance")));
                }
                let Some(to_scene) = to_scene(&(m * *placement), origin) else {
                    return Err(PoseError::Transform {
                        frame,
                        entry,
                        scale: t.scale,
                    });
                };
                posed.push(Posed::Instance(i, to_scene));
            }
        }
    }
    Ok(())
}
