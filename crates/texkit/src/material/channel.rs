//! Material channels: where the value of one material property comes from.
//!
//! The seed's introduction names what textures simulate on a surface:
//! colour, reflection, gloss, transparency and bump. Each of texkit's
//! material properties is a [`Channel`]: a [`Source`] (a constant, a raster
//! texture, a solid or procedural texture, texture bombing) read at the
//! fragment, through the channel's own uv transform, then multiplied by
//! `factor` (glTF's factors). Scalar properties read one [`Component`] of
//! the value and may be inverted (glTF's roughness drives gloss as
//! `1 - roughness`).
//!
//! Defaults: transform identity (scale 1, offset 0, rotation 0), component
//! `r`, factor 1, no inversion. A raster channel's filter and wrap are its
//! texture's; a scene file that sets them on a channel gets its own copy of
//! the texture (the pyramid is shared).

use glam::Vec4;

use crate::names::names;
use crate::procedural::filtered::Procedural;
use crate::procedural::solid::Solid;
use crate::procedural::texture_bombing::TextureBombing;
use crate::texture::UvTransform;

/// What a channel reads.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Source {
    /// A constant (linear RGBA; scalar channels read one component).
    Constant(Vec4),
    /// A raster texture (index into the scene's textures), sampled at the
    /// transformed surface uv with its exact derivatives.
    Texture(usize),
    /// A solid texture, evaluated at the object-space surface point.
    Solid(Solid),
    /// A procedural texture with its own anti-aliasing, evaluated in its
    /// space with the point's screen derivatives.
    Procedural(Procedural),
    /// A raster texture stamped at random in the cells of uv space.
    TextureBombing(TextureBombing),
    /// A raster solid texture (a volume), read at the object-space point.
    Volume(VolumeSource),
}

/// How a volume (index into the scene's volumes) covers object space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VolumeSource {
    /// Index into [`crate::scene::Scene::volumes`].
    pub volume: usize,
    /// The object-space box the volume fills.
    pub min: glam::Vec3,
    /// Its far corner.
    pub max: glam::Vec3,
    /// The lookup.
    pub filter: VolumeFilter,
}

/// A volume's lookup.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum VolumeFilter {
    /// The texel containing the point.
    Nearest,
    /// The eight texels around it, on level 0.
    Trilinear,
    /// Trilinear on the two pyramid levels the point's footprint spans
    /// (its longer screen derivative, in texels).
    #[default]
    Mipmapped,
}

names!(VolumeFilter, "volume filter", { Nearest => "nearest", Trilinear => "trilinear", Mipmapped => "mipmapped" });

impl VolumeSource {
    /// Where object-space point `p` falls in the volume's unit cube.
    #[must_use]
    pub fn local(&self, p: glam::Vec3) -> glam::Vec3 {
        (p - self.min) / (self.max - self.min)
    }
}

impl Source {
    /// The raster texture this source reads, if any.
    #[must_use]
    pub fn texture(&self) -> Option<usize> {
        match *self {
            Source::Texture(t) => Some(t),
            Source::TextureBombing(b) => Some(b.texture),
            _ => None,
        }
    }
}

/// Which component of a value a scalar channel reads.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Component {
    /// Red (grey images have R = G = B).
    #[default]
    R,
    /// Green (glTF's roughness).
    G,
    /// Blue (glTF's metalness).
    B,
    /// Alpha.
    A,
    /// Rec. 709 luminance of RGB.
    Luminance,
}

names!(Component, "channel component", { R => "r", G => "g", B => "b", A => "a", Luminance => "luminance" });

impl Component {
    /// The component of `v`.
    #[must_use]
    pub fn of(self, v: Vec4) -> f32 {
        match self {
            Component::R => v.x,
            Component::G => v.y,
            Component::B => v.z,
            Component::A => v.w,
            Component::Luminance => 0.2126 * v.x + 0.7152 * v.y + 0.0722 * v.z,
        }
    }
}

/// One material property's source and how it is read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Channel {
    /// What is read.
    pub source: Source,
    /// Applied to the surface uv before a uv-space source is read.
    pub transform: UvTransform,
    /// The component scalar channels read.
    pub component: Component,
    /// Multiplies the source's value (glTF's factors).
    pub factor: Vec4,
    /// Scalar channels: 1 - value (after the factor).
    pub invert: bool,
}

impl Channel {
    /// A constant RGBA value.
    #[must_use]
    pub fn constant(v: Vec4) -> Self {
        Channel {
            source: Source::Constant(v),
            transform: UvTransform::IDENTITY,
            component: Component::R,
            factor: Vec4::ONE,
            invert: false,
        }
    }

    /// A constant scalar (every component `v`).
    #[must_use]
    pub fn scalar(v: f32) -> Self {
        Channel::constant(Vec4::splat(v))
    }

    /// A source read with the defaults.
    #[must_use]
    pub fn of(source: Source) -> Self {
        Channel {
            source,
            ..Channel::scalar(0.0)
        }
    }

    /// A raster texture read with the defaults.
    #[must_use]
    pub fn texture(t: usize) -> Self {
        Channel::of(Source::Texture(t))
    }

    /// The value when it is the same everywhere.
    #[must_use]
    pub fn constant_value(&self) -> Option<Vec4> {
        match self.source {
            Source::Constant(c) => Some(c * self.factor),
            _ => None,
        }
    }

    /// The scalar constant when it is the same everywhere.
    #[must_use]
    pub fn constant_scalar(&self) -> Option<f32> {
        self.constant_value().map(|v| self.scalar_of_scaled(v))
    }

    /// The scalar a channel gives for a source value `v` (before the factor).
    #[must_use]
    pub fn scalar_of(&self, v: Vec4) -> f32 {
        self.scalar_of_scaled(v * self.factor)
    }

    /// The scalar for a value the factor was already applied to.
    pub(crate) fn scalar_of_scaled(&self, v: Vec4) -> f32 {
        let s = self.component.of(v);
        if self.invert {
            1.0 - s
        } else {
            s
        }
    }

    /// The same channel with a uv transform.
    #[must_use]
    pub fn with_transform(mut self, t: UvTransform) -> Self {
        self.transform = t;
        self
    }

    /// The same channel reading another component.
    #[must_use]
    pub fn with_component(mut self, c: Component) -> Self {
        self.component = c;
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scalar_channels_read_their_component_scaled_and_inverted() {
        let mut c = Channel::texture(0).with_component(Component::G);
        c.factor = Vec4::splat(0.5);
        c.invert = true;
        assert_eq!(c.scalar_of(Vec4::new(0.0, 0.8, 0.0, 1.0)), 0.6);
        assert_eq!(Channel::scalar(0.25).constant_scalar(), Some(0.25));
    }
}
