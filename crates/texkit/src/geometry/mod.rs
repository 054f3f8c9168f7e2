//! Geometry: triangle meshes with per-vertex uv parametrization, and the
//! built-in primitives (seed section 1: parametrization of triangles and
//! patches).

pub mod gltf;
pub mod mesh;
pub mod obj;
pub mod parametrization;
pub mod primitives;
pub mod tangents;

pub use mesh::{Mesh, Transform, Vertex};
