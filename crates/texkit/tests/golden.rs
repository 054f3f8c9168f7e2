//! Golden images: the gallery's scenes rendered small and compared with
//! checked-in renders (linear-light RMSE under a tolerance), so a change
//! that alters what the figures show is noticed. `TEXKIT_BLESS=1 cargo test
//! --test golden` rewrites them after a deliberate change.

use std::path::{Path, PathBuf};

use texkit::glam::Vec4;
use texkit::{render, Aov, ColorSpace, Filter, Image, Interp, Rgba, Scene};

const SIZE: u32 = 64;

fn scene(text: &str) -> Scene {
    let mut s = Scene::from_toml(text, Path::new(".")).unwrap();
    texkit::render::bake_environments(&mut s).unwrap();
    s.output.width = SIZE;
    s.output.height = SIZE;
    s
}

fn golden(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(format!("{name}.png"))
}

fn check(name: &str, img: &Image<Rgba>) {
    let path = golden(name);
    if std::env::var_os("TEXKIT_BLESS").is_some() {
        img.save_png(&path, ColorSpace::Srgb).unwrap();
        return;
    }
    let want = Image::load(&path, ColorSpace::Srgb)
        .unwrap_or_else(|e| panic!("{e}; run with TEXKIT_BLESS=1 to create it"));
    assert_eq!(
        (want.width(), want.height()),
        (img.width(), img.height()),
        "{name}"
    );
    let mut sum = 0.0f64;
    for (a, b) in img.texels().iter().zip(want.texels()) {
        // The golden holds 8-bit values: compare what it can store.
        let d = a.to_vec4().clamp(Vec4::ZERO, Vec4::ONE) - b.to_vec4();
        sum += f64::from(d.truncate().length_squared());
    }
    let rmse = (sum / (3.0 * img.texels().len() as f64)).sqrt();
    // 8-bit storage of the golden alone accounts for about 0.002.
    assert!(
        rmse < 0.01,
        "{name}: RMSE {rmse} against {}",
        path.display()
    );
}

/// Linear-light RMSE of the colour channels of `a` against `b`.
fn rmse(a: &Image<Rgba>, b: &Image<Rgba>) -> f64 {
    let sum: f64 = a
        .texels()
        .iter()
        .zip(b.texels())
        .map(|(x, y)| f64::from((x.to_vec4() - y.to_vec4()).truncate().length_squared()))
        .sum();
    (sum / (3.0 * a.texels().len() as f64)).sqrt()
}

/// W1 (`scenes/w1.toml`) at 96 x 96, trilinear, with the derivatives asked for.
fn w1_small(derivatives: texkit::Derivatives) -> Image<Rgba> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/w1.toml");
    let mut s = Scene::load(path).unwrap();
    (s.output.width, s.output.height) = (96, 96);
    s.output.derivatives = derivatives;
    render(&s, Aov::Color, &|_, _| {}).unwrap()
}

/// The quad-derivative render of W1 has a golden of its own, in float
/// (quad and exact differ by about 0.002 RMSE, under what an 8-bit golden
/// resolves), and its tolerance tells the two modes apart.
#[test]
fn w1_with_quad_derivatives_matches_its_golden() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/w1_trilinear_quad.exr");
    let quad = w1_small(texkit::Derivatives::Quad);
    if std::env::var_os("TEXKIT_BLESS").is_some() {
        quad.save(&path, ColorSpace::Linear).unwrap();
        return;
    }
    let want = Image::load(&path, ColorSpace::Linear)
        .unwrap_or_else(|e| panic!("{e}; run with TEXKIT_BLESS=1 to create it"));
    let e = rmse(&quad, &want);
    assert!(e < 1e-4, "RMSE {e} against {}", path.display());
    let exact = rmse(&w1_small(texkit::Derivatives::Exact), &want);
    assert!(
        exact > 1e-3,
        "exact derivatives are {exact} from the quad golden"
    );
}

fn with_filter(mut s: Scene, f: Filter) -> Scene {
    for t in &mut s.textures {
        *t = t.clone().with_filter(f);
    }
    s
}

#[test]
fn gallery_scenes_match_their_golden_images() {
    let fig18 = include_str!("../../../scenes/fig18_affine_perspective.toml");
    let fig19 = include_str!("../../../scenes/fig19_sphere_pole.toml");
    let mut affine = scene(fig18);
    affine.output.interp = Interp::Affine;
    let cases = [
        ("fig18_affine", affine),
        ("fig18_perspective", scene(fig18)),
        ("fig19_nearest", with_filter(scene(fig19), Filter::Nearest)),
        ("fig19_trilinear", scene(fig19)),
        ("fig19_aniso", with_filter(scene(fig19), Filter::Aniso)),
        ("fig19_ewa", with_filter(scene(fig19), Filter::Ewa)),
        ("fig19_sat", with_filter(scene(fig19), Filter::Sat)),
        (
            "fig20_convolve",
            with_filter(
                scene(include_str!("../../../scenes/fig20_footprint.toml")),
                Filter::Convolve,
            ),
        ),
        (
            "fig05_triangle",
            scene(include_str!("../../../scenes/fig05_triangle.toml")),
        ),
        (
            "fig06_patch",
            scene(include_str!("../../../scenes/fig06_patch.toml")),
        ),
        (
            "fig08_bombing",
            scene(include_str!("../../../scenes/fig08_bombing.toml")),
        ),
        (
            "fig07_pyramid",
            scene(include_str!("../../../scenes/fig07_pyramid.toml")),
        ),
        (
            "fig12_bump_sphere",
            scene(include_str!("../../../scenes/fig12_bump_sphere.toml")),
        ),
        (
            "fig13_horizon",
            scene(include_str!("../../../scenes/fig13_horizon_cylinders.toml")),
        ),
        (
            "fig15_relief_wall",
            scene(include_str!("../../../scenes/fig15_relief_wall.toml")),
        ),
        (
            "fig09_reflection",
            scene(include_str!("../../../scenes/fig09_reflection.toml")),
        ),
    ];
    for (name, s) in cases {
        check(name, &render(&s, Aov::Color, &|_, _| {}).unwrap());
    }
}

#[test]
fn the_tolerance_tells_affine_from_perspective() {
    let a = Image::load(golden("fig18_affine"), ColorSpace::Srgb).unwrap();
    let p = Image::load(golden("fig18_perspective"), ColorSpace::Srgb).unwrap();
    assert!(rmse(&a, &p) > 0.05);
}
