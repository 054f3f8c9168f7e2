//! Cube maps: six square faces in OpenGL's order and orientation (+x, -x,
//! +y, -y, +z, -z). A direction's face is its major axis; with `sc`, `tc`
//! and `ma` from OpenGL's table, uv = ((sc / |ma| + 1) / 2, (tc / |ma| + 1)
//! / 2), row 0 at t = 0.
//!
//! Filtering is seamless: a bilinear lookup whose 2 x 2 texels reach past
//! a face's edge reads the neighbouring face's texels (each off-face texel
//! centre is carried onto the face its direction points at), on every mip
//! level, so a lookup on an edge is the same from both faces. Each face has
//! its own pyramid (box filter). Anisotropic lookups put their probes along
//! the footprint's major axis on the face's extended plane, so probes that
//! leave the face land on its neighbours.
//!
//! Files hold a cube as a horizontal cross 4N x 3N, the cube unfolded as
//! seen from inside looking towards -z with +y up: middle row -x, -z, +x,
//! +z; +y above -z, -y below it; the other cells black.

use glam::{Vec2, Vec3, Vec4};

use super::dual::{Dir, Dual};
use crate::color::Rgba;
use crate::error::{Error, Result};
use crate::image::Image;
use crate::texture::aniso::probe_weights;
pub(crate) use crate::texture::cube_face::{axes, direction, face_of, locate, texel_index};
use crate::texture::footprint::texel_ellipse;
use crate::texture::{
    level_of_detail, Filter, FilterOptions, LevelBlend, MipFilter, MipMap, WrapMode,
};

/// Face names in storage order.
pub const FACES: [&str; 6] = ["+x", "-x", "+y", "-y", "+z", "-z"];

/// Face and uv of a direction, with the uv derivatives.
pub(crate) fn coord(d: Dir) -> (usize, Dual, Dual) {
    let face = face_of(Vec3::new(d[0].v, d[1].v, d[2].v));
    let (sc, tc, ma) = axes(face, d);
    let s = (sc / ma).offset(1.0).scale(0.5);
    let t = (tc / ma).offset(1.0).scale(0.5);
    (face, s, t)
}

/// Solid angle of the face region [0, s] x [0, t] in face coordinates
/// (sc, tc in [-1, 1]): the integral of (1 + a^2 + b^2)^(-3/2).
fn area_to_origin(a: f64, b: f64) -> f64 {
    (a * b).atan2((a * a + b * b + 1.0).sqrt())
}

/// Solid angle of texel (i, j) of an `n` x `n` face.
pub(crate) fn texel_solid_angle(i: u32, j: u32, n: u32) -> f32 {
    let c = |k: u32| 2.0 * f64::from(k) / f64::from(n) - 1.0;
    let (a0, a1, b0, b1) = (c(i), c(i + 1), c(j), c(j + 1));
    (area_to_origin(a1, b1) - area_to_origin(a0, b1) - area_to_origin(a1, b0)
        + area_to_origin(a0, b0)) as f32
}

/// Where the horizontal cross puts each face (cell column, row) and how a
/// cell position (a right, b down, in [0, 1]) maps to a direction.
const CROSS: [(u32, u32); 6] = [(2, 1), (0, 1), (1, 0), (1, 2), (3, 1), (1, 1)];

fn cross_direction(face: usize, a: f32, b: f32) -> Vec3 {
    let (x, y) = (2.0 * a - 1.0, 1.0 - 2.0 * b);
    match face {
        0 => Vec3::new(1.0, y, x),
        1 => Vec3::new(-1.0, y, -x),
        2 => Vec3::new(x, 1.0, -y),
        3 => Vec3::new(x, -1.0, y),
        4 => Vec3::new(-x, y, 1.0),
        _ => Vec3::new(x, y, -1.0),
    }
}

/// A cube map: six faces of `size` x `size` texels, each with its pyramid.
#[derive(Clone, Debug)]
pub struct CubeMap {
    size: u32,
    /// `levels[k][face]`, row-major, `size >> k` on a side (at least 1).
    levels: Vec<[Vec<Rgba>; 6]>,
    sizes: Vec<u32>,
    options: FilterOptions,
}

/// The filters a cube map offers.
pub const CUBE_FILTERS: [Filter; 4] = [
    Filter::Nearest,
    Filter::Bilinear,
    Filter::Trilinear,
    Filter::Aniso,
];

impl CubeMap {
    /// A cube map from six square faces of one size (OpenGL order), with a
    /// trilinear filter.
    pub fn from_faces(faces: [Image<Rgba>; 6]) -> Result<Self> {
        let n = faces[0].width();
        for (f, img) in faces.iter().enumerate() {
            if img.width() != img.height() || img.width() != n {
                return Err(Error::invalid_environment(
                    "cube map",
                    format!(
                        "face {} is {} x {}; every face must be square and {n} x {n} like face +x",
                        FACES[f],
                        img.width(),
                        img.height()
                    ),
                ));
            }
        }
        let pyramids = faces
            .into_iter()
            .map(|img| MipMap::from_image(img, MipFilter::Box, WrapMode::Clamp.into()))
            .collect::<Result<Vec<_>>>()?;
        let count = pyramids[0].level_count();
        let levels = (0..count)
            .map(|k| std::array::from_fn(|f| pyramids[f].level(k).into_vec()))
            .collect();
        let sizes = (0..count).map(|k| pyramids[0].level_size(k).0).collect();
        Ok(CubeMap {
            size: n,
            levels,
            sizes,
            options: FilterOptions::default(),
        })
    }

    /// Reads the horizontal cross (4N x 3N) of [the module docs](self).
    pub fn from_cross(img: &Image<Rgba>) -> Result<Self> {
        let (w, h) = (img.width(), img.height());
        let n = w / 4;
        if n == 0 || w != 4 * n || h != 3 * n {
            return Err(Error::invalid_environment(
                "cube map",
                format!("a horizontal cross must be 4N x 3N texels (faces N x N); got {w} x {h}"),
            ));
        }
        let faces = std::array::from_fn(|f| {
            Image::from_fn(n, n, |i, j| {
                let uv = crate::texture::texel_centre(i, j, n, n);
                let (cx, cy, a, b) = cross_cell(direction(f, uv), n);
                img.get(cx * n + a, cy * n + b)
            })
            .expect("a face is smaller than the cross")
        });
        CubeMap::from_faces(faces)
    }

    /// The horizontal cross of level 0.
    #[must_use]
    pub fn to_cross(&self) -> Image<Rgba> {
        let n = self.size;
        let mut out = Image::new(4 * n, 3 * n, Rgba::new(0.0, 0.0, 0.0, 1.0))
            .expect("the cross of a valid cube map is within limits");
        for (f, &(cx, cy)) in CROSS.iter().enumerate() {
            for b in 0..n {
                for a in 0..n {
                    let d = cross_direction(
                        f,
                        (a as f32 + 0.5) / n as f32,
                        (b as f32 + 0.5) / n as f32,
                    );
                    let (face, uv) = locate(d);
                    out.set(
                        cx * n + a,
                        cy * n + b,
                        self.texel(face, 0, texel_index(uv.x, n), texel_index(uv.y, n)),
                    );
                }
            }
        }
        out
    }

    /// Texels on a face's side.
    #[must_use]
    pub fn size(&self) -> u32 {
        self.size
    }

    /// Face `f` of level `k` as an image.
    #[must_use]
    pub fn face(&self, f: usize, k: usize) -> Image<Rgba> {
        let k = k.min(self.levels.len() - 1);
        let n = self.sizes[k];
        Image::from_vec(n, n, self.levels[k][f % 6].clone()).expect("stored sizes are consistent")
    }

    /// The filter in use.
    #[must_use]
    pub fn filter(&self) -> FilterOptions {
        self.options
    }

    /// The same map with another filter (nearest, bilinear, trilinear or
    /// aniso).
    pub fn with_filter(mut self, options: FilterOptions) -> Result<Self> {
        if !CUBE_FILTERS.contains(&options.filter) {
            return Err(Error::unknown(
                "cube-map filter",
                options.filter.name(),
                &CUBE_FILTERS.map(Filter::name),
            ));
        }
        self.options = options;
        Ok(self)
    }

    #[inline]
    fn texel(&self, face: usize, k: usize, i: u32, j: u32) -> Rgba {
        let n = self.sizes[k];
        self.levels[k][face][(j * n + i) as usize]
    }

    /// Texel (i, j) of `face` at level `k`, where i and j may be one past
    /// an edge: those come from the neighbouring face. One past a corner
    /// (both off the face) is no texel of the cube: it is the mean of the
    /// other three of the 2 x 2 (the corner texel and its two neighbours
    /// across the edges), as nvdiffrast and the GPUs' seamless filtering
    /// take it.
    #[inline]
    fn fetch(&self, face: usize, k: usize, i: i64, j: i64) -> Vec4 {
        let n = self.sizes[k];
        let inside = |v: i64| (0..i64::from(n)).contains(&v);
        match (inside(i), inside(j)) {
            (true, true) => return self.texel(face, k, i as u32, j as u32).to_vec4(),
            (false, false) => {
                let (ci, cj) = (i.clamp(0, i64::from(n) - 1), j.clamp(0, i64::from(n) - 1));
                return (self.fetch(face, k, ci, cj)
                    + self.fetch(face, k, ci, j)
                    + self.fetch(face, k, i, cj))
                    * (1.0 / 3.0);
            }
            _ => {}
        }
        let uv = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
        let (f, uv) = locate(direction(face, uv));
        self.texel(f, k, texel_index(uv.x, n), texel_index(uv.y, n))
            .to_vec4()
    }

    /// Seamless bilinear lookup of face uv on level `k`.
    fn bilinear(&self, face: usize, uv: Vec2, k: usize) -> Vec4 {
        let n = self.sizes[k] as f32;
        let (x, y) = (uv.x * n - 0.5, uv.y * n - 0.5);
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (i, j) = (x0 as i64, y0 as i64);
        let top = self.fetch(face, k, i, j) * (1.0 - fx) + self.fetch(face, k, i + 1, j) * fx;
        let bottom =
            self.fetch(face, k, i, j + 1) * (1.0 - fx) + self.fetch(face, k, i + 1, j + 1) * fx;
        top * (1.0 - fy) + bottom * fy
    }

    /// Trilinear lookup at level of detail `d` (level 0 below 0).
    fn trilinear(&self, face: usize, uv: Vec2, d: f32) -> Vec4 {
        let last = self.levels.len() - 1;
        if d.is_nan() || d <= 0.0 {
            return self.bilinear(face, uv, 0);
        }
        let k = d.floor() as usize;
        if k >= last {
            return self.bilinear(face, uv, last);
        }
        let t = d - d.floor();
        self.bilinear(face, uv, k) * (1.0 - t) + self.bilinear(face, uv, k + 1) * t
    }

    /// A lookup of uv on `face` at mip level `level`, as GLSL's
    /// `textureLod` on a seamless cube map: [`LevelBlend::Linear`] blends
    /// the two levels around it (level 0 at or below 0 and for NaN, the last
    /// beyond it), [`LevelBlend::Floor`] reads level floor(level)
    /// bilinearly. uv is clamped to the face.
    #[must_use]
    pub fn lookup_level(&self, face: usize, uv: Vec2, level: f32, blend: LevelBlend) -> Vec4 {
        let (face, uv) = (face % 6, uv.clamp(Vec2::ZERO, Vec2::ONE));
        match blend {
            LevelBlend::Linear => self.trilinear(face, uv, level),
            LevelBlend::Floor => {
                let k = if level > 0.0 { level as usize } else { 0 };
                self.bilinear(face, uv, k.min(self.levels.len() - 1))
            }
        }
    }

    /// Level 0's texel under uv on `face` (uv clamped to the face).
    #[must_use]
    pub fn nearest(&self, face: usize, uv: Vec2) -> Vec4 {
        let (n, uv) = (self.size, uv.clamp(Vec2::ZERO, Vec2::ONE));
        self.texel(face % 6, 0, texel_index(uv.x, n), texel_index(uv.y, n))
            .to_vec4()
    }

    /// The filtered lookup of a face coordinate with its uv derivatives.
    pub(crate) fn lookup(&self, face: usize, uv: Vec2, dx: Vec2, dy: Vec2) -> Vec4 {
        let n = self.size;
        let size = Vec2::splat(n as f32);
        let uv = uv.clamp(Vec2::ZERO, Vec2::ONE);
        let o = self.options;
        match o.filter {
            Filter::Nearest => self.nearest(face, uv),
            Filter::Bilinear => self.bilinear(face, uv, 0),
            Filter::Aniso => {
                let Some(e) = texel_ellipse(dx, dy, size, 1.0, f32::from(o.max_aniso)) else {
                    return self.trilinear(face, uv, f32::INFINITY);
                };
                let d = crate::texture::filter::log2(e.minor);
                let count = if e.ratio().is_finite() {
                    (e.ratio().ceil() as usize).clamp(1, usize::from(o.max_aniso))
                } else {
                    1
                };
                if count == 1 {
                    return self.trilinear(face, uv, d);
                }
                let axis = e.major_dir * e.major / size;
                probe_weights(count)
                    .iter()
                    .enumerate()
                    .map(|(k, w)| {
                        let t = (k as f32 + 0.5) / count as f32 - 0.5;
                        let (f, p) = locate(direction(face, uv + axis * t));
                        self.trilinear(f, p, d) * *w
                    })
                    .sum()
            }
            _ => self.trilinear(face, uv, level_of_detail(dx, dy, size, o.lod)),
        }
    }
}

/// The cross cell (column, row) and texel in it that show direction `d`.
fn cross_cell(d: Vec3, n: u32) -> (u32, u32, u32, u32) {
    let face = face_of(d);
    let (cx, cy) = CROSS[face];
    // Invert cross_direction on this face: find (x, y) in [-1, 1].
    let d = d / d.abs().max_element();
    let (x, y) = match face {
        0 => (d.z, d.y),
        1 => (-d.z, d.y),
        2 => (d.x, -d.z),
        3 => (d.x, d.z),
        4 => (-d.x, d.y),
        _ => (d.x, d.y),
    };
    let (a, b) = ((x + 1.0) * 0.5, (1.0 - y) * 0.5);
    (cx, cy, texel_index(a, n), texel_index(b, n))
}
