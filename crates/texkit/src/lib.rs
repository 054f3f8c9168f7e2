//! texkit: a texturing engine.
//!
//! The techniques of the lecture notes "Texturing" (Sikachev & König, 2011),
//! on the CPU: texture storage in linear light, wrap modes, nearest,
//! bilinear and mip-mapped (trilinear) lookups with exact footprints, the
//! pyramid with its packed storage scheme, and a scanline renderer with
//! perspective-correct or affine mapping and exact texture derivatives.
//!
//! ```
//! use texkit::{procedural::pattern, Filter, TexCoord, Texture2D};
//! use glam::Vec2;
//!
//! let img = pattern::zone_plate_image(256)?;
//! let tex = Texture2D::from_image(img)?.with_filter(Filter::Trilinear);
//! // A lookup whose pixel covers 8 x 8 texels reads mip level 3.
//! let c = tex.sample(TexCoord::new(
//!     Vec2::new(0.3, 0.6),
//!     Vec2::new(8.0 / 256.0, 0.0),
//!     Vec2::new(0.0, 8.0 / 256.0),
//! ));
//! assert!(c.r >= 0.0 && c.r <= 1.0);
//! # Ok::<(), texkit::Error>(())
//! ```

#![warn(missing_docs, unreachable_pub, unsafe_op_in_unsafe_fn)]
#![warn(clippy::undocumented_unsafe_blocks, clippy::missing_safety_doc)]

pub mod color;
pub mod compare;
pub mod cpu;
pub mod envmap;
pub mod error;
#[doc(hidden)]
pub mod fuzz;
pub mod geometry;
pub mod image;
pub mod limits;
pub mod material;
pub mod metrics;
mod names;
pub mod procedural;
pub mod progress;
pub mod raster;
pub mod render;
pub mod scene;
pub mod surface;
pub mod table;
pub mod texture;

pub use crate::color::{linear_to_srgb, srgb_to_linear, Rgba};
pub use crate::envmap::{EnvCoord, EnvKind, EnvironmentMap};
pub use crate::error::{Error, Result};
pub use crate::geometry::{Mesh, Transform, Vertex};
pub use crate::image::{ColorSpace, Image, Limits};
pub use crate::material::{Lighting, Material};
pub use crate::procedural::noise::Noise;
pub use crate::raster::{Derivatives, Interp};
pub use crate::render::{
    bake_environments, render, render_reference, render_until, render_with, Aov, RenderOptions,
    RenderPath, Window,
};
pub use crate::scene::{Camera, Light, Scene};
pub use crate::texture::volume::{Texture3D, Volume};
pub use crate::texture::{
    simd_path, Filter, FilterOptions, LodRule, MipFilter, MipMap, SimdPath, TexCoord, Texture2D,
    Wrap2, WrapMode,
};
pub use glam;
