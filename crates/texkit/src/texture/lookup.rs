//! The lookup kernels: nearest, bilinear and trilinear on one pyramid,
//! monomorphized by texel format. Conventions (exact; tests rely on them):
//!
//! - nearest reads texel (floor(u W), floor(v H));
//! - bilinear blends the texels around (x, y) = (u W - 0.5, v H - 0.5);
//! - trilinear computes D (see [`super::filter::level_of_detail`]); D <= 0
//!   is bilinear on level 0, otherwise bilinear on D0 = floor(D) and
//!   D1 = D0 + 1 blended as (D1 - D) W0 + (D - D0) W1, and bilinear on the
//!   last level once D0 reaches it;
//! - NaN or infinite uv gives the border colour; NaN or infinite
//!   derivatives count as zero.
//!
//! Every texel index goes through [`remap`]. These scalar functions are the
//! definitions, and the portable path of the texture core
//! ([`super::simd`]); its lane forms compute the same results eight
//! lookups at a time and are tested against them.

use glam::{Vec2, Vec4};

use super::filter::{Footprint, LodRule};
use super::source::Source;
use super::texel::{Grid, Texel};
use super::wrap::{remap, Wrap2};

/// Texel-space coordinates are clamped to this magnitude before they are
/// turned into indices, so any finite uv maps to a valid `i32` index. It is
/// far beyond f32's integer precision (2^24), where no sub-texel position
/// is left to lose.
pub(crate) const COORD_LIMIT: f32 = 1.0e9;

/// What every kernel needs besides the coordinates.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Sampling {
    pub wrap: Wrap2,
    pub border: Vec4,
    pub lod: LodRule,
    /// `max_aniso` of the filter options, as a float.
    pub max_aniso: f32,
    /// The `convolve` footprint.
    pub footprint: Footprint,
}

#[inline(always)]
pub(crate) fn texel_space(t: f32, n: u32) -> f32 {
    (t * n as f32).clamp(-COORD_LIMIT, COORD_LIMIT)
}

/// floor for |x| <= COORD_LIMIT, without the libm call that `f32::floor`
/// becomes on x86-64 targets without SSE4.1.
#[inline(always)]
pub(crate) fn floor_i32(x: f32) -> i32 {
    let i = x as i32;
    i - i32::from(x < i as f32)
}

/// Nearest: the texel containing uv.
#[inline(always)]
pub(crate) fn nearest<G: Grid>(level: &G, uv: Vec2, s: &Sampling) -> Vec4 {
    if !uv.is_finite() {
        return s.border;
    }
    let i = floor_i32(texel_space(uv.x, level.width()));
    let j = floor_i32(texel_space(uv.y, level.height()));
    match (
        remap(i, level.width(), s.wrap.u),
        remap(j, level.height(), s.wrap.v),
    ) {
        (Some(x), Some(y)) => level.texel(x, y).load(),
        _ => s.border,
    }
}

/// Bilinear: the four texels around (u W - 0.5, v H - 0.5).
#[inline]
pub(crate) fn bilinear<G: Grid>(level: &G, uv: Vec2, s: &Sampling) -> Vec4 {
    if !uv.is_finite() {
        return s.border;
    }
    let x = texel_space(uv.x, level.width()) - 0.5;
    let y = texel_space(uv.y, level.height()) - 0.5;
    bilinear_texel(level, x, y, s)
}

/// Bilinear at texel-space (x, y) = (u W - 0.5, v H - 0.5), finite and
/// within [`COORD_LIMIT`].
#[inline(always)]
pub(crate) fn bilinear_texel<G: Grid>(level: &G, x: f32, y: f32, s: &Sampling) -> Vec4 {
    let (w, h) = (level.width(), level.height());
    let (i, j) = (floor_i32(x), floor_i32(y));
    let (fx, fy) = (x - i as f32, y - j as f32);
    let [a, b, c, d] = if i >= 0 && j >= 0 && i < w as i32 - 1 && j < h as i32 - 1 {
        // All four inside: no wrapping.
        level.quad(i as u32, j as u32).map(Texel::load)
    } else {
        let x0 = remap(i, w, s.wrap.u);
        let x1 = remap(i + 1, w, s.wrap.u);
        let y0 = remap(j, h, s.wrap.v);
        let y1 = remap(j + 1, h, s.wrap.v);
        let fetch = |x: Option<u32>, y: Option<u32>| match (x, y) {
            (Some(x), Some(y)) => level.texel(x, y).load(),
            _ => s.border,
        };
        [fetch(x0, y0), fetch(x1, y0), fetch(x0, y1), fetch(x1, y1)]
    };
    let top = a.lerp(b, fx);
    let bottom = c.lerp(d, fx);
    top.lerp(bottom, fy)
}

/// The weighted sum of bilinear lookups at evenly spaced texel-space points
/// (x0 + k sx, y0 + k sy), k = 0 .. weights.len(), each point as
/// [`bilinear_texel`] takes it (finite, within [`COORD_LIMIT`]). Four
/// points at a time: positions, fractions and weights in SIMD lanes, the
/// texels of points whose four taps are inside the level read directly.
#[inline]
pub(crate) fn bilinear_line<G: Grid>(
    level: &G,
    (x0, y0): (f32, f32),
    (sx, sy): (f32, f32),
    weights: &[f32],
    s: &Sampling,
) -> Vec4 {
    let (w, h) = (level.width() as i32, level.height() as i32);
    let lane = Vec4::new(0.0, 1.0, 2.0, 3.0);
    let mut raw = Vec4::ZERO;
    let mut slow = Vec4::ZERO;
    for (g, wt) in weights.chunks(4).enumerate() {
        let k = lane + Vec4::splat(4.0 * g as f32);
        let (xs, ys) = (Vec4::splat(x0) + k * sx, Vec4::splat(y0) + k * sy);
        let (fx, fy) = (xs.floor(), ys.floor());
        let (ax, ay) = (xs - fx, ys - fy);
        let mut pw = [0f32; 4];
        pw[..wt.len()].copy_from_slice(wt);
        let pw = Vec4::from_array(pw);
        let (bx, by) = (Vec4::ONE - ax, Vec4::ONE - ay);
        let (w00, w10) = ((bx * by * pw).to_array(), (ax * by * pw).to_array());
        let (w01, w11) = ((bx * ay * pw).to_array(), (ax * ay * pw).to_array());
        let (ix, iy) = (fx.to_array(), fy.to_array());
        for l in 0..wt.len() {
            let (i, j) = (ix[l] as i32, iy[l] as i32);
            if i >= 0 && j >= 0 && i < w - 1 && j < h - 1 {
                let q = level.quad(i as u32, j as u32);
                raw += q[0].raw() * w00[l]
                    + q[1].raw() * w10[l]
                    + q[2].raw() * w01[l]
                    + q[3].raw() * w11[l];
            } else {
                let m = (4 * g + l) as f32;
                let (x, y) = (x0 + m * sx, y0 + m * sy);
                let (x, y) = (
                    x.clamp(-COORD_LIMIT, COORD_LIMIT),
                    y.clamp(-COORD_LIMIT, COORD_LIMIT),
                );
                slow += bilinear_texel(level, x, y, s) * wt[l];
            }
        }
    }
    raw * <G::T as Texel>::SCALE + slow
}

/// Trilinear at a given level of detail `d` (in levels of the pyramid; a
/// NaN `d`, from an overflowing footprint, reads level 0).
#[inline]
pub(crate) fn trilinear_at<S: Source + ?Sized>(levels: &S, uv: Vec2, d: f32, s: &Sampling) -> Vec4 {
    // A zero footprint gives -infinity; overflowing ones (inf - inf) NaN.
    if d.is_nan() || d <= 0.0 {
        return bilinear(&levels.level(0), uv, s);
    }
    let last = levels.level_count() - 1;
    let d0 = d.floor();
    let k = d0 as usize;
    if k >= last {
        return bilinear(&levels.level(last), uv, s);
    }
    let t = d - d0;
    let w0 = bilinear(&levels.level(k), uv, s);
    if t == 0.0 {
        // No blend: the second level's weight is 0, so its read is skipped
        // (w0 (1 - 0) + w1 0 is w0, bit for bit, for finite texels).
        return w0;
    }
    let w1 = bilinear(&levels.level(k + 1), uv, s);
    w0 * (1.0 - t) + w1 * t
}

#[cfg(test)]
mod tests {
    use glam::Vec2;

    use crate::color::Rgba;
    use crate::image::Image;
    use crate::texture::{
        Filter, LodRule, MipFilter, MipMap, TexCoord, Texture2D, Wrap2, WrapMode,
    };

    /// 2 x 2 texture with red = 0, 1 (top row), 2, 3 (bottom row).
    fn two_by_two() -> Texture2D {
        let img =
            Image::from_fn(2, 2, |x, y| Rgba::new((x + 2 * y) as f32, 0.0, 0.0, 1.0)).unwrap();
        Texture2D::from_image(img).unwrap()
    }

    fn red(t: &Texture2D, u: f32, v: f32) -> f32 {
        t.sample(TexCoord::point(u, v)).r
    }

    #[test]
    fn nearest_reads_floor_of_u_w() {
        let t = two_by_two().with_filter(Filter::Nearest);
        assert_eq!(red(&t, 0.0, 0.0), 0.0);
        assert_eq!(red(&t, 0.49, 0.2), 0.0);
        assert_eq!(red(&t, 0.5, 0.2), 1.0);
        assert_eq!(red(&t, 0.7, 0.99), 3.0);
        // Repeat: u = 1.2 is texel 0 again; u = -0.2 is texel 1.
        assert_eq!(red(&t, 1.2, 0.0), 0.0);
        assert_eq!(red(&t, -0.2, 0.0), 1.0);
        let c = t.clone().with_wrap(WrapMode::Clamp);
        assert_eq!(red(&c, -3.0, 7.0), 2.0);
        let b = t
            .with_wrap(WrapMode::Border)
            .with_border(Rgba::new(9.0, 0.0, 0.0, 0.0));
        assert_eq!(red(&b, 1.01, 0.5), 9.0);
        assert_eq!(red(&b, 0.99, 0.5), 3.0);
    }

    #[test]
    fn bilinear_hand_computed_on_2x2() {
        let t = two_by_two()
            .with_filter(Filter::Bilinear)
            .with_wrap(WrapMode::Clamp);
        // Texel centres return the texels.
        assert_eq!(red(&t, 0.25, 0.25), 0.0);
        assert_eq!(red(&t, 0.75, 0.75), 3.0);
        // The middle is the mean of all four.
        assert_eq!(red(&t, 0.5, 0.5), 1.5);
        // x = 0.625 * 2 - 0.5 = 0.75, y = 0: 0.25 * 0 + 0.75 * 1.
        assert_eq!(red(&t, 0.625, 0.25), 0.75);
        // Clamp at the corner: every tap is texel 0.
        assert_eq!(red(&t, 0.0, 0.0), 0.0);
        // Repeat at the corner (0, 0): x = y = -0.5 blends texels 1, 0, 3, 2 equally.
        let r = two_by_two().with_filter(Filter::Bilinear);
        assert_eq!(red(&r, 0.0, 0.0), 1.5);
        // Mirror at u = 0: texel -1 is texel 0.
        let m = two_by_two()
            .with_filter(Filter::Bilinear)
            .with_wrap(WrapMode::Mirror);
        assert_eq!(red(&m, 0.0, 0.25), 0.0);
        // Border: half of each edge tap comes from the border colour.
        let b = two_by_two()
            .with_filter(Filter::Bilinear)
            .with_wrap(WrapMode::Border)
            .with_border(Rgba::new(10.0, 0.0, 0.0, 0.0));
        assert_eq!(red(&b, 0.0, 0.25), 5.0);
    }

    #[test]
    fn wrap_per_axis() {
        let t = two_by_two().with_filter(Filter::Nearest).with_wrap(Wrap2 {
            u: WrapMode::Repeat,
            v: WrapMode::Clamp,
        });
        assert_eq!(red(&t, 1.25, 5.0), 2.0);
        assert_eq!(red(&t, -0.25, -5.0), 1.0);
    }

    /// 4 x 4 texture, red = x + 4y.
    fn four_by_four(lod: LodRule) -> Texture2D {
        let img =
            Image::from_fn(4, 4, |x, y| Rgba::new((x + 4 * y) as f32, 0.0, 0.0, 1.0)).unwrap();
        Texture2D::new(MipMap::from_image(img, MipFilter::Box, Wrap2::default()).unwrap())
            .with_filter(crate::texture::FilterOptions::new(Filter::Trilinear).with_lod(lod))
            .with_wrap(WrapMode::Clamp)
    }

    fn lookup(t: &Texture2D, uv: Vec2, texels: f32) -> f32 {
        let d = texels / 4.0;
        t.sample(TexCoord::new(uv, Vec2::new(d, 0.0), Vec2::new(0.0, d)))
            .r
    }

    #[test]
    fn trilinear_hand_computed_on_4x4() {
        let t = four_by_four(LodRule::Axis);
        let uv = Vec2::new(0.375, 0.375); // centre of texel (1, 1) = 5
                                          // D <= 0: bilinear on level 0.
        assert_eq!(lookup(&t, uv, 0.5), 5.0);
        assert_eq!(lookup(&t, uv, 1.0), 5.0);
        // D = 1: level 1 (2 x 2 of 2.5, 4.5, 10.5, 12.5) at x = y = 0.25 in its texels:
        // rows 2.5 + 0.25 * 2 = 3.0 and 10.5 + 0.5 = 11.0, then 3 + 0.25 * 8 = 5.
        assert!((lookup(&t, uv, 2.0) - 5.0).abs() < 1e-6);
        // D = 2 and beyond: the 1 x 1 level, 7.5.
        assert_eq!(lookup(&t, uv, 4.0), 7.5);
        assert_eq!(lookup(&t, uv, 1e6), 7.5);
        // D = 1.5 halfway between level 1 (5.0) and level 2 (7.5).
        let d15 = 2f32.powf(1.5);
        assert!((lookup(&t, uv, d15) - 6.25).abs() < 1e-5);
        // Texel (0, 0) centre: level 0 gives 0, level 1 at x = y = -0.25
        // clamps to 2.5; at D = 0.5 the blend is 1.25.
        let uv0 = Vec2::new(0.125, 0.125);
        assert!((lookup(&t, uv0, 2f32.sqrt()) - 1.25).abs() < 1e-5);
    }

    #[test]
    fn trilinear_diagonal_rule_reads_a_finer_level_earlier() {
        let t = four_by_four(LodRule::Diagonal);
        let uv = Vec2::new(0.125, 0.125);
        // Axis-aligned footprint of 1 texel: |d1| = |d2| = sqrt 2, D = 0.5.
        assert!((lookup(&t, uv, 1.0) - 1.25).abs() < 1e-5);
    }

    #[test]
    fn non_finite_input_is_defined() {
        let border = Rgba::new(0.0, 0.0, 0.0, 0.0);
        for f in Filter::ALL {
            let t = four_by_four(LodRule::Axis).with_filter(f);
            for uv in [
                Vec2::new(f32::NAN, 0.5),
                Vec2::new(0.5, f32::INFINITY),
                Vec2::NEG_INFINITY,
            ] {
                assert_eq!(t.sample(TexCoord::point(uv.x, uv.y)), border);
            }
            // Non-finite derivatives count as zero: level 0.
            let c = TexCoord::new(
                Vec2::new(0.375, 0.375),
                Vec2::splat(f32::NAN),
                Vec2::splat(f32::INFINITY),
            );
            assert_eq!(t.sample(c).r, 5.0);
            // Derivatives whose diagonals overflow to inf - inf = NaN: the last level.
            let c = TexCoord::new(
                Vec2::new(0.375, 0.375),
                Vec2::splat(3e38),
                Vec2::new(3e38, -3e38),
            );
            let diag = t
                .clone()
                .with_filter(crate::texture::FilterOptions::new(f).with_lod(LodRule::Diagonal));
            assert!(diag.sample(c).r.is_finite());
            // Huge finite coordinates give some texel, not a panic.
            let c = t.sample(TexCoord::new(
                Vec2::splat(3e38),
                Vec2::splat(3e38),
                Vec2::ZERO,
            ));
            assert!(c.r.is_finite());
        }
    }

    #[test]
    fn sample_many_matches_single_lookups_and_checks_lengths() {
        let t = four_by_four(LodRule::Axis);
        let coords: Vec<TexCoord> = (0..10_000)
            .map(|i| {
                let f = i as f32 * 0.618_034;
                TexCoord::new(
                    Vec2::new(f.fract() * 3.0 - 1.0, (f * 1.7).fract()),
                    Vec2::new((i % 17) as f32 / 8.0, 0.0),
                    Vec2::new(0.0, (i % 5) as f32 / 8.0),
                )
            })
            .collect();
        let mut out = vec![Rgba::default(); coords.len()];
        t.sample_many(&coords, &mut out).unwrap();
        for (c, o) in coords.iter().zip(&out) {
            assert_eq!(t.sample(*c), *o);
        }
        assert!(t.sample_many(&coords, &mut out[1..]).is_err());
    }
}
