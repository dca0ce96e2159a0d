//! Eric Haines' Neutral File Format (NFF), the format of the Standard Procedural Databases (SPD).
//!
//! # Reading
//!
//! The file is read as a stream of whitespace-separated tokens, each tagged with its 1-based
//! line; `#` starts a comment that runs to the end of the line. Line breaks carry no meaning,
//! so the SPD generators' one-line `c` entities, `b` before `v`, and numbers such as `-0` or
//! `1.11022e-16` are all accepted. The entities:
//!
//! | entity | meaning |
//! |---|---|
//! | `v` + `from x y z`, `at x y z`, `up x y z`, `angle deg`, `hither h`, `resolution w h` | the view; the six sub-entities may come in any order, `hither` may be left out; exactly one `v` per file |
//! | `b r g b` | background colour (default black) |
//! | `l x y z [r g b]` | positional light, optionally coloured |
//! | `f r g b Kd Ks Shine T ior` | the material of all following objects |
//! | `c bx by bz r0 ax ay az r1` | open cone or cylinder, no end caps |
//! | `s x y z r` | sphere |
//! | `p n` + n times `x y z` | planar polygon |
//! | `pp n` + n times `x y z nx ny nz` | polygonal patch with vertex normals |
//!
//! Every error names the line of the offending token; a file that ends in the middle of an
//! entity is reported at the line where that entity starts. Rejected: a bad or non-finite
//! number (`1.2.3`, `nan`, `inf`, values beyond `f32`), an unknown command, a missing or
//! repeated `v`, a `v` without `from`, `at`, `up`, `angle` or `resolution`, a zero-length `up`
//! or one parallel to the view direction, `from == at`, an angle outside (0, 180), a resolution
//! below 1 or above [`MAX_IMAGE_SIDE`] per side or [`MAX_IMAGE_PIXELS`] in all, negative
//! colours or material weights, `T > 0` with `ior <= 0`, a sphere of radius 0, a cone with both
//! radii 0, radii of opposite signs, or base == apex, and `p` / `pp` with fewer than 3 or more
//! than [`MAX_POLYGON_VERTICES`] vertices, or more vertices than the tokens left in the file
//! could hold (checked before anything is allocated).
//!
//! # Mapping onto the scene model
//!
//! - **Camera**: eye = `from`, look_at = `at`, up = `up`. NFF's `angle` runs between the
//!   *centres* of the top and bottom pixel rows, while [`Camera::fov_y`] runs edge to edge as
//!   in `gluPerspective`, so `fov_y = 2 atan(tan(angle / 2) * h / (h - 1))` with `h` the
//!   vertical resolution (for `h = 1`, `fov_y = angle`). Pixels are square (NFF's aspect 1),
//!   so the horizontal field follows from width / height. `hither` is ignored (eye rays start
//!   at the eye; yon is at infinity as in NFF).
//! - **Image**: `resolution` gives width and height; `b` the background (default black);
//!   linear encoding, 1 sample.
//! - **Lights**: positional (w = 1), no attenuation, no spot, ambient 0, diffuse = specular =
//!   the light's colour. A light without a colour gets the SPD's suggested intensity
//!   `sqrt(n) / (2n)` grey, n being the number of lights in the file.
//! - **Global ambient** ([`Lighting::ambient`]): the same `sqrt(n) / (2n)` grey (the SPD
//!   suggests it "for each light (and the ambient)"); 0.2 when the file has no light.
//! - **Lighting model**: [`Lighting::default`] except `specular = Phong` (the SPD asks for "a
//!   simple Phong highlight"): Phong shading (so `pp` patches are smooth), shadows on, maximum
//!   depth 5, one-sided lighting, the default adaptive threshold.
//! - **Materials**: each `f` becomes one material, named `nff0`, `nff1`, ... in file order:
//!   diffuse = ambient = Kd * (r, g, b) (so the ambient term is ka * Ia with ka the diffuse
//!   colour), specular = Ks grey, shininess = Shine, reflectivity = Ks grey (in NFF Ks is both
//!   the highlight and the mirror weight), transparency = T grey, ior = the file's ior when
//!   T > 0 and 1 otherwise (the SPD writes ior 0 for opaque materials), no Fresnel, no
//!   emission. Objects before the first `f` use the material `f 1 1 1 1 0 0 0 1` (white,
//!   diffuse only), added as `nff_default` only when used.
//! - **Spheres** (`s`): one [`Shape::Sphere`] each; a negative radius becomes `inside` with
//!   the radius made positive, as for cones.
//! - **Cones** (`c`): one [`Shape::Cone`] each; negative radii (only the inside shows) become
//!   their absolute values with `inside = true`. A zero radius goes with either sign.
//! - **Polygons** (`p`, `pp`): triangulated by ear clipping ([`triangulate_polygon`], correct
//!   for concave faces such as the gears' 144-vertex ones). Consecutive polygons and patches
//!   with the same material (no other entity between them) form one [`Shape::Mesh`], each
//!   polygon with its own vertices. A `p` polygon's vertex normals are its unit Newell normal;
//!   a `pp` patch's are the file's, normalised, with the Newell normal standing in for a
//!   zero-length one.
//! - **Winding**: NFF lists vertices counter-clockwise seen from the visible side, which is
//!   what [`Mesh`] expects, so the order is kept. Measured on the SPD data (tests/nff.rs), with
//!   the right-hand rule (normal = (b - a) x (c - a)): all 256 faces of tetra_s4 (64 closed
//!   tetrahedra) wind outward, all 128 facets of mount_s3 wind toward +z (up) and teapot's
//!   ground quads toward the camera, and all 2256 patches of teapot_s6 have every vertex normal
//!   on the side of their winding normal. So NFF.TXT's "counter-clockwise in right-handed
//!   coordinates" holds as written. A patch whose given normals *all* point against its
//!   winding normal (none in the SPD) has its triangles reversed so that the winding agrees
//!   with the normals; mixed patches keep the file's winding.

use std::path::Path;

use glam::{DVec3, Vec3, Vec4};

use crate::anchor::{local, Anchor};

use crate::error::{quote, SceneError};
use crate::model::{
    Camera, ColorMaterial, Cone, Encoding, ImageSettings, Light, Lighting, Material, MaterialId,
    Mesh, Object, Scene, Shape, SpecularModel, Sphere,
};
use crate::polygon::{newell_normal, triangulate_polygon};
use crate::toml_format::{MAX_IMAGE_PIXELS, MAX_IMAGE_SIDE};

/// The largest vertex count accepted for one `p` or `pp`. Ear clipping
/// ([`triangulate_polygon`]) takes time quadratic in the count: a polygon of this many
/// vertices, convex or star-shaped, triangulates in well under a second; one of 100,000 took
/// most of a minute.
pub const MAX_POLYGON_VERTICES: u64 = 10_000;

/// How many entities of each kind an NFF file held, as read (before triangulation).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NffCounts {
    /// `s` entities.
    pub spheres: usize,
    /// `c` entities with equal radii.
    pub cylinders: usize,
    /// `c` entities with unequal radii.
    pub cones: usize,
    /// `p` entities.
    pub polygons: usize,
    /// `pp` entities.
    pub patches: usize,
    /// `l` entities.
    pub lights: usize,
    /// `f` entities.
    pub materials: usize,
}

/// Reads an NFF file (see the module documentation).
pub fn load_nff(path: &Path) -> Result<Scene, SceneError> {
    load_nff_with(path, Anchor::World)
}

/// [`load_nff`] with positions relative to `anchor` (see [`crate::load_with`]).
pub(crate) fn load_nff_with(path: &Path, anchor: Anchor) -> Result<Scene, SceneError> {
    let text = crate::input::read_input_text(path)
        .map_err(|e| SceneError::new(path, format!("cannot read NFF file: {e}")))?;
    parse_nff_with(&text, path, anchor).map(|(scene, _)| scene)
}

/// Parses NFF text; `file` names it in error messages.
pub fn parse_nff(text: &str, file: &Path) -> Result<Scene, SceneError> {
    parse_nff_counted(text, file).map(|(scene, _)| scene)
}

/// As [`parse_nff`], also returning how many entities of each kind the file held.
pub fn parse_nff_counted(text: &str, file: &Path) -> Result<(Scene, NffCounts), SceneError> {
    parse_nff_with(text, file, Anchor::World)
}

fn parse_nff_with(
    text: &str,
    file: &Path,
    anchor: Anchor,
) -> Result<(Scene, NffCounts), SceneError> {
    let mut tokens = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("");
        tokens.extend(line.split_whitespace().map(|t| Tok {
            text: t,
            line: i + 1,
        }));
    }
    // The view's `from`, looked up before parsing (the view may follow the geometry); a
    // malformed one is reported by the parse itself.
    let from = tokens
        .windows(4)
        .find(|w| w[0].text == "from")
        .and_then(|w| {
            let n = |t: &Tok| t.text.parse::<f64>().ok().filter(|x| x.is_finite());
            Some(DVec3::new(n(&w[1])?, n(&w[2])?, n(&w[3])?))
        });
    let mut p = Parser {
        tokens,
        pos: 0,
        file,
        last_line: text.lines().count().max(1),
        origin: anchor.resolve(from),
    };
    p.parse()
}

#[derive(Clone, Copy)]
struct Tok<'a> {
    text: &'a str,
    line: usize,
}

struct Parser<'a> {
    tokens: Vec<Tok<'a>>,
    pos: usize,
    file: &'a Path,
    last_line: usize,
    /// Where the scene's f32 coordinates have their origin ([`Scene::origin`]).
    origin: DVec3,
}

struct View {
    camera: Camera,
    width: u32,
    height: u32,
}

/// The polygons being gathered into one mesh.
struct PendingMesh {
    material: MaterialId,
    mesh: Mesh,
}

fn is_number(t: &str) -> bool {
    t.parse::<f64>().is_ok() || t.eq_ignore_ascii_case("nan")
}

impl<'a> Parser<'a> {
    fn err(&self, line: usize, key: &str, message: impl Into<String>) -> SceneError {
        SceneError::new(self.file, message)
            .at_line(line)
            .with_key(key)
    }

    fn peek(&self) -> Option<Tok<'a>> {
        self.tokens.get(self.pos).copied()
    }

    /// The next token of an entity that started at `start` (for the end-of-file message).
    fn next(&mut self, key: &str, start: usize, what: &str) -> Result<Tok<'a>, SceneError> {
        self.next_part(key, start, what, "")
    }

    /// [`Parser::next`] for component `part` (" x", " r", ...) of `what`: the label is only
    /// formatted for an error (formatted per number, it was two fifths of the SPD teapot's
    /// load instructions; the load went from 30 to 17 ms).
    fn next_part(
        &mut self,
        key: &str,
        start: usize,
        what: &str,
        part: &str,
    ) -> Result<Tok<'a>, SceneError> {
        match self.peek() {
            Some(t) => {
                self.pos += 1;
                Ok(t)
            }
            None => Err(self.err(
                start,
                key,
                format!("unexpected end of file: expected {what}{part}"),
            )),
        }
    }

    fn num(&mut self, key: &str, start: usize, what: &str) -> Result<f32, SceneError> {
        self.num_part(key, start, what, "")
    }

    /// [`Parser::num`] for component `part` of `what` (see [`Parser::next_part`]).
    fn num_part(
        &mut self,
        key: &str,
        start: usize,
        what: &str,
        part: &str,
    ) -> Result<f32, SceneError> {
        self.num_part_f64(key, start, what, part).map(|x| x as f32)
    }

    /// [`Parser::num_part`] as read, in f64 (a number f32 cannot hold is an error all the same).
    fn num_part_f64(
        &mut self,
        key: &str,
        start: usize,
        what: &str,
        part: &str,
    ) -> Result<f64, SceneError> {
        let t = self.next_part(key, start, what, part)?;
        match t.text.parse::<f64>() {
            Ok(x) if (x as f32).is_finite() => Ok(x),
            Ok(_) => Err(self.err(
                t.line,
                key,
                format!("{what}{part}: not a finite number: '{}'", quote(t.text)),
            )),
            Err(_) => Err(self.err(
                t.line,
                key,
                format!("{what}{part}: bad number '{}'", quote(t.text)),
            )),
        }
    }

    /// A position: read in f64 and rounded once, relative to the scene's origin.
    fn point(&mut self, key: &str, start: usize, what: &str) -> Result<Vec3, SceneError> {
        let p = DVec3::new(
            self.num_part_f64(key, start, what, " x")?,
            self.num_part_f64(key, start, what, " y")?,
            self.num_part_f64(key, start, what, " z")?,
        );
        Ok(local(p, self.origin))
    }

    fn vec3(&mut self, key: &str, start: usize, what: &str) -> Result<Vec3, SceneError> {
        Ok(Vec3::new(
            self.num_part(key, start, what, " x")?,
            self.num_part(key, start, what, " y")?,
            self.num_part(key, start, what, " z")?,
        ))
    }

    fn color(&mut self, key: &str, start: usize, what: &str) -> Result<Vec3, SceneError> {
        let line = self.peek().map_or(start, |t| t.line);
        let c = Vec3::new(
            self.num_part(key, start, what, " r")?,
            self.num_part(key, start, what, " g")?,
            self.num_part(key, start, what, " b")?,
        );
        if c.min_element() < 0.0 {
            return Err(self.err(line, key, format!("{what} must not be negative, got {c}")));
        }
        Ok(c)
    }

    fn non_negative(&mut self, key: &str, start: usize, what: &str) -> Result<f32, SceneError> {
        let line = self.peek().map_or(start, |t| t.line);
        let x = self.num(key, start, what)?;
        if x < 0.0 {
            return Err(self.err(line, key, format!("{what} must be >= 0, got {x}")));
        }
        Ok(x)
    }

    fn int(&mut self, key: &str, start: usize, what: &str) -> Result<(u64, usize), SceneError> {
        let t = self.next(key, start, what)?;
        match t.text.parse::<u64>() {
            Ok(n) => Ok((n, t.line)),
            Err(_) => Err(self.err(
                t.line,
                key,
                format!(
                    "{what}: expected a non-negative integer, got '{}'",
                    quote(t.text)
                ),
            )),
        }
    }

    fn parse(&mut self) -> Result<(Scene, NffCounts), SceneError> {
        let mut counts = NffCounts::default();
        let mut view: Option<View> = None;
        let mut background = Vec3::ZERO;
        let mut lights: Vec<(Vec3, Option<Vec3>)> = Vec::new();
        let mut materials: Vec<Material> = Vec::new();
        let mut current: Option<MaterialId> = None;
        let mut default_id: Option<MaterialId> = None;
        let mut objects: Vec<Object> = Vec::new();
        let mut pending: Option<PendingMesh> = None;

        while let Some(t) = self.peek() {
            self.pos += 1;
            let line = t.line;
            match t.text {
                "v" => {
                    if view.is_some() {
                        return Err(self.err(line, "v", "a second view (v): only one is allowed"));
                    }
                    view = Some(self.view(line)?);
                }
                "b" => background = self.color("b", line, "background")?,
                "l" => {
                    let pos = self.point("l", line, "position")?;
                    let color = match self.peek() {
                        Some(t) if is_number(t.text) => Some(self.color("l", line, "colour")?),
                        _ => None,
                    };
                    lights.push((pos, color));
                    counts.lights += 1;
                }
                "f" => {
                    flush(&mut pending, &mut objects);
                    let m = self.material(line, materials.len())?;
                    materials.push(m);
                    current = Some(MaterialId((materials.len() - 1) as u32));
                    counts.materials += 1;
                }
                "s" | "c" | "p" | "pp" => {
                    let material = match current {
                        Some(id) => id,
                        None => *default_id.get_or_insert_with(|| {
                            materials.push(default_material());
                            MaterialId((materials.len() - 1) as u32)
                        }),
                    };
                    match t.text {
                        "s" => {
                            flush(&mut pending, &mut objects);
                            let center = self.point("s", line, "centre")?;
                            let radius = self.num("s", line, "radius")?;
                            if radius == 0.0 {
                                return Err(self.err(line, "s", "sphere radius must not be 0"));
                            }
                            objects.push(Object {
                                shape: Shape::Sphere(Sphere {
                                    center,
                                    radius: radius.abs(),
                                    inside: radius < 0.0,
                                }),
                                material,
                            });
                            counts.spheres += 1;
                        }
                        "c" => {
                            flush(&mut pending, &mut objects);
                            let cone = self.cone(line)?;
                            if cone.base_radius == cone.apex_radius {
                                counts.cylinders += 1;
                            } else {
                                counts.cones += 1;
                            }
                            objects.push(Object {
                                shape: Shape::Cone(cone),
                                material,
                            });
                        }
                        kind => {
                            let patch = kind == "pp";
                            if pending.as_ref().is_some_and(|p| p.material != material) {
                                flush(&mut pending, &mut objects);
                            }
                            let mesh = &mut pending
                                .get_or_insert_with(|| PendingMesh {
                                    material,
                                    mesh: Mesh::default(),
                                })
                                .mesh;
                            self.polygon(line, patch, mesh)?;
                            if patch {
                                counts.patches += 1;
                            } else {
                                counts.polygons += 1;
                            }
                        }
                    }
                }
                other => {
                    return Err(self.err(
                        line,
                        other,
                        format!(
                            "unknown command '{}' (expected v, b, l, f, c, s, p or pp)",
                            quote(other)
                        ),
                    ))
                }
            }
        }
        flush(&mut pending, &mut objects);

        let view = view.ok_or_else(|| {
            SceneError::new(self.file, "no view (v): an NFF file must give one")
                .at_line(self.last_line)
        })?;
        let n = lights.len();
        let suggested = if n == 0 {
            0.2
        } else {
            (n as f32).sqrt() / (2.0 * n as f32)
        };
        let lights = lights
            .into_iter()
            .map(|(p, c)| {
                let c = c.unwrap_or(Vec3::splat(suggested));
                Light {
                    position: Vec4::new(p.x, p.y, p.z, 1.0),
                    ambient: Vec3::ZERO,
                    diffuse: c,
                    specular: c,
                    ..Light::default()
                }
            })
            .collect();
        let scene = Scene {
            camera: view.camera,
            image: ImageSettings {
                width: view.width,
                height: view.height,
                background,
                encoding: Encoding::Linear,
                samples: 1,
            },
            lighting: Lighting {
                ambient: Vec3::splat(suggested),
                specular: SpecularModel::Phong,
                ..Lighting::default()
            },
            lights,
            origin: self.origin,
            headlight: false,
            materials,
            objects,
            textures: Vec::new(),
            warnings: Vec::new(),
            animation: None,
        };
        Ok((scene, counts))
    }

    fn view(&mut self, start: usize) -> Result<View, SceneError> {
        let mut from = None;
        let mut at = None;
        let mut up = None;
        let mut angle = None;
        let mut hither = None;
        let mut resolution = None;
        while let Some(t) = self.peek() {
            let slot_seen = match t.text {
                "from" => from.is_some(),
                "at" => at.is_some(),
                "up" => up.is_some(),
                "angle" => angle.is_some(),
                "hither" => hither.is_some(),
                "resolution" => resolution.is_some(),
                _ => break,
            };
            if slot_seen {
                return Err(self.err(
                    t.line,
                    t.text,
                    format!("'{}' given twice in v", quote(t.text)),
                ));
            }
            self.pos += 1;
            let key = t.text;
            match key {
                "from" => from = Some(self.point(key, t.line, "from")?),
                "at" => at = Some(self.point(key, t.line, "at")?),
                "up" => {
                    let u = self.vec3(key, t.line, "up")?;
                    if u.length_squared() == 0.0 {
                        return Err(self.err(t.line, key, "up must not be zero-length"));
                    }
                    up = Some((u, t.line));
                }
                "angle" => {
                    let a = self.num(key, t.line, "angle")?;
                    if !(a > 0.0 && a < 180.0) {
                        return Err(self.err(
                            t.line,
                            key,
                            format!("angle must be in (0, 180) degrees, got {a}"),
                        ));
                    }
                    angle = Some(a);
                }
                "hither" => hither = Some(self.num(key, t.line, "hither")?),
                _ => {
                    let (w, _) = self.int(key, t.line, "resolution width")?;
                    let (h, _) = self.int(key, t.line, "resolution height")?;
                    let side = MAX_IMAGE_SIDE as u64;
                    if w == 0 || h == 0 {
                        return Err(self.err(
                            t.line,
                            key,
                            format!("resolution must be at least 1 x 1, got {w} x {h}"),
                        ));
                    }
                    if w > side || h > side {
                        return Err(self.err(
                            t.line,
                            key,
                            format!("image too large: {w} x {h} (each side at most {side})"),
                        ));
                    }
                    if w * h > MAX_IMAGE_PIXELS as u64 {
                        return Err(self.err(
                            t.line,
                            key,
                            format!(
                                "image too large: {w} x {h} = {} pixels exceeds {MAX_IMAGE_PIXELS}",
                                w * h
                            ),
                        ));
                    }
                    resolution = Some((w as u32, h as u32));
                }
            }
        }
        let missing = |what: &str| self.err(start, "v", format!("the view has no '{what}'"));
        let from = from.ok_or_else(|| missing("from"))?;
        let at = at.ok_or_else(|| missing("at"))?;
        let (up, up_line) = up.ok_or_else(|| missing("up"))?;
        let angle = angle.ok_or_else(|| missing("angle"))?;
        let (width, height) = resolution.ok_or_else(|| missing("resolution"))?;
        let dir = at - from;
        if dir.length_squared() == 0.0 {
            return Err(self.err(start, "v", format!("from and at are the same point {from}")));
        }
        if dir.normalize().cross(up.normalize()).length() < 1e-6 {
            return Err(self.err(up_line, "up", "up is parallel to the view direction"));
        }
        Ok(View {
            camera: Camera {
                eye: from,
                look_at: at,
                up,
                fov_y: nff_fov_y(angle, height),
            },
            width,
            height,
        })
    }

    fn material(&mut self, line: usize, index: usize) -> Result<Material, SceneError> {
        let rgb = self.color("f", line, "colour")?;
        let kd = self.non_negative("f", line, "Kd")?;
        let ks = self.non_negative("f", line, "Ks")?;
        let shine = self.non_negative("f", line, "Shine")?;
        let t = self.non_negative("f", line, "T")?;
        let ior_line = self.peek().map_or(line, |t| t.line);
        let ior = self.num("f", line, "index of refraction")?;
        if t > 0.0 && ior <= 0.0 {
            return Err(self.err(
                ior_line,
                "f",
                format!("index of refraction must be > 0 for a transmitting material, got {ior}"),
            ));
        }
        Ok(Material {
            name: format!("nff{index}"),
            ambient: rgb * kd,
            diffuse: rgb * kd,
            specular: Vec3::splat(ks),
            emission: Vec3::ZERO,
            shininess: shine,
            reflectivity: Vec3::splat(ks),
            transparency: Vec3::splat(t),
            ior: if t > 0.0 { ior } else { 1.0 },
            fresnel: false,
            illum: None,
            back: None,
            color_material: ColorMaterial::default(),
            maps: crate::texture::Maps::default(),
        })
    }

    fn cone(&mut self, line: usize) -> Result<Cone, SceneError> {
        let base = self.point("c", line, "base")?;
        let r0 = self.num("c", line, "base radius")?;
        let apex = self.point("c", line, "apex")?;
        let r1 = self.num("c", line, "apex radius")?;
        if r0 == 0.0 && r1 == 0.0 {
            return Err(self.err(line, "c", "cone radii must not both be 0"));
        }
        if (r0 < 0.0 && r1 > 0.0) || (r0 > 0.0 && r1 < 0.0) {
            return Err(self.err(
                line,
                "c",
                format!("cone radii must have the same sign, got {r0} and {r1}"),
            ));
        }
        if base == apex {
            return Err(self.err(
                line,
                "c",
                format!("cone base and apex are the same point {base}"),
            ));
        }
        Ok(Cone {
            base,
            base_radius: r0.abs(),
            apex,
            apex_radius: r1.abs(),
            inside: r0 < 0.0 || r1 < 0.0,
        })
    }

    fn polygon(&mut self, line: usize, patch: bool, mesh: &mut Mesh) -> Result<(), SceneError> {
        let key = if patch { "pp" } else { "p" };
        let (n, count_line) = self.int(key, line, "vertex count")?;
        if n < 3 {
            return Err(self.err(
                count_line,
                key,
                format!("a polygon needs at least 3 vertices, got {n}"),
            ));
        }
        if n > MAX_POLYGON_VERTICES {
            return Err(self.err(
                count_line,
                key,
                format!("vertex count {n} exceeds the limit {MAX_POLYGON_VERTICES}"),
            ));
        }
        let per = if patch { 6 } else { 3 };
        let left = (self.tokens.len() - self.pos) as u64;
        if left < n * per {
            return Err(self.err(
                count_line,
                key,
                format!(
                    "unexpected end of file: {n} vertices need {} numbers, only {left} tokens remain",
                    n * per
                ),
            ));
        }
        let n = n as usize;
        let mut points = Vec::with_capacity(n);
        let mut given = Vec::with_capacity(if patch { n } else { 0 });
        for _ in 0..n {
            points.push(self.point(key, line, "vertex")?);
            if patch {
                given.push(self.vec3(key, line, "vertex normal")?);
            }
        }
        let facet = newell_normal(&points).normalize_or_zero();
        let mut tris = triangulate_polygon(&points);
        let normals: Vec<Vec3> = if patch {
            let normals: Vec<Vec3> = given
                .iter()
                .map(|g| match g.try_normalize() {
                    Some(u) => u,
                    None => facet,
                })
                .collect();
            // A patch whose normals all point against its winding: reverse the winding.
            if facet != Vec3::ZERO && normals.iter().all(|m| m.dot(facet) < 0.0) {
                for t in &mut tris {
                    t.swap(1, 2);
                }
            }
            normals
        } else {
            vec![facet; n]
        };
        let base = mesh.positions.len() as u32;
        mesh.positions.extend_from_slice(&points);
        mesh.normals.extend(normals);
        mesh.indices
            .extend(tris.into_iter().map(|t| t.map(|i| i + base)));
        Ok(())
    }
}

/// Ends the mesh being gathered, if any.
fn flush(pending: &mut Option<PendingMesh>, objects: &mut Vec<Object>) {
    if let Some(p) = pending.take() {
        objects.push(Object {
            shape: Shape::Mesh(p.mesh),
            material: p.material,
        });
    }
}

/// The material of objects before any `f`: `f 1 1 1 1 0 0 0 1`.
fn default_material() -> Material {
    Material {
        name: "nff_default".into(),
        ambient: Vec3::ONE,
        diffuse: Vec3::ONE,
        specular: Vec3::ZERO,
        emission: Vec3::ZERO,
        shininess: 0.0,
        reflectivity: Vec3::ZERO,
        transparency: Vec3::ZERO,
        ior: 1.0,
        fresnel: false,
        illum: None,
        back: None,
        color_material: ColorMaterial::default(),
        maps: crate::texture::Maps::default(),
    }
}

/// Converts NFF's `angle` (degrees, between the centres of the top and bottom pixel rows) for
/// an image `height` pixels tall into the edge-to-edge vertical field of view of
/// [`Camera::fov_y`]: `2 atan(tan(angle / 2) * height / (height - 1))`, or `angle` itself when
/// `height` is 1.
pub fn nff_fov_y(angle: f32, height: u32) -> f32 {
    if height <= 1 {
        return angle;
    }
    let h = height as f64;
    let half = (angle as f64).to_radians() / 2.0;
    (2.0 * (half.tan() * h / (h - 1.0)).atan()).to_degrees() as f32
}
