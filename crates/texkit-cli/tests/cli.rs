//! Runs the `texkit` binary as a user would.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use texkit::{ColorSpace, Image, Rgba};

mod common;

use common::{s, scratch, texkit};

/// Runs texkit and fails the test, with its stderr, unless it succeeds.
fn texkit_ok(args: &[&str]) -> Output {
    let o = texkit(args);
    assert!(
        o.status.success(),
        "texkit {}: {}",
        args.join(" "),
        stderr(&o)
    );
    o
}

/// Runs texkit and fails the test unless it fails with `text` in its stderr.
fn texkit_fails_with(args: &[&str], text: &str) {
    let o = texkit(args);
    assert!(!o.status.success(), "texkit {} should fail", args.join(" "));
    assert!(
        stderr(&o).contains(text),
        "expected '{text}' in: {}",
        stderr(&o)
    );
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A 2 x 1 PNG: sRGB black and sRGB code 188 (linear 0.5029).
fn two_texel_png(dir: &Path) -> PathBuf {
    let path = dir.join("t.png");
    let img = Image::from_vec(
        2,
        1,
        vec![
            Rgba::BLACK,
            Rgba::new(texkit::color::SRGB8_TO_LINEAR[188], 0.0, 1.0, 1.0),
        ],
    )
    .unwrap();
    img.save_png(&path, ColorSpace::Srgb).unwrap();
    path
}

#[test]
fn mipmap_writes_eleven_levels_of_a_1024_texture() {
    let dir = scratch("mipmap");
    let tex = dir.join("big.png");
    Image::from_fn(1024, 1024, |x, y| {
        let v = ((x / 8 + y / 8) % 2) as f32;
        Rgba::new(v, 1.0 - v, 0.5, 1.0)
    })
    .unwrap()
    .save_png(&tex, ColorSpace::Srgb)
    .unwrap();
    let out = dir.join("levels");
    let o = texkit_ok(&["mipmap", s(&tex), "--out", s(&out)]);
    for k in 0..11u32 {
        let level = Image::load(out.join(format!("level_{k:02}.png")), ColorSpace::Srgb).unwrap();
        assert_eq!(
            (level.width(), level.height()),
            (1024 >> k, 1024 >> k),
            "level {k}"
        );
    }
    assert!(!out.join("level_11.png").exists());
    let packed = Image::load(out.join("storage.png"), ColorSpace::Srgb).unwrap();
    assert_eq!((packed.width(), packed.height()), (2048, 2048));
    // Level 3 averages 8 x 8 checker squares: one texel per square, so its
    // texels are still pure; level 4 mixes them to 0.5 in linear light.
    let l4 = Image::load(out.join("level_04.png"), ColorSpace::Srgb).unwrap();
    assert!((l4.get(5, 5).r - 0.5).abs() < 3e-3);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("33.33"), "{stdout}");
}

#[test]
fn mipmap_with_windowed_filters_and_bad_names() {
    let dir = scratch("mipfilter");
    let tex = two_texel_png(&dir);
    for f in ["kaiser", "lanczos"] {
        texkit_ok(&["mipmap", s(&tex), "--out", s(&dir.join(f)), "--filter", f]);
        assert!(dir.join(f).join("level_01.png").exists());
    }
    texkit_fails_with(
        &["mipmap", s(&tex), "--out", s(&dir), "--filter", "gauss"],
        "expected one of: box, kaiser, lanczos",
    );
}

#[test]
fn sample_gives_linear_light_values() {
    let dir = scratch("sample");
    let tex = two_texel_png(&dir);
    let coords = dir.join("c.csv");
    std::fs::write(&coords, "u,v\n0.25,0.5\n0.75,0.5\n0.5,0.5\nnan,0.5\n").unwrap();
    let o = texkit_ok(&[
        "sample",
        s(&tex),
        "--input",
        s(&coords),
        "--filter",
        "bilinear",
        "--wrap",
        "clamp",
    ]);
    let text = String::from_utf8(o.stdout).unwrap();
    let rows: Vec<Vec<f32>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(text.lines().next(), Some("r,g,b,a"));
    let lin = texkit::color::SRGB8_TO_LINEAR[188];
    assert!(rows[0][0].abs() < 1e-6);
    assert!((rows[1][0] - lin).abs() < 2e-5);
    // Halfway between the texels: the mean in linear light.
    assert!((rows[2][0] - lin / 2.0).abs() < 2e-5);
    assert!((rows[2][2] - 0.5).abs() < 2e-5);
    // NaN gives the border colour, transparent black.
    assert_eq!(rows[3], [0.0, 0.0, 0.0, 0.0]);
    // --linear reads the codes as they are: 188 / 255.
    let out = dir.join("out.csv");
    texkit_ok(&[
        "sample",
        s(&tex),
        "-i",
        s(&coords),
        "-o",
        s(&out),
        "--filter",
        "nearest",
        "--linear",
    ]);
    let text = std::fs::read_to_string(&out).unwrap();
    let r: f32 = text
        .lines()
        .nth(2)
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((r - 188.0 / 255.0).abs() < 2e-5);
}

#[test]
fn sample_trilinear_reads_derivatives() {
    let dir = scratch("trilinear");
    let tex = two_texel_png(&dir);
    let coords = dir.join("c.csv");
    // A footprint of two texels: level 1, the 1 x 1 mean.
    std::fs::write(&coords, "u,v,dudx,dvdx,dudy,dvdy\n0.25,0.5,1,0,0,1\n").unwrap();
    let o = texkit_ok(&["sample", s(&tex), "-i", s(&coords)]);
    let text = String::from_utf8(o.stdout).unwrap();
    let r: f32 = text
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((r - texkit::color::SRGB8_TO_LINEAR[188] / 2.0).abs() < 2e-5);
}

#[test]
fn sample_rejects_a_malformed_row_and_writes_nothing() {
    let dir = scratch("malformed");
    let tex = two_texel_png(&dir);
    let coords = dir.join("c.csv");
    std::fs::write(
        &coords,
        "u,v,dudx,dvdx,dudy,dvdy\n0.1,0.2,0,0,0,0\n0.1,zero,0,0,0,0\n",
    )
    .unwrap();
    let out = dir.join("out.csv");
    let o = texkit(&["sample", s(&tex), "-i", s(&coords), "-o", s(&out)]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("c.csv:3:") && e.contains("column v"), "{e}");
    assert!(!out.exists());
    // An existing output is left as it was.
    std::fs::write(&out, "keep").unwrap();
    let o = texkit(&["sample", s(&tex), "-i", s(&coords), "-o", s(&out)]);
    assert!(!o.status.success());
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "keep");
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn bad_inputs_give_clear_errors() {
    let dir = scratch("bad");
    let coords = dir.join("c.csv");
    std::fs::write(&coords, "u,v\n0,0\n").unwrap();
    let missing = dir.join("missing.png");
    texkit_fails_with(
        &[
            "sample",
            s(&missing),
            "-i",
            s(&coords),
            "--filter",
            "nearest",
        ],
        "missing.png",
    );
    let corrupt = dir.join("corrupt.png");
    std::fs::write(&corrupt, b"\x89PNG\r\n\x1a\n\0\0").unwrap();
    texkit_fails_with(&["mipmap", s(&corrupt), "--out", s(&dir)], "cannot decode");
    let o = texkit(&["sample", s(&corrupt), "-i", s(&coords), "--wrap", "tile"]);
    assert!(
        stderr(&o).contains("expected one of: repeat, clamp, mirror, border"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn every_subcommand_has_help() {
    for sub in [
        "bake",
        "compare",
        "envmap",
        "gallery",
        "mipmap",
        "noise",
        "normalmap",
        "render",
        "sample",
        "warp",
    ] {
        let o = texkit(&[sub, "--help"]);
        assert!(o.status.success());
        assert!(String::from_utf8_lossy(&o.stdout).contains("Usage"));
    }
}

#[test]
fn gallery_writes_figures_and_index() {
    let dir = scratch("gallery");
    texkit_ok(&["gallery", "--out", s(&dir)]);
    let index = std::fs::read_to_string(dir.join("index.html")).unwrap();
    for name in [
        "fig22_mip_pyramid.png",
        "fig23_mip_storage.png",
        "fig25_upsampling.png",
        "fig09_environment_reflection.png",
        "fig10_environment_generation.png",
    ] {
        assert!(dir.join(name).exists(), "{name}");
        assert!(index.contains(name));
    }
    let o = texkit(&["gallery", "--out", s(&dir), "--only", "fig99"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("fig22_mip_pyramid.png"));
}

const SMALL_SCENE: &str = r#"
[output]
width = 48
height = 32
[camera]
position = [0, 0, 3]
look_at = [0, 0, 0]
[[textures]]
name = "c"
pattern = "checker"
size = 64
[[materials]]
name = "m"
base_color = "c"
[[objects]]
type = "quad"
material = "m"
positions = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]
"#;

#[test]
fn render_writes_png_and_exr_aovs() {
    let dir = scratch("render");
    let scene = dir.join("s.toml");
    std::fs::write(&scene, SMALL_SCENE).unwrap();
    let png = dir.join("out.png");
    let o = texkit_ok(&[
        "render",
        s(&scene),
        "-o",
        s(&png),
        "--spp",
        "2",
        "--filter",
        "nearest",
    ]);
    assert!(stderr(&o).contains("Mpixel/s"));
    let img = Image::load(&png, ColorSpace::Srgb).unwrap();
    assert_eq!((img.width(), img.height()), (48, 32));
    let exr = dir.join("uv.exr");
    texkit_ok(&[
        "render",
        s(&scene),
        "-o",
        s(&exr),
        "--aov",
        "uv",
        "--interp",
        "affine",
    ]);
    let uv = Image::load(&exr, ColorSpace::Linear).unwrap();
    // The centre pixel sees the middle of the quad: uv (0.5, 0.5), hit.
    let c = uv.get(24, 16);
    assert!(
        (c.r - 0.5).abs() < 0.05 && (c.g - 0.5).abs() < 0.05 && c.a == 1.0,
        "{c:?}"
    );
    assert_eq!(uv.get(0, 0).a, 0.0);
    texkit_fails_with(
        &["render", s(&scene), "-o", s(&png), "--aov", "depth"],
        ".exr",
    );
}

#[test]
fn render_errors_leave_the_output_alone() {
    let dir = scratch("render_bad");
    let out = dir.join("out.png");
    std::fs::write(&out, "keep").unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        SMALL_SCENE.replace("width = 48", "width = 48\nwidht = 3"),
    )
    .unwrap();
    texkit_fails_with(&["render", s(&bad), "-o", s(&out)], "widht");
    let missing = dir.join("missing.toml");
    let o = texkit(&["render", s(&missing), "-o", s(&out)]);
    assert!(stderr(&o).contains("missing.toml"), "{}", stderr(&o));
    let tex = dir.join("t.toml");
    std::fs::write(
        &tex,
        SMALL_SCENE.replace("pattern = \"checker\"", "file = \"nope.png\""),
    )
    .unwrap();
    let o = texkit(&["render", s(&tex), "-o", s(&out)]);
    assert!(stderr(&o).contains("nope.png"), "{}", stderr(&o));
    let o = texkit(&["render", s(&bad), "-o", s(&out), "--spp", "0"]);
    assert!(!o.status.success());
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "keep");
    // An output folder that does not exist: the error names the file asked
    // for (not the temporary one) and says the reason once.
    let good = dir.join("good.toml");
    std::fs::write(&good, SMALL_SCENE).unwrap();
    let nowhere = dir.join("no_such_folder").join("out.png");
    let o = texkit(&["render", s(&good), "-o", s(&nowhere)]);
    let e = stderr(&o);
    assert!(!o.status.success());
    assert!(e.contains(s(&nowhere)) && !e.contains(".tmp-"), "{e}");
    assert_eq!(e.matches("os error").count(), 1, "{e}");
}

#[test]
fn warp_runs_every_method_and_reports_texture_scanning() {
    let dir = scratch("warp");
    let src = dir.join("src.png");
    Image::from_fn(16, 16, |x, y| {
        Rgba::new(((x + y) % 2) as f32, 0.5, 0.0, 1.0)
    })
    .unwrap()
    .save_png(&src, ColorSpace::Srgb)
    .unwrap();
    for method in ["inverse", "forward", "two-pass"] {
        let out = dir.join(format!("{method}.png"));
        let o = texkit(&[
            "warp",
            s(&src),
            "-o",
            s(&out),
            "--matrix",
            "2 0 0; 0 2 0; 0 0 1",
            "--method",
            method,
            "--size",
            "32x32",
        ]);
        assert!(o.status.success(), "{method}: {}", stderr(&o));
        let img = Image::load(&out, ColorSpace::Srgb).unwrap();
        assert_eq!((img.width(), img.height()), (32, 32));
        if method == "forward" {
            let text = String::from_utf8_lossy(&o.stdout);
            assert!(
                text.contains("holes") && !text.contains(" 0 holes"),
                "{text}"
            );
        }
    }
    let o = texkit(&[
        "warp",
        s(&src),
        "-o",
        s(&dir.join("x.png")),
        "--matrix",
        "1 0 0; 0 1 0",
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("three rows"), "{}", stderr(&o));
    let o = texkit(&[
        "warp",
        s(&src),
        "-o",
        s(&dir.join("x.png")),
        "--matrix",
        "0 0 0; 0 0 0; 0 0 1",
    ]);
    assert!(stderr(&o).contains("singular"), "{}", stderr(&o));
}

/// The plane to the horizon of W1, small: 64 x 48 with a 16-square checker.
const TINY_W1: &str = r#"
[output]
width = 64
height = 48
[camera]
position = [0, 1, 0]
look_at = [0, 0.7920884, -0.9781476]
up = [0, 1, 0]
fov_y = 60
[[textures]]
name = "c"
pattern = "checker"
size = 64
squares = 16
[[materials]]
name = "m"
base_color = "c"
[[objects]]
type = "quad"
material = "m"
positions = [[-400, 0, -1], [400, 0, -1], [400, 0, -400], [-400, 0, -400]]
uvs = [[-100, 0.25], [100, 0.25], [100, 100], [-100, 100]]
"#;

/// The `rmse` of each filter in `compare --json` output, in order.
fn rmse_by_filter(json: &str) -> Vec<(String, f64)> {
    json.lines()
        .filter(|l| l.contains("\"filter\""))
        .map(|l| {
            let after = |k: &str| &l[l.find(&format!("\"{k}\": ")).unwrap() + k.len() + 4..];
            let name = after("filter").trim_start_matches('"');
            let rmse = after("rmse");
            (
                name[..name.find('"').unwrap()].to_owned(),
                rmse[..rmse.find(',').unwrap()].parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn compare_ranks_nearest_worst_and_ewa_best() {
    let dir = scratch("compare");
    let scene = dir.join("plane.toml");
    std::fs::write(&scene, TINY_W1).unwrap();
    let out = dir.join("out");
    let o = texkit_ok(&[
        "compare",
        s(&scene),
        "--filters",
        "nearest,bilinear,trilinear,aniso,max_aniso=8,ewa,sat",
        "--reference-spp",
        "8",
        "--json",
        "--out",
        s(&out),
    ]);
    let rows = rmse_by_filter(&String::from_utf8_lossy(&o.stdout));
    let names: Vec<&str> = rows.iter().map(|r| r.0.as_str()).collect();
    assert_eq!(
        names,
        [
            "nearest",
            "bilinear",
            "trilinear",
            "aniso,max_aniso=8",
            "ewa",
            "sat"
        ]
    );
    let worst = rows.iter().max_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
    let best = rows.iter().min_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
    assert_eq!(
        (worst.0.as_str(), best.0.as_str()),
        ("nearest", "ewa"),
        "{rows:?}"
    );
    for f in [
        "compare.html",
        "reference.exr",
        "reference.png",
        "ewa.png",
        "ewa_error.png",
        "aniso_max_aniso-8.png",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    // The written reference, given back, gives the same table.
    let again = texkit_ok(&[
        "compare",
        s(&scene),
        "--filters",
        "nearest,ewa",
        "--reference",
        s(&out.join("reference.exr")),
        "--json",
    ]);
    let again = rmse_by_filter(&String::from_utf8_lossy(&again.stdout));
    assert!((again[0].1 - rows[0].1).abs() < 1e-6 && (again[1].1 - rows[4].1).abs() < 1e-6);
    // Bad input names the problem.
    texkit_fails_with(
        &["compare", s(&scene), "--filters", "ewa,blur"],
        "unknown filter 'blur'",
    );
    texkit_fails_with(
        &["compare", s(&scene), "--filters", "aniso,max_aniso=99"],
        "1 to 64",
    );
    texkit_fails_with(
        &["compare", s(&scene), "--reference-spp", "0"],
        "--reference-spp 0",
    );
    let small = dir.join("small.png");
    Image::from_vec(2, 2, vec![Rgba::BLACK; 4])
        .unwrap()
        .save(&small, ColorSpace::Srgb)
        .unwrap();
    texkit_fails_with(&["compare", s(&scene), "--reference", s(&small)], "2 x 2");
}

#[test]
fn noise_reproduces_perlins_reference_values() {
    let dir = scratch("noise");
    let input = dir.join("p.csv");
    std::fs::write(&input, "x,y,z\n3.14,42,7\n-4.2,10,6\n\n0,0,0\n").unwrap();
    let o = texkit_ok(&["noise", "--input", s(&input)]);
    assert_eq!(
        String::from_utf8_lossy(&o.stdout),
        "value\n0.13691995878400012\n0.14208000000000043\n0\n"
    );
    let out = dir.join("g.csv");
    texkit_ok(&[
        "noise",
        "--kind",
        "turbulence",
        "--octaves",
        "4",
        "--gradient",
        "--input",
        s(&input),
        "-o",
        s(&out),
    ]);
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(
        text.starts_with("value,dx,dy,dz\n") && text.lines().count() == 4,
        "{text}"
    );
    for kind in ["perlin1985", "fbm"] {
        let o = texkit_ok(&["noise", "--kind", kind, "--seed", "3", "--input", s(&input)]);
        assert_eq!(String::from_utf8_lossy(&o.stdout).lines().count(), 4);
    }
    std::fs::write(&input, "x,y\n1,2\n").unwrap();
    texkit_fails_with(&["noise", "--input", s(&input)], "expected x,y,z");
    std::fs::write(&input, "x,y,z\n1,nan,2\n").unwrap();
    texkit_fails_with(
        &["noise", "--input", s(&input)],
        "p.csv:2: not a valid CSV file: 'nan' in column y is not a finite number",
    );
    texkit_fails_with(
        &["noise", "--kind", "simplex", "--input", s(&input)],
        "perlin1985",
    );
}

#[test]
fn bake_writes_images_and_volumes() {
    let dir = scratch("bake");
    let png = dir.join("wood.png");
    texkit_ok(&[
        "bake",
        "wood",
        "--size",
        "32x16",
        "--param",
        "ring_width=0.2",
        "-o",
        s(&png),
    ]);
    let img = Image::<Rgba>::load(&png, ColorSpace::Srgb).unwrap();
    assert_eq!((img.width(), img.height()), (32, 16));
    let vol = dir.join("cheese.tkv");
    texkit_ok(&[
        "bake",
        "bombing",
        "--size",
        "8x8x4",
        "--param",
        "holes=true",
        "-o",
        s(&vol),
    ]);
    let v = texkit::texture::volume::Volume::read(&vol).unwrap();
    assert_eq!(v.size(), [8, 8, 4]);
    assert!(v.texels().iter().any(|t| t.a == 0.0) && v.texels().iter().any(|t| t.a == 1.0));
    texkit_ok(&[
        "bake",
        "zone_plate",
        "--size",
        "64",
        "-o",
        s(&dir.join("z.exr")),
    ]);
    texkit_fails_with(
        &["bake", "granite", "--size", "8", "-o", s(&png)],
        "expected one of: wood, marble, bombing, checker",
    );
    texkit_fails_with(
        &["bake", "wood", "--size", "8x0", "-o", s(&png)],
        "positive whole numbers",
    );
    texkit_fails_with(&["bake", "wood", "--size", "8x8x8", "-o", s(&png)], ".tkv");
    texkit_fails_with(
        &[
            "bake",
            "wood",
            "--size",
            "8",
            "--param",
            "grain=2",
            "-o",
            s(&png),
        ],
        "grain",
    );
    texkit_fails_with(
        &[
            "bake",
            "wood",
            "--size",
            "8",
            "--min",
            "1,1,1",
            "-o",
            s(&png),
        ],
        "min < max",
    );
    texkit_fails_with(
        &["bake", "checker", "--size", "8x4", "-o", s(&png)],
        "square",
    );
    // The failed runs left the first image as it was.
    assert_eq!(Image::<Rgba>::load(&png, ColorSpace::Srgb).unwrap(), img);
}

/// A room of four coloured walls, floor and ceiling around the origin, with
/// a mirror ball there that reads environment "e".
const ROOM: &str = r#"
[output]
width = 32
height = 32
[camera]
position = [0, 0, 1.5]
look_at = [0, 0, 0]
[[environments]]
name = "e"
generate = { kind = "cube", center = [0, 0, 0], size = 4 }
[[materials]]
name = "ball"
base_color = [1, 1, 1]
reflect = { envmap = "e" }
[[materials]]
name = "red"
base_color = [1, 0, 0]
[[materials]]
name = "green"
base_color = [0, 1, 0]
[[objects]]
type = "sphere"
material = "ball"
transform = { scale = 0.5 }
[[objects]]
type = "cube"
material = "red"
transform = { scale = 3 }
[[objects]]
type = "quad"
material = "green"
positions = [[-2, -2, -2.5], [2, -2, -2.5], [2, 2, -2.5], [-2, 2, -2.5]]
"#;

#[test]
fn envmap_generate_convert_and_irradiance() {
    let dir = scratch("envmap");
    let scene = dir.join("room.toml");
    std::fs::write(&scene, ROOM).unwrap();
    // Generates a map of the room from its centre, leaving out `exclude`.
    let generate = |kind: &str, size: &str, exclude: Option<&str>| {
        let out = dir.join(format!("{kind}.exr"));
        let mut args = vec![
            "envmap",
            "generate",
            s(&scene),
            "--center",
            "0,0,0",
            "--kind",
            kind,
            "--size",
            size,
            "-o",
            s(&out),
        ];
        if let Some(e) = exclude {
            args.extend(["--exclude", e]);
        }
        texkit_ok(&args);
        (Image::load(&out, ColorSpace::Linear).unwrap(), out)
    };
    let (cross, cube) = generate("cube", "8", None);
    assert_eq!((cross.width(), cross.height()), (32, 24));
    // The ball is left out: -z (the cross's centre) sees the green quad
    // inside the red cube, +x (right of centre) the red cube.
    let c = cross.get(12, 12);
    assert!(c.g > 0.99 && c.r < 0.01, "{c:?}");
    let c = cross.get(20, 12);
    assert!(c.r > 0.99 && c.g < 0.01, "{c:?}");
    // Ray-cast maps: without the ball -z sees the green quad; keeping the
    // ball (leaving out the red cube instead) -z sees the ball's inside.
    let ray_cast = |exclude| generate("latlong", "8", exclude).0;
    let img = ray_cast(None);
    assert_eq!((img.width(), img.height()), (16, 8));
    assert!(img.get(8, 4).g > 0.99, "{:?}", img.get(8, 4));
    assert!(ray_cast(Some("2")).get(8, 4).g < 0.5);

    let lat = dir.join("lat.exr");
    texkit_ok(&[
        "envmap",
        "convert",
        s(&cube),
        "--to",
        "latlong",
        "--size",
        "16",
        "-o",
        s(&lat),
    ]);
    let img = Image::load(&lat, ColorSpace::Linear).unwrap();
    assert_eq!((img.width(), img.height()), (32, 16));
    // The middle column of a panorama looks along -z: green.
    let c = img.get(16, 8);
    assert!(c.g > 0.9, "{c:?}");

    let irr = dir.join("irr.exr");
    let o = texkit_ok(&[
        "envmap",
        "irradiance",
        s(&lat),
        "--method",
        "exact",
        "--size",
        "8",
        "--compare",
        "-o",
        s(&irr),
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("sh9 vs exact"), "{out}");
    let img = Image::load(&irr, ColorSpace::Linear).unwrap();
    assert_eq!((img.width(), img.height()), (16, 8));
    // Facing -z the surface sees more green than facing +z.
    let (front, back) = (img.get(8, 4), img.get(0, 4));
    assert!(front.g > back.g, "{front:?} {back:?}");

    // Bad input: wrong shapes and names, and the output is left alone.
    std::fs::write(dir.join("keep.exr"), b"old").unwrap();
    let keep = dir.join("keep.exr");
    texkit_fails_with(
        &[
            "envmap",
            "convert",
            s(&lat),
            "--from",
            "sphere",
            "--to",
            "cube",
            "-o",
            s(&keep),
        ],
        "square",
    );
    texkit_fails_with(
        &["envmap", "convert", s(&lat), "--to", "dome", "-o", s(&keep)],
        "expected one of: sphere, cube, cylinder, latlong",
    );
    texkit_fails_with(
        &[
            "envmap",
            "irradiance",
            s(&lat),
            "--method",
            "sh12",
            "-o",
            s(&keep),
        ],
        "expected one of: sh9, exact",
    );
    texkit_fails_with(
        &[
            "envmap",
            "generate",
            s(&scene),
            "--center",
            "0,nan,0",
            "--kind",
            "cube",
            "-o",
            s(&keep),
        ],
        "--center",
    );
    texkit_fails_with(
        &[
            "envmap",
            "generate",
            s(&scene),
            "--center",
            "0,0,0",
            "--kind",
            "cube",
            "--exclude",
            "9",
            "-o",
            s(&keep),
        ],
        "objects 1 to 3",
    );
    texkit_fails_with(
        &[
            "envmap",
            "convert",
            s(&cube),
            "--filter",
            "ewa",
            "--to",
            "sphere",
            "-o",
            s(&keep),
        ],
        "cube-map filter",
    );
    assert_eq!(std::fs::read(&keep).unwrap(), b"old");
}

#[test]
fn normalmap_and_detail_comparison() {
    let dir = scratch("detail");
    // Heights rising along u on the left half, flat on the right.
    let h = Image::from_fn(16, 16, |x, _| {
        let v = (x.min(8) as f32) / 8.0;
        Rgba::new(v, v, v, 1.0)
    })
    .unwrap();
    let height = dir.join("h.png");
    h.save_png(&height, ColorSpace::Linear).unwrap();
    let out = dir.join("n.png");
    texkit_ok(&[
        "normalmap",
        s(&height),
        "-o",
        s(&out),
        "--scale",
        "0.05",
        "--wrap",
        "clamp",
    ]);
    let n = Image::load(&out, ColorSpace::Linear).unwrap();
    // Rising 2 a uv unit at k = 0.05: the normal (-0.1, 0, 1) leans left
    // (R = 0.45); flat: (0.5, 0.5, 1).
    assert!((n.get(3, 5).r - 0.45).abs() < 0.01, "{:?}", n.get(3, 5));
    let flat = n.get(13, 5);
    assert!((flat.r - 0.5).abs() < 0.01 && flat.b > 0.99, "{flat:?}");
    texkit_fails_with(
        &["normalmap", s(&height), "-o", s(&out), "--scale=-1"],
        "--scale",
    );

    let scene = dir.join("wall.toml");
    std::fs::write(
        &scene,
        "[output]\nwidth = 24\nheight = 24\n[camera]\nposition = [0.5, 0.3, 1.5]\nlook_at = [0, 0, 0]\n\
         [[textures]]\nname = \"h\"\npattern = \"bricks\"\nsize = 32\nsrgb = false\n\
         [[materials]]\nname = \"m\"\nbase_color = [0.7, 0.4, 0.3]\nlighting = \"lambert\"\nheight = \"h\"\nheight_scale = 0.04\n\
         [[objects]]\ntype = \"quad\"\nmaterial = \"m\"\npositions = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]\n\
         [[lights]]\ntype = \"directional\"\ndirection = [-1, -0.5, -0.5]\ncolor = [1, 1, 1]\n",
    )
    .unwrap();
    let o = texkit_ok(&[
        "compare",
        s(&scene),
        "--details",
        "bump,relief",
        "--reference-spp",
        "2",
        "--json",
    ]);
    let json = String::from_utf8_lossy(&o.stdout);
    assert!(
        json.contains("\"detail\": \"bump\"") && json.contains("\"detail\": \"relief\""),
        "{json}"
    );
    texkit_fails_with(
        &["compare", s(&scene), "--details", "bumpy"],
        "expected one of: none, bump",
    );
}

/// `--version` names the lookup path; `TEXKIT_SIMD` takes auto or off and
/// a header-only CSV samples to a header-only CSV on both paths.
#[test]
fn version_names_the_simd_path_and_empty_input_is_empty() {
    let dir = scratch("simd_path");
    let tex = two_texel_png(&dir);
    let coords = dir.join("empty.csv");
    std::fs::write(&coords, "u,v\n").unwrap();
    let full = dir.join("empty_full.csv");
    std::fs::write(&full, "u,v,dudx,dvdx,dudy,dvdy\n").unwrap();
    for (value, path) in [("auto", ""), ("off", "portable (TEXKIT_SIMD=off)")] {
        let run = |args: &[&str]| {
            Command::new(env!("CARGO_BIN_EXE_texkit"))
                .args(args)
                .env("TEXKIT_SIMD", value)
                .output()
                .unwrap()
        };
        let v = String::from_utf8(run(&["--version"]).stdout).unwrap();
        assert!(v.contains("(simd: ") && v.contains(path), "{v}");
        for (filter, input) in [
            ("nearest", &coords),
            ("bilinear", &coords),
            ("trilinear", &full),
            ("ewa", &full),
        ] {
            let o = run(&["sample", s(&tex), "--input", s(input), "--filter", filter]);
            assert!(o.status.success(), "{filter}: {}", stderr(&o));
            assert_eq!(String::from_utf8(o.stdout).unwrap().trim(), "r,g,b,a");
        }
    }
    let o = Command::new(env!("CARGO_BIN_EXE_texkit"))
        .args(["--version"])
        .env("TEXKIT_SIMD", "fast")
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("expected one of: auto, off"),
        "{}",
        stderr(&o)
    );
}
