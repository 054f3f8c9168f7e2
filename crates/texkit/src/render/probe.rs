//! What a pixel sees: the texture coordinate and its derivatives (exact or
//! the quad's, as the scene's output says) of
//! the nearest surface at chosen pixels (the CLI's and the playground's
//! footprint overlays).

use glam::Vec2;

use super::check::check;
use super::setup::{setup, DrawTriangle};
use crate::error::Result;
use crate::raster::interp::At;
use crate::scene::Scene;
use crate::texture::TexCoord;

/// What the renderer sees through pixel (column, row) = `pixels[k]` at its
/// centre: the uv of the visible surface and its screen derivatives
/// (as the base-colour lookup receives them at `spp` 1), or `None` where
/// no surface covers the centre.
pub fn probe(scene: &Scene, pixels: &[(u32, u32)]) -> Result<Vec<Option<TexCoord>>> {
    let mut s = scene.clone();
    s.output.spp = 1;
    check(&s)?;
    let view = s.camera.view(s.output.width, s.output.height)?;
    let triangles = setup(&s, &view)?;
    Ok(pixels
        .iter()
        .map(|&(i, j)| {
            let (i, j) = (i64::from(i), i64::from(j));
            let (x, y) = (i as f64 + 0.5, j as f64 + 0.5);
            let mut best: Option<(f64, &DrawTriangle)> = None;
            for t in &triangles {
                if !(t.scan.rows.0..=t.scan.rows.1).contains(&j) {
                    continue;
                }
                let (a, b) = t.scan.span(j);
                let q = t.planes.depth.at(x, y);
                if (a..=b).contains(&i) && best.is_none_or(|(d, _)| q > d) {
                    best = Some((q, t));
                }
            }
            best.map(|(_, t)| {
                let at = At::new(&t.planes, x, y, s.output.derivatives);
                let (u, dudx, dudy) = at.attr(&t.planes, 0);
                let (v, dvdx, dvdy) = at.attr(&t.planes, 1);
                TexCoord::new(
                    Vec2::new(u as f32, v as f32),
                    Vec2::new(dudx as f32, dvdx as f32),
                    Vec2::new(dudy as f32, dvdy as f32),
                )
            })
        })
        .collect())
}
