//! `texkit mipmap`: build a texture's pyramid and write every level and the
//! packed storage scheme of the seed's Figure 23.

use std::path::PathBuf;

use anyhow::Result;
use texkit::{ColorSpace, MipFilter, Texture2D, WrapMode};

use crate::args::library;
use crate::outputs::Outputs;

/// Build the mip pyramid of a texture (Williams 1983; seed section 4.2).
///
/// Writes DIR/level_00.png (full size) ... DIR/level_NN.png and
/// DIR/storage.png, the pyramid packed into one 2W x 2H image with the red,
/// green and blue channels of each level in separate quadrants (skipped,
/// with a line saying so, when it exceeds the image limits). Nothing is
/// moved into DIR until every file is written.
#[derive(clap::Args)]
pub struct Args {
    /// The texture (PNG, JPEG, TGA, HDR or EXR).
    texture: PathBuf,
    /// Output folder (created if missing).
    #[arg(long, short)]
    out: PathBuf,
    #[command(flatten)]
    build: Build,
}

/// How a pyramid is built from a texture file (`mipmap` and `maketx`).
#[derive(clap::Args)]
pub struct Build {
    /// Build filter: box (2 x 2 mean), kaiser or lanczos (windowed sinc).
    #[arg(long, default_value = "box", value_parser = library::<MipFilter>)]
    pub filter: MipFilter,
    /// Edge handling for the windowed filters: repeat, clamp, mirror or border.
    #[arg(long, default_value = "repeat", value_parser = library::<WrapMode>)]
    pub wrap: WrapMode,
    /// The texture holds data (heights, normals), not sRGB colour: no decoding.
    #[arg(long)]
    pub linear: bool,
}

impl Build {
    /// How the file's values are read.
    pub fn space(&self) -> ColorSpace {
        if self.linear {
            ColorSpace::Linear
        } else {
            ColorSpace::Srgb
        }
    }

    /// The texture at `path` with its pyramid built.
    pub fn load(&self, path: &std::path::Path) -> Result<Texture2D> {
        Ok(Texture2D::load(path, self.space(), self.filter, self.wrap)?)
    }
}

pub fn run(a: Args) -> Result<()> {
    let space = a.build.space();
    let tex = a.build.load(&a.texture)?;
    let mip = tex.mipmap();
    println!(
        "{}: {} levels, {} filter",
        a.texture.display(),
        mip.level_count(),
        mip.filter()
    );
    // All or nothing: see `outputs`.
    let mut out = Outputs::new(&a.out, "mipmap", is_output)?;
    for k in 0..mip.level_count() {
        let (w, h) = mip.level_size(k);
        let name = format!("level_{k:02}.png");
        mip.level(k).save_png(out.file(&name), space)?;
        println!(
            "  level {k:2}: {w:5} x {h:<5} {}",
            a.out.join(&name).display()
        );
    }
    match mip.packed_storage() {
        Ok(packed) => {
            packed.save_png(out.file("storage.png"), space)?;
            println!(
                "  storage: {} x {} {} (R, G, B quadrants per level)",
                packed.width(),
                packed.height(),
                a.out.join("storage.png").display()
            );
        }
        Err(e) => println!("  storage.png skipped: {e}"),
    }
    let written = out.commit()?;
    eprintln!("wrote {written} files to {}", a.out.display());
    let (w, h) = mip.size();
    let base = u64::from(w) * u64::from(h);
    let extra = (mip.memory_overhead() * base as f64).round() as u64;
    println!(
        "memory overhead: {extra} texels in levels 1..{} over {base} in level 0 = {:.4}% (1/3 = 33.3333% in the limit; the packed scheme is exactly 1/3)",
        mip.level_count() - 1,
        100.0 * mip.memory_overhead()
    );
    Ok(())
}

/// Whether `name` is one of the files `mipmap` writes (level_NN.png,
/// storage.png).
fn is_output(name: &str) -> bool {
    name == "storage.png"
        || name
            .strip_prefix("level_")
            .and_then(|r| r.strip_suffix(".png"))
            .is_some_and(|k| k.len() >= 2 && k.bytes().all(|b| b.is_ascii_digit()))
}
