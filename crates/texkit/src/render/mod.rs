//! Scene -> image, by stage: [`check`] the scene, `setup` its triangles
//! (projection, clipping, fixed point), `bin` them into 32 x 32-pixel
//! tiles, and per tile (in parallel) a `visibility` pass (scanline spans,
//! depth test on 1/w), `fragments` for the visible sub-pixels, one
//! `shade` pass over them with every texture lookup of a tile made through
//! the batch API with exact derivatives, `holes`, and the resolve into
//! pixels (`tile`). The `direct` path shades unlit raster surfaces straight
//! from the visibility buffer; [`RenderPath`] chooses whether it may.
//!
//! Supersampling (`spp` = N) renders each tile at N times the resolution and
//! box-averages N x N sub-pixels into each pixel; a sub-pixel's derivatives
//! are those of the sub-pixel, so each sample is filtered for its own
//! footprint. Tiles are independent and their triangles are drawn in scene
//! order, so the image does not depend on the number of threads.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

use rayon::prelude::*;

use crate::color::Rgba;
use crate::error::{Error, Result};
use crate::image::Image;
use crate::material::Source;
use crate::names::names;
use crate::scene::Scene;

mod bin;
mod channels;
mod check;
mod direct;
pub mod environments;
mod fragments;
mod frame;
mod holes;
mod layers;
mod probe;
mod raytrace;
mod setup;
mod shade;
mod tile;
mod visibility;

pub use check::{check, MAX_TRANSPARENCY_LAYERS};
pub use environments::{bake_environments, bake_environments_for};
use frame::TILE;
pub use frame::{Aov, MAX_SPP};
pub use probe::probe;

/// Which shading path a render may take.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum RenderPath {
    /// The direct path for the materials it handles (unlit, opaque, one
    /// raster or constant colour, colour renders), the general path for
    /// the rest.
    #[default]
    Auto,
    /// The general path for everything (fragment records, the reference
    /// for the direct path).
    General,
    /// As `Auto`, and an error when the direct path handles none of the
    /// scene's materials (tests that mean to exercise it say so).
    Direct,
}

names!(RenderPath, "render path", { Auto => "auto", General => "general", Direct => "direct" });

/// How to render: what each pixel holds, the shading path, the ground
/// truth's supersampling, and a deadline.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct RenderOptions {
    /// What each pixel holds.
    pub aov: Aov,
    /// The shading path.
    pub path: RenderPath,
    /// `Some(max_samples)`: the box-filtered ground truth
    /// ([`render_reference`]), colour only.
    pub reference: Option<u32>,
    /// No tile starts after it; the render returns [`Error::TimeLimit`].
    pub deadline: Option<Instant>,
    /// `Some`: only these pixels of the frame, each exactly as the whole
    /// frame has it (a frame split into windows is the frame).
    pub window: Option<Window>,
}

/// Pixels `x0 .. x1` x `y0 .. y1` of a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Window {
    /// First column.
    pub x0: u32,
    /// First row.
    pub y0: u32,
    /// One past the last column.
    pub x1: u32,
    /// One past the last row.
    pub y1: u32,
}

impl RenderOptions {
    /// Options for `aov`, the rest default.
    #[must_use]
    pub fn new(aov: Aov) -> Self {
        RenderOptions {
            aov,
            ..RenderOptions::default()
        }
    }

    /// With shading path `path`.
    #[must_use]
    pub fn with_path(mut self, path: RenderPath) -> Self {
        self.path = path;
        self
    }

    /// The ground truth with at most `max_samples` samples a pixel side.
    #[must_use]
    pub fn with_reference(mut self, max_samples: u32) -> Self {
        self.reference = Some(max_samples);
        self
    }

    /// Gives up at `deadline`.
    #[must_use]
    pub fn with_deadline(mut self, deadline: Instant) -> Self {
        self.deadline = Some(deadline);
        self
    }

    /// Renders only `window` of the frame.
    #[must_use]
    pub fn with_window(mut self, window: Window) -> Self {
        self.window = Some(window);
        self
    }
}

/// Renders `scene`. `progress(done, total)` is called as tiles finish.
pub fn render(
    scene: &Scene,
    aov: Aov,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Image<Rgba>> {
    render_with(scene, &RenderOptions::new(aov), progress)
}

/// [`render`] that gives up at `deadline`: no tile starts after it, and
/// the render returns [`Error::TimeLimit`] (a server frees its render slot
/// this way).
pub fn render_until(
    scene: &Scene,
    aov: Aov,
    deadline: Instant,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Image<Rgba>> {
    render_with(
        scene,
        &RenderOptions::new(aov).with_deadline(deadline),
        progress,
    )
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
    render_with(
        scene,
        &RenderOptions::new(Aov::Color).with_reference(max_samples),
        progress,
    )
}

/// [`render_reference`] that gives up at `deadline`, as [`render_until`].
pub fn render_reference_until(
    scene: &Scene,
    max_samples: u32,
    deadline: Option<Instant>,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Image<Rgba>> {
    let mut o = RenderOptions::new(Aov::Color).with_reference(max_samples);
    o.deadline = deadline;
    render_with(scene, &o, progress)
}

/// Renders `scene` as `options` say; every other render function is this.
pub fn render_with(
    scene: &Scene,
    options: &RenderOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Image<Rgba>> {
    let Some(max_samples) = options.reference else {
        return frame(scene, options, 1, progress);
    };
    if !(1..=MAX_REFERENCE_SAMPLES).contains(&max_samples) {
        return Err(Error::invalid(
            "reference samples",
            format!("{max_samples}; expected 1 to {MAX_REFERENCE_SAMPLES} a pixel side"),
        ));
    }
    let mut s = scene.clone();
    // The ground truth's sample counts follow each sub-pixel's own footprint.
    s.output.derivatives = crate::raster::Derivatives::Exact;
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
    let colour = RenderOptions {
        aov: Aov::Color,
        ..*options
    };
    frame(&s, &colour, inner, progress)
}

/// Renders with up to `inner` x `inner` texture samples a sub-pixel,
/// starting no tile after the deadline.
fn frame(
    scene: &Scene,
    options: &RenderOptions,
    inner: u32,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Image<Rgba>> {
    let started = Instant::now();
    let late = AtomicBool::new(false);
    check(scene)?;
    let displaced = setup::displace(scene)?;
    let scene = displaced.as_ref();
    let out = &scene.output;
    let n = out.spp;
    let view = scene.camera.view(out.width * n, out.height * n)?;
    let triangles = setup::setup(scene, &view)?;
    let (tx, ty) = (out.width.div_ceil(TILE), out.height.div_ceil(TILE));
    let bins = bin::bin(&triangles, tx, ty, TILE * n);
    let shading = shade::Shading::new(scene);
    if options.path == RenderPath::Direct && shading.direct(options.aov, inner).is_none() {
        return Err(Error::invalid(
            "render path",
            "direct: the direct path shades none of this scene's materials (it takes unlit, opaque materials whose colour is one raster texture or a constant, in colour renders without reference supersampling); use auto or general",
        ));
    }
    let frame = tile::Frame {
        shading: &shading,
        view: &view,
        triangles: &triangles,
        aov: options.aov,
        inner,
        direct: options.path != RenderPath::General,
    };
    let window = window_of(options.window, out.width, out.height)?;
    // The tiles that cover the window, rendered into a buffer of their own
    // (`ox`, `oy` its origin in the frame), then cut to the window.
    let (tx0, ty0) = (window.x0 / TILE, window.y0 / TILE);
    let (tx1, ty1) = (window.x1.div_ceil(TILE), window.y1.div_ceil(TILE));
    let (ox, oy) = (tx0 * TILE, ty0 * TILE);
    let width = ((tx1 * TILE).min(out.width) - ox) as usize;
    let height = ((ty1 * TILE).min(out.height) - oy) as usize;
    let done = AtomicUsize::new(0);
    let total = ((tx1 - tx0) * (ty1 - ty0)) as usize;
    let count = width * height;
    let mut pixels: Vec<Rgba> = Vec::with_capacity(count);
    // Fresh pages: on huge ones the tiles' first writes fault 512 times
    // less (W1's process: 4096 faults of its 16 MB frame).
    crate::image::advise_huge_pages(pixels.spare_capacity_mut());
    // A band of tiles a work item, each tile written in place; the tiles
    // cover the buffer, every one writing each of its pixels.
    pixels.spare_capacity_mut()[..count]
        .par_chunks_mut(width * TILE as usize)
        .zip(bins.par_chunks(tx as usize).skip(ty0 as usize))
        .enumerate()
        .for_each(|(r, (band, bins))| {
            for (c, bin) in bins
                .iter()
                .enumerate()
                .take(tx1 as usize)
                .skip(tx0 as usize)
            {
                if options
                    .deadline
                    .is_some_and(|d| late.load(Ordering::Relaxed) || Instant::now() > d)
                {
                    late.store(true, Ordering::Relaxed);
                    return;
                }
                let (x0, y0) = (c as u32 * TILE, oy + r as u32 * TILE);
                let target = tile::Target {
                    pixels: &mut band[(x0 - ox) as usize..],
                    stride: width,
                };
                tile::render_tile(&frame, bin, (x0, y0), target);
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
            }
        });
    if late.load(Ordering::Relaxed) {
        // Some tiles were never written: the buffer stays empty.
        let limit = options
            .deadline
            .map_or(0.0, |d| d.saturating_duration_since(started).as_secs_f64());
        return Err(Error::TimeLimit { seconds: limit });
    }
    // SAFETY: every pixel was written above (a panic there never gets here,
    // and a render past its deadline returned above).
    unsafe { pixels.set_len(count) };
    // A tile of a cached texture that could not be read (the lookups read
    // it as the border colour) fails the frame, unless the cache's
    // `on_missing` is `border`.
    if let Some(e) = scene.textures.iter().find_map(|t| t.mipmap().take_error()) {
        return Err(e);
    }
    let all = Image::from_vec(width as u32, height as u32, pixels)?;
    if (ox, oy, width as u32, height as u32)
        == (
            window.x0,
            window.y0,
            window.x1 - window.x0,
            window.y1 - window.y0,
        )
    {
        return Ok(all);
    }
    Image::from_fn(window.x1 - window.x0, window.y1 - window.y0, |x, y| {
        all.get(window.x0 - ox + x, window.y0 - oy + y)
    })
}

/// The window to render: `window`, checked against the frame, or the frame.
fn window_of(window: Option<Window>, width: u32, height: u32) -> Result<Window> {
    let Some(w) = window else {
        return Ok(Window {
            x0: 0,
            y0: 0,
            x1: width,
            y1: height,
        });
    };
    if w.x0 >= w.x1 || w.y0 >= w.y1 || w.x1 > width || w.y1 > height {
        return Err(Error::invalid(
            "window",
            format!(
                "columns {} to {}, rows {} to {}; expected a non-empty window inside the {width} x {height} frame",
                w.x0, w.x1, w.y0, w.y1
            ),
        ));
    }
    Ok(w)
}
