//! Test patterns: the checkerboard and the zone plate, the standard inputs
//! for seeing aliasing (seed section 4).
//!
//! - `checker(u, v, n)`: n x n squares over the unit square, 1 on squares
//!   whose column + row is even, else 0.
//! - `zone_plate(u, v, k)`: (1 + cos(pi k r^2)) / 2 with r the distance from
//!   the centre (0.5, 0.5); the local frequency grows linearly with r, so
//!   one image shows every frequency up to k / 2 cycles per unit.
//! - `bricks_height(size)`: a height field of bricks in running bond, 4
//!   rows of 2 (each 0.5 x 0.25 of the tile, odd rows shifted by half a
//!   brick): mortar 0.03 wide at height 0, faces at 0.9 to 1 (a little
//!   Perlin noise), bevels 0.04 wide rising smoothly; tileable.
//! - `fence(size, cells)`: a wire mesh with alpha (an alpha-test input).

use crate::color::Rgba;
use crate::error::Result;
use crate::image::Image;

/// 1 on the even squares of an n x n checkerboard over the unit square, else 0.
#[inline]
#[must_use]
pub fn checker(u: f32, v: f32, n: f32) -> f32 {
    let s = (u * n).floor() as i64 + (v * n).floor() as i64;
    if s.rem_euclid(2) == 0 {
        1.0
    } else {
        0.0
    }
}

/// The zone plate (1 + cos(pi k r^2)) / 2 around the centre of the unit square.
#[inline]
#[must_use]
pub fn zone_plate(u: f32, v: f32, k: f32) -> f32 {
    let (x, y) = (u - 0.5, v - 0.5);
    0.5 + 0.5 * (std::f32::consts::PI * k * (x * x + y * y)).cos()
}

/// A `size` x `size` image of a two-colour checkerboard with `squares` squares
/// on a side, evaluated at texel centres.
pub fn checker_image(size: u32, squares: u32, a: Rgba, b: Rgba) -> Result<Image<Rgba>> {
    Image::from_fn(size, size, |x, y| {
        let (u, v) = (
            (x as f32 + 0.5) / size as f32,
            (y as f32 + 0.5) / size as f32,
        );
        if checker(u, v, squares as f32) == 1.0 {
            a
        } else {
            b
        }
    })
}

/// A `size` x `size` grey zone plate reaching `k` = `size` (the Nyquist rate
/// at the edge midpoints), evaluated at texel centres.
pub fn zone_plate_image(size: u32) -> Result<Image<Rgba>> {
    let k = size as f32;
    Image::from_fn(size, size, |x, y| {
        let z = zone_plate(
            (x as f32 + 0.5) / size as f32,
            (y as f32 + 0.5) / size as f32,
            k,
        );
        Rgba::new(z, z, z, 1.0)
    })
}

/// The built-in colour test texture: a checkerboard in red, a zone plate in
/// green and a vertical ramp in blue, so each channel shows a different
/// picture (used by the gallery for the pyramid figures).
pub fn test_card(size: u32) -> Result<Image<Rgba>> {
    Image::from_fn(size, size, |x, y| {
        let (u, v) = (
            (x as f32 + 0.5) / size as f32,
            (y as f32 + 0.5) / size as f32,
        );
        Rgba::new(
            0.1 + 0.8 * checker(u, v, 8.0),
            zone_plate(u, v, size as f32 * 0.5),
            0.1 + 0.8 * v,
            1.0,
        )
    })
}

/// The height of the bricks pattern at (u, v) (tileable on the unit square).
#[must_use]
pub fn bricks(u: f32, v: f32, noise: &crate::procedural::noise::Noise) -> f32 {
    const MORTAR: f32 = 0.015;
    const BEVEL: f32 = 0.04;
    let (u, v) = (u.rem_euclid(1.0), v.rem_euclid(1.0));
    let row = (v * 4.0).floor();
    let shift = if row as i64 % 2 == 1 { 0.25 } else { 0.0 };
    let bu = (u + shift).rem_euclid(0.5);
    let bv = v - row * 0.25;
    // Distance to the nearest brick edge, in uv units.
    let edge = bu.min(0.5 - bu).min(bv).min(0.25 - bv) - MORTAR;
    if edge <= 0.0 {
        return 0.0;
    }
    let t = (edge / BEVEL).min(1.0);
    let rise = t * t * (3.0 - 2.0 * t);
    let n = noise.noise3(f64::from(u) * 24.0, f64::from(v) * 24.0, f64::from(row)) as f32;
    rise * (0.95 + 0.05 * n)
}

/// A `size` x `size` grey image of [`bricks`] at texel centres.
pub fn bricks_height(size: u32) -> Result<Image<Rgba>> {
    let noise = crate::procedural::noise::Noise::improved();
    Image::from_fn(size, size, |x, y| {
        let h = bricks(
            (x as f32 + 0.5) / size as f32,
            (y as f32 + 0.5) / size as f32,
            &noise,
        );
        Rgba::new(h, h, h, 1.0)
    })
}

/// A wire fence for alpha testing: `cells` x `cells` square meshes whose
/// wires are an eighth of a cell wide, with one-texel soft edges; colour a
/// galvanised grey, alpha 1 on the wires and 0 in the holes (about 23% of
/// the texels are wire).
pub fn fence(size: u32, cells: u32) -> Result<Image<Rgba>> {
    let cell = size as f32 / cells.max(1) as f32;
    let half = cell / 16.0;
    Image::from_fn(size, size, |x, y| {
        // Distance in texels from the texel centre to the nearest wire axis.
        let d = |t: u32| {
            let p = (t as f32 + 0.5) % cell;
            p.min(cell - p)
        };
        let a = |t: u32| (half + 0.5 - d(t)).clamp(0.0, 1.0);
        let alpha = a(x).max(a(y));
        Rgba::new(0.62, 0.64, 0.66, alpha)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checker_squares() {
        assert_eq!(checker(0.1, 0.1, 4.0), 1.0);
        assert_eq!(checker(0.3, 0.1, 4.0), 0.0);
        assert_eq!(checker(-0.1, 0.1, 4.0), 0.0);
        let img = checker_image(8, 2, Rgba::WHITE, Rgba::BLACK).unwrap();
        assert_eq!(img.get(0, 0), Rgba::WHITE);
        assert_eq!(img.get(4, 0), Rgba::BLACK);
        assert_eq!(img.get(4, 4), Rgba::WHITE);
    }

    #[test]
    fn zone_plate_frequency() {
        assert_eq!(zone_plate(0.5, 0.5, 64.0), 1.0);
        // cos(pi k r^2) = -1 first at r^2 = 1 / k.
        let r = (1.0f32 / 64.0).sqrt();
        assert!(zone_plate(0.5 + r, 0.5, 64.0) < 1e-6);
    }

    #[test]
    fn fence_wires_cover_about_a_quarter() {
        let f = fence(64, 4).unwrap();
        let covered: f32 = f.texels().iter().map(|t| t.a).sum::<f32>() / (64.0 * 64.0);
        // Wires 2 texels wide every 16: 1 - (14/16)^2.
        assert!((covered - 0.234).abs() < 0.01, "{covered}");
    }
}
