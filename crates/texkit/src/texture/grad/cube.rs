//! Gradients of cube-map lookups (nvdiffrast's `boundary_mode='cube'`,
//! texkit's seamless cube sampling, `envmap/cube.rs`): a direction's face
//! is its major axis and uv = ((sc / ma + 1) / 2, (tc / ma + 1) / 2) by
//! OpenGL's table; the face's uv derivatives are the projection's chain
//! rule applied to the direction's derivatives; then the 2D filters
//! (nearest, bilinear, mip-nearest, mip-linear) on the face, whose taps past
//! an edge read the neighbouring face (each off-face texel centre carried
//! onto the face its direction points at) and past a corner the mean of the
//! three texels there (so the corner rule's adjoint gives each a third).
//!
//! The projection is written once in `Dual`s of the direction and its
//! two derivative vectors (nine numbers), so the 2D gradients with respect
//! to uv and the face's uv_da become gradients with respect to the
//! direction (through uv and, for the level of detail, through the face's
//! derivatives, which depend on it) and to the direction's derivatives.
//! The face is piecewise constant: at a face's edge the derivative is that
//! of the face the direction is on (ties go to x, then y).
//!
//! [`Levels::cube`] holds each level's six faces stacked top to bottom in
//! OpenGL's order (+x, -x, +y, -y, +z, -z): N x 6N texels.

use super::accumulate::{accumulate, check_dy, forward};
use super::bilinear::Texels;
use super::dual::{Dual, Dual2, Param};
use super::{GradFilter, GradOptions, Level, Levels, Lookup};
use crate::error::{Error, Result};
use crate::texture::cube_face::{axes, direction, face_of, locate, texel_index};

/// Cube-map lookups: directions (need not be unit), optionally their
/// derivatives as nvdiffrast's `uv_da` for cubes (dx/dX, dx/dY, dy/dX,
/// dy/dY, dz/dX, dz/dY), and a level-of-detail bias.
#[derive(Clone, Copy, Debug)]
pub struct CubeLookups<'a> {
    /// Directions.
    pub dir: &'a [[f32; 3]],
    /// Their screen-space derivatives.
    pub uv_da: Option<&'a [[f32; 6]]>,
    /// Level-of-detail biases, in levels.
    pub bias: Option<&'a [f32]>,
}

/// The gradients of `<dy, lookups>` of cube-map lookups.
#[derive(Clone, Debug, PartialEq)]
pub struct CubeGradients {
    /// Per level, the gradient of each texel (the faces stacked).
    pub levels: Vec<Vec<f32>>,
    /// Per lookup, the gradient of the direction (None for nearest).
    pub dir: Option<Vec<[f32; 3]>>,
    /// Per lookup, the gradient of the derivatives (mip-mapped filters,
    /// when given), in `uv_da`'s order.
    pub uv_da: Option<Vec<[f32; 6]>>,
    /// Per lookup, the gradient of the bias (mip-mapped filters, when
    /// given).
    pub bias: Option<Vec<f32>>,
}

impl<'a> Levels<'a> {
    /// A cube map's levels: level k is the six faces (n_k x n_k texels of
    /// `channels` each) stacked, n_k x 6 n_k, n_(k+1) = max(n_k / 2, 1).
    pub fn cube(channels: usize, levels: Vec<Level<'a>>) -> Result<Self> {
        let Some(first) = levels.first() else {
            return Err(Error::invalid("cube map", "it has no levels"));
        };
        let mut n = first.width;
        for (k, l) in levels.iter().enumerate() {
            let want = n as usize * n as usize * 6 * channels;
            if (l.width, l.height) != (n, 6 * n) || l.texels.len() != want || n == 0 {
                return Err(Error::invalid(
                    "cube map",
                    format!(
                        "level {k} is {} x {} with {} values; expected six {n} x {n} faces stacked ({n} x {}, {want} values)",
                        l.width,
                        l.height,
                        l.texels.len(),
                        6 * n
                    ),
                ));
            }
            if n == 1 && k + 1 < levels.len() {
                return Err(Error::invalid(
                    "cube map",
                    format!(
                        "{} levels; a face of {} texels has {}",
                        levels.len(),
                        first.width,
                        k + 1
                    ),
                ));
            }
            n = (n / 2).max(1);
        }
        if channels == 0 {
            return Err(Error::invalid("cube map", "it has no channels"));
        }
        Ok(Levels {
            channels,
            levels,
            cube: true,
        })
    }
}

/// The texels behind texel index (i, j) of `face` on a level of `n` x `n`
/// faces (stacked rows): inside, the face's own; one past an edge, the
/// neighbouring face's; past a corner, the three around it, a third each
/// (as `CubeMap::fetch`).
pub(super) fn resolve(face: usize, n: u32, i: i32, j: i32) -> Texels {
    let inside = |v: i32| (0..n as i32).contains(&v);
    let on = |f: usize, x: u32, y: u32| (x, f as u32 * n + y);
    let off = |i: i32, j: i32| {
        let uv = glam::Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
        let (f, uv) = locate(direction(face, uv));
        on(f, texel_index(uv.x, n), texel_index(uv.y, n))
    };
    match (inside(i), inside(j)) {
        (true, true) => {
            let (x, y) = on(face, i as u32, j as u32);
            Texels::one(x, y)
        }
        (false, false) => {
            let (ci, cj) = (i.clamp(0, n as i32 - 1), j.clamp(0, n as i32 - 1));
            let third = 1.0 / 3.0;
            let (a, b, c) = (on(face, ci as u32, cj as u32), off(ci, j), off(i, cj));
            Texels {
                at: [(a.0, a.1, third), (b.0, b.1, third), (c.0, c.1, third)],
                len: 3,
            }
        }
        _ => {
            let (x, y) = off(i, j);
            Texels::one(x, y)
        }
    }
}

/// A direction and its derivative vectors: nine variables.
type D9 = Dual<9>;

/// A lookup's face and its projection: uv and the face's uv derivatives
/// (du/dX, du/dY, dv/dX, dv/dY), each with its derivatives with respect
/// to the direction (variables 0-2) and its derivatives along X (3-5) and
/// Y (6-8).
struct Projection {
    face: usize,
    /// u, v, du/dX, du/dY, dv/dX, dv/dY.
    out: [D9; 6],
}

/// The projection of lookup `i`, or None for a zero or non-finite
/// direction (the forward pass reads zero there).
fn project(lk: &CubeLookups, i: usize) -> Option<Projection> {
    let d = lk.dir[i];
    let len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    if !(len2 > 0.0 && len2.is_finite()) {
        return None;
    }
    let fin = |x: f32| if x.is_finite() { x } else { 0.0 };
    let da = lk.uv_da.map_or([0.0; 6], |a| a[i].map(fin));
    let face = face_of(glam::Vec3::from_array(d));
    let v = |k: usize, x: f32| D9::nth(x, k);
    let dir = [v(0, d[0]), v(1, d[1]), v(2, d[2])];
    let dx = [v(3, da[0]), v(4, da[2]), v(5, da[4])];
    let dy = [v(6, da[1]), v(7, da[3]), v(8, da[5])];
    let (sc, tc, ma) = axes(face, dir);
    let (scx, tcx, max) = axes(face, dx);
    let (scy, tcy, may) = axes(face, dy);
    let ma2 = ma * ma;
    // d(c / ma) = (dc ma - c dma) / ma^2, halved into uv.
    let der = |c: D9, dc: D9, dma: D9| (dc * ma - c * dma) / ma2 * 0.5;
    Some(Projection {
        face,
        out: [
            (sc / ma + 1.0) * 0.5,
            (tc / ma + 1.0) * 0.5,
            der(sc, scx, max),
            der(sc, scy, may),
            der(tc, tcx, max),
            der(tc, tcy, may),
        ],
    })
}

/// The 2D lookup on the projection's face.
fn face_lookup<'o>(p: &Projection, bias: f32, has_da: bool, opts: &'o GradOptions) -> Lookup<'o> {
    let [u, v, ux, uy, vx, vy] = p.out.map(|o| o.v);
    Lookup {
        uv: Dual2::new(
            Dual::var(u.clamp(0.0, 1.0), Param::U),
            Dual::var(v.clamp(0.0, 1.0), Param::V),
        ),
        dx: Dual2::new(Dual::var(ux, Param::DuDx), Dual::var(vx, Param::DvDx)),
        dy: Dual2::new(Dual::var(uy, Param::DuDy), Dual::var(vy, Param::DvDy)),
        bias: Dual::var(bias, Param::Bias),
        has_da,
        face: Some(p.face),
        opts,
    }
}

fn check(levels: &Levels, lk: &CubeLookups, opts: &GradOptions) -> Result<Vec<(u32, u32)>> {
    if !levels.cube {
        return Err(Error::invalid(
            "cube map",
            "its levels were not made by Levels::cube",
        ));
    }
    if matches!(opts.filter, GradFilter::Aniso | GradFilter::Ewa) {
        return Err(Error::invalid_filter(
            "filter",
            format!("'{}' has no cube map form; expected one of: nearest, bilinear, mip-nearest, mip-linear", opts.filter),
        ));
    }
    let n = lk.dir.len();
    if lk.uv_da.is_some_and(|d| d.len() != n) || lk.bias.is_some_and(|b| b.len() != n) {
        return Err(Error::invalid(
            "uv_da",
            format!("{n} directions need {n} rows of uv_da and of mip_level_bias"),
        ));
    }
    let mut count = if opts.filter.mip_mapped() {
        levels.levels().len()
    } else {
        1
    };
    if let Some(m) = opts.max_level {
        count = count.min(m as usize + 1);
    }
    Ok(levels.levels()[..count]
        .iter()
        .map(|l| (l.width, l.height))
        .collect())
}

/// The stacked sizes as the 2D filters see one face: (n, n) for the level
/// of detail, but the stored level's (n, 6n) for addressing. The 2D taps
/// take the first from `sizes[0]` and the stored width as the face size.
fn face_sizes(sizes: &[(u32, u32)]) -> Vec<(u32, u32)> {
    sizes.iter().map(|&(w, _)| (w, w)).collect()
}

/// Cube-map lookups as their taps sum them (`channels` values a lookup).
pub fn cube_forward(levels: &Levels, lk: &CubeLookups, opts: &GradOptions) -> Result<Vec<f32>> {
    let sizes = face_sizes(&check(levels, lk, opts)?);
    let bias = |i: usize| lk.bias.map_or(0.0, |b| b[i]);
    Ok(forward(levels, &sizes, lk.dir.len(), |i| {
        project(lk, i).map(|p| face_lookup(&p, bias(i), lk.uv_da.is_some(), opts))
    }))
}

/// The gradients of sum(dy * lookups) of cube-map lookups with respect to
/// every level's texels and to each lookup's direction, derivatives and
/// bias. Bit-identical on any number of threads.
pub fn cube_grad(
    levels: &Levels,
    lk: &CubeLookups,
    dy: &[f32],
    opts: &GradOptions,
) -> Result<CubeGradients> {
    let sizes = face_sizes(&check(levels, lk, opts)?);
    let n = lk.dir.len();
    check_dy(levels, n, dy)?;
    let bias = |i: usize| lk.bias.map_or(0.0, |b| b[i]);
    let has_da = lk.uv_da.is_some();
    let (grads, params) = accumulate(
        levels,
        &sizes,
        n,
        dy,
        |i| project(lk, i).map(|p| face_lookup(&p, bias(i), has_da, opts)),
        |_| {},
    );
    // The face's gradients (uv, its derivatives) through the projection.
    let nine: Vec<[f32; 9]> = params
        .iter()
        .enumerate()
        .map(|(i, g)| {
            project(lk, i).map_or([0.0; 9], |p| {
                std::array::from_fn(|k| p.out.iter().zip(g).map(|(o, g)| o.d[k] * g).sum())
            })
        })
        .collect();
    let mipped = opts.filter.mip_mapped();
    Ok(CubeGradients {
        levels: grads,
        dir: (opts.filter != GradFilter::Nearest)
            .then(|| nine.iter().map(|g| [g[0], g[1], g[2]]).collect()),
        uv_da: (has_da && mipped).then(|| {
            nine.iter()
                .map(|g| [g[3], g[6], g[4], g[7], g[5], g[8]])
                .collect()
        }),
        bias: (lk.bias.is_some() && mipped).then(|| params.iter().map(|p| p[6]).collect()),
    })
}

/// The texels one cube lookup reads (level, x, y), in order: where they
/// stay the same, the lookup is smooth (tests compare central differences
/// only there).
#[cfg(test)]
pub(super) fn tap_set(
    levels: &Levels,
    lk: &CubeLookups,
    opts: &GradOptions,
) -> Vec<(usize, u32, u32)> {
    let sizes = face_sizes(&check(levels, lk, opts).unwrap());
    let mut set = super::tests::TapSet(Vec::new());
    if let Some(p) = project(lk, 0) {
        let l = face_lookup(&p, lk.bias.map_or(0.0, |b| b[0]), lk.uv_da.is_some(), opts);
        super::taps(&sizes, &l, &mut set);
    }
    set.0
}
