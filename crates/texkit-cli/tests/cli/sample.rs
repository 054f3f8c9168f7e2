//! `texkit sample`.

use super::*;

#[test]
fn sample_gives_linear_light_values() {
    let dir = scratch("sample");
    let tex = two_texel_png(&dir);
    let coords = dir.join("c.csv");
    std::fs::write(&coords, "u,v\n0.25,0.5\n0.75,0.5\n0.5,0.5\nnan,0.5\n").unwrap();
    let o = texkit_ok(&[
        "sample",
        s(&tex),
        "--input",
        s(&coords),
        "--filter",
        "bilinear",
        "--wrap",
        "clamp",
    ]);
    let text = String::from_utf8(o.stdout).unwrap();
    let rows: Vec<Vec<f32>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(text.lines().next(), Some("r,g,b,a"));
    let lin = texkit::color::SRGB8_TO_LINEAR[188];
    assert!(rows[0][0].abs() < 1e-6);
    assert!((rows[1][0] - lin).abs() < 2e-5);
    // Halfway between the texels: the mean in linear light.
    assert!((rows[2][0] - lin / 2.0).abs() < 2e-5);
    assert!((rows[2][2] - 0.5).abs() < 2e-5);
    // NaN gives the border colour, transparent black.
    assert_eq!(rows[3], [0.0, 0.0, 0.0, 0.0]);
    // --linear reads the codes as they are: 188 / 255.
    let out = dir.join("out.csv");
    texkit_ok(&[
        "sample",
        s(&tex),
        "-i",
        s(&coords),
        "-o",
        s(&out),
        "--filter",
        "nearest",
        "--linear",
    ]);
    let text = std::fs::read_to_string(&out).unwrap();
    let r: f32 = text
        .lines()
        .nth(2)
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((r - 188.0 / 255.0).abs() < 2e-5);
}

#[test]
fn sample_trilinear_reads_derivatives() {
    let dir = scratch("trilinear");
    let tex = two_texel_png(&dir);
    let coords = dir.join("c.csv");
    // A footprint of two texels: level 1, the 1 x 1 mean.
    std::fs::write(&coords, "u,v,dudx,dvdx,dudy,dvdy\n0.25,0.5,1,0,0,1\n").unwrap();
    let o = texkit_ok(&["sample", s(&tex), "-i", s(&coords)]);
    let text = String::from_utf8(o.stdout).unwrap();
    let r: f32 = text
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((r - texkit::color::SRGB8_TO_LINEAR[188] / 2.0).abs() < 2e-5);
}

#[test]
fn sample_rejects_a_malformed_row_and_writes_nothing() {
    let dir = scratch("malformed");
    let tex = two_texel_png(&dir);
    let coords = dir.join("c.csv");
    std::fs::write(
        &coords,
        "u,v,dudx,dvdx,dudy,dvdy\n0.1,0.2,0,0,0,0\n0.1,zero,0,0,0,0\n",
    )
    .unwrap();
    let out = dir.join("out.csv");
    let o = texkit(&["sample", s(&tex), "-i", s(&coords), "-o", s(&out)]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("c.csv:3:") && e.contains("column v"), "{e}");
    assert!(!out.exists());
    // An existing output is left as it was.
    std::fs::write(&out, "keep").unwrap();
    let o = texkit(&["sample", s(&tex), "-i", s(&coords), "-o", s(&out)]);
    assert!(!o.status.success());
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "keep");
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}
