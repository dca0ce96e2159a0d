//! The scene model: what every loader produces and every renderer consumes.
//!
//! Geometry is baked: loaders apply object transforms once, at load time, so the renderer
//! never sees a transform, except for the one a mesh placed several times keeps
//! ([`Shape::Instance`]: one copy of the mesh, one transform per placement). Positions are f32 relative to [`Scene::origin`], each read in f64
//! and rounded once ([`crate::Anchor`]). Every value here has been validated by the loader that made
//! it (finite numbers, positive sizes, indices in range), so consumers need not re-check.

use std::sync::Arc;

use glam::{Affine3A, DVec3, Vec2, Vec3, Vec4};

use crate::texture::{Maps, Texture};

/// A complete, validated scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The pinhole camera.
    pub camera: Camera,
    /// Output image settings.
    pub image: ImageSettings,
    /// Global lighting-model switches.
    pub lighting: Lighting,
    /// The light sources, in the order given (OpenGL's GL_LIGHT0, GL_LIGHT1, ...).
    pub lights: Vec<Light>,
    /// Where this scene's coordinate origin lies in the file's (world) coordinates. Loaders
    /// read positions in f64 and store them in f32 relative to it (see [`crate::Anchor`]), so
    /// a scene far from the world's origin keeps f32's precision around the eye; the render
    /// never needs it, since every shading quantity is unchanged by a translation.
    pub origin: DVec3,
    /// The file named no light, so `lights` is the one [`crate::headlight`] of the camera: it
    /// is made again whenever the camera changes (after the command line's `--eye`), so it
    /// always shines from the final view.
    pub headlight: bool,
    /// Every material; [`MaterialId`] indexes this list.
    pub materials: Vec<Material>,
    /// The objects, each one shape with one material.
    pub objects: Vec<Object>,
    /// Every texture, each file decoded once; [`crate::TextureId`] indexes this list, and
    /// materials share them (a clone of the scene shares them too).
    pub textures: Vec<Arc<Texture>>,
    /// What the loaders tolerated (a missing MTL or texture, an unknown material, skipped
    /// elements), for the caller to show; rendering ignores them.
    pub warnings: Vec<crate::Warning>,
    /// The keyframe tracks ([`crate::Animation`]) that [`Scene::pose`] moves the camera,
    /// objects and lights by; `None` for a scene without keys (and without `--turntable`).
    /// Shared, so cloning a scene per frame does not copy its tracks.
    pub animation: Option<Arc<crate::Animation>>,
}

/// A pinhole camera in the form of `gluLookAt` + `gluPerspective`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Eye position.
    pub eye: Vec3,
    /// The point the camera looks at (the image centre).
    pub look_at: Vec3,
    /// The up vector; need not be unit or orthogonal to the view direction, only not parallel.
    pub up: Vec3,
    /// Vertical field of view in degrees, in (0, 180), edge to edge as in `gluPerspective`.
    pub fov_y: f32,
}

/// How computed values are encoded into 8-bit images.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Encoding {
    /// Values written as computed (OpenGL's fixed-function pipeline, classic ray tracers).
    #[default]
    Linear,
    /// The sRGB transfer curve is applied before quantising.
    Srgb,
}

impl Encoding {
    /// The names scene files and the command line use: `linear`, `srgb`.
    pub const NAMES: [&'static str; 2] = ["linear", "srgb"];

    /// The encoding's name, as scene files and the command line spell it.
    pub fn name(self) -> &'static str {
        match self {
            Encoding::Linear => "linear",
            Encoding::Srgb => "srgb",
        }
    }
}

impl std::str::FromStr for Encoding {
    type Err = String;

    /// Parses one of [`Encoding::NAMES`]; anything else is an error listing them.
    fn from_str(text: &str) -> Result<Self, String> {
        [Encoding::Linear, Encoding::Srgb]
            .into_iter()
            .find(|e| e.name() == text)
            .ok_or_else(|| {
                format!(
                    "unknown encoding {text:?}: expected one of {}",
                    Encoding::NAMES.join(", ")
                )
            })
    }
}

/// Output image settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImageSettings {
    /// Width in pixels, at least 1.
    pub width: u32,
    /// Height in pixels, at least 1.
    pub height: u32,
    /// Colour of rays that hit nothing.
    pub background: Vec3,
    /// 8-bit encoding.
    pub encoding: Encoding,
    /// Samples per pixel, 1 to [`MAX_SAMPLES`]; 1 is the pixel centre.
    pub samples: u32,
}

/// How the reflection model is evaluated across a surface.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ShadingMode {
    /// One colour per triangle, from the facet normal, at the triangle's third vertex (the
    /// lecture's flat shading).
    Flat,
    /// OpenGL's GL_FLAT: one colour per triangle, lit at its provoking (third) vertex with that
    /// vertex's own normal. Equal to `Flat` where the vertex normals are the facet normals.
    FlatProvoking,
    /// The model at the three vertices, clamped, blended with the hit's barycentrics.
    Gouraud,
    /// The normal interpolated and renormalised, the model evaluated at the hit.
    #[default]
    Phong,
}

impl ShadingMode {
    /// Every mode, in the order of [`ShadingMode::NAMES`].
    pub const ALL: [ShadingMode; 4] = [
        ShadingMode::Flat,
        ShadingMode::FlatProvoking,
        ShadingMode::Gouraud,
        ShadingMode::Phong,
    ];
    /// The names scene files and the command line use, in the order of [`ShadingMode::ALL`].
    pub const NAMES: [&'static str; 4] = ["flat", "flat_provoking", "gouraud", "phong"];

    /// The mode's name, as scene files and the command line spell it.
    pub fn name(self) -> &'static str {
        match self {
            ShadingMode::Flat => "flat",
            ShadingMode::FlatProvoking => "flat_provoking",
            ShadingMode::Gouraud => "gouraud",
            ShadingMode::Phong => "phong",
        }
    }
}

impl std::fmt::Display for ShadingMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for ShadingMode {
    type Err = String;

    /// Parses one of [`ShadingMode::NAMES`]; anything else is an error listing them.
    fn from_str(text: &str) -> Result<Self, String> {
        ShadingMode::ALL
            .into_iter()
            .find(|m| m.name() == text)
            .ok_or_else(|| {
                format!(
                    "unknown shading mode {text:?}: expected one of {}",
                    ShadingMode::NAMES.join(", ")
                )
            })
    }
}

/// Which material term a mesh's vertex colours replace: OpenGL's glColorMaterial with
/// GL_COLOR_MATERIAL enabled, for GL_FRONT_AND_BACK. Meshes without vertex colours ignore it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ColorMaterial {
    /// The vertex colours are not used.
    None,
    /// GL_AMBIENT.
    Ambient,
    /// GL_DIFFUSE.
    Diffuse,
    /// GL_SPECULAR.
    Specular,
    /// GL_EMISSION.
    Emission,
    /// GL_AMBIENT_AND_DIFFUSE, GL's default once enabled.
    #[default]
    AmbientAndDiffuse,
}

impl ColorMaterial {
    /// Every mode, in the order of [`ColorMaterial::NAMES`].
    pub const ALL: [ColorMaterial; 6] = [
        ColorMaterial::None,
        ColorMaterial::Ambient,
        ColorMaterial::Diffuse,
        ColorMaterial::Specular,
        ColorMaterial::Emission,
        ColorMaterial::AmbientAndDiffuse,
    ];
    /// The names scene files use, in the order of [`ColorMaterial::ALL`].
    pub const NAMES: [&'static str; 6] = [
        "none",
        "ambient",
        "diffuse",
        "specular",
        "emission",
        "ambient_and_diffuse",
    ];

    /// The mode's name, as scene files spell it.
    pub fn name(self) -> &'static str {
        let i = ColorMaterial::ALL.iter().position(|&m| m == self);
        ColorMaterial::NAMES[i.unwrap_or(0)]
    }

    /// Whether the vertex colour replaces the ambient, diffuse, specular and emission terms,
    /// in that order.
    pub fn terms(self) -> [bool; 4] {
        match self {
            ColorMaterial::None => [false; 4],
            ColorMaterial::Ambient => [true, false, false, false],
            ColorMaterial::Diffuse => [false, true, false, false],
            ColorMaterial::Specular => [false, false, true, false],
            ColorMaterial::Emission => [false, false, false, true],
            ColorMaterial::AmbientAndDiffuse => [true, true, false, false],
        }
    }
}

impl std::str::FromStr for ColorMaterial {
    type Err = String;

    /// Parses one of [`ColorMaterial::NAMES`]; anything else is an error listing them.
    fn from_str(text: &str) -> Result<Self, String> {
        ColorMaterial::ALL
            .into_iter()
            .find(|m| m.name() == text)
            .ok_or_else(|| {
                format!(
                    "unknown color_material {text:?}: expected one of {}",
                    ColorMaterial::NAMES.join(", ")
                )
            })
    }
}

/// The specular term's form.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SpecularModel {
    /// `(N.H)^n` with the halfway vector, as OpenGL computes it.
    #[default]
    Blinn,
    /// `(R.V)^n`, Phong's original form.
    Phong,
}

/// Global switches of the lighting model (OpenGL's glLightModel plus ray-tracing settings).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lighting {
    /// Global ambient light (GL_LIGHT_MODEL_AMBIENT), default 0.2.
    pub ambient: Vec3,
    /// true: V runs from the point to the eye; false: the camera's backward axis (GL's default).
    pub local_viewer: bool,
    /// true: back faces take the negated normal (GL_LIGHT_MODEL_TWO_SIDE).
    pub two_sided: bool,
    /// Shading mode.
    pub shading: ShadingMode,
    /// Specular form.
    pub specular: SpecularModel,
    /// Cast shadow rays.
    pub shadows: bool,
    /// Ray-tree depth, 1 to [`MAX_DEPTH`]; the eye ray is depth 1.
    pub max_depth: u32,
    /// Shadow rays pass through transparent occluders, filtered by their `transparency`
    /// (true, the default), or every occluder blocks (false). Opaque occluders always block.
    pub transparent_shadows: bool,
    /// Adaptive ray-tree depth (Hall and Greenberg 1983): a reflection or refraction ray is not
    /// cast when the weight it would carry to the pixel (the product of the kr and kt along its
    /// path, largest channel) is below this. 0 casts every ray the materials ask for.
    pub adaptive_threshold: f32,
    /// How `fresnel = true` materials compute the Fresnel reflectance.
    pub fresnel: FresnelModel,
    /// In Phong mode, shadow rays leave from the smooth surface the vertex normals imply
    /// (Hanika 2021), which removes the blocky shadow terminator of coarse meshes. Default
    /// true; it never affects the OpenGL-equivalent modes (flat and Gouraud).
    pub shadow_terminator: bool,
    /// How a texture treats the specular term (GL_LIGHT_MODEL_COLOR_CONTROL).
    pub color_control: ColorControl,
    /// Reflected and refracted rays carry ray differentials (Igehy 1999), so a texture seen in
    /// a mirror or through glass is mipmapped by its footprint there (true, the default);
    /// false: only eye rays have a footprint, and the others read level 0.
    pub ray_differentials: bool,
}

/// Where the specular term goes relative to the texture (GL_LIGHT_MODEL_COLOR_CONTROL).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ColorControl {
    /// GL_SINGLE_COLOR, GL's default: the texture modulates the whole lit colour, specular
    /// highlight included.
    #[default]
    Single,
    /// GL_SEPARATE_SPECULAR_COLOR: the specular term is kept apart (clamped on its own) and
    /// added after texturing, so highlights stay the light's colour.
    Separate,
}

impl ColorControl {
    /// The names scene files use: `single`, `separate`.
    pub const NAMES: [&'static str; 2] = ["single", "separate"];
    /// Every mode, in the order of [`ColorControl::NAMES`].
    pub const ALL: [ColorControl; 2] = [ColorControl::Single, ColorControl::Separate];
}

/// The Fresnel reflectance formula for `fresnel = true` materials.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum FresnelModel {
    /// The unpolarised dielectric Fresnel equations (the mean of the s and p reflectances).
    #[default]
    Exact,
    /// Schlick's approximation `F0 + (1 - F0)(1 - cos)^5`.
    Schlick,
}

/// The most samples per pixel a scene may ask for ([`ImageSettings::samples`]): a render's
/// memory does not grow with the count, but its time does, linearly.
pub const MAX_SAMPLES: u32 = 1 << 16;

/// The deepest ray tree a scene may ask for ([`Lighting::max_depth`]): the recursion keeps a
/// few hundred bytes of stack per level, so this depth fits a 2 MiB worker stack many times.
pub const MAX_DEPTH: u32 = 256;

/// The default [`Lighting::adaptive_threshold`]: a branch below it cannot change an 8-bit
/// pixel by more than half a level (for radiance <= 1).
pub const DEFAULT_ADAPTIVE_THRESHOLD: f32 = 1.0 / 512.0;

impl Default for Lighting {
    fn default() -> Self {
        Lighting {
            ambient: Vec3::splat(0.2),
            local_viewer: false,
            two_sided: false,
            shading: ShadingMode::Phong,
            specular: SpecularModel::Blinn,
            shadows: true,
            max_depth: 5,
            transparent_shadows: true,
            adaptive_threshold: DEFAULT_ADAPTIVE_THRESHOLD,
            fresnel: FresnelModel::Exact,
            shadow_terminator: true,
            color_control: ColorControl::Single,
            ray_differentials: true,
        }
    }
}

/// A light with OpenGL's glLight parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    /// `[x, y, z, w]`: w = 0 is directional, (x, y, z) pointing toward the light; otherwise the
    /// light sits at (x, y, z) / w.
    pub position: Vec4,
    /// Ambient colour, default 0.
    pub ambient: Vec3,
    /// Diffuse colour, default 1.
    pub diffuse: Vec3,
    /// Specular colour, default 1.
    pub specular: Vec3,
    /// Spot axis, default (0, 0, -1). Unit length after validation.
    pub spot_direction: Vec3,
    /// Spot exponent, default 0, in [0, 128].
    pub spot_exponent: f32,
    /// Spot cutoff in degrees: [0, 90], or 180 (the default) for no spot.
    pub spot_cutoff: f32,
    /// `[constant, linear, quadratic]`, default [1, 0, 0], each >= 0, not all zero.
    pub attenuation: [f32; 3],
}

impl Default for Light {
    fn default() -> Self {
        Light {
            position: Vec4::new(0.0, 0.0, 1.0, 0.0),
            ambient: Vec3::ZERO,
            diffuse: Vec3::ONE,
            specular: Vec3::ONE,
            spot_direction: Vec3::new(0.0, 0.0, -1.0),
            spot_exponent: 0.0,
            spot_cutoff: 180.0,
            attenuation: [1.0, 0.0, 0.0],
        }
    }
}

impl Light {
    /// True for a directional light (w = 0).
    #[inline]
    pub fn is_directional(&self) -> bool {
        self.position.w == 0.0
    }
}

/// An index into [`Scene::materials`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct MaterialId(pub u32);

/// A material with OpenGL's glMaterial parameters plus the ray-tracing coefficients.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// The name it was declared under.
    pub name: String,
    /// Ambient reflectance, default 0.2.
    pub ambient: Vec3,
    /// Diffuse reflectance, default 0.8.
    pub diffuse: Vec3,
    /// Specular reflectance, default 0.
    pub specular: Vec3,
    /// Emission, default 0.
    pub emission: Vec3,
    /// Specular exponent, default 0, >= 0.
    pub shininess: f32,
    /// Mirror weight kr, default 0.
    pub reflectivity: Vec3,
    /// Transmission weight kt, default 0.
    pub transparency: Vec3,
    /// Index of refraction, default 1. The medium outside every object is taken as vacuum
    /// (1), so a ray entering refracts by 1/ior and a ray leaving by ior/1.
    pub ior: f32,
    /// Weight reflection and transmission by the Fresnel reflectance F: kr = F * reflectivity,
    /// kt = (1 - F) * transparency. Default false: the constant kr and kt.
    pub fresnel: bool,
    /// OpenGL's GL_BACK material, used for back faces under two-sided lighting; `None`: the
    /// back is lit with the front's reflectances, as after `glMaterial(GL_FRONT_AND_BACK, ...)`.
    pub back: Option<FaceMaterial>,
    /// The raw Wavefront MTL `illum` model (0..=10) when the material came from an MTL file that
    /// gives one; `None` otherwise (TOML materials, the default). The OBJ loader has already
    /// applied it to the other fields (the table is in the `obj` module's documentation).
    pub illum: Option<u8>,
    /// Which term a mesh's vertex colours replace, on both faces.
    pub color_material: ColorMaterial,
    /// Its textures, read with the hit's texture coordinates.
    pub maps: Maps,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            name: String::from("default"),
            ambient: Vec3::splat(0.2),
            diffuse: Vec3::splat(0.8),
            specular: Vec3::ZERO,
            emission: Vec3::ZERO,
            shininess: 0.0,
            reflectivity: Vec3::ZERO,
            transparency: Vec3::ZERO,
            ior: 1.0,
            fresnel: false,
            back: None,
            illum: None,
            color_material: ColorMaterial::default(),
            maps: Maps::default(),
        }
    }
}

/// The reflectances OpenGL keeps per face: the GL_FRONT or GL_BACK half of glMaterial's state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaceMaterial {
    /// Ambient reflectance.
    pub ambient: Vec3,
    /// Diffuse reflectance.
    pub diffuse: Vec3,
    /// Specular reflectance.
    pub specular: Vec3,
    /// Emission.
    pub emission: Vec3,
    /// Specular exponent, >= 0.
    pub shininess: f32,
}

impl Material {
    /// The front face's reflectances.
    #[inline]
    pub fn front_face(&self) -> FaceMaterial {
        FaceMaterial {
            ambient: self.ambient,
            diffuse: self.diffuse,
            specular: self.specular,
            emission: self.emission,
            shininess: self.shininess,
        }
    }

    /// The reflectances lighting a face: the back material for a back face when there is one.
    #[inline]
    pub fn face(&self, back_face: bool) -> FaceMaterial {
        match self.back {
            Some(back) if back_face => back,
            _ => self.front_face(),
        }
    }
}

/// A triangle mesh in world space.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// One unit normal per vertex (same length as `positions`): the file's `vn` where given and
    /// non-zero, otherwise the angle-weighted average of the adjacent face normals.
    pub normals: Vec<Vec3>,
    /// Triangles, counter-clockwise seen from the front; every index < `positions.len()`.
    pub indices: Vec<[u32; 3]>,
    /// One colour per vertex, each component in [0, 1] (OBJ's `v x y z r g b`), or empty.
    /// Interpolated like the normals; the material's `color_material` says what it replaces.
    pub colors: Vec<Vec3>,
    /// One texture coordinate per vertex (OBJ's `vt`), or empty: then every point of the mesh
    /// reads its textures at (0, 0), as OpenGL draws with the current texture coordinate.
    pub uvs: Vec<Vec2>,
}

/// An analytic sphere in world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    /// Centre.
    pub center: Vec3,
    /// Radius, > 0.
    pub radius: f32,
    /// Only the inside shows: the surface faces inward (NFF's negative radii), as for
    /// [`Cone::inside`].
    pub inside: bool,
}

/// An open cone frustum, or a cylinder when the radii are equal: no end caps (NFF's `c`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cone {
    /// Centre of the base disc.
    pub base: Vec3,
    /// Radius at the base, >= 0. NFF's negative radii (only the inside shows) are stored with
    /// `inside` set and the radii made positive.
    pub base_radius: f32,
    /// Centre of the apex disc, != base.
    pub apex: Vec3,
    /// Radius at the apex, >= 0; not both radii 0.
    pub apex_radius: f32,
    /// Only the inside shows: the surface faces inward.
    pub inside: bool,
}

/// A mesh placed by an affine transform. Every instance of one mesh shares it (and the
/// renderer builds one bottom-level BVH for it); only the transform is per instance.
#[derive(Clone, Debug, PartialEq)]
pub struct Instance {
    /// The mesh in its own (object) coordinates: positions as its file gives them, normals in
    /// the same frame, triangles counter-clockwise from the front.
    pub mesh: Arc<Mesh>,
    /// Object to scene coordinates (relative to [`Scene::origin`]): finite and invertible,
    /// with a finite inverse. Positions go by it, normals by its inverse transpose; a
    /// mirroring transform keeps the front faces in front, as the loaders' reversal of the
    /// winding does for a baked mesh.
    pub to_scene: Affine3A,
}

impl Instance {
    /// The scene-space box of the placed mesh: its object box's corners transformed (in f32,
    /// for framing; the BVH bounds its own boxes conservatively). `None` for an empty mesh.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for &p in &self.mesh.positions {
            lo = lo.min(p);
            hi = hi.max(p);
        }
        if self.mesh.positions.is_empty() {
            return None;
        }
        let mut min = Vec3::splat(f32::INFINITY);
        let mut max = Vec3::splat(f32::NEG_INFINITY);
        for corner in 0..8 {
            let pick = |axis: usize| if corner >> axis & 1 == 0 { lo } else { hi };
            let c = Vec3::new(pick(0).x, pick(1).y, pick(2).z);
            let w = self.to_scene.transform_point3(c);
            min = min.min(w);
            max = max.max(w);
        }
        Some((min, max))
    }
}

/// The geometry of one object.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A triangle mesh, in scene coordinates.
    Mesh(Mesh),
    /// A shared mesh placed by a transform.
    Instance(Instance),
    /// An analytic sphere.
    Sphere(Sphere),
    /// An open cone or cylinder.
    Cone(Cone),
}

/// One shape with one material.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// The geometry, in scene coordinates (an instance's through its transform).
    pub shape: Shape,
    /// Its material.
    pub material: MaterialId,
}

impl Scene {
    /// Moves the whole scene (geometry, positional lights, camera) by `-camera.eye`, so the
    /// eye sits at the origin, and returns the offset applied.
    ///
    /// f32 has 24 bits: 1e6 units from the origin its spacing is 0.0625. Rendering in
    /// camera-relative coordinates keeps full precision where the camera looks, so a scene far
    /// from the origin renders like the same scene near it. Distances, normals and every
    /// shading quantity are unchanged by the translation.
    pub fn recenter_on_eye(&mut self) -> Vec3 {
        let offset = -self.camera.eye;
        if offset == Vec3::ZERO {
            return offset;
        }
        self.origin -= offset.as_dvec3();
        self.camera.eye += offset;
        self.camera.look_at += offset;
        for light in &mut self.lights {
            if light.position.w != 0.0 {
                let p = light.position.truncate() / light.position.w + offset;
                light.position = p.extend(1.0);
            }
        }
        for object in &mut self.objects {
            match &mut object.shape {
                Shape::Mesh(mesh) => mesh.positions.iter_mut().for_each(|p| *p += offset),
                Shape::Instance(instance) => {
                    instance.to_scene.translation += glam::Vec3A::from(offset)
                }
                Shape::Sphere(sphere) => sphere.center += offset,
                Shape::Cone(cone) => {
                    cone.base += offset;
                    cone.apex += offset;
                }
            }
        }
        offset
    }
}
