//! Image files into texels: 8-bit RGB(A) PNGs by the `png` crate straight
//! into texkit's buffer, everything else (grey and 16-bit PNG, JPEG, TGA,
//! Radiance HDR, OpenEXR) by the `image` crate, each with the declared size
//! checked against [`Limits`] before anything is allocated for it; and
//! 8- and 16-bit texels into linear light.

use std::path::Path;

use super::{advise_huge_pages, ColorSpace, Image, Limits};
use crate::color::{Rgba, SRGB8_TO_LINEAR};
use crate::error::{Error, Result};

/// A file decoded into the form texkit keeps it in.
pub(crate) enum Decoded {
    /// 8 bits per channel, RGBA, values as stored in the file.
    Rgba8(Image<[u8; 4]>),
    /// Linear-light float RGBA (16-bit and float sources, decoded).
    Float(Image<Rgba>),
}

/// The `image` crate's limits matching ours: the decoder checks the declared
/// size before allocating.
fn decoder_limits(limits: &Limits) -> image::Limits {
    let mut l = image::Limits::default();
    l.max_image_width = Some(limits.max_dimension);
    l.max_image_height = Some(limits.max_dimension);
    // Room for the decoder's buffer at 16 bytes a texel (RGBA f32) plus slack.
    l.max_alloc = Some(limits.max_texels.saturating_mul(16).saturating_add(1 << 26));
    l
}

/// An 8-bit RGB or RGBA PNG (palettes and tRNS expanded) read straight
/// into texkit's texels; `None` for the other kinds (grey, 16-bit), which
/// the `image` crate decodes. Its path decodes into a buffer of its own and
/// then copies: for W1's 1024^2 texture 1.7 ms and 4 MB more fresh memory
/// a process.
fn decode_png8(bytes: &[u8], path: &Path, limits: &Limits) -> Result<Option<Image<[u8; 4]>>> {
    let mut d = png::Decoder::new(std::io::Cursor::new(bytes));
    d.set_transformations(png::Transformations::EXPAND);
    d.set_limits(png::Limits {
        bytes: usize::try_from(decoder_limits(limits).max_alloc.unwrap_or(u64::MAX))
            .unwrap_or(usize::MAX),
    });
    // The declared size is checked before anything else is read.
    let header = d.read_header_info().map_err(|e| png_error(path, e))?;
    let (w, h) = (header.width, header.height);
    limits.check(&format!("{}", path.display()), w.into(), h.into())?;
    let mut r = d.read_info().map_err(|e| png_error(path, e))?;
    let (color, depth) = r.output_color_type();
    let channels = match color {
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        _ => return Ok(None),
    };
    if depth != png::BitDepth::Eight {
        return Ok(None);
    }
    let n = w as usize * h as usize;
    crate::limits::check_memory(
        format_args!("decoding {} ({w} x {h})", path.display()),
        4 * n as u64,
    )?;
    let mut texels = vec![[0u8; 4]; n];
    advise_huge_pages(&texels);
    let raw = texels.as_flattened_mut();
    r.next_frame(&mut raw[..channels * n])
        .map_err(|e| png_error(path, e))?;
    if channels == 3 {
        // RGB to RGBA in place, from the last texel back (texel i's RGB
        // lies at 3i, at or before its RGBA at 4i).
        for i in (0..n).rev() {
            let (a, b, c) = (raw[3 * i], raw[3 * i + 1], raw[3 * i + 2]);
            raw[4 * i..4 * i + 4].copy_from_slice(&[a, b, c, 255]);
        }
    }
    Image::from_vec(w, h, texels).map(Some)
}

/// A PNG decoding error as texkit's: a truncated file says so.
pub(crate) fn png_error(path: &Path, e: png::DecodingError) -> Error {
    let message = match e {
        png::DecodingError::IoError(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => {
            "the file is truncated (it ends before the image does)".to_string()
        }
        png::DecodingError::IoError(io) => return Error::io(path, io),
        other => other.to_string(),
    };
    Error::Decode {
        path: path.to_path_buf(),
        message,
    }
}

pub(crate) fn decode_file(path: &Path, space: ColorSpace, limits: &Limits) -> Result<Decoded> {
    let bytes = crate::limits::read_input(path)?;
    decode_bytes(&bytes, path, space, limits)
}

/// Decodes an image held in memory; `path` names it in errors.
pub(crate) fn decode_bytes(
    bytes: &[u8],
    path: &Path,
    space: ColorSpace,
    limits: &Limits,
) -> Result<Decoded> {
    let decode_err = |e: image::ImageError| match e {
        image::ImageError::Limits(_) => Error::Decode {
            path: path.to_path_buf(),
            message: format!(
                "{e} (texkit accepts at most {} texels on a side and {} in all)",
                limits.max_dimension, limits.max_texels
            ),
        },
        image::ImageError::IoError(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => {
            Error::Decode {
                path: path.to_path_buf(),
                message: "the file is truncated (it ends before the image does)".into(),
            }
        }
        image::ImageError::IoError(io) => Error::io(path, io),
        other => Error::Decode {
            path: path.to_path_buf(),
            message: other.to_string(),
        },
    };
    if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        if let Some(img) = decode_png8(bytes, path, limits)? {
            return Ok(Decoded::Rgba8(img));
        }
    }
    // The extension gives the format of files without a signature (TGA);
    // a recognised signature in the bytes takes precedence.
    let by_name = image::ImageFormat::from_path(path).ok();
    let reader = || {
        let mut r = image::ImageReader::new(std::io::Cursor::new(bytes));
        if let Some(f) = by_name {
            r.set_format(f);
        }
        r.with_guessed_format().map_err(|e| Error::io(path, e))
    };
    let mut r = reader()?;
    if r.format().is_none() {
        return Err(Error::Decode {
            path: path.to_path_buf(),
            message: "not a recognised image format; expected one of: PNG, JPEG, TGA, HDR, EXR"
                .into(),
        });
    }
    r.limits(decoder_limits(limits));
    let (w, h, color) = {
        use image::ImageDecoder as _;
        let d = r.into_decoder().map_err(decode_err)?;
        let (w, h) = d.dimensions();
        (w, h, d.color_type())
    };
    limits.check(&format!("{}", path.display()), w.into(), h.into())?;
    // The decoder's buffer and texkit's copy (RGBA8, or RGBA f32) live
    // together for a moment.
    let eight_bit = color.bytes_per_pixel() == color.channel_count();
    let kept = if eight_bit { 4 } else { 16 };
    let texels = u64::from(w) * u64::from(h);
    crate::limits::check_memory(
        format_args!("decoding {} ({w} x {h})", path.display()),
        texels * (u64::from(color.bytes_per_pixel()) + kept),
    )?;
    let mut r = reader()?;
    r.limits(decoder_limits(limits));
    let img = r.decode().map_err(decode_err)?;
    use image::DynamicImage as D;
    Ok(match img {
        D::ImageLuma8(_) | D::ImageLumaA8(_) | D::ImageRgb8(_) | D::ImageRgba8(_) => {
            let rgba = img.into_rgba8();
            let (w, h) = rgba.dimensions();
            let data = rgba.pixels().map(|p| p.0).collect();
            Decoded::Rgba8(Image::from_vec(w, h, data)?)
        }
        D::ImageRgb32F(_) | D::ImageRgba32F(_) => {
            let rgba = img.into_rgba32f();
            let (w, h) = rgba.dimensions();
            let data = rgba.pixels().map(|p| Rgba::from(p.0)).collect();
            Decoded::Float(Image::from_vec(w, h, data)?)
        }
        _ => {
            // 16-bit integer sources: decode the transfer curve in f32.
            let rgba = img.into_rgba16();
            let (w, h) = rgba.dimensions();
            let data = rgba
                .pixels()
                .map(|p| decode_rgba16_texel(p.0, space))
                .collect();
            Decoded::Float(Image::from_vec(w, h, data)?)
        }
    })
}

/// 8-bit RGBA to linear light through the decoding table.
pub(crate) fn decode_rgba8(img: &Image<[u8; 4]>, space: ColorSpace) -> Image<Rgba> {
    img.map(|&t| decode_rgba8_texel(t, space))
}

/// An 8-bit texel in linear light: colour through the sRGB table (or as
/// stored for linear data), alpha as stored.
#[inline]
pub(crate) fn decode_rgba8_texel([r, g, b, a]: [u8; 4], space: ColorSpace) -> Rgba {
    let alpha = f32::from(a) / 255.0;
    match space {
        ColorSpace::Srgb => Rgba::new(
            SRGB8_TO_LINEAR[r as usize],
            SRGB8_TO_LINEAR[g as usize],
            SRGB8_TO_LINEAR[b as usize],
            alpha,
        ),
        ColorSpace::Linear => Rgba::new(
            f32::from(r) / 255.0,
            f32::from(g) / 255.0,
            f32::from(b) / 255.0,
            alpha,
        ),
    }
}

/// A 16-bit texel in linear light: the transfer curve decoded in f32.
#[inline]
pub(crate) fn decode_rgba16_texel([r, g, b, a]: [u16; 4], space: ColorSpace) -> Rgba {
    let decode = |c: u16| {
        let v = f32::from(c) / 65535.0;
        match space {
            ColorSpace::Srgb => crate::color::srgb_to_linear(v),
            ColorSpace::Linear => v,
        }
    };
    Rgba::new(decode(r), decode(g), decode(b), f32::from(a) / 65535.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 8-bit PNGs read straight into texels equal the `image` crate's
    /// decoding, for every colour type (grey and 16-bit go through it).
    #[test]
    fn pngs_read_directly_equal_the_image_crates_decoding() {
        use image::ExtendedColorType as E;
        let (w, h) = (37u32, 23u32);
        let mut seed = 7u32;
        let mut next = || {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (seed >> 24) as u8
        };
        for (color, channels) in [(E::Rgb8, 3), (E::Rgba8, 4), (E::L8, 1), (E::La8, 2)] {
            let raw: Vec<u8> = (0..w * h * channels).map(|_| next()).collect();
            let mut png = Vec::new();
            image::ImageEncoder::write_image(
                image::codecs::png::PngEncoder::new(&mut png),
                &raw,
                w,
                h,
                color,
            )
            .unwrap();
            let want = image::load_from_memory(&png).unwrap().into_rgba8();
            let got =
                match decode_bytes(&png, Path::new("t.png"), ColorSpace::Srgb, &Limits::DEFAULT)
                    .unwrap()
                {
                    Decoded::Rgba8(img) => img,
                    Decoded::Float(_) => panic!("{color:?}: an 8-bit PNG decodes to bytes"),
                };
            assert_eq!(
                got.texels().as_flattened(),
                want.as_raw().as_slice(),
                "{color:?}"
            );
            if channels >= 3 {
                assert!(decode_png8(&png, Path::new("t.png"), &Limits::DEFAULT)
                    .unwrap()
                    .is_some());
            }
        }
    }
}
