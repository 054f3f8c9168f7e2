//! Textures computed by a procedure rather than read from a file.

mod batch;
pub mod filtered;
pub mod noise;
pub mod pattern;
pub mod solid;
pub mod texture_bombing;
