//! AVX2 form of the eight-lane tap computation in [`super::kernel`]: the
//! wrap, floor, index and weight arithmetic of eight bilinear lookups in
//! 256-bit registers. It computes exactly what the portable lane loops
//! compute (same operations in the same order, no FMA), so both paths give
//! the same bits; tests compare them.

use std::arch::x86_64::*;

use super::kernel::{Lanes, Taps};
use super::lookup::COORD_LIMIT;
use super::wrap::WrapMode;

/// Indices, weights and inside-masks of one axis.
struct AxisV {
    i0: __m256i,
    i1: __m256i,
    frac: __m256,
    in0: __m256i,
    in1: __m256i,
}

#[inline(always)]
unsafe fn floor_to_int(x: __m256) -> (__m256i, __m256) {
    let f = _mm256_floor_ps(x);
    (_mm256_cvttps_epi32(f), f)
}

/// floor(t) for any finite t, as the portable `floor_f32`.
#[inline(always)]
unsafe fn floor_any(t: __m256) -> __m256 {
    // Beyond 2^23 every f32 is an integer and floor is the identity,
    // which `_mm256_floor_ps` already gives.
    _mm256_floor_ps(t)
}

#[inline(always)]
unsafe fn axis(t: __m256, n: __m256i, mode: WrapMode) -> AxisV {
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

/// Mirror wrap of indices in [-1, 2n]: j >= 2n: j - 2n; then j < 0: -1 - j;
/// j >= n: 2n - 1 - j.
#[inline(always)]
unsafe fn mirror_fold(j: __m256i, n: __m256i) -> __m256i {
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

#[inline(always)]
unsafe fn clamp_index(j: __m256i, n: __m256i) -> __m256i {
    let last = _mm256_sub_epi32(n, _mm256_set1_epi32(1));
    _mm256_min_epi32(_mm256_max_epi32(j, _mm256_setzero_si256()), last)
}

/// All ones where 0 <= j < n.
#[inline(always)]
unsafe fn inside(j: __m256i, n: __m256i) -> __m256i {
    _mm256_andnot_si256(
        _mm256_cmpgt_epi32(_mm256_setzero_si256(), j),
        _mm256_cmpgt_epi32(n, j),
    )
}

#[inline(always)]
unsafe fn masked(w: __m256, m: __m256i) -> __m256 {
    _mm256_and_ps(w, _mm256_castsi256_ps(m))
}

/// The taps of eight lookups in registers: flat texel indices, weights
/// (times `scale`) and, for border wrap, the border colour's weight.
pub(crate) struct TapsV {
    pub idx: [__m256i; 4],
    pub weight: [__m256; 4],
    pub border: Option<__m256>,
}

/// The taps of eight lookups at `u`, `v` on levels of `w` x `h` texels.
///
/// # Safety
/// Only for callers compiled with AVX2 (it is inlined into them); `u`, `v`
/// finite (see `kernel::gather_uv`).
#[inline(always)]
pub(crate) unsafe fn taps_v(
    u: __m256,
    v: __m256,
    wi: __m256i,
    hi: __m256i,
    mode_u: WrapMode,
    mode_v: WrapMode,
    scale: f32,
) -> TapsV {
    let ax = axis(u, wi, mode_u);
    let ay = axis(v, hi, mode_v);
    let r0 = _mm256_mullo_epi32(ay.i0, wi);
    let r1 = _mm256_mullo_epi32(ay.i1, wi);
    let idx = [
        _mm256_add_epi32(r0, ax.i0),
        _mm256_add_epi32(r0, ax.i1),
        _mm256_add_epi32(r1, ax.i0),
        _mm256_add_epi32(r1, ax.i1),
    ];
    let one = _mm256_set1_ps(1.0);
    let (fx, fy) = (ax.frac, ay.frac);
    let (x0, x1, y0, y1) = (_mm256_sub_ps(one, fx), fx, _mm256_sub_ps(one, fy), fy);
    let border = mode_u == WrapMode::Border || mode_v == WrapMode::Border;
    let (ix0, ix1, iy0, iy1) = if border {
        (
            masked(x0, ax.in0),
            masked(x1, ax.in1),
            masked(y0, ay.in0),
            masked(y1, ay.in1),
        )
    } else {
        (x0, x1, y0, y1)
    };
    let s = _mm256_set1_ps(scale);
    let wts = [
        _mm256_mul_ps(ix0, iy0),
        _mm256_mul_ps(ix1, iy0),
        _mm256_mul_ps(ix0, iy1),
        _mm256_mul_ps(ix1, iy1),
    ];
    let border = border.then(|| {
        let total = [
            _mm256_mul_ps(x0, y0),
            _mm256_mul_ps(x1, y0),
            _mm256_mul_ps(x0, y1),
            _mm256_mul_ps(x1, y1),
        ];
        let mut b = _mm256_sub_ps(total[0], wts[0]);
        for t in 1..4 {
            b = _mm256_add_ps(b, _mm256_sub_ps(total[t], wts[t]));
        }
        b
    });
    TapsV {
        idx,
        weight: wts.map(|w| _mm256_mul_ps(w, s)),
        border,
    }
}

/// The taps of eight lookups.
///
/// # Safety
/// The CPU must support AVX2; `u`, `v` finite (see `kernel::gather_uv`).
#[inline]
#[target_feature(enable = "avx2")]
pub(crate) unsafe fn taps(
    l: &Lanes,
    mode_u: WrapMode,
    mode_v: WrapMode,
    scale: f32,
    out: &mut Taps,
) {
    let t = taps_v(
        _mm256_loadu_ps(l.u.as_ptr()),
        _mm256_loadu_ps(l.v.as_ptr()),
        _mm256_loadu_si256(l.w.as_ptr().cast()),
        _mm256_loadu_si256(l.h.as_ptr().cast()),
        mode_u,
        mode_v,
        scale,
    );
    for (dst, i) in out.idx.iter_mut().zip(t.idx) {
        _mm256_storeu_si256(dst.as_mut_ptr().cast(), i);
    }
    for (dst, w) in out.weight.iter_mut().zip(t.weight) {
        _mm256_storeu_ps(dst.as_mut_ptr(), w);
    }
    if let Some(b) = t.border {
        _mm256_storeu_ps(out.border.as_mut_ptr(), b);
    }
}
