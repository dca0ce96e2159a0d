//! Axis-parallel rays (including -0.0 components) against a box mesh and a sphere; the
//! expected distances are closed forms.

mod common;

use glam::Vec3;
use whitted_accel::{AccelBuilder, BuildOptions, GeomId, Ray};

const INF: f32 = f32::INFINITY;

/// Six axis directions, each also with the other components written as -0.0.
fn directions() -> Vec<Vec3> {
    let mut v = Vec::new();
    for axis in 0..3 {
        for s in [1.0f32, -1.0] {
            let mut a = [0.0f32; 3];
            a[axis] = s;
            v.push(Vec3::from(a));
            let mut b = [-0.0f32; 3];
            b[axis] = s;
            v.push(Vec3::from(b));
        }
    }
    v
}

#[test]
fn axis_rays_hit_box_and_sphere_at_closed_form_t() {
    for (preset, layout) in common::presets_and_layouts() {
        let mut b = AccelBuilder::new();
        let (p, i) = common::box_mesh(Vec3::splat(-1.0), Vec3::splat(1.0));
        let cube = b.add_triangles(&p, &i).unwrap();
        let ball_c = Vec3::new(10.0, 10.0, 10.0);
        let ball = b.add_sphere(ball_c, 2.0).unwrap();
        let accel = b.build(&BuildOptions { preset, layout });
        let mut checked = 0;
        for d in directions() {
            // Offsets inside the face, on the face's edges (the ray runs in the plane of a
            // neighbouring face) and at a corner.
            for (ou, ov) in [
                (0.0, 0.0),
                (0.3, -0.7),
                (1.0, 0.25),
                (-1.0, -1.0),
                (1.0, 1.0),
            ] {
                let axis = d.abs().max_position();
                let (ua, va) = ((axis + 1) % 3, (axis + 2) % 3);
                let mut o = [0.0f32; 3];
                o[axis] = -5.0 * d[axis];
                o[ua] = ou;
                o[va] = ov;
                let o = Vec3::from(o);
                // The ray enters at the face at distance 4.
                let ray = Ray {
                    origin: o,
                    dir: d,
                    tmin: 0.0,
                    tmax: INF,
                    spawned: false,
                };
                let hit = accel
                    .closest_hit(&ray)
                    .unwrap_or_else(|| panic!("{preset:?} miss o={o} d={d:?}"));
                assert_eq!(hit.t, 4.0, "o={o} d={d:?}");
                assert_eq!(hit.geom, cube);
                assert!(accel.occluded(&ray));
                assert!(accel.occluded(&Ray::new(o, d, 0.0, 4.0)));
                assert!(!accel.occluded(&Ray::new(o, d, 0.0, 3.999)));
                // From inside the box: exit at distance 1 (through the opposite face).
                let inner = Ray::new(Vec3::new(0.0, 0.0, 0.0), d, 0.0, INF);
                assert_eq!(accel.closest_hit(&inner).unwrap().t, 1.0);
                checked += 1;
            }
            // Sphere: through the centre from 7 away, t = 7 - 2 = 5; off-centre by 1.2,
            // t = 7 - sqrt(4 - 1.44) = 7 - 1.6.
            let axis = d.abs().max_position();
            let mut o = ball_c.to_array();
            o[axis] -= 7.0 * d[axis];
            let ray = Ray {
                origin: Vec3::from(o),
                dir: d,
                tmin: 0.0,
                tmax: INF,
                spawned: false,
            };
            let hit = accel.closest_hit(&ray).unwrap();
            assert_eq!((hit.t, hit.geom, hit.prim), (5.0, ball, 0));
            assert!(
                (hit.ng + d).length() < 1e-6,
                "sphere normal {} for dir {d:?}",
                hit.ng
            );
            assert!(accel.occluded(&ray));
            o[(axis + 1) % 3] += 1.2;
            let ray = Ray {
                origin: Vec3::from(o),
                dir: d,
                tmin: 0.0,
                tmax: INF,
                spawned: false,
            };
            let hit = accel.closest_hit(&ray).unwrap();
            assert!((hit.t - 5.4).abs() < 1e-5, "t={}", hit.t);
            assert!(accel.occluded(&ray));
        }
        assert_eq!(checked, 60);
        let _ = GeomId(0);
    }
}

#[test]
fn box_hit_reports_unit_normal_and_barycentrics() {
    let mut b = AccelBuilder::new();
    let (p, i) = common::box_mesh(Vec3::splat(-1.0), Vec3::splat(1.0));
    b.add_triangles(&p, &i).unwrap();
    let accel = b.build(&BuildOptions::default());
    let mut rng = common::Rng::new(7);
    for _ in 0..1000 {
        let d = rng.unit();
        let ray = Ray::new(Vec3::ZERO, d, 0.0, INF);
        let h = accel.closest_hit(&ray).unwrap();
        let tri = i[h.prim as usize].map(|k| p[k as usize]);
        let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalize();
        assert!((h.ng - n).length() < 1e-6);
        assert!((h.ng.length() - 1.0).abs() < 1e-6);
        // Outward winding: from inside, the normal faces along the ray.
        assert!(h.ng.dot(d) > 0.0);
        let from_bary = tri[0] * (1.0 - h.u - h.v) + tri[1] * h.u + tri[2] * h.v;
        assert!(
            (from_bary - ray.at(h.t)).length() < 1e-5,
            "{from_bary} vs {}",
            ray.at(h.t)
        );
        // Closed form: the exit distance of the unit-half-size cube.
        let t_ref = 1.0 / d.abs().max_element() as f64;
        assert!(((h.t as f64) - t_ref).abs() <= 1e-6 * t_ref);
    }
}
