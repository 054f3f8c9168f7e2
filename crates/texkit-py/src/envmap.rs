//! Environment maps: conversion, irradiance, SH9 and lookups.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyArray3, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::prelude::*;
use texkit::envmap::irradiance::{irradiance_map, IrradianceMethod};
use texkit::envmap::{EnvCoord, EnvKind, EnvironmentMap};
use texkit::glam::Vec3;
use texkit::FilterOptions;

use crate::arrays::{array_image, image_array, rgba_array, row, rows};
use crate::errors::{err, guard, parse, value_error};

pub(crate) fn env_of(
    img: &PyReadonlyArray3<'_, f32>,
    kind: &str,
    filter: &str,
) -> PyResult<EnvironmentMap> {
    let kind: EnvKind = parse(kind)?;
    let options: FilterOptions = parse(filter)?;
    EnvironmentMap::from_image(array_image(img)?, kind)
        .and_then(|e| e.with_filter(options))
        .map_err(err)
}

/// Converts an environment map image between layouts.
#[pyfunction]
pub(crate) fn env_convert<'py>(
    py: Python<'py>,
    image: PyReadonlyArray3<'py, f32>,
    kind: &str,
    to: &str,
    size: u32,
    filter: &str,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    guard(|| {
        let env = env_of(&image, kind, filter)?;
        let to: EnvKind = parse(to)?;
        let out = py.detach(move || env.convert(to, size)).map_err(err)?;
        image_array(py, &out.to_image())
    })
}

/// The diffuse (E / pi) map of an environment map image.
#[pyfunction]
pub(crate) fn env_irradiance<'py>(
    py: Python<'py>,
    image: PyReadonlyArray3<'py, f32>,
    kind: &str,
    method: &str,
    to: &str,
    size: u32,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    guard(|| {
        let env = env_of(&image, kind, "trilinear")?;
        let method: IrradianceMethod = parse(method)?;
        let to: EnvKind = parse(to)?;
        let out = py
            .detach(move || irradiance_map(&env, method, to, size))
            .map_err(err)?;
        image_array(py, &out.to_image())
    })
}

/// The nine SH coefficients (9, 3) of an environment map image.
#[pyfunction]
pub(crate) fn env_sh9<'py>(
    py: Python<'py>,
    image: PyReadonlyArray3<'py, f32>,
    kind: &str,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    guard(|| {
        let env = env_of(&image, kind, "trilinear")?;
        let c = py.detach(move || env.sh9().coefficients);
        let data: Vec<f32> = c.iter().flat_map(|v| v.to_array()).collect();
        Ok(Array2::from_shape_vec((9, 3), data)
            .map_err(|e| value_error(e.to_string()))?
            .into_pyarray(py))
    })
}

/// Filtered environment lookups: directions (n, 3) with derivatives or None.
#[pyfunction]
#[pyo3(signature = (image, kind, dirs, dx, dy, filter))]
pub(crate) fn env_sample<'py>(
    py: Python<'py>,
    image: PyReadonlyArray3<'py, f32>,
    kind: &str,
    dirs: PyReadonlyArray2<'py, f32>,
    dx: Option<PyReadonlyArray2<'py, f32>>,
    dy: Option<PyReadonlyArray2<'py, f32>>,
    filter: &str,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    guard(|| {
        let env = env_of(&image, kind, filter)?;
        let d = rows::<f32, 3>(&dirs)?;
        let ddx = dx.as_ref().map(rows::<f32, 3>).transpose()?;
        let ddy = dy.as_ref().map(rows::<f32, 3>).transpose()?;
        let coords: Vec<EnvCoord> = (0..d.len() / 3)
            .map(|i| {
                let g = |a: Option<&[f32]>| a.map_or(Vec3::ZERO, |a| Vec3::from_array(row(a, i)));
                EnvCoord {
                    dir: Vec3::from_array(row(d, i)),
                    dx: g(ddx),
                    dy: g(ddy),
                }
            })
            .collect();
        rgba_array(py, coords.len(), move |out| env.sample_many(&coords, out))
    })
}
