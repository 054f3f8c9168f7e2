//! Gradient noise (Perlin 1985, "An image synthesizer"; Perlin 2002,
//! "Improving noise") with analytic gradients, fractal sums and turbulence.
//!
//! - [`Noise::improved`]: Perlin's 2002 noise exactly as his reference Java
//!   implementation (quintic fade 6t^5 - 15t^4 + 10t^3, the 12 cube-edge
//!   gradients chosen by the hash's low 4 bits, his permutation table), in
//!   f64: noise(3.14, 42, 7) = 0.13691995878400012.
//! - [`Noise::classic`]: the 1985 noise: cubic fade 3t^2 - 2t^3 and 256
//!   pseudo-random unit gradients.
//! - [`Noise::seeded`]: the improved noise over a permutation shuffled from
//!   a seed (splitmix64 driving a Fisher-Yates shuffle), for independent
//!   noise fields.
//!
//! The 2D and 1D forms are the 3D function on the planes z = 0 and y = z = 0.
//! Noise is 0 at every lattice point and lies in about [-1, 1].
//! [`fbm`] sums octaves (lacunarity 2, gain 1/2 by default) and
//! [`turbulence`] sums their absolute values (Perlin 1985).

use glam::DVec3;

/// Perlin's reference permutation (Improved Noise, 2002).
pub const PERLIN_PERMUTATION: [u8; 256] = [
    151, 160, 137, 91, 90, 15, 131, 13, 201, 95, 96, 53, 194, 233, 7, 225, 140, 36, 103, 30, 69,
    142, 8, 99, 37, 240, 21, 10, 23, 190, 6, 148, 247, 120, 234, 75, 0, 26, 197, 62, 94, 252, 219,
    203, 117, 35, 11, 32, 57, 177, 33, 88, 237, 149, 56, 87, 174, 20, 125, 136, 171, 168, 68, 175,
    74, 165, 71, 134, 139, 48, 27, 166, 77, 146, 158, 231, 83, 111, 229, 122, 60, 211, 133, 230,
    220, 105, 92, 41, 55, 46, 245, 40, 244, 102, 143, 54, 65, 25, 63, 161, 1, 216, 80, 73, 209, 76,
    132, 187, 208, 89, 18, 169, 200, 196, 135, 130, 116, 188, 159, 86, 164, 100, 109, 198, 173,
    186, 3, 64, 52, 217, 226, 250, 124, 123, 5, 202, 38, 147, 118, 126, 255, 82, 85, 212, 207, 206,
    59, 227, 47, 16, 58, 17, 182, 189, 28, 42, 223, 183, 170, 213, 119, 248, 152, 2, 44, 154, 163,
    70, 221, 153, 101, 155, 167, 43, 172, 9, 129, 22, 39, 253, 19, 98, 108, 110, 79, 113, 224, 232,
    178, 185, 112, 104, 218, 246, 97, 228, 251, 34, 242, 193, 238, 210, 144, 12, 191, 179, 162,
    241, 81, 51, 145, 235, 249, 14, 239, 107, 49, 192, 214, 31, 181, 199, 106, 157, 184, 84, 204,
    176, 115, 121, 50, 45, 127, 4, 150, 254, 138, 236, 205, 93, 222, 114, 67, 29, 24, 72, 243, 141,
    128, 195, 78, 66, 215, 61, 156, 180,
];

/// Which gradient construction a [`Noise`] uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Improved,
    Classic,
}

/// A gradient-noise field.
#[derive(Clone, Debug)]
pub struct Noise {
    pub(super) perm: [u8; 512],
    /// Gradient table indexed by `hash & mask` (16 edges, or 256 random).
    pub(super) gradients: Vec<DVec3>,
    pub(super) mask: u8,
    kind: Kind,
}

fn doubled(p: &[u8; 256]) -> [u8; 512] {
    let mut d = [0u8; 512];
    for i in 0..512 {
        d[i] = p[i & 255];
    }
    d
}

/// splitmix64, the seeding generator.
pub(crate) fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn shuffled(seed: u64) -> [u8; 256] {
    let mut p: [u8; 256] = std::array::from_fn(|i| i as u8);
    let mut s = seed;
    for i in (1..256).rev() {
        let j = (splitmix(&mut s) % (i as u64 + 1)) as usize;
        p.swap(i, j);
    }
    p
}

/// floor(x) for finite x without a libm call (x86-64 without SSE4.1 has
/// no floor instruction); beyond 2^52 every f64 is an integer already.
#[inline(always)]
fn floor(x: f64) -> f64 {
    if x.abs() >= 4_503_599_627_370_496.0 {
        return x;
    }
    let i = x as i64 as f64;
    if i > x {
        i - 1.0
    } else {
        i
    }
}

#[inline]
fn fade5(t: f64) -> f64 {
    t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
}

#[inline]
fn dfade5(t: f64) -> f64 {
    30.0 * t * t * (t - 1.0) * (t - 1.0)
}

#[inline]
fn fade3(t: f64) -> f64 {
    t * t * (3.0 - 2.0 * t)
}

#[inline]
fn dfade3(t: f64) -> f64 {
    6.0 * t * (1.0 - t)
}

#[inline]
fn lerp(t: f64, a: f64, b: f64) -> f64 {
    a + t * (b - a)
}

/// The gradient of the 2002 noise picked by a hash: one of the 12 cube edges
/// (with four repeated to make 16), as in Perlin's grad().
#[inline]
fn edge_gradient(hash: u8) -> DVec3 {
    let h = hash & 15;
    let (ux, uy) = if h < 8 { (1.0, 0.0) } else { (0.0, 1.0) };
    let (vy, vx, vz) = if h < 4 {
        (1.0, 0.0, 0.0)
    } else if h == 12 || h == 14 {
        (0.0, 1.0, 0.0)
    } else {
        (0.0, 0.0, 1.0)
    };
    let su = if h & 1 == 0 { 1.0 } else { -1.0 };
    let sv = if h & 2 == 0 { 1.0 } else { -1.0 };
    DVec3::new(su * ux + sv * vx, su * uy + sv * vy, sv * vz)
}

impl Noise {
    /// Perlin's improved noise with his reference permutation.
    #[must_use]
    pub fn improved() -> Self {
        Noise {
            perm: doubled(&PERLIN_PERMUTATION),
            gradients: (0..16).map(edge_gradient).collect(),
            mask: 15,
            kind: Kind::Improved,
        }
    }

    /// Improved noise over a permutation shuffled from `seed`.
    #[must_use]
    pub fn seeded(seed: u64) -> Self {
        Noise {
            perm: doubled(&shuffled(seed)),
            gradients: (0..16).map(edge_gradient).collect(),
            mask: 15,
            kind: Kind::Improved,
        }
    }

    /// Perlin's 1985 noise: 256 random unit gradients (from `seed`), cubic fade.
    #[must_use]
    pub fn classic(seed: u64) -> Self {
        let mut s = seed ^ 0x0005_EED0_F198;
        let gradients = (0..256)
            .map(|_| loop {
                let mut r = || (splitmix(&mut s) >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
                let g = DVec3::new(r(), r(), r());
                let l = g.length_squared();
                if l > 1e-6 && l <= 1.0 {
                    break g / l.sqrt();
                }
            })
            .collect();
        Noise {
            perm: doubled(&shuffled(seed)),
            gradients,
            mask: 255,
            kind: Kind::Classic,
        }
    }

    /// A table lookup rather than Perlin's branches: the hashes are random,
    /// so branches would be mispredicted about half the time.
    #[inline]
    fn gradient(&self, hash: u8) -> DVec3 {
        self.gradients[(hash & self.mask) as usize]
    }

    /// The offset of `p` in its lattice cell and the hashes of the cell's
    /// eight corners, ordered (x, y, z) = 000, 100, 010, 110, 001, 101, 011, 111.
    #[inline]
    fn lattice(&self, p: DVec3) -> (DVec3, [u8; 8]) {
        let f = DVec3::new(floor(p.x), floor(p.y), floor(p.z));
        // The cell wrapped to the 256-periodic table, as the reference's
        // `(int) floor(x) & 255` (f is finite; `as` saturates beyond i64).
        let (x, y, z) = (
            (f.x as i64 & 255) as usize,
            (f.y as i64 & 255) as usize,
            (f.z as i64 & 255) as usize,
        );
        let pm = &self.perm;
        let a = pm[x] as usize + y;
        let (aa, ab) = (pm[a] as usize + z, pm[a + 1] as usize + z);
        let b = pm[x + 1] as usize + y;
        let (ba, bb) = (pm[b] as usize + z, pm[b + 1] as usize + z);
        (
            p - f,
            [
                pm[aa],
                pm[ba],
                pm[ab],
                pm[bb],
                pm[aa + 1],
                pm[ba + 1],
                pm[ab + 1],
                pm[bb + 1],
            ],
        )
    }

    /// The eight corner gradients and their dot products with the offsets.
    #[inline]
    fn corners(&self, r: DVec3, h: &[u8; 8]) -> ([f64; 8], [DVec3; 8]) {
        let mut n = [0.0; 8];
        let mut g = [DVec3::ZERO; 8];
        for k in 0..8 {
            let o = DVec3::new((k & 1) as f64, ((k >> 1) & 1) as f64, (k >> 2) as f64);
            g[k] = self.gradient(h[k]);
            n[k] = g[k].dot(r - o);
        }
        (n, g)
    }

    #[inline(always)]
    fn fade(&self, t: f64) -> f64 {
        match self.kind {
            Kind::Improved => fade5(t),
            Kind::Classic => fade3(t),
        }
    }

    #[inline(always)]
    fn dfade(&self, t: f64) -> f64 {
        match self.kind {
            Kind::Improved => dfade5(t),
            Kind::Classic => dfade3(t),
        }
    }

    /// The noise at `p` (0 for non-finite points).
    #[must_use]
    pub fn value(&self, p: DVec3) -> f64 {
        if !p.is_finite() {
            return 0.0;
        }
        let (r, h) = self.lattice(p);
        let (n, _) = self.corners(r, &h);
        let (u, v, w) = (self.fade(r.x), self.fade(r.y), self.fade(r.z));
        // The reference's nesting of lerps, in the same order (bit-exact).
        lerp(
            w,
            lerp(v, lerp(u, n[0], n[1]), lerp(u, n[2], n[3])),
            lerp(v, lerp(u, n[4], n[5]), lerp(u, n[6], n[7])),
        )
    }

    /// The noise at `p` and its gradient there, exactly.
    #[must_use]
    pub fn sample_with_gradient(&self, p: DVec3) -> (f64, DVec3) {
        if !p.is_finite() {
            return (0.0, DVec3::ZERO);
        }
        let (r, h) = self.lattice(p);
        let (n, g) = self.corners(r, &h);
        let (u, v, w) = (self.fade(r.x), self.fade(r.y), self.fade(r.z));
        let (du, dv, dw) = (self.dfade(r.x), self.dfade(r.y), self.dfade(r.z));
        let (x00, x10) = (lerp(u, n[0], n[1]), lerp(u, n[2], n[3]));
        let (x01, x11) = (lerp(u, n[4], n[5]), lerp(u, n[6], n[7]));
        let (y0, y1) = (lerp(v, x00, x10), lerp(v, x01, x11));
        let value = lerp(w, y0, y1);
        // d/dp: the trilinear blend of the corner gradients plus the fade
        // derivatives times the differences of the blended values.
        let gy0 = g[0].lerp(g[1], u).lerp(g[2].lerp(g[3], u), v);
        let gy1 = g[4].lerp(g[5], u).lerp(g[6].lerp(g[7], u), v);
        let mut grad = gy0.lerp(gy1, w);
        grad.x += du
            * lerp(
                w,
                lerp(v, n[1] - n[0], n[3] - n[2]),
                lerp(v, n[5] - n[4], n[7] - n[6]),
            );
        grad.y += dv * lerp(w, x10 - x00, x11 - x01);
        grad.z += dw * (y1 - y0);
        (value, grad)
    }

    /// 3D noise.
    #[must_use]
    pub fn noise3(&self, x: f64, y: f64, z: f64) -> f64 {
        self.value(DVec3::new(x, y, z))
    }

    /// 2D noise (the plane z = 0).
    #[must_use]
    pub fn noise2(&self, x: f64, y: f64) -> f64 {
        self.noise3(x, y, 0.0)
    }

    /// Whether the fade is Perlin's 2002 quintic (else the 1985 cubic).
    pub(super) fn quintic(&self) -> bool {
        self.kind == Kind::Improved
    }

    /// Noise at many points, in parallel, in f32 arithmetic eight points at
    /// a time (`procedural/batch.rs`): `out[i]` is the noise at `points[i]`,
    /// within 2e-6 of [`Noise::noise3`] there.
    pub fn noise3_many(&self, points: &[[f32; 3]], out: &mut [f32]) -> crate::error::Result<()> {
        self.many(points, out)
    }

    /// [`Noise::noise3_many`] in f64: `out[i]` is [`Noise::noise3`] at
    /// `points[i]`, bit for bit.
    pub fn noise3_many_f64(
        &self,
        points: &[[f64; 3]],
        out: &mut [f64],
    ) -> crate::error::Result<()> {
        self.many(points, out)
    }

    /// [`fbm`] at many points, in f64 lanes: `out[i]` is
    /// `fbm(self, points[i], octaves, lacunarity, gain)` bit for bit.
    pub fn fbm_many_f64(
        &self,
        points: &[[f64; 3]],
        out: &mut [f64],
        octaves: u32,
        lacunarity: f64,
        gain: f64,
    ) -> crate::error::Result<()> {
        self.octaves_many(
            points,
            out,
            octaves,
            lacunarity,
            |amp, v| amp * v,
            |amp| amp * gain,
        )
    }

    /// [`turbulence`] at many points, in f64 lanes, bit for bit.
    pub fn turbulence_many_f64(
        &self,
        points: &[[f64; 3]],
        out: &mut [f64],
        octaves: u32,
    ) -> crate::error::Result<()> {
        // p 2^k as (p 2) 2 ...: doubling is exact.
        self.octaves_many(points, out, octaves, 2.0, |s, v| v.abs() / s, |s| s * 2.0)
    }

    /// `out[i]` = the sum over octaves k of `term(w_k, noise(q_k))`, with
    /// q_0 = `points[i]`, q_k+1 = q_k `factor`, w_0 = 1, w_k+1 =
    /// `next(w_k)`: [`fbm`]'s and [`turbulence`]'s loops, one octave of a
    /// chunk of points at a time through the lanes.
    fn octaves_many(
        &self,
        points: &[[f64; 3]],
        out: &mut [f64],
        octaves: u32,
        factor: f64,
        term: impl Fn(f64, f64) -> f64 + Sync,
        next: impl Fn(f64) -> f64 + Sync,
    ) -> crate::error::Result<()> {
        use rayon::prelude::*;
        same_length(points.len(), out.len())?;
        let batch = super::batch::Batch::new(self);
        out.par_chunks_mut(4096)
            .zip(points.par_chunks(4096))
            .for_each(|(o, p)| {
                let (mut q, mut v, mut w) = (p.to_vec(), vec![0.0; p.len()], 1.0);
                o.fill(0.0);
                for _ in 0..octaves.min(32) {
                    batch.run(&q, &mut v);
                    for (o, v) in o.iter_mut().zip(&v) {
                        *o += term(w, *v);
                    }
                    w = next(w);
                    for q in &mut q {
                        *q = q.map(|c| c * factor);
                    }
                }
            });
        Ok(())
    }

    fn many<F: super::batch::Float>(
        &self,
        points: &[[F; 3]],
        out: &mut [F],
    ) -> crate::error::Result<()> {
        use rayon::prelude::*;
        same_length(points.len(), out.len())?;
        let batch = super::batch::Batch::new(self);
        out.par_chunks_mut(4096)
            .zip(points.par_chunks(4096))
            .for_each(|(o, p)| batch.run(p, o));
        Ok(())
    }

    /// 1D noise (the line y = z = 0).
    #[must_use]
    pub fn noise1(&self, x: f64) -> f64 {
        self.noise3(x, 0.0, 0.0)
    }
}

/// That a batch of `points` has an output of its length.
fn same_length(points: usize, out: usize) -> crate::error::Result<()> {
    if points == out {
        return Ok(());
    }
    Err(crate::error::Error::invalid(
        "output",
        format!("{points} points need an output of the same length, not {out}"),
    ))
}

/// Fractional Brownian motion: sum over `octaves` of gain^i noise(lacunarity^i p).
#[must_use]
pub fn fbm(noise: &Noise, p: DVec3, octaves: u32, lacunarity: f64, gain: f64) -> f64 {
    let (mut sum, mut amp, mut q) = (0.0, 1.0, p);
    for _ in 0..octaves.min(32) {
        sum += amp * noise.value(q);
        amp *= gain;
        q *= lacunarity;
    }
    sum
}

/// Perlin's turbulence: sum over `octaves` of |noise(2^i p)| / 2^i.
#[must_use]
pub fn turbulence(noise: &Noise, p: DVec3, octaves: u32) -> f64 {
    let (mut sum, mut scale) = (0.0, 1.0);
    for _ in 0..octaves.min(32) {
        sum += noise.value(p * scale).abs() / scale;
        scale *= 2.0;
    }
    sum
}

/// [`fbm`] and its analytic gradient.
#[must_use]
pub fn fbm_with_gradient(
    noise: &Noise,
    p: DVec3,
    octaves: u32,
    lacunarity: f64,
    gain: f64,
) -> (f64, DVec3) {
    let (mut sum, mut grad, mut amp, mut freq) = (0.0, DVec3::ZERO, 1.0, 1.0);
    for _ in 0..octaves.min(32) {
        let (v, g) = noise.sample_with_gradient(p * freq);
        sum += amp * v;
        grad += g * (amp * freq);
        amp *= gain;
        freq *= lacunarity;
    }
    (sum, grad)
}

/// [`turbulence`] and its gradient (where no octave is exactly 0, the
/// kinks of |noise|; there the one-sided sign +1 is taken).
#[must_use]
pub fn turbulence_with_gradient(noise: &Noise, p: DVec3, octaves: u32) -> (f64, DVec3) {
    let (mut sum, mut grad, mut scale) = (0.0, DVec3::ZERO, 1.0);
    for _ in 0..octaves.min(32) {
        let (v, g) = noise.sample_with_gradient(p * scale);
        sum += v.abs() / scale;
        grad += if v < 0.0 { -g } else { g };
        scale *= 2.0;
    }
    (sum, grad)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fractal_gradients_match_finite_differences() {
        let n = Noise::improved();
        for k in 0..40 {
            let p = DVec3::new(
                k as f64 * 0.731 - 9.0,
                k as f64 * 0.377 + 0.1,
                3.3 - k as f64 * 0.211,
            );
            let (v, g) = fbm_with_gradient(&n, p, 5, 2.0, 0.5);
            assert_eq!(v, fbm(&n, p, 5, 2.0, 0.5));
            let (t, tg) = turbulence_with_gradient(&n, p, 4);
            assert_eq!(t, turbulence(&n, p, 4));
            let h = 1e-6;
            for axis in 0..3 {
                let mut e = DVec3::ZERO;
                e[axis] = h;
                let fd = (fbm(&n, p + e, 5, 2.0, 0.5) - fbm(&n, p - e, 5, 2.0, 0.5)) / (2.0 * h);
                assert!(
                    (fd - g[axis]).abs() < 1e-5 * (1.0 + fd.abs()),
                    "fbm d{axis}"
                );
                let fd = (turbulence(&n, p + e, 4) - turbulence(&n, p - e, 4)) / (2.0 * h);
                assert!(
                    (fd - tg[axis]).abs() < 1e-4 * (1.0 + fd.abs()),
                    "turbulence d{axis} at {p}"
                );
            }
        }
    }

    #[test]
    // 3.14 is the reference's input, not an approximation of pi.
    #[allow(clippy::approx_constant)]
    fn improved_noise_reproduces_perlins_reference() {
        let n = Noise::improved();
        assert_eq!(n.noise3(3.14, 42.0, 7.0), 0.13691995878400012);
        assert_eq!(n.noise3(-4.2, 10.0, 6.0), 0.14208000000000043);
    }

    #[test]
    fn zero_at_lattice_points_and_bounded() {
        for n in [Noise::improved(), Noise::seeded(7), Noise::classic(7)] {
            for p in [(0.0, 0.0, 0.0), (3.0, -7.0, 250.0), (-1.0, 1000.0, 5.0)] {
                assert_eq!(n.noise3(p.0, p.1, p.2), 0.0);
            }
            let mut s = 1u64;
            for _ in 0..20_000 {
                let mut r =
                    || (splitmix(&mut s) >> 11) as f64 / (1u64 << 53) as f64 * 200.0 - 100.0;
                let v = n.noise3(r(), r(), r());
                assert!(v.abs() <= 1.1, "{v}");
            }
            assert_eq!(n.noise3(f64::NAN, 0.0, 0.0), 0.0);
        }
    }

    #[test]
    fn gradients_match_finite_differences() {
        for n in [Noise::improved(), Noise::classic(3)] {
            let mut s = 9u64;
            for _ in 0..500 {
                let mut r = || (splitmix(&mut s) >> 11) as f64 / (1u64 << 53) as f64 * 20.0 - 10.0;
                let p = DVec3::new(r(), r(), r());
                let (_, g) = n.sample_with_gradient(p);
                let h = 1e-6;
                for (axis, e) in [DVec3::X, DVec3::Y, DVec3::Z].into_iter().enumerate() {
                    let fd = (n.sample_with_gradient(p + e * h).0
                        - n.sample_with_gradient(p - e * h).0)
                        / (2.0 * h);
                    assert!(
                        (fd - g[axis]).abs() < 1e-5,
                        "axis {axis} at {p}: {fd} vs {}",
                        g[axis]
                    );
                }
            }
        }
    }

    #[test]
    fn seeds_give_independent_fields_and_sums_behave() {
        let (a, b) = (Noise::seeded(1), Noise::seeded(2));
        assert_eq!(
            a.noise3(1.5, 2.25, 3.75),
            Noise::seeded(1).noise3(1.5, 2.25, 3.75)
        );
        assert_ne!(a.noise3(1.5, 2.25, 3.75), b.noise3(1.5, 2.25, 3.75));
        let n = Noise::improved();
        let p = DVec3::new(0.3, 0.7, 1.9);
        assert_eq!(fbm(&n, p, 1, 2.0, 0.5), n.noise3(p.x, p.y, p.z));
        assert!(turbulence(&n, p, 6) >= 0.0);
        assert_eq!(n.noise2(0.3, 0.7), n.noise3(0.3, 0.7, 0.0));
    }
}
