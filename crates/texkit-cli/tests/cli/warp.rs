//! `texkit warp`.

use super::*;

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
