//! The visibility pass of a tile: for each sub-pixel the nearest opaque
//! surface (largest 1/w) and its triangle, from exact scanline spans and
//! the depth test along each span; mask and blend materials go to the
//! A-buffer instead (colour renders only).

use super::frame::{Aov, Rect};
use super::layers::ABuffer;
use super::setup::DrawTriangle;
use crate::raster::depth::depth_span;
use crate::scene::Scene;

/// The visibility buffer's "no triangle".
pub(super) const NONE: u32 = u32::MAX;

/// A tile's visibility buffers, one entry a sub-pixel, row-major.
pub(super) struct Visibility {
    /// 1/w of the nearest opaque surface (0 where there is none).
    pub(super) depth: Vec<f64>,
    /// Its triangle, or [`NONE`].
    pub(super) id: Vec<u32>,
    /// Layered (mask and blend) fragments, when the tile has any.
    pub(super) abuf: Option<ABuffer>,
}

impl Visibility {
    /// Draws the tile's triangles (`bin`, scene order) into `rect`.
    pub(super) fn of(
        scene: &Scene,
        triangles: &[DrawTriangle],
        bin: &[u32],
        rect: &Rect,
        aov: Aov,
    ) -> Self {
        let (sx0, sy0, sw, sh) = (rect.sx0, rect.sy0, rect.sw, rect.sh);
        let mut depth = vec![0f64; (sw * sh) as usize];
        let mut id = vec![NONE; (sw * sh) as usize];
        let layered: Vec<bool> = scene
            .materials
            .iter()
            .map(|m| aov == Aov::Color && m.is_layered())
            .collect();
        let mut abuf = bin
            .iter()
            .any(|&t| layered[triangles[t as usize].material as usize])
            .then(|| {
                ABuffer::new(
                    (sw * sh) as usize,
                    scene.output.transparency_layers as usize,
                )
            });
        for &t in bin {
            let tri = &triangles[t as usize];
            let mut layers = abuf.as_mut().filter(|_| layered[tri.material as usize]);
            let rows = (tri.scan.rows.0.max(sy0), tri.scan.rows.1.min(sy0 + sh - 1));
            for (j, a, b) in tri.scan.spans(rows.0, rows.1) {
                let (a, b) = (a.max(sx0), b.min(sx0 + sw - 1));
                if a > b {
                    continue;
                }
                let yc = j as f64 + 0.5;
                let start = ((j - sy0) * sw + (a - sx0)) as usize;
                let span = start..start + (b - a + 1) as usize;
                if let Some(l) = layers.as_mut() {
                    for (k, i) in span.zip(a..=b) {
                        l.insert(k, tri.planes.depth.at(i as f64 + 0.5, yc), t);
                    }
                } else {
                    depth_span(
                        &tri.planes.depth,
                        a,
                        yc,
                        &mut depth[span.clone()],
                        &mut id[span],
                        t,
                    );
                }
            }
        }
        Visibility { depth, id, abuf }
    }
}
