//! `texkit sample`: look a texture up at coordinates read from a CSV file.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Result;
use texkit::{ColorSpace, Filter, FilterOptions, LodRule, MipFilter, Rgba, Texture2D, WrapMode};

use crate::args::{library, read_input, write_output};

/// Sample a texture at the coordinates in a CSV file.
///
/// The input has the header `u,v,dudx,dvdx,dudy,dvdy` and one lookup a row
/// (uv in texture space, derivatives in uv units per pixel); for nearest
/// and bilinear the header may be just `u,v`. The output has the header
/// `r,g,b,a`: linear-light floats, one row per input row, in order. Blank
/// lines are skipped. A malformed row is an error naming its line; nothing
/// is written then.
#[derive(clap::Args)]
pub struct Args {
    /// The texture (PNG, JPEG, TGA, HDR or EXR).
    texture: PathBuf,
    /// The coordinates (CSV; `-` reads standard input).
    #[arg(long, short)]
    input: PathBuf,
    /// Where to write the colours (CSV; default: standard output).
    #[arg(long, short)]
    output: Option<PathBuf>,
    /// nearest, bilinear, trilinear, aniso, ewa, sat or convolve.
    #[arg(long, default_value = "trilinear", value_parser = library::<Filter>)]
    filter: Filter,
    /// The largest footprint axis ratio aniso and ewa follow (1 to 64).
    #[arg(long, default_value_t = 16, value_parser = clap::value_parser!(u16).range(1..=64))]
    max_aniso: u16,
    /// repeat, clamp, mirror or border (transparent black).
    #[arg(long, default_value = "repeat", value_parser = library::<WrapMode>)]
    wrap: WrapMode,
    /// Mip level rule: component (the largest derivative component, as
    /// llvmpipe), axis (OpenGL's exact rule) or diagonal (the seed's Figure 24).
    #[arg(long, default_value = "component", value_parser = library::<LodRule>)]
    lod: LodRule,
    /// The texture holds data (heights, normals), not sRGB colour: no decoding.
    #[arg(long)]
    linear: bool,
}

pub fn run(a: Args) -> Result<()> {
    // The texture first: a missing texture is the error, not the table.
    texkit::limits::check_input(&a.texture)?;
    let text = read_input(&a.input)?;
    let name = a.input.display().to_string();
    // The text, and for each row a footprint, a colour and its output line.
    let rows = text.bytes().filter(|&b| b == b'\n').count() as u64 + 1;
    texkit::limits::check_memory(
        format_args!("sampling {rows} rows of {name}"),
        (text.len() as u64).saturating_add(rows.saturating_mul(24 + 16 + 48)),
    )?;
    let coords = texkit::table::read_lookups(&text, &name, a.filter)?;
    let space = if a.linear {
        ColorSpace::Linear
    } else {
        ColorSpace::Srgb
    };
    let tex = Texture2D::load(&a.texture, space, MipFilter::Box, a.wrap)?.with_filter(
        FilterOptions::new(a.filter)
            .with_lod(a.lod)
            .with_max_aniso(a.max_aniso),
    );
    let mut out = vec![Rgba::TRANSPARENT; coords.len()];
    tex.sample_many(&coords, &mut out)?;
    let mut csv = String::with_capacity(out.len() * 40 + 8);
    csv.push_str("r,g,b,a\n");
    for c in &out {
        writeln!(csv, "{},{},{},{}", c.r, c.g, c.b, c.a).expect("writing to a String");
    }
    write_output(a.output.as_ref(), &csv)?;
    if let Some(path) = &a.output {
        eprintln!("wrote {} ({} rows)", path.display(), out.len());
    }
    Ok(())
}
