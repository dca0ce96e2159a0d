//! What a tile carries besides its pixels (the EXR attribute `whitted.tile`, a JSON
//! document), and the scene hash that tells whether two tiles belong to one image. See
//! `docs/tiles.md`.

use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;
use whitted_render::RenderOptions;
use whitted_scene::{Scene, Shape};
use whitted_shade::RayStats;

/// The `format` of a tile's document.
pub const FORMAT: &str = "whitted-tile/1";

/// A tile's document.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct TileMeta {
    /// [`FORMAT`].
    pub format: String,
    /// whitted's version.
    pub version: String,
    /// [`scene_hash`], hex.
    pub scene_hash: String,
    /// The full image's size.
    pub full: [u32; 2],
    /// The window: x0, y0, x1, y1, half-open.
    pub window: [u32; 4],
    /// `[index, count]` of a `--tile` render, `None` for a `--crop` or a whole frame.
    pub tile: Option<[u32; 2]>,
    /// The frame of an animation or of `--frames` (`None`: a still).
    #[serde(default)]
    pub frame: Option<u32>,
    /// How 8-bit outputs encode colours (`linear` or `srgb`): merge writes them so.
    pub encoding: String,
    /// The background colour (what `--alpha` un-premultiplies).
    pub background: [f32; 3],
    /// The AOVs the EXR carries (`depth`, `normal`).
    pub aovs: Vec<String>,
    /// Whether the EXR carries coverage (`--alpha`) as channel `A`.
    pub alpha: bool,
    /// The rays this tile traced (with its own setup's, as `render --stats-json` counts).
    pub rays: Rays,
    /// Seconds spent rendering the window.
    pub render_s: f64,
}

impl TileMeta {
    /// This document without its ray counts and time: what a whole frame carries, the same
    /// in every run that renders it (so two renders of a frame are the same bytes).
    pub fn identity(&self) -> TileMeta {
        TileMeta {
            rays: Rays::default(),
            render_s: 0.0,
            ..self.clone()
        }
    }

    /// Whether `other` describes the same render: everything but its ray counts and time.
    pub fn same_render(&self, other: &TileMeta) -> bool {
        let key = |m: &TileMeta| {
            (
                m.format.clone(),
                m.version.clone(),
                m.scene_hash.clone(),
                m.full,
                m.window,
                m.tile,
                m.frame,
                m.encoding.clone(),
                m.background.map(f32::to_bits),
                m.aovs.clone(),
                m.alpha,
            )
        };
        key(self) == key(other)
    }
}

/// [`scene_hash`] of an animation's prepared scene, `base`, made the hash of its frame
/// `frame`: a frame's pose is a function of the prepared scene and the frame number alone,
/// so the pair names its pixels.
pub fn frame_hash(base: &str, frame: u32) -> String {
    let mut h = Sha256::new();
    h.update(b"whitted frame hash 1\0");
    h.update(base.as_bytes());
    h.update(&frame.to_le_bytes());
    hex(&h.finish())
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().fold(String::new(), |mut s, b| {
        let _ = write!(s, "{b:02x}");
        s
    })
}

/// Ray counts, as `--stats-json` names them.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq, Eq)]
pub struct Rays {
    pub eye: u64,
    pub eye_hits: u64,
    pub shadow: u64,
    pub reflection: u64,
    pub refraction: u64,
    pub adaptive_saved: u64,
    pub budget_cut: u64,
    pub total: u64,
}

impl From<&RayStats> for Rays {
    fn from(s: &RayStats) -> Self {
        Rays {
            eye: s.eye,
            eye_hits: s.eye_hits,
            shadow: s.shadow,
            reflection: s.reflection,
            refraction: s.refraction,
            adaptive_saved: s.adaptive_saved,
            budget_cut: s.budget_cut,
            total: s.total(),
        }
    }
}

impl Rays {
    /// Adds `other`'s counts to these (saturating: a forged tile cannot overflow them).
    pub fn add(&mut self, o: &Rays) {
        for (a, b) in [
            (&mut self.eye, o.eye),
            (&mut self.eye_hits, o.eye_hits),
            (&mut self.shadow, o.shadow),
            (&mut self.reflection, o.reflection),
            (&mut self.refraction, o.refraction),
            (&mut self.adaptive_saved, o.adaptive_saved),
            (&mut self.budget_cut, o.budget_cut),
            (&mut self.total, o.total),
        ] {
            *a = a.saturating_add(b);
        }
    }
}

/// The hash of everything that decides a tile's pixels, as lower-case hex SHA-256: the scene
/// file's bytes (`None`: the embedded default scene) and the scene as it is rendered, after
/// every override and with every file it loaded (camera, image settings, lighting, lights,
/// anchor, materials, geometry, texels; not the files' paths, so one scene at two paths is
/// one scene), and the sampling (samples, the SPD's corners, the adaptive threshold and
/// levels). Tiles of one image have one hash; a tile of another scene, size, view or
/// sampling has another.
pub fn scene_hash(file: Option<&[u8]>, scene: &Scene, options: &RenderOptions) -> String {
    let mut h = Sha256::new();
    h.update(b"whitted scene hash 1\0");
    match file {
        Some(bytes) => {
            h.update(&(bytes.len() as u64).to_le_bytes());
            h.update(bytes);
        }
        None => h.update(b"default scene\0"),
    }
    {
        let mut w = DebugSink(&mut h);
        let _ = write!(
            w,
            "{:?}{:?}{:?}{:?}{:?}{:?}{:?}{:?}",
            scene.animation,
            scene.camera,
            scene.image,
            scene.lighting,
            scene.lights,
            scene.origin,
            scene.headlight,
            scene.materials
        );
        // A mesh shared by many instances is hashed once, then named by its first index.
        let mut shared: Vec<*const whitted_scene::Mesh> = Vec::new();
        for object in &scene.objects {
            match &object.shape {
                Shape::Instance(i) => {
                    let ptr = Arc::as_ptr(&i.mesh);
                    match shared.iter().position(|&p| p == ptr) {
                        Some(k) => {
                            let _ = write!(w, "instance of {k}");
                        }
                        None => {
                            shared.push(ptr);
                            let _ = write!(w, "instance {:?}", i.mesh);
                        }
                    }
                    let _ = write!(w, "{:?}{:?}", i.to_scene, object.material);
                }
                _ => {
                    let _ = write!(w, "{object:?}");
                }
            }
        }
        let _ = write!(
            w,
            "samples {} corners {} adaptive {:?} levels {}",
            options.samples,
            options.corners,
            options.adaptive.map(f32::to_bits),
            whitted_render::adaptive::DEFAULT_LEVELS
        );
    }
    for t in &scene.textures {
        h.update(&[u8::from(t.srgb), u8::from(t.has_alpha)]);
        for level in &t.levels {
            h.update(&level.width.to_le_bytes());
            h.update(&level.height.to_le_bytes());
            for texel in &level.texels {
                for v in texel {
                    h.update(&v.to_le_bytes());
                }
            }
        }
    }
    hex(&h.finish())
}

/// The bytes of the scene file, for [`scene_hash`] (read again: the loader does not keep them).
pub fn scene_bytes(path: &Path) -> Result<Vec<u8>, whitted_scene::input::InputError> {
    whitted_scene::input::read_input(path)
}

/// `fmt::Write` into the hash, so `Debug` output is hashed without being kept.
struct DebugSink<'a>(&'a mut Sha256);

impl std::fmt::Write for DebugSink<'_> {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        self.0.update(s.as_bytes());
        Ok(())
    }
}

/// SHA-256 (FIPS 180-4), streaming.
struct Sha256 {
    state: [u32; 8],
    block: [u8; 64],
    filled: usize,
    length: u64,
}

const K: [u32; 64] = [
    0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5,
    0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174,
    0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da,
    0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967,
    0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85,
    0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070,
    0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
    0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7, 0xc67178f2,
];

impl Sha256 {
    fn new() -> Self {
        Sha256 {
            state: [
                0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a, 0x510e527f, 0x9b05688c, 0x1f83d9ab,
                0x5be0cd19,
            ],
            block: [0; 64],
            filled: 0,
            length: 0,
        }
    }

    fn update(&mut self, mut data: &[u8]) {
        self.length = self.length.wrapping_add(data.len() as u64);
        while !data.is_empty() {
            let n = (64 - self.filled).min(data.len());
            self.block[self.filled..self.filled + n].copy_from_slice(&data[..n]);
            self.filled += n;
            data = &data[n..];
            if self.filled == 64 {
                self.compress();
                self.filled = 0;
            }
        }
    }

    fn compress(&mut self) {
        let mut w = [0u32; 64];
        for (i, c) in self.block.chunks_exact(4).enumerate() {
            w[i] = u32::from_be_bytes([c[0], c[1], c[2], c[3]]);
        }
        for i in 16..64 {
            let s0 = w[i - 15].rotate_right(7) ^ w[i - 15].rotate_right(18) ^ (w[i - 15] >> 3);
            let s1 = w[i - 2].rotate_right(17) ^ w[i - 2].rotate_right(19) ^ (w[i - 2] >> 10);
            w[i] = w[i - 16]
                .wrapping_add(s0)
                .wrapping_add(w[i - 7])
                .wrapping_add(s1);
        }
        let [mut a, mut b, mut c, mut d, mut e, mut f, mut g, mut h] = self.state;
        for i in 0..64 {
            let s1 = e.rotate_right(6) ^ e.rotate_right(11) ^ e.rotate_right(25);
            let ch = (e & f) ^ (!e & g);
            let t1 = h
                .wrapping_add(s1)
                .wrapping_add(ch)
                .wrapping_add(K[i])
                .wrapping_add(w[i]);
            let s0 = a.rotate_right(2) ^ a.rotate_right(13) ^ a.rotate_right(22);
            let maj = (a & b) ^ (a & c) ^ (b & c);
            let t2 = s0.wrapping_add(maj);
            (h, g, f, e, d, c, b, a) = (g, f, e, d.wrapping_add(t1), c, b, a, t1.wrapping_add(t2));
        }
        for (s, v) in self.state.iter_mut().zip([a, b, c, d, e, f, g, h]) {
            *s = s.wrapping_add(v);
        }
    }

    fn finish(mut self) -> [u8; 32] {
        let bits = self.length.wrapping_mul(8);
        self.update(&[0x80]);
        while self.filled != 56 {
            self.update(&[0]);
        }
        self.update(&bits.to_be_bytes());
        let mut out = [0u8; 32];
        for (o, s) in out.chunks_exact_mut(4).zip(self.state) {
            o.copy_from_slice(&s.to_be_bytes());
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hex(data: &[u8]) -> String {
        let mut h = Sha256::new();
        h.update(data);
        h.finish().iter().map(|b| format!("{b:02x}")).collect()
    }

    #[test]
    fn sha256_matches_the_fips_vectors() {
        assert_eq!(
            hex(b""),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
        );
        assert_eq!(
            hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        assert_eq!(
            hex(b"abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1"
        );
        assert_eq!(
            hex(&[b'a'; 1000]),
            "41edece42d63e8d9bf515a9ba6932e1c20cbc9f5a5d134645adb5db1b9737ea3"
        );
    }
}
