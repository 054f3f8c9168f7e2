//! One module per subcommand.

pub mod bake;
pub mod batch;
pub mod compare;
pub mod envmap;
pub mod gallery;
pub mod maketx;
pub mod mipmap;
pub mod noise;
pub mod normalmap;
pub mod render;
pub mod sample;
pub mod serve;
pub mod warp;
