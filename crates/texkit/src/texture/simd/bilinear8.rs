//! The AVX2 form of `texture/bilinear8.rs` (8-bit bilinear in fixed point
//! on linear 8-bit textures), eight lookups at a time with the same
//! operations: each axis placed by `wrap8::axis`, its fraction rounded to
//! 1/256 (`cvtps`, ties to even), the taps read as packed RGBA8: a row's
//! two by one 8-byte load a lookup when every lookup of the block has them
//! inside and side by side (most blocks), else by four gathers (the border
//! colour where a tap is outside a border axis or uv is not finite). The
//! reference's integer sum, factored: each row's (256 - fx) t0 + fx t1 by
//! one 16-bit multiply-add a channel pair, then (256 - fy) h0 + fy h1 in
//! 32 bits, rounded once. A test holds it equal to the scalar reference.

use std::arch::x86_64::*;

use super::lanes::{finite_mask, load_pairs, prefetch_rows};
use super::wrap8::axis;
use crate::image::Image;
use crate::texture::bilinear8::bilinear8;
use crate::texture::wrap::Wrap2;

/// `out[i]` = the 8-bit bilinear lookup of uv pair `i` of `uv`.
///
/// # Safety
/// The CPU must support AVX2 and FMA; `uv` holds 2 `out.len()` floats and
/// `level` fewer than 2^31 texels.
#[target_feature(enable = "avx2,fma")]
pub(crate) unsafe fn bilinear8_avx2(
    level: &Image<[u8; 4]>,
    uv: &[f32],
    wrap: Wrap2,
    border: [u8; 4],
    out: &mut [[u8; 4]],
) {
    // SAFETY: the caller upholds the contract in `# Safety`.
    unsafe {
        let (w, h) = (level.width() as i32, level.height() as i32);
        let (wv, hv) = (_mm256_set1_epi32(w), _mm256_set1_epi32(h));
        let base = level.texels().as_ptr().cast::<i32>();
        let bv = _mm256_set1_epi32(i32::from_le_bytes(border));
        let full = _mm256_set1_epi32(256);
        let scale = _mm256_set1_ps(256.0);
        let round = _mm256_set1_epi32(1 << 15);
        let one = _mm256_set1_epi32(1);
        let blocks = out.len() / 8;
        // Whether the last block's lookups were far apart: only then are
        // rows asked for ahead (on coherent lookups the prefetches cost a
        // quarter of the rate and save nothing).
        let mut scattered = true;
        let next_lane = _mm256_setr_epi32(1, 2, 3, 4, 5, 6, 7, 7);
        let near = _mm256_set1_epi32(NEAR);
        for b in 0..blocks {
            if scattered && b + AHEAD < blocks {
                prefetch_rows(
                    (base.cast(), 4),
                    load_pairs(uv.as_ptr().add(16 * (b + AHEAD))),
                    (w, h),
                    wrap,
                );
            }
            let (u, v) = load_pairs(uv.as_ptr().add(16 * b));
            let ok = _mm256_castps_si256(_mm256_and_ps(finite_mask(u), finite_mask(v)));
            let (u, v) = (
                _mm256_and_ps(u, _mm256_castsi256_ps(ok)),
                _mm256_and_ps(v, _mm256_castsi256_ps(ok)),
            );
            let ax = axis(u, wv, wrap.u);
            let ay = axis(v, hv, wrap.v);
            let fx = _mm256_cvtps_epi32(_mm256_mul_ps(ax.frac, scale));
            let fy = _mm256_cvtps_epi32(_mm256_mul_ps(ay.frac, scale));
            let (gx, gy) = (_mm256_sub_epi32(full, fx), _mm256_sub_epi32(full, fy));
            let (r0, r1) = (_mm256_mullo_epi32(ay.i0, wv), _mm256_mullo_epi32(ay.i1, wv));
            let (i00, i01) = (_mm256_add_epi32(r0, ax.i0), _mm256_add_epi32(r1, ax.i0));
            let step = _mm256_abs_epi32(_mm256_sub_epi32(
                _mm256_permutevar8x32_epi32(i00, next_lane),
                i00,
            ));
            scattered = _mm256_movemask_epi8(_mm256_cmpgt_epi32(step, near)) != 0;
            // Each row's two taps as 16-bit channel pairs (tap 0, tap 1)
            // of lookups (k, k + 4), k = 0..3, in the halves of rows[row][k].
            let all_in = _mm256_and_si256(
                _mm256_and_si256(ok, _mm256_and_si256(ax.in0, ax.in1)),
                _mm256_and_si256(ay.in0, ay.in1),
            );
            let adjacent = _mm256_cmpeq_epi32(ax.i1, _mm256_add_epi32(ax.i0, one));
            let rows = if _mm256_movemask_epi8(_mm256_and_si256(all_in, adjacent)) == -1 {
                // Every lookup's taps are inside and side by side: a row's
                // two in one 8-byte load.
                [pair_rows(base, i00), pair_rows(base, i01)]
            } else {
                let (i10, i11) = (_mm256_add_epi32(r0, ax.i1), _mm256_add_epi32(r1, ax.i1));
                let tap = |i: __m256i, inx: __m256i, iny: __m256i| {
                    let m = _mm256_and_si256(_mm256_and_si256(inx, iny), ok);
                    // Indices are wrapped into the level where the mask is set.
                    _mm256_mask_i32gather_epi32::<4>(bv, base, i, m)
                };
                [
                    gathered_rows(tap(i00, ax.in0, ay.in0), tap(i10, ax.in1, ay.in0)),
                    gathered_rows(tap(i01, ax.in0, ay.in1), tap(i11, ax.in1, ay.in1)),
                ]
            };
            // Horizontal: (256 - fx) t0 + fx t1 per channel, by one
            // multiply-add of 16-bit pairs; vertical: (256 - fy) h0 + fy h1
            // in 32 bits (the reference's sum, factored), rounded once.
            let wx = _mm256_or_si256(gx, _mm256_slli_epi32::<16>(fx));
            let spread = |x: __m256i, k: usize| match k {
                0 => _mm256_shuffle_epi32::<0x00>(x),
                1 => _mm256_shuffle_epi32::<0x55>(x),
                2 => _mm256_shuffle_epi32::<0xaa>(x),
                _ => _mm256_shuffle_epi32::<0xff>(x),
            };
            let mut o = [_mm256_setzero_si256(); 4];
            for (k, o) in o.iter_mut().enumerate() {
                let w = spread(wx, k);
                let h0 = _mm256_madd_epi16(rows[0][k], w);
                let h1 = _mm256_madd_epi16(rows[1][k], w);
                let sum = _mm256_add_epi32(
                    _mm256_mullo_epi32(h0, spread(gy, k)),
                    _mm256_mullo_epi32(h1, spread(fy, k)),
                );
                *o = _mm256_srli_epi32::<16>(_mm256_add_epi32(sum, round));
            }
            // (k | k + 4) channel quads back to lookups 0..7 in order.
            let packed = _mm256_packus_epi16(
                _mm256_packus_epi32(o[0], o[1]),
                _mm256_packus_epi32(o[2], o[3]),
            );
            _mm256_storeu_si256(out.as_mut_ptr().add(8 * b).cast(), packed);
        }
        for i in 8 * blocks..out.len() {
            out[i] = bilinear8(level, uv[2 * i], uv[2 * i + 1], wrap, border);
        }
    }
}

/// Blocks ahead whose rows are asked for: scattered lookups wait on memory.
const AHEAD: usize = 2;

/// Texels between neighbouring lookups beyond which a block counts as
/// scattered (a cache line holds 16).
const NEAR: i32 = 64;

/// A row's two side-by-side taps of eight lookups (`i`: the first tap's
/// index), one 8-byte load a lookup: as [`gathered_rows`] lays them out.
///
/// # Safety
///
/// Only for functions compiled with AVX2, into which it is inlined; the CPU
/// must support AVX2. `base` + `i` and the texel after it are inside the
/// level for every lane.
#[inline(always)]
unsafe fn pair_rows(base: *const i32, i: __m256i) -> [__m256i; 4] {
    // SAFETY: the caller upholds the contract in `# Safety`.
    unsafe {
        let mut at = [0i32; 8];
        _mm256_storeu_si256(at.as_mut_ptr().cast(), i);
        let load = |l: usize| _mm_loadl_epi64(base.add(at[l] as usize).cast());
        // Bytes (r0 g0 b0 a0 r1 g1 b1 a1) to (r0 r1 g0 g1 b0 b1 a0 a1).
        let order = _mm_setr_epi8(0, 4, 1, 5, 2, 6, 3, 7, 8, 12, 9, 13, 10, 14, 11, 15);
        std::array::from_fn(|k| {
            let two = _mm_unpacklo_epi64(load(k), load(k + 4));
            _mm256_cvtepu8_epi16(_mm_shuffle_epi8(two, order))
        })
    }
}

/// Two gathered taps of eight lookups (RGBA8 in 32-bit lanes) as 16-bit
/// channel pairs (t0, t1): element k holds lookup k in its low half and
/// lookup k + 4 in its high half, channels in order.
///
/// # Safety
///
/// Only for functions compiled with AVX2, into which it is inlined; the CPU
/// must support AVX2.
#[inline(always)]
unsafe fn gathered_rows(t0: __m256i, t1: __m256i) -> [__m256i; 4] {
    // SAFETY: the caller upholds the contract in `# Safety`.
    unsafe {
        let zero = _mm256_setzero_si256();
        // Bytes interleaved: lookups (0, 1 | 4, 5) and (2, 3 | 6, 7).
        let (a, b) = (_mm256_unpacklo_epi8(t0, t1), _mm256_unpackhi_epi8(t0, t1));
        [
            _mm256_unpacklo_epi8(a, zero),
            _mm256_unpackhi_epi8(a, zero),
            _mm256_unpacklo_epi8(b, zero),
            _mm256_unpackhi_epi8(b, zero),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::wrap::WrapMode;

    #[test]
    fn the_lane_form_equals_the_scalar_reference() {
        if !(is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma")) {
            return;
        }
        let bytes: Vec<[u8; 4]> = (0..61 * 19u32)
            .map(|i| {
                [
                    (i * 97 % 256) as u8,
                    (i * 31 % 256) as u8,
                    (i * 7 % 256) as u8,
                    (i % 256) as u8,
                ]
            })
            .collect();
        let img = Image::from_vec(61, 19, bytes).unwrap();
        let n = 4099;
        let mut uv: Vec<f32> = (0..2 * n)
            .map(|k| ((k as f32) * 0.618_034).fract() * 5.0 - 2.0)
            .collect();
        // Far, non-finite and edge coordinates too.
        for (k, x) in [
            1e9f32,
            -1e9,
            f32::NAN,
            f32::INFINITY,
            0.0,
            1.0,
            0.5 / 61.0,
            -0.0,
        ]
        .iter()
        .enumerate()
        {
            uv[2 * k] = *x;
            uv[2 * k + 3] = *x;
        }
        for mode in [
            WrapMode::Repeat,
            WrapMode::Mirror,
            WrapMode::Clamp,
            WrapMode::Border,
        ] {
            let wrap = Wrap2::both(mode);
            let border = [9, 99, 199, 255];
            let mut lanes = vec![[0u8; 4]; n];
            // SAFETY: AVX2 and FMA checked above; uv holds 2 n floats.
            unsafe { bilinear8_avx2(&img, &uv, wrap, border, &mut lanes) };
            for (i, got) in lanes.iter().enumerate() {
                let want = bilinear8(&img, uv[2 * i], uv[2 * i + 1], wrap, border);
                assert_eq!(
                    *got,
                    want,
                    "{mode} lookup {i} at {} {}",
                    uv[2 * i],
                    uv[2 * i + 1]
                );
            }
        }
    }
}
