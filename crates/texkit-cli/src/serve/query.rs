//! The render query: its keys, validation and bounds (`bad`, `finite`),
//! and `check_query` for the `query` fuzz target.

use std::collections::HashMap;
use std::sync::Mutex;

use axum::extract::Query;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use tokio::sync::Semaphore;

use super::overrides::build;
use super::routes::cost;
use super::{builtin_root, scenes, AppState, RENDERS, RENDER_BUDGET};

/// The query of a render; every key optional but `scene`.
#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
pub(super) struct RenderQuery {
    pub(super) scene: String,
    pub(super) width: Option<u32>,
    pub(super) height: Option<u32>,
    pub(super) spp: Option<u32>,
    pub(super) interp: Option<String>,
    pub(super) derivatives: Option<String>,
    pub(super) filter: Option<String>,
    pub(super) lod: Option<String>,
    pub(super) max_aniso: Option<u16>,
    pub(super) detail: Option<String>,
    pub(super) height_scale: Option<f32>,
    pub(super) linear: Option<u32>,
    pub(super) binary: Option<u32>,
    pub(super) light_azimuth: Option<f32>,
    pub(super) light_elevation: Option<f32>,
    pub(super) yaw: Option<f32>,
    pub(super) pitch: Option<f32>,
    pub(super) zoom: Option<f32>,
    pub(super) pan_x: Option<f32>,
    pub(super) pan_y: Option<f32>,
    pub(super) mip_filter: Option<String>,
    pub(super) envmap: Option<String>,
    pub(super) ring_width: Option<f32>,
    pub(super) frequency: Option<f32>,
    pub(super) turbulence: Option<f32>,
    pub(super) density: Option<f32>,
    pub(super) opacity: Option<f32>,
    pub(super) gloss: Option<f32>,
    pub(super) reflectivity: Option<f32>,
    pub(super) alpha_cutoff: Option<f32>,
    pub(super) client: Option<String>,
    pub(super) seq: Option<u64>,
}

pub(super) fn bad(message: impl Into<String>) -> Response {
    let message = texkit::error::one_line(&message.into());
    (StatusCode::BAD_REQUEST, message).into_response()
}

pub(super) fn finite(
    name: &str,
    v: Option<f32>,
    lo: f32,
    hi: f32,
) -> Result<Option<f32>, Response> {
    match v {
        Some(x) if !(x.is_finite() && (lo..=hi).contains(&x)) => Err(bad(format!(
            "{name} {x}; expected a number from {lo} to {hi}"
        ))),
        other => Ok(other),
    }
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
