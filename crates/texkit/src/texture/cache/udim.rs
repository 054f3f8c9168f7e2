//! UDIM file sets: one texture made of tiled files named by their place
//! in uv space. Tokens in the file name (not its folder):
//!
//! - `<UDIM>`: 1001 + u + 10 v (Mari), u of 0 to 9;
//! - `<UVTILE>`: `u<U>_v<V>` (ZBrush, Mudbox), 1-based;
//! - `<u>`, `<v>`: 0-based tile column and row; `<U>`, `<V>`: 1-based, as
//!   in `_u<U>v<V>` names.
//!
//! The tile at column u, row v covers uv [u, u + 1) x [v, v + 1), its texels
//! laid out as any texture's (row j at v = (j + 0.5) / H within it). The
//! set is one mosaic (every tile the same size): lookups address it as
//! (u / columns, v / rows), so a footprint that crosses a tile edge filters
//! across the seam, into the neighbour's texels (OpenImageIO filters each
//! tile alone). Missing tiles, and uv outside the set, read as the border
//! colour.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

const TOKENS: [&str; 6] = ["<UDIM>", "<UVTILE>", "<u>", "<v>", "<U>", "<V>"];
/// UDIM's columns; the other schemes take as many as this too.
pub(crate) const MAX_COLUMNS: u32 = 10;
/// Rows searched for tiles.
pub(crate) const MAX_ROWS: u32 = 100;

/// Whether `path` names a UDIM set (a token in its file name).
#[must_use]
pub fn is_udim(path: &Path) -> bool {
    path.file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| TOKENS.iter().any(|t| n.contains(t)))
}

/// The file of tile (u, v) of the set `path`.
pub(crate) fn tile_path(path: &Path, u: u32, v: u32) -> PathBuf {
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or_default()
        .replace("<UDIM>", &(1001 + u + 10 * v).to_string())
        .replace("<UVTILE>", &format!("u{}_v{}", u + 1, v + 1))
        .replace("<u>", &u.to_string())
        .replace("<v>", &v.to_string())
        .replace("<U>", &(u + 1).to_string())
        .replace("<V>", &(v + 1).to_string());
    path.with_file_name(name)
}

/// A tile of a set that exists: its column, row and file.
pub(crate) type Found = (u32, u32, PathBuf);

/// The tiles of the set `path` that exist, and the number of columns and
/// rows they span.
pub(crate) fn find_tiles(path: &Path) -> Result<(Vec<Found>, u32, u32)> {
    let mut found = Vec::new();
    for v in 0..MAX_ROWS {
        for u in 0..MAX_COLUMNS {
            let p = tile_path(path, u, v);
            if p.is_file() {
                found.push((u, v, p));
            }
        }
    }
    if found.is_empty() {
        return Err(Error::invalid(
            "texture",
            format!(
                "{}: no tile of this UDIM set exists (tile 1001 would be {})",
                path.display(),
                tile_path(path, 0, 0).display()
            ),
        ));
    }
    let cols = found.iter().map(|t| t.0).max().unwrap_or(0) + 1;
    let rows = found.iter().map(|t| t.1).max().unwrap_or(0) + 1;
    Ok((found, cols, rows))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_name_the_tiles_of_each_scheme() {
        let p = Path::new("/a/wall.<UDIM>.exr");
        assert!(is_udim(p));
        assert_eq!(tile_path(p, 0, 0), Path::new("/a/wall.1001.exr"));
        assert_eq!(tile_path(p, 3, 1), Path::new("/a/wall.1014.exr"));
        let z = Path::new("wall_<UVTILE>.exr");
        assert_eq!(tile_path(z, 0, 2), Path::new("wall_u1_v3.exr"));
        let m = Path::new("wall_u<U>v<V>.exr");
        assert_eq!(tile_path(m, 1, 0), Path::new("wall_u2v1.exr"));
        let o = Path::new("wall_<u>_<v>.exr");
        assert_eq!(tile_path(o, 1, 4), Path::new("wall_1_4.exr"));
        // A token in a folder name is not a set.
        assert!(!is_udim(Path::new("<UDIM>/wall.exr")));
        assert!(!is_udim(Path::new("wall.exr")));
    }
}
