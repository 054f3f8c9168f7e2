//! `texkit normalmap`: a tangent-space normal map from a height map.

use std::path::PathBuf;

use anyhow::{bail, Result};
use texkit::surface::normal_map::from_height;
use texkit::{ColorSpace, Image, Wrap2, WrapMode};

use crate::args::library;

/// Make a tangent-space normal map (green up the image, as glTF and OpenGL
/// expect) from a height map's R channel: the bump normal of z = k h(u, v),
/// k = --scale in uv units (the depth of h = 0 below h = 1, as a fraction
/// of the texture's width), central differences. The height map is read
/// as data (no sRGB decode); the output is a linear PNG or EXR.
#[derive(clap::Args)]
pub struct Args {
    /// The height map.
    height: PathBuf,
    /// Where to write (.png or .exr).
    #[arg(long, short)]
    output: PathBuf,
    /// Depth of h = 0 below h = 1, in uv units.
    #[arg(long, default_value_t = 0.05)]
    scale: f32,
    /// How the differences reach past the edges: repeat, clamp, mirror or
    /// border (as clamp).
    #[arg(long, default_value = "repeat", value_parser = library::<WrapMode>)]
    wrap: WrapMode,
}

pub fn run(a: Args) -> Result<()> {
    if !(a.scale.is_finite() && a.scale >= 0.0) {
        bail!("--scale {} must be a finite number >= 0", a.scale);
    }
    let height = Image::load(&a.height, ColorSpace::Linear)?;
    let normals = from_height(&height, a.scale, Wrap2::both(a.wrap))?;
    normals.save(&a.output, ColorSpace::Linear)?;
    eprintln!(
        "wrote {} ({} x {} normal map)",
        a.output.display(),
        normals.width(),
        normals.height()
    );
    Ok(())
}
