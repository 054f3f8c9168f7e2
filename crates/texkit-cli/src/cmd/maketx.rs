//! `texkit maketx`: a texture as a tiled, mip-mapped OpenEXR file, the
//! input of texture caches (OpenImageIO's `maketx` layout; see
//! `texkit::texture::tiled`).

use std::path::PathBuf;

use anyhow::Result;
use texkit::texture::maketx::maketx;
use texkit::texture::tiled::{read_tiled_info, SampleFormat, TileCompression, TiledOptions};
use texkit::Wrap2;

use super::mipmap::Build;
use crate::args::library;

/// Make a tiled, mip-mapped OpenEXR texture (every level stored in tiles).
///
/// The pyramid is built in linear light with the chosen filter, as
/// `texkit mipmap` builds it, and written to a temporary name first. PNG
/// and scan-line EXR inputs stream: only a band of the input and the
/// levels above level 0 are held in memory.
#[derive(clap::Args)]
pub struct Args {
    /// The texture (PNG, JPEG, TGA, HDR or EXR).
    input: PathBuf,
    /// The tiled file to write (.exr).
    #[arg(long, short)]
    out: PathBuf,
    /// Tile side in texels: a power of two from 8 to 4096.
    #[arg(long, default_value_t = 64)]
    tile: u32,
    /// Sample format: half or float.
    #[arg(long, default_value = "half", value_parser = library::<SampleFormat>)]
    format: SampleFormat,
    #[command(flatten)]
    build: Build,
    /// Compression: zip, piz or none.
    #[arg(long, default_value = "zip", value_parser = library::<TileCompression>)]
    compression: TileCompression,
}

pub fn run(a: Args) -> Result<()> {
    let started = std::time::Instant::now();
    let options = TiledOptions {
        tile: a.tile,
        format: a.format,
        compression: a.compression,
    };
    // The bar counts thousandths of the tiles written (shown after a second).
    let bar = crate::progress::Tiles::new("written");
    let report = maketx(
        &a.input,
        &a.out,
        a.build.space(),
        (a.build.filter, Wrap2::both(a.build.wrap)),
        &options,
        &mut |p| bar.update((p * 1000.0) as usize, 1000),
    )?;
    bar.finish();
    let info = read_tiled_info(&a.out)?;
    let (w, h) = info.levels[0];
    let bytes = std::fs::metadata(&a.out).map(|m| m.len()).unwrap_or(0);
    eprintln!(
        "wrote {}: {w} x {h}, {} levels, {} x {} tiles of {}, {} {}, {:.1} MiB in {:.2} s ({})",
        a.out.display(),
        info.levels.len(),
        info.tiles(0).0,
        info.tiles(0).1,
        info.tile,
        a.format,
        a.compression,
        bytes as f64 / (1 << 20) as f64,
        started.elapsed().as_secs_f64(),
        if report.streamed {
            "streamed"
        } else {
            "decoded whole"
        }
    );
    Ok(())
}
