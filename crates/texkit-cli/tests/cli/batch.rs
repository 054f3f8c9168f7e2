//! `texkit batch` without the Python side: each failure is one line that
//! names the fix (the Dask runs themselves are the Python tests').

use super::*;

fn batch(python: &str, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_texkit"))
        .arg("batch")
        .args(args)
        .env("TEXKIT_PYTHON", python)
        // A Python without texkit on its path.
        .env("PYTHONPATH", "")
        .env("PYTHONNOUSERSITE", "1")
        .output()
        .expect("the texkit binary runs")
}

#[test]
fn batch_names_the_install_when_python_or_the_package_is_missing() {
    let o = batch("/nonexistent/python3", &["maketx", "x", "--out", "y"]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert_eq!(e.trim().lines().count(), 1, "{e}");
    assert!(
        e.contains("TEXKIT_PYTHON") && e.contains("texkit[dask]"),
        "{e}"
    );
    // The system Python, without texkit (where it has texkit, this half
    // has nothing to check).
    let o = batch("/usr/bin/python3", &["maketx", "x", "--out", "y"]);
    if std::path::Path::new("/usr/bin/python3").exists() && !o.status.success() {
        let e = stderr(&o);
        assert_eq!(e.trim().lines().count(), 1, "{e}");
        assert!(e.contains("pip install 'texkit[dask]'"), "{e}");
    }
}
