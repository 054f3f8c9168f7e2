//! The texture-space frame of a fragment: the surface's derivatives with
//! respect to u and v, found exactly from the renderer's screen derivatives
//! ([dp/dx dp/dy] = [dp/du dp/dv] J with J the uv Jacobian), so built-in
//! primitives get their analytic tangents and every mesh gets the frame of
//! its own parametrization.
//!
//! Texture space is (u, v, z): z along the unit normal, in uv units, so a
//! height `height_scale` deep is `height_scale` x S long in the world, S =
//! sqrt(|dp/du x dp/dv|) the surface's length per uv unit.

use glam::{Vec2, Vec3};

/// dp/du, dp/dv (perpendicular to the normal), the unit shading normal and
/// the length scale S.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// dp/du, projected into the tangent plane.
    pub pu: Vec3,
    /// dp/dv, projected into the tangent plane.
    pub pv: Vec3,
    /// The unit normal.
    pub n: Vec3,
    /// World length per uv unit, sqrt(|pu x pv|).
    pub scale: f32,
}

impl Frame {
    /// The frame from position and uv derivatives along the screen axes and
    /// the unit shading normal; `None` where uv does not vary (a degenerate
    /// parametrization).
    #[must_use]
    pub fn new(dpdx: Vec3, dpdy: Vec3, duvdx: Vec2, duvdy: Vec2, n: Vec3) -> Option<Self> {
        let det = duvdx.x * duvdy.y - duvdy.x * duvdx.y;
        if det.is_nan() || det.abs() <= 1e-30 || !det.is_finite() {
            return None;
        }
        // [pu pv] = [dpdx dpdy] J^-1, J = [[dudx, dudy], [dvdx, dvdy]].
        let inv = 1.0 / det;
        let pu = (dpdx * duvdy.y - dpdy * duvdx.y) * inv;
        let pv = (dpdy * duvdx.x - dpdx * duvdy.x) * inv;
        Frame::from_tangents(pu, pv, n)
    }

    /// The frame from dp/du, dp/dv and the normal (the tangents are projected
    /// into the normal's plane).
    #[must_use]
    pub fn from_tangents(pu: Vec3, pv: Vec3, n: Vec3) -> Option<Self> {
        let n = n.try_normalize()?;
        let pu = pu - n * n.dot(pu);
        let pv = pv - n * n.dot(pv);
        let area = pu.cross(pv).length();
        if area.is_nan() || area <= 1e-30 || !area.is_finite() {
            return None;
        }
        Some(Frame {
            pu,
            pv,
            n,
            scale: area.sqrt(),
        })
    }

    /// A world vector in texture space: w = a pu + b pv + c S n.
    #[must_use]
    pub fn to_texture(&self, w: Vec3) -> Vec3 {
        // The dual basis of (pu, pv) in the tangent plane.
        let (uu, uv, vv) = (
            self.pu.dot(self.pu),
            self.pu.dot(self.pv),
            self.pv.dot(self.pv),
        );
        let det = uu * vv - uv * uv;
        let (wu, wv) = (w.dot(self.pu), w.dot(self.pv));
        Vec3::new(
            (wu * vv - wv * uv) / det,
            (wv * uu - wu * uv) / det,
            w.dot(self.n) / self.scale,
        )
    }

    /// A texture-space vector in the world.
    #[must_use]
    pub fn to_world(&self, t: Vec3) -> Vec3 {
        self.pu * t.x + self.pv * t.y + self.n * (t.z * self.scale)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tangents_from_screen_derivatives_and_round_trips() {
        // p(u, v) = (2u, 0, 3v) seen through an arbitrary uv Jacobian.
        let (pu, pv) = (Vec3::new(2.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 3.0));
        let (dx, dy) = (Vec2::new(0.1, 0.02), Vec2::new(-0.03, 0.2));
        let dpdx = pu * dx.x + pv * dx.y;
        let dpdy = pu * dy.x + pv * dy.y;
        let f = Frame::new(dpdx, dpdy, dx, dy, Vec3::NEG_Y).unwrap();
        assert!((f.pu - pu).length() < 1e-5 && (f.pv - pv).length() < 1e-5);
        assert!((f.scale - 6f32.sqrt()).abs() < 1e-5);
        let w = Vec3::new(0.3, -0.7, 1.1);
        assert!((f.to_world(f.to_texture(w)) - w).length() < 1e-5);
        // A flat height field keeps the normal.
        assert!(Frame::new(dpdx, dpdy, Vec2::ZERO, dy, Vec3::Y).is_none());
    }
}
