//! `texkit noise`: evaluate Perlin noise at points read from a CSV file.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Result;
use texkit::procedural::noise::{fbm_with_gradient, turbulence_with_gradient, Noise};

use crate::args::{read_input, write_output};

/// Which noise to evaluate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Kind {
    /// Perlin's 1985 gradient noise (cubic fade, 256 random unit gradients).
    Perlin1985,
    /// Perlin's 2002 improved noise (his reference permutation by default).
    Improved,
    /// Fractional Brownian motion of improved noise (lacunarity 2, gain 1/2).
    Fbm,
    /// Perlin's turbulence: the sum of |noise(2^i p)| / 2^i.
    Turbulence,
}

/// Evaluate noise at the points of a CSV file (f64).
///
/// The input has the header `x,y,z` and one point a row; the output has
/// the header `value` (with --gradient `value,dx,dy,dz`), one row per input
/// row, in order. With the default seed, `improved` (and fbm and
/// turbulence, built on it) uses Perlin's reference permutation, so
/// `improved` at (3.14, 42, 7) is 0.13691995878400012. A malformed row is
/// an error naming its line; nothing is written then.
#[derive(clap::Args)]
pub struct Args {
    /// The noise.
    #[arg(long, value_enum, default_value = "improved")]
    kind: Kind,
    /// Permutation seed (default: Perlin's reference permutation; for
    /// perlin1985, seed 0).
    #[arg(long)]
    seed: Option<u64>,
    /// Octaves of fbm and turbulence (1 to 32).
    #[arg(long, default_value_t = 6, value_parser = clap::value_parser!(u32).range(1..=32))]
    octaves: u32,
    /// Also write the analytic gradient.
    #[arg(long)]
    gradient: bool,
    /// The points (CSV; `-` reads standard input).
    #[arg(long, short)]
    input: PathBuf,
    /// Where to write the values (CSV; default: standard output).
    #[arg(long, short)]
    output: Option<PathBuf>,
}

pub fn run(a: Args) -> Result<()> {
    let text = read_input(&a.input)?;
    let points = texkit::table::read_points(&text, &a.input.display().to_string())?;
    let noise = match (a.kind, a.seed) {
        (Kind::Perlin1985, seed) => Noise::classic(seed.unwrap_or(0)),
        (_, None) => Noise::improved(),
        (_, Some(seed)) => Noise::seeded(seed),
    };
    let mut csv = String::with_capacity(points.len() * 64 + 16);
    csv.push_str(if a.gradient {
        "value,dx,dy,dz\n"
    } else {
        "value\n"
    });
    for p in points {
        let (v, g) = match a.kind {
            Kind::Perlin1985 | Kind::Improved => noise.sample_with_gradient(p),
            Kind::Fbm => fbm_with_gradient(&noise, p, a.octaves, 2.0, 0.5),
            Kind::Turbulence => turbulence_with_gradient(&noise, p, a.octaves),
        };
        if a.gradient {
            writeln!(csv, "{v},{},{},{}", g.x, g.y, g.z)
        } else {
            writeln!(csv, "{v}")
        }
        .expect("writing to a String");
    }
    write_output(a.output.as_ref(), &csv)?;
    if let Some(path) = &a.output {
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}
