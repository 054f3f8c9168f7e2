//! 2D textures and how they are sampled: wrap modes, lookups with their
//! footprints, filters, and the mip pyramid.

pub mod aniso;
mod bilinear8;
pub mod borrowed;
pub mod cache;
pub mod convolve;
pub mod coord;
mod coverage;
pub(crate) mod cube_face;
pub(crate) mod downsample;
pub mod ewa;
pub mod filter;
pub mod footprint;
pub mod grad;
mod lookup;
pub mod maketx;
pub mod mipmap;
pub mod ramp;
pub mod sat;
pub mod simd;
mod source;
mod texel;
pub mod texture2d;
pub mod tiled;
pub mod untiled;
pub mod volume;
pub mod wrap;

pub use crate::cpu::{simd_path, PortableReason, SimdPath};
pub use cache::{CacheOptions, CacheStats, OnMissing, TextureSystem};
pub use coord::{TexCoord, UvTransform};
pub use downsample::{level_count, MipFilter};
pub use filter::{level_of_detail, Filter, FilterOptions, Footprint, LodRule};
pub use footprint::Ellipse;
pub use mipmap::{MipMap, PACKED_STORAGE_OVERHEAD};
pub use ramp::Texture1D;
pub use sat::SummedAreaTable;
pub use texture2d::{texel_centre, LevelBlend, Texture2D};
pub use wrap::{remap, Wrap2, WrapMode};
