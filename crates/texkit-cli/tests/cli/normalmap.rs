//! `texkit normalmap`.

use super::*;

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
