//! `TexCoord`: one texture lookup, its position and its screen derivatives;
//! `UvTransform`: an affine map of texture coordinates that carries them.

use glam::Vec2;

/// A lookup at `uv` with the footprint of one pixel: `dx = (du/dx, dv/dx)`
/// and `dy = (du/dy, dv/dy)`, in uv units per pixel. uv (0, 0) is the top
/// left corner of texel (0, 0) and (1, 1) the bottom right corner of the
/// last texel; texel (i, j) has its centre at ((i + 0.5) / W, (j + 0.5) / H).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TexCoord {
    /// Position in texture space.
    pub uv: Vec2,
    /// Derivative of uv along the screen's x axis.
    pub dx: Vec2,
    /// Derivative of uv along the screen's y axis.
    pub dy: Vec2,
}

impl TexCoord {
    /// A point lookup (zero footprint: magnification, level 0).
    #[inline]
    #[must_use]
    pub const fn point(u: f32, v: f32) -> Self {
        TexCoord {
            uv: Vec2::new(u, v),
            dx: Vec2::ZERO,
            dy: Vec2::ZERO,
        }
    }

    /// A lookup with its derivatives.
    #[inline]
    #[must_use]
    pub const fn new(uv: Vec2, dx: Vec2, dy: Vec2) -> Self {
        TexCoord { uv, dx, dy }
    }

    /// The derivatives with NaN and infinite components replaced by zero,
    /// as the lookups treat them.
    #[inline]
    #[must_use]
    pub fn finite_derivatives(&self) -> (Vec2, Vec2) {
        let f = |v: Vec2| Vec2::select(v.is_finite_mask(), v, Vec2::ZERO);
        (f(self.dx), f(self.dy))
    }
}

/// An affine map of texture coordinates: uv' = R(rotation) (uv * scale) +
/// offset. Derivatives go through the linear part, so filtering stays
/// exact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvTransform {
    /// Repeats along u and v.
    pub scale: Vec2,
    /// Added after scaling and rotating.
    pub offset: Vec2,
    /// Counter-clockwise, radians.
    pub rotation: f32,
}

impl Default for UvTransform {
    fn default() -> Self {
        UvTransform::IDENTITY
    }
}

impl UvTransform {
    /// uv' = uv.
    pub const IDENTITY: UvTransform = UvTransform {
        scale: Vec2::ONE,
        offset: Vec2::ZERO,
        rotation: 0.0,
    };

    /// Whether this is the identity.
    #[must_use]
    pub fn is_identity(&self) -> bool {
        *self == UvTransform::IDENTITY
    }

    /// The linear part applied to a vector: rotate(scale * v).
    #[must_use]
    pub fn linear(&self, v: Vec2) -> Vec2 {
        let (sin, cos) = self.rotation.sin_cos();
        let (x, y) = (v.x * self.scale.x, v.y * self.scale.y);
        Vec2::new(cos * x - sin * y, sin * x + cos * y)
    }

    /// A lookup's coordinate and derivatives carried through the map.
    #[must_use]
    pub fn apply(&self, c: TexCoord) -> TexCoord {
        if self.is_identity() {
            return c;
        }
        TexCoord::new(
            self.linear(c.uv) + self.offset,
            self.linear(c.dx),
            self.linear(c.dy),
        )
    }

    /// The surface uv a transformed uv came from (the uv itself when the
    /// map is singular).
    #[must_use]
    pub fn unapply(&self, uv: Vec2) -> Vec2 {
        if self.is_identity() || self.scale.x == 0.0 || self.scale.y == 0.0 {
            return uv;
        }
        let (sin, cos) = self.rotation.sin_cos();
        let p = uv - self.offset;
        let (x, y) = (cos * p.x + sin * p.y, -sin * p.x + cos * p.y);
        Vec2::new(x / self.scale.x, y / self.scale.y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transform_maps_derivatives_through_its_linear_part() {
        let t = UvTransform {
            scale: Vec2::new(2.0, 3.0),
            offset: Vec2::new(0.5, -1.0),
            rotation: std::f32::consts::FRAC_PI_2,
        };
        let c = t.apply(TexCoord::new(
            Vec2::new(1.0, 1.0),
            Vec2::new(0.1, 0.0),
            Vec2::new(0.0, 0.1),
        ));
        // Scale to (2, 3), rotate a quarter turn to (-3, 2), offset.
        assert!((c.uv - Vec2::new(-2.5, 1.0)).length() < 1e-5, "{:?}", c.uv);
        assert!((c.dx - Vec2::new(0.0, 0.2)).length() < 1e-6);
        assert!((c.dy - Vec2::new(-0.3, 0.0)).length() < 1e-6);
        let back = t.unapply(c.uv);
        assert!((back - Vec2::ONE).length() < 1e-5, "{back:?}");
    }
}
