//! The AVX2 + FMA sampler: a texture's levels and settings held for
//! eight-lane lookups, and the dispatch to each filter's lane form
//! (`nearest.rs`, `trilinear.rs` for bilinear and trilinear, `aniso.rs`,
//! `ewa.rs`). Built only when the CPU has AVX2 and FMA (checked by
//! [`super::Sampler`], which also honours `TEXKIT_SIMD=off`).

use std::arch::x86_64::*;

use glam::Vec4;

use super::lanes::Coords8;
use super::RowPlanes;
use crate::color::Rgba;
use crate::texture::coord::TexCoord;
use crate::texture::filter::{Filter, LodRule};
use crate::texture::lookup::Sampling;
use crate::texture::mipmap::Levels;
use crate::texture::texel::Texel;
use crate::texture::texture2d::Texture2D;
use crate::texture::wrap::Wrap2;

/// The most levels a pyramid has (sides below 2^32).
const MAX_LEVELS: usize = 33;

/// A texture prepared for [`Avx2::sample`].
pub(crate) struct Avx2<'a> {
    pub(super) texels: Texels<'a>,
    /// The pyramid and settings, for the filters run a lookup at a time.
    pub(super) levels: &'a Levels,
    pub(super) sampling: Sampling,
    /// Level 0's size; level k is max(1, size >> k) on each axis.
    pub(super) width: i32,
    pub(super) height: i32,
    pub(super) last: i32,
    pub(super) size: (f32, f32),
    pub(super) wrap: Wrap2,
    pub(super) border: Vec4,
    pub(super) lod: LodRule,
    pub(super) filter: LaneFilter,
}

/// The filters [`Avx2`] runs.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum LaneFilter {
    Bilinear,
    Trilinear,
    /// Probes along the major axis, as [`crate::texture::aniso`].
    Aniso {
        max_aniso: f32,
    },
    /// Heckbert's EWA, eight lanes at once (`ewa.rs`).
    Ewa,
    /// The nearest texel of level 0.
    Nearest,
}

impl<'a> Avx2<'a> {
    /// `tex` prepared for lane lookups, when its filter is nearest,
    /// bilinear, trilinear, aniso or EWA, its levels halve (level k is
    /// max(1, size >> k)) and the CPU has AVX2 and FMA.
    pub(crate) fn new(tex: &'a Texture2D) -> Option<Self> {
        if !(is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma")) {
            return None;
        }
        // Sat and convolve have no lane form.
        let options = tex.filter();
        let filter = match options.filter {
            Filter::Bilinear => LaneFilter::Bilinear,
            Filter::Trilinear => LaneFilter::Trilinear,
            Filter::Aniso => LaneFilter::Aniso {
                max_aniso: f32::from(options.max_aniso),
            },
            Filter::Ewa => LaneFilter::Ewa,
            Filter::Nearest => LaneFilter::Nearest,
            _ => return None,
        };
        let mip = tex.mipmap();
        let sizes: Vec<(u32, u32)> = (0..mip.level_count()).map(|k| mip.level_size(k)).collect();
        let (width, height) = sizes[0];
        let halved = sizes
            .iter()
            .enumerate()
            .all(|(k, &s)| s == ((width >> k).max(1), (height >> k).max(1)));
        if !halved || sizes.len() > MAX_LEVELS {
            return None;
        }
        let texels = match &mip.levels {
            Levels::Unorm16(l) => Texels::Unorm16(l.iter().map(|l| l.texels()).collect()),
            Levels::Float(l) => Texels::Float(l.iter().map(|l| l.texels()).collect()),
        };
        Some(Avx2 {
            texels,
            levels: &mip.levels,
            sampling: tex.sampling(),
            width: i32::try_from(width).ok()?,
            height: i32::try_from(height).ok()?,
            last: sizes.len() as i32 - 1,
            size: (width as f32, height as f32),
            wrap: tex.wrap(),
            border: tex.border().to_vec4(),
            lod: options.lod,
            filter,
        })
    }

    /// `N` blocks of eight lookups into `out`, in linear light; non-finite
    /// uv gives the border colour. Each step runs over all blocks before
    /// the next, so the blocks' long dependency chains overlap.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA (checked by [`Avx2::new`]).
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    pub(crate) unsafe fn sample<const N: usize>(&self, c: &[Coords8; N], out: &mut [[Vec4; 8]; N]) {
        match self.filter {
            LaneFilter::Aniso { max_aniso } => {
                for (c, out) in c.iter().zip(out.iter_mut()) {
                    self.aniso(c, max_aniso, out);
                }
                return;
            }
            LaneFilter::Nearest => {
                for (c, out) in c.iter().zip(out.iter_mut()) {
                    self.nearest(c, out);
                }
                return;
            }
            LaneFilter::Ewa => {
                for (c, out) in c.iter().zip(out.iter_mut()) {
                    self.ewa(c, out);
                }
                return;
            }
            LaneFilter::Bilinear | LaneFilter::Trilinear => {}
        }
        self.blocks(c, out);
    }
}

impl Avx2<'_> {
    /// `out[i]` = the lookup of `get(i)`: four blocks of eight at a time,
    /// as the renderer calls [`Avx2::sample`]; a last partial block
    /// repeats its first lookup in the lanes past the end.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn sample_with(&self, get: impl Fn(usize) -> TexCoord, out: &mut [Rgba]) {
        let n = out.len();
        let load = |start: usize| {
            let c: [TexCoord; 8] =
                std::array::from_fn(|l| get(if start + l < n { start + l } else { start }));
            let lane = |f: fn(&TexCoord) -> f32| {
                let a: [f32; 8] = std::array::from_fn(|l| f(&c[l]));
                _mm256_loadu_ps(a.as_ptr())
            };
            Coords8 {
                u: lane(|c| c.uv.x),
                v: lane(|c| c.uv.y),
                dudx: lane(|c| c.dx.x),
                dvdx: lane(|c| c.dx.y),
                dudy: lane(|c| c.dy.x),
                dvdy: lane(|c| c.dy.y),
            }
        };
        let mut chunks = out.chunks_exact_mut(32);
        let mut start = 0;
        for o in &mut chunks {
            let c: [Coords8; 4] = std::array::from_fn(|b| load(start + 8 * b));
            let mut v = [[Vec4::ZERO; 8]; 4];
            self.sample(&c, &mut v);
            for (o, v) in o.iter_mut().zip(v.as_flattened()) {
                *o = Rgba::from(*v);
            }
            start += 32;
        }
        for o in chunks.into_remainder().chunks_mut(8) {
            let mut v = [[Vec4::ZERO; 8]];
            self.sample(&[load(start)], &mut v);
            for (o, v) in o.iter_mut().zip(&v[0]) {
                *o = Rgba::from(*v);
            }
            start += 8;
        }
    }

    /// `N` blocks of eight lookups along a row of sub-pixels, uv and the
    /// derivatives from the planes as `RowPlanes::at` computes them.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn sample_row<const N: usize>(
        &self,
        p: &RowPlanes,
        first: usize,
        out: &mut [[Vec4; 8]; N],
    ) {
        let step = _mm256_setr_ps(0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0);
        let coords: [Coords8; N] = std::array::from_fn(|b| {
            let dx = _mm256_add_ps(step, _mm256_set1_ps((first + 8 * b) as f32));
            let along = |f: [f32; 3]| {
                _mm256_add_ps(
                    _mm256_set1_ps(f[0]),
                    _mm256_mul_ps(dx, _mm256_set1_ps(f[1])),
                )
            };
            let r = _mm256_div_ps(_mm256_set1_ps(1.0), along(p.q));
            let (u, v) = (_mm256_mul_ps(along(p.u), r), _mm256_mul_ps(along(p.v), r));
            // d(F / Q) = (dF - (F / Q) dQ) / Q
            let d = |f: __m256, fd: f32, qd: f32| {
                _mm256_mul_ps(
                    _mm256_sub_ps(_mm256_set1_ps(fd), _mm256_mul_ps(f, _mm256_set1_ps(qd))),
                    r,
                )
            };
            Coords8 {
                u,
                v,
                dudx: d(u, p.u[1], p.q[1]),
                dvdx: d(v, p.v[1], p.q[1]),
                dudy: d(u, p.u[2], p.q[2]),
                dvdy: d(v, p.v[2], p.q[2]),
            }
        });
        self.sample(&coords, out);
    }
}

/// The levels' texels, in the format the source had.
pub(super) enum Texels<'a> {
    Unorm16(Vec<&'a [[u16; 4]]>),
    Float(Vec<&'a [Rgba]>),
}

impl Texels<'_> {
    pub(super) fn scale(&self) -> f32 {
        match self {
            Texels::Unorm16(_) => <[u16; 4] as Texel>::SCALE,
            Texels::Float(_) => <Rgba as Texel>::SCALE,
        }
    }
}
