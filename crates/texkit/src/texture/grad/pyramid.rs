//! The mip pyramid of an f32 texture of any channel count, and its
//! adjoint: gradients on every level carried back to level 0 through the
//! transpose of each build step (`texture/downsample.rs`: box, Kaiser,
//! Lanczos), so that a lookup on level k has a gradient with respect to
//! the base texture.
//!
//! [`build`] makes the same levels as the forward pass (`MipMap::from_image`
//! on the channels in groups of four). [`adjoint`] applies, from the top
//! level down, g_k += S_k^T g_(k+1), S_k the step from level k as a
//! separable linear map. The windowed filters clamp their result at zero;
//! their transpose passes the gradient where the unclamped value is >= 0
//! (at exactly zero, the one-sided derivative from above). Each texel's sum
//! is gathered in a fixed order, in parallel over rows: the same bits on
//! any thread count.

use rayon::prelude::*;

use crate::color::Rgba;
use crate::error::Result;
use crate::image::Image;
use crate::texture::downsample::{build as build_levels, Step, Taps};
use crate::texture::mipmap::MipFilter;
use crate::texture::wrap::Wrap2;

use super::{Level, Levels};

/// One level of an f32 pyramid: width, height and texels (`channels` a
/// texel, row by row).
#[derive(Clone, Debug, PartialEq)]
pub struct FloatLevel {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// width x height x channels values.
    pub texels: Vec<f32>,
}

/// Every level of the pyramid over `base` (`width` x `height` texels of
/// `channels` f32), level 0 first: the forward pass's levels.
pub fn build(
    base: &[f32],
    width: u32,
    height: u32,
    channels: usize,
    filter: MipFilter,
    wrap: Wrap2,
) -> Result<Vec<FloatLevel>> {
    let n = width as usize * height as usize;
    assert_eq!(base.len(), n * channels, "the caller checked the size");
    let mut out: Vec<FloatLevel> = Vec::new();
    for g in (0..channels).step_by(4) {
        let k = (channels - g).min(4);
        let texels: Vec<Rgba> = base
            .par_chunks_exact(channels)
            .map(|t| {
                let mut v = [0f32; 4];
                v[..k].copy_from_slice(&t[g..g + k]);
                Rgba::new(v[0], v[1], v[2], v[3])
            })
            .collect();
        let levels = build_levels(Image::from_vec(width, height, texels)?, filter, wrap);
        if out.is_empty() {
            out = levels
                .iter()
                .map(|l| FloatLevel {
                    width: l.width(),
                    height: l.height(),
                    texels: vec![0f32; l.width() as usize * l.height() as usize * channels],
                })
                .collect();
        }
        for (o, l) in out.iter_mut().zip(&levels) {
            o.texels
                .par_chunks_exact_mut(channels)
                .zip(l.texels().par_iter())
                .for_each(|(o, t)| o[g..g + k].copy_from_slice(&t.to_vec4().to_array()[..k]));
        }
    }
    Ok(out)
}

/// For each input index of an axis, the outputs that read it and with
/// what weight, in increasing output order.
fn transpose(taps: &[Taps], n_in: u32) -> Vec<Vec<(u32, f32)>> {
    let mut t = vec![Vec::new(); n_in as usize];
    for (o, taps) in taps.iter().enumerate() {
        for &(i, w) in taps {
            t[i as usize].push((o as u32, w));
        }
    }
    t
}

/// The gradient with respect to level 0 of a function whose gradients on
/// each level of `levels` (the forward levels, from [`build`]) are
/// `grads` (one buffer a level, in each level's shape; fewer than the
/// levels is allowed: the rest are zero).
pub fn adjoint(
    levels: &Levels,
    mut grads: Vec<Vec<f32>>,
    filter: MipFilter,
    wrap: Wrap2,
) -> Vec<f32> {
    let c = levels.channels();
    let levels = levels.levels();
    let top = grads.len().min(levels.len());
    assert!(top > 0, "the caller passes level 0's gradient");
    grads.truncate(top);
    while grads.len() > 1 {
        let g = grads.pop().expect("more than one level");
        let k = grads.len() - 1;
        let (src, dst) = (&levels[k], &levels[k + 1]);
        if filter == MipFilter::Box {
            box_adjoint(
                &g,
                (src.width, src.height),
                (dst.width, dst.height),
                c,
                &mut grads[k],
            );
        } else {
            windowed_adjoint(g, src, c, filter, wrap, &mut grads[k]);
        }
    }
    grads.pop().expect("level 0")
}

/// Adds the box step's transpose of `g` (level k + 1, `nw` x `nh`) to
/// `below` (level k, `w` x `h`): each texel gets a quarter of the gradient
/// of the output texel it is averaged into (two quarters along an axis of
/// one texel, none for an odd last row or column).
fn box_adjoint(g: &[f32], (w, h): (u32, u32), (nw, nh): (u32, u32), c: usize, below: &mut [f32]) {
    let (w, nw) = (w as usize, nw as usize);
    // The output index of an input index along an axis and its count.
    let axis = |i: usize, n: usize, out: usize| -> Option<(usize, f32)> {
        if n == 1 {
            Some((0, 2.0))
        } else {
            (i / 2 < out).then_some((i / 2, 1.0))
        }
    };
    below
        .par_chunks_mut(w * c)
        .enumerate()
        .for_each(|(y, row)| {
            let Some((j, my)) = axis(y, h as usize, nh as usize) else {
                return;
            };
            let src = &g[j * nw * c..][..nw * c];
            for x in 0..w {
                let Some((i, mx)) = axis(x, w, nw) else {
                    continue;
                };
                let s = 0.25 * mx * my;
                for (o, v) in row[x * c..][..c].iter_mut().zip(&src[i * c..][..c]) {
                    *o += s * v;
                }
            }
        });
}

/// Adds the windowed step's transpose of `g` (level k + 1) to `below`
/// (level k, read from `src`).
fn windowed_adjoint(
    mut g: Vec<f32>,
    src: &Level,
    c: usize,
    filter: MipFilter,
    wrap: Wrap2,
    below: &mut [f32],
) {
    let step = Step::new(src.width, src.height, filter, wrap);
    let (tx, ty, _) = step.separable();
    let (w, nw) = (src.width as usize, tx.len());
    // Zero where the forward step clamped its result.
    let v = unclamped(src, &tx, &ty, c);
    for (g, v) in g.iter_mut().zip(&v) {
        if *v < 0.0 {
            *g = 0.0;
        }
    }
    // The vertical pass transposed: the gradient of the horizontal pass's
    // rows (src.height x nw).
    let ty_t = transpose(&ty, src.height);
    let mut mid = vec![0f32; src.height as usize * nw * c];
    mid.par_chunks_mut(nw * c).enumerate().for_each(|(row, m)| {
        for &(j, wt) in &ty_t[row] {
            let gj = &g[j as usize * nw * c..][..nw * c];
            for (m, gj) in m.iter_mut().zip(gj) {
                *m += wt * gj;
            }
        }
    });
    // The horizontal pass transposed.
    let tx_t = transpose(&tx, src.width);
    below
        .par_chunks_mut(w * c)
        .zip(mid.par_chunks(nw * c))
        .for_each(|(row, m)| {
            for (x, taps) in tx_t.iter().enumerate() {
                let o = &mut row[x * c..][..c];
                for &(i, wt) in taps {
                    let mi = &m[i as usize * c..][..c];
                    for (o, mi) in o.iter_mut().zip(mi) {
                        *o += wt * mi;
                    }
                }
            }
        });
}

/// Level k + 1 before the windowed step's clamp at zero, in the forward
/// pass's order of operations (`Step::horizontal`, `Step::vertical`).
fn unclamped(src: &Level, tx: &[Taps], ty: &[Taps], c: usize) -> Vec<f32> {
    let (w, nw) = (src.width as usize, tx.len());
    let mut mid = vec![0f32; src.height as usize * nw * c];
    mid.par_chunks_mut(nw * c).enumerate().for_each(|(y, m)| {
        let row = &src.texels[y * w * c..][..w * c];
        for (i, taps) in tx.iter().enumerate() {
            for &(j, wt) in taps {
                for ch in 0..c {
                    m[i * c + ch] += row[j as usize * c + ch] * wt;
                }
            }
        }
    });
    let mut out = vec![0f32; ty.len() * nw * c];
    out.par_chunks_mut(nw * c).enumerate().for_each(|(y, o)| {
        for &(r, wt) in &ty[y] {
            let m = &mid[r as usize * nw * c..][..nw * c];
            for (o, m) in o.iter_mut().zip(m) {
                *o += m * wt;
            }
        }
    });
    out
}
