//! Material channels evaluated over a batch of fragments: constants
//! directly, every raster texture in one `sample_many` call (each fragment
//! through its own channel's uv transform), solid and procedural textures
//! point by point with the fragment's derivatives.

use glam::{Mat4, Vec3, Vec4};

use super::frame::Fragment;
use crate::material::{Channel, Material, Source, VolumeFilter};
use crate::procedural::filtered::Space;
use crate::scene::Scene;
use crate::texture::TexCoord;

/// How one material gives a channel.
#[derive(Clone, Copy)]
enum PerMaterial {
    /// The material has no such channel: the default.
    Missing,
    /// The same value everywhere (factor applied).
    Constant(Vec4),
    /// Read per fragment.
    Varying,
}

/// Per material, how it gives `pick`'s channel. Tabulated once so that the
/// loops over fragments index a table instead of matching on channels
/// (matching there let LLVM vectorise them into shuffle chains that took
/// release builds many minutes).
fn per_material<'m>(
    scene: &'m Scene,
    pick: impl Fn(&'m Material) -> Option<&'m Channel>,
) -> Vec<PerMaterial> {
    scene
        .materials
        .iter()
        .map(|m| match pick(m) {
            None => PerMaterial::Missing,
            Some(c) => c
                .constant_value()
                .map_or(PerMaterial::Varying, PerMaterial::Constant),
        })
        .collect()
}

/// The value of `pick(material)` at each fragment (the source's value times
/// the channel's factor), or `default` where the material has no such
/// channel.
pub(super) fn eval<'m>(
    scene: &'m Scene,
    to_object: &[Mat4],
    frags: &[Fragment],
    default: Vec4,
    pick: impl Fn(&'m Material) -> Option<&'m Channel> + Copy,
) -> Vec<Vec4> {
    let table = per_material(scene, pick);
    let mut out = vec![default; frags.len()];
    let mut batches: Vec<Vec<usize>> = Vec::new();
    for (k, f) in frags.iter().enumerate() {
        match table[f.material as usize] {
            PerMaterial::Missing => {}
            PerMaterial::Constant(c) => out[k] = c,
            PerMaterial::Varying => {
                let ch = pick(&scene.materials[f.material as usize]).expect("tabulated");
                if let Source::Texture(t) = ch.source {
                    if batches.len() <= t {
                        batches.resize(scene.textures.len().max(t + 1), Vec::new());
                    }
                    batches[t].push(k);
                } else {
                    out[k] = point(scene, to_object, ch, f) * ch.factor;
                }
            }
        }
    }
    for (t, which) in batches.iter().enumerate() {
        if which.is_empty() {
            continue;
        }
        let coords: Vec<TexCoord> = which
            .iter()
            .map(|&k| {
                let f = &frags[k];
                let ch = pick(&scene.materials[f.material as usize]).expect("batched above");
                ch.transform.apply(TexCoord::new(f.uv, f.dx, f.dy))
            })
            .collect();
        let mut texels = vec![crate::color::Rgba::TRANSPARENT; coords.len()];
        // A cached texture's tile errors wait for the end of the frame.
        scene.textures[t].sample_deferred(&coords, &mut texels);
        for (&k, c) in which.iter().zip(texels) {
            let f = &frags[k];
            let ch = pick(&scene.materials[f.material as usize]).expect("batched above");
            out[k] = c.to_vec4() * ch.factor;
        }
    }
    out
}

/// A non-raster source at one fragment (before the factor), kept out of
/// line: the solid and procedural evaluators are large.
#[inline(never)]
fn point(scene: &Scene, to_object: &[Mat4], ch: &Channel, f: &Fragment) -> Vec4 {
    let uv = || ch.transform.apply(TexCoord::new(f.uv, f.dx, f.dy));
    match ch.source {
        Source::Constant(c) => c,
        Source::Texture(t) => {
            let mut c = [crate::color::Rgba::TRANSPARENT];
            scene.textures[t].sample_deferred(&[uv()], &mut c);
            c[0].to_vec4()
        }
        Source::Solid(solid) => {
            solid.eval_rgba(to_object[f.object as usize].transform_point3(f.position))
        }
        Source::TextureBombing(b) => b.eval(&scene.textures[b.texture], &uv()),
        Source::Volume(v) => {
            let o = &to_object[f.object as usize];
            let tex = &scene.volumes[v.volume];
            let p = v.local(o.transform_point3(f.position));
            match v.filter {
                VolumeFilter::Nearest => tex.nearest(p).to_vec4(),
                VolumeFilter::Trilinear => tex.trilinear(p).to_vec4(),
                VolumeFilter::Mipmapped => {
                    // The footprint's longer axis in level-0 texels.
                    let [w, h, d] = tex.levels()[0].size();
                    let texels = Vec3::new(w as f32, h as f32, d as f32);
                    let step =
                        |dp: Vec3| (v.local(o.transform_point3(f.position + dp)) - p) * texels;
                    let len = step(f.dpdx).length().max(step(f.dpdy).length());
                    tex.sample_lod(p, len.max(1e-30).log2()).to_vec4()
                }
            }
        }
        Source::Procedural(p) => {
            let o = &to_object[f.object as usize];
            match p.space {
                Space::Object => p.eval(
                    o.transform_point3(f.position),
                    o.transform_vector3(f.dpdx),
                    o.transform_vector3(f.dpdy),
                ),
                Space::World => p.eval(f.position, f.dpdx, f.dpdy),
                Space::Uv => {
                    let c = uv();
                    p.eval(c.uv.extend(0.0), c.dx.extend(0.0), c.dy.extend(0.0))
                }
            }
        }
    }
}

/// The scalar of `pick(material)` at each fragment, `default` where the
/// material has no such channel.
pub(super) fn eval_scalar<'m>(
    scene: &'m Scene,
    to_object: &[Mat4],
    frags: &[Fragment],
    default: f32,
    pick: impl Fn(&'m Material) -> Option<&'m Channel> + Copy,
) -> Vec<f32> {
    let table = per_material(scene, pick);
    let scalars: Vec<f32> = scene
        .materials
        .iter()
        .zip(&table)
        .map(|(m, t)| match t {
            PerMaterial::Constant(v) => pick(m).map_or(default, |c| c.scalar_of_scaled(*v)),
            _ => default,
        })
        .collect();
    let varying = frags
        .iter()
        .any(|f| matches!(table[f.material as usize], PerMaterial::Varying));
    if !varying {
        return frags.iter().map(|f| scalars[f.material as usize]).collect();
    }
    let raw = eval(scene, to_object, frags, Vec4::ZERO, pick);
    frags
        .iter()
        .zip(raw)
        .map(|(f, v)| match table[f.material as usize] {
            PerMaterial::Varying => scalar(pick(&scene.materials[f.material as usize]), v),
            _ => scalars[f.material as usize],
        })
        .collect()
}

/// The scalar a channel reads from its (scaled) value.
#[inline(never)]
fn scalar(c: Option<&Channel>, v: Vec4) -> f32 {
    c.map_or(0.0, |c| c.scalar_of_scaled(v))
}
