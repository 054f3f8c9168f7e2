//! Texture filters and the level of detail D (seed section 4.2).
//!
//! - `nearest`: texel (floor(u W), floor(v H)).
//! - `bilinear`: the four texels around (u W - 0.5, v H - 0.5), blended.
//! - `trilinear`: Williams' mip-mapping: level D from the footprint, bilinear
//!   on levels floor(D) and floor(D) + 1, blended by the fraction of D;
//!   D <= 0 is the seed's upsampling case, bilinear on level 0.
//!
//! - `aniso`: probes along the footprint's major axis ([`super::aniso`]).
//! - `ewa`: Heckbert's elliptical weighted average ([`super::ewa`]).
//! - `sat`: Crow's summed-area table box ([`super::sat`]).
//! - `convolve`: direct convolution over the footprint ([`super::convolve`]).
//!
//! D is measured in texels of level 0 by one of two rules ([`LodRule`]):
//! `axis` (default, as OpenGL) D = log2(max(|dx|, |dy|)), or the seed's
//! Figure 24 `diagonal` D = log2(max(|dx + dy|, |dx - dy|)).
//!
//! Options, written `filter,key=value,...`: `lod` (axis), `max_aniso`
//! (16; 1 to 64, for aniso and ewa) and `footprint` (parallelogram or
//! ellipse, for convolve).

use std::fmt;
use std::str::FromStr;

use glam::Vec2;

use crate::error::{Error, Result};
use crate::names::names;

/// How a lookup combines texels.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Filter {
    /// The texel containing uv.
    Nearest,
    /// Blend of the four texels nearest uv, on level 0.
    Bilinear,
    /// Mip-mapped: bilinear on the two levels around D, blended.
    #[default]
    Trilinear,
    /// Trilinear probes along the footprint's major axis.
    Aniso,
    /// Elliptical weighted average (Gaussian) over the footprint ellipse.
    Ewa,
    /// Box average over the footprint's bounding box from a summed-area table.
    Sat,
    /// Exact average over the footprint on level 0 (slow; the reference).
    Convolve,
}

names!(Filter, "filter", {
    Nearest => "nearest",
    Bilinear => "bilinear",
    Trilinear => "trilinear",
    Aniso => "aniso",
    Ewa => "ewa",
    Sat => "sat",
    Convolve => "convolve"
}, aliases {
    "point" => Nearest,
    "linear" => Bilinear,
    "mipmap" => Trilinear,
    "linear-mipmap-linear" => Trilinear,
    "anisotropic" => Aniso
});

impl Filter {
    /// Whether the filter reads the lookup's derivatives.
    #[must_use]
    pub const fn uses_derivatives(self) -> bool {
        !matches!(self, Filter::Nearest | Filter::Bilinear)
    }
}

/// The footprint shape of the `convolve` filter (seed Figure 21).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Footprint {
    /// The parallelogram spanned by the derivatives: the pixel's square.
    #[default]
    Parallelogram,
    /// The ellipse inscribed in it: the image of the pixel's inscribed disc.
    Ellipse,
}

names!(Footprint, "footprint", { Parallelogram => "parallelogram", Ellipse => "ellipse" });

/// Largest `max_aniso`.
pub const MAX_ANISO_LIMIT: u16 = 64;
/// Default `max_aniso`.
pub const DEFAULT_MAX_ANISO: u16 = 16;

/// The rule that turns a footprint into the mip level D.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum LodRule {
    /// D = log2(max(|du/dx|, |dv/dx|, |du/dy|, |dv/dy|)) in texels: the
    /// lower bound of the scale factor the OpenGL specification (4.6,
    /// section 8.14.1) allows, and what Mesa's llvmpipe computes. Up to half
    /// a level sharper than `axis` on diagonal footprints, and closer to a
    /// box-filtered reference (W1: RMSE 0.0451 against 0.0472).
    #[default]
    Component,
    /// D = log2(max(|dx|, |dy|)), the OpenGL specification's exact scale factor.
    Axis,
    /// D = log2(max(|dx + dy|, |dx - dy|)), the seed's projected diagonals.
    Diagonal,
    /// D = log2 of the footprint's major singular value (the longer axis
    /// of the ellipse that the pixel's circle maps to): nvdiffrast's rule,
    /// so `texkit.texture` reads the levels `dr.texture` reads.
    Major,
}

names!(LodRule, "LOD rule", { Component => "component", Axis => "axis", Diagonal => "diagonal", Major => "major" });

/// The mip level D of a footprint: `dx`, `dy` are uv derivatives per pixel
/// and `size` the level-0 size in texels. Zero footprints give -infinity
/// (magnification); callers pass finite derivatives.
#[inline]
#[must_use]
pub fn level_of_detail(dx: Vec2, dy: Vec2, size: Vec2, rule: LodRule) -> f32 {
    let (a, b) = (dx * size, dy * size);
    let len2 = match rule {
        LodRule::Component => {
            let m = a.abs().max(b.abs()).max_element();
            m * m
        }
        LodRule::Axis => a.length_squared().max(b.length_squared()),
        LodRule::Diagonal => (a + b).length_squared().max((a - b).length_squared()),
        LodRule::Major => major_squared(a, b),
    };
    0.5 * log2(len2)
}

/// The squared major singular value of the footprint [a b] (derivatives in
/// texels): the larger eigenvalue of its Gram matrix, in nvdiffrast's order
/// of operations (`calculateMipLevel`), which the lane form repeats.
#[inline]
#[must_use]
pub(crate) fn major_squared(a: Vec2, b: Vec2) -> f32 {
    let p = a.x * a.x + a.y * a.y;
    let q = b.x * b.x + b.y * b.y;
    let c = a.x * b.x + a.y * b.y;
    0.5 * (p + q) + (0.25 * (p - q) * (p - q) + c * c).sqrt()
}

/// log2 for the level of detail, without libm's call (which the batch
/// kernels would make once a lane): the exponent, plus log2 of the
/// mantissa m in [sqrt(1/2), sqrt(2)) from the series of
/// 2 atanh((m - 1) / (m + 1)) / ln 2 to the ninth power (error below 1e-7
/// of the f32 result). Exact powers of two give exact integers; zero gives
/// -infinity, infinity infinity and NaN or negative input NaN.
#[inline(always)]
#[must_use]
pub fn log2(x: f32) -> f32 {
    if !(x > 0.0 && x.is_finite()) {
        return if x == 0.0 {
            f32::NEG_INFINITY
        } else if x == f32::INFINITY {
            x
        } else {
            f32::NAN
        };
    }
    // Subnormals: scale into the normal range first.
    let (x, bias) = if x < f32::MIN_POSITIVE {
        (x * (1u64 << 32) as f32, 32)
    } else {
        (x, 0)
    };
    let bits = x.to_bits();
    let mut e = ((bits >> 23) & 0xff) as i32 - 127 - bias;
    let mut m = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    if m > std::f32::consts::SQRT_2 {
        m *= 0.5;
        e += 1;
    }
    let s = (m - 1.0) / (m + 1.0);
    let s2 = s * s;
    let series =
        s * (2.0 + s2 * (2.0 / 3.0 + s2 * (2.0 / 5.0 + s2 * (2.0 / 7.0 + s2 * (2.0 / 9.0)))));
    e as f32 + series * std::f32::consts::LOG2_E
}

/// A filter and the settings that go with it. Parsed from and printed as
/// `name[,key=value...]`, e.g. `trilinear,lod=diagonal`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FilterOptions {
    /// The filter.
    pub filter: Filter,
    /// How the mip level is derived from the footprint.
    pub lod: LodRule,
    /// The largest major / minor axis ratio `aniso` and `ewa` follow; beyond
    /// it the minor axis is widened (1 to [`MAX_ANISO_LIMIT`]).
    pub max_aniso: u16,
    /// The shape `convolve` averages over.
    pub footprint: Footprint,
}

impl Default for FilterOptions {
    /// Trilinear with the default settings (`max_aniso` 16, not 0).
    fn default() -> Self {
        FilterOptions::new(Filter::default())
    }
}

impl FilterOptions {
    /// The options with `filter` and defaults for the rest.
    #[must_use]
    pub const fn new(filter: Filter) -> Self {
        FilterOptions {
            filter,
            lod: LodRule::Component,
            max_aniso: DEFAULT_MAX_ANISO,
            footprint: Footprint::Parallelogram,
        }
    }

    /// The same options with another `max_aniso` (clamped to 1 to
    /// [`MAX_ANISO_LIMIT`]).
    #[must_use]
    pub fn with_max_aniso(mut self, max_aniso: u16) -> Self {
        self.max_aniso = max_aniso.clamp(1, MAX_ANISO_LIMIT);
        self
    }

    /// The same options with another `convolve` footprint.
    #[must_use]
    pub const fn with_footprint(mut self, footprint: Footprint) -> Self {
        self.footprint = footprint;
        self
    }

    /// The same options with another LOD rule.
    #[must_use]
    pub const fn with_lod(mut self, lod: LodRule) -> Self {
        self.lod = lod;
        self
    }
}

impl From<Filter> for FilterOptions {
    fn from(f: Filter) -> Self {
        FilterOptions::new(f)
    }
}

impl fmt::Display for FilterOptions {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.filter)?;
        if self.lod != LodRule::default() {
            write!(f, ",lod={}", self.lod)?;
        }
        if self.max_aniso != DEFAULT_MAX_ANISO {
            write!(f, ",max_aniso={}", self.max_aniso)?;
        }
        if self.footprint != Footprint::default() {
            write!(f, ",footprint={}", self.footprint)?;
        }
        Ok(())
    }
}

impl FromStr for FilterOptions {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        let mut parts = s.split(',');
        let mut opts = FilterOptions::new(parts.next().unwrap_or("").parse()?);
        for part in parts {
            let (key, value) = part.split_once('=').ok_or_else(|| {
                Error::invalid_filter("filter options", format!("'{part}' is not key=value"))
            })?;
            match key.trim() {
                "lod" => opts.lod = value.parse()?,
                "max_aniso" => {
                    opts.max_aniso = value
                        .trim()
                        .parse()
                        .ok()
                        .filter(|m| (1..=MAX_ANISO_LIMIT).contains(m))
                        .ok_or_else(|| {
                            Error::invalid(
                                "max_aniso",
                                format!("'{value}'; expected a whole number from 1 to {MAX_ANISO_LIMIT}"),
                            )
                        })?;
                }
                "footprint" => opts.footprint = value.parse()?,
                other => {
                    return Err(Error::unknown(
                        "filter option",
                        other,
                        &["lod", "max_aniso", "footprint"],
                    ))
                }
            }
        }
        Ok(opts)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn major_rule_is_the_largest_singular_value() {
        // Against the closed form of a 2 x 2 matrix's largest singular
        // value, ((|M + adj| + |M - adj|) / 2 in f64), on a fixed sweep.
        let size = Vec2::new(512.0, 256.0);
        for k in 0..200u32 {
            let t = k as f32;
            let dx = Vec2::new((t * 0.37).sin(), (t * 1.3).cos()) * 0.01;
            let dy = Vec2::new((t * 2.1).cos(), (t * 0.71).sin()) * 0.004;
            let (a, c) = (f64::from(dx.x * size.x), f64::from(dx.y * size.y));
            let (b, d) = (f64::from(dy.x * size.x), f64::from(dy.y * size.y));
            let s = (((a + d).powi(2) + (c - b).powi(2)).sqrt()
                + ((a - d).powi(2) + (c + b).powi(2)).sqrt())
                / 2.0;
            let got = level_of_detail(dx, dy, size, LodRule::Major);
            assert!(
                (f64::from(got) - s.log2()).abs() < 2e-5,
                "{k}: {got} vs {}",
                s.log2()
            );
        }
        // Isotropic: the radius; a line: its length.
        let (ux, uy) = (Vec2::new(2.0 / 512.0, 0.0), Vec2::new(0.0, 2.0 / 256.0));
        assert!((level_of_detail(ux, uy, size, LodRule::Major) - 1.0).abs() < 1e-6);
        let line = Vec2::new(8.0 / 512.0, 0.0);
        assert!((level_of_detail(line, Vec2::ZERO, size, LodRule::Major) - 3.0).abs() < 1e-6);
    }

    #[test]
    fn lod_for_both_rules() {
        let size = Vec2::new(256.0, 128.0);
        // One pixel covers 4 x 2 texels along x, 1 texel along y.
        let dx = Vec2::new(4.0 / 256.0, 0.0);
        let dy = Vec2::new(0.0, 1.0 / 128.0);
        assert!((level_of_detail(dx, dy, size, LodRule::Axis) - 2.0).abs() < 1e-6);
        // Diagonals: |(4, 1)| = |(4, -1)| = sqrt(17).
        let d = 0.5 * 17f32.log2();
        assert!((level_of_detail(dx, dy, size, LodRule::Diagonal) - d).abs() < 1e-6);
        // A unit square footprint: axis 0, diagonal log2(sqrt 2) = 0.5.
        let (ux, uy) = (Vec2::new(1.0 / 256.0, 0.0), Vec2::new(0.0, 1.0 / 128.0));
        assert!(level_of_detail(ux, uy, size, LodRule::Axis).abs() < 1e-6);
        assert!((level_of_detail(ux, uy, size, LodRule::Diagonal) - 0.5).abs() < 1e-6);
        assert_eq!(
            level_of_detail(Vec2::ZERO, Vec2::ZERO, size, LodRule::Axis),
            f32::NEG_INFINITY
        );
        // Component: the largest |derivative| in texels, 4 here; for a
        // footprint along the diagonal (3, 3) texels, 3 (axis: 3 sqrt 2).
        assert!((level_of_detail(dx, dy, size, LodRule::Component) - 2.0).abs() < 1e-6);
        let diag = Vec2::new(3.0 / 256.0, 3.0 / 128.0);
        let c = level_of_detail(diag, diag * 0.5, size, LodRule::Component);
        assert!((c - 3f32.log2()).abs() < 1e-6, "{c}");
        let a = level_of_detail(diag, diag * 0.5, size, LodRule::Axis);
        assert!((a - c - 0.5).abs() < 1e-6, "{a}");
    }

    #[test]
    fn log2_matches_the_exact_logarithm() {
        let mut x = 1e-44f32;
        while x < 3e38 {
            let exact = f64::from(x).log2();
            let got = f64::from(log2(x));
            assert!(
                (got - exact).abs() <= 2e-7 * exact.abs().max(1.0),
                "log2({x}) = {got}, not {exact}"
            );
            x *= 1.37;
        }
        for k in -149i32..128 {
            let p = if k < -126 {
                f32::from_bits(1 << (k + 149))
            } else {
                f32::from_bits(((k + 127) as u32) << 23)
            };
            assert_eq!(log2(p), k as f32);
        }
        assert_eq!(log2(0.0), f32::NEG_INFINITY);
        assert_eq!(log2(f32::INFINITY), f32::INFINITY);
        assert!(log2(-1.0).is_nan() && log2(f32::NAN).is_nan());
    }

    #[test]
    fn options_parse_and_print() {
        let o: FilterOptions = "trilinear,lod=diagonal".parse().unwrap();
        assert_eq!(
            o,
            FilterOptions::new(Filter::Trilinear).with_lod(LodRule::Diagonal)
        );
        assert_eq!(o.to_string().parse::<FilterOptions>().unwrap(), o);
        assert_eq!(
            "bilinear".parse::<FilterOptions>().unwrap().to_string(),
            "bilinear"
        );
        let e = "bilinar".parse::<Filter>().unwrap_err().to_string();
        assert_eq!(
            e,
            "unknown filter 'bilinar'; expected one of: nearest, bilinear, trilinear, aniso, ewa, sat, convolve"
        );
        let o: FilterOptions = "ewa,max_aniso=8".parse().unwrap();
        assert_eq!(o.max_aniso, 8);
        assert_eq!(o.to_string(), "ewa,max_aniso=8");
        let o: FilterOptions = "convolve,footprint=ellipse".parse().unwrap();
        assert_eq!(o.to_string().parse::<FilterOptions>().unwrap(), o);
        for bad in [
            "aniso,max_aniso=0",
            "aniso,max_aniso=65",
            "aniso,max_aniso=x",
        ] {
            let e = bad.parse::<FilterOptions>().unwrap_err().to_string();
            assert!(e.contains("1 to 64"), "{e}");
        }
        assert!("trilinear,aniso=4".parse::<FilterOptions>().is_err());
        assert!("trilinear,lod".parse::<FilterOptions>().is_err());
    }
}
