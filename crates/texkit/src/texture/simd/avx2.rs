//! The AVX2 + FMA sampler: a texture's levels and settings held for
//! eight-lane lookups, the one match over where its texels live
//! ([`LaneSource`]), and the dispatch to each filter's lane form
//! (`nearest.rs`, `trilinear.rs` for bilinear and trilinear, `aniso.rs`,
//! `ewa.rs`). Built only when the CPU has AVX2 and FMA (checked by
//! [`super::Sampler`], which also honours `TEXKIT_SIMD=off`).

use std::arch::x86_64::*;

use glam::Vec4;

use super::lanes::{load_pairs, prefetch_rows, Coords8};
use super::{QuadRow, RowPlanes};
use crate::color::Rgba;
use crate::image::Image;
use crate::texture::cache::{with_micro, CachedPyramid};
use crate::texture::coord::TexCoord;
use crate::texture::filter::{Filter, FilterOptions, LodRule};
use crate::texture::lookup::Sampling;
use crate::texture::mipmap::{Levels, MipMap};
use crate::texture::source::LaneSource;
use crate::texture::texel::Texel;
use crate::texture::wrap::Wrap2;

/// The most levels a pyramid has (sides below 2^32).
const MAX_LEVELS: usize = 33;

/// A texture prepared for [`Avx2::sample`].
pub(crate) struct Avx2<'a> {
    /// Where the levels' texels live.
    pub(super) store: Store<'a>,
    pub(super) sampling: Sampling,
    /// What the stored texels are multiplied by to give linear light.
    pub(super) scale: f32,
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

/// Where a pyramid's texels live, as the lane forms read them: each
/// variant becomes a [`LaneSource`] once a call, in [`Avx2::sample`], and
/// every filter's lane form is written once, generic over it.
pub(super) enum Store<'a> {
    Unorm16(&'a [Image<[u16; 4]>]),
    /// Level 0 of a linear 8-bit pyramid, for nearest and bilinear.
    Bytes(&'a Image<[u8; 4]>),
    /// A linear 8-bit pyramid's levels in 16 bits, for the filters that
    /// read several levels.
    Wide(Vec<&'a Image<[u16; 4]>>),
    Float(&'a [Image<Rgba>]),
    /// The tile cache's tiles (f32), through each thread's micro-cache.
    Cached(&'a CachedPyramid),
}

impl<'a> Avx2<'a> {
    /// `mip` with `options` and `sampling` prepared for lane lookups, when
    /// its filter is nearest, bilinear, trilinear, aniso or EWA, its levels
    /// halve (level k is max(1, size >> k)) and the CPU has AVX2 and FMA.
    pub(crate) fn new(mip: &'a MipMap, options: FilterOptions, sampling: Sampling) -> Option<Self> {
        if !(is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma")) {
            return None;
        }
        // Sat and convolve have no lane form.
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
        let sizes: Vec<(u32, u32)> = (0..mip.level_count()).map(|k| mip.level_size(k)).collect();
        let (width, height) = sizes[0];
        let halved = sizes
            .iter()
            .enumerate()
            .all(|(k, &s)| s == ((width >> k).max(1), (height >> k).max(1)));
        if !halved || sizes.len() > MAX_LEVELS {
            return None;
        }
        let (store, scale) = match &mip.levels {
            Levels::Unorm16(l) => (Store::Unorm16(l), <[u16; 4] as Texel>::SCALE),
            Levels::Bytes(b) => match filter {
                LaneFilter::Nearest | LaneFilter::Bilinear => {
                    (Store::Bytes(&b.base), <[u8; 4] as Texel>::SCALE)
                }
                _ => (Store::Wide(b.levels16()), <[u16; 4] as Texel>::SCALE),
            },
            Levels::Float(l) => (Store::Float(l), <Rgba as Texel>::SCALE),
            Levels::Cached(c) => (Store::Cached(c), <Rgba as Texel>::SCALE),
        };
        Some(Avx2 {
            store,
            sampling,
            scale,
            width: i32::try_from(width).ok()?,
            height: i32::try_from(height).ok()?,
            last: sizes.len() as i32 - 1,
            size: (width as f32, height as f32),
            wrap: sampling.wrap,
            border: sampling.border,
            lod: options.lod,
            filter,
        })
    }

    /// `N` blocks of eight lookups into `out`, in linear light; non-finite
    /// uv gives the border colour. The one match over where the texels
    /// live, then the filter's lane form on that source. `QUADS`: lanes
    /// 2i and 2i + 1 of each block have the same derivatives (a quad's),
    /// so a filter may take their level of detail once for both (a const:
    /// as a run-time flag it cost the exact path 6% more instructions).
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA (checked by [`Avx2::new`]).
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    pub(crate) unsafe fn sample<const N: usize, const QUADS: bool>(
        &self,
        c: &[Coords8; N],
        out: &mut [[Vec4; 8]; N],
    ) {
        // SAFETY: the caller upholds the contract in `# Safety`.
        unsafe {
            match &self.store {
                Store::Unorm16(l) => self.sample_in::<_, N, QUADS>(*l, c, out),
                Store::Bytes(b) => self.sample_in::<_, N, QUADS>(std::slice::from_ref(*b), c, out),
                Store::Wide(l) => self.sample_in::<_, N, QUADS>(&l[..], c, out),
                Store::Float(l) => self.sample_in::<_, N, QUADS>(*l, c, out),
                Store::Cached(p) => {
                    // This thread's micro-cache, taken out of its closure: a
                    // closure is not compiled with this function's AVX2 and
                    // FMA, and its intrinsics would become calls.
                    let micro = with_micro(std::ptr::from_ref);
                    // SAFETY: a thread-local lives until its thread exits,
                    // which this call on the thread outlasts.
                    let view = p.view(&*micro, Rgba::from(self.border));
                    self.sample_in::<_, N, QUADS>(&view, c, out);
                }
            }
        }
    }

    /// [`Avx2::sample`] on the source `src`. Each step runs over all blocks
    /// before the next, so the blocks' long dependency chains overlap.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn sample_in<S: LaneSource + ?Sized, const N: usize, const QUADS: bool>(
        &self,
        src: &S,
        c: &[Coords8; N],
        out: &mut [[Vec4; 8]; N],
    ) {
        // SAFETY: the caller upholds the contract in `# Safety`.
        unsafe {
            match self.filter {
                LaneFilter::Aniso { max_aniso } => {
                    for (c, out) in c.iter().zip(out.iter_mut()) {
                        self.aniso(src, c, max_aniso, out);
                    }
                }
                LaneFilter::Nearest => {
                    for (c, out) in c.iter().zip(out.iter_mut()) {
                        self.nearest(src, c, out);
                    }
                }
                LaneFilter::Ewa => {
                    for (c, out) in c.iter().zip(out.iter_mut()) {
                        self.ewa(src, c, out);
                    }
                }
                LaneFilter::Bilinear | LaneFilter::Trilinear => {
                    self.blocks::<S, N, QUADS>(src, c, out)
                }
            }
        }
    }
}

/// The lanes of lookups `start`..`start` + 32 of `n`, a lookup at a time
/// (lookups past `n` repeat the one at `start`).
///
/// # Safety
/// Only for functions compiled with AVX2, into which it is inlined; the
/// CPU must support AVX2.
#[inline(always)]
unsafe fn group_of(get: &impl Fn(usize) -> TexCoord, start: usize, n: usize) -> [Coords8; 4] {
    let mut a = [[0f32; 8]; 24];
    for k in 0..32 {
        let i = start + k;
        let c = get(if i < n { i } else { start });
        let (b, l) = (6 * (k / 8), k % 8);
        let fields = [c.uv.x, c.uv.y, c.dx.x, c.dx.y, c.dy.x, c.dy.y];
        for (f, x) in fields.into_iter().enumerate() {
            a[b + f][l] = x;
        }
    }
    // SAFETY: unaligned loads of eight floats from arrays of eight, with
    // AVX2 (the caller's contract).
    let lanes = |b: usize| unsafe {
        Coords8 {
            u: _mm256_loadu_ps(a[6 * b].as_ptr()),
            v: _mm256_loadu_ps(a[6 * b + 1].as_ptr()),
            dudx: _mm256_loadu_ps(a[6 * b + 2].as_ptr()),
            dvdx: _mm256_loadu_ps(a[6 * b + 3].as_ptr()),
            dudy: _mm256_loadu_ps(a[6 * b + 4].as_ptr()),
            dvdy: _mm256_loadu_ps(a[6 * b + 5].as_ptr()),
        }
    };
    [lanes(0), lanes(1), lanes(2), lanes(3)]
}

impl Avx2<'_> {
    /// `out[i]` = the lookup of `get(i)`: four blocks of eight at a time,
    /// as the renderer calls [`Avx2::sample`]; a last partial group
    /// repeats its first lookup in the lanes past the end.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn sample_with(&self, get: impl Fn(usize) -> TexCoord, out: &mut [Rgba]) {
        let n = out.len();
        // SAFETY: the caller upholds the contract in `# Safety`.
        unsafe { self.groups(|start| group_of(&get, start, n), out) }
    }

    /// [`Avx2::sample_with`] of flat arrays: whole groups' fields are read
    /// eight lookups at a time, two loads each.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA; `f` holds `out.len()` lookups.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn sample_flat(&self, f: super::Flat<'_>, out: &mut [Rgba]) {
        let n = out.len();
        assert!(f.uv.len() >= 2 * n && [f.dx, f.dy].iter().flatten().all(|d| d.len() >= 2 * n));
        // The u and v of lookups `at`..`at` + 8 of (u, v) pairs `a`, or zero.
        let pairs = |a: Option<&[f32]>, at: usize| match a {
            // SAFETY: AVX2 is enabled here; `at` + 8 <= n (the caller's
            // whole groups), and `a` holds 2 n floats (asserted above).
            Some(a) => unsafe { load_pairs(a.as_ptr().add(2 * at)) },
            None => (_mm256_setzero_ps(), _mm256_setzero_ps()),
        };
        let block = |at: usize| {
            let ((u, v), (dudx, dvdx), (dudy, dvdy)) =
                (pairs(Some(f.uv), at), pairs(f.dx, at), pairs(f.dy, at));
            Coords8 {
                u,
                v,
                dudx,
                dvdx,
                dudy,
                dvdy,
            }
        };
        let group = |start: usize| {
            if start + 32 <= n {
                [
                    block(start),
                    block(start + 8),
                    block(start + 16),
                    block(start + 24),
                ]
            } else {
                // SAFETY: AVX2 is enabled here.
                unsafe { group_of(&|i| f.get(i), start, n) }
            }
        };
        // SAFETY: the caller upholds the contract in `# Safety`.
        unsafe { self.groups(group, out) }
    }

    /// `out` in groups of 32 lookups, `group(start)` giving the lanes of
    /// those from `start`.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA.
    #[inline(always)]
    unsafe fn groups(&self, group: impl Fn(usize) -> [Coords8; 4], out: &mut [Rgba]) {
        // SAFETY: the caller upholds the contract in `# Safety`.
        unsafe {
            let n = out.len();
            // Level-0 filters on scattered lookups wait on memory: the rows of
            // the next group are asked for before this group is read.
            let ahead = matches!(self.filter, LaneFilter::Nearest | LaneFilter::Bilinear);
            let mut next = (n > 0).then(|| group(0));
            // Every group writes all of it (lanes past the end included).
            let mut v = [[Vec4::ZERO; 8]; 4];
            for (g, o) in out.chunks_mut(32).enumerate() {
                let Some(c) = next.take() else { break };
                let start = 32 * (g + 1);
                if start < n {
                    let following = group(start);
                    if ahead {
                        self.prefetch_level0(&following);
                    }
                    next = Some(following);
                }
                self.sample::<4, false>(&c, &mut v);
                for (o, v) in o.iter_mut().zip(v.as_flattened()) {
                    *o = Rgba::from(*v);
                }
            }
        }
    }

    /// Asks the memory system for the two level-0 rows each of `c`'s
    /// lookups reads (its texel and the one below, wrapped approximately:
    /// a wrong guess only costs a wasted fetch).
    ///
    /// # Safety
    ///
    /// Only for functions compiled with AVX2, into which it is inlined; the CPU
    /// must support AVX2. Prefetches never fault, so any coordinates are safe.
    #[inline(always)]
    unsafe fn prefetch_level0(&self, c: &[Coords8; 4]) {
        // SAFETY: the caller upholds the contract in `# Safety`.
        unsafe {
            let (base, bytes) = match &self.store {
                Store::Unorm16(l) => (l[0].texels().as_ptr().cast::<i8>(), 8),
                Store::Wide(l) => (l[0].texels().as_ptr().cast::<i8>(), 8),
                Store::Bytes(l) => (l.texels().as_ptr().cast::<i8>(), 4),
                Store::Float(l) => (l[0].texels().as_ptr().cast::<i8>(), 16),
                // Tiles are not at addresses known ahead.
                Store::Cached(_) => return,
            };
            for c in c {
                prefetch_rows(
                    (base, bytes),
                    (c.u, c.v),
                    (self.width, self.height),
                    self.wrap,
                );
            }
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
        // SAFETY: the caller upholds the contract in `# Safety`.
        unsafe {
            match p.quad {
                None => self.row::<N, false>(p, QuadRow::Top, first, out),
                Some(row) => self.row::<N, true>(p, row, first, out),
            }
        }
    }

    /// [`Avx2::sample_row`] with the exact derivatives, or with `QUAD` the
    /// quad's (`row` the quads' row the planes' row is).
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn row<const N: usize, const QUAD: bool>(
        &self,
        p: &RowPlanes,
        row: QuadRow,
        first: usize,
        out: &mut [[Vec4; 8]; N],
    ) {
        // SAFETY: the caller upholds the contract in `# Safety`.
        unsafe {
            let step = _mm256_setr_ps(0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0);
            let zero = _mm256_setzero_ps();
            let mut coords = [Coords8 {
                u: zero,
                v: zero,
                dudx: zero,
                dvdx: zero,
                dudy: zero,
                dvdy: zero,
            }; N];
            // A plain loop of intrinsics: an `array::from_fn` closure here was
            // not inlined (10% more instructions a W1 frame).
            let set = _mm256_set1_ps;
            for (b, c) in coords.iter_mut().enumerate() {
                let dx = _mm256_add_ps(step, set((first + 8 * b) as f32));
                let q = _mm256_add_ps(set(p.q[0]), _mm256_mul_ps(dx, set(p.q[1])));
                let r = _mm256_div_ps(set(1.0), q);
                let fu = _mm256_add_ps(set(p.u[0]), _mm256_mul_ps(dx, set(p.u[1])));
                let fv = _mm256_add_ps(set(p.v[0]), _mm256_mul_ps(dx, set(p.v[1])));
                let (u, v) = (_mm256_mul_ps(fu, r), _mm256_mul_ps(fv, r));
                c.u = u;
                c.v = v;
                // d(F / Q) = (dF - (F / Q) dQ) / Q at this lane, or at the
                // quad's top-left lane (an even one: the first sub-pixel is
                // at an even column) over Q at its right and lower
                // neighbours, as `RowPlanes::at`: the quad's other row on
                // the planes, each value taken from the even or odd lane.
                let (u0, v0, rx, ry) = if !QUAD {
                    (u, v, r, r)
                } else {
                    let s = set(if row == QuadRow::Top { 1.0 } else { -1.0 });
                    let qo = _mm256_add_ps(q, _mm256_mul_ps(s, set(p.q[2])));
                    let ro = _mm256_div_ps(set(1.0), qo);
                    if row == QuadRow::Top {
                        (
                            _mm256_moveldup_ps(u),
                            _mm256_moveldup_ps(v),
                            _mm256_movehdup_ps(r),
                            _mm256_moveldup_ps(ro),
                        )
                    } else {
                        let fuo = _mm256_add_ps(fu, _mm256_mul_ps(s, set(p.u[2])));
                        let fvo = _mm256_add_ps(fv, _mm256_mul_ps(s, set(p.v[2])));
                        (
                            _mm256_moveldup_ps(_mm256_mul_ps(fuo, ro)),
                            _mm256_moveldup_ps(_mm256_mul_ps(fvo, ro)),
                            _mm256_movehdup_ps(ro),
                            _mm256_moveldup_ps(r),
                        )
                    }
                };
                c.dudx = _mm256_mul_ps(
                    _mm256_sub_ps(set(p.u[1]), _mm256_mul_ps(u0, set(p.q[1]))),
                    rx,
                );
                c.dvdx = _mm256_mul_ps(
                    _mm256_sub_ps(set(p.v[1]), _mm256_mul_ps(v0, set(p.q[1]))),
                    rx,
                );
                c.dudy = _mm256_mul_ps(
                    _mm256_sub_ps(set(p.u[2]), _mm256_mul_ps(u0, set(p.q[2]))),
                    ry,
                );
                c.dvdy = _mm256_mul_ps(
                    _mm256_sub_ps(set(p.v[2]), _mm256_mul_ps(v0, set(p.q[2]))),
                    ry,
                );
            }
            self.sample::<N, QUAD>(&coords, out);
        }
    }
}
