//! The inverse warp: each output pixel centre mapped back through M^-1
//! and looked up with a texture filter, the exact Jacobian of the inverse
//! mapping as its footprint (the approach the seed recommends).

use glam::{DMat3, DVec2};
use rayon::prelude::*;

use super::check;
use crate::color::Rgba;
use crate::error::Result;
use crate::image::Image;
use crate::texture::{TexCoord, Texture2D};

/// The inverse warp: every output pixel looks the texture up at M^-1 of its
/// centre, with the Jacobian of M^-1 as its footprint. Outside the source
/// the texture's wrap mode applies (border: transparent).
pub fn inverse(tex: &Texture2D, m: DMat3, width: u32, height: u32) -> Result<Image<Rgba>> {
    let pixels = u64::from(width) * u64::from(height);
    // The output (a band of footprints beside it is small).
    let inv = check(&m, width, height, pixels.saturating_mul(16))?;
    let (sw, sh) = (f64::from(tex.width()), f64::from(tex.height()));
    let r = inv.transpose(); // rows of M^-1
    let w = width as usize;
    let mut out = crate::limits::filled(
        w * height as usize,
        Rgba::TRANSPARENT,
        format_args!("a {width} x {height} warp"),
    )?;
    // A band of rows at a time: the footprints of a whole output would take
    // 24 bytes a pixel more than the output itself.
    const BAND: usize = 1 << 16;
    let rows = (BAND / w).max(1);
    let work = crate::progress::Work::new("warp", out.len() as u64);
    out.par_chunks_mut(rows * w)
        .enumerate()
        .try_for_each(|(band, out)| {
            work.add(out.len() as u64);
            let coords: Vec<TexCoord> = (0..out.len())
                .map(|i| {
                    let k = band * rows * w + i;
                    let (x, y) = ((k % w) as f64 + 0.5, (k / w) as f64 + 0.5);
                    let d = r.z_axis.x * x + r.z_axis.y * y + r.z_axis.z;
                    let px = (r.x_axis.x * x + r.x_axis.y * y + r.x_axis.z) / d;
                    let py = (r.y_axis.x * x + r.y_axis.y * y + r.y_axis.z) / d;
                    // Jacobian of (px, py) with respect to (x, y).
                    let jx = DVec2::new(
                        (r.x_axis.x - px * r.z_axis.x) / d,
                        (r.y_axis.x - py * r.z_axis.x) / d,
                    );
                    let jy = DVec2::new(
                        (r.x_axis.y - px * r.z_axis.y) / d,
                        (r.y_axis.y - py * r.z_axis.y) / d,
                    );
                    let s = DVec2::new(sw, sh);
                    TexCoord::new(
                        (DVec2::new(px, py) / s).as_vec2(),
                        (jx / s).as_vec2(),
                        (jy / s).as_vec2(),
                    )
                })
                .collect();
            tex.sample_many(&coords, out)
        })?;
    Image::from_vec(width, height, out)
}
