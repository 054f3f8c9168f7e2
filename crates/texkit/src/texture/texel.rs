//! How texels are stored in memory. 8-bit sRGB sources are decoded once,
//! at load, into 16-bit unsigned-normalised linear light (`[u16; 4]`, 8
//! bytes a texel): every 8-bit sRGB code keeps a distinct value (the
//! smallest step between codes, 3e-4, is twenty 16-bit steps) and the
//! filters read half the memory of f32. Linear 8-bit sources keep level 0
//! as their bytes (`[u8; 4]`, half the memory again), each read as the
//! 16-bit value it would have been decoded to (b * 257), so the filters
//! give the same bits; their levels above are 16-bit. Float sources (HDR,
//! EXR, numpy float32) keep f32 (`Rgba`).
//!
//! The scalar definitions read a level through [`Grid`]: an in-memory
//! [`Image`], or a level whose tiles live in the tile cache
//! ([`super::cache`]), so one definition serves both.

use glam::Vec4;

use crate::color::Rgba;
use crate::image::Image;

/// One level's texels as the scalar definitions read them.
pub(crate) trait Grid {
    /// The stored texel format.
    type T: Texel;
    /// Width in texels.
    fn width(&self) -> u32;
    /// Height in texels.
    fn height(&self) -> u32;
    /// The texel at (x, y), which is inside the level.
    fn texel(&self, x: u32, y: u32) -> Self::T;
    /// The texels at (x, y), (x + 1, y), (x, y + 1) and (x + 1, y + 1),
    /// all inside the level: bilinear's taps, read at once (a cached level
    /// finds their tile once).
    #[inline(always)]
    fn quad(&self, x: u32, y: u32) -> [Self::T; 4] {
        [
            self.texel(x, y),
            self.texel(x + 1, y),
            self.texel(x, y + 1),
            self.texel(x + 1, y + 1),
        ]
    }
}

impl<T: Texel> Grid for Image<T> {
    type T = T;
    #[inline(always)]
    fn width(&self) -> u32 {
        Image::width(self)
    }
    #[inline(always)]
    fn height(&self) -> u32 {
        Image::height(self)
    }
    #[inline(always)]
    fn texel(&self, x: u32, y: u32) -> T {
        self.texels()[y as usize * Image::width(self) as usize + x as usize]
    }
    #[inline(always)]
    fn quad(&self, x: u32, y: u32) -> [T; 4] {
        let stride = Image::width(self) as usize;
        let k = y as usize * stride + x as usize;
        let t = self.texels();
        [t[k], t[k + 1], t[k + stride], t[k + stride + 1]]
    }
}

impl<G: Grid> Grid for &G {
    type T = G::T;
    #[inline(always)]
    fn width(&self) -> u32 {
        (**self).width()
    }
    #[inline(always)]
    fn height(&self) -> u32 {
        (**self).height()
    }
    #[inline(always)]
    fn texel(&self, x: u32, y: u32) -> Self::T {
        (**self).texel(x, y)
    }
    #[inline(always)]
    fn quad(&self, x: u32, y: u32) -> [Self::T; 4] {
        (**self).quad(x, y)
    }
}

/// A texel format the kernels are monomorphized over.
pub(crate) trait Texel: Copy + Send + Sync + 'static {
    /// What [`Texel::raw`] must be multiplied by to give linear light.
    const SCALE: f32;
    /// The stored numbers as floats, before scaling by [`Texel::SCALE`]
    /// (the kernels fold the scale into their weights).
    fn raw(self) -> Vec4;
    /// The texel as linear-light RGBA.
    #[inline(always)]
    fn load(self) -> Vec4 {
        self.raw() * Self::SCALE
    }
    /// The nearest texel to a linear-light colour.
    fn store(v: Vec4) -> Self;
    /// The mean of four texels, rounded to the nearest texel.
    fn average4(a: Self, b: Self, c: Self, d: Self) -> Self;

    /// [`Texel::raw`] of the texel at `p` in an SSE register.
    ///
    /// # Safety
    /// `p` points at a texel, and the caller is compiled with AVX2 (the
    /// widening is SSE4.1's).
    #[cfg(target_arch = "x86_64")]
    unsafe fn raw_sse(p: *const Self) -> std::arch::x86_64::__m128;

    /// One row of a 2 x 2 box step: `out[x]` is the mean of texels 2x and
    /// 2x + 1 of rows `r0` and `r1` (`r0`, `r1` hold at least 2 `out.len()`).
    #[inline(always)]
    fn box_row(out: &mut [Self], r0: &[Self], r1: &[Self]) {
        for ((o, a), b) in out
            .iter_mut()
            .zip(r0.chunks_exact(2))
            .zip(r1.chunks_exact(2))
        {
            *o = Self::average4(a[0], a[1], b[0], b[1]);
        }
    }
}

const U16_SCALE: f32 = 1.0 / 65535.0;

impl Texel for [u16; 4] {
    const SCALE: f32 = U16_SCALE;

    /// The texel at `p` in four f32 lanes, unscaled.
    ///
    /// # Safety
    ///
    /// `p` must point to a readable texel; only for functions compiled with
    /// SSE4.1 (every AVX2 caller is).
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn raw_sse(p: *const Self) -> std::arch::x86_64::__m128 {
        // SAFETY: the caller upholds the contract in `# Safety`.
        unsafe {
            use std::arch::x86_64::*;
            _mm_cvtepi32_ps(_mm_cvtepu16_epi32(_mm_loadl_epi64(p.cast())))
        }
    }

    #[inline(always)]
    fn raw(self) -> Vec4 {
        Vec4::new(
            f32::from(self[0]),
            f32::from(self[1]),
            f32::from(self[2]),
            f32::from(self[3]),
        )
    }

    #[inline(always)]
    fn store(v: Vec4) -> Self {
        let q = (v.clamp(Vec4::ZERO, Vec4::ONE) * 65535.0 + 0.5).to_array();
        [q[0] as u16, q[1] as u16, q[2] as u16, q[3] as u16]
    }

    #[inline(always)]
    fn box_row(out: &mut [Self], r0: &[Self], r1: &[Self]) {
        // Flat channel arrays, so the loop vectorises.
        let n = out.len();
        let (a, b) = (r0[..2 * n].as_flattened(), r1[..2 * n].as_flattened());
        for ((o, a), b) in out
            .as_flattened_mut()
            .chunks_exact_mut(4)
            .zip(a.chunks_exact(8))
            .zip(b.chunks_exact(8))
        {
            for c in 0..4 {
                let s =
                    u32::from(a[c]) + u32::from(a[c + 4]) + u32::from(b[c]) + u32::from(b[c + 4]);
                o[c] = ((s + 2) >> 2) as u16;
            }
        }
    }

    #[inline(always)]
    fn average4(a: Self, b: Self, c: Self, d: Self) -> Self {
        let mut o = [0u16; 4];
        for i in 0..4 {
            let s = u32::from(a[i]) + u32::from(b[i]) + u32::from(c[i]) + u32::from(d[i]);
            o[i] = ((s + 2) >> 2) as u16;
        }
        o
    }
}

/// Linear 8-bit texels on the 16-bit scale: byte b reads as b * 257, the
/// value [`MipMap::from_rgba8`](super::mipmap::MipMap::from_rgba8) decodes
/// it to in 16 bits, so every filter gives the bits it gives on the 16-bit
/// level.
impl Texel for [u8; 4] {
    const SCALE: f32 = U16_SCALE;

    /// The texel at `p` in four f32 lanes, unscaled (b * 257 each).
    ///
    /// # Safety
    ///
    /// `p` must point to a readable texel; only for functions compiled with
    /// SSSE3 and SSE4.1 (every AVX2 caller is).
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn raw_sse(p: *const Self) -> std::arch::x86_64::__m128 {
        // SAFETY: the caller upholds the contract in `# Safety`.
        unsafe {
            use std::arch::x86_64::*;
            // Byte c into both bytes of the low half of lane c: b * 257.
            let spread = _mm_setr_epi8(0, 0, -1, -1, 1, 1, -1, -1, 2, 2, -1, -1, 3, 3, -1, -1);
            let t = _mm_cvtsi32_si128(p.cast::<i32>().read_unaligned());
            _mm_cvtepi32_ps(_mm_shuffle_epi8(t, spread))
        }
    }

    #[inline(always)]
    fn raw(self) -> Vec4 {
        Vec4::new(
            f32::from(u16::from(self[0]) * 257),
            f32::from(u16::from(self[1]) * 257),
            f32::from(u16::from(self[2]) * 257),
            f32::from(u16::from(self[3]) * 257),
        )
    }

    #[inline(always)]
    fn store(v: Vec4) -> Self {
        let q = (v.clamp(Vec4::ZERO, Vec4::ONE) * 255.0 + 0.5).to_array();
        [q[0] as u8, q[1] as u8, q[2] as u8, q[3] as u8]
    }

    #[inline(always)]
    fn average4(a: Self, b: Self, c: Self, d: Self) -> Self {
        std::array::from_fn(|i| {
            let s = u32::from(a[i]) + u32::from(b[i]) + u32::from(c[i]) + u32::from(d[i]);
            ((s + 2) >> 2) as u8
        })
    }
}

impl Texel for Rgba {
    const SCALE: f32 = 1.0;

    /// The texel at `p` in four f32 lanes, unscaled.
    ///
    /// # Safety
    ///
    /// `p` must point to a readable texel; only for functions compiled with
    /// SSE4.1 (every AVX2 caller is).
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn raw_sse(p: *const Self) -> std::arch::x86_64::__m128 {
        // SAFETY: the caller upholds the contract in `# Safety`.
        unsafe { std::arch::x86_64::_mm_loadu_ps(p.cast()) }
    }

    #[inline(always)]
    fn raw(self) -> Vec4 {
        self.to_vec4()
    }

    #[inline(always)]
    fn store(v: Vec4) -> Self {
        v.into()
    }

    #[inline(always)]
    fn average4(a: Self, b: Self, c: Self, d: Self) -> Self {
        ((a.to_vec4() + b.to_vec4() + c.to_vec4() + d.to_vec4()) * 0.25).into()
    }
}

/// Decoding table from 8-bit sRGB to 16-bit linear, derived from
/// [`crate::color::SRGB8_TO_LINEAR`].
pub(crate) fn srgb8_to_unorm16_table() -> [u16; 256] {
    let mut t = [0u16; 256];
    for (o, &l) in t.iter_mut().zip(crate::color::SRGB8_TO_LINEAR.iter()) {
        *o = (l * 65535.0 + 0.5) as u16;
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unorm16_round_trips_and_keeps_srgb_codes_distinct() {
        let t = srgb8_to_unorm16_table();
        for w in t.windows(2) {
            assert!(w[1] > w[0]);
        }
        for c in 0..=255u8 {
            let back = crate::color::linear_to_srgb8(f32::from(t[c as usize]) / 65535.0);
            assert_eq!(back, c);
        }
        let v = Vec4::new(0.25, 0.5, 1.0, 0.0);
        assert!((<[u16; 4]>::store(v).load() - v).abs().max_element() < 1e-5);
        assert_eq!(<[u16; 4]>::store(Vec4::splat(f32::NAN)), [0; 4]);
    }
}
