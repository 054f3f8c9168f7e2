//! Mip-mapping (Williams 1983, "Pyramidal parametrics"; seed section 4.2).
//!
//! Level 0 is the texture; level k+1 halves each side of level k (floor,
//! never below 1) down to 1 x 1, so a W x H texture has
//! floor(log2(max(W, H))) + 1 levels. The build filter ([`MipFilter`]):
//!
//! - `box` (default): each texel of level k+1 is the mean of the 2 x 2
//!   texels (2i, 2j) .. (2i+1, 2j+1) of level k, in linear light; an axis of
//!   one texel is not halved, and with an odd size the last row or column
//!   is left out, exactly as the 2 x 2 box defines it.
//! - `kaiser`: a Kaiser-windowed sinc (half-width 3 output texels, alpha 4,
//!   as NVIDIA Texture Tools), separable, honouring the wrap mode at edges.
//! - `lanczos`: Lanczos-3 (sinc(x) sinc(x/3), |x| < 3), separable.
//!
//! The windowed filters keep more detail and alias less than the box; their
//! negative lobes are clamped at zero. Border wrap reads as clamp while
//! building, so the border colour never bleeds into the levels.
//!
//! [`MipMap::packed_storage`] lays the pyramid out as in the seed's Figure 23.

use std::sync::{Arc, OnceLock};

use rayon::prelude::*;

use super::cache::CachedPyramid;
use super::downsample::{build, decode_and_build};
pub use super::downsample::{level_count, MipFilter};
use super::sat::SummedAreaTable;
use super::texel::{srgb8_to_unorm16_table, Texel};
use super::wrap::Wrap2;
#[cfg(test)]
use super::wrap::WrapMode;
use crate::color::Rgba;
use crate::error::{Error, Result};
use crate::image::{ColorSpace, Image};

/// The levels, in the texel format the source had.
#[derive(Clone, Debug)]
pub(crate) enum Levels {
    /// 8-bit sRGB sources, decoded to 16-bit linear.
    Unorm16(Vec<Image<[u16; 4]>>),
    /// Linear 8-bit sources: level 0 as its bytes, the levels above in 16 bits.
    Bytes(Bytes8),
    /// Float sources, f32 linear.
    Float(Vec<Image<Rgba>>),
    /// A tiled file read through a tile cache, f32 linear.
    Cached(Arc<CachedPyramid>),
}

/// A linear 8-bit source's pyramid. Nearest, bilinear and convolve read
/// level 0's bytes (half the memory of 16 bits, so scattered lookups miss
/// the cache less); the filters that read several levels read all of them
/// in 16 bits, level 0 widened once, on the first such lookup, and kept
/// (12 bytes a level-0 texel from then on). Both readings give the same
/// bits (`Texel for [u8; 4]`).
#[derive(Clone, Debug)]
pub(crate) struct Bytes8 {
    pub(crate) base: Image<[u8; 4]>,
    /// Levels 1 and up.
    pub(crate) above: Vec<Image<[u16; 4]>>,
    wide: OnceLock<Image<[u16; 4]>>,
}

impl Bytes8 {
    /// Every level in 16 bits, level 0 first (widened on the first call).
    pub(crate) fn levels16(&self) -> Vec<&Image<[u16; 4]>> {
        let wide = self.wide.get_or_init(|| {
            let mut t = vec![[0u16; 4]; self.base.texels().len()];
            crate::image::advise_huge_pages(&t);
            t.par_chunks_mut(1 << 14)
                .zip(self.base.texels().par_chunks(1 << 14))
                .for_each(|(o, b)| {
                    for (o, &b) in o.as_flattened_mut().iter_mut().zip(b.as_flattened()) {
                        *o = u16::from(b) * 257;
                    }
                });
            Image::from_vec(self.base.width(), self.base.height(), t).expect("the size of level 0")
        });
        std::iter::once(wide).chain(&self.above).collect()
    }

    fn level_count(&self) -> usize {
        1 + self.above.len()
    }
}

#[cfg(test)]
impl MipMap {
    /// A linear 8-bit pyramid with level 0 in 16 bits too, as every 8-bit
    /// pyramid was before level 0 kept its bytes.
    pub(crate) fn widened(&self) -> MipMap {
        let Levels::Bytes(b) = &self.levels else {
            panic!("not a linear 8-bit pyramid")
        };
        MipMap {
            levels: Levels::Unorm16(b.levels16().into_iter().cloned().collect()),
            filter: self.filter,
            encoding: self.encoding,
            sat: OnceLock::new(),
        }
    }
}

/// A texture and its pyramid of prefiltered levels.
#[derive(Clone, Debug)]
pub struct MipMap {
    pub(crate) levels: Levels,
    filter: MipFilter,
    /// How the source's 8-bit values encoded light (linear for float
    /// sources): what 8-bit results are encoded back to.
    encoding: ColorSpace,
    /// Level 0's summed-area table, built on first use by the `sat` filter.
    pub(crate) sat: OnceLock<std::result::Result<Arc<SummedAreaTable>, String>>,
}

impl MipMap {
    /// The pyramid of a linear-light float image (kept as f32).
    pub fn from_image(base: Image<Rgba>, filter: MipFilter, wrap: Wrap2) -> Result<Self> {
        if base.texels().iter().any(|c| !c.to_vec4().is_finite()) {
            return Err(Error::invalid(
                "texture",
                "it holds NaN or infinite texels; texel values must be finite",
            ));
        }
        // The levels above the base: a third of its size.
        crate::limits::check_memory(
            format_args!("a {} x {} mip-map", base.width(), base.height()),
            crate::limits::bytes_of::<Rgba>(base.texels().len() as u64 / 3),
        )?;
        Ok(MipMap {
            levels: Levels::Float(build(base, filter, wrap)),
            filter,
            encoding: ColorSpace::Linear,
            sat: OnceLock::new(),
        })
    }

    /// The pyramid of an 8-bit RGBA image; `space` says whether its colour
    /// channels are sRGB-encoded (they are decoded through the 256-entry
    /// table) or linear data. Alpha is always linear.
    pub fn from_rgba8(
        base: &Image<[u8; 4]>,
        space: ColorSpace,
        filter: MipFilter,
        wrap: Wrap2,
    ) -> Self {
        Self::from_rgba8_bytes(
            base.width(),
            base.height(),
            base.texels().as_flattened(),
            space,
            filter,
            wrap,
        )
        .expect("an image's texels fill its size")
    }

    /// [`MipMap::from_rgba8`] from RGBA bytes in rows (numpy's (H, W, 4)
    /// uint8 layout), decoded in place: no copy into an [`Image`] first.
    pub fn from_rgba8_bytes(
        width: u32,
        height: u32,
        bytes: &[u8],
        space: ColorSpace,
        filter: MipFilter,
        wrap: Wrap2,
    ) -> Result<Self> {
        let n = width as usize * height as usize;
        if bytes.len() != 4 * n {
            return Err(Error::invalid(
                "texels",
                format!(
                    "{width} x {height} RGBA texels are {} bytes, not {}",
                    4 * n,
                    bytes.len()
                ),
            ));
        }
        crate::image::Limits::DEFAULT.check("image", width.into(), height.into())?;
        // Level 0 at 8 bytes a texel (sRGB) or 4, plus 8 once a filter that
        // reads several levels widens it (linear); the levels above a third
        // of 8 more.
        let level0 = match space {
            ColorSpace::Srgb => 8,
            ColorSpace::Linear => 12,
        };
        crate::limits::check_memory(
            format_args!("a {width} x {height} mip-map"),
            n as u64 * level0 + crate::limits::bytes_of::<[u16; 4]>(n as u64 / 3),
        )?;
        let size = (width, height);
        let levels = match space {
            // A copy of the bytes.
            ColorSpace::Linear => {
                let copy = |i: &[u8], o: &mut [[u8; 4]]| o.as_flattened_mut().copy_from_slice(i);
                let (base, above) = decode_and_build(size, bytes, copy, filter, wrap);
                Levels::Bytes(Bytes8 {
                    base,
                    above,
                    wide: OnceLock::new(),
                })
            }
            // One table for the colour channels; alpha is linear (b * 257).
            ColorSpace::Srgb => {
                let colour = srgb8_to_unorm16_table();
                let decode = |i: &[u8], o: &mut [[u16; 4]]| {
                    for (o, c) in o.iter_mut().zip(i.chunks_exact(4)) {
                        *o = [
                            colour[c[0] as usize],
                            colour[c[1] as usize],
                            colour[c[2] as usize],
                            u16::from(c[3]) * 257,
                        ];
                    }
                };
                let (base, above) = decode_and_build(size, bytes, decode, filter, wrap);
                Levels::Unorm16(std::iter::once(base).chain(above).collect())
            }
        };
        Ok(MipMap {
            levels,
            filter,
            encoding: space,
            sat: OnceLock::new(),
        })
    }

    /// A pyramid from levels made elsewhere (a tiled file's), level 0
    /// first: each level half the one before, rounding down, to 1 x 1, with
    /// finite texels; `filter` is the filter they were built with.
    pub fn from_levels(levels: Vec<Image<Rgba>>, filter: MipFilter) -> Result<Self> {
        let Some(base) = levels.first() else {
            return Err(Error::invalid("pyramid", "it has no levels"));
        };
        let (w, h) = (base.width(), base.height());
        if levels.len() != level_count(w, h) {
            return Err(Error::invalid(
                "pyramid",
                format!(
                    "{} levels for {w} x {h}; expected {}",
                    levels.len(),
                    level_count(w, h)
                ),
            ));
        }
        for (k, l) in levels.iter().enumerate() {
            let expected = ((w >> k).max(1), (h >> k).max(1));
            if (l.width(), l.height()) != expected {
                return Err(Error::invalid(
                    "pyramid",
                    format!(
                        "level {k} is {} x {}; expected {} x {}",
                        l.width(),
                        l.height(),
                        expected.0,
                        expected.1
                    ),
                ));
            }
            if l.texels().iter().any(|c| !c.to_vec4().is_finite()) {
                return Err(Error::invalid(
                    "texture",
                    format!("level {k} holds NaN or infinite texels"),
                ));
            }
        }
        Ok(MipMap {
            levels: Levels::Float(levels),
            filter,
            encoding: ColorSpace::Linear,
            sat: OnceLock::new(),
        })
    }

    /// How the source's 8-bit values encoded light: sRGB for 8-bit sRGB
    /// sources, linear for linear 8-bit and float ones.
    #[must_use]
    pub fn encoding(&self) -> ColorSpace {
        self.encoding
    }

    /// The build filter used.
    #[must_use]
    pub fn filter(&self) -> MipFilter {
        self.filter
    }

    /// Level 0's summed-area table, built once on first call (the `sat`
    /// filter calls this; it needs 32 bytes a texel).
    pub fn summed_area_table(&self) -> Result<&SummedAreaTable> {
        self.sat
            .get_or_init(|| {
                match &self.levels {
                    Levels::Unorm16(l) => SummedAreaTable::from_texels(&l[0]),
                    Levels::Bytes(b) => SummedAreaTable::from_texels(&b.base),
                    Levels::Float(l) => SummedAreaTable::from_texels(&l[0]),
                    Levels::Cached(c) => Err(Error::invalid_filter(
                        "filter 'sat'",
                        format!(
                            "{} is read through the tile cache, and a summed-area table needs all of level 0 in memory; use ewa or aniso",
                            c.path().display()
                        ),
                    )),
                }
                .map(Arc::new)
                .map_err(|e| e.to_string())
            })
            .as_deref()
            .map_err(|e| Error::invalid_filter("filter 'sat'", e.clone()))
    }

    /// How many levels there are (level 0 is the full-size texture).
    #[must_use]
    pub fn level_count(&self) -> usize {
        match &self.levels {
            Levels::Unorm16(l) => l.len(),
            Levels::Bytes(b) => b.level_count(),
            Levels::Float(l) => l.len(),
            Levels::Cached(c) => c.levels().len(),
        }
    }

    /// Width and height of level `k` (the last level for larger `k`).
    #[must_use]
    pub fn level_size(&self, k: usize) -> (u32, u32) {
        let k = k.min(self.level_count() - 1);
        match &self.levels {
            Levels::Unorm16(l) => (l[k].width(), l[k].height()),
            Levels::Bytes(b) if k == 0 => (b.base.width(), b.base.height()),
            Levels::Bytes(b) => (b.above[k - 1].width(), b.above[k - 1].height()),
            Levels::Float(l) => (l[k].width(), l[k].height()),
            Levels::Cached(c) => c.levels()[k],
        }
    }

    /// Level 0's width and height.
    #[must_use]
    pub fn size(&self) -> (u32, u32) {
        self.level_size(0)
    }

    /// Whether texels are stored as f32 (float sources) rather than 16-bit.
    #[must_use]
    pub fn is_float(&self) -> bool {
        matches!(self.levels, Levels::Float(_) | Levels::Cached(_))
    }

    /// Whether the levels are read through a tile cache
    /// ([`super::cache::TextureSystem`]) rather than held in memory.
    #[must_use]
    pub fn is_cached(&self) -> bool {
        matches!(self.levels, Levels::Cached(_))
    }

    /// A pyramid over a cached file.
    pub(crate) fn cached(pyramid: CachedPyramid, filter: MipFilter) -> MipMap {
        MipMap {
            levels: Levels::Cached(Arc::new(pyramid)),
            filter,
            encoding: ColorSpace::Linear,
            sat: OnceLock::new(),
        }
    }

    /// The first tile error of a cached pyramid's lookups since the last
    /// call (`None` in memory).
    pub(crate) fn take_error(&self) -> Option<Error> {
        match &self.levels {
            Levels::Cached(c) => c.take_error(),
            _ => None,
        }
    }

    /// [`MipMap::level`], or the error of a cached level that could not
    /// be read.
    pub fn try_level(&self, k: usize) -> Result<Image<Rgba>> {
        let k = k.min(self.level_count() - 1);
        match &self.levels {
            Levels::Unorm16(l) => Ok(l[k].map(|t| t.load().into())),
            Levels::Bytes(b) if k == 0 => Ok(b.base.map(|t| t.load().into())),
            Levels::Bytes(b) => Ok(b.above[k - 1].map(|t| t.load().into())),
            Levels::Float(l) => Ok(l[k].clone()),
            Levels::Cached(c) => c.level(k),
        }
    }

    /// A copy of level `k` in linear light (the last level for larger `k`).
    /// A cached level is read whole through the cache; should a tile of it
    /// be unreadable, the level is transparent black (see
    /// [`MipMap::try_level`]).
    #[must_use]
    pub fn level(&self, k: usize) -> Image<Rgba> {
        self.try_level(k).unwrap_or_else(|_| {
            let (w, h) = self.level_size(k);
            Image::new(w, h, Rgba::TRANSPARENT).expect("the level's size was valid")
        })
    }

    /// Texels in levels 1 and up as a fraction of level 0: the pyramid's
    /// memory overhead, 1/3 in the limit (seed section 4.2).
    #[must_use]
    pub fn memory_overhead(&self) -> f64 {
        let texels = |k| {
            let (w, h) = self.level_size(k);
            u64::from(w) * u64::from(h)
        };
        let rest: u64 = (1..self.level_count()).map(texels).sum();
        rest as f64 / texels(0) as f64
    }

    /// The seed's Figure 23 (Williams' layout): one 2W x 2H image whose top
    /// left quadrant holds level 0's red channel, the top right its green,
    /// the bottom left its blue, and the bottom right quadrant the same
    /// layout for level 1, recursively. Each quadrant is shown in its
    /// channel's colour; cells no level uses are black. When one axis
    /// reaches a single texel before the other (non-square textures), the
    /// levels below it no longer shrink along that axis and the image grows
    /// by their extent beyond 2W x 2H. An error when that image exceeds
    /// the image limits (a 16384^2 texture's is 32768^2).
    pub fn packed_storage(&self) -> Result<Image<Rgba>> {
        let (mut ox, mut oy, mut width, mut height) = (0u32, 0u32, 0u32, 0u32);
        for k in 0..self.level_count() {
            let (lw, lh) = self.level_size(k);
            width = width.max(ox + 2 * lw);
            height = height.max(oy + 2 * lh);
            ox += lw;
            oy += lh;
        }
        let mut out = Image::new(width, height, Rgba::BLACK)?;
        let (mut ox, mut oy) = (0u32, 0u32);
        for k in 0..self.level_count() {
            let level = self.level(k);
            let (lw, lh) = (level.width(), level.height());
            for y in 0..lh {
                for x in 0..lw {
                    let c = level.get(x, y);
                    out.set(ox + x, oy + y, Rgba::new(c.r, 0.0, 0.0, 1.0));
                    out.set(ox + lw + x, oy + y, Rgba::new(0.0, c.g, 0.0, 1.0));
                    out.set(ox + x, oy + lh + y, Rgba::new(0.0, 0.0, c.b, 1.0));
                }
            }
            ox += lw;
            oy += lh;
        }
        Ok(out)
    }
}

/// Channel cells of the packed layout (4 W H) over the cells of the RGB base
/// (3 W H), minus one: exactly 1/3, whatever the size.
pub const PACKED_STORAGE_OVERHEAD: f64 = 1.0 / 3.0;

#[cfg(test)]
mod tests {
    use super::*;

    fn float(w: u32, h: u32, f: impl FnMut(u32, u32) -> Rgba) -> Image<Rgba> {
        Image::from_fn(w, h, f).unwrap()
    }

    #[test]
    fn level_counts_and_sizes_halve_with_floor() {
        assert_eq!(level_count(1, 1), 1);
        assert_eq!(level_count(1024, 1024), 11);
        assert_eq!(level_count(5, 3), 3);
        let m = MipMap::from_image(
            float(5, 3, |_, _| Rgba::WHITE),
            MipFilter::Box,
            Wrap2::default(),
        )
        .unwrap();
        let sizes: Vec<_> = (0..m.level_count()).map(|k| m.level_size(k)).collect();
        assert_eq!(sizes, [(5, 3), (2, 1), (1, 1)]);
    }

    #[test]
    fn box_levels_of_a_4x4_texture_are_hand_computed() {
        // Texel value = x + 4y in red.
        let img = float(4, 4, |x, y| Rgba::new((x + 4 * y) as f32, 0.0, 0.0, 1.0));
        let m = MipMap::from_image(img, MipFilter::Box, Wrap2::default()).unwrap();
        let l1 = m.level(1);
        // mean of {0, 1, 4, 5} = 2.5, {2, 3, 6, 7} = 4.5, {8, 9, 12, 13} = 10.5, ...
        let r: Vec<f32> = l1.texels().iter().map(|c| c.r).collect();
        assert_eq!(r, [2.5, 4.5, 10.5, 12.5]);
        assert_eq!(m.level(2).get(0, 0).r, 7.5);
    }

    #[test]
    fn box_on_odd_and_single_texel_axes() {
        // 3 x 1: level 1 is 1 x 1, the mean of texels 0 and 1 (texel 2 left out).
        let img = float(3, 1, |x, _| Rgba::new(x as f32, 0.0, 0.0, 1.0));
        let m = MipMap::from_image(img, MipFilter::Box, Wrap2::default()).unwrap();
        assert_eq!(m.level(1).get(0, 0).r, 0.5);
        // 1 x 4: rows pair up, the single column is kept.
        let img = float(1, 4, |_, y| Rgba::new(y as f32, 0.0, 0.0, 1.0));
        let m = MipMap::from_image(img, MipFilter::Box, Wrap2::default()).unwrap();
        assert_eq!(
            m.level(1).texels().iter().map(|c| c.r).collect::<Vec<_>>(),
            [0.5, 2.5]
        );
        assert_eq!(m.level(2).get(0, 0).r, 1.5);
    }

    #[test]
    fn srgb8_levels_average_in_linear_light() {
        // A 2 x 1 texture of sRGB black and white averages to linear 0.5,
        // not to sRGB code 128 (linear 0.216).
        let img = Image::from_vec(2, 1, vec![[0, 0, 0, 255], [255, 255, 255, 255]]).unwrap();
        let m = MipMap::from_rgba8(&img, ColorSpace::Srgb, MipFilter::Box, Wrap2::default());
        let c = m.level(1).get(0, 0);
        assert!((c.r - 0.5).abs() < 2e-5, "{c:?}");
        assert!((c.a - 1.0).abs() < 1e-6);
    }

    #[test]
    fn linear_bytes_build_the_pyramid_of_their_16_bit_values() {
        // Odd sides, single-texel axes, both build paths (the box fused
        // with the copy, the windowed filters after it).
        for (w, h) in [(37, 20), (20, 37), (1, 5), (6, 1), (1, 1), (33, 33)] {
            let img = Image::from_fn(w, h, |x, y| {
                [
                    (x * 37 + y) as u8,
                    (y * 91) as u8,
                    (x * y * 13) as u8,
                    (x + y) as u8,
                ]
            })
            .unwrap();
            for filter in MipFilter::ALL {
                let wrap = Wrap2::both(WrapMode::Repeat);
                let m = MipMap::from_rgba8(&img, ColorSpace::Linear, filter, wrap);
                assert!(matches!(m.levels, Levels::Bytes(_)));
                let wide = img.map(|t| t.map(|b| u16::from(b) * 257));
                let want = build(wide, filter, wrap);
                let Levels::Bytes(b) = &m.levels else {
                    unreachable!()
                };
                let got = b.levels16();
                assert_eq!(got.len(), want.len(), "{w} x {h} {filter}");
                for (k, (g, e)) in got.iter().zip(&want).enumerate() {
                    assert_eq!(g.texels(), e.texels(), "{w} x {h} {filter} level {k}");
                }
                for k in 0..m.level_count() {
                    assert_eq!(m.level(k).texels(), m.widened().level(k).texels());
                }
            }
        }
    }

    #[test]
    fn windowed_filters_preserve_constants_and_the_mean() {
        for filter in [MipFilter::Kaiser, MipFilter::Lanczos] {
            let c = Rgba::new(0.25, 0.5, 0.75, 1.0);
            let m = MipMap::from_image(float(16, 8, |_, _| c), filter, Wrap2::default()).unwrap();
            for k in 0..m.level_count() {
                for t in m.level(k).texels() {
                    assert!((t.to_vec4() - c.to_vec4()).abs().max_element() < 1e-5);
                }
            }
            // With repeat wrap the mean of a periodic pattern is kept.
            let img = float(32, 32, |x, y| {
                Rgba::new(((x * 7 + y * 3) % 5) as f32 / 4.0, 0.0, 0.0, 1.0)
            });
            let mean0: f32 = img.texels().iter().map(|c| c.r).sum::<f32>() / 1024.0;
            let m = MipMap::from_image(img, filter, Wrap2::both(WrapMode::Repeat)).unwrap();
            let l1 = m.level(1);
            let mean1: f32 = l1.texels().iter().map(|c| c.r).sum::<f32>() / 256.0;
            assert!((mean0 - mean1).abs() < 0.02, "{filter}: {mean0} vs {mean1}");
        }
    }

    #[test]
    fn kaiser_removes_what_box_aliases() {
        // A stripe pattern at 0.75 cycles per texel: above the Nyquist rate of
        // level 1, so a good filter removes it and the box leaves contrast.
        let img = float(64, 1, |x, _| {
            let v = 0.5 + 0.5 * (2.0 * std::f32::consts::PI * 0.375 * x as f32).cos();
            Rgba::new(v, v, v, 1.0)
        });
        let contrast = |f| {
            let m = MipMap::from_image(img.clone(), f, Wrap2::default()).unwrap();
            let l = m.level(1);
            let r: Vec<f32> = l.texels().iter().map(|c| c.r).collect();
            r.iter().cloned().fold(f32::MIN, f32::max) - r.iter().cloned().fold(f32::MAX, f32::min)
        };
        assert!(contrast(MipFilter::Kaiser) < 0.5 * contrast(MipFilter::Box));
    }

    #[test]
    fn packed_storage_size_layout_and_overhead() {
        let img = float(8, 8, |x, y| {
            Rgba::new(x as f32 / 8.0, y as f32 / 8.0, 0.5, 1.0)
        });
        let m = MipMap::from_image(img, MipFilter::Box, Wrap2::default()).unwrap();
        let p = m.packed_storage().unwrap();
        assert_eq!((p.width(), p.height()), (16, 16));
        // 4 x 1: levels 4 x 1, 2 x 1, 1 x 1 at x = 0, 4, 6 and rows 0, 1, 2.
        let thin = MipMap::from_image(
            float(4, 1, |_, _| Rgba::WHITE),
            MipFilter::Box,
            Wrap2::default(),
        )
        .unwrap();
        let t = thin.packed_storage().unwrap();
        assert_eq!((t.width(), t.height()), (8, 4));
        assert_eq!(t.get(7, 2), Rgba::new(0.0, 1.0, 0.0, 1.0));
        // Level 0 red at the top left, green top right, blue bottom left.
        assert_eq!(p.get(3, 0), Rgba::new(3.0 / 8.0, 0.0, 0.0, 1.0));
        assert_eq!(p.get(8, 5), Rgba::new(0.0, 5.0 / 8.0, 0.0, 1.0));
        assert_eq!(p.get(0, 8), Rgba::new(0.0, 0.0, 0.5, 1.0));
        // Level 1 (4 x 4) starts at (8, 8): its red texel (0, 0) is the mean of level 0's.
        assert_eq!(p.get(8, 8).r, m.level(1).get(0, 0).r);
        assert_eq!(p.get(12, 8).g, m.level(1).get(0, 0).g);
        // 8 x 8: (16 + 4 + 1) / 64 texels more than level 0; 1/3 in the limit.
        assert!((m.memory_overhead() - 21.0 / 64.0).abs() < 1e-12);
        let big = MipMap::from_image(
            float(1024, 1024, |_, _| Rgba::BLACK),
            MipFilter::Box,
            Wrap2::default(),
        )
        .unwrap();
        assert!((big.memory_overhead() - PACKED_STORAGE_OVERHEAD).abs() < 1e-6);
    }

    #[test]
    fn non_finite_float_texels_are_refused() {
        let img = float(2, 2, |x, _| {
            Rgba::new(if x == 1 { f32::NAN } else { 0.0 }, 0.0, 0.0, 1.0)
        });
        assert!(MipMap::from_image(img, MipFilter::Box, Wrap2::default()).is_err());
    }
}
