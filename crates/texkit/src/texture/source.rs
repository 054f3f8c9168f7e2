//! Texel sources: where a pyramid's texels live, as every kernel reads
//! them. A kernel is written once, generic over [`Source`] (the scalar
//! definitions) or [`LaneSource`] (the eight-lane forms), and
//! monomorphized for each place texels live, so no dynamic dispatch sits
//! in an inner loop:
//!
//! - levels in memory, in their stored format (`[u8; 4]`, `[u16; 4]` or
//!   f32 [`Rgba`](crate::color::Rgba)): a slice of [`Resident`] grids, such
//!   as `[Image<T>]`;
//! - the tile cache's tiles, read through a thread's micro-cache
//!   (`cache::CachedView`).
//!
//! The one match over storage (`mipmap::Levels`) happens once a batch, in
//! the sampler, which then calls the kernel for that source.

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;

use super::texel::{Grid, Texel};
#[cfg(target_arch = "x86_64")]
use crate::image::Image;

/// A pyramid's levels, as the scalar definitions read them.
pub(crate) trait Source {
    /// The stored texel format.
    type T: Texel;
    /// One level.
    type Level<'s>: Grid<T = Self::T>
    where
        Self: 's;
    /// How many levels there are (at least one).
    fn level_count(&self) -> usize;
    /// Level `k` (below [`Source::level_count`]); cheap, no allocation.
    fn level(&self, k: usize) -> Self::Level<'_>;
}

/// A source the lane forms read: eight lookups' texels at once, each lane
/// on its own level. `Lanes` is what a block of eight lanes holds for its
/// levels (in memory: the address of each lane's level).
#[cfg(target_arch = "x86_64")]
pub(crate) trait LaneSource: Source {
    /// Eight lanes' levels.
    type Lanes<'s>
    where
        Self: 's;
    /// The levels `k` of eight lanes.
    ///
    /// # Safety
    /// Only for functions compiled with AVX2, into which it is inlined.
    /// Every lane of `k` is below [`Source::level_count`].
    unsafe fn lanes(&self, k: __m256i) -> Self::Lanes<'_>;
    /// Texel `i` (row-major: y W + x) of lane `lane`'s level, as
    /// [`Texel::raw_sse`] loads it (unscaled f32 lanes). `lanes` is mutable
    /// so that a source may remember the level it last found.
    ///
    /// # Safety
    /// Only for functions compiled with AVX2, into which it is inlined.
    /// `i` is inside the lane's level.
    unsafe fn raw(lanes: &mut Self::Lanes<'_>, lane: usize, i: i32) -> __m128;
    /// Bilinear's four taps `i` (row-major) of lane `lane`'s level, as
    /// [`LaneSource::raw`].
    ///
    /// # Safety
    /// As for [`LaneSource::raw`], for every `i`.
    #[inline(always)]
    unsafe fn raw_taps(lanes: &mut Self::Lanes<'_>, lane: usize, i: [i32; 4]) -> [__m128; 4] {
        // SAFETY: the caller upholds the contract in `# Safety`.
        i.map(|i| unsafe { Self::raw(lanes, lane, i) })
    }
    /// Each lane's level's first texel, when the levels are in memory
    /// (gathers read texels by address); `None` otherwise.
    fn addresses<'l>(lanes: &'l Self::Lanes<'_>) -> Option<&'l [*const Self::T; 8]>;
}

/// A level held whole in memory, row-major (what the lane forms read by
/// address).
#[cfg(target_arch = "x86_64")]
pub(crate) trait Resident: Grid {
    /// Its texels, row by row.
    fn texels(&self) -> &[Self::T];
}

#[cfg(target_arch = "x86_64")]
impl<T: Texel> Resident for Image<T> {
    #[inline(always)]
    fn texels(&self) -> &[T] {
        Image::texels(self)
    }
}

#[cfg(target_arch = "x86_64")]
impl<G: Resident> Resident for &G {
    #[inline(always)]
    fn texels(&self) -> &[G::T] {
        (**self).texels()
    }
}

impl<G: Grid> Source for [G] {
    type T = G::T;
    type Level<'s>
        = &'s G
    where
        G: 's;
    #[inline(always)]
    fn level_count(&self) -> usize {
        self.len()
    }
    #[inline(always)]
    fn level(&self, k: usize) -> &G {
        &self[k]
    }
}

#[cfg(target_arch = "x86_64")]
impl<G: Resident> LaneSource for [G] {
    type Lanes<'s>
        = [*const G::T; 8]
    where
        G: 's;

    #[inline(always)]
    unsafe fn lanes(&self, k: __m256i) -> [*const G::T; 8] {
        // SAFETY: the caller upholds the contract in `# Safety`.
        unsafe {
            let first = _mm256_cvtsi256_si32(k);
            if _mm256_movemask_epi8(_mm256_cmpeq_epi32(k, _mm256_set1_epi32(first))) == -1 {
                // Neighbouring pixels mostly share their level: one lookup.
                return [self.get_unchecked(first as usize).texels().as_ptr(); 8];
            }
            let mut ks = [0i32; 8];
            _mm256_storeu_si256(ks.as_mut_ptr().cast(), k);
            ks.map(|k| self.get_unchecked(k as usize).texels().as_ptr())
        }
    }

    #[inline(always)]
    unsafe fn raw(lanes: &mut [*const G::T; 8], lane: usize, i: i32) -> __m128 {
        // SAFETY: the caller upholds the contract in `# Safety`: the texel
        // is inside the lane's level.
        unsafe { G::T::raw_sse(lanes[lane].add(i as usize)) }
    }

    #[inline(always)]
    fn addresses(lanes: &[*const G::T; 8]) -> Option<&[*const G::T; 8]> {
        Some(lanes)
    }
}
