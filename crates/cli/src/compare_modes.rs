//! The render configurations ("modes") that `whitted compare SCENE --modes A,B` compares:
//! the grammar of `--modes` ([`Mode`]) and how the resolved settings are described.

use whitted_scene::{Lighting, ShadingMode};

/// One render configuration: which lighting settings to override in the scene.
///
/// # Syntax ([`Mode::parse`])
///
/// A mode is a `+`-joined list of tokens, applied to the scene's own settings:
///
/// | token                  | sets                                                        |
/// |------------------------|-------------------------------------------------------------|
/// | `gl`                   | `gouraud+noshadows+depth=1`: what OpenGL's pipeline computes |
/// | `rt`                   | `phong+shadows` and the scene's depth: a Whitted ray tracer |
/// | `scene`                | nothing: the scene file's own settings                      |
/// | `flat`, `flat_provoking`, `gouraud`, `phong` | the shading mode (as in the scene file) |
/// | `shadows`, `noshadows` | shadow rays on or off                                       |
/// | `depth=N`              | the ray-tree depth, 1 to 100 (the eye ray is depth 1)       |
///
/// A preset (`gl`, `rt`, `scene`) may only come first; the tokens after it override its
/// settings (`rt+depth=2`, `gl+phong`). Apart from that, each setting may be given once.
/// Tokens are case-insensitive and may be surrounded by spaces.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Mode {
    /// The mode as written (trimmed, lower case), used as its label.
    pub name: String,
    /// The shading mode, or `None` for the scene's.
    pub shading: Option<ShadingMode>,
    /// Shadows on or off, or `None` for the scene's.
    pub shadows: Option<bool>,
    /// The ray-tree depth, or `None` for the scene's.
    pub max_depth: Option<u32>,
}

/// The largest `depth=N` a mode accepts.
pub const MAX_MODE_DEPTH: u32 = 100;

/// Why a mode does not parse; the message names the offending token.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("mode {mode:?}: {reason}")]
pub struct ParseModeError {
    /// The whole mode.
    pub mode: String,
    /// What is wrong with it.
    pub reason: String,
}

impl Mode {
    /// The `gl` preset: Gouraud shading, no shadows, depth 1.
    pub fn gl() -> Mode {
        Mode {
            name: "gl".into(),
            shading: Some(ShadingMode::Gouraud),
            shadows: Some(false),
            max_depth: Some(1),
        }
    }

    /// The `rt` preset: Phong shading, shadows, the scene's depth.
    pub fn rt() -> Mode {
        Mode {
            name: "rt".into(),
            shading: Some(ShadingMode::Phong),
            shadows: Some(true),
            max_depth: None,
        }
    }

    /// Parses one mode (syntax in the type's docs).
    pub fn parse(text: &str) -> Result<Mode, ParseModeError> {
        let name = text.trim().to_ascii_lowercase();
        let fail = |reason: String| ParseModeError {
            mode: text.trim().to_string(),
            reason,
        };
        if name.is_empty() {
            return Err(fail(
                "empty; expected gl, rt, scene or a +-joined list such as phong+shadows+depth=5"
                    .into(),
            ));
        }
        let mut mode = Mode {
            name: name.clone(),
            shading: None,
            shadows: None,
            max_depth: None,
        };
        // Which settings a token after the preset has set, to reject repeats.
        let mut set = [false; 3];
        for (i, token) in name.split('+').map(str::trim).enumerate() {
            let preset = match token {
                "gl" => Some(Mode::gl()),
                "rt" => Some(Mode::rt()),
                "scene" => Some(Mode {
                    name: String::new(),
                    shading: None,
                    shadows: None,
                    max_depth: None,
                }),
                _ => None,
            };
            if let Some(p) = preset {
                if i > 0 {
                    return Err(fail(format!("the preset {token:?} may only come first")));
                }
                (mode.shading, mode.shadows, mode.max_depth) = (p.shading, p.shadows, p.max_depth);
                continue;
            }
            let slot = match token {
                _ if ShadingMode::NAMES.contains(&token) => {
                    mode.shading = token.parse().ok();
                    0
                }
                "shadows" | "noshadows" => {
                    mode.shadows = Some(token == "shadows");
                    1
                }
                _ if token.starts_with("depth=") => {
                    let value = token["depth=".len()..].trim();
                    let depth: u32 = value
                        .parse()
                        .ok()
                        .filter(|d| (1..=MAX_MODE_DEPTH).contains(d))
                        .ok_or_else(|| {
                            fail(format!(
                                "depth={value}: expected a whole number from 1 to \
                                 {MAX_MODE_DEPTH} (the eye ray is depth 1)"
                            ))
                        })?;
                    mode.max_depth = Some(depth);
                    2
                }
                "" => return Err(fail("empty token between '+' signs".into())),
                _ => {
                    return Err(fail(format!(
                        "unknown token {token:?}; expected gl, rt, scene, flat, flat_provoking, \
                         gouraud, phong, shadows, noshadows or depth=N"
                    )))
                }
            };
            if std::mem::replace(&mut set[slot], true) {
                let what = ["the shading", "shadows", "the depth"][slot];
                return Err(fail(format!("{what} is set twice")));
            }
        }
        Ok(mode)
    }

    /// Parses `A,B`: two modes separated by one comma.
    pub fn parse_pair(text: &str) -> Result<(Mode, Mode), ParseModeError> {
        let parts: Vec<&str> = text.split(',').collect();
        if parts.len() != 2 {
            return Err(ParseModeError {
                mode: text.to_string(),
                reason: format!(
                    "expected two modes separated by one comma, e.g. gl,rt (found {})",
                    parts.len()
                ),
            });
        }
        Ok((Mode::parse(parts[0])?, Mode::parse(parts[1])?))
    }

    /// Applies the mode's overrides to a scene's lighting settings.
    pub fn apply(&self, lighting: &mut Lighting) {
        if let Some(s) = self.shading {
            lighting.shading = s;
        }
        if let Some(s) = self.shadows {
            lighting.shadows = s;
        }
        if let Some(d) = self.max_depth {
            lighting.max_depth = d;
        }
    }
}

/// A one-line description of resolved settings, e.g. `gouraud, no shadows, depth 1`.
pub fn describe(lighting: &Lighting) -> String {
    format!(
        "{}, {}, depth {}",
        lighting.shading.name(),
        if lighting.shadows {
            "shadows"
        } else {
            "no shadows"
        },
        lighting.max_depth
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn modes_parse_presets_tokens_and_pairs_and_reject_the_rest() {
        assert_eq!(Mode::parse("gl").unwrap(), Mode::gl());
        assert_eq!(Mode::parse(" RT ").unwrap(), Mode::rt());
        let m = Mode::parse("phong+noshadows+depth=5").unwrap();
        assert_eq!(
            (m.shading, m.shadows, m.max_depth),
            (Some(ShadingMode::Phong), Some(false), Some(5))
        );
        let m = Mode::parse("rt+depth=2").unwrap();
        assert_eq!((m.shadows, m.max_depth), (Some(true), Some(2)));
        let m = Mode::parse("gl+phong").unwrap();
        assert_eq!(m.shading, Some(ShadingMode::Phong));
        let m = Mode::parse("scene+flat").unwrap();
        assert_eq!((m.shading, m.shadows), (Some(ShadingMode::Flat), None));
        for bad in [
            "",
            "glx",
            "phong+flat",
            "depth=0",
            "depth=x",
            "depth=101",
            "flat+gl",
            "phong++shadows",
            "shadows+noshadows",
        ] {
            assert!(Mode::parse(bad).is_err(), "{bad:?} parsed");
        }
        assert!(Mode::parse_pair("gl,rt").is_ok());
        assert!(Mode::parse_pair("gl").is_err());
        assert!(Mode::parse_pair("gl,rt,flat").is_err());
    }
}
