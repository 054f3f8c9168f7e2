//! The direct path: visible sub-pixels of unlit, opaque surfaces whose
//! colour is one raster texture (nearest, bilinear, trilinear, aniso or
//! EWA) or a constant are shaded straight from the visibility buffer,
//! eight at a time, without fragment records.
//!
//! For each run of 32 sub-pixels of a row, each triangle seen in it
//! has its interpolation planes re-based to the run's first sub-pixel
//! (f64) with the channel's uv transform folded in (u' Q = m00 U + m01 V +
//! o_u Q, a plane again); then, in f32 lanes, 1/w, uv and the exact
//! derivatives (du/dx = (U_x - u Q_x) / Q, as `raster::interp`) go straight
//! into [`DirectSampler::sample`], four blocks of eight at a time. Everything else (lighting, detail,
//! reflections, layers, procedural sources) takes the general path of
//! `render_tile`; the two agree to about 1e-6 (tests compare them).

use std::arch::x86_64::*;
use std::mem::MaybeUninit;

use glam::Vec4;

use super::{DrawTriangle, NONE};
use crate::color::Rgba;
use crate::scene::{AlphaMode, Lighting, Material, Scene, Source};
use crate::surface::DetailKind;
use crate::texture::direct::{Coords8, DirectSampler};

/// How one material is shaded on the direct path.
enum DirectMaterial<'a> {
    /// Its colour everywhere (alpha 1).
    Constant(Vec4),
    /// A raster texture through uv' = M uv + o, times `factor` (alpha 1).
    Texture {
        sampler: DirectSampler<'a>,
        m: [f64; 4],
        offset: [f64; 2],
        factor: Vec4,
    },
}

/// The scene's materials that the direct path shades.
pub(super) struct Direct<'a> {
    materials: Vec<Option<DirectMaterial<'a>>>,
}

impl<'a> Direct<'a> {
    /// `None` when no material qualifies (or the CPU lacks AVX2 and FMA).
    pub fn new(scene: &'a Scene) -> Option<Self> {
        let materials: Vec<_> = scene
            .materials
            .iter()
            .map(|m| direct_material(scene, m))
            .collect();
        materials
            .iter()
            .any(Option::is_some)
            .then_some(Direct { materials })
    }

    /// Whether triangles of `material` are shaded here.
    #[inline]
    pub fn handles(&self, material: u32) -> bool {
        self.materials[material as usize].is_some()
    }

    /// Shades every sub-pixel of the tile whose visible triangle is handled
    /// here, into `rows` (alpha 1), one row of `sw` sub-pixels each; `id` is
    /// the visibility buffer of the sub-pixels whose first one is (`sx0`,
    /// `sy0`). With `background`, sub-pixels that see nothing get it.
    pub fn shade<'o, O: Sink + 'o>(
        &self,
        triangles: &[DrawTriangle],
        id: &[u32],
        (sx0, sy0, sw): (i64, i64, usize),
        background: Option<Vec4>,
        rows: impl Iterator<Item = &'o mut [O]>,
    ) {
        for (row, (ids, out)) in id.chunks(sw).zip(rows).enumerate() {
            let y = (sy0 + row as i64) as f64 + 0.5;
            for (c, (ids, out)) in ids
                .chunks(RUN)
                .zip(out[..ids.len()].chunks_mut(RUN))
                .enumerate()
            {
                let x = (sx0 + (c * RUN) as i64) as f64 + 0.5;
                let full = u32::MAX >> (RUN - ids.len());
                if let Some(b) = background {
                    let mut none = mask_of(ids, NONE);
                    if none == full {
                        // Runs of sky: no triangle to look up.
                        for o in out.iter_mut() {
                            o.set(b);
                        }
                        continue;
                    }
                    while none != 0 {
                        out[none.trailing_zeros() as usize].set(b);
                        none &= none - 1;
                    }
                }
                // Most runs see one triangle: one lookup of its material.
                let handled = |t: u32| t != NONE && self.handles(triangles[t as usize].material);
                let mut todo: u32 = if mask_of(ids, ids[0]) == full {
                    if handled(ids[0]) {
                        full
                    } else {
                        0
                    }
                } else {
                    let mut todo = 0;
                    for (l, &t) in ids.iter().enumerate() {
                        todo |= u32::from(handled(t)) << l;
                    }
                    todo
                };
                while todo != 0 {
                    let t = ids[todo.trailing_zeros() as usize];
                    let lanes = mask_of(ids, t);
                    todo &= !lanes;
                    let tri = &triangles[t as usize];
                    match self.materials[tri.material as usize].as_ref() {
                        Some(DirectMaterial::Constant(colour)) => {
                            for (l, o) in out.iter_mut().enumerate() {
                                if lanes & (1 << l) != 0 {
                                    o.set(*colour);
                                }
                            }
                        }
                        Some(DirectMaterial::Texture {
                            sampler,
                            m,
                            offset,
                            factor,
                        }) => {
                            let planes = RunPlanes::new(tri, m, offset, x, y);
                            run(sampler, &planes, lanes, *factor, out);
                        }
                        None => unreachable!("handled above"),
                    }
                }
            }
        }
    }
}

/// Where [`Direct::shade`] puts a colour: a tile's sample buffer, or
/// straight into the image.
pub(super) trait Sink {
    fn set(&mut self, c: Vec4);
}

impl Sink for Vec4 {
    #[inline(always)]
    fn set(&mut self, c: Vec4) {
        *self = c;
    }
}

impl Sink for MaybeUninit<Rgba> {
    #[inline(always)]
    fn set(&mut self, c: Vec4) {
        // SAFETY: `Rgba` is four f32 in order (repr(C)), as `Vec4`: one store.
        unsafe { _mm_storeu_ps(self.as_mut_ptr().cast(), c.into()) };
    }
}

/// Bit l set where `ids[l] == t`, for a run (up to [`RUN`] ids).
#[inline]
fn mask_of(ids: &[u32], t: u32) -> u32 {
    if let Ok(run) = <&[u32; RUN]>::try_from(ids) {
        // SAFETY: the direct path exists only with AVX2 (`DirectSampler::new`).
        return unsafe { mask_of_run(run, t) };
    }
    ids.iter()
        .enumerate()
        .fold(0, |m, (l, &u)| m | (u32::from(u == t) << l))
}

#[target_feature(enable = "avx2")]
unsafe fn mask_of_run(ids: &[u32; RUN], t: u32) -> u32 {
    let t = _mm256_set1_epi32(t as i32);
    let mut mask = 0;
    for (b, block) in ids.chunks_exact(8).enumerate() {
        let v = _mm256_loadu_si256(block.as_ptr().cast());
        let eq = _mm256_castsi256_ps(_mm256_cmpeq_epi32(v, t));
        mask |= (_mm256_movemask_ps(eq) as u32) << (8 * b);
    }
    mask
}

/// Sub-pixels a run: four blocks of eight.
const RUN: usize = 32;

/// A triangle's 1/w, u' and v' planes at a run's first sub-pixel: (value
/// there, d/dx, d/dy), with u' Q = m00 U + m01 V + o_u Q (v' likewise).
struct RunPlanes {
    q: [f32; 3],
    u: [f32; 3],
    v: [f32; 3],
}

impl RunPlanes {
    fn new(tri: &DrawTriangle, m: &[f64; 4], offset: &[f64; 2], x: f64, y: f64) -> Self {
        let p = &tri.planes;
        let (q, u, v) = (&p.q, &p.f[0], &p.f[1]);
        let plane = |a: f64, b: f64, o: f64| {
            [
                (a * u.at(x, y) + b * v.at(x, y) + o * q.at(x, y)) as f32,
                (a * u.a + b * v.a + o * q.a) as f32,
                (a * u.b + b * v.b + o * q.b) as f32,
            ]
        };
        RunPlanes {
            q: [q.at(x, y) as f32, q.a as f32, q.b as f32],
            u: plane(m[0], m[1], offset[0]),
            v: plane(m[2], m[3], offset[1]),
        }
    }
}

/// Shades the sub-pixels `lanes` of a run (`out`, up to [`RUN`] long):
/// a whole run in one four-block call, otherwise block by block.
fn run<O: Sink>(sampler: &DirectSampler, p: &RunPlanes, lanes: u32, factor: Vec4, out: &mut [O]) {
    let finish = |c: Vec4| (c * factor).truncate().extend(1.0);
    if lanes == u32::MAX && out.len() == RUN {
        let mut colours = [[Vec4::ZERO; 8]; 4];
        // SAFETY: samplers exist only with AVX2 and FMA.
        unsafe { blocks(sampler, p, 0, &mut colours) };
        for (o, c) in out.iter_mut().zip(colours.as_flattened()) {
            o.set(finish(*c));
        }
        return;
    }
    for (b, out) in out.chunks_mut(8).enumerate() {
        let mask = (lanes >> (8 * b)) & 0xff;
        if mask == 0 {
            continue;
        }
        let mut colours = [[Vec4::ZERO; 8]];
        // SAFETY: as above.
        unsafe { blocks(sampler, p, 8 * b, &mut colours) };
        for (l, o) in out.iter_mut().enumerate() {
            if mask & (1 << l) != 0 {
                o.set(finish(colours[0][l]));
            }
        }
    }
}

/// uv and derivatives of `N` blocks of eight sub-pixels along a row, the
/// first one `first` sub-pixels after the run's start; then the lookups.
#[target_feature(enable = "avx2,fma")]
unsafe fn blocks<const N: usize>(
    sampler: &DirectSampler,
    p: &RunPlanes,
    first: usize,
    out: &mut [[Vec4; 8]; N],
) {
    let step = _mm256_setr_ps(0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0);
    let coords: [Coords8; N] = std::array::from_fn(|b| {
        let dx = _mm256_add_ps(step, _mm256_set1_ps((first + 8 * b) as f32));
        let along = |f: [f32; 3]| {
            _mm256_add_ps(
                _mm256_set1_ps(f[0]),
                _mm256_mul_ps(dx, _mm256_set1_ps(f[1])),
            )
        };
        let r = _mm256_div_ps(_mm256_set1_ps(1.0), along(p.q));
        let (u, v) = (_mm256_mul_ps(along(p.u), r), _mm256_mul_ps(along(p.v), r));
        // d(F / Q) = (dF - (F / Q) dQ) / Q
        let d = |f: __m256, fd: f32, qd: f32| {
            _mm256_mul_ps(
                _mm256_sub_ps(_mm256_set1_ps(fd), _mm256_mul_ps(f, _mm256_set1_ps(qd))),
                r,
            )
        };
        Coords8 {
            u,
            v,
            dudx: d(u, p.u[1], p.q[1]),
            dvdx: d(v, p.v[1], p.q[1]),
            dudy: d(u, p.u[2], p.q[2]),
            dvdy: d(v, p.v[2], p.q[2]),
        }
    });
    sampler.sample(&coords, out);
}

/// The direct form of `m`, when it is unlit and opaque with nothing but a
/// constant or a raster base colour through a filter `DirectSampler` runs.
fn direct_material<'a>(scene: &'a Scene, m: &Material) -> Option<DirectMaterial<'a>> {
    let plain = m.lighting == Lighting::Unlit
        && m.alpha_mode == AlphaMode::Opaque
        && m.emission.constant_value() == Some(Vec4::ZERO)
        && m.reflect.is_none()
        && m.diffuse_env.is_none()
        && m.detail.kind == DetailKind::None;
    if !plain {
        return None;
    }
    let base = &m.base_color;
    match base.source {
        Source::Constant(c) => Some(DirectMaterial::Constant(
            (c * base.factor).truncate().extend(1.0),
        )),
        Source::Texture(t) => {
            let sampler = DirectSampler::new(&scene.textures[t])?;
            let tr = &base.transform;
            let (c0, c1) = (tr.linear(glam::Vec2::X), tr.linear(glam::Vec2::Y));
            Some(DirectMaterial::Texture {
                sampler,
                m: [c0.x, c1.x, c0.y, c1.y].map(f64::from),
                offset: [tr.offset.x, tr.offset.y].map(f64::from),
                factor: base.factor,
            })
        }
        _ => None,
    }
}
