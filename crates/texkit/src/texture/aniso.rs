//! Anisotropic filtering by probes along the footprint's major axis, as GPUs
//! and OpenImageIO's TextureSystem do (beyond the seed's section 4.2, which
//! notes that mip-mapping's square footprint blurs oblique views).
//!
//! With the footprint ellipse of [`super::footprint`] in level-0 texels
//! (semi-axes `major` >= `minor`, the lengths of a pixel's footprint along
//! its axes):
//! - the minor axis is widened to at least major / `max_aniso` (default 16);
//! - the level is D = log2(minor): each probe is a trilinear lookup whose
//!   square footprint is the ellipse's width;
//! - n = ceil(ratio) probes (as GPUs take; OpenImageIO's floor(2 ratio - 1)
//!   doubles them for no gain against W1's reference), ratio = major /
//!   minor, at t_k = (k + 1/2) / n - 1/2 of the major axis: they tile the
//!   footprint's length with squares of its width;
//! - probe k has the Gaussian weight exp(-ALPHA (2 t_k)^2), ALPHA = 1.

use std::sync::OnceLock;

use glam::{Vec2, Vec4};

use super::filter::MAX_ANISO_LIMIT;
use super::footprint::texel_ellipse;
use super::lookup::{bilinear_line, texel_space, trilinear_at, Sampling};
use super::source::Source;
use super::texel::Grid;

/// Falloff of the probe weights along the major axis.
const ALPHA: f32 = 1.0;

/// The anisotropic lookup of `uv` with derivatives `dx`, `dy` (finite, uv
/// units).
pub(crate) fn aniso<S: Source + ?Sized>(
    levels: &S,
    uv: Vec2,
    dx: Vec2,
    dy: Vec2,
    s: &Sampling,
) -> Vec4 {
    let base = &levels.level(0);
    let size = Vec2::new(base.width() as f32, base.height() as f32);
    let Some(e) = texel_ellipse(dx, dy, size, 1.0, s.max_aniso) else {
        return trilinear_at(levels, uv, f32::INFINITY, s);
    };
    let d = super::filter::log2(e.minor);
    let n = probe_count(e.ratio());
    if n == 1 {
        return trilinear_at(levels, uv, d, s);
    }
    // The major axis, in uv units: a pixel's footprint along it.
    let axis = e.major_dir * e.major / size;
    let weights = probe_weights(n);
    let on = |k: usize| {
        let l = &levels.level(k);
        let scale = Vec2::new(l.width() as f32, l.height() as f32);
        // The first probe and the step between probes, in the level's texels.
        let first = uv + axis * (0.5 / n as f32 - 0.5);
        let step = axis * scale / n as f32;
        let (x, y) = (
            texel_space(first.x, l.width()) - 0.5,
            texel_space(first.y, l.height()) - 0.5,
        );
        bilinear_line(l, (x, y), (step.x, step.y), weights, s)
    };
    let last = levels.level_count() - 1;
    if d.is_nan() || d <= 0.0 {
        return on(0);
    }
    let d0 = d.floor();
    let k = d0 as usize;
    if k >= last {
        return on(last);
    }
    let t = d - d0;
    on(k) * (1.0 - t) + on(k + 1) * t
}

/// Probes for an axis ratio (at least 1, at most [`MAX_ANISO_LIMIT`]).
pub(crate) fn probe_count(ratio: f32) -> usize {
    if ratio.is_finite() {
        (ratio.ceil() as usize).clamp(1, MAX_ANISO_LIMIT.into())
    } else {
        1
    }
}

/// The normalised Gaussian weights of `n` probes.
pub(crate) fn probe_weights(n: usize) -> &'static [f32] {
    static TABLE: OnceLock<Vec<Vec<f32>>> = OnceLock::new();
    let table = TABLE.get_or_init(|| {
        (0..=usize::from(MAX_ANISO_LIMIT))
            .map(|n| {
                let w: Vec<f32> = (0..n)
                    .map(|k| {
                        let t = (k as f32 + 0.5) / n as f32 - 0.5;
                        (-ALPHA * 4.0 * t * t).exp()
                    })
                    .collect();
                let total: f32 = w.iter().sum();
                w.iter().map(|w| w / total).collect()
            })
            .collect()
    });
    &table[n]
}
