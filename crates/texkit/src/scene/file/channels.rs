//! Material channels: a constant, a texture's name, or a table that names a
//! texture or a solid with its uv transform, component, factor and inversion.

use glam::{Vec2, Vec4};

use super::schema::*;
use super::textures::solid;
use super::{find, finite};
use crate::error::{Error, Result};
use crate::material::{Channel, Component, Source};
use crate::scene::Scene;
use crate::texture::{FilterOptions, UvTransform};

/// What a material's channels can name: the scene's textures so far.
pub(super) struct Sources<'a> {
    pub(super) scene: &'a mut Scene,
    pub(super) textures: &'a [(&'a str, usize)],
    pub(super) named: &'a [Source],
    pub(super) user: &'a str,
}

/// The forms a channel takes, for error messages.
pub(super) const CHANNEL_FORMS: &str =
    "a number, [r, g, b] or [r, g, b, a] (linear), a texture's name, \
    { texture = \"name\", filter, wrap, lod, scale, offset, rotate, component, factor, invert } \
    or { solid = \"wood\" | \"marble\" | \"bombing\", ... }";

impl Sources<'_> {
    /// Channel `key` of the material from its TOML value.
    pub(super) fn channel(&mut self, key: &str, v: &toml::Value) -> Result<Channel> {
        let bad = |message: String| Error::scene(format!("{} {key}: {message}", self.user));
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

    pub(super) fn named_source(&self, name: &str) -> Result<Source> {
        Ok(self.named[find(self.textures, "texture", name, self.user)?])
    }

    /// A height or normal map: a raster texture's name or the `{ texture =
    /// ... }` form without component, factor or invert.
    pub(super) fn detail_map(&mut self, key: &str, v: &toml::Value) -> Result<Channel> {
        let c = self.channel(key, v)?;
        let plain = c.component == Component::R && c.factor == Vec4::ONE && !c.invert;
        match c.source {
            Source::Texture(_) if plain => Ok(c),
            Source::Texture(_) => Err(Error::scene(
                format!("{} {key}: component, factor and invert are for colour and scalar channels; a {key} reads its texture as it is", self.user),
            )),
            _ => Err(Error::scene(
                format!(
                    "{} {key}: expected a raster texture's name or {{ texture = \"name\", filter, wrap, lod, scale, offset, rotate }} \
                     (surface detail marches through a raster height field; bake a procedural one with `texkit bake`)",
                    self.user
                ),
            )),
        }
    }

    /// The `{ texture = ... }` form.
    pub(super) fn table(&mut self, key: &str, c: &FileChannel) -> Result<Channel> {
        let mut ch = Channel::of(self.named_source(&c.texture)?);
        if c.filter.is_some() || c.wrap.is_some() || c.lod.is_some() {
            let Source::Texture(t) = ch.source else {
                return Err(Error::scene(format!(
                    "{} {key}: filter, wrap and lod are for raster textures; '{}' is procedural",
                    self.user, c.texture
                )));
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
                    return Err(Error::scene(format!(
                        "{} {key} factor: {} numbers; expected 1, 3 or 4",
                        self.user,
                        f.len()
                    )))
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
pub(super) fn channel_sets(v: &toml::Value, key: &str) -> bool {
    v.as_table().is_some_and(|t| t.contains_key(key))
}
