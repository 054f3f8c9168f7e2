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
    let o = texkit(&["gallery", "--out", s(&dir), "--only", "fig99"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("fig22_mip_pyramid.png"));
}
