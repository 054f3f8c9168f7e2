//! Tiled files against OpenImageIO, the peer they are made for: a file
//! from `texkit maketx` is a tiled, mip-mapped texture to `oiiotool`, and a
//! file from OpenImageIO's `maketx` reads back in texkit level for level
//! as `oiiotool --selectmip` extracts it. Needs `oiiotool` and `maketx`
//! (Debian: openimageio-tools), so the tests are `#[ignore]`d by default;
//! test.sh installs the tools and runs them with `--ignored`.

use std::path::Path;
use std::process::Command;

use texkit::{ColorSpace, Image, Rgba};

mod common;

use common::{s, scratch, texkit};

fn tool(name: &str, args: &[&str]) -> String {
    let o = Command::new(name)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("{name}: {e} (install openimageio-tools)"));
    assert!(
        o.status.success(),
        "{name} {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn source(dir: &Path) -> std::path::PathBuf {
    let path = dir.join("in.png");
    let img = Image::from_fn(40, 24, |x, y| {
        Rgba::new(
            x as f32 / 39.0,
            y as f32 / 23.0,
            ((x + y) % 3) as f32 * 0.5,
            1.0,
        )
    })
    .unwrap();
    img.save_png(&path, ColorSpace::Linear).unwrap();
    path
}

#[test]
#[ignore = "needs OpenImageIO's oiiotool (test.sh runs it)"]
fn oiiotool_sees_every_level_of_a_texkit_file() {
    let dir = scratch("oiio-info");
    let out = dir.join("t.exr");
    let o = texkit(&[
        "maketx",
        s(&source(&dir)),
        "-o",
        s(&out),
        "--tile",
        "16",
        "--wrap",
        "clamp",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let info = tool("oiiotool", &["--info", "-v", s(&out)]);
    assert!(
        info.contains("MIP-map levels: 40x24 20x12 10x6 5x3 2x1 1x1"),
        "{info}"
    );
    assert!(info.contains("tile size: 16 x 16"), "{info}");
    assert!(info.contains("wrapmodes: \"clamp,clamp\""), "{info}");
}

#[test]
#[ignore = "needs OpenImageIO's maketx and oiiotool (test.sh runs it)"]
fn a_file_from_openimageio_maketx_reads_back_level_for_level() {
    let dir = scratch("oiio-maketx");
    let tx = dir.join("oiio.exr");
    tool(
        "maketx",
        &[
            s(&source(&dir)),
            "--tile",
            "16",
            "16",
            "-d",
            "float",
            "-o",
            s(&tx),
        ],
    );
    let (pyramid, _) = texkit::texture::maketx::read_pyramid(&tx).unwrap();
    assert_eq!(pyramid.level_count(), 6);
    for k in 0..pyramid.level_count() {
        let level = dir.join(format!("level{k}.exr"));
        tool(
            "oiiotool",
            &[
                s(&tx),
                "--selectmip",
                &k.to_string(),
                "-d",
                "float",
                "-o",
                s(&level),
            ],
        );
        // The level as OpenImageIO extracts it, decoded by the image crate.
        let theirs = texkit::Texture2D::load(
            &level,
            ColorSpace::Linear,
            texkit::MipFilter::Box,
            texkit::WrapMode::Clamp,
        )
        .unwrap()
        .mipmap()
        .level(0);
        let ours = pyramid.level(k);
        assert_eq!(
            (theirs.width(), theirs.height()),
            (ours.width(), ours.height())
        );
        assert_eq!(ours.texels(), theirs.texels(), "level {k}");
    }
}
