//! `texkit serve`: the playground. An HTTP server (axum on tokio) whose
//! single page (HTML, JS and CSS embedded in the binary) asks for renders
//! by query string; the texkit engine renders them on the server.
//!
//! API (all GET):
//! - `/`, `/app.js`, `/style.css`: the page;
//! - `/api/scenes`: JSON, the scene names;
//! - `/api/render?scene=...&...`: a PNG, with the render time in the
//!   `X-Render-Ms` header; `/api/error?...` the same render's RMSE
//!   against a supersampled reference, as JSON.
//!
//! Misuse: unknown query keys and bad values are 400s that name the
//! problem and the valid choices; sizes and sample counts are bounded; at
//! most `RENDERS` renders run at once, and a request whose client (`client`,
//! `seq`) has asked for a newer image by the time it would start is
//! dropped with 409; scene names are looked up in a fixed table (built-in
//! scenes and the `.toml` files directly in `--scenes`), never joined onto
//! a path; a render runs on a blocking thread, and a panic there is a 500,
//! not a dead server.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use axum::extract::rejection::QueryRejection;
use axum::extract::{Query, State};
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use serde::Deserialize;
use texkit::envmap::EnvKind;
use texkit::glam::Vec3;
use texkit::procedural::solid::Solid;
use texkit::scene::Component;
use texkit::surface::DetailKind;
use texkit::{ColorSpace, FilterOptions, Interp, LodRule, MipFilter, MipMap, Scene, Texture2D};
use tokio::sync::Semaphore;

/// Renders at once.
const RENDERS: usize = 2;
/// Largest image side.
const MAX_SIDE: u32 = 1024;
/// Largest spp.
const MAX_SPP: u32 = 4;

const INDEX: &str = include_str!("index.html");
const APP: &str = include_str!("app.js");
const STYLE: &str = include_str!("style.css");

/// The built-in scenes: the gallery's that make good playgrounds.
const BUILT_IN: &[(&str, &str)] = &[
    (
        "plane_to_horizon",
        include_str!("../../../../scenes/w1.toml"),
    ),
    (
        "sphere_pole",
        include_str!("../../../../scenes/fig19_sphere_pole.toml"),
    ),
    (
        "affine_vs_perspective",
        include_str!("../../../../scenes/fig18_affine_perspective.toml"),
    ),
    (
        "mirror_room",
        include_str!("../../../../scenes/fig09_reflection.toml"),
    ),
    (
        "relief_wall",
        include_str!("../../../../scenes/fig15_relief_wall.toml"),
    ),
    (
        "bump_sphere",
        include_str!("../../../../scenes/fig12_bump_sphere.toml"),
    ),
    (
        "marble",
        include_str!("../../../../scenes/fig07_marble.toml"),
    ),
    (
        "wood_pyramid",
        include_str!("../../../../scenes/fig07_pyramid.toml"),
    ),
    (
        "bombing",
        include_str!("../../../../scenes/fig08_bombing.toml"),
    ),
    (
        "material_channels",
        include_str!("../../../../scenes/material_channels.toml"),
    ),
    (
        "transparency",
        include_str!("../../../../scenes/transparency.toml"),
    ),
    (
        "alpha_coverage",
        include_str!("../../../../scenes/alpha_coverage.toml"),
    ),
];

/// A scene the server can render: its text and the folder its paths are
/// relative to.
struct SceneSource {
    text: String,
    dir: PathBuf,
}

struct AppState {
    scenes: Vec<(String, SceneSource)>,
    renders: Semaphore,
    /// The newest `seq` each client has asked for.
    latest: Mutex<HashMap<String, u64>>,
    /// Parsed scenes by name (textures and generated maps are built once).
    cache: Mutex<HashMap<String, Arc<Scene>>>,
}

/// The server's scenes: the built-in ones, then `dir`'s `.toml` files.
fn scenes(dir: Option<&Path>) -> anyhow::Result<Vec<(String, SceneSource)>> {
    // The built-in scenes use built-in textures only, except W1's texture.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let mut out: Vec<(String, SceneSource)> = BUILT_IN
        .iter()
        .map(|(n, t)| {
            (
                (*n).to_owned(),
                SceneSource {
                    text: (*t).to_owned(),
                    dir: root.clone(),
                },
            )
        })
        .collect();
    if let Some(dir) = dir {
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(|e| anyhow::anyhow!("--scenes {}: {e}", dir.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "toml") && p.is_file())
            .collect();
        files.sort();
        for f in files {
            let name = f
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or_default()
                .to_owned();
            let text = std::fs::read_to_string(&f)?;
            out.retain(|(n, _)| *n != name);
            out.push((
                name,
                SceneSource {
                    text,
                    dir: dir.to_path_buf(),
                },
            ));
        }
    }
    Ok(out)
}

/// Runs the server until interrupted; prints the address it listens on.
pub fn serve(port: u16, host: &str, dir: Option<&Path>) -> anyhow::Result<()> {
    let state = Arc::new(AppState {
        scenes: scenes(dir)?,
        renders: Semaphore::new(RENDERS),
        latest: Mutex::new(HashMap::new()),
        cache: Mutex::new(HashMap::new()),
    });
    let app = router(state);
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    rt.block_on(async move {
        let listener = tokio::net::TcpListener::bind((host, port)).await?;
        let addr = listener.local_addr()?;
        println!("texkit serve: listening on http://{addr}/");
        use std::io::Write as _;
        std::io::stdout().flush()?;
        axum::serve(listener, app)
            .with_graceful_shutdown(async {
                let _ = tokio::signal::ctrl_c().await;
            })
            .await?;
        Ok(())
    })
}

fn router(state: Arc<AppState>) -> Router {
    let asset = |body: &'static str, kind: &'static str| {
        move || async move { ([(header::CONTENT_TYPE, kind)], body) }
    };
    Router::new()
        .route("/", get(asset(INDEX, "text/html; charset=utf-8")))
        .route("/app.js", get(asset(APP, "text/javascript; charset=utf-8")))
        .route("/style.css", get(asset(STYLE, "text/css; charset=utf-8")))
        .route("/api/scenes", get(list_scenes))
        .route("/api/render", get(render_png))
        .route("/api/error", get(render_error))
        .with_state(state)
}

async fn list_scenes(State(s): State<Arc<AppState>>) -> Response {
    let names: Vec<String> = s.scenes.iter().map(|(n, _)| format!("\"{n}\"")).collect();
    (
        [(header::CONTENT_TYPE, "application/json")],
        format!("[{}]", names.join(", ")),
    )
        .into_response()
}

/// The query of a render; every key optional but `scene`.
#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
struct RenderQuery {
    scene: String,
    width: Option<u32>,
    height: Option<u32>,
    spp: Option<u32>,
    interp: Option<String>,
    filter: Option<String>,
    lod: Option<String>,
    max_aniso: Option<u16>,
    detail: Option<String>,
    height_scale: Option<f32>,
    linear: Option<u32>,
    binary: Option<u32>,
    light_azimuth: Option<f32>,
    light_elevation: Option<f32>,
    yaw: Option<f32>,
    pitch: Option<f32>,
    zoom: Option<f32>,
    pan_x: Option<f32>,
    pan_y: Option<f32>,
    mip_filter: Option<String>,
    envmap: Option<String>,
    ring_width: Option<f32>,
    frequency: Option<f32>,
    turbulence: Option<f32>,
    density: Option<f32>,
    opacity: Option<f32>,
    gloss: Option<f32>,
    reflectivity: Option<f32>,
    alpha_cutoff: Option<f32>,
    client: Option<String>,
    seq: Option<u64>,
}

fn bad(message: impl Into<String>) -> Response {
    let message = texkit::error::one_line(&message.into());
    (StatusCode::BAD_REQUEST, message).into_response()
}

fn finite(name: &str, v: Option<f32>, lo: f32, hi: f32) -> Result<Option<f32>, Response> {
    match v {
        Some(x) if !(x.is_finite() && (lo..=hi).contains(&x)) => Err(bad(format!(
            "{name} {x}; expected a number from {lo} to {hi}"
        ))),
        other => Ok(other),
    }
}

/// The scene `q` asks for, with every setting applied.
fn build(state: &AppState, q: &RenderQuery) -> Result<Scene, Response> {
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
    let nonempty = |v: &Option<String>| {
        v.as_ref()
            .map(|x| x.trim().to_owned())
            .filter(|x| !x.is_empty())
    };
    let mip: Option<MipFilter> = nonempty(&q.mip_filter)
        .map(|m| m.parse().map_err(|e: texkit::Error| bad(e.to_string())))
        .transpose()?;
    let env: Option<EnvKind> = nonempty(&q.envmap)
        .map(|m| m.parse().map_err(|e: texkit::Error| bad(e.to_string())))
        .transpose()?;
    // Parsed scenes (with their pyramids and maps rebuilt as asked) are
    // cached by what they depend on.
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
    let base = match cached {
        Some(s) => s,
        None => {
            let failed = |e: texkit::Error| bad(e.to_string());
            let mut s = Scene::from_toml(&src.text, &src.dir).map_err(failed)?;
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
    };
    let mut s = (*base).clone();
    let parse = |v: &Option<String>| -> Result<Option<String>, Response> {
        Ok(v.as_ref()
            .map(|x| x.trim().to_owned())
            .filter(|x| !x.is_empty()))
    };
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
        _ => {}
    }
    if let Some(n) = q.spp {
        if !(1..=MAX_SPP).contains(&n) {
            return Err(bad(format!("spp {n}; expected 1 to {MAX_SPP}")));
        }
        s.output.spp = n;
    }
    s.output.spp = s.output.spp.min(MAX_SPP);
    if let Some(i) = parse(&q.interp)? {
        s.output.interp = i.parse::<Interp>().map_err(|e| bad(e.to_string()))?;
    }
    let mut filter: Option<FilterOptions> = match parse(&q.filter)? {
        Some(f) => Some(f.parse().map_err(|e: texkit::Error| bad(e.to_string()))?),
        None => None,
    };
    if let Some(l) = parse(&q.lod)? {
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
    if let Some(d) = parse(&q.detail)? {
        let kind: DetailKind = d.parse().map_err(|e: texkit::Error| bad(e.to_string()))?;
        s = texkit::compare::with_detail(&s, kind).map_err(|e| bad(e.to_string()))?;
    }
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
        if let texkit::scene::Source::Solid(solid) = &mut m.base_color.source {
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
    // The light: the scene's first directional light, turned.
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
    // The camera: orbit the look-at point, zoom, pan.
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
    Ok(s)
}

/// [`build`] on a blocking thread: parsing a scene may make textures and
/// environment maps.
async fn scene_for(state: &Arc<AppState>, q: &RenderQuery) -> Result<Scene, Response> {
    let (state, q) = (state.clone(), q.clone());
    tokio::task::spawn_blocking(move || build(&state, &q))
        .await
        .unwrap_or_else(|_| {
            Err((
                StatusCode::INTERNAL_SERVER_ERROR,
                "building the scene failed",
            )
                .into_response())
        })
}

/// Waits for a render slot; `None` when the client has moved on.
async fn slot<'a>(
    state: &'a AppState,
    q: &RenderQuery,
) -> Result<tokio::sync::SemaphorePermit<'a>, Response> {
    if let (Some(c), Some(n)) = (&q.client, q.seq) {
        if c.len() > 64 {
            return Err(bad("client: at most 64 characters"));
        }
        if let Ok(mut l) = state.latest.lock() {
            if l.len() > 10_000 {
                l.clear();
            }
            let e = l.entry(c.clone()).or_insert(n);
            *e = (*e).max(n);
        }
    }
    let permit = state
        .renders
        .acquire()
        .await
        .map_err(|_| (StatusCode::SERVICE_UNAVAILABLE, "shutting down").into_response())?;
    if let (Some(c), Some(n)) = (&q.client, q.seq) {
        let newest = state.latest.lock().ok().and_then(|l| l.get(c).copied());
        if newest.is_some_and(|m| m > n) {
            return Err((
                StatusCode::CONFLICT,
                "a newer request from this client replaced this one",
            )
                .into_response());
        }
    }
    Ok(permit)
}

async fn run<T: Send + 'static>(
    work: impl FnOnce() -> texkit::Result<T> + Send + 'static,
) -> Result<T, Response> {
    match tokio::task::spawn_blocking(work).await {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(bad(e.to_string())),
        Err(_) => Err((StatusCode::INTERNAL_SERVER_ERROR, "the render failed").into_response()),
    }
}

/// The scene a render request asks for and a render slot for it.
async fn prepare(
    state: &Arc<AppState>,
    q: Result<Query<RenderQuery>, QueryRejection>,
) -> Result<(Scene, tokio::sync::SemaphorePermit<'_>), Response> {
    let Query(q) = q.map_err(|e| bad(e.body_text()))?;
    let scene = scene_for(state, &q).await?;
    Ok((scene, slot(state, &q).await?))
}

async fn render_png(
    State(state): State<Arc<AppState>>,
    q: Result<Query<RenderQuery>, QueryRejection>,
) -> Response {
    let (scene, _permit) = match prepare(&state, q).await {
        Ok(p) => p,
        Err(r) => return r,
    };
    let start = std::time::Instant::now();
    match run(move || {
        texkit::render(&scene, texkit::Aov::Color, &|_, _| {})?.encode_png(ColorSpace::Srgb)
    })
    .await
    {
        Ok(png) => (
            [
                (header::CONTENT_TYPE, "image/png".to_owned()),
                (
                    header::HeaderName::from_static("x-render-ms"),
                    format!("{:.1}", start.elapsed().as_secs_f64() * 1e3),
                ),
                (header::CACHE_CONTROL, "no-store".to_owned()),
            ],
            png,
        )
            .into_response(),
        Err(r) => r,
    }
}

async fn render_error(
    State(state): State<Arc<AppState>>,
    q: Result<Query<RenderQuery>, QueryRejection>,
) -> Response {
    let (scene, _permit) = match prepare(&state, q).await {
        Ok(p) => p,
        Err(r) => return r,
    };
    let result = run(move || {
        let img = texkit::render(&scene, texkit::Aov::Color, &|_, _| {})?;
        let mut r = scene.clone();
        r.output.spp = 4;
        let reference = texkit::render_reference(&r, 16, &|_, _| {})?;
        Ok((
            texkit::metrics::rmse(&img, &reference)?,
            texkit::metrics::psnr(&img, &reference)?,
        ))
    })
    .await;
    match result {
        Ok((rmse, psnr)) => (
            [(header::CONTENT_TYPE, "application/json")],
            format!(
                "{{\"rmse\": {rmse}, \"psnr\": {}}}",
                if psnr.is_finite() {
                    psnr.to_string()
                } else {
                    "null".into()
                }
            ),
        )
            .into_response(),
        Err(r) => r,
    }
}
