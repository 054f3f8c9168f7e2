//! Image warps by a 3 x 3 projective matrix (seed section 2.1), three ways:
//!
//! - [`inverse`]: each output pixel centre is mapped back through M^-1 and
//!   looked up with a texture filter, with the exact Jacobian of the
//!   inverse mapping as the footprint (the approach the seed recommends).
//! - [`forward`] (texture scanning): each source texel is sent to the output
//!   pixel its centre maps to; this leaves holes where the map magnifies
//!   and writes pixels several times where it minifies, which it counts.
//! - [`two_pass`]: Catmull & Smith's separable warp (SIGGRAPH 1980): a
//!   horizontal pass moves every row to its final x, a vertical pass every
//!   column to its final y, each a 1-D resampling with exact box (area)
//!   filtering. When the horizontal pass would collapse the image (|dx'/dx|
//!   smaller than |dx'/dy| at the centre, e.g. rotations near 90 degrees),
//!   the source is transposed first, so its rows run along y.
//!
//! The matrix maps source pixel coordinates (x, y, 1) — x right, y down,
//! texel centres at half-integers — to output coordinates (x', y', w'),
//! the output point being (x'/w', y'/w').

use glam::{DMat3, DVec2, DVec3, Vec4};

use crate::color::Rgba;
use crate::error::{Error, Result};
use rayon::prelude::*;

use crate::image::{Image, Limits};
use crate::texture::{TexCoord, Texture2D, WrapMode};

/// Checks the output size and the matrix; `bytes` is what the method holds
/// at its peak, checked against the memory budget before it is allocated.
fn check(m: &DMat3, width: u32, height: u32, bytes: u64) -> Result<DMat3> {
    Limits::DEFAULT.check("warp output", width.into(), height.into())?;
    crate::limits::check_memory(format_args!("a {width} x {height} warp"), bytes)?;
    if !m.to_cols_array().iter().all(|v| v.is_finite()) {
        return Err(Error::invalid("matrix", "it holds NaN or infinite numbers"));
    }
    let det = m.determinant();
    if det.abs() < 1e-12 {
        return Err(Error::invalid(
            "matrix",
            "it is singular (determinant 0); the warp has no inverse",
        ));
    }
    Ok(m.inverse())
}

fn apply(m: &DMat3, p: DVec2) -> Option<DVec2> {
    let q = *m * DVec3::new(p.x, p.y, 1.0);
    (q.z.abs() > 1e-12).then(|| DVec2::new(q.x / q.z, q.y / q.z))
}

/// The inverse warp: every output pixel looks the texture up at M^-1 of its
/// centre, with the Jacobian of M^-1 as its footprint. Outside the source
/// the texture's wrap mode applies (border: transparent).
pub fn inverse(tex: &Texture2D, m: DMat3, width: u32, height: u32) -> Result<Image<Rgba>> {
    let pixels = u64::from(width) * u64::from(height);
    // The output (a band of footprints beside it is small).
    let inv = check(&m, width, height, pixels.saturating_mul(16))?;
    let (sw, sh) = (f64::from(tex.width()), f64::from(tex.height()));
    let r = inv.transpose(); // rows of M^-1
    let w = width as usize;
    let mut out = vec![Rgba::TRANSPARENT; w * height as usize];
    // A band of rows at a time: the footprints of a whole output would take
    // 24 bytes a pixel more than the output itself.
    const BAND: usize = 1 << 16;
    let rows = (BAND / w).max(1);
    out.par_chunks_mut(rows * w)
        .enumerate()
        .try_for_each(|(band, out)| {
            let coords: Vec<TexCoord> = (0..out.len())
                .map(|i| {
                    let k = band * rows * w + i;
                    let (x, y) = ((k % w) as f64 + 0.5, (k / w) as f64 + 0.5);
                    let d = r.z_axis.x * x + r.z_axis.y * y + r.z_axis.z;
                    let px = (r.x_axis.x * x + r.x_axis.y * y + r.x_axis.z) / d;
                    let py = (r.y_axis.x * x + r.y_axis.y * y + r.y_axis.z) / d;
                    // Jacobian of (px, py) with respect to (x, y).
                    let jx = DVec2::new(
                        (r.x_axis.x - px * r.z_axis.x) / d,
                        (r.y_axis.x - py * r.z_axis.x) / d,
                    );
                    let jy = DVec2::new(
                        (r.x_axis.y - px * r.z_axis.y) / d,
                        (r.y_axis.y - py * r.z_axis.y) / d,
                    );
                    let s = DVec2::new(sw, sh);
                    TexCoord::new(
                        (DVec2::new(px, py) / s).as_vec2(),
                        (jx / s).as_vec2(),
                        (jy / s).as_vec2(),
                    )
                })
                .collect();
            tex.sample_many(&coords, out)
        })?;
    Image::from_vec(width, height, out)
}

/// What texture scanning left behind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ForwardStats {
    /// Output pixels inside the warped source that no texel reached.
    pub holes: u64,
    /// Output pixels written by more than one texel.
    pub multiply_written: u64,
    /// Output pixels written at least once.
    pub written: u64,
}

/// Texture scanning: each source texel centre is mapped by M and written to
/// the output pixel it lands in (the last texel wins).
pub fn forward(
    src: &Image<Rgba>,
    m: DMat3,
    width: u32,
    height: u32,
) -> Result<(Image<Rgba>, ForwardStats)> {
    // The output and a count a pixel.
    let pixels = u64::from(width) * u64::from(height);
    let inv = check(&m, width, height, pixels.saturating_mul(20))?;
    let mut out = Image::new(width, height, Rgba::TRANSPARENT)?;
    let mut count = vec![0u32; width as usize * height as usize];
    for j in 0..src.height() {
        for i in 0..src.width() {
            let Some(p) = apply(&m, DVec2::new(f64::from(i) + 0.5, f64::from(j) + 0.5)) else {
                continue;
            };
            let (x, y) = (p.x.floor(), p.y.floor());
            if x >= 0.0 && y >= 0.0 && x < f64::from(width) && y < f64::from(height) {
                let (x, y) = (x as u32, y as u32);
                out.set(x, y, src.get(i, j));
                count[(y * width + x) as usize] += 1;
            }
        }
    }
    let mut stats = ForwardStats::default();
    let (sw, sh) = (f64::from(src.width()), f64::from(src.height()));
    for (k, &c) in count.iter().enumerate() {
        let centre = DVec2::new(
            (k % width as usize) as f64 + 0.5,
            (k / width as usize) as f64 + 0.5,
        );
        match c {
            0 => {
                // A hole if the pixel's centre maps back inside the source.
                if let Some(p) = apply(&inv, centre) {
                    if p.x >= 0.0 && p.y >= 0.0 && p.x < sw && p.y < sh {
                        stats.holes += 1;
                    }
                }
            }
            1 => stats.written += 1,
            _ => {
                stats.written += 1;
                stats.multiply_written += 1;
            }
        }
    }
    Ok((out, stats))
}

/// Adds the box-filtered image of one row of texels into `out`: texel k
/// covers [edges[k], edges[k + 1]) in the output, and each output pixel
/// receives each texel's value times the length of their overlap.
fn resample_line(values: &[Vec4], edges: &[f64], out: &mut [Vec4]) {
    let n = out.len() as f64;
    for (k, v) in values.iter().enumerate() {
        let (a, b) = (edges[k], edges[k + 1]);
        if !(a.is_finite() && b.is_finite()) {
            continue;
        }
        let (lo, hi) = (a.min(b).max(0.0), a.max(b).min(n));
        if lo >= hi {
            continue;
        }
        let mut p = lo.floor();
        while p < hi {
            let overlap = (p + 1.0).min(hi) - p.max(lo);
            out[p as usize] += *v * overlap as f32;
            p += 1.0;
        }
    }
}

/// Catmull-Smith two-pass warp with 1-D area filtering (see the module docs).
pub fn two_pass(src: &Image<Rgba>, m: DMat3, width: u32, height: u32) -> Result<Image<Rgba>> {
    // The intermediate image (at most as tall as the source or the output
    // allow), the output in Vec4 and again in Rgba.
    let pixels = u64::from(width) * u64::from(height);
    let mid = u64::from(width) * u64::from(src.width().max(src.height()));
    check(&m, width, height, (mid + 2 * pixels).saturating_mul(16))?;
    // The horizontal pass moves source texels along their rows to their
    // final x; it collapses when x' hardly depends on x (rotations near 90
    // degrees). Then the source is transposed first, so that its rows run
    // along the source's y, whose dependence dx'/dy is strong.
    let c = DVec2::new(f64::from(src.width()), f64::from(src.height())) * 0.5;
    let h = 1e-3;
    let dx_along = |e: DVec2| {
        apply(&m, c + e)
            .zip(apply(&m, c - e))
            .map_or(0.0, |(a, b)| ((a.x - b.x) / (2.0 * h)).abs())
    };
    if dx_along(DVec2::new(h, 0.0)) >= dx_along(DVec2::new(0.0, h)) {
        two_pass_rows_first(src, &m, width, height)
    } else {
        let swap = DMat3::from_cols(DVec3::Y, DVec3::X, DVec3::Z);
        two_pass_rows_first(&transpose(src), &(m * swap), width, height)
    }
}

fn transpose(img: &Image<Rgba>) -> Image<Rgba> {
    Image::from_fn(img.height(), img.width(), |x, y| img.get(y, x)).expect("same number of texels")
}

fn two_pass_rows_first(
    src: &Image<Rgba>,
    m: &DMat3,
    width: u32,
    height: u32,
) -> Result<Image<Rgba>> {
    let (sw, sh) = (src.width() as usize, src.height() as usize);
    // Premultiplied alpha, so partial coverage at the edges blends correctly.
    let pre = |c: Rgba| {
        let v = c.to_vec4();
        Vec4::new(v.x * v.w, v.y * v.w, v.z * v.w, v.w)
    };
    let r = m.transpose(); // rows of M
    let x_of = |x: f64, y: f64| {
        (r.x_axis.x * x + r.x_axis.y * y + r.x_axis.z)
            / (r.z_axis.x * x + r.z_axis.y * y + r.z_axis.z)
    };
    // Pass 1: row j of the source (at y = j + 1/2) becomes row j of the
    // intermediate image, each texel moved to its final x.
    let mut mid = vec![Vec4::ZERO; width as usize * sh];
    for j in 0..sh {
        let y = j as f64 + 0.5;
        let values: Vec<Vec4> = (0..sw).map(|i| pre(src.get(i as u32, j as u32))).collect();
        let edges: Vec<f64> = (0..=sw).map(|i| x_of(i as f64, y)).collect();
        resample_line(
            &values,
            &edges,
            &mut mid[j * width as usize..(j + 1) * width as usize],
        );
    }
    // Pass 2: column x' of the intermediate image; its texel j came from
    // source row j, at the source x that maps to x' on that row. Move it to
    // its final y' = Y(x, y) along the texel's edges y = j and j + 1.
    let mut out = vec![Vec4::ZERO; width as usize * height as usize];
    let mut column = vec![Vec4::ZERO; height as usize];
    for xo in 0..width as usize {
        let xp = xo as f64 + 0.5;
        let y_at = |y: f64| {
            // Solve X(x, y) = x' for x, then map (x, y) to y'.
            let den = xp * r.z_axis.x - r.x_axis.x;
            let x = (r.x_axis.y * y + r.x_axis.z - xp * (r.z_axis.y * y + r.z_axis.z)) / den;
            let q = *m * DVec3::new(x, y, 1.0);
            if den.abs() < 1e-12 || q.z.abs() < 1e-12 {
                f64::NAN
            } else {
                q.y / q.z
            }
        };
        let values: Vec<Vec4> = (0..sh).map(|j| mid[j * width as usize + xo]).collect();
        let edges: Vec<f64> = (0..=sh).map(|j| y_at(j as f64)).collect();
        column.iter_mut().for_each(|c| *c = Vec4::ZERO);
        resample_line(&values, &edges, &mut column);
        for (yo, c) in column.iter().enumerate() {
            out[yo * width as usize + xo] = *c;
        }
    }
    let pixels = out
        .into_iter()
        .map(|v| {
            let a = v.w.min(1.0);
            if a > 0.0 {
                Rgba::new(v.x / v.w, v.y / v.w, v.z / v.w, a)
            } else {
                Rgba::TRANSPARENT
            }
        })
        .collect();
    Image::from_vec(width, height, pixels)
}

/// Parses "a b c; d e f; g h i" (rows; commas also separate numbers).
pub fn parse_matrix(s: &str) -> Result<DMat3> {
    let rows: Vec<Vec<f64>> = s
        .split(';')
        .map(|r| {
            r.split(|c: char| c == ',' || c.is_whitespace())
                .filter(|t| !t.is_empty())
                .map(|t| {
                    t.parse::<f64>()
                        .map_err(|_| Error::invalid("matrix", format!("'{t}' is not a number")))
                })
                .collect()
        })
        .collect::<Result<_>>()?;
    if rows.len() != 3 || rows.iter().any(|r| r.len() != 3) {
        return Err(Error::invalid(
            "matrix",
            format!("'{s}'; expected three rows of three numbers, \"a b c; d e f; g h i\""),
        ));
    }
    Ok(DMat3::from_cols_array_2d(&[
        [rows[0][0], rows[1][0], rows[2][0]],
        [rows[0][1], rows[1][1], rows[2][1]],
        [rows[0][2], rows[1][2], rows[2][2]],
    ]))
}

/// A texture for [`inverse`] warps: border wrap so the outside is transparent.
#[must_use]
pub fn border_texture(tex: Texture2D) -> Texture2D {
    tex.with_wrap(WrapMode::Border)
        .with_border(Rgba::TRANSPARENT)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::Filter;

    fn card() -> Image<Rgba> {
        Image::from_fn(32, 24, |x, y| {
            let c = ((x / 4 + y / 4) % 2) as f32;
            Rgba::new(c, x as f32 / 31.0, y as f32 / 23.0, 1.0)
        })
        .unwrap()
    }

    fn rmse(a: &Image<Rgba>, b: &Image<Rgba>, inset: u32) -> f32 {
        let mut s = 0.0;
        let mut n = 0;
        for y in inset..a.height() - inset {
            for x in inset..a.width() - inset {
                let d = a.get(x, y).to_vec4() - b.get(x, y).to_vec4();
                s += d.length_squared();
                n += 4;
            }
        }
        (s / n as f32).sqrt()
    }

    #[test]
    fn matrices_parse() {
        let m = parse_matrix("1 0 5; 0 2 0; 0 0 1").unwrap();
        assert_eq!(apply(&m, DVec2::new(1.0, 1.0)), Some(DVec2::new(6.0, 2.0)));
        assert!(parse_matrix("1 0; 0 1").is_err());
        assert!(parse_matrix("1 0 x; 0 1 0; 0 0 1").is_err());
    }

    #[test]
    fn identity_and_integer_shifts_are_exact_for_every_method() {
        let src = card();
        let id = DMat3::IDENTITY;
        let tex = border_texture(
            Texture2D::from_image(src.clone())
                .unwrap()
                .with_filter(Filter::Bilinear),
        );
        assert_eq!(inverse(&tex, id, 32, 24).unwrap(), src);
        assert_eq!(forward(&src, id, 32, 24).unwrap().0, src);
        assert!(rmse(&two_pass(&src, id, 32, 24).unwrap(), &src, 0) < 1e-6);
        let shift = parse_matrix("1 0 3; 0 1 2; 0 0 1").unwrap();
        let t = two_pass(&src, shift, 32, 24).unwrap();
        assert!((t.get(10, 10).to_vec4() - src.get(7, 8).to_vec4()).length() < 1e-5);
        assert_eq!(t.get(1, 1).a, 0.0);
    }

    #[test]
    fn forward_scanning_leaves_holes_when_magnifying_and_overwrites_when_minifying() {
        let src = card();
        let (_, up) = forward(&src, parse_matrix("2 0 0; 0 2 0; 0 0 1").unwrap(), 64, 48).unwrap();
        assert!(up.holes > 0 && up.multiply_written == 0, "{up:?}");
        let (_, down) = forward(
            &src,
            parse_matrix("0.5 0 0; 0 0.5 0; 0 0 1").unwrap(),
            16,
            12,
        )
        .unwrap();
        assert!(down.multiply_written > 0 && down.holes == 0, "{down:?}");
    }

    #[test]
    fn two_pass_agrees_with_the_inverse_warp() {
        let src = card();
        let tex = border_texture(
            Texture2D::from_image(src.clone())
                .unwrap()
                .with_filter(Filter::Bilinear),
        );
        let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
        // Rotation by 30 degrees about the centre, a 90-degree-ish one that
        // needs the transposed order, a scale and a perspective map.
        let rot = |c: f64, s: f64| {
            let t =
                DMat3::from_cols_array_2d(&[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [16.0, 12.0, 1.0]]);
            let r = DMat3::from_cols_array_2d(&[[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]]);
            t * r * t.inverse()
        };
        let (c85, s85) = (85f64.to_radians().cos(), 85f64.to_radians().sin());
        for (name, m) in [
            ("rotate 30", rot(c, s)),
            ("rotate 85", rot(c85, s85)),
            (
                "scale 1.5",
                parse_matrix("1.5 0 -8; 0 1.5 -6; 0 0 1").unwrap(),
            ),
            (
                "perspective",
                parse_matrix("1 0.1 0; 0 1 0; 0.004 0.002 1").unwrap(),
            ),
        ] {
            let a = inverse(&tex, m, 32, 24).unwrap();
            let b = two_pass(&src, m, 32, 24).unwrap();
            // Edges differ (box versus bilinear coverage); compare the inside.
            let e = rmse(&a, &b, 6);
            assert!(e < 0.12, "{name}: RMSE {e}");
        }
    }

    #[test]
    fn singular_and_non_finite_matrices_are_refused() {
        let src = card();
        assert!(two_pass(&src, parse_matrix("1 0 0; 2 0 0; 0 0 1").unwrap(), 8, 8).is_err());
        assert!(forward(&src, DMat3::from_cols_array(&[f64::NAN; 9]), 8, 8).is_err());
        assert!(two_pass(&src, DMat3::IDENTITY, 0, 8).is_err());
    }
}
