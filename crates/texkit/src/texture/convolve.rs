//! Direct convolution (seed section 4.1, Figure 21): the average of the
//! texture over the pixel's footprint on level 0, with bilinear
//! reconstruction. Slow and exact; the reference the fast filters are
//! judged against.
//!
//! The footprint is uv + dx p.x + dy p.y for p in the pixel's square
//! [-1/2, 1/2]^2 (`footprint = parallelogram`, default) or its inscribed
//! disc |p| <= 1/2 (`ellipse`). The average is a midpoint quadrature on a
//! grid over p with at least [`SAMPLES_PER_TEXEL`] points per texel along
//! each side of the footprint, and at most [`MAX_SAMPLES`] points in all
//! (beyond that the grid is coarsened evenly).

use glam::{Vec2, Vec4};

use super::filter::Footprint;
use super::lookup::{bilinear, Sampling};
use super::texel::Grid;

/// Quadrature points per texel along each side of the footprint.
pub const SAMPLES_PER_TEXEL: f32 = 4.0;
/// The most quadrature points of one lookup.
pub const MAX_SAMPLES: usize = 1 << 16;

/// The direct convolution of `uv` with derivatives `dx`, `dy` (finite, uv
/// units).
pub(crate) fn convolve<G: Grid>(level: &G, uv: Vec2, dx: Vec2, dy: Vec2, s: &Sampling) -> Vec4 {
    let size = Vec2::new(level.width() as f32, level.height() as f32);
    let side = |d: Vec2| {
        let n = ((d * size).length() * SAMPLES_PER_TEXEL).ceil();
        if n.is_finite() {
            n.max(1.0)
        } else {
            f32::MAX
        }
    };
    let (mut nx, mut ny) = (side(dx), side(dy));
    let total = nx * ny;
    if total > MAX_SAMPLES as f32 {
        let k = (MAX_SAMPLES as f32 / total).sqrt();
        // Either side may fall below one point; the other then takes the rest.
        nx = (nx * k).clamp(1.0, MAX_SAMPLES as f32);
        ny = (ny * k).clamp(1.0, MAX_SAMPLES as f32);
        nx = nx.min((MAX_SAMPLES as f32 / ny).floor()).max(1.0);
        ny = ny.min((MAX_SAMPLES as f32 / nx).floor()).max(1.0);
    }
    let (nx, ny) = (nx as usize, ny as usize);
    let ellipse = s.footprint == Footprint::Ellipse;
    let mut sum = Vec4::ZERO;
    let mut count = 0u32;
    for j in 0..ny {
        let py = (j as f32 + 0.5) / ny as f32 - 0.5;
        for i in 0..nx {
            let px = (i as f32 + 0.5) / nx as f32 - 0.5;
            if ellipse && px * px + py * py > 0.25 {
                continue;
            }
            sum += bilinear(level, uv + dx * px + dy * py, s);
            count += 1;
        }
    }
    if count == 0 {
        bilinear(level, uv, s)
    } else {
        sum / count as f32
    }
}
