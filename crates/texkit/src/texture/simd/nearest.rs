//! Nearest lookups in eight lanes, as `lookup.rs`'s `nearest`: the level-0
//! texel (floor(u W), floor(v H)), its indices wrapped by `remap`'s rules
//! ([`super::lanes::wrap`]); non-finite uv, or an index outside a border
//! axis, gives the border colour.

use std::arch::x86_64::*;

use glam::Vec4;

use super::avx2::Avx2;
use super::lanes::{finite_mask, inside, wrap, Coords8};
use crate::texture::lookup::COORD_LIMIT;
use crate::texture::source::LaneSource;
use crate::texture::wrap::WrapMode;

impl Avx2<'_> {
    /// Eight nearest lookups, as `lookup::nearest`: the level-0
    /// texel containing uv, its indices wrapped by `remap`'s rules
    /// (non-finite uv, or an index outside a border axis: the border).
    ///
    /// # Safety
    ///
    /// The CPU must support AVX2 and FMA; callers check it (`simd_path`,
    /// `avx2_allowed`) before dispatching here.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn nearest<S: LaneSource + ?Sized>(
        &self,
        src: &S,
        c: &Coords8,
        out: &mut [Vec4; 8],
    ) {
        // SAFETY: the caller upholds the contract in `# Safety`.
        unsafe {
            let ok = _mm256_and_ps(finite_mask(c.u), finite_mask(c.v));
            let (x, in_x) = nearest_axis(_mm256_and_ps(c.u, ok), self.width, self.wrap.u);
            let (y, in_y) = nearest_axis(_mm256_and_ps(c.v, ok), self.height, self.wrap.v);
            let idx = _mm256_add_epi32(_mm256_mullo_epi32(y, _mm256_set1_epi32(self.width)), x);
            let hit = _mm256_and_si256(_mm256_castps_si256(ok), _mm256_and_si256(in_x, in_y));
            let hit = _mm256_movemask_ps(_mm256_castsi256_ps(hit));
            let mut at = [0i32; 8];
            _mm256_storeu_si256(at.as_mut_ptr().cast(), idx);
            read(src, &at, hit, self.scale, self.border, out);
        }
    }
}

/// Level-0 texels `at` of the `hit` lanes of `src`, in linear light (the
/// stored numbers times `scale`); the border elsewhere.
///
/// # Safety
///
/// Only for functions compiled with AVX2, into which it is inlined; the CPU
/// must support AVX2. Every `hit` lane's index in `at` must be inside level 0.
#[inline(always)]
unsafe fn read<S: LaneSource + ?Sized>(
    src: &S,
    at: &[i32; 8],
    hit: i32,
    scale: f32,
    border: Vec4,
    out: &mut [Vec4; 8],
) {
    // SAFETY: the caller upholds the contract in `# Safety`.
    unsafe {
        let mut level0 = src.lanes(_mm256_setzero_si256());
        let scale = _mm_set1_ps(scale);
        for (lane, o) in out.iter_mut().enumerate() {
            *o = if hit & (1 << lane) != 0 {
                // The indices are wrapped into level 0: in bounds.
                Vec4::from(_mm_mul_ps(S::raw(&mut level0, lane, at[lane]), scale))
            } else {
                border
            };
        }
    }
}

/// The nearest texel's index on an axis of `n` texels, as `lookup::nearest`
/// and `remap` compute it, and whether the lookup reads it (false only
/// outside a border axis). `t` finite.
///
/// # Safety
///
/// The CPU must support AVX2; callers check it (`simd_path`, `avx2_allowed`)
/// before dispatching here.
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn nearest_axis(t: __m256, n: i32, mode: WrapMode) -> (__m256i, __m256i) {
    // SAFETY: the caller upholds the contract in `# Safety`.
    unsafe {
        let lim = _mm256_set1_ps(COORD_LIMIT);
        let x = _mm256_mul_ps(t, _mm256_set1_ps(n as f32));
        let x = _mm256_min_ps(
            _mm256_max_ps(x, _mm256_sub_ps(_mm256_setzero_ps(), lim)),
            lim,
        );
        let i = _mm256_cvttps_epi32(_mm256_floor_ps(x));
        let nv = _mm256_set1_epi32(n);
        wrap(i, nv, mode, inside(i, nv))
    }
}
