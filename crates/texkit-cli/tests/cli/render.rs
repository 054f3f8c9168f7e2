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

/// A generated environment nothing reads is not made (a 8192 cylinder
/// would cast 8192 x 8192 rays), with a note naming it; one that a
/// material reads is made, and with `--aov uv` nothing reads either.
#[test]
fn environments_nothing_reads_are_not_made() {
    let dir = scratch("unread_env");
    let scene = dir.join("s.toml");
    let text = |reader: &str| {
        format!(
            "[output]\nwidth = 24\nheight = 16\n[camera]\nposition = [0, 1, 3]\nlook_at = [0, 0, 0]\n\
             [[environments]]\nname = \"huge\"\ngenerate = {{ kind = \"cylinder\", center = [0, 0.5, 0], size = 8192 }}\n\
             [[environments]]\nname = \"small\"\ngenerate = {{ kind = \"cube\", center = [0, 0.5, 0], size = 8 }}\n\
             [[materials]]\nname = \"m\"\nbase_color = [0.5, 0.5, 0.5]\n{reader}\n\
             [[materials]]\nname = \"floor\"\nbase_color = [0.2, 0.3, 0.4]\n\
             [[objects]]\ntype = \"sphere\"\nmaterial = \"m\"\n\
             [[objects]]\ntype = \"quad\"\nmaterial = \"floor\"\npositions = [[-2, 0, -2], [2, 0, -2], [2, 0, 2], [-2, 0, 2]]\n"
        )
    };
    std::fs::write(
        &scene,
        text("reflect = { envmap = \"small\", reflectivity = 0.5 }"),
    )
    .unwrap();
    let out = dir.join("o.png");
    let o = texkit_ok(&["render", s(&scene), "-o", s(&out)]);
    let err = stderr(&o);
    assert!(err.contains("environment 'huge' is not made"), "{err}");
    assert!(!err.contains("'small'"), "{err}");
    let o = texkit_ok(&[
        "render",
        s(&scene),
        "-o",
        s(&dir.join("uv.exr")),
        "--aov",
        "uv",
    ]);
    let err = stderr(&o);
    assert!(
        err.contains("'huge'") && err.contains("'small' is not made"),
        "{err}"
    );
}
