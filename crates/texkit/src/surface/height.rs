//! A height field: the R channel of a texture, in [0, 1] (1 is the
//! surface, 0 the deepest point `height_scale` below it), read with the
//! fragment's footprint.

use glam::Vec2;

use crate::texture::{TexCoord, Texture2D};

/// A height texture read with one footprint.
#[derive(Clone, Copy, Debug)]
pub struct Heights<'a> {
    /// The texture (R channel).
    pub texture: &'a Texture2D,
    /// The footprint every read takes (the fragment's uv derivatives).
    pub dx: Vec2,
    /// See `dx`.
    pub dy: Vec2,
}

impl Heights<'_> {
    /// h at uv.
    #[must_use]
    pub fn at(&self, uv: Vec2) -> f32 {
        self.texture.sample(TexCoord::new(uv, self.dx, self.dy)).r
    }

    /// (dh/du, dh/dv) by central differences of the filtered height over
    /// the footprint's extent along each axis, at least one texel.
    #[must_use]
    pub fn gradient(&self, uv: Vec2) -> Vec2 {
        let texel = Vec2::new(
            1.0 / self.texture.width() as f32,
            1.0 / self.texture.height() as f32,
        );
        let (dx, dy) = (
            Vec2::select(self.dx.is_finite_mask(), self.dx, Vec2::ZERO),
            Vec2::select(self.dy.is_finite_mask(), self.dy, Vec2::ZERO),
        );
        let extent = (dx.abs() + dy.abs()) * 0.5;
        let d = extent.max(texel);
        let hu =
            (self.at(uv + Vec2::new(d.x, 0.0)) - self.at(uv - Vec2::new(d.x, 0.0))) / (2.0 * d.x);
        let hv =
            (self.at(uv + Vec2::new(0.0, d.y)) - self.at(uv - Vec2::new(0.0, d.y))) / (2.0 * d.y);
        Vec2::new(hu, hv)
    }
}
