//! Horizon mapping (Max 1988; Sloan & Cohen 2000, seed section 2.5): bump
//! mapping that also shadows.
//!
//! For every texel of the height field (its first mip level of at most
//! 512 texels a side) and each of 8 azimuths phi_k = k 45 degrees in uv
//! space (u right, v down), the horizon is the largest elevation
//! atan(k (h(q) - h(p)) / |q - p|) over the texels q up to `RADIUS` texels
//! away in that direction (heights in texture-space units, k =
//! `height_scale`; never below 0). The eight angles, over pi / 2, fill two
//! RGBA float textures with the height's wrap modes, filtered like any
//! texture with the fragment's footprint.
//!
//! Shading: the light's azimuth in texture space picks the two nearest
//! horizons, blended linearly; the light's elevation e against that horizon
//! hz gives clamp((e - hz) / `SOFTNESS` + 1/2, 0, 1), so light just above
//! the horizon is partly blocked and just below partly seen (a soft edge
//! rather than a hard terminator).

use std::f32::consts::{FRAC_PI_2, FRAC_PI_4};

use glam::{Vec2, Vec3};

use crate::color::Rgba;
use crate::error::Result;
use crate::image::Image;
use crate::texture::{remap, TexCoord, Texture2D};

/// Texels a horizon search walks in each direction, at most.
pub const RADIUS: u32 = 128;
/// Largest side of the level the horizons are computed on.
pub const MAX_SIDE: u32 = 512;
/// Width of the soft shadow edge, in radians of light elevation.
pub const SOFTNESS: f32 = 0.1;

/// Eight horizon angles a texel, in two textures.
#[derive(Clone, Debug)]
pub struct HorizonMap {
    textures: [Texture2D; 2],
}

impl HorizonMap {
    /// The horizons of `height` (R channel) for depth `height_scale`.
    pub fn build(height: &Texture2D, height_scale: f32) -> Result<Self> {
        let mip = height.mipmap();
        let level = (0..mip.level_count())
            .find(|&k| {
                let (w, h) = mip.level_size(k);
                w.max(h) <= MAX_SIDE
            })
            .unwrap_or(mip.level_count() - 1);
        let img = mip.level(level);
        let (w, h) = (img.width(), img.height());
        let wrap = height.wrap();
        let at = |x: i64, y: i64| -> Option<f32> {
            let (i, j) = (remap(x as i32, w, wrap.u)?, remap(y as i32, h, wrap.v)?);
            Some(img.get(i, j).r)
        };
        let radius = i64::from(RADIUS.min(w.max(h)));
        let angles = |x: u32, y: u32| -> [f32; 8] {
            let h0 = img.get(x, y).r;
            std::array::from_fn(|k| {
                let (s, c) = (k as f32 * FRAC_PI_4).sin_cos();
                // Unit steps along the axis that moves most.
                let step = 1.0 / c.abs().max(s.abs());
                let mut best = 0f32;
                for r in 1..=radius {
                    let d = r as f32 * step;
                    let (qx, qy) = (x as f32 + c * d, y as f32 + s * d);
                    let Some(hq) = at(qx.round() as i64, qy.round() as i64) else {
                        continue;
                    };
                    let dist = Vec2::new(c * d / w as f32, s * d / h as f32).length();
                    best = best.max(height_scale * (hq - h0) / dist);
                }
                best.atan() / FRAC_PI_2
            })
        };
        let all: Vec<[f32; 8]> = {
            use rayon::prelude::*;
            (0..w * h)
                .into_par_iter()
                .map(|k| angles(k % w, k / w))
                .collect()
        };
        let half = |o: usize| {
            Image::from_fn(w, h, |x, y| {
                let a = all[(y * w + x) as usize];
                Rgba::new(a[o], a[o + 1], a[o + 2], a[o + 3])
            })
            .and_then(|img| {
                Ok(Texture2D::from_image(img)?
                    .with_wrap(wrap)
                    .with_filter(height.filter()))
            })
        };
        Ok(HorizonMap {
            textures: [half(0)?, half(4)?],
        })
    }

    /// The horizon elevation (radians) in azimuth `phi` (radians, in uv
    /// space) at a lookup.
    #[must_use]
    pub fn horizon(&self, at: TexCoord, phi: f32) -> f32 {
        let a = self.textures[0].sample(at).to_vec4();
        let b = self.textures[1].sample(at).to_vec4();
        let all = [a.x, a.y, a.z, a.w, b.x, b.y, b.z, b.w];
        let x = (phi / FRAC_PI_4).rem_euclid(8.0);
        let k = (x.floor() as usize).min(7);
        let t = x - k as f32;
        (all[k] * (1.0 - t) + all[(k + 1) % 8] * t) * FRAC_PI_2
    }

    /// How much of a light in texture-space direction `light` reaches the
    /// lookup: 0 below its horizon, 1 above, a soft edge between.
    #[must_use]
    pub fn visibility(&self, at: TexCoord, light: Vec3) -> f32 {
        let flat = light.truncate();
        let e = light.z.atan2(flat.length());
        let hz = self.horizon(at, flat.y.atan2(flat.x));
        ((e - hz) / SOFTNESS + 0.5).clamp(0.0, 1.0)
    }

    /// The two textures (azimuths 0-3 and 4-7 in R, G, B, A).
    #[must_use]
    pub fn textures(&self) -> &[Texture2D; 2] {
        &self.textures
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::{Filter, WrapMode};

    #[test]
    fn horizons_of_a_single_spike() {
        // A flat field of 0 with one texel of height 1 at (32, 32), 64 x 64.
        let img = Image::from_fn(64, 64, |x, y| {
            let v = if (x, y) == (32, 32) { 1.0 } else { 0.0 };
            Rgba::new(v, v, v, 1.0)
        })
        .unwrap();
        let tex = Texture2D::from_image(img)
            .unwrap()
            .with_wrap(WrapMode::Clamp)
            .with_filter(Filter::Nearest);
        let k = 0.1;
        let map = HorizonMap::build(&tex, k).unwrap();
        let at = |x: u32, y: u32| TexCoord::point((x as f32 + 0.5) / 64.0, (y as f32 + 0.5) / 64.0);
        // From (22, 32), ten texels left of the spike, looking +u (phi 0):
        // atan(k / (10 / 64)).
        let want = (k / (10.0 / 64.0)).atan();
        assert!((map.horizon(at(22, 32), 0.0) - want).abs() < 1e-5);
        // Looking away from it: flat, 0.
        assert!(map.horizon(at(22, 32), std::f32::consts::PI).abs() < 1e-6);
        // Along the diagonal: from (27, 27) the spike is 5 sqrt 2 texels away.
        let want = (k / (5.0 * 2f32.sqrt() / 64.0)).atan();
        assert!((map.horizon(at(27, 27), FRAC_PI_4) - want).abs() < 1e-5);
        // The spike itself sees no horizon.
        assert!(map.horizon(at(32, 32), 1.0).abs() < 1e-6);
    }
}
