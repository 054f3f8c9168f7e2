//! Image error metrics: how far a render is from its reference.
//!
//! - `rmse`: root mean square error over every pixel and the three colour
//!   channels, in linear light (ANCHORS.md's W1 measure).
//! - `psnr`: 10 log10(1 / MSE) in dB, peak 1 in linear light.
//! - `ssim`: Wang et al. (2004) structural similarity of the luma
//!   (Rec. 709 weights) of the sRGB-encoded images, with their 11 x 11
//!   Gaussian window (sigma 1.5) and constants K1 = 0.01, K2 = 0.03 for a
//!   dynamic range of 1; windows are clipped at the image edges.
//! - `heat_map`: per-pixel error sqrt(mean over RGB of the squared
//!   difference), scaled so `scale` maps to the top of an inferno-like ramp.

use crate::color::{linear_to_srgb, Rgba};
use crate::error::{Error, Result};
use crate::image::Image;

fn same_size(a: &Image<Rgba>, b: &Image<Rgba>) -> Result<()> {
    if a.width() != b.width() || a.height() != b.height() {
        return Err(Error::invalid(
            "images",
            format!(
                "{} x {} and {} x {} differ in size; compare images of the same size",
                a.width(),
                a.height(),
                b.width(),
                b.height()
            ),
        ));
    }
    Ok(())
}

/// Mean squared error over RGB, in linear light.
pub fn mse(a: &Image<Rgba>, b: &Image<Rgba>) -> Result<f64> {
    same_size(a, b)?;
    let sum: f64 = a
        .texels()
        .iter()
        .zip(b.texels())
        .map(|(p, q)| {
            let d = (p.to_vec4() - q.to_vec4()).truncate().as_dvec3();
            d.length_squared()
        })
        .sum();
    Ok(sum / (3 * a.texels().len()) as f64)
}

/// Root mean squared error over RGB, in linear light.
pub fn rmse(a: &Image<Rgba>, b: &Image<Rgba>) -> Result<f64> {
    Ok(mse(a, b)?.sqrt())
}

/// Peak signal-to-noise ratio in dB (peak 1); infinite for equal images.
pub fn psnr(a: &Image<Rgba>, b: &Image<Rgba>) -> Result<f64> {
    Ok(-10.0 * mse(a, b)?.log10())
}

fn luma(img: &Image<Rgba>) -> Vec<f64> {
    img.texels()
        .iter()
        .map(|p| {
            let s = |c: f32| f64::from(linear_to_srgb(c.clamp(0.0, 1.0)));
            0.2126 * s(p.r) + 0.7152 * s(p.g) + 0.0722 * s(p.b)
        })
        .collect()
}

/// Separable Gaussian blur (11 taps, sigma 1.5), normalised over the taps
/// inside the image.
fn blur(v: &[f64], w: usize, h: usize) -> Vec<f64> {
    let taps: Vec<f64> = (-5i32..=5)
        .map(|k| (-(f64::from(k * k)) / (2.0 * 1.5 * 1.5)).exp())
        .collect();
    let pass = |src: &[f64], along_x: bool| {
        let mut out = vec![0.0; src.len()];
        for y in 0..h {
            for x in 0..w {
                let (mut s, mut n) = (0.0, 0.0);
                for (t, k) in taps.iter().zip(-5i64..=5) {
                    let (xx, yy) = if along_x {
                        (x as i64 + k, y as i64)
                    } else {
                        (x as i64, y as i64 + k)
                    };
                    if (0..w as i64).contains(&xx) && (0..h as i64).contains(&yy) {
                        s += t * src[yy as usize * w + xx as usize];
                        n += t;
                    }
                }
                out[y * w + x] = s / n;
            }
        }
        out
    };
    pass(&pass(v, true), false)
}

/// Mean structural similarity (1 for equal images).
pub fn ssim(a: &Image<Rgba>, b: &Image<Rgba>) -> Result<f64> {
    same_size(a, b)?;
    let (w, h) = (a.width() as usize, a.height() as usize);
    let (x, y) = (luma(a), luma(b));
    let prod = |p: &[f64], q: &[f64]| p.iter().zip(q).map(|(p, q)| p * q).collect::<Vec<_>>();
    let (mx, my) = (blur(&x, w, h), blur(&y, w, h));
    let (sxx, syy, sxy) = (
        blur(&prod(&x, &x), w, h),
        blur(&prod(&y, &y), w, h),
        blur(&prod(&x, &y), w, h),
    );
    let (c1, c2) = ((0.01f64).powi(2), (0.03f64).powi(2));
    let sum: f64 = (0..w * h)
        .map(|i| {
            let (mx, my) = (mx[i], my[i]);
            let vx = sxx[i] - mx * mx;
            let vy = syy[i] - my * my;
            let cxy = sxy[i] - mx * my;
            ((2.0 * mx * my + c1) * (2.0 * cxy + c2)) / ((mx * mx + my * my + c1) * (vx + vy + c2))
        })
        .sum();
    Ok(sum / (w * h) as f64)
}

/// The per-pixel error of `a` against `b` as a colour ramp (black, purple,
/// orange, yellow-white), `scale` the error at the top of the ramp.
pub fn heat_map(a: &Image<Rgba>, b: &Image<Rgba>, scale: f32) -> Result<Image<Rgba>> {
    same_size(a, b)?;
    const RAMP: [[f32; 3]; 5] = [
        [0.0, 0.0, 0.0],
        [0.16, 0.01, 0.33],
        [0.73, 0.05, 0.19],
        [0.98, 0.47, 0.02],
        [0.99, 0.99, 0.64],
    ];
    let texels = a
        .texels()
        .iter()
        .zip(b.texels())
        .map(|(p, q)| {
            let d = (p.to_vec4() - q.to_vec4()).truncate();
            let e = (d.length_squared() / 3.0).sqrt() / scale.max(f32::MIN_POSITIVE);
            let t = if e.is_finite() {
                e.clamp(0.0, 1.0)
            } else {
                1.0
            } * 4.0;
            let i = (t as usize).min(3);
            let f = t - i as f32;
            let c: [f32; 3] =
                std::array::from_fn(|k| RAMP[i][k] + (RAMP[i + 1][k] - RAMP[i][k]) * f);
            Rgba::new(c[0], c[1], c[2], 1.0)
        })
        .collect();
    Image::from_vec(a.width(), a.height(), texels)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn img(f: impl Fn(u32, u32) -> f32) -> Image<Rgba> {
        Image::from_fn(16, 12, |x, y| {
            let v = f(x, y);
            Rgba::new(v, v, v, 1.0)
        })
        .unwrap()
    }

    #[test]
    fn metrics_of_known_differences() {
        let a = img(|x, y| (x + y) as f32 / 30.0);
        let b = img(|x, y| (x + y) as f32 / 30.0 + 0.1);
        assert!((rmse(&a, &b).unwrap() - 0.1).abs() < 1e-6);
        assert!((psnr(&a, &b).unwrap() - 20.0).abs() < 1e-4);
        assert_eq!(rmse(&a, &a).unwrap(), 0.0);
        assert_eq!(psnr(&a, &a).unwrap(), f64::INFINITY);
        assert!((ssim(&a, &a).unwrap() - 1.0).abs() < 1e-12);
        // Structure destroyed: a checker against its inverse.
        let c = img(|x, y| ((x + y) % 2) as f32);
        let d = img(|x, y| ((x + y + 1) % 2) as f32);
        assert!(ssim(&c, &d).unwrap() < 0.0);
        // A small shift in brightness keeps most of the structure.
        assert!(ssim(&a, &b).unwrap() > 0.5);
        let small = Image::from_fn(2, 2, |_, _| Rgba::TRANSPARENT).unwrap();
        assert!(rmse(&a, &small)
            .unwrap_err()
            .to_string()
            .contains("differ in size"));
        let h = heat_map(&a, &b, 0.1).unwrap();
        assert_eq!(h.get(0, 0), Rgba::new(0.99, 0.99, 0.64, 1.0));
        assert_eq!(
            heat_map(&a, &a, 0.1).unwrap().get(3, 3),
            Rgba::new(0.0, 0.0, 0.0, 1.0)
        );
    }
}
