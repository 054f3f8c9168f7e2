//! Loading real glTF and OBJ models and rendering them.

use std::path::{Path, PathBuf};

use texkit::geometry::gltf::load_gltf;
use texkit::{render, Aov, Scene, WrapMode};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

#[test]
fn box_textured_loads_with_its_texture_and_sampler() {
    let m = load_gltf(data("BoxTextured.gltf")).unwrap();
    let triangles: usize = m.meshes.iter().map(|(mesh, _)| mesh.triangles.len()).sum();
    assert_eq!(triangles, 12);
    assert_eq!(m.textures.len(), 1);
    assert_eq!((m.textures[0].width(), m.textures[0].height()), (256, 256));
    assert_eq!(m.textures[0].wrap().u, WrapMode::Repeat);
    assert_eq!(m.materials[0].texture, Some(0));
    // The node matrix turns the box's z up into y up: still a unit cube.
    for (mesh, _) in &m.meshes {
        for v in &mesh.vertices {
            assert!(v.position.abs().max_element() <= 0.5 + 1e-5);
            assert!((v.normal.length() - 1.0).abs() < 1e-4);
            assert!(v.uv.x >= -1e-6 && v.uv.x <= 6.0);
        }
    }
}

#[test]
fn box_textured_renders_through_a_scene_file() {
    let scene = format!(
        r#"
[output]
width = 64
height = 64
background = [0, 0, 1]
[camera]
position = [1.5, 1.2, 2.0]
look_at = [0, 0, 0]
[[objects]]
type = "mesh"
file = "{}"
lighting = "unlit"
"#,
        data("BoxTextured.gltf").display()
    );
    let s = Scene::from_toml(&scene, Path::new("/")).unwrap();
    let img = render(&s, Aov::Color, &|_, _| {}).unwrap();
    // The centre sees the box (not the blue background); the corner does not.
    let c = img.get(32, 32);
    assert!(!(c.r == 0.0 && c.g == 0.0 && c.b == 1.0), "{c:?}");
    assert_eq!(img.get(0, 0), texkit::Rgba::new(0.0, 0.0, 1.0, 1.0));
}

/// The Duck sample model from the shared assets, when they are beside the
/// repository (they are on CI and on the project's machines).
#[test]
fn duck_loads_from_the_shared_assets() {
    let duck = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/assets/Duck.gltf");
    if !duck.exists() {
        eprintln!("skipped: {} is not there", duck.display());
        return;
    }
    let m = load_gltf(&duck).unwrap();
    let triangles: usize = m.meshes.iter().map(|(mesh, _)| mesh.triangles.len()).sum();
    assert_eq!(triangles, 4212);
    assert_eq!((m.textures[0].width(), m.textures[0].height()), (512, 512));
}

#[test]
fn broken_models_are_errors() {
    let dir = std::env::temp_dir().join(format!("texkit-models-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.gltf");
    std::fs::write(&bad, "{ not json").unwrap();
    assert!(load_gltf(&bad).unwrap_err().to_string().contains("glTF"));
    let text = std::fs::read_to_string(data("BoxTextured.gltf")).unwrap();
    let cut = dir.join("cut.gltf");
    std::fs::write(
        &cut,
        text.replace("data:application/octet-stream;base64,", "missing.bin#"),
    )
    .unwrap();
    assert!(load_gltf(&cut).is_err());
    assert!(load_gltf(dir.join("missing.gltf")).is_err());
}

/// A one-quad glTF (positions, normals, uvs, optionally tangents) whose
/// material has a normal texture tilted towards +u, written to `dir`.
fn normal_mapped_quad(dir: &Path, tangents: bool) -> PathBuf {
    use texkit::{ColorSpace, Image, Rgba};
    // The normal (0.6, 0, 0.8) in tangent space.
    let n = Image::new(2, 2, Rgba::new(0.8, 0.5, 0.9, 1.0)).unwrap();
    n.save_png(dir.join("n.png"), ColorSpace::Linear).unwrap();
    let mut bin = Vec::new();
    let f = |bin: &mut Vec<u8>, v: &[f32]| {
        v.iter()
            .for_each(|x| bin.extend_from_slice(&x.to_le_bytes()))
    };
    // A quad in the xy plane facing +z; u along +x, v down the image (-y).
    f(
        &mut bin,
        &[-1., -1., 0., 1., -1., 0., 1., 1., 0., -1., 1., 0.],
    );
    f(&mut bin, &[0., 0., 1., 0., 0., 1., 0., 0., 1., 0., 0., 1.]);
    f(&mut bin, &[0., 1., 1., 1., 1., 0., 0., 0.]);
    f(
        &mut bin,
        &[
            1., 0., 0., 1., 1., 0., 0., 1., 1., 0., 0., 1., 1., 0., 0., 1.,
        ],
    );
    for i in [0u16, 1, 2, 0, 2, 3] {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    std::fs::write(dir.join("q.bin"), &bin).unwrap();
    let tangent = if tangents { r#", "TANGENT": 3"# } else { "" };
    let gltf = format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0}}],
 "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2{tangent}}}, "indices": 4, "material": 0}}]}}],
 "materials": [{{"normalTexture": {{"index": 0, "scale": 1.0}}}}],
 "textures": [{{"source": 0}}], "images": [{{"uri": "n.png"}}],
 "buffers": [{{"uri": "q.bin", "byteLength": {len}}}],
 "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 48}}, {{"buffer": 0, "byteOffset": 48, "byteLength": 48}},
   {{"buffer": 0, "byteOffset": 96, "byteLength": 32}}, {{"buffer": 0, "byteOffset": 128, "byteLength": 64}},
   {{"buffer": 0, "byteOffset": 192, "byteLength": 12}}],
 "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -1, 0], "max": [1, 1, 0]}},
   {{"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"}}, {{"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"}},
   {{"bufferView": 3, "componentType": 5126, "count": 4, "type": "VEC4"}}, {{"bufferView": 4, "componentType": 5123, "count": 6, "type": "SCALAR"}}]}}"#,
        len = bin.len()
    );
    let path = dir.join(if tangents { "t.gltf" } else { "no_t.gltf" });
    std::fs::write(&path, gltf).unwrap();
    path
}

#[test]
fn gltf_normal_textures_use_the_files_tangents_or_mikktspace() {
    let dir = std::env::temp_dir().join(format!("texkit-gltf-normals-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for tangents in [true, false] {
        let path = normal_mapped_quad(&dir, tangents);
        let m = load_gltf(&path).unwrap();
        let (mesh, _) = &m.meshes[0];
        assert_eq!(mesh.tangents.len(), 4, "tangents {tangents}");
        for t in &mesh.tangents {
            assert!(
                (t.truncate() - texkit::glam::Vec3::X).length() < 1e-5 && t.w == 1.0,
                "{t}"
            );
        }
        assert!(m.materials[0].normal.is_some());
        // Lit from +x, the normal tilted towards +u (= +x) brightens the quad:
        // 0.6 with the map, 0 without.
        let scene = format!(
            "[output]\nwidth = 8\nheight = 8\n[camera]\nposition = [0, 0, 3]\nlook_at = [0, 0, 0]\n\
             [[objects]]\ntype = \"mesh\"\nfile = \"{}\"\n[[lights]]\ntype = \"directional\"\ndirection = [-1, 0, 0]\ncolor = [1, 1, 1]\n",
            path.file_name().unwrap().to_str().unwrap()
        );
        let s = Scene::from_toml(&scene, &dir).unwrap();
        let img = render(&s, Aov::Color, &|_, _| {}).unwrap();
        let c = img.get(4, 4);
        assert!((c.r - 0.6).abs() < 0.01, "tangents {tangents}: {c:?}");
    }
}

/// Inputs that panicked inside the `gltf` crate or that read forever
/// (issue 21's reproducers): each is now an error naming the file, or,
/// for an OBJ whose `mtllib` is a device, a model loaded without it.
#[test]
fn hostile_models_are_errors_not_panics() {
    let dir = std::env::temp_dir().join(format!("texkit-hostile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(data("BoxTextured.gltf")).unwrap();
    let variants = [
        // The index accessor (0) as floats: gltf 1.4.1 reached unreachable!().
        (
            "float_indices.gltf",
            text.replacen("\"componentType\": 5123", "\"componentType\": 5126", 1),
        ),
        // TEXCOORD_0 (accessor 3) as unsigned ints, which the specification forbids.
        ("uint_uvs.gltf", {
            let i = text
                .match_indices("\"componentType\": 5126")
                .nth(2)
                .unwrap()
                .0;
            format!("{}\"componentType\": 5125{}", &text[..i], &text[i + 21..])
        }),
        // An attribute naming accessor 99 of 4: gltf-json indexed out of bounds.
        (
            "missing_accessor.gltf",
            text.replace("\"TEXCOORD_0\": 3", "\"TEXCOORD_0\": 99"),
        ),
    ];
    // Node graphs: a cycle (the mesh node is its parent's child and its
    // parent), and a DAG of 30 levels, each instancing the next twice:
    // 2^30 instances of the box from a file of a few kB.
    let cycle = text.replace(
        "\"mesh\": 0\n        }",
        "\"mesh\": 0,\n            \"children\": [0]\n        }",
    );
    let levels = 30;
    let mut nodes: Vec<String> = (0..levels)
        .map(|i| {
            format!(
                "{{\"children\": [{0}, {0}], \"translation\": [1, 0, 0]}}",
                i + 1
            )
        })
        .collect();
    nodes.push("{\"mesh\": 0}".into());
    let start = text.find("\"nodes\": [\n        {").unwrap();
    let end = text.find("\"meshes\"").unwrap();
    let doubling = format!(
        "{}\"nodes\": [{}],\n    {}",
        &text[..start],
        nodes.join(", "),
        &text[end..]
    );
    let variants = variants
        .into_iter()
        .chain([("cycle.gltf", cycle), ("doubling.gltf", doubling)]);
    for (name, json) in variants {
        assert_ne!(json, text, "{name}: the edit applies");
        let path = dir.join(name);
        std::fs::write(&path, json).unwrap();
        let e = load_gltf(&path).unwrap_err().to_string();
        assert!(e.contains(name) && e.contains("glTF"), "{name}: {e}");
        assert!(!e.contains("cannot decode image"), "{name}: {e}");
        match name {
            "cycle.gltf" => assert!(e.contains("node 0 is its own ancestor"), "{e}"),
            "doubling.gltf" => assert!(e.contains("more than 100000 node instances"), "{e}"),
            _ => {}
        }
    }
    #[cfg(unix)]
    {
        let e = load_gltf("/dev/zero").unwrap_err().to_string();
        assert!(e.contains("character device"), "{e}");
        let obj = dir.join("m.obj");
        std::fs::write(
            &obj,
            "mtllib /dev/zero\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
        )
        .unwrap();
        let mesh = texkit::geometry::obj::load_obj(&obj).unwrap();
        assert_eq!(mesh.triangles.len(), 1);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
