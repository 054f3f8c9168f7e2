//! The taps of EWA (`texture/ewa.rs`): the footprint ellipse (scale
//! `ELLIPSE_SCALE`, minor axis widened to major / `max_aniso`), level D =
//! log2(minor) blended as trilinear, and on each level every texel centre
//! inside the ellipse plus one texel squared of support, weighted by
//! w(r2) = exp(-ALPHA r2) - exp(-ALPHA) and normalised by the weights'
//! sum (the border's share included).
//!
//! The texel weights are the forward pass's table entries (so the texel
//! gradient is the exact transpose of the forward pass); their derivatives
//! are those of the analytic w, -ALPHA exp(-ALPHA r2) dr2, as the forward
//! pass's table is a step function of r2 with no useful derivative. With
//! `analytic_ewa` the weights are the analytic w too, the function the
//! derivatives are exact for. Which texels are read is piecewise constant.

use super::aniso::DualEllipse;
use super::bilinear::{bilinear, texel_space};
use super::dual::{Dual, Dual2};
use super::trilinear::trilinear_at;
use super::{Lookup, Sink, Sizes};
use crate::texture::ewa::{
    bounding_box_texels, ceil_i32, exp2_neg, weight_index, ALPHA, ELLIPSE_SCALE, MAX_TEXELS,
    WEIGHTS,
};
use crate::texture::footprint::Ellipse;
use crate::texture::lookup::floor_i32;
use crate::texture::wrap::remap;

pub(super) fn ewa(sizes: &Sizes, l: &Lookup, sink: &mut impl Sink) {
    let size = Lookup::size(sizes);
    let last = sizes.len() - 1;
    let one = Dual::c(1.0);
    let lastf = Dual::c(last as f32);
    let Some(e) = DualEllipse::texels(l.dx, l.dy, size, ELLIPSE_SCALE, f32::from(l.opts.max_aniso))
    else {
        return trilinear_at(sizes, l.uv, lastf, &one, l, sink);
    };
    let d = e.minor.log2().max(Dual::c(0.0));
    let mut k = (d.v as usize).min(last);
    let mut t = if k == last {
        Dual::c(0.0)
    } else {
        d - k as f32
    };
    let plain = Ellipse {
        major_dir: glam::Vec2::new(e.dir.x.v, e.dir.y.v),
        major: e.major.v,
        minor: e.minor.v,
    };
    while k < last && bounding_box_texels(&plain, exp2_neg(k)) > MAX_TEXELS {
        k += 1;
        t = Dual::c(0.0);
    }
    if bounding_box_texels(&plain, exp2_neg(k)) > MAX_TEXELS {
        return trilinear_at(sizes, l.uv, lastf, &one, l, sink);
    }
    let a1 = e.dir.mul(e.major);
    let a2 = Dual2::new(-e.dir.y, e.dir.x).mul(e.minor);
    let on = |k: usize, share: Dual, sink: &mut _| {
        let (w, h) = sizes[k];
        let (sx, sy) = (w as f32 / size.x, h as f32 / size.y);
        level(
            sizes[k],
            k,
            l,
            a1.scale(sx, sy),
            a2.scale(sx, sy),
            &share,
            sink,
        );
    };
    if t.v <= 0.0 || k == last {
        on(k, one, sink);
    } else {
        on(k, one - t, sink);
        on(k + 1, t, sink);
    }
}

/// The weighted average over level `k` (size `(w, h)`) of the ellipse
/// with semi-axis vectors `a1`, `a2` (its texels) around the lookup's uv,
/// weights times `share`.
fn level(
    (w, h): (u32, u32),
    k: usize,
    l: &Lookup,
    a1: Dual2,
    a2: Dual2,
    share: &Dual,
    sink: &mut impl Sink,
) {
    // As `LevelEllipse::new`.
    let p = a1.x * a1.x + a2.x * a2.x + 1.0;
    let q = a1.x * a1.y + a2.x * a2.y;
    let r = a1.y * a1.y + a2.y * a2.y + 1.0;
    let det = p * r - q * q;
    let cx = texel_space(l.uv.x, w) - 0.5;
    let cy = texel_space(l.uv.y, h) - 0.5;
    let rows = p.v >= r.v;
    let (a, b, c) = if rows {
        (r / det, q * -2.0 / det, p / det)
    } else {
        (p / det, q * -2.0 / det, r / det)
    };
    let (ci, co) = if rows { (cx, cy) } else { (cy, cx) };
    let extent = if rows { r.v.sqrt() } else { p.v.sqrt() };
    let (inv_2a, kk) = (0.5 / a.v, 4.0 * a.v * c.v - b.v * b.v);
    let (ni, no, mode_i, mode_o) = if rows {
        (w, h, l.opts.wrap.u, l.opts.wrap.v)
    } else {
        (h, w, l.opts.wrap.v, l.opts.wrap.u)
    };
    let mut taps: Vec<(u32, u32, Dual)> = Vec::new();
    let mut total = Dual::c(0.0);
    for j in ceil_i32(co.v - extent)..=floor_i32(co.v + extent) {
        // As `LevelEllipse::chord`.
        let yv = j as f32 - co.v;
        let disc = 4.0 * a.v - kk * yv * yv;
        if disc <= 0.0 {
            continue;
        }
        let (mid, half) = (-b.v * yv * inv_2a, disc.sqrt() * inv_2a);
        let (i0, i1) = (ceil_i32(ci.v + mid - half), floor_i32(ci.v + mid + half));
        let y = Dual::c(j as f32) - co;
        let (by, cyy) = (b * y, c * y * y);
        let outer = remap(j, no, mode_o);
        for i in i0..=i1 {
            let x = Dual::c(i as f32) - ci;
            let r2 = (a * x + by) * x + cyy;
            let wt = weight(r2, l.opts.analytic_ewa);
            total = total + wt;
            if let (Some(o), Some(ii)) = (outer, remap(i, ni, mode_i)) {
                let (tx, ty) = if rows { (ii, o) } else { (o, ii) };
                taps.push((tx, ty, wt));
            }
        }
    }
    if total.v > 0.0 {
        let s = *share / total;
        for (x, y, wt) in &taps {
            sink.tap_dual(k, *x, *y, &(*wt * s));
        }
    } else {
        bilinear((w, h), k, l.uv, share, l, sink);
    }
}

/// A texel's weight at quadratic form `r2`: the table's entry (or the
/// analytic value) with the analytic derivative.
#[inline(always)]
fn weight(r2: Dual, analytic: bool) -> Dual {
    let alpha = ALPHA as f32;
    let e = (-alpha * r2.v).exp();
    let slope = if r2.v < 1.0 { -alpha * e } else { 0.0 };
    let v = if analytic {
        (e - (-alpha).exp()).max(0.0)
    } else {
        WEIGHTS[weight_index(r2.v)]
    };
    Dual {
        v,
        d: r2.d.map(|x| x * slope),
    }
}
