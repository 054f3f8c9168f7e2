//! Holes: fragments a material discards after visibility (solid-texture
//! bombing with `holes`, relief-mapped silhouettes). Where a fragment falls
//! in a hole, the nearest surface behind it at that sub-pixel is found
//! among the tile's triangles and shaded instead, up to `MAX_LAYERS` deep.

use glam::{Mat4, Vec3};

use super::fragments::Recipe;
use super::frame::{Aov, Fragment, Rect};
use super::setup::DrawTriangle;
use super::shade::{detail, shade, Shading};
use crate::color::Rgba;
use crate::material::{Material, Source};
use crate::procedural::solid::Solid;
use crate::scene::Scene;
use crate::surface::DetailKind;

/// Surfaces a sub-pixel looks through at most, holes after holes.
pub(super) const MAX_LAYERS: usize = 8;

/// Whether any material cuts holes (a solid texture with `holes`, or
/// relief mapping, whose silhouettes are discarded fragments).
pub(super) fn has_holes(scene: &Scene) -> bool {
    scene.materials.iter().any(|m| {
        matches!(m.base_color.source, Source::Solid(Solid::Bombing(b)) if b.holes)
            || relief_silhouettes(scene, m)
    })
}

/// Whether `m` is relief-mapped with a height that does not repeat on some
/// axis, so rays can leave it (silhouettes).
pub(super) fn relief_silhouettes(scene: &Scene, m: &Material) -> bool {
    m.detail.kind == DetailKind::Relief
        && m.detail.height.is_some_and(|h| {
            let w = scene.textures[h].wrap();
            [w.u, w.v].iter().any(|m| {
                matches!(
                    m,
                    crate::texture::WrapMode::Clamp | crate::texture::WrapMode::Border
                )
            })
        })
}

/// Whether fragment `f` falls in a hole of its material.
pub(super) fn is_hole(scene: &Scene, to_object: &[Mat4], eye: Vec3, f: &Fragment) -> bool {
    let m = &scene.materials[f.material as usize];
    if relief_silhouettes(scene, m) {
        return detail(&m.detail, scene, f, eye).discard;
    }
    match m.base_color.source {
        Source::Solid(s @ Solid::Bombing(b)) if b.holes => {
            s.eval_rgba(to_object[f.object as usize].transform_point3(f.position))
                .w
                == 0.0
        }
        _ => false,
    }
}

/// What filling a tile's holes reads.
pub(super) struct Cut<'a> {
    pub(super) shading: &'a Shading<'a>,
    pub(super) triangles: &'a [DrawTriangle],
    pub(super) aov: Aov,
    pub(super) recipe: &'a Recipe<'a>,
    pub(super) bin: &'a [u32],
    /// The visibility pass's 1/w a sub-pixel.
    pub(super) depth: &'a [f64],
    pub(super) rect: &'a Rect,
    pub(super) eye: Vec3,
}

impl Cut<'_> {
    /// Replaces the colour of each fragment in a hole with that of the
    /// nearest surface behind it not in a hole, or with `behind(sub-pixel)`
    /// (background or environment) when there is none.
    pub(super) fn fill(
        &self,
        frags: &[Fragment],
        colours: &mut [Rgba],
        behind: &dyn Fn(usize) -> Rgba,
    ) {
        let shading = self.shading;
        let (scene, to_object) = (shading.scene, &shading.to_object[..]);
        let triangles = self.triangles;
        for (f, c) in frags.iter().zip(colours.iter_mut()) {
            if !is_hole(scene, to_object, self.eye, f) {
                continue;
            }
            let k = f.pixel as usize;
            let (i, j) = self.rect.at(k);
            let (x, y) = self.rect.centre(k);
            let mut cut = self.depth[k];
            *c = behind(k);
            for _ in 0..MAX_LAYERS {
                // The nearest surface behind the cut one at this sub-pixel.
                let next = self
                    .bin
                    .iter()
                    .map(|&t| &triangles[t as usize])
                    .filter(|t| {
                        (t.scan.rows.0..=t.scan.rows.1).contains(&j) && {
                            let (a, b) = t.scan.span(j);
                            (a..=b).contains(&i)
                        }
                    })
                    .map(|t| (t.planes.depth.at(x, y), t))
                    .filter(|&(q, _)| q < cut)
                    .max_by(|a, b| a.0.total_cmp(&b.0));
                let Some((q, t)) = next else { break };
                let g = self.recipe.at(k, t, (x, y), f.weight, (1.0 / q) as f32);
                if !is_hole(scene, to_object, self.eye, &g) {
                    *c = shade(shading, self.eye, std::slice::from_ref(&g), self.aov)[0];
                    break;
                }
                cut = q;
            }
        }
    }
}
