//! `texkit maketx`.

use super::*;

#[test]
fn maketx_writes_a_tiled_pyramid_that_reads_back() {
    let dir = scratch("maketx");
    let input = dir.join("in.png");
    let img = Image::from_fn(40, 24, |x, y| {
        Rgba::new(x as f32 / 39.0, y as f32 / 23.0, 0.5, 1.0)
    })
    .unwrap();
    img.save_png(&input, ColorSpace::Linear).unwrap();
    let out = dir.join("t.exr");
    let o = texkit_ok(&[
        "maketx",
        s(&input),
        "-o",
        s(&out),
        "--tile",
        "16",
        "--format",
        "float",
        "--linear",
        "--wrap",
        "clamp",
    ]);
    let said = String::from_utf8_lossy(&o.stderr);
    assert!(
        said.contains("40 x 24, 6 levels, 3 x 2 tiles of 16"),
        "{said}"
    );
    let (pyramid, wrap) = texkit::texture::maketx::read_pyramid(&out).unwrap();
    assert_eq!(wrap, texkit::Wrap2::both(texkit::WrapMode::Clamp));
    // The pyramid the library builds in f32 from the same file's texels
    // (maketx builds every level in f32, also from 8-bit inputs).
    let mip = texkit::MipMap::from_image(
        Image::load(&input, ColorSpace::Linear).unwrap(),
        texkit::MipFilter::Box,
        texkit::Wrap2::both(texkit::WrapMode::Clamp),
    )
    .unwrap();
    for k in 0..pyramid.level_count() {
        assert_eq!(pyramid.level(k).texels(), mip.level(k).texels());
    }
    texkit_fails_with(
        &["maketx", s(&input), "-o", s(&out), "--format", "double"],
        "expected one of: half, float",
    );
    texkit_fails_with(
        &["maketx", s(&input), "-o", s(&out), "--tile", "100"],
        "power of two",
    );
}
