//! Per-vertex tangents by MikkTSpace (Mikkelsen 2008, the `mikktspace`
//! crate), the frame tangent-space normal maps are baked in by glTF tools
//! and Blender. The uv handed to MikkTSpace has v flipped (1 - v), so that
//! the bitangent w N x T points up the image, glTF's and OpenGL's +Y of a
//! normal texture (texkit's v runs down the image).
//!
//! Vertices shared by triangles take the tangent of the last triangle
//! MikkTSpace reports for them; MikkTSpace gives shared vertices the same
//! tangent except across mirrored uv seams, which want split vertices.

use glam::{Vec3, Vec4};

use super::Mesh;

struct Geometry<'a> {
    mesh: &'a Mesh,
    tangents: Vec<Vec4>,
}

impl Geometry<'_> {
    fn vertex(&self, face: usize, vert: usize) -> usize {
        self.mesh.triangles[face][vert] as usize
    }
}

impl mikktspace::Geometry for Geometry<'_> {
    fn num_faces(&self) -> usize {
        self.mesh.triangles.len()
    }

    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }

    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.vertices[self.vertex(face, vert)]
            .position
            .to_array()
    }

    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.vertices[self.vertex(face, vert)]
            .normal
            .to_array()
    }

    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        let uv = self.mesh.vertices[self.vertex(face, vert)].uv;
        [uv.x, 1.0 - uv.y]
    }

    fn set_tangent_encoded(&mut self, tangent: [f32; 4], face: usize, vert: usize) {
        let v = self.vertex(face, vert);
        self.tangents[v] = Vec4::from_array(tangent);
    }
}

/// Sets `mesh.tangents` by MikkTSpace; false (tangents left empty) when
/// the mesh has no triangles or MikkTSpace cannot build a frame.
pub fn generate_tangents(mesh: &mut Mesh) -> bool {
    let mut g = Geometry {
        mesh,
        tangents: vec![Vec4::ZERO; mesh.vertices.len()],
    };
    if mesh.triangles.is_empty() || !mikktspace::generate_tangents(&mut g) {
        mesh.tangents.clear();
        return false;
    }
    let mut tangents = g.tangents;
    // Vertices no triangle uses: any unit vector across the normal.
    for (t, v) in tangents.iter_mut().zip(&mesh.vertices) {
        if t.truncate().length_squared() == 0.0 {
            *t = v.normal.any_orthonormal_vector().extend(1.0);
        }
    }
    mesh.tangents = tangents;
    true
}

/// The bitangent of a tangent (xyz, handedness w) at unit normal `n`.
#[must_use]
pub fn bitangent(n: Vec3, t: Vec4) -> Vec3 {
    n.cross(t.truncate()) * if t.w < 0.0 { -1.0 } else { 1.0 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    #[test]
    fn tangents_follow_u_and_bitangents_point_up_the_image() {
        // A quad in the xy plane facing +z, u along +x, v down (along -y).
        let mut m = crate::geometry::primitives::quad(
            [
                Vec3::new(-1.0, -1.0, 0.0),
                Vec3::new(1.0, -1.0, 0.0),
                Vec3::new(1.0, 1.0, 0.0),
                Vec3::new(-1.0, 1.0, 0.0),
            ],
            [
                Vec2::new(0.0, 1.0),
                Vec2::new(1.0, 1.0),
                Vec2::new(1.0, 0.0),
                Vec2::new(0.0, 0.0),
            ],
        );
        assert!(generate_tangents(&mut m));
        for (t, v) in m.tangents.iter().zip(&m.vertices) {
            assert!((t.truncate() - Vec3::X).length() < 1e-5, "{t}");
            // Up the image is +y here.
            assert!((bitangent(v.normal, *t) - Vec3::Y).length() < 1e-5);
        }
    }
}
