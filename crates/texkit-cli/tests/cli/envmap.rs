//! `texkit envmap`.

use super::*;

/// A room of four coloured walls, floor and ceiling around the origin, with
/// a mirror ball there that reads environment "e".
const ROOM: &str = r#"
[output]
width = 32
height = 32
[camera]
position = [0, 0, 1.5]
look_at = [0, 0, 0]
[[environments]]
name = "e"
generate = { kind = "cube", center = [0, 0, 0], size = 4 }
[[materials]]
name = "ball"
base_color = [1, 1, 1]
reflect = { envmap = "e" }
[[materials]]
name = "red"
base_color = [1, 0, 0]
[[materials]]
name = "green"
base_color = [0, 1, 0]
[[objects]]
type = "sphere"
material = "ball"
transform = { scale = 0.5 }
[[objects]]
type = "cube"
material = "red"
transform = { scale = 3 }
[[objects]]
type = "quad"
material = "green"
positions = [[-2, -2, -2.5], [2, -2, -2.5], [2, 2, -2.5], [-2, 2, -2.5]]
"#;

#[test]
fn envmap_generate_convert_and_irradiance() {
    let dir = scratch("envmap");
    let scene = dir.join("room.toml");
    std::fs::write(&scene, ROOM).unwrap();
    // Generates a map of the room from its centre, leaving out `exclude`.
    let generate = |kind: &str, size: &str, exclude: Option<&str>| {
        let out = dir.join(format!("{kind}.exr"));
        let mut args = vec![
            "envmap",
            "generate",
            s(&scene),
            "--center",
            "0,0,0",
            "--kind",
            kind,
            "--size",
            size,
            "-o",
            s(&out),
        ];
        if let Some(e) = exclude {
            args.extend(["--exclude", e]);
        }
        texkit_ok(&args);
        (Image::load(&out, ColorSpace::Linear).unwrap(), out)
    };
    let (cross, cube) = generate("cube", "8", None);
    assert_eq!((cross.width(), cross.height()), (32, 24));
    // The ball is left out: -z (the cross's centre) sees the green quad
    // inside the red cube, +x (right of centre) the red cube.
    let c = cross.get(12, 12);
    assert!(c.g > 0.99 && c.r < 0.01, "{c:?}");
    let c = cross.get(20, 12);
    assert!(c.r > 0.99 && c.g < 0.01, "{c:?}");
    // Ray-cast maps: without the ball -z sees the green quad; keeping the
    // ball (leaving out the red cube instead) -z sees the ball's inside.
    let ray_cast = |exclude| generate("latlong", "8", exclude).0;
    let img = ray_cast(None);
    assert_eq!((img.width(), img.height()), (16, 8));
    assert!(img.get(8, 4).g > 0.99, "{:?}", img.get(8, 4));
    assert!(ray_cast(Some("2")).get(8, 4).g < 0.5);

    let lat = dir.join("lat.exr");
    texkit_ok(&[
        "envmap",
        "convert",
        s(&cube),
        "--to",
        "latlong",
        "--size",
        "16",
        "-o",
        s(&lat),
    ]);
    let img = Image::load(&lat, ColorSpace::Linear).unwrap();
    assert_eq!((img.width(), img.height()), (32, 16));
    // The middle column of a panorama looks along -z: green.
    let c = img.get(16, 8);
    assert!(c.g > 0.9, "{c:?}");

    let irr = dir.join("irr.exr");
    let o = texkit_ok(&[
        "envmap",
        "irradiance",
        s(&lat),
        "--method",
        "exact",
        "--size",
        "8",
        "--compare",
        "-o",
        s(&irr),
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("sh9 vs exact"), "{out}");
    let img = Image::load(&irr, ColorSpace::Linear).unwrap();
    assert_eq!((img.width(), img.height()), (16, 8));
    // Facing -z the surface sees more green than facing +z.
    let (front, back) = (img.get(8, 4), img.get(0, 4));
    assert!(front.g > back.g, "{front:?} {back:?}");

    // Bad input: wrong shapes and names, and the output is left alone.
    std::fs::write(dir.join("keep.exr"), b"old").unwrap();
    let keep = dir.join("keep.exr");
    texkit_fails_with(
        &[
            "envmap",
            "convert",
            s(&lat),
            "--from",
            "sphere",
            "--to",
            "cube",
            "-o",
            s(&keep),
        ],
        "square",
    );
    texkit_fails_with(
        &["envmap", "convert", s(&lat), "--to", "dome", "-o", s(&keep)],
        "expected one of: sphere, cube, cylinder, latlong",
    );
    texkit_fails_with(
        &[
            "envmap",
            "irradiance",
            s(&lat),
            "--method",
            "sh12",
            "-o",
            s(&keep),
        ],
        "expected one of: sh9, exact",
    );
    texkit_fails_with(
        &[
            "envmap",
            "generate",
            s(&scene),
            "--center",
            "0,nan,0",
            "--kind",
            "cube",
            "-o",
            s(&keep),
        ],
        "--center",
    );
    texkit_fails_with(
        &[
            "envmap",
            "generate",
            s(&scene),
            "--center",
            "0,0,0",
            "--kind",
            "cube",
            "--exclude",
            "9",
            "-o",
            s(&keep),
        ],
        "objects 1 to 3",
    );
    texkit_fails_with(
        &[
            "envmap",
            "convert",
            s(&cube),
            "--filter",
            "ewa",
            "--to",
            "sphere",
            "-o",
            s(&keep),
        ],
        "cube-map filter",
    );
    assert_eq!(std::fs::read(&keep).unwrap(), b"old");
}
