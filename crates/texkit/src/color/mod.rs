//! Colour: linear-light RGBA and the sRGB transfer functions (IEC 61966-2-1).
//!
//! All filtering in texkit happens in linear light. 8-bit sRGB texels are
//! decoded through [`SRGB8_TO_LINEAR`], a 256-entry table, before any
//! filtering; results are encoded back only when written to 8-bit files.

mod encode8;

use glam::Vec4;

pub use encode8::encode_rgba8;

/// A linear-light colour with straight (not premultiplied) alpha.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Rgba {
    /// Red.
    pub r: f32,
    /// Green.
    pub g: f32,
    /// Blue.
    pub b: f32,
    /// Alpha (coverage); 1 is opaque.
    pub a: f32,
}

impl Rgba {
    /// Transparent black, the default border colour.
    pub const TRANSPARENT: Rgba = Rgba::new(0.0, 0.0, 0.0, 0.0);
    /// Opaque black.
    pub const BLACK: Rgba = Rgba::new(0.0, 0.0, 0.0, 1.0);
    /// Opaque white.
    pub const WHITE: Rgba = Rgba::new(1.0, 1.0, 1.0, 1.0);

    /// A colour from its four channels.
    #[inline]
    #[must_use]
    pub const fn new(r: f32, g: f32, b: f32, a: f32) -> Self {
        Rgba { r, g, b, a }
    }

    /// The channels as an array `[r, g, b, a]`.
    #[inline]
    #[must_use]
    pub const fn to_array(self) -> [f32; 4] {
        [self.r, self.g, self.b, self.a]
    }

    /// The colour as a SIMD vector (x = r, ..., w = a).
    #[inline]
    #[must_use]
    pub fn to_vec4(self) -> Vec4 {
        Vec4::from_array(self.to_array())
    }
}

impl From<[f32; 4]> for Rgba {
    #[inline]
    fn from(c: [f32; 4]) -> Self {
        Rgba::new(c[0], c[1], c[2], c[3])
    }
}

impl From<Rgba> for [f32; 4] {
    #[inline]
    fn from(c: Rgba) -> Self {
        c.to_array()
    }
}

impl From<Vec4> for Rgba {
    #[inline]
    fn from(v: Vec4) -> Self {
        Rgba::new(v.x, v.y, v.z, v.w)
    }
}

/// sRGB-encoded value in [0, 1] to linear light (the exact piecewise curve).
#[inline]
#[must_use]
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear light in [0, 1] to the sRGB encoding (the exact piecewise curve).
#[inline]
#[must_use]
pub fn linear_to_srgb(l: f32) -> f32 {
    if l <= 0.003_130_8 {
        l * 12.92
    } else {
        1.055 * l.powf(1.0 / 2.4) - 0.055
    }
}

/// Linear light to the nearest 8-bit sRGB code; values outside [0, 1] are
/// clamped and NaN gives 0.
///
/// Exact and fast: the code is the number of decision thresholds (the
/// linear values of the midpoints between neighbouring codes, computed in
/// f64) at or below `l`, so no `powf` is evaluated. The float's top bits
/// (exponent and 8 mantissa bits) pick a bucket so fine that it holds at
/// most one threshold; the bucket's first code plus one comparison with
/// that threshold is the answer (a binary search over the thresholds was a
/// fifth of a W1 render's process time).
#[inline]
#[must_use]
pub fn linear_to_srgb8(l: f32) -> u8 {
    let e = srgb8_encoder();
    // Below the first threshold, and NaN: 0.
    if l.is_nan() || l < e.thresholds[0] {
        return 0;
    }
    if l >= e.thresholds[254] {
        return 255;
    }
    let c = e.bucket[((l.to_bits() - BUCKET_BASE) >> BUCKET_SHIFT) as usize];
    c + u8::from(l >= e.thresholds[c as usize])
}

/// Bits of the smallest bucket's first value, 2^-13, below the first
/// threshold (1.5e-4).
const BUCKET_BASE: u32 = 0x3900_0000;
/// Buckets keep the exponent and 8 mantissa bits.
const BUCKET_SHIFT: u32 = 15;
/// Buckets from 2^-13 up to 1.0.
const BUCKETS: usize = ((0x3f80_0000 - BUCKET_BASE) >> BUCKET_SHIFT) as usize;

/// The encoder's tables: `thresholds[k]` is the linear value of sRGB code
/// k + 1/2 (k = 0..255), as f32; `bucket[b]` the code of the first value
/// of bucket b.
struct Srgb8Encoder {
    thresholds: [f32; 255],
    /// Three bytes more than the buckets: the AVX2 form gathers 32 bits at
    /// a bucket's byte.
    bucket: [u8; BUCKETS + 3],
}

fn srgb8_encoder() -> &'static Srgb8Encoder {
    static E: std::sync::OnceLock<Srgb8Encoder> = std::sync::OnceLock::new();
    E.get_or_init(|| {
        let thresholds: [f32; 255] = std::array::from_fn(|k| {
            let c = (k as f64 + 0.5) / 255.0;
            let l = if c <= 0.04045 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            };
            l as f32
        });
        let code = |l: f32| thresholds.partition_point(|&x| x <= l) as u8;
        let bucket = std::array::from_fn(|b| {
            if b >= BUCKETS {
                return 255;
            }
            let first = f32::from_bits(BUCKET_BASE + ((b as u32) << BUCKET_SHIFT));
            let last = f32::from_bits(BUCKET_BASE + (((b as u32 + 1) << BUCKET_SHIFT) - 1));
            debug_assert!(code(last) - code(first) <= 1, "one threshold a bucket");
            code(first)
        });
        Srgb8Encoder { thresholds, bucket }
    })
}

/// Linear value to the nearest 8-bit code without a transfer curve (data
/// textures: heights, normals); clamped to [0, 1], NaN gives 0.
#[inline]
#[must_use]
pub fn unorm8(l: f32) -> u8 {
    let l = if l.is_nan() { 0.0 } else { l.clamp(0.0, 1.0) };
    (l * 255.0 + 0.5) as u8
}

/// Decoding table for 8-bit sRGB: `SRGB8_TO_LINEAR[c] == srgb_to_linear(c / 255)`,
/// each entry the f32 nearest to the value computed in f64. Generated by:
///
/// ```text
/// python3 -c "import struct
/// f32 = lambda x: struct.unpack('f', struct.pack('f', x))[0]
/// dec = lambda c: c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4
/// short = lambda x: next(repr(float('%.*e' % (p, x))) for p in range(12)
///                        if f32(float('%.*e' % (p, x))) == x)
/// print(', '.join(short(f32(dec(i / 255))) for i in range(256)))"
/// ```
///
/// The unit test `lut_matches_exact_decode` regenerates it from
/// [`srgb_to_linear`] in f64 and compares every entry.
pub const SRGB8_TO_LINEAR: [f32; 256] = [
    0.0,
    0.000303527,
    0.000607054,
    0.000910581,
    0.001214108,
    0.001517635,
    0.001821162,
    0.0021246888,
    0.002428216,
    0.0027317428,
    0.00303527,
    0.0033465358,
    0.0036765074,
    0.004024717,
    0.004391442,
    0.0047769533,
    0.0051815165,
    0.0056053917,
    0.006048833,
    0.0065120906,
    0.00699541,
    0.007499032,
    0.008023193,
    0.008568126,
    0.009134059,
    0.009721218,
    0.010329823,
    0.010960094,
    0.011612245,
    0.012286488,
    0.0129830325,
    0.013702083,
    0.014443844,
    0.015208514,
    0.015996294,
    0.016807375,
    0.017641954,
    0.01850022,
    0.019382361,
    0.020288562,
    0.02121901,
    0.022173885,
    0.023153367,
    0.024157632,
    0.02518686,
    0.026241222,
    0.027320892,
    0.02842604,
    0.029556835,
    0.030713445,
    0.031896032,
    0.033104766,
    0.034339808,
    0.035601314,
    0.03688945,
    0.038204372,
    0.039546236,
    0.0409152,
    0.04231141,
    0.04373503,
    0.045186203,
    0.046665087,
    0.048171826,
    0.049706567,
    0.051269457,
    0.052860647,
    0.054480277,
    0.05612849,
    0.05780543,
    0.059511237,
    0.061246052,
    0.063010015,
    0.064803265,
    0.06662594,
    0.06847817,
    0.070360094,
    0.07227185,
    0.07421357,
    0.07618538,
    0.07818742,
    0.08021982,
    0.08228271,
    0.08437621,
    0.08650046,
    0.08865558,
    0.09084171,
    0.093058966,
    0.09530747,
    0.09758735,
    0.099898726,
    0.10224173,
    0.104616486,
    0.107023105,
    0.10946171,
    0.11193243,
    0.114435375,
    0.116970666,
    0.11953843,
    0.122138776,
    0.12477182,
    0.12743768,
    0.13013647,
    0.13286832,
    0.13563333,
    0.13843161,
    0.14126329,
    0.14412847,
    0.14702727,
    0.14995979,
    0.15292615,
    0.15592647,
    0.15896083,
    0.16202937,
    0.1651322,
    0.1682694,
    0.17144111,
    0.1746474,
    0.17788842,
    0.18116425,
    0.18447499,
    0.18782078,
    0.19120169,
    0.19461784,
    0.19806932,
    0.20155625,
    0.20507874,
    0.20863687,
    0.21223076,
    0.2158605,
    0.2195262,
    0.22322796,
    0.22696587,
    0.23074006,
    0.23455058,
    0.23839757,
    0.24228112,
    0.24620132,
    0.25015828,
    0.2541521,
    0.25818285,
    0.26225066,
    0.2663556,
    0.2704978,
    0.2746773,
    0.27889428,
    0.28314874,
    0.28744084,
    0.29177064,
    0.29613826,
    0.30054379,
    0.3049873,
    0.30946892,
    0.31398872,
    0.31854677,
    0.3231432,
    0.3277781,
    0.33245152,
    0.33716363,
    0.34191442,
    0.34670407,
    0.3515326,
    0.35640013,
    0.3613068,
    0.3662526,
    0.3712377,
    0.37626213,
    0.38132602,
    0.38642943,
    0.39157248,
    0.39675522,
    0.40197778,
    0.4072402,
    0.4125426,
    0.41788507,
    0.42326766,
    0.4286905,
    0.43415365,
    0.43965718,
    0.4452012,
    0.4507858,
    0.45641103,
    0.462077,
    0.4677838,
    0.47353148,
    0.47932017,
    0.48514995,
    0.49102086,
    0.49693298,
    0.5028865,
    0.50888133,
    0.5149177,
    0.52099556,
    0.5271151,
    0.5332764,
    0.5394795,
    0.54572445,
    0.55201143,
    0.5583404,
    0.5647115,
    0.57112485,
    0.57758045,
    0.58407843,
    0.59061885,
    0.59720176,
    0.60382736,
    0.61049557,
    0.6172066,
    0.6239604,
    0.63075715,
    0.63759685,
    0.6444797,
    0.65140563,
    0.65837485,
    0.6653873,
    0.67244315,
    0.6795425,
    0.6866853,
    0.69387174,
    0.7011019,
    0.70837575,
    0.7156935,
    0.7230551,
    0.73046076,
    0.7379104,
    0.7454042,
    0.7529422,
    0.7605245,
    0.76815116,
    0.7758222,
    0.7835378,
    0.7912979,
    0.7991027,
    0.80695224,
    0.8148466,
    0.82278574,
    0.8307699,
    0.838799,
    0.8468732,
    0.8549926,
    0.8631572,
    0.8713671,
    0.8796224,
    0.8879231,
    0.8962694,
    0.9046612,
    0.91309863,
    0.92158186,
    0.9301109,
    0.9386857,
    0.9473065,
    0.9559733,
    0.9646863,
    0.9734453,
    0.9822506,
    0.9911021,
    1.0,
];

#[cfg(test)]
mod tests {
    use super::*;

    fn decode_f64(c: f64) -> f64 {
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    }

    #[test]
    fn lut_matches_exact_decode() {
        for (i, &v) in SRGB8_TO_LINEAR.iter().enumerate() {
            let exact = decode_f64(i as f64 / 255.0) as f32;
            assert_eq!(v, exact, "entry {i}");
        }
    }

    #[test]
    fn all_256_codes_round_trip() {
        for c in 0..=255u8 {
            assert_eq!(linear_to_srgb8(SRGB8_TO_LINEAR[c as usize]), c);
            let f = f32::from(c) / 255.0;
            assert!((linear_to_srgb(srgb_to_linear(f)) - f).abs() < 1e-6);
        }
    }

    #[test]
    fn transfer_functions_are_continuous_and_monotone() {
        let mut prev = -1.0;
        for i in 0..=10_000 {
            let x = i as f32 / 10_000.0;
            let y = srgb_to_linear(x);
            assert!(y >= prev);
            prev = y;
        }
        // The two pieces meet at the threshold within f32 precision.
        let t = 0.04045f32;
        assert!((t / 12.92 - ((t + 0.055) / 1.055).powf(2.4)).abs() < 1e-7);
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-7);
    }

    #[test]
    fn encoding_rounds_to_the_nearest_code() {
        // Against the curve in f64 on a dense sweep of [0, 1].
        for i in 0..=100_000 {
            let l = i as f32 / 100_000.0;
            let exact = {
                let l = f64::from(l);
                let s = if l <= 0.003_130_8 {
                    l * 12.92
                } else {
                    1.055 * l.powf(1.0 / 2.4) - 0.055
                };
                s * 255.0
            };
            let code = f64::from(linear_to_srgb8(l));
            assert!((code - exact).abs() <= 0.5 + 1e-6, "{l}: {code} vs {exact}");
        }
    }

    /// The bucketed encoder equals counting the thresholds: at each
    /// threshold and its two neighbours in f32, and at every 64th float
    /// from 2^-14 to 2.
    #[test]
    fn the_bucketed_encoder_counts_thresholds() {
        let e = srgb8_encoder();
        let count = |l: f32| e.thresholds.partition_point(|&x| x <= l) as u8;
        for &t in &e.thresholds {
            for l in [
                f32::from_bits(t.to_bits() - 1),
                t,
                f32::from_bits(t.to_bits() + 1),
            ] {
                assert_eq!(linear_to_srgb8(l), count(l), "{l:e}");
            }
        }
        for bits in (0x3880_0000u32..0x4000_0000).step_by(64) {
            let l = f32::from_bits(bits);
            assert_eq!(linear_to_srgb8(l), count(l), "{l:e}");
        }
    }

    #[test]
    fn encoding_clamps_and_survives_nan() {
        assert_eq!(linear_to_srgb8(f32::NAN), 0);
        assert_eq!(linear_to_srgb8(-3.0), 0);
        assert_eq!(linear_to_srgb8(7.0), 255);
        assert_eq!(unorm8(0.5), 128);
        assert_eq!(unorm8(f32::INFINITY), 255);
    }
}
