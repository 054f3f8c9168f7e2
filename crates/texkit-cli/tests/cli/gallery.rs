//! `texkit gallery`.

use super::*;

#[test]
fn gallery_writes_figures_and_index() {
    let dir = scratch("gallery");
    texkit_ok(&["gallery", "--out", s(&dir)]);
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
    let o = texkit(&["gallery", "--out", s(&dir), "--only", "fig99"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("fig22_mip_pyramid.png"));
}
