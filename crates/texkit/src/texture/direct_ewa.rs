//! Heckbert's EWA ([`super::ewa`]) for eight lookups at once, for the
//! renderer's direct path ([`super::direct`]).
//!
//! Each lane's plan (its levels, their shares and ellipses) comes from
//! [`super::ewa::plan`], a lane at a time. Then the ellipses of all lanes
//! on their first level, and then on their second, are walked together:
//! chord j of every lane at once (its extent by the operations of
//! `LevelEllipse::chord`), and within it texel m of every lane at once,
//! the weights, the wrap of the indices and the texel offsets in SIMD and
//! only the texel reads a lane at a time. A lane past its chords or its
//! chord's texels adds nothing. Walking one lane at a time spent most of
//! its time on the set-up of short chords (W1's average 6.6 texels).
//!
//! The weights and the texels a lane reads are those of the scalar walk;
//! the sums are added in another order, so results agree to rounding
//! (about 1e-6 relative). Needs AVX2 and FMA.

use std::arch::x86_64::*;

use glam::Vec4;

use super::ewa::{LevelEllipse, TABLE_SIZE, WEIGHTS};
use super::texel::Texel;
use super::wrap::{Wrap2, WrapMode};

/// The weighted texel sums (raw texel units), total weights and border
/// weights of eight lanes' walks on one level each.
pub(crate) struct Sums {
    pub raw: [Vec4; 8],
    pub total: [f32; 8],
    pub border: [f32; 8],
}

/// One level of each of eight lanes: its texels, its size and its ellipse
/// (`None`: the lane walks nothing).
pub(crate) struct Walk<'a, T> {
    pub texels: [&'a [T]; 8],
    pub width: [i32; 8],
    pub height: [i32; 8],
    pub ellipse: [Option<LevelEllipse>; 8],
}

/// Walks the eight lanes' ellipses of `walk` with wrap modes `wrap`.
///
/// # Safety
/// The CPU must support AVX2 and FMA.
#[target_feature(enable = "avx2,fma")]
pub(crate) unsafe fn walk<T: Texel>(walk: &Walk<'_, T>, wrap: Wrap2) -> Sums {
    let zero = _mm256_setzero_ps();
    let field = |f: fn(&LevelEllipse) -> f32| {
        let a: [f32; 8] = std::array::from_fn(|l| walk.ellipse[l].as_ref().map_or(0.0, f));
        _mm256_loadu_ps(a.as_ptr())
    };
    let (a, b, c) = (field(|e| e.a), field(|e| e.b), field(|e| e.c));
    let (ci, co) = (field(|e| e.ci), field(|e| e.co));
    let (extent, inv_2a, k) = (field(|e| e.extent), field(|e| e.inv_2a), field(|e| e.k));
    let flags: [i32; 8] =
        std::array::from_fn(|l| walk.ellipse[l].map_or(0, |e| -i32::from(e.rows)));
    let active: [i32; 8] = std::array::from_fn(|l| -i32::from(walk.ellipse[l].is_some()));
    let rows = _mm256_loadu_si256(flags.as_ptr().cast());
    let active = _mm256_loadu_si256(active.as_ptr().cast());
    let w = _mm256_loadu_si256(walk.width.as_ptr().cast());
    let h = _mm256_loadu_si256(walk.height.as_ptr().cast());
    let (n_inner, n_outer) = (
        _mm256_blendv_epi8(h, w, rows),
        _mm256_blendv_epi8(w, h, rows),
    );
    let bases: [*const T; 8] = std::array::from_fn(|l| walk.texels[l].as_ptr());
    let ceil = |x: __m256| _mm256_cvttps_epi32(_mm256_ceil_ps(x));
    let floor = |x: __m256| _mm256_cvttps_epi32(_mm256_floor_ps(x));
    let j_lo = ceil(_mm256_sub_ps(co, extent));
    let j_hi = floor(_mm256_add_ps(co, extent));
    let one = _mm256_set1_epi32(1);
    let chords = _mm256_and_si256(active, _mm256_add_epi32(_mm256_sub_epi32(j_hi, j_lo), one));
    let four_a = _mm256_mul_ps(_mm256_set1_ps(4.0), a);
    let neg_b = _mm256_sub_ps(zero, b);
    let lut = _mm256_set1_ps((TABLE_SIZE - 1) as f32);
    let mut sums = Sums {
        raw: [Vec4::ZERO; 8],
        total: [0.0; 8],
        border: [0.0; 8],
    };
    let mut total = zero;
    let mut border = zero;
    for jj in 0..hmax(chords) {
        let jv = _mm256_set1_epi32(jj);
        let j = _mm256_add_epi32(j_lo, jv);
        let live = _mm256_cmpgt_epi32(chords, jv);
        // The chord, as `LevelEllipse::chord`: the same operations, no FMA.
        let y = _mm256_sub_ps(_mm256_cvtepi32_ps(j), co);
        let disc = _mm256_sub_ps(four_a, _mm256_mul_ps(_mm256_mul_ps(k, y), y));
        let live = _mm256_and_si256(
            live,
            _mm256_castps_si256(_mm256_cmp_ps::<_CMP_GT_OQ>(disc, zero)),
        );
        let mid = _mm256_mul_ps(_mm256_mul_ps(neg_b, y), inv_2a);
        let half = _mm256_mul_ps(_mm256_sqrt_ps(disc), inv_2a);
        let centre = _mm256_add_ps(ci, mid);
        let i0 = ceil(_mm256_sub_ps(centre, half));
        let i1 = floor(_mm256_add_ps(centre, half));
        let len = _mm256_and_si256(live, _mm256_add_epi32(_mm256_sub_epi32(i1, i0), one));
        let longest = hmax(len);
        if longest <= 0 {
            continue;
        }
        let by = _mm256_mul_ps(b, y);
        let cyy = _mm256_mul_ps(_mm256_mul_ps(c, y), y);
        let (o, o_in) = wrap_axes(j, n_outer, rows, live, wrap.v, wrap.u);
        for m in 0..longest {
            let mv = _mm256_set1_epi32(m);
            let i = _mm256_add_epi32(i0, mv);
            let live = _mm256_cmpgt_epi32(len, mv);
            // The weight, as `Chord::weight` and `weight_index`.
            let x = _mm256_sub_ps(_mm256_cvtepi32_ps(i), ci);
            let r2 = _mm256_add_ps(
                _mm256_mul_ps(_mm256_add_ps(_mm256_mul_ps(a, x), by), x),
                cyy,
            );
            let t = _mm256_add_ps(_mm256_mul_ps(r2, lut), _mm256_set1_ps(0.5));
            let t = _mm256_min_ps(_mm256_max_ps(t, zero), lut);
            let wt = _mm256_mask_i32gather_ps::<4>(
                zero,
                WEIGHTS.as_ptr(),
                _mm256_cvttps_epi32(t),
                _mm256_castsi256_ps(live),
            );
            let (ii, i_in) = wrap_axes(i, n_inner, rows, live, wrap.u, wrap.v);
            let inside = _mm256_castsi256_ps(_mm256_and_si256(o_in, i_in));
            total = _mm256_add_ps(total, wt);
            border = _mm256_add_ps(border, _mm256_andnot_ps(inside, wt));
            let tx = _mm256_blendv_epi8(o, ii, rows);
            let ty = _mm256_blendv_epi8(ii, o, rows);
            let at = _mm256_add_epi32(_mm256_mullo_epi32(ty, w), tx);
            let reads = _mm256_and_si256(live, _mm256_castps_si256(inside));
            let mut reads = _mm256_movemask_ps(_mm256_castsi256_ps(reads)) as u32;
            let mut ats = [0i32; 8];
            let mut wts = [0f32; 8];
            _mm256_storeu_si256(ats.as_mut_ptr().cast(), at);
            _mm256_storeu_ps(wts.as_mut_ptr(), wt);
            while reads != 0 {
                let l = reads.trailing_zeros() as usize;
                reads &= reads - 1;
                // Wrapped into the lane's level: in bounds.
                let texel = T::raw_sse(bases[l].add(ats[l] as usize));
                let acc: __m128 = sums.raw[l].into();
                sums.raw[l] = _mm_fmadd_ps(texel, _mm_set1_ps(wts[l]), acc).into();
            }
        }
    }
    _mm256_storeu_ps(sums.total.as_mut_ptr(), total);
    _mm256_storeu_ps(sums.border.as_mut_ptr(), border);
    sums
}

/// The largest lane.
#[inline(always)]
unsafe fn hmax(x: __m256i) -> i32 {
    let m = _mm_max_epi32(_mm256_castsi256_si128(x), _mm256_extracti128_si256::<1>(x));
    let m = _mm_max_epi32(m, _mm_shuffle_epi32::<0b01_00_11_10>(m));
    let m = _mm_max_epi32(m, _mm_shuffle_epi32::<0b10_11_00_01>(m));
    _mm_cvtsi128_si32(m)
}

/// Indices `i` on an axis of `n` texels wrapped by `remap`'s rules, and
/// all ones where the lookup reads the texel (zero only off a border
/// axis); mode `on_rows` in the `rows` lanes, `on_columns` in the others.
/// Only the `live` lanes matter.
#[inline(always)]
unsafe fn wrap_axes(
    i: __m256i,
    n: __m256i,
    rows: __m256i,
    live: __m256i,
    on_rows: WrapMode,
    on_columns: WrapMode,
) -> (__m256i, __m256i) {
    let all = _mm256_set1_epi32(-1);
    let inside = _mm256_andnot_si256(
        _mm256_cmpgt_epi32(_mm256_setzero_si256(), i),
        _mm256_cmpgt_epi32(n, i),
    );
    if _mm256_movemask_epi8(_mm256_or_si256(inside, _mm256_xor_si256(live, all))) == -1 {
        return (i, all);
    }
    if on_rows == on_columns {
        return wrap(i, n, on_rows, inside);
    }
    let (a, a_in) = wrap(i, n, on_rows, inside);
    let (b, b_in) = wrap(i, n, on_columns, inside);
    (
        _mm256_blendv_epi8(b, a, rows),
        _mm256_blendv_epi8(b_in, a_in, rows),
    )
}

/// [`super::wrap::remap`] in eight lanes; `inside` is 0 <= i < n.
#[inline(always)]
unsafe fn wrap(i: __m256i, n: __m256i, mode: WrapMode, inside: __m256i) -> (__m256i, __m256i) {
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

/// i mod n in [0, n) for n > 0: the quotient floor(i / n) in f64, where it
/// is exact for these magnitudes, then i - q n.
#[inline(always)]
unsafe fn rem_euclid(i: __m256i, n: __m256i) -> __m256i {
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
