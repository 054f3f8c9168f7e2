//! The wrap rules of `texture/wrap.rs` on eight lanes: `reduce`, `wrap`
//! (an index and whether it is inside), and one axis's bilinear taps
//! (`axis`: both indices wrapped, the second's weight, inside-masks for the
//! border). Each computes what its scalar definition computes, with the
//! same operations in the same order; `lanes.rs`'s tests pin them to the
//! definitions.

use std::arch::x86_64::*;

use crate::texture::lookup::COORD_LIMIT;
use crate::texture::wrap::WrapMode;

/// Indices, weights and inside-masks of one axis.
pub(super) struct AxisV {
    pub(super) i0: __m256i,
    pub(super) i1: __m256i,
    pub(super) frac: __m256,
    pub(super) in0: __m256i,
    pub(super) in1: __m256i,
}

/// floor(x) as integers and as floats, for |x| < 2^31.
///
/// # Safety
///
/// Only for functions compiled with AVX2, into which it is inlined; the CPU
/// must support AVX2.
#[inline(always)]
unsafe fn floor_to_int(x: __m256) -> (__m256i, __m256) {
    // SAFETY: the caller upholds the contract in `# Safety`.
    unsafe {
        let f = _mm256_floor_ps(x);
        (_mm256_cvttps_epi32(f), f)
    }
}

/// floor(t) for any finite t, as the portable `floor_f32`.
///
/// # Safety
///
/// Only for functions compiled with AVX2, into which it is inlined; the CPU
/// must support AVX2.
#[inline(always)]
unsafe fn floor_any(t: __m256) -> __m256 {
    // SAFETY: the caller upholds the contract in `# Safety`.
    unsafe {
        // Beyond 2^23 every f32 is an integer and floor is the identity,
        // which `_mm256_floor_ps` already gives.
        _mm256_floor_ps(t)
    }
}

/// Bilinear taps on one axis of `n` texels: the two indices wrapped by `mode`
/// and the weight of the second.
///
/// # Safety
///
/// Only for functions compiled with AVX2, into which it is inlined; the CPU
/// must support AVX2.
#[inline(always)]
pub(super) unsafe fn axis(t: __m256, n: __m256i, mode: WrapMode) -> AxisV {
    // SAFETY: the caller upholds the contract in `# Safety`.
    unsafe {
        let nf = _mm256_cvtepi32_ps(n);
        let one = _mm256_set1_epi32(1);
        let zero = _mm256_setzero_si256();
        let half = _mm256_set1_ps(0.5);
        let all = _mm256_set1_epi32(-1);
        match mode {
            WrapMode::Repeat => {
                let r = _mm256_sub_ps(t, floor_any(t));
                let x = _mm256_sub_ps(_mm256_mul_ps(r, nf), half);
                let (i, f) = floor_to_int(x);
                let frac = _mm256_sub_ps(x, f);
                // i in [-1, n - 1]: i0 = i < 0 ? i + n : i; i1 = i + 1 >= n ? i + 1 - n : i + 1.
                let neg = _mm256_cmpgt_epi32(zero, i);
                let i0 = _mm256_add_epi32(i, _mm256_and_si256(neg, n));
                let ip = _mm256_add_epi32(i, one);
                let over = _mm256_cmpgt_epi32(ip, _mm256_sub_epi32(n, one));
                let i1 = _mm256_sub_epi32(ip, _mm256_and_si256(over, n));
                AxisV {
                    i0,
                    i1,
                    frac,
                    in0: all,
                    in1: all,
                }
            }
            WrapMode::Mirror => {
                let r = _mm256_sub_ps(
                    t,
                    _mm256_mul_ps(_mm256_set1_ps(2.0), floor_any(_mm256_mul_ps(t, half))),
                );
                let x = _mm256_sub_ps(_mm256_mul_ps(r, nf), half);
                let (i, f) = floor_to_int(x);
                let frac = _mm256_sub_ps(x, f);
                AxisV {
                    i0: mirror_fold(i, n),
                    i1: mirror_fold(_mm256_add_epi32(i, one), n),
                    frac,
                    in0: all,
                    in1: all,
                }
            }
            WrapMode::Clamp | WrapMode::Border => {
                let lim = _mm256_set1_ps(COORD_LIMIT);
                let x = _mm256_mul_ps(t, nf);
                let x = _mm256_min_ps(
                    _mm256_max_ps(x, _mm256_sub_ps(_mm256_setzero_ps(), lim)),
                    lim,
                );
                let x = _mm256_sub_ps(x, half);
                let (i, f) = floor_to_int(x);
                let frac = _mm256_sub_ps(x, f);
                let ip = _mm256_add_epi32(i, one);
                // Only a border axis drops taps; a clamped one keeps them all.
                let (in0, in1) = if mode == WrapMode::Border {
                    (inside(i, n), inside(ip, n))
                } else {
                    (all, all)
                };
                AxisV {
                    i0: clamp_index(i, n),
                    i1: clamp_index(ip, n),
                    frac,
                    in0,
                    in1,
                }
            }
        }
    }
}

/// Mirror wrap of indices in [-1, 2n]: j >= 2n: j - 2n; then j < 0: -1 - j;
/// j >= n: 2n - 1 - j.
///
/// # Safety
///
/// Only for functions compiled with AVX2, into which it is inlined; the CPU
/// must support AVX2.
#[inline(always)]
unsafe fn mirror_fold(j: __m256i, n: __m256i) -> __m256i {
    // SAFETY: the caller upholds the contract in `# Safety`.
    unsafe {
        let one = _mm256_set1_epi32(1);
        let n2 = _mm256_add_epi32(n, n);
        let ge2n = _mm256_cmpgt_epi32(j, _mm256_sub_epi32(n2, one));
        let j = _mm256_sub_epi32(j, _mm256_and_si256(ge2n, n2));
        let neg = _mm256_cmpgt_epi32(_mm256_setzero_si256(), j);
        let high = _mm256_cmpgt_epi32(j, _mm256_sub_epi32(n, one));
        let j_low = _mm256_sub_epi32(_mm256_set1_epi32(-1), j);
        let j_high = _mm256_sub_epi32(_mm256_sub_epi32(n2, one), j);
        let j = _mm256_blendv_epi8(j, j_low, neg);
        _mm256_blendv_epi8(j, j_high, high)
    }
}

/// Indices clamped into [0, n).
///
/// # Safety
///
/// Only for functions compiled with AVX2, into which it is inlined; the CPU
/// must support AVX2.
#[inline(always)]
unsafe fn clamp_index(j: __m256i, n: __m256i) -> __m256i {
    // SAFETY: the caller upholds the contract in `# Safety`.
    unsafe {
        let last = _mm256_sub_epi32(n, _mm256_set1_epi32(1));
        _mm256_min_epi32(_mm256_max_epi32(j, _mm256_setzero_si256()), last)
    }
}

/// All ones where 0 <= j < n.
///
/// # Safety
///
/// Only for functions compiled with AVX2, into which it is inlined; the CPU
/// must support AVX2.
#[inline(always)]
pub(super) unsafe fn inside(j: __m256i, n: __m256i) -> __m256i {
    // SAFETY: the caller upholds the contract in `# Safety`.
    unsafe {
        _mm256_andnot_si256(
            _mm256_cmpgt_epi32(_mm256_setzero_si256(), j),
            _mm256_cmpgt_epi32(n, j),
        )
    }
}

/// `w` where `m` is all ones, zero elsewhere.
///
/// # Safety
///
/// Only for functions compiled with AVX2, into which it is inlined; the CPU
/// must support AVX2.
#[inline(always)]
pub(super) unsafe fn masked(w: __m256, m: __m256i) -> __m256 {
    // SAFETY: the caller upholds the contract in `# Safety`.
    unsafe { _mm256_and_ps(w, _mm256_castsi256_ps(m)) }
}

/// `wrap::reduce` in eight lanes.
///
/// # Safety
///
/// The CPU must support AVX2; callers check it (`simd_path`, `avx2_allowed`)
/// before dispatching here.
#[inline]
#[target_feature(enable = "avx2")]
pub(super) unsafe fn reduce(t: __m256, mode: WrapMode) -> __m256 {
    match mode {
        WrapMode::Repeat => _mm256_sub_ps(t, _mm256_floor_ps(t)),
        WrapMode::Mirror => _mm256_sub_ps(
            t,
            _mm256_mul_ps(
                _mm256_set1_ps(2.0),
                _mm256_floor_ps(_mm256_mul_ps(_mm256_set1_ps(0.5), t)),
            ),
        ),
        WrapMode::Clamp | WrapMode::Border => t,
    }
}

/// [`remap`](crate::texture::wrap::remap) in eight lanes, for AVX2 callers: the indices
/// wrapped, and all ones where the lookup reads the texel (zero only off a
/// border axis, whose index is then clamped into the level); `inside` is
/// 0 <= i < n.
///
/// # Safety
///
/// Only for functions compiled with AVX2, into which it is inlined; the CPU
/// must support AVX2.
#[inline(always)]
pub(super) unsafe fn wrap(
    i: __m256i,
    n: __m256i,
    mode: WrapMode,
    inside: __m256i,
) -> (__m256i, __m256i) {
    // SAFETY: the caller upholds the contract in `# Safety`.
    unsafe {
        let all = _mm256_set1_epi32(-1);
        let last = _mm256_sub_epi32(n, _mm256_set1_epi32(1));
        let clamped = _mm256_min_epi32(_mm256_max_epi32(i, _mm256_setzero_si256()), last);
        match mode {
            WrapMode::Repeat => (rem_euclid(i, n), all),
            WrapMode::Mirror => {
                let period = _mm256_add_epi32(n, n);
                let m = rem_euclid(i, period);
                let back = _mm256_sub_epi32(_mm256_sub_epi32(period, _mm256_set1_epi32(1)), m);
                (
                    _mm256_blendv_epi8(m, back, _mm256_cmpgt_epi32(m, last)),
                    all,
                )
            }
            WrapMode::Clamp => (clamped, all),
            // Outside: any index in the level (its weight goes to the border).
            WrapMode::Border => (clamped, inside),
        }
    }
}

/// i mod n in [0, n) for n > 0: the quotient floor(i / n) in f64, where it
/// is exact for these magnitudes, then i - q n.
///
/// # Safety
///
/// Only for functions compiled with AVX2, into which it is inlined; the CPU
/// must support AVX2.
#[inline(always)]
unsafe fn rem_euclid(i: __m256i, n: __m256i) -> __m256i {
    // SAFETY: the caller upholds the contract in `# Safety`.
    unsafe {
        let q = |x: __m128i, n: __m128i| {
            _mm256_cvtpd_epi32(_mm256_floor_pd(_mm256_div_pd(
                _mm256_cvtepi32_pd(x),
                _mm256_cvtepi32_pd(n),
            )))
        };
        let lo = q(_mm256_castsi256_si128(i), _mm256_castsi256_si128(n));
        let hi = q(
            _mm256_extracti128_si256::<1>(i),
            _mm256_extracti128_si256::<1>(n),
        );
        let q = _mm256_set_m128i(hi, lo);
        _mm256_sub_epi32(i, _mm256_mullo_epi32(q, n))
    }
}
