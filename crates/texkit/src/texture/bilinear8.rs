//! Bilinear with 8-bit results in fixed point, for linear 8-bit textures:
//! the path llvmpipe takes for 8-bit formats, with D3D11's minimum of 8
//! bits of subtexel precision. Each axis is placed as the lane forms place
//! it (`simd/wrap8.rs`'s `axis`: repeat and mirror reduced to a period,
//! clamp and border clamped to the coordinate limit), its fraction rounded
//! to 1/256 (ties to even), and the four texels weighted by
//! (256 - fx)(256 - fy), fx (256 - fy), (256 - fx) fy and fx fy in integers,
//! rounded once: `(sum + 2^15) >> 16`. Taps outside a border axis, and
//! every tap of a non-finite uv, read the border colour.
//!
//! Each axis's rounding moves the result by at most 255 / 512 of an 8-bit
//! step, so every result is within 1 LSB of the float filter rounded. This
//! is the scalar reference; `simd/bilinear8.rs` is its AVX2 form, with the
//! same operations, and a test holds them equal.
//!
//! Parameters: the texture's wrap modes and its border colour (as 8 bits).

use super::lookup::COORD_LIMIT;
use super::wrap::{remap, Wrap2, WrapMode};
use crate::image::Image;

/// One axis of `n` texels: the two taps (None: outside a border axis) and
/// the second's weight in 1/256.
#[inline(always)]
pub(crate) fn axis8(t: f32, n: u32, mode: WrapMode) -> (Option<u32>, Option<u32>, i32) {
    let nf = n as f32;
    let x = match mode {
        WrapMode::Repeat => (t - t.floor()) * nf - 0.5,
        WrapMode::Mirror => (t - 2.0 * (t * 0.5).floor()) * nf - 0.5,
        WrapMode::Clamp | WrapMode::Border => (t * nf).clamp(-COORD_LIMIT, COORD_LIMIT) - 0.5,
    };
    let f = x.floor();
    let i = f as i32;
    let frac = ((x - f) * 256.0).round_ties_even() as i32;
    (remap(i, n, mode), remap(i + 1, n, mode), frac)
}

/// The 8-bit bilinear lookup of `uv` on `level` (linear RGBA8).
#[inline]
pub(crate) fn bilinear8(
    level: &Image<[u8; 4]>,
    u: f32,
    v: f32,
    wrap: Wrap2,
    border: [u8; 4],
) -> [u8; 4] {
    if !(u.is_finite() && v.is_finite()) {
        return border;
    }
    let (w, h) = (level.width(), level.height());
    let (x0, x1, fx) = axis8(u, w, wrap.u);
    let (y0, y1, fy) = axis8(v, h, wrap.v);
    let t = level.texels();
    let at = |x: Option<u32>, y: Option<u32>| match (x, y) {
        (Some(x), Some(y)) => t[(y * w + x) as usize],
        _ => border,
    };
    let taps = [at(x0, y0), at(x1, y0), at(x0, y1), at(x1, y1)];
    let weights = [
        (256 - fx) * (256 - fy),
        fx * (256 - fy),
        (256 - fx) * fy,
        fx * fy,
    ];
    std::array::from_fn(|c| {
        let s: i32 = taps
            .iter()
            .zip(weights)
            .map(|(t, w)| i32::from(t[c]) * w)
            .sum();
        ((s + (1 << 15)) >> 16) as u8
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::Rgba;
    use crate::image::ColorSpace;
    use crate::texture::mipmap::MipMap;
    use crate::texture::texture2d::Texture2D;
    use crate::texture::{Filter, MipFilter};

    #[test]
    fn results_are_within_one_step_of_the_float_filter_rounded() {
        let bytes: Vec<[u8; 4]> = (0..37 * 23u32)
            .map(|i| {
                [
                    (i * 97 % 256) as u8,
                    (i * 31 % 256) as u8,
                    if i % 2 == 0 { 0 } else { 255 },
                    (i % 256) as u8,
                ]
            })
            .collect();
        let img = Image::from_vec(37, 23, bytes).unwrap();
        let mip = MipMap::from_rgba8(&img, ColorSpace::Linear, MipFilter::Box, Wrap2::default());
        let border = Rgba::new(0.25, 0.5, 1.0, 0.0);
        for mode in [
            WrapMode::Repeat,
            WrapMode::Mirror,
            WrapMode::Clamp,
            WrapMode::Border,
        ] {
            let tex = Texture2D::new(mip.clone())
                .with_filter(Filter::Bilinear)
                .with_wrap(mode)
                .with_border(border);
            let b8 = [64, 128, 255, 0];
            for k in 0..20_000 {
                let t = k as f32 * 0.618_034;
                let (u, v) = (t.fract() * 3.0 - 1.0, (t * 0.377).fract() * 3.0 - 1.0);
                let exact = tex.sample(crate::texture::TexCoord::point(u, v));
                let want =
                    [exact.r, exact.g, exact.b, exact.a].map(|x| (x * 255.0 + 0.5).floor() as i32);
                let got = bilinear8(&img, u, v, Wrap2::both(mode), b8);
                for c in 0..4 {
                    assert!(
                        (i32::from(got[c]) - want[c]).abs() <= 1,
                        "{mode} {u} {v}: {got:?} against {want:?}"
                    );
                }
            }
            // Non-finite uv: the border.
            assert_eq!(bilinear8(&img, f32::NAN, 0.5, Wrap2::both(mode), b8), b8);
        }
    }
}
