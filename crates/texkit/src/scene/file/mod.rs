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
//! derivatives = "exact"         # or "quad": one uv Jacobian a 2 x 2 quad, as GPUs take them
//! cull_back_faces = false
//! # environment = "sky"         # an environment seen where no surface is (instead of background)
//! shadows = false               # shadow rays to directional and point lights (through a BVH)
//! transparency_layers = 16      # A-buffer depth: transparent fragments kept a sub-pixel (1 to 256)
//! texture_cache_mb = 1024       # the tile cache's budget for tiled textures (`texkit maketx`)
//! max_open_files = 100          # file handles the tile cache keeps open
//! on_missing = "error"          # an unreadable tile: "error" fails the render, "border" reads the border colour
//!
//! [camera]
//! position = [0, 1, 3]
//! look_at = [0, 0, 0]
//! up = [0, 1, 0]                # optional, default +y
//! fov_y = 60                    # degrees, optional
//!
//! [[textures]]
//! name = "bricks"
//! file = "bricks.png"           # relative to the scene file: an image, a tiled file from
//! #                             # `texkit maketx` (read through the tile cache) or a UDIM
//! #                             # set of them ("wall.<UDIM>.exr"); or, instead:
//! # pattern = "checker"         # built in: checker, zone_plate, test_card, bricks (a height field),
//! #                             # fence (a wire mesh with alpha; squares = cells)
//! # size = 256                  # pattern size in texels
//! # squares = 8                 # checker squares on a side
//! # colors = [[1, 1, 1], [0, 0, 0]]   # checker colours, linear RGB
//! filter = "trilinear"          # nearest, bilinear, trilinear, aniso, ewa, sat, convolve
//! wrap = "repeat"               # repeat, clamp, mirror, border
//! lod = "component"             # component, axis, diagonal, major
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

mod channels;
mod environments;
mod lights;
mod materials;
mod objects;
mod schema;
mod textures;

use std::path::{Path, PathBuf};

use glam::Vec3;

use super::{Camera, Output, Scene};
use crate::error::{Error, Result};
use crate::texture::CacheOptions;
use schema::*;

fn v3(a: V3) -> Vec3 {
    Vec3::from_array(a)
}

fn finite(what: &str, values: &[f32]) -> Result<()> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(Error::scene(format!(
            "{what} holds a NaN or infinite number"
        )))
    }
}

impl Scene {
    /// Reads a scene file; texture files are found relative to it.
    pub fn load(path: impl AsRef<Path>) -> Result<Scene> {
        let path = path.as_ref();
        let text = crate::limits::read_input_text(path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        Scene::from_toml(&text, dir).map_err(|e| match e {
            Error::Scene {
                file: None,
                message,
            } => Error::Scene {
                file: Some(path.to_path_buf()),
                message,
            },
            other => other,
        })
    }

    /// Parses a scene from TOML text; relative texture paths start at `dir`.
    pub fn from_toml(text: &str, dir: &Path) -> Result<Scene> {
        let file: FileScene =
            toml::from_str(text).map_err(|e| Error::scene(toml_error(text, &e)))?;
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
            toml::from_str(text).map_err(|e| Error::scene(toml_error(text, &e)))?;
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
            // A UDIM set's tiles are in the folder its pattern names.
            Some(root) if crate::texture::cache::udim::is_udim(&path) => {
                let (Some(dir), Some(name)) = (path.parent(), path.file_name()) else {
                    return Err(Error::scene(format!(
                        "'{}' names no file",
                        crate::error::printable(&file.to_string_lossy())
                    )));
                };
                Ok(crate::limits::within(root, dir, &file.to_string_lossy())?.join(name))
            }
            Some(root) => crate::limits::within(root, &path, &file.to_string_lossy()),
        }
    }
}

/// A named value of a key (its parse error lists the valid names), or
/// `default` when the key is unset.
fn named_or<T: std::str::FromStr<Err = crate::error::Error>>(
    key: &Option<String>,
    default: T,
) -> Result<T> {
    Ok(key
        .as_deref()
        .map(str::parse)
        .transpose()?
        .unwrap_or(default))
}

fn build(f: FileScene, dir: &Files) -> Result<Scene> {
    let o = &f.output;
    // Unset keys take the library's defaults.
    let d = Output::default();
    let output = Output {
        width: o.width.unwrap_or(d.width),
        height: o.height.unwrap_or(d.height),
        background: o.background.map_or(d.background, v3),
        spp: o.spp.unwrap_or(d.spp),
        interp: named_or(&o.interp, d.interp)?,
        derivatives: named_or(&o.derivatives, d.derivatives)?,
        cull_back_faces: o.cull_back_faces.unwrap_or(d.cull_back_faces),
        environment: None,
        shadows: o.shadows.unwrap_or(d.shadows),
        transparency_layers: o.transparency_layers.unwrap_or(d.transparency_layers),
        texture_cache: cache_options(o, d.texture_cache)?,
    };
    finite("output.background", &output.background.to_array())?;
    let c = &f.camera;
    let mut camera = Camera::new(v3(c.position), v3(c.look_at));
    if let Some(up) = c.up {
        camera.up = v3(up);
    }
    if let Some(fov) = c.fov_y {
        camera.fov_y = fov;
    }
    camera.view(output.width, output.height)?;
    let cache = crate::texture::TextureSystem::new(output.texture_cache)?;
    let mut scene = Scene::new(camera, output);
    scene.texture_cache = cache;

    let textures = named("texture", f.textures.iter().map(|t| t.name.as_str()))?;
    let texture_colors = textures::textures(&mut scene, &f.textures, dir)?;
    let environments = named(
        "environment",
        f.environments.iter().map(|e| e.name.as_str()),
    )?;
    if let Some(name) = &o.environment {
        scene.output.environment = Some(find(&environments, "environment", name, "output")?);
    }
    let materials = named("material", f.materials.iter().map(|m| m.name.as_str()))?;
    for m in &f.materials {
        let names = materials::Names {
            textures: &textures,
            texture_colors: &texture_colors,
            environments: &environments,
        };
        let mat = materials::material(&mut scene, m, &names)?;
        scene.add_material(mat);
    }
    for (i, ob) in f.objects.iter().enumerate() {
        objects::add(&mut scene, i, ob, &materials, dir)?;
    }
    for l in &f.lights {
        scene.lights.push(lights::light(l)?);
    }
    for e in &f.environments {
        environments::add(&mut scene, e, dir)?;
    }
    Ok(scene)
}

/// `[output]`'s tile-cache keys over the defaults `d`.
fn cache_options(o: &FileOutput, d: CacheOptions) -> Result<CacheOptions> {
    let max_memory = match o.texture_cache_mb {
        None => d.max_memory,
        Some(mb) if mb.is_finite() && mb > 0.0 && mb <= 1e9 => (mb * f64::from(1 << 20)) as usize,
        Some(mb) => {
            return Err(Error::scene(format!(
                "output.texture_cache_mb = {mb}; expected a positive number of megabytes"
            )))
        }
    };
    Ok(CacheOptions {
        max_memory,
        max_open_files: o.max_open_files.unwrap_or(d.max_open_files),
        on_missing: o
            .on_missing
            .as_deref()
            .map(str::parse)
            .transpose()?
            .unwrap_or(d.on_missing),
    })
}

/// Index by name, in file order; two entries with one name are an error.
fn named<'a>(kind: &str, names: impl Iterator<Item = &'a str>) -> Result<Vec<(&'a str, usize)>> {
    let mut seen: Vec<(&str, usize)> = Vec::new();
    for (i, name) in names.enumerate() {
        if seen.iter().any(|(n, _)| *n == name) {
            return Err(Error::scene(format!("two {kind}s are named '{name}'")));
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
            Error::scene(format!(
                "{user} uses {kind} '{name}', which is not defined; the {kind}s are: {}",
                names.join(", ")
            ))
        })
}
