//! Tiled files from and to whole pyramids, above both the file format
//! ([`super::tiled`]) and the pyramid ([`MipMap`]): [`read_pyramid`], and
//! the one writer of [`write_tiled`] (a pyramid already in memory) and
//! [`maketx`] (a file, streamed), a band of tile rows at a time.
//!
//! `maketx` reads level 0 a band of `tile` rows at a time (the tiled
//! module's row sources), writes the band's tiles and feeds it to the
//! level step (`downsample::Stream`), which keeps only
//! the rows its filter still needs and builds level 1 whole. Levels 1 and
//! up (a third of level 0's texels, in f32) are then built and written one
//! at a time. So it holds a band of the source plus the coarser levels:
//! 1.4 GB for a 16384^2 texture, where the whole pyramid is 5.7 GB.
//!
//! Tiles of a band are compressed in parallel and written in increasing
//! order. The `oiio:SHA-1` of level 0 is known only once level 0 is
//! written, so the header carries a placeholder of the same length that is
//! overwritten in place, and the header's attributes sorted by name, before
//! the file is renamed into place: the same input makes the same bytes.

use std::io::{Read, Seek, SeekFrom, Write};
use std::path::Path;

use exr::block::chunk::Chunk;
use exr::block::writer::ChunksWriter;
use exr::block::{BlockIndex, UncompressedBlock};
use exr::math::RoundingMode;
use exr::meta::attribute::{
    AttributeValue, ChannelDescription, LevelMode, SampleType, Text, TileDescription,
};
use exr::meta::header::Header;
use exr::meta::{BlockDescription, MetaData};
use exr::prelude::*;
use rayon::prelude::*;

use super::downsample::{level_count, MipFilter, Step, Stream};
use super::mipmap::{Levels, MipMap};
use super::tiled::{
    oiio_wrap, open_rows, read_level, read_tiled_info, RowSource, SampleFormat, TileCompression,
    TiledOptions,
};
use super::wrap::Wrap2;
use crate::color::Rgba;
use crate::error::{Error as TkError, Result as TkResult};
use crate::image::{ColorSpace, Image};

/// The `oiio:SHA-1` value until level 0 is written (40 characters, as a
/// digest in hex).
const SHA1_PENDING: &str = "0000000000000000000000000000000000000000";

/// Writes `pyramid` as a tiled, mip-mapped OpenEXR file (written to a
/// temporary name and renamed), made for `wrap` and built with `filter`.
pub fn write_tiled(
    path: &Path,
    pyramid: &MipMap,
    wrap: Wrap2,
    filter: MipFilter,
    options: &TiledOptions,
) -> TkResult<()> {
    write_tiled_with_progress(path, pyramid, wrap, filter, options, &mut |_| {})
}

/// [`write_tiled`], calling `progress(fraction)` as tiles are written
/// (0 to 1), for a progress bar.
pub fn write_tiled_with_progress(
    path: &Path,
    pyramid: &MipMap,
    wrap: Wrap2,
    filter: MipFilter,
    options: &TiledOptions,
    progress: &mut dyn FnMut(f64),
) -> TkResult<()> {
    let (w, h) = pyramid.level_size(0);
    let count = pyramid.level_count();
    if count != level_count(w, h) {
        return Err(TkError::invalid(
            "pyramid",
            format!("{count} levels for {w} x {h}; a tiled file stores the whole chain"),
        ));
    }
    write_file(path, (w, h), wrap, filter, options, progress, |tiles| {
        for k in 0..count {
            // A float pyramid's levels are borrowed, not copied.
            let owned;
            let img = match &pyramid.levels {
                Levels::Float(l) => &l[k],
                _ => {
                    owned = pyramid.try_level(k)?;
                    &owned
                }
            };
            tiles.level(k, img)?;
        }
        Ok(())
    })
}

/// What [`maketx`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MaketxReport {
    /// Level 0's width and height.
    pub size: (u32, u32),
    /// Levels written.
    pub levels: usize,
    /// Whether the input was read a band at a time (PNG, scan-line EXR)
    /// rather than decoded whole (JPEG, TGA, HDR, interlaced PNG).
    pub streamed: bool,
}

/// Makes the tiled, mip-mapped file `out` from the image file `input`:
/// the pyramid built with `filter` in linear light (`space` says how
/// 8- and 16-bit colour is encoded), made for `wrap`. Level 0 streams
/// from the input where its format allows (see the module notes); NaN or
/// infinite texels are refused. Calls `progress(fraction)` as tiles are
/// written.
pub fn maketx(
    input: &Path,
    out: &Path,
    space: ColorSpace,
    (filter, wrap): (MipFilter, Wrap2),
    options: &TiledOptions,
    progress: &mut dyn FnMut(f64),
) -> TkResult<MaketxReport> {
    let mut source = open_rows(input, space)?;
    let (w, h) = source.size();
    let levels = level_count(w, h);
    // Levels 1 and up are held in f32: a third of level 0's texels.
    crate::limits::check_memory(
        format_args!("the levels of a {w} x {h} texture"),
        crate::limits::bytes_of::<Rgba>(u64::from(w) * u64::from(h) / 3),
    )?;
    write_file(out, (w, h), wrap, filter, options, progress, |tiles| {
        stream_levels(&mut *source, input, (filter, wrap), tiles)
    })?;
    Ok(MaketxReport {
        size: (w, h),
        levels,
        streamed: source.streams(),
    })
}

/// Level 0 from `source`, band by band, then the levels above it.
fn stream_levels<W: Write + Seek>(
    source: &mut dyn RowSource,
    input: &Path,
    (filter, wrap): (MipFilter, Wrap2),
    tiles: &mut Tiles<'_, W>,
) -> TkResult<()> {
    let (w, h) = source.size();
    let t = tiles.tile;
    let mut next = (level_count(w, h) > 1).then(|| Stream::new(w, h, filter, wrap));
    let mut band = Vec::new();
    for y0 in (0..h).step_by(t as usize) {
        let n = t.min(h - y0);
        band.resize(n as usize * w as usize, Rgba::TRANSPARENT);
        source.read_rows(&mut band)?;
        if let Some(bad) = band.iter().position(|c| !c.to_vec4().is_finite()) {
            return Err(TkError::Decode {
                path: input.to_path_buf(),
                message: format!(
                    "texel ({}, {}) is NaN or infinite; texel values must be finite",
                    bad % w as usize,
                    y0 as usize + bad / w as usize
                ),
            });
        }
        tiles.band(0, y0, &band)?;
        if let Some(s) = &mut next {
            s.push(&band);
        }
    }
    drop(band);
    let Some(s) = next else {
        return Ok(());
    };
    let mut level = s.finish();
    for k in 1.. {
        tiles.level(k, &level)?;
        if level.width() == 1 && level.height() == 1 {
            break;
        }
        level = Step::new(level.width(), level.height(), filter, wrap).whole(&level);
    }
    Ok(())
}

/// The header of a tiled file of `size` (the SHA-1 a placeholder).
fn header(size: (u32, u32), wrap: Wrap2, filter: MipFilter, options: &TiledOptions) -> Header {
    let sample = match options.format {
        SampleFormat::Half => SampleType::F16,
        _ => SampleType::F32,
    };
    // Channels sorted by name, as OpenEXR stores them.
    let channels = ["A", "B", "G", "R"]
        .into_iter()
        .map(|n| ChannelDescription::named(n, sample))
        .collect();
    let size = Vec2(size.0 as usize, size.1 as usize);
    let mut header = Header::new(Text::from(""), size, channels).with_encoding(
        match options.compression {
            TileCompression::Piz => Compression::PIZ,
            TileCompression::None => Compression::Uncompressed,
            _ => Compression::ZIP16,
        },
        BlockDescription::Tiles(TileDescription {
            tile_size: Vec2(options.tile as usize, options.tile as usize),
            level_mode: LevelMode::MipMap,
            rounding_mode: RoundingMode::Down,
        }),
        LineOrder::Increasing,
    );
    header.own_attributes.layer_name = None;
    let mut text = |key: &str, value: &str| {
        header
            .own_attributes
            .other
            .insert(Text::from(key), AttributeValue::Text(Text::from(value)));
    };
    text("oiio:ColorSpace", "lin_rec709");
    text("oiio:SHA-1", SHA1_PENDING);
    text("texkit:mipfilter", filter.name());
    // OpenEXR's own `wrapmodes` attribute, in OpenImageIO's words.
    header.own_attributes.wrap_mode_name = Some(Text::from(
        format!("{},{}", oiio_wrap(wrap.u), oiio_wrap(wrap.v)).as_str(),
    ));
    header
}

/// Writes a tiled file of `size` to a temporary name, the tiles coming
/// from `body`, then fills in the SHA-1 and renames it into place.
fn write_file(
    path: &Path,
    size: (u32, u32),
    wrap: Wrap2,
    filter: MipFilter,
    options: &TiledOptions,
    progress: &mut dyn FnMut(f64),
    body: impl FnOnce(&mut Tiles<'_, &mut std::io::BufWriter<std::fs::File>>) -> TkResult<()>,
) -> TkResult<()> {
    let tile = options.tile;
    if !(8..=4096).contains(&tile) || !tile.is_power_of_two() {
        return Err(TkError::invalid(
            "tile size",
            format!("{tile}; expected a power of two from 8 to 4096"),
        ));
    }
    let encode = |message: String| TkError::Encode {
        path: path.to_path_buf(),
        message,
    };
    let header = header(size, wrap, filter, options);
    crate::image::write_atomically(path, |out| {
        let mut failure = None;
        let mut digest = String::new();
        let written = exr::block::write(
            &mut *out,
            SmallVec::from_vec(vec![header]),
            true,
            |meta, writer| {
                let mut tiles = Tiles::new(path, writer, &meta, size, options, progress);
                match body(&mut tiles) {
                    Ok(()) => {
                        digest = tiles.sha.digest().to_string();
                        Ok(())
                    }
                    Err(e) => {
                        failure = Some(e);
                        Err(exr::error::Error::Aborted)
                    }
                }
            },
        );
        if let Some(e) = failure {
            return Err(e);
        }
        written.map_err(|e| encode(e.to_string()))?;
        finish_header(out, &digest).map_err(|e| TkError::io(path, e))
    })
}

/// Puts the header of the file just written in its final form: the SHA-1
/// in place of its placeholder, and the attributes sorted by name, as
/// OpenEXR's own library writes them (the `exr` crate writes its custom
/// attributes in hash-map order, which differs between runs: sorted, the
/// same input gives the same bytes). Both keep the header's length, so
/// the offset tables after it stay right.
fn finish_header(out: &mut std::io::BufWriter<std::fs::File>, digest: &str) -> std::io::Result<()> {
    out.flush()?;
    let file = out.get_mut();
    file.seek(SeekFrom::Start(0))?;
    let mut head = Vec::new();
    (&*file).take(1 << 20).read_to_end(&mut head)?;
    let bad = || std::io::Error::other("the header just written does not parse");
    // Magic and version, then (name, type, size, value) records up to an
    // empty name.
    let mut records: Vec<&[u8]> = Vec::new();
    let mut at = 8;
    while *head.get(at).ok_or_else(bad)? != 0 {
        let start = at;
        for _ in 0..2 {
            at += head[at..].iter().position(|&b| b == 0).ok_or_else(bad)? + 1;
        }
        let size = head.get(at..at + 4).ok_or_else(bad)?;
        let size = u32::from_le_bytes(size.try_into().expect("four bytes")) as usize;
        at += 4 + size;
        records.push(head.get(start..at).ok_or_else(bad)?);
    }
    let name = |r: &[u8]| r[..r.iter().position(|&b| b == 0).unwrap_or(0)].to_vec();
    records.sort_by_key(|r| name(r));
    let mut sorted: Vec<u8> = records.concat();
    let mut key = b"oiio:SHA-1\0string\0".to_vec();
    key.extend_from_slice(&40u32.to_le_bytes());
    key.extend_from_slice(SHA1_PENDING.as_bytes());
    let found = sorted
        .windows(key.len())
        .position(|w| w == key)
        .ok_or_else(bad)?;
    sorted[found + key.len() - 40..found + key.len()].copy_from_slice(digest.as_bytes());
    file.seek(SeekFrom::Start(8))?;
    file.write_all(&sorted)?;
    file.seek(SeekFrom::End(0))?;
    Ok(())
}

/// The chunk writer of a file being written, fed a band of tile rows at a
/// time, level by level.
struct Tiles<'a, W> {
    path: &'a Path,
    writer: &'a mut exr::block::writer::ChunkWriter<W>,
    meta: &'a MetaData,
    tile: u32,
    format: SampleFormat,
    /// Each level's size and the index of its first chunk.
    levels: Vec<((u32, u32), usize)>,
    sha: sha1_smol::Sha1,
    /// Tiles written and in all, for `progress`.
    done: usize,
    total: usize,
    progress: &'a mut dyn FnMut(f64),
}

impl<'a, W: Write + Seek> Tiles<'a, W> {
    fn new(
        path: &'a Path,
        writer: &'a mut exr::block::writer::ChunkWriter<W>,
        meta: &'a MetaData,
        (w, h): (u32, u32),
        options: &TiledOptions,
        progress: &'a mut dyn FnMut(f64),
    ) -> Self {
        let t = options.tile;
        let mut first = 0;
        let levels = exr::meta::mip_map_levels(RoundingMode::Down, Vec2(w as usize, h as usize))
            .map(|(_, s)| {
                let size = (s.0 as u32, s.1 as u32);
                let at = first;
                first += (size.0.div_ceil(t) * size.1.div_ceil(t)) as usize;
                (size, at)
            })
            .collect();
        Tiles {
            path,
            writer,
            meta,
            tile: t,
            format: options.format,
            levels,
            sha: sha1_smol::Sha1::new(),
            done: 0,
            total: first,
            progress,
        }
    }

    /// A whole level.
    fn level(&mut self, k: usize, img: &Image<Rgba>) -> TkResult<()> {
        let w = img.width() as usize;
        let t = self.tile as usize;
        for (i, band) in img.texels().chunks(t * w).enumerate() {
            self.band(k, (i * t) as u32, band)?;
        }
        Ok(())
    }

    /// Rows `y0` .. of level `k`: the `tile` rows from `y0` (a multiple of
    /// the tile), or those left at the bottom of the level.
    fn band(&mut self, k: usize, y0: u32, rows: &[Rgba]) -> TkResult<()> {
        let ((w, h), first) = self.levels[k];
        let t = self.tile;
        let n = t.min(h - y0);
        debug_assert!(y0 % t == 0 && rows.len() == (n * w) as usize);
        if k == 0 {
            self.hash(rows);
        }
        let headers = &self.meta.headers;
        let format = self.format;
        let ntx = w.div_ceil(t);
        let chunks: Vec<exr::error::Result<Chunk>> = (0..ntx)
            .into_par_iter()
            .map(|tx| {
                let x0 = tx * t;
                let index = BlockIndex {
                    layer: 0,
                    pixel_position: Vec2(x0 as usize, y0 as usize),
                    pixel_size: Vec2(t.min(w - x0) as usize, n as usize),
                    level: Vec2(k, k),
                };
                let mut failed = None;
                let block = UncompressedBlock::from_lines(&headers[0].channels, index, |line| {
                    let at = line.location;
                    // A, B, G, R.
                    let c = 3 - at.channel;
                    let start = (at.position.1 - y0 as usize) * w as usize + at.position.0;
                    let src = &rows[start..start + at.sample_count];
                    let value = |i: usize| src[i].to_array()[c];
                    let r = match format {
                        SampleFormat::Half => line.write_samples(|i| f16::from_f32(value(i))),
                        _ => line.write_samples(value),
                    };
                    if let Err(e) = r {
                        failed = Some(e);
                    }
                });
                match failed {
                    Some(e) => Err(e),
                    None => block.compress_to_chunk(headers),
                }
            })
            .collect();
        let ty = (y0 / t) as usize;
        for (tx, chunk) in chunks.into_iter().enumerate() {
            let index = first + ty * ntx as usize + tx;
            chunk
                .and_then(|c| self.writer.write_chunk(index, c))
                .map_err(|e| TkError::Encode {
                    path: self.path.to_path_buf(),
                    message: format!("level {k}: {e}"),
                })?;
        }
        self.done += ntx as usize;
        (self.progress)(self.done as f64 / self.total as f64);
        Ok(())
    }

    /// Level 0's rows into the SHA-1, as stored (RGBA, little-endian).
    fn hash(&mut self, rows: &[Rgba]) {
        let mut bytes = Vec::with_capacity(rows.len() * 16);
        for t in rows {
            for c in t.to_array() {
                match self.format {
                    SampleFormat::Half => bytes.extend_from_slice(&f16::from_f32(c).to_le_bytes()),
                    _ => bytes.extend_from_slice(&c.to_le_bytes()),
                }
            }
        }
        self.sha.update(&bytes);
    }
}

/// Every level of a tiled file as a pyramid (f32 texels), with the wrap
/// modes it was made for.
pub fn read_pyramid(path: &Path) -> TkResult<(MipMap, Wrap2)> {
    let info = read_tiled_info(path)?;
    let levels = (0..info.levels.len())
        .map(|k| read_level(&info, k))
        .collect::<TkResult<Vec<_>>>()?;
    let filter = info
        .mip_filter
        .as_deref()
        .and_then(|f| f.parse().ok())
        .unwrap_or_default();
    Ok((MipMap::from_levels(levels, filter)?, info.wrap))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::wrap::WrapMode;

    fn scratch(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("texkit-maketx-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    /// `maketx` with default tiles and no progress.
    fn make(
        input: &Path,
        out: &Path,
        space: ColorSpace,
        pair: (MipFilter, Wrap2),
    ) -> TkResult<MaketxReport> {
        maketx(
            input,
            out,
            space,
            pair,
            &TiledOptions::default(),
            &mut |_| {},
        )
    }

    /// 8-bit-exact values (so a PNG holds them) on an odd size.
    fn pattern(w: u32, h: u32) -> Image<Rgba> {
        Image::from_fn(w, h, |x, y| {
            let c = |v: u32| (v % 256) as f32 / 255.0;
            Rgba::new(c(x * 7 + y), c(y * 5), c((x ^ y) * 3), c(200 + x))
        })
        .unwrap()
    }

    /// The file's levels against the in-memory pyramid of the same texels,
    /// stored as half.
    fn assert_levels(path: &Path, expected: &MipMap) {
        let (got, _) = read_pyramid(path).unwrap();
        assert_eq!(got.level_count(), expected.level_count());
        for k in 0..got.level_count() {
            let (a, b) = (got.level(k), expected.level(k));
            for (i, (p, q)) in a.texels().iter().zip(b.texels()).enumerate() {
                let q = q.to_array().map(|c| f16::from_f32(c).to_f32());
                assert_eq!(p.to_array(), q, "level {k}, texel {i}");
            }
        }
    }

    #[test]
    fn streamed_files_hold_the_in_memory_pyramid() {
        let img = pattern(77, 45);
        let png = scratch("p.png");
        img.save_png(&png, ColorSpace::Linear).unwrap();
        let exr = scratch("p.exr");
        img.save_exr(&exr).unwrap();
        let options = TiledOptions {
            tile: 16,
            ..TiledOptions::default()
        };
        for filter in [MipFilter::Box, MipFilter::Kaiser, MipFilter::Lanczos] {
            for wrap in [WrapMode::Repeat, WrapMode::Mirror] {
                let wrap = Wrap2::both(wrap);
                let expected = MipMap::from_image(img.clone(), filter, wrap).unwrap();
                for input in [&png, &exr] {
                    let out = scratch("out.exr");
                    let report = maketx(
                        input,
                        &out,
                        ColorSpace::Linear,
                        (filter, wrap),
                        &options,
                        &mut |_| {},
                    )
                    .unwrap();
                    assert!(report.streamed, "{}", input.display());
                    assert_eq!((report.size, report.levels), ((77, 45), 7));
                    assert_levels(&out, &expected);
                    let info = read_tiled_info(&out).unwrap();
                    assert_eq!(info.wrap, wrap);
                    assert_eq!(info.mip_filter.as_deref(), Some(filter.name()));
                }
            }
        }
    }

    #[test]
    fn the_sha1_is_that_of_level_0_as_stored() {
        let img = pattern(40, 24);
        let png = scratch("sha.png");
        img.save_png(&png, ColorSpace::Srgb).unwrap();
        let out = scratch("sha.exr");
        let pair = (MipFilter::Box, Wrap2::both(WrapMode::Repeat));
        make(&png, &out, ColorSpace::Srgb, pair).unwrap();
        let (got, _) = read_pyramid(&out).unwrap();
        let mut h = sha1_smol::Sha1::new();
        for t in got.level(0).texels() {
            for c in t.to_array() {
                h.update(&f16::from_f32(c).to_le_bytes());
            }
        }
        assert_eq!(
            read_tiled_info(&out).unwrap().sha1,
            Some(h.digest().to_string())
        );
        // The same input gives the same bytes (attributes sorted, not in
        // hash-map order), and the header still reads.
        let first = std::fs::read(&out).unwrap();
        for _ in 0..4 {
            make(&png, &out, ColorSpace::Srgb, pair).unwrap();
            assert_eq!(std::fs::read(&out).unwrap(), first);
        }
        // write_tiled of the same pyramid gives the same digest.
        let again = scratch("sha2.exr");
        write_tiled(&again, &got, pair.1, pair.0, &TiledOptions::default()).unwrap();
        assert_eq!(
            read_tiled_info(&again).unwrap().sha1,
            read_tiled_info(&out).unwrap().sha1
        );
    }

    #[test]
    fn sixteen_bit_grey_and_decoded_whole_inputs() {
        // 16-bit grey PNG, written with the png crate.
        let (w, h) = (19u32, 11u32);
        let values: Vec<u16> = (0..w * h).map(|i| (i * 331 % 65536) as u16).collect();
        let path = scratch("g16.png");
        {
            let file = std::fs::File::create(&path).unwrap();
            let mut enc = png::Encoder::new(std::io::BufWriter::new(file), w, h);
            enc.set_color(png::ColorType::Grayscale);
            enc.set_depth(png::BitDepth::Sixteen);
            let mut wr = enc.write_header().unwrap();
            let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_be_bytes()).collect();
            wr.write_image_data(&bytes).unwrap();
        }
        let out = scratch("g16.exr");
        let pair = (MipFilter::Box, Wrap2::both(WrapMode::Clamp));
        let r = make(&path, &out, ColorSpace::Srgb, pair).unwrap();
        assert!(r.streamed);
        let whole = Image::load(&path, ColorSpace::Srgb).unwrap();
        assert_levels(&out, &MipMap::from_image(whole, pair.0, pair.1).unwrap());
        // TGA is decoded whole, then handed out in rows.
        let img = pattern(21, 13);
        let tga = scratch("p.tga");
        let bytes: Vec<u8> = img
            .texels()
            .iter()
            .flat_map(|c| c.to_array().map(|v| (v * 255.0).round() as u8))
            .collect();
        image::save_buffer(&tga, &bytes, 21, 13, image::ExtendedColorType::Rgba8).unwrap();
        let r = make(&tga, &out, ColorSpace::Linear, pair).unwrap();
        assert!(!r.streamed);
        assert_levels(&out, &MipMap::from_image(img, pair.0, pair.1).unwrap());
    }

    #[test]
    fn bad_inputs_are_errors_and_leave_no_file() {
        let img = pattern(64, 64);
        let png = scratch("cut.png");
        img.save_png(&png, ColorSpace::Linear).unwrap();
        let bytes = std::fs::read(&png).unwrap();
        std::fs::write(&png, &bytes[..bytes.len() / 2]).unwrap();
        let exr = scratch("cut.exr");
        img.save_exr(&exr).unwrap();
        let bytes = std::fs::read(&exr).unwrap();
        std::fs::write(&exr, &bytes[..bytes.len() * 2 / 3]).unwrap();
        let nan = scratch("nan.exr");
        let mut bad = img.clone();
        bad.texels_mut()[64 * 40 + 3] = Rgba::new(f32::NAN, 0.0, 0.0, 1.0);
        bad.save_exr(&nan).unwrap();
        let pair = (MipFilter::Box, Wrap2::both(WrapMode::Repeat));
        for (input, says) in [
            (&png, "truncated"),
            (&exr, "cut.exr"),
            (&nan, "(3, 40) is NaN"),
        ] {
            let out = scratch("never.exr");
            let e = maketx(
                input,
                &out,
                ColorSpace::Linear,
                pair,
                &TiledOptions::default(),
                &mut |_| {},
            )
            .unwrap_err()
            .to_string();
            assert!(e.contains(says), "{e}");
            assert!(!out.exists());
            let leftovers = std::fs::read_dir(out.parent().unwrap())
                .unwrap()
                .filter(|e| {
                    e.as_ref()
                        .unwrap()
                        .file_name()
                        .to_string_lossy()
                        .contains("never")
                })
                .count();
            assert_eq!(leftovers, 0);
        }
    }
}
