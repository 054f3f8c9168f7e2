//! `texkit compare`.

use super::*;

/// The plane to the horizon of W1, small: 64 x 48 with a 16-square checker.
const TINY_W1: &str = r#"
[output]
width = 64
height = 48
[camera]
position = [0, 1, 0]
look_at = [0, 0.7920884, -0.9781476]
up = [0, 1, 0]
fov_y = 60
[[textures]]
name = "c"
pattern = "checker"
size = 64
squares = 16
[[materials]]
name = "m"
base_color = "c"
[[objects]]
type = "quad"
material = "m"
positions = [[-400, 0, -1], [400, 0, -1], [400, 0, -400], [-400, 0, -400]]
uvs = [[-100, 0.25], [100, 0.25], [100, 100], [-100, 100]]
"#;

/// The `rmse` of each filter in `compare --json` output, in order.
fn rmse_by_filter(json: &str) -> Vec<(String, f64)> {
    json.lines()
        .filter(|l| l.contains("\"filter\""))
        .map(|l| {
            let after = |k: &str| &l[l.find(&format!("\"{k}\": ")).unwrap() + k.len() + 4..];
            let name = after("filter").trim_start_matches('"');
            let rmse = after("rmse");
            (
                name[..name.find('"').unwrap()].to_owned(),
                rmse[..rmse.find(',').unwrap()].parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn compare_ranks_nearest_worst_and_ewa_best() {
    let dir = scratch("compare");
    let scene = dir.join("plane.toml");
    std::fs::write(&scene, TINY_W1).unwrap();
    let out = dir.join("out");
    let o = texkit_ok(&[
        "compare",
        s(&scene),
        "--filters",
        "nearest,bilinear,trilinear,aniso,max_aniso=8,ewa,sat",
        "--reference-spp",
        "8",
        "--json",
        "--out",
        s(&out),
    ]);
    let rows = rmse_by_filter(&String::from_utf8_lossy(&o.stdout));
    let names: Vec<&str> = rows.iter().map(|r| r.0.as_str()).collect();
    assert_eq!(
        names,
        [
            "nearest",
            "bilinear",
            "trilinear",
            "aniso,max_aniso=8",
            "ewa",
            "sat"
        ]
    );
    let worst = rows.iter().max_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
    let best = rows.iter().min_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
    assert_eq!(
        (worst.0.as_str(), best.0.as_str()),
        ("nearest", "ewa"),
        "{rows:?}"
    );
    for f in [
        "compare.html",
        "reference.exr",
        "reference.png",
        "ewa.png",
        "ewa_error.png",
        "aniso_max_aniso-8.png",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    // The written reference, given back, gives the same table; written to
    // the same folder, the renders of filters no longer compared go (named
    // on stdout) and a file of the user's stays.
    std::fs::write(out.join("notes.png"), b"mine").unwrap();
    let again = texkit_ok(&[
        "compare",
        s(&scene),
        "--filters",
        "nearest,ewa",
        "--reference",
        s(&out.join("reference.exr")),
        "--out",
        s(&out),
    ]);
    let text = String::from_utf8_lossy(&again.stdout);
    assert!(
        text.contains("removed") && text.contains("bilinear_error.png"),
        "{text}"
    );
    for (f, kept) in [
        ("ewa.png", true),
        ("notes.png", true),
        ("bilinear.png", false),
        ("sat_error.png", false),
    ] {
        assert_eq!(out.join(f).exists(), kept, "{f}");
    }
    let again = texkit_ok(&[
        "compare",
        s(&scene),
        "--filters",
        "nearest,ewa",
        "--reference",
        s(&out.join("reference.exr")),
        "--json",
    ]);
    let again = rmse_by_filter(&String::from_utf8_lossy(&again.stdout));
    assert!((again[0].1 - rows[0].1).abs() < 1e-6 && (again[1].1 - rows[4].1).abs() < 1e-6);
    // Bad input names the problem.
    texkit_fails_with(
        &["compare", s(&scene), "--filters", "ewa,blur"],
        "unknown filter 'blur'",
    );
    texkit_fails_with(
        &["compare", s(&scene), "--filters", "aniso,max_aniso=99"],
        "1 to 64",
    );
    texkit_fails_with(
        &["compare", s(&scene), "--reference-spp", "0"],
        "--reference-spp 0",
    );
    let small = dir.join("small.png");
    Image::from_vec(2, 2, vec![Rgba::BLACK; 4])
        .unwrap()
        .save(&small, ColorSpace::Srgb)
        .unwrap();
    texkit_fails_with(&["compare", s(&scene), "--reference", s(&small)], "2 x 2");
}
