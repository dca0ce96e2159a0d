//! Camera rays against a hand-built OpenGL projection (gluLookAt + gluPerspective in f64).

use glam::{DMat4, DVec3, DVec4, Vec3};
use whitted_render::CameraRays;
use whitted_scene::Camera;

/// OpenGL's `gluPerspective(fov_y, aspect, near, far) * gluLookAt(eye, center, up)`, written
/// out from the GLU man pages (column-major glam matrices built from their rows).
fn gl_projection_view(cam: &Camera, width: u32, height: u32) -> DMat4 {
    let eye = cam.eye.as_dvec3();
    let f = (cam.look_at.as_dvec3() - eye).normalize();
    let up = cam.up.as_dvec3();
    let s = f.cross(up).normalize();
    let u = s.cross(f);
    let view = DMat4::from_cols(
        DVec4::new(s.x, u.x, -f.x, 0.0),
        DVec4::new(s.y, u.y, -f.y, 0.0),
        DVec4::new(s.z, u.z, -f.z, 0.0),
        DVec4::new(-s.dot(eye), -u.dot(eye), f.dot(eye), 1.0),
    );
    let aspect = f64::from(width) / f64::from(height);
    let cot = 1.0 / (f64::from(cam.fov_y).to_radians() / 2.0).tan();
    let (near, far) = (0.1, 100.0);
    let proj = DMat4::from_cols(
        DVec4::new(cot / aspect, 0.0, 0.0, 0.0),
        DVec4::new(0.0, cot, 0.0, 0.0),
        DVec4::new(0.0, 0.0, (far + near) / (near - far), -1.0),
        DVec4::new(0.0, 0.0, 2.0 * far * near / (near - far), 0.0),
    );
    proj * view
}

/// Window coordinates (x right, y DOWN from the top) where GL puts world point `p`.
fn gl_window(m: &DMat4, p: DVec3, width: u32, height: u32) -> (f64, f64) {
    let clip = *m * p.extend(1.0);
    let ndc = clip.truncate() / clip.w;
    let wx = (ndc.x + 1.0) / 2.0 * f64::from(width);
    let wy_gl = (ndc.y + 1.0) / 2.0 * f64::from(height); // GL: from the bottom
    (wx, f64::from(height) - wy_gl)
}

fn cameras() -> Vec<Camera> {
    vec![
        Camera {
            eye: Vec3::new(0.0, 0.0, 5.0),
            look_at: Vec3::ZERO,
            up: Vec3::Y,
            fov_y: 45.0,
        },
        Camera {
            eye: Vec3::new(1.0, 2.0, 3.0),
            look_at: Vec3::new(-2.0, 0.5, -4.0),
            up: Vec3::new(0.3, 1.0, 0.1), // neither unit nor orthogonal
            fov_y: 37.0,
        },
        Camera {
            eye: Vec3::new(-10.0, 4.0, 0.5),
            look_at: Vec3::new(0.0, 0.0, 0.0),
            up: Vec3::Z,
            fov_y: 100.0,
        },
    ]
}

#[test]
fn centre_pixel_points_at_look_at() {
    for cam in cameras() {
        let (w, h) = (101, 51);
        let rays = CameraRays::new(&cam, w, h);
        let r = rays.ray(50.5, 25.5);
        let want = (cam.look_at.as_dvec3() - cam.eye.as_dvec3()).normalize();
        let angle = r.dir.as_dvec3().angle_between(want);
        assert!(angle < 1e-6, "{cam:?}: {angle} rad off");
        assert_eq!(r.origin, cam.eye);
        assert_eq!(rays.eye(), cam.eye);
    }
}

#[test]
fn pixel_centres_match_gl_projection() {
    for cam in cameras() {
        for (w, h) in [(64u32, 48u32), (101, 51), (30, 200), (1, 1)] {
            let rays = CameraRays::new(&cam, w, h);
            let m = gl_projection_view(&cam, w, h);
            let pixels = [
                (0, 0),
                (w - 1, 0),
                (0, h - 1),
                (w - 1, h - 1),
                (w / 3, h / 2),
            ];
            for (i, j) in pixels {
                let (x, y) = (i as f32 + 0.5, j as f32 + 0.5);
                let r = rays.ray(x, y);
                // Not unit length: the view-axis component is 1 (the image plane at unit
                // distance), so origin + dir is the point that projects to (x, y).
                let forward = (cam.look_at.as_dvec3() - cam.eye.as_dvec3()).normalize();
                assert!((r.dir.as_dvec3().dot(forward) - 1.0).abs() < 1e-6);
                assert_eq!((r.tmin, r.tmax), (0.0, f32::INFINITY));
                let p = r.origin.as_dvec3() + r.dir.as_dvec3();
                let (wx, wy) = gl_window(&m, p, w, h);
                assert!(
                    (wx - f64::from(x)).abs() < 1e-4 && (wy - f64::from(y)).abs() < 1e-4,
                    "{cam:?} {w}x{h} pixel ({i},{j}): GL window ({wx}, {wy}), want ({x}, {y})"
                );
            }
        }
    }
}

#[test]
fn image_edges_span_fov_and_aspect() {
    let cam = Camera {
        eye: Vec3::ZERO,
        look_at: Vec3::new(0.0, 0.0, -1.0),
        up: Vec3::Y,
        fov_y: 90.0,
    };
    let (w, h) = (200, 100);
    let rays = CameraRays::new(&cam, w, h);
    let fwd = DVec3::new(0.0, 0.0, -1.0);
    // Top edge, centre column: half the vertical fov.
    let top = rays.ray(100.0, 0.0).dir.as_dvec3();
    assert!((top.angle_between(fwd).to_degrees() - 45.0).abs() < 1e-4);
    assert!(top.y > 0.0, "y down in the image is -up in the world");
    // Right edge, centre row: atan(tan(45 deg) * aspect 2).
    let right = rays.ray(200.0, 50.0).dir.as_dvec3();
    assert!((right.angle_between(fwd) - 2f64.atan()).abs() < 1e-6);
    assert!(right.x > 0.0, "x right in the image is s = f x up");
    // Exact direction of the top-left corner: (-2, 1, -1), the image-plane point at unit
    // distance.
    let corner = rays.ray(0.0, 0.0).dir.as_dvec3();
    assert!((corner - DVec3::new(-2.0, 1.0, -1.0)).length() < 1e-7);
}
