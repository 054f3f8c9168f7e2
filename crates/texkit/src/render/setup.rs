//! Triangle setup: every object's triangles projected to homogeneous clip
//! coordinates (f64), their perspective (or affine) planes set up from the
//! unclipped vertices, clipped against the near plane and a guard band,
//! fanned and converted to fixed point; and displacement mapping, which
//! changes the meshes before setup.

use glam::Vec4;
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::raster::clip::{clip_triangle, ClipVertex};
use crate::raster::interp::{affine_planes, perspective_planes, Planes};
use crate::raster::scanline::{ScanTriangle, MAX_COORD};
use crate::raster::Interp;
use crate::scene::{Scene, View};
use crate::surface::{self, DetailKind};

/// Largest number of triangles after clipping.
pub(super) const MAX_TRIANGLES: usize = 1 << 26;

/// A triangle ready to draw: coverage, interpolation planes, material.
pub(super) struct DrawTriangle {
    pub(super) scan: ScanTriangle,
    pub(super) planes: Planes,
    pub(super) material: u32,
    pub(super) object: u32,
}

/// Clip-space vertex of a mesh vertex: attributes u, v, position, normal
/// and tangent (zero without one).
pub(super) fn clip_vertex(
    view: &View,
    v: &crate::geometry::Vertex,
    tangent: Option<&Vec4>,
) -> ClipVertex {
    let t = tangent.copied().unwrap_or(Vec4::ZERO);
    ClipVertex {
        clip: view.clip(v.position),
        attrs: [
            v.uv.x.into(),
            v.uv.y.into(),
            v.position.x.into(),
            v.position.y.into(),
            v.position.z.into(),
            v.normal.x.into(),
            v.normal.y.into(),
            v.normal.z.into(),
            t.x.into(),
            t.y.into(),
            t.z.into(),
            t.w.into(),
        ],
    }
}

pub(super) fn setup(scene: &Scene, view: &View) -> Result<Vec<DrawTriangle>> {
    let (w, h) = (view.width, view.height);
    // The guard band in image-plane units keeps pixel positions below MAX_COORD.
    let guard = MAX_COORD / f64::from(w.max(h)) - 1.0;
    let interp = scene.output.interp;
    let cull = scene.output.cull_back_faces;
    let per_object: Vec<Vec<DrawTriangle>> = scene
        .objects
        .par_iter()
        .enumerate()
        .map(|(oi, o)| {
            let mut out = Vec::new();
            for tri in &o.mesh.triangles {
                let v = tri.map(|i| {
                    clip_vertex(
                        view,
                        &o.mesh.vertices[i as usize],
                        o.mesh.tangents.get(i as usize),
                    )
                });
                let Some(persp) = perspective_planes(&v, w, h) else {
                    continue;
                };
                let poly = clip_triangle(v, guard);
                let px: Vec<(f64, f64)> = poly
                    .iter()
                    .map(|c| {
                        (
                            (c.clip.x / c.clip.w + 1.0) * 0.5 * f64::from(w),
                            (1.0 - c.clip.y / c.clip.w) * 0.5 * f64::from(h),
                        )
                    })
                    .collect();
                for k in 1..poly.len().saturating_sub(1) {
                    let p = [px[0], px[k], px[k + 1]];
                    let Some(scan) = ScanTriangle::new(p) else {
                        continue;
                    };
                    if cull && !scan.front {
                        continue;
                    }
                    let planes = match interp {
                        Interp::Perspective => persp,
                        Interp::Affine => {
                            match affine_planes(p, &[poly[0], poly[k], poly[k + 1]], persp.depth) {
                                Some(a) => a,
                                None => continue,
                            }
                        }
                    };
                    out.push(DrawTriangle {
                        scan,
                        planes,
                        material: o.material as u32,
                        object: oi as u32,
                    });
                }
            }
            out
        })
        .collect();
    let count: usize = per_object.iter().map(Vec::len).sum();
    if count > MAX_TRIANGLES {
        return Err(Error::scene(format!(
            "{count} triangles to draw; at most {MAX_TRIANGLES}"
        )));
    }
    Ok(per_object.into_iter().flatten().collect())
}

/// `scene` with the meshes of `displace` materials displaced.
pub(super) fn displace(scene: &Scene) -> Result<std::borrow::Cow<'_, Scene>> {
    let displaced = |o: &crate::scene::Object| {
        let d = &scene.materials[o.material].detail;
        (d.kind == DetailKind::Displace).then_some(d)
    };
    if !scene.objects.iter().any(|o| displaced(o).is_some()) {
        return Ok(std::borrow::Cow::Borrowed(scene));
    }
    let mut s = scene.clone();
    for o in &mut s.objects {
        if let Some(d) = displaced(o) {
            let h = d.height.expect("check() asks displace for a height");
            // The height field is read through the detail's uv transform.
            let mut mesh = o.mesh.clone();
            for v in &mut mesh.vertices {
                v.uv = d.transform.linear(v.uv) + d.transform.offset;
            }
            let mut shifted =
                surface::displace::displaced(&mesh, &scene.textures[h], d.height_scale)?;
            if !d.transform.is_identity() {
                for v in &mut shifted.vertices {
                    v.uv = d.transform.unapply(v.uv);
                }
            }
            o.mesh = shifted;
        }
    }
    Ok(std::borrow::Cow::Owned(s))
}
