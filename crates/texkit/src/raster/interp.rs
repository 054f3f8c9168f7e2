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
//! Derivatives ([`Derivatives`]): u = N / D with N, D affine in (x, y), so
//! du/dx = (N_x - u D_x) / D and du/dy = (N_y - u D_y) / D, exactly, per
//! pixel (`exact`, the default); for affine mapping they are the plane's
//! constant slopes. `quad` takes, as GPUs do (GL's dFdxCoarse, D3D11
//! functional spec 7.18.11), one pair for each 2 x 2 quad of (sub-)pixels
//! aligned to even coordinates: the top-left pixel's forward differences,
//! u(x0 + 1, y0) - u(x0, y0) and u(x0, y0 + 1) - u(x0, y0), from the
//! triangle's planes (so quads the triangle covers only in part have them
//! too, as a GPU's helper pixels do). Each difference is computed as
//! (N_x - u D_x) / D(x0 + 1, y0), which equals it exactly without the
//! cancellation of subtracting two nearby values.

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

/// Which screen derivatives of the attributes shading receives.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Derivatives {
    /// Each (sub-)pixel's own, exact.
    #[default]
    Exact,
    /// One pair for each 2 x 2 quad: coarse forward differences at its
    /// top-left pixel, as a GPU takes them.
    Quad,
}

names!(Derivatives, "derivatives", { Exact => "exact", Quad => "quad" });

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

/// A point of a triangle's planes where attributes and their derivatives
/// are read: the point, 1 / q there, and for [`Derivatives::Quad`] its
/// quad's top-left pixel centre with 1 / q there and at its right and lower
/// neighbours.
#[derive(Clone, Copy, Debug)]
pub(crate) struct At {
    x: f64,
    y: f64,
    r: f64,
    quad: Option<Quad>,
}

#[derive(Clone, Copy, Debug)]
struct Quad {
    x0: f64,
    y0: f64,
    /// 1 / q at (x0, y0), (x0 + 1, y0) and (x0, y0 + 1).
    r: [f64; 3],
}

impl At {
    /// Point (`x`, `y`) of `p`, derivatives as `mode` says.
    #[inline]
    pub(crate) fn new(p: &Planes, x: f64, y: f64, mode: Derivatives) -> At {
        let quad = (mode == Derivatives::Quad).then(|| {
            // The pixel's centre rounded down to an even column and row.
            let corner = |t: f64| 2.0 * (t.floor() * 0.5).floor() + 0.5;
            let (x0, y0) = (corner(x), corner(y));
            let q = |x: f64, y: f64| 1.0 / p.q.at(x, y);
            Quad {
                x0,
                y0,
                r: [q(x0, y0), q(x0 + 1.0, y0), q(x0, y0 + 1.0)],
            }
        });
        At {
            x,
            y,
            r: 1.0 / p.q.at(x, y),
            quad,
        }
    }

    /// 1 / q at the point.
    #[inline]
    pub(crate) fn r(&self) -> f64 {
        self.r
    }

    /// (value, d/dx, d/dy) of attribute `k`.
    #[inline(always)]
    #[must_use]
    pub(crate) fn attr(&self, p: &Planes, k: usize) -> (f64, f64, f64) {
        let f = &p.f[k];
        let v = f.at(self.x, self.y) * self.r;
        match &self.quad {
            None => (v, (f.a - v * p.q.a) * self.r, (f.b - v * p.q.b) * self.r),
            Some(c) => {
                // u1 - u0 = (N0 + N_x) / (D0 + D_x) - N0 / D0
                //         = (N_x - u0 D_x) / (D0 + D_x).
                let v0 = f.at(c.x0, c.y0) * c.r[0];
                (v, (f.a - v0 * p.q.a) * c.r[1], (f.b - v0 * p.q.b) * c.r[2])
            }
        }
    }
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
            let at = At::new(&planes, x, y, Derivatives::Exact);
            let (u, dudx, dudy) = at.attr(&planes, 0);
            let (v, dvdx, dvdy) = at.attr(&planes, 1);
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

    #[test]
    fn quad_derivatives_are_the_quads_forward_differences() {
        // A steep perspective plane, so the differences differ from the
        // exact derivatives at every pixel.
        let corner = |clip: [f64; 4], uv: [f64; 2]| {
            let mut attrs = [0.0; ATTRS];
            attrs[..2].copy_from_slice(&uv);
            ClipVertex {
                clip: glam::DVec4::from_array(clip),
                attrs,
            }
        };
        let tri = [
            corner([-1.0, -1.0, 0.0, 1.0], [0.0, 0.0]),
            corner([3.0, -1.0, 0.0, 4.0], [7.0, 0.0]),
            corner([-1.0, 2.0, 0.0, 2.5], [0.0, 5.0]),
        ];
        let planes = perspective_planes(&tri, 64, 64).unwrap();
        let value = |x: f64, y: f64, k: usize| planes.f[k].at(x, y) / planes.q.at(x, y);
        for (x, y) in [
            (10.5, 20.5),
            (11.5, 20.5),
            (10.5, 21.5),
            (11.5, 21.5),
            (33.5, 7.5),
        ] {
            let (x0, y0) = (x - (x - 0.5) % 2.0, y - (y - 0.5) % 2.0);
            let exact = At::new(&planes, x, y, Derivatives::Exact);
            let quad = At::new(&planes, x, y, Derivatives::Quad);
            for k in 0..2 {
                let (v, dx, dy) = quad.attr(&planes, k);
                assert_eq!(v, exact.attr(&planes, k).0, "the value is the pixel's own");
                let fx = value(x0 + 1.0, y0, k) - value(x0, y0, k);
                let fy = value(x0, y0 + 1.0, k) - value(x0, y0, k);
                let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
                assert!(close(dx, fx), "d/dx {dx} against {fx} at ({x}, {y})");
                assert!(close(dy, fy), "d/dy {dy} against {fy} at ({x}, {y})");
                assert!((dx - exact.attr(&planes, k).1).abs() > 1e-6);
            }
        }
    }

    #[test]
    fn derivative_modes_parse_and_print() {
        for d in [Derivatives::Exact, Derivatives::Quad] {
            assert_eq!(d.to_string().parse::<Derivatives>().unwrap(), d);
        }
        let e = "fine".parse::<Derivatives>().unwrap_err().to_string();
        assert!(e.contains("exact") && e.contains("quad"), "{e}");
    }
}
