//! The taps of nearest and bilinear (`texture/lookup.rs`): nearest reads
//! texel (floor(u W), floor(v H)) with weight 1, so only its texels have a
//! gradient; bilinear blends the four texels around (u W - 0.5, v H - 0.5),
//! its weights' derivatives those of the cell containing the point (at a
//! texel centre, the cell to the right and below).

use super::dual::{Dual, Dual2};
use super::{Lookup, Sink};
use crate::texture::lookup::{floor_i32, COORD_LIMIT};
use crate::texture::wrap::{remap, Wrap2};

/// `t` (uv) in texels of an axis of `n`: `t n`, clamped to the forward
/// passes' [`COORD_LIMIT`] (no derivative where the clamp is in force).
#[inline(always)]
pub(super) fn texel_space(t: Dual, n: u32) -> Dual {
    let s = t * n as f32;
    if s.v.abs() > COORD_LIMIT {
        Dual::c(s.v.clamp(-COORD_LIMIT, COORD_LIMIT))
    } else {
        s
    }
}

/// Nearest on level 0 of size `(w, h)`.
pub(super) fn nearest((w, h): (u32, u32), l: &Lookup, sink: &mut impl Sink) {
    let i = floor_i32(texel_space(l.uv.x, w).v);
    let j = floor_i32(texel_space(l.uv.y, h).v);
    if let (Some(x), Some(y)) = (remap(i, w, l.opts.wrap.u), remap(j, h, l.opts.wrap.v)) {
        sink.tap(0, x, y, &Dual::c(1.0));
    }
}

/// Bilinear on level `k` of size `(w, h)` at `uv`, every weight times `pw`.
#[inline]
pub(super) fn bilinear(
    (w, h): (u32, u32),
    k: usize,
    uv: Dual2,
    pw: &Dual,
    l: &Lookup,
    sink: &mut impl Sink,
) {
    let x = texel_space(uv.x, w) - 0.5;
    let y = texel_space(uv.y, h) - 0.5;
    bilinear_texel((w, h), k, Dual2::new(x, y), pw, l.opts.wrap, sink);
}

/// Bilinear at texel-space `p` = (u W - 0.5, v H - 0.5) on level `k`.
#[inline]
pub(super) fn bilinear_texel(
    (w, h): (u32, u32),
    k: usize,
    p: Dual2,
    pw: &Dual,
    wrap: Wrap2,
    sink: &mut impl Sink,
) {
    let (i, j) = (floor_i32(p.x.v), floor_i32(p.y.v));
    let fx = p.x - i as f32;
    let fy = p.y - j as f32;
    let (gx, gy) = (Dual::c(1.0) - fx, Dual::c(1.0) - fy);
    let (x0, x1) = (remap(i, w, wrap.u), remap(i + 1, w, wrap.u));
    let (y0, y1) = (remap(j, h, wrap.v), remap(j + 1, h, wrap.v));
    let wy0 = gy * *pw;
    let wy1 = fy * *pw;
    for (x, wx) in [(x0, gx), (x1, fx)] {
        let Some(x) = x else { continue };
        if let Some(y) = y0 {
            sink.tap(k, x, y, &(wx * wy0));
        }
        if let Some(y) = y1 {
            sink.tap(k, x, y, &(wx * wy1));
        }
    }
}
