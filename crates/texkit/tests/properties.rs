//! Property tests of the lookup conventions over arbitrary inputs.

use proptest::prelude::*;
use texkit::glam::Vec2;
use texkit::texture::texel_centre;
use texkit::{
    Filter, FilterOptions, Image, LodRule, MipFilter, MipMap, Rgba, TexCoord, Texture2D, Wrap2,
    WrapMode,
};

fn texture(w: u32, h: u32, seed: u32) -> Image<Rgba> {
    Image::from_fn(w, h, |x, y| {
        let k = (x.wrapping_mul(73_856_093) ^ y.wrapping_mul(19_349_663) ^ seed)
            .wrapping_mul(2_654_435_761);
        let f = |s: u32| ((k >> s) & 0xff) as f32 / 255.0;
        Rgba::new(f(0), f(8), f(16), f(24))
    })
    .unwrap()
}

fn any_f32() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => -4.0f32..4.0,
        1 => any::<f32>(),
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => Just(f32::NEG_INFINITY),
        1 => Just(0.0f32),
    ]
}

fn any_wrap() -> impl Strategy<Value = WrapMode> {
    prop::sample::select(WrapMode::ALL.to_vec())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn bilinear_at_texel_centres_returns_the_texel(
        w in 1u32..9, h in 1u32..9, seed in any::<u32>(), wrap in any_wrap(),
        i in 0u32..8, j in 0u32..8,
    ) {
        let (i, j) = (i % w, j % h);
        let img = texture(w, h, seed);
        let tex = Texture2D::from_image(img.clone()).unwrap().with_filter(Filter::Bilinear).with_wrap(wrap);
        let uv = texel_centre(i, j, w, h);
        prop_assert_eq!(tex.sample(TexCoord::point(uv.x, uv.y)), img.get(i, j));
    }

    #[test]
    fn srgb8_bilinear_at_texel_centres_returns_the_decoded_texel(
        code in any::<u8>(), alpha in any::<u8>()
    ) {
        let img = Image::from_vec(3, 1, vec![[0, 0, 0, 0], [code, code, code, alpha], [255; 4]]).unwrap();
        let mip = MipMap::from_rgba8(&img, texkit::ColorSpace::Srgb, MipFilter::Box, Wrap2::default());
        let tex = Texture2D::new(mip).with_filter(Filter::Bilinear);
        let c = tex.sample(TexCoord::point(0.5, 0.5));
        prop_assert!((c.r - texkit::color::SRGB8_TO_LINEAR[code as usize]).abs() < 1e-5);
        prop_assert!((c.a - f32::from(alpha) / 255.0).abs() < 1e-5);
    }

    #[test]
    fn trilinear_lies_between_its_two_levels(
        seed in any::<u32>(), u in -2.0f32..2.0, v in -2.0f32..2.0,
        d in 0.01f32..9.0, angle in 0.0f32..6.3,
    ) {
        let tex = Texture2D::from_image(texture(64, 32, seed)).unwrap()
            .with_filter(FilterOptions::new(Filter::Trilinear).with_lod(LodRule::Axis));
        // A round footprint of 2^d texels, so D = d under the axis rule.
        let r = 2f32.powf(d);
        let dx = Vec2::new(angle.cos() * r / 64.0, angle.sin() * r / 32.0);
        let dy = Vec2::new(-angle.sin() * r / 64.0, angle.cos() * r / 32.0);
        let c = tex.sample(TexCoord::new(Vec2::new(u, v), dx, dy)).to_vec4();
        let level = |k: usize| {
            let l = MipMap::from_image(tex.mipmap().level(k), MipFilter::Box, Wrap2::default()).unwrap();
            Texture2D::new(l).with_filter(Filter::Bilinear).sample(TexCoord::point(u, v)).to_vec4()
        };
        let k = (d.floor() as usize).min(tex.mipmap().level_count() - 1);
        let (a, b) = (level(k), level((k + 1).min(tex.mipmap().level_count() - 1)));
        let (lo, hi) = (a.min(b) - 1e-5, a.max(b) + 1e-5);
        prop_assert!(c.cmpge(lo).all() && c.cmple(hi).all(), "{c:?} not in [{a:?}, {b:?}]");
    }

    #[test]
    fn no_lookup_panics_or_leaves_the_texel_range(
        u in any_f32(), v in any_f32(), dxu in any_f32(), dxv in any_f32(),
        dyu in any_f32(), dyv in any_f32(), wu in any_wrap(), wv in any_wrap(),
        w in 1u32..6, h in 1u32..6, seed in any::<u32>(),
    ) {
        let border = Rgba::new(0.5, 0.5, 0.5, 0.5);
        let tex = Texture2D::from_image(texture(w, h, seed)).unwrap()
            .with_wrap(Wrap2 { u: wu, v: wv })
            .with_border(border);
        let c = TexCoord::new(Vec2::new(u, v), Vec2::new(dxu, dxv), Vec2::new(dyu, dyv));
        for (f, lod) in Filter::ALL.into_iter().flat_map(|f| LodRule::ALL.map(|l| (f, l))) {
            let s = tex.clone().with_filter(FilterOptions::new(f).with_lod(lod)).sample(c);
            for x in s.to_array() {
                prop_assert!(x.is_finite() && (-1e-6..=1.0 + 1e-6).contains(&x), "{f} {lod}: {s:?}");
            }
            if !(u.is_finite() && v.is_finite()) {
                prop_assert_eq!(s, border);
            }
        }
    }
}
