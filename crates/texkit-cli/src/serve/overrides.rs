//! The scene a query asks for: the parsed scene (cached by what its
//! pyramids and maps depend on) with the query's settings applied.

use std::sync::Arc;

use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use texkit::envmap::EnvKind;
use texkit::glam::Vec3;
use texkit::material::Component;
use texkit::procedural::solid::Solid;
use texkit::surface::DetailKind;
use texkit::{FilterOptions, Interp, LodRule, MipFilter, MipMap, Scene, Texture2D};

use super::query::{bad, finite, RenderQuery};
use super::{AppState, MAX_SIDE, MAX_SPP};

/// The scene `q` asks for, with every setting applied.
pub(super) fn build(state: &AppState, q: &RenderQuery) -> Result<Scene, Response> {
    let base = parsed(state, q)?;
    let mut s = (*base).clone();
    output(&mut s, &base, q)?;
    let mut s = filters(s, q)?;
    materials(&mut s, q)?;
    light(&mut s, q)?;
    camera(&mut s, q)?;
    Ok(s)
}

/// A query's text value, trimmed; `None` when absent or empty.
fn text(v: &Option<String>) -> Option<String> {
    v.as_ref()
        .map(|x| x.trim().to_owned())
        .filter(|x| !x.is_empty())
}

/// The scene file `q` names, parsed, its maps baked and its pyramids and
/// maps rebuilt as `q` asks; cached by what those depend on.
fn parsed(state: &AppState, q: &RenderQuery) -> Result<Arc<Scene>, Response> {
    let Some((_, src)) = state.scenes.iter().find(|(n, _)| *n == q.scene) else {
        let names: Vec<&str> = state.scenes.iter().map(|(n, _)| n.as_str()).collect();
        return Err((
            StatusCode::NOT_FOUND,
            format!(
                "unknown scene '{}'; the scenes are: {}",
                q.scene,
                names.join(", ")
            ),
        )
            .into_response());
    };
    let mip: Option<MipFilter> = text(&q.mip_filter)
        .map(|m| m.parse().map_err(|e: texkit::Error| bad(e.to_string())))
        .transpose()?;
    let env: Option<EnvKind> = text(&q.envmap)
        .map(|m| m.parse().map_err(|e: texkit::Error| bad(e.to_string())))
        .transpose()?;
    let key = format!(
        "{}|{}|{}",
        q.scene,
        mip.map_or("", MipFilter::name),
        env.map_or("", EnvKind::name)
    );
    let cached = state
        .cache
        .lock()
        .map(|c| c.get(&key).cloned())
        .unwrap_or(None);
    Ok(match cached {
        Some(s) => s,
        None => {
            let failed = |e: texkit::Error| bad(state.redact(&e.to_string()));
            let parsed = if src.trusted {
                Scene::from_toml(&src.text, &src.dir)
            } else {
                Scene::from_toml_within(&src.text, &src.dir)
            };
            let mut s = parsed.map_err(failed)?;
            texkit::render::bake_environments(&mut s).map_err(failed)?;
            if let Some(m) = mip {
                for t in &mut s.textures {
                    let pyramid =
                        MipMap::from_image(t.mipmap().level(0), m, t.wrap()).map_err(failed)?;
                    *t = Texture2D::new(pyramid)
                        .with_wrap(t.wrap())
                        .with_border(t.border())
                        .with_filter(t.filter());
                }
            }
            if let Some(kind) = env {
                let size = if kind == EnvKind::Cube { 128 } else { 256 };
                for e in &mut s.environments {
                    *e = e.convert(kind, size).map_err(failed)?;
                }
            }
            let s = Arc::new(s);
            if let Ok(mut c) = state.cache.lock() {
                if c.len() > 64 {
                    c.clear();
                }
                c.insert(key, s.clone());
            }
            s
        }
    })
}

/// Output size, samples, interpolation and derivatives; the scene's aspect is kept when
/// one side is given.
fn output(s: &mut Scene, base: &Scene, q: &RenderQuery) -> Result<(), Response> {
    for (name, v) in [("width", q.width), ("height", q.height)] {
        if let Some(v) = v {
            if !(1..=MAX_SIDE).contains(&v) {
                return Err(bad(format!("{name} {v}; expected 1 to {MAX_SIDE}")));
            }
        }
    }
    if let Some(w) = q.width {
        s.output.width = w;
    }
    if let Some(h) = q.height {
        s.output.height = h;
    }
    // Keep the scene's aspect when one side is given.
    match (q.width, q.height) {
        (Some(w), None) => {
            s.output.height = ((u64::from(w) * u64::from(base.output.height))
                / u64::from(base.output.width))
            .clamp(1, u64::from(MAX_SIDE)) as u32;
        }
        (None, Some(h)) => {
            s.output.width = ((u64::from(h) * u64::from(base.output.width))
                / u64::from(base.output.height))
            .clamp(1, u64::from(MAX_SIDE)) as u32;
        }
        // A scene file's own size is held to the same bound.
        (None, None) if s.output.width.max(s.output.height) > MAX_SIDE => {
            return Err((
                StatusCode::PAYLOAD_TOO_LARGE,
                format!(
                    "the scene's output is {} x {}, larger than the server's {MAX_SIDE} a side; ask for width= or height=",
                    s.output.width, s.output.height
                ),
            )
                .into_response());
        }
        _ => {}
    }
    if let Some(n) = q.spp {
        if !(1..=MAX_SPP).contains(&n) {
            return Err(bad(format!("spp {n}; expected 1 to {MAX_SPP}")));
        }
        s.output.spp = n;
    }
    s.output.spp = s.output.spp.min(MAX_SPP);
    if let Some(i) = text(&q.interp) {
        s.output.interp = i.parse::<Interp>().map_err(|e| bad(e.to_string()))?;
    }
    if let Some(d) = text(&q.derivatives) {
        s.output.derivatives = d
            .parse::<texkit::Derivatives>()
            .map_err(|e| bad(e.to_string()))?;
    }
    Ok(())
}

/// The filter, LOD rule, anisotropy and surface detail of every material.
fn filters(mut s: Scene, q: &RenderQuery) -> Result<Scene, Response> {
    let mut filter: Option<FilterOptions> = match text(&q.filter) {
        Some(f) => Some(f.parse().map_err(|e: texkit::Error| bad(e.to_string()))?),
        None => None,
    };
    if let Some(l) = text(&q.lod) {
        let rule: LodRule = l.parse().map_err(|e: texkit::Error| bad(e.to_string()))?;
        filter = Some(filter.unwrap_or_default().with_lod(rule));
    }
    if let Some(a) = q.max_aniso {
        if !(1..=64).contains(&a) {
            return Err(bad(format!("max_aniso {a}; expected 1 to 64")));
        }
        filter = Some(filter.unwrap_or_default().with_max_aniso(a));
    }
    if let Some(f) = filter {
        s = texkit::compare::with_filter(&s, f);
    }
    if let Some(d) = text(&q.detail) {
        let kind: DetailKind = d.parse().map_err(|e: texkit::Error| bad(e.to_string()))?;
        s = texkit::compare::with_detail(&s, kind).map_err(|e| bad(e.to_string()))?;
    }
    Ok(s)
}

/// Detail steps and scale, solid-texture parameters and material channels.
fn materials(s: &mut Scene, q: &RenderQuery) -> Result<(), Response> {
    let height_scale = finite("height_scale", q.height_scale, 0.0, 0.5)?;
    for m in &mut s.materials {
        if let Some(k) = height_scale {
            m.detail.height_scale = k;
        }
        for (name, v, slot) in [
            ("linear", q.linear, &mut m.detail.linear_steps),
            ("binary", q.binary, &mut m.detail.binary_steps),
        ] {
            if let Some(v) = v {
                if !(1..=64).contains(&v) {
                    return Err(bad(format!("{name} {v}; expected 1 to 64 steps")));
                }
                *slot = v;
            }
        }
    }
    // Solid-texture parameters, on every solid texture that has them.
    let ring_width = finite("ring_width", q.ring_width, 0.001, 10.0)?;
    let frequency = finite("frequency", q.frequency, 0.0, 100.0)?;
    let turbulence = finite("turbulence", q.turbulence, 0.0, 20.0)?;
    let density = finite("density", q.density, 0.0, 1.0)?;
    for m in &mut s.materials {
        if let texkit::material::Source::Solid(solid) = &mut m.base_color.source {
            match solid {
                Solid::Wood {
                    ring_width: w,
                    frequency: f,
                    ..
                } => {
                    *w = ring_width.unwrap_or(*w);
                    *f = frequency.unwrap_or(*f);
                }
                Solid::Marble {
                    frequency: f,
                    turbulence: t,
                    ..
                } => {
                    *f = frequency.unwrap_or(*f);
                    *t = turbulence.unwrap_or(*t);
                }
                Solid::Bombing(b) => b.density = density.unwrap_or(b.density),
                // A solid added later has no playground controls yet.
                _ => {}
            }
        }
    }
    // Material channels: opacity, gloss and reflectivity scale each
    // material's channel (a texture stays a texture); the cutoff replaces.
    let opacity = finite("opacity", q.opacity, 0.0, 1.0)?;
    let gloss = finite("gloss", q.gloss, 0.0, 1.0)?;
    let reflectivity = finite("reflectivity", q.reflectivity, 0.0, 1.0)?;
    let cutoff = finite("alpha_cutoff", q.alpha_cutoff, 0.0, 1.0)?;
    for m in &mut s.materials {
        if let Some(k) = opacity.filter(|_| m.is_layered()) {
            let mut c = m
                .opacity
                .unwrap_or(m.base_color.with_component(Component::A));
            c.factor *= k;
            m.opacity = Some(c);
        }
        if let Some(k) = gloss {
            m.gloss.factor *= k;
        }
        if let (Some(k), Some(r)) = (reflectivity, m.reflect.as_mut()) {
            r.reflectivity.factor *= k;
        }
        m.alpha_cutoff = cutoff.unwrap_or(m.alpha_cutoff);
    }
    Ok(())
}

/// The scene's directional lights, turned to the query's azimuth and
/// elevation.
fn light(s: &mut Scene, q: &RenderQuery) -> Result<(), Response> {
    let az = finite("light_azimuth", q.light_azimuth, -360.0, 360.0)?;
    let el = finite("light_elevation", q.light_elevation, -90.0, 90.0)?;
    if az.is_some() || el.is_some() {
        for l in &mut s.lights {
            if let texkit::Light::Directional { direction, .. } = l {
                let (a, e) = (
                    az.unwrap_or(45.0).to_radians(),
                    el.unwrap_or(45.0).to_radians(),
                );
                *direction = -Vec3::new(e.cos() * a.sin(), e.sin(), e.cos() * a.cos());
            }
        }
    }
    Ok(())
}

/// The camera: orbit the look-at point, zoom, pan.
fn camera(s: &mut Scene, q: &RenderQuery) -> Result<(), Response> {
    let yaw = finite("yaw", q.yaw, -3600.0, 3600.0)?
        .unwrap_or(0.0)
        .to_radians();
    let pitch = finite("pitch", q.pitch, -89.0, 89.0)?
        .unwrap_or(0.0)
        .to_radians();
    let zoom = finite("zoom", q.zoom, 0.05, 20.0)?.unwrap_or(1.0);
    let (px, py) = (
        finite("pan_x", q.pan_x, -10.0, 10.0)?.unwrap_or(0.0),
        finite("pan_y", q.pan_y, -10.0, 10.0)?.unwrap_or(0.0),
    );
    let c = &mut s.camera;
    let offset = c.position - c.look_at;
    let up = c.up.normalize_or_zero();
    let r = texkit::glam::Quat::from_axis_angle(up, yaw);
    let side = offset.cross(up).normalize_or_zero();
    let turned = r * offset;
    let side = r * side;
    let tilted = texkit::glam::Quat::from_axis_angle(side, pitch) * turned;
    // Keep away from the up axis, where the camera would be undefined.
    let tilted = if tilted.normalize_or_zero().dot(up).abs() > 0.995 {
        turned
    } else {
        tilted
    };
    let dist = tilted.length();
    let right = (-tilted).cross(up).normalize_or_zero();
    let cam_up = right.cross(-tilted).normalize_or_zero();
    let shift = (right * px + cam_up * py) * dist;
    c.look_at += shift;
    c.position = c.look_at + tilted * zoom;
    Ok(())
}

/// The scene's own value of each setting the playground can override, as
/// a JSON object for the controls' placeholders: the filter, LOD rule,
/// anisotropy and mip build of the first material's texture, the first
/// wood, marble and bombing parameters, the first surface-detail
/// material's settings, the first directional light's azimuth and
/// elevation (degrees, as the sliders take them); `null` where the scene
/// has no such thing.
pub(super) fn scene_values(state: &AppState, q: &RenderQuery) -> Result<String, Response> {
    let s = parsed(state, q)?;
    let mut v: Vec<(&str, Option<String>)> = Vec::new();
    let num = |x: f32| {
        x.is_finite()
            .then(|| format!("{}", (x * 1e4).round() / 1e4))
    };
    let word = |x: &str| Some(format!("\"{x}\""));
    v.push(("interp", word(s.output.interp.name())));
    v.push(("derivatives", word(s.output.derivatives.name())));
    v.push(("spp", Some(s.output.spp.to_string())));
    let texture = s
        .materials
        .iter()
        .find_map(|m| match m.base_color.source {
            texkit::material::Source::Texture(i) => s.textures.get(i),
            _ => None,
        })
        .or(s.textures.first());
    let f = texture.map(Texture2D::filter);
    v.push(("filter", f.and_then(|f| word(f.filter.name()))));
    v.push(("lod", f.and_then(|f| word(f.lod.name()))));
    v.push(("max_aniso", f.map(|f| f.max_aniso.to_string())));
    v.push((
        "mip_filter",
        texture.and_then(|t| word(t.mipmap().filter().name())),
    ));
    v.push((
        "envmap",
        s.environments.first().and_then(|e| word(e.kind().name())),
    ));
    let solids = || {
        s.materials
            .iter()
            .filter_map(|m| match &m.base_color.source {
                texkit::material::Source::Solid(x) => Some(x),
                _ => None,
            })
    };
    let (mut ring, mut freq, mut turb, mut dens) = (None, None, None, None);
    for solid in solids() {
        match solid {
            Solid::Wood {
                ring_width,
                frequency,
                ..
            } => {
                ring = ring.or(num(*ring_width));
                freq = freq.or(num(*frequency));
            }
            Solid::Marble {
                frequency,
                turbulence,
                ..
            } => {
                freq = freq.or(num(*frequency));
                turb = turb.or(num(*turbulence));
            }
            Solid::Bombing(b) => dens = dens.or(num(b.density)),
            _ => {}
        }
    }
    v.extend([
        ("ring_width", ring),
        ("frequency", freq),
        ("turbulence", turb),
        ("density", dens),
    ]);
    let layered = s.materials.iter().find(|m| m.is_layered());
    v.push(("alpha_cutoff", layered.and_then(|m| num(m.alpha_cutoff))));
    let detail = s
        .materials
        .iter()
        .map(|m| &m.detail)
        .find(|d| d.kind != DetailKind::None);
    v.push(("detail", detail.and_then(|d| word(d.kind.name()))));
    v.push(("height_scale", detail.and_then(|d| num(d.height_scale))));
    v.push(("linear", detail.map(|d| d.linear_steps.to_string())));
    v.push(("binary", detail.map(|d| d.binary_steps.to_string())));
    // The sliders' angles of the light's direction (see `light`).
    let to_light = s.lights.iter().find_map(|l| match l {
        texkit::Light::Directional { direction, .. } => Some(-direction.normalize_or_zero()),
        _ => None,
    });
    v.push((
        "light_azimuth",
        to_light.and_then(|d| num(d.x.atan2(d.z).to_degrees())),
    ));
    v.push((
        "light_elevation",
        to_light.and_then(|d| num(d.y.clamp(-1.0, 1.0).asin().to_degrees())),
    ));
    let body: Vec<String> = v
        .into_iter()
        .map(|(k, x)| format!("\"{k}\": {}", x.unwrap_or_else(|| "null".into())))
        .collect();
    Ok(format!("{{{}}}", body.join(", ")))
}
