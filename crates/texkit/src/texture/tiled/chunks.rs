//! Where each tile of a tiled file lies and how a decoded block becomes
//! texels: what the tile cache keeps of an open file ([`ChunkIndex`]: one
//! positioned read and one decompression a tile) and the scratch rows that
//! turn a decoded block into RGBA texels ([`BlockRows`]).

use std::path::Path;

use exr::prelude::*;

use super::{info_of, parse_error, TiledInfo, GREY};
use crate::color::Rgba;
use crate::error::Result as TkResult;

/// Where every tile of a tiled file is: what the tile cache keeps of a file
/// it has opened, so a tile is one positioned read and one decompression.
pub(crate) struct ChunkIndex {
    pub(crate) info: TiledInfo,
    meta: exr::meta::MetaData,
    /// Per level, per tile (row-major): (file offset, byte length).
    chunks: Vec<Vec<(u64, u32)>>,
}

impl ChunkIndex {
    /// Reads the headers and offset tables of `file` (`bytes` long), which
    /// is the file at `path`; checks every offset is inside the file.
    pub(crate) fn read(path: &Path, file: &std::fs::File, bytes: u64) -> TkResult<ChunkIndex> {
        use exr::io::{PeekRead, Tracking};
        crate::limits::guard(path, "tiled OpenEXR", || {
            let mut read = PeekRead::new(Tracking::new(std::io::BufReader::new(file)));
            let meta = exr::meta::MetaData::read_from_buffered(&mut read, true)
                .and_then(|m| exr::meta::MetaData::validate(&m.headers, true).map(|_| m))
                .map_err(|e| parse_error(path, e))?;
            let info = info_of(path, &meta.headers)?;
            let header = &meta.headers[0];
            if (header.chunk_count as u64).saturating_mul(8) > bytes {
                return Err(parse_error(
                    path,
                    format!(
                        "it claims {} tiles, more than its {bytes} bytes can hold",
                        header.chunk_count
                    ),
                ));
            }
            let tables = exr::meta::MetaData::read_offset_tables(&mut read, &meta.headers)
                .map_err(|e| parse_error(path, e))?;
            let start = read.byte_position() as u64;
            let mut sorted: Vec<u64> = tables[0].clone();
            sorted.sort_unstable();
            let max_len = header.max_block_byte_size() as u64 + 64;
            let length = |at: u64| -> Option<u32> {
                let next = sorted.partition_point(|&o| o <= at);
                let end = sorted.get(next).copied().unwrap_or(bytes);
                let len = end.checked_sub(at)?.min(max_len);
                (at >= start && at < bytes).then_some(len as u32)
            };
            let mut chunks: Vec<Vec<(u64, u32)>> = (0..info.levels.len())
                .map(|k| {
                    let (tx, ty) = info.tiles(k);
                    vec![(0, 0); tx as usize * ty as usize]
                })
                .collect();
            for (tile, &at) in header.blocks_increasing_y_order().zip(&tables[0]) {
                let c = tile.location;
                let k = c.level_index.0;
                let Some(level) = chunks.get_mut(k).filter(|_| c.level_index.1 == k) else {
                    return Err(parse_error(
                        path,
                        format!("a tile of level {k}, beyond the chain"),
                    ));
                };
                let (tx, _) = info.tiles(k);
                let Some(len) = length(at) else {
                    return Err(parse_error(
                        path,
                        format!("level {k}: a tile offset ({at}) outside the file"),
                    ));
                };
                level[c.tile_index.1 * tx as usize + c.tile_index.0] = (at, len);
            }
            Ok(ChunkIndex { info, meta, chunks })
        })
    }

    /// The file offset and byte length of tile (tx, ty) of `level`.
    pub(crate) fn chunk(&self, level: usize, tx: u32, ty: u32) -> (u64, u32) {
        let (ntx, _) = self.info.tiles(level);
        self.chunks[level][(ty * ntx + tx) as usize]
    }

    /// Decodes tile (tx, ty) of `level` from its chunk's bytes into its
    /// texels, row-major, as wide as the tile is inside the level.
    pub(crate) fn decode(
        &self,
        bytes: &[u8],
        level: usize,
        (tx, ty): (u32, u32),
    ) -> TkResult<Vec<Rgba>> {
        let path = &self.info.path;
        let level_error = |e: exr::error::Error| parse_error(path, format!("level {level}: {e}"));
        let (w, h) = self.info.levels[level];
        let t = self.info.tile;
        let (x0, y0) = (tx * t, ty * t);
        let (tw, th) = ((w - x0).min(t), (h - y0).min(t));
        crate::limits::guard(path, "tiled OpenEXR", || {
            let chunk =
                exr::block::chunk::Chunk::read(&mut &bytes[..], &self.meta).map_err(level_error)?;
            let exr::block::chunk::CompressedBlock::Tile(ref b) = chunk.compressed_block else {
                return Err(parse_error(
                    path,
                    format!("level {level}: a chunk that is not a tile"),
                ));
            };
            if b.coordinates.tile_index != Vec2(tx as usize, ty as usize)
                || b.coordinates.level_index != Vec2(level, level)
            {
                return Err(parse_error(
                    path,
                    format!("level {level}: tile ({tx}, {ty}) holds another tile's data"),
                ));
            }
            let block = exr::block::UncompressedBlock::decompress_chunk(chunk, &self.meta, true)
                .map_err(level_error)?;
            let mut texels = vec![Rgba::TRANSPARENT; tw as usize * th as usize];
            let mut seen = 0usize;
            let mut outside = false;
            BlockRows::default()
                .put(
                    &self.info.slots,
                    &self.meta.headers[0],
                    &block,
                    (w, h),
                    |x, y, c| match (x.checked_sub(x0), y.checked_sub(y0)) {
                        (Some(i), Some(j)) if i < tw && j < th => {
                            texels[(j * tw + i) as usize] = c;
                            seen += 1;
                        }
                        _ => outside = true,
                    },
                )
                .map_err(level_error)?;
            if outside || seen != texels.len() {
                return Err(parse_error(
                    path,
                    format!(
                        "level {level}: tile ({tx}, {ty}) decodes to {seen} of its {} texels",
                        texels.len()
                    ),
                ));
            }
            Ok(texels)
        })
    }
}

/// Scratch rows for decoding blocks into texels.
#[derive(Default)]
pub(crate) struct BlockRows {
    row: Vec<f32>,
    pending: Vec<[f32; 4]>,
}

impl BlockRows {
    /// The texels of a decoded block of a `size` level to `put(x, y,
    /// texel)`, in the level's coordinates; a block reaching outside the
    /// level is an error.
    pub(crate) fn put(
        &mut self,
        slots: &[usize],
        header: &exr::meta::header::Header,
        block: &exr::block::UncompressedBlock,
        (w, h): (u32, u32),
        mut put: impl FnMut(u32, u32, Rgba),
    ) -> exr::error::UnitResult {
        let (row, pending) = (&mut self.row, &mut self.pending);
        for line in block.lines(&header.channels) {
            let at = line.location;
            let n = at.sample_count;
            if at.position.0 + n > w as usize || at.position.1 >= h as usize {
                return Err(exr::error::Error::Invalid(
                    "a tile outside its level".into(),
                ));
            }
            row.resize(n, 0.0);
            match header.channels.list[at.channel].sample_type {
                SampleType::F16 => {
                    for (o, v) in row.iter_mut().zip(line.read_samples::<f16>()) {
                        *o = v?.to_f32();
                    }
                }
                SampleType::F32 => line.read_samples_into_slice(row)?,
                SampleType::U32 => {
                    for (o, v) in row.iter_mut().zip(line.read_samples::<u32>()) {
                        *o = v? as f32;
                    }
                }
            }
            if at.channel == 0 {
                pending.clear();
                // Alpha is 1 where the file has none.
                pending.resize(n, [0.0, 0.0, 0.0, 1.0]);
            }
            let slot = slots[at.channel];
            for (p, v) in pending.iter_mut().zip(row.iter()) {
                if slot == GREY {
                    p[..3].fill(*v);
                } else {
                    p[slot] = *v;
                }
            }
            if at.channel + 1 == slots.len() {
                for (i, p) in pending.iter().enumerate() {
                    put(
                        (at.position.0 + i) as u32,
                        at.position.1 as u32,
                        Rgba::new(p[0], p[1], p[2], p[3]),
                    );
                }
            }
        }
        Ok(())
    }
}
