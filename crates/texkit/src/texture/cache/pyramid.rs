//! A cached texture as the lookups see it: one tiled file, or a UDIM set
//! of them as one mosaic ([`super::udim`]), each level a [`Grid`] whose
//! texels come from the tile cache through a thread's micro-cache.

use std::cell::{Cell, RefCell};
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering::Relaxed;
use std::sync::{Arc, Mutex};

use super::file::{tile_error, tile_key, CachedFile};
use super::{lock, OnMissing, TextureSystem, Tile};
use crate::color::Rgba;
use crate::error::{Error, Result};
use crate::image::Image;
use crate::texture::downsample::MipFilter;
#[cfg(target_arch = "x86_64")]
use crate::texture::source::LaneSource;
use crate::texture::source::Source;
use crate::texture::texel::Grid;
#[cfg(target_arch = "x86_64")]
use crate::texture::texel::Texel;

/// What `Levels::Cached` holds.
pub(crate) struct CachedPyramid {
    system: TextureSystem,
    /// The name it was opened by (a UDIM pattern for a set).
    name: PathBuf,
    /// The files, row-major over the set's columns and rows (one for a
    /// plain file); `None` where a UDIM tile is missing.
    files: Vec<Option<Arc<CachedFile>>>,
    cols: u32,
    rows: u32,
    /// Each level's size in one file (every file of a set the same).
    file_levels: Vec<(u32, u32)>,
    /// Each level's size in the mosaic.
    levels: Vec<(u32, u32)>,
    tile: u32,
    /// The first tile error of a lookup, for the caller to report.
    error: Mutex<Option<String>>,
}

impl std::fmt::Debug for CachedPyramid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "CachedPyramid({})", self.name.display())
    }
}

impl CachedPyramid {
    /// The pyramid of `files` (`cols` x `rows`, at least one present),
    /// which must agree in size, levels and tile size.
    pub(crate) fn new(
        system: TextureSystem,
        name: &Path,
        files: Vec<Option<Arc<CachedFile>>>,
        (cols, rows): (u32, u32),
    ) -> Result<CachedPyramid> {
        let first = files
            .iter()
            .flatten()
            .next()
            .expect("a pyramid has a file")
            .clone();
        let info = &first.index.info;
        for f in files.iter().flatten() {
            let other = &f.index.info;
            if other.levels != info.levels || other.tile != info.tile {
                return Err(Error::invalid(
                    "texture",
                    format!(
                        "{}: {} is {} x {} in tiles of {}, {} is {} x {} in tiles of {}; the tiles of a UDIM set must match",
                        name.display(),
                        first.path().display(),
                        info.levels[0].0,
                        info.levels[0].1,
                        info.tile,
                        f.path().display(),
                        other.levels[0].0,
                        other.levels[0].1,
                        other.tile
                    ),
                ));
            }
        }
        let levels = info
            .levels
            .iter()
            .map(|&(w, h)| (w * cols, h * rows))
            .collect();
        Ok(CachedPyramid {
            system,
            name: name.to_path_buf(),
            cols,
            rows,
            file_levels: info.levels.clone(),
            levels,
            tile: info.tile,
            files,
            error: Mutex::new(None),
        })
    }

    /// The build filter the (first) file names.
    pub(crate) fn mip_filter(&self) -> MipFilter {
        self.files
            .iter()
            .flatten()
            .next()
            .and_then(|f| f.index.info.mip_filter.as_deref())
            .and_then(|f| f.parse().ok())
            .unwrap_or_default()
    }

    /// Each level's size in the mosaic (one file's for a plain file).
    pub(crate) fn levels(&self) -> &[(u32, u32)] {
        &self.levels
    }

    pub(crate) fn path(&self) -> &Path {
        &self.name
    }

    /// What uv and its derivatives are multiplied by to address the
    /// mosaic: (1 / columns, 1 / rows); `None` for a plain file.
    pub(crate) fn uv_scale(&self) -> Option<glam::Vec2> {
        (self.cols * self.rows > 1)
            .then(|| glam::Vec2::new(1.0 / self.cols as f32, 1.0 / self.rows as f32))
    }

    /// The pyramid as this thread's kernels read it, through `micro`.
    pub(crate) fn view<'a>(&'a self, micro: &'a Micro, border: Rgba) -> CachedView<'a> {
        CachedView {
            pyramid: self,
            micro,
            border,
        }
    }

    /// Level `k` as a grid reading through `micro` (cheap: no allocation).
    #[inline(always)]
    pub(crate) fn grid<'a>(&'a self, k: usize, micro: &'a Micro, border: Rgba) -> CachedLevel<'a> {
        let (w, h) = self.levels[k];
        let (fw, fh) = self.file_levels[k];
        CachedLevel {
            pyramid: self,
            level: k,
            width: w,
            height: h,
            file_width: fw,
            file_height: fh,
            shift: self.tile.trailing_zeros(),
            mask: self.tile - 1,
            single_key: match &self.files[..] {
                [Some(f)] => Some(tile_key(f.id, k, 0, 0)),
                _ => None,
            },
            micro,
            border,
        }
    }

    /// Adds a finished batch's micro-cache counts and keeps its first
    /// error for [`CachedPyramid::take_error`] (under `on_missing =
    /// border` errors are only counted).
    pub(crate) fn finish(&self, micro: &Micro) {
        let inner = &self.system.inner;
        inner
            .counters
            .micro_hits
            .fetch_add(micro.hits.replace(0), Relaxed);
        if let Some(e) = micro.error.take() {
            if *lock(&inner.on_missing) == OnMissing::Error {
                lock(&self.error).get_or_insert(e);
            }
        }
    }

    /// The first tile error since the last call.
    pub(crate) fn take_error(&self) -> Option<Error> {
        lock(&self.error)
            .take()
            .map(|message| tile_error(self.name.clone(), message))
    }

    /// Level `k`, whole (the mosaic of a set, missing tiles transparent),
    /// read through the cache.
    pub(crate) fn level(&self, k: usize) -> Result<Image<Rgba>> {
        let (w, h) = self.levels[k];
        let (fw, fh) = self.file_levels[k];
        let t = self.tile;
        let mut img = Image::new(w, h, Rgba::TRANSPARENT)?;
        for (i, file) in self.files.iter().enumerate() {
            let Some(file) = file else { continue };
            let (x0, y0) = ((i as u32 % self.cols) * fw, (i as u32 / self.cols) * fh);
            for ty in 0..fh.div_ceil(t) {
                for tx in 0..fw.div_ceil(t) {
                    let tile = self
                        .system
                        .tile(file, k, tx, ty)
                        .map_err(|e| tile_error(file.path().to_path_buf(), e.to_string()))?;
                    for (j, row) in tile.texels.chunks(tile.width as usize).enumerate() {
                        for (i, &c) in row.iter().enumerate() {
                            img.set(x0 + tx * t + i as u32, y0 + ty * t + j as u32, c);
                        }
                    }
                }
            }
        }
        Ok(img)
    }
}

thread_local! {
    /// This thread's micro-cache, kept between batches (its tiles count in
    /// their cache's budget; file ids are unique in the process).
    static MICRO: Micro = Micro::default();
}

/// `f` of this thread's micro-cache.
pub(crate) fn with_micro<R>(f: impl FnOnce(&Micro) -> R) -> R {
    MICRO.with(f)
}

/// A thread's micro-cache: one tile for the even levels and one for the
/// odd, so the two levels a trilinear, aniso or EWA lookup blends each
/// keep theirs, and most texel reads touch no lock. Each slot's key and
/// texels are also kept in cells, for the inlined fast path of
/// [`CachedLevel`].
pub(crate) struct Micro {
    slots: RefCell<[(u64, Option<Arc<Tile>>); 2]>,
    /// Each slot's key and a pointer to its tile (null when empty).
    keys: [Cell<u64>; 2],
    tiles: [Cell<*const Tile>; 2],
    hits: Cell<u64>,
    error: RefCell<Option<String>>,
}

impl Default for Micro {
    fn default() -> Self {
        Micro {
            slots: RefCell::new([(u64::MAX, None), (u64::MAX, None)]),
            keys: [Cell::new(u64::MAX), Cell::new(u64::MAX)],
            tiles: [Cell::new(std::ptr::null()), Cell::new(std::ptr::null())],
            hits: Cell::new(0),
            error: RefCell::new(None),
        }
    }
}

impl Micro {
    /// The tile in `slot`, if its key is `key`.
    #[inline(always)]
    fn get(&self, slot: usize, key: u64) -> Option<&Tile> {
        if self.keys[slot].get() != key {
            return None;
        }
        self.hits.set(self.hits.get() + 1);
        // SAFETY: `tiles[slot]` points at the tile `slots[slot]` holds an
        // `Arc` of (`put` sets both), and `&self` keeps `slots` alive; a
        // `Micro` is one thread's (it is neither `Send` nor `Sync`). The
        // callers in this file read the tile before they next call `put`,
        // which is what could drop it.
        unsafe { self.tiles[slot].get().as_ref() }
    }

    fn put(&self, slot: usize, key: u64, tile: Arc<Tile>) {
        self.keys[slot].set(key);
        self.tiles[slot].set(Arc::as_ptr(&tile));
        self.slots.borrow_mut()[slot] = (key, Some(tile));
    }
}

/// One level of a cached pyramid, as the kernels read it.
#[derive(Clone, Copy)]
pub(crate) struct CachedLevel<'a> {
    pyramid: &'a CachedPyramid,
    level: usize,
    width: u32,
    height: u32,
    /// The level's size in one file of a set.
    file_width: u32,
    file_height: u32,
    shift: u32,
    mask: u32,
    /// A plain file's key of tile (0, 0) of this level (`None` for a set).
    single_key: Option<u64>,
    micro: &'a Micro,
    border: Rgba,
}

impl Grid for CachedLevel<'_> {
    type T = Rgba;

    #[inline(always)]
    fn width(&self) -> u32 {
        self.width
    }

    #[inline(always)]
    fn height(&self) -> u32 {
        self.height
    }

    #[inline(always)]
    fn texel(&self, x: u32, y: u32) -> Rgba {
        if let Some(t) = self.front(x, y) {
            return t.texels[((y & self.mask) * t.width + (x & self.mask)) as usize];
        }
        self.texel_slow(x, y)
    }

    #[inline(always)]
    fn quad(&self, x: u32, y: u32) -> [Rgba; 4] {
        if x & self.mask != self.mask && y & self.mask != self.mask {
            if let Some(t) = self.front(x, y) {
                let k = ((y & self.mask) * t.width + (x & self.mask)) as usize;
                let w = t.width as usize;
                return [
                    t.texels[k],
                    t.texels[k + 1],
                    t.texels[k + w],
                    t.texels[k + w + 1],
                ];
            }
        }
        self.quad_slow(x, y)
    }
}

impl CachedLevel<'_> {
    /// The micro-cache's tile for this level when it holds texel (x, y)
    /// of a plain file: the inlined path of nearly every read.
    #[inline(always)]
    fn front(&self, x: u32, y: u32) -> Option<&Tile> {
        let base = self.single_key?;
        let key = base | (u64::from(x >> self.shift) << 17) | u64::from(y >> self.shift);
        self.micro.get(self.level & 1, key)
    }

    #[inline(never)]
    fn texel_slow(&self, x: u32, y: u32) -> Rgba {
        self.with_tile(x, y, |t, x, y| {
            t.texels[((y & self.mask) * t.width + (x & self.mask)) as usize]
        })
    }

    #[inline(never)]
    fn quad_slow(&self, x: u32, y: u32) -> [Rgba; 4] {
        // In the coordinates of the file holding the texel.
        let single = self.single_key.is_some();
        let inside = |x: u32, n: u32| {
            let x = if single { x } else { x % n };
            x & self.mask != self.mask && x + 1 < n
        };
        if !(inside(x, self.file_width) && inside(y, self.file_height)) {
            // Across the edge of a tile or of a file of a set: one by one.
            return [
                self.texel(x, y),
                self.texel(x + 1, y),
                self.texel(x, y + 1),
                self.texel(x + 1, y + 1),
            ];
        }
        let mut q = [self.border; 4];
        self.with_tile(x, y, |t, x, y| {
            let k = ((y & self.mask) * t.width + (x & self.mask)) as usize;
            let w = t.width as usize;
            q = [
                t.texels[k],
                t.texels[k + 1],
                t.texels[k + w],
                t.texels[k + w + 1],
            ];
            q[0]
        });
        q
    }

    /// `read(tile, x, y)` of the tile holding texel (x, y), with (x, y) in
    /// its file's level: from the micro-cache, else the shared cache. The
    /// border colour where a set has no file, or the tile cannot be read.
    fn with_tile(&self, x: u32, y: u32, mut read: impl FnMut(&Tile, u32, u32) -> Rgba) -> Rgba {
        let p = self.pyramid;
        let (file, x, y) = if p.files.len() == 1 {
            (&p.files[0], x, y)
        } else {
            let (c, r) = (x / self.file_width, y / self.file_height);
            (
                &p.files[(r * p.cols + c) as usize],
                x - c * self.file_width,
                y - r * self.file_height,
            )
        };
        let Some(file) = file else {
            return self.border;
        };
        let (tx, ty) = (x >> self.shift, y >> self.shift);
        let key = tile_key(file.id, self.level, tx, ty);
        let slot = self.level & 1;
        if let Some(t) = self.micro.get(slot, key) {
            return read(t, x, y);
        }
        match p.system.tile(file, self.level, tx, ty) {
            Ok(t) => {
                let c = read(&t, x, y);
                self.micro.put(slot, key, t);
                c
            }
            Err(message) => {
                self.micro
                    .error
                    .borrow_mut()
                    .get_or_insert_with(|| message.to_string());
                self.border
            }
        }
    }
}

/// A cached pyramid as one thread's kernels read it: each level through
/// the thread's micro-cache, the border colour where a tile is missing or
/// cannot be read. The tile cache's [`Source`].
#[derive(Clone, Copy)]
pub(crate) struct CachedView<'a> {
    pyramid: &'a CachedPyramid,
    micro: &'a Micro,
    border: Rgba,
}

impl Source for CachedView<'_> {
    type T = Rgba;
    type Level<'s>
        = CachedLevel<'s>
    where
        Self: 's;

    #[inline(always)]
    fn level_count(&self) -> usize {
        self.pyramid.levels.len()
    }

    #[inline(always)]
    fn level(&self, k: usize) -> CachedLevel<'_> {
        self.pyramid.grid(k, self.micro, self.border)
    }
}

#[cfg(target_arch = "x86_64")]
impl CachedLevel<'_> {
    /// (x, y) of row-major texel `i`: level widths are mostly powers of
    /// two, a shift.
    #[inline(always)]
    fn position(&self, i: i32) -> (u32, u32) {
        let (i, w) = (i as u32, self.width);
        if w.is_power_of_two() {
            (i & (w - 1), i >> w.trailing_zeros())
        } else {
            (i % w, i / w)
        }
    }
}

/// Eight lanes' levels of a cached pyramid: each lane's level, and the
/// grid of the one a read last found (neighbouring lanes mostly share it).
#[cfg(target_arch = "x86_64")]
pub(crate) struct CachedLanes<'a> {
    ks: [i32; 8],
    at: CachedLevel<'a>,
}

#[cfg(target_arch = "x86_64")]
impl<'a> CachedLanes<'a> {
    /// Lane `lane`'s level as a grid.
    #[inline(always)]
    fn level(&mut self, lane: usize) -> &CachedLevel<'a> {
        let k = self.ks[lane] as usize;
        if self.at.level != k {
            self.at = self.at.pyramid.grid(k, self.at.micro, self.at.border);
        }
        &self.at
    }
}

#[cfg(target_arch = "x86_64")]
impl LaneSource for CachedView<'_> {
    type Lanes<'s>
        = CachedLanes<'s>
    where
        Self: 's;

    #[inline(always)]
    unsafe fn lanes(&self, k: std::arch::x86_64::__m256i) -> CachedLanes<'_> {
        let mut ks = [0i32; 8];
        // SAFETY: an unaligned store of eight lanes into eight i32s, with
        // AVX2 (the caller's contract).
        unsafe { std::arch::x86_64::_mm256_storeu_si256(ks.as_mut_ptr().cast(), k) };
        CachedLanes {
            ks,
            at: self.level(ks[0] as usize),
        }
    }

    #[inline(always)]
    unsafe fn raw(lanes: &mut CachedLanes<'_>, lane: usize, i: i32) -> std::arch::x86_64::__m128 {
        let level = lanes.level(lane);
        let (x, y) = level.position(i);
        // SAFETY: AVX2 (so SSE4.1) by the caller's contract; a local texel.
        unsafe { Rgba::raw_sse(&level.texel(x, y)) }
    }

    /// The four taps found in one tile lookup when they are the 2 x 2
    /// block of the first (no wrap between them), else one by one.
    #[inline(always)]
    unsafe fn raw_taps(
        lanes: &mut CachedLanes<'_>,
        lane: usize,
        i: [i32; 4],
    ) -> [std::arch::x86_64::__m128; 4] {
        let level = lanes.level(lane);
        let w = level.width as i32;
        let texels = if i[1] == i[0] + 1 && i[2] == i[0] + w && i[3] == i[0] + w + 1 {
            let (x, y) = level.position(i[0]);
            level.quad(x, y)
        } else {
            i.map(|i| {
                let (x, y) = level.position(i);
                level.texel(x, y)
            })
        };
        // SAFETY: AVX2 (so SSE4.1) by the caller's contract; local texels.
        texels.map(|t| unsafe { Rgba::raw_sse(&t) })
    }

    fn addresses<'l>(_: &'l CachedLanes<'_>) -> Option<&'l [*const Rgba; 8]> {
        None
    }
}
