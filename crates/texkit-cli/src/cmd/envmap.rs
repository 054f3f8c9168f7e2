//! `texkit envmap`: convert, filter for diffuse light, and generate
//! environment maps.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use texkit::envmap::irradiance::{irradiance_map, sh9_error, sphere_directions, IrradianceMethod};
use texkit::envmap::Generate;
use texkit::envmap::{EnvKind, EnvironmentMap};
use texkit::render::environments::generate;
use texkit::{ColorSpace, FilterOptions, Image, Scene};

use crate::args::{library, parse_point};

/// Environment maps: sphere, cube (a 4N x 3N horizontal cross), cylinder
/// and latlong (2 : 1).
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Subcommand)]
enum Command {
    Convert(Convert),
    Irradiance(Irradiance),
    Generate(GenerateArgs),
}

/// The input map and its layout.
#[derive(clap::Args)]
struct Input {
    /// The map (.exr, .hdr, .png, ...).
    input: PathBuf,
    /// Its layout: sphere, cube, cylinder or latlong (default: from its
    /// shape: square sphere, 4:3 cube, 2:1 latlong, else cylinder).
    #[arg(long, value_parser = library::<EnvKind>)]
    from: Option<EnvKind>,
    /// Filter for reading it (cube maps: nearest, bilinear, trilinear, aniso).
    #[arg(long, default_value = "trilinear", value_parser = library::<FilterOptions>)]
    filter: FilterOptions,
}

impl Input {
    fn load(&self) -> Result<EnvironmentMap> {
        let kind = match self.from {
            Some(k) => k,
            None => {
                let img = Image::load(&self.input, ColorSpace::Srgb)?;
                let (w, h) = (img.width(), img.height());
                if w == h {
                    EnvKind::Sphere
                } else if 3 * w == 4 * h {
                    EnvKind::Cube
                } else if w == 2 * h {
                    EnvKind::LatLong
                } else {
                    EnvKind::Cylinder
                }
            }
        };
        let env = EnvironmentMap::load(&self.input, kind)?;
        Ok(env.with_filter(self.filter)?)
    }
}

/// Resample a map into another parametrization, each texel filtered over
/// its footprint.
#[derive(clap::Args)]
struct Convert {
    #[command(flatten)]
    input: Input,
    /// The layout to write.
    #[arg(long, value_parser = library::<EnvKind>)]
    to: EnvKind,
    /// Output size: a cube's face, a panorama's or cylinder's height, the
    /// sphere's side (default: from the input's height).
    #[arg(long)]
    size: Option<u32>,
    /// Where to write (.exr linear, .png sRGB).
    #[arg(long, short)]
    output: PathBuf,
}

/// The diffuse (irradiance) map: E(n) / pi, the radiance of a white
/// Lambertian surface with normal n.
#[derive(clap::Args)]
struct Irradiance {
    #[command(flatten)]
    input: Input,
    /// sh9 (Ramamoorthi & Hanrahan's nine coefficients) or exact (the
    /// cosine-weighted sum over every texel).
    #[arg(long, default_value = "sh9", value_parser = library::<IrradianceMethod>)]
    method: IrradianceMethod,
    /// The layout to write (default: the input's).
    #[arg(long, value_parser = library::<EnvKind>)]
    to: Option<EnvKind>,
    /// Output size (default 32).
    #[arg(long, default_value_t = 32)]
    size: u32,
    /// Also print how far SH9 is from the exact irradiance (2000 normals).
    #[arg(long)]
    compare: bool,
    /// Where to write (.exr linear, .png sRGB).
    #[arg(long, short)]
    output: PathBuf,
}

/// Make a map of a scene as seen from a point: a cube by six renders,
/// the others by casting viewing rays.
#[derive(clap::Args)]
struct GenerateArgs {
    /// The scene file.
    scene: PathBuf,
    /// The point the map is seen from, x,y,z.
    #[arg(long)]
    center: String,
    /// sphere, cube, cylinder or latlong.
    #[arg(long, value_parser = library::<EnvKind>)]
    kind: EnvKind,
    /// Size: a cube's face, the others' height.
    #[arg(long, default_value_t = 128)]
    size: u32,
    /// Objects to leave out, by number in the file (1 is the first), comma
    /// separated (default: the objects whose materials read an environment,
    /// the ones such a map is made for).
    #[arg(long)]
    exclude: Option<String>,
    /// Where to write (.exr linear, .png sRGB).
    #[arg(long, short)]
    output: PathBuf,
}

pub fn run(a: Args) -> Result<()> {
    match a.command {
        Command::Convert(c) => {
            let env = c.input.load()?;
            let (_, h) = env.size();
            let size = c.size.unwrap_or(match c.to {
                EnvKind::Cube => (h / 2).max(1),
                _ => h,
            });
            let out = env.convert(c.to, size)?;
            out.save(&c.output)?;
            eprintln!(
                "wrote {} ({} {} -> {} {size})",
                c.output.display(),
                env.kind(),
                c.input.input.display(),
                c.to
            );
        }
        Command::Irradiance(i) => {
            let env = i.input.load()?;
            let kind = i.to.unwrap_or(env.kind());
            let out = irradiance_map(&env, i.method, kind, i.size)?;
            out.save(&i.output)?;
            eprintln!("wrote {}", i.output.display());
            if i.compare {
                let e = sh9_error(&env, &sphere_directions(2000));
                println!(
                    "sh9 vs exact irradiance over 2000 normals: mean {:.3}%, max {:.3}% of the peak",
                    e.mean * 100.0,
                    e.max * 100.0
                );
            }
        }
        Command::Generate(g) => {
            let mut scene = Scene::load(&g.scene)?;
            texkit::render::bake_environments(&mut scene)?;
            let exclude = match &g.exclude {
                Some(list) => parse_objects(list, scene.objects.len())?,
                None => (0..scene.objects.len())
                    .filter(|&i| {
                        scene.materials[scene.objects[i].material]
                            .environments()
                            .next()
                            .is_some()
                    })
                    .collect(),
            };
            let center = parse_point(&g.center, "--center")?;
            let env = generate(
                &scene,
                Generate {
                    kind: g.kind,
                    center,
                    size: g.size,
                },
                &exclude,
            )?;
            env.save(&g.output)?;
            eprintln!("wrote {}", g.output.display());
        }
    }
    Ok(())
}

fn parse_objects(list: &str, count: usize) -> Result<Vec<usize>> {
    list.split(',')
        .map(|s| {
            let n: usize = s
                .trim()
                .parse()
                .with_context(|| format!("--exclude '{s}' is not an object number"))?;
            if n == 0 || n > count {
                bail!("--exclude {n}: the scene has objects 1 to {count}");
            }
            Ok(n - 1)
        })
        .collect()
}
