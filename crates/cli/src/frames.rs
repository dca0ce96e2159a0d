//! Frames on the command line: `--frames A..B[:STEP]`, output names with a run of `#`, and
//! what `--resume` checks before it skips a frame or a tile.

use std::path::{Path, PathBuf};

use whitted_render::output::{self, ImageFormat};

use crate::tile_meta::TileMeta;

/// The highest frame number the command line takes (that of the scene format's keys).
pub const MAX_FRAME: u32 = whitted_scene::animation::MAX_FRAME;

/// `--frames`: the frames `first`, `first + step`, ... up to `last`, both ends included.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameRange {
    /// The first frame.
    pub first: u32,
    /// The last frame that may be rendered (rendered when the steps land on it).
    pub last: u32,
    /// The step, at least 1.
    pub step: u32,
}

impl FrameRange {
    /// The frames, in order.
    pub fn frames(&self) -> impl Iterator<Item = u32> {
        (self.first..=self.last).step_by(self.step as usize)
    }
}

/// `A..B[:STEP]` (inclusive, as renderers count frames) or one frame `N`.
pub fn parse_frames(text: &str) -> Result<FrameRange, String> {
    let number = |s: &str| {
        let s = s.trim();
        match s.parse::<u32>() {
            Ok(n) if n <= MAX_FRAME => Ok(n),
            Ok(n) => Err(format!("frame {n}: frames are 0 to {MAX_FRAME}")),
            Err(_) => Err(format!(
                "{:?} is not a whole number (expected A..B[:STEP], e.g. 1..48:2)",
                s.chars().take(40).collect::<String>()
            )),
        }
    };
    let (range, step) = match text.split_once(':') {
        Some((range, step)) => (range, number(step)?),
        None => (text, 1),
    };
    if step == 0 {
        return Err("the step must be at least 1".to_string());
    }
    let (first, last) = match range.split_once("..") {
        Some((a, b)) => (number(a)?, number(b.strip_prefix('=').unwrap_or(b))?),
        None => {
            let n = number(range)?;
            (n, n)
        }
    };
    if first > last {
        return Err(format!(
            "{first}..{last}: the first frame comes after the last"
        ));
    }
    Ok(FrameRange { first, last, step })
}

/// Whether the file name of `path` holds a run of `#` (a frame number's place).
pub fn has_frame_field(path: &Path) -> bool {
    path.file_name()
        .is_some_and(|n| n.to_string_lossy().contains('#'))
}

/// `path` with the last run of `#` in its file name replaced by `frame`, zero-padded to the
/// run's length (`out_####.png`, 7: `out_0007.png`; a longer number is written whole). A name
/// without `#` is returned as it is.
pub fn frame_path(path: &Path, frame: u32) -> PathBuf {
    let Some(name) = path.file_name().map(|n| n.to_string_lossy().into_owned()) else {
        return path.to_path_buf();
    };
    let Some(end) = name.rfind('#') else {
        return path.to_path_buf();
    };
    let start = name[..end].trim_end_matches('#').len();
    let width = end + 1 - start;
    let named = format!(
        "{}{frame:0width$}{}",
        &name[..start],
        &name[end + 1..],
        width = width
    );
    path.with_file_name(named)
}

/// Whether `path` is a finished output of the render `expected` describes: it decodes to the
/// end, and what it says of itself (its PNG text chunk, or its EXR's tile attribute) names
/// the same scene hash (scene, settings and frame), version, image and window. Anything else
/// (no file, a truncated one, another scene's) is not complete, so the render redoes it.
pub fn is_complete(path: &Path, expected: &TileMeta) -> bool {
    let text = match ImageFormat::from_path(path) {
        Ok(ImageFormat::Png) => output::read_png_tag(path).ok().flatten(),
        Ok(ImageFormat::Exr) => output::read_tile(path).ok().map(|t| t.meta),
        _ => None,
    };
    let Some(found) = text.and_then(|t| serde_json::from_str::<TileMeta>(&t).ok()) else {
        return false;
    };
    found.same_render(expected)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_ranges_parse_inclusive_with_a_step() {
        let r = parse_frames("1..10:3").unwrap();
        assert_eq!(r.frames().collect::<Vec<_>>(), [1, 4, 7, 10]);
        assert_eq!(parse_frames("5").unwrap().frames().count(), 1);
        assert_eq!(parse_frames("0..=2").unwrap().frames().count(), 3);
        for bad in ["", "3..1", "1..2:0", "a..b", "-1..2", "0..9999999999"] {
            assert!(parse_frames(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_last_run_of_hashes_takes_the_padded_frame() {
        let p = |s: &str, f| frame_path(Path::new(s), f).display().to_string();
        assert_eq!(p("out_####.png", 7), "out_0007.png");
        assert_eq!(p("dir#/f_#.exr", 12), "dir#/f_12.exr");
        assert_eq!(p("a##_b###.png", 3), "a##_b003.png");
        assert_eq!(p("plain.png", 3), "plain.png");
        assert!(has_frame_field(Path::new("x/out_##.png")));
        assert!(!has_frame_field(Path::new("x#/out.png")));
    }
}
