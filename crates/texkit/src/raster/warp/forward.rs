//! Texture scanning (the forward warp): each source texel sent to the
//! output pixel its centre maps to, counting the holes it leaves where the
//! map magnifies and the pixels it writes twice where it minifies.

use glam::{DMat3, DVec2};

use super::{apply, check};
use crate::color::Rgba;
use crate::error::Result;
use crate::image::Image;

/// What texture scanning left behind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ForwardStats {
    /// Output pixels inside the warped source that no texel reached.
    pub holes: u64,
    /// Output pixels written by more than one texel.
    pub multiply_written: u64,
    /// Output pixels written at least once.
    pub written: u64,
}

/// Texture scanning: each source texel centre is mapped by M and written to
/// the output pixel it lands in (the last texel wins).
pub fn forward(
    src: &Image<Rgba>,
    m: DMat3,
    width: u32,
    height: u32,
) -> Result<(Image<Rgba>, ForwardStats)> {
    // The output and a count a pixel.
    let pixels = u64::from(width) * u64::from(height);
    let inv = check(&m, width, height, pixels.saturating_mul(20))?;
    let mut out = Image::new(width, height, Rgba::TRANSPARENT)?;
    let mut count = vec![0u32; width as usize * height as usize];
    for j in 0..src.height() {
        for i in 0..src.width() {
            let Some(p) = apply(&m, DVec2::new(f64::from(i) + 0.5, f64::from(j) + 0.5)) else {
                continue;
            };
            let (x, y) = (p.x.floor(), p.y.floor());
            if x >= 0.0 && y >= 0.0 && x < f64::from(width) && y < f64::from(height) {
                let (x, y) = (x as u32, y as u32);
                out.set(x, y, src.get(i, j));
                count[(y * width + x) as usize] += 1;
            }
        }
    }
    let mut stats = ForwardStats::default();
    let (sw, sh) = (f64::from(src.width()), f64::from(src.height()));
    for (k, &c) in count.iter().enumerate() {
        let centre = DVec2::new(
            (k % width as usize) as f64 + 0.5,
            (k / width as usize) as f64 + 0.5,
        );
        match c {
            0 => {
                // A hole if the pixel's centre maps back inside the source.
                if let Some(p) = apply(&inv, centre) {
                    if p.x >= 0.0 && p.y >= 0.0 && p.x < sw && p.y < sh {
                        stats.holes += 1;
                    }
                }
            }
            1 => stats.written += 1,
            _ => {
                stats.written += 1;
                stats.multiply_written += 1;
            }
        }
    }
    Ok((out, stats))
}
