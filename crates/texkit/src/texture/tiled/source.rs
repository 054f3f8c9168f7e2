//! Level 0 of a texture file read top to bottom, a band of rows at a time,
//! in linear light: what `texkit maketx` streams from.
//!
//! - PNG (not interlaced, 1 to 16 bits, any colour type): the `png`
//!   crate's row reader; a row at a time.
//! - OpenEXR of one layer, in scan lines or tiles (level 0 of a tiled file:
//!   the `image` crate writes single-level tiled files, mip-mapped files
//!   read their largest level): a block row at a time (a scan-line chunk,
//!   1 to 32 lines, or a row of tiles, decompressed in parallel), in
//!   increasing y through the offset table, whatever the file's line order.
//! - Everything else (JPEG, TGA, HDR, interlaced PNG, multi-layer or deep
//!   EXR): decoded whole, as `Texture2D::load` decodes it, then handed out
//!   in rows.
//!
//! Values are those of [`crate::image::decode_file`]: 8- and 16-bit colour
//! sRGB-decoded unless the space is linear, alpha as stored, float files as
//! stored; a grey file fills R, G and B; alpha is 1 where there is none.

use std::fs::File;
use std::io::{BufReader, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use super::{channel_slots, parse_error, BlockRows};
use crate::color::Rgba;
use crate::error::{Error as TkError, Result as TkResult};
use crate::image::{
    decode_file, decode_rgba16_texel, decode_rgba8_texel, png_error, ColorSpace, Decoded, Limits,
};

/// Level 0 of a texture, read top to bottom.
pub(crate) trait RowSource {
    /// Width and height in texels.
    fn size(&self) -> (u32, u32);
    /// Fills `out` (a whole number of rows) with the next rows.
    fn read_rows(&mut self, out: &mut [Rgba]) -> TkResult<()>;
    /// Whether it reads the file a band at a time (not decoded whole).
    fn streams(&self) -> bool {
        true
    }
}

/// The rows of the image file at `path`, streamed where its format allows.
pub(crate) fn open_rows(path: &Path, space: ColorSpace) -> TkResult<Box<dyn RowSource>> {
    crate::limits::check_regular_file(path)?;
    let mut magic = [0u8; 8];
    {
        use std::io::Read;
        let mut f = File::open(path).map_err(|e| TkError::io(path, e))?;
        let n = f.read(&mut magic).map_err(|e| TkError::io(path, e))?;
        magic[n..].fill(0);
    }
    if magic == *b"\x89PNG\r\n\x1a\n" {
        if let Some(rows) = PngRows::open(path, space)? {
            return Ok(Box::new(rows));
        }
    } else if magic[..4] == [0x76, 0x2f, 0x31, 0x01] {
        if let Some(rows) = ExrRows::open(path)? {
            return Ok(Box::new(rows));
        }
    }
    WholeRows::open(path, space).map(|r| Box::new(r) as Box<dyn RowSource>)
}

fn decode_error(path: &Path, message: impl std::fmt::Display) -> TkError {
    TkError::Decode {
        path: path.to_path_buf(),
        message: message.to_string(),
    }
}

/// A PNG, a row at a time.
struct PngRows {
    path: PathBuf,
    reader: png::Reader<BufReader<File>>,
    size: (u32, u32),
    color: png::ColorType,
    sixteen: bool,
    space: ColorSpace,
}

impl PngRows {
    /// The PNG's row reader, or `None` for an interlaced PNG (its rows come
    /// in seven passes, so it is decoded whole).
    fn open(path: &Path, space: ColorSpace) -> TkResult<Option<PngRows>> {
        let file = File::open(path).map_err(|e| TkError::io(path, e))?;
        let mut decoder = png::Decoder::new(BufReader::new(file));
        // Palettes, low bit depths and tRNS expand to 8-bit grey or RGB(A).
        decoder.set_transformations(png::Transformations::EXPAND);
        let reader = decoder.read_info().map_err(|e| png_error(path, e))?;
        let info = reader.info();
        if info.interlaced {
            return Ok(None);
        }
        let size = (info.width, info.height);
        Limits::DEFAULT.check(&path.display().to_string(), size.0.into(), size.1.into())?;
        let (color, depth) = reader.output_color_type();
        Ok(Some(PngRows {
            path: path.to_path_buf(),
            reader,
            size,
            color,
            sixteen: depth == png::BitDepth::Sixteen,
            space,
        }))
    }
}

impl RowSource for PngRows {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn read_rows(&mut self, out: &mut [Rgba]) -> TkResult<()> {
        let w = self.size.0 as usize;
        let channels = self.color.samples();
        for dst in out.chunks_mut(w) {
            let row = self
                .reader
                .next_row()
                .map_err(|e| png_error(&self.path, e))?
                .ok_or_else(|| {
                    decode_error(
                        &self.path,
                        "the file is truncated (it ends before the image does)",
                    )
                })?;
            let data = row.data();
            let bytes = if self.sixteen { 2 } else { 1 };
            if data.len() < w * channels * bytes {
                return Err(decode_error(&self.path, "a row shorter than the image"));
            }
            for (i, o) in dst.iter_mut().enumerate() {
                let s = |c: usize| -> u16 {
                    let k = (i * channels + c) * bytes;
                    if self.sixteen {
                        u16::from_be_bytes([data[k], data[k + 1]])
                    } else {
                        u16::from(data[k])
                    }
                };
                let full = if self.sixteen { u16::MAX } else { 255 };
                let t = match channels {
                    1 => [s(0), s(0), s(0), full],
                    2 => [s(0), s(0), s(0), s(1)],
                    3 => [s(0), s(1), s(2), full],
                    _ => [s(0), s(1), s(2), s(3)],
                };
                *o = if self.sixteen {
                    decode_rgba16_texel(t, self.space)
                } else {
                    decode_rgba8_texel(t.map(|c| c as u8), self.space)
                };
            }
        }
        Ok(())
    }
}

/// An OpenEXR file, a block row at a time.
struct ExrRows {
    path: PathBuf,
    file: BufReader<File>,
    meta: exr::meta::MetaData,
    offsets: Vec<u64>,
    slots: Vec<usize>,
    size: (u32, u32),
    /// Chunks read so far, and how many make a block row.
    next_chunk: usize,
    per_row: usize,
    /// Decoded rows not handed out yet, and the first one's y.
    rows: Vec<Rgba>,
    rows_y: u32,
    decoder: BlockRows,
}

impl ExrRows {
    /// The file's chunk reader, or `None` when it is not one flat layer
    /// (then it is decoded whole).
    fn open(path: &Path) -> TkResult<Option<ExrRows>> {
        use exr::io::{PeekRead, Tracking};
        let file = File::open(path).map_err(|e| TkError::io(path, e))?;
        let bytes = file.metadata().map_err(|e| TkError::io(path, e))?.len();
        crate::limits::guard(path, "OpenEXR", || {
            let mut read = PeekRead::new(Tracking::new(BufReader::new(&file)));
            let meta = exr::meta::MetaData::read_from_buffered(&mut read, true)
                .and_then(|m| exr::meta::MetaData::validate(&m.headers, true).map(|_| m))
                .map_err(|e| parse_error(path, e))?;
            let [header] = &meta.headers[..] else {
                return Ok(None);
            };
            if header.deep {
                return Ok(None);
            }
            let size = (header.layer_size.0 as u32, header.layer_size.1 as u32);
            // Level 0's tiles come first in the offset table, row by row.
            let per_row = match header.blocks {
                exr::meta::BlockDescription::Tiles(t) => size.0.div_ceil(t.tile_size.0 as u32),
                exr::meta::BlockDescription::ScanLines => 1,
            } as usize;
            Limits::DEFAULT.check(&path.display().to_string(), size.0.into(), size.1.into())?;
            let slots = channel_slots(path, header)?;
            if (header.chunk_count as u64).saturating_mul(8) > bytes {
                return Err(parse_error(
                    path,
                    format!(
                        "it claims {} chunks, more than its {bytes} bytes can hold",
                        header.chunk_count
                    ),
                ));
            }
            let mut offsets = exr::meta::MetaData::read_offset_tables(&mut read, &meta.headers)
                .map_err(|e| parse_error(path, e))?;
            Ok(Some(ExrRows {
                path: path.to_path_buf(),
                file: BufReader::new(file.try_clone().map_err(|e| TkError::io(path, e))?),
                offsets: offsets.remove(0),
                meta,
                slots,
                size,
                next_chunk: 0,
                per_row,
                rows: Vec::new(),
                rows_y: 0,
                decoder: BlockRows::default(),
            }))
        })
    }

    /// Decodes the next block row into `rows` (after the rows still there).
    fn decode_next(&mut self) -> TkResult<()> {
        let path = self.path.clone();
        let (w, h) = self.size;
        let y = self.rows_y + (self.rows.len() / w as usize) as u32;
        let Some(at) = self
            .offsets
            .get(self.next_chunk..self.next_chunk + self.per_row)
        else {
            return Err(parse_error(
                &path,
                format!("line {y}: it ends before its height"),
            ));
        };
        self.next_chunk += self.per_row;
        let (file, meta, slots) = (&mut self.file, &self.meta, &self.slots);
        let err = |e: exr::error::Error| parse_error(&path, format!("line {y}: {e}"));
        let blocks = crate::limits::guard(&path, "OpenEXR", || {
            let mut chunks = Vec::with_capacity(at.len());
            for &offset in at {
                file.seek(SeekFrom::Start(offset))
                    .map_err(|e| TkError::io(&path, e))?;
                chunks.push(exr::block::chunk::Chunk::read(file, meta).map_err(err)?);
            }
            chunks
                .into_par_iter()
                .map(|c| exr::block::UncompressedBlock::decompress_chunk(c, meta, true))
                .collect::<exr::error::Result<Vec<_>>>()
                .map_err(err)
        })?;
        let n = blocks.first().map_or(0, |b| b.index.pixel_size.1 as u32);
        if blocks
            .iter()
            .any(|b| b.index.pixel_position.1 as u32 != y || b.index.pixel_size.1 as u32 != n)
            || n == 0
            || y + n > h
        {
            return Err(parse_error(
                &path,
                format!("line {y}: a block of other lines"),
            ));
        }
        let start = self.rows.len();
        self.rows
            .resize(start + (n * w) as usize, Rgba::new(0.0, 0.0, 0.0, 1.0));
        let (rows, decoder) = (&mut self.rows, &mut self.decoder);
        let mut seen = 0usize;
        for block in &blocks {
            decoder
                .put(slots, &meta.headers[0], block, (w, h), |x, yy, c| {
                    if let Some(t) = rows.get_mut(start + ((yy - y) * w + x) as usize) {
                        *t = c;
                        seen += 1;
                    }
                })
                .map_err(err)?;
        }
        if seen != (n * w) as usize {
            return Err(parse_error(
                &path,
                format!("lines {y} to {}: {seen} of {} texels", y + n, n * w),
            ));
        }
        Ok(())
    }
}

impl RowSource for ExrRows {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn read_rows(&mut self, out: &mut [Rgba]) -> TkResult<()> {
        let w = self.size.0 as usize;
        while self.rows.len() < out.len() {
            self.decode_next()?;
        }
        out.copy_from_slice(&self.rows[..out.len()]);
        self.rows.drain(..out.len());
        let n = (out.len() / w) as u32;
        self.rows_y += n;
        Ok(())
    }
}

/// A file decoded whole, handed out in rows.
struct WholeRows {
    decoded: Decoded,
    space: ColorSpace,
    size: (u32, u32),
    y: u32,
}

impl WholeRows {
    fn open(path: &Path, space: ColorSpace) -> TkResult<WholeRows> {
        let decoded = decode_file(path, space, &Limits::DEFAULT)?;
        let size = match &decoded {
            Decoded::Rgba8(i) => (i.width(), i.height()),
            Decoded::Float(i) => (i.width(), i.height()),
        };
        Ok(WholeRows {
            decoded,
            space,
            size,
            y: 0,
        })
    }
}

impl RowSource for WholeRows {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn streams(&self) -> bool {
        false
    }

    fn read_rows(&mut self, out: &mut [Rgba]) -> TkResult<()> {
        let w = self.size.0 as usize;
        let start = self.y as usize * w;
        match &self.decoded {
            Decoded::Rgba8(i) => {
                for (o, &t) in out.iter_mut().zip(&i.texels()[start..]) {
                    *o = decode_rgba8_texel(t, self.space);
                }
            }
            Decoded::Float(i) => out.copy_from_slice(&i.texels()[start..start + out.len()]),
        }
        self.y += (out.len() / w) as u32;
        Ok(())
    }
}
