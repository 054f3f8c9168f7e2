//! The entry points the fuzz targets (`fuzz/`, cargo-fuzz) and their
//! stable-Rust replay (`tests/fuzz_corpus.rs`) drive: each loader run on
//! bytes in memory, as a hostile file would reach it. An error is a
//! correct answer; a panic, an abort or a hang is a bug.
//!
//! Every entry point runs under a 512 MiB memory budget, and files a
//! scene or model names must lie inside an empty folder: inputs reach no
//! other file.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use crate::error::Result;
use crate::image::{decode_bytes, ColorSpace, Limits};

/// The fuzz targets, by name: `texkit::fuzz::run(name, bytes)`.
pub const TARGETS: [&str; 6] = ["scene", "obj", "gltf", "image", "csv", "tiled"];

fn sandbox() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let _ = crate::limits::set_memory_budget(512 << 20);
        let d = std::env::temp_dir().join(format!("texkit-fuzz-{}", std::process::id()));
        let _ = std::fs::create_dir_all(&d);
        d.canonicalize().unwrap_or(d)
    })
}

/// A scene file's text, parsed and built (procedural textures are made;
/// files must lie in the empty sandbox).
pub fn scene(bytes: &[u8]) -> Result<()> {
    let dir = sandbox();
    let text = String::from_utf8_lossy(bytes);
    crate::scene::Scene::from_toml_within(&text, dir).map(drop)
}

/// An OBJ file.
pub fn obj(bytes: &[u8]) -> Result<()> {
    crate::geometry::obj::parse_obj(bytes, &sandbox().join("input.obj")).map(drop)
}

/// A glTF or GLB file (external URIs resolve inside the sandbox only).
pub fn gltf(bytes: &[u8]) -> Result<()> {
    let dir = sandbox();
    crate::geometry::gltf::parse_gltf_bytes(bytes, &dir.join("input.gltf"), Some(dir)).map(drop)
}

/// An image file of any format texkit decodes, then its pyramid; and the
/// same bytes through `maketx`'s streaming readers.
pub fn image(bytes: &[u8]) -> Result<()> {
    let path = sandbox().join("input");
    let whole = decode_bytes(bytes, &path, ColorSpace::Srgb, &Limits::DEFAULT).and_then(|d| {
        match d {
            crate::image::Decoded::Rgba8(img) => drop(crate::texture::MipMap::from_rgba8(
                &img,
                ColorSpace::Srgb,
                crate::texture::MipFilter::Box,
                crate::texture::WrapMode::Repeat.into(),
            )),
            crate::image::Decoded::Float(img) => drop(crate::texture::MipMap::from_image(
                img,
                crate::texture::MipFilter::Box,
                crate::texture::WrapMode::Repeat.into(),
            )?),
        }
        Ok(())
    });
    whole.and(maketx_of(bytes, "png"))
}

/// `texkit maketx` of `bytes` as an input file (its streaming readers).
fn maketx_of(bytes: &[u8], ext: &str) -> Result<()> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static N: AtomicUsize = AtomicUsize::new(0);
    let n = N.fetch_add(1, Ordering::Relaxed);
    let input = sandbox().join(format!("maketx-{n}.{ext}"));
    let out = sandbox().join(format!("maketx-{n}.tx.exr"));
    std::fs::write(&input, bytes).map_err(|e| crate::error::Error::io(&input, e))?;
    let options = crate::texture::tiled::TiledOptions {
        tile: 8,
        ..Default::default()
    };
    let made = crate::texture::maketx::maketx(
        &input,
        &out,
        ColorSpace::Srgb,
        (
            crate::texture::MipFilter::Kaiser,
            crate::texture::WrapMode::Repeat.into(),
        ),
        &options,
        &mut |_| {},
    );
    let _ = std::fs::remove_file(&input);
    let _ = std::fs::remove_file(&out);
    made.map(drop)
}

/// A CSV table as `texkit sample` and `texkit noise` read it; the first
/// byte picks the lookup filter (derivatives or not).
pub fn csv(bytes: &[u8]) -> Result<()> {
    let filters = [
        crate::texture::Filter::Bilinear,
        crate::texture::Filter::Ewa,
    ];
    let filter = filters[usize::from(bytes.first().copied().unwrap_or(0) & 1)];
    let text = String::from_utf8_lossy(bytes.get(1..).unwrap_or_default());
    let lookups = crate::table::read_lookups(&text, "input.csv", filter);
    let points = crate::table::read_points(&text, "input.csv");
    lookups.and(points).map(drop)
}

/// A tiled texture file (`texkit maketx`'s format): its headers, then
/// every level, read whole and then through the tile cache (its chunk
/// index, every tile, and lookups of every filter it serves).
pub fn tiled(bytes: &[u8]) -> Result<()> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static N: AtomicUsize = AtomicUsize::new(0);
    let path = sandbox().join(format!("tiled-{}.exr", N.fetch_add(1, Ordering::Relaxed)));
    std::fs::write(&path, bytes).map_err(|e| crate::error::Error::io(&path, e))?;
    let whole = crate::texture::maketx::read_pyramid(&path).map(drop);
    let cached = cached_lookups(&path);
    let _ = std::fs::remove_file(&path);
    // Level 0 of a tiled file streams into maketx too.
    whole.and(cached).and(maketx_of(bytes, "exr"))
}

fn cached_lookups(path: &std::path::Path) -> Result<()> {
    use crate::texture::{CacheOptions, Filter, TexCoord, TextureSystem};
    let ts = TextureSystem::new(CacheOptions {
        max_memory: 16 << 20,
        ..CacheOptions::default()
    })?;
    let tex = ts.open(path)?;
    for k in 0..tex.mipmap().level_count() {
        tex.mipmap().try_level(k)?;
    }
    let coords: Vec<TexCoord> = (0..64)
        .map(|i| {
            let t = i as f32 / 8.0;
            TexCoord::new(
                glam::Vec2::new(t.fract() * 1.5 - 0.2, t / 7.0),
                glam::Vec2::new(0.01 * t, 0.0),
                glam::Vec2::new(0.0, 0.2),
            )
        })
        .collect();
    let mut out = vec![crate::color::Rgba::TRANSPARENT; coords.len()];
    for f in [
        Filter::Nearest,
        Filter::Trilinear,
        Filter::Aniso,
        Filter::Ewa,
    ] {
        tex.clone().with_filter(f).sample_many(&coords, &mut out)?;
    }
    Ok(())
}

/// Runs the target `name` (one of [`TARGETS`]) on `bytes`.
pub fn run(name: &str, bytes: &[u8]) -> Result<()> {
    match name {
        "scene" => scene(bytes),
        "obj" => obj(bytes),
        "gltf" => gltf(bytes),
        "image" => image(bytes),
        "csv" => csv(bytes),
        "tiled" => tiled(bytes),
        other => Err(crate::error::Error::UnknownValue {
            kind: "fuzz target",
            value: other.to_string(),
            expected: TARGETS.join(", "),
        }),
    }
}
