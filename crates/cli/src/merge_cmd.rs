//! `whitted merge`: the tiles of `render --tile`/`--crop` assembled into one image, checked
//! to come from one scene and settings and to cover the image exactly once (docs/tiles.md).

use crate::failure::{bad_input, Classify, Failure};
use crate::tile_meta::{Rays, TileMeta, FORMAT};
use clap::Args;
use serde::Serialize;
use std::path::{Path, PathBuf};
use whitted_render::output::{self, Aov, ImageFormat, Tile};
use whitted_render::{Framebuffer, OutputError, Window};
use whitted_scene::Encoding;

/// `whitted merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The tiles (.exr files written by `whitted render --tile` or `--crop`).
    #[arg(required = true, value_name = "TILE")]
    pub tiles: Vec<PathBuf>,
    /// The full image: .png, .ppm, .jpg, .pfm or .exr, quantised as `whitted render` does.
    /// For the tiles of a frame, a run of `#` in the name (here, in --aov's and in
    /// --stats-json's) takes the frame's number, as in `render -o`.
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
    /// Extra output from the tiles' channels: depth=FILE or normal=FILE (.pfm or .exr; the
    /// tiles must have been rendered with `--aov depth` / `--aov normal`). Repeatable.
    #[arg(long, value_name = "NAME=FILE")]
    pub aov: Vec<String>,
    /// Write the PNG with alpha (the tiles must have been rendered with --alpha).
    #[arg(long)]
    pub alpha: bool,
    /// Write the tiles' summed ray counts as JSON (`-`: to stdout).
    #[arg(long, value_name = "FILE")]
    pub stats_json: Option<PathBuf>,
    /// No "wrote" line.
    #[arg(short, long)]
    pub quiet: bool,
}

/// The most tiles one merge reads.
const MAX_INPUTS: usize = whitted_render::window::MAX_TILES as usize;

/// Runs `whitted merge`.
pub fn run(args: &MergeArgs) -> Result<(), Failure> {
    if args.tiles.len() > MAX_INPUTS {
        return Err(bad_input(format!(
            "{} tiles: merge takes at most {MAX_INPUTS}",
            args.tiles.len()
        )));
    }
    let format = ImageFormat::from_path(&args.output).bad_input()?;
    if args.alpha && format != ImageFormat::Png {
        return Err(bad_input(format!(
            "{}: --alpha needs a .png output",
            args.output.display()
        )));
    }
    let aovs = crate::render_cmd::parse_aovs(&args.aov)?;
    let mut outputs: Vec<&Path> = vec![&args.output];
    outputs.extend(aovs.iter().map(|(_, p)| p.as_path()));
    outputs.extend(args.stats_json.as_deref().filter(|p| *p != Path::new("-")));
    crate::outputs::check_outputs(
        &outputs,
        &args.tiles.iter().map(PathBuf::as_path).collect::<Vec<_>>(),
    )?;

    let mut tiles: Vec<(&Path, Tile, TileMeta)> = Vec::with_capacity(args.tiles.len());
    for path in &args.tiles {
        let tile = output::read_tile(path).map_err(|e| match e {
            OutputError::Malformed { .. } => bad_input(e),
            other => Failure {
                kind: crate::failure::Kind::Failed,
                error: other.into(),
            },
        })?;
        let meta = parse_meta(path, &tile)?;
        tiles.push((path, tile, meta));
    }

    // The image is the one most tiles belong to (the first tile's on a tie); any other is
    // foreign.
    let key = |m: &TileMeta| (m.version.clone(), m.scene_hash.clone(), m.full);
    let mut best = 0;
    let mut best_count = 0;
    for (i, (_, _, m)) in tiles.iter().enumerate() {
        let count = tiles.iter().filter(|(_, _, o)| key(o) == key(m)).count();
        if count > best_count {
            (best, best_count) = (i, count);
        }
    }
    let (reference_path, _, reference) = &tiles[best];
    for (path, _, m) in &tiles {
        if key(m) == key(reference) {
            continue;
        }
        let why = if m.version != reference.version {
            format!(
                "rendered by whitted {}, not {}",
                m.version, reference.version
            )
        } else if m.full != reference.full {
            format!(
                "a tile of a {}x{} image, not {}x{}",
                m.full[0], m.full[1], reference.full[0], reference.full[1]
            )
        } else {
            format!(
                "another scene or other settings (scene hash {}, not {})",
                &m.scene_hash[..m.scene_hash.len().min(12)],
                &reference.scene_hash[..reference.scene_hash.len().min(12)]
            )
        };
        return Err(bad_input(format!(
            "{} is foreign: {why} ({} of the {} tiles agree with {})",
            path.display(),
            best_count,
            tiles.len(),
            reference_path.display()
        )));
    }
    let [width, height] = reference.full;
    // Names with a run of # take the frame the tiles are of (a still's are kept as they are).
    let frame_named = |p: &Path| match reference.frame {
        Some(f) => crate::frames::frame_path(p, f),
        None => p.to_path_buf(),
    };
    let output = frame_named(&args.output);
    let aovs: Vec<(Aov, PathBuf)> = aovs.iter().map(|(a, p)| (*a, frame_named(p))).collect();
    let stats_json = args.stats_json.as_deref().map(|p| {
        if p == Path::new("-") {
            p.to_path_buf()
        } else {
            frame_named(p)
        }
    });
    let named: Vec<&Path> = std::iter::once(output.as_path())
        .chain(aovs.iter().map(|(_, p)| p.as_path()))
        .chain(stats_json.as_deref())
        .collect();
    let mut files = named;
    files.retain(|p| *p != Path::new("-"));
    crate::outputs::check_outputs(
        &files,
        &args.tiles.iter().map(PathBuf::as_path).collect::<Vec<_>>(),
    )?;

    // Exactly once: no two windows overlap, and together they hold every pixel.
    let mut order: Vec<usize> = (0..tiles.len()).collect();
    order.sort_by_key(|&i| {
        let w = tiles[i].1.window;
        (w.y0, w.x0)
    });
    for (k, &i) in order.iter().enumerate() {
        let a = tiles[i].1.window;
        for &j in &order[k + 1..] {
            let b = tiles[j].1.window;
            if b.y0 >= a.y1 {
                break;
            }
            if a.overlaps(&b) {
                let (first, second) = (i.min(j), i.max(j));
                return Err(bad_input(format!(
                    "{} {} and {} {} overlap",
                    tiles[first].0.display(),
                    tiles[first].1.window,
                    tiles[second].0.display(),
                    tiles[second].1.window
                )));
            }
        }
    }
    let area: u64 = tiles
        .iter()
        .map(|(_, t, _)| u64::from(t.window.width()) * u64::from(t.window.height()))
        .sum();
    let total = u64::from(width) * u64::from(height);
    if area < total {
        return Err(bad_input(missing(&tiles, width, height, total - area)));
    }

    // Every channel asked for is in every tile.
    for (path, tile, _) in &tiles {
        for (aov, _) in &aovs {
            let has = match aov {
                Aov::Depth => tile.channels.depth,
                Aov::Normal => tile.channels.normal,
            };
            if !has {
                return Err(bad_input(format!(
                    "{}: carries no {aov} (render the tiles with --aov {aov})",
                    path.display()
                )));
            }
        }
        if args.alpha && !tile.channels.coverage {
            return Err(bad_input(format!(
                "{}: carries no coverage (render the tiles with --alpha)",
                path.display()
            )));
        }
    }

    let mut full = if aovs.is_empty() {
        Framebuffer::color_only(width, height)
    } else {
        Framebuffer::new(width, height)
    }
    .failed()?;
    if args.alpha {
        full.keep_coverage().failed()?;
    }
    let mut rays = Rays::default();
    let mut render_s = 0.0;
    for (_, tile, meta) in &tiles {
        paste(&mut full, &tile.fb, tile.window);
        rays.add(&meta.rays);
        render_s += meta.render_s;
    }

    let encoding: Encoding = reference.encoding.parse().map_err(|e| {
        bad_input(format!(
            "{}: encoding {:?}: {e}",
            reference_path.display(),
            reference.encoding
        ))
    })?;
    // A frame's tiles make a frame that says what it is, as the frame rendered whole does.
    let tag = reference.frame.map(|_| TileMeta {
        window: [0, 0, width, height],
        tile: None,
        aovs: aovs.iter().map(|(a, _)| a.name().to_string()).collect(),
        alpha: args.alpha,
        ..reference.clone()
    });
    let color = crate::outputs::stage_image(
        &output,
        &full,
        encoding,
        glam::Vec3::from_array(reference.background),
        args.alpha,
        tag.as_ref(),
    )?;
    let mut staged = Vec::new();
    for (aov, path) in &aovs {
        staged.push(output::stage_aov(path, &full, *aov).failed()?);
    }
    staged.push(color);
    crate::outputs::commit_with_report(staged, stats_json.as_deref(), || MergeReport {
        tiles: tiles.len(),
        image: [width, height],
        rays,
        render_s,
    })?;
    if !args.quiet {
        note!(
            "whitted: merged {} tiles into {} ({width}x{height}, {} rays)",
            tiles.len(),
            output.display(),
            rays.total
        );
    }
    Ok(())
}

/// `merge --stats-json`.
#[derive(Serialize)]
struct MergeReport {
    tiles: usize,
    image: [u32; 2],
    /// The tiles' rays summed: a tile traces the rays on its borders again, so with more
    /// than one tile this is more than one render of the whole image traces.
    rays: Rays,
    /// The tiles' render seconds summed.
    render_s: f64,
}

/// A tile's document, checked against the file's own windows.
fn parse_meta(path: &Path, tile: &Tile) -> Result<TileMeta, Failure> {
    let not_tile =
        |why: String| bad_input(format!("{}: not a whitted tile ({why})", path.display()));
    let meta: TileMeta = serde_json::from_str(&tile.meta)
        .map_err(|e| not_tile(format!("its {} attribute: {e}", output::TILE_ATTRIBUTE)))?;
    if meta.format != FORMAT {
        return Err(not_tile(format!(
            "format {:?}, not {FORMAT:?}",
            meta.format
        )));
    }
    let w = tile.window;
    if meta.full != [tile.full.0, tile.full.1] || meta.window != [w.x0, w.y0, w.x1, w.y1] {
        return Err(not_tile(format!(
            "its attribute places it at {:?} of {:?}, its data window at {w} of {}x{}",
            meta.window, meta.full, tile.full.0, tile.full.1
        )));
    }
    Ok(meta)
}

/// What pixels no tile holds: the missing tiles by number when every tile is one of N, else
/// the first row of missing pixels.
fn missing(tiles: &[(&Path, Tile, TileMeta)], width: u32, height: u32, pixels: u64) -> String {
    let counts: Vec<Option<u32>> = tiles.iter().map(|(_, _, m)| m.tile.map(|t| t[1])).collect();
    if let Some(Some(count)) = counts.first().copied() {
        if counts.iter().all(|c| *c == Some(count)) {
            let have: Vec<u32> = tiles
                .iter()
                .filter_map(|(_, _, m)| m.tile.map(|t| t[0]))
                .collect();
            let absent: Vec<u32> = (0..count).filter(|i| !have.contains(i)).collect();
            if let Some(&first) = absent.first() {
                if let Ok(window) = Window::tile(first, count, width, height) {
                    let shown: Vec<String> = absent.iter().take(8).map(|i| i.to_string()).collect();
                    return format!(
                        "tile {first}/{count} {window} is missing ({} of {count} missing: {}{}); {pixels} pixels are in no tile",
                        absent.len(),
                        shown.join(", "),
                        if absent.len() > 8 { ", ..." } else { "" }
                    );
                }
            }
        }
    }
    // The first row with a gap, and the gap's columns.
    for y in 0..height {
        let mut spans: Vec<(u32, u32)> = tiles
            .iter()
            .map(|(_, t, _)| t.window)
            .filter(|w| w.y0 <= y && y < w.y1)
            .map(|w| (w.x0, w.x1))
            .collect();
        spans.sort_unstable();
        let mut x = 0;
        for (x0, x1) in spans.iter().copied().chain([(width, width)]) {
            if x0 > x {
                return format!(
                    "pixels missing: columns {x}..{x0} of row {y} are in no tile (the first gap; {pixels} pixels missing)"
                );
            }
            x = x.max(x1);
        }
    }
    format!("{pixels} pixels are in no tile")
}

/// Copies `tile` into `full` at `window`: colour, and the AOVs and coverage `full` keeps.
fn paste(full: &mut Framebuffer, tile: &Framebuffer, window: Window) {
    let (fw, tw) = (full.width as usize, tile.width as usize);
    for y in 0..tile.height as usize {
        let (src, dst) = (y * tw, (window.y0 as usize + y) * fw + window.x0 as usize);
        full.color[dst..dst + tw].copy_from_slice(&tile.color[src..src + tw]);
        if full.has_aovs() {
            full.depth[dst..dst + tw].copy_from_slice(&tile.depth[src..src + tw]);
            full.normal[dst..dst + tw].copy_from_slice(&tile.normal[src..src + tw]);
        }
        if full.has_coverage() {
            full.coverage[dst..dst + tw].copy_from_slice(&tile.coverage[src..src + tw]);
        }
    }
}
