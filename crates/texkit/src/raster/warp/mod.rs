//! Image warps by a 3 x 3 projective matrix (seed section 2.1), three ways:
//!
//! - [`inverse`] (`inverse.rs`): each output pixel centre is mapped back through M^-1 and
//!   looked up with a texture filter, with the exact Jacobian of the
//!   inverse mapping as the footprint (the approach the seed recommends).
//! - [`forward`] (texture scanning, `forward.rs`): each source texel is sent to the output
//!   pixel its centre maps to; this leaves holes where the map magnifies
//!   and writes pixels several times where it minifies, which it counts.
//! - [`two_pass`] (`two_pass.rs`): Catmull & Smith's separable warp (SIGGRAPH 1980): a
//!   horizontal pass moves every row to its final x, a vertical pass every
//!   column to its final y, each a 1-D resampling with exact box (area)
//!   filtering. When the horizontal pass would collapse the image (|dx'/dx|
//!   smaller than |dx'/dy| at the centre, e.g. rotations near 90 degrees),
//!   the source is transposed first, so its rows run along y.
//!
//! The matrix maps source pixel coordinates (x, y, 1) — x right, y down,
//! texel centres at half-integers — to output coordinates (x', y', w'),
//! the output point being (x'/w', y'/w').

mod forward;
mod inverse;
mod two_pass;

pub use forward::{forward, ForwardStats};
pub use inverse::inverse;
pub use two_pass::two_pass;

use glam::{DMat3, DVec2, DVec3};

use crate::color::Rgba;
use crate::error::{Error, Result};
use crate::image::Limits;
use crate::texture::{Texture2D, WrapMode};

/// Checks the output size and the matrix; `bytes` is what the method holds
/// at its peak, checked against the memory budget before it is allocated.
pub(super) fn check(m: &DMat3, width: u32, height: u32, bytes: u64) -> Result<DMat3> {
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

pub(super) fn apply(m: &DMat3, p: DVec2) -> Option<DVec2> {
    let q = *m * DVec3::new(p.x, p.y, 1.0);
    (q.z.abs() > 1e-12).then(|| DVec2::new(q.x / q.z, q.y / q.z))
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
    use crate::image::Image;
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
