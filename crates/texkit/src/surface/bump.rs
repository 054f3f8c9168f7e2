//! Bump mapping (Blinn 1978; the seed's section on bump mapping): the
//! shading normal of the surface displaced by a height field z = k h(u, v)
//! along its normal, found from the height's gradient without moving the
//! geometry.
//!
//! - The gradient (dh/du, dh/dv) is a central difference of the filtered
//!   height over the fragment's footprint along each axis, at least one
//!   texel, so a minified bump map flattens as its pyramid does.
//! - The normal is (pu + k hu S n) x (pv + k hv S n) on the normal's side,
//!   dropping Blinn's terms in the normal's own variation; S is the frame's
//!   length per uv unit (`Frame::scale`), so `height_scale` k is in uv units.
//!
//! Parameters: `height_scale` k (default 0.05, `surface::Detail`).

use glam::{Vec2, Vec3};

use super::frame::Frame;
use super::height::Heights;

/// (dh/du, dh/dv) by central differences of the filtered height over
/// the footprint's extent along each axis, at least one texel.
#[must_use]
pub fn gradient(h: &Heights, uv: Vec2) -> Vec2 {
    let texel = Vec2::new(
        1.0 / h.texture.width() as f32,
        1.0 / h.texture.height() as f32,
    );
    let (dx, dy) = (
        Vec2::select(h.dx.is_finite_mask(), h.dx, Vec2::ZERO),
        Vec2::select(h.dy.is_finite_mask(), h.dy, Vec2::ZERO),
    );
    let extent = (dx.abs() + dy.abs()) * 0.5;
    let d = extent.max(texel);
    let hu = (h.at(uv + Vec2::new(d.x, 0.0)) - h.at(uv - Vec2::new(d.x, 0.0))) / (2.0 * d.x);
    let hv = (h.at(uv + Vec2::new(0.0, d.y)) - h.at(uv - Vec2::new(0.0, d.y))) / (2.0 * d.y);
    Vec2::new(hu, hv)
}

/// The unit normal of the height field z = k h(u, v) with gradient
/// `grad` = (dh/du, dh/dv): (pu + k hu S n) x (pv + k hv S n), on the
/// normal's side (Blinn 1978, without the terms in the normal's own
/// variation).
#[must_use]
pub fn bumped(frame: &Frame, k: f32, grad: Vec2) -> Vec3 {
    let s = frame.n * (k * frame.scale);
    let m = (frame.pu + s * grad.x).cross(frame.pv + s * grad.y);
    let m = if m.dot(frame.n) < 0.0 { -m } else { m };
    m.try_normalize().unwrap_or(frame.n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flat_height_keeps_the_normal_and_a_slope_tilts_it() {
        let f = Frame::from_tangents(Vec3::X, Vec3::Z, Vec3::NEG_Y).unwrap();
        assert!((bumped(&f, 0.5, Vec2::ZERO) - Vec3::NEG_Y).length() < 1e-6);
        // z = k h with h = u: the normal of the plane (1, 0, k S) x (0, 1, 0)
        // rotated into the frame, tilted away from +u by atan(k S).
        let n = bumped(&f, 1.0, Vec2::new(1.0, 0.0));
        let tilt = n.dot(Vec3::X).abs().asin();
        let expected = (f.scale).atan();
        assert!((tilt - expected).abs() < 1e-5, "{tilt} vs {expected}");
    }
}
