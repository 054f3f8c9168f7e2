//! The adjoints of `texkit::texture::grad` on numpy arrays: the pyramid of
//! an (H, W, C) float32 texture, its adjoint, and the gradients of a batch
//! of lookups. `texkit.texture_grad` (python/texkit/_grad.py) is built on
//! these.

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray1, PyReadonlyArray2,
    PyReadonlyArray3, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use texkit::texture::grad::cube::{cube_grad as cube_adjoint, CubeLookups};
use texkit::texture::grad::pyramid::{adjoint, build, FloatLevel};
use texkit::texture::grad::{
    texture_forward, texture_grad as grad, GradFilter, GradOptions, Level, Levels, Lookups,
};
use texkit::{MipFilter, Wrap2, WrapMode};

use crate::arrays::{optional_slice, rows_of};
use crate::errors::{err, guard, parse, value_error};

type Levels3<'py> = Vec<PyReadonlyArray3<'py, f32>>;

fn side(n: usize) -> PyResult<u32> {
    u32::try_from(n).map_err(|_| value_error(format!("a side of {n} texels")))
}

/// The levels' shapes and texels, checked.
fn levels_of<'a>(levels: &'a [PyReadonlyArray3<'_, f32>]) -> PyResult<Levels<'a>> {
    let c = levels.first().map_or(0, |l| l.shape()[2]);
    let mut out = Vec::with_capacity(levels.len());
    for (k, l) in levels.iter().enumerate() {
        let s = l.shape();
        if s[2] != c {
            return Err(value_error(format!(
                "mip level {k} has {} channels; level 0 has {c}",
                s[2]
            )));
        }
        out.push(Level {
            width: side(s[1])?,
            height: side(s[0])?,
            texels: l
                .as_slice()
                .map_err(|_| value_error(format!("mip level {k} must be C-contiguous float32")))?,
        });
    }
    Levels::new(c, out).map_err(err)
}

fn to_array3<'py>(py: Python<'py>, l: FloatLevel, c: usize) -> PyResult<Bound<'py, PyArray3<f32>>> {
    Ok(
        Array3::from_shape_vec((l.height as usize, l.width as usize, c), l.texels)
            .map_err(|e| value_error(e.to_string()))?
            .into_pyarray(py),
    )
}

/// `dy`'s values, checked to be the (n, C) output's gradient.
fn dy_rows<'a>(dy: &'a PyReadonlyArray2<'_, f32>, n: usize, c: usize) -> PyResult<&'a [f32]> {
    if dy.shape() != [n, c] {
        return Err(value_error(format!(
            "dy has shape {:?}; the lookups' output is ({n}, {c})",
            dy.shape()
        )));
    }
    dy.as_slice()
        .map_err(|_| value_error("dy must be C-contiguous float32"))
}

/// Gradient buffers of `levels` as (H_k, W_k, C) arrays.
fn level_arrays<'py>(
    py: Python<'py>,
    levels: &Levels,
    grads: Vec<Vec<f32>>,
) -> PyResult<Vec<Bound<'py, PyArray3<f32>>>> {
    levels
        .levels()
        .iter()
        .zip(grads)
        .map(|(l, texels)| {
            to_array3(
                py,
                FloatLevel {
                    width: l.width,
                    height: l.height,
                    texels,
                },
                levels.channels(),
            )
        })
        .collect()
}

/// Per-lookup gradients of K numbers as an (n, K) array.
fn rows_array<'py, const K: usize>(
    py: Python<'py>,
    rows: Option<Vec<[f32; K]>>,
) -> PyResult<Option<Bound<'py, PyArray2<f32>>>> {
    rows.map(|v| {
        let n = v.len();
        Ok(Array2::from_shape_vec((n, K), v.into_flattened())
            .map_err(|e| value_error(e.to_string()))?
            .into_pyarray(py))
    })
    .transpose()
}

fn mip_filter(name: &str) -> PyResult<MipFilter> {
    parse(name)
}

/// Every level of the pyramid over `tex` (H, W, C) by `filter` (box,
/// kaiser, lanczos), level 0 (a copy) first: the levels the forward pass
/// builds.
#[pyfunction]
#[pyo3(signature = (tex, filter="box"))]
pub(crate) fn build_pyramid<'py>(
    py: Python<'py>,
    tex: PyReadonlyArray3<'py, f32>,
    filter: &str,
) -> PyResult<Vec<Bound<'py, PyArray3<f32>>>> {
    guard(|| {
        let filter = mip_filter(filter)?;
        let s = tex.shape().to_vec();
        let data = tex
            .as_slice()
            .map_err(|_| value_error("tex must be C-contiguous float32"))?;
        let (w, h) = (side(s[1])?, side(s[0])?);
        if w == 0 || h == 0 || s[2] == 0 {
            return Err(value_error(format!(
                "tex must have texels and channels; got shape {s:?}"
            )));
        }
        let levels = crate::pool::detach(py, || build(data, w, h, s[2], filter, Wrap2::default()))
            .map_err(err)?;
        levels.into_iter().map(|l| to_array3(py, l, s[2])).collect()
    })
}

/// The gradient with respect to level 0 of gradients `grads` on the
/// levels of the pyramid `levels` (from `build_pyramid` with `filter`).
#[pyfunction]
#[pyo3(signature = (levels, grads, filter="box"))]
pub(crate) fn pyramid_adjoint<'py>(
    py: Python<'py>,
    levels: Levels3<'py>,
    grads: Levels3<'py>,
    filter: &str,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    guard(|| {
        let filter = mip_filter(filter)?;
        let lv = levels_of(&levels)?;
        if grads.len() > levels.len() || grads.is_empty() {
            return Err(value_error(format!(
                "{} gradient levels for {} levels",
                grads.len(),
                levels.len()
            )));
        }
        let c = lv.channels();
        let mut gs = Vec::new();
        for (k, g) in grads.iter().enumerate() {
            if g.shape() != levels[k].shape() {
                return Err(value_error(format!(
                    "gradient of level {k} has shape {:?}; the level is {:?}",
                    g.shape(),
                    levels[k].shape()
                )));
            }
            gs.push(
                g.as_slice()
                    .map_err(|_| value_error("gradients must be C-contiguous float32"))?
                    .to_vec(),
            );
        }
        let g0 = crate::pool::detach(py, || adjoint(&lv, gs, filter, Wrap2::default()));
        let l0 = lv.levels()[0];
        to_array3(
            py,
            FloatLevel {
                width: l0.width,
                height: l0.height,
                texels: g0,
            },
            c,
        )
    })
}

fn options(
    filter: &str,
    wrap: &str,
    max_level: Option<u32>,
    max_aniso: u16,
) -> PyResult<GradOptions> {
    let mut o = GradOptions::new(parse::<GradFilter>(filter)?);
    o.wrap = Wrap2::both(parse::<WrapMode>(wrap)?);
    o.max_level = max_level;
    o.max_aniso = max_aniso;
    Ok(o)
}

/// (level gradients, uv (n, 2), uv_da (n, 4), bias (n,)), each None where
/// the filter has no such gradient or the input was not given.
type GradTuple<'py> = (
    Vec<Bound<'py, PyArray3<f32>>>,
    Option<Bound<'py, PyArray2<f32>>>,
    Option<Bound<'py, PyArray2<f32>>>,
    Option<Bound<'py, PyArray1<f32>>>,
);

/// The gradients of sum(dy * lookups) of `uv` (n, 2), `uv_da` (n, 4),
/// `bias` (n,) on `levels` (each (H_k, W_k, C)), `dy` (n, C). With
/// `fold` (a mip filter), `levels` is the pyramid that filter built and
/// the result has level 0's gradient alone, the others carried back to it.
#[pyfunction]
#[pyo3(signature = (levels, uv, uv_da, bias, dy, filter, wrap, max_level=None, max_aniso=16, threads=None, fold=None))]
#[allow(clippy::too_many_arguments)] // nvdiffrast's arguments, one each
pub(crate) fn texture_grad<'py>(
    py: Python<'py>,
    levels: Levels3<'py>,
    uv: PyReadonlyArray2<'py, f32>,
    uv_da: Option<PyReadonlyArray2<'py, f32>>,
    bias: Option<PyReadonlyArray1<'py, f32>>,
    dy: PyReadonlyArray2<'py, f32>,
    filter: &str,
    wrap: &str,
    max_level: Option<u32>,
    max_aniso: u16,
    threads: Option<usize>,
    fold: Option<&str>,
) -> PyResult<GradTuple<'py>> {
    guard(|| {
        let opts = options(filter, wrap, max_level, max_aniso)?;
        let lv = levels_of(&levels)?;
        let c = lv.channels();
        let lk = Lookups {
            uv: rows_of::<f32, 2>(&uv)?,
            uv_da: uv_da.as_ref().map(rows_of::<f32, 4>).transpose()?,
            bias: optional_slice(&bias, "mip_level_bias")?,
        };
        let n = lk.uv.len();
        let dys = dy_rows(&dy, n, c)?;
        let fold = fold.map(mip_filter).transpose()?;
        let g = crate::pool::detach_on(py, threads, || {
            grad(&lv, &lk, dys, &opts).map(|mut g| {
                if let Some(f) = fold {
                    // Every level's gradient carried back to level 0.
                    g.levels = vec![adjoint(
                        &lv,
                        std::mem::take(&mut g.levels),
                        f,
                        Wrap2::default(),
                    )];
                }
                g
            })
        })?
        .map_err(err)?;
        Ok((
            level_arrays(py, &lv, g.levels)?,
            rows_array(py, g.uv)?,
            rows_array(py, g.uv_da)?,
            g.bias.map(|v| Array1::from_vec(v).into_pyarray(py)),
        ))
    })
}

/// The lookups as the adjoint's taps sum them (n, C): the function
/// `texture_grad` differentiates, for tests.
#[pyfunction]
#[pyo3(signature = (levels, uv, uv_da, bias, filter, wrap, max_level=None, max_aniso=16))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn texture_taps<'py>(
    py: Python<'py>,
    levels: Levels3<'py>,
    uv: PyReadonlyArray2<'py, f32>,
    uv_da: Option<PyReadonlyArray2<'py, f32>>,
    bias: Option<PyReadonlyArray1<'py, f32>>,
    filter: &str,
    wrap: &str,
    max_level: Option<u32>,
    max_aniso: u16,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    guard(|| {
        let opts = options(filter, wrap, max_level, max_aniso)?;
        let lv = levels_of(&levels)?;
        let lk = Lookups {
            uv: rows_of::<f32, 2>(&uv)?,
            uv_da: uv_da.as_ref().map(rows_of::<f32, 4>).transpose()?,
            bias: optional_slice(&bias, "mip_level_bias")?,
        };
        let out = crate::pool::detach(py, || texture_forward(&lv, &lk, &opts)).map_err(err)?;
        Ok(Array2::from_shape_vec((lk.uv.len(), lv.channels()), out)
            .map_err(|e| value_error(e.to_string()))?
            .into_pyarray(py))
    })
}

/// (level gradients, dir (n, 3), uv_da (n, 6), bias (n,)) of cube lookups.
type CubeTuple<'py> = (
    Vec<Bound<'py, PyArray3<f32>>>,
    Option<Bound<'py, PyArray2<f32>>>,
    Option<Bound<'py, PyArray2<f32>>>,
    Option<Bound<'py, PyArray1<f32>>>,
);

/// The gradients of sum(dy * lookups) of cube-map lookups: `levels` each
/// (6 N_k, N_k, C), the six faces stacked in OpenGL's order; `dirs` (n, 3),
/// `uv_da` (n, 6) as (dx/dX, dx/dY, dy/dX, dy/dY, dz/dX, dz/dY), `bias`
/// (n,), `dy` (n, C).
#[pyfunction]
#[pyo3(signature = (levels, dirs, uv_da, bias, dy, filter, max_level=None, threads=None))]
#[allow(clippy::too_many_arguments)] // nvdiffrast's arguments, one each
pub(crate) fn cube_grad<'py>(
    py: Python<'py>,
    levels: Levels3<'py>,
    dirs: PyReadonlyArray2<'py, f32>,
    uv_da: Option<PyReadonlyArray2<'py, f32>>,
    bias: Option<PyReadonlyArray1<'py, f32>>,
    dy: PyReadonlyArray2<'py, f32>,
    filter: &str,
    max_level: Option<u32>,
    threads: Option<usize>,
) -> PyResult<CubeTuple<'py>> {
    guard(|| {
        let mut opts = GradOptions::new(parse::<GradFilter>(filter)?);
        opts.max_level = max_level;
        let c = levels.first().map_or(0, |l| l.shape()[2]);
        let mut stack = Vec::with_capacity(levels.len());
        for (k, l) in levels.iter().enumerate() {
            let s = l.shape();
            stack.push(Level {
                width: side(s[1])?,
                height: side(s[0])?,
                texels: l.as_slice().map_err(|_| {
                    value_error(format!("cube level {k} must be C-contiguous float32"))
                })?,
            });
        }
        let lv = Levels::cube(c, stack).map_err(err)?;
        let lk = CubeLookups {
            dir: rows_of::<f32, 3>(&dirs)?,
            uv_da: uv_da.as_ref().map(rows_of::<f32, 6>).transpose()?,
            bias: optional_slice(&bias, "mip_level_bias")?,
        };
        let n = lk.dir.len();
        let dys = dy_rows(&dy, n, c)?;
        let g = crate::pool::detach_on(py, threads, || cube_adjoint(&lv, &lk, dys, &opts))?
            .map_err(err)?;
        Ok((
            level_arrays(py, &lv, g.levels)?,
            rows_array(py, g.dir)?,
            rows_array(py, g.uv_da)?,
            g.bias.map(|v| Array1::from_vec(v).into_pyarray(py)),
        ))
    })
}
