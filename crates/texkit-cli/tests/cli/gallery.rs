//! `texkit gallery`.

use super::*;

#[test]
fn gallery_writes_figures_and_index() {
    let dir = scratch("gallery");
    // A figure file of an earlier gallery (renamed since) and a file of
    // the user's: a whole run removes the first, names it, keeps the second.
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("fig07_old_name.png"), b"earlier").unwrap();
    std::fs::write(dir.join("mine.png"), b"mine").unwrap();
    let o = texkit_ok(&["gallery", "--out", s(&dir)]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("removed"));
    assert!(!dir.join("fig07_old_name.png").exists() && dir.join("mine.png").exists());
    let index = std::fs::read_to_string(dir.join("index.html")).unwrap();
    for name in [
        "fig22_mip_pyramid.png",
        "fig23_mip_storage.png",
        "fig25_upsampling.png",
        "fig09_environment_reflection.png",
        "fig10_environment_generation.png",
    ] {
        assert!(dir.join(name).exists(), "{name}");
        assert!(index.contains(name));
    }
    // Unique ids, one a figure, and no caption that names its figure twice.
    let ids: Vec<&str> = index
        .split("<figure id=\"")
        .skip(1)
        .map(|t| &t[..t.find('"').unwrap()])
        .collect();
    let unique: std::collections::HashSet<_> = ids.iter().collect();
    assert_eq!(unique.len(), ids.len(), "duplicate ids among {ids:?}");
    assert!(ids.len() >= 30, "{} figures", ids.len());
    assert!(
        !index.contains(": Companion to"),
        "a caption repeats its figure"
    );
    // An --only run replaces its figure, keeps the others and lists them
    // in the index.
    std::fs::write(dir.join("fig07_old_name.png"), b"earlier").unwrap();
    texkit_ok(&["gallery", "--out", s(&dir), "--only", "fig23"]);
    let again = std::fs::read_to_string(dir.join("index.html")).unwrap();
    assert!(again.contains("fig22_mip_pyramid.png") && again.contains("fig23_mip_storage.png"));
    assert!(dir.join("fig07_old_name.png").exists());
    let hidden = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
        .count();
    assert_eq!(hidden, 0, "temporary folders left");
    let o = texkit(&["gallery", "--out", s(&dir), "--only", "fig99"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("fig22_mip_pyramid.png"));
}
