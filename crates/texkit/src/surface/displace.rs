//! Displacement: the height field as real geometry, the ground truth the
//! other techniques approximate (rendered by the same renderer, with shadow
//! rays for self-shadowing).
//!
//! Each triangle is split into n x n smaller ones, n = ceil(its longest
//! edge in texels of the height's level 0), at most `MAX_SPLIT`; every new
//! vertex moves along the interpolated normal by k (h - 1) S (k =
//! `height_scale`, S the triangle's world length per uv unit, h read
//! bilinearly on level 0), so h = 1 stays on the surface as in relief
//! mapping. Normals are the height field's (the bump normal of the
//! level-0 gradient at one texel), so shading differs from bump mapping
//! only by what real geometry adds: occlusion, parallax, silhouettes and
//! shadows.

use glam::{Vec2, Vec3};

use super::frame::Frame;
use super::height::Heights;
use crate::error::{Error, Result};
use crate::geometry::{Mesh, Vertex};
use crate::texture::{Filter, TexCoord, Texture2D};

/// Largest split of one triangle's edges.
pub const MAX_SPLIT: u32 = 1024;
/// Largest number of triangles a displaced mesh may have.
pub const MAX_TRIANGLES: usize = 1 << 24;

/// `mesh` displaced by `height` (R channel) for depth `k`.
pub fn displaced(mesh: &Mesh, height: &Texture2D, k: f32) -> Result<Mesh> {
    let tex = height.clone().with_filter(Filter::Bilinear);
    let heights = Heights {
        texture: &tex,
        dx: Vec2::ZERO,
        dy: Vec2::ZERO,
    };
    let size = Vec2::new(tex.width() as f32, tex.height() as f32);
    let mut out = Mesh::default();
    let mut count = 0usize;
    for tri in &mesh.triangles {
        let [a, b, c] = tri.map(|i| mesh.vertices[i as usize]);
        let longest = [(a.uv, b.uv), (b.uv, c.uv), (c.uv, a.uv)]
            .iter()
            .map(|(p, q)| ((*q - *p) * size).length())
            .fold(0.0, f32::max);
        let n = if longest.is_finite() {
            (longest.ceil() as u32).clamp(1, MAX_SPLIT)
        } else {
            1
        };
        count += (n * n) as usize;
        if count > MAX_TRIANGLES {
            return Err(Error::invalid(
                "displaced mesh",
                format!(
                    "more than {MAX_TRIANGLES} triangles at one per height texel; use a smaller height texture"
                ),
            ));
        }
        // dp/du and dp/dv of the triangle's parametrization.
        let (e1, e2) = (b.position - a.position, c.position - a.position);
        let (t1, t2) = (b.uv - a.uv, c.uv - a.uv);
        let det = t1.x * t2.y - t2.x * t1.y;
        let (pu, pv) = if det.abs() > 1e-20 {
            ((e1 * t2.y - e2 * t1.y) / det, (e2 * t1.x - e1 * t2.x) / det)
        } else {
            (Vec3::ZERO, Vec3::ZERO)
        };
        // Row j of the barycentric grid has n + 1 - j vertices.
        let mut starts = Vec::with_capacity(n as usize + 1);
        for j in 0..=n {
            starts.push(out.vertices.len() as u32);
            for i in 0..=(n - j) {
                let (wb, wc) = (i as f32 / n as f32, j as f32 / n as f32);
                let wa = 1.0 - wb - wc;
                let lerp = |x: Vec3, y: Vec3, z: Vec3| x * wa + y * wb + z * wc;
                let uv = a.uv * wa + b.uv * wb + c.uv * wc;
                let p = lerp(a.position, b.position, c.position);
                let nrm = lerp(a.normal, b.normal, c.normal).normalize_or_zero();
                let (position, normal) = match Frame::from_tangents(pu, pv, nrm) {
                    Some(f) => {
                        let h = tex.sample_deferred_one(TexCoord::point(uv.x, uv.y)).r;
                        (
                            p + f.n * (k * (h - 1.0) * f.scale),
                            super::bump::bumped(&f, k, super::bump::gradient(&heights, uv)),
                        )
                    }
                    None => (p, nrm),
                };
                out.vertices.push(Vertex::new(position, normal, uv));
            }
        }
        for j in 0..n {
            for i in 0..(n - j) {
                let (v00, v10) = (starts[j as usize] + i, starts[j as usize] + i + 1);
                let v01 = starts[j as usize + 1] + i;
                out.triangles.push([v00, v10, v01]);
                if i + 1 < n - j {
                    let v11 = starts[j as usize + 1] + i + 1;
                    out.triangles.push([v10, v11, v01]);
                }
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::Rgba;
    use crate::image::Image;

    #[test]
    fn a_flat_top_stays_and_depth_follows_the_height() {
        let quad = crate::geometry::primitives::quad(
            [
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(2.0, 0.0, 0.0),
                Vec3::new(2.0, 2.0, 0.0),
                Vec3::new(0.0, 2.0, 0.0),
            ],
            [
                Vec2::new(0.0, 1.0),
                Vec2::new(1.0, 1.0),
                Vec2::new(1.0, 0.0),
                Vec2::new(0.0, 0.0),
            ],
        );
        let half = Image::new(8, 8, Rgba::new(0.5, 0.5, 0.5, 1.0)).unwrap();
        let m = displaced(&quad, &Texture2D::from_image(half).unwrap(), 0.1).unwrap();
        // 8 x 8 texels: each of the two triangles split 8 (edges) .. 12
        // (diagonal) times; every vertex 0.5 x 0.1 x 2 below the quad.
        assert!(m.triangles.len() >= 2 * 64);
        for v in &m.vertices {
            assert!((v.position.z - -0.1).abs() < 1e-5, "{:?}", v.position);
            assert!((v.normal - Vec3::Z).length() < 1e-5);
        }
        m.validate().unwrap();
        // Every triangle faces the same way as the quad.
        for t in &m.triangles {
            let [a, b, c] = t.map(|i| m.vertices[i as usize].position);
            assert!((b - a).cross(c - a).z > 0.0);
        }
    }
}
