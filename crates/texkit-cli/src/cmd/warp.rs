//! `texkit warp`: warp an image by a 3 x 3 matrix (seed section 2.1).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;
use texkit::raster::warp;
use texkit::{ColorSpace, FilterOptions, Image, MipFilter, Texture2D, WrapMode};

use crate::args::library;

/// Warp an image by a projective matrix mapping source pixel coordinates
/// (x right, y down, texel centres at half-integers) to output ones.
///
/// Methods: `inverse` maps each output pixel back and filters the source
/// there; `forward` (texture scanning) sends each texel to its output
/// position and reports the holes and multiply-written pixels it leaves;
/// `two-pass` is Catmull-Smith's separable warp with 1-D area filtering.
#[derive(clap::Args)]
pub struct Args {
    /// The source image.
    image: PathBuf,
    /// The output image (.png or .exr).
    #[arg(long, short)]
    output: PathBuf,
    /// The matrix, rows separated by ';': "a b c; d e f; g h i".
    #[arg(long, allow_hyphen_values = true)]
    matrix: String,
    /// inverse, forward or two-pass.
    #[arg(long, default_value = "inverse", value_parser = ["inverse", "forward", "two-pass"])]
    method: String,
    /// Filter for the inverse method: nearest, bilinear or trilinear.
    #[arg(long, default_value = "trilinear", value_parser = library::<FilterOptions>)]
    filter: FilterOptions,
    /// Output size as WxH (default: the source size).
    #[arg(long)]
    size: Option<String>,
    /// The image holds data, not sRGB colour.
    #[arg(long)]
    linear: bool,
}

fn parse_size(s: &str) -> Result<(u32, u32)> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| anyhow::anyhow!("size '{s}'; expected WxH, e.g. 640x480"))?;
    Ok((w.trim().parse()?, h.trim().parse()?))
}

pub fn run(a: Args) -> Result<()> {
    let m = warp::parse_matrix(&a.matrix)?;
    let space = if a.linear {
        ColorSpace::Linear
    } else {
        ColorSpace::Srgb
    };
    let src = Image::load(&a.image, space)?;
    let (w, h) = match &a.size {
        Some(s) => parse_size(s)?,
        None => (src.width(), src.height()),
    };
    let start = Instant::now();
    let out = match a.method.as_str() {
        "inverse" => {
            let tex = Texture2D::new(texkit::MipMap::from_image(
                src,
                MipFilter::Box,
                WrapMode::Clamp.into(),
            )?);
            warp::inverse(&warp::border_texture(tex).with_filter(a.filter), m, w, h)?
        }
        "forward" => {
            let (img, stats) = warp::forward(&src, m, w, h)?;
            println!(
                "texture scanning: {} pixels written, {} written more than once, {} holes",
                stats.written, stats.multiply_written, stats.holes
            );
            img
        }
        _ => warp::two_pass(&src, m, w, h)?,
    };
    let ms = start.elapsed().as_secs_f64() * 1e3;
    out.save(&a.output, space)?;
    eprintln!(
        "wrote {} (warped to {w} x {h} ({}) in {ms:.1} ms)",
        a.output.display(),
        a.method
    );
    Ok(())
}
