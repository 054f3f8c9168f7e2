use std::path::PathBuf;

use glam::Vec2;

use super::*;
use crate::image::Image;
use crate::texture::maketx::{read_pyramid, write_tiled};
use crate::texture::tiled::{SampleFormat, TiledOptions};
use crate::texture::{
    Filter, FilterOptions, MipFilter, MipMap, TexCoord, Texture2D, Wrap2, WrapMode,
};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("texkit-cache-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// A 300 x 200 float texture (edge tiles are partial) in 32 x 32 tiles.
fn tiled_file(name: &str, seed: u32) -> PathBuf {
    let img = Image::from_fn(300, 200, |x, y| {
        let h = (x.wrapping_mul(73_856_093) ^ y.wrapping_mul(19_349_663) ^ seed) % 1000;
        Rgba::new(
            h as f32 / 999.0,
            x as f32 / 299.0,
            y as f32 / 199.0,
            ((x / 7 + y / 5) % 2) as f32,
        )
    })
    .unwrap();
    let wrap = Wrap2::default();
    let mip = MipMap::from_image(img, MipFilter::Box, wrap).unwrap();
    let path = scratch(name);
    let options = TiledOptions {
        tile: 32,
        format: SampleFormat::Float,
        ..TiledOptions::default()
    };
    write_tiled(&path, &mip, wrap, MipFilter::Box, &options).unwrap();
    path
}

fn coords(n: usize) -> Vec<TexCoord> {
    (0..n)
        .map(|i| {
            let f = i as f32 * 0.618_034;
            let d = 10f32.powf((i % 5) as f32 * 0.5 - 3.5);
            TexCoord::new(
                Vec2::new(f.fract() * 3.0 - 1.0, (f * 1.7).fract() * 1.2 - 0.1),
                Vec2::new(d, d * 0.3 * ((i % 3) as f32 - 1.0)),
                Vec2::new(-d * 0.2, d * (1.0 + (i % 5) as f32)),
            )
        })
        .collect()
}

fn budget(tile: u32) -> CacheOptions {
    CacheOptions {
        max_memory: min_budget(tile, rayon::current_num_threads()),
        ..CacheOptions::default()
    }
}

#[test]
fn every_filter_reads_the_same_through_the_cache() {
    let path = tiled_file("filters.exr", 1);
    let (mip, _) = read_pyramid(&path).unwrap();
    let memory = Texture2D::new(mip);
    // The smallest budget, so tiles are evicted and read again mid-batch.
    let ts = TextureSystem::new(budget(32)).unwrap();
    let cached = ts.open(&path).unwrap();
    assert!(cached.mipmap().is_cached());
    let cs = coords(1000);
    for filter in Filter::ALL.into_iter().filter(|&f| f != Filter::Sat) {
        for wrap in [
            WrapMode::Repeat,
            WrapMode::Clamp,
            WrapMode::Mirror,
            WrapMode::Border,
        ] {
            let options = FilterOptions::new(filter).with_max_aniso(8);
            let m = memory.clone().with_filter(options).with_wrap(wrap);
            let c = cached.clone().with_filter(options).with_wrap(wrap);
            // The in-memory texture on the same path (lanes or portable;
            // test.sh runs both): the same texels, the same operations.
            let mut want = vec![Rgba::default(); cs.len()];
            m.sampler().sample_with(|i| cs[i], &mut want);
            let mut got = vec![Rgba::default(); cs.len()];
            c.sample_many(&cs, &mut got).unwrap();
            for (i, (g, w)) in got.iter().zip(&want).enumerate() {
                let err = (g.to_vec4() - w.to_vec4()).abs().max_element();
                assert!(
                    err <= 1e-6,
                    "{filter} {wrap} lookup {i}: {g:?} against {w:?}"
                );
            }
            // Every lane form reads cached tiles (a `LaneSource`).
            assert_eq!(c.sampler().in_lanes(), m.sampler().in_lanes(), "{filter}");
        }
    }
    let s = ts.stats();
    assert!(s.evictions > 0 && s.redundant_tiles > 0, "{s}");
    assert!(s.peak_cache_bytes <= s.budget_bytes + rayon::current_num_threads() * 32 * 32 * 16);
    // sat needs level 0 whole: refused, naming the alternatives.
    let e = cached
        .with_filter(Filter::Sat)
        .sample_many(&cs[..1], &mut [Rgba::default()])
        .unwrap_err();
    assert!(e.to_string().contains("ewa"), "{e}");
}

#[test]
fn a_small_budget_gives_the_unlimited_result_and_holds() {
    let paths: Vec<PathBuf> = (0..3)
        .map(|k| tiled_file(&format!("budget{k}.exr"), k))
        .collect();
    let small = TextureSystem::new(CacheOptions {
        max_open_files: 1,
        ..budget(32)
    })
    .unwrap();
    let big = TextureSystem::default();
    let cs = coords(20_000);
    for p in &paths {
        let run = |ts: &TextureSystem| {
            let t = ts.open(p).unwrap().with_filter(Filter::Ewa);
            let mut out = vec![Rgba::default(); cs.len()];
            t.sample_many(&cs, &mut out).unwrap();
            out
        };
        assert_eq!(run(&small), run(&big));
    }
    let s = small.stats();
    let threads = rayon::current_num_threads();
    assert!(
        s.peak_cache_bytes <= s.budget_bytes + threads * 32 * 32 * 16,
        "{s}"
    );
    assert!(s.peak_open_files <= 1 + threads, "{s}");
    assert!(s.tiles_read > 0 && s.hits > 0 && s.micro_hits > 0, "{s}");
    let b = big.stats();
    assert_eq!(b.evictions, 0);
    assert_eq!(b.redundant_tiles, 0);
    assert!(b.hit_rate() > 0.9, "{b}");
}

#[test]
fn budgets_and_files_the_cache_cannot_use_are_refused() {
    let e = TextureSystem::new(CacheOptions {
        max_memory: 1000,
        ..CacheOptions::default()
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("minimum") && e.contains("MB"), "{e}");
    assert!(TextureSystem::new(CacheOptions {
        max_open_files: 0,
        ..CacheOptions::default()
    })
    .is_err());
    let ts = TextureSystem::default();
    let e = ts.open(&scratch("none.exr")).unwrap_err().to_string();
    assert!(e.contains("none.exr"), "{e}");
}

#[test]
fn corrupt_tiles_fail_or_read_as_the_border() {
    let path = tiled_file("corrupt.exr", 2);
    let mut bytes = std::fs::read(&path).unwrap();
    // Garble the chunk data after the offset tables (the headers stay valid).
    let n = bytes.len();
    for b in &mut bytes[n / 3..n - 16] {
        *b ^= 0x5A;
    }
    std::fs::write(&path, &bytes).unwrap();
    let ts = TextureSystem::default();
    let t = ts.open(&path).unwrap().with_filter(Filter::Bilinear);
    let cs = coords(500);
    let mut out = vec![Rgba::default(); cs.len()];
    let e = t.sample_many(&cs, &mut out).unwrap_err().to_string();
    assert!(e.contains("corrupt.exr") && e.contains("level"), "{e}");
    ts.set_options(CacheOptions {
        on_missing: OnMissing::Border,
        ..ts.options()
    })
    .unwrap();
    t.sample_many(&cs, &mut out).unwrap();
    assert!(ts.stats().failed_tiles > 0);
    assert!(out.contains(&Rgba::TRANSPARENT));
}

#[test]
fn a_file_changed_on_disk_is_read_again() {
    let path = scratch("changing.exr");
    let ts = TextureSystem::default();
    let mut seen = Vec::new();
    for value in [0.25f32, 0.75] {
        let img = Image::new(
            70,
            40 + (value * 8.0) as u32,
            Rgba::new(value, value, value, 1.0),
        )
        .unwrap();
        let mip = MipMap::from_image(img, MipFilter::Box, Wrap2::default()).unwrap();
        write_tiled(
            &path,
            &mip,
            Wrap2::default(),
            MipFilter::Box,
            &TiledOptions::default(),
        )
        .unwrap();
        let t = ts.open(&path).unwrap().with_filter(Filter::Nearest);
        seen.push(t.sample(TexCoord::point(0.5, 0.5)).r);
    }
    assert_eq!(seen, [0.25, 0.75]);
    assert_eq!(ts.stats().files, 1);
    ts.invalidate(&path);
    assert_eq!(ts.stats().files, 0);
}

#[test]
fn a_udim_set_filters_across_its_seams_as_one_texture() {
    // One 128 x 64 image, and the same cut into tiles 1001 and 1002: the
    // set must read exactly as the whole (box levels of power-of-two
    // halves are the halves' levels).
    let whole = Image::from_fn(128, 64, |x, y| {
        Rgba::new(
            ((x * 7 + y * 13) % 17) as f32 / 16.0,
            x as f32 / 127.0,
            y as f32 / 63.0,
            1.0,
        )
    })
    .unwrap();
    let options = TiledOptions {
        tile: 16,
        format: SampleFormat::Float,
        ..TiledOptions::default()
    };
    let border = Wrap2::both(WrapMode::Border);
    let write = |img: Image<Rgba>, name: &str| {
        let mip = MipMap::from_image(img, MipFilter::Box, border).unwrap();
        let path = scratch(name);
        write_tiled(&path, &mip, border, MipFilter::Box, &options).unwrap();
        path
    };
    let piece = |x0: u32| Image::from_fn(64, 64, |x, y| whole.get(x0 + x, y)).unwrap();
    write(piece(0), "wall.1001.exr");
    write(piece(64), "wall.1002.exr");
    let (mip, _) = read_pyramid(&write(whole.clone(), "whole.exr")).unwrap();
    let memory = Texture2D::new(mip).with_wrap(border);
    let ts = TextureSystem::default();
    let set = ts.open(&scratch("wall.<UDIM>.exr")).unwrap();
    assert_eq!(set.mipmap().size(), (128, 64));
    let cs = coords(2000);
    for filter in [
        Filter::Nearest,
        Filter::Bilinear,
        Filter::Trilinear,
        Filter::Aniso,
        Filter::Ewa,
    ] {
        let m = memory.clone().with_filter(filter);
        let c = set.clone().with_filter(filter);
        let mut want = vec![Rgba::default(); cs.len()];
        let half = Vec2::new(0.5, 1.0);
        let mut got = vec![Rgba::default(); cs.len()];
        let udim: Vec<TexCoord> = cs
            .iter()
            .map(|c| TexCoord::new(c.uv * Vec2::new(1.0, 0.5), c.dx, c.dy))
            .collect();
        // The coordinates above, in the set's uv: u in [0, 2), v in [0, 1).
        let want2: Vec<TexCoord> = udim
            .iter()
            .map(|c| TexCoord::new(c.uv * half, c.dx * half, c.dy * half))
            .collect();
        m.sampler().sample_with(|i| want2[i], &mut want);
        c.sample_many(&udim, &mut got).unwrap();
        for (i, (g, w)) in got.iter().zip(&want).enumerate() {
            let err = (g.to_vec4() - w.to_vec4()).abs().max_element();
            assert!(
                err <= 1e-6,
                "{filter} lookup {i} at {:?}: {g:?} against {w:?}",
                udim[i].uv
            );
        }
    }
    // A missing tile reads as the border colour.
    std::fs::remove_file(scratch("wall.1002.exr")).unwrap();
    write(piece(0), "wall.1003.exr");
    let gap = ts
        .open(&scratch("wall.<UDIM>.exr"))
        .unwrap()
        .with_filter(Filter::Nearest);
    assert_eq!(gap.mipmap().size(), (192, 64));
    assert_eq!(gap.sample(TexCoord::point(1.5, 0.5)), Rgba::TRANSPARENT);
    assert_eq!(gap.sample(TexCoord::point(2.25, 0.5)), whole.get(16, 32));
    let e = ts
        .open(&scratch("none.<UDIM>.exr"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("none.1001.exr"), "{e}");
}
