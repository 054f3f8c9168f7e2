//! `TextureSystem`: the tile cache, opening tiled files by name.

use pyo3::prelude::*;
use texkit::texture::{CacheOptions, OnMissing, TextureSystem as System};

use crate::errors::{err, guard, parse, value_error};
use crate::texture::Texture;

/// A tile cache with a memory budget and a bound on open files.
#[pyclass(module = "texkit._native", frozen)]
pub(crate) struct TextureSystem {
    inner: System,
}

#[pymethods]
impl TextureSystem {
    #[new]
    #[pyo3(signature = (max_memory_mb, max_open_files, on_missing, tx_dir=None))]
    fn new(
        max_memory_mb: f64,
        max_open_files: usize,
        on_missing: &str,
        tx_dir: Option<std::path::PathBuf>,
    ) -> PyResult<Self> {
        guard(|| {
            if !(max_memory_mb.is_finite() && max_memory_mb > 0.0 && max_memory_mb <= 1e9) {
                return Err(value_error(format!(
                    "max_memory_mb = {max_memory_mb}; expected a positive number of megabytes"
                )));
            }
            let options = CacheOptions {
                max_memory: (max_memory_mb * f64::from(1 << 20)) as usize,
                max_open_files,
                on_missing: parse::<OnMissing>(on_missing)?,
            };
            let inner = System::new(options).map_err(err)?;
            if let Some(dir) = tx_dir {
                inner.set_tx_dir(dir);
            }
            Ok(TextureSystem { inner })
        })
    }

    /// The texture at `path` (a tiled file, a UDIM set or an untiled image,
    /// read through a tiled copy), reopened if it changed on disk.
    fn open(&self, py: Python<'_>, path: &str) -> PyResult<Texture> {
        guard(|| {
            let path = std::path::PathBuf::from(path);
            let tex = crate::pool::detach(py, || self.inner.open(&path)).map_err(err)?;
            Ok(Texture::wrap(tex))
        })
    }

    /// Forgets `path`'s tiles and handle.
    fn invalidate(&self, path: &str) -> PyResult<()> {
        guard(|| {
            self.inner.invalidate(std::path::Path::new(path));
            Ok(())
        })
    }

    /// Drops every tile and zeroes the statistics.
    fn clear(&self) -> PyResult<()> {
        guard(|| {
            self.inner.clear();
            Ok(())
        })
    }

    /// The statistics, by name.
    fn stats(&self) -> PyResult<Vec<(&'static str, f64)>> {
        guard(|| Ok(self.inner.stats().entries()))
    }
}

/// Whether `path` is a tiled OpenEXR file (what the cache opens).
#[pyfunction]
pub(crate) fn is_tiled(path: &str) -> PyResult<bool> {
    guard(|| Ok(texkit::texture::tiled::is_tiled(std::path::Path::new(path))))
}
