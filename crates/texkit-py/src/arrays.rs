//! Arrays: numpy arrays as texkit images and colour slices and back, and
//! image files.

use numpy::ndarray::Array2;
use numpy::{
    IntoPyArray, PyArray2, PyArray3, PyReadonlyArray2, PyReadonlyArray3, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use texkit::{ColorSpace, Image, Rgba};

use crate::errors::{err, guard, value_error};

/// Views `out` (rows of four f32) as colours.
pub(crate) fn as_rgba(out: &mut [f32]) -> &mut [Rgba] {
    assert_eq!(out.len() % 4, 0);
    // SAFETY: `Rgba` is `#[repr(C)]` with exactly four f32 fields, so it has
    // f32's alignment and no padding; the length is a multiple of four.
    unsafe { std::slice::from_raw_parts_mut(out.as_mut_ptr().cast::<Rgba>(), out.len() / 4) }
}

/// `out`'s bytes as RGBA8 texels (a multiple of four long).
pub(crate) fn as_rgba8(out: &mut [u8]) -> &mut [[u8; 4]] {
    assert_eq!(out.len() % 4, 0);
    // SAFETY: `[u8; 4]` has u8's alignment and no padding; the length is a
    // multiple of four, and the borrow of `out` moves to the result.
    unsafe { std::slice::from_raw_parts_mut(out.as_mut_ptr().cast::<[u8; 4]>(), out.len() / 4) }
}

/// A new (n, 4) f32 array filled by `fill` with the GIL released.
pub(crate) fn rgba_array<'py>(
    py: Python<'py>,
    n: usize,
    fill: impl FnOnce(&mut [Rgba]) -> texkit::Result<()> + Send,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    rgba_array_on(py, None, n, fill)
}

/// [`rgba_array`] on a pool of `threads` (None: the process's).
pub(crate) fn rgba_array_on<'py>(
    py: Python<'py>,
    threads: Option<usize>,
    n: usize,
    fill: impl FnOnce(&mut [Rgba]) -> texkit::Result<()> + Send,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let mut out = vec![0f32; n * 4];
    texkit::image::advise_huge_pages(&out);
    crate::pool::detach_on(py, threads, || fill(as_rgba(&mut out)))?.map_err(err)?;
    Ok(Array2::from_shape_vec((n, 4), out)
        .map_err(|e| value_error(e.to_string()))?
        .into_pyarray(py))
}

pub(crate) fn image_array<'py>(
    py: Python<'py>,
    img: &Image<Rgba>,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let (w, h) = (img.width() as usize, img.height() as usize);
    let data: Vec<f32> = img
        .texels()
        .iter()
        .flat_map(|c| [c.r, c.g, c.b, c.a])
        .collect();
    Ok(numpy::ndarray::Array3::from_shape_vec((h, w, 4), data)
        .map_err(|e| value_error(e.to_string()))?
        .into_pyarray(py))
}

/// An (H, W, 4) f32 array as an image.
pub(crate) fn array_image(a: &PyReadonlyArray3<'_, f32>) -> PyResult<Image<Rgba>> {
    let shape = a.shape();
    if shape[2] != 4 {
        return Err(value_error(format!("expected (H, W, 4), got {shape:?}")));
    }
    let s = a.as_slice().map_err(|e| value_error(e.to_string()))?;
    floats_image(shape[1] as u32, shape[0] as u32, s).map_err(err)
}

/// `width` x `height` RGBA texels from rows of f32 (numpy's (H, W, 4)).
pub(crate) fn floats_image(width: u32, height: u32, s: &[f32]) -> texkit::Result<Image<Rgba>> {
    let texels = s
        .chunks_exact(4)
        .map(|c| Rgba::new(c[0], c[1], c[2], c[3]))
        .collect();
    Image::from_vec(width, height, texels)
}

/// The rows of an (n, N) array, flat: row i is `[i * N..(i + 1) * N]`.
pub(crate) fn rows<'a, T: numpy::Element, const N: usize>(
    a: &'a PyReadonlyArray2<'_, T>,
) -> PyResult<&'a [T]> {
    if a.shape()[1] != N {
        return Err(value_error(format!(
            "expected (n, {N}), got {:?}",
            a.shape()
        )));
    }
    a.as_slice().map_err(|e| value_error(e.to_string()))
}

/// [`rows`] as arrays of `N`: an (n, N) array's rows in place.
pub(crate) fn rows_of<'a, T: numpy::Element, const N: usize>(
    a: &'a PyReadonlyArray2<'_, T>,
) -> PyResult<&'a [[T; N]]> {
    let flat = rows::<T, N>(a)?;
    // SAFETY: `[T; N]` is N consecutive `T`s with `T`'s alignment, and
    // `rows` checked that the slice holds whole rows of N.
    Ok(unsafe { std::slice::from_raw_parts(flat.as_ptr().cast::<[T; N]>(), flat.len() / N) })
}

/// How 8- and 16-bit colour is read: sRGB-encoded, or linear data.
pub(crate) fn color_space(srgb: bool) -> ColorSpace {
    if srgb {
        ColorSpace::Srgb
    } else {
        ColorSpace::Linear
    }
}

/// Row `i` of a flat (n, N) slice.
#[inline]
pub(crate) fn row<T: Copy, const N: usize>(s: &[T], i: usize) -> [T; N] {
    std::array::from_fn(|k| s[i * N + k])
}

/// Writes an (H, W, 4) linear image: `.png` (8-bit sRGB) or `.exr` (f32),
/// to a temporary name renamed into place.
#[pyfunction]
pub(crate) fn save_image(
    py: Python<'_>,
    path: &str,
    image: PyReadonlyArray3<'_, f32>,
) -> PyResult<()> {
    guard(|| {
        let img = array_image(&image)?;
        let path = path.to_owned();
        crate::pool::detach(py, move || img.save(&path, ColorSpace::Srgb)).map_err(err)
    })
}

/// Reads an image file as (H, W, 4) linear float32.
#[pyfunction]
pub(crate) fn load_image<'py>(
    py: Python<'py>,
    path: &str,
    srgb: bool,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    guard(|| {
        let space = color_space(srgb);
        let path = path.to_owned();
        let img = crate::pool::detach(py, move || Image::load(&path, space)).map_err(err)?;
        image_array(py, &img)
    })
}

/// An optional (n,) float32 array as a slice (`name` for the error).
pub(crate) fn optional_slice<'a>(
    a: &'a Option<numpy::PyReadonlyArray1<'_, f32>>,
    name: &str,
) -> PyResult<Option<&'a [f32]>> {
    a.as_ref()
        .map(|b| {
            b.as_slice()
                .map_err(|_| value_error(format!("{name} must be contiguous")))
        })
        .transpose()
}
