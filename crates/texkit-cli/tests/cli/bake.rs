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
