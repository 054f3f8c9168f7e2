//! glTF 2.0 models (`.gltf` with embedded or external buffers, and `.glb`):
//! the triangle primitives of the default scene with their node transforms,
//! POSITION, NORMAL (computed when missing), TEXCOORD_0, TANGENT, and each
//! material's metallic-roughness parameters: base colour, metallic and
//! roughness (factors and textures, with their samplers' wrap modes and
//! filters), normal texture, emissive factor and texture, alpha mode and
//! cutoff. glTF's texture origin is the top left, as texkit's.
//!
//! Images and buffers are read by texkit itself (base64 data URIs, files
//! relative to the model, or buffer views), so image decoding goes through
//! the same size limits as every other texture.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use base64::Engine as _;
use glam::{Mat4, Vec2, Vec3, Vec4};

use super::mesh::{Mesh, Vertex};
use super::obj::compute_normals;
use super::tangents::generate_tangents;
use crate::error::{Error, Result};
use crate::image::{decode_bytes, ColorSpace, Decoded, Limits};
use crate::limits;
use crate::texture::{Filter, MipFilter, MipMap, Texture2D, Wrap2, WrapMode};

/// glTF's `alphaMode` values.
pub use gltf::material::AlphaMode as GltfAlphaMode;

/// A glTF material (metallic-roughness).
#[derive(Clone, Debug)]
pub struct GltfMaterial {
    /// `baseColorFactor` (linear RGBA).
    pub factor: Vec4,
    /// Index into [`GltfModel::textures`] of `baseColorTexture`.
    pub texture: Option<usize>,
    /// `normalTexture`: index into [`GltfModel::data_maps`] and its scale.
    pub normal: Option<(usize, f32)>,
    /// `metallicFactor`.
    pub metallic: f32,
    /// `roughnessFactor`.
    pub roughness: f32,
    /// `metallicRoughnessTexture` (G roughness, B metalness): index into
    /// [`GltfModel::data_maps`].
    pub metallic_roughness: Option<usize>,
    /// `emissiveFactor` (linear RGB).
    pub emissive: Vec3,
    /// Index into [`GltfModel::textures`] of `emissiveTexture`.
    pub emissive_texture: Option<usize>,
    /// `alphaMode`, as the glTF crate reads it (the scene loader maps it to
    /// `material::AlphaMode`, which sits above geometry in the module order).
    pub alpha_mode: GltfAlphaMode,
    /// `alphaCutoff` (0.5 when absent).
    pub alpha_cutoff: f32,
}

/// What texkit takes from a glTF file.
#[derive(Clone, Debug)]
pub struct GltfModel {
    /// Meshes in world space, each with its material (index into `materials`).
    pub meshes: Vec<(Mesh, Option<usize>)>,
    /// Materials.
    pub materials: Vec<GltfMaterial>,
    /// Base-colour textures (sRGB), with the sampler's wrap and filter.
    pub textures: Vec<Texture2D>,
    /// Data textures, read without the sRGB decode: normal and
    /// metallic-roughness textures.
    pub data_maps: Vec<Texture2D>,
}

fn bad(path: &Path, message: impl Into<String>) -> Error {
    Error::Parse {
        path: path.to_path_buf(),
        format: "glTF",
        message: message.into(),
    }
}

/// Bytes of a URI: a base64 data URI or a file relative to the model
/// (inside `root`, when given: [`load_gltf_within`]).
fn read_uri(path: &Path, root: Option<&Path>, uri: &str) -> Result<Vec<u8>> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let (_, data) = rest
            .split_once(";base64,")
            .ok_or_else(|| bad(path, "a data URI that is not base64"))?;
        return base64::engine::general_purpose::STANDARD
            .decode(data)
            .map_err(|e| bad(path, format!("invalid base64 in a data URI: {e}")));
    }
    let file = path.parent().unwrap_or(Path::new(".")).join(uri);
    match root {
        Some(root) => crate::limits::read_input(&crate::limits::within(root, &file, uri)?),
        None => crate::limits::read_input(&file),
    }
}

/// Reads a glTF 2.0 model.
///
/// The `gltf` crate trusts parts of its input: it indexes out of bounds
/// while validating an attribute that names a missing accessor
/// (gltf-json 1.4.1, `mesh.rs:151`) and reaches `unreachable!()` for an
/// index or TEXCOORD accessor of a component type the specification
/// forbids (gltf 1.4.1, `mesh/mod.rs:396` and `:430`). Those panics are
/// caught here and reported as errors naming the file
/// (`limits::guard`).
pub fn load_gltf(path: impl AsRef<Path>) -> Result<GltfModel> {
    load_gltf_within(path.as_ref(), None)
}

/// [`load_gltf`] whose external buffers and images must resolve inside the
/// canonical folder `root`, when given (untrusted scenes).
pub fn load_gltf_within(path: &Path, root: Option<&Path>) -> Result<GltfModel> {
    parse_gltf_bytes(&crate::limits::read_input(path)?, path, root)
}

/// A glTF or GLB model from bytes in memory; `path` names them in errors
/// and external URIs are relative to it (inside `root`, when given).
pub fn parse_gltf_bytes(bytes: &[u8], path: &Path, root: Option<&Path>) -> Result<GltfModel> {
    crate::limits::guard(path, "glTF", || parse_gltf(path, root, bytes))
}

/// Checks what gltf-json's validation and the gltf crate trust: it indexes
/// the accessor of a primitive's POSITION before checking that it exists
/// (gltf-json 1.4.1, `mesh.rs:151`), and unwraps optional image fields.
fn check_before_validation(path: &Path, bytes: &[u8]) -> Result<()> {
    let Ok(raw) = gltf::Gltf::from_slice_without_validation(bytes) else {
        // The validating parse below reports what is wrong.
        return Ok(());
    };
    let json = raw.document.as_json();
    // gltf 1.4.1 `image.rs:125-128` unwraps the MIME type of an image in a
    // buffer view, and the URI of one that is not.
    for (i, image) in json.images.iter().enumerate() {
        let ok = match image.buffer_view {
            Some(_) => image.mime_type.is_some(),
            None => image.uri.is_some(),
        };
        if !ok {
            return Err(bad(
                path,
                format!("image {i} needs a uri, or a bufferView with a mimeType"),
            ));
        }
    }
    for (m, mesh) in json.meshes.iter().enumerate() {
        for prim in &mesh.primitives {
            let named = prim.attributes.values().chain(prim.indices.as_ref());
            if let Some(i) = named
                .map(|i| i.value())
                .find(|&i| i >= json.accessors.len())
            {
                return Err(bad(
                    path,
                    format!(
                        "mesh {m} names accessor {i}, but the file has {}",
                        json.accessors.len()
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Checks an accessor's component type and shape before the `gltf` crate
/// reads it: its readers reach `unreachable!()` on a component type the
/// specification forbids for the attribute (gltf 1.4.1, `mesh/mod.rs:396`
/// and `:430`).
/// Its readers also assert a view's stride against the element size and
/// compute extents with unchecked arithmetic (`count - 1` of a count of 0), so every element must lie
/// inside its view and every view inside its buffer.
fn check_accessor(
    path: &Path,
    buffers: &[Vec<u8>],
    what: &str,
    a: &gltf::Accessor,
    types: &[gltf::accessor::DataType],
    dims: gltf::accessor::Dimensions,
) -> Result<()> {
    let i = a.index();
    if !types.contains(&a.data_type()) || a.dimensions() != dims {
        return Err(bad(
            path,
            format!(
                "accessor {i} ({what}) is {:?} {:?}; glTF requires {dims:?} of {types:?}",
                a.dimensions(),
                a.data_type()
            ),
        ));
    }
    if a.count() == 0 {
        // The readers compute count - 1 (gltf 1.4.1, accessor/util.rs:384).
        return Err(bad(
            path,
            format!("accessor {i} ({what}) has count 0; glTF requires at least 1"),
        ));
    }
    if a.sparse().is_some() {
        return Err(bad(
            path,
            format!("accessor {i} is sparse; texkit reads dense accessors only"),
        ));
    }
    let Some(view) = a.view() else {
        return Err(bad(
            path,
            format!("accessor {i} ({what}) has no buffer view"),
        ));
    };
    let size = a.size();
    let stride = view.stride().unwrap_or(size);
    let buffer = buffers.get(view.buffer().index()).map_or(0, Vec::len);
    let view_end = view.offset().checked_add(view.length());
    let last = a.count().checked_sub(1).map_or(Some(0), |n| {
        n.checked_mul(stride)?
            .checked_add(a.offset())?
            .checked_add(size)
    });
    match (view_end, last) {
        _ if stride < size => Err(bad(
            path,
            format!("accessor {i}: its view's stride {stride} is less than its element size {size}"),
        )),
        (Some(end), Some(last)) if end <= buffer && last <= view.length() => Ok(()),
        _ => Err(bad(
            path,
            format!(
                "accessor {i} ({what}): {} elements of {size} bytes at offset {} do not fit its view of {} bytes at {} in a buffer of {buffer}",
                a.count(),
                a.offset(),
                view.length(),
                view.offset()
            ),
        )),
    }
}

fn parse_gltf(path: &Path, root: Option<&Path>, bytes: &[u8]) -> Result<GltfModel> {
    check_before_validation(path, bytes)?;
    let gltf = gltf::Gltf::from_slice(bytes).map_err(|e| bad(path, e.to_string()))?;
    let doc = &gltf.document;
    let buffers: Vec<Vec<u8>> = doc
        .buffers()
        .map(|b| {
            let data = match b.source() {
                gltf::buffer::Source::Bin => gltf.blob.clone().ok_or_else(|| {
                    bad(
                        path,
                        "a buffer refers to the GLB binary chunk, which is missing",
                    )
                })?,
                gltf::buffer::Source::Uri(uri) => read_uri(path, root, uri)?,
            };
            if data.len() < b.length() {
                return Err(bad(
                    path,
                    format!(
                        "buffer {} holds {} bytes, {} declared",
                        b.index(),
                        data.len(),
                        b.length()
                    ),
                ));
            }
            Ok(data)
        })
        .collect::<Result<_>>()?;
    let textures = doc
        .textures()
        .map(|t| texture(path, root, &buffers, &t, ColorSpace::Srgb))
        .collect::<Result<Vec<_>>>()?;
    // Normal and metallic-roughness textures hold data: read again without
    // the sRGB decode.
    let mut data_maps = Vec::new();
    let mut data = |t: &gltf::Texture| -> Result<usize> {
        data_maps.push(texture(path, root, &buffers, t, ColorSpace::Linear)?);
        Ok(data_maps.len() - 1)
    };
    let materials = doc
        .materials()
        .map(|m| {
            let pbr = m.pbr_metallic_roughness();
            let normal = match m.normal_texture() {
                Some(n) => Some((data(&n.texture())?, n.scale())),
                None => None,
            };
            let metallic_roughness = match pbr.metallic_roughness_texture() {
                Some(t) => Some(data(&t.texture())?),
                None => None,
            };
            Ok(GltfMaterial {
                factor: Vec4::from_array(pbr.base_color_factor()),
                texture: pbr.base_color_texture().map(|t| t.texture().index()),
                normal,
                metallic: pbr.metallic_factor(),
                roughness: pbr.roughness_factor(),
                metallic_roughness,
                emissive: Vec3::from_array(m.emissive_factor()),
                emissive_texture: m.emissive_texture().map(|t| t.texture().index()),
                alpha_mode: m.alpha_mode(),
                alpha_cutoff: m.alpha_cutoff().unwrap_or(0.5),
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let mut meshes = Vec::new();
    let scene = doc
        .default_scene()
        .or_else(|| doc.scenes().next())
        .ok_or_else(|| bad(path, "the file has no scene"))?;
    // The node graph is flattened depth first. A node may be instanced
    // under several parents (a DAG), but a node that is its own ancestor
    // is an error, and the visits and the instanced triangles are bounded
    // before any copy is made. Each mesh is read once and copied per
    // instance.
    let mut stack: Vec<(gltf::Node, Mat4, usize)> =
        scene.nodes().map(|n| (n, Mat4::IDENTITY, 0)).collect();
    let mut ancestors: Vec<usize> = Vec::new();
    let mut read: HashMap<usize, Vec<(Mesh, Option<usize>)>> = HashMap::new();
    let (mut visits, mut triangles, mut bytes) = (0usize, 0u64, 0u64);
    while let Some((node, parent, depth)) = stack.pop() {
        ancestors.truncate(depth);
        if ancestors.contains(&node.index()) {
            return Err(bad(
                path,
                format!(
                    "node {} is its own ancestor (the node graph has a cycle)",
                    node.index()
                ),
            ));
        }
        ancestors.push(node.index());
        visits += 1;
        if visits > limits::MAX_NODE_VISITS {
            return Err(bad(
                path,
                format!(
                    "its node graph has more than {} node instances",
                    limits::MAX_NODE_VISITS
                ),
            ));
        }
        let m = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        if let Some(mesh) = node.mesh() {
            let parts = match read.entry(mesh.index()) {
                std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
                std::collections::hash_map::Entry::Vacant(e) => {
                    e.insert(mesh_parts(path, &buffers, &materials, &mesh)?)
                }
            };
            for (part, material) in parts.iter() {
                triangles += part.triangles.len() as u64;
                bytes += limits::bytes_of::<Vertex>(part.vertices.len() as u64)
                    + limits::bytes_of::<[u32; 3]>(part.triangles.len() as u64)
                    + limits::bytes_of::<Vec4>(part.tangents.len() as u64);
                if triangles > limits::MAX_TRIANGLES {
                    return Err(bad(
                        path,
                        format!(
                            "its meshes, instanced by its node graph, have more than {} triangles",
                            limits::MAX_TRIANGLES
                        ),
                    ));
                }
                limits::check_memory(format_args!("{}'s instanced meshes", path.display()), bytes)?;
                meshes.push((part.transformed(m), *material));
            }
        }
        stack.extend(node.children().map(|c| (c, m, depth + 1)));
    }
    Ok(GltfModel {
        meshes,
        materials,
        textures,
        data_maps,
    })
}

/// A mesh's primitives, read once, each with its material: triangles only.
fn mesh_parts(
    path: &Path,
    buffers: &[Vec<u8>],
    materials: &[GltfMaterial],
    mesh: &gltf::Mesh,
) -> Result<Vec<(Mesh, Option<usize>)>> {
    let mut parts = Vec::new();
    for prim in mesh.primitives() {
        if prim.mode() != gltf::mesh::Mode::Triangles {
            return Err(bad(
                path,
                format!(
                    "mesh {} has a {:?} primitive; texkit draws triangles only",
                    mesh.index(),
                    prim.mode()
                ),
            ));
        }
        let mut part = primitive(path, buffers, &prim)?;
        let normal_mapped = prim
            .material()
            .index()
            .and_then(|i| materials.get(i))
            .is_some_and(|m| m.normal.is_some());
        if normal_mapped && part.tangents.is_empty() {
            generate_tangents(&mut part);
        }
        parts.push((part, prim.material().index()));
    }
    Ok(parts)
}

fn primitive(path: &Path, buffers: &[Vec<u8>], prim: &gltf::Primitive) -> Result<Mesh> {
    use gltf::accessor::{DataType as T, Dimensions as D};
    use gltf::Semantic as S;
    if let Some(a) = prim.indices() {
        check_accessor(
            path,
            buffers,
            "indices",
            &a,
            &[T::U8, T::U16, T::U32],
            D::Scalar,
        )?;
    }
    for (semantic, a) in prim.attributes() {
        match semantic {
            S::Positions | S::Normals => {
                check_accessor(path, buffers, "a vec3 attribute", &a, &[T::F32], D::Vec3)?
            }
            S::Tangents => check_accessor(path, buffers, "TANGENT", &a, &[T::F32], D::Vec4)?,
            S::TexCoords(_) => {
                check_accessor(
                    path,
                    buffers,
                    "TEXCOORD",
                    &a,
                    &[T::U8, T::U16, T::F32],
                    D::Vec2,
                )?;
            }
            _ => {}
        }
    }
    let reader = prim.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
    let positions: Vec<[f32; 3]> = reader
        .read_positions()
        .ok_or_else(|| bad(path, "a primitive has no POSITION attribute"))?
        .collect();
    let n = positions.len();
    let normals: Option<Vec<[f32; 3]>> = reader.read_normals().map(Iterator::collect);
    let uvs: Option<Vec<[f32; 2]>> = reader.read_tex_coords(0).map(|t| t.into_f32().collect());
    let indices: Vec<u32> = match reader.read_indices() {
        Some(i) => i.into_u32().collect(),
        None => (0..n as u32).collect(),
    };
    if normals.as_ref().is_some_and(|v| v.len() != n) || uvs.as_ref().is_some_and(|v| v.len() != n)
    {
        return Err(bad(path, "a primitive's attributes have different lengths"));
    }
    let mut mesh = Mesh {
        vertices: (0..n)
            .map(|i| {
                Vertex::new(
                    Vec3::from_array(positions[i]),
                    normals
                        .as_ref()
                        .map_or(Vec3::ZERO, |v| Vec3::from_array(v[i]).normalize_or_zero()),
                    uvs.as_ref().map_or(Vec2::ZERO, |v| Vec2::from_array(v[i])),
                )
            })
            .collect(),
        triangles: indices
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .collect(),
        tangents: Vec::new(),
    };
    if normals.is_none() {
        compute_normals(&mut mesh);
    }
    if let Some(t) = reader.read_tangents() {
        mesh.tangents = t.map(Vec4::from_array).collect();
        if mesh.tangents.len() != n {
            return Err(bad(path, "a primitive's TANGENT has a different length"));
        }
    }
    mesh.validate().map_err(|e| bad(path, e.to_string()))?;
    Ok(mesh)
}

fn wrap(mode: gltf::texture::WrappingMode) -> WrapMode {
    match mode {
        gltf::texture::WrappingMode::ClampToEdge => WrapMode::Clamp,
        gltf::texture::WrappingMode::MirroredRepeat => WrapMode::Mirror,
        gltf::texture::WrappingMode::Repeat => WrapMode::Repeat,
    }
}

fn texture(
    path: &Path,
    root: Option<&Path>,
    buffers: &[Vec<u8>],
    t: &gltf::Texture,
    space: ColorSpace,
) -> Result<Texture2D> {
    let (bytes, name): (Vec<u8>, PathBuf) = match t.source().source() {
        gltf::image::Source::Uri { uri, .. } => (
            read_uri(path, root, uri)?,
            path.with_extension(format!("image{}", t.source().index())),
        ),
        gltf::image::Source::View { view, .. } => {
            let buf = buffers
                .get(view.buffer().index())
                .ok_or_else(|| bad(path, "an image refers to a missing buffer"))?;
            let end = view.offset() + view.length();
            let data = buf
                .get(view.offset()..end)
                .ok_or_else(|| bad(path, "an image's buffer view is out of range"))?;
            (data.to_vec(), path.to_path_buf())
        }
    };
    let sampler = t.sampler();
    let w = Wrap2 {
        u: wrap(sampler.wrap_s()),
        v: wrap(sampler.wrap_t()),
    };
    let mip = match decode_bytes(&bytes, &name, space, &Limits::DEFAULT)? {
        Decoded::Rgba8(img) => MipMap::from_rgba8(&img, space, MipFilter::Box, w),
        Decoded::Float(img) => MipMap::from_image(img, MipFilter::Box, w)?,
    };
    use gltf::texture::{MagFilter, MinFilter};
    let filter = match (sampler.mag_filter(), sampler.min_filter()) {
        (Some(MagFilter::Nearest), Some(MinFilter::Nearest)) => Filter::Nearest,
        (_, Some(MinFilter::Linear | MinFilter::Nearest)) => Filter::Bilinear,
        _ => Filter::Trilinear,
    };
    Ok(Texture2D::new(mip).with_wrap(w).with_filter(filter))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn data_uris_decode() {
        let p = Path::new("m.gltf");
        assert_eq!(
            read_uri(p, None, "data:application/octet-stream;base64,AAEC").unwrap(),
            [0, 1, 2]
        );
        assert!(read_uri(p, None, "data:text/plain,abc").is_err());
        assert!(read_uri(p, None, "data:;base64,@@@").is_err());
    }
}
