//! Scenes: render and compare scene files' text.

use std::path::Path;

use numpy::PyArray3;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use texkit::compare::{compare, detail_reference, parse_details, parse_filters, Variant};
use texkit::{render_reference, Aov, Scene};

use crate::arrays::image_array;
use crate::errors::{err, guard, parse};

/// Renders TOML scene text (paths relative to `base`); `window` (x0, y0,
/// x1, y1) renders only those pixels, each as the whole frame has it.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (text, base, aov, width, height, spp, window=None, threads=None, derivatives=None))]
pub(crate) fn render_toml<'py>(
    py: Python<'py>,
    text: &str,
    base: &str,
    aov: &str,
    width: Option<u32>,
    height: Option<u32>,
    spp: Option<u32>,
    window: Option<(u32, u32, u32, u32)>,
    threads: Option<usize>,
    derivatives: Option<&str>,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    guard(|| {
        let aov: Aov = parse(aov)?;
        let derivatives: Option<texkit::Derivatives> = derivatives.map(parse).transpose()?;
        let (text, base) = (text.to_owned(), base.to_owned());
        let img = crate::pool::detach_on(py, threads, || {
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
            if let Some(d) = derivatives {
                s.output.derivatives = d;
            }
            let mut options = texkit::RenderOptions::new(aov);
            if let Some((x0, y0, x1, y1)) = window {
                options = options.with_window(texkit::Window { x0, y0, x1, y1 });
            }
            texkit::render_with(&s, &options, &|_, _| {})
        })?
        .map_err(err)?;
        image_array(py, &img)
    })
}

/// `texkit maketx`: the tiled, mip-mapped file `out` from the image
/// `input` (streamed where its format allows); returns (width, height,
/// levels, streamed).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (input, out, tile, format, filter, wrap, linear, compression, threads=None))]
pub(crate) fn maketx(
    py: Python<'_>,
    input: &str,
    out: &str,
    tile: u32,
    format: &str,
    filter: &str,
    wrap: &str,
    linear: bool,
    compression: &str,
    threads: Option<usize>,
) -> PyResult<(u32, u32, usize, bool)> {
    guard(|| {
        use texkit::texture::maketx;
        use texkit::texture::tiled::TiledOptions;
        let options = TiledOptions {
            tile,
            format: parse(format)?,
            compression: parse(compression)?,
        };
        let pair = (
            parse::<texkit::MipFilter>(filter)?,
            texkit::Wrap2::both(parse::<texkit::WrapMode>(wrap)?),
        );
        let space = crate::arrays::color_space(!linear);
        let (input, out) = (Path::new(input), Path::new(out));
        let r = crate::pool::detach_on(py, threads, || {
            maketx::maketx(input, out, space, pair, &options, &mut |_| {})
        })?
        .map_err(err)?;
        Ok((r.size.0, r.size.1, r.levels, r.streamed))
    })
}

/// `texkit compare` on TOML scene text: a list of dicts.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (text, base, filters, details, reference_spp, runs, threads=None))]
pub(crate) fn compare_toml<'py>(
    py: Python<'py>,
    text: &str,
    base: &str,
    filters: Option<&str>,
    details: Option<&str>,
    reference_spp: u32,
    runs: u32,
    threads: Option<usize>,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    guard(|| {
        let (text, base) = (text.to_owned(), base.to_owned());
        let (filters, details) = (filters.map(str::to_owned), details.map(str::to_owned));
        let rows = crate::pool::detach_on(py, threads, move || {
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
        })?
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
    })
}
