//! The two passes behind [`texture_grad`], and [`texture_forward`], the
//! function it differentiates.
//!
//! Deterministic without atomics: lookups are processed in rounds of
//! [`ROUND`], each split into chunks of [`CHUNK`] run in parallel. A chunk
//! computes its lookups' parameter gradients (each lookup's own, so no
//! sharing) and lists its texel taps (texel, weight times `dy`) by the band
//! of rows they fall in. Then every band of every level, in parallel, adds the
//! taps of its rows chunk by chunk, in order. So each texel's gradient is
//! the sum over lookups in their order, on any number of threads: the same
//! bits as one thread. The cost over a plain scatter is writing and reading
//! 4 + 4 C bytes a tap (docs/PERFORMANCE.md).

use rayon::prelude::*;

use super::dual::PARAMS;
use super::{check, lookup, taps, GradOptions, Gradients, Level, Levels, Lookup, Lookups, Sink};
use crate::error::{Error, Result};

/// Lookups a parallel task handles.
const CHUNK: usize = 1024;
/// Lookups whose taps are held at once (bounds the tap lists' memory).
const ROUND: usize = 64 * CHUNK;

/// Bytes of gradient a band of rows holds (about; half a core's L2).
const BAND_BYTES: usize = 256 << 10;

/// How many lookups ahead level 0's texels are prefetched.
const PREFETCH: usize = 8;

/// Asks for the texels around lookup `i`'s uv on the levels its filter
/// reads first (nearest and bilinear: level 0; the mip-mapped filters:
/// the two levels around D): lookups are scattered over the texture, and
/// waiting for texels is most of a lookup's time otherwise (the parameter
/// gradient's inner products need them). The forward pass hides the same
/// latency by taking eight lookups at once in SIMD lanes.
#[inline(always)]
fn prefetch(levels: &Levels, sizes: &[(u32, u32)], lk: &Lookups, i: usize, opts: &GradOptions) {
    // Only x86-64 has the prefetch hint here; elsewhere this does nothing.
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (levels, sizes, lk, i, opts);
    #[cfg(target_arch = "x86_64")]
    if let Some(&[u, v]) = lk.uv.get(i) {
        use super::GradFilter as F;
        let last = sizes.len() - 1;
        let (k, two) = match opts.filter {
            F::Nearest | F::Bilinear => (0, false),
            F::MipNearest | F::MipLinear => {
                let da = lk.uv_da.map_or([0.0; 4], |d| d[i]);
                let size = glam::Vec2::new(sizes[0].0 as f32, sizes[0].1 as f32);
                let mut d = lk.bias.map_or(0.0, |b| b[i]);
                if lk.uv_da.is_some() {
                    let (dx, dy) = (glam::Vec2::new(da[0], da[2]), glam::Vec2::new(da[1], da[3]));
                    d += crate::texture::filter::level_of_detail(dx, dy, size, opts.lod);
                }
                // NaN and negative levels to 0, by the saturating cast.
                ((d as usize).min(last), opts.filter == F::MipLinear)
            }
            F::Aniso | F::Ewa => return,
        };
        let c = levels.channels();
        for l in &levels.levels()[k..(k + 1 + usize::from(two)).min(last + 1)] {
            let (w, h) = (l.width as f32, l.height as f32);
            // Casts saturate (NaN to 0): any uv gives an index in the level.
            let x = ((u - u.floor()) * w - 0.5).clamp(0.0, w - 1.0) as usize;
            let y = ((v - v.floor()) * h - 0.5).clamp(0.0, h - 1.0) as usize;
            for y in [y, (y + 1).min(l.height as usize - 1)] {
                // SAFETY: x < width and y < height index a texel of the
                // level; a prefetch has no other effect.
                unsafe {
                    use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
                    _mm_prefetch::<_MM_HINT_T0>(
                        l.texels.as_ptr().add((y * l.width as usize + x) * c).cast(),
                    );
                }
            }
        }
    }
}

/// The texel taps of a chunk's lookups in one band: each tap's texel (its
/// index in the level) and its gradient, the weight times the lookup's
/// `dy` (`channels` values), in lookup order.
#[derive(Default)]
struct TapList {
    texels: Vec<u32>,
    values: Vec<f32>,
}

/// Which band of rows each level's rows fall in.
struct Bands {
    /// log2 of the rows a band, per level.
    shift: Vec<u32>,
    /// Index of each level's first band.
    first: Vec<usize>,
    count: usize,
}

impl Bands {
    /// Bands of about [`BAND_BYTES`] of gradient: a band's rows stay in
    /// cache while its taps are added, and a large level has many bands a
    /// thread, so the band pass balances. Rows a band are a power of two,
    /// so a row's band is a shift. The bands change no result.
    fn new(sizes: &[(u32, u32)], channels: usize) -> Bands {
        let (mut shift, mut first, mut count) = (Vec::new(), Vec::new(), 0);
        for &(w, h) in sizes {
            let row = (w as usize * channels * 4).max(1);
            let rows = (BAND_BYTES / row).clamp(1, h as usize);
            // The largest power of two at most `rows`.
            let s = usize::BITS - 1 - rows.leading_zeros();
            first.push(count);
            shift.push(s);
            count += h.div_ceil(1 << s) as usize;
        }
        Bands {
            shift,
            first,
            count,
        }
    }

    /// Rows a band of `level`.
    fn rows(&self, level: usize) -> usize {
        1 << self.shift[level]
    }

    #[inline(always)]
    fn of(&self, level: usize, y: u32) -> usize {
        self.first[level] + (y >> self.shift[level]) as usize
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
    params: [f32; PARAMS],
    bands: &'a Bands,
    lists: &'b mut [TapList],
}

impl Sink for GradSink<'_, '_> {
    #[inline(always)]
    fn tap(&mut self, level: usize, x: u32, y: u32, w: f32) -> f32 {
        let l = &self.levels[level];
        let t = texel(l, self.c, x, y);
        if w != 0.0 {
            let list = &mut self.lists[self.bands.of(level, y)];
            list.texels.push(y * l.width + x);
            list.values.extend(self.dy.iter().map(|d| w * d));
        }
        self.dy.iter().zip(t).map(|(a, b)| a * b).sum()
    }

    #[inline(always)]
    fn add(&mut self, d: &[f32; PARAMS]) {
        for (p, d) in self.params.iter_mut().zip(d) {
            *p += d;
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
    fn tap(&mut self, level: usize, x: u32, y: u32, w: f32) -> f32 {
        let t = texel(&self.levels[level], self.c, x, y);
        for (o, v) in self.out.iter_mut().zip(t) {
            *o += w * v;
        }
        0.0
    }

    #[inline(always)]
    fn add(&mut self, _: &[f32; PARAMS]) {}
}

/// The lookups' results as the taps of [`texture_grad`] give them
/// (`channels` values a lookup): the function whose gradient it computes.
/// It agrees with the forward filters (`Texture2D::sample`, texkit's
/// `texture()`) to rounding; with the options' analytic EWA weights, it is
/// EWA without the weight table.
pub fn texture_forward(levels: &Levels, lk: &Lookups, opts: &GradOptions) -> Result<Vec<f32>> {
    check(levels, lk, opts)?;
    let sizes = sizes(levels, opts);
    Ok(forward(levels, &sizes, lk.uv.len(), |i| {
        lookup(lk, i, opts)
    }))
}

/// The `n` lookups that `make` gives (None: no texel, a zero result) as
/// their taps sum them.
pub(crate) fn forward<'o>(
    levels: &Levels,
    sizes: &[(u32, u32)],
    n: usize,
    make: impl Fn(usize) -> Option<Lookup<'o>> + Sync,
) -> Vec<f32> {
    let c = levels.channels();
    let mut out = vec![0f32; n * c];
    out.par_chunks_mut(CHUNK * c)
        .enumerate()
        .for_each(|(k, o)| {
            for (j, r) in o.chunks_exact_mut(c).enumerate() {
                if let Some(l) = make(k * CHUNK + j) {
                    let mut sink = ValueSink {
                        levels: levels.levels(),
                        c,
                        out: r,
                    };
                    taps(sizes, &l, &mut sink);
                }
            }
        });
    out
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
    let n = lk.uv.len();
    check_dy(levels, n, dy)?;
    let sizes = sizes(levels, opts);
    let (grads, params) = accumulate(
        levels,
        &sizes,
        n,
        dy,
        |i| lookup(lk, i, opts),
        |i| {
            prefetch(levels, &sizes, lk, i, opts);
        },
    );
    Ok(parameter_gradients(grads, &params, lk, opts))
}

/// Checks that `dy` holds a gradient for each of `n` lookups.
pub(crate) fn check_dy(levels: &Levels, n: usize, dy: &[f32]) -> Result<()> {
    let c = levels.channels();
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
    Ok(())
}

/// The texel gradients (one buffer a level of `levels`) and the per-lookup
/// parameter gradients of the `n` lookups that `make` gives (None: no
/// texel, zero gradients), `dy` their output gradients; `ahead(i)` is
/// called a few lookups before lookup i is made (a prefetch).
pub(crate) fn accumulate<'o>(
    levels: &Levels,
    sizes: &[(u32, u32)],
    n: usize,
    dy: &[f32],
    make: impl Fn(usize) -> Option<Lookup<'o>> + Sync,
    ahead: impl Fn(usize) + Sync,
) -> (Vec<Vec<f32>>, Vec<[f32; PARAMS]>) {
    let c = levels.channels();
    // The stored levels' sizes (a cube's faces stacked), which `sizes`,
    // as the filters see a level, need not be.
    let stored: Vec<(u32, u32)> = levels.levels()[..sizes.len()]
        .iter()
        .map(|l| (l.width, l.height))
        .collect();
    let bands = Bands::new(&stored, c);
    let mut grads: Vec<Vec<f32>> = levels
        .levels()
        .iter()
        .map(|l| {
            let g = vec![0f32; l.texels.len()];
            // Its pages are first touched by the band pass's scattered adds.
            crate::image::advise_huge_pages(&g);
            g
        })
        .collect();
    let mut params = vec![[0f32; PARAMS]; n];
    // The tap lists of a round's chunks, kept from round to round so that
    // only the first grows them; sized for four taps a lookup spread
    // evenly over the bands (growing a list copies it).
    // (Made one by one: a clone of an empty Vec drops its capacity.)
    let each = (4 * CHUNK / bands.count).max(8) * 3 / 2;
    let mut lists: Vec<Vec<TapList>> = (0..n.min(ROUND).div_ceil(CHUNK))
        .map(|_| {
            (0..bands.count)
                .map(|_| TapList {
                    texels: Vec::with_capacity(each),
                    values: Vec::with_capacity(each * c),
                })
                .collect()
        })
        .collect();
    for start in (0..n).step_by(ROUND) {
        let end = (start + ROUND).min(n);
        // Pass 1: parameter gradients and tap lists, a chunk a task.
        params[start..end]
            .par_chunks_mut(CHUNK)
            .zip(lists.par_iter_mut())
            .enumerate()
            .for_each(|(k, (pg, lists))| {
                for l in lists.iter_mut() {
                    l.texels.clear();
                    l.values.clear();
                }
                for (j, p) in pg.iter_mut().enumerate() {
                    let i = start + k * CHUNK + j;
                    ahead(i + PREFETCH);
                    let Some(l) = make(i) else {
                        continue;
                    };
                    let mut sink = GradSink {
                        levels: levels.levels(),
                        c,
                        dy: &dy[i * c..][..c],
                        params: [0.0; PARAMS],
                        bands: &bands,
                        lists,
                    };
                    taps(sizes, &l, &mut sink);
                    *p = sink.params;
                }
            });
        let chunks = (end - start).div_ceil(CHUNK);
        let lists = &lists[..chunks];
        // Pass 2: each band adds its taps, chunk by chunk in order.
        let mut slices: Vec<(usize, &mut [f32])> = Vec::with_capacity(bands.count);
        for (k, g) in grads.iter_mut().enumerate().take(stored.len()) {
            let row = stored[k].0 as usize * c;
            slices.extend(
                g.chunks_mut(bands.rows(k) * row)
                    .enumerate()
                    .map(|(b, s)| (bands.first[k] + b, s)),
            );
        }
        slices.par_iter_mut().for_each(|(band, slice)| {
            let level = bands.first.partition_point(|&f| f <= *band) - 1;
            let offset =
                (*band - bands.first[level]) * bands.rows(level) * stored[level].0 as usize;
            for chunk in lists {
                let list = &chunk[*band];
                for (&t, v) in list.texels.iter().zip(list.values.chunks_exact(c)) {
                    let o = &mut slice[(t as usize - offset) * c..][..c];
                    for (o, v) in o.iter_mut().zip(v) {
                        *o += v;
                    }
                }
            }
        });
    }
    (grads, params)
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
