//! The renderer against analytic results.

use std::path::Path;

use texkit::glam::Vec3;
use texkit::render::{RenderOptions, RenderPath};
use texkit::scene::Output;
use texkit::{render, Aov, Camera, Interp, Material, Rgba, Scene};

const W1: &str = r#"
[output]
width = 256
height = 256
[camera]
position = [0, 1, 0]
look_at = [0, 0.7920884, -0.9781476]
up = [0, 1, 0]
fov_y = 60
[[materials]]
name = "ground"
base_color = [1, 1, 1]
[[objects]]
type = "quad"
material = "ground"
positions = [[-4000, 0, -1], [4000, 0, -1], [4000, 0, -4000], [-4000, 0, -4000]]
uvs = [[-1000, 0.25], [1000, 0.25], [1000, 1000], [-1000, 1000]]
"#;

fn w1(interp: Interp) -> Scene {
    let mut s = Scene::from_toml(W1, Path::new(".")).unwrap();
    s.output.interp = interp;
    s
}

/// u = x / 4, v = -z / 4 where the pixel's ray meets y = 0 (None: sky or off the quad).
fn analytic_uv(cam: &Camera, w: u32, h: u32, i: u32, j: u32) -> Option<(f64, f64)> {
    analytic_uv_at(cam, w, h, f64::from(i) + 0.5, f64::from(j) + 0.5)
}

/// [`analytic_uv`] at image point (x, y).
fn analytic_uv_at(cam: &Camera, w: u32, h: u32, x: f64, y: f64) -> Option<(f64, f64)> {
    let v = cam.view(w, h).unwrap();
    let d = v.ray(x, y);
    let o = v.origin;
    if d.y >= 0.0 {
        return None;
    }
    let t = -o.y / d.y;
    let (x, z) = (o.x + t * d.x, o.z + t * d.z);
    (x.abs() <= 4000.0 && (-4000.0..=-1.0).contains(&z)).then_some((x / 4.0, -z / 4.0))
}

#[test]
fn perspective_uv_matches_the_ray_plane_intersection_on_w1() {
    let scene = w1(Interp::Perspective);
    let img = render(&scene, Aov::Uv, &|_, _| {}).unwrap();
    let (mut checked, mut worst) = (0, 0.0f64);
    for j in 0..256 {
        for i in 0..256 {
            let c = img.get(i, j);
            match analytic_uv(&scene.camera, 256, 256, i, j) {
                Some((u, v)) if u.abs() < 100.0 && v.abs() < 100.0 => {
                    assert_eq!(c.a, 1.0, "pixel ({i}, {j}) should hit the plane");
                    let err = (f64::from(c.r) - u).abs().max((f64::from(c.g) - v).abs());
                    worst = worst.max(err);
                    checked += 1;
                }
                None if j < 80 => assert_eq!(c.a, 0.0, "sky pixel ({i}, {j})"),
                _ => {}
            }
        }
    }
    assert!(checked > 20_000, "{checked}");
    assert!(worst < 1e-3, "max uv error {worst}");
}

#[test]
fn uv_da_is_the_derivative_of_the_ray_plane_intersection() {
    // The uv_da AOV (du/dX, du/dY, dv/dX, dv/dY) against central
    // differences of the analytic uv across a pixel, in f64.
    let scene = w1(Interp::Perspective);
    let img = render(&scene, Aov::UvDa, &|_, _| {}).unwrap();
    let (mut checked, mut worst) = (0, 0.0f64);
    for j in (80..256).step_by(7) {
        for i in (0..256).step_by(5) {
            let (x, y) = (f64::from(i) + 0.5, f64::from(j) + 0.5);
            let at = |dx: f64, dy: f64| analytic_uv_at(&scene.camera, 256, 256, x + dx, y + dy);
            let (Some(px), Some(mx), Some(py), Some(my)) =
                (at(0.01, 0.0), at(-0.01, 0.0), at(0.0, 0.01), at(0.0, -0.01))
            else {
                continue;
            };
            let want = [
                (px.0 - mx.0) / 0.02,
                (py.0 - my.0) / 0.02,
                (px.1 - mx.1) / 0.02,
                (py.1 - my.1) / 0.02,
            ];
            let c = img.get(i, j);
            let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (got, want) in [c.r, c.g, c.b, c.a].into_iter().zip(want) {
                worst = worst.max((f64::from(got) - want).abs() / scale);
            }
            checked += 1;
        }
    }
    assert!(checked > 1000, "{checked}");
    assert!(worst < 1e-3, "max relative uv_da error {worst}");
}

/// With `derivatives = "quad"` every pixel of a 2 x 2 quad holds the
/// quad's forward differences of the analytic uv at its top-left pixel, as
/// GL's dFdxCoarse takes them; exact derivatives differ inside a quad.
#[test]
fn quad_derivatives_are_the_quads_differences_of_the_analytic_uv() {
    let mut scene = w1(Interp::Perspective);
    let exact = render(&scene, Aov::UvDa, &|_, _| {}).unwrap();
    scene.output.derivatives = texkit::Derivatives::Quad;
    let img = render(&scene, Aov::UvDa, &|_, _| {}).unwrap();
    let (mut checked, mut worst, mut moved) = (0, 0.0f64, 0.0f64);
    for j in (80..256).step_by(2) {
        for i in (0..256).step_by(2) {
            let at = |di: u32, dj: u32| analytic_uv(&scene.camera, 256, 256, i + di, j + dj);
            let (Some(a), Some(r), Some(b)) = (at(0, 0), at(1, 0), at(0, 1)) else {
                continue;
            };
            let want = [r.0 - a.0, b.0 - a.0, r.1 - a.1, b.1 - a.1];
            let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (di, dj) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let c = img.get(i + di, j + dj);
                for (got, want) in [c.r, c.g, c.b, c.a].into_iter().zip(want) {
                    worst = worst.max((f64::from(got) - want).abs() / scale);
                }
                let e = exact.get(i + di, j + dj);
                moved = moved.max((e.r - c.r).abs().max((e.a - c.a).abs()) as f64 / scale);
            }
            checked += 1;
        }
    }
    assert!(checked > 3000, "{checked}");
    assert!(
        worst < 1e-3,
        "max relative error of the quad's differences {worst}"
    );
    assert!(
        moved > 1e-2,
        "quad and exact derivatives should differ: {moved}"
    );
}

#[test]
fn affine_mapping_bends_the_texture() {
    let p = render(&w1(Interp::Perspective), Aov::Uv, &|_, _| {}).unwrap();
    let a = render(&w1(Interp::Affine), Aov::Uv, &|_, _| {}).unwrap();
    // Same coverage, very different uv away from the vertices.
    let mut worst = 0.0f32;
    for (x, y) in p.texels().iter().zip(a.texels()) {
        assert_eq!(x.a, y.a);
        if x.a == 1.0 && x.g < 100.0 {
            worst = worst.max((x.g - y.g).abs());
        }
    }
    assert!(
        worst > 10.0,
        "affine should differ by many texture repeats; {worst}"
    );
}

#[test]
fn a_plane_passing_under_the_camera_renders() {
    // The quad runs from behind the camera (z = +50) to far in front.
    let mut s = Scene::new(
        Camera {
            position: Vec3::new(0.0, 1.0, 0.0),
            look_at: Vec3::new(0.0, 0.0, -2.0),
            up: Vec3::Y,
            fov_y: 90.0,
        },
        Output {
            width: 64,
            height: 64,
            ..Output::default()
        },
    );
    let m = s.add_material(Material::constant(Vec3::ONE));
    let quad = texkit::geometry::primitives::plane(100.0, 100.0);
    s.add_object(quad, m);
    let img = render(&s, Aov::Color, &|_, _| {}).unwrap();
    // Every pixel below the horizon is the plane's white, including the
    // bottom rows, which see the plane right under the camera.
    let horizon = 32.0 - 32.0 * (0.5f32).atan().tan(); // looking down 26.6 degrees
    for j in (horizon as u32 + 2)..64 {
        for i in 0..64 {
            assert_eq!(img.get(i, j), Rgba::WHITE, "pixel ({i}, {j})");
        }
    }
    assert_eq!(img.get(32, 0), Rgba::BLACK);
}

#[test]
fn output_is_the_same_for_any_thread_count() {
    let mut s = w1(Interp::Perspective);
    s.output.spp = 2;
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let a = one.install(|| render(&s, Aov::Uv, &|_, _| {}).unwrap());
    let b = render(&s, Aov::Uv, &|_, _| {}).unwrap();
    assert!(a == b);
}

#[test]
fn bad_scenes_are_clear_errors() {
    let err = |text: &str| {
        Scene::from_toml(text, Path::new("."))
            .unwrap_err()
            .to_string()
    };
    let unknown = W1.replace("fov_y = 60", "fov_y = 60\nzoom = 2");
    let e = err(&unknown);
    assert!(e.contains("zoom") && e.contains("line"), "{e}");
    let wrong = W1.replace("width = 256", "width = \"wide\"");
    let e = err(&wrong);
    assert!(e.contains("width") || e.contains("line 3"), "{e}");
    let e = err(&W1.replace("type = \"quad\"", "type = \"blob\""));
    assert!(e.contains("expected one of: quad, triangle"), "{e}");
    let e = err(&W1.replace("material = \"ground\"", "material = \"stone\""));
    assert!(e.contains("'stone'") && e.contains("ground"), "{e}");
    let e = err(&W1.replace("fov_y = 60", "fov_y = 200"));
    assert!(e.contains("fov_y"), "{e}");
    let e = err(&W1.replace("height = 256", "height = 256\nderivatives = \"fine\""));
    assert!(e.contains("'fine'") && e.contains("exact, quad"), "{e}");
    let e = err(&W1.replace("[-4000, 0, -1], [4000", "[-4000, 0, nan], [4000"));
    assert!(e.contains("NaN"), "{e}");
    let bombing = |params: &str| {
        W1.replace(
            "base_color = [1, 1, 1]",
            &format!("base_color = {{ solid = \"bombing\", {params} }}"),
        )
    };
    Scene::from_toml(&bombing("cell = 2, holes = true"), Path::new(".")).unwrap();
    let e = err(&bombing("density = 1.5"));
    assert!(e.contains("density") && e.contains("0 to 1"), "{e}");
    let e = err(&bombing("min_radius = 0.6, max_radius = 0.5"));
    assert!(e.contains("min_radius <= max_radius"), "{e}");
    let e = err(&bombing("radius = 1"));
    assert!(e.contains("radius"), "{e}");
    let e = err(&bombing("cell = 0"));
    assert!(e.contains("cell"), "{e}");
    let mut s = w1(Interp::Perspective);
    s.output.spp = 1000;
    assert!(render(&s, Aov::Color, &|_, _| {})
        .unwrap_err()
        .to_string()
        .contains("spp"));
    s.output.spp = 1;
    s.output.width = 1 << 20;
    assert!(render(&s, Aov::Color, &|_, _| {}).is_err());
    s.output.width = 40_000;
    s.output.height = 2;
    s.output.spp = 16;
    let e = render(&s, Aov::Color, &|_, _| {}).unwrap_err().to_string();
    assert!(e.contains("sub-pixels"), "{e}");
}

#[test]
fn solid_wood_is_evaluated_in_object_space() {
    // A unit-square quad in the plane z = 0, moved by a transform: the bands
    // follow the object's own x^2 + y^2, not the world position.
    let text = r#"
[output]
width = 64
height = 64
[camera]
position = [5, 0, 4]
look_at = [5, 0, 0]
fov_y = 30
[[materials]]
name = "wood"
base_color = { solid = "wood" }
[[objects]]
type = "quad"
material = "wood"
positions = [[-2, -2, 0], [2, -2, 0], [2, 2, 0], [-2, 2, 0]]
transform = { translate = [5, 0, 0] }
"#;
    let s = Scene::from_toml(text, Path::new(".")).unwrap();
    let img = render(&s, Aov::Color, &|_, _| {}).unwrap();
    let view = s.camera.view(64, 64).unwrap();
    let colors = texkit::procedural::solid::WOOD_COLORS;
    for (i, j) in [(32, 32), (40, 32), (50, 20), (10, 55)] {
        let d = view.ray(i as f64 + 0.5, j as f64 + 0.5);
        let t = -view.origin.z / d.z;
        let (x, y) = (view.origin.x + t * d.x - 5.0, view.origin.y + t * d.y);
        let band = ((x * x + y * y).floor() as usize) % 3;
        let c = img.get(i, j);
        assert_eq!(
            Vec3::new(c.r, c.g, c.b),
            colors[band],
            "pixel ({i}, {j}) at r^2 {}",
            x * x + y * y
        );
    }
    let bad = text.replace("{ solid = \"wood\" }", "{ solid = \"oak\" }");
    let e = Scene::from_toml(&bad, Path::new("."))
        .unwrap_err()
        .to_string();
    assert!(e.contains("wood, marble"), "{e}");
}

#[test]
fn probe_sees_what_the_renderer_draws() {
    let s = w1(Interp::Perspective);
    let (w, h) = (s.output.width, s.output.height);
    let uv = render(&s, Aov::Uv, &|_, _| {}).unwrap();
    let pixels: Vec<(u32, u32)> = (0..h)
        .step_by(7)
        .flat_map(|j| (0..w).step_by(13).map(move |i| (i, j)))
        .collect();
    let probes = texkit::render::probe(&s, &pixels).unwrap();
    for (&(i, j), p) in pixels.iter().zip(&probes) {
        let a = uv.get(i, j);
        match p {
            None => assert_eq!(a.a, 0.0, "pixel {i}, {j} is covered but probe sees nothing"),
            Some(c) => {
                assert_eq!((c.uv.x, c.uv.y), (a.r, a.g), "pixel {i}, {j}");
                // The derivatives match the analytic mapping's differences.
                if let (Some(l), Some(r)) = (
                    analytic_uv(&s.camera, w, h, i.saturating_sub(1), j),
                    analytic_uv(&s.camera, w, h, i + 1, j),
                ) {
                    if i > 0 && c.uv.length() < 100.0 {
                        let fd = ((r.0 - l.0) / 2.0) as f32;
                        assert!(
                            (c.dx.x - fd).abs() <= 1e-3 * fd.abs().max(1e-3),
                            "{i}, {j}: {} vs {fd}",
                            c.dx.x
                        );
                    }
                }
            }
        }
    }
    assert!(probes.iter().any(Option::is_none) && probes.iter().any(Option::is_some));
}

#[test]
fn holes_of_a_bombing_texture_show_the_surface_behind() {
    let text = r#"
[output]
width = 64
height = 64
background = [0, 0, 1]
[camera]
position = [0, 0, 3]
look_at = [0, 0, 0]
fov_y = 40
[[materials]]
name = "cheese"
base_color = { solid = "bombing", cell = 0.5, density = 1, min_radius = 0.3, max_radius = 0.4, holes = true, base = [1, 1, 0] }
[[materials]]
name = "red"
base_color = [1, 0, 0]
[[objects]]
type = "quad"
material = "cheese"
positions = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]
[[objects]]
type = "quad"
material = "red"
positions = [[-3, -3, -1], [3, -3, -1], [3, 3, -1], [-3, 3, -1]]
"#;
    let s = Scene::from_toml(text, Path::new(".")).unwrap();
    let img = render(&s, Aov::Color, &|_, _| {}).unwrap();
    let texkit::procedural::solid::Solid::Bombing(b) = (match s.materials[0].base_color.source {
        texkit::material::Source::Solid(x) => x,
        _ => unreachable!(),
    }) else {
        unreachable!()
    };
    let probes: Vec<(u32, u32)> = (4..60)
        .step_by(3)
        .flat_map(|j| (4..60).step_by(3).map(move |i| (i, j)))
        .collect();
    let (mut holes, mut solid) = (0, 0);
    for &(i, j) in &probes {
        // Where the pixel's ray meets the front quad (z = 0).
        let v = s.camera.view(64, 64).unwrap();
        let d = v.ray(f64::from(i) + 0.5, f64::from(j) + 0.5);
        let t = -v.origin.z / d.z;
        let p = v.origin + d * t;
        if p.x.abs() > 0.98 || p.y.abs() > 0.98 {
            continue;
        }
        let c = img.get(i, j);
        if b.containing(p).is_some() {
            holes += 1;
            assert_eq!(
                (c.r, c.g, c.b),
                (1.0, 0.0, 0.0),
                "pixel {i}, {j} in a hole shows the red quad"
            );
        } else {
            solid += 1;
            assert_eq!(
                (c.r, c.g, c.b),
                (1.0, 1.0, 0.0),
                "pixel {i}, {j} shows the cheese"
            );
        }
    }
    assert!(holes > 20 && solid > 20, "{holes} holes, {solid} solid");
}

#[test]
fn filtered_procedural_textures_alias_less_than_point_sampled_ones() {
    for (kind, tol) in [
        ("kind = \"checker\", size = 2", 0.5),
        ("kind = \"zone_plate\", k = 0.05", 0.8),
        ("kind = \"turbulence\", frequency = 0.5, octaves = 8", 0.8),
    ] {
        let scene = |antialias: bool| {
            let text = format!(
                r#"
[output]
width = 96
height = 64
[camera]
position = [0, 1, 0]
look_at = [0, 0.7920884, -0.9781476]
up = [0, 1, 0]
fov_y = 60
[[textures]]
name = "p"
procedural = {{ {kind}, antialias = {antialias} }}
space = "world"
[[materials]]
name = "m"
base_color = "p"
[[objects]]
type = "quad"
material = "m"
positions = [[-400, 0, -1], [400, 0, -1], [400, 0, -400], [-400, 0, -400]]
"#
            );
            Scene::from_toml(&text, Path::new(".")).unwrap()
        };
        let mut reference = scene(true);
        reference.output.spp = 4;
        let truth = texkit::render_reference(&reference, 32, &|_, _| {}).unwrap();
        let err = |antialias: bool| {
            let img = render(&scene(antialias), Aov::Color, &|_, _| {}).unwrap();
            texkit::metrics::rmse(&img, &truth).unwrap()
        };
        let (filtered, point) = (err(true), err(false));
        assert!(
            filtered < tol * point,
            "{kind}: RMSE {filtered} filtered, {point} point sampled"
        );
    }
    // Bad procedural keys name the problem.
    let bad = |p: &str| {
        let text = format!(
            "[output]\n[camera]\nposition = [0, 0, 1]\nlook_at = [0, 0, 0]\n[[textures]]\nname = \"p\"\nprocedural = {{ {p} }}\n"
        );
        Scene::from_toml(&text, Path::new("."))
            .unwrap_err()
            .to_string()
    };
    assert!(bad("kind = \"plaid\"").contains("expected one of: wood, marble, bombing, checker"));
    assert!(bad("kind = \"checker\", dimensions = 4").contains("2 or 3"));
    assert!(bad("kind = \"noise\", octaves = 99").contains("1 to 16"));
    assert!(bad("kind = \"checker\", size = -1").contains("positive"));
    assert!(bad("kind = \"checker\", stripes = 2").contains("stripes"));
    assert!(bad("kind = \"wood\", ring_width = -0.5").contains("ring_width"));
}

#[test]
fn texture_bombing_stamps_its_texture_from_a_scene_file() {
    let scene = |procedural: &str| {
        let text = format!(
            r#"
[output]
width = 64
height = 64
[camera]
position = [0, 0, 2.2]
look_at = [0, 0, 0]
fov_y = 60
[[textures]]
name = "red"
pattern = "checker"
size = 8
colors = [[1, 0, 0], [1, 0, 0]]
[[textures]]
name = "b"
procedural = {{ {procedural} }}
[[materials]]
name = "m"
base_color = "b"
[[objects]]
type = "quad"
material = "m"
positions = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]
"#
        );
        Scene::from_toml(&text, Path::new("."))
    };
    let s = scene("kind = \"texture_bombing\", texture = \"red\", cell = 0.25, base = [0, 0, 1]")
        .unwrap();
    let img = render(&s, Aov::Color, &|_, _| {}).unwrap();
    let texels = img.texels();
    let red = texels
        .iter()
        .filter(|c| (c.r, c.g, c.b) == (1.0, 0.0, 0.0))
        .count();
    let blue = texels
        .iter()
        .filter(|c| (c.r, c.g, c.b) == (0.0, 0.0, 1.0))
        .count();
    assert!(red > 200 && blue > 200, "{red} red, {blue} blue pixels");
    let e = scene("kind = \"texture_bombing\", texture = \"green\"")
        .unwrap_err()
        .to_string();
    assert!(e.contains("'green'") && e.contains("red"), "{e}");
    let e = scene("kind = \"texture_bombing\"").unwrap_err().to_string();
    assert!(e.contains("needs texture"), "{e}");
    let e = scene("kind = \"texture_bombing\", texture = \"red\", scale = 2")
        .unwrap_err()
        .to_string();
    assert!(e.contains("scale in (0, 1]"), "{e}");
}

/// The direct path (unlit, opaque, one raster or constant colour) equals
/// the general one: each scene is rendered both ways (`RenderPath`), with
/// every filter, wrap mode, LOD rule, uv transform and factor, both
/// interpolations and both derivative modes, with spp 2, a lit object in
/// front and a constant colour beside.
#[test]
fn the_direct_path_equals_the_general_one() {
    let scene = |filter: &str, wrap: &str, lod: &str, (interp, derivatives): (&str, &str)| {
        let text = format!(
            r#"
[output]
width = 96
height = 80
spp = 2
interp = "{interp}"
derivatives = "{derivatives}"
[camera]
position = [0, 1, 0]
look_at = [0.3, 0.7920884, -0.9781476]
up = [0, 1, 0]
fov_y = 60
[[textures]]
name = "t"
pattern = "test_card"
size = 64
filter = "{filter}"
wrap = "{wrap}"
lod = "{lod}"
[[materials]]
name = "ground"
base_color = {{ texture = "t", scale = [1.5, 0.75], rotate = 20, offset = [0.1, 0.3], factor = [0.9, 0.5, 1, 1] }}
[[materials]]
name = "flat"
base_color = [0.2, 0.4, 0.6]
[[materials]]
name = "lit"
base_color = "t"
lighting = "lambert"
[[lights]]
type = "directional"
direction = [0, -1, -1]
color = [1, 1, 1]
[[objects]]
type = "quad"
material = "ground"
positions = [[-400, 0, -1], [400, 0, -1], [400, 0, -400], [-400, 0, -400]]
uvs = [[-100, 0.25], [100, 0.25], [100, 100], [-100, 100]]
[[objects]]
type = "sphere"
material = "lit"
transform = {{ translate = [0.4, 0.6, -3], scale = 0.4 }}
[[objects]]
type = "cube"
material = "flat"
transform = {{ translate = [-0.8, 0.5, -3], scale = 0.3 }}
"#
        );
        Scene::from_toml(&text, Path::new(".")).unwrap()
    };
    for filter in ["nearest", "bilinear", "trilinear", "aniso", "ewa"] {
        for (wrap, lod, interp) in [
            ("repeat", "component", ("perspective", "exact")),
            ("clamp", "axis", ("perspective", "exact")),
            ("mirror", "diagonal", ("affine", "exact")),
            ("border", "component", ("perspective", "exact")),
            ("repeat", "major", ("perspective", "quad")),
            ("mirror", "component", ("affine", "quad")),
        ] {
            let s = scene(filter, wrap, lod, interp);
            let by = |path| {
                let options = RenderOptions::new(Aov::Color).with_path(path);
                texkit::render::render_with(&s, &options, &|_, _| {}).unwrap()
            };
            let (direct, general) = (by(RenderPath::Direct), by(RenderPath::General));
            // uv in f32 from planes re-based to each run of 32 sub-pixels is
            // a few ulps off the general path's f64 uv rounded once: up to
            // about 1e-3 texel here, at the test card's sharp edges. Nearest
            // then picks the neighbouring texel at a few pixels.
            let (mut worst, mut total, mut flips) = (0f32, 0f64, 0usize);
            for (a, b) in direct.texels().iter().zip(general.texels()) {
                let d = (a.to_vec4() - b.to_vec4()).abs().max_element();
                if d > 2e-3 && filter == "nearest" {
                    flips += 1;
                } else {
                    worst = worst.max(d);
                }
                total += f64::from(d);
            }
            let n = direct.texels().len();
            let mean = total / n as f64;
            assert!(
                worst < 2e-3 && mean < 1e-4 && flips * 200 < n,
                "{filter} {wrap} {lod} {interp:?}: {worst} {mean} {flips}"
            );
            // The scene is not trivially uniform.
            let first = direct.texels()[direct.texels().len() - 1];
            assert!(direct
                .texels()
                .iter()
                .any(|c| (c.to_vec4() - first.to_vec4()).length() > 0.1));
        }
    }
}

/// A render past its deadline stops with `TimeLimit` (the server frees
/// its slot this way); one within it equals the plain render.
#[test]
fn a_render_past_its_deadline_stops() {
    let scene = w1(Interp::Perspective);
    let past = std::time::Instant::now();
    let e = texkit::render_until(&scene, Aov::Color, past, &|_, _| {}).unwrap_err();
    assert!(matches!(e, texkit::Error::TimeLimit { .. }), "{e}");
    assert!(e.to_string().contains("time limit"), "{e}");
    let later = std::time::Instant::now() + std::time::Duration::from_secs(600);
    let img = texkit::render_until(&scene, Aov::Color, later, &|_, _| {}).unwrap();
    assert_eq!(img, render(&scene, Aov::Color, &|_, _| {}).unwrap());
}

#[test]
fn the_direct_path_is_refused_where_it_shades_nothing() {
    let s = Scene::from_toml(
        r#"
[output]
width = 8
height = 8
[camera]
position = [0, 0, 2]
look_at = [0, 0, 0]
[[materials]]
name = "lit"
base_color = [1, 1, 1]
lighting = "lambert"
[[objects]]
type = "quad"
material = "lit"
positions = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]
"#,
        Path::new("."),
    )
    .unwrap();
    let options = RenderOptions::new(Aov::Color).with_path(RenderPath::Direct);
    let e = texkit::render::render_with(&s, &options, &|_, _| {})
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("render path") && e.contains("auto or general"),
        "{e}"
    );
    assert_eq!(
        "general".parse::<RenderPath>().unwrap(),
        RenderPath::General
    );
    assert_eq!(RenderPath::Direct.to_string(), "direct");
}

#[test]
fn windows_of_a_frame_are_the_frame() {
    // A textured scene on both paths (a general-path material on the
    // second quad), cut at columns and rows off the tile grid.
    let text = format!(
        "{W1}\n[[textures]]\nname = \"c\"\npattern = \"test_card\"\nsize = 64\n\
         [[materials]]\nname = \"lit\"\nbase_color = \"c\"\n\
         [[objects]]\ntype = \"quad\"\nmaterial = \"lit\"\n\
         positions = [[-1, 0.2, -3], [1, 0.2, -3], [1, 1.2, -3], [-1, 1.2, -3]]\n\
         uvs = [[0, 0], [4, 0], [4, 4], [0, 4]]\n"
    );
    let scene = Scene::from_toml(&text, Path::new(".")).unwrap();
    let whole = render(&scene, Aov::Color, &|_, _| {}).unwrap();
    let cuts = [0, 45, 96, 200, 256];
    for (&y0, &y1) in cuts.iter().zip(&cuts[1..]) {
        for (&x0, &x1) in cuts.iter().zip(&cuts[1..]) {
            let w = texkit::Window { x0, y0, x1, y1 };
            let part = texkit::render_with(
                &scene,
                &RenderOptions::new(Aov::Color).with_window(w),
                &|_, _| {},
            )
            .unwrap();
            assert_eq!((part.width(), part.height()), (x1 - x0, y1 - y0));
            for y in y0..y1 {
                for x in x0..x1 {
                    assert_eq!(part.get(x - x0, y - y0), whole.get(x, y), "({x}, {y})");
                }
            }
        }
    }
    let bad = texkit::Window {
        x0: 10,
        y0: 0,
        x1: 300,
        y1: 5,
    };
    let e = texkit::render_with(
        &scene,
        &RenderOptions::new(Aov::Color).with_window(bad),
        &|_, _| {},
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("inside the 256 x 256 frame"), "{e}");
}
