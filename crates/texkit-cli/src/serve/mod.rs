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
use std::time::Duration;

use texkit::Scene;
use tokio::sync::Semaphore;

mod overrides;
mod query;
mod routes;

pub use query::check_query;
use routes::router;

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
