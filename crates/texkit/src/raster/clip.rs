//! Clipping in homogeneous coordinates (Sutherland-Hodgman) against the near
//! plane w = near and a guard band |X|, |Y| <= G w far outside the image, so
//! that every vertex that reaches the rasterizer has a bounded, finite
//! pixel position (a plane passing under the camera still renders: its part
//! in front of the near plane is kept).

use glam::DVec4;

/// Attributes carried through clipping (interpolated linearly in clip space,
/// which is perspective-correct at the new vertices).
pub(crate) const ATTRS: usize = 12;

/// A vertex in clip space with its attributes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ClipVertex {
    /// (X, Y, 0, w): X / w, Y / w in [-1, 1] on the image.
    pub clip: DVec4,
    /// Attributes (uv, world position, normal, tangent).
    pub attrs: [f64; ATTRS],
}

/// The distance of the near plane, in the camera's w (view-axis) units.
pub(crate) const NEAR: f64 = 1e-4;

/// Clips a triangle and returns the convex polygon inside (0 to 8 vertices).
#[must_use]
pub(crate) fn clip_triangle(tri: [ClipVertex; 3], guard: f64) -> Vec<ClipVertex> {
    let planes: [fn(&DVec4, f64) -> f64; 5] = [
        |c, _| c.w - NEAR,
        |c, g| g * c.w - c.x,
        |c, g| g * c.w + c.x,
        |c, g| g * c.w - c.y,
        |c, g| g * c.w + c.y,
    ];
    let mut poly: Vec<ClipVertex> = tri.to_vec();
    for plane in planes {
        if poly.is_empty() {
            break;
        }
        let d: Vec<f64> = poly.iter().map(|v| plane(&v.clip, guard)).collect();
        if d.iter().all(|&d| d >= 0.0) {
            continue;
        }
        let mut out = Vec::with_capacity(poly.len() + 1);
        for i in 0..poly.len() {
            let j = (i + 1) % poly.len();
            let (a, b, da, db) = (poly[i], poly[j], d[i], d[j]);
            if da >= 0.0 {
                out.push(a);
            }
            if (da >= 0.0) != (db >= 0.0) {
                let t = da / (da - db);
                out.push(lerp(&a, &b, t));
            }
        }
        poly = out;
    }
    poly
}

fn lerp(a: &ClipVertex, b: &ClipVertex, t: f64) -> ClipVertex {
    let mut attrs = [0.0; ATTRS];
    for (k, o) in attrs.iter_mut().enumerate() {
        *o = a.attrs[k] + (b.attrs[k] - a.attrs[k]) * t;
    }
    ClipVertex {
        clip: a.clip + (b.clip - a.clip) * t,
        attrs,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, w: f64, u: f64) -> ClipVertex {
        let mut attrs = [0.0; ATTRS];
        attrs[0] = u;
        ClipVertex {
            clip: DVec4::new(x, y, 0.0, w),
            attrs,
        }
    }

    #[test]
    fn inside_triangles_are_untouched_and_behind_ones_vanish() {
        let t = [
            v(0.0, 0.0, 1.0, 0.0),
            v(0.5, 0.0, 1.0, 1.0),
            v(0.0, 0.5, 2.0, 2.0),
        ];
        assert_eq!(clip_triangle(t, 100.0), t.to_vec());
        let behind = [
            v(0.0, 0.0, -1.0, 0.0),
            v(1.0, 0.0, -1.0, 0.0),
            v(0.0, 1.0, -2.0, 0.0),
        ];
        assert!(clip_triangle(behind, 100.0).is_empty());
    }

    #[test]
    fn near_plane_cuts_with_interpolated_attributes() {
        // One vertex behind the eye: the quad in front remains.
        let t = [
            v(0.0, 0.0, -1.0, 0.0),
            v(0.0, 0.0, 1.0, 1.0),
            v(0.1, 0.0, 1.0, 1.0),
        ];
        let p = clip_triangle(t, 1e6);
        assert_eq!(p.len(), 4, "{p:?}");
        for q in &p {
            assert!(q.clip.w >= NEAR - 1e-12);
        }
        // The new vertex on edge 0-1 sits at w = NEAR with u interpolated.
        let cut = p.iter().find(|q| (q.clip.w - NEAR).abs() < 1e-12).unwrap();
        assert!((cut.attrs[0] - (1.0 + NEAR) / 2.0).abs() < 1e-9);
    }

    #[test]
    fn guard_band_bounds_projected_positions() {
        let t = [
            v(-1e9, 0.0, 1.0, 0.0),
            v(1e9, 0.0, 1.0, 0.0),
            v(0.0, 1e9, 1.0, 0.0),
        ];
        for q in clip_triangle(t, 64.0) {
            assert!(q.clip.x.abs() <= 64.0 * q.clip.w + 1e-6);
            assert!(q.clip.y.abs() <= 64.0 * q.clip.w + 1e-6);
        }
    }
}
