//! One tile, stage by stage: visibility, the direct path where it takes
//! every visible triangle, fragments for the rest, shading, holes, and
//! the resolve (background or environment where nothing was hit,
//! A-buffer compositing, the N x N box filter into pixels).

use std::mem::MaybeUninit;

use glam::Vec4;

use super::fragments::{Fragments, Recipe};
use super::frame::{Aov, Rect, TILE};
use super::holes;
use super::layers;
use super::setup::DrawTriangle;
use super::shade::{shade, Shading};
use super::visibility::{Visibility, NONE};
use crate::color::Rgba;
use crate::envmap::{EnvCoord, EnvironmentMap};
use crate::scene::{opaque, View};

/// What every tile of one frame shares.
pub(super) struct Frame<'a> {
    pub(super) shading: &'a Shading<'a>,
    pub(super) view: &'a View,
    pub(super) triangles: &'a [DrawTriangle],
    pub(super) aov: Aov,
    /// Texture samples a sub-pixel side, at most (the reference render).
    pub(super) inner: u32,
    /// Whether the direct path may shade the materials it handles.
    pub(super) direct: bool,
}

/// Where a tile's pixels go: row r of the tile starts at `pixels[r * stride]`
/// (not yet written: the image's memory is not initialised beforehand).
pub(super) struct Target<'p> {
    pub(super) pixels: &'p mut [MaybeUninit<Rgba>],
    pub(super) stride: usize,
}

impl Target<'_> {
    /// Row `r` of a tile `w` pixels wide.
    fn row(&mut self, r: usize, w: usize) -> &mut [MaybeUninit<Rgba>] {
        &mut self.pixels[r * self.stride..r * self.stride + w]
    }
}

/// The camera ray through sub-pixel `k`, with its derivatives.
fn camera_ray(view: &View, rect: &Rect, k: usize) -> EnvCoord {
    let (x, y) = rect.centre(k);
    EnvCoord {
        dir: view.ray(x, y).as_vec3(),
        dx: (view.right * (2.0 * view.tan_half * view.aspect / f64::from(view.width))).as_vec3(),
        dy: (view.up * (-2.0 * view.tan_half / f64::from(view.height))).as_vec3(),
    }
}

/// Renders the tile whose first pixel is (`x0`, `y0`) from the triangles
/// of its bin into `target`.
pub(super) fn render_tile(frame: &Frame, bin: &[u32], (x0, y0): (u32, u32), target: Target) {
    let (shading, triangles, aov) = (frame.shading, frame.triangles, frame.aov);
    let scene = shading.scene;
    let n = scene.output.spp;
    let (w, h) = (
        TILE.min(scene.output.width - x0),
        TILE.min(scene.output.height - y0),
    );
    let rect = Rect {
        sx0: i64::from(x0 * n),
        sy0: i64::from(y0 * n),
        sw: i64::from(w * n),
        sh: i64::from(h * n),
        w,
        h,
        n,
    };
    let vis = Visibility::of(scene, triangles, bin, &rect, aov);
    let direct = shading.direct(aov, frame.inner).filter(|_| frame.direct);
    let handled = |m: u32| direct.is_some_and(|d| d.handles(m));
    // Fragment records for what the direct path does not shade.
    let general = bin
        .iter()
        .any(|&t| !handled(triangles[t as usize].material));
    let environment = scene
        .output
        .environment
        .filter(|_| aov == Aov::Color)
        .map(|e| &scene.environments[e]);
    let sub = (rect.sx0, rect.sy0, rect.sw as usize);
    if let Some(d) = direct.filter(|_| !general && n == 1 && environment.is_none()) {
        // Everything direct at one sample a pixel: straight into the image.
        let background = opaque(scene.output.background).to_vec4();
        let rows = target.pixels.chunks_mut(target.stride);
        d.shade(triangles, &vis.id, sub, Some(background), rows);
        return;
    }
    let mut samples = vec![Vec4::ZERO; (rect.sw * rect.sh) as usize];
    if let Some(d) = direct {
        let rows = samples.chunks_mut(rect.sw as usize);
        d.shade(triangles, &vis.id, sub, None, rows);
    }
    let recipe = Recipe::new(scene, aov);
    let mut frags = Fragments::gather(
        &recipe,
        triangles,
        &vis,
        &rect,
        (frame.inner, general),
        &handled,
    );
    let background = match aov {
        Aov::Color => opaque(scene.output.background),
        _ => Rgba::TRANSPARENT,
    };
    let eye = frame.view.origin.as_vec3();
    let mut colours = shade(shading, eye, &frags.list, aov);
    let layer_colours = colours.split_off(frags.opaque);
    frags.list.truncate(frags.opaque);
    if holes::has_holes(scene) {
        let behind = |k: usize| {
            environment.map_or(background, |e| e.sample(camera_ray(frame.view, &rect, k)))
        };
        let cut = holes::Cut {
            shading: frame.shading,
            triangles: frame.triangles,
            aov: frame.aov,
            recipe: &recipe,
            bin,
            depth: &vis.depth,
            rect: &rect,
            eye,
        };
        cut.fill(&frags.list, &mut colours, &behind);
    }
    for (f, c) in frags.list.iter().zip(colours) {
        samples[f.pixel as usize] += c.to_vec4() * f.weight;
    }
    let layers = Layers {
        stacks: &frags.stacks,
        colours: &layer_colours,
        first: frags.opaque,
    };
    let seen = environment.map(|e| (e, frame.view));
    resolve(samples, &vis.id, &rect, background, seen, &layers, target);
}

/// The A-buffer's shaded stacks: (sub-pixel, first, count) into the
/// fragment list, whose layered colours start at `first`.
struct Layers<'a> {
    stacks: &'a [(usize, usize, usize)],
    colours: &'a [Rgba],
    first: usize,
}

/// Sub-pixel colours to pixels: the background (or the environment) where
/// nothing was hit, the A-buffer's stacks composited over what is behind
/// them, then N x N sub-pixels box-filtered into each pixel.
fn resolve(
    samples: Vec<Vec4>,
    id: &[u32],
    rect: &Rect,
    background: Rgba,
    environment: Option<(&EnvironmentMap, &View)>,
    layers: &Layers,
    mut target: Target,
) {
    let (w, h, n, sw) = (rect.w, rect.h, rect.n, rect.sw);
    if n == 1 && environment.is_none() && layers.stacks.is_empty() {
        // Nothing more to add: straight into the image.
        for (r, (src, ids)) in samples
            .chunks_exact(sw as usize)
            .zip(id.chunks_exact(sw as usize))
            .enumerate()
        {
            for ((o, c), &t) in target.row(r, w as usize).iter_mut().zip(src).zip(ids) {
                o.write(if t == NONE { background } else { (*c).into() });
            }
        }
        return;
    }
    let mut samples: Vec<Rgba> = samples
        .into_iter()
        .zip(id)
        .map(|(c, &t)| if t == NONE { background } else { c.into() })
        .collect();
    if let Some((env, view)) = environment {
        let empty: Vec<usize> = (0..id.len()).filter(|&k| id[k] == NONE).collect();
        let rays: Vec<EnvCoord> = empty.iter().map(|&k| camera_ray(view, rect, k)).collect();
        let mut seen = vec![Rgba::TRANSPARENT; rays.len()];
        env.sample_many(&rays, &mut seen).expect("lengths match");
        for (k, c) in empty.into_iter().zip(seen) {
            samples[k] = Rgba::new(c.r, c.g, c.b, 1.0);
        }
    }
    for &(k, first, count) in layers.stacks {
        let stack = &layers.colours[first - layers.first..first - layers.first + count];
        samples[k] = layers::composite(stack, samples[k]);
    }
    if n == 1 {
        for (r, src) in samples.chunks_exact(w as usize).enumerate() {
            for (o, c) in target.row(r, w as usize).iter_mut().zip(src) {
                o.write(*c);
            }
        }
        return;
    }
    // Box filter N x N sub-pixels into each pixel.
    let inv = 1.0 / (n * n) as f32;
    for py in 0..h {
        let out = target.row(py as usize, w as usize);
        for (px, o) in (0..w).zip(out) {
            let mut acc = Vec4::ZERO;
            for sy in 0..n {
                let row = ((py * n + sy) as i64 * sw) as usize;
                for sx in 0..n {
                    acc += samples[row + (px * n + sx) as usize].to_vec4();
                }
            }
            o.write((acc * inv).into());
        }
    }
}
