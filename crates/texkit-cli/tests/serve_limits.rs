//! The playground server under hostile use (issue 21): scenes that reach
//! outside their folder, slow and idle sockets, too many connections,
//! requests over the render budget, and all of them at once with real
//! clients, on loopback.

mod common;

use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::Path;
use std::time::{Duration, Instant};

use common::{text, Server};
use texkit::{ColorSpace, Image, Rgba};

fn scene_with_texture(file: &str) -> String {
    format!(
        "[output]\nwidth = 32\nheight = 32\n[camera]\nposition = [0, 0, 3]\nlook_at = [0, 0, 0]\n\
         [[textures]]\nname = \"t\"\nfile = \"{file}\"\n\
         [[materials]]\nname = \"m\"\nbase_color = \"t\"\n\
         [[objects]]\ntype = \"sphere\"\nmaterial = \"m\"\n"
    )
}

#[test]
fn scenes_cannot_read_outside_their_folder() {
    let root = std::env::temp_dir().join(format!("texkit-serve-outside-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let dir = root.join("scenes");
    std::fs::create_dir_all(&dir).unwrap();
    let png = |p: &Path| {
        Image::new(4, 4, Rgba::new(0.8, 0.2, 0.1, 1.0))
            .unwrap()
            .save_png(p, ColorSpace::Srgb)
            .unwrap();
    };
    png(&root.join("outside.png"));
    png(&dir.join("inside.png"));
    std::fs::write(dir.join("good.toml"), scene_with_texture("inside.png")).unwrap();
    std::fs::write(
        dir.join("escape.toml"),
        scene_with_texture("../outside.png"),
    )
    .unwrap();
    std::fs::write(dir.join("absolute.toml"), scene_with_texture("/etc/passwd")).unwrap();
    std::fs::write(dir.join("missing.toml"), scene_with_texture("nothing.png")).unwrap();
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink("/etc/passwd", dir.join("passwd.toml")).unwrap();
        std::os::unix::fs::symlink(root.join("outside.png"), dir.join("linked.png")).unwrap();
        std::fs::write(dir.join("link.toml"), scene_with_texture("linked.png")).unwrap();
    }
    let s = Server::start_with(&["--scenes", dir.to_str().unwrap()]);
    let (_, _, names) = s.get("/api/scenes");
    let names = text(&names);
    assert!(
        names.contains("\"good\"") && names.contains("\"escape\""),
        "{names}"
    );
    assert!(
        !names.contains("passwd"),
        "a symbolic link out of the folder is listed: {names}"
    );
    let (status, _, body) = s.get("/api/render?scene=good&width=16");
    assert_eq!(status, 200, "{}", text(&body));
    let (status, _, body) = s.get("/api/render?scene=passwd");
    assert_eq!(status, 404, "{}", text(&body));
    let mut cases = vec![
        ("escape", "'../outside.png' is outside the scenes folder"),
        ("absolute", "'/etc/passwd' is outside the scenes folder"),
        (
            "missing",
            "'nothing.png' cannot be opened in the scenes folder",
        ),
    ];
    if cfg!(unix) {
        cases.push(("link", "'linked.png' is outside the scenes folder"));
    }
    for (scene, says) in cases {
        let (status, _, body) = s.get(&format!("/api/render?scene={scene}&width=16"));
        let body = text(&body);
        assert_eq!(status, 400, "{scene}: {body}");
        assert!(body.contains(says), "{scene}: {body}");
        assert!(!body.contains("root:"), "{scene}: {body}");
        assert!(
            !body.contains(root.to_str().unwrap()),
            "{scene} shows a path: {body}"
        );
    }
    drop(s);
    std::fs::remove_dir_all(&root).unwrap();
}

/// Requests over the render budget are 413s naming it, scene files' own
/// sizes included; the playground's largest cheap request still runs.
#[test]
fn requests_over_the_render_budget_are_413s() {
    let dir = std::env::temp_dir().join(format!("texkit-serve-budget-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("huge.toml"),
        "[output]\nwidth = 4096\nheight = 4096\n[camera]\nposition = [0, 0, 3]\nlook_at = [0, 0, 0]\n\
         [[materials]]\nname = \"m\"\n[[objects]]\ntype = \"sphere\"\nmaterial = \"m\"\n",
    )
    .unwrap();
    let s = Server::start_with(&["--scenes", dir.to_str().unwrap()]);
    for (query, says) in [
        (
            "/api/render?scene=sphere_pole&width=1024&height=1024&spp=4&filter=ewa&max_aniso=64",
            "over the server's budget of 67108864",
        ),
        (
            "/api/error?scene=sphere_pole&width=1024&height=1024",
            "with its reference",
        ),
        (
            "/api/render?scene=huge",
            "the scene's output is 4096 x 4096, larger than the server's 1024 a side",
        ),
    ] {
        let (status, _, body) = s.get(query);
        assert_eq!(status, 413, "{query}: {}", text(&body));
        assert!(text(&body).contains(says), "{query}: {}", text(&body));
    }
    let (status, _, body) = s.get("/api/render?scene=huge&width=64");
    assert_eq!(status, 200, "{}", text(&body));
    drop(s);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A socket that sends part of its headers, or nothing, is closed after
/// the header timeout (10 s); one that stays within it is served.
#[test]
fn slow_and_idle_sockets_are_closed() {
    let s = Server::start();
    let start = Instant::now();
    let mut slow = TcpStream::connect(&s.addr).unwrap();
    slow.write_all(b"GET /api/scenes HTTP/1.1\r\nHost: x\r\n")
        .unwrap();
    let mut idle = TcpStream::connect(&s.addr).unwrap();
    for sock in [&mut slow, &mut idle] {
        sock.set_read_timeout(Some(Duration::from_secs(30)))
            .unwrap();
    }
    let mut buf = Vec::new();
    // The server closes each; reading then ends (a 408 or nothing).
    let _ = slow.read_to_end(&mut buf);
    let _ = idle.read_to_end(&mut buf);
    let took = start.elapsed();
    assert!(
        took >= Duration::from_secs(8) && took < Duration::from_secs(25),
        "closed after {took:?}"
    );
    assert_eq!(s.get("/api/scenes").0, 200);
}

/// Beyond 256 open connections a new one gets a 503 at once; when they
/// close, requests are served again.
#[test]
fn connections_beyond_the_cap_get_503() {
    let s = Server::start();
    let held: Vec<TcpStream> = (0..256)
        .map(|_| TcpStream::connect(&s.addr).unwrap())
        .collect();
    // Let the server accept them all.
    std::thread::sleep(Duration::from_millis(300));
    let (status, _, body) = s.get("/api/scenes");
    assert_eq!(status, 503, "{}", text(&body));
    assert!(text(&body).contains("too many connections"));
    drop(held);
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(s.get("/api/scenes").0, 200);
}

/// 50 clients rendering at once beside 100 slow-header sockets and a
/// stream of oversized requests: every small request succeeds, the server
/// stays up and its memory comes back to within 2x of where it started.
#[test]
fn load_of_clients_slow_sockets_and_oversized_requests() {
    let s = std::sync::Arc::new(Server::start());
    let small = "/api/render?scene=sphere_pole&width=48&spp=1";
    // Warm up: the scene and its pyramids are built once and cached.
    assert_eq!(s.get(small).0, 200);
    let before = s.rss_kib();
    let slow: Vec<TcpStream> = (0..100)
        .map(|_| {
            let mut t = TcpStream::connect(&s.addr).unwrap();
            t.write_all(b"GET /api/render?scene=sphere_pole HTTP/1.1\r\n")
                .unwrap();
            t
        })
        .collect();
    let clients: Vec<_> = (0..50)
        .map(|k| {
            let s = s.clone();
            std::thread::spawn(move || {
                let mut statuses = Vec::new();
                for r in 0..3 {
                    let q = if (k + r) % 5 == 0 {
                        "/api/render?scene=sphere_pole&width=1024&height=1024&spp=4&filter=ewa&max_aniso=64"
                    } else {
                        small
                    };
                    statuses.push((q == small, s.get(q).0));
                }
                statuses
            })
        })
        .collect();
    let results: Vec<(bool, u16)> = clients
        .into_iter()
        .flat_map(|h| h.join().unwrap())
        .collect();
    let small_ok = results.iter().filter(|&&(sm, st)| sm && st == 200).count();
    let small_all = results.iter().filter(|&&(sm, _)| sm).count();
    assert_eq!(small_ok, small_all, "{results:?}");
    assert!(
        results.iter().all(|&(sm, st)| sm || st == 413),
        "{results:?}"
    );
    drop(slow);
    std::thread::sleep(Duration::from_millis(500));
    assert_eq!(s.get("/api/scenes").0, 200);
    let after = s.rss_kib();
    eprintln!("load test: RSS {before} KiB before, {after} KiB after");
    assert!(
        after <= 2 * before.max(1),
        "RSS {before} KiB before the load, {after} KiB after"
    );
}
