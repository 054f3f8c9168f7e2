//! Heckbert's EWA (`texture/ewa.rs`) for eight lookups at once.
//!
//! - [`levels`]: each lane's levels and blend, `ewa::plan`'s choices (the
//!   level of the minor axis, the cap on texels a lookup) in SIMD, from the
//!   footprint ellipses of [`super::lanes::ellipse`]. Lanes it cannot take
//!   (a degenerate footprint, one too wide for the last level) go to the
//!   scalar filter.
//! - [`walk`]: on one level a lane, each lane's ellipse as chords
//!   (`LevelEllipse::new`'s operations), then chord j of every lane at
//!   once and within it texel m of every lane at once: the chord bounds,
//!   weights and wrapped indices in SIMD. A lane past its chords or its
//!   chord's texels adds nothing. A chord inside the level in every lane
//!   steps its texel index by a stride instead of wrapping each texel.
//!   16-bit texels are read by two 64-bit gathers a step (eight lanes);
//!   float texels a lane at a time. Walking one lane at a time spent most
//!   of its time on the set-up of short chords (W1's average is 6.6
//!   texels).
//!
//! The operations are the scalar filter's, without FMA, so the same texels
//! get the same weights; the sums are added in another order, so results
//! agree to rounding (about 1e-6 relative).
//!
//! Parameters: as `texture/ewa.rs` (`ELLIPSE_SCALE` 0.85, `max_aniso` 16
//! by default, at most `MAX_TEXELS` 2048 texels a level).

use std::any::TypeId;
use std::arch::x86_64::*;

use glam::{Vec2, Vec4};

use super::avx2::Avx2;
use super::lanes::{ellipse, finite_mask, inside, log2, reduce, wrap, Coords8};
use crate::texture::coord::TexCoord;
use crate::texture::ewa::{level_result, ELLIPSE_SCALE, MAX_TEXELS, TABLE_SIZE, WEIGHTS};
use crate::texture::lookup::COORD_LIMIT;
use crate::texture::source::LaneSource;
use crate::texture::texel::Texel;
use crate::texture::wrap::{Wrap2, WrapMode};

/// Eight footprint ellipses in level-0 texels (already scaled by
/// `ELLIPSE_SCALE` and clamped to `max_aniso`), and the lookups' uv
/// reduced to one period.
pub(super) struct Footprints {
    pub u: __m256,
    pub v: __m256,
    pub dir_x: __m256,
    pub dir_y: __m256,
    pub major: __m256,
    pub minor: __m256,
}

/// Each lane's first level, the second level's share (0: one level) and
/// whether the lane can be walked here, as `ewa::plan` chooses.
///
/// # Safety
/// The CPU must support AVX2 and FMA.
#[inline]
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn levels(f: &Footprints, last: i32) -> (__m256i, __m256, __m256) {
    // SAFETY: the caller upholds the contract in `# Safety`.
    unsafe {
        let zero = _mm256_setzero_ps();
        let one = _mm256_set1_ps(1.0);
        let lastv = _mm256_set1_epi32(last);
        let d = _mm256_max_ps(log2(f.minor), zero);
        let mut k = _mm256_min_epi32(_mm256_cvttps_epi32(d), lastv);
        let at_last = _mm256_castsi256_ps(_mm256_cmpeq_epi32(k, lastv));
        let mut t = _mm256_andnot_ps(at_last, _mm256_sub_ps(d, _mm256_cvtepi32_ps(k)));
        let cap = _mm256_set1_ps(MAX_TEXELS);
        // `bounding_box_texels` on level k: scale 2^-k from its bits.
        let too_wide = |k: __m256i| {
            let scale = _mm256_castsi256_ps(_mm256_slli_epi32::<23>(_mm256_sub_epi32(
                _mm256_set1_epi32(127),
                k,
            )));
            let (a, b) = (_mm256_mul_ps(f.major, scale), _mm256_mul_ps(f.minor, scale));
            let ra = _mm256_sqrt_ps(_mm256_add_ps(_mm256_mul_ps(a, a), one));
            let rb = _mm256_sqrt_ps(_mm256_add_ps(_mm256_mul_ps(b, b), one));
            let texels = _mm256_mul_ps(_mm256_mul_ps(_mm256_set1_ps(4.0), ra), rb);
            _mm256_cmp_ps::<_CMP_GT_OQ>(texels, cap)
        };
        // Coarser levels until the bounding box fits the cap.
        loop {
            let below_last = _mm256_castsi256_ps(_mm256_cmpgt_epi32(lastv, k));
            let grow = _mm256_and_ps(too_wide(k), below_last);
            if _mm256_movemask_ps(grow) == 0 {
                break;
            }
            k = _mm256_sub_epi32(k, _mm256_castps_si256(grow));
            t = _mm256_andnot_ps(grow, t);
        }
        let below_last = _mm256_castsi256_ps(_mm256_cmpgt_epi32(lastv, k));
        let t = _mm256_and_ps(t, below_last);
        let t = _mm256_and_ps(t, _mm256_cmp_ps::<_CMP_GT_OQ>(t, zero));
        (
            k,
            t,
            _mm256_andnot_ps(too_wide(k), _mm256_castsi256_ps(_mm256_set1_epi32(-1))),
        )
    }
}

/// The weighted texel sums (raw texel units), total weights and border
/// weights of eight lanes' walks on one level each.
pub(super) struct Sums {
    pub raw: [Vec4; 8],
    pub total: [f32; 8],
    pub border: [f32; 8],
}

/// [`walk`], called through a pointer the optimiser cannot see through:
/// inlined into both passes of `Avx2::ewa` (as the compiler does despite
/// `#[inline(never)]`) it cost 2.3% more instructions a W1 frame.
type Walk<S> = unsafe fn(&S, (i32, i32), &Footprints, __m256i, __m256i, Wrap2) -> Sums;

#[inline(always)]
fn walk_of<S: LaneSource + ?Sized>() -> Walk<S> {
    std::hint::black_box(walk::<S> as Walk<S>)
}

/// Walks the ellipses of the `active` lanes of `f` on their levels `k`,
/// the pyramid's levels being `texels`, level 0 `width` x `height`.
///
/// # Safety
/// The CPU must support AVX2 and FMA; `k` must index `texels`, and each
/// level must be max(1, size >> k) on each axis.
#[inline(never)]
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn walk<S: LaneSource + ?Sized>(
    src: &S,
    (width, height): (i32, i32),
    f: &Footprints,
    k: __m256i,
    active: __m256i,
    wrap: Wrap2,
) -> Sums {
    // SAFETY: the caller upholds the contract in `# Safety`.
    unsafe {
        let (mul, add, sub, div) = (_mm256_mul_ps, _mm256_add_ps, _mm256_sub_ps, _mm256_div_ps);
        let zero = _mm256_setzero_ps();
        let ione = _mm256_set1_epi32(1);
        let w = _mm256_max_epi32(_mm256_srlv_epi32(_mm256_set1_epi32(width), k), ione);
        let h = _mm256_max_epi32(_mm256_srlv_epi32(_mm256_set1_epi32(height), k), ione);
        let (wf, hf) = (_mm256_cvtepi32_ps(w), _mm256_cvtepi32_ps(h));
        // `ewa::plan` and `LevelEllipse::new`, operation for operation.
        let (sx, sy) = (
            div(wf, _mm256_set1_ps(width as f32)),
            div(hf, _mm256_set1_ps(height as f32)),
        );
        let a1x = mul(mul(f.dir_x, f.major), sx);
        let a1y = mul(mul(f.dir_y, f.major), sy);
        let a2x = mul(mul(sub(zero, f.dir_y), f.minor), sx);
        let a2y = mul(mul(f.dir_x, f.minor), sy);
        let onef = _mm256_set1_ps(1.0);
        let p = add(add(mul(a1x, a1x), mul(a2x, a2x)), onef);
        let q = add(mul(a1x, a1y), mul(a2x, a2y));
        let r = add(add(mul(a1y, a1y), mul(a2y, a2y)), onef);
        let det = sub(mul(p, r), mul(q, q));
        let lim = _mm256_set1_ps(COORD_LIMIT);
        let texel_space = |t: __m256, n: __m256| {
            let x = _mm256_min_ps(_mm256_max_ps(mul(t, n), sub(zero, lim)), lim);
            sub(x, _mm256_set1_ps(0.5))
        };
        let (cx, cy) = (texel_space(f.u, wf), texel_space(f.v, hf));
        let rows_f = _mm256_cmp_ps::<_CMP_GE_OQ>(p, r);
        let rows = _mm256_castps_si256(rows_f);
        let pick =
            |on_rows: __m256, on_columns: __m256| _mm256_blendv_ps(on_columns, on_rows, rows_f);
        let a = div(pick(r, p), det);
        let b = div(mul(_mm256_set1_ps(-2.0), q), det);
        let c = div(pick(p, r), det);
        let (ci, co) = (pick(cx, cy), pick(cy, cx));
        let extent = _mm256_sqrt_ps(pick(r, p));
        let inv_2a = div(_mm256_set1_ps(0.5), a);
        let kq = sub(mul(mul(_mm256_set1_ps(4.0), a), c), mul(b, b));
        let (n_inner, n_outer) = (
            _mm256_blendv_epi8(h, w, rows),
            _mm256_blendv_epi8(w, h, rows),
        );
        let mut lanes = src.lanes(k);
        // 16-bit texels (8 bytes) in memory are read eight lanes at once by
        // two 64-bit gathers, at byte offsets from lane 0's level.
        let bases = S::addresses(&lanes)
            .filter(|_| TypeId::of::<S::T>() == TypeId::of::<[u16; 4]>())
            .copied();
        let gathered = bases.is_some();
        let bases = bases.unwrap_or([std::ptr::null(); 8]);
        let origin = bases[0].cast::<i64>();
        // Addresses, not pointer offsets: the levels are separate allocations.
        let offsets: [i64; 8] = bases.map(|b| (b as usize).wrapping_sub(origin as usize) as i64);
        let level_offsets = [
            _mm256_loadu_si256(offsets.as_ptr().cast()),
            _mm256_loadu_si256(offsets.as_ptr().add(4).cast()),
        ];
        let mut gathered_sums = [_mm256_setzero_ps(); 4];
        let ceil = |x: __m256| _mm256_cvttps_epi32(_mm256_ceil_ps(x));
        let floor = |x: __m256| _mm256_cvttps_epi32(_mm256_floor_ps(x));
        let j_lo = ceil(sub(co, extent));
        let j_hi = floor(add(co, extent));
        let chords = _mm256_and_si256(active, _mm256_add_epi32(_mm256_sub_epi32(j_hi, j_lo), ione));
        let four_a = mul(_mm256_set1_ps(4.0), a);
        let neg_b = sub(zero, b);
        let lut = _mm256_set1_ps((TABLE_SIZE - 1) as f32);
        let all = _mm256_set1_epi32(-1);
        // The texel index step along a chord.
        let stride = _mm256_blendv_epi8(w, ione, rows);
        let with_border = wrap.u == WrapMode::Border || wrap.v == WrapMode::Border;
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
            let disc = _mm256_sub_ps(four_a, _mm256_mul_ps(_mm256_mul_ps(kq, y), y));
            let live = _mm256_and_si256(
                live,
                _mm256_castps_si256(_mm256_cmp_ps::<_CMP_GT_OQ>(disc, zero)),
            );
            let mid = _mm256_mul_ps(_mm256_mul_ps(neg_b, y), inv_2a);
            let half = _mm256_mul_ps(_mm256_sqrt_ps(disc), inv_2a);
            let centre = _mm256_add_ps(ci, mid);
            let i0 = ceil(_mm256_sub_ps(centre, half));
            let i1 = floor(_mm256_add_ps(centre, half));
            let len = _mm256_and_si256(live, _mm256_add_epi32(_mm256_sub_epi32(i1, i0), ione));
            let longest = hmax(len);
            if longest <= 0 {
                continue;
            }
            let by = _mm256_mul_ps(b, y);
            let cyy = _mm256_mul_ps(_mm256_mul_ps(c, y), y);
            let (o, o_in) = wrap_axes(j, n_outer, rows, live, wrap.v, wrap.u);
            // A chord inside the level in every live lane (the common case)
            // needs no wrapping: its texels are `stride` apart from the first.
            let off_level = _mm256_or_si256(
                _mm256_cmpgt_epi32(_mm256_setzero_si256(), i0),
                _mm256_cmpgt_epi32(i1, _mm256_sub_epi32(n_inner, ione)),
            );
            let off_level = _mm256_or_si256(off_level, _mm256_xor_si256(o_in, all));
            let inside_chord = _mm256_testz_si256(off_level, live) != 0;
            let mut next = _mm256_add_epi32(
                _mm256_mullo_epi32(_mm256_blendv_epi8(i0, o, rows), w),
                _mm256_blendv_epi8(o, i0, rows),
            );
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
                total = _mm256_add_ps(total, wt);
                let (at, inside) = if inside_chord {
                    let at = next;
                    next = _mm256_add_epi32(next, stride);
                    (at, all)
                } else {
                    let (ii, i_in) = wrap_axes(i, n_inner, rows, live, wrap.u, wrap.v);
                    let inside = _mm256_and_si256(o_in, i_in);
                    if with_border {
                        let off = _mm256_andnot_ps(_mm256_castsi256_ps(inside), wt);
                        border = _mm256_add_ps(border, off);
                    }
                    let tx = _mm256_blendv_epi8(o, ii, rows);
                    let ty = _mm256_blendv_epi8(ii, o, rows);
                    (_mm256_add_epi32(_mm256_mullo_epi32(ty, w), tx), inside)
                };
                let reads = _mm256_and_si256(live, inside);
                if gathered {
                    let wt = _mm256_and_ps(wt, _mm256_castsi256_ps(reads));
                    gather_add(origin, level_offsets, at, reads, wt, &mut gathered_sums);
                    continue;
                }
                let mut reads = _mm256_movemask_ps(_mm256_castsi256_ps(reads)) as u32;
                let mut ats = [0i32; 8];
                let mut wts = [0f32; 8];
                _mm256_storeu_si256(ats.as_mut_ptr().cast(), at);
                _mm256_storeu_ps(wts.as_mut_ptr(), wt);
                while reads != 0 {
                    let l = reads.trailing_zeros() as usize;
                    reads &= reads - 1;
                    // Wrapped into the lane's level: in bounds.
                    let texel = S::raw(&mut lanes, l, ats[l]);
                    let acc: __m128 = sums.raw[l].into();
                    sums.raw[l] = _mm_fmadd_ps(texel, _mm_set1_ps(wts[l]), acc).into();
                }
            }
        }
        if gathered {
            for (pair, acc) in gathered_sums.iter().enumerate() {
                sums.raw[2 * pair] = _mm256_castps256_ps128(*acc).into();
                sums.raw[2 * pair + 1] = _mm256_extractf128_ps::<1>(*acc).into();
            }
        }
        _mm256_storeu_ps(sums.total.as_mut_ptr(), total);
        _mm256_storeu_ps(sums.border.as_mut_ptr(), border);
        sums
    }
}

/// Adds the 16-bit texels `at` (texel indices) of the `reads` lanes, each
/// lane's level `level_offsets` bytes from `origin`, times `wt` (zero in
/// the other lanes) to `sums`: lanes 2i and 2i + 1 in `sums[i]`.
///
/// # Safety
///
/// Only for functions compiled with AVX2 and FMA, into which it is inlined; the
/// CPU must support AVX2 and FMA. Every `reads` lane's texel (`origin` + its
/// level offset + 8 `at` bytes) must be inside its level.
#[inline(always)]
unsafe fn gather_add(
    origin: *const i64,
    level_offsets: [__m256i; 2],
    at: __m256i,
    reads: __m256i,
    wt: __m256,
    sums: &mut [__m256; 4],
) {
    // SAFETY: the caller upholds the contract in `# Safety`.
    unsafe {
        let half = |x: __m256i, h: usize| {
            if h == 0 {
                _mm256_castsi256_si128(x)
            } else {
                _mm256_extracti128_si256::<1>(x)
            }
        };
        for (h, &level) in level_offsets.iter().enumerate() {
            let bytes = _mm256_slli_epi64::<3>(_mm256_cvtepi32_epi64(half(at, h)));
            let offsets = _mm256_add_epi64(level, bytes);
            let mask = _mm256_cvtepi32_epi64(half(reads, h));
            let texels =
                _mm256_mask_i64gather_epi64::<1>(_mm256_setzero_si256(), origin, offsets, mask);
            for q in 0..2 {
                let pair = 2 * h + q;
                let rgba = _mm256_cvtepi32_ps(_mm256_cvtepu16_epi32(half(texels, q)));
                let spread = _mm256_setr_epi32(
                    2 * pair as i32,
                    2 * pair as i32,
                    2 * pair as i32,
                    2 * pair as i32,
                    2 * pair as i32 + 1,
                    2 * pair as i32 + 1,
                    2 * pair as i32 + 1,
                    2 * pair as i32 + 1,
                );
                let w = _mm256_permutevar8x32_ps(wt, spread);
                sums[pair] = _mm256_fmadd_ps(rgba, w, sums[pair]);
            }
        }
    }
}

/// The largest lane.
///
/// # Safety
///
/// Only for functions compiled with AVX2, into which it is inlined; the CPU
/// must support AVX2.
#[inline(always)]
unsafe fn hmax(x: __m256i) -> i32 {
    // SAFETY: the caller upholds the contract in `# Safety`.
    unsafe {
        let m = _mm_max_epi32(_mm256_castsi256_si128(x), _mm256_extracti128_si256::<1>(x));
        let m = _mm_max_epi32(m, _mm_shuffle_epi32::<0b01_00_11_10>(m));
        let m = _mm_max_epi32(m, _mm_shuffle_epi32::<0b10_11_00_01>(m));
        _mm_cvtsi128_si32(m)
    }
}

/// Indices `i` on an axis of `n` texels wrapped by `remap`'s rules, and
/// all ones where the lookup reads the texel (zero only off a border
/// axis); mode `on_rows` in the `rows` lanes, `on_columns` in the others.
/// Only the `live` lanes matter.
///
/// # Safety
///
/// Only for functions compiled with AVX2, into which it is inlined; the CPU
/// must support AVX2.
#[inline(always)]
unsafe fn wrap_axes(
    i: __m256i,
    n: __m256i,
    rows: __m256i,
    live: __m256i,
    on_rows: WrapMode,
    on_columns: WrapMode,
) -> (__m256i, __m256i) {
    // SAFETY: the caller upholds the contract in `# Safety`.
    unsafe {
        let all = _mm256_set1_epi32(-1);
        let inside = inside(i, n);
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
}

impl Avx2<'_> {
    /// Eight EWA lookups, as `sample_many` makes them: non-finite uv gives
    /// the border colour, non-finite derivatives count as zero and uv is
    /// reduced to one period first. The ellipses and levels in SIMD, then
    /// the walks of all lanes' first levels, then second levels, together
    /// (`walk`); lanes with a footprint EWA does not walk go
    /// through the scalar filter.
    ///
    /// # Safety
    ///
    /// The CPU must support AVX2 and FMA; callers check it (`simd_path`,
    /// `avx2_allowed`) before dispatching here.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn ewa<S: LaneSource + ?Sized>(
        &self,
        src: &S,
        c: &Coords8,
        out: &mut [Vec4; 8],
    ) {
        // SAFETY: the caller upholds the contract in `# Safety`.
        unsafe {
            let mul = _mm256_mul_ps;
            let s = &self.sampling;
            let fin = |x: __m256| _mm256_and_ps(x, finite_mask(x));
            let scale = _mm256_set1_ps(ELLIPSE_SCALE);
            let (su, sv) = (_mm256_set1_ps(self.size.0), _mm256_set1_ps(self.size.1));
            // `texel_ellipse`: dx * size * scale.
            let e = ellipse(
                mul(mul(fin(c.dudx), su), scale),
                mul(mul(fin(c.dvdx), sv), scale),
                mul(mul(fin(c.dudy), su), scale),
                mul(mul(fin(c.dvdy), sv), scale),
                s.max_aniso,
            );
            let uv_ok = _mm256_and_ps(finite_mask(c.u), finite_mask(c.v));
            let f = Footprints {
                u: reduce(_mm256_and_ps(c.u, uv_ok), self.wrap.u),
                v: reduce(_mm256_and_ps(c.v, uv_ok), self.wrap.v),
                dir_x: e.dir_x,
                dir_y: e.dir_y,
                major: e.major,
                minor: _mm256_and_ps(e.minor, e.ok),
            };
            let (k, t, fits) = self::levels(&f, self.last);
            let ok = _mm256_castps_si256(_mm256_and_ps(_mm256_and_ps(uv_ok, e.ok), fits));
            let k = _mm256_and_si256(k, ok);
            let two = _mm256_and_si256(
                ok,
                _mm256_castps_si256(_mm256_cmp_ps::<_CMP_GT_OQ>(t, _mm256_setzero_ps())),
            );
            let lanes = |x: __m256| {
                let mut a = [0f32; 8];
                _mm256_storeu_ps(a.as_mut_ptr(), x);
                a
            };
            let (u, v, tl) = (lanes(f.u), lanes(f.v), lanes(t));
            let ok_bits = _mm256_movemask_ps(_mm256_castsi256_ps(ok)) as u32;
            let two_bits = _mm256_movemask_ps(_mm256_castsi256_ps(two)) as u32;
            let mut ks = [0i32; 8];
            _mm256_storeu_si256(ks.as_mut_ptr().cast(), k);
            *out = [Vec4::ZERO; 8];
            let size = (self.width, self.height);
            for (pass, level, active, bits) in [
                (0, k, ok, ok_bits),
                (
                    1,
                    _mm256_add_epi32(k, _mm256_and_si256(two, _mm256_set1_epi32(1))),
                    two,
                    two_bits,
                ),
            ] {
                if bits == 0 {
                    continue;
                }
                let sums = walk_of::<S>()(src, size, &f, level, active, s.wrap);
                for l in (0..8).filter(|l| bits & (1 << l) != 0) {
                    let k = ks[l] as usize + pass;
                    let share = match (pass, two_bits & (1 << l) != 0) {
                        (0, false) => 1.0,
                        (0, true) => 1.0 - tl[l],
                        _ => tl[l],
                    };
                    let sum = sums.raw[l] * <S::T as Texel>::SCALE;
                    let uv = Vec2::new(u[l], v[l]);
                    let level = src.level(k);
                    let r = level_result(&level, uv, sum, sums.total[l], sums.border[l], s);
                    out[l] += r * share;
                }
            }
            let (du, dv) = (lanes(c.u), lanes(c.v));
            let (dudx, dvdx, dudy, dvdy) =
                (lanes(c.dudx), lanes(c.dvdx), lanes(c.dudy), lanes(c.dvdy));
            for l in (0..8).filter(|l| ok_bits & (1 << l) == 0) {
                let c = TexCoord::new(
                    Vec2::new(du[l], dv[l]),
                    Vec2::new(dudx[l], dvdx[l]),
                    Vec2::new(dudy[l], dvdy[l]),
                );
                out[l] = if c.uv.is_finite() {
                    let (dx, dy) = c.finite_derivatives();
                    crate::texture::ewa::ewa(src, s.wrap.reduce(c.uv), dx, dy, s)
                } else {
                    self.border
                };
            }
        }
    }
}
