//! Attribute interpolation across a triangle (seed section 3), and the exact
//! screen derivatives of the texture coordinates.
//!
//! - `perspective` (default): the seed's equation (1). Every attribute f
//!   is recovered as (f/w)(x, y) / (1/w)(x, y), where f/w and 1/w are affine
//!   functions of the pixel position. They are set up from the triangle's
//!   homogeneous vertices (X_i, Y_i, w_i): with k = M^-1 (sx, sy, 1), where
//!   the columns of M are the vertices and (sx, sy) the image-plane
//!   position, 1/w = sum k_i and f/w = sum k_i f_i. This holds for the
//!   whole plane of the triangle, also for vertices behind the eye, so the
//!   near-plane clipper does not disturb it.
//! - `affine`: f is interpolated linearly in screen space between the
//!   vertices of each drawn triangle (after clipping), as early hardware did.
//!
//! Derivatives: u = N / D with N, D affine in (x, y), so
//! du/dx = (N_x - u D_x) / D and du/dy = (N_y - u D_y) / D, exactly, per
//! pixel; for affine mapping they are the plane's constant slopes.

use glam::{DMat3, DVec3};

use super::clip::{ClipVertex, ATTRS};
use crate::names::names;

/// How attributes are interpolated across a triangle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Interp {
    /// Perspective-correct (interpolate f/z and 1/z, divide back).
    #[default]
    Perspective,
    /// Linear in screen space.
    Affine,
}

names!(Interp, "interpolation", { Perspective => "perspective", Affine => "affine" });

/// An affine function a x + b y + c of continuous pixel coordinates.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Plane {
    /// d/dx.
    pub a: f64,
    /// d/dy.
    pub b: f64,
    /// Value at (0, 0).
    pub c: f64,
}

impl Plane {
    /// The value at (x, y).
    #[inline(always)]
    #[must_use]
    pub(crate) fn at(&self, x: f64, y: f64) -> f64 {
        self.a * x + self.b * y + self.c
    }
}

/// Everything needed to evaluate a triangle's attributes at a pixel.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Planes {
    /// 1/w (perspective) or 1 (affine) as a plane; also the depth key.
    pub q: Plane,
    /// Each attribute times q.
    pub f: [Plane; ATTRS],
    /// 1/w for depth testing in either mode.
    pub depth: Plane,
}

/// The image-plane to pixel mapping: sx = 2x/W - 1, sy = 1 - 2y/H.
fn ndc_to_pixels(p: DVec3, width: u32, height: u32) -> Plane {
    // p.x sx + p.y sy + p.z
    Plane {
        a: 2.0 * p.x / f64::from(width),
        b: -2.0 * p.y / f64::from(height),
        c: p.z - p.x + p.y,
    }
}

/// Perspective planes of the triangle through three clip-space vertices;
/// `None` when its plane passes through the eye (seen edge-on).
#[must_use]
pub(crate) fn perspective_planes(v: &[ClipVertex; 3], width: u32, height: u32) -> Option<Planes> {
    let m = DMat3::from_cols(
        DVec3::new(v[0].clip.x, v[0].clip.y, v[0].clip.w),
        DVec3::new(v[1].clip.x, v[1].clip.y, v[1].clip.w),
        DVec3::new(v[2].clip.x, v[2].clip.y, v[2].clip.w),
    );
    let det = m.determinant();
    let scale = m.x_axis.length() * m.y_axis.length() * m.z_axis.length();
    if det.is_nan() || det.abs() <= 1e-12 * scale {
        return None;
    }
    // Rows of M^-1: k_i(sx, sy) = row_i . (sx, sy, 1).
    let inv = m.inverse().transpose();
    let rows = [inv.x_axis, inv.y_axis, inv.z_axis];
    let q = ndc_to_pixels(rows[0] + rows[1] + rows[2], width, height);
    let f = std::array::from_fn(|k| {
        ndc_to_pixels(
            rows[0] * v[0].attrs[k] + rows[1] * v[1].attrs[k] + rows[2] * v[2].attrs[k],
            width,
            height,
        )
    });
    Some(Planes { q, f, depth: q })
}

/// Affine planes through three vertices at pixel positions `p` (with their
/// clip-space attributes); the depth plane stays perspective.
#[must_use]
pub(crate) fn affine_planes(
    p: [(f64, f64); 3],
    v: &[ClipVertex; 3],
    depth: Plane,
) -> Option<Planes> {
    let (x0, y0) = p[0];
    let (x1, y1, x2, y2) = (p[1].0 - x0, p[1].1 - y0, p[2].0 - x0, p[2].1 - y0);
    let det = x1 * y2 - x2 * y1;
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let plane = |f0: f64, f1: f64, f2: f64| {
        let (d1, d2) = (f1 - f0, f2 - f0);
        let a = (d1 * y2 - d2 * y1) / det;
        let b = (x1 * d2 - x2 * d1) / det;
        Plane {
            a,
            b,
            c: f0 - a * x0 - b * y0,
        }
    };
    Some(Planes {
        q: Plane {
            a: 0.0,
            b: 0.0,
            c: 1.0,
        },
        f: std::array::from_fn(|k| plane(v[0].attrs[k], v[1].attrs[k], v[2].attrs[k])),
        depth,
    })
}

/// (value, d/dx, d/dy) of attribute `k` at (x, y), exact; `r` is 1 / q
/// there (q = `p.q.at(x, y)`).
#[inline(always)]
#[must_use]
pub(crate) fn with_derivatives(p: &Planes, k: usize, x: f64, y: f64, r: f64) -> (f64, f64, f64) {
    let f = p.f[k].at(x, y) * r;
    (f, (p.f[k].a - f * p.q.a) * r, (p.f[k].b - f * p.q.b) * r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::raster::clip::{ClipVertex, ATTRS};
    use glam::Vec3;

    #[test]
    fn derivatives_match_finite_differences_of_the_mapping() {
        // W1's camera: 1 above the plane, 12 degrees below the horizon.
        let cam = crate::scene::Camera::new(
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.0, 0.7920884, -0.9781476),
        );
        let (w, h) = (256u32, 256u32);
        let view = cam.view(w, h).unwrap();
        let corner = |p: [f32; 3], uv: [f64; 2]| {
            let mut attrs = [0.0; ATTRS];
            attrs[0] = uv[0];
            attrs[1] = uv[1];
            ClipVertex {
                clip: view.clip(Vec3::from_array(p)),
                attrs,
            }
        };
        let tri = [
            corner([-4000.0, 0.0, -1.0], [-1000.0, 0.25]),
            corner([4000.0, 0.0, -1.0], [1000.0, 0.25]),
            corner([4000.0, 0.0, -4000.0], [1000.0, 1000.0]),
        ];
        let planes = perspective_planes(&tri, w, h).unwrap();
        let uv_at = |x: f64, y: f64| {
            let d = view.ray(x, y);
            let o = view.origin;
            let t = -o.y / d.y;
            ((o.x + t * d.x) / 4.0, -(o.z + t * d.z) / 4.0)
        };
        for (x, y) in [(128.5, 200.5), (20.5, 120.5), (250.5, 90.5), (128.5, 255.5)] {
            let r = 1.0 / planes.q.at(x, y);
            let (u, dudx, dudy) = with_derivatives(&planes, 0, x, y, r);
            let (v, dvdx, dvdy) = with_derivatives(&planes, 1, x, y, r);
            let e = 1e-2;
            let (ua, va) = uv_at(x, y);
            let ((u1, v1), (u0, v0)) = (uv_at(x + e, y), uv_at(x - e, y));
            let ((u3, v3), (u2, v2)) = (uv_at(x, y + e), uv_at(x, y - e));
            let close = |a: f64, b: f64| (a - b).abs() <= 2e-3 * b.abs().max(1e-3);
            assert!((u - ua).abs() < 1e-3 && (v - va).abs() < 1e-3);
            assert!(
                close(dudx, (u1 - u0) / (2.0 * e)),
                "du/dx {dudx} at ({x}, {y})"
            );
            assert!(close(dvdx, (v1 - v0) / (2.0 * e)), "dv/dx {dvdx}");
            assert!(close(dudy, (u3 - u2) / (2.0 * e)), "du/dy {dudy}");
            assert!(
                close(dvdy, (v3 - v2) / (2.0 * e)),
                "dv/dy {dvdy} vs {}",
                (v3 - v2) / (2.0 * e)
            );
        }
    }
}
