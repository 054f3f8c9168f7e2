//! Binning: each tile's list of the triangles that may cover it, in scene
//! order, so tiles render independently and the image does not depend on
//! the number of threads.

use super::setup::DrawTriangle;

/// For each tile (row-major), the triangles that may cover it, in scene order.
pub(super) fn bin(triangles: &[DrawTriangle], tx: u32, ty: u32, size: u32) -> Vec<Vec<u32>> {
    let mut bins = vec![Vec::new(); (tx * ty) as usize];
    let size = i64::from(size);
    for (i, t) in triangles.iter().enumerate() {
        let (c0, c1) = (
            t.scan.cols.0.max(0) / size,
            t.scan.cols.1.min(i64::from(tx) * size - 1) / size,
        );
        let (r0, r1) = (
            t.scan.rows.0.max(0) / size,
            t.scan.rows.1.min(i64::from(ty) * size - 1) / size,
        );
        for r in r0..=r1 {
            for c in c0..=c1 {
                bins[(r * i64::from(tx) + c) as usize].push(i as u32);
            }
        }
    }
    bins
}
