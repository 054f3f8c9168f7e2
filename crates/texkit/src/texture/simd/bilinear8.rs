//! The AVX2 form of `texture/bilinear8.rs` (8-bit bilinear in fixed point
//! on linear 8-bit textures), eight lookups at a time with the same
//! operations: each axis placed by `wrap8::axis`, its fraction rounded to
//! 1/256 (`cvtps`, ties to even), the four taps gathered as packed RGBA8
//! (the border colour where a tap is outside a border axis or uv is not
//! finite), each channel weighted in 32-bit lanes and rounded once. A test
//! holds it equal to the scalar reference.

use std::arch::x86_64::*;

use super::lanes::{finite_mask, load_pairs};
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
        let byte = _mm256_set1_epi32(0xff);
        let blocks = out.len() / 8;
        for b in 0..blocks {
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
            let weights = [
                _mm256_mullo_epi32(gx, gy),
                _mm256_mullo_epi32(fx, gy),
                _mm256_mullo_epi32(gx, fy),
                _mm256_mullo_epi32(fx, fy),
            ];
            let (r0, r1) = (_mm256_mullo_epi32(ay.i0, wv), _mm256_mullo_epi32(ay.i1, wv));
            let idx = [
                _mm256_add_epi32(r0, ax.i0),
                _mm256_add_epi32(r0, ax.i1),
                _mm256_add_epi32(r1, ax.i0),
                _mm256_add_epi32(r1, ax.i1),
            ];
            let inside = [
                _mm256_and_si256(ax.in0, ay.in0),
                _mm256_and_si256(ax.in1, ay.in0),
                _mm256_and_si256(ax.in0, ay.in1),
                _mm256_and_si256(ax.in1, ay.in1),
            ];
            let mut sums = [_mm256_setzero_si256(); 4];
            for k in 0..4 {
                let m = _mm256_and_si256(inside[k], ok);
                // Indices are wrapped into the level where the mask is set.
                let t = _mm256_mask_i32gather_epi32::<4>(bv, base, idx[k], m);
                for (c, s) in sums.iter_mut().enumerate() {
                    let ch = _mm256_and_si256(
                        _mm256_srlv_epi32(t, _mm256_set1_epi32(8 * c as i32)),
                        byte,
                    );
                    *s = _mm256_add_epi32(*s, _mm256_mullo_epi32(ch, weights[k]));
                }
            }
            let mut packed = _mm256_setzero_si256();
            for (c, s) in sums.iter().enumerate() {
                let o = _mm256_srli_epi32::<16>(_mm256_add_epi32(*s, round));
                packed = _mm256_or_si256(
                    packed,
                    _mm256_sllv_epi32(o, _mm256_set1_epi32(8 * c as i32)),
                );
            }
            _mm256_storeu_si256(out.as_mut_ptr().add(8 * b).cast(), packed);
        }
        for i in 8 * blocks..out.len() {
            out[i] = bilinear8(level, uv[2 * i], uv[2 * i + 1], wrap, border);
        }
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
