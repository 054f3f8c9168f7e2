//! `texkit._native`: the Rust side of the Python package. Thin functions
//! over the texkit crate that take and return contiguous numpy arrays
//! (shapes and dtypes are checked and converted by the Python layer in
//! `python/texkit/`, which also names the arguments as users see them) and
//! release the GIL around every kernel. Errors become the exception classes
//! the Python layer registers with `_set_errors`.

mod arrays;
mod cache;
mod envmap;
mod errors;
mod grad;
mod pool;
mod procedural;
mod scene;
mod texture;

use pyo3::prelude::*;

use arrays::{load_image, save_image};
use cache::{is_tiled, TextureSystem};
use envmap::{env_convert, env_irradiance, env_sample, env_sh9, CubeTexture};
use errors::{_panic, _set_errors, err, guard};
use grad::{build_pyramid, cube_grad, pyramid_adjoint, texture_grad, texture_taps};
use procedural::{noise, noise_f32, solid};
use scene::{compare_toml, maketx, render_toml};
use texture::{nv_levels, sample_texels, SummedAreaTable, Texture};

/// The library's version, the lookup path in use, the worker threads and
/// the memory budget with where it came from.
#[pyfunction]
fn build_info() -> PyResult<std::collections::HashMap<&'static str, String>> {
    guard(|| {
        texkit::cpu::simd_disabled_by_env().map_err(err)?;
        let budget = texkit::limits::budget_in_force().map_err(err)?;
        Ok([
            ("version", env!("CARGO_PKG_VERSION").to_string()),
            ("simd", texkit::simd_path().to_string()),
            ("threads", pool::current_threads()?.to_string()),
            ("memory_budget", budget.bytes.to_string()),
            ("memory_budget_source", budget.source.to_string()),
        ]
        .into())
    })
}

/// Sets this process's memory budget, in bytes (at least 16 MiB): what
/// `--max-memory` sets for the command line.
#[pyfunction]
fn set_memory_budget(bytes: u64) -> PyResult<()> {
    guard(|| texkit::limits::set_memory_budget(bytes).map_err(err))
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Texture>()?;
    m.add_class::<SummedAreaTable>()?;
    m.add_class::<TextureSystem>()?;
    m.add_class::<CubeTexture>()?;
    m.add_function(wrap_pyfunction!(_set_errors, m)?)?;
    m.add_function(wrap_pyfunction!(_panic, m)?)?;
    m.add_function(wrap_pyfunction!(render_toml, m)?)?;
    m.add_function(wrap_pyfunction!(save_image, m)?)?;
    m.add_function(wrap_pyfunction!(load_image, m)?)?;
    m.add_function(wrap_pyfunction!(compare_toml, m)?)?;
    m.add_function(wrap_pyfunction!(maketx, m)?)?;
    m.add_function(wrap_pyfunction!(is_tiled, m)?)?;
    m.add_function(wrap_pyfunction!(sample_texels, m)?)?;
    m.add_function(wrap_pyfunction!(nv_levels, m)?)?;
    m.add_function(wrap_pyfunction!(build_pyramid, m)?)?;
    m.add_function(wrap_pyfunction!(pyramid_adjoint, m)?)?;
    m.add_function(wrap_pyfunction!(texture_grad, m)?)?;
    m.add_function(wrap_pyfunction!(cube_grad, m)?)?;
    m.add_function(wrap_pyfunction!(texture_taps, m)?)?;
    m.add_function(wrap_pyfunction!(noise, m)?)?;
    m.add_function(wrap_pyfunction!(noise_f32, m)?)?;
    m.add_function(wrap_pyfunction!(solid, m)?)?;
    m.add_function(wrap_pyfunction!(env_convert, m)?)?;
    m.add_function(wrap_pyfunction!(env_irradiance, m)?)?;
    m.add_function(wrap_pyfunction!(env_sh9, m)?)?;
    m.add_function(wrap_pyfunction!(env_sample, m)?)?;
    m.add_function(wrap_pyfunction!(build_info, m)?)?;
    m.add_function(wrap_pyfunction!(pool::set_threads, m)?)?;
    m.add_function(wrap_pyfunction!(set_memory_budget, m)?)?;
    Ok(())
}
