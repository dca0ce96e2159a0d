//! Camera checks, automatic framing and the headlight.

use glam::{DVec3, Vec3, Vec4};

use crate::model::{Camera, Light, Scene, Shape};

impl Camera {
    /// Checks that the camera can form an image: every component finite, `fov_y` in (0, 180),
    /// `eye != look_at`, and `up` non-zero and not parallel to the view direction.
    ///
    /// Loaders call this; the CLI calls it again after applying its `--eye`-style overrides.
    pub fn validate(&self) -> Result<(), String> {
        let finite = self.eye.is_finite()
            && self.look_at.is_finite()
            && self.up.is_finite()
            && self.fov_y.is_finite();
        if !finite {
            return Err(String::from("camera values must be finite"));
        }
        if !(self.fov_y > 0.0 && self.fov_y < 180.0) {
            return Err(format!(
                "fov_y must be in (0, 180) degrees, got {}",
                self.fov_y
            ));
        }
        let view = self.look_at - self.eye;
        if view == Vec3::ZERO {
            return Err(String::from("eye and look_at must differ"));
        }
        if self.up == Vec3::ZERO {
            return Err(String::from("up must not be zero"));
        }
        // Scaled before normalising: the squared length of a view 1e20 long overflows f32,
        // which made every far camera look "parallel to up".
        let unit = |v: Vec3| (v / v.abs().max_element()).normalize();
        if !view.is_finite() {
            return Err(String::from(
                "eye and look_at are too far apart for f32 (over 3.4e38)",
            ));
        }
        let sin = unit(view).cross(unit(self.up)).length();
        if !sin.is_finite() || sin < 1e-6 {
            return Err(String::from(
                "up must not be parallel to the view direction (look_at - eye)",
            ));
        }
        Ok(())
    }
}

/// A camera that frames the axis-aligned box `[min, max]`: it looks at the box centre from the
/// +z side, slightly above (elevation about 17 degrees, direction `(0, 0.3, 1)` normalised), with
/// up = +y, at the distance where the box's bounding sphere just fits the vertical field of view
/// `fov_y` (degrees): `distance = radius / sin(fov_y / 2)`.
///
/// A box with zero or non-finite size is framed as if its radius were 1; a non-finite centre
/// is replaced by the origin.
pub fn frame_bounds(min: Vec3, max: Vec3, fov_y: f32) -> Camera {
    let (eye, look_at) = frame_box(min.as_dvec3(), max.as_dvec3(), fov_y);
    Camera {
        eye: eye.as_vec3(),
        look_at: look_at.as_vec3(),
        up: Vec3::Y,
        fov_y,
    }
}

/// A view of a scene's bounds for the automatic camera: from a side, from above or below, or
/// the default three-quarter view a little above the front.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum View {
    /// Looking down -z from +z.
    Front,
    /// Looking down +z from -z.
    Back,
    /// From -x.
    Left,
    /// From +x.
    Right,
    /// From +y, with -z up in the image.
    Top,
    /// From -y, with +z up in the image.
    Bottom,
    /// From (1, 1, 1), the isometric corner.
    Iso,
    /// From (0, 0.3, 1): the default for a file without a camera.
    #[default]
    Default,
}

impl View {
    /// The names the command line uses, in the order of the variants.
    pub const NAMES: [&'static str; 7] = ["front", "back", "left", "right", "top", "bottom", "iso"];

    /// The unit direction from the bounds' centre to the eye, and the camera's up vector.
    pub fn direction_and_up(self) -> (DVec3, Vec3) {
        match self {
            View::Front => (DVec3::Z, Vec3::Y),
            View::Back => (DVec3::NEG_Z, Vec3::Y),
            View::Left => (DVec3::NEG_X, Vec3::Y),
            View::Right => (DVec3::X, Vec3::Y),
            View::Top => (DVec3::Y, Vec3::NEG_Z),
            View::Bottom => (DVec3::NEG_Y, Vec3::Z),
            View::Iso => (DVec3::ONE.normalize(), Vec3::Y),
            View::Default => (DVec3::new(0.0, 0.3, 1.0).normalize(), Vec3::Y),
        }
    }
}

impl std::str::FromStr for View {
    type Err = String;

    /// Parses one of [`View::NAMES`]; anything else is an error listing them.
    fn from_str(text: &str) -> Result<Self, String> {
        let views = [
            View::Front,
            View::Back,
            View::Left,
            View::Right,
            View::Top,
            View::Bottom,
            View::Iso,
        ];
        View::NAMES
            .iter()
            .position(|&n| n == text)
            .map(|i| views[i])
            .ok_or_else(|| {
                format!(
                    "unknown view {text:?}: expected one of {}",
                    View::NAMES.join(", ")
                )
            })
    }
}

/// [`frame_bounds`] in f64: the eye and the point it looks at.
pub(crate) fn frame_box(min: DVec3, max: DVec3, fov_y: f32) -> (DVec3, DVec3) {
    frame_box_from(min, max, fov_y, View::Default.direction_and_up().0)
}

/// [`frame_box`] with the eye in direction `dir` (a unit vector) from the bounds' centre.
pub(crate) fn frame_box_from(min: DVec3, max: DVec3, fov_y: f32, dir: DVec3) -> (DVec3, DVec3) {
    let mut center = (min + max) * 0.5;
    if !center.is_finite() {
        center = DVec3::ZERO;
    }
    let mut radius = (max - min).length() * 0.5;
    if !(radius.is_finite() && radius > 0.0) {
        radius = 1.0;
    }
    let half = (f64::from(fov_y).to_radians() * 0.5).sin();
    let distance = if half > 0.0 && half.is_finite() {
        radius / half
    } else {
        radius * 3.0
    };
    (center + dir * distance, center)
}

/// A headlight for `camera`: a directional light (w = 0) shining from the eye's side, position
/// `normalize(eye - look_at)`, with the default light colours (diffuse and specular 1, ambient 0).
pub fn headlight(camera: &Camera) -> Light {
    let dir = (camera.eye - camera.look_at).normalize_or(Vec3::Z);
    Light {
        position: Vec4::new(dir.x, dir.y, dir.z, 0.0),
        ..Light::default()
    }
}

/// The world-space bounds of every object in the scene, or `None` when there are none.
pub fn scene_bounds(scene: &Scene) -> Option<(Vec3, Vec3)> {
    let mut min = Vec3::splat(f32::INFINITY);
    let mut max = Vec3::splat(f32::NEG_INFINITY);
    let mut any = false;
    for object in &scene.objects {
        match &object.shape {
            Shape::Mesh(mesh) => {
                for &p in &mesh.positions {
                    min = min.min(p);
                    max = max.max(p);
                    any = true;
                }
            }
            Shape::Instance(instance) => {
                if let Some((lo, hi)) = instance.bounds() {
                    min = min.min(lo);
                    max = max.max(hi);
                    any = true;
                }
            }
            Shape::Sphere(s) => {
                min = min.min(s.center - Vec3::splat(s.radius));
                max = max.max(s.center + Vec3::splat(s.radius));
                any = true;
            }
            Shape::Cone(c) => {
                // The box of the two end discs' bounding spheres: loose but sufficient for framing.
                for (p, r) in [(c.base, c.base_radius), (c.apex, c.apex_radius)] {
                    min = min.min(p - Vec3::splat(r));
                    max = max.max(p + Vec3::splat(r));
                }
                any = true;
            }
        }
    }
    any.then_some((min, max))
}
