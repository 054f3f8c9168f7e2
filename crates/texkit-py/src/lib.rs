//! `texkit._native`: the Rust side of the Python package. Thin functions
//! over the texkit crate that take and return contiguous numpy arrays
//! (shapes and dtypes are checked and converted by the Python layer in
//! `python/texkit/`, which also names the arguments as users see them) and
//! release the GIL around every kernel. Errors become the exception classes
//! the Python layer registers with `_set_errors`.

use std::path::Path;

use numpy::ndarray::Array2;
use numpy::{
    IntoPyArray, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray2, PyReadonlyArray3,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyDict;
use texkit::compare::{compare, detail_reference, parse_details, parse_filters, Variant};
use texkit::envmap::irradiance::{irradiance_map, IrradianceMethod};
use texkit::envmap::{EnvCoord, EnvKind, EnvironmentMap};
use texkit::glam::{DVec3, Vec2, Vec3};
use texkit::procedural::noise::{fbm, turbulence, Noise};
use texkit::procedural::solid::Solid;
use texkit::texture::{LevelBlend, SummedAreaTable as Sat};
use texkit::{
    render_reference, Aov, ColorSpace, FilterOptions, Image, MipFilter, MipMap, Rgba, Scene,
    Texture2D, Wrap2, WrapMode,
};

/// The exception classes of `texkit`, by kind, set once by the Python layer.
static ERRORS: PyOnceLock<Py<PyDict>> = PyOnceLock::new();

/// Registers the exception classes (a dict from kind to class).
#[pyfunction]
fn _set_errors(py: Python<'_>, classes: Bound<'_, PyDict>) -> PyResult<()> {
    let _ = ERRORS.set(py, classes.unbind());
    Ok(())
}

/// The Python exception of a texkit error.
fn err(e: texkit::Error) -> PyErr {
    use texkit::error::ArgKind;
    use texkit::Error as E;
    let kind = match &e {
        E::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => "not_found",
        E::Io { .. } => "io",
        E::Decode { .. } | E::Encode { .. } => "image",
        E::Parse { .. } | E::Scene { .. } => "scene",
        E::TooLarge { .. } | E::OverBudget { .. } => "size",
        E::UnknownValue { .. } => "unknown_value",
        E::InvalidArgument {
            kind: ArgKind::Filter,
            ..
        } => "filter",
        E::InvalidArgument {
            kind: ArgKind::Environment,
            ..
        } => "envmap",
        _ => "invalid",
    };
    let message = texkit::error::one_line(&e.to_string());
    Python::attach(|py| {
        let class = ERRORS
            .get(py)
            .and_then(|d| d.bind(py).get_item(kind).ok().flatten());
        match class {
            Some(c) => PyErr::from_value(
                c.call1((message.clone(),))
                    .unwrap_or_else(|e| e.into_value(py).into_bound(py).into_any()),
            ),
            None => PyValueError::new_err(message),
        }
    })
}

fn value_error(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}

fn parse<T: std::str::FromStr<Err = texkit::Error>>(s: &str) -> PyResult<T> {
    s.parse().map_err(err)
}

/// Views `out` (rows of four f32) as colours.
fn as_rgba(out: &mut [f32]) -> &mut [Rgba] {
    assert_eq!(out.len() % 4, 0);
    // SAFETY: `Rgba` is `#[repr(C)]` with exactly four f32 fields, so it has
    // f32's alignment and no padding; the length is a multiple of four.
    unsafe { std::slice::from_raw_parts_mut(out.as_mut_ptr().cast::<Rgba>(), out.len() / 4) }
}

/// A new (n, 4) f32 array filled by `fill` with the GIL released.
fn rgba_array<'py>(
    py: Python<'py>,
    n: usize,
    fill: impl FnOnce(&mut [Rgba]) -> texkit::Result<()> + Send,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let mut out = vec![0f32; n * 4];
    texkit::image::advise_huge_pages(&out);
    py.detach(|| fill(as_rgba(&mut out))).map_err(err)?;
    Ok(Array2::from_shape_vec((n, 4), out)
        .map_err(|e| value_error(e.to_string()))?
        .into_pyarray(py))
}

fn image_array<'py>(py: Python<'py>, img: &Image<Rgba>) -> PyResult<Bound<'py, PyArray3<f32>>> {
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
fn array_image(a: &PyReadonlyArray3<'_, f32>) -> PyResult<Image<Rgba>> {
    let shape = a.shape();
    if shape[2] != 4 {
        return Err(value_error(format!("expected (H, W, 4), got {shape:?}")));
    }
    let s = a.as_slice().map_err(|e| value_error(e.to_string()))?;
    let texels = s
        .chunks_exact(4)
        .map(|c| Rgba::new(c[0], c[1], c[2], c[3]))
        .collect();
    Image::from_vec(shape[1] as u32, shape[0] as u32, texels).map_err(err)
}

/// The rows of an (n, N) array, flat: row i is `[i * N..(i + 1) * N]`.
fn rows<'a, T: numpy::Element, const N: usize>(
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

/// Row `i` of a flat (n, N) slice.
#[inline]
fn row<T: Copy, const N: usize>(s: &[T], i: usize) -> [T; N] {
    std::array::from_fn(|k| s[i * N + k])
}

/// A mip-mapped texture.
#[pyclass(module = "texkit._native", frozen)]
struct Texture {
    inner: Texture2D,
}

#[pymethods]
impl Texture {
    /// From (H, W, 4) uint8 texels; `srgb` decodes the colour channels.
    #[staticmethod]
    fn from_rgba8(py: Python<'_>, data: PyReadonlyArray3<'_, u8>, srgb: bool) -> PyResult<Self> {
        let shape = data.shape().to_vec();
        let bytes = data.as_slice().map_err(|e| value_error(e.to_string()))?;
        let space = if srgb {
            ColorSpace::Srgb
        } else {
            ColorSpace::Linear
        };
        let (w, h) = (
            u32::try_from(shape[1]).map_err(|_| value_error("width beyond 2^32"))?,
            u32::try_from(shape[0]).map_err(|_| value_error("height beyond 2^32"))?,
        );
        // Decoded straight from numpy's buffer, with the GIL released.
        let mip = py
            .detach(|| {
                MipMap::from_rgba8_bytes(w, h, bytes, space, MipFilter::Box, Wrap2::default())
            })
            .map_err(err)?;
        Ok(Texture {
            inner: Texture2D::new(mip),
        })
    }

    /// From (H, W, 4) float32 texels in linear light.
    #[staticmethod]
    fn from_float(py: Python<'_>, data: PyReadonlyArray3<'_, f32>) -> PyResult<Self> {
        let img = array_image(&data)?;
        let inner = py.detach(|| Texture2D::from_image(img)).map_err(err)?;
        Ok(Texture { inner })
    }

    /// Reads an image file.
    #[staticmethod]
    fn load(py: Python<'_>, path: &str, srgb: bool) -> PyResult<Self> {
        let space = if srgb {
            ColorSpace::Srgb
        } else {
            ColorSpace::Linear
        };
        let path = path.to_owned();
        let inner = py
            .detach(|| Texture2D::load(&path, space, MipFilter::Box, WrapMode::Repeat))
            .map_err(err)?;
        Ok(Texture { inner })
    }

    #[getter]
    fn width(&self) -> u32 {
        self.inner.width()
    }

    #[getter]
    fn height(&self) -> u32 {
        self.inner.height()
    }

    fn level_count(&self) -> usize {
        self.inner.mipmap().level_count()
    }

    fn level<'py>(&self, py: Python<'py>, k: usize) -> PyResult<Bound<'py, PyArray3<f32>>> {
        if k >= self.level_count() {
            return Err(value_error(format!(
                "level {k}; the pyramid has levels 0 to {}",
                self.level_count() - 1
            )));
        }
        image_array(py, &self.inner.mipmap().level(k))
    }

    /// Filtered lookups: uv (n, 2), derivatives (n, 2) each or None; into
    /// `out` (n, 4) float32 when given, else into a new array.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (uv, dx, dy, filter, wrap, border, out=None))]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        uv: PyReadonlyArray2<'py, f32>,
        dx: Option<PyReadonlyArray2<'py, f32>>,
        dy: Option<PyReadonlyArray2<'py, f32>>,
        filter: &str,
        wrap: &str,
        border: [f32; 4],
        out: Option<Bound<'py, PyArray2<f32>>>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let options: FilterOptions = parse(filter)?;
        let wrap = Wrap2::both(parse::<WrapMode>(wrap)?);
        let uvs = rows::<f32, 2>(&uv)?;
        let dxs = dx.as_ref().map(rows::<f32, 2>).transpose()?;
        let dys = dy.as_ref().map(rows::<f32, 2>).transpose()?;
        let n = uvs.len() / 2;
        let tex = self
            .inner
            .clone()
            .with_filter(options)
            .with_wrap(wrap)
            .with_border(Rgba::new(border[0], border[1], border[2], border[3]));
        let Some(out) = out else {
            return rgba_array(py, n, move |o| tex.sample_arrays(uvs, dxs, dys, o));
        };
        {
            let mut view = out.readwrite();
            if view.shape() != [n, 4] {
                return Err(value_error(format!(
                    "out must have shape ({n}, 4) for {n} lookups; got {:?}",
                    view.shape()
                )));
            }
            let o = view
                .as_slice_mut()
                .map_err(|_| value_error("out must be C-contiguous float32"))?;
            py.detach(|| tex.sample_arrays(uvs, dxs, dys, as_rgba(o)))
                .map_err(err)?;
        }
        Ok(out)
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
    }
}

/// A summed-area table (Crow 1984) of an (H, W, 4) float image.
#[pyclass(module = "texkit._native", frozen)]
struct SummedAreaTable {
    inner: Sat,
}

#[pymethods]
impl SummedAreaTable {
    #[new]
    fn new(py: Python<'_>, data: PyReadonlyArray3<'_, f32>) -> PyResult<Self> {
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
        let inner = py
            .detach(|| Sat::from_rgba_floats(w, h, texels))
            .map_err(err)?;
        Ok(SummedAreaTable { inner })
    }

    /// Box means: boxes (n, 4) as x0, y0, x1, y1 in texels.
    fn box_mean<'py>(
        &self,
        py: Python<'py>,
        boxes: PyReadonlyArray2<'py, f64>,
        wrap: &str,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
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
    }
}

/// Renders TOML scene text (paths relative to `base`).
#[pyfunction]
#[pyo3(signature = (text, base, aov, width, height, spp))]
fn render_toml<'py>(
    py: Python<'py>,
    text: &str,
    base: &str,
    aov: &str,
    width: Option<u32>,
    height: Option<u32>,
    spp: Option<u32>,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let aov: Aov = parse(aov)?;
    let (text, base) = (text.to_owned(), base.to_owned());
    let img = py
        .detach(|| {
            let mut s = Scene::from_toml(&text, Path::new(&base))?;
            texkit::render::bake_environments(&mut s)?;
            if let Some(w) = width {
                s.output.width = w;
            }
            if let Some(h) = height {
                s.output.height = h;
            }
            if let Some(n) = spp {
                s.output.spp = n;
            }
            texkit::render(&s, aov, &|_, _| {})
        })
        .map_err(err)?;
    image_array(py, &img)
}

/// `texkit compare` on TOML scene text: a list of dicts.
#[pyfunction]
#[pyo3(signature = (text, base, filters, details, reference_spp, runs))]
fn compare_toml<'py>(
    py: Python<'py>,
    text: &str,
    base: &str,
    filters: Option<&str>,
    details: Option<&str>,
    reference_spp: u32,
    runs: u32,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let (text, base) = (text.to_owned(), base.to_owned());
    let (filters, details) = (filters.map(str::to_owned), details.map(str::to_owned));
    let rows = py
        .detach(move || {
            let mut scene = Scene::from_toml(&text, Path::new(&base))?;
            texkit::render::bake_environments(&mut scene)?;
            let (variants, reference) = match &details {
                Some(d) => (
                    parse_details(d)?
                        .into_iter()
                        .map(Variant::Detail)
                        .collect::<Vec<_>>(),
                    detail_reference(&scene, reference_spp.clamp(1, 8), &|_, _| {})?,
                ),
                None => {
                    let f = filters
                        .as_deref()
                        .unwrap_or("nearest,bilinear,trilinear,aniso,ewa,sat");
                    let mut s = scene.clone();
                    s.output.spp = reference_spp;
                    (
                        parse_filters(f)?.into_iter().map(Variant::Filter).collect(),
                        render_reference(&s, 4 * reference_spp, &|_, _| {})?,
                    )
                }
            };
            compare(&scene, &variants, &reference, runs, &|_| {})
        })
        .map_err(err)?;
    rows.into_iter()
        .map(|r| {
            let d = PyDict::new(py);
            let kind = match r.variant {
                Variant::Filter(_) => "filter",
                Variant::Detail(_) => "detail",
            };
            d.set_item(kind, r.variant.to_string())?;
            d.set_item("rmse", r.rmse)?;
            d.set_item("psnr", r.psnr)?;
            d.set_item("ssim", r.ssim)?;
            d.set_item("ms", r.ms)?;
            d.set_item("mpixels_per_s", r.mpixels_per_s)?;
            d.set_item("image", image_array(py, &r.image)?)?;
            Ok(d)
        })
        .collect()
}

/// Noise at points (n, 3), f64: kind perlin1985, improved, fbm, turbulence.
#[pyfunction]
#[pyo3(signature = (points, kind, seed, octaves))]
fn noise<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    kind: &str,
    seed: Option<u64>,
    octaves: u32,
) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
    let flat = rows::<f64, 3>(&points)?;
    let p: Vec<[f64; 3]> = (0..flat.len() / 3).map(|i| row(flat, i)).collect();
    if !(1..=32).contains(&octaves) {
        return Err(value_error(format!("octaves {octaves}; expected 1 to 32")));
    }
    let n = match (kind, seed) {
        ("perlin1985", s) => Noise::classic(s.unwrap_or(0)),
        ("improved" | "fbm" | "turbulence", Some(s)) => Noise::seeded(s),
        ("improved" | "fbm" | "turbulence", None) => Noise::improved(),
        (other, _) => {
            return Err(value_error(format!(
                "unknown noise '{other}'; expected one of: perlin1985, improved, fbm, turbulence"
            )))
        }
    };
    let kind = kind.to_owned();
    let out: Vec<f64> = py.detach(move || {
        use rayon::prelude::*;
        p.par_iter()
            .map(|&[x, y, z]| {
                let q = DVec3::new(x, y, z);
                match kind.as_str() {
                    "fbm" => fbm(&n, q, octaves, 2.0, 0.5),
                    "turbulence" => turbulence(&n, q, octaves),
                    _ => n.value(q),
                }
            })
            .collect()
    });
    Ok(out.into_pyarray(py))
}

/// A solid texture (TOML keys of a scene file's `base_color = { solid = ... }`)
/// at points (n, 3): (n, 4) linear RGBA.
#[pyfunction]
fn solid<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f32>,
    toml: &str,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let s = Solid::from_toml(toml).map_err(err)?;
    let flat = rows::<f32, 3>(&points)?;
    let p: Vec<[f32; 3]> = (0..flat.len() / 3).map(|i| row(flat, i)).collect();
    rgba_array(py, p.len(), move |out| {
        for (o, q) in out.iter_mut().zip(p) {
            *o = s.eval_rgba(Vec3::from_array(q)).into();
        }
        Ok(())
    })
}

fn env_of(img: &PyReadonlyArray3<'_, f32>, kind: &str, filter: &str) -> PyResult<EnvironmentMap> {
    let kind: EnvKind = parse(kind)?;
    let options: FilterOptions = parse(filter)?;
    EnvironmentMap::from_image(array_image(img)?, kind)
        .and_then(|e| e.with_filter(options))
        .map_err(err)
}

/// Converts an environment map image between layouts.
#[pyfunction]
fn env_convert<'py>(
    py: Python<'py>,
    image: PyReadonlyArray3<'py, f32>,
    kind: &str,
    to: &str,
    size: u32,
    filter: &str,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let env = env_of(&image, kind, filter)?;
    let to: EnvKind = parse(to)?;
    let out = py.detach(move || env.convert(to, size)).map_err(err)?;
    image_array(py, &out.to_image())
}

/// The diffuse (E / pi) map of an environment map image.
#[pyfunction]
fn env_irradiance<'py>(
    py: Python<'py>,
    image: PyReadonlyArray3<'py, f32>,
    kind: &str,
    method: &str,
    to: &str,
    size: u32,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let env = env_of(&image, kind, "trilinear")?;
    let method: IrradianceMethod = parse(method)?;
    let to: EnvKind = parse(to)?;
    let out = py
        .detach(move || irradiance_map(&env, method, to, size))
        .map_err(err)?;
    image_array(py, &out.to_image())
}

/// The nine SH coefficients (9, 3) of an environment map image.
#[pyfunction]
fn env_sh9<'py>(
    py: Python<'py>,
    image: PyReadonlyArray3<'py, f32>,
    kind: &str,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let env = env_of(&image, kind, "trilinear")?;
    let c = py.detach(move || env.sh9().coefficients);
    let data: Vec<f32> = c.iter().flat_map(|v| v.to_array()).collect();
    Ok(Array2::from_shape_vec((9, 3), data)
        .map_err(|e| value_error(e.to_string()))?
        .into_pyarray(py))
}

/// Filtered environment lookups: directions (n, 3) with derivatives or None.
#[pyfunction]
#[pyo3(signature = (image, kind, dirs, dx, dy, filter))]
fn env_sample<'py>(
    py: Python<'py>,
    image: PyReadonlyArray3<'py, f32>,
    kind: &str,
    dirs: PyReadonlyArray2<'py, f32>,
    dx: Option<PyReadonlyArray2<'py, f32>>,
    dy: Option<PyReadonlyArray2<'py, f32>>,
    filter: &str,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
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
}

/// Writes an (H, W, 4) linear image: `.png` (8-bit sRGB) or `.exr` (f32),
/// to a temporary name renamed into place.
#[pyfunction]
fn save_image(py: Python<'_>, path: &str, image: PyReadonlyArray3<'_, f32>) -> PyResult<()> {
    let img = array_image(&image)?;
    let path = path.to_owned();
    py.detach(move || img.save(&path, ColorSpace::Srgb))
        .map_err(err)
}

/// Reads an image file as (H, W, 4) linear float32.
#[pyfunction]
fn load_image<'py>(py: Python<'py>, path: &str, srgb: bool) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let space = if srgb {
        ColorSpace::Srgb
    } else {
        ColorSpace::Linear
    };
    let path = path.to_owned();
    let img = py.detach(move || Image::load(&path, space)).map_err(err)?;
    image_array(py, &img)
}

/// The library's version, the lookup path in use and the worker threads.
#[pyfunction]
fn build_info() -> PyResult<std::collections::HashMap<&'static str, String>> {
    texkit::texture::simd::simd_disabled_by_env().map_err(err)?;
    Ok([
        ("version", env!("CARGO_PKG_VERSION").to_string()),
        ("simd", texkit::simd_path().to_string()),
        ("threads", rayon::current_num_threads().to_string()),
    ]
    .into())
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Texture>()?;
    m.add_class::<SummedAreaTable>()?;
    m.add_function(wrap_pyfunction!(_set_errors, m)?)?;
    m.add_function(wrap_pyfunction!(render_toml, m)?)?;
    m.add_function(wrap_pyfunction!(save_image, m)?)?;
    m.add_function(wrap_pyfunction!(load_image, m)?)?;
    m.add_function(wrap_pyfunction!(compare_toml, m)?)?;
    m.add_function(wrap_pyfunction!(noise, m)?)?;
    m.add_function(wrap_pyfunction!(solid, m)?)?;
    m.add_function(wrap_pyfunction!(env_convert, m)?)?;
    m.add_function(wrap_pyfunction!(env_irradiance, m)?)?;
    m.add_function(wrap_pyfunction!(env_sh9, m)?)?;
    m.add_function(wrap_pyfunction!(env_sample, m)?)?;
    m.add_function(wrap_pyfunction!(build_info, m)?)?;
    Ok(())
}
