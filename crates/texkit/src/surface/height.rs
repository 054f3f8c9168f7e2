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
        self.texture
            .sample_deferred_one(TexCoord::new(uv, self.dx, self.dy))
            .r
    }
}
