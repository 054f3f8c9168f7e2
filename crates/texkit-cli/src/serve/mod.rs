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
//!
//! Limits (issue 21): a scene file in `--scenes`, and every file a scene
//! names, must resolve inside that folder after symbolic links are
//! followed; errors name no absolute path. Headers must arrive within
//! [`HEADER_TIMEOUT`], which also closes idle keep-alive connections; a
//! connection lives at most [`CONNECTION_LIFETIME`]; beyond
//! [`MAX_CONNECTIONS`] open connections a new one gets a 503 and is closed.
//! Each request's estimated work ([`cost`]: pixels x samples x filter
//! cost, plus the reference of `/api/error`) must fit [`RENDER_BUDGET`],
//! else a 413 names the budget; a render that runs past
//! [`RENDER_TIME_LIMIT`] stops, frees its slot and is a 503.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use axum::extract::rejection::QueryRejection;
use axum::extract::{Query, State};
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use serde::Deserialize;
use texkit::envmap::EnvKind;
use texkit::glam::Vec3;
use texkit::material::Component;
use texkit::procedural::solid::Solid;
use texkit::surface::DetailKind;
use texkit::{ColorSpace, FilterOptions, Interp, LodRule, MipFilter, MipMap, Scene, Texture2D};
use tokio::sync::Semaphore;

/// Renders at once.
const RENDERS: usize = 2;
/// Largest image side.
const MAX_SIDE: u32 = 1024;
/// Largest spp.
const MAX_SPP: u32 = 4;
/// Time for a request's headers to arrive, and for an idle keep-alive
/// connection to send its next request.
const HEADER_TIMEOUT: Duration = Duration::from_secs(10);
/// The longest a connection stays open (a client that never reads its
/// response cannot hold it).
const CONNECTION_LIFETIME: Duration = Duration::from_secs(120);
/// Open connections at once; more get a 503.
const MAX_CONNECTIONS: usize = 256;
/// A request's work in filter-weighted samples ([`cost`]): 2^26, about a
/// 1024 x 1024 frame at 4 x 4 samples with trilinear lookups, or a few
/// seconds on two cores.
const RENDER_BUDGET: u64 = 1 << 26;
/// The longest a render may run before it is stopped.
const RENDER_TIME_LIMIT: Duration = Duration::from_secs(20);
/// The largest scene file read from `--scenes`.
const MAX_SCENE_BYTES: u64 = 1 << 20;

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
/// relative to. User scenes may read files inside that folder only.
struct SceneSource {
    text: String,
    dir: PathBuf,
    trusted: bool,
}

struct AppState {
    scenes: Vec<(String, SceneSource)>,
    renders: Semaphore,
    /// The newest `seq` each client has asked for.
    latest: Mutex<HashMap<String, u64>>,
    /// Parsed scenes by name (textures and generated maps are built once).
    cache: Mutex<HashMap<String, Arc<Scene>>>,
    /// Folders (as given and resolved) never shown in an error.
    hidden: Vec<String>,
}

impl AppState {
    /// `text` without the server's folders: errors name files as scenes
    /// write them.
    fn redact(&self, text: &str) -> String {
        let mut t = text.to_owned();
        for h in &self.hidden {
            t = t.replace(&format!("{h}/"), "").replace(h.as_str(), ".");
        }
        t
    }
}

/// The server's scenes: the built-in ones, then `dir`'s `.toml` files that
/// are regular files inside it (a symbolic link out of it is skipped with
/// a line on stderr).
fn scenes(dir: Option<&Path>) -> anyhow::Result<Vec<(String, SceneSource)>> {
    // The built-in scenes use built-in textures only, except W1's texture.
    let root = builtin_root();
    let mut out: Vec<(String, SceneSource)> = BUILT_IN
        .iter()
        .map(|(n, t)| {
            (
                (*n).to_owned(),
                SceneSource {
                    text: (*t).to_owned(),
                    dir: root.clone(),
                    trusted: true,
                },
            )
        })
        .collect();
    if let Some(dir) = dir {
        let real = dir
            .canonicalize()
            .map_err(|e| anyhow::anyhow!("--scenes {}: {e}", dir.display()))?;
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(|e| anyhow::anyhow!("--scenes {}: {e}", dir.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        files.sort();
        for f in files {
            let name = f
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or_default()
                .to_owned();
            let shown = texkit::error::printable(&name);
            let inside = texkit::limits::within(&real, &f, &format!("{name}.toml"))
                .and_then(|p| texkit::limits::check_input(&p).map(|n| (p, n)));
            let text = match inside {
                Ok((_, n)) if n > MAX_SCENE_BYTES => {
                    eprintln!(
                        "texkit serve: skipping {shown}.toml: larger than {MAX_SCENE_BYTES} bytes"
                    );
                    continue;
                }
                Ok((p, _)) => texkit::limits::read_input_text(&p),
                Err(e) => Err(e),
            };
            match text {
                Ok(text) => {
                    out.retain(|(n, _)| *n != name);
                    out.push((
                        name,
                        SceneSource {
                            text,
                            dir: real.clone(),
                            trusted: false,
                        },
                    ));
                }
                Err(e) => eprintln!(
                    "texkit serve: skipping {shown}.toml: {}",
                    texkit::error::one_line(&e.to_string())
                ),
            }
        }
    }
    Ok(out)
}

fn builtin_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

/// Runs the server until interrupted; prints the address it listens on.
pub fn serve(port: u16, host: &str, dir: Option<&Path>) -> anyhow::Result<()> {
    let mut hidden = vec![builtin_root().display().to_string()];
    if let Ok(r) = builtin_root().canonicalize() {
        hidden.push(r.display().to_string());
    }
    if let Some(d) = dir {
        hidden.push(d.display().to_string());
        if let Ok(r) = d.canonicalize() {
            hidden.push(r.display().to_string());
        }
    }
    // Longest first, so that a folder inside another is removed whole.
    hidden.sort_by_key(|h| std::cmp::Reverse(h.len()));
    hidden.retain(|h| !h.is_empty() && h != "/");
    let state = Arc::new(AppState {
        scenes: scenes(dir)?,
        renders: Semaphore::new(RENDERS),
        latest: Mutex::new(HashMap::new()),
        cache: Mutex::new(HashMap::new()),
        hidden,
    });
    let app = router(state);
    bound_allocator_heaps();
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        // Scene building and renders run on these: a few, so that a burst
        // of requests queues instead of spreading over hundreds of threads
        // (each with its own allocator arena, which RSS never gives back).
        .max_blocking_threads(2 * RENDERS)
        .enable_all()
        .build()?;
    rt.block_on(async move {
        let listener = tokio::net::TcpListener::bind((host, port)).await?;
        let addr = listener.local_addr()?;
        println!("texkit serve: listening on http://{addr}/");
        use std::io::Write as _;
        std::io::stdout().flush()?;
        let shutdown = tokio::signal::ctrl_c();
        tokio::pin!(shutdown);
        let open = Arc::new(Semaphore::new(MAX_CONNECTIONS));
        loop {
            let (stream, _) = tokio::select! {
                accepted = listener.accept() => match accepted {
                    Ok(a) => a,
                    // Out of descriptors or a reset before accept: go on.
                    Err(_) => {
                        tokio::time::sleep(Duration::from_millis(10)).await;
                        continue;
                    }
                },
                _ = &mut shutdown => return Ok(()),
            };
            let Ok(permit) = open.clone().try_acquire_owned() else {
                tokio::spawn(refuse(stream));
                continue;
            };
            let service = hyper_util::service::TowerToHyperService::new(app.clone());
            tokio::spawn(async move {
                let conn = hyper::server::conn::http1::Builder::new()
                    .timer(hyper_util::rt::TokioTimer::new())
                    .header_read_timeout(HEADER_TIMEOUT)
                    .serve_connection(hyper_util::rt::TokioIo::new(stream), service);
                // Errors here are the client's (a reset, a timeout): the
                // connection just ends.
                let _ = tokio::time::timeout(CONNECTION_LIFETIME, conn).await;
                drop(permit);
            });
        }
    })
}

/// A 503 for a connection over [`MAX_CONNECTIONS`], written without
/// reading the request, then closed.
async fn refuse(mut stream: tokio::net::TcpStream) {
    use tokio::io::AsyncWriteExt as _;
    let body = format!("too many connections (at most {MAX_CONNECTIONS}); try again");
    let reply = format!(
        "HTTP/1.1 503 Service Unavailable\r\ncontent-type: text/plain\r\ncontent-length: {}\r\nretry-after: 1\r\nconnection: close\r\n\r\n{body}",
        body.len()
    );
    let _ = tokio::time::timeout(Duration::from_secs(2), async {
        stream.write_all(reply.as_bytes()).await?;
        stream.shutdown().await?;
        // Read what the client sent before closing: closing with unread
        // bytes resets the connection, and the client would lose the 503.
        let mut sink = [0u8; 4096];
        while tokio::io::AsyncReadExt::read(&mut stream, &mut sink).await? > 0 {}
        std::io::Result::Ok(())
    })
    .await;
}

/// Parses a render query string and builds its scene exactly as
/// `/api/render` does, without rendering: the status the server would
/// answer with before a render starts (200 when it would render), and
/// its message. For the `query` fuzz target; the built-in scenes only.
#[doc(hidden)]
pub fn check_query(query: &str) -> (u16, String) {
    static STATE: std::sync::OnceLock<AppState> = std::sync::OnceLock::new();
    let state = STATE.get_or_init(|| AppState {
        scenes: scenes(None).unwrap_or_default(),
        renders: Semaphore::new(RENDERS),
        latest: Mutex::new(HashMap::new()),
        cache: Mutex::new(HashMap::new()),
        hidden: vec![builtin_root().display().to_string()],
    });
    let answer = |r: Response| (r.status().as_u16(), String::new());
    let Ok(uri) = format!("/api/render?{query}").parse::<axum::http::Uri>() else {
        return (400, "not a valid URI".into());
    };
    let q = match Query::<RenderQuery>::try_from_uri(&uri) {
        Ok(Query(q)) => q,
        Err(e) => return (400, e.body_text()),
    };
    match build(state, &q) {
        Ok(scene) if cost(&scene, false) > RENDER_BUDGET => (413, "over the budget".into()),
        Ok(scene) => match texkit::render::check(&scene) {
            Ok(()) => (200, String::new()),
            Err(e) => (400, e.to_string()),
        },
        Err(r) => answer(r),
    }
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
    state: &AppState,
    work: impl FnOnce() -> texkit::Result<T> + Send + 'static,
) -> Result<T, Response> {
    let done = tokio::task::spawn_blocking(move || {
        let out = work();
        give_back_memory();
        out
    })
    .await;
    match done {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e @ texkit::Error::TimeLimit { .. })) => Err((
            StatusCode::SERVICE_UNAVAILABLE,
            format!("{e}; ask for fewer pixels, samples or a cheaper filter"),
        )
            .into_response()),
        Ok(Err(e)) => Err(bad(state.redact(&e.to_string()))),
        Err(_) => Err((StatusCode::INTERNAL_SERVER_ERROR, "the render failed").into_response()),
    }
}

/// Bounds the allocator's heaps to one a core (glibc). By default glibc
/// gives each thread that allocates under contention its own heap and
/// keeps them at their peak: 150 small renders took the server from 31 to
/// 62-92 MiB of RSS; with two heaps it stays within 1.6x.
fn bound_allocator_heaps() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets an allocator parameter; it is called once,
    // before the server's threads start.
    unsafe {
        libc::mallopt(libc::M_ARENA_MAX, 2);
    }
}

/// Returns free pages to the system after a render (glibc).
fn give_back_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: malloc_trim only releases free memory; it is thread-safe.
    unsafe {
        libc::malloc_trim(0);
    }
}

/// The work of rendering `scene` in filter-weighted samples: pixels x
/// sub-pixels x the dearest lookup among its textures (nearest and
/// bilinear 1, trilinear and sat 2, aniso and EWA twice the anisotropy
/// allowed, convolve 64), plus for `/api/error` its reference: 16
/// sub-pixels of 16 bilinear lookups a pixel.
fn cost(scene: &Scene, reference: bool) -> u64 {
    use texkit::texture::Filter as F;
    let lookup = scene
        .textures
        .iter()
        .map(|t| {
            let o = t.filter();
            match o.filter {
                F::Nearest | F::Bilinear => 1,
                F::Trilinear | F::Sat => 2,
                F::Aniso | F::Ewa => 2 * u64::from(o.max_aniso.max(1)),
                // Convolve, and any filter added later: the dearest.
                _ => 64,
            }
        })
        .max()
        .unwrap_or(1);
    let out = &scene.output;
    let pixels = u64::from(out.width) * u64::from(out.height);
    let samples = u64::from(out.spp) * u64::from(out.spp);
    pixels * samples * lookup + if reference { pixels * 256 } else { 0 }
}

/// The scene a render request asks for and a render slot for it; a
/// request over [`RENDER_BUDGET`] is a 413.
async fn prepare(
    state: &Arc<AppState>,
    q: Result<Query<RenderQuery>, QueryRejection>,
    reference: bool,
) -> Result<(Scene, tokio::sync::SemaphorePermit<'_>), Response> {
    let Query(q) = q.map_err(|e| bad(e.body_text()))?;
    let scene = scene_for(state, &q).await?;
    let c = cost(&scene, reference);
    if c > RENDER_BUDGET {
        return Err((
            StatusCode::PAYLOAD_TOO_LARGE,
            format!(
                "this request is {c} filter-weighted samples ({} x {} at spp {}{}), over the server's budget of {RENDER_BUDGET}; lower the size, spp or max_aniso, or pick a cheaper filter",
                scene.output.width,
                scene.output.height,
                scene.output.spp,
                if reference { ", with its reference" } else { "" }
            ),
        )
            .into_response());
    }
    Ok((scene, slot(state, &q).await?))
}

async fn render_png(
    State(state): State<Arc<AppState>>,
    q: Result<Query<RenderQuery>, QueryRejection>,
) -> Response {
    let (scene, _permit) = match prepare(&state, q, false).await {
        Ok(p) => p,
        Err(r) => return r,
    };
    let start = Instant::now();
    let deadline = start + RENDER_TIME_LIMIT;
    match run(&state, move || {
        texkit::render_until(&scene, texkit::Aov::Color, deadline, &|_, _| {})?
            .encode_png(ColorSpace::Srgb)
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
    let (scene, _permit) = match prepare(&state, q, true).await {
        Ok(p) => p,
        Err(r) => return r,
    };
    let deadline = Instant::now() + RENDER_TIME_LIMIT;
    let result = run(&state, move || {
        let img = texkit::render_until(&scene, texkit::Aov::Color, deadline, &|_, _| {})?;
        let mut r = scene.clone();
        r.output.spp = 4;
        let reference = texkit::render::render_reference_until(&r, 16, Some(deadline), &|_, _| {})?;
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
