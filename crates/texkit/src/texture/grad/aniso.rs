//! The taps of the anisotropic filter (`texture/aniso.rs`): n =
//! ceil(major / minor) probes along the footprint ellipse's major axis at
//! t_k = (k + 1/2) / n - 1/2 of it, Gaussian weights, each probe trilinear
//! at D = log2(minor), the minor axis widened to major / `max_aniso`. The
//! ellipse ([`ellipse`]) is the forward pass's `Ellipse::of` in
//! [`Dual`]s, so probe placement and the level carry the derivatives of
//! `uv_da`; the probe count is piecewise constant (no derivative).

use super::dual::{Dual, Dual2};
use super::trilinear::{clamp_level, trilinear_at};
use super::{Lookup, Sink, Sizes};
use crate::texture::aniso::{probe_count, probe_weights};

/// The footprint ellipse of `dx`, `dy` (texels): the major semi-axis as a
/// vector, its length, and the minor semi-axis' length, as
/// `footprint::Ellipse::of` computes them (same operations, same values).
pub(super) struct DualEllipse {
    pub dir: Dual2,
    pub major: Dual,
    pub minor: Dual,
}

impl DualEllipse {
    pub(super) fn of(dx: Dual2, dy: Dual2) -> DualEllipse {
        let a = dx.x * dx.x + dy.x * dy.x;
        let b = dx.x * dx.y + dy.x * dy.y;
        let c = dx.y * dx.y + dy.y * dy.y;
        let half_diff = (a - c) * 0.5;
        let root = (half_diff * half_diff + b * b).sqrt();
        let l1 = (a + c) * 0.5 + root;
        let det = dx.x * dy.y - dx.y * dy.x;
        let l2 = if l1.v > 0.0 {
            det * det / l1
        } else {
            Dual::c(0.0)
        };
        let v = if a.v >= c.v {
            Dual2::new(l1 - c, b)
        } else {
            Dual2::new(b, l1 - a)
        };
        let len = v.dot(v).sqrt();
        let rcp = Dual::c(1.0) / len;
        let dir = if rcp.v.is_finite() && rcp.v > 0.0 {
            v.mul(rcp)
        } else {
            Dual2::new(Dual::c(1.0), Dual::c(0.0))
        };
        let major = l1.sqrt();
        let minor = l2.sqrt();
        DualEllipse {
            dir,
            major,
            minor: if minor.v <= major.v { minor } else { major },
        }
    }

    /// The ellipse of derivatives `dx`, `dy` (uv) in texels of `size`,
    /// scaled by `scale`, the minor axis widened to major / `max_aniso`;
    /// None when it overflows (`footprint::texel_ellipse`).
    pub(super) fn texels(
        dx: Dual2,
        dy: Dual2,
        size: glam::Vec2,
        scale: f32,
        max_aniso: f32,
    ) -> Option<DualEllipse> {
        let mut e = DualEllipse::of(
            dx.scale(size.x, size.y).scale(scale, scale),
            dy.scale(size.x, size.y).scale(scale, scale),
        );
        e.minor = e.minor.max(e.major / Dual::c(max_aniso));
        (e.major.v.is_finite() && e.minor.v.is_finite()).then_some(e)
    }

    /// major / minor, as `Ellipse::ratio`.
    pub(super) fn ratio(&self) -> f32 {
        if self.minor.v > 0.0 {
            self.major.v / self.minor.v
        } else if self.major.v > 0.0 {
            f32::INFINITY
        } else {
            1.0
        }
    }
}

pub(super) fn aniso(sizes: &Sizes, l: &Lookup, sink: &mut impl Sink) {
    let size = Lookup::size(sizes);
    let last = (sizes.len() - 1) as f32;
    let one = Dual::c(1.0);
    let Some(e) = DualEllipse::texels(l.dx, l.dy, size, 1.0, f32::from(l.opts.max_aniso)) else {
        return trilinear_at(sizes, l.uv, Dual::c(last), &one, l, sink);
    };
    let d = clamp_level(e.minor.log2(), last);
    let n = probe_count(e.ratio());
    if n == 1 {
        return trilinear_at(sizes, l.uv, d, &one, l, sink);
    }
    // The major axis in uv: a pixel's footprint along it.
    let axis = e.dir.mul(e.major).scale(1.0 / size.x, 1.0 / size.y);
    for (k, &w) in probe_weights(n).iter().enumerate() {
        let t = (k as f32 + 0.5) / n as f32 - 0.5;
        let p = l.uv.add(axis.scale(t, t));
        trilinear_at(sizes, p, d, &Dual::c(w), l, sink);
    }
}
