//! Material channels, the A-buffer, alpha test and alpha coverage, against
//! independent computations.

use std::path::Path;

use texkit::envmap::{EnvKind, EnvironmentMap};
use texkit::glam::{Vec2, Vec3, Vec4};
use texkit::material::{AlphaMode, Channel, Reflect};
use texkit::{
    render, Aov, Camera, Image, Light, Lighting, Material, MipFilter, MipMap, Rgba, Scene,
    Texture2D, Wrap2,
};

fn camera() -> Camera {
    Camera {
        position: Vec3::new(0.0, 0.0, 5.0),
        look_at: Vec3::ZERO,
        up: Vec3::Y,
        fov_y: 40.0,
    }
}

fn quad(z_of_x: f32, extent: f32) -> texkit::Mesh {
    let p = |x: f32, y: f32| Vec3::new(x, y, z_of_x * x);
    texkit::geometry::primitives::quad(
        [
            p(-extent, -extent),
            p(extent, -extent),
            p(extent, extent),
            p(-extent, extent),
        ],
        [
            Vec2::new(0.0, 1.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(0.0, 0.0),
        ],
    )
}

/// A lit quad seen head on, with a reflection environment, and `material`.
fn lit_quad(material: Material, textures: Vec<Texture2D>) -> Scene {
    let out = texkit::scene::Output {
        width: 24,
        height: 24,
        ..Default::default()
    };
    let mut s = Scene::new(camera(), out);
    s.textures = textures;
    s.add_environment(
        EnvironmentMap::from_fn(EnvKind::LatLong, 64, |d| {
            Rgba::new(0.5 + 0.5 * d.y, 0.3, 0.5 - 0.5 * d.x, 1.0)
        })
        .unwrap(),
    );
    let m = s.add_material(material);
    s.add_object(quad(0.2, 1.0), m);
    s.add_object(quad(-0.2, 3.0), s.materials.len() - 1);
    s.lights = vec![
        Light::Ambient {
            color: Vec3::splat(0.2),
        },
        Light::Point {
            position: Vec3::new(0.5, 0.8, 2.0),
            color: Vec3::splat(4.0),
        },
    ];
    s
}

fn uniform(v: Vec4) -> Texture2D {
    Texture2D::from_image(Image::new(4, 4, v.into()).unwrap()).unwrap()
}

fn max_difference(a: &Image<Rgba>, b: &Image<Rgba>) -> f32 {
    a.texels()
        .iter()
        .zip(b.texels())
        .map(|(x, y)| (x.to_vec4() - y.to_vec4()).abs().max_element())
        .fold(0.0, f32::max)
}

#[test]
fn every_channel_as_a_constant_equals_a_texture_of_that_value() {
    let base = Material {
        lighting: Lighting::Phong,
        specular: Vec3::splat(0.5),
        reflect: Some(Reflect {
            environment: 0,
            reflectivity: Channel::scalar(0.3),
        }),
        ..Material::constant(Vec3::new(0.4, 0.5, 0.6))
    };
    type Set = fn(&mut Material, Channel);
    let channels: [(&str, Vec4, Set); 5] = [
        ("base_color", Vec4::new(0.3, 0.5, 0.7, 1.0), |m, c| {
            m.base_color = c
        }),
        ("gloss", Vec4::splat(0.7), |m, c| m.gloss = c),
        ("opacity", Vec4::splat(0.4), |m, c| {
            m.opacity = Some(c);
            m.alpha_mode = AlphaMode::Blend;
        }),
        ("emission", Vec4::new(0.2, 0.1, 0.05, 1.0), |m, c| {
            m.emission = c
        }),
        ("reflectivity", Vec4::splat(0.6), |m, c| {
            m.reflect.as_mut().unwrap().reflectivity = c
        }),
    ];
    for (name, value, set) in channels {
        let mut constant = base;
        set(&mut constant, Channel::constant(value));
        let mut textured = base;
        set(&mut textured, Channel::texture(0));
        let a = render(
            &lit_quad(constant, vec![uniform(value)]),
            Aov::Color,
            &|_, _| {},
        )
        .unwrap();
        let b = render(
            &lit_quad(textured, vec![uniform(value)]),
            Aov::Color,
            &|_, _| {},
        )
        .unwrap();
        let d = max_difference(&a, &b);
        assert!(d < 1e-5, "{name}: constant and texture differ by {d}");
        // And the channel matters: another value changes the image.
        let mut other = base;
        set(&mut other, Channel::constant(value * 0.5));
        let c = render(
            &lit_quad(other, vec![uniform(value)]),
            Aov::Color,
            &|_, _| {},
        )
        .unwrap();
        assert!(max_difference(&a, &c) > 1e-3, "{name} has no effect");
    }
}

/// The camera ray of pixel (i, j) of a `w` x `h` image (the DESIGN's
/// convention), in f64.
fn ray(c: &Camera, w: u32, h: u32, i: u32, j: u32) -> ([f64; 3], [f64; 3]) {
    let v = |a: Vec3| a.as_dvec3();
    let (pos, at, up) = (v(c.position), v(c.look_at), v(c.up));
    let f = (at - pos).normalize();
    let r = f.cross(up).normalize();
    let u = r.cross(f);
    let t = (f64::from(c.fov_y).to_radians() / 2.0).tan();
    let (w, h) = (f64::from(w), f64::from(h));
    let d = f
        + (2.0 * (f64::from(i) + 0.5) / w - 1.0) * t * (w / h) * r
        + (1.0 - 2.0 * (f64::from(j) + 0.5) / h) * t * u;
    (pos.to_array(), d.to_array())
}

/// Two crossing blended planes and an opaque one behind, composited
/// analytically per pixel.
#[test]
fn crossing_transparent_planes_composite_exactly_in_any_draw_order() {
    let (w, h) = (48, 40);
    let planes = [
        // (z = k x, colour, opacity)
        (0.5f32, Vec3::new(0.9, 0.2, 0.1), 0.5f32),
        (-0.5, Vec3::new(0.1, 0.3, 0.9), 0.7),
    ];
    let behind = Vec3::new(0.2, 0.8, 0.3);
    let build = |order: &[usize]| {
        let out = texkit::scene::Output {
            width: w,
            height: h,
            background: Vec3::new(0.5, 0.5, 0.5),
            ..Default::default()
        };
        let mut s = Scene::new(camera(), out);
        for &p in order {
            let (k, c, a) = planes[p];
            let m = s.add_material(Material {
                opacity: Some(Channel::scalar(a)),
                alpha_mode: AlphaMode::Blend,
                ..Material::constant(c)
            });
            s.add_object(quad(k, 3.0), m);
        }
        let m = s.add_material(Material::constant(behind));
        let mut back = quad(0.0, 6.0);
        for v in &mut back.vertices {
            v.position.z = -3.0;
        }
        s.add_object(back, m);
        s
    };
    let a = render(&build(&[0, 1]), Aov::Color, &|_, _| {}).unwrap();
    let b = render(&build(&[1, 0]), Aov::Color, &|_, _| {}).unwrap();
    assert_eq!(a.texels(), b.texels(), "draw order changed the image");
    let cam = camera();
    let mut checked = 0;
    for j in 0..h {
        for i in 0..w {
            let (o, d) = ray(&cam, w, h, i, j);
            let hit = |k: f64| -(o[2] - k * o[0]) / (d[2] - k * d[0]);
            let mut layers: Vec<(f64, Vec3, f32)> = planes
                .iter()
                .map(|&(k, c, a)| (hit(f64::from(k)), c, a))
                .collect();
            if (layers[0].0 - layers[1].0).abs() < 1e-3 {
                continue; // on the crossing line the order is a tie
            }
            layers.sort_by(|x, y| x.0.total_cmp(&y.0));
            let (mut acc, mut through) = (Vec3::ZERO, 1.0);
            for (_, c, a) in layers {
                acc += c * a * through;
                through *= 1.0 - a;
            }
            let expect = acc + behind * through;
            let got = a.get(i, j).to_vec4().truncate();
            assert!(
                (got - expect).abs().max_element() < 1e-5,
                "pixel ({i}, {j}): {got} against {expect}"
            );
            checked += 1;
        }
    }
    assert!(checked > (w * h) as usize * 9 / 10);
}

#[test]
fn the_a_buffer_keeps_the_nearest_layers_when_full() {
    // Four half-transparent parallel planes; with room for two, the image is
    // the nearest two over the opaque background plane.
    let build = |layers: u32, count: usize| {
        let out = texkit::scene::Output {
            width: 8,
            height: 8,
            transparency_layers: layers,
            ..Default::default()
        };
        let mut s = Scene::new(camera(), out);
        let colours = [Vec3::X, Vec3::Y, Vec3::Z, Vec3::ONE];
        for (n, c) in colours.iter().enumerate().take(count) {
            let m = s.add_material(Material {
                opacity: Some(Channel::scalar(0.5)),
                alpha_mode: AlphaMode::Blend,
                ..Material::constant(*c)
            });
            let mut q = quad(0.0, 3.0);
            for v in &mut q.vertices {
                v.position.z = -(n as f32) * 0.5;
            }
            s.add_object(q, m);
        }
        s
    };
    let full = render(&build(2, 4), Aov::Color, &|_, _| {}).unwrap();
    let two = render(&build(16, 2), Aov::Color, &|_, _| {}).unwrap();
    assert_eq!(full.texels(), two.texels());
    let c = full.get(4, 4);
    assert!(
        (c.r - 0.5).abs() < 1e-6 && (c.g - 0.25).abs() < 1e-6,
        "{c:?}"
    );
    let mut s = build(256, 1);
    s.output.spp = 16;
    let e = render(&s, Aov::Color, &|_, _| {}).unwrap_err().to_string();
    assert!(e.contains("transparency_layers"), "{e}");
}

/// Soft blobs of alpha: a continuous distribution on every level.
fn blobs(size: u32) -> Image<Rgba> {
    Image::from_fn(size, size, |x, y| {
        let (u, v) = (x as f32 / size as f32, y as f32 / size as f32);
        let t = std::f32::consts::TAU;
        let a = 0.5
            + 0.25 * (t * 5.0 * u).sin() * (t * 3.0 * v).sin()
            + 0.2 * (t * 11.0 * (u + v)).sin();
        Rgba::new(0.3, 0.6, 0.2, a.clamp(0.0, 1.0))
    })
    .unwrap()
}

#[test]
fn alpha_coverage_is_preserved_down_the_pyramid() {
    let cutoff = 0.7;
    let mip = MipMap::from_image(blobs(256), MipFilter::Box, Wrap2::default()).unwrap();
    let kept = mip.with_preserved_coverage(3, cutoff).unwrap();
    let target = mip.coverage(0, 3, cutoff);
    assert!((0.1..0.5).contains(&target), "{target}");
    let mut drift: f64 = 0.0;
    for k in 1..mip.level_count() - 2 {
        let (w, h) = mip.level_size(k);
        let tolerance = 0.01 + 1.0 / f64::from(w * h);
        let got = kept.coverage(k, 3, cutoff);
        assert!(
            (got - target).abs() <= tolerance,
            "level {k}: coverage {got}, level 0 {target}"
        );
        drift = drift.max((mip.coverage(k, 3, cutoff) - target).abs());
    }
    // Without it, averaging thins the cutout.
    assert!(
        drift > 0.05,
        "the plain pyramid kept its coverage ({drift})"
    );
    // Colour is untouched.
    assert_eq!(kept.level(3).get(1, 1).r, mip.level(3).get(1, 1).r);
}

/// A 2 x 2 quad facing +z with a 2 x 1 base-colour texture (alpha 0.25
/// left, 0.75 right), nearest-sampled, as a glTF file with `alpha`.
fn masked_quad(dir: &Path, alpha: &str) -> std::path::PathBuf {
    let t = Image::from_vec(2, 1, vec![[200u8, 40, 40, 64], [40, 200, 40, 191]]).unwrap();
    image_png(&t, &dir.join("a.png"));
    let mut bin = Vec::new();
    for x in [
        -1f32, -1., 0., 1., -1., 0., 1., 1., 0., -1., 1., 0., 0., 1., 1., 1., 1., 0., 0., 0.,
    ] {
        bin.extend_from_slice(&x.to_le_bytes());
    }
    for i in [0u16, 1, 2, 0, 2, 3] {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    std::fs::write(dir.join("m.bin"), &bin).unwrap();
    let gltf = format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0}}],
 "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0, "TEXCOORD_0": 1}}, "indices": 2, "material": 0}}]}}],
 "materials": [{{"pbrMetallicRoughness": {{"baseColorTexture": {{"index": 0}}}}, {alpha}}}],
 "samplers": [{{"magFilter": 9728, "minFilter": 9728}}],
 "textures": [{{"source": 0, "sampler": 0}}], "images": [{{"uri": "a.png"}}],
 "buffers": [{{"uri": "m.bin", "byteLength": {len}}}],
 "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 48}}, {{"buffer": 0, "byteOffset": 48, "byteLength": 32}},
   {{"buffer": 0, "byteOffset": 80, "byteLength": 12}}],
 "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -1, 0], "max": [1, 1, 0]}},
   {{"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"}}, {{"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}}]}}"#,
        len = bin.len()
    );
    let path = dir.join("masked.gltf");
    std::fs::write(&path, gltf).unwrap();
    path
}

fn image_png(img: &Image<[u8; 4]>, path: &Path) {
    let rgba = img.map(|&[r, g, b, a]| {
        Rgba::new(
            texkit::srgb_to_linear(f32::from(r) / 255.0),
            texkit::srgb_to_linear(f32::from(g) / 255.0),
            texkit::srgb_to_linear(f32::from(b) / 255.0),
            f32::from(a) / 255.0,
        )
    });
    rgba.save_png(path, texkit::ColorSpace::Srgb).unwrap();
}

#[test]
fn gltf_mask_cuts_at_the_alpha_cutoff() {
    let dir = std::env::temp_dir().join(format!("texkit-gltf-mask-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let background = Vec3::new(0.0, 0.0, 1.0);
    let shade = |alpha: &str| {
        let path = masked_quad(&dir, alpha);
        let scene = format!(
            "[output]\nwidth = 16\nheight = 16\nbackground = [0, 0, 1]\n[camera]\nposition = [0, 0, 2]\nlook_at = [0, 0, 0]\nfov_y = 40\n\
             [[objects]]\ntype = \"mesh\"\nlighting = \"unlit\"\nfile = \"{}\"\n",
            path.file_name().unwrap().to_str().unwrap()
        );
        let s = Scene::from_toml(&scene, &dir).unwrap();
        let img = render(&s, Aov::Color, &|_, _| {}).unwrap();
        (
            img.get(4, 8).to_vec4().truncate(),
            img.get(12, 8).to_vec4().truncate(),
        )
    };
    let red = Vec3::new(200.0, 40.0, 40.0).map(|c| texkit::srgb_to_linear(c / 255.0));
    let green = Vec3::new(40.0, 200.0, 40.0).map(|c| texkit::srgb_to_linear(c / 255.0));
    let close = |a: Vec3, b: Vec3| (a - b).abs().max_element() < 2e-3;
    // Cutoff 0.5: the left texel (alpha 0.25) is cut, the right one kept.
    let (l, r) = shade(r#""alphaMode": "MASK", "alphaCutoff": 0.5"#);
    assert!(close(l, background) && close(r, green), "{l} {r}");
    // Cutoff 0.2 keeps both; the default cutoff is 0.5.
    let (l, r) = shade(r#""alphaMode": "MASK", "alphaCutoff": 0.2"#);
    assert!(close(l, red) && close(r, green), "{l} {r}");
    let (l, _) = shade(r#""alphaMode": "MASK""#);
    assert!(close(l, background), "{l}");
    // BLEND composites the texel over the background by its alpha.
    let (l, _) = shade(r#""alphaMode": "BLEND""#);
    let a = 64.0 / 255.0;
    assert!(close(l, red * a + background * (1.0 - a)), "{l}");
    // OPAQUE ignores alpha.
    let (l, _) = shade(r#""alphaMode": "OPAQUE""#);
    assert!(close(l, red), "{l}");
}

#[test]
fn scene_files_give_channels_their_own_transform_filter_and_wrap() {
    let text = r#"
[output]
width = 8
height = 8
[camera]
position = [0, 0, 2]
look_at = [0, 0, 0]
[[textures]]
name = "c"
pattern = "checker"
size = 8
squares = 2
[[materials]]
name = "m"
base_color = { texture = "c", filter = "nearest", wrap = "clamp", scale = [2, 1], offset = [0.5, 0], rotate = 90 }
gloss = { texture = "c", component = "g", invert = true, factor = 0.5 }
emission = [0.1, 0.2, 0.3]
alpha_mode = "mask"
alpha_cutoff = 0.25
[[objects]]
type = "quad"
material = "m"
positions = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]
"#;
    let s = Scene::from_toml(text, Path::new(".")).unwrap();
    let m = &s.materials[0];
    // The base colour reads its own copy of the texture.
    let texkit::material::Source::Texture(t) = m.base_color.source else {
        panic!("{:?}", m.base_color.source)
    };
    assert_eq!(s.textures[t].filter().filter, texkit::Filter::Nearest);
    assert_eq!(s.textures[t].wrap().u, texkit::WrapMode::Clamp);
    assert!((m.base_color.transform.rotation - std::f32::consts::FRAC_PI_2).abs() < 1e-6);
    assert_eq!(m.gloss.component, texkit::material::Component::G);
    assert!(m.gloss.invert && m.gloss.factor == Vec4::splat(0.5));
    assert_eq!(m.alpha_mode, AlphaMode::Mask);
    assert_eq!(
        m.emission.constant_value(),
        Some(Vec4::new(0.1, 0.2, 0.3, 1.0))
    );
    render(&s, Aov::Color, &|_, _| {}).unwrap();

    let err = |replace: &str, with: &str| {
        Scene::from_toml(&text.replace(replace, with), Path::new("."))
            .unwrap_err()
            .to_string()
    };
    let e = err("component = \"g\"", "component = \"q\"");
    assert!(e.contains("luminance"), "{e}");
    let e = err("invert = true", "invert = true, sharpen = 2");
    assert!(e.contains("sharpen"), "{e}");
    let e = err("alpha_mode = \"mask\"", "alpha_mode = \"glass\"");
    assert!(e.contains("blend"), "{e}");
    let e = err("emission = [0.1, 0.2, 0.3]", "emission = [0.1, 0.2]");
    assert!(e.contains("expected 3 (RGB) or 4"), "{e}");
    let e = err("emission = [0.1, 0.2, 0.3]", "emission = \"nothing\"");
    assert!(e.contains("not defined"), "{e}");
    let e = err("alpha_cutoff = 0.25", "alpha_cutoff = 1.5");
    assert!(e.contains("alpha_cutoff"), "{e}");
    let e = err("emission = [0.1, 0.2, 0.3]", "emission = [0.1, nan, 0.3]");
    assert!(e.contains("NaN"), "{e}");
    let e = err("gloss = {", "shininess = 8\ngloss = {");
    assert!(e.contains("gloss and shininess"), "{e}");
}

#[test]
fn gloss_maps_to_the_blinn_phong_exponent_and_back() {
    use texkit::material::{gloss_of_shininess, shininess};
    for n in [0.0f32, 1.0, 8.0, 32.0, 200.0, 5000.0] {
        let back = shininess(gloss_of_shininess(n));
        assert!((back - n).abs() <= 1e-3 * n.max(1.0), "{n} -> {back}");
    }
    assert_eq!(shininess(0.0), 0.0);
    assert!((shininess(1.0) - texkit::material::MAX_SHININESS).abs() < 1.0);
}

#[test]
fn a_height_maps_uv_transform_equals_transformed_surface_uvs() {
    let scene = |height: &str, uv_scale: &str| {
        format!(
            "[output]\nwidth = 24\nheight = 24\n[camera]\nposition = [0.3, 0.4, 2]\nlook_at = [0, 0, 0]\n\
             [[textures]]\nname = \"b\"\npattern = \"bricks\"\nsize = 64\nsrgb = false\n\
             [[materials]]\nname = \"m\"\nbase_color = [0.8, 0.8, 0.8]\nlighting = \"lambert\"\nheight = {height}\nheight_scale = 0.02\n\
             [[objects]]\ntype = \"quad\"\nmaterial = \"m\"\npositions = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]\n{uv_scale}\n\
             [[lights]]\ntype = \"directional\"\ndirection = [-1, -0.5, -1]\n"
        )
    };
    let img = |text: String| {
        render(
            &Scene::from_toml(&text, Path::new(".")).unwrap(),
            Aov::Color,
            &|_, _| {},
        )
        .unwrap()
    };
    let channel = img(scene(
        r#"{ texture = "b", scale = [3, 2], offset = [0.25, 0] }"#,
        "",
    ));
    let mesh = img(scene(r#""b""#, "uv_scale = [3, 2]\nuv_offset = [0.25, 0]"));
    let plain = img(scene(r#""b""#, ""));
    let d = max_difference(&channel, &mesh);
    assert!(d < 1e-4, "{d}");
    assert!(max_difference(&channel, &plain) > 0.01);
    let e = Scene::from_toml(
        &scene(r#"{ texture = "b", component = "g" }"#, ""),
        Path::new("."),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("reads its texture as it is"), "{e}");
}

#[test]
fn a_volume_texture_is_read_at_the_object_space_point() {
    use texkit::texture::volume::Volume;
    let dir = std::env::temp_dir().join(format!("texkit-volume-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // Texel centres hold their own coordinates: trilinear reproduces p.
    let n = 8;
    let c = |i: u32| (i as f32 + 0.5) / n as f32;
    let v = Volume::from_fn([n, n, n], |i, j, k| Rgba::new(c(i), c(j), c(k), 1.0)).unwrap();
    v.write(&dir.join("ramp.tkv")).unwrap();
    let scene = |filter: &str| {
        format!(
            "[output]\nwidth = 32\nheight = 32\n[camera]\nposition = [0, 0, 3]\nlook_at = [0, 0, 0]\nfov_y = 40\n\
             [[textures]]\nname = \"v\"\nvolume = \"ramp.tkv\"\nregion = {{ min = [-1, -1, -1], max = [1, 1, 1] }}\nfilter = \"{filter}\"\nwrap = \"clamp\"\n\
             [[materials]]\nname = \"m\"\nbase_color = \"v\"\n\
             [[objects]]\ntype = \"quad\"\nmaterial = \"m\"\npositions = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]\n\
             transform = {{ translate = [0.2, 0, 0] }}\n"
        )
    };
    let s = Scene::from_toml(&scene("trilinear"), &dir).unwrap();
    let img = render(&s, Aov::Color, &|_, _| {}).unwrap();
    let mut checked = 0;
    for j in 0..32 {
        for i in 0..32 {
            let (o, d) = ray(&s.camera, 32, 32, i, j);
            let t = -o[2] / d[2];
            // Object space: the quad was moved 0.2 along x.
            let (x, y) = ((o[0] + t * d[0]) as f32 - 0.2, (o[1] + t * d[1]) as f32);
            let local = Vec3::new((x + 1.0) / 2.0, (y + 1.0) / 2.0, 0.5);
            if local.min_element() < 1.0 / 16.0 || local.max_element() > 15.0 / 16.0 {
                continue;
            }
            let got = img.get(i, j).to_vec4().truncate();
            assert!(
                (got - local).abs().max_element() < 1e-4,
                "({i}, {j}): {got} vs {local}"
            );
            checked += 1;
        }
    }
    assert!(checked > 200, "{checked}");
    // Mipmapped and nearest render; a 2D filter name is refused.
    for f in ["mipmapped", "nearest"] {
        render(
            &Scene::from_toml(&scene(f), &dir).unwrap(),
            Aov::Color,
            &|_, _| {},
        )
        .unwrap();
    }
    let e = Scene::from_toml(&scene("ewa"), &dir)
        .unwrap_err()
        .to_string();
    assert!(e.contains("nearest, trilinear, mipmapped"), "{e}");
}
