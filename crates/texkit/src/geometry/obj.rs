//! Wavefront OBJ meshes (through `tobj`): positions, normals and texture
//! coordinates, triangulated. OBJ's v axis points up, texkit's down, so
//! v is flipped (v' = 1 - v). Missing normals are computed (area-weighted
//! vertex normals); missing uvs are zero.

use std::path::Path;

use glam::{Vec2, Vec3};

use super::mesh::{Mesh, Vertex};
use crate::error::{Error, Result};

/// Reads every object of an OBJ file into one mesh.
pub fn load_obj(path: impl AsRef<Path>) -> Result<Mesh> {
    let path = path.as_ref();
    parse_obj(&crate::limits::read_input(path)?, path)
}

/// [`load_obj`] of bytes in memory; `path` names them in errors.
pub fn parse_obj(bytes: &[u8], path: &Path) -> Result<Mesh> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    // Materials are not used (scene files assign them), so `mtllib` files
    // are never opened: `mtllib /dev/zero` reads nothing.
    let no_materials = |_: &Path| Ok((Vec::new(), Default::default()));
    let (models, _) = crate::limits::guard(path, "OBJ", || {
        tobj::load_obj_buf(&mut &bytes[..], &options, no_materials).map_err(|e| Error::Parse {
            path: path.to_path_buf(),
            format: "OBJ",
            message: e.to_string(),
        })
    })?;
    let mut mesh = Mesh::default();
    for m in models {
        let m = m.mesh;
        let n = m.positions.len() / 3;
        let has_normals = m.normals.len() == 3 * n;
        let has_uvs = m.texcoords.len() == 2 * n;
        let part = Mesh {
            vertices: (0..n)
                .map(|i| {
                    let p = Vec3::new(
                        m.positions[3 * i],
                        m.positions[3 * i + 1],
                        m.positions[3 * i + 2],
                    );
                    let normal = if has_normals {
                        Vec3::new(m.normals[3 * i], m.normals[3 * i + 1], m.normals[3 * i + 2])
                            .normalize_or_zero()
                    } else {
                        Vec3::ZERO
                    };
                    let uv = if has_uvs {
                        Vec2::new(m.texcoords[2 * i], 1.0 - m.texcoords[2 * i + 1])
                    } else {
                        Vec2::ZERO
                    };
                    Vertex::new(p, normal, uv)
                })
                .collect(),
            triangles: m
                .indices
                .chunks_exact(3)
                .map(|t| [t[0], t[1], t[2]])
                .collect(),
            tangents: Vec::new(),
        };
        let mut part = part;
        if !has_normals {
            compute_normals(&mut part);
        }
        mesh.append(&part);
    }
    mesh.validate().map_err(|e| Error::Parse {
        path: path.to_path_buf(),
        format: "OBJ",
        message: e.to_string(),
    })?;
    Ok(mesh)
}

/// Area-weighted vertex normals from the triangles.
pub fn compute_normals(mesh: &mut Mesh) {
    let mut acc = vec![Vec3::ZERO; mesh.vertices.len()];
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| {
            mesh.vertices
                .get(i as usize)
                .map_or(Vec3::ZERO, |v| v.position)
        });
        let n = (b - a).cross(c - a);
        for &i in t {
            if let Some(s) = acc.get_mut(i as usize) {
                *s += n;
            }
        }
    }
    for (v, n) in mesh.vertices.iter_mut().zip(acc) {
        v.normal = n.normalize_or_zero();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_a_quad_with_flipped_v_and_computed_normals() {
        let dir = std::env::temp_dir().join(format!("texkit-obj-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("q.obj");
        std::fs::write(
            &path,
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3 4/4\n",
        )
        .unwrap();
        let m = load_obj(&path).unwrap();
        assert_eq!(m.triangles.len(), 2);
        let top_right = m
            .vertices
            .iter()
            .find(|v| v.position == Vec3::new(1.0, 1.0, 0.0))
            .unwrap();
        assert_eq!(top_right.uv, Vec2::new(1.0, 0.0));
        assert!(m
            .vertices
            .iter()
            .all(|v| (v.normal - Vec3::Z).length() < 1e-6));
        std::fs::write(&path, "v 0 0 0\nf 1 2 3\n").unwrap();
        assert!(load_obj(&path).is_err());
        assert!(load_obj(dir.join("missing.obj")).is_err());
    }
}
