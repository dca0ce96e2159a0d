//! Wavefront OBJ meshes and their MTL materials, read as `tobj` 4.0.5 reads them.
//!
//! The geometry is read by [`crate::obj_read`], which returns what tobj's `load_obj_buf`
//! returns with `single_index` and `triangulate` on, in parallel; MTL files go to tobj's
//! `load_mtl_buf`. tobj's semantics fan every polygon from its first vertex and ignore
//! smoothing groups, so before the text is read whitted rewrites two kinds of face: a concave
//! one becomes its ear-clipped triangles (in its best-fit plane, [`crate::polygon`]), and in a
//! file with `s` statements and no `vn` every corner gets the normal of its smoothing group as
//! a `vn` ([`crate::smoothing`]). Points and lines are skipped, with a warning.
//!
//! Because tobj panics or indexes out of bounds on some malformed input, and so that every
//! error names its line, every file is checked here first ([`crate::obj_check`]), and the texts
//! are read only after that (inside `catch_unwind` as a last resort):
//!
//! - `v` lines must have three finite numbers; `f` indices must be non-zero integers naming an
//!   existing `v` / `vt` / `vn` (negative indices count back from the last one defined);
//! - in MTL files a one-number colour (`Kd 0.8`, legal MTL meaning grey) is expanded to three
//!   numbers; a colour with two or no numbers, or in the `spectral` / `xyz` forms, is an error.
//!
//! Normals: a vertex takes its `vn` when that is finite and non-zero (normalised), otherwise the
//! angle-weighted normal computed from the faces ([`compute_vertex_normals`]). If only some face
//! corners of an object carry a `vn`, the file's normals of that object are ignored.
//!
//! Materials: a `mtllib` that cannot be read or parsed is an error naming the MTL file;
//! `usemtl` with a name no MTL defines is tolerated (that part gets no MTL material). The MTL
//! fields map as `Ka` ambient, `Kd` diffuse, `Ks` specular, `Ke` emission, `Ns` shininess
//! (kept as written, MTL's 0..1000 range is not rescaled), `Ni` ior (a value <= 0, written by
//! some exporters, means 1), `d` dissolve (with `d = 1 - Tr` when only `Tr` is given), and
//! `illum` (stored raw in [`Material::illum`] and interpreted as below). Absent fields keep
//! [`Material::default`]'s OpenGL values.
//!
//! # Illumination models (`illum`)
//!
//! whitted always ray traces and has no texture or reflection maps, so each Wavefront model maps
//! onto the nearest combination of its terms. In the table, "as 2" means the material exactly as
//! read (Ka, Kd, Ks, Ns, Ke), with no mirror (`reflectivity` 0) and opaque.
//!
//! | illum | Wavefront meaning | mapping |
//! |---|---|---|
//! | 0 | colour on, ambient off | constant Kd: `emission = Kd`, ambient = diffuse = specular = 0 |
//! | 1 | ambient + Lambert | as 2 with `specular = 0` |
//! | 2 | + Blinn highlight (Ks, Ns) | as read |
//! | 3 | + ray-traced reflection | as 2 with `reflectivity = Ks` |
//! | 4 | glass | `transparency = 1 - d`, `reflectivity = Ks`, highlights kept, `ior = Ni` |
//! | 5 | reflection with Fresnel | `reflectivity = Ks`, `fresnel = true` |
//! | 6 | refraction and reflection, no Fresnel | `reflectivity = Ks`, `transparency = 1 - d`, `ior = Ni` |
//! | 7 | refraction and reflection with Fresnel | as 6 with `fresnel = true` |
//! | 8 | reflection map only, no ray tracing | as 2 (whitted has no maps) |
//! | 9 | glass without ray tracing | `transparency = 1 - d`, `ior = 1` (no bending), `reflectivity = 0` |
//! | 10 | shadows onto invisible surfaces | as 2 (no shadow-only surfaces in whitted) |
//! | absent | | as 2 with `transparency = 1 - d` (what most exporters mean by `d`) |
//!
//! For illum 0-3, 5, 8 and 10 the material is opaque (`transparency = 0`): there `d` is
//! Wavefront's *dissolve*, a blend with what lies behind that does not bend or filter light,
//! which whitted does not implement; only the glass models (4, 6, 7, 9) and an absent illum turn
//! `1 - d` into transmission. `Ni` is kept as the ior everywhere except 9, but only matters
//! where something is transmitted. An `illum` that is not an integer in 0..=10 is an error
//! naming the MTL file and line.

use std::cell::RefCell;
use std::io::Cursor;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Affine3A, DMat4, DVec2, DVec3, Vec2, Vec3};
use rayon::prelude::*;

use crate::anchor::{local, Anchor};
use crate::camera::{frame_box, headlight};
use crate::error::{quote, SceneError};
use crate::loading::Loading;
use crate::model::{Instance, Lighting, Material, MaterialId, Mesh, Object, Scene, Shape};
use crate::normals::compute_vertex_normals;
use crate::obj_check::check_obj;
use crate::polygon::newell_normal;
use crate::smoothing::{with_normal, GroupNormals};
use crate::texture::{Maps, TextureId, TextureMap, Wrap};
use crate::transform::Transform;

/// Loads an OBJ file: one entry per tobj model (object, group or material run) that has
/// triangles, with its MTL material if it has one.
///
/// Errors (never panics): unreadable file, malformed `v` / `f` lines, face indices out of range,
/// unreadable or malformed MTL, non-finite or negative material values, and a file with no
/// triangles at all.
///
/// The materials come without their texture maps (the textures belong to a scene:
/// [`load_obj_scene`] keeps them), though each map's file is read and checked.
pub fn load_obj(path: &Path) -> Result<Vec<(Mesh, Option<Material>)>, SceneError> {
    let mut loading = Loading::default();
    let (mut parts, ..) = load_obj_placed(
        path,
        &Transform::default(),
        Origin::At(DVec3::ZERO),
        &mut loading,
    )?;
    for m in parts.iter_mut().filter_map(|(_, m)| m.as_mut()) {
        m.maps = Maps::default();
    }
    Ok(parts)
}

/// One part of an OBJ file: a mesh and its MTL material, if it has one.
pub(crate) type Part = (Mesh, Option<Material>);

/// Where [`parse_obj`] puts the origin of the f32 positions it makes.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Origin {
    /// At this point of the file's coordinates.
    At(DVec3),
    /// At the eye of the automatic camera for the file's bounds ([`frame_box`]).
    FramingEye,
}

/// What [`load_obj_placed`] returns: the parts, the origin used, and for
/// [`Origin::FramingEye`] the file's f64 bounds it framed (so a caller need not scan again).
pub(crate) type Placed = (Vec<Part>, DVec3, Option<(DVec3, DVec3)>);

/// [`load_obj`], each position placed by `transform` relative to `origin` in f64 and rounded
/// to f32 once.
pub(crate) fn load_obj_placed(
    path: &Path,
    transform: &Transform,
    origin: Origin,
    loading: &mut Loading,
) -> Result<Placed, SceneError> {
    let text = crate::input::read_input_text(path)
        .map_err(|e| SceneError::new(path, format!("cannot read OBJ file: {e}")))?;
    parse_obj(text, path, transform, origin, loading)
}

/// The bounds of `points`, or the box from -1 to 1 when there are none.
pub(crate) fn bounds(points: impl Iterator<Item = DVec3>) -> (DVec3, DVec3) {
    let (lo, hi) = points.fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| {
        (lo.min(p), hi.max(p))
    });
    if lo.x <= hi.x {
        (lo, hi)
    } else {
        (DVec3::NEG_ONE, DVec3::ONE)
    }
}

/// The eight corners of the box from `lo` to `hi`.
pub(crate) fn box_corners((lo, hi): (DVec3, DVec3)) -> [DVec3; 8] {
    std::array::from_fn(|c| {
        let pick = |axis: usize, l: f64, h: f64| if c >> axis & 1 == 0 { l } else { h };
        DVec3::new(
            pick(0, lo.x, hi.x),
            pick(1, lo.y, hi.y),
            pick(2, lo.z, hi.z),
        )
    })
}

/// The vertical field of view of a bare OBJ's automatic camera, in degrees.
const OBJ_FOV_Y: f32 = 45.0;

/// Loads a bare OBJ file as a scene: a camera from [`crate::frame_bounds`] with a 45 degree
/// field of view, a 512x512 image, one directional headlight, the default lighting model, and
/// the file's MTL materials (parts without one get [`Material::default`]).
pub fn load_obj_scene(path: &Path) -> Result<Scene, SceneError> {
    load_obj_scene_with(path, Anchor::World)
}

/// [`load_obj_scene`] with positions relative to `anchor` (see [`crate::load_with`]).
pub(crate) fn load_obj_scene_with(path: &Path, anchor: Anchor) -> Result<Scene, SceneError> {
    load_mesh_scene(path, anchor, load_obj_placed)
}

/// How a mesh format reads a file: [`load_obj_placed`]'s signature.
pub(crate) type PlacedLoader =
    fn(&Path, &Transform, Origin, &mut Loading) -> Result<Placed, SceneError>;

/// A bare mesh file read by `load` as a scene, as [`load_obj_scene`] describes (shared by the
/// mesh formats, so each bare file gets the same camera, light and image).
pub(crate) fn load_mesh_scene(
    path: &Path,
    anchor: Anchor,
    load: PlacedLoader,
) -> Result<Scene, SceneError> {
    let origin = match anchor {
        Anchor::Eye => Origin::FramingEye,
        other => Origin::At(other.resolve(None)),
    };
    let mut loading = Loading::default();
    let (parts, origin, framed) = load(path, &Transform::default(), origin, &mut loading)?;
    Ok(mesh_scene(Pieces::baked(parts), origin, framed, loading))
}

/// One object a mesh file makes: a part baked into scene coordinates, or one placement of a
/// part shared by several ([`Shape::Instance`]).
pub(crate) enum Piece {
    /// A mesh in scene coordinates and its material (boxed: a material is large, and an
    /// instance is a few words).
    Baked(Box<Part>),
    /// The shared part of this index ([`Pieces::shared`]) placed by this transform (object to
    /// scene coordinates, relative to the origin).
    Instance(usize, Affine3A),
}

/// A mesh part every instance of it shares: the mesh in its own (object) coordinates, and
/// its material.
pub(crate) type SharedPart = (Arc<Mesh>, Option<Material>);

/// A mesh file's objects, ready for a scene: the shared parts, and the pieces in file order.
pub(crate) struct Pieces {
    /// The parts several pieces place.
    pub(crate) shared: Vec<SharedPart>,
    /// Every object, in the file's order.
    pub(crate) pieces: Vec<Piece>,
}

/// A mesh file read once, in its own coordinates, for every object that names it: its parts,
/// and where the file itself places each.
pub(crate) struct SharedFile {
    /// The parts, each mesh in the file's coordinates.
    pub(crate) parts: Vec<SharedPart>,
    /// The file's placements of its parts, in file order: an OBJ's or PLY's each part once,
    /// untransformed; a glTF's once per node drawing it, by the node's world matrix.
    pub(crate) uses: Vec<Use>,
}

/// One placement of a [`SharedFile`]'s part.
pub(crate) struct Use {
    /// The index of the part in [`SharedFile::parts`].
    pub(crate) part: usize,
    /// The file's own placement of it (the identity for OBJ and PLY).
    pub(crate) matrix: DMat4,
    /// The glTF node drawing it.
    pub(crate) node: Option<usize>,
}

/// An OBJ or PLY file read by `load` as a [`SharedFile`]: its parts in the file's coordinates
/// (f32 positions relative to the world's origin: the file's numbers), each used once.
pub(crate) fn load_shared(
    path: &Path,
    load: PlacedLoader,
    loading: &mut Loading,
) -> Result<SharedFile, SceneError> {
    let (parts, ..) = load(
        path,
        &Transform::default(),
        Origin::At(DVec3::ZERO),
        loading,
    )?;
    let uses = (0..parts.len())
        .map(|part| Use {
            part,
            matrix: DMat4::IDENTITY,
            node: None,
        })
        .collect();
    let parts = parts
        .into_iter()
        .map(|(mesh, material)| (Arc::new(mesh), material))
        .collect();
    Ok(SharedFile { parts, uses })
}

impl Pieces {
    /// Every part baked, none shared (OBJ and PLY alone, and the parts of a file named once).
    pub(crate) fn baked(parts: Vec<Part>) -> Pieces {
        Pieces {
            shared: Vec::new(),
            pieces: parts
                .into_iter()
                .map(|p| Piece::Baked(Box::new(p)))
                .collect(),
        }
    }
}

/// The scene of a bare mesh file's placed parts, as [`load_obj_scene`] describes it: each part
/// with its material (or the default material, pushed once; a shared part's material pushed
/// once for all its instances), the automatic camera framing them (their f64 bounds `framed`
/// when the loader read them), the headlight, a 512x512 image. A format with cameras and
/// lights of its own (glTF) replaces them afterwards.
pub(crate) fn mesh_scene(
    pieces: Pieces,
    origin: DVec3,
    framed: Option<(DVec3, DVec3)>,
    loading: Loading,
) -> Scene {
    let mut materials = Vec::new();
    let mut objects = Vec::new();
    let mut default_id = None;
    let mut box_ = framed.unwrap_or((DVec3::INFINITY, DVec3::NEG_INFINITY));
    let mut push = |material: Option<Material>, materials: &mut Vec<Material>| match material {
        Some(m) => {
            materials.push(m);
            MaterialId((materials.len() - 1) as u32)
        }
        None => *default_id.get_or_insert_with(|| {
            materials.push(Material::default());
            MaterialId((materials.len() - 1) as u32)
        }),
    };
    let Pieces { shared, pieces } = pieces;
    let mut shared_ids: Vec<Option<MaterialId>> = vec![None; shared.len()];
    for piece in pieces {
        let (shape, id) = match piece {
            Piece::Baked(part) => {
                let (mesh, material) = *part;
                if framed.is_none() {
                    let (lo, hi) = bounds(mesh.positions.iter().map(|p| p.as_dvec3() + origin));
                    box_ = (box_.0.min(lo), box_.1.max(hi));
                }
                (Shape::Mesh(mesh), push(material, &mut materials))
            }
            Piece::Instance(i, to_scene) => {
                let (mesh, material) = &shared[i];
                let instance = Instance {
                    mesh: Arc::clone(mesh),
                    to_scene,
                };
                if let (None, Some((lo, hi))) = (framed, instance.bounds()) {
                    let at = |p: Vec3| p.as_dvec3() + origin;
                    box_ = (box_.0.min(at(lo)), box_.1.max(at(hi)));
                }
                let id =
                    *shared_ids[i].get_or_insert_with(|| push(material.clone(), &mut materials));
                (Shape::Instance(instance), id)
            }
        };
        objects.push(Object {
            shape,
            material: id,
        });
    }
    // The camera frames the file's own bounds (in f64 when `Origin::FramingEye` read them).
    let (lo, hi) = if box_.0.x <= box_.1.x {
        box_
    } else {
        (DVec3::NEG_ONE, DVec3::ONE)
    };
    let (eye, look_at) = frame_box(lo, hi, OBJ_FOV_Y);
    let camera = crate::model::Camera {
        eye: local(eye, origin),
        look_at: local(look_at, origin),
        up: Vec3::Y,
        fov_y: OBJ_FOV_Y,
    };
    let lights = vec![headlight(&camera)];
    Scene {
        camera,
        image: crate::toml_format::default_image(),
        lighting: Lighting::default(),
        lights,
        origin,
        headlight: true,
        materials,
        objects,
        textures: loading.textures.into_textures(),
        warnings: loading.warnings.into_vec(),
        animation: None,
    }
}

/// The point `origin` names for a file whose positions (before `transform`) are `points`,
/// and for [`Origin::FramingEye`] the f64 bounds it framed.
pub(crate) fn resolve_origin(
    origin: Origin,
    transform: &Transform,
    points: impl Iterator<Item = DVec3>,
) -> (DVec3, Option<(DVec3, DVec3)>) {
    match origin {
        Origin::At(point) => (point, None),
        Origin::FramingEye => {
            let matrix = transform.matrix();
            let (lo, hi) = bounds(points.map(|p| matrix.transform_point3(p)));
            (frame_box(lo, hi, OBJ_FOV_Y).0, Some((lo, hi)))
        }
    }
}

/// Where each MTL material came from, for error messages.
struct MtlOrigin {
    file: PathBuf,
    line: usize,
    /// Each statement's key and line, in order.
    keys: Vec<(String, usize)>,
    /// Its texture map statements.
    maps: Vec<MapLine>,
}

/// Parses OBJ text. The text is dropped as soon as it is read, and each read (tobj-shaped)
/// mesh as soon as it is converted, so a large file is never held as text, read mesh and our
/// mesh at once.
pub(crate) fn parse_obj(
    text: String,
    path: &Path,
    transform: &Transform,
    origin: Origin,
    loading: &mut Loading,
) -> Result<Placed, SceneError> {
    let text = tidy_lines(text);
    let mut scanned = check_obj(&text, path)?;
    // The check's counts hold for the text it checked, not for a rewritten one.
    let (text, starts) = if scanned.concave.is_empty() && scanned.smoothing.is_none() {
        (text, Some(std::mem::take(&mut scanned.element_starts)))
    } else {
        let concave = std::mem::take(&mut scanned.concave);
        let rewritten = rewrite_faces(&text, &concave, scanned.smoothing.take().as_ref());
        (rewritten, None)
    };
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mtl_error: RefCell<Option<SceneError>> = RefCell::new(None);
    let origins: RefCell<Vec<MtlOrigin>> = RefCell::new(Vec::new());
    let missing_mtl: RefCell<Vec<PathBuf>> = RefCell::new(Vec::new());
    let loader = |mtl: &Path| -> tobj::MTLLoadResult {
        let file = dir.join(mtl);
        if !file.exists() {
            missing_mtl.borrow_mut().push(file);
            return Ok((Vec::new(), Default::default()));
        }
        let result = crate::input::read_input_text(&file)
            .map_err(|e| SceneError::new(&file, format!("cannot read MTL file: {e}")))
            .and_then(|t| preprocess_mtl(&t, &file));
        match result {
            Ok((fixed, lines)) => match tobj::load_mtl_buf(&mut Cursor::new(fixed.as_bytes())) {
                Ok(loaded) => {
                    let mut origins = origins.borrow_mut();
                    for m in &loaded.0 {
                        let found = lines.iter().find(|l| l.name == m.name);
                        origins.push(MtlOrigin {
                            file: file.clone(),
                            line: found.map_or(1, |l| l.line),
                            keys: found.map(|l| l.keys.clone()).unwrap_or_default(),
                            maps: found.map(|l| l.maps.clone()).unwrap_or_default(),
                        });
                    }
                    Ok(loaded)
                }
                Err(e) => {
                    mtl_error
                        .borrow_mut()
                        .get_or_insert(SceneError::new(&file, format!("malformed MTL: {e}")));
                    Err(e)
                }
            },
            Err(err) => {
                mtl_error.borrow_mut().get_or_insert(err);
                Err(tobj::LoadError::OpenFileFailed)
            }
        }
    };
    let loaded = catch_unwind(AssertUnwindSafe(|| {
        crate::obj_read::read_obj(&text, starts, loader)
    }))
    .map_err(|_| SceneError::new(path, "the OBJ reader failed on this file (malformed OBJ)"))?;
    drop(text);
    let (models, materials) =
        loaded.map_err(|e| SceneError::new(path, format!("malformed OBJ: {e}")))?;
    if let Some(err) = mtl_error.into_inner() {
        return Err(err);
    }
    let materials = materials.map_err(|e| SceneError::new(path, format!("MTL: {e}")))?;
    for file in missing_mtl.into_inner() {
        let message = format!(
            "MTL file {} not found: its materials are default",
            file.display()
        );
        loading.warnings.push(path, None, message);
    }
    for (name, line) in &scanned.usemtl {
        if !materials.iter().any(|m| &m.name == name) {
            let message = format!("no material named '{}': the default material", quote(name));
            loading.warnings.push(path, Some(*line), message);
        }
    }
    if let Some((line, count)) = scanned.skipped {
        let message = format!("{count} line and point elements (l, p) skipped");
        loading.warnings.push(path, Some(line), message);
    }
    let origins = origins.into_inner();
    let mut converted = Vec::with_capacity(materials.len());
    for (i, m) in materials.iter().enumerate() {
        let mut material = convert_material(m).map_err(|(key, message)| {
            let origin = origins.get(i);
            // The key's own line (its last statement, the one tobj kept), else `newmtl`'s.
            let line = origin.map(|o| {
                o.keys
                    .iter()
                    .rev()
                    .find(|(k, _)| *k == key)
                    .map_or(o.line, |(_, l)| *l)
            });
            SceneError {
                file: origin.map_or_else(|| path.to_path_buf(), |o| o.file.clone()),
                line,
                key: Some(format!("{}.{}", m.name, key)),
                message,
            }
        })?;
        if let Some(origin) = origins.get(i) {
            material.maps = read_maps(origin, &m.name, loading)?;
        }
        converted.push(material);
    }

    let points = models.iter().flat_map(|m| m.mesh.positions.chunks_exact(3));
    let (origin, framed) = resolve_origin(origin, transform, points.map(DVec3::from_slice));
    let mut parts = Vec::new();
    for model in models {
        let mesh =
            convert_mesh(&model.mesh, transform, origin).map_err(|m| SceneError::new(path, m))?;
        if mesh.indices.is_empty() {
            continue;
        }
        let material = model
            .mesh
            .material_id
            .and_then(|id| converted.get(id).cloned());
        parts.push((mesh, material));
    }
    if parts.is_empty() {
        return Err(SceneError::new(path, "the OBJ file has no faces"));
    }
    Ok((parts, origin, framed))
}

/// The most corners a concave face may have: ear clipping is quadratic in them, and this
/// many take well under a second (NFF's polygon bound). Convex faces of any size are fanned.
pub const MAX_CONCAVE_CORNERS: usize = 10_000;

/// The OBJ text with what tobj does not read made plain, keeping every line where it was (so
/// errors still name the file's lines): `\` continuations joined (the continued lines left
/// empty), trailing `# comments` cut, tabs made spaces. Text without any is returned as is.
fn tidy_lines(text: String) -> String {
    // Most files need nothing (a header of whole-line comments is read by tobj): a large
    // mesh is not copied for it.
    let untidy = |line: &str| {
        line.contains('\t')
            || line.trim_end().ends_with('\\')
            || line
                .find('#')
                .is_some_and(|at| !line[..at].trim().is_empty())
    };
    let chunks = crate::obj_check::line_chunks(&text, crate::obj_check::CHUNK_BYTES);
    // A chunk without any of the three bytes has no such line; the byte scan vectorises.
    let suspect = |c: &&str| {
        c.as_bytes().chunks(64).any(|w| {
            w.iter()
                .fold(false, |any, &b| any | matches!(b, b'\t' | b'\\' | b'#'))
        })
    };
    if !chunks
        .par_iter()
        .any(|c| suspect(c) && c.lines().any(untidy))
    {
        return text;
    }
    let mut out = String::with_capacity(text.len());
    let mut joined = 0;
    for line in text.lines() {
        let line = match line.find('#') {
            // A whole-line comment stays for tobj; one after a statement is cut.
            Some(at) if !line[..at].trim().is_empty() => &line[..at],
            _ => line,
        };
        let (line, continued) = match line.trim_end().strip_suffix('\\') {
            Some(head) => (head, true),
            None => (line, false),
        };
        out.extend(line.chars().map(|c| if c == '\t' { ' ' } else { c }));
        if continued {
            out.push(' ');
            joined += 1;
            continue;
        }
        out.push('\n');
        for _ in 0..joined {
            out.push('\n');
        }
        joined = 0;
    }
    if joined > 0 {
        out.push('\n');
        for _ in 1..joined {
            out.push('\n');
        }
    }
    out
}

/// Whether the fan from the first corner triangulates the polygon: every turn bends the same
/// way about its Newell normal (collinear corners allowed).
pub(crate) fn is_convex(points: &[Vec3]) -> bool {
    let normal = newell_normal(points).as_dvec3();
    let n = points.len();
    (0..n).all(|i| {
        let a = points[(i + n - 1) % n].as_dvec3();
        let b = points[i].as_dvec3();
        let c = points[(i + 1) % n].as_dvec3();
        (b - a).cross(c - b).dot(normal) >= 0.0
    })
}

/// `text` as tobj should read it: the smoothing groups' normals as `vn` statements first and
/// on their faces' corners, and each concave face replaced by its ear-clipped triangles (one
/// `f` line each, with the face's own corner tokens), since tobj fans every face from its
/// first corner and ignores `s`.
fn rewrite_faces(
    text: &str,
    concave: &[(usize, Vec<[u32; 3]>)],
    smoothing: Option<&GroupNormals>,
) -> String {
    let mut out = String::with_capacity(text.len() + 64 * concave.len());
    let mut normals = smoothing.map(|s| s.corners.iter().peekable());
    if let Some(s) = smoothing {
        for n in &s.normals {
            out.push_str(&format!("vn {} {} {}\n", n.x, n.y, n.z));
        }
    }
    let mut next = concave.iter().peekable();
    for (i, line) in text.lines().enumerate() {
        let corner_normals = normals
            .as_mut()
            .and_then(|it| it.next_if(|(at, _)| *at == i))
            .map(|(_, n)| n);
        let clipped = next.next_if(|(at, _)| *at == i).map(|(_, t)| t);
        if corner_normals.is_none() && clipped.is_none() {
            out.push_str(line);
            out.push('\n');
            continue;
        }
        let mut corners: Vec<String> = line
            .split_whitespace()
            .skip(1)
            .map(str::to_string)
            .collect();
        if let Some(normals) = corner_normals {
            for (corner, &n) in corners.iter_mut().zip(normals) {
                *corner = with_normal(corner, n);
            }
        }
        match clipped {
            Some(triangles) => {
                for t in triangles {
                    let [a, b, c] = t.map(|k| corners[k as usize].as_str());
                    out.push_str(&format!("f {a} {b} {c}\n"));
                }
            }
            None => {
                out.push_str("f ");
                out.push_str(&corners.join(" "));
                out.push('\n');
            }
        }
    }
    out
}

/// Rewrites MTL colour statements tobj cannot take: one-number colours become three numbers.
/// Returns the new text (same line numbering) and the line of each `newmtl`.
/// Where one MTL material's statements are: its `newmtl` line and each key's line.
struct MtlLines {
    name: String,
    line: usize,
    keys: Vec<(String, usize)>,
    maps: Vec<MapLine>,
}

/// A texture map statement of an MTL material: its keyword, the rest of its line, its line.
#[derive(Clone, Debug)]
struct MapLine {
    key: String,
    value: String,
    line: usize,
}

/// The MTL keywords whose statements name a texture this loader reads, and the map each fills.
const MAP_KEYS: [&str; 9] = [
    "map_Kd", "map_Ka", "map_Ks", "map_Ns", "map_d", "bump", "map_Bump", "map_bump", "norm",
];

fn preprocess_mtl(text: &str, file: &Path) -> Result<(String, Vec<MtlLines>), SceneError> {
    let mut out = String::with_capacity(text.len() + 64);
    let mut names: Vec<MtlLines> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        // tobj splits on spaces only; a tab-separated MTL is as legal.
        let spaced;
        let line = if raw.contains('\t') {
            spaced = raw.replace('\t', " ");
            spaced.as_str()
        } else {
            raw
        };
        let mut words = line.split_whitespace();
        let first = words.next();
        let err = |k: &str, m: String| {
            Err(SceneError::new(file, m)
                .at_line(i + 1)
                .with_key(k.to_string()))
        };
        if let (Some(k), Some(current)) = (first, names.last_mut()) {
            current.keys.push((k.to_string(), i + 1));
            if MAP_KEYS.contains(&k) {
                let value = line.trim_start()[k.len()..].trim();
                let value = value.split(" #").next().unwrap_or("").trim();
                current.maps.push(MapLine {
                    key: k.to_string(),
                    value: value.to_string(),
                    line: i + 1,
                });
            }
        }
        // tobj fails on a value it cannot read as a number with no line to show for it.
        if let Some(k @ ("Ka" | "Kd" | "Ks" | "Ke" | "Ns" | "Ni" | "d" | "Tr")) = first {
            let rest: Vec<&str> = line
                .split_whitespace()
                .skip(1)
                .take_while(|w| !w.starts_with('#'))
                .collect();
            if !matches!(rest.first(), Some(&("spectral" | "xyz"))) {
                if let Some(bad) = rest.iter().find(|w| w.parse::<f64>().is_err()) {
                    return err(k, format!("not a number: '{}'", quote(bad)));
                }
            }
        }
        match first {
            Some(k @ ("Ka" | "Kd" | "Ks" | "Ke")) => {
                let rest: Vec<&str> = words.collect();
                if matches!(rest.first(), Some(&("spectral" | "xyz"))) {
                    return err(k, "only r g b colours are supported".to_string());
                }
                match rest.len() {
                    1 => out.push_str(&format!("{k} {0} {0} {0}", rest[0])),
                    3.. => out.push_str(line),
                    n => return err(k, format!("expected 1 or 3 numbers, got {n}")),
                }
            }
            Some("illum") => {
                let value = words.next();
                match value.and_then(|v| v.parse::<u8>().ok()) {
                    Some(n) if n <= 10 => {}
                    _ => {
                        return err(
                            "illum",
                            format!(
                                "expected an illumination model 0..=10, got '{}'",
                                quote(value.unwrap_or(""))
                            ),
                        )
                    }
                }
                out.push_str(line);
            }
            Some("newmtl") => {
                let name = line.trim_start()["newmtl".len()..].trim().to_string();
                names.push(MtlLines {
                    name,
                    line: i + 1,
                    keys: Vec::new(),
                    maps: Vec::new(),
                });
                out.push_str(line);
            }
            _ => out.push_str(line),
        }
        out.push('\n');
    }
    Ok((out, names))
}

/// Maps one tobj material to ours, or names the offending MTL key.
fn convert_material(m: &tobj::Material) -> Result<Material, (String, String)> {
    let mut out = Material {
        name: m.name.clone(),
        illum: m.illumination_model,
        ..Material::default()
    };
    // tobj reads f64 (for the positions); a value beyond f32's range is not finite here.
    let color = |key: &str, c: Option<[f64; 3]>, into: &mut Vec3| -> Result<(), (String, String)> {
        if let Some(c) = c {
            let v = DVec3::from(c).as_vec3();
            if !v.is_finite() {
                return Err((key.into(), format!("must be finite, got {c:?}")));
            }
            if v.min_element() < 0.0 {
                return Err((key.into(), format!("must not be negative, got {c:?}")));
            }
            *into = v;
        }
        Ok(())
    };
    color("Ka", m.ambient, &mut out.ambient)?;
    color("Kd", m.diffuse, &mut out.diffuse)?;
    color("Ks", m.specular, &mut out.specular)?;
    color("Ke", m.emissive, &mut out.emission)?;
    if let Some(ns) = m.shininess.map(|v| v as f32) {
        if !ns.is_finite() || ns < 0.0 {
            return Err(("Ns".into(), format!("must be finite and >= 0, got {ns}")));
        }
        out.shininess = ns;
    }
    if let Some(ni) = m.optical_density.map(|v| v as f32) {
        if !ni.is_finite() {
            return Err(("Ni".into(), format!("must be finite, got {ni}")));
        }
        out.ior = if ni > 0.0 { ni } else { 1.0 };
    }
    let dissolve = match (m.dissolve, m.unknown_param.get("Tr")) {
        (Some(d), _) => Some(("d", d as f32)),
        (None, Some(tr)) => {
            let tr: f32 = tr
                .split_whitespace()
                .next()
                .and_then(|t| t.parse().ok())
                .ok_or_else(|| ("Tr".to_string(), format!("not a number: {tr}")))?;
            Some(("Tr", 1.0 - tr))
        }
        (None, None) => None,
    };
    if let Some((key, d)) = dissolve {
        if !(0.0..=1.0).contains(&d) {
            let shown = if key == "d" { d } else { 1.0 - d };
            return Err((key.into(), format!("must be in [0, 1], got {shown}")));
        }
        out.transparency = Vec3::splat(1.0 - d);
    }
    apply_illum(&mut out);
    Ok(out)
}

/// Applies the `illum` model (see the module documentation) to a material read as given, whose
/// `transparency` holds `1 - d`.
fn apply_illum(m: &mut Material) {
    let Some(illum) = m.illum else { return };
    let ks = m.specular;
    let opaque = !matches!(illum, 4 | 6 | 7 | 9);
    if opaque {
        m.transparency = Vec3::ZERO;
    }
    match illum {
        0 => {
            m.emission = m.diffuse;
            m.ambient = Vec3::ZERO;
            m.diffuse = Vec3::ZERO;
            m.specular = Vec3::ZERO;
        }
        1 => m.specular = Vec3::ZERO,
        3 | 4 | 6 => m.reflectivity = ks,
        5 | 7 => {
            m.reflectivity = ks;
            m.fresnel = true;
        }
        9 => {
            m.ior = 1.0;
            m.reflectivity = Vec3::ZERO;
        }
        _ => {} // 2, 8, 10: as read
    }
}

/// tobj's flattened vertex colours (f64 with `use_f64`), checked in [0, 1] by `check_obj`.
fn read_colors(flat: &[f64]) -> Vec<Vec3> {
    flat.chunks_exact(3)
        .map(|c| DVec3::new(c[0], c[1], c[2]).as_vec3())
        .collect()
}

/// tobj's flattened texture coordinates (f64 with `use_f64`), each finite in f32.
fn read_uvs(flat: &[f64]) -> Result<Vec<Vec2>, String> {
    flat.chunks_exact(2)
        .map(|c| {
            let uv = DVec2::new(c[0], c[1]).as_vec2();
            if uv.is_finite() {
                Ok(uv)
            } else {
                Err(format!(
                    "texture coordinate out of range: {} {}",
                    c[0], c[1]
                ))
            }
        })
        .collect()
}

/// The texture maps of one MTL material, each file read (relative to the MTL file's folder)
/// through `textures`, with MTL's options: `-o u [v [w]]` and `-s u [v [w]]` (w ignored),
/// `-clamp on|off`, `-bm` for bump maps; the other options of the MTL specification are read
/// and ignored.
fn read_maps(
    origin: &MtlOrigin,
    material: &str,
    loading: &mut Loading,
) -> Result<Maps, SceneError> {
    let mut maps = Maps::default();
    for map in &origin.maps {
        let err = |m: String| {
            SceneError::new(&origin.file, m)
                .at_line(map.line)
                .with_key(format!("{material}.{}", map.key))
        };
        let (options, bump_scale, file) = parse_map_options(&map.value).map_err(err)?;
        let dir = origin.file.parent().unwrap_or(Path::new(""));
        // Exporters on Windows write backslashes.
        let file = dir.join(file.replace('\\', "/"));
        if !file.exists() {
            let shown = file.display();
            let message = format!("texture {shown} not found: {material} has no {}", map.key);
            loading.warnings.push(&origin.file, Some(map.line), message);
            continue;
        }
        let texture = loading
            .textures
            .get_or_load(&file, false)
            .map_err(|e| err(e.message))?;
        let read = TextureMap { texture, ..options };
        let slot = match map.key.as_str() {
            "map_Kd" => &mut maps.diffuse,
            "map_Ka" => &mut maps.ambient,
            "map_Ks" => &mut maps.specular,
            "map_Ns" => &mut maps.shininess,
            "map_d" => &mut maps.alpha,
            "norm" => &mut maps.normal,
            _ => {
                maps.bump_scale = bump_scale;
                &mut maps.bump
            }
        };
        *slot = Some(read);
    }
    Ok(maps)
}

/// Splits a map statement into its options and its file name (the rest of the line, which
/// may hold spaces).
fn parse_map_options(value: &str) -> Result<(TextureMap, f32, &str), String> {
    let mut map = TextureMap::new(TextureId(0));
    let mut bump_scale = 1.0;
    let words: Vec<&str> = value.split_whitespace().collect();
    let number = |w: Option<&&str>| {
        w.and_then(|w| w.parse::<f32>().ok())
            .filter(|x| x.is_finite())
    };
    let mut i = 0;
    while let Some(name) = words.get(i).and_then(|w| w.strip_prefix('-')) {
        i += 1;
        match name {
            "o" | "s" | "t" => {
                let mut numbers = Vec::new();
                while let (true, Some(x)) = (numbers.len() < 3, number(words.get(i))) {
                    numbers.push(x);
                    i += 1;
                }
                let Some(&u) = numbers.first() else {
                    return Err(format!("-{name} needs 1 to 3 numbers"));
                };
                let uv = Vec2::new(u, numbers.get(1).copied().unwrap_or(u));
                match name {
                    "o" => map.offset = uv,
                    "s" => map.scale = uv,
                    _ => {} // -t: turbulence, not applied
                }
            }
            "clamp" => {
                map.wrap = match words.get(i) {
                    Some(&"on") => Wrap::ClampToEdge,
                    Some(&"off") => Wrap::Repeat,
                    other => {
                        return Err(format!(
                            "-clamp takes on or off, got '{}'",
                            quote(other.copied().unwrap_or(""))
                        ))
                    }
                };
                i += 1;
            }
            "bm" => {
                bump_scale =
                    number(words.get(i)).ok_or_else(|| "-bm needs a number".to_string())?;
                i += 1;
            }
            "blendu" | "blendv" | "cc" | "imfchan" | "texres" | "type" | "boost" | "mm" => {
                let takes = if name == "mm" { 2 } else { 1 };
                if words.len() < i + takes {
                    return Err(format!("-{name} needs a value"));
                }
                i += takes;
            }
            other => return Err(format!("unknown texture option '-{}'", quote(other))),
        }
    }
    let Some(first) = words.get(i) else {
        return Err("no texture file named".into());
    };
    // The file name is the rest of the line, spaces and all.
    let start = first.as_ptr() as usize - value.as_ptr() as usize;
    Ok((map, bump_scale, value[start..].trim_end()))
}

/// Converts one tobj mesh, checking every index.
fn convert_mesh(m: &tobj::Mesh, transform: &Transform, origin: DVec3) -> Result<Mesh, String> {
    if !m.positions.chunks_exact(3).remainder().is_empty()
        || !m.indices.chunks_exact(3).remainder().is_empty()
    {
        return Err("malformed mesh data from the OBJ reader".into());
    }
    let read = |c: &[f64]| DVec3::new(c[0], c[1], c[2]);
    let n = m.positions.len() / 3;
    if !m.indices.par_iter().all(|&i| (i as usize) < n) {
        return Err(format!("face index out of range ({n} vertices)"));
    }
    let indices: Vec<[u32; 3]> = m
        .indices
        .par_chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    // The file's normals where every vertex has a usable one; else the computed ones, with
    // the file's where given.
    let given: Option<Vec<Option<Vec3>>> = (m.normals.len() == m.positions.len()).then(|| {
        m.normals
            .chunks_exact(3)
            .map(|c| {
                let v = read(c).as_vec3();
                let len = v.length();
                (len.is_finite() && len > 0.0).then(|| v / len)
            })
            .collect()
    });
    let normals = match given {
        Some(given) if given.iter().all(Option::is_some) => given.into_iter().flatten().collect(),
        given => {
            // From the file's own coordinates, relative to the mesh's first vertex, so they
            // are as precise as the mesh is small, wherever it lies.
            let first = m.positions.chunks_exact(3).next().map_or(DVec3::ZERO, read);
            let object: Vec<Vec3> = m
                .positions
                .par_chunks_exact(3)
                .map(|c| (read(c) - first).as_vec3())
                .collect();
            let mut normals = compute_vertex_normals(&object, &indices);
            if let Some(given) = given {
                for (out, g) in normals.iter_mut().zip(given) {
                    if let Some(g) = g {
                        *out = g;
                    }
                }
            }
            normals
        }
    };
    let place = transform.placer(origin);
    let positions = m
        .positions
        .par_chunks_exact(3)
        .map(|c| place(read(c)))
        .collect();
    let colors = if m.vertex_color.len() == m.positions.len() {
        read_colors(&m.vertex_color)
    } else {
        Vec::new()
    };
    let uvs = if m.texcoords.len() / 2 == m.positions.len() / 3 && !m.texcoords.is_empty() {
        read_uvs(&m.texcoords)?
    } else {
        Vec::new()
    };
    let mut mesh = Mesh {
        positions,
        normals,
        indices,
        colors,
        uvs,
    };
    transform.orient_mesh(&mut mesh);
    Ok(mesh)
}
