//! The taps of nearest and bilinear (`texture/lookup.rs`): nearest reads
//! texel (floor(u W), floor(v H)) with weight 1, so only its texels have a
//! gradient; bilinear blends the four texels around (u W - 0.5, v H - 0.5),
//! its weights' derivatives those of the cell containing the point (at a
//! texel centre, the cell to the right and below).

use super::dual::{Dual, Dual2};
use super::{Lookup, Sink};
use crate::texture::cube_face::texel_index;
use crate::texture::lookup::{floor_i32, COORD_LIMIT};
use crate::texture::wrap::remap;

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
    if let Some(face) = l.face {
        // The face's texel under uv, uv clamped to the face.
        let (x, y) = (texel_index(l.uv.x.v, w), texel_index(l.uv.y.v, w));
        sink.tap(0, x, face as u32 * w + y, 1.0);
        return;
    }
    let i = floor_i32(texel_space(l.uv.x, w).v);
    let j = floor_i32(texel_space(l.uv.y, h).v);
    if let (Some(x), Some(y)) = (remap(i, w, l.opts.wrap.u), remap(j, h, l.opts.wrap.v)) {
        sink.tap(0, x, y, 1.0);
    }
}

/// The tap of texel index (i, j) of level `k` with weight `w`; returns
/// <dy, texel>. 2D levels wrap each axis; a cube's taps past an edge read
/// other faces (one branch a tap, predicted: the lookups of a call are
/// alike).
#[inline(always)]
fn tap_at(
    size: (u32, u32),
    k: usize,
    i: i32,
    j: i32,
    w: f32,
    l: &Lookup,
    sink: &mut impl Sink,
) -> f32 {
    let wrap = l.opts.wrap;
    match l.face {
        None => match (remap(i, size.0, wrap.u), remap(j, size.1, wrap.v)) {
            (Some(x), Some(y)) => sink.tap(k, x, y, w),
            _ => 0.0,
        },
        Some(_) => {
            let t = resolve(size, i, j, l);
            let mut g = 0.0;
            for &(x, y, share) in &t.at[..t.len] {
                g += share * sink.tap(k, x, y, w * share);
            }
            g
        }
    }
}

/// The texels (x, y in the stored level, share) that texel index (i, j)
/// of a cube face's level of size `(w, w)` stands for (the neighbouring
/// face's past an edge, three past a corner).
#[inline(always)]
fn resolve((w, _): (u32, u32), i: i32, j: i32, l: &Lookup) -> Texels {
    super::cube::resolve(l.face.unwrap_or(0), w, i, j)
}

/// Up to three texels with their shares of one tap.
#[derive(Clone, Copy)]
pub(super) struct Texels {
    pub(super) at: [(u32, u32, f32); 3],
    pub(super) len: usize,
}

impl Texels {
    #[inline(always)]
    pub(super) fn one(x: u32, y: u32) -> Texels {
        Texels {
            at: [(x, y, 1.0); 3],
            len: 1,
        }
    }
}

/// Bilinear on level `k` of size `(w, h)` at `uv`, every weight times `pw`:
/// the taps, and the parameter gradient through uv and `pw`.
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
    let [sx, sy, b] = taps((w, h), k, x.v, y.v, pw.v, l, sink);
    // d/dθ = pw (Sx dx/dθ + Sy dy/dθ) + B dpw/dθ.
    let (sx, sy) = (sx * pw.v, sy * pw.v);
    sink.add(&std::array::from_fn(|i| {
        sx * x.d[i] + sy * y.d[i] + b * pw.d[i]
    }));
}

/// The four taps around texel-space (x, y) on level `k`, weights times
/// `pw`; returns the sums over them of d(weight)/dx <dy, texel>,
/// d(weight)/dy <dy, texel> and weight <dy, texel>, `pw` left out.
#[inline(always)]
fn taps(
    size: (u32, u32),
    k: usize,
    x: f32,
    y: f32,
    pw: f32,
    l: &Lookup,
    sink: &mut impl Sink,
) -> [f32; 3] {
    let (i, j) = (floor_i32(x), floor_i32(y));
    let (fx, fy) = (x - i as f32, y - j as f32);
    let (gx, gy) = (1.0 - fx, 1.0 - fy);
    let mut at = |i: i32, j: i32, wt: f32| tap_at(size, k, i, j, wt * pw, l, sink);
    let g00 = at(i, j, gx * gy);
    let g10 = at(i + 1, j, fx * gy);
    let g01 = at(i, j + 1, gx * fy);
    let g11 = at(i + 1, j + 1, fx * fy);
    [
        gy * (g10 - g00) + fy * (g11 - g01),
        gx * (g01 - g00) + fx * (g11 - g10),
        gy * (gx * g00 + fx * g10) + fy * (gx * g01 + fx * g11),
    ]
}
