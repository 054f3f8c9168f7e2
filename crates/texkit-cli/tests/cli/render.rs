//! `texkit render`.

use super::*;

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
