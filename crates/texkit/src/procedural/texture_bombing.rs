//! Texture bombing (Glanville, GPU Gems ch. 20): an image stamped at a
//! random place in each cell of texture space, the 2D counterpart of the
//! seed's bombing.
//!
//! uv space is cut into square cells of side `cell` (default 0.25). Cell
//! (i, j) holds a stamp with probability `density` (0.8): the image scaled
//! to `scale` (0.8) cells, its corner at the cell's corner plus a random
//! offset of up to one cell, all drawn from a hash of (i, j) and `seed`.
//! Because a stamp is at most a cell wide and starts inside its cell, a
//! point can only be covered by the stamps of its own cell and the three
//! cells before it in u and v; those four are checked. Stamps are sampled
//! with the image's filter at the point's uv and derivatives scaled into
//! the stamp (so they mip-map like any texture) and composited over the
//! `base` colour with their alpha, in the order of a per-cell priority.

#[cfg(test)]
use glam::Vec2;
use glam::{DVec2, Vec3, Vec4};

use super::noise::splitmix;
use crate::texture::{TexCoord, Texture2D, WrapMode};

/// The parameters of texture bombing; `texture` indexes the scene's
/// textures (the stamp).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureBombing {
    /// The stamp: an index into the scene's textures.
    pub texture: usize,
    /// Side of a cell in uv units.
    pub cell: f32,
    /// Probability that a cell has a stamp.
    pub density: f32,
    /// Stamp size in cells (at most 1).
    pub scale: f32,
    /// Seed of the hash.
    pub seed: u32,
    /// Colour under the stamps.
    pub base: Vec3,
}

impl TextureBombing {
    /// Bombing with raster texture `texture` and the module's defaults:
    /// cell 0.25, density 0.8, scale 0.8, seed 0, base white.
    #[must_use]
    pub fn new(texture: usize) -> Self {
        TextureBombing {
            texture,
            cell: 0.25,
            density: 0.8,
            scale: 0.8,
            seed: 0,
            base: Vec3::ONE,
        }
    }
}

/// One cell's stamp: its corner in uv and its priority.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stamp {
    /// The stamp's top-left corner, uv.
    pub corner: DVec2,
    /// Higher priorities are drawn on top.
    pub priority: u64,
}

impl TextureBombing {
    /// The stamp of cell (i, j), if it has one.
    #[must_use]
    pub fn stamp(&self, i: i64, j: i64) -> Option<Stamp> {
        let mut state = u64::from(self.seed).wrapping_mul(0xD6E8_FEB8_6659_FD93)
            ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
            ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
        let mut unit = || (splitmix(&mut state) >> 11) as f64 / (1u64 << 53) as f64;
        if unit() >= f64::from(self.density) {
            return None;
        }
        let c = f64::from(self.cell);
        let corner = DVec2::new((i as f64 + unit()) * c, (j as f64 + unit()) * c);
        Some(Stamp {
            corner,
            priority: splitmix(&mut state),
        })
    }

    /// The stamps that may cover `uv` (its cell and the three before it),
    /// lowest priority first; cells without a stamp are `None`, last.
    #[must_use]
    pub fn stamps_at(&self, uv: DVec2) -> [Option<Stamp>; 4] {
        let cell = (uv / f64::from(self.cell)).floor();
        let (i, j) = (cell.x as i64, cell.y as i64);
        let mut v = [(0, 0), (-1, 0), (0, -1), (-1, -1)].map(|(di, dj)| self.stamp(i + di, j + dj));
        v.sort_by_key(|s| s.map_or(u64::MAX, |s| s.priority));
        v
    }

    /// The colour at lookup `c`, with `stamp` the stamp texture.
    #[must_use]
    pub fn eval(&self, stamp: &Texture2D, c: &TexCoord) -> Vec4 {
        let mut colour = self.base.extend(1.0);
        if !c.uv.is_finite() {
            return colour;
        }
        let size = f64::from(self.cell) * f64::from(self.scale);
        // Clamped, so a stamp's edge texels do not blend with its far side
        // (a clone shares the pyramid: an Arc, not a copy).
        let stamp = stamp.clone().with_wrap(WrapMode::Clamp);
        for s in self.stamps_at(c.uv.as_dvec2()).into_iter().flatten() {
            let local = (c.uv.as_dvec2() - s.corner) / size;
            if !(0.0..1.0).contains(&local.x) || !(0.0..1.0).contains(&local.y) {
                continue;
            }
            let k = (1.0 / size) as f32;
            let t = stamp
                .sample_deferred_one(TexCoord::new(local.as_vec2(), c.dx * k, c.dy * k))
                .to_vec4();
            colour = colour.lerp(t.truncate().extend(1.0), t.w);
        }
        colour
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::Rgba;
    use crate::image::Image;
    use crate::texture::Filter;

    /// `uv` in a stamp placed at `corner` with side `size`, if inside it.
    fn inside(uv: Vec2, corner: Vec2, size: f32) -> Option<Vec2> {
        let l = (uv - corner) / size;
        ((0.0..1.0).contains(&l.x) && (0.0..1.0).contains(&l.y)).then_some(l)
    }

    fn bombing() -> TextureBombing {
        TextureBombing {
            texture: 0,
            cell: 0.25,
            density: 0.8,
            scale: 0.8,
            seed: 5,
            base: Vec3::new(0.0, 0.0, 1.0),
        }
    }

    #[test]
    fn stamps_cover_what_a_brute_force_search_finds() {
        let b = bombing();
        // A red stamp, opaque: a point is red iff some stamp of any cell
        // nearby covers it.
        let red = Texture2D::from_image(Image::new(4, 4, Rgba::new(1.0, 0.0, 0.0, 1.0)).unwrap())
            .unwrap()
            .with_filter(Filter::Nearest);
        let size = 0.25 * 0.8;
        let (mut covered, mut total) = (0, 0);
        for n in 0..3000 {
            let uv = Vec2::new(
                (n as f32 * 0.618_034).fract() * 3.0 - 1.0,
                (n as f32 * 0.414_214).fract() * 3.0 - 1.0,
            );
            let mut any = false;
            for j in -8..16 {
                for i in -8..16 {
                    if let Some(s) = b.stamp(i, j) {
                        any |= inside(uv, s.corner.as_vec2(), size).is_some();
                    }
                }
            }
            let c = b.eval(&red, &TexCoord::point(uv.x, uv.y));
            assert_eq!(
                c,
                if any {
                    Vec4::new(1.0, 0.0, 0.0, 1.0)
                } else {
                    Vec4::new(0.0, 0.0, 1.0, 1.0)
                },
                "at {uv}"
            );
            covered += usize::from(any);
            total += 1;
        }
        // Each cell holds 0.8 x 0.64 of a cell of stamp, less overlaps.
        let f = covered as f64 / total as f64;
        assert!((0.3..0.55).contains(&f), "{f}");
        // Deterministic: the same stamps for the same seed, others for another.
        assert_eq!(b.stamp(3, -2), b.stamp(3, -2));
        let other = TextureBombing { seed: 6, ..b };
        assert!((0..20).any(|i| b.stamp(i, 0) != other.stamp(i, 0)));
    }

    #[test]
    fn transparent_stamp_texels_show_the_base() {
        let b = TextureBombing {
            density: 1.0,
            ..bombing()
        };
        let clear = Texture2D::from_image(Image::new(2, 2, Rgba::TRANSPARENT).unwrap()).unwrap();
        for n in 0..100 {
            let uv = Vec2::splat(n as f32 * 0.037);
            assert_eq!(
                b.eval(&clear, &TexCoord::point(uv.x, uv.y)),
                Vec4::new(0.0, 0.0, 1.0, 1.0)
            );
        }
    }
}
