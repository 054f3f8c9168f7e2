//! 3D texture bombing (the seed's "bombing", section 2.2): spheres of
//! random size and place. Space is cut into cubic cells of side `cell`
//! (default 1); a cell holds a sphere with probability `density` (0.6), its centre uniform in the
//! cell and its radius uniform in [`min_radius`, `max_radius`] x cell
//! (0.2, 0.5), all drawn from a hash of the cell and `seed` (0), so the
//! pattern is the same wherever and however often it is evaluated. A
//! point takes the colour of the nearest sphere centre it lies inside
//! (the 27 cells around it are searched: radii up to one cell never
//! reach further); outside every sphere it has the base colour. With
//! `holes` the spheres are cut out instead (alpha 0: the Swiss cheese
//! of the seed's Figure 8); otherwise each sphere gets one of its
//! `colors`, picked by the hash.
//!
//! Parameters and defaults: `cell` 1, `density` 0.6, `min_radius` 0.2,
//! `max_radius` 0.5 (cells), `seed` 0, `holes` false, the base and sphere
//! colours of [`Bombing::default`].

use glam::{DVec3, Vec3, Vec4};

use super::noise::splitmix;

/// The parameters of the bombing texture (see the module docs), a solid texture
/// (`Solid::Bombing`).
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
}
