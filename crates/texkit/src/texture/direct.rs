//! Lookups straight from registers, for the renderer's direct path
//! (`render/direct.rs`): the nearest, bilinear, trilinear, aniso and EWA
//! filters of [`super::lookup`], [`super::aniso`] and [`super::ewa`] over
//! eight lanes whose uv and exact derivatives are already in AVX2
//! registers, on 16-bit (8-bit sources) or float texels.
//!
//! - Trilinear and bilinear, per block of eight: the level of detail of
//!   each lane (the same rules, operations and rounding as
//!   [`super::filter::level_of_detail`]), its two levels (sizes by shifts),
//!   the taps of both levels in SIMD (`kernel_avx2::taps_v`, shared with
//!   the batch kernel) with the level blend folded into the tap weights.
//!   The texels are then read a lane at a time, each one load widened to
//!   four floats and accumulated with a fused multiply-add; the second
//!   level's reads are skipped when no lane of the block blends. Several
//!   blocks go through each step together, so their long dependency chains
//!   (a division, a logarithm, the wrap arithmetic) overlap.
//! - Aniso: the footprint ellipses in SIMD, then probe i of all eight lanes
//!   at once through the same taps (a lane past its probe count adds
//!   nothing).
//! - Nearest: the texel indices and wrap rules of `remap` in SIMD.
//! - EWA: the ellipses and levels in SIMD, then the ellipse walks of all
//!   eight lanes together ([`super::direct_ewa`]).
//!
//! Results equal the batch kernel's up to rounding (about 1e-6 relative;
//! 1e-4 for aniso, whose probes are placed in uv; EWA adds its sums in
//! another order); tests compare them.
//! Needs AVX2 and FMA; without them [`DirectSampler::new`] gives `None` and
//! callers use the batch API.

use std::arch::x86_64::*;
use std::mem::MaybeUninit;

use glam::{Vec2, Vec4};

use super::aniso::probe_weights;
use super::coord::TexCoord;
use super::direct_ewa::Footprints;
use super::ewa::level_result;
use super::filter::{Filter, LodRule, MAX_ANISO_LIMIT};
use super::kernel_avx2::taps_v;
use super::lookup::{Sampling, COORD_LIMIT};
use super::mipmap::Levels;
use super::texel::Texel;
use super::texture2d::Texture2D;
use super::wrap::{Wrap2, WrapMode};
use crate::color::Rgba;
use crate::image::Image;

/// The most levels a pyramid has (sides below 2^32).
const MAX_LEVELS: usize = 33;

/// A texture prepared for [`DirectSampler::sample`].
pub(crate) struct DirectSampler<'a> {
    texels: Texels<'a>,
    /// The pyramid and settings, for the filters run a lookup at a time.
    levels: &'a Levels,
    sampling: Sampling,
    /// Level 0's size; level k is max(1, size >> k) on each axis.
    width: i32,
    height: i32,
    last: i32,
    size: (f32, f32),
    wrap: Wrap2,
    border: Vec4,
    lod: LodRule,
    filter: DirectFilter,
}

/// The filters [`DirectSampler`] runs.
#[derive(Clone, Copy, PartialEq)]
enum DirectFilter {
    Bilinear,
    Trilinear,
    /// Probes along the major axis, as [`super::aniso`].
    Aniso {
        max_aniso: f32,
    },
    /// Heckbert's EWA, eight lanes at once ([`super::direct_ewa`]).
    Ewa,
    /// The nearest texel of level 0.
    Nearest,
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

impl<'a> DirectSampler<'a> {
    /// `tex` prepared for direct lookups, when its filter is nearest,
    /// bilinear, trilinear, aniso or EWA and the CPU has AVX2 and FMA.
    pub(crate) fn new(tex: &'a Texture2D) -> Option<Self> {
        if !(is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma")) {
            return None;
        }
        let options = tex.filter();
        let filter = match options.filter {
            Filter::Bilinear => DirectFilter::Bilinear,
            Filter::Trilinear => DirectFilter::Trilinear,
            Filter::Aniso => DirectFilter::Aniso {
                max_aniso: f32::from(options.max_aniso),
            },
            Filter::Ewa => DirectFilter::Ewa,
            Filter::Nearest => DirectFilter::Nearest,
            _ => return None,
        };
        let mip = tex.mipmap();
        let sizes: Vec<(u32, u32)> = (0..mip.level_count()).map(|k| mip.level_size(k)).collect();
        let (width, height) = sizes[0];
        let halved = sizes
            .iter()
            .enumerate()
            .all(|(k, &s)| s == ((width >> k).max(1), (height >> k).max(1)));
        if !halved || sizes.len() > MAX_LEVELS {
            return None;
        }
        let texels = match &mip.levels {
            Levels::Unorm16(l) => Texels::Unorm16(l.iter().map(|l| l.texels()).collect()),
            Levels::Float(l) => Texels::Float(l.iter().map(|l| l.texels()).collect()),
        };
        Some(DirectSampler {
            texels,
            levels: &mip.levels,
            sampling: tex.sampling(),
            width: i32::try_from(width).ok()?,
            height: i32::try_from(height).ok()?,
            last: sizes.len() as i32 - 1,
            size: (width as f32, height as f32),
            wrap: tex.wrap(),
            border: tex.border().to_vec4(),
            lod: options.lod,
            filter,
        })
    }

    /// The mip level D of eight footprints, as `level_of_detail` computes it
    /// (non-finite derivatives count as zero).
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn level_of_detail(&self, c: &Coords8) -> __m256 {
        let finite = |x: __m256| _mm256_and_ps(x, finite_mask(x));
        let (su, sv) = (_mm256_set1_ps(self.size.0), _mm256_set1_ps(self.size.1));
        let ax = _mm256_mul_ps(finite(c.dudx), su);
        let ay = _mm256_mul_ps(finite(c.dvdx), sv);
        let bx = _mm256_mul_ps(finite(c.dudy), su);
        let by = _mm256_mul_ps(finite(c.dvdy), sv);
        let len2 = |x: __m256, y: __m256| _mm256_add_ps(_mm256_mul_ps(x, x), _mm256_mul_ps(y, y));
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
        };
        _mm256_mul_ps(_mm256_set1_ps(0.5), log2(l2))
    }

    /// The level pair and blend fraction of eight lookups at levels `d`:
    /// D <= 0 or NaN reads level 0; D beyond the last level, the last.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn levels(&self, d: __m256) -> (__m256i, __m256i, __m256) {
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

    /// The taps of eight lookups on levels `k`, weighted by `share`, into
    /// `out`, every field written (it may start uninitialised: zeroing
    /// taps that are then overwritten was 7% of the instructions). Only for
    /// callers compiled with AVX2 and FMA, into which it is inlined (a
    /// `target_feature` function cannot be forced inline, and aniso's
    /// calls to it were not inlined: 364M against 340M instructions a W1
    /// frame).
    #[inline(always)]
    unsafe fn taps<'t>(
        &self,
        u: __m256,
        v: __m256,
        k: __m256i,
        share: __m256,
        out: &'t mut MaybeUninit<LevelTaps>,
    ) -> &'t LevelTaps {
        let p = out.as_mut_ptr();
        // Level sizes by shifts: gathers are slow on many CPUs.
        let ione = _mm256_set1_epi32(1);
        let w = _mm256_max_epi32(_mm256_srlv_epi32(_mm256_set1_epi32(self.width), k), ione);
        let h = _mm256_max_epi32(_mm256_srlv_epi32(_mm256_set1_epi32(self.height), k), ione);
        let t = taps_v(u, v, w, h, self.wrap.u, self.wrap.v, self.texels.scale());
        for j in 0..4 {
            _mm256_storeu_si256((&raw mut (*p).idx[j]).cast(), t.idx[j]);
            _mm256_storeu_ps(
                (&raw mut (*p).weight[j]).cast(),
                _mm256_mul_ps(t.weight[j], share),
            );
        }
        let border = t.border.unwrap_or(_mm256_setzero_ps());
        _mm256_storeu_ps((&raw mut (*p).border).cast(), _mm256_mul_ps(border, share));
        out.assume_init_ref()
    }

    /// `N` blocks of eight lookups into `out`, in linear light; non-finite
    /// uv gives the border colour. Each step runs over all blocks before
    /// the next, so the blocks' long dependency chains overlap.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA (checked by [`DirectSampler::new`]).
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    pub(crate) unsafe fn sample<const N: usize>(&self, c: &[Coords8; N], out: &mut [[Vec4; 8]; N]) {
        match self.filter {
            DirectFilter::Aniso { max_aniso } => {
                for (c, out) in c.iter().zip(out.iter_mut()) {
                    self.aniso(c, max_aniso, out);
                }
                return;
            }
            DirectFilter::Nearest => {
                for (c, out) in c.iter().zip(out.iter_mut()) {
                    self.nearest(c, out);
                }
                return;
            }
            DirectFilter::Ewa => {
                for (c, out) in c.iter().zip(out.iter_mut()) {
                    self.ewa(c, out);
                }
                return;
            }
            DirectFilter::Bilinear | DirectFilter::Trilinear => {}
        }
        let zero = _mm256_setzero_ps();
        let ok: [__m256; N] =
            std::array::from_fn(|b| _mm256_and_ps(finite_mask(c[b].u), finite_mask(c[b].v)));
        let u: [__m256; N] = std::array::from_fn(|b| _mm256_and_ps(c[b].u, ok[b]));
        let v: [__m256; N] = std::array::from_fn(|b| _mm256_and_ps(c[b].v, ok[b]));
        let izero = _mm256_setzero_si256();
        let sel: [(__m256i, __m256i, __m256); N] = if self.filter == DirectFilter::Trilinear {
            let d: [__m256; N] = std::array::from_fn(|b| self.level_of_detail(&c[b]));
            std::array::from_fn(|b| self.levels(d[b]))
        } else {
            [(izero, izero, zero); N]
        };
        let one = _mm256_set1_ps(1.0);
        // Taps written in place: they are large to move.
        let mut first = [const { MaybeUninit::<LevelTaps>::uninit() }; N];
        let mut second = [const { MaybeUninit::<LevelTaps>::uninit() }; N];
        for b in 0..N {
            let (k0, _, t) = sel[b];
            self.taps(u[b], v[b], k0, _mm256_sub_ps(one, t), &mut first[b]);
        }
        // The second level only where some lane of the block blends.
        let blend: [bool; N] = std::array::from_fn(|b| {
            _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(sel[b].2, zero)) != 0
        });
        for b in (0..N).filter(|&b| blend[b]) {
            let (_, k1, t) = sel[b];
            self.taps(u[b], v[b], k1, t, &mut second[b]);
        }
        let border = _mm_loadu_ps(self.border.as_ref().as_ptr());
        let with_border = self.wrap.u == WrapMode::Border || self.wrap.v == WrapMode::Border;
        for b in 0..N {
            // Written above: every first level, the second where it blends.
            let one_level = [first[b].assume_init_ref()];
            let two_levels;
            let taps: &[&LevelTaps] = if blend[b] {
                two_levels = [one_level[0], second[b].assume_init_ref()];
                &two_levels
            } else {
                &one_level
            };
            out[b] = [Vec4::ZERO; 8];
            let (k0, k1, _) = sel[b];
            match &self.texels {
                Texels::Unorm16(l) => {
                    accumulate(&[bases(l, k0), bases(l, k1)], taps, 0xff, &mut out[b]);
                }
                Texels::Float(l) => {
                    accumulate(&[bases(l, k0), bases(l, k1)], taps, 0xff, &mut out[b]);
                }
            }
            if with_border {
                add_border(self.border, taps, 0xff, &mut out[b]);
            }
            let mut outside = !_mm256_movemask_ps(ok[b]) & 0xff;
            while outside != 0 {
                out[b][outside.trailing_zeros() as usize] = Vec4::from(border);
                outside &= outside - 1;
            }
        }
    }
}

impl DirectSampler<'_> {
    /// Eight anisotropic lookups, as [`super::aniso::aniso`]: the footprint
    /// ellipses, their levels and probe counts in SIMD (the operations of
    /// `Ellipse::of` and `texel_ellipse`); then probe i of every lane at
    /// once, through the SIMD taps of both levels, each lane adding its
    /// texels until it has had its own count.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn aniso(&self, c: &Coords8, max_aniso: f32, out: &mut [Vec4; 8]) {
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
        let blend = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(t, _mm256_setzero_ps())) != 0;
        let with_border = self.wrap.u == WrapMode::Border || self.wrap.v == WrapMode::Border;
        let mut first = MaybeUninit::uninit();
        let mut second = MaybeUninit::uninit();
        // Each lane's two levels are the same for all its probes.
        let (bases16, bases32) = match &self.texels {
            Texels::Unorm16(l) => ([bases(l, k0), bases(l, k1)], [[std::ptr::null(); 8]; 2]),
            Texels::Float(l) => ([[std::ptr::null(); 8]; 2], [bases(l, k0), bases(l, k1)]),
        };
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
            match &self.texels {
                Texels::Unorm16(_) => accumulate(&bases16, taps, live, out),
                Texels::Float(_) => accumulate(&bases32, taps, live, out),
            }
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

    /// Eight nearest lookups, as [`super::lookup::nearest`]: the level-0
    /// texel containing uv, its indices wrapped by `remap`'s rules
    /// (non-finite uv, or an index outside a border axis: the border).
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn nearest(&self, c: &Coords8, out: &mut [Vec4; 8]) {
        let ok = _mm256_and_ps(finite_mask(c.u), finite_mask(c.v));
        let (x, in_x) = nearest_axis(_mm256_and_ps(c.u, ok), self.width, self.wrap.u);
        let (y, in_y) = nearest_axis(_mm256_and_ps(c.v, ok), self.height, self.wrap.v);
        let idx = _mm256_add_epi32(_mm256_mullo_epi32(y, _mm256_set1_epi32(self.width)), x);
        let hit = _mm256_and_si256(_mm256_castps_si256(ok), _mm256_and_si256(in_x, in_y));
        let hit = _mm256_movemask_ps(_mm256_castsi256_ps(hit));
        let mut at = [0i32; 8];
        _mm256_storeu_si256(at.as_mut_ptr().cast(), idx);
        match &self.texels {
            Texels::Unorm16(l) => read(l[0], &at, hit, self.border, out),
            Texels::Float(l) => read(l[0], &at, hit, self.border, out),
        }
    }

    /// Eight EWA lookups, as `sample_many` makes them: non-finite uv gives
    /// the border colour, non-finite derivatives count as zero and uv is
    /// reduced to one period first. The ellipses and levels in SIMD, then
    /// the walks of all lanes' first levels, then second levels, together
    /// ([`super::direct_ewa`]); lanes with a footprint EWA does not walk go
    /// through the scalar filter.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn ewa(&self, c: &Coords8, out: &mut [Vec4; 8]) {
        match (&self.levels, &self.texels) {
            (Levels::Unorm16(l), Texels::Unorm16(t)) => self.ewa_in(l, t, c, out),
            (Levels::Float(l), Texels::Float(t)) => self.ewa_in(l, t, c, out),
            _ => unreachable!("texels are made from the levels"),
        }
    }

    #[inline]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn ewa_in<T: Texel>(
        &self,
        levels: &[Image<T>],
        texels: &[&[T]],
        c: &Coords8,
        out: &mut [Vec4; 8],
    ) {
        let mul = _mm256_mul_ps;
        let s = &self.sampling;
        let fin = |x: __m256| _mm256_and_ps(x, finite_mask(x));
        let scale = _mm256_set1_ps(super::ewa::ELLIPSE_SCALE);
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
        let (k, t, fits) = super::direct_ewa::levels(&f, self.last);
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
            let sums = super::direct_ewa::walk(texels, size, &f, level, active, s.wrap);
            for l in (0..8).filter(|l| bits & (1 << l) != 0) {
                let k = ks[l] as usize + pass;
                let share = match (pass, two_bits & (1 << l) != 0) {
                    (0, false) => 1.0,
                    (0, true) => 1.0 - tl[l],
                    _ => tl[l],
                };
                let sum = sums.raw[l] * T::SCALE;
                let uv = Vec2::new(u[l], v[l]);
                let r = level_result(&levels[k], uv, sum, sums.total[l], sums.border[l], s);
                out[l] += r * share;
            }
        }
        let (du, dv) = (lanes(c.u), lanes(c.v));
        let (dudx, dvdx, dudy, dvdy) = (lanes(c.dudx), lanes(c.dvdx), lanes(c.dudy), lanes(c.dvdy));
        for l in (0..8).filter(|l| ok_bits & (1 << l) == 0) {
            let c = TexCoord::new(
                Vec2::new(du[l], dv[l]),
                Vec2::new(dudx[l], dvdx[l]),
                Vec2::new(dudy[l], dvdy[l]),
            );
            out[l] = if c.uv.is_finite() {
                let (dx, dy) = c.finite_derivatives();
                super::ewa::ewa(levels, s.wrap.reduce(c.uv), dx, dy, s)
            } else {
                self.border
            };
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
const MAX_PROBES: usize = MAX_ANISO_LIMIT as usize;

/// Footprint ellipses of eight lookups in level-0 texels (`ax`, `ay`) and
/// (`bx`, `by`), as `texel_ellipse` gives them: the major axis' direction
/// and length, the level D = log2(minor) and the probe count
/// ceil(major / minor) in [1, MAX_PROBES]. Lanes whose ellipse overflows
/// get D = infinity, one probe and a zero axis (the last level, as
/// `aniso` reads them).
struct Ellipses {
    dir_x: __m256,
    dir_y: __m256,
    /// Zero where not `ok`.
    major: __m256,
    minor: __m256,
    /// All ones where major and minor are finite.
    ok: __m256,
    d: __m256,
    probes: __m256,
}

#[inline]
#[target_feature(enable = "avx2,fma")]
unsafe fn ellipse(ax: __m256, ay: __m256, bx: __m256, by: __m256, max_aniso: f32) -> Ellipses {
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

/// One level's taps of eight lookups, the level blend folded into the weights.
struct LevelTaps {
    idx: [[i32; 8]; 4],
    weight: [[f32; 8]; 4],
    border: [f32; 8],
}

/// The levels' texels, in the format the source had.
enum Texels<'a> {
    Unorm16(Vec<&'a [[u16; 4]]>),
    Float(Vec<&'a [Rgba]>),
}

impl Texels<'_> {
    fn scale(&self) -> f32 {
        match self {
            Texels::Unorm16(_) => <[u16; 4] as Texel>::SCALE,
            Texels::Float(_) => <Rgba as Texel>::SCALE,
        }
    }
}

/// Each lane's level `k`: where its texels start.
#[inline(always)]
unsafe fn bases<T>(levels: &[&[T]], k: __m256i) -> [*const T; 8] {
    let first = _mm256_cvtsi256_si32(k);
    // The levels come from `levels()`: in range.
    if _mm256_movemask_epi8(_mm256_cmpeq_epi32(k, _mm256_set1_epi32(first))) == -1 {
        // Neighbouring pixels mostly share their level: one lookup.
        return [levels.get_unchecked(first as usize).as_ptr(); 8];
    }
    let mut ks = [0i32; 8];
    _mm256_storeu_si256(ks.as_mut_ptr().cast(), k);
    ks.map(|k| levels.get_unchecked(k as usize).as_ptr())
}

/// Adds the weighted texels of eight lookups' taps on one or two levels
/// (`taps[i]` on the levels whose texels start at `bases[i]`, a pointer a
/// lane) to the `live` lanes of `out`.
#[inline(always)]
unsafe fn accumulate<T: Texel>(
    bases: &[[*const T; 8]; 2],
    taps: &[&LevelTaps],
    live: u32,
    out: &mut [Vec4; 8],
) {
    for (lane, o) in out.iter_mut().enumerate() {
        if live & (1 << lane) == 0 {
            continue;
        }
        let mut acc: __m128 = (*o).into();
        for (t, base) in taps.iter().zip(bases) {
            // The taps are wrapped into the level: in bounds.
            let texels = base[lane];
            for j in 0..4 {
                let texel = T::raw_sse(texels.add(t.idx[j][lane] as usize));
                acc = _mm_fmadd_ps(texel, _mm_set1_ps(t.weight[j][lane]), acc);
            }
        }
        *o = Vec4::from(acc);
    }
}

/// Adds the border colour to the `live` lanes of `out` by the weight of
/// their taps that fell outside.
#[inline(always)]
fn add_border(border: Vec4, taps: &[&LevelTaps], live: u32, out: &mut [Vec4; 8]) {
    for (lane, o) in out.iter_mut().enumerate() {
        if live & (1 << lane) != 0 {
            let w: f32 = taps.iter().map(|t| t.border[lane]).sum();
            *o += border * w;
        }
    }
}

/// [`super::wrap::reduce`] in eight lanes.
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn reduce(t: __m256, mode: WrapMode) -> __m256 {
    match mode {
        WrapMode::Repeat => _mm256_sub_ps(t, _mm256_floor_ps(t)),
        WrapMode::Mirror => _mm256_sub_ps(
            t,
            _mm256_mul_ps(
                _mm256_set1_ps(2.0),
                _mm256_floor_ps(_mm256_mul_ps(_mm256_set1_ps(0.5), t)),
            ),
        ),
        WrapMode::Clamp | WrapMode::Border => t,
    }
}

/// Level-0 texels `at` of the `hit` lanes, in linear light; the border
/// elsewhere.
#[inline(always)]
unsafe fn read<T: Texel>(texels: &[T], at: &[i32; 8], hit: i32, border: Vec4, out: &mut [Vec4; 8]) {
    let scale = _mm_set1_ps(T::SCALE);
    for (lane, o) in out.iter_mut().enumerate() {
        *o = if hit & (1 << lane) != 0 {
            // The indices are wrapped into level 0: in bounds.
            let texel = T::raw_sse(texels.as_ptr().add(at[lane] as usize));
            Vec4::from(_mm_mul_ps(texel, scale))
        } else {
            border
        };
    }
}

/// The nearest texel's index on an axis of `n` texels, as `lookup::nearest`
/// and `remap` compute it, and whether the lookup reads it (false only
/// outside a border axis). `t` finite.
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn nearest_axis(t: __m256, n: i32, mode: WrapMode) -> (__m256i, __m256i) {
    let lim = _mm256_set1_ps(COORD_LIMIT);
    let x = _mm256_mul_ps(t, _mm256_set1_ps(n as f32));
    let x = _mm256_min_ps(
        _mm256_max_ps(x, _mm256_sub_ps(_mm256_setzero_ps(), lim)),
        lim,
    );
    let i = _mm256_cvttps_epi32(_mm256_floor_ps(x));
    let nv = _mm256_set1_epi32(n);
    let inside = _mm256_andnot_si256(
        _mm256_cmpgt_epi32(_mm256_setzero_si256(), i),
        _mm256_cmpgt_epi32(nv, i),
    );
    wrap(i, nv, mode, inside)
}

/// [`super::wrap::remap`] in eight lanes, for AVX2 callers: the indices
/// wrapped, and all ones where the lookup reads the texel (zero only off a
/// border axis, whose index is then clamped into the level); `inside` is
/// 0 <= i < n.
#[inline(always)]
pub(super) unsafe fn wrap(
    i: __m256i,
    n: __m256i,
    mode: WrapMode,
    inside: __m256i,
) -> (__m256i, __m256i) {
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

/// All ones in lanes that are finite.
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn finite_mask(x: __m256) -> __m256 {
    _mm256_cmp_ps::<_CMP_EQ_OQ>(_mm256_sub_ps(x, x), _mm256_setzero_ps())
}

#[inline]
#[target_feature(enable = "avx2")]
unsafe fn abs(x: __m256) -> __m256 {
    _mm256_andnot_ps(_mm256_set1_ps(-0.0), x)
}

/// [`super::filter::log2`] in eight lanes, operation for operation.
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::kernel::tests::Rng;
    use crate::texture::{FilterOptions, MipFilter, MipMap, TexCoord, WrapMode};
    use crate::{ColorSpace, Image};

    #[test]
    fn log2_lanes_equal_the_scalar_log2_bit_for_bit() {
        if !is_x86_feature_detected!("avx2") {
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
            let mut got = [0f32; 8];
            // SAFETY: AVX2 checked above.
            unsafe { _mm256_storeu_ps(got.as_mut_ptr(), log2(_mm256_loadu_ps(lanes.as_ptr()))) };
            for (g, x) in got.iter().zip(lanes) {
                let want = crate::texture::filter::log2(x);
                assert!(
                    g.to_bits() == want.to_bits() || (g.is_nan() && want.is_nan()),
                    "log2({x:e}): {g} vs {want}"
                );
            }
        }
    }

    /// Direct lookups equal `sample_many` for every wrap mode, LOD rule and
    /// filter, with footprints from magnification to the last level, NaN
    /// and infinite uv, and infinite derivatives.
    #[test]
    fn direct_lookups_equal_the_batch_kernel() {
        if !(is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma")) {
            return;
        }
        let img = Image::from_fn(37, 20, |x, y| {
            [(x * 7) as u8, (y * 11) as u8, ((x * y) % 256) as u8, 200]
        })
        .unwrap();
        let unorm = MipMap::from_rgba8(&img, ColorSpace::Srgb, MipFilter::Box, Wrap2::default());
        let float = MipMap::from_image(
            Image::from_fn(24, 40, |x, y| {
                Rgba::new(x as f32 / 7.0, y as f32 / 5.0, 2.0, 0.5)
            })
            .unwrap(),
            MipFilter::Box,
            Wrap2::default(),
        )
        .unwrap();
        let mut rng = Rng(17);
        for (mip, filter) in [unorm, float].into_iter().flat_map(|m| {
            [
                Filter::Nearest,
                Filter::Bilinear,
                Filter::Trilinear,
                Filter::Aniso,
                Filter::Ewa,
            ]
            .map(|f| (m.clone(), f))
        }) {
            let base = Texture2D::new(mip).with_border(Rgba::new(0.25, 0.5, 0.75, 1.0));
            for lod in LodRule::ALL {
                for u in WrapMode::ALL {
                    for v in WrapMode::ALL {
                        let tex = base
                            .clone()
                            .with_filter(FilterOptions::new(filter).with_lod(lod))
                            .with_wrap(Wrap2 { u, v });
                        let d = DirectSampler::new(&tex).expect("AVX2 and a direct filter");
                        let mut coords: Vec<TexCoord> = (0..256)
                            .map(|_| {
                                let uv = glam::Vec2::new(rng.f() * 6.0 - 3.0, rng.f() * 6.0 - 3.0);
                                let r = 2f32.powf(rng.f() * 14.0 - 8.0) / 32.0;
                                let a = rng.f() * 6.3;
                                TexCoord::new(
                                    uv,
                                    glam::Vec2::new(a.cos(), a.sin()) * r,
                                    glam::Vec2::new(-a.sin(), a.cos()) * r * (0.1 + rng.f()),
                                )
                            })
                            .collect();
                        coords[3].uv.x = f32::NAN;
                        coords[12].uv.y = f32::INFINITY;
                        coords[20].dx.x = f32::INFINITY;
                        // Far from the texture: whole periods away, and
                        // beyond the texel-space limit.
                        coords[27].uv = glam::Vec2::new(-12345.6, 98765.4);
                        coords[35].uv = glam::Vec2::new(3.0e9, -7.5e8);
                        // Far wider than the texture, beyond EWA's cap on
                        // texels even on the last level.
                        coords[44].dx = glam::Vec2::new(3000.0, 100.0);
                        coords[44].dy = glam::Vec2::new(-50.0, 2000.0);
                        let mut want = vec![Rgba::TRANSPARENT; coords.len()];
                        tex.sample_many(&coords, &mut want).unwrap();
                        for (block, want) in coords.chunks(8).zip(want.chunks(8)) {
                            let lane = |f: fn(&TexCoord) -> f32| {
                                let a: [f32; 8] = std::array::from_fn(|k| f(&block[k]));
                                // SAFETY: AVX2 checked above.
                                unsafe { _mm256_loadu_ps(a.as_ptr()) }
                            };
                            let c = Coords8 {
                                u: lane(|c| c.uv.x),
                                v: lane(|c| c.uv.y),
                                dudx: lane(|c| c.dx.x),
                                dvdx: lane(|c| c.dx.y),
                                dudy: lane(|c| c.dy.x),
                                dvdy: lane(|c| c.dy.y),
                            };
                            let mut got = [[Vec4::ZERO; 8]];
                            // SAFETY: AVX2 and FMA checked above.
                            unsafe { d.sample(&[c], &mut got) };
                            let got = got[0];
                            for k in 0..8 {
                                let want_k = want[k].to_vec4();
                                let err = (got[k] - want_k).abs().max_element();
                                // The float texture's values reach 5. Aniso
                                // places its probes in uv, not texel space:
                                // they round a little differently.
                                let tol = if filter == Filter::Aniso { 1e-4 } else { 2e-6 };
                                assert!(
                                    err < tol * want_k.abs().max_element().max(1.0),
                                    "{filter} {lod} {u}/{v} {:?}: {:?} vs {:?}",
                                    block[k],
                                    got[k],
                                    want[k]
                                );
                            }
                        }
                    }
                }
            }
        }
    }
}
