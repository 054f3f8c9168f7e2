//! Tiled textures through the tile cache: `texkit bake` + `texkit maketx`
//! files in a scene, rendered under a small budget and an unlimited one.

use super::*;

/// The figures of a `--stats` line after `key` ("peak 0.938 of 1.000 MB").
fn figure(stats: &str, after: &str) -> f64 {
    let rest = &stats[stats
        .find(after)
        .unwrap_or_else(|| panic!("{after} in {stats}"))
        + after.len()..];
    rest.trim_start()
        .split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .next()
        .unwrap()
        .parse()
        .unwrap()
}

#[test]
fn eight_tiled_textures_render_the_same_under_a_one_megabyte_budget() {
    let dir = scratch("cache-scene");
    let kinds = [
        ("checker", ""),
        ("zone_plate", ""),
        ("test_card", ""),
        ("wood", ""),
        ("marble", ""),
        ("bombing", ""),
        ("wood", "--min=-3,-3,-3"),
        ("marble", "--max=3,3,3"),
    ];
    let mut scene = String::from(
        "[output]\nwidth = 256\nheight = 256\ntexture_cache_mb = 1024\n\n[camera]\nposition = [0, 4, 1]\nlook_at = [0, 0, -2]\nfov_y = 75\n\n",
    );
    for (i, (kind, extra)) in kinds.iter().enumerate() {
        let png = dir.join(format!("t{i}.png"));
        let mut args = vec!["bake", kind, "--size", "1024", "-o", s(&png)];
        if !extra.is_empty() {
            args.push(extra);
        }
        texkit_ok(&args);
        let exr = dir.join(format!("t{i}.exr"));
        texkit_ok(&["maketx", s(&png), "-o", s(&exr)]);
        let filter = ["trilinear", "aniso", "ewa", "bilinear"][i % 4];
        let (x, z) = ((i % 4) as f32 * 2.0 - 4.0, -((i / 4) as f32) * 2.0);
        scene += &format!(
            "[[textures]]\nname = \"t{i}\"\nfile = \"t{i}.exr\"\nfilter = \"{filter}\"\n\n[[materials]]\nname = \"m{i}\"\nbase_color = \"t{i}\"\nlighting = \"unlit\"\n\n[[objects]]\ntype = \"quad\"\nmaterial = \"m{i}\"\npositions = [[{x}, 0, {z}], [{x2}, 0, {z}], [{x2}, 0, {z2}], [{x}, 0, {z2}]]\nuvs = [[0, 0], [2, 0], [2, 2], [0, 2]]\n\n",
            x2 = x + 2.0,
            z2 = z - 2.0,
        );
    }
    let toml = dir.join("scene.toml");
    std::fs::write(&toml, scene).unwrap();
    let render = |mb: &str, out: &str| {
        let out = dir.join(out);
        let o = texkit_ok(&[
            "render",
            s(&toml),
            "-o",
            s(&out),
            "--texture-cache-mb",
            mb,
            "--stats",
        ]);
        (Image::load(&out, ColorSpace::Linear).unwrap(), stderr(&o))
    };
    let (small, stats) = render("1", "small.exr");
    let (big, big_stats) = render("1024", "big.exr");
    for (a, b) in small.texels().iter().zip(big.texels()) {
        assert!((a.to_vec4() - b.to_vec4()).abs().max_element() <= 1e-6);
    }
    // Every texture was seen: most of the image is not the background.
    let lit = small
        .texels()
        .iter()
        .filter(|c| c.r.max(c.g).max(c.b) > 0.0)
        .count();
    assert!(lit > 256 * 96, "{lit} pixels lit");
    // Peak at or under the budget plus one 64 x 64 f32 tile a thread.
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
    let peak = figure(&stats, "peak");
    assert!(peak <= 1.0 + threads * 0.0625, "{stats}");
    assert!(
        !stats.contains(" 0 evicted") && stats.contains(" 0 failed"),
        "{stats}"
    );
    assert!(
        big_stats.contains(" 0 redundant") && big_stats.contains(" 0 evicted"),
        "{big_stats}"
    );
    assert!(stats.contains("8 files"), "{stats}");
    // A budget below the minimum is refused, naming it.
    let o = texkit(&[
        "render",
        s(&toml),
        "-o",
        s(&dir.join("x.png")),
        "--texture-cache-mb",
        "0.01",
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("minimum"), "{}", stderr(&o));
}

#[test]
fn a_corrupt_tiled_texture_fails_the_render_or_reads_as_the_border() {
    let dir = scratch("cache-corrupt");
    let png = dir.join("t.png");
    texkit_ok(&["bake", "checker", "--size", "256", "-o", s(&png)]);
    let exr = dir.join("t.exr");
    texkit_ok(&["maketx", s(&png), "-o", s(&exr), "--compression", "none"]);
    // Garble the tiles, keeping the headers and offset tables.
    let mut bytes = std::fs::read(&exr).unwrap();
    let n = bytes.len();
    for b in &mut bytes[n / 2..] {
        *b ^= 0xA5;
    }
    std::fs::write(&exr, &bytes).unwrap();
    let toml = dir.join("scene.toml");
    std::fs::write(
        &toml,
        "[camera]\nposition = [0, 0, 2]\nlook_at = [0, 0, 0]\n\n[[textures]]\nname = \"t\"\nfile = \"t.exr\"\n\n[[materials]]\nname = \"m\"\nbase_color = \"t\"\nlighting = \"unlit\"\n\n[[objects]]\ntype = \"quad\"\nmaterial = \"m\"\npositions = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]\nuvs = [[0, 1], [1, 1], [1, 0], [0, 0]]\n",
    )
    .unwrap();
    let out = dir.join("out.png");
    let o = texkit(&["render", s(&toml), "-o", s(&out)]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("t.exr") && e.contains("level"), "{e}");
    assert!(!e.contains("panicked"), "{e}");
    assert!(!out.exists());
    let o = texkit_ok(&[
        "render",
        s(&toml),
        "-o",
        s(&out),
        "--on-missing",
        "border",
        "--stats",
    ]);
    assert!(!stderr(&o).contains(" 0 failed"), "{}", stderr(&o));
    assert!(out.exists());
}

/// A scene texture in a single-level tiled EXR (what `texkit bake` and
/// `save_image` write, not a maketx pyramid) loads into memory like any
/// untiled image: it renders, and the tile cache opens no file.
#[test]
fn a_single_level_tiled_exr_in_a_scene_loads_into_memory() {
    let dir = scratch("single-level");
    let exr = dir.join("t.exr");
    texkit_ok(&["bake", "checker", "--size", "64", "-o", s(&exr)]);
    let scene = dir.join("s.toml");
    std::fs::write(
        &scene,
        "[output]\nwidth = 32\nheight = 32\n[camera]\nposition = [0, 0, 3]\nlook_at = [0, 0, 0]\n\
         [[textures]]\nname = \"t\"\nfile = \"t.exr\"\n[[materials]]\nname = \"m\"\nbase_color = \"t\"\n\
         [[objects]]\ntype = \"quad\"\nmaterial = \"m\"\npositions = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]\n",
    )
    .unwrap();
    let o = texkit_ok(&["render", s(&scene), "-o", s(&dir.join("o.png")), "--stats"]);
    let stats = stderr(&o);
    assert!(stats.contains("0 files"), "{stats}");
}
