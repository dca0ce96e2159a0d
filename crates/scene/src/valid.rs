//! The scene model's rules in one place, and the type that says a scene keeps them.
//!
//! Loaders check what they read as they read it, so their errors can name the line; the front
//! door (`whitted_render::setup`) then hands every scene, loaded or built by hand and changed
//! by overrides, to [`Scene::validate`], and the tracer accepts only the [`ValidScene`] it
//! returns. A consumer of a `ValidScene` re-checks nothing.

use std::ops::Deref;

use glam::{DVec3, Vec3, Vec4};

use crate::animation::{Animation, ObjectParts, Track, MAX_FRAME};

use crate::model::{FaceMaterial, Light, Material, Object, Scene, Shape, MAX_DEPTH, MAX_SAMPLES};
use crate::texture::{Texture, TextureMap, MAX_TEXTURE_SIDE};
use crate::toml_format::{MAX_IMAGE_PIXELS, MAX_IMAGE_SIDE};

/// A scene that keeps every rule of the model ([`Scene::validate`] made it).
#[derive(Clone, Debug, PartialEq)]
pub struct ValidScene(Scene);

impl Deref for ValidScene {
    type Target = Scene;

    fn deref(&self) -> &Scene {
        &self.0
    }
}

impl ValidScene {
    /// The scene, to change it (it must then be validated again).
    pub fn into_inner(self) -> Scene {
        self.0
    }

    /// [`Scene::pose`] in place: posing checks everything it changes (the camera, the
    /// instance transforms), so the scene stays valid.
    pub fn pose(&mut self, frame: f64) -> Result<(), crate::PoseError> {
        self.0.pose(frame)
    }
}

/// A broken rule: the key path of the value, spelled as in a TOML scene
/// (`lights[0].spot_cutoff`, `objects[2].mesh.indices[7]`), and what is wrong.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{path}: {message}")]
pub struct Invalid {
    /// Where the value is.
    pub path: String,
    /// What is wrong with it.
    pub message: String,
}

/// Shorthand for a broken rule at `path`.
fn invalid(path: impl Into<String>, message: impl Into<String>) -> Invalid {
    Invalid {
        path: path.into(),
        message: message.into(),
    }
}

/// A colour (or reflectance): finite and not negative.
fn color(path: &str, c: Vec3) -> Result<(), Invalid> {
    if !c.is_finite() || c.min_element() < 0.0 {
        return Err(invalid(path, format!("must be finite and >= 0, got {c}")));
    }
    Ok(())
}

/// How far from 1 a stored unit vector's squared length may be: a few f32 roundings.
const UNIT_TOLERANCE: f32 = 1e-4;

fn is_unit(v: Vec3) -> bool {
    v.is_finite() && (v.length_squared() - 1.0).abs() <= UNIT_TOLERANCE
}

fn unit(path: &str, v: Vec3) -> Result<(), Invalid> {
    if !is_unit(v) {
        return Err(invalid(path, format!("must be a unit vector, got {v}")));
    }
    Ok(())
}

impl Scene {
    /// Checks every rule the model documents, and returns the scene as a [`ValidScene`]:
    /// finite numbers; an image of 1 to 65535 pixels a side and at most 2^26 pixels, at least
    /// one sample; a camera that forms an image; depth at least 1; lights with glLight's
    /// ranges (unit spot axis, exponent in [0, 128], cutoff in [0, 90] or 180, attenuation
    /// not negative and not all 0, a directional light's direction non-zero); colours and
    /// reflectances not negative, shininess not negative, a positive ior; material ids in
    /// range; meshes with one unit normal per vertex and indices in range; spheres of positive
    /// radius; cones with radii not negative, not both 0, and distinct ends; texture maps naming
    /// a texture of the scene, with finite offsets and scales; textures with their whole
    /// mipmap chain; texture coordinates finite, none or one per vertex; an animation with a
    /// positive frame rate, a range in order, tracks of finite keys in increasing frames, and
    /// parts naming the scene's objects (in order, of the right kinds) and positional lights.
    pub fn validate(self) -> Result<ValidScene, Invalid> {
        self.check()?;
        Ok(ValidScene(self))
    }

    fn check(&self) -> Result<(), Invalid> {
        self.camera
            .validate()
            .map_err(|message| invalid("camera", message))?;
        let image = &self.image;
        let (w, h) = (i64::from(image.width), i64::from(image.height));
        if !(1..=MAX_IMAGE_SIDE).contains(&w) || !(1..=MAX_IMAGE_SIDE).contains(&h) {
            return Err(invalid(
                "image",
                format!("sides must be 1 to {MAX_IMAGE_SIDE}, got {w} x {h}"),
            ));
        }
        if w * h > MAX_IMAGE_PIXELS {
            return Err(invalid("image", format!("{w} x {h} exceeds 2^26 pixels")));
        }
        if !(1..=MAX_SAMPLES).contains(&image.samples) {
            return Err(invalid(
                "image.samples",
                format!("must be 1 to {MAX_SAMPLES}, got {}", image.samples),
            ));
        }
        color("image.background", image.background)?;
        let lighting = &self.lighting;
        color("lighting.ambient", lighting.ambient)?;
        if !(1..=MAX_DEPTH).contains(&lighting.max_depth) {
            return Err(invalid(
                "lighting.max_depth",
                format!("must be 1 to {MAX_DEPTH}, got {}", lighting.max_depth),
            ));
        }
        let t = lighting.adaptive_threshold;
        if !(t.is_finite() && t >= 0.0) {
            return Err(invalid(
                "lighting.adaptive_threshold",
                format!("must be finite and >= 0, got {t}"),
            ));
        }
        for (i, light) in self.lights.iter().enumerate() {
            check_light(&format!("lights[{i}]"), light)?;
        }
        for (i, texture) in self.textures.iter().enumerate() {
            check_texture(&format!("textures[{i}]"), texture)?;
        }
        for (name, m) in self.materials.iter().map(|m| (&m.name, m)) {
            let path = format!("materials.{name}");
            check_material(&path, m)?;
            for (key, map) in m.maps.iter() {
                self.check_map(&format!("{path}.{key}"), map)?;
            }
            if !m.maps.bump_scale.is_finite() {
                return Err(invalid(
                    format!("{path}.bump_scale"),
                    format!("must be finite, got {}", m.maps.bump_scale),
                ));
            }
        }
        for (i, object) in self.objects.iter().enumerate() {
            self.check_object(&format!("objects[{i}]"), object)?;
        }
        if let Some(animation) = &self.animation {
            self.check_animation(animation)?;
        }
        Ok(())
    }

    /// The animation's rules: what [`Scene::pose`] relies on to move the right parts (posing
    /// itself checks what it makes: the camera, transforms f32 inverts, spheres).
    fn check_animation(&self, a: &Animation) -> Result<(), Invalid> {
        if !(a.fps.is_finite() && a.fps > 0.0) {
            return Err(invalid(
                "animation.fps",
                format!("must be finite and > 0, got {}", a.fps),
            ));
        }
        let (first, last) = a.range;
        if first > last || last > MAX_FRAME {
            return Err(invalid(
                "animation.range",
                format!("must have first <= last <= {MAX_FRAME}, got ({first}, {last})"),
            ));
        }
        let points = |p: &DVec3| p.is_finite();
        let c = &a.camera;
        for (key, t) in [("eye", &c.eye), ("look_at", &c.look_at), ("up", &c.up)] {
            check_track(&format!("animation.camera.{key}"), t.as_ref(), points)?;
        }
        check_track("animation.camera.fov_y", c.fov_y.as_ref(), |x: &f64| {
            x.is_finite()
        })?;
        if let Some(o) = &c.orbit {
            let finite = o.center.is_finite() && o.eye.is_finite() && o.look_at.is_finite();
            if !finite || !o.axis.is_normalized() || o.frames == 0 {
                return Err(invalid(
                    "animation.camera.orbit",
                    "needs finite points, a unit axis and at least 1 frame",
                ));
            }
        }
        let mut next = 0;
        for (k, o) in a.objects.iter().enumerate() {
            let path = format!("animation.objects[{k}]");
            let r = &o.objects;
            if r.start < next || r.start > r.end || r.end > self.objects.len() {
                return Err(invalid(
                    &path,
                    format!("scene objects {:?} out of order or range", o.objects),
                ));
            }
            next = o.objects.end;
            for (key, t) in [
                ("translate", &o.translate),
                ("rotate", &o.rotate),
                ("scale", &o.scale),
            ] {
                check_track(&format!("{path}.{key}"), t.as_ref(), points)?;
            }
            let b = &o.base;
            if !(b.translate.is_finite() && b.rotate_deg.is_finite() && b.scale.is_finite()) {
                return Err(invalid(format!("{path}.base"), "must be finite"));
            }
            let shape = |i: usize| &self.objects[i].shape;
            let fits = match &o.parts {
                ObjectParts::Sphere { center, radius } => {
                    center.is_finite()
                        && radius.is_finite()
                        && o.objects.len() == 1
                        && matches!(shape(o.objects.start), Shape::Sphere(_))
                }
                ObjectParts::Meshes(placements) => {
                    placements.len() == o.objects.len()
                        && placements.iter().all(|m| m.is_finite())
                        && o.objects
                            .clone()
                            .all(|i| matches!(shape(i), Shape::Instance(_)))
                }
            };
            if !fits {
                return Err(invalid(
                    format!("{path}.parts"),
                    "must be finite and match the scene objects it moves (one sphere, or one placement per instance)",
                ));
            }
        }
        for (k, l) in a.lights.iter().enumerate() {
            let path = format!("animation.lights[{k}]");
            if self
                .lights
                .get(l.light)
                .is_none_or(|light| light.is_directional())
            {
                return Err(invalid(
                    &path,
                    format!("light {} is not a positional light of the scene", l.light),
                ));
            }
            check_track(&format!("{path}.position"), Some(&l.position), points)?;
        }
        Ok(())
    }

    fn check_map(&self, path: &str, map: &TextureMap) -> Result<(), Invalid> {
        if map.texture.0 as usize >= self.textures.len() {
            return Err(invalid(
                path,
                format!(
                    "texture {} out of range ({} textures)",
                    map.texture.0,
                    self.textures.len()
                ),
            ));
        }
        if !(map.offset.is_finite() && map.scale.is_finite()) {
            return Err(invalid(
                path,
                format!(
                    "offset and scale must be finite, got {} and {}",
                    map.offset, map.scale
                ),
            ));
        }
        Ok(())
    }

    fn check_object(&self, path: &str, object: &Object) -> Result<(), Invalid> {
        if object.material.0 as usize >= self.materials.len() {
            return Err(invalid(
                format!("{path}.material"),
                format!(
                    "material {} out of range ({} materials)",
                    object.material.0,
                    self.materials.len()
                ),
            ));
        }
        match &object.shape {
            Shape::Mesh(mesh) => check_mesh(path, mesh)?,
            Shape::Instance(instance) => {
                let m = &instance.to_scene;
                let det = m.matrix3.determinant();
                if !m.is_finite() || det == 0.0 || !det.is_finite() || !m.inverse().is_finite() {
                    return Err(invalid(
                        format!("{path}.transform"),
                        format!("must be finite and invertible, got {m:?}"),
                    ));
                }
                check_mesh(path, &instance.mesh)?;
            }
            Shape::Sphere(s) => {
                if !(s.center.is_finite() && s.radius.is_finite() && s.radius > 0.0) {
                    return Err(invalid(
                        format!("{path}.sphere"),
                        format!(
                            "needs a finite centre and a radius > 0, got {} and {}",
                            s.center, s.radius
                        ),
                    ));
                }
            }
            Shape::Cone(c) => {
                let finite = c.base.is_finite()
                    && c.apex.is_finite()
                    && c.base_radius.is_finite()
                    && c.apex_radius.is_finite();
                let radii = c.base_radius >= 0.0
                    && c.apex_radius >= 0.0
                    && (c.base_radius > 0.0 || c.apex_radius > 0.0);
                if !finite || !radii || c.base == c.apex {
                    return Err(invalid(
                        format!("{path}.cone"),
                        "needs finite, distinct ends and radii >= 0, not both 0",
                    ));
                }
            }
        }
        Ok(())
    }
}

/// A track's rules: at least one key, frames finite, in 0..=MAX_FRAME and strictly increasing,
/// values `finite`.
fn check_track<T>(
    path: &str,
    track: Option<&Track<T>>,
    finite: impl Fn(&T) -> bool,
) -> Result<(), Invalid> {
    let Some(track) = track else { return Ok(()) };
    if track.keys.is_empty() {
        return Err(invalid(path, "a track needs at least one key"));
    }
    let mut previous = -1.0;
    for (i, key) in track.keys.iter().enumerate() {
        let frame_ok =
            key.frame.is_finite() && key.frame > previous && key.frame <= f64::from(MAX_FRAME);
        if !frame_ok || !finite(&key.value) {
            return Err(invalid(
                format!("{path}.keys[{i}]"),
                format!("needs a finite value and a frame in 0..={MAX_FRAME} after the previous key's, got frame {}", key.frame),
            ));
        }
        previous = key.frame;
    }
    Ok(())
}

/// A mesh's rules: one unit normal per vertex, finite positions and texture coordinates,
/// colours in [0, 1], indices in range.
fn check_mesh(path: &str, mesh: &crate::model::Mesh) -> Result<(), Invalid> {
    let n = mesh.positions.len();
    if mesh.normals.len() != n {
        return Err(invalid(
            format!("{path}.mesh.normals"),
            format!("{} normals for {n} vertices", mesh.normals.len()),
        ));
    }
    if let Some(i) = mesh.positions.iter().position(|p| !p.is_finite()) {
        return Err(invalid(format!("{path}.mesh.positions[{i}]"), "not finite"));
    }
    if !mesh.colors.is_empty() && mesh.colors.len() != n {
        return Err(invalid(
            format!("{path}.mesh.colors"),
            format!("{} colours for {n} vertices", mesh.colors.len()),
        ));
    }
    let in_range = |c: &Vec3| c.is_finite() && c.min_element() >= 0.0 && c.max_element() <= 1.0;
    if let Some(i) = mesh.colors.iter().position(|c| !in_range(c)) {
        return Err(invalid(
            format!("{path}.mesh.colors[{i}]"),
            format!("must be in [0, 1], got {}", mesh.colors[i]),
        ));
    }
    if !mesh.uvs.is_empty() && mesh.uvs.len() != n {
        return Err(invalid(
            format!("{path}.mesh.uvs"),
            format!("{} texture coordinates for {n} vertices", mesh.uvs.len()),
        ));
    }
    if let Some(i) = mesh.uvs.iter().position(|uv| !uv.is_finite()) {
        return Err(invalid(format!("{path}.mesh.uvs[{i}]"), "not finite"));
    }
    // The path is spelt out only for the one that fails: this runs per vertex.
    if let Some(i) = mesh.normals.iter().position(|&n| !is_unit(n)) {
        unit(&format!("{path}.mesh.normals[{i}]"), mesh.normals[i])?;
    }
    if let Some(i) = mesh
        .indices
        .iter()
        .position(|t| t.iter().any(|&v| v as usize >= n))
    {
        return Err(invalid(
            format!("{path}.mesh.indices[{i}]"),
            format!("index out of range ({n} vertices)"),
        ));
    }
    Ok(())
}

fn check_light(path: &str, light: &Light) -> Result<(), Invalid> {
    let p: Vec4 = light.position;
    if !p.is_finite() || (p.w == 0.0 && p.truncate() == Vec3::ZERO) {
        return Err(invalid(
            format!("{path}.position"),
            format!("must be finite, and non-zero for a directional light, got {p}"),
        ));
    }
    color(&format!("{path}.ambient"), light.ambient)?;
    color(&format!("{path}.diffuse"), light.diffuse)?;
    color(&format!("{path}.specular"), light.specular)?;
    unit(&format!("{path}.spot_direction"), light.spot_direction)?;
    if !(0.0..=128.0).contains(&light.spot_exponent) {
        return Err(invalid(
            format!("{path}.spot_exponent"),
            format!("must be in [0, 128], got {}", light.spot_exponent),
        ));
    }
    let cutoff = light.spot_cutoff;
    if !((0.0..=90.0).contains(&cutoff) || cutoff == 180.0) {
        return Err(invalid(
            format!("{path}.spot_cutoff"),
            format!("must be in [0, 90] or 180, got {cutoff}"),
        ));
    }
    let k = light.attenuation;
    if k.iter().any(|&x| !(x.is_finite() && x >= 0.0)) || k.iter().sum::<f32>() <= 0.0 {
        return Err(invalid(
            format!("{path}.attenuation"),
            format!("must be finite, >= 0 and not all 0, got {k:?}"),
        ));
    }
    Ok(())
}

/// A texture's levels: the chain [`Texture::from_texels`] makes, each with its texels.
fn check_texture(path: &str, t: &Texture) -> Result<(), Invalid> {
    let Some(first) = t.levels.first() else {
        return Err(invalid(path, "no levels"));
    };
    let (mut w, mut h) = (first.width, first.height);
    if !(1..=MAX_TEXTURE_SIDE).contains(&w) || !(1..=MAX_TEXTURE_SIDE).contains(&h) {
        return Err(invalid(
            path,
            format!("sides must be 1 to {MAX_TEXTURE_SIDE}, got {w} x {h}"),
        ));
    }
    for (i, level) in t.levels.iter().enumerate() {
        if (level.width, level.height) != (w, h) || level.texels.len() != (w * h) as usize {
            return Err(invalid(
                format!("{path}.levels[{i}]"),
                format!("expected {w} x {h} texels"),
            ));
        }
        (w, h) = ((w / 2).max(1), (h / 2).max(1));
    }
    let last = &t.levels[t.levels.len() - 1];
    if last.width != 1 || last.height != 1 {
        return Err(invalid(path, "the mipmap chain must end at 1 x 1"));
    }
    Ok(())
}

fn check_material(path: &str, m: &Material) -> Result<(), Invalid> {
    check_face(path, &m.front_face())?;
    if let Some(back) = &m.back {
        check_face(&format!("{path}.back"), back)?;
    }
    color(&format!("{path}.reflectivity"), m.reflectivity)?;
    color(&format!("{path}.transparency"), m.transparency)?;
    if !(m.ior.is_finite() && m.ior > 0.0) {
        return Err(invalid(
            format!("{path}.ior"),
            format!("must be finite and > 0, got {}", m.ior),
        ));
    }
    Ok(())
}

fn check_face(path: &str, f: &FaceMaterial) -> Result<(), Invalid> {
    color(&format!("{path}.ambient"), f.ambient)?;
    color(&format!("{path}.diffuse"), f.diffuse)?;
    color(&format!("{path}.specular"), f.specular)?;
    color(&format!("{path}.emission"), f.emission)?;
    if !(f.shininess.is_finite() && f.shininess >= 0.0) {
        return Err(invalid(
            format!("{path}.shininess"),
            format!("must be finite and >= 0, got {}", f.shininess),
        ));
    }
    Ok(())
}
