//! Texture lookups as OpenGL's fixed-function pipeline filters them (OpenGL 2.1, section
//! 3.8.8), and the ray differentials (Igehy, "Tracing Ray Differentials", SIGGRAPH 1999) that
//! give a lookup its footprint.
//!
//! Texel centres sit at half-integers: a coordinate `s` covers texel `floor(s * w)` under
//! GL_NEAREST, and GL_LINEAR blends the four texels around `s * w - 1/2`. The mipmap level is
//! `lambda = log2(rho)`, `rho` the longer of the footprint's two texel-space derivatives (the
//! spec's equation 3.20 with its allowed maximum of the two lengths); at or below 0 the
//! texture is magnified and level 0 is filtered bilinearly.

use glam::{Vec2, Vec3, Vec4};
use whitted_scene::{Filter, Texture, TextureLevel, TextureMap, Wrap};

/// How texture coordinates change from one pixel to the next, in x and in y.
pub type UvFootprint = [Vec2; 2];

/// The texel `map` reads at texture coordinate `uv`, with `footprint` (the coordinate's
/// change per pixel in x and y) choosing the mipmap level; without one, level 0.
pub fn sample(
    texture: &Texture,
    map: &TextureMap,
    uv: Vec2,
    footprint: Option<UvFootprint>,
) -> Vec4 {
    let st = finite_or_zero(uv * map.scale + map.offset);
    let base = &texture.levels[0];
    match map.filter {
        Filter::Nearest => nearest(base, st, map.wrap),
        Filter::Linear => bilinear(base, st, map.wrap),
        Filter::Mipmap => {
            let Some([dx, dy]) = footprint else {
                return bilinear(base, st, map.wrap);
            };
            let size = Vec2::new(base.width as f32, base.height as f32);
            let rho = (dx * map.scale * size)
                .length()
                .max((dy * map.scale * size).length());
            let lambda = rho.log2();
            // NaN lands here too (a zero footprint gives -inf, which is magnification).
            if lambda.is_nan() || lambda <= 0.0 {
                return bilinear(base, st, map.wrap);
            }
            let last = texture.levels.len() - 1;
            let level = lambda.floor();
            if level >= last as f32 {
                return bilinear(&texture.levels[last], st, map.wrap);
            }
            let d1 = level as usize;
            let f = lambda - level;
            let a = bilinear(&texture.levels[d1], st, map.wrap);
            let b = bilinear(&texture.levels[d1 + 1], st, map.wrap);
            a + (b - a) * f
        }
    }
}

/// Coordinates beyond f32's range (a huge `-s`) read as 0 rather than poison the image.
fn finite_or_zero(st: Vec2) -> Vec2 {
    Vec2::new(
        if st.x.is_finite() { st.x } else { 0.0 },
        if st.y.is_finite() { st.y } else { 0.0 },
    )
}

/// A texel index wrapped into `0..size`.
#[inline]
fn wrap_index(i: i64, size: u32, wrap: Wrap) -> u32 {
    match wrap {
        Wrap::Repeat => i.rem_euclid(i64::from(size)) as u32,
        Wrap::ClampToEdge => i.clamp(0, i64::from(size) - 1) as u32,
    }
}

/// GL_NEAREST.
fn nearest(level: &TextureLevel, st: Vec2, wrap: Wrap) -> Vec4 {
    let u = st.x * level.width as f32;
    let v = st.y * level.height as f32;
    let i = wrap_index(u.floor() as i64, level.width, wrap);
    let j = wrap_index(v.floor() as i64, level.height, wrap);
    level.texel(i, j)
}

/// GL_LINEAR.
fn bilinear(level: &TextureLevel, st: Vec2, wrap: Wrap) -> Vec4 {
    let u = st.x * level.width as f32 - 0.5;
    let v = st.y * level.height as f32 - 0.5;
    let (fu, fv) = (u.floor(), v.floor());
    let (a, b) = (u - fu, v - fv);
    let (i0, j0) = (fu as i64, fv as i64);
    let i = [i0, i0 + 1].map(|i| wrap_index(i, level.width, wrap));
    let j = [j0, j0 + 1].map(|j| wrap_index(j, level.height, wrap));
    let bottom = level.texel(i[0], j[0]) * (1.0 - a) + level.texel(i[1], j[0]) * a;
    let top = level.texel(i[0], j[1]) * (1.0 - a) + level.texel(i[1], j[1]) * a;
    bottom * (1.0 - b) + top * b
}

/// A ray's differentials: how its origin and direction change from one pixel to the next, in
/// x and in y (Igehy 1999). Eye rays start with a zero origin change; mirrors and glass
/// transfer, reflect and refract them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Differential {
    /// d(origin)/dx and d(origin)/dy.
    pub origin: [Vec3; 2],
    /// d(direction)/dx and d(direction)/dy, for the direction as the ray holds it (not
    /// necessarily unit).
    pub dir: [Vec3; 2],
}

impl Differential {
    /// Transfers the differentials to the hit at `t` along `dir` on the plane with normal
    /// `normal` (Igehy's equation 10): how the hit point moves per pixel.
    pub fn transfer(&self, dir: Vec3, t: f32, normal: Vec3) -> [Vec3; 2] {
        let along = dir.dot(normal);
        [0, 1].map(|k| {
            let moved = self.origin[k] + t * self.dir[k];
            let dt = if along != 0.0 {
                -moved.dot(normal) / along
            } else {
                0.0
            };
            finite_or_zero3(moved + dt * dir)
        })
    }

    /// The differentials of the mirror ray `d - 2 (d.n) n` leaving a hit that moves by `dp` per
    /// pixel, for the ray's direction `dir` (unit or not), `n` the unit normal the mirror
    /// takes and `dn` its change per pixel (Igehy's equation 14).
    pub fn reflected(&self, dp: [Vec3; 2], dir: Vec3, n: Vec3, dn: [Vec3; 2]) -> Differential {
        let d = dir.normalize_or_zero();
        let dd = self.unit_dir(dir);
        let dir = [0, 1].map(|k| {
            let d_dot_n = dd[k].dot(n) + d.dot(dn[k]);
            finite_or_zero3(dd[k] - 2.0 * (d.dot(n) * dn[k] + d_dot_n * n))
        });
        Differential { origin: dp, dir }
    }

    /// The differentials of the refracted ray `eta d - mu n` (`n` the unit normal on the
    /// incident side, `eta` = n1 / n2), for a hit moving by `dp` whose normal changes by `dn`
    /// (Igehy's equations 15-17). `t` is the refracted unit direction.
    pub fn refracted(
        &self,
        dp: [Vec3; 2],
        dir: Vec3,
        n: Vec3,
        dn: [Vec3; 2],
        eta: f32,
        t: Vec3,
    ) -> Differential {
        let d = dir.normalize_or_zero();
        let dd = self.unit_dir(dir);
        let d_n = d.dot(n);
        let t_n = t.dot(n);
        let mu = eta * d_n - t_n;
        let dir = [0, 1].map(|k| {
            let d_d_n = dd[k].dot(n) + d.dot(dn[k]);
            let d_mu = if t_n != 0.0 {
                (eta - eta * eta * d_n / t_n) * d_d_n
            } else {
                0.0
            };
            finite_or_zero3(eta * dd[k] - (d_mu * n + mu * dn[k]))
        });
        Differential { origin: dp, dir }
    }

    /// The change of `dir / |dir|` per pixel.
    fn unit_dir(&self, dir: Vec3) -> [Vec3; 2] {
        let len2 = dir.length_squared();
        let len = len2.sqrt();
        if len.is_nan() || len <= 0.0 {
            return [Vec3::ZERO; 2];
        }
        self.dir
            .map(|dd| finite_or_zero3((dd * len2 - dir * dir.dot(dd)) / (len2 * len)))
    }
}

/// A change that overflowed (a grazing hit) is taken as none, never passed on as NaN.
fn finite_or_zero3(v: Vec3) -> Vec3 {
    if v.is_finite() {
        v
    } else {
        Vec3::ZERO
    }
}

/// How the barycentrics `(b1, b2)` of a point on the triangle `p` change when the point
/// moves by `dp` in the triangle's plane: `b1 = ((q - p0) x e2) . N / N.N`,
/// `b2 = (e1 x (q - p0)) . N / N.N` with `N = e1 x e2`.
pub fn barycentric_change(p: [Vec3; 3], dp: Vec3) -> [f32; 2] {
    let e1 = p[1] - p[0];
    let e2 = p[2] - p[0];
    let n = e1.cross(e2);
    let nn = n.length_squared();
    if nn.is_nan() || nn <= 0.0 {
        return [0.0; 2];
    }
    let b1 = dp.cross(e2).dot(n) / nn;
    let b2 = e1.cross(dp).dot(n) / nn;
    if b1.is_finite() && b2.is_finite() {
        [b1, b2]
    } else {
        [0.0; 2]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;
    use whitted_scene::TextureId;

    /// A w x h texture whose texel (i, j) holds i in red and j in green (in 1/65535 steps).
    fn ramp(w: u32, h: u32) -> Texture {
        let texels = (0..h)
            .flat_map(|j| (0..w).map(move |i| [i as u16, j as u16, 0, 65535]))
            .collect();
        Texture::from_texels(PathBuf::from("ramp"), false, w, h, texels)
    }

    fn map(filter: Filter, wrap: Wrap) -> TextureMap {
        TextureMap {
            filter,
            wrap,
            ..TextureMap::new(TextureId(0))
        }
    }

    /// The texel indices a lookup read, from the ramp's red and green.
    fn read(t: &Texture, m: &TextureMap, uv: Vec2) -> Vec2 {
        let c = sample(t, m, uv, None);
        Vec2::new(c.x, c.y) * 65535.0
    }

    #[test]
    fn nearest_takes_the_texel_under_the_point_and_wraps() {
        let t = ramp(4, 2);
        let m = map(Filter::Nearest, Wrap::Repeat);
        assert_eq!(read(&t, &m, Vec2::new(0.3, 0.6)), Vec2::new(1.0, 1.0));
        assert_eq!(read(&t, &m, Vec2::new(-0.1, 1.2)), Vec2::new(3.0, 0.0));
        let c = map(Filter::Nearest, Wrap::ClampToEdge);
        assert_eq!(read(&t, &c, Vec2::new(-0.1, 1.2)), Vec2::new(0.0, 1.0));
    }

    #[test]
    fn linear_blends_around_texel_centres() {
        let t = ramp(4, 2);
        let m = map(Filter::Linear, Wrap::ClampToEdge);
        // s = 0.25 is u = 1 - 1/2 past texel 0's centre: halfway between texels 0 and 1.
        let got = read(&t, &m, Vec2::new(0.25, 0.25));
        assert!((got - Vec2::new(0.5, 0.0)).length() < 1e-3, "{got}");
        // At a texel centre, that texel exactly.
        let got = read(&t, &m, Vec2::new(2.5 / 4.0, 0.75));
        assert!((got - Vec2::new(2.0, 1.0)).length() < 1e-3, "{got}");
    }

    #[test]
    fn the_mip_level_follows_the_footprint() {
        // A 64 x 64 texture of 1 whose level 1 and below we can tell apart: level 0 holds
        // 1 everywhere, so any blend with the mean level gives the level's weight.
        let texels = vec![[65535, 0, 0, 65535]; 64 * 64];
        let mut t = Texture::from_texels(PathBuf::from("t"), false, 64, 64, texels);
        for level in &mut t.levels[1..] {
            level.texels.iter_mut().for_each(|x| x[0] = 0);
        }
        let m = map(Filter::Mipmap, Wrap::Repeat);
        let red = |rho_texels: f32| {
            let d = rho_texels / 64.0;
            sample(
                &t,
                &m,
                Vec2::splat(0.5),
                Some([Vec2::new(d, 0.0), Vec2::ZERO]),
            )
            .x
        };
        assert_eq!(red(0.5), 1.0, "magnified: level 0");
        assert_eq!(red(1.0), 1.0, "lambda 0: level 0");
        assert!(
            (red(2f32.sqrt()) - 0.5).abs() < 1e-5,
            "lambda 1/2: halfway to level 1"
        );
        assert_eq!(red(2.0), 0.0, "lambda 1: level 1");
    }

    #[test]
    fn eye_ray_differentials_give_the_screen_space_derivative_on_a_plane() {
        // A ray along -z from the origin to the plane z = -2; a pixel step turns the
        // direction by (0.01, 0, 0): the hit moves by 2 * 0.01 in x.
        let d = Differential {
            origin: [Vec3::ZERO; 2],
            dir: [Vec3::new(0.01, 0.0, 0.0), Vec3::new(0.0, 0.01, 0.0)],
        };
        let dp = d.transfer(Vec3::NEG_Z, 2.0, Vec3::Z);
        assert!((dp[0] - Vec3::new(0.02, 0.0, 0.0)).length() < 1e-7);
        assert!((dp[1] - Vec3::new(0.0, 0.02, 0.0)).length() < 1e-7);
        // A plane tilted 60 degrees about y stretches the x step by 1 / cos 60 = 2 in the
        // plane (to first order at the centre).
        let n = Vec3::new(60f32.to_radians().sin(), 0.0, 60f32.to_radians().cos());
        let dp = d.transfer(Vec3::NEG_Z, 2.0, n);
        assert!((dp[0].length() - 0.04).abs() < 1e-6, "{}", dp[0]);
    }

    #[test]
    fn a_flat_mirror_keeps_the_spread_and_refraction_scales_it() {
        // Reflected by a flat mirror, a pencil keeps its angular spread (mirrored).
        let d = Differential {
            origin: [Vec3::ZERO; 2],
            dir: [Vec3::new(0.01, 0.0, 0.0), Vec3::new(0.0, 0.01, 0.0)],
        };
        let r = d.reflected([Vec3::ZERO; 2], Vec3::NEG_Z, Vec3::Z, [Vec3::ZERO; 2]);
        assert!(
            (r.dir[0] - Vec3::new(0.01, 0.0, 0.0)).length() < 1e-7,
            "{}",
            r.dir[0]
        );
        // Head-on into glass of ior 1.5, a small angle a becomes a / 1.5 (Snell's law to
        // first order): the direction change scales by eta.
        let eta = 1.0 / 1.5;
        let t = d.refracted(
            [Vec3::ZERO; 2],
            Vec3::NEG_Z,
            Vec3::Z,
            [Vec3::ZERO; 2],
            eta,
            Vec3::NEG_Z,
        );
        assert!(
            (t.dir[0] - Vec3::new(0.01 * eta, 0.0, 0.0)).length() < 1e-7,
            "{}",
            t.dir[0]
        );
    }

    #[test]
    fn barycentric_change_inverts_the_triangle_map() {
        let p = [
            Vec3::ZERO,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 4.0, 0.0),
        ];
        assert_eq!(barycentric_change(p, Vec3::new(1.0, 0.0, 0.0)), [0.5, 0.0]);
        assert_eq!(barycentric_change(p, Vec3::new(0.0, 1.0, 0.0)), [0.0, 0.25]);
    }
}
