//! Parametrization (seed section 1): surfaces whose texture coordinates
//! are their own parameters.
//!
//! - A triangle's barycentric parametrization (Figure 5): a point a0 p0 +
//!   a1 p1 + a2 p2 (a0 + a1 + a2 = 1) has uv a0 uv0 + a1 uv1 + a2 uv2; the
//!   renderer interpolates uv this way, perspective-correct.
//! - The bilinear patch (Figure 6) through four corners,
//!   p(s, t) = lerp(lerp(c0, c1, s), lerp(c3, c2, s), t), and the bicubic
//!   Bezier patch of 16 control points, p(s, t) = sum B_i(s) B_j(t) c_4j+i
//!   with the Bernstein polynomials B; each tessellated n x n (1 to
//!   `MAX_SEGMENTS`) with uv = (s, t) and normals from central differences
//!   of p.

use glam::{Vec2, Vec3};

use super::mesh::{Mesh, Vertex};
use super::primitives::{check_segments, face_normal, grid};
use crate::error::Result;

/// One triangle with per-vertex uvs (barycentric parametrization).
#[must_use]
pub fn triangle(p: [Vec3; 3], uv: [Vec2; 3]) -> Mesh {
    let n = face_normal(p[0], p[1], p[2]);
    Mesh {
        vertices: (0..3).map(|i| Vertex::new(p[i], n, uv[i])).collect(),
        triangles: vec![[0, 1, 2]],
        tangents: Vec::new(),
    }
}

/// The bilinear patch through corners `c[0]` (s, t) = (0, 0), `c[1]` (1, 0),
/// `c[2]` (1, 1), `c[3]` (0, 1), tessellated n x n with uv = (s, t).
pub fn bilinear_patch(c: [Vec3; 4], n: u32) -> Result<Mesh> {
    check_segments("patch subdivisions", n, 1)?;
    let p = |s: f32, t: f32| {
        (c[0] * (1.0 - s) + c[1] * s) * (1.0 - t) + (c[3] * (1.0 - s) + c[2] * s) * t
    };
    Ok(patch_grid(n, p))
}

/// The bicubic Bezier patch with control points c[4 j + i] (row j along t,
/// column i along s), tessellated n x n with uv = (s, t).
pub fn bezier_patch(c: &[Vec3; 16], n: u32) -> Result<Mesh> {
    check_segments("patch subdivisions", n, 1)?;
    let bernstein = |t: f32| {
        let u = 1.0 - t;
        [u * u * u, 3.0 * u * u * t, 3.0 * u * t * t, t * t * t]
    };
    let p = |s: f32, t: f32| {
        let (bs, bt) = (bernstein(s), bernstein(t));
        let mut p = Vec3::ZERO;
        for j in 0..4 {
            for i in 0..4 {
                p += c[4 * j + i] * (bs[i] * bt[j]);
            }
        }
        p
    };
    Ok(patch_grid(n, p))
}

/// Tessellates a parametric surface; normals from central differences.
fn patch_grid(n: u32, p: impl Fn(f32, f32) -> Vec3) -> Mesh {
    const H: f32 = 1e-3;
    grid(n, n, |s, t| {
        let ds = p((s + H).min(1.0), t) - p((s - H).max(0.0), t);
        let dt = p(s, (t + H).min(1.0)) - p(s, (t - H).max(0.0));
        // The grid's triangles wind so that dt x ds is their front.
        (p(s, t), dt.cross(ds).normalize_or_zero())
    })
}
