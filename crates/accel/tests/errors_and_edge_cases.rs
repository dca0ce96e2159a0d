//! Input validation, degenerate triangles, empty accels, presets and stats.

mod common;

use glam::Vec3;
use whitted_accel::{AccelBuilder, AccelError, BuildOptions, BuildPreset, GeomId, Ray};

#[test]
fn degenerate_triangles_are_skipped() {
    let mut b = AccelBuilder::new();
    let p = [Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::X * 2.0];
    // Triangle 0: collinear; 1: repeated vertex; 2: real.
    let g = b
        .add_triangles(&p, &[[0, 1, 3], [1, 1, 2], [0, 1, 2]])
        .unwrap();
    let accel = b.build(&BuildOptions::default());
    assert_eq!(accel.primitive_count(), 1);
    // Along the degenerate segment (in its line): nothing but triangle 2 can be hit.
    let h = accel
        .closest_hit(&Ray::new(
            Vec3::new(0.2, 0.2, 1.0),
            -Vec3::Z,
            0.0,
            f32::INFINITY,
        ))
        .unwrap();
    assert_eq!((h.geom, h.prim, h.t), (g, 2, 1.0));
    assert!(accel
        .closest_hit(&Ray::new(
            Vec3::new(-1.0, 0.0, 0.0),
            Vec3::X,
            0.0,
            f32::INFINITY
        ))
        .is_none_or(|h| h.prim == 2));
}

#[test]
fn invalid_input_is_rejected_and_adds_nothing() {
    let mut b = AccelBuilder::new();
    let e = b
        .add_triangles(
            &[Vec3::ZERO, Vec3::new(f32::NAN, 0.0, 0.0), Vec3::Y],
            &[[0, 1, 2]],
        )
        .unwrap_err();
    assert!(
        matches!(e, AccelError::NonFiniteVertex { vertex: 1, .. }),
        "{e}"
    );
    let p: Vec<Vec3> = (0..30)
        .map(|i| Vec3::new(i as f32, (i * i) as f32, 0.0))
        .collect();
    let mut idx = vec![[0u32, 1, 2]; 13];
    idx[12] = [1, 40, 2];
    let e = b.add_triangles(&p, &idx).unwrap_err();
    assert_eq!(
        e.to_string(),
        "triangle 12 has vertex index 40 but the mesh has 30 vertices"
    );
    // The checks run on every worker and still name the first offender.
    let mut idx = vec![[0u32, 1, 2]; 300_000];
    idx[290_000] = [99, 1, 2];
    idx[170_000] = [1, 2, 31];
    let e = b.add_triangles(&p, &idx).unwrap_err();
    assert_eq!(
        e.to_string(),
        "triangle 170000 has vertex index 31 but the mesh has 30 vertices"
    );
    let mut many = vec![Vec3::ZERO; 400_000];
    many[350_000].y = f32::INFINITY;
    many[123_457].x = f32::NAN;
    let e = b.add_triangles(&many, &[[0, 1, 2]]).unwrap_err();
    assert!(
        matches!(
            e,
            AccelError::NonFiniteVertex {
                vertex: 123_457,
                ..
            }
        ),
        "{e}"
    );
    for r in [0.0, -1.0, f32::NAN, f32::INFINITY] {
        assert!(matches!(
            b.add_sphere(Vec3::ZERO, r),
            Err(AccelError::InvalidRadius { .. })
        ));
    }
    assert!(matches!(
        b.add_sphere(Vec3::splat(f32::INFINITY), 1.0),
        Err(AccelError::NonFiniteCenter { .. })
    ));
    // Failed calls consumed no id.
    assert_eq!(b.add_sphere(Vec3::ZERO, 1.0).unwrap(), GeomId(0));
    assert_eq!(b.build(&BuildOptions::default()).primitive_count(), 1);
}

#[test]
fn empty_accel_misses_everything() {
    let accel = AccelBuilder::new().build(&BuildOptions::default());
    assert_eq!(accel.primitive_count(), 0);
    assert_eq!(accel.bounds(), None);
    assert_eq!(accel.stats().nodes, 0);
    let mut rng = common::Rng::new(1);
    for _ in 0..100 {
        let ray = Ray::new(rng.vec3(-1.0, 1.0), rng.unit(), 0.0, f32::INFINITY);
        assert!(accel.closest_hit(&ray).is_none());
        assert!(!accel.occluded(&ray));
    }
    // Degenerate-only mesh: also empty.
    let mut b = AccelBuilder::new();
    b.add_triangles(&[Vec3::ZERO, Vec3::X, Vec3::X], &[[0, 1, 2]])
        .unwrap();
    assert_eq!(b.build(&BuildOptions::default()).bounds(), None);
}

#[test]
fn geom_ids_bounds_stats_and_presets() {
    let mut b = AccelBuilder::new();
    assert_eq!(
        b.add_sphere(Vec3::new(5.0, 0.0, 0.0), 1.0).unwrap(),
        GeomId(0)
    );
    let (p, i) = common::box_mesh(Vec3::splat(-1.0), Vec3::splat(1.0));
    assert_eq!(b.add_triangles(&p, &i).unwrap(), GeomId(1));
    let accel = b.build(&BuildOptions::default());
    let (lo, hi) = accel.bounds().unwrap();
    // The sphere's box is padded by a few ulps.
    assert!(
        lo.x == -1.0 && lo.y <= -1.0 && lo.y > -1.001 && lo.z <= -1.0 && lo.z > -1.001,
        "{lo}"
    );
    assert!(hi.x >= 6.0 && hi.x < 6.001 && hi.y >= 1.0 && hi.y < 1.001);
    let s = accel.stats();
    assert_eq!(s.primitives, 13);
    assert!(s.nodes >= 1 && s.bytes > 0 && s.sah_cost > 0.0);
    for p in BuildPreset::ALL {
        assert_eq!(p.name().parse::<BuildPreset>().unwrap(), p);
    }
    assert_eq!(BuildPreset::default(), BuildPreset::MediumBuild);
    let e = "quick".parse::<BuildPreset>().unwrap_err().to_string();
    assert!(
        e.contains("\"quick\"") && e.contains("fastest, very_fast, fast, medium, slow, very_slow"),
        "{e}"
    );
}

#[test]
fn invalid_rays_miss() {
    let mut b = AccelBuilder::new();
    b.add_sphere(Vec3::ZERO, 1.0).unwrap();
    let accel = b.build(&BuildOptions::default());
    for ray in [
        Ray::new(Vec3::Z * 5.0, Vec3::ZERO, 0.0, f32::INFINITY),
        Ray::new(Vec3::Z * 5.0, -Vec3::Z, 10.0, 1.0),
        Ray::new(Vec3::Z * 5.0, Vec3::splat(f32::NAN), 0.0, f32::INFINITY),
    ] {
        assert!(accel.closest_hit(&ray).is_none());
        assert!(!accel.occluded(&ray));
    }
}
