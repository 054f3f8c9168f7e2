//! Crow's summed-area table (1984; seed section 4.3, Figures 26 and 27).
//!
//! S(x, y) is the integral of the texture over [0, x] x [0, y], texel i
//! covering [i, i + 1] (the texture as constant squares). The table holds
//! S at the texel corners; between them S is bilinear, so reading it
//! bilinearly integrates exactly over boxes with fractional corners, and
//! the mean over any axis-aligned box takes four reads of S:
//! (S(x1, y1) - S(x0, y1) - S(x1, y0) + S(x0, y0)) / area.
//!
//! Precision, the problem the seed names: sums over a large texture dwarf
//! the differences taken from them. The table accumulates in f64 after
//! subtracting each channel's mean (Hensley et al. 2005), so box means stay
//! accurate to about 1e-9 on an 8192 x 8192 texture.
//!
//! Wrap modes are honoured exactly: each axis of a box is split into pieces
//! inside the texture (repeat and mirror fold it into periods, clamp
//! extends the edge texels, border counts the outside as the border colour).
//!
//! As a filter (`sat`), the box is the bounding box of the pixel's footprint
//! parallelogram, at least one texel wide: a one-texel box over constant
//! texels is exactly bilinear interpolation, so magnification stays smooth.

use std::mem::MaybeUninit;

use glam::{DVec4, Vec2, Vec4};
use rayon::prelude::*;

use super::texel::Texel;
use super::wrap::{Wrap2, WrapMode};
use crate::color::Rgba;
use crate::error::{Error, Result};
use crate::image::Image;

/// The most table entries ((W + 1) (H + 1), 32 bytes each: 4 GiB).
pub const MAX_ENTRIES: u64 = 1 << 27;

/// The columns each thread of the table's build sums down the rows.
const BAND: usize = 256;
/// The rows of a block of the table's build.
const BLOCK: usize = 32;
/// The table's constant is the mean of every this many rows.
const MEAN_STEP: usize = 16;

/// One band's columns of [`SummedAreaTable::from_rows`]: the entries of
/// the row above them, carried from block to block.
struct Band {
    cols: std::ops::Range<usize>,
    above: Vec<DVec4>,
}

impl Band {
    /// Rows `rows` of the band: entry (x + 1, y + 1) = the entry above +
    /// the running row sum of (texel - mean) from the band's left offset
    /// `offset(y)`; band 0 also writes column 0. The entries above are kept
    /// in the band's buffer rather than read back from the table.
    /// (Streaming stores that bypass the cache were tried: no difference
    /// measurable; the time is the kernel clearing the table's fresh pages
    /// and the write itself.)
    ///
    /// # Safety
    ///
    /// `base` points at (W + 1) (H + 1) entries of stride `stride` and
    /// `rows` are inside them; no other writer touches this band's columns
    /// (`cols + 1`, and column 0 for the band at column 0).
    unsafe fn down(
        &mut self,
        rows: std::ops::Range<usize>,
        offset: impl Fn(usize) -> DVec4,
        texel: &(impl Fn(usize, usize) -> DVec4 + Sync),
        mean: DVec4,
        base: &Shared,
        stride: usize,
    ) {
        for y in rows {
            // SAFETY: the caller upholds the contract in `# Safety`; every
            // offset below is inside the table.
            unsafe {
                let row = base.0.add((y + 1) * stride);
                if self.cols.start == 0 {
                    // Column 0 here, not in a serial loop before: the first
                    // touch of each page is its clearing by the kernel.
                    row.write(DVec4::ZERO);
                }
                let mut acc = offset(y);
                for (a, x) in self.above.iter_mut().zip(self.cols.clone()) {
                    acc += texel(y, x) - mean;
                    *a += acc;
                    row.add(x + 1).write(*a);
                }
            }
        }
    }
}

/// The table's base pointer, shared by the bands that write disjoint
/// columns of it.
struct Shared(*mut DVec4);
// SAFETY: the bands write disjoint entries (see `from_rows`).
unsafe impl Sync for Shared {}

/// A summed-area table of a texture's level 0, in linear light.
#[derive(Clone)]
pub struct SummedAreaTable {
    width: u32,
    height: u32,
    /// The per-channel constant subtracted before summing: the mean of a
    /// sample of the rows (see `from_rows`).
    mean: DVec4,
    /// (W + 1) x (H + 1) corner sums, row-major.
    table: Vec<DVec4>,
}

impl SummedAreaTable {
    /// The table of an image.
    pub fn new(image: &Image<Rgba>) -> Result<Self> {
        Self::from_texels(image)
    }

    pub(crate) fn from_texels<T: Texel>(image: &Image<T>) -> Result<Self> {
        let w = image.width() as usize;
        let texels = image.texels();
        Self::from_rows(image.width(), image.height(), |y, x| {
            texels[y * w + x].load().as_dvec4()
        })
    }

    /// The table of `width` x `height` RGBA texels given as rows of f32,
    /// numpy's (H, W, 4) layout, read in place.
    pub fn from_rgba_floats(width: u32, height: u32, data: &[f32]) -> Result<Self> {
        let n = width as usize * height as usize;
        if data.len() != 4 * n || n == 0 {
            return Err(Error::invalid(
                "summed-area table",
                format!(
                    "{width} x {height} RGBA texels are {} floats, not {}",
                    4 * n,
                    data.len()
                ),
            ));
        }
        let w = width as usize;
        Self::from_rows(width, height, |y, x| {
            let t = &data[4 * (y * w + x)..][..4];
            DVec4::new(t[0].into(), t[1].into(), t[2].into(), t[3].into())
        })
    }

    /// The table of the texels `texel(y, x)`, reading them once from
    /// memory and writing the table once. `mean` is the mean of every
    /// [`MEAN_STEP`]th row (any constant near the mean keeps the sums
    /// small; a sample spares a pass over the texels). Then, a block of
    /// [`BLOCK`] rows at a time (small enough to stay in the cache between
    /// its two steps), with the columns cut into bands of [`BAND`]:
    ///
    /// 1. rows in parallel: each band's sum of (texel - mean), and from them
    ///    each band's left offset (the sum over the bands before it);
    /// 2. bands in parallel, each going down the block's rows: the running
    ///    row sum from the band's offset, plus the entry above
    ///    ([`Band::down`]).
    ///
    /// The decomposition is fixed by the size, not the thread count, so the
    /// additions, and the table's bits, are the same whatever the threads.
    /// (It used to be a row pass, then a pass a row at a time adding the
    /// row above: twice the table's traffic and a parallel dispatch a row.)
    fn from_rows(w: u32, h: u32, texel: impl Fn(usize, usize) -> DVec4 + Sync) -> Result<Self> {
        let entries = check_size(w, h)?;
        let (w, h) = (w as usize, h as usize);
        let bands = w.div_ceil(BAND);
        let band = |b: usize| b * BAND..((b + 1) * BAND).min(w);
        let texel = &texel;
        let sampled: Vec<usize> = (0..h).step_by(MEAN_STEP).collect();
        let mean = sampled
            .par_iter()
            .map(|&y| (0..w).map(|x| texel(y, x)).sum::<DVec4>())
            .collect::<Vec<_>>()
            .iter()
            .sum::<DVec4>()
            / (w * sampled.len()) as f64;
        let stride = w + 1;
        let mut table: Vec<DVec4> = Vec::new();
        table
            .try_reserve_exact(entries)
            .map_err(|_| Error::invalid("summed-area table", "out of memory"))?;
        // Written in parallel into the reserved space, not zeroed first,
        // on huge pages where the system has them.
        let space = &mut table.spare_capacity_mut()[..entries];
        crate::image::advise_huge_pages(space);
        space[..stride].fill(MaybeUninit::new(DVec4::ZERO));
        let base = Shared(space.as_mut_ptr().cast::<DVec4>());
        let mut state: Vec<Band> = (0..bands)
            .map(|b| Band {
                cols: band(b),
                above: vec![DVec4::ZERO; band(b).len()],
            })
            .collect();
        let mut offsets = vec![DVec4::ZERO; BLOCK * bands];
        for y0 in (0..h).step_by(BLOCK) {
            let rows = y0..(y0 + BLOCK).min(h);
            // Step 1: the block's left offsets.
            offsets
                .par_chunks_mut(bands)
                .zip(rows.clone())
                .for_each(|(off, y)| {
                    // The last band's own sum is no band's offset.
                    off[0] = DVec4::ZERO;
                    for b in 1..bands {
                        off[b] =
                            off[b - 1] + band(b - 1).map(|x| texel(y, x) - mean).sum::<DVec4>();
                    }
                });
            // Step 2: each band down the block.
            let offsets = &offsets;
            state.par_iter_mut().enumerate().for_each(|(b, band)| {
                let offset = |y: usize| offsets[(y - y0) * bands + b];
                // SAFETY: the rows are inside the table and band b's
                // columns are written by band b alone.
                unsafe { band.down(rows.clone(), offset, texel, mean, &base, stride) };
            });
        }
        // SAFETY: every entry was written: row 0 with zeros, the rest by
        // exactly one band (column 0 by the band at column 0).
        unsafe { table.set_len(entries) };
        Ok(SummedAreaTable {
            width: w as u32,
            height: h as u32,
            mean,
            table,
        })
    }

    /// Width of the texture.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height of the texture.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The table entry at corner (x, y), 0 <= x <= W, 0 <= y <= H: the sum
    /// of texels [0, x) x [0, y) minus x y times the mean.
    fn corner(&self, x: usize, y: usize) -> DVec4 {
        self.table[y * (self.width as usize + 1) + x]
    }

    /// S(x, y) - x y mean for real 0 <= x <= W, 0 <= y <= H (bilinear).
    fn at(&self, x: f64, y: f64) -> DVec4 {
        let (i, j) = (
            (x.floor() as usize).min(self.width as usize - 1),
            (y.floor() as usize).min(self.height as usize - 1),
        );
        let (fx, fy) = (x - i as f64, y - j as f64);
        let top = self.corner(i, j).lerp(self.corner(i + 1, j), fx);
        let bottom = self.corner(i, j + 1).lerp(self.corner(i + 1, j + 1), fx);
        top.lerp(bottom, fy)
    }

    /// The sum of (texel - mean) over [x0, x1] x [y0, y1] inside the texture.
    fn rect(&self, x0: f64, x1: f64, y0: f64, y1: f64) -> DVec4 {
        self.at(x1, y1) - self.at(x0, y1) - self.at(x1, y0) + self.at(x0, y0)
    }

    /// The mean of the texture over the box [x0, x1] x [y0, y1] in texel
    /// units (texel i covers [i, i + 1]), with the wrap modes and border
    /// colour applied outside the texture. A box thinner than 1e-3 texels
    /// counts as 1e-3 wide (an empty box gives the texel under it); a non-finite one gives the border
    /// colour.
    #[must_use]
    pub fn box_mean(&self, x0: f64, y0: f64, x1: f64, y1: f64, wrap: Wrap2, border: Rgba) -> Rgba {
        let border = border.to_vec4().as_dvec4();
        if !(x0.is_finite() && x1.is_finite() && y0.is_finite() && y1.is_finite()) {
            return border_rgba(border);
        }
        let (x0, x1) = (x0.min(x1), x0.max(x1));
        let (y0, y1) = (y0.min(y1), y0.max(y1));
        // Thinner boxes lose their mean to cancellation in the differences.
        const EPS: f64 = 1e-3;
        let (x1, y1) = (x1.max(x0 + EPS), y1.max(y0 + EPS));
        let pu = pieces(x0, x1, self.width, wrap.u);
        let pv = pieces(y0, y1, self.height, wrap.v);
        let mut sum = DVec4::ZERO;
        for u in pu.iter() {
            for v in pv.iter() {
                sum += self.rect(u.lo, u.hi, v.lo, v.hi) * (u.weight * v.weight);
            }
        }
        let area = (x1 - x0) * (y1 - y0);
        if !(area.is_finite() && area > 0.0) {
            return border_rgba(border);
        }
        let inside = pu.inside * pv.inside;
        let mean = (sum + self.mean * inside + border * (area - inside).max(0.0)) / area;
        border_rgba(mean)
    }
}

impl std::fmt::Debug for SummedAreaTable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SummedAreaTable")
            .field("width", &self.width)
            .field("height", &self.height)
            .field("mean", &self.mean)
            .finish_non_exhaustive()
    }
}

/// The number of entries of a `w` x `h` table, or why it cannot be built.
fn check_size(w: u32, h: u32) -> Result<usize> {
    let entries = (u64::from(w) + 1) * (u64::from(h) + 1);
    if entries > MAX_ENTRIES {
        return Err(Error::invalid(
            "summed-area table",
            format!("a {w} x {h} texture needs {entries} entries (32 bytes each); at most {MAX_ENTRIES}"),
        ));
    }
    Ok(entries as usize)
}

fn border_rgba(v: DVec4) -> Rgba {
    Rgba::new(v.x as f32, v.y as f32, v.z as f32, v.w as f32)
}

/// A piece of an axis inside the texture: the integral over the box's
/// extent along the axis is the sum of `weight` times the integral over
/// [lo, hi] (0 <= lo <= hi <= n).
#[derive(Clone, Copy, Debug, Default)]
struct Piece {
    lo: f64,
    hi: f64,
    weight: f64,
}

/// At most five pieces an axis (repeat: a partial period, the whole
/// periods, a partial period; clamp: below, inside, above).
#[derive(Clone, Copy, Debug, Default)]
struct Pieces {
    list: [Piece; 5],
    len: usize,
    /// The length of the extent that maps inside the texture.
    inside: f64,
}

impl Pieces {
    fn push(&mut self, lo: f64, hi: f64, weight: f64) {
        if hi > lo && weight > 0.0 {
            self.list[self.len] = Piece { lo, hi, weight };
            self.len += 1;
            self.inside += (hi - lo) * weight;
        }
    }

    fn iter(&self) -> impl Iterator<Item = &Piece> {
        self.list[..self.len].iter()
    }
}

/// Splits [a, b] (a < b, finite) along an axis of `n` texels.
fn pieces(a: f64, b: f64, n: u32, mode: WrapMode) -> Pieces {
    let n = f64::from(n);
    let mut p = Pieces::default();
    match mode {
        WrapMode::Repeat => {
            let shift = (a / n).floor() * n;
            let (a, b) = (a - shift, b - shift);
            if b <= n {
                p.push(a, b, 1.0);
            } else {
                p.push(a, n, 1.0);
                let periods = ((b - n) / n).floor();
                p.push(0.0, n, periods);
                p.push(0.0, b - n - periods * n, 1.0);
            }
        }
        WrapMode::Mirror => {
            // Period 2n; the second half is the first reflected.
            let shift = (a / (2.0 * n)).floor() * 2.0 * n;
            let (a, b) = (a - shift, b - shift);
            // Half-periods [m n, (m + 1) n] from a's on.
            let first = (a / n).floor();
            let last = ((b / n).ceil() - 1.0).max(first);
            let folded = |m: f64, lo: f64, hi: f64| {
                let (lo, hi) = (lo - m * n, hi - m * n);
                if m.rem_euclid(2.0) == 0.0 {
                    (lo, hi)
                } else {
                    (n - hi, n - lo)
                }
            };
            if first == last {
                let (lo, hi) = folded(first, a, b);
                p.push(lo, hi, 1.0);
            } else {
                let (lo, hi) = folded(first, a, (first + 1.0) * n);
                p.push(lo, hi, 1.0);
                p.push(0.0, n, last - first - 1.0);
                let (lo, hi) = folded(last, last * n, b);
                p.push(lo, hi, 1.0);
            }
        }
        WrapMode::Clamp => {
            // Beyond an edge the edge texel repeats: its column, times the length.
            p.push(0.0, 1.0, (b.min(0.0) - a).max(0.0));
            p.push(a.clamp(0.0, n), b.clamp(0.0, n), 1.0);
            p.push(n - 1.0, n, (b - a.max(n)).max(0.0));
        }
        WrapMode::Border => p.push(a.clamp(0.0, n), b.clamp(0.0, n), 1.0),
    }
    p
}

/// The `sat` filter: the mean over the bounding box of the footprint
/// parallelogram, at least one texel wide.
pub(crate) fn sat_lookup(
    table: &SummedAreaTable,
    uv: Vec2,
    dx: Vec2,
    dy: Vec2,
    wrap: Wrap2,
    border: Vec4,
) -> Vec4 {
    let size = Vec2::new(table.width as f32, table.height as f32);
    // Beyond 2^40 texels a box averages every texel (repeat, mirror) or the
    // edge (clamp, border) the same as at 2^40.
    const FAR: f32 = 1.1e12;
    let half = ((dx.abs() + dy.abs()) * size * 0.5).clamp(Vec2::splat(0.5), Vec2::splat(FAR));
    // A box wholly outside a clamped or bordered texture reads the same
    // anywhere out there: keep the centre near the texture so the box
    // keeps its width in f64.
    let c = (uv * size).clamp(-half - 1.0, size + half + 1.0);
    let (c, half) = (c.as_dvec2(), half.as_dvec2());
    table
        .box_mean(
            c.x - half.x,
            c.y - half.y,
            c.x + half.x,
            c.y + half.y,
            wrap,
            border.into(),
        )
        .to_vec4()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The brute-force mean of the constant-texel texture over a box,
    /// integrating each texel's overlap, with the wrap modes by `remap`.
    fn brute(
        img: &Image<Rgba>,
        x0: f64,
        y0: f64,
        x1: f64,
        y1: f64,
        wrap: Wrap2,
        border: Rgba,
    ) -> DVec4 {
        let (w, h) = (img.width(), img.height());
        let mut sum = DVec4::ZERO;
        let b = border.to_vec4().as_dvec4();
        for j in y0.floor() as i32..y1.ceil() as i32 {
            let oy = (f64::from(j + 1).min(y1) - f64::from(j).max(y0)).max(0.0);
            for i in x0.floor() as i32..x1.ceil() as i32 {
                let ox = (f64::from(i + 1).min(x1) - f64::from(i).max(x0)).max(0.0);
                let t = match (
                    super::super::remap(i, w, wrap.u),
                    super::super::remap(j, h, wrap.v),
                ) {
                    (Some(x), Some(y)) => img.get(x, y).to_vec4().as_dvec4(),
                    _ => b,
                };
                sum += t * ox * oy;
            }
        }
        sum / ((x1 - x0) * (y1 - y0))
    }

    fn test_image(w: u32, h: u32) -> Image<Rgba> {
        Image::from_fn(w, h, |x, y| {
            let f = ((x * 7 + y * 13) % 11) as f32 / 10.0;
            Rgba::new(f, 1.0 - f, (x % 3) as f32 * 0.5, 1.0)
        })
        .unwrap()
    }

    #[test]
    fn box_means_equal_brute_force_in_every_wrap_mode() {
        let img = test_image(7, 5);
        let sat = SummedAreaTable::new(&img).unwrap();
        let border = Rgba::new(0.25, 0.5, 0.75, 0.0);
        let boxes = [
            (0.0, 0.0, 7.0, 5.0),
            (1.25, 0.5, 3.75, 4.0),
            (-2.5, -1.25, 1.5, 2.0),
            (5.5, 3.5, 19.25, 12.75),
            (-30.3, 2.0, -10.1, 2.5),
            (3.0, 3.0, 3.5, 3.25),
        ];
        for u in WrapMode::ALL {
            for v in WrapMode::ALL {
                let wrap = Wrap2 { u, v };
                for &(x0, y0, x1, y1) in &boxes {
                    let got = sat
                        .box_mean(x0, y0, x1, y1, wrap, border)
                        .to_vec4()
                        .as_dvec4();
                    let want = brute(&img, x0, y0, x1, y1, wrap, border);
                    assert!(
                        (got - want).abs().max_element() < 1e-6,
                        "{u}/{v} box {:?}: {got} vs {want}",
                        (x0, y0, x1, y1)
                    );
                }
            }
        }
    }

    #[test]
    fn bands_sum_like_one_row_pass_whatever_the_threads() {
        // Three bands and a partial one; boxes across their edges.
        let img = test_image(3 * BAND as u32 + 37, 6);
        let sat = SummedAreaTable::new(&img).unwrap();
        let wrap = Wrap2::default();
        for &(x0, y0, x1, y1) in &[
            (0.0, 0.0, 805.0, 6.0),
            (250.5, 1.0, 262.25, 5.5),
            (511.0, 0.0, 513.0, 6.0),
            (700.75, 2.0, 800.0, 3.0),
        ] {
            let got = sat
                .box_mean(x0, y0, x1, y1, wrap, Rgba::TRANSPARENT)
                .to_vec4()
                .as_dvec4();
            let want = brute(&img, x0, y0, x1, y1, wrap, Rgba::TRANSPARENT);
            assert!(
                (got - want).abs().max_element() < 1e-6,
                "{x0}..{x1}: {got} vs {want}"
            );
        }
        // The corners in f64, against their direct sums.
        for &(x, y) in &[(805usize, 6usize), (256, 3), (257, 6), (512, 1), (700, 4)] {
            let mut want = DVec4::ZERO;
            for j in 0..y as u32 {
                for i in 0..x as u32 {
                    want += img.get(i, j).to_vec4().as_dvec4() - sat.mean;
                }
            }
            let got = sat.corner(x, y);
            assert!(
                (got - want).abs().max_element() < 1e-9,
                "({x}, {y}): {got} vs {want}"
            );
        }
        // The same bits on one thread as on several.
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap()
            .install(|| SummedAreaTable::new(&img).unwrap());
        assert!(one.table == sat.table && one.mean == sat.mean);
    }

    #[test]
    fn degenerate_boxes_are_defined() {
        let img = test_image(4, 4);
        let sat = SummedAreaTable::new(&img).unwrap();
        let wrap = Wrap2::default();
        // A point: the texel under it.
        let p = sat.box_mean(1.5, 2.5, 1.5, 2.5, wrap, Rgba::TRANSPARENT);
        assert!((p.r - img.get(1, 2).r).abs() < 1e-6);
        let n = sat.box_mean(f64::NAN, 0.0, 1.0, 1.0, wrap, Rgba::new(1.0, 2.0, 3.0, 4.0));
        assert_eq!(n, Rgba::new(1.0, 2.0, 3.0, 4.0));
        // Reversed corners are the same box.
        let a = sat.box_mean(0.5, 0.5, 3.0, 2.0, wrap, Rgba::TRANSPARENT);
        let b = sat.box_mean(3.0, 2.0, 0.5, 0.5, wrap, Rgba::TRANSPARENT);
        assert_eq!(a, b);
        // A box around a huge repeat offset still averages whole periods.
        let big = sat.box_mean(1e12, 0.0, 1e12 + 4.0, 4.0, wrap, Rgba::TRANSPARENT);
        let whole = sat.box_mean(0.0, 0.0, 4.0, 4.0, wrap, Rgba::TRANSPARENT);
        assert!((big.r - whole.r).abs() < 1e-4);
    }

    #[test]
    fn tables_beyond_the_limit_are_refused() {
        let e = check_size(16384, 16384).unwrap_err().to_string();
        assert!(e.contains("at most"), "{e}");
        assert_eq!(check_size(3, 1).unwrap(), 8);
    }
}
