//! Sphere map (Blinn & Newell 1976, in OpenGL's form): the environment as
//! seen in a mirror ball photographed from far along +z. A unit direction r
//! maps to
//!
//! m = 2 sqrt(rx^2 + ry^2 + (rz + 1)^2),  s = rx / m + 1/2,  t = ry / m + 1/2
//!
//! and texkit's uv is (s, 1 - t) so that +y is at the top of the image. +z
//! is the centre of the disc, -z its whole rim (the map's singularity);
//! texels outside the disc hold the -z colour when texkit makes a map.
//! Each texel of the disc covers the same solid angle, 16 ds dt.

use glam::{Vec2, Vec3};

use super::dual::{Dir, Dual};

/// uv of a unit direction, with its derivatives.
pub(crate) fn coord([x, y, z]: Dir) -> (Dual, Dual) {
    let m = (x * x + y * y + (z.offset(1.0)) * (z.offset(1.0)))
        .sqrt()
        .scale(2.0);
    // At r = -z every rim point is the answer: keep m away from zero.
    let m = if m.v < 1e-6 { Dual::constant(1e-6) } else { m };
    let s = (x / m).offset(0.5);
    let t = (y / m).offset(0.5);
    (s, (-t).offset(1.0))
}

/// The unit direction of uv, `None` outside the disc.
pub(crate) fn direction(uv: Vec2) -> Option<Vec3> {
    let (x, y) = (2.0 * uv.x - 1.0, 1.0 - 2.0 * uv.y);
    let r2 = x * x + y * y;
    if r2.is_nan() || r2 > 1.0 {
        return None;
    }
    // The ball's normal, then the view (0, 0, 1) reflected about it.
    let nz = (1.0 - r2).sqrt();
    Some(Vec3::new(2.0 * nz * x, 2.0 * nz * y, 2.0 * nz * nz - 1.0))
}

/// Solid angle per unit of uv area inside the disc.
pub(crate) const SOLID_ANGLE_PER_AREA: f32 = 16.0;
