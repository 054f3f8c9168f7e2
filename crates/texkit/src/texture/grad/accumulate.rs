//! The two passes behind [`texture_grad`], and [`texture_forward`], the
//! function it differentiates.
//!
//! Deterministic without atomics: lookups are processed in rounds of
//! [`ROUND`], each split into chunks of [`CHUNK`] run in parallel. A chunk
//! computes its lookups' parameter gradients (each lookup's own, so no
//! sharing) and lists its texel taps (texel, lookup, weight) by the band of
//! rows they fall in. Then every band of every level, in parallel, adds the
//! taps of its rows chunk by chunk, in order. So each texel's gradient is
//! the sum over lookups in their order, on any number of threads: the same
//! bits as one thread. The cost over a plain scatter is writing and reading
//! 12 bytes a tap (docs/PERFORMANCE.md).

use rayon::prelude::*;

use super::dual::{Dual, PARAMS};
use super::{check, lookup, taps, GradOptions, Gradients, Level, Levels, Lookups, Sink};
use crate::error::{Error, Result};

/// Lookups a parallel task handles.
const CHUNK: usize = 1024;
/// Lookups whose taps are held at once (bounds the tap lists' memory).
const ROUND: usize = 64 * CHUNK;

/// One texel tap of one lookup: the texel's index in its level, the lookup
/// and the weight.
#[derive(Clone, Copy)]
struct BandTap {
    texel: u32,
    lookup: u32,
    w: f32,
}

/// Which band of rows each level's rows fall in.
struct Bands {
    /// Rows a band, per level.
    rows: Vec<u32>,
    /// Index of each level's first band.
    first: Vec<usize>,
    count: usize,
}

impl Bands {
    fn new(sizes: &[(u32, u32)]) -> Bands {
        // More bands than threads, so the band pass balances; the count
        // does not change any result.
        let per_level = 4 * rayon::current_num_threads() as u32;
        let (mut rows, mut first, mut count) = (Vec::new(), Vec::new(), 0);
        for &(_, h) in sizes {
            let r = h.div_ceil(per_level.min(h));
            first.push(count);
            rows.push(r);
            count += h.div_ceil(r) as usize;
        }
        Bands { rows, first, count }
    }

    #[inline(always)]
    fn of(&self, level: usize, y: u32) -> usize {
        self.first[level] + (y / self.rows[level]) as usize
    }
}

/// The levels the filter reads: level 0, or up to `max_level`.
fn sizes(levels: &Levels, opts: &GradOptions) -> Vec<(u32, u32)> {
    let mut n = if opts.filter.mip_mapped() {
        levels.levels().len()
    } else {
        1
    };
    if let Some(m) = opts.max_level {
        n = n.min(m as usize + 1);
    }
    levels.levels()[..n]
        .iter()
        .map(|l| (l.width, l.height))
        .collect()
}

/// The texel (x, y) of a level, `c` channels.
#[inline(always)]
fn texel<'a>(l: &Level<'a>, c: usize, x: u32, y: u32) -> &'a [f32] {
    &l.texels[(y as usize * l.width as usize + x as usize) * c..][..c]
}

/// Gathers one lookup's parameter gradient and lists its texel taps.
struct GradSink<'a, 'b> {
    levels: &'a [Level<'a>],
    c: usize,
    dy: &'a [f32],
    lookup: u32,
    params: [f32; PARAMS],
    bands: &'a Bands,
    lists: &'b mut [Vec<BandTap>],
}

impl Sink for GradSink<'_, '_> {
    #[inline(always)]
    fn tap(&mut self, level: usize, x: u32, y: u32, w: &Dual) {
        let l = &self.levels[level];
        let t = texel(l, self.c, x, y);
        let g: f32 = self.dy.iter().zip(t).map(|(a, b)| a * b).sum();
        for (p, d) in self.params.iter_mut().zip(&w.d) {
            *p += d * g;
        }
        if w.v != 0.0 {
            self.lists[self.bands.of(level, y)].push(BandTap {
                texel: y * l.width + x,
                lookup: self.lookup,
                w: w.v,
            });
        }
    }
}

/// Sums one lookup's taps into its result.
struct ValueSink<'a> {
    levels: &'a [Level<'a>],
    c: usize,
    out: &'a mut [f32],
}

impl Sink for ValueSink<'_> {
    #[inline(always)]
    fn tap(&mut self, level: usize, x: u32, y: u32, w: &Dual) {
        let t = texel(&self.levels[level], self.c, x, y);
        for (o, v) in self.out.iter_mut().zip(t) {
            *o += w.v * v;
        }
    }
}

/// The lookups' results as the taps of [`texture_grad`] give them
/// (`channels` values a lookup): the function whose gradient it computes.
/// It agrees with the forward filters (`Texture2D::sample`, texkit's
/// `texture()`) to rounding; with the options' analytic EWA weights, it is
/// EWA without the weight table.
pub fn texture_forward(levels: &Levels, lk: &Lookups, opts: &GradOptions) -> Result<Vec<f32>> {
    check(levels, lk, opts)?;
    let c = levels.channels();
    let sizes = sizes(levels, opts);
    let mut out = vec![0f32; lk.uv.len() * c];
    out.par_chunks_mut(CHUNK * c)
        .enumerate()
        .for_each(|(k, o)| {
            for (j, r) in o.chunks_exact_mut(c).enumerate() {
                if let Some(l) = lookup(lk, k * CHUNK + j, opts) {
                    let mut sink = ValueSink {
                        levels: levels.levels(),
                        c,
                        out: r,
                    };
                    taps(&sizes, &l, &mut sink);
                }
            }
        });
    Ok(out)
}

/// The gradients of sum(dy * lookups) with respect to every level's
/// texels and to each lookup parameter given (`dy`: `channels` values a
/// lookup). Bit-identical on any number of threads.
pub fn texture_grad(
    levels: &Levels,
    lk: &Lookups,
    dy: &[f32],
    opts: &GradOptions,
) -> Result<Gradients> {
    check(levels, lk, opts)?;
    let (c, n) = (levels.channels(), lk.uv.len());
    if dy.len() != n * c {
        return Err(Error::invalid(
            "dy",
            format!(
                "it holds {} values; {n} lookups of {c} channels are {}",
                dy.len(),
                n * c
            ),
        ));
    }
    if u32::try_from(n).is_err() {
        return Err(Error::invalid(
            "uv",
            format!("{n} lookups; at most {} a call", u32::MAX),
        ));
    }
    let sizes = sizes(levels, opts);
    let bands = Bands::new(&sizes);
    let mut grads: Vec<Vec<f32>> = levels
        .levels()
        .iter()
        .map(|l| vec![0f32; l.texels.len()])
        .collect();
    let mut params = vec![[0f32; PARAMS]; n];
    for start in (0..n).step_by(ROUND) {
        let end = (start + ROUND).min(n);
        // Pass 1: parameter gradients and tap lists, a chunk a task.
        let lists: Vec<Vec<Vec<BandTap>>> = params[start..end]
            .par_chunks_mut(CHUNK)
            .enumerate()
            .map(|(k, pg)| {
                let mut lists = vec![Vec::new(); bands.count];
                for (j, p) in pg.iter_mut().enumerate() {
                    let i = start + k * CHUNK + j;
                    let Some(l) = lookup(lk, i, opts) else {
                        continue;
                    };
                    let mut sink = GradSink {
                        levels: levels.levels(),
                        c,
                        dy: &dy[i * c..][..c],
                        lookup: i as u32,
                        params: [0.0; PARAMS],
                        bands: &bands,
                        lists: &mut lists,
                    };
                    taps(&sizes, &l, &mut sink);
                    *p = sink.params;
                }
                lists
            })
            .collect();
        // Pass 2: each band adds its taps, chunk by chunk in order.
        let mut slices: Vec<(usize, &mut [f32])> = Vec::with_capacity(bands.count);
        for (k, g) in grads.iter_mut().enumerate().take(sizes.len()) {
            let row = sizes[k].0 as usize * c;
            slices.extend(
                g.chunks_mut(bands.rows[k] as usize * row)
                    .enumerate()
                    .map(|(b, s)| (bands.first[k] + b, s)),
            );
        }
        slices.par_iter_mut().for_each(|(band, slice)| {
            let level = bands.first.partition_point(|&f| f <= *band) - 1;
            let offset =
                (*band - bands.first[level]) * bands.rows[level] as usize * sizes[level].0 as usize;
            for chunk in &lists {
                for t in &chunk[*band] {
                    let o = &mut slice[(t.texel as usize - offset) * c..][..c];
                    let d = &dy[t.lookup as usize * c..][..c];
                    for (o, d) in o.iter_mut().zip(d) {
                        *o += t.w * d;
                    }
                }
            }
        });
    }
    Ok(parameter_gradients(grads, &params, lk, opts))
}

/// The per-lookup gradients the filter has, split by parameter.
fn parameter_gradients(
    levels: Vec<Vec<f32>>,
    params: &[[f32; PARAMS]],
    lk: &Lookups,
    opts: &GradOptions,
) -> Gradients {
    use super::GradFilter as F;
    let f = opts.filter;
    let uv = (f != F::Nearest).then(|| params.iter().map(|p| [p[0], p[1]]).collect());
    let uv_da = (lk.uv_da.is_some() && f.mip_mapped())
        .then(|| params.iter().map(|p| [p[2], p[3], p[4], p[5]]).collect());
    let bias = (lk.bias.is_some() && matches!(f, F::MipNearest | F::MipLinear))
        .then(|| params.iter().map(|p| p[6]).collect());
    Gradients {
        levels,
        uv,
        uv_da,
        bias,
    }
}
