//! Environment maps: mappings, seams, conversions, irradiance.

use glam::Vec3;
use texkit::envmap::irradiance::{exact_irradiance, sh9_error, sphere_directions, Sh9};
use texkit::envmap::{EnvCoord, EnvKind, EnvironmentMap, FALLBACK};
use texkit::{Filter, Image, Rgba};

const KINDS: [EnvKind; 4] = [
    EnvKind::Sphere,
    EnvKind::Cube,
    EnvKind::Cylinder,
    EnvKind::LatLong,
];

/// A smooth sky: colour varies with every component of the direction.
fn sky(d: Vec3) -> Rgba {
    let d = d.normalize();
    Rgba::new(0.5 + 0.4 * d.x, 0.5 + 0.4 * d.y, 0.5 + 0.4 * d.z, 1.0)
}

fn angle(a: Vec3, b: Vec3) -> f32 {
    a.normalize().dot(b.normalize()).clamp(-1.0, 1.0).acos()
}

/// Directions that each map covers (the cylinder: within +-45 degrees).
fn directions(kind: EnvKind) -> Vec<Vec3> {
    sphere_directions(4000)
        .into_iter()
        .filter(|d| match kind {
            EnvKind::Cylinder => d.y.abs() < 0.7,
            // The sphere map's rim is one point: stay off it.
            EnvKind::Sphere => d.z > -0.95,
            _ => true,
        })
        .collect()
}

#[test]
fn direction_coordinate_round_trips() {
    for kind in KINDS {
        let env = EnvironmentMap::from_fn(kind, 64, sky).unwrap();
        let mut worst = 0f32;
        for d in directions(kind) {
            let (face, uv) = env.coord(d).unwrap();
            let back = env.direction(face, uv).unwrap();
            worst = worst.max(angle(d, back));
        }
        // A texel of a 256-texel map spans about 0.012 rad.
        assert!(worst < 1e-3, "{kind}: worst round trip {worst} rad");
    }
}

#[test]
fn uv_derivatives_are_the_mappings_jacobian() {
    // The lookup's analytic derivatives against central differences.
    for kind in KINDS {
        let env = EnvironmentMap::from_fn(kind, 64, sky).unwrap();
        for d in directions(kind).into_iter().step_by(37) {
            let t = d.any_orthonormal_vector() * 0.3 + d.cross(Vec3::Y) * 0.2;
            let h = 2e-3;
            let (f0, a) = env.coord(d - t * h).unwrap();
            let (f1, b) = env.coord(d + t * h).unwrap();
            // Skip lookups across a cube edge or the panorama's seam.
            if f0 != f1 || (b - a).abs().max_element() > 0.1 {
                continue;
            }
            let numeric = (b - a) / (2.0 * h);
            let c = EnvCoord {
                dir: d * 3.0,
                dx: t * 3.0,
                dy: -t * 6.0,
            };
            let (_, tc) = env.tex_coord(&c).unwrap();
            let scale = numeric.abs().max_element().max(0.05);
            assert!(
                (numeric - tc.dx).abs().max_element() < 0.01 * scale
                    && (numeric * -2.0 - tc.dy).abs().max_element() < 0.02 * scale,
                "{kind} at {d}: {numeric} vs {} {}",
                tc.dx,
                tc.dy
            );
        }
    }
}

/// A colour for each cube face, in storage order.
const FACE_COLOURS: [Vec3; 6] = [
    Vec3::new(1.0, 0.0, 0.0),
    Vec3::new(0.0, 1.0, 0.0),
    Vec3::new(0.0, 0.0, 1.0),
    Vec3::new(1.0, 1.0, 0.0),
    Vec3::new(0.0, 1.0, 1.0),
    Vec3::new(1.0, 0.0, 1.0),
];

/// The cube face a direction points at, in storage order (+x, -x, +y,
/// -y, +z, -z; ties to x, then y), written here from OpenGL's rule.
fn face_index(d: Vec3) -> usize {
    let a = d.abs();
    if a.x >= a.y && a.x >= a.z {
        usize::from(d.x < 0.0)
    } else if a.y >= a.z {
        2 + usize::from(d.y < 0.0)
    } else {
        4 + usize::from(d.z < 0.0)
    }
}

#[test]
fn cube_lookup_on_an_edge_is_the_average_of_both_faces() {
    let colours = FACE_COLOURS;
    let face_colour = |d: Vec3| {
        let c = colours[face_index(d)];
        Rgba::new(c.x, c.y, c.z, 1.0)
    };
    for filter in [Filter::Bilinear, Filter::Trilinear] {
        let env = EnvironmentMap::from_fn(EnvKind::Cube, 16, face_colour)
            .unwrap()
            .with_filter(filter)
            .unwrap();
        // Each of the twelve edges, at a point away from the corners.
        let edges = [
            (Vec3::new(1.0, 0.3, 1.0), 0, 4),
            (Vec3::new(1.0, 0.3, -1.0), 0, 5),
            (Vec3::new(-1.0, 0.3, 1.0), 1, 4),
            (Vec3::new(-1.0, -0.2, -1.0), 1, 5),
            (Vec3::new(1.0, 1.0, 0.4), 0, 2),
            (Vec3::new(-1.0, 1.0, 0.4), 1, 2),
            (Vec3::new(0.3, 1.0, 1.0), 2, 4),
            (Vec3::new(0.3, 1.0, -1.0), 2, 5),
            (Vec3::new(1.0, -1.0, 0.4), 0, 3),
            (Vec3::new(-1.0, -1.0, -0.4), 1, 3),
            (Vec3::new(0.3, -1.0, 1.0), 3, 4),
            (Vec3::new(-0.3, -1.0, -1.0), 3, 5),
        ];
        for (d, a, b) in edges {
            let got = env.sample(EnvCoord::point(d)).to_vec4().truncate();
            let want = (colours[a] + colours[b]) * 0.5;
            assert!(
                (got - want).abs().max_element() < 1e-5,
                "{filter} {d}: {got} vs {want}"
            );
        }
    }
}

#[test]
fn cube_lookup_at_a_corner_is_the_mean_of_its_three_faces() {
    // Faces of one colour each: at each of the eight corners a bilinear
    // lookup reads one texel of each of the three faces that meet there,
    // and the missing fourth texel of its 2 x 2 is their mean.
    let colours = FACE_COLOURS;
    let env = EnvironmentMap::from_fn(EnvKind::Cube, 8, |d| {
        let c = colours[face_index(d)];
        Rgba::new(c.x, c.y, c.z, 1.0)
    })
    .unwrap()
    .with_filter(Filter::Bilinear)
    .unwrap();
    for corner in 0..8u32 {
        let s = |bit: u32| if corner >> bit & 1 == 1 { -1.0 } else { 1.0 };
        let d = Vec3::new(s(0), s(1), s(2));
        let want = (colours[usize::from(d.x < 0.0)]
            + colours[2 + usize::from(d.y < 0.0)]
            + colours[4 + usize::from(d.z < 0.0)])
            / 3.0;
        // The corner itself and points just inside it on each face.
        for p in [
            d,
            d * Vec3::new(1.0, 0.9999, 0.9999),
            d * Vec3::new(0.9999, 1.0, 0.9999),
        ] {
            let got = env.sample(EnvCoord::point(p)).to_vec4().truncate();
            assert!(
                (got - want).abs().max_element() < 1e-3,
                "{p}: {got} vs {want}"
            );
        }
    }
}

#[test]
fn cube_lookups_are_continuous_across_faces() {
    let env = EnvironmentMap::from_fn(EnvKind::Cube, 8, |d| {
        let d = d.normalize();
        Rgba::new((3.0 * d.x).sin(), (5.0 * d.y).cos(), d.z, 1.0)
    })
    .unwrap()
    .with_filter(Filter::Trilinear)
    .unwrap();
    for d in sphere_directions(2000) {
        let e = 1e-5;
        let t = d.any_orthonormal_vector();
        let (a, b) = (
            env.sample(EnvCoord::point(d - t * e)),
            env.sample(EnvCoord::point(d + t * e)),
        );
        assert!(
            (a.to_vec4() - b.to_vec4()).abs().max_element() < 1e-2,
            "{d}: {a:?} vs {b:?}"
        );
    }
}

fn rmse_against(env: &EnvironmentMap, f: impl Fn(Vec3) -> Rgba, dirs: &[Vec3]) -> f32 {
    let sum: f32 = dirs
        .iter()
        .map(|&d| {
            let got = env.sample(EnvCoord::point(d)).to_vec4();
            (got - f(d).to_vec4()).truncate().length_squared() / 3.0
        })
        .sum();
    (sum / dirs.len() as f32).sqrt()
}

#[test]
fn sphere_to_cube_to_sphere() {
    let sphere = EnvironmentMap::from_fn(EnvKind::Sphere, 256, sky).unwrap();
    let cube = sphere.convert(EnvKind::Cube, 96).unwrap();
    let back = cube.convert(EnvKind::Sphere, 256).unwrap();
    let dirs: Vec<Vec3> = directions(EnvKind::Sphere)
        .into_iter()
        .filter(|d| d.z > -0.5)
        .collect();
    let (a, b, c) = (
        rmse_against(&sphere, sky, &dirs),
        rmse_against(&cube, sky, &dirs),
        rmse_against(&back, sky, &dirs),
    );
    assert!(
        a < 2e-3 && b < 3e-3 && c < 4e-3,
        "sphere {a}, cube {b}, back {c}"
    );
    // Every kind converts to every other with the same small error.
    for from in KINDS {
        let src = EnvironmentMap::from_fn(from, 96, sky).unwrap();
        for to in KINDS {
            let dst = src.convert(to, 96).unwrap();
            assert_eq!(dst.kind(), to);
            let e = rmse_against(
                &dst,
                sky,
                &directions(to)
                    .into_iter()
                    .filter(|d| d.y.abs() < 0.6 && d.z > -0.5)
                    .collect::<Vec<_>>(),
            );
            assert!(e < 1e-2, "{from} -> {to}: {e}");
        }
    }
}

#[test]
fn constant_environment_irradiance_is_pi_times_radiance() {
    for kind in KINDS {
        let env = EnvironmentMap::from_fn(kind, 32, |_| Rgba::new(0.5, 1.0, 2.0, 1.0)).unwrap();
        let sh = Sh9::of(&env);
        for n in sphere_directions(50) {
            let want = Vec3::new(0.5, 1.0, 2.0) * std::f32::consts::PI;
            let e = exact_irradiance(&env, &[n])[0];
            assert!(
                (e - want).abs().max_element() < 2e-3 * want.max_element(),
                "{kind} exact {e}"
            );
            let s = sh.irradiance(n);
            assert!(
                (s - want).abs().max_element() < 2e-3 * want.max_element(),
                "{kind} sh9 {s}"
            );
        }
    }
}

#[test]
fn sh9_irradiance_within_the_papers_bounds() {
    let normals = sphere_directions(2000);
    // A sky gradient: bright zenith, darker horizon, dim ground.
    let gradient = EnvironmentMap::from_fn(EnvKind::LatLong, 128, |d| {
        let s = if d.y > 0.0 {
            0.3 + 0.7 * d.y
        } else {
            0.1 + 0.05 * d.y
        };
        Rgba::new(0.6 * s, 0.8 * s, s, 1.0)
    })
    .unwrap();
    let e = sh9_error(&gradient, &normals);
    assert!(e.mean < 0.01 && e.max < 0.05, "sky gradient: {e:?}");
    // A single bright disc (a sun of 15 degrees radius) on dim surroundings.
    let sun = Vec3::new(0.3, 0.8, -0.5).normalize();
    let disc = EnvironmentMap::from_fn(EnvKind::LatLong, 256, |d| {
        let v = if d.dot(sun) > 15f32.to_radians().cos() {
            20.0
        } else {
            0.2
        };
        Rgba::new(v, v, v, 1.0)
    })
    .unwrap();
    let e = sh9_error(&disc, &normals);
    assert!(e.mean < 0.03 && e.max < 0.09, "bright disc: {e:?}");
}

#[test]
fn bad_input_is_an_error_or_the_fallback() {
    let img = |w, h| Image::new(w, h, Rgba::new(1.0, 1.0, 1.0, 1.0)).unwrap();
    let msg = |r: texkit::Result<EnvironmentMap>| r.unwrap_err().to_string();
    assert!(msg(EnvironmentMap::from_image(img(8, 6), EnvKind::Sphere)).contains("square"));
    assert!(msg(EnvironmentMap::from_image(img(8, 6), EnvKind::LatLong)).contains("2 : 1"));
    assert!(msg(EnvironmentMap::from_image(img(8, 8), EnvKind::Cube)).contains("4N x 3N"));
    assert!(msg(EnvironmentMap::from_fn(EnvKind::Cube, 0, sky)).contains("size"));
    let cube = EnvironmentMap::from_fn(EnvKind::Cube, 4, sky).unwrap();
    assert!(cube
        .clone()
        .with_filter(Filter::Ewa)
        .unwrap_err()
        .to_string()
        .contains("aniso"));
    for env in [
        cube,
        EnvironmentMap::from_fn(EnvKind::LatLong, 4, sky).unwrap(),
    ] {
        for d in [Vec3::ZERO, Vec3::NAN, Vec3::new(f32::INFINITY, 0.0, 0.0)] {
            assert_eq!(env.sample(EnvCoord::point(d)), FALLBACK);
        }
        // NaN derivatives count as zero.
        let c = EnvCoord {
            dir: Vec3::X,
            dx: Vec3::NAN,
            dy: Vec3::INFINITY,
        };
        assert_eq!(env.sample(c), env.sample(EnvCoord::point(Vec3::X)));
    }
}

#[test]
fn cube_cross_round_trip() {
    let env = EnvironmentMap::from_fn(EnvKind::Cube, 8, sky).unwrap();
    let cross = env.to_image();
    assert_eq!((cross.width(), cross.height()), (32, 24));
    let again = EnvironmentMap::from_image(cross.clone(), EnvKind::Cube).unwrap();
    assert_eq!(again.to_image().texels(), cross.texels());
    // The cross's centre cell is -z, upright: its top row looks up.
    let top = cross.get(8 + 4, 8);
    let bottom = cross.get(8 + 4, 15);
    assert!(top.g > bottom.g);
    assert!((cross.get(12, 12).b - (0.5 - 0.4 * 0.99)).abs() < 0.05);
}

fn scene(text: &str) -> texkit::Scene {
    let mut s = texkit::Scene::from_toml(text, std::path::Path::new(".")).unwrap();
    texkit::render::bake_environments(&mut s).unwrap();
    s
}

fn no_progress(_: usize, _: usize) {}

/// A sphere seen from (0, 0, 4) whose material (`material`: its keys) reads
/// environment "e", then set to `env`.
fn sphere_in(env: EnvironmentMap, material: &str, size: u32) -> texkit::Scene {
    let mut s = scene(&format!(
        r#"
        [output]
        width = {size}
        height = {size}
        environment = "e"
        [camera]
        position = [0, 0, 4]
        look_at = [0, 0, 0]
        fov_y = 32
        [[environments]]
        name = "e"
        generate = {{ kind = "latlong", center = [0, 0, 0], size = 4 }}
        [[materials]]
        name = "m"
        {material}
        [[objects]]
        type = "sphere"
        material = "m"
        segments = 192
        rings = 96
        "#
    ));
    s.environments[0] = env;
    s
}

#[test]
fn mirror_sphere_matches_the_analytic_reflection() {
    let env = EnvironmentMap::from_fn(EnvKind::LatLong, 256, sky).unwrap();
    let s = sphere_in(
        env,
        "base_color = [0, 0, 0]\nreflect = { envmap = \"e\" }",
        96,
    );
    let img = texkit::render(&s, texkit::Aov::Color, &no_progress).unwrap();
    let view = s.camera.view(96, 96).unwrap();
    let (mut sum, mut count, mut background) = (0.0, 0, 0.0f32);
    for j in 0..96 {
        for i in 0..96 {
            let d = view
                .ray(f64::from(i) + 0.5, f64::from(j) + 0.5)
                .normalize()
                .as_vec3();
            let o = s.camera.position;
            // |o + t d| = 1
            let b = o.dot(d);
            let disc = b * b - (o.length_squared() - 1.0);
            let got = img.get(i, j).to_vec4().truncate();
            if disc < 0.0 {
                let want = sky(d).to_vec4().truncate();
                background = background.max((got - want).abs().max_element());
                continue;
            }
            let p = o + d * (-b - disc.sqrt());
            let n = p.normalize();
            if n.dot(-d) < 0.4 {
                continue; // the silhouette, where facets show
            }
            let r = d - 2.0 * d.dot(n) * n;
            let want = sky(r).to_vec4().truncate();
            sum += (got - want).abs().max_element();
            count += 1;
        }
    }
    let mean = sum / count as f32;
    assert!(
        count > 3000 && mean < 4e-3,
        "mean error {mean} over {count} pixels"
    );
    assert!(background < 1e-2, "background error {background}");
}

#[test]
fn diffuse_environment_light_is_the_irradiance() {
    let white =
        EnvironmentMap::from_fn(EnvKind::LatLong, 32, |_| Rgba::new(2.0, 2.0, 2.0, 1.0)).unwrap();
    let s = sphere_in(
        white,
        "base_color = [0.5, 0.5, 0.5]\ndiffuse_env = \"e\"",
        32,
    );
    let img = texkit::render(&s, texkit::Aov::Color, &no_progress).unwrap();
    // Uniform radiance 2: E = 2 pi, a 0.5 albedo reflects 0.5 x 2 pi / pi = 1.
    let c = img.get(16, 16);
    assert!((c.r - 1.0).abs() < 5e-3, "{c:?}");
}

/// A closed room with a differently coloured wall on each side and a mirror
/// ball at its centre (which must not appear in its own map).
const ROOM: &str = r#"
    [output]
    width = 16
    height = 16
    [camera]
    position = [0, 0, 0.5]
    look_at = [0, 0, 0]
    [[environments]]
    name = "room"
    generate = { kind = "cube", center = [0, 0, 0], size = 8 }
    [[materials]]
    name = "ball"
    base_color = [1, 1, 1]
    reflect = { envmap = "room" }
    [[materials]]
    name = "px"
    base_color = [1, 0, 0]
    [[materials]]
    name = "nx"
    base_color = [0, 1, 0]
    [[materials]]
    name = "py"
    base_color = [0, 0, 1]
    [[materials]]
    name = "ny"
    base_color = [1, 1, 0]
    [[materials]]
    name = "pz"
    base_color = [0, 1, 1]
    [[materials]]
    name = "nz"
    base_color = [1, 0, 1]
    [[objects]]
    type = "sphere"
    material = "ball"
    transform = { scale = 0.3 }
    [[objects]]
    type = "quad"
    material = "px"
    positions = [[2, -2, -2], [2, 2, -2], [2, 2, 2], [2, -2, 2]]
    [[objects]]
    type = "quad"
    material = "nx"
    positions = [[-2, -2, -2], [-2, 2, -2], [-2, 2, 2], [-2, -2, 2]]
    [[objects]]
    type = "quad"
    material = "py"
    positions = [[-2, 2, -2], [2, 2, -2], [2, 2, 2], [-2, 2, 2]]
    [[objects]]
    type = "quad"
    material = "ny"
    positions = [[-2, -2, -2], [2, -2, -2], [2, -2, 2], [-2, -2, 2]]
    [[objects]]
    type = "quad"
    material = "pz"
    positions = [[-2, -2, 2], [2, -2, 2], [2, 2, 2], [-2, 2, 2]]
    [[objects]]
    type = "quad"
    material = "nz"
    positions = [[-2, -2, -2], [2, -2, -2], [2, 2, -2], [-2, 2, -2]]
"#;

const WALLS: [(Vec3, Vec3); 6] = [
    (Vec3::X, Vec3::new(1.0, 0.0, 0.0)),
    (Vec3::NEG_X, Vec3::new(0.0, 1.0, 0.0)),
    (Vec3::Y, Vec3::new(0.0, 0.0, 1.0)),
    (Vec3::NEG_Y, Vec3::new(1.0, 1.0, 0.0)),
    (Vec3::Z, Vec3::new(0.0, 1.0, 1.0)),
    (Vec3::NEG_Z, Vec3::new(1.0, 0.0, 1.0)),
];

#[test]
fn generated_cube_map_has_each_walls_colour_on_its_face() {
    let s = scene(ROOM);
    let cube = s.environments[0].as_cube().unwrap();
    for (f, (_, colour)) in WALLS.iter().enumerate() {
        let face = cube.face(f, 0);
        for c in face.texels() {
            let c = c.to_vec4().truncate();
            assert!(
                (c - *colour).abs().max_element() < 1e-6,
                "face {f}: {c} vs {colour}"
            );
        }
    }
    // Orientation: on +x, up (row 0) is +y and s runs towards -z; probe
    // off-centre directions through the map against the walls they face.
    let env = &s.environments[0];
    for d in sphere_directions(500) {
        let wall = WALLS
            .iter()
            .max_by(|a, b| d.dot(a.0).total_cmp(&d.dot(b.0)))
            .unwrap();
        let second = WALLS.iter().map(|w| d.dot(w.0)).fold(f32::MIN, |m, x| {
            if x < d.dot(wall.0) {
                m.max(x)
            } else {
                m
            }
        });
        if d.dot(wall.0) - second < 0.1 {
            continue; // near an edge, where bilinear blends two walls
        }
        let got = env.sample(EnvCoord::point(d)).to_vec4().truncate();
        assert!(
            (got - wall.1).abs().max_element() < 1e-5,
            "{d}: {got} vs {}",
            wall.1
        );
    }
}

#[test]
fn ray_cast_maps_see_the_walls_and_not_the_object() {
    for kind in [EnvKind::Sphere, EnvKind::Cylinder, EnvKind::LatLong] {
        let text = ROOM.replace("kind = \"cube\"", &format!("kind = \"{kind}\""));
        let s = scene(&text);
        let env = &s.environments[0];
        assert_eq!(env.kind(), kind);
        for (dir, colour) in WALLS {
            if kind == EnvKind::Cylinder && dir.y != 0.0 || kind == EnvKind::Sphere && dir.z < 0.0 {
                continue; // the cylinder's caps, the sphere map's rim
            }
            // Off the axis a little, away from texel edges.
            let d = dir + Vec3::new(0.13, 0.11, 0.07) * (Vec3::ONE - dir.abs());
            let got = env.sample(EnvCoord::point(d)).to_vec4().truncate();
            assert!(
                (got - colour).abs().max_element() < 1e-5,
                "{kind} {dir}: {got} vs {colour}"
            );
        }
    }
}

#[test]
fn scene_file_environment_errors_name_the_problem() {
    let err = |text: &str| {
        texkit::Scene::from_toml(text, std::path::Path::new("."))
            .unwrap_err()
            .to_string()
    };
    let base = "[camera]\nposition = [0, 0, 1]\nlook_at = [0, 0, 0]\n";
    let e = err(&format!("{base}[[materials]]\nname = \"m\"\nbase_color = [1, 1, 1]\nreflect = {{ envmap = \"nope\" }}\n"));
    assert!(e.contains("environment 'nope'"), "{e}");
    let e = err(&format!("{base}[[environments]]\nname = \"e\"\n"));
    assert!(e.contains("`file` or `generate`"), "{e}");
    let e = err(&format!("{base}[[environments]]\nname = \"e\"\ngenerate = {{ kind = \"dome\", center = [0, 0, 0] }}\n"));
    assert!(
        e.contains("expected one of: sphere, cube, cylinder, latlong"),
        "{e}"
    );
    let e = err(&format!(
        "{base}[[environments]]\nname = \"e\"\nfile = \"missing.exr\"\n"
    ));
    assert!(e.contains("missing.exr"), "{e}");
    let e = err(&format!("{base}[[environments]]\nname = \"e\"\ngenerate = {{ kind = \"cube\", center = [0, 0, 0] }}\n[[materials]]\nname = \"m\"\nbase_color = [1, 1, 1]\nreflect = {{ envmap = \"e\", reflectivity = 2 }}\n"));
    assert!(e.contains("reflectivity 2"), "{e}");
}

#[test]
fn mirror_reflections_are_filtered_by_the_reflected_rays_footprint() {
    // A fine checker environment on a mirror sphere: bilinear (level 0)
    // aliases where the reflection turns fast; trilinear with the reflected
    // ray's derivatives is close to the supersampled result.
    let checker = EnvironmentMap::from_fn(EnvKind::LatLong, 512, |d| {
        let (u, v) = (d.x.atan2(-d.z), d.y.acos());
        let k = ((u * 40.0).floor() + (v * 40.0).floor()) as i64;
        let c = if k.rem_euclid(2) == 0 { 1.0 } else { 0.0 };
        Rgba::new(c, c, c, 1.0)
    })
    .unwrap();
    let mut s = sphere_in(
        checker.clone(),
        "base_color = [0, 0, 0]\nreflect = { envmap = \"e\" }",
        64,
    );
    s.output.environment = None;
    let render = |s: &texkit::Scene| texkit::render(s, texkit::Aov::Color, &no_progress).unwrap();
    s.environments[0] = checker.clone().with_filter(Filter::Bilinear).unwrap();
    let bilinear = render(&s);
    let mut reference = s.clone();
    reference.output.spp = 16;
    let reference = render(&reference);
    s.environments[0] = checker.with_filter(Filter::Trilinear).unwrap();
    let trilinear = render(&s);
    let rmse = |a: &Image<Rgba>| {
        let sum: f32 = a
            .texels()
            .iter()
            .zip(reference.texels())
            .map(|(x, y)| (x.to_vec4() - y.to_vec4()).truncate().length_squared() / 3.0)
            .sum();
        (sum / a.texels().len() as f32).sqrt()
    };
    let (b, t) = (rmse(&bilinear), rmse(&trilinear));
    assert!(t < 0.6 * b, "trilinear {t} vs bilinear {b}");
}

#[test]
fn latlong_poles_are_filtered_by_their_true_footprint() {
    // A pixel of about one equatorial texel at the pole: the exact uv
    // footprint spans the whole ring, which must not blur the pole.
    let env = EnvironmentMap::from_fn(EnvKind::LatLong, 128, |d| {
        Rgba::new(0.5 + 0.5 * d.y, 0.0, 0.0, 1.0)
    })
    .unwrap();
    let texel = std::f32::consts::PI / 128.0;
    for filter in [Filter::Trilinear, Filter::Aniso, Filter::Ewa] {
        let e = env.clone().with_filter(filter).unwrap();
        for dir in [Vec3::new(0.001, 1.0, 0.0), Vec3::new(0.0, -1.0, 0.002)] {
            let c = EnvCoord {
                dir,
                dx: Vec3::X * texel,
                dy: Vec3::Z * texel,
            };
            let got = e.sample(c).r;
            let want = 0.5 + 0.5 * dir.normalize().y;
            assert!((got - want).abs() < 0.01, "{filter} {dir}: {got} vs {want}");
        }
    }
}

#[test]
fn loading_only_parses_and_baking_makes_the_maps() {
    let mut s = texkit::Scene::from_toml(ROOM, std::path::Path::new(".")).unwrap();
    // Loading describes the map; rendering before baking names the fix.
    assert!(s.environments.is_empty());
    assert_eq!(s.pending_environments.len(), 1);
    assert_eq!(s.environment_count(), 1);
    let e = texkit::render(&s, texkit::Aov::Color, &|_, _| {})
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("environment 'room'") && e.contains("bake_environments"),
        "{e}"
    );
    texkit::render::bake_environments(&mut s).unwrap();
    assert!(s.pending_environments.is_empty());
    assert_eq!(s.environments.len(), 1);
    // Baking is the step the loader used to do: the same map as a scene
    // baked by the helper every other test uses.
    let again = scene(ROOM);
    assert_eq!(
        s.environments[0].to_image().texels(),
        again.environments[0].to_image().texels()
    );
    let a = texkit::render(&s, texkit::Aov::Color, &|_, _| {}).unwrap();
    assert!(a.texels().iter().all(|c| c.r.is_finite()));
}

#[test]
fn scene_files_errors_are_scene_errors_naming_the_file() {
    let dir = std::env::temp_dir().join(format!("texkit-scene-error-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    std::fs::write(
        &path,
        "[camera]\nposition = [0, 0, 1]\nlook_at = [0, 0, 0]\n[[textures]]\nname = \"t\"\npattern = \"checker\"\nsize = 0\n",
    )
    .unwrap();
    match texkit::Scene::load(&path).unwrap_err() {
        texkit::Error::Scene { file, message } => {
            assert_eq!(file.as_deref(), Some(path.as_path()));
            assert!(message.contains("texture 't'"), "{message}");
        }
        other => panic!("expected a scene error, got {other:?}"),
    }
    let _ = std::fs::remove_dir_all(&dir);
}
