//! Untiled images through the tile cache. [`TextureSystem::open`] takes
//! any image texkit reads (PNG, JPEG, TGA, HDR, scan-line or single-level
//! EXR), as OpenImageIO's TextureSystem does: an image that is not a
//! tiled, mip-mapped file gets a tiled copy, made once, and the cache reads
//! the copy like any tiled file. So its tiles count in the budget, are
//! evicted and read again like a file's, and `stats()` counts the untiled
//! images opened (`untiled_images`) and the copies made (`untiled_converted`).
//!
//! - **Where**: the folder [`TextureSystem::set_tx_dir`] names, else
//!   `TEXKIT_TX_CACHE`, else `$XDG_CACHE_HOME/texkit/tx`, else
//!   `$HOME/.cache/texkit/tx`, else `texkit-tx` in the temporary folder.
//! - **Name**: `<stem>-<path>-<stamp>.exr`, `<path>` the first 16 hex digits
//!   of the SHA-1 of the absolute path and `<stamp>` of the file's size and
//!   modification time. A changed source gets a new copy, and the copies of
//!   its earlier contents are removed when it is made (no stale copy
//!   survives a conversion).
//! - **What**: the pyramid `Texture2D::load` builds (8- and 16-bit images
//!   sRGB, float images linear, box filter, repeat), written as float
//!   tiles of 64 (to a temporary name, then renamed), so lookups equal
//!   those of `Texture2D::load(path, ColorSpace::Srgb, MipFilter::Box,
//!   WrapMode::Repeat)` to 1e-6. That pyramid is in memory while it is
//!   written; an image whose pyramid would exceed the cache's budget is
//!   converted streaming instead (`maketx`: level 0 a band of rows at a
//!   time for PNG and scan-line EXR), its texels in f32 straight from the
//!   decode (they differ from the in-memory 16-bit ones by under 8e-6).

use std::path::{Path, PathBuf};

use super::cache::TextureSystem;
use super::downsample::MipFilter;
use super::maketx::{maketx, write_tiled};
use super::mipmap::MipMap;
use super::texture2d::Texture2D;
use super::tiled::{is_pyramid, read_tiled_info, SampleFormat, TiledOptions};
use super::wrap::{Wrap2, WrapMode};
use crate::error::{Error, Result};
use crate::image::ColorSpace;

/// Bytes a texel of level 0 costs while its copy is made in memory: the
/// 16-bit or f32 pyramid (4/3 of level 0) and one f32 level being written.
const BYTES_PER_TEXEL: u64 = 16 * 4 / 3 + 16;

impl TextureSystem {
    /// The texture at `path`: a tiled, mip-mapped file, a UDIM set of them
    /// (a file name with `<UDIM>`, `<UVTILE>`, `<u>`/`<v>` or `<U>`/`<V>`;
    /// see [`udim`](super::cache::udim)), or any untiled image (read
    /// through a tiled copy; see the module notes). Known files are reused
    /// unless their size or modification time changed, in which case their
    /// tiles are dropped and the file is opened again. A tiled file keeps
    /// the wrap modes it was made with, an untiled image repeats, and a
    /// UDIM set reads the border colour outside its tiles.
    pub fn open(&self, path: &Path) -> Result<Texture2D> {
        let (pyramid, wrap) = self.open_pyramid(path, &|p| self.tiled_path(p))?;
        let filter = pyramid.mip_filter();
        Ok(Texture2D::new(MipMap::cached(pyramid, filter)).with_wrap(wrap))
    }

    /// `path` if it is a tiled, mip-mapped file (whose faults the cache
    /// then reports), else its tiled copy (made now if it has none yet).
    fn tiled_path(&self, path: &Path) -> Result<PathBuf> {
        if is_pyramid(path) {
            return Ok(path.to_path_buf());
        }
        crate::limits::check_input(path)?;
        let copy = copy_name(&self.tx_dir(), path)?;
        if read_tiled_info(&copy).is_ok() {
            self.count_untiled(false);
            return Ok(copy);
        }
        let dir = copy.parent().expect("a copy is in a folder");
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        let options = TiledOptions {
            format: SampleFormat::Float,
            ..TiledOptions::default()
        };
        let wrap = Wrap2::both(WrapMode::Repeat);
        let texels = image::image_dimensions(path)
            .map(|(w, h)| u64::from(w) * u64::from(h))
            .unwrap_or(0);
        if texels.saturating_mul(BYTES_PER_TEXEL) <= self.options().max_memory as u64 {
            let tex = Texture2D::load(path, ColorSpace::Srgb, MipFilter::Box, wrap)?;
            write_tiled(&copy, tex.mipmap(), wrap, MipFilter::Box, &options)?;
        } else {
            let pair = (MipFilter::Box, wrap);
            maketx(path, &copy, ColorSpace::Srgb, pair, &options, &mut |_| {})?;
        }
        remove_earlier_copies(&copy);
        self.count_untiled(true);
        Ok(copy)
    }
}

/// The first 16 hex digits of the SHA-1 of `bytes`.
fn digest(bytes: &[u8]) -> String {
    sha1_smol::Sha1::from(bytes).digest().to_string()[..16].to_string()
}

/// Where the tiled copy of `path`'s current contents goes, in `dir`.
fn copy_name(dir: &Path, path: &Path) -> Result<PathBuf> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let modified = meta
        .modified()
        .ok()
        .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
        .map_or(0, |d| d.as_nanos());
    let stamp = format!("{} {modified}", meta.len());
    let stem: String = path
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default()
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || c == '_' {
                c
            } else {
                '-'
            }
        })
        .take(64)
        .collect();
    let name = format!(
        "{stem}-{}-{}.exr",
        digest(absolute.as_os_str().as_encoded_bytes()),
        digest(stamp.as_bytes())
    );
    Ok(dir.join(name))
}

/// Removes the copies of the same source's earlier contents beside `copy`
/// (same stem and path digest, another stamp). Best effort: a copy another
/// process still reads stays readable through its open handle.
fn remove_earlier_copies(copy: &Path) {
    let Some(name) = copy.file_name().and_then(|n| n.to_str()) else {
        return;
    };
    // `<stem>-<path>-` with the stamp and extension cut off.
    let prefix = &name[..name.len() - "0123456789abcdef.exr".len()];
    let Some(dir) = copy.parent() else { return };
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let other = e.file_name();
        let other = other.to_string_lossy();
        if other != name && other.starts_with(prefix) && other.ends_with(".exr") {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::Rgba;
    use crate::image::Image;
    use crate::texture::cache::CacheOptions;
    use crate::texture::coord::TexCoord;
    use crate::texture::filter::{Filter, FilterOptions};
    use glam::Vec2;

    /// A fresh folder of this test process's.
    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("texkit-untiled-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// A cache with `options` whose copies go to `dir`/tx.
    fn system(dir: &Path, options: CacheOptions) -> TextureSystem {
        let ts = TextureSystem::new(options).unwrap();
        ts.set_tx_dir(dir.join("tx"));
        ts
    }

    fn image(w: u32, h: u32) -> Image<Rgba> {
        Image::from_fn(w, h, |x, y| {
            let f = |k: u32| ((x * 7 + y * 13 + k) % 17) as f32 / 16.0;
            Rgba::new(f(0), f(3), f(5), 1.0)
        })
        .unwrap()
    }

    fn lookups() -> Vec<TexCoord> {
        (0..500)
            .map(|i| {
                let t = i as f32 * 0.618;
                let d = 0.002 * (1.0 + (i % 7) as f32);
                TexCoord::new(
                    Vec2::new(t.fract() * 1.7 - 0.3, (t * 0.37).fract()),
                    Vec2::new(d, 0.0),
                    Vec2::new(0.0, d * 3.0),
                )
            })
            .collect()
    }

    #[test]
    fn untiled_images_read_as_texture_load_reads_them() {
        let dir = scratch("same");
        let exr = dir.join("photo.exr");
        let png = dir.join("photo.png");
        image(100, 60).save_exr(&exr).unwrap();
        image(64, 96).save_png(&png, ColorSpace::Srgb).unwrap();
        let ts = system(&dir, CacheOptions::default());
        for path in [&exr, &png] {
            let cached = ts.open(path).unwrap();
            assert!(cached.mipmap().is_cached());
            let memory =
                Texture2D::load(path, ColorSpace::Srgb, MipFilter::Box, WrapMode::Repeat).unwrap();
            let cs = lookups();
            for filter in [
                Filter::Bilinear,
                Filter::Trilinear,
                Filter::Aniso,
                Filter::Ewa,
            ] {
                let options = FilterOptions::new(filter);
                let (c, m) = (
                    cached.clone().with_filter(options),
                    memory.clone().with_filter(options),
                );
                let (mut got, mut want) = (
                    vec![Rgba::default(); cs.len()],
                    vec![Rgba::default(); cs.len()],
                );
                c.sample_many(&cs, &mut got).unwrap();
                m.sample_many(&cs, &mut want).unwrap();
                for (g, w) in got.iter().zip(&want) {
                    let err = (g.to_vec4() - w.to_vec4()).abs().max_element();
                    assert!(
                        err <= 1e-6,
                        "{} {filter}: {g:?} against {w:?}",
                        path.display()
                    );
                }
            }
        }
        let s = ts.stats();
        assert_eq!((s.untiled_images, s.untiled_converted), (2, 2), "{s}");
        // Opened again (by another cache too): the copy is reused.
        let other = system(&dir, CacheOptions::default());
        other.open(&png).unwrap();
        ts.open(&png).unwrap();
        assert_eq!(ts.stats().untiled_converted, 2);
        assert_eq!(other.stats().untiled_converted, 0);
    }

    #[test]
    fn a_changed_source_gets_a_new_copy_and_the_old_one_goes() {
        let dir = scratch("changed");
        let tx = dir.join("tx");
        let path = dir.join("t.exr");
        image(40, 40).save_exr(&path).unwrap();
        let ts = system(&dir, CacheOptions::default());
        ts.open(&path).unwrap();
        let first = copy_name(&tx, &path).unwrap();
        assert!(first.exists());
        // New contents (and size): a new copy of them, the old one removed.
        image(48, 40).save_exr(&path).unwrap();
        ts.open(&path).unwrap();
        let second = copy_name(&tx, &path).unwrap();
        assert_ne!(first, second);
        assert!(second.exists() && !first.exists());
        let info = read_tiled_info(&second).unwrap();
        assert_eq!(
            super::super::tiled::read_level(&info, 0).unwrap().width(),
            48
        );
        assert_eq!(std::fs::read_dir(&tx).unwrap().count(), 1);
    }

    #[test]
    fn images_over_the_budget_convert_streaming_and_bad_ones_fail_naming_the_file() {
        let dir = scratch("big");
        // 1024^2 texels need ~37 MB in memory: over a 16 MB budget.
        let path = dir.join("big.png");
        image(1024, 1024)
            .save_png(&path, ColorSpace::Linear)
            .unwrap();
        let options = CacheOptions {
            max_memory: 16 << 20,
            ..CacheOptions::default()
        };
        let ts = system(&dir, options);
        let tex = ts.open(&path).unwrap();
        let want = Texture2D::load(&path, ColorSpace::Srgb, MipFilter::Box, WrapMode::Repeat)
            .unwrap()
            .with_filter(Filter::Bilinear);
        let tex = tex.with_filter(Filter::Bilinear);
        let cs = lookups();
        let (mut got, mut exact) = (
            vec![Rgba::default(); cs.len()],
            vec![Rgba::default(); cs.len()],
        );
        tex.sample_many(&cs, &mut got).unwrap();
        want.sample_many(&cs, &mut exact).unwrap();
        for (g, w) in got.iter().zip(&exact) {
            assert!((g.to_vec4() - w.to_vec4()).abs().max_element() <= 8e-6);
        }
        let bad = dir.join("bad.png");
        std::fs::write(&bad, b"\x89PNG\r\n\x1a\nnot a png").unwrap();
        let e = ts.open(&bad).unwrap_err().to_string();
        assert!(e.contains("bad.png"), "{e}");
    }
}
