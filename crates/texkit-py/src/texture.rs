//! `Texture` (a `Texture2D` and its lookups on arrays) and
//! `SummedAreaTable`.

use numpy::{
    PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray2, PyReadonlyArray3, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use texkit::glam::Vec2;
use texkit::texture::{LevelBlend, SummedAreaTable as Sat};
use texkit::{FilterOptions, MipFilter, MipMap, Rgba, Texture2D, Wrap2, WrapMode};

use crate::arrays::{
    array_image, as_rgba, color_space, image_array, rgba_array, rgba_array_on, row, rows,
};
use crate::errors::{err, guard, parse, value_error};

/// A mip-mapped texture.
#[pyclass(module = "texkit._native", frozen)]
pub(crate) struct Texture {
    inner: Texture2D,
}

impl Texture {
    /// The Python object of a texture.
    pub(crate) fn wrap(inner: Texture2D) -> Texture {
        Texture { inner }
    }

    /// This texture with a call's filter options, wrap modes (None: the
    /// texture's own, a tiled file's from its metadata) and border colour.
    fn configured(
        &self,
        filter: &str,
        wrap: Option<&str>,
        border: [f32; 4],
    ) -> PyResult<Texture2D> {
        let options: FilterOptions = parse(filter)?;
        let wrap = match wrap {
            Some(w) => Wrap2::both(parse::<WrapMode>(w)?),
            None => self.inner.wrap(),
        };
        Ok(self
            .inner
            .clone()
            .with_filter(options)
            .with_wrap(wrap)
            .with_border(Rgba::new(border[0], border[1], border[2], border[3])))
    }
}

#[pymethods]
impl Texture {
    /// From (H, W, 4) uint8 texels; `srgb` decodes the colour channels.
    #[staticmethod]
    fn from_rgba8(py: Python<'_>, data: PyReadonlyArray3<'_, u8>, srgb: bool) -> PyResult<Self> {
        guard(|| {
            let shape = data.shape().to_vec();
            let bytes = data.as_slice().map_err(|e| value_error(e.to_string()))?;
            let space = color_space(srgb);
            let (w, h) = (
                u32::try_from(shape[1]).map_err(|_| value_error("width beyond 2^32"))?,
                u32::try_from(shape[0]).map_err(|_| value_error("height beyond 2^32"))?,
            );
            // Decoded straight from numpy's buffer, with the GIL released.
            let mip = crate::pool::detach(py, || {
                MipMap::from_rgba8_bytes(w, h, bytes, space, MipFilter::Box, Wrap2::default())
            })
            .map_err(err)?;
            Ok(Texture {
                inner: Texture2D::new(mip),
            })
        })
    }

    /// From (H, W, 4) float32 texels in linear light.
    #[staticmethod]
    fn from_float(py: Python<'_>, data: PyReadonlyArray3<'_, f32>) -> PyResult<Self> {
        guard(|| {
            let img = array_image(&data)?;
            let inner = crate::pool::detach(py, || Texture2D::from_image(img)).map_err(err)?;
            Ok(Texture { inner })
        })
    }

    /// From a whole pyramid of (H_k, W_k, 4) float32 levels, level 0 first,
    /// each half the one below down to 1 x 1 (a user's own mip levels).
    #[staticmethod]
    fn from_float_levels(py: Python<'_>, levels: Vec<PyReadonlyArray3<'_, f32>>) -> PyResult<Self> {
        guard(|| {
            let imgs = levels
                .iter()
                .map(array_image)
                .collect::<PyResult<Vec<_>>>()?;
            let mip = crate::pool::detach(py, || MipMap::from_levels(imgs, MipFilter::Box))
                .map_err(err)?;
            Ok(Texture {
                inner: Texture2D::new(mip),
            })
        })
    }

    /// Reads an image file.
    #[staticmethod]
    fn load(py: Python<'_>, path: &str, srgb: bool) -> PyResult<Self> {
        guard(|| {
            let space = color_space(srgb);
            let path = path.to_owned();
            let inner = crate::pool::detach(py, || {
                Texture2D::load(&path, space, MipFilter::Box, WrapMode::Repeat)
            })
            .map_err(err)?;
            Ok(Texture { inner })
        })
    }

    #[getter]
    fn width(&self) -> PyResult<u32> {
        guard(|| Ok(self.inner.width()))
    }

    #[getter]
    fn height(&self) -> PyResult<u32> {
        guard(|| Ok(self.inner.height()))
    }

    fn level_count(&self) -> PyResult<usize> {
        guard(|| Ok(self.inner.mipmap().level_count()))
    }

    fn level<'py>(&self, py: Python<'py>, k: usize) -> PyResult<Bound<'py, PyArray3<f32>>> {
        guard(|| {
            let n = self.inner.mipmap().level_count();
            if k >= n {
                return Err(value_error(format!(
                    "level {k}; the pyramid has levels 0 to {}",
                    n - 1
                )));
            }
            image_array(py, &self.inner.mipmap().level(k))
        })
    }

    /// Filtered lookups: uv (n, 2), derivatives (n, 2) each or None, or
    /// `da` (n, 4) Jacobians in nvdiffrast's order instead; into `out` (n,
    /// 4) float32 when given, else into a new array.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (uv, dx, dy, filter, wrap, border, out=None, da=None, threads=None))]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        uv: PyReadonlyArray2<'py, f32>,
        dx: Option<PyReadonlyArray2<'py, f32>>,
        dy: Option<PyReadonlyArray2<'py, f32>>,
        filter: &str,
        wrap: Option<&str>,
        border: [f32; 4],
        out: Option<Bound<'py, PyArray2<f32>>>,
        da: Option<PyReadonlyArray2<'py, f32>>,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        guard(|| {
            let tex = self.configured(filter, wrap, border)?;
            let uvs = rows::<f32, 2>(&uv)?;
            let dxs = dx.as_ref().map(rows::<f32, 2>).transpose()?;
            let dys = dy.as_ref().map(rows::<f32, 2>).transpose()?;
            let das = da.as_ref().map(rows::<f32, 4>).transpose()?;
            let n = uvs.len() / 2;
            let run = move |o: &mut [Rgba]| match das {
                Some(j) => tex.sample_jacobians(uvs, j, o),
                None => tex.sample_arrays(uvs, dxs, dys, o),
            };
            let Some(out) = out else {
                return rgba_array_on(py, threads, n, run);
            };
            into_out(&out, n, "float32", |o| {
                crate::pool::detach_on(py, threads, || run(as_rgba(o)))?.map_err(err)
            })?;
            Ok(out)
        })
    }

    /// `sample` with 8-bit results into `out` (n, 4) uint8: the float
    /// filter rounded in the texture's own encoding.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (uv, dx, dy, filter, wrap, border, out, threads=None))]
    fn sample_u8<'py>(
        &self,
        py: Python<'py>,
        uv: PyReadonlyArray2<'py, f32>,
        dx: Option<PyReadonlyArray2<'py, f32>>,
        dy: Option<PyReadonlyArray2<'py, f32>>,
        filter: &str,
        wrap: Option<&str>,
        border: [f32; 4],
        out: Bound<'py, PyArray2<u8>>,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyArray2<u8>>> {
        guard(|| {
            let tex = self.configured(filter, wrap, border)?;
            let uvs = rows::<f32, 2>(&uv)?;
            let dxs = dx.as_ref().map(rows::<f32, 2>).transpose()?;
            let dys = dy.as_ref().map(rows::<f32, 2>).transpose()?;
            let n = uvs.len() / 2;
            into_out(&out, n, "uint8", |o| {
                let o = crate::arrays::as_rgba8(o);
                crate::pool::detach_on(py, threads, || tex.sample_arrays_u8(uvs, dxs, dys, o))?
                    .map_err(err)
            })?;
            Ok(out)
        })
    }

    /// Lookups at explicit mip levels (n,), blended ("linear") or the level
    /// below ("floor").
    fn sample_at_levels<'py>(
        &self,
        py: Python<'py>,
        uv: PyReadonlyArray2<'py, f32>,
        levels: numpy::PyReadonlyArray1<'py, f32>,
        blend: &str,
        wrap: &str,
        border: [f32; 4],
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        guard(|| {
            let blend = match blend {
                "linear" => LevelBlend::Linear,
                "floor" => LevelBlend::Floor,
                other => {
                    return Err(value_error(format!(
                        "unknown level blend '{other}'; expected linear or floor"
                    )))
                }
            };
            let flat = rows::<f32, 2>(&uv)?;
            let uvs: Vec<Vec2> = (0..flat.len() / 2)
                .map(|i| Vec2::from_array(row(flat, i)))
                .collect();
            let lods = levels
                .as_slice()
                .map_err(|e| value_error(e.to_string()))?
                .to_vec();
            let tex = self
                .inner
                .clone()
                .with_wrap(Wrap2::both(parse::<WrapMode>(wrap)?))
                .with_border(Rgba::new(border[0], border[1], border[2], border[3]));
            rgba_array(py, uvs.len(), move |out| {
                tex.sample_at_levels(&uvs, &lods, blend, out)
            })
        })
    }
}

/// `write(values)` into `out`, which must be C-contiguous (`dtype` names
/// its element type in the error) and (n, 4).
fn into_out<T: numpy::Element>(
    out: &Bound<'_, PyArray2<T>>,
    n: usize,
    dtype: &str,
    write: impl FnOnce(&mut [T]) -> PyResult<()>,
) -> PyResult<()> {
    let mut view = out.readwrite();
    if view.shape() != [n, 4] {
        return Err(value_error(format!(
            "out must have shape ({n}, 4) for {n} lookups; got {:?}",
            view.shape()
        )));
    }
    let o = view
        .as_slice_mut()
        .map_err(|_| value_error(format!("out must be C-contiguous {dtype}")))?;
    write(o)
}

/// A summed-area table (Crow 1984) of an (H, W, 4) float image.
#[pyclass(module = "texkit._native", frozen)]
pub(crate) struct SummedAreaTable {
    inner: Sat,
}

#[pymethods]
impl SummedAreaTable {
    #[new]
    fn new(py: Python<'_>, data: PyReadonlyArray3<'_, f32>) -> PyResult<Self> {
        guard(|| {
            let shape = data.shape();
            if shape[2] != 4 {
                return Err(value_error(format!("expected (H, W, 4), got {shape:?}")));
            }
            let (w, h) = (
                u32::try_from(shape[1]).map_err(|_| value_error("width beyond 2^32"))?,
                u32::try_from(shape[0]).map_err(|_| value_error("height beyond 2^32"))?,
            );
            let texels = data.as_slice().map_err(|e| value_error(e.to_string()))?;
            // Read in place from numpy's buffer, with the GIL released.
            let inner =
                crate::pool::detach(py, || Sat::from_rgba_floats(w, h, texels)).map_err(err)?;
            Ok(SummedAreaTable { inner })
        })
    }

    /// Box means: boxes (n, 4) as x0, y0, x1, y1 in texels.
    fn box_mean<'py>(
        &self,
        py: Python<'py>,
        boxes: PyReadonlyArray2<'py, f64>,
        wrap: &str,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        guard(|| {
            let flat = rows::<f64, 4>(&boxes)?;
            let b: Vec<[f64; 4]> = (0..flat.len() / 4).map(|i| row(flat, i)).collect();
            let wrap = Wrap2::both(parse::<WrapMode>(wrap)?);
            let table = &self.inner;
            rgba_array(py, b.len(), move |out| {
                for (o, [x0, y0, x1, y1]) in out.iter_mut().zip(b) {
                    *o = table.box_mean(x0, y0, x1, y1, wrap, Rgba::TRANSPARENT);
                }
                Ok(())
            })
        })
    }
}

/// Nearest or bilinear lookups of a caller's (H, W, C) float32 texels,
/// read in place (no copy, no pyramid): (n, C), into `out` when given.
#[pyfunction]
#[pyo3(signature = (tex, uv, filter, wrap, border, out=None))]
pub(crate) fn sample_texels<'py>(
    py: Python<'py>,
    tex: PyReadonlyArray3<'py, f32>,
    uv: PyReadonlyArray2<'py, f32>,
    filter: &str,
    wrap: &str,
    border: [f32; 4],
    out: Option<Bound<'py, PyArray2<f32>>>,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    guard(|| {
        use numpy::IntoPyArray;
        use texkit::texture::borrowed::{sample_slice, TexelSlice};
        let [h, w, c] = [tex.shape()[0], tex.shape()[1], tex.shape()[2]];
        let data = tex
            .as_slice()
            .map_err(|_| value_error("tex must be C-contiguous float32"))?;
        let side =
            |n: usize| u32::try_from(n).map_err(|_| value_error(format!("a side of {n} texels")));
        let texels = TexelSlice::new(data, side(w)?, side(h)?, c).map_err(err)?;
        let uvs = rows::<f32, 2>(&uv)?;
        let n = uvs.len() / 2;
        let filter: texkit::Filter = parse(filter)?;
        let wrap = Wrap2::both(parse::<WrapMode>(wrap)?);
        let border = texkit::glam::Vec4::from_array(border);
        let run = |o: &mut [f32]| {
            crate::pool::detach(py, || sample_slice(&texels, uvs, filter, wrap, border, o))
                .map_err(err)
        };
        if let Some(out) = out {
            {
                let mut view = out.readwrite();
                if view.shape() != [n, c] {
                    return Err(value_error(format!(
                        "out must have shape ({n}, {c}); got {:?}",
                        view.shape()
                    )));
                }
                run(view
                    .as_slice_mut()
                    .map_err(|_| value_error("out must be C-contiguous float32"))?)?;
            }
            return Ok(out);
        }
        let mut o = vec![0f32; n * c];
        run(&mut o)?;
        Ok(numpy::ndarray::Array2::from_shape_vec((n, c), o)
            .map_err(|e| value_error(e.to_string()))?
            .into_pyarray(py))
    })
}

/// nvdiffrast's mip level of each lookup, from its uv_da (n, 4) as (du/dX,
/// du/dY, dv/dX, dv/dY) on a `width` x `height` texture: 0.5 log2 of the
/// larger eigenvalue of J^T J in texels (the major singular value), plus
/// `bias` (the bias alone without uv_da), clamped to [0, cap]. Returns
/// isotropic footprints (n, 2) x 2 whose `component` level of detail is
/// that level, for the lane form of trilinear, and the levels (n,) when
/// `levels` is set. The footprint's side is 2^level = sqrt(major) 2^bias,
/// clamped to [1, 2^cap]: no logarithm unless the levels are wanted.
#[pyfunction]
#[pyo3(signature = (da, bias, width, height, cap, levels))]
#[allow(clippy::type_complexity, clippy::too_many_arguments)]
pub(crate) fn nv_levels<'py>(
    py: Python<'py>,
    da: Option<PyReadonlyArray2<'py, f32>>,
    bias: Option<numpy::PyReadonlyArray1<'py, f32>>,
    width: u32,
    height: u32,
    cap: f32,
    levels: bool,
) -> PyResult<(
    Option<Bound<'py, numpy::PyArray1<f32>>>,
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray2<f32>>,
)> {
    guard(|| {
        use numpy::IntoPyArray;
        let da = da.as_ref().map(rows::<f32, 4>).transpose()?;
        let bias = crate::arrays::optional_slice(&bias, "mip_level_bias")?;
        let n = match (da, bias) {
            (Some(d), Some(b)) if d.len() / 4 != b.len() => {
                return Err(value_error(format!(
                    "{} derivatives for {} biases",
                    d.len() / 4,
                    b.len()
                )))
            }
            (Some(d), _) => d.len() / 4,
            (None, Some(b)) => b.len(),
            (None, None) => return Err(value_error("nv_levels needs uv_da or a bias")),
        };
        let (w, h) = (width as f32, height as f32);
        let top = cap.exp2();
        // 2^level of lookup i.
        let side = |i: usize| -> f32 {
            let mut s = 1.0f32;
            if let Some(d) = da {
                let (dsdx, dsdy) = (d[4 * i] * w, d[4 * i + 1] * w);
                let (dtdx, dtdy) = (d[4 * i + 2] * h, d[4 * i + 3] * h);
                let a = dsdx * dsdx + dtdx * dtdx;
                let b = dsdy * dsdy + dtdy * dtdy;
                let c = dsdx * dsdy + dtdx * dtdy;
                s = (0.5 * (a + b) + (0.25 * (a - b) * (a - b) + c * c).sqrt()).sqrt();
            }
            if let Some(b) = bias {
                s *= b[i].exp2();
            }
            // NaN reads level 0, as a zero footprint does.
            if s.is_nan() {
                1.0
            } else {
                s.clamp(1.0, top)
            }
        };
        let mut lv = vec![0f32; if levels { n } else { 0 }];
        let mut dx = vec![0f32; 2 * n];
        let mut dy = vec![0f32; 2 * n];
        crate::pool::detach(py, || {
            use rayon::prelude::*;
            const CHUNK: usize = 1024;
            dx.par_chunks_mut(2 * CHUNK)
                .zip(dy.par_chunks_mut(2 * CHUNK))
                .enumerate()
                .for_each(|(k, (x, y))| {
                    for j in 0..x.len() / 2 {
                        let s = side(k * CHUNK + j);
                        x[2 * j] = s / w;
                        y[2 * j + 1] = s / h;
                    }
                });
            for (i, l) in lv.iter_mut().enumerate() {
                *l = side(i).log2();
            }
        });
        let pair = |v: Vec<f32>| {
            numpy::ndarray::Array2::from_shape_vec((n, 2), v)
                .map_err(|e| value_error(e.to_string()))
                .map(|a| a.into_pyarray(py))
        };
        Ok((levels.then(|| lv.into_pyarray(py)), pair(dx)?, pair(dy)?))
    })
}
