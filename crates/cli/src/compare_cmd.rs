//! `whitted compare`: one scene rendered two ways, or two images, with error metrics.
//!
//! * `whitted compare SCENE [--modes A,B] [--size WxH] [--threads N] [-o FILE] [--json] [-q]`
//!   renders SCENE in mode A (default `gl`: Gouraud, no shadows, depth 1, as OpenGL's
//!   fixed-function pipeline) and mode B (default `rt`: Phong, shadows, the scene's depth, as a
//!   Whitted ray tracer). The mode syntax is [`Mode`]'s (`compare_modes.rs`).
//! * `whitted compare IMG1 IMG2 [-o FILE] [--json]` compares two image files (.png, .ppm,
//!   .pfm, .exr) of the same size; IMG1 is the reference.
//!
//! Either way it writes one 8-bit picture (`-o`, default `compare.png`; .png or .ppm): A, B and
//! the difference heatmap side by side over a caption band (see `whitted_metrics`), and
//! prints the metrics on stdout, as text or, with `--json`, as one JSON object.

use crate::args::{parse_size, CameraArgs};
use crate::compare_modes::{self, Mode};
use crate::failure::{bad_input, Classify, Failure};
use clap::Args;
use glam::Vec3;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::Serialize;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use whitted_accel::BuildOptions;
use whitted_metrics::{Composite, ImageRef, Metrics, Pixels};
use whitted_render::output::{self, Channels, ImageFormat, StoredImage, StoredPixels};
use whitted_render::{open, prepare, render, Prepared, RenderError};
use whitted_scene::{Encoding, Overrides, Scene};

/// `whitted compare SCENE | IMG1 IMG2`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// A scene (.toml, .obj, .nff, .ply, .gltf, .glb) to render two ways, or two images (.png, .ppm, .pfm, .exr)
    /// of the same size, the first being the reference.
    #[arg(num_args = 1..=2, required = true, value_name = "SCENE | IMG1 IMG2")]
    pub inputs: Vec<PathBuf>,
    /// The picture: A, B and their difference heatmap side by side (.png or .ppm).
    #[arg(short, long, default_value = "compare.png")]
    pub output: PathBuf,
    /// Print the metrics as one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// The two render modes A,B: each gl, rt, scene or a +-joined list of flat,
    /// flat_provoking, gouraud, phong, shadows, noshadows, depth=N (e.g. phong+noshadows,rt).
    /// Default gl,rt. Scene only.
    #[arg(long, value_name = "A,B")]
    pub modes: Option<String>,
    /// Image size of each render, WIDTHxHEIGHT. Scene only.
    #[arg(long, value_name = "WxH", value_parser = parse_size)]
    pub size: Option<(u32, u32)>,
    /// Camera position and view of each render. Scene only.
    #[command(flatten)]
    pub camera: CameraArgs,
    /// Worker threads (default: all cores). Scene only.
    #[arg(long, value_name = "N", value_parser = crate::args::parse_threads)]
    pub threads: Option<usize>,
    /// No progress bar and no "wrote" line.
    #[arg(short, long)]
    pub quiet: bool,
}

/// Runs `whitted compare`.
pub fn run(args: &CompareArgs) -> Result<(), Failure> {
    check_output(args)?;
    let compared = match args.inputs.as_slice() {
        [scene] => compare_scene(args, scene)?,
        [a, b] => compare_images(args, a, b)?,
        _ => return Err(bad_input("expected a scene, or two images")),
    };
    let Compared {
        width,
        height,
        a,
        b,
        sides,
    } = compared;
    let (ia, ib) = (image_ref(width, height, &a), image_ref(width, height, &b));
    let metrics = Metrics::compute(&ia, &ib).bad_input()?;
    let picture =
        Composite::new(&ia, &ib, [&sides[0].label, &sides[1].label], &metrics).failed()?;
    // Written a row at a time: the picture of two large images never exists whole.
    let mut row = vec![Vec3::ZERO; picture.width() as usize];
    output::write_8bit_rows(
        &args.output,
        picture.width(),
        picture.height(),
        Channels::Rgb,
        |y, bytes| {
            picture.row(y, &mut row);
            output::quantize_row(&row, Encoding::Linear, bytes);
        },
    )
    .failed()?;

    let report = Report::new(&args.output, width, height, sides, &metrics);
    if args.json {
        let text = serde_json::to_string_pretty(&report).failed()?;
        say!("{text}");
    } else {
        out!("{}", report.text());
    }
    if !args.quiet {
        note!(
            "whitted: wrote {} ({}x{})",
            args.output.display(),
            picture.width(),
            picture.height()
        );
    }
    Ok(())
}

/// The metrics' view of stored pixels.
fn image_ref(width: u32, height: u32, pixels: &StoredPixels) -> ImageRef<'_> {
    ImageRef {
        width,
        height,
        pixels: match pixels {
            StoredPixels::Float(p) => Pixels::Float(p),
            StoredPixels::Rgb8(p) => Pixels::Rgb8(p),
            StoredPixels::Rgb16(p) => Pixels::Rgb16(p),
        },
    }
}

/// Two images of display values, and what they are.
struct Compared {
    width: u32,
    height: u32,
    a: StoredPixels,
    b: StoredPixels,
    sides: [Side; 2],
}

/// One side of the comparison, as reported.
#[derive(Serialize)]
struct Side {
    /// The mode as written, or the file name.
    label: String,
    /// The image file, in image mode.
    #[serde(skip_serializing_if = "Option::is_none")]
    path: Option<String>,
    /// The resolved settings, in scene mode.
    #[serde(skip_serializing_if = "Option::is_none")]
    shading: Option<&'static str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    shadows: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    max_depth: Option<u32>,
}

/// The output must be an 8-bit format, in an existing directory, and not one of the inputs.
fn check_output(args: &CompareArgs) -> Result<(), Failure> {
    let path = &args.output;
    match ImageFormat::from_path(path).bad_input()? {
        ImageFormat::Png | ImageFormat::Ppm => {}
        _ => {
            return Err(bad_input(format!(
                "{}: the comparison picture is an 8-bit image: use .png or .ppm",
                path.display()
            )))
        }
    }
    let inputs: Vec<&Path> = args.inputs.iter().map(PathBuf::as_path).collect();
    crate::outputs::check_outputs(&[path], &inputs)?;
    Ok(())
}

fn compare_images(args: &CompareArgs, a: &Path, b: &Path) -> Result<Compared, Failure> {
    let scene_only = [
        ("--modes", args.modes.is_some()),
        ("--size", args.size.is_some()),
        ("--threads", args.threads.is_some()),
        ("--eye", args.camera.eye.is_some()),
        ("--look-at", args.camera.look_at.is_some()),
        ("--up", args.camera.up.is_some()),
        ("--fov", args.camera.fov.is_some()),
    ];
    if let Some((flag, _)) = scene_only.iter().find(|(_, given)| *given) {
        return Err(bad_input(format!(
            "{flag} applies to a scene, not to two images"
        )));
    }
    let StoredImage {
        width: aw,
        height: ah,
        pixels: pa,
    } = output::read_stored_image(a).bad_input()?;
    let StoredImage {
        width: bw,
        height: bh,
        pixels: pb,
    } = output::read_stored_image(b).bad_input()?;
    if (aw, ah) != (bw, bh) {
        return Err(bad_input(format!(
            "{} is {aw}x{ah} but {} is {bw}x{bh}: images must have the same size",
            a.display(),
            b.display()
        )));
    }
    let side = |p: &Path| Side {
        label: p.file_name().map_or_else(
            || p.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        ),
        path: Some(p.display().to_string()),
        shading: None,
        shadows: None,
        max_depth: None,
    };
    Ok(Compared {
        width: aw,
        height: ah,
        a: pa,
        b: pb,
        sides: [side(a), side(b)],
    })
}

fn compare_scene(args: &CompareArgs, path: &Path) -> Result<Compared, Failure> {
    let (mode_a, mode_b) = Mode::parse_pair(args.modes.as_deref().unwrap_or("gl,rt"))
        .map_err(|e| bad_input(format!("--modes: {e}")))?;
    let overrides = Overrides {
        size: args.size,
        ..args.camera.overrides()
    };
    // Loaded and prepared once through the front door; each mode then changes only the
    // lighting of the prepared (eye-centred) scene.
    let base = open(path, &overrides).bad_input()?;
    crate::console::show_warnings(&base.scene().warnings)?;
    let cancel = crate::failure::cancel_on_ctrl_c();
    let mut images = Vec::with_capacity(2);
    let mut sides = Vec::with_capacity(2);
    let mut size = (0, 0);
    for mode in [&mode_a, &mode_b] {
        let mut variant = Scene::clone(base.scene());
        mode.apply(&mut variant.lighting);
        let prepared = prepare(variant, &Overrides::default()).bad_input()?;
        let lighting = &prepared.scene().lighting;
        sides.push(Side {
            label: format!("{} ({})", mode.name, compare_modes::describe(lighting)),
            path: None,
            shading: Some(lighting.shading.name()),
            shadows: Some(lighting.shadows),
            max_depth: Some(lighting.max_depth),
        });
        let image = &prepared.scene().image;
        size = (image.width, image.height);
        images.push(render_mode(args, &prepared, &mode.name, &cancel)?);
    }
    let b = StoredPixels::Float(images.pop().unwrap_or_default());
    let a = StoredPixels::Float(images.pop().unwrap_or_default());
    let [sa, sb]: [Side; 2] = sides
        .try_into()
        .map_err(|_| anyhow::anyhow!("internal: two sides expected"))
        .failed()?;
    Ok(Compared {
        width: size.0,
        height: size.1,
        a,
        b,
        sides: [sa, sb],
    })
}

/// Renders one variant and returns its display values: each channel clamped to [0, 1] and
/// encoded with the scene's encoding, as an 8-bit file would hold it before rounding.
fn render_mode(
    args: &CompareArgs,
    prepared: &Prepared,
    name: &str,
    cancel: &AtomicBool,
) -> Result<Vec<Vec3>, Failure> {
    let scene = prepared.scene();
    let tracer = prepared.tracer(&BuildOptions::default()).bad_input()?;
    let (width, height) = (scene.image.width, scene.image.height);
    let camera = prepared.camera();
    let options = prepared.render_options(args.threads, None);
    let bar = progress_bar(args.quiet, name);
    let rendered = render(
        &tracer,
        &camera,
        width,
        height,
        &options,
        cancel,
        |done, total| {
            bar.set_length(total);
            bar.set_position(done.max(bar.position()));
        },
    );
    bar.finish_and_clear();
    let framebuffer = match rendered {
        Ok((fb, _)) => fb,
        Err(RenderError::Cancelled) => return Err(crate::failure::interrupted()),
        Err(error) => return Err(error).failed(),
    };
    let encode = |v: f32| -> f32 {
        let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
        match scene.image.encoding {
            Encoding::Linear => v,
            Encoding::Srgb => output::srgb_oetf(f64::from(v)) as f32,
        }
    };
    Ok(framebuffer
        .color
        .iter()
        .map(|c| Vec3::new(encode(c.x), encode(c.y), encode(c.z)))
        .collect())
}
fn progress_bar(quiet: bool, name: &str) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(0), ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template(&format!(
        "{{spinner}} rendering {name} [{{bar:40}}] {{percent}}% {{elapsed}} (eta {{eta}})"
    )) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

/// What `--json` prints.
#[derive(Serialize)]
struct Report {
    a: Side,
    b: Side,
    width: u32,
    height: u32,
    rmse: f64,
    /// `null` when the images are identical (infinite PSNR).
    psnr_db: Option<f64>,
    ssim: f64,
    ssim_window: &'static str,
    flip: f64,
    max_difference: f64,
    fraction_above_1_255: f64,
    fraction_above_8_255: f64,
    /// The value at the top of the heatmap's colour scale (its bottom is 0).
    heatmap_max: f64,
    /// The values as stored, unclamped (HDR images), and the non-finite pixels.
    stored: StoredReport,
    output: String,
}

/// [`whitted_metrics::Stored`], as printed.
#[derive(Serialize)]
struct StoredReport {
    rmse: f64,
    relative_rmse: f64,
    max_abs: f64,
    nonfinite_a: u64,
    nonfinite_b: u64,
    identical: bool,
}

impl Report {
    fn new(output: &Path, width: u32, height: u32, sides: [Side; 2], m: &Metrics) -> Report {
        let [a, b] = sides;
        Report {
            a,
            b,
            width,
            height,
            rmse: m.rmse,
            psnr_db: m.psnr_db.is_finite().then_some(m.psnr_db),
            ssim: m.ssim,
            ssim_window: "gaussian 11x11 sigma 1.5",
            flip: m.flip,
            max_difference: m.max_difference,
            fraction_above_1_255: m.fraction_above_1,
            fraction_above_8_255: m.fraction_above_8,
            heatmap_max: whitted_metrics::heat_scale(m),
            stored: StoredReport {
                rmse: m.stored.rmse,
                relative_rmse: m.stored.relative_rmse,
                max_abs: m.stored.max_abs,
                nonfinite_a: m.stored.nonfinite_a,
                nonfinite_b: m.stored.nonfinite_b,
                identical: m.stored.identical(),
            },
            output: output.display().to_string(),
        }
    }

    fn text(&self) -> String {
        let psnr = match self.psnr_db {
            Some(p) => format!("{p:.3} dB"),
            None if self.stored.identical => "inf (identical)".to_string(),
            None => "inf (identical once clamped to [0, 1]; see stored)".to_string(),
        };
        let st = &self.stored;
        format!(
            "A          {}\n\
             B          {}\n\
             size       {}x{}\n\
             RMSE       {:.6}\n\
             PSNR       {psnr}\n\
             SSIM       {:.6} (mean, luminance, {} window)\n\
             FLIP       {:.6} (mean LDR-FLIP, A as reference)\n\
             max diff   {:.6}\n\
             > 1/255    {:.3}% of pixels\n\
             > 8/255    {:.3}% of pixels\n\
             stored     RMSE {:.6}, relative RMSE {:.6}, max |A-B| {:.6}, non-finite pixels {} in A, {} in B\n",
            self.a.label,
            self.b.label,
            self.width,
            self.height,
            self.rmse,
            self.ssim,
            self.ssim_window,
            self.flip,
            self.max_difference,
            100.0 * self.fraction_above_1_255,
            100.0 * self.fraction_above_8_255,
            st.rmse,
            st.relative_rmse,
            st.max_abs,
            st.nonfinite_a,
            st.nonfinite_b,
        )
    }
}
