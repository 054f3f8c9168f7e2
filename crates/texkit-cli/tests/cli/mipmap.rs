//! `texkit mipmap`.

use super::*;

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
