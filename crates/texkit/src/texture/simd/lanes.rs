//! What every lane form shares, written once: the lane type [`Coords8`],
//! the bilinear taps of eight lookups (`taps_v`, on the wrap rules of
//! `wrap8.rs`), `log2` and the level of detail of `texture/filter.rs`, and
//! the footprint ellipses of `texture/footprint.rs`. Each computes what its scalar definition
//! computes, with the same operations in the same order and no FMA, so the
//! lanes round as the definitions do; tests pin them to each other.

use std::arch::x86_64::*;

use super::aniso::MAX_PROBES;
use super::avx2::Avx2;
use crate::texture::filter::LodRule;
use crate::texture::wrap::WrapMode;

use super::wrap8::{axis, masked};
pub(super) use super::wrap8::{inside, reduce, wrap};
use crate::texture::wrap::Wrap2;

/// The taps of eight lookups in registers: flat texel indices, weights
/// (times `scale`) and, for border wrap, the border colour's weight.
pub(super) struct TapsV {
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
pub(super) unsafe fn taps_v(
    u: __m256,
    v: __m256,
    wi: __m256i,
    hi: __m256i,
    mode_u: WrapMode,
    mode_v: WrapMode,
    scale: f32,
) -> TapsV {
    // SAFETY: the caller upholds the contract in `# Safety`.
    unsafe {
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
}

/// Eight lookups: uv and the derivatives (du/dx, dv/dx), (du/dy, dv/dy).
#[derive(Clone, Copy)]
pub(crate) struct Coords8 {
    pub u: __m256,
    pub v: __m256,
    pub dudx: __m256,
    pub dvdx: __m256,
    pub dudy: __m256,
    pub dvdy: __m256,
}

/// Footprint ellipses of eight lookups in level-0 texels (`ax`, `ay`) and
/// (`bx`, `by`), as `texel_ellipse` gives them: the major axis' direction
/// and length, the level D = log2(minor) and the probe count
/// ceil(major / minor) in [1, MAX_PROBES]. Lanes whose ellipse overflows
/// get D = infinity, one probe and a zero axis (the last level, as
/// `aniso` reads them).
pub(super) struct Ellipses {
    pub(super) dir_x: __m256,
    pub(super) dir_y: __m256,
    /// Zero where not `ok`.
    pub(super) major: __m256,
    pub(super) minor: __m256,
    /// All ones where major and minor are finite.
    pub(super) ok: __m256,
    pub(super) d: __m256,
    pub(super) probes: __m256,
}

/// # Safety
///
/// The CPU must support AVX2 and FMA; callers check it (`simd_path`,
/// `avx2_allowed`) before dispatching here.
#[inline]
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn ellipse(
    ax: __m256,
    ay: __m256,
    bx: __m256,
    by: __m256,
    max_aniso: f32,
) -> Ellipses {
    // SAFETY: the caller upholds the contract in `# Safety`.
    unsafe {
        let zero = _mm256_setzero_ps();
        let one = _mm256_set1_ps(1.0);
        let half = _mm256_set1_ps(0.5);
        let (mul, add, sub) = (_mm256_mul_ps, _mm256_add_ps, _mm256_sub_ps);
        let a = add(mul(ax, ax), mul(bx, bx));
        let b = add(mul(ax, ay), mul(bx, by));
        let c = add(mul(ay, ay), mul(by, by));
        let half_diff = mul(half, sub(a, c));
        let root = _mm256_sqrt_ps(add(mul(half_diff, half_diff), mul(b, b)));
        let l1 = add(mul(half, add(a, c)), root);
        let det = sub(mul(ax, by), mul(ay, bx));
        let positive = _mm256_cmp_ps::<_CMP_GT_OQ>(l1, zero);
        let l2 = _mm256_and_ps(positive, _mm256_div_ps(mul(det, det), l1));
        // An eigenvector of l1 from the larger row, normalised (x axis if none).
        let rows = _mm256_cmp_ps::<_CMP_GE_OQ>(a, c);
        let vx = _mm256_blendv_ps(b, sub(l1, c), rows);
        let vy = _mm256_blendv_ps(sub(l1, a), b, rows);
        let rcp = _mm256_div_ps(one, _mm256_sqrt_ps(add(mul(vx, vx), mul(vy, vy))));
        let usable = _mm256_and_ps(finite_mask(rcp), _mm256_cmp_ps::<_CMP_GT_OQ>(rcp, zero));
        let dir_x = _mm256_blendv_ps(one, mul(vx, rcp), usable);
        let dir_y = _mm256_and_ps(usable, mul(vy, rcp));
        let major = _mm256_sqrt_ps(l1);
        let minor = _mm256_min_ps(_mm256_sqrt_ps(l2), major);
        let minor = _mm256_max_ps(minor, _mm256_div_ps(major, _mm256_set1_ps(max_aniso)));
        let ok = _mm256_and_ps(finite_mask(major), finite_mask(minor));
        // major / minor: infinity for a line, 1 for a point; ceil, in range.
        let ratio = _mm256_blendv_ps(
            _mm256_blendv_ps(
                one,
                _mm256_set1_ps(f32::INFINITY),
                _mm256_cmp_ps::<_CMP_GT_OQ>(major, zero),
            ),
            _mm256_div_ps(major, minor),
            _mm256_cmp_ps::<_CMP_GT_OQ>(minor, zero),
        );
        let count = _mm256_min_ps(
            _mm256_max_ps(_mm256_ceil_ps(ratio), one),
            _mm256_set1_ps(MAX_PROBES as f32),
        );
        let probes = _mm256_blendv_ps(one, count, _mm256_and_ps(ok, finite_mask(ratio)));
        Ellipses {
            dir_x,
            dir_y,
            major: _mm256_and_ps(ok, major),
            minor,
            ok,
            d: _mm256_blendv_ps(_mm256_set1_ps(f32::INFINITY), log2(minor), ok),
            probes,
        }
    }
}

/// The (first, second) values of the eight pairs at `p` (16 floats, as
/// numpy holds (u, v) rows), each in lane order.
///
/// # Safety
///
/// Only for functions compiled with AVX2, into which it is inlined; the CPU
/// must support AVX2. `p` points at 16 readable floats.
#[inline(always)]
pub(super) unsafe fn load_pairs(p: *const f32) -> (__m256, __m256) {
    // SAFETY: the caller upholds the contract in `# Safety`.
    unsafe {
        let (lo, hi) = (_mm256_loadu_ps(p), _mm256_loadu_ps(p.add(8)));
        // Within each half: u0 u1 u4 u5 | u2 u3 u6 u7; then in order.
        let order = |x: __m256| {
            _mm256_castpd_ps(_mm256_permute4x64_pd::<0b11_01_10_00>(_mm256_castps_pd(x)))
        };
        (
            order(_mm256_shuffle_ps::<0b10_00_10_00>(lo, hi)),
            order(_mm256_shuffle_ps::<0b11_01_11_01>(lo, hi)),
        )
    }
}

/// Asks the memory system for the two rows each of eight lookups at
/// (`u`, `v`) reads on a level of `w` x `h` texels of `bytes` bytes at
/// `base`: its texel's and the one below (wrapped approximately: a wrong
/// guess only costs a wasted fetch). Scattered lookups wait on memory, so
/// the level-0 filters ask a group or two ahead.
///
/// # Safety
///
/// Only for functions compiled with AVX2, into which it is inlined; the CPU
/// must support AVX2. Prefetches never fault, so any coordinates are safe.
#[inline(always)]
pub(super) unsafe fn prefetch_rows(
    (base, bytes): (*const i8, usize),
    (u, v): (__m256, __m256),
    (w, h): (i32, i32),
    wrap: Wrap2,
) {
    // SAFETY: the caller upholds the contract in `# Safety`.
    unsafe {
        let zero = _mm256_setzero_si256();
        let index = |t: __m256, n: i32, mode| {
            let i = _mm256_cvttps_epi32(_mm256_mul_ps(reduce(t, mode), _mm256_set1_ps(n as f32)));
            // NaN and huge values convert to i32::MIN: clamped to 0.
            _mm256_min_epi32(_mm256_max_epi32(i, zero), _mm256_set1_epi32(n - 1))
        };
        let (x, y) = (index(u, w, wrap.u), index(v, h, wrap.v));
        let below = _mm256_min_epi32(
            _mm256_add_epi32(y, _mm256_set1_epi32(1)),
            _mm256_set1_epi32(h - 1),
        );
        let wv = _mm256_set1_epi32(w);
        let mut at = [[0i32; 8]; 2];
        _mm256_storeu_si256(
            at[0].as_mut_ptr().cast(),
            _mm256_add_epi32(_mm256_mullo_epi32(y, wv), x),
        );
        _mm256_storeu_si256(
            at[1].as_mut_ptr().cast(),
            _mm256_add_epi32(_mm256_mullo_epi32(below, wv), x),
        );
        for &i in at.as_flattened() {
            // In bounds (clamped above); a prefetch has no effect on the
            // program's state.
            _mm_prefetch::<_MM_HINT_T0>(base.wrapping_add(i as usize * bytes));
        }
    }
}

/// All ones in lanes that are finite.
///
/// # Safety
///
/// The CPU must support AVX2; callers check it (`simd_path`, `avx2_allowed`)
/// before dispatching here.
#[inline]
#[target_feature(enable = "avx2")]
pub(super) unsafe fn finite_mask(x: __m256) -> __m256 {
    _mm256_cmp_ps::<_CMP_EQ_OQ>(_mm256_sub_ps(x, x), _mm256_setzero_ps())
}

/// |x| in each lane.
///
/// # Safety
///
/// The CPU must support AVX2; callers check it (`simd_path`, `avx2_allowed`)
/// before dispatching here.
#[inline]
#[target_feature(enable = "avx2")]
pub(super) unsafe fn abs(x: __m256) -> __m256 {
    _mm256_andnot_ps(_mm256_set1_ps(-0.0), x)
}

/// `filter::log2` in eight lanes, operation for operation.
///
/// # Safety
///
/// The CPU must support AVX2; callers check it (`simd_path`, `avx2_allowed`)
/// before dispatching here.
#[inline]
#[target_feature(enable = "avx2")]
pub(super) unsafe fn log2(x: __m256) -> __m256 {
    let zero = _mm256_setzero_ps();
    let inf = _mm256_set1_ps(f32::INFINITY);
    let regular = _mm256_and_ps(
        _mm256_cmp_ps::<_CMP_GT_OQ>(x, zero),
        _mm256_cmp_ps::<_CMP_LT_OQ>(x, inf),
    );
    let tiny = _mm256_cmp_ps::<_CMP_LT_OQ>(x, _mm256_set1_ps(f32::MIN_POSITIVE));
    let scaled = _mm256_mul_ps(x, _mm256_set1_ps((1u64 << 32) as f32));
    let xs = _mm256_blendv_ps(x, scaled, tiny);
    let bias = _mm256_and_si256(_mm256_castps_si256(tiny), _mm256_set1_epi32(32));
    let bits = _mm256_castps_si256(xs);
    let mut e = _mm256_sub_epi32(
        _mm256_sub_epi32(
            _mm256_and_si256(_mm256_srli_epi32::<23>(bits), _mm256_set1_epi32(0xff)),
            _mm256_set1_epi32(127),
        ),
        bias,
    );
    let mut m = _mm256_castsi256_ps(_mm256_or_si256(
        _mm256_and_si256(bits, _mm256_set1_epi32(0x007f_ffff)),
        _mm256_set1_epi32(0x3f80_0000),
    ));
    let high = _mm256_cmp_ps::<_CMP_GT_OQ>(m, _mm256_set1_ps(std::f32::consts::SQRT_2));
    m = _mm256_blendv_ps(m, _mm256_mul_ps(m, _mm256_set1_ps(0.5)), high);
    e = _mm256_sub_epi32(e, _mm256_castps_si256(high));
    let one = _mm256_set1_ps(1.0);
    let s = _mm256_div_ps(_mm256_sub_ps(m, one), _mm256_add_ps(m, one));
    let s2 = _mm256_mul_ps(s, s);
    let c = |v: f32| _mm256_set1_ps(v);
    let term = |acc: __m256, k: f32| _mm256_add_ps(c(k), _mm256_mul_ps(s2, acc));
    let poly = term(
        term(term(term(c(2.0 / 9.0), 2.0 / 7.0), 2.0 / 5.0), 2.0 / 3.0),
        2.0,
    );
    let series = _mm256_mul_ps(s, poly);
    let y = _mm256_add_ps(
        _mm256_cvtepi32_ps(e),
        _mm256_mul_ps(series, c(std::f32::consts::LOG2_E)),
    );
    // Zero: -infinity; infinity: infinity; NaN and negative input: NaN.
    let special = _mm256_blendv_ps(
        _mm256_set1_ps(f32::NAN),
        _mm256_set1_ps(f32::NEG_INFINITY),
        _mm256_cmp_ps::<_CMP_EQ_OQ>(x, zero),
    );
    let special = _mm256_blendv_ps(special, inf, _mm256_cmp_ps::<_CMP_EQ_OQ>(x, inf));
    _mm256_blendv_ps(special, y, regular)
}

impl Avx2<'_> {
    /// The mip level D of eight footprints, as `level_of_detail` computes it
    /// (non-finite derivatives count as zero).
    ///
    /// # Safety
    ///
    /// The CPU must support AVX2 and FMA; callers check it (`simd_path`,
    /// `avx2_allowed`) before dispatching here.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn level_of_detail(&self, c: &Coords8) -> __m256 {
        // SAFETY: the caller upholds the contract in `# Safety`.
        unsafe {
            let finite = |x: __m256| _mm256_and_ps(x, finite_mask(x));
            let (su, sv) = (_mm256_set1_ps(self.size.0), _mm256_set1_ps(self.size.1));
            let ax = _mm256_mul_ps(finite(c.dudx), su);
            let ay = _mm256_mul_ps(finite(c.dvdx), sv);
            let bx = _mm256_mul_ps(finite(c.dudy), su);
            let by = _mm256_mul_ps(finite(c.dvdy), sv);
            let len2 =
                |x: __m256, y: __m256| _mm256_add_ps(_mm256_mul_ps(x, x), _mm256_mul_ps(y, y));
            let l2 = match self.lod {
                LodRule::Component => {
                    let m = _mm256_max_ps(
                        _mm256_max_ps(abs(ax), abs(bx)),
                        _mm256_max_ps(abs(ay), abs(by)),
                    );
                    _mm256_mul_ps(m, m)
                }
                LodRule::Axis => _mm256_max_ps(len2(ax, ay), len2(bx, by)),
                LodRule::Diagonal => _mm256_max_ps(
                    len2(_mm256_add_ps(ax, bx), _mm256_add_ps(ay, by)),
                    len2(_mm256_sub_ps(ax, bx), _mm256_sub_ps(ay, by)),
                ),
                // `filter::major_squared`, operation for operation.
                LodRule::Major => {
                    let (p, q) = (len2(ax, ay), len2(bx, by));
                    let c = _mm256_add_ps(_mm256_mul_ps(ax, bx), _mm256_mul_ps(ay, by));
                    let d = _mm256_sub_ps(p, q);
                    let r = _mm256_add_ps(
                        _mm256_mul_ps(_mm256_mul_ps(_mm256_set1_ps(0.25), d), d),
                        _mm256_mul_ps(c, c),
                    );
                    _mm256_add_ps(
                        _mm256_mul_ps(_mm256_set1_ps(0.5), _mm256_add_ps(p, q)),
                        _mm256_sqrt_ps(r),
                    )
                }
            };
            _mm256_mul_ps(_mm256_set1_ps(0.5), log2(l2))
        }
    }

    /// The level pair and blend fraction of eight lookups at levels `d`:
    /// D <= 0 or NaN reads level 0; D beyond the last level, the last.
    ///
    /// # Safety
    ///
    /// The CPU must support AVX2 and FMA; callers check it (`simd_path`,
    /// `avx2_allowed`) before dispatching here.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn levels(&self, d: __m256) -> (__m256i, __m256i, __m256) {
        let zero = _mm256_setzero_ps();
        let pos = _mm256_cmp_ps::<_CMP_GT_OQ>(d, zero);
        let dc = _mm256_min_ps(_mm256_max_ps(d, zero), _mm256_set1_ps(64.0));
        let d0 = _mm256_floor_ps(dc);
        let level = _mm256_cvttps_epi32(d0);
        let last = _mm256_set1_epi32(self.last);
        let beyond = _mm256_cmpgt_epi32(level, _mm256_sub_epi32(last, _mm256_set1_epi32(1)));
        let posi = _mm256_castps_si256(pos);
        let k0 = _mm256_and_si256(posi, _mm256_blendv_epi8(level, last, beyond));
        let next = _mm256_add_epi32(level, _mm256_set1_epi32(1));
        let k1 = _mm256_and_si256(posi, _mm256_blendv_epi8(next, last, beyond));
        let blends = _mm256_andnot_ps(_mm256_castsi256_ps(beyond), pos);
        (k0, k1, _mm256_and_ps(blends, _mm256_sub_ps(dc, d0)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::simd::tests::Rng;
    use crate::texture::wrap::{reduce as reduce_one, remap};

    fn avx2() -> bool {
        is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma")
    }

    fn load(a: &[f32; 8]) -> __m256 {
        // SAFETY: SSE/AVX loads of a local array; callers checked AVX2.
        unsafe { _mm256_loadu_ps(a.as_ptr()) }
    }

    fn store(x: __m256) -> [f32; 8] {
        let mut a = [0f32; 8];
        // SAFETY: as above.
        unsafe { _mm256_storeu_ps(a.as_mut_ptr(), x) };
        a
    }

    #[test]
    fn log2_lanes_equal_the_scalar_log2_bit_for_bit() {
        if !avx2() {
            return;
        }
        let mut xs: Vec<f32> = vec![0.0, -0.0, 1.0, 2.0, 0.5, f32::INFINITY, f32::NAN, -3.0];
        xs.extend([
            1e-44,
            1e-39,
            f32::MIN_POSITIVE,
            f32::MAX,
            std::f32::consts::SQRT_2,
            f32::from_bits(std::f32::consts::SQRT_2.to_bits() - 1),
            f32::from_bits(std::f32::consts::SQRT_2.to_bits() + 1),
        ]);
        let mut rng = Rng(5);
        xs.extend((0..1000).map(|_| 2f32.powf(rng.f() * 200.0 - 100.0)));
        for c in xs.chunks(8) {
            let mut lanes = [1f32; 8];
            lanes[..c.len()].copy_from_slice(c);
            // SAFETY: AVX2 checked above.
            let got = store(unsafe { log2(load(&lanes)) });
            for (g, x) in got.iter().zip(lanes) {
                let want = crate::texture::filter::log2(x);
                assert!(
                    g.to_bits() == want.to_bits() || (g.is_nan() && want.is_nan()),
                    "log2({x:e}): {g} vs {want}"
                );
            }
        }
    }

    /// The lane wrap rules are `remap` and `reduce`: every index of a few
    /// periods on each side, levels of 1 to 9 texels, and coordinates from
    /// -2^25 to 2^25, bit for bit.
    #[test]
    fn lane_wrap_rules_equal_the_scalar_ones() {
        if !avx2() {
            return;
        }
        for mode in WrapMode::ALL {
            for n in 1..=9i32 {
                for start in (-40..40).step_by(8) {
                    let i: [i32; 8] = std::array::from_fn(|l| start + l as i32);
                    // SAFETY: AVX2 checked above.
                    let (got, reads) = unsafe {
                        let iv = _mm256_loadu_si256(i.as_ptr().cast());
                        let nv = _mm256_set1_epi32(n);
                        let (w, r) = wrap(iv, nv, mode, inside(iv, nv));
                        let (mut a, mut b) = ([0i32; 8], [0i32; 8]);
                        _mm256_storeu_si256(a.as_mut_ptr().cast(), w);
                        _mm256_storeu_si256(b.as_mut_ptr().cast(), r);
                        (a, b)
                    };
                    for l in 0..8 {
                        match remap(i[l], n as u32, mode) {
                            Some(x) => {
                                assert_eq!(
                                    (got[l], reads[l]),
                                    (x as i32, -1),
                                    "{mode} {n} {}",
                                    i[l]
                                );
                            }
                            None => assert_eq!(reads[l], 0, "{mode} {n} {}: read", i[l]),
                        }
                    }
                }
            }
            let mut rng = Rng(11);
            for _ in 0..500 {
                let t: [f32; 8] =
                    std::array::from_fn(|_| (rng.f() * 2.0 - 1.0) * 2f32.powf(rng.f() * 25.0));
                // SAFETY: AVX2 checked above.
                let got = store(unsafe { reduce(load(&t), mode) });
                for l in 0..8 {
                    assert_eq!(
                        got[l].to_bits(),
                        reduce_one(t[l], mode).to_bits(),
                        "{mode} {}",
                        t[l]
                    );
                }
            }
        }
    }
}
