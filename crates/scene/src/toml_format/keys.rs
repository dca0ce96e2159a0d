//! The TOML format's animation: `[animation]` and the `keys` of the camera, the objects and
//! the lights, read into [`crate::animation`]'s tracks (the syntax is in the parent module's
//! documentation). Every key is checked as it is read, so its errors name its line.

use glam::DVec3;
use serde::Deserialize as DeriveDeserialize;

use super::{Doc, KeyPath, Nums, RawCamera, RawLight, RawObject};
use crate::animation::DEFAULT_FPS;
use crate::animation::{CameraTracks, Interpolation, Key, LightTrack, Track, MAX_FRAME};
use crate::error::SceneError;

/// `[animation]`.
#[derive(DeriveDeserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawAnimation {
    frames: Option<Vec<i64>>,
    fps: Option<f64>,
}

/// One `[[camera.keys]]`.
#[derive(DeriveDeserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCameraKey {
    frame: Option<f64>,
    time: Option<f64>,
    pub(super) eye: Option<Nums>,
    look_at: Option<Nums>,
    up: Option<Nums>,
    fov_y: Option<f64>,
}

/// One `[[objects.keys]]`.
#[derive(DeriveDeserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawObjectKey {
    frame: Option<f64>,
    time: Option<f64>,
    translate: Option<Nums>,
    rotate: Option<Nums>,
    scale: Option<Nums>,
}

/// One `[[lights.keys]]`.
#[derive(DeriveDeserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawLightKey {
    frame: Option<f64>,
    time: Option<f64>,
    position: Option<Nums>,
}

/// What `[animation]` says: the frame rate, and the range if it gives one.
pub(super) struct Timing {
    pub(super) fps: f64,
    pub(super) frames: Option<(u32, u32)>,
}

/// An object's tracks, read before any object is loaded: the default range needs every key,
/// and an object is placed at the range's first frame.
pub(super) struct ObjectKeys {
    pub(super) translate: Option<Track<DVec3>>,
    pub(super) rotate: Option<Track<DVec3>>,
    pub(super) scale: Option<Track<DVec3>>,
}

/// `Some` track of `keys`, unless there are none.
fn track<T>(keys: Vec<Key<T>>, interpolation: Interpolation) -> Option<Track<T>> {
    (!keys.is_empty()).then_some(Track {
        keys,
        interpolation,
    })
}

/// The frames from the first key (rounded down) to the last (rounded up) over `spans`, or
/// frame 0 alone without keys.
pub(super) fn default_range(spans: impl Iterator<Item = (f64, f64)>) -> (u32, u32) {
    let (lo, hi) = spans.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (a, b)| {
        (lo.min(a), hi.max(b))
    });
    if lo > hi {
        return (0, 0);
    }
    // Keys are checked to lie in 0..=MAX_FRAME, so both fit a u32.
    (lo.floor() as u32, hi.ceil() as u32)
}

impl Doc<'_> {
    /// `[animation]`: `frames = [first, last]` (inclusive) and `fps`.
    pub(super) fn timing(
        &self,
        a: Option<&RawAnimation>,
        path: &KeyPath,
    ) -> Result<Timing, SceneError> {
        let Some(a) = a else {
            return Ok(Timing {
                fps: DEFAULT_FPS,
                frames: None,
            });
        };
        let fps = match a.fps {
            None => DEFAULT_FPS,
            Some(fps) if fps.is_finite() && fps > 0.0 => fps,
            Some(fps) => {
                return Err(self.err(
                    &path.key("fps"),
                    format!("must be a finite number > 0, got {fps}"),
                ))
            }
        };
        let frames = match a.frames.as_deref() {
            None => None,
            Some(&[first, last]) => {
                let max = i64::from(MAX_FRAME);
                if !(0 <= first && first <= last && last <= max) {
                    return Err(self.err(
                        &path.key("frames"),
                        format!(
                            "[first, last] must have 0 <= first <= last <= {MAX_FRAME}, got [{first}, {last}]"
                        ),
                    ));
                }
                Some((first as u32, last as u32))
            }
            Some(other) => {
                return Err(self.err(
                    &path.key("frames"),
                    format!(
                        "expected [first, last], two whole frame numbers, got {} numbers",
                        other.len()
                    ),
                ))
            }
        };
        Ok(Timing { fps, frames })
    }

    /// A key's frame: its `frame`, or its `time` (seconds) times `fps`; exactly one of them,
    /// finite, in 0..=MAX_FRAME and after the owner's previous key (`previous`, updated).
    fn key_frame(
        &self,
        frame: Option<f64>,
        time: Option<f64>,
        path: &KeyPath,
        fps: f64,
        previous: &mut Option<f64>,
    ) -> Result<f64, SceneError> {
        let (value, key) = match (frame, time) {
            (Some(_), Some(_)) => {
                return Err(self.err(path, "a key takes frame or time (seconds), not both"))
            }
            (None, None) => return Err(self.err(path, "a key needs frame = N or time = seconds")),
            (Some(f), None) => (f, "frame"),
            (None, Some(t)) => {
                if !(t.is_finite() && t >= 0.0) {
                    return Err(self.err(
                        &path.key("time"),
                        format!("must be a finite number >= 0, got {t}"),
                    ));
                }
                (t * fps, "time")
            }
        };
        let at = path.key(key);
        if !value.is_finite() {
            return Err(self.err(&at, format!("must be a finite number, got {value}")));
        }
        if value < 0.0 {
            return Err(self.err(&at, format!("frames start at 0, got {value}")));
        }
        if value > f64::from(MAX_FRAME) {
            return Err(self.err(
                &at,
                format!("frame {value} is past the last frame allowed, {MAX_FRAME}"),
            ));
        }
        if let Some(p) = *previous {
            if value <= p {
                return Err(self.err(
                    &at,
                    format!("keys must have strictly increasing frames: frame {value} follows frame {p}"),
                ));
            }
        }
        *previous = Some(value);
        Ok(value)
    }

    fn interpolation(
        &self,
        x: Option<&String>,
        path: &KeyPath,
    ) -> Result<Interpolation, SceneError> {
        self.choice(
            x,
            &path.key("interpolation"),
            Interpolation::default(),
            &Interpolation::ALL.map(|i| (i.name(), i)),
        )
    }

    /// Three numbers in f64 (checked as f32: finite, in range).
    fn triple(&self, n: &Nums, path: &KeyPath) -> Result<DVec3, SceneError> {
        self.point(Some(n), path, DVec3::ZERO)
    }

    /// The camera's tracks from `[[camera.keys]]`.
    pub(super) fn camera_tracks(
        &self,
        c: &RawCamera,
        path: &KeyPath,
        fps: f64,
    ) -> Result<CameraTracks, SceneError> {
        let interpolation = self.interpolation(c.interpolation.as_ref(), path)?;
        let (mut eye, mut look_at, mut up, mut fov_y) = (vec![], vec![], vec![], vec![]);
        let mut previous = None;
        for (i, k) in c.keys.iter().enumerate() {
            let kp = path.key("keys").index(i);
            let frame = self.key_frame(k.frame, k.time, &kp, fps, &mut previous)?;
            if k.eye.is_none() && k.look_at.is_none() && k.up.is_none() && k.fov_y.is_none() {
                return Err(self.err(&kp, "a camera key names none of eye, look_at, up, fov_y"));
            }
            if let Some(n) = &k.eye {
                let value = self.triple(n, &kp.key("eye"))?;
                eye.push(Key { frame, value });
            }
            if let Some(n) = &k.look_at {
                let value = self.triple(n, &kp.key("look_at"))?;
                look_at.push(Key { frame, value });
            }
            if let Some(n) = &k.up {
                let value = self.triple(n, &kp.key("up"))?;
                if value == DVec3::ZERO {
                    return Err(self.err(&kp.key("up"), "must not be zero"));
                }
                up.push(Key { frame, value });
            }
            if let Some(x) = k.fov_y {
                let key = kp.key("fov_y");
                let value = f64::from(self.number(x, &key)?);
                if !(value > 0.0 && value < 180.0) {
                    return Err(self.err(&key, format!("must be in (0, 180) degrees, got {value}")));
                }
                fov_y.push(Key { frame, value: x });
            }
        }
        Ok(CameraTracks {
            eye: track(eye, interpolation),
            look_at: track(look_at, interpolation),
            up: track(up, interpolation),
            fov_y: track(fov_y, interpolation),
            orbit: None,
        })
    }

    /// An object's tracks from `[[objects.keys]]`, `None` without keys. A sphere's scale keys
    /// must be uniform, as its static scale.
    pub(super) fn object_keys(
        &self,
        o: &RawObject,
        path: &KeyPath,
        fps: f64,
    ) -> Result<Option<ObjectKeys>, SceneError> {
        if o.keys.is_empty() {
            return Ok(None);
        }
        let interpolation = self.interpolation(o.interpolation.as_ref(), path)?;
        let sphere = o.sphere.is_some() && o.mesh.is_none();
        let (mut translate, mut rotate, mut scale) = (vec![], vec![], vec![]);
        let mut previous = None;
        for (i, k) in o.keys.iter().enumerate() {
            let kp = path.key("keys").index(i);
            let frame = self.key_frame(k.frame, k.time, &kp, fps, &mut previous)?;
            if k.translate.is_none() && k.rotate.is_none() && k.scale.is_none() {
                return Err(self.err(&kp, "an object key names none of translate, rotate, scale"));
            }
            if let Some(n) = &k.translate {
                let value = self.triple(n, &kp.key("translate"))?;
                translate.push(Key { frame, value });
            }
            if let Some(n) = &k.rotate {
                let value = self.triple(n, &kp.key("rotate"))?;
                rotate.push(Key { frame, value });
            }
            if let Some(n) = &k.scale {
                let key = kp.key("scale");
                let value = if n.scalar {
                    self.numbers(n, &key)?;
                    DVec3::splat(n.values[0])
                } else {
                    self.triple(n, &key)?
                };
                if value.x == 0.0 || value.y == 0.0 || value.z == 0.0 {
                    return Err(
                        self.err(&key, format!("must be non-zero on every axis, got {value}"))
                    );
                }
                if sphere && !(value.x == value.y && value.y == value.z) {
                    return Err(self.err(
                        &key,
                        format!("a sphere takes only a uniform scale, got {value}"),
                    ));
                }
                scale.push(Key { frame, value });
            }
        }
        Ok(Some(ObjectKeys {
            translate: track(translate, interpolation),
            rotate: track(rotate, interpolation),
            scale: track(scale, interpolation),
        }))
    }

    /// Light `index`'s position track from `[[lights.keys]]`, `None` without keys; only a
    /// positional light (`directional` false) moves.
    pub(super) fn light_track(
        &self,
        l: &RawLight,
        path: &KeyPath,
        fps: f64,
        index: usize,
        directional: bool,
    ) -> Result<Option<LightTrack>, SceneError> {
        if l.keys.is_empty() {
            return Ok(None);
        }
        if directional {
            return Err(self.err(
                &path.key("keys").index(0),
                "only a positional light moves: give the light position = [x, y, z, 1] (a directional light, w = 0, has no place)",
            ));
        }
        let interpolation = self.interpolation(l.interpolation.as_ref(), path)?;
        let mut keys = Vec::with_capacity(l.keys.len());
        let mut previous = None;
        for (i, k) in l.keys.iter().enumerate() {
            let kp = path.key("keys").index(i);
            let frame = self.key_frame(k.frame, k.time, &kp, fps, &mut previous)?;
            let Some(n) = &k.position else {
                return Err(self.err(&kp, "a light key needs position = [x, y, z]"));
            };
            let value = self.triple(n, &kp.key("position"))?;
            keys.push(Key { frame, value });
        }
        Ok(track(keys, interpolation).map(|position| LightTrack {
            light: index,
            position,
        }))
    }
}
