//! The playground's HTTP API, through a real `texkit serve` process.

mod common;

use common::{text, Server};

#[test]
fn pages_scenes_and_renders() {
    let s = Server::start();
    let (status, head, body) = s.get("/");
    assert_eq!(status, 200);
    assert!(head.contains("text/html") && text(&body).contains("texkit playground"));
    assert_eq!(s.get("/app.js").0, 200);
    assert_eq!(s.get("/style.css").0, 200);
    let (status, _, body) = s.get("/api/scenes");
    assert_eq!(status, 200);
    assert!(text(&body).contains("\"sphere_pole\""));
    let (status, head, png) =
        s.get("/api/render?scene=sphere_pole&width=64&filter=ewa&yaw=30&pitch=10&zoom=1.2");
    assert_eq!(status, 200, "{}", text(&png));
    assert!(head.to_ascii_lowercase().contains("x-render-ms"));
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    // Another filter gives another image.
    let (_, _, nearest) =
        s.get("/api/render?scene=sphere_pole&width=64&filter=nearest&yaw=30&pitch=10&zoom=1.2");
    assert_ne!(png, nearest);
    // Every control changes what it should.
    let base = "/api/render?scene=marble&width=48";
    let (_, _, plain) = s.get(base);
    for extra in [
        "&frequency=3",
        "&turbulence=0",
        "&light_azimuth=-60&light_elevation=20",
    ] {
        let (status, _, other) = s.get(&format!("{base}{extra}"));
        assert_eq!(status, 200, "{extra}: {}", text(&other));
        assert_ne!(plain, other, "{extra} changed nothing");
    }
    // The material-channel controls.
    for (scene, extra) in [
        ("transparency", "&opacity=0.2"),
        ("material_channels", "&gloss=0.3"),
        ("material_channels", "&reflectivity=0"),
        ("alpha_coverage", "&alpha_cutoff=0.9"),
    ] {
        let base = format!("/api/render?scene={scene}&width=48&spp=1");
        let (_, _, plain) = s.get(&base);
        let (status, _, other) = s.get(&format!("{base}{extra}"));
        assert_eq!(status, 200, "{extra}: {}", text(&other));
        assert_ne!(plain, other, "{scene}{extra} changed nothing");
    }
    let (status, _, lanczos) =
        s.get("/api/render?scene=sphere_pole&width=64&filter=trilinear&mip_filter=lanczos");
    assert_eq!(status, 200, "{}", text(&lanczos));
    let (_, _, boxed) = s.get("/api/render?scene=sphere_pole&width=64&filter=trilinear");
    assert_ne!(lanczos, boxed);
    for kind in ["sphere", "latlong"] {
        let (status, _, body) = s.get(&format!(
            "/api/render?scene=mirror_room&width=48&envmap={kind}"
        ));
        assert_eq!(status, 200, "{kind}: {}", text(&body));
    }
    // W1, whose texture is a file beside the scene.
    let (status, _, body) = s.get("/api/render?scene=plane_to_horizon&width=48&filter=trilinear");
    assert_eq!(status, 200, "{}", text(&body));
    let (status, _, body) = s.get("/api/error?scene=sphere_pole&width=32&filter=trilinear");
    assert_eq!(status, 200, "{}", text(&body));
    assert!(text(&body).contains("\"rmse\""));
}

#[test]
fn a_scenes_own_settings() {
    let s = Server::start();
    // fig07_pyramid.toml: wood with ring_width 0.12 and frequency 4; no
    // raster texture, no surface detail.
    let (status, head, body) = s.get("/api/scene?scene=wood_pyramid");
    assert_eq!(status, 200, "{}", text(&body));
    assert!(head.contains("application/json"));
    let body = text(&body);
    for part in [
        "\"ring_width\": 0.12",
        "\"frequency\": 4",
        "\"filter\": null",
        "\"detail\": null",
        "\"turbulence\": null",
    ] {
        assert!(body.contains(part), "{part} in {body}");
    }
    // fig15_relief_wall.toml: relief with a height scale of 0.04 and the
    // light along (-0.8, -0.45, -0.35): towards it is azimuth
    // atan2(0.8, 0.35) = 66.37 degrees, elevation asin(0.45 / |d|) = 25.5.
    let body = text(&s.get("/api/scene?scene=relief_wall").2);
    let d = (0.8f32 * 0.8 + 0.45 * 0.45 + 0.35 * 0.35).sqrt();
    let az = 0.8f32.atan2(0.35).to_degrees();
    let el = (0.45 / d).asin().to_degrees();
    let field = |k: &str| -> f32 {
        let at = body.find(&format!("\"{k}\": ")).unwrap() + k.len() + 4;
        body[at..]
            .split([',', '}'])
            .next()
            .unwrap()
            .trim()
            .parse()
            .unwrap()
    };
    assert!((field("light_azimuth") - az).abs() < 1e-3, "{body}");
    assert!((field("light_elevation") - el).abs() < 1e-3, "{body}");
    assert!((field("height_scale") - 0.04).abs() < 1e-6, "{body}");
    assert!(body.contains("\"detail\": \"relief\""), "{body}");
    // Unknown scenes and keys: the usual one-line errors.
    let (status, _, body) = s.get("/api/scene?scene=nope");
    assert_eq!(status, 404);
    assert!(text(&body).contains("the scenes are: "));
    assert_eq!(s.get("/api/scene?scene=marble&colour=red").0, 400);
}

#[test]
fn bad_requests_are_400s_that_say_why() {
    let s = Server::start();
    for (query, status, says) in [
        (
            "scene=sphere_pole&filter=bilinar",
            400,
            "expected one of: nearest, bilinear",
        ),
        ("scene=sphere_pole&bogus=1", 400, "unknown field `bogus`"),
        ("scene=sphere_pole&width=100000", 400, "expected 1 to 1024"),
        ("scene=sphere_pole&spp=64", 400, "spp 64"),
        ("scene=sphere_pole&width=abc", 400, "width"),
        ("scene=sphere_pole&zoom=NaN", 400, "zoom"),
        (
            "scene=sphere_pole&detail=bumpy",
            400,
            "expected one of: none, bump",
        ),
        ("scene=sphere_pole&interp=cubic", 400, "perspective, affine"),
        ("scene=sphere_pole&derivatives=fine", 400, "exact, quad"),
        ("scene=sphere_pole&linear=0", 400, "linear 0"),
        ("scene=../../../etc/passwd", 404, "the scenes are"),
        ("scene=%2Fetc%2Fpasswd", 404, "unknown scene"),
        ("width=8", 400, "missing field `scene`"),
        (
            "scene=sphere_pole&mip_filter=gauss",
            400,
            "box, kaiser, lanczos",
        ),
        (
            "scene=mirror_room&envmap=dome",
            400,
            "sphere, cube, cylinder, latlong",
        ),
        ("scene=marble&density=2", 400, "density 2"),
        ("scene=transparency&opacity=-1", 400, "opacity -1"),
    ] {
        let (got, _, body) = s.get(&format!("/api/render?{query}"));
        assert_eq!(got, status, "{query}: {}", text(&body));
        assert!(text(&body).contains(says), "{query}: {}", text(&body));
    }
    assert_eq!(s.get("/nothing-here").0, 404);
    // The server is still up after all that.
    assert_eq!(s.get("/api/scenes").0, 200);
}

#[test]
fn stale_requests_of_a_client_are_dropped() {
    let s = std::sync::Arc::new(Server::start());
    // Build the scene (and its cube map) once first.
    assert_eq!(s.get("/api/render?scene=mirror_room&width=16").0, 200);
    // Eight requests of one client at once, newest last: with two render
    // slots, those still waiting when a newer one arrives are dropped (409);
    // the newest is always served.
    let handles: Vec<_> = (1..=8)
        .map(|k| {
            let s = s.clone();
            std::thread::spawn(move || {
                std::thread::sleep(std::time::Duration::from_millis(k * 5));
                let (status, _, _) = s.get(&format!(
                    "/api/render?scene=mirror_room&width=320&spp=4&client=c1&seq={k}"
                ));
                (k, status)
            })
        })
        .collect();
    let results: Vec<(u64, u16)> = handles.into_iter().map(|h| h.join().unwrap()).collect();
    assert!(
        results.iter().all(|&(_, st)| st == 200 || st == 409),
        "{results:?}"
    );
    assert_eq!(results.last().unwrap().1, 200, "{results:?}");
    assert!(results.iter().any(|&(_, st)| st == 409), "{results:?}");
}
