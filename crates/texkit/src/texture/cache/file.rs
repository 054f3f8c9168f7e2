//! One tiled file as the cache holds it: its chunk index (kept while the
//! file is known; 12 bytes a tile), the size and modification time it was
//! opened with, and which of its tiles were ever read (one bit a tile, for
//! the redundant-read count). File handles are separate ([`Handles`]), so
//! a file can be known without being open.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering::Relaxed};
use std::sync::{Arc, Mutex};
use std::time::SystemTime;

use crate::error::{Error, Result};
use crate::texture::tiled::ChunkIndex;

/// What identifies a file's contents without reading them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Stamp {
    bytes: u64,
    modified: Option<SystemTime>,
}

impl Stamp {
    pub(crate) fn of(meta: &std::fs::Metadata) -> Stamp {
        Stamp {
            bytes: meta.len(),
            modified: meta.modified().ok(),
        }
    }

    /// The stamp of the file at `path` now.
    pub(crate) fn now(path: &Path) -> Result<Stamp> {
        std::fs::metadata(path)
            .map(|m| Stamp::of(&m))
            .map_err(|e| Error::io(path, e))
    }
}

/// Tile coordinates are packed into one `u64` key: 24 bits of file id, 5
/// of level, 17 each of tile x and y.
pub(crate) const MAX_TILES_ACROSS: u32 = 1 << 17;
const MAX_FILES: u32 = 1 << 24;

/// The key of tile (tx, ty) of `level` of file `id`.
#[inline(always)]
pub(crate) fn tile_key(id: u32, level: usize, tx: u32, ty: u32) -> u64 {
    (u64::from(id) << 39) | ((level as u64) << 34) | (u64::from(tx) << 17) | u64::from(ty)
}

/// The file id of a key.
pub(crate) fn key_file(key: u64) -> u32 {
    (key >> 39) as u32
}

/// A tiled file the cache knows.
pub(crate) struct CachedFile {
    pub(crate) id: u32,
    pub(crate) index: ChunkIndex,
    pub(crate) stamp: Stamp,
    /// The first tile of each level in `ever_read`'s numbering.
    first_tile: Vec<usize>,
    tiles: usize,
    ever_read: Vec<AtomicU64>,
}

impl CachedFile {
    /// Opens `path` (a regular file), reads its index and closes it again.
    pub(crate) fn open(path: &Path, id: u32) -> Result<CachedFile> {
        if id >= MAX_FILES {
            return Err(Error::invalid(
                "texture cache",
                format!("more than {MAX_FILES} tiled files opened in this process"),
            ));
        }
        crate::limits::check_input(path)?;
        let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
        let meta = file.metadata().map_err(|e| Error::io(path, e))?;
        let index = ChunkIndex::read(path, &file, meta.len())?;
        let info = &index.info;
        if !info.tile.is_power_of_two() || info.tile < 8 || info.tile > 256 {
            return Err(Error::invalid(
                "texture",
                format!(
                    "{}: tiles of {t} x {t}; the tile cache reads square power-of-two tiles of 8 to 256 (remake it with `texkit maketx --tile 64`)",
                    path.display(),
                    t = info.tile
                ),
            ));
        }
        let (tx, ty) = info.tiles(0);
        if tx >= MAX_TILES_ACROSS || ty >= MAX_TILES_ACROSS || info.levels.len() > 32 {
            return Err(Error::invalid(
                "texture",
                format!(
                    "{}: {tx} x {ty} tiles; the tile cache takes fewer than {MAX_TILES_ACROSS} a side",
                    path.display()
                ),
            ));
        }
        let mut first_tile = Vec::with_capacity(info.levels.len());
        let mut total = 0usize;
        for k in 0..info.levels.len() {
            first_tile.push(total);
            let (a, b) = info.tiles(k);
            total += a as usize * b as usize;
        }
        Ok(CachedFile {
            id,
            stamp: Stamp::of(&meta),
            first_tile,
            tiles: total,
            ever_read: (0..total.div_ceil(64)).map(|_| AtomicU64::new(0)).collect(),
            index,
        })
    }

    pub(crate) fn path(&self) -> &Path {
        &self.index.info.path
    }

    /// Marks tile (tx, ty) of `level` read; whether it had been read before.
    pub(crate) fn mark_read(&self, level: usize, tx: u32, ty: u32) -> bool {
        let (ntx, _) = self.index.info.tiles(level);
        let n = self.first_tile[level] + (ty * ntx + tx) as usize;
        let bit = 1u64 << (n % 64);
        self.ever_read[n / 64].fetch_or(bit, Relaxed) & bit != 0
    }

    /// Bytes of the index and read bits, which the cache keeps per file.
    pub(crate) fn index_bytes(&self) -> usize {
        self.tiles * 12 + self.ever_read.len() * 8
    }
}

/// An open file handle, counted while it lives.
pub(crate) struct Handle {
    file: std::fs::File,
    open: Arc<AtomicUsize>,
}

impl Drop for Handle {
    fn drop(&mut self) {
        self.open.fetch_sub(1, Relaxed);
    }
}

impl Handle {
    /// Reads `buf.len()` bytes at `offset`, without a shared cursor, so
    /// threads read one handle at once.
    pub(crate) fn read_at(&self, buf: &mut [u8], offset: u64) -> std::io::Result<()> {
        #[cfg(unix)]
        {
            std::os::unix::fs::FileExt::read_exact_at(&self.file, buf, offset)
        }
        #[cfg(windows)]
        {
            let (mut done, mut buf) = (0u64, buf);
            while !buf.is_empty() {
                let n = std::os::windows::fs::FileExt::seek_read(&self.file, buf, offset + done)?;
                if n == 0 {
                    return Err(std::io::ErrorKind::UnexpectedEof.into());
                }
                done += n as u64;
                buf = &mut buf[n..];
            }
            Ok(())
        }
        #[cfg(not(any(unix, windows)))]
        {
            use std::io::{Read, Seek};
            let mut f = &self.file;
            f.seek(std::io::SeekFrom::Start(offset))?;
            f.read_exact(buf)
        }
    }
}

/// The open handles, at most `max_open` of them idle at once: opening one
/// more closes the least recently used idle handle. A handle in use by a
/// read is never closed under it, so the count can pass the bound only by
/// the reads in flight.
pub(crate) struct Handles {
    pool: Mutex<Vec<(u32, Arc<Handle>, u64)>>,
    tick: AtomicU64,
    pub(crate) open: Arc<AtomicUsize>,
    pub(crate) peak_open: AtomicUsize,
    pub(crate) opened: AtomicU64,
}

impl Handles {
    pub(crate) fn new() -> Handles {
        Handles {
            pool: Mutex::new(Vec::new()),
            tick: AtomicU64::new(0),
            open: Arc::new(AtomicUsize::new(0)),
            peak_open: AtomicUsize::new(0),
            opened: AtomicU64::new(0),
        }
    }

    /// A handle of `file`, opened (and checked against its stamp) if it is
    /// not open.
    pub(crate) fn get(&self, file: &CachedFile, max_open: usize) -> Result<Arc<Handle>> {
        let tick = self.tick.fetch_add(1, Relaxed);
        let mut pool = self.pool.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(e) = pool.iter_mut().find(|e| e.0 == file.id) {
            e.2 = tick;
            return Ok(e.1.clone());
        }
        while pool.len() >= max_open.max(1) {
            let idle = pool
                .iter()
                .enumerate()
                .filter(|(_, e)| Arc::strong_count(&e.1) == 1)
                .min_by_key(|(_, e)| e.2)
                .map(|(i, _)| i);
            match idle {
                Some(i) => drop(pool.swap_remove(i)),
                None => break,
            }
        }
        let path = file.path();
        let f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
        let meta = f.metadata().map_err(|e| Error::io(path, e))?;
        if Stamp::of(&meta) != file.stamp {
            return Err(changed(path));
        }
        let now = self.open.fetch_add(1, Relaxed) + 1;
        self.peak_open.fetch_max(now, Relaxed);
        self.opened.fetch_add(1, Relaxed);
        let h = Arc::new(Handle {
            file: f,
            open: self.open.clone(),
        });
        pool.push((file.id, h.clone(), tick));
        Ok(h)
    }

    /// Closes the handle of file `id`, if open and idle.
    pub(crate) fn close(&self, id: u32) {
        let mut pool = self.pool.lock().unwrap_or_else(|p| p.into_inner());
        pool.retain(|e| e.0 != id);
    }
}

/// The error for a file that changed on disk while cached.
pub(crate) fn changed(path: &Path) -> Error {
    Error::Tile {
        path: path.to_path_buf(),
        message: format!(
            "{}: changed on disk while cached (its size or modification time differs); its tiles were dropped, open it again",
            path.display()
        ),
    }
}

/// A tile error for `path`.
pub(crate) fn tile_error(path: PathBuf, message: String) -> Error {
    Error::Tile { path, message }
}
