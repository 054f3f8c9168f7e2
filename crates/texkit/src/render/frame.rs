//! What the render stages share, below all of them: the AOV a frame
//! writes, the tile size and sample limit, a tile's sub-pixel rectangle,
//! the fragment record shading reads and a ray's hit. Stages import these
//! from here, so each stage depends only on earlier stages
//! (docs/ARCHITECTURE.md, "Module order").

use glam::{Vec2, Vec3, Vec4};

use crate::envmap::EnvCoord;
use crate::names::names;

/// Output pixels on a side of a tile.
pub(super) const TILE: u32 = 32;
/// Largest `spp` (N x N samples a pixel).
pub const MAX_SPP: u32 = 32;

/// What a render writes into each pixel.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Aov {
    /// The shaded colour (linear RGB, alpha 1).
    #[default]
    Color,
    /// R = u, G = v (before wrapping), B = mip level D of the base-colour
    /// texture (0 without one; clamped to [-32, 32]), A = 1 where a surface
    /// was hit.
    Uv,
    /// R = G = B = distance along the view axis, A = hit.
    Depth,
    /// The world-space shading normal, A = hit.
    Normal,
    /// The exact derivatives of uv along the image's axes, per pixel:
    /// R, G, B, A = du/dX, du/dY, dv/dX, dv/dY (nvdiffrast's `uv_da`
    /// order), zero where nothing was hit (the `uv` AOV's A says where).
    /// With spp > 1 they are averaged over a pixel's samples like any AOV.
    UvDa,
}

names!(Aov, "AOV", { Color => "color", Uv => "uv", Depth => "depth", Normal => "normal", UvDa => "uv_da" });

/// A tile's place: its sub-pixel rectangle in the internal (N x) image and
/// its size in pixels.
pub(super) struct Rect {
    pub(super) sx0: i64,
    pub(super) sy0: i64,
    pub(super) sw: i64,
    pub(super) sh: i64,
    /// Pixels across and down (the last tiles of a row or column are cut).
    pub(super) w: u32,
    pub(super) h: u32,
    /// Sub-pixels a pixel side (spp).
    pub(super) n: u32,
}

impl Rect {
    /// The sub-pixel (i, j) of the internal image at tile index `k`.
    pub(super) fn at(&self, k: usize) -> (i64, i64) {
        let (col, row) = (k as i64 % self.sw, k as i64 / self.sw);
        (self.sx0 + col, self.sy0 + row)
    }

    /// The centre of sub-pixel `k`.
    pub(super) fn centre(&self, k: usize) -> (f64, f64) {
        let (i, j) = self.at(k);
        (i as f64 + 0.5, j as f64 + 0.5)
    }
}

/// One fragment to shade.
#[derive(Clone, Copy)]
pub(super) struct Fragment {
    /// Index in the tile's sub-pixel grid.
    pub(super) pixel: u32,
    /// Its share of the sub-pixel (1 unless texture-supersampled).
    pub(super) weight: f32,
    pub(super) uv: Vec2,
    pub(super) dx: Vec2,
    pub(super) dy: Vec2,
    pub(super) position: Vec3,
    /// World-space position derivatives along x and y (procedural textures).
    pub(super) dpdx: Vec3,
    pub(super) dpdy: Vec3,
    pub(super) normal: Vec3,
    /// Derivatives of the unit normal along x and y (mirror reflections).
    pub(super) dndx: Vec3,
    pub(super) dndy: Vec3,
    /// The mesh's interpolated tangent (xyz, handedness), zero without one.
    pub(super) tangent: Vec4,
    pub(super) depth: f32,
    pub(super) material: u32,
    pub(super) object: u32,
}

/// A ray's nearest hit on triangle `triangle` of object `object`, for
/// shading outside the rasterizer (environment maps made by ray casting).
pub(super) struct Hit {
    pub object: usize,
    pub triangle: usize,
    /// The ray: origin, direction and the direction's derivatives along the
    /// image's x and y.
    pub origin: Vec3,
    pub ray: EnvCoord,
    /// Distance along `ray.dir` (not normalised) to the hit.
    pub t: f32,
}
