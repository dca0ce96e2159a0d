//! Command-line syntax (clap derive).

use clap::{Args, Parser, Subcommand};
use glam::DVec3;
use std::path::PathBuf;
use whitted_scene::{Encoding, Overrides, ShadingMode, Spd, View};

/// whitted: a Whitted-style CPU ray tracer with OpenGL-exact fixed-function shading.
#[derive(Debug, Parser)]
#[command(name = "whitted", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
    /// Treat the loaders' warnings (a missing MTL or texture, an unknown material, skipped
    /// elements) as errors: exit 2 after showing them.
    #[arg(long, global = true)]
    pub deny_warnings: bool,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render a scene (TOML, OBJ, PLY or NFF; the embedded Red Book lit sphere when none is given).
    Render(RenderArgs),
    /// Compare a scene rendered two ways (rasterizer-equivalent vs ray traced), or two images.
    Compare(crate::compare_cmd::CompareArgs),
    /// Benchmarks: BVH traversal, and run time against error.
    Bench(crate::bench_cmd::BenchArgs),
    /// Assemble the tiles of `render --tile`/`--crop` into one image.
    Merge(crate::merge_cmd::MergeArgs),
}

impl Command {
    /// The command's `--threads`, if it has one and it was given.
    pub fn threads(&self) -> Option<usize> {
        use crate::bench_cmd::Benchmark;
        match self {
            Command::Render(a) => a.threads,
            Command::Compare(a) => a.threads,
            Command::Bench(a) => match &a.which {
                Benchmark::Traversal(t) => t.tree.threads,
                Benchmark::Replay(r) => r.tree.threads,
                Benchmark::Error(e) => e.threads,
            },
            Command::Merge(_) => None,
        }
    }
}

/// `whitted render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// Scene file: .toml, .obj, .ply or .nff. Without it, the embedded default scene is rendered.
    pub scene: Option<PathBuf>,
    /// Output image: .png, .ppm, .jpg (8-bit), .pfm or .exr (32-bit float, linear).
    #[arg(short, long, default_value = "whitted.png")]
    pub output: PathBuf,
    /// Image size, WIDTHxHEIGHT.
    #[arg(long, value_name = "WxH", value_parser = parse_size)]
    pub size: Option<(u32, u32)>,
    /// Camera position and view.
    #[command(flatten)]
    pub camera: CameraArgs,
    /// Shading mode: flat (facet normal), flat_provoking (GL_FLAT), gouraud or phong.
    #[arg(long, value_name = "MODE", value_parser = parse_shading)]
    pub shading: Option<ShadingMode>,
    /// Samples per pixel.
    #[arg(long, value_name = "N")]
    pub spp: Option<u32>,
    /// Whitted's adaptive supersampling: trace the pixel corners and split a square into four
    /// where its corners differ by more than THRESHOLD (largest channel difference, >= 0),
    /// down to 3 levels (at most 81 rays per pixel).
    #[arg(long, value_name = "THRESHOLD", conflicts_with_all = ["spp", "spd"])]
    pub adaptive: Option<f32>,
    /// Turn shadow rays off.
    #[arg(long)]
    pub no_shadows: bool,
    /// Ray-tree depth (the eye ray is depth 1).
    #[arg(long, value_name = "N")]
    pub max_depth: Option<u32>,
    /// Light back faces with the negated normal (OpenGL's GL_LIGHT_MODEL_TWO_SIDE); the SPD
    /// teapot needs it.
    #[arg(long)]
    pub two_sided: bool,
    /// The SPD testing procedure: 512x512 from 513x513 corner rays, depth 5, no adaptive
    /// depth cutoff.
    #[arg(long, conflicts_with_all = ["size", "spp", "max_depth"])]
    pub spd: bool,
    /// How 8-bit outputs (PNG, PPM) encode colours: linear (as computed, OpenGL's way) or
    /// srgb (the sRGB transfer curve first); overrides the scene's own.
    #[arg(long, value_name = "ENC", value_parser = parse_encoding)]
    pub encoding: Option<Encoding>,
    /// Worker threads for loading, the BVH build and the render (default: all cores).
    #[arg(long, value_name = "N", value_parser = crate::args::parse_threads)]
    pub threads: Option<usize>,
    /// Extra output: depth=FILE or normal=FILE (.pfm or .exr). Repeatable.
    #[arg(long, value_name = "NAME=FILE")]
    pub aov: Vec<String>,
    /// Write the PNG with alpha: the fraction of each pixel's eye rays that hit something,
    /// the colour un-premultiplied from the background.
    #[arg(long)]
    pub alpha: bool,
    /// Write ray counts and timings as JSON (`-`: to stdout).
    #[arg(long, value_name = "FILE")]
    pub stats_json: Option<PathBuf>,
    /// Render tile I of N (I from 0 to N-1, N at most 4096): the image cut into a near-square
    /// grid (docs/tiles.md), written as an .exr holding its place in the image, for
    /// `whitted merge`. AOVs are then bare names (`--aov depth`), carried as channels.
    #[arg(long, value_name = "I/N", value_parser = parse_tile, conflicts_with = "crop")]
    pub tile: Option<(u32, u32)>,
    /// Render only the pixel window X0,Y0,X1,Y1 (half-open: columns X0..X1, rows Y0..Y1),
    /// written as a tile (see --tile).
    #[arg(long, value_name = "X0,Y0,X1,Y1", value_parser = parse_crop)]
    pub crop: Option<[u32; 4]>,
    /// Render these frames of the scene's animation, both ends included: `A..B`, `A..B:STEP`
    /// or one frame `N` (default: the animation's own range where the output name has a run
    /// of `#`, else its first frame; a scene without animation is a still). Each frame is written to the output named with its number in the place of the
    /// last run of `#` (`-o out_####.png`: `out_0007.png`).
    #[arg(long, value_name = "A..B[:STEP]", value_parser = crate::frames::parse_frames)]
    pub frames: Option<crate::frames::FrameRange>,
    /// Orbit the camera once around the scene in N frames (numbered 0 to N-1): the eye and
    /// the point it looks at turn about the axis through the centre of the scene's bounds
    /// along the camera's up vector. Any scene, a bare OBJ too.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=i64::from(crate::frames::MAX_FRAME)))]
    pub turntable: Option<u32>,
    /// Skip every frame or tile whose output already exists and is complete: it decodes, and
    /// what it says of itself (a PNG's text chunk, a tile's EXR attribute) names this scene,
    /// these settings, this frame and this window. Needs .png or .exr outputs. Frames and
    /// tiles always say what they are; a still does when rendered with --resume.
    #[arg(long)]
    pub resume: bool,
    /// No progress bar.
    #[arg(short, long)]
    pub quiet: bool,
}

/// `--tile I/N`: two whole numbers, 0 <= I < N <= 4096 (checked against the image later).
pub(crate) fn parse_tile(text: &str) -> Result<(u32, u32), String> {
    use whitted_render::window::MAX_TILES;
    let (i, n) = text
        .split_once('/')
        .ok_or_else(|| "expected I/N, e.g. 3/16 (tiles numbered from 0)".to_string())?;
    let num = |s: &str| {
        s.trim().parse::<u32>().map_err(|_| {
            format!(
                "{:?} is not a whole number",
                s.chars().take(40).collect::<String>()
            )
        })
    };
    let (i, n) = (num(i)?, num(n)?);
    if n == 0 || n > MAX_TILES {
        return Err(format!("{n} tiles: N must be 1 to {MAX_TILES}"));
    }
    if i >= n {
        return Err(format!(
            "tile {i} of {n}: tiles are numbered 0 to {}",
            n - 1
        ));
    }
    Ok((i, n))
}

/// `--crop X0,Y0,X1,Y1`: four whole numbers (checked against the image later).
pub(crate) fn parse_crop(text: &str) -> Result<[u32; 4], String> {
    let parts: Vec<&str> = text.split(',').collect();
    if parts.len() != 4 {
        return Err("expected four whole numbers X0,Y0,X1,Y1".to_string());
    }
    let mut out = [0; 4];
    for (slot, part) in out.iter_mut().zip(parts) {
        *slot = part.trim().parse().map_err(|_| {
            format!(
                "{:?} is not a whole number",
                part.chars().take(40).collect::<String>()
            )
        })?;
    }
    Ok(out)
}

/// The camera flags every subcommand that renders a scene takes.
#[derive(Clone, Debug, Default, Args)]
pub struct CameraArgs {
    /// Look through this camera of a glTF scene (its camera or node name; default the
    /// first).
    #[arg(long, value_name = "NAME")]
    pub camera: Option<String>,
    /// Camera position.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub eye: Option<[f64; 3]>,
    /// The point the camera looks at.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub look_at: Option<[f64; 3]>,
    /// The camera's up vector.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub up: Option<[f64; 3]>,
    /// Vertical field of view in degrees.
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    pub fov: Option<f32>,
    /// Frame the scene's bounds from one side: front, back, left, right, top, bottom or iso
    /// (replaces the scene's camera but its field of view).
    #[arg(long, value_name = "SIDE", value_parser = parse_view, conflicts_with_all = ["eye", "look_at", "up"])]
    pub view: Option<View>,
}

impl CameraArgs {
    /// These flags as scene overrides (everything else left as the scene has it).
    pub fn overrides(&self) -> Overrides {
        Overrides {
            eye: self.eye.map(DVec3::from),
            look_at: self.look_at.map(DVec3::from),
            up: self.up.map(|v| DVec3::from(v).as_vec3()),
            fov_y: self.fov,
            view: self.view,
            camera: self.camera.clone(),
            ..Overrides::default()
        }
    }
}

impl RenderArgs {
    /// Every scene flag of `whitted render` as overrides for the front door.
    pub fn overrides(&self) -> Overrides {
        Overrides {
            size: self.size,
            shading: self.shading,
            samples: self.spp,
            max_depth: self.max_depth,
            shadows: self.no_shadows.then_some(false),
            two_sided: self.two_sided.then_some(true),
            encoding: self.encoding,
            spd: self.spd.then(|| {
                self.scene
                    .as_deref()
                    .map_or(Spd { from_nff: false }, Spd::for_file)
            }),
            turntable: self.turntable,
            ..self.camera.overrides()
        }
    }
}

/// The most worker threads a command may ask for: far above any core count a render can use,
/// and low enough that making the pool is immediate.
pub(crate) const MAX_THREADS: usize = 1024;

/// `--threads N`: 1 to [`MAX_THREADS`].
pub(crate) fn parse_threads(text: &str) -> Result<usize, String> {
    match text.trim().parse::<usize>() {
        Ok(n) if (1..=MAX_THREADS).contains(&n) => Ok(n),
        _ => Err(format!("expected a whole number from 1 to {MAX_THREADS}")),
    }
}

/// A shading mode by name (the model's own [`ShadingMode::NAMES`]).
pub(crate) fn parse_shading(text: &str) -> Result<ShadingMode, String> {
    text.parse()
}

/// `--view`: one of [`View::NAMES`].
pub(crate) fn parse_view(text: &str) -> Result<View, String> {
    text.parse()
}

/// `--encoding`: one of [`Encoding::NAMES`].
pub(crate) fn parse_encoding(text: &str) -> Result<Encoding, String> {
    text.parse()
}

/// `WIDTHxHEIGHT`, each side at least 1 and within the scene loader's limits (65535 per side,
/// 2^26 pixels), for every subcommand's `--size`.
pub(crate) fn parse_size(text: &str) -> Result<(u32, u32), String> {
    use whitted_scene::toml_format::{MAX_IMAGE_PIXELS, MAX_IMAGE_SIDE};
    let (w, h) = text
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("expected WIDTHxHEIGHT, got {text:?}"))?;
    let dim = |s: &str| match s.trim().parse::<u32>() {
        Ok(0) => Err("sizes must be at least 1".to_string()),
        Ok(v) => Ok(v),
        Err(_) => Err(format!("{s:?} is not a whole number")),
    };
    let (w, h) = (dim(w)?, dim(h)?);
    if i64::from(w) > MAX_IMAGE_SIDE
        || i64::from(h) > MAX_IMAGE_SIDE
        || i64::from(w) * i64::from(h) > MAX_IMAGE_PIXELS
    {
        return Err(format!(
            "{w}x{h}: image too large (at most {MAX_IMAGE_SIDE} per side and 2^26 pixels)"
        ));
    }
    Ok((w, h))
}

/// `X,Y,Z`: three finite numbers (kept in f64: positions are made relative to the eye before
/// they are rounded to f32).
pub(crate) fn parse_vec3(text: &str) -> Result<[f64; 3], String> {
    let parts: Vec<&str> = text.split(',').collect();
    if parts.len() != 3 {
        return Err(format!("expected three numbers X,Y,Z, got {text:?}"));
    }
    let mut out = [0.0; 3];
    for (slot, part) in out.iter_mut().zip(parts) {
        let value: f64 = part
            .trim()
            .parse()
            .map_err(|_| format!("{part:?} is not a number"))?;
        if !(value as f32).is_finite() {
            return Err(format!("{part:?} is not finite"));
        }
        *slot = value;
    }
    Ok(out)
}
