//! Rays against a scene's triangles through a BVH (`obvhs`' BVH2, PLOC
//! build): nearest hits for environment maps made by ray casting, and
//! occlusion for shadow rays.

use std::time::Duration;

use glam::{Vec3, Vec3A};
use obvhs::bvh2::builder::build_bvh2_from_tris;
use obvhs::bvh2::Bvh2;
use obvhs::ray::{Ray, RayHit};
use obvhs::triangle::Triangle;
use obvhs::BvhBuildParams;

use crate::scene::Scene;

/// The scene's triangles in a BVH.
pub(crate) struct SceneBvh {
    bvh: Bvh2,
    tris: Vec<Triangle>,
    /// (object, triangle) of each entry of `tris`.
    ids: Vec<(usize, usize)>,
    /// A length a little above the scene's float precision, for offsetting
    /// ray origins off surfaces.
    pub epsilon: f32,
}

impl SceneBvh {
    /// The BVH of every object's triangles; `None` for an empty scene.
    pub(super) fn of(scene: &Scene) -> Option<Self> {
        let mut tris = Vec::new();
        let mut ids = Vec::new();
        let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
        for (oi, o) in scene.objects.iter().enumerate() {
            for (ti, t) in o.mesh.triangles.iter().enumerate() {
                let p = t.map(|i| o.mesh.vertices[i as usize].position);
                for q in p {
                    lo = lo.min(q);
                    hi = hi.max(q);
                }
                tris.push(Triangle {
                    v0: p[0].into(),
                    v1: p[1].into(),
                    v2: p[2].into(),
                });
                ids.push((oi, ti));
            }
        }
        if tris.is_empty() {
            return None;
        }
        let bvh = build_bvh2_from_tris(
            &tris,
            BvhBuildParams::medium_build(),
            &mut Duration::default(),
        );
        Some(SceneBvh {
            bvh,
            tris,
            ids,
            epsilon: (hi - lo).max_element().max(1e-6) * 1e-4,
        })
    }

    /// The nearest hit along `dir` from `origin`: (object, triangle, t).
    pub(super) fn nearest(&self, origin: Vec3, dir: Vec3) -> Option<(usize, usize, f32)> {
        let mut hit = RayHit::none();
        let ray = Ray::new_inf(Vec3A::from(origin), Vec3A::from(dir));
        let found = self.bvh.ray_traverse(ray, &mut hit, |r, id| {
            intersect(&self.tris[self.bvh.primitive_indices[id] as usize], r)
        });
        found.then(|| {
            let (o, t) = self.ids[self.bvh.primitive_indices[hit.primitive_id as usize] as usize];
            (o, t, hit.t)
        })
    }

    /// Whether anything lies along `dir` from `origin` before `t_max`.
    pub(super) fn occluded(&self, origin: Vec3, dir: Vec3, t_max: f32) -> bool {
        let mut hit = RayHit::none();
        let ray = Ray::new(Vec3A::from(origin), Vec3A::from(dir), 0.0, t_max);
        self.bvh.ray_traverse(ray, &mut hit, |r, id| {
            intersect(&self.tris[self.bvh.primitive_indices[id] as usize], r)
        })
    }
}

/// Slack on the barycentric coordinates: rays through a shared edge hit
/// one of its triangles (Moller-Trumbore alone can miss both).
const EDGE_SLACK: f32 = 1e-5;

/// Distance along `ray` to `t` (Moller & Trumbore 1997), infinity for a miss.
fn intersect(t: &Triangle, ray: &Ray) -> f32 {
    let (e1, e2) = (t.v1 - t.v0, t.v2 - t.v0);
    let p = ray.direction.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-20 {
        return f32::INFINITY;
    }
    let inv = 1.0 / det;
    let s = ray.origin - t.v0;
    let u = s.dot(p) * inv;
    let q = s.cross(e1);
    let v = ray.direction.dot(q) * inv;
    let d = e2.dot(q) * inv;
    let inside = u >= -EDGE_SLACK && v >= -EDGE_SLACK && u + v <= 1.0 + EDGE_SLACK;
    if inside && d > ray.tmin && d < ray.tmax {
        d
    } else {
        f32::INFINITY
    }
}
