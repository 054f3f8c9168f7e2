//! `[[objects]]`: primitives with their transforms, and meshes from OBJ
//! and glTF files.

use glam::{Mat4, Vec2, Vec3};

use super::materials::gltf_material;
use super::schema::*;
use super::{find, finite, v3, Files};
use crate::error::{Error, Result};
use crate::geometry::{parametrization, primitives, Mesh, Transform};
use crate::material::{Lighting, Material};
use crate::scene::Scene;

pub(super) fn points<const N: usize>(what: &'static str, p: &Option<Vec<V3>>) -> Result<[Vec3; N]> {
    let p = p
        .as_ref()
        .ok_or_else(|| Error::invalid(what, format!("missing; expected {N} points [x, y, z]")))?;
    if p.len() != N {
        return Err(Error::invalid(
            what,
            format!("{} points given; expected {N}", p.len()),
        ));
    }
    finite(what, &p.concat())?;
    Ok(std::array::from_fn(|i| v3(p[i])))
}

pub(super) fn uvs<const N: usize>(u: &Option<Vec<V2>>, default: [V2; N]) -> Result<[Vec2; N]> {
    let u = match u {
        Some(u) if u.len() != N => {
            return Err(Error::invalid(
                "uvs",
                format!("{} pairs given; expected {N}", u.len()),
            ))
        }
        Some(u) => u.clone(),
        None => default.to_vec(),
    };
    finite("uvs", &u.concat())?;
    Ok(std::array::from_fn(|i| Vec2::from_array(u[i])))
}

pub(super) fn object(o: &FileObject) -> Result<(Mesh, Mat4)> {
    if o.file.is_some() || o.lighting.is_some() {
        return Err(Error::invalid(
            "keys",
            "`file` and `lighting` belong to mesh objects only",
        ));
    }
    let seg = o.segments.unwrap_or(64);
    let mesh = match o.kind.as_str() {
        "quad" => primitives::quad(
            points("positions", &o.positions)?,
            uvs(&o.uvs, [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]])?,
        ),
        "triangle" => parametrization::triangle(
            points("positions", &o.positions)?,
            uvs(&o.uvs, [[0.0, 1.0], [1.0, 1.0], [0.5, 0.0]])?,
        ),
        "plane" => {
            let [sx, sz] = o.size.unwrap_or([2.0, 2.0]);
            if !(sx.is_finite() && sz.is_finite() && sx > 0.0 && sz > 0.0) {
                return Err(Error::invalid(
                    "size",
                    format!("[{sx}, {sz}]; expected two positive numbers"),
                ));
            }
            primitives::plane(sx, sz)
        }
        "cube" => primitives::cube(),
        "sphere" => primitives::sphere(seg, o.rings.unwrap_or(seg / 2))?,
        "cylinder" => primitives::cylinder(seg)?,
        "cone" => primitives::cone(seg)?,
        "pyramid" => primitives::pyramid(),
        "patch" => {
            let n = o.subdivisions.unwrap_or(16);
            match o.patch.as_deref().unwrap_or("bezier") {
                "bilinear" => parametrization::bilinear_patch(points("points", &o.points)?, n)?,
                "bezier" => parametrization::bezier_patch(&points("points", &o.points)?, n)?,
                other => return Err(Error::unknown("patch kind", other, &["bilinear", "bezier"])),
            }
        }
        other => return Err(Error::unknown("object type", other, &OBJECT_TYPES)),
    };
    let mut mesh = mesh;
    if o.uv_scale.is_some() || o.uv_offset.is_some() {
        let s = Vec2::from_array(o.uv_scale.unwrap_or([1.0, 1.0]));
        let t = Vec2::from_array(o.uv_offset.unwrap_or([0.0, 0.0]));
        finite("uv_scale and uv_offset", &[s.x, s.y, t.x, t.y])?;
        for v in &mut mesh.vertices {
            v.uv = v.uv * s + t;
        }
    }
    let m = transform(&o.transform)?.matrix();
    Ok((mesh.transformed(m), m))
}

pub(super) fn transform(tr: &FileTransform) -> Result<Transform> {
    let t = Transform {
        translate: v3(tr.translate.unwrap_or([0.0; 3])),
        rotate: v3(tr.rotate.unwrap_or([0.0; 3])),
        scale: match tr.scale {
            None => Vec3::ONE,
            Some(FileScale::Uniform(s)) => Vec3::splat(s),
            Some(FileScale::PerAxis(s)) => v3(s),
        },
    };
    finite(
        "transform",
        &[
            t.translate.to_array(),
            t.rotate.to_array(),
            t.scale.to_array(),
        ]
        .concat(),
    )?;
    Ok(t)
}

/// A mesh file: OBJ (geometry) or glTF (geometry, materials, textures).
/// `material` overrides the file's materials; glTF materials are lit with
/// the object's `lighting` (default lambert).
pub(super) fn mesh_object(
    scene: &mut Scene,
    o: &FileObject,
    material: Option<usize>,
    dir: &Files,
) -> Result<()> {
    let file = o.file.as_ref().ok_or_else(|| {
        Error::invalid("file", "missing; a mesh needs a .obj, .gltf or .glb file")
    })?;
    let path = dir.path(file)?;
    let m = transform(&o.transform)?.matrix();
    let lighting = o
        .lighting
        .as_deref()
        .map(str::parse)
        .transpose()?
        .unwrap_or(Lighting::Lambert);
    let default = |scene: &mut Scene| {
        scene.add_material(Material::constant(Vec3::ONE).with_lighting(lighting))
    };
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("obj") => {
            let mesh = crate::geometry::obj::load_obj(&path)?;
            let mat = material.unwrap_or_else(|| default(scene));
            scene.add_placed_object(mesh.transformed(m), mat, m);
        }
        Some("gltf" | "glb") => {
            let model = crate::geometry::gltf::load_gltf_within(&path, dir.root)?;
            let first_texture = scene.textures.len();
            scene.textures.extend(model.textures);
            let first_data = scene.textures.len();
            scene.textures.extend(model.data_maps);
            let mats: Vec<usize> = model
                .materials
                .iter()
                .map(|gm| gltf_material(scene, gm, lighting, first_texture, first_data))
                .collect::<Result<_>>()?;
            let fallback = material.unwrap_or_else(|| default(scene));
            for (mesh, gm) in model.meshes {
                let mat = material
                    .or_else(|| gm.and_then(|g| mats.get(g).copied()))
                    .unwrap_or(fallback);
                scene.add_placed_object(mesh.transformed(m), mat, m);
            }
        }
        _ => {
            return Err(Error::unknown(
                "mesh file type",
                &path.display().to_string(),
                &["a .obj file", "a .gltf file", "a .glb file"],
            ))
        }
    }
    Ok(())
}

/// Object `i` (from 0) of the scene file, added to `scene`; `materials`
/// names the scene's materials.
pub(super) fn add(
    scene: &mut Scene,
    i: usize,
    ob: &FileObject,
    materials: &[(&str, usize)],
    dir: &Files,
) -> Result<()> {
    let context = |e: Error| e.in_scene(&format!("object {} ({})", i + 1, ob.kind));
    let material = match &ob.material {
        Some(name) => Some(find(
            materials,
            "material",
            name,
            &format!("object {}", i + 1),
        )?),
        None if ob.kind == "mesh" => None,
        None => {
            return Err(Error::scene(format!(
                "object {} ({}) needs a `material`",
                i + 1,
                ob.kind
            )))
        }
    };
    if ob.kind == "mesh" {
        mesh_object(scene, ob, material, dir).map_err(context)?;
    } else {
        let (mesh, placed) = object(ob).map_err(context)?;
        scene.add_placed_object(mesh, material.expect("required above"), placed);
    }
    Ok(())
}
