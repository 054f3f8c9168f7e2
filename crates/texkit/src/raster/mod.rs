//! The scanline rasterizer (seed sections 2.1 and 3): clipping in
//! homogeneous coordinates, fixed-point scan conversion with the top-left
//! rule, and perspective-correct or affine attribute interpolation with
//! exact texture derivatives; and image warps by inverse mapping, texture
//! scanning and Catmull-Smith's two passes.

pub(crate) mod clip;
pub(crate) mod depth;
pub(crate) mod interp;
pub(crate) mod scanline;
pub mod warp;

pub use interp::{Derivatives, Interp};
