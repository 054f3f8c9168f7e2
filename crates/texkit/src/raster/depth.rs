//! The depth test along one span: each pixel keeps the triangle with the
//! largest 1/w (nearest), in f64. The AVX2 form evaluates four pixels at a
//! time with the same operations in the same order as [`Plane::at`], so
//! both forms keep the same triangles.

use super::interp::Plane;

/// Tests the pixels `first`, `first + 1`, ... of row `y` (pixel-centre
/// coordinates `first + 0.5`, `y`) against `depth`, writing `t` into `id`
/// and its 1/w into `depth` where `plane` is nearer.
pub(crate) fn depth_span(
    plane: &Plane,
    first: i64,
    y: f64,
    depth: &mut [f64],
    id: &mut [u32],
    t: u32,
) {
    assert_eq!(depth.len(), id.len(), "one id a depth");
    #[cfg(target_arch = "x86_64")]
    if crate::cpu::avx2_allowed() {
        // SAFETY: the CPU has AVX2 (`avx2_allowed` checked it).
        unsafe { depth_span_avx2(plane, first, y, depth, id, t) };
        return;
    }
    scalar(plane, first as f64 + 0.5, y, depth, id, t);
}

fn scalar(plane: &Plane, mut x: f64, y: f64, depth: &mut [f64], id: &mut [u32], t: u32) {
    for (d, i) in depth.iter_mut().zip(id) {
        let q = plane.at(x, y);
        if q > *d {
            *d = q;
            *i = t;
        }
        x += 1.0;
    }
}

/// `scalar` four sub-pixels at a time, with the same operations.
///
/// # Safety
///
/// The CPU must support AVX2; callers check it (`simd_path`, `avx2_allowed`)
/// before dispatching here. `id` must be at least as long as `depth`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn depth_span_avx2(
    plane: &Plane,
    first: i64,
    y: f64,
    depth: &mut [f64],
    id: &mut [u32],
    t: u32,
) {
    // SAFETY: the caller upholds the contract in `# Safety`.
    unsafe {
        use std::arch::x86_64::*;
        let x0 = first as f64 + 0.5;
        let (a, by, c) = (
            _mm256_set1_pd(plane.a),
            _mm256_set1_pd(plane.b * y),
            _mm256_set1_pd(plane.c),
        );
        let step = _mm256_setr_pd(0.0, 1.0, 2.0, 3.0);
        let tv = _mm_set1_epi32(t as i32);
        let n = depth.len() / 4 * 4;
        let mut x = _mm256_add_pd(_mm256_set1_pd(x0), step);
        let four = _mm256_set1_pd(4.0);
        for k in (0..n).step_by(4) {
            // Integers plus 0.5 below 2^52 are exact, so x is what `at` gets.
            let q = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(a, x), by), c);
            let dp = depth.as_mut_ptr().add(k);
            let d = _mm256_loadu_pd(dp);
            let nearer = _mm256_cmp_pd::<_CMP_GT_OQ>(q, d);
            _mm256_storeu_pd(dp, _mm256_blendv_pd(d, q, nearer));
            // The four 64-bit masks as four 32-bit ones.
            let m = _mm256_castsi256_si128(_mm256_permutevar8x32_epi32(
                _mm256_castpd_si256(nearer),
                _mm256_setr_epi32(0, 2, 4, 6, 0, 0, 0, 0),
            ));
            let ip = id.as_mut_ptr().add(k).cast::<__m128i>();
            _mm_storeu_si128(ip, _mm_blendv_epi8(_mm_loadu_si128(ip), tv, m));
            x = _mm256_add_pd(x, four);
        }
        scalar(plane, x0 + n as f64, y, &mut depth[n..], &mut id[n..], t);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_forms_keep_the_same_triangles() {
        let plane = Plane {
            a: 1e-3,
            b: -2.5e-4,
            c: 0.1,
        };
        let start: Vec<f64> = (0..37)
            .map(|k| 0.1 + (k as f64 * 0.37).sin() * 0.05)
            .collect();
        let (mut d1, mut d2) = (start.clone(), start);
        let (mut i1, mut i2) = (vec![7u32; 37], vec![7u32; 37]);
        depth_span(&plane, 3, 10.5, &mut d1, &mut i1, 2);
        scalar(&plane, 3.5, 10.5, &mut d2, &mut i2, 2);
        assert_eq!(i1, i2);
        assert_eq!(d1, d2);
        assert!(i1.contains(&2) && i1.contains(&7), "{i1:?}");
        for (k, d) in d1.iter().enumerate() {
            assert!(*d >= plane.at(3.5 + k as f64, 10.5));
        }
    }
}
