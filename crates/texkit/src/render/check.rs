//! What a render needs of a scene, checked before any work: output size
//! and samples, indices into the scene's tables, channel sources, the
//! A-buffer's memory, and environment maps still to be made.

use super::frame::{MAX_SPP, TILE};
use super::setup::DrawTriangle;
use crate::color::Rgba;
use crate::error::{Error, Result};
use crate::image::Limits;
use crate::material::{Material, Source};
use crate::scene::{PendingEnvironment, Scene};
use crate::surface;

/// Checks what [`render`](super::render) needs of a scene: sizes, sample counts, indices.
pub fn check(scene: &Scene) -> Result<()> {
    let out = &scene.output;
    Limits::DEFAULT.check("output image", out.width.into(), out.height.into())?;
    if !(1..=MAX_SPP).contains(&out.spp) {
        return Err(Error::invalid(
            "spp",
            format!(
                "{}; expected 1 to {MAX_SPP} (N x N samples a pixel)",
                out.spp
            ),
        ));
    }
    // Sub-pixel positions must stay well inside the guard band (2^21).
    let internal = u64::from(out.width.max(out.height)) * u64::from(out.spp);
    if internal > 1 << 19 {
        return Err(Error::invalid(
            "output size",
            format!(
                "{} x {} at spp {} is {internal} sub-pixels on a side; at most {} (lower the size or spp)",
                out.width,
                out.height,
                out.spp,
                1 << 19
            ),
        ));
    }
    if !out.background.is_finite() {
        return Err(Error::invalid("background", "it must be finite"));
    }
    check_environments(scene)?;
    for (i, o) in scene.objects.iter().enumerate() {
        o.mesh.validate()?;
        if o.material >= scene.materials.len() {
            return Err(Error::invalid(
                "object",
                format!(
                    "object {i} uses material {} of {}",
                    o.material,
                    scene.materials.len()
                ),
            ));
        }
    }
    for m in &scene.materials {
        check_channels(m, scene.textures.len(), scene.volumes.len())?;
    }
    check_layers(scene)?;
    for m in &scene.materials {
        surface::check(&m.detail, scene.textures.len(), scene.horizon_maps.len())?;
        if let Some(k) = m.reflect.and_then(|r| r.reflectivity.constant_scalar()) {
            if !(0.0..=1.0).contains(&k) {
                return Err(Error::invalid(
                    "reflectivity",
                    format!("{k}; expected 0 to 1"),
                ));
            }
        }
    }
    // The frame, and each triangle set up for drawing (with its bins).
    let triangles: u64 = scene
        .objects
        .iter()
        .map(|o| o.mesh.triangles.len() as u64)
        .sum();
    let frame = u64::from(out.width) * u64::from(out.height);
    crate::limits::check_memory(
        format_args!(
            "a {} x {} render of {triangles} triangles",
            out.width, out.height
        ),
        crate::limits::bytes_of::<Rgba>(frame).saturating_add(
            triangles.saturating_mul(std::mem::size_of::<DrawTriangle>() as u64 + 16),
        ),
    )?;
    for t in &scene.textures {
        if t.filter().filter == crate::texture::Filter::Sat {
            t.mipmap().summed_area_table()?;
        }
    }
    Ok(())
}

/// Environment indices in range, and none still to be made.
fn check_environments(scene: &Scene) -> Result<()> {
    if let Some(p) = scene.pending_environments.iter().find_map(|p| match p {
        PendingEnvironment::Generate { name, .. } => Some(name),
        PendingEnvironment::Loaded(_) => None,
    }) {
        return Err(Error::scene(
            format!(
                "environment '{p}' is made from the scene and not made yet; call render::bake_environments (texkit.Scene and texkit render do) before rendering"
            ),
        ));
    }
    let envs = scene.environments.len();
    let uses = scene
        .materials
        .iter()
        .flat_map(Material::environments)
        .chain(scene.output.environment);
    for e in uses {
        if e >= envs {
            return Err(Error::invalid_environment(
                "environment",
                format!("environment {e} of {envs} is used by a material or the output"),
            ));
        }
    }
    Ok(())
}

/// Checks a material's channels: texture indices, finite numbers, cutoff.
pub(super) fn check_channels(m: &Material, textures: usize, volumes: usize) -> Result<()> {
    for (name, c) in m.channels() {
        if let Source::Volume(v) = c.source {
            let extent = v.max - v.min;
            if v.volume >= volumes || !extent.is_finite() || extent.min_element() <= 0.0 {
                return Err(Error::invalid(
                    "material",
                    format!(
                        "its {name} reads volume {} of {volumes} over [{}, {}]; expected an existing volume and a box with max > min on every axis",
                        v.volume, v.min, v.max
                    ),
                ));
            }
        }
        if let Some(t) = c.source.texture() {
            if t >= textures {
                return Err(Error::invalid(
                    "material",
                    format!("its {name} reads texture {t} of {textures}"),
                ));
            }
        }
        let t = &c.transform;
        let numbers = [t.scale.x, t.scale.y, t.offset.x, t.offset.y, t.rotation];
        let constant = match c.source {
            Source::Constant(v) => v.is_finite(),
            _ => true,
        };
        if !(constant && c.factor.is_finite() && numbers.iter().all(|v| v.is_finite())) {
            return Err(Error::invalid(
                "material",
                format!(
                    "its {name} holds a NaN or infinite number (value, factor or uv transform)"
                ),
            ));
        }
    }
    if !(0.0..=1.0).contains(&m.alpha_cutoff) {
        return Err(Error::invalid(
            "alpha_cutoff",
            format!("{}; expected 0 to 1", m.alpha_cutoff),
        ));
    }
    Ok(())
}

/// Largest A-buffer entries a tile holds (sub-pixels x layers): 64 MB.
pub(super) const MAX_LAYER_ENTRIES: u64 = 1 << 22;

/// Largest `transparency_layers`.
pub const MAX_TRANSPARENCY_LAYERS: u32 = 256;

/// Checks the A-buffer's bound against the tile size at this `spp`.
pub(super) fn check_layers(scene: &Scene) -> Result<()> {
    let out = &scene.output;
    let layers = out.transparency_layers;
    if !(1..=MAX_TRANSPARENCY_LAYERS).contains(&layers) {
        return Err(Error::invalid(
            "transparency_layers",
            format!("{layers}; expected 1 to {MAX_TRANSPARENCY_LAYERS}"),
        ));
    }
    let side = u64::from(TILE * out.spp);
    let entries = side * side * u64::from(layers);
    if scene.materials.iter().any(Material::is_layered) && entries > MAX_LAYER_ENTRIES {
        return Err(Error::invalid(
            "transparency_layers",
            format!(
                "{layers} layers at spp {} need {entries} A-buffer entries a {TILE} x {TILE} tile; \
                 at most {MAX_LAYER_ENTRIES} (lower transparency_layers or spp)",
                out.spp
            ),
        ));
    }
    Ok(())
}
