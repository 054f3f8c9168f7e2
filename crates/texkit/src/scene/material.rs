//! Materials: a base colour (constant or texture) and a lighting model.
//!
//! - `unlit`: the base colour.
//! - `lambert`: base x (ambient + sum of light x max(0, N.L)).
//! - `phong` (Blinn-Phong): lambert + specular x light x max(0, N.H)^shininess
//!   where N.L > 0. Defaults: specular 0.04 (grey), shininess 32.
//!
//! Surfaces are two-sided: the shading normal is turned towards the viewer.
//!
//! Environment lighting (seed section 2.3), after the lighting model:
//! - `diffuse_env`: adds base x E(n) / pi, E the environment's irradiance
//!   at the normal from its nine spherical harmonics (Ramamoorthi &
//!   Hanrahan); with `unlit` it replaces the base colour.
//! - `reflect`: the colour becomes (1 - strength) x colour + strength x the
//!   environment along the reflected view ray, filtered with the ray's
//!   footprint (its derivatives come from those of the view direction and
//!   the interpolated normal).

use glam::Vec3;

use crate::names::names;

/// Where a material's base colour comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BaseColor {
    /// A linear RGB constant.
    Constant(Vec3),
    /// A texture (index into the scene's textures), sampled at the surface uv.
    Texture(usize),
    /// A solid texture, evaluated at the object-space surface point.
    Solid(crate::procedural::solid::Solid),
    /// A procedural texture with its own anti-aliasing, evaluated in its
    /// space with the point's screen derivatives.
    Procedural(crate::procedural::filtered::Procedural),
    /// A raster texture stamped at random in the cells of uv space.
    TextureBombing(crate::procedural::texture_bombing::TextureBombing),
}

/// The lighting model.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Lighting {
    /// No lighting: the base colour.
    #[default]
    Unlit,
    /// Diffuse.
    Lambert,
    /// Diffuse plus Blinn-Phong highlights.
    Phong,
}

names!(Lighting, "lighting", { Unlit => "unlit", Lambert => "lambert", Phong => "phong" });

/// A mirror reflection of an environment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reflect {
    /// Index into the scene's environments.
    pub environment: usize,
    /// 0 (no reflection) to 1 (a perfect mirror).
    pub strength: f32,
}

/// A material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Base colour.
    pub base_color: BaseColor,
    /// Lighting model.
    pub lighting: Lighting,
    /// Specular colour (Blinn-Phong).
    pub specular: Vec3,
    /// Blinn-Phong exponent.
    pub shininess: f32,
    /// Multiplies the base colour (glTF's baseColorFactor); default white.
    pub tint: Vec3,
    /// Mirror reflection of an environment.
    pub reflect: Option<Reflect>,
    /// Diffuse lighting by an environment (index into the scene's).
    pub diffuse_env: Option<usize>,
    /// Surface detail: bump, normal, horizon, parallax, relief mapping.
    pub detail: crate::surface::Detail,
}

impl Material {
    /// An unlit material of one colour.
    #[must_use]
    pub fn constant(c: Vec3) -> Self {
        Material {
            base_color: BaseColor::Constant(c),
            lighting: Lighting::Unlit,
            specular: Vec3::splat(0.04),
            shininess: 32.0,
            tint: Vec3::ONE,
            reflect: None,
            diffuse_env: None,
            detail: crate::surface::Detail::default(),
        }
    }

    /// An unlit textured material.
    #[must_use]
    pub fn textured(texture: usize) -> Self {
        Material {
            base_color: BaseColor::Texture(texture),
            ..Material::constant(Vec3::ONE)
        }
    }

    /// The environments the material reads.
    pub fn environments(&self) -> impl Iterator<Item = usize> {
        self.reflect
            .map(|r| r.environment)
            .into_iter()
            .chain(self.diffuse_env)
    }

    /// The same material with another lighting model.
    #[must_use]
    pub fn with_lighting(mut self, lighting: Lighting) -> Self {
        self.lighting = lighting;
        self
    }
}
