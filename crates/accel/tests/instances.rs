//! Instances against the flattened scene: moved, rotated, scaled and mirrored copies of one
//! bottom level give the hits of the same copies transformed in f64 and built as one level,
//! and each copy stays watertight.

mod common;

use std::sync::Arc;

use common::{edges, icosphere, presets_and_layouts, Rng};
use glam::{Affine3A, DAffine3, DMat3, DQuat, DVec3, Vec3};
use whitted_accel::{Accel, AccelBuilder, AccelError, BuildOptions, Ray};

/// Copies of the unit icosphere: random rotations, scales from 0.2 to 5 (every third one
/// non-uniform, every seventh one mirrored), translations over a 60-unit cube.
fn placements(rng: &mut Rng, n: usize) -> Vec<DAffine3> {
    (0..n)
        .map(|i| {
            let axis = rng.unit().as_dvec3();
            let rotation = DQuat::from_axis_angle(axis, rng.f64() * std::f64::consts::TAU);
            let s = 0.2 + 4.8 * rng.f64();
            let mut scale = if i % 3 == 0 {
                DVec3::new(s, s * (0.5 + rng.f64()), s * (0.5 + rng.f64()))
            } else {
                DVec3::splat(s)
            };
            if i % 7 == 0 {
                scale.x = -scale.x;
            }
            let translation = rng.vec3(-30.0, 30.0).as_dvec3();
            DAffine3::from_mat3_translation(
                DMat3::from_quat(rotation) * DMat3::from_diagonal(scale),
                translation,
            )
        })
        .collect()
}

fn to_f32(m: &DAffine3) -> Affine3A {
    Affine3A::from_cols_array(&m.to_cols_array().map(|x| x as f32))
}

/// The two scenes: instances of one bottom level, and every copy's vertices transformed in
/// f64 from the f32 matrix (winding reversed under a mirror, as the loaders do).
fn scenes(
    mesh: &(Vec<Vec3>, Vec<[u32; 3]>),
    copies: &[DAffine3],
    options: &BuildOptions,
) -> (Accel, Accel) {
    let (p, i) = mesh;
    let mut bottom = AccelBuilder::new();
    bottom.add_triangles(p, i).unwrap();
    let bottom = Arc::new(bottom.build(options));
    let mut top = AccelBuilder::new();
    let mut flat = AccelBuilder::new();
    for copy in copies {
        let m = to_f32(copy);
        top.add_instance(&bottom, m).unwrap();
        let exact = DAffine3::from_cols_array(&m.to_cols_array().map(f64::from));
        let moved: Vec<Vec3> = p
            .iter()
            .map(|v| exact.transform_point3(v.as_dvec3()).as_vec3())
            .collect();
        let mirrored = exact.matrix3.determinant() < 0.0;
        let wound: Vec<[u32; 3]> = i
            .iter()
            .map(|&[a, b, c]| if mirrored { [a, c, b] } else { [a, b, c] })
            .collect();
        flat.add_triangles(&moved, &wound).unwrap();
    }
    (top.build(options), flat.build(options))
}

/// Whether barycentrics `(u, v)` lie within `margin` of an edge of their triangle.
fn near_edge(u: f32, v: f32, margin: f32) -> bool {
    u < margin || v < margin || 1.0 - u - v < margin
}

#[test]
fn instances_hit_what_the_flattened_copies_hit() {
    let mesh = icosphere(3);
    let mut rng = Rng::new(19);
    let copies = placements(&mut rng, 60);
    for (preset, layout) in presets_and_layouts() {
        let options = BuildOptions { preset, layout };
        let (top, flat) = scenes(&mesh, &copies, &options);
        assert_eq!(top.instance_count(), copies.len());
        assert_eq!(top.bottom_levels().len(), 1);
        let (mut hits, mut edge_cases, mut worst) = (0, 0, 0f32);
        let (mut crossings, mut crossing_cases) = (0, 0);
        for _ in 0..20_000 {
            let origin = rng.vec3(-45.0, 45.0);
            let target = rng.vec3(-30.0, 30.0);
            let ray = Ray::new(origin, target - origin, 0.0, f32::INFINITY);
            let (a, b) = (top.closest_hit(&ray), flat.closest_hit(&ray));
            assert_eq!(top.occluded(&ray), a.is_some(), "{ray:?}");
            assert_eq!(flat.occluded(&ray), b.is_some());
            // Every surface along the ray: the same triangles through the instances as
            // through the copies, but where the ray grazes an edge.
            let crossed = |accel: &whitted_accel::Accel| {
                let mut ids = Vec::new();
                accel.each_hit(&ray, |h| {
                    ids.push((h.geom, h.prim));
                    false
                });
                ids.sort_by_key(|&(g, p)| (g.0, p));
                ids.dedup();
                ids
            };
            let (through_top, through_flat) = (crossed(&top), crossed(&flat));
            crossings += through_top.len();
            if through_top != through_flat {
                crossing_cases += 1;
            }
            match (a, b) {
                (None, None) => {}
                (Some(a), Some(b)) if a.geom == b.geom && a.prim == b.prim => {
                    hits += 1;
                    assert!(a.ng.dot(b.ng) > 1.0 - 1e-5, "ng {} vs {}", a.ng, b.ng);
                    // Both points are within rounding of the same plane; along the ray they
                    // part by that distance over the cosine of incidence. The instance's
                    // rounding is that of the ray's origin taken into object space and back:
                    // a few gamma(3) of the origin's magnitude (times the transform's
                    // condition number, at most 3 here).
                    let (pa, pb) = (ray.at(a.t), ray.at(b.t));
                    let cos = b.ng.dot(ray.dir.normalize()).abs();
                    let scale = origin.abs().max_element().max(pb.abs().max_element());
                    let apart = (pa - pb).length() * cos / scale;
                    worst = worst.max(apart);
                    assert!(apart <= 4e-6, "{pa} vs {pb}, cos {cos}");
                }
                // A different triangle (or a miss) only where the ray passes within rounding
                // of an edge: each side's hit must then sit on an edge of its triangle.
                (a, b) => {
                    edge_cases += 1;
                    for h in [a, b].into_iter().flatten() {
                        let (u, v) = (h.u, h.v);
                        assert!(near_edge(u, v, 1e-4), "{ray:?}: {a:?} vs {b:?}");
                    }
                }
            }
        }
        eprintln!("{preset:?} {layout:?}: {hits} hits, {edge_cases} edge cases, worst {worst:e}");
        assert!(hits > 5_000, "only {hits} hits");
        assert!(
            edge_cases * 1000 < hits,
            "{edge_cases} edge cases in {hits}"
        );
        // Each sphere a ray enters it also leaves: twice the closest hits, and more.
        assert!(crossings > 2 * hits, "{crossings} crossings, {hits} hits");
        assert!(
            crossing_cases * 500 < crossings,
            "{crossing_cases} rays crossed other triangles through the instances"
        );
    }
}

/// Rays from outside each copy aimed at every vertex and edge point of the copy (in world
/// space, through the f64 transform) never slip between two triangles.
#[test]
fn every_instance_is_watertight() {
    let mesh = icosphere(2);
    let mut rng = Rng::new(20);
    let copies = placements(&mut rng, 12);
    let (p, i) = &mesh;
    for (preset, layout) in presets_and_layouts() {
        let (top, _) = scenes(&mesh, &copies, &BuildOptions { preset, layout });
        let mut misses = 0;
        let mut rays = 0;
        for copy in &copies {
            let exact = DAffine3::from_cols_array(&to_f32(copy).to_cols_array().map(f64::from));
            let centre = exact.translation;
            let mut targets: Vec<DVec3> = p.iter().map(|v| v.as_dvec3()).collect();
            for (a, b) in edges(i) {
                let (a, b) = (p[a as usize].as_dvec3(), p[b as usize].as_dvec3());
                targets.push((a + b) * 0.5);
                targets.push(a + (b - a) * rng.f64());
            }
            for t in targets {
                let world = exact.transform_point3(t);
                // From 20 radii out along the target's direction from the centre.
                let origin = centre + (world - centre) * 20.0;
                let ray = Ray::new(
                    origin.as_vec3(),
                    (world - origin).as_vec3(),
                    0.0,
                    f32::INFINITY,
                );
                rays += 1;
                if !top.occluded(&ray) || top.closest_hit(&ray).is_none() {
                    misses += 1;
                }
            }
        }
        assert!(rays > 2000);
        assert_eq!(
            misses, 0,
            "{misses} of {rays} rays slipped through ({preset:?}, {layout:?})"
        );
    }
}

#[test]
fn instances_mix_with_one_level_geometry_and_keep_their_ids() {
    let (p, i) = icosphere(1);
    let mut bottom = AccelBuilder::new();
    bottom.add_triangles(&p, &i).unwrap();
    let bottom = Arc::new(bottom.build(&BuildOptions::default()));
    let mut b = AccelBuilder::new();
    let ball = b.add_sphere(Vec3::new(0.0, 0.0, -10.0), 1.0).unwrap();
    let left = b
        .add_instance(
            &bottom,
            Affine3A::from_translation(Vec3::new(-3.0, 0.0, 0.0)),
        )
        .unwrap();
    let tri = b
        .add_triangles(
            &[
                Vec3::new(9.0, -1.0, 5.0),
                Vec3::new(11.0, -1.0, 5.0),
                Vec3::new(10.0, 1.0, 5.0),
            ],
            &[[0, 1, 2]],
        )
        .unwrap();
    let right = b
        .add_instance(
            &bottom,
            Affine3A::from_scale_rotation_translation(
                Vec3::splat(2.0),
                glam::Quat::from_rotation_y(0.5),
                Vec3::new(4.0, 0.0, 0.0),
            ),
        )
        .unwrap();
    assert_eq!([ball.0, left.0, tri.0, right.0], [0, 1, 2, 3]);
    let a = b.build(&BuildOptions::default());
    let down = |x: f32| Ray::new(Vec3::new(x, 0.0, 20.0), -Vec3::Z, 0.0, f32::INFINITY);
    assert_eq!(a.closest_hit(&down(-3.0)).unwrap().geom, left);
    let h = a.closest_hit(&down(4.0)).unwrap();
    assert_eq!(h.geom, right);
    // The scaled unit sphere's front is 2 from its centre, less the icosphere's sag.
    assert!((18.0..18.2).contains(&h.t), "t {}", h.t);
    assert!(h.ng.z > 0.9 && (h.ng.length() - 1.0).abs() < 1e-6);
    assert_eq!(a.closest_hit(&down(0.0)).unwrap().geom, ball);
    assert_eq!(a.closest_hit(&down(10.0)).unwrap().geom, tri);
    // The instance's t is the world ray's: bounded by tmax like any other hit.
    assert!(!a.occluded(&Ray::new(Vec3::new(4.0, 0.0, 20.0), -Vec3::Z, 0.0, 17.5)));
    assert_eq!(a.stats().instances, 2);
}

#[test]
fn bad_instances_are_refused_and_add_nothing() {
    let (p, i) = icosphere(0);
    let mut bottom = AccelBuilder::new();
    bottom.add_triangles(&p, &i).unwrap();
    let bottom = Arc::new(bottom.build(&BuildOptions::default()));
    let mut b = AccelBuilder::new();
    let flat = Affine3A::from_scale(Vec3::new(1.0, 0.0, 1.0));
    assert!(matches!(
        b.add_instance(&bottom, flat),
        Err(AccelError::InvalidTransform { .. })
    ));
    let nan = Affine3A::from_translation(Vec3::new(f32::NAN, 0.0, 0.0));
    assert!(b.add_instance(&bottom, nan).is_err());
    // The determinant underflows: the inverse would not be finite.
    let tiny = Affine3A::from_scale(Vec3::splat(1e-20));
    assert!(b.add_instance(&bottom, tiny).is_err());
    let id = b.add_instance(&bottom, Affine3A::IDENTITY).unwrap();
    assert_eq!(id.0, 0, "a refused instance took an id");
    let top = Arc::new(b.build(&BuildOptions::default()));
    let mut c = AccelBuilder::new();
    assert_eq!(
        c.add_instance(&top, Affine3A::IDENTITY),
        Err(AccelError::NestedInstance)
    );
    // An empty bottom level: an instance that is never hit.
    let empty = Arc::new(AccelBuilder::new().build(&BuildOptions::default()));
    c.add_instance(&empty, Affine3A::IDENTITY).unwrap();
    let a = c.build(&BuildOptions::default());
    assert!(a
        .closest_hit(&Ray::new(Vec3::Z * 5.0, -Vec3::Z, 0.0, f32::INFINITY))
        .is_none());
}

/// A group (the still part of an animated scene, built once) with its objects' ids kept by
/// skipped ids on both levels gives the one-level build's hits: rays enter it untouched, so
/// every triangle is tested with the same ray and the same `t` comes out, bit for bit.
#[test]
fn a_group_with_skipped_ids_hits_what_one_level_hits() {
    let (p, i) = icosphere(2);
    let mut rng = Rng::new(23);
    let copies = placements(&mut rng, 24);
    let baked: Vec<Vec<Vec3>> = copies
        .iter()
        .map(|m| {
            let m = to_f32(m);
            p.iter().map(|&v| m.transform_point3(v)).collect()
        })
        .collect();
    // Every third object "moves": it sits in the top level; the rest in the group.
    let moving = |k: usize| k.is_multiple_of(3);
    for (preset, layout) in presets_and_layouts() {
        let options = BuildOptions { preset, layout };
        let mut flat = AccelBuilder::new();
        let mut still = AccelBuilder::new();
        let mut top = AccelBuilder::new();
        for (k, points) in baked.iter().enumerate() {
            flat.add_triangles(points, &i).unwrap();
            let (here, there) = if moving(k) {
                (&mut top, &mut still)
            } else {
                (&mut still, &mut top)
            };
            assert_eq!(here.add_triangles(points, &i).unwrap().0 as usize, k);
            assert_eq!(there.skip_geom().unwrap().0 as usize, k);
        }
        let ball = Vec3::new(0.0, 0.0, 0.0);
        let id = flat.add_sphere(ball, 3.0).unwrap();
        assert_eq!(still.add_sphere(ball, 3.0).unwrap(), id);
        top.skip_geom().unwrap();
        top.add_group(&Arc::new(still.build(&options))).unwrap();
        let (flat, top) = (flat.build(&options), top.build(&options));
        assert_eq!(top.instance_count(), 1);
        let (mut hits, mut ties) = (0, 0);
        for _ in 0..20_000 {
            let origin = rng.vec3(-45.0, 45.0);
            let target = rng.vec3(-30.0, 30.0);
            let ray = Ray::new(origin, target - origin, 0.0, f32::INFINITY);
            let (a, b) = (top.closest_hit(&ray), flat.closest_hit(&ray));
            assert_eq!(top.occluded(&ray), b.is_some(), "{ray:?}");
            match (a, b) {
                (None, None) => {}
                (Some(a), Some(b)) => {
                    assert_eq!(a.t.to_bits(), b.t.to_bits(), "{ray:?}: {a:?} vs {b:?}");
                    if (a.geom, a.prim) == (b.geom, b.prim) {
                        hits += 1;
                        assert_eq!(a, b);
                    } else {
                        // Two primitives at the very same t: a ray through a shared edge,
                        // whose winner depends on the order the trees visit them.
                        ties += 1;
                        assert!(near_edge(a.u, a.v, 1e-4) && near_edge(b.u, b.v, 1e-4));
                    }
                }
                (a, b) => panic!("{ray:?}: group {a:?}, one level {b:?}"),
            }
        }
        assert!(
            hits > 2_000 && ties * 1000 < hits,
            "{hits} hits, {ties} ties"
        );
    }
}
