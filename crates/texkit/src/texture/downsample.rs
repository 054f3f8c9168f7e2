//! One step of the mip pyramid, level k to level k+1 (Williams 1983; seed
//! section 4.2), as row operations: [`Step`] says which rows of level k an
//! output row reads and computes it from them. Whole levels in memory
//! ([`build`], parallel over rows) and a level arriving band by band
//! ([`Stream`], `texkit maketx`'s streaming build) run the same row
//! operations in the same order, so they give the same texels.
//!
//! - `box`: output (i, j) is the mean of texels (2i, 2j) .. (2i+1, 2j+1);
//!   an odd last row or column is left out, a one-texel axis is not halved.
//! - `kaiser` (half-width 3 output texels, alpha 4) and `lanczos` (a = 3):
//!   separable, in f32, a horizontal pass of each source row then a
//!   vertical pass over the taps' rows; the wrap mode picks the taps past
//!   the edges (border reads as clamp); negative lobes clamp at zero.

use std::collections::HashMap;

use glam::Vec4;
use rayon::prelude::*;

use super::texel::Texel;
use super::wrap::{remap, Wrap2, WrapMode};
use crate::color::Rgba;
use crate::image::Image;
use crate::names::names;

/// The filter that builds each level from the one above it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum MipFilter {
    /// 2 x 2 box average (Williams).
    #[default]
    Box,
    /// Kaiser-windowed sinc, half-width 3, alpha 4.
    Kaiser,
    /// Lanczos, a = 3.
    Lanczos,
}

names!(MipFilter, "mip filter", { Box => "box", Kaiser => "kaiser", Lanczos => "lanczos" });

/// The number of levels of a `width` x `height` pyramid.
#[must_use]
pub fn level_count(width: u32, height: u32) -> usize {
    (32 - width.max(height).max(1).leading_zeros()) as usize
}

impl MipFilter {
    /// The kernel's value at `x` output texels from the centre (not normalised).
    fn weight(self, x: f32) -> f32 {
        const RADIUS: f32 = 3.0;
        let x = x.abs();
        if x >= RADIUS {
            return 0.0;
        }
        match self {
            MipFilter::Box => 1.0,
            MipFilter::Lanczos => sinc(x) * sinc(x / RADIUS),
            MipFilter::Kaiser => {
                const ALPHA: f32 = 4.0;
                let t = x / RADIUS;
                sinc(x) * bessel_i0(ALPHA * (1.0 - t * t).sqrt()) / bessel_i0(ALPHA)
            }
        }
    }
}

fn sinc(x: f32) -> f32 {
    if x.abs() < 1e-6 {
        1.0
    } else {
        let px = std::f32::consts::PI * x;
        px.sin() / px
    }
}

/// The modified Bessel function of the first kind, order 0 (power series).
fn bessel_i0(x: f32) -> f32 {
    let (mut sum, mut term, q) = (1.0f32, 1.0f32, x * x / 4.0);
    for k in 1..32 {
        term *= q / (k * k) as f32;
        sum += term;
        if term < sum * 1e-9 {
            break;
        }
    }
    sum
}

/// Every level of the pyramid over `base`, level 0 first.
pub(crate) fn build<T: Texel>(base: Image<T>, filter: MipFilter, wrap: Wrap2) -> Vec<Image<T>> {
    let n = level_count(base.width(), base.height());
    let mut levels = Vec::with_capacity(n);
    levels.push(base);
    for _ in 1..n {
        let prev = levels.last().expect("level 0 is present");
        let next = Step::new(prev.width(), prev.height(), filter, wrap).whole(prev);
        levels.push(next);
    }
    levels
}

fn half(n: u32) -> u32 {
    (n / 2).max(1)
}

/// Taps of one output texel along an axis: (source index, weight).
pub(crate) type Taps = Vec<(u32, f32)>;

/// One level step of a `w` x `h` level.
pub(crate) struct Step {
    w: u32,
    h: u32,
    /// Horizontal and vertical taps of the windowed filters (empty for box).
    tx: Vec<Taps>,
    ty: Vec<Taps>,
}

impl Step {
    pub(crate) fn new(w: u32, h: u32, filter: MipFilter, wrap: Wrap2) -> Step {
        let (tx, ty) = match filter {
            MipFilter::Box => (Vec::new(), Vec::new()),
            _ => (
                taps(w, half(w), filter, wrap.u),
                taps(h, half(h), filter, wrap.v),
            ),
        };
        Step { w, h, tx, ty }
    }

    /// The output level's size.
    pub(crate) fn out_size(&self) -> (u32, u32) {
        (half(self.w), half(self.h))
    }

    fn is_box(&self) -> bool {
        self.ty.is_empty()
    }

    /// The step as a separable linear map, (horizontal, vertical) taps of
    /// each output column and row, and whether its result is clamped at
    /// zero (the windowed filters); the box as taps of weight 1/2. For the
    /// pyramid's adjoint (`grad/pyramid.rs`).
    pub(crate) fn separable(&self) -> (Vec<Taps>, Vec<Taps>, bool) {
        if !self.is_box() {
            return (self.tx.clone(), self.ty.clone(), true);
        }
        let (nw, nh) = self.out_size();
        let pair = |i: u32, n: u32| vec![((2 * i).min(n - 1), 0.5), ((2 * i + 1).min(n - 1), 0.5)];
        (
            (0..nw).map(|i| pair(i, self.w)).collect(),
            (0..nh).map(|j| pair(j, self.h)).collect(),
            false,
        )
    }

    /// The rows of level k that output row `y` reads.
    fn inputs(&self, y: u32) -> Vec<u32> {
        if self.is_box() {
            vec![(2 * y).min(self.h - 1), (2 * y + 1).min(self.h - 1)]
        } else {
            self.ty[y as usize].iter().map(|&(j, _)| j).collect()
        }
    }

    /// A source row as the vertical pass reads it: the horizontal pass of
    /// the windowed filters (half as wide, in f32).
    fn horizontal<T: Texel>(&self, src: &[T], out: &mut [Rgba]) {
        for (o, t) in out.iter_mut().zip(&self.tx) {
            *o = t
                .iter()
                .map(|&(j, wt)| src[j as usize].load() * wt)
                .sum::<Vec4>()
                .into();
        }
    }

    /// Output row `y` of the windowed filters from its taps' rows of the
    /// horizontal pass (`rows[i]` for tap i).
    fn vertical<T: Texel>(&self, y: u32, rows: &[&[Rgba]], out: &mut [T]) {
        let t = &self.ty[y as usize];
        for (x, o) in out.iter_mut().enumerate() {
            let v: Vec4 = t
                .iter()
                .zip(rows)
                .map(|(&(_, wt), r)| r[x].to_vec4() * wt)
                .sum();
            *o = T::store(v.max(Vec4::ZERO));
        }
    }

    /// Output row of the box from its two source rows.
    fn boxed<T: Texel>(&self, r0: &[T], r1: &[T], out: &mut [T]) {
        if self.w == 1 {
            out[0] = T::average4(r0[0], r0[0], r1[0], r1[0]);
        } else {
            box_row(out, r0, r1);
        }
    }

    /// The step over a whole level in memory.
    pub(crate) fn whole<T: Texel>(&self, src: &Image<T>) -> Image<T> {
        if !self.is_box() {
            return self.windowed(src);
        }
        let (nw, nh) = self.out_size();
        let mut out = vec![T::store(Vec4::ZERO); nw as usize * nh as usize];
        crate::image::advise_huge_pages(&out);
        out.par_chunks_mut(nw as usize)
            .with_min_len(8)
            .enumerate()
            .for_each(|(y, row)| {
                let r = self.inputs(y as u32);
                self.boxed(src.row(r[0]), src.row(r[1]), row);
            });
        Image::from_vec(nw, nh, out).expect("a level is smaller than the one above")
    }

    /// The windowed filters' step over a whole level, from texels of type
    /// `S` into texels of type `T` (a linear 8-bit level 0 into 16 bits).
    pub(crate) fn windowed<S: Texel, T: Texel>(&self, src: &Image<S>) -> Image<T> {
        let (nw, nh) = self.out_size();
        let mut out = vec![T::store(Vec4::ZERO); nw as usize * nh as usize];
        crate::image::advise_huge_pages(&out);
        let mut mid = vec![Rgba::TRANSPARENT; nw as usize * self.h as usize];
        mid.par_chunks_mut(nw as usize)
            .enumerate()
            .for_each(|(y, row)| self.horizontal(src.row(y as u32), row));
        let mid_row = |j: u32| &mid[j as usize * nw as usize..][..nw as usize];
        out.par_chunks_mut(nw as usize)
            .enumerate()
            .for_each(|(y, row)| {
                let rows: Vec<&[Rgba]> = self.inputs(y as u32).into_iter().map(mid_row).collect();
                self.vertical(y as u32, &rows, row);
            });
        Image::from_vec(nw, nh, out).expect("a level is smaller than the one above")
    }
}

/// Level 0 of an 8-bit source decoded from its bytes (`decode`: one row
/// of RGBA bytes into texels of type `S`) and its whole pyramid above, in
/// 16 bits. With the box filter, level 1 is boxed from each pair of rows
/// as they are decoded, while they are in cache (the same bits as boxing
/// the decoded level: [`Box16`]); the windowed filters step the decoded
/// level. `bytes` holds `width` x `height` RGBA texels in rows.
pub(crate) fn decode_and_build<S: Box16>(
    (width, height): (u32, u32),
    bytes: &[u8],
    decode: impl Fn(&[u8], &mut [S]) + Sync,
    filter: MipFilter,
    wrap: Wrap2,
) -> (Image<S>, Vec<Image<[u16; 4]>>) {
    let (w, h) = (width as usize, height as usize);
    let mut base = vec![S::store(Vec4::ZERO); w * h];
    crate::image::advise_huge_pages(&base);
    let step = Step::new(width, height, filter, wrap);
    let (nw, nh) = step.out_size();
    let more = level_count(width, height) > 1;
    let level1 = if step.is_box() && more {
        // One level-1 row a pair of rows; an odd last row makes one more,
        // which is dropped.
        let mut out = vec![[0u16; 4]; nw as usize * h.div_ceil(2)];
        crate::image::advise_huge_pages(&out);
        base.par_chunks_mut(2 * w)
            .zip(bytes.par_chunks(8 * w))
            .zip(out.par_chunks_mut(nw as usize))
            .with_min_len(4)
            .for_each(|((rows, inp), o)| {
                for (r, i) in rows.chunks_exact_mut(w).zip(inp.chunks_exact(4 * w)) {
                    decode(i, r);
                }
                let (r0, r1) = (&rows[..w], &rows[rows.len() - w..]);
                if w == 1 {
                    S::box_row16(o, &[r0[0], r0[0]], &[r1[0], r1[0]]);
                } else {
                    box_row16(o, r0, r1);
                }
            });
        out.truncate(nw as usize * nh as usize);
        Some(Image::from_vec(nw, nh, out).expect("a level is smaller than the one above"))
    } else {
        base.par_chunks_mut(w)
            .zip(bytes.par_chunks(4 * w))
            .with_min_len(8)
            .for_each(|(r, i)| decode(i, r));
        None
    };
    let base = Image::from_vec(width, height, base).expect("the caller checked the size");
    let above = match level1 {
        Some(l1) => build(l1, filter, wrap),
        None if more => build(step.windowed(&base), filter, wrap),
        None => Vec::new(),
    };
    (base, above)
}

/// A source texel the box steps into 16 bits: 16-bit texels as
/// [`Texel::box_row`], bytes b as the 16-bit b * 257 they stand for.
pub(crate) trait Box16: Texel {
    /// `out[x]` = the 16-bit mean of texels 2x and 2x + 1 of `r0` and `r1`
    /// (which hold at least 2 `out.len()`): the scalar reference.
    fn box_row16(out: &mut [[u16; 4]], r0: &[Self], r1: &[Self]);

    /// [`Box16::box_row16`] with AVX2, the same bits.
    ///
    /// # Safety
    ///
    /// The CPU must support AVX2; callers check it (`avx2_allowed`).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn box_row16_avx2(out: &mut [[u16; 4]], r0: &[Self], r1: &[Self]) {
        // The scalar loop, vectorised by the compiler for AVX2.
        Self::box_row16(out, r0, r1);
    }
}

impl Box16 for [u16; 4] {
    #[inline(always)]
    fn box_row16(out: &mut [[u16; 4]], r0: &[Self], r1: &[Self]) {
        <[u16; 4] as Texel>::box_row(out, r0, r1);
    }
}

/// The 16-bit mean of four bytes' sum s (at most 1020), as 16-bit texels
/// round it: (257 s + 2) >> 2, which is 64 s + ((s + 2) >> 2) (256 s is a
/// multiple of 4), and never leaves 16 bits.
#[inline(always)]
fn mean16(s: u16) -> u16 {
    (s << 6) + ((s + 2) >> 2)
}

impl Box16 for [u8; 4] {
    #[inline(always)]
    fn box_row16(out: &mut [[u16; 4]], r0: &[Self], r1: &[Self]) {
        for ((o, a), b) in out
            .iter_mut()
            .zip(r0.chunks_exact(2))
            .zip(r1.chunks_exact(2))
        {
            *o = std::array::from_fn(|c| {
                mean16(
                    u16::from(a[0][c])
                        + u16::from(a[1][c])
                        + u16::from(b[0][c])
                        + u16::from(b[1][c]),
                )
            });
        }
    }

    /// Four output texels a step: the bytes of each texel pair shuffled so
    /// that a channel's two bytes sit side by side, summed in pairs by one
    /// multiply-add (`maddubs` by 1), the two rows added, then
    /// [`mean16`] in sixteen 16-bit lanes.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn box_row16_avx2(out: &mut [[u16; 4]], r0: &[Self], r1: &[Self]) {
        use std::arch::x86_64::*;
        let n = out.len();
        let whole = n / 4 * 4;
        // Within each 8 bytes (two texels): c0 c0' c1 c1' c2 c2' c3 c3'.
        let pair = _mm256_setr_epi8(
            0, 4, 1, 5, 2, 6, 3, 7, 8, 12, 9, 13, 10, 14, 11, 15, //
            0, 4, 1, 5, 2, 6, 3, 7, 8, 12, 9, 13, 10, 14, 11, 15,
        );
        let ones = _mm256_set1_epi8(1);
        let two = _mm256_set1_epi16(2);
        for x in (0..whole).step_by(4) {
            // SAFETY: texels 2x .. 2x + 7 of both rows exist (the rows hold
            // 2 n texels and x + 4 <= n), and out[x .. x + 4] is 32 bytes.
            unsafe {
                let a = _mm256_loadu_si256(r0.as_ptr().add(2 * x).cast());
                let b = _mm256_loadu_si256(r1.as_ptr().add(2 * x).cast());
                let sa = _mm256_maddubs_epi16(_mm256_shuffle_epi8(a, pair), ones);
                let sb = _mm256_maddubs_epi16(_mm256_shuffle_epi8(b, pair), ones);
                let s = _mm256_add_epi16(sa, sb);
                let m = _mm256_add_epi16(
                    _mm256_slli_epi16::<6>(s),
                    _mm256_srli_epi16::<2>(_mm256_add_epi16(s, two)),
                );
                _mm256_storeu_si256(out.as_mut_ptr().add(x).cast(), m);
            }
        }
        Self::box_row16(&mut out[whole..], &r0[2 * whole..], &r1[2 * whole..]);
    }
}

/// [`Box16::box_row16`] on the widest SIMD the CPU has.
fn box_row16<S: Box16>(out: &mut [[u16; 4]], r0: &[S], r1: &[S]) {
    #[cfg(target_arch = "x86_64")]
    if crate::cpu::avx2_allowed() {
        // SAFETY: the CPU has AVX2 (`avx2_allowed` checked it).
        return unsafe { S::box_row16_avx2(out, r0, r1) };
    }
    S::box_row16(out, r0, r1);
}

/// [`Texel::box_row`] on the widest SIMD the CPU has.
fn box_row<T: Texel>(out: &mut [T], r0: &[T], r1: &[T]) {
    #[cfg(target_arch = "x86_64")]
    if crate::cpu::avx2_allowed() {
        /// `Texel::box_row` compiled with AVX2.
        ///
        /// # Safety
        ///
        /// The CPU must support AVX2; callers check it (`simd_path`,
        /// `avx2_allowed`) before dispatching here.
        #[target_feature(enable = "avx2")]
        unsafe fn avx2<T: Texel>(out: &mut [T], r0: &[T], r1: &[T]) {
            T::box_row(out, r0, r1);
        }
        // SAFETY: the CPU has AVX2 (`avx2_allowed` checked it).
        return unsafe { avx2(out, r0, r1) };
    }
    T::box_row(out, r0, r1);
}

/// Normalised taps for resampling an axis of `n_in` texels to `n_out`.
fn taps(n_in: u32, n_out: u32, filter: MipFilter, mode: WrapMode) -> Vec<Taps> {
    let scale = n_in as f32 / n_out as f32;
    let radius = 3.0 * scale;
    let mode = if mode == WrapMode::Border {
        WrapMode::Clamp
    } else {
        mode
    };
    (0..n_out)
        .map(|i| {
            let centre = (i as f32 + 0.5) * scale;
            let first = (centre - radius).floor() as i32;
            let last = (centre + radius).ceil() as i32;
            let mut t: Taps = (first..=last)
                .filter_map(|j| {
                    let w = filter.weight((j as f32 + 0.5 - centre) / scale);
                    (w != 0.0).then(|| (remap(j, n_in, mode).expect("not border"), w))
                })
                .collect();
            let sum: f32 = t.iter().map(|&(_, w)| w).sum();
            for tap in &mut t {
                tap.1 /= sum;
            }
            t
        })
        .collect()
}

/// A [`Step`] over a level that arrives a band of rows at a time, top to
/// bottom, building the next level whole (it is a quarter of the size).
/// It keeps only the rows that outputs still to be made will read: a few
/// rows for the box and the windowed filters, plus, under repeat wrap, the
/// first rows, which the last outputs read, until the end.
pub(crate) struct Stream {
    step: Step,
    out: Image<Rgba>,
    /// Rows of level k (box) or of its horizontal pass (windowed), by index.
    kept: HashMap<u32, Vec<Rgba>>,
    /// Per source row r: the outputs whose last input is r.
    ready: Vec<Vec<u32>>,
    /// Per source row r: the rows no output after r reads.
    release: Vec<Vec<u32>>,
    /// Rows received so far.
    next: u32,
}

impl Stream {
    pub(crate) fn new(w: u32, h: u32, filter: MipFilter, wrap: Wrap2) -> Stream {
        let step = Step::new(w, h, filter, wrap);
        let (nw, nh) = step.out_size();
        let mut ready = vec![Vec::new(); h as usize];
        let mut last_reader = vec![0u32; h as usize];
        for y in 0..nh {
            let inputs = step.inputs(y);
            let at = *inputs.iter().max().expect("an output reads a row");
            ready[at as usize].push(y);
            for r in inputs {
                last_reader[r as usize] = last_reader[r as usize].max(at);
            }
        }
        let mut release = vec![Vec::new(); h as usize];
        for (r, &at) in last_reader.iter().enumerate() {
            release[(at as usize).max(r)].push(r as u32);
        }
        let out = Image::from_vec(nw, nh, vec![Rgba::TRANSPARENT; nw as usize * nh as usize])
            .expect("the size is the step's");
        Stream {
            step,
            out,
            kept: HashMap::new(),
            ready,
            release,
            next: 0,
        }
    }

    /// The next rows of level k (a whole number of rows, `w` texels each).
    pub(crate) fn push(&mut self, band: &[Rgba]) {
        let w = self.step.w as usize;
        let first = self.next;
        let count = (band.len() / w) as u32;
        let (nw, _) = self.step.out_size();
        let rows: Vec<(u32, Vec<Rgba>)> = band
            .par_chunks(w)
            .enumerate()
            .map(|(i, src)| {
                let row = if self.step.is_box() {
                    src.to_vec()
                } else {
                    let mut row = vec![Rgba::TRANSPARENT; nw as usize];
                    self.step.horizontal(src, &mut row);
                    row
                };
                (first + i as u32, row)
            })
            .collect();
        self.kept.extend(rows);
        self.next += count;
        let outputs: Vec<u32> = (first..self.next)
            .flat_map(|r| self.ready[r as usize].iter().copied())
            .collect();
        let (step, kept) = (&self.step, &self.kept);
        let made: Vec<(u32, Vec<Rgba>)> = outputs
            .par_iter()
            .map(|&y| {
                let rows: Vec<&[Rgba]> = step.inputs(y).iter().map(|r| &kept[r][..]).collect();
                let mut row = vec![Rgba::TRANSPARENT; nw as usize];
                if step.is_box() {
                    step.boxed(rows[0], rows[1], &mut row);
                } else {
                    step.vertical(y, &rows, &mut row);
                }
                (y, row)
            })
            .collect();
        for (y, row) in made {
            self.out.row_mut(y).copy_from_slice(&row);
        }
        for r in first..self.next {
            for gone in std::mem::take(&mut self.release[r as usize]) {
                self.kept.remove(&gone);
            }
        }
    }

    /// Rows held now (for tests of the memory bound).
    #[cfg(test)]
    fn held(&self) -> usize {
        self.kept.len()
    }

    /// The next level, once every row of level k has been pushed.
    pub(crate) fn finish(self) -> Image<Rgba> {
        debug_assert_eq!(self.next, self.step.h, "every row was pushed");
        self.out
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_byte_box_forms_agree() {
        // Random bytes and the largest sum, on rows of every length mod 4.
        let mut state = 9u32;
        let mut byte = || {
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (state >> 24) as u8
        };
        for n in [1usize, 3, 4, 5, 8, 13, 64] {
            let mut rows: Vec<Vec<[u8; 4]>> = (0..2)
                .map(|_| {
                    (0..2 * n)
                        .map(|_| [byte(), byte(), byte(), byte()])
                        .collect()
                })
                .collect();
            rows[0][0] = [255; 4];
            rows[0][1] = [255; 4];
            rows[1][0] = [255; 4];
            rows[1][1] = [255, 0, 1, 2];
            let mut want = vec![[0u16; 4]; n];
            <[u8; 4] as Box16>::box_row16(&mut want, &rows[0], &rows[1]);
            // The definition: the 16-bit box of b * 257.
            for (x, w) in want.iter().enumerate() {
                for c in 0..4 {
                    let s: u32 = [
                        rows[0][2 * x],
                        rows[0][2 * x + 1],
                        rows[1][2 * x],
                        rows[1][2 * x + 1],
                    ]
                    .iter()
                    .map(|t| u32::from(t[c]) * 257)
                    .sum();
                    assert_eq!(u32::from(w[c]), (s + 2) >> 2);
                }
            }
            let mut got = vec![[0u16; 4]; n];
            box_row16(&mut got, &rows[0], &rows[1]);
            assert_eq!(got, want, "{n}");
        }
    }

    use super::*;

    fn noise(w: u32, h: u32) -> Image<Rgba> {
        Image::from_fn(w, h, |x, y| {
            let s = ((x * 7919 + y * 104729) % 1013) as f32 / 1013.0;
            Rgba::new(s, 1.0 - s, (s * 3.0).fract(), 0.5 + 0.5 * s)
        })
        .unwrap()
    }

    #[test]
    fn a_level_streamed_in_bands_equals_the_level_built_whole() {
        for filter in [MipFilter::Box, MipFilter::Kaiser, MipFilter::Lanczos] {
            for wrap in [WrapMode::Repeat, WrapMode::Clamp, WrapMode::Mirror] {
                for (w, h, band) in [(37, 29, 5), (64, 64, 16), (9, 1, 1), (1, 13, 4)] {
                    let src = noise(w, h);
                    let wrap = Wrap2::both(wrap);
                    let whole = Step::new(w, h, filter, wrap).whole(&src);
                    let mut s = Stream::new(w, h, filter, wrap);
                    let mut most = 0;
                    for rows in src.texels().chunks(band * w as usize) {
                        s.push(rows);
                        most = most.max(s.held());
                    }
                    let streamed = s.finish();
                    assert_eq!(
                        whole.texels(),
                        streamed.texels(),
                        "{filter:?} {wrap:?} {w} x {h}"
                    );
                    // A band plus the filter's reach (and under repeat the
                    // first rows), never the level.
                    if h == 64 {
                        assert!(most <= band + 24, "{filter:?} {wrap:?}: {most} rows held");
                    }
                }
            }
        }
    }
}
