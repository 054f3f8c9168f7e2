//! `texkit sample`: look a texture up at coordinates read from a CSV file.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{bail, Result};
use texkit::glam::Vec2;
use texkit::{
    ColorSpace, Filter, FilterOptions, LodRule, MipFilter, Rgba, TexCoord, Texture2D, WrapMode,
};

use crate::args::{library, read_input, write_output};

const FULL_HEADER: [&str; 6] = ["u", "v", "dudx", "dvdx", "dudy", "dvdy"];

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
    let text = read_input(&a.input)?;
    let name = a.input.display().to_string();
    // The text, and for each row a footprint, a colour and its output line.
    let rows = text.bytes().filter(|&b| b == b'\n').count() as u64 + 1;
    texkit::limits::check_memory(
        format_args!("sampling {rows} rows of {name}"),
        (text.len() as u64).saturating_add(rows.saturating_mul(24 + 16 + 48)),
    )?;
    let coords = parse(&text, &name, a.filter)?;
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
    Ok(())
}

/// Parses the coordinate file; errors name the file and line.
fn parse(text: &str, name: &str, filter: Filter) -> Result<Vec<TexCoord>> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty());
    let Some((hline, header)) = lines.next() else {
        bail!(
            "{name}: empty file; expected the header {}",
            FULL_HEADER.join(",")
        );
    };
    let columns: Vec<&str> = header.split(',').map(str::trim).collect();
    let n = if columns == FULL_HEADER {
        6
    } else if columns == FULL_HEADER[..2] {
        if filter.uses_derivatives() {
            bail!(
                "{name}:{hline}: the {filter} filter needs derivatives; expected the header {}",
                FULL_HEADER.join(",")
            );
        }
        2
    } else {
        bail!(
            "{name}:{hline}: header '{header}'; expected {} (or u,v for nearest and bilinear)",
            FULL_HEADER.join(",")
        );
    };
    let mut coords = Vec::new();
    for (line, row) in lines {
        let fields: Vec<&str> = row.split(',').map(str::trim).collect();
        if fields.len() != n {
            bail!(
                "{name}:{line}: {} values; expected {n} ({})",
                fields.len(),
                FULL_HEADER[..n].join(",")
            );
        }
        let mut v = [0f32; 6];
        for (k, f) in fields.iter().enumerate() {
            v[k] = f.parse().map_err(|_| {
                anyhow::anyhow!(
                    "{name}:{line}: '{f}' in column {} is not a number",
                    FULL_HEADER[k]
                )
            })?;
        }
        coords.push(TexCoord::new(
            Vec2::new(v[0], v[1]),
            Vec2::new(v[2], v[3]),
            Vec2::new(v[4], v[5]),
        ));
    }
    Ok(coords)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_both_headers_and_special_values() {
        let c = parse("u,v\n0.5, 0.25\n\nnan,inf\n", "x", Filter::Bilinear).unwrap();
        assert_eq!(c.len(), 2);
        assert_eq!(c[0].uv, Vec2::new(0.5, 0.25));
        assert!(c[1].uv.x.is_nan());
        let c = parse(
            "u,v,dudx,dvdx,dudy,dvdy\r\n1,2,3,4,5,6\r\n",
            "x",
            Filter::Trilinear,
        )
        .unwrap();
        assert_eq!(c[0].dy, Vec2::new(5.0, 6.0));
    }

    #[test]
    fn errors_name_the_line() {
        let e = parse("u,v\n1,2\n1,x\n", "c.csv", Filter::Nearest).unwrap_err();
        assert_eq!(e.to_string(), "c.csv:3: 'x' in column v is not a number");
        let e = parse("u,v\n1,2,3\n", "c.csv", Filter::Nearest).unwrap_err();
        assert!(e.to_string().starts_with("c.csv:2: 3 values; expected 2"));
        let e = parse("u,v\n", "c.csv", Filter::Trilinear).unwrap_err();
        assert!(e.to_string().contains("needs derivatives"));
        assert!(parse("", "c.csv", Filter::Nearest).is_err());
        assert!(parse("x,y\n", "c.csv", Filter::Nearest).is_err());
    }
}
