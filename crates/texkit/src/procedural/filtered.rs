//! Procedural textures with their own anti-aliasing (seed section 4 applied
//! to section 2.2): evaluated at a point of object space, world space or
//! (u, v, 0), with the screen derivatives of that point, so each can
//! average itself over the pixel's footprint instead of being point
//! sampled.
//!
//! The footprint is the axis-aligned box of half-widths
//! h = (|dp/dx| + |dp/dy|) / 2 around p (the bounding box of the pixel's
//! parallelogram).
//! - `checker` (2D on x, y or 3D; square `size`, default 1): a product of
//!   square waves q(x / size), each box-filtered exactly through its
//!   integral, the triangle wave Q(t) = 1 - |t mod 2 - 1|:
//!   (Q(t + h) - Q(t - h)) / 2h.
//! - `zone_plate` (cos(pi k r^2), r^2 = x^2 + y^2, default k 1): the phase
//!   linearised over the box, cos(phi) sin(g_x h_x) / (g_x h_x) sin(g_y h_y)
//!   / (g_y h_y), g = grad phi = 2 pi k (x, y).
//! - `noise` and `turbulence` (improved noise at `frequency` (1), `octaves`
//!   (1 and 6), lacunarity 2): frequency clamping. An octave of frequency F
//!   is kept whole while F w <= 1/2 (its lattice cell spans two pixels or
//!   more), faded out linearly until F w = 1 and dropped beyond, w =
//!   2 max(h): the dropped part is replaced by its mean (0 for noise, the
//!   mean of |noise| for turbulence).
//!
//! With `antialias = false` every kind is point sampled (h = 0). Values v
//! map to the two `colors` by (1 + v) / 2 for checker, zone plate and
//! noise, and by v for turbulence.

use glam::{DVec3, Vec3, Vec4};

use super::noise::Noise;
use crate::names::names;

/// Where a procedural texture is evaluated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Space {
    /// The object's own coordinates (before its transform).
    #[default]
    Object,
    /// World coordinates.
    World,
    /// (u, v, 0) from the mesh's texture coordinates.
    Uv,
}

names!(Space, "space", { Object => "object", World => "world", Uv => "uv" });

/// What a procedural texture computes.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Kind {
    /// A checkerboard of squares (2D: on x, y) or cubes (3D).
    Checker {
        /// Side of a square.
        size: f32,
        /// 3D (x, y, z) or 2D (x, y).
        solid: bool,
    },
    /// cos(pi k r^2) on x, y.
    ZonePlate {
        /// The chirp rate k.
        k: f32,
    },
    /// Improved noise (fBm when octaves > 1).
    Noise {
        /// Frequency of the first octave.
        frequency: f32,
        /// Octaves (1 to 16).
        octaves: u32,
    },
    /// Perlin's turbulence.
    Turbulence {
        /// Frequency of the first octave.
        frequency: f32,
        /// Octaves (1 to 16).
        octaves: u32,
    },
}

/// A procedural texture: kind, space, colours, anti-aliasing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Procedural {
    /// What it computes.
    pub kind: Kind,
    /// Where it is evaluated.
    pub space: Space,
    /// The colours at values -1 (0 for turbulence) and 1.
    pub colors: [Vec3; 2],
    /// Filter over the footprint (default) or point sample.
    pub antialias: bool,
}

/// The mean of |improved noise| over space (see the test that measures it).
pub const MEAN_ABS_NOISE: f64 = 0.22;

fn noise() -> &'static Noise {
    static N: std::sync::OnceLock<Noise> = std::sync::OnceLock::new();
    N.get_or_init(Noise::improved)
}

/// The square wave q(t) = +1 on even unit intervals, -1 on odd, averaged
/// over [t - h, t + h].
fn square_wave(t: f64, h: f64) -> f64 {
    let tri = |t: f64| 1.0 - ((t.rem_euclid(2.0)) - 1.0).abs();
    if h < 1e-9 {
        if t.floor().rem_euclid(2.0) == 0.0 {
            1.0
        } else {
            -1.0
        }
    } else {
        (tri(t + h) - tri(t - h)) / (2.0 * h)
    }
}

fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-6 {
        1.0
    } else {
        x.sin() / x
    }
}

/// The weight of an octave of frequency `f` for a footprint of width `w`.
fn octave_weight(f: f64, w: f64) -> f64 {
    (2.0 - 2.0 * f * w).clamp(0.0, 1.0)
}

impl Procedural {
    /// The colour (alpha 1) at `p` with screen derivatives `dpdx`, `dpdy`
    /// (in the texture's space).
    #[must_use]
    pub fn eval(&self, p: Vec3, dpdx: Vec3, dpdy: Vec3) -> Vec4 {
        let q = p.as_dvec3();
        let h = if self.antialias {
            let h = (dpdx.abs() + dpdy.abs()).as_dvec3() * 0.5;
            if h.is_finite() {
                h
            } else {
                DVec3::splat(1e30)
            }
        } else {
            DVec3::ZERO
        };
        let (v, ramp) = match self.kind {
            Kind::Checker { size, solid } => {
                let s = f64::from(size);
                let axes = if solid { 3 } else { 2 };
                let c: f64 = (0..axes).map(|a| square_wave(q[a] / s, h[a] / s)).product();
                (c, false)
            }
            Kind::ZonePlate { k } => {
                let k = f64::from(k);
                let phase = std::f64::consts::PI * k * (q.x * q.x + q.y * q.y);
                let g = 2.0 * std::f64::consts::PI * k * q;
                (phase.cos() * sinc(g.x * h.x) * sinc(g.y * h.y), false)
            }
            Kind::Noise { frequency, octaves } => {
                let w = 2.0 * h.max_element();
                let (mut sum, mut f, mut amp) = (0.0, f64::from(frequency), 1.0);
                for _ in 0..octaves.min(16) {
                    let wt = octave_weight(f, w);
                    if wt > 0.0 {
                        sum += wt * amp * noise().value(q * f);
                    }
                    f *= 2.0;
                    amp *= 0.5;
                }
                (sum, false)
            }
            Kind::Turbulence { frequency, octaves } => {
                let w = 2.0 * h.max_element();
                let (mut sum, mut f, mut amp) = (0.0, f64::from(frequency), 1.0);
                for _ in 0..octaves.min(16) {
                    let wt = octave_weight(f, w);
                    let n = if wt > 0.0 {
                        noise().value(q * f).abs()
                    } else {
                        0.0
                    };
                    sum += amp * (wt * n + (1.0 - wt) * MEAN_ABS_NOISE);
                    f *= 2.0;
                    amp *= 0.5;
                }
                (sum, true)
            }
        };
        let t = if ramp { v } else { 0.5 * (1.0 + v) };
        self.colors[0]
            .lerp(self.colors[1], t.clamp(0.0, 1.0) as f32)
            .extend(1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn checker(solid: bool, antialias: bool) -> Procedural {
        Procedural {
            kind: Kind::Checker { size: 1.0, solid },
            space: Space::World,
            colors: [Vec3::ZERO, Vec3::ONE],
            antialias,
        }
    }

    #[test]
    fn the_filtered_checker_is_the_box_mean_of_the_point_checker() {
        let (f, p) = (checker(true, true), checker(true, false));
        for n in 0..200 {
            let c = Vec3::new(
                n as f32 * 0.37 - 20.0,
                n as f32 * 0.11,
                3.0 - n as f32 * 0.05,
            );
            let d = Vec3::new(0.3 + (n % 7) as f32 * 0.4, 0.0, 0.0);
            let e = Vec3::new(0.0, 0.2 + (n % 3) as f32 * 0.5, 0.1);
            let got = f.eval(c, d, e).x;
            // Brute force: the mean of point samples over the box.
            let h = (d.abs() + e.abs()) * 0.5;
            let k = 40;
            let mut sum = 0.0;
            for i in 0..k {
                for j in 0..k {
                    for l in 0..k {
                        let o =
                            (Vec3::new(i as f32, j as f32, l as f32) + 0.5) / k as f32 * 2.0 - 1.0;
                        sum += p.eval(c + o * h, Vec3::ZERO, Vec3::ZERO).x;
                    }
                }
            }
            let want = sum / (k * k * k) as f32;
            assert!((got - want).abs() < 0.03, "at {c}: {got} vs {want}");
        }
        // Point samples: the plain checker (+1, the second colour, where
        // floor(x) + floor(y) + floor(z) is even).
        assert_eq!(
            p.eval(Vec3::new(0.5, 0.5, 0.5), Vec3::ZERO, Vec3::ZERO).x,
            1.0
        );
        assert_eq!(
            p.eval(Vec3::new(1.5, 0.5, 0.5), Vec3::ZERO, Vec3::ZERO).x,
            0.0
        );
        // A footprint of many squares: grey.
        let far = f
            .eval(
                Vec3::new(0.3, 0.2, 0.1),
                Vec3::splat(40.0),
                Vec3::splat(40.0),
            )
            .x;
        assert!((far - 0.5).abs() < 0.02, "{far}");
    }

    #[test]
    fn the_zone_plate_fades_where_its_rings_are_finer_than_the_footprint() {
        let z = Procedural {
            kind: Kind::ZonePlate { k: 1.0 },
            space: Space::Uv,
            colors: [Vec3::ZERO, Vec3::ONE],
            antialias: true,
        };
        let d = Vec3::new(0.05, 0.0, 0.0);
        // Near the centre rings are wide: unchanged; far out: grey.
        let centre = z.eval(Vec3::ZERO, d, Vec3::new(0.0, 0.05, 0.0)).x;
        assert!((centre - 1.0).abs() < 1e-3);
        let outer = z
            .eval(
                Vec3::new(40.0, 0.0, 0.0),
                d * 4.0,
                Vec3::new(0.0, 0.05, 0.0) * 4.0,
            )
            .x;
        assert!((outer - 0.5).abs() < 0.05, "{outer}");
    }

    #[test]
    fn the_mean_of_abs_noise_is_measured() {
        let n = Noise::improved();
        let k = 60_000;
        let mean: f64 = (0..k)
            .map(|i| {
                let i = i as f64;
                n.value(DVec3::new(
                    i * 0.618_034 * 7.3,
                    i * 0.414_214 * 5.1,
                    i * 0.732_051 * 3.7,
                ))
                .abs()
            })
            .sum::<f64>()
            / f64::from(k);
        assert!((mean - MEAN_ABS_NOISE).abs() < 0.005, "measured {mean}");
    }
}
