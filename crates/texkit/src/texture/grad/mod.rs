//! Gradients of texture lookups: the adjoint of every filter, as
//! nvdiffrast's `dr.texture()` backward pass (Laine et al. 2020) but on the
//! CPU, deterministic, and for texkit's anisotropic and EWA filters too.
//!
//! A lookup is a weighted sum of taps, each a texel of some level times a
//! weight. Its parameters are uv, the four derivatives of `uv_da` (du/dX,
//! du/dY, dv/dX, dv/dY) and a level-of-detail bias. Each filter's file
//! lists the taps of one lookup with their weights as `dual::Dual`s:
//! every position, level and weight is computed with its derivatives with
//! respect to those seven parameters. From the taps:
//!
//! - the texel gradient is the weight times the output gradient `dy`
//!   (every filter is linear in its texels, so this is the exact
//!   transpose);
//! - a parameter's gradient is the sum over taps of the weight's
//!   derivative times `<dy, texel>`.
//!
//! Filters ([`GradFilter`]) and their conventions, which are the forward
//! passes' (`lookup.rs`, `aniso.rs`, `ewa.rs`):
//!
//! | filter | gradients | file |
//! |---|---|---|
//! | `nearest` | texels | bilinear.rs |
//! | `bilinear` | texels, uv | bilinear.rs |
//! | `mip-nearest`, `mip-linear` | texels of each level read, uv, uv_da, bias | trilinear.rs |
//! | `aniso`, `ewa` | texels, uv, uv_da | aniso.rs, ewa.rs |
//!
//! The level of detail is D = `lod`'s measure of the footprint (default
//! [`LodRule::Major`], nvdiffrast's) plus the bias, clamped to [0,
//! `max_level`]. The border colour (wrap mode `border`) is zero, as
//! nvdiffrast's `zero` mode. Non-finite uv reads the border (zero output,
//! zero gradients); non-finite derivatives count as zero, as in the forward
//! passes.
//!
//! Kinks (where the function has no derivative, the one-sided one taken):
//! at a texel centre bilinear's derivative is that of the cell to the
//! right/below (floor picks it); at an integer level that of the level
//! above (the blend toward the next coarser level); where a clamp of the
//! level or of the minor axis is in force, zero from the clamped side; at
//! an isotropic footprint the major axis' derivative is the mean of the
//! two axes' (`major_squared`'s square root term is flat there).
//!
//! Determinism (`accumulate.rs`): the texel gradient is the sum over
//! lookups in their order, whatever the thread count. The pyramid's
//! adjoint ([`pyramid`]) carries gradients on level k back to level 0
//! through the transpose of each build step.

mod accumulate;
mod aniso;
mod bilinear;
pub mod cube;
pub(crate) mod dual;
mod ewa;
pub mod pyramid;
mod trilinear;

use glam::Vec2;

use self::dual::{Dual, Dual2, Param};
use super::filter::{LodRule, DEFAULT_MAX_ANISO, MAX_ANISO_LIMIT};
use super::wrap::Wrap2;
use crate::error::{Error, Result};
use crate::names::names;

pub use accumulate::{texture_forward, texture_grad};

/// The filters that have an adjoint.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum GradFilter {
    /// The texel containing uv (gradients for the texels only).
    Nearest,
    /// Bilinear on level 0.
    #[default]
    Bilinear,
    /// Bilinear on level floor(D) (nvdiffrast's `linear-mipmap-nearest`).
    MipNearest,
    /// Bilinear on levels floor(D) and floor(D) + 1, blended (trilinear,
    /// nvdiffrast's `linear-mipmap-linear`).
    MipLinear,
    /// Probes along the footprint's major axis (`texture/aniso.rs`).
    Aniso,
    /// Heckbert's elliptical weighted average (`texture/ewa.rs`).
    Ewa,
}

names!(GradFilter, "filter", {
    Nearest => "nearest",
    Bilinear => "bilinear",
    MipNearest => "mip-nearest",
    MipLinear => "mip-linear",
    Aniso => "aniso",
    Ewa => "ewa"
}, aliases {
    "linear" => Bilinear,
    "linear-mipmap-nearest" => MipNearest,
    "linear-mipmap-linear" => MipLinear,
    "trilinear" => MipLinear
});

impl GradFilter {
    /// Whether the filter reads `uv_da` (it is then required).
    #[must_use]
    pub const fn needs_derivatives(self) -> bool {
        matches!(self, GradFilter::Aniso | GradFilter::Ewa)
    }

    /// Whether the filter reads levels above 0.
    #[must_use]
    pub const fn mip_mapped(self) -> bool {
        !matches!(self, GradFilter::Nearest | GradFilter::Bilinear)
    }
}

/// How lookups are made.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GradOptions {
    /// The filter (default bilinear).
    pub filter: GradFilter,
    /// Wrap modes (default repeat on both axes).
    pub wrap: Wrap2,
    /// How `mip-nearest` and `mip-linear` measure the footprint (default
    /// `major`, nvdiffrast's).
    pub lod: LodRule,
    /// The largest level read (None: the last).
    pub max_level: Option<u32>,
    /// `max_aniso` of aniso and EWA (default 16, 1 to 64).
    pub max_aniso: u16,
    /// EWA weights from their analytic form instead of the forward pass's
    /// table: the function the gradient is the derivative of (tests
    /// compare central differences of it).
    pub(crate) analytic_ewa: bool,
}

impl Default for GradOptions {
    fn default() -> Self {
        GradOptions {
            filter: GradFilter::default(),
            wrap: Wrap2::default(),
            lod: LodRule::Major,
            max_level: None,
            max_aniso: DEFAULT_MAX_ANISO,
            analytic_ewa: false,
        }
    }
}

impl GradOptions {
    /// Options for `filter`, the rest default.
    #[must_use]
    pub fn new(filter: GradFilter) -> Self {
        GradOptions {
            filter,
            ..GradOptions::default()
        }
    }
}

/// One level's texels: `width` x `height` texels of `channels` f32 each,
/// row by row.
#[derive(Clone, Copy, Debug)]
pub struct Level<'a> {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// width x height x channels values.
    pub texels: &'a [f32],
}

/// A texture's levels (level 0 first, each level the next size down as
/// [`super::mipmap::level_count`] has them, or fewer) with `channels`
/// channels a texel.
#[derive(Clone, Debug)]
pub struct Levels<'a> {
    channels: usize,
    levels: Vec<Level<'a>>,
    /// A cube map's faces, stacked ([`Levels::cube`]).
    cube: bool,
}

impl<'a> Levels<'a> {
    /// Checks the sizes: at least one level, each holding width x height x
    /// `channels` values, each level half the one below (rounded down, at
    /// least 1).
    pub fn new(channels: usize, levels: Vec<Level<'a>>) -> Result<Self> {
        if channels == 0 {
            return Err(Error::invalid("texture", "it has no channels"));
        }
        let Some(first) = levels.first() else {
            return Err(Error::invalid("texture", "it has no levels"));
        };
        if first.width == 0 || first.height == 0 {
            return Err(Error::invalid("texture", "it is empty (0 texels)"));
        }
        let (mut w, mut h) = (first.width, first.height);
        for (k, l) in levels.iter().enumerate() {
            if (l.width, l.height) != (w, h) {
                return Err(Error::invalid(
                    "mip level",
                    format!(
                        "level {k} is {} x {}; expected {w} x {h} (half the level below, rounded down)",
                        l.width, l.height
                    ),
                ));
            }
            let want = w as usize * h as usize * channels;
            if l.texels.len() != want {
                return Err(Error::invalid(
                    "mip level",
                    format!(
                        "level {k} holds {} values; {w} x {h} texels of {channels} channels are {want}",
                        l.texels.len()
                    ),
                ));
            }
            if k + 1 == levels.len() {
                break;
            }
            if (w, h) == (1, 1) {
                return Err(Error::invalid(
                    "mip levels",
                    format!(
                        "{} levels; a {} x {} texture has at most {}",
                        levels.len(),
                        first.width,
                        first.height,
                        k + 1
                    ),
                ));
            }
            (w, h) = ((w / 2).max(1), (h / 2).max(1));
        }
        Ok(Levels {
            channels,
            levels,
            cube: false,
        })
    }

    /// Channels a texel.
    #[must_use]
    pub fn channels(&self) -> usize {
        self.channels
    }

    /// The levels, level 0 first.
    #[must_use]
    pub fn levels(&self) -> &[Level<'a>] {
        &self.levels
    }
}

/// The lookups: uv, and optionally `uv_da` (du/dX, du/dY, dv/dX, dv/dY)
/// and a level-of-detail bias, one per lookup.
#[derive(Clone, Copy, Debug)]
pub struct Lookups<'a> {
    /// Texture coordinates.
    pub uv: &'a [[f32; 2]],
    /// Their screen-space derivatives (du/dX, du/dY, dv/dX, dv/dY).
    pub uv_da: Option<&'a [[f32; 4]]>,
    /// Level-of-detail biases, in levels.
    pub bias: Option<&'a [f32]>,
}

/// The gradients of `<dy, lookups>`: one buffer a level (each the level's
/// shape), and one per lookup parameter that was given and has a gradient
/// under the filter.
#[derive(Clone, Debug, PartialEq)]
pub struct Gradients {
    /// Per level, the gradient of each texel value (zero for levels the
    /// filter did not read).
    pub levels: Vec<Vec<f32>>,
    /// Per lookup, d/du and d/dv (None for nearest, which is flat in uv).
    pub uv: Option<Vec<[f32; 2]>>,
    /// Per lookup, the gradient of `uv_da` (mip-mapped filters, when given).
    pub uv_da: Option<Vec<[f32; 4]>>,
    /// Per lookup, the gradient of the bias (mip-nearest and mip-linear,
    /// when given).
    pub bias: Option<Vec<f32>>,
}

/// One lookup's parameters as [`Dual`]s, with the sizes and options every
/// filter needs.
pub(crate) struct Lookup<'o> {
    /// uv; finite.
    pub(crate) uv: Dual2,
    /// (du/dX, dv/dX) and (du/dY, dv/dY), non-finite components zero.
    pub(crate) dx: Dual2,
    pub(crate) dy: Dual2,
    pub(crate) bias: Dual,
    /// Whether `uv_da` was given (without it the level is the bias).
    pub(crate) has_da: bool,
    /// A cube map's face: uv is on it, and taps past its edges read the
    /// neighbouring faces ([`Levels`] of a cube stack the faces).
    pub(crate) face: Option<usize>,
    pub(crate) opts: &'o GradOptions,
}

/// Where a lookup's taps and its parameter gradient go.
pub(crate) trait Sink {
    /// Level `level`'s texel (x, y) with weight `w`; returns <dy, texel>
    /// (0 when there is no `dy`, as for the forward pass).
    fn tap(&mut self, level: usize, x: u32, y: u32, w: f32) -> f32;
    /// Adds `d` to the lookup's parameter gradient.
    fn add(&mut self, d: &[f32; dual::PARAMS]);
    /// A tap whose weight's derivatives are known: the texel, and its
    /// share of the parameter gradient (the derivative times <dy, texel>).
    #[inline(always)]
    fn tap_dual(&mut self, level: usize, x: u32, y: u32, w: &Dual) {
        let g = self.tap(level, x, y, w.v);
        self.add(&w.d.map(|d| d * g));
    }
}

/// Sizes of the levels a lookup may read (up to `max_level`).
pub(crate) type Sizes = [(u32, u32)];

impl Lookup<'_> {
    /// Size of level 0 as floats.
    pub(crate) fn size(sizes: &Sizes) -> Vec2 {
        Vec2::new(sizes[0].0 as f32, sizes[0].1 as f32)
    }
}

/// The taps of one lookup under its filter: the one match over filters.
pub(crate) fn taps(sizes: &Sizes, l: &Lookup, sink: &mut impl Sink) {
    match l.opts.filter {
        GradFilter::Nearest => bilinear::nearest(sizes[0], l, sink),
        GradFilter::Bilinear => bilinear::bilinear(sizes[0], 0, l.uv, &Dual::c(1.0), l, sink),
        GradFilter::MipNearest => trilinear::mip_nearest(sizes, l, sink),
        GradFilter::MipLinear => trilinear::mip_linear(sizes, l, sink),
        GradFilter::Aniso => aniso::aniso(sizes, l, sink),
        GradFilter::Ewa => ewa::ewa(sizes, l, sink),
    }
}

/// Lookup `i`'s parameters, or None when its uv is not finite.
pub(crate) fn lookup<'o>(lk: &Lookups, i: usize, opts: &'o GradOptions) -> Option<Lookup<'o>> {
    let [u, v] = lk.uv[i];
    if !(u.is_finite() && v.is_finite()) {
        return None;
    }
    let fin = |x: f32| if x.is_finite() { x } else { 0.0 };
    let da = lk.uv_da.map_or([0.0; 4], |d| d[i].map(fin));
    let bias = lk.bias.map_or(0.0, |b| b[i]);
    Some(Lookup {
        uv: Dual2::new(Dual::var(u, Param::U), Dual::var(v, Param::V)),
        dx: Dual2::new(Dual::var(da[0], Param::DuDx), Dual::var(da[2], Param::DvDx)),
        dy: Dual2::new(Dual::var(da[1], Param::DuDy), Dual::var(da[3], Param::DvDy)),
        bias: Dual::var(bias, Param::Bias),
        has_da: lk.uv_da.is_some(),
        face: None,
        opts,
    })
}

/// Checks `opts` and the lookups' lengths against each other.
pub(crate) fn check(levels: &Levels, lk: &Lookups, opts: &GradOptions) -> Result<()> {
    let n = lk.uv.len();
    if let Some(d) = lk.uv_da {
        if d.len() != n {
            return Err(Error::invalid(
                "uv_da",
                format!("{} derivatives for {n} lookups", d.len()),
            ));
        }
    } else if opts.filter.needs_derivatives() {
        return Err(Error::invalid_filter(
            "filter",
            format!("'{}' needs uv_da (the derivatives of uv)", opts.filter),
        ));
    }
    if let Some(b) = lk.bias {
        if b.len() != n {
            return Err(Error::invalid(
                "mip_level_bias",
                format!("{} biases for {n} lookups", b.len()),
            ));
        }
    }
    if !(1..=MAX_ANISO_LIMIT).contains(&opts.max_aniso) {
        return Err(Error::invalid(
            "max_aniso",
            format!(
                "{}; expected a whole number from 1 to {MAX_ANISO_LIMIT}",
                opts.max_aniso
            ),
        ));
    }
    if levels.cube {
        return Err(Error::invalid(
            "texture",
            "it is a cube map: its lookups are cube::cube_grad's",
        ));
    }
    Ok(())
}

#[cfg(test)]
pub(crate) mod cube_tests;
#[cfg(test)]
mod tests;
