//! `Texture2D`: a mip-mapped texture with its wrap modes, border colour and
//! filter, and the batch lookup API.

use std::path::Path;
use std::sync::Arc;

use glam::Vec2;
use rayon::prelude::*;

use super::bilinear8::bilinear8;
use super::cache::with_micro;
use super::coord::TexCoord;
use super::downsample::MipFilter;
use super::filter::{Filter, FilterOptions};
use super::lookup::{self, Sampling};
use super::mipmap::{Levels, MipMap};
use super::simd::{Flat, Sampler};
use super::source::Source;
use super::wrap::Wrap2;
use crate::color::Rgba;
#[cfg(test)]
use crate::cpu::PortableReason;
use crate::cpu::{simd_path, SimdPath};
use crate::error::{Error, Result};
use crate::image::{decode_file, ColorSpace, Decoded, Image, Limits};

/// How [`Texture2D::sample_at_levels`] treats a fractional level.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LevelBlend {
    /// Blend the two levels around D.
    Linear,
    /// Level floor(D) alone.
    Floor,
}

/// Lookups per parallel work item in [`Texture2D::sample_many`]: large
/// enough to amortise scheduling, small enough to balance two to 64 cores.
const CHUNK: usize = 4096;

/// A 2D texture: a [`MipMap`] shared by reference, plus how it is sampled.
/// Cloning is cheap; `with_*` return a copy with one setting changed.
///
/// ```
/// use texkit::{Filter, Image, Rgba, TexCoord, Texture2D, WrapMode};
/// let img = Image::from_fn(4, 4, |x, y| Rgba::new(x as f32 / 3.0, y as f32 / 3.0, 0.0, 1.0))?;
/// let tex = Texture2D::from_image(img)?
///     .with_filter(Filter::Bilinear)
///     .with_wrap(WrapMode::Clamp);
/// // The centre of texel (1, 2) returns that texel exactly.
/// let c = tex.sample(TexCoord::point(1.5 / 4.0, 2.5 / 4.0));
/// assert_eq!(c, Rgba::new(1.0 / 3.0, 2.0 / 3.0, 0.0, 1.0));
/// # Ok::<(), texkit::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct Texture2D {
    mip: Arc<MipMap>,
    wrap: Wrap2,
    border: Rgba,
    options: FilterOptions,
}

impl Texture2D {
    /// A texture over an existing pyramid: repeat wrap, transparent black
    /// border, trilinear filter.
    #[must_use]
    pub fn new(mip: impl Into<Arc<MipMap>>) -> Self {
        Texture2D {
            mip: mip.into(),
            wrap: Wrap2::default(),
            border: Rgba::TRANSPARENT,
            options: FilterOptions::default(),
        }
    }

    /// A texture from a linear-light float image, box pyramid.
    pub fn from_image(img: Image<Rgba>) -> Result<Self> {
        Ok(Texture2D::new(MipMap::from_image(
            img,
            MipFilter::Box,
            Wrap2::default(),
        )?))
    }

    /// Reads an image file (PNG, JPEG, TGA, HDR, EXR) and builds its
    /// pyramid with `filter`, wrapping with `wrap` at the edges (the
    /// texture's wrap mode is set to it too). 8-bit files are decoded from
    /// sRGB when `space` is [`ColorSpace::Srgb`].
    pub fn load(
        path: impl AsRef<Path>,
        space: ColorSpace,
        filter: MipFilter,
        wrap: impl Into<Wrap2>,
    ) -> Result<Self> {
        let wrap = wrap.into();
        let mip = match decode_file(path.as_ref(), space, &Limits::DEFAULT)? {
            Decoded::Rgba8(img) => MipMap::from_rgba8(&img, space, filter, wrap),
            Decoded::Float(img) => MipMap::from_image(img, filter, wrap).map_err(|e| match e {
                Error::InvalidArgument { message, .. } => Error::Decode {
                    path: path.as_ref().to_path_buf(),
                    message,
                },
                other => other,
            })?,
        };
        Ok(Texture2D::new(mip).with_wrap(wrap))
    }

    /// The same texture sampled with another filter.
    #[must_use]
    pub fn with_filter(mut self, options: impl Into<FilterOptions>) -> Self {
        self.options = options.into();
        self
    }

    /// The same texture with other wrap modes (one for both axes, or a [`Wrap2`]).
    #[must_use]
    pub fn with_wrap(mut self, wrap: impl Into<Wrap2>) -> Self {
        self.wrap = wrap.into();
        self
    }

    /// The same texture with another border colour (used by
    /// [`WrapMode::Border`](super::WrapMode::Border) and for NaN lookups).
    #[must_use]
    pub fn with_border(mut self, border: Rgba) -> Self {
        self.border = border;
        self
    }

    /// The same texture over a pyramid whose component `c` keeps the
    /// coverage of an alpha test at `cutoff` on every level
    /// ([`MipMap::with_preserved_coverage`]).
    pub fn with_alpha_coverage(&self, c: usize, cutoff: f32) -> Result<Self> {
        Ok(Texture2D {
            mip: Arc::new(self.mip.with_preserved_coverage(c, cutoff)?),
            ..self.clone()
        })
    }

    /// The pyramid.
    #[must_use]
    pub fn mipmap(&self) -> &MipMap {
        &self.mip
    }

    /// The filter settings.
    #[must_use]
    pub fn filter(&self) -> FilterOptions {
        self.options
    }

    /// The wrap modes.
    #[must_use]
    pub fn wrap(&self) -> Wrap2 {
        self.wrap
    }

    /// The border colour.
    #[must_use]
    pub fn border(&self) -> Rgba {
        self.border
    }

    /// Level 0's width in texels.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.mip.size().0
    }

    /// Level 0's height in texels.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.mip.size().1
    }

    /// One lookup, in linear light.
    #[must_use]
    ///
    /// A cached texture's unreadable tiles read as the border colour here;
    /// [`Texture2D::sample_many`] reports them.
    pub fn sample(&self, coord: TexCoord) -> Rgba {
        let mut out = [Rgba::TRANSPARENT];
        self.run(|_| coord, &mut out);
        drop(self.mip.take_error());
        out[0]
    }

    /// The error for a filter a cached texture cannot serve (`sat`).
    fn check_cached(&self) -> Result<()> {
        if self.options.filter == Filter::Sat && self.mip.is_cached() {
            self.mip.summed_area_table()?;
        }
        Ok(())
    }

    /// The public batch lookups' run: the cached-texture check, the
    /// lookups, then a tile error if one was met.
    fn run_checked(&self, get: impl Fn(usize) -> TexCoord + Sync, out: &mut [Rgba]) -> Result<()> {
        self.checked(|| self.run(get, out))
    }

    /// `lookups` between the cached-texture check and the tile error.
    fn checked(&self, lookups: impl FnOnce()) -> Result<()> {
        self.check_cached()?;
        lookups();
        self.mip.take_error().map_or(Ok(()), Err)
    }

    /// Many lookups at once, in parallel: `out[i]` is the lookup of
    /// `coords[i]`. The result does not depend on the number of threads.
    pub fn sample_many(&self, coords: &[TexCoord], out: &mut [Rgba]) -> Result<()> {
        if coords.len() != out.len() {
            return Err(Error::invalid(
                "output",
                format!(
                    "{} lookups need an output of the same length, not {}",
                    coords.len(),
                    out.len()
                ),
            ));
        }
        self.run_checked(|i| coords[i], out)
    }

    /// [`sample_many`](Self::sample_many) without its checks, for the
    /// renderer: `coords` and `out` have one length, and a cached
    /// texture's tile errors stay for [`MipMap::take_error`] (a `sat`
    /// filter on a cached texture reads as trilinear).
    pub(crate) fn sample_deferred(&self, coords: &[TexCoord], out: &mut [Rgba]) {
        debug_assert_eq!(coords.len(), out.len());
        self.run(|i| coords[i], out);
    }

    /// [`Texture2D::sample`] for the renderer: a cached texture's tile
    /// errors stay for the end of the frame.
    pub(crate) fn sample_deferred_one(&self, coord: TexCoord) -> Rgba {
        let mut out = [Rgba::TRANSPARENT];
        self.run(|_| coord, &mut out);
        out[0]
    }

    /// [`sample_many`](Self::sample_many) from flat arrays, as numpy holds
    /// them: `uv` is (u, v) pairs, `dx` and `dy` (du, dv) pairs for each
    /// lookup, or `None` for point lookups; `out` has one colour a lookup.
    /// Nothing is copied into [`TexCoord`]s first.
    pub fn sample_arrays(
        &self,
        uv: &[f32],
        dx: Option<&[f32]>,
        dy: Option<&[f32]>,
        out: &mut [Rgba],
    ) -> Result<()> {
        let n = out.len();
        check_flat(n, uv, dx, dy)?;
        let f = Flat { uv, dx, dy };
        self.checked(|| self.in_chunks(out, |s, first, o| s.sample_flat(f.from(first), o)))
    }

    /// [`sample_arrays`](Self::sample_arrays) with 8-bit results, as
    /// `cv2.remap` returns them: each result of the float filter rounded to
    /// 8 bits in the texture's own encoding ([`MipMap::encoding`]: an sRGB
    /// texture's colour encoded back to sRGB, alpha and linear textures
    /// linear), so every value is the exact filter rounded. The float
    /// results of a chunk of lookups stay in a buffer of the thread's.
    /// Bilinear on a linear 8-bit texture runs in fixed point instead
    /// (llvmpipe's 8-bit path; `bilinear8.rs`): within 1 LSB of the float
    /// filter rounded, the same bits on every CPU.
    pub fn sample_arrays_u8(
        &self,
        uv: &[f32],
        dx: Option<&[f32]>,
        dy: Option<&[f32]>,
        out: &mut [[u8; 4]],
    ) -> Result<()> {
        let n = out.len();
        check_flat(n, uv, dx, dy)?;
        if let (Filter::Bilinear, Levels::Bytes(b)) = (self.options.filter, &self.mip.levels) {
            // Linear 8-bit texels: the fixed-point filter (`bilinear8.rs`).
            let b8 = self.border.to_array().map(crate::color::unorm8);
            let level = &b.base;
            let work = crate::progress::Work::new("lookups", n as u64);
            let fast = simd_path() == SimdPath::Avx2Fma;
            #[cfg(not(target_arch = "x86_64"))]
            let _ = fast;
            out.par_chunks_mut(CHUNK).enumerate().for_each(|(c, o)| {
                let uv = &uv[2 * c * CHUNK..2 * (c * CHUNK + o.len())];
                #[cfg(target_arch = "x86_64")]
                if fast {
                    // SAFETY: this process's path is AVX2 and FMA; `uv`
                    // holds 2 `o.len()` floats.
                    unsafe { super::simd::bilinear8::bilinear8_avx2(level, uv, self.wrap, b8, o) };
                    work.add(o.len() as u64);
                    return;
                }
                for (i, o) in o.iter_mut().enumerate() {
                    *o = bilinear8(level, uv[2 * i], uv[2 * i + 1], self.wrap, b8);
                }
                work.add(o.len() as u64);
            });
            return Ok(());
        }
        let f = Flat { uv, dx, dy };
        let srgb = self.mip.encoding() == ColorSpace::Srgb;
        self.checked(|| {
            let sampler = self.sampler();
            let work = crate::progress::Work::new("lookups", n as u64);
            out.par_chunks_mut(CHUNK).enumerate().for_each(|(c, o)| {
                let mut buf = [Rgba::TRANSPARENT; CHUNK];
                let buf = &mut buf[..o.len()];
                sampler.sample_flat(f.from(c * CHUNK), buf);
                crate::color::encode_rgba8(buf, o, srgb);
                work.add(o.len() as u64);
            });
        })
    }

    /// [`sample_arrays`](Self::sample_arrays) with each lookup's Jacobian
    /// in one array, as nvdiffrast's `uv_da` holds it: (du/dx, du/dy,
    /// dv/dx, dv/dy) for each lookup.
    pub fn sample_jacobians(&self, uv: &[f32], da: &[f32], out: &mut [Rgba]) -> Result<()> {
        let n = out.len();
        check_lengths(
            n,
            &[("uv", 2, Some(uv.len())), ("uv_da", 4, Some(da.len()))],
        )?;
        let get = |i: usize| {
            let j = &da[4 * i..4 * i + 4];
            TexCoord::new(
                Vec2::new(uv[2 * i], uv[2 * i + 1]),
                Vec2::new(j[0], j[2]),
                Vec2::new(j[1], j[3]),
            )
        };
        self.run_checked(get, out)
    }

    /// Lookups at given levels of detail, as GLSL's `textureLod`: `lods[i]`
    /// is the mip level D of `uvs[i]` (0 is level 0; NaN reads level 0).
    /// [`LevelBlend::Linear`] blends the two levels around D (the seed's
    /// trilinear formula); [`LevelBlend::Floor`] reads level floor(D)
    /// bilinearly (nvdiffrast's `linear-mipmap-nearest`). Non-finite uv
    /// gives the border colour.
    pub fn sample_at_levels(
        &self,
        uvs: &[Vec2],
        lods: &[f32],
        blend: LevelBlend,
        out: &mut [Rgba],
    ) -> Result<()> {
        if uvs.len() != out.len() || lods.len() != out.len() {
            return Err(Error::invalid(
                "output",
                format!(
                    "{} coordinates and {} levels need an output of the same length, not {}",
                    uvs.len(),
                    lods.len(),
                    out.len()
                ),
            ));
        }
        let s = self.sampling();
        fn go<S: Source + ?Sized>(
            levels: &S,
            (uvs, lods): (&[Vec2], &[f32]),
            blend: LevelBlend,
            s: &Sampling,
            out: &mut [Rgba],
        ) {
            let last = levels.level_count() - 1;
            for ((o, &uv), &d) in out.iter_mut().zip(uvs).zip(lods) {
                *o = match blend {
                    LevelBlend::Linear => lookup::trilinear_at(levels, uv, d, s),
                    LevelBlend::Floor => {
                        let k = if d > 0.0 {
                            (d.floor() as usize).min(last)
                        } else {
                            0
                        };
                        lookup::bilinear(&levels.level(k), uv, s)
                    }
                }
                .into();
            }
        }
        out.par_chunks_mut(CHUNK)
            .zip(uvs.par_chunks(CHUNK).zip(lods.par_chunks(CHUNK)))
            .for_each(|(o, at)| match &self.mip.levels {
                Levels::Unorm16(l) => go(&l[..], at, blend, &s, o),
                Levels::Bytes(b) => go(&b.levels16()[..], at, blend, &s, o),
                Levels::Float(l) => go(&l[..], at, blend, &s, o),
                Levels::Cached(c) => with_micro(|micro| {
                    let view = c.view(micro, self.border);
                    match c.uv_scale() {
                        None => go(&view, at, blend, &s, o),
                        Some(k) => {
                            let uvs: Vec<Vec2> = at.0.iter().map(|&uv| uv * k).collect();
                            go(&view, (&uvs, at.1), blend, &s, o);
                        }
                    }
                    c.finish(micro);
                }),
            });
        self.mip.take_error().map_or(Ok(()), Err)
    }

    /// The texture core's sampler of this texture, on this process's path
    /// ([`simd_path`](crate::cpu::simd_path)).
    pub(crate) fn sampler(&self) -> Sampler<'_> {
        Sampler::on(&self.mip, self.options, self.sampling(), simd_path())
    }

    /// The texture core's sampler of this texture on the portable path.
    #[cfg(test)]
    pub(crate) fn portable_sampler(&self) -> Sampler<'_> {
        let portable = SimdPath::Portable(PortableReason::Disabled);
        Sampler::on(&self.mip, self.options, self.sampling(), portable)
    }

    /// The settings every lookup kernel reads.
    pub(crate) fn sampling(&self) -> Sampling {
        Sampling {
            wrap: self.wrap,
            border: self.border.to_vec4(),
            lod: self.options.lod,
            max_aniso: f32::from(self.options.max_aniso),
            footprint: self.options.footprint,
        }
    }

    /// `out[i]` = the lookup of `get(i)`, in parallel chunks, through the
    /// texture core ([`super::simd`]).
    fn run(&self, get: impl Fn(usize) -> TexCoord + Sync, out: &mut [Rgba]) {
        self.in_chunks(out, |s, first, o| s.sample_with(|i| get(first + i), o));
    }

    /// `each(sampler, first, o)` on `out` in parallel chunks, `o` the
    /// chunk of lookups from `first` on.
    fn in_chunks(&self, out: &mut [Rgba], each: impl Fn(&Sampler, usize, &mut [Rgba]) + Sync) {
        let sampler = self.sampler();
        if out.len() <= CHUNK {
            each(&sampler, 0, out);
        } else {
            let work = crate::progress::Work::new("lookups", out.len() as u64);
            out.par_chunks_mut(CHUNK).enumerate().for_each(|(c, o)| {
                each(&sampler, c * CHUNK, o);
                work.add(o.len() as u64);
            });
        }
    }
}

/// uv of the centre of texel (i, j) of a `w` x `h` level.
#[must_use]
pub fn texel_centre(i: u32, j: u32, w: u32, h: u32) -> Vec2 {
    Vec2::new((i as f32 + 0.5) / w as f32, (j as f32 + 0.5) / h as f32)
}

/// That flat (u, v) pairs and optional derivative pairs fit `n` lookups.
fn check_flat(n: usize, uv: &[f32], dx: Option<&[f32]>, dy: Option<&[f32]>) -> Result<()> {
    check_lengths(
        n,
        &[
            ("uv", 2, Some(uv.len())),
            ("dx", 2, dx.map(<[f32]>::len)),
            ("dy", 2, dy.map(<[f32]>::len)),
        ],
    )
}

/// That each flat array (name, values a lookup, length) fits `n` lookups.
fn check_lengths(n: usize, arrays: &[(&str, usize, Option<usize>)]) -> Result<()> {
    for &(name, per, len) in arrays {
        if let Some(len) = len.filter(|&l| l != per * n) {
            return Err(Error::invalid(
                "output",
                format!("{n} lookups need {} values of {name}, not {len}", per * n),
            ));
        }
    }
    Ok(())
}
