//! The A-buffer (Carpenter 1984, without the coverage masks: texkit's
//! sub-pixels are its coverage): every fragment of a `mask` or `blend`
//! material is kept per sub-pixel, nearest first, instead of being depth
//! tested; after visibility the ones in front of the nearest opaque surface
//! are shaded and composited front to back, so crossing transparent
//! surfaces come out right whatever order they are drawn in.
//!
//! Bound: `transparency_layers` (default 16) entries a sub-pixel; when more
//! fragments land on one, the nearest are kept (the farther ones are seen
//! through all the kept layers, so the error is at most the kept layers'
//! transmittance times the dropped ones' contribution). The renderer checks
//! that a tile's A-buffer fits in 64 MB before it starts.

use glam::Vec4;

use crate::color::Rgba;

/// Per sub-pixel, up to `layers` (depth 1/w, triangle) entries, nearest
/// (largest 1/w) first.
pub(super) struct ABuffer {
    layers: usize,
    count: Vec<u16>,
    slots: Vec<(f64, u32)>,
}

impl ABuffer {
    /// An empty buffer for `pixels` sub-pixels.
    pub(super) fn new(pixels: usize, layers: usize) -> Self {
        ABuffer {
            layers,
            count: vec![0; pixels],
            slots: vec![(0.0, 0); pixels * layers],
        }
    }

    /// Adds triangle `t` at 1/w `q` to sub-pixel `k`; among equal depths the
    /// first drawn stays in front (deterministic).
    pub(super) fn insert(&mut self, k: usize, q: f64, t: u32) {
        let n = self.count[k] as usize;
        let row = &mut self.slots[k * self.layers..(k + 1) * self.layers];
        let at = row[..n].partition_point(|&(d, _)| d >= q);
        if at == self.layers {
            return;
        }
        let end = n.min(self.layers - 1);
        row.copy_within(at..end, at + 1);
        row[at] = (q, t);
        self.count[k] = (n + 1).min(self.layers) as u16;
    }

    /// Sub-pixel `k`'s entries at or in front of 1/w `depth`, nearest first.
    pub(super) fn in_front(&self, k: usize, depth: f64) -> &[(f64, u32)] {
        let n = self.count[k] as usize;
        let row = &self.slots[k * self.layers..k * self.layers + n];
        &row[..row.partition_point(|&(d, _)| d >= depth)]
    }
}

/// `layers` (straight colour, alpha = opacity), nearest first, over
/// `behind`.
pub(super) fn composite(layers: &[Rgba], behind: Rgba) -> Rgba {
    let mut acc = Vec4::ZERO;
    let mut through = 1.0f32;
    for c in layers {
        let a = c.a.clamp(0.0, 1.0);
        acc += Vec4::new(c.r, c.g, c.b, 1.0) * (a * through);
        through *= 1.0 - a;
        if through == 0.0 {
            break;
        }
    }
    (acc + behind.to_vec4() * through).into()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_the_nearest_layers_in_depth_order() {
        let mut b = ABuffer::new(1, 3);
        for (q, t) in [(0.2, 0), (0.5, 1), (0.1, 2), (0.9, 3), (0.5, 4)] {
            b.insert(0, q, t);
        }
        assert_eq!(b.in_front(0, 0.0), &[(0.9, 3), (0.5, 1), (0.5, 4)]);
        assert_eq!(b.in_front(0, 0.6), &[(0.9, 3)]);
    }

    #[test]
    fn composites_front_to_back() {
        let red = Rgba::new(1.0, 0.0, 0.0, 0.5);
        let blue = Rgba::new(0.0, 0.0, 1.0, 0.5);
        let c = composite(&[red, blue], Rgba::new(0.0, 1.0, 0.0, 1.0));
        assert_eq!(c, Rgba::new(0.5, 0.25, 0.25, 1.0));
    }
}
