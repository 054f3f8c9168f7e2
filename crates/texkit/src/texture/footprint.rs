//! The footprint of a pixel in texture space (seed section 4, Figure 20).
//!
//! A pixel's square maps, to first order, onto the parallelogram spanned by
//! the derivative vectors dx = (du/dx, dv/dx) and dy = (du/dy, dv/dy). The
//! anisotropic filters work with the ellipse {J p : |p| <= 1}, J = [dx dy]:
//! its semi-axes are the singular values of J along the eigenvectors of
//! J J^T. The parallelogram and ellipse have the same principal extents, so
//! the ellipse's axes say how long and how thin the footprint is.

use glam::Vec2;

/// The footprint ellipse {J p : |p| <= 1}, in whatever units dx and dy have.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ellipse {
    /// Unit direction of the major axis.
    pub major_dir: Vec2,
    /// Semi-major axis length (>= `minor`).
    pub major: f32,
    /// Semi-minor axis length (>= 0).
    pub minor: f32,
}

impl Ellipse {
    /// The ellipse of derivatives `dx`, `dy`. Non-finite results (from
    /// overflowing derivatives) are the caller's to handle.
    #[must_use]
    pub fn of(dx: Vec2, dy: Vec2) -> Self {
        // J J^T = [[a, b], [b, c]].
        let a = dx.x * dx.x + dy.x * dy.x;
        let b = dx.x * dx.y + dy.x * dy.y;
        let c = dx.y * dx.y + dy.y * dy.y;
        let half_diff = 0.5 * (a - c);
        let root = (half_diff * half_diff + b * b).sqrt();
        let l1 = 0.5 * (a + c) + root;
        // l1 l2 = det(J)^2; dividing avoids the cancellation of mean - root.
        let det = dx.x * dy.y - dx.y * dy.x;
        let l2 = if l1 > 0.0 { det * det / l1 } else { 0.0 };
        // An eigenvector of l1, from whichever row of J J^T - l1 I is larger.
        let v = if a >= c {
            Vec2::new(l1 - c, b)
        } else {
            Vec2::new(b, l1 - a)
        };
        Ellipse {
            major_dir: v.try_normalize().unwrap_or(Vec2::X),
            major: l1.sqrt(),
            minor: l2.sqrt().min(l1.sqrt()),
        }
    }

    /// The semi-minor axis' unit direction.
    #[must_use]
    pub fn minor_dir(&self) -> Vec2 {
        self.major_dir.perp()
    }

    /// The same ellipse with the minor axis widened so that major / minor
    /// is at most `max_aniso` (the filters then blur instead of aliasing).
    #[must_use]
    pub fn clamped(mut self, max_aniso: f32) -> Self {
        self.minor = self.minor.max(self.major / max_aniso);
        self
    }

    /// major / minor (1 for a point).
    #[must_use]
    pub fn ratio(&self) -> f32 {
        if self.minor > 0.0 {
            self.major / self.minor
        } else if self.major > 0.0 {
            f32::INFINITY
        } else {
            1.0
        }
    }
}

/// The footprint ellipse of derivatives `dx`, `dy` (uv units) scaled by
/// `scale`, in texels of a `size` texture, its minor axis widened to
/// major / `max_aniso`; `None` when it overflows (the filters then read the
/// last level).
#[inline]
pub(crate) fn texel_ellipse(
    dx: Vec2,
    dy: Vec2,
    size: Vec2,
    scale: f32,
    max_aniso: f32,
) -> Option<Ellipse> {
    let e = Ellipse::of(dx * size * scale, dy * size * scale).clamped(max_aniso);
    (e.major.is_finite() && e.minor.is_finite()).then_some(e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_aligned_and_rotated_footprints() {
        let e = Ellipse::of(Vec2::new(4.0, 0.0), Vec2::new(0.0, 1.0));
        assert!((e.major - 4.0).abs() < 1e-6 && (e.minor - 1.0).abs() < 1e-6);
        assert!(e.major_dir.x.abs() > 0.999_999);
        // Rotate by 30 degrees: same lengths, rotated direction.
        let r = Vec2::from_angle(30f32.to_radians());
        let e = Ellipse::of(r.rotate(Vec2::new(0.0, 2.0)), r.rotate(Vec2::new(8.0, 0.0)));
        assert!((e.major - 8.0).abs() < 1e-5 && (e.minor - 2.0).abs() < 1e-5);
        assert!(e.major_dir.dot(r).abs() > 0.999_99);
        assert_eq!(e.ratio(), e.major / e.minor);
    }

    #[test]
    fn shear_and_degenerate_footprints() {
        // A shear: singular values of [[1, 1], [0, 1]] are the golden ratio
        // and its inverse.
        let e = Ellipse::of(Vec2::new(1.0, 0.0), Vec2::new(1.0, 1.0));
        let phi = (1.0 + 5f32.sqrt()) / 2.0;
        assert!((e.major - phi).abs() < 1e-5 && (e.minor - 1.0 / phi).abs() < 1e-5);
        // A line: minor 0, ratio infinite; a point: ratio 1.
        let e = Ellipse::of(Vec2::new(3.0, 4.0), Vec2::new(6.0, 8.0));
        assert_eq!(e.minor, 0.0);
        assert!((e.major - 125f32.sqrt()).abs() < 1e-4);
        assert_eq!(e.ratio(), f32::INFINITY);
        assert_eq!(Ellipse::of(Vec2::ZERO, Vec2::ZERO).ratio(), 1.0);
        // Very thin ellipses keep their minor axis (no cancellation).
        let e = Ellipse::of(Vec2::new(1e4, 0.0), Vec2::new(0.0, 1e-3));
        assert!((e.minor - 1e-3).abs() < 1e-8);
        assert_eq!(e.clamped(16.0).minor, 1e4 / 16.0);
    }
}
