//! The scene file's schema: serde structs that mirror the TOML, every
//! key optional unless the format needs it, unknown keys refused
//! (`deny_unknown_fields`). Defaults are applied where the values are
//! built, from the library's own `Default`s.

use std::path::PathBuf;

use serde::Deserialize;

pub(super) type V3 = [f32; 3];

pub(super) type V2 = [f32; 2];

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileScene {
    #[serde(default)]
    pub(super) output: FileOutput,
    pub(super) camera: FileCamera,
    #[serde(default)]
    pub(super) textures: Vec<FileTexture>,
    #[serde(default)]
    pub(super) materials: Vec<FileMaterial>,
    #[serde(default)]
    pub(super) objects: Vec<FileObject>,
    #[serde(default)]
    pub(super) lights: Vec<FileLight>,
    #[serde(default)]
    pub(super) environments: Vec<FileEnvironment>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileEnvironment {
    pub(super) name: String,
    pub(super) file: Option<PathBuf>,
    pub(super) kind: Option<String>,
    pub(super) filter: Option<String>,
    pub(super) generate: Option<FileGenerate>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileGenerate {
    pub(super) kind: String,
    pub(super) center: V3,
    pub(super) size: Option<u32>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileReflect {
    pub(super) envmap: String,
    pub(super) reflectivity: Option<toml::Value>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct FileOutput {
    pub(super) width: Option<u32>,
    pub(super) height: Option<u32>,
    pub(super) background: Option<V3>,
    pub(super) spp: Option<u32>,
    pub(super) interp: Option<String>,
    pub(super) derivatives: Option<String>,
    pub(super) cull_back_faces: Option<bool>,
    pub(super) environment: Option<String>,
    pub(super) shadows: Option<bool>,
    pub(super) transparency_layers: Option<u32>,
    pub(super) texture_cache_mb: Option<f64>,
    pub(super) max_open_files: Option<usize>,
    pub(super) on_missing: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileCamera {
    pub(super) position: V3,
    pub(super) look_at: V3,
    pub(super) up: Option<V3>,
    pub(super) fov_y: Option<f32>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileTexture {
    pub(super) name: String,
    pub(super) file: Option<PathBuf>,
    pub(super) pattern: Option<String>,
    pub(super) size: Option<u32>,
    pub(super) squares: Option<u32>,
    pub(super) colors: Option<[V3; 2]>,
    pub(super) filter: Option<String>,
    pub(super) wrap: Option<String>,
    pub(super) lod: Option<String>,
    pub(super) srgb: Option<bool>,
    pub(super) mip_filter: Option<String>,
    pub(super) procedural: Option<toml::Table>,
    pub(super) space: Option<String>,
    pub(super) volume: Option<PathBuf>,
    pub(super) region: Option<FileRegion>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileRegion {
    pub(super) min: V3,
    pub(super) max: V3,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileProcedural {
    pub(super) kind: String,
    pub(super) size: Option<f32>,
    pub(super) dimensions: Option<u32>,
    pub(super) k: Option<f32>,
    pub(super) frequency: Option<f32>,
    pub(super) octaves: Option<u32>,
    pub(super) colors: Option<[V3; 2]>,
    pub(super) antialias: Option<bool>,
    pub(super) texture: Option<String>,
    pub(super) cell: Option<f32>,
    pub(super) density: Option<f32>,
    pub(super) scale: Option<f32>,
    pub(super) seed: Option<u32>,
    pub(super) base: Option<V3>,
}

pub(super) const PROCEDURALS: [&str; 8] = [
    "wood",
    "marble",
    "bombing",
    "checker",
    "zone_plate",
    "noise",
    "turbulence",
    "texture_bombing",
];

/// A channel's table form: `{ texture = "name", ... }`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileChannel {
    pub(super) texture: String,
    pub(super) filter: Option<String>,
    pub(super) wrap: Option<String>,
    pub(super) lod: Option<String>,
    pub(super) scale: Option<FileScale2>,
    pub(super) offset: Option<V2>,
    pub(super) rotate: Option<f32>,
    pub(super) component: Option<String>,
    pub(super) factor: Option<FileScale4>,
    pub(super) invert: Option<bool>,
}

#[derive(Deserialize)]
#[serde(untagged)]
pub(super) enum FileScale2 {
    Uniform(f32),
    PerAxis(V2),
}

#[derive(Deserialize)]
#[serde(untagged)]
pub(super) enum FileScale4 {
    Uniform(f32),
    PerChannel(Vec<f32>),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileSolid {
    pub(super) solid: String,
    pub(super) ring_width: Option<f32>,
    pub(super) axis: Option<String>,
    pub(super) colors: Option<Vec<V3>>,
    pub(super) noise: Option<f32>,
    pub(super) frequency: Option<f32>,
    pub(super) turbulence: Option<f32>,
    pub(super) cell: Option<f32>,
    pub(super) density: Option<f32>,
    pub(super) min_radius: Option<f32>,
    pub(super) max_radius: Option<f32>,
    pub(super) seed: Option<u32>,
    pub(super) holes: Option<bool>,
    pub(super) base: Option<V3>,
}

pub(super) const SOLIDS: [&str; 3] = ["wood", "marble", "bombing"];

/// The keys each solid texture takes (besides `solid`).
pub(super) fn solid_keys(kind: &str) -> Option<&'static [&'static str]> {
    Some(match kind {
        "wood" => &["ring_width", "axis", "colors", "noise", "frequency"],
        "marble" => &["frequency", "turbulence", "colors"],
        "bombing" => &[
            "cell",
            "density",
            "min_radius",
            "max_radius",
            "seed",
            "holes",
            "base",
            "colors",
        ],
        _ => return None,
    })
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileMaterial {
    pub(super) name: String,
    pub(super) base_color: Option<toml::Value>,
    pub(super) lighting: Option<String>,
    pub(super) specular: Option<V3>,
    pub(super) shininess: Option<f32>,
    pub(super) gloss: Option<toml::Value>,
    pub(super) opacity: Option<toml::Value>,
    pub(super) alpha_mode: Option<String>,
    pub(super) alpha_cutoff: Option<f32>,
    pub(super) alpha_coverage: Option<bool>,
    pub(super) emission: Option<toml::Value>,
    pub(super) reflect: Option<FileReflect>,
    pub(super) diffuse_env: Option<String>,
    pub(super) detail: Option<String>,
    pub(super) height: Option<toml::Value>,
    pub(super) height_scale: Option<f32>,
    pub(super) normal_map: Option<toml::Value>,
    pub(super) normal_scale: Option<f32>,
    pub(super) steps: Option<FileSteps>,
    pub(super) self_shadow: Option<bool>,
    pub(super) offset_limiting: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileSteps {
    pub(super) linear: Option<u32>,
    pub(super) binary: Option<u32>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct FileTransform {
    pub(super) translate: Option<V3>,
    pub(super) rotate: Option<V3>,
    pub(super) scale: Option<FileScale>,
}

#[derive(Deserialize)]
#[serde(untagged)]
pub(super) enum FileScale {
    Uniform(f32),
    PerAxis(V3),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileObject {
    #[serde(rename = "type")]
    pub(super) kind: String,
    pub(super) material: Option<String>,
    pub(super) file: Option<PathBuf>,
    pub(super) lighting: Option<String>,
    #[serde(default)]
    pub(super) transform: FileTransform,
    pub(super) uv_scale: Option<V2>,
    pub(super) uv_offset: Option<V2>,
    pub(super) positions: Option<Vec<V3>>,
    pub(super) uvs: Option<Vec<V2>>,
    pub(super) size: Option<V2>,
    pub(super) segments: Option<u32>,
    pub(super) rings: Option<u32>,
    pub(super) patch: Option<String>,
    pub(super) points: Option<Vec<V3>>,
    pub(super) subdivisions: Option<u32>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileLight {
    #[serde(rename = "type")]
    pub(super) kind: String,
    pub(super) direction: Option<V3>,
    pub(super) position: Option<V3>,
    pub(super) color: Option<V3>,
}

pub(super) const OBJECT_TYPES: [&str; 10] = [
    "quad", "triangle", "plane", "cube", "sphere", "cylinder", "cone", "pyramid", "patch", "mesh",
];

pub(super) const LIGHT_TYPES: [&str; 3] = ["ambient", "directional", "point"];

pub(super) const PATTERNS: [&str; 5] = ["checker", "zone_plate", "test_card", "bricks", "fence"];
