//! Runs the `texkit` binary as a user would: one module a subcommand, the
//! shared helpers here, the process helpers in `tests/common`.

pub(crate) use std::path::{Path, PathBuf};
pub(crate) use std::process::{Command, Output};

pub(crate) use texkit::{ColorSpace, Image, Rgba};

#[path = "../common/mod.rs"]
mod common;

pub(crate) use common::{s, scratch, texkit};

mod bake;
mod batch;
mod cache;
mod compare;
mod envmap;
mod gallery;
mod maketx;
mod mipmap;
mod noise;
mod normalmap;
mod render;
mod sample;
mod warp;

/// Runs texkit and fails the test, with its stderr, unless it succeeds.
pub(crate) fn texkit_ok(args: &[&str]) -> Output {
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
pub(crate) fn texkit_fails_with(args: &[&str], text: &str) {
    let o = texkit(args);
    assert!(!o.status.success(), "texkit {} should fail", args.join(" "));
    assert!(
        stderr(&o).contains(text),
        "expected '{text}' in: {}",
        stderr(&o)
    );
}

pub(crate) fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A 2 x 1 PNG: sRGB black and sRGB code 188 (linear 0.5029).
pub(crate) fn two_texel_png(dir: &Path) -> PathBuf {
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
        "maketx",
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
