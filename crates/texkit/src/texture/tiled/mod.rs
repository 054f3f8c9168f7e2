//! Tiled, mip-mapped texture files: OpenEXR with every level of the
//! pyramid stored in square tiles, the layout of OpenImageIO's `maketx`,
//! written from a pyramid ([`super::maketx`]) and read back one level, or
//! some tiles of one level, at a time (the block reader of the `exr` crate reads only the
//! chunks asked for).
//!
//! - Channels R, G, B, A in linear light, `half` (default) or `float`.
//! - Tiles `tile` x `tile` texels (default 64, a power of two from 8 to
//!   4096) on every level; the levels are the pyramid's, each half the one
//!   before rounding down, to 1 x 1 (OpenEXR's MIPMAP_LEVELS, ROUND_DOWN).
//! - Compression `zip` (default), `piz` or `none`.
//! - Attributes, under OpenImageIO's names where it has one: `wrapmodes`
//!   ("periodic,clamp": OpenImageIO's black, clamp, periodic, mirror for
//!   border, clamp, repeat, mirror), `oiio:ColorSpace` "lin_rec709",
//!   `oiio:SHA-1` (the SHA-1 of level 0 as stored, for de-duplication) and
//!   `texkit:mipfilter` (box, kaiser, lanczos).
//!
//! A file that is not a tiled, mip-mapped RGBA image, a truncated file or
//! a level missing from the chain is an error naming the file (and the
//! level); the decoder's panics are caught (`limits::guard`).

use std::path::{Path, PathBuf};

use exr::block::reader::ChunksReader;
use exr::math::RoundingMode;
use exr::meta::attribute::{AttributeValue, LevelMode, Text};
use exr::prelude::*;

use super::wrap::{Wrap2, WrapMode};
use crate::color::Rgba;
use crate::error::{Error as TkError, Result as TkResult};
use crate::image::Image;
use crate::names::names;

mod chunks;
mod source;

pub(crate) use chunks::{BlockRows, ChunkIndex};

pub(crate) use source::{open_rows, RowSource};

/// How tiles store a channel.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum SampleFormat {
    /// 16-bit floats: half the bytes, 11 bits of precision.
    #[default]
    Half,
    /// 32-bit floats.
    Float,
}

names!(SampleFormat, "sample format", { Half => "half", Float => "float" });

/// How tiles are compressed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum TileCompression {
    /// zlib over 16 scan lines (lossless).
    #[default]
    Zip,
    /// Wavelet (lossless), good on noisy images.
    Piz,
    /// Raw samples.
    None,
}

names!(TileCompression, "compression", { Zip => "zip", Piz => "piz", None => "none" });

/// Options of [`write_tiled`](super::maketx::write_tiled).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TiledOptions {
    /// Tile side in texels (a power of two, 8 to 4096).
    pub tile: u32,
    /// Sample format.
    pub format: SampleFormat,
    /// Compression.
    pub compression: TileCompression,
}

impl Default for TiledOptions {
    fn default() -> Self {
        TiledOptions {
            tile: 64,
            format: SampleFormat::Half,
            compression: TileCompression::Zip,
        }
    }
}

/// What a tiled file says about itself.
#[derive(Clone, Debug, PartialEq)]
pub struct TiledInfo {
    /// The file.
    pub path: PathBuf,
    /// Width and height of each level, level 0 first.
    pub levels: Vec<(u32, u32)>,
    /// Tile side in texels.
    pub tile: u32,
    /// The wrap modes it was made for (repeat where it does not say).
    pub wrap: Wrap2,
    /// Its `oiio:SHA-1`, if any.
    pub sha1: Option<String>,
    /// Its `texkit:mipfilter`, if any.
    pub mip_filter: Option<String>,
    /// Where each stored channel goes in RGBA (`GREY`: all of R, G, B).
    slots: Vec<usize>,
}

/// A single stored channel, read as grey.
const GREY: usize = usize::MAX;

impl TiledInfo {
    /// Tiles across and down level `level`.
    #[must_use]
    pub fn tiles(&self, level: usize) -> (u32, u32) {
        let (w, h) = self.levels[level];
        (w.div_ceil(self.tile), h.div_ceil(self.tile))
    }
}

pub(crate) fn oiio_wrap(m: WrapMode) -> &'static str {
    match m {
        WrapMode::Repeat => "periodic",
        WrapMode::Mirror => "mirror",
        WrapMode::Border => "black",
        _ => "clamp",
    }
}

fn wrap_of_oiio(s: &str) -> WrapMode {
    match s {
        "periodic" => WrapMode::Repeat,
        "mirror" => WrapMode::Mirror,
        "black" => WrapMode::Border,
        _ => WrapMode::Clamp,
    }
}

fn parse_error(path: &Path, message: impl std::fmt::Display) -> TkError {
    TkError::Parse {
        path: path.to_path_buf(),
        format: "tiled OpenEXR",
        message: message.to_string(),
    }
}

/// Whether `path` is an OpenEXR file stored in tiles (its headers say so;
/// anything unreadable is not). A tiled file that is not mip-mapped, or is
/// damaged past its headers, is then an error of the tile cache's.
#[must_use]
pub fn is_tiled(path: &Path) -> bool {
    header_says(path, |h| h.blocks.has_tiles())
}

/// Whether `path`'s header says it is a tiled, mip-mapped OpenEXR file
/// (levels rounded down, as `maketx` writes): the files the tile cache
/// reads as they are (others go through a tiled copy).
pub(crate) fn is_pyramid(path: &Path) -> bool {
    header_says(path, |h| match h.blocks {
        exr::meta::BlockDescription::Tiles(t) => {
            t.level_mode == LevelMode::MipMap && t.rounding_mode == RoundingMode::Down
        }
        exr::meta::BlockDescription::ScanLines => false,
    })
}

/// Whether some header of the regular file `path` satisfies `test`.
fn header_says(path: &Path, test: impl Fn(&exr::meta::header::Header) -> bool) -> bool {
    let Ok(file) = std::fs::File::open(path) else {
        return false;
    };
    if !file.metadata().is_ok_and(|m| m.is_file()) {
        return false;
    }
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        exr::meta::MetaData::read_from_buffered(std::io::BufReader::new(file), false)
            .is_ok_and(|m| m.headers.iter().any(&test))
    }))
    .unwrap_or(false)
}

/// Opens a tiled, mip-mapped file and reads what it says about itself (its
/// headers and offset tables; no texels).
pub fn read_tiled_info(path: &Path) -> TkResult<TiledInfo> {
    crate::limits::check_input(path)?;
    let file = std::fs::File::open(path).map_err(|e| TkError::io(path, e))?;
    let reader = crate::limits::guard(path, "tiled OpenEXR", || {
        exr::block::read(std::io::BufReader::new(file), true).map_err(|e| parse_error(path, e))
    })?;
    info_of(path, reader.headers())
}

fn info_of(path: &Path, headers: &[exr::meta::header::Header]) -> TkResult<TiledInfo> {
    let [header] = headers else {
        return Err(parse_error(
            path,
            format!("{} layers; expected one", headers.len()),
        ));
    };
    let exr::meta::BlockDescription::Tiles(tiles) = header.blocks else {
        return Err(parse_error(
            path,
            "it is stored in scan lines, not tiles (make it with `texkit maketx`)",
        ));
    };
    if tiles.level_mode != LevelMode::MipMap || tiles.rounding_mode != RoundingMode::Down {
        return Err(parse_error(
            path,
            "it has no mip-map levels rounded down (make it with `texkit maketx`)",
        ));
    }
    if tiles.tile_size.0 != tiles.tile_size.1 || !(1..=4096).contains(&tiles.tile_size.0) {
        return Err(parse_error(
            path,
            format!(
                "its tiles are {} x {}; expected square tiles of at most 4096",
                tiles.tile_size.0, tiles.tile_size.1
            ),
        ));
    }
    let slots = channel_slots(path, header)?;
    let size = header.layer_size;
    let levels = exr::meta::mip_map_levels(RoundingMode::Down, size)
        .map(|(_, s)| (s.0 as u32, s.1 as u32))
        .collect();
    let text = |key: &str| match header.own_attributes.other.get(&Text::from(key)) {
        Some(AttributeValue::Text(t)) => Some(t.to_string()),
        _ => None,
    };
    let wrap = match header
        .own_attributes
        .wrap_mode_name
        .as_ref()
        .map(Text::to_string)
    {
        Some(w) => {
            let mut parts = w.split(',').map(wrap_of_oiio);
            let u = parts.next().unwrap_or(WrapMode::Repeat);
            Wrap2 {
                u,
                v: parts.next().unwrap_or(u),
            }
        }
        None => Wrap2 {
            u: WrapMode::Repeat,
            v: WrapMode::Repeat,
        },
    };
    Ok(TiledInfo {
        path: path.to_path_buf(),
        levels,
        tile: tiles.tile_size.0 as u32,
        wrap,
        sha1: text("oiio:SHA-1"),
        mip_filter: text("texkit:mipfilter"),
        slots,
    })
}

/// Where each channel of `header` goes in RGBA ([`GREY`]: R, G and B).
fn channel_slots(path: &Path, header: &exr::meta::header::Header) -> TkResult<Vec<usize>> {
    let names: Vec<String> = header
        .channels
        .list
        .iter()
        .map(|c| c.name.to_string())
        .collect();
    // Channels are stored sorted by name. OpenImageIO's maketx leaves out
    // alpha when the source has none; a single channel is grey.
    match names.iter().map(String::as_str).collect::<Vec<_>>()[..] {
        ["A", "B", "G", "R"] => Ok(vec![3, 2, 1, 0]),
        ["B", "G", "R"] => Ok(vec![2, 1, 0]),
        [_] => Ok(vec![GREY]),
        _ => Err(parse_error(
            path,
            format!(
                "channels {}; expected R, G, B with or without A, or one channel",
                names.join(", ")
            ),
        )),
    }
}

/// The tiles of level `level` that `want(tile_x, tile_y)` selects, read
/// from the file and decoded; `put(x, y, texel)` receives each texel of
/// them at its position in the level. Only those tiles' bytes are read.
pub fn read_tiles(
    info: &TiledInfo,
    level: usize,
    want: impl Fn(u32, u32) -> bool,
    mut put: impl FnMut(u32, u32, Rgba),
) -> TkResult<()> {
    let path = &info.path;
    let Some(&(w, h)) = info.levels.get(level) else {
        return Err(TkError::invalid(
            "level",
            format!(
                "{level}; {} has levels 0 to {}",
                path.display(),
                info.levels.len() - 1
            ),
        ));
    };
    let level_error = |e: exr::error::Error| parse_error(path, format!("level {level}: {e}"));
    crate::limits::guard(path, "tiled OpenEXR", || -> TkResult<()> {
        let file = std::fs::File::open(path).map_err(|e| TkError::io(path, e))?;
        let bytes = file.metadata().map_err(|e| TkError::io(path, e))?.len();
        let reader = exr::block::read(std::io::BufReader::new(file), true)
            .map_err(|e| parse_error(path, e))?;
        // The offset tables come next, 8 bytes a chunk: a header that
        // claims more chunks than the file could hold is refused before
        // they are allocated.
        let claimed: u64 = reader.headers().iter().map(|h| h.chunk_count as u64).sum();
        if claimed.saturating_mul(8) > bytes {
            return Err(parse_error(
                path,
                format!("it claims {claimed} tiles, more than its {bytes} bytes can hold"),
            ));
        }
        let mut chunks = 0usize;
        let reader = reader
            .filter_chunks(true, |_, tile, _| {
                let hit = tile.level_index == Vec2(level, level)
                    && want(tile.tile_index.0 as u32, tile.tile_index.1 as u32);
                chunks += usize::from(hit);
                hit
            })
            .map_err(level_error)?;
        let mut rows = BlockRows::default();
        reader
            .decompress_sequential(true, |meta, block| {
                rows.put(
                    &info.slots,
                    &meta.headers[block.index.layer],
                    &block,
                    (w, h),
                    &mut put,
                )
            })
            .map_err(level_error)?;
        Ok(())
    })
}

/// Level `level` of a tiled file, whole.
pub fn read_level(info: &TiledInfo, level: usize) -> TkResult<Image<Rgba>> {
    let Some(&(w, h)) = info.levels.get(level) else {
        return Err(TkError::invalid(
            "level",
            format!(
                "{level}; {} has levels 0 to {}",
                info.path.display(),
                info.levels.len() - 1
            ),
        ));
    };
    let mut img = Image::new(w, h, Rgba::TRANSPARENT)?;
    let mut seen = vec![false; (w as usize) * (h as usize)];
    read_tiles(
        info,
        level,
        |_, _| true,
        |x, y, c| {
            img.set(x, y, c);
            seen[(y * w + x) as usize] = true;
        },
    )?;
    if seen.iter().any(|s| !s) {
        return Err(parse_error(
            &info.path,
            format!("level {level} is missing tiles"),
        ));
    }
    Ok(img)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::maketx::{read_pyramid, write_tiled};
    use crate::texture::mipmap::{MipFilter, MipMap};

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("texkit-tiled-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    /// A 37 x 20 pattern (odd sizes, so levels round down on both axes).
    fn pyramid() -> MipMap {
        let img = Image::from_fn(37, 20, |x, y| {
            Rgba::new(
                x as f32 / 36.0,
                y as f32 / 19.0,
                ((x * 7 + y * 3) % 5) as f32 * 0.25,
                1.0 - x as f32 / 74.0,
            )
        })
        .unwrap();
        let wrap = Wrap2 {
            u: WrapMode::Repeat,
            v: WrapMode::Clamp,
        };
        MipMap::from_image(img, MipFilter::Box, wrap).unwrap()
    }

    #[test]
    fn every_level_round_trips_through_a_tiled_file() {
        let mip = pyramid();
        let wrap = Wrap2 {
            u: WrapMode::Repeat,
            v: WrapMode::Clamp,
        };
        for (format, tolerance) in [(SampleFormat::Half, 1e-3), (SampleFormat::Float, 0.0)] {
            for compression in [
                TileCompression::Zip,
                TileCompression::Piz,
                TileCompression::None,
            ] {
                let path = scratch(&format!("{format}-{compression}.exr"));
                let options = TiledOptions {
                    tile: 8,
                    format,
                    compression,
                };
                write_tiled(&path, &mip, wrap, MipFilter::Box, &options).unwrap();
                let info = read_tiled_info(&path).unwrap();
                assert_eq!(info.tile, 8);
                assert_eq!(info.wrap, wrap);
                assert_eq!(info.levels.len(), 6);
                assert_eq!(info.levels[1], (18, 10));
                assert_eq!(info.levels[5], (1, 1));
                assert_eq!(info.mip_filter.as_deref(), Some("box"));
                assert_eq!(info.sha1.as_ref().map(String::len), Some(40));
                let (back, back_wrap) = read_pyramid(&path).unwrap();
                assert_eq!(back_wrap, wrap);
                for k in 0..mip.level_count() {
                    let (a, b) = (mip.level(k), back.level(k));
                    assert_eq!((a.width(), a.height()), (b.width(), b.height()));
                    for (p, q) in a.texels().iter().zip(b.texels()) {
                        let d = (p.to_vec4() - q.to_vec4()).abs().max_element();
                        assert!(d <= tolerance, "{format} {compression} level {k}: {d}");
                    }
                }
            }
        }
    }

    #[test]
    fn level_zero_reads_the_same_through_the_image_crate() {
        // An independent reader: the image crate decodes the largest level
        // of a tiled, mip-mapped file with exr's whole-image API.
        let mip = pyramid();
        let path = scratch("independent.exr");
        let options = TiledOptions {
            format: SampleFormat::Float,
            ..TiledOptions::default()
        };
        write_tiled(&path, &mip, Wrap2::default(), MipFilter::Box, &options).unwrap();
        let other = image::open(&path).unwrap().into_rgba32f();
        let level = mip.level(0);
        assert_eq!((other.width(), other.height()), (37, 20));
        for (p, q) in level.texels().iter().zip(other.pixels()) {
            assert_eq!(p.to_vec4().to_array(), q.0);
        }
    }

    #[test]
    fn only_the_tiles_asked_for_are_decoded() {
        let mip = pyramid();
        let path = scratch("tiles.exr");
        let options = TiledOptions {
            tile: 8,
            format: SampleFormat::Float,
            ..TiledOptions::default()
        };
        write_tiled(&path, &mip, Wrap2::default(), MipFilter::Box, &options).unwrap();
        let info = read_tiled_info(&path).unwrap();
        assert_eq!(info.tiles(0), (5, 3));
        let mut seen = Vec::new();
        read_tiles(
            &info,
            0,
            |tx, ty| (tx, ty) == (4, 2),
            |x, y, c| seen.push((x, y, c)),
        )
        .unwrap();
        // Tile (4, 2) of 37 x 20: x 32..37, y 16..20.
        assert_eq!(seen.len(), 5 * 4);
        let level = mip.level(0);
        for (x, y, c) in seen {
            assert!((32..37).contains(&x) && (16..20).contains(&y));
            assert_eq!(c, level.get(x, y));
        }
    }

    #[test]
    fn bad_files_are_errors_naming_the_file() {
        let mip = pyramid();
        let path = scratch("good.exr");
        write_tiled(
            &path,
            &mip,
            Wrap2::default(),
            MipFilter::Box,
            &TiledOptions::default(),
        )
        .unwrap();
        let bytes = std::fs::read(&path).unwrap();
        for cut in [10, bytes.len() / 2, bytes.len() - 9] {
            let bad = scratch(&format!("cut-{cut}.exr"));
            std::fs::write(&bad, &bytes[..cut]).unwrap();
            // Level 0 may be whole in a cut file (levels are stored in
            // order); some level is not.
            let e = read_pyramid(&bad).map(drop).unwrap_err().to_string();
            assert!(e.contains(&format!("cut-{cut}.exr")), "{e}");
            assert!(!e.contains("please report"), "a caught panic: {e}");
        }
        // A scan-line EXR is not a tiled texture.
        let flat = scratch("flat.exr");
        mip.level(0).save_exr(&flat).unwrap();
        let e = read_tiled_info(&flat).unwrap_err().to_string();
        assert!(e.contains("flat.exr") && e.contains("texkit maketx"), "{e}");
        let e = TiledOptions {
            tile: 48,
            ..TiledOptions::default()
        };
        let e = write_tiled(
            &scratch("t.exr"),
            &mip,
            Wrap2::default(),
            MipFilter::Box,
            &e,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("power of two"), "{e}");
        let info = read_tiled_info(&path).unwrap();
        assert!(read_level(&info, 9)
            .unwrap_err()
            .to_string()
            .contains("levels 0 to 5"));
    }
}
