//! `[[textures]]`: raster textures from files or built-in patterns, volume
//! textures, procedural and solid textures, texture bombing.

use std::path::Path;

use glam::{Vec3, Vec4};

use super::schema::*;
use super::{find, finite, v3, Files};
use crate::color::Rgba;
use crate::error::{Error, Result};
use crate::image::ColorSpace;
use crate::material::Source;
use crate::scene::Scene;
use crate::texture::{FilterOptions, MipFilter, MipMap, Texture2D, TextureSystem, Wrap2};

/// The base colour a `procedural = { kind = ... }` texture gives; `rasters`
/// names the raster textures (for texture bombing's stamp).
pub(super) fn procedural(
    t: &FileTexture,
    table: &toml::Table,
    rasters: &[(&str, usize)],
) -> Result<Source> {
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

pub(super) fn solid(s: &FileSolid) -> Result<crate::procedural::solid::Solid> {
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
        Solid::Bombing(b) => bombing(s, b, colors(3)?)?,
    }
    Ok(solid)
}

/// A bombing solid's keys over its defaults, checked.
fn bombing(
    s: &FileSolid,
    b: &mut crate::procedural::solid::Bombing,
    colors: Option<Vec<Vec3>>,
) -> Result<()> {
    if let Some(v) = colors {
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
    Ok(())
}

impl crate::procedural::solid::Solid {
    /// A solid texture from the TOML keys a scene file's
    /// `base_color = { solid = ... }` table takes (without the braces),
    /// e.g. `solid = "wood"` and `ring_width = 0.2` on separate lines.
    /// An unknown key is an error naming the solid's own keys; a value
    /// TOML cannot read names its line.
    pub fn from_toml(text: &str) -> Result<Self> {
        let bad = |message: String| Error::invalid("solid texture", message);
        let table: toml::Table = toml::from_str(text).map_err(|e| {
            let line = e.span().map(|s| {
                let n = text[..s.start.min(text.len())].matches('\n').count();
                text.lines().nth(n).unwrap_or("").trim().to_string()
            });
            bad(match line {
                Some(l) if !l.is_empty() => format!("`{l}`: {}", e.message()),
                _ => e.message().to_string(),
            })
        })?;
        let Some(kind) = table.get("solid").and_then(toml::Value::as_str) else {
            return Err(bad(format!(
                "no `solid = \"...\"`; expected one of: {}",
                SOLIDS.join(", ")
            )));
        };
        let Some(keys) = solid_keys(kind) else {
            return Err(Error::unknown("solid texture", kind, &SOLIDS));
        };
        if let Some(k) = table
            .keys()
            .find(|k| *k != "solid" && !keys.contains(&k.as_str()))
        {
            return Err(bad(format!(
                "{kind} has no parameter '{k}'; expected one of: {}",
                keys.join(", ")
            )));
        }
        let s: FileSolid = table
            .try_into()
            .map_err(|e: toml::de::Error| bad(e.message().to_string()))?;
        solid(&s)
    }
}

pub(super) fn texture_bombing(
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
    let d = TextureBombing::new(texture);
    let b = TextureBombing {
        texture,
        cell: p.cell.unwrap_or(d.cell),
        density: p.density.unwrap_or(d.density),
        scale: p.scale.unwrap_or(d.scale),
        seed: p.seed.unwrap_or(d.seed),
        base: p.base.map_or(d.base, v3),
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

/// A raster solid texture (`volume = "file.tkv"`) over its object-space
/// `region` (default the cube [-1, 1]^3), with `filter` nearest, trilinear
/// or mipmapped (default) and `wrap` (default repeat).
pub(super) fn volume(scene: &mut Scene, t: &FileTexture, file: &Path) -> Result<Source> {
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

pub(super) fn texture(t: &FileTexture, dir: &Files, cache: &TextureSystem) -> Result<Texture2D> {
    let filter: FilterOptions = match &t.filter {
        Some(f) => f.parse()?,
        None => FilterOptions::default(),
    };
    let filter = match &t.lod {
        Some(l) => filter.with_lod(l.parse()?),
        None => filter,
    };
    let wrap: Option<Wrap2> = t
        .wrap
        .as_deref()
        .map(str::parse)
        .transpose()?
        .map(Wrap2::both);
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
        (Some(file), None) => {
            let path = dir.path(file)?;
            if crate::texture::cache::udim::is_udim(&path)
                || crate::texture::tiled::is_pyramid(&path)
            {
                // Made by `maketx`: read through the tile cache, with the
                // file's own wrap modes unless the scene names one.
                let tex = cache.open(&path)?;
                let wrap = wrap.unwrap_or(tex.wrap());
                tex.with_wrap(wrap)
            } else {
                Texture2D::load(path, space, mip_filter, wrap.unwrap_or_default())?
            }
        }
        (None, Some(p)) => {
            let size = t.size.unwrap_or(256);
            if !(1..=4096).contains(&size) {
                return Err(Error::scene(format!(
                    "texture '{}' size {size}; expected 1 to 4096",
                    t.name
                )));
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
            let wrap = wrap.unwrap_or_default();
            Texture2D::new(MipMap::from_image(img, mip_filter, wrap)?).with_wrap(wrap)
        }
        _ => {
            return Err(Error::scene(format!(
                "texture '{}' needs exactly one of `file` (an image) or `pattern` ({})",
                t.name,
                PATTERNS.join(", ")
            )))
        }
    };
    Ok(tex.with_filter(filter))
}

/// What each named texture gives a material: a raster texture's index
/// (the rasters added to `scene`), a volume, or a procedural texture.
pub(super) fn textures(
    scene: &mut Scene,
    files: &[FileTexture],
    dir: &Files,
) -> Result<Vec<Source>> {
    // What each named texture gives a material: a raster texture's index or
    // a procedural texture. Rasters first, so procedural textures may name
    // them (texture bombing's stamp).
    let mut texture_colors = vec![Source::Constant(Vec4::ONE); files.len()];
    let mut rasters = Vec::new();
    for (i, t) in files.iter().enumerate() {
        if let Some(file) = &t.volume {
            texture_colors[i] = volume(scene, t, &dir.path(file)?)?;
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
        let tex = texture(t, dir, &scene.texture_cache)?;
        scene.add_texture(tex);
    }
    for (i, t) in files.iter().enumerate() {
        if let Some(table) = &t.procedural {
            texture_colors[i] = procedural(t, table, &rasters)?;
        }
    }
    Ok(texture_colors)
}
