//! The taps of eight bilinear lookups on one level and how their texels
//! are summed: `lookup.rs`'s bilinear, (x, y) = (u W - 0.5, v H - 0.5) and
//! the four texels around it, each index wrapped ([`super::lanes::taps_v`]).
//! Used by the bilinear, trilinear and aniso lane forms.

use std::arch::x86_64::*;
use std::mem::MaybeUninit;

use glam::Vec4;

use super::avx2::Avx2;
use super::lanes::taps_v;
use crate::texture::source::LaneSource;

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
            let t = taps_v(u, v, w, h, self.wrap.u, self.wrap.v, self.scale);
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
/// (`taps[i]` on the levels `lanes[i]` of `S`, a level a lane) to the
/// `live` lanes of `out`.
///
/// # Safety
///
/// Only for functions compiled with AVX2 and FMA, into which it is inlined; the
/// CPU must support AVX2 and FMA. `lanes` and `taps` from `lanes` and `taps` of
/// the same lookups: every live lane's tap indices are inside its level.
#[inline(always)]
pub(super) unsafe fn accumulate<S: LaneSource + ?Sized>(
    lanes: &mut [S::Lanes<'_>],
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
            for (t, levels) in taps.iter().zip(lanes.iter_mut()) {
                // The taps are wrapped into the level: in bounds.
                let i = [
                    t.idx[0][lane],
                    t.idx[1][lane],
                    t.idx[2][lane],
                    t.idx[3][lane],
                ];
                let texels = S::raw_taps(levels, lane, i);
                for (j, texel) in texels.into_iter().enumerate() {
                    acc = _mm_fmadd_ps(texel, _mm_set1_ps(t.weight[j][lane]), acc);
                }
            }
            *o = Vec4::from(acc);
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
