//! Where a pixel's samples fall.
//!
//! Positions are offsets in `[0, 1)^2` from the pixel's top-left corner (x right, y down):
//!
//! * `N = 1`: the pixel centre `(0.5, 0.5)`;
//! * `N = k * k`: the stratified regular grid `((i + 0.5) / k, (j + 0.5) / k)`, row by row
//!   (`j` outer, `i` inner), so the first sample is the top-left cell's centre;
//! * any other `N`: the first `N` points of the R2 sequence (Roberts 2018), the rank-1
//!   lattice of the plastic number `g = 1.3247179572447460`: point `n` is
//!   `(frac(0.5 + n / g), frac(0.5 + n / g^2))`. Point 0 is the centre. Values are computed in
//!   `f64`; one that rounds up to 1.0 as an `f32` is pulled down to the largest `f32` below 1.
//!
//! The pattern is deterministic and the same for every pixel.

use glam::Vec2;

/// The plastic number, the real root of `x^3 = x + 1`.
const PLASTIC: f64 = 1.324_717_957_244_746;

/// The `n` sample offsets of a pixel, in order (empty for `n = 0`).
pub fn pixel_offsets(n: u32) -> Vec<Vec2> {
    let mut out = Vec::with_capacity(n as usize);
    let k = (f64::from(n).sqrt().round()) as u32;
    if k * k == n {
        let kf = f64::from(k);
        for j in 0..k {
            for i in 0..k {
                out.push(to_unit(
                    (f64::from(i) + 0.5) / kf,
                    (f64::from(j) + 0.5) / kf,
                ));
            }
        }
    } else {
        let a1 = 1.0 / PLASTIC;
        let a2 = 1.0 / (PLASTIC * PLASTIC);
        for i in 0..n {
            let i = f64::from(i);
            out.push(to_unit((0.5 + a1 * i).fract(), (0.5 + a2 * i).fract()));
        }
    }
    out
}

/// `(x, y)` in [0, 1) as `f32`, keeping values that round up to 1 below it.
fn to_unit(x: f64, y: f64) -> Vec2 {
    const BELOW_ONE: f32 = 1.0 - f32::EPSILON / 2.0;
    Vec2::new((x as f32).min(BELOW_ONE), (y as f32).min(BELOW_ONE))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_sample_is_the_centre() {
        assert_eq!(pixel_offsets(1), vec![Vec2::new(0.5, 0.5)]);
    }

    #[test]
    fn four_samples_are_the_2x2_grid() {
        assert_eq!(
            pixel_offsets(4),
            vec![
                Vec2::new(0.25, 0.25),
                Vec2::new(0.75, 0.25),
                Vec2::new(0.25, 0.75),
                Vec2::new(0.75, 0.75)
            ]
        );
    }

    #[test]
    fn nine_samples_are_thirds() {
        let p = pixel_offsets(9);
        assert_eq!(p.len(), 9);
        assert_eq!(p[4], Vec2::new(0.5, 0.5));
        assert!((p[0].x - 1.0 / 6.0).abs() < 1e-7 && (p[8].y - 5.0 / 6.0).abs() < 1e-7);
    }

    #[test]
    fn r2_points_in_unit_square_and_distinct() {
        for n in [2u32, 3, 5, 7, 10, 50, 1000] {
            let p = pixel_offsets(n);
            assert_eq!(p.len(), n as usize);
            assert_eq!(p[0], Vec2::new(0.5, 0.5));
            for q in &p {
                assert!(
                    (0.0..1.0).contains(&q.x) && (0.0..1.0).contains(&q.y),
                    "{q}"
                );
            }
            for i in 0..p.len() {
                for j in 0..i {
                    assert_ne!(p[i], p[j]);
                }
            }
        }
    }

    #[test]
    fn r2_second_point_matches_hand_value() {
        // 0.5 + 1/1.3247179572 = 1.2548776662 -> 0.2548776662; 0.5 + 0.5698402910 = 1.0698...
        let p = pixel_offsets(2);
        assert!((f64::from(p[1].x) - 0.254_877_666_2).abs() < 1e-7);
        assert!((f64::from(p[1].y) - 0.069_840_291_0).abs() < 1e-7);
    }

    #[test]
    fn mean_is_centre_for_many_samples() {
        for n in [997u32, 1024, 5000] {
            let p = pixel_offsets(n);
            let mean = p.iter().copied().sum::<Vec2>() / n as f32;
            assert!(
                (mean - Vec2::splat(0.5)).abs().max_element() < 2e-3,
                "{n}: {mean}"
            );
        }
    }
}
