//! A scene without lights gets a headlight, and it shines from the camera the render uses:
//! after `--eye` / `--look-at`, not from the file's camera. Reference: the GL lighting
//! equation in closed form at the pixel whose ray meets the sphere head on.

#[path = "common/cli.rs"]
mod cli;

use cli::{read_pfm, stderr, whitted};

/// The centre pixel of an odd-sized image: its ray runs along the view axis.
fn centre(dir: &std::path::Path, args: &[&str]) -> [f32; 3] {
    let out = whitted(dir, args);
    assert!(out.status.success(), "{}", stderr(&out));
    let (w, h, channels, pixels) = read_pfm(&std::fs::read(dir.join("out.pfm")).unwrap());
    let at = ((h / 2) * w + w / 2) * channels;
    [pixels[at], pixels[at + 1], pixels[at + 2]]
}

/// Global ambient 0.2 x material ambient 0.2, plus diffuse 0.8 x N.L = 1 (GL's defaults, no
/// specular), for a headlight meeting the surface head on.
const HEAD_ON: f32 = 0.2 * 0.2 + 0.8;

#[test]
fn a_toml_without_lights_is_lit_from_the_overridden_eye() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("s.toml"),
        "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n\
         [image]\nwidth = 33\nheight = 33\n\
         [[objects]]\nsphere = { center = [0, 0, 0], radius = 1 }\n",
    )
    .unwrap();
    let front = centre(dir.path(), &["render", "s.toml", "-o", "out.pfm", "-q"]);
    // From behind: the file's headlight would light only the far side (ambient 0.04 here).
    let back = centre(
        dir.path(),
        &["render", "s.toml", "-o", "out.pfm", "-q", "--eye", "0,0,-5"],
    );
    for c in front.into_iter().chain(back) {
        assert!((c - HEAD_ON).abs() < 1e-4, "{front:?} {back:?}");
    }
}

#[test]
fn a_bare_obj_is_lit_from_the_overridden_eye() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/meshes/uv_sphere.obj");
    let mesh = mesh.display().to_string();
    for eye in ["0,0,-4", "4,0,0", "0,-4,0.01"] {
        let c = centre(
            dir.path(),
            &[
                "render",
                &mesh,
                "-o",
                "out.pfm",
                "-q",
                "--size",
                "33x33",
                "--eye",
                eye,
                "--look-at",
                "0,0,0",
            ],
        );
        // The tessellated sphere's interpolated normal is within a few degrees of the view
        // axis at the centre: N.L > 0.99.
        for v in c {
            assert!(
                v > 0.04 + 0.8 * 0.99 && v <= HEAD_ON + 1e-4,
                "eye {eye}: centre {c:?}"
            );
        }
    }
}
