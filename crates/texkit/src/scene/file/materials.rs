//! `[[materials]]`: lighting, channels, reflections, alpha, surface
//! detail; and glTF materials as texkit materials.

use glam::{Vec3, Vec4};

use super::channels::{channel_sets, Sources};
use super::schema::*;
use super::{find, finite, v3};
use crate::error::{Error, Result};
use crate::material::{AlphaMode, Channel, Component, Lighting, Material, Source};
use crate::scene::Scene;
use crate::texture::UvTransform;

/// A mask material whose opacity is read from a raster texture gets its
/// own copy of the texture whose pyramid keeps the cutout's coverage
/// (Castano 2010), unless `alpha_coverage = false`.
pub(super) fn preserve_coverage(scene: &mut Scene, m: &mut Material) -> Result<()> {
    if m.alpha_mode != AlphaMode::Mask || !m.alpha_coverage {
        return Ok(());
    }
    let channel = match &mut m.opacity {
        Some(c) => c,
        None => {
            let mut c = m.base_color;
            c.component = Component::A;
            m.opacity = Some(c);
            m.opacity.as_mut().expect("just set")
        }
    };
    let Source::Texture(t) = channel.source else {
        return Ok(());
    };
    let component = match channel.component {
        Component::R => 0,
        Component::G => 1,
        Component::B => 2,
        Component::A => 3,
        Component::Luminance => return Ok(()),
    };
    // The test is on value x factor; the pyramid stores value.
    let f = channel.factor.to_array()[component];
    if f <= 0.0 || channel.invert {
        return Ok(());
    }
    let tex = scene.textures[t].with_alpha_coverage(component, m.alpha_cutoff / f)?;
    channel.source = Source::Texture(scene.add_texture(tex));
    Ok(())
}

/// A material's surface detail; builds its horizon map when it needs one.
pub(super) fn detail(
    scene: &mut Scene,
    m: &FileMaterial,
    height: Option<Channel>,
    normal_map: Option<Channel>,
    user: &str,
) -> Result<crate::surface::Detail> {
    use crate::surface::{Detail, DetailKind, HorizonMap};
    let mut d = Detail::default();
    let index = |c: &Channel| c.source.texture().expect("detail_map gives rasters");
    d.height = height.as_ref().map(index);
    d.normal_map = normal_map.as_ref().map(index);
    let transforms: Vec<UvTransform> = [height, normal_map]
        .iter()
        .flatten()
        .map(|c| c.transform)
        .collect();
    if let [a, b] = transforms[..] {
        if a != b {
            return Err(Error::scene(
                format!("{user}: the height and normal_map are read through one uv transform; give both the same scale, offset and rotate"),
            ));
        }
    }
    d.transform = transforms.first().copied().unwrap_or_default();
    d.kind = match &m.detail {
        Some(k) => k.parse()?,
        None if d.normal_map.is_some() => DetailKind::Normal,
        None if d.height.is_some() => DetailKind::Bump,
        None => DetailKind::None,
    };
    if let Some(k) = m.height_scale {
        d.height_scale = k;
    }
    if let Some(k) = m.normal_scale {
        d.normal_scale = k;
    }
    if let Some(s) = &m.steps {
        d.linear_steps = s.linear.unwrap_or(d.linear_steps);
        d.binary_steps = s.binary.unwrap_or(d.binary_steps);
    }
    d.self_shadow = m.self_shadow.unwrap_or(d.self_shadow);
    d.offset_limiting = m.offset_limiting.unwrap_or(d.offset_limiting);
    let context = |e: Error| e.in_scene(user);
    if d.kind == DetailKind::Horizon {
        if let Some(h) = d.height {
            let map = HorizonMap::build(&scene.textures[h], d.height_scale).map_err(context)?;
            scene.horizon_maps.push(map);
            d.horizon = Some(scene.horizon_maps.len() - 1);
        }
    }
    crate::surface::check(&d, scene.textures.len(), scene.horizon_maps.len()).map_err(context)?;
    Ok(d)
}

/// A glTF metallic-roughness material as texkit channels: base colour
/// (texture x factor), gloss = 1 - roughness (the texture's G x factor),
/// emission (texture x factor), the normal texture, alpha mode and cutoff
/// (mask textures keep their coverage down the pyramid). Metalness has no
/// channel: texkit's lighting models have no metal response.
pub(super) fn gltf_material(
    scene: &mut Scene,
    gm: &crate::geometry::gltf::GltfMaterial,
    lighting: Lighting,
    first_texture: usize,
    first_data: usize,
) -> Result<usize> {
    use crate::geometry::gltf::GltfAlphaMode;
    let mut base_color = match gm.texture {
        Some(t) => Channel::texture(first_texture + t),
        None => Channel::constant(Vec4::ONE),
    };
    base_color.factor = gm.factor;
    let mut gloss = match gm.metallic_roughness {
        Some(t) => Channel::texture(first_data + t).with_component(Component::G),
        None => Channel::scalar(1.0),
    };
    gloss.factor = Vec4::splat(gm.roughness);
    gloss.invert = true;
    let mut emission = match gm.emissive_texture {
        Some(t) => Channel::texture(first_texture + t),
        None => Channel::constant(Vec4::ONE),
    };
    emission.factor = gm.emissive.extend(1.0);
    if gm.emissive == Vec3::ZERO {
        emission = Channel::scalar(0.0);
    }
    let mut detail = crate::surface::Detail::default();
    if let Some((t, scale)) = gm.normal {
        detail.kind = crate::surface::DetailKind::Normal;
        detail.normal_map = Some(first_data + t);
        detail.normal_scale = scale;
    }
    let mut m = Material {
        base_color,
        gloss,
        emission,
        alpha_mode: match gm.alpha_mode {
            GltfAlphaMode::Opaque => AlphaMode::Opaque,
            GltfAlphaMode::Mask => AlphaMode::Mask,
            GltfAlphaMode::Blend => AlphaMode::Blend,
        },
        alpha_cutoff: gm.alpha_cutoff.clamp(0.0, 1.0),
        detail,
        ..Material::constant(Vec3::ONE).with_lighting(lighting)
    };
    preserve_coverage(scene, &mut m)?;
    Ok(scene.add_material(m))
}

/// What a material may name: the scene file's textures (with what each
/// gives a channel) and environments.
pub(super) struct Names<'a> {
    pub(super) textures: &'a [(&'a str, usize)],
    pub(super) texture_colors: &'a [Source],
    pub(super) environments: &'a [(&'a str, usize)],
}

/// Material `m` of the scene file.
pub(super) fn material(scene: &mut Scene, m: &FileMaterial, names: &Names) -> Result<Material> {
    let user = format!("material '{}'", m.name);
    let mut sources = Sources {
        scene,
        textures: names.textures,
        named: names.texture_colors,
        user: &user,
    };
    let mut mat = Material::constant(Vec3::ONE);
    if let Some(v) = &m.base_color {
        mat.base_color = sources.channel("base_color", v)?;
    }
    if let Some(v) = &m.opacity {
        let mut c = sources.channel("opacity", v)?;
        if c.source.texture().is_some() && !channel_sets(v, "component") {
            c.component = Component::A;
        }
        mat.opacity = Some(c);
        mat.alpha_mode = AlphaMode::Blend;
    }
    if let Some(v) = &m.emission {
        mat.emission = sources.channel("emission", v)?;
    }
    match (&m.gloss, m.shininess) {
        (Some(_), Some(_)) => {
            return Err(Error::scene(format!(
            "{user} sets gloss and shininess; give one (gloss 0 to 1, or a Blinn-Phong exponent)"
        )))
        }
        (Some(v), None) => mat.gloss = sources.channel("gloss", v)?,
        (None, Some(s)) => {
            if !(s.is_finite() && s >= 0.0) {
                return Err(Error::scene(format!(
                    "{user} shininess {s}; expected a number >= 0"
                )));
            }
            mat.gloss = Channel::scalar(crate::material::gloss_of_shininess(s));
        }
        // A reflective material without a gloss is a perfect mirror.
        (None, None) if m.reflect.is_some() => mat.gloss = Channel::scalar(1.0),
        (None, None) => {}
    }
    if let Some(r) = &m.reflect {
        let reflectivity = match &r.reflectivity {
            Some(v) => sources.channel("reflectivity", v)?,
            None => Channel::scalar(1.0),
        };
        if let Some(k) = reflectivity.constant_scalar() {
            if !(0.0..=1.0).contains(&k) {
                return Err(Error::scene(format!(
                    "{user} reflectivity {k}; expected 0 to 1"
                )));
            }
        }
        mat.reflect = Some(crate::material::Reflect {
            environment: find(names.environments, "environment", &r.envmap, &user)?,
            reflectivity,
        });
    }
    mat.lighting = m
        .lighting
        .as_deref()
        .map(str::parse)
        .transpose()?
        .unwrap_or(Lighting::Unlit);
    if let Some(s) = m.specular {
        finite("specular", &s)?;
        mat.specular = v3(s);
    }
    if let Some(a) = &m.alpha_mode {
        mat.alpha_mode = a.parse()?;
    }
    if let Some(c) = m.alpha_cutoff {
        if !(0.0..=1.0).contains(&c) {
            return Err(Error::scene(format!(
                "{user} alpha_cutoff {c}; expected 0 to 1"
            )));
        }
        mat.alpha_cutoff = c;
    }
    mat.alpha_coverage = m.alpha_coverage.unwrap_or(mat.alpha_coverage);
    if let Some(name) = &m.diffuse_env {
        mat.diffuse_env = Some(find(names.environments, "environment", name, &user)?);
    }
    let maps = [("height", &m.height), ("normal_map", &m.normal_map)]
        .map(|(key, v)| v.as_ref().map(|v| sources.detail_map(key, v)).transpose());
    let [height, normal_map] = maps;
    let (height, normal_map) = (height?, normal_map?);
    preserve_coverage(scene, &mut mat)?;
    mat.detail = detail(scene, m, height, normal_map, &user)?;
    Ok(mat)
}
