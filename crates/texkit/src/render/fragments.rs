//! Fragments: what shading reads at a visible sub-pixel (uv and its exact
//! derivatives, position, normal and their derivatives where a material
//! needs them, tangent, depth), made from a triangle's interpolation
//! planes, or from a ray's hit and its differentials.

use glam::{Vec2, Vec3, Vec4};

use super::frame::{Aov, Fragment, Hit, Rect};
use super::setup::DrawTriangle;
use super::visibility::{Visibility, NONE};
use crate::material::{Lighting, Material, Source};
use crate::raster::interp::At;
use crate::raster::Derivatives;
use crate::scene::Scene;
use crate::surface::DetailKind;
use crate::texture::{Ellipse, TexCoord, Texture2D};

/// Whether a channel of `m` reads the surface position (solid and
/// procedural textures).
pub(super) fn reads_position(m: &Material) -> bool {
    m.channels().any(|(_, c)| {
        matches!(
            c.source,
            Source::Solid(_) | Source::Procedural(_) | Source::Volume(_)
        )
    })
}

/// Texture samples a side for a reference fragment: enough for about one
/// sample a texel along the footprint's major axis, at most `inner`.
pub(super) fn supersampling(scene: &Scene, f: &Fragment, inner: u32) -> u32 {
    match scene.materials[f.material as usize].base_color.source {
        Source::Constant(_) => 1,
        Source::Solid(_)
        | Source::Procedural(_)
        | Source::TextureBombing(_)
        | Source::Volume(_) => inner,
        Source::Texture(_) => {
            let (_, dx, dy, size) = base_lookup(scene, f).expect("a raster base colour");
            let major = Ellipse::of(dx * size, dy * size).major;
            if major.is_finite() {
                (major.ceil() as u32).clamp(1, inner)
            } else {
                inner
            }
        }
    }
}

/// The raster base colour's texture at fragment `f`, the lookup's finite
/// uv derivatives through the channel's transform, and the texture's size.
pub(super) fn base_lookup<'s>(
    scene: &'s Scene,
    f: &Fragment,
) -> Option<(&'s Texture2D, Vec2, Vec2, Vec2)> {
    let base = &scene.materials[f.material as usize].base_color;
    let Source::Texture(t) = base.source else {
        return None;
    };
    let tex = &scene.textures[t];
    let size = Vec2::new(tex.width() as f32, tex.height() as f32);
    let (dx, dy) = base
        .transform
        .apply(TexCoord::new(f.uv, f.dx, f.dy))
        .finite_derivatives();
    Some((tex, dx, dy, size))
}

/// How fragments are made for one render: which materials need the
/// surface position and normal, their derivatives, or the tangent.
pub(super) struct Recipe<'a> {
    scene: &'a Scene,
    /// Position and normal (lighting, detail, solid textures, the normal AOV).
    needs_geometry: Vec<bool>,
    /// Also the derivatives of the unit normal (mirror reflections).
    mirrors: Vec<bool>,
    normal_mapped: Vec<bool>,
    /// The scene's derivative mode (exact for reference renders).
    derivatives: Derivatives,
}

impl<'a> Recipe<'a> {
    pub(super) fn new(scene: &'a Scene, aov: Aov) -> Self {
        let per_material = |f: &dyn Fn(&Material) -> bool| scene.materials.iter().map(f).collect();
        Recipe {
            scene,
            needs_geometry: per_material(&|m| {
                aov == Aov::Normal
                    || (aov == Aov::Color
                        && (m.lighting != Lighting::Unlit
                            || m.environments().next().is_some()
                            || m.detail.kind != DetailKind::None
                            || reads_position(m)))
            }),
            mirrors: per_material(&|m| m.reflect.is_some()),
            normal_mapped: per_material(&|m| m.detail.normal_map.is_some()),
            derivatives: scene.output.derivatives,
        }
    }

    /// The fragment of `tri` at image point (`x`, `y`) for sub-pixel `k`.
    pub(super) fn at(
        &self,
        k: usize,
        tri: &DrawTriangle,
        (x, y): (f64, f64),
        weight: f32,
        depth: f32,
    ) -> Fragment {
        let p = &tri.planes;
        let at = At::new(p, x, y, self.derivatives);
        let r = at.r();
        let (u, dudx, dudy) = at.attr(p, 0);
        let (v, dvdx, dvdy) = at.attr(p, 1);
        let attribute = |a: usize| {
            let (x, y, z) = (at.attr(p, a), at.attr(p, a + 1), at.attr(p, a + 2));
            (
                Vec3::new(x.0 as f32, y.0 as f32, z.0 as f32),
                Vec3::new(x.1 as f32, y.1 as f32, z.1 as f32),
                Vec3::new(x.2 as f32, y.2 as f32, z.2 as f32),
            )
        };
        let mi = tri.material as usize;
        let (position, dpdx, dpdy, normal, dndx, dndy) = if self.mirrors[mi] {
            let (position, dpdx, dpdy) = attribute(2);
            let (n, dx, dy) = attribute(5);
            let len = n.length();
            let u = n.normalize_or_zero();
            // d(n / |n|) = (dn - u (u . dn)) / |n|
            let unit = |d: Vec3| {
                if len > 0.0 {
                    (d - u * u.dot(d)) / len
                } else {
                    Vec3::ZERO
                }
            };
            (position, dpdx, dpdy, u, unit(dx), unit(dy))
        } else if self.needs_geometry[mi] {
            let attr = |a: usize| (p.f[a].at(x, y) * r) as f32;
            let (position, dpdx, dpdy) = attribute(2);
            let normal = Vec3::new(attr(5), attr(6), attr(7)).normalize_or_zero();
            (position, dpdx, dpdy, normal, Vec3::ZERO, Vec3::ZERO)
        } else {
            (
                Vec3::ZERO,
                Vec3::ZERO,
                Vec3::ZERO,
                Vec3::ZERO,
                Vec3::ZERO,
                Vec3::ZERO,
            )
        };
        let has_tangents = !self.scene.objects[tri.object as usize]
            .mesh
            .tangents
            .is_empty();
        let tangent = if self.normal_mapped[mi] && has_tangents {
            let t = |a: usize| (p.f[a].at(x, y) * r) as f32;
            let w = if t(11) < 0.0 { -1.0 } else { 1.0 };
            Vec4::new(t(8), t(9), t(10), w)
        } else {
            Vec4::ZERO
        };
        Fragment {
            pixel: k as u32,
            weight,
            uv: Vec2::new(u as f32, v as f32),
            dx: Vec2::new(dudx as f32, dvdx as f32),
            dy: Vec2::new(dudy as f32, dvdy as f32),
            position,
            dpdx,
            dpdy,
            normal,
            dndx,
            dndy,
            tangent,
            depth,
            material: tri.material,
            object: tri.object,
        }
    }
}

/// A tile's fragments to shade: the opaque ones first, then the A-buffer's
/// in front of them, nearest first.
pub(super) struct Fragments {
    pub(super) list: Vec<Fragment>,
    /// How many of `list` are opaque.
    pub(super) opaque: usize,
    /// (sub-pixel, first index in `list`, count) of each A-buffer stack.
    pub(super) stacks: Vec<(usize, usize, usize)>,
}

impl Fragments {
    /// The fragments of the visible sub-pixels whose material `skip` does
    /// not take (none with `opaque_rows` false), each texture-supersampled
    /// up to `inner` x `inner`, then the A-buffer's.
    pub(super) fn gather(
        recipe: &Recipe,
        triangles: &[DrawTriangle],
        vis: &Visibility,
        rect: &Rect,
        (inner, opaque_rows): (u32, bool),
        skip: &dyn Fn(u32) -> bool,
    ) -> Self {
        let scene = recipe.scene;
        let (sx0, sy0, sw) = (rect.sx0, rect.sy0, rect.sw);
        let depth_at = |k: usize| (1.0 / vis.depth[k]) as f32;
        let mut list = Vec::new();
        let rows = if opaque_rows { 0..rect.sh } else { 0..0 };
        for row in rows {
            let y = (sy0 + row) as f64 + 0.5;
            for col in 0..sw {
                let k = (row * sw + col) as usize;
                let t = vis.id[k];
                if t == NONE {
                    continue;
                }
                let tri = &triangles[t as usize];
                if skip(tri.material) {
                    continue;
                }
                let x = (sx0 + col) as f64 + 0.5;
                let f = recipe.at(k, tri, (x, y), 1.0, depth_at(k));
                let m = if inner > 1 {
                    supersampling(scene, &f, inner)
                } else {
                    1
                };
                if m == 1 {
                    list.push(f);
                    continue;
                }
                // M x M stratified points inside the sub-pixel.
                let weight = 1.0 / (m * m) as f32;
                for b in 0..m {
                    let yy = (sy0 + row) as f64 + (f64::from(b) + 0.5) / f64::from(m);
                    for a in 0..m {
                        let xx = (sx0 + col) as f64 + (f64::from(a) + 0.5) / f64::from(m);
                        list.push(recipe.at(k, tri, (xx, yy), weight, depth_at(k)));
                    }
                }
            }
        }
        let opaque = list.len();
        let mut stacks = Vec::new();
        if let Some(l) = &vis.abuf {
            for (k, &d) in vis.depth.iter().enumerate() {
                let front = l.in_front(k, d);
                if front.is_empty() {
                    continue;
                }
                stacks.push((k, list.len(), front.len()));
                let at = rect.centre(k);
                for &(q, t) in front {
                    list.push(recipe.at(k, &triangles[t as usize], at, 1.0, (1.0 / q) as f32));
                }
            }
        }
        Fragments {
            list,
            opaque,
            stacks,
        }
    }
}

/// The fragment where a ray hits: barycentric coordinates are linear in the
/// hit point on the triangle's plane, and the footprint is the ray's
/// differentials (Igehy 1999) carried onto that plane.
pub(super) fn hit_fragment(scene: &Scene, eye: Vec3, k: usize, h: &Hit) -> Fragment {
    let o = &scene.objects[h.object];
    let [a, b, c] = o.mesh.triangles[h.triangle].map(|i| o.mesh.vertices[i as usize]);
    let (e1, e2) = (b.position - a.position, c.position - a.position);
    let n = e1.cross(e2);
    let p = h.origin + h.ray.dir * h.t;
    // Barycentric coordinates are linear in p on the plane: the dual
    // basis of the two edges.
    let inv = 1.0 / n.length_squared().max(1e-30);
    let (g1, g2) = (e2.cross(n) * inv, n.cross(e1) * inv);
    let (b1, b2) = ((p - a.position).dot(g1), (p - a.position).dot(g2));
    // Where the neighbouring rays meet the plane.
    let d_n = h.ray.dir.dot(n);
    let dp = |dd: Vec3| {
        let dt = if d_n != 0.0 {
            -h.t * dd.dot(n) / d_n
        } else {
            0.0
        };
        dd * h.t + h.ray.dir * dt
    };
    let (dpdx, dpdy) = (dp(h.ray.dx), dp(h.ray.dy));
    let lerp =
        |va: Vec3, vb: Vec3, vc: Vec3, w1: f32, w2: f32| va + (vb - va) * w1 + (vc - va) * w2;
    let delta =
        |va: Vec3, vb: Vec3, vc: Vec3, d: Vec3| (vb - va) * d.dot(g1) + (vc - va) * d.dot(g2);
    let uv3 = |v: &crate::geometry::Vertex| v.uv.extend(0.0);
    let (ua, ub, uc) = (uv3(&a), uv3(&b), uv3(&c));
    let normal = lerp(a.normal, b.normal, c.normal, b1, b2);
    let len = normal.length();
    let unit = normal.normalize_or_zero();
    let dn = |d: Vec3| {
        let dn = delta(a.normal, b.normal, c.normal, d);
        if len > 0.0 {
            (dn - unit * unit.dot(dn)) / len
        } else {
            Vec3::ZERO
        }
    };
    Fragment {
        pixel: k as u32,
        weight: 1.0,
        uv: lerp(ua, ub, uc, b1, b2).truncate(),
        dx: delta(ua, ub, uc, dpdx).truncate(),
        dy: delta(ua, ub, uc, dpdy).truncate(),
        position: p,
        dpdx,
        dpdy,
        normal: unit,
        dndx: dn(dpdx),
        dndy: dn(dpdy),
        tangent: match o.mesh.tangents.first() {
            Some(_) => {
                let [ta, tb, tc] =
                    o.mesh.triangles[h.triangle].map(|i| o.mesh.tangents[i as usize]);
                let t = ta + (tb - ta) * b1 + (tc - ta) * b2;
                Vec4::new(t.x, t.y, t.z, if ta.w < 0.0 { -1.0 } else { 1.0 })
            }
            None => Vec4::ZERO,
        },
        depth: (p - eye).length(),
        material: o.material as u32,
        object: h.object as u32,
    }
}
