//! Scene -> image: triangle setup, binning into tiles, and per tile a
//! visibility pass (scanline spans, depth test on 1/w) followed by one
//! shading pass over the visible fragments, with every texture lookup of a
//! tile made through the batch API with exact derivatives.
//!
//! Supersampling (`spp` = N) renders each tile at N times the resolution and
//! box-averages N x N sub-pixels into each pixel; a sub-pixel's derivatives
//! are those of the sub-pixel, so each sample is filtered for its own
//! footprint. Tiles are independent and their triangles are drawn in scene
//! order, so the image does not depend on the number of threads.

use std::mem::MaybeUninit;
use std::sync::atomic::{AtomicUsize, Ordering};

use glam::{Mat4, Vec2, Vec3, Vec4};
use rayon::prelude::*;

use crate::color::Rgba;
use crate::envmap::EnvCoord;
use crate::error::{Error, Result};
use crate::image::{Image, Limits};
use crate::material::shininess;
use crate::material::{AlphaMode, Lighting, Material, Source};
use crate::names::names;
use crate::procedural::solid::Solid;
use crate::raster::clip::{clip_triangle, ClipVertex};
use crate::raster::depth::depth_span;
use crate::raster::interp::{affine_planes, perspective_planes, with_derivatives, Planes};
use crate::raster::scanline::{ScanTriangle, MAX_COORD};
use crate::raster::Interp;
use crate::scene::{opaque, Light, Scene, View};
use crate::surface::{self, DetailKind};
use crate::texture::{level_of_detail, Ellipse, TexCoord, Texture2D};

mod channels;
mod direct;
pub mod environments;
mod layers;
mod raytrace;

pub use environments::bake_environments;
use raytrace::SceneBvh;

/// Output pixels on a side of a tile.
const TILE: u32 = 32;
/// Largest `spp` (N x N samples a pixel).
pub const MAX_SPP: u32 = 32;
/// Largest number of triangles after clipping.
const MAX_TRIANGLES: usize = 1 << 26;

/// What a render writes into each pixel.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Aov {
    /// The shaded colour (linear RGB, alpha 1).
    #[default]
    Color,
    /// R = u, G = v (before wrapping), B = mip level D of the base-colour
    /// texture (0 without one; clamped to [-32, 32]), A = 1 where a surface
    /// was hit.
    Uv,
    /// R = G = B = distance along the view axis, A = hit.
    Depth,
    /// The world-space shading normal, A = hit.
    Normal,
}

names!(Aov, "AOV", { Color => "color", Uv => "uv", Depth => "depth", Normal => "normal" });

/// A triangle ready to draw: coverage, interpolation planes, material.
struct DrawTriangle {
    scan: ScanTriangle,
    planes: Planes,
    material: u32,
    object: u32,
}

/// Renders `scene`. `progress(done, total)` is called as tiles finish.
pub fn render(
    scene: &Scene,
    aov: Aov,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Image<Rgba>> {
    render_with(scene, aov, 1, None, progress)
}

/// [`render`] that gives up at `deadline`: no tile starts after it, and
/// the render returns [`Error::TimeLimit`] (a server frees its render slot
/// this way).
pub fn render_until(
    scene: &Scene,
    aov: Aov,
    deadline: std::time::Instant,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Image<Rgba>> {
    render_with(scene, aov, 1, Some(deadline), progress)
}

/// Largest total samples a pixel side of [`render_reference`].
pub const MAX_REFERENCE_SAMPLES: u32 = 256;

/// The box-filtered ground truth of `scene`'s colour, as ANCHORS.md's W1
/// reference is made: `scene.output.spp` = N gives N x N sub-pixels for
/// visibility, and each visible sub-pixel is supersampled further with
/// M x M stratified point samples, each a bilinear lookup on level 0, M =
/// ceil(the sub-pixel footprint's major axis in texels), at most
/// `max_samples` / N (so at most `max_samples` samples a pixel side).
/// Solid and procedural textures take the most samples. Every texture's
/// filter is replaced by bilinear; procedural textures are point sampled.
pub fn render_reference(
    scene: &Scene,
    max_samples: u32,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Image<Rgba>> {
    render_reference_until(scene, max_samples, None, progress)
}

/// [`render_reference`] that gives up at `deadline`, as [`render_until`].
pub fn render_reference_until(
    scene: &Scene,
    max_samples: u32,
    deadline: Option<std::time::Instant>,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Image<Rgba>> {
    if !(1..=MAX_REFERENCE_SAMPLES).contains(&max_samples) {
        return Err(Error::invalid(
            "reference samples",
            format!("{max_samples}; expected 1 to {MAX_REFERENCE_SAMPLES} a pixel side"),
        ));
    }
    let mut s = scene.clone();
    for t in &mut s.textures {
        *t = t.clone().with_filter(crate::texture::Filter::Bilinear);
    }
    // Procedural textures are point sampled: the supersampling filters them.
    for m in &mut s.materials {
        m.for_each_channel_mut(|c| {
            if let Source::Procedural(p) = &mut c.source {
                p.antialias = false;
            }
        });
    }
    let inner = (max_samples / s.output.spp.max(1)).max(1);
    render_with(&s, Aov::Color, inner, deadline, progress)
}

/// Renders with up to `inner` x `inner` texture samples a sub-pixel,
/// starting no tile after `deadline`.
fn render_with(
    scene: &Scene,
    aov: Aov,
    inner: u32,
    deadline: Option<std::time::Instant>,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Image<Rgba>> {
    let started = std::time::Instant::now();
    let late = std::sync::atomic::AtomicBool::new(false);
    check(scene)?;
    let displaced = displace(scene)?;
    let scene = displaced.as_ref();
    let out = &scene.output;
    let n = out.spp;
    let view = scene.camera.view(out.width * n, out.height * n)?;
    let triangles = setup(scene, &view)?;
    let (tx, ty) = (out.width.div_ceil(TILE), out.height.div_ceil(TILE));
    let bins = bin(&triangles, tx, ty, TILE * n);
    let shading = Shading::new(scene);
    let done = AtomicUsize::new(0);
    let total = bins.len();
    let width = out.width as usize;
    let count = width * out.height as usize;
    let mut pixels: Vec<Rgba> = Vec::with_capacity(count);
    // A band of tiles a work item, each tile written in place; the tiles
    // cover the image, every one writing each of its pixels.
    pixels.spare_capacity_mut()[..count]
        .par_chunks_mut(width * TILE as usize)
        .zip(bins.par_chunks(tx as usize))
        .enumerate()
        .for_each(|(r, (band, bins))| {
            for (c, bin) in bins.iter().enumerate() {
                if deadline
                    .is_some_and(|d| late.load(Ordering::Relaxed) || std::time::Instant::now() > d)
                {
                    late.store(true, Ordering::Relaxed);
                    return;
                }
                let (x0, y0) = (c as u32 * TILE, r as u32 * TILE);
                let tile = Target {
                    pixels: &mut band[x0 as usize..],
                    stride: width,
                };
                render_tile(&shading, &view, &triangles, bin, (x0, y0), aov, inner, tile);
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
            }
        });
    if late.load(Ordering::Relaxed) {
        // Some tiles were never written: the buffer stays empty.
        let limit = deadline.map_or(0.0, |d| d.saturating_duration_since(started).as_secs_f64());
        return Err(Error::TimeLimit { seconds: limit });
    }
    // SAFETY: every pixel was written above (a panic there never gets here,
    // and a render past its deadline returned above).
    unsafe { pixels.set_len(count) };
    let image = Image::from_vec(out.width, out.height, pixels)?;
    Ok(image)
}

/// Checks what [`render`] needs of a scene: sizes, sample counts, indices.
pub fn check(scene: &Scene) -> Result<()> {
    let out = &scene.output;
    Limits::DEFAULT.check("output image", out.width.into(), out.height.into())?;
    if !(1..=MAX_SPP).contains(&out.spp) {
        return Err(Error::invalid(
            "spp",
            format!(
                "{}; expected 1 to {MAX_SPP} (N x N samples a pixel)",
                out.spp
            ),
        ));
    }
    // Sub-pixel positions must stay well inside the guard band (2^21).
    let internal = u64::from(out.width.max(out.height)) * u64::from(out.spp);
    if internal > 1 << 19 {
        return Err(Error::invalid(
            "output size",
            format!(
                "{} x {} at spp {} is {internal} sub-pixels on a side; at most {} (lower the size or spp)",
                out.width,
                out.height,
                out.spp,
                1 << 19
            ),
        ));
    }
    if !out.background.is_finite() {
        return Err(Error::invalid("background", "it must be finite"));
    }
    if let Some(p) = scene.pending_environments.iter().find_map(|p| match p {
        crate::scene::PendingEnvironment::Generate { name, .. } => Some(name),
        crate::scene::PendingEnvironment::Loaded(_) => None,
    }) {
        return Err(Error::invalid(
            "scene",
            format!(
                "environment '{p}' is made from the scene and not made yet; call render::bake_environments (texkit.Scene and texkit render do) before rendering"
            ),
        ));
    }
    for (i, o) in scene.objects.iter().enumerate() {
        o.mesh.validate()?;
        if o.material >= scene.materials.len() {
            return Err(Error::invalid(
                "object",
                format!(
                    "object {i} uses material {} of {}",
                    o.material,
                    scene.materials.len()
                ),
            ));
        }
    }
    for m in &scene.materials {
        check_channels(m, scene.textures.len(), scene.volumes.len())?;
    }
    check_layers(scene)?;
    let envs = scene.environments.len();
    let uses = scene
        .materials
        .iter()
        .flat_map(Material::environments)
        .chain(out.environment);
    for e in uses {
        if e >= envs {
            return Err(Error::invalid(
                "environment",
                format!("environment {e} of {envs} is used by a material or the output"),
            ));
        }
    }
    for m in &scene.materials {
        surface::check(&m.detail, scene.textures.len(), scene.horizon_maps.len())?;
        if let Some(k) = m.reflect.and_then(|r| r.reflectivity.constant_scalar()) {
            if !(0.0..=1.0).contains(&k) {
                return Err(Error::invalid(
                    "reflectivity",
                    format!("{k}; expected 0 to 1"),
                ));
            }
        }
    }
    // The frame, and each triangle set up for drawing (with its bins).
    let triangles: u64 = scene
        .objects
        .iter()
        .map(|o| o.mesh.triangles.len() as u64)
        .sum();
    let frame = u64::from(out.width) * u64::from(out.height);
    crate::limits::check_memory(
        format_args!(
            "a {} x {} render of {triangles} triangles",
            out.width, out.height
        ),
        crate::limits::bytes_of::<Rgba>(frame).saturating_add(
            triangles.saturating_mul(std::mem::size_of::<DrawTriangle>() as u64 + 16),
        ),
    )?;
    for t in &scene.textures {
        if t.filter().filter == crate::texture::Filter::Sat {
            t.mipmap().summed_area_table()?;
        }
    }
    Ok(())
}

/// Checks a material's channels: texture indices, finite numbers, cutoff.
fn check_channels(m: &Material, textures: usize, volumes: usize) -> Result<()> {
    for (name, c) in m.channels() {
        if let Source::Volume(v) = c.source {
            let extent = v.max - v.min;
            if v.volume >= volumes || !extent.is_finite() || extent.min_element() <= 0.0 {
                return Err(Error::invalid(
                    "material",
                    format!(
                        "its {name} reads volume {} of {volumes} over [{}, {}]; expected an existing volume and a box with max > min on every axis",
                        v.volume, v.min, v.max
                    ),
                ));
            }
        }
        if let Some(t) = c.source.texture() {
            if t >= textures {
                return Err(Error::invalid(
                    "material",
                    format!("its {name} reads texture {t} of {textures}"),
                ));
            }
        }
        let t = &c.transform;
        let numbers = [t.scale.x, t.scale.y, t.offset.x, t.offset.y, t.rotation];
        let constant = match c.source {
            Source::Constant(v) => v.is_finite(),
            _ => true,
        };
        if !(constant && c.factor.is_finite() && numbers.iter().all(|v| v.is_finite())) {
            return Err(Error::invalid(
                "material",
                format!(
                    "its {name} holds a NaN or infinite number (value, factor or uv transform)"
                ),
            ));
        }
    }
    if !(0.0..=1.0).contains(&m.alpha_cutoff) {
        return Err(Error::invalid(
            "alpha_cutoff",
            format!("{}; expected 0 to 1", m.alpha_cutoff),
        ));
    }
    Ok(())
}

/// Largest A-buffer entries a tile holds (sub-pixels x layers): 64 MB.
const MAX_LAYER_ENTRIES: u64 = 1 << 22;

/// Largest `transparency_layers`.
pub const MAX_TRANSPARENCY_LAYERS: u32 = 256;

/// Checks the A-buffer's bound against the tile size at this `spp`.
fn check_layers(scene: &Scene) -> Result<()> {
    let out = &scene.output;
    let layers = out.transparency_layers;
    if !(1..=MAX_TRANSPARENCY_LAYERS).contains(&layers) {
        return Err(Error::invalid(
            "transparency_layers",
            format!("{layers}; expected 1 to {MAX_TRANSPARENCY_LAYERS}"),
        ));
    }
    let side = u64::from(TILE * out.spp);
    let entries = side * side * u64::from(layers);
    if scene.materials.iter().any(Material::is_layered) && entries > MAX_LAYER_ENTRIES {
        return Err(Error::invalid(
            "transparency_layers",
            format!(
                "{layers} layers at spp {} need {entries} A-buffer entries a {TILE} x {TILE} tile; \
                 at most {MAX_LAYER_ENTRIES} (lower transparency_layers or spp)",
                out.spp
            ),
        ));
    }
    Ok(())
}

/// What the renderer sees through pixel (column, row) = `pixels[k]` at its
/// centre: the uv of the visible surface and its exact screen derivatives
/// (as the base-colour lookup receives them at `spp` 1), or `None` where
/// no surface covers the centre.
pub fn probe(scene: &Scene, pixels: &[(u32, u32)]) -> Result<Vec<Option<TexCoord>>> {
    let mut s = scene.clone();
    s.output.spp = 1;
    check(&s)?;
    let view = s.camera.view(s.output.width, s.output.height)?;
    let triangles = setup(&s, &view)?;
    Ok(pixels
        .iter()
        .map(|&(i, j)| {
            let (i, j) = (i64::from(i), i64::from(j));
            let (x, y) = (i as f64 + 0.5, j as f64 + 0.5);
            let mut best: Option<(f64, &DrawTriangle)> = None;
            for t in &triangles {
                if !(t.scan.rows.0..=t.scan.rows.1).contains(&j) {
                    continue;
                }
                let (a, b) = t.scan.span(j);
                let q = t.planes.depth.at(x, y);
                if (a..=b).contains(&i) && best.is_none_or(|(d, _)| q > d) {
                    best = Some((q, t));
                }
            }
            best.map(|(_, t)| {
                let r = 1.0 / t.planes.q.at(x, y);
                let (u, dudx, dudy) = with_derivatives(&t.planes, 0, x, y, r);
                let (v, dvdx, dvdy) = with_derivatives(&t.planes, 1, x, y, r);
                TexCoord::new(
                    Vec2::new(u as f32, v as f32),
                    Vec2::new(dudx as f32, dvdx as f32),
                    Vec2::new(dudy as f32, dvdy as f32),
                )
            })
        })
        .collect())
}

/// Clip-space vertex of a mesh vertex: attributes u, v, position, normal
/// and tangent (zero without one).
fn clip_vertex(view: &View, v: &crate::geometry::Vertex, tangent: Option<&Vec4>) -> ClipVertex {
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

fn setup(scene: &Scene, view: &View) -> Result<Vec<DrawTriangle>> {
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
        return Err(Error::invalid(
            "scene",
            format!("{count} triangles to draw; at most {MAX_TRIANGLES}"),
        ));
    }
    Ok(per_object.into_iter().flatten().collect())
}

/// For each tile (row-major), the triangles that may cover it, in scene order.
fn bin(triangles: &[DrawTriangle], tx: u32, ty: u32, size: u32) -> Vec<Vec<u32>> {
    let mut bins = vec![Vec::new(); (tx * ty) as usize];
    let size = i64::from(size);
    for (i, t) in triangles.iter().enumerate() {
        let (c0, c1) = (
            t.scan.cols.0.max(0) / size,
            t.scan.cols.1.min(i64::from(tx) * size - 1) / size,
        );
        let (r0, r1) = (
            t.scan.rows.0.max(0) / size,
            t.scan.rows.1.min(i64::from(ty) * size - 1) / size,
        );
        for r in r0..=r1 {
            for c in c0..=c1 {
                bins[(r * i64::from(tx) + c) as usize].push(i as u32);
            }
        }
    }
    bins
}

const NONE: u32 = u32::MAX;

/// One fragment to shade.
#[derive(Clone, Copy)]
struct Fragment {
    /// Index in the tile's sub-pixel grid.
    pixel: u32,
    /// Its share of the sub-pixel (1 unless texture-supersampled).
    weight: f32,
    uv: Vec2,
    dx: Vec2,
    dy: Vec2,
    position: Vec3,
    /// World-space position derivatives along x and y (procedural textures).
    dpdx: Vec3,
    dpdy: Vec3,
    normal: Vec3,
    /// Derivatives of the unit normal along x and y (mirror reflections).
    dndx: Vec3,
    dndy: Vec3,
    /// The mesh's interpolated tangent (xyz, handedness), zero without one.
    tangent: Vec4,
    depth: f32,
    material: u32,
    object: u32,
}

/// Where a tile's pixels go: row r of the tile starts at `pixels[r * stride]`
/// (not yet written: the image's memory is not initialised beforehand).
struct Target<'p> {
    pixels: &'p mut [MaybeUninit<Rgba>],
    stride: usize,
}

impl Target<'_> {
    /// Row `r` of a tile `w` pixels wide.
    fn row(&mut self, r: usize, w: usize) -> &mut [MaybeUninit<Rgba>] {
        &mut self.pixels[r * self.stride..r * self.stride + w]
    }
}

#[allow(clippy::too_many_arguments)]
fn render_tile(
    shading: &Shading,
    view: &View,
    triangles: &[DrawTriangle],
    bin: &[u32],
    (x0, y0): (u32, u32),
    aov: Aov,
    inner: u32,
    mut target: Target,
) {
    let (scene, to_object) = (shading.scene, &shading.to_object[..]);
    let n = scene.output.spp;
    let (w, h) = (
        TILE.min(scene.output.width - x0),
        TILE.min(scene.output.height - y0),
    );
    // The tile's sub-pixel rectangle in the internal (N x) image.
    let (sx0, sy0, sw, sh) = (
        i64::from(x0 * n),
        i64::from(y0 * n),
        i64::from(w * n),
        i64::from(h * n),
    );
    let mut depth = vec![0f64; (sw * sh) as usize];
    let mut id = vec![NONE; (sw * sh) as usize];
    // Mask and blend materials go to the A-buffer (colour renders only).
    let layered: Vec<bool> = scene
        .materials
        .iter()
        .map(|m| aov == Aov::Color && m.is_layered())
        .collect();
    let mut abuf = bin
        .iter()
        .any(|&t| layered[triangles[t as usize].material as usize])
        .then(|| {
            layers::ABuffer::new(
                (sw * sh) as usize,
                scene.output.transparency_layers as usize,
            )
        });
    // Visibility: nearest opaque surface (largest 1/w) per sub-pixel.
    for &t in bin {
        let tri = &triangles[t as usize];
        let mut layers = abuf.as_mut().filter(|_| layered[tri.material as usize]);
        let rows = (tri.scan.rows.0.max(sy0), tri.scan.rows.1.min(sy0 + sh - 1));
        for (j, a, b) in tri.scan.spans(rows.0, rows.1) {
            let (a, b) = (a.max(sx0), b.min(sx0 + sw - 1));
            if a > b {
                continue;
            }
            let yc = j as f64 + 0.5;
            let start = ((j - sy0) * sw + (a - sx0)) as usize;
            let span = start..start + (b - a + 1) as usize;
            if let Some(l) = layers.as_mut() {
                for (k, i) in span.zip(a..=b) {
                    l.insert(k, tri.planes.depth.at(i as f64 + 0.5, yc), t);
                }
            } else {
                depth_span(
                    &tri.planes.depth,
                    a,
                    yc,
                    &mut depth[span.clone()],
                    &mut id[span],
                    t,
                );
            }
        }
    }
    let direct = shading.direct(aov, inner);
    // Fragment records for what the direct path does not shade.
    let general = bin
        .iter()
        .any(|&t| !direct.is_some_and(|d| d.handles(triangles[t as usize].material)));
    let environment = scene
        .output
        .environment
        .filter(|_| aov == Aov::Color)
        .map(|e| &scene.environments[e]);
    if let Some(d) = direct.filter(|_| !general && n == 1 && environment.is_none()) {
        // Everything direct at one sample a pixel: straight into the image.
        let background = opaque(scene.output.background).to_vec4();
        let rows = target.pixels.chunks_mut(target.stride);
        d.shade(
            triangles,
            &id,
            (sx0, sy0, sw as usize),
            Some(background),
            rows,
        );
        return;
    }
    // Fragments of the visible surfaces.
    // Which materials need the surface position and normal (lighting, AOV).
    let needs_geometry: Vec<bool> = scene
        .materials
        .iter()
        .map(|m| {
            aov == Aov::Normal
                || (aov == Aov::Color
                    && (m.lighting != Lighting::Unlit
                        || m.environments().next().is_some()
                        || m.detail.kind != DetailKind::None
                        || reads_position(m)))
        })
        .collect();
    let mirrors: Vec<bool> = scene
        .materials
        .iter()
        .map(|m| m.reflect.is_some())
        .collect();
    let normal_mapped: Vec<bool> = scene
        .materials
        .iter()
        .map(|m| m.detail.normal_map.is_some())
        .collect();
    let fragment = |k: usize, tri: &DrawTriangle, x: f64, y: f64, weight: f32| {
        let p = &tri.planes;
        let r = 1.0 / p.q.at(x, y);
        let (u, dudx, dudy) = with_derivatives(p, 0, x, y, r);
        let (v, dvdx, dvdy) = with_derivatives(p, 1, x, y, r);
        let attribute = |a: usize| {
            let (x, y, z) = (
                with_derivatives(p, a, x, y, r),
                with_derivatives(p, a + 1, x, y, r),
                with_derivatives(p, a + 2, x, y, r),
            );
            (
                Vec3::new(x.0 as f32, y.0 as f32, z.0 as f32),
                Vec3::new(x.1 as f32, y.1 as f32, z.1 as f32),
                Vec3::new(x.2 as f32, y.2 as f32, z.2 as f32),
            )
        };
        let mi = tri.material as usize;
        let (position, dpdx, dpdy, normal, dndx, dndy) = if mirrors[mi] {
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
        } else if needs_geometry[mi] {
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
        let has_tangents = !scene.objects[tri.object as usize].mesh.tangents.is_empty();
        let tangent = if normal_mapped[mi] && has_tangents {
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
            depth: (1.0 / depth[k]) as f32,
            material: tri.material,
            object: tri.object,
        }
    };
    let mut samples = vec![Vec4::ZERO; (sw * sh) as usize];
    if let Some(d) = direct {
        let rows = samples.chunks_mut(sw as usize);
        d.shade(triangles, &id, (sx0, sy0, sw as usize), None, rows);
    }
    let mut frags = Vec::new();
    // Fragment records only in tiles where some triangle is not direct.
    let fragment_rows = if general { 0..sh } else { 0..0 };
    for row in fragment_rows {
        let y = (sy0 + row) as f64 + 0.5;
        for col in 0..sw {
            let k = (row * sw + col) as usize;
            let t = id[k];
            if t == NONE {
                continue;
            }
            let tri = &triangles[t as usize];
            if direct.is_some_and(|d| d.handles(tri.material)) {
                continue;
            }
            let x = (sx0 + col) as f64 + 0.5;
            let f = fragment(k, tri, x, y, 1.0);
            let m = if inner > 1 {
                supersampling(scene, &f, inner)
            } else {
                1
            };
            if m == 1 {
                frags.push(f);
                continue;
            }
            // M x M stratified points inside the sub-pixel.
            let weight = 1.0 / (m * m) as f32;
            for b in 0..m {
                let yy = (sy0 + row) as f64 + (f64::from(b) + 0.5) / f64::from(m);
                for a in 0..m {
                    let xx = (sx0 + col) as f64 + (f64::from(a) + 0.5) / f64::from(m);
                    frags.push(fragment(k, tri, xx, yy, weight));
                }
            }
        }
    }
    // The A-buffer's fragments in front of the opaque surface, nearest
    // first, after the opaque ones: (sub-pixel, first, count) per sub-pixel.
    let opaque_count = frags.len();
    let mut stacks = Vec::new();
    if let Some(l) = &abuf {
        for (k, &d) in depth.iter().enumerate() {
            let front = l.in_front(k, d);
            if front.is_empty() {
                continue;
            }
            let (col, row) = (k as i64 % sw, k as i64 / sw);
            let (x, y) = ((sx0 + col) as f64 + 0.5, (sy0 + row) as f64 + 0.5);
            stacks.push((k, frags.len(), front.len()));
            for &(q, t) in front {
                let mut g = fragment(k, &triangles[t as usize], x, y, 1.0);
                g.depth = (1.0 / q) as f32;
                frags.push(g);
            }
        }
    }
    let background = match aov {
        Aov::Color => opaque(scene.output.background),
        _ => Rgba::TRANSPARENT,
    };
    // The camera ray through a sub-pixel, with its derivatives.
    let camera_ray = |k: usize| {
        let (col, row) = (k as i64 % sw, k as i64 / sw);
        let (x, y) = ((sx0 + col) as f64 + 0.5, (sy0 + row) as f64 + 0.5);
        EnvCoord {
            dir: view.ray(x, y).as_vec3(),
            dx: (view.right * (2.0 * view.tan_half * view.aspect / f64::from(view.width)))
                .as_vec3(),
            dy: (view.up * (-2.0 * view.tan_half / f64::from(view.height))).as_vec3(),
        }
    };
    let eye = view.origin.as_vec3();
    let mut colours = shade(shading, eye, &frags, aov);
    let layer_colours = colours.split_off(opaque_count);
    frags.truncate(opaque_count);
    // Cut-outs: where a fragment falls in a hole, the surface behind it.
    if has_holes(scene) {
        for (f, c) in frags.iter().zip(colours.iter_mut()) {
            if !is_hole(scene, to_object, eye, f) {
                continue;
            }
            let k = f.pixel as i64;
            let (row, col) = (k / sw, k % sw);
            let (i, j) = (sx0 + col, sy0 + row);
            let (x, y) = (i as f64 + 0.5, j as f64 + 0.5);
            let mut cut = depth[k as usize];
            *c = environment.map_or(background, |e| e.sample(camera_ray(k as usize)));
            for _ in 0..MAX_LAYERS {
                // The nearest surface behind the cut one at this sub-pixel.
                let next = bin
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
                let mut g = fragment(k as usize, t, x, y, f.weight);
                g.depth = (1.0 / q) as f32;
                if !is_hole(scene, to_object, eye, &g) {
                    *c = shade(shading, eye, std::slice::from_ref(&g), aov)[0];
                    break;
                }
                cut = q;
            }
        }
    }
    for (f, c) in frags.iter().zip(colours) {
        samples[f.pixel as usize] += c.to_vec4() * f.weight;
    }
    if n == 1 && environment.is_none() && stacks.is_empty() {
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
        .zip(&id)
        .map(|(c, &t)| if t == NONE { background } else { c.into() })
        .collect();
    if let Some(env) = environment {
        let empty: Vec<usize> = (0..id.len()).filter(|&k| id[k] == NONE).collect();
        let rays: Vec<EnvCoord> = empty.iter().map(|&k| camera_ray(k)).collect();
        let mut seen = vec![Rgba::TRANSPARENT; rays.len()];
        env.sample_many(&rays, &mut seen).expect("lengths match");
        for (k, c) in empty.into_iter().zip(seen) {
            samples[k] = Rgba::new(c.r, c.g, c.b, 1.0);
        }
    }
    for (k, first, count) in stacks {
        let stack = &layer_colours[first - opaque_count..first - opaque_count + count];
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

/// What shading needs beyond the fragments: the scene, object-to-world
/// inverses (solid textures) and, with `shadows`, the scene's BVH.
pub(crate) struct Shading<'a> {
    pub scene: &'a Scene,
    to_object: Vec<Mat4>,
    occluders: Option<SceneBvh>,
    /// The materials shaded without fragment records.
    direct: Option<direct::Direct<'a>>,
}

impl<'a> Shading<'a> {
    pub fn new(scene: &'a Scene) -> Self {
        Shading {
            scene,
            to_object: scene
                .objects
                .iter()
                .map(|o| o.transform.inverse())
                .collect(),
            occluders: scene.output.shadows.then(|| SceneBvh::of(scene)).flatten(),
            direct: direct::Direct::new(scene),
        }
    }

    /// The direct path, for colour renders without texture supersampling.
    fn direct(&self, aov: Aov, inner: u32) -> Option<&direct::Direct<'a>> {
        self.direct
            .as_ref()
            .filter(|_| aov == Aov::Color && inner == 1)
    }
}

/// `scene` with the meshes of `displace` materials displaced.
fn displace(scene: &Scene) -> Result<std::borrow::Cow<'_, Scene>> {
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

/// A ray's nearest hit on triangle `triangle` of object `object`, for
/// shading outside the rasterizer (environment maps made by ray casting).
pub(crate) struct Hit {
    pub object: usize,
    pub triangle: usize,
    /// The ray: origin, direction and the direction's derivatives along the
    /// image's x and y.
    pub origin: Vec3,
    pub ray: EnvCoord,
    /// Distance along `ray.dir` (not normalised) to the hit.
    pub t: f32,
}

/// Shades ray hits as the renderer shades fragments, seen from `eye`; the
/// texture footprints are the rays' differentials (Igehy 1999) carried onto
/// each triangle's plane.
pub(crate) fn shade_hits(shading: &Shading, eye: Vec3, hits: &[Hit]) -> Vec<Rgba> {
    let scene = shading.scene;
    let frags: Vec<Fragment> = hits
        .iter()
        .enumerate()
        .map(|(k, h)| {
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
            let lerp = |va: Vec3, vb: Vec3, vc: Vec3, w1: f32, w2: f32| {
                va + (vb - va) * w1 + (vc - va) * w2
            };
            let delta = |va: Vec3, vb: Vec3, vc: Vec3, d: Vec3| {
                (vb - va) * d.dot(g1) + (vc - va) * d.dot(g2)
            };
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
        })
        .collect();
    shade(shading, eye, &frags, Aov::Color)
}

/// Whether a channel of `m` reads the surface position (solid and
/// procedural textures).
fn reads_position(m: &Material) -> bool {
    m.channels().any(|(_, c)| {
        matches!(
            c.source,
            Source::Solid(_) | Source::Procedural(_) | Source::Volume(_)
        )
    })
}

/// Surfaces a sub-pixel looks through at most, holes after holes.
const MAX_LAYERS: usize = 8;

/// Whether any material cuts holes (a solid texture with `holes`, or
/// relief mapping, whose silhouettes are discarded fragments).
fn has_holes(scene: &Scene) -> bool {
    scene.materials.iter().any(|m| {
        matches!(m.base_color.source, Source::Solid(Solid::Bombing(b)) if b.holes)
            || relief_silhouettes(scene, m)
    })
}

/// Whether `m` is relief-mapped with a height that does not repeat on some
/// axis, so rays can leave it (silhouettes).
fn relief_silhouettes(scene: &Scene, m: &Material) -> bool {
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
fn is_hole(scene: &Scene, to_object: &[Mat4], eye: Vec3, f: &Fragment) -> bool {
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

/// The surface-detail stage at fragment `f`, in the height and normal
/// maps' uv (`d.transform`), with the moved uv carried back to the
/// surface's.
fn detail(d: &surface::Detail, scene: &Scene, f: &Fragment, eye: Vec3) -> surface::Surface {
    if d.transform.is_identity() {
        return surface::apply(d, &scene.textures, &site(f, eye));
    }
    let c = d.transform.apply(TexCoord::new(f.uv, f.dx, f.dy));
    let mut at = site(f, eye);
    (at.uv, at.dx, at.dy) = (c.uv, c.dx, c.dy);
    // A mesh's tangents follow its own uv: the frame comes from the
    // transformed derivatives instead.
    at.tangent = None;
    let mut s = surface::apply(d, &scene.textures, &at);
    s.uv = d.transform.unapply(s.uv);
    s
}

/// What the surface-detail stage reads of a fragment.
fn site(f: &Fragment, eye: Vec3) -> surface::Site {
    surface::Site {
        uv: f.uv,
        dx: f.dx,
        dy: f.dy,
        position: f.position,
        dpdx: f.dpdx,
        dpdy: f.dpdy,
        normal: facing(f.normal, eye - f.position),
        tangent: (f.tangent.truncate().length_squared() > 0.0).then_some(f.tangent),
        eye,
    }
}

/// Texture samples a side for a reference fragment: enough for about one
/// sample a texel along the footprint's major axis, at most `inner`.
fn supersampling(scene: &Scene, f: &Fragment, inner: u32) -> u32 {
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
fn base_lookup<'s>(scene: &'s Scene, f: &Fragment) -> Option<(&'s Texture2D, Vec2, Vec2, Vec2)> {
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

/// Shades fragments: texture lookups batched per texture, then lighting.
fn shade(shading: &Shading, eye: Vec3, frags: &[Fragment], aov: Aov) -> Vec<Rgba> {
    let (scene, to_object) = (shading.scene, &shading.to_object[..]);
    let material = |f: &Fragment| &scene.materials[f.material as usize];
    match aov {
        Aov::Uv => {
            return frags
                .iter()
                .map(|f| {
                    let d = base_lookup(scene, f).map_or(0.0, |(tex, dx, dy, size)| {
                        level_of_detail(dx, dy, size, tex.filter().lod).clamp(-32.0, 32.0)
                    });
                    Rgba::new(f.uv.x, f.uv.y, d, 1.0)
                })
                .collect();
        }
        Aov::Depth => {
            return frags
                .iter()
                .map(|f| Rgba::new(f.depth, f.depth, f.depth, 1.0))
                .collect()
        }
        Aov::Normal => {
            return frags
                .iter()
                .map(|f| Rgba::new(f.normal.x, f.normal.y, f.normal.z, 1.0))
                .collect()
        }
        Aov::Color => {}
    }
    // Surface detail first: it moves uv (parallax, relief) and the normal.
    let detailed: Vec<Option<surface::Surface>> = frags
        .iter()
        .map(|f| {
            let d = &material(f).detail;
            (d.kind != DetailKind::None && d.kind != DetailKind::Displace)
                .then(|| detail(d, scene, f, eye))
        })
        .collect();
    let moved: Vec<Fragment>;
    let frags = if detailed.iter().any(Option::is_some) {
        moved = frags
            .iter()
            .zip(&detailed)
            .map(|(f, d)| match d {
                Some(s) => Fragment {
                    uv: s.uv,
                    normal: s.normal,
                    ..*f
                },
                None => *f,
            })
            .collect();
        &moved[..]
    } else {
        frags
    };
    // Channels: constants directly, each raster texture in one batch.
    let any = |p: &dyn Fn(&Material) -> bool| frags.iter().any(|f| p(material(f)));
    let base = channels::eval(scene, to_object, frags, Vec4::ONE, |m| Some(&m.base_color));
    let opacity = any(&Material::is_layered).then(|| {
        let own = channels::eval_scalar(scene, to_object, frags, 0.0, |m| m.opacity.as_ref());
        frags
            .iter()
            .zip(own)
            .zip(&base)
            .map(|((f, o), b)| {
                if material(f).opacity.is_some() {
                    o
                } else {
                    b.w
                }
            })
            .collect::<Vec<f32>>()
    });
    let glossy = |m: &Material| m.lighting == Lighting::Phong || m.reflect.is_some();
    let gloss = any(&glossy).then(|| {
        channels::eval_scalar(scene, to_object, frags, 1.0, |m| {
            glossy(m).then_some(&m.gloss)
        })
    });
    let emission = any(&|m| m.emission.constant_value() != Some(Vec4::ZERO))
        .then(|| channels::eval(scene, to_object, frags, Vec4::ZERO, |m| Some(&m.emission)));
    let reflectivity = any(&|m| m.reflect.is_some()).then(|| {
        channels::eval_scalar(scene, to_object, frags, 0.0, |m| {
            m.reflect.as_ref().map(|r| &r.reflectivity)
        })
    });
    let mirrored = reflections(scene, eye, frags, gloss.as_deref());
    frags
        .iter()
        .enumerate()
        .zip(mirrored)
        .zip(&detailed)
        .map(|(((k, f), mirror), detail)| {
            let m = material(f);
            let b = base[k];
            let shadow = |dir: Vec3, distance: f32| {
                let detail = match detail {
                    Some(s) => {
                        s.shadow
                            .visibility(dir, &scene.textures, &scene.horizon_maps, &m.detail)
                    }
                    None => 1.0,
                };
                match &shading.occluders {
                    Some(b) if detail > 0.0 => {
                        let n = facing(f.normal, dir);
                        let origin = f.position + n * b.epsilon;
                        if b.occluded(origin, dir, distance - 2.0 * b.epsilon) {
                            0.0
                        } else {
                            detail
                        }
                    }
                    _ => detail,
                }
            };
            let exponent = gloss.as_ref().map_or(0.0, |g| shininess(g[k]));
            let mut c = light(m, b.truncate(), f, eye, &scene.lights, &shadow, exponent);
            if let Some(e) = m.diffuse_env {
                let n = facing(f.normal, eye - f.position);
                let diffuse = b.truncate()
                    * scene.environments[e].sh9().irradiance(n)
                    * std::f32::consts::FRAC_1_PI;
                c = if m.lighting == Lighting::Unlit {
                    diffuse
                } else {
                    c + diffuse
                };
            }
            if let Some(r) = &reflectivity {
                let r = r[k].clamp(0.0, 1.0);
                c = c * (1.0 - r) + mirror * r;
            }
            if let Some(e) = &emission {
                c += e[k].truncate();
            }
            let alpha = match (m.alpha_mode, &opacity) {
                (AlphaMode::Mask, Some(o)) => f32::from(u8::from(o[k] >= m.alpha_cutoff)),
                (AlphaMode::Blend, Some(o)) => o[k].clamp(0.0, 1.0),
                _ => 1.0,
            };
            Rgba::new(c.x, c.y, c.z, alpha)
        })
        .collect()
}

/// The normal turned towards `view` (surfaces are two-sided).
fn facing(n: Vec3, view: Vec3) -> Vec3 {
    if n.dot(view) < 0.0 {
        -n
    } else {
        n
    }
}

/// The environment along each mirror fragment's reflected view ray (zero
/// for the others), one batch per environment. The ray's derivatives are
/// the chain rule of r = d - 2 (d . n) n through those of the view
/// direction d and the unit normal n, so curved mirrors filter their
/// reflections.
///
/// A glossy material (gloss g < 1) widens the footprint to at least the
/// lobe width a = (1 - g)^2 radians on each axis, so the environment's
/// pyramid supplies the pre-filtered level.
fn reflections(scene: &Scene, eye: Vec3, frags: &[Fragment], gloss: Option<&[f32]>) -> Vec<Vec3> {
    let mut out = vec![Vec3::ZERO; frags.len()];
    for (e, env) in scene.environments.iter().enumerate() {
        let which: Vec<usize> = (0..frags.len())
            .filter(|&k| {
                scene.materials[frags[k].material as usize]
                    .reflect
                    .is_some_and(|r| r.environment == e)
            })
            .collect();
        if which.is_empty() {
            continue;
        }
        let coords: Vec<EnvCoord> = which
            .iter()
            .map(|&k| {
                let f = &frags[k];
                let to = f.position - eye;
                let len = to.length().max(1e-30);
                let d = to / len;
                let unit = |dp: Vec3| (dp - d * d.dot(dp)) / len;
                let (ddx, ddy) = (unit(f.dpdx), unit(f.dpdy));
                let flip = if f.normal.dot(d) > 0.0 { -1.0 } else { 1.0 };
                let (n, dnx, dny) = (f.normal * flip, f.dndx * flip, f.dndy * flip);
                let dn = d.dot(n);
                let reflect_d =
                    |dd: Vec3, dnn: Vec3| dd - 2.0 * ((dd.dot(n) + d.dot(dnn)) * n + dn * dnn);
                let dir = d - 2.0 * dn * n;
                let (mut dx, mut dy) = (reflect_d(ddx, dnx), reflect_d(ddy, dny));
                let width = gloss.map_or(0.0, |g| {
                    if g[k] < 1.0 {
                        crate::material::lobe_width(g[k])
                    } else {
                        0.0
                    }
                });
                if width > 0.0 {
                    (dx, dy) = widen(dir, dx, dy, width);
                }
                EnvCoord { dir, dx, dy }
            })
            .collect();
        let mut seen = vec![Rgba::TRANSPARENT; coords.len()];
        env.sample_many(&coords, &mut seen).expect("lengths match");
        for (&k, c) in which.iter().zip(seen) {
            out[k] = c.to_vec4().truncate();
        }
    }
    out
}

/// Derivatives `dx`, `dy` of direction `dir` lengthened to at least
/// `width` (a glossy lobe's spread); a zero one takes a direction
/// perpendicular to `dir`. Out of line: inlined into the reflection loop,
/// it sent LLVM's x86 shuffle combiner into minutes of work.
#[inline(never)]
fn widen(dir: Vec3, dx: Vec3, dy: Vec3, width: f32) -> (Vec3, Vec3) {
    let (t1, t2) = dir.normalize_or_zero().any_orthonormal_pair();
    let at_least = |v: Vec3, fallback: Vec3| {
        let len = v.length();
        if len >= width {
            v
        } else if len > 0.0 {
            v * (width / len)
        } else {
            fallback * width
        }
    };
    (at_least(dx, t1), at_least(dy, t2))
}

/// The lighting models of [`Material`].
fn light(
    m: &Material,
    base: Vec3,
    f: &Fragment,
    eye: Vec3,
    lights: &[Light],
    shadow: &dyn Fn(Vec3, f32) -> f32,
    shininess: f32,
) -> Vec3 {
    if m.lighting == Lighting::Unlit {
        return base;
    }
    let view = (eye - f.position).normalize_or_zero();
    let n = facing(f.normal, view);
    let mut c = Vec3::ZERO;
    for l in lights {
        let (dir, radiance, distance) = match *l {
            Light::Ambient { color } => {
                c += base * color;
                continue;
            }
            Light::Directional { direction, color } => {
                (-direction.normalize_or_zero(), color, f32::INFINITY)
            }
            Light::Point { position, color } => {
                let d = position - f.position;
                (
                    d.normalize_or_zero(),
                    color / d.length_squared().max(1e-12),
                    d.length(),
                )
            }
        };
        let ndl = n.dot(dir);
        if ndl <= 0.0 {
            continue;
        }
        let radiance = radiance * shadow(dir, distance);
        c += base * radiance * ndl;
        if m.lighting == Lighting::Phong {
            let half = (dir + view).normalize_or_zero();
            c += m.specular * radiance * n.dot(half).max(0.0).powf(shininess);
        }
    }
    c
}
