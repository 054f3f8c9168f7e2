//! The batch kernels behind [`Texture2D::sample_many`](super::Texture2D::sample_many):
//! bilinear and trilinear lookups eight at a time, in structure-of-arrays
//! form so the coordinate arithmetic runs in SIMD lanes, with every lane's
//! texel addresses known before the first texel is read (the loads of
//! eight lookups overlap instead of waiting on each other).
//!
//! The results equal the scalar definitions in [`super::lookup`]; the
//! wrap modes are applied here to coordinates reduced to one period
//! first (repeat: u - floor(u); mirror: u - 2 floor(u / 2)), which keeps
//! the arithmetic branch-free and is more precise than scaling a large u
//! (tests compare both over random inputs). On x86-64 the same code is
//! also compiled for AVX2 and chosen at run time; without FMA contraction
//! both paths round identically, so results do not depend on the CPU.

// Lane loops index several per-lane arrays at once; iterators would hide that.
#![allow(clippy::needless_range_loop)]

use glam::{Vec2, Vec4};

use super::coord::TexCoord;
use super::filter::level_of_detail;
use super::lookup::{Sampling, COORD_LIMIT};
use super::texel::Texel;
use super::wrap::WrapMode;
use crate::color::Rgba;
use crate::image::Image;

/// Lookups per block.
pub(crate) const LANES: usize = 8;

/// floor(x) for finite |x| <= 2^30: every coordinate reaching it is
/// clamped to [`COORD_LIMIT`] and NaN lanes are zeroed in [`gather_uv`].
#[inline(always)]
fn floor_i32(x: f32) -> i32 {
    debug_assert!(x.abs() <= 1.1e9, "{x}");
    // SAFETY: x is finite and well inside the i32 range (see above).
    let i = unsafe { x.to_int_unchecked::<i32>() };
    i - i32::from(x < i as f32)
}

/// floor(t) as f32 for any finite t (values beyond 2^23 are integers already).
#[inline(always)]
fn floor_f32(t: f32) -> f32 {
    const BIG: f32 = 8_388_608.0;
    let f = floor_i32(t.clamp(-BIG, BIG)) as f32;
    if t.abs() >= BIG {
        t
    } else {
        f
    }
}

/// The two texel indices and the blend weight of each lane along one axis.
#[derive(Default)]
struct Axis {
    i0: [u32; LANES],
    i1: [u32; LANES],
    frac: [f32; LANES],
    /// For border wrap: whether each index is inside the texture.
    in0: [bool; LANES],
    in1: [bool; LANES],
}

#[inline(always)]
fn axis(t: &[f32; LANES], n: &[u32; LANES], mode: WrapMode) -> Axis {
    let mut a = Axis::default();
    match mode {
        WrapMode::Repeat => {
            for k in 0..LANES {
                let (nf, ni) = (n[k] as f32, n[k] as i32);
                let x = (t[k] - floor_f32(t[k])) * nf - 0.5;
                let i = floor_i32(x);
                a.frac[k] = x - i as f32;
                a.i0[k] = if i < 0 { i + ni } else { i } as u32;
                a.i1[k] = if i + 1 >= ni { i + 1 - ni } else { i + 1 } as u32;
            }
        }
        WrapMode::Mirror => {
            for k in 0..LANES {
                let (nf, ni) = (n[k] as f32, n[k] as i32);
                let r = t[k] - 2.0 * floor_f32(t[k] * 0.5);
                let x = r * nf - 0.5;
                let i = floor_i32(x);
                a.frac[k] = x - i as f32;
                let fold = |j: i32| {
                    let j = if j >= 2 * ni { j - 2 * ni } else { j };
                    if j < 0 {
                        -1 - j
                    } else if j >= ni {
                        2 * ni - 1 - j
                    } else {
                        j
                    }
                };
                a.i0[k] = fold(i) as u32;
                a.i1[k] = fold(i + 1) as u32;
            }
        }
        WrapMode::Clamp | WrapMode::Border => {
            for k in 0..LANES {
                let ni = n[k] as i32;
                let x = (t[k] * n[k] as f32).clamp(-COORD_LIMIT, COORD_LIMIT) - 0.5;
                let i = floor_i32(x);
                a.frac[k] = x - i as f32;
                a.i0[k] = i.clamp(0, ni - 1) as u32;
                a.i1[k] = (i + 1).clamp(0, ni - 1) as u32;
                a.in0[k] = (0..ni).contains(&i);
                a.in1[k] = (0..ni).contains(&(i + 1));
            }
        }
    }
    a
}

/// Where a level's texels are and how big it is.
#[derive(Clone, Copy)]
struct LevelRef<'a, T> {
    texels: &'a [T],
    width: u32,
    height: u32,
}

impl<'a, T: Texel> LevelRef<'a, T> {
    #[inline(always)]
    fn of(img: &'a Image<T>) -> Self {
        LevelRef {
            texels: img.texels(),
            width: img.width(),
            height: img.height(),
        }
    }
}

/// The four taps of eight bilinear lookups: flat texel indices into each
/// lane's level, weights (with the texel format's scale folded in), and the
/// weight of the border colour (border wrap only).
#[derive(Default)]
pub(crate) struct Taps {
    pub idx: [[u32; LANES]; 4],
    pub weight: [[f32; LANES]; 4],
    pub border: [f32; LANES],
}

/// What the tap computation reads: each lane's uv and level size.
pub(crate) struct Lanes {
    pub u: [f32; LANES],
    pub v: [f32; LANES],
    pub w: [u32; LANES],
    pub h: [u32; LANES],
}

/// The portable tap computation; `kernel_avx2::taps` is the same in AVX2.
#[inline(always)]
fn taps_portable(l: &Lanes, mode_u: WrapMode, mode_v: WrapMode, scale: f32, out: &mut Taps) {
    let (w, h) = (&l.w, &l.h);
    let ax = axis(&l.u, w, mode_u);
    let ay = axis(&l.v, h, mode_v);
    let border_u = mode_u == WrapMode::Border;
    let border_v = mode_v == WrapMode::Border;
    for k in 0..LANES {
        let (r0, r1) = (ay.i0[k] * w[k], ay.i1[k] * w[k]);
        out.idx[0][k] = r0 + ax.i0[k];
        out.idx[1][k] = r0 + ax.i1[k];
        out.idx[2][k] = r1 + ax.i0[k];
        out.idx[3][k] = r1 + ax.i1[k];
        let (fx, fy) = (ax.frac[k], ay.frac[k]);
        let (x0, x1, y0, y1) = (1.0 - fx, fx, 1.0 - fy, fy);
        let (mut ix0, mut ix1, mut iy0, mut iy1) = (x0, x1, y0, y1);
        if border_u {
            ix0 = if ax.in0[k] { x0 } else { 0.0 };
            ix1 = if ax.in1[k] { x1 } else { 0.0 };
        }
        if border_v {
            iy0 = if ay.in0[k] { y0 } else { 0.0 };
            iy1 = if ay.in1[k] { y1 } else { 0.0 };
        }
        let inside = [ix0 * iy0, ix1 * iy0, ix0 * iy1, ix1 * iy1];
        for t in 0..4 {
            out.weight[t][k] = inside[t] * scale;
        }
        if border_u || border_v {
            let total = [x0 * y0, x1 * y0, x0 * y1, x1 * y1];
            out.border[k] = (total[0] - inside[0])
                + (total[1] - inside[1])
                + (total[2] - inside[2])
                + (total[3] - inside[3]);
        }
    }
}

/// The taps of eight lanes, lane k on level `level[k]`.
#[inline(always)]
fn lane_taps<T: Texel, const AVX2: bool>(
    level: &[LevelRef<'_, T>; LANES],
    u: &[f32; LANES],
    v: &[f32; LANES],
    s: &Sampling,
) -> Taps {
    let mut lanes = Lanes {
        u: *u,
        v: *v,
        w: [1; LANES],
        h: [1; LANES],
    };
    for k in 0..LANES {
        (lanes.w[k], lanes.h[k]) = (level[k].width, level[k].height);
    }
    let mut taps = Taps::default();
    #[cfg(target_arch = "x86_64")]
    if AVX2 {
        // SAFETY: AVX2 is only true when `run` found the CPU has it; uv are finite.
        unsafe { super::kernel_avx2::taps(&lanes, s.wrap.u, s.wrap.v, T::SCALE, &mut taps) };
    } else {
        taps_portable(&lanes, s.wrap.u, s.wrap.v, T::SCALE, &mut taps);
    }
    #[cfg(not(target_arch = "x86_64"))]
    taps_portable(&lanes, s.wrap.u, s.wrap.v, T::SCALE, &mut taps);
    taps
}

/// Asks the memory system for the texel rows of a block's taps ahead of use.
#[inline(always)]
fn prefetch<T: Texel>(level: &LevelRef<'_, T>, taps: &Taps) {
    #[cfg(target_arch = "x86_64")]
    for row in [&taps.idx[0], &taps.idx[2]] {
        for &i in row {
            // SAFETY: prefetching has no architectural effect; the index is
            // within the level (the taps are wrapped) and wrapping_add keeps
            // the pointer arithmetic defined regardless.
            unsafe {
                std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(
                    level.texels.as_ptr().wrapping_add(i as usize).cast(),
                )
            };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (level, taps);
}

/// The weighted sums of the texels of eight lanes' taps.
#[inline(always)]
fn accumulate<T: Texel>(
    level: &[LevelRef<'_, T>; LANES],
    taps: &Taps,
    s: &Sampling,
) -> [Vec4; LANES] {
    let border = s.wrap.u == WrapMode::Border || s.wrap.v == WrapMode::Border;
    let mut out = [Vec4::ZERO; LANES];
    for k in 0..LANES {
        let t = level[k].texels;
        let mut c = t[taps.idx[0][k] as usize].raw() * taps.weight[0][k]
            + t[taps.idx[1][k] as usize].raw() * taps.weight[1][k]
            + t[taps.idx[2][k] as usize].raw() * taps.weight[2][k]
            + t[taps.idx[3][k] as usize].raw() * taps.weight[3][k];
        if border {
            c += s.border * taps.border[k];
        }
        out[k] = c;
    }
    out
}

/// The uv of a block's lookups (tail lanes repeat lane 0) and which are finite.
#[inline(always)]
fn gather_uv(coords: &[TexCoord]) -> ([f32; LANES], [f32; LANES], [bool; LANES]) {
    let (mut u, mut v, mut ok) = ([0.0; LANES], [0.0; LANES], [false; LANES]);
    for k in 0..LANES {
        let c = if k < coords.len() {
            &coords[k]
        } else {
            &coords[0]
        };
        ok[k] = c.uv.x.is_finite() & c.uv.y.is_finite();
        // Non-finite lanes compute at (0, 0) and are replaced by the border.
        (u[k], v[k]) = if ok[k] { (c.uv.x, c.uv.y) } else { (0.0, 0.0) };
    }
    (u, v, ok)
}

#[inline(always)]
fn scatter(out: &mut [Rgba], values: &[Vec4; LANES], finite: &[bool; LANES], border: Vec4) {
    for k in 0..out.len() {
        out[k] = if finite[k] { values[k] } else { border }.into();
    }
}

#[inline(always)]
fn bilinear_blocks<T: Texel, const AVX2: bool>(
    level0: &[Image<T>],
    coords: &[TexCoord],
    out: &mut [Rgba],
    s: &Sampling,
) {
    // Software-pipelined: the taps of block b + 1 are computed and their
    // texels prefetched before block b's texels are read, so scattered
    // lookups overlap their waits on memory.
    let level = [LevelRef::of(&level0[0]); LANES];
    let n = coords.len().div_ceil(LANES);
    let mut cur: (Taps, [bool; LANES]) = Default::default();
    let mut next: (Taps, [bool; LANES]) = Default::default();
    prepare::<T, AVX2>(&level, coords, 0, s, &mut cur);
    for (b, o) in out.chunks_mut(LANES).enumerate() {
        if b + 1 < n {
            prepare::<T, AVX2>(&level, coords, b + 1, s, &mut next);
        }
        scatter(o, &accumulate(&level, &cur.0, s), &cur.1, s.border);
        std::mem::swap(&mut cur, &mut next);
    }
}

/// Computes block `b`'s taps into `slot` and prefetches its texels.
#[inline(always)]
fn prepare<T: Texel, const AVX2: bool>(
    level: &[LevelRef<'_, T>; LANES],
    coords: &[TexCoord],
    b: usize,
    s: &Sampling,
    slot: &mut (Taps, [bool; LANES]),
) {
    let end = ((b + 1) * LANES).min(coords.len());
    let (u, v, finite) = gather_uv(&coords[b * LANES..end]);
    slot.0 = lane_taps::<T, AVX2>(level, &u, &v, s);
    slot.1 = finite;
    prefetch(&level[0], &slot.0);
}

#[inline(always)]
fn trilinear_blocks<T: Texel, const AVX2: bool>(
    levels: &[Image<T>],
    coords: &[TexCoord],
    out: &mut [Rgba],
    s: &Sampling,
) {
    let base = &levels[0];
    let size = Vec2::new(base.width() as f32, base.height() as f32);
    let last = levels.len() - 1;
    for (c, o) in coords.chunks(LANES).zip(out.chunks_mut(LANES)) {
        let (u, v, finite) = gather_uv(c);
        let (mut k0, mut k1, mut t) = ([0usize; LANES], [0usize; LANES], [0f32; LANES]);
        for k in 0..LANES {
            let (dx, dy) = if k < c.len() { &c[k] } else { &c[0] }.finite_derivatives();
            let d = level_of_detail(dx, dy, size, s.lod);
            // D <= 0 (or NaN from overflowing footprints): level 0 alone.
            if d > 0.0 {
                let d0 = d.floor();
                let level = d0 as usize;
                if level >= last {
                    (k0[k], k1[k]) = (last, last);
                } else {
                    (k0[k], k1[k], t[k]) = (level, level + 1, d - d0);
                }
            }
        }
        let (mut l0, mut l1) = ([LevelRef::of(base); LANES], [LevelRef::of(base); LANES]);
        let mut blend = false;
        for k in 0..LANES {
            l0[k] = LevelRef::of(&levels[k0[k]]);
            l1[k] = LevelRef::of(&levels[k1[k]]);
            blend |= t[k] > 0.0;
        }
        let mut values = accumulate(&l0, &lane_taps::<T, AVX2>(&l0, &u, &v, s), s);
        if blend {
            let w1 = accumulate(&l1, &lane_taps::<T, AVX2>(&l1, &u, &v, s), s);
            for k in 0..LANES {
                values[k] = values[k] * (1.0 - t[k]) + w1[k] * t[k];
            }
        }
        scatter(o, &values, &finite, s.border);
    }
}

/// Which batch kernel to run.
#[derive(Clone, Copy)]
pub(crate) enum Kernel {
    Bilinear,
    Trilinear,
}

#[inline(always)]
fn blocks<T: Texel, const AVX2: bool>(
    kernel: Kernel,
    levels: &[Image<T>],
    coords: &[TexCoord],
    out: &mut [Rgba],
    s: &Sampling,
) {
    match kernel {
        Kernel::Bilinear => bilinear_blocks::<T, AVX2>(levels, coords, out, s),
        Kernel::Trilinear => trilinear_blocks::<T, AVX2>(levels, coords, out, s),
    }
}

/// Runs `kernel` over a slice of lookups on the widest SIMD the CPU has.
pub(crate) fn run<T: Texel>(
    kernel: Kernel,
    levels: &[Image<T>],
    coords: &[TexCoord],
    out: &mut [Rgba],
    s: &Sampling,
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        unsafe { blocks_avx2(kernel, levels, coords, out, s) };
        return;
    }
    blocks::<T, false>(kernel, levels, coords, out, s);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn blocks_avx2<T: Texel>(
    kernel: Kernel,
    levels: &[Image<T>],
    coords: &[TexCoord],
    out: &mut [Rgba],
    s: &Sampling,
) {
    blocks::<T, true>(kernel, levels, coords, out, s);
}

/// The portable path alone, for tests that compare it with the AVX2 one.
#[cfg(test)]
pub(crate) fn run_portable<T: Texel>(
    kernel: Kernel,
    levels: &[Image<T>],
    coords: &[TexCoord],
    out: &mut [Rgba],
    s: &Sampling,
) {
    blocks::<T, false>(kernel, levels, coords, out, s);
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::texture::lookup;
    use crate::texture::mipmap::{Levels, MipFilter, MipMap};
    use crate::texture::wrap::Wrap2;
    use crate::{ColorSpace, LodRule};

    /// xorshift64: reproducible test inputs in [0, 1).
    pub(crate) struct Rng(pub u64);
    impl Rng {
        pub(crate) fn f(&mut self) -> f32 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 40) as f32 / (1u64 << 24) as f32
        }
    }

    fn coords(rng: &mut Rng, n: usize, span: f32) -> Vec<TexCoord> {
        (0..n)
            .map(|i| {
                let uv = Vec2::new(rng.f() * 2.0 - 1.0, rng.f() * 2.0 - 1.0) * span;
                // Every 8th lookup on an exact texel edge or centre of a 16-texel grid.
                let uv = if i % 8 == 3 {
                    (uv * 32.0).round() / 32.0
                } else {
                    uv
                };
                let r = 2f32.powf(rng.f() * 12.0 - 4.0) / 64.0;
                let a = rng.f() * 6.3;
                TexCoord::new(
                    uv,
                    Vec2::new(a.cos(), a.sin()) * r,
                    Vec2::new(-a.sin(), a.cos()) * r * (0.2 + rng.f()),
                )
            })
            .collect()
    }

    /// The batch kernels equal the scalar definitions, and the AVX2 path
    /// equals the portable one bit for bit.
    fn check<T: Texel>(levels: &[Image<T>], rng: &mut Rng) {
        for &u in &WrapMode::ALL {
            for &v in &WrapMode::ALL {
                for lod in LodRule::ALL {
                    let s = Sampling {
                        wrap: Wrap2 { u, v },
                        border: Vec4::new(0.25, 0.5, 0.75, 1.0),
                        lod,
                        max_aniso: 16.0,
                        footprint: crate::texture::filter::Footprint::Parallelogram,
                    };
                    for span in [1.0, 40.0] {
                        let mut c = coords(rng, 203, span);
                        c[5].uv.x = f32::NAN;
                        c[9].uv.y = f32::INFINITY;
                        for (kernel, name) in [
                            (Kernel::Bilinear, "bilinear"),
                            (Kernel::Trilinear, "trilinear"),
                        ] {
                            let levels = match kernel {
                                Kernel::Bilinear => &levels[..1],
                                Kernel::Trilinear => levels,
                            };
                            let mut fast = vec![Rgba::TRANSPARENT; c.len()];
                            let mut portable = fast.clone();
                            run(kernel, levels, &c, &mut fast, &s);
                            run_portable(kernel, levels, &c, &mut portable, &s);
                            if let Some(k) = (0..c.len()).find(|&k| fast[k] != portable[k]) {
                                let want = lookup::bilinear(&levels[0], c[k].uv, &s);
                                panic!(
                                    "{name} {u}/{v} {lod}: lookup {k} {:?}: AVX2 {:?}, portable {:?}, scalar {want:?}",
                                    c[k], fast[k], portable[k]
                                );
                            }
                            for (k, (got, c)) in fast.iter().zip(&c).enumerate() {
                                let want = match kernel {
                                    Kernel::Bilinear => lookup::bilinear(&levels[0], c.uv, &s),
                                    Kernel::Trilinear => lookup::trilinear(levels, c, &s),
                                };
                                // Coordinates are reduced to one period before scaling
                                // (repeat, mirror), so they round differently from the
                                // scalar definition by about span * size * 2^-24 texels.
                                let tol = 2e-5 * span * 64.0;
                                let err = (got.to_vec4() - want).abs().max_element();
                                assert!(
                                    err <= tol,
                                    "{name} {u}/{v} {lod} lookup {k} {c:?}: {got:?} vs {want:?}"
                                );
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn batch_kernels_match_the_definitions_for_both_texel_formats() {
        let mut rng = Rng(99);
        let img = Image::from_fn(37, 20, |x, y| {
            [(x * 7) as u8, (y * 11) as u8, ((x * y) % 256) as u8, 200]
        })
        .unwrap();
        let m = MipMap::from_rgba8(&img, ColorSpace::Srgb, MipFilter::Box, Wrap2::default());
        let Levels::Unorm16(l) = &m.levels else {
            unreachable!()
        };
        check(l, &mut rng);
        let img = Image::from_fn(16, 64, |x, y| {
            Rgba::new(x as f32 / 16.0, y as f32 / 8.0, 3.0, 1.0)
        })
        .unwrap();
        let m = MipMap::from_image(img, MipFilter::Box, Wrap2::default()).unwrap();
        let Levels::Float(l) = &m.levels else {
            unreachable!()
        };
        check(l, &mut rng);
        let one = Image::from_fn(1, 1, |_, _| Rgba::new(0.5, 0.5, 0.5, 0.5)).unwrap();
        let m = MipMap::from_image(one, MipFilter::Box, Wrap2::default()).unwrap();
        let Levels::Float(l) = &m.levels else {
            unreachable!()
        };
        check(l, &mut rng);
    }
}
