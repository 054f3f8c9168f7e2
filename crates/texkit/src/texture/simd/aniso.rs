//! Anisotropic lookups in eight lanes, as `texture/aniso.rs`: the
//! footprint ellipses, their levels and probe counts in SIMD
//! ([`super::lanes::ellipse`]), then probe i of all eight lanes at once
//! through the bilinear taps of both levels (a lane past its probe count
//! adds nothing: its weight for probe i comes from a zero-padded table).
//!
//! Parameters: `max_aniso` (16 by default, at most 64), the LOD rule does
//! not apply (the level is the minor axis').

use std::arch::x86_64::*;
use std::mem::MaybeUninit;

use glam::Vec4;

use super::avx2::Avx2;
use super::bilinear::{accumulate, add_border, LevelTaps};
use super::lanes::{ellipse, finite_mask, reduce, Coords8};
use crate::texture::aniso::probe_weights;
use crate::texture::filter::MAX_ANISO_LIMIT;
use crate::texture::source::LaneSource;
use crate::texture::wrap::WrapMode;

impl Avx2<'_> {
    /// Eight anisotropic lookups, as `texture/aniso.rs`: the footprint
    /// ellipses, their levels and probe counts in SIMD (the operations of
    /// `Ellipse::of` and `texel_ellipse`); then probe i of every lane at
    /// once, through the SIMD taps of both levels, each lane adding its
    /// texels until it has had its own count.
    ///
    /// # Safety
    ///
    /// The CPU must support AVX2 and FMA; callers check it (`simd_path`,
    /// `avx2_allowed`) before dispatching here.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn aniso<S: LaneSource + ?Sized>(
        &self,
        src: &S,
        c: &Coords8,
        max_aniso: f32,
        out: &mut [Vec4; 8],
    ) {
        // SAFETY: the caller upholds the contract in `# Safety`.
        unsafe {
            let (mul, add, sub, div) = (_mm256_mul_ps, _mm256_add_ps, _mm256_sub_ps, _mm256_div_ps);
            let fin = |x: __m256| _mm256_and_ps(x, finite_mask(x));
            let (su, sv) = (_mm256_set1_ps(self.size.0), _mm256_set1_ps(self.size.1));
            let e = ellipse(
                mul(fin(c.dudx), su),
                mul(fin(c.dvdx), sv),
                mul(fin(c.dudy), su),
                mul(fin(c.dvdy), sv),
                max_aniso,
            );
            let ok = _mm256_and_ps(finite_mask(c.u), finite_mask(c.v));
            let u = reduce(_mm256_and_ps(c.u, ok), self.wrap.u);
            let v = reduce(_mm256_and_ps(c.v, ok), self.wrap.v);
            let (k0, k1, t) = self.levels(e.d);
            // Probe i at uv + axis (0.5 / n - 0.5) + (axis / n) i, as the filter.
            let n = e.probes;
            let (axis_u, axis_v) = (
                div(mul(e.dir_x, e.major), su),
                div(mul(e.dir_y, e.major), sv),
            );
            let off = sub(div(_mm256_set1_ps(0.5), n), _mm256_set1_ps(0.5));
            let (first_u, first_v) = (add(u, mul(axis_u, off)), add(v, mul(axis_v, off)));
            let (step_u, step_v) = (div(axis_u, n), div(axis_v, n));
            // Each lane's row of the padded weight table; lanes without a
            // lookup read row 0 (all zero) and take no probes.
            let live_n = _mm256_and_ps(n, ok);
            let mut counts = [0f32; 8];
            _mm256_storeu_ps(counts.as_mut_ptr(), live_n);
            let count = counts.iter().fold(0f32, |m, &c| m.max(c)) as usize;
            let table = padded_weights();
            let row = _mm256_mullo_epi32(
                _mm256_cvttps_epi32(live_n),
                _mm256_set1_epi32(MAX_PROBES as i32),
            );
            let share0 = sub(_mm256_set1_ps(1.0), t);
            let blend =
                _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(t, _mm256_setzero_ps())) != 0;
            let with_border = self.wrap.u == WrapMode::Border || self.wrap.v == WrapMode::Border;
            let mut first = MaybeUninit::uninit();
            let mut second = MaybeUninit::uninit();
            // Each lane's two levels are the same for all its probes.
            let mut lanes = [src.lanes(k0), src.lanes(k1)];
            *out = [Vec4::ZERO; 8];
            for i in 0..count {
                let fi = _mm256_set1_ps(i as f32);
                let (pu, pv) = (add(first_u, mul(step_u, fi)), add(first_v, mul(step_v, fi)));
                let index = _mm256_add_epi32(row, _mm256_set1_epi32(i as i32));
                let w = _mm256_i32gather_ps::<4>(table.as_ptr().cast(), index);
                let a = self.taps(pu, pv, k0, mul(w, share0), &mut first);
                let both;
                let taps: &[&LevelTaps] = if blend {
                    both = [a, self.taps(pu, pv, k1, mul(w, t), &mut second)];
                    &both
                } else {
                    &[a]
                };
                let live = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(live_n, fi)) as u32;
                accumulate::<S>(&mut lanes, taps, live, out);
                if with_border {
                    add_border(self.border, taps, live, out);
                }
            }
            let ok = _mm256_movemask_ps(ok);
            for (l, o) in out.iter_mut().enumerate() {
                if ok & (1 << l) == 0 {
                    *o = self.border;
                }
            }
        }
    }
}

/// [`probe_weights`] of each probe count, zero after the count (row n,
/// column i: probe i of n).
fn padded_weights() -> &'static [[f32; MAX_PROBES]] {
    static TABLE: std::sync::OnceLock<Vec<[f32; MAX_PROBES]>> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        (0..=MAX_PROBES)
            .map(|n| {
                let mut w = [0f32; MAX_PROBES];
                w[..n].copy_from_slice(probe_weights(n));
                w
            })
            .collect()
    })
}

/// The most probes of one lookup.
pub(super) const MAX_PROBES: usize = MAX_ANISO_LIMIT as usize;
