//! Heckbert's elliptical weighted average (EWA, 1989), as pbrt-v4 does it
//! (beyond the seed's section 4, which names the problem: a square
//! footprint cannot follow an oblique pixel).
//!
//! - The ellipse {J p : |p| <= s} of [`super::footprint`], s =
//!   [`ELLIPSE_SCALE`] = 0.85 (semi-axes 0.85 times the lengths of the
//!   derivative vectors), in level-0 texels; its minor axis is widened to at
//!   least major / `max_aniso` (default 16).
//! - Level D = log2(minor): on it the minor semi-axis is about one texel.
//!   Levels floor(D) and floor(D) + 1 are blended by the fraction of D;
//!   D <= 0 reads level 0 alone.
//! - On a level the ellipse's covariance gets one texel squared added on
//!   each axis, so at least one texel of support keeps magnification
//!   smooth, then every texel centre inside it is weighted by the Gaussian
//!   exp(-ALPHA r^2) - exp(-ALPHA), ALPHA = 2, r^2 the ellipse's quadratic
//!   form (1 on its boundary), read from [`WEIGHTS`].
//! - At most [`MAX_TEXELS`] texels a lookup: a footprint larger than that on
//!   its level is read from a coarser level.
//!
//! `plan` makes the choices above for one lookup (its levels, their
//! shares, the ellipse on each as chords, `LevelEllipse`), then each level
//! is walked. `simd/ewa.rs` repeats these operations in eight lanes.

use glam::{Vec2, Vec4};

use super::footprint::{texel_ellipse, Ellipse};
use super::lookup::{floor_i32, texel_space, trilinear_at, Sampling};
use super::source::Source;
use super::texel::{Grid, Texel};
use super::wrap::{remap, WrapMode};

/// The ellipse's semi-axes are this times the derivative vectors. pbrt
/// takes 1; against the box-filtered pixel (the reference `texkit compare`
/// measures with) 0.85 is best on W1: RMSE 0.0152 against 0.0228 at 1 and
/// 0.0188 at 0.75 (docs/PERFORMANCE.md).
pub const ELLIPSE_SCALE: f32 = 0.85;
/// The Gaussian's falloff (pbrt's).
pub const ALPHA: f64 = 2.0;
/// Entries of [`WEIGHTS`].
pub const TABLE_SIZE: usize = 128;
/// The most texels one lookup reads on a level (about; the bounding box of
/// the ellipse is what is checked).
pub const MAX_TEXELS: f32 = 2048.0;

/// `WEIGHTS[i]` = exp(-ALPHA r2) - exp(-ALPHA) at r2 = i / (TABLE_SIZE - 1),
/// rounded to f32 (shortest decimal form). The unit test
/// `weights_match_their_definition` regenerates it.
#[rustfmt::skip]
pub const WEIGHTS: [f32; TABLE_SIZE] = [
    0.86466473, 0.84904003, 0.83365947, 0.81851923, 0.80361557, 0.7889448, 0.7745032, 0.7602873,
    0.7462934, 0.73251826, 0.7189583, 0.7056103, 0.6924708, 0.6795366, 0.66680443, 0.6542713,
    0.6419339, 0.62978935, 0.6178345, 0.60606647, 0.5944823, 0.58307916, 0.5718542, 0.56080455,
    0.5499276, 0.5392206, 0.52868086, 0.51830584, 0.5080929, 0.4980395, 0.48814324, 0.4784016,
    0.46881217, 0.45937255, 0.45008042, 0.4409335, 0.43192947, 0.42306614, 0.4143413, 0.40575278,
    0.39729846, 0.38897622, 0.38078403, 0.37271982, 0.36478162, 0.35696745, 0.34927538, 0.3417035,
    0.3342499, 0.32691282, 0.31969032, 0.3125807, 0.30558217, 0.29869297, 0.2919114, 0.28523582,
    0.27866453, 0.2721959, 0.26582837, 0.25956032, 0.2533902, 0.24731648, 0.24133767, 0.23545228,
    0.22965884, 0.22395593, 0.21834211, 0.21281601, 0.20737627, 0.20202151, 0.19675042,
    0.19156168, 0.18645403, 0.18142617, 0.17647688, 0.17160492, 0.16680907, 0.16208816,
    0.15744102, 0.15286648, 0.14836341, 0.14393072, 0.13956727, 0.13527201, 0.13104385,
    0.12688176, 0.12278471, 0.11875167, 0.11478164, 0.11087365, 0.10702671, 0.10323988,
    0.09951222, 0.0958428, 0.09223072, 0.088675074, 0.085174985, 0.08172958, 0.07833801,
    0.07499944, 0.07171302, 0.06847796, 0.065293446, 0.062158685, 0.059072904, 0.056035336,
    0.05304523, 0.050101846, 0.047204453, 0.044352327, 0.041544765, 0.038781073, 0.03606056,
    0.033382554, 0.030746393, 0.028151419, 0.025596991, 0.023082476, 0.02060725, 0.018170698,
    0.015772216, 0.01341121, 0.0110870935, 0.008799291, 0.006547234, 0.0043303655, 0.0021481344,
    0.0
];

/// The EWA lookup of `uv` with derivatives `dx`, `dy` (finite, uv units).
pub(crate) fn ewa<S: Source + ?Sized>(
    levels: &S,
    uv: Vec2,
    dx: Vec2,
    dy: Vec2,
    s: &Sampling,
) -> Vec4 {
    match plan(levels, uv, dx, dy, s) {
        Plan::Done(c) => c,
        Plan::Levels(passes) => passes.iter().flatten().fold(Vec4::ZERO, |acc, p| {
            acc + ewa_level(&levels.level(p.level), uv, &p.ellipse, s) * p.share
        }),
    }
}

/// What one EWA lookup reads.
enum Plan {
    /// A footprint EWA does not walk (degenerate, or too wide for even the
    /// last level): its trilinear lookup.
    Done(Vec4),
    /// One or two levels, each with its share of the result.
    Levels([Option<Pass>; 2]),
}

/// One level of a lookup: the ellipse on it and its blend share.
#[derive(Clone, Copy)]
struct Pass {
    level: usize,
    share: f32,
    ellipse: LevelEllipse,
}

/// The levels of the lookup of `uv` with derivatives `dx`, `dy` (finite,
/// uv units), each with the ellipse to walk on it.
fn plan<S: Source + ?Sized>(levels: &S, uv: Vec2, dx: Vec2, dy: Vec2, s: &Sampling) -> Plan {
    let base = &levels.level(0);
    let size = Vec2::new(base.width() as f32, base.height() as f32);
    let Some(e) = texel_ellipse(dx, dy, size, ELLIPSE_SCALE, s.max_aniso) else {
        return Plan::Done(trilinear_at(levels, uv, f32::INFINITY, s));
    };
    let last = levels.level_count() - 1;
    let d = super::filter::log2(e.minor).max(0.0);
    let mut k = (d as usize).min(last);
    let mut t = if k == last { 0.0 } else { d - k as f32 };
    // Coarser levels until the footprint's bounding box fits the cap.
    while k < last && bounding_box_texels(&e, exp2_neg(k)) > MAX_TEXELS {
        k += 1;
        t = 0.0;
    }
    if bounding_box_texels(&e, exp2_neg(k)) > MAX_TEXELS {
        // Wider than the whole texture even on the last level.
        return Plan::Done(trilinear_at(levels, uv, f32::INFINITY, s));
    }
    let a1 = e.major_dir * e.major;
    let a2 = e.minor_dir() * e.minor;
    let on = |k: usize, share: f32| {
        let l = &levels.level(k);
        let scale = Vec2::new(l.width() as f32, l.height() as f32) / size;
        Pass {
            level: k,
            share,
            ellipse: LevelEllipse::new(l.width(), l.height(), uv, a1 * scale, a2 * scale),
        }
    };
    if t <= 0.0 || k == last {
        Plan::Levels([Some(on(k, 1.0)), None])
    } else {
        Plan::Levels([Some(on(k, 1.0 - t)), Some(on(k + 1, t))])
    }
}

/// 2^-k, exactly (k is a level: at most 32), without `powi`'s libm call.
pub(crate) fn exp2_neg(k: usize) -> f32 {
    f32::from_bits((127 - k as u32) << 23)
}

/// Texels in the bounding box of the supported ellipse on a level `scale`
/// times the size of level 0.
pub(crate) fn bounding_box_texels(e: &Ellipse, scale: f32) -> f32 {
    let (a, b) = (e.major * scale, e.minor * scale);
    4.0 * (a * a + 1.0).sqrt() * (b * b + 1.0).sqrt()
}

/// The ellipse with semi-axis vectors `a1`, `a2` (texels of a level)
/// around uv, plus one texel squared of support, as chords: along rows
/// when it is wider than tall, along columns otherwise. In (inner, outer)
/// texel coordinates its quadratic form is r2 = A x^2 + B x y + C y^2 (1 on
/// the boundary), centred on (`ci`, `co`).
#[derive(Clone, Copy)]
struct LevelEllipse {
    /// Chords along rows (inner = x); else along columns (inner = y).
    rows: bool,
    a: f32,
    b: f32,
    c: f32,
    ci: f32,
    co: f32,
    /// Half the ellipse's extent along the outer axis.
    extent: f32,
    /// 0.5 / A.
    inv_2a: f32,
    /// 4 A C - B^2.
    k: f32,
}

impl LevelEllipse {
    fn new(w: u32, h: u32, uv: Vec2, a1: Vec2, a2: Vec2) -> Self {
        // Covariance of the ellipse plus one texel squared of support.
        let p = a1.x * a1.x + a2.x * a2.x + 1.0;
        let q = a1.x * a1.y + a2.x * a2.y;
        let r = a1.y * a1.y + a2.y * a2.y + 1.0;
        let det = p * r - q * q;
        let cx = texel_space(uv.x, w) - 0.5;
        let cy = texel_space(uv.y, h) - 0.5;
        let rows = p >= r;
        let (a, b, c) = if rows {
            (r / det, -2.0 * q / det, p / det)
        } else {
            (p / det, -2.0 * q / det, r / det)
        };
        let (ci, co) = if rows { (cx, cy) } else { (cy, cx) };
        LevelEllipse {
            rows,
            a,
            b,
            c,
            ci,
            co,
            extent: if rows { r.sqrt() } else { p.sqrt() },
            inv_2a: 0.5 / a,
            k: 4.0 * a * c - b * b,
        }
    }

    /// The outer indices of the chords.
    fn outer_range(&self) -> std::ops::RangeInclusive<i32> {
        ceil_i32(self.co - self.extent)..=floor_i32(self.co + self.extent)
    }

    /// The chord at outer index `j`: its first and last inner index (an
    /// empty chord has last < first) and its form. The SIMD walk in
    /// `simd/ewa.rs` repeats these operations.
    #[inline(always)]
    fn chord(&self, j: i32) -> (i32, i32, Chord) {
        let y = j as f32 - self.co;
        // The chord: A x^2 + (B y) x + (C y^2 - 1) < 0.
        let disc = 4.0 * self.a - self.k * y * y;
        let chord = Chord {
            a: self.a,
            by: self.b * y,
            cyy: self.c * y * y,
            ci: self.ci,
        };
        if disc <= 0.0 {
            return (0, -1, chord);
        }
        let (mid, half) = (-self.b * y * self.inv_2a, disc.sqrt() * self.inv_2a);
        let (i0, i1) = (
            ceil_i32(self.ci + mid - half),
            floor_i32(self.ci + mid + half),
        );
        (i0, i1, chord)
    }
}

/// The weighted average over one level of the ellipse `e` around `uv`.
fn ewa_level<G: Grid>(level: &G, uv: Vec2, e: &LevelEllipse, s: &Sampling) -> Vec4 {
    let (w, h) = (level.width(), level.height());
    let (ni, no, mode_i, mode_o) = if e.rows {
        (w, h, s.wrap.u, s.wrap.v)
    } else {
        (h, w, s.wrap.v, s.wrap.u)
    };
    // Texel i of chord o, whether chords are rows or columns.
    let at = |i: u32, o: u32| {
        if e.rows {
            level.texel(i, o)
        } else {
            level.texel(o, i)
        }
    };
    let mut raw = Vec4::ZERO;
    let mut total = 0f32;
    let mut border_weight = 0f32;
    for j in e.outer_range() {
        let (i0, i1, chord) = e.chord(j);
        if i1 < i0 {
            continue;
        }
        let outer = remap(j, no, mode_o);
        match outer {
            Some(o) if i0 >= 0 && i1 < ni as i32 => {
                // The whole chord inside the texture.
                let (sum, weights) =
                    chord.inside(|k| at(i0 as u32 + k, o), i0, (i1 - i0 + 1) as u32);
                raw += sum;
                total += weights;
            }
            Some(o) if mode_i == WrapMode::Repeat => {
                // Across the edge of a repeating level: one run a period.
                let mut i = i0;
                while i <= i1 {
                    let r = i.rem_euclid(ni as i32);
                    let n = (i1 - i + 1).min(ni as i32 - r);
                    let (sum, weights) = chord.inside(|k| at(r as u32 + k, o), i, n as u32);
                    raw += sum;
                    total += weights;
                    i += n;
                }
            }
            _ => {
                for i in i0..=i1 {
                    let wt = chord.weight(i);
                    match (outer, remap(i, ni, mode_i)) {
                        (Some(o), Some(i)) => raw += at(i, o).raw() * wt,
                        _ => border_weight += wt,
                    }
                    total += wt;
                }
            }
        }
    }
    level_result(
        level,
        uv,
        raw * <G::T as Texel>::SCALE,
        total,
        border_weight,
        s,
    )
}

/// A level's average from its weighted texel sum (linear light), total
/// weight and the weight that fell on the border; bilinear when no texel
/// centre was inside the ellipse.
pub(crate) fn level_result<G: Grid>(
    level: &G,
    uv: Vec2,
    sum: Vec4,
    total: f32,
    border_weight: f32,
    s: &Sampling,
) -> Vec4 {
    if total > 0.0 {
        (sum + s.border * border_weight) / total
    } else {
        super::lookup::bilinear(level, uv, s)
    }
}

/// One chord of the ellipse: r2(i) = (A x + B y) x + C y^2 at x = i - ci.
struct Chord {
    a: f32,
    by: f32,
    cyy: f32,
    ci: f32,
}

impl Chord {
    /// The weight of texel `i` of the chord.
    #[inline(always)]
    fn weight(&self, i: i32) -> f32 {
        let x = i as f32 - self.ci;
        let r2 = (self.a * x + self.by) * x + self.cyy;
        WEIGHTS[weight_index(r2)]
    }

    /// The weighted sum and the total weight of `n` texels of the chord,
    /// `texel(k)` being texel `i0 + k`.
    #[inline]
    fn inside<T: Texel>(&self, texel: impl Fn(u32) -> T, i0: i32, n: u32) -> (Vec4, f32) {
        let (mut raw, mut total) = (Vec4::ZERO, 0f32);
        for k in 0..n {
            let wt = self.weight(i0 + k as i32);
            raw += texel(k).raw() * wt;
            total += wt;
        }
        (raw, total)
    }
}

/// The table entry of r2 (0 at the centre, 1 on the ellipse).
#[inline(always)]
pub(crate) fn weight_index(r2: f32) -> usize {
    let lut = (TABLE_SIZE - 1) as f32;
    (r2 * lut + 0.5).clamp(0.0, lut) as usize
}

/// ceil for |x| <= COORD_LIMIT.
#[inline(always)]
pub(crate) fn ceil_i32(x: f32) -> i32 {
    -floor_i32(-x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_match_their_definition() {
        for (i, &w) in WEIGHTS.iter().enumerate() {
            let r2 = i as f64 / (TABLE_SIZE - 1) as f64;
            let exact = (-ALPHA * r2).exp() - (-ALPHA).exp();
            // Rounded to f32: within one f32 step.
            assert!((f64::from(w) - exact).abs() <= 1e-7, "entry {i}");
        }
        assert_eq!(WEIGHTS[TABLE_SIZE - 1], 0.0);
    }

    #[test]
    fn exp2_neg_is_exact() {
        for k in 0..=32 {
            assert_eq!(exp2_neg(k), 2f32.powi(-(k as i32)), "2^-{k}");
        }
    }
}
