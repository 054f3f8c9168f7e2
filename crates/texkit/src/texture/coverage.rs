//! Alpha testing with coverage-preserving mip maps (Castano 2010,
//! "Computing alpha mipmaps"; beyond the seed): an alpha test at `cutoff`
//! keeps a fraction of each level's texels, and plain averaging thins
//! cutouts (foliage, fences) level by level until they vanish.
//! [`MipMap::with_preserved_coverage`] scales levels 1 and up so that each
//! keeps level 0's fraction. Parameters: the component `c` tested (alpha
//! is 3) and `cutoff` (the scene files' `alpha_cutoff`, default 0.5).

use super::mipmap::{Levels, MipMap};
use std::sync::OnceLock;

use crate::error::{Error, Result};
use crate::image::Image;

impl MipMap {
    /// The fraction of level `k`'s texels whose component `c` (0 = red to
    /// 3 = alpha) is at least `cutoff`: what an alpha test at `cutoff`
    /// keeps on that level.
    #[must_use]
    pub fn coverage(&self, k: usize, c: usize, cutoff: f32) -> f64 {
        let values = self.component(k, c);
        values.iter().filter(|&&v| v >= cutoff).count() as f64 / values.len() as f64
    }

    fn component(&self, k: usize, c: usize) -> Vec<f32> {
        let k = k.min(self.level_count() - 1);
        match &self.levels {
            Levels::Unorm16(l) => l[k]
                .texels()
                .iter()
                .map(|t| f32::from(t[c]) / 65535.0)
                .collect(),
            Levels::Bytes(b) if k == 0 => b
                .base
                .texels()
                .iter()
                .map(|t| f32::from(u16::from(t[c]) * 257) / 65535.0)
                .collect(),
            Levels::Bytes(b) => b.above[k - 1]
                .texels()
                .iter()
                .map(|t| f32::from(t[c]) / 65535.0)
                .collect(),
            Levels::Float(l) => l[k].texels().iter().map(|t| t.to_vec4()[c]).collect(),
            Levels::Cached(_) => self
                .level(k)
                .texels()
                .iter()
                .map(|t| t.to_vec4()[c])
                .collect(),
        }
    }

    /// A copy whose levels 1 and up scale component `c` so that an alpha
    /// test at `cutoff` keeps as many texels on every level as on level 0
    /// (Castano 2010, "Computing alpha mipmaps"): without it, averaging
    /// thins cutouts (foliage, fences) until they vanish in the distance.
    /// The scale of level k is cutoff / t_k, t_k the value exceeded by
    /// level 0's coverage fraction of level k's texels; results clamp to 1.
    pub fn with_preserved_coverage(&self, c: usize, cutoff: f32) -> Result<MipMap> {
        if c > 3 || !(cutoff > 0.0 && cutoff <= 1.0) {
            return Err(Error::invalid(
                "alpha coverage",
                format!("component {c}, cutoff {cutoff}; expected component 0 to 3 and a cutoff in (0, 1]"),
            ));
        }
        if self.is_cached() {
            return Err(Error::invalid(
                "alpha coverage",
                "a texture read through the tile cache cannot be rescaled; rebuild its file instead",
            ));
        }
        let target = self.coverage(0, c, cutoff);
        let scales: Vec<f32> = (0..self.level_count())
            .map(|k| {
                if k == 0 {
                    return 1.0;
                }
                let mut v = self.component(k, c);
                let keep = (target * v.len() as f64).round() as usize;
                v.sort_unstable_by(|a, b| b.total_cmp(a));
                match keep {
                    0 => {
                        // Keep none: the largest just below the cutoff.
                        if v[0] >= cutoff {
                            cutoff * 0.999 / v[0]
                        } else {
                            1.0
                        }
                    }
                    n => {
                        let t = v[n.min(v.len()) - 1];
                        if t > 0.0 {
                            cutoff / t
                        } else {
                            1.0
                        }
                    }
                }
            })
            .collect();
        let mut out = self.clone();
        out.sat = OnceLock::new();
        let scale16 = |levels: &mut [Image<[u16; 4]>], scales: &[f32]| {
            for (level, &s) in levels.iter_mut().zip(scales) {
                if s != 1.0 {
                    let scale = |v: u16| (f32::from(v) * s).round().min(65535.0) as u16;
                    level
                        .texels_mut()
                        .iter_mut()
                        .for_each(|t| t[c] = scale(t[c]));
                }
            }
        };
        match &mut out.levels {
            Levels::Unorm16(l) => scale16(l, &scales),
            // Level 0's scale is 1: its bytes (and their widened copy) stay.
            Levels::Bytes(b) => scale16(&mut b.above, &scales[1..]),
            Levels::Float(l) => {
                for (level, &s) in l.iter_mut().zip(&scales) {
                    if s != 1.0 {
                        level.texels_mut().iter_mut().for_each(|t| {
                            let v = match c {
                                0 => &mut t.r,
                                1 => &mut t.g,
                                2 => &mut t.b,
                                _ => &mut t.a,
                            };
                            *v = (*v * s).min(1.0);
                        });
                    }
                }
            }
            Levels::Cached(_) => unreachable!("refused above"),
        }
        Ok(out)
    }
}
