//! The HTTP routes: assets, `/api/scenes`, `/api/scene` (a scene's own
//! settings), `/api/render` and `/api/error`,
//! with the render budget, the render slots and the time limit.

use std::sync::Arc;
use std::time::Instant;

use super::overrides::{build, scene_values};
use super::query::{bad, RenderQuery};
use super::{give_back_memory, AppState, APP, INDEX, RENDER_BUDGET, RENDER_TIME_LIMIT, STYLE};
use axum::extract::rejection::QueryRejection;
use axum::extract::{Query, State};
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use texkit::{ColorSpace, Scene};

pub(super) fn router(state: Arc<AppState>) -> Router {
    let asset = |body: &'static str, kind: &'static str| {
        move || async move { ([(header::CONTENT_TYPE, kind)], body) }
    };
    Router::new()
        .route("/", get(asset(INDEX, "text/html; charset=utf-8")))
        .route("/app.js", get(asset(APP, "text/javascript; charset=utf-8")))
        .route("/style.css", get(asset(STYLE, "text/css; charset=utf-8")))
        .route("/api/scenes", get(list_scenes))
        .route("/api/scene", get(scene_settings))
        .route("/api/render", get(render_png))
        .route("/api/error", get(render_error))
        .with_state(state)
}

pub(super) async fn list_scenes(State(s): State<Arc<AppState>>) -> Response {
    let names: Vec<String> = s.scenes.iter().map(|(n, _)| format!("\"{n}\"")).collect();
    (
        [(header::CONTENT_TYPE, "application/json")],
        format!("[{}]", names.join(", ")),
    )
        .into_response()
}

/// The scene's own settings, for the controls' placeholders.
pub(super) async fn scene_settings(
    State(state): State<Arc<AppState>>,
    q: Result<Query<RenderQuery>, QueryRejection>,
) -> Response {
    let q = match q {
        Ok(Query(q)) => q,
        Err(e) => return bad(e.body_text()),
    };
    let done = tokio::task::spawn_blocking(move || scene_values(&state, &q)).await;
    match done {
        Ok(Ok(json)) => ([(header::CONTENT_TYPE, "application/json")], json).into_response(),
        Ok(Err(r)) => r,
        Err(_) => (
            StatusCode::INTERNAL_SERVER_ERROR,
            "reading the scene failed",
        )
            .into_response(),
    }
}

/// [`build`] on a blocking thread: parsing a scene may make textures and
/// environment maps.
pub(super) async fn scene_for(state: &Arc<AppState>, q: &RenderQuery) -> Result<Scene, Response> {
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
pub(super) async fn slot<'a>(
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

pub(super) async fn run<T: Send + 'static>(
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

/// The work of rendering `scene` in filter-weighted samples: pixels x
/// sub-pixels x the dearest lookup among its textures (nearest and
/// bilinear 1, trilinear and sat 2, aniso and EWA twice the anisotropy
/// allowed, convolve 64), plus for `/api/error` its reference: 16
/// sub-pixels of 16 bilinear lookups a pixel.
pub(super) fn cost(scene: &Scene, reference: bool) -> u64 {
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
pub(super) async fn prepare(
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

pub(super) async fn render_png(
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

pub(super) async fn render_error(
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
