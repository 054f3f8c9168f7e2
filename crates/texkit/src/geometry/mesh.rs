//! `Mesh`: vertices with position, normal and uv (the parametrization O(u, v)
//! of the seed's section 1), and triangles indexing them. Front faces wind
//! counter-clockwise seen from outside.

use glam::{EulerRot, Mat3, Mat4, Quat, Vec2, Vec3, Vec4};

use crate::error::{Error, Result};

/// One vertex: object-space position, unit normal and texture coordinates.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vertex {
    /// Position.
    pub position: Vec3,
    /// Unit normal (shading normal).
    pub normal: Vec3,
    /// Texture coordinates.
    pub uv: Vec2,
}

impl Vertex {
    /// A vertex from its parts.
    #[must_use]
    pub const fn new(position: Vec3, normal: Vec3, uv: Vec2) -> Self {
        Vertex {
            position,
            normal,
            uv,
        }
    }
}

/// A triangle mesh.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// The vertices.
    pub vertices: Vec<Vertex>,
    /// Triangles as indices into `vertices`, counter-clockwise from the front.
    pub triangles: Vec<[u32; 3]>,
    /// Per-vertex tangents (xyz, handedness w) for normal maps, or empty:
    /// from glTF, or [`crate::geometry::tangents::generate_tangents`].
    pub tangents: Vec<Vec4>,
}

impl Mesh {
    /// Checks that indices are in range and every number is finite.
    pub fn validate(&self) -> Result<()> {
        let n = self.vertices.len();
        if let Some((t, tri)) = self
            .triangles
            .iter()
            .enumerate()
            .find(|(_, tri)| tri.iter().any(|&i| i as usize >= n))
        {
            return Err(Error::invalid(
                "mesh",
                format!("triangle {t} refers to vertex {tri:?} but there are {n} vertices"),
            ));
        }
        if let Some(i) = self
            .vertices
            .iter()
            .position(|v| !(v.position.is_finite() && v.normal.is_finite() && v.uv.is_finite()))
        {
            return Err(Error::invalid(
                "mesh",
                format!("vertex {i} has a NaN or infinite position, normal or uv"),
            ));
        }
        if !self.tangents.is_empty() && self.tangents.len() != n {
            return Err(Error::invalid(
                "mesh",
                format!(
                    "{} tangents for {n} vertices; give one a vertex or none",
                    self.tangents.len()
                ),
            ));
        }
        if let Some(i) = self.tangents.iter().position(|t| !t.is_finite()) {
            return Err(Error::invalid(
                "mesh",
                format!("tangent {i} is NaN or infinite"),
            ));
        }
        Ok(())
    }

    /// Appends another mesh (tangents are kept only if both have them).
    pub fn append(&mut self, other: &Mesh) {
        let base = self.vertices.len() as u32;
        let both = (self.tangents.len() == self.vertices.len() || self.vertices.is_empty())
            && other.tangents.len() == other.vertices.len();
        if both {
            self.tangents.extend_from_slice(&other.tangents);
        } else {
            self.tangents.clear();
        }
        self.vertices.extend_from_slice(&other.vertices);
        self.triangles
            .extend(other.triangles.iter().map(|t| t.map(|i| i + base)));
    }

    /// The mesh with a transform applied (normals by the inverse transpose).
    #[must_use]
    pub fn transformed(&self, m: Mat4) -> Mesh {
        let normal = Mat3::from_mat4(m).inverse().transpose();
        let flip = m.determinant() < 0.0;
        Mesh {
            vertices: self
                .vertices
                .iter()
                .map(|v| Vertex {
                    position: m.transform_point3(v.position),
                    normal: (normal * v.normal).normalize_or_zero(),
                    uv: v.uv,
                })
                .collect(),
            // Tangents move with the surface; a mirror flips handedness.
            tangents: self
                .tangents
                .iter()
                .map(|t| {
                    let v = Mat3::from_mat4(m) * t.truncate();
                    v.normalize_or_zero().extend(if flip { -t.w } else { t.w })
                })
                .collect(),
            // A mirroring transform turns the winding over; turn it back.
            triangles: if flip {
                self.triangles.iter().map(|&[a, b, c]| [a, c, b]).collect()
            } else {
                self.triangles.clone()
            },
        }
    }
}

/// Object-to-world placement: scale, then rotate (degrees about x, then y,
/// then z), then translate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Translation.
    pub translate: Vec3,
    /// Rotation in degrees about x, y, z, applied in that order.
    pub rotate: Vec3,
    /// Scale per axis.
    pub scale: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Transform {
            translate: Vec3::ZERO,
            rotate: Vec3::ZERO,
            scale: Vec3::ONE,
        }
    }
}

impl Transform {
    /// The 4 x 4 matrix.
    #[must_use]
    pub fn matrix(&self) -> Mat4 {
        let r = Quat::from_euler(
            EulerRot::ZYX,
            self.rotate.z.to_radians(),
            self.rotate.y.to_radians(),
            self.rotate.x.to_radians(),
        );
        Mat4::from_scale_rotation_translation(self.scale, r, self.translate)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation_and_transforms() {
        let v = |x: f32| Vertex::new(Vec3::new(x, 0.0, 0.0), Vec3::Y, Vec2::ZERO);
        let mut m = Mesh {
            vertices: vec![v(0.0), v(1.0), v(2.0)],
            triangles: vec![[0, 1, 2]],
            tangents: Vec::new(),
        };
        assert!(m.validate().is_ok());
        m.triangles.push([0, 1, 3]);
        assert!(m.validate().unwrap_err().to_string().contains("triangle 1"));
        m.triangles.pop();
        let t = Transform {
            translate: Vec3::new(0.0, 5.0, 0.0),
            rotate: Vec3::new(0.0, 0.0, 90.0),
            scale: Vec3::splat(2.0),
        };
        let moved = m.transformed(t.matrix());
        assert!((moved.vertices[1].position - Vec3::new(0.0, 7.0, 0.0)).length() < 1e-5);
        assert!((moved.vertices[0].normal - Vec3::new(-1.0, 0.0, 0.0)).length() < 1e-5);
        let mirrored = m.transformed(Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0)));
        assert_eq!(mirrored.triangles[0], [0, 2, 1]);
    }
}
