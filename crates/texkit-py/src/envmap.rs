//! Environment maps: conversion, irradiance, SH9 and lookups.

use numpy::ndarray::Array2;
use numpy::{
    IntoPyArray, PyArray2, PyArray3, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3,
    PyReadonlyArray4, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use texkit::envmap::irradiance::{irradiance_map, IrradianceMethod};
use texkit::envmap::{CubeMap, EnvCoord, EnvKind, EnvironmentMap};
use texkit::glam::{Vec2, Vec3, Vec4};
use texkit::texture::{level_of_detail, LevelBlend};
use texkit::{FilterOptions, LodRule, Rgba};

use crate::arrays::{array_image, floats_image, image_array, rgba_array, row, rows};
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
        let out = crate::pool::detach(py, move || env.convert(to, size)).map_err(err)?;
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
        let out =
            crate::pool::detach(py, move || irradiance_map(&env, method, to, size)).map_err(err)?;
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
        let c = crate::pool::detach(py, move || env.sh9().coefficients);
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

/// A cube map built once from six faces, for nvdiffrast's
/// `boundary_mode='cube'` lookups.
#[pyclass(module = "texkit._native", frozen)]
pub(crate) struct CubeTexture {
    env: EnvironmentMap,
}

#[pymethods]
impl CubeTexture {
    /// From (6, N, N, 4) float32 faces in OpenGL's order (+x, -x, +y, -y,
    /// +z, -z); each face gets its box pyramid.
    #[staticmethod]
    fn from_faces(py: Python<'_>, faces: PyReadonlyArray4<'_, f32>) -> PyResult<Self> {
        guard(|| {
            let shape = faces.shape().to_vec();
            if shape.len() != 4 || shape[0] != 6 || shape[3] != 4 {
                return Err(value_error(format!(
                    "cube faces must be (6, N, N, 4); got {shape:?}"
                )));
            }
            let data = faces
                .as_slice()
                .map_err(|_| value_error("cube faces must be C-contiguous float32"))?;
            let (h, w) = (shape[1], shape[2]);
            let side = |n: usize| {
                u32::try_from(n).map_err(|_| value_error(format!("a face side of {n} texels")))
            };
            let (wu, hu) = (side(w)?, side(h)?);
            let per = w * h * 4;
            let env = crate::pool::detach(py, || {
                let faces = (0..6)
                    .map(|f| floats_image(wu, hu, &data[f * per..(f + 1) * per]))
                    .collect::<texkit::Result<Vec<_>>>()?;
                let faces: [texkit::Image<Rgba>; 6] =
                    faces.try_into().expect("six faces were made");
                CubeMap::from_faces(faces).map(EnvironmentMap::from_cube)
            })
            .map_err(err)?;
            Ok(CubeTexture { env })
        })
    }

    /// nvdiffrast's cube lookups: directions (n, 3), `da` (n, 6) as
    /// (dx/dX, dx/dY, dy/dX, dy/dY, dz/dX, dz/dY) or None, `bias` (n,) or
    /// None; `mode` nearest, linear, linear-mipmap-nearest or
    /// linear-mipmap-linear; the level (the face footprint's major singular
    /// value, plus the bias) clamped to [0, cap]. Zero or non-finite
    /// directions read zeros. Returns (n, 4).
    #[pyo3(signature = (dirs, da, bias, mode, cap))]
    fn sample_nv<'py>(
        &self,
        py: Python<'py>,
        dirs: PyReadonlyArray2<'py, f32>,
        da: Option<PyReadonlyArray2<'py, f32>>,
        bias: Option<PyReadonlyArray1<'py, f32>>,
        mode: &str,
        cap: f32,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        guard(|| {
            let mips = match mode {
                "nearest" | "linear" => None,
                "linear-mipmap-nearest" => Some(LevelBlend::Floor),
                "linear-mipmap-linear" => Some(LevelBlend::Linear),
                other => {
                    return Err(value_error(format!(
                        "unknown cube filter_mode '{other}'; expected one of: nearest, linear, linear-mipmap-nearest, linear-mipmap-linear"
                    )))
                }
            };
            let d = rows::<f32, 3>(&dirs)?;
            let n = d.len() / 3;
            let da = da.as_ref().map(rows::<f32, 6>).transpose()?;
            let bias = crate::arrays::optional_slice(&bias, "mip_level_bias")?;
            if da.is_some_and(|a| a.len() != 6 * n) || bias.is_some_and(|b| b.len() != n) {
                return Err(value_error(format!(
                    "{n} directions need {n} rows of uv_da and of mip_level_bias"
                )));
            }
            let env = &self.env;
            let cube = env.as_cube().expect("a CubeTexture holds a cube map");
            let size = Vec2::splat(cube.size() as f32);
            let nearest = mode == "nearest";
            let one = move |i: usize| -> Vec4 {
                let at = |a: &[f32], k: usize| a[6 * i + k];
                let (dx, dy) = da.map_or((Vec3::ZERO, Vec3::ZERO), |a| {
                    (
                        Vec3::new(at(a, 0), at(a, 2), at(a, 4)),
                        Vec3::new(at(a, 1), at(a, 3), at(a, 5)),
                    )
                });
                let c = EnvCoord {
                    dir: Vec3::from_array(row(d, i)),
                    dx,
                    dy,
                };
                let Some((face, t)) = env.tex_coord(&c) else {
                    return Vec4::ZERO;
                };
                if nearest {
                    return cube.nearest(face, t.uv);
                }
                let Some(blend) = mips else {
                    return cube.lookup_level(face, t.uv, 0.0, LevelBlend::Linear);
                };
                let mut level = if da.is_some() {
                    level_of_detail(t.dx, t.dy, size, LodRule::Major)
                } else {
                    0.0
                };
                if let Some(b) = bias {
                    level += b[i];
                }
                // As nvdiffrast's fminf(fmaxf(level, 0), cap): NaN reads 0.
                let level = if level.is_nan() {
                    0.0
                } else {
                    level.clamp(0.0, cap)
                };
                cube.lookup_level(face, t.uv, level, blend)
            };
            rgba_array(py, n, move |out| {
                use rayon::prelude::*;
                out.par_iter_mut()
                    .enumerate()
                    .for_each(|(i, o)| *o = one(i).into());
                Ok(())
            })
        })
    }
}
