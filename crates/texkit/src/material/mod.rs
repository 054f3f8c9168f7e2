//! Materials: a lighting model and one [`Channel`] per property the seed
//! names (colour, reflection, gloss, transparency, bump), plus emission.
//!
//! - `unlit`: the base colour.
//! - `lambert`: base x (ambient + sum of light x max(0, N.L)).
//! - `phong` (Blinn-Phong): lambert + specular x light x max(0, N.H)^n
//!   where N.L > 0, n = [`shininess`]`(gloss)`. Defaults: specular 0.04
//!   (grey), gloss 0.5075 (n = 32).
//!
//! Gloss and roughness: gloss g in [0, 1] is 1 - r, r glTF's perceptual
//! roughness; the Blinn-Phong exponent is n = 2 / a^2 - 2 with a = r^2
//! (Walter et al. 2007's match of Blinn-Phong to Beckmann's width a),
//! at most [`MAX_SHININESS`]. Glossy reflections widen the reflected ray's
//! footprint to at least a radians, so the environment's mip pyramid gives
//! the blurred level.
//!
//! Surfaces are two-sided: the shading normal is turned towards the viewer.
//!
//! Environment lighting (seed section 2.3), after the lighting model:
//! - `diffuse_env`: adds base x E(n) / pi, E the environment's irradiance
//!   at the normal from its nine spherical harmonics (Ramamoorthi &
//!   Hanrahan); with `unlit` it replaces the base colour.
//! - `reflect`: the colour becomes (1 - k) x colour + k x the environment
//!   along the reflected view ray, k the reflectivity channel, filtered with
//!   the ray's footprint (its derivatives come from those of the view
//!   direction and the interpolated normal).
//!
//! Then emission is added, and the alpha mode decides what the opacity
//! channel (default: the base colour's alpha) does: `opaque` ignores it,
//! `mask` discards fragments below `alpha_cutoff` (default 0.5), `blend`
//! composites every fragment in front of the nearest opaque surface in
//! depth order (the renderer's A-buffer).

use glam::Vec3;

pub mod channel;

use crate::names::names;
pub use channel::{Channel, Component, Source, VolumeFilter, VolumeSource};

/// The lighting model.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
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

/// What a material's opacity does (glTF's alphaMode).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum AlphaMode {
    /// Opacity is ignored.
    #[default]
    Opaque,
    /// Alpha test: fragments whose opacity is below the cutoff are discarded.
    Mask,
    /// Order-independent blending of every fragment in front of the nearest
    /// opaque surface.
    Blend,
}

names!(AlphaMode, "alpha mode", { Opaque => "opaque", Mask => "mask", Blend => "blend" });

/// Largest Blinn-Phong exponent [`shininess`] gives.
pub const MAX_SHININESS: f32 = 10_000.0;

/// The Blinn-Phong exponent of gloss `g` (module docs).
#[must_use]
pub fn shininess(gloss: f32) -> f32 {
    let a = lobe_width(gloss);
    (2.0 / (a * a) - 2.0).clamp(0.0, MAX_SHININESS)
}

/// The gloss whose exponent is `n` (the inverse of [`shininess`]).
#[must_use]
pub fn gloss_of_shininess(n: f32) -> f32 {
    let a = (2.0 / (n.max(0.0) + 2.0)).sqrt();
    1.0 - a.sqrt()
}

/// Beckmann width a = r^2 of gloss `g` (r = 1 - g), at least the width of
/// [`MAX_SHININESS`].
#[must_use]
pub fn lobe_width(gloss: f32) -> f32 {
    let r = 1.0 - gloss.clamp(0.0, 1.0);
    (r * r).max((2.0 / (MAX_SHININESS + 2.0)).sqrt())
}

/// A mirror reflection of an environment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reflect {
    /// Index into the scene's environments.
    pub environment: usize,
    /// Mirror strength, 0 (none) to 1 (a perfect mirror).
    pub reflectivity: Channel,
}

/// A material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Base colour (RGBA; alpha is the default opacity).
    pub base_color: Channel,
    /// Lighting model.
    pub lighting: Lighting,
    /// Specular colour (Blinn-Phong).
    pub specular: Vec3,
    /// Gloss, 0 (rough) to 1 (polished): the highlight's exponent and the
    /// reflection's blur.
    pub gloss: Channel,
    /// Opacity; `None` reads the base colour's alpha.
    pub opacity: Option<Channel>,
    /// What opacity does.
    pub alpha_mode: AlphaMode,
    /// `mask`: fragments with opacity below this are discarded.
    pub alpha_cutoff: f32,
    /// Mask materials' raster opacity keeps its coverage down the pyramid
    /// (Castano 2010), applied when a scene file builds the material.
    pub alpha_coverage: bool,
    /// Emitted light (linear RGB), added after lighting.
    pub emission: Channel,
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
            base_color: Channel::constant(c.extend(1.0)),
            lighting: Lighting::Unlit,
            specular: Vec3::splat(0.04),
            gloss: Channel::scalar(gloss_of_shininess(32.0)),
            opacity: None,
            alpha_mode: AlphaMode::Opaque,
            alpha_cutoff: 0.5,
            alpha_coverage: true,
            emission: Channel::scalar(0.0),
            reflect: None,
            diffuse_env: None,
            detail: crate::surface::Detail::default(),
        }
    }

    /// An unlit textured material.
    #[must_use]
    pub fn textured(texture: usize) -> Self {
        Material {
            base_color: Channel::texture(texture),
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

    /// Every channel, with its name as scene files spell it.
    pub fn channels(&self) -> impl Iterator<Item = (&'static str, &Channel)> {
        [
            Some(("base_color", &self.base_color)),
            Some(("gloss", &self.gloss)),
            self.opacity.as_ref().map(|c| ("opacity", c)),
            Some(("emission", &self.emission)),
            self.reflect
                .as_ref()
                .map(|r| ("reflectivity", &r.reflectivity)),
        ]
        .into_iter()
        .flatten()
    }

    /// Calls `f` on every channel.
    pub fn for_each_channel_mut(&mut self, mut f: impl FnMut(&mut Channel)) {
        f(&mut self.base_color);
        f(&mut self.gloss);
        if let Some(c) = &mut self.opacity {
            f(c);
        }
        f(&mut self.emission);
        if let Some(r) = &mut self.reflect {
            f(&mut r.reflectivity);
        }
    }

    /// Whether the renderer composites or tests this material's opacity.
    #[must_use]
    pub fn is_layered(&self) -> bool {
        self.alpha_mode != AlphaMode::Opaque
    }
}
