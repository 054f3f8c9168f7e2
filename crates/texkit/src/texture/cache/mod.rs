//! The tile cache: textures larger than memory, in the manner of
//! OpenImageIO's ImageCache and TextureSystem (Gritz, "OpenImageIO
//! TextureSystem", and the seed's section 4.2 for the pyramid it serves).
//!
//! A [`TextureSystem`] opens tiled, mip-mapped files ([`super::tiled`],
//! made by `texkit maketx`) by name and keeps only the tiles lookups touch,
//! under a memory budget. Parameters ([`CacheOptions`]) and defaults:
//!
//! - `max_memory`: 1024 MiB of decoded tiles (f32 RGBA, 64 KiB a 64 x 64
//!   tile). Every tile alive counts, including one a lookup still holds
//!   after eviction, so the peak is the budget plus at most the tiles
//!   being loaded at that moment (one a thread). A budget below four tiles
//!   a thread is refused, naming the minimum.
//! - `max_open_files`: 100 file handles; opening one more closes the least
//!   recently used idle one. A file's index (offset table, 12 bytes a
//!   tile) stays while the file is known.
//! - `on_missing`: `error` (a tile that cannot be read fails the lookup,
//!   naming file and level) or `border` (its texels read as the border
//!   colour, and are counted).
//!
//! The hot path takes no global lock: tiles live in 64 shards, each a
//! mutex over a hash map and a clock ring; a lookup first asks its
//! thread's micro-cache (the last two tiles it read), then one shard.
//! Eviction is the clock (second chance) over the shards in turn: a tile
//! used since the hand last passed is spared once, so nothing is pinned.
//! Two threads missing the same tile wait for one read.
//!
//! Lookups through the cache run the scalar definitions
//! (`texture/lookup.rs` and the technique files) reading texels through
//! `texel::Grid`: the same results as an in-memory texture of the
//! same texels on the portable path, bit for bit (the AVX2 forms agree
//! with those to 1e-6, aniso 1e-4). An untiled image is read through a
//! tiled copy made once (`texture/untiled.rs`).

mod file;
mod pyramid;
pub mod udim;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering::Relaxed};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Instant;

use file::{key_file, tile_key, CachedFile, Handles, Stamp};
pub(crate) use pyramid::{with_micro, CachedPyramid};

use super::wrap::{Wrap2, WrapMode};
use crate::color::Rgba;
use crate::error::{Error, Result};
use crate::names::names;

/// What a tile that cannot be read gives.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum OnMissing {
    /// The lookup fails with the file, level and cause.
    #[default]
    Error,
    /// Its texels read as the border colour (counted in the statistics).
    Border,
}

names!(OnMissing, "on-missing policy", { Error => "error", Border => "border" });

/// The budget and policies of a [`TextureSystem`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CacheOptions {
    /// Bytes of decoded tiles to keep (default 1024 MiB).
    pub max_memory: usize,
    /// File handles to keep open (default 100).
    pub max_open_files: usize,
    /// What an unreadable tile gives (default `error`).
    pub on_missing: OnMissing,
}

impl Default for CacheOptions {
    fn default() -> Self {
        CacheOptions {
            max_memory: 1024 << 20,
            max_open_files: 100,
            on_missing: OnMissing::Error,
        }
    }
}

/// The environment variable naming the folder of untiled images' tiled
/// copies.
pub const TX_CACHE_ENV: &str = "TEXKIT_TX_CACHE";

/// The folder of untiled images' tiled copies when the cache names none
/// ([`TextureSystem::set_tx_dir`]; see [`untiled`](super::untiled)).
#[must_use]
pub fn default_tx_dir() -> PathBuf {
    let var = |k: &str| {
        std::env::var_os(k)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    var(TX_CACHE_ENV)
        .or_else(|| var("XDG_CACHE_HOME").map(|d| d.join("texkit/tx")))
        .or_else(|| var("HOME").map(|d| d.join(".cache/texkit/tx")))
        .unwrap_or_else(|| std::env::temp_dir().join("texkit-tx"))
}

/// Tiles a thread may hold besides the cache's own (its micro-cache and
/// the one it loads), plus one to load into: the minimum budget is this
/// many tiles a thread.
const TILES_PER_THREAD: usize = 4;
const SHARDS: usize = 64;

/// The smallest budget for tiles of `tile` x `tile` texels on `threads`
/// threads.
#[must_use]
pub fn min_budget(tile: u32, threads: usize) -> usize {
    TILES_PER_THREAD * threads.max(1) * tile_bytes(tile, tile)
}

fn tile_bytes(w: u32, h: u32) -> usize {
    w as usize * h as usize * std::mem::size_of::<Rgba>()
}

/// What the cache has done since it was made (or [`TextureSystem::reset_stats`]).
#[derive(Clone, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct CacheStats {
    /// Tiles read from files.
    pub tiles_read: u64,
    /// Compressed bytes read from files.
    pub bytes_read: u64,
    /// Tile requests that found the tile in the cache (micro-cache hits
    /// not included).
    pub hits: u64,
    /// Tile requests that had to read it.
    pub misses: u64,
    /// Texel reads served by a thread's micro-cache.
    pub micro_hits: u64,
    /// Tiles read again after an eviction.
    pub redundant_tiles: u64,
    /// Their compressed bytes.
    pub redundant_bytes: u64,
    /// Tiles evicted.
    pub evictions: u64,
    /// Tiles that could not be read.
    pub failed_tiles: u64,
    /// Bytes of decoded tiles alive now.
    pub cache_bytes: usize,
    /// The most bytes of decoded tiles alive at once.
    pub peak_cache_bytes: usize,
    /// Bytes of the files' indices (offset tables and read bits).
    pub index_bytes: usize,
    /// The budget.
    pub budget_bytes: usize,
    /// Files known.
    pub files: usize,
    /// Handles open now.
    pub open_files: usize,
    /// The most handles open at once.
    pub peak_open_files: usize,
    /// Times a file was opened.
    pub file_opens: u64,
    /// Seconds spent reading and decoding tiles, summed over threads.
    pub io_seconds: f64,
    /// Untiled images opened (each read through a tiled copy).
    pub untiled_images: u64,
    /// Of those, the ones decoded and written as a tiled copy by this
    /// cache (the others found their copy made before).
    pub untiled_converted: u64,
}

impl CacheStats {
    /// hits / (hits + misses), 1 when nothing was asked.
    #[must_use]
    pub fn hit_rate(&self) -> f64 {
        let asked = self.hits + self.misses;
        if asked == 0 {
            1.0
        } else {
            self.hits as f64 / asked as f64
        }
    }

    /// Each figure as (name, value), in the order `--stats` prints them
    /// (Python's `TextureSystem.stats()` has the same keys).
    #[must_use]
    pub fn entries(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("tiles_read", self.tiles_read as f64),
            ("bytes_read", self.bytes_read as f64),
            ("hits", self.hits as f64),
            ("misses", self.misses as f64),
            ("hit_rate", self.hit_rate()),
            ("micro_hits", self.micro_hits as f64),
            ("redundant_tiles", self.redundant_tiles as f64),
            ("redundant_bytes", self.redundant_bytes as f64),
            ("evictions", self.evictions as f64),
            ("failed_tiles", self.failed_tiles as f64),
            ("cache_bytes", self.cache_bytes as f64),
            ("peak_cache_bytes", self.peak_cache_bytes as f64),
            ("index_bytes", self.index_bytes as f64),
            ("budget_bytes", self.budget_bytes as f64),
            ("files", self.files as f64),
            ("open_files", self.open_files as f64),
            ("peak_open_files", self.peak_open_files as f64),
            ("file_opens", self.file_opens as f64),
            ("io_seconds", self.io_seconds),
            ("untiled_images", self.untiled_images as f64),
            ("untiled_converted", self.untiled_converted as f64),
        ]
    }
}

impl std::fmt::Display for CacheStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mb = |b: f64| b / f64::from(1 << 20);
        write!(
            f,
            "texture cache: {} tiles read ({:.1} MB), hit rate {:.2}%, {} redundant ({:.1} MB), {} evicted, {} failed; peak {:.3} of {:.3} MB, index {:.3} MB; {} files ({} untiled, {} converted), peak {} open, {} opens; {:.3} s in I/O",
            self.tiles_read,
            mb(self.bytes_read as f64),
            100.0 * self.hit_rate(),
            self.redundant_tiles,
            mb(self.redundant_bytes as f64),
            self.evictions,
            self.failed_tiles,
            mb(self.peak_cache_bytes as f64),
            mb(self.budget_bytes as f64),
            mb(self.index_bytes as f64),
            self.files,
            self.untiled_images,
            self.untiled_converted,
            self.peak_open_files,
            self.file_opens,
            self.io_seconds
        )
    }
}

/// A decoded tile, its bytes counted while it lives.
pub(crate) struct Tile {
    pub(crate) texels: Vec<Rgba>,
    pub(crate) width: u32,
    live: Arc<AtomicUsize>,
}

impl Drop for Tile {
    fn drop(&mut self) {
        self.live
            .fetch_sub(self.texels.len() * std::mem::size_of::<Rgba>(), Relaxed);
    }
}

/// A tile, or why it could not be read.
pub(crate) type Loaded = std::result::Result<Arc<Tile>, Arc<str>>;

struct Slot {
    key: u64,
    cell: Arc<OnceLock<Loaded>>,
    used: bool,
}

/// One shard: the map from key to slot and the clock ring over the slots.
#[derive(Default)]
struct Shard {
    map: HashMap<u64, usize>,
    slots: Vec<Slot>,
    hand: usize,
}

impl Shard {
    fn remove(&mut self, i: usize) -> Slot {
        let slot = self.slots.swap_remove(i);
        self.map.remove(&slot.key);
        if let Some(moved) = self.slots.get(i) {
            self.map.insert(moved.key, i);
        }
        slot
    }

    /// The clock: the first loaded tile not used since the hand last
    /// passed it, taken out (spared tiles lose their mark).
    fn evict(&mut self) -> Option<Slot> {
        for _ in 0..2 * self.slots.len() {
            if self.hand >= self.slots.len() {
                self.hand = 0;
            }
            let s = &mut self.slots[self.hand];
            if s.used {
                s.used = false;
            } else if s.cell.get().is_some() {
                return Some(self.remove(self.hand));
            }
            self.hand += 1;
        }
        None
    }
}

#[derive(Default)]
struct Counters {
    tiles_read: AtomicU64,
    bytes_read: AtomicU64,
    hits: AtomicU64,
    misses: AtomicU64,
    micro_hits: AtomicU64,
    redundant_tiles: AtomicU64,
    redundant_bytes: AtomicU64,
    evictions: AtomicU64,
    failed: AtomicU64,
    io_nanos: AtomicU64,
    peak: AtomicUsize,
    untiled: AtomicU64,
    converted: AtomicU64,
}

pub(crate) struct Inner {
    budget: AtomicUsize,
    max_open: AtomicUsize,
    on_missing: Mutex<OnMissing>,
    files: Mutex<HashMap<PathBuf, Arc<CachedFile>>>,
    shards: Vec<Mutex<Shard>>,
    hand: AtomicUsize,
    handles: Handles,
    live: Arc<AtomicUsize>,
    counters: Counters,
    /// Where untiled images' tiled copies go (`None`: the default folder).
    tx_dir: Mutex<Option<PathBuf>>,
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// Opens tiled textures by file name and keeps their tiles in use under a
/// memory budget. Cloning shares the cache.
#[derive(Clone)]
pub struct TextureSystem {
    inner: Arc<Inner>,
}

impl std::fmt::Debug for TextureSystem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TextureSystem")
            .field("budget", &self.inner.budget.load(Relaxed))
            .field("max_open_files", &self.inner.max_open.load(Relaxed))
            .finish_non_exhaustive()
    }
}

impl Default for TextureSystem {
    fn default() -> Self {
        TextureSystem::new(CacheOptions::default()).expect("the default budget is valid")
    }
}

impl TextureSystem {
    /// A cache with these options; a budget below [`min_budget`] for the
    /// smallest tiles (8 x 8) on this process's threads is an error naming
    /// it, and so is opening a file whose tiles need more.
    pub fn new(options: CacheOptions) -> Result<TextureSystem> {
        let ts = TextureSystem {
            inner: Arc::new(Inner {
                budget: AtomicUsize::new(0),
                max_open: AtomicUsize::new(1),
                on_missing: Mutex::new(options.on_missing),
                files: Mutex::new(HashMap::new()),
                shards: (0..SHARDS).map(|_| Mutex::default()).collect(),
                hand: AtomicUsize::new(0),
                handles: Handles::new(),
                live: Arc::new(AtomicUsize::new(0)),
                counters: Counters::default(),
                tx_dir: Mutex::new(None),
            }),
        };
        ts.set_options(options)?;
        Ok(ts)
    }

    /// Changes the budget and policies; tiles over a smaller budget are
    /// evicted as new ones are read.
    pub fn set_options(&self, options: CacheOptions) -> Result<()> {
        let threads = rayon::current_num_threads();
        // The largest tiles of the files already open set the minimum.
        let tile = lock(&self.inner.files)
            .values()
            .map(|f| f.index.info.tile)
            .fold(8, u32::max);
        let min = min_budget(tile, threads);
        if options.max_memory < min {
            return Err(Error::invalid(
                "texture cache budget",
                format!(
                    "{:.3} MB is below the minimum of {:.3} MB for {tile} x {tile} tiles on {threads} threads ({TILES_PER_THREAD} tiles a thread; 64 x 64 tiles need {:.3} MB)",
                    options.max_memory as f64 / f64::from(1 << 20),
                    min as f64 / f64::from(1 << 20),
                    min_budget(64, threads) as f64 / f64::from(1 << 20)
                ),
            ));
        }
        if options.max_open_files == 0 {
            return Err(Error::invalid(
                "max_open_files",
                "0; at least one file must be open to read a tile",
            ));
        }
        self.inner.budget.store(options.max_memory, Relaxed);
        self.inner.max_open.store(options.max_open_files, Relaxed);
        *lock(&self.inner.on_missing) = options.on_missing;
        Ok(())
    }

    /// The options in force.
    #[must_use]
    pub fn options(&self) -> CacheOptions {
        CacheOptions {
            max_memory: self.inner.budget.load(Relaxed),
            max_open_files: self.inner.max_open.load(Relaxed),
            on_missing: *lock(&self.inner.on_missing),
        }
    }

    /// The pyramid at `path`, a tiled file or a UDIM set of them, and the
    /// wrap modes it reads with: what [`TextureSystem::open`] makes a
    /// texture of (`untiled.rs`, above the pyramid). `tiled(p)` is the
    /// tiled file to read for file `p` (an untiled image's copy).
    pub(crate) fn open_pyramid(
        &self,
        path: &Path,
        tiled: &dyn Fn(&Path) -> Result<PathBuf>,
    ) -> Result<(CachedPyramid, Wrap2)> {
        Ok(if udim::is_udim(path) {
            let (found, cols, rows) = udim::find_tiles(path)?;
            let mut files = vec![None; (cols * rows) as usize];
            for (u, v, p) in found {
                files[(v * cols + u) as usize] = Some(self.file(&tiled(&p)?)?);
            }
            let wrap = Wrap2::both(WrapMode::Border);
            (
                CachedPyramid::new(self.clone(), path, files, (cols, rows))?,
                wrap,
            )
        } else {
            let file = self.file(&tiled(path)?)?;
            let wrap = file.index.info.wrap;
            (
                CachedPyramid::new(self.clone(), path, vec![Some(file)], (1, 1))?,
                wrap,
            )
        })
    }

    fn file(&self, path: &Path) -> Result<Arc<CachedFile>> {
        let key = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
        let known = lock(&self.inner.files).get(&key).cloned();
        if let Some(f) = known {
            if Stamp::now(path)? == f.stamp {
                return Ok(f);
            }
            self.drop_file(&key, f.id);
        }
        // Ids are unique in the process: a thread's micro-cache serves
        // every cache's textures.
        static NEXT_ID: AtomicUsize = AtomicUsize::new(0);
        let id = u32::try_from(NEXT_ID.fetch_add(1, Relaxed)).unwrap_or(u32::MAX);
        let f = Arc::new(CachedFile::open(path, id)?);
        let t = f.index.info.tile;
        let threads = rayon::current_num_threads();
        let min = min_budget(t, threads);
        let budget = self.inner.budget.load(Relaxed);
        if budget < min {
            return Err(Error::invalid(
                "texture cache budget",
                format!(
                    "{}: its {t} x {t} tiles need a budget of at least {:.3} MB on {threads} threads, not {:.3} MB",
                    path.display(),
                    min as f64 / f64::from(1 << 20),
                    budget as f64 / f64::from(1 << 20)
                ),
            ));
        }
        lock(&self.inner.files).insert(key, f.clone());
        Ok(f)
    }

    /// Forgets `path`: its tiles are dropped and its handle closed; the
    /// next lookup reads it again. Unknown paths are ignored.
    pub fn invalidate(&self, path: &Path) {
        let key = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
        let known = lock(&self.inner.files).get(&key).map(|f| f.id);
        if let Some(id) = known {
            self.drop_file(&key, id);
        }
    }

    fn drop_file(&self, key: &Path, id: u32) {
        lock(&self.inner.files).remove(key);
        for shard in &self.inner.shards {
            let mut s = lock(shard);
            let mut i = 0;
            while i < s.slots.len() {
                if key_file(s.slots[i].key) == id {
                    s.remove(i);
                } else {
                    i += 1;
                }
            }
        }
        self.inner.handles.close(id);
    }

    /// The statistics so far.
    #[must_use]
    pub fn stats(&self) -> CacheStats {
        let c = &self.inner.counters;
        let files = lock(&self.inner.files);
        CacheStats {
            tiles_read: c.tiles_read.load(Relaxed),
            bytes_read: c.bytes_read.load(Relaxed),
            hits: c.hits.load(Relaxed),
            misses: c.misses.load(Relaxed),
            micro_hits: c.micro_hits.load(Relaxed),
            redundant_tiles: c.redundant_tiles.load(Relaxed),
            redundant_bytes: c.redundant_bytes.load(Relaxed),
            evictions: c.evictions.load(Relaxed),
            failed_tiles: c.failed.load(Relaxed),
            cache_bytes: self.inner.live.load(Relaxed),
            peak_cache_bytes: c.peak.load(Relaxed),
            index_bytes: files.values().map(|f| f.index_bytes()).sum(),
            budget_bytes: self.inner.budget.load(Relaxed),
            files: files.len(),
            open_files: self.inner.handles.open.load(Relaxed),
            peak_open_files: self.inner.handles.peak_open.load(Relaxed),
            file_opens: self.inner.handles.opened.load(Relaxed),
            io_seconds: c.io_nanos.load(Relaxed) as f64 * 1e-9,
            untiled_images: c.untiled.load(Relaxed),
            untiled_converted: c.converted.load(Relaxed),
        }
    }

    /// Sets the folder where untiled images' tiled copies go (by default
    /// `TEXKIT_TX_CACHE` or the user's cache folder; see
    /// [`untiled`](super::untiled)).
    pub fn set_tx_dir(&self, dir: impl Into<PathBuf>) {
        *lock(&self.inner.tx_dir) = Some(dir.into());
    }

    /// The folder of untiled images' tiled copies.
    #[must_use]
    pub fn tx_dir(&self) -> PathBuf {
        lock(&self.inner.tx_dir)
            .clone()
            .unwrap_or_else(default_tx_dir)
    }

    /// Counts an untiled image opened, and whether it was converted now.
    pub(crate) fn count_untiled(&self, converted: bool) {
        let c = &self.inner.counters;
        c.untiled.fetch_add(1, Relaxed);
        c.converted.fetch_add(u64::from(converted), Relaxed);
    }

    /// Drops every tile (the files stay known) and zeroes the statistics.
    pub fn clear(&self) {
        for shard in &self.inner.shards {
            *lock(shard) = Shard::default();
        }
        self.reset_stats();
    }

    /// Zeroes the statistics; the peaks restart from what is alive now.
    pub fn reset_stats(&self) {
        let c = &self.inner.counters;
        for a in [
            &c.tiles_read,
            &c.bytes_read,
            &c.hits,
            &c.misses,
            &c.micro_hits,
            &c.redundant_tiles,
            &c.redundant_bytes,
            &c.evictions,
            &c.failed,
            &c.io_nanos,
            &c.untiled,
            &c.converted,
        ] {
            a.store(0, Relaxed);
        }
        c.peak.store(self.inner.live.load(Relaxed), Relaxed);
        let h = &self.inner.handles;
        h.peak_open.store(h.open.load(Relaxed), Relaxed);
        h.opened.store(0, Relaxed);
    }

    /// Tile (tx, ty) of `level` of `file`, from the cache or read.
    pub(crate) fn tile(&self, file: &CachedFile, level: usize, tx: u32, ty: u32) -> Loaded {
        let inner = &*self.inner;
        let key = tile_key(file.id, level, tx, ty);
        // Fibonacci hashing spreads neighbouring tiles over the shards.
        let shard = &inner.shards[(key.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 58) as usize];
        let cell = {
            let mut s = lock(shard);
            if let Some(&i) = s.map.get(&key) {
                inner.counters.hits.fetch_add(1, Relaxed);
                s.slots[i].used = true;
                s.slots[i].cell.clone()
            } else {
                inner.counters.misses.fetch_add(1, Relaxed);
                let cell = Arc::new(OnceLock::new());
                let i = s.slots.len();
                s.slots.push(Slot {
                    key,
                    cell: cell.clone(),
                    used: true,
                });
                s.map.insert(key, i);
                cell
            }
        };
        cell.get_or_init(|| self.read(file, level, tx, ty)).clone()
    }

    /// Evicts until `need` more bytes fit the budget, or nothing is left
    /// to evict (every tile alive is held by a lookup).
    fn make_room(&self, need: usize) {
        let inner = &*self.inner;
        let budget = inner.budget.load(Relaxed);
        'room: while inner.live.load(Relaxed) + need > budget {
            let start = inner.hand.fetch_add(1, Relaxed);
            for k in 0..SHARDS {
                let evicted = lock(&inner.shards[(start + k) % SHARDS]).evict();
                if let Some(slot) = evicted {
                    inner.counters.evictions.fetch_add(1, Relaxed);
                    drop(slot);
                    continue 'room;
                }
            }
            break;
        }
    }

    fn read(&self, file: &CachedFile, level: usize, tx: u32, ty: u32) -> Loaded {
        let inner = &*self.inner;
        let (w, h) = file.index.info.levels[level];
        let t = file.index.info.tile;
        let (tw, th) = ((w - tx * t).min(t), (h - ty * t).min(t));
        let need = tile_bytes(tw, th);
        self.make_room(need);
        let now = inner.live.fetch_add(need, Relaxed) + need;
        inner.counters.peak.fetch_max(now, Relaxed);
        let start = Instant::now();
        let (offset, len) = file.index.chunk(level, tx, ty);
        let texels = inner
            .handles
            .get(file, inner.max_open.load(Relaxed))
            .and_then(|handle| {
                let mut bytes = vec![0u8; len as usize];
                handle
                    .read_at(&mut bytes, offset)
                    .map_err(|e| Error::io(file.path(), e))?;
                file.index.decode(&bytes, level, (tx, ty))
            });
        inner
            .counters
            .io_nanos
            .fetch_add(start.elapsed().as_nanos() as u64, Relaxed);
        match texels {
            Ok(texels) => {
                let c = &inner.counters;
                c.tiles_read.fetch_add(1, Relaxed);
                c.bytes_read.fetch_add(u64::from(len), Relaxed);
                if file.mark_read(level, tx, ty) {
                    c.redundant_tiles.fetch_add(1, Relaxed);
                    c.redundant_bytes.fetch_add(u64::from(len), Relaxed);
                }
                Ok(Arc::new(Tile {
                    texels,
                    width: tw,
                    live: inner.live.clone(),
                }))
            }
            Err(e) => {
                inner.live.fetch_sub(need, Relaxed);
                inner.counters.failed.fetch_add(1, Relaxed);
                Err(Arc::from(format!("{e} (level {level}, tile {tx}, {ty})")))
            }
        }
    }
}

#[cfg(test)]
mod tests;
