//! Catmull & Smith's two-pass warp (SIGGRAPH 1980): rows to their final
//! x, then columns to their final y, each a 1-D resampling with exact box
//! (area) filtering; the source is transposed first when the row pass would
//! collapse it.

use glam::{DMat3, DVec2, DVec3, Vec4};

use super::{apply, check};
use crate::color::Rgba;
use crate::error::Result;
use crate::image::Image;

/// Adds the box-filtered image of one row of texels into `out`: texel k
/// covers [edges[k], edges[k + 1]) in the output, and each output pixel
/// receives each texel's value times the length of their overlap.
pub(super) fn resample_line(values: &[Vec4], edges: &[f64], out: &mut [Vec4]) {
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

pub(super) fn transpose(img: &Image<Rgba>) -> Image<Rgba> {
    Image::from_fn(img.height(), img.width(), |x, y| img.get(y, x)).expect("same number of texels")
}

pub(super) fn two_pass_rows_first(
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
