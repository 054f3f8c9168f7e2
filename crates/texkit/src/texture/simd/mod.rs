//! The texture core: every 2D lookup of every caller goes through a
//! `Sampler`. `Texture2D::sample_many` (so Python, `texkit sample`, the
//! general render path, environment maps and colour ramps) and the
//! renderer's direct path (`render/direct.rs`) hold one.
//!
//! Each filter has one scalar definition, the reference: nearest, bilinear
//! and trilinear in `texture/lookup.rs`, then `aniso.rs`, `ewa.rs`,
//! `sat.rs` and `convolve.rs` beside it. Nearest, bilinear, trilinear,
//! aniso and EWA also have one eight-lane form here:
//!
//! - `lanes.rs`: the lane type `Coords8`, wrap, log2,
//!   level of detail and footprint ellipses on lanes, written once;
//! - `avx2.rs`: the sampler's state and the dispatch to each filter;
//! - `nearest.rs`, `bilinear.rs` (taps, shared by trilinear and aniso),
//!   `trilinear.rs`, `aniso.rs`, `ewa.rs`: one file a filter.
//!
//! The lane forms need x86-64 with AVX2 and FMA, detected at run time; the
//! build never assumes them. Everywhere else, and with `TEXKIT_SIMD=off` in
//! the environment, the portable path runs: the scalar definitions, one
//! lookup at a time, in the same parallel chunks. Both give the same
//! results to rounding (1e-6 relative; 1e-4 for aniso, whose lane form
//! places its probes in uv); the tests below run every filter, wrap mode
//! and LOD rule on both.
//!
//! Both paths reduce repeat and mirror coordinates to one period before
//! scaling them to texels (`u - floor(u)`), which is more precise for large
//! u than the definitions' `u W`; nearest reads the definition's texel.

#[cfg(target_arch = "x86_64")]
mod aniso;
#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
mod bilinear;
#[cfg(target_arch = "x86_64")]
pub(crate) mod bilinear8;
#[cfg(target_arch = "x86_64")]
mod ewa;
#[cfg(target_arch = "x86_64")]
mod lanes;
#[cfg(target_arch = "x86_64")]
mod nearest;
#[cfg(target_arch = "x86_64")]
mod trilinear;
#[cfg(target_arch = "x86_64")]
mod wrap8;

use glam::{Vec2, Vec4};

use super::cache::with_micro;
use super::coord::TexCoord;
use super::filter::{level_of_detail, Filter, FilterOptions};
use super::lookup::{self, Sampling};
use super::mipmap::{Levels, MipMap};
use super::sat::{self, SummedAreaTable};
use super::source::Source;
use super::texel::Grid;
use crate::color::Rgba;
#[cfg(doc)]
use crate::cpu::simd_path;
use crate::cpu::SimdPath;

/// A triangle's 1/w, u and v planes along a row of sub-pixels, each as
/// (value at the first sub-pixel, d/dx, d/dy): what the renderer's direct
/// path hands the sampler; and which derivatives the lookups take.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RowPlanes {
    pub q: [f32; 3],
    pub u: [f32; 3],
    pub v: [f32; 3],
    /// `None`: each sub-pixel's exact derivatives. `Some`: its 2 x 2
    /// quad's (`raster::Derivatives::Quad`), the first sub-pixel at an even
    /// column and the row the top or the bottom of its quads.
    pub quad: Option<QuadRow>,
}

/// Which row of its 2 x 2 quads a row of sub-pixels is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum QuadRow {
    /// An even row: the quads' top-left pixels are on it.
    Top,
    /// An odd row: they are on the row above.
    Bottom,
}

impl RowPlanes {
    /// The planes of uv times `k`: a UDIM set's lookups in its mosaic
    /// (for the lane form's rows; the portable path scales each lookup).
    #[cfg(target_arch = "x86_64")]
    fn scaled(&self, k: Vec2) -> RowPlanes {
        RowPlanes {
            q: self.q,
            u: self.u.map(|f| f * k.x),
            v: self.v.map(|f| f * k.y),
            quad: self.quad,
        }
    }

    /// Lookup `k` sub-pixels along the row: uv = (U / Q, V / Q) and its
    /// exact derivatives d(F / Q) = (dF - (F / Q) dQ) / Q, or the quad's
    /// forward differences at its top-left sub-pixel (x0, y0), as
    /// `raster::interp::At` takes them: (F_x - f0 Q_x) / Q(x0 + 1, y0) and
    /// (F_y - f0 Q_y) / Q(x0, y0 + 1). The lane form does the same
    /// operations in the same order.
    #[inline]
    fn at(&self, k: f32) -> TexCoord {
        let along = |f: [f32; 3], k: f32| f[0] + k * f[1];
        let r = 1.0 / along(self.q, k);
        let (u, v) = (along(self.u, k) * r, along(self.v, k) * r);
        let Some(row) = self.quad else {
            let d = |f: f32, fd: f32, qd: f32| (fd - f * qd) * r;
            return TexCoord::new(
                Vec2::new(u, v),
                Vec2::new(d(u, self.u[1], self.q[1]), d(v, self.v[1], self.q[1])),
                Vec2::new(d(u, self.u[2], self.q[2]), d(v, self.v[2], self.q[2])),
            );
        };
        // The quad's top-left column, and the planes on its two rows.
        let k0 = k - (k % 2.0);
        let (top, below) = match row {
            QuadRow::Top => (0.0, 1.0),
            QuadRow::Bottom => (-1.0, 0.0),
        };
        let on = |f: [f32; 3], k: f32, s: f32| {
            let a = along(f, k);
            if s == 0.0 {
                a
            } else {
                a + s * f[2]
            }
        };
        let r0 = 1.0 / on(self.q, k0, top);
        let (u0, v0) = (on(self.u, k0, top) * r0, on(self.v, k0, top) * r0);
        let r10 = 1.0 / on(self.q, k0 + 1.0, top);
        let r01 = 1.0 / on(self.q, k0, below);
        let d = |f0: f32, fd: f32, qd: f32, r: f32| (fd - f0 * qd) * r;
        TexCoord::new(
            Vec2::new(u, v),
            Vec2::new(
                d(u0, self.u[1], self.q[1], r10),
                d(v0, self.v[1], self.q[1], r10),
            ),
            Vec2::new(
                d(u0, self.u[2], self.q[2], r01),
                d(v0, self.v[2], self.q[2], r01),
            ),
        )
    }
}

/// A lookup in a UDIM set's uv, in its mosaic's: uv and derivatives times
/// `k` (1 / columns, 1 / rows).
#[inline(always)]
fn scaled(c: TexCoord, k: Vec2) -> TexCoord {
    TexCoord::new(c.uv * k, c.dx * k, c.dy * k)
}

/// A batch's lookups as numpy holds them: (u, v) pairs and, for the
/// footprint filters, (du, dv) pairs along x and y (`None`: zero). The
/// lane form reads eight lookups' fields with two loads each rather than
/// building a [`TexCoord`] a lookup.
#[derive(Clone, Copy)]
pub(crate) struct Flat<'a> {
    pub uv: &'a [f32],
    pub dx: Option<&'a [f32]>,
    pub dy: Option<&'a [f32]>,
}

impl<'a> Flat<'a> {
    /// Lookup `i`.
    #[inline(always)]
    pub(crate) fn get(&self, i: usize) -> TexCoord {
        let pair = |a: &[f32]| Vec2::new(a[2 * i], a[2 * i + 1]);
        TexCoord::new(
            pair(self.uv),
            self.dx.map_or(Vec2::ZERO, pair),
            self.dy.map_or(Vec2::ZERO, pair),
        )
    }

    /// The lookups from `first` on.
    pub(crate) fn from(&self, first: usize) -> Flat<'a> {
        let tail = |a: &'a [f32]| &a[2 * first..];
        Flat {
            uv: tail(self.uv),
            dx: self.dx.map(tail),
            dy: self.dy.map(tail),
        }
    }
}

/// A texture ready for lookups on the path of this process.
pub(crate) struct Sampler<'a> {
    mip: &'a MipMap,
    sampling: Sampling,
    filter: Filter,
    /// The table for `sat`, when it could be built (trilinear otherwise).
    sat: Option<&'a SummedAreaTable>,
    #[cfg(target_arch = "x86_64")]
    lanes: Option<avx2::Avx2<'a>>,
}

impl<'a> Sampler<'a> {
    /// The pyramid `mip` with `options` and `sampling`, on the `path` given
    /// (`Texture2D::sampler` gives this process's path, [`simd_path`]).
    pub(crate) fn on(
        mip: &'a MipMap,
        options: FilterOptions,
        sampling: Sampling,
        path: SimdPath,
    ) -> Self {
        let filter = options.filter;
        let sat = (filter == Filter::Sat)
            .then(|| mip.summed_area_table().ok())
            .flatten();
        #[cfg(not(target_arch = "x86_64"))]
        let _ = path;
        Sampler {
            mip,
            sampling,
            filter,
            sat,
            #[cfg(target_arch = "x86_64")]
            lanes: (path == SimdPath::Avx2Fma)
                .then(|| avx2::Avx2::new(mip, options, sampling))
                .flatten(),
        }
    }

    /// Whether the lane form runs (false: the scalar definitions).
    #[cfg(test)]
    pub(crate) fn in_lanes(&self) -> bool {
        #[cfg(target_arch = "x86_64")]
        return self.lanes.is_some();
        #[cfg(not(target_arch = "x86_64"))]
        false
    }

    /// `out[i]` = the lookup of `get(i)`, on this thread (callers split
    /// large batches across threads).
    pub(crate) fn sample_with(&self, get: impl Fn(usize) -> TexCoord, out: &mut [Rgba]) {
        #[cfg(target_arch = "x86_64")]
        if let Some(lanes) = &self.lanes {
            // SAFETY: `Avx2::new` succeeded, so the CPU has AVX2 and FMA.
            unsafe {
                match &self.mip.levels {
                    Levels::Cached(c) => {
                        match c.uv_scale() {
                            None => lanes.sample_with(get, out),
                            Some(k) => lanes.sample_with(|i| scaled(get(i), k), out),
                        }
                        with_micro(|micro| c.finish(micro));
                    }
                    _ => lanes.sample_with(get, out),
                }
            }
            return;
        }
        self.definitions(get, out);
    }

    /// [`Sampler::sample_with`] of flat arrays (`out.len()` lookups).
    pub(crate) fn sample_flat(&self, f: Flat<'_>, out: &mut [Rgba]) {
        #[cfg(target_arch = "x86_64")]
        if let (Some(lanes), false) = (&self.lanes, matches!(self.mip.levels, Levels::Cached(_))) {
            // SAFETY: `Avx2::new` succeeded, so the CPU has AVX2 and FMA.
            unsafe { lanes.sample_flat(f, out) };
            return;
        }
        self.sample_with(|i| f.get(i), out);
    }

    /// `N` blocks of eight lookups along a row of sub-pixels, the first
    /// `first` sub-pixels after the one the planes are given at (even, for
    /// the quad's derivatives).
    pub(crate) fn sample_row<const N: usize>(
        &self,
        planes: &RowPlanes,
        first: usize,
        out: &mut [[Vec4; 8]; N],
    ) {
        debug_assert!(planes.quad.is_none() || first % 2 == 0);
        #[cfg(target_arch = "x86_64")]
        if let Some(lanes) = &self.lanes {
            match &self.mip.levels {
                Levels::Cached(c) => {
                    let scaled = c.uv_scale().map(|k| planes.scaled(k));
                    // SAFETY: as in `sample_with`.
                    unsafe { lanes.sample_row(scaled.as_ref().unwrap_or(planes), first, out) };
                    with_micro(|micro| c.finish(micro));
                }
                // SAFETY: as in `sample_with`.
                _ => unsafe { lanes.sample_row(planes, first, out) },
            }
            return;
        }
        self.definitions(|k| planes.at((first + k) as f32), out.as_flattened_mut());
    }

    /// `out[i]` = the scalar definition's lookup of `get(i)`, whatever
    /// holds the levels (a UDIM set's uv scaled into its mosaic).
    fn definitions<O: From<Vec4>>(&self, get: impl Fn(usize) -> TexCoord, out: &mut [O]) {
        fn each<S: Source + ?Sized, O: From<Vec4>>(
            s: &Sampler<'_>,
            l: &S,
            get: impl Fn(usize) -> TexCoord,
            out: &mut [O],
        ) {
            for (i, o) in out.iter_mut().enumerate() {
                *o = s.definition(l, &get(i)).into();
            }
        }
        match &self.mip.levels {
            Levels::Unorm16(l) => each(self, &l[..], get, out),
            // Level-0 filters read the bytes, the others 16 bits.
            Levels::Bytes(b) => match self.filter {
                Filter::Nearest | Filter::Bilinear | Filter::Convolve => {
                    each(self, std::slice::from_ref(&b.base), get, out);
                }
                _ => each(self, &b.levels16()[..], get, out),
            },
            Levels::Float(l) => each(self, &l[..], get, out),
            Levels::Cached(c) => with_micro(|micro| {
                let view = c.view(micro, Rgba::from(self.sampling.border));
                match c.uv_scale() {
                    None => each(self, &view, get, out),
                    Some(k) => each(self, &view, |i| scaled(get(i), k), out),
                }
                c.finish(micro);
            }),
        }
    }

    /// The lookup of `c` by the scalar definition of the filter: non-finite
    /// uv gives the border colour, non-finite derivatives count as zero.
    /// The portable path's one match over the filters.
    #[inline]
    fn definition<S: Source + ?Sized>(&self, levels: &S, c: &TexCoord) -> Vec4 {
        let s = &self.sampling;
        if !c.uv.is_finite() {
            return s.border;
        }
        let (dx, dy) = c.finite_derivatives();
        let uv = s.wrap.reduce(c.uv);
        let base = &levels.level(0);
        let trilinear = || {
            let size = Vec2::new(base.width() as f32, base.height() as f32);
            lookup::trilinear_at(levels, uv, level_of_detail(dx, dy, size, s.lod), s)
        };
        match self.filter {
            Filter::Nearest => lookup::nearest(base, c.uv, s),
            Filter::Bilinear => lookup::bilinear(base, uv, s),
            Filter::Trilinear => trilinear(),
            Filter::Aniso => super::aniso::aniso(levels, uv, dx, dy, s),
            Filter::Ewa => super::ewa::ewa(levels, uv, dx, dy, s),
            Filter::Sat => match self.sat {
                Some(t) => sat::sat_lookup(t, uv, dx, dy, s.wrap, s.border),
                // A summed-area table that could not be built: trilinear.
                None => trilinear(),
            },
            Filter::Convolve => super::convolve::convolve(base, uv, dx, dy, s),
        }
    }
}

#[cfg(test)]
mod tests;
