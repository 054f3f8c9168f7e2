//! Surface detail: bump, normal, horizon, parallax and relief mapping,
//! against analytic results and displaced geometry.

use glam::{Vec2, Vec3};
use texkit::surface::height::Heights;
use texkit::surface::{normal_map, parallax, relief, DetailKind, HorizonMap};
use texkit::texture::WrapMode;
use texkit::{render, Aov, Filter, Image, Rgba, Scene, Texture2D};

fn no_progress(_: usize, _: usize) {}

/// A lit quad in the xz plane, 2 x 2, uv over it once, seen from `eye`,
/// whose material has `detail` keys; the height texture "h" is set after.
fn quad_scene(eye: Vec3, detail: &str, shadows: bool, size: u32) -> Scene {
    Scene::from_toml(
        &format!(
            r#"
            [output]
            width = {size}
            height = {size}
            shadows = {shadows}
            [camera]
            position = [{}, {}, {}]
            look_at = [0, 0, 0]
            fov_y = 40
            [[textures]]
            name = "h"
            pattern = "checker"
            size = 4
            srgb = false
            [[materials]]
            name = "m"
            base_color = [0.8, 0.8, 0.8]
            lighting = "lambert"
            height = "h"
            {detail}
            [[objects]]
            type = "quad"
            material = "m"
            positions = [[-1, 0, 1], [1, 0, 1], [1, 0, -1], [-1, 0, -1]]
            uvs = [[0, 1], [1, 1], [1, 0], [0, 0]]
            [[lights]]
            type = "ambient"
            color = [0.1, 0.1, 0.1]
            [[lights]]
            type = "directional"
            direction = [-1, -0.35, 0.2]
            color = [1, 1, 1]
            "#,
            eye.x, eye.y, eye.z
        ),
        std::path::Path::new("."),
    )
    .unwrap()
}

fn height_texture(size: u32, wrap: WrapMode, f: impl Fn(f32, f32) -> f32) -> Texture2D {
    let img = Image::from_fn(size, size, |x, y| {
        let h = f(
            (x as f32 + 0.5) / size as f32,
            (y as f32 + 0.5) / size as f32,
        );
        Rgba::new(h, h, h, 1.0)
    })
    .unwrap();
    Texture2D::from_image(img)
        .unwrap()
        .with_wrap(wrap)
        .with_filter(Filter::Trilinear)
}

fn rmse(a: &Image<Rgba>, b: &Image<Rgba>) -> f32 {
    let sum: f32 = a
        .texels()
        .iter()
        .zip(b.texels())
        .map(|(x, y)| (x.to_vec4() - y.to_vec4()).truncate().length_squared() / 3.0)
        .sum();
    (sum / a.texels().len() as f32).sqrt()
}

fn sine(u: f32, v: f32) -> f32 {
    0.5 + 0.5 * (std::f32::consts::TAU * 2.0 * u).sin() * (std::f32::consts::TAU * v).cos()
}

#[test]
fn flat_heights_change_nothing() {
    let eye = Vec3::new(0.3, 1.5, 1.8);
    let mut plain = quad_scene(eye, "detail = \"none\"", false, 48);
    plain.textures[0] = height_texture(16, WrapMode::Repeat, |_, _| 1.0);
    let want = render(&plain, Aov::Color, &no_progress).unwrap();
    for kind in ["bump", "parallax", "pom", "relief"] {
        let mut s = quad_scene(eye, &format!("detail = \"{kind}\""), false, 48);
        s.textures[0] = height_texture(16, WrapMode::Repeat, |_, _| 1.0);
        let got = render(&s, Aov::Color, &no_progress).unwrap();
        assert!(rmse(&got, &want) < 1e-5, "{kind}: {}", rmse(&got, &want));
    }
    // Zero depth is the identity for every technique, whatever the heights.
    for kind in ["bump", "parallax", "pom", "relief", "displace"] {
        let mut s = quad_scene(
            eye,
            &format!("detail = \"{kind}\"\nheight_scale = 0"),
            false,
            48,
        );
        s.textures[0] = height_texture(16, WrapMode::Repeat, sine);
        let got = render(&s, Aov::Color, &no_progress).unwrap();
        assert!(rmse(&got, &want) < 1e-4, "{kind}: {}", rmse(&got, &want));
    }
}

#[test]
fn bump_normal_of_a_sine_is_the_analytic_normal() {
    // z = k h(u, v) over the quad: p(u, v) = (2u - 1, k S h, 2v - 1), S = 2.
    let tex = height_texture(512, WrapMode::Repeat, sine);
    let k = 0.05;
    let (pu, pv) = (Vec3::new(2.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 2.0));
    let frame = texkit::surface::Frame::from_tangents(pu, pv, Vec3::Y).unwrap();
    let h = Heights {
        texture: &tex,
        dx: Vec2::ZERO,
        dy: Vec2::ZERO,
    };
    let tau = std::f32::consts::TAU;
    for &(u, v) in &[(0.1, 0.2), (0.37, 0.81), (0.6, 0.05), (0.9, 0.5)] {
        let got = texkit::surface::bump::bumped(
            &frame,
            k,
            texkit::surface::bump::gradient(&h, Vec2::new(u, v)),
        );
        let hu = 0.5 * tau * 2.0 * (tau * 2.0 * u).cos() * (tau * v).cos();
        let hv = -0.5 * tau * (tau * 2.0 * u).sin() * (tau * v).sin();
        // dp/du = (2, 2 k hu, 0), dp/dv = (0, 2 k hv, 2); n = dp/dv x dp/du.
        let want = Vec3::new(0.0, 2.0 * k * hv, 2.0)
            .cross(Vec3::new(2.0, 2.0 * k * hu, 0.0))
            .normalize();
        assert!((got - want).length() < 2e-3, "({u}, {v}): {got} vs {want}");
    }
}

#[test]
fn relief_converges_to_the_exact_intersection() {
    // A ramp h = u: the depth map is d = k (1 - u). A ray entering at uv0
    // with slope s per unit depth meets it where t = k (1 - (u0 - s t)).
    let tex = height_texture(1024, WrapMode::Clamp, |u, _| u).with_filter(Filter::Bilinear);
    let h = Heights {
        texture: &tex,
        dx: Vec2::ZERO,
        dy: Vec2::ZERO,
    };
    let k = 0.1;
    let (uv0, view) = (Vec2::new(0.7, 0.5), Vec3::new(-0.8, 0.0, 0.5));
    let s = -view.x / view.z; // du per unit depth along the ray (u grows)
                              // t = k (1 - u0 - s t)  =>  t = k (1 - u0) / (1 + k s)... with u = u0 + s t.
    let exact = k * (1.0 - uv0.x) / (1.0 + k * s);
    let mut last = f32::INFINITY;
    for (linear, binary) in [(4, 0), (8, 2), (16, 6), (32, 10)] {
        let hit = relief::search(&h, uv0, view, k, linear, binary, None);
        let err = (hit.depth - exact).abs();
        assert!(err <= last + 1e-6, "{linear}/{binary}: {err} after {last}");
        last = err;
    }
    assert!(last < 1e-4, "{last}");
    // Parallax occlusion interpolates linearly: exact on a ramp.
    let (_, t) = parallax::occlusion(&h, uv0, view, k, 8);
    assert!((t - exact).abs() < 1e-3, "{t} vs {exact}");
}

#[test]
fn normal_map_from_heights_matches_bump_mapping() {
    let eye = Vec3::new(0.3, 1.5, 1.8);
    let heights = height_texture(128, WrapMode::Repeat, sine);
    let mut bump = quad_scene(eye, "detail = \"bump\"\nheight_scale = 0.03", false, 64);
    bump.textures[0] = heights.clone();
    let normals =
        normal_map::from_height(&heights.mipmap().level(0), 0.03, heights.wrap()).unwrap();
    let mut mapped = bump.clone();
    let t = mapped.add_texture(
        Texture2D::from_image(normals)
            .unwrap()
            .with_filter(Filter::Trilinear),
    );
    mapped.materials[0].detail.kind = DetailKind::Normal;
    mapped.materials[0].detail.normal_map = Some(t);
    let (a, b) = (
        render(&bump, Aov::Color, &no_progress).unwrap(),
        render(&mapped, Aov::Color, &no_progress).unwrap(),
    );
    let mut flat = bump.clone();
    flat.materials[0].detail.kind = DetailKind::None;
    let c = render(&flat, Aov::Color, &no_progress).unwrap();
    // The same shading, and not by being flat.
    assert!(
        rmse(&a, &b) < 0.01 && rmse(&a, &c) > 0.03,
        "{} {}",
        rmse(&a, &b),
        rmse(&a, &c)
    );
}

/// A field of bumps with a grazing light, seen from above (so that the
/// displaced geometry's parallax does not dominate), in three renders: bump
/// only, horizon mapping, and displaced geometry with shadow rays.
fn grazing(kind: &str, shadows: bool) -> Image<Rgba> {
    let eye = Vec3::new(0.0, 100.0, 1.5);
    let mut s = quad_scene(
        eye,
        &format!("detail = \"{kind}\"\nheight_scale = 0.06"),
        shadows,
        96,
    );
    // Nearly orthographic: from far away with a narrow field of view.
    s.camera.fov_y = 1.2;
    s.textures[0] = height_texture(128, WrapMode::Repeat, |u, v| {
        let (x, y) = ((u * 4.0).fract() - 0.5, (v * 4.0).fract() - 0.5);
        (1.0 - (x * x + y * y) * 8.0).max(0.0)
    });
    if kind == "horizon" {
        // The file's map was made of the placeholder heights.
        s.horizon_maps[0] = HorizonMap::build(&s.textures[0], 0.06).unwrap();
    }
    render(&s, Aov::Color, &no_progress).unwrap()
}

#[test]
fn horizon_shadows_agree_with_displaced_geometry() {
    let truth = grazing("displace", true);
    let (bump, horizon) = (grazing("bump", false), grazing("horizon", false));
    let (b, h) = (rmse(&bump, &truth), rmse(&horizon, &truth));
    // Measured: 0.061 against 0.090.
    assert!(h < 0.75 * b && h < 0.07, "horizon {h} vs bump {b}");
}

#[test]
fn relief_beats_parallax_at_grazing_angles() {
    let eye = Vec3::new(0.0, 0.45, 2.2);
    let scene = |kind: &str| {
        let mut s = quad_scene(
            eye,
            &format!("detail = \"{kind}\"\nheight_scale = 0.05\nself_shadow = false"),
            false,
            96,
        );
        s.textures[0] = height_texture(128, WrapMode::Repeat, |u, v| {
            texkit::procedural::pattern::bricks(u, v, &texkit::procedural::noise::Noise::improved())
        });
        s
    };
    let truth = render(&scene("displace"), Aov::Color, &no_progress).unwrap();
    let err = |kind: &str| {
        rmse(
            &render(&scene(kind), Aov::Color, &no_progress).unwrap(),
            &truth,
        )
    };
    let (p, r, pom) = (err("parallax"), err("relief"), err("pom"));
    assert!(
        r < 0.8 * p && pom < p,
        "relief {r}, pom {pom}, parallax {p}"
    );
}

#[test]
fn detail_errors_name_the_problem() {
    let err = |detail: &str| {
        Scene::from_toml(
            &format!(
                "[camera]\nposition = [0, 0, 1]\nlook_at = [0, 0, 0]\n[[textures]]\nname = \"h\"\npattern = \"bricks\"\nsize = 8\n[[materials]]\nname = \"m\"\nbase_color = [1, 1, 1]\n{detail}\n"
            ),
            std::path::Path::new("."),
        )
        .unwrap_err()
        .to_string()
    };
    assert!(err("detail = \"bumpy\"").contains("expected one of: none, bump, normal"));
    assert!(err("detail = \"relief\"").contains("needs a height texture"));
    assert!(err("detail = \"normal\"\nheight = \"h\"").contains("normal_map"));
    assert!(err("height = \"h\"\nsteps = { linear = 0 }").contains("linear steps 0"));
    assert!(err("height = \"h\"\nheight_scale = -1").contains("height_scale"));
    assert!(err("height = \"nope\"").contains("'nope'"));
}

#[test]
fn horizon_visibility_is_the_exact_ray_march() {
    // Along a row through a field of bumps, a light 19 degrees up along +u:
    // the map's visibility against marching the analytic height field.
    let f = |u: f32, v: f32| {
        let (x, y) = (
            (u * 4.0).rem_euclid(1.0) - 0.5,
            (v * 4.0).rem_euclid(1.0) - 0.5,
        );
        (1.0 - (x * x + y * y) * 8.0).max(0.0)
    };
    let k = 0.06;
    let map = HorizonMap::build(&height_texture(128, WrapMode::Repeat, f), k).unwrap();
    let e = 19f32.to_radians();
    let mut wrong = 0;
    for i in 0..256 {
        let u = (i as f32 + 0.5) / 256.0;
        let shadowed = (1..4000).any(|j| {
            let d = j as f32 * 2.5e-4;
            k * f(u + d, 0.125) > k * f(u, 0.125) + d * e.tan()
        });
        let vis = map.visibility(
            texkit::TexCoord::point(u, 0.125),
            Vec3::new(e.cos(), 0.0, e.sin()),
        );
        if (vis > 0.5) == shadowed {
            wrong += 1;
        }
    }
    // Only texels at a shadow's edge may differ.
    assert!(wrong <= 8, "{wrong} of 256");
}
