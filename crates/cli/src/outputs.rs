//! Output paths, checked before any work: a run writes all its outputs or none, so every path
//! must be writable, distinct from the others and from every input, and must not replace
//! anything but a regular file.

use crate::failure::{bad_input, Failure};
use std::path::{Path, PathBuf};

/// The longest file name most file systems take (NAME_MAX).
const MAX_NAME_BYTES: usize = 255;

/// Where `path` would be written, made absolute so two spellings of one file compare equal:
/// the directory canonicalised, the file name kept.
fn resolved(path: &Path) -> Result<PathBuf, Failure> {
    let name = path
        .file_name()
        .ok_or_else(|| bad_input(format!("{}: not a file name", path.display())))?;
    if name.len() > MAX_NAME_BYTES {
        return Err(bad_input(format!(
            "{}: the file name is longer than {MAX_NAME_BYTES} bytes",
            path.display()
        )));
    }
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let dir = dir
        .canonicalize()
        .ok()
        .filter(|d| d.is_dir())
        .ok_or_else(|| {
            bad_input(format!(
                "{}: no such directory {}",
                path.display(),
                dir.display()
            ))
        })?;
    let target = dir.join(name);
    if let Ok(meta) = std::fs::symlink_metadata(&target) {
        if !meta.file_type().is_file() {
            return Err(bad_input(format!(
                "{}: exists and is not a regular file; it would be replaced",
                path.display()
            )));
        }
    }
    Ok(target)
}

/// Checks `outputs` against each other and against `inputs` (files this run reads).
pub fn check_outputs(outputs: &[&Path], inputs: &[&Path]) -> Result<(), Failure> {
    let inputs: Vec<PathBuf> = inputs
        .iter()
        .filter_map(|p| p.canonicalize().ok())
        .collect();
    let mut seen: Vec<(PathBuf, &Path)> = Vec::with_capacity(outputs.len());
    for &path in outputs {
        let target = resolved(path)?;
        if inputs.contains(&target) {
            return Err(bad_input(format!(
                "{}: the output would overwrite an input",
                path.display()
            )));
        }
        if let Some((_, first)) = seen.iter().find(|(t, _)| *t == target) {
            return Err(bad_input(format!(
                "{}: written twice (also as {})",
                path.display(),
                first.display()
            )));
        }
        seen.push((target, path));
    }
    Ok(())
}

/// Commits a command's staged outputs, with its JSON report staged alongside where
/// `stats_json` names a file; `-` prints it to stdout, after the commit, so a failed write
/// prints no report. `report` is made only if asked for.
pub fn commit_with_report<T: serde::Serialize>(
    mut staged: Vec<whitted_render::output::Staged>,
    stats_json: Option<&Path>,
    report: impl FnOnce() -> T,
) -> Result<(), Failure> {
    use crate::failure::Classify;
    use whitted_render::output;
    let mut to_stdout = None;
    if let Some(path) = stats_json {
        let text = serde_json::to_string_pretty(&report()).failed()?;
        if path == Path::new("-") {
            to_stdout = Some(text);
        } else {
            staged.push(output::stage_bytes(path, text.as_bytes()).failed()?);
        }
    }
    output::commit_all(staged).failed()?;
    if let Some(text) = to_stdout {
        say!("{text}");
    }
    Ok(())
}

/// Stages a whole image at `path` in its format (from its extension): 8-bit colour (RGBA
/// un-premultiplied from `background` where `alpha`), or float colour. A frame carries `tag`,
/// what it is ([`crate::tile_meta::TileMeta::identity`]), for `--resume` to check: as a PNG's
/// text chunk, or as an EXR that is one tile covering the image. A still (`tag` `None`) is
/// written as it always was. `render` and `merge` both write through here, so a merged frame
/// is byte for byte the frame rendered whole.
pub fn stage_image(
    path: &Path,
    fb: &whitted_render::Framebuffer,
    encoding: whitted_scene::Encoding,
    background: glam::Vec3,
    alpha: bool,
    tag: Option<&crate::tile_meta::TileMeta>,
) -> Result<whitted_render::output::Staged, Failure> {
    use crate::failure::Classify;
    use whitted_render::output::{self, ImageFormat, TileChannels};
    let text = match tag {
        Some(meta) => Some(serde_json::to_string(&meta.identity()).failed()?),
        None => None,
    };
    let format = ImageFormat::from_path(path).bad_input()?;
    match (&text, format) {
        (Some(text), ImageFormat::Exr) => {
            let (w, h) = (fb.width, fb.height);
            let window = whitted_render::Window::new([0, 0, w, h], w, h).failed()?;
            let channels = TileChannels {
                coverage: alpha,
                ..TileChannels::default()
            };
            output::stage_tile(path, fb, window, (w, h), channels, text)
        }
        _ if alpha => {
            output::stage_color_with_alpha(path, fb, encoding, background, text.as_deref())
        }
        _ => output::stage_color(path, fb, encoding, text.as_deref()),
    }
    .failed()
}
