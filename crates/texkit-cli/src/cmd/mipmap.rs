//! `texkit mipmap`: build a texture's pyramid and write every level and the
//! packed storage scheme of the seed's Figure 23.

use std::path::PathBuf;

use anyhow::{Context, Result};
use texkit::{ColorSpace, MipFilter, Texture2D, WrapMode};

use crate::args::library;

/// A temporary folder inside `out` (so its files move into `out` by
/// rename), removed when dropped.
struct Staging(PathBuf);

impl Staging {
    fn new(out: &std::path::Path) -> Result<Self> {
        let dir = out.join(format!(".texkit-mipmap.tmp-{}", std::process::id()));
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("cannot create the temporary folder {}", dir.display()))?;
        Ok(Staging(dir))
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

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
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create the output folder {}", a.out.display()))?;
    let mip = tex.mipmap();
    println!(
        "{}: {} levels, {} filter",
        a.texture.display(),
        mip.level_count(),
        mip.filter()
    );
    // Every file is written into a temporary folder first and moved into
    // place only once all are written, so a failed run leaves the output
    // folder's files as they were.
    let staging = Staging::new(&a.out)?;
    let mut written = Vec::new();
    for k in 0..mip.level_count() {
        let (w, h) = mip.level_size(k);
        let name = format!("level_{k:02}.png");
        mip.level(k).save_png(staging.0.join(&name), space)?;
        println!(
            "  level {k:2}: {w:5} x {h:<5} {}",
            a.out.join(&name).display()
        );
        written.push(name);
    }
    match mip.packed_storage() {
        Ok(packed) => {
            packed.save_png(staging.0.join("storage.png"), space)?;
            println!(
                "  storage: {} x {} {} (R, G, B quadrants per level)",
                packed.width(),
                packed.height(),
                a.out.join("storage.png").display()
            );
            written.push("storage.png".into());
        }
        Err(e) => println!("  storage.png skipped: {e}"),
    }
    for name in &written {
        let to = a.out.join(name);
        std::fs::rename(staging.0.join(name), &to)
            .with_context(|| format!("cannot move {} into place", to.display()))?;
    }
    remove_stale(&a.out, &written)?;
    eprintln!("wrote {} files to {}", written.len(), a.out.display());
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

/// Removes the files of an earlier run that this run did not write (a
/// storage.png now skipped, levels past this pyramid's last), saying so, so
/// that the folder describes one image. Done after the new files are in
/// place: a failed run leaves the folder as it was.
fn remove_stale(dir: &std::path::Path, written: &[String]) -> Result<()> {
    let entries =
        std::fs::read_dir(dir).with_context(|| format!("cannot list {}", dir.display()))?;
    let mut stale: Vec<String> = entries
        .filter_map(|e| e.ok())
        .filter(|e| e.file_type().is_ok_and(|t| t.is_file()))
        .filter_map(|e| e.file_name().into_string().ok())
        .filter(|n| is_output(n) && !written.contains(n))
        .collect();
    stale.sort();
    for name in stale {
        let path = dir.join(&name);
        std::fs::remove_file(&path)
            .with_context(|| format!("cannot remove the stale {}", path.display()))?;
        println!(
            "  removed {} (from an earlier run; not part of this pyramid)",
            path.display()
        );
    }
    Ok(())
}
