//! 1D textures (seed section 2: one-dimensional textures map a scalar to a
//! colour, as the marble's colour ramp does), sampled with the
//! foundation's filters.
//!
//! A [`Texture1D`] is a W x 1 [`Texture2D`]: texel i covers [i, i + 1] / W
//! of t, every 2D filter applies along t (bilinear is linear interpolation
//! between texel centres, trilinear reads the 1D pyramid with D =
//! log2(|dt| W)), the wrap mode is chosen along t and the second axis is
//! clamped. A ramp of two texels sampled bilinearly with clamp between the
//! texel centres is exactly the linear blend the marble texture uses.

use glam::Vec2;

use super::coord::TexCoord;
use super::filter::FilterOptions;
use super::mipmap::{MipFilter, MipMap};
use super::texture2d::Texture2D;
use super::wrap::{Wrap2, WrapMode};
use crate::color::Rgba;
use crate::error::{Error, Result};
use crate::image::Image;

/// A 1D texture: a colour for each t, filtered.
#[derive(Clone, Debug)]
pub struct Texture1D {
    tex: Texture2D,
}

impl Texture1D {
    /// The ramp through `colors` (linear light, at least one), wrap `wrap`
    /// along t, trilinear filter.
    pub fn from_colors(colors: &[Rgba], wrap: WrapMode) -> Result<Self> {
        if colors.is_empty() {
            return Err(Error::invalid("ramp", "it needs at least one colour"));
        }
        let img = Image::from_vec(colors.len() as u32, 1, colors.to_vec())?;
        let wrap = Wrap2 {
            u: wrap,
            v: WrapMode::Clamp,
        };
        let mip = MipMap::from_image(img, MipFilter::Box, wrap)?;
        Ok(Texture1D {
            tex: Texture2D::new(mip).with_wrap(wrap),
        })
    }

    /// The same ramp with another filter.
    #[must_use]
    pub fn with_filter(mut self, options: impl Into<FilterOptions>) -> Self {
        self.tex = self.tex.with_filter(options);
        self
    }

    /// Texels along t.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.tex.width()
    }

    /// The colour at `t` for a footprint of `dt` (the change of t across a
    /// pixel; 0 for a point).
    #[must_use]
    pub fn sample(&self, t: f32, dt: f32) -> Rgba {
        self.tex.sample(TexCoord::new(
            Vec2::new(t, 0.5),
            Vec2::new(dt, 0.0),
            Vec2::ZERO,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::Filter;

    #[test]
    fn a_two_texel_ramp_is_a_linear_blend() {
        let (a, b) = (Rgba::new(0.9, 0.8, 0.7, 1.0), Rgba::new(0.1, 0.2, 0.4, 1.0));
        let r = Texture1D::from_colors(&[a, b], WrapMode::Clamp)
            .unwrap()
            .with_filter(Filter::Bilinear);
        // Texel centres at t = 1/4 and 3/4; between them, linear.
        for k in 0..=10 {
            let s = k as f32 / 10.0;
            let t = 0.25 + 0.5 * s;
            let want = a.to_vec4().lerp(b.to_vec4(), s);
            assert!((r.sample(t, 0.0).to_vec4() - want).abs().max_element() < 1e-6);
        }
        // Clamped outside.
        assert_eq!(r.sample(-3.0, 0.0), a);
    }

    #[test]
    fn trilinear_averages_a_ramp_over_its_footprint() {
        let colors: Vec<Rgba> = (0..8)
            .map(|i| Rgba::new(i as f32 / 7.0, 0.0, 0.0, 1.0))
            .collect();
        let r = Texture1D::from_colors(&colors, WrapMode::Repeat).unwrap();
        assert_eq!(r.width(), 8);
        // A footprint of the whole ramp reads the 1-texel level: the mean.
        assert!((r.sample(0.3, 1.0).r - 0.5).abs() < 1e-6);
        // Nearest picks the texel; repeat wraps.
        let n = r.clone().with_filter(Filter::Nearest);
        assert_eq!(n.sample(0.4, 0.0).r, 3.0 / 7.0);
        assert_eq!(n.sample(1.4, 0.0).r, 3.0 / 7.0);
        assert!(Texture1D::from_colors(&[], WrapMode::Clamp).is_err());
    }
}
