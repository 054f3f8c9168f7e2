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
//! - `bombing`: spheres of random size and place (`procedural::bombing`).

use glam::{DVec3, Vec3, Vec4};

pub use super::bombing::{Bombing, Sphere};
use super::noise::{turbulence, Noise};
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
        let work = crate::progress::Work::new("bake", u64::from(size[2]));
        Volume::from_fn(size, |i, j, k| {
            if i == 0 && j == 0 {
                work.add(1);
            }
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
