//! Primary rays of the `gluLookAt` + `gluPerspective` pinhole camera.

use glam::{DVec3, Vec3};
use whitted_accel::Ray;
use whitted_scene::Camera;

/// Generates eye rays through image-plane positions.
///
/// The projection is exactly OpenGL's `gluLookAt(eye, look_at, up)` followed by
/// `gluPerspective(fov_y, width / height, ..)`: with `f = normalize(look_at - eye)`,
/// `s = normalize(f x up)`, `u = s x f`, `t = tan(fov_y / 2)` and `a = width / height`, the
/// position `(x, y)` (pixels from the top-left corner, x right, y down) has
/// `ndc = (2x / width - 1, 1 - 2y / height)` and the ray direction is
/// `f + ndc.x * t * a * s + ndc.y * t * u`: the offset from the eye to the point the position
/// projects from on the image plane at unit distance in front of the eye. It is deliberately
/// not normalised (the BVH takes any direction, and hit distances are then in units of it),
/// which saves a square root and a division per eye ray: only hits need the length. The pixel centre `(i + 0.5, j + 0.5)`
/// therefore maps to the point OpenGL's rasterizer samples for pixel `(i, j)` (with window
/// row `height - 1 - j`, since GL counts rows from the bottom).
///
/// Everything is computed in `f64` and rounded to `f32` once, at the end.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraRays {
    eye: DVec3,
    forward: DVec3,
    /// `s * tan_half * aspect`.
    right: DVec3,
    /// `u * tan_half`.
    up: DVec3,
    /// `2 / width`.
    two_over_width: f64,
    /// `2 / height`.
    two_over_height: f64,
}

impl CameraRays {
    /// The ray generator of `camera` for a `width` x `height` image.
    ///
    /// The camera must be valid (as the scene loader guarantees: `eye != look_at`, `up` not
    /// parallel to the view direction, `fov_y` in (0, 180) degrees) and both sides at least 1.
    pub fn new(camera: &Camera, width: u32, height: u32) -> CameraRays {
        debug_assert!(width > 0 && height > 0, "empty image {width}x{height}");
        let eye = camera.eye.as_dvec3();
        let forward = (camera.look_at.as_dvec3() - eye).normalize();
        let s = forward.cross(camera.up.as_dvec3()).normalize();
        let u = s.cross(forward);
        let tan_half = (f64::from(camera.fov_y).to_radians() * 0.5).tan();
        let (width, height) = (f64::from(width), f64::from(height));
        let aspect = width / height;
        CameraRays {
            eye,
            forward,
            right: s * (tan_half * aspect),
            up: u * tan_half,
            two_over_width: 2.0 / width,
            two_over_height: 2.0 / height,
        }
    }

    /// The eye position, every ray's origin.
    pub fn eye(&self) -> Vec3 {
        self.eye.as_vec3()
    }

    /// The ray through image-plane position `(x, y)`, in pixels from the top-left corner
    /// (x right, y down; pixel `(i, j)`'s centre is `(i + 0.5, j + 0.5)`). Its direction's
    /// component along the view axis is 1 (it is not unit length, see the type's doc),
    /// `tmin` is 0 and `tmax` infinite.
    #[inline]
    pub fn ray(&self, x: f32, y: f32) -> Ray {
        self.ray_from(self.column(x), self.row(y))
    }

    /// The part of [`CameraRays::ray`]'s direction that depends on `x` alone,
    /// `forward + ndc.x * t * a * s`, in f64: the same for every row, so a renderer can make
    /// it once per image column.
    #[inline]
    pub fn column(&self, x: f32) -> DVec3 {
        // Reciprocals made once: two f64 divisions per ray were a large part of its cost
        // (`docs/performance.md`).
        let ndc_x = f64::from(x) * self.two_over_width - 1.0;
        self.forward + ndc_x * self.right
    }

    /// The part of [`CameraRays::ray`]'s direction that depends on `y` alone,
    /// `ndc.y * t * u`, in f64.
    #[inline]
    pub fn row(&self, y: f32) -> DVec3 {
        let ndc_y = 1.0 - f64::from(y) * self.two_over_height;
        ndc_y * self.up
    }

    /// The ray whose direction is `column + row` ([`CameraRays::column`] of its `x`,
    /// [`CameraRays::row`] of its `y`), rounded to f32 once: bit for bit
    /// [`CameraRays::ray`]`(x, y)`, whose sum it is in the same order.
    #[inline]
    pub fn ray_from(&self, column: DVec3, row: DVec3) -> Ray {
        Ray::new(
            self.eye.as_vec3(),
            (column + row).as_vec3(),
            0.0,
            f32::INFINITY,
        )
    }
}
