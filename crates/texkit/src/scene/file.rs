//! Scene files (TOML). Strict: unknown keys and wrong types are errors that
//! name the key and the line. The schema:
//!
//! ```toml
//! [output]            # all optional
//! width = 512
//! height = 512
//! background = [0, 0, 0]        # linear RGB
//! spp = 1                       # N: N x N stratified samples a pixel, box-averaged
//! interp = "perspective"        # or "affine"
//! cull_back_faces = false
//! # environment = "sky"         # an environment seen where no surface is (instead of background)
//! shadows = false               # shadow rays to directional and point lights (through a BVH)
//! transparency_layers = 16      # A-buffer depth: transparent fragments kept a sub-pixel (1 to 256)
//!
//! [camera]
//! position = [0, 1, 3]
//! look_at = [0, 0, 0]
//! up = [0, 1, 0]                # optional, default +y
//! fov_y = 60                    # degrees, optional
//!
//! [[textures]]
//! name = "bricks"
//! file = "bricks.png"           # relative to the scene file; or, instead:
//! # pattern = "checker"         # built in: checker, zone_plate, test_card, bricks (a height field),
//! #                             # fence (a wire mesh with alpha; squares = cells)
//! # size = 256                  # pattern size in texels
//! # squares = 8                 # checker squares on a side
//! # colors = [[1, 1, 1], [0, 0, 0]]   # checker colours, linear RGB
//! filter = "trilinear"          # nearest, bilinear, trilinear, aniso, ewa, sat, convolve
//! wrap = "repeat"               # repeat, clamp, mirror, border
//! lod = "component"             # component, axis, diagonal
//! srgb = true                   # false for data textures
//! # procedural = { kind = "checker", size = 1, dimensions = 3, colors = [[..], [..]], antialias = true }
//! #   kinds: checker (size, dimensions 2 or 3), zone_plate (k), noise and turbulence
//! #   (frequency, octaves), the solid textures wood, marble, bombing (their keys), and
//! #   texture_bombing (texture = a raster texture's name, cell, density, scale, seed, base)
//! # space = "object"             # object, world or uv (procedural textures)
//! mip_filter = "box"            # box, kaiser, lanczos
//! # volume = "wood.tkv"         # instead: a raster solid texture (`texkit bake ... -o wood.tkv`), read at
//! # region = { min = [-1, -1, -1], max = [1, 1, 1] }   # the object-space box it fills;
//! #                             # filter nearest, trilinear or mipmapped (default), wrap as above
//!
//! [[materials]]
//! name = "wall"
//! # Every channel below takes: a number, [r, g, b] or [r, g, b, a] (linear),
//! # a texture's name (raster or procedural), a solid texture
//! # { solid = "wood" | "marble" | "bombing", ... }, or a raster texture read
//! # its own way: { texture = "bricks", filter = "ewa", wrap = "clamp", lod = "axis",
//! #   scale = [2, 1], offset = [0, 0], rotate = 30 (degrees), component = "r",
//! #   factor = 1 (or [r, g, b(, a)]), invert = false }
//! base_color = "bricks"         # colour; its alpha is the default opacity
//! # base_color = { solid = "wood", ring_width = 1, axis = "z", noise = 0, frequency = 1 }
//! # base_color = { solid = "marble", frequency = 4, turbulence = 4, colors = [[..], [..]] }
//! # base_color = { solid = "bombing", cell = 1, density = 0.6, min_radius = 0.2, max_radius = 0.5,
//! #                seed = 0, holes = false, base = [r, g, b], colors = [[..], [..], [..]] }
//! lighting = "lambert"          # unlit, lambert, phong
//! specular = [0.04, 0.04, 0.04] # phong
//! # gloss = 0.5                 # 0 rough to 1 polished (a channel), or instead:
//! shininess = 32                # the Blinn-Phong exponent (gloss = 1 - (2 / (n + 2))^(1/4))
//! # opacity = 0.5               # a channel (textures read alpha unless `component` says);
//! #                             # giving it makes alpha_mode "blend"
//! # alpha_mode = "opaque"       # opaque, mask (alpha test), blend (the A-buffer)
//! # alpha_cutoff = 0.5          # mask: opacity below this is discarded
//! # alpha_coverage = true       # mask: the opacity texture keeps its coverage on every level
//! # emission = [0, 0, 0]        # a channel, added after lighting
//!
//! # reflect = { envmap = "sky", reflectivity = 1 }  # mirror; reflectivity is a channel, 0 to 1
//! #                             # (without gloss or shininess, a reflective material is a perfect mirror)
//! # diffuse_env = "sky"         # diffuse light from an environment (SH9 irradiance)
//! # height = "bricks"           # a height texture (R; 1 = surface, 0 = deepest)
//! # height_scale = 0.05         # depth of h = 0 below the surface, in uv units
//! # normal_map = "normals"      # a tangent-space normal map (srgb = false), green up
//! # normal_scale = 1
//! # detail = "bump"             # none, bump, normal, horizon, parallax, pom, relief, displace
//! #                             # (default bump with a height, normal with a normal_map)
//! # steps = { linear = 16, binary = 6 }   # relief and pom searches
//! # self_shadow = true          # relief
//! # offset_limiting = false     # parallax (Welsh)
//!
//! [[environments]]
//! name = "sky"
//! file = "sky.exr"              # relative to the scene file; or, instead:
//! # generate = { kind = "cube", center = [0, 1, 0], size = 128 }   # cube, sphere, cylinder, latlong
//! kind = "latlong"              # the file's layout: latlong, cylinder, sphere, cube (4N x 3N cross)
//! filter = "trilinear"          # cube maps: nearest, bilinear, trilinear, aniso
//!
//! [[objects]]
//! type = "quad"                 # quad, triangle, plane, cube, sphere, cylinder, cone, pyramid, patch
//! material = "wall"
//! positions = [[-1, 0, 0], [1, 0, 0], [1, 1, 0], [-1, 1, 0]]
//! uvs = [[0, 1], [1, 1], [1, 0], [0, 0]]
//! uv_scale = [1, 1]             # any object: uv' = uv * uv_scale + uv_offset
//! uv_offset = [0, 0]
//! transform = { translate = [0, 0, 0], rotate = [0, 0, 0], scale = [1, 1, 1] }
//!
//! [[lights]]
//! type = "directional"          # ambient (color), directional (direction, color), point (position, color)
//! direction = [0, -1, -1]
//! color = [1, 1, 1]
//! ```
//!
//! Object keys by type: `mesh` file (.obj, .gltf or .glb; `material` is
//! optional and overrides the file's, `lighting` lights the glTF
//! materials); `quad` positions (4) and uvs (4, default the unit square); `triangle` positions (3) and uvs (3); `plane` size = [sx, sz];
//! `sphere` segments, rings; `cylinder`, `cone` segments; `patch` with
//! patch = "bilinear" (4 points) or "bezier" (16 points, default), points,
//! subdivisions.

use std::path::{Path, PathBuf};

use glam::{Mat4, Vec2, Vec3, Vec4};
use serde::Deserialize;

use super::{Camera, Light, Output, PendingEnvironment, Scene};
use crate::color::Rgba;
use crate::envmap::{EnvironmentMap, Generate};
use crate::error::{Error, Result};
use crate::geometry::{primitives, Mesh, Transform};
use crate::image::ColorSpace;
use crate::material::{AlphaMode, Channel, Component, Source};
use crate::material::{Lighting, Material};
use crate::raster::Interp;
use crate::texture::UvTransform;
use crate::texture::{FilterOptions, MipFilter, MipMap, Texture2D, Wrap2};

type V3 = [f32; 3];
type V2 = [f32; 2];

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileScene {
    #[serde(default)]
    output: FileOutput,
    camera: FileCamera,
    #[serde(default)]
    textures: Vec<FileTexture>,
    #[serde(default)]
    materials: Vec<FileMaterial>,
    #[serde(default)]
    objects: Vec<FileObject>,
    #[serde(default)]
    lights: Vec<FileLight>,
    #[serde(default)]
    environments: Vec<FileEnvironment>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileEnvironment {
    name: String,
    file: Option<PathBuf>,
    kind: Option<String>,
    filter: Option<String>,
    generate: Option<FileGenerate>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileGenerate {
    kind: String,
    center: V3,
    size: Option<u32>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileReflect {
    envmap: String,
    reflectivity: Option<toml::Value>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct FileOutput {
    width: Option<u32>,
    height: Option<u32>,
    background: Option<V3>,
    spp: Option<u32>,
    interp: Option<String>,
    cull_back_faces: Option<bool>,
    environment: Option<String>,
    shadows: Option<bool>,
    transparency_layers: Option<u32>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileCamera {
    position: V3,
    look_at: V3,
    up: Option<V3>,
    fov_y: Option<f32>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileTexture {
    name: String,
    file: Option<PathBuf>,
    pattern: Option<String>,
    size: Option<u32>,
    squares: Option<u32>,
    colors: Option<[V3; 2]>,
    filter: Option<String>,
    wrap: Option<String>,
    lod: Option<String>,
    srgb: Option<bool>,
    mip_filter: Option<String>,
    procedural: Option<toml::Table>,
    space: Option<String>,
    volume: Option<PathBuf>,
    region: Option<FileRegion>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileRegion {
    min: V3,
    max: V3,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileProcedural {
    kind: String,
    size: Option<f32>,
    dimensions: Option<u32>,
    k: Option<f32>,
    frequency: Option<f32>,
    octaves: Option<u32>,
    colors: Option<[V3; 2]>,
    antialias: Option<bool>,
    texture: Option<String>,
    cell: Option<f32>,
    density: Option<f32>,
    scale: Option<f32>,
    seed: Option<u32>,
    base: Option<V3>,
}

const PROCEDURALS: [&str; 8] = [
    "wood",
    "marble",
    "bombing",
    "checker",
    "zone_plate",
    "noise",
    "turbulence",
    "texture_bombing",
];

/// The base colour a `procedural = { kind = ... }` texture gives; `rasters`
/// names the raster textures (for texture bombing's stamp).
fn procedural(t: &FileTexture, table: &toml::Table, rasters: &[(&str, usize)]) -> Result<Source> {
    use crate::procedural::filtered::{Kind, Procedural, Space};
    let kind = table
        .get("kind")
        .and_then(toml::Value::as_str)
        .unwrap_or("");
    let space: Space = t
        .space
        .as_deref()
        .map(str::parse)
        .transpose()?
        .unwrap_or_default();
    let bad = |e: toml::de::Error| {
        Error::invalid("procedural texture", format!("texture '{}': {e}", t.name))
    };
    if SOLIDS.contains(&kind) {
        if space != Space::Object {
            return Err(Error::invalid(
                "procedural texture",
                format!(
                    "texture '{}': {kind} is a solid texture, evaluated in object space only",
                    t.name
                ),
            ));
        }
        let mut table = table.clone();
        table.remove("kind");
        table.insert("solid".into(), kind.into());
        let s: FileSolid = toml::Value::Table(table).try_into().map_err(bad)?;
        return Ok(Source::Solid(solid(&s)?));
    }
    let p: FileProcedural = toml::Value::Table(table.clone()).try_into().map_err(bad)?;
    if p.kind == "texture_bombing" {
        return texture_bombing(t, &p, space, rasters);
    }
    let nums = [p.size, p.k, p.frequency];
    if nums.iter().flatten().any(|v| !v.is_finite() || *v <= 0.0) {
        return Err(Error::invalid(
            "procedural texture",
            format!(
                "texture '{}': size, k and frequency must be positive numbers",
                t.name
            ),
        ));
    }
    let octaves = p
        .octaves
        .unwrap_or(if p.kind == "turbulence" { 6 } else { 1 });
    if !(1..=16).contains(&octaves) {
        return Err(Error::invalid(
            "octaves",
            format!("{octaves} in texture '{}'; expected 1 to 16", t.name),
        ));
    }
    let kind = match p.kind.as_str() {
        "checker" => Kind::Checker {
            size: p.size.unwrap_or(1.0),
            solid: match p
                .dimensions
                .unwrap_or(if space == Space::Uv { 2 } else { 3 })
            {
                2 => false,
                3 => true,
                d => {
                    return Err(Error::invalid(
                        "dimensions",
                        format!("{d} in texture '{}'; expected 2 or 3", t.name),
                    ))
                }
            },
        },
        "zone_plate" => Kind::ZonePlate {
            k: p.k.unwrap_or(1.0),
        },
        "noise" => Kind::Noise {
            frequency: p.frequency.unwrap_or(1.0),
            octaves,
        },
        "turbulence" => Kind::Turbulence {
            frequency: p.frequency.unwrap_or(1.0),
            octaves,
        },
        other => return Err(Error::unknown("procedural texture", other, &PROCEDURALS)),
    };
    if let Some(c) = &p.colors {
        finite("procedural texture colors", &c.concat())?;
    }
    let colors = p
        .colors
        .map_or([Vec3::ZERO, Vec3::ONE], |c| [v3(c[0]), v3(c[1])]);
    Ok(Source::Procedural(Procedural {
        kind,
        space,
        colors,
        antialias: p.antialias.unwrap_or(true),
    }))
}

/// A channel's table form: `{ texture = "name", ... }`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileChannel {
    texture: String,
    filter: Option<String>,
    wrap: Option<String>,
    lod: Option<String>,
    scale: Option<FileScale2>,
    offset: Option<V2>,
    rotate: Option<f32>,
    component: Option<String>,
    factor: Option<FileScale4>,
    invert: Option<bool>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum FileScale2 {
    Uniform(f32),
    PerAxis(V2),
}

#[derive(Deserialize)]
#[serde(untagged)]
enum FileScale4 {
    Uniform(f32),
    PerChannel(Vec<f32>),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileSolid {
    solid: String,
    ring_width: Option<f32>,
    axis: Option<String>,
    colors: Option<Vec<V3>>,
    noise: Option<f32>,
    frequency: Option<f32>,
    turbulence: Option<f32>,
    cell: Option<f32>,
    density: Option<f32>,
    min_radius: Option<f32>,
    max_radius: Option<f32>,
    seed: Option<u32>,
    holes: Option<bool>,
    base: Option<V3>,
}

const SOLIDS: [&str; 3] = ["wood", "marble", "bombing"];

fn solid(s: &FileSolid) -> Result<crate::procedural::solid::Solid> {
    use crate::procedural::solid::{Bombing, Solid};
    let nums = [
        s.ring_width,
        s.noise,
        s.frequency,
        s.turbulence,
        s.cell,
        s.density,
        s.min_radius,
        s.max_radius,
    ];
    if nums.iter().flatten().any(|v| !v.is_finite()) {
        return Err(Error::invalid(
            "solid texture",
            "its parameters must be finite numbers",
        ));
    }
    if let Some(c) = &s.colors {
        finite("solid texture colors", &c.concat())?;
    }
    if let Some(b) = &s.base {
        finite("solid texture base", b)?;
    }
    let colors = |n: usize| -> Result<Option<Vec<Vec3>>> {
        match &s.colors {
            Some(c) if c.len() != n => Err(Error::invalid(
                "solid texture colors",
                format!("{} given; {} expects {n}", c.len(), s.solid),
            )),
            Some(c) => Ok(Some(c.iter().map(|&c| v3(c)).collect())),
            None => Ok(None),
        }
    };
    // Start from the defaults of `Solid` and override what the file sets.
    let mut solid = match s.solid.as_str() {
        "wood" => Solid::wood(),
        "marble" => Solid::marble(),
        "bombing" => Solid::Bombing(Bombing::default()),
        other => return Err(Error::unknown("solid texture", other, &SOLIDS)),
    };
    match &mut solid {
        Solid::Wood {
            ring_width,
            axis,
            colors: c,
            noise,
            frequency,
        } => {
            if let Some(v) = colors(3)? {
                *c = [v[0], v[1], v[2]];
            }
            *axis = match s.axis.as_deref().unwrap_or("z") {
                "x" => 0,
                "y" => 1,
                "z" => 2,
                other => return Err(Error::unknown("wood axis", other, &["x", "y", "z"])),
            };
            *ring_width = s.ring_width.unwrap_or(*ring_width);
            if *ring_width <= 0.0 {
                return Err(Error::invalid(
                    "ring_width",
                    format!("{ring_width}; expected a positive number"),
                ));
            }
            *noise = s.noise.unwrap_or(*noise);
            *frequency = s.frequency.unwrap_or(*frequency);
        }
        Solid::Marble {
            frequency,
            turbulence,
            colors: c,
        } => {
            if let Some(v) = colors(2)? {
                *c = [v[0], v[1]];
            }
            *frequency = s.frequency.unwrap_or(*frequency);
            *turbulence = s.turbulence.unwrap_or(*turbulence);
        }
        Solid::Bombing(b) => {
            if let Some(v) = colors(3)? {
                b.colors = [v[0], v[1], v[2]];
            }
            b.cell = s.cell.unwrap_or(b.cell);
            b.density = s.density.unwrap_or(b.density);
            b.min_radius = s.min_radius.unwrap_or(b.min_radius);
            b.max_radius = s.max_radius.unwrap_or(b.max_radius);
            b.seed = s.seed.unwrap_or(b.seed);
            b.holes = s.holes.unwrap_or(b.holes);
            b.base = s.base.map_or(b.base, v3);
            if b.cell <= 0.0 {
                return Err(Error::invalid(
                    "cell",
                    format!("{}; expected a positive number", b.cell),
                ));
            }
            if !(0.0..=1.0).contains(&b.density) {
                return Err(Error::invalid(
                    "density",
                    format!("{}; expected 0 to 1", b.density),
                ));
            }
            if !(0.0 <= b.min_radius && b.min_radius <= b.max_radius && b.max_radius <= 1.0) {
                return Err(Error::invalid(
                    "radius",
                    format!(
                        "min_radius {} and max_radius {}; expected 0 <= min_radius <= max_radius <= 1 (cells)",
                        b.min_radius, b.max_radius
                    ),
                ));
            }
        }
    }
    Ok(solid)
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileMaterial {
    name: String,
    base_color: Option<toml::Value>,
    lighting: Option<String>,
    specular: Option<V3>,
    shininess: Option<f32>,
    gloss: Option<toml::Value>,
    opacity: Option<toml::Value>,
    alpha_mode: Option<String>,
    alpha_cutoff: Option<f32>,
    alpha_coverage: Option<bool>,
    emission: Option<toml::Value>,
    reflect: Option<FileReflect>,
    diffuse_env: Option<String>,
    detail: Option<String>,
    height: Option<toml::Value>,
    height_scale: Option<f32>,
    normal_map: Option<toml::Value>,
    normal_scale: Option<f32>,
    steps: Option<FileSteps>,
    self_shadow: Option<bool>,
    offset_limiting: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileSteps {
    linear: Option<u32>,
    binary: Option<u32>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct FileTransform {
    translate: Option<V3>,
    rotate: Option<V3>,
    scale: Option<FileScale>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum FileScale {
    Uniform(f32),
    PerAxis(V3),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileObject {
    #[serde(rename = "type")]
    kind: String,
    material: Option<String>,
    file: Option<PathBuf>,
    lighting: Option<String>,
    #[serde(default)]
    transform: FileTransform,
    uv_scale: Option<V2>,
    uv_offset: Option<V2>,
    positions: Option<Vec<V3>>,
    uvs: Option<Vec<V2>>,
    size: Option<V2>,
    segments: Option<u32>,
    rings: Option<u32>,
    patch: Option<String>,
    points: Option<Vec<V3>>,
    subdivisions: Option<u32>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileLight {
    #[serde(rename = "type")]
    kind: String,
    direction: Option<V3>,
    position: Option<V3>,
    color: Option<V3>,
}

const OBJECT_TYPES: [&str; 10] = [
    "quad", "triangle", "plane", "cube", "sphere", "cylinder", "cone", "pyramid", "patch", "mesh",
];
const LIGHT_TYPES: [&str; 3] = ["ambient", "directional", "point"];
const PATTERNS: [&str; 5] = ["checker", "zone_plate", "test_card", "bricks", "fence"];

fn v3(a: V3) -> Vec3 {
    Vec3::from_array(a)
}

fn finite(what: &str, values: &[f32]) -> Result<()> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(Error::invalid(
            "scene",
            format!("{what} holds a NaN or infinite number"),
        ))
    }
}

impl Scene {
    /// Reads a scene file; texture files are found relative to it.
    pub fn load(path: impl AsRef<Path>) -> Result<Scene> {
        let path = path.as_ref();
        let text = crate::limits::read_input_text(path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        Scene::from_toml(&text, dir).map_err(|e| match e {
            Error::InvalidArgument {
                what: "scene file",
                message,
            } => Error::InvalidArgument {
                what: "scene file",
                message: format!("{}: {message}", path.display()),
            },
            other => other,
        })
    }

    /// Parses a scene from TOML text; relative texture paths start at `dir`.
    pub fn from_toml(text: &str, dir: &Path) -> Result<Scene> {
        let file: FileScene =
            toml::from_str(text).map_err(|e| Error::invalid("scene file", toml_error(text, &e)))?;
        build(file, &Files { dir, root: None })
    }

    /// [`Scene::from_toml`] for untrusted text (the playground's scenes):
    /// every file it names (textures, models, volumes, environment maps,
    /// and a glTF model's buffers and images) must resolve, after symbolic
    /// links are followed, inside `dir`. Anything else is refused with an
    /// error that names the file as written, never an absolute path.
    pub fn from_toml_within(text: &str, dir: &Path) -> Result<Scene> {
        let root = dir.canonicalize().map_err(|e| Error::io(dir, e))?;
        let file: FileScene =
            toml::from_str(text).map_err(|e| Error::invalid("scene file", toml_error(text, &e)))?;
        build(
            file,
            &Files {
                dir,
                root: Some(&root),
            },
        )
    }
}

/// A TOML error as one line: `line L, column C: message`. The toml
/// crate's own text quotes the source over several lines.
fn toml_error(text: &str, e: &toml::de::Error) -> String {
    let message = e.message().trim().replace('\n', "; ");
    match e.span() {
        Some(span) => {
            let before = text.get(..span.start).unwrap_or(text);
            let line = before.matches('\n').count() + 1;
            let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
            format!("line {line}, column {column}: {message}")
        }
        None => message,
    }
}

impl crate::procedural::solid::Solid {
    /// A solid texture from the TOML keys a scene file's
    /// `base_color = { solid = ... }` table takes (without the braces),
    /// e.g. `solid = "wood"` and `ring_width = 0.2` on separate lines.
    pub fn from_toml(text: &str) -> Result<Self> {
        let s: FileSolid =
            toml::from_str(text).map_err(|e| Error::invalid("solid texture", e.to_string()))?;
        solid(&s)
    }
}

fn texture_bombing(
    t: &FileTexture,
    p: &FileProcedural,
    space: crate::procedural::filtered::Space,
    rasters: &[(&str, usize)],
) -> Result<Source> {
    use crate::procedural::texture_bombing::TextureBombing;
    let what = format!("texture '{}'", t.name);
    if space != crate::procedural::filtered::Space::Uv && t.space.is_some() {
        return Err(Error::invalid(
            "procedural texture",
            format!("{what}: texture_bombing stamps in uv space only"),
        ));
    }
    let stamp = p.texture.as_deref().ok_or_else(|| {
        Error::invalid(
            "procedural texture",
            format!("{what}: texture_bombing needs texture = \"a raster texture's name\""),
        )
    })?;
    let texture = find(rasters, "raster texture", stamp, &what)?;
    let b = TextureBombing {
        texture,
        cell: p.cell.unwrap_or(0.25),
        density: p.density.unwrap_or(0.8),
        scale: p.scale.unwrap_or(0.8),
        seed: p.seed.unwrap_or(0),
        base: p.base.map_or(Vec3::ONE, v3),
    };
    finite("texture_bombing", &[b.cell, b.density, b.scale])?;
    finite("texture_bombing base", &b.base.to_array())?;
    if b.cell <= 0.0 || !(0.0..=1.0).contains(&b.density) || b.scale <= 0.0 || b.scale > 1.0 {
        return Err(Error::invalid(
            "texture_bombing",
            format!(
                "{what}: cell {}, density {}, scale {}; expected cell > 0, density 0 to 1, scale in (0, 1]",
                b.cell, b.density, b.scale
            ),
        ));
    }
    Ok(Source::TextureBombing(b))
}

/// Where a scene's files are found, and the folder they must stay inside
/// when the scene is untrusted.
struct Files<'a> {
    dir: &'a Path,
    root: Option<&'a Path>,
}

impl Files<'_> {
    /// The path of `file` as a scene names it.
    fn path(&self, file: &Path) -> Result<PathBuf> {
        let path = self.dir.join(file);
        match self.root {
            None => Ok(path),
            Some(root) => crate::limits::within(root, &path, &file.to_string_lossy()),
        }
    }
}

fn build(f: FileScene, dir: &Files) -> Result<Scene> {
    let o = &f.output;
    let output = Output {
        width: o.width.unwrap_or(512),
        height: o.height.unwrap_or(512),
        background: v3(o.background.unwrap_or([0.0; 3])),
        spp: o.spp.unwrap_or(1),
        interp: o
            .interp
            .as_deref()
            .map(str::parse)
            .transpose()?
            .unwrap_or(Interp::Perspective),
        cull_back_faces: o.cull_back_faces.unwrap_or(false),
        environment: None,
        shadows: o.shadows.unwrap_or(false),
        transparency_layers: o.transparency_layers.unwrap_or(16),
    };
    finite("output.background", &output.background.to_array())?;
    let c = &f.camera;
    let camera = Camera {
        position: v3(c.position),
        look_at: v3(c.look_at),
        up: v3(c.up.unwrap_or([0.0, 1.0, 0.0])),
        fov_y: c.fov_y.unwrap_or(60.0),
    };
    camera.view(output.width, output.height)?;
    let mut scene = Scene::new(camera, output);

    let textures = named("texture", f.textures.iter().map(|t| t.name.as_str()))?;
    // What each named texture gives a material: a raster texture's index or
    // a procedural texture. Rasters first, so procedural textures may name
    // them (texture bombing's stamp).
    let mut texture_colors = vec![Source::Constant(Vec4::ONE); f.textures.len()];
    let mut rasters = Vec::new();
    for (i, t) in f.textures.iter().enumerate() {
        if let Some(file) = &t.volume {
            texture_colors[i] = volume(&mut scene, t, &dir.path(file)?)?;
            continue;
        }
        if t.region.is_some() {
            return Err(Error::invalid(
                "texture",
                format!("'{}': region is for volume textures", t.name),
            ));
        }
        if t.procedural.is_some() {
            if t.file.is_some() || t.pattern.is_some() {
                return Err(Error::invalid(
                    "texture",
                    format!("'{}' has procedural and file or pattern; give one", t.name),
                ));
            }
            continue;
        }
        if t.space.is_some() {
            return Err(Error::invalid(
                "texture",
                format!("'{}': space is for procedural textures", t.name),
            ));
        }
        rasters.push((t.name.as_str(), scene.textures.len()));
        texture_colors[i] = Source::Texture(scene.textures.len());
        scene.add_texture(texture(t, dir)?);
    }
    for (i, t) in f.textures.iter().enumerate() {
        if let Some(table) = &t.procedural {
            texture_colors[i] = procedural(t, table, &rasters)?;
        }
    }
    let environments = named(
        "environment",
        f.environments.iter().map(|e| e.name.as_str()),
    )?;
    if let Some(name) = &o.environment {
        scene.output.environment = Some(find(&environments, "environment", name, "output")?);
    }
    let materials = named("material", f.materials.iter().map(|m| m.name.as_str()))?;
    for m in &f.materials {
        let user = format!("material '{}'", m.name);
        let mut sources = Sources {
            scene: &mut scene,
            textures: &textures,
            named: &texture_colors,
            user: &user,
        };
        let mut mat = Material::constant(Vec3::ONE);
        if let Some(v) = &m.base_color {
            mat.base_color = sources.channel("base_color", v)?;
        }
        if let Some(v) = &m.opacity {
            let mut c = sources.channel("opacity", v)?;
            if c.source.texture().is_some() && !channel_sets(v, "component") {
                c.component = Component::A;
            }
            mat.opacity = Some(c);
            mat.alpha_mode = AlphaMode::Blend;
        }
        if let Some(v) = &m.emission {
            mat.emission = sources.channel("emission", v)?;
        }
        match (&m.gloss, m.shininess) {
            (Some(_), Some(_)) => {
                return Err(Error::invalid(
                    "scene",
                    format!("{user} sets gloss and shininess; give one (gloss 0 to 1, or a Blinn-Phong exponent)"),
                ))
            }
            (Some(v), None) => mat.gloss = sources.channel("gloss", v)?,
            (None, Some(s)) => {
                if !(s.is_finite() && s >= 0.0) {
                    return Err(Error::invalid(
                        "scene",
                        format!("{user} shininess {s}; expected a number >= 0"),
                    ));
                }
                mat.gloss = Channel::scalar(crate::material::gloss_of_shininess(s));
            }
            // A reflective material without a gloss is a perfect mirror.
            (None, None) if m.reflect.is_some() => mat.gloss = Channel::scalar(1.0),
            (None, None) => {}
        }
        if let Some(r) = &m.reflect {
            let reflectivity = match &r.reflectivity {
                Some(v) => sources.channel("reflectivity", v)?,
                None => Channel::scalar(1.0),
            };
            if let Some(k) = reflectivity.constant_scalar() {
                if !(0.0..=1.0).contains(&k) {
                    return Err(Error::invalid(
                        "scene",
                        format!("{user} reflectivity {k}; expected 0 to 1"),
                    ));
                }
            }
            mat.reflect = Some(crate::material::Reflect {
                environment: find(&environments, "environment", &r.envmap, &user)?,
                reflectivity,
            });
        }
        mat.lighting = m
            .lighting
            .as_deref()
            .map(str::parse)
            .transpose()?
            .unwrap_or(Lighting::Unlit);
        if let Some(s) = m.specular {
            finite("specular", &s)?;
            mat.specular = v3(s);
        }
        if let Some(a) = &m.alpha_mode {
            mat.alpha_mode = a.parse()?;
        }
        if let Some(c) = m.alpha_cutoff {
            if !(0.0..=1.0).contains(&c) {
                return Err(Error::invalid(
                    "scene",
                    format!("{user} alpha_cutoff {c}; expected 0 to 1"),
                ));
            }
            mat.alpha_cutoff = c;
        }
        mat.alpha_coverage = m.alpha_coverage.unwrap_or(true);
        if let Some(name) = &m.diffuse_env {
            mat.diffuse_env = Some(find(&environments, "environment", name, &user)?);
        }
        let maps = [("height", &m.height), ("normal_map", &m.normal_map)]
            .map(|(key, v)| v.as_ref().map(|v| sources.detail_map(key, v)).transpose());
        let [height, normal_map] = maps;
        let (height, normal_map) = (height?, normal_map?);
        preserve_coverage(&mut scene, &mut mat)?;
        mat.detail = detail(&mut scene, m, height, normal_map, &user)?;
        scene.add_material(mat);
    }
    for (i, ob) in f.objects.iter().enumerate() {
        let context = |e: Error| match e {
            Error::InvalidArgument { what, message } => Error::invalid(
                "scene",
                format!("object {} ({}): {what}: {message}", i + 1, ob.kind),
            ),
            other => other,
        };
        let material = match &ob.material {
            Some(name) => Some(find(
                &materials,
                "material",
                name,
                &format!("object {}", i + 1),
            )?),
            None if ob.kind == "mesh" => None,
            None => {
                return Err(Error::invalid(
                    "scene",
                    format!("object {} ({}) needs a `material`", i + 1, ob.kind),
                ))
            }
        };
        if ob.kind == "mesh" {
            mesh_object(&mut scene, ob, material, dir).map_err(context)?;
        } else {
            let (mesh, placed) = object(ob).map_err(context)?;
            scene.add_placed_object(mesh, material.expect("required above"), placed);
        }
    }
    for l in &f.lights {
        scene.lights.push(light(l)?);
    }
    for e in &f.environments {
        let pending = environment(e, dir).map_err(|err| match err {
            Error::InvalidArgument { what, message } => Error::invalid(
                "scene",
                format!("environment '{}': {what}: {message}", e.name),
            ),
            other => other,
        })?;
        match pending {
            PendingEnvironment::Loaded(map) => {
                scene.add_environment(map);
            }
            generate => scene.pending_environments.push(generate),
        }
    }
    Ok(scene)
}

/// What a material's channels can name: the scene's textures so far.
struct Sources<'a> {
    scene: &'a mut Scene,
    textures: &'a [(&'a str, usize)],
    named: &'a [Source],
    user: &'a str,
}

/// The forms a channel takes, for error messages.
const CHANNEL_FORMS: &str = "a number, [r, g, b] or [r, g, b, a] (linear), a texture's name, \
    { texture = \"name\", filter, wrap, lod, scale, offset, rotate, component, factor, invert } \
    or { solid = \"wood\" | \"marble\" | \"bombing\", ... }";

impl Sources<'_> {
    /// Channel `key` of the material from its TOML value.
    fn channel(&mut self, key: &str, v: &toml::Value) -> Result<Channel> {
        let bad =
            |message: String| Error::invalid("scene", format!("{} {key}: {message}", self.user));
        match v {
            toml::Value::Integer(_) | toml::Value::Float(_) => {
                let x = v
                    .as_float()
                    .unwrap_or_else(|| v.as_integer().unwrap_or(0) as f64)
                    as f32;
                finite(&format!("{} {key}", self.user), &[x])?;
                Ok(Channel::scalar(x))
            }
            toml::Value::Array(a) => {
                let x: Vec<f32> = a
                    .iter()
                    .map(|e| e.as_float().or_else(|| e.as_integer().map(|i| i as f64)))
                    .collect::<Option<Vec<f64>>>()
                    .ok_or_else(|| bad("an array must hold numbers".into()))?
                    .into_iter()
                    .map(|x| x as f32)
                    .collect();
                finite(&format!("{} {key}", self.user), &x)?;
                match x[..] {
                    [r, g, b] => Ok(Channel::constant(Vec4::new(r, g, b, 1.0))),
                    [r, g, b, a] => Ok(Channel::constant(Vec4::new(r, g, b, a))),
                    _ => Err(bad(format!(
                        "{} numbers given; expected 3 (RGB) or 4 (RGBA)",
                        x.len()
                    ))),
                }
            }
            toml::Value::String(name) => Ok(Channel::of(self.named_source(name)?)),
            toml::Value::Table(t) if t.contains_key("solid") => {
                let sol: FileSolid = v
                    .clone()
                    .try_into()
                    .map_err(|e: toml::de::Error| bad(e.to_string()))?;
                Ok(Channel::of(Source::Solid(solid(&sol)?)))
            }
            toml::Value::Table(_) => {
                let c: FileChannel = v
                    .clone()
                    .try_into()
                    .map_err(|e: toml::de::Error| bad(format!("{e}; expected {CHANNEL_FORMS}")))?;
                self.table(key, &c)
            }
            _ => Err(bad(format!("expected {CHANNEL_FORMS}"))),
        }
    }

    fn named_source(&self, name: &str) -> Result<Source> {
        Ok(self.named[find(self.textures, "texture", name, self.user)?])
    }

    /// A height or normal map: a raster texture's name or the `{ texture =
    /// ... }` form without component, factor or invert.
    fn detail_map(&mut self, key: &str, v: &toml::Value) -> Result<Channel> {
        let c = self.channel(key, v)?;
        let plain = c.component == Component::R && c.factor == Vec4::ONE && !c.invert;
        match c.source {
            Source::Texture(_) if plain => Ok(c),
            Source::Texture(_) => Err(Error::invalid(
                "scene",
                format!("{} {key}: component, factor and invert are for colour and scalar channels; a {key} reads its texture as it is", self.user),
            )),
            _ => Err(Error::invalid(
                "scene",
                format!(
                    "{} {key}: expected a raster texture's name or {{ texture = \"name\", filter, wrap, lod, scale, offset, rotate }} \
                     (surface detail marches through a raster height field; bake a procedural one with `texkit bake`)",
                    self.user
                ),
            )),
        }
    }

    /// The `{ texture = ... }` form.
    fn table(&mut self, key: &str, c: &FileChannel) -> Result<Channel> {
        let mut ch = Channel::of(self.named_source(&c.texture)?);
        if c.filter.is_some() || c.wrap.is_some() || c.lod.is_some() {
            let Source::Texture(t) = ch.source else {
                return Err(Error::invalid(
                    "scene",
                    format!(
                        "{} {key}: filter, wrap and lod are for raster textures; '{}' is procedural",
                        self.user, c.texture
                    ),
                ));
            };
            // The channel's own copy of the texture (the pyramid is shared).
            let mut tex = self.scene.textures[t].clone();
            if let Some(f) = &c.filter {
                tex = tex.with_filter(f.parse::<FilterOptions>()?);
            }
            if let Some(l) = &c.lod {
                let options = tex.filter().with_lod(l.parse()?);
                tex = tex.with_filter(options);
            }
            if let Some(w) = &c.wrap {
                tex = tex.with_wrap(w.parse::<crate::texture::WrapMode>()?);
            }
            ch.source = Source::Texture(self.scene.add_texture(tex));
        }
        let scale = match c.scale {
            None => Vec2::ONE,
            Some(FileScale2::Uniform(s)) => Vec2::splat(s),
            Some(FileScale2::PerAxis(s)) => Vec2::from_array(s),
        };
        ch.transform = UvTransform {
            scale,
            offset: Vec2::from_array(c.offset.unwrap_or([0.0; 2])),
            rotation: c.rotate.unwrap_or(0.0).to_radians(),
        };
        let t = &ch.transform;
        finite(
            &format!("{} {key} scale, offset and rotate", self.user),
            &[t.scale.x, t.scale.y, t.offset.x, t.offset.y, t.rotation],
        )?;
        if let Some(comp) = &c.component {
            ch.component = comp.parse()?;
        }
        ch.factor = match &c.factor {
            None => Vec4::ONE,
            Some(FileScale4::Uniform(f)) => Vec4::splat(*f),
            Some(FileScale4::PerChannel(f)) => match f[..] {
                [r, g, b] => Vec4::new(r, g, b, 1.0),
                [r, g, b, a] => Vec4::new(r, g, b, a),
                _ => {
                    return Err(Error::invalid(
                        "scene",
                        format!(
                            "{} {key} factor: {} numbers; expected 1, 3 or 4",
                            self.user,
                            f.len()
                        ),
                    ))
                }
            },
        };
        finite(
            &format!("{} {key} factor", self.user),
            &ch.factor.to_array(),
        )?;
        ch.invert = c.invert.unwrap_or(false);
        Ok(ch)
    }
}

/// Whether a channel's TOML value is a table that sets `key`.
fn channel_sets(v: &toml::Value, key: &str) -> bool {
    v.as_table().is_some_and(|t| t.contains_key(key))
}

/// A mask material whose opacity is read from a raster texture gets its
/// own copy of the texture whose pyramid keeps the cutout's coverage
/// (Castano 2010), unless `alpha_coverage = false`.
fn preserve_coverage(scene: &mut Scene, m: &mut Material) -> Result<()> {
    if m.alpha_mode != AlphaMode::Mask || !m.alpha_coverage {
        return Ok(());
    }
    let channel = match &mut m.opacity {
        Some(c) => c,
        None => {
            let mut c = m.base_color;
            c.component = Component::A;
            m.opacity = Some(c);
            m.opacity.as_mut().expect("just set")
        }
    };
    let Source::Texture(t) = channel.source else {
        return Ok(());
    };
    let component = match channel.component {
        Component::R => 0,
        Component::G => 1,
        Component::B => 2,
        Component::A => 3,
        Component::Luminance => return Ok(()),
    };
    // The test is on value x factor; the pyramid stores value.
    let f = channel.factor.to_array()[component];
    if f <= 0.0 || channel.invert {
        return Ok(());
    }
    let tex = scene.textures[t].with_alpha_coverage(component, m.alpha_cutoff / f)?;
    channel.source = Source::Texture(scene.add_texture(tex));
    Ok(())
}

/// A material's surface detail; builds its horizon map when it needs one.
fn detail(
    scene: &mut Scene,
    m: &FileMaterial,
    height: Option<Channel>,
    normal_map: Option<Channel>,
    user: &str,
) -> Result<crate::surface::Detail> {
    use crate::surface::{Detail, DetailKind, HorizonMap};
    let mut d = Detail::default();
    let index = |c: &Channel| c.source.texture().expect("detail_map gives rasters");
    d.height = height.as_ref().map(index);
    d.normal_map = normal_map.as_ref().map(index);
    let transforms: Vec<UvTransform> = [height, normal_map]
        .iter()
        .flatten()
        .map(|c| c.transform)
        .collect();
    if let [a, b] = transforms[..] {
        if a != b {
            return Err(Error::invalid(
                "scene",
                format!("{user}: the height and normal_map are read through one uv transform; give both the same scale, offset and rotate"),
            ));
        }
    }
    d.transform = transforms.first().copied().unwrap_or_default();
    d.kind = match &m.detail {
        Some(k) => k.parse()?,
        None if d.normal_map.is_some() => DetailKind::Normal,
        None if d.height.is_some() => DetailKind::Bump,
        None => DetailKind::None,
    };
    if let Some(k) = m.height_scale {
        d.height_scale = k;
    }
    if let Some(k) = m.normal_scale {
        d.normal_scale = k;
    }
    if let Some(s) = &m.steps {
        d.linear_steps = s.linear.unwrap_or(d.linear_steps);
        d.binary_steps = s.binary.unwrap_or(d.binary_steps);
    }
    d.self_shadow = m.self_shadow.unwrap_or(true);
    d.offset_limiting = m.offset_limiting.unwrap_or(false);
    let context = |e: Error| match e {
        Error::InvalidArgument { what, message } => {
            Error::invalid("scene", format!("{user}: {what}: {message}"))
        }
        other => other,
    };
    if d.kind == DetailKind::Horizon {
        if let Some(h) = d.height {
            let map = HorizonMap::build(&scene.textures[h], d.height_scale).map_err(context)?;
            scene.horizon_maps.push(map);
            d.horizon = Some(scene.horizon_maps.len() - 1);
        }
    }
    crate::surface::check(&d, scene.textures.len(), scene.horizon_maps.len()).map_err(context)?;
    Ok(d)
}

/// Environment `e`: read from its file, or described for
/// `render::bake_environments` to make from the scene.
fn environment(e: &FileEnvironment, dir: &Files) -> Result<PendingEnvironment> {
    let filter: Option<FilterOptions> = e.filter.as_deref().map(str::parse).transpose()?;
    match (&e.file, &e.generate) {
        (Some(file), None) => {
            let kind = e
                .kind
                .as_deref()
                .map(str::parse)
                .transpose()?
                .unwrap_or_default();
            let map = EnvironmentMap::load(dir.path(file)?, kind)?;
            Ok(PendingEnvironment::Loaded(match filter {
                Some(f) => map.with_filter(f)?,
                None => map,
            }))
        }
        (None, Some(g)) => {
            if e.kind.is_some() {
                return Err(Error::invalid(
                    "environment",
                    "`kind` is the layout of a file; a generated map has generate.kind",
                ));
            }
            Ok(PendingEnvironment::Generate {
                name: e.name.clone(),
                generate: Generate {
                    kind: g.kind.parse()?,
                    center: v3(g.center),
                    size: g.size.unwrap_or(128),
                },
                filter,
            })
        }
        _ => Err(Error::invalid(
            "environment",
            "give `file` or `generate` (one of them)",
        )),
    }
}

/// Index by name, in file order; two entries with one name are an error.
fn named<'a>(kind: &str, names: impl Iterator<Item = &'a str>) -> Result<Vec<(&'a str, usize)>> {
    let mut seen: Vec<(&str, usize)> = Vec::new();
    for (i, name) in names.enumerate() {
        if seen.iter().any(|(n, _)| *n == name) {
            return Err(Error::invalid(
                "scene",
                format!("two {kind}s are named '{name}'"),
            ));
        }
        seen.push((name, i));
    }
    Ok(seen)
}

/// The index of `name`, or an error from `user` that lists the defined names.
fn find(index: &[(&str, usize)], kind: &str, name: &str, user: &str) -> Result<usize> {
    index
        .iter()
        .find(|(n, _)| *n == name)
        .map(|&(_, i)| i)
        .ok_or_else(|| {
            let names: Vec<&str> = index.iter().map(|(n, _)| *n).collect();
            Error::invalid(
                "scene",
                format!(
                    "{user} uses {kind} '{name}', which is not defined; the {kind}s are: {}",
                    names.join(", ")
                ),
            )
        })
}

/// A raster solid texture (`volume = "file.tkv"`) over its object-space
/// `region` (default the cube [-1, 1]^3), with `filter` nearest, trilinear
/// or mipmapped (default) and `wrap` (default repeat).
fn volume(scene: &mut Scene, t: &FileTexture, file: &Path) -> Result<Source> {
    use crate::material::{VolumeFilter, VolumeSource};
    use crate::texture::volume::{Texture3D, Volume};
    if t.file.is_some() || t.pattern.is_some() || t.procedural.is_some() || t.lod.is_some() {
        return Err(Error::invalid(
            "texture",
            format!("'{}': a volume takes region, filter and wrap only", t.name),
        ));
    }
    let (min, max) = t
        .region
        .as_ref()
        .map_or((Vec3::splat(-1.0), Vec3::ONE), |r| (v3(r.min), v3(r.max)));
    finite("volume region", &[min.to_array(), max.to_array()].concat())?;
    if (max - min).min_element() <= 0.0 {
        return Err(Error::invalid(
            "texture",
            format!(
                "'{}': region max {max} must exceed min {min} on every axis",
                t.name
            ),
        ));
    }
    let filter: VolumeFilter = t
        .filter
        .as_deref()
        .map(str::parse)
        .transpose()?
        .unwrap_or_default();
    let wrap: crate::texture::WrapMode = t
        .wrap
        .as_deref()
        .map(str::parse)
        .transpose()?
        .unwrap_or_default();
    scene
        .volumes
        .push(Texture3D::new(Volume::read(file)?).with_wrap([wrap; 3]));
    Ok(Source::Volume(VolumeSource {
        volume: scene.volumes.len() - 1,
        min,
        max,
        filter,
    }))
}

fn texture(t: &FileTexture, dir: &Files) -> Result<Texture2D> {
    let filter: FilterOptions = match &t.filter {
        Some(f) => f.parse()?,
        None => FilterOptions::default(),
    };
    let filter = match &t.lod {
        Some(l) => filter.with_lod(l.parse()?),
        None => filter,
    };
    let wrap = Wrap2::both(
        t.wrap
            .as_deref()
            .map(str::parse)
            .transpose()?
            .unwrap_or_default(),
    );
    let mip_filter: MipFilter = t
        .mip_filter
        .as_deref()
        .map(str::parse)
        .transpose()?
        .unwrap_or_default();
    let space = if t.srgb.unwrap_or(true) {
        ColorSpace::Srgb
    } else {
        ColorSpace::Linear
    };
    let tex = match (&t.file, &t.pattern) {
        (Some(file), None) => Texture2D::load(dir.path(file)?, space, mip_filter, wrap)?,
        (None, Some(p)) => {
            let size = t.size.unwrap_or(256);
            if !(1..=4096).contains(&size) {
                return Err(Error::invalid(
                    "scene",
                    format!("texture '{}' size {size}; expected 1 to 4096", t.name),
                ));
            }
            let img = match p.as_str() {
                "checker" => {
                    let [a, b] = t.colors.unwrap_or([[1.0; 3], [0.0; 3]]);
                    finite("checker colors", &[a, b].concat())?;
                    let squares = t.squares.unwrap_or(8).clamp(1, size);
                    crate::procedural::pattern::checker_image(
                        size,
                        squares,
                        Rgba::new(a[0], a[1], a[2], 1.0),
                        Rgba::new(b[0], b[1], b[2], 1.0),
                    )?
                }
                "zone_plate" => crate::procedural::pattern::zone_plate_image(size)?,
                "test_card" => crate::procedural::pattern::test_card(size)?,
                "bricks" => crate::procedural::pattern::bricks_height(size)?,
                "fence" => crate::procedural::pattern::fence(size, t.squares.unwrap_or(8))?,
                other => return Err(Error::unknown("texture pattern", other, &PATTERNS)),
            };
            Texture2D::new(MipMap::from_image(img, mip_filter, wrap)?).with_wrap(wrap)
        }
        _ => {
            return Err(Error::invalid(
                "scene",
                format!(
                    "texture '{}' needs exactly one of `file` (an image) or `pattern` ({})",
                    t.name,
                    PATTERNS.join(", ")
                ),
            ))
        }
    };
    Ok(tex.with_filter(filter))
}

fn points<const N: usize>(what: &'static str, p: &Option<Vec<V3>>) -> Result<[Vec3; N]> {
    let p = p
        .as_ref()
        .ok_or_else(|| Error::invalid(what, format!("missing; expected {N} points [x, y, z]")))?;
    if p.len() != N {
        return Err(Error::invalid(
            what,
            format!("{} points given; expected {N}", p.len()),
        ));
    }
    finite(what, &p.concat())?;
    Ok(std::array::from_fn(|i| v3(p[i])))
}

fn uvs<const N: usize>(u: &Option<Vec<V2>>, default: [V2; N]) -> Result<[Vec2; N]> {
    let u = match u {
        Some(u) if u.len() != N => {
            return Err(Error::invalid(
                "uvs",
                format!("{} pairs given; expected {N}", u.len()),
            ))
        }
        Some(u) => u.clone(),
        None => default.to_vec(),
    };
    finite("uvs", &u.concat())?;
    Ok(std::array::from_fn(|i| Vec2::from_array(u[i])))
}

fn object(o: &FileObject) -> Result<(Mesh, Mat4)> {
    if o.file.is_some() || o.lighting.is_some() {
        return Err(Error::invalid(
            "keys",
            "`file` and `lighting` belong to mesh objects only",
        ));
    }
    let seg = o.segments.unwrap_or(64);
    let mesh = match o.kind.as_str() {
        "quad" => primitives::quad(
            points("positions", &o.positions)?,
            uvs(&o.uvs, [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]])?,
        ),
        "triangle" => primitives::triangle(
            points("positions", &o.positions)?,
            uvs(&o.uvs, [[0.0, 1.0], [1.0, 1.0], [0.5, 0.0]])?,
        ),
        "plane" => {
            let [sx, sz] = o.size.unwrap_or([2.0, 2.0]);
            if !(sx.is_finite() && sz.is_finite() && sx > 0.0 && sz > 0.0) {
                return Err(Error::invalid(
                    "size",
                    format!("[{sx}, {sz}]; expected two positive numbers"),
                ));
            }
            primitives::plane(sx, sz)
        }
        "cube" => primitives::cube(),
        "sphere" => primitives::sphere(seg, o.rings.unwrap_or(seg / 2))?,
        "cylinder" => primitives::cylinder(seg)?,
        "cone" => primitives::cone(seg)?,
        "pyramid" => primitives::pyramid(),
        "patch" => {
            let n = o.subdivisions.unwrap_or(16);
            match o.patch.as_deref().unwrap_or("bezier") {
                "bilinear" => primitives::bilinear_patch(points("points", &o.points)?, n)?,
                "bezier" => primitives::bezier_patch(&points("points", &o.points)?, n)?,
                other => return Err(Error::unknown("patch kind", other, &["bilinear", "bezier"])),
            }
        }
        other => return Err(Error::unknown("object type", other, &OBJECT_TYPES)),
    };
    let mut mesh = mesh;
    if o.uv_scale.is_some() || o.uv_offset.is_some() {
        let s = Vec2::from_array(o.uv_scale.unwrap_or([1.0, 1.0]));
        let t = Vec2::from_array(o.uv_offset.unwrap_or([0.0, 0.0]));
        finite("uv_scale and uv_offset", &[s.x, s.y, t.x, t.y])?;
        for v in &mut mesh.vertices {
            v.uv = v.uv * s + t;
        }
    }
    let m = transform(&o.transform)?.matrix();
    Ok((mesh.transformed(m), m))
}

fn transform(tr: &FileTransform) -> Result<Transform> {
    let t = Transform {
        translate: v3(tr.translate.unwrap_or([0.0; 3])),
        rotate: v3(tr.rotate.unwrap_or([0.0; 3])),
        scale: match tr.scale {
            None => Vec3::ONE,
            Some(FileScale::Uniform(s)) => Vec3::splat(s),
            Some(FileScale::PerAxis(s)) => v3(s),
        },
    };
    finite(
        "transform",
        &[
            t.translate.to_array(),
            t.rotate.to_array(),
            t.scale.to_array(),
        ]
        .concat(),
    )?;
    Ok(t)
}

/// A mesh file: OBJ (geometry) or glTF (geometry, materials, textures).
/// `material` overrides the file's materials; glTF materials are lit with
/// the object's `lighting` (default lambert).
fn mesh_object(
    scene: &mut Scene,
    o: &FileObject,
    material: Option<usize>,
    dir: &Files,
) -> Result<()> {
    let file = o.file.as_ref().ok_or_else(|| {
        Error::invalid("file", "missing; a mesh needs a .obj, .gltf or .glb file")
    })?;
    let path = dir.path(file)?;
    let m = transform(&o.transform)?.matrix();
    let lighting = o
        .lighting
        .as_deref()
        .map(str::parse)
        .transpose()?
        .unwrap_or(Lighting::Lambert);
    let default = |scene: &mut Scene| {
        scene.add_material(Material::constant(Vec3::ONE).with_lighting(lighting))
    };
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("obj") => {
            let mesh = crate::geometry::obj::load_obj(&path)?;
            let mat = material.unwrap_or_else(|| default(scene));
            scene.add_placed_object(mesh.transformed(m), mat, m);
        }
        Some("gltf" | "glb") => {
            let model = crate::geometry::gltf::load_gltf_within(&path, dir.root)?;
            let first_texture = scene.textures.len();
            scene.textures.extend(model.textures);
            let first_data = scene.textures.len();
            scene.textures.extend(model.data_maps);
            let mats: Vec<usize> = model
                .materials
                .iter()
                .map(|gm| gltf_material(scene, gm, lighting, first_texture, first_data))
                .collect::<Result<_>>()?;
            let fallback = material.unwrap_or_else(|| default(scene));
            for (mesh, gm) in model.meshes {
                let mat = material
                    .or_else(|| gm.and_then(|g| mats.get(g).copied()))
                    .unwrap_or(fallback);
                scene.add_placed_object(mesh.transformed(m), mat, m);
            }
        }
        _ => {
            return Err(Error::unknown(
                "mesh file type",
                &path.display().to_string(),
                &["a .obj file", "a .gltf file", "a .glb file"],
            ))
        }
    }
    Ok(())
}

/// A glTF metallic-roughness material as texkit channels: base colour
/// (texture x factor), gloss = 1 - roughness (the texture's G x factor),
/// emission (texture x factor), the normal texture, alpha mode and cutoff
/// (mask textures keep their coverage down the pyramid). Metalness has no
/// channel: texkit's lighting models have no metal response.
fn gltf_material(
    scene: &mut Scene,
    gm: &crate::geometry::gltf::GltfMaterial,
    lighting: Lighting,
    first_texture: usize,
    first_data: usize,
) -> Result<usize> {
    use crate::geometry::gltf::GltfAlphaMode;
    let mut base_color = match gm.texture {
        Some(t) => Channel::texture(first_texture + t),
        None => Channel::constant(Vec4::ONE),
    };
    base_color.factor = gm.factor;
    let mut gloss = match gm.metallic_roughness {
        Some(t) => Channel::texture(first_data + t).with_component(Component::G),
        None => Channel::scalar(1.0),
    };
    gloss.factor = Vec4::splat(gm.roughness);
    gloss.invert = true;
    let mut emission = match gm.emissive_texture {
        Some(t) => Channel::texture(first_texture + t),
        None => Channel::constant(Vec4::ONE),
    };
    emission.factor = gm.emissive.extend(1.0);
    if gm.emissive == Vec3::ZERO {
        emission = Channel::scalar(0.0);
    }
    let mut detail = crate::surface::Detail::default();
    if let Some((t, scale)) = gm.normal {
        detail.kind = crate::surface::DetailKind::Normal;
        detail.normal_map = Some(first_data + t);
        detail.normal_scale = scale;
    }
    let mut m = Material {
        base_color,
        gloss,
        emission,
        alpha_mode: match gm.alpha_mode {
            GltfAlphaMode::Opaque => AlphaMode::Opaque,
            GltfAlphaMode::Mask => AlphaMode::Mask,
            GltfAlphaMode::Blend => AlphaMode::Blend,
        },
        alpha_cutoff: gm.alpha_cutoff.clamp(0.0, 1.0),
        detail,
        ..Material::constant(Vec3::ONE).with_lighting(lighting)
    };
    preserve_coverage(scene, &mut m)?;
    Ok(scene.add_material(m))
}

fn light(l: &FileLight) -> Result<Light> {
    let color = v3(l.color.unwrap_or([1.0; 3]));
    finite("light color", &color.to_array())?;
    let need = |v: Option<V3>, key: &str| {
        let v =
            v.ok_or_else(|| Error::invalid("scene", format!("a {} light needs `{key}`", l.kind)))?;
        finite(key, &v)?;
        Ok::<_, Error>(v3(v))
    };
    Ok(match l.kind.as_str() {
        "ambient" => Light::Ambient { color },
        "directional" => Light::Directional {
            direction: need(l.direction, "direction")?,
            color,
        },
        "point" => Light::Point {
            position: need(l.position, "position")?,
            color,
        },
        other => return Err(Error::unknown("light type", other, &LIGHT_TYPES)),
    })
}
