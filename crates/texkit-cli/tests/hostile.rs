//! Hostile and extreme inputs to the CLI (issue 21's reproducers): each
//! gives a one-line error or a defined result, never a panic, and leaves
//! existing outputs alone.

use std::process::{Command, Output};

use texkit::{ColorSpace, Image, Rgba};

mod common;

use common::{s, scratch, texkit};

/// Fails unless texkit failed cleanly (status 1, not a panic's 101) with
/// `text` in a one-line, printable stderr.
fn fails_cleanly(o: &Output, text: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains(text), "expected '{text}' in: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(
        !err.trim_end().chars().any(char::is_control),
        "printable: {err:?}"
    );
}

#[test]
fn thread_counts_are_bounded() {
    for n in ["0", "65535", "100000", "18446744073709551615"] {
        let o = texkit(&["--threads", n, "noise", "--input", "-"]);
        fails_cleanly(&o, "expected 1 to");
    }
}

#[test]
fn devices_and_fifos_are_refused_by_name() {
    let dir = scratch("devices");
    let csv = dir.join("uv.csv");
    std::fs::write(&csv, "u,v\n0.5,0.5\n").unwrap();
    let o = texkit(&[
        "sample",
        "/dev/zero",
        "--input",
        s(&csv),
        "--filter",
        "bilinear",
    ]);
    fails_cleanly(&o, "/dev/zero: is a character device, not a regular file");
    let png = dir.join("t.png");
    Image::new(2, 2, Rgba::WHITE)
        .unwrap()
        .save_png(&png, ColorSpace::Srgb)
        .unwrap();
    let o = texkit(&[
        "sample",
        s(&png),
        "--input",
        "/dev/zero",
        "--filter",
        "bilinear",
    ]);
    fails_cleanly(&o, "is a character device");
    let o = texkit(&["render", "/dev/zero", "-o", s(&dir.join("o.png"))]);
    fails_cleanly(&o, "is a character device");
    let fifo = dir.join("fifo");
    if Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success())
    {
        let o = texkit(&[
            "sample",
            s(&png),
            "--input",
            s(&fifo),
            "--filter",
            "bilinear",
        ]);
        fails_cleanly(&o, "is a FIFO");
    }
}

#[test]
fn control_bytes_in_input_are_escaped_in_errors() {
    let dir = scratch("control");
    let csv = dir.join("p.csv");
    std::fs::write(&csv, "x,y,z\n\0,1,2\n").unwrap();
    let o = texkit(&["noise", "--input", s(&csv)]);
    fails_cleanly(&o, "is not a finite number");
    // A deeply nested table: a bounded, one-line message.
    let scene = dir.join("deep.toml");
    std::fs::write(
        &scene,
        format!("{}\n", "[a]\n".to_string() + &"x = [".repeat(20_000)),
    )
    .unwrap();
    let o = texkit(&["render", s(&scene), "-o", s(&dir.join("o.png"))]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.len() < 1200, "{} bytes", err.len());
}

/// A 1 x 40000 texture: every level is written; the packed storage image
/// (2 x 80000, past the image limits) is skipped with a line saying so,
/// where it used to panic after writing the levels, and an earlier run's
/// storage.png is removed (it described another image).
#[test]
fn mipmap_of_a_tall_texture_skips_the_storage_image() {
    let dir = scratch("tall");
    let png = dir.join("tall.png");
    Image::from_fn(1, 40000, |_, y| {
        Rgba::new((y % 7) as f32 / 7.0, 0.5, 0.25, 1.0)
    })
    .unwrap()
    .save_png(&png, ColorSpace::Srgb)
    .unwrap();
    let out = dir.join("levels");
    // An earlier run's outputs in the folder: a storage.png and a level
    // past this pyramid's last (and a file of the user's, kept).
    std::fs::create_dir_all(&out).unwrap();
    for name in ["storage.png", "level_16.png", "notes.txt"] {
        std::fs::write(out.join(name), b"earlier").unwrap();
    }
    let o = texkit(&["mipmap", s(&png), "--out", s(&out)]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(text.contains("storage.png skipped"), "{text}");
    assert!(out.join("level_15.png").exists() && !out.join("storage.png").exists());
    assert!(!out.join("level_16.png").exists() && out.join("notes.txt").exists());
    assert!(
        text.contains("removed") && text.contains("storage.png (from an earlier run"),
        "{text}"
    );
    let left: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
        .collect();
    assert!(left.is_empty(), "temporary files left: {left:?}");
}

/// A failed mipmap run leaves an existing output folder as it was.
#[test]
fn a_failed_mipmap_leaves_the_output_folder_alone() {
    let dir = scratch("failed");
    let out = dir.join("levels");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("level_00.png"), b"old").unwrap();
    let bad = dir.join("bad.png");
    std::fs::write(&bad, b"\x89PNG\r\n\x1a\n truncated").unwrap();
    let o = texkit(&["mipmap", s(&bad), "--out", s(&out)]);
    fails_cleanly(&o, "bad.png");
    assert_eq!(std::fs::read(out.join("level_00.png")).unwrap(), b"old");
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 1);
}

/// Work over the memory budget is refused before it allocates, naming the
/// budget and how to raise it; a bad budget lists the units.
#[test]
fn work_over_the_memory_budget_is_refused_before_it_starts() {
    let dir = scratch("budget");
    let png = dir.join("small.png");
    Image::new(64, 64, Rgba::new(0.5, 0.25, 0.125, 1.0))
        .unwrap()
        .save_png(&png, ColorSpace::Srgb)
        .unwrap();
    let out = dir.join("big.png");
    // 4096^2 at 16 bytes a pixel is 256 MiB.
    let warp = |budget: &str| {
        texkit(&[
            "--max-memory",
            budget,
            "warp",
            s(&png),
            "-o",
            s(&out),
            "--matrix",
            "64 0 0; 0 64 0; 0 0 1",
            "--size",
            "4096x4096",
        ])
    };
    let o = warp("64M");
    fails_cleanly(&o, "a 4096 x 4096 warp needs about 256.0 MiB, over the memory budget of 64.0 MiB; raise it with --max-memory");
    assert!(!out.exists());
    fails_cleanly(
        &warp("lots"),
        "expected a whole number of bytes with an optional unit K, M, G or T",
    );
    fails_cleanly(&warp("1K"), "expected at least 16.0 MiB");
    let o = Command::new(env!("CARGO_BIN_EXE_texkit"))
        .env("TEXKIT_MAX_MEMORY", "8 parsecs")
        .args(["noise", "--input", "-"])
        .output()
        .unwrap();
    fails_cleanly(&o, "TEXKIT_MAX_MEMORY");
    // A render whose frame is over the budget.
    let scene = dir.join("s.toml");
    std::fs::write(
        &scene,
        "[output]\nwidth = 8192\nheight = 8192\n[camera]\nposition = [0, 0, 3]\nlook_at = [0, 0, 0]\n[[materials]]\nname = \"m\"\n[[objects]]\ntype = \"sphere\"\nmaterial = \"m\"\n",
    )
    .unwrap();
    let o = texkit(&["--max-memory", "256M", "render", s(&scene), "-o", s(&out)]);
    fails_cleanly(&o, "over the memory budget of 256.0 MiB");
}

/// Under an address-space limit (`ulimit -v`, as in a container) the
/// budget is three quarters of it: under 4 GiB, a 16384^2 warp (4 GiB, under
/// the 8 GiB default, which used to start and abort allocating) is refused
/// before it allocates, in one line, naming the budget.
#[test]
fn an_address_space_limit_sets_the_budget() {
    let dir = scratch("ulimit");
    let png = dir.join("small.png");
    Image::new(16, 16, Rgba::WHITE)
        .unwrap()
        .save_png(&png, ColorSpace::Srgb)
        .unwrap();
    let limited = |args: &str| {
        Command::new("sh")
            .arg("-c")
            .arg(format!(
                "ulimit -v 4194304 && exec {} {args}",
                env!("CARGO_BIN_EXE_texkit")
            ))
            .output()
            .unwrap()
    };
    let v = String::from_utf8(limited("--version").stdout).unwrap();
    assert!(
        v.contains("memory budget: 3.0 GiB (the address-space limit (RLIMIT_AS))"),
        "{v}"
    );
    let out = dir.join("out.png");
    let o = limited(&format!(
        "warp {} -o {} --matrix '1 0 0; 0 1 0; 0 0 1' --size 16384x16384",
        s(&png),
        s(&out)
    ));
    fails_cleanly(&o, "over the memory budget of 3.0 GiB");
    assert!(!out.exists());
}

/// A usage error is one line with the valid values, status 2; help and
/// version print as before.
#[test]
fn usage_errors_are_one_line() {
    let o = texkit(&[
        "warp", "a.png", "-o", "b.png", "--matrix", "1", "--method", "x",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.contains("[possible values: inverse, forward, two-pass]"),
        "{err}"
    );
    let o = texkit(&["--threads", "nan", "noise", "--input", "-"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("'nan' for '--threads"));
    let o = texkit(&["--help"]);
    assert!(o.status.success() && String::from_utf8_lossy(&o.stdout).contains("Usage:"));
}

/// A scene file's TOML errors are one line with the line and column,
/// not the toml crate's multi-line quote of the source.
#[test]
fn scene_syntax_errors_name_the_line_and_column() {
    let dir = scratch("toml");
    let scene = dir.join("s.toml");
    std::fs::write(&scene, "[output]\nwidth = 8\n[[object]]\nx = 1\n").unwrap();
    let o = texkit(&["render", s(&scene), "-o", s(&dir.join("o.png"))]);
    fails_cleanly(
        &o,
        "s.toml: invalid scene: line 3, column 3: unknown field `object`, expected one of `output`, `camera`",
    );
    assert!(!String::from_utf8_lossy(&o.stderr).contains("\\n"));
}
