//! Replays the fuzz corpus on stable Rust: every file under
//! `tests/data/fuzz/<target>/` (seeds, the reproducers of issue 21 and
//! every crash the fuzzers of `fuzz/` have found) through the target's
//! entry point. Each must give a result or an error, never a panic: not
//! even one that `limits::guard` catches inside a third-party parser, as
//! the fuzzers see it (the loaders validate what those parsers trust).

use std::path::Path;

#[test]
fn every_corpus_file_is_a_result_or_an_error() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz");
    static CAUGHT: std::sync::Mutex<Vec<String>> = std::sync::Mutex::new(Vec::new());
    std::panic::set_hook(Box::new(|info| {
        CAUGHT.lock().unwrap().push(info.to_string());
    }));
    let mut runs = 0;
    let mut panics = Vec::new();
    for target in texkit::fuzz::TARGETS {
        let dir = root.join(target);
        let mut files: Vec<_> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .map(|e| e.unwrap().path())
            .collect();
        files.sort();
        assert!(!files.is_empty(), "no corpus for {target}");
        for f in files {
            let bytes = std::fs::read(&f).unwrap();
            let outcome = std::panic::catch_unwind(|| {
                texkit::fuzz::run(target, &bytes).map_err(|e| e.to_string())
            });
            runs += 1;
            let caught: Vec<String> = CAUGHT.lock().unwrap().drain(..).collect();
            if !caught.is_empty() {
                panics.push(format!(
                    "{target}/{}: {caught:?}",
                    f.file_name().unwrap().to_string_lossy()
                ));
            }
            match outcome {
                Err(_) => panics.push(format!(
                    "{target}/{}",
                    f.file_name().unwrap().to_string_lossy()
                )),
                Ok(Err(e)) => {
                    // Errors are one line once printed, and never echo raw
                    // control bytes.
                    let shown = texkit::error::one_line(&e);
                    assert!(
                        !shown.chars().any(char::is_control),
                        "{}: {shown:?}",
                        f.display()
                    );
                }
                Ok(Ok(())) => {}
            }
        }
    }
    assert!(runs >= 30, "{runs} corpus files");
    assert!(panics.is_empty(), "panicked on: {panics:?}");
}

#[test]
fn an_unknown_target_lists_the_targets() {
    let e = texkit::fuzz::run("query", b"").unwrap_err().to_string();
    assert!(
        e.contains("expected one of: scene, obj, gltf, image, csv"),
        "{e}"
    );
}
