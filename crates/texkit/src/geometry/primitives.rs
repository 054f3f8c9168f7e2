//! Built-in primitives and their parametrizations (seed section 1).
//!
//! Every primitive is in object space, front faces counter-clockwise seen
//! from outside, with these uv mappings (v grows downwards in the texture,
//! like rows of the file):
//!
//! - `triangle(p, uv)` (`parametrization.rs`): barycentric, (u, v) = a0 uv0
//!   + a1 uv1 + a2 uv2 (Figure 5).
//! - `quad(p, uv)`: two triangles (0, 1, 2) and (0, 2, 3) with the given uvs.
//! - `plane(sx, sz)`: y = 0, x in [-sx/2, sx/2], z in [-sz/2, sz/2];
//!   u = x / sx + 1/2, v = z / sz + 1/2; normal +y.
//! - `cube()`: [-1, 1]^3, each face the whole texture, upright when seen
//!   from outside (top and bottom faces with v towards +z and -z).
//! - `sphere(segments, rings)`: unit sphere, u = phi / 2 pi with
//!   phi = atan2(-z, x) in [0, 2 pi), v = theta / pi with theta the angle
//!   from the +y pole (the seed's Figure 19 pole at v = 0).
//! - `cylinder(segments)`: radius 1, y in [-1, 1]; side u as the sphere,
//!   v = (1 - y) / 2; caps with u = x/2 + 1/2, v = z/2 + 1/2 (top) mirrored
//!   for the bottom.
//! - `cone(segments)`: apex (0, 1, 0), base radius 1 at y = -1; side u as the
//!   sphere, v = (1 - y) / 2; base cap as the cylinder's bottom.
//! - `pyramid()`: square base [-1, 1]^2 at y = -1, apex (0, 1, 0) (Figure 7);
//!   each side face maps the triangle (0, 1), (1, 1), (1/2, 0) of the texture.
//! - `bilinear_patch(c, n)` and `bezier_patch(c, n)` (`parametrization.rs`):
//!   an n x n tessellation whose uv are the patch parameters (s, t)
//!   (Figure 6).

use std::f32::consts::{PI, TAU};

use glam::{Vec2, Vec3};

use super::mesh::{Mesh, Vertex};
use super::parametrization::triangle;
use crate::error::{Error, Result};

/// Largest tessellation count accepted (per axis).
pub const MAX_SEGMENTS: u32 = 4096;

pub(super) fn check_segments(what: &'static str, n: u32, min: u32) -> Result<()> {
    if (min..=MAX_SEGMENTS).contains(&n) {
        Ok(())
    } else {
        Err(Error::invalid(
            what,
            format!("{n}; expected {min} to {MAX_SEGMENTS}"),
        ))
    }
}

pub(super) fn face_normal(a: Vec3, b: Vec3, c: Vec3) -> Vec3 {
    (b - a).cross(c - a).normalize_or_zero()
}

/// A quadrilateral from four corners and their uvs, split along 0-2.
#[must_use]
pub fn quad(p: [Vec3; 4], uv: [Vec2; 4]) -> Mesh {
    let n = face_normal(p[0], p[1], p[2]);
    let n = if n == Vec3::ZERO {
        face_normal(p[0], p[2], p[3])
    } else {
        n
    };
    Mesh {
        vertices: (0..4).map(|i| Vertex::new(p[i], n, uv[i])).collect(),
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        tangents: Vec::new(),
    }
}

/// The plane y = 0 of size `sx` x `sz`, centred at the origin, facing +y.
#[must_use]
pub fn plane(sx: f32, sz: f32) -> Mesh {
    let (hx, hz) = (sx / 2.0, sz / 2.0);
    // Seen from above (+y) with -z up the screen, x right: counter-clockwise.
    quad(
        [
            Vec3::new(-hx, 0.0, hz),
            Vec3::new(hx, 0.0, hz),
            Vec3::new(hx, 0.0, -hz),
            Vec3::new(-hx, 0.0, -hz),
        ],
        [
            Vec2::new(0.0, 1.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(0.0, 0.0),
        ],
    )
}

/// The cube [-1, 1]^3, every face carrying the whole texture.
#[must_use]
pub fn cube() -> Mesh {
    // (normal, right, up) of each face as seen from outside.
    let faces = [
        (Vec3::Z, Vec3::X, Vec3::Y),
        (Vec3::NEG_Z, Vec3::NEG_X, Vec3::Y),
        (Vec3::X, Vec3::NEG_Z, Vec3::Y),
        (Vec3::NEG_X, Vec3::Z, Vec3::Y),
        (Vec3::Y, Vec3::X, Vec3::NEG_Z),
        (Vec3::NEG_Y, Vec3::X, Vec3::Z),
    ];
    let mut mesh = Mesh::default();
    for (n, r, u) in faces {
        mesh.append(&quad(
            [n - r - u, n + r - u, n + r + u, n - r + u],
            [
                Vec2::new(0.0, 1.0),
                Vec2::new(1.0, 1.0),
                Vec2::new(1.0, 0.0),
                Vec2::new(0.0, 0.0),
            ],
        ));
    }
    mesh
}

/// A grid of (cols + 1) x (rows + 1) vertices from `f(s, t)` -> (position,
/// normal), uv = (s, t), with triangles wound so that increasing s then t is
/// counter-clockwise seen from the side the normal points to.
pub(super) fn grid(cols: u32, rows: u32, f: impl Fn(f32, f32) -> (Vec3, Vec3)) -> Mesh {
    let mut vertices = Vec::with_capacity(((cols + 1) * (rows + 1)) as usize);
    for j in 0..=rows {
        for i in 0..=cols {
            let (s, t) = (i as f32 / cols as f32, j as f32 / rows as f32);
            let (p, n) = f(s, t);
            vertices.push(Vertex::new(p, n, Vec2::new(s, t)));
        }
    }
    let idx = |i: u32, j: u32| j * (cols + 1) + i;
    let mut triangles = Vec::with_capacity((2 * cols * rows) as usize);
    for j in 0..rows {
        for i in 0..cols {
            let (a, b, c, d) = (idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1));
            triangles.push([a, d, c]);
            triangles.push([a, c, b]);
        }
    }
    Mesh {
        vertices,
        triangles,
        tangents: Vec::new(),
    }
}

fn around(phi: f32) -> Vec3 {
    Vec3::new(phi.cos(), 0.0, -phi.sin())
}

/// The unit sphere with `segments` around and `rings` from pole to pole.
pub fn sphere(segments: u32, rings: u32) -> Result<Mesh> {
    check_segments("sphere segments", segments, 3)?;
    check_segments("sphere rings", rings, 2)?;
    Ok(grid(segments, rings, |s, t| {
        let (phi, theta) = (s * TAU, t * PI);
        let p = around(phi) * theta.sin() + Vec3::Y * theta.cos();
        (p, p)
    }))
}

fn disc(segments: u32, y: f32, up: bool) -> Mesh {
    let n = if up { Vec3::Y } else { Vec3::NEG_Y };
    let uv = |p: Vec3| {
        let v = if up { p.z } else { -p.z };
        Vec2::new(p.x / 2.0 + 0.5, v / 2.0 + 0.5)
    };
    let centre = Vec3::new(0.0, y, 0.0);
    let mut vertices = vec![Vertex::new(centre, n, uv(centre))];
    for i in 0..=segments {
        let p = around(i as f32 / segments as f32 * TAU) + centre;
        vertices.push(Vertex::new(p, n, uv(p)));
    }
    let triangles = (1..=segments)
        .map(|i| if up { [0, i, i + 1] } else { [0, i + 1, i] })
        .collect();
    Mesh {
        vertices,
        triangles,
        tangents: Vec::new(),
    }
}

/// The cylinder of radius 1 and y in [-1, 1], with caps.
pub fn cylinder(segments: u32) -> Result<Mesh> {
    check_segments("cylinder segments", segments, 3)?;
    let mut mesh = grid(segments, 1, |s, t| {
        let a = around(s * TAU);
        (a + Vec3::Y * (1.0 - 2.0 * t), a)
    });
    mesh.append(&disc(segments, 1.0, true));
    mesh.append(&disc(segments, -1.0, false));
    Ok(mesh)
}

/// The cone with apex (0, 1, 0) and base radius 1 at y = -1, with its base.
pub fn cone(segments: u32) -> Result<Mesh> {
    check_segments("cone segments", segments, 3)?;
    // The side's normal leans up by the slope: (cos, 1/2, -sin) normalised.
    let mut mesh = grid(segments, 8, |s, t| {
        let a = around(s * TAU);
        let p = a * t + Vec3::Y * (1.0 - 2.0 * t);
        (p, (a + Vec3::Y * 0.5).normalize())
    });
    mesh.append(&disc(segments, -1.0, false));
    Ok(mesh)
}

/// The square pyramid of Figure 7: base [-1, 1]^2 at y = -1, apex (0, 1, 0).
#[must_use]
pub fn pyramid() -> Mesh {
    let apex = Vec3::Y;
    let base = [
        Vec3::new(-1.0, -1.0, 1.0),
        Vec3::new(1.0, -1.0, 1.0),
        Vec3::new(1.0, -1.0, -1.0),
        Vec3::new(-1.0, -1.0, -1.0),
    ];
    let mut mesh = Mesh::default();
    for i in 0..4 {
        mesh.append(&triangle(
            [base[i], base[(i + 1) % 4], apex],
            [
                Vec2::new(0.0, 1.0),
                Vec2::new(1.0, 1.0),
                Vec2::new(0.5, 0.0),
            ],
        ));
    }
    mesh.append(&quad(
        [base[3], base[2], base[1], base[0]],
        [
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(0.0, 1.0),
        ],
    ));
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::parametrization::{bezier_patch, bilinear_patch};

    /// Front faces: the winding's normal agrees with the vertex normals.
    fn windings_agree_with_normals(m: &Mesh) {
        for t in &m.triangles {
            let [a, b, c] = t.map(|i| m.vertices[i as usize]);
            let n = (b.position - a.position).cross(c.position - a.position);
            if n.length() < 1e-6 {
                continue; // degenerate at a pole or apex
            }
            let avg = a.normal + b.normal + c.normal;
            assert!(n.dot(avg) > 0.0, "triangle {t:?} winds against its normals");
        }
    }

    #[test]
    fn sphere_parametrization() {
        let m = sphere(16, 8).unwrap();
        windings_agree_with_normals(&m);
        for v in &m.vertices {
            assert!((v.position.length() - 1.0).abs() < 1e-5);
            // v = theta / pi: the +y pole at v = 0.
            assert!((v.position.y - (v.uv.y * PI).cos()).abs() < 1e-5);
            if v.position.x.abs() + v.position.z.abs() > 1e-3 {
                let phi = (-v.position.z).atan2(v.position.x).rem_euclid(TAU);
                let u = v.uv.x.rem_euclid(1.0);
                assert!((phi / TAU - u).abs() < 1e-4 || (phi / TAU - u).abs() > 1.0 - 1e-4);
            }
        }
        assert!(sphere(2, 8).is_err());
        assert!(sphere(100_000, 8).is_err());
    }

    #[test]
    fn every_primitive_winds_with_its_normals() {
        windings_agree_with_normals(&plane(2.0, 2.0));
        windings_agree_with_normals(&cube());
        windings_agree_with_normals(&cylinder(12).unwrap());
        windings_agree_with_normals(&cone(12).unwrap());
        windings_agree_with_normals(&pyramid());
        let c = [
            Vec3::new(-1.0, 0.0, -1.0),
            Vec3::new(1.0, 0.0, -1.0),
            Vec3::new(1.0, 0.0, 1.0),
            Vec3::new(-1.0, 0.0, 1.0),
        ];
        let p = bilinear_patch(c, 4).unwrap();
        windings_agree_with_normals(&p);
        assert!(p
            .vertices
            .iter()
            .all(|v| v.normal.y < -0.99 || v.normal.y > 0.99));
    }

    #[test]
    fn plane_and_cylinder_uvs() {
        let m = plane(4.0, 2.0);
        for v in &m.vertices {
            assert_eq!(
                v.uv,
                Vec2::new(v.position.x / 4.0 + 0.5, v.position.z / 2.0 + 0.5)
            );
            assert_eq!(v.normal, Vec3::Y);
        }
        let c = cylinder(8).unwrap();
        for v in c.vertices.iter().filter(|v| v.normal.y == 0.0) {
            assert!((v.uv.y - (1.0 - v.position.y) / 2.0).abs() < 1e-6);
        }
    }

    #[test]
    fn patches_interpolate_their_corners() {
        let c = [Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 1.0), Vec3::Y];
        let m = bilinear_patch(c, 2).unwrap();
        // uv (0.5, 0.5) is the mean of the four corners.
        let mid = m
            .vertices
            .iter()
            .find(|v| v.uv == Vec2::splat(0.5))
            .unwrap();
        assert!((mid.position - Vec3::new(0.5, 0.5, 0.25)).length() < 1e-6);
        // A flat Bezier patch with control points on a grid is the bilinear map.
        let grid: [Vec3; 16] =
            std::array::from_fn(|k| Vec3::new((k % 4) as f32 / 3.0, 0.0, (k / 4) as f32 / 3.0));
        let b = bezier_patch(&grid, 4).unwrap();
        for v in &b.vertices {
            assert!((v.position - Vec3::new(v.uv.x, 0.0, v.uv.y)).length() < 1e-5);
        }
        windings_agree_with_normals(&b);
    }
}
