//! `texkit render`: render a scene file to an image.

use std::path::PathBuf;

use anyhow::{bail, Result};
use texkit::texture::OnMissing;
use texkit::{Aov, ColorSpace, Derivatives, FilterOptions, Interp, Scene};

use crate::args::library;
use crate::progress::Tiles;

/// Render a scene file (TOML) with the scanline renderer.
///
/// PNG output is 8-bit sRGB; EXR is 32-bit float linear. The uv, depth and
/// normal AOVs hold values outside [0, 1] and need an .exr file.
#[derive(clap::Args)]
pub struct Args {
    /// The scene file.
    scene: PathBuf,
    /// The image to write (.png or .exr).
    #[arg(long, short)]
    output: PathBuf,
    /// Attribute interpolation: perspective (default) or affine.
    #[arg(long, value_parser = library::<Interp>)]
    interp: Option<Interp>,
    /// Screen derivatives for texture lookups: exact (each pixel's own) or
    /// quad (one pair a 2 x 2 quad, as GPUs take them) (default: the
    /// scene's, else exact).
    #[arg(long, value_parser = library::<Derivatives>)]
    derivatives: Option<Derivatives>,
    /// Filter for every texture: nearest, bilinear, trilinear, aniso, ewa, sat
    /// or convolve, with options as `ewa,max_aniso=8` (default: the scene's).
    #[arg(long, value_parser = library::<FilterOptions>)]
    filter: Option<FilterOptions>,
    /// N x N stratified samples a pixel (default: the scene's, else 1).
    #[arg(long)]
    spp: Option<u32>,
    /// What to write: color, uv (u, v, mip level D, hit), depth or normal.
    #[arg(long, default_value = "color", value_parser = library::<Aov>)]
    aov: Aov,
    /// The tile cache's budget for tiled textures, in MB (default: the
    /// scene's `texture_cache_mb`, else 1024).
    #[arg(long, value_name = "MB")]
    texture_cache_mb: Option<f64>,
    /// An unreadable tile of a tiled texture: error (default: the scene's)
    /// fails the render, border reads the border colour.
    #[arg(long, value_parser = library::<OnMissing>)]
    on_missing: Option<OnMissing>,
    /// Print the tile cache's statistics after the render.
    #[arg(long)]
    stats: bool,
    /// Render N times in this process and report the fastest (the later
    /// frames find the tile cache and the page cache warm).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1000))]
    repeat: u32,
}

pub fn run(a: Args) -> Result<()> {
    let exr = a
        .output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"));
    if a.aov != Aov::Color && !exr {
        bail!(
            "the {} AOV holds values outside [0, 1]; write it to a .exr file",
            a.aov
        );
    }
    let mut scene = Scene::load(&a.scene)?;
    for name in texkit::render::bake_environments_for(&mut scene, a.aov)? {
        eprintln!(
            "note: environment '{name}' is not made: no object's material, the background or the {} AOV reads it",
            a.aov
        );
    }
    if let Some(i) = a.interp {
        scene.output.interp = i;
    }
    if let Some(d) = a.derivatives {
        scene.output.derivatives = d;
    }
    if let Some(n) = a.spp {
        scene.output.spp = n;
    }
    if let Some(f) = a.filter {
        for t in &mut scene.textures {
            *t = t.clone().with_filter(f);
        }
    }
    let mut cache = scene.texture_cache.options();
    if let Some(mb) = a.texture_cache_mb {
        if !(mb.is_finite() && mb > 0.0 && mb <= 1e9) {
            bail!("--texture-cache-mb {mb}: expected a positive number of megabytes");
        }
        cache.max_memory = (mb * f64::from(1 << 20)) as usize;
    }
    if let Some(m) = a.on_missing {
        cache.on_missing = m;
    }
    scene.texture_cache.set_options(cache)?;
    let mut best = f64::INFINITY;
    let mut image = None;
    for _ in 0..a.repeat {
        let tiles = Tiles::new("tiles");
        image = Some(texkit::render(&scene, a.aov, &|done, total| {
            tiles.update(done, total)
        })?);
        best = best.min(tiles.finish());
    }
    let (image, elapsed) = (image.expect("at least one frame"), best);
    image.save(&a.output, ColorSpace::Srgb)?;
    let o = &scene.output;
    eprintln!(
        "wrote {} (rendered {} x {} ({} x {} samples a pixel, {}, {} derivatives) in {:.1} ms{}: {:.1} Mpixel/s)",
        a.output.display(),
        o.width,
        o.height,
        o.spp,
        o.spp,
        o.interp,
        o.derivatives,
        elapsed * 1e3,
        if a.repeat > 1 {
            format!(" (fastest of {})", a.repeat)
        } else {
            String::new()
        },
        f64::from(o.width) * f64::from(o.height) / elapsed / 1e6
    );
    if a.stats {
        eprintln!("{}", scene.texture_cache.stats());
    }
    Ok(())
}
