//! Bilinear and trilinear lookups in eight lanes, as the definitions in
//! `texture/lookup.rs` (bilinear is trilinear on level 0 alone): the level
//! of detail of each lane (the rules, operations and rounding of
//! [`level_of_detail`](crate::texture::filter::level_of_detail)), its two
//! levels (sizes by shifts), the taps of both levels (`bilinear.rs`) with
//! the level blend folded into the tap weights. The texels are then read a
//! lane at a time, each one load widened to four floats and accumulated
//! with a fused multiply-add; the second level's reads are skipped when no
//! lane of the block blends. Several blocks go through each step together,
//! so their long dependency chains (a division, a logarithm, the wrap
//! arithmetic) overlap.
//!
//! Parameters: the texture's wrap modes, border colour and LOD rule
//! (`component` by default).

use std::arch::x86_64::*;
use std::mem::MaybeUninit;

use glam::Vec4;

use super::avx2::{Avx2, LaneFilter};
use super::bilinear::{accumulate, add_border, LevelTaps};
use super::lanes::{finite_mask, Coords8};
use crate::texture::source::LaneSource;
use crate::texture::wrap::WrapMode;

impl Avx2<'_> {
    /// `N` blocks of eight bilinear or trilinear lookups into `out`.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn blocks<S: LaneSource + ?Sized, const N: usize, const QUADS: bool>(
        &self,
        src: &S,
        c: &[Coords8; N],
        out: &mut [[Vec4; 8]; N],
    ) {
        // SAFETY: the caller upholds the contract in `# Safety`.
        unsafe {
            let zero = _mm256_setzero_ps();
            let ok: [__m256; N] =
                std::array::from_fn(|b| _mm256_and_ps(finite_mask(c[b].u), finite_mask(c[b].v)));
            let u: [__m256; N] = std::array::from_fn(|b| _mm256_and_ps(c[b].u, ok[b]));
            let v: [__m256; N] = std::array::from_fn(|b| _mm256_and_ps(c[b].v, ok[b]));
            let izero = _mm256_setzero_si256();
            let sel: [(__m256i, __m256i, __m256); N] = if self.filter != LaneFilter::Trilinear {
                [(izero, izero, zero); N]
            } else if QUADS && N % 2 == 0 {
                // One level a quad: the footprints of two blocks' even lanes
                // in one vector, their levels spread back to both lanes of
                // each pair (the same bits as lane by lane).
                let mut sel = [(izero, izero, zero); N];
                for b in (0..N).step_by(2) {
                    let (x, y) = (&c[b], &c[b + 1]);
                    let even = |p: __m256, q: __m256| _mm256_shuffle_ps::<0b10_00_10_00>(p, q);
                    let both = Coords8 {
                        u: zero,
                        v: zero,
                        dudx: even(x.dudx, y.dudx),
                        dvdx: even(x.dvdx, y.dvdx),
                        dudy: even(x.dudy, y.dudy),
                        dvdy: even(x.dvdy, y.dvdy),
                    };
                    let (k0, k1, t) = self.levels(self.level_of_detail(&both));
                    sel[b] = (
                        _mm256_unpacklo_epi32(k0, k0),
                        _mm256_unpacklo_epi32(k1, k1),
                        _mm256_unpacklo_ps(t, t),
                    );
                    sel[b + 1] = (
                        _mm256_unpackhi_epi32(k0, k0),
                        _mm256_unpackhi_epi32(k1, k1),
                        _mm256_unpackhi_ps(t, t),
                    );
                }
                sel
            } else {
                let d: [__m256; N] = std::array::from_fn(|b| self.level_of_detail(&c[b]));
                std::array::from_fn(|b| self.levels(d[b]))
            };
            let one = _mm256_set1_ps(1.0);
            // Taps written in place: they are large to move.
            let mut first = [const { MaybeUninit::<LevelTaps>::uninit() }; N];
            let mut second = [const { MaybeUninit::<LevelTaps>::uninit() }; N];
            for b in 0..N {
                let (k0, _, t) = sel[b];
                self.taps(u[b], v[b], k0, _mm256_sub_ps(one, t), &mut first[b]);
            }
            // The second level only where some lane of the block blends.
            let blend: [bool; N] = std::array::from_fn(|b| {
                _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(sel[b].2, zero)) != 0
            });
            for b in (0..N).filter(|&b| blend[b]) {
                let (_, k1, t) = sel[b];
                self.taps(u[b], v[b], k1, t, &mut second[b]);
            }
            let border = _mm_loadu_ps(self.border.as_ref().as_ptr());
            let with_border = self.wrap.u == WrapMode::Border || self.wrap.v == WrapMode::Border;
            for b in 0..N {
                // Written above: every first level, the second where it blends.
                let one_level = [first[b].assume_init_ref()];
                let two_levels;
                let taps: &[&LevelTaps] = if blend[b] {
                    two_levels = [one_level[0], second[b].assume_init_ref()];
                    &two_levels
                } else {
                    &one_level
                };
                out[b] = [Vec4::ZERO; 8];
                let (k0, k1, _) = sel[b];
                let mut lanes = [src.lanes(k0), src.lanes(k1)];
                accumulate::<S>(&mut lanes, taps, 0xff, &mut out[b]);
                if with_border {
                    add_border(self.border, taps, 0xff, &mut out[b]);
                }
                let mut outside = !_mm256_movemask_ps(ok[b]) & 0xff;
                while outside != 0 {
                    out[b][outside.trailing_zeros() as usize] = Vec4::from(border);
                    outside &= outside - 1;
                }
            }
        }
    }
}
