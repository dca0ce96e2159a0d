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

/// [`frame_bounds`] in f64: the eye and the point it looks at.
pub(crate) fn frame_box(min: DVec3, max: DVec3, fov_y: f32) -> (DVec3, DVec3) {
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
    let dir = DVec3::new(0.0, 0.3, 1.0).normalize();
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
