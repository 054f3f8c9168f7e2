//! The taps of eight bilinear lookups on one level and how their texels
//! are summed: `lookup.rs`'s bilinear, (x, y) = (u W - 0.5, v H - 0.5) and
//! the four texels around it, each index wrapped ([`super::lanes::taps_v`]).
//! Used by the bilinear, trilinear and aniso lane forms.

use std::arch::x86_64::*;
use std::mem::MaybeUninit;

use glam::Vec4;

use super::avx2::Avx2;
use super::lanes::taps_v;
use crate::color::Rgba;
use crate::texture::cache::{with_micro, CachedPyramid};
use crate::texture::texel::{Grid, Texel};

/// One level's taps of eight lookups, the level blend folded into the weights.
pub(super) struct LevelTaps {
    pub(super) idx: [[i32; 8]; 4],
    pub(super) weight: [[f32; 8]; 4],
    pub(super) border: [f32; 8],
}

impl Avx2<'_> {
    /// The taps of eight lookups on levels `k`, weighted by `share`, into
    /// `out`, every field written (it may start uninitialised: zeroing
    /// taps that are then overwritten was 7% of the instructions). Only for
    /// callers compiled with AVX2 and FMA, into which it is inlined (a
    /// `target_feature` function cannot be forced inline, and aniso's
    /// calls to it were not inlined: 364M against 340M instructions a W1
    /// frame).
    ///
    /// # Safety
    ///
    /// Only for functions compiled with AVX2 and FMA, into which it is inlined;
    /// the CPU must support AVX2 and FMA. `levels` and `k` as `Sampler` makes
    /// them (every lane's level exists).
    #[inline(always)]
    pub(super) unsafe fn taps<'t>(
        &self,
        u: __m256,
        v: __m256,
        k: __m256i,
        share: __m256,
        out: &'t mut MaybeUninit<LevelTaps>,
    ) -> &'t LevelTaps {
        // SAFETY: the caller upholds the contract in `# Safety`.
        unsafe {
            let p = out.as_mut_ptr();
            // Level sizes by shifts: gathers are slow on many CPUs.
            let ione = _mm256_set1_epi32(1);
            let w = _mm256_max_epi32(_mm256_srlv_epi32(_mm256_set1_epi32(self.width), k), ione);
            let h = _mm256_max_epi32(_mm256_srlv_epi32(_mm256_set1_epi32(self.height), k), ione);
            let t = taps_v(u, v, w, h, self.wrap.u, self.wrap.v, self.texels.scale());
            for j in 0..4 {
                _mm256_storeu_si256((&raw mut (*p).idx[j]).cast(), t.idx[j]);
                _mm256_storeu_ps(
                    (&raw mut (*p).weight[j]).cast(),
                    _mm256_mul_ps(t.weight[j], share),
                );
            }
            let border = t.border.unwrap_or(_mm256_setzero_ps());
            _mm256_storeu_ps((&raw mut (*p).border).cast(), _mm256_mul_ps(border, share));
            out.assume_init_ref()
        }
    }
}

/// Adds the weighted texels of eight lookups' taps on one or two levels
/// (`taps[i]` on the levels whose texels start at `bases[i]`, a pointer a
/// lane) to the `live` lanes of `out`.
///
/// # Safety
///
/// Only for functions compiled with AVX2 and FMA, into which it is inlined; the
/// CPU must support AVX2 and FMA. `bases` and `taps` from `bases` and `taps` of
/// the same lookups: every live lane's tap indices are inside its level.
#[inline(always)]
pub(super) unsafe fn accumulate<T: Texel>(
    bases: &[[*const T; 8]; 2],
    taps: &[&LevelTaps],
    live: u32,
    out: &mut [Vec4; 8],
) {
    // SAFETY: the caller upholds the contract in `# Safety`.
    unsafe {
        for (lane, o) in out.iter_mut().enumerate() {
            if live & (1 << lane) == 0 {
                continue;
            }
            let mut acc: __m128 = (*o).into();
            for (t, base) in taps.iter().zip(bases) {
                // The taps are wrapped into the level: in bounds.
                let texels = base[lane];
                for j in 0..4 {
                    let texel = T::raw_sse(texels.add(t.idx[j][lane] as usize));
                    acc = _mm_fmadd_ps(texel, _mm_set1_ps(t.weight[j][lane]), acc);
                }
            }
            *o = Vec4::from(acc);
        }
    }
}

/// [`accumulate`] for a pyramid in the tile cache (`levels[i]`: each
/// lane's level for `taps[i]`): each lane's taps read through this thread's
/// micro-cache, the four of a level found in one tile lookup when they are
/// the 2 x 2 block of their first (no wrap between them), and summed in
/// [`accumulate`]'s order, so the results are its results on the same
/// texels. `border` is what a missing UDIM tile or an unreadable tile reads.
///
/// # Safety
///
/// Only for functions compiled with AVX2 and FMA, into which it is inlined; the
/// CPU must support AVX2 and FMA. `levels` and `taps` as for [`accumulate`]:
/// every live lane's level exists and its tap indices are inside it.
#[inline(always)]
pub(super) unsafe fn accumulate_cached(
    pyramid: &CachedPyramid,
    levels: [__m256i; 2],
    taps: &[&LevelTaps],
    live: u32,
    border: Vec4,
    out: &mut [Vec4; 8],
) {
    // SAFETY: the caller upholds the contract in `# Safety`.
    unsafe {
        let mut ks = [[0i32; 8]; 2];
        _mm256_storeu_si256(ks[0].as_mut_ptr().cast(), levels[0]);
        _mm256_storeu_si256(ks[1].as_mut_ptr().cast(), levels[1]);
        let border = Rgba::from(border);
        // This thread's micro-cache, taken out of its closure: a closure
        // is not compiled with this function's AVX2 and FMA, and its
        // intrinsics would become calls.
        let micro = with_micro(std::ptr::from_ref);
        // SAFETY: a thread-local lives until its thread exits, which this
        // call on the thread outlasts.
        let micro = &*micro;
        {
            // Neighbouring lanes mostly share their levels: each level's
            // grid is made once.
            let mut grids = [None, None];
            for (lane, o) in out.iter_mut().enumerate() {
                if live & (1 << lane) == 0 {
                    continue;
                }
                let mut acc: __m128 = (*o).into();
                for ((t, k), made) in taps.iter().zip(&ks).zip(&mut grids) {
                    let k = k[lane] as usize;
                    let grid = match made {
                        Some((at, g)) if *at == k => &*g,
                        _ => &made.insert((k, pyramid.grid(k, micro, border))).1,
                    };
                    let w = grid.width();
                    // Level widths are mostly powers of two: a shift.
                    let at = |i: i32| {
                        let i = i as u32;
                        if w.is_power_of_two() {
                            (i & (w - 1), i >> w.trailing_zeros())
                        } else {
                            (i % w, i / w)
                        }
                    };
                    let i0 = t.idx[0][lane];
                    let w = w as i32;
                    let quad = t.idx[1][lane] == i0 + 1
                        && t.idx[2][lane] == i0 + w
                        && t.idx[3][lane] == i0 + w + 1;
                    let texels = if quad {
                        let (x, y) = at(i0);
                        grid.quad(x, y)
                    } else {
                        std::array::from_fn(|j| {
                            let (x, y) = at(t.idx[j][lane]);
                            grid.texel(x, y)
                        })
                    };
                    for (j, texel) in texels.iter().enumerate() {
                        let texel = <Rgba as Texel>::raw_sse(texel);
                        acc = _mm_fmadd_ps(texel, _mm_set1_ps(t.weight[j][lane]), acc);
                    }
                }
                *o = Vec4::from(acc);
            }
        }
    }
}

/// Adds the border colour to the `live` lanes of `out` by the weight of
/// their taps that fell outside.
#[inline(always)]
pub(super) fn add_border(border: Vec4, taps: &[&LevelTaps], live: u32, out: &mut [Vec4; 8]) {
    for (lane, o) in out.iter_mut().enumerate() {
        if live & (1 << lane) != 0 {
            let w: f32 = taps.iter().map(|t| t.border[lane]).sum();
            *o += border * w;
        }
    }
}
