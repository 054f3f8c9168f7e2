//! Tangent-space normal maps (glTF's `normalTexture`): RGB in [0, 1] as a
//! unit vector 2 c - 1 in the frame (T, B, N), x and y times `scale`;
//! green points up the image (OpenGL's and glTF's convention), i.e. towards
//! decreasing v. T is the mesh's tangent (glTF's, or MikkTSpace's), else
//! dp/du; B = w N x T with w the tangent's handedness.
//!
//! [`from_height`] makes one from a height map: the bump normal of
//! z = k h(u, v) in a square-texel frame, (-k hu, k hv, 1) normalised, with
//! central differences in uv units (the texture's wrap at its edges).

use glam::{Vec3, Vec4};

use crate::color::Rgba;
use crate::error::Result;
use crate::image::Image;
use crate::texture::{remap, Wrap2};

/// The world normal of a normal-map texel `c` in the frame of unit normal
/// `n`, tangent `t` (xyz, w handedness).
#[must_use]
pub fn perturbed(c: Vec3, scale: f32, n: Vec3, t: Vec4) -> Vec3 {
    let m = c * 2.0 - Vec3::ONE;
    let tangent = (t.truncate() - n * n.dot(t.truncate())).normalize_or_zero();
    let bitangent = n.cross(tangent) * if t.w < 0.0 { -1.0 } else { 1.0 };
    (tangent * (m.x * scale) + bitangent * (m.y * scale) + n * m.z)
        .try_normalize()
        .unwrap_or(n)
}

/// A normal map of a height map (R channel) for depth `k` (uv units).
pub fn from_height(height: &Image<Rgba>, k: f32, wrap: Wrap2) -> Result<Image<Rgba>> {
    let (w, h) = (height.width(), height.height());
    let at = |x: i64, y: i64| {
        let (x, y) = (
            remap(x as i32, w, wrap.u).unwrap_or(x.clamp(0, i64::from(w) - 1) as u32),
            remap(y as i32, h, wrap.v).unwrap_or(y.clamp(0, i64::from(h) - 1) as u32),
        );
        height.get(x, y).r
    };
    Image::from_fn(w, h, |x, y| {
        let (x, y) = (i64::from(x), i64::from(y));
        let hu = (at(x + 1, y) - at(x - 1, y)) * w as f32 / 2.0;
        let hv = (at(x, y + 1) - at(x, y - 1)) * h as f32 / 2.0;
        let m = Vec3::new(-k * hu, k * hv, 1.0).normalize() * 0.5 + Vec3::splat(0.5);
        Rgba::new(m.x, m.y, m.z, 1.0)
    })
}
