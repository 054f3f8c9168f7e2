//! Textures computed by a procedure rather than read from a file.

mod batch;
#[cfg(target_arch = "x86_64")]
mod batch_avx2;
pub mod bombing;
pub mod filtered;
pub mod noise;
pub mod pattern;
pub mod solid;
pub mod texture_bombing;
