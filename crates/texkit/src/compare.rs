//! Renders measured against ground truth: a scene rendered once per
//! variant (a texture filter, seed section 4, or a surface-detail
//! technique, sections 2.4 to 2.7), each image compared with a reference by
//! the [`crate::metrics`] (RMSE and PSNR in linear light, SSIM), and timed.
//!
//! For filters the reference is either given (an image of the same size)
//! or made by [`crate::render::render_reference`]: N x N sub-pixels, each
//! supersampled further where its footprint covers many texels, every
//! sample a bilinear lookup on level 0, box-averaged, as ANCHORS.md's W1
//! ground truth is made. For surface detail it is [`detail_reference`]:
//! the height fields as displaced geometry with shadow rays.

use std::time::Instant;

use crate::color::Rgba;
use crate::error::{Error, Result};
use crate::image::Image;
use crate::metrics;
use crate::render::{render, Aov};
use crate::scene::Scene;
use crate::surface::{DetailKind, HorizonMap};
use crate::texture::{Filter, FilterOptions};

/// What one render of a comparison changes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Variant {
    /// Every texture sampled with this filter.
    Filter(FilterOptions),
    /// Every material with a height field or normal map using this
    /// surface-detail technique.
    Detail(DetailKind),
}

impl std::fmt::Display for Variant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Variant::Filter(o) => o.fmt(f),
            Variant::Detail(k) => k.fmt(f),
        }
    }
}

/// One variant's result.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// What the render changed.
    pub variant: Variant,
    /// The render.
    pub image: Image<Rgba>,
    /// RMSE over RGB in linear light.
    pub rmse: f64,
    /// PSNR in dB (peak 1, linear light).
    pub psnr: f64,
    /// Mean SSIM of the sRGB luma.
    pub ssim: f64,
    /// The fastest of the timed renders, in milliseconds.
    pub ms: f64,
    /// Output pixels per second of that render, in millions.
    pub mpixels_per_s: f64,
}

/// `scene` with every texture sampled by `filter`.
#[must_use]
pub fn with_filter(scene: &Scene, filter: FilterOptions) -> Scene {
    let mut s = scene.clone();
    for t in &mut s.textures {
        *t = t.clone().with_filter(filter);
    }
    s
}

/// `scene` with every material that has a height field or normal map using
/// `kind` (horizon maps are built where needed).
pub fn with_detail(scene: &Scene, kind: DetailKind) -> Result<Scene> {
    let mut s = scene.clone();
    for i in 0..s.materials.len() {
        let mut d = s.materials[i].detail;
        if d.height.is_none() && d.normal_map.is_none() {
            continue;
        }
        d.kind = kind;
        if kind == DetailKind::Horizon && d.horizon.is_none() {
            if let Some(h) = d.height {
                s.horizon_maps
                    .push(HorizonMap::build(&s.textures[h], d.height_scale)?);
                d.horizon = Some(s.horizon_maps.len() - 1);
            }
        }
        s.materials[i].detail = d;
    }
    Ok(s)
}

/// The ground truth of surface detail: `scene` with its height fields as
/// displaced geometry, shadow rays on, `spp` x `spp` samples a pixel.
pub fn detail_reference(
    scene: &Scene,
    spp: u32,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Image<Rgba>> {
    let mut s = with_detail(scene, DetailKind::Displace)?;
    s.output.shadows = true;
    s.output.spp = spp;
    render(&s, Aov::Color, progress)
}

/// Parses a surface-detail list such as `bump,parallax,relief`.
pub fn parse_details(list: &str) -> Result<Vec<DetailKind>> {
    let kinds: Vec<DetailKind> = list
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(str::parse)
        .collect::<Result<_>>()?;
    if kinds.is_empty() {
        return Err(Error::invalid(
            "details",
            format!(
                "the list is empty; name some of: {}",
                DetailKind::ALL.map(DetailKind::name).join(", ")
            ),
        ));
    }
    Ok(kinds)
}

/// Parses a filter list such as `nearest,trilinear,aniso,max_aniso=8,ewa`:
/// comma-separated filters, where a `key=value` item is an option of the
/// filter before it.
pub fn parse_filters(list: &str) -> Result<Vec<FilterOptions>> {
    let mut specs: Vec<String> = Vec::new();
    for item in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        match specs.last_mut() {
            Some(last) if item.contains('=') => {
                last.push(',');
                last.push_str(item);
            }
            None if item.contains('=') => {
                return Err(Error::invalid_filter(
                    "filters",
                    format!("option '{item}' comes before any filter"),
                ))
            }
            _ => specs.push(item.to_owned()),
        }
    }
    if specs.is_empty() {
        return Err(Error::invalid_filter(
            "filters",
            format!(
                "the list is empty; name some of: {}",
                Filter::ALL.map(Filter::name).join(", ")
            ),
        ));
    }
    specs.iter().map(|s| s.parse()).collect()
}

/// Renders `scene` with each variant (`runs` timed renders each, the
/// fastest kept) and measures it against `reference`.
pub fn compare(
    scene: &Scene,
    variants: &[Variant],
    reference: &Image<Rgba>,
    runs: u32,
    progress: &(dyn Fn(Variant) + Sync),
) -> Result<Vec<Comparison>> {
    let out = &scene.output;
    if (reference.width(), reference.height()) != (out.width, out.height) {
        return Err(Error::invalid(
            "reference",
            format!(
                "it is {} x {} but the scene renders {} x {}",
                reference.width(),
                reference.height(),
                out.width,
                out.height
            ),
        ));
    }
    if !(1..=100).contains(&runs) {
        return Err(Error::invalid("runs", format!("{runs}; expected 1 to 100")));
    }
    variants
        .iter()
        .map(|&variant| {
            progress(variant);
            let s = match variant {
                Variant::Filter(f) => with_filter(scene, f),
                Variant::Detail(k) => with_detail(scene, k)?,
            };
            let mut best = f64::INFINITY;
            let mut image = None;
            for _ in 0..runs {
                let t = Instant::now();
                let img = render(&s, Aov::Color, &|_, _| {})?;
                best = best.min(t.elapsed().as_secs_f64());
                image = Some(img);
            }
            let image = image.expect("runs >= 1");
            Ok(Comparison {
                variant,
                rmse: metrics::rmse(&image, reference)?,
                psnr: metrics::psnr(&image, reference)?,
                ssim: metrics::ssim(&image, reference)?,
                ms: best * 1e3,
                mpixels_per_s: f64::from(out.width) * f64::from(out.height) / best / 1e6,
                image,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn filter_lists_attach_options_to_the_filter_before() {
        let f = parse_filters("nearest, aniso,max_aniso=8,ewa,lod=diagonal").unwrap();
        assert_eq!(f.len(), 3);
        assert_eq!(f[1].max_aniso, 8);
        assert_eq!(f[2].to_string(), "ewa,lod=diagonal");
        assert!(parse_filters("")
            .unwrap_err()
            .to_string()
            .contains("nearest, bilinear"));
        assert!(parse_filters("max_aniso=2,ewa").is_err());
        assert!(parse_filters("trilinear,blur")
            .unwrap_err()
            .to_string()
            .contains("unknown filter 'blur'"));
    }
}
