//! `Image<T>`: a grid of texels, and reading and writing image files.
//!
//! Files are read by `decode.rs` (PNG, JPEG, TGA, Radiance HDR, OpenEXR)
//! with [`Limits`] set, so a file that declares huge dimensions is refused
//! before any memory is allocated for it. Files are
//! written as 8-bit sRGB PNG or 32-bit float linear EXR, always to a
//! temporary name beside the target and then renamed, so a failed write
//! leaves whatever was there before.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::color::{encode_rgba8, Rgba};
use crate::error::{Error, Result};

mod decode;

pub(crate) use decode::{
    decode_bytes, decode_file, decode_rgba16_texel, decode_rgba8, decode_rgba8_texel, png_error,
    Decoded,
};

/// How the numbers in an 8-bit file relate to light.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ColorSpace {
    /// Colour images: 8- and 16-bit values are sRGB-encoded and are decoded
    /// to linear light before filtering. Float files (HDR, EXR) are linear.
    #[default]
    Srgb,
    /// Data textures (heights, normals, masks): values are used as stored.
    Linear,
}

/// Size limits applied to every image texkit creates or decodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Largest width or height, in texels.
    pub max_dimension: u32,
    /// Largest number of texels (width x height).
    pub max_texels: u64,
}

impl Limits {
    /// 65536 texels on a side and 2^28 texels in all (4 GiB as RGBA f32).
    pub const DEFAULT: Limits = Limits {
        max_dimension: 65_536,
        max_texels: 1 << 28,
    };

    /// Checks a requested size against the limits.
    pub fn check(&self, what: &str, width: u64, height: u64) -> Result<()> {
        if width == 0 || height == 0 {
            return Err(Error::invalid(
                "size",
                format!("{what} is {width} x {height}; both sides must be at least 1"),
            ));
        }
        let dim = u64::from(self.max_dimension);
        if width > dim || height > dim || width.saturating_mul(height) > self.max_texels {
            return Err(Error::TooLarge {
                what: what.to_string(),
                width,
                height,
                limit: format!(
                    "{} texels on a side and {} texels in all",
                    self.max_dimension, self.max_texels
                ),
            });
        }
        Ok(())
    }
}

impl Default for Limits {
    fn default() -> Self {
        Limits::DEFAULT
    }
}

/// A `width` x `height` grid of texels stored row by row, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Image<T> {
    width: u32,
    height: u32,
    data: Vec<T>,
}

impl<T: Copy> Image<T> {
    /// Checks a new image of this texel type against [`Limits::DEFAULT`] and
    /// the memory budget, before it is allocated.
    fn check_new(width: u32, height: u32) -> Result<()> {
        Limits::DEFAULT.check("image", width.into(), height.into())?;
        let bytes = crate::limits::bytes_of::<T>(u64::from(width) * u64::from(height));
        crate::limits::check_memory(format_args!("a {width} x {height} image"), bytes)
    }

    /// An image filled with one value. Sizes are checked against
    /// [`Limits::DEFAULT`] and the memory budget ([`crate::limits`]).
    pub fn new(width: u32, height: u32, fill: T) -> Result<Self> {
        Self::check_new(width, height)?;
        let n = width as usize * height as usize;
        Ok(Image {
            width,
            height,
            data: crate::limits::filled(n, fill, format_args!("a {width} x {height} image"))?,
        })
    }

    /// An image from texels in row order; `data.len()` must be `width * height`.
    pub fn from_vec(width: u32, height: u32, data: Vec<T>) -> Result<Self> {
        Limits::DEFAULT.check("image", width.into(), height.into())?;
        if data.len() != width as usize * height as usize {
            return Err(Error::invalid(
                "image data",
                format!(
                    "{} texels given for a {width} x {height} image, which needs {}",
                    data.len(),
                    width as usize * height as usize
                ),
            ));
        }
        Ok(Image {
            width,
            height,
            data,
        })
    }

    /// An image whose texel (x, y) is `f(x, y)`.
    pub fn from_fn(width: u32, height: u32, mut f: impl FnMut(u32, u32) -> T) -> Result<Self> {
        Self::check_new(width, height)?;
        let n = width as usize * height as usize;
        let mut data = crate::limits::with_capacity(n, format_args!("a {width} x {height} image"))?;
        for y in 0..height {
            for x in 0..width {
                data.push(f(x, y));
            }
        }
        Ok(Image {
            width,
            height,
            data,
        })
    }

    /// Width in texels.
    #[inline]
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels.
    #[inline]
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The texel in column `x` and row `y`. Panics when out of range, like
    /// slice indexing.
    #[inline]
    #[must_use]
    pub fn get(&self, x: u32, y: u32) -> T {
        assert!(
            x < self.width && y < self.height,
            "texel ({x}, {y}) outside the image"
        );
        self.data[y as usize * self.width as usize + x as usize]
    }

    /// Sets the texel in column `x` and row `y`.
    #[inline]
    pub fn set(&mut self, x: u32, y: u32, value: T) {
        assert!(
            x < self.width && y < self.height,
            "texel ({x}, {y}) outside the image"
        );
        self.data[y as usize * self.width as usize + x as usize] = value;
    }

    /// All texels in row order.
    #[inline]
    #[must_use]
    pub fn texels(&self) -> &[T] {
        &self.data
    }

    /// All texels in row order, mutable.
    #[inline]
    pub fn texels_mut(&mut self) -> &mut [T] {
        &mut self.data
    }

    /// Row `y`.
    #[inline]
    #[must_use]
    pub fn row(&self, y: u32) -> &[T] {
        let w = self.width as usize;
        &self.data[y as usize * w..(y as usize + 1) * w]
    }

    /// Row `y`, to write.
    #[inline]
    pub fn row_mut(&mut self, y: u32) -> &mut [T] {
        let w = self.width as usize;
        &mut self.data[y as usize * w..(y as usize + 1) * w]
    }

    /// The texels, giving up the image.
    #[must_use]
    pub fn into_vec(self) -> Vec<T> {
        self.data
    }

    /// A new image with `f` applied to every texel.
    #[must_use]
    pub fn map<U>(&self, f: impl FnMut(&T) -> U) -> Image<U> {
        Image {
            width: self.width,
            height: self.height,
            data: self.data.iter().map(f).collect(),
        }
    }
}

/// Asks the kernel to back `buf` with transparent huge pages (Linux, in
/// `madvise` mode) before it is first written. For a fresh allocation
/// (`vec![0; n]` maps untouched zero pages) filling it then takes 512
/// times fewer page faults, and scattered lookups into it miss the TLB far
/// less. Buffers under 8 MiB are left alone; elsewhere it does nothing.
pub fn advise_huge_pages<T>(buf: &[T]) {
    #[cfg(target_os = "linux")]
    {
        const HUGE: usize = 2 << 20;
        let bytes = std::mem::size_of_val(buf);
        if bytes < 4 * HUGE {
            return;
        }
        let start = buf.as_ptr() as usize;
        let first = start.next_multiple_of(HUGE);
        let end = (start + bytes) & !(HUGE - 1);
        if end > first {
            // SAFETY: the range lies inside `buf`'s live allocation and is
            // page-aligned; MADV_HUGEPAGE only advises the kernel how to back
            // it and changes no contents (a failure is harmless: ignored).
            unsafe {
                libc::madvise(first as *mut libc::c_void, end - first, libc::MADV_HUGEPAGE);
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = buf;
}

impl Image<Rgba> {
    /// Reads an image file into linear-light RGBA. 8- and 16-bit files are
    /// sRGB-decoded when `space` is [`ColorSpace::Srgb`] (alpha never is);
    /// HDR and EXR files are linear already.
    pub fn load(path: impl AsRef<Path>, space: ColorSpace) -> Result<Self> {
        match decode_file(path.as_ref(), space, &Limits::DEFAULT)? {
            Decoded::Rgba8(img) => Ok(decode_rgba8(&img, space)),
            Decoded::Float(img) => Ok(img),
        }
    }

    /// Writes the image; the format comes from the extension: `.png` (8-bit
    /// sRGB, or the values as stored when `space` is linear) or `.exr`
    /// (32-bit float, linear). The file is written to a temporary name and
    /// renamed into place.
    pub fn save(&self, path: impl AsRef<Path>, space: ColorSpace) -> Result<()> {
        let path = path.as_ref();
        match extension(path).as_deref() {
            Some("png") => self.save_png(path, space),
            Some("exr") => self.save_exr(path),
            _ => Err(Error::unknown(
                "output format",
                &path.display().to_string(),
                &["a .png file", "a .exr file"],
            )),
        }
    }

    /// Writes an 8-bit RGBA PNG.
    pub fn save_png(&self, path: impl AsRef<Path>, space: ColorSpace) -> Result<()> {
        let path = path.as_ref();
        let png = self.encode_png(space)?;
        write_atomically(path, |w| w.write_all(&png).map_err(|e| Error::io(path, e)))
    }

    /// The image as 8-bit RGBA PNG bytes (sRGB-encoded when `space` is
    /// [`ColorSpace::Srgb`], alpha linear).
    pub fn encode_png(&self, space: ColorSpace) -> Result<Vec<u8>> {
        // In parallel: on one thread this was a tenth of a W1 render's
        // process time, after the frame itself.
        let mut texels = vec![[0u8; 4]; self.data.len()];
        {
            use rayon::prelude::*;
            texels
                .par_chunks_mut(1 << 12)
                .zip(self.data.par_chunks(1 << 12))
                .for_each(|(o, c)| encode_rgba8(c, o, space == ColorSpace::Srgb));
        }
        let bytes = texels.as_flattened();
        let mut out = Vec::new();
        // Fast compression with the Sub filter: W1's 1024^2 output in 3.6 ms
        // and 1.57 MB, against the adaptive filter's 4.9 ms and 1.55 MB
        // (the default compression: 174 ms, 1.31 MB).
        let enc = image::codecs::png::PngEncoder::new_with_quality(
            &mut out,
            image::codecs::png::CompressionType::Fast,
            image::codecs::png::FilterType::Sub,
        );
        image::ImageEncoder::write_image(
            enc,
            bytes,
            self.width,
            self.height,
            image::ExtendedColorType::Rgba8,
        )
        .map_err(|e| Error::Encode {
            path: "PNG in memory".into(),
            message: e.to_string(),
        })?;
        Ok(out)
    }

    /// Writes a 32-bit float RGBA OpenEXR file (linear light).
    pub fn save_exr(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let floats: Vec<f32> = self.data.iter().flat_map(|c| c.to_array()).collect();
        write_atomically(path, |w| {
            let enc = image::codecs::openexr::OpenExrEncoder::new(w);
            image::ImageEncoder::write_image(
                enc,
                bytemuck_f32(&floats),
                self.width,
                self.height,
                image::ExtendedColorType::Rgba32F,
            )
            .map_err(|e| Error::Encode {
                path: path.to_path_buf(),
                message: e.to_string(),
            })
        })
    }
}

fn bytemuck_f32(v: &[f32]) -> &[u8] {
    // SAFETY: f32 has no padding and any byte pattern of u8 is valid; the
    // slice covers exactly the floats' memory.
    unsafe { std::slice::from_raw_parts(v.as_ptr().cast::<u8>(), std::mem::size_of_val(v)) }
}

fn extension(path: &Path) -> Option<String> {
    path.extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
}

/// Writes a file through `write` to a temporary name in the same folder and
/// renames it over `path` only when everything succeeded; on failure the
/// temporary file is removed and `path` is untouched.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> Result<()>,
) -> Result<()> {
    let tmp = temporary_name(path);
    let result = (|| {
        // Errors name `path`, the file the user asked for, not the
        // temporary one.
        // Readable too: a writer may patch what it wrote (tiled files
        // fill in their SHA-1 last).
        let file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(true)
            .open(&tmp)
            .map_err(|e| Error::io(path, e))?;
        let mut w = BufWriter::new(file);
        write(&mut w)?;
        let file = w
            .into_inner()
            .map_err(|e| Error::io(path, e.into_error()))?;
        file.sync_all().map_err(|e| Error::io(path, e))?;
        drop(file);
        std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Writes bytes atomically (see [`write_atomically`]).
pub fn write_bytes_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomically(path, |w| w.write_all(bytes).map_err(|e| Error::io(path, e)))
}

fn temporary_name(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".into());
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::SRGB8_TO_LINEAR;

    /// A file in a folder of its own (tests run in parallel and some count
    /// the files of their folder).
    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("texkit-image-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    #[test]
    fn sizes_are_checked() {
        assert!(Image::new(0, 4, 0u8).is_err());
        assert!(matches!(
            Image::new(100_000, 2, 0u8),
            Err(Error::TooLarge { .. })
        ));
        assert!(Image::from_vec(2, 2, vec![0u8; 3]).is_err());
        let img = Image::from_fn(3, 2, |x, y| x + 10 * y).unwrap();
        assert_eq!(img.get(2, 1), 12);
        assert_eq!(img.row(1), &[10, 11, 12]);
    }

    #[test]
    fn png_and_exr_round_trip() {
        let img = Image::from_fn(5, 3, |x, y| {
            Rgba::new(
                SRGB8_TO_LINEAR[(x * 50) as usize],
                SRGB8_TO_LINEAR[(y * 100) as usize],
                0.5,
                1.0,
            )
        })
        .unwrap();
        let png = scratch("rt.png");
        img.save(&png, ColorSpace::Srgb).unwrap();
        let back = Image::load(&png, ColorSpace::Srgb).unwrap();
        assert_eq!(back.width(), 5);
        for (a, b) in img.texels().iter().zip(back.texels()) {
            assert!((a.r - b.r).abs() < 1e-6 && (a.g - b.g).abs() < 1e-6);
            assert!((a.b - b.b).abs() < 3e-3);
        }
        let exr = scratch("rt.exr");
        img.save(&exr, ColorSpace::Linear).unwrap();
        assert_eq!(Image::load(&exr, ColorSpace::Srgb).unwrap(), img);
    }

    #[test]
    fn tga_files_are_read_by_their_extension() {
        let path = scratch("t.tga");
        let rgba = image::RgbaImage::from_fn(3, 2, |x, y| {
            image::Rgba([x as u8 * 80, y as u8 * 200, 7, 255])
        });
        rgba.save(&path).unwrap();
        let img = Image::load(&path, ColorSpace::Linear).unwrap();
        assert_eq!((img.width(), img.height()), (3, 2));
        assert!((img.get(2, 1).r - 160.0 / 255.0).abs() < 1e-6);
    }

    #[test]
    fn failed_write_leaves_the_old_file() {
        let path = scratch("keep.bin");
        std::fs::write(&path, b"old").unwrap();
        let r = write_atomically(&path, |w| {
            w.write_all(b"partial").unwrap();
            Err(Error::invalid("test", "fail on purpose"))
        });
        assert!(r.is_err());
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        let leftovers = std::fs::read_dir(path.parent().unwrap())
            .unwrap()
            .filter(|e| {
                e.as_ref()
                    .unwrap()
                    .file_name()
                    .to_string_lossy()
                    .contains(".tmp-")
            })
            .count();
        assert_eq!(leftovers, 0);
    }

    #[test]
    fn corrupt_and_truncated_files_are_errors() {
        let bad = scratch("bad.png");
        std::fs::write(&bad, b"\x89PNG\r\n\x1a\nnot really").unwrap();
        assert!(matches!(
            Image::load(&bad, ColorSpace::Srgb),
            Err(Error::Decode { .. })
        ));
        let txt = scratch("bad.txt");
        std::fs::write(&txt, b"hello").unwrap();
        let e = Image::load(&txt, ColorSpace::Srgb).unwrap_err().to_string();
        assert!(e.contains("expected one of"), "{e}");
        assert!(matches!(
            Image::load(scratch("missing.png"), ColorSpace::Srgb),
            Err(Error::Io { .. })
        ));
    }

    #[test]
    fn huge_declared_size_is_refused_before_allocation() {
        // A valid PNG header declaring 1,000,000 x 1,000,000 pixels.
        let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
        let mut ihdr = b"IHDR".to_vec();
        ihdr.extend_from_slice(&1_000_000u32.to_be_bytes());
        ihdr.extend_from_slice(&1_000_000u32.to_be_bytes());
        ihdr.extend_from_slice(&[8, 6, 0, 0, 0]);
        let crc = crc32(&ihdr);
        png.extend_from_slice(&13u32.to_be_bytes());
        png.extend_from_slice(&ihdr);
        png.extend_from_slice(&crc.to_be_bytes());
        let path = scratch("bomb.png");
        std::fs::write(&path, &png).unwrap();
        let e = Image::load(&path, ColorSpace::Srgb)
            .unwrap_err()
            .to_string();
        assert!(e.contains("limit") || e.contains("texkit accepts"), "{e}");
    }

    fn crc32(bytes: &[u8]) -> u32 {
        let mut crc = 0xFFFF_FFFFu32;
        for &b in bytes {
            crc ^= u32::from(b);
            for _ in 0..8 {
                crc = if crc & 1 != 0 {
                    (crc >> 1) ^ 0xEDB8_8320
                } else {
                    crc >> 1
                };
            }
        }
        !crc
    }
}
