//! Solid textures T(x, y, z), evaluated at the object-space position of each
//! visible surface point (seed section 2.2; Peachey 1985, Perlin 1985).
//!
//! - `wood`: the seed's definition: the squared distance from the grain
//!   axis, r^2 = x^2 + y^2 for the z axis, in bands of `ring_width` (default
//!   1): [0, 1) light brown, [1, 2) dark brown, [2, 3) yellow, repeating;
//!   the coordinate along the axis does not matter. `noise` (default 0)
//!   perturbs r^2 by noise amplitude x improved noise(`frequency` p) for a
//!   natural grain (Peachey); `axis` is x, y or z (default z).
//! - `marble`: t = (1 + sin(frequency x + turbulence_amount turbulence(p))) / 2
//!   through a two-colour ramp (Perlin 1985); defaults frequency 4,
//!   turbulence 4 over 6 octaves.
//! - `bombing`: spheres of random size and place (the seed's "bombing"):
//!   space is cut into cubic cells of side `cell` (default 1); a cell holds
//!   a sphere with probability `density` (0.6), its centre uniform in the
//!   cell and its radius uniform in [`min_radius`, `max_radius`] x cell
//!   (0.2, 0.5), all drawn from a hash of the cell and `seed` (0), so the
//!   pattern is the same wherever and however often it is evaluated. A
//!   point takes the colour of the nearest sphere centre it lies inside
//!   (the 27 cells around it are searched: radii up to one cell never
//!   reach further); outside every sphere it has the base colour. With
//!   `holes` the spheres are cut out instead (alpha 0: the Swiss cheese
//!   of the seed's Figure 8); otherwise each sphere gets one of its
//!   `colors`, picked by the hash.

use glam::{DVec3, Vec3, Vec4};

use super::noise::{splitmix, turbulence, Noise};
use crate::error::{Error, Result};
use crate::texture::volume::Volume;

fn improved() -> &'static Noise {
    static N: std::sync::OnceLock<Noise> = std::sync::OnceLock::new();
    N.get_or_init(Noise::improved)
}

/// The seed's three wood colours: light brown, dark brown, yellow (linear RGB).
pub const WOOD_COLORS: [Vec3; 3] = [
    Vec3::new(0.45, 0.25, 0.10),
    Vec3::new(0.18, 0.08, 0.03),
    Vec3::new(0.60, 0.48, 0.12),
];

/// A solid texture.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Solid {
    /// Rings around an axis.
    Wood {
        /// Width of a band in r^2 units.
        ring_width: f32,
        /// 0 = x, 1 = y, 2 = z: the grain axis.
        axis: usize,
        /// The band colours, repeating.
        colors: [Vec3; 3],
        /// Amplitude of the noise added to r^2 (in r^2 units).
        noise: f32,
        /// Frequency of that noise.
        frequency: f32,
    },
    /// Veins: a sine of x disturbed by turbulence.
    Marble {
        /// Stripes per unit along x (times 2 pi).
        frequency: f32,
        /// Strength of the turbulence.
        turbulence: f32,
        /// The ramp's two ends.
        colors: [Vec3; 2],
    },
    /// Randomly placed spheres.
    Bombing(Bombing),
}

/// The parameters of the bombing texture (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bombing {
    /// Side of a cell.
    pub cell: f32,
    /// Probability that a cell holds a sphere.
    pub density: f32,
    /// Smallest radius, in cells.
    pub min_radius: f32,
    /// Largest radius, in cells (at most 1).
    pub max_radius: f32,
    /// Seed of the hash.
    pub seed: u32,
    /// Spheres are holes (alpha 0) instead of coloured.
    pub holes: bool,
    /// Colour outside the spheres.
    pub base: Vec3,
    /// Colours the spheres are given.
    pub colors: [Vec3; 3],
}

impl Default for Bombing {
    fn default() -> Self {
        Bombing {
            cell: 1.0,
            density: 0.6,
            min_radius: 0.2,
            max_radius: 0.5,
            seed: 0,
            holes: false,
            base: Vec3::new(0.85, 0.65, 0.2),
            colors: [
                Vec3::new(0.7, 0.1, 0.08),
                Vec3::new(0.1, 0.3, 0.7),
                Vec3::new(0.15, 0.5, 0.15),
            ],
        }
    }
}

/// One cell's sphere: its centre, radius and colour index.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    /// Centre, in the texture's space.
    pub centre: DVec3,
    /// Radius.
    pub radius: f64,
    /// Which of the colours it has.
    pub color: usize,
}

impl Bombing {
    /// The sphere of cell (i, j, k), if it has one.
    #[must_use]
    pub fn sphere(&self, i: i64, j: i64, k: i64) -> Option<Sphere> {
        let mut state = u64::from(self.seed)
            ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
            ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
            ^ (k as u64).wrapping_mul(0x1656_67B1_9E37_79F9);
        let mut unit = || (splitmix(&mut state) >> 11) as f64 / (1u64 << 53) as f64;
        if unit() >= f64::from(self.density) {
            return None;
        }
        let cell = f64::from(self.cell);
        let centre = DVec3::new(i as f64 + unit(), j as f64 + unit(), k as f64 + unit()) * cell;
        let (lo, hi) = (f64::from(self.min_radius), f64::from(self.max_radius));
        let radius = (lo + (hi - lo) * unit()) * cell;
        let color = (unit() * 3.0) as usize;
        Some(Sphere {
            centre,
            radius,
            color: color.min(2),
        })
    }

    /// The sphere containing `p` whose centre is nearest, if any.
    #[must_use]
    pub fn containing(&self, p: DVec3) -> Option<Sphere> {
        let c = (p / f64::from(self.cell)).floor();
        let (i, j, k) = (c.x as i64, c.y as i64, c.z as i64);
        let mut best: Option<(f64, Sphere)> = None;
        for dk in -1..=1 {
            for dj in -1..=1 {
                for di in -1..=1 {
                    let Some(s) = self.sphere(i + di, j + dj, k + dk) else {
                        continue;
                    };
                    let d2 = (p - s.centre).length_squared();
                    if d2 <= s.radius * s.radius && best.is_none_or(|(b, _)| d2 < b) {
                        best = Some((d2, s));
                    }
                }
            }
        }
        best.map(|(_, s)| s)
    }

    /// The colour and alpha at `p`.
    #[must_use]
    pub fn eval(&self, p: DVec3) -> Vec4 {
        match self.containing(p) {
            Some(_) if self.holes => Vec4::ZERO,
            Some(s) => self.colors[s.color].extend(1.0),
            None => self.base.extend(1.0),
        }
    }
}

impl Solid {
    /// The solid sampled at the texel centres of the box [`min`, `max`] of
    /// its space, as a volume texture (seed section 2: a solid texture
    /// baked into a 3D raster).
    pub fn bake_volume(&self, size: [u32; 3], min: Vec3, max: Vec3) -> Result<Volume> {
        if !(min.is_finite() && max.is_finite()) || min.cmpge(max).any() {
            return Err(Error::invalid(
                "bake box",
                format!("{min} to {max}; expected finite corners with min < max on every axis"),
            ));
        }
        let s = Vec3::new(size[0] as f32, size[1] as f32, size[2] as f32);
        Volume::from_fn(size, |i, j, k| {
            let t = (Vec3::new(i as f32, j as f32, k as f32) + 0.5) / s;
            self.eval_rgba(min + (max - min) * t).into()
        })
    }

    /// The seed's wood: unit rings about z, no noise.
    #[must_use]
    pub fn wood() -> Self {
        Solid::Wood {
            ring_width: 1.0,
            axis: 2,
            colors: WOOD_COLORS,
            noise: 0.0,
            frequency: 1.0,
        }
    }

    /// Marble with the default parameters.
    #[must_use]
    pub fn marble() -> Self {
        Solid::Marble {
            frequency: 4.0,
            turbulence: 4.0,
            colors: [Vec3::new(0.9, 0.88, 0.85), Vec3::new(0.15, 0.15, 0.2)],
        }
    }

    /// The colour at object-space point `p` (linear RGB); holes are black.
    #[must_use]
    pub fn eval(&self, p: Vec3) -> Vec3 {
        self.eval_rgba(p).truncate()
    }

    /// The colour and alpha at object-space point `p` (alpha 0 in the holes
    /// of `bombing` with holes, 1 elsewhere).
    #[must_use]
    pub fn eval_rgba(&self, p: Vec3) -> Vec4 {
        let noise = improved;
        match *self {
            Solid::Wood {
                ring_width,
                axis,
                colors,
                noise: amp,
                frequency,
            } => {
                let q = p.as_dvec3();
                let (a, b) = match axis {
                    0 => (q.y, q.z),
                    1 => (q.x, q.z),
                    _ => (q.x, q.y),
                };
                let mut r2 = a * a + b * b;
                if amp != 0.0 {
                    r2 += f64::from(amp) * noise().value(q * f64::from(frequency));
                }
                let band = (r2 / f64::from(ring_width)).floor().rem_euclid(3.0) as usize;
                colors[band.min(2)].extend(1.0)
            }
            Solid::Marble {
                frequency,
                turbulence: k,
                colors,
            } => {
                let q = p.as_dvec3();
                let t = 0.5
                    + 0.5
                        * (q.x * f64::from(frequency)
                            + f64::from(k) * turbulence(noise(), q + DVec3::splat(0.5), 6))
                        .sin();
                colors[0].lerp(colors[1], t as f32).extend(1.0)
            }
            Solid::Bombing(b) => b.eval(p.as_dvec3()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bombing_is_deterministic_and_matches_its_spheres() {
        let b = Bombing::default();
        // The same sphere for a cell however often it is asked for; another
        // seed moves it.
        let s = (0..50)
            .find_map(|i| b.sphere(i, 2, -3))
            .expect("some cell has a sphere");
        assert_eq!(
            Some(s),
            b.sphere(((s.centre.x) / 1.0).floor() as i64, 2, -3)
        );
        let other = Bombing { seed: 7, ..b };
        assert!((0..50).any(|i| b.sphere(i, 0, 0) != other.sphere(i, 0, 0)));
        // Brute force over a region: a point is coloured iff some sphere of
        // the cells around contains it, and spheres stay inside their reach.
        let mut inside = 0;
        for n in 0..4000 {
            let p = DVec3::new(
                (n as f64 * 0.618_034).fract() * 6.0 - 3.0,
                (n as f64 * 0.414_214).fract() * 6.0 - 3.0,
                (n as f64 * 0.732_051).fract() * 6.0 - 3.0,
            );
            let mut any = false;
            for k in -5..5 {
                for j in -5..5 {
                    for i in -5..5 {
                        if let Some(s) = b.sphere(i, j, k) {
                            any |= (p - s.centre).length() <= s.radius;
                        }
                    }
                }
            }
            assert_eq!(b.containing(p).is_some(), any, "at {p}");
            inside += usize::from(any);
        }
        // Covered: about density x mean sphere volume, 0.6 x 4/3 pi E[r^3]
        // with r uniform in [0.2, 0.5]: 0.6 x 0.2126 = 12.8% (less overlaps).
        let fraction = inside as f64 / 4000.0;
        assert!((0.09..0.16).contains(&fraction), "{fraction}");
        let holes = Bombing { holes: true, ..b };
        let p = s.centre;
        assert_eq!(holes.eval(p), Vec4::ZERO);
        assert_eq!(b.eval(p).w, 1.0);
    }

    #[test]
    fn wood_follows_the_seeds_bands() {
        let w = Solid::wood();
        // r^2 = 0.5, 1.5, 2.5, 3.5: light, dark, yellow, light again; z arbitrary.
        for (x, band) in [
            (0.5f32.sqrt(), 0),
            (1.5f32.sqrt(), 1),
            (2.5f32.sqrt(), 2),
            (3.5f32.sqrt(), 0),
        ] {
            for z in [-10.0, 0.0, 3.3] {
                assert_eq!(w.eval(Vec3::new(x, 0.0, z)), WOOD_COLORS[band]);
            }
        }
        // x^2 + y^2 counts, not x alone.
        assert_eq!(w.eval(Vec3::new(1.0, 1.0, 0.0)), WOOD_COLORS[2]);
    }

    #[test]
    fn marble_stays_on_its_ramp() {
        let m = Solid::marble();
        for i in 0..100 {
            let c = m.eval(Vec3::new(i as f32 * 0.037, 0.3, -0.2));
            let (a, b) = (Vec3::new(0.15, 0.15, 0.2), Vec3::new(0.9, 0.88, 0.85));
            assert!(c.cmpge(a.min(b) - 1e-5).all() && c.cmple(a.max(b) + 1e-5).all());
        }
    }

    #[test]
    fn baked_wood_matches_the_solid() {
        use crate::texture::volume::Texture3D;
        use crate::texture::WrapMode;
        let wood = Solid::wood();
        let (min, max) = (Vec3::splat(-2.0), Vec3::splat(2.0));
        let v = wood.bake_volume([32, 32, 4], min, max).unwrap();
        let t = Texture3D::new(v).with_wrap([WrapMode::Clamp; 3]);
        let (mut same, mut total) = (0, 0);
        for n in 0..500 {
            let q = Vec3::new((n as f32 * 0.618).fract(), (n as f32 * 0.414).fract(), 0.5);
            total += 1;
            same +=
                usize::from(t.nearest(q).to_vec4().truncate() == wood.eval(min + (max - min) * q));
        }
        // Only points within a texel of a ring boundary may differ.
        assert!(same * 10 > total * 7, "{same} of {total}");
        assert!(wood.bake_volume([4, 4, 4], max, min).is_err());
    }
}
