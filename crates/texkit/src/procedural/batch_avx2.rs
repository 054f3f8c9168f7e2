//! AVX2 form of [`super::batch`]'s eight-point noise: floors, lattice
//! hashes (the permutation as a 32-bit table read with `vpgatherdd`),
//! gradients, fades and lerps all in 256-bit registers. The same operations
//! in the same order as the portable lanes (no FMA), so both give the same
//! bits; the batch tests compare them with the f64 reference.

use std::arch::x86_64::*;

use super::batch::LANES;

/// The tables the kernel reads.
pub(super) struct Tables<'a> {
    /// The doubled permutation, widened to i32 for gathers.
    pub perm: &'a [i32; 512],
    /// Gradient components by hash (Perlin 1985's table).
    pub gx: &'a [f32],
    pub gy: &'a [f32],
    pub gz: &'a [f32],
    pub mask: i32,
    pub quintic: bool,
}

/// 2^63 as f32: at and beyond it `f as i64` saturates to i64::MAX, whose
/// low byte is 255; every f32 from 2^31 up to it is a multiple of 256.
const SATURATES: f32 = 9_223_372_036_854_775_808.0;

/// Noise at eight points.
///
/// # Safety
/// The CPU must have AVX2; `t.gx`, `t.gy` and `t.gz` must hold an entry
/// for every value of `hash & t.mask`.
#[inline]
#[target_feature(enable = "avx2")]
pub(super) unsafe fn eight(t: &Tables, p: &[[f32; 3]; LANES]) -> [f32; LANES] {
    // SAFETY: the caller upholds the contract in `# Safety`.
    unsafe {
        let mut axes = [[0f32; LANES]; 3];
        for (k, q) in p.iter().enumerate() {
            for a in 0..3 {
                axes[a][k] = q[a];
            }
        }
        let abs = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fff_ffff));
        let inf = _mm256_set1_ps(f32::INFINITY);
        let byte = _mm256_set1_epi32(255);
        let mut finite = _mm256_castsi256_ps(_mm256_set1_epi32(-1));
        let mut r = [_mm256_setzero_ps(); 3];
        let mut cell = [_mm256_setzero_si256(); 3];
        for a in 0..3 {
            let x = _mm256_loadu_ps(axes[a].as_ptr());
            let ok = _mm256_cmp_ps::<_CMP_LT_OQ>(_mm256_and_ps(x, abs), inf);
            finite = _mm256_and_ps(finite, ok);
            let x = _mm256_and_ps(x, ok);
            let f = _mm256_floor_ps(x);
            r[a] = _mm256_sub_ps(x, f);
            // Out of i32 range the conversion gives 0x8000_0000 (low byte 0),
            // as `f as i64 & 255` does there, except where i64 saturates high.
            let high =
                _mm256_castps_si256(_mm256_cmp_ps::<_CMP_GE_OQ>(f, _mm256_set1_ps(SATURATES)));
            let c = _mm256_and_si256(_mm256_cvttps_epi32(f), byte);
            cell[a] = _mm256_or_si256(c, _mm256_and_si256(high, byte));
        }
        let base = t.perm.as_ptr();
        let perm = |i: __m256i| _mm256_i32gather_epi32::<4>(base, i);
        let one = _mm256_set1_epi32(1);
        let [x, y, z] = cell;
        let a = _mm256_add_epi32(perm(x), y);
        let (aa, ab) = (
            _mm256_add_epi32(perm(a), z),
            _mm256_add_epi32(perm(_mm256_add_epi32(a, one)), z),
        );
        let b = _mm256_add_epi32(perm(_mm256_add_epi32(x, one)), y);
        let (ba, bb) = (
            _mm256_add_epi32(perm(b), z),
            _mm256_add_epi32(perm(_mm256_add_epi32(b, one)), z),
        );
        let corners = [aa, ba, ab, bb].map(|c| [c, _mm256_add_epi32(c, one)]);
        let mask = _mm256_set1_epi32(t.mask);
        let zero = _mm256_setzero_ps();
        let onef = _mm256_set1_ps(1.0);
        let mut n = [zero; 8];
        for (c, slot) in n.iter_mut().enumerate() {
            let h = _mm256_and_si256(perm(corners[c & 3][c >> 2]), mask);
            let off = |bit: usize| if c >> bit & 1 == 1 { onef } else { zero };
            let (dx, dy, dz) = (
                _mm256_sub_ps(r[0], off(0)),
                _mm256_sub_ps(r[1], off(1)),
                _mm256_sub_ps(r[2], off(2)),
            );
            *slot = if t.quintic {
                grad_improved(h, dx, dy, dz)
            } else {
                let g = |table: &[f32]| _mm256_i32gather_ps::<4>(table.as_ptr(), h);
                _mm256_add_ps(
                    _mm256_add_ps(_mm256_mul_ps(g(t.gx), dx), _mm256_mul_ps(g(t.gy), dy)),
                    _mm256_mul_ps(g(t.gz), dz),
                )
            };
        }
        let fade = |v: __m256| {
            if t.quintic {
                // t^3 (t (6 t - 15) + 10)
                let inner = _mm256_add_ps(
                    _mm256_mul_ps(
                        v,
                        _mm256_sub_ps(_mm256_mul_ps(v, _mm256_set1_ps(6.0)), _mm256_set1_ps(15.0)),
                    ),
                    _mm256_set1_ps(10.0),
                );
                _mm256_mul_ps(_mm256_mul_ps(_mm256_mul_ps(v, v), v), inner)
            } else {
                // t^2 (3 - 2 t)
                _mm256_mul_ps(
                    _mm256_mul_ps(v, v),
                    _mm256_sub_ps(_mm256_set1_ps(3.0), _mm256_mul_ps(_mm256_set1_ps(2.0), v)),
                )
            }
        };
        let lerp = |s: __m256, a: __m256, b: __m256| {
            _mm256_add_ps(a, _mm256_mul_ps(s, _mm256_sub_ps(b, a)))
        };
        let (u, v, w) = (fade(r[0]), fade(r[1]), fade(r[2]));
        let y0 = lerp(v, lerp(u, n[0], n[1]), lerp(u, n[2], n[3]));
        let y1 = lerp(v, lerp(u, n[4], n[5]), lerp(u, n[6], n[7]));
        let value = _mm256_and_ps(lerp(w, y0, y1), finite);
        let mut out = [0f32; LANES];
        _mm256_storeu_ps(out.as_mut_ptr(), value);
        out
    }
}

/// Perlin's improved grad(): u = h < 8 ? x : y; v = h < 4 ? y : (h is 12
/// or 14 ? x : z); each negated by a hash bit; u + v.
///
/// # Safety
///
/// Only for functions compiled with AVX2, into which it is inlined; the CPU
/// must support AVX2.
#[inline(always)]
unsafe fn grad_improved(h: __m256i, x: __m256, y: __m256, z: __m256) -> __m256 {
    // SAFETY: the caller upholds the contract in `# Safety`.
    unsafe {
        let lt = |k: i32| _mm256_castsi256_ps(_mm256_cmpgt_epi32(_mm256_set1_epi32(k), h));
        let eq = |k: i32| _mm256_castsi256_ps(_mm256_cmpeq_epi32(_mm256_set1_epi32(k), h));
        let u = _mm256_blendv_ps(y, x, lt(8));
        let v = _mm256_blendv_ps(
            _mm256_blendv_ps(z, x, _mm256_or_ps(eq(12), eq(14))),
            y,
            lt(4),
        );
        let sign = |bit: i32, shift: i32| {
            let b = _mm256_and_si256(h, _mm256_set1_epi32(bit));
            _mm256_castsi256_ps(_mm256_sllv_epi32(b, _mm256_set1_epi32(shift)))
        };
        _mm256_add_ps(_mm256_xor_ps(u, sign(1, 31)), _mm256_xor_ps(v, sign(2, 30)))
    }
}
