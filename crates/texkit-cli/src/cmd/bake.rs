//! `texkit bake`: write a procedural texture as a 2D image or a 3D volume.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use texkit::glam::Vec3;
use texkit::procedural::pattern::{checker_image, test_card, zone_plate_image};
use texkit::procedural::solid::Solid;
use texkit::{ColorSpace, Image, Rgba};

use crate::args::parse_point;

/// Bake a procedural texture into an image (N or NxM) or a volume (NxMxK).
///
/// KIND is a solid texture (wood, marble, bombing), evaluated at the texel
/// centres of the box --min to --max of its space (2D: the slice halfway
/// along z), or a 2D pattern (checker, zone_plate, test_card; square
/// sizes). --param key=value sets a solid's parameter as in a scene file's
/// `base_color = { solid = ... }` table (values in TOML:
/// `--param colors=[[1,0,0],[0,1,0],[0,0,1]]`). Images are .png (sRGB) or
/// .exr (linear float); volumes are .tkv (the `TKV1` header, W, H, D as
/// u32, then RGBA f32 texels, little-endian, x fastest).
#[derive(clap::Args)]
pub struct Args {
    /// wood, marble, bombing, checker, zone_plate or test_card.
    kind: String,
    /// N (square), NxM (image) or NxMxK (volume).
    #[arg(long)]
    size: String,
    /// Where to write: .png or .exr for 2D, .tkv for 3D.
    #[arg(long, short)]
    output: PathBuf,
    /// A solid texture's parameter, key=value (repeatable).
    #[arg(long = "param")]
    params: Vec<String>,
    /// The box's low corner in the solid's space (default -4,-4,-4 for
    /// wood, so its rings show; -1,-1,-1 for the others).
    #[arg(long, allow_hyphen_values = true)]
    min: Option<String>,
    /// The box's high corner (default 4,4,4 for wood, else 1,1,1).
    #[arg(long, allow_hyphen_values = true)]
    max: Option<String>,
}

const PATTERNS: [&str; 3] = ["checker", "zone_plate", "test_card"];
const SOLIDS: [&str; 3] = ["wood", "marble", "bombing"];

pub fn run(a: Args) -> Result<()> {
    if !PATTERNS.contains(&a.kind.as_str()) && !SOLIDS.contains(&a.kind.as_str()) {
        bail!(
            "unknown texture '{}'; expected one of: {}, {}",
            a.kind,
            SOLIDS.join(", "),
            PATTERNS.join(", ")
        );
    }
    let size = parse_size(&a.size)?;
    let ext = a
        .output
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    if PATTERNS.contains(&a.kind.as_str()) {
        if !a.params.is_empty() {
            bail!("--param is for solid textures; {} takes none", a.kind);
        }
        let w = match size[..] {
            [w, h] if w == h => w,
            [w, h] => bail!("{} is square; --size {w}x{h} is not", a.kind),
            _ => bail!("{} is a 2D pattern; give --size N", a.kind),
        };
        let img = match a.kind.as_str() {
            "checker" => checker_image(w, 8, Rgba::WHITE, Rgba::BLACK)?,
            "zone_plate" => zone_plate_image(w)?,
            _ => test_card(w)?,
        };
        save_image(&img, &a, &ext)?;
        eprintln!("wrote {}", a.output.display());
        return Ok(());
    }
    let mut toml = format!("solid = \"{}\"\n", a.kind);
    for p in &a.params {
        let (k, v) = p
            .split_once('=')
            .with_context(|| format!("--param '{p}' is not key=value"))?;
        toml.push_str(&format!("{} = {}\n", k.trim(), v.trim()));
    }
    let solid = Solid::from_toml(&toml)?;
    // Wood's rings are bands of r^2 one unit wide: the box of -1..1 holds
    // two of them, -4..4 about thirty.
    let half = if a.kind == "wood" { "4" } else { "1" };
    let corner = |given: &Option<String>, sign: &str| {
        given
            .clone()
            .unwrap_or_else(|| format!("{sign}{half},{sign}{half},{sign}{half}"))
    };
    let (min, max) = (
        parse_point(&corner(&a.min, "-"), "--min")?,
        parse_point(&corner(&a.max, ""), "--max")?,
    );
    if min.cmpge(max).any() {
        bail!("--min {min} and --max {max}: expected min < max on every axis");
    }
    match size[..] {
        [w, h, d] => {
            if ext != "tkv" {
                bail!(
                    "a volume (--size {w}x{h}x{d}) is written as .tkv, not '{}'",
                    a.output.display()
                );
            }
            solid.bake_volume([w, h, d], min, max)?.write(&a.output)?;
        }
        [w, h] => {
            // The slice halfway along z, row 0 at the box's high y.
            let z = 0.5 * (min.z + max.z);
            let work = texkit::progress::Work::new("bake", u64::from(h));
            let img = Image::from_fn(w, h, |i, j| {
                if i == 0 {
                    work.add(1);
                }
                let t = Vec3::new(
                    (i as f32 + 0.5) / w as f32,
                    1.0 - (j as f32 + 0.5) / h as f32,
                    0.0,
                );
                let p = min + (max - min) * t;
                solid.eval_rgba(Vec3::new(p.x, p.y, z)).into()
            })?;
            save_image(&img, &a, &ext)?;
        }
        _ => unreachable!("parse_size gives 2 or 3 sides"),
    }
    eprintln!("wrote {}", a.output.display());
    Ok(())
}

fn save_image(img: &Image<Rgba>, a: &Args, ext: &str) -> Result<()> {
    if ext != "png" && ext != "exr" {
        bail!(
            "an image is written as .png or .exr, not '{}'",
            a.output.display()
        );
    }
    img.save(&a.output, ColorSpace::Srgb)?;
    Ok(())
}

/// N, NxM or NxMxK; N alone is N x N.
fn parse_size(s: &str) -> Result<Vec<u32>> {
    let sides: Vec<u32> = s
        .split(['x', 'X'])
        .map(|p| p.trim().parse::<u32>().ok().filter(|&n| n > 0))
        .collect::<Option<_>>()
        .with_context(|| {
            format!("--size '{s}'; expected N, NxM or NxMxK with positive whole numbers")
        })?;
    match sides.len() {
        1 => Ok(vec![sides[0], sides[0]]),
        2 | 3 => Ok(sides),
        _ => bail!("--size '{s}' has {} sides; expected 1 to 3", sides.len()),
    }
}
