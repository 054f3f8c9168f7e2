//! Lookups straight from a caller's texels: nearest and bilinear on a
//! row-major f32 array of any number of channels, read in place (no copy,
//! no pyramid) through the scalar definitions of `lookup.rs` (a
//! `Grid` over the slice, four channels at a time). This is
//! nvdiffrast's `texture()` in its `nearest` and `linear` modes, where the
//! texture is a training parameter that changes on every step, so a copy
//! or a cache keyed on the array would cost a copy a call or go stale.
//!
//! Conventions are the library's: texel centres at (i + 0.5) / W, the wrap
//! modes of [`Wrap2`], `border` for border wrap and non-finite uv.

use glam::{Vec2, Vec4};
use rayon::prelude::*;

use super::filter::{Filter, Footprint, LodRule};
use super::lookup::{bilinear, nearest, Sampling};
use super::texel::Grid;
use super::wrap::Wrap2;
use crate::color::Rgba;
use crate::error::{Error, Result};

/// A caller's texels: `height` rows of `width` texels of `channels` f32.
#[derive(Clone, Copy, Debug)]
pub struct TexelSlice<'a> {
    data: &'a [f32],
    width: u32,
    height: u32,
    channels: usize,
}

impl<'a> TexelSlice<'a> {
    /// `data` as `width` x `height` texels of `channels` values, row-major.
    pub fn new(data: &'a [f32], width: u32, height: u32, channels: usize) -> Result<Self> {
        let n = width as usize * height as usize * channels;
        if width == 0 || height == 0 || channels == 0 || data.len() != n {
            return Err(Error::invalid(
                "texels",
                format!(
                    "{} values for {width} x {height} texels of {channels} channels; expected {n}, all sides at least 1",
                    data.len()
                ),
            ));
        }
        Ok(TexelSlice {
            data,
            width,
            height,
            channels,
        })
    }
}

/// Channels `first` .. `first + 4` of each texel (zeros past the last).
struct Four<'s, 'a> {
    s: &'s TexelSlice<'a>,
    first: usize,
}

impl Grid for Four<'_, '_> {
    type T = Rgba;
    #[inline(always)]
    fn width(&self) -> u32 {
        self.s.width
    }
    #[inline(always)]
    fn height(&self) -> u32 {
        self.s.height
    }
    #[inline(always)]
    fn texel(&self, x: u32, y: u32) -> Rgba {
        let c = self.s.channels;
        let at = (y as usize * self.s.width as usize + x as usize) * c + self.first;
        // A whole group of four: one fixed-size read (the variable-length
        // copy below, for a last group of fewer, made `linear` calls of
        // texkit.texture 1.2-1.3x slower; PERFORMANCE.md).
        if let Some(t) = self.s.data.get(at..at + 4).filter(|_| c - self.first >= 4) {
            return Rgba::new(t[0], t[1], t[2], t[3]);
        }
        let mut v = [0.0f32; 4];
        let k = (c - self.first).min(4);
        v[..k].copy_from_slice(&self.s.data[at..at + k]);
        Rgba::from(v)
    }
}

/// Looks `tex` up at each (u, v) pair of `uv` with `filter` (nearest or
/// bilinear), writing `channels` values a lookup into `out`
/// (`uv.len() / 2 * channels`).
pub fn sample_slice(
    tex: &TexelSlice<'_>,
    uv: &[f32],
    filter: Filter,
    wrap: Wrap2,
    border: Vec4,
    out: &mut [f32],
) -> Result<()> {
    let c = tex.channels;
    let n = uv.len() / 2;
    if out.len() != n * c || uv.len() % 2 != 0 {
        return Err(Error::invalid(
            "output",
            format!(
                "{} values for {} uv values ({n} lookups) of {c} channels; expected {} and an even count",
                out.len(),
                uv.len(),
                n * c
            ),
        ));
    }
    let near = match filter {
        Filter::Nearest => true,
        Filter::Bilinear => false,
        other => {
            return Err(Error::invalid(
                "filter",
                format!("{other} on borrowed texels; expected nearest or bilinear (build a Texture2D for the mip-mapped filters)"),
            ))
        }
    };
    let s = Sampling {
        wrap,
        border,
        lod: LodRule::default(),
        max_aniso: 1.0,
        footprint: Footprint::default(),
    };
    let groups: Vec<Four> = (0..c)
        .step_by(4)
        .map(|first| Four { s: tex, first })
        .collect();
    out.par_chunks_mut(c * 256)
        .zip(uv.par_chunks(2 * 256))
        .for_each(|(o, uv)| {
            for (o, p) in o.chunks_exact_mut(c).zip(uv.chunks_exact(2)) {
                let p = Vec2::new(p[0], p[1]);
                for g in &groups {
                    let v = if near {
                        nearest(g, p, &s)
                    } else {
                        bilinear(g, p, &s)
                    }
                    .to_array();
                    let k = (c - g.first).min(4);
                    o[g.first..g.first + k].copy_from_slice(&v[..k]);
                }
            }
        });
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::Image;
    use crate::texture::{MipFilter, MipMap, TexCoord, Texture2D, WrapMode};

    #[test]
    fn borrowed_lookups_equal_a_texture_of_the_same_texels() {
        // Six channels: groups of four and two; odd sizes.
        let (w, h, c) = (13u32, 7u32, 6usize);
        let data: Vec<f32> = (0..w as usize * h as usize * c)
            .map(|i| ((i * 7919) % 101) as f32 / 100.0)
            .collect();
        let tex = TexelSlice::new(&data, w, h, c).unwrap();
        let uv: Vec<Vec2> = (0..200)
            .map(|i| Vec2::new(i as f32 * 0.037 - 1.3, i as f32 * 0.051 - 2.1))
            .chain([Vec2::new(f32::NAN, 0.5)])
            .collect();
        for filter in [Filter::Nearest, Filter::Bilinear] {
            for mode in [
                WrapMode::Repeat,
                WrapMode::Clamp,
                WrapMode::Mirror,
                WrapMode::Border,
            ] {
                let border = Vec4::new(0.1, 0.2, 0.3, 0.4);
                let mut out = vec![0.0; uv.len() * c];
                let flat: Vec<f32> = uv.iter().flat_map(|p| p.to_array()).collect();
                sample_slice(&tex, &flat, filter, Wrap2::both(mode), border, &mut out).unwrap();
                for first in [0usize, 4] {
                    let img = Image::from_fn(w, h, |x, y| {
                        let at = (y * w + x) as usize * c + first;
                        let mut v = [0.0; 4];
                        let k = (c - first).min(4);
                        v[..k].copy_from_slice(&data[at..at + k]);
                        Rgba::from(v)
                    })
                    .unwrap();
                    let t = Texture2D::new(
                        MipMap::from_image(img, MipFilter::Box, Wrap2::both(mode)).unwrap(),
                    )
                    .with_filter(filter)
                    .with_wrap(mode)
                    .with_border(Rgba::from(border.to_array()));
                    // The texture may take its lane form: the core's tolerance.
                    for (i, &p) in uv.iter().enumerate() {
                        let want = t.sample(TexCoord::point(p.x, p.y)).to_array();
                        let k = (c - first).min(4);
                        for j in 0..k {
                            let got = out[i * c + first + j];
                            assert!(
                                (got - want[j]).abs() <= 4e-6,
                                "{filter:?} {mode:?} {p} ch {}: {got} {}",
                                first + j,
                                want[j]
                            );
                        }
                    }
                }
            }
        }
        let mut out = vec![0.0; 6];
        assert!(sample_slice(
            &tex,
            &[0.5, 0.5],
            Filter::Trilinear,
            Wrap2::default(),
            Vec4::ZERO,
            &mut out
        )
        .is_err());
        assert!(TexelSlice::new(&data, w, h + 1, c).is_err());
    }
}
