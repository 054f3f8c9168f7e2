//! The level of detail with its derivatives, and the taps of the
//! mip-mapped bilinear filters (`texture/lookup.rs`'s `trilinear_at`):
//! `mip-nearest` reads level floor(D), `mip-linear` levels floor(D) and
//! floor(D) + 1 blended by D's fraction.
//!
//! D = `lod`'s measure of the footprint (`filter::level_of_detail`) plus
//! the bias, or the bias alone without `uv_da` (nvdiffrast's rule);
//! clamped to [0, last level]. Where a clamp is in force D has no
//! derivative, and NaN (overflowing derivatives) reads level 0.

use super::bilinear::bilinear;
use super::dual::{Dual, Dual2};
use super::{Lookup, Sink, Sizes};
use crate::texture::filter::LodRule;

/// D for the lookup, clamped to [0, `sizes.len()` - 1].
pub(super) fn level(sizes: &Sizes, l: &Lookup) -> Dual {
    let d = if l.has_da {
        let size = Lookup::size(sizes);
        footprint_level(
            l.dx.scale(size.x, size.y),
            l.dy.scale(size.x, size.y),
            l.opts.lod,
        ) + l.bias
    } else {
        l.bias
    };
    clamp_level(d, (sizes.len() - 1) as f32)
}

/// D clamped to [0, `last`]; NaN reads level 0.
pub(super) fn clamp_level(d: Dual, last: f32) -> Dual {
    if d.v.is_nan() || d.v <= 0.0 {
        Dual::c(0.0)
    } else if d.v >= last {
        Dual::c(last)
    } else {
        d
    }
}

/// log2 of the footprint spanned by `a` and `b` (in texels) by `rule`.
pub(super) fn footprint_level(a: Dual2, b: Dual2, rule: LodRule) -> Dual {
    let len2 = match rule {
        LodRule::Component => {
            let m = a.x.abs().max(a.y.abs()).max(b.x.abs().max(b.y.abs()));
            m * m
        }
        LodRule::Axis => a.dot(a).max(b.dot(b)),
        LodRule::Diagonal => {
            let (s, d) = (a.add(b), Dual2::new(a.x - b.x, a.y - b.y));
            s.dot(s).max(d.dot(d))
        }
        LodRule::Major => {
            let (p, q, c) = (a.dot(a), b.dot(b), a.dot(b));
            let h = (p - q) * 0.5;
            (p + q) * 0.5 + (h * h + c * c).sqrt()
        }
    };
    len2.log2() * 0.5
}

/// Bilinear on level floor(D).
pub(super) fn mip_nearest(sizes: &Sizes, l: &Lookup, sink: &mut impl Sink) {
    let k = level(sizes, l).v as usize;
    bilinear(sizes[k], k, l.uv, &Dual::c(1.0), l, sink);
}

/// Trilinear at the lookup's level.
pub(super) fn mip_linear(sizes: &Sizes, l: &Lookup, sink: &mut impl Sink) {
    let d = level(sizes, l);
    trilinear_at(sizes, l.uv, d, &Dual::c(1.0), l, sink);
}

/// Trilinear at `uv` and level `d` (clamped), weights times `pw`.
pub(super) fn trilinear_at(
    sizes: &Sizes,
    uv: Dual2,
    d: Dual,
    pw: &Dual,
    l: &Lookup,
    sink: &mut impl Sink,
) {
    let last = sizes.len() - 1;
    let k = d.v as usize;
    if k >= last {
        return bilinear(sizes[last], last, uv, pw, l, sink);
    }
    let t = d - k as f32;
    bilinear(sizes[k], k, uv, &((Dual::c(1.0) - t) * *pw), l, sink);
    bilinear(sizes[k + 1], k + 1, uv, &(t * *pw), l, sink);
}
