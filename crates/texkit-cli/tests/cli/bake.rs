//! `texkit bake`.

use super::*;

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
            "4,4,4",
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

#[test]
fn bake_takes_negative_corners_names_its_keys_and_says_what_it_wrote() {
    let dir = scratch("bake-edges");
    let png = dir.join("w.png");
    // Negative numbers after --min, without `=`.
    let o = texkit_ok(&[
        "bake",
        "wood",
        "--size",
        "16",
        "--min",
        "-4,-4,-4",
        "-o",
        s(&png),
    ]);
    assert!(
        stderr(&o).contains(&format!("wrote {}", png.display())),
        "{}",
        stderr(&o)
    );
    // A pattern says so too.
    let card = dir.join("card.png");
    let o = texkit_ok(&["bake", "test_card", "--size", "16", "-o", s(&card)]);
    assert!(stderr(&o).contains("wrote "), "{}", stderr(&o));
    // An unknown parameter names wood's own keys, not every solid's, and no
    // TOML parser snippet; a bad value names its line.
    let o = texkit(&[
        "bake",
        "wood",
        "--size",
        "16",
        "--param",
        "ringz=3",
        "-o",
        s(&png),
    ]);
    let e = stderr(&o);
    assert!(e.contains("wood has no parameter 'ringz'; expected one of: ring_width, axis, colors, noise, frequency"), "{e}");
    assert!(
        !e.contains("cell") && !e.contains("TOML") && e.trim().lines().count() == 1,
        "{e}"
    );
    let o = texkit(&[
        "bake",
        "wood",
        "--size",
        "16",
        "--param",
        "ring_width=abc",
        "-o",
        s(&png),
    ]);
    assert!(stderr(&o).contains("`ring_width = abc`"), "{}", stderr(&o));
    // Wood's default box shows rings: many bands across the image.
    let big = dir.join("rings.png");
    texkit_ok(&["bake", "wood", "--size", "128", "-o", s(&big)]);
    let img = Image::<Rgba>::load(&big, ColorSpace::Srgb).unwrap();
    let row: Vec<_> = (0..128).map(|x| img.get(x, 64)).collect();
    let changes = row.windows(2).filter(|w| w[0] != w[1]).count();
    assert!(changes >= 12, "{changes} band edges across the middle row");
}

#[test]
fn sample_names_a_missing_texture_before_reading_its_table() {
    let dir = scratch("sample-missing");
    let csv = dir.join("uv.csv");
    std::fs::write(&csv, "u,v\n0.5,0.5\n").unwrap();
    let o = texkit(&["sample", s(&dir.join("nope.png")), "--input", s(&csv)]);
    assert!(stderr(&o).contains("nope.png"), "{}", stderr(&o));
}
