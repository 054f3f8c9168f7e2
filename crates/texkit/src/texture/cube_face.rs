//! The geometry of a cube map's faces, in OpenGL's order and orientation
//! (+x, -x, +y, -y, +z, -z): which face a direction points at, its uv on
//! the face, the direction of a point of a face's plane, and the texel
//! under a uv. The cube map itself (`envmap::cube`) and the gradients of
//! its lookups (`grad::cube`) are built on these.

use glam::{Vec2, Vec3};

/// The face a direction points at (ties go to x, then y).
#[inline]
pub(crate) fn face_of(d: Vec3) -> usize {
    let a = d.abs();
    if a.x >= a.y && a.x >= a.z {
        usize::from(d.x < 0.0)
    } else if a.y >= a.z {
        2 + usize::from(d.y < 0.0)
    } else {
        4 + usize::from(d.z < 0.0)
    }
}

/// (sc, tc, ma) of a direction on `face` (OpenGL's table).
#[inline]
pub(crate) fn axes<T: Copy + std::ops::Neg<Output = T>>(
    face: usize,
    [x, y, z]: [T; 3],
) -> (T, T, T) {
    match face {
        0 => (-z, -y, x),
        1 => (z, -y, -x),
        2 => (x, z, y),
        3 => (x, -z, -y),
        4 => (x, -y, z),
        _ => (-x, -y, -z),
    }
}

/// The (not normalised) direction of a point of `face`'s plane; uv outside
/// [0, 1] extends the plane past the face's edges.
#[inline]
pub(crate) fn direction(face: usize, uv: Vec2) -> Vec3 {
    let (sc, tc) = (2.0 * uv.x - 1.0, 2.0 * uv.y - 1.0);
    match face {
        0 => Vec3::new(1.0, -tc, -sc),
        1 => Vec3::new(-1.0, -tc, sc),
        2 => Vec3::new(sc, 1.0, tc),
        3 => Vec3::new(sc, -1.0, -tc),
        4 => Vec3::new(sc, -tc, 1.0),
        _ => Vec3::new(-sc, -tc, -1.0),
    }
}

/// Face and uv of a direction (values only).
#[inline]
pub(crate) fn locate(d: Vec3) -> (usize, Vec2) {
    let face = face_of(d);
    let (sc, tc, ma) = axes(face, d.to_array());
    (
        face,
        Vec2::new((sc / ma + 1.0) * 0.5, (tc / ma + 1.0) * 0.5),
    )
}

/// The texel index of a coordinate in [0, 1] on an axis of `n` texels.
#[inline]
pub(crate) fn texel_index(c: f32, n: u32) -> u32 {
    ((c * n as f32) as i64).clamp(0, i64::from(n) - 1) as u32
}
