//! The direct path: visible sub-pixels of unlit, opaque surfaces whose
//! colour is one raster texture (nearest, bilinear, trilinear, aniso or
//! EWA) or a constant are shaded straight from the visibility buffer,
//! eight at a time, without fragment records.
//!
//! For each run of 32 sub-pixels of a row, each triangle seen in it
//! has its interpolation planes re-based to the run's first sub-pixel
//! (f64) with the channel's uv transform folded in (u' Q = m00 U + m01 V +
//! o_u Q, a plane again); then, in f32 lanes, 1/w, uv and the exact
//! derivatives (du/dx = (U_x - u Q_x) / Q, as `raster::interp`), or with
//! `derivatives = "quad"` the 2 x 2 quad's (`RowPlanes::at`), go straight
//! into [`Sampler::sample_row`], four blocks of eight at a time.
//! Everything else (lighting, detail, reflections, layers, procedural
//! sources) takes the general path of `render_tile`; the two agree to
//! about 1e-6 (tests compare them).

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;
use std::mem::MaybeUninit;

use glam::Vec4;

use super::setup::DrawTriangle;
use super::visibility::NONE;
use crate::color::Rgba;
use crate::material::{AlphaMode, Lighting, Material, Source};
use crate::raster::Derivatives;
use crate::scene::Scene;
use crate::surface::DetailKind;
use crate::texture::simd::{QuadRow, RowPlanes, Sampler};
use crate::texture::Filter;

/// How one material is shaded on the direct path.
enum DirectMaterial<'a> {
    /// Its colour everywhere (alpha 1).
    Constant(Vec4),
    /// A raster texture through uv' = M uv + o, times `factor` (alpha 1).
    Texture {
        sampler: Box<Sampler<'a>>,
        m: [f64; 4],
        offset: [f64; 2],
        factor: Vec4,
    },
}

/// The scene's materials that the direct path shades.
pub(super) struct Direct<'a> {
    materials: Vec<Option<DirectMaterial<'a>>>,
    /// The scene's derivative mode.
    derivatives: Derivatives,
}

impl<'a> Direct<'a> {
    /// `None` when no material qualifies.
    pub(super) fn new(scene: &'a Scene) -> Option<Self> {
        let materials: Vec<_> = scene
            .materials
            .iter()
            .map(|m| direct_material(scene, m))
            .collect();
        materials.iter().any(Option::is_some).then_some(Direct {
            materials,
            derivatives: scene.output.derivatives,
        })
    }

    /// Whether triangles of `material` are shaded here.
    #[inline]
    pub(super) fn handles(&self, material: u32) -> bool {
        self.materials[material as usize].is_some()
    }

    /// Shades every sub-pixel of the tile whose visible triangle is handled
    /// here, into `rows` (alpha 1), one row of `sw` sub-pixels each; `id` is
    /// the visibility buffer of the sub-pixels whose first one is (`sx0`,
    /// `sy0`). With `background`, sub-pixels that see nothing get it.
    pub(super) fn shade<'o, O: Sink + 'o>(
        &self,
        triangles: &[DrawTriangle],
        id: &[u32],
        (sx0, sy0, sw): (i64, i64, usize),
        background: Option<Vec4>,
        rows: impl Iterator<Item = &'o mut [O]>,
    ) {
        // Runs start at even columns, as quads do (tiles are 32 wide).
        debug_assert!(sx0 % 2 == 0);
        for (row, (ids, out)) in id.chunks(sw).zip(rows).enumerate() {
            let y = (sy0 + row as i64) as f64 + 0.5;
            let quad = (self.derivatives == Derivatives::Quad).then_some(
                if (sy0 + row as i64).rem_euclid(2) == 0 {
                    QuadRow::Top
                } else {
                    QuadRow::Bottom
                },
            );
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
                            let planes = run_planes(tri, m, offset, (x, y), quad);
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
        // One 16-byte store (field by field took about 3 instructions more
        // a pixel of W1).
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `Rgba` is four f32 in order (repr(C)), as `Vec4`; SSE is
        // part of every x86-64 CPU; the store is unaligned.
        unsafe {
            _mm_storeu_ps(self.as_mut_ptr().cast(), c.into());
        }
        #[cfg(not(target_arch = "x86_64"))]
        self.write(Rgba::from(c));
    }
}

/// Bit l set where `ids[l] == t`, for a run (up to [`RUN`] ids).
#[inline]
fn mask_of(ids: &[u32], t: u32) -> u32 {
    #[cfg(target_arch = "x86_64")]
    if let Ok(run) = <&[u32; RUN]>::try_from(ids) {
        if crate::cpu::avx2_allowed() {
            // SAFETY: the CPU has AVX2 (`avx2_allowed` checked it).
            return unsafe { mask_of_run(run, t) };
        }
    }
    ids.iter()
        .enumerate()
        .fold(0, |m, (l, &u)| m | (u32::from(u == t) << l))
}

/// Bit i set where `ids[i] == t`.
///
/// # Safety
///
/// The CPU must support AVX2; callers check it (`simd_path`, `avx2_allowed`)
/// before dispatching here.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn mask_of_run(ids: &[u32; RUN], t: u32) -> u32 {
    // SAFETY: the caller upholds the contract in `# Safety`.
    unsafe {
        let t = _mm256_set1_epi32(t as i32);
        let mut mask = 0;
        for (b, block) in ids.chunks_exact(8).enumerate() {
            let v = _mm256_loadu_si256(block.as_ptr().cast());
            let eq = _mm256_castsi256_ps(_mm256_cmpeq_epi32(v, t));
            mask |= (_mm256_movemask_ps(eq) as u32) << (8 * b);
        }
        mask
    }
}

/// Sub-pixels a run: four blocks of eight.
const RUN: usize = 32;

/// A triangle's 1/w, u' and v' planes at a run's first sub-pixel (`x`,
/// `y`): (value there, d/dx, d/dy), with u' Q = m00 U + m01 V + o_u Q (v'
/// likewise); `quad` as [`RowPlanes`] has it.
fn run_planes(
    tri: &DrawTriangle,
    m: &[f64; 4],
    offset: &[f64; 2],
    (x, y): (f64, f64),
    quad: Option<QuadRow>,
) -> RowPlanes {
    let p = &tri.planes;
    let (q, u, v) = (&p.q, &p.f[0], &p.f[1]);
    let plane = |a: f64, b: f64, o: f64| {
        [
            (a * u.at(x, y) + b * v.at(x, y) + o * q.at(x, y)) as f32,
            (a * u.a + b * v.a + o * q.a) as f32,
            (a * u.b + b * v.b + o * q.b) as f32,
        ]
    };
    RowPlanes {
        q: [q.at(x, y) as f32, q.a as f32, q.b as f32],
        u: plane(m[0], m[1], offset[0]),
        v: plane(m[2], m[3], offset[1]),
        quad,
    }
}

/// Shades the sub-pixels `lanes` of a run (`out`, up to [`RUN`] long):
/// a whole run in one four-block call, otherwise block by block.
fn run<O: Sink>(sampler: &Sampler, p: &RowPlanes, lanes: u32, factor: Vec4, out: &mut [O]) {
    let finish = |c: Vec4| (c * factor).truncate().extend(1.0);
    if lanes == u32::MAX && out.len() == RUN {
        let mut colours = [[Vec4::ZERO; 8]; 4];
        sampler.sample_row(p, 0, &mut colours);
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
        sampler.sample_row(p, 8 * b, &mut colours);
        for (l, o) in out.iter_mut().enumerate() {
            if mask & (1 << l) != 0 {
                o.set(finish(colours[0][l]));
            }
        }
    }
}

/// The direct form of `m`, when it is unlit and opaque with nothing but a
/// constant or a raster base colour through a filter `Sampler` runs.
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
            let texture = &scene.textures[t];
            // Sat and convolve stay on the general path: they have no lane
            // form to gain from, and were validated on its f64 set-up.
            if matches!(texture.filter().filter, Filter::Sat | Filter::Convolve) {
                return None;
            }
            let sampler = Box::new(texture.sampler());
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
