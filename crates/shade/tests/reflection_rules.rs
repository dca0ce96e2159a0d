//! One test per rule of the reflection model, each against a value computed by hand from the
//! OpenGL 2.1 lighting equation (section 2.14.1), written out in the test.

use glam::{Vec3, Vec4};
use whitted_scene::{Light, Material, SpecularModel};
use whitted_shade::light::PreparedLight;
use whitted_shade::reflection::{clamp_color, evaluate, specular_power, ModelParams};

const TOL: f32 = 1e-6;

fn params(global: f32, specular: SpecularModel) -> ModelParams {
    ModelParams {
        global_ambient: Vec3::splat(global),
        specular,
    }
}

fn black() -> Material {
    Material {
        ambient: Vec3::ZERO,
        diffuse: Vec3::ZERO,
        specular: Vec3::ZERO,
        ..Material::default()
    }
}

fn directional(toward: Vec3) -> Light {
    Light {
        position: toward.extend(0.0),
        ..Light::default()
    }
}

fn eval(
    material: &Material,
    lights: &[Light],
    params: &ModelParams,
    normal: Vec3,
    view: Vec3,
) -> Vec3 {
    eval_at(Vec3::ZERO, material, lights, params, normal, view)
}

fn eval_at(
    point: Vec3,
    material: &Material,
    lights: &[Light],
    params: &ModelParams,
    normal: Vec3,
    view: Vec3,
) -> Vec3 {
    let prepared: Vec<PreparedLight> = lights.iter().map(PreparedLight::new).collect();
    evaluate(
        point,
        normal,
        view,
        &material.front_face(),
        &prepared,
        params,
        |_, _| Vec3::ONE,
    )
}

fn assert_close(got: Vec3, want: Vec3) {
    assert!(
        (got - want).abs().max_element() < TOL,
        "got {got}, want {want}"
    );
}

/// 60 degrees from +z in the xz plane.
fn at_60() -> Vec3 {
    Vec3::new(60f32.to_radians().sin(), 0.0, 60f32.to_radians().cos())
}

#[test]
fn emission_is_added_unlit() {
    let m = Material {
        emission: Vec3::new(0.1, 0.2, 0.3),
        ..black()
    };
    assert_close(
        eval(
            &m,
            &[],
            &params(0.0, SpecularModel::Blinn),
            Vec3::Z,
            Vec3::Z,
        ),
        Vec3::new(0.1, 0.2, 0.3),
    );
}

#[test]
fn global_ambient_scales_material_ambient() {
    let m = Material {
        ambient: Vec3::new(0.5, 0.25, 1.0),
        ..black()
    };
    // ka * Ia = (0.5, 0.25, 1.0) * 0.2
    assert_close(
        eval(
            &m,
            &[],
            &params(0.2, SpecularModel::Blinn),
            Vec3::Z,
            Vec3::Z,
        ),
        Vec3::new(0.1, 0.05, 0.2),
    );
}

#[test]
fn light_ambient_survives_when_light_is_behind() {
    let m = Material {
        ambient: Vec3::splat(0.5),
        diffuse: Vec3::ONE,
        specular: Vec3::ONE,
        ..black()
    };
    let light = Light {
        ambient: Vec3::new(0.4, 0.2, 0.0),
        ..directional(-Vec3::Z)
    };
    // N.L = -1: only ka * Ia_light = 0.5 * (0.4, 0.2, 0).
    assert_close(
        eval(
            &m,
            &[light],
            &params(0.0, SpecularModel::Blinn),
            Vec3::Z,
            Vec3::Z,
        ),
        Vec3::new(0.2, 0.1, 0.0),
    );
}

#[test]
fn lambert_diffuse_follows_cosine() {
    let m = Material {
        diffuse: Vec3::new(0.8, 0.6, 0.4),
        ..black()
    };
    let light = Light {
        diffuse: Vec3::new(1.0, 0.5, 1.0),
        ..directional(at_60())
    };
    // kd * Id * cos 60 = (0.8, 0.3, 0.4) * 0.5
    assert_close(
        eval(
            &m,
            &[light],
            &params(0.0, SpecularModel::Blinn),
            Vec3::Z,
            Vec3::Z,
        ),
        Vec3::new(0.4, 0.15, 0.2),
    );
}

#[test]
fn blinn_uses_the_halfway_vector() {
    let m = Material {
        specular: Vec3::ONE,
        shininess: 10.0,
        ..black()
    };
    // L at 60 degrees, V = N: H bisects them at 30 degrees, N.H = cos 30.
    let want = 30f64.to_radians().cos().powi(10) as f32;
    assert_close(
        eval(
            &m,
            &[directional(at_60())],
            &params(0.0, SpecularModel::Blinn),
            Vec3::Z,
            Vec3::Z,
        ),
        Vec3::splat(want),
    );
}

#[test]
fn phong_uses_the_reflected_vector() {
    let m = Material {
        specular: Vec3::ONE,
        shininess: 10.0,
        ..black()
    };
    // R = 2(N.L)N - L is at -60 degrees, R.V = cos 60 = 0.5.
    let want = 0.5f64.powi(10) as f32;
    assert_close(
        eval(
            &m,
            &[directional(at_60())],
            &params(0.0, SpecularModel::Phong),
            Vec3::Z,
            Vec3::Z,
        ),
        Vec3::splat(want),
    );
}

#[test]
fn blinn_and_phong_agree_at_the_mirror_direction_and_differ_elsewhere() {
    let m = Material {
        specular: Vec3::ONE,
        shininess: 20.0,
        ..black()
    };
    let l = at_60();
    let mirror = Vec3::new(-l.x, 0.0, l.z);
    let blinn = eval(
        &m,
        &[directional(l)],
        &params(0.0, SpecularModel::Blinn),
        Vec3::Z,
        mirror,
    );
    let phong = eval(
        &m,
        &[directional(l)],
        &params(0.0, SpecularModel::Phong),
        Vec3::Z,
        mirror,
    );
    assert_close(blinn, Vec3::ONE);
    assert_close(phong, Vec3::ONE);
    // Off the mirror direction Blinn's lobe is wider: (cos 30)^20 against (cos 60)^20.
    let b = eval(
        &m,
        &[directional(l)],
        &params(0.0, SpecularModel::Blinn),
        Vec3::Z,
        Vec3::Z,
    )
    .x;
    let p = eval(
        &m,
        &[directional(l)],
        &params(0.0, SpecularModel::Phong),
        Vec3::Z,
        Vec3::Z,
    )
    .x;
    assert!(b > p * 1000.0, "blinn {b} phong {p}");
}

#[test]
fn no_specular_when_light_is_behind_the_surface() {
    let m = Material {
        specular: Vec3::ONE,
        shininess: 1.0,
        ..black()
    };
    // L grazes from below (N.L < 0) while H = normalize(L + V) still has N.H > 0.
    let l = Vec3::new(1.0, 0.0, -0.1).normalize();
    let v = Vec3::new(0.0, 0.0, 1.0);
    assert!(Vec3::Z.dot((l + v).normalize()) > 0.0);
    assert_close(
        eval(
            &m,
            &[directional(l)],
            &params(0.0, SpecularModel::Blinn),
            Vec3::Z,
            v,
        ),
        Vec3::ZERO,
    );
    // Exactly N.L = 0 is also dark.
    assert_close(
        eval(
            &m,
            &[directional(Vec3::X)],
            &params(0.0, SpecularModel::Blinn),
            Vec3::Z,
            v,
        ),
        Vec3::ZERO,
    );
}

#[test]
fn zero_shininess_gives_a_flat_specular_of_one() {
    assert_eq!(specular_power(0.3, 0.0), 1.0);
    assert_eq!(specular_power(0.0, 0.0), 1.0);
    assert_eq!(specular_power(-0.5, 2.0), 0.0);
    assert!((specular_power(0.5, 3.0) - 0.125).abs() < TOL);
}

#[test]
fn positional_light_attenuates_every_term_including_ambient() {
    let m = Material {
        ambient: Vec3::ONE,
        diffuse: Vec3::ONE,
        ..black()
    };
    let light = Light {
        position: Vec4::new(0.0, 0.0, 2.0, 1.0),
        ambient: Vec3::splat(0.5),
        attenuation: [1.0, 0.5, 0.25],
        ..Light::default()
    };
    // d = 2: f = 1 / (1 + 1 + 1) = 1/3; ambient 0.5 + diffuse 1 * cos 0 = 1.5; times f = 0.5.
    assert_close(
        eval(
            &m,
            &[light],
            &params(0.0, SpecularModel::Blinn),
            Vec3::Z,
            Vec3::Z,
        ),
        Vec3::splat(0.5),
    );
}

#[test]
fn homogeneous_position_divides_by_w() {
    let m = Material {
        diffuse: Vec3::ONE,
        ..black()
    };
    let light = Light {
        position: Vec4::new(0.0, 0.0, 4.0, 2.0), // at (0, 0, 2)
        attenuation: [0.0, 0.0, 1.0],
        ..Light::default()
    };
    // f = 1 / d^2 = 1/4.
    assert_close(
        eval(
            &m,
            &[light],
            &params(0.0, SpecularModel::Blinn),
            Vec3::Z,
            Vec3::Z,
        ),
        Vec3::splat(0.25),
    );
}

#[test]
fn directional_light_ignores_attenuation() {
    let m = Material {
        diffuse: Vec3::ONE,
        ..black()
    };
    let light = Light {
        attenuation: [0.0, 0.0, 100.0],
        ..directional(Vec3::Z)
    };
    assert_close(
        eval(
            &m,
            &[light],
            &params(0.0, SpecularModel::Blinn),
            Vec3::Z,
            Vec3::Z,
        ),
        Vec3::ONE,
    );
}

#[test]
fn point_light_direction_depends_on_position() {
    let m = Material {
        diffuse: Vec3::ONE,
        ..black()
    };
    let light = Light {
        position: Vec4::new(1.0, 0.0, 1.0, 1.0),
        ..Light::default()
    };
    // From the origin the light is at 45 degrees: cos 45; from (1, 0, 0) it is straight above.
    let at_origin = eval(
        &m,
        &[light],
        &params(0.0, SpecularModel::Blinn),
        Vec3::Z,
        Vec3::Z,
    );
    assert_close(at_origin, Vec3::splat(std::f32::consts::FRAC_1_SQRT_2));
    let below = eval_at(
        Vec3::X,
        &m,
        &[light],
        &params(0.0, SpecularModel::Blinn),
        Vec3::Z,
        Vec3::Z,
    );
    assert_close(below, Vec3::ONE);
}

fn spot(exponent: f32, cutoff: f32) -> Light {
    // At (0, 0, 1) pointing straight down.
    Light {
        position: Vec4::new(0.0, 0.0, 1.0, 1.0),
        ambient: Vec3::splat(1.0),
        spot_direction: Vec3::NEG_Z,
        spot_exponent: exponent,
        spot_cutoff: cutoff,
        ..Light::default()
    }
}

#[test]
fn spot_exponent_raises_the_axis_cosine() {
    let m = Material {
        ambient: Vec3::ONE,
        ..black()
    };
    // Point (1, 0, 0): seen from the light at 45 degrees off the axis; ambient-only material so
    // the result is exactly the spot factor: cos(45)^4 = 1/4.
    let got = eval_at(
        Vec3::X,
        &m,
        &[spot(4.0, 60.0)],
        &params(0.0, SpecularModel::Blinn),
        Vec3::Z,
        Vec3::Z,
    );
    assert_close(got, Vec3::splat(0.25));
}

#[test]
fn outside_the_cutoff_the_light_gives_nothing_not_even_ambient() {
    let m = Material {
        ambient: Vec3::ONE,
        diffuse: Vec3::ONE,
        ..black()
    };
    // 45 degrees off axis, cutoff 40: excluded.
    let got = eval_at(
        Vec3::X,
        &m,
        &[spot(0.0, 40.0)],
        &params(0.0, SpecularModel::Blinn),
        Vec3::Z,
        Vec3::Z,
    );
    assert_close(got, Vec3::ZERO);
    // Cutoff 50: included, exponent 0 gives factor 1: ambient 1 + diffuse cos 45.
    let got = eval_at(
        Vec3::X,
        &m,
        &[spot(0.0, 50.0)],
        &params(0.0, SpecularModel::Blinn),
        Vec3::Z,
        Vec3::Z,
    );
    assert_close(got, Vec3::splat(1.0 + std::f32::consts::FRAC_1_SQRT_2));
}

#[test]
fn cutoff_180_is_not_a_spot() {
    let m = Material {
        ambient: Vec3::ONE,
        ..black()
    };
    // Behind the spot axis entirely, a 180 cutoff still lights it at factor 1, whatever the exponent.
    let got = eval_at(
        Vec3::new(0.0, 0.0, 5.0),
        &m,
        &[spot(50.0, 180.0)],
        &params(0.0, SpecularModel::Blinn),
        Vec3::Z,
        Vec3::Z,
    );
    assert_close(got, Vec3::ONE);
}

#[test]
fn several_lights_add() {
    let m = Material {
        diffuse: Vec3::ONE,
        ..black()
    };
    let a = Light {
        diffuse: Vec3::new(0.25, 0.0, 0.0),
        ..directional(Vec3::Z)
    };
    let b = Light {
        diffuse: Vec3::new(0.0, 0.5, 0.0),
        ..directional(at_60())
    };
    assert_close(
        eval(
            &m,
            &[a, b],
            &params(0.0, SpecularModel::Blinn),
            Vec3::Z,
            Vec3::Z,
        ),
        Vec3::new(0.25, 0.25, 0.0),
    );
}

#[test]
fn blocked_light_keeps_only_its_ambient_term() {
    let m = Material {
        ambient: Vec3::ONE,
        diffuse: Vec3::ONE,
        specular: Vec3::ONE,
        shininess: 1.0,
        ..black()
    };
    let light = Light {
        ambient: Vec3::splat(0.25),
        ..directional(Vec3::Z)
    };
    let prepared = [PreparedLight::new(&light)];
    let p = params(0.0, SpecularModel::Blinn);
    let blocked = evaluate(
        Vec3::ZERO,
        Vec3::Z,
        Vec3::Z,
        &m.front_face(),
        &prepared,
        &p,
        |_, _| Vec3::ZERO,
    );
    assert_close(blocked, Vec3::splat(0.25));
    let open = evaluate(
        Vec3::ZERO,
        Vec3::Z,
        Vec3::Z,
        &m.front_face(),
        &prepared,
        &p,
        |_, _| Vec3::ONE,
    );
    assert_close(open, Vec3::splat(2.25));
    // Through a transparent occluder the diffuse and specular terms are filtered, the ambient
    // term is not: 0.25 + 0.5 * (1 + 1).
    let filtered = evaluate(
        Vec3::ZERO,
        Vec3::Z,
        Vec3::Z,
        &m.front_face(),
        &prepared,
        &p,
        |_, _| Vec3::splat(0.5),
    );
    assert_close(filtered, Vec3::splat(1.25));
}

#[test]
fn clamping_bounds_to_unit_range_and_removes_nan() {
    assert_eq!(
        clamp_color(Vec3::new(1.5, -0.5, 0.25)),
        Vec3::new(1.0, 0.0, 0.25)
    );
    assert_eq!(
        clamp_color(Vec3::new(f32::NAN, f32::INFINITY, f32::NEG_INFINITY)),
        Vec3::new(0.0, 1.0, 0.0)
    );
}

#[test]
fn visibility_is_asked_only_where_a_light_can_add_direct_light() {
    // Counting the visibility queries is counting shadow rays.
    let light = PreparedLight::new(&directional(Vec3::Z));
    let ambient_light = PreparedLight::new(&Light {
        diffuse: Vec3::ZERO,
        specular: Vec3::ZERO,
        ambient: Vec3::ONE,
        ..directional(Vec3::Z)
    });
    let p = params(0.2, SpecularModel::Blinn);
    let count = |m: &Material, lights: &[PreparedLight], normal: Vec3| {
        let mut asked = 0;
        evaluate(
            Vec3::ZERO,
            normal,
            Vec3::Z,
            &m.front_face(),
            lights,
            &p,
            |_, _| {
                asked += 1;
                Vec3::ONE
            },
        );
        asked
    };
    let lit = Material::default();
    assert_eq!(count(&lit, &[light], Vec3::Z), 1);
    // Facing away, an ambient-only light, or a material that only has ambient and emission.
    assert_eq!(count(&lit, &[light], -Vec3::Z), 0);
    assert_eq!(count(&lit, &[ambient_light], Vec3::Z), 0);
    let ambient_only = Material {
        diffuse: Vec3::ZERO,
        specular: Vec3::ZERO,
        ..Material::default()
    };
    assert_eq!(count(&ambient_only, &[light, light], Vec3::Z), 0);
    // ... whose colour is still ka * (Ia_global + Ia_light) = 0.2 * (0.2 + 1).
    let got = evaluate(
        Vec3::ZERO,
        Vec3::Z,
        Vec3::Z,
        &ambient_only.front_face(),
        &[ambient_light],
        &p,
        |_, _| Vec3::ONE,
    );
    assert_close(got, Vec3::splat(0.24));
}
