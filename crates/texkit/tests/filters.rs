//! The anti-aliasing filters (aniso, ewa, sat, convolve) against
//! independent computations: constants, the attenuation of a single
//! frequency, brute-force box means, convergence to the direct convolution,
//! and the summed-area table's precision on an 8192 x 8192 texture.

use texkit::glam::{DVec4, Vec2};
use texkit::texture::SummedAreaTable;
use texkit::{Filter, FilterOptions, Image, Rgba, TexCoord, Texture2D, Wrap2, WrapMode};

const FILTERS: [Filter; 4] = [Filter::Aniso, Filter::Ewa, Filter::Sat, Filter::Convolve];

fn with(img: Image<Rgba>, f: impl Into<FilterOptions>) -> Texture2D {
    Texture2D::from_image(img).unwrap().with_filter(f)
}

/// Footprints of every shape: isotropic, long, rotated, sheared, huge.
fn footprints() -> Vec<(Vec2, Vec2)> {
    let mut v = vec![
        (Vec2::ZERO, Vec2::ZERO),
        (Vec2::new(0.01, 0.0), Vec2::new(0.0, 0.01)),
        (Vec2::new(0.2, 0.0), Vec2::new(0.0, 0.0125)),
        (Vec2::new(0.3, 0.3), Vec2::new(-0.01, 0.01)),
        (Vec2::new(0.05, 0.02), Vec2::new(0.05, 0.021)),
        (Vec2::new(40.0, 3.0), Vec2::new(-2.0, 70.0)),
    ];
    for k in 0..8 {
        let r = Vec2::from_angle(k as f32 * 0.7);
        v.push((r * 0.002 * (k + 1) as f32, r.perp() * 0.03));
    }
    v
}

#[test]
fn a_constant_texture_gives_the_constant() {
    let c = Rgba::new(0.25, 0.5, 0.75, 1.0);
    let img = Image::from_fn(37, 20, |_, _| c).unwrap();
    for f in FILTERS {
        for wrap in [WrapMode::Repeat, WrapMode::Clamp, WrapMode::Mirror] {
            let t = with(img.clone(), f).with_wrap(wrap);
            for (dx, dy) in footprints() {
                for uv in [
                    Vec2::new(0.3, 0.6),
                    Vec2::new(-3.2, 7.9),
                    Vec2::new(0.0, 1.0),
                ] {
                    let got = t.sample(TexCoord::new(uv, dx, dy)).to_vec4();
                    assert!(
                        (got - c.to_vec4()).abs().max_element() < 1e-5,
                        "{f} {wrap} at {uv} {dx} {dy}: {got}"
                    );
                }
            }
        }
    }
}

/// Texels cos(2 pi k (i + 1/2) / n) in every channel, along x.
fn cosine(n: u32, k: u32) -> Image<Rgba> {
    Image::from_fn(n, 4, |x, _| {
        let v = (std::f64::consts::TAU * f64::from(k) * (f64::from(x) + 0.5) / f64::from(n)).cos();
        Rgba::new(v as f32, v as f32, v as f32, 1.0)
    })
    .unwrap()
}

/// The mean, over [c - l/2, c + l/2] (texel units), of the piecewise
/// linear interpolation of the texel centres of `cosine(n, k)`, integrated
/// numerically in f64 (independently of texkit).
fn tent_box_mean(n: u32, k: u32, c: f64, l: f64) -> f64 {
    let texel = |i: i64| {
        let i = i.rem_euclid(i64::from(n));
        (std::f64::consts::TAU * f64::from(k) * (i as f64 + 0.5) / f64::from(n)).cos()
    };
    let steps = 20_000;
    (0..steps)
        .map(|s| {
            let x = c - l / 2.0 + l * (s as f64 + 0.5) / steps as f64 - 0.5;
            let i = x.floor();
            let f = x - i;
            texel(i as i64) * (1.0 - f) + texel(i as i64 + 1) * f
        })
        .sum::<f64>()
        / steps as f64
}

#[test]
fn a_single_frequency_is_attenuated_as_the_kernel_predicts() {
    let (n, k) = (256, 4);
    let img = cosine(n, k);
    // Box widths in texels along x, the footprint one texel tall.
    for l in [1.0f64, 9.0, 31.0, 63.0] {
        let c = 100.5; // a texel centre
        let coord = TexCoord::new(
            Vec2::new((c / f64::from(n)) as f32, 0.5),
            Vec2::new((l / f64::from(n)) as f32, 0.0),
            Vec2::new(0.0, 0.25),
        );
        let phase = (std::f64::consts::TAU * f64::from(k) * c / f64::from(n)).cos();
        // sat: a box over constant texels; the box covers l whole texels,
        // so the mean is the Dirichlet kernel sin(pi f l) / (l sin(pi f)).
        let f = f64::from(k) / f64::from(n);
        let pi = std::f64::consts::PI;
        let dirichlet = (pi * f * l).sin() / (l * (pi * f).sin()) * phase;
        let sat = with(img.clone(), Filter::Sat).sample(coord).r;
        assert!(
            (f64::from(sat) - dirichlet).abs() < 1e-5,
            "sat l {l}: {sat} vs {dirichlet}"
        );
        // convolve: a box over the bilinear reconstruction.
        let want = tent_box_mean(n, k, c, l);
        let conv = with(img.clone(), Filter::Convolve).sample(coord).r;
        assert!(
            (f64::from(conv) - want).abs() < 2e-3,
            "convolve l {l}: {conv} vs {want}"
        );
    }
    // ewa and aniso: a wider footprint never passes more of the frequency,
    // and one several periods wide passes almost none.
    for f in [Filter::Aniso, Filter::Ewa] {
        let t = with(img.clone(), f);
        let mut last = f32::INFINITY;
        for l in [1.0f32, 8.0, 32.0, 64.0, 256.0] {
            let a = t
                .sample(TexCoord::new(
                    Vec2::new(0.5 / n as f32, 0.5),
                    Vec2::new(l / n as f32, 0.0),
                    Vec2::new(0.0, 0.25),
                ))
                .r
                .abs();
            assert!(
                a <= last + 1e-3,
                "{f}: amplitude {a} at width {l} after {last}"
            );
            last = a;
        }
        assert!(
            last < 0.05,
            "{f} passes {last} of a frequency 4 periods inside its footprint"
        );
    }
}

/// A 64 x 64 texture of hashed noise.
fn noise(w: u32, h: u32) -> Image<Rgba> {
    Image::from_fn(w, h, |x, y| {
        let k =
            (x.wrapping_mul(73_856_093) ^ y.wrapping_mul(19_349_663)).wrapping_mul(2_654_435_761);
        let f = |s: u32| ((k >> s) & 0xff) as f32 / 255.0;
        Rgba::new(f(0), f(8), f(16), 1.0)
    })
    .unwrap()
}

#[test]
fn ewa_and_aniso_converge_to_the_direct_convolution() {
    let img = noise(64, 64);
    let conv = with(img.clone(), Filter::Convolve);
    for f in [Filter::Aniso, Filter::Ewa] {
        let t = with(img.clone(), f);
        let mut errors = Vec::new();
        for texels in [4.0f32, 16.0, 64.0] {
            let mut err = 0.0f64;
            for i in 0..100 {
                let uv = Vec2::new((i as f32 * 0.618).fract(), (i as f32 * 0.377).fract());
                let r = Vec2::from_angle(i as f32);
                let (dx, dy) = (r * texels / 64.0, r.perp() * texels / 256.0);
                let c = TexCoord::new(uv, dx, dy);
                let d = (t.sample(c).to_vec4() - conv.sample(c).to_vec4()).truncate();
                err += f64::from(d.length_squared()) / 3.0;
            }
            errors.push((err / 100.0).sqrt());
        }
        // The pyramid's levels make the error of middling footprints
        // uneven; large ones must end close.
        assert!(
            errors[2] < errors[0] && errors[2] < errors[1] && errors[2] < 0.01,
            "{f}: RMS difference from convolve by footprint {errors:?}"
        );
    }
}

#[test]
fn sat_box_means_equal_brute_force_means() {
    let img = noise(29, 17);
    let t = with(img.clone(), Filter::Sat).with_wrap(Wrap2 {
        u: WrapMode::Repeat,
        v: WrapMode::Clamp,
    });
    for (uv, half) in [
        (Vec2::new(0.5, 0.5), Vec2::new(3.0, 2.0)),
        (Vec2::new(0.02, 0.9), Vec2::new(6.5, 1.25)),
        (Vec2::new(-1.7, 0.1), Vec2::new(40.0, 9.0)),
    ] {
        let size = Vec2::new(29.0, 17.0);
        let c = TexCoord::new(
            uv,
            Vec2::new(2.0 * half.x / size.x, 0.0),
            Vec2::new(0.0, 2.0 * half.y / size.y),
        );
        let got = t.sample(c).to_vec4().as_dvec4();
        // Brute force: integrate each texel's overlap with the box.
        let (x0, x1) = (
            f64::from(uv.x * size.x - half.x),
            f64::from(uv.x * size.x + half.x),
        );
        let (y0, y1) = (
            f64::from(uv.y * size.y - half.y),
            f64::from(uv.y * size.y + half.y),
        );
        let mut sum = DVec4::ZERO;
        for j in y0.floor() as i64..y1.ceil() as i64 {
            let oy = (((j + 1) as f64).min(y1) - (j as f64).max(y0)).max(0.0);
            for i in x0.floor() as i64..x1.ceil() as i64 {
                let ox = (((i + 1) as f64).min(x1) - (i as f64).max(x0)).max(0.0);
                let texel = img.get(i.rem_euclid(29) as u32, j.clamp(0, 16) as u32);
                sum += texel.to_vec4().as_dvec4() * ox * oy;
            }
        }
        let want = sum / ((x1 - x0) * (y1 - y0));
        assert!(
            (got - want).abs().max_element() < 1e-5,
            "{uv}: {got} vs {want}"
        );
    }
}

#[test]
fn sat_is_accurate_to_1e6_on_an_8192_texture() {
    let n = 8192u32;
    // Values in [0, 1] with structure at every scale.
    let value = |x: u32, y: u32| {
        let k =
            (x.wrapping_mul(2_654_435_761) ^ y.wrapping_mul(40_503)).wrapping_mul(2_246_822_519);
        (k >> 8) as f32 / (1 << 24) as f32
    };
    let img = Image::from_fn(n, n, |x, y| {
        let v = value(x, y);
        Rgba::new(v, 1.0 - v, 0.5 * v, 1.0)
    })
    .unwrap();
    let sat = SummedAreaTable::new(&img).unwrap();
    // Small boxes far from the origin, where the sums are largest, and
    // one large box.
    for &(x0, y0, w, h) in &[
        (8190u32, 8190u32, 2u32, 2u32),
        (8000, 8100, 1, 1),
        (5000, 7000, 17, 3),
        (4096, 4096, 4096, 4096),
    ] {
        let mut sum = 0f64;
        for y in y0..y0 + h {
            for x in x0..x0 + w {
                sum += f64::from(value(x, y));
            }
        }
        let want = sum / f64::from(w * h);
        let got = sat.box_mean(
            f64::from(x0),
            f64::from(y0),
            f64::from(x0 + w),
            f64::from(y0 + h),
            Wrap2::default(),
            Rgba::TRANSPARENT,
        );
        assert!(
            (f64::from(got.r) - want).abs() < 1e-6,
            "box at {x0}, {y0}: {} vs {want}",
            got.r
        );
    }
}

#[test]
fn filters_without_derivatives_stay_smooth_under_magnification() {
    // A 2-texel ramp magnified: bilinear-like results, no steps.
    let img = Image::from_fn(2, 1, |x, _| Rgba::new(x as f32, 0.0, 0.0, 1.0)).unwrap();
    for f in FILTERS {
        let t = with(img.clone(), f).with_wrap(WrapMode::Clamp);
        let mut last = -1.0;
        for i in 0..=20 {
            let u = 0.25 + 0.5 * i as f32 / 20.0;
            let r = t
                .sample(TexCoord::new(
                    Vec2::new(u, 0.5),
                    Vec2::new(1e-4, 0.0),
                    Vec2::new(0.0, 1e-4),
                ))
                .r;
            assert!(r >= last - 1e-6, "{f} at u {u}: {r} after {last}");
            last = r;
        }
        assert!(
            last > 0.9,
            "{f} reaches {last} at the second texel's centre"
        );
    }
}

/// 8-bit results are the float filter's rounded in the texture's own
/// encoding: sRGB colour for an sRGB texture, linear otherwise, alpha
/// linear, every value exact (0 LSB), for every filter with a lane form;
/// bilinear on a linear 8-bit texture runs in fixed point, within 1 LSB.
#[test]
fn eight_bit_results_are_the_float_results_rounded_in_the_texture_encoding() {
    use texkit::texture::MipFilter;
    use texkit::ColorSpace;
    let bytes: Vec<[u8; 4]> = (0..64 * 48)
        .map(|i: u32| {
            [
                (i * 7 % 256) as u8,
                (i * 13 % 256) as u8,
                (i % 251) as u8,
                (i * 3 % 256) as u8,
            ]
        })
        .collect();
    let img = Image::from_vec(64, 48, bytes).unwrap();
    let n = 9000;
    let uv: Vec<f32> = (0..2 * n)
        .map(|i| ((i as f32) * 0.618_034).fract() * 1.6 - 0.3)
        .collect();
    let d: Vec<f32> = (0..2 * n).map(|i| 0.01 * ((i % 9) as f32 + 1.0)).collect();
    for space in [ColorSpace::Srgb, ColorSpace::Linear] {
        let mip = texkit::MipMap::from_rgba8(&img, space, MipFilter::Box, Wrap2::default());
        assert_eq!(mip.encoding(), space);
        for filter in [
            Filter::Nearest,
            Filter::Bilinear,
            Filter::Trilinear,
            Filter::Aniso,
            Filter::Ewa,
        ] {
            let tex = Texture2D::new(mip.clone())
                .with_filter(filter)
                .with_wrap(WrapMode::Repeat);
            let dy: Vec<f32> = d.iter().rev().copied().collect();
            let mut float = vec![Rgba::default(); n];
            tex.sample_arrays(&uv, Some(&d), Some(&dy), &mut float)
                .unwrap();
            let mut eight = vec![[0u8; 4]; n];
            tex.sample_arrays_u8(&uv, Some(&d), Some(&dy), &mut eight)
                .unwrap();
            let colour = |v: f32| match space {
                ColorSpace::Srgb => texkit::color::linear_to_srgb8(v),
                _ => texkit::color::unorm8(v),
            };
            for (f, e) in float.iter().zip(&eight) {
                let want = [
                    colour(f.r),
                    colour(f.g),
                    colour(f.b),
                    texkit::color::unorm8(f.a),
                ];
                if space == ColorSpace::Linear && filter == Filter::Bilinear {
                    for c in 0..4 {
                        assert!(e[c].abs_diff(want[c]) <= 1, "{filter}: {e:?} {want:?}");
                    }
                } else {
                    assert_eq!(*e, want, "{space:?} {filter}");
                }
            }
        }
    }
    // A float texture's results are linear; bad lengths name the array.
    let tex = with(
        Image::new(4, 4, Rgba::new(0.5, 0.25, 1.0, 1.0)).unwrap(),
        Filter::Bilinear,
    );
    let mut out = [[0u8; 4]; 2];
    tex.sample_arrays_u8(&[0.5, 0.5, 0.1, 0.9], None, None, &mut out)
        .unwrap();
    assert_eq!(out, [[128, 64, 255, 255]; 2]);
    let e = tex
        .sample_arrays_u8(&[0.5], None, None, &mut out)
        .unwrap_err()
        .to_string();
    assert!(e.contains("uv"), "{e}");
}
