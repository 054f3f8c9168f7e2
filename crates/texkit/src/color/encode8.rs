//! Linear light to 8-bit RGBA, many texels at a time: the colour channels
//! through [`linear_to_srgb8`] (or [`unorm8`] for data), alpha through
//! [`unorm8`]. What PNG output and the batch path's 8-bit results
//! (`Texture2D::sample_arrays_u8`) write.
//!
//! The scalar loop is the reference. The AVX2 form encodes two texels (eight
//! values) a step with the same table lookups: the bucket by a 32-bit
//! gather at its byte, its threshold by a float gather, one comparison, and
//! `unorm8`'s clamp, scale and truncation; a test holds the two equal on
//! every kind of value. W1's 1024^2 output encodes in 2.2 ms against the
//! scalar loop's 3.1 (two threads, the first writes of the 4 MB output
//! included; docs/PERFORMANCE.md, "The fixed costs around a frame").

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;

use super::{linear_to_srgb8, unorm8, Rgba};
#[cfg(target_arch = "x86_64")]
use super::{srgb8_encoder, BUCKET_BASE, BUCKET_SHIFT};

/// `dst[i]` = `src[i]` in 8 bits: colour through the sRGB curve when
/// `srgb` (else as `unorm8`), alpha linear. Lengths must match.
pub fn encode_rgba8(src: &[Rgba], dst: &mut [[u8; 4]], srgb: bool) {
    assert_eq!(src.len(), dst.len(), "one output texel an input texel");
    #[cfg(target_arch = "x86_64")]
    if crate::cpu::avx2_allowed() {
        // SAFETY: the CPU has AVX2 (`avx2_allowed` checked it); the lengths
        // match (asserted above).
        unsafe { encode_avx2(src, dst, srgb) };
        return;
    }
    encode_scalar(src, dst, srgb);
}

/// The reference: a texel at a time.
fn encode_scalar(src: &[Rgba], dst: &mut [[u8; 4]], srgb: bool) {
    let colour: fn(f32) -> u8 = if srgb { linear_to_srgb8 } else { unorm8 };
    for (o, c) in dst.iter_mut().zip(src) {
        *o = [colour(c.r), colour(c.g), colour(c.b), unorm8(c.a)];
    }
}

/// [`encode_scalar`] two texels a step.
///
/// # Safety
///
/// The CPU must support AVX2; callers check it (`avx2_allowed`).
/// `src.len() == dst.len()`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn encode_avx2(src: &[Rgba], dst: &mut [[u8; 4]], srgb: bool) {
    let pairs = src.len() / 2;
    // SAFETY: the caller upholds the contract in `# Safety`; every load and
    // store below is inside `src` and `dst` (pair p covers texels 2p and
    // 2p + 1 < len), and the gathers' indices are clamped into the tables.
    unsafe {
        let e = srgb8_encoder();
        let zero = _mm256_setzero_ps();
        // Alpha lanes (3 and 7) always take unorm8.
        let alpha = _mm256_castsi256_ps(_mm256_setr_epi32(0, 0, 0, -1, 0, 0, 0, -1));
        let colour_srgb = if srgb {
            _mm256_xor_ps(alpha, _mm256_castsi256_ps(_mm256_set1_epi32(-1)))
        } else {
            zero
        };
        let (t0, t254) = (
            _mm256_set1_ps(e.thresholds[0]),
            _mm256_set1_ps(e.thresholds[254]),
        );
        let base = _mm256_set1_epi32(BUCKET_BASE as i32);
        let izero = _mm256_setzero_si256();
        let (half, scale, one) = (
            _mm256_set1_ps(0.5),
            _mm256_set1_ps(255.0),
            _mm256_set1_ps(1.0),
        );
        let bytes = _mm256_set1_epi32(0xff);
        for p in 0..pairs {
            let l = _mm256_loadu_ps(src.as_ptr().add(2 * p).cast());
            // sRGB: below the first threshold (and NaN) 0, at or above the
            // last 255, else the bucket's code plus one comparison.
            let low = _mm256_cmp_ps::<_CMP_NGE_UQ>(l, t0);
            let high = _mm256_cmp_ps::<_CMP_GE_OQ>(l, t254);
            let b = _mm256_srli_epi32::<{ BUCKET_SHIFT as i32 }>(_mm256_sub_epi32(
                _mm256_castps_si256(l),
                base,
            ));
            // Lanes between the first and last thresholds have a bucket
            // (l in [2^-13, 1)); the others read bucket 0, and their code
            // comes from `low` or `high`.
            let b = _mm256_andnot_si256(_mm256_castps_si256(_mm256_or_ps(low, high)), b);
            let c = _mm256_and_si256(
                _mm256_i32gather_epi32::<1>(e.bucket.as_ptr().cast(), b),
                bytes,
            );
            let c = _mm256_min_epi32(c, _mm256_set1_epi32(254));
            let t = _mm256_i32gather_ps::<4>(e.thresholds.as_ptr(), c);
            let up = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_GE_OQ>(l, t));
            let code = _mm256_sub_epi32(c, up);
            let code = _mm256_blendv_epi8(code, bytes, _mm256_castps_si256(high));
            let s = _mm256_andnot_si256(_mm256_castps_si256(low), code);
            // unorm8: NaN 0, clamped to [0, 1], (l 255 + 0.5) truncated.
            let finite = _mm256_cmp_ps::<_CMP_ORD_Q>(l, l);
            let clamped = _mm256_min_ps(_mm256_max_ps(_mm256_and_ps(l, finite), zero), one);
            let u = _mm256_cvttps_epi32(_mm256_add_ps(_mm256_mul_ps(clamped, scale), half));
            let v = _mm256_blendv_epi8(u, s, _mm256_castps_si256(colour_srgb));
            // Eight 32-bit codes to eight bytes, in order.
            let w = _mm256_packus_epi32(v, izero);
            let w = _mm256_packus_epi16(w, izero);
            let lo = _mm256_castsi256_si128(w);
            let hi = _mm256_extracti128_si256::<1>(w);
            let out = _mm_unpacklo_epi32(lo, hi);
            _mm_storel_epi64(dst.as_mut_ptr().add(2 * p).cast(), out);
        }
    }
    if src.len() % 2 == 1 {
        let n = src.len() - 1;
        encode_scalar(&src[n..], &mut dst[n..], srgb);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Values of every kind: the thresholds and their neighbours, specials,
    /// out of range, and a sweep over the float bit patterns in [0, 2].
    #[cfg(target_arch = "x86_64")]
    fn values() -> Vec<f32> {
        let e = srgb8_encoder();
        let mut v: Vec<f32> = e
            .thresholds
            .iter()
            .flat_map(|&t| {
                [
                    t,
                    f32::from_bits(t.to_bits() - 1),
                    f32::from_bits(t.to_bits() + 1),
                ]
            })
            .collect();
        v.extend([
            0.0,
            -0.0,
            1.0,
            -1.0,
            2.0,
            f32::NAN,
            -f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::MIN_POSITIVE,
            1e-30,
            f32::MAX,
            f32::MIN,
        ]);
        v.extend((0..0x4000_0000u32).step_by(4099).map(f32::from_bits));
        v.extend(
            (0..0x4000_0000u32)
                .step_by(65_537)
                .map(|b| -f32::from_bits(b)),
        );
        v
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_lane_form_equals_the_scalar_encoder() {
        if !crate::cpu::avx2_allowed() {
            eprintln!("skipped: no AVX2 on this CPU");
            return;
        }
        let v = values();
        // An odd number of texels: the last takes the scalar tail.
        let src: Vec<Rgba> = v
            .chunks(4)
            .map(|c| {
                let g = |i: usize| c.get(i).copied().unwrap_or(0.5);
                Rgba::new(g(0), g(1), g(2), g(3))
            })
            .chain([Rgba::new(0.2, f32::NAN, 0.7, 0.5)])
            .collect();
        let src = if src.len() % 2 == 0 {
            &src[1..]
        } else {
            &src[..]
        };
        for srgb in [true, false] {
            let mut want = vec![[0u8; 4]; src.len()];
            encode_scalar(src, &mut want, srgb);
            let mut got = vec![[0u8; 4]; src.len()];
            // SAFETY: AVX2 checked above; the lengths match.
            unsafe { encode_avx2(src, &mut got, srgb) };
            for (i, (g, w)) in got.iter().zip(&want).enumerate() {
                assert_eq!(g, w, "texel {i} {:?} (srgb {srgb})", src[i]);
            }
        }
    }

    #[test]
    fn the_scalar_encoder_is_the_per_value_one() {
        let src = [
            Rgba::new(0.5, 0.001, 1.5, 0.25),
            Rgba::new(-1.0, f32::NAN, 0.04, 1.0),
        ];
        let mut out = [[0u8; 4]; 2];
        encode_rgba8(&src, &mut out, true);
        assert_eq!(
            out[0],
            [linear_to_srgb8(0.5), linear_to_srgb8(0.001), 255, 64]
        );
        assert_eq!(out[1], [0, 0, linear_to_srgb8(0.04), 255]);
        encode_rgba8(&src, &mut out, false);
        assert_eq!(out[0], [128, 0, 255, 64]);
    }
}
